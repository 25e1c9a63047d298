"""Per-run cost of each heuristic, to choose the benchmark's time limits.

One run per (suite, method) on the suite's first instance with a generous time limit; the
recorded history gives the best reward reached after t seconds for every t, so one run shows
what each candidate time limit would buy. Also reports when the method stops by its own rule.

Usage: python benchmarks/measure_costs.py [--suites small,medium,large] [--time-limit 20]
"""

from __future__ import annotations

import argparse
import time

import etop

CHECKPOINTS = (0.25, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 20.0)


def reward_at(history: list[list[float]], seconds: float) -> float | None:
    """Best reward recorded at or before ``seconds`` (None: nothing yet)."""
    reached = [best for t, best in history if t <= seconds]
    return max(reached) if reached else None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--suites", default="small,medium,large,medium-tight,large-tight")
    parser.add_argument("--methods", default="ga,aco,pso,ortools")
    parser.add_argument("--time-limit", type=float, default=20.0)
    args = parser.parse_args()
    checkpoints = [t for t in CHECKPOINTS if t <= args.time_limit]
    print("suite instance method seconds reward status | reward at " +
          " ".join(f"{t:g}s" for t in checkpoints))
    for name in args.suites.split(","):
        instance = etop.suite(name)[0]
        for method in args.methods.split(","):
            start = time.perf_counter()
            result = etop.solve(instance, method, seed=0, time_limit=args.time_limit)
            wall = time.perf_counter() - start
            curve = " ".join(f"{reward_at(result.history, t) or 0:g}" for t in checkpoints)
            print(f"{name} {instance.name} {method} {wall:.1f} {result.reward:g} "
                  f"{result.status} | {curve}", flush=True)


if __name__ == "__main__":
    main()
