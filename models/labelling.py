"""Compiled ng-route labelling for one speed class: the pricing and enumeration engine.

:func:`label_routes` grows routes from the depot over the targets, in order of increasing
time. A label is a route prefix ``(last vertex, time, profit, ng-memory, cut state)``; every
label is itself a route (routes are open), and with an end point only labels that can still
reach it in time are kept.

* **ng-routes.** Each target ``j`` has a neighbourhood ``ng[j]`` (a bitset that contains ``j``).
  A label may not extend to a target in its memory; extending to ``j`` turns the memory ``M``
  into ``(M & ng[j]) | {j}``. A route may so revisit a target outside the memory (a cycle);
  such routes relax the master, they never enter an integer plan (a target row is ``<= 1``).
  With every neighbourhood full the routes are elementary.
* **Dominance** (mode :data:`PRICE`): label ``a`` at the same vertex dominates ``b`` when
  ``t_a <= t_b``, ``M_a`` is a subset of ``M_b`` and ``p_a`` minus the duals of the cuts
  whose state ``a`` has and ``b`` has not is at least ``p_b``; every extension of ``b`` is then
  matched by one of ``a``. Mode :data:`HEURISTIC` ignores memory and cut state (fast, not
  exact); mode :data:`ENUMERATE` keeps, of two labels with the same vertex, memory and cut
  state, only one that is faster and at least as profitable (so it outputs every route set
  above the threshold, in at least one order). On long routes most new labels are dominated,
  so the scan is the hot loop: the live labels of a vertex lie contiguously in a bucket (id,
  time, profit, memory, cut state), scanned from its end (mostly newest first: a label that leaves
  takes the last slot).
* **Completion bound.** A label is dropped when its profit plus a fractional-knapsack bound
  on what any extension can still add cannot beat the threshold: the bound packs the targets
  outside the memory that are still reachable, each weighing its service time plus its
  cheapest incoming leg, into the time left. It is computed when a label is taken up; a new
  label only gets the cheaper bound "time left x the best profit per weight". Enumeration
  may also get a completion table (:func:`completion_table`): the best value the other
  direction's whole-length ng-route labelling (mode :data:`BOUNDS`) reaches from the label's
  vertex within the time left.
* **Subset-row cuts** (rank-1, three targets, multiplier 1/2, limited memory). A route pays
  a cut's dual ``sigma_s`` for every second visit to a member since it last left the cut's
  memory; the label carries one state bit per cut, cleared on entering a target outside
  the memory.
* **Bidirectional.** :func:`label_routes` with ``extend_limit`` half the time limit grows
  prefixes from the depot; on the reversed graph (its root's legs are the last legs) it
  grows suffixes; :func:`join_labels` joins them. A route is found at the first target
  where its prefix passes half the limit, so only the labels that did are joined.

Vertex ids are those of :class:`etop.Instance` (0 depot, 1..n targets, n+1 end point). A
bitset over targets is ``words = n // 64 + 1`` uint64 words, bit ``i - 1`` for target ``i``.
The clock is looked at every :data:`CLOCK_EVERY` labels, so a deadline holds inside a call.
"""

from __future__ import annotations

import heapq
import time

import numba
import numpy as np

#: Modes of :func:`label_routes`.
PRICE = 0  # exact pricing: the best route is found whenever the status is COMPLETE
HEURISTIC = 1  # dominance on time and profit only: good routes fast, no guarantee
ENUMERATE = 2  # every route whose profit reaches the threshold
BOUNDS = 3  # dominance as PRICE, a fixed threshold, no output: completion tables

#: Status codes of :func:`label_routes`.
COMPLETE = 0  # every label was explored
LABEL_LIMIT = 1  # stopped at max_labels: the routes found are a subset
DEADLINE = 2  # stopped at the deadline: the routes found are a subset

#: Labels extended between two looks at the clock (a look costs about a microsecond).
CLOCK_EVERY = 512
#: Label pairs the join looks at between two looks at the clock (a look is cheap beside
#: extending labels, not beside comparing two).
JOIN_CLOCK_EVERY = 1 << 15
#: Initial capacity of the label arrays (they double when full).
INITIAL_LABELS = 4096
#: Initial slots of a vertex's bucket (see :func:`label_routes`; a full bucket doubles).
BUCKET_SLOTS = 16


