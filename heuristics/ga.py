"""The paper's genetic algorithm (section III-A): compiled breeding, population-wide decoding.

Chromosome: K-1 cut points in ``[0, n]`` followed by n-1 Lehmer digits of the target ordering
(digit j in ``[0, n-1-j]``; the n-th is always 0), decoded by :mod:`etop.heuristics.decode`.
Fitness = total reward of the decoded plan. Each generation: the population is paired in order
(0,1), (2,3), ...; each pair crosses over with probability ``crossover_rate`` by swapping the
genes ``[x1, x2)`` with x1 among the cut genes and x2 among the ordering genes (the original
code's choice); every gene of parents and offspring mutates with probability ``mutation_rate``
to a uniform value of its range; roulette (fitness-proportional) selection over parents +
offspring draws the next ``pop_size`` parents. The run stops when the best fitness has not
improved for ``stall_generations`` generations (or at ``max_generations``, or ``time_limit``).

Departures from the original code (docs/background.md §5), and why:

* fitness is the decoder's, under etop's time model: the last target's service is charged (the
  code charged each service only before the next leg, so its plans could break T_max);
* crossover really exchanges the segment between the two parents and leaves the parents intact
  (the code wrote through numpy views: the second child was a copy of its parent and the first
  overwrote its parent in the population);
* mutation rate 0.05 per gene as the paper says (the code used 0.005);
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


def _draws_needed(pop_size: int, length: int) -> int:
    """Most uniforms one ``_breed`` call can consume (every gene mutated: a gap and a value)."""
    pairs = pop_size // 2
    return pop_size + 3 * pairs + 2 * (pop_size + 2 * pairs) * length + 1


@njit(cache=True)
def _breed(uniforms, cursor, previous, previous_fit, pop_size, select, highs, num_cuts,
           crossover_rate, mutation_rate):
    """One generation's trial population: parents followed by offspring, after crossover and
    mutation, with the parents' fitness carried over, the rows that changed, and the new cursor.

    Random numbers are read from ``uniforms`` (U[0, 1) draws of the run's Generator) from
    ``cursor`` on: passing the Generator itself to numba costs more than the generation.

    With ``select``, the ``pop_size`` parents are first drawn from ``previous`` by roulette on
    ``previous_fit`` (the first row whose running sum reaches the draw; row 0 if all are 0;
    a fitness that is not a positive number weighs 0);
    otherwise ``previous`` is the parent population. Crossover draws, for each pair in order,
    one uniform and, if it crosses, x1 then x2; mutation then walks the rows' genes in order and
    redraws each with probability ``mutation_rate``.
    """
    length = previous.shape[1]
    pairs = pop_size // 2
    trial = np.empty((pop_size + 2 * pairs, length), dtype=np.int64)
    fitness = np.zeros(pop_size + 2 * pairs)
    if select:
        # Only positive finite fitness weighs on the wheel and the pick is clamped to a row,
        # so no fitness value (NaN, -inf) can make it read outside ``previous``.
        usable = np.isfinite(previous_fit) & (previous_fit > 0.0)
        wheel = np.cumsum(np.where(usable, previous_fit, 0.0))
        last = previous.shape[0] - 1
        for row in range(pop_size):
            chosen = min(np.searchsorted(wheel, uniforms[cursor] * wheel[-1]), last)
            cursor += 1
            trial[row] = previous[chosen]
            fitness[row] = previous_fit[chosen]
    else:
        trial[:pop_size] = previous
        fitness[:pop_size] = previous_fit
    changed = np.zeros(pop_size + 2 * pairs, dtype=np.bool_)
    rows = pop_size
    ordering_genes = length - num_cuts
    for pair in range(pairs):
        crossing = uniforms[cursor] < crossover_rate
        cursor += 1
        if crossing:
            x1 = int(uniforms[cursor] * max(num_cuts, 1))
            x2 = min(num_cuts + 1 + int(uniforms[cursor + 1] * max(ordering_genes, 1)), length)
            cursor += 2
            first, second = trial[2 * pair], trial[2 * pair + 1]
            trial[rows] = first
            trial[rows + 1] = second
            trial[rows, x1:x2] = second[x1:x2]
            trial[rows + 1, x1:x2] = first[x1:x2]
            changed[rows] = changed[rows + 1] = True
            rows += 2
    if mutation_rate > 0.0 and length > 0:
        # Independent per-gene mutations, drawn as geometric gaps between mutated genes
        # (the same distribution as one uniform per gene, ~1/rate times fewer draws).
        # A gap is 1 + floor(log(1-u) / log(1-rate)) by inversion (always 1 at rate 1).
        scale = 0.0 if mutation_rate >= 1.0 else 1.0 / np.log1p(-mutation_rate)
        # Positions stay floats until known to be in range (a tiny rate gives huge gaps).
        position = np.log1p(-uniforms[cursor]) * scale
        cursor += 1
        while position < rows * length:
            slot = int(position)
            row, gene = slot // length, slot % length
            trial[row, gene] = int(uniforms[cursor] * (highs[gene] + 1))
            changed[row] = True
            position = slot + 1 + np.log1p(-uniforms[cursor + 1]) * scale
            cursor += 2
    return trial[:rows], fitness[:rows], changed[:rows], cursor


def solve_ga(instance: Instance, *, seed: int | None = None, time_limit: float | None = None,
             pop_size: int = 50, crossover_rate: float = 0.6, mutation_rate: float = 0.05,
             stall_generations: int = 500, max_generations: int | None = None) -> Result:
    """Run the GA; ``time_limit`` in seconds; history holds one ``[seconds, best]`` a generation."""
    start = time.perf_counter()
    deadline = math.inf if time_limit is None else start + time_limit
    rng = np.random.default_rng(seed)
    tables = decode.Tables.of(instance)
    n, K = instance.n, instance.num_uavs
    num_cuts = K - 1
    # Inclusive upper bound of every gene: cut points in [0, n], Lehmer digit j in [0, n-1-j].
    highs = np.concatenate([np.full(num_cuts, n), n - 1 - np.arange(max(n - 1, 0))])

    def fitness(genes: np.ndarray) -> np.ndarray:
        # Scored in chunks with the clock checked in between: on thousands of targets one
        # population takes seconds. Rows the deadline cut off score -inf, never a best.
        return decode.in_chunks(lambda rows: decode.rewards(
            tables, genes[rows, num_cuts:], genes[rows, :num_cuts]), genes.shape[0], n, deadline)

    trial = rng.integers(0, highs + 1, size=(pop_size, highs.size))
    need = _draws_needed(pop_size, highs.size)
    uniforms, cursor = rng.random(0), 0
    trial_fit = fitness(trial)
    best_fit, best_genes = -1.0, trial[int(np.argmax(trial_fit))]
    history: list[list[float]] = []
    stall = generations = 0
    status = FEASIBLE
    while stall < stall_generations and (max_generations is None or generations < max_generations):
        if time.perf_counter() >= deadline:
            status = TIME_LIMIT
            break
        if uniforms.size - cursor < need:
            uniforms, cursor = rng.random(max(16 * need, 1 << 16)), 0
        trial, trial_fit, changed, cursor = _breed(
            uniforms, cursor, trial, trial_fit, pop_size, generations > 0, highs, num_cuts,
            crossover_rate, mutation_rate)
        if changed.any():
            trial_fit[changed] = fitness(trial[changed])
        generations += 1
        top = int(np.argmax(trial_fit))
        if trial_fit[top] > best_fit:
            best_fit, best_genes, stall = float(trial_fit[top]), trial[top].copy(), 0
        else:
            stall += 1
        history.append([time.perf_counter() - start, best_fit])
    orders = decode.orderings(best_genes[None, num_cuts:], n)
    _, kept = decode.score(tables, orders, best_genes[None, :num_cuts])
    plan = decode.routes(orders[0], best_genes[:num_cuts], kept[0])
    return Result.from_plan(instance, "ga", plan, status, history=history,
                            seconds=time.perf_counter() - start,
                            stats={"generations": generations})


def _warm_up() -> None:
    """Compile the breeding and decoding kernels on a tiny instance."""
    solve_ga(generate("small", 0, num_uavs=2, num_targets=6), seed=0, max_generations=2)


SOLVER = Solver(
    "ga", solve_ga, warm_up=_warm_up,
    params={
        "pop_size": Param(int, low=2, help="population size"),
        "crossover_rate": Param(float, low=0.0, high=1.0,
                                help="probability that a pair of parents crosses over"),
        "mutation_rate": Param(float, low=0.0, high=1.0,
                               help="probability that a gene is redrawn"),
        "stall_generations": Param(int, low=1,
                                   help="stop after this many generations without improvement"),
        "max_generations": Param(int, low=1, help="hard cap on generations (none: no cap)"),
    },
    description="the paper's genetic algorithm (ordering + cut points, roulette selection)")
