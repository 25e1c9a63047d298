"""The search's view of an instance (:class:`SearchData`) and of a plan (:class:`SearchState`).

Vertex ids are the instance's: 0 the depot, 1..n the targets, n + 1 the end point if any.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from etop.instance import Instance
from etop.plan import Plan

from . import kernels

#: Nearest targets kept per vertex for the granular neighbourhoods.
NEIGHBOURS = 16


@dataclass(frozen=True)
class SearchData:
    """Arrays the compiled operators read; built once per run by :meth:`from_instance`.

    ``dist`` (V, V) distances; ``speeds`` (K,); ``service``/``reward`` (V,) with 0 for the
    depot and the end point; ``end`` the end vertex or -1; ``limit`` the largest feasible
    route time (:attr:`etop.Instance.build_limit`); ``near`` (V, G) each vertex's nearest
    targets, nearest first; ``uav_class`` (K,) each UAV's speed class, an index into
    ``class_speeds`` (classes in order of first appearance).
    """

    dist: np.ndarray
    speeds: np.ndarray
    uav_class: np.ndarray
    class_speeds: np.ndarray
    service: np.ndarray
    reward: np.ndarray
    end: int
    limit: float
    near: np.ndarray

    @classmethod
    def from_instance(cls, instance: Instance, neighbours: int = NEIGHBOURS) -> SearchData:
        n = instance.n
        dist = np.ascontiguousarray(instance.dist)
        if n > 1:
            count = min(neighbours, n - 1)
            # a k-d tree finds every vertex's nearest targets in O(V log n), where sorting
            # the rows of the distance matrix takes O(V n)
            tree = cKDTree(instance.points[1 : n + 1])
            _, found = tree.query(instance.points, k=count + 1)
            found = np.asarray(found, dtype=np.int64).reshape(len(instance.points), -1) + 1
            near = np.empty((found.shape[0], count), dtype=np.int64)
            for v in range(found.shape[0]):
                row = found[v][found[v] != v]  # a target is not its own neighbour
                near[v] = row[:count]
        else:
            near = np.ones((dist.shape[0], 1), dtype=np.int64)
        return cls(dist=dist, speeds=np.ascontiguousarray(instance.speeds, dtype=np.float64),
                   uav_class=np.ascontiguousarray(instance.uav_class, dtype=np.int64),
                   class_speeds=np.array(instance.class_speeds),
                   service=np.ascontiguousarray(instance.service_with_depot),
                   reward=np.ascontiguousarray(instance.reward_with_depot),
                   end=n + 1 if instance.end is not None else -1,
                   limit=instance.build_limit, near=near)

    @property
    def num_uavs(self) -> int:
        return int(self.speeds.size)

    @property
    def num_targets(self) -> int:
        return int(self.reward.size - 1 - (self.end >= 0))


class SearchState:
    """A plan in array form (see :mod:`.kernels`); ``copy`` is cheap, operators work in place.

    ``reward`` and ``total_time`` are recomputed by :meth:`refresh` after a change.
    ``touched`` (K,) marks the routes the local search must look at: all of a new state's,
    those that differ from the state it was derived from (:meth:`touch_changes`).
    """

    __slots__ = ("routes", "lengths", "times", "owner", "reward", "total_time", "touched")

    def __init__(self, routes: np.ndarray, lengths: np.ndarray, times: np.ndarray,
                 owner: np.ndarray, reward: float = 0.0, total_time: float = 0.0,
                 touched: np.ndarray | None = None) -> None:
        self.routes, self.lengths, self.times, self.owner = routes, lengths, times, owner
        self.reward, self.total_time = reward, total_time
        self.touched = np.ones(lengths.size, dtype=bool) if touched is None else touched

    @classmethod
    def from_routes(cls, data: SearchData, routes: Plan | list) -> SearchState:
        """The state of a plan (target ids 1..n per UAV); the caller vouches for its validity."""
        K, n = data.num_uavs, data.num_targets
        state = cls(np.zeros((K, max(n, 1)), dtype=np.int64), np.zeros(K, dtype=np.int64),
                    np.zeros(K), np.full(data.reward.size, -1, dtype=np.int64))
        state.owner[0] = -2
        if data.end >= 0:
            state.owner[data.end] = -2
        for k, route in enumerate(routes.routes if isinstance(routes, Plan) else routes):
            state.routes[k, : len(route)] = route
            state.lengths[k] = len(route)
            state.owner[np.asarray(route, dtype=np.int64)] = k
        state.refresh(data)
        return state

    def refresh(self, data: SearchData) -> SearchState:
        """Recompute route times, reward and total time from the routes."""
        kernels.all_route_times(data.dist, data.speeds, data.service, self.routes,
                                self.lengths, data.end, self.times)
        self.reward = float(data.reward[self.owner >= 0].sum())
        self.total_time = float(self.times.sum())
        return self

    def copy(self) -> SearchState:
        return SearchState(self.routes.copy(), self.lengths.copy(), self.times.copy(),
                           self.owner.copy(), self.reward, self.total_time,
                           self.touched.copy())

    def touch_changes(self, origin: SearchState) -> None:
        """Mark as touched exactly the routes that differ from ``origin``'s (entries past a
        route's length are stale and do not count)."""
        inside = np.arange(self.routes.shape[1])[None, :] < self.lengths[:, None]
        self.touched = (self.lengths != origin.lengths) | (
            (self.routes != origin.routes) & inside).any(axis=1)

    def better_than(self, other: SearchState) -> bool:
        """More reward, or as much in less total time (time is what later inserts need)."""
        if self.reward > other.reward + kernels.EPSILON:
            return True
        return (self.reward > other.reward - kernels.EPSILON
                and self.total_time < other.total_time - kernels.EPSILON)

    def plan(self) -> Plan:
        return Plan([tuple(int(t) for t in self.routes[k, : self.lengths[k]])
                     for k in range(self.lengths.size)])
