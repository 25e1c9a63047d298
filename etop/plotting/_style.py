"""Shared look of the report plots: one colour per method, grouped bars."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")  # files, never a screen: reports are written by batch jobs

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.ticker import LogLocator, NullFormatter, StrMethodFormatter


def method_colour(methods: Sequence[str], method: str) -> tuple:
    """The same colour for a method in every plot of one report."""
    return plt.get_cmap("tab10")(list(methods).index(method) % 10)


def grouped_bars(ax: Axes, groups: Sequence[str], series: dict[str, Sequence[float | None]],
                 methods: Sequence[str], low: dict[str, Sequence[float | None]] | None = None,
                 high: dict[str, Sequence[float | None]] | None = None) -> np.ndarray:
    """One cluster of bars per group, one bar per series (a missing value draws no bar);
    optional ``low``/``high`` draw range whiskers. Returns the cluster centres."""
    centres = np.arange(len(groups), dtype=float)
    width = 0.8 / max(len(series), 1)
    for index, (name, values) in enumerate(series.items()):
        offsets = centres - 0.4 + width * (index + 0.5)
        heights = np.array([np.nan if v is None else v for v in values], dtype=float)
        ax.bar(offsets, heights, width, color=method_colour(methods, name), label=name)
        if low is not None and high is not None:
            lows = np.array([np.nan if v is None else v for v in low[name]], dtype=float)
            highs = np.array([np.nan if v is None else v for v in high[name]], dtype=float)
            ax.vlines(offsets, lows, highs, color="0.2", lw=0.8)
    ax.set_xticks(centres, groups, rotation=45, ha="right", fontsize=8)
    return centres


def new_axes(figsize: tuple[float, float]) -> Axes:
    _, ax = plt.subplots(figsize=figsize)
    return ax


def plain_log_axis(axis) -> None:
    """A log axis labelled 0.1, 0.3, 1, 3 (not 10^-1) without minor labels."""
    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 3.0)))
    axis.set_major_formatter(StrMethodFormatter("{x:g}"))
    axis.set_minor_formatter(NullFormatter())
