"""Squeezing a target in: insert it even where it overruns T_max, then move targets between
routes until no route overruns.

Insertion alone stops where no free target fits any route's slack; on instances where the
routes are nearly full (every reachable target can be served, but only by a tight packing)
the search then needs several coordinated moves at once. This is the penalised search of
routing solvers such as PyVRP, kept local: the free target goes to its cheapest place, the
overrun ``sum_k max(0, time_k - limit)`` becomes the objective, and a steepest descent over
relocations (a target of an overrunning route to the cheapest place of another route),
exchanges (two targets of different routes trade places, each at its cheapest place in the
other route) and route swaps (an overrunning UAV and one of another speed trade routes)
lowers it, ties broken by total time. Reaching zero overrun gives a feasible
plan with one more target; otherwise the plan is restored. A target whose cheapest overrun
exceeds the other routes' total slack is not tried (such squeezes seldom succeed and cost
the most).

Moves look at the routes holding one of a target's ``near`` targets, so a pass stays local
on large instances.
"""

from __future__ import annotations

import numba
import numpy as np

from . import kernels
from .kernels import EPSILON

#: Most moves one squeeze makes before it gives up.
MAX_MOVES = 25


@numba.njit(cache=True, inline="always")
def _over(time, limit):
    return max(0.0, time - limit)


@numba.njit(cache=True, inline="always")
def _better(d_over, d_time, best_over, best_time):
    """Whether (overrun change, time change) is lexicographically below the best so far."""
    return d_over < best_over - EPSILON or (d_over < best_over + EPSILON and d_time < best_time)


@numba.njit(cache=True)
def _best_move(dist, speeds, service, near, routes, lengths, times, owner, end, limit,
               cache):
    """The move of least (overrun change, time change) out of an overrunning route:
    ``(kind, a, p, b, q, pos_a, pos_b)`` with kind 0 relocate (target at ``routes[a, p]``
    into route b before ``pos_b``), 1 exchange (with ``routes[b, q]``, which goes to
    ``pos_a`` of route a without its target), 2 the UAVs a and b (of different speeds) trade
    routes; kind -1 when no move lowers the overrun, or the time at equal overrun."""
    K = lengths.size
    best_over, best_time = EPSILON, -EPSILON  # see the docstring's last line
    move = (-1, -1, -1, -1, -1, -1, -1)
    seen = np.zeros(K, dtype=np.bool_)
    for a in range(K):
        if times[a] <= limit + EPSILON:
            continue
        la = lengths[a]
        for b in range(K):
            if speeds[b] == speeds[a]:
                continue
            # the two UAVs trade routes
            new_a = kernels.route_time(dist, speeds[a], service, routes[b], lengths[b], end)
            new_b = kernels.route_time(dist, speeds[b], service, routes[a], la, end)
            d_over = (_over(new_a, limit) - _over(times[a], limit)
                      + _over(new_b, limit) - _over(times[b], limit))
            if _better(d_over, new_a + new_b - times[a] - times[b], best_over, best_time):
                best_over, best_time = d_over, new_a + new_b - times[a] - times[b]
                move = (2, a, -1, b, -1, -1, -1)
        for p in range(la):
            i = routes[a, p]
            saved = kernels.removal_time(dist, speeds[a], service, routes[a], la, end, p)
            seen[:] = False
            seen[a] = True
            for g in range(near.shape[1] + K):
                # the routes of i's nearest targets, then the empty routes
                b = owner[near[i, g]] if g < near.shape[1] else g - near.shape[1]
                if b < 0 or seen[b] or (g >= near.shape[1] and lengths[b] > 0):
                    continue
                seen[b] = True
                lb = lengths[b]
                # relocation of i into b
                added, pos = kernels.best_insertion(dist, speeds[b], service, routes[b], lb,
                                                    end, i, np.inf)
                d_over = (_over(times[a] - saved, limit) - _over(times[a], limit)
                          + _over(times[b] + added, limit) - _over(times[b], limit))
                d_time = added - saved
                if _better(d_over, d_time, best_over, best_time):
                    best_over, best_time = d_over, d_time
                    move = (0, a, p, b, -1, -1, pos)
                # exchanges of i with each target of b
                for q in range(lb):
                    j = routes[b, q]
                    # a detour is never negative (triangle inequality): the times after
                    # the exchange are at least these
                    low_a = times[a] - saved + service[j]
                    low_b = times[b] - kernels.removal_time(dist, speeds[b], service,
                                                            routes[b], lb, end, q) + service[i]
                    if (_over(low_a, limit) - _over(times[a], limit) + _over(low_b, limit)
                            - _over(times[b], limit)) > best_over + EPSILON:
                        continue
                    new_a, new_b, pos_j, pos_i = kernels.exchange_times(
                        dist, speeds, service, routes, lengths, times, end, cache, a, p, b, q)
                    d_over = (_over(new_a, limit) - _over(times[a], limit)
                              + _over(new_b, limit) - _over(times[b], limit))
                    d_time = new_a + new_b - times[a] - times[b]
                    if _better(d_over, d_time, best_over, best_time):
                        best_over, best_time = d_over, d_time
                        move = (1, a, p, b, q, pos_j, pos_i)
    return move


