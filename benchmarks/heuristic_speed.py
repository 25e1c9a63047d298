"""Per-iteration speed of etop's GA, ACO and PSO against the paper's original code.

Runs each method with its default (paper) parameters on generated small (5x30) and large
(15x90) instances, after a short warm-up run that loads or compiles the numba kernels, and
reads the time per generation/iteration from the Result history: ``(t_last - t_first) /
(entries - 1)`` summed over the runs. "original" is the original code's time per iteration
measured on this machine (docs/background.md §6); "target" is original / 20. The "cpu" column
is the process CPU time per iteration over the same runs, a check on how much of the wall time
other jobs on the shared machine took.

Usage: nice python benchmarks/heuristic_speed.py [--seeds 1 2] [--out results/heuristic_speed.txt]
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numba
import numpy as np

import etop

#: The original code's ms per generation/iteration (docs/background.md §6).
ORIGINAL_MS = {("ga", "small"): 5.3, ("ga", "large"): 22.6,
               ("pso", "small"): 4.6, ("pso", "large"): 38.5,
               ("aco", "small"): 190.0, ("aco", "large"): 1570.0}
WARM_UP = {"ga": {"max_generations": 2}, "aco": {"iterations": 1, "groups": 2},
           "pso": {"iterations": 2}}
SCALES = ("small", "large")


def measure(method: str, scale: str, seeds: list[int]) -> dict:
    etop.solve(etop.generate(scale, seeds[0]), method, seed=0, **WARM_UP[method])
    span = steps = cpu = 0.0
    rewards = []
    for seed in seeds:
        instance = etop.generate(scale, seed)
        cpu_start = time.process_time()
        result = etop.solve(instance, method, seed=seed)
        cpu_used = time.process_time() - cpu_start
        history = result.history
        span += history[-1][0] - history[0][0]
        steps += len(history) - 1
        # CPU time of the whole run, spread over all its iterations (setup included).
        cpu += cpu_used * (len(history) - 1) / len(history)
        rewards.append(result.reward)
        assert etop.evaluate(instance, result.routes).feasible
    return {"ms": 1e3 * span / steps, "cpu_ms": 1e3 * cpu / steps, "iterations": steps,
            "reward": float(np.mean(rewards))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2],
                        help="instance seeds (etop.generate(scale, seed)); run seed = same")
    parser.add_argument("--methods", nargs="+", default=["ga", "pso", "aco"])
    parser.add_argument("--out", type=Path, default=None, help="also write the table here")
    args = parser.parse_args()
    lines = [f"etop heuristic speed, {time.strftime('%Y-%m-%d %H:%M')}, python "
             f"{platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}, "
             f"instance seeds {args.seeds}, default (paper) parameters",
             f"{'method':6} {'scale':6} {'ms/iter':>9} {'cpu ms':>8} {'target':>8} "
             f"{'original':>9} {'speed-up':>9} {'iters':>7} {'reward':>7}"]
    print("\n".join(lines), flush=True)
    for method in args.methods:
        for scale in SCALES:
            row = measure(method, scale, args.seeds)
            original = ORIGINAL_MS[method, scale]
            lines.append(f"{method:6} {scale:6} {row['ms']:9.3f} {row['cpu_ms']:8.3f} "
                         f"{original / 20:8.3f} {original:9.1f} {original / row['ms']:8.1f}x "
                         f"{row['iterations']:7.0f} {row['reward']:7.1f}")
            print(lines[-1], flush=True)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
