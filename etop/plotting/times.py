"""The paper's Fig. 7: mean computation time per instance per method, grouped bars."""

from __future__ import annotations

from matplotlib.axes import Axes

from etop.plotting._style import grouped_bars, new_axes, plain_log_axis
from etop.report import Report


def plot_times(report: Report, scale: str, ax: Axes | None = None) -> Axes:
    """Bars: mean wall seconds of each method's runs on each instance of ``scale`` (log y)."""
    ax = ax or new_axes((10, 4))
    rows = [row for row in report.per_instance if row["scale"] == scale]
    instances = list(dict.fromkeys(row["instance"] for row in rows))
    methods = [m for m in report.methods if any(row["method"] == m for row in rows)]
    cell = {(row["instance"], row["method"]): row["mean_seconds"] for row in rows}
    series = {m: [cell.get((i, m)) for i in instances] for m in methods}
    grouped_bars(ax, instances, series, report.methods)
    ax.set_yscale("log")
    plain_log_axis(ax.yaxis)
    ax.set_ylabel("mean seconds per run")
    ax.set_title(f"{scale}: mean computation time per instance")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    return ax
