"""The evaluator: the single judge of a plan's reward and feasibility.

Time model (docs/background.md §1): UAV k's route i1, i2, ... takes
``d(0,i1)/s_k + t_i1 + d(i1,i2)/s_k + t_i2 + ...``; no return leg unless the instance has an end
point, in which case a non-empty route also flies its last leg to it. A route is feasible when
its time is at most ``tmax + 1e-9 * tmax``. An empty route takes no time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from etop.errors import EtopError, InfeasiblePlanError
from etop.instance import Instance
from etop.plan import Plan, PlanLike, as_plan

#: Violation kinds that make a plan malformed (as opposed to merely over time).
STRUCTURAL_VIOLATIONS = frozenset({"route_count", "unknown_target", "duplicate_target"})


@dataclass(frozen=True)
class Violation:
    """One broken rule. ``uav`` is 0-based; ``target`` is a target id or None."""

    kind: str  # "route_count" | "unknown_target" | "duplicate_target" | "over_time"
    message: str
    uav: int | None = None
    target: object = None
    excess: float | None = None  # time over tmax, for "over_time"

    def to_dict(self) -> dict:
        return {"kind": self.kind, "message": self.message, "uav": self.uav,
                "target": self.target, "excess": self.excess}


@dataclass(frozen=True)
class Evaluation:
    """What the evaluator found: reward of the valid visits, each UAV's time and slack."""

    reward: float
    route_times: list[float]
    slacks: list[float]
    violations: list[Violation] = field(default_factory=list)

    @property
    def feasible(self) -> bool:
        return not self.violations

    @property
    def structurally_valid(self) -> bool:
        return not any(v.kind in STRUCTURAL_VIOLATIONS for v in self.violations)

    def to_dict(self) -> dict:
        return {"reward": self.reward, "feasible": self.feasible,
                "route_times": self.route_times, "slacks": self.slacks,
                "violations": [v.message for v in self.violations]}


def _is_target_id(value: object, n: int) -> bool:
    return (isinstance(value, int | np.integer) and not isinstance(value, bool)
            and 1 <= int(value) <= n)


def route_time(instance: Instance, uav: int, route: list[int] | tuple[int, ...]) -> float:
    """Time UAV ``uav`` needs for ``route`` (valid target ids), in tmax units."""
    if not route:
        return 0.0
    path = [0, *route] + ([instance.n + 1] if instance.end is not None else [])
    # Legs on demand (dist / speed, leg by leg): no (V, V) matrix per UAV is needed.
    legs = (instance.dist[path[:-1], path[1:]] / instance.speeds[uav]).sum()
    return float(legs + instance.service[np.asarray(route) - 1].sum())


def evaluate(instance: Instance, plan: PlanLike) -> Evaluation:
    """Score ``plan`` on ``instance`` and list every violation.

    The reward counts each valid target once (its first visit). Route times skip unknown ids.
    Never raises for a bad plan; see :func:`evaluate_strict`.
    """
    plan = as_plan(plan)
    violations: list[Violation] = []
    if len(plan) != instance.num_uavs:
        violations.append(Violation(
            "route_count", f"plan has {len(plan)} routes but the instance has "
            f"{instance.num_uavs} UAVs"))
    seen: dict[int, int] = {}
    reward = 0.0
    times: list[float] = []
    for k, route in enumerate(plan.routes):
        valid: list[int] = []
        for target in route:
            if not _is_target_id(target, instance.n):
                violations.append(Violation(
                    "unknown_target", f"UAV {k}: unknown target {target!r} "
                    f"(target ids are 1..{instance.n})", uav=k, target=target))
                continue
            target = int(target)
            if target in seen:
                by = f"by UAV {k}" if seen[target] == k else f"UAV {seen[target]} and UAV {k}"
                violations.append(Violation(
                    "duplicate_target", f"target {target} is served twice ({by})", uav=k,
                    target=target))
                continue
            seen[target] = k
            valid.append(target)
            reward += float(instance.reward[target - 1])
        if k < instance.num_uavs:
            time = route_time(instance, k, valid)
            times.append(time)
            if time > instance.max_route_time:
                excess = time - instance.tmax
                violations.append(Violation(
                    "over_time", f"UAV {k} is over tmax by {excess:.6g} "
                    f"(route time {time:.6g} > {instance.tmax:.6g})", uav=k, excess=excess))
    times.extend([0.0] * (instance.num_uavs - len(times)))
    slacks = [instance.tmax - t for t in times]
    return Evaluation(reward=reward, route_times=times, slacks=slacks, violations=violations)


def evaluate_strict(instance: Instance, plan: PlanLike) -> Evaluation:
    """Like :func:`evaluate` but raises :class:`etop.InfeasiblePlanError` on the first violation."""
    evaluation = evaluate(instance, plan)
    if evaluation.violations:
        raise InfeasiblePlanError(evaluation.violations[0].message)
    return evaluation


def feasible_warm_start(instance: Instance, warm_start: PlanLike) -> Plan:
    """``warm_start`` as a Plan; raises EtopError ``warm_start: <first violation>`` when the
    evaluator finds it infeasible (what a method's ``warm_start`` parameter accepts)."""
    plan = as_plan(warm_start)
    evaluation = evaluate(instance, plan)
    if not evaluation.feasible:
        raise EtopError(f"warm_start: {evaluation.violations[0].message}")
    return plan
