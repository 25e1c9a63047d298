"""Set packing over routes, solved with HiGHS: the route-recombination step shared by the
exact solver and the heuristics.

Rows: one per target id 1..n (``sum_p a_ip z_p <= 1``, row ``i - 1``) and one per speed class
c (``sum_{p in c} z_p <= m_c``, row ``n + c``). A column is a route of one class; its value
is the route's reward.
"""

from __future__ import annotations

import itertools
import os
import sys
import time
from collections.abc import Sequence

import highspy
import numpy as np

from etop.plan import Plan

INF = highspy.kHighsInf
#: Above this many columns presolve and the sub-MIP heuristics are switched off (see
#: solve_packing).
LARGE_POOL = 5_000
Column = tuple[int, tuple[int, ...]]  # (speed class, route of target ids)

_banner_consumed = False


def consume_banner() -> None:
    """Create and drop one ``Highs`` with stdout silenced, once per process.

    highspy 1.16 prints "Running HiGHS ..." from the C++ constructor of the first ``Highs``
    object of a process, before any option can switch output off; that line would corrupt
    ``--json`` output and flood batch logs. The banner is written by C++, so file descriptor
    1 itself is pointed at /dev/null (redirecting ``sys.stdout`` is not enough).
    """
    global _banner_consumed
    if _banner_consumed:
        return
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
            highspy.Highs()
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    _banner_consumed = True


def quiet_highs(threads: int = 1) -> highspy.Highs:
    """A new ``Highs`` with output off and ``threads`` threads."""
    consume_banner()
    model = highspy.Highs()
    model.setOptionValue("output_flag", False)
    model.setOptionValue("threads", threads)
    return model


def packing_model(n: int, copies: Sequence[int], *, threads: int = 1) -> highspy.Highs:
    """An empty maximisation model with the n target rows and one row per class."""
    model = quiet_highs(threads)
    model.changeObjectiveSense(highspy.ObjSense.kMaximize)
    rows = n + len(copies)
    upper = np.concatenate([np.ones(n), np.asarray(copies, dtype=np.float64)])
    model.addRows(rows, np.full(rows, -INF), upper, 0, np.zeros(rows, dtype=np.int32),
                  np.array([], dtype=np.int32), np.array([], dtype=np.float64))
    return model


def plan_columns(plan: Plan, uav_class: np.ndarray) -> list[Column]:
    """The columns of ``plan``'s non-empty routes: (speed class of the UAV flying it, route);
    ``uav_class`` by UAV index, as :attr:`etop.instance.Instance.uav_class`."""
    return [(int(uav_class[k]), tuple(route)) for k, route in enumerate(plan.routes) if route]


def _check_packing(columns: Sequence[Column], copies: Sequence[int]) -> None:
    """ValueError unless ``columns`` serve no target twice and use at most ``copies[c]``
    routes of class c."""
    if not columns:
        return
    served = [t for _, route in columns for t in route]
    if len(served) != len(set(served)):
        raise ValueError("incumbent columns serve a target twice")
    used = np.bincount([c for c, _ in columns], minlength=len(copies))
    if used.size > len(copies) or np.any(used > np.asarray(copies)):
        raise ValueError("incumbent columns use more routes of a class than it has UAVs")


def solve_packing(rewards: np.ndarray, copies: Sequence[int], columns: Sequence[Column], *,
                  time_limit: float | None = None, max_nodes: int | None = None,
                  presolve: bool = True,
                  incumbent: Sequence[Column] = ()) -> tuple[bool, float, list[Column]]:
    """The set-packing MIP over ``columns`` ((class, route) pairs); ``rewards`` by target
    id - 1, ``copies[c]`` the number of UAVs of class c.

    ``time_limit`` (seconds) covers building the model too; ``max_nodes`` caps HiGHS'
    branch-and-bound nodes (a limit that, unlike the clock, keeps the answer deterministic).
    ``presolve=False`` switches HiGHS presolve off: it does not look at the clock (on 1 438
    long routes of Chao's p4.2.t it took 1.03 s of a 0.5 s limit and found no plan; without
    it the limit holds and the plan is worth 693), so a heuristic under a short limit wants
    it off; a proof usually wants it on (medium-tight-04's enumeration MIP, for one).
    ``incumbent``: columns that form a packing (a plan's routes, at most ``copies[c]`` of
    class c, no target twice; ValueError otherwise). They join ``columns`` (once) and are
    handed to HiGHS as its first solution, so that a short limit still returns a plan at
    least that good (without it a 0.2 s limit on 2 000 routes of medium-01 returned plans
    worth 22-57 of 351).
    Returns ``(proven, value, chosen columns)``: ``proven`` when HiGHS closed the gap (gap 0),
    ``value`` the reward of the chosen columns (0 and [] when it found none).
    """
    start = time.perf_counter()
    n = int(rewards.size)
    incumbent = [(int(c), tuple(route)) for c, route in incumbent]
    _check_packing(incumbent, copies)
    if incumbent:
        own = set(incumbent)
        columns = [*incumbent, *(column for column in columns if column not in own)]
    if not columns:
        return True, 0.0, []
    model = packing_model(n, copies)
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
    if not presolve:
        model.setOptionValue("presolve", "off")
    if len(columns) > LARGE_POOL:
        # HiGHS presolve on a huge pool can run far past the time limit without checking it,
        # and so can the presolve of the sub-MIPs its RINS, RENS and root reduced-cost
        # heuristics solve (measured: 25 s past an 8 s limit on 46 000 routes of p4.3.f, and
        # about 50 s past a 60 s limit on the 17 660 routes of p5.2.q's root enumeration).
        model.setOptionValue("presolve", "off")
        for heuristic in ("rins", "rens", "root_reduced_cost"):
            model.setOptionValue(f"mip_heuristic_run_{heuristic}", False)
    model.setOptionValue("mip_rel_gap", 0.0)
    model.setOptionValue("mip_abs_gap", 1e-6)
    if max_nodes is not None:
        model.setOptionValue("mip_max_nodes", int(max_nodes))
    if time_limit is not None:
        # Building a large pool's model takes a noticeable share of the limit.
        left = float(time_limit) - (time.perf_counter() - start)
        model.setOptionValue("time_limit", max(0.01, left))
    if incumbent:
        first = np.zeros(len(columns))
        first[: len(incumbent)] = 1.0
        model.setSolution(len(columns), np.arange(len(columns), dtype=np.int32), first)
    model.run()
    status = model.getModelStatus()
    values = np.asarray(model.getSolution().col_value, dtype=np.float64)
    if values.size != len(columns):
        return status == highspy.HighsModelStatus.kOptimal, 0.0, []
    chosen = [columns[p] for p in np.flatnonzero(values > 0.5)]
    value = float(sum(rewards[np.asarray(route) - 1].sum() for _, route in chosen))
    return status == highspy.HighsModelStatus.kOptimal, value, chosen
