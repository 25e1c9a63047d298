"""Branch-and-price nodes: the branching decisions, what they allow, and how to split.

A :class:`Node` keeps its decisions as arrays (copied into its children): bounds on the number
of routes of each speed class, targets that must be served, targets a class may not visit,
banned arcs and forced arcs. Every decision keeps the pricing a labelling over the same graph
(a forbidden target or arc is simply absent), and the master only changes row bounds and
switches off the columns a node forbids. The split rules, tried in this order on the node's
LP optimum (:func:`branch`):

1. the number of routes of a class (``<= floor`` / ``>= ceil``);
2. whether a target is served (``not served`` / ``served``);
3. whether a target is served by a class (``not by c`` / ``only by c``);
4. an arc's flow over all classes, depot arcs included (``banned`` / ``forced``).

Once every class's route count, every target's service and class are integral and every arc
flow is, the routes are the paths of the arc flows: the LP optimum is a plan. :func:`branch`
offers several splits of the first rule that applies (the most fractional quantities
first); the search picks one by strong branching (:meth:`.BranchAndPrice.strong_branching`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .master import Basis, Column, ColumnArcs
from .pricing import Restriction

#: A quantity is fractional when it is this far from an integer.
FRACTIONAL = 1e-6


@dataclass
class Node:
    """Decisions of one node. Vertex ids: 0 depot, 1..n targets.

    ``class_lower``/``class_upper`` route counts by class; ``served`` bool by target id - 1;
    ``forbidden`` (classes x n+1) bool by class and vertex id; ``banned`` (n+1 x n+1) bool
    arcs; ``successor`` by vertex id, -1 when no arc out of it is forced. ``bound`` is
    the parent's LP bound (valid for the node), ``depth`` its depth.
    """

    class_lower: np.ndarray
    class_upper: np.ndarray
    served: np.ndarray
    forbidden: np.ndarray
    banned: np.ndarray
    successor: np.ndarray
    bound: float
    depth: int = 0
    #: The parent's LP basis, where the node's first LP starts.
    basis: Basis | None = None

    @classmethod
    def root(cls, n: int, copies: list[int], bound: float) -> Node:
        classes = len(copies)
        return cls(np.zeros(classes), np.asarray(copies, dtype=np.float64),
                   np.zeros(n, dtype=np.bool_), np.zeros((classes, n + 1), dtype=np.bool_),
                   np.zeros((n + 1, n + 1), dtype=np.bool_), np.full(n + 1, -1), bound)

    def child(self, bound: float) -> Node:
        return Node(self.class_lower.copy(), self.class_upper.copy(), self.served.copy(),
                    self.forbidden.copy(), self.banned.copy(), self.successor.copy(), bound,
                    self.depth + 1)

    @property
    def restricts_arcs(self) -> bool:
        return bool(self.banned.any())

    def restriction(self, cls: int, reachable: np.ndarray, travel: np.ndarray) -> Restriction:
        """The pricing restriction of class ``cls`` (``reachable`` by vertex id, ``travel``
        its leg times, V x V)."""
        allowed = reachable & ~self.forbidden[cls]
        can_end = self.successor < 0
        if not self.restricts_arcs:
            return Restriction(allowed, None, can_end)
        restricted = travel.copy()
        m = self.banned.shape[0]
        restricted[:m, :m][self.banned] = np.inf
        return Restriction(allowed, restricted, can_end)

    def allows(self, columns: list[Column], visits: np.ndarray | None = None,
               arcs: ColumnArcs | None = None) -> np.ndarray:
        """Bool by column: the route obeys every decision of the node. ``visits`` (bool,
        columns x n + 1: column p visits target i) and ``arcs`` (the columns' legs) are
        :attr:`RouteMaster.visits` and :attr:`RouteMaster.arcs`; without them they are read
        from the routes."""
        if visits is None:
            visits = np.zeros((len(columns), self.forbidden.shape[1]), dtype=np.bool_)
            for p, (_, route) in enumerate(columns):
                visits[p, list(route)] = True
        ok = np.ones(len(columns), dtype=np.bool_)
        if self.forbidden.any():
            classes = np.fromiter((cls for cls, _ in columns), dtype=np.int64,
                                  count=len(columns))
            for c in range(self.forbidden.shape[0]):
                if self.forbidden[c].any():
                    mine = classes == c
                    ok[mine] = ~visits[mine][:, self.forbidden[c]].any(axis=1)
        if not self.restricts_arcs or not len(columns):
            return ok
        if arcs is None:
            arcs = ColumnArcs.of([route for _, route in columns])
        # a leg is wrong when banned or when its tail's forced successor is another vertex;
        # a route is wrong when one of its legs is, or when it ends where it must go on
        forced = self.successor[arcs.tail]
        wrong = self.banned[arcs.tail, arcs.head] | ((forced >= 0) & (forced != arcs.head))
        last = arcs.head[np.append(arcs.start[1:], arcs.head.size) - 1]
        return ok & ~np.logical_or.reduceat(wrong, arcs.start) & (self.successor[last] < 0)


def _ban_target(node: Node, target: int) -> None:
    node.forbidden[:, target] = True


def _force_arc(node: Node, i: int, j: int) -> None:
    """Arc (i, j) forced: j's only predecessor is i and, unless i is the depot, i's only
    successor is j (i may not end a route)."""
    others = np.ones(node.banned.shape[0], dtype=np.bool_)
    others[i] = False
    node.banned[others, j] = True
    if i > 0:
        node.successor[i] = j
        others = np.ones(node.banned.shape[0], dtype=np.bool_)
        others[j] = False
        others[0] = False
        node.banned[i, others] = True


def _most_fractional(values: np.ndarray, count: int) -> np.ndarray:
    """Indices of up to ``count`` fractional entries of ``values``, the most fractional
    first (ties: the lowest index)."""
    distance = np.abs(values - np.round(values))
    fractional = np.flatnonzero(distance > FRACTIONAL)
    return fractional[np.argsort(-distance[fractional], kind="mergesort")][:count]


def branch(node: Node, columns: list[Column], z: np.ndarray, n: int, classes: int,
           bound: float, candidates: int = 1) -> tuple[str, list[list[Node]]] | None:
    """The rule (``class``, ``target``, ``target_class`` or ``arc``) of the first rule that
    finds a fractional quantity in the LP optimum ``z`` (by column), and up to
    ``candidates`` of its splits, the most fractional quantities first (for strong branching
    to choose from), each a pair of children with ``bound``; None when nothing is
    fractional."""
    candidates = max(1, candidates)
    used = np.flatnonzero(z > FRACTIONAL)
    count = np.zeros(classes)
    by_class = np.zeros((classes, n + 1))
    arcs: dict[tuple[int, int], float] = {}
    for p in used:
        cls, route = columns[p]
        count[cls] += z[p]
        previous = 0
        for target in route:
            by_class[cls, target] += z[p]
            arcs[previous, target] = arcs.get((previous, target), 0.0) + z[p]
            previous = target
    splits = []
    for c in _most_fractional(count, candidates):
        low, high = node.child(bound), node.child(bound)
        low.class_upper[c] = np.floor(count[c])
        high.class_lower[c] = np.ceil(count[c])
        splits.append([low, high])
    if splits:
        return "class", splits
    served = by_class.sum(axis=0)
    for target in _most_fractional(served, candidates):
        no, yes = node.child(bound), node.child(bound)
        _ban_target(no, int(target))
        yes.served[target - 1] = True
        splits.append([no, yes])
    if splits:
        return "target", splits
    for index in _most_fractional(by_class.ravel(), candidates):
        c, target = divmod(int(index), n + 1)
        no, only = node.child(bound), node.child(bound)
        no.forbidden[c, target] = True
        only.forbidden[:, target] = True
        only.forbidden[c, target] = False
        splits.append([no, only])
    if splits:
        return "target_class", splits
    keys = list(arcs)
    for index in _most_fractional(np.array([arcs[key] for key in keys]), candidates):
        i, j = keys[index]
        banned, forced = node.child(bound), node.child(bound)
        banned.banned[i, j] = True
        _force_arc(forced, i, j)
        splits.append([banned, forced])
    if splits:
        return "arc", splits
    return None
