"""The paper's particle swarm optimisation (section III-C): compiled moves, swarm-wide decoding.

A position lies in ``[0, 1)^(n+K-1)``: dimension i < n gives the Lehmer digit
``floor(x_i * (n - i))`` of the target ordering, the last K-1 give the cut points
``floor(x * (n + 1))``; both are decoded by :mod:`etop.heuristics.decode`. Fitness = total reward.
Sizes from the paper: ``PN = 2(n+K-1)`` particles and ``iter = 40(n+K-1)`` iterations (the
original code used ``2(n+K)`` and ``40(n+K)`` capped at 4100; pass ``particles``/``iterations``
to reproduce those). Each iteration:

1. inertia ``w`` falls linearly from ``w_start`` to ``w_end``;
2. mutation: with probability ``mutation_prob``, each particle with probability
   ``mutation_particles`` gets ``int(mutation_share * (n+K-1))`` coordinates (drawn with
   replacement) redrawn uniformly in ``[0, 1)``; the mutants are re-scored (the code re-scored
   the whole swarm; the others' fitness cannot have changed);
3. local ring topology: particle i's neighbourhood starts as {i} and widens by one neighbour on
   each side every 2 iterations; its guide is the current position of the neighbour with the
   best current fitness (first in ring order on ties). Once the ring covers the swarm the guide
   is the global best;
4. ``v = w v + c1 r1 (pbest - x) + c2 r2 (guide - x)`` with fixed ``r1``, ``r2`` (the code's
   constriction factor is 1 for c1 = c2 = 2, so it is left out), ``x += v``, clamped to
   ``[0, 0.999]``; then personal and global bests are updated.

Departures from the original code (docs/background.md §5), and why:

* fitness under etop's time model (the decoder), the same judge as every method;
* the global best is a copy (the code kept a numpy view of a particle's row, so its "gbest"
  drifted with that particle);
* the ring starts from the initial fitness (the code's were zeros until a first re-scoring, so
  in the first iterations the guide could be the zero vector);
* numbers come from one ``numpy.random.Generator`` seeded by the run's seed.
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import njit

from etop.generator import generate
from etop.heuristics import decode
from etop.instance import Instance
from etop.result import FEASIBLE, TIME_LIMIT, Result
from etop.solvers import Param, Solver


@njit(cache=True)
def _clamp(value):
    """``value`` clamped to the position range [0, 0.999]; NaN gives 0.

    Every coordinate goes through it before it is floored to an index: a NaN (from an
    overflowing velocity) floored to an int is an arbitrary integer, an out-of-bounds read.
    """
    if value > 0.999:
        return 0.999
    if value > 0.0:
        return value
    return 0.0  # negative, or NaN (every comparison with NaN is false)


@njit(cache=True)
def _encode(x, n):
    """Positions (P, n+K-1) -> Lehmer digits ``floor(x_i (n-i))`` and cut points
    ``floor(x (n+1))``, each coordinate first clamped by :func:`_clamp`."""
    size, dim = x.shape
    codes = np.empty((size, n), dtype=np.int64)
    cuts = np.empty((size, dim - n), dtype=np.int64)
    for p in range(size):
        for i in range(n):
            codes[p, i] = int(_clamp(x[p, i]) * (n - i))
        for i in range(n, dim):
            cuts[p, i - n] = int(_clamp(x[p, i]) * (n + 1))
    return codes, cuts


@njit(cache=True)
def _move(x, v, pbest, guide, w, cognitive, social):
    """In place: ``v = w v + cognitive (pbest - x) + social (guide - x)``, ``x += v`` clamped
    to [0, 0.999] by :func:`_clamp`. ``guide`` has one row per particle, or one row shared by
    all."""
    size, dim = x.shape
    shared = guide.shape[0] == 1
    for p in range(size):
        g = 0 if shared else p
        for i in range(dim):
            here = x[p, i]
            speed = (w * v[p, i] + cognitive * (pbest[p, i] - here)
                     + social * (guide[g, i] - here))
            v[p, i] = speed
            x[p, i] = _clamp(here + speed)


def solve_pso(instance: Instance, *, seed: int | None = None, time_limit: float | None = None,
              particles: int | None = None, iterations: int | None = None,
              w_start: float = 0.9, w_end: float = 0.4, c1: float = 2.0, c2: float = 2.0,
              r1: float = 0.6, r2: float = 0.3, mutation_prob: float = 0.4,
              mutation_particles: float = 0.5, mutation_share: float = 0.5,
              init_velocity: float = 0.4) -> Result:
    """Run the PSO; ``time_limit`` in seconds; history holds one ``[seconds, best]`` an iteration.

    ``particles`` and ``iterations`` default to the paper's ``2(n+K-1)`` and ``40(n+K-1)``.
    """
    start = time.perf_counter()
    deadline = math.inf if time_limit is None else start + time_limit
    rng = np.random.default_rng(seed)
    tables = decode.Tables.of(instance)
    n, K = instance.n, instance.num_uavs
    dim = n + K - 1
    swarm = 2 * dim if particles is None else particles
    rounds = 40 * dim if iterations is None else iterations

    def fitness(x: np.ndarray) -> np.ndarray:
        # Encoded and scored in chunks with the clock checked in between: the paper's swarm
        # on thousands of targets takes far longer than a second to score. Particles the
        # deadline cut off score -inf, so they never become a best.
        return decode.in_chunks(lambda rows: decode.rewards(tables, *_encode(x[rows], n)),
                                x.shape[0], n, deadline)

    x = np.empty((swarm, dim))

    def draw_and_score(rows: slice) -> np.ndarray:
        block = x[rows]
        block[:] = rng.random(block.shape)
        return decode.rewards(tables, *_encode(block, n))

    # Drawn and scored a chunk of particles at a time (the same numbers as one draw), the
    # clock checked in between: on thousands of targets this alone can outlast a short limit.
    current = decode.in_chunks(draw_and_score, swarm, n, deadline)
    if time.perf_counter() >= deadline:
        # No time left to search (nor to build its three more swarm-sized arrays).
        return _result(instance, tables, x[int(np.argmax(current))], TIME_LIMIT, start, [],
                       swarm)
    v = rng.uniform(0.0, init_velocity, size=(swarm, dim))
    pbest, pbest_fit = x.copy(), current.copy()
    top = int(np.argmax(pbest_fit))
    gbest, gbest_fit = pbest[top].copy(), float(pbest_fit[top])
    guide = np.zeros(x.shape)
    offsets = np.array([0])
    particle = np.arange(swarm)
    replaced = int(mutation_share * dim)
    history: list[list[float]] = []
    status = FEASIBLE

    def update_bests() -> None:
        nonlocal gbest, gbest_fit
        better = current > pbest_fit
        pbest[better], pbest_fit[better] = x[better], current[better]
        top = int(np.argmax(pbest_fit))
        if pbest_fit[top] > gbest_fit:
            gbest, gbest_fit = pbest[top].copy(), float(pbest_fit[top])

    for t in range(rounds):
        if time.perf_counter() >= deadline:
            status = TIME_LIMIT
            break
        w = (w_start - w_end) * (rounds - t) / rounds + w_end
        if rng.random() < mutation_prob:
            mutants = np.flatnonzero(rng.random(swarm) < mutation_particles)
            rows = np.repeat(mutants, replaced)
            cols = np.floor(rng.random(rows.size) * dim).astype(np.int64)
            # Draws with replacement, as the code: a coordinate drawn twice gets one of its values.
            x[rows, cols] = rng.random(rows.size)
            # Only mutants can have changed fitness; the code re-scored the whole swarm.
            if mutants.size:
                current[mutants] = fitness(x[mutants])
                update_bests()
        if offsets.size < swarm:
            if t % 2 == 0:
                k = offsets.size // 2 + 1
                offsets = np.concatenate([offsets, [-k, k]])
            ring = (particle[:, None] + offsets[None, :]) % swarm
            neighbour_fit = current[ring]
            best = np.argmax(neighbour_fit, axis=1)
            # The code's guide only moves to a neighbour with positive fitness.
            moves = neighbour_fit[particle, best] > 0
            guide[moves] = x[ring[particle, best]][moves]
            target = guide
        else:
            target = gbest[None, :]
        _move(x, v, pbest, target, w, c1 * r1, c2 * r2)
        current = fitness(x)
        update_bests()
        history.append([time.perf_counter() - start, gbest_fit])
    return _result(instance, tables, gbest, status, start, history, swarm)


def _result(instance: Instance, tables: decode.Tables, position: np.ndarray, status: str,
            start: float, history: list[list[float]], swarm: int) -> Result:
    """The run's Result: the plan the particle ``position`` decodes to."""
    codes, cuts = _encode(position[None, :], instance.n)
    orders = decode.orderings(codes, instance.n)
    _, kept = decode.score(tables, orders, cuts)
    plan = decode.routes(orders[0], cuts[0], kept[0])
    return Result.from_plan(instance, "pso", plan, status, history=history,
                            seconds=time.perf_counter() - start,
                            stats={"particles": swarm, "iterations": len(history)})


