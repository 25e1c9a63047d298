"""Can every rewarded target be served? A Held-Karp bound that says when it cannot.

When no plan serves every reachable target of positive reward, every plan misses one, so
the total reachable reward less the smallest such reward bounds the optimum. This matters
where the route-based bound is out of reach: on Chao's p4.2.r (2 UAVs, 98 targets, routes of
about 50 targets) column generation does not converge within a minute and the only other
bound is the total.

The test is a Lagrangian (Held & Karp 1970) lower bound on the total distance of ``k``
routes (from the depot, to the end point if there is one) that together visit every target,
for each ``k`` from 1 to K: such routes are a spanning tree of the depot and the targets in
which the depot has ``k`` neighbours, plus ``k`` last legs (to the end point, or of length 0
for open routes) from ``k`` distinct targets, and every target has 2 neighbours in all.
Pricing those degrees with multipliers ``lam`` gives, for every ``lam``, a bound: the
cheapest such structure at distances ``d_ij + lam_i + lam_j``, less ``2 sum_targets lam_i +
k lam_depot``. UAV ``j`` flies at most ``speed_j x (tmax - its service time)``, so ``k``
UAVs fly at most ``tmax x (the k largest speeds) - min speed x (the targets' service
time)``; a bound above that for every ``k`` proves that no plan serves every target.
Subgradient steps (Polyak's rule towards the budget) raise the bound.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numba
import numpy as np

from etop.instance import Instance
from etop.plan import Plan

from .covering_mip import MAX_TARGETS as MIP_TARGETS
from .covering_mip import cover_with_routes

#: Subgradient steps per number of routes at most, and the step factor's start, its halving
#: after this many steps without a better bound, and the factor at which the search gives up.
COVERING_STEPS = 1000
STEP_FACTOR = 2.0
STALL_STEPS = 20
MIN_STEP_FACTOR = 1e-3
#: All the steps of one test together scan at most this many vertex pairs, so that it stays
#: a small part of a solve without a time limit (0.08 s on xxl-tight-00: a thousand targets,
#: fifty UAVs, four steps per number of routes).
COVERING_WORK = 2e8
#: The bound must beat the distance budget by this share of the distance the UAVs can fly
#: (float rounding in the sums; absolute, since service times may cancel the budget to 0).
SAFETY = 1e-7
#: A number of routes whose Held-Karp bound reaches this share of its distance budget, yet
#: not the budget, goes to the covering MIP (when the caller gives it time): on Chao's
#: instances only six came so close (p4.2.s at 0.9935 of it), and the MIP needs tens of
#: seconds where the bound is far from the budget (p4.3.t, 0.969: undecided in 180 s).
MIP_RATIO = 0.99


@numba.njit(cache=True)
def _spanning_tree_degrees(cost: np.ndarray) -> tuple[float, np.ndarray]:
    """Prim's algorithm on a dense symmetric ``cost``: the minimum spanning tree's weight and
    each vertex's degree in it."""
    size = cost.shape[0]
    in_tree = np.zeros(size, dtype=np.bool_)
    nearest = cost[0].copy()
    parent = np.zeros(size, dtype=np.int64)
    degree = np.zeros(size, dtype=np.int64)
    in_tree[0] = True
    weight = 0.0
    for _ in range(size - 1):
        best, j = np.inf, -1
        for v in range(size):
            if not in_tree[v] and nearest[v] < best:
                best, j = nearest[v], v
        in_tree[j] = True
        weight += best
        degree[j] += 1
        degree[parent[j]] += 1
        for v in range(size):
            if not in_tree[v] and cost[j, v] < nearest[v]:
                nearest[v] = cost[j, v]
                parent[v] = j
    return weight, degree


