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

Every route ever added stays in the pool (:attr:`RouteMaster.columns`, indexed for good);
the HiGHS LP holds only the pool's active part. A dual simplex iteration prices every LP
column, so on long routes (Chao's sets 4-7: 5 000-11 000 columns of 20-50 targets) an
iteration took 0.2-0.3 ms and the LP about half of a tree's time. :meth:`RouteMaster.shrink`
drops the columns no recent LP used; :meth:`RouteMaster.enter_improving` (a scan of the pool)
and :meth:`RouteMaster.add` (a route pricing found again) bring one back when it improves an
LP again.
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
#: :meth:`RouteMaster.shrink` acts once the LP holds more route columns than this (with 1000
#: and an age of 20, Chao's set 7 trees, whose pricing is the cost, had fewer nodes: the LP's
#: missing columns come back through pricing, and strong branching sees fewer) ...
LP_COLUMNS_MAX = 5000
#: ... and drops those that were neither positive nor of zero reduced profit in any of the
#: last this many LP optima, nor entered the LP since, nor are basic now.
COLUMN_AGE = 50
#: A reduced profit at most this far from zero counts as zero (the column may enter).
USED_REDUCED_PROFIT = 1e-6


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
    rows it belongs to (the master's row version), the pool columns the LP held, and HiGHS'
    statuses (artificials first), mapped onto a later LP's columns at most once per LP
    version."""

    def __init__(self, rows_version: int, lp_columns: np.ndarray,
                 highs_basis: highspy.HighsBasis) -> None:
        self.rows_version = rows_version
        self._lp_columns = lp_columns
        self._saved = highs_basis
        self._mapped: tuple[int, highspy.HighsBasis | None] | None = None

    def for_columns(self, lp_version: int, artificials: int,
                    lp_columns: np.ndarray) -> highspy.HighsBasis | None:
        """The basis for an LP whose route columns are the pool columns ``lp_columns`` (in
        order, after ``artificials`` artificial columns): a column the saved LP did not hold
        is nonbasic at its lower bound. None when the saved basis was not valid or a column
        basic in it has left the LP (the basis would be singular)."""
        if self._mapped is not None and self._mapped[0] == lp_version:
            return self._mapped[1]
        mapped = None
        saved = list(self._saved.col_status)
        if self._saved.valid and len(saved) == artificials + self._lp_columns.size:
            lower = highspy.HighsBasisStatus.kLower
            size = int(max(self._lp_columns.max(initial=-1), lp_columns.max(initial=-1))) + 1
            position = np.full(size, -1, dtype=np.int64)
            position[self._lp_columns] = np.arange(self._lp_columns.size)
            status = saved[:artificials] + [
                lower if position[p] < 0 else saved[artificials + position[p]]
                for p in lp_columns]
            basic = highspy.HighsBasisStatus.kBasic
            if status.count(basic) == saved.count(basic):
                mapped = highspy.HighsBasis()
                mapped.col_status = status
                mapped.row_status = list(self._saved.row_status)
        self._mapped = (lp_version, mapped)
        return mapped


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
        self._index: dict[Column, int] = {}  # pool index by column
        # the LP's route columns: pool index by LP position (HiGHS column artificials +
        # position) and LP position by pool index (-1: in the pool only); the node's
        # enabled columns; the LP solve that last used each column
        self._lp_columns: list[int] = []
        self._position = np.zeros(INITIAL_COLUMNS, dtype=np.int64)
        self._enabled = np.zeros(INITIAL_COLUMNS, dtype=np.bool_)
        self._last_used = np.zeros(INITIAL_COLUMNS, dtype=np.int64)
        self._class = np.zeros(INITIAL_COLUMNS, dtype=np.int64)
        self._cut_coefficients = np.zeros((INITIAL_COLUMNS, 0), dtype=np.int64)  # by cut
        self._solves = 0
        self._lp_version = 0  # grows whenever the LP's route columns change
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
        """Add a route of class ``cls`` to the pool and the LP; True if it is new (enabled)
        or came back from the pool (see :meth:`shrink`; enabled as the node's
        :meth:`set_columns` decided), False if the LP holds it already or it is empty."""
        route = tuple(int(t) for t in route)
        key = (cls, route)
        if not route:
            return False
        p = self._index.get(key)
        if p is not None:
            if self._position[p] >= 0:
                return False
            # (the node's decision stands: a plan's route may come back at a node that
            # forbids it, and must not enter its LP enabled)
            self._enabled[p] &= not self.retired[p]
            self._enter(p)
            return True
        p = self._index[key] = len(self.columns)
        self.columns.append(key)
        self.elementary.append(len(set(route)) == len(route))
        legs = self._legs
        self._visits = _room(self._visits, p + 1)
        self._visits[p, list(route)] = True
        self._start = _room(self._start, p + 1)
        self._start[p] = legs
        self._legs += len(route)
        self._tail = _room(self._tail, self._legs)
        self._head = _room(self._head, self._legs)
        self._tail[legs:self._legs] = (0, *route[:-1])
        self._head[legs:self._legs] = route
        self.retired.append(False)
        self._position = _room(self._position, p + 1)
        self._enabled = _room(self._enabled, p + 1)
        self._last_used = _room(self._last_used, p + 1)
        self._class = _room(self._class, p + 1)
        self._class[p] = cls
        self._cut_coefficients = _room(self._cut_coefficients, p + 1)
        for s, triple in enumerate(self.triples):
            self._cut_coefficients[p, s] = cut_coefficient(route, triple, self.cut_memory[s])
        self._enabled[p] = True
        self._enter(p)
        return True

    def _enter(self, p: int) -> None:
        """Put pool column ``p`` into the LP (upper bound as :attr:`_enabled` says), new to
        its recent use."""
        cls, route = self.columns[p]
        visits = Counter(route)
        index = [t - 1 for t in visits] + [self.n + cls]
        value = [float(k) for k in visits.values()] + [1.0]
        cuts = np.flatnonzero(self._cut_coefficients[p])
        index.extend(self.n + self.classes + cuts)
        value.extend(self._cut_coefficients[p, cuts].astype(np.float64))
        self.model.addCol(self.route_reward(route), 0.0, INF if self._enabled[p] else 0.0,
                          len(index), np.array(index, dtype=np.int32), np.array(value))
        self._position[p] = len(self._lp_columns)
        self._lp_columns.append(p)
        self._last_used[p] = self._solves
        self._lp_version += 1

    @property
    def lp_size(self) -> int:
        """Route columns in the LP now (the pool may hold more)."""
        return len(self._lp_columns)

    def shrink(self) -> int:
        """Once the LP holds more than :data:`LP_COLUMNS_MAX` route columns, take out of it
        (not out of the pool) those that are nonbasic now and were neither positive nor of
        zero reduced profit in the last :data:`COLUMN_AGE` LP optima. HiGHS keeps its basis
        (only nonbasic columns go), so the next solve starts where the last one ended; a
        saved :class:`Basis` whose basic columns all stayed still applies. Returns how many
        columns left the LP."""
        if len(self._lp_columns) <= LP_COLUMNS_MAX:
            return 0
        lp_columns = np.asarray(self._lp_columns, dtype=np.int64)
        status = self.model.getBasis().col_status[self._artificials:]
        basic = np.fromiter((s == highspy.HighsBasisStatus.kBasic for s in status),
                            dtype=np.bool_, count=lp_columns.size)
        leave = ~basic & (self._last_used[lp_columns] < self._solves - COLUMN_AGE)
        if not leave.any():
            return 0
        self.model.deleteCols(int(leave.sum()),
                              (self._artificials + np.flatnonzero(leave)).astype(np.int32))
        self._position[lp_columns[leave]] = -1
        self._lp_columns = lp_columns[~leave].tolist()
        self._position[lp_columns[~leave]] = np.arange(len(self._lp_columns))
        self._lp_version += 1
        return int(leave.sum())

    def enter_improving(self, duals: Duals, limit: int, eps: float) -> int:
        """Bring back into the LP the pool columns, enabled at the node and of a class it
        allows routes, whose reduced profit at ``duals`` exceeds ``eps``: the ``limit`` best
        of them. Returns how many came back."""
        count = len(self.columns)
        # (a class whose row the node fixes at 0 routes takes none, whatever its price)
        open_class = self._row_upper[self.n + self._class[:count]] >= 0.5
        outside = (self._position[:count] < 0) & self._enabled[:count] & open_class
        if not outside.any():
            return 0
        value = np.concatenate([[0.0], self.rewards - duals.pi])
        legs = value[self._head[: self._legs]]
        # (reduceat over the pool's legs: every route has one at least)
        reduced = np.add.reduceat(legs, self._start[:count]) - duals.mu[self._class[:count]]
        if self.triples:
            reduced -= self._cut_coefficients[:count] @ duals.sigma
        candidates = np.flatnonzero(outside & (reduced > eps))
        best = candidates[np.argsort(-reduced[candidates], kind="stable")[:limit]]
        for p in best:
            self._enter(int(p))
        return int(best.size)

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
        pool = np.array([cut_coefficient(route, triple, memory) for _, route in self.columns],
                        dtype=np.int64)
        spare = self._cut_coefficients.shape[0] - pool.size
        self._cut_coefficients = np.column_stack(
            [self._cut_coefficients[:, :len(self.triples)],
             np.concatenate([pool, np.zeros(spare, dtype=np.int64)])])
        coefficients = pool[self._lp_columns].astype(np.float64)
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
        self._cut_coefficients = self._cut_coefficients[:, :len(self.triples)].copy()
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
        """Column upper bounds of a node (``enabled`` by pool column): ``inf`` where
        ``enabled`` and not retired, 0 elsewhere (a pool column that comes back gets its
        bound too)."""
        count = len(self.columns)
        self._enabled[:count] = enabled[:count] & ~np.asarray(self.retired, dtype=np.bool_)
        size = len(self._lp_columns)
        upper = np.where(self._enabled[self._lp_columns], INF, 0.0)
        self.model.changeColsBounds(size, np.arange(self._artificials,
                                                    self._artificials + size,
                                                    dtype=np.int32),
                                    np.zeros(size), upper)

    def basis(self) -> Basis:
        """The LP's current basis, for :meth:`start_from` (after later solves)."""
        return Basis(self._rows_version, np.asarray(self._lp_columns, dtype=np.int64),
                     self.model.getBasis())

    def start_from(self, basis: Basis) -> bool:
        """Make ``basis`` (from :meth:`basis`) the next solve's starting point, the columns
        that entered the LP since nonbasic at their lower bound; False (not applied; HiGHS
        may have started to factorise it) when a cut row came or went since, a column basic
        in it has left the LP (:meth:`shrink`), or HiGHS refused it. A
        child node's first LP from its parent's optimal basis took 239 dual simplex
        iterations on average on Chao's p5.2.v, from the basis of whichever node came before
        it 370; a child LP of strong branching, capped, 58 instead of 339."""
        if basis.rows_version != self._rows_version:
            return False
        start = basis.for_columns(self._lp_version, self._artificials,
                                  np.asarray(self._lp_columns, dtype=np.int64))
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
        lp_columns = np.asarray(self._lp_columns, dtype=np.int64)
        z = np.zeros(len(self.columns))
        z[lp_columns] = values[self._artificials:]
        self._solves += 1
        reduced = np.asarray(solution.col_dual, dtype=np.float64)[self._artificials:]
        used = (z[lp_columns] > 0.0) | (np.abs(reduced) <= USED_REDUCED_PROFIT)
        self._last_used[lp_columns[used]] = self._solves
        return LPSolution(float(self.model.getInfo().objective_function_value),
                          Duals(duals[:n], duals[n:n + c], duals[n + c:]),
                          z, float(values[:self._artificials].sum()))
