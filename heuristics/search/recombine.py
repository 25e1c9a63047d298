"""Route recombination: the best plan that can be packed from routes the search has seen.

Every candidate's routes enter a pool (one entry per target set, the shortest ordering
kept; at most POOL_LIMIT entries). At a few points of the run a set-packing MIP over the pool
(:func:`etop.packing.solve_packing`, HiGHS) picks at most ``m_c`` routes of each class with
every target at most once and the most reward; a route found for one class is offered to
every class fast enough to fly it within T_max. The incumbent's routes (as its UAVs fly
them) are added first and handed to HiGHS as its first solution, so the MIP never ends below
the incumbent, whatever its time limit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from etop.packing import Column, plan_columns, solve_packing

from . import kernels
from .state import SearchData, SearchState

#: Most routes kept in the pool; later routes are not added once it is full.
POOL_LIMIT = 30_000


@dataclass
class RoutePool:
    """Routes by target set (the shortest order seen) with their flown distance and service
    time."""

    data: SearchData
    #: Progress points (shares of the run's budget) at which to recombine.
    at: Sequence[float] = (0.25, 0.5, 0.75, 0.9)
    routes: dict[bytes, tuple[float, float, tuple[int, ...]]] = field(default_factory=dict)
    done: int = 0
    #: Share of its limit the next MIP of this run gets: halved after a MIP that ran out of
    #: time and found nothing better, never raised again (later pools are larger still; on
    #: xl and xxl instances such MIPs took 4 x 10 % of a 5 s run and never found a better
    #: plan).
    share: float = 1.0

    def collect(self, state: SearchState, *, always: bool = False) -> None:
        """Add the routes of ``state`` (a feasible plan) to the pool; once the pool is full,
        only when ``always``."""
        if len(self.routes) >= POOL_LIMIT and not always:
            return
        data = self.data
        for k in range(state.lengths.size):
            length = int(state.lengths[k])
            if length == 0:
                continue
            route = state.routes[k, :length]
            key = np.sort(route).tobytes()  # the flown distance does not depend on the class
            flown = kernels.route_length(data.dist, route, length, data.end)
            known = self.routes.get(key)
            if known is None or flown < known[0]:
                self.routes[key] = (flown, float(data.service[route].sum()),
                                    tuple(int(t) for t in route))

    def due(self, progress: float) -> bool:
        return self.done < len(self.at) and progress >= self.at[self.done]

    def columns(self) -> list[Column]:
        """(class, route) for every pooled route and every class that can fly it."""
        speeds = self.data.class_speeds
        columns = []
        for flown, service, route in self.routes.values():
            for c in np.flatnonzero(flown / speeds + service <= self.data.limit):
                columns.append((int(c), route))
        return columns

    def recombine(self, best: SearchState, seconds: float | None) -> SearchState | None:
        """The packed plan if it beats ``best`` (MIP limited to ``share * seconds``), else
        None."""
        self.done += 1
        self.collect(best, always=True)
        data = self.data
        copies = np.bincount(data.uav_class, minlength=data.class_speeds.size)
        proven, value, chosen = solve_packing(
            data.reward[1 : data.num_targets + 1], copies, self.columns(),
            time_limit=None if seconds is None else self.share * seconds, presolve=False,
            incumbent=plan_columns(best.plan(), data.uav_class))
        if value <= best.reward + kernels.EPSILON:
            if not proven:
                self.share /= 2
            return None
        free = [list(np.flatnonzero(data.uav_class == c)) for c in range(copies.size)]
        routes: list[list[int]] = [[] for _ in range(data.num_uavs)]
        for c, route in chosen:
            routes[free[c].pop(0)] = list(route)
        return SearchState.from_routes(data, routes)
