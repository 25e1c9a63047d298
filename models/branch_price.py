"""Branch-and-price over the set-packing master: the search driver of the exact solver.

Parts, each in its own module: the master LP (:mod:`.master`), the ng-route pricing
(:mod:`.pricing` over :mod:`.labelling`), subset-row cuts (:mod:`.cuts`), the branching
decisions (:mod:`.branching`). This module ties them together:

* :meth:`BranchAndPrice.column_generation` solves a node's LP: heuristic pricing first, exact
  pricing to prove the LP optimum; after every exact round the Lagrangian bound at the
  prices it used (:meth:`.master.RouteMaster.lagrangian_bound`) may prune the node early.
  At the root the prices are smoothed towards those of the best bound so far.
* At the root, cycles of the ng-routes in the LP optimum grow the ng-neighbourhoods (for
  the rest of the solve, while they carry a good share of its weight) and violated
  subset-row cuts are added, both followed by more column generation.
* Once the root's LP is solved, reduced-cost arc fixing removes from every class's graph the
  arcs no route of a better plan can use (at the root's prices; again whenever the incumbent
  improves), and the columns that use them.
* At every node whose gap is small enough, reduced-cost enumeration lists every route that
  could be part of a better plan (reduced profit at least ``incumbent + u - z_LP``, ``u``
  the greatest common divisor of integer rewards) and the set-packing MIP over them closes
  the node.
* Otherwise the node is split (:func:`.branching.branch`; strong branching picks among the
  splits it offers, by their children's LPs over the columns at hand); open nodes are
  explored best bound first, and the global bound is the best open node's bound: valid at
  every moment.

The incumbent is the best plan the evaluator accepts from: a warm start, the registered
heuristic, an integral LP optimum, the set-packing MIP over the generated columns, an
enumeration MIP.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from etop.evaluate import evaluate
from etop.instance import Instance
from etop.packing import plan_columns, solve_packing
from etop.plan import Plan

from .branching import FRACTIONAL, Node, branch
from .cuts import violated_cuts
from .diving import dive
from .master import Basis, Column, Duals, LPSolution, RouteMaster
from .pricing import ClassPricer, Cuts, Restriction

PRICING_EPS = 1e-6  # a column enters only if its reduced profit exceeds this
BOUND_EPS = 1e-6  # slack on LP values read back from HiGHS
#: Column generation prices exactly at least every this many rounds: the Lagrangian bound
#: it gives keeps a valid bound coming while the LP is still far from converged.
EXACT_PRICING_EVERY = 10
#: ... at the root every this many: there each exact round also moves the smoothing center.
ROOT_EXACT_PRICING_EVERY = 3
#: With a time limit, one exact pricing call gets at most this share of the time left (at
#: least EXACT_CALL_SECONDS); one that runs over is replaced by the relaxed pricing's bound.
EXACT_CALL_SHARE = 0.25
EXACT_CALL_SECONDS = 2.0
#: Labels of one heuristic pricing call (its routes are a subset, so any cap is safe).
HEURISTIC_LABELS = 200_000
#: Rounds of subset-row separation at the root, cuts per round, cuts in all.
CUT_ROUNDS = 8
CUTS_PER_ROUND = 30
MAX_CUTS = 150
#: Column generation after cut rounds may take this many times the time spent so far (at
#: least CUT_MIN_SECONDS) before the last round's cuts are removed again.
CUT_TIME_FACTOR = 1.0
CUT_MIN_SECONDS = 1.0
#: Rounds of ng-neighbourhood growth at the root ...
NG_ROUNDS = 10
#: ... with a time limit each while routes with a cycle carry at least this share of the LP
#: optimum's route weight (below it, cut rounds lower the bound faster per second: p4.2.j's
#: third growth round took 9 s to lower its LP by 0.4, its cut rounds 2.3 in 16 s) ...
NG_GROWTH_MIN_SHARE = 0.25
#: ... and, with a time limit, the column generation after them may take this many times the
#: time spent before them (at least CUT_MIN_SECONDS) before the last round is undone: on long
#: routes the LP leans on cycles (p7.2.k's root LP after one growth round put 75 % of its
#: weight on ng-routes with a cycle) and each round removes only the cycles it sees.
NG_GROWTH_TIME_FACTOR = 3.0
#: A node is enumerated when its gap ``z_LP - incumbent`` is at most this share of z_LP and
#: at most half the smallest gap an enumeration already failed at ...
ENUMERATION_GAP = 0.02
#: ... with at most this many labels per class (at the root: ``max_labels``).
NODE_ENUMERATION_LABELS = 100_000
#: The root's enumeration stops at this many labels per class (or ``max_labels``).
ROOT_ENUMERATION_LABELS = 1_000_000
#: Reduced-cost arc fixing's completion tables stop at this many labels per class and
#: direction (or ``max_labels``).
FIXING_LABELS = 1_000_000
#: The set-packing MIP over the generated columns runs at the root and every this many
#: nodes, for at most this many seconds (with a time limit) or HiGHS nodes (without one, so
#: that the solver stays deterministic).
COLUMN_MIP_EVERY = 50
#: ... and, with a time limit, when this many seconds passed since the last one.
COLUMN_MIP_INTERVAL = 5.0
COLUMN_MIP_SECONDS = 2.0
COLUMN_MIP_NODES = 500
#: Dual smoothing at the root until cuts are separated: pricing's prices are this share of
#: the best Lagrangian bound's prices plus the rest of the LP's duals (0: the LP's duals
#: alone).
SMOOTHING = 0.5
#: With a time limit, the incumbent is polished once the root (its column generation, ng
#: growth, cuts) has taken this share of the limit (long routes: it may never converge).
POLISH_AT = 0.25
#: With a time limit, the dive from the root's LP that comes before the polish may take this
#: share of it.
DIVE_SHARE = 0.1
#: Splits strong branching compares at a node (of the first branching rule that applies,
#: the most fractional quantities; 1: no strong branching, the most fractional is the split).
STRONG_BRANCHING_CANDIDATES = 5
#: Simplex iterations at most per child LP of strong branching, from the parent's basis.
STRONG_BRANCHING_ITERATIONS = 60


def seconds_until(deadline: float) -> float | None:
    """The seconds from now to ``deadline`` (a ``time.perf_counter()`` value) as a HiGHS time
    limit: None for ``math.inf``."""
    return None if math.isinf(deadline) else deadline - time.perf_counter()


class Clock:
    """Elapsed time, the time limit, and the seconds charged to each phase."""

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

    def seconds_left(self) -> float | None:
        """:meth:`remaining` as a HiGHS time limit: None without a time limit."""
        return None if self.limit is None else self.remaining()

    def expired(self) -> bool:
        return self.remaining() <= 0

    def packing_seconds(self) -> float | None:
        """HiGHS time for a heuristic set-packing MIP: what is left, at most
        :data:`COLUMN_MIP_SECONDS`; None (HiGHS node limits only) without a time limit."""
        if self.limit is None:
            return None
        return max(0.01, min(self.remaining(), COLUMN_MIP_SECONDS))

    def phase(self, name: str) -> None:
        """Charge the time since the last call to phase ``name``."""
        now = time.perf_counter()
        self.phases[name] = round(self.phases.get(name, 0.0) + now - self._mark, 4)
        self._mark = now


class Problem:
    """The instance seen by speed class: pricers, copies, UAV indices; ``threads`` as
    :class:`.pricing.ClassPricer` takes it."""

    def __init__(self, instance: Instance, threads: int = 1) -> None:
        n = instance.n
        self.instance = instance
        self.classes = instance.speed_classes()
        self.copies = [len(uavs) for _, uavs in self.classes]
        self.pricers: list[ClassPricer] = []
        limit = instance.build_limit
        for _, uavs in self.classes:
            travel = instance.leg_times(uavs[0])
            end_leg = travel[: n + 1, n + 1] if instance.end is not None else np.zeros(n + 1)
            reachable = np.concatenate([[False], instance.reachable[uavs[0]]])
            self.pricers.append(ClassPricer(travel[: n + 1, : n + 1],
                                            instance.service_with_depot[: n + 1], reachable,
                                            limit, end_leg, threads))
        self.rewards = np.asarray(instance.reward, dtype=np.float64)

    def columns_of(self, plan: Plan) -> list[Column]:
        return plan_columns(plan, self.instance.uav_class)

    def plan_of(self, columns: Sequence[Column]) -> Plan:
        """Routes assigned to the actual UAVs of their class, in class order."""
        routes: list[tuple[int, ...]] = [()] * self.instance.num_uavs
        used = [0] * len(self.classes)
        for cls, route in columns:
            routes[self.classes[cls][1][used[cls]]] = tuple(route)
            used[cls] += 1
        return Plan(routes)


class Incumbent:
    """The best plan so far; every plan is judged by the evaluator."""

    def __init__(self, instance: Instance, clock: Clock) -> None:
        self.instance = instance
        self.clock = clock
        self.plan = Plan.empty(instance.num_uavs)
        self.reward = 0.0
        self.history: list[list[float]] = []

    def offer(self, plan: Plan | None) -> bool:
        """Keep ``plan`` if it is feasible and better; True if it was kept."""
        if plan is None:
            return False
        evaluation = evaluate(self.instance, plan)
        if evaluation.feasible and evaluation.reward > self.reward + 1e-9:
            self.plan, self.reward = plan, evaluation.reward
            self.history.append([round(self.clock.elapsed(), 4), evaluation.reward])
            return True
        return False


@dataclass
class Pricing:
    """One pricing round: the routes found (class, route), whether every class
    was priced ``exact``ly and ``bounded`` (exactly or by the relaxed pricing), and by
    class ``gains``, an upper bound on every route's reduced profit where bounded."""

    routes: list[Column]
    exact: bool
    bounded: bool
    gains: np.ndarray


