"""The oracle's two brute forces agree: pruned depth-first orders and Held-Karp subset times."""

from __future__ import annotations

import numpy as np
from oracle import _fastest_orders, feasible_orders, random_tiny_instance, with_end_point


def test_depth_first_orders_cover_exactly_the_subsets_held_karp_finds_in_time() -> None:
    rng = np.random.default_rng(41)
    compared = 0
    for trial in range(30):
        instance = random_tiny_instance(rng, f"tiny-{trial}")
        if trial % 2:
            instance = with_end_point(instance)
        times, _ = _fastest_orders(instance, 0)
        in_time = {mask for mask, time in enumerate(times)
                   if mask > 0 and time <= instance.build_limit}
        found = {sum(1 << (t - 1) for t in route) for route in feasible_orders(instance, 0)}
        assert found == in_time, trial
        compared += len(found)
    assert compared > 100