def covering_distance_bound(dist: np.ndarray, last_leg: np.ndarray, routes: int,
                            budget: float, steps: int = COVERING_STEPS,
                            deadline: float = math.inf) -> float:
    """A lower bound on the total distance of ``routes`` routes that together visit every
    target: ``dist`` the distances between the depot (row 0) and the targets (its diagonal
    ``inf``), ``last_leg`` by target the distance to the end point (zeros for open routes).
    The subgradient stops once the bound exceeds ``budget``, after ``steps`` steps, or at
    ``deadline`` (a ``time.perf_counter`` value). The multipliers are free: the degrees are
    equalities."""
    degree_needed = np.full(dist.shape[0], 2.0)  # in the tree and the last legs together
    degree_needed[0] = routes
    lam = np.zeros(dist.shape[0])
    best, factor, stall = -math.inf, STEP_FACTOR, 0
    for _ in range(steps):
        if time.perf_counter() >= deadline:
            break
        weight, degree = _spanning_tree_degrees(dist + lam[:, None] + lam[None, :])
        ends = np.argsort(last_leg + lam[1:], kind="stable")[:routes]
        weight += float((last_leg + lam[1:])[ends].sum())
        degree[1 + ends] += 1
        value = weight - float(degree_needed @ lam)
        if value > best:
            best, stall = value, 0
        else:
            stall += 1
            if stall >= STALL_STEPS:
                factor, stall = factor / 2.0, 0
        step = degree - degree_needed
        norm = float(step @ step)
        if best > budget or norm == 0.0 or factor < MIN_STEP_FACTOR:
            break
        lam += factor * (budget - value) / norm * step
    return best


def covered_targets(instance: Instance) -> np.ndarray:
    """The ids of the targets the covering question is about: rewarded, and reachable."""
    served = instance.reachable.any(axis=0) & (instance.reward > 0)
    return np.flatnonzero(served) + 1


def route_budget(instance: Instance, targets: np.ndarray, routes: int) -> float:
    """The most distance ``routes`` UAVs can fly in all while serving ``targets``: T_max
    times their ``routes`` largest speeds, less the slowest speed times the targets' service
    time (see the module docstring), plus the rounding allowance :data:`SAFETY`."""
    speeds = np.sort(np.asarray(instance.speeds, dtype=np.float64))[::-1]
    service = float(np.asarray(instance.service, dtype=np.float64)[targets - 1].sum())
    flyable = instance.max_route_time * float(speeds[:routes].sum())
    return flyable - float(speeds[-1]) * service + SAFETY * flyable


@dataclass
class Covering:
    """The covering test's answer: ``bound`` on every plan's reward; ``plan`` when the test
    found a plan that serves every covered target."""

    bound: float
    plan: Plan | None = None


def covering_bound(instance: Instance, deadline: float = math.inf,
                   mip_deadline: float | None = None) -> Covering:
    """An upper bound on every plan's reward: the reachable reward, less the smallest reward
    of a rewarded reachable target when no plan can serve them all (see the module's
    docstring; shown by ``deadline``, a ``time.perf_counter`` value, or not at all).

    With ``mip_deadline``, a number of routes Held-Karp cannot exclude but comes within
    :data:`MIP_RATIO` of is decided by :func:`.covering_mip.cover_with_routes` until then,
    which either excludes it or finds a plan that serves every target."""
    targets = covered_targets(instance)
    total = instance.reachable_reward
    if targets.size <= 1:  # (a reachable target alone is served)
        return Covering(total)
    ids = np.concatenate([[0], targets])
    dist = np.array(instance.dist[np.ix_(ids, ids)], dtype=np.float64)
    np.fill_diagonal(dist, np.inf)
    last_leg = (np.array(instance.dist[targets, instance.n + 1], dtype=np.float64)
                if instance.end is not None else np.zeros(targets.size))
    most = min(instance.num_uavs, targets.size)
    steps = int(min(COVERING_STEPS, max(1.0, COVERING_WORK / (ids.size ** 2 * most))))
    try_mip = mip_deadline is not None and targets.size <= MIP_TARGETS
    open_counts = []  # the numbers of routes Held-Karp could not exclude
    # the most UAVs first: its budget is the largest, so it is the likeliest to fail
    for routes in range(most, 0, -1):
        budget = route_budget(instance, targets, routes)
        bound = covering_distance_bound(dist, last_leg, routes, budget, steps, deadline)
        if bound <= budget:
            if not try_mip or bound < MIP_RATIO * budget:
                return Covering(total)
            open_counts.append((routes, budget))
    for routes, budget in open_counts:
        answer = cover_with_routes(instance, targets, routes, budget, mip_deadline)
        if answer.plan is not None:
            return Covering(total, answer.plan)
        if not answer.excluded:
            return Covering(total)
    return Covering(total - float(instance.reward[targets - 1].min()))
