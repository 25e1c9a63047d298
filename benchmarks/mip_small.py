"""Flow MIP (models/flow_mip.py) on the small suite: one row per instance to a CSV.

Usage: python benchmarks/mip_small.py [--time-limit 300] [--speed-classes true|false]
       [--instances 0,1,...] [--incumbent-method greedy] [--out results/mip_small.csv]

Columns: instance, status, incumbent, bound, gap, seconds, rounds, cuts (rounds = MIP solves of
the separation loop, cuts = GSECs added at the LP relaxation and for integer subtours).
Runs one instance at a time, single-threaded; rows are flushed as they finish.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import etop

COLUMNS = ("instance", "status", "incumbent", "bound", "gap", "seconds", "rounds", "cuts")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--time-limit", type=float, default=300.0)
    parser.add_argument("--speed-classes", choices=("true", "false"), default="true")
    parser.add_argument("--instances", default="", help="comma-separated suite indices")
    parser.add_argument("--incumbent-method", default="greedy",
                        help="registered heuristic for the warm start ('' for none)")
    parser.add_argument("--out", type=Path, default=Path("results/mip_small.csv"))
    args = parser.parse_args(argv)
    instances = etop.suite("small")
    if args.instances:
        instances = [instances[int(i)] for i in args.instances.split(",")]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with args.out.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(COLUMNS)
        for instance in instances:
            result = etop.solve(instance, "mip", time_limit=args.time_limit,
                                speed_classes=args.speed_classes == "true",
                                incumbent_method=args.incumbent_method)
            row = (instance.name, result.status, f"{result.reward:g}", f"{result.bound:g}",
                   f"{result.gap:.4f}", f"{result.seconds:.1f}", result.stats["rounds"],
                   result.stats["cuts"])
            writer.writerow(row)
            handle.flush()
            print(",".join(map(str, row)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
