"""The ALNS (``alns`` / ``best``): optimal on tiny instances, consistent operators, exact
reproduction, time limits, pluggable parts, and the PyVRP peer it is measured against."""

from __future__ import annotations

import re
import time

import numpy as np
import pytest
from oracle import solved_tiny_instances

import etop
import etop.packing
from etop.heuristics.search import (
    ALNS,
    SearchData,
    SearchState,
    criteria,
    operators,
    recombine,
    squeeze,
)
from etop.heuristics.search.recombine import RoutePool


@pytest.mark.parametrize("end_point", [False, True])
def test_tiny_instances_are_solved_to_the_brute_force_optimum(end_point):
    for index, instance, optimum in solved_tiny_instances(30, 21, end_point):
        result = etop.solve(instance, "best", seed=index, iterations=300)
        assert etop.evaluate(instance, result.routes).feasible
        assert result.reward == pytest.approx(optimum), instance.name


def _check_consistent(data: SearchData, state: SearchState, instance=None) -> None:
    """owner, lengths and times agree with the routes; every route fits; no target twice
    (``instance`` defaults to INSTANCE)."""
    instance = INSTANCE if instance is None else instance
    served = np.concatenate([state.routes[k, : state.lengths[k]]
                             for k in range(state.lengths.size)])
    assert served.size == np.unique(served).size
    for k in range(state.lengths.size):
        route = state.routes[k, : state.lengths[k]]
        assert (state.owner[route] == k).all()
    assert (state.owner >= 0).sum() == served.size
    plan = state.plan()
    instance_times = [etop.route_time(instance, k, list(route))
                      for k, route in enumerate(plan.routes)]
    assert state.times == pytest.approx(instance_times, rel=1e-12, abs=1e-9)
    assert (state.times <= data.limit).all()
    assert state.reward == pytest.approx(etop.evaluate(instance, plan).reward)


INSTANCE = etop.suite_instance("medium-tight-03")


@pytest.mark.parametrize("operator", [*operators.DESTROY_OPERATORS, *operators.REPAIR_OPERATORS,
                                      operators.improve], ids=lambda op: op.__name__)
def test_every_operator_keeps_the_state_consistent(operator):
    data = SearchData.from_instance(INSTANCE)
    rng = np.random.default_rng(5)
    state = SearchState.from_routes(data, [[] for _ in range(INSTANCE.num_uavs)])
    operators.ratio_insertion(data, state, rng)
    for _ in range(30):
        before = state.reward
        operator(data, state, rng)
        _check_consistent(data, state)
        if operator in operators.DESTROY_OPERATORS:
            assert state.reward <= before
            operators.ratio_insertion(data, state, rng)
        elif operator is not operators.improve:
            assert state.reward >= before
            operators.random_removal(data, state, rng)


def test_granular_insertion_on_a_large_instance_keeps_the_state_consistent():
    large = etop.generate("large", 3, num_targets=operators.GRANULAR_ABOVE + 100,
                          num_uavs=20, map_size=30000)
    data = SearchData.from_instance(large)
    rng = np.random.default_rng(2)
    state = SearchState.from_routes(data, [[] for _ in range(large.num_uavs)])
    operators.ratio_insertion(data, state, rng)
    _check_consistent(data, state, large)
    assert state.reward >= 0.9 * etop.solve(large, "greedy").reward
    for _ in range(5):
        operators.related_removal(data, state, rng)
        operators.cheap_insertion(data, state, rng)
        operators.improve(data, state, rng)
        _check_consistent(data, state, large)


def _squeeze(data: SearchData, state: SearchState, target: int) -> bool:
    return squeeze.squeeze(data.dist, data.speeds, data.service, data.near, state.routes,
                           state.lengths, state.times, state.owner, data.end, data.limit,
                           operators.MAX_SEGMENT, target)


def test_a_squeeze_serves_a_target_no_slack_holds_by_moving_another():
    """Route 0 (1 then 2) is nearly full and target 4, near 2, fits no route's slack; moved
    after 3 in route 1, target 1 leaves room for 4 after 2."""
    instance = etop.Instance("squeeze", (0.0, 0.0), np.array([5.0, 9.0, 4.0, 9.3]),
                             np.array([-2.0, 0.0, -3.0, 0.5]), np.ones(4), np.zeros(4),
                             np.array([1.0, 1.0]), 9.9)
    data = SearchData.from_instance(instance)
    state = SearchState.from_routes(data, [[1, 2], [3]])
    rng = np.random.default_rng(0)
    operators.ratio_insertion(data, state, rng)
    assert state.plan().routes == ((1, 2), (3,))  # nothing fits
    assert _squeeze(data, state, 4)
    state.refresh(data)
    _check_consistent(data, state, instance)
    assert state.plan().routes == ((2, 4), (3, 1))


