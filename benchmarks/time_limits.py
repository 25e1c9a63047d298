"""Does every method hold its time limit, and how much memory does it take, on large inputs?

Runs methods x instances x time limits, each in a fresh Python process, one at a time (never in
parallel: the measurement is of the run alone). The child process generates the instance,
compiles the method's kernels on a tiny instance (the warm-up a batch does once per process,
outside every run's clock), then times ``etop.solve(instance, method, seed=0,
time_limit=limit)`` around the call: that wall time, which includes building the instance's
distance matrix and the method's model, must stay within ``limit + max(1 s, 5 % of limit)``.
It also reports its own peak resident memory (``ru_maxrss``), and the parent measures the whole
process's wall time (imports, generation and warm-up included). A method that refuses an
instance in one line (an EtopError raised before any work) is recorded as ``refused`` with its
message; that is a pass when it takes under a second.

Instances: the suite members small-00 and large-00, and generated large-scale instances
(``etop generate --scale large --seed 0 --targets N``, K = 15) of 500 and 5000 targets, plus
one of 5000 targets and 50 UAVs for greedy, ga and best, whose peak memory must stay under 2 GB.

    python benchmarks/time_limits.py                    # the committed table
    python benchmarks/time_limits.py --methods greedy,ga --limits 2 --instances n500

Writes results/time_limits.csv and results/time_limits.txt (the printed table, with the commit
of the etop the children imported: set PYTHONPATH to a clean checkout to measure one commit
while the working tree changes).
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parents[1] / "results"
METHODS = ("greedy", "ga", "aco", "pso", "ortools", "mip", "exact", "best")
#: name -> (suite member or None, generator overrides, methods run on it (None: all))
INSTANCES = {
    "small-00": ("small-00", {}, None),
    "large-00": ("large-00", {}, None),
    "n500": (None, {"num_targets": 500}, None),
    "n5000": (None, {"num_targets": 5000}, None),
    "n5000-k50": (None, {"num_targets": 5000, "num_uavs": 50}, ("greedy", "ga", "best")),
}
LIMITS = (2.0, 5.0)
MEMORY_GOAL_GB = 2.0
MEMORY_GOAL_INSTANCE = "n5000-k50"

CHILD = r"""
import json, resource, sys, time
import etop
member, overrides, method, limit = json.loads(sys.argv[1])
if member:
    instance = etop.suite_instance(member)
else:
    instance = etop.generate("large", 0, name="generated", **overrides)
tiny = etop.generate("small", 0, num_uavs=2, num_targets=6)
etop.solve(tiny, method, seed=0, time_limit=1.0)  # the once-per-process warm-up
record = {"instance_n": instance.n, "instance_k": instance.num_uavs, "etop": etop.__file__}
start = time.perf_counter()
try:
    result = etop.solve(instance, method, seed=0, time_limit=limit)
    record.update(status=str(result.status), reward=result.reward, message=result.message)
except etop.EtopError as exc:
    record.update(status="refused", reward=None, message=str(exc))