def _warm_up() -> None:
    """Compile the move, encode and decoding kernels on a tiny instance."""
    solve_pso(generate("small", 0, num_uavs=2, num_targets=6), seed=0, iterations=2)


SOLVER = Solver(
    "pso", solve_pso, warm_up=_warm_up,
    params={
        "particles": Param(int, low=1, help="swarm size (none: the paper's 2(n+K-1))"),
        "iterations": Param(int, low=1,
                            help="number of iterations (none: the paper's 40(n+K-1))"),
        "w_start": Param(float, low=0.0, high=1.0, help="inertia at the first iteration"),
        "w_end": Param(float, low=0.0, high=1.0, help="inertia at the last iteration"),
        "c1": Param(float, low=0.0, high=10.0, help="cognitive coefficient"),
        "c2": Param(float, low=0.0, high=10.0, help="social coefficient"),
        "r1": Param(float, low=0.0, high=1.0, help="fixed cognitive random factor"),
        "r2": Param(float, low=0.0, high=1.0, help="fixed social random factor"),
        "mutation_prob": Param(float, low=0.0, high=1.0,
                               help="probability that an iteration mutates the swarm"),
        "mutation_particles": Param(float, low=0.0, high=1.0,
                                    help="probability that a particle mutates then"),
        "mutation_share": Param(float, low=0.0, high=1.0,
                                help="share of a mutant's coordinates redrawn"),
        "init_velocity": Param(float, low=0.0, high=1.0, help="initial velocities are U[0, this)"),
    },
    description="the paper's particle swarm (ring topology widening to global, mutation)")
