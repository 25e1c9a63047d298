"""etop: proven optima, bounds and heuristics for the extended Team Orienteering Problem.

Data flows one way: :class:`Instance` -> a solver (:func:`solve`) -> :class:`Plan` ->
:func:`evaluate` -> :class:`Result` -> report.
"""

from etop.batch import run_batch
from etop.errors import EtopError, InfeasiblePlanError
from etop.evaluate import Evaluation, Violation, evaluate, evaluate_strict, route_time
from etop.generator import SCALES, SUITES, generate, suite, suite_instance
from etop.instance import Instance
from etop.io import (
    load_instance,
    load_plan,
    read_chao,
    save_instance,
    save_plan,
)
from etop.plan import Plan
from etop.result import Result
from etop.solvers import Param, Solver, get_solver, register, solve, solvers

__all__ = [
    "SCALES",
    "SUITES",
    "EtopError",
    "Evaluation",
    "InfeasiblePlanError",
    "Instance",
    "Param",
    "Plan",
    "Result",
    "Solver",
    "Violation",
    "evaluate",
    "evaluate_strict",
    "generate",
    "get_solver",
    "load_instance",
    "load_plan",
    "read_chao",
    "register",
    "route_time",
    "run_batch",
    "save_instance",
    "save_plan",
    "solve",
    "solvers",
    "suite",
    "suite_instance",
]
