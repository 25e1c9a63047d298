"""The paper's genetic algorithm (section III-A), vectorised across the population.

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

from etop.instance import Instance
from etop.result import FEASIBLE, TIME_LIMIT, Result
from etop.solvers import Param, Solver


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
    length = highs.size

    def fitness(genes: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        orders = decode.orderings(genes[:, num_cuts:], n)
        rewards, kept = decode.score(tables, orders, genes[:, :num_cuts])
        return rewards, orders, kept

    pop = rng.integers(0, highs + 1, size=(pop_size, length))
    pop_fit = fitness(pop)[0]
    best_fit, best_genes = -1.0, pop[0]
    history: list[list[float]] = []
    stall = generations = 0
    status = FEASIBLE
    pairs = pop_size // 2
    columns = np.arange(length)
    while stall < stall_generations and (max_generations is None or generations < max_generations):
        # Crossover: pairs (2i, 2i+1) exchange the genes [x1, x2).
        crossing = np.flatnonzero(rng.random(pairs) < crossover_rate)
        first, second = pop[2 * crossing], pop[2 * crossing + 1]
        x1 = rng.integers(0, max(num_cuts, 1), size=crossing.size)
        x2 = num_cuts + rng.integers(1, max(n - 1, 1) + 1, size=crossing.size)
        swap = (columns >= x1[:, None]) & (columns < np.minimum(x2, length)[:, None])
        offspring = np.concatenate([np.where(swap, second, first), np.where(swap, first, second)])
        trial = np.concatenate([pop, offspring])
        # Mutation of parents and offspring, gene by gene.
        rows, cols = np.nonzero(rng.random(trial.shape) < mutation_rate)
        trial[rows, cols] = (rng.random(rows.size) * (highs[cols] + 1)).astype(np.int64)
        trial_fit = np.concatenate([pop_fit, np.zeros(offspring.shape[0])])
        changed = np.zeros(trial.shape[0], dtype=bool)
        changed[rows] = True
        changed[pop_size:] = True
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
