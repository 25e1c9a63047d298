"""The set-packing MIP (etop/packing.py) against the brute-force oracle, in this process and in
the child process that a large pool under a time limit runs in."""

from __future__ import annotations

import time

import numpy as np
import pytest
from oracle import brute_force_optimum, feasible_orders, random_tiny_instance

import etop.packing

_popen = etop.packing.subprocess.Popen

def _one_class_cases(count: int):
    """Tiny instances with one speed class, every route of it as a column, and the optimum."""
    rng = np.random.default_rng(43)
    cases = []
    while len(cases) < count:
        instance = random_tiny_instance(rng)
        if len(instance.speed_classes()) != 1 or instance.n < 5:
            continue
        columns = [(0, route) for route in feasible_orders(instance, 0)]
        cases.append((instance, columns, brute_force_optimum(instance)[0]))
    return cases


@pytest.mark.parametrize("child", [False, True])
def test_packing_every_route_gives_the_optimum(child: bool, monkeypatch) -> None:
    started = []
    monkeypatch.setattr(etop.packing.subprocess, "Popen",
                        lambda *args, **kwargs: started.append(1) or _popen(*args, **kwargs))
    if child:  # every pool is "large"
        monkeypatch.setattr(etop.packing, "LARGE_POOL", 1)
    for instance, columns, optimum in _one_class_cases(6):
        proven, value, chosen = etop.packing.solve_packing(
            instance.reward, [instance.num_uavs], columns, presolve=True, time_limit=30.0)
        assert proven and value == pytest.approx(optimum)
        served = [t for _, route in chosen for t in route]
        assert len(served) == len(set(served)) and len(chosen) <= instance.num_uavs
    assert bool(started) == child


def test_a_child_past_its_limit_is_killed_and_the_incumbent_returned(monkeypatch) -> None:
    monkeypatch.setattr(etop.packing, "LARGE_POOL", 1)
    monkeypatch.setattr(etop.packing, "CHILD_GRACE", 0.0)
    instance, columns, _ = _one_class_cases(1)[0]
    incumbent = columns[:1]
    start = time.perf_counter()
    proven, value, chosen = etop.packing.solve_packing(
        instance.reward, [instance.num_uavs], columns, presolve=True, time_limit=1e-3,
        incumbent=incumbent)
    assert time.perf_counter() - start < 1.0
    assert not proven and chosen == incumbent
    assert value == pytest.approx(instance.reward[np.asarray(incumbent[0][1]) - 1].sum())
