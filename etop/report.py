"""Gap reports over batch results: per scale and method, per instance, and each instance's bound.

The **upper bound** UB of an instance is, in this order of preference:

1. the proven optimum: the reward of a run with status ``optimal``, or a recorded bound that
   some run's reward reaches (source ``optimal (<method>)``);
2. else the smallest bound any run recorded (source ``bound (<method>)``);
3. else the instance's reachable reward, when the instance is known (a suite member, or one
   passed in ``instances``; source ``reachable reward``);
4. else none: the gap of that instance's runs is unknown.

The gap of a run is ``(UB - reward) / UB`` (0 when UB is 0). A run "reached the optimum" when
the optimum is proven and its reward equals it. Runs with status ``error`` are counted but
left out of the reward, time and gap figures. An instance's **scale** is its suite name
(``medium-tight`` for ``medium-tight-03``, ``chao-4`` for ``p4.2.a``); other names form the
scale ``other``.
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from statistics import fmean
from typing import Any

from etop.batch import result_key
from etop.errors import EtopError
from etop.instance import Instance
from etop.result import ERROR, OPTIMAL, Result
from etop.suites import SUITES, suite_instance, suite_of

#: Rewards closer than this count as equal (rewards are sums of target rewards).
REWARD_TOLERANCE = 1e-6

#: Methods in reading order: the exact methods (their bounds are the reference), the paper's
#: heuristics in the paper's order, then the other heuristics.
METHOD_ORDER = ("exact", "mip", "ga", "aco", "pso", "ortools", "best", "pyvrp", "greedy")


def scale_of(instance_name: str) -> str:
    """The suite an instance name belongs to (``large-tight-03`` -> ``large-tight``,
    ``p4.2.a`` -> ``chao-4``), else ``other``."""
    return suite_of(instance_name) or "other"


@dataclass(frozen=True)
class Bound:
    """The upper bound used for one instance's gaps."""

    instance: str
    value: float | None
    source: str
    proven: bool
    best_reward: float
    best_method: str

    def gap(self, reward: float) -> float | None:
        if self.value is None:
            return None
        return 0.0 if self.value <= 0 else (self.value - reward) / self.value

    def reaches(self, reward: float) -> bool:
        return self.proven and reward >= self.value - REWARD_TOLERANCE


def known_instance(name: str, instances: Mapping[str, Instance]) -> Instance | None:
    """The instance named ``name``: from ``instances``, else rebuilt as a suite member."""
    if name in instances:
        return instances[name]
    if scale_of(name) == "other":
        return None
    try:
        return suite_instance(name)
    except EtopError:
        return None


def instance_bounds(results: Iterable[Result],
                    instances: Mapping[str, Instance] | None = None) -> dict[str, Bound]:
    """The UB of every instance in ``results`` (see the module doc for the order)."""
    by_instance: dict[str, list[Result]] = {}
    for result in results:
        by_instance.setdefault(result.instance, []).append(result)
    bounds = {}
    for name, runs in by_instance.items():
        ok = [run for run in runs if run.status != ERROR]
        best = max(ok, key=lambda run: run.reward, default=None)
        best_reward = best.reward if best else 0.0
        best_method = best.method if best else ""
        optimal = [run for run in ok if run.status == OPTIMAL]
        bounded = [run for run in ok if run.bound is not None and math.isfinite(run.bound)]
        tightest = min(bounded, key=lambda run: run.bound, default=None)
        if optimal:
            value, source, proven = optimal[0].reward, f"optimal ({optimal[0].method})", True
        elif tightest is not None:
            proven = best_reward >= tightest.bound - REWARD_TOLERANCE
            value = tightest.bound
            how = tightest.stats.get("bound_source") if isinstance(tightest.stats, dict) else None
            origin = f"{tightest.method}: {how}" if how else tightest.method
            source = f"{'optimal' if proven else 'bound'} ({origin})"
        else:
            instance = known_instance(name, instances or {})
            value = None if instance is None else instance.reachable_reward
            proven = value is not None and best_reward >= value - REWARD_TOLERANCE
            source = "none" if value is None else (
                "optimal (reachable reward)" if proven else "reachable reward")
        bounds[name] = Bound(name, value, source, proven, best_reward, best_method)
    return bounds


def _stats(runs: Sequence[Result], bounds: Mapping[str, Bound]) -> dict[str, Any]:
    """The figures of one group of runs (one method on one scale, or on one instance)."""
    ok = [run for run in runs if run.status != ERROR]
    rewards = [run.reward for run in ok]
    gaps = [g for g in (bounds[run.instance].gap(run.reward) for run in ok) if g is not None]
    with_optimum = [run for run in ok if bounds[run.instance].proven]
    return {
        "runs": len(runs),
        "errors": len(runs) - len(ok),
        "mean_reward": fmean(rewards) if rewards else None,
        "max_reward": max(rewards, default=None),
        "min_reward": min(rewards, default=None),
        "mean_seconds": fmean(run.seconds for run in ok) if ok else None,
        "mean_gap": fmean(gaps) if gaps else None,
        "max_gap": max(gaps, default=None),
        "optimal_share": (sum(bounds[run.instance].reaches(run.reward) for run in with_optimum)
                          / len(with_optimum)) if with_optimum else None,
    }


