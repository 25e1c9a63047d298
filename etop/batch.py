"""Batch runs: every (instance, method, seed) once, each result appended to one JSON Lines file.

A batch is a list of :class:`Task` objects handed to a :class:`concurrent.futures.Executor`
(a local process pool by default, a Dask cluster through :func:`dask_executor`, or any other
executor). Workers rebuild the instance from its JSON form and look the solver up by name, so
a task is plain data that any executor can ship.

The results file (``results.jsonl`` in the ``out`` folder) holds one :class:`Result` per line
in its JSON form. Only the process that runs :func:`run_batch` writes it: each line is written
with one ``write`` call and flushed to disk (``fsync``) before the next run is counted as done,
so a batch killed at any moment loses at most the runs in flight. A torn last line (power loss)
is ignored when reading and cut off before the file is appended to again. Running the same batch
again skips every run already recorded; a run is identified by its :func:`run_key` (instance
name, method, seed, the parameters that differ from the method's defaults, time limit).
"""

from __future__ import annotations

import functools
import importlib
import json
import os
import signal
import time
from collections.abc import Iterable, Mapping, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from etop.child import usable_cores
from etop.errors import EtopError
from etop.instance import Instance
from etop.io import instance_from_dict, instance_to_dict
from etop.result import ERROR, Result, _json_default
from etop.solvers import check_seed, check_time_limit, get_solver

try:  # advisory lock against two batches appending to one file; POSIX only
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

RESULTS_FILE = "results.jsonl"
#: Most seeds one batch takes as a count (tasks are planned up front).
MAX_SEEDS = 100_000

RunKey = tuple[str, str, "int | None", str, "float | None"]


@functools.cache
def _canonical_defaults(method: str) -> dict[str, str]:
    """The method's parameter defaults as canonical JSON; none for a method this process
    cannot load (its records then keep every parameter in their key). Cached: a batch keys
    thousands of records."""
    try:
        defaults = get_solver(method).defaults
    except EtopError:
        return {}
    return {name: _canonical(value) for name, value in defaults.items()}


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, default=_json_default)


def run_key(instance: str, method: str, seed: int | None, params: Mapping[str, Any],
            time_limit: float | None = None) -> RunKey:
    """The identity of a run: what resume compares (the time limit in seconds, since the same
    run with another limit is another experiment). Of ``params`` only those that differ from
    the method's current defaults count, as canonical JSON: a record made before a parameter
    existed, or with a default spelt out, is the same run as one made with that default (a
    new parameter's default keeps the method's old behaviour); a record made with a value
    that is no longer the default is another run."""
    defaults = _canonical_defaults(method)
    explicit = {name: value for name, value in params.items()
                if defaults.get(name) != _canonical(value)}
    return (instance, method, seed, _canonical(explicit),
            None if time_limit is None else float(time_limit))


def result_key(result: Result) -> RunKey:
    return run_key(result.instance, result.method, result.seed, result.params,
                   result.time_limit)


@dataclass(frozen=True)
class Task:
    """One run, as plain picklable data.

    ``instance`` is the instance's JSON form (:func:`etop.io.instance_to_dict`); ``params``
    are already validated (defaults filled in). ``module`` is imported in the worker before the
    solver is looked up, so that a solver registered with :func:`etop.register` when its module
    is imported is found in a fresh worker process too.
    """

    instance: dict[str, Any]
    method: str
    seed: int | None
    params: dict[str, Any] = field(default_factory=dict)
    time_limit: float | None = None
    module: str | None = None

    @property
    def key(self) -> RunKey:
        return run_key(self.instance["name"], self.method, self.seed, self.params,
                       self.time_limit)


def run_task(task: Task) -> Result:
    """Run one task (in a worker); an exception becomes a Result with status ``error``."""
    start = time.perf_counter()
    try:
        if task.module:
            importlib.import_module(task.module)
        instance = instance_from_dict(task.instance, where=f"task {task.instance.get('name')}")
        return get_solver(task.method)(instance, seed=task.seed, time_limit=task.time_limit,
                                       **task.params)
    except Exception as exc:  # the batch goes on; the message says what went wrong
        return Result(instance=task.instance["name"], method=task.method,
                      routes=[[] for _ in task.instance["speeds"]], reward=0.0, status=ERROR,
                      seconds=time.perf_counter() - start, params=dict(task.params),
                      seed=task.seed, message=f"{type(exc).__name__}: {exc}",
                      time_limit=task.time_limit)


# ---- the results file ----------------------------------------------------------------------
def results_path(out: str | os.PathLike) -> Path:
    """``out`` itself when it names a ``.jsonl`` file, else ``out/results.jsonl``."""
    path = Path(out)
    return path if path.suffix == ".jsonl" else path / RESULTS_FILE


