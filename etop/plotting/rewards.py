"""The paper's Fig. 6: mean reward per instance and method, grouped bars, with the UB."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.lines import Line2D

from etop.plotting._style import dodge, method_colour, new_axes
from etop.report import Report

_UB_STYLES = {True: ("solid", "UB = proven optimum"), False: ("dashed", "UB = upper bound, "
                                                                      "optimum not proven")}


def plot_rewards(report: Report, scale: str, ax: Axes | None = None) -> Axes:
    """One cluster per instance of ``scale``, one bar per method: its mean reward over its
    runs. A grey whisker spans the min to max reward where a method has several runs on the
    instance (none for a single run). A black line across each cluster marks the instance's
    UB: solid where it is the proven optimum, dashed where it is only an upper bound. The
    legend names the methods, the two UB kinds present and the whiskers when drawn."""
    ax = ax or new_axes((10, 4))
    rows = [row for row in report.per_instance if row["scale"] == scale]
    instances = list(dict.fromkeys(row["instance"] for row in rows))
    methods = [m for m in report.methods if any(row["method"] == m for row in rows)]
    cell = {(row["instance"], row["method"]): row for row in rows}
    width = 0.8 / max(len(methods), 1)
    whiskers = False
    for index, method in enumerate(methods):
        here = [cell.get((name, method)) for name in instances]
        positions = dodge(len(instances), len(methods), index)
        means = [np.nan if row is None else row["mean_reward"] for row in here]
        ax.bar(positions, np.asarray(means, dtype=float), width,
               color=method_colour(report.methods, method), label=method)
        spread = [(x, row) for x, row in zip(positions, here, strict=True)
                  if row is not None and row["runs"] - row["errors"] > 1]
        if spread:
            ax.vlines([x for x, _ in spread], [row["min_reward"] for _, row in spread],
                      [row["max_reward"] for _, row in spread], color="0.25", lw=0.9)
            whiskers = True
    kinds = set()
    for centre, name in enumerate(instances):
        bound = report.bounds[name]
        if bound.value is not None:
            ax.hlines(bound.value, centre - 0.45, centre + 0.45, color="black", lw=1.5,
                      linestyles=_UB_STYLES[bound.proven][0])
            kinds.add(bound.proven)
    handles, _ = ax.get_legend_handles_labels()
    handles += [Line2D([], [], color="black", lw=1.5, ls=_UB_STYLES[proven][0],
                       label=_UB_STYLES[proven][1]) for proven in (True, False) if proven in kinds]
    if whiskers:
        handles.append(Line2D([], [], color="0.25", lw=0.9, label="whisker: min-max over runs"))
    ax.set_xticks(np.arange(len(instances)), instances, rotation=45, ha="right", fontsize=8)
    ax.set_ylabel("mean reward per run")
    ax.set_title(f"{scale}: mean reward per instance and method, and the instance's UB")
    ax.legend(handles=handles, fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0),
              frameon=False)
    return ax
