"""The paper's Fig. 6: mean reward per instance per method, grouped bars."""

from __future__ import annotations

from matplotlib.axes import Axes

from etop.plotting._style import grouped_bars, new_axes
from etop.report import Report


def plot_rewards(report: Report, scale: str, ax: Axes | None = None) -> Axes:
    """Bars: mean reward of each method on each instance of ``scale``; whiskers: min to max
    over its runs; black ticks: the instance's upper bound UB (dashed when not proven)."""
    ax = ax or new_axes((10, 4))
    rows = [row for row in report.per_instance if row["scale"] == scale]
    instances = list(dict.fromkeys(row["instance"] for row in rows))
    methods = [m for m in report.methods if any(row["method"] == m for row in rows)]
    cell = {(row["instance"], row["method"]): row for row in rows}

    def column(key: str) -> dict[str, list]:
        return {m: [cell[(i, m)][key] if (i, m) in cell else None for i in instances]
                for m in methods}

    centres = grouped_bars(ax, instances, column("mean_reward"), report.methods,
                           column("min_reward"), column("max_reward"))
    for centre, name in zip(centres, instances, strict=True):
        bound = report.bounds[name]
        if bound.value is not None:
            ax.hlines(bound.value, centre - 0.45, centre + 0.45, color="black", lw=1.5,
                      linestyles="solid" if bound.proven else "dashed")
    ax.set_ylabel("reward")
    ax.set_title(f"{scale}: mean reward per instance (whiskers min-max, black: UB)")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    return ax
