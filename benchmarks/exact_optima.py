"""Proven optima and bounds of the exact solver (branch-and-price) on the named suites.

Usage (from the repository root, one thread)::

    nice /work/venv/bin/python benchmarks/exact_optima.py [--suites small medium large
        medium-tight large-tight] [--time-limit 10] [--out results]

Writes ``<out>/optima_<suite>.csv`` with one row per instance: instance, optimum (the reward
when proven, else empty), best (reward of the best plan), lp_bound (column-generation LP value,
or a Lagrangian bound: when it did not converge, or with integer rewards one that rounds down as
the LP value; None when a plan collecting every reachable
target settled the instance before column generation), bound (the valid upper bound returned),
gap ((bound - best) / bound), seconds, root_bound, nodes, cuts, columns, enumerated_routes,
proof, status. Every suite uses ``--time-limit`` seconds per instance (``--time-limit 0``: no
limit). Prints a summary table.
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import etop  # noqa: E402 - the thread limits must be set before numba loads

FIELDS = ("instance", "optimum", "best", "lp_bound", "bound", "gap", "seconds", "root_bound",
          "nodes", "cuts", "columns", "enumerated_routes", "proof", "status")


def run_suite(name: str, time_limit: float | None) -> list[dict]:
    rows = []
    for instance in etop.suite(name):
        start = time.perf_counter()
        result = etop.solve(instance, "exact", time_limit=time_limit)
        seconds = time.perf_counter() - start
        stats = result.stats
        rows.append({
            "instance": instance.name,
            "optimum": result.reward if result.status == "optimal" else "",
            "best": result.reward,
            "lp_bound": stats["lp_bound"],
            "bound": result.bound,
            "gap": round(result.gap or 0.0, 6),
            "seconds": round(seconds, 2),
            "root_bound": stats.get("root_bound"),
            "nodes": stats.get("nodes"),
            "cuts": stats.get("cuts"),
            "columns": stats["columns"],
            "enumerated_routes": stats["enumerated_routes"],
            "proof": stats["proof"] or "",
            "status": result.status,
        })
        print(" ".join(f"{rows[-1][key]!s:>12}" if key != "instance" else f"{instance.name:<10}"
                       for key in FIELDS), flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--suites", nargs="+",
                        default=["small", "medium", "large", "medium-tight", "large-tight"])
    parser.add_argument("--time-limit", type=float, default=10.0,
                        help="seconds per instance (0: no limit)")
    parser.add_argument("--out", type=Path, default=Path("results"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    # Compile the labeller before timing anything (numba caches it on disk afterwards).
    etop.solve(etop.generate("small", 0, num_targets=8, num_uavs=2), "exact")
    print(" ".join(f"{key:>12}" if key != "instance" else f"{key:<10}" for key in FIELDS))
    for name in args.suites:
        rows = run_suite(name, args.time_limit or None)
        with open(args.out / f"optima_{name}.csv", "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=FIELDS)
            writer.writeheader()
            writer.writerows(rows)
        seconds = [row["seconds"] for row in rows]
        proven = sum(row["status"] == "optimal" for row in rows)
        print(f"# {name}: {proven}/{len(rows)} proven, seconds max {max(seconds):.2f} median "
              f"{statistics.median(seconds):.2f}, max gap {max(r['gap'] for r in rows):.4%}",
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