@dataclass
class Report:
    """Tables as lists of row dicts (column name -> value), ready for CSV and Markdown.

    ``summary``: one row per (scale, method); ``per_instance``: one row per (instance,
    method); ``bounds``: the UB of each instance. ``results`` are the runs the report covers;
    ``scales`` and ``methods`` give the order of rows, columns and plot series.
    """

    results: list[Result]
    bounds: dict[str, Bound]
    summary: list[dict[str, Any]]
    per_instance: list[dict[str, Any]]
    scales: list[str]
    methods: list[str]

    def bound_rows(self) -> list[dict[str, Any]]:
        return [{"scale": scale_of(b.instance), "instance": b.instance, "ub": b.value,
                 "ub_source": b.source, "proven": b.proven, "best_reward": b.best_reward,
                 "best_method": b.best_method} for b in self.bounds.values()]

    def gaps(self, scale: str, method: str) -> list[float]:
        """Per-run gaps of one method on one scale (for box plots)."""
        gaps = (self.bounds[r.instance].gap(r.reward) for r in self.results
                if r.status != ERROR and r.method == method and scale_of(r.instance) == scale)
        return [gap for gap in gaps if gap is not None]


def _scales(results: Sequence[Result]) -> list[str]:
    """The scales present, suites in SUITES order, then ``other``."""
    found = {scale_of(result.instance) for result in results}
    return [name for name in (*SUITES, "other") if name in found]


def method_order(found: Iterable[str], first: Sequence[str] = ()) -> list[str]:
    """The order of methods in every table and plot: those in ``first`` as given, then the
    rest in :data:`METHOD_ORDER`, then any others alphabetically (only methods in
    ``found``)."""
    found = set(found)
    ranked = [*first, *METHOD_ORDER, *sorted(found)]
    return [method for method in dict.fromkeys(ranked) if method in found]


def build_report(results: Iterable[Result], instances: Mapping[str, Instance] | None = None,
                 methods: Sequence[str] = ()) -> Report:
    """Summarise ``results``; a run recorded twice (same run key) counts once (the last).

    ``instances`` supply the reachable-reward bound of non-suite instances; ``methods`` come
    first in tables and plots, the others follow in :func:`method_order`.
    """
    unique = list({result_key(result): result for result in results}.values())
    if not unique:
        raise EtopError("no results to report")
    methods = method_order((result.method for result in unique), methods)
    unique.sort(key=lambda r: (r.instance, methods.index(r.method),
                               -1 if r.seed is None else r.seed))
    scales = _scales(unique)
    bounds = dict(sorted(instance_bounds(unique, instances).items(),
                         key=lambda item: (scales.index(scale_of(item[0])), item[0])))
    summary = []
    for scale in scales:
        for method in methods:
            runs = [r for r in unique if r.method == method and scale_of(r.instance) == scale]
            if runs:
                summary.append({"scale": scale, "method": method,
                                "instances": len({r.instance for r in runs}),
                                **_stats(runs, bounds)})
    per_instance = []
    for name in bounds:
        for method in methods:
            runs = [r for r in unique if r.method == method and r.instance == name]
            if runs:
                per_instance.append({"scale": scale_of(name), "instance": name,
                                     "method": method, **_stats(runs, bounds),
                                     "ub": bounds[name].value,
                                     "ub_source": bounds[name].source})
    return Report(unique, bounds, summary, per_instance, scales, methods)


# ---- output --------------------------------------------------------------------------------
def _cell(value: Any, column: str) -> str:
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if column.endswith(("gap", "share")):
            return f"{100 * value:.2f}%"
        if column.endswith("seconds"):
            return f"{value:.2f}"
        return f"{value:.1f}" if column.startswith("mean") else f"{value:g}"
    return str(value)


def markdown_table(rows: Sequence[Mapping[str, Any]], columns: Sequence[str] | None = None) -> str:
    """A GitHub Markdown table (gaps and shares in percent, None as a dash)."""
    if not rows:
        return "(no rows)\n"
    columns = list(columns or rows[0])
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_cell(row.get(c), c) for c in columns) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def csv_text(rows: Sequence[Mapping[str, Any]]) -> str:
    """CSV with full-precision numbers and empty cells for None."""
    buffer = io.StringIO()
    if rows:
        writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows({k: ("" if v is None else v) for k, v in row.items()} for row in rows)
    return buffer.getvalue()


