"""Every method holds a short time limit on a large instance, refuses what it cannot handle in
one line, and a 5000-target, 50-UAV instance fits in memory.

The one timed assertion allowed: a method honours its own limit, with the slack the project
promises, max(1 s, 5 %) of the limit. Each instance is just large enough that the method, without
a clock inside its heavy phase, runs well past that slack.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import pytest

import etop


def slack(limit: float) -> float:
    return max(1.0, 0.05 * limit)


def _warm(method: str) -> None:
    """Compile the method's kernels (a batch does it once per process, outside the clock)."""
    etop.solve(etop.generate("small", 0, num_uavs=2, num_targets=6), method, seed=0,
               time_limit=1.0)


# (method, targets, limit): greedy's insertion loop, GA's decoding of a whole population,
# PSO's first scoring of its swarm of 2(n+K-1), ACO's 200 groups of ants, OR-Tools' transit
# matrices, the Pyomo model and the exact solver's labelling each take several seconds here.
CASES = [
    ("greedy", 2000, 1.0),
    ("ga", 5000, 0.3),
    ("pso", 2000, 1.0),
    ("aco", 1000, 0.5),
    ("ortools", 1500, 1.0),
    ("mip", 300, 1.0),
    ("exact", 128, 1.0),
    ("best", 5000, 0.5),
]


@pytest.mark.parametrize("method, targets, limit", CASES)
def test_a_short_limit_holds_on_a_large_instance(method: str, targets: int, limit: float):
    instance = etop.generate("large", 0, num_targets=targets)
    _warm(method)
    start = time.perf_counter()
    result = etop.solve(instance, method, seed=0, time_limit=limit)
    elapsed = time.perf_counter() - start
    assert elapsed <= limit + slack(limit), f"{method} took {elapsed:.2f} s"
    assert result.status in ("time_limit", "no_solution", "feasible", "optimal")
    assert etop.evaluate(instance, result.routes).feasible


def test_greedy_stopped_by_the_limit_returns_its_partial_plan():
    instance = etop.generate("large", 0, num_targets=2000)
    partial = etop.solve(instance, "greedy", time_limit=0.2)
    assert partial.status == "time_limit"
    assert 0 < partial.reward < instance.reachable_reward
    assert etop.evaluate(instance, partial.routes).feasible


def test_greedy_plan_is_the_same_without_a_limit_as_with_a_generous_one():
    instance = etop.generate("large", 3, num_targets=300)
    free = etop.solve(instance, "greedy")
    limited = etop.solve(instance, "greedy", time_limit=600)
    assert free.status == limited.status == "feasible"
    assert free.routes == limited.routes and free.reward > 0


@pytest.mark.parametrize("method", ["exact", "mip", "aco", "ortools"])
def test_a_method_refuses_an_instance_too_large_for_it_in_one_cli_line(method, tmp_path):
    # 2300 targets, 15 UAVs of 3 speeds: past exact's 1000, mip's 1000, the 2 GB of aco's
    # pheromone matrices (n <= 2213) and ortools' 20 million matrix entries (n <= 2234).
    path = tmp_path / "big.json"
    etop.save_instance(etop.generate("large", 0, num_targets=2300), path)
    run = subprocess.run([sys.executable, "-m", "etop.cli", "solve", str(path), "--method",
                          method, "--time-limit", "5"], capture_output=True, text=True)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and run.stdout == ""
    assert lines[0].startswith(f"etop: error: {method} handles at most ")
    assert "(this instance has 2300)" in lines[0]


MEMORY_CHILD = r"""
import json, resource, sys
import etop
instance = etop.generate("large", 0, num_targets=5000, num_uavs=50)
runs = {}
for method in ("greedy", "ga"):
    result = etop.solve(instance, method, seed=0, time_limit=2.0)
    runs[method] = [str(result.status), result.reward]
print(json.dumps({"runs": runs,
                  "peak_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6}))
"""


def test_5000_targets_and_50_uavs_solve_with_greedy_and_ga_in_under_2_gb():
    # K x n^2 leg times would be 10 GB here; one distance matrix is 200 MB.
    run = subprocess.run([sys.executable, "-c", MEMORY_CHILD], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-2000:]
    report = json.loads(run.stdout.strip().splitlines()[-1])
    assert report["peak_gb"] < 2.0, report
    for status, reward in report["runs"].values():
        assert status in ("time_limit", "feasible") and reward > 0
