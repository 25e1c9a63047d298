"""OR-Tools routing model of the ETOP: a prize-collecting VRP searched by guided local search.

Model (nodes: 0 depot, 1..n targets, n+1 the end node):

* one vehicle per UAV, all starting at the depot and ending at node n+1: the instance's end
  point when it has one (classic TOP), else a dummy end reached at zero time (open routes);
* a time dimension with one transit matrix per vehicle: leg distance / that UAV's speed + the
  service time of the target arrived at, in integer ticks (``resolution`` ticks per T_max).
  Each scaled leg is rounded **up** and the capacity T_max **down**, so a route the model
  accepts is within T_max in exact arithmetic (the evaluator confirms);
* one disjunction per target with penalty = reward (in ``REWARD_TICKS`` per reward unit), so the
  objective is the dropped reward;
* an arc cost of scaled distance as a tie-break: without it guided local search barely moves.
  It is scaled so that the arc cost of any whole plan stays below one reward unit (1 for
  integer rewards, else the smallest reward), so it never outweighs collecting a target.

The default first solution, ``ALL_UNPERFORMED`` (start with every target dropped and let GLS
insert), was picked by ``benchmarks/ortools_strategies.py`` (results/ortools_strategies.txt):
at 1 s it had the highest total reward on the small suite and was best on 7 of 10 instances;
on medium the strategies were within 0.3 % of each other, except BEST_INSERTION, whose first
solution alone can exceed the time limit there (no plan).

Reproducibility: the search has no random seed (``seed`` is unused), but a wall-clock time limit
stops it at a machine-dependent point, so the solver is registered as non-deterministic. Set
``solution_limit`` to stop after that many solutions instead: with a generous time limit the
run is then reproducible.
"""

from __future__ import annotations

import math
import time

import numpy as np
from ortools.constraint_solver import pywrapcp, routing_enums_pb2

from etop.errors import EtopError
from etop.evaluate import evaluate
from etop.instance import Instance
from etop.result import FEASIBLE, NO_SOLUTION, TIME_LIMIT, Result
from etop.solvers import Param, Solver

#: Objective ticks per reward unit (the disjunction penalties).
REWARD_TICKS = 10**6
#: Time limit when the caller gives none, seconds (GLS gains little after ~1 s on small).
DEFAULT_TIME_LIMIT = 1.0
#: Most entries of the (n+2) x (n+2) matrices (one per speed class and the arc costs) a model
#: may hold: OR-Tools takes them as Python lists of lists, about 50 bytes and 0.1 us an entry.
MAX_MATRIX_ENTRIES = 20_000_000


def matrix_entries(n: int, classes: int) -> int:
    """Entries of the matrices a model of n targets and ``classes`` speed classes registers."""
    return (classes + 1) * (n + 2) ** 2