@numba.njit(cache=True)
def squeeze(dist, speeds, service, near, routes, lengths, times, owner, end, limit,
            max_segment, j):
    """Serve free target ``j`` without any route overrunning ``limit``, moving other targets
    between routes as needed (see the module docstring). Returns True and leaves the plan
    changed on success; returns False with the plan as it was otherwise (also when ``j`` is
    served already)."""
    K = lengths.size
    if owner[j] != -1:
        return False
    best_over, best_added, best_k, best_pos = np.inf, np.inf, -1, -1
    for k in range(K):
        added, pos = kernels.best_insertion(dist, speeds[k], service, routes[k], lengths[k],
                                            end, j, np.inf)
        over = _over(times[k] + added, limit)
        if _better(over, added, best_over, best_added):
            best_over, best_added, best_k, best_pos = over, added, k, pos
    if best_over > (limit - times).sum() - (limit - times[best_k]):
        return False  # more overrun than the other routes' slack: seldom absorbed
    saved_routes, saved_lengths = routes.copy(), lengths.copy()
    saved_times, saved_owner = times.copy(), owner.copy()
    kernels.insert(routes, lengths, owner, best_k, best_pos, j)
    kernels.shorten_route(dist, routes[best_k], lengths[best_k], end, max_segment)
    times[best_k] = kernels.route_time(dist, speeds[best_k], service, routes[best_k],
                                       lengths[best_k], end)
    cache = kernels.insertion_cache(owner.size, K)
    for _ in range(MAX_MOVES):
        if (times <= limit).all():
            return True
        kind, a, p, b, q, pos_a, pos_b = _best_move(dist, speeds, service, near, routes,
                                                    lengths, times, owner, end, limit,
                                                    cache)
        if kind < 0:
            break
        if kind == 2:
            kernels.swap_routes(routes, lengths, owner, a, b)
        elif kind == 1:
            kernels.exchange(routes, lengths, owner, cache, a, p, b, q, pos_a, pos_b)
        else:
            kernels.insert(routes, lengths, owner, b, pos_b,
                           kernels.remove(routes, lengths, owner, a, p))
        for k in (a, b):
            cache[2][:, k] = False
            kernels.shorten_route(dist, routes[k], lengths[k], end, max_segment)
            times[k] = kernels.route_time(dist, speeds[k], service, routes[k], lengths[k], end)
    if (times <= limit).all():
        return True
    routes[:], lengths[:], times[:], owner[:] = saved_routes, saved_lengths, saved_times, \
        saved_owner
    return False
