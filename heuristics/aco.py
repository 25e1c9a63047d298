"""The paper's ant colony optimisation (section III-B), one compiled construction per iteration.

One ant type per UAV (its speed) and one pheromone matrix per type, ``tau[k]`` over vertices
0..n, all ones at the start. Each iteration sends ``groups`` groups of K ants, ant k of a group
flying for UAV k; a group's ants share its unvisited list (ant 0 first, then ant 1, ...). An ant
starts at the depot and picks its next target j among the unvisited by roulette on
``tau[k, i, j]^alpha * H(k, i, j)^beta`` with ``H = s_k r_j / (d_ij t_j)``; it stops when that
target would not fit: when the time after it (legs ``d / s_k`` plus the service of every
visited target, plus the last leg to the end point if the instance has one) would exceed
``T_max``, or when nothing is left. Group reward = sum of its ants' rewards; ``r_max`` = best
group reward so far. Then, per type, ``tau[k] = (1 - V(k)) tau[k] + sum of H over the arcs its
ants flew`` with ``V(k) = base_evaporation + sum_{ants of type k} r_ant /
(1 + (r_max - r_group)^eta) / groups``. The plan is the best group ever seen.

Departures from the original code (docs/background.md §5), and why:

* the clock adds each leg (the code added the cumulative path length at every step, which
  over-charged travel and left time unused), so the ants run under etop's time model;
* ``d`` and ``t`` in H are floored at 1e-3 of their positive means (or 1 when none is positive)
  so that co-located targets or zero service times give a large, finite H (the code divided by
  zero);
* ``V(k)`` is capped at 1: when many groups tie with ``r_max`` the formula exceeds 1 and the
  code's pheromone went negative, which breaks the roulette. If every unvisited target has zero
  weight the pick is uniform among them;
* numbers come from one ``numpy.random.Generator`` seeded by the run's seed.

The construction of all ``groups * K`` ants of an iteration and the deposit are numba-compiled;
the construction runs a chunk of groups per call, with the clock checked between calls, so a
time limit holds on large instances (an iteration the deadline cuts short ends the run without
a pheromone update). H depends on the UAV only through its speed and is held once per speed
class; the pheromone is one (n+1)^2 matrix per UAV, so an instance whose matrices would exceed
``MEMORY_BUDGET`` is refused before any work.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from etop.errors import EtopError
from etop.generator import generate
from etop.heuristics import decode
from etop.instance import Instance
from etop.result import FEASIBLE, TIME_LIMIT, Result
from etop.solvers import Param, Solver

#: Most bytes of (n+1) x (n+1) matrices a run may hold (see :func:`matrices_needed`).
MEMORY_BUDGET = 2 * 10**9


@njit(cache=True)
def _construct(weights, dist, speeds, service, reward, end_dist, limit, draws, paths, lengths,
               gains, first_group, last_group):
    """Fill ``paths`` (ants, n), ``lengths`` and ``gains`` (ant rewards) of the groups
    ``first_group`` to ``last_group - 1`` of one iteration.

    Ant ``g * K + k`` is ant k of group g; ``draws`` (groups, K, n+1) are its uniforms.
    """
    num_types = draws.shape[1]
    n = dist.shape[0] - 1
    visited = np.zeros(n + 1, dtype=np.bool_)
    for g in range(first_group, last_group):
        visited[:] = False
        remaining = n
        for k in range(num_types):
            ant = g * num_types + k
            current, clock, count, total = 0, 0.0, 0, 0.0
            speed = speeds[k]
            for step in range(n + 1):
                if remaining == 0:
                    break
                mass = 0.0
                for j in range(1, n + 1):
                    if not visited[j]:
                        mass += weights[k, current, j]
                choice = -1
                if mass > 0.0:
                    threshold = draws[g, k, step] * mass
                    running = 0.0
                    for j in range(1, n + 1):
                        if not visited[j]:
                            running += weights[k, current, j]
                            choice = j
                            if threshold < running:
                                break
                else:
                    rank = int(draws[g, k, step] * remaining)
                    for j in range(1, n + 1):
                        if not visited[j]:
                            choice = j
                            if rank == 0:
                                break
                            rank -= 1
                after = clock + dist[current, choice] / speed + service[choice]
                if after + end_dist[choice] / speed > limit:
                    break
                clock = after
                visited[choice] = True
                remaining -= 1
                paths[ant, count] = choice
                count += 1
                total += reward[choice]
                current = choice
            lengths[ant] = count
            gains[ant] = total


@njit(cache=True)
def _deposit(heuristic, uav_class, paths, lengths, num_types, delta):
    """Add to ``delta[k]`` the heuristic value (``heuristic[uav_class[k]]``) of every arc
    flown by the ants of type k."""
    delta[:] = 0.0
    for ant in range(paths.shape[0]):
        k = ant % num_types
        c = uav_class[k]
        previous = 0
        for step in range(lengths[ant]):
            target = paths[ant, step]
            delta[k, previous, target] += heuristic[c, previous, target]
            previous = target


def heuristic_matrix(instance: Instance) -> np.ndarray:
    """``H[c, i, j] = s_c r_j / (d_ij t_j)`` per speed class c (UAV k uses class
    ``instance.uav_class[k]``) over vertices 0..n (column 0 is 0), guarded."""
    n = instance.n
    dist = instance.dist[: n + 1, : n + 1]

    def floor_of(values: np.ndarray) -> float:
        positive = values[values > 0]
        return 1e-3 * float(positive.mean()) if positive.size else 1.0

    d = np.maximum(dist, floor_of(dist))
    t = np.maximum(instance.service, floor_of(instance.service))
    heuristic = np.zeros((instance.class_speeds.size, n + 1, n + 1))
    heuristic[:, :, 1:] = (instance.class_speeds[:, None, None] * instance.reward[None, None, :]
                           / (d[None, :, 1:] * t[None, None, :]))
    return heuristic


def matrices_needed(num_uavs: int, num_classes: int, n: int) -> int:
    """Bytes of the (n+1) x (n+1) float matrices a run holds: pheromone, deposit and
    weights per UAV, heuristic and attraction per speed class."""
    return (3 * num_uavs + 2 * num_classes) * (n + 1) ** 2 * 8


def max_targets(num_uavs: int, num_classes: int) -> int:
    """The largest n whose matrices fit in :data:`MEMORY_BUDGET`."""
    return int(math.isqrt(MEMORY_BUDGET // ((3 * num_uavs + 2 * num_classes) * 8))) - 1


def solve_aco(instance: Instance, *, seed: int | None = None, time_limit: float | None = None,
              groups: int = 200, iterations: int = 150, alpha: float = 1.0, beta: float = 2.0,
              eta: float = 4.0, base_evaporation: float = 0.2) -> Result:
    """Run the ACO; ``time_limit`` in seconds; history: one ``[seconds, best]`` an iteration.

    Raises EtopError, before any work, when the instance needs more than
    :data:`MEMORY_BUDGET` bytes of pheromone matrices (one (n+1)^2 matrix per UAV).
    """
    n, K = instance.n, instance.num_uavs
    classes = instance.class_speeds.size
    if matrices_needed(K, classes, n) > MEMORY_BUDGET:
        raise EtopError(f"aco handles at most {max_targets(K, classes)} targets with {K} UAVs "
                        f"(this instance has {n}): its pheromone matrices, one (n+1)^2 matrix "
                        f"per UAV, would need {matrices_needed(K, classes, n) / 1e9:.1f} GB")
    start = time.perf_counter()
    deadline = math.inf if time_limit is None else start + time_limit
    rng = np.random.default_rng(seed)
    tables = decode.Tables.of(instance)
    uav_class = np.asarray(instance.uav_class)
    heuristic = heuristic_matrix(instance)
    attraction = heuristic**beta
    pheromone = np.ones((K, n + 1, n + 1))
    delta = np.empty_like(pheromone)
    weights = np.empty_like(pheromone)
    paths = np.zeros((groups * K, max(n, 1)), dtype=np.int64)
    lengths = np.zeros(groups * K, dtype=np.int64)
    gains = np.zeros(groups * K)
    # Groups per kernel call: an ant's step scans the n targets, so a group costs up to K n^2.
    chunk = max(1, decode.CHUNK_WORK // max(1, K * n * n))
    best_reward, best_routes = -1.0, [[] for _ in range(K)]
    history: list[list[float]] = []
    status = FEASIBLE
    for _ in range(iterations):
        if time.perf_counter() >= deadline:
            status = TIME_LIMIT
            break
        for k in range(K):
            np.multiply(pheromone[k] if alpha == 1.0 else pheromone[k] ** alpha,
                        attraction[uav_class[k]], out=weights[k])
        draws = rng.random((groups, K, n + 1))
        done = 0
        while done < groups and (done == 0 or time.perf_counter() < deadline):
            last = min(groups, done + chunk)
            _construct(weights, tables.dist, tables.speeds, tables.service, tables.reward,
                       tables.end_dist, tables.limit, draws, paths, lengths, gains, done, last)
            done = last
        per_ant = gains[: done * K].reshape(done, K)
        group_reward = per_ant.sum(axis=1)
        top = int(np.argmax(group_reward))
        if group_reward[top] > best_reward:
            best_reward = float(group_reward[top])
            best_routes = [paths[top * K + k, : lengths[top * K + k]].tolist() for k in range(K)]
        history.append([time.perf_counter() - start, best_reward])
        if done < groups:  # the deadline cut the iteration short: no pheromone update
            status = TIME_LIMIT
            break
        closeness = 1.0 / (1.0 + (best_reward - group_reward) ** eta)
        evaporation = base_evaporation + (per_ant * closeness[:, None]).sum(axis=0) / groups
        _deposit(heuristic, uav_class, paths, lengths, K, delta)
        pheromone *= (1.0 - np.minimum(evaporation, 1.0))[:, None, None]
        pheromone += delta
    return Result.from_plan(instance, "aco", best_routes, status, history=history,
                            seconds=time.perf_counter() - start,
                            stats={"iterations": len(history), "ants_per_iteration": groups * K})


def _warm_up() -> None:
    """Compile the construction and deposit kernels on a tiny instance."""
    solve_aco(generate("small", 0, num_uavs=2, num_targets=6), seed=0, groups=2, iterations=1)


SOLVER = Solver(
    "aco", solve_aco, warm_up=_warm_up,
    params={
        "groups": Param(int, low=1, help="groups of K ants per iteration (m)"),
        "iterations": Param(int, low=1, help="number of iterations"),
        "alpha": Param(float, low=0.0, high=10.0, help="pheromone exponent"),
        "beta": Param(float, low=0.0, high=10.0, help="heuristic exponent"),
        "eta": Param(float, low=0.0, high=10.0, help="exponent of the group-reward gap in V(type)"),
        "base_evaporation": Param(float, low=0.0, high=1.0,
                                  help="evaporation added to V(type) every iteration"),
    },
    description="the paper's ant colony (one ant type and pheromone matrix per UAV)")
