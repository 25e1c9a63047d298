"""All report figures as PNG files: the composition of the one-plot functions."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path

import matplotlib.pyplot as plt

from etop.instance import Instance
from etop.plotting.convergence import plot_convergence
from etop.plotting.gaps import plot_gaps
from etop.plotting.rewards import plot_rewards
from etop.plotting.routes import plot_routes
from etop.plotting.times import plot_times
from etop.report import Report, known_instance, scale_of
from etop.result import ERROR

DPI = 110


def _save(figure: plt.Figure, path: Path) -> Path:
    figure.tight_layout()
    figure.savefig(path, dpi=DPI)
    plt.close(figure)
    return path


def _grid(count: int, columns: int, size: tuple[float, float]) -> tuple[plt.Figure, list]:
    rows = max(1, math.ceil(count / columns))
    columns = min(columns, max(count, 1))
    figure, axes = plt.subplots(rows, columns, figsize=(size[0] * columns, size[1] * rows),
                                squeeze=False)
    flat = list(axes.ravel())
    for ax in flat[count:]:
        ax.set_visible(False)
    return figure, flat[:count]


def write_plots(report: Report, out: str | os.PathLike,
                instances: Mapping[str, Instance] | None = None) -> list[Path]:
    """Write ``rewards.png``, ``times.png`` (one panel per scale), ``gaps.png``, and per scale
    ``convergence-<scale>.png`` and ``routes-<scale>.png`` (best plan per instance; instances
    that are neither suite members nor in ``instances`` are left out) into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    scales = report.scales
    written = []
    for name, plot in (("rewards", plot_rewards), ("times", plot_times)):
        figure, axes = _grid(len(scales), 1, (12, 3.8))
        for ax, scale in zip(axes, scales, strict=True):
            plot(report, scale, ax=ax)
        written.append(_save(figure, out / f"{name}.png"))
    figure, axes = _grid(1, 1, (11, 4.5))
    plot_gaps(report, ax=axes[0])
    written.append(_save(figure, out / "gaps.png"))
    for scale in scales:
        names = [n for n in report.bounds if scale_of(n) == scale]
        figure, axes = _grid(len(names), 5, (3.6, 3.0))
        for ax, name in zip(axes, names, strict=True):
            runs = [r for r in report.results if r.instance == name]
            plot_convergence(runs, report.bounds[name].value, ax=ax, methods=report.methods)
        written.append(_save(figure, out / f"convergence-{scale}.png"))
        known = [(n, known_instance(n, instances or {})) for n in names]
        known = [(n, instance) for n, instance in known if instance is not None]
        if not known:
            continue
        figure, axes = _grid(len(known), 5, (4.0, 4.0))
        for ax, (name, instance) in zip(axes, known, strict=True):
            ok = [r for r in report.results if r.instance == name and r.status != ERROR]
            if ok:
                best = max(ok, key=lambda r: (r.reward, -r.seconds))
                plot_routes(instance, best, ax=ax, legend=False)
        written.append(_save(figure, out / f"routes-{scale}.png"))
    return written

