"""Seconds of the exact solver's pricing calls on Chao instances with long routes.

Two measurements, both deterministic (work limits only, no time limit), so that two commits
can be compared:

Each figure is the seconds of whole ``ClassPricer`` calls (both labelling directions, the
join, decoding the routes), one run each: differences of a few per cent are within the
machine's noise.

* **one call at fixed prices**: one exact pricing call per instance and price level ``s``,
  each target's value being ``(1 - s) x`` its reward (no cuts): the heavy calls of a root
  whose routes hold 25-50 targets;
* **whole solves**: ``etop.solve(instance, "exact")``, the seconds summed over every
  ``ClassPricer.price`` and ``ClassPricer.enumerate`` call (heuristic, exact, relaxed,
  enumeration) (the same tree on two commits
  gives the same calls).

The kernels are compiled before the first measurement.

Usage (from the repository root, one process)::

    python benchmarks/pricing_speed.py [--price-instances p4.2.s,p4.3.n,p7.2.n,p5.2.v]
        [--solve-instances p4.3.h,p4.4.k,p5.3.s,p7.3.j]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import etop  # noqa: E402 - the thread limits must be set before numba loads
from etop.models import pricing  # noqa: E402
from etop.models.branch_price import Problem  # noqa: E402
from etop.solvers import get_solver  # noqa: E402

PRICE_LEVELS = (0.9, 0.97)
MAX_LABELS = 3_000_000
MAX_COLUMNS = 40


class LabellingClock:
    """Wraps the pricer's two labelling entry points and sums their seconds and calls."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.calls = 0

    def wrap(self, function):
        def timed(*args, **kwargs):
            start = time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                self.seconds += time.perf_counter() - start
                self.calls += 1
        return timed


def fixed_price_calls(names: list[str]) -> None:
    print(f"{'instance':10} {'s':>5} {'exact':>5} {'best':>9} {'routes':>6} {'seconds':>8}")
    total = 0.0
    for name in names:
        instance = etop.suite_instance(name)
        pricer = Problem(instance).pricers[0]
        for level in PRICE_LEVELS:
            values = np.concatenate([[0.0], instance.reward * (1.0 - level)])
            start = time.perf_counter()
            exact, best, routes = pricer.price(values, 0.0, eps=1e-6, max_labels=MAX_LABELS,
                                               max_columns=MAX_COLUMNS)
            seconds = time.perf_counter() - start
            total += seconds
            print(f"{name:10} {level:5.2f} {exact!s:>5} {best:9.3f} {len(routes):6d} "
                  f"{seconds:8.3f}", flush=True)
    print(f"{'all':10} {'':>5} {'':>5} {'':>9} {'':>6} {total:8.3f}")


def whole_solves(names: list[str]) -> None:
    clock = LabellingClock()
    price, enumerate_ = pricing.ClassPricer.price, pricing.ClassPricer.enumerate
    pricing.ClassPricer.price = clock.wrap(price)
    pricing.ClassPricer.enumerate = clock.wrap(enumerate_)
    print(f"{'instance':10} {'status':9} {'reward':>7} {'nodes':>5} {'cg':>5} {'calls':>6} "
          f"{'labelling s':>11} {'total s':>8}")
    totals = [0.0, 0.0]
    try:
        for name in names:
            clock.seconds, clock.calls = 0.0, 0
            result = etop.solve(etop.suite_instance(name), "exact")
            totals[0] += clock.seconds
            totals[1] += result.seconds
            print(f"{name:10} {result.status:9} {result.reward:7g} {result.stats['nodes']:5d} "
                  f"{result.stats['cg_iterations']:5d} {clock.calls:6d} {clock.seconds:11.2f} "
                  f"{result.seconds:8.2f}", flush=True)
    finally:
        pricing.ClassPricer.price, pricing.ClassPricer.enumerate = price, enumerate_
    print(f"{'all':10} {'':9} {'':>7} {'':>5} {'':>5} {'':>6} {totals[0]:11.2f} "
          f"{totals[1]:8.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--price-instances", default="p4.2.s,p4.3.n,p7.2.n,p5.2.v",
                        help="comma-separated instance names ('' to skip)")
    parser.add_argument("--solve-instances", default="p4.3.h,p4.4.k,p5.3.s,p7.3.j",
                        help="comma-separated instance names ('' to skip)")
    args = parser.parse_args()
    get_solver("exact").prepare()
    if args.price_instances:
        fixed_price_calls(args.price_instances.split(","))
    if args.solve_instances:
        print()
        whole_solves(args.solve_instances.split(","))


if __name__ == "__main__":
    main()
