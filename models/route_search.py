"""Ruin-and-recreate local search over plans: the exact solver's incumbent finder.

Each round removes a cluster of nearby visited targets (a random target and its nearest visited
neighbours) or a random handful, re-inserts the unvisited targets by cheapest feasible insertion
over all UAVs (in a random one of three orders: largest reward first, farthest from the depot
first, random), shortens every route with 2-opt and relocation moves, and lets each still
unvisited target take a visited one's place when that one fits in another route. A round is kept
when it does not lose reward and does not lengthen the total route time by more than a small
tolerance; a reward gain is always kept. Times follow the evaluator (no return leg; with an end
point the last leg counts). Randomness comes only from the numpy Generator passed in.
"""

from __future__ import annotations

import time

import numba
import numpy as np

from etop.instance import Instance
from etop.models.pricing import now
from etop.plan import Plan

ACCEPT = 1.01  # an equal-reward round may lengthen the total time by this factor


@numba.njit(cache=True)
def _route_time(travel, service, route, length, end):
    if length == 0:
        return 0.0
    total = travel[0, route[0]] + service[route[0]]
    for p in range(1, length):
        total += travel[route[p - 1], route[p]] + service[route[p]]
    if end >= 0:
        total += travel[route[length - 1], end]
    return total


@numba.njit(cache=True)
def _insertion_cost(travel, service, route, length, end, j, pos):
    """Added time of inserting vertex j before position pos (pos == length: append)."""
    prev = 0 if pos == 0 else route[pos - 1]
    if pos < length:
        nxt = route[pos]
        return travel[prev, j] + service[j] + travel[j, nxt] - travel[prev, nxt]
    if end >= 0:
        return travel[prev, j] + service[j] + travel[j, end] - travel[prev, end]
    return travel[prev, j] + service[j]


@numba.njit(cache=True)
def _improve_route(travel, service, route, length, end):
    """2-opt and single-target relocation until no move shortens the route."""
    best = _route_time(travel, service, route, length, end)
    improved = True
    trial = np.empty(length, dtype=np.int64)
    while improved:
        improved = False
        for a in range(length - 1):
            for b in range(a + 1, length):
                trial[:length] = route[:length]
                trial[a:b + 1] = route[a:b + 1][::-1]
                t = _route_time(travel, service, trial, length, end)
                if t < best - 1e-9:
                    route[:length] = trial[:length]
                    best, improved = t, True
        for a in range(length):
            for b in range(length):
                if a == b:
                    continue
                trial[:length] = route[:length]
                moved = trial[a]
                if a < b:
                    trial[a:b] = route[a + 1:b + 1]
                else:
                    trial[b + 1:a + 1] = route[b:a]
                trial[b] = moved
                t = _route_time(travel, service, trial, length, end)
                if t < best - 1e-9:
                    route[:length] = trial[:length]
                    best, improved = t, True
    return best


@numba.njit(cache=True)
def _recreate(travel, service, reward, routes, lengths, times, owner, limit, end, rng):
    order = np.flatnonzero(owner < 0)[1:]
    mode = rng.random()
    if mode < 0.5:
        keys = -reward[order] - 0.5 * rng.random(order.size)
    elif mode < 0.8:  # far targets first: they have the fewest places to go
        keys = -travel[0, 0, order] * (1.0 + 0.2 * rng.random(order.size))
    else:
        keys = rng.random(order.size)
    order = order[np.argsort(keys)]
    for j in order:
        _, k, pos = _best_insertion(travel, service, routes, lengths, times, limit, end, j, -1)
        if k >= 0:
            _insert(travel, service, routes, lengths, times, owner, end, j, k, pos)


@numba.njit(cache=True)
def _remove(routes, lengths, owner, j):
    k = owner[j]
    L = lengths[k]
    for p in range(L):
        if routes[k, p] == j:
            routes[k, p:L - 1] = routes[k, p + 1:L].copy()
            break
    lengths[k] = L - 1
    owner[j] = -1