def _parse_lines(path: Path) -> tuple[list[Result], int]:
    """The records of one file and the byte length of its intact part.

    Only a last line that lacks its line end and starts like a record (``{``) is tolerated,
    as a torn write; any other line that is not a result raises EtopError naming it, since
    dropping it would silently lose data.
    """
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return [], 0
    except OSError as exc:
        raise EtopError(f"{path}: cannot read ({exc.strerror or exc})") from None
    results: list[Result] = []
    good_end = 0
    for number, line in enumerate(data.splitlines(keepends=True), start=1):
        torn = not line.endswith(b"\n")
        if line.strip():
            try:
                if torn:
                    raise ValueError("no line end")
                results.append(Result.from_dict(json.loads(line)))
            except (ValueError, TypeError, AttributeError, EtopError):
                if torn and line.lstrip().startswith(b"{"):
                    break
                raise EtopError(f"{path}: line {number} is not a result record") from None
        good_end += len(line)
    return results, good_end


def read_results(path: str | os.PathLike) -> list[Result]:
    """Every result in a ``.jsonl`` file, or in all ``*.jsonl`` files of a folder (sorted).

    A torn last line is ignored. Raises EtopError for a missing path or a corrupt record.
    """
    path = Path(path)
    if path.is_dir():
        files = sorted(path.rglob("*.jsonl"))
        if not files:
            raise EtopError(f"{path}: no *.jsonl results file in this folder")
    elif path.is_file():
        files = [path]
    else:
        raise EtopError(f"{path}: no such results file or folder")
    results = []
    for file in files:
        records = _parse_lines(file)[0]
        if not records:
            raise EtopError(f"{file}: holds no result record")
        results.extend(records)
    return results


class ResultsFile:
    """The append-only results file of one batch (a context manager holding a lock)."""

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_APPEND, 0o644)
        if fcntl is not None:
            try:
                fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(self._fd)
                raise EtopError(f"{self.path}: another batch is writing this file") from None
        self.results, intact = _parse_lines(self.path)
        if intact < os.fstat(self._fd).st_size:
            os.ftruncate(self._fd, intact)  # cut a torn last line before appending

    def append(self, result: Result) -> None:
        """Write one record as a whole line and force it to disk."""
        data = (result.to_json() + "\n").encode("utf-8")
        written = os.write(self._fd, data)
        if written != len(data):  # a short write to a regular file means the disk is full
            raise EtopError(f"{self.path}: short write ({written} of {len(data)} bytes)")
        os.fsync(self._fd)
        self.results.append(result)

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> ResultsFile:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


# ---- planning and running a batch ------------------------------------------------------------
def _per_method(value: Any, methods: Sequence[str], what: str) -> dict[str, Any]:
    """A single value for every method, or a mapping method -> value (others: None)."""
    if not isinstance(value, Mapping):
        return dict.fromkeys(methods, value)
    unknown = sorted(set(value) - set(methods))
    if unknown:
        raise EtopError(f"{what} given for {unknown[0]!r}, which is not among the methods "
                        f"({', '.join(methods)})")
    return {method: value.get(method) for method in methods}


def plan_tasks(instances: Iterable[Instance], methods: Sequence[str],
               seeds: int | Sequence[int] = 1, *,
               time_limit: float | Mapping[str, float | None] | None = None,
               params: Mapping[str, Mapping[str, Any]] | None = None) -> list[Task]:
    """The tasks of a batch, instance by instance, method by method, seed by seed.

    ``seeds`` is a count (seeds 0..count-1) or a list; deterministic solvers run once per
    instance with seed None. ``time_limit`` (seconds) and ``params`` may be given per method.
    Raises EtopError for an unknown method, an invalid parameter, duplicate instance names or
    duplicate methods.
    """
    instances = list(instances)
    methods = list(methods)
    if not methods:
        raise EtopError("no method given")
    if len(set(methods)) != len(methods):
        raise EtopError(f"methods listed twice: {', '.join(methods)}")
    names = [instance.name for instance in instances]
    duplicates = sorted({name for name in names if names.count(name) > 1})
    if duplicates:
        raise EtopError(f"two instances are named {duplicates[0]!r}; a batch needs unique names")
    if isinstance(seeds, int):
        if not 1 <= seeds <= MAX_SEEDS:
            raise EtopError(f"seeds is {seeds}, expected a count from 1 to {MAX_SEEDS} or a "
                            "list of seeds")
        seeds = list(range(seeds))
    for seed in seeds:
        check_seed(seed)
    seeds = [int(seed) for seed in seeds]
    repeated = [seed for index, seed in enumerate(seeds) if seed in seeds[:index]]
    if repeated:
        raise EtopError(f"seeds: seed {repeated[0]} is listed more than once")
    limits = _per_method(time_limit, methods, "a time limit")
    for method, limit in limits.items():
        check_time_limit(limit, f"time limit of {method!r}")
    options = _per_method(params or {}, methods, "parameters")
    plans = []
    for method in methods:
        solver = get_solver(method)
        solver.check_available()  # a method that cannot run here fails now, not once per run
        values = solver.validate(options[method] or {})
        module = getattr(solver.function, "__module__", None)
        plans.append((method, None if module == "__main__" else module,
                      [None] if solver.deterministic else seeds, values))
    tasks = []
    for instance in instances:
        data = instance_to_dict(instance)
        for method, module, method_seeds, values in plans:
            tasks.extend(Task(data, method, seed, values, limits[method], module)
                         for seed in method_seeds)
    return tasks


