"""Pricing and reduced-cost enumeration for one speed class, over the compiled labelling.

A :class:`ClassPricer` holds what does not change during a solve (the class's leg times,
service times, reachable targets, end legs, ng-neighbourhoods); :class:`Restriction` is what a
branch-and-price node changes (targets the class may not visit, forbidden arcs, targets a
route may not end at). Route values are ``sum_i values[i]`` over the visits, minus the
class's dual ``offset`` and the duals of the subset-row cuts it pays (see
:mod:`etop.models.labelling`).
"""

from __future__ import annotations

import functools
import os
import queue
import threading
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass

import numpy as np

from .labelling import (
    BOUNDS,
    COMPLETE,
    ENUMERATE,
    HEURISTIC,
    NO_TABLE,
    PRICE,
    arc_upper_bounds,
    bitset_words,
    completion_table,
    join_labels,
    label_routes,
    trace_pairs,
)

#: Targets in each target's initial ng-neighbourhood (besides itself), nearest by leg time.
#: Small on purpose: memory weakens dominance, and on long routes (Chao set 4) column
#: generation with 8 did not converge in 20 s where 3 converges in 5-7 s; the cycles the LP
#: actually uses grow the neighbourhoods where needed.
NG_SIZE = 3
#: No neighbourhood grows beyond this many targets when cycles are forbidden on demand.
NG_MAX = 24
#: Enumeration first turns this many orders per route set it may list into routes (one set
#: comes in several orders: from either half, or joined at different vertices).
ORDERS_PER_SET = 4
#: Completion-table keys are lowered by this share of the time limit: rounding never prunes.
TABLE_SLACK = 1e-9
#: Exact pricing grows routes from both ends to half the time limit and joins the halves.
BIDIRECTIONAL = True


class _SecondThread:
    """A daemon thread that runs the functions given to :meth:`submit`, one at a time: the
    second labelling of each pair :func:`_halves` runs. A daemon, so that a process stopped
    mid-solve (a Ctrl-C) does not wait for the labelling it is growing, as it would for a
    ``ThreadPoolExecutor``'s thread."""

    def __init__(self) -> None:
        self.jobs: queue.SimpleQueue = queue.SimpleQueue()
        threading.Thread(target=self._serve, name="etop-labelling", daemon=True).start()

    def submit(self, function: Callable[[], tuple]) -> Future:
        later: Future = Future()
        self.jobs.put((function, later))
        return later

    def _serve(self) -> None:
        while True:
            function, later = self.jobs.get()
            try:
                later.set_result(function())
            except BaseException as error:  # (the caller's result() raises it)
                later.set_exception(error)


@functools.cache
def _second_thread() -> _SecondThread:
    return _SecondThread()


# A forked child has no copy of the parent's thread: it makes its own on first use.
os.register_at_fork(after_in_child=_second_thread.cache_clear)


def _halves(first: Callable[[], tuple], second: Callable[[], tuple],
            parallel: bool) -> tuple[tuple, tuple | None]:
    """The results of two labellings that do not read each other's (the two halves of a
    bidirectional one, or its two completion tables), ``second``'s None unless ``first``'s
    is complete (a status first). With ``parallel`` the second grows in a second thread
    meanwhile (the compiled kernel releases the GIL): the same answer either way."""
    if not parallel:
        ahead = first()
        return ahead, (second() if ahead[0] == COMPLETE else None)
    later = _second_thread().submit(second)
    ahead = first()
    behind = later.result()
    return ahead, (behind if ahead[0] == COMPLETE else None)


@dataclass(frozen=True)
class Restriction:
    """One class's share of a node's branching decisions.

    ``allowed`` bool by vertex id (targets the class may visit), ``travel`` the class's leg
    times with forbidden arcs at ``inf`` (None: unchanged), ``can_end`` bool by vertex id.
    """

    allowed: np.ndarray
    travel: np.ndarray | None
    can_end: np.ndarray


