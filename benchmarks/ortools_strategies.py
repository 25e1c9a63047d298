"""Compare OR-Tools first-solution strategies (heuristics/ortools_routing.py) by measurement.

Usage: python benchmarks/ortools_strategies.py [--time-limit 1.0] [--medium 3]

Runs every strategy with guided local search for ``--time-limit`` seconds on the 10 instances of
etop.suite("small") and the first ``--medium`` instances of etop.suite("medium"). Prints one line
per instance (reward of each strategy, the first solution's reward in brackets) and a summary
per strategy: total reward per suite, instances where it is best (ties count), mean seconds to
its last improvement. One run per cell: OR-Tools' time-limited search is not reproducible to
the solution, so small differences are noise.
"""

from __future__ import annotations

import argparse
import sys

import etop

STRATEGIES = ("PATH_CHEAPEST_ARC", "PARALLEL_CHEAPEST_INSERTION", "BEST_INSERTION",
              "ALL_UNPERFORMED")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--time-limit", type=float, default=1.0)
    parser.add_argument("--medium", type=int, default=3)
    args = parser.parse_args(argv)
    groups = {"small": etop.suite("small"), "medium": etop.suite("medium")[: args.medium]}
    print(f"OR-Tools first-solution strategies, GLS, time limit {args.time_limit:g} s per run")
    print("instance   " + " ".join(f"{s[:27]:>28}" for s in STRATEGIES))
    totals = {(g, s): 0.0 for g in groups for s in STRATEGIES}
    wins = dict.fromkeys(totals, 0)
    settle = dict.fromkeys(totals, 0.0)
    for group, instances in groups.items():
        for instance in instances:
            results = {s: etop.solve(instance, "ortools", time_limit=args.time_limit,
                                     first_solution=s) for s in STRATEGIES}
            best = max(r.reward for r in results.values())
            cells = []
            for strategy, result in results.items():
                first = result.history[0][1] if result.history else 0.0
                cells.append(f"{result.reward:>20g} ({first:>5g})")
                totals[group, strategy] += result.reward
                wins[group, strategy] += result.reward == best
                settle[group, strategy] += result.history[-1][0] if result.history else 0.0
            print(f"{instance.name:<10} " + " ".join(f"{c:>28}" for c in cells), flush=True)
    print("\nsummary (total reward / instances best / mean s to last improvement)")
    for group, instances in groups.items():
        for strategy in STRATEGIES:
            print(f"{group:<7} {strategy:<28} total {totals[group, strategy]:>7g}  "
                  f"best {wins[group, strategy]:>2}/{len(instances)}  "
                  f"last improvement {settle[group, strategy] / len(instances):.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
