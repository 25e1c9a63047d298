"""etop.child: a function in a child process, its answer, its failures, its deadline."""

from __future__ import annotations

import pytest

from etop.child import ChildProcess

HELPER = """\
import os, time

def echo_length(argument, seconds):
    time.sleep(1.0)
    return b"x" * len(argument)

def expire(argument, seconds):
    os._exit(3)

def fail(argument, seconds):
    raise KeyError(argument)
"""


@pytest.fixture
def helper(tmp_path, monkeypatch) -> str:
    """A module the child can import (through PYTHONPATH): its name."""
    (tmp_path / "child_helper.py").write_text(HELPER)
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    return "child_helper"


def test_large_arguments_and_answers_pass_without_blocking(helper, children) -> None:
    """``answer(wait=False)`` is None while the child runs; an argument and an answer
    larger than a pipe's buffer come through whole (all three streams are files)."""
    child = ChildProcess(f"{helper}:echo_length", b"y" * (1 << 20), 30.0)
    assert child.answer(wait=False) is None and not child.done()
    assert child.answer() == b"x" * (1 << 20) and child.done()
    assert [process.returncode for process in children] == [0]


def test_a_child_that_ends_itself_answers_none_and_one_that_fails_says_why(helper) -> None:
    assert ChildProcess(f"{helper}:expire", None, 30.0).answer() is None
    with pytest.raises(RuntimeError, match="child process failed: KeyError: 'key'"):
        ChildProcess(f"{helper}:fail", "key", 30.0).answer()


def test_a_stopped_child_answers_none(helper, children) -> None:
    child = ChildProcess(f"{helper}:echo_length", b"", 30.0)
    child.stop()
    assert child.done() and child.answer() is None and children[0].returncode < 0


@pytest.fixture
def cgroup(tmp_path, monkeypatch):
    """Point etop.child at quota files under ``tmp_path`` (none of them exists at first)."""
    from etop import child

    v2, quota, period = tmp_path / "cpu.max", tmp_path / "quota_us", tmp_path / "period_us"
    monkeypatch.setattr(child, "CGROUP_V2_CPU_MAX", v2)
    monkeypatch.setattr(child, "CGROUP_V1_QUOTA", quota)
    monkeypatch.setattr(child, "CGROUP_V1_PERIOD", period)
    return v2, quota, period


def test_cpu_quota_reads_cgroup_v2_then_v1(cgroup) -> None:
    from etop.child import cpu_quota

    v2, quota, period = cgroup
    assert cpu_quota() is None  # no file: no quota
    quota.write_text("150000\n")
    period.write_text("100000\n")
    assert cpu_quota() == pytest.approx(1.5)
    quota.write_text("-1\n")  # v1 without a quota
    assert cpu_quota() is None
    v2.write_text("250000 100000\n")  # v2 comes first
    assert cpu_quota() == pytest.approx(2.5)
    v2.write_text("max 100000\n")
    assert cpu_quota() is None


def test_usable_cores_is_the_affinity_mask_capped_by_the_quota(cgroup, monkeypatch) -> None:
    import os

    from etop import child

    v2, _, _ = cgroup
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(64)), raising=False)
    assert child.usable_cores() == 64
    v2.write_text("200000 100000\n")
    assert child.usable_cores() == 2
    v2.write_text("150000 100000\n")  # a share of a core still runs a process
    assert child.usable_cores() == 2
    v2.write_text("10000 100000\n")
    assert child.usable_cores() == 1
