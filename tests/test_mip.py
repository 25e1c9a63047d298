"""The flow MIP (models/flow_mip.py) against the brute-force oracle, and its edge cases."""

from __future__ import annotations

import numpy as np
import pytest
from oracle import brute_force_optimum, random_tiny_instance

import etop
from etop import EtopError, evaluate
from etop.models.flow_mip import build_flow_model, solve_mip
from etop.models.separation import fractional_violations, subtours
from etop.result import NO_SOLUTION, OPTIMAL, TIME_LIMIT


def _check_optimal(instance, **params):
    result = etop.solve(instance, "mip", **params)
    optimum, _ = brute_force_optimum(instance)
    assert result.status == OPTIMAL, (instance, result.message, result.stats)
    assert result.reward == pytest.approx(optimum)
    assert result.bound == pytest.approx(optimum)
    assert evaluate(instance, result.plan).feasible


@pytest.mark.parametrize("seed", range(120))
def test_default_model_proves_the_oracle_optimum(seed):
    _check_optimal(random_tiny_instance(np.random.default_rng(seed), f"tiny-{seed}"))


@pytest.mark.parametrize("seed", range(1000, 1040))
def test_three_index_model_proves_the_oracle_optimum(seed):
    _check_optimal(random_tiny_instance(np.random.default_rng(seed)), speed_classes=False)


@pytest.mark.parametrize("seed", range(2000, 2030))
@pytest.mark.parametrize("speed_classes", [True, False])
def test_end_point_instances_are_solved_exactly(seed, speed_classes):
    rng = np.random.default_rng(seed)
    instance = random_tiny_instance(rng)
    end = (float(rng.integers(-30, 31)), float(rng.integers(-30, 31)))
    _check_optimal(instance.replace(end=end, tmax=1.5 * instance.tmax),
                   speed_classes=speed_classes)


@pytest.mark.parametrize("seed", range(3000, 3012))
def test_fractional_rewards_are_solved_exactly(seed):
    instance = random_tiny_instance(np.random.default_rng(seed))
    instance = instance.replace(reward=instance.reward * 0.37)
    assert not instance.has_integer_rewards
    _check_optimal(instance, mip_gap=1e-9)


def test_time_limit_with_an_incumbent_keeps_a_valid_bound():
    instance = etop.suite("small")[0]
    greedy = etop.solve(instance, "greedy")
    result = etop.solve(instance, "mip", time_limit=2.0, incumbent_method="greedy")
    assert result.status == TIME_LIMIT
    assert evaluate(instance, result.plan).feasible
    assert result.reward >= greedy.reward
    assert result.reward <= result.bound <= instance.reachable_reward
    assert result.stats["gap"] == pytest.approx((result.bound - result.reward) / result.bound)


def test_time_limit_without_an_incumbent_reports_no_solution():
    instance = etop.suite("small")[1]
    result = etop.solve(instance, "mip", time_limit=1e-3)
    assert result.status == NO_SOLUTION
    assert result.routes == [[] for _ in range(instance.num_uavs)]
    assert result.bound == instance.reachable_reward


def test_nothing_reachable_is_optimal_with_reward_zero():
    instance = random_tiny_instance(np.random.default_rng(5)).replace(
        x=[500.0, -400.0], y=[300.0, 0.0], reward=[3.0, 4.0], service=[1.0, 0.0])
    instance = instance.replace(tmax=10.0)
    assert not instance.reachable.any()
    for speed_classes in (True, False):
        result = solve_mip(instance, speed_classes=speed_classes)
        assert result.status == OPTIMAL
        assert result.reward == 0.0 and result.bound == 0.0


def test_warm_start_is_accepted_and_never_lost():
    rng = np.random.default_rng(11)
    instance = random_tiny_instance(rng)
    optimum, plan = brute_force_optimum(instance)
    result = etop.solve(instance, "mip", warm_start=plan)
    assert result.status == OPTIMAL and result.reward == pytest.approx(optimum)
    assert result.history[0][1] == pytest.approx(optimum)
    small = etop.suite("small")[2]
    greedy = etop.solve(small, "greedy")
    started = etop.solve(small, "mip", time_limit=1.0, warm_start=greedy.plan)
    assert started.history[0][1] == greedy.reward
    assert started.reward >= greedy.reward


def test_bad_input_raises_clear_errors():
    instance = etop.suite("small")[0]
    with pytest.raises(EtopError, match="warm_start plan is infeasible"):
        solve_mip(instance, warm_start=[list(range(1, 31))] + [[]] * 4)
    with pytest.raises(EtopError, match="not a Pyomo solver"):
        solve_mip(instance, solver="no-such-solver")
    with pytest.raises(EtopError, match="unknown method"):
        solve_mip(instance, incumbent_method="no-such-heuristic")


def test_preprocessing_drops_unreachable_targets_and_arcs():
    instance = etop.suite("small")[0]
    plain = build_flow_model(instance, speed_classes=False)
    for g, group in enumerate(plain.groups):
        assert group.targets == [i + 1 for i in np.flatnonzero(instance.reachable[g])]
        for i, j in group.arcs:
            if i and j:
                travel = instance.leg_times(g)
                time = (travel[0, i] + instance.service[i - 1]
                        + travel[i, j] + instance.service[j - 1])
                assert time <= instance.tmax + instance.tolerance
    classes = build_flow_model(instance, speed_classes=True)
    assert len(classes.groups) == len(instance.speed_classes())
    assert len(classes.model.x) < len(plain.model.x)


def test_min_cut_separation_finds_a_detached_cycle():
    arcs = {(0, 1): 1.0, (1, 0): 1.0, (2, 3): 0.9, (3, 2): 0.9, (2, 0): 0.1, (0, 3): 0.1}
    served = {1: 1.0, 2: 1.0, 3: 1.0}
    found = fractional_violations(4, arcs, served, tol=1e-3)
    assert [(set(s), round(v, 6)) for s, _, v in found] == [({2, 3}, 0.9)]
    assert fractional_violations(4, {(0, 1): 1.0, (1, 0): 1.0}, {1: 1.0}, 1e-3) == []


def test_subtours_splits_paths_and_cycles():
    paths, cycles = subtours({-1: 4, 4: 2, 2: 0, -2: 1, 1: 0, 3: 5, 5: 3})
    assert paths == [[4, 2], [1]]
    assert cycles == [[3, 5]]
