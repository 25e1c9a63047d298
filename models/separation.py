"""Separation of generalised subtour elimination constraints (GSECs) for the flow MIP.

A GSEC for a vehicle group ``g``, a target set ``S`` (depot 0 not in S) and ``b in S`` reads
``sum_{i in S, j not in S} x[g, i, j] >= y[g, b]``: a served target must be linked to the
depot. Routes are open, so the arcs ``(i, 0)`` back to the depot count as leaving S.

* :func:`fractional_violations` finds violated GSECs at a fractional point by max-flow/min-cut
  from each served target ``b`` to the depot (``scipy.sparse.csgraph.maximum_flow``, which needs
  integer capacities: arc values are scaled by :data:`CAPACITY_SCALE` and rounded down, and every
  cut found is re-checked in floating point).
* :func:`subtours` lists the cycles of an integer solution that the depot cannot reach.

Vertex ids are those of the instance (0 depot, 1..n targets).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy.sparse import csr_array
from scipy.sparse.csgraph import maximum_flow

#: Arc values are multiplied by this and floored to integers for scipy's max-flow.
CAPACITY_SCALE = 10**6


def _reachable_in_residual(residual: np.ndarray, source: int) -> np.ndarray:
    seen = np.zeros(residual.shape[0], dtype=bool)
    seen[source] = True
    stack = [source]
    while stack:
        node = stack.pop()
        for nxt in np.flatnonzero((residual[node] > 0) & ~seen):
            seen[nxt] = True
            stack.append(int(nxt))
    return seen


def fractional_violations(num_vertices: int, arc_values: Mapping[tuple[int, int], float],
                          served: Mapping[int, float], tol: float
                          ) -> list[tuple[frozenset[int], int, float]]:
    """Violated GSECs of one vehicle group at a fractional point.

    ``arc_values[(i, j)]`` is the value of arc i -> j (vertex ids, 0 the depot), ``served[b]``
    the value of ``y[b]``. Returns ``(S, b, violation)`` triples with ``violation =
    y[b] - x(delta+(S)) > tol``, one per distinct set S (b is the target of S with the largest
    ``y``), most violated first.
    """
    capacity = np.zeros((num_vertices, num_vertices), dtype=np.int64)
    for (i, j), value in arc_values.items():
        if value > 0:
            capacity[i, j] += int(value * CAPACITY_SCALE)
    graph = csr_array(capacity.astype(np.int32))
    found: dict[frozenset[int], tuple[int, float]] = {}
    covered: set[int] = set()
    for b, y_value in sorted(served.items(), key=lambda item: -item[1]):
        if y_value <= tol or b in covered:
            continue
        result = maximum_flow(graph, b, 0)
        if result.flow_value >= (y_value - tol) * CAPACITY_SCALE:
            continue
        residual = capacity - result.flow.toarray()
        side = _reachable_in_residual(residual, b)
        members = frozenset(int(v) for v in np.flatnonzero(side))
        cut = sum(value for (i, j), value in arc_values.items()
                  if i in members and j not in members)
        best = max(members, key=lambda v: served.get(v, 0.0))
        violation = served.get(best, 0.0) - cut
        if violation > tol:
            found[members] = (best, violation)
            covered |= members
    triples = [(members, b, violation) for members, (b, violation) in found.items()]
    return sorted(triples, key=lambda t: -t[2])


def subtours(successor: Mapping[int, int]) -> tuple[list[list[int]], list[list[int]]]:
    """Split an integer solution into depot paths and cycles.

    ``successor`` maps each vertex with an outgoing arc to its next vertex; several paths may
    leave the depot, so the depot's arcs are given as ``successor`` entries of the form
    ``(-1 - p) -> first target`` for path p (any negative key). Returns ``(paths, cycles)``:
    paths as target lists in flight order, cycles as the target sets the depot cannot reach.
    """
    paths = []
    on_path: set[int] = set()
    for start in sorted((key for key in successor if key < 0), reverse=True):
        path, node = [], successor[start]
        while node != 0 and node not in on_path:
            path.append(node)
            on_path.add(node)
            node = successor.get(node, 0)
        paths.append(path)
    cycles = []
    seen = set(on_path)
    for node in sorted(key for key in successor if key > 0):
        if node in seen:
            continue
        cycle = []
        while node > 0 and node not in seen:
            seen.add(node)
            cycle.append(node)
            node = successor.get(node, 0)
        if cycle:
            cycles.append(cycle)
    return paths, cycles
