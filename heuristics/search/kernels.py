"""Compiled primitives of the search: route times, insertion and removal costs, route moves.

A plan is held in arrays (see :class:`~etop.heuristics.search.state.SearchState`):
``routes`` (K, n) int64, row k holding UAV k's target ids in visiting order in its first
``lengths[k]`` entries; ``times`` (K,) the route times; ``owner`` (V,) the UAV serving each
vertex (-1 unvisited; -2 for the depot and the end point, which are never served).

Times follow the evaluator (:func:`etop.evaluate.route_time`): the leg u -> v of UAV k takes
``dist[u, v] / speeds[k]``, a visited target adds its service time, the route starts at the
depot (vertex 0) and ends at its last target, or flies on to the end point ``end`` (vertex
n + 1) when the instance has one (``end`` is -1 otherwise). Intra-route moves keep a route's
targets, hence its service time, so they compare distances only.
"""

from __future__ import annotations

import numba
import numpy as np

#: Smallest distance or time change that counts as an improvement (absorbs float noise).
EPSILON = 1e-9


@numba.njit(cache=True, inline="always")
def leg(dist, u, v):
    """Distance of the leg u -> v; no leg (0) when v is -1, the open end of a route."""
    return 0.0 if v < 0 else dist[u, v]


@numba.njit(cache=True)
def route_time(dist, speed, service, route, length, end):
    """Time of ``route[:length]`` flown at ``speed`` (the evaluator's sum of leg times)."""
    if length == 0:
        return 0.0
    total = dist[0, route[0]] / speed + service[route[0]]
    for p in range(1, length):
        total += dist[route[p - 1], route[p]] / speed + service[route[p]]
    if end >= 0:
        total += dist[route[length - 1], end] / speed
    return total


@numba.njit(cache=True)
def all_route_times(dist, speeds, service, routes, lengths, end, times):
    """Fill ``times`` with every route's time."""
    for k in range(lengths.size):
        times[k] = route_time(dist, speeds[k], service, routes[k], lengths[k], end)


@numba.njit(cache=True)
def route_length(dist, route, length, end):
    """Flown distance of ``route[:length]``."""
    if length == 0:
        return 0.0
    total = dist[0, route[0]]
    for p in range(1, length):
        total += dist[route[p - 1], route[p]]
    if end >= 0:
        total += dist[route[length - 1], end]
    return total


@numba.njit(cache=True, inline="always")
def _neighbours(route, length, end, pos):
    """The vertices before and after a new stop at ``pos`` (-1 after: the open end)."""
    before = 0 if pos == 0 else route[pos - 1]
    after = route[pos] if pos < length else end
    return before, after


@numba.njit(cache=True)
def insertion_time(dist, speed, service, route, length, end, j, pos):
    """Time added by visiting ``j`` before position ``pos`` (``pos == length``: last)."""
    if length == 0 and end >= 0:  # an unused UAV takes no time, not the depot-end leg
        return (dist[0, j] + dist[j, end]) / speed + service[j]
    before, after = _neighbours(route, length, end, pos)
    added = dist[before, j] + leg(dist, j, after) - leg(dist, before, after)
    return added / speed + service[j]


@numba.njit(cache=True)
def removal_time(dist, speed, service, route, length, end, pos):
    """Time saved by dropping the target at ``pos`` (the whole route's time if it is the only
    target)."""
    j = route[pos]
    if length == 1:
        return route_time(dist, speed, service, route, 1, end)
    before = 0 if pos == 0 else route[pos - 1]
    after = route[pos + 1] if pos + 1 < length else end
    saved = dist[before, j] + leg(dist, j, after) - leg(dist, before, after)
    return saved / speed + service[j]


@numba.njit(cache=True)
def best_insertion(dist, speed, service, route, length, end, j, slack):
    """Cheapest position for ``j`` whose added time fits in ``slack``: (added time, position),
    or (inf, -1) when none fits."""
    best, where = np.inf, -1
    if service[j] > slack:  # every detour is >= 0 (triangle inequality): nothing fits
        return best, where
    for pos in range(length + 1):
        added = insertion_time(dist, speed, service, route, length, end, j, pos)
        if added <= slack and added < best:
            best, where = added, pos
    return best, where


