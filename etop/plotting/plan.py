"""The paper's Fig. 1: an instance and a plan on the map."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes

from etop.evaluate import evaluate
from etop.instance import Instance
from etop.plan import PlanLike, as_plan
from etop.plotting._style import UNVISITED_GREY, new_axes, route_style


def plot_plan(instance: Instance, plan: PlanLike | None = None, ax: Axes | None = None,
              legend_size: float = 8) -> Axes:
    """The map of ``instance`` with ``plan``'s routes, in map units at equal aspect.

    Depot: black square (end depot: black cross). Each UAV's route is one line from the depot
    through its targets, in a colour (and, past 18 UAVs, a line style) of its own; the targets
    it visits are dots in that colour. Targets no UAV visits are hollow grey circles, a colour
    no route uses. Marker area grows with the target's reward. The legend names the depot,
    every UAV of the instance with its speed and target count, and the unvisited targets; the
    title gives the plan's reward (by the evaluator) and flags an infeasible plan. Without
    ``ax`` the plot goes on a new pyplot-free Figure (``ax.figure``).
    """
    ax = ax or new_axes((9, 7))
    plan = as_plan(plan) if plan is not None else None
    evaluation = evaluate(instance, plan) if plan is not None else None
    sizes = 12 + 110 * instance.reward / max(float(instance.reward.max(initial=1.0)), 1e-9)
    ax.scatter(*instance.depot, s=110, c="black", marker="s", label="depot", zorder=4)
    if instance.end is not None:
        ax.scatter(*instance.end, s=110, c="black", marker="X", label="end depot", zorder=4)
    routes = plan.routes if plan is not None else []
    visited = np.zeros(instance.n, dtype=bool)
    for k in range(max(instance.num_uavs, len(routes))):
        route = routes[k] if k < len(routes) else []
        stops = [t for t in route if isinstance(t, int) and 1 <= t <= instance.n]
        colour, style = route_style(k)
        path = [0, *stops] + ([instance.n + 1] if instance.end is not None and stops else [])
        points = instance.points[path]
        speed = f"speed {instance.speeds[k]:g}" if k < instance.num_uavs else "no such UAV"
        label = f"UAV {k}, {speed}: " + (_targets(len(stops)) if stops else "idle")
        ax.plot(points[:, 0], points[:, 1], style, lw=1.4, color=colour, label=label, zorder=2)
        index = np.asarray(stops, dtype=int) - 1
        visited[index] = True
        ax.scatter(instance.x[index], instance.y[index], s=sizes[index], color=colour,
                   edgecolors="black", linewidths=0.4, zorder=3)
    unvisited = int((~visited).sum())
    ax.scatter(instance.x[~visited], instance.y[~visited], s=sizes[~visited],
               facecolors="none", edgecolors=UNVISITED_GREY, linewidths=1.0, zorder=3,
               label=f"not visited: {_targets(unvisited)}" if plan is not None
               else _targets(unvisited))
    title = f"{instance.name}: K={instance.num_uavs}, n={instance.n}"
    if evaluation is not None:
        title += f", reward {evaluation.reward:g} of {instance.total_reward:g}"
        if not evaluation.feasible:
            title += " (INFEASIBLE)"
    ax.set_title(title)
    ax.set_xlabel("x (map units)")
    ax.set_ylabel("y (map units)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=legend_size,
              frameon=False, title="marker area ~ reward", title_fontsize=legend_size)
    return ax


def _targets(count: int) -> str:
    return f"{count} target" + ("" if count == 1 else "s")