record["solve_seconds"] = time.perf_counter() - start
record["peak_rss_gb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
print(json.dumps(record))
"""


def slack(limit: float) -> float:
    """The allowed overrun: max(1 s, 5 % of the limit)."""
    return max(1.0, 0.05 * limit)


def measure(instance: str, method: str, limit: float) -> dict:
    member, overrides, _ = INSTANCES[instance]
    start = time.perf_counter()
    # From a neutral folder: "python -c" puts the working folder first on sys.path, where
    # it would shadow the etop on PYTHONPATH.
    child = subprocess.run([sys.executable, "-c", CHILD,
                            json.dumps([member, overrides, method, limit])],
                           capture_output=True, text=True, cwd=tempfile.gettempdir())
    process_seconds = time.perf_counter() - start
    row = {"instance": instance, "method": method, "time_limit": limit}
    if child.returncode != 0:
        last = (child.stderr.strip().splitlines() or ["no output"])[-1]
        row.update(status="crashed", message=f"exit {child.returncode}: {last}")
        record = {}
    else:
        record = json.loads(child.stdout.strip().splitlines()[-1])
        row.update(record)
    row["process_seconds"] = process_seconds
    seconds = record.get("solve_seconds")
    if row["status"] == "refused":
        row["within_limit"] = seconds is not None and seconds < 1.0
    else:
        row["within_limit"] = seconds is not None and seconds <= limit + slack(limit)
    if instance == MEMORY_GOAL_INSTANCE and "peak_rss_gb" in record:
        row["memory_ok"] = record["peak_rss_gb"] < MEMORY_GOAL_GB
    return row


COLUMNS = ("instance", "instance_n", "instance_k", "method", "time_limit", "status", "reward",
           "solve_seconds", "process_seconds", "peak_rss_gb", "within_limit", "memory_ok",
           "message")


def source_commit(rows: list[dict]) -> str:
    """The git commit of the checkout the children imported etop from."""
    for row in rows:
        if "etop" in row:
            folder = Path(row["etop"]).parent
            found = subprocess.run(["git", "-C", str(folder), "rev-parse", "--short", "HEAD"],
                                   capture_output=True, text=True)
            dirty = subprocess.run(["git", "-C", str(folder), "diff", "--quiet", "HEAD"])
            return found.stdout.strip() + (" (with uncommitted changes)" if dirty.returncode
                                           else "")
    return "unknown"


def table(rows: list[dict]) -> str:
    header = (f"{'instance':<10} {'n':>5} {'K':>3} {'method':<8} {'limit':>5} "
              f"{'status':<12} {'reward':>8} {'solve s':>8} {'process s':>9} {'RSS GB':>7} ok")
    lines = [f"etop at commit {source_commit(rows)}; solve s = etop.solve wall time after the "
             "warm-up, process s = the whole child process", "", header, "-" * len(header)]
    for row in rows:
        reward = "" if row.get("reward") is None else f"{row['reward']:g}"
        ok = "yes" if row["within_limit"] and row.get("memory_ok", True) else "NO"
        lines.append(
            f"{row['instance']:<10} {row.get('instance_n', ''):>5} {row.get('instance_k', ''):>3} "
            f"{row['method']:<8} {row['time_limit']:>5g} {row['status']:<12} {reward:>8} "
            f"{row.get('solve_seconds', float('nan')):>8.2f} {row['process_seconds']:>9.2f} "
            f"{row.get('peak_rss_gb', float('nan')):>7.2f} {ok}")
    refusals = [row for row in rows if row["status"] in ("refused", "crashed")]
    if refusals:
        lines += ["", "refusals (one line, exit 2 through the CLI):"]
        seen = set()
        for row in refusals:
            key = (row["instance"], row["method"])
            if key not in seen:
                seen.add(key)
                lines.append(f"  {row['method']} on {row['instance']}: {row['message']}")
    failed = [row for row in rows if not (row["within_limit"] and row.get("memory_ok", True))]
    lines += ["", f"{len(rows) - len(failed)} of {len(rows)} runs within max(1 s, 5 %) of "
                  f"their limit (memory goal: < {MEMORY_GOAL_GB:g} GB on "
                  f"{MEMORY_GOAL_INSTANCE})"]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--methods", default=",".join(METHODS))
    parser.add_argument("--instances", default=",".join(INSTANCES))
    parser.add_argument("--limits", default=",".join(f"{limit:g}" for limit in LIMITS))
    parser.add_argument("--out", type=Path, default=RESULTS / "time_limits")
    args = parser.parse_args()
    methods = args.methods.split(",")
    limits = [float(value) for value in args.limits.split(",")]
    rows = []
    for instance in args.instances.split(","):
        allowed = INSTANCES[instance][2]
        for method in methods:
            if allowed is not None and method not in allowed:
                continue
            for limit in limits:
                row = measure(instance, method, limit)
                rows.append(row)
                print(f"{instance} {method} {limit:g}: {row['status']} "
                      f"{row.get('solve_seconds', float('nan')):.2f} s "
                      f"{row.get('peak_rss_gb', float('nan')):.2f} GB", flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out.with_suffix(".csv"), "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    text = table(rows)
    args.out.with_suffix(".txt").write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
