"""The set-packing master over routes, solved with HiGHS.

Rows: one per target id 1..n (``sum_p a_ip z_p <= 1``, row ``i - 1``) and one per speed class
c (``sum_{p in c} z_p <= m_c``, row ``n + c``). A column is a route of one class; its cost is
the route's reward. :class:`RouteMaster` keeps the LP warm while columns are added;
:func:`etop.packing.solve_packing` solves the integer version over a list of columns.
"""

from __future__ import annotations

from collections.abc import Sequence

import highspy
import numpy as np

from etop.packing import INF, packing_model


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
        self.model = packing_model(self.n, self.copies)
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