@dataclass
class NodeResult:
    """What column generation found at a node: ``bound`` valid for the node, ``lp`` the last
    LP optimum; ``converged`` when the LP optimum is proven (with integer rewards: its value
    rounded down to the reward unit, when the Lagrangian bound and the last LP's value round
    to the same), False when the Lagrangian bound pruned the node first. A converged result
    has ``prices`` at which every route's reduced profit is bounded so that the Lagrangian
    bound is at most ``price_bound``: the LP's duals when exact pricing found nothing there,
    or the smoothing center when its bound met (or rounds as) the LP value (enumeration
    needs such prices; the LP's own duals may then still price some route positively)."""

    bound: float
    lp: LPSolution
    converged: bool
    prices: Duals | None = None
    price_bound: float = math.inf
    settled: bool = False  # converged by rounding: the LP optimum itself is not proven


#: The kinds of pricing call ``stats`` counts: heuristic (dominance on time and profit only),
#: exact, and relaxed (the memory-of-one bound that replaces an exact call the clock stopped).
PRICING_KINDS = ("heuristic", "exact", "relaxed")


def search_stats() -> dict:
    """The search's figures for ``Result.stats``, before any search."""
    return {"cg_iterations": 0, "nodes": 0, "cuts": 0, "enumerated_routes": 0,
            "root_bound": None, "max_depth": 0, "mispricings": 0, "ng_growth_rounds": 0,
            "branch_class": 0, "branch_target": 0, "branch_target_class": 0, "branch_arc": 0,
            "strong_branching_lps": 0, "fixed_arcs": 0, "serve_all": None, "dives": 0,
            **{f"{kind}_pricing_calls": 0 for kind in PRICING_KINDS},
            **{f"{kind}_pricing_seconds": 0.0 for kind in PRICING_KINDS}}


