"""Compiled route labelling: exact and beam pricing, and reduced-cost route enumeration.

One routine, :func:`label_routes`, grows elementary routes from the depot for one speed class,
breadth first (layer d holds the routes with d targets). A label is a route prefix
``(last vertex, visited set, time, profit)``; ``profit`` is the sum of the per-vertex values it
is given (rewards minus duals when pricing). Two rules cut the search:

* labels with the same last vertex and the same visited set live in the same layer and only the
  fastest is kept (same set, same profit; the faster one has every extension of the slower);
* a label is dropped when its profit plus a completion bound cannot reach the threshold. The
  bound is a fractional knapsack over the unvisited targets still reachable from the label,
  each weighing its service time plus its cheapest incoming leg, against the remaining time.

Vertex ids are those of :class:`etop.Instance` (0 depot, 1..n targets, n+1 end point); a visited
set is two uint64 words, bit ``i - 1`` for target ``i``, so at most 128 targets. With an end point
``end_leg[v]`` is the last leg from ``v`` (zero without one); a label is kept only when it can
still reach the end, so every label is a complete feasible route.
"""

from __future__ import annotations

import time

import numba
import numpy as np

MAX_TARGETS = 128

#: ``label_routes`` status codes.
COMPLETE = 0  # every label was explored: exact within the threshold
LABEL_LIMIT = 1  # stopped at max_labels: the routes found are a subset
DEADLINE = 2  # stopped at the deadline: the routes found are a subset

#: Labels extended between two looks at the clock (a look costs about a microsecond).
CLOCK_EVERY = 1024


@numba.njit(cache=True)
def now() -> float:
    """``time.perf_counter()`` from compiled code, so long kernels can honour a deadline."""
    with numba.objmode(value="float64"):
        value = time.perf_counter()
    return value


@numba.njit(cache=True)
def _has(w0: np.uint64, w1: np.uint64, j: int) -> bool:
    b = j - 1
    if b < 64:
        return (w0 >> np.uint64(b)) & np.uint64(1) != 0
    return (w1 >> np.uint64(b - 64)) & np.uint64(1) != 0


@numba.njit(cache=True)
def _completion(v, t, w0, w1, T, service, end_leg, limit, min_end, order, weight, profit):
    """Fractional-knapsack bound on the profit any extension of the label can still add."""
    budget = limit - t - min_end
    total = 0.0
    if budget <= 0.0:
        return total
    for idx in range(order.size):
        j = order[idx]
        if _has(w0, w1, j) or t + T[v, j] + service[j] + end_leg[j] > limit:
            continue
        wj = weight[j]
        if wj <= budget:
            total += profit[j]
            budget -= wj
        else:
            total += profit[j] * budget / wj
            break
    return total


@numba.njit(cache=True)
def _grow(array, size):
    bigger = np.empty(max(2 * array.size, size), dtype=array.dtype)
    bigger[: array.size] = array
    return bigger


