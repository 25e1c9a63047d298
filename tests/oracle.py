"""Exhaustive test oracle for tiny instances (n <= 8, K <= 3): the exact optimum by brute force.

Independent of etop's solvers: for every UAV and every subset of targets it finds the fastest
order by dynamic programming over (subset, last target) (Held-Karp, exact), then tries every
assignment of targets to UAVs or to nobody.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from etop import Instance
from etop.evaluate import route_time


def _fastest_orders(instance: Instance, k: int) -> tuple[list[float], list[list[int]]]:
    """For UAV k: minimal route time and an order realising it, for every target subset mask."""
    n = instance.n
    travel = instance.dist / float(instance.speeds[k])
    service = [0.0] + [float(t) for t in instance.service]
    end = n + 1 if instance.end is not None else None
    full = 1 << n
    best = [[math.inf] * n for _ in range(full)]
    parent = [[-1] * n for _ in range(full)]
    for j in range(n):
        best[1 << j][j] = travel[0, j + 1] + service[j + 1]
    for mask in range(1, full):
        for last in range(n):
            time = best[mask][last]
            if time == math.inf:
                continue
            for nxt in range(n):
                if mask & (1 << nxt):
                    continue
                candidate = time + travel[last + 1, nxt + 1] + service[nxt + 1]
                bigger = mask | (1 << nxt)
                if candidate < best[bigger][nxt]:
                    best[bigger][nxt] = candidate
                    parent[bigger][nxt] = last
    times = [0.0] + [math.inf] * (full - 1)
    orders: list[list[int]] = [[] for _ in range(full)]
    for mask in range(1, full):
        for last in range(n):
            time = best[mask][last]
            if end is not None:
                time += travel[last + 1, end]
            if time < times[mask]:
                times[mask] = time
                order, m, node = [], mask, last
                while node >= 0:
                    order.append(node + 1)
                    m, node = m ^ (1 << node), parent[m][node]
                orders[mask] = order[::-1]
    return times, orders


def feasible_orders(instance: Instance, uav: int, allowed: np.ndarray | None = None):
    """Every order of every target subset that UAV ``uav`` flies within ``build_limit``.

    Depth-first over prefixes: a prefix whose time before the end point is over the limit, or
    that holds a target ``allowed`` (a bool array over vertex ids 0..n) rules out, is dropped
    with all its extensions, since every extension only adds travel and service. Each order
    kept is checked by ``route_time`` itself.
    """
    n, limit = instance.n, instance.build_limit
    travel = instance.dist / float(instance.speeds[uav])
    service = [0.0] + [float(t) for t in instance.service]
    route: list[int] = []

    def extend(last: int, time: float):
        for target in range(1, n + 1):
            if target in route or (allowed is not None and not allowed[target]):
                continue
            arrival = time + travel[last, target] + service[target]
            if arrival > limit + 1e-9:  # slack: this sum's order is not route_time's
                continue
            route.append(target)
            if route_time(instance, uav, route) <= limit:
                yield tuple(route)
            yield from extend(target, arrival)
            route.pop()

    yield from extend(0, 0.0)


def brute_force_optimum(instance: Instance) -> tuple[float, list[list[int]]]:
    """The optimal reward and an optimal plan (target ids 1..n, one route per UAV)."""
    n, K = instance.n, instance.num_uavs
    assert n <= 8 and K <= 3, "the oracle is for tiny instances only"
    limit = instance.tmax + instance.tolerance
    fastest = [_fastest_orders(instance, k) for k in range(K)]
    rewards = [float(r) for r in instance.reward]
    best_reward, best_plan = 0.0, [[] for _ in range(K)]
    for owners in itertools.product(range(K + 1), repeat=n):  # K means "not visited"
        masks = [0] * K
        for target, owner in enumerate(owners):
            if owner < K:
                masks[owner] |= 1 << target
        if any(fastest[k][0][masks[k]] > limit for k in range(K)):
            continue
        reward = sum(rewards[t] for t, owner in enumerate(owners) if owner < K)
        if reward > best_reward + 1e-9:
            best_reward = reward
            best_plan = [list(fastest[k][1][masks[k]]) for k in range(K)]
    return best_reward, best_plan


def random_tiny_instance(rng: np.random.Generator, name: str = "tiny") -> Instance:
    """A random tiny instance: n <= 8, K <= 3, with equal speeds, unreachable targets and zero
    service times appearing often."""
    n = int(rng.integers(1, 9))
    K = int(rng.integers(1, 4))
    speeds = rng.choice([1.0, 1.5, 3.0], size=K) if rng.random() < 0.7 else np.full(K, 2.0)
    x = rng.integers(-50, 51, size=n).astype(float)
    y = rng.integers(-50, 51, size=n).astype(float)
    reward = rng.integers(1, 11, size=n).astype(float)
    service = (rng.integers(0, 15, size=n) if rng.random() < 0.7 else np.zeros(n)).astype(float)
    tmax = float(rng.uniform(15, 90))
    return Instance(name=name, depot=(0.0, 0.0), x=x, y=y, reward=reward, service=service,
                    speeds=speeds, tmax=tmax)


def tiny_instances(count: int, seed: int) -> list[Instance]:
    """``count`` random tiny instances named tiny-0 .., drawn from one seeded generator."""
    rng = np.random.default_rng(seed)
    return [random_tiny_instance(rng, name=f"tiny-{i}") for i in range(count)]


def with_end_point(instance: Instance) -> Instance:
    """The same targets with an end point that every non-empty route must reach (classic TOP)."""
    return instance.replace(end=(10.0, -5.0), tmax=instance.tmax * 1.5)


def solved_tiny_instances(count: int, seed: int, end_point: bool = False):
    """``(index, instance, brute-force optimum)`` for :func:`tiny_instances`, each with an
    end point when ``end_point``."""
    for index, instance in enumerate(tiny_instances(count, seed)):
        if end_point:
            instance = with_end_point(instance)
        yield index, instance, brute_force_optimum(instance)[0]


def cover_route_counts(instance: Instance, targets) -> set[int]:
    """The numbers of non-empty routes with which some plan serves every one of ``targets``
    (ids; the others unserved: serving more only adds time)."""
    K = instance.num_uavs
    limit = instance.tmax + instance.tolerance
    fastest = [_fastest_orders(instance, k)[0] for k in range(K)]
    counts: set[int] = set()
    for owners in itertools.product(range(K), repeat=len(targets)):
        masks = [0] * K
        for target, owner in zip(targets, owners, strict=True):
            masks[owner] |= 1 << (int(target) - 1)
        if all(fastest[k][masks[k]] <= limit for k in range(K)):
            counts.add(sum(1 for mask in masks if mask))
    return counts
