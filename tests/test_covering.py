"""The covering test (no plan serves every rewarded target) against brute force and the
published best-known values of the Chao instances."""

from __future__ import annotations

import numpy as np
import pytest
from oracle import brute_force_optimum, random_tiny_instance, with_end_point

import etop
from etop import chao, evaluate
from etop.models.covering import covered_targets, covering_bound, route_budget
from etop.models.covering_mip import cover_with_routes


@pytest.mark.parametrize("end_point", [False, True])
def test_never_refutes_a_plan_that_serves_every_target(end_point: bool) -> None:
    # Random tiny instances with time limits around what serving every target needs: where
    # brute force finds a plan serving all, the test must not call it impossible; where it
    # finds none, the test shows it on a good share.
    rng = np.random.default_rng(41 + end_point)
    impossible = proven = 0
    for trial in range(80):
        instance = random_tiny_instance(rng, f"tiny-{trial}")
        if end_point:
            instance = with_end_point(instance)
        instance = instance.replace(tmax=instance.tmax * float(rng.uniform(0.3, 2.0)))
        optimum, _ = brute_force_optimum(instance)
        shown = covering_bound(instance).bound < instance.reachable_reward
        if optimum >= instance.reachable_reward - 1e-9:
            assert not shown, trial
        else:
            impossible += 1
            proven += shown
    assert impossible > 15 and proven > impossible / 2


def test_never_refutes_a_published_chao_plan() -> None:
    # The covering bound is never below a best-known value (where the best-known plan serves
    # every reachable target, the test must fail), and it is below the total on most.
    shown = 0
    for name in chao.names():
        instance = chao.load(name)
        bound = covering_bound(instance).bound
        assert chao.best_known(name) <= bound, name
        shown += bound < instance.reachable_reward
    assert shown > 200


def test_a_budget_that_service_times_cancel_to_zero_still_holds_a_plan() -> None:
    # One slow UAV, four targets at the depot: the distance budget, tmax x speed less the
    # service time x speed, is a rounding error away from 0 (it came out -3.6e-15). A plan
    # serving all four fits, so the test must not say otherwise.
    instance = etop.Instance(name="cancel", depot=(5.0, 5.0), x=[5.0] * 4, y=[5.0] * 4,
                             reward=[1.0] * 4, service=[1.69, 2.9, 28.97, 19.73],
                             speeds=[0.3], tmax=53.28999994671)
    assert evaluate(instance, [[2, 1, 4, 3]]).feasible
    assert covering_bound(instance).bound == instance.reachable_reward == 4.0


def test_exact_reports_the_covering_bound_where_column_generation_cannot_converge() -> None:
    # Chao's p4.2.r (2 UAVs, 98 targets, routes of about 50): in 5 s column generation gives
    # no bound below the total 1306, the covering test does (1305).
    instance = chao.load("p4.2.r")
    etop.solve(etop.suite_instance("small-00"), "exact")  # compiled before the clock
    result = etop.solve(instance, "exact", time_limit=5)
    assert evaluate(instance, result.plan).feasible
    assert result.bound <= instance.reachable_reward - 1
    assert result.bound >= chao.best_known("p4.2.r")


@pytest.mark.parametrize("end_point", [False, True])
def test_the_covering_mip_agrees_with_brute_force(end_point: bool) -> None:
    # Each number of routes the MIP excludes must be one no plan serving every target uses,
    # and each plan it returns must pass the evaluator and serve them all.
    rng = np.random.default_rng(7 + end_point)
    excluded = plans = 0
    for trial in range(60):
        instance = random_tiny_instance(rng, f"tiny-{trial}")
        if end_point:
            instance = with_end_point(instance)
        instance = instance.replace(tmax=instance.tmax * float(rng.uniform(0.3, 2.0)))
        targets = covered_targets(instance)
        if targets.size < 2:
            continue
        optimum, best = brute_force_optimum(instance)
        used = sum(1 for route in best if route)
        for routes in range(1, min(instance.num_uavs, targets.size) + 1):
            answer = cover_with_routes(instance, targets, routes,
                                       route_budget(instance, targets, routes), np.inf)
            if answer.excluded:
                excluded += 1
                assert not (optimum >= instance.reachable_reward - 1e-9 and routes == used), \
                    trial
            if answer.plan is not None:
                plans += 1
                evaluation = evaluate(instance, answer.plan)
                assert evaluation.feasible, trial
                assert evaluation.reward == pytest.approx(instance.reachable_reward), trial
            if len(set(instance.speeds)) == 1:  # (any routes fit any UAV: always decided)
                assert answer.excluded or answer.plan is not None, trial
    assert excluded > 10 and plans > 10


def test_the_covering_mip_closes_what_held_karp_cannot_on_chao_p4_2_s() -> None:
    # p4.2.s: the shortest 2-route cover (229.77) is within the 230 two UAVs fly, so
    # Held-Karp cannot decide; T_max does, through infeasible segments: no plan serves all
    # 98 targets, the bound is 1305, and the best-known plan (1304) stays below it.
    instance = chao.load("p4.2.s")
    assert covering_bound(instance).bound == instance.reachable_reward == 1306
    answer = covering_bound(instance, mip_deadline=np.inf)
    assert answer.bound == 1305 >= chao.best_known("p4.2.s")
    assert answer.plan is None