def headline_rows(report: Report) -> list[dict[str, Any]]:
    """Mean gap to UB, one row per method, one column per scale."""
    cells = {(row["scale"], row["method"]): row["mean_gap"] for row in report.summary}
    return [{"method": method, **{f"{scale} gap": cells.get((scale, method))
                                  for scale in report.scales}}
            for method in report.methods]


#: What a dash means in each column that can hold one, per table.
_DASH_MEANINGS = {
    "headline": {"gap": "no run of this method on this scale has a known UB"},
    "summary": {"optimal_share": "optimum not proven for any instance of this scale",
                "mean_gap": "no UB known for any instance of this scale",
                "max_gap": "no UB known for any instance of this scale",
                "reward": "every run of this method failed",
                "seconds": "every run of this method failed"},
    "bounds": {"ub": "no bound known for this instance"},
    "per_instance": {"optimal_share": "the optimum of this instance is not proven",
                     "gap": "no UB known for this instance",
                     "ub": "no UB known for this instance",
                     "reward": "every run of this method failed",
                     "seconds": "every run of this method failed"},
}


def _dash_note(rows: Sequence[Mapping[str, Any]], table: str) -> str:
    """One line under a table saying what its dashes mean (empty when it has none)."""
    dashed = [column for column in (rows[0] if rows else ())
              if any(row.get(column) is None for row in rows)]
    columns_by_meaning: dict[str, list[str]] = {}
    for column in dashed:
        meaning = next((meaning for key, meaning in _DASH_MEANINGS[table].items()
                        if column.endswith(key)), "no value")
        columns_by_meaning.setdefault(meaning, []).append(f"`{column}`")
    notes = [f"{', '.join(columns)}: {meaning}" for meaning, columns in columns_by_meaning.items()]
    return f"– in {'; in '.join(notes)}.\n" if notes else ""


def _table(rows: Sequence[Mapping[str, Any]], table: str) -> str:
    return markdown_table(rows) + _dash_note(rows, table)


def markdown_report(report: Report, figures: Mapping[str, str] | None = None) -> str:
    """The whole report as one Markdown document; ``figures`` (image path relative to the
    document -> caption) are embedded after the summary tables, in their order."""
    sources: dict[str, int] = {}
    for bound in report.bounds.values():
        sources[bound.source] = sources.get(bound.source, 0) + 1
    proven = sum(b.proven for b in report.bounds.values())
    parts = [
        "# etop batch report\n",
        f"{len(report.results)} runs on {len(report.bounds)} instances; UB proven optimal "
        f"on {proven}. Gap = (UB - reward) / UB with UB the proven optimum, else the best "
        "recorded bound (source per instance below). UB sources: "
        + ", ".join(f"{source} on {count}" for source, count in sorted(sources.items()))
        + ".\n",
        *[f"**Warning**: on {b.instance} {b.best_method} collected {b.best_reward:g}, above "
          f"the UB {b.value:g} ({b.source}): that bound or optimum claim is wrong.\n"
          for b in report.bounds.values()
          if b.value is not None and b.best_reward > b.value + REWARD_TOLERANCE],
        "## Mean gap to UB per method and scale\n",
        _table(headline_rows(report), "headline"),
        "## Per scale and method\n",
        "`optimal_share`: the share of a method's runs on instances with a proven optimum "
        "that reach it; rewards and seconds leave out runs that failed (`errors`).\n",
        _table(report.summary, "summary"),
    ]
    if figures:
        parts += ["## Figures\n",
                  *[f"![{caption}]({path})\n\n{caption}.\n"
                    for path, caption in figures.items()]]
    parts += [
        "## Bounds per instance\n",
        _table(report.bound_rows(), "bounds"),
        "## Per instance and method\n",
        _table(report.per_instance, "per_instance"),
    ]
    return "\n".join(parts)


def write_report(report: Report, out: str | os.PathLike,
                 figures: Mapping[str | os.PathLike, str] | None = None) -> list[Path]:
    """Write report.md, summary.csv, instances.csv and bounds.csv into ``out``; report.md
    embeds ``figures`` (image file -> caption, e.g. from
    :func:`etop.plotting.write_plots`) by their paths relative to ``out``. Returns the paths
    written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    embedded = {Path(os.path.relpath(path, out)).as_posix(): caption
                for path, caption in (figures or {}).items()}
    files = {"report.md": markdown_report(report, embedded),
             "summary.csv": csv_text(report.summary),
             "instances.csv": csv_text(report.per_instance),
             "bounds.csv": csv_text(report.bound_rows())}
    written = []
    for name, text in files.items():
        (out / name).write_text(text, encoding="utf-8")
        written.append(out / name)
    return written
