"""All figures of a report as PNG files: the composition of the one-plot functions."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from etop.instance import Instance
from etop.plotting.convergence import plot_convergence
from etop.plotting.gaps import plot_gaps
from etop.plotting.rewards import plot_rewards
from etop.plotting.routes import plot_routes
from etop.plotting.times import plot_times
from etop.report import Report, known_instance, scale_of
from etop.result import ERROR

DPI = 110


def _save(figure: Figure, path: Path) -> Path:
    figure.savefig(path, dpi=DPI, bbox_inches="tight")
    return path


def _grid(count: int, columns: int, size: tuple[float, float]) -> tuple[Figure, list[Axes]]:
    """A Figure of ``count`` panels of ``size`` inches, ``columns`` to a row."""
    rows = max(1, math.ceil(count / columns))
    columns = min(columns, max(count, 1))
    figure = Figure(figsize=(size[0] * columns, size[1] * rows), layout="constrained")
    axes = figure.subplots(rows, columns, squeeze=False).ravel()
    for ax in axes[count:]:
        ax.set_visible(False)
    return figure, list(axes[:count])


def write_plots(report: Report, out: str | os.PathLike,
                instances: Mapping[str, Instance] | None = None) -> dict[Path, str]:
    """Write into ``out``: ``gaps.png``, ``rewards.png`` and ``times.png`` (one panel per
    scale), and per scale ``convergence-<scale>.png`` and ``routes-<scale>.png`` (the best
    plan per instance; instances that are neither suite members nor in ``instances`` are left
    out). Returns each file written with a caption saying what it shows."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    scales = report.scales
    written: dict[Path, str] = {}
    figure, axes = _grid(1, 1, (11, 4.5))
    plot_gaps(report, ax=axes[0])
    written[_save(figure, out / "gaps.png")] = (
        "Gap to the best upper bound of every run, per scale and method")
    for name, plot, caption in (
            ("rewards", plot_rewards, "Mean reward per instance and method, with each "
             "instance's upper bound (the paper's Fig. 6)"),
            ("times", plot_times, "Mean computation time per instance and method "
             "(the paper's Fig. 7)")):
        figure, axes = _grid(len(scales), 1, (12, 3.8))
        for ax, scale in zip(axes, scales, strict=True):
            plot(report, scale, ax=ax)
        written[_save(figure, out / f"{name}.png")] = caption
    for scale in scales:
        names = [n for n in report.bounds if scale_of(n) == scale]
        figure, axes = _grid(len(names), 5, (3.6, 3.0))
        for ax, name in zip(axes, names, strict=True):
            runs = [r for r in report.results if r.instance == name]
            plot_convergence(runs, report.bounds[name].value, ax=ax, methods=report.methods)
        written[_save(figure, out / f"convergence-{scale}.png")] = (
            f"{scale}: best reward over time of every run")
        known = [(n, known_instance(n, instances or {})) for n in names]
        known = [(n, instance) for n, instance in known if instance is not None]
        if not known:
            continue
        figure, axes = _grid(len(known), 4, (5.8, 3.7))
        for ax, (name, instance) in zip(axes, known, strict=True):
            ok = [r for r in report.results if r.instance == name and r.status != ERROR]
            if ok:
                best = max(ok, key=lambda r: (r.reward, -r.seconds))
                plot_routes(instance, best, ax=ax, legend_size=6)
        written[_save(figure, out / f"routes-{scale}.png")] = (
            f"{scale}: the best plan found on each instance")
    return written
