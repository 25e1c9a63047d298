"""Destroy, repair and improvement operators: small named pieces behind two protocols.

* A **destroy** operator ``op(data, state, rng) -> None`` removes some visited targets from
  ``state`` in place (route times stay valid: every operator calls ``state.refresh``).
* A **repair** operator ``op(data, state, rng) -> None`` inserts unvisited targets while
  they fit.

Both take the run's :class:`numpy.random.Generator`; any Python callable of that shape can be
handed to :class:`~etop.heuristics.search.alns.ALNS`. The built-in ones call compiled kernels.
:func:`improve` is the local search every candidate gets after its repair.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from . import kernels
from .kernels import EPSILON
from .squeeze import squeeze
from .state import SearchData, SearchState

#: A destroy operator removes at most this share of the visited targets, and at most
#: MAX_REMOVED of them.
MAX_REMOVED_SHARE = 0.3
MAX_REMOVED = 40
#: Longest segment or-opt moves.
MAX_SEGMENT = 3
#: Above this many targets insertion looks only at granular places (next to a target's
#: nearest visited targets, or first in an empty route) instead of every place.
GRANULAR_ABOVE = 500
#: Nearest targets a target may trade routes with in the local search.
EXCHANGE_NEIGHBOURS = 8
#: An insertion budget that never binds.
UNLIMITED = 1 << 62


def removal_count(state: SearchState, rng: np.random.Generator) -> int:
    """How many targets a destroy removes: uniform in 1..min(MAX_REMOVED, 30 % visited)."""
    visited = int(state.lengths.sum())
    if visited == 0:
        return 0
    top = max(1, min(MAX_REMOVED, math.ceil(MAX_REMOVED_SHARE * visited)))
    return int(rng.integers(1, top + 1))


# ---- compiled bodies -----------------------------------------------------------------------
@numba.njit(cache=True)
def _remove_targets(routes, lengths, owner, targets):
    for j in targets:
        k = owner[j]
        if k >= 0:
            kernels.remove(routes, lengths, owner, k, kernels.position_of(routes, lengths, k, j))


@numba.njit(cache=True)
def _worst_targets(dist, speeds, service, reward, routes, lengths, end, count, noise, rng):
    """The ``count`` visited targets of least reward per time their removal saves."""
    total = lengths.sum()
    ratios = np.empty(total)
    ids = np.empty(total, dtype=np.int64)
    m = 0
    for k in range(lengths.size):
        for p in range(lengths[k]):
            saved = kernels.removal_time(dist, speeds[k], service, routes[k], lengths[k], end,
                                         p)
            j = routes[k, p]
            ratios[m] = reward[j] / max(saved, EPSILON) * (1.0 + noise * rng.random())
            ids[m] = j
            m += 1
    return ids[np.argsort(ratios)[:count]]


@numba.njit(cache=True)
def _trim(dist, speeds, service, reward, routes, lengths, times, owner, end, limit, k):
    """Drop from route ``k`` the target of least reward per time saved until it fits."""
    speed = speeds[k]
    while times[k] > limit and lengths[k] > 0:
        worst, worst_p = np.inf, -1
        for p in range(lengths[k]):
            saved = kernels.removal_time(dist, speed, service, routes[k], lengths[k], end, p)
            ratio = reward[routes[k, p]] / max(saved, EPSILON)
            if ratio < worst:
                worst, worst_p = ratio, p
        kernels.remove(routes, lengths, owner, k, worst_p)
        times[k] = kernels.route_time(dist, speed, service, routes[k], lengths[k], end)


@numba.njit(cache=True)
def _fill(dist, speeds, service, reward, routes, lengths, times, owner, end, limit, power,
          noise, rng, budget):
    """Insert unvisited targets, best ``reward / added_time ** power`` (times a random
    factor in [1, 1 + noise) drawn once per target) first, each at its cheapest feasible
    place, until none fits or ``budget`` insertions are done. Returns the insertions made."""
    K = lengths.size
    free = np.flatnonzero(owner == -1)
    m = free.size
    if m == 0:
        return 0
    cost = np.full((m, K), np.inf)
    where = np.full((m, K), -1, dtype=np.int64)
    factor = 1.0 + noise * rng.random(m)
    for k in range(K):
        slack = limit - times[k]
        for a in range(m):
            cost[a, k], where[a, k] = kernels.best_insertion(
                dist, speeds[k], service, routes[k], lengths[k], end, free[a], slack)
    # score[a, k]: what inserting free[a] into route k is worth; top[a]: its best route
    score = np.full((m, K), -1.0)
    for a in range(m):
        for k in range(K):
            if where[a, k] >= 0:
                score[a, k] = reward[free[a]] * factor[a] / max(cost[a, k], EPSILON) ** power
    top = np.empty(m, dtype=np.int64)
    for a in range(m):
        top[a] = np.argmax(score[a])
    done = np.zeros(m, dtype=np.bool_)
    made = 0
    while made < budget:
        best, best_a = -1.0, -1
        for a in range(m):
            if not done[a] and score[a, top[a]] > best:
                best, best_a = score[a, top[a]], a
        if best_a < 0:
            break
        j, k = free[best_a], top[best_a]
        kernels.insert(routes, lengths, owner, k, where[best_a, k], j)
        times[k] += cost[best_a, k]
        done[best_a] = True
        made += 1
        slack = limit - times[k]
        for a in range(m):
            if done[a]:
                continue
            cost[a, k], where[a, k] = kernels.best_insertion(
                dist, speeds[k], service, routes[k], lengths[k], end, free[a], slack)
            score[a, k] = (reward[free[a]] * factor[a] / max(cost[a, k], EPSILON) ** power
                           if where[a, k] >= 0 else -1.0)
            if top[a] == k:
                top[a] = np.argmax(score[a])  # route k may have lost its place as the best
            elif score[a, k] > score[a, top[a]]:
                top[a] = k
    return made


@numba.njit(cache=True)
def _granular_best(dist, speeds, service, reward, near, uav_class, routes, lengths, times,
                   owner, position, end, limit, power, j, factor):
    """Best (score, route, position) for free target ``j`` among the granular places: next
    to each of its nearest targets that is visited (before or after it), and first in one
    empty route of each speed class. Score -1 when none fits."""
    best, best_k, best_pos = -1.0, -1, -1
    seen_class = np.zeros(uav_class.max() + 1, dtype=np.bool_)
    for g in range(near.shape[1] + lengths.size):
        if g < near.shape[1]:
            v = near[j, g]
            k = owner[v]
            if k < 0:
                continue
            first, last = position[v], position[v] + 1
        else:
            k = g - near.shape[1]
            if lengths[k] > 0 or seen_class[uav_class[k]]:
                continue
            seen_class[uav_class[k]] = True
            first, last = 0, 0
        slack = limit - times[k]
        if service[j] > slack:
            continue
        for pos in range(first, last + 1):
            added = kernels.insertion_time(dist, speeds[k], service, routes[k], lengths[k],
                                           end, j, pos)
            if added <= slack:
                score = reward[j] * factor / max(added, EPSILON) ** power
                if score > best:
                    best, best_k, best_pos = score, k, pos
    return best, best_k, best_pos


@numba.njit(cache=True)
def _fill_granular(dist, speeds, service, reward, near, uav_class, routes, lengths, times,
                   owner, end, limit, power, noise, rng, budget):
    """:func:`_fill` over granular places only (see :func:`_granular_best`): after an
    insertion into route k only the free targets whose best place was in k, or that have a
    near target in k, are re-scored. Returns the insertions made."""
    K = lengths.size
    free = np.flatnonzero(owner == -1)
    m = free.size
    if m == 0:
        return 0
    position = np.zeros(owner.size, dtype=np.int64)
    for k in range(K):
        for p in range(lengths[k]):
            position[routes[k, p]] = p
    factor = 1.0 + noise * rng.random(m)
    score = np.empty(m)
    route = np.empty(m, dtype=np.int64)
    where = np.empty(m, dtype=np.int64)
    for a in range(m):
        score[a], route[a], where[a] = _granular_best(
            dist, speeds, service, reward, near, uav_class, routes, lengths, times, owner,
            position, end, limit, power, free[a], factor[a])
    done = np.zeros(m, dtype=np.bool_)
    made = 0
    while made < budget:
        best_a = -1
        for a in range(m):
            if not done[a] and route[a] >= 0 and (best_a < 0 or score[a] > score[best_a]):
                best_a = a
        if best_a < 0:
            break
        j, k = free[best_a], route[best_a]
        kernels.insert(routes, lengths, owner, k, where[best_a], j)
        for p in range(where[best_a], lengths[k]):
            position[routes[k, p]] = p
        times[k] = kernels.route_time(dist, speeds[k], service, routes[k], lengths[k], end)
        done[best_a] = True
        made += 1
        for a in range(m):
            if done[a]:
                continue
            stale = route[a] == k
            for g in range(near.shape[1]):
                stale |= owner[near[free[a], g]] == k
            if stale:
                score[a], route[a], where[a] = _granular_best(
                    dist, speeds, service, reward, near, uav_class, routes, lengths, times,
                    owner, position, end, limit, power, free[a], factor[a])
    return made


@numba.njit(cache=True)
def _shorten_all(dist, speeds, service, routes, lengths, times, end, max_segment, touched):
    """Shorten every touched route."""
    for k in range(lengths.size):
        if not touched[k]:
            continue
        kernels.shorten_route(dist, routes[k], lengths[k], end, max_segment)
        times[k] = kernels.route_time(dist, speeds[k], service, routes[k], lengths[k], end)


@numba.njit(cache=True)
def _relocate(dist, speeds, service, near, routes, lengths, times, owner, end, limit,
              touched):
    """Move a target to another UAV's route next to one of its nearest targets (or first in an
    empty route) when that lowers the total time; first improvement, repeated. Only moves
    from or into a touched route are tried (the others were tried before); a move touches
    both routes. Returns the moves made."""
    K = lengths.size
    moves = 0
    improved = True
    while improved:
        improved = False
        empty = -1
        for c in range(K):
            if lengths[c] == 0:
                empty = c
                break
        for a in range(K):
            p = 0
            while p < lengths[a]:
                j = routes[a, p]
                saved = kernels.removal_time(dist, speeds[a], service, routes[a], lengths[a],
                                             end, p)
                best, best_b, best_pos = saved - EPSILON, -1, -1
                for g in range(near.shape[1] + 1):
                    if g < near.shape[1]:
                        b = owner[near[j, g]]
                        if b < 0 or b == a or not (touched[a] or touched[b]):
                            continue
                        q = kernels.position_of(routes, lengths, b, near[j, g])
                        candidates = (q, q + 1)
                    else:
                        b = empty
                        if b < 0 or b == a:
                            continue
                        candidates = (0, 0)
                    for pos in candidates:
                        added = kernels.insertion_time(dist, speeds[b], service, routes[b],
                                                       lengths[b], end, j, pos)
                        if added < best and times[b] + added <= limit:
                            best, best_b, best_pos = added, b, pos
                if best_b >= 0:
                    kernels.remove(routes, lengths, owner, a, p)
                    kernels.insert(routes, lengths, owner, best_b, best_pos, j)
                    for k in (a, best_b):
                        times[k] = kernels.route_time(dist, speeds[k], service, routes[k],
                                                      lengths[k], end)
                        touched[k] = True
                    if lengths[best_b] == 1 or lengths[a] == 0:
                        empty = -1
                        for c in range(K):
                            if lengths[c] == 0:
                                empty = c
                                break
                    moves += 1
                    improved = True
                else:
                    p += 1
    return moves


@numba.njit(cache=True)
def _exchange(dist, speeds, service, near, routes, lengths, times, owner, end, limit,
              touched, cache):
    """Let a target and one of its nearest targets in another UAV's route trade routes
    (each at its cheapest place, :func:`.kernels.exchange_times`) when both routes still fit
    and the total time falls; first improvement, repeated. Only pairs with a touched route
    are tried; a move touches both. ``cache``: an empty :func:`.kernels.insertion_cache`.
    Returns the moves made."""
    position = np.zeros(owner.size, dtype=np.int64)
    for k in range(lengths.size):
        for p in range(lengths[k]):
            position[routes[k, p]] = p
    moves = 0
    improved = True
    while improved:
        improved = False
        for a in range(lengths.size):
            p = 0
            while p < lengths[a]:
                i = routes[a, p]
                moved = False
                for g in range(min(EXCHANGE_NEIGHBOURS, near.shape[1])):
                    j = near[i, g]
                    b = owner[j]
                    if b < 0 or b == a or not (touched[a] or touched[b]):
                        continue
                    q = position[j]
                    new_a, new_b, pos_a, pos_b = kernels.exchange_times(
                        dist, speeds, service, routes, lengths, times, end, cache, a, p, b, q)
                    if (new_a <= limit and new_b <= limit
                            and new_a + new_b < times[a] + times[b] - EPSILON):
                        kernels.exchange(routes, lengths, owner, cache, a, p, b, q, pos_a,
                                         pos_b)
                        for k in (a, b):
                            for m in range(lengths[k]):
                                position[routes[k, m]] = m
                        times[a], times[b] = new_a, new_b
                        touched[a] = touched[b] = True
                        moves += 1
                        moved = improved = True
                        break
                if not moved:
                    p += 1
    return moves


@numba.njit(cache=True)
def _replace(dist, speeds, service, reward, near, routes, lengths, times, owner, end, limit,
             touched):
    """Let an unvisited target take the place of a visited one of less reward (or of equal
    reward when that saves time) in the same route, where it fits; first improvement,
    repeated. Returns the replacements made."""
    made = 0
    improved = True
    while improved:
        improved = False
        for k in range(lengths.size):
            p = 0
            while p < lengths[k]:
                i = routes[k, p]
                base = times[k] - kernels.removal_time(dist, speeds[k], service, routes[k],
                                                      lengths[k], end, p)
                swapped = False
                for g in range(near.shape[1]):
                    j = near[i, g]
                    if owner[j] != -1 or reward[j] < reward[i]:
                        continue
                    kernels.remove(routes, lengths, owner, k, p)
                    added, pos = kernels.best_insertion(dist, speeds[k], service, routes[k],
                                                        lengths[k], end, j, limit - base)
                    gain = reward[j] > reward[i] or base + added < times[k] - EPSILON
                    if pos >= 0 and gain:
                        kernels.insert(routes, lengths, owner, k, pos, j)
                        times[k] = base + added
                        touched[k] = True
                        made += 1
                        swapped = improved = True
                        break
                    kernels.insert(routes, lengths, owner, k, p, i)
                if not swapped:
                    p += 1
    return made


# ---- destroy operators ---------------------------------------------------------------------
def random_removal(data: SearchData, state: SearchState, rng: np.random.Generator) -> None:
    """Remove a random handful of visited targets."""
    visited = np.flatnonzero(state.owner >= 0)
    count = removal_count(state, rng)
    _remove_targets(state.routes, state.lengths, state.owner,
                    rng.choice(visited, size=count, replace=False) if count else visited[:0])
    state.refresh(data)


def related_removal(data: SearchData, state: SearchState, rng: np.random.Generator) -> None:
    """Remove a random visited target and the visited targets nearest to it (a region)."""
    visited = np.flatnonzero(state.owner >= 0)
    count = removal_count(state, rng)
    if count:
        seed = visited[rng.integers(visited.size)]
        order = np.argsort(data.dist[seed, visited], kind="stable")
        _remove_targets(state.routes, state.lengths, state.owner, visited[order[:count]])
    state.refresh(data)


def segment_removal(data: SearchData, state: SearchState, rng: np.random.Generator) -> None:
    """Remove a run of consecutive targets from one route (the whole route when short)."""
    used = np.flatnonzero(state.lengths > 0)
    count = removal_count(state, rng)
    if count:
        k = int(used[rng.integers(used.size)])
        length = int(state.lengths[k])
        count = min(count, length)
        start = int(rng.integers(0, length - count + 1))
        _remove_targets(state.routes, state.lengths, state.owner,
                        state.routes[k, start:start + count].copy())
    state.refresh(data)


def worst_removal(data: SearchData, state: SearchState, rng: np.random.Generator) -> None:
    """Remove the targets that bring the least reward per time they cost (with noise)."""
    count = removal_count(state, rng)
    if count:
        worst = _worst_targets(data.dist, data.speeds, data.service, data.reward, state.routes,
                               state.lengths, data.end, count, 0.5, rng)
        _remove_targets(state.routes, state.lengths, state.owner, worst)
    state.refresh(data)


def route_exchange(data: SearchData, state: SearchState, rng: np.random.Generator) -> None:
    """Swap the routes of two UAVs of different speeds; the slower one drops the targets of
    least reward per time saved until its route fits again (the faster one gains room). Without two
    speeds, a segment removal."""
    a = int(rng.integers(state.lengths.size))
    others = np.flatnonzero(data.speeds != data.speeds[a])
    if others.size == 0:
        return segment_removal(data, state, rng)
    b = int(others[rng.integers(others.size)])
    kernels.swap_routes(state.routes, state.lengths, state.owner, a, b)
    state.refresh(data)
    for k in (a, b):
        _trim(data.dist, data.speeds, data.service, data.reward, state.routes, state.lengths,
              state.times, state.owner, data.end, data.limit, k)
    state.refresh(data)


DESTROY_OPERATORS = (random_removal, related_removal, segment_removal, worst_removal,
                     route_exchange)


# ---- repair operators ----------------------------------------------------------------------
def fill(data: SearchData, state: SearchState, rng: np.random.Generator, power: float,
         noise: float, budget: int = UNLIMITED) -> int:
    """Insert unvisited targets while any fits (at most ``budget`` of them), best
    ``reward / added_time ** power`` first (times a random factor in [1, 1 + noise)): every
    place of every route up to GRANULAR_ABOVE targets, the granular places beyond. Returns
    how many were inserted."""
    arrays = (state.routes, state.lengths, state.times, state.owner)
    if data.num_targets > GRANULAR_ABOVE:
        made = _fill_granular(data.dist, data.speeds, data.service, data.reward, data.near,
                              data.uav_class, *arrays, data.end, data.limit, power, noise,
                              rng, budget)
    else:
        made = _fill(data.dist, data.speeds, data.service, data.reward, *arrays, data.end,
                     data.limit, power, noise, rng, budget)
    state.refresh(data)
    return made


#: Random spread of the insertion scores of ratio_insertion (and of the first plan).
RATIO_NOISE = 0.2


def ratio_insertion(data: SearchData, state: SearchState, rng: np.random.Generator) -> None:
    """Insert by reward per added time, best first (noise RATIO_NOISE)."""
    fill(data, state, rng, 1.0, RATIO_NOISE)


def cheap_insertion(data: SearchData, state: SearchState, rng: np.random.Generator) -> None:
    """Insert by reward per squared added time: nearby targets first (noise 0.2)."""
    fill(data, state, rng, 2.0, 0.2)


def reward_insertion(data: SearchData, state: SearchState, rng: np.random.Generator) -> None:
    """Insert the most rewarding targets first, wherever they fit (noise 0.3)."""
    fill(data, state, rng, 0.1, 0.3)


#: Free targets squeeze_insertion tries to squeeze in per call.
SQUEEZE_TRIES = 1


def squeeze_insertion(data: SearchData, state: SearchState, rng: np.random.Generator) -> None:
    """Insert as ratio_insertion does, then squeeze in free targets that fit no route's
    slack (:func:`.squeeze.squeeze`): up to SQUEEZE_TRIES of those some UAV can reach,
    more rewarding ones more likely first (one by default: in development runs at 1 s three
    tries cost more iterations than they gained)."""
    fill(data, state, rng, 1.0, RATIO_NOISE)
    free = np.flatnonzero(state.owner == -1)
    alone = (data.dist[0, free] + (data.dist[free, data.end] if data.end >= 0 else 0.0)) \
        / data.speeds.max() + data.service[free]
    free = free[alone <= data.limit]
    if free.size == 0:
        return
    order = np.argsort(-data.reward[free] * (1.0 + rng.random(free.size)))
    for j in free[order[:SQUEEZE_TRIES]]:  # a squeeze serves only its own target
        squeeze(data.dist, data.speeds, data.service, data.near, state.routes, state.lengths,
                state.times, state.owner, data.end, data.limit, MAX_SEGMENT, j)
    state.refresh(data)


REPAIR_OPERATORS = (ratio_insertion, cheap_insertion, reward_insertion, squeeze_insertion)


# ---- local search --------------------------------------------------------------------------
def improve(data: SearchData, state: SearchState, rng: np.random.Generator,
            rounds: int = 3) -> None:
    """Shorten every route (2-opt, or-opt), move targets between UAVs and let targets of two
    UAVs trade routes where that saves time, let unvisited targets replace visited ones of
    less reward, and insert whatever now fits;
    repeated while a round gains reward (at most ``rounds`` rounds). Routes that are not
    ``state.touched`` are taken to be shortened and relocated already; a round touches every
    route whose reward changed."""
    arrays = (state.routes, state.lengths, state.times, state.owner)
    for _ in range(rounds):
        before = state.reward
        _shorten_all(data.dist, data.speeds, data.service, state.routes, state.lengths,
                     state.times, data.end, MAX_SEGMENT, state.touched)
        _relocate(data.dist, data.speeds, data.service, data.near, *arrays, data.end,
                  data.limit, state.touched)
        _exchange(data.dist, data.speeds, data.service, data.near, *arrays, data.end,
                  data.limit, state.touched,
                  kernels.insertion_cache(data.reward.size, state.lengths.size))
        _replace(data.dist, data.speeds, data.service, data.reward, data.near, *arrays,
                 data.end, data.limit, state.touched)
        lengths = state.lengths.copy()
        fill(data, state, rng, 1.0, 0.0)
        state.touched |= state.lengths != lengths
        if state.reward <= before + EPSILON:
            break
