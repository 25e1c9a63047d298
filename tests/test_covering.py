"""The covering test (no plan serves every rewarded target) against brute force and the
published best-known values of the Chao instances."""

from __future__ import annotations

import numpy as np
import pytest
from oracle import brute_force_optimum, cover_route_counts, random_tiny_instance, with_end_point

import etop
from etop import chao, evaluate
from etop.models.covering import covered_targets, covering_bound, route_budget
from etop.models.covering_mip import cover_with_routes


def _near_covering(seed: int, count: int, end_point: bool):
    """``(trial, instance)``: random tiny instances (with an end point when ``end_point``)
    whose T_max is 0.3-2 times the generator's, around what serving every target needs."""
    rng = np.random.default_rng(seed)
    for trial in range(count):
        instance = random_tiny_instance(rng, f"tiny-{trial}")
        if end_point:
            instance = with_end_point(instance)
        yield trial, instance.replace(tmax=instance.tmax * float(rng.uniform(0.3, 2.0)))


@pytest.mark.parametrize("end_point", [False, True])
def test_never_refutes_a_plan_that_serves_every_target(end_point: bool) -> None:
    # Random tiny instances with time limits around what serving every target needs: where
    # brute force finds a plan serving all, the test must not call it impossible; where it
    # finds none, the test shows it on a good share.
    impossible = proven = 0
    for trial, instance in _near_covering(41 + end_point, 80, end_point):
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


def test_exact_reports_the_covering_bound_where_column_generation_cannot_converge(
        monkeypatch) -> None:
    # Chao's p4.2.r (2 UAVs, 98 targets, routes of about 50): in 5 s column generation gives
    # no bound below the total 1306, the covering test does (1305), and the tree starts
    # from it (so no search for a plan serving every target can start).
    from etop.models.branch_price import BranchAndPrice

    started_from = []
    run = BranchAndPrice.run

    def spy(search, upper_bound):
        started_from.append(upper_bound)
        return run(search, upper_bound)

    monkeypatch.setattr(BranchAndPrice, "run", spy)
    instance = chao.load("p4.2.r")
    etop.solve(etop.suite_instance("small-00"), "exact")  # compiled before the clock
    started_from.clear()
    result = etop.solve(instance, "exact", time_limit=5)
    assert evaluate(instance, result.plan).feasible
    assert result.bound <= instance.reachable_reward - 1
    assert result.bound >= chao.best_known("p4.2.r")
    assert started_from == [instance.reachable_reward - 1]
    assert result.stats["bound_source"] == "covering" and result.stats["serve_all"] is None


@pytest.mark.parametrize("end_point", [False, True])
@pytest.mark.parametrize("scale", [1.0, 1e-5])
def test_the_covering_mip_agrees_with_brute_force(end_point: bool, scale: float) -> None:
    # For each number of routes: excluded only when brute force finds no plan serving every
    # target with that many non-empty routes; a plan returned passes the evaluator and serves
    # them all. Also at coordinates near 1e-5, where HiGHS' absolute tolerances exceed the
    # budget's slack (an optimum there once came out above the budget, a cover within it).
    excluded = plans = 0
    for trial, instance in _near_covering(7 + end_point, 60, end_point):
        if scale != 1.0:
            end = None if instance.end is None else tuple(scale * c for c in instance.end)
            instance = instance.replace(x=instance.x * scale, y=instance.y * scale, end=end,
                                        service=instance.service * scale,
                                        tmax=instance.tmax * scale)
        targets = covered_targets(instance)
        if targets.size < 2:
            continue
        counts = cover_route_counts(instance, targets)
        for routes in range(1, min(instance.num_uavs, targets.size) + 1):
            answer = cover_with_routes(instance, targets, routes,
                                       route_budget(instance, targets, routes), np.inf)
            if answer.excluded:
                excluded += 1
                assert routes not in counts, trial
            if answer.plan is not None:
                plans += 1
                evaluation = evaluate(instance, answer.plan)
                assert evaluation.feasible, trial
                assert evaluation.reward == pytest.approx(instance.reachable_reward), trial
            if len(set(instance.speeds)) == 1:  # (any routes fit any UAV: always decided)
                assert answer.excluded or answer.plan is not None, trial
    assert excluded > 10 and plans > 10


def test_the_exact_solver_takes_a_plan_of_the_covering_mip() -> None:
    # p4.3.b (3 UAVs, Held-Karp at 0.994 of the budget): without an incumbent heuristic the
    # covering MIP finds a plan that serves every target, and that proves it.
    instance = chao.load("p4.3.b")
    etop.solve(etop.suite_instance("small-00"), "exact")  # compiled before the clock
    result = etop.solve(instance, "exact", time_limit=30, incumbent_method="none")
    assert result.status == "optimal" and result.stats["proof"] == "collect_all"
    assert evaluate(instance, result.plan).reward == instance.reachable_reward == 38
    assert result.seconds < 30


def test_the_covering_mip_closes_what_held_karp_cannot_on_chao_p4_2_s() -> None:
    # p4.2.s: the shortest 2-route cover (229.77) is within the 230 two UAVs fly, so
    # Held-Karp cannot decide; T_max does, through infeasible segments: no plan serves all
    # 98 targets, the bound is 1305, and the best-known plan (1304) stays below it.
    instance = chao.load("p4.2.s")
    assert covering_bound(instance).bound == instance.reachable_reward == 1306
    answer = covering_bound(instance, mip_deadline=np.inf)
    assert answer.bound == 1305 >= chao.best_known("p4.2.s")
    assert answer.plan is None


def test_the_covering_mip_holds_at_tiny_coordinates() -> None:
    # Coordinates near 1e-6: HiGHS' absolute tolerances are larger than the budget's slack.
    # A plan serves all six targets (brute force), so the covering bound must stay 6; an
    # unscaled MIP reported an optimum above the budget here and gave 5.
    scale = 1e-6
    instance = etop.Instance(name="tiny-coordinates", depot=(0.0, 0.0),
                             x=np.array([0, 1, 0, 0, -1, 3.0]) * scale,
                             y=np.array([3, -3, 3, -1, 1, 3.0]) * scale, reward=[1.0] * 6,
                             service=np.array([9, 2, 1, 4, 8, 14.0]) * scale, speeds=[3.0],
                             tmax=4.229016053088925e-05)
    assert brute_force_optimum(instance)[0] == 6
    assert covering_bound(instance, mip_deadline=np.inf).bound == 6
