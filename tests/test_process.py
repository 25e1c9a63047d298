"""The etop process in a pipeline and under a signal: a closed stdout, SIGTERM of a batch."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from etop.batch import read_results

TESTS = Path(__file__).parent
#: The CLI with the test solvers of batch_solvers.py registered (``slow`` sleeps ``delay`` s).
ETOP = [sys.executable, "-c",
        "import sys, batch_solvers; from etop.cli import main; sys.exit(main())"]


def _popen(*args: str, **kwargs) -> subprocess.Popen:
    path = os.pathsep.join(filter(None, [str(TESTS), os.environ.get("PYTHONPATH")]))
    env = {**os.environ, "PYTHONPATH": path}
    # A session of its own: the test can kill the whole process group, so that no worker is
    # left behind even when the test fails.
    return subprocess.Popen([*ETOP, *args], env=env, cwd=tempfile.gettempdir(),
                            stderr=subprocess.PIPE, text=True, start_new_session=True, **kwargs)


def _closed_stdout_run(*args: str) -> tuple[int, str]:
    """Run with a stdout pipe whose only reader is gone before the first write."""
    process = _popen(*args, stdout=subprocess.PIPE)
    process.stdout.close()
    _, stderr = process.communicate(timeout=120)
    return process.returncode, stderr


def test_a_closed_stdout_neither_stops_the_command_nor_prints_an_error(tmp_path):
    code, stderr = _closed_stdout_run("suite", "small", "-o", str(tmp_path / "suite"))
    assert (code, stderr) == (0, "")
    assert len(list((tmp_path / "suite").glob("small-*.json"))) == 10

    code, stderr = _closed_stdout_run("solve", "small-00", "-m", "greedy", "--json",
                                      "-o", str(tmp_path / "plan.json"))
    assert (code, stderr) == (0, "")
    assert (tmp_path / "plan.json").stat().st_size > 0


def _children(pid: int) -> list[int]:
    found = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        found += [int(child) for child in (task / "children").read_text().split()]
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"


def test_sigterm_stops_a_batch_and_its_workers_and_keeps_the_results_file_valid(tmp_path):
    out = tmp_path / "runs"
    results = out / "results.jsonl"
    process = _popen("batch", "--suite", "small", "-m", "greedy,slow", "--seeds", "2",
                     "--param", "slow.delay=120", "--jobs", "2", "-q", "-o", str(out),
                     stdout=subprocess.DEVNULL)
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 90
        # small-00 greedy finishes at once; then both workers sit in 120 s sleeps.
        while not (results.exists() and results.read_bytes().count(b"\n") >= 1
                   and len(_children(process.pid)) >= 2):
            assert process.poll() is None, process.stderr.read()
            assert time.monotonic() < deadline, "the batch did not start its runs"
            time.sleep(0.05)
        workers = _children(process.pid)
        process.send_signal(signal.SIGTERM)
        assert process.wait(timeout=20) == 128 + signal.SIGTERM
        assert process.stderr.read().strip() == "etop: terminated"
        time.sleep(0.5)
        assert not [pid for pid in workers if _alive(pid)], "workers outlived the batch"
        recorded = read_results(results)  # every line is a whole record
        assert recorded and all(result.method == "greedy" for result in recorded)
    finally:  # leave no process behind, whatever failed
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        for pid in workers:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
