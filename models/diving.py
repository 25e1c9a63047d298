"""LP diving: a plan read off the master LP, one committed route at a time.

Branch-and-price's classic primal heuristic (see Sadykov, Vanderbeck, Pessoa, Tahiri & Uchoa
2019, "Primal heuristics for branch and price: the assets of diving methods"). From a master
LP optimum, :func:`dive` commits the elementary route of the largest LP value: its UAV and its
targets leave the problem. Column generation then solves the LP of what is left (heuristic
pricing, and an exact round whenever that finds nothing), and the next route is committed, until
one route is left: the most rewarding column the residual allows.

On Chao's long-route instances the local searches stall on plans well below the best-known
values (p4.2.h: the ALNS ends at 821 from seeds 0 and 1 over 20 000 iterations; the optimum
is 835), while the LP's routes already lie near better plans (p4.2.k at 60 s: the dive when
the polish is due, 15 s in, the root's column generation far from converged, gives 1 022,
the best-known value, in 6 s, where the ALNS gave 994; development runs of ``etop.solve``).

A dive is a heuristic: it never touches a bound. Its column generation runs on a node made for
it (:class:`.branching.Node`: the committed routes' targets forbidden, their UAVs removed), so
every route it prices is a valid column of the root too, and stays in the master.
"""

from __future__ import annotations

import math
import time
from typing import Protocol

import numpy as np

from etop.packing import solve_packing

from .branching import FRACTIONAL, Node
from .master import Column, LPSolution, RouteMaster

#: Most LP solves of a dive's column generation on one residual problem (the dive's only limit
#: without a time limit, so that the solver stays deterministic).
DIVE_ITERATIONS = 60
#: HiGHS nodes and seconds of the set-packing MIP that picks the routes of a dive the clock
#: stopped with more than one route left (without presolve: it ignores the clock).
DIVE_PACKING_NODES = 500
DIVE_PACKING_SECONDS = 1.0


class DiveSearch(Protocol):
    """What a dive uses of the search (:class:`.branch_price.BranchAndPrice`)."""

    master: RouteMaster

    def set_master_to(self, node: Node) -> None:
        """The master's rows and enabled columns as ``node`` decides them."""

    def guiding_lp(self, node: Node, deadline: float, iterations: int) -> LPSolution | None:
        """The LP of ``node`` by column generation that keeps no bound (at most
        ``iterations`` LP solves, until ``deadline``); None when there was no time for one."""


def dive(search: DiveSearch, root: Node, lp: LPSolution, deadline: float) -> list[Column]:
    """The routes of a plan from the master LP optimum ``lp`` of node ``root`` (see the module
    docstring), as (class, route) columns.

    ``deadline`` is a ``time.perf_counter()`` value (``math.inf``: iteration limits only);
    each residual problem gets an equal share of the time left. With one route left, the
    most rewarding column the residual allows is that route; when the dive stops earlier
    (the clock, or no elementary column in the LP), a set-packing MIP of at most
    :data:`DIVE_PACKING_SECONDS` picks the rest. The master is left set to ``root``, with
    the columns the dive priced added to it. The plan is not judged here: it goes to the
    incumbent, which asks the evaluator.
    """
    node = root.child(math.inf)
    committed: list[Column] = []
    master = search.master
    while lp is not None and node.class_upper.sum() >= 2 and time.perf_counter() < deadline:
        column = _largest_elementary(lp, master.elementary)
        if column is None:
            break
        cls, route = master.columns[column]
        committed.append((cls, route))
        node.class_upper[cls] -= 1
        node.class_lower[cls] = max(0.0, node.class_lower[cls] - 1)
        node.forbidden[:, list(route)] = True
        node.served[np.asarray(route) - 1] = False  # (the committed route serves them)
        share = (deadline - time.perf_counter()) / node.class_upper.sum()
        lp = search.guiding_lp(node, time.perf_counter() + share, DIVE_ITERATIONS)
    search.set_master_to(root)
    allowed = node.allows(master.columns, master.visits, master.arcs)
    pool = [master.columns[p] for p in np.flatnonzero(allowed)
            if master.elementary[p] and not master.retired[p]]
    if node.class_upper.sum() == 1:
        last = int(np.flatnonzero(node.class_upper)[0])
        mine = [route for cls, route in pool if cls == last]
        if not mine:
            return committed
        return [*committed, (last, max(mine, key=master.route_reward))]
    seconds = None
    if math.isfinite(deadline):
        seconds = max(0.01, min(DIVE_PACKING_SECONDS, deadline - time.perf_counter()))
    _, _, chosen = solve_packing(master.rewards, [int(u) for u in node.class_upper], pool,
                                 time_limit=seconds, max_nodes=DIVE_PACKING_NODES,
                                 presolve=False)
    return committed + chosen


def _largest_elementary(lp: LPSolution, elementary: list[bool]) -> int | None:
    """The elementary column of the largest LP value (the first of equals), None if none
    has a positive one."""
    for p in np.argsort(-lp.z, kind="stable"):
        if lp.z[p] <= FRACTIONAL:
            return None
        if elementary[p]:
            return int(p)
    return None