@numba.njit(cache=True)
def label_routes(T, service, profit, allowed, limit, end_leg, threshold, adaptive, beam,
                 max_labels, deadline):
    """Grow every route over ``allowed`` targets whose profit can exceed ``threshold``.

    ``T`` (V x V) leg times of the class, ``service`` and ``profit`` by vertex id, ``allowed``
    bool by vertex id, ``limit`` = :attr:`etop.Instance.build_limit`. With ``adaptive`` the
    threshold rises to the midpoint between ``threshold`` and the best profit found (pricing:
    the maximum is still found exactly) and labels need a profit above it; otherwise labels
    with profit at least ``threshold`` are output (enumeration). ``beam > 0`` keeps only the
    ``beam`` most profitable labels of each layer (heuristic). At ``deadline`` (a
    ``time.perf_counter()`` value, checked every :data:`CLOCK_EVERY` labels) it stops with
    status DEADLINE.
    Returns ``(status, best, out, last, parent, time, profit)``: ``out`` are the indices of
    the output labels, ``best`` the largest profit seen (``-inf`` if none), ``parent`` links a
    label to its prefix (-1 for the root 0).
    """
    V = T.shape[0]
    n_vertices = allowed.size
    big = 1e300
    weight = np.full(n_vertices, big)
    min_end = big
    for j in range(1, n_vertices):
        if not allowed[j]:
            continue
        min_end = min(min_end, end_leg[j])
        for i in range(1, n_vertices):
            if i != j and allowed[i]:
                weight[j] = min(weight[j], T[i, j])
        weight[j] += service[j]
    if min_end == big:
        min_end = 0.0
    candidates = np.array([j for j in range(1, n_vertices) if allowed[j] and profit[j] > 0.0],
                          dtype=np.int64)
    ratio = np.empty(candidates.size)
    for idx in range(candidates.size):
        j = candidates[idx]
        ratio[idx] = profit[j] / weight[j] if weight[j] > 0.0 else big
    order = candidates[np.argsort(-ratio, kind="mergesort")]

    capacity = 4096
    lab_v = np.zeros(capacity, dtype=np.int32)
    lab_par = np.full(capacity, -1, dtype=np.int32)
    lab_t = np.zeros(capacity)
    lab_p = np.zeros(capacity)
    lab_w0 = np.zeros(capacity, dtype=np.uint64)
    lab_w1 = np.zeros(capacity, dtype=np.uint64)
    count = 1
    out = np.empty(1024, dtype=np.int64)
    n_out = 0
    best = -np.inf
    base = threshold
    status = COMPLETE
    extended = 0
    layer = np.zeros(1, dtype=np.int64)
    while layer.size > 0 and status == COMPLETE:
        seen = {(np.uint64(0), np.uint64(0), np.uint64(0)): 0}
        nxt = np.empty(max(16, layer.size), dtype=np.int64)
        n_next = 0
        for idx in range(layer.size):
            extended += 1
            if extended % CLOCK_EVERY == 0 and now() >= deadline:
                status = DEADLINE
                break
            a = layer[idx]
            v, t, p, w0, w1 = lab_v[a], lab_t[a], lab_p[a], lab_w0[a], lab_w1[a]
            for j in range(1, V):
                if j >= n_vertices or not allowed[j] or _has(w0, w1, j):
                    continue
                t2 = t + T[v, j] + service[j]
                if t2 + end_leg[j] > limit:
                    continue
                p2 = p + profit[j]
                if j - 1 < 64:
                    m0, m1 = w0 | (np.uint64(1) << np.uint64(j - 1)), w1
                else:
                    m0, m1 = w0, w1 | (np.uint64(1) << np.uint64(j - 65))
                reach = p2 + _completion(j, t2, m0, m1, T, service, end_leg, limit, min_end,
                                         order, weight, profit)
                if (reach <= threshold) if adaptive else (reach < threshold):
                    continue
                key = (np.uint64(j), m0, m1)
                if key in seen:
                    b = seen[key]
                    if lab_t[b] > t2:
                        lab_t[b] = t2
                        lab_par[b] = a
                    continue
                if count >= max_labels:
                    status = LABEL_LIMIT
                    break
                if count >= lab_v.size:
                    lab_v, lab_par = _grow(lab_v, count + 1), _grow(lab_par, count + 1)
                    lab_t, lab_p = _grow(lab_t, count + 1), _grow(lab_p, count + 1)
                    lab_w0, lab_w1 = _grow(lab_w0, count + 1), _grow(lab_w1, count + 1)
                lab_v[count], lab_par[count], lab_t[count], lab_p[count] = j, a, t2, p2
                lab_w0[count], lab_w1[count] = m0, m1
                seen[key] = count
                if n_next >= nxt.size:
                    nxt = _grow(nxt, n_next + 1)
                nxt[n_next] = count
                n_next += 1
                if (p2 > threshold) if adaptive else (p2 >= threshold):
                    if n_out >= out.size:
                        out = _grow(out, n_out + 1)
                    out[n_out] = count
                    n_out += 1
                if p2 > best:
                    best = p2
                    if adaptive and best > base:
                        threshold = base + 0.5 * (best - base)
                count += 1
            if status != COMPLETE:
                break
        layer = nxt[:n_next]
        if beam > 0 and layer.size > beam:
            layer = layer[np.argsort(-lab_p[layer], kind="mergesort")[:beam]]
    return (status, best, out[:n_out].copy(), lab_v[:count].copy(), lab_par[:count].copy(),
            lab_t[:count].copy(), lab_p[:count].copy())


