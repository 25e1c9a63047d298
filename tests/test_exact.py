"""The route-based exact solver against the brute-force oracle, and each of its proof paths."""

from __future__ import annotations

import functools
import itertools
import math
import os
import time

import highspy
import numpy as np
import pytest
from oracle import (
    _fastest_orders,
    brute_force_optimum,
    feasible_orders,
    random_tiny_instance,
    with_end_point,
)

import etop
from etop import EtopError, Instance, evaluate
from etop.evaluate import route_time

QUICK = {"incumbent_iterations": 200}
#: Instances whose root column generation settles (stops by rounding) before the LP optimum.
SETTLING = ("small-07", "medium-tight-04", "p3.2.h")


def _check(instance: Instance, result: etop.Result) -> None:
    """Every returned plan is feasible for the evaluator and below the reported bound."""
    evaluation = evaluate(instance, result.plan)
    assert evaluation.feasible, evaluation.violations
    assert evaluation.reward == result.reward
    assert result.bound is not None and result.bound >= result.reward - 1e-9
    for key in ("bound_source", "lp_bound", "root_bound", "gap", "columns", "enumerated_routes",
                "proof", "nodes", "cuts", "seconds_finish"):
        assert key in result.stats


@pytest.mark.parametrize("end_point", [False, True])
def test_agrees_with_brute_force_on_random_tiny_instances(end_point: bool) -> None:
    rng = np.random.default_rng(4 + end_point)
    proofs = set()
    for i in range(120 if not end_point else 60):
        instance = random_tiny_instance(rng, f"tiny-{i}")
        if end_point:
            instance = instance.replace(end=tuple(float(v) for v in rng.integers(-30, 31, 2)),
                                        tmax=instance.tmax * 1.5)
        optimum, _ = brute_force_optimum(instance)
        # Odd runs start from nothing, so column generation and enumeration do the work.
        params = QUICK if i % 2 == 0 else {"incumbent_method": "none"}
        result = etop.solve(instance, "exact", **params)
        _check(instance, result)
        assert result.status == "optimal", (i, result.stats)
        assert result.reward == pytest.approx(optimum), (i, result.stats)
        assert result.bound == pytest.approx(optimum)
        proofs.add(result.stats["proof"])
    assert {"collect_all", "floor_lp"} <= proofs


def _all_routes_lp(instance: Instance) -> float:
    """LP value of the set-packing master over every feasible route (one order per target
    set suffices: the column depends only on the set), by brute force."""
    n = instance.n
    limit = instance.tmax + instance.tolerance
    classes = instance.speed_classes()
    model = highspy.Highs()
    model.setOptionValue("output_flag", False)
    model.changeObjectiveSense(highspy.ObjSense.kMaximize)
    rows = n + len(classes)
    upper = np.array([1.0] * n + [float(len(uavs)) for _, uavs in classes])
    model.addRows(rows, np.full(rows, -highspy.kHighsInf), upper, 0,
                  np.zeros(rows, dtype=np.int32), np.array([], dtype=np.int32), np.array([]))
    for c, (_, uavs) in enumerate(classes):
        times, _ = _fastest_orders(instance, uavs[0])
        for mask in range(1, 1 << n):
            if times[mask] <= limit:
                members = [t for t in range(n) if mask >> t & 1]
                index = np.array(members + [n + c], dtype=np.int32)
                model.addCol(float(instance.reward[members].sum()), 0.0, highspy.kHighsInf,
                             index.size, index, np.ones(index.size))
    model.run()
    return float(model.getInfo().objective_function_value) if model.getNumCol() else 0.0


@pytest.mark.parametrize("seed", range(6))
def test_column_generation_lp_equals_the_lp_over_all_routes(seed: int) -> None:
    instance = etop.generate("small", seed, num_uavs=3, num_targets=10, map_size=1600)
    if seed % 2:
        instance = instance.replace(end=(150.0, -100.0))
    result = etop.solve(instance, "exact", incumbent_method="none")
    _check(instance, result)
    assert result.stats["bound_source"] in ("root_lp", "optimum")
    assert result.stats["lp_bound"] == pytest.approx(_all_routes_lp(instance), abs=1e-5)


@pytest.mark.parametrize("seed", range(3))
def test_lagrangian_bound_holds_at_any_prices(seed: int) -> None:
    # Smoothed pricing bounds the LP from prices that are no LP optimum: the bound must hold
    # at any prices (negative target prices included), and equal the LP value at the LP's
    # own duals.
    from etop.models.master import Duals, RouteMaster
    instance = etop.generate("small", seed, num_uavs=3, num_targets=8, map_size=1600)
    n, classes = instance.n, instance.speed_classes()
    master = RouteMaster(np.asarray(instance.reward, dtype=np.float64),
                         [len(uavs) for _, uavs in classes])
    for c, (_, uavs) in enumerate(classes):
        times, _ = _fastest_orders(instance, uavs[0])
        for mask in range(1, 1 << n):
            if times[mask] <= instance.build_limit:
                master.add(c, tuple(t + 1 for t in range(n) if mask >> t & 1))
    lp = master.solve()
    optimum = _all_routes_lp(instance)
    assert lp.value == pytest.approx(optimum, abs=1e-6)

    def gains(duals: Duals) -> np.ndarray:
        best = np.full(len(classes), -np.inf)
        for c, route in master.columns:
            best[c] = max(best[c], master.reduced_profit(c, route, duals))
        return best

    assert master.lagrangian_bound(lp.duals, gains(lp.duals)) == pytest.approx(optimum,
                                                                               abs=1e-6)
    rng = np.random.default_rng(seed)
    top = float(instance.reward.max())
    bounds = []
    for _ in range(40):
        prices = Duals(rng.uniform(-2.0, top, n), rng.uniform(-5.0, top, len(classes)),
                       np.zeros(0))
        prices = prices.toward(lp.duals, rng.random())
        bounds.append(master.lagrangian_bound(prices, gains(prices)))
    assert min(bounds) >= optimum - 1e-6
    assert max(bounds) > optimum + 1.0  # prices away from the optimum bound it loosely


