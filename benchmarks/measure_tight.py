"""Choose the T_max factor of the tight suites: for each factor, how much reward the best
known plan (best of greedy and the exact solver's incumbent) leaves uncollected, and whether
the exact solver's bound proves that some reward must be left.

Usage: python benchmarks/measure_tight.py [--factors 0.6,0.7] [--time-limit 5]
Prints one line per instance and a summary per (scale, factor).
"""

from __future__ import annotations

import argparse
import time

import etop


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--factors", default="0.6,0.7")
    parser.add_argument("--scales", default="medium,large")
    parser.add_argument("--time-limit", type=float, default=5.0, help="exact solver, seconds")
    args = parser.parse_args()
    for scale in args.scales.split(","):
        for factor in (float(f) for f in args.factors.split(",")):
            left, proven, worst = 0, 0, 1.0
            for base in etop.suite(scale):
                instance = base.replace(tmax=base.tmax * factor)
                start = time.perf_counter()
                greedy = etop.solve(instance, "greedy")
                exact = etop.solve(instance, "exact", time_limit=args.time_limit)
                best = max(greedy.reward, exact.reward)
                bound = min(exact.bound if exact.bound is not None else instance.total_reward,
                            instance.total_reward)
                left += best < instance.total_reward
                proven += bound < instance.total_reward
                worst = min(worst, 1 - best / instance.total_reward)
                print(f"{scale:6s} x{factor:.2f} {base.name}: total {instance.total_reward:g} "
                      f"reachable {instance.reachable_reward:g} greedy {greedy.reward:g} "
                      f"exact {exact.reward:g} bound {bound:g} ({exact.status}) "
                      f"{time.perf_counter() - start:.1f} s", flush=True)
            print(f"== {scale} x{factor:.2f}: best plan < total on {left}/10, bound < total "
                  f"on {proven}/10, smallest uncollected share {100 * worst:.1f}%", flush=True)


if __name__ == "__main__":
    main()
