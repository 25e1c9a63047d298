"""A function run in a child Python process that is killed after its deadline.

Two callers need one. HiGHS' presolve does not look at the clock, so :mod:`etop.packing`
presolves a large pool in a child it can kill. The exact solver asks a heuristic for a plan
serving every target while its tree goes on: in a child, the search runs on a second core.

The child imports the parent's etop, reads ``(function, argument, deadline, parent pid)``
pickled from its stdin, calls ``function(argument, seconds left)`` and writes the pickled
answer to its stdout. All three streams are temporary files, so neither process ever waits
for the other to read a pipe (a pickled instance can pass a pipe's 64 KiB). The child ends
itself (exit code :data:`EXPIRED`) when its parent dies, or :data:`GRACE` seconds after it
should have been killed, so that a killed batch worker leaves nothing running.
"""

from __future__ import annotations

import importlib
import math
import os
import pickle
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

#: Seconds past its time limit a child may take before it is killed.
GRACE = 0.5
#: The exit code of a child that ended itself (its parent died, or nobody killed it in
#: time): an answer of None, as for a killed one.
EXPIRED = 3
#: Looks at the run queue behind :func:`idle_cores` (the least count is taken: a process
#: that wakes for a moment is not a busy core), and the seconds between two.
RUN_QUEUE_LOOKS = 5
RUN_QUEUE_PAUSE = 0.002
#: Where Linux states a CPU quota: cgroup v2's ``cpu.max`` ("quota period" or "max
#: period") and cgroup v1's pair of files, in microseconds.
CGROUP_V2_CPU_MAX = Path("/sys/fs/cgroup/cpu.max")
CGROUP_V1_QUOTA = Path("/sys/fs/cgroup/cpu/cpu.cfs_quota_us")
CGROUP_V1_PERIOD = Path("/sys/fs/cgroup/cpu/cpu.cfs_period_us")


def cpu_quota() -> float | None:
    """The cores a CPU quota allows this process (a container's ``--cpus``; cgroup v2, else
    v1), possibly fractional; None when there is no quota or it cannot be read."""
    try:
        quota, period = CGROUP_V2_CPU_MAX.read_text().split()[:2]
    except (OSError, ValueError):
        try:
            quota = CGROUP_V1_QUOTA.read_text().strip()
            period = CGROUP_V1_PERIOD.read_text().strip()
        except OSError:
            return None
    try:
        quota_us, period_us = float(quota), float(period)
    except ValueError:  # "max": no quota
        return None
    return quota_us / period_us if quota_us > 0 and period_us > 0 else None


def usable_cores() -> int:
    """Cores this process can keep busy at once: those of its affinity mask (all of
    ``os.cpu_count()`` where there is none), at most its CPU quota rounded up; at least 1.
    (``os.cpu_count()`` alone counts the host's cores: in a container limited to 2 CPUs on a
    64-core host, 64 workers would share 2 cores and every time limit would be measured on
    a fraction of one.)"""
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    quota = cpu_quota()
    if quota is not None:
        cores = min(cores, math.ceil(quota - 1e-9))
    return max(1, cores)


def idle_cores() -> int:
    """Cores this process may run on that no runnable thread, this one included, occupies
    now: Linux's run queue (``/proc/loadavg``) against :func:`usable_cores` (its affinity
    mask and CPU quota). 0 where the run queue or the mask cannot be read (macOS, Windows),
    so a caller that would start a child only for an idle core stays in its own process.
    (In ``etop benchmark --jobs 2`` on two cores the answer is 0: a child would slow both
    runs.) A snapshot: the run queue is the host's (where a quota binds, other containers'
    threads count as busy cores: the answer errs towards 0), and two processes that look at
    the same moment may both see the same idle core."""
    try:
        os.sched_getaffinity(0)
        cores = usable_cores()
        runnable = []
        for look in range(RUN_QUEUE_LOOKS):
            if look:
                time.sleep(RUN_QUEUE_PAUSE)
            fields = Path("/proc/loadavg").read_text().split()
            runnable.append(int(fields[3].split("/")[0]))
    except (AttributeError, OSError, ValueError, IndexError):
        return 0
    return max(0, cores - min(runnable))


