"""The oracle's brute forces agree: pruned depth-first orders against every permutation, and
against Held-Karp's fastest order of every subset."""

from __future__ import annotations

import itertools

import numpy as np
from oracle import _fastest_orders, feasible_orders, random_tiny_instance, with_end_point

from etop.evaluate import route_time


def _cases(count: int, seed: int):
    rng = np.random.default_rng(seed)
    for trial in range(count):
        instance = random_tiny_instance(rng, f"tiny-{trial}")
        yield (with_end_point(instance) if trial % 2 else instance), rng


def test_depth_first_orders_are_every_permutation_in_time() -> None:
    listed = 0
    for instance, rng in _cases(40, seed=42):
        if instance.n > 7:
            continue
        allowed = rng.random(instance.n + 1) < 0.8
        targets = [t for t in range(1, instance.n + 1) if allowed[t]]
        truth = {route for size in range(1, len(targets) + 1)
                 for route in itertools.permutations(targets, size)
                 if route_time(instance, 0, route) <= instance.build_limit}
        assert set(feasible_orders(instance, 0, allowed)) == truth, instance.name
        listed += len(truth)
    assert listed > 100


def test_depth_first_orders_cover_exactly_the_subsets_held_karp_finds_in_time() -> None:
    compared = 0
    for instance, _ in _cases(30, seed=41):
        times, _ = _fastest_orders(instance, 0)
        in_time = {mask for mask, time in enumerate(times)
                   if mask > 0 and time <= instance.build_limit}
        found = {sum(1 << (t - 1) for t in route) for route in feasible_orders(instance, 0)}
        assert found == in_time, instance.name
        compared += len(found)
    assert compared > 100