@numba.njit(cache=True)
def insert(routes, lengths, owner, k, pos, j):
    """Visit ``j`` with UAV ``k`` before position ``pos`` (route times are the caller's)."""
    length = lengths[k]
    for p in range(length, pos, -1):
        routes[k, p] = routes[k, p - 1]
    routes[k, pos] = j
    lengths[k] = length + 1
    owner[j] = k


@numba.njit(cache=True)
def remove(routes, lengths, owner, k, pos):
    """Drop the target at ``pos`` of UAV ``k``'s route; returns it."""
    length = lengths[k]
    j = routes[k, pos]
    for p in range(pos, length - 1):
        routes[k, p] = routes[k, p + 1]
    lengths[k] = length - 1
    owner[j] = -1
    return j


@numba.njit(cache=True)
def swap_routes(routes, lengths, owner, a, b):
    """UAVs ``a`` and ``b`` trade routes (route times are the caller's)."""
    for p in range(max(lengths[a], lengths[b])):
        routes[a, p], routes[b, p] = routes[b, p], routes[a, p]
    lengths[a], lengths[b] = lengths[b], lengths[a]
    for k in (a, b):
        for p in range(lengths[k]):
            owner[routes[k, p]] = k


@numba.njit(cache=True)
def position_of(routes, lengths, k, j):
    for p in range(lengths[k]):
        if routes[k, p] == j:
            return p
    return -1


@numba.njit(cache=True)
def two_opt(dist, route, length, end):
    """Reverse the segment whose reversal shortens the route most, repeatedly (symmetric
    distances: only the two end legs of the segment change). Returns True if it moved."""
    moved = False
    while True:
        best, best_a, best_b = -EPSILON, -1, -1
        for a in range(length - 1):
            before = 0 if a == 0 else route[a - 1]
            for b in range(a + 1, length):
                after = route[b + 1] if b + 1 < length else end
                change = (dist[before, route[b]] + leg(dist, route[a], after)
                          - dist[before, route[a]] - leg(dist, route[b], after))
                if change < best:
                    best, best_a, best_b = change, a, b
        if best_a < 0:
            return moved
        route[best_a:best_b + 1] = route[best_a:best_b + 1][::-1].copy()
        moved = True


@numba.njit(cache=True)
def or_opt(dist, route, length, end, max_segment):
    """Move a segment of 1..``max_segment`` consecutive targets (either way round) to the
    place where the route gets shortest, repeatedly. Returns True if it moved."""
    moved = False
    rest = np.empty(length, dtype=route.dtype)
    while True:
        best, best_a, best_s, best_i, best_rev = -EPSILON, -1, 0, 0, False
        for s in range(1, min(max_segment, length - 1) + 1):
            for a in range(length - s + 1):
                first, last = route[a], route[a + s - 1]
                before = 0 if a == 0 else route[a - 1]
                after = route[a + s] if a + s < length else end
                cut = leg(dist, before, after) - dist[before, first] - leg(dist, last, after)
                # the route without the segment: rest[:length - s]
                m = 0
                for p in range(length):
                    if p < a or p >= a + s:
                        rest[m] = route[p]
                        m += 1
                for i in range(m + 1):
                    if i == a:
                        continue  # the segment's own place
                    u = 0 if i == 0 else rest[i - 1]
                    v = rest[i] if i < m else end
                    base = leg(dist, u, v)
                    forward = dist[u, first] + leg(dist, last, v) - base
                    backward = dist[u, last] + leg(dist, first, v) - base
                    if cut + forward < best:
                        best, best_a, best_s, best_i, best_rev = cut + forward, a, s, i, False
                    if s > 1 and cut + backward < best:
                        best, best_a, best_s, best_i, best_rev = cut + backward, a, s, i, True
        if best_a < 0:
            return moved
        segment = route[best_a:best_a + best_s].copy()
        if best_rev:
            segment = segment[::-1].copy()
        m = 0
        for p in range(length):
            if p < best_a or p >= best_a + best_s:
                rest[m] = route[p]
                m += 1
        out = 0
        for i in range(m + 1):
            if i == best_i:
                for q in range(best_s):
                    route[out] = segment[q]
                    out += 1
            if i < m:
                route[out] = rest[i]
                out += 1
        moved = True


@numba.njit(cache=True)
def shorten_route(dist, route, length, end, max_segment):
    """2-opt and or-opt until neither shortens the route."""
    if length < 2:
        return
    while True:
        two_opt(dist, route, length, end)
        if not or_opt(dist, route, length, end, max_segment):
            return  # 2-opt had converged and or-opt changed nothing


