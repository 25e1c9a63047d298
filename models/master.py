"""The set-packing master over routes, solved with HiGHS.

Rows: one per target id 1..n (``sum_p a_ip z_p <= 1``, row ``i - 1``) and one per speed class
c (``sum_{p in c} z_p <= m_c``, row ``n + c``). A column is a route of one class; its cost is
the route's reward. :class:`RouteMaster` keeps the LP warm while columns are added;
:func:`solve_packing` solves the integer version over a given list of columns.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Sequence

import highspy
import numpy as np

from etop.models.highs import quiet_highs

INF = highspy.kHighsInf
LARGE_POOL = 20_000
Column = tuple[int, tuple[int, ...]]  # (speed class, route of target ids)


def _new_model(n: int, copies: Sequence[int], *, threads: int = 1) -> highspy.Highs:
    model = quiet_highs(threads)
    model.changeObjectiveSense(highspy.ObjSense.kMaximize)
    rows = n + len(copies)
    upper = np.concatenate([np.ones(n), np.asarray(copies, dtype=np.float64)])
    model.addRows(rows, np.full(rows, -INF), upper, 0, np.zeros(rows, dtype=np.int32),
                  np.array([], dtype=np.int32), np.array([], dtype=np.float64))
    return model


def _add_column(model: highspy.Highs, n: int, cls: int, route: Sequence[int],
                reward: float) -> None:
    index = np.array([t - 1 for t in route] + [n + cls], dtype=np.int32)
    model.addCol(float(reward), 0.0, INF, index.size, index, np.ones(index.size))


class RouteMaster:
    """The LP relaxation of the set-packing master, with columns added incrementally.

    ``rewards`` by target id - 1, ``copies[c]`` = m_c. Duplicate columns (same class, same
    target set) are ignored.
    """

    def __init__(self, rewards: np.ndarray, copies: Sequence[int]) -> None:
        self.n = int(rewards.size)
        self.rewards = np.asarray(rewards, dtype=np.float64)
        self.copies = list(copies)
        self.model = _new_model(self.n, self.copies)
        self.columns: list[tuple[int, tuple[int, ...]]] = []
        self._keys: set[tuple[int, frozenset[int]]] = set()

    def add(self, cls: int, route: Sequence[int]) -> bool:
        """Add a route of class ``cls``; False if it was already there or is empty."""
        key = (cls, frozenset(route))
        if not route or key in self._keys:
            return False
        self._keys.add(key)
        route = tuple(int(t) for t in route)
        self.columns.append((cls, route))
        _add_column(self.model, self.n, cls, route, self.rewards[np.asarray(route) - 1].sum())
        return True

    def solve(self) -> tuple[float, np.ndarray, np.ndarray]:
        """Solve the LP: ``(value, pi by target id - 1, mu by class)``, duals >= 0."""
        self.model.run()
        status = self.model.getModelStatus()
        if status != highspy.HighsModelStatus.kOptimal:
            raise RuntimeError(f"HiGHS master LP ended with status {status}")
        value = float(self.model.getInfo().objective_function_value) if self.columns else 0.0
        duals = np.maximum(np.asarray(self.model.getSolution().row_dual, dtype=np.float64), 0.0)
        if duals.size < self.n + len(self.copies):  # no column yet
            duals = np.zeros(self.n + len(self.copies))
        return value, duals[: self.n], duals[self.n:]


def solve_packing(rewards: np.ndarray, copies: Sequence[int],
                  columns: Sequence[tuple[int, tuple[int, ...]]], *,
                  time_limit: float | None = None) -> tuple[bool, float, list[Column]]:
    """The set-packing MIP over ``columns`` ((class, route) pairs).

    ``time_limit`` (seconds) covers building the model too. Returns ``(proven, value, chosen
    columns)``: ``proven`` when HiGHS closed the gap (gap 0),
    ``value`` the reward of the chosen columns (0 and [] when it found none).
    """
    start = time.perf_counter()
    n = int(rewards.size)
    if not columns:
        return True, 0.0, []
    model = _new_model(n, copies)
    lengths = np.array([len(route) + 1 for _, route in columns], dtype=np.int64)
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int32)
    index = np.fromiter(itertools.chain.from_iterable(
        (*(t - 1 for t in route), n + cls) for cls, route in columns),
        dtype=np.int32, count=int(lengths.sum()))
    cost = np.array([rewards[np.asarray(route) - 1].sum() for _, route in columns])
    model.addCols(len(columns), cost, np.zeros(len(columns)), np.full(len(columns), INF),
                  index.size, starts, index, np.ones(index.size))
    model.changeColsIntegrality(len(columns), np.arange(len(columns), dtype=np.int32),
                                np.full(len(columns), highspy.HighsVarType.kInteger))
    if len(columns) > LARGE_POOL:
        # HiGHS presolve on a huge pool can run far past the time limit without checking it,
        # and so can the presolve of the sub-MIPs its RINS, RENS and root reduced-cost
        # heuristics solve (measured: 25 s past an 8 s limit on 46 000 routes of p4.3.f).
        model.setOptionValue("presolve", "off")
        for heuristic in ("rins", "rens", "root_reduced_cost"):
            model.setOptionValue(f"mip_heuristic_run_{heuristic}", False)
    model.setOptionValue("mip_rel_gap", 0.0)
    model.setOptionValue("mip_abs_gap", 1e-6)
    if time_limit is not None:
        # Building a large pool's model takes a noticeable share of the limit.
        left = float(time_limit) - (time.perf_counter() - start)
        model.setOptionValue("time_limit", max(0.01, left))
    model.run()
    status = model.getModelStatus()
    values = np.asarray(model.getSolution().col_value, dtype=np.float64)
    if values.size != len(columns):
        return status == highspy.HighsModelStatus.kOptimal, 0.0, []
    chosen = [columns[p] for p in np.flatnonzero(values > 0.5)]
    value = float(sum(rewards[np.asarray(route) - 1].sum() for _, route in chosen))
    return status == highspy.HighsModelStatus.kOptimal, value, chosen
