"""The set-packing master over routes, its LP kept warm in HiGHS while columns, cuts and
branching bounds change.

Rows: target ``i`` (id 1..n) is row ``i - 1``, ``sum_p a_ip z_p`` in ``[lower_i, 1]`` (``a_ip``
the number of visits, 2 on an ng-route's cycle); speed class ``c`` is row ``n + c``, its route
count in ``[lower_c, upper_c]`` (``[0, m_c]`` at the root); subset-row cut ``s`` on targets
``S`` is row ``n + C + s``, ``sum_p a_Sp z_p <= 1`` (``a_Sp``: :func:`cut_coefficient`). A
column is a route of one class worth its reward (a revisit counted again; such a column
never reaches 1). Each row has an artificial column of cost :attr:`RouteMaster.penalty` so
a node's LP is always feasible: an LP that needs one is worth less than nothing, and the
node is pruned.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

import highspy
import numpy as np

from etop.packing import INF, Column, packing_model

#: Columns the visit matrix and the arc lists have room for at first (they double when full).
INITIAL_COLUMNS = 1024


def _room(array: np.ndarray, size: int) -> np.ndarray:
    """``array`` itself if it has ``size`` rows, else a copy with at least twice the rows."""
    if size <= array.shape[0]:
        return array
    grown = np.zeros((max(size, 2 * array.shape[0]),) + array.shape[1:], dtype=array.dtype)
    grown[: array.shape[0]] = array
    return grown


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


@dataclass(frozen=True)
class ColumnArcs:
    """The legs of every column, flat: column p's legs are ``start[p]`` up to ``start[p + 1]``
    (or the end), leg ``k`` from vertex ``tail[k]`` (0: the depot) to ``head[k]``."""

    tail: np.ndarray
    head: np.ndarray
    start: np.ndarray

    @classmethod
    def of(cls, routes: Sequence[Sequence[int]]) -> ColumnArcs:
        lengths = np.array([len(route) for route in routes], dtype=np.int64)
        start = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64)
        head = np.fromiter((t for route in routes for t in route), dtype=np.int64,
                           count=int(lengths.sum()))
        tail = np.fromiter((t for route in routes for t in (0, *route[:-1])), dtype=np.int64,
                           count=int(lengths.sum()))
        return cls(tail, head, start[: len(routes)])


@dataclass(frozen=True)
class Duals:
    """Row prices of the master, in HiGHS' signs (a route's reduced profit is its reward minus
    ``pi . a_p + mu_c + sigma . b_p``): ``pi`` by target id - 1, ``mu`` by class, ``sigma``
    by cut. Any such vector, not only an LP optimum's,
    gives a Lagrangian bound (:meth:`RouteMaster.lagrangian_bound`)."""

    pi: np.ndarray
    mu: np.ndarray
    sigma: np.ndarray

    def toward(self, other: Duals, weight: float) -> Duals:
        """``weight * self + (1 - weight) * other``."""
        return Duals(weight * self.pi + (1.0 - weight) * other.pi,
                     weight * self.mu + (1.0 - weight) * other.mu,
                     weight * self.sigma + (1.0 - weight) * other.sigma)


class Basis:
    """A saved LP basis (:meth:`RouteMaster.basis`), the starting point of later solves: the
    rows it belongs to (the master's row version) and HiGHS' statuses, padded for the columns
    added since at most once per column count."""

    def __init__(self, rows_version: int, highs_basis: highspy.HighsBasis) -> None:
        self.rows_version = rows_version
        self._saved = highs_basis
        self._padded: tuple[int, highspy.HighsBasis] | None = None

    def for_columns(self, columns: int) -> highspy.HighsBasis | None:
        """The basis with ``columns`` columns, those added since nonbasic at their lower
        bound; None when it has more columns or was not valid."""
        if self._padded is not None and self._padded[0] == columns:
            return self._padded[1]
        status = list(self._saved.col_status)
        if not self._saved.valid or len(status) > columns:
            return None
        status.extend([highspy.HighsBasisStatus.kLower] * (columns - len(status)))
        padded = highspy.HighsBasis()
        padded.col_status = status
        padded.row_status = list(self._saved.row_status)
        self._padded = (columns, padded)
        return padded


def set_time_limit(model: highspy.Highs, seconds: float | None) -> None:
    """Let the next ``model.run()`` take at most ``seconds`` (None: no limit; at least 0.01).
    HiGHS compares its time limit with the run time summed over every run of the model
    (HiGHS issue #1477): the limit is the time used so far plus this run's share."""
    model.setOptionValue("time_limit",
                         INF if seconds is None else model.getRunTime() + max(0.01, seconds))


@dataclass(frozen=True)
class LPSolution:
    """A master LP optimum: ``value``, its row ``duals``, ``z`` by column, ``artificial`` the
    artificials' sum."""

    value: float
    duals: Duals
    z: np.ndarray
    artificial: float


def cut_coefficient(route: Sequence[int], triple: Sequence[int],
                    memory: frozenset[int] | None = None) -> int:
    """A subset-row cut's coefficient for ``route``: ``floor(visits of the triple's targets /
    2)`` with full memory (``memory`` None); with a limited memory (a set of targets holding
    the triple) the count starts again after every visit outside it, so the coefficient is
    the sum of ``floor(visits / 2)`` over the route's stretches inside the memory (Pecin et
    al. 2017; never above the full one, so the cut stays valid)."""
    total = half = 0
    for target in route:
        if memory is not None and target not in memory:
            half = 0
        if target in triple:
            total += half
            half ^= 1
    return total


class RouteMaster:
    """The LP relaxation of the set-packing master; ``rewards`` by target id - 1, ``copies``
    the UAVs per class. Duplicate columns (same class, same route) are ignored."""

    def __init__(self, rewards: np.ndarray, copies: Sequence[int]) -> None:
        self.n = int(rewards.size)
        self.rewards = np.asarray(rewards, dtype=np.float64)
        self.copies = list(copies)
        self.classes = len(self.copies)
        self.penalty = -(float(np.abs(self.rewards).sum()) + 1.0)
        self.model = packing_model(self.n, self.copies)
        rows = self.n + self.classes
        self.model.addCols(rows, np.full(rows, self.penalty), np.zeros(rows),
                           np.concatenate([np.ones(self.n), np.asarray(self.copies, float)]),
                           rows, np.arange(rows, dtype=np.int32),
                           np.arange(rows, dtype=np.int32), np.ones(rows))
        self._artificials = rows
        # the target and class rows' bounds, for the Lagrangian bound
        self._row_lower = np.zeros(rows)
        self._row_upper = np.concatenate([np.ones(self.n), np.asarray(self.copies, float)])
        self.columns: list[Column] = []
        self.elementary: list[bool] = []
        self.retired: list[bool] = []  # columns switched off at every node
        self._keys: set[Column] = set()
        # visits by column and vertex id (column 0 the depot, never visited) and the legs of
        # every column, for the nodes' vectorised column filters; rows beyond the columns and
        # legs so far are spare capacity
        self._visits = np.zeros((INITIAL_COLUMNS, self.n + 1), dtype=np.bool_)
        self._tail = np.zeros(INITIAL_COLUMNS, dtype=np.int64)
        self._head = np.zeros(INITIAL_COLUMNS, dtype=np.int64)
        self._start = np.zeros(INITIAL_COLUMNS, dtype=np.int64)
        self._legs = 0
        self.triples: list[tuple[int, int, int]] = []
        self.cut_memory: list[frozenset[int]] = []  # by cut: its limited memory
        self._rows_version = 0  # grows whenever a cut row comes or goes

    def add(self, cls: int, route: Sequence[int]) -> bool:
        """Add a route of class ``cls``; False if it was already there or is empty."""
        route = tuple(int(t) for t in route)
        key = (cls, route)
        if not route or key in self._keys:
            return False
        self._keys.add(key)
        self.columns.append(key)
        visits = Counter(route)
        self.elementary.append(len(visits) == len(route))
        p, legs = len(self.columns) - 1, self._legs
        self._visits = _room(self._visits, p + 1)
        self._visits[p, list(visits)] = True
        self._start = _room(self._start, p + 1)
        self._start[p] = legs
        self._legs += len(route)
        self._tail = _room(self._tail, self._legs)
        self._head = _room(self._head, self._legs)
        self._tail[legs:self._legs] = (0, *route[:-1])
        self._head[legs:self._legs] = route
        self.retired.append(False)
        index = [t - 1 for t in visits] + [self.n + cls]
        value = [float(k) for k in visits.values()] + [1.0]
        for s, triple in enumerate(self.triples):
            coefficient = cut_coefficient(route, triple, self.cut_memory[s])
            if coefficient:
                index.append(self.n + self.classes + s)
                value.append(float(coefficient))
        reward = self.route_reward(route)
        self.model.addCol(reward, 0.0, INF, len(index), np.array(index, dtype=np.int32),
                          np.array(value))
        return True

    def route_reward(self, route: Sequence[int]) -> float:
        """The reward of ``route`` (target ids 1..n, each counted once per visit)."""
        return float(sum(self.rewards[t - 1] for t in route))

    @property
    def visits(self) -> np.ndarray:
        """Bool (columns x n + 1): column p visits the target of id i (read-only view)."""
        return _read_only(self._visits[: len(self.columns)])

    @property
    def arcs(self) -> ColumnArcs:
        """Every column's legs (read-only views)."""
        return ColumnArcs(_read_only(self._tail[: self._legs]),
                          _read_only(self._head[: self._legs]),
                          _read_only(self._start[: len(self.columns)]))

    def add_cut(self, triple: tuple[int, int, int], memory: frozenset[int]) -> None:
        """Add the subset-row cut on three targets (ids) with its limited ``memory`` (see
        :func:`cut_coefficient`) to every column, present and future."""
        coefficients = np.array([cut_coefficient(route, triple, memory)
                                 for _, route in self.columns], dtype=np.float64)
        members = np.flatnonzero(coefficients)
        self.model.addRow(-INF, 1.0, members.size,
                          (self._artificials + members).astype(np.int32),
                          coefficients[members])
        self.triples.append(triple)
        self.cut_memory.append(memory)
        self._rows_version += 1

    def remove_cuts(self, count: int) -> None:
        """Remove the ``count`` most recent cuts."""
        if count <= 0:
            return
        first = self.n + self.classes + len(self.triples) - count
        self.model.deleteRows(count, np.arange(first, first + count, dtype=np.int32))
        del self.triples[-count:]
        del self.cut_memory[-count:]
        self._rows_version += 1

    def set_rows(self, target_lower: np.ndarray, class_lower: np.ndarray,
                 class_upper: np.ndarray) -> None:
        """Row bounds of a node: target rows ``[target_lower, 1]``, class rows
        ``[class_lower, class_upper]``."""
        rows = self.n + self.classes
        lower = np.concatenate([target_lower, class_lower]).astype(np.float64)
        upper = np.concatenate([np.ones(self.n), class_upper]).astype(np.float64)
        self._row_lower, self._row_upper = lower, upper
        self.model.changeRowsBounds(rows, np.arange(rows, dtype=np.int32), lower, upper)

    def reduced_profit(self, cls: int, route: Sequence[int], duals: Duals) -> float:
        """A route's reward minus its rows' prices at ``duals``."""
        value = -float(duals.mu[cls])
        for target in route:
            value += self.rewards[target - 1] - duals.pi[target - 1]
        for s in np.flatnonzero(duals.sigma):  # (a cut priced 0 changes nothing)
            value -= cut_coefficient(route, self.triples[s], self.cut_memory[s]) * duals.sigma[s]
        return value

    def lagrangian_bound(self, duals: Duals, best_gains: np.ndarray) -> float:
        """An upper bound on the node's LP over every route, from any ``duals`` and
        ``best_gains[c]``, an upper bound on the reduced profit of every route of class ``c``
        at ``duals``: relaxing all rows but keeping each class's route count at most its
        upper bound ``u_c`` gives ``sum_r max(y_r l_r, y_r u_r) + sum_S max(0, sigma_S) +
        sum_c u_c max(0, best_gains[c])`` (a cut row's left side lies in [0, 1]). At an LP
        optimum's duals the first two terms are the LP value (strong duality)."""
        prices = np.concatenate([duals.pi, duals.mu])
        rows = np.maximum(prices * self._row_lower, prices * self._row_upper).sum()
        upper = self._row_upper[self.n:]
        return float(rows + np.maximum(duals.sigma, 0.0).sum()
                     + (upper * np.maximum(0.0, best_gains)).sum())

    def set_columns(self, enabled: np.ndarray) -> None:
        """Column upper bounds of a node: ``inf`` where ``enabled`` and not retired, 0
        elsewhere."""
        count = len(self.columns)
        upper = np.where(enabled[:count] & ~np.asarray(self.retired, dtype=np.bool_), INF, 0.0)
        self.model.changeColsBounds(count, np.arange(self._artificials,
                                                     self._artificials + count,
                                                     dtype=np.int32),
                                    np.zeros(count), upper)

    def basis(self) -> Basis:
        """The LP's current basis, for :meth:`start_from` (after later solves)."""
        return Basis(self._rows_version, self.model.getBasis())

    def start_from(self, basis: Basis) -> bool:
        """Make ``basis`` (from :meth:`basis`) the next solve's starting point, the columns
        added since nonbasic at their lower bound; False (not applied; HiGHS may have
        started to factorise it) when a cut row came or went since, or HiGHS refused it. A
        child node's first LP from its parent's optimal basis took 239 dual simplex
        iterations on average on Chao's p5.2.v, from the basis of whichever node came before
        it 370; a child LP of strong branching, capped, 58 instead of 339."""
        if basis.rows_version != self._rows_version:
            return False
        start = basis.for_columns(self.model.getNumCol())
        return start is not None and self.model.setBasis(start) == highspy.HighsStatus.kOk

    def estimate(self, time_limit: float | None, iterations: int) -> float | None:
        """The LP's value after at most ``iterations`` simplex iterations (the optimum when
        it comes sooner): an estimate, neither an upper nor a lower bound in general (the
        start need not be dual feasible), never used as a bound. None when the clock stopped
        HiGHS first or it found no value."""
        _, unlimited = self.model.getOptionValue("simplex_iteration_limit")
        self.model.setOptionValue("simplex_iteration_limit", iterations)
        try:
            set_time_limit(self.model, time_limit)
            self.model.run()
        finally:
            self.model.setOptionValue("simplex_iteration_limit", unlimited)
        if self.model.getModelStatus() not in (highspy.HighsModelStatus.kOptimal,
                                               highspy.HighsModelStatus.kIterationLimit):
            return None
        return float(self.model.getInfo().objective_function_value)

    def solve(self, time_limit: float | None = None) -> LPSolution | None:
        """Solve the LP within ``time_limit`` seconds of this call (None: no limit); None when
        the limit stopped HiGHS or it ended without an optimum even from a cold start (numerical
        trouble, seen once as status ``kUnknown`` on Chao's p5.2.v): the caller then treats
        the node as stopped, never as solved."""
        set_time_limit(self.model, time_limit)
        self.model.run()
        status = self.model.getModelStatus()
        if status not in (highspy.HighsModelStatus.kOptimal,
                          highspy.HighsModelStatus.kTimeLimit):
            self.model.clearSolver()  # drop the warm basis and try once from scratch
            self.model.run()
            status = self.model.getModelStatus()
        if status != highspy.HighsModelStatus.kOptimal:
            return None
        solution = self.model.getSolution()
        duals = np.asarray(solution.row_dual, dtype=np.float64)
        values = np.asarray(solution.col_value, dtype=np.float64)
        n, c = self.n, self.classes
        return LPSolution(float(self.model.getInfo().objective_function_value),
                          Duals(duals[:n], duals[n:n + c], duals[n + c:]),
                          values[self._artificials:], float(values[:self._artificials].sum()))
