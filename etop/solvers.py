"""The solver registry: every method behind one call, found by name.

Solvers come from the ``etop.solvers`` entry-point group (the built-in ones are declared in
etop's pyproject exactly like a user's plug-in) and from :func:`register`. An entry may be

* a :class:`Solver` (parameters with a :class:`Param` spec: type and range; their defaults
  are the function's own, read from its signature),
* a plain function ``f(instance, *, seed=None, time_limit=None, **params) -> Result``; its
  keyword parameters with defaults become its parameters, typed by their defaults, or
* a class in the original benchmark's style, ``__init__(vehicle_num, vehicles_speed,
  target_num, targets, time_lim)`` and ``run() -> (task_assignment, seconds)``.

Calling a solver validates the parameters (one place, :meth:`Param.parse`: type, range, and
finite floats), runs it, and has the evaluator re-score its plan.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import inspect
import math
import random
import time
from collections.abc import Callable, Mapping
from dataclasses import KW_ONLY, dataclass, field
from importlib import metadata
from typing import Any

import numpy as np

from etop.child import ChildProcess
from etop.errors import EtopError
from etop.instance import Instance
from etop.result import ERROR, FEASIBLE, Result

ENTRY_POINT_GROUP = "etop.solvers"
#: Arguments of every solver call, never solver parameters.
RESERVED_PARAMS = ("seed", "time_limit")


@dataclass(frozen=True)
class Param:
    """A typed solver parameter: its type and its allowed range or choices.

    The default is not part of the spec: it is the default of the solver function's keyword
    parameter of the same name (see :class:`Solver`), so the two cannot disagree. ``type`` is
    ``int``, ``float``, ``bool``, ``str`` or ``object`` (any Python value, checked by the
    solver). Floats must be finite unless ``allow_inf``; NaN is never accepted.
    """

    type: type
    _: KW_ONLY
    low: float | None = None
    high: float | None = None
    choices: tuple | None = None
    help: str = ""
    allow_inf: bool = False

    def parse(self, name: str, value: Any, *, optional: bool = False) -> Any:
        """``value`` (a CLI string too) converted to ``type`` and checked; ``None`` (or the
        text ``none``) passes only when ``optional``. Raises EtopError naming ``name``."""
        if optional and (value is None or (isinstance(value, str) and self.type is not str
                                           and value.strip().lower() == "none")):
            return None
        if isinstance(value, str) and self.type is not str:
            value = _from_text(name, value, self.type)
        value = self._coerce(name, value)
        if self.type is float and not (math.isfinite(value)
                                       or (self.allow_inf and not math.isnan(value))):
            raise EtopError(f"parameter {name}: {value!r} is not a finite number")
        if self.choices is not None and value not in self.choices:
            raise EtopError(f"parameter {name}: {value!r} is not one of "
                            f"{', '.join(map(str, self.choices))}")
        if self.low is not None and value < self.low:
            raise EtopError(f"parameter {name}: {value!r} is below the minimum {self.low:g}")
        if self.high is not None and value > self.high:
            raise EtopError(f"parameter {name}: {value!r} is above the maximum {self.high:g}")
        return value

    def _coerce(self, name: str, value: Any) -> Any:
        """``value`` as ``type``: numpy scalars and (for floats) integers convert, bools are
        only bools."""
        if self.type is object:
            return value
        wrong = EtopError(f"parameter {name}: expected {self.type.__name__}, got {value!r}")
        if isinstance(value, bool | np.bool_) != (self.type is bool):
            raise wrong
        if self.type is bool:
            return bool(value)
        if self.type is int and isinstance(value, int | np.integer):
            return int(value)
        if self.type is float and isinstance(value, int | float | np.integer | np.floating):
            try:
                return float(value)
            except OverflowError:
                raise EtopError(f"parameter {name}: {value!r} is not a finite number") from None
        if not isinstance(value, self.type):
            raise wrong
        return value

    def describe(self, *, optional: bool = False) -> str:
        """The accepted values in a few words, e.g. ``float in [0, 1]``, ``one of A, B`` or
        ``int >= 1, or none`` (``optional``)."""
        if self.choices is not None:
            text = "one of " + ", ".join(map(str, self.choices))
        else:
            text = {bool: "true/false", str: "text", object: "a Python value (API only)"}.get(
                self.type, self.type.__name__)
            if self.low is not None and self.high is not None:
                text += f" in [{self.low:g}, {self.high:g}]"
            elif self.low is not None:
                text += f" >= {self.low:g}"
            elif self.high is not None:
                text += f" <= {self.high:g}"
        return text + ", or none" if optional and self.type is not object else text


def _from_text(name: str, text: str, kind: type) -> Any:
    if kind is object:
        raise EtopError(f"parameter {name}: takes a Python value (API only), not the text "
                        f"{text!r}")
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


def check_time_limit(seconds: object, what: str = "time limit") -> None:
    """EtopError unless ``seconds`` is None (no limit) or a finite number > 0."""
    if seconds is None:
        return
    if (isinstance(seconds, bool) or not isinstance(seconds, int | float | np.integer
                                                    | np.floating)
            or not 0 < seconds < math.inf):
        raise EtopError(f"{what} must be > 0 seconds and finite, got {seconds!r} "
                        "(leave it out for no limit)")


SolverFunction = Callable[..., Result]


@dataclass(frozen=True)
class Solver:
    """A named method: ``solver(instance, seed=..., time_limit=..., **params) -> Result``.

    Its parameters are the keyword parameters of ``function`` that have a default (apart from
    ``seed`` and ``time_limit``); the default is the function's, written once in its signature.
    ``params`` gives a :class:`Param` spec (type, range, help) for some of them; the others are
    typed by their default as for a plain function. Construction raises EtopError for a spec
    that names no such parameter or whose range refuses the function's default.

    ``deterministic`` solvers ignore the seed (a batch runs them once per instance).
    ``warm_up``, if given, is called once per process before the first run, outside the run's
    clock and time limit: it lets a solver compile its JIT code (numba) on a tiny instance, so
    that compilation, a start-up cost like importing, never eats a run's time budget.
    A MemoryError from the method (an instance or parameters too large for the machine)
    becomes an EtopError. ``requires`` names optional modules the method needs (with
    ``install``, how to get them); :meth:`missing` tells which are absent.
    """

    name: str
    function: SolverFunction
    params: Mapping[str, Param] = field(default_factory=dict)
    deterministic: bool = False
    description: str = ""
    warm_up: Callable[[], object] | None = None
    requires: tuple[str, ...] = ()
    install: str = ""
    #: Every parameter's default, read from ``function``'s signature.
    defaults: Mapping[str, Any] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        defaults = _signature_defaults(self.function)
        for name in self.params:
            if name in RESERVED_PARAMS:
                raise EtopError(f"solver {self.name!r}: {name!r} is not a parameter: every "
                                "solver takes it as its own argument")
            if name not in defaults:
                raise EtopError(f"solver {self.name!r}: parameter {name!r} is not a keyword "
                                "parameter with a default of its function")
        specs = {name: self.params.get(name, _param_for(default))
                 for name, default in defaults.items()}
        for name, spec in specs.items():
            spec.parse(name, defaults[name], optional=defaults[name] is None)
        object.__setattr__(self, "params", specs)
        object.__setattr__(self, "defaults", defaults)

    def missing(self) -> list[str]:
        """The modules of ``requires`` that cannot be imported here."""
        return [module for module in self.requires if importlib.util.find_spec(module) is None]

    def check_available(self) -> None:
        """EtopError naming what to install when a required module is missing."""
        if missing := self.missing():
            how = f": {self.install}" if self.install else ""
            raise EtopError(f"method {self.name!r} needs {', '.join(missing)}{how}")

    def validate(self, params: Mapping[str, Any]) -> dict[str, Any]:
        """Defaults filled in, every value parsed and checked; unknown names raise."""
        for name in RESERVED_PARAMS:
            if name in params:
                raise EtopError(f"{name} is not a solver parameter: it is its own argument "
                                f"of every solver (--{name.replace('_', '-')} on the command "
                                "line)")
        unknown = sorted(set(params) - set(self.params))
        if unknown:
            known = ", ".join(self.params) or "none"
            raise EtopError(f"solver {self.name!r} has no parameter {unknown[0]!r} "
                            f"(its parameters: {known})")
        return {name: spec.parse(name, params.get(name, self.defaults[name]),
                                 optional=self.defaults[name] is None)
                for name, spec in self.params.items()}

    def prepare(self) -> None:
        """Run ``warm_up`` if this process has not yet (a method that calls another through
        the registry calls this first, so that the other's compilation stays outside its own
        clock)."""
        if self.warm_up is not None and self.warm_up not in _warmed_up:
            self.warm_up()
            _warmed_up.add(self.warm_up)

    def __call__(self, instance: Instance, *, seed: int | None = None,
                 time_limit: float | None = None, **params: Any) -> Result:
        check_time_limit(time_limit)
        check_seed(seed)
        values = self.validate(params)
        self.check_available()
        self.prepare()
        start = time.perf_counter()
        try:
            result = self.function(instance, seed=seed, time_limit=time_limit, **values)
        except SystemError as exc:
            # Compiled code that reads the clock in numba's object mode turns the exception a
            # signal handler raised meanwhile (Ctrl-C's KeyboardInterrupt, SIGTERM's) into a
            # SystemError: the signal must still stop the caller, not become a failed run.
            signal = exc.__cause__
            if isinstance(signal, BaseException) and not isinstance(signal, Exception):
                raise signal from None
            raise
        except MemoryError as exc:
            # An allocation this machine refused: the instance or the parameters are too large
            # for it, which only the caller can change.
            raise EtopError(f"solver {self.name!r} ran out of memory on {instance.name!r} "
                            f"({exc or 'MemoryError'}); use smaller parameters or instance"
                            ) from None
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


def solve_in_child(instance: Instance, method: str, *, time_limit: float,
                   seed: int | None = None, **params: Any) -> ChildProcess:
    """:func:`solve` in a child process while the caller goes on (on another core): the
    child's ``answer()`` is the Result, or None when it was killed, :data:`etop.child.GRACE`
    after ``time_limit`` seconds from now; RuntimeError from ``answer()`` when the child
    failed. The child finds ``method`` among the entry points only: a method
    :func:`register` ed in this process alone raises EtopError (and one registered here
    under an entry point's name runs as the entry point's)."""
    if method not in _entry_points():
        raise EtopError(f"method {method!r} is not an entry point of {ENTRY_POINT_GROUP!r}: "
                        "a child process cannot find it")
    return ChildProcess("etop.solvers:_solve_for_parent", (instance, method, seed, params),
                        time_limit)


def _solve_for_parent(argument: tuple, seconds: float) -> Result:
    """The child's side of :func:`solve_in_child`."""
    instance, method, seed, params = argument
    return solve(instance, method, seed=seed, time_limit=seconds, **params)


