"""Solvers for the batch tests, registered when this module is imported (in a test, in a
subprocess started by a test, or in a pool worker that imports it by the task's module name).

* ``slow``: seeded, sleeps ``delay`` seconds, then returns a seed-dependent prefix of the
  greedy plan with a short history;
* ``boom``: raises RuntimeError on odd seeds, solves like ``slow`` (no delay) on even ones.
"""

from __future__ import annotations

import time

import numpy as np

import etop
from etop.result import FEASIBLE, Result


def slow(instance: etop.Instance, *, seed: int | None = None, time_limit: float | None = None,
         delay: float = 0.2) -> Result:
    time.sleep(delay)
    routes = etop.solve(instance, "greedy").routes
    rng = np.random.default_rng(seed)
    keep = [route[: int(rng.integers(0, len(route) + 1))] for route in routes]
    plan_reward = etop.evaluate(instance, keep).reward
    return Result.from_plan(instance, "slow", keep, FEASIBLE,
                            history=[[0.0, 0.0], [delay, plan_reward]])


def boom(instance: etop.Instance, *, seed: int | None = None,
         time_limit: float | None = None) -> Result:
    if seed is not None and seed % 2:
        raise RuntimeError(f"odd seed {seed}")
    return slow(instance, seed=seed, delay=0.0)


etop.register("slow", slow)
etop.register("boom", boom)


def tiny_instances(count: int = 3) -> list[etop.Instance]:
    """Small generated instances (8 targets, 3 UAVs) with unique names."""
    return [etop.generate("small", 100 + i, num_targets=8, num_uavs=3, name=f"tiny-{i}")
            for i in range(count)]
