"""``best`` (etop's ALNS) against PyVRP (and any other method) at equal time per run.

Usage (from the repository root; ``pip install '.[peers]'`` for PyVRP)::

    python benchmarks/heuristic_peers.py --suites small medium-tight large-tight \
        --methods best pyvrp --time-limits 1 2 --seeds 3 [--jobs 1] [--out results/peers]

Every (suite instance, method, time limit, seed) runs once through ``etop.run_batch`` (so a
rerun resumes; records in ``<out>/runs.jsonl``), one run per process at a time unless
``--jobs`` says otherwise: runs in parallel share the machine's cores and memory bandwidth.

The reference of an instance is its best upper bound: the exact solver's, the least of
those in ``results/bounds.csv`` (the exact runs of the committed benchmark) and
``results/optima_<suite>.csv`` (``benchmarks/exact_optima.py``), proven when either proves it;
for a Chao instance the best-known value of Kim, Li & Lim (2013) (``best known``); else the
best reward any run here reached (``best found``; then a gap says how far a method is from the
others, not from the optimum). ``--sample N`` keeps every N-th instance of each suite.
Writes ``<out>/gaps.csv`` (mean gap per suite, method and time limit, with the instances whose
proven optimum a method's median seed reached) and prints it as a Markdown table.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
import time
from collections import defaultdict
from pathlib import Path

import etop
from etop.batch import read_results

ROOT = Path(__file__).resolve().parents[1]
FIELDS = ("suite", "method", "time_limit", "instances", "runs", "mean_gap", "max_gap",
          "median_seed_optimal", "reference", "mean_seconds")


def reference_bounds(path: Path) -> dict[str, tuple[float, bool]]:
    """Instance -> (upper bound, proven): the least bound of a committed bounds table and of
    the ``optima_*.csv`` tables beside it."""
    found: dict[str, tuple[float, bool]] = {}

    def keep(instance: str, bound: float, proven: bool) -> None:
        known = found.get(instance)
        found[instance] = (bound, proven) if known is None else (
            min(known[0], bound), known[1] or proven)

    if path.is_file():
        with path.open(newline="") as file:
            for row in csv.DictReader(file):
                keep(row["instance"], float(row["ub"]), row["proven"] == "True")
    for table in sorted(path.parent.glob("optima_*.csv")):
        with table.open(newline="") as file:
            for row in csv.DictReader(file):
                if row["bound"]:  # empty when a run found no bound
                    keep(row["instance"], float(row["bound"]), row["status"] == "optimal")
    return found


def _reference(instance: str, bounds: dict[str, tuple[float, bool]],
               best_found: float) -> tuple[float, bool, str]:
    """(reference value, proven optimum, kind) of an instance; see the module docstring."""
    if instance in bounds:
        return bounds[instance][0], bounds[instance][1], "exact bound"
    if etop.chao.is_instance_name(instance):
        return etop.chao.best_known(instance), False, "best known"
    return best_found, False, "best found"


def summarise(results: list[etop.Result], bounds: dict[str, tuple[float, bool]],
              suite_of: dict[str, str]) -> list[dict]:
    best_found: dict[str, float] = defaultdict(float)
    for result in results:
        best_found[result.instance] = max(best_found[result.instance], result.reward)
    groups: dict[tuple, list[etop.Result]] = defaultdict(list)
    for result in results:
        groups[(suite_of[result.instance], result.method, result.time_limit)].append(result)
    rows = []
    for (suite, method, limit), runs in sorted(groups.items(), key=lambda item: (
            item[0][0], item[0][2] or 0, item[0][1])):
        gaps, optimal, kinds = [], 0, set()
        by_instance: dict[str, list[float]] = defaultdict(list)
        for run in runs:
            reference, _, kind = _reference(run.instance, bounds, best_found[run.instance])
            kinds.add(kind)
            gaps.append(0.0 if reference <= 0 else max(0.0, (reference - run.reward)
                                                         / reference))
            by_instance[run.instance].append(run.reward)
        for instance, rewards in by_instance.items():
            reference, proven, _ = _reference(instance, bounds, best_found[instance])
            optimal += proven and statistics.median_low(rewards) >= reference - 1e-6
        rows.append({
            "suite": suite, "method": method, "time_limit": limit,
            "instances": len(by_instance), "runs": len(runs),
            "mean_gap": round(statistics.fmean(gaps), 6), "max_gap": round(max(gaps), 6),
            "median_seed_optimal": optimal,
            "reference": " + ".join(sorted(kinds)),
            "mean_seconds": round(statistics.fmean(r.seconds for r in runs), 3)})
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--suites", nargs="+", default=["small", "medium-tight", "large-tight"])
    parser.add_argument("--methods", nargs="+", default=["best", "pyvrp"])
    parser.add_argument("--time-limits", nargs="+", type=float, default=[1.0, 2.0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--out", default="results/peers")
    parser.add_argument("--bounds", default=str(ROOT / "results" / "bounds.csv"))
    parser.add_argument("--sample", type=int, default=1, metavar="N",
                        help="every N-th instance of each suite (default all)")
    args = parser.parse_args(argv)

    out = Path(args.out)
    members = {name: etop.suite(name)[:: args.sample] for name in args.suites}
    instances = [instance for name in args.suites for instance in members[name]]
    suite_of = {instance.name: name for name in args.suites for instance in members[name]}
    started = time.perf_counter()
    for limit in args.time_limits:
        etop.run_batch(instances, args.methods, args.seeds, out=out / "runs.jsonl",
                       time_limit=limit, jobs=args.jobs, progress=sys.stderr.isatty())
    wanted = set(args.time_limits)
    results = [r for r in read_results(out / "runs.jsonl")
               if r.instance in suite_of and r.method in args.methods and r.time_limit in wanted
               and (r.seed is None or r.seed < args.seeds)]
    errors = [r for r in results if r.status == "error"]
    if errors:
        print(f"{len(errors)} runs ended in error, e.g. {errors[0].instance} / "
              f"{errors[0].method}: {errors[0].message}", file=sys.stderr)
    rows = summarise([r for r in results if r.status != "error"],
                     reference_bounds(Path(args.bounds)), suite_of)
    with (out / "gaps.csv").open("w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    print("| suite | method | s/run | mean gap | max gap | median seed optimal | reference |")
    print("|---|---|---|---|---|---|---|")
    for row in rows:
        print(f"| {row['suite']} | {row['method']} | {row['time_limit']:g} | "
              f"{100 * row['mean_gap']:.2f}% | {100 * row['max_gap']:.2f}% | "
              f"{row['median_seed_optimal']}/{row['instances']} | {row['reference']} |")
    print(f"{len(results)} runs, {time.perf_counter() - started:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
