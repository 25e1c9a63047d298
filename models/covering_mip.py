"""Can ``k`` routes serve every target? A branch-and-cut answer where Held-Karp's is too weak.

:mod:`.covering`'s Held-Karp bound compares a relaxation of the routes' total distance with
what the UAVs can fly; where the shortest ``k`` routes that visit every target come within
that budget it cannot decide, even when T_max makes every such set of routes infeasible.
Chao's p4.2.s is one: its shortest 2-route cover is 229.77 long and the two UAVs fly 230,
but no such cover keeps both routes within T_max = 115.

The test here is a HiGHS MIP over the edges (depot - target, target - target, target - end;
for open routes the last leg costs 0): the depot and the end have ``k`` edges, every target
2, and the total distance is minimised; an optimum above the budget of
:func:`.covering.route_budget` decides the question. Its integer solutions are checked and
cut off in a loop:

* what is not a route from the depot to the end gets a cut: a set of targets alone (a
  cycle) has at least 2 edges leaving it, a set with the depot or with the end but not
  both (a walk from the depot back to it, or from the end) at least ``k`` (each route
  crosses its border);
* an *infeasible segment*, consecutive targets ``v_i .. v_j`` of a route whose time at the
  fastest speed (legs and service) with the direct legs from the depot to one of its ends and
  from the other to the end point exceeds T_max in both directions, gets the cut "not all of
  its edges": whatever comes before and after takes at least those direct legs (distances obey
  the triangle inequality), so no UAV can fly a route that holds it. A segment that holds
  the route's edge from the depot (or to the end) is flown in that direction only, so one
  direction must exceed T_max (a whole route: its own time).

The undirected model has half the variables of the one over arcs and a stronger relaxation:
it decides p4.2.s in 11 s where the directed one took 45 s (development runs). An optimum
within the budget with no cut to add is ``k`` routes, each within T_max at the fastest speed;
when the UAVs can fly them (each route to a UAV fast enough, checked by sorting), they are a
plan that serves every target.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import highspy
import numpy as np

from etop.instance import Instance
from etop.plan import Plan

from .master import set_time_limit

#: Instances with more targets are not tried: the model has one variable per pair.
MAX_TARGETS = 150
#: Infeasible-segment cuts added per route and round at most.
SEGMENT_CUTS = 20
#: An optimum excludes its number of routes only when HiGHS' dual bound exceeds the budget
#: by this share of it: the costs are scaled to at most 1 and the absolute gap is 0, yet
#: HiGHS' own tolerances are absolute (on coordinates near 1e-5 a reported optimum came out
#: above the budget while a cover within it existed).
BUDGET_MARGIN = 1e-6


@dataclass
class CoveringAnswer:
    """``excluded``: no ``routes`` routes serve every target; ``plan``: a plan whose routes
    do; neither when the deadline came first or the routes found fit no assignment to the
    UAVs."""

    excluded: bool = False
    plan: Plan | None = None


class _EdgeModel:
    """The MIP of the module docstring for ``routes`` routes over ``targets`` (ids); local
    vertices: 0 the depot, 1..n the targets, n+1 the end."""

    def __init__(self, instance: Instance, targets: np.ndarray, routes: int,
                 budget: float) -> None:
        n = targets.size
        self.instance, self.targets, self.routes, self.budget = instance, targets, routes, budget
        self.end = n + 1
        ids = np.concatenate([[0], targets])
        last = (instance.dist[targets, instance.n + 1] if instance.end is not None
                else np.zeros(n))
        first, second = np.triu_indices(n, k=1)
        local = np.arange(1, n + 1)
        self.u = np.concatenate([np.zeros(n, dtype=np.int64), first + 1, local])
        self.v = np.concatenate([local, second + 1, np.full(n, self.end)])
        self.cost = np.concatenate([instance.dist[0, targets],
                                    instance.dist[ids[first + 1], ids[second + 1]], last])
        self.edge = {(int(a), int(b)): e for e, (a, b) in enumerate(zip(self.u, self.v,
                                                                          strict=True))}
        self.vmax = float(np.max(instance.speeds))
        self.service = np.concatenate([[0.0], np.asarray(instance.service)[targets - 1], [0.0]])
        self.from_depot = np.concatenate([[0.0], instance.dist[0, targets], [0.0]])
        self.to_end = np.concatenate([[0.0], last, [0.0]])
        edges = self.cost.size
        self.scale = 1.0 / max(float(self.cost.max()), np.finfo(float).tiny)
        model = highspy.Highs()
        model.setOptionValue("output_flag", False)
        model.setOptionValue("threads", 1)
        model.setOptionValue("mip_rel_gap", 0.0)
        model.setOptionValue("mip_abs_gap", 0.0)
        model.addVars(edges, np.zeros(edges), np.ones(edges))
        every = np.arange(edges, dtype=np.int32)
        model.changeColsCost(edges, every, self.cost * self.scale)
        model.changeColsIntegrality(edges, every,
                                    np.full(edges, highspy.HighsVarType.kInteger))
        self.model = model
        for vertex, degree in [(0, routes), (self.end, routes)] + [(t, 2) for t in local]:
            self._row(np.flatnonzero((self.u == vertex) | (self.v == vertex)), degree, degree)

    def _row(self, edges, lower: float, upper: float) -> None:
        edges = np.asarray(edges, dtype=np.int32)
        self.model.addRow(lower, upper, edges.size, edges, np.ones(edges.size))

    def _between(self, a: int, b: int) -> int:
        return self.edge[(a, b) if a < b else (b, a)]

    def solve(self, seconds: float) -> np.ndarray | None | bool:
        """The used edges of an optimum; False when the MIP is infeasible or its dual bound
        exceeds the budget (by :data:`BUDGET_MARGIN`); None when the time ran out (or HiGHS
        ended otherwise)."""
        set_time_limit(self.model, seconds)
        self.model.run()
        status = self.model.getModelStatus()
        if status == highspy.HighsModelStatus.kInfeasible:
            return False
        if status != highspy.HighsModelStatus.kOptimal:
            return None
        dual_bound = self.model.getInfo().mip_dual_bound / self.scale
        if dual_bound > self.budget + BUDGET_MARGIN * abs(self.budget):
            return False
        return np.flatnonzero(np.array(self.model.getSolution().col_value) > 0.5)

    def cut_off(self, used: np.ndarray) -> list[list[int]] | None:
        """Add the cuts the solution ``used`` violates; None when there are none, and then
        its routes as lists of local targets (from the depot's side)."""
        neighbours: dict[int, list[int]] = {v: [] for v in range(self.end + 1)}
        for e in used:
            neighbours[int(self.u[e])].append(int(self.v[e]))
            neighbours[int(self.v[e])].append(int(self.u[e]))
        cut = False
        unseen = set(range(1, self.end))
        paths = []
        for start in neighbours[0]:  # the walks from the depot: routes, or back to it
            if start not in unseen:
                continue  # (the other end of a walk back to the depot)
            walk, previous = [start], 0
            while True:
                following = next(w for w in neighbours[walk[-1]] if w != previous)
                if following in (0, self.end):
                    break
                previous = walk[-1]
                walk.append(following)
            unseen -= set(walk)
            if following == self.end:
                paths.append(walk)
            else:
                self._cut_leaving({0, *walk}, self.routes)
                cut = True
        while unseen:  # what no route reaches: cycles, or walks from the end back to it
            part, stack = set(), [unseen.pop()]
            while stack:
                vertex = stack.pop()
                if vertex not in part:
                    part.add(vertex)
                    stack.extend(w for w in neighbours[vertex] if w != self.end)
            unseen -= part
            if any(self.end in neighbours[v] for v in part):
                self._cut_leaving({self.end, *part}, self.routes)
            else:
                self._cut_leaving(part, 2)
            cut = True
        if cut:
            return None
        for path in paths:
            for edges in self._infeasible_segments(path):
                self._row(edges, -highspy.kHighsInf, len(edges) - 1)
                cut = True
        return None if cut else paths

    def _cut_leaving(self, part: set[int], least: int) -> None:
        """The cut: at least ``least`` used edges leave ``part``."""
        crossing = np.isin(self.u, list(part)) != np.isin(self.v, list(part))
        self._row(np.flatnonzero(crossing), least, highspy.kHighsInf)

    def _infeasible_segments(self, path: list[int]) -> list[list[int]]:
        """The edges of each minimal infeasible segment of the route ``path`` (local targets
        from the depot's side; see the module docstring), at most :data:`SEGMENT_CUTS`. A
        segment may hold the route's edge from the depot or to the end: it is then flown in
        that direction only."""
        # (the evaluator's limit, plus its tolerance again: this sum's order is not its own)
        limit = self.instance.max_route_time + self.instance.tolerance
        stops = [0, *path, self.end]
        found: list[tuple[int, int]] = []
        for i in range(len(stops) - 2):  # (a segment that starts at the last target: none)
            inner = self.service[stops[i]]
            for j in range(i + 1, len(stops)):
                inner += self.cost[self._between(stops[j - 1], stops[j])] / self.vmax
                inner += self.service[stops[j]]
                forward = (self.from_depot[stops[i]] if i else 0.0) + (
                    self.to_end[stops[j]] if j < len(stops) - 1 else 0.0)
                backward = (math.inf if i == 0 or j == len(stops) - 1
                            else self.from_depot[stops[j]] + self.to_end[stops[i]])
                if inner + min(forward, backward) / self.vmax > limit:
                    # both directions only grow with the segment (triangle inequality), so
                    # the end j grows with i: the segment before ends at j at most, and
                    # holds this one when it ends at j too
                    if found and found[-1][1] == j:
                        found.pop()
                    found.append((i, j))
                    break
        return [[self._between(stops[q], stops[q + 1]) for q in range(i, j)]
                for i, j in found[:SEGMENT_CUTS]]

    def plan(self, paths: list[list[int]]) -> Plan | None:
        """The routes ``paths`` as a plan, each flown from the depot's
        side, the most demanding to the fastest UAV; None when a route is too slow for the
        UAV it would get."""
        instance = self.instance
        travel = []
        for path in paths:
            legs = self.from_depot[path[0]] + self.to_end[path[-1]] + sum(
                self.cost[self._between(path[q], path[q + 1])] for q in range(len(path) - 1))
            travel.append((legs, float(self.service[path].sum())))
        # the speed each route needs; a faster UAV flies any route a slower one can
        need = [legs / max(instance.build_limit - service, 1e-12) for legs, service in travel]
        fastest = sorted(range(instance.num_uavs), key=lambda u: -instance.speeds[u])
        plan: list[tuple[int, ...]] = [() for _ in range(instance.num_uavs)]
        for r, uav in zip(sorted(range(len(paths)), key=lambda r: -need[r]), fastest,
                          strict=False):
            legs, service = travel[r]
            if legs / instance.speeds[uav] + service > instance.build_limit:
                return None
            plan[uav] = tuple(int(self.targets[v - 1]) for v in paths[r])
        return Plan(plan)


def cover_with_routes(instance: Instance, targets: np.ndarray, routes: int, budget: float,
                      deadline: float) -> CoveringAnswer:
    """Whether ``routes`` routes can serve every one of ``targets`` (ids) flying at most
    ``budget`` in all (see the module docstring), decided by ``deadline`` (a
    ``time.perf_counter`` value) or not at all."""
    if targets.size > MAX_TARGETS or targets.size < routes:
        return CoveringAnswer()
    model = _EdgeModel(instance, targets, routes, budget)
    while time.perf_counter() < deadline:
        used = model.solve(deadline - time.perf_counter())
        if used is False:
            return CoveringAnswer(excluded=True)
        if used is None:
            return CoveringAnswer()
        paths = model.cut_off(used)
        if paths is not None:
            return CoveringAnswer(plan=model.plan(paths))
    return CoveringAnswer()
