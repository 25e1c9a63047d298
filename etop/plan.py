"""A plan: one ordered route of target ids (1..n) per UAV, in UAV order."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Plan:
    """Routes as tuples of target ids, ``routes[k]`` flown by UAV k (0-based).

    A plan is only data: :func:`etop.evaluate` judges whether it is feasible for an instance.
    ``instance`` is the name of the instance it was made for, when known ("" otherwise); it
    is informative and takes no part in equality.
    """

    routes: tuple[tuple[int, ...], ...]
    instance: str = field(default="", compare=False)

    def __init__(self, routes: Iterable[Iterable[int]], instance: str = "") -> None:
        object.__setattr__(self, "routes", tuple(tuple(route) for route in routes))
        object.__setattr__(self, "instance", instance)

    @classmethod
    def empty(cls, num_uavs: int) -> Plan:
        return cls([()] * num_uavs)

    @property
    def visited(self) -> list[int]:
        return [target for route in self.routes for target in route]

    def as_lists(self) -> list[list[int]]:
        return [[int(t) for t in route] for route in self.routes]

    def __len__(self) -> int:
        return len(self.routes)


PlanLike = Plan | Sequence[Sequence[int]]


def as_plan(plan: PlanLike) -> Plan:
    return plan if isinstance(plan, Plan) else Plan(plan)
