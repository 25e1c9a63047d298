"""The solver registry: every method behind one call, found by name.

Solvers come from the ``etop.solvers`` entry-point group (the built-in ones are declared in
etop's pyproject exactly like a user's plug-in) and from :func:`register`. An entry may be

* a :class:`Solver` (typed, validated parameters),
* a plain function ``f(instance, *, seed=None, time_limit=None, **params) -> Result``; its
  keyword parameters with defaults become its parameters, typed by their defaults, or
* a class in the original benchmark's style, ``__init__(vehicle_num, vehicles_speed,
  target_num, targets, time_lim)`` and ``run() -> (task_assignment, seconds)``.

Calling a solver validates the parameters, runs it, and has the evaluator re-score its plan.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import random
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any

import numpy as np

from etop.errors import EtopError
from etop.instance import Instance
from etop.result import ERROR, FEASIBLE, Result

ENTRY_POINT_GROUP = "etop.solvers"
_RESERVED = ("seed", "time_limit")


@dataclass(frozen=True)
class Param:
    """A typed solver parameter with its default and allowed range or choices."""

    type: type
    default: Any
    low: float | None = None
    high: float | None = None
    choices: tuple | None = None
    help: str = ""

    def parse(self, name: str, value: Any) -> Any:
        """Convert (from a CLI string too) and check; raises EtopError naming ``name``."""
        if isinstance(value, str) and self.type is not str:
            value = _from_text(name, value, self.type)
        if value is None and self.default is None:
            return None
        if self.type is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, self.type) or (self.type is not bool
                                                 and isinstance(value, bool)):
            raise EtopError(f"parameter {name}: expected {self.type.__name__}, got {value!r}")
        if self.choices is not None and value not in self.choices:
            raise EtopError(f"parameter {name}: {value!r} is not one of "
                            f"{', '.join(map(str, self.choices))}")
        if self.low is not None and value < self.low:
            raise EtopError(f"parameter {name}: {value!r} is below the minimum {self.low:g}")
        if self.high is not None and value > self.high:
            raise EtopError(f"parameter {name}: {value!r} is above the maximum {self.high:g}")
        return value


def _from_text(name: str, text: str, kind: type) -> Any:
    if kind is bool:
        lowered = text.lower()
        if lowered in ("1", "true", "yes", "on"):
            return True
        if lowered in ("0", "false", "no", "off"):
            return False
        raise EtopError(f"parameter {name}: {text!r} is not a boolean")
    try:
        return kind(text)
    except (TypeError, ValueError):
        raise EtopError(f"parameter {name}: {text!r} is not a valid {kind.__name__}") from None


def check_seed(seed: object) -> None:
    """EtopError unless ``seed`` is None or an integer >= 0 (what numpy's default_rng takes)."""
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)
                             or seed < 0):
        raise EtopError(f"seed must be an integer >= 0, got {seed!r}")


def check_time_limit(seconds: float | None, what: str = "time limit") -> None:
    """EtopError unless ``seconds`` is None (no limit) or a finite number > 0."""
    if seconds is not None and not 0 < seconds < math.inf:
        raise EtopError(f"{what} must be > 0 seconds and finite, got {seconds} "
                        "(leave it out for no limit)")


SolverFunction = Callable[..., Result]


