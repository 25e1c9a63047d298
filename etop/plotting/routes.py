"""The route map of a result's plan (the lead's plot_plan, titled with the method)."""

from __future__ import annotations

from matplotlib.axes import Axes

from etop.instance import Instance
from etop.plotting.plan import plot_plan
from etop.result import Result


def plot_routes(instance: Instance, result: Result, ax: Axes | None = None,
                legend: bool = True) -> Axes:
    """``result``'s routes on the map of ``instance``; the title names the method and seed."""
    ax = plot_plan(instance, result.plan, ax=ax)
    seed = "" if result.seed is None else f", seed {result.seed}"
    ax.set_title(f"{ax.get_title()}\n{result.method}{seed}", fontsize=8)
    if not legend and ax.get_legend() is not None:
        ax.get_legend().remove()
    return ax
