"""The shared decoder of GA and PSO: target ordering + K-1 cut points -> routes, population-wide.

Encoding (docs/background.md §4). An ordering of the n targets is given as a Lehmer code:
digit ``i`` (0-based) lies in ``[0, n-1-i]`` and picks, from the targets not yet picked kept in
increasing id order, the one at that index; missing trailing digits are 0 (the last digit is
always 0, so GA stores only n-1). The K-1 cut points lie in ``[0, n]``; sorted, they split the
ordering into K consecutive segments, segment k (0-based) for UAV k.

Time model (etop's one, :mod:`etop.evaluate`). UAV k flies its segment in order from the depot;
the time after target j is ``sum of legs d/s_k + sum of the service times t_i`` of every kept
target up to j. "While they fit" means: a target is kept when the time after it (plus the last
leg to the end point, when the instance has one) is within ``T_max``; the first target that does
not fit ends the route, and it and the rest of the segment are dropped. This is the paper's
"if the remaining time is less than t_i it cannot obtain r_i" read with a clock that only moves
forward, and what the original GA and PSO fitness computes (their clocks keep running past the
first failure, so no later target of the segment can score either). The fit test uses
:attr:`etop.Instance.build_limit` (``T_max + tolerance / 2``), as every method does.

The kernels are numba-compiled (``cache=True``): one call scores a whole population
(:func:`rewards` fuses decoding and scoring; :func:`orderings`, :func:`score` and :func:`routes`
rebuild a plan).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit, uint64

from etop.instance import Instance


@dataclass(frozen=True)
class Tables:
    """An instance's numbers as contiguous arrays for the kernels (vertex 0 = depot).

    ``dist`` (n+1, n+1) distances; ``speeds`` (K,); ``service`` and ``reward`` (n+1,) by vertex
    id; ``end_dist`` (n+1,) distance to the end point (zeros without one); ``limit`` =
    :attr:`etop.Instance.build_limit`. Kernels compute a leg as ``dist / speed``, exactly the
    evaluator's value, and keep the small distance matrix (not K of them) in cache.
    """

    dist: np.ndarray
    speeds: np.ndarray
    service: np.ndarray
    reward: np.ndarray
    end_dist: np.ndarray
    limit: float

    @classmethod
    def of(cls, instance: Instance) -> Tables:
        n = instance.n
        end_dist = (instance.dist[: n + 1, n + 1] if instance.end is not None
                    else np.zeros(n + 1))
        # Without an end point this is the instance's own matrix, not a copy (200 MB at n=5000).
        return cls(dist=np.ascontiguousarray(instance.dist[: n + 1, : n + 1]),
                   speeds=np.array(instance.speeds),
                   service=np.array(instance.service_with_depot[: n + 1]),
                   reward=np.array(instance.reward_with_depot[: n + 1]),
                   end_dist=np.array(end_dist), limit=instance.build_limit)


@njit(cache=True)
def _lehmer(digits, n, rest, out):
    """Decode one Lehmer code ``digits`` (length m <= n) into ``out`` (n ids); ``rest`` is
    scratch. A digit outside its range [0, n-1-i] is clamped into it, so that no input can make
    the kernel read outside ``rest``. A plain shift of the remaining ids measured faster here
    than a Fenwick tree for n up to ~100; unsigned indices (no negative-index wraparound) and
    int32 ids make the shift ~1.7x faster."""
    m = digits.shape[0]
    one = uint64(1)
    for i in range(n):
        rest[i] = i + 1
    for i in range(n):
        j = uint64(min(max(digits[i], 0), n - 1 - i)) if i < m else uint64(0)
        out[i] = rest[j]
        end = uint64(n - 1 - i)
        while j < end:
            rest[j] = rest[j + one]
            j += one


@njit(cache=True)
def _fly(order, cuts, dist, speeds, service, reward, end_dist, limit, bounds, kept):
    """Reward of one ordering split by ``cuts``; fills ``kept`` (route lengths, one a UAV).

    A cut point outside [0, n] is clamped into it, so that no input can make the kernel read
    outside ``order``."""
    n = order.shape[0]
    num_uavs = speeds.shape[0]
    # Insertion sort of the cut points into bounds[1:K] (K is small; no allocation).
    bounds[0] = 0
    for c in range(num_uavs - 1):
        value, slot = min(max(cuts[c], 0), n), c + 1
        while slot > 1 and bounds[slot - 1] > value:
            bounds[slot] = bounds[slot - 1]
            slot -= 1
        bounds[slot] = value
    bounds[num_uavs] = n
    total = 0.0
    for k in range(num_uavs):
        speed = speeds[k]
        clock = 0.0
        previous = 0
        position = bounds[k]
        while position < bounds[k + 1]:
            target = order[position]
            clock += dist[previous, target] / speed + service[target]
            if clock + end_dist[target] / speed > limit:
                break
            total += reward[target]
            previous = target
            position += 1
        kept[k] = position - bounds[k]
    return total


@njit(cache=True)
def orderings(codes: np.ndarray, n: int) -> np.ndarray:
    """Lehmer codes (P, m) with m <= n -> orderings (P, n) of target ids 1..n.

    Digit i belongs in [0, n-1-i]; one outside is clamped into it.
    """
    out = np.empty((codes.shape[0], n), dtype=np.int64)
    rest = np.empty(n, dtype=np.int32)
    for p in range(codes.shape[0]):
        _lehmer(codes[p], n, rest, out[p])
    return out


@njit(cache=True)
def _score(orders, cuts, dist, speeds, service, reward, end_dist, limit, kept):
    bounds = np.empty(speeds.shape[0] + 1, dtype=np.int64)
    rewards = np.empty(orders.shape[0])
    for p in range(orders.shape[0]):
        rewards[p] = _fly(orders[p], cuts[p], dist, speeds, service, reward, end_dist, limit,
                          bounds, kept[p])
    return rewards


@njit(cache=True)
def _rewards(codes, cuts, dist, speeds, service, reward, end_dist, limit):
    n = dist.shape[0] - 1
    bounds = np.empty(speeds.shape[0] + 1, dtype=np.int64)
    kept = np.empty(speeds.shape[0], dtype=np.int64)
    rest = np.empty(n, dtype=np.int32)
    order = np.empty(n, dtype=np.int64)
    rewards = np.empty(codes.shape[0])
    for p in range(codes.shape[0]):
        _lehmer(codes[p], n, rest, order)
        rewards[p] = _fly(order, cuts[p], dist, speeds, service, reward, end_dist, limit,
                          bounds, kept)
    return rewards


def score(tables: Tables, orders: np.ndarray, cuts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rewards (P,) and route lengths (P, K) of orderings (P, n) split by cut points (P, K-1).

    ``kept[p, k]`` is how many targets at the start of UAV k's segment form its route.
    """
    population = orders.shape[0]
    kept = np.empty((population, tables.speeds.size), dtype=np.int64)
    rewards = _score(orders, cuts.reshape(population, -1), tables.dist, tables.speeds,
                     tables.service, tables.reward, tables.end_dist, tables.limit, kept)
    return rewards, kept