#: Cheapest places kept per (target, route) by the insertion cache: removing one target
#: spoils at most two places, so three leave one.
CACHED_PLACES = 3


@numba.njit(cache=True)
def insertion_cache(vertices, routes):
    """An empty cache of the cheapest insertions of each vertex into each route: ``(cost,
    place, ready)`` with ``cost``/``place`` (V, K, CACHED_PLACES) and ``ready`` (V, K) False.
    A route's entries must be forgotten (``ready[:, k] = False``) when it changes."""
    return (np.empty((vertices, routes, CACHED_PLACES)),
            np.empty((vertices, routes, CACHED_PLACES), dtype=np.int64),
            np.zeros((vertices, routes), dtype=np.bool_))


@numba.njit(cache=True)
def _cheapest_places(dist, speed, service, route, length, end, j, cost, place):
    """Fill ``cost``/``place`` with the CACHED_PLACES cheapest insertions of ``j`` into
    ``route[:length]`` (unused entries: inf, -1), cheapest first."""
    cost[:] = np.inf
    place[:] = -1
    for pos in range(length + 1):
        added = insertion_time(dist, speed, service, route, length, end, j, pos)
        m = CACHED_PLACES - 1
        if added >= cost[m]:
            continue
        while m > 0 and cost[m - 1] > added:
            cost[m], place[m] = cost[m - 1], place[m - 1]
            m -= 1
        cost[m], place[m] = added, pos


@numba.njit(cache=True)
def insertion_after_removal(dist, speeds, service, routes, lengths, end, cache, k, p, j):
    """Cheapest insertion of ``j`` into route ``k`` without its target at ``p``: ``(added
    time, place in the shortened route)``, in O(1) from ``cache`` (filled on demand)."""
    cost, place, ready = cache
    route, length, speed = routes[k], lengths[k], speeds[k]
    if length == 1:
        return insertion_time(dist, speed, service, route, 0, end, j, 0), 0
    if not ready[j, k]:
        _cheapest_places(dist, speed, service, route, length, end, j, cost[j, k],
                         place[j, k])
        ready[j, k] = True
    # the two legs around p become one: the place p of the shortened route
    before = 0 if p == 0 else route[p - 1]
    after = route[p + 1] if p + 1 < length else end
    best = (dist[before, j] + leg(dist, j, after) - leg(dist, before, after)) / speed \
        + service[j]
    where = p
    for m in range(CACHED_PLACES):
        pos = place[j, k, m]
        if pos != p and pos != p + 1:  # the places next to the removed target are gone
            if cost[j, k, m] < best:
                best, where = cost[j, k, m], pos if pos < p else pos - 1
            break
    return best, where


@numba.njit(cache=True)
def exchange_times(dist, speeds, service, routes, lengths, times, end, cache, a, p, b, q):
    """Route times after the targets at ``routes[a, p]`` and ``routes[b, q]`` trade routes,
    each at its cheapest place in the other route without its own target (HGS's SWAP*):
    ``(time of a, time of b, place in a, place in b)``, places as in :func:`insert` after
    the removal. O(1) with the insertion ``cache``."""
    i, j = routes[a, p], routes[b, q]
    add_j, pos_j = insertion_after_removal(dist, speeds, service, routes, lengths, end, cache,
                                           a, p, j)
    add_i, pos_i = insertion_after_removal(dist, speeds, service, routes, lengths, end, cache,
                                           b, q, i)
    new_a = times[a] - removal_time(dist, speeds[a], service, routes[a], lengths[a], end, p)
    new_b = times[b] - removal_time(dist, speeds[b], service, routes[b], lengths[b], end, q)
    return new_a + add_j, new_b + add_i, pos_j, pos_i


@numba.njit(cache=True)
def exchange(routes, lengths, owner, cache, a, p, b, q, pos_a, pos_b):
    """Apply an exchange of :func:`exchange_times` (route times are the caller's); forgets
    both routes' cached insertions."""
    i = remove(routes, lengths, owner, a, p)
    j = remove(routes, lengths, owner, b, q)
    insert(routes, lengths, owner, a, pos_a, j)
    insert(routes, lengths, owner, b, pos_b, i)
    cache[2][:, a] = False
    cache[2][:, b] = False
