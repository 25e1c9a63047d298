"""Box plots of the gap to the upper bound, per method, per scale."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes

from etop.plotting._style import method_colour, new_axes
from etop.report import Report


def plot_gaps(report: Report, ax: Axes | None = None) -> Axes:
    """One cluster per scale, one box per method: per-run gaps (UB - reward) / UB in percent."""
    ax = ax or new_axes((10, 4.5))
    scales, methods = report.scales, report.methods
    width = 0.8 / max(len(methods), 1)
    for index, method in enumerate(methods):
        data, positions = [], []
        for s, scale in enumerate(scales):
            gaps = report.gaps(scale, method)
            if gaps:
                data.append(100 * np.asarray(gaps))
                positions.append(s - 0.4 + width * (index + 0.5))
        if not data:
            continue
        boxes = ax.boxplot(data, positions=positions, widths=width * 0.9, patch_artist=True,
                           manage_ticks=False, flierprops={"markersize": 3},
                           medianprops={"color": "black"})
        for box in boxes["boxes"]:
            box.set_facecolor(method_colour(methods, method))
        boxes["boxes"][0].set_label(method)
    ax.set_xticks(np.arange(len(scales)), scales)
    ax.set_ylabel("gap to UB (%)")
    ax.set_ylim(bottom=-1)
    ax.set_title("gap to the best upper bound per run")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    return ax