def test_master_time_limit_counts_from_each_solve() -> None:
    # HiGHS measures its time limit against the run time summed over all runs of a model: a
    # master solved many times must still get the whole of a later, short time limit (before
    # the fix every solve failed once the LPs so far had taken longer than the time left).
    from etop.models.master import RouteMaster
    rng = np.random.default_rng(0)
    n = 60
    master = RouteMaster(rng.integers(1, 20, n).astype(np.float64), [3])
    for _ in range(600):
        master.add(0, tuple(int(t) for t in rng.choice(np.arange(1, n + 1), 8, replace=False)))
    solved = 0
    while master.model.getRunTime() < 0.5:
        master.model.clearSolver()  # each run from scratch, so the run time grows
        assert master.solve() is not None
        solved += 1
    master.model.clearSolver()
    assert master.solve(time_limit=0.2) is not None, f"after {solved} solves"


def test_master_restarts_from_a_saved_basis_and_estimates_within_an_iteration_cap() -> None:
    # A child LP starts from its parent's basis (columns added since nonbasic at zero); a
    # basis from before a cut row came is refused. The capped estimate stops at the cap
    # with a value that is not the optimum, and the cap does not outlive the estimate.
    import highspy

    from etop.models.master import RouteMaster
    rng = np.random.default_rng(5)
    n = 40
    master = RouteMaster(rng.integers(1, 20, n).astype(np.float64), [2])
    routes = [tuple(int(t) for t in rng.choice(np.arange(1, n + 1), 6, replace=False))
              for _ in range(400)]
    for route in routes[:300]:
        master.add(0, route)
    optimum = master.solve().value
    basis = master.basis()
    served = np.zeros(n)
    served[:3] = 1.0  # a child: the first three targets must be served
    master.set_rows(served, np.zeros(1), np.full(1, 2.0))
    child = master.solve().value
    assert master.model.getInfo().simplex_iteration_count > 1 and child < optimum - 1e-6
    master.set_rows(np.zeros(n), np.zeros(1), np.full(1, 2.0))
    assert master.start_from(basis)  # back at the parent's optimum: nothing to do
    assert master.solve().value == pytest.approx(optimum)
    assert master.model.getInfo().simplex_iteration_count == 0
    for route in routes[300:]:
        master.add(0, route)
    master.set_rows(served, np.zeros(1), np.full(1, 2.0))
    assert master.start_from(basis)  # padded for the 100 new columns
    capped = master.estimate(None, 1)
    assert master.model.getModelStatus() == highspy.HighsModelStatus.kIterationLimit
    assert master.model.getInfo().simplex_iteration_count == 1
    exact = master.solve().value  # the same LP, to its optimum: the cap is gone
    assert master.model.getModelStatus() == highspy.HighsModelStatus.kOptimal
    assert abs(capped - exact) > 1e-6
    assert master.start_from(basis)
    assert master.estimate(None, 10**6) == pytest.approx(exact)
    master.add_cut((1, 2, 3), frozenset(range(1, n + 1)))
    assert not master.start_from(basis)
    master.remove_cuts(1)  # as many rows as when it was saved, but not the same history
    assert not master.start_from(basis)


def _search(instance: Instance):
    """A branch-and-price search of ``instance`` without cuts and its root node."""
    from etop.models.branch_price import BranchAndPrice, Clock, Incumbent, Problem, Settings
    from etop.models.branching import Node
    clock = Clock(None)
    search = BranchAndPrice(Problem(instance), Incumbent(instance, clock), clock,
                            Settings(max_enumerated_routes=10**6, max_labels=10**6,
                                     max_nodes=100, columns_per_class=40, cuts=False))
    return search, Node.root(instance.n, search.problem.copies, instance.reachable_reward)


def test_enumeration_at_any_prices_keeps_every_route_of_a_better_plan() -> None:
    # A node whose LP the smoothing center proved is enumerated at the center's prices, not
    # at the LP's duals: with threshold cutoff - L(prices), every route of a better plan must
    # be listed whatever the prices, so the packing over them finds the optimum.
    from etop.models.branch_price import Incumbent, NodeResult
    from etop.models.master import Duals
    rng = np.random.default_rng(3)
    for instance, optimum in _fractional_tiny_instances(4, seed=31):
        search, root = _search(instance)
        lp = search.column_generation(root).lp
        classes = instance.speed_classes()
        route_sets = [[tuple(t + 1 for t in range(instance.n) if mask >> t & 1)
                       for mask, time_ in enumerate(_fastest_orders(instance, uavs[0])[0])
                       if mask and time_ <= instance.build_limit] for _, uavs in classes]
        top = float(instance.reward.max())
        for _ in range(3):
            prices = Duals(rng.uniform(0.0, top, instance.n), rng.uniform(0.0, top, len(classes)),
                           lp.duals.sigma).toward(lp.duals, 0.5)
            gains = np.array([max((search.master.reduced_profit(c, route, prices)
                                   for route in routes), default=0.0)
                              for c, routes in enumerate(route_sets)])
            bound = search.master.lagrangian_bound(prices, gains)
            search.incumbent = Incumbent(instance, search.clock)
            # as if a plan one unit below the optimum were known: only optimal plans beat it
            search.incumbent.reward = optimum - instance.reward_unit
            result = NodeResult(bound, lp, True, prices, bound + 1e-6)
            assert search.enumerate_node(root, result, 10**6) is True
            assert search.incumbent.reward == pytest.approx(optimum)


@pytest.mark.parametrize("name", SETTLING)
def test_a_settled_root_bound_rounds_as_the_lp_optimum(name: str) -> None:
    # With integer rewards column generation may stop once the Lagrangian bound and the LP
    # value round down to the same multiple of the reward unit: its bound is still valid
    # (at least the LP optimum) and rounds as the LP optimum does, in fewer rounds.
    instance = etop.suite_instance(name)
    settling, root = _search(instance)
    settled = settling.column_generation(root)
    running_on, root = _search(instance)
    full = running_on.column_generation(root, settle=False)
    assert settled.converged and settled.settled
    assert full.converged and not full.settled
    assert settled.bound >= full.lp.value - 1e-6
    assert settling.rounded(settled.bound) == running_on.rounded(full.lp.value)
    assert settling.stats["cg_iterations"] < running_on.stats["cg_iterations"]


def _small(name: str) -> Instance:
    return etop.suite_instance(name)


def test_proof_by_floor_of_the_lp_bound() -> None:
    instance = _small("small-03")
    result = etop.solve(instance, "exact", **QUICK)
    _check(instance, result)
    assert (result.status, result.stats["proof"]) == ("optimal", "floor_lp")
    assert result.stats["lp_bound"] < instance.reachable_reward
    assert result.reward == np.floor(result.stats["lp_bound"] + 1e-6)


