"""The exact solver's root on named instances, without a time limit: its bounds and its work.

Each instance is solved by ``etop.solve(instance, "exact", max_nodes=1)``: the root (column
generation, ng growth, every cut round, the enumeration where the gap allows it) and no tree.
Without a time limit the solver is deterministic, so the counts (column generation rounds,
pricing calls by kind) are the same on any machine and compare two commits exactly; the
seconds are this machine's on the day. A 60 s run stops these roots wherever the clock
finds them, so its bounds and proofs move with the machine's speed; this does not.

Usage (from the repository root, one process)::

    python benchmarks/root_work.py [--instances p4.3.k,p4.4.t,p4.2.j,p4.3.n] [--threads 2]

``--threads`` is the exact solver's ``threads`` (1: the two halves of each labelling one after
the other; the counts are the same either way, the seconds are not).
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import etop  # noqa: E402 - the thread limits must be set before numba loads
from etop.solvers import get_solver  # noqa: E402

COLUMNS = (("instance", 9), ("status", 8), ("reward", 6), ("lp", 9), ("root", 9), ("cg", 4),
           ("heur", 5), ("exact", 5), ("exact s", 7), ("root cg s", 9), ("cuts s", 6),
           ("enum s", 6), ("total s", 7))


def row(name: str, instance: etop.Instance, threads: int) -> list[str]:
    """The table's cells for the root of ``instance``, named ``name``."""
    result = etop.solve(instance, "exact", max_nodes=1, threads=threads)
    stats = result.stats

    def number(value: float | None, digits: int) -> str:
        return "-" if value is None else f"{value:.{digits}f}"

    return [name, result.status, f"{result.reward:g}", number(stats["lp_bound"], 2),
            number(stats["root_bound"], 2), str(stats["cg_iterations"]),
            str(stats["heuristic_pricing_calls"]), str(stats["exact_pricing_calls"]),
            number(stats["exact_pricing_seconds"], 1),
            number(stats.get("seconds_root_column_generation", 0.0), 1),
            number(stats.get("seconds_cuts", 0.0), 1),
            number(stats.get("seconds_enumeration", 0.0), 1), number(result.seconds, 1)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--instances", default="p4.3.k,p4.4.t,p4.2.j,p4.3.n",
                        help="comma-separated instance names")
    parser.add_argument("--threads", type=int, choices=(1, 2), default=2,
                        help="the exact solver's labelling threads")
    args = parser.parse_args()
    names = [name for name in args.instances.split(",") if name]
    if not names:
        parser.error("--instances names no instance")
    try:
        instances = {name: etop.suite_instance(name) for name in names}
    except etop.EtopError as exc:
        parser.error(str(exc))
    get_solver("exact").prepare()
    print(" ".join(f"{title:>{width}}" for title, width in COLUMNS), flush=True)
    for name, instance in instances.items():
        cells = row(name, instance, args.threads)
        print(" ".join(f"{cell:>{width}}" for cell, (_, width) in zip(cells, COLUMNS, strict=True)),
              flush=True)


if __name__ == "__main__":
    main()
