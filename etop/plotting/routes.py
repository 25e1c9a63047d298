"""The route map of a result's plan: :func:`plot_plan`, titled with the method and seed."""

from __future__ import annotations

from matplotlib.axes import Axes

from etop.instance import Instance
from etop.plotting.plan import plot_plan
from etop.result import Result


def plot_routes(instance: Instance, result: Result, ax: Axes | None = None,
                legend_size: float = 8) -> Axes:
    """``result``'s routes on the map of ``instance`` (see :func:`plot_plan`); the title adds
    the method and seed that found them."""
    ax = plot_plan(instance, result.plan, ax=ax, legend_size=legend_size)
    seed = "" if result.seed is None else f", seed {result.seed}"
    ax.set_title(f"{ax.get_title()}\n{result.method}{seed}", fontsize=8)
    return ax