def test_a_failed_squeeze_leaves_the_plan_as_it_was():
    data = SearchData.from_instance(INSTANCE)
    rng = np.random.default_rng(3)
    outcomes = set()
    for _ in range(10):
        state = SearchState.from_routes(data, [[] for _ in range(INSTANCE.num_uavs)])
        operators.ratio_insertion(data, state, rng)
        operators.improve(data, state, rng)
        for target in np.flatnonzero(state.owner == -1):
            before = state.copy()
            served = _squeeze(data, state, int(target))
            outcomes.add(served)
            state.refresh(data)
            _check_consistent(data, state)
            if served:
                assert state.reward == pytest.approx(before.reward + data.reward[target])
            else:
                assert (state.routes == before.routes).all()
                assert (state.times == before.times).all()
                assert (state.owner == before.owner).all()
    assert outcomes == {True, False}

def test_improve_never_loses_reward_and_removes_time_when_it_can():
    data = SearchData.from_instance(INSTANCE)
    rng = np.random.default_rng(1)
    state = SearchState.from_routes(data, [[] for _ in range(INSTANCE.num_uavs)])
    operators.reward_insertion(data, state, rng)
    before = state.copy()
    operators.improve(data, state, rng)
    assert state.reward >= before.reward
    assert state.better_than(before)


def test_a_seed_and_an_iteration_limit_reproduce_a_run_exactly():
    instance = etop.suite_instance("large-tight-02")
    first = etop.solve(instance, "alns", seed=3, iterations=150)
    again = etop.solve(instance, "alns", seed=3, iterations=150)
    assert first.routes == again.routes and first.reward == again.reward
    assert [r for _, r in first.history] == [r for _, r in again.history]
    other = etop.solve(instance, "alns", seed=4, iterations=150)
    assert other.routes != first.routes


def test_history_is_the_best_reward_so_far_and_ends_at_the_result():
    result = etop.solve(etop.suite_instance("small-00"), "best", seed=0, iterations=400)
    rewards = [reward for _, reward in result.history]
    assert rewards == sorted(rewards)
    assert rewards[-1] == result.reward
    assert result.stats["iterations"] == 400


def test_a_plan_collecting_every_reachable_target_stops_the_search():
    instance = etop.suite_instance("small-02")  # its optimum collects everything
    result = etop.solve(instance, "best", seed=0, iterations=400)
    assert result.reward == instance.reachable_reward
    assert result.stats["iterations"] < 400


def test_it_finds_the_proven_optima_of_the_small_suite():
    """The exact solver proves each optimum; the search, at its default 5000 iterations and
    one seed per instance, must reach at least 9 of the 10 (the bar for the median seed). It
    stops at the optimum, given as its upper bound."""
    reached = 0
    for index, instance in enumerate(etop.suite("small")):
        proof = etop.solve(instance, "exact", time_limit=30)
        assert proof.status == "optimal"
        result = etop.solve(instance, "best", seed=index, upper_bound=proof.reward)
        assert result.reward <= proof.reward
        reached += result.reward == proof.reward
        if result.reward == proof.reward:  # the bound stopped it
            assert result.stats["iterations"] < 5000
    assert reached >= 9


@pytest.mark.parametrize("limit", [0.3, 1.0])
def test_the_time_limit_holds(limit):
    instance = etop.generate("large", 7, num_targets=300, num_uavs=30, map_size=30000)
    solver = etop.get_solver("best")
    etop.solve(etop.generate("small", 0, num_targets=5), "best", iterations=5)  # warm-up
    start = time.perf_counter()
    result = solver(instance, seed=0, time_limit=limit)
    wall = time.perf_counter() - start
    # (a plan collecting every reachable target ends the search before the clock)
    assert result.status == "time_limit" or result.reward == instance.reachable_reward
    assert wall <= limit + max(1.0, 0.05 * limit)
    assert etop.evaluate(instance, result.routes).feasible and result.reward > 0


def test_a_warm_start_is_never_lost():
    instance = etop.suite_instance("medium-tight-01")
    warm = etop.solve(instance, "best", seed=1, iterations=500)
    result = etop.solve(instance, "best", seed=2, iterations=1, warm_start=warm.routes)
    assert result.reward >= warm.reward


