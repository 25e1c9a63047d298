"""The paper's vehicle-flow MIP in Pyomo, solved by HiGHS with lazily separated subtour cuts.

Formulation (docs/background.md §2; vertex 0 is the depot, targets are 1..n). Arcs are indexed
by a *vehicle group* g: one group per UAV (``speed_classes=False``, the paper's 3-index model
``x[i, j, k]``) or one group per speed class (``speed_classes=True``: UAVs of equal speed are
interchangeable, so their arcs are aggregated and the class size bounds the routes out of the
depot). Components, named after the paper's constraint families:

* ``x[g, i, j]`` binary, arc i -> j flown by group g; ``(i, 0)`` is the free *return arc* that
  closes an open route (zero time; with an end point it costs the last leg to the end).
* ``y[g, i]`` binary, target i served by group g. Objective ``reward``: max sum r_i y[g, i].
* ``out_degree`` / ``in_degree``: one arc leaves / enters every served target.
* ``depot_routes``: at most |g| routes leave the depot per group; ``fleet_size``: at most K.
* ``visit_once``: each target served at most once.
* ``time_limit``: sum of speed-scaled leg times + service times <= |g| * T_max (per UAV:
  the paper's constraint; per speed class: the class's total budget, valid but not enough).
  The speed-class model also has node time variables ``arrival[i]`` (time when the service
  at i ends) with ``time_start``, big-M ``time_propagation`` and ``route_time_limit`` rows,
  which hold every single route to T_max.
* ``gsec``: generalised subtour elimination constraints, added on demand (see below).

Preprocessing (valid, cheap): a target is dropped for a group when ``d(0,i)/s + t_i`` (plus the
leg to the end point) exceeds T_max, an arc (i, j) when even ``0 -> i -> j`` cannot fit.

Solution (:func:`solve_mip`): a loop on one persistent HiGHS solver. (1) the LP relaxation is
solved and violated GSECs are separated by min cut (models/separation.py) until none is
violated by more than ``CUT_TOLERANCE``; (2) the MIP is solved; the cycles of its integer
solution get their GSECs, the subtour-free part is the new incumbent and the warm start of the
next round; stop when the solution has no cycle. highspy 1.16 has no working lazy-constraint
callback, hence the loop. Every MIP round's best bound is an upper bound of the original
problem (its relaxation lacks only cuts), so the reported bound is the smallest one seen,
floored when rewards are integers.

Default ``speed_classes=True``, by measurement (``benchmarks/mip_small.py --time-limit 45
--instances 0,3,6,9 --speed-classes true|false``, greedy warm start): the speed-class model
ended with gaps 4.4 / 6.0 / 8.0 / 4.2 % against 5.6 / 20.2 / 13.9 / 4.2 % for the per-UAV
model, better incumbents at equal or tighter bounds.

The time limit covers building the model, which on hundreds of targets takes seconds: rows
are built under a deadline, the arc set and variables and the first hand-over to HiGHS (both
without a look at the clock) are not started when their measured rates say they cannot end in
time, and HiGHS gets what is left. Instances of more than ``MAX_TARGETS`` targets are refused.

Instances with an end point (classic TOP) are supported: the return arcs then carry the last
leg's time. Raises :class:`etop.EtopError` for an unavailable solver or an infeasible warm start.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pyomo.environ as pyo
from pyomo.contrib.solver.common.factory import SolverFactory
from pyomo.contrib.solver.common.results import TerminationCondition
from pyomo.core.expr import LinearExpression

from etop import EtopError, Instance, evaluate, get_solver, route_time
from etop.models.separation import fractional_violations, subtours
from etop.plan import Plan, PlanLike, as_plan
from etop.result import FEASIBLE, NO_SOLUTION, OPTIMAL, TIME_LIMIT, Result
from etop.solvers import Param, Solver

#: A GSEC must be violated by more than this to be added at the LP relaxation.
CUT_TOLERANCE = 1e-3
#: At most this many LP separation rounds before the MIP (each adds every violated cut found).
MAX_LP_ROUNDS = 200
#: Larger instances are refused: the model alone would take minutes and gigabytes to build.
MAX_TARGETS = 1000
#: Arcs a second Pyomo turns into the arc set and its variables (measured some 150 000 on a
#: busy 2-core machine; the rows follow at about 30 000 arcs a second).
ARCS_PER_SECOND = 100_000
#: Variables and rows a second Pyomo hands to HiGHS on the first solve (measured some 40 000).
HANDOVER_PER_SECOND = 30_000


@dataclass
class Group:
    """UAVs sharing one set of arc variables: their speed, members and preprocessed arcs."""

    speed: float
    uavs: list[int]
    targets: list[int]
    arcs: list[tuple[int, int]]  # (i, j), j == 0 is the return arc
    leg: np.ndarray  # (V, V) leg time at this speed; leg[i, 0] is the return arc's time


@dataclass
class FlowModel:
    """A built model with the groups behind its index sets."""

    model: pyo.ConcreteModel
    instance: Instance
    groups: list[Group]
    speed_classes: bool
    #: (g, i) -> heads j of the arcs i -> j of group g
    out_neighbours: dict[tuple[int, int], list[int]] = field(default_factory=dict)


def _groups(instance: Instance, speed_classes: bool) -> list[Group]:
    n = instance.n
    members = ([uavs for _, uavs in instance.speed_classes()] if speed_classes
               else [[k] for k in range(instance.num_uavs)])
    limit = instance.build_limit
    service = instance.service_with_depot[: n + 1]
    groups = []
    for uavs in members:
        speed = float(instance.speeds[uavs[0]])
        leg = instance.dist[: n + 1, : n + 1] / speed
        leg[:, 0] = instance.dist[: n + 1, n + 1] / speed if instance.end is not None else 0.0
        first = leg[0] + service  # 0 -> i, served
        kept = np.flatnonzero(first[1:] + leg[1:, 0] <= limit) + 1
        targets = kept.tolist()
        arcs = [(0, j) for j in targets] + [(i, 0) for i in targets]
        # 0 -> i -> j (-> end) fits, for every pair at once; row-major order is (i, then j).
        fits = (first[kept][:, None] + leg[np.ix_(kept, kept)] + service[kept][None, :]
                + leg[kept, 0][None, :]) <= limit
        np.fill_diagonal(fits, False)
        rows, cols = np.nonzero(fits)
        arcs += list(zip(kept[rows].tolist(), kept[cols].tolist(), strict=True))
        groups.append(Group(speed, uavs, targets, arcs, leg))
    return groups


def _at_most(terms: list, limit: float):
    return sum(terms) <= limit if terms else pyo.Constraint.Skip


class _BuildClock:
    """The deadline of a model build. Pyomo calls a constraint rule once per row, for up to
    millions of rows; a wrapped rule looks at the clock every ``ROWS_PER_LOOK`` rows and,
    once the deadline has passed, skips the remaining rows (an exception raised in a rule
    would be logged by Pyomo as an error)."""

    ROWS_PER_LOOK = 1024

    def __init__(self, deadline: float) -> None:
        self.deadline = deadline
        self.rows = 0
        self.expired = False

    def look(self) -> bool:
        """True once the deadline has passed."""
        self.expired = self.expired or time.perf_counter() >= self.deadline
        return self.expired

    def rule(self, function, rows_per_look: int = ROWS_PER_LOOK):
        def checked(*args):
            self.rows += 1
            if self.expired or (self.rows % rows_per_look == 0 and self.look()):
                return pyo.Constraint.Skip
            return function(*args)
        return checked


def build_flow_model(instance: Instance, speed_classes: bool = True,
                     deadline: float = math.inf) -> FlowModel | None:
    """The paper's flow model without subtour cuts (the empty ``gsec`` list receives them).

    ``speed_classes=False`` gives the 3-index model (one group per UAV), ``True`` the
    speed-class aggregation; see the module doc. All variables are binary. None when the
    clock passed ``deadline`` (a ``time.perf_counter()`` value) before the model was built:
    on hundreds of targets building takes seconds (some 30 000 arcs a second).
    """
    clock = _BuildClock(deadline)
    groups = _groups(instance, speed_classes)
    arcs = sum(len(group.arcs) for group in groups)
    # Pyomo builds the arc set and its variables in one go, without a look at the clock:
    # do not start what cannot end in time.
    if clock.look() or time.perf_counter() + arcs / ARCS_PER_SECOND > deadline:
        return None
    tmax = instance.build_limit
    reward, service = instance.reward_with_depot, instance.service_with_depot
    m = pyo.ConcreteModel(name=f"etop_flow[{instance.name}]")
    m.G = pyo.RangeSet(0, len(groups) - 1)
    m.served = pyo.Set(dimen=2, initialize=[(g, i) for g, grp in enumerate(groups)
                                             for i in grp.targets])
    m.arcs = pyo.Set(dimen=3, initialize=[(g, i, j) for g, grp in enumerate(groups)
                                          for i, j in grp.arcs])
    if clock.look():
        return None
    m.x = pyo.Var(m.arcs, domain=pyo.Binary)
    m.y = pyo.Var(m.served, domain=pyo.Binary)
    if clock.look():
        return None
    out_arcs: dict[tuple[int, int], list] = {}
    in_arcs: dict[tuple[int, int], list] = {}
    for g, i, j in m.arcs:
        out_arcs.setdefault((g, i), []).append(m.x[g, i, j])
        in_arcs.setdefault((g, j), []).append(m.x[g, i, j])
    m.reward = pyo.Objective(expr=sum(reward[i] * m.y[g, i] for g, i in m.served),
                             sense=pyo.maximize)
    m.out_degree = pyo.Constraint(m.served, rule=clock.rule(lambda m, g, i:
                                  sum(out_arcs[g, i]) == m.y[g, i]))
    m.in_degree = pyo.Constraint(m.served, rule=clock.rule(lambda m, g, i:
                                 sum(in_arcs[g, i]) == m.y[g, i]))
    # A group (or the fleet) that can reach no target has no arcs: its rows are skipped.
    m.depot_routes = pyo.Constraint(m.G, rule=lambda m, g: _at_most(
        out_arcs.get((g, 0), []), len(groups[g].uavs)))
    m.fleet_size = pyo.Constraint(rule=lambda m: _at_most(
        [m.x[g, i, j] for g, i, j in m.arcs if i == 0], instance.num_uavs))
    by_target: dict[int, list] = {}
    for g, i in m.served:
        by_target.setdefault(i, []).append(m.y[g, i])
    m.T = pyo.Set(initialize=sorted(by_target))
    m.visit_once = pyo.Constraint(m.T, rule=clock.rule(lambda m, i: sum(by_target[i]) <= 1))
    # The paper's time constraint; for a speed class it is the class's total time budget
    # (|g| routes of at most T_max each), valid and what keeps the class model's LP bound at
    # the per-UAV model's: the big-M time propagation alone leaves it at the total reward.
    def group_time(m, g):
        # One row over every arc of the group: a LinearExpression is built at once, where a
        # sum of products would create an expression object per term.
        grp = groups[g]
        if not grp.targets:
            return pyo.Constraint.Skip
        coefficients = [float(grp.leg[i, j]) for i, j in grp.arcs]
        coefficients += [float(service[i]) for i in grp.targets]
        variables = [m.x[g, i, j] for i, j in grp.arcs] + [m.y[g, i] for i in grp.targets]
        return LinearExpression(constant=0.0, linear_coefs=coefficients,
                                    linear_vars=variables) <= len(grp.uavs) * tmax

    m.time_limit = pyo.Constraint(m.G, rule=clock.rule(group_time, rows_per_look=1))
    if clock.look():
        return None
    if speed_classes:
        # arrival[i] = time when the service at i ends; increasing along a route.
        earliest = {i: min(grp.leg[0, i] for grp in groups if i in grp.targets) + service[i]
                    for i in m.T}
        m.arrival = pyo.Var(m.T, bounds=lambda m, i: (earliest[i], tmax))
        m.time_start = pyo.Constraint(m.T, rule=clock.rule(lambda m, j: m.arrival[j] >= sum(
            (groups[g].leg[0, j] + service[j]) * m.x[g, 0, j]
            for g in m.G if (g, 0, j) in m.arcs)))
        inner = [(g, i, j) for g, i, j in m.arcs if i != 0 and j != 0]

        def propagation(m, g, i, j):
            step = groups[g].leg[i, j] + service[j]
            big_m = tmax + step - earliest[j]
            return m.arrival[j] >= m.arrival[i] + step - big_m * (1 - m.x[g, i, j])

        m.time_propagation = pyo.Constraint(pyo.Set(dimen=3, initialize=inner),
                                            rule=clock.rule(propagation))
        m.route_time_limit = pyo.Constraint(m.T, rule=clock.rule(lambda m, i: m.arrival[i] + sum(
            groups[g].leg[i, 0] * m.x[g, i, 0] for g in m.G if (g, i, 0) in m.arcs) <= tmax))
    if clock.look():
        return None
    m.gsec = pyo.ConstraintList()
    neighbours = {key: [j for *_, j in (arc.index() for arc in arcs)]
                  for key, arcs in out_arcs.items()}
    return FlowModel(m, instance, groups, speed_classes, neighbours)


# ---- helpers of the separation loop --------------------------------------------------------
def _group_of_uav(fm: FlowModel) -> dict[int, int]:
    return {k: g for g, grp in enumerate(fm.groups) for k in grp.uavs}


def _arc_values(fm: FlowModel) -> dict[int, dict[tuple[int, int], float]]:
    values: dict[int, dict[tuple[int, int], float]] = {g: {} for g in range(len(fm.groups))}
    for (g, i, j), var in fm.model.x.items():
        value = var.value
        if value is not None and value > 1e-9:
            values[g][i, j] = float(value)
    return values


def _add_gsec(fm: FlowModel, g: int, members: frozenset[int], b: int) -> None:
    m = fm.model
    leaving = [m.x[g, i, j] for i in members for j in fm.out_neighbours.get((g, i), [])
               if j not in members]
    m.gsec.add(sum(leaving) >= m.y[g, b])


def _decode(fm: FlowModel) -> tuple[list[list[int]], list[list[int]]]:
    """Routes (one per UAV) of the integer solution loaded in the model, and its cycles."""
    routes: list[list[int]] = [[] for _ in range(fm.instance.num_uavs)]
    cycles = []
    for g, arcs in _arc_values(fm).items():
        chosen = [(i, j) for (i, j), value in arcs.items() if value > 0.5]
        starts = sorted(j for i, j in chosen if i == 0)
        successor = {-1 - p: j for p, j in enumerate(starts)}
        successor.update({i: j for i, j in chosen if i != 0})
        paths, group_cycles = subtours(successor)
        for k, path in zip(fm.groups[g].uavs, paths, strict=False):
            routes[k] = path
        cycles += group_cycles
    return routes, cycles


def _trim_to_time(instance: Instance, routes: list[list[int]]) -> list[list[int]]:
    """Drop trailing targets of a route the solver's feasibility tolerance let over T_max."""
    trimmed = []
    for k, route in enumerate(routes):
        route = list(route)
        while route and route_time(instance, k, route) > instance.max_route_time:
            route.pop()
        trimmed.append(route)
    return trimmed


