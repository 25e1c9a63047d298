"""The exact solver on the classic TOP benchmark of Chao, Golden & Wasil (sets 1 to 7).

Usage (from the repository root; ``--jobs`` runs at a time, each with the exact solver's two
labelling threads)::

    nice /work/venv/bin/python benchmarks/top_chao.py [--sets 1 2 3] [--instances p1.2.a ...]
        [--time-limit 60] [--jobs 1] [--out results/top_chao.csv] [--redo]

Each instance runs in its own fresh Python process (this script with ``--worker``), so that one
run's memory, or its crash, never touches another. The child loads the instance, warms the
solver up on a tiny instance (numba compilation, outside the clock), then times
``etop.solve(instance, "exact", time_limit=T)`` with the wall clock and has ``etop.evaluate``
judge the plan. A child that raises, dies (a signal, e.g. the out-of-memory killer) or is still
running after ``--kill-after`` seconds gives a row with status ``error``; its message goes to
``<out stem>.errors.csv``.

Rows are appended to ``--out`` as they finish, so an interrupted run resumes where it stopped:
instances already in the file are skipped (``--redo`` runs them again and replaces their rows).
Each row records its time limit and the commit of the code it ran, so a file resumed at
another limit or after a change says so. At the end the file is rewritten sorted by set, then
Chao's order. Columns: instance, set, n (targets), m (UAVs), tmax, best_known (Kim, Li & Lim
2013), reward (the evaluator's), bound, status, seconds (wall time of the solve), time_limit,
nodes, proof, feasible (the evaluator's verdict), reachable_reward, commit.

Checks, printed as WARN lines and counted in the summary: a proven optimum below the
best-known value, a bound below the best-known value or the reward, and an infeasible plan are
BUGs; a reward above the best-known value is a NOTE (a new best-known value, or a wrong one); a
run over ``time_limit + max(1 s, 5 %)`` is an OVERRUN. The per-set summary table of the whole
file is printed and written to ``<out stem>.md`` with the command and the git commit.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import resource
import shlex
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

for _variable in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                  "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import etop  # noqa: E402 - the thread limits must be set before numba loads

ROOT = Path(__file__).resolve().parents[1]
FIELDS = ("instance", "set", "n", "m", "tmax", "best_known", "reward", "bound", "status",
          "seconds", "time_limit", "nodes", "proof", "feasible", "reachable_reward", "commit")
ERROR_FIELDS = ("instance", "message")
#: Marks the child's result line on its standard output (the solver may print too).
MARKER = "TOP_CHAO_RESULT "
TOLERANCE = 1e-6


def slack(time_limit: float) -> float:
    """The allowed overrun: max(1 s, 5 % of the limit)."""
    return max(1.0, 0.05 * time_limit)


# ---- the child: one instance ---------------------------------------------------------------
def worker(name: str, time_limit: float) -> dict:
    """Solve one instance (after the warm-up) and judge the plan; never raises."""
    record: dict = {"status": "error", "message": "", "seconds": None}
    start = None
    try:
        instance = etop.chao.load(name)
        # The once-per-process warm-up (the exact solver's and its incumbent heuristic's).
        etop.solve(etop.generate("small", 0, num_targets=8, num_uavs=2), "exact")
        start = time.perf_counter()
        result = etop.solve(instance, "exact", time_limit=time_limit)
        seconds = time.perf_counter() - start
        evaluation = etop.evaluate(instance, result.routes)
        stats = result.stats or {}
        record.update(status=str(result.status), message=result.message or "", seconds=seconds,
                      reward=evaluation.reward, result_reward=result.reward,
                      bound=result.bound, nodes=stats.get("nodes"), proof=stats.get("proof"),
                      feasible=evaluation.feasible)
    except Exception as exc:  # a MemoryError too: the row says what happened
        if start is not None:
            record["seconds"] = time.perf_counter() - start
        record["message"] = f"{type(exc).__name__}: {exc}".strip()
    record["peak_rss_gb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
    return record


# ---- the parent ----------------------------------------------------------------------------
def describe(name: str) -> dict:
    """The instance's own columns (cheap: read and scored in the parent)."""
    instance = etop.chao.load(name)
    return {"instance": name, "set": etop.chao.set_number(name), "n": instance.n,
            "m": instance.num_uavs, "tmax": instance.tmax,
            "best_known": etop.chao.best_known(name),
            "reachable_reward": instance.reachable_reward}


def signal_text(returncode: int) -> str:
    try:
        name = signal.Signals(-returncode).name
    except ValueError:
        name = f"signal {-returncode}"
    hint = " (the out-of-memory killer?)" if returncode == -signal.SIGKILL else ""
    return f"killed by {name}{hint}"


