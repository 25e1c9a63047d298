"""``pyvrp``: PyVRP (a state-of-the-art open-source routing solver) as a benchmark peer, and
the exact solver's search for a plan that serves every reachable target.

The ETOP instance becomes a prize-collecting VRP: every target an optional client with its
reward as prize and its service time as service duration (with ``serve_all``, every target
some UAV can reach is a required client instead); one profile per speed class whose
durations are the class's leg times; one vehicle type per class with as many vehicles as the
class has UAVs and T_max as shift duration. Routes are open (legs back to the depot take no
time and cost nothing) unless the instance has an end point, which becomes the vehicles' end
depot.

PyVRP works in integers: times are multiplied by ``scale = TIME_RESOLUTION / T_max`` and
every leg and service time is rounded **up** while the shift is rounded down, so every plan
PyVRP accepts is feasible in real arithmetic (the evaluator re-scores it all the same).
The arc cost (PyVRP's distance) is the leg time in the instance's own units, rounded up: a
tie-break far below one unit of prize (a reward unit is worth PRIZE_SCALE).
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np

from etop.errors import EtopError
from etop.instance import Instance
from etop.result import FEASIBLE, NO_SOLUTION, TIME_LIMIT, Result
from etop.solvers import Param, Solver

#: T_max in PyVRP's integer time units.
TIME_RESOLUTION = 1_000_000
#: PyVRP prize of one unit of reward; large against the arc costs (route times in the
#: instance's units), yet small enough for PyVRP's penalty management to work.
PRIZE_SCALE = 100_000
#: Largest instance modelled: the integer matrices take 16 bytes per vertex pair and class.
MAX_TARGETS = 2000
#: Iterations of a run without a time limit.
DEFAULT_ITERATIONS = 10_000


def _pyvrp():
    """The pyvrp module, imported on first use: it is an optional extra."""
    try:
        import pyvrp
    except ImportError:
        raise EtopError("the pyvrp method needs PyVRP: pip install pyvrp") from None
    return pyvrp


def problem_data(instance: Instance, serve_all: bool = False):
    """The PyVRP ``ProblemData`` of ``instance`` (see the module docstring); ``serve_all``:
    the targets some UAV can reach are required clients."""
    pyvrp = _pyvrp()
    required = instance.reachable.any(axis=0) & serve_all
    n, has_end = instance.n, instance.end is not None
    scale = TIME_RESOLUTION / instance.tmax
    points = instance.points
    locations = [pyvrp.Location(float(x), float(y)) for x, y in points]
    depots = [pyvrp.Depot(0)] + ([pyvrp.Depot(n + 1)] if has_end else [])
    clients = [pyvrp.Client(i, service_duration=math.ceil(instance.service[i - 1] * scale),
                            prize=round(instance.reward[i - 1] * PRIZE_SCALE),
                            required=bool(required[i - 1]))
               for i in range(1, n + 1)]
    durations, costs, types = [], [], []
    for c, (speed, uavs) in enumerate(instance.speed_classes()):
        legs = instance.dist / speed
        duration = np.ceil(legs * scale).astype(np.int64)
        cost = np.ceil(legs).astype(np.int64)
        if not has_end:  # open routes: the way back is free
            duration[:, 0] = 0
            cost[:, 0] = 0
        durations.append(duration)
        costs.append(cost)
        types.append(pyvrp.VehicleType(num_available=len(uavs), start_depot=0,
                                       end_depot=1 if has_end else 0,
                                       shift_duration=math.floor(instance.tmax * scale),
                                       profile=c))
    return pyvrp.ProblemData(locations, clients, depots, types, costs, durations)


class Deadline:
    """A PyVRP stopping criterion: stop once ``time.perf_counter()`` reaches ``deadline``.

    PyVRP's own ``MaxRuntime`` starts its clock at its first call, after PyVRP's set-up
    (neighbourhoods, the first solution), which is not counted: 0.3 s on 1000 targets
    (xxl-tight-00 ran 5.3 s under a 5 s limit). A deadline fixed before the set-up counts it.
    """

    def __init__(self, deadline: float) -> None:
        self.deadline = deadline

    def __call__(self, best_cost: float) -> bool:
        return time.perf_counter() >= self.deadline


def solve_pyvrp(instance: Instance, *, seed: int | None = None,
                time_limit: float | None = None, iterations: int | None = None,
                serve_all: bool = False) -> Result:
    """Solve with PyVRP's iterated local search; ``time_limit`` in seconds covers building
    the model too. Without a limit it runs ``iterations`` (default DEFAULT_ITERATIONS).
    ``serve_all``: only a plan serving every reachable target counts; the search stops at
    the first one, and when it finds none the status is ``no_solution`` and the plan empty."""
    start = time.perf_counter()
    if instance.n > MAX_TARGETS:
        raise EtopError(f"pyvrp handles at most {MAX_TARGETS} targets (this instance has "
                        f"{instance.n})")
    pyvrp = _pyvrp()
    from pyvrp.exceptions import PenaltyBoundWarning
    from pyvrp.stop import FirstFeasible, MaxIterations, MultipleCriteria

    data = problem_data(instance, serve_all)
    criteria = []
    if time_limit is not None:
        criteria.append(Deadline(start + time_limit))
    if iterations is not None or time_limit is None:
        criteria.append(MaxIterations(DEFAULT_ITERATIONS if iterations is None else iterations))
    if serve_all:  # every plan serving them all has the same reward: the first one will do
        criteria.append(FirstFeasible())
    with warnings.catch_warnings():
        # PyVRP warns when its penalties peak, as they do where no plan serves every
        # required target; the status says so already
        warnings.simplefilter("ignore", PenaltyBoundWarning)
        result = pyvrp.solve(data, MultipleCriteria(criteria), seed=seed or 0, display=False,
                             collect_stats=False)
    classes = [list(uavs) for _, uavs in instance.speed_classes()]
    routes: list[list[int]] = [[] for _ in range(instance.num_uavs)]
    if result.best.is_feasible():
        for route in result.best.routes():
            uav = classes[route.vehicle_type()].pop(0)
            routes[uav] = [activity.idx + 1 for activity in route if activity.is_client()]
    seconds = time.perf_counter() - start
    if not result.best.is_feasible():
        status = NO_SOLUTION
    elif time_limit is not None and iterations is None and not serve_all:
        status = TIME_LIMIT  # (serve_all stops at its first plan: the limit did not stop it)
    else:
        status = FEASIBLE
    return Result.from_plan(instance, "pyvrp", routes, status, seconds=seconds,
                            stats={"iterations": int(result.num_iterations)})


SOLVER = Solver(
    "pyvrp", solve_pyvrp,
    {"iterations": Param(int, low=1, help=f"iteration limit (none: {DEFAULT_ITERATIONS} "
                                          "without a time limit)"),
     "serve_all": Param(bool, help="serve every target some UAV can reach, or return no "
                                   "plan")},
    description="PyVRP as a prize-collecting VRP (benchmark peer)",
    requires=("pyvrp",), install="pip install pyvrp",
)
