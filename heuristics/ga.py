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

Departures from the original code (REFERENCE.md section 4), and why:

* fitness is the decoder's, under etop's time model: the last target's service is charged (the
  code charged each service only before the next leg, so its plans could break T_max);
* crossover really exchanges the segment between the two parents and leaves the parents intact
  (the code wrote through numpy views: the second child was a copy of its parent and the first
  overwrote its parent in the population);
* mutation rate 0.05 per gene as the paper says (the code used 0.005);
* numbers come from one ``numpy.random.Generator`` seeded by the run's seed.
"""

from __future__ import annotations

import time

import numpy as np
from etop.heuristics import decode
from numba import njit

from etop.instance import Instance
from etop.result import FEASIBLE, TIME_LIMIT, Result
from etop.solvers import Param, Solver


@njit(cache=True)
def _breed(rng, pop, highs, num_cuts, crossover_rate, mutation_rate):
    """Parents followed by offspring, after crossover and mutation, and which rows changed.

    Crossover draws, for each pair in order, one uniform and, if it crosses, x1 then x2;
    mutation then walks the rows' genes in order and redraws each with probability
    ``mutation_rate``.
    """
    size, length = pop.shape
    pairs = size // 2
    trial = np.empty((size + 2 * pairs, length), dtype=np.int64)
    trial[:size] = pop
    changed = np.zeros(size + 2 * pairs, dtype=np.bool_)
    rows = size
    ordering_genes = length - num_cuts
    for pair in range(pairs):
        if rng.random() < crossover_rate:
            x1 = rng.integers(0, max(num_cuts, 1))
            x2 = min(num_cuts + rng.integers(1, max(ordering_genes, 1) + 1), length)
            trial[rows] = pop[2 * pair]
            trial[rows + 1] = pop[2 * pair + 1]
            trial[rows, x1:x2] = pop[2 * pair + 1, x1:x2]
            trial[rows + 1, x1:x2] = pop[2 * pair, x1:x2]
            changed[rows] = changed[rows + 1] = True
            rows += 2
    if mutation_rate > 0.0 and length > 0:
        # Independent per-gene mutations, drawn as geometric gaps between mutated genes
        # (the same distribution as one uniform per gene, ~1/rate times fewer draws).
        slot = rng.geometric(mutation_rate) - 1
        while slot < rows * length:
            row, gene = slot // length, slot % length
            trial[row, gene] = rng.integers(0, highs[gene] + 1)
            changed[row] = True
            slot += rng.geometric(mutation_rate)
    return trial[:rows], changed[:rows]


def solve_ga(instance: Instance, *, seed: int | None = None, time_limit: float | None = None,
             pop_size: int = 50, crossover_rate: float = 0.6, mutation_rate: float = 0.05,
             stall_generations: int = 500, max_generations: int | None = None) -> Result:
    """Run the GA; ``time_limit`` in seconds; history holds one ``[seconds, best]`` a generation."""
    start = time.perf_counter()
    rng = np.random.default_rng(seed)
    tables = decode.Tables.of(instance)
    n, K = instance.n, instance.num_uavs
    num_cuts = K - 1
    # Inclusive upper bound of every gene: cut points in [0, n], Lehmer digit j in [0, n-1-j].
    highs = np.concatenate([np.full(num_cuts, n), n - 1 - np.arange(max(n - 1, 0))])

    def fitness(genes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        orders = decode.orderings(genes[:, num_cuts:], n)
        rewards, kept = decode.score(tables, orders, genes[:, :num_cuts])
        return rewards, orders, kept

    pop = rng.integers(0, highs + 1, size=(pop_size, highs.size))
    pop_fit = fitness(pop)[0]
    best_fit, best_genes = -1.0, pop[0]
    history: list[list[float]] = []
    stall = generations = 0
    status = FEASIBLE
    while stall < stall_generations and (max_generations is None or generations < max_generations):
        trial, changed = _breed(rng, pop, highs, num_cuts, crossover_rate, mutation_rate)
        trial_fit = np.zeros(trial.shape[0])
        trial_fit[:pop_size] = pop_fit
        if changed.any():
            trial_fit[changed] = fitness(trial[changed])[0]
        generations += 1
        top = int(np.argmax(trial_fit))
        if trial_fit[top] > best_fit:
            best_fit, best_genes, stall = float(trial_fit[top]), trial[top].copy(), 0
        else:
            stall += 1
        # Roulette over parents + offspring (the first index whose running sum reaches the draw).
        wheel = np.cumsum(trial_fit)
        chosen = np.searchsorted(wheel, rng.random(pop_size) * wheel[-1], side="left")
        pop, pop_fit = trial[chosen], trial_fit[chosen]
        history.append([time.perf_counter() - start, best_fit])
        if time_limit is not None and time.perf_counter() - start >= time_limit:
            status = TIME_LIMIT
            break
    _, orders, kept = fitness(best_genes[None, :])
    plan = decode.routes(orders[0], best_genes[:num_cuts], kept[0])
    return Result.from_plan(instance, "ga", plan, status, history=history,
                            seconds=time.perf_counter() - start,
                            stats={"generations": generations})


SOLVER = Solver(
    "ga", solve_ga,
    params={
        "pop_size": Param(int, 50, low=2, help="population size"),
        "crossover_rate": Param(float, 0.6, low=0.0, high=1.0,
                                help="probability that a pair of parents crosses over"),
        "mutation_rate": Param(float, 0.05, low=0.0, high=1.0,
                               help="probability that a gene is redrawn"),
        "stall_generations": Param(int, 500, low=1,
                                   help="stop after this many generations without improvement"),
        "max_generations": Param(int, None, low=1, help="hard cap on generations (none: no cap)"),
    },
    description="the paper's genetic algorithm (ordering + cut points, roulette selection)")