# ---- adapters ----------------------------------------------------------------------------
def as_solver(name: str, obj: Any, *, params: Mapping[str, Param] | None = None,
              deterministic: bool = False, description: str = "") -> Solver:
    if isinstance(obj, Solver):
        return obj if obj.name == name else dataclasses.replace(obj, name=name)
    if inspect.isclass(obj) and callable(getattr(obj, "run", None)):
        return original_style(name, obj)
    if callable(obj):
        return Solver(name, obj, params or {}, deterministic,
                      description or (inspect.getdoc(obj) or "").split("\n")[0])
    raise EtopError(f"solver {name!r} is neither a Solver, a function nor a class with run()")


def _signature_defaults(function: Callable) -> dict[str, Any]:
    """The defaults of ``function``'s parameters that have one, apart from seed and
    time_limit (``*args`` and ``**kwargs`` are no solver parameters)."""
    return {parameter.name: parameter.default
            for parameter in inspect.signature(function).parameters.values()
            if parameter.name not in RESERVED_PARAMS
            and parameter.default is not inspect.Parameter.empty
            and parameter.kind in (parameter.POSITIONAL_OR_KEYWORD, parameter.KEYWORD_ONLY)}


def _param_for(default: Any) -> Param:
    """The spec of a parameter known only by its default: typed by it (text when None)."""
    for kind in (bool, int, float, str):  # bool first: a bool is also an int
        if isinstance(default, kind):
            return Param(kind)
    return Param(str if default is None else object)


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