def run_one(name: str, time_limit: float, kill_after: float) -> tuple[dict, str, float | None]:
    """Run ``name`` in a fresh process: (row, error message, peak resident GB)."""
    row = describe(name)
    row.update(reward=None, bound=None, status="error", seconds=None, nodes=None, proof=None,
               feasible=None)
    command = [sys.executable, str(Path(__file__).resolve()), "--worker", name,
               "--time-limit", repr(time_limit)]
    start = time.perf_counter()
    try:
        child = subprocess.run(command, capture_output=True, text=True, timeout=kill_after,
                               cwd=ROOT)
    except subprocess.TimeoutExpired:
        # The process's wall time (start-up included): a sure overrun.
        row["seconds"] = time.perf_counter() - start
        return row, f"killed after {kill_after:g} s (--kill-after)", None
    lines = [line for line in child.stdout.splitlines() if line.startswith(MARKER)]
    if child.returncode != 0 or not lines:
        last = (child.stderr.strip().splitlines() or ["no output"])[-1]
        how = signal_text(child.returncode) if child.returncode < 0 else (
            f"exit {child.returncode}")
        return row, f"{how}: {last}", None
    record = json.loads(lines[-1].removeprefix(MARKER))
    for key in ("reward", "bound", "status", "seconds", "nodes", "proof", "feasible"):
        row[key] = record.get(key)
    message = record.get("message", "")
    if (record.get("result_reward") is not None and record.get("reward") is not None
            and abs(record["result_reward"] - record["reward"]) > TOLERANCE):
        message = (f"{message}; " if message else "") + (
            f"result.reward {record['result_reward']:g} != evaluator's {record['reward']:g}")
        print(f"WARN BUG {name}: {message}", flush=True)
    return row, message if row["status"] == "error" else "", record.get("peak_rss_gb")


# ---- rows, files ---------------------------------------------------------------------------
def number(value: object) -> str:
    """A CSV cell: empty for None, integral floats without '.0'."""
    if value is None or value == "":
        return ""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        return str(int(value)) if value.is_integer() else f"{value:.6g}"
    return str(value)


def cells(row: dict) -> dict:
    seconds = row.get("seconds")
    out = {key: number(row.get(key)) for key in FIELDS}
    out["seconds"] = "" if seconds in (None, "") else f"{float(seconds):.2f}"
    return out


def parse(row: dict) -> dict:
    """A row read back from the CSV, with numbers as numbers (None for empty cells)."""
    out: dict = {}
    for key in FIELDS:
        value = row.get(key) or ""
        if key in ("instance", "status", "proof", "commit"):
            out[key] = value or None
        elif key == "feasible":
            out[key] = {"True": True, "False": False}.get(value)
        elif key in ("set", "n", "m", "nodes"):
            out[key] = int(float(value)) if value else None
        else:
            out[key] = float(value) if value else None
    return out


def read_rows(path: Path) -> dict[str, dict]:
    """The rows of ``path`` by instance (a later row replaces an earlier one)."""
    if not path.exists():
        return {}
    with open(path, newline="") as handle:
        reader = csv.DictReader(handle)
        if reader.fieldnames is not None and tuple(reader.fieldnames) != FIELDS:
            sys.exit(f"{path}: columns {reader.fieldnames} are not {list(FIELDS)}; "
                     "choose another --out")
        return {row["instance"]: parse(row) for row in reader
                if row.get("instance") and row.get("status")}


def read_messages(path: Path) -> dict[str, str]:
    if not path.exists():
        return {}
    with open(path, newline="") as handle:
        return {row["instance"]: row["message"] for row in csv.DictReader(handle)}


