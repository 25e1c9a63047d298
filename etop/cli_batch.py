"""The ``batch``, ``report`` and ``benchmark`` subcommands of ``etop`` (thin layers over
:func:`etop.run_batch` and :mod:`etop.report`).

``etop benchmark`` reruns the committed experiment (:data:`BENCHMARK`): the paper's three
scales plus the tight companion suites, every heuristic with per-method time limits, the exact
solver once per instance; the results go to ``<out>/benchmark/<suite>.jsonl`` (resumable like
any batch), the report and plots to ``<out>``, and the configuration and wall time of the run
to ``<out>/benchmark.md``.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

from etop.batch import dask_executor, read_results, result_key, results_path, run_batch
from etop.child import usable_cores
from etop.errors import EtopError
from etop.instance import Instance
from etop.io import load_instance
from etop.report import Report, build_report, headline_rows, markdown_table, write_report
from etop.result import ERROR
from etop.solvers import get_solver
from etop.suites import SUITES, resolve_instance, suite

INSTANCE_SUFFIXES = (".json", ".txt")
#: Where ``etop benchmark`` writes by default: the committed results.
BENCHMARK_FOLDER = "results"


@dataclass(frozen=True)
class BenchmarkSuite:
    """One suite of the benchmark and the number of seeds its seeded methods get."""

    name: str
    seeds: int


@dataclass(frozen=True)
class Benchmark:
    """The committed experiment: suites, methods, per-method time limits (s) and params."""

    suites: tuple[BenchmarkSuite, ...]
    methods: tuple[str, ...]
    time_limits: dict[str, float]
    params: dict[str, dict[str, Any]]


#: Time limits from benchmarks/measure_costs.py (results/measurements/measure_costs.txt): ga,
#: aco and pso stop by their own rules within 4 s on every suite, so their 10 s limit is only a
#: safety cap; ortools never stops on its own and gains little after 2 s; the whole run fits in
#: about 40 minutes on this 2-core machine. best (etop's ALNS) and pyvrp (its peer) get
#: ortools' 2 s, the setting of the committed side-by-side comparison.
BENCHMARK = Benchmark(
    suites=(BenchmarkSuite("small", 10), BenchmarkSuite("medium", 10),
            BenchmarkSuite("large", 10), BenchmarkSuite("medium-tight", 10),
            BenchmarkSuite("large-tight", 10)),
    methods=("exact", "ga", "aco", "pso", "ortools", "best", "pyvrp"),
    time_limits={"exact": 30.0, "ga": 10.0, "aco": 10.0, "pso": 10.0, "ortools": 2.0,
                 "best": 2.0, "pyvrp": 2.0},
    params={},
)


# ---- argument helpers ----------------------------------------------------------------------
def nonempty(text: str) -> str:
    """An argparse type for a file, folder or name: the empty string is refused (a path
    "" would be the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("empty (give a file, folder or name)")
    return text


def _names(text: str) -> list[str]:
    return [part.strip() for part in text.split(",") if part.strip()]


def parse_seeds(text: str) -> int | list[int]:
    """``"10"`` -> 10 (seeds 0..9); ``"3,7,11"`` -> those seeds."""
    try:
        values = [int(part) for part in _names(text)]
    except ValueError:
        raise EtopError(f"--seeds expects a count or a comma list, got {text!r}") from None
    if not values:
        raise EtopError("--seeds is empty")
    return values[0] if len(values) == 1 and "," not in text else values


def parse_time_limits(items: Sequence[str],
                      methods: Sequence[str]) -> float | dict[str, float | None] | None:
    """``["60"]`` -> 60 s for every method; ``["60", "exact=300"]`` -> per method."""
    overall: float | None = None
    per_method: dict[str, float] = {}
    for item in items:
        method, sep, value = item.rpartition("=")
        try:
            seconds = float(value)
        except ValueError:
            raise EtopError(f"--time-limit expects [METHOD=]SECONDS, got {item!r}") from None
        if sep:
            if method.strip() not in methods:
                raise EtopError(f"--time-limit given for {method!r}, which is not in --methods")
            per_method[method.strip()] = seconds
        else:
            overall = seconds
    if not per_method:
        return overall
    return {method: per_method.get(method, overall) for method in methods}


def parse_method_params(items: Sequence[str]) -> dict[str, dict[str, str]]:
    """``["ga.population=80"]`` -> ``{"ga": {"population": "80"}}``."""
    params: dict[str, dict[str, str]] = {}
    for item in items:
        key, sep, value = item.partition("=")
        method, dot, name = key.partition(".")
        if not sep or not dot or not method or not name:
            raise EtopError(f"--param expects METHOD.KEY=VALUE, got {item!r}") from None
        params.setdefault(method.strip(), {})[name.strip()] = value.strip()
    return params


def load_instances(suites: Sequence[str], sources: Sequence[str]) -> list[Instance]:
    """Instances of named suites, then of files, folders (every .json/.txt inside, sorted)
    or names such as ``small-03`` and ``p4.2.a`` (see :func:`etop.suites.resolve_instance`)."""
    instances = [instance for name in suites for instance in suite(name)]
    for source in sources:
        path = Path(source)
        if path.is_dir():
            files = sorted(p for p in path.iterdir() if p.suffix in INSTANCE_SUFFIXES)
            if not files:
                raise EtopError(f"{path}: no .json or .txt instance file in this folder")
            instances.extend(load_instance(file) for file in files)
        else:
            instances.append(resolve_instance(source))
    if not instances:
        raise EtopError("no instances: give --suite and/or --instances")
    return instances


def _executor(args: argparse.Namespace):
    return dask_executor(args.dask) if args.dask else None


def _summary(results: list, seconds: float, path: Path, reused: int) -> str:
    errors = sum(result.status == ERROR for result in results)
    return (f"{len(results)} runs ({errors} errors) recorded in {path}: "
            f"{len(results) - reused} new, {reused} already there; {seconds:.1f} s")


def _recorded_keys(out: str | Path) -> set:
    """The run keys of the results ``out`` (a batch's folder or .jsonl) holds already."""
    path = results_path(out)
    return {result_key(result) for result in read_results(path)} if path.is_file() else set()


def _write_report(report: Report, out: Path, plots: bool,
                  instances: Mapping[str, Instance] | None = None) -> list[Path]:
    """The report's tables into ``out`` and, with ``plots``, its figures into ``out/plots``,
    embedded in report.md; ``etop report`` and ``etop benchmark`` write the same report."""
    figures: dict[Path, str] = {}
    if plots:
        from etop.plotting import write_plots  # matplotlib loads only for commands that plot

        figures = write_plots(report, out / "plots", instances)
    return [*write_report(report, out, figures), *figures]


# ---- commands ------------------------------------------------------------------------------
def cmd_batch(args: argparse.Namespace) -> int:
    """Exit status 1 when a run ended in ``error`` (every run stays recorded)."""
    suites = _names(args.suite or "")
    if args.suite is not None and not suites:
        raise EtopError(f"--suite {args.suite!r} names no suite (a comma list such as "
                        "small,medium)")
    instances = load_instances(suites, args.instances)
    methods = _names(args.methods)
    before = _recorded_keys(args.out)
    start = time.perf_counter()
    results = run_batch(instances, methods, parse_seeds(args.seeds), _executor(args),
                        args.out, time_limit=parse_time_limits(args.time_limit, methods),
                        params=parse_method_params(args.param), jobs=args.jobs,
                        progress=not args.quiet)
    reused = sum(result_key(result) in before for result in results)
    print(_summary(results, time.perf_counter() - start, results_path(args.out), reused),
          file=sys.stderr)
    return 1 if any(result.status == ERROR for result in results) else 0


def cmd_report(args: argparse.Namespace) -> int:
    results = [result for source in args.results for result in read_results(source)]
    named = {i.name: i for i in load_instances([], args.instances)} if args.instances else {}
    report = build_report(results, named)
    written = _write_report(report, Path(args.output), not args.no_plots, named)
    sys.stdout.write(markdown_table(headline_rows(report)))
    print(f"wrote {len(written)} files to {args.output}", file=sys.stderr)
    return 0


def cmd_benchmark(args: argparse.Namespace) -> int:
    if args.limit_instances is not None and args.limit_instances < 1:
        raise EtopError(f"--limit-instances is {args.limit_instances}, expected >= 1")
    smoke = [option for option, value in (("--seeds", args.seeds), ("--methods", args.methods),
                                          ("--limit-instances", args.limit_instances))
             if value is not None]
    if args.out is None and smoke:
        verb = "make" if len(smoke) > 1 else "makes"
        raise EtopError(f"{' and '.join(smoke)} {verb} a partial run: give it its own --out "
                        f"folder (the default, {BENCHMARK_FOLDER}/, holds the full benchmark)")
    args.out = args.out or BENCHMARK_FOLDER
    spec = BENCHMARK
    methods = _names(args.methods) if args.methods else _available(spec.methods)
    limits = {method: spec.time_limits.get(method) for method in methods}
    params = {method: spec.params[method] for method in methods if method in spec.params}
    out = Path(args.out)
    seeds_override = parse_seeds(args.seeds) if args.seeds else None
    executor = _executor(args)
    started = time.time()
    lines = []
    for entry in spec.suites:
        instances = suite(entry.name)[: args.limit_instances]
        seeds = seeds_override if seeds_override is not None else entry.seeds
        begin = time.perf_counter()
        results = run_batch(instances, methods, seeds, executor,
                            out / "benchmark" / f"{entry.name}.jsonl", time_limit=limits,
                            params=params, jobs=args.jobs, progress=not args.quiet)
        elapsed = time.perf_counter() - begin
        lines.append(f"| {entry.name} | {len(instances)} | {seeds} | {len(results)} | "
                     f"{sum(r.status == ERROR for r in results)} | {elapsed:.0f} |")
        print(f"{entry.name}: {len(results)} runs, {elapsed:.0f} s", file=sys.stderr)
    wall = time.time() - started
    report = build_report(read_results(out / "benchmark"))
    _write_report(report, out, not args.no_plots)
    limit_text = ", ".join(f"{m} {limits[m]} s" if limits[m] else f"{m} none" for m in methods)
    argv = " ".join(sys.argv[1:]) if sys.argv[1:2] == ["benchmark"] else "benchmark"
    usable = usable_cores()
    (out / "benchmark.md").write_text(
        "# Benchmark run\n\n"
        f"Command: `etop {argv}`; {_source_version()}; jobs {args.jobs or usable}; "
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores "
        f"({usable} usable), "
        f"Python {platform.python_version()}.\n\n"
        f"Started {time.strftime('%Y-%m-%d %H:%M:%S', time.localtime(started))}; wall time "
        f"of this invocation {wall / 60:.1f} min (runs already recorded are not rerun; the "
        f"per-suite times below are for the runs done in this invocation).\n\n"
        f"Methods: {', '.join(methods)}; time limits per run: {limit_text}; "
        "deterministic methods run once per instance.\n\n"
        "| suite | instances | seeds | runs | errors | seconds |\n|---|---|---|---|---|---|\n"
        + "\n".join(lines) + "\n", encoding="utf-8")
    sys.stdout.write(markdown_table(headline_rows(report)))
    print(f"benchmark done in {wall / 60:.1f} min; report in {out}", file=sys.stderr)
    return 0


def _available(methods: Sequence[str]) -> list[str]:
    """The methods whose optional requirements are installed; a note on stderr for the rest
    (the benchmark's peers are an optional extra)."""
    kept = []
    for method in methods:
        solver = get_solver(method)
        if missing := solver.missing():
            print(f"etop: note: {method} left out: it needs {', '.join(missing)} "
                  f"({solver.install})", file=sys.stderr)
        else:
            kept.append(method)
    return kept


def _source_version() -> str:
    """The git commit of the etop checkout this runs from (an editable install), or the
    package version: an installed copy may sit inside a checkout (a venv in the clone)
    whose commit is not the code that runs, so the commit counts only when git tracks this
    very file."""
    here = Path(__file__)
    try:
        subprocess.run(["git", "ls-files", "--error-unmatch", here.name], capture_output=True,
                       cwd=here.parent, timeout=10, check=True)
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, cwd=here.parent, timeout=10, check=True)
        return f"git commit {commit.stdout.strip()}"
    except (OSError, subprocess.SubprocessError):
        return f"etop {metadata.version('etop')} (installed)"


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    """Add ``batch``, ``report`` and ``benchmark`` to the ``etop`` subcommands."""
    p = subparsers.add_parser("batch", help="run every (instance, method, seed) once; resumable")
    p.add_argument("--suite", help=f"comma list of suites ({', '.join(SUITES)}; chao-N is set N "
                   "of the Chao TOP benchmark)")
    p.add_argument("--instances", nargs="+", default=[], metavar="PATH", type=nonempty,
                   help="instance folders (every .json/.txt), files or names like small-03 "
                   "or p4.2.a")
    p.add_argument("--methods", "-m", required=True, help="comma list of solver names")
    p.add_argument("--seeds", default="1",
                   help="count (seeds 0..N-1) or comma list (default 1); deterministic "
                   "methods run once per instance")
    p.add_argument("--time-limit", action="append", default=[], metavar="[METHOD=]SECONDS",
                   help="per-run limit for all methods, or for one; repeatable")
    p.add_argument("--param", action="append", default=[], metavar="METHOD.KEY=VALUE",
                   help="solver parameter, repeatable")
    _execution_arguments(p)
    p.add_argument("--out", "-o", default="runs", type=nonempty,
                   help="folder for results.jsonl, or a .jsonl path (default runs)")
    p.set_defaults(run=cmd_batch)

    p = subparsers.add_parser("report", help="gap tables (Markdown, CSV) and plots of results")
    p.add_argument("results", nargs="+", type=nonempty, help="results .jsonl files or folders")
    p.add_argument("-o", "--output", default="report", type=nonempty,
                   help="folder (default report)")
    p.add_argument("--instances", nargs="+", default=[], metavar="PATH", type=nonempty,
                   help="instance files/folders of non-suite runs (route maps, bounds)")
    p.add_argument("--no-plots", action="store_true", help="tables only")
    p.set_defaults(run=cmd_report)

    p = subparsers.add_parser("benchmark", help="rerun the committed benchmark into a folder")
    p.add_argument("--out", "-o", type=nonempty,
                   help=f"folder (default {BENCHMARK_FOLDER}; a smoke run with --seeds, "
                   "--methods or --limit-instances needs its own)")
    p.add_argument("--seeds", help="override every suite's seed count (e.g. 1 for a smoke run)")
    p.add_argument("--methods", "-m", help="comma list: a subset of the benchmark's methods "
                   "(or others, without time limits) for smoke runs")
    p.add_argument("--limit-instances", type=int, metavar="N",
                   help="only the first N instances of each suite (smoke runs)")
    p.add_argument("--no-plots", action="store_true", help="tables only")
    _execution_arguments(p)
    p.set_defaults(run=cmd_benchmark)


def _execution_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--jobs", "-j", type=int,
                   help="local worker processes (default: the cores this process may use, "
                   "by its affinity mask and CPU quota)")
    p.add_argument("--dask", metavar="ADDRESS",
                   help="run on a Dask scheduler, e.g. tcp://host:8786 (needs etop[dask])")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