def _load_start(fm: FlowModel, routes: list[list[int]]) -> bool:
    """Set x and y to the values of ``routes`` as the next MIP start; False (nothing set) if
    the plan uses an arc preprocessing removed (only possible through float rounding)."""
    m = fm.model
    group = _group_of_uav(fm)
    arcs = [(group[k], i, j) for k, route in enumerate(routes) if route
            for i, j in zip([0, *route], [*route, 0], strict=True)]
    if any(arc not in m.x for arc in arcs):
        return False
    for var in (*m.x.values(), *m.y.values()):
        var.set_value(0)
    for arc in arcs:
        m.x[arc].set_value(1)
    for k, route in enumerate(routes):
        for i in route:
            m.y[group[k], i].set_value(1)
    return True


def _set_integrality(fm: FlowModel, integer: bool) -> None:
    domain = pyo.Binary if integer else pyo.UnitInterval
    for var in (*fm.model.x.values(), *fm.model.y.values()):
        var.domain = domain


def _solver(name: str):
    try:
        solver = SolverFactory(name)
    except Exception as exc:  # pyomo raises several types for unknown names
        raise EtopError(f"solver {name!r} is not a Pyomo solver ({exc})") from None
    if solver is None:
        raise EtopError(f"solver {name!r} is not a Pyomo solver; available names: "
                        f"{', '.join(sorted(SolverFactory))}")
    if not solver.available():
        raise EtopError(f"solver {name!r} is not installed or not licensed")
    return solver


