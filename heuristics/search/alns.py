"""The adaptive large neighbourhood search: destroy, repair, improve, accept, repeat.

Each iteration picks a destroy and a repair operator by roulette over adaptive weights (as in
Ropke & Pisinger 2006, and the ALNS package), applies them to a copy of the current state,
runs the local search, and asks the acceptance criterion whether the candidate becomes the
current state. An operator pair's weights move towards the score of its outcome (a new best,
better than the current state, accepted, rejected; at least MIN_WEIGHT). After
``restart_after`` iterations without a new best the search resumes from the best state. With a
:class:`~.recombine.RoutePool`, every candidate's routes are pooled and, at the pool's
progress points, the best packing of pooled routes replaces the best state when it is better.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .criteria import AcceptanceCriterion, StoppingCriterion
from .recombine import RoutePool
from .state import SearchData, SearchState

Operator = Callable[[SearchData, SearchState, np.random.Generator], None]

#: Outcome scores: new best, better than current, accepted, rejected.
SCORES = (10.0, 5.0, 1.0, 0.0)
#: Weight of the old value when an operator's weight moves towards an outcome's score.
DECAY = 0.9
#: Least value a weight moves towards, so that no operator's chance falls to zero.
MIN_WEIGHT = 0.1
#: Iterations without a new best before the search goes back to the best state.
RESTART_AFTER = 2000


@dataclass
class SearchOutcome:
    """The best state, the history ``[seconds, best reward]`` of every new best, and counts."""

    best: SearchState
    history: list[list[float]] = field(default_factory=list)
    iterations: int = 0
    recombinations: int = 0
    stopped_by_clock: bool = False


@dataclass
class ALNS:
    """Destroy and repair operators (any callables of the :data:`Operator` shape), the local
    search run on every candidate (``improve``), and when to go back to the best state."""

    destroy: Sequence[Operator]
    repair: Sequence[Operator]
    improve: Operator | None = None
    restart_after: int = RESTART_AFTER

    def iterate(self, data: SearchData, initial: SearchState, accept: AcceptanceCriterion,
                stop: StoppingCriterion, rng: np.random.Generator,
                deadline: float | None = None, pool: RoutePool | None = None,
                recombine_seconds: float | None = None,
                upper_bound: float = np.inf) -> SearchOutcome:
        """Search from ``initial`` until ``stop`` says so, ``time.perf_counter()`` passes
        ``deadline`` or the best state's reward reaches ``upper_bound`` (nothing can beat
        it); returns the best state found. ``recombine_seconds`` limits each recombination
        MIP (and the deadline too)."""
        start = time.perf_counter()
        destroy_weights = np.ones(len(self.destroy))
        repair_weights = np.ones(len(self.repair))
        current = initial.copy()
        best = initial.copy()
        if pool is not None:
            pool.collect(initial)
        outcome = SearchOutcome(best, [[0.0, best.reward]])
        since_best = 0
        iteration = 0
        improved = False
        while True:
            seconds = time.perf_counter() - start
            if deadline is not None and time.perf_counter() >= deadline:
                outcome.stopped_by_clock = True
                break
            if stop(iteration, seconds, improved) or best.reward >= upper_bound - 1e-9:
                break
            progress = stop.progress(iteration, seconds)
            packed = None
            if pool is not None and pool.due(progress):
                limit = recombine_seconds
                if deadline is not None:
                    left = deadline - time.perf_counter()
                    limit = left if limit is None else min(limit, left)
                packed = pool.recombine(best, limit)
                if packed is not None:
                    current, best = packed, packed.copy()
                    outcome.best = best
                    outcome.history.append([time.perf_counter() - start, best.reward])
                    since_best = 0
                outcome.recombinations += 1
            d = int(rng.choice(len(self.destroy), p=destroy_weights / destroy_weights.sum()))
            r = int(rng.choice(len(self.repair), p=repair_weights / repair_weights.sum()))
            candidate = current.copy()
            self.destroy[d](data, candidate, rng)
            self.repair[r](data, candidate, rng)
            candidate.touch_changes(current)
            if self.improve is not None:
                self.improve(data, candidate, rng)
            if pool is not None:
                pool.collect(candidate)
            improved = candidate.better_than(best)
            if improved:
                score = SCORES[0]
            elif candidate.better_than(current):
                score = SCORES[1]
            elif accept(best, current, candidate, progress, rng):
                score = SCORES[2]
            else:
                score = SCORES[3]
            if score > SCORES[3]:
                current = candidate
            if improved:
                best = candidate.copy()
                outcome.best = best
                outcome.history.append([time.perf_counter() - start, best.reward])
                since_best = 0
            else:
                since_best += 1
                if since_best >= self.restart_after:
                    current, since_best = best.copy(), 0
            destroy_weights[d] = DECAY * destroy_weights[d] + (1 - DECAY) * max(score, MIN_WEIGHT)
            repair_weights[r] = DECAY * repair_weights[r] + (1 - DECAY) * max(score, MIN_WEIGHT)
            improved |= packed is not None  # what the stopping criterion is told
            iteration += 1
        outcome.iterations = iteration
        return outcome
