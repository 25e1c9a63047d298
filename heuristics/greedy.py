"""Greedy insertion: a fast deterministic baseline and a warm start for the exact solvers.

Repeatedly inserts the (target, UAV, position) with the highest reward per unit of added
route time that keeps the route within T_max, until nothing fits. Candidate insertions are
scored with numpy, all targets and positions of a UAV at once.
"""

from __future__ import annotations

import numpy as np

from etop.evaluate import route_time
from etop.instance import Instance
from etop.result import FEASIBLE, Result
from etop.solvers import Solver


def greedy_routes(instance: Instance) -> list[list[int]]:
    """Routes built by best reward-per-added-time insertion (target ids 1..n)."""
    n, has_end = instance.n, instance.end is not None
    routes: list[list[int]] = [[] for _ in range(instance.num_uavs)]
    times = np.zeros(instance.num_uavs)
    free = np.ones(n + 1, dtype=bool)
    free[0] = False
    limit = instance.tmax + instance.tolerance
    service = instance.service_with_depot
    while free.any():
        best = (-1.0, -1, -1, -1)  # ratio, uav, target, position
        candidates = np.flatnonzero(free)
        for k, route in enumerate(routes):
            travel = instance.travel_time[k]
            path = np.array([0, *route] + ([n + 1] if has_end else []))
            before = path if not has_end else path[:-1]
            added = travel[before][:, candidates] + service[candidates][None, :]
            if has_end:
                after = path[1:]
                added += travel[candidates][:, after].T - travel[before, after][:, None]
                if not route:  # an unused UAV takes no time, not the direct depot-end leg
                    added += travel[0, n + 1]
            elif route:
                # Without an end point a target may also go between two route stops.
                inner_before, inner_after = path[:-1], path[1:]
                added[:-1] += (travel[candidates][:, inner_after].T
                               - travel[inner_before, inner_after][:, None])
            fits = times[k] + added <= limit
            if not fits.any():
                continue
            ratio = np.where(fits, instance.reward_with_depot[candidates][None, :]
                             / np.maximum(added, 1e-12), -1.0)
            position, column = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
            if ratio[position, column] > best[0]:
                best = (float(ratio[position, column]), k, int(candidates[column]),
                        int(position))
        if best[1] < 0:
            break
        _, k, target, position = best
        routes[k].insert(position, target)
        free[target] = False
        times[k] = route_time(instance, k, routes[k])
    return routes


def solve_greedy(instance: Instance, *, seed: int | None = None,
                 time_limit: float | None = None) -> Result:
    """Greedy insertion (deterministic: the seed and time limit are not used)."""
    return Result.from_plan(instance, "greedy", greedy_routes(instance), FEASIBLE)


SOLVER = Solver("greedy", solve_greedy, deterministic=True,
                description="greedy best reward-per-time insertion (deterministic)")