def _pooled(instance, count, repair, destroy=None):
    """(data, pool, best): ``count`` plans built by ``repair`` from empty routes (then
    ``destroy``, if given) pooled, and the best of them."""
    data = SearchData.from_instance(instance)
    rng = np.random.default_rng(0)
    pool = RoutePool(data)
    best = None
    for _ in range(count):
        state = SearchState.from_routes(data, [[] for _ in range(instance.num_uavs)])
        repair(data, state, rng)
        if destroy is not None:
            destroy(data, state, rng)
        pool.collect(state)
        if best is None or state.better_than(best):
            best = state
    return data, pool, best


def test_recombination_packs_at_least_the_incumbent():
    data, pool, best = _pooled(INSTANCE, 20, operators.reward_insertion)
    rng = np.random.default_rng(1)
    worse = best.copy()
    operators.random_removal(data, worse, rng)
    packed = pool.recombine(worse, 10.0)
    assert packed is not None and packed.reward >= best.reward
    _check_consistent(data, packed)


def test_packing_under_a_tiny_limit_keeps_the_incumbent():
    """HiGHS starts from the incumbent's routes: a limit too short to search returns a plan
    at least as good, never a worse packing."""
    instance = etop.suite_instance("medium-01")
    data, pool, best = _pooled(instance, 200, operators.ratio_insertion,
                               operators.random_removal)
    own = etop.packing.plan_columns(best.plan(), data.uav_class)
    copies = np.bincount(data.uav_class)
    rewards = data.reward[1 : data.num_targets + 1]
    _, value, chosen = etop.packing.solve_packing(rewards, copies, pool.columns(),
                                                  time_limit=1e-3, presolve=False,
                                                  incumbent=own)
    assert value >= best.reward
    served = [t for _, route in chosen for t in route]
    assert len(served) == len(set(served))
    with pytest.raises(ValueError, match="twice"):
        etop.packing.solve_packing(rewards, copies, pool.columns(), incumbent=own + own[:1])


def test_a_fruitless_recombination_that_ran_out_of_time_halves_the_next_limit(monkeypatch):
    instance = etop.suite_instance("medium-01")
    _, pool, best = _pooled(instance, 200, operators.ratio_insertion,
                            operators.random_removal)
    outcomes = iter([(False, 0.0, []), (True, 0.0, [])])
    monkeypatch.setattr(recombine, "solve_packing", lambda *args, **kwargs: next(outcomes))
    assert pool.recombine(best, 1.0) is None and pool.share == 0.5
    assert pool.recombine(best, 1.0) is None and pool.share == 0.5  # proven: no better plan


def test_a_researcher_recombines_the_parts_from_python():
    calls = []

    def drop_first(data, state, rng):
        calls.append(state.reward)
        used = np.flatnonzero(state.lengths > 0)
        if used.size:
            operators._remove_targets(state.routes, state.lengths, state.owner,
                                      state.routes[used[0], :1].copy())
        state.refresh(data)

    data = SearchData.from_instance(INSTANCE)
    rng = np.random.default_rng(0)
    state = SearchState.from_routes(data, [[] for _ in range(INSTANCE.num_uavs)])
    search = ALNS([drop_first], [operators.ratio_insertion])
    outcome = search.iterate(data, state, criteria.HillClimbing(), criteria.MaxIterations(25),
                             rng)
    assert len(calls) == 25 and outcome.iterations == 25
    _check_consistent(data, outcome.best)
    assert outcome.best.reward > 0


def test_stopping_criteria_compose():
    stop = criteria.AnyOf((criteria.MaxIterations(100), criteria.NoImprovement(3)))
    # three iterations without a new best: the call before iteration 3 stops
    assert [stop(i, 0.0, False) for i in range(4)] == [False, False, False, True]
    patience = criteria.NoImprovement(2)
    assert [patience(i, 0.0, i == 3) for i in range(7)] == [False, False, True, False,
                                                            False, True, True]
    assert stop.progress(50, 0.0) == 0.5
    assert criteria.MaxRuntime(2.0).progress(0, 1.0) == 0.5


