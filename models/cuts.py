"""Separation of subset-row cuts on three targets (Jepsen et al. 2008).

For targets ``S = {i, j, k}`` no plan has two routes that each visit two of them, so
``sum_p floor(|p & S| / 2) z_p <= 1``. Over the fractional routes of an LP optimum the left
side is ``w_ij + w_ik + w_jk - 2 w_ijk`` with ``w`` the weight of the routes visiting a pair
or all three (a route visiting all three is in three pairs, its coefficient is 1).

Each cut gets a limited memory (Pecin et al. 2017): the triple and, in each violating route,
the targets between the two closest of its visits to the triple. Those routes keep their
coefficient, so the cut stays as violated, while labels elsewhere forget its state: the
pricing's dominance is far less weakened than with a full memory.
"""

from __future__ import annotations

import itertools

import numpy as np

from .master import Column

#: A cut is added when its left side exceeds 1 by more than this.
MIN_VIOLATION = 0.05


def violated_cuts(columns: list[Column], z: np.ndarray, *, limit: int,
                  known: set[tuple[int, int, int]]
                  ) -> list[tuple[tuple[int, int, int], frozenset[int]]]:
    """At most ``limit`` ``(triple, memory)`` cuts (target ids, the triple sorted) that the LP
    optimum ``z`` (by column) violates by more than :data:`MIN_VIOLATION`, most violated
    first; ``known`` triples are skipped."""
    fractional = [p for p in np.flatnonzero((z > 1e-6) & (z < 1 - 1e-6))]
    if not fractional:
        return []
    targets = sorted({t for p in fractional for t in columns[p][1]})
    position = {t: a for a, t in enumerate(targets)}
    visits = np.zeros((len(fractional), len(targets)))  # by fractional route and target
    for row, p in enumerate(fractional):
        for t in columns[p][1]:
            visits[row, position[t]] += 1.0
    weights = z[fractional]
    served = (visits > 0).astype(np.float64)
    pairs = served.T @ (served * weights[:, None])
    found: list[tuple[float, tuple[int, int, int]]] = []
    for a, b in itertools.combinations(range(len(targets)), 2):
        if pairs[a, b] <= MIN_VIOLATION:
            continue
        third = np.arange(b + 1, len(targets))
        third = third[pairs[a, b] + pairs[a, third] + pairs[b, third] > 1 + MIN_VIOLATION]
        if not third.size:
            continue
        # the left sides of the cuts on (a, b, c) for every candidate c, by full memory
        lhs = weights @ np.floor((visits[:, [a]] + visits[:, [b]] + visits[:, third]) / 2)
        for c, value in zip(third, lhs, strict=True):
            triple = (targets[a], targets[b], targets[int(c)])
            if value > 1 + MIN_VIOLATION and triple not in known:
                found.append((float(value), triple))
    found.sort(key=lambda item: (-round(item[0], 9), item[1]))  # ties: by triple
    return [(triple, _memory(triple, [columns[p][1] for p in fractional]))
            for _, triple in found[:limit]]


def _memory(triple: tuple[int, int, int], routes: list[tuple[int, ...]]) -> frozenset[int]:
    """The triple and, for every route visiting it two or three times (coefficient 1), the
    targets between the two consecutive visits closest to each other; for a route visiting
    it more often (an ng-cycle), between its first and last visit."""
    memory = set(triple)
    for route in routes:
        visits = [pos for pos, target in enumerate(route) if target in triple]
        if len(visits) > 3:
            memory.update(route[visits[0]:visits[-1] + 1])
        elif len(visits) >= 2:
            first, last = min(zip(visits, visits[1:], strict=False),
                              key=lambda pair: pair[1] - pair[0])
            memory.update(route[first:last + 1])
    return frozenset(memory)