def run_batch(instances: Iterable[Instance], methods: Sequence[str],
              seeds: int | Sequence[int] = 1, executor: Executor | None = None,
              out: str | os.PathLike | None = None, *,
              time_limit: float | Mapping[str, float | None] | None = None,
              params: Mapping[str, Mapping[str, Any]] | None = None,
              jobs: int | None = None, progress: bool = True) -> list[Result]:
    """Run every (instance, method, seed) once and return their results in task order.

    See :func:`plan_tasks` for ``seeds``, ``time_limit`` (seconds) and ``params``. ``out`` is a
    folder (results go to ``out/results.jsonl``) or a ``.jsonl`` path; runs already recorded
    there are skipped and returned as recorded. Without ``executor`` a process pool of ``jobs``
    workers (default: :func:`etop.child.usable_cores`) runs the tasks. ``progress`` draws a
    tqdm bar on stderr. A run that raises is recorded with status ``error``; a failure of the
    executor itself raises EtopError, and rerunning the batch resumes it.
    """
    tasks = plan_tasks(instances, methods, seeds, time_limit=time_limit, params=params)
    if jobs is not None and jobs < 1:
        raise EtopError(f"jobs is {jobs}, expected >= 1")
    file = ResultsFile(results_path(out)) if out is not None else None
    try:
        done = {result_key(result): result for result in (file.results if file else [])}
        pending = [task for task in tasks if task.key not in done]
        failures = sum(done[task.key].status == ERROR for task in tasks if task.key in done)
        if pending:
            own = executor is None
            if own:
                executor = ProcessPoolExecutor(
                    max_workers=min(jobs or usable_cores(), len(pending)),
                    initializer=_init_worker)
            futures = {executor.submit(run_task, task): task for task in pending}
            stopped = False
            try:
                failures = _drain(futures, done, file, total=len(tasks), failures=failures,
                                  progress=progress)
            except BaseException:
                # Interrupted (Ctrl-C, SIGTERM) or failed: runs in flight are lost anyway,
                # and waiting for them could take as long as their time limits. Our own pool's
                # workers are terminated, which fails its pending futures; cancelling them too
                # would race with that (CPython 3.11 then prints an InvalidStateError from the
                # pool's thread). Another executor's tasks are cancelled.
                if own:
                    _stop_workers(executor)
                    stopped = True
                else:
                    for future in futures:
                        future.cancel()
                raise
            finally:
                if own:
                    executor.shutdown(wait=True, cancel_futures=not stopped)
    finally:
        if file is not None:
            file.close()
    return [done[task.key] for task in tasks]


def _init_worker() -> None:
    """Worker start-up: the default SIGTERM action, so that stopping a worker stops it even
    when the parent (a forked CLI process) handles SIGTERM itself."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _stop_workers(executor: ProcessPoolExecutor) -> None:
    """Terminate the pool's worker processes now, whatever they are running.

    ``ProcessPoolExecutor`` has no public call for this (``shutdown`` waits for running
    tasks), so this reaches for its process table.
    """
    processes = getattr(executor, "_processes", None) or {}
    for process in list(processes.values()):
        process.terminate()


def _drain(futures: dict[Future, Task], done: dict[RunKey, Result], file: ResultsFile | None,
           *, total: int, failures: int, progress: bool) -> int:
    """Record each submitted task's result as it arrives; returns the failure count."""
    bar = tqdm(total=total, initial=total - len(futures), unit="run", desc="batch",
               disable=not progress, dynamic_ncols=True)
    bar.set_postfix(failures=failures)
    try:
        for future in as_completed(futures):
            task = futures[future]
            try:
                result = future.result()
            except Exception as exc:  # the executor failed (worker died), not the solver
                raise EtopError(f"the executor failed on {task.instance['name']} / "
                                f"{task.method} / seed {task.seed} ({type(exc).__name__}: "
                                f"{exc}); rerun the same batch to resume") from None
            if file is not None:
                file.append(result)
            done[task.key] = result
            failures += result.status == ERROR
            bar.set_postfix(failures=failures, refresh=False)
            bar.update()
    finally:
        bar.close()
    return failures


def dask_executor(address: str) -> Executor:
    """A concurrent.futures executor on the Dask scheduler at ``address`` (tcp://host:8786).

    Needs the optional extra ``etop[dask]`` (the ``distributed`` package).
    """
    try:
        from distributed import Client
    except ImportError:
        raise EtopError("--dask needs the optional 'distributed' package: "
                        "pip install 'etop[dask]'") from None
    try:
        client = Client(address, timeout=30)
    except (OSError, TimeoutError) as exc:
        raise EtopError(f"cannot reach the Dask scheduler at {address} ({exc})") from None
    return client.get_executor()
