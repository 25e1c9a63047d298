"""The OR-Tools routing solver (heuristics/ortools_routing.py): feasibility, bounds, scaling."""

from __future__ import annotations

import numpy as np
import pytest
from oracle import brute_force_optimum, random_tiny_instance

import etop
from etop import EtopError, evaluate
from etop.heuristics.ortools_routing import REWARD_TICKS, arc_costs, time_ticks
from etop.result import FEASIBLE


@pytest.mark.parametrize("scale", ["small", "medium", "large"])
def test_generated_instances_get_feasible_plans(scale):
    instance = etop.generate(scale, seed=41)
    # A solution limit, not a clock, ends the search: the same plan on a loaded machine.
    result = etop.solve(instance, "ortools", time_limit=30, solution_limit=300)
    assert result.status == FEASIBLE, result.message
    assert evaluate(instance, result.plan).feasible
    assert result.reward >= etop.solve(instance, "greedy").reward
    rewards = [reward for _, reward in result.history]
    assert rewards == sorted(rewards)
    assert rewards[-1] == result.reward == evaluate(instance, result.plan).reward


@pytest.mark.parametrize("seed", range(40))
def test_tiny_instances_reach_the_oracle_optimum(seed):
    rng = np.random.default_rng(seed)
    instance = random_tiny_instance(rng)
    if seed % 4 == 0:
        end = (float(rng.integers(-30, 31)), float(rng.integers(-30, 31)))
        instance = instance.replace(end=end, tmax=1.5 * instance.tmax)
    elif seed % 4 == 1:
        instance = instance.replace(reward=instance.reward * 0.37)
    # The optimum is found within some 0.06 s (the slowest of these 40); 0.25 s leaves room
    # for a loaded machine.
    result = etop.solve(instance, "ortools", time_limit=0.25)
    optimum, _ = brute_force_optimum(instance)
    assert result.status == FEASIBLE, result.message
    assert evaluate(instance, result.plan).feasible
    assert result.reward == pytest.approx(optimum)


@pytest.mark.parametrize("strategy", ["PATH_CHEAPEST_ARC", "PARALLEL_CHEAPEST_INSERTION",
                                      "BEST_INSERTION", "ALL_UNPERFORMED"])
def test_every_first_solution_strategy_gives_a_feasible_plan(strategy):
    # Few targets: BEST_INSERTION's first solution alone can take over a second on medium.
    instance = etop.generate("small", seed=8, num_targets=12)
    result = etop.solve(instance, "ortools", time_limit=0.5, first_solution=strategy)
    assert evaluate(instance, result.plan).feasible and result.reward > 0


def test_a_solution_limit_makes_runs_reproducible():
    instance = etop.suite("small")[5]
    runs = [etop.solve(instance, "ortools", time_limit=60, solution_limit=40)
            for _ in range(2)]
    assert runs[0].routes == runs[1].routes


def test_integer_scaling_never_undercounts_time():
    instance = etop.suite("small")[0].replace(tmax=333.3333333)
    ticks, capacity = time_ticks(instance, 10**6)
    ticks = ticks[instance.uav_class]  # one matrix per speed class -> one per UAV
    scale = 10**6 / instance.tmax
    n = instance.n
    travel = instance.dist[None] / instance.speeds[:, None, None]
    exact = travel[:, 1:n + 1, 1:n + 1] + instance.service[None, None, :]
    assert np.all(ticks[:, 1:n + 1, 1:n + 1] >= exact * scale)
    assert np.all(ticks[:, 0, 1:n + 1] >= (travel[:, 0, 1:n + 1]
                                           + instance.service[None, :]) * scale)
    assert capacity <= instance.tmax * scale


def test_coarse_resolution_still_gives_feasible_plans():
    instance = etop.suite("small")[3]
    result = etop.solve(instance, "ortools", time_limit=0.3, resolution=100)
    assert evaluate(instance, result.plan).feasible


def test_tie_break_cost_of_any_plan_is_below_one_reward_unit():
    instance = etop.suite("small")[1]
    costs = arc_costs(instance)
    longest = np.sort(costs.reshape(-1))[::-1][: instance.n + instance.num_uavs]
    assert longest.sum() < REWARD_TICKS


def test_bad_parameters_raise():
    instance = etop.suite("small")[0]
    with pytest.raises(EtopError, match="first_solution"):
        etop.solve(instance, "ortools", first_solution="NO_SUCH_STRATEGY")
    with pytest.raises(EtopError, match="resolution"):
        etop.solve(instance, "ortools", resolution=1)
