"""Route-based exact solver: branch-and-price with ng-route pricing and subset-row cuts.

Master (see :mod:`etop.models.master`): maximise ``sum_p r_p z_p`` over routes p of speed class
c, ``sum_p a_ip z_p <= 1`` per target, ``sum_{p in c} z_p <= m_c`` per class. Its LP is solved
by column generation; pricing (see :mod:`etop.models.pricing`) is a longest ng-route per class
with reduced profits ``r_i - pi_i`` and offset ``mu_c``; the search is branch-and-price
(:mod:`etop.models.branch_price`, decisions in :mod:`etop.models.branching`).

Upper bounds, always valid: the reachable reward; the covering bound (the reachable reward
less its smallest reward, when :mod:`etop.models.covering` shows that no plan serves every
rewarded target); the Lagrangian bound after an exact pricing round; the root LP (``floor``
of it with integer rewards); during the tree search the best open node's bound. Proofs, in
``stats["proof"]``:

* ``collect_all``: the plan collects every reachable target;
* ``covering``: the plan reaches the covering bound;
* ``floor_lp``: the best plan reaches the root bound;
* ``enumeration``: every route whose reduced profit is at least ``LB + 1 - Z_LP`` (integer
  rewards; ``LB - Z_LP`` otherwise) is enumerated at the root and the set-packing MIP over them
  is solved to optimality; any better plan would use only such routes;
* ``branch_and_price``: every node of the tree is closed.

The first incumbent comes from ``warm_start`` (a plan) and the registered heuristic named by
``incumbent_method`` (asked through the registry, never imported; ``best`` by default). The
heuristic runs at most :data:`INCUMBENT_ITERATIONS` iterations and stops after
:data:`INCUMBENT_PATIENCE` without a new best; with a time limit its time is capped at
:data:`INCUMBENT_SHARE` of it (at most :data:`INCUMBENT_SECONDS`). The iterations pace it and
the cap only stops it, so its plans do not depend on the clock (nor on whether there is a
time limit) unless the cap binds; without a time limit the solver is deterministic. A second
such call, warm-started from the incumbent, follows at a root its bound does not close (see
:class:`.BranchAndPrice`). Where the root's bound is the reachable reward, only a plan
serving every reachable target can close the tree: the registered :data:`SERVE_ALL_METHOD`
is asked once for one (``serve_all=True``, :data:`SERVE_ALL_ITERATIONS` iterations); with a
time limit and an idle core it searches in a child process while the tree goes on. Every
phase honours the time limit: the labelling checks a deadline inside its compiled loop, each
HiGHS solve gets the time that is left.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

from etop.child import ChildProcess, idle_cores
from etop.errors import EtopError
from etop.evaluate import feasible_warm_start
from etop.generator import generate
from etop.instance import Instance
from etop.plan import Plan
from etop.result import ERROR, FEASIBLE, OPTIMAL, TIME_LIMIT, Result
from etop.solvers import Param, Solver, get_solver, solve_in_child

from .branch_price import (
    BranchAndPrice,
    Clock,
    Incumbent,
    PendingPlan,
    Problem,
    Settings,
    search_stats,
)
from .covering import covering_bound

#: Larger instances are refused (the labelling's memory grows with n per label).
MAX_TARGETS = 1000
#: Share of the time limit the incumbent heuristic gets, and its cap in seconds.
INCUMBENT_SHARE = 0.1
INCUMBENT_SECONDS = 10.0
#: Most iterations of an incumbent heuristic call (a time limit's share caps them too; on
#: Chao's 100-target instances the patience below stops `best` after 1 100-2 800 of them,
#: in 1.6-3.8 s, within a share of 6 s at 60 s).
INCUMBENT_ITERATIONS = 5000
#: Each heuristic call also stops after this many iterations without a new best (where it
#: declares ``patience``): an easy instance is left to the proof soon, a hard one gets its
#: second call, warm-started, later (see :class:`.BranchAndPrice`).
INCUMBENT_PATIENCE = 1000
#: With a time limit, the covering test (:mod:`.covering`) may take this share of the time
#: left (it needs milliseconds on Chao's 100-target instances).
COVERING_SHARE = 0.05
#: With a time limit, the covering MIP (:mod:`.covering_mip`, where Held-Karp nearly
#: decides) may take this share of the time left (it decided p4.2.s in 8 s and p4.4.t in
#: 10 s; where it does not decide, the root would rarely have converged either).
COVERING_MIP_SHARE = 0.5
#: The registered heuristic asked for a plan serving every reachable target when the root's
#: bound is the reachable reward; PyVRP's penalised search finds such plans where etop's
#: searches seldom do (medium-01, whose bound is its total 352: within 3000 iterations
#: PyVRP served all 60 targets on 4 of 6 seeds, stopping there after 1 229-2 757 of them).
SERVE_ALL_METHOD = "pyvrp"
#: Its iterations (with a time limit, the time left also stops it).
SERVE_ALL_ITERATIONS = 3000
#: With a time limit and no idle core, it runs in this process, capped at this share of
#: the time left.
SERVE_ALL_SHARE = 0.6


def _heuristic_call(method: str, seed: int | None, iterations: int | None,
                    warm_start: Plan | None, params: dict) -> tuple[Solver, dict] | None:
    """The registered heuristic ``method`` and its call's arguments (see
    :func:`_heuristic_plan`); None for no call ("" or "none", modules not installed, a
    ``warm_start`` it does not take)."""
    if method in ("", "none"):
        return None
    solver = get_solver(method)
    if solver.missing():
        return None
    params = dict(params)
    if "iterations" in solver.params:
        params["iterations"] = INCUMBENT_ITERATIONS if iterations is None else iterations
    if warm_start is not None:
        if "warm_start" not in solver.params:
            return None
        params["warm_start"] = warm_start
    if "patience" in solver.params:
        params["patience"] = INCUMBENT_PATIENCE
    # seed None would make the heuristic random: the exact solver stays deterministic
    params["seed"] = 0 if seed is None else seed
    return solver, params


def _heuristic_plan(instance: Instance, method: str, seed: int | None,
                    time_limit: float | None, iterations: int | None,
                    warm_start: Plan | None = None, **params: object) -> Plan | None:
    """A plan from the registered heuristic ``method`` ("" or "none": no plan; also None
    when the method's modules are not installed) within ``time_limit`` seconds; a method
    that declares an ``iterations`` parameter is given ``iterations`` (None:
    :data:`INCUMBENT_ITERATIONS`; ``time_limit`` only caps them), one that declares
    ``warm_start`` the plan ``warm_start``, one that declares ``patience``
    :data:`INCUMBENT_PATIENCE`; ``params`` go to the method as they are."""
    call = _heuristic_call(method, seed, iterations, warm_start, params)
    if call is None:
        return None
    solver, arguments = call
    return _plan_of(solver(instance, time_limit=time_limit, **arguments))


def _plan_of(result: object) -> Plan | None:
    """The plan of a heuristic's Result; None for an error record (or no Result)."""
    return result.plan if isinstance(result, Result) and result.status != ERROR else None


@dataclass
class _PlanAtHand:
    """A :class:`.PendingPlan` already found (or not: None)."""

    found: Plan | None
    where = "process"

    def done(self) -> bool:
        return True

    def plan(self) -> Plan | None:
        return self.found

    def stop(self) -> None:
        pass


@dataclass
class _PlanFromChild:
    """A :class:`.PendingPlan` searched for by a heuristic in a child process."""

    child: ChildProcess
    where = "child"

    def done(self) -> bool:
        return self.child.done()

    def plan(self) -> Plan | None:
        try:
            return _plan_of(self.child.answer(wait=False))
        except RuntimeError as error:  # a helper's failure must not sink the proof
            warnings.warn(f"exact: the serve-all search failed ({error})", RuntimeWarning,
                          stacklevel=2)
            return None

    def stop(self) -> None:
        self.child.stop()


def _serve_all_search(instance: Instance, seed: int | None,
                      time_limit: float | None) -> PendingPlan:
    """:data:`SERVE_ALL_METHOD` asked for a plan serving every reachable target. With a time
    limit (``time_limit`` seconds from now) and an idle core it searches in a child
    process, on that core, while the tree goes on. Otherwise it searches here and now: with
    a time limit for :data:`SERVE_ALL_SHARE` of it; without one so that the solver stays
    deterministic."""
    call = _heuristic_call(SERVE_ALL_METHOD, seed, SERVE_ALL_ITERATIONS, None,
                           {"serve_all": True})
    if call is None:
        return _PlanAtHand(None)
    solver, arguments = call
    if time_limit is not None and idle_cores() >= 1:
        try:
            return _PlanFromChild(solve_in_child(instance, solver.name,
                                                 time_limit=time_limit, **arguments))
        except OSError:  # no child to be had (process limits): search here instead
            pass
    cap = None if time_limit is None else SERVE_ALL_SHARE * time_limit
    return _PlanAtHand(_plan_of(solver(instance, time_limit=cap, **arguments)))


def _proof_without_search(reward: float, reachable_reward: float,
                          covering: float) -> str | None:
    """``collect_all`` when ``reward`` is the reachable reward, ``covering`` when it reaches
    the covering bound, else None."""
    if reward >= reachable_reward - 1e-9:
        return "collect_all"
    if reward >= covering - 1e-9:
        return "covering"
    return None


def solve_exact(instance: Instance, *, seed: int | None = None,
                time_limit: float | None = None, warm_start: object = None,
                incumbent_method: str = "best", incumbent_iterations: int | None = None,
                max_enumerated_routes: int = 30_000,
                max_labels: int = 3_000_000, max_nodes: int = 100_000,
                columns_per_class: int = 40, cuts: bool = True, threads: int = 2) -> Result:
    """Prove the optimum of ``instance`` or return the best plan with a valid upper bound.

    ``warm_start``: a plan (Plan or list of routes, one per UAV) used as the first incumbent.
    ``time_limit`` in seconds (None: no limit); when it stops the search the status is
    ``time_limit``, when a node or label limit does it is ``feasible``; ``bound`` is a valid
    upper bound either way. The seed only reaches the incumbent heuristic. ``threads`` 2
    grows the two halves of each bidirectional labelling in two threads (1: one after the
    other; the same answers either way). Raises EtopError for an infeasible or malformed
    warm start.
    """
    if instance.n > MAX_TARGETS:
        raise EtopError(f"exact handles at most {MAX_TARGETS} targets (this instance has "
                        f"{instance.n}): beyond that not even the root LP is in reach; use a "
                        "heuristic")
    if incumbent_method not in ("", "none"):
        get_solver(incumbent_method).prepare()  # its compilation is not this run's time
    clock = Clock(time_limit)
    incumbent = Incumbent(instance, clock)
    if warm_start is not None:
        incumbent.offer(feasible_warm_start(instance, warm_start))  # type: ignore[arg-type]
    reachable_reward = instance.reachable_reward
    stats: dict = {"bound_source": "reachable_reward", "lp_bound": None, "gap": None,
                   "columns": 0, "proof": None, **search_stats()}
    bound = reachable_reward

    def finish(status: str) -> Result:
        clock.phase("finish")
        stats.update({f"seconds_{phase}": seconds for phase, seconds in clock.phases.items()})
        nonlocal bound
        if status == OPTIMAL:
            bound = incumbent.reward
            stats["bound_source"] = "optimum"
        best = incumbent.reward
        stats["gap"] = 0.0 if bound <= 0 else round(max(0.0, (bound - best) / bound), 6)
        return Result.from_plan(instance, "exact", incumbent.plan, status, bound=bound,
                                history=incumbent.history, stats=stats,
                                seconds=clock.elapsed())

    def heuristic_seconds() -> float | None:
        """The cap on the heuristic's time: its share of the time left (None: no limit)."""
        return (None if time_limit is None
                else min(INCUMBENT_SECONDS, INCUMBENT_SHARE * clock.remaining()))

    if reachable_reward > 0 and incumbent.reward < reachable_reward - 1e-9:
        incumbent.offer(_heuristic_plan(instance, incumbent_method, seed, heuristic_seconds(),
                                        incumbent_iterations))
    clock.phase("incumbent")
    stats["proof"] = _proof_without_search(incumbent.reward, reachable_reward, math.inf)
    if stats["proof"]:
        return finish(OPTIMAL)

    # Every plan misses a rewarded target when serving them all is impossible.
    # (without a time limit the clock's remaining time, and so the deadline, is inf)
    now = time.perf_counter()
    answer = covering_bound(
        instance, deadline=now + COVERING_SHARE * clock.remaining(),
        mip_deadline=None if time_limit is None else now + COVERING_MIP_SHARE * clock.remaining())
    covering = answer.bound
    incumbent.offer(answer.plan)
    clock.phase("covering")
    stats["proof"] = _proof_without_search(incumbent.reward, reachable_reward, covering)
    if stats["proof"]:
        return finish(OPTIMAL)

    problem = Problem(instance, threads)
    settings = Settings(max_enumerated_routes, max_labels, max_nodes, columns_per_class, cuts)

    def polish(plan: Plan) -> Plan | None:
        """The heuristic again, from the incumbent, with a second share of the time."""
        return _heuristic_plan(instance, incumbent_method, 1 if seed is None else seed + 1,
                               heuristic_seconds(), incumbent_iterations, warm_start=plan)

    def serve_all() -> PendingPlan:
        """A plan serving every reachable target, being searched for."""
        return _serve_all_search(instance, seed,
                                 None if time_limit is None else clock.remaining())

    search = BranchAndPrice(problem, incumbent, clock, settings, polish, serve_all)
    # The root starts from the covering bound: no node promises more, and where it is below
    # the reachable reward no search for a plan serving every target is started in vain.
    outcome, tree_bound = search.run(covering)
    stats.update(search.stats)
    stats["columns"] = len(search.master.columns)
    bound = tree_bound
    if covering < reachable_reward and tree_bound >= covering:
        stats["bound_source"] = "covering"
    elif stats["root_bound"] is not None or search.root_converged:
        # (a root LP proven before its ng growth or cuts stopped still bounds the instance)
        stats["bound_source"] = "root_lp" if stats["nodes"] <= 1 else "tree"
    elif bound < reachable_reward:
        stats["bound_source"] = "lagrangian"  # the root's column generation never converged
    if outcome == "optimal" or incumbent.reward >= bound - 1e-9:
        proof = _proof_without_search(incumbent.reward, reachable_reward, covering)
        if proof is None:
            if stats["root_bound"] is not None and incumbent.reward >= search.rounded(
                    stats["root_bound"]) - 1e-9:
                proof = "floor_lp"
            elif search.stats["nodes"] <= 1 and search.root_enumerated:
                proof = "enumeration"
            else:
                proof = "branch_and_price"
        stats["proof"] = proof
        return finish(OPTIMAL)
    return finish(TIME_LIMIT if clock.expired() else FEASIBLE)


def _warm_up() -> None:
    """Compile every kernel (pricing, enumeration) on a tiny instance whose proof goes
    through column generation and enumeration."""
    solve_exact(generate("small", 3, num_uavs=2, num_targets=10, map_size=2000),
                incumbent_method="none")


SOLVER = Solver(
    "exact", solve_exact, deterministic=True, warm_up=_warm_up,
    description="branch-and-price: ng-route pricing, subset-row cuts, route enumeration "
                "(HiGHS)",
    params={
        "warm_start": Param(object, help="a plan (list of routes) as first incumbent"),
        "incumbent_method": Param(str, help="registered heuristic for the first "
                                  "incumbent ('none' to skip)"),
        "incumbent_iterations": Param(int, low=0, help="iterations of the incumbent "
                                      "heuristic (if it has such a parameter; default: "
                                      f"{INCUMBENT_ITERATIONS}, capped by its share of a "
                                      "time limit)"),
        "max_enumerated_routes": Param(int, low=0,
                                       help="skip an enumeration beyond this many routes"),
        "max_labels": Param(int, low=1000, help="label cap per labelling run"),
        "max_nodes": Param(int, low=1, help="branch-and-price nodes before giving up "
                           "(status feasible)"),
        "columns_per_class": Param(int, low=1, help="columns added per class and round"),
        "cuts": Param(bool, help="separate subset-row cuts at the root"),
        "threads": Param(int, low=1, high=2, help="labelling threads: 2 grows the two "
                         "halves of a bidirectional labelling at once (same answers)"),
    })