@dataclass(frozen=True)
class Solver:
    """A named method: ``solver(instance, seed=..., time_limit=..., **params) -> Result``.

    ``deterministic`` solvers ignore the seed (a batch runs them once per instance).
    ``warm_up``, if given, is called once per process before the first run, outside the run's
    clock and time limit: it lets a solver compile its JIT code (numba) on a tiny instance, so
    that compilation, a start-up cost like importing, never eats a run's time budget.
    """

    name: str
    function: SolverFunction
    params: Mapping[str, Param] = field(default_factory=dict)
    deterministic: bool = False
    description: str = ""
    warm_up: Callable[[], object] | None = None

    def validate(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """Defaults filled in, every value parsed and checked; unknown names raise."""
        unknown = sorted(set(params) - set(self.params))
        if unknown:
            known = ", ".join(self.params) or "none"
            raise EtopError(f"solver {self.name!r} has no parameter {unknown[0]!r} "
                            f"(its parameters: {known})")
        return {name: spec.parse(name, params.get(name, spec.default))
                for name, spec in self.params.items()}

    def __call__(self, instance: Instance, *, seed: int | None = None,
                 time_limit: float | None = None, **params: Any) -> Result:
        check_time_limit(time_limit)
        check_seed(seed)
        values = self.validate(params)
        if self.warm_up is not None and self.warm_up not in _warmed_up:
            self.warm_up()
            _warmed_up.add(self.warm_up)
        start = time.perf_counter()
        result = self.function(instance, seed=seed, time_limit=time_limit, **values)
        elapsed = time.perf_counter() - start
        if not isinstance(result, Result):
            raise EtopError(f"solver {self.name!r} returned {type(result).__name__}, "
                            "not an etop Result")
        # The evaluator is the only judge: re-score whatever the method returned.
        checked = Result.from_plan(instance, self.name, result.routes, result.status,
                                   bound=result.bound, history=result.history,
                                   message=result.message, stats=result.stats)
        if result.status == ERROR and checked.status != ERROR:
            checked.status = ERROR
        checked.params = values
        checked.seed = seed
        checked.time_limit = time_limit
        checked.seconds = result.seconds or elapsed
        return checked


_registered: dict[str, Solver] = {}
_warmed_up: set[Callable[[], object]] = set()


def register(name: str, solver: Any, *, params: Mapping[str, Param] | None = None,
             deterministic: bool = False, description: str = "") -> Solver:
    """Register a solver under ``name`` in this process (see the module doc for the forms)."""
    wrapped = as_solver(name, solver, params=params, deterministic=deterministic,
                        description=description)
    _registered[name] = wrapped
    return wrapped


def _entry_points() -> dict[str, metadata.EntryPoint]:
    return {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}


def solvers() -> list[str]:
    """Names of every available solver: entry points and registered ones."""
    return sorted(set(_entry_points()) | set(_registered))


def get_solver(name: str) -> Solver:
    """The solver registered as ``name``; raises EtopError for an unknown or broken one."""
    if name in _registered:
        return _registered[name]
    entry = _entry_points().get(name)
    if entry is None:
        raise EtopError(f"unknown method {name!r}; available: {', '.join(solvers())}")
    try:
        loaded = entry.load()
    except Exception as exc:  # a broken plug-in must not look like an etop crash
        raise EtopError(f"method {name!r} could not be loaded from {entry.value} "
                        f"({type(exc).__name__}: {exc})") from None
    solver = as_solver(name, loaded)
    _registered[name] = solver
    return solver


def solve(instance: Instance, method: str = "greedy", *, seed: int | None = None,
          time_limit: float | None = None, **params: Any) -> Result:
    """Run the solver named ``method`` on ``instance``; see :class:`Solver`."""
    return get_solver(method)(instance, seed=seed, time_limit=time_limit, **params)


# ---- adapters ----------------------------------------------------------------------------
def as_solver(name: str, obj: Any, *, params: Mapping[str, Param] | None = None,
              deterministic: bool = False, description: str = "") -> Solver:
    if isinstance(obj, Solver):
        return obj if obj.name == name else dataclasses.replace(obj, name=name)
    if inspect.isclass(obj) and callable(getattr(obj, "run", None)):
        return original_style(name, obj)
    if callable(obj):
        inferred = params if params is not None else _params_from_signature(obj)
        return Solver(name, obj, inferred, deterministic,
                      description or (inspect.getdoc(obj) or "").split("\n")[0])
    raise EtopError(f"solver {name!r} is neither a Solver, a function nor a class with run()")


def _params_from_signature(function: Callable) -> dict[str, Param]:
    found = {}
    for parameter in inspect.signature(function).parameters.values():
        if parameter.name in _RESERVED or parameter.default is inspect.Parameter.empty:
            continue
        default = parameter.default
        found[parameter.name] = Param(type(default) if default is not None else str, default)
    return found


def original_style(name: str, cls: type) -> Solver:
    """Adapt a class written for the original benchmark.

    The class gets ``(vehicle_num, vehicles_speed, target_num, targets, time_lim)`` with
    ``targets`` the (n+1) x 4 array whose row 0 is the depot, and ``run()`` must return
    ``(task_assignment, seconds)``: one list of target ids (1..n) per UAV; a 0 (the depot) in a
    route is dropped. Such code draws from the global ``random`` and ``numpy.random`` states,
    so the adapter seeds both with the run's seed (the only way to make it reproducible).
    """

    def run_original(instance: Instance, *, seed: int | None = None,
                     time_limit: float | None = None) -> Result:
        speeds, targets, time_lim = instance.to_arrays()
        if seed is not None:
            random.seed(seed)
            np.random.seed(seed % 2**32)  # noqa: NPY002 - legacy code reads the global state
        algorithm = cls(instance.num_uavs, speeds.tolist(), instance.n, targets, time_lim)
        assignment, seconds = algorithm.run()
        routes = [[int(t) for t in route if int(t) != 0] for route in assignment]
        return Result.from_plan(instance, name, routes, FEASIBLE, seconds=float(seconds))

    return Solver(name, run_original, {}, False, cls.__doc__ or f"original-style {cls.__name__}")
