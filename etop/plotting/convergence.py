"""Convergence curves: best reward over time, from the runs' recorded histories."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes

from etop.plotting._style import method_colour, new_axes, plain_log_axis
from etop.result import ERROR, Result


def plot_convergence(results: Sequence[Result], ub: float | None = None,
                     ax: Axes | None = None, methods: Sequence[str] | None = None) -> Axes:
    """One step line per run (``history`` = [seconds, best reward] pairs), coloured by method,
    on a log time axis labelled at powers of ten (times below 1 ms are drawn at 1 ms); runs
    without a history are skipped. ``ub`` draws the upper bound as a dashed line.
    ``methods`` fixes the colour order (default: order of appearance)."""
    ax = ax or new_axes((6, 4))
    methods = list(methods or dict.fromkeys(r.method for r in results))
    labelled = set()
    for result in results:
        if result.status == ERROR or len(result.history) == 0:
            continue
        history = np.asarray(result.history, dtype=float).reshape(-1, 2)
        # Hold the last best reward until the run ended, so a one-point history shows too.
        history = np.vstack([history, [max(result.seconds, history[-1, 0]), history[-1, 1]]])
        label = None if result.method in labelled else result.method
        labelled.add(result.method)
        ax.step(np.maximum(history[:, 0], 1e-3), history[:, 1], where="post", lw=0.8,
                alpha=0.6, color=method_colour(methods, result.method), label=label)
    if ub is not None:
        ax.axhline(ub, color="black", ls="--", lw=1, label="UB")
    ax.set_xscale("log")
    plain_log_axis(ax.xaxis)
    ax.set_xlabel("wall seconds (log)")
    ax.set_ylabel("best reward")
    if results:
        ax.set_title(results[0].instance, fontsize=9)
    if labelled:
        ax.legend(fontsize=7, loc="lower right")
    return ax