@numba.njit(cache=True)
def _best_insertion(travel, service, routes, lengths, times, limit, end, j, skip):
    """Cheapest feasible (cost, uav, position) for vertex j, not in route ``skip``."""
    best_cost, best_k, best_pos = np.inf, -1, -1
    for k in range(routes.shape[0]):
        if k == skip:
            continue
        for pos in range(lengths[k] + 1):
            cost = _insertion_cost(travel[k], service, routes[k], lengths[k], end, j, pos)
            if times[k] + cost <= limit and cost < best_cost:
                best_cost, best_k, best_pos = cost, k, pos
    return best_cost, best_k, best_pos


@numba.njit(cache=True)
def _insert(travel, service, routes, lengths, times, owner, end, j, k, pos):
    L = lengths[k]
    routes[k, pos + 1:L + 1] = routes[k, pos:L].copy()
    routes[k, pos] = j
    lengths[k] = L + 1
    times[k] = _route_time(travel[k], service, routes[k], L + 1, end)
    owner[j] = k


@numba.njit(cache=True)
def _eject(travel, service, routes, lengths, times, owner, limit, end):
    """Ejection chains of depth one: an unvisited target j takes the place of a visited
    target i, which moves to another route. Returns the number of targets gained."""
    gained = 0
    K = routes.shape[0]
    for j in np.flatnonzero(owner == -1):
        done = False
        for k in range(K):
            if done:
                break
            L = lengths[k]
            for p in range(L):
                i = routes[k, p]
                # route k without i, then j at its cheapest position there
                saved = routes[k, :L].copy()
                routes[k, p:L - 1] = saved[p + 1:L]
                lengths[k] = L - 1
                base = _route_time(travel[k], service, routes[k], L - 1, end)
                best_cost, best_pos = np.inf, -1
                for pos in range(L):
                    cost = _insertion_cost(travel[k], service, routes[k], L - 1, end, j, pos)
                    if base + cost <= limit and cost < best_cost:
                        best_cost, best_pos = cost, pos
                moved = False
                if best_pos >= 0:
                    old_time = times[k]
                    times[k] = base + best_cost
                    routes[k, best_pos + 1:L] = routes[k, best_pos:L - 1].copy()
                    routes[k, best_pos] = j
                    lengths[k] = L
                    cost_i, k2, pos2 = _best_insertion(travel, service, routes, lengths, times,
                                                       limit, end, i, k)
                    if k2 >= 0:
                        times[k] = _route_time(travel[k], service, routes[k], L, end)
                        owner[j] = k
                        _insert(travel, service, routes, lengths, times, owner, end, i, k2,
                                pos2)
                        moved = True
                    else:
                        times[k] = old_time
                if not moved:
                    routes[k, :L] = saved
                    lengths[k] = L
                    continue
                gained += 1
                done = True
                break
    return gained