def bitset_words(n: int) -> int:
    """uint64 words of a bitset over ``n`` targets."""
    return n // 64 + 1


@numba.njit(cache=True)
def now() -> float:
    """``time.perf_counter()`` from compiled code, so long kernels can honour a deadline."""
    with numba.objmode(value="float64"):
        value = time.perf_counter()
    return value


@numba.njit(cache=True, inline="always")
def _has(bits, j):
    b = j - 1
    return (bits[b >> 6] >> np.uint64(b & 63)) & np.uint64(1) != 0


@numba.njit(cache=True)
def _grow(array, size):
    shape = (max(2 * array.shape[0], size),) + array.shape[1:]
    bigger = np.empty(shape, dtype=array.dtype)
    bigger[: array.shape[0]] = array
    return bigger


#: De Bruijn table: the index of a 64-bit word's single set bit ``b`` is
#: ``_BIT_INDEX[(b * _DE_BRUIJN) >> 58]`` (a loop over the bits took up to 64 steps).
_DE_BRUIJN = np.uint64(0x03F79D71B4CB0A89)
_BIT_INDEX = np.zeros(64, dtype=np.int64)
for _bit in range(64):
    _BIT_INDEX[((1 << _bit) * int(_DE_BRUIJN) % (1 << 64)) >> 58] = _bit
del _bit


@numba.njit(cache=True)
def _cut_loss(mine, theirs, cut_dual, shared=False):
    """The duals of the cuts whose state bit ``mine`` has and ``theirs`` has not: what the
    first label may still pay that the second will not. With ``shared``, of the cuts whose
    bit both have: what a joined route pays beyond its two halves."""
    loss = 0.0
    for w in range(mine.size):
        extra = (mine[w] & theirs[w]) if shared else (mine[w] & ~theirs[w])
        while extra:
            low = extra & (~extra + np.uint64(1))
            loss += cut_dual[w * 64 + _BIT_INDEX[(low * _DE_BRUIJN) >> np.uint64(58)]]
            extra ^= low
    return loss


@numba.njit(cache=True)
def _copy_slot(ids, times, profits, memories, states, source, target):
    """Slot ``source`` of the bucket pool to slot ``target``."""
    ids[target], times[target], profits[target] = ids[source], times[source], profits[source]
    for w in range(memories.shape[1]):
        memories[target, w] = memories[source, w]
    for w in range(states.shape[1]):
        states[target, w] = states[source, w]


@numba.njit(cache=True, inline="always")
def _below(value, threshold, adaptive):
    """Too low to keep: at most the threshold (pricing) or below it (enumeration)."""
    return value <= threshold if adaptive else value < threshold


@numba.njit(cache=True)
def _completion(v, t, memory, T, service, end_leg, limit, min_end, order, weight, profit):
    """Fractional-knapsack bound on the profit any extension of the label can still add."""
    budget = limit - t - min_end
    total = 0.0
    if budget <= 0.0:
        return total
    for idx in range(order.size):
        j = order[idx]
        if _has(memory, j) or t + T[v, j] + service[j] + end_leg[j] > limit:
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
def _knapsack_order(T, service, profit, allowed, end_leg):
    """Targets of positive profit by decreasing profit per weight, their weights, and the
    cheapest last leg (see the module docstring)."""
    n_vertices = allowed.size
    big = 1e300
    weight = np.full(n_vertices, big)
    min_end = big
    for j in range(1, n_vertices):
        if not allowed[j]:
            continue
        min_end = min(min_end, end_leg[j])
        for i in range(n_vertices):
            if i != j and (i == 0 or allowed[i]):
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
    return candidates[np.argsort(-ratio, kind="mergesort")], weight, min_end


@numba.njit(cache=True)
def _table_value(ptr, key, best, j, room):
    """The best value of a completion table's entries at vertex ``j`` whose key is at most
    ``room`` (``-inf`` if none)."""
    lo, hi = ptr[j], ptr[j + 1]
    while lo < hi:  # the first entry whose key exceeds room
        mid = (lo + hi) // 2
        if key[mid] <= room:
            lo = mid + 1
        else:
            hi = mid
    return best[lo - 1] if lo > ptr[j] else -np.inf