@dataclass(frozen=True)
class Settings:
    """The tuning knobs a user may change (see :func:`etop.models.route_exact.solve_exact`)."""

    max_enumerated_routes: int
    max_labels: int
    max_nodes: int
    columns_per_class: int
    cuts: bool


class PendingPlan(Protocol):
    """A plan being searched for elsewhere (in a child process): :meth:`BranchAndPrice.run`
    takes it between nodes once it is ``done``."""

    #: Where the search runs: "child" (a child process) or "process" (this one, done).
    where: str

    def done(self) -> bool: ...

    def plan(self) -> Plan | None:
        """The plan found (None: none), once done."""

    def stop(self) -> None:
        """End the search (its plan is then None)."""


class BranchAndPrice:
    """One solve: the master, the tree, the incumbent, the figures for ``stats``."""

    def __init__(self, problem: Problem, incumbent: Incumbent, clock: Clock,
                 settings: Settings,
                 polish: Callable[[Plan], Plan | None] | None = None,
                 serve_all: Callable[[], PendingPlan] | None = None) -> None:
        """``polish`` improves a plan (a heuristic warm-started from it); it is asked once,
        for the incumbent: when the root's LP is not closed by its own bound, or with a time
        limit when the root's column generation reaches :data:`POLISH_AT` of it.
        ``serve_all`` starts a search for a plan serving every reachable target; it is
        asked once, before ``polish``, when the root's bound rounds to the reachable reward
        (then only such a plan closes the tree). Its plan is taken between nodes, once
        found; the search is stopped when the tree ends first."""
        self.polish = polish
        self.polished = False  # the dive and the polish come once
        self.serve_all = serve_all
        self.pending: PendingPlan | None = None  # the serve-all search, while it runs
        self.problem = problem
        self.incumbent = incumbent
        self.clock = clock
        self.settings = settings
        self.unit = problem.instance.reward_unit  # 0.0: rewards are not integers
        self.master = RouteMaster(problem.rewards, problem.copies)
        for c, pricer in enumerate(problem.pricers):
            for target in np.flatnonzero(pricer.reachable):
                self.master.add(c, (int(target),))
        self.add_plan_columns(incumbent.plan)
        self.stats = search_stats()
        self.unresolved: list[float] = []  # bounds of nodes a label limit left open
        self.node_bound = math.inf  # the best bound column generation found for its node
        self.root_enumerated = False  # the root's enumeration closed the tree
        self.root_converged = False  # the root's first column generation proved its LP
        self.failed_enumeration_gap = math.inf
        self.last_column_mip = math.inf if clock.limit is None else 0.0
        self.fixing_prices: tuple[Duals, float] | None = None  # the root's, once solved
        self.fixed_for = -math.inf  # the incumbent's reward at the last arc fixing

    # ---- helpers ---------------------------------------------------------------------------
    def add_plan_columns(self, plan: Plan) -> None:
        known = len(self.master.columns)
        for cls, route in self.problem.columns_of(plan):
            self.master.add(cls, route)
        self.retire_columns_on_fixed_arcs(known)

    def retire_columns_on_fixed_arcs(self, first: int = 0) -> None:
        """Retire the master's columns from index ``first`` on that use an arc fixing
        removed."""
        pricers = self.problem.pricers
        for p in range(first, len(self.master.columns)):
            cls, route = self.master.columns[p]
            if not self.master.retired[p] and not pricers[cls].allows_route(route):
                self.master.retired[p] = True

    def polish_incumbent(self, phase: str) -> None:
        """The first time only: dive from the root's LP (:func:`.diving.dive`), then ask
        ``polish`` for a better incumbent than the best of the two; the time before is
        charged to ``phase``."""
        if self.polished or self.clock.expired():
            return
        self.polished = True
        self.clock.phase(phase)
        self.offer(self.dive_from_root())
        self.clock.phase("dive")
        if self.polish is not None and not self.clock.expired():
            self.offer(self.polish(self.incumbent.plan))
            self.clock.phase("incumbent")

    def dive_from_root(self) -> Plan | None:
        """A dive from the root's current LP optimum, given :data:`DIVE_SHARE` of the time
        limit (iteration limits only without one); None when the LP found no optimum. The
        master ends at the root's LP optimum again, from its basis before the dive (the
        tree's children and strong branching start from that basis). The two root LP solves,
        before and after, are outside the share (after a converged root they take a few
        simplex iterations; during its column generation the dive's columns may improve
        the LP)."""
        root = Node.root(self.problem.instance.n, self.problem.copies, math.inf)
        self.set_master_to(root)
        lp = self.master.solve(self.clock.seconds_left())
        if lp is None:
            return None
        basis = self.master.basis()
        deadline = self.clock.deadline
        if self.clock.limit is not None:
            deadline = min(deadline, time.perf_counter() + DIVE_SHARE * self.clock.limit)
        self.stats["dives"] += 1
        columns = dive(self, root, lp, deadline)
        self.master.start_from(basis)
        self.master.solve(self.clock.seconds_left())
        return self.problem.plan_of(columns)

    def serve_all_if_bound_is_total(self, bound: float) -> None:
        """Start ``serve_all``'s search, the first time only, when ``bound`` (the root's)
        rounds to the reachable reward and ``bound`` does not prune the root; the time it
        takes here is charged to ``incumbent``."""
        reachable = self.problem.instance.reachable_reward
        if (self.serve_all is None or self.clock.expired()
                or self.rounded(bound) < max(reachable - 1e-9, self.cutoff())):
            return
        serve_all, self.serve_all = self.serve_all, None
        self.clock.phase("root_column_generation")
        self.pending = serve_all()
        self.stats["serve_all"] = self.pending.where
        self.take_pending_plan()
        self.clock.phase("incumbent")

    def take_pending_plan(self) -> None:
        """Offer the serve-all search's plan once it is done."""
        if self.pending is not None and self.pending.done():
            pending, self.pending = self.pending, None
            self.offer(pending.plan())

    def polish_if_due(self, phase: str) -> None:
        """Polish when the root has taken :data:`POLISH_AT` of the time limit (never without
        one). Called between the root's steps, outside any budgeted column generation: the
        polish's time is not taken from a strengthening round's budget."""
        if self.clock.limit is not None and self.clock.elapsed() >= POLISH_AT * self.clock.limit:
            self.polish_incumbent(phase)

    def set_master_to(self, node: Node) -> None:
        """The master's row bounds and enabled columns as ``node`` decides them."""
        master = self.master
        master.set_rows(node.served.astype(np.float64), node.class_lower, node.class_upper)
        master.set_columns(node.allows(master.columns, master.visits, master.arcs))

    def offer(self, plan: Plan | None) -> None:
        """Give ``plan`` to the incumbent; a new incumbent's routes join the master."""
        if self.incumbent.offer(plan):
            self.add_plan_columns(self.incumbent.plan)

    def cutoff(self) -> float:
        """A node whose bound is at most this cannot hold a better plan."""
        best = self.incumbent.reward
        return best + self.unit - BOUND_EPS if self.unit else best + BOUND_EPS

    def rounded(self, value: float) -> float:
        """A bound rounded down to a multiple of the reward unit (when rewards are integers:
        every plan's reward is one)."""
        if not self.unit:
            return value + BOUND_EPS
        return self.unit * math.floor((value + BOUND_EPS) / self.unit)

    def _values(self, duals: Duals) -> np.ndarray:
        return np.concatenate([[0.0], self.problem.rewards - duals.pi])

    def _cut_view(self, duals: Duals) -> Cuts:
        # A cut whose price is zero changes no route's value: the labelling skips it.
        active = np.flatnonzero(duals.sigma > BOUND_EPS)
        return Cuts.build(self.problem.instance.n, [self.master.triples[s] for s in active],
                          duals.sigma[active], [self.master.cut_memory[s] for s in active])

    # ---- column generation ---------------------------------------------------------------
    def restrictions(self, node: Node) -> list[Restriction]:
        """The pricing restriction of each class at ``node``."""
        return [node.restriction(c, pricer.reachable, pricer.travel)
                for c, pricer in enumerate(self.problem.pricers)]

    def guiding_lp(self, node: Node, deadline: float, iterations: int) -> LPSolution | None:
        """The LP of ``node`` by column generation that keeps no bound, for a heuristic to
        follow (:func:`.diving.dive`): heuristic pricing, and exact pricing when that finds
        no improving route, at most ``iterations`` LP solves or until ``deadline``. None
        when there was no time for one LP."""
        self.set_master_to(node)
        restrictions = self.restrictions(node)
        lp = None
        for _ in range(iterations):
            if time.perf_counter() >= deadline:
                break
            solved = self.master.solve(seconds_until(deadline))
            if solved is None:
                break
            lp = solved
            improving = 0
            for heuristic in (True, False):
                priced = self.price(node, restrictions, lp.duals, heuristic, deadline,
                                    deadline)
                improving = self.add_improving(priced.routes, lp.duals)
                if improving or time.perf_counter() >= deadline:
                    break
            if not improving:
                break
        return lp

    def add_improving(self, routes: Sequence[Column], duals: Duals) -> int:
        """Add the new ``routes`` to the master; returns how many of them improve the LP
        whose ``duals`` priced them."""
        master = self.master
        return sum(master.reduced_profit(c, route, duals) > PRICING_EPS
                   for c, route in routes if master.add(c, route))

    def count_pricing(self, kind: str, started: float) -> float:
        """Count one pricing call of ``kind`` (one class) begun at ``started``
        (``perf_counter``) in ``stats``; returns the time now."""
        now = time.perf_counter()
        self.stats[f"{kind}_pricing_calls"] += 1
        self.stats[f"{kind}_pricing_seconds"] = round(
            self.stats[f"{kind}_pricing_seconds"] + now - started, 4)
        return now

    def price(self, node: Node, restrictions: Sequence, duals: Duals, heuristic: bool,
              deadline: float, call_deadline: float) -> Pricing:
        """Price every class the node allows at ``duals``; an exact call stops at
        ``call_deadline`` and is then replaced by the relaxed pricing's bound (until
        ``deadline``)."""
        values = self._values(duals)
        cuts = self._cut_view(duals)
        result = Pricing([], True, True, np.zeros(len(self.problem.pricers)))
        for c, pricer in enumerate(self.problem.pricers):
            if node.class_upper[c] < 0.5:  # the node allows the class no route
                continue
            started = time.perf_counter()
            found_exact, gain, routes = pricer.price(
                values, duals.mu[c], eps=PRICING_EPS, restriction=restrictions[c], cuts=cuts,
                heuristic=heuristic,
                max_labels=HEURISTIC_LABELS if heuristic else self.settings.max_labels,
                max_columns=self.settings.columns_per_class,
                deadline=min(deadline, call_deadline))
            started = self.count_pricing("heuristic" if heuristic else "exact", started)
            # (every priced route obeys the node: the restriction is the node's graph)
            result.routes.extend((c, route) for route in routes)
            if not heuristic and not found_exact:
                found_bound, gain, _ = pricer.price(
                    values, duals.mu[c], eps=PRICING_EPS, restriction=restrictions[c],
                    cuts=cuts, relaxed=True, max_labels=self.settings.max_labels,
                    max_columns=1, deadline=deadline)
                self.count_pricing("relaxed", started)
                result.bounded &= found_bound
            result.exact &= found_exact and not heuristic
            result.gains[c] = gain
        return result

    def column_generation(self, node: Node, deadline: float = math.inf, settle: bool = True,
                          may_polish: bool = False) -> NodeResult | None:
        """:meth:`_column_generation`; a result's bound, valid for the node, also tightens
        ``node.bound``, so a later step the clock stops (an ng growth or cut round at the
        root) keeps it."""
        result = self._column_generation(node, deadline, settle, may_polish)
        if result is not None:
            node.bound = min(node.bound, result.bound)
        return result

    def _column_generation(self, node: Node, deadline: float, settle: bool,
                           may_polish: bool) -> NodeResult | None:
        """Solve the node's LP; None when the clock, ``deadline`` (a ``perf_counter`` value)
        or a label limit stopped the pricing. ``settle``: with integer rewards, stop as soon
        as the LP optimum's rounded value is known (see below); ``may_polish``: the
        incumbent's polish may come during this call when it is due (:meth:`polish_if_due`).

        At the root, pricing is stabilised by smoothing (Wentges 1997): it prices at
        ``SMOOTHING x center + (1 - SMOOTHING) x the LP's duals``, the center being the
        prices of the best Lagrangian bound so far; when that finds no route improving the
        LP (a mispricing) the round prices again at the LP's duals. Column generation ends when
        exact pricing at the LP's duals finds nothing, or when the best Lagrangian bound
        meets the LP value, or (``settle``, integer rewards) rounds down to the same multiple
        of the reward unit as the LP value. (At other nodes smoothing made the trees slower:
        the parent's columns leave their LPs close to optimal, and mispricings double the
        pricing. After the root's cut rounds begin it is off too: the LP is then near its
        optimum, and a center moving half-way each round took an exact round for every
        halving of the remaining gain.)"""
        deadline = min(deadline, self.clock.deadline)
        master = self.master
        self.set_master_to(node)
        if node.basis is not None:
            self.master.start_from(node.basis)
            node.basis = None  # (only the first LP starts there; the memory goes)
        restrictions = self.restrictions(node)
        self.node_bound = bound = node.bound
        center: Duals | None = None  # the prices of the best Lagrangian bound so far
        center_bound = math.inf
        # routes priced below PRICING_EPS may still improve the LP by that much
        slack = PRICING_EPS * float(node.class_upper.sum()) + BOUND_EPS
        since_exact = 0  # heuristic rounds since the last exact one
        root = node.depth == 0
        smoothing = SMOOTHING if root and not self.master.triples else 0.0
        exact_every = ROOT_EXACT_PRICING_EVERY if root else EXACT_PRICING_EVERY
        while True:
            heuristic = since_exact < exact_every
            if time.perf_counter() >= deadline:
                return None
            if may_polish:
                self.polish_if_due("root_column_generation")
            self.stats["cg_iterations"] += 1
            lp = master.solve(seconds_until(deadline))
            if lp is None:
                return None
            rmp = lp.duals
            points = [rmp]  # the second after a mispricing
            if center is not None and smoothing:
                points.insert(0, center.toward(rmp, smoothing))
            for point in points:
                at_lp = point is rmp
                # With a time limit one exact call may not take all of it: a relaxed pricing
                # still bounds the class when it runs over.
                call_deadline = deadline
                if not heuristic and math.isfinite(deadline):
                    left = deadline - time.perf_counter()
                    call_deadline = time.perf_counter() + max(EXACT_CALL_SECONDS,
                                                              EXACT_CALL_SHARE * left)
                priced = self.price(node, restrictions, point, heuristic, deadline,
                                    call_deadline)
                # New routes that improve the LP. A known one cannot: the LP is optimal over
                # the node's enabled columns, and pricing obeys the node and the grown
                # neighbourhoods, so it never returns a disabled or retired column.
                improving = self.add_improving(priced.routes, rmp)
                if priced.bounded and not heuristic:
                    lagrangian = master.lagrangian_bound(point, priced.gains)
                    if lagrangian < center_bound:
                        center, center_bound = point, lagrangian
                    self.node_bound = bound = min(bound, lagrangian + BOUND_EPS)
                if improving or time.perf_counter() >= deadline:
                    break
                self.stats["mispricings"] += not at_lp
            since_exact = since_exact + 1 if heuristic else 0
            if self.rounded(bound) < self.cutoff():
                return NodeResult(bound, lp, False)
            if center_bound <= lp.value + slack:  # the LP optimum is proven
                return NodeResult(min(bound, lp.value + slack), lp, True, center,
                                  center_bound + BOUND_EPS)
            if (settle and self.unit and center_bound < math.inf
                    and self.rounded(center_bound) <= self.rounded(lp.value)):
                # The LP optimum lies between the two, so its rounded value is known: the
                # rounds of a degenerate tail would not change the node's bound.
                return NodeResult(bound, lp, True, center, center_bound + BOUND_EPS, True)
            if improving:
                continue
            if not at_lp:
                return None  # the deadline came before the LP's duals were priced
            if heuristic:
                since_exact = exact_every
                continue
            if not priced.exact:  # a label limit or the deadline stopped the exact pricing
                now = time.perf_counter()
                if priced.bounded and call_deadline <= now < deadline:
                    continue  # the relaxed bound holds; the call's budget ran out: try again
                return None  # (a label limit would stop the same call again)
            return NodeResult(min(bound, lp.value + slack), lp, True, rmp, lp.value + slack)

    # ---- root-only strengthening ----------------------------------------------------------
    def grow_ng(self, lp: LPSolution) -> bool:
        """Forbid the cycles of the LP optimum's ng-routes (with a time limit only where
        they carry at least :data:`NG_GROWTH_MIN_SHARE` of its route weight); True if a
        neighbourhood grew."""
        support = np.flatnonzero(lp.z > FRACTIONAL)
        cyclic = support[~np.asarray(self.master.elementary, dtype=np.bool_)[support]]
        if (self.clock.limit is not None
                and lp.z[cyclic].sum() < NG_GROWTH_MIN_SHARE * lp.z[support].sum()):
            return False  # (without a time limit growth goes on: the LP over elementary routes)
        grown = False
        for p in cyclic:
            cls, route = self.master.columns[p]
            grown |= self.problem.pricers[cls].forbid_cycle(route)
        if grown:  # the routes the grown neighbourhoods forbid leave the master
            for p, (cls, route) in enumerate(self.master.columns):
                if (not self.master.elementary[p]
                        and not self.problem.pricers[cls].is_ng_route(route)):
                    self.master.retired[p] = True
        return grown

    def add_cuts(self, lp: LPSolution) -> int:
        room = MAX_CUTS - len(self.master.triples)
        if room <= 0:
            return 0
        cuts = violated_cuts(self.master.columns, lp.z, limit=min(room, CUTS_PER_ROUND),
                             known=set(self.master.triples))
        for triple, memory in cuts:
            self.master.add_cut(triple, memory)
        self.stats["cuts"] = len(self.master.triples)
        return len(cuts)

    def strengthening_budget(self, factor: float) -> float:
        """Seconds the column generation after ng growth rounds (``factor``
        :data:`NG_GROWTH_TIME_FACTOR`) or after cut rounds (:data:`CUT_TIME_FACTOR`) may take
        in all: ``factor`` times everything before them, at least CUT_MIN_SECONDS; unlimited
        without a time limit, so that the solver stays deterministic. (Grown neighbourhoods
        and cut duals weaken the dominance: the pricing can become much slower.)"""
        if self.clock.limit is None:
            return math.inf
        return max(CUT_MIN_SECONDS, factor * self.clock.elapsed())

    def forbid_cycles(self, node: Node, result: NodeResult) -> NodeResult | None:
        """While the node's LP optimum uses ng-routes with cycles, grow the neighbourhoods
        along them and solve the LP again (at most :data:`NG_ROUNDS` times; with a time
        limit while cycles carry :data:`NG_GROWTH_MIN_SHARE` of its weight, within a budget of
        :data:`NG_GROWTH_TIME_FACTOR` times the time before: a round that runs over is
        undone)."""
        budget = self.strengthening_budget(NG_GROWTH_TIME_FACTOR)
        for _ in range(NG_ROUNDS):
            saved = ([pricer.ng.copy() for pricer in self.problem.pricers],
                     [pricer.ng_size.copy() for pricer in self.problem.pricers],
                     list(self.master.retired))
            if not result.converged or not self.grow_ng(result.lp):
                break
            self.polish_if_due("root_column_generation")
            started = time.perf_counter()
            grown = self.column_generation(node, deadline=started + budget)
            budget -= time.perf_counter() - started
            if grown is None:
                if self.clock.expired():
                    return None
                # Smaller neighbourhoods allow every route found since: undo and resume.
                for pricer, ng, size in zip(self.problem.pricers, saved[0], saved[1],
                                            strict=True):
                    pricer.ng, pricer.ng_size = ng, size
                self.master.retired[:len(saved[2])] = saved[2]
                return self.column_generation(node, may_polish=True)
            self.stats["ng_growth_rounds"] += 1
            result = grown
        return result

    def strengthen_root(self, root: Node, result: NodeResult) -> NodeResult | None:
        """Subset-row cuts at the root, each round followed by column generation."""
        self.stats["lp_bound"] = round(result.bound, 6)
        if not self.settings.cuts:
            return result
        self.clock.phase("root_column_generation")
        budget = self.strengthening_budget(CUT_TIME_FACTOR)
        for _ in range(CUT_ROUNDS):
            if not result.converged or self.rounded(result.bound) < self.cutoff():
                break
            before = result
            added = self.add_cuts(result.lp)
            if not added:
                break
            self.polish_if_due("cuts")
            started = time.perf_counter()
            result = self.column_generation(root, deadline=started + budget)
            budget -= time.perf_counter() - started
            self.clock.phase("cuts")
            if result is None and self.clock.expired():
                return None
            if result is None:
                # The round was too slow: its cuts would slow every later pricing as much.
                # Without them the previous LP optimum holds again.
                self.master.remove_cuts(added)
                self.stats["cuts"] = len(self.master.triples)
                result = self.column_generation(root, may_polish=True)
                break
            if (self.rounded(result.bound) >= self.rounded(before.bound)
                    and result.lp.value >= before.lp.value - BOUND_EPS):
                # No progress (neither the rounded bound nor the LP value fell; a settled
                # bound may stay within its unit while the LP falls): separation stops, the
                # cuts stay (even without moving the root bound they often shorten the tree).
                break
        return result

    # ---- incumbents -----------------------------------------------------------------------
    def column_mip(self) -> None:
        """The set-packing MIP over the elementary columns generated so far."""
        if self.clock.expired():
            return
        self.pack([column for column, elementary in zip(self.master.columns,
                                                         self.master.elementary, strict=True)
                   if elementary])
        if self.clock.limit is not None:  # (without one the solver stays deterministic)
            self.last_column_mip = self.clock.elapsed()

    def pack(self, columns: list[Column]) -> None:
        """Offer the plan of a set-packing MIP over ``columns``, run as a heuristic (at most
        :data:`COLUMN_MIP_SECONDS` or :data:`COLUMN_MIP_NODES`), started from the
        incumbent's routes."""
        _, _, chosen = solve_packing(self.problem.rewards, self.problem.copies, columns,
                                     time_limit=self.clock.packing_seconds(),
                                     max_nodes=COLUMN_MIP_NODES,
                                     incumbent=self.problem.columns_of(self.incumbent.plan))
        self.offer(self.problem.plan_of(chosen))

    def integral_plan(self, lp: LPSolution) -> Plan | None:
        """The LP optimum as a plan when it is integral (and needs no artificial)."""
        z = lp.z
        used = np.flatnonzero(z > FRACTIONAL)
        if lp.artificial > FRACTIONAL or np.any(np.abs(z[used] - 1.0) > FRACTIONAL):
            return None
        columns = [self.master.columns[p] for p in used]
        if not all(self.master.elementary[p] for p in used):
            return None
        return self.problem.plan_of(columns)

    # ---- reduced-cost arc fixing ----------------------------------------------------------
    def fix_arcs(self) -> None:
        """Remove the arcs no route of a plan better than the incumbent can use, at the
        root's prices (see :meth:`enumerate_node` for the threshold), unless the incumbent has
        not improved since the last time. Valid in the whole tree: the nodes only restrict
        the root's problem. The columns that use a removed arc leave the master."""
        if self.fixing_prices is None or self.incumbent.reward <= self.fixed_for:
            return
        self.fixed_for = self.incumbent.reward
        prices, price_bound = self.fixing_prices
        threshold = self.cutoff() - price_bound - BOUND_EPS
        values = self._values(prices)
        removed = 0
        for c, pricer in enumerate(self.problem.pricers):
            if self.clock.expired():
                break
            removed += pricer.fix_arcs(
                values, prices.mu[c], threshold, deadline=self.clock.deadline,
                max_labels=min(self.settings.max_labels, FIXING_LABELS)) or 0
        if removed:
            self.retire_columns_on_fixed_arcs()
        self.stats["fixed_arcs"] = sum(pricer.fixed_arcs for pricer in self.problem.pricers)
        self.clock.phase("arc_fixing")

    # ---- enumeration ----------------------------------------------------------------------
    def enumerate_node(self, node: Node, result: NodeResult, label_cap: int) -> bool | None:
        """Enumerate the routes that could beat the incumbent at ``node`` and pack them: True
        when that closes the node, None when a limit stopped it."""
        # A route of a plan worth the cutoff has reduced profit at least cutoff - L(y) at any
        # prices y (L the Lagrangian bound at y: the plan's other routes gain at most the
        # rest of it).
        prices = result.prices
        threshold = self.cutoff() - result.price_bound - BOUND_EPS
        values = self._values(prices)
        cuts = self._cut_view(prices)
        pool: list[Column] = []
        cap = self.settings.max_enumerated_routes
        truncated = False
        for c, pricer in enumerate(self.problem.pricers):
            restriction = node.restriction(c, pricer.reachable, pricer.travel)
            complete, routes, truncated = pricer.enumerate(
                values, prices.mu[c], threshold, restriction=restriction, cuts=cuts,
                max_labels=label_cap, max_routes=cap, deadline=self.clock.deadline)
            pool.extend((c, route) for route in routes)
            self.stats["enumerated_routes"] = max(self.stats["enumerated_routes"], len(pool))
            if not complete or self.clock.expired():
                return None
            if truncated:
                break
        if truncated or len(pool) > cap:
            self.pack_best_routes(pool, values, prices.mu)
            return None
        proven, chosen = self.prove_packing(pool)
        self.offer(self.problem.plan_of(chosen))
        return proven or None

    def prove_packing(self, pool: list[Column]) -> tuple[bool, list[Column]]:
        """The set-packing MIP over an enumerated ``pool``: ``(proven, chosen columns)``.
        Presolved whatever the pool's size under a time limit (see ``solve_packing``); without
        one, as ``solve_packing`` does by default, so that the plan does not depend on the
        clock."""
        if self.clock.limit is None:
            proven, _, chosen = solve_packing(self.problem.rewards, self.problem.copies, pool)
        else:
            proven, _, chosen = solve_packing(self.problem.rewards, self.problem.copies, pool,
                                              presolve=True,
                                              time_limit=max(0.01, self.clock.remaining()))
        return proven, chosen

    def pack_best_routes(self, pool: list[Column], values: np.ndarray,
                         mu: np.ndarray) -> None:
        """A primal heuristic for a pool too large to prove anything: the set-packing MIP over
        its ``max_enumerated_routes`` routes of largest reduced profit (cut duals left out)."""
        if self.clock.expired() or not self.settings.max_enumerated_routes:
            return
        gains = np.array([values[list(route)].sum() - mu[c] for c, route in pool])
        keep = np.argsort(-gains, kind="mergesort")[: self.settings.max_enumerated_routes]
        self.pack([pool[p] for p in keep])

    # ---- the tree -------------------------------------------------------------------------
    def run(self, upper_bound: float) -> tuple[str, float]:
        """Search the tree; returns ``(outcome, bound)`` with outcome ``optimal`` (tree
        closed), ``time_limit`` or ``limit`` (a node or label limit left nodes open) and a
        bound valid for the whole instance."""
        try:
            return self._search(upper_bound)
        finally:
            self.take_pending_plan()  # (one that came during the last node still counts)
            if self.pending is not None:
                self.pending.stop()

    def _search(self, upper_bound: float) -> tuple[str, float]:
        root = Node.root(self.problem.instance.n, self.problem.copies, upper_bound)
        # best bound first; among equal bounds the deepest (a dive towards a plan)
        heap: list[tuple[float, int, int, Node]] = [(-upper_bound, 0, 0, root)]
        serial = 1
        while heap:
            self.take_pending_plan()
            if self.clock.expired():
                return "time_limit", self._bound(heap)
            if self.stats["nodes"] >= self.settings.max_nodes:
                return "limit", self._bound(heap)
            *_, node = heapq.heappop(heap)
            if self.rounded(node.bound) < self.cutoff():
                continue
            self.fix_arcs()
            self.stats["nodes"] += 1
            self.stats["max_depth"] = max(self.stats["max_depth"], node.depth)
            children = self.process(node)
            if children is None:  # stopped before the node's LP was proven
                self.unresolved.append(node.bound)
                if self.clock.expired():
                    return "time_limit", self._bound(heap)
                continue
            for child in children:
                heapq.heappush(heap, (-self.rounded(child.bound), -child.depth, serial, child))
                serial += 1
        if self.unresolved:
            return "limit", self._bound(heap)
        return "optimal", self.incumbent.reward

    def _bound(self, heap: list[tuple[float, int, int, Node]]) -> float:
        open_bounds = [entry[-1].bound for entry in heap] + self.unresolved
        best = max(open_bounds, default=-math.inf)
        return max(self.incumbent.reward, self.rounded(best))

    def process(self, node: Node) -> list[Node] | None:
        """Solve a node: [] when it is closed, its children when it is split, None when a
        limit stopped its column generation."""
        is_root = node.depth == 0
        result = self.column_generation(node, may_polish=is_root)
        self.clock.phase("root_column_generation" if is_root else "tree")
        if result is not None and result.converged:
            self.root_converged |= is_root
        if result is not None and is_root:
            # (at the root only: grown neighbourhoods slow every later pricing, and at nodes
            # that cost more than the weaker bounds of their cycles; p3.2.p: 71 nodes and
            # proven in 20 s, 3 nodes with growth at nodes)
            result = self.forbid_cycles(node, result)
        if result is not None and is_root and result.converged:
            result = self.strengthen_root(node, result)
            self.clock.phase("root_column_generation")
        if result is None:  # stopped: what column generation bounded still holds
            node.bound = min(node.bound, self.node_bound)
            return None
        if is_root:
            self.stats["root_bound"] = round(result.bound, 6)
        plan = self.integral_plan(result.lp) if result.converged else None
        if plan is not None:
            self.incumbent.offer(plan)
            if self.incumbent.reward < self.rounded(result.lp.value) - 1e-9:
                plan = None  # the evaluator refused it: branch on

        # (the MIP's model is built outside HiGHS' clock: not too close to the deadline)
        if (is_root or self.stats["nodes"] % COLUMN_MIP_EVERY == 0
                or (self.clock.elapsed() >= self.last_column_mip + COLUMN_MIP_INTERVAL
                    and self.clock.remaining() > COLUMN_MIP_SECONDS)):
            self.column_mip()
            self.clock.phase("column_mip")
        if is_root and result.converged and plan is None:
            self.serve_all_if_bound_is_total(node.bound)
            if self.rounded(node.bound) >= self.cutoff():  # (the plan may have closed it)
                self.polish_incumbent("root_column_generation")
        if self.rounded(node.bound) < self.cutoff() or not result.converged or plan is not None:
            return []
        gap = result.lp.value - self.incumbent.reward
        if is_root or (gap <= ENUMERATION_GAP * max(node.bound, 1.0)
                       and gap <= 0.5 * self.failed_enumeration_gap):
            if result.settled:
                # Enumeration's threshold is cutoff - L(prices): a settled bound may lie up
                # to a unit above the LP optimum, which could multiply the routes listed.
                result = self.column_generation(node, settle=False)
                self.clock.phase("enumeration")
                if result is None:
                    node.bound = min(node.bound, self.node_bound)
                    return None
                if is_root:
                    self.stats["root_bound"] = round(node.bound, 6)
                if self.rounded(node.bound) < self.cutoff() or not result.converged:
                    return []
                gap = result.lp.value - self.incumbent.reward
            if is_root:
                self.fixing_prices = (result.prices, result.price_bound)
                self.fix_arcs()
            cap = (min(self.settings.max_labels, ROOT_ENUMERATION_LABELS) if is_root
                   else NODE_ENUMERATION_LABELS)
            closed = self.enumerate_node(node, result, cap)
            self.clock.phase("enumeration")
            if closed:
                self.root_enumerated = is_root
                return []
            self.failed_enumeration_gap = min(self.failed_enumeration_gap, gap)
            if self.rounded(node.bound) < self.cutoff():
                return []
        split = branch(node, self.master.columns, result.lp.z, self.problem.instance.n,
                       len(self.problem.copies), node.bound, STRONG_BRANCHING_CANDIDATES)
        if split is None:
            self.clock.phase("tree")
            self.unresolved.append(node.bound)
            return []
        rule, splits = split
        self.stats[f"branch_{rule}"] += 1
        basis = self.master.basis()
        children = self.strong_branching(splits, result.lp.value, basis)
        for child in children:
            child.basis = basis
        self.clock.phase("tree")
        return children

    def strong_branching(self, splits: list[list[Node]], parent_value: float,
                         basis: Basis) -> list[Node]:
        """The split whose children's LPs fall most, by the product of the two falls, each
        counted up to what prunes the child (the first split when there is one, or when
        the clock or HiGHS stops the choice). A child's LP is estimated over the columns at
        hand, without pricing, in a capped number of simplex iterations from the parent's
        ``basis`` (:meth:`restricted_lp_value`): an estimate for the choice only, never a
        bound."""
        if len(splits) == 1:
            return splits[0]
        enough = max(parent_value - self.cutoff(), 0.0) + BOUND_EPS
        best, best_score = splits[0], -1.0
        for children in splits:
            score = 1.0
            for child in children:
                value = self.restricted_lp_value(child, basis)
                if value is None:  # the clock (or HiGHS failed): keep the best split so far
                    return best
                self.stats["strong_branching_lps"] += 1
                score *= min(max(parent_value - value, 0.0), enough) + BOUND_EPS
            if score > best_score:
                best, best_score = children, score
        return best

    def restricted_lp_value(self, node: Node, basis: Basis) -> float | None:
        """An estimate of the master LP's value at ``node`` over the columns generated so
        far: at most :data:`STRONG_BRANCHING_ITERATIONS` simplex iterations from the
        parent's ``basis``, artificials' penalties counted (a node the columns cannot
        serve scores as pruned once the penalty shows within the cap); neither an upper nor
        a lower bound in general. None when the clock stopped it or HiGHS found no value.
        Leaves the master set to ``node`` (every node's column generation sets its own rows
        and columns first)."""
        if self.clock.expired():
            return None
        self.set_master_to(node)
        self.master.start_from(basis)
        return self.master.estimate(self.clock.seconds_left(), STRONG_BRANCHING_ITERATIONS)