def max_targets(classes: int) -> int:
    """The largest n whose matrices stay within :data:`MAX_MATRIX_ENTRIES`."""
    return math.isqrt(MAX_MATRIX_ENTRIES // (classes + 1)) - 2

FIRST_SOLUTION = ("ALL_UNPERFORMED", "BEST_INSERTION", "PARALLEL_CHEAPEST_INSERTION",
                  "PATH_CHEAPEST_ARC", "LOCAL_CHEAPEST_INSERTION", "SAVINGS", "AUTOMATIC")
METAHEURISTICS = ("GUIDED_LOCAL_SEARCH", "SIMULATED_ANNEALING", "TABU_SEARCH",
                  "GREEDY_DESCENT", "AUTOMATIC")


def time_ticks(instance: Instance, resolution: int) -> tuple[np.ndarray, int]:
    """Integer transit ticks (C, n+2, n+2), one matrix per speed class, and the capacity,
    rounded so ticks never undercount.

    ``ticks[c, i, j]`` covers the leg i -> j at class c's speed (UAV k flies class
    ``instance.uav_class[k]``) plus the service at j; arcs into node n+1 (the end) carry the
    last leg when the instance has an end point, else zero; the empty route 0 -> n+1, arcs out
    of n+1 and arcs into the depot cost zero.
    """
    n = instance.n
    scale = resolution / instance.tmax
    size = n + 2
    dist = np.zeros((size, size))
    dist[: n + 1, : n + 1] = instance.dist[: n + 1, : n + 1]
    if instance.end is not None:
        dist[: n + 1, n + 1] = instance.dist[: n + 1, n + 1]
    service = np.concatenate([[0.0], instance.service, [0.0]])
    ticks = np.empty((instance.class_speeds.size, size, size), dtype=np.int64)
    legs = np.empty((size, size))
    for c, speed in enumerate(instance.class_speeds):
        # In place, one class at a time: on thousands of targets the temporaries of a
        # whole-array expression cost more time than the arithmetic.
        np.divide(dist, speed, out=legs)
        legs += service[None, :]
        legs[:, 0] = 0.0
        legs[n + 1, :] = 0.0
        legs[0, n + 1] = 0.0  # an unused UAV flies nothing, even with an end point
        legs *= scale
        np.ceil(legs, out=legs)
        ticks[c] = legs
    return ticks, int(math.floor(instance.tmax * scale))


def arc_costs(instance: Instance) -> np.ndarray:
    """Integer tie-break costs (n+2, n+2): scaled distance whose total over any plan stays
    below one reward unit in objective ticks (see the module doc)."""
    n = instance.n
    size = n + 2
    dist = np.zeros((size, size))
    dist[: n + 1, : n + 1] = instance.dist[: n + 1, : n + 1]
    if instance.end is not None:
        dist[: n + 1, n + 1] = instance.dist[: n + 1, n + 1]
    positive = instance.reward[instance.reward > 0]
    unit = 1.0 if instance.has_integer_rewards or positive.size == 0 else float(positive.min())
    longest = float(dist.max())
    if longest <= 0:
        return np.zeros((size, size), dtype=np.int64)
    # A plan has at most n + K arcs, each at most `longest`; flooring keeps the sum below.
    per_distance = (unit * REWARD_TICKS - 1) / ((n + instance.num_uavs) * longest)
    return np.floor(dist * per_distance).astype(np.int64)


def _routes(routing: pywrapcp.RoutingModel, manager: pywrapcp.RoutingIndexManager,
            num_uavs: int, value) -> list[list[int]]:
    routes = []
    for k in range(num_uavs):
        route, index = [], value(routing.NextVar(routing.Start(k)))
        while not routing.IsEnd(index):
            route.append(manager.IndexToNode(index))
            index = value(routing.NextVar(index))
        routes.append(route)
    return routes


def _unsolved(instance: Instance, start: float) -> Result:
    """The run the time limit stopped while the model was being built: the empty plan."""
    return Result.from_plan(instance, "ortools", None, TIME_LIMIT, stats={"solutions": 0},
                            seconds=time.perf_counter() - start)


def solve_ortools(instance: Instance, *, seed: int | None = None,
                  time_limit: float | None = None, first_solution: str = "ALL_UNPERFORMED",
                  metaheuristic: str = "GUIDED_LOCAL_SEARCH", resolution: int = 10**6,
                  solution_limit: int = 0) -> Result:
    """Prize-collecting routing search; see the module doc.

    ``time_limit`` in seconds (None: :data:`DEFAULT_TIME_LIMIT`); ``solution_limit`` > 0 also
    stops after that many solutions; ``resolution`` = integer time ticks per T_max. The seed is
    unused. History: ``[seconds, reward]`` at every improving solution. Status ``feasible``
    (``no_solution`` if the search found none within its limits, ``time_limit`` with the empty
    plan if building the model used up the limit). Raises EtopError, before any work, when
    the model's matrices would exceed :data:`MAX_MATRIX_ENTRIES` entries.
    """
    n, K = instance.n, instance.num_uavs
    classes = instance.class_speeds.size
    if matrix_entries(n, classes) > MAX_MATRIX_ENTRIES:
        raise EtopError(f"ortools handles at most {max_targets(classes)} targets with "
                        f"{classes} speed classes (this instance has {n}): its "
                        f"{classes + 1} (n+2)^2 matrices would pass through Python lists (some "
                        f"{matrix_entries(n, classes) * 50 / 1e9:.0f} GB)")
    start = time.perf_counter()
    limit = DEFAULT_TIME_LIMIT if time_limit is None else time_limit
    ticks, capacity = time_ticks(instance, resolution)
    manager = pywrapcp.RoutingIndexManager(n + 2, K, [0] * K, [n + 1] * K)
    routing = pywrapcp.RoutingModel(manager)
    # UAVs of one speed class share one transit matrix. Registering one is the slow part of
    # building the model, so the clock is checked after each.
    by_class = []
    for matrix in ticks:
        by_class.append(routing.RegisterTransitMatrix(matrix.tolist()))
        if time.perf_counter() - start >= limit:
            return _unsolved(instance, start)
    del ticks
    transits = [by_class[c] for c in instance.uav_class]
    routing.AddDimensionWithVehicleTransits(transits, 0, capacity, True, "time")
    routing.SetArcCostEvaluatorOfAllVehicles(
        routing.RegisterTransitMatrix(arc_costs(instance).tolist()))
    reachable = instance.reachable
    for target in range(1, n + 1):
        index = manager.NodeToIndex(target)
        routing.AddDisjunction([index], int(round(instance.reward[target - 1] * REWARD_TICKS)))
        # Pruning UAVs that cannot serve the target alone only narrows the search.
        # (SetAllowedVehiclesForIndex's Python binding rejects every list in OR-Tools 9.15.)
        for k in np.flatnonzero(~reachable[:, target - 1]):
            routing.VehicleVar(index).RemoveValue(int(k))

    history: list[list[float]] = []
    best_cost = [math.inf]

    def on_solution() -> None:
        cost = routing.CostVar().Value()
        if cost < best_cost[0]:
            best_cost[0] = cost
            routes = _routes(routing, manager, K, lambda var: var.Value())
            history.append([time.perf_counter() - start, evaluate(instance, routes).reward])

    routing.AddAtSolutionCallback(on_solution)
    parameters = pywrapcp.DefaultRoutingSearchParameters()
    parameters.first_solution_strategy = getattr(
        routing_enums_pb2.FirstSolutionStrategy, first_solution)
    parameters.local_search_metaheuristic = getattr(
        routing_enums_pb2.LocalSearchMetaheuristic, metaheuristic)
    # The search gets what building the model left of the limit.
    left = limit - (time.perf_counter() - start)
    if left <= 0:
        return _unsolved(instance, start)
    parameters.time_limit.FromMilliseconds(max(1, int(left * 1000)))
    if solution_limit:
        parameters.solution_limit = solution_limit
    solution = routing.SolveWithParameters(parameters)
    stats = {"first_solution": first_solution, "metaheuristic": metaheuristic,
             "solutions": len(history)}
    if solution is None:
        return Result.from_plan(instance, "ortools", None, NO_SOLUTION, history=history,
                                stats=stats, seconds=time.perf_counter() - start)
    routes = _routes(routing, manager, K, solution.Value)
    stats["objective"] = solution.ObjectiveValue()
    return Result.from_plan(instance, "ortools", routes, FEASIBLE, history=history, stats=stats,
                            seconds=time.perf_counter() - start)


SOLVER = Solver(
    "ortools", solve_ortools, deterministic=False,
    description="OR-Tools routing (prize-collecting VRP) with guided local search (1 s "
                "without a time limit)",
    params={
        "first_solution": Param(str, choices=FIRST_SOLUTION,
                                help="OR-Tools first-solution strategy"),
        "metaheuristic": Param(str, choices=METAHEURISTICS,
                               help="OR-Tools local-search metaheuristic"),
        "resolution": Param(int, low=100, high=10**12,
                            help="integer time ticks per T_max"),
        "solution_limit": Param(int, low=0,
                                help="stop after this many solutions (0: no limit); "
                                     "with it the run is reproducible"),
    })