@dataclass(frozen=True)
class Cuts:
    """Subset-row cuts in the layout the labelling reads: the cuts of target ``j`` are
    ``index[ptr[j]:ptr[j + 1]]``; ``dual`` by cut (>= 0); ``keep`` (vertex x words of a bitset
    over cuts) the cuts whose memory holds the vertex: a label entering a vertex forgets the
    state of every other cut; ``savable`` (by vertex) the duals of the cuts whose memory
    lacks the vertex: the most a route saves by entering it."""

    ptr: np.ndarray
    index: np.ndarray
    dual: np.ndarray
    keep: np.ndarray
    savable: np.ndarray

    @classmethod
    def build(cls, n: int, triples: list[tuple[int, int, int]], dual: np.ndarray,
              memories: list[frozenset[int]] | None = None) -> Cuts:
        """Cuts on ``triples`` (target ids) with their ``dual`` values and limited
        ``memories`` (None: full memory, every target)."""
        members: list[list[int]] = [[] for _ in range(n + 2)]
        for s, triple in enumerate(triples):
            for target in triple:
                members[target].append(s)
        ptr = np.zeros(n + 3, dtype=np.int64)
        ptr[1:] = np.cumsum([len(m) for m in members])
        index = np.array([s for m in members for s in m], dtype=np.int64)
        keep = np.zeros((n + 1, len(triples) // 64 + 1), dtype=np.uint64)
        dual = np.ascontiguousarray(dual, dtype=np.float64)
        savable = np.zeros(n + 1)
        for s in range(len(triples)):
            bit = np.uint64(1) << np.uint64(s & 63)
            holders = range(1, n + 1) if memories is None else memories[s]
            for target in holders:
                keep[target, s >> 6] |= bit
            savable[1:] += np.where(keep[1:, s >> 6] & bit, 0.0, dual[s])
        return cls(ptr, index, dual, keep, savable)


@dataclass(frozen=True)
class Labelling:
    """What one pricing or enumeration call found: ``status`` (a labelling status code),
    ``best`` the largest route profit seen, and the output routes as pairs of a forward and a
    backward label (``pairs_backward`` all 0 for a one-way labelling) with their ``profit``
    (the sum of the values over the visits, less the cut duals, before the class's offset).
    ``forward`` and ``backward`` are the label arrays :func:`label_routes` returns."""

    status: int
    best: float
    pairs_forward: np.ndarray
    pairs_backward: np.ndarray
    profit: np.ndarray
    forward: tuple
    backward: tuple

    def routes(self, which: np.ndarray) -> list[tuple[int, ...]]:
        """The routes of the outputs ``which`` (indices), target ids in visiting order."""
        offsets, flat = trace_pairs(self.pairs_forward[which], self.pairs_backward[which],
                                    self.forward[0], self.forward[1], self.backward[0],
                                    self.backward[1])
        return [tuple(int(v) for v in flat[offsets[r]:offsets[r + 1]])
                for r in range(offsets.size - 1)]


def set_bits(bits: np.ndarray, targets) -> None:
    """Set the bits of ``targets`` (ids 1..n) in the bitset ``bits``."""
    for target in targets:
        b = int(target) - 1
        bits[b >> 6] |= np.uint64(1) << np.uint64(b & 63)


def full_neighbourhoods(n: int, size: int) -> np.ndarray:
    """``size`` x words bitsets with every target set: elementary routes."""
    words = np.zeros(bitset_words(n), dtype=np.uint64)
    words[: n // 64] = np.iinfo(np.uint64).max
    if n % 64:
        words[n // 64] = (np.uint64(1) << np.uint64(n % 64)) - np.uint64(1)
    return np.tile(words, (size, 1))


class ClassPricer:
    """Pricing and enumeration for one speed class of an instance.

    ``travel`` is the class's (V x V) leg-time matrix, ``service`` by vertex id, ``reachable``
    the bool mask (by vertex id) of the targets one UAV of the class can serve alone, ``limit``
    :attr:`etop.Instance.build_limit`, ``end_leg`` the last leg to the end point by vertex
    (zeros without one). The ng-neighbourhood of target j starts as j and its
    :data:`NG_SIZE` nearest targets by leg time (:meth:`forbid_cycle` grows it).

    ``travel`` is the pricing's graph: :meth:`fix_arcs` sets the arcs it removes to ``inf``
    (for the rest of the solve); ``travel_full`` keeps every arc, for the completion bounds
    (a target a removed arc no longer reaches directly may still be reached through others).
    ``threads`` 2 grows the two halves of a bidirectional labelling at once (the same
    answers as 1, sooner on two free cores).
    """

    def __init__(self, travel: np.ndarray, service: np.ndarray, reachable: np.ndarray,
                 limit: float, end_leg: np.ndarray, threads: int = 1) -> None:
        # Own writable copies: the instance's arrays are read-only, and numba compiles the
        # labelling once per combination of read-only and writable arguments (the
        # backward pass and arc-restricted nodes pass copies), each taking seconds.
        self.travel_full = np.array(travel, dtype=np.float64, order="C")
        self.travel = self.travel_full.copy()
        self.service = np.array(service, dtype=np.float64, order="C")
        self.reachable = np.array(reachable, dtype=np.bool_, order="C")
        self.limit = float(limit)
        self.end_leg = np.array(end_leg, dtype=np.float64, order="C")
        self.n = self.reachable.size - 1
        # the reversed graph of the backward labelling: its root's legs are the last legs
        self.travel_reversed_full = self._reversed(self.travel_full)
        self.travel_reversed = self.travel_reversed_full.copy()
        # where a target's value alone decides whether pricing may skip it (see _label)
        self.shortcut_safe = np.ones(self.n + 1, dtype=np.bool_)
        self.bidirectional = BIDIRECTIONAL
        self.parallel = threads > 1
        n = self.n
        self.ng = np.zeros((self.travel.shape[0], bitset_words(n)), dtype=np.uint64)
        self.ng_size = np.zeros(self.travel.shape[0], dtype=np.int64)
        legs = self.travel[1:n + 1, 1:n + 1] + self.travel[1:n + 1, 1:n + 1].T
        np.fill_diagonal(legs, np.inf)
        size = min(NG_SIZE, n - 1)
        nearest = (np.argpartition(legs, size - 1, axis=1)[:, :size] + 1 if size > 0
                   else np.zeros((n, 0), dtype=np.int64))
        for j in range(1, n + 1):
            set_bits(self.ng[j], [j, *nearest[j - 1]])
            self.ng_size[j] = size + 1
        self.elementary = full_neighbourhoods(n, self.travel.shape[0])
        # Memory of the last target only: the cheapest relaxation, for a quick valid bound.
        self.singletons = np.zeros_like(self.ng)
        for j in range(1, n + 1):
            set_bits(self.singletons[j], [j])
        self.no_cuts = Cuts.build(n, [], np.zeros(0))

    def _reversed(self, travel: np.ndarray) -> np.ndarray:
        """The reversed graph of ``travel`` for the backward labelling: its root's legs are
        the last legs (to the end point, or 0), its "last legs" the legs from the depot."""
        reverse = travel.T.copy()
        reverse[0] = self.end_leg
        reverse[0, 0] = np.inf
        return reverse

    @property
    def fixed_arcs(self) -> int:
        """Arcs :meth:`fix_arcs` removed so far."""
        return int((np.isfinite(self.travel_full) & ~np.isfinite(self.travel)).sum())

    def unrestricted(self) -> Restriction:
        return Restriction(self.reachable, None, np.ones(self.n + 1, dtype=np.bool_))

    def forbid_cycle(self, route: tuple[int, ...]) -> bool:
        """Grow the neighbourhoods so that the cycles of ``route`` (a target visited twice) are
        no longer ng-feasible; False when nothing could be added (at :data:`NG_MAX`)."""
        grown = False
        last_seen: dict[int, int] = {}
        for pos, target in enumerate(route):
            if target in last_seen:
                b = target - 1
                bit = np.uint64(1) << np.uint64(b & 63)
                for other in route[last_seen[target] + 1:pos]:
                    if not self.ng[other, b >> 6] & bit and self.ng_size[other] < NG_MAX:
                        self.ng[other, b >> 6] |= bit
                        self.ng_size[other] += 1
                        grown = True
            last_seen[target] = pos
        return grown

    def is_ng_route(self, route: tuple[int, ...]) -> bool:
        """True when the current neighbourhoods allow ``route`` (no revisit of a target in
        the memory)."""
        memory: set[int] = set()
        for target in route:
            if target in memory:
                return False
            memory = {t for t in memory if self.ng[target, (t - 1) >> 6]
                      & (np.uint64(1) << np.uint64((t - 1) & 63))} | {target}
        return True

    def fix_arcs(self, values: np.ndarray, offset: float, threshold: float, *,
                 max_labels: int, deadline: float = np.inf) -> int | None:
        """Reduced-cost arc fixing: remove from the pricing's graph, for the rest of the solve,
        every arc (from the depot or a target, to a target) that no route of ``value >=
        threshold`` uses (values as :meth:`enumerate` counts them, cut duals left out: they
        only lower a route's value). Each route's value is bounded by
        :func:`.labelling.arc_upper_bounds` over the completion tables of both directions.
        Returns the number of arcs removed; None when a label limit or ``deadline`` stopped
        it (nothing changes then)."""
        values = np.ascontiguousarray(values, dtype=np.float64)
        base = float(offset + threshold)
        suffixes, prefixes = self._completion_tables(
            values, base, self.unrestricted(), self.travel, self.travel_reversed, max_labels,
            deadline)
        if not suffixes[0].size or not prefixes[0].size:
            return None
        complete, bound = arc_upper_bounds(self.travel, self.service, values, self.limit,
                                           float(deadline), *prefixes, *suffixes)
        if not complete:
            return None
        useless = (bound < base) & np.isfinite(self.travel)
        useless[:, 0] = False  # (no arc enters the depot)
        np.fill_diagonal(useless, False)
        removed = int(useless.sum())
        if removed:
            self.travel[useless] = np.inf
            self.travel_reversed = self._reversed(self.travel)
            self._find_shortcut_safe()
        return removed

    def _find_shortcut_safe(self) -> None:
        """Targets ``j`` whose every shortcut is an arc: for each arc ``(i, j)`` and ``(j, k)``
        (``i != k``), ``(i, k)`` is one too, so that an elementary route without ``j`` uses
        only arcs of the graph."""
        n = self.n
        present = np.isfinite(self.travel[: n + 1, : n + 1])
        for j in range(1, n + 1):
            before = np.flatnonzero(present[:, j])
            after = np.flatnonzero(present[j, 1:]) + 1
            legs = present[np.ix_(before, after)] | (before[:, None] == after[None, :])
            self.shortcut_safe[j] = bool(legs.all())

    def allows_route(self, route: tuple[int, ...]) -> bool:
        """True when every leg of ``route`` is an arc of the pricing's graph."""
        stops = np.array((0, *route))
        return bool(np.isfinite(self.travel[stops[:-1], stops[1:]]).all())

    def _reverse_graph(self, restriction: Restriction, travel: np.ndarray) -> np.ndarray:
        """:meth:`_reversed` of the node's graph ``travel``, without the last legs of the
        vertices a route may not end at."""
        if restriction.travel is None and restriction.can_end.all():
            return self.travel_reversed  # the node changes no arc: the solve's own copy
        reverse = self._reversed(travel)
        reverse[0] = np.where(restriction.can_end, reverse[0], np.inf)
        return reverse

    def _completion_tables(self, values, base, restriction, travel, reverse, max_labels,
                           deadline):
        """Completion tables for an enumeration with threshold ``base`` on the node's graph
        ``travel`` and its reversal ``reverse``: ``(of the suffixes, of the prefixes)``, each
        from a whole-length ng-route labelling without cuts (cut duals only lower a route's
        value, a longer memory only forbids more; so each bounds the elementary routes'
        halves with their cuts); ``NO_TABLE`` for one a limit stopped (the prefixes' too when
        it stopped the suffixes'), and for the prefixes of a one-way enumeration."""
        cuts = self.no_cuts

        def table(graph, graph_full, can_end, end_leg):
            return lambda: label_routes(
                graph, graph_full, self.service, values, restriction.allowed, can_end,
                end_leg, self.limit, self.ng, cuts.ptr, cuts.index, cuts.dual, cuts.keep, 0,
                base, BOUNDS, int(max_labels), float(deadline), np.inf, *NO_TABLE)

        suffixes = table(reverse, self.travel_reversed_full, np.isfinite(travel[0]),
                         self.travel_full[0])
        if self.bidirectional:  # (one-way enumeration has no backward half to bound)
            prefixes = table(travel, self.travel_full, restriction.can_end, self.end_leg)
            labelled = _halves(suffixes, prefixes, self.parallel)
        else:
            labelled = (suffixes(), None)
        return tuple(completion_table(side[4], self.service, values, TABLE_SLACK * self.limit)
                     if side is not None and side[0] == COMPLETE else NO_TABLE
                     for side in labelled)

    def _label(self, values, offset, threshold, restriction, cuts, mode, max_labels,
               deadline, neighbourhoods, max_joins) -> Labelling:
        """One labelling call; ``max_joins`` caps the joined routes: pricing keeps the most
        profitable ones, enumeration stops incomplete beyond it."""
        travel = self.travel if restriction.travel is None else restriction.travel
        allowed = restriction.allowed
        if mode == HEURISTIC or (mode != ENUMERATE and restriction.travel is None):
            # With triangle-inequality times a target never improves a route when its value
            # plus the cut duals entering it may save (one per cut whose memory lacks it) is
            # at most 0: the route without it is as good. Not at nodes that restrict arcs (a
            # forced arc may need one), and not where a fixed arc forbids that shortcut.
            useless = values + cuts.savable <= 0.0
            if mode != HEURISTIC:
                useless &= self.shortcut_safe
            allowed = allowed & ~useless
        base = float(offset + threshold)
        bidirectional = mode != HEURISTIC and self.bidirectional
        half = 0.5 * self.limit if bidirectional else np.inf
        reverse = (self._reverse_graph(restriction, travel)
                   if bidirectional or mode == ENUMERATE else None)
        suffixes, prefixes = NO_TABLE, NO_TABLE
        if mode == ENUMERATE:
            suffixes, prefixes = self._completion_tables(values, base, restriction, travel,
                                                         reverse, max_labels, deadline)

        def grow(graph, graph_full, can_end, end_leg, extend_limit, table):
            return lambda: label_routes(
                graph, graph_full, self.service, values, allowed, can_end, end_leg,
                self.limit, neighbourhoods, cuts.ptr, cuts.index, cuts.dual, cuts.keep,
                cuts.dual.size, base, mode, int(max_labels), float(deadline), extend_limit,
                *table)

        forward_half = grow(travel, self.travel_full, restriction.can_end, self.end_leg, half,
                            suffixes)
        if bidirectional:
            # The second half: suffixes grown from the end on the reversed graph.
            backward_half = grow(reverse, self.travel_reversed_full, np.isfinite(travel[0]),
                                 self.travel_full[0], self.limit - half, prefixes)
            (status, best, risen, out, forward), behind = _halves(forward_half, backward_half,
                                                                 self.parallel)
        else:
            (status, best, risen, out, forward), behind = forward_half(), None
        none = np.zeros(out.size, dtype=np.int64)
        result = Labelling(status, best, out, none, forward[3][out], forward, forward)
        if behind is None:
            return result
        status, best_b, risen_b, out_b, backward = behind
        if status != COMPLETE:
            return Labelling(status, max(best, best_b), out, none, result.profit, forward,
                             backward)
        status, best_j, pairs_f, pairs_b, joined = join_labels(
            travel, self.limit, half, forward, backward, cuts.dual, max(risen, risen_b),
            base, mode != ENUMERATE, int(max_joins), float(deadline))
        zeros_b = np.zeros(out_b.size, dtype=np.int64)
        return Labelling(status, max(best, best_b, best_j),
                         np.concatenate([out, zeros_b, pairs_f]),
                         np.concatenate([none, out_b, pairs_b]),
                         np.concatenate([result.profit, backward[3][out_b], joined]),
                         forward, backward)

    def price(self, values: np.ndarray, offset: float, *, eps: float,
              restriction: Restriction | None = None, cuts: Cuts | None = None,
              heuristic: bool = False, relaxed: bool = False, max_labels: int,
              max_columns: int,
              deadline: float = np.inf) -> tuple[bool, float, list[tuple[int, ...]]]:
        """ng-routes whose value exceeds ``eps``, best first (at most ``max_columns``).

        Returns ``(exact, best, routes)``: when ``exact`` (not heuristic, no label limit, not
        stopped at ``deadline``) ``best`` is an upper bound on every elementary route's value
        (at least ``eps``). ``relaxed`` prices walks that only may
        not repeat a target at once (a memory of one target): fast, and its ``best`` is still
        such a bound; its routes may have cycles the current neighbourhoods forbid, so they
        are not returned.
        """
        restriction = restriction or self.unrestricted()
        cuts = cuts or self.no_cuts
        values = np.ascontiguousarray(values, dtype=np.float64)
        labelling = self._label(
            values, offset, eps, restriction, cuts, HEURISTIC if heuristic else PRICE,
            max_labels, deadline, self.singletons if relaxed else self.ng, 4 * max_columns)
        routes: list[tuple[int, ...]] = []
        if labelling.profit.size and not relaxed:
            order = np.argsort(-labelling.profit, kind="mergesort")[: 4 * max_columns]
            seen: set[tuple[int, ...]] = set()
            for route in labelling.routes(order):
                key = tuple(sorted(route))
                if key not in seen:
                    seen.add(key)
                    routes.append(route)
                if len(routes) >= max_columns:
                    break
        exact = labelling.status == COMPLETE and not heuristic
        return exact, max(float(labelling.best) - offset, eps), routes

    def enumerate(self, values: np.ndarray, offset: float, threshold: float, *,
                  restriction: Restriction | None = None, cuts: Cuts | None = None,
                  max_labels: int, max_routes: int | None = None,
                  deadline: float = np.inf) -> tuple[bool, list[tuple[int, ...]], bool]:
        """Every elementary route set with an order whose ``value >= threshold`` (one such
        order per set).

        Returns ``(complete, routes, truncated)``. ``complete`` is False when the label limit
        or ``deadline`` stopped the search. ``truncated``: more than ``max_routes`` sets;
        ``routes`` then holds the ``max_routes`` most valuable (a list that long proves
        nothing, and turning a million orders into Python tuples would ignore the clock: the
        orders are looked at most valuable first, :data:`ORDERS_PER_SET` x ``max_routes`` of
        them, and the rest only when those hold too few sets to decide)."""
        restriction = restriction or self.unrestricted()
        cuts = cuts or self.no_cuts
        values = np.ascontiguousarray(values, dtype=np.float64)
        labelling = self._label(
            values, offset, threshold, restriction, cuts, ENUMERATE, max_labels, deadline,
            self.elementary, max_labels)
        if labelling.status != COMPLETE:
            return False, [], False
        # most valuable first, so that a set keeps its best order and a cut list its best sets
        which = np.argsort(-labelling.profit, kind="mergesort")
        first = which.size if max_routes is None else ORDERS_PER_SET * max_routes
        routes: dict[frozenset[int], tuple[int, ...]] = {}
        for part in (which[:first], which[first:]):
            if max_routes is not None and len(routes) > max_routes:
                break
            for route in labelling.routes(part):
                routes.setdefault(frozenset(route), route)
        listed = list(routes.values())
        truncated = max_routes is not None and len(listed) > max_routes
        if truncated:
            listed = listed[:max_routes]
        return True, listed, truncated
