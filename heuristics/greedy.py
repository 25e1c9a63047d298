"""Greedy insertion: a fast deterministic baseline and a warm start for the exact solvers.

Repeatedly inserts the (target, UAV, position) with the highest reward per unit of added
route time that keeps the route within T_max, until nothing fits (or the time limit stops it:
the plan so far is feasible). Candidate insertions are scored with numpy, all targets and
positions of a UAV at once, and only for the UAV whose route just changed: each step costs
O(route length x n) rather than O(n^2).
"""

from __future__ import annotations

import time

import numpy as np

from etop.evaluate import route_time
from etop.instance import Instance
from etop.result import FEASIBLE, TIME_LIMIT, Result
from etop.solvers import Solver


def _best_insertions(instance: Instance, uav: int, route: list[int], used: float,
                     free: np.ndarray, limit: float) -> tuple[np.ndarray, np.ndarray]:
    """Best ratio (reward per added time) and its position, for each of the ``free`` vertex
    ids, on UAV ``uav``'s ``route`` that already takes ``used`` time.

    The ratio is -1 where no position fits within ``limit``; among equal ratios the smallest
    position wins. Legs are ``dist / speed`` on demand (the evaluator's numbers): no (V, V)
    matrix per UAV is built.
    """
    n, has_end = instance.n, instance.end is not None
    dist, speed = instance.dist, instance.speeds[uav]
    path = np.array([0, *route] + ([n + 1] if has_end else []))
    before = path if not has_end else path[:-1]
    added = dist[np.ix_(before, free)] / speed + instance.service_with_depot[free][None, :]
    if has_end:
        after = path[1:]
        added += dist[np.ix_(free, after)].T / speed - (dist[before, after] / speed)[:, None]
        if not route:  # an unused UAV takes no time, not the direct depot-end leg
            added += dist[0, n + 1] / speed
    elif route:
        # Without an end point a target may also go between two route stops.
        inner_before, inner_after = path[:-1], path[1:]
        added[:-1] += (dist[np.ix_(free, inner_after)].T / speed
                       - (dist[inner_before, inner_after] / speed)[:, None])
    ratio = np.where(used + added <= limit,
                     instance.reward_with_depot[free][None, :] / np.maximum(added, 1e-12), -1.0)
    position = np.argmax(ratio, axis=0)  # the first (smallest) position of the best ratio
    return ratio[position, np.arange(free.size)], position


def greedy_routes(instance: Instance, deadline: float = np.inf) -> tuple[list[list[int]], bool]:
    """Routes built by best reward-per-added-time insertion (target ids 1..n).

    Each step inserts the (target, UAV, position) with the highest ratio over all UAVs (ties:
    the first UAV, then the smallest position, then the smallest target id). Only the route
    that received a target changes, so only its insertions are scored again; the other UAVs
    keep theirs. Returns ``(routes, complete)``: ``complete`` is False when ``deadline`` (a
    ``time.perf_counter()`` value) stopped the insertions; the routes are feasible either way.
    """
    n, K = instance.n, instance.num_uavs
    routes: list[list[int]] = [[] for _ in range(K)]
    times = np.zeros(K)
    limit = instance.build_limit
    # ratio[k, v] / position[k, v]: UAV k's best insertion of vertex v (-1: none fits, taken).
    ratio = np.full((K, n + 1), -1.0)
    position = np.zeros((K, n + 1), dtype=np.int64)
    free = np.arange(1, n + 1)
    changed = range(K)
    while free.size:
        if time.perf_counter() >= deadline:
            return routes, False
        for k in changed:
            ratio[k, free], position[k, free] = _best_insertions(instance, k, routes[k],
                                                                 times[k], free, limit)
        best_per_uav = ratio.max(axis=1)
        k = int(np.argmax(best_per_uav))
        if best_per_uav[k] < 0:
            break
        ties = np.flatnonzero(ratio[k] == best_per_uav[k])
        target = int(ties[np.argmin(position[k, ties])])
        routes[k].insert(int(position[k, target]), target)
        times[k] = route_time(instance, k, routes[k])
        ratio[:, target] = -1.0
        free = free[free != target]
        changed = (k,)
    return routes, True


def solve_greedy(instance: Instance, *, seed: int | None = None,
                 time_limit: float | None = None) -> Result:
    """Greedy insertion (deterministic: the seed is not used). With a ``time_limit`` it stops
    inserting when the limit is reached and returns the feasible partial plan with status
    ``time_limit``."""
    start = time.perf_counter()
    deadline = np.inf if time_limit is None else start + time_limit
    routes, complete = greedy_routes(instance, deadline)
    return Result.from_plan(instance, "greedy", routes, FEASIBLE if complete else TIME_LIMIT,
                            seconds=time.perf_counter() - start)


SOLVER = Solver("greedy", solve_greedy, deterministic=True,
                description="greedy best reward-per-time insertion")
