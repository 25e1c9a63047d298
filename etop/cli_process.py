"""How the ``etop`` process meets its surroundings: a reader that closes the pipe, SIGTERM.

* A closed stdout (``etop suite small -o d | head -1``) must neither abort the command nor
  print an error: the command still writes every file and exits quietly, as Unix tools do.
* SIGTERM (``kill``, a job scheduler) stops the command as Ctrl-C does: cleanup code runs
  (a batch stops its worker processes; its results file keeps every finished run) and the
  process exits with 143 (128 + SIGTERM).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Iterator
from typing import TextIO

EXIT_TERMINATED = 128 + signal.SIGTERM


class Terminated(BaseException):
    """SIGTERM arrived; raised in the main thread so that ``finally`` blocks run.

    A BaseException, like KeyboardInterrupt, so that ``except Exception`` handlers that record
    a failed run and go on do not swallow it.
    """


class QuietOnClosedPipe:
    """A text stream that sends its output to /dev/null once the reader has gone.

    Wraps stdout: on the first BrokenPipeError the file descriptor is pointed at /dev/null, so
    the rest of the command's output (and the flush at exit) is dropped instead of failing.
    """

    def __init__(self, stream: TextIO) -> None:
        self._stream = stream

    def _drop_output(self) -> None:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, self._stream.fileno())
        os.close(devnull)

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            self._drop_output()
            return len(text)

    def flush(self) -> None:
        try:
            self._stream.flush()
        except BrokenPipeError:
            self._drop_output()

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


def _raise_terminated(signum: int, frame: object) -> None:
    raise Terminated


@contextlib.contextmanager
def command_process() -> Iterator[None]:
    """Run a CLI command with a pipe-safe stdout and SIGTERM raising :class:`Terminated`.

    Both are restored afterwards (``etop.cli.main`` is also called in-process, by tests and
    by scripts). The SIGTERM handler is installed only in the main thread, where Python
    allows it.
    """
    stdout = sys.stdout
    sys.stdout = QuietOnClosedPipe(stdout)
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _raise_terminated) if in_main_thread else None
    try:
        yield
    finally:
        with contextlib.suppress(BrokenPipeError):
            sys.stdout.flush()
        sys.stdout = stdout
        if in_main_thread:
            # None: the previous handler was not set from Python; the default is what it was
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)

