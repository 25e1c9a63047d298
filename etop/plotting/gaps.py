"""Gap to the upper bound per run: one box and one strip of dots per method and scale."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes

from etop.plotting._style import dodge, method_colour, new_axes
from etop.report import Report


def plot_gaps(report: Report, ax: Axes | None = None) -> Axes:
    """One cluster per scale, one box per method over its per-run gaps (UB - reward) / UB in
    percent (box: quartiles and median; whiskers: the farthest run within 1.5 IQR), and every
    run as a dot over it, so that a method whose runs all reach the bound (a box collapsed at
    0) still shows as a row of dots at 0. One dot collection per (method, scale)."""
    ax = ax or new_axes((11, 4.5))
    scales, methods = report.scales, report.methods
    width = 0.8 / max(len(methods), 1)
    for index, method in enumerate(methods):
        colour = method_colour(methods, method)
        positions = dodge(len(scales), len(methods), index)
        drawn = []
        for position, scale in zip(positions, scales, strict=True):
            gaps = 100 * np.asarray(report.gaps(scale, method), dtype=float)
            if gaps.size == 0:
                continue
            # Spread the dots evenly across the box so that equal gaps stay apart.
            spread = 0.3 * width * np.linspace(-1, 1, gaps.size) if gaps.size > 1 else 0.0
            ax.scatter(position + spread, gaps, s=6, color=colour, edgecolors="black",
                       linewidths=0.3, alpha=0.8, zorder=3)
            drawn.append((position, gaps))
        if not drawn:
            continue
        boxes = ax.boxplot([gaps for _, gaps in drawn],
                           positions=[position for position, _ in drawn],
                           widths=width * 0.9, patch_artist=True, manage_ticks=False,
                           showfliers=False, medianprops={"color": "black"},
                           boxprops={"alpha": 0.45})
        for box in boxes["boxes"]:
            box.set_facecolor(colour)
        boxes["boxes"][0].set_label(method)
    ax.set_xticks(np.arange(len(scales)), scales)
    ax.set_ylabel("gap to UB per run (%)")
    ax.set_title("gap (UB - reward) / UB of every run: dots = runs; boxes = quartiles and "
                 "median, whiskers = 1.5 IQR", fontsize=10)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    return ax
