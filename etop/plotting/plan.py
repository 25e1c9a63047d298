"""The paper's Fig. 1: an instance and a plan on the map."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # files, never a screen: etop runs in batch jobs and CI

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes

from etop.evaluate import evaluate
from etop.instance import Instance
from etop.plan import PlanLike, as_plan


def plot_plan(instance: Instance, plan: PlanLike | None = None, ax: Axes | None = None) -> Axes:
    """Depot in black, targets sized by reward (visited blue, the rest red), one coloured path
    per UAV, the plan's total reward (by the evaluator) in the title."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 7))
    plan = as_plan(plan) if plan is not None else None
    evaluation = evaluate(instance, plan) if plan is not None else None
    visited = np.zeros(instance.n + 1, dtype=bool)
    if plan is not None:
        for target in plan.visited:
            if isinstance(target, int) and 1 <= target <= instance.n:
                visited[target] = True
    sizes = 20 + 140 * instance.reward / max(float(instance.reward.max(initial=1.0)), 1e-9)
    served = visited[1:]
    ax.scatter(instance.x[~served], instance.y[~served], s=sizes[~served], c="tab:red",
               alpha=0.7, label="not visited", zorder=3)
    ax.scatter(instance.x[served], instance.y[served], s=sizes[served], c="tab:blue",
               alpha=0.8, label="visited", zorder=3)
    ax.scatter(*instance.depot, s=160, c="black", marker="s", label="depot", zorder=4)
    if instance.end is not None:
        ax.scatter(*instance.end, s=160, c="black", marker="X", label="end", zorder=4)
    if plan is not None:
        colours = plt.get_cmap("tab10" if len(plan) <= 10 else "tab20")
        for k, route in enumerate(plan.routes):
            stops = [t for t in route if isinstance(t, int) and 1 <= t <= instance.n]
            if not stops:
                continue
            path = [0, *stops] + ([instance.n + 1] if instance.end is not None else [])
            points = instance.points[path]
            speed = instance.speeds[k] if k < instance.num_uavs else float("nan")
            ax.plot(points[:, 0], points[:, 1], "-", lw=1.6, color=colours(k % colours.N),
                    label=f"UAV {k} (speed {speed:g})", zorder=2)
    title = f"{instance.name}: K={instance.num_uavs}, n={instance.n}"
    if evaluation is not None:
        title += f", reward {evaluation.reward:g} of {instance.total_reward:g}"
        if not evaluation.feasible:
            title += " (INFEASIBLE)"
    ax.set_title(title)
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    return ax