def test_proof_by_enumeration() -> None:
    instance = _small("small-09")  # (its cuts alone would prove it)
    result = etop.solve(instance, "exact", cuts=False, **QUICK)
    _check(instance, result)
    assert (result.status, result.stats["proof"]) == ("optimal", "enumeration")
    assert result.stats["enumerated_routes"] > 0
    assert result.reward < np.floor(result.stats["lp_bound"] + 1e-6)


def test_proof_by_collecting_every_reachable_target() -> None:
    instance = _small("small-02")
    result = etop.solve(instance, "exact", **QUICK)
    _check(instance, result)
    assert (result.status, result.stats["proof"]) == ("optimal", "collect_all")
    assert result.reward == instance.reachable_reward == result.bound


def test_a_root_bound_at_the_reachable_reward_asks_once_for_a_plan_serving_every_target(
        monkeypatch, record_returns) -> None:
    """medium-01's root bound is its total, 352: only a plan serving all 60 targets proves
    it. Without an incumbent heuristic that plan comes from the serve-all search (PyVRP):
    in a child process with a time limit and an idle core, here and now otherwise; an
    instance whose root bound is below the total never asks for one."""
    from etop.models import route_exact

    asked = []
    real = route_exact._serve_all_search

    def spy(instance, seed, time_limit):
        asked.append(time_limit)
        return real(instance, seed, time_limit)

    monkeypatch.setattr(route_exact, "_serve_all_search", spy)
    # (the serve-all search's children only, not the set-packing presolve's)
    children = record_returns(route_exact, "solve_in_child")
    instance = _small("medium-01")
    for time_limit, idle in ((None, 1), (60.0, 0), (60.0, 1)):
        monkeypatch.setattr(route_exact, "idle_cores", lambda idle=idle: idle)
        result = etop.solve(instance, "exact", incumbent_method="none", time_limit=time_limit)
        _check(instance, result)
        assert (result.status, result.stats["proof"], result.reward) == (
            "optimal", "collect_all", instance.reachable_reward)
        # (one child, in the last run only; its answer came, so it ended by itself)
        assert len(children) == (time_limit is not None and idle)
        assert result.stats["serve_all"] == ("child" if children else "process")
    assert asked[0] is None and all(0 < seconds < 60 for seconds in asked[1:])
    assert len(asked) == 3 and children[0].returncode is not None  # (answered or stopped)
    asked.clear()
    below = _small("small-03")
    result = etop.solve(below, "exact", **QUICK)
    assert result.stats["root_bound"] < below.reachable_reward and asked == []


def test_a_tree_that_ends_first_stops_the_serve_all_search(monkeypatch, record_returns) -> None:
    """medium-00's root bound is its total, 336, but no plan serves every target: the tree
    proves 335 and kills the search in the child process (given iterations enough to look
    until the time limit), so no child outlives the solve."""
    import signal

    from etop.models import route_exact

    monkeypatch.setattr(route_exact, "idle_cores", lambda: 1)
    monkeypatch.setattr(route_exact, "SERVE_ALL_ITERATIONS", 10**8)
    # (the serve-all search's children only, not the set-packing presolve's)
    children = record_returns(route_exact, "solve_in_child")
    instance = _small("medium-00")
    result = etop.solve(instance, "exact", time_limit=60.0)
    _check(instance, result)
    assert (result.status, result.reward, result.stats["root_bound"]) == (
        "optimal", 335, instance.reachable_reward)
    assert result.seconds < 50 and result.stats["serve_all"] == "child"
    assert [child.returncode for child in children] == [-signal.SIGKILL]


@pytest.mark.skipif(not hasattr(os, "sched_getaffinity"),
                    reason="no affinity mask here: idle_cores() is 0")
def test_idle_cores_counts_this_process_as_busy() -> None:
    from etop.child import idle_cores

    assert 0 <= idle_cores() < len(os.sched_getaffinity(0))


def test_without_enumeration_branching_proves_the_optimum() -> None:
    instance = _small("small-09")
    proven = etop.solve(instance, "exact", **QUICK)
    result = etop.solve(instance, "exact", max_enumerated_routes=0, cuts=False,
                        incumbent_method="none")
    _check(instance, result)
    assert result.status == "optimal" and result.reward == proven.reward
    assert result.stats["proof"] == "branch_and_price" and result.stats["nodes"] > 1


def test_node_limit_gives_a_valid_bound_and_feasible_status() -> None:
    instance = _small("small-09")
    proven = etop.solve(instance, "exact", **QUICK)
    result = etop.solve(instance, "exact", max_enumerated_routes=0, cuts=False, max_nodes=1,
                        incumbent_method="none")
    _check(instance, result)
    # The solver's own limit, not the clock, ended the run.
    assert result.status == "feasible" and result.stats["proof"] is None
    assert result.bound >= proven.reward


@functools.cache
def _fractional_tiny_instances(count: int, seed: int) -> tuple[tuple[Instance, float], ...]:
    """Tiny instances whose root LP (without cuts) is at least one reward unit (the rewards'
    greatest common divisor) above the optimum: only branching (or enumeration) can prove
    them. With their brute-force optimum."""
    rng = np.random.default_rng(seed)
    found = []
    while len(found) < count:
        instance = random_tiny_instance(rng)
        root = etop.solve(instance, "exact", incumbent_method="none", cuts=False,
                          max_enumerated_routes=0, max_nodes=1)
        root_bound, unit = root.stats["root_bound"], instance.reward_unit
        # The root's plan is worth at most the optimum: most instances fail this cheap test
        # and skip the brute force.
        if root_bound is None or root_bound < root.reward + unit - 1e-6:
            continue
        optimum, _ = brute_force_optimum(instance)
        if root_bound >= optimum + unit - 1e-6:
            found.append((instance, optimum))
    return tuple(found)


@pytest.mark.parametrize("candidates", [1, 5])
def test_branch_and_price_alone_matches_brute_force_on_fractional_instances(
        candidates: int, monkeypatch) -> None:
    # With and without strong branching (the split it chooses must not matter to the proof).
    from etop.models import branch_price
    monkeypatch.setattr(branch_price, "STRONG_BRANCHING_CANDIDATES", candidates)
    compared = 0
    for instance, optimum in _fractional_tiny_instances(15, seed=21):
        result = etop.solve(instance, "exact", incumbent_method="none", cuts=False,
                            max_enumerated_routes=0)
        _check(instance, result)
        assert result.status == "optimal" and result.reward == pytest.approx(optimum)
        assert result.stats["proof"] == "branch_and_price" and result.stats["nodes"] > 1
        compared += result.stats["strong_branching_lps"]
    assert (compared > 0) == (candidates > 1)


