"""Gap reports from a hand-made results file whose gaps are computed by hand."""

from __future__ import annotations

import csv
import math
import re

import pytest

import etop
from etop import EtopError, Result
from etop.batch import read_results
from etop.cli_batch import BENCHMARK
from etop.plotting import write_plots
from etop.report import (
    build_report,
    headline_rows,
    markdown_report,
    method_order,
    scale_of,
    write_report,
)
from etop.result import ERROR, FEASIBLE, OPTIMAL, TIME_LIMIT


def _run(instance, method, reward, status=FEASIBLE, seed=None, bound=None, seconds=1.0):
    return Result(instance=instance, method=method, routes=[[]], reward=reward, status=status,
                  seconds=seconds, bound=bound, seed=seed)


#: small-00: exact proves 100.  small-01: best bound 80 (mip), not reached.
#: small-02: no bound recorded -> the instance's reachable reward.  medium-00: mip's bound 200
#: equals ortools' reward, so 200 is proven.
RUNS = [
    _run("small-00", "exact", 100, OPTIMAL, bound=100, seconds=3.0),
    _run("small-00", "ga", 90, seed=0),
    _run("small-00", "ga", 80, seed=1, seconds=2.0),
    _run("small-01", "mip", 50, TIME_LIMIT, bound=80),
    _run("small-01", "mip-loose", 45, TIME_LIMIT, bound=95),
    _run("small-01", "ga", 60, seed=0),
    _run("small-01", "ga", 40, seed=1),
    _run("small-02", "ga", 70, seed=0),
    _run("small-02", "ga", 0, ERROR, seed=1, seconds=50.0),
    _run("medium-00", "mip", 190, TIME_LIMIT, bound=200),
    _run("medium-00", "ortools", 200),
]


@pytest.fixture
def results_file(tmp_path):
    path = tmp_path / "runs" / "results.jsonl"
    path.parent.mkdir()
    # The first ga run on small-00 recorded twice (a merged file): it counts once.
    lines = [r.to_json() for r in RUNS] + [RUNS[1].to_json()]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_bounds_prefer_the_optimum_then_the_tightest_bound_then_reachable(results_file):
    report = build_report(read_results(results_file))
    bounds = report.bounds
    assert list(bounds) == ["small-00", "small-01", "small-02", "medium-00"]
    reachable = etop.suite_instance("small-02").reachable_reward
    assert [(b.value, b.source, b.proven) for b in bounds.values()] == [
        (100, "optimal (exact)", True), (80, "bound (mip)", False),
        (reachable, "reachable reward", False), (200, "optimal (mip)", True)]
    assert (bounds["small-01"].best_reward, bounds["small-01"].best_method) == (60, "ga")


def test_summary_figures_per_scale_and_method(results_file):
    report = build_report(read_results(results_file))
    rows = {(row["scale"], row["method"]): row for row in report.summary}
    assert list(rows) == [("small", "exact"), ("small", "mip"), ("small", "ga"),
                          ("small", "mip-loose"), ("medium", "mip"), ("medium", "ortools")]
    ga = rows["small", "ga"]
    reachable = etop.suite_instance("small-02").reachable_reward
    gaps = [0.10, 0.20, 0.25, 0.50, (reachable - 70) / reachable]
    assert (ga["runs"], ga["errors"], ga["instances"]) == (6, 1, 3)
    assert (ga["mean_reward"], ga["max_reward"], ga["min_reward"]) == (68, 90, 40)
    assert ga["mean_seconds"] == pytest.approx(1.2)  # the error run's 50 s is left out
    assert ga["mean_gap"] == pytest.approx(sum(gaps) / 5)
    assert ga["max_gap"] == pytest.approx(max(gaps))
    assert ga["optimal_share"] == 0.0  # two runs on the proven small-00, none reached 100
    assert rows["small", "exact"]["optimal_share"] == 1.0
    assert rows["small", "exact"]["mean_gap"] == 0.0
    assert rows["small", "mip"]["mean_gap"] == pytest.approx(0.375)
    assert rows["small", "mip"]["optimal_share"] is None  # no optimum known there
    assert rows["small", "mip-loose"]["mean_gap"] == pytest.approx(35 / 80)
    assert rows["medium", "mip"]["mean_gap"] == pytest.approx(0.05)
    assert rows["medium", "ortools"]["optimal_share"] == 1.0
    headline = {row["method"]: row for row in headline_rows(report)}
    assert headline["ga"] == {"method": "ga", "small gap": pytest.approx(sum(gaps) / 5),
                              "medium gap": None}