@numba.njit(cache=True)
def search(travel, service, reward, dist, routes, lengths, limit, end, rounds, deadline, rng,
           current):
    """Run ``rounds`` ruin-and-recreate rounds from ``routes``/``lengths`` (K x n, in place:
    they end holding the best plan found; ``current`` (K x n+1) receives the last accepted
    plan, lengths in its last column), fewer if the clock passes ``deadline`` (a
    ``time.perf_counter()`` value, checked before every round). Returns ``(best reward,
    rounds run)``."""
    K, V = routes.shape[0], reward.size
    owner = np.full(V, -1, dtype=np.int64)
    owner[0] = -2
    times = np.zeros(K)
    for k in range(K):
        for p in range(lengths[k]):
            owner[routes[k, p]] = k
        times[k] = _improve_route(travel[k], service, routes[k], lengths[k], end)
    _recreate(travel, service, reward, routes, lengths, times, owner, limit, end, rng)
    best_routes, best_lengths = routes.copy(), lengths.copy()
    best_reward = reward[owner >= 0].sum()
    cur_routes, cur_lengths, cur_times = routes.copy(), lengths.copy(), times.copy()
    cur_reward, cur_time = best_reward, times.sum()
    done = 0
    for _ in range(rounds):
        if now() >= deadline:
            break
        done += 1
        routes[:] = cur_routes
        lengths[:] = cur_lengths
        times[:] = cur_times
        owner[1:] = -1
        for k in range(K):
            for p in range(lengths[k]):
                owner[routes[k, p]] = k
        visited = np.flatnonzero(owner >= 0)
        if visited.size > 0:
            size = 1 + rng.integers(0, max(1, min(10, visited.size // 3 + 1)))
            if rng.random() < 0.7:
                seed = visited[rng.integers(0, visited.size)]
                near = visited[np.argsort(dist[seed, visited])[:size]]
            else:
                near = visited[rng.permutation(visited.size)[:size]]
            for j in near:
                _remove(routes, lengths, owner, j)
            for k in range(K):
                times[k] = _improve_route(travel[k], service, routes[k], lengths[k], end)
        _recreate(travel, service, reward, routes, lengths, times, owner, limit, end, rng)
        for k in range(K):
            times[k] = _improve_route(travel[k], service, routes[k], lengths[k], end)
        _recreate(travel, service, reward, routes, lengths, times, owner, limit, end, rng)
        _eject(travel, service, routes, lengths, times, owner, limit, end)
        new_reward, new_time = reward[owner >= 0].sum(), times.sum()
        if new_reward > cur_reward or (new_reward == cur_reward
                                       and new_time <= cur_time * ACCEPT):
            cur_routes[:], cur_lengths[:], cur_times[:] = routes, lengths, times
            cur_reward, cur_time = new_reward, new_time
            if cur_reward > best_reward:
                best_routes[:], best_lengths[:] = routes, lengths
                best_reward = cur_reward
    current[:, :-1] = cur_routes
    current[:, -1] = cur_lengths
    routes[:] = best_routes
    lengths[:] = best_lengths
    return best_reward, done


def improve_plan(instance: Instance, plan: Plan, rng: np.random.Generator, rounds: int,
                 *, deadline: float = np.inf, target: float = np.inf, chunk: int = 200,
                 pool: list[tuple[int, tuple[int, ...]]] | None = None) -> Plan:
    """Search from ``plan`` for ``rounds`` rounds (in chunks of ``chunk``), stopping early once
    the reward reaches ``target`` or at ``deadline`` (a ``time.perf_counter()`` value); returns
    the best plan found. Without the deadline binding the result depends only on the inputs
    and ``rng``. When ``pool`` is given, the routes ``(uav, route)`` of the best and last
    accepted plan of every chunk are appended to it. The result's feasibility is for the
    evaluator to confirm."""
    n, K = instance.n, instance.num_uavs
    routes = np.zeros((K, max(1, n)), dtype=np.int64)
    lengths = np.zeros(K, dtype=np.int64)
    for k, route in enumerate(plan.routes):
        routes[k, : len(route)] = route
        lengths[k] = len(route)
    end = n + 1 if instance.end is not None else -1
    reward = np.ascontiguousarray(instance.reward_with_depot[: n + 1])
    # The kernels index leg times by UAV: (K, V, V), small for the <= 128 targets solved here.
    travel = instance.class_travel_time[instance.uav_class]
    args = (np.ascontiguousarray(travel), np.ascontiguousarray(
        instance.service_with_depot), reward, np.ascontiguousarray(instance.dist))
    limit = instance.build_limit
    current = np.zeros((K, routes.shape[1] + 1), dtype=np.int64)
    done = 0
    while done < rounds and time.perf_counter() < deadline:
        found, ran = search(*args, routes, lengths, limit, end, min(chunk, rounds - done),
                            float(deadline), rng, current)
        done += ran
        if pool is not None:
            for k in range(K):
                pool.append((k, tuple(int(t) for t in routes[k, : lengths[k]])))
                pool.append((k, tuple(int(t) for t in current[k, : current[k, -1]])))
        if found >= target - 1e-9 or ran == 0:
            break
    return Plan([tuple(int(t) for t in routes[k, : lengths[k]]) for k in range(K)])
