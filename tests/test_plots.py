"""The figures' content: labels, legends, one artist per method, readable ticks, no backend
switch, and the report -> plotting dependency in one direction."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import matplotlib.colors as mcolors
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection, PathCollection
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

import etop
from etop import Result
from etop.plotting import plot_convergence, plot_gaps, plot_plan, plot_rewards, plot_times
from etop.report import build_report
from etop.result import FEASIBLE, OPTIMAL, TIME_LIMIT

ROOT = Path(__file__).resolve().parent.parent


def _run(instance, method, reward, status=FEASIBLE, seed=None, bound=None, seconds=1.0,
         history=()):
    return Result(instance=instance, method=method, routes=[[]], reward=reward, status=status,
                  seconds=seconds, bound=bound, seed=seed, history=[list(p) for p in history])


def _legend_texts(ax) -> list[str]:
    return [text.get_text() for text in ax.get_legend().get_texts()]


def _report(seeds: int):
    """small-00: exact proves 100; small-01: exact stops with bound 90 at reward 80. ga runs
    ``seeds`` times on each, below the bound."""
    runs = [_run("small-00", "exact", 100, OPTIMAL, bound=100),
            _run("small-01", "exact", 80, TIME_LIMIT, bound=90)]
    runs += [_run(name, "ga", 60 + 5 * seed, seed=seed)
             for name in ("small-00", "small-01") for seed in range(seeds)]
    return build_report(runs)


# ---- route maps ----------------------------------------------------------------------------
def test_route_map_has_a_legend_axis_units_and_a_grey_no_route_uses():
    instance = etop.suite_instance("small-00")
    plan = [[1, 2, 3], [4], [], [5, 6], [7]]
    ax = plot_plan(instance, plan)
    texts = _legend_texts(ax)
    assert texts[0] == "depot"
    for k in range(instance.num_uavs):
        assert any(t.startswith(f"UAV {k}, speed {instance.speeds[k]:g}:") for t in texts), k
    assert "UAV 2, " + f"speed {instance.speeds[2]:g}: idle" in texts
    assert f"not visited: {instance.n - 7} targets" in texts
    assert ax.get_xlabel() == "x (map units)" and ax.get_ylabel() == "y (map units)"
    assert ax.get_aspect() == 1.0
    routes = [line for line in ax.get_lines() if line.get_label().startswith("UAV")]
    route_colours = {mcolors.to_hex(line.get_color()) for line in routes}
    assert len(route_colours) == instance.num_uavs
    unvisited = next(c for c in ax.collections if c.get_label().startswith("not visited"))
    assert len(unvisited.get_offsets()) == instance.n - 7
    assert np.all(unvisited.get_facecolors()[:, 3] == 0)  # hollow
    edge = mcolors.to_hex(unvisited.get_edgecolors()[0])
    assert edge not in route_colours and _is_grey(edge)


def test_route_colours_stay_distinct_and_never_grey_for_many_uavs():
    instance = etop.generate("large", seed=1)
    ax = plot_plan(instance, [[k + 1] for k in range(instance.num_uavs)])
    styles = {(mcolors.to_hex(line.get_color()), line.get_linestyle())
              for line in ax.get_lines() if line.get_label().startswith("UAV")}
    assert len(styles) == instance.num_uavs
    assert not any(_is_grey(colour) for colour, _ in styles)


def _is_grey(colour: str) -> bool:
    r, g, b = mcolors.to_rgb(colour)
    return max(r, g, b) - min(r, g, b) < 0.05


# ---- gaps ----------------------------------------------------------------------------------
def test_a_zero_gap_method_is_drawn_as_dots_at_zero():
    report = _report(seeds=3)
    ax = plot_gaps(report)
    assert _legend_texts(ax) == ["exact", "ga"]
    dots = [c for c in ax.collections if isinstance(c, PathCollection)]
    assert len(dots) == 2  # one strip per (method, scale): exact and ga on small
    exact, ga = (np.asarray(c.get_offsets()) for c in dots)
    assert len(exact) == 2 and len(ga) == 6  # every run
    assert exact[0, 1] == 0.0 and exact[1, 1] == pytest.approx(100 * 10 / 90)
    assert sorted(ga[:, 1]) == pytest.approx(sorted(
        100 * (ub - r) / ub for ub in (100, 90) for r in (60, 65, 70)))
    assert "dots = runs" in ax.get_title() and "%" in ax.get_ylabel()


# ---- rewards -------------------------------------------------------------------------------
def _vertical_segments(ax) -> list:
    return [seg for c in ax.collections if isinstance(c, LineCollection)
            for seg in c.get_segments() if seg[0][0] == seg[1][0]]


def test_rewards_legend_explains_the_bound_lines_and_the_whiskers():
    ax = plot_rewards(_report(seeds=3), "small")
    texts = _legend_texts(ax)
    assert texts == ["exact", "ga", "UB = proven optimum",
                     "UB = upper bound, optimum not proven", "whisker: min-max over runs"]
    bars = [p for p in ax.patches if isinstance(p, Rectangle)]
    assert len(bars) == 4  # 2 instances x 2 methods
    # Whiskers only where a method has several runs: ga on both instances, never exact.
    whiskers = sorted((seg[0][1], seg[1][1]) for seg in _vertical_segments(ax))
    assert whiskers == [(60, 70), (60, 70)]


def test_rewards_of_single_runs_draw_no_whiskers():
    ax = plot_rewards(_report(seeds=1), "small")
    assert _vertical_segments(ax) == []
    assert "whisker: min-max over runs" not in _legend_texts(ax)


# ---- times ---------------------------------------------------------------------------------
def test_times_are_one_marker_series_per_method_not_bars():
    report = _report(seeds=2)
    ax = plot_times(report, "small")
    assert ax.get_yscale() == "log"
    assert not [p for p in ax.patches if isinstance(p, Rectangle)]
    series = [line for line in ax.get_lines() if line.get_marker() == "o"]
    assert [line.get_label() for line in series] == ["exact", "ga"]
    assert all(len(line.get_xdata()) == 2 for line in series)  # one dot per instance
    assert _legend_texts(ax) == ["exact", "ga"]


# ---- convergence ---------------------------------------------------------------------------
def test_convergence_log_tick_labels_are_plain_and_do_not_overlap():
    runs = [_run("small-00", "exact", 100, OPTIMAL, bound=100, seconds=30.0,
                 history=[(1e-3, 40), (0.5, 90), (29.0, 100)]),
            _run("small-00", "ga", 70, seed=0, seconds=0.2, history=[(0.002, 50), (0.1, 70)])]
    figure = Figure(figsize=(3.6, 3.0), layout="constrained")  # a report grid's panel
    ax = plot_convergence(runs, 100, ax=figure.add_subplot())
    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    low, high = ax.get_xlim()
    labels = [t for t in ax.get_xticklabels()
              if t.get_text() and low <= t.get_position()[0] <= high]
    texts = [t.get_text() for t in labels]
    assert len(texts) >= 3
    assert all(float(text) > 0 and "$" not in text for text in texts)
    boxes = [t.get_window_extent(canvas.get_renderer()) for t in labels]
    assert not any(a.overlaps(b) for i, a in enumerate(boxes) for b in boxes[i + 1:]), texts
    assert _legend_texts(ax) == ["exact", "ga", "UB"]
    assert "seconds" in ax.get_xlabel()


# ---- backend and layering ------------------------------------------------------------------
def test_importing_etop_keeps_the_users_backend_and_plots_still_write_files(tmp_path):
    script = f"""
import matplotlib
matplotlib.use("svg")
import etop, etop.plotting, etop.report, etop.cli
assert matplotlib.get_backend() == "svg", matplotlib.get_backend()
ax = etop.plotting.plot_plan(etop.suite_instance("small-00"), [[1, 2]])
ax.figure.savefig({str(tmp_path / "map.png")!r})
assert matplotlib.get_backend() == "svg", matplotlib.get_backend()
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "map.png").read_bytes().startswith(b"\x89PNG")


def test_the_report_never_imports_plotting():
    """Plotting draws the report's data; the report module must not depend on plotting."""
    tree = ast.parse((ROOT / "etop" / "report.py").read_text())
    imported = [alias.name for node in ast.walk(tree) if isinstance(node, ast.Import)
                for alias in node.names]
    imported += [node.module or "" for node in ast.walk(tree)
                 if isinstance(node, ast.ImportFrom)]
    assert not [name for name in imported if "plotting" in name or "matplotlib" in name]
