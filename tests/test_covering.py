"""The covering test (no plan serves every rewarded target) against brute force and the
published best-known values of the Chao instances."""

from __future__ import annotations

import numpy as np
import pytest
from oracle import brute_force_optimum, random_tiny_instance, with_end_point

import etop
from etop import chao, evaluate
from etop.models.covering import serving_all_is_impossible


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
        shown = serving_all_is_impossible(instance)
        if optimum >= instance.reachable_reward - 1e-9:
            assert not shown, trial
        else:
            impossible += 1
            proven += shown
    assert impossible > 15 and proven > impossible / 2


def test_never_refutes_a_published_chao_plan() -> None:
    # Where the best-known plan serves every reachable target the test must fail; where it
    # succeeds, the best-known value lies at most at the total less the smallest reward.
    shown = 0
    for name in chao.names():
        instance = chao.load(name)
        if not serving_all_is_impossible(instance):
            continue
        shown += 1
        smallest = instance.reward[instance.reachable.any(axis=0)].min()
        assert chao.best_known(name) <= instance.reachable_reward - smallest, name
    assert shown > 200


def test_exact_reports_the_covering_bound_where_column_generation_cannot_converge() -> None:
    # Chao's p4.2.r (2 UAVs, 98 targets, routes of about 50): in 5 s column generation gives
    # no bound below the total 1306, the covering test does (1305).
    instance = chao.load("p4.2.r")
    etop.solve(etop.suite_instance("small-00"), "exact")  # compiled before the clock
    result = etop.solve(instance, "exact", time_limit=5)
    assert evaluate(instance, result.plan).feasible
    assert result.bound <= instance.reachable_reward - 1
    assert result.bound >= chao.best_known("p4.2.r")
