"""etop: proven optima, bounds and heuristics for the extended Team Orienteering Problem.

Data flows one way: :class:`Instance` -> a solver (:func:`solve`) -> :class:`Plan` ->
:func:`evaluate` -> :class:`Result` -> report.
"""

from pathlib import Path as _Path

from etop import chao
from etop.batch import run_batch
from etop.errors import EtopError, InfeasiblePlanError
from etop.evaluate import Evaluation, Violation, evaluate, evaluate_strict, route_time
from etop.generator import SCALES, generate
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
from etop.suites import SUITES, resolve_instance, suite, suite_instance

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
    "chao",
    "evaluate",
    "evaluate_strict",
    "generate",
    "get_solver",
    "load_instance",
    "load_plan",
    "read_chao",
    "register",
    "resolve_instance",
    "route_time",
    "run_batch",
    "save_instance",
    "save_plan",
    "solve",
    "solvers",
    "suite",
    "suite_instance",
]

# Python started in a source checkout puts the checkout's etop/ ahead of the installed
# package, whose etop.models and etop.heuristics live in models/ and heuristics/ beside etop/
# (pyproject's package-dir). Let the checkout resolve them the same way.
_checkout = _Path(__file__).resolve().parent.parent
if (_checkout / "pyproject.toml").is_file() and (_checkout / "models" / "__init__.py").is_file():
    __path__.append(str(_checkout))