class ChildProcess:
    """``function`` (``"module:name"``, importable by the child) called on ``argument`` in a
    child process that has ``time_limit`` seconds from now (at least 0.01). ``function(
    argument, seconds)`` gets the seconds left when the child starts it; ``argument`` and
    the answer must pickle. The parent goes on at once; :meth:`answer` waits at most until
    :data:`GRACE` seconds after the time limit and then kills the child, :meth:`stop` kills
    it at once. OSError when the child cannot be started."""

    def __init__(self, function: str, argument: object, time_limit: float) -> None:
        time_limit = max(0.01, time_limit)
        self.deadline = time.monotonic() + time_limit  # (system-wide: the child reads it)
        payload = pickle.dumps((function, argument, self.deadline, os.getpid()))
        # (the output files are closed when the answer is read or the child is stopped)
        self._answer_file = tempfile.TemporaryFile()  # noqa: SIM115
        self._error_file = tempfile.TemporaryFile()  # noqa: SIM115
        self._answered = False
        self._answer: object = None
        root = str(Path(__file__).resolve().parents[1])  # the parent's etop, wherever we are
        with tempfile.TemporaryFile() as stdin:
            stdin.write(payload)
            stdin.seek(0)
            try:
                self._process = subprocess.Popen(
                    [sys.executable, "-c", f"import sys; sys.path.insert(0, {root!r}); "
                     "import etop.child as c; c._main()"],
                    stdin=stdin, stdout=self._answer_file, stderr=self._error_file)
            except BaseException:
                self._close()
                raise

    @property
    def returncode(self) -> int | None:
        """The child's exit code (negative: killed by that signal); None while it runs."""
        return self._process.poll()

    def done(self) -> bool:
        """True once the child has ended (answered, failed or been killed)."""
        return self._answered or self._process.poll() is not None

    def answer(self, wait: bool = True) -> object:
        """The function's answer. ``wait``: until the child ends or is killed at its
        deadline plus :data:`GRACE`; otherwise None while it still runs. None too when it
        was killed. RuntimeError, naming the child's last line of stderr, when it failed."""
        if self._answered:
            return self._answer
        if wait:
            try:
                self._process.wait(timeout=max(0.0, self.deadline + GRACE - time.monotonic()))
            except subprocess.TimeoutExpired:
                self.stop()
                return None
        elif self._process.poll() is None:
            return None
        self._answered = True
        try:
            if self._process.returncode < 0 or self._process.returncode == EXPIRED:
                return None  # killed, or ended itself
            if self._process.returncode != 0:
                raise ValueError(f"exit code {self._process.returncode}")
            self._answer_file.seek(0)
            self._answer = pickle.loads(self._answer_file.read())
            return self._answer
        except Exception as error:  # noqa: BLE001 - whatever broke, one message names it
            self._error_file.seek(0)
            lines = self._error_file.read().decode(errors="replace").strip().splitlines()
            raise RuntimeError(f"child process failed: {(lines or [str(error)])[-1]}"
                               ) from None
        finally:
            self._close()

    def stop(self) -> None:
        """Kill the child if it still runs (its answer is then None)."""
        if self._process.poll() is None:
            self._process.kill()
            self._process.wait()
        if not self._answered:
            self._answered = True
            self._close()

    def _close(self) -> None:
        self._answer_file.close()
        self._error_file.close()


def _main() -> None:
    """The child of :class:`ChildProcess`. Its own fd 1 points at stderr, so that only the
    answer reaches the answer file."""
    answer_fd = os.dup(1)
    os.dup2(2, 1)
    function, argument, deadline, parent = pickle.loads(sys.stdin.buffer.read())

    def watch() -> None:
        while os.getppid() == parent and time.monotonic() < deadline + 2 * GRACE:
            time.sleep(0.1)
        os._exit(EXPIRED)

    threading.Thread(target=watch, daemon=True).start()
    module, name = function.split(":")
    answer = getattr(importlib.import_module(module), name)(
        argument, max(0.01, deadline - time.monotonic()))
    with os.fdopen(answer_fd, "wb") as stream:
        stream.write(pickle.dumps(answer))