def rewards(tables: Tables, codes: np.ndarray, cuts: np.ndarray) -> np.ndarray:
    """Rewards (P,) of Lehmer codes (P, m) split by cut points (P, K-1), in one pass (the same
    numbers as ``score(tables, orderings(codes, n), cuts)[0]``, without the orderings)."""
    return _rewards(codes, cuts.reshape(codes.shape[0], -1), tables.dist, tables.speeds,
                    tables.service, tables.reward, tables.end_dist, tables.limit)


#: Decoding work (about n^2 / 2 steps a row, the Lehmer shift) of one chunk of rows between
#: two looks at the clock: some 10 ms.
CHUNK_WORK = 20_000_000


def in_chunks(score: Callable[[slice], np.ndarray], rows: int, n: int,
              deadline: float = math.inf) -> np.ndarray:
    """``score(rows_slice)`` over consecutive slices covering ``rows`` rows, concatenated.

    With a ``deadline`` (a ``time.perf_counter()`` value) the clock is checked between
    chunks of about :data:`CHUNK_WORK` decoding steps: rows not reached in time get
    ``-inf``; the first chunk is always scored, so at least one row has a real value.
    """
    if deadline == math.inf:
        return score(slice(0, rows))
    out = np.full(rows, -np.inf)
    step = max(1, CHUNK_WORK // max(1, n * n // 2 + n))
    for first in range(0, rows, step):
        if first and time.perf_counter() >= deadline:
            break
        out[first:first + step] = score(slice(first, first + step))
    return out


def routes(order: np.ndarray, cuts: np.ndarray, kept: np.ndarray) -> list[list[int]]:
    """One individual's plan from its ordering, cut points and route lengths (see score);
    cut points are clamped into [0, n] as the kernels do."""
    starts = [0, *sorted(min(max(int(c), 0), len(order)) for c in cuts)]
    return [[int(t) for t in order[start:start + int(length)]]
            for start, length in zip(starts, kept, strict=True)]