def completion_table(labels: tuple, service: np.ndarray, profit: np.ndarray,
                     slack: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A completion table from the label arrays of a :data:`BOUNDS` labelling (``labels`` as
    :func:`label_routes` returns them): by vertex ``j``, its live labels by increasing key
    ``time - service[j]`` with the best ``profit - profit[j]`` up to each (``slack`` added to
    the keys' comparison by lowering them). A label of the other direction at ``j`` with time
    ``t`` joins one of these with key at most ``limit - t`` into a route (``j`` counted once),
    and every route through ``j`` is so bounded: a dominated label is matched by a live one.
    Returns ``(ptr, key, best)``, ``ptr`` by vertex id (V + 1 entries)."""
    last, _, times, profits, _, _, alive = labels
    live = np.flatnonzero(alive[1:]) + 1
    vertex = last[live]
    key = times[live] - service[vertex] - slack
    order = np.lexsort((key, vertex))
    vertex, key = vertex[order], key[order]
    value = profits[live][order] - profit[vertex]
    ptr = np.zeros(service.size + 1, dtype=np.int64)
    np.add.at(ptr, vertex + 1, 1)
    ptr = np.cumsum(ptr)
    best = value.copy()
    for v in range(service.size):  # running maximum within each vertex's entries
        lo, hi = ptr[v], ptr[v + 1]
        if hi > lo:
            best[lo:hi] = np.maximum.accumulate(value[lo:hi])
    return ptr, np.ascontiguousarray(key), best


NO_TABLE = (np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0))


@numba.njit(cache=True)
def arc_upper_bounds(T, service, profit, limit, deadline, prefix_ptr, prefix_key, prefix_best,
                     suffix_ptr, suffix_key, suffix_best):
    """By arc ``(i, j)`` of ``T`` (``i`` the depot or a target, ``j`` a target), an upper
    bound on the profit of every route that uses it: the best prefix ending at ``i``, the leg,
    and the best suffix starting at ``j`` that fit in ``limit`` together (``-inf`` where none
    fits, or ``T[i, j]`` is ``inf``). The two completion tables (:func:`completion_table`)
    come from whole-length labellings of the two directions with the same ``profit``; only
    the prefixes of ``i`` that beat every faster one are tried (the suffix's best value falls
    as the prefix's time grows). Memories are ignored, so the bound also holds for ng-routes.
    Returns ``(complete, bound)``; ``complete`` is False when ``deadline`` (a
    ``time.perf_counter`` value, looked at once per tail vertex) stopped it.
    """
    V = T.shape[0]
    bound = np.full((V, V), -np.inf)
    for j in range(1, V):  # the depot's only prefix is the empty route
        if np.isfinite(T[0, j]):
            bound[0, j] = profit[j] + _table_value(suffix_ptr, suffix_key, suffix_best, j,
                                                   limit - T[0, j] - service[j])
    for i in range(1, V):
        if now() >= deadline:
            return False, bound
        for k in range(prefix_ptr[i], prefix_ptr[i + 1]):
            if k > prefix_ptr[i] and prefix_best[k] <= prefix_best[k - 1]:
                continue
            t = prefix_key[k] + service[i]  # (keys are lowered by the table's slack)
            p = prefix_best[k] + profit[i]
            for j in range(1, V):
                if j == i or not np.isfinite(T[i, j]):
                    continue
                room = limit - t - T[i, j] - service[j]
                if room < 0.0:
                    continue
                value = p + profit[j] + _table_value(suffix_ptr, suffix_key, suffix_best, j,
                                                     room)
                if value > bound[i, j]:
                    bound[i, j] = value
    return True, bound


# nogil: the two halves of a bidirectional labelling grow in two threads at once (pricing).
@numba.njit(cache=True, nogil=True)
def label_routes(T, T_full, service, profit, allowed, can_end, end_leg, limit, ng, cut_ptr,
                 cut_idx, cut_dual, cut_keep, n_cuts, threshold, mode, max_labels, deadline,
                 extend_limit, table_ptr, table_time, table_best):
    """Grow the routes of one class whose profit can exceed ``threshold``.

    ``T`` (V x V) leg times (``inf`` for a forbidden arc), ``T_full`` the same without
    forbidden arcs (the completion bound needs every arc: a target a banned arc makes
    unreachable directly may still be reached through others), ``service`` and ``profit`` by vertex
    id, ``allowed`` bool by vertex id (targets the routes may visit), ``can_end`` bool by
    vertex id (where a route may stop), ``end_leg`` the last leg to the end point (zeros
    without one), ``limit`` = :attr:`etop.Instance.build_limit`, ``ng`` (V x words) the
    neighbourhood bitsets. Cuts: the cuts containing target ``j`` are
    ``cut_idx[cut_ptr[j]:cut_ptr[j + 1]]``, their duals ``cut_dual``, ``n_cuts`` in all;
    ``cut_keep[j]`` (a bitset over cuts) those whose memory holds ``j``: entering ``j`` clears
    the state of the others.

    In :data:`PRICE` and :data:`HEURISTIC` mode the threshold rises to the midpoint between
    ``threshold`` and the best profit found (the maximum is still found exactly) and routes
    with a profit above it are output; in :data:`ENUMERATE` mode every route with profit at
    least ``threshold``. A label whose time exceeds ``extend_limit`` is kept (and output) but
    not extended: one half of a bidirectional labelling (see :func:`join_labels`). Mode
    :data:`BOUNDS` prunes and dominates as :data:`PRICE` against a fixed threshold and
    outputs nothing: its live labels make a completion table (:func:`completion_table`).
    ``table_ptr`` (empty: none) is such a table of the opposite direction: a new label at
    ``j`` with time ``t`` and profit ``p`` is dropped when ``p`` plus the table's best value at
    ``j`` within ``limit - t`` cannot reach the threshold.

    Returns ``(status, best, threshold, out, labels)``: ``best`` the largest route profit seen
    (``-inf`` if none, and in mode :data:`BOUNDS`), ``threshold`` the final (risen)
    threshold, ``out`` the output labels, ``labels = (last, parent, time, profit, memory,
    cut_state, alive)`` by label id (label 0 is the root, the empty route; ``parent`` -1 for
    it).
    """
    V = T.shape[0]
    n_vertices = allowed.size
    words = ng.shape[1]
    cut_words = n_cuts // 64 + 1
    adaptive = mode != ENUMERATE and mode != BOUNDS
    tabled = table_ptr.size > 0
    order, weight, min_end = _knapsack_order(T_full, service, profit, allowed, end_leg)
    best_ratio = 0.0
    if order.size:
        first = order[0]
        best_ratio = profit[first] / weight[first] if weight[first] > 0.0 else 1e300

    capacity = INITIAL_LABELS
    lab_v = np.zeros(capacity, dtype=np.int32)
    lab_par = np.full(capacity, -1, dtype=np.int32)
    lab_t = np.zeros(capacity)
    lab_p = np.zeros(capacity)
    lab_mem = np.zeros((capacity, words), dtype=np.uint64)
    lab_cut = np.zeros((capacity, cut_words), dtype=np.uint64)
    lab_alive = np.ones(capacity, dtype=np.bool_)
    # The live labels of each vertex, contiguous for the dominance scan: a bucket per vertex
    # in one pool (ids, times, profits, memories, cut states); a full bucket moves to the
    # end, doubled.
    seg_start = np.arange(V, dtype=np.int64) * BUCKET_SLOTS
    seg_cap = np.full(V, BUCKET_SLOTS, dtype=np.int64)
    seg_n = np.zeros(V, dtype=np.int64)
    pool_used = V * BUCKET_SLOTS
    pool_id = np.empty(pool_used, dtype=np.int32)
    pool_t = np.empty(pool_used)
    pool_p = np.empty(pool_used)
    pool_mem = np.empty((pool_used, words), dtype=np.uint64)
    pool_cut = np.empty((pool_used, cut_words), dtype=np.uint64)
    count = 1
    out = np.empty(1024, dtype=np.int64)
    n_out = 0
    best = -np.inf
    base = threshold
    status = COMPLETE
    popped = 0
    memory = np.empty(words, dtype=np.uint64)
    state = np.zeros(cut_words, dtype=np.uint64)  # (stays 0 without cuts)
    # the label taken up, copied out of the label arrays once for its extensions
    memory_a = np.empty(words, dtype=np.uint64)
    state_a = np.empty(cut_words, dtype=np.uint64)
    has_cuts = n_cuts > 0
    # Enumeration keeps one label per (vertex, memory, cut state): a hash finds its twin.
    twins = {np.int64(0): np.int64(0)}
    del twins[np.int64(0)]
    heap = [(0.0, np.int64(0))]
    while heap:
        t, a = heapq.heappop(heap)
        if not lab_alive[a]:
            continue
        popped += 1
        if popped % CLOCK_EVERY == 0 and now() >= deadline:
            status = DEADLINE
            break
        v = lab_v[a]
        p = lab_p[a]
        memory_a[:] = lab_mem[a]
        state_a[:] = lab_cut[a]
        # The full knapsack bound once per label; its extensions get the cheap ratio bound.
        reach = p + _completion(v, t, memory_a, T_full, service, end_leg, limit, min_end,
                                order, weight, profit)
        if _below(reach, threshold, adaptive):
            continue
        for j in range(1, n_vertices):
            if not allowed[j] or _has(memory_a, j):
                continue
            t2 = t + T[v, j] + service[j]
            if t2 + end_leg[j] > limit:
                continue
            p2 = p + profit[j]
            if has_cuts:
                for w in range(cut_words):
                    state[w] = state_a[w] & cut_keep[j, w]
                for q in range(cut_ptr[j], cut_ptr[j + 1]):
                    s = cut_idx[q]
                    bit = np.uint64(1) << np.uint64(s & 63)
                    if state[s >> 6] & bit:
                        p2 -= cut_dual[s]
                    state[s >> 6] ^= bit
            for w in range(words):
                memory[w] = memory_a[w] & ng[j, w]
            b = j - 1
            memory[b >> 6] |= np.uint64(1) << np.uint64(b & 63)
            reach = p2 + max(0.0, limit - t2 - min_end) * best_ratio
            if tabled:
                reach = min(reach, p2 + _table_value(table_ptr, table_time, table_best, j,
                                                     limit - t2))
            if _below(reach, threshold, adaptive):
                continue
            # dominance against the labels at j
            dominated = False
            key = np.int64(0)
            if mode == ENUMERATE:
                h = np.uint64(j) * np.uint64(0x9E3779B97F4A7C15)
                for w in range(words):
                    h = (h ^ memory[w]) * np.uint64(0x100000001B3)
                for w in range(cut_words):
                    h = (h ^ state[w]) * np.uint64(0xC2B2AE3D27D4EB4F)
                key = np.int64(h >> np.uint64(1))
                if key in twins:
                    c = twins[key]
                    same = lab_v[c] == j
                    for w in range(words):
                        same = same and lab_mem[c, w] == memory[w]
                    for w in range(cut_words):
                        same = same and lab_cut[c, w] == state[w]
                    # (limited-memory cuts make the profit depend on the order, not only on
                    # the visited set: a twin goes only when it is slower and no richer)
                    if same and lab_t[c] <= t2 and lab_p[c] >= p2:
                        continue
                    if same and t2 <= lab_t[c] and p2 >= lab_p[c]:
                        lab_alive[c] = False  # the new label replaces its twin
            else:
                # newest first (they are the likeliest to dominate); a label that leaves
                # takes the bucket's last slot, one already looked at
                base_j = seg_start[j]
                stop = base_j + seg_n[j]
                for k in range(stop - 1, base_j - 1, -1):
                    tc, pc = pool_t[k], pool_p[k]
                    killed = False
                    if mode == HEURISTIC:
                        if tc <= t2 and pc >= p2:
                            dominated = True
                            break
                        killed = t2 <= tc and p2 >= pc
                    else:
                        # c dominates the new label?
                        if tc <= t2 and pc >= p2:
                            subset = True
                            for w in range(words):
                                if pool_mem[k, w] & ~memory[w]:
                                    subset = False
                                    break
                            if subset and (not has_cuts or pc - _cut_loss(
                                    pool_cut[k], state, cut_dual) >= p2):
                                dominated = True
                                break
                        # the new label dominates c?
                        if t2 <= tc and p2 >= pc:
                            subset = True
                            for w in range(words):
                                if memory[w] & ~pool_mem[k, w]:
                                    subset = False
                                    break
                            killed = subset and (not has_cuts or p2 - _cut_loss(
                                state, pool_cut[k], cut_dual) >= pc)
                    if killed:
                        lab_alive[pool_id[k]] = False
                        stop -= 1
                        _copy_slot(pool_id, pool_t, pool_p, pool_mem, pool_cut, stop, k)
                seg_n[j] = stop - base_j
            if dominated:
                continue
            if count >= max_labels:
                status = LABEL_LIMIT
                break
            if count >= lab_v.shape[0]:
                lab_v, lab_par = _grow(lab_v, count + 1), _grow(lab_par, count + 1)
                lab_t, lab_p = _grow(lab_t, count + 1), _grow(lab_p, count + 1)
                lab_mem, lab_cut = _grow(lab_mem, count + 1), _grow(lab_cut, count + 1)
                lab_alive = _grow(lab_alive, count + 1)
            lab_v[count], lab_par[count], lab_t[count], lab_p[count] = j, a, t2, p2
            lab_mem[count] = memory
            lab_cut[count] = state
            lab_alive[count] = True
            if mode != ENUMERATE:
                if seg_n[j] == seg_cap[j]:  # the bucket moves to the pool's end, twice as big
                    size = 2 * seg_cap[j]
                    if pool_used + size > pool_id.size:
                        room = pool_used + size
                        pool_id, pool_t = _grow(pool_id, room), _grow(pool_t, room)
                        pool_p, pool_mem = _grow(pool_p, room), _grow(pool_mem, room)
                        pool_cut = _grow(pool_cut, room)
                    for q in range(seg_n[j]):
                        _copy_slot(pool_id, pool_t, pool_p, pool_mem, pool_cut,
                                   seg_start[j] + q, pool_used + q)
                    seg_start[j], seg_cap[j] = pool_used, size
                    pool_used += size
                slot = seg_start[j] + seg_n[j]
                pool_id[slot], pool_t[slot], pool_p[slot] = count, t2, p2
                pool_mem[slot] = memory
                pool_cut[slot] = state
                seg_n[j] += 1
            if mode == ENUMERATE:
                twins[key] = count
            if t2 <= extend_limit:
                heapq.heappush(heap, (t2, np.int64(count)))
            if can_end[j] and mode != BOUNDS:
                if not _below(p2, threshold, adaptive):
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
    return (status, best, threshold, out[:n_out].copy(),
            (lab_v[:count], lab_par[:count], lab_t[:count], lab_p[:count], lab_mem[:count],
             lab_cut[:count], lab_alive[:count]))


@numba.njit(cache=True)
def _disjoint(a, b):
    overlap = np.uint64(0)
    for w in range(a.size):
        overlap |= a[w] & b[w]
    return overlap == 0


@numba.njit(cache=True)
def join_labels(T, limit, half, forward, backward, cut_dual, threshold, base, adaptive,
                max_pairs, deadline):
    """Join every forward label whose time exceeds ``half`` (one that was not extended) with
    the backward labels it can precede: ``forward = (last, parent, time, profit, memory,
    cut_state, alive)`` as :func:`label_routes` returns them, ``backward`` the same from the
    labelling of the reversed graph (a label there is a route suffix starting at its vertex,
    its time including the last leg to the end point). A pair is a route when the leg
    between them fits (``t_f + T[i, j] + t_b <= limit``) and the memories are disjoint; its
    profit is the halves' profits less the duals of the cuts both halves are half-way
    through. With ``adaptive`` (pricing) the threshold rises as in :func:`label_routes`
    (midpoint between ``base`` and the best join) and the ``max_pairs`` most profitable
    pairs above it are kept; ``best`` is exact either way. Without (enumeration), every pair
    whose profit reaches the threshold, at most ``max_pairs`` (status :data:`LABEL_LIMIT`
    beyond).

    Returns ``(status, best, pairs_forward, pairs_backward, values)`` for the pairs kept, in
    no particular order.
    """
    f_last, _, f_time, f_profit, f_mem, f_cut, f_alive = forward
    b_last, _, b_time, b_profit, b_mem, b_cut, b_alive = backward
    V = T.shape[0]
    # The live backward labels (not the root) grouped by vertex, by increasing time, with
    # the best profit up to each: the partners of a forward label are a prefix in time, and
    # the scan down that prefix stops once no earlier label is worth enough.
    live = np.flatnonzero(b_alive[1:]) + 1
    live = live[np.argsort(b_time[live], kind="mergesort")]
    live = live[np.argsort(b_last[live], kind="mergesort")]
    start = np.zeros(V + 1, dtype=np.int64)
    for q in range(live.size):
        start[b_last[live[q]] + 1] += 1
    for v in range(V):
        start[v + 1] += start[v]
    times = b_time[live]
    best_before = np.empty(live.size)
    for v in range(V):
        running = -np.inf
        for q in range(start[v], start[v + 1]):
            running = max(running, b_profit[live[q]])
            best_before[q] = running
    top = -np.inf
    if live.size:
        top = best_before.max()
    # the pairs kept, a min-heap on value: with ``adaptive`` the best ``max_pairs``
    kept = [(0.0, np.int64(0), np.int64(0))]
    kept.pop()
    best = -np.inf
    status = COMPLETE
    scanned = 0
    for f in range(1, f_last.size):
        if scanned >= JOIN_CLOCK_EVERY:
            scanned = 0
            if now() >= deadline:
                status = DEADLINE
                break
        scanned += 1
        tf = f_time[f]
        pf = f_profit[f]
        if not f_alive[f] or tf <= half or _below(pf + top, threshold, adaptive):
            continue
        i = f_last[f]
        for j in range(1, V):
            lo = start[j]
            if lo == start[j + 1] or _has(f_mem[f], j):
                continue
            left = limit - tf - T[i, j]
            if left < 0.0:
                continue
            q = lo + np.searchsorted(times[lo:start[j + 1]], left, side="right") - 1
            while q >= lo and not _below(pf + best_before[q], threshold, adaptive):
                b = live[q]
                q -= 1
                scanned += 1
                pb = b_profit[b]
                if _below(pf + pb, threshold, adaptive) or not _disjoint(f_mem[f], b_mem[b]):
                    continue
                value = pf + pb - _cut_loss(f_cut[f], b_cut[b], cut_dual, True)
                if _below(value, threshold, adaptive):
                    continue
                if value > best:
                    best = value
                    if adaptive and best > base:
                        threshold = max(threshold, base + 0.5 * (best - base))
                if len(kept) < max_pairs:
                    heapq.heappush(kept, (value, np.int64(f), np.int64(b)))
                elif not adaptive:
                    status = LABEL_LIMIT
                    break
                elif value > kept[0][0]:
                    # only the best max_pairs are wanted: the threshold may rise to the
                    # worst of them (the best value seen is kept apart, so stays exact)
                    heapq.heapreplace(kept, (value, np.int64(f), np.int64(b)))
                    threshold = max(threshold, kept[0][0])
            if status != COMPLETE:
                break
        if status != COMPLETE:
            break
    pairs_f = np.array([pair[1] for pair in kept], dtype=np.int64)
    pairs_b = np.array([pair[2] for pair in kept], dtype=np.int64)
    values = np.array([pair[0] for pair in kept])
    return status, best, pairs_f, pairs_b, values


@numba.njit(cache=True)
def _depth(label, parent):
    depth = 0
    while label > 0:
        depth += 1
        label = parent[label]
    return depth


@numba.njit(cache=True)
def trace_pairs(pairs_f, pairs_b, f_last, f_parent, b_last, b_parent):
    """The routes of (forward label, backward label) pairs (label 0: an empty half) as
    ``(offsets, flat)``, target ids in visiting order: the forward label's prefix, then the
    backward label's suffix (a backward label's parent is the vertex after it)."""
    offsets = np.zeros(pairs_f.size + 1, dtype=np.int64)
    prefix = np.empty(pairs_f.size, dtype=np.int64)
    for r in range(pairs_f.size):
        prefix[r] = _depth(pairs_f[r], f_parent)
        offsets[r + 1] = offsets[r] + prefix[r] + _depth(pairs_b[r], b_parent)
    flat = np.empty(offsets[-1], dtype=np.int64)
    for r in range(pairs_f.size):
        split = offsets[r] + prefix[r]
        a = pairs_f[r]
        pos = split - 1
        while a > 0:
            flat[pos] = f_last[a]
            pos -= 1
            a = f_parent[a]
        b = pairs_b[r]
        pos = split
        while b > 0:
            flat[pos] = b_last[b]
            pos += 1
            b = b_parent[b]
    return offsets, flat