def test_branch_offers_the_most_fractional_splits_first() -> None:
    from etop.models import branching
    columns = [(0, (1, 2)), (0, (2, 3)), (0, (1,)), (0, (4,))]
    z = np.array([0.5, 0.2, 0.1, 0.2])  # one route in all; targets served .6, .7, .2, .2
    node = branching.Node.root(4, [2], 100.0)
    rule, splits = branching.branch(node, columns, z, 4, 1, 90.0, candidates=2)
    assert rule == "target" and len(splits) == 2
    for (no, yes), target in zip(splits, [1, 2], strict=True):  # 0.4, then 0.3 from 0 or 1
        assert no.forbidden[:, target].all() and not yes.forbidden.any()
        assert yes.served[target - 1] and yes.served.sum() == 1 and not no.served.any()
        assert no.bound == yes.bound == 90.0 and no.depth == yes.depth == 1
    rule, splits = branching.branch(node, columns, z, 4, 1, 90.0)
    assert rule == "target" and len(splits) == 1 and splits[0][1].served[0]
    # integral service, fractional arcs: arc splits (banned / forced)
    columns = [(0, (1, 2)), (0, (2, 1)), (0, (3,))]
    z = np.array([0.6, 0.4, 1.0])
    rule, splits = branching.branch(branching.Node.root(3, [2], 9.0), columns, z, 3, 1, 9.0,
                                    candidates=3)
    assert rule == "arc" and len(splits) == 3
    banned = {tuple(int(v) for v in np.argwhere(pair[0].banned)[0]) for pair in splits}
    assert len(banned) == 3 and banned <= {(0, 1), (1, 2), (0, 2), (2, 1)}


def _obeys(node, cls: int, route) -> bool:
    """A route obeys a node's decisions (the test's own reading of them)."""
    if any(node.forbidden[cls, t] for t in route):
        return False
    path = [0, *route]
    for pos in range(1, len(path)):
        if node.banned[path[pos - 1], path[pos]]:
            return False
    return all(node.successor[t] < 0 or (pos + 1 < len(route) and route[pos + 1]
                                         == node.successor[t])
               for pos, t in enumerate(route))


def test_node_column_filter_agrees_with_reading_the_routes() -> None:
    # The node's column filter, from the master's visit matrix or from the routes, keeps
    # exactly the routes that obey its class-target bans, target bans, banned and forced arcs.
    from etop.models import branching
    from etop.models.master import INITIAL_COLUMNS, RouteMaster
    rng = np.random.default_rng(31)
    n, classes = 9, 2
    master = RouteMaster(np.ones(n), [1, 1])
    for _ in range(3000):
        size = int(rng.integers(1, 6))
        master.add(int(rng.integers(classes)),
                   tuple(int(t) for t in rng.choice(np.arange(1, n + 1), size, replace=False)))
    assert len(master.columns) > INITIAL_COLUMNS  # the visit matrix grew
    kept = []
    for trial in range(40):
        node = branching.Node.root(n, [1, 1], 0.0)
        for c, target in rng.integers(0, [classes, n + 1], (int(rng.integers(0, 3)), 2)):
            if target:
                node.forbidden[c, target] = True
        if trial % 2:
            branching._ban_target(node, int(rng.integers(1, n + 1)))
        if trial % 3 == 0:
            i, j = (int(v) for v in rng.choice(np.arange(1, n + 1), 2, replace=False))
            branching._force_arc(node, i, j)
            node.banned[int(rng.integers(0, n + 1)), int(rng.integers(1, n + 1))] = True
        truth = np.array([_obeys(node, cls, route) for cls, route in master.columns])
        assert np.array_equal(node.allows(master.columns, master.visits), truth), trial
        assert np.array_equal(node.allows(master.columns), truth), trial
        kept.append(truth.mean())
    assert 0.0 < min(kept) < 1.0 and min(kept) < max(kept)