@numba.njit(cache=True)
def extract_routes(out, last, parent, time, end_leg, profit_of_out, threshold):
    """Routes of the output labels whose profit is at least ``threshold``, one per visited set
    (the fastest). Returns ``(offsets, flat)``: route r is ``flat[offsets[r]:offsets[r+1]]``,
    target ids in visiting order."""
    best = {(np.uint64(0), np.uint64(0)): (np.int64(0), 0.0)}
    del best[(np.uint64(0), np.uint64(0))]
    for idx in range(out.size):
        if profit_of_out[idx] < threshold:
            continue
        a = out[idx]
        w0, w1 = np.uint64(0), np.uint64(0)
        b = a
        while b > 0:
            j = last[b] - 1
            if j < 64:
                w0 |= np.uint64(1) << np.uint64(j)
            else:
                w1 |= np.uint64(1) << np.uint64(j - 64)
            b = parent[b]
        total = time[a] + end_leg[last[a]]
        key = (w0, w1)
        if key not in best or best[key][1] > total:
            best[key] = (np.int64(a), total)
    chosen = np.empty(len(best), dtype=np.int64)
    size = 0
    length = 0
    for value in best.values():
        chosen[size] = value[0]
        size += 1
        b = value[0]
        while b > 0:
            length += 1
            b = parent[b]
    chosen.sort()
    offsets = np.zeros(size + 1, dtype=np.int64)
    flat = np.empty(length, dtype=np.int64)
    pos = 0
    for r in range(size):
        b = chosen[r]
        depth = 0
        while b > 0:
            depth += 1
            b = parent[b]
        b = chosen[r]
        for step in range(depth - 1, -1, -1):
            flat[pos + step] = last[b]
            b = parent[b]
        pos += depth
        offsets[r + 1] = pos
    return offsets, flat


class ClassPricer:
    """Pricing and enumeration for one speed class of an instance.

    ``travel`` is the class's (V x V) leg-time matrix, ``service`` by vertex id, ``reachable``
    the bool mask (by vertex id) of the targets one UAV of the class can serve alone, ``limit``
    :attr:`etop.Instance.build_limit`, ``end_leg`` the last leg to the end point by vertex
    (zeros without one). Route values are ``sum_i values[i] - offset``.
    """

    def __init__(self, travel: np.ndarray, service: np.ndarray, reachable: np.ndarray,
                 limit: float, end_leg: np.ndarray) -> None:
        self.travel = np.ascontiguousarray(travel, dtype=np.float64)
        self.service = np.ascontiguousarray(service, dtype=np.float64)
        self.reachable = np.ascontiguousarray(reachable, dtype=np.bool_)
        self.limit = float(limit)
        self.end_leg = np.ascontiguousarray(end_leg, dtype=np.float64)

    def _run(self, values: np.ndarray, allowed: np.ndarray, threshold: float, adaptive: bool,
             beam: int, max_labels: int, deadline: float):
        return label_routes(self.travel, self.service, values, allowed, self.limit,
                            self.end_leg, float(threshold), adaptive, int(beam),
                            int(max_labels), float(deadline))

    def price(self, values: np.ndarray, offset: float, *, eps: float, beam: int,
              max_labels: int, max_columns: int,
              deadline: float = np.inf) -> tuple[bool, float, list[tuple[int, ...]]]:
        """Routes whose value ``sum values - offset`` exceeds ``eps``, best first (at most
        ``max_columns``). Only targets of positive value are used: with triangle-inequality
        times a target of value <= 0 never improves a route. Returns ``(exact, best, routes)``
        where, when ``exact`` (no beam, no label limit, not stopped at ``deadline``), ``best``
        is an upper bound on the best route value (at least ``eps``)."""
        values = np.ascontiguousarray(values, dtype=np.float64)
        allowed = self.reachable & (values > 0.0)
        status, best, out, last, parent, time, profit = self._run(
            values, allowed, offset + eps, True, beam, max_labels, deadline)
        exact = status == COMPLETE and beam <= 0
        routes: list[tuple[int, ...]] = []
        if out.size:
            gains = profit[out] - offset
            order = np.argsort(-gains, kind="mergesort")
            offsets, flat = extract_routes(out[order], last, parent, time, self.end_leg,
                                           gains[order], eps)
            scored = sorted(((float(values[flat[offsets[r]:offsets[r + 1]]].sum()),
                              tuple(int(v) for v in flat[offsets[r]:offsets[r + 1]]))
                             for r in range(offsets.size - 1)), key=lambda item: -item[0])
            routes = [route for _, route in scored[:max_columns]]
        return exact, max(float(best) - offset, eps), routes

    def enumerate(self, values: np.ndarray, offset: float, threshold: float, *,
                  max_labels: int,
                  deadline: float = np.inf) -> tuple[bool, list[tuple[int, ...]]]:
        """Every route (one order per visited set) with ``sum values - offset >= threshold``,
        over all reachable targets. Returns ``(complete, routes)``; ``complete`` is False when
        the label limit or ``deadline`` stopped the search."""
        values = np.ascontiguousarray(values, dtype=np.float64)
        status, _, out, last, parent, time, profit = self._run(
            values, self.reachable, offset + threshold, False, 0, max_labels, deadline)
        if status != COMPLETE:
            return False, []
        offsets, flat = extract_routes(out, last, parent, time, self.end_leg,
                                       profit[out] - offset, threshold)
        return True, [tuple(int(v) for v in flat[offsets[r]:offsets[r + 1]])
                      for r in range(offsets.size - 1)]