def test_per_instance_rows(results_file):
    report = build_report(read_results(results_file))
    row = next(r for r in report.per_instance
               if r["instance"] == "small-01" and r["method"] == "ga")
    assert (row["runs"], row["mean_reward"], row["ub"], row["ub_source"]) == (
        2, 50, 80, "bound (mip)")
    assert row["mean_gap"] == pytest.approx(0.375)
    assert report.gaps("small", "mip") == [pytest.approx(0.375)]


def test_markdown_and_csv_are_written(results_file, tmp_path):
    report = build_report(read_results(results_file))
    written = write_report(report, tmp_path / "out")
    assert sorted(p.name for p in written) == sorted(
        ["report.md", "summary.csv", "instances.csv", "bounds.csv"])
    markdown = (tmp_path / "out" / "report.md").read_text()
    assert f"| ga | {100 * _ga_small_gap():.2f}% | – |" in markdown
    assert "![" not in markdown  # no figures given, none promised
    with (tmp_path / "out" / "summary.csv").open() as file:
        rows = list(csv.DictReader(file))
    ga = next(r for r in rows if (r["scale"], r["method"]) == ("small", "ga"))
    assert math.isclose(float(ga["mean_gap"]), _ga_small_gap())
    assert ga["optimal_share"] == "0.0"
    mip = next(r for r in rows if (r["scale"], r["method"]) == ("small", "mip"))
    assert mip["optimal_share"] == ""


def test_the_report_embeds_every_plot_relative_to_itself(results_file, tmp_path):
    report = build_report(read_results(results_file))
    out = tmp_path / "out"
    figures = write_plots(report, out / "plots")
    assert sorted(p.name for p in figures) == sorted(
        ["rewards.png", "times.png", "gaps.png", "convergence-small.png", "routes-small.png",
         "convergence-medium.png", "routes-medium.png"])
    write_report(report, out, figures)
    markdown = (out / "report.md").read_text()
    embedded = re.findall(r"!\[([^]]+)\]\(([^)]+)\)", markdown)
    assert [path for _, path in embedded] == [f"plots/{p.name}" for p in figures]
    assert all((out / path).is_file() for _, path in embedded)
    assert [caption for caption, _ in embedded] == list(figures.values())


def test_every_dash_in_a_table_is_explained_under_it():
    runs = [_run("small-00", "exact", 100, OPTIMAL, bound=100),
            _run("medium-00", "mip", 190, TIME_LIMIT, bound=200)]
    markdown = markdown_report(build_report(runs))
    summary = markdown.split("## Per scale and method")[1].split("##")[0]
    assert "| medium | mip | 1 | 1 | 0 | 190.0 | 190 | 190 | 1.00 | 5.00% | 5.00% | – |" in summary
    assert summary.rstrip().endswith(
        "– in `optimal_share`: optimum not proven for any instance of this scale.")
    headline = markdown.split("## Mean gap to UB")[1].split("##")[0]
    assert "– in `small gap`, `medium gap`: no run of this method on this scale" in headline


def test_methods_follow_one_order_in_every_report():
    """The benchmark's report and ``etop report`` of its records list methods alike:
    METHOD_ORDER, whatever order the records come in, then unknown methods alphabetically."""
    runs = [_run("small-00", method, 10) for method in ("pso", "zz", "ortools", "ga", "aa",
                                                        "aco", "exact")]
    assert build_report(runs).methods == ["exact", "ga", "aco", "pso", "ortools", "aa", "zz"]
    assert build_report(runs, methods=["ga"]).methods[:2] == ["ga", "exact"]
    assert method_order(BENCHMARK.methods) == list(BENCHMARK.methods)


def _ga_small_gap() -> float:
    reachable = etop.suite_instance("small-02").reachable_reward
    return (0.10 + 0.20 + 0.25 + 0.50 + (reachable - 70) / reachable) / 5


def test_scale_names_and_empty_input():
    assert [scale_of(n) for n in ("large-tight-03", "small-00", "p4.2.a", "foo-01")] == [
        "large-tight", "small", "chao-4", "other"]
    with pytest.raises(EtopError, match="no results"):
        build_report([])


def test_a_reward_above_the_bound_is_flagged():
    runs = [_run("small-00", "mip", 50, TIME_LIMIT, bound=60), _run("small-00", "ga", 70)]
    report = build_report(runs)
    assert report.bounds["small-00"].gap(70) == pytest.approx(-1 / 6)
    assert "**Warning**: on small-00 ga collected 70, above the UB 60" in markdown_report(report)
