"""The paper's Fig. 7: mean computation time per instance and method, as dots on a log axis."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes

from etop.plotting._style import dodge, method_colour, new_axes, plain_log_axis
from etop.report import Report


def plot_times(report: Report, scale: str, ax: Axes | None = None) -> Axes:
    """One cluster per instance of ``scale``, one dot per method: the mean wall seconds of its
    runs there, on a log axis (dots, not bars: a bar on a log axis starts at an arbitrary
    floor). One marker line per method; faint vertical lines separate the instances."""
    ax = ax or new_axes((10, 4))
    rows = [row for row in report.per_instance if row["scale"] == scale]
    instances = list(dict.fromkeys(row["instance"] for row in rows))
    methods = [m for m in report.methods if any(row["method"] == m for row in rows)]
    cell = {(row["instance"], row["method"]): row["mean_seconds"] for row in rows}
    for index, method in enumerate(methods):
        seconds = [cell.get((name, method)) for name in instances]
        ax.plot(dodge(len(instances), len(methods), index),
                np.array([np.nan if s is None else s for s in seconds], dtype=float),
                "o", ms=5, color=method_colour(report.methods, method), label=method)
    for boundary in np.arange(len(instances) - 1) + 0.5:
        ax.axvline(boundary, color="0.9", lw=0.8, zorder=0)
    ax.set_yscale("log")
    plain_log_axis(ax.yaxis, subs=(1.0, 3.0))
    ax.set_xticks(np.arange(len(instances)), instances, rotation=45, ha="right", fontsize=8)
    ax.set_xlim(-0.5, len(instances) - 0.5)
    ax.set_ylabel("mean wall seconds per run (log)")
    ax.set_title(f"{scale}: mean computation time per instance and method")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    return ax