def _route_value(values: np.ndarray, route, triples, duals, memories) -> float:
    """A route's value under target values and limited-memory subset-row cut duals
    (brute-force side): a cut counts floor(visits / 2) over each maximal stretch of the
    route inside its memory."""
    crossings = []
    for triple, memory in zip(triples, memories, strict=True):
        stretches, current = [], []
        for target in route:
            if target in memory:
                current.append(target)
            else:
                stretches.append(current)
                current = []
        stretches.append(current)
        crossings.append(sum(sum(t in triple for t in part) // 2 for part in stretches))
    return float(values[list(route)].sum() - np.dot(crossings, duals))


def _cut_case(rng: np.random.Generator, trial: int, end_point: bool, n_cuts: int,
              memory_share: float, dual_low: float):
    """A random tiny instance (None when it has fewer than 3 targets) with the pricer of its
    first class, one of that class's UAVs, and ``n_cuts`` random limited-memory cuts:
    ``(instance, pricer, uav, triples, duals, memories, cuts)``."""
    from etop.models.branch_price import Problem
    from etop.models.pricing import Cuts
    instance = random_tiny_instance(rng, f"tiny-{trial}")
    if end_point:
        instance = with_end_point(instance)
    n = instance.n
    if n < 3:
        return None
    targets = np.arange(1, n + 1)
    triples = [tuple(int(t) for t in rng.choice(targets, 3, replace=False))
               for _ in range(n_cuts)]
    duals = rng.uniform(dual_low, 3.0, n_cuts)
    memories = [frozenset(triple) | frozenset(int(t) for t in targets
                                              if rng.random() < memory_share)
                for triple in triples]
    cuts = Cuts.build(n, triples, duals, memories)
    uav = instance.speed_classes()[0][1][0]
    return instance, Problem(instance).pricers[0], uav, triples, duals, memories, cuts


@pytest.mark.parametrize("end_point", [False, True])
def test_bidirectional_pricing_finds_the_best_route_by_brute_force(end_point: bool) -> None:
    # Routes grown from both ends to half the time limit and joined: the best elementary
    # route under random values and limited-memory cut duals is the brute force's, in both
    # directions of labelling; with the default ng-neighbourhoods the best is at least that
    # (a relaxation), and every route returned fits the time limit and is worth at most the
    # best.
    from etop.models.branch_price import Problem
    rng = np.random.default_rng(31)
    checked = 0
    for trial in range(40):
        case = _cut_case(rng, trial, end_point, n_cuts=2, memory_share=0.5, dual_low=0.0)
        if case is None:
            continue
        instance, pricer, k, triples, duals, memories, cuts = case
        values = np.concatenate([[0.0], rng.uniform(-2.0, 6.0, instance.n)])
        truth = max([1e-6] + [_route_value(values, route, triples, duals, memories)
                              for route in feasible_orders(instance, k, pricer.reachable)])
        for bidirectional in (False, True):
            pricer.bidirectional = bidirectional
            for memory, exact_value in ((pricer.elementary, True), (pricer.ng, False)):
                pricer.ng = memory
                exact, best, routes = pricer.price(values, 0.0, eps=1e-6, cuts=cuts,
                                                   max_labels=10**6, max_columns=50)
                assert exact
                if exact_value:
                    assert best == pytest.approx(truth), (trial, bidirectional)
                else:
                    assert best >= truth - 1e-9, (trial, bidirectional)
                for route in routes:
                    assert route_time(instance, k, list(route)) <= instance.build_limit + 1e-9
                    assert _route_value(values, route, triples, duals, memories) <= best + 1e-9
            pricer.ng = Problem(instance).pricers[0].ng
        checked += 1
    assert checked > 20


@pytest.mark.parametrize("end_point", [False, True])
def test_enumeration_lists_every_route_set_worth_the_threshold(end_point: bool) -> None:
    # Enumeration (one-way and bidirectional, limited-memory cuts): exactly the target sets
    # with a feasible order whose value reaches the threshold, by brute force.
    rng = np.random.default_rng(33)
    listed = 0
    for trial in range(30):
        case = _cut_case(rng, trial, end_point, n_cuts=1, memory_share=0.3, dual_low=0.5)
        if case is None:
            continue
        instance, pricer, k, triples, duals, memories, cuts = case
        values = np.concatenate([[0.0], rng.uniform(-1.0, 5.0, instance.n)])
        threshold = float(rng.uniform(0.0, 6.0))
        truth = {frozenset(route) for route in feasible_orders(instance, k, pricer.reachable)
                 if _route_value(values, route, triples, duals, memories) >= threshold}
        for bidirectional in (False, True):
            pricer.bidirectional = bidirectional
            complete, routes, _ = pricer.enumerate(values, 0.0, threshold, cuts=cuts,
                                                   max_labels=10**6)
            assert complete
            assert {frozenset(route) for route in routes} == truth, (trial, bidirectional)
            assert len(routes) == len(truth)
            # a cap counts route sets, not orders: exactly as many is still the whole list
            complete, routes, truncated = pricer.enumerate(
                values, 0.0, threshold, cuts=cuts, max_labels=10**6, max_routes=len(truth))
            assert complete and not truncated
            assert {frozenset(route) for route in routes} == truth
            if len(truth) >= 2:
                complete, routes, truncated = pricer.enumerate(
                    values, 0.0, threshold, cuts=cuts, max_labels=10**6,
                    max_routes=len(truth) - 1)
                assert not complete or truncated
                assert len(routes) <= len(truth) - 1
                assert {frozenset(route) for route in routes} <= truth
        listed += len(truth)
    assert listed > 20


@pytest.mark.parametrize("end_point", [False, True])
def test_arc_fixing_keeps_every_arc_of_a_route_worth_the_threshold(end_point: bool) -> None:
    # Reduced-cost arc fixing at random values and thresholds, by brute force over every
    # feasible order: no order worth the threshold loses an arc, and the enumeration on the
    # fixed graph still lists every such route set. Pricing afterwards, at other values, is
    # still exact over the routes the fixed graph allows (pricing skips a target of no value
    # only where a removed arc does not forbid the shortcut around it).
    rng = np.random.default_rng(35)
    removed = trials = 0
    for trial in range(40):
        case = _cut_case(rng, trial, end_point, n_cuts=0, memory_share=0.0, dual_low=0.0)
        if case is None:
            continue
        instance, pricer, k, *_ = case
        n = instance.n
        orders = list(feasible_orders(instance, k, pricer.reachable))
        if not orders:
            continue
        values = np.concatenate([[0.0], rng.uniform(-1.0, 5.0, n)])
        best = max(values[list(route)].sum() for route in orders)
        threshold = best - float(rng.uniform(0.0, 4.0))
        worth = [route for route in orders if values[list(route)].sum() >= threshold]
        arcs_before = int(np.isfinite(pricer.travel).sum())
        count = pricer.fix_arcs(values, 0.0, threshold, max_labels=10**6)
        assert count == arcs_before - int(np.isfinite(pricer.travel).sum())
        removed += count
        assert all(pricer.allows_route(route) for route in worth), trial
        for bidirectional in (False, True):
            pricer.bidirectional = bidirectional
            complete, routes, _ = pricer.enumerate(values, 0.0, threshold, max_labels=10**6)
            assert complete
            assert {frozenset(r) for r in routes} == {frozenset(r) for r in worth}, trial
        pricer.ng = pricer.elementary
        for _ in range(3):
            other = np.concatenate([[0.0], rng.uniform(-3.0, 5.0, n)])
            truth = max([1e-6] + [other[list(route)].sum() for route in orders
                                  if pricer.allows_route(route)])
            exact, found, _ = pricer.price(other, 0.0, eps=1e-6, max_labels=10**6,
                                           max_columns=5)
            assert exact and found == pytest.approx(truth), trial
        trials += 1
    assert trials > 20 and removed > 3 * trials


def test_completion_tables_prune_the_enumeration_and_keep_its_routes(monkeypatch) -> None:
    # Enumeration drops a label that, with the best completion a whole-length ng-route
    # labelling of the other direction offers, cannot reach the threshold. On Chao's p2.2.k
    # (long routes), a threshold 10 below the best route value: the same route sets as
    # without the tables, from far fewer labels.
    from etop.models import pricing
    from etop.models.branch_price import Problem
    from etop.models.labelling import ENUMERATE
    instance = etop.suite_instance("p2.2.k")
    pricer = Problem(instance).pricers[0]
    rng = np.random.default_rng(34)
    values = np.concatenate([[0.0], instance.reward * rng.uniform(0.0, 1.0, instance.n)])
    ng = pricer.ng
    pricer.ng = pricer.elementary
    exact, best, _ = pricer.price(values, 0.0, eps=1e-6, max_labels=10**7, max_columns=1)
    pricer.ng = ng
    assert exact
    threshold = best - 10.0

    def enumeration() -> tuple[set, int]:
        labelling = pricer._label(values, 0.0, threshold, pricer.unrestricted(),
                                  pricer.no_cuts, ENUMERATE, 10**7, math.inf,
                                  pricer.elementary, 10**7)
        assert labelling.status == 0
        routes = {frozenset(route) for route in labelling.routes(
            np.arange(labelling.profit.size))}
        return routes, labelling.forward[0].size + labelling.backward[0].size

    routes, labels = enumeration()
    monkeypatch.setattr(pricing.ClassPricer, "_completion_tables",
                        lambda self, *args: (pricing.NO_TABLE, pricing.NO_TABLE))
    plain_routes, plain_labels = enumeration()
    assert routes == plain_routes and len(routes) > 5
    assert labels < plain_labels / 3


def test_bidirectional_pricing_agrees_with_one_way_on_a_chao_instance() -> None:
    # Long routes (Chao's p2.2.k, 19 targets a route may mostly visit): the same best
    # elementary route value both ways under random values and cuts.
    from etop.models.branch_price import Problem
    from etop.models.pricing import Cuts
    instance = etop.suite_instance("p2.2.k")
    rng = np.random.default_rng(32)
    pricer = Problem(instance).pricers[0]
    pricer.ng = pricer.elementary
    triples = [(1, 2, 3), (4, 5, 6), (2, 7, 9)]
    for _ in range(3):
        values = np.concatenate([[0.0], instance.reward * rng.uniform(0.0, 1.0, instance.n)])
        cuts = Cuts.build(instance.n, triples, rng.uniform(0.0, 5.0, len(triples)))
        best = {}
        for bidirectional in (False, True):
            pricer.bidirectional = bidirectional
            exact, best[bidirectional], _ = pricer.price(values, 0.0, eps=1e-6, cuts=cuts,
                                                         max_labels=10**7, max_columns=5)
            assert exact
        assert best[True] == pytest.approx(best[False])


@pytest.mark.parametrize("bidirectional", [False, True])
def test_pricing_at_nodes_that_ban_and_force_arcs_is_exact(bidirectional: bool) -> None:
    # The best route under a node's arc decisions, by the labelling and by brute force over
    # every order of every target subset (the completion bound must not treat a banned arc
    # as a target out of reach).
    from etop.models import branching
    from etop.models.branch_price import Problem
    rng = np.random.default_rng(25)
    for trial in range(60):
        instance = random_tiny_instance(rng, f"tiny-{trial}")
        if bidirectional and trial % 2:
            instance = with_end_point(instance)
        n = instance.n
        if n < 3:
            continue
        pricer = Problem(instance).pricers[0]
        pricer.bidirectional = bidirectional
        pricer.ng = pricer.elementary  # elementary routes: the best one is the brute force's
        node = branching.Node.root(n, [1], 0.0)
        i, j = (int(v) for v in rng.choice(np.arange(1, n + 1), 2, replace=False))
        branching._force_arc(node, i, j)
        for a, b in rng.integers(0, n + 1, (3, 2)):
            if b > 0 and a != b:
                node.banned[a, b] = True
        restriction = node.restriction(0, pricer.reachable, pricer.travel)
        values = np.concatenate([[0.0], rng.normal(1.0, 2.0, n)])
        exact, best, _ = pricer.price(values, 0.0, eps=1e-6, restriction=restriction,
                                      max_labels=10**6, max_columns=5)
        assert exact
        truth = -np.inf
        k = instance.speed_classes()[0][1][0]
        for route in feasible_orders(instance, k, pricer.reachable):
            if node.allows([(0, route)])[0]:
                truth = max(truth, values[list(route)].sum())
        assert best == pytest.approx(max(truth, 1e-6)), trial


def test_bound_is_valid_wherever_the_tree_search_stops() -> None:
    # Stopping after 1, 2, ... nodes reports the best open node's bound: never below the
    # optimum, and equal to it once the tree is closed.
    for instance, optimum in _fractional_tiny_instances(6, seed=22):
        for max_nodes in range(1, 40):
            result = etop.solve(instance, "exact", incumbent_method="none", cuts=False,
                                max_enumerated_routes=0, max_nodes=max_nodes)
            _check(instance, result)
            assert result.bound >= optimum - 1e-9, (instance.name, max_nodes)
            if result.status == "optimal":
                assert result.bound == pytest.approx(optimum)
                break
        else:
            pytest.fail(f"{instance.name}: not closed in 40 nodes")


def test_ng_route_cycles_are_forbidden_where_they_spoil_the_bound(monkeypatch) -> None:
    # With ng-neighbourhoods of the target alone, routes may revisit targets; the root then
    # grows the neighbourhoods of the cycles the LP uses, and the optimum stays exact.
    from etop.models import pricing
    monkeypatch.setattr(pricing, "NG_SIZE", 0)
    rng = np.random.default_rng(23)
    grown = 0
    for i in range(25):
        instance = random_tiny_instance(rng, f"tiny-{i}")
        optimum, _ = brute_force_optimum(instance)
        result = etop.solve(instance, "exact", incumbent_method="none")
        _check(instance, result)
        assert result.status == "optimal" and result.reward == pytest.approx(optimum), i
        grown += result.stats.get("ng_growth_rounds") or 0
    assert grown > 0


def test_subset_row_cuts_are_valid_and_tighten_the_root() -> None:
    tighter = 0
    for instance, optimum in _fractional_tiny_instances(10, seed=24):
        plain = etop.solve(instance, "exact", incumbent_method="none", cuts=False,
                           max_enumerated_routes=0, max_nodes=1)
        cut = etop.solve(instance, "exact", incumbent_method="none", max_enumerated_routes=0,
                         max_nodes=1)
        _check(instance, cut)
        assert cut.stats["root_bound"] >= optimum - 1e-6
        assert cut.stats["root_bound"] <= plain.stats["root_bound"] + 1e-6
        tighter += cut.stats["root_bound"] < plain.stats["root_bound"] - 1e-6
    assert tighter > 0


def test_limited_memory_keeps_the_violating_routes_coefficients() -> None:
    # Three routes at 1/2 each visit two of {1, 2, 3} with other targets between: the cut
    # is violated (3/2 > 1), its memory holds what lies between, and a route that leaves the
    # memory between two visits counts them in separate stretches.
    from etop.models.cuts import violated_cuts
    from etop.models.master import cut_coefficient
    columns = [(0, (1, 4, 2)), (0, (2, 5, 3)), (0, (3, 1, 6, 7, 2))]
    found = violated_cuts(columns, np.full(3, 0.5), limit=5, known=set())
    for triple, memory in found:
        for _, route in columns:
            assert cut_coefficient(route, triple, memory) == cut_coefficient(route, triple)
    triple = (1, 2, 3)
    memory = dict(found)[triple]
    assert memory == frozenset({1, 2, 3, 4, 5})
    assert cut_coefficient((1, 6, 2), triple, memory) == 0
    assert cut_coefficient((1, 6, 2, 4, 3), triple, memory) == 1
    assert cut_coefficient((1, 2, 3, 1), triple) == 2


def test_a_300_target_instance_gets_a_bound_below_the_total_within_its_limit() -> None:
    # Bitsets are sized to n (no 128-target limit any more); the clock stops the pricing.
    instance = etop.suite_instance("xl-tight-00")
    limit = 10.0
    etop.solve(etop.suite_instance("small-00"), "exact")  # compiled before the clock
    start = time.perf_counter()
    result = etop.solve(instance, "exact", time_limit=limit)
    elapsed = time.perf_counter() - start
    _check(instance, result)
    assert elapsed <= limit + max(1.0, 0.05 * limit)
    assert result.status in ("time_limit", "feasible") and result.reward > 0
    # column generation does not converge in 10 s, but the relaxed pricing bounds it
    assert result.bound < instance.reachable_reward


def test_no_time_limit_gives_a_plan_that_does_not_depend_on_the_clock() -> None:
    instance = _small("small-05")
    runs = [etop.solve(instance, "exact") for _ in range(2)]
    assert runs[0].status == runs[1].status == "optimal"
    assert runs[0].routes == runs[1].routes


@pytest.mark.parametrize("n", [0, 4])
def test_nothing_reachable_is_optimal_with_reward_zero(n: int) -> None:
    instance = etop.generate("small", 1, num_uavs=2, num_targets=n, tmax=1.0)
    result = etop.solve(instance, "exact")
    _check(instance, result)
    assert (result.status, result.reward, result.bound) == ("optimal", 0.0, 0.0)
    assert result.stats["bound_source"] == "optimum"


def test_warm_start_and_equal_speed_uavs_get_their_own_routes() -> None:
    rng = np.random.default_rng(11)
    instance = random_tiny_instance(rng).replace(speeds=[2.0, 2.0, 2.0])
    optimum, plan = brute_force_optimum(instance)
    result = etop.solve(instance, "exact", warm_start=plan, incumbent_method="none")
    _check(instance, result)
    assert result.status == "optimal" and result.reward == optimum
    with pytest.raises(EtopError, match="warm_start"):
        etop.solve(instance, "exact", warm_start=[[1, 1], [], []])


def test_non_integer_rewards_use_the_lp_value_itself() -> None:
    rng = np.random.default_rng(3)
    for i in range(20):
        instance = random_tiny_instance(rng)
        instance = instance.replace(reward=instance.reward + 0.25 * rng.random(instance.n))
        optimum, _ = brute_force_optimum(instance)
        result = etop.solve(instance, "exact", incumbent_method="none")
        _check(instance, result)
        assert result.status == "optimal" and result.reward == pytest.approx(optimum), i


def test_bounds_are_rounded_to_the_rewards_common_divisor() -> None:
    # Rewards in tens: every plan is worth a multiple of 10, so is every bound, and a root
    # LP less than 10 above the optimum proves it (Chao's set 3 counts in tens).
    # (the subset-row test's instances: scaling every reward scales the optimum)
    cases = [(instance.replace(reward=10.0 * instance.reward), 10.0 * optimum)
             for instance, optimum in _fractional_tiny_instances(10, seed=24)[:6]]
    assert [instance.reward_unit for instance, _ in cases] == [10.0] * 6
    for instance, optimum in cases:
        root = etop.solve(instance, "exact", incumbent_method="none", cuts=False,
                          max_enumerated_routes=0, max_nodes=1)
        _check(instance, root)
        assert root.bound % 10.0 == 0.0 and root.bound >= optimum
        if root.stats["root_bound"] < optimum + 10.0:
            assert root.status == "optimal" and root.stats["proof"] == "floor_lp"
        result = etop.solve(instance, "exact", incumbent_method="none")
        assert result.status == "optimal" and result.reward == pytest.approx(optimum)


def test_same_input_same_plan() -> None:
    instance = _small("small-08")
    runs = [etop.solve(instance, "exact") for _ in range(2)]
    assert runs[0].routes == runs[1].routes and runs[0].reward == runs[1].reward
    assert list(itertools.chain(*runs[0].routes))


def test_the_incumbent_heuristics_warm_up_is_not_the_exact_solvers_time() -> None:
    # A heuristic asked through the registry compiles (warms up) once per process; that
    # must happen before the exact solver's clock starts, not inside its limit.
    from etop.solvers import Solver

    def slow_warm_up() -> None:
        time.sleep(2.0)

    def empty_plan(instance: Instance, *, seed=None, time_limit=None) -> etop.Result:
        return etop.Result.from_plan(instance, "slow-start", None, "feasible")

    etop.register("slow-start", Solver("slow-start", empty_plan, warm_up=slow_warm_up))
    instance = _small("small-05")
    etop.solve(instance, "exact", incumbent_method="none")  # the exact kernels compiled
    result = etop.solve(instance, "exact", time_limit=1.0, incumbent_method="slow-start")
    _check(instance, result)
    assert result.seconds <= 1.0 + 1.0


def test_the_incumbent_heuristic_gets_the_same_iterations_with_or_without_a_time_limit(
        ) -> None:
    # The iterations pace the heuristic and its time share only caps it, so a timed solve
    # starts from the incumbent an untimed one has (unless the cap binds): paced by the
    # clock, its plans had varied between two runs of the Chao benchmark by 8 proofs. A
    # given incumbent_iterations is passed either way.
    from etop.models import route_exact
    from etop.solvers import Param, Solver

    calls: list[dict] = []

    def recording(instance: Instance, *, seed=None, time_limit=None, iterations=None,
                  warm_start=None, patience=None) -> etop.Result:
        calls.append({"time_limit": time_limit, "iterations": iterations,
                      "patience": patience, "warm": warm_start is not None})
        return etop.Result.from_plan(instance, "recording", None, "feasible")

    etop.register("recording", Solver("recording", recording, params={
        "iterations": Param(int, low=0), "warm_start": Param(object),
        "patience": Param(int, low=1)}))
    instance = _small("small-05")
    etop.solve(instance, "exact", incumbent_method="recording", time_limit=20.0)
    assert calls and all(call["iterations"] == route_exact.INCUMBENT_ITERATIONS
                         and 0 < call["time_limit"] <= 2.0 for call in calls)
    assert all(call["patience"] == route_exact.INCUMBENT_PATIENCE for call in calls)
    calls.clear()
    etop.solve(instance, "exact", incumbent_method="recording")
    assert calls and all(call["time_limit"] is None
                         and call["iterations"] == route_exact.INCUMBENT_ITERATIONS
                         and call["patience"] == route_exact.INCUMBENT_PATIENCE
                         for call in calls)
    calls.clear()
    etop.solve(instance, "exact", incumbent_method="recording", incumbent_iterations=7,
               time_limit=20.0)
    assert calls and all(call["iterations"] == 7 for call in calls)


def test_a_root_still_converging_at_polish_at_gets_the_second_heuristic_call(
        monkeypatch) -> None:
    # On long routes the root LP may never converge within the limit: the warm-started
    # second heuristic call must not wait for it.
    from etop.models import branch_price
    from etop.solvers import Param, Solver

    calls: list[float] = []

    def recording(instance: Instance, *, seed=None, time_limit=None, warm_start=None):
        if warm_start is not None:
            calls.append(time_limit)
        return etop.Result.from_plan(instance, "recording", warm_start, "feasible")

    etop.register("recording-warm", Solver("recording-warm", recording,
                                           params={"warm_start": Param(object)}))
    instance = _small("small-05")
    monkeypatch.setattr(branch_price, "POLISH_AT", 0.0)
    result = etop.solve(instance, "exact", incumbent_method="recording-warm", time_limit=20.0)
    _check(instance, result)
    assert len(calls) == 1 and 0 < calls[0] <= 2.0


def test_a_root_stopped_before_its_lp_is_proven_reports_its_lagrangian_bound() -> None:
    # A label limit stops the root's column generation of Chao's p4.2.h before its LP is
    # proven; the exact rounds before it still bound every route: the bound lies below the
    # reachable reward, holds the best-known value, and names where it comes from.
    from etop import chao
    instance = etop.suite_instance("p4.2.h")
    result = etop.solve(instance, "exact", max_labels=60_000, incumbent_method="greedy")
    _check(instance, result)
    assert result.status == "feasible" and result.stats["root_bound"] is None
    assert result.stats["bound_source"] == "lagrangian"
    assert chao.best_known("p4.2.h") <= result.bound < instance.reachable_reward


def test_a_clock_that_stops_the_root_cuts_keeps_the_bound_of_the_grown_lp(monkeypatch) -> None:
    # Chao's p2.2.k: ng growth tightens the root LP before cuts are separated. The clock
    # runs out during the first cut round (simulated): the bound returned must still be the
    # LP after the growth (lp_bound), not the first column generation's weaker one.
    from etop.models.branch_price import BranchAndPrice, Clock
    from etop.solvers import get_solver
    get_solver("exact").prepare()  # its warm-up solve separates cuts too
    real = BranchAndPrice.column_generation
    stopped = []

    def column_generation(self, node, *args, **kwargs):
        if self.master.triples:  # a cut round: the clock runs out as it starts
            stopped.append(True)
            return real(self, node, deadline=0.0)
        return real(self, node, *args, **kwargs)

    monkeypatch.setattr(BranchAndPrice, "column_generation", column_generation)
    monkeypatch.setattr(Clock, "expired", lambda self: bool(stopped))
    instance = etop.suite_instance("p2.2.k")
    result = etop.solve(instance, "exact", incumbent_method="greedy")
    _check(instance, result)
    assert stopped and result.status == "time_limit"
    assert result.stats["ng_growth_rounds"] > 0 and result.stats["lp_bound"] is not None
    unit = instance.reward_unit  # (5 on p2.2.k: bounds are multiples of it)
    assert result.bound == unit * math.floor((result.stats["lp_bound"] + 1e-6) / unit)


def test_stats_count_the_pricing_calls_by_kind() -> None:
    # Without a time limit the counts are the solver's work, the same on every run; the
    # seconds are part of the run's.
    from etop.models.branch_price import PRICING_KINDS
    instance = etop.suite_instance("p3.2.h")
    runs = [etop.solve(instance, "exact", max_nodes=1) for _ in range(2)]
    counts = [{kind: run.stats[f"{kind}_pricing_calls"] for kind in PRICING_KINDS}
              for run in runs]
    assert counts[0] == counts[1]
    heuristic, exact, relaxed = (counts[0][kind] for kind in ("heuristic", "exact", "relaxed"))
    assert heuristic > 0 and exact >= runs[0].stats["cg_iterations"] // 10 > 0
    assert relaxed == 0  # no exact call has a budget the clock can end
    for run in runs:
        seconds = sum(run.stats[f"{kind}_pricing_seconds"] for kind in PRICING_KINDS)
        assert 0 < seconds <= run.seconds


def test_an_exact_call_out_of_budget_is_counted_with_its_relaxed_bound(monkeypatch) -> None:
    # With no budget for an exact call, each one the clock stops is replaced by the relaxed
    # pricing's bound; the bound stays valid (at least the best-known value).
    from etop import chao
    from etop.models import branch_price
    monkeypatch.setattr(branch_price, "EXACT_CALL_SECONDS", 0.0)
    monkeypatch.setattr(branch_price, "EXACT_CALL_SHARE", 0.0)
    instance = etop.suite_instance("p4.2.s")
    result = etop.solve(instance, "exact", time_limit=3, incumbent_method="greedy")
    _check(instance, result)
    assert result.stats["relaxed_pricing_calls"] > 0
    assert result.stats["exact_pricing_calls"] >= result.stats["relaxed_pricing_calls"]
    assert chao.best_known("p4.2.s") <= result.bound


@pytest.mark.parametrize("name", ["medium-00", "p3.2.p"])
def test_two_labelling_threads_give_the_same_answers(name: str) -> None:
    # The two halves of a labelling grow in two threads or one after the other with the
    # same thresholds: the same routes, so the same plan, bound and work. medium-00 (open
    # routes) goes through the tree, enumeration and arc fixing; p3.2.p's routes end at an
    # end point.
    instance = etop.suite_instance(name)
    one, two = (etop.solve(instance, "exact", threads=threads) for threads in (1, 2))
    _check(instance, two)

    def work(result: etop.Result) -> dict:
        return {key: value for key, value in result.stats.items() if "seconds" not in key}

    assert (one.status, one.reward, one.bound, one.plan) == (two.status, two.reward,
                                                               two.bound, two.plan)
    assert work(one) == work(two)
    assert two.stats["exact_pricing_calls"] > 0
