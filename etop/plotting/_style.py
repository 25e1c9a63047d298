"""Shared look of the plots: method and route colours, dodged positions, new figures, log axes.

Figures are :class:`matplotlib.figure.Figure` objects made without pyplot, so plotting never
selects or switches the user's matplotlib backend and works headless; ``savefig`` picks the
file format's own renderer.
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.axis import Axis
from matplotlib.figure import Figure
from matplotlib.ticker import LogLocator, NullFormatter, StrMethodFormatter

#: Unvisited targets are drawn in this grey, which no route colour uses.
UNVISITED_GREY = "0.45"

_TAB20 = matplotlib.colormaps["tab20"].colors
_GREYS = {14, 15}  # tab20's two greys
#: Route colours: tab10's strong colours, then their light tab20 partners, never grey.
ROUTE_COLOURS = tuple(_TAB20[i] for i in (*range(0, 20, 2), *range(1, 20, 2)) if i not in _GREYS)
_ROUTE_STYLES = ("-", "--", ":")


def method_colour(methods: Sequence[str], method: str) -> tuple:
    """The same colour for a method in every plot of one report."""
    return matplotlib.colormaps["tab10"](list(methods).index(method) % 10)


def route_style(uav: int) -> tuple[tuple, str]:
    """Colour and line style of UAV ``uav``'s route: distinct for the first 54 UAVs."""
    colour = ROUTE_COLOURS[uav % len(ROUTE_COLOURS)]
    return colour, _ROUTE_STYLES[uav // len(ROUTE_COLOURS) % len(_ROUTE_STYLES)]


def dodge(groups: int, series: int, index: int, width: float = 0.8) -> np.ndarray:
    """x positions of series ``index`` of ``series`` side by side around the group centres
    0, 1, ..., ``groups`` - 1, within ``width`` of each centre."""
    step = width / max(series, 1)
    return np.arange(groups, dtype=float) - width / 2 + step * (index + 0.5)


def new_axes(figsize: tuple[float, float]) -> Axes:
    """One Axes on a new pyplot-free Figure (save it with ``ax.figure.savefig``)."""
    return Figure(figsize=figsize).add_subplot()


def plain_log_axis(axis: Axis, subs: Sequence[float] = (1.0,), max_decades: int = 6) -> None:
    """A log axis labelled as plain numbers (0.01, 0.1, 1, 10, not 10^-2) at ``subs`` times
    the powers of ten, on at most ``max_decades`` decades (farther apart ones are skipped),
    no minor labels. The default, powers of ten only, keeps a narrow x axis's labels from
    running into each other; a y axis has room for ``(1, 3)``."""
    axis.set_major_locator(LogLocator(base=10, subs=tuple(subs), numticks=max_decades))
    axis.set_major_formatter(StrMethodFormatter("{x:g}"))
    axis.set_minor_locator(LogLocator(base=10, subs=np.arange(2, 10), numticks=12))
    axis.set_minor_formatter(NullFormatter())