def test_an_iteration_limit_paces_a_timed_run_and_the_time_limit_only_caps_it(monkeypatch):
    # Paced by the clock, the acceptance threshold and the recombination points of a run
    # depended on the machine's speed: the exact solver's incumbents varied from run to run.
    cap = criteria.TimeCap(2.0)
    paced = criteria.AnyOf((criteria.MaxIterations(100), cap))
    assert paced.progress(10, 1.5) == pytest.approx(0.1)
    assert not cap(0, 1.9, False) and cap(0, 2.0, False)
    from etop.heuristics.search import solver

    etop.get_solver("alns").prepare()  # its warm-up runs are not the ones looked at
    stops = []
    original = solver.ALNS.iterate

    def recording(self, data, initial, accept, stop, *args, **kwargs):
        stops.append(stop)
        return original(self, data, initial, accept, stop, *args, **kwargs)

    monkeypatch.setattr(solver.ALNS, "iterate", recording)
    instance = etop.suite_instance("small-00")
    timed = etop.solve(instance, "alns", seed=3, iterations=50, time_limit=30.0)
    untimed = etop.solve(instance, "alns", seed=3, iterations=50)
    assert timed.routes == untimed.routes
    etop.solve(instance, "alns", seed=3, time_limit=0.2)
    kinds = [{type(member) for member in stop.criteria} for stop in stops]
    assert kinds == [{criteria.MaxIterations, criteria.TimeCap}, {criteria.MaxIterations},
                     {criteria.MaxRuntime}]


@pytest.mark.parametrize("end_point", [False, True])
def test_pyvrp_plans_are_feasible_and_near_the_optimum_on_tiny_instances(end_point):
    pytest.importorskip("pyvrp")
    for index, instance, optimum in solved_tiny_instances(8, 3, end_point):
        result = etop.solve(instance, "pyvrp", seed=index, iterations=300)
        assert etop.evaluate(instance, result.routes).feasible
        assert 0.8 * optimum - 1e-9 <= result.reward <= optimum + 1e-9


@pytest.mark.parametrize("end_point", [False, True])
def test_pyvrp_serve_all_serves_every_reachable_target_exactly_where_a_plan_can(end_point):
    outcomes = set()
    for index, instance, optimum in solved_tiny_instances(12, 3, end_point):
        result = etop.solve(instance, "pyvrp", seed=index, iterations=300, serve_all=True)
        evaluation = etop.evaluate(instance, result.routes)
        assert evaluation.feasible
        can = optimum >= instance.reachable_reward - 1e-9  # the brute force serves them all
        assert result.status == ("feasible" if can else "no_solution")
        assert evaluation.reward == (instance.reachable_reward if can else 0.0)
        outcomes.add(can)
        if can:  # under a time limit the first such plan ends the run, not the limit
            timed = etop.solve(instance, "pyvrp", seed=index, time_limit=5, serve_all=True)
            assert timed.status == "feasible" and timed.seconds < 5
    assert outcomes == {False, True}


def test_the_scale_study_suites_follow_the_paper_rule():
    xl, xxl = etop.suite_instance("xl-03"), etop.suite_instance("xxl-tight-00")
    assert (xl.num_uavs, xl.n, xl.tmax) == (30, 300, pytest.approx(30000 / 15))
    assert (xxl.num_uavs, xxl.n, xxl.tmax) == (50, 1000, pytest.approx(50000 / 15 * 0.5))
    assert [i.name for i in etop.suite("xl-tight")][-1] == "xl-tight-09"


@pytest.mark.parametrize(("routes", "message"), [
    ([[99]], "unknown target 99"),
    ([[1, 1]], "target 1 is served twice (by UAV 0)"),
])
def test_an_invalid_warm_start_is_a_one_line_error(routes, message):
    instance = etop.suite_instance("small-00")
    plan = routes + [[] for _ in range(instance.num_uavs - 1)]
    with pytest.raises(etop.EtopError, match=f"warm_start: .*{re.escape(message)}"):
        etop.solve(instance, "best", iterations=1, warm_start=plan)


def test_no_improvement_counts_iterations_only():
    """A recombination pass is not an extra iteration for the stopping criterion."""
    data = SearchData.from_instance(INSTANCE)
    rng = np.random.default_rng(0)
    state = SearchState.from_routes(data, [[] for _ in range(INSTANCE.num_uavs)])
    operators.ratio_insertion(data, state, rng)
    search = ALNS([operators.random_removal], [operators.ratio_insertion])
    outcome = search.iterate(data, state, criteria.HillClimbing(), criteria.AnyOf(
        (criteria.MaxIterations(40),)), rng, pool=RoutePool(data), recombine_seconds=5.0)
    assert outcome.iterations == 40 and outcome.recombinations == 4


def test_patience_stops_the_search_after_iterations_without_a_new_best():
    # The exact solver's incumbent calls rely on it to leave easy instances early.
    instance = etop.generate("small", 7, num_uavs=3, num_targets=12, map_size=2000)
    full = etop.solve(instance, "alns", seed=0)
    patient = etop.solve(instance, "alns", seed=0, patience=50)
    assert etop.evaluate(instance, patient.routes).feasible
    assert full.stats["iterations"] == 5000
    assert 50 <= patient.stats["iterations"] < 1000
