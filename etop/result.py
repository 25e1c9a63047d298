"""The result record every method returns, and its JSON form."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np

from etop.errors import EtopError
from etop.evaluate import evaluate
from etop.instance import Instance
from etop.plan import Plan, PlanLike, as_plan


class Status(StrEnum):
    """How a run ended. A ``str`` subclass: it compares equal to, and is written to JSON as,
    its value (``Status.OPTIMAL == "optimal"``)."""

    OPTIMAL = "optimal"  # the plan is proven optimal
    FEASIBLE = "feasible"  # a feasible plan, no proof (the method ended by its own rule)
    TIME_LIMIT = "time_limit"  # stopped by the time limit, with the best plan found
    NO_SOLUTION = "no_solution"  # no plan was found
    ERROR = "error"  # the method raised or returned an invalid plan; see ``message``

    @classmethod
    def parse(cls, value: object) -> Status:
        """The status named ``value``; EtopError for any other value."""
        try:
            return cls(value)
        except ValueError:
            names = ", ".join(status.value for status in cls)
            raise EtopError(f"unknown status {value!r} (one of {names})") from None


OPTIMAL = Status.OPTIMAL
FEASIBLE = Status.FEASIBLE
TIME_LIMIT = Status.TIME_LIMIT
NO_SOLUTION = Status.NO_SOLUTION
ERROR = Status.ERROR

#: A value of ``Result.stats``: JSON scalars only, so records stay flat and comparable.
StatValue = bool | int | float | str | None
Stats = dict[str, StatValue]


def check_stats(stats: Mapping[str, Any], method: str) -> Stats:
    """``stats`` as plain JSON scalars (numpy scalars converted); EtopError naming the method
    and the key of the first value that is not a scalar."""
    checked: Stats = {}
    for key, value in stats.items():
        if isinstance(value, np.generic):
            value = value.item()
        if not isinstance(key, str) or not isinstance(value, StatValue):
            raise EtopError(f"method {method!r}: stats[{key!r}] is a {type(value).__name__}, "
                            "expected a number, string, bool or None")
        checked[key] = value
    return checked


JSON_KEYS = ("instance", "method", "params", "seed", "routes", "reward", "bound", "status",
             "seconds", "history", "message")


@dataclass
class Result:
    """One run of one method on one instance.

    ``reward`` always comes from the evaluator (build results with :meth:`from_plan`).
    ``bound`` is a valid upper bound on the optimum or None. ``seconds`` is the method's own
    wall time. ``history`` holds ``[seconds, best_reward]`` pairs, one per iteration.
    ``stats`` holds method-specific figures (gap, columns, cuts, ...) and is written under
    the key ``stats`` of the JSON form. ``time_limit`` is the limit the run was given
    (seconds, None for none), so that a batch resumed with another limit reruns it.
    """

    instance: str
    method: str
    routes: list[list[int]]
    reward: float
    status: Status
    seconds: float = 0.0
    bound: float | None = None
    params: dict[str, Any] = field(default_factory=dict)
    seed: int | None = None
    history: list[list[float]] = field(default_factory=list)
    message: str = ""
    stats: Stats = field(default_factory=dict)
    time_limit: float | None = None

    def __post_init__(self) -> None:
        """Raises EtopError for an unknown status or a ``stats`` value that is not a scalar."""
        self.status = Status.parse(self.status)
        self.stats = check_stats(self.stats, self.method)

    @classmethod
    def from_plan(cls, instance: Instance, method: str, plan: PlanLike | None,
                  status: Status | str, **fields: Any) -> Result:
        """A result whose reward the evaluator computes from ``plan`` (None: empty plan).

        An infeasible plan turns the status into ``error`` with the first violation as message.
        """
        plan = Plan.empty(instance.num_uavs) if plan is None else as_plan(plan)
        evaluation = evaluate(instance, plan)
        if not evaluation.feasible:
            status = ERROR
            fields["message"] = f"invalid plan: {evaluation.violations[0].message}"
        return cls(instance=instance.name, method=method, routes=plan.as_lists(),
                   reward=evaluation.reward, status=status, **fields)

    @property
    def plan(self) -> Plan:
        return Plan(self.routes)

    @property
    def gap(self) -> float | None:
        """Relative gap ``(bound - reward) / bound`` (0 when bound is 0), or None."""
        if self.bound is None:
            return None
        return 0.0 if self.bound <= 0 else max(0.0, (self.bound - self.reward) / self.bound)

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        for key in ("reward", "bound", "seconds"):
            value = data[key]
            if isinstance(value, float) and not math.isfinite(value):
                data[key] = None
        return data

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), default=_json_default)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Result:
        missing = [key for key in JSON_KEYS if key not in data]
        if missing:
            raise EtopError(f"result record lacks {', '.join(missing)}")
        known = {key: data[key] for key in (*JSON_KEYS, "stats", "time_limit") if key in data}
        return cls(**known)


def _json_default(value: Any) -> Any:
    """numpy scalars and arrays, and plans (a ``warm_start``), in params or stats."""
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, Plan):
        return value.as_lists()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