def _warm_start_plan(instance: Instance, warm_start: PlanLike | None, incumbent_method: str,
                     time_limit: float | None) -> Plan | None:
    if warm_start is None and incumbent_method:
        warm_start = get_solver(incumbent_method)(instance, seed=0, time_limit=time_limit).plan
    if warm_start is None:
        return None
    try:
        plan = as_plan(warm_start)
    except TypeError:
        raise EtopError("warm_start: expected a Plan or a list of routes") from None
    evaluation = evaluate(instance, plan)
    if not evaluation.feasible:
        raise EtopError(f"warm_start plan is infeasible: {evaluation.violations[0].message}")
    return plan


def _round_bound(instance: Instance, bound: float, reward: float) -> float:
    unit = instance.reward_unit
    if unit:
        bound = unit * math.floor((bound + 1e-6) / unit)
    return max(bound, reward)


# ---- the solver --------------------------------------------------------------------------
def solve_mip(instance: Instance, *, seed: int | None = None, time_limit: float | None = None,
              mip_gap: float = 1e-4, threads: int = 1, solver: str = "highs",
              speed_classes: bool = True, warm_start: PlanLike | None = None,
              incumbent_method: str = "") -> Result:
    """Solve the flow MIP with the separation loop of the module doc.

    ``time_limit`` (seconds, None: none) bounds the whole loop; ``mip_gap`` is the relative
    gap at which a MIP round stops; ``solver`` is a Pyomo solver name (contrib.solver API);
    ``warm_start`` a feasible plan, or ``incumbent_method`` the registered heuristic that
    makes one. ``seed`` is unused (deterministic). Status: ``optimal`` when the bound is within
    ``mip_gap`` of the plan (after flooring for integer rewards), ``time_limit`` when the clock
    stopped the loop with a plan, ``no_solution`` without one, else ``feasible``. stats: gap,
    rounds (MIP solves), lp_rounds, cuts (lp_cuts + mip_cuts), mip_bound (last MIP round's),
    lp_bound, speed_classes. The time limit covers the warm-start heuristic and building the
    model too; a build it stops ends the run with the warm start (``time_limit``) or none
    (``no_solution``). Raises EtopError for more than :data:`MAX_TARGETS` targets (before any
    work), an unavailable solver or a bad warm start.
    """
    if instance.n > MAX_TARGETS:
        raise EtopError(f"mip handles at most {MAX_TARGETS} targets (this instance has "
                        f"{instance.n}): its Pyomo model has a variable per arc, up to n^2 per "
                        "speed class, built at some 30 000 a second; use a heuristic")
    start = time.perf_counter()
    deadline = math.inf if time_limit is None else start + time_limit
    backend = _solver(solver)
    plan = _warm_start_plan(instance, warm_start, incumbent_method,
                            None if time_limit is None else time_limit)
    best_routes = plan.as_lists() if plan is not None else None
    best_reward = evaluate(instance, plan).reward if plan is not None else -1.0
    history: list[list[float]] = []
    if best_routes is not None:
        history.append([time.perf_counter() - start, best_reward])
    fm = build_flow_model(instance, speed_classes=speed_classes, deadline=deadline)
    if fm is None:
        reward = max(best_reward, 0.0)
        bound = _round_bound(instance, instance.reachable_reward, reward)
        return Result.from_plan(instance, "mip", best_routes,
                                NO_SOLUTION if best_routes is None else TIME_LIMIT, bound=bound,
                                history=history, seconds=time.perf_counter() - start,
                                stats={"speed_classes": speed_classes, "rounds": 0,
                                       "gap": None if bound <= 0 else (bound - reward) / bound})
    m = fm.model
    bounds = [instance.reachable_reward]
    stats: dict[str, Any] = {"speed_classes": speed_classes, "lp_rounds": 0, "lp_cuts": 0,
                             "mip_cuts": 0, "rounds": 0, "lp_bound": None, "mip_bound": None}
    options: dict[str, Any] = {"load_solutions": False,
                               "raise_exception_on_nonoptimal_result": False,
                               "threads": threads, "rel_gap": mip_gap}
    if instance.reward_unit and "abs_gap" in backend.CONFIG:
        # a gap below one reward unit proves the optimum: every plan's reward is a multiple
        options["abs_gap"] = 0.99 * instance.reward_unit
    can_warm_start = "warmstart_discrete_vars" in backend.CONFIG

    def remaining() -> float:
        return deadline - time.perf_counter()

    # The first solve hands the whole model to HiGHS, outside HiGHS's clock; later solves
    # send only the changes. HiGHS gets the time left after that hand-over.
    rows = sum(len(block) for block in m.component_objects(pyo.Constraint, active=True))
    handover = (len(m.x) + len(m.y) + rows) / HANDOVER_PER_SECOND

    def highs_seconds() -> float:
        """Seconds HiGHS may use in the next solve (<= 0: no time for it)."""
        nonlocal handover
        seconds, handover = remaining() - handover, 0.0
        return seconds

    timed_out = False
    if len(m.y) and remaining() > 0:
        _set_integrality(fm, integer=False)
        while stats["lp_rounds"] < MAX_LP_ROUNDS:
            if (seconds := highs_seconds()) <= 0:
                timed_out = True
                break
            results = backend.solve(m, **options, time_limit=max(seconds, 0.01))
            if results.termination_condition != TerminationCondition.convergenceCriteriaSatisfied:
                timed_out = remaining() <= 0
                break
            stats["lp_rounds"] += 1
            results.solution_loader.load_vars()
            stats["lp_bound"] = float(results.objective_bound)
            bounds.append(stats["lp_bound"])
            values = _arc_values(fm)
            added = 0
            for g, grp in enumerate(fm.groups):
                served = {i: float(m.y[g, i].value or 0.0) for i in grp.targets}
                for members, b, _ in fractional_violations(instance.n + 1, values[g], served,
                                                           CUT_TOLERANCE):
                    _add_gsec(fm, g, members, b)
                    added += 1
            stats["lp_cuts"] += added
            if not added:
                break
        _set_integrality(fm, integer=True)

    converged = False
    while len(m.y) and not timed_out:
        if (seconds := highs_seconds()) <= 0:
            timed_out = True
            break
        warm = can_warm_start and best_routes is not None and _load_start(fm, best_routes)
        results = backend.solve(m, **options, time_limit=max(seconds, 0.01),
                                **({"warmstart_discrete_vars": True} if warm else {}))
        stats["rounds"] += 1
        if results.objective_bound is not None and math.isfinite(results.objective_bound):
            stats["mip_bound"] = float(results.objective_bound)
            bounds.append(stats["mip_bound"])
        finished = (results.termination_condition
                    == TerminationCondition.convergenceCriteriaSatisfied)
        if results.incumbent_objective is None:
            timed_out = not finished
            break
        results.solution_loader.load_vars()
        routes, cycles = _decode(fm)
        routes = _trim_to_time(instance, routes)
        reward = evaluate(instance, routes).reward
        if reward > best_reward:
            best_routes, best_reward = routes, reward
            history.append([time.perf_counter() - start, best_reward])
        if not cycles:
            converged = finished
            timed_out = not finished
            break
        for cycle in cycles:
            members = frozenset(cycle)
            for g, grp in enumerate(fm.groups):
                for b in members.intersection(grp.targets):
                    _add_gsec(fm, g, members, b)
                    stats["mip_cuts"] += 1

    reward = max(best_reward, 0.0)
    bound = _round_bound(instance, min(bounds), reward)
    stats["cuts"] = stats["lp_cuts"] + stats["mip_cuts"]
    stats["gap"] = 0.0 if bound <= 0 else (bound - reward) / bound
    if not len(m.y) or bound - reward <= max(1e-6, mip_gap * bound):
        status = OPTIMAL
        best_routes = best_routes or [[] for _ in range(instance.num_uavs)]
    elif best_routes is None:
        status = NO_SOLUTION
    elif timed_out:
        status = TIME_LIMIT
    else:
        status = FEASIBLE if converged else TIME_LIMIT
    return Result.from_plan(instance, "mip", best_routes, status, bound=bound, history=history,
                            stats=stats, seconds=time.perf_counter() - start)


SOLVER = Solver(
    "mip", solve_mip, deterministic=True,
    description="the paper's flow MIP (Pyomo + HiGHS) with lazily separated subtour cuts",
    params={
        "mip_gap": Param(float, low=0.0, high=1.0, help="relative gap of a MIP round"),
        "threads": Param(int, low=1, high=256, help="solver threads"),
        "solver": Param(str, help="Pyomo solver name (contrib.solver API)"),
        "speed_classes": Param(bool, help="aggregate UAVs of equal speed"),
        "warm_start": Param(object, help="a feasible plan to start from"),
        "incumbent_method": Param(str, help="registered heuristic giving the warm start"),
    })
