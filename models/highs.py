"""HiGHS without its console banner.

highspy 1.16 prints "Running HiGHS ..." from the C++ constructor of the first ``Highs`` object
of a process, before any option can switch output off; that line would corrupt ``--json``
output and flood batch logs. The first construction therefore runs with file descriptor 1
pointed at /dev/null (the banner is written by C++, so redirecting ``sys.stdout`` is not
enough).
"""

from __future__ import annotations

import os
import sys

import highspy

_banner_consumed = False


def consume_banner() -> None:
    """Create and drop one ``Highs`` with stdout silenced, once per process."""
    global _banner_consumed
    if _banner_consumed:
        return
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
            highspy.Highs()
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    _banner_consumed = True


def quiet_highs(threads: int = 1) -> highspy.Highs:
    """A new ``Highs`` with output off and ``threads`` threads."""
    consume_banner()
    model = highspy.Highs()
    model.setOptionValue("output_flag", False)
    model.setOptionValue("threads", threads)
    return model
