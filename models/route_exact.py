"""Route-based exact solver: column generation, reduced-cost route enumeration, HiGHS.

Master (see :mod:`etop.models.master`): maximise ``sum_p r_p z_p`` over routes p of speed class
c, ``sum_p a_ip z_p <= 1`` per target, ``sum_{p in c} z_p <= m_c`` per class. Its LP is solved
by column generation; pricing (see :mod:`etop.models.pricing`) is an elementary longest path
per class with reduced profits ``r_i - pi_i`` and offset ``mu_c``.

Upper bounds, always valid: the reachable reward; during column generation the Lagrangian
bound ``sum_i pi_i + sum_c m_c max(0, max_p (r_p - pi(p)))`` after every exact pricing round;
``floor(Z_LP)`` when rewards are integers (else ``Z_LP``). Proofs, in ``stats["proof"]``:

* ``collect_all``: the plan collects every reachable target;
* ``floor_lp``: the best plan reaches the LP bound;
* ``enumeration``: every route whose reduced profit is at least ``LB + 1 - Z_LP`` (integer
  rewards; ``LB - Z_LP`` otherwise) is enumerated and the set-packing MIP over them is solved to
  optimality; any better plan would use only such routes.

The incumbent comes from ``warm_start`` (a plan), a registered heuristic named by
``incumbent_method`` (asked through the registry, never imported), an internal route local
search, and the set-packing MIP over the generated columns. The search's budget is a number of
rounds, ``search_seconds`` x :data:`ROUNDS_PER_SEARCH_SECOND` (about that many seconds on the
generated suites, several times more on Chao's long routes), so the solver is deterministic:
its plan depends on the clock only when the time limit stops a phase. Every phase honours the
time limit: the labelling and the search check a deadline inside their compiled loops, each
HiGHS solve gets the time that is left.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from etop.errors import EtopError
from etop.evaluate import evaluate
from etop.generator import generate
from etop.instance import Instance
from etop.packing import solve_packing
from etop.plan import Plan, as_plan
from etop.result import ERROR, FEASIBLE, OPTIMAL, TIME_LIMIT, Result
from etop.solvers import Param, Solver, get_solver

from .master import RouteMaster
from .pricing import MAX_TARGETS, ClassPricer
from .route_search import improve_plan

PRICING_EPS = 1e-6  # a column enters only if its reduced profit exceeds this
BOUND_EPS = 1e-6  # slack on LP values read back from HiGHS
#: Local-search rounds per unit of ``search_seconds``: a work budget, not a clock, so that the
#: plan does not depend on the machine's speed.
ROUNDS_PER_SEARCH_SECOND = 1000
#: The last search, whose routes are packed together, gets this many times ``search_seconds``.
FINAL_SEARCH_SHARE = 4.0
#: Without a time limit a set-packing MIP still stops after this many seconds (a cap that
#: only a pathological column pool reaches).
PACKING_SECONDS = 30.0


class _Clock:
    def __init__(self, time_limit: float | None) -> None:
        self.start = time.perf_counter()
        self.limit = time_limit
        self.deadline = math.inf if time_limit is None else self.start + time_limit
        self.phases: dict[str, float] = {}
        self._mark = self.start

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def remaining(self) -> float:
        return math.inf if self.limit is None else self.limit - self.elapsed()

    def expired(self) -> bool:
        return self.remaining() <= 0

    def packing_seconds(self) -> float:
        """HiGHS time for a set-packing MIP: what is left, at most :data:`PACKING_SECONDS`."""
        return max(0.01, min(self.remaining(), PACKING_SECONDS))

    def phase(self, name: str) -> None:
        """Charge the time since the last call to phase ``name``."""
        now = time.perf_counter()
        self.phases[name] = round(self.phases.get(name, 0.0) + now - self._mark, 4)
        self._mark = now


class _Problem:
    """The instance seen by speed class: pricers, copies, UAV indices."""

    def __init__(self, instance: Instance) -> None:
        n = instance.n
        self.instance = instance
        self.classes = instance.speed_classes()
        self.copies = [len(uavs) for _, uavs in self.classes]
        self.class_of = np.empty(instance.num_uavs, dtype=np.int64)
        self.pricers: list[ClassPricer] = []
        limit = instance.build_limit
        for c, (_, uavs) in enumerate(self.classes):
            self.class_of[uavs] = c
            k = uavs[0]
            travel = instance.leg_times(k)
            end_leg = travel[: n + 1, n + 1] if instance.end is not None else np.zeros(n + 1)
            reachable = np.concatenate([[False], instance.reachable[k]])
            self.pricers.append(ClassPricer(travel, instance.service_with_depot, reachable,
                                            limit, end_leg))
        self.rewards = np.asarray(instance.reward, dtype=np.float64)

    def columns_of(self, plan: Plan) -> list[tuple[int, tuple[int, ...]]]:
        return [(int(self.class_of[k]), tuple(route)) for k, route in enumerate(plan.routes)
                if route]

    def plan_of(self, columns: Sequence[tuple[int, tuple[int, ...]]]) -> Plan:
        """Routes assigned to the actual UAVs of their class, in class order."""
        routes: list[tuple[int, ...]] = [()] * self.instance.num_uavs
        used = [0] * len(self.classes)
        for cls, route in columns:
            routes[self.classes[cls][1][used[cls]]] = tuple(route)
            used[cls] += 1
        return Plan(routes)


def _feasible_reward(instance: Instance, plan: Plan | None) -> float:
    if plan is None:
        return -math.inf
    evaluation = evaluate(instance, plan)
    return evaluation.reward if evaluation.feasible else -math.inf


def _heuristic_plan(instance: Instance, method: str, seed: int | None,
                    time_limit: float) -> Plan | None:
    """A plan from the registered heuristic ``method`` ("" or "none": no plan)."""
    if method in ("", "none"):
        return None
    solver = get_solver(method)
    result = solver(instance, seed=seed, time_limit=max(0.1, time_limit))
    return result.plan if result.status != ERROR else None


def solve_exact(instance: Instance, *, seed: int | None = None,
                time_limit: float | None = None, warm_start: object = None,
                incumbent_method: str = "greedy", max_enumerated_routes: int = 100_000,
                max_labels: int = 2_000_000, beam: int = 200, columns_per_class: int = 40,
                search_seconds: float = 3.0) -> Result:
    """Prove the optimum of ``instance`` or return the best plan with a valid upper bound.

    ``warm_start``: a plan (Plan or list of routes, one per UAV) used as the first incumbent.
    ``time_limit`` in seconds (None: no limit); when it stops the search the status is
    ``time_limit``, when a route or label limit does it is ``feasible``; ``bound`` is a valid
    upper bound either way. The seed only reaches the incumbent heuristic and the local
    search's generator (0 when None). ``search_seconds`` is the local search's budget in units
    of :data:`ROUNDS_PER_SEARCH_SECOND` rounds. Raises EtopError for more than 128 targets
    (before any work) or an infeasible or malformed warm start.
    """
    if instance.n > MAX_TARGETS:
        raise EtopError(f"exact handles at most {MAX_TARGETS} targets (this instance has "
                        f"{instance.n}): its labels keep the visited targets in 128 bits; "
                        "use a heuristic")
    clock = _Clock(time_limit)
    problem = _Problem(instance)
    integral = instance.has_integer_rewards
    reachable_reward = instance.reachable_reward
    history: list[list[float]] = []
    best_plan, best = Plan.empty(instance.num_uavs), 0.0

    def offer(plan: Plan | None) -> None:
        nonlocal best_plan, best
        reward = _feasible_reward(instance, plan)
        if reward > best + 1e-9:
            best_plan, best = plan, reward
            history.append([round(clock.elapsed(), 4), reward])

    if warm_start is not None:
        start = as_plan(warm_start)  # type: ignore[arg-type]
        evaluation = evaluate(instance, start)
        if not evaluation.feasible:
            raise EtopError(f"warm_start: {evaluation.violations[0].message}")
        offer(start)
    stats: dict = {"bound_source": "reachable_reward", "lp_bound": None, "gap": None,
                   "columns": 0, "enumerated_routes": 0, "proof": None, "cg_iterations": 0}
    bound = reachable_reward

    def finish(status: str) -> Result:
        clock.phase("finish")
        stats.update({f"seconds_{phase}": seconds for phase, seconds in clock.phases.items()})
        nonlocal bound
        if status == OPTIMAL:
            bound = best
            stats["bound_source"] = "optimum"
        stats["gap"] = 0.0 if bound <= 0 else round(max(0.0, (bound - best) / bound), 6)
        return Result.from_plan(instance, "exact", best_plan, status, bound=bound,
                                history=history, stats=stats, seconds=clock.elapsed())

    if reachable_reward <= 0:
        stats["proof"] = "collect_all"
        return finish(OPTIMAL)
    offer(_heuristic_plan(instance, incumbent_method, seed, min(10.0, clock.remaining())))
    clock.phase("incumbent")
    rng = np.random.default_rng(0 if seed is None else seed)

    found_routes: list[tuple[int, tuple[int, ...]]] = []  # (uav, route) seen by the search

    def local_search(budget: float) -> None:
        """Search from the incumbent for ``budget`` x ROUNDS_PER_SEARCH_SECOND rounds."""
        offer(improve_plan(instance, best_plan, rng, round(budget * ROUNDS_PER_SEARCH_SECOND),
                           deadline=clock.deadline, target=reachable_reward,
                           pool=found_routes))
        clock.phase("local_search")

    if search_seconds > 0:
        local_search(0.1 * search_seconds)
    if best >= reachable_reward - 1e-9:
        stats["proof"] = "collect_all"
        return finish(OPTIMAL)

    # ---- column generation -------------------------------------------------------------
    master = RouteMaster(problem.rewards, problem.copies)
    for c, pricer in enumerate(problem.pricers):
        for target in np.flatnonzero(pricer.reachable):
            master.add(c, (int(target),))
    for cls, route in problem.columns_of(best_plan):
        master.add(cls, route)
    converged = False
    use_beam = beam > 0
    copies = np.asarray(problem.copies, dtype=np.float64)
    while not clock.expired():
        stats["cg_iterations"] += 1
        _, pi, mu = master.solve()
        values = np.concatenate([[0.0], problem.rewards - pi])
        added = 0
        if use_beam:
            for c, pricer in enumerate(problem.pricers):
                _, _, routes = pricer.price(values, mu[c], eps=PRICING_EPS, beam=beam,
                                            max_labels=max_labels,
                                            max_columns=columns_per_class,
                                            deadline=clock.deadline)
                added += sum(master.add(c, route) for route in routes)
            if added:
                continue
        all_exact = True
        best_gain = np.zeros(len(problem.pricers))
        for c, pricer in enumerate(problem.pricers):
            exact, gain, routes = pricer.price(values, mu[c], eps=PRICING_EPS, beam=0,
                                               max_labels=max_labels,
                                               max_columns=columns_per_class,
                                               deadline=clock.deadline)
            all_exact &= exact
            best_gain[c] = gain
            added += sum(master.add(c, route) for route in routes)
        if all_exact:
            lagrangian = float(pi.sum() + (copies * np.maximum(0.0, mu + best_gain)).sum())
            if lagrangian < bound:
                bound = lagrangian + BOUND_EPS
                stats["bound_source"] = "lagrangian"
        if not added:
            converged = all_exact
            break
    clock.phase("column_generation")
    stats["columns"] = len(master.columns)
    z_lp, pi, mu = master.solve()
    if converged:
        stats["bound_source"] = "cg_lp"
    stats["lp_bound"] = round(z_lp if converged else bound, 6)
    if integral:
        bound = math.floor(bound + BOUND_EPS)
    bound = min(bound, reachable_reward)

    if not clock.expired():
        _, _, chosen = solve_packing(problem.rewards, problem.copies, master.columns,
                                     time_limit=clock.packing_seconds())
        offer(problem.plan_of(chosen))
    clock.phase("column_mip")
    dual_value = float(pi.sum() + (copies * mu).sum())
    values = np.concatenate([[0.0], problem.rewards - pi])

    def enumerate_and_pack(label_cap: int) -> bool | None:
        """Enumerate the routes that could beat the incumbent and pack them: True when that
        proves the incumbent optimal, None when a limit stopped it."""
        threshold = (best + (1.0 if integral else 0.0) - dual_value
                     - PRICING_EPS * instance.num_uavs - BOUND_EPS)
        pool: list[tuple[int, tuple[int, ...]]] = []
        for c, pricer in enumerate(problem.pricers):
            complete, routes = pricer.enumerate(values, mu[c], threshold, max_labels=label_cap,
                                                deadline=clock.deadline)
            pool.extend((c, route) for route in routes)
            stats["enumerated_routes"] = len(pool)
            if not complete or len(pool) > max_enumerated_routes or clock.expired():
                clock.phase("enumeration")
                return None
        clock.phase("enumeration")
        proven, _, chosen = solve_packing(problem.rewards, problem.copies, pool,
                                          time_limit=None if time_limit is None
                                          else max(0.01, clock.remaining()))
        offer(problem.plan_of(chosen))
        clock.phase("enumeration_mip")
        return proven or None

    # A cheap enumeration first; only if it overflows does the local search get more time
    # (with degenerate duals, bound = reachable reward, only a collect-all plan can prove it,
    # so there the search gets the larger share) before the full enumeration.
    degenerate = bound >= reachable_reward - 1e-9
    attempts = [(min(max_labels, 200_000), 0.0),
                (max_labels, search_seconds * (4.0 if degenerate else 1.0))]
    for label_cap, seconds in attempts:
        if seconds > 0:
            local_search(seconds)
        if (proof := _proof(best, bound, reachable_reward)) is not None:
            stats["proof"] = proof
            return finish(OPTIMAL)
        if clock.expired():
            return finish(TIME_LIMIT)
        if not converged:  # a label limit stopped the pricing: the duals prove nothing
            break
        if enumerate_and_pack(label_cap):
            stats["proof"] = "enumeration"
            return finish(OPTIMAL)
    if search_seconds > 0 and not clock.expired():
        # Routes of many search plans, packed together, often beat every single plan.
        local_search(FINAL_SEARCH_SHARE * search_seconds)
        for k, route in found_routes:
            master.add(int(problem.class_of[k]), route)
        if not clock.expired():
            _, _, chosen = solve_packing(problem.rewards, problem.copies, master.columns,
                                         time_limit=clock.packing_seconds())
            offer(problem.plan_of(chosen))
        clock.phase("column_mip")
        if (proof := _proof(best, bound, reachable_reward)) is not None:
            stats["proof"] = proof
            return finish(OPTIMAL)
    # No proof: the clock stopped a phase, or one of the solver's own limits (labels,
    # enumerated routes) ended it.
    return finish(TIME_LIMIT if clock.expired() else FEASIBLE)


def _proof(best: float, bound: float, reachable_reward: float) -> str | None:
    if best >= reachable_reward - 1e-9:
        return "collect_all"
    if best >= bound - 1e-9:
        return "floor_lp"
    return None


def _warm_up() -> None:
    """Compile every kernel (pricing, enumeration, search) on a tiny instance whose proof
    goes through column generation and enumeration."""
    solve_exact(generate("small", 3, num_uavs=2, num_targets=10, map_size=2000),
                search_seconds=0.01)


SOLVER = Solver(
    "exact", solve_exact, deterministic=True, warm_up=_warm_up,
    description="route-based column generation + reduced-cost enumeration (HiGHS)",
    params={
        "warm_start": Param(object, help="a plan (list of routes) as first incumbent"),
        "incumbent_method": Param(str, help="registered heuristic for the first "
                                  "incumbent ('none' to skip)"),
        "max_enumerated_routes": Param(int, low=0,
                                       help="give up (status time_limit) beyond this many "
                                       "enumerated routes"),
        "max_labels": Param(int, low=1000, help="label cap per labelling run"),
        "beam": Param(int, low=0, help="labels per layer of the heuristic pricing "
                      "(0: exact pricing only)"),
        "columns_per_class": Param(int, low=1, help="columns added per class and round"),
        "search_seconds": Param(float, low=0.0, high=3600.0,
                                help="route local-search budget, in units of "
                                f"{ROUNDS_PER_SEARCH_SECOND} rounds (about seconds)"),
    })