def append(path: Path, fields: tuple[str, ...], row: dict) -> None:
    """Append one row (the header first for a new file), flushed at once."""
    new = not path.exists() or path.stat().st_size == 0
    with open(path, "a", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        if new:
            writer.writeheader()
        writer.writerow(row)
        handle.flush()


def chao_order() -> dict[str, int]:
    return {name: index for index, name in enumerate(etop.chao.names())}


def sort_key(row: dict, order: dict[str, int]) -> tuple:
    return row["set"] or 0, order.get(row["instance"], len(order)), row["instance"]


def rewrite_sorted(path: Path, rows: list[dict]) -> None:
    temporary = path.with_name(path.name + ".tmp")
    with open(temporary, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows(cells(row) for row in rows)
    temporary.replace(path)


# ---- checks and summary --------------------------------------------------------------------
def checks(row: dict, time_limit: float) -> list[tuple[str, str]]:
    """(kind, text) for every check ``row`` fails; kind is BUG, NOTE or OVERRUN. The row's
    own ``time_limit`` wins over the argument."""
    time_limit = row.get("time_limit") or time_limit
    found = []
    name, known = row["instance"], row["best_known"]
    reward, bound, seconds = row["reward"], row["bound"], row["seconds"]
    if row["status"] == "optimal" and reward is not None and reward < known - TOLERANCE:
        found.append(("BUG", f"{name}: proven optimum {reward:g} < best-known {known:g}"))
    if reward is not None and reward > known + TOLERANCE:
        found.append(("NOTE", f"{name}: reward {reward:g} > best-known {known:g}"))
    if bound is not None and bound < known - TOLERANCE:
        found.append(("BUG", f"{name}: bound {bound:g} < best-known {known:g}"))
    if bound is not None and reward is not None and bound < reward - TOLERANCE:
        found.append(("BUG", f"{name}: bound {bound:g} < reward {reward:g}"))
    if row["feasible"] is False:
        found.append(("BUG", f"{name}: the evaluator finds the plan infeasible"))
    if seconds is not None and seconds > time_limit + slack(time_limit):
        found.append(("OVERRUN", f"{name}: {seconds:.2f} s > {time_limit:g} s + "
                                 f"{slack(time_limit):g} s"))
    return found


def warn(row: dict, time_limit: float) -> None:
    for kind, text in checks(row, time_limit):
        print(f"WARN {kind} {text}", flush=True)


def summary_rows(rows: list[dict], time_limit: float) -> list[list[str]]:
    groups: dict[str, list[dict]] = {}
    for row in rows:
        groups.setdefault(str(row["set"]), []).append(row)
    table = []
    for label, group in [*groups.items(), ("total", rows)]:
        proven = [row for row in group if row["status"] == "optimal"]
        errors = [row for row in group if row["status"] == "error"]
        open_rows = [row for row in group if row["status"] not in ("optimal", "error")]
        nontrivial = [row for row in open_rows if row["bound"] is not None
                      and row["bound"] < row["reachable_reward"] - TOLERANCE]
        gaps = [(row["bound"] - row["reward"]) / row["bound"] for row in open_rows
                if row["bound"] is not None and row["reward"] is not None and row["bound"] > 0]
        seconds = [row["seconds"] for row in group if row["seconds"] is not None]
        found = [kind for row in group for kind, _ in checks(row, time_limit)]
        limits = sorted({row.get("time_limit") or time_limit for row in group})
        table.append([label, "/".join(f"{limit:g}" for limit in limits),
                      str(len(group)), str(len(proven)), str(len(open_rows)),
                      str(len(nontrivial)), str(len(errors)),
                      f"{max(seconds):.2f}" if seconds else "-",
                      f"{sum(gaps) / len(gaps):.2%}" if gaps else "-",
                      str(found.count("NOTE")), str(found.count("BUG")),
                      str(found.count("OVERRUN"))])
    return table


HEADER = ("set", "limit s", "instances", "proven optimal", "open", "open, bound < reachable",
          "errors", "max s", "mean open gap", "above best-known", "bugs", "overruns")


def markdown(table: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(HEADER) + " |",
             "|" + "|".join("---" if i == 0 else "---:" for i in range(len(HEADER))) + "|"]
    for entries in table:
        if entries[0] == "total":
            entries = [f"**{entry}**" for entry in entries]
        lines.append("| " + " | ".join(entries) + " |")
    return lines


def source_commit() -> str:
    """The commit of the checkout etop is imported from, flagged when its code is edited; for
    an installed (not editable) etop, the commit of this script's checkout, which is what
    ``pip install .`` from it installed."""
    folder = Path(etop.__file__).resolve().parent
    found = subprocess.run(["git", "-C", str(folder), "rev-parse", "--short", "HEAD"],
                           capture_output=True, text=True)
    if found.returncode != 0:
        folder = ROOT
        found = subprocess.run(["git", "-C", str(folder), "rev-parse", "--short", "HEAD"],
                               capture_output=True, text=True)
        if found.returncode != 0:
            return "unknown (not a git checkout)"
    top = subprocess.run(["git", "-C", str(folder), "rev-parse", "--show-toplevel"],
                         capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", top, "status", "--porcelain", "--", "etop", "models",
                            "heuristics"], capture_output=True, text=True).stdout.strip()
    return found.stdout.strip() + (" (with uncommitted changes to the solver code)"
                                   if dirty else "")


def report(rows: list[dict], messages: dict[str, str], args: argparse.Namespace) -> str:
    lines = [f"# Exact solver on the Chao TOP instances ({args.out.name})", "",
             "Time limit per instance in the column limit s (the last run's: "
             f"{args.time_limit:g} s); proven optimal = status optimal within it; "
             "open gap = (bound - reward) / bound over the open instances.", ""]
    lines += markdown(summary_rows(rows, args.time_limit))
    found = [(kind, text) for row in rows for kind, text in checks(row, args.time_limit)]
    if found:
        lines += ["", "Warnings:", ""] + [f"- {kind} {text}" for kind, text in found]
    errors = [row["instance"] for row in rows if row["status"] == "error"]
    if errors:
        lines += ["", "Errors:", ""] + [f"- {name}: {messages.get(name, '(no message)')}"
                                        for name in errors]
    command = shlex.join(["python", *sys.argv])
    lines += ["", f"Command: `{command}`", "",
              f"Commit: {source_commit()} (the etop of the last run; earlier rows of a resumed "
              "file may come from others)"]
    return "\n".join(lines) + "\n"


# ---- main ----------------------------------------------------------------------------------
def selected(args: argparse.Namespace) -> list[str]:
    if args.instances:
        unknown = [name for name in args.instances if not etop.chao.is_instance_name(name)]
        if unknown:
            sys.exit(f"not Chao instances: {', '.join(unknown)} (names such as p4.2.a)")
        order = chao_order()
        return sorted(set(args.instances), key=order.__getitem__)
    sets = args.sets or list(etop.chao.SET_FOLDERS)
    return [name for number_ in sets for name in etop.chao.names(number_)]


def progress(done: int, total: int, row: dict, rss: float | None) -> str:
    reward = "-" if row["reward"] is None else f"{row['reward']:g}"
    bound = "-" if row["bound"] is None else f"{row['bound']:g}"
    seconds = "-" if row["seconds"] is None else f"{row['seconds']:.2f}"
    memory = "" if rss is None else f" {rss:.2f} GB"
    nodes = "-" if row["nodes"] is None else row["nodes"]
    return (f"[{done}/{total}] {row['instance']:<8} n={row['n']} m={row['m']} "
            f"{row['status']:<10} reward {reward} bound {bound} (best-known "
            f"{row['best_known']:g}) {seconds} s nodes {nodes} proof "
            f"{row['proof'] or '-'}"
            f"{memory}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sets", type=int, nargs="+", choices=sorted(etop.chao.SET_FOLDERS),
                        help="Chao sets to run (default: all seven)")
    parser.add_argument("--instances", nargs="+", help="instance names (instead of --sets)")
    parser.add_argument("--time-limit", type=float, default=60.0, help="seconds per instance")
    parser.add_argument("--jobs", type=int, default=1, help="runs at a time")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "top_chao.csv")
    parser.add_argument("--redo", action="store_true",
                        help="run instances already in --out again (their rows are replaced)")
    parser.add_argument("--kill-after", type=float, default=None,
                        help="kill a child still running after this many seconds (default: "
                             "2 x time limit + 300 s, start-up and warm-up included)")
    parser.add_argument("--worker", metavar="NAME", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        print(MARKER + json.dumps(worker(args.worker, args.time_limit)), flush=True)
        return 0
    if args.jobs < 1 or args.time_limit <= 0:
        parser.error("--jobs must be at least 1 and --time-limit positive")
    kill_after = args.kill_after or 2 * args.time_limit + 300
    commit = source_commit().split()[0]  # each row records the code it ran
    errors_path = args.out.with_suffix(".errors.csv")
    args.out.parent.mkdir(parents=True, exist_ok=True)

    existing = read_rows(args.out)
    names = selected(args)
    todo = names if args.redo else [name for name in names if name not in existing]
    print(f"{len(names)} instances, {len(names) - len(todo)} already in {args.out}, "
          f"{len(todo)} to run ({args.time_limit:g} s each, {args.jobs} at a time)", flush=True)
    interrupted = False
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = {pool.submit(run_one, name, args.time_limit, kill_after): name
                   for name in todo}
        try:
            for done, future in enumerate(as_completed(futures), 1):
                name = futures[future]
                try:
                    row, message, rss = future.result()
                except Exception as exc:  # the parent's own failure on one run
                    row = describe(name)
                    row.update(reward=None, bound=None, status="error", seconds=None,
                               nodes=None, proof=None, feasible=None)
                    message, rss = f"{type(exc).__name__}: {exc}", None
                row["time_limit"] = args.time_limit
                row["commit"] = commit
                append(args.out, FIELDS, cells(row))
                if message:
                    append(errors_path, ERROR_FIELDS, {"instance": name, "message": message})
                print(progress(done, len(todo), row, rss), flush=True)
                if row["status"] == "error":
                    print(f"WARN ERROR {name}: {message}", flush=True)
                warn(row, args.time_limit)
        except KeyboardInterrupt:
            interrupted = True
            print("interrupted: waiting for the running children to stop", flush=True)
            pool.shutdown(wait=True, cancel_futures=True)

    rows = list(read_rows(args.out).values())
    order = chao_order()
    rows.sort(key=lambda row: sort_key(row, order))
    if rows:
        rewrite_sorted(args.out, rows)
    text = report(rows, read_messages(errors_path), args)
    args.out.with_suffix(".md").write_text(text)
    print()
    print(text, end="")
    return 130 if interrupted else 0


if __name__ == "__main__":
    sys.exit(main())
