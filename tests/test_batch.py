"""Batch runs: kill -9 and resume, error capture, deterministic methods, Dask, the CLI."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import batch_solvers
import pytest
from batch_solvers import tiny_instances

import etop
from etop import EtopError
from etop.batch import dask_executor, read_results, result_key, run_key
from etop.cli import main
from etop.report import build_report
from etop.result import ERROR
from etop.solvers import Solver

TESTS = Path(__file__).parent


def _check_plans(results, instances):
    by_name = {instance.name: instance for instance in instances}
    for result in results:
        if result.status != ERROR:
            evaluation = etop.evaluate(by_name[result.instance], result.plan)
            assert evaluation.feasible and evaluation.reward == result.reward


def _lines(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


BATCH_SCRIPT = """
import sys
import batch_solvers, etop
etop.run_batch(batch_solvers.tiny_instances(3), ["slow", "greedy"], seeds=6, out=sys.argv[1],
               params={"slow": {"delay": 0.15}}, jobs=2, progress=False)
"""


def _start_batch(out: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(TESTS)}
    return subprocess.Popen([sys.executable, "-c", BATCH_SCRIPT, str(out)], env=env,
                            start_new_session=True, stderr=subprocess.PIPE)


def test_a_batch_killed_mid_run_resumes_with_every_run_exactly_once(tmp_path):
    out = tmp_path / "runs"
    path = out / "results.jsonl"
    process = _start_batch(out)
    deadline = time.monotonic() + 60
    while not (path.exists() and len(path.read_bytes().splitlines()) >= 4):
        assert process.poll() is None, process.stderr.read().decode()
        assert time.monotonic() < deadline, "the batch wrote nothing"
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGKILL)  # the pool workers too
    process.wait()
    before = path.read_bytes()
    assert 4 <= len(before.splitlines()) < 21  # killed mid-run
    # A crash during a write leaves a torn last line; resume must drop it.
    with path.open("ab") as file:
        file.write(b'{"instance": "tiny-0", "method": "slow", "rew')
    assert len(read_results(out)) == len(before.splitlines())

    resumed = _start_batch(out)
    assert resumed.wait(timeout=120) == 0, resumed.stderr.read().decode()
    after = path.read_bytes()
    assert after.startswith(before)  # recorded runs are kept, never rewritten
    records = _lines(path)  # every line parses
    keys = [run_key(r["instance"], r["method"], r["seed"], r["params"]) for r in records]
    expected = {run_key(f"tiny-{i}", "slow", seed, {"delay": 0.15})
                for i in range(3) for seed in range(6)}
    expected |= {run_key(f"tiny-{i}", "greedy", None, {}) for i in range(3)}
    assert len(keys) == len(set(keys)) == 21
    assert set(keys) == expected
    _check_plans(read_results(path), tiny_instances(3))


def test_the_default_pool_has_one_worker_per_usable_core(tmp_path, monkeypatch):
    import etop.batch

    workers = []

    class RecordingPool(ThreadPoolExecutor):
        def __init__(self, max_workers, initializer=None):
            workers.append(max_workers)
            super().__init__(max_workers)

    monkeypatch.setattr(etop.batch, "ProcessPoolExecutor", RecordingPool)
    monkeypatch.setattr(etop.batch, "usable_cores", lambda: 3)  # e.g. a quota of 3 CPUs
    results = etop.run_batch(tiny_instances(5), ["greedy"], seeds=2, out=tmp_path,
                             progress=False)
    assert workers == [3]
    assert len(results) == 5  # (greedy is deterministic: one run per instance)
    _check_plans(results, tiny_instances(5))


def test_a_run_that_raises_is_recorded_as_error_and_the_batch_goes_on(tmp_path):
    instances = tiny_instances(2)
    with ThreadPoolExecutor(2) as pool:
        results = etop.run_batch(instances, ["boom"], seeds=4, executor=pool, out=tmp_path,
                                 progress=False)
    assert [(r.instance, r.seed) for r in results] == [
        (i.name, seed) for i in instances for seed in range(4)]
    errors = [r for r in results if r.status == ERROR]
    assert [(r.instance, r.seed) for r in errors] == [
        ("tiny-0", 1), ("tiny-0", 3), ("tiny-1", 1), ("tiny-1", 3)]
    assert all(r.message == f"RuntimeError: odd seed {r.seed}" and r.reward == 0
               and r.routes == [[], [], []] for r in errors)
    _check_plans(results, instances)
    recorded = read_results(tmp_path)
    assert sorted(map(result_key, recorded)) == sorted(map(result_key, results))
    assert {r.status for r in recorded if r.seed % 2} == {ERROR}


def test_resume_skips_recorded_runs_and_deterministic_methods_run_once(tmp_path):
    calls = []

    def counted(instance, *, seed=None, time_limit=None):
        calls.append((instance.name, seed, time_limit))
        return etop.solve(instance, "greedy")

    etop.register("counted", counted, deterministic=True)
    instances = tiny_instances(3)
    with ThreadPoolExecutor(1) as pool:
        first = etop.run_batch(instances[:2], ["counted", "slow"], seeds=[5, 9],
                               executor=pool, out=tmp_path / "r.jsonl", progress=False,
                               time_limit={"counted": 7.0}, params={"slow": {"delay": 0.0}})
        assert sorted(calls) == [("tiny-0", None, 7.0), ("tiny-1", None, 7.0)]
        assert [(r.method, r.seed) for r in first[:3]] == [
            ("counted", None), ("slow", 5), ("slow", 9)]
        again = etop.run_batch(instances, ["counted", "slow"], seeds=[5, 9], executor=pool,
                               out=tmp_path / "r.jsonl", progress=False,
                               time_limit={"counted": 7.0}, params={"slow": {"delay": 0.0}})
        assert sorted(calls) == [("tiny-0", None, 7.0), ("tiny-1", None, 7.0),
                                 ("tiny-2", None, 7.0)]  # only the new instance ran
        assert [r.to_dict() for r in again[:6]] == [r.to_dict() for r in first]
        assert len(_lines(tmp_path / "r.jsonl")) == 9
        # Another time limit is another experiment: it runs, beside the recorded one.
        longer = etop.run_batch(instances[:1], ["counted"], executor=pool,
                                out=tmp_path / "r.jsonl", progress=False, time_limit=8.0)
    assert calls[-1] == ("tiny-0", None, 8.0) and longer[0].time_limit == 8.0
    assert len(_lines(tmp_path / "r.jsonl")) == 10


def test_a_record_made_before_a_parameter_existed_is_the_run_with_its_default(tmp_path):
    """Records keep every parameter a method had when they were made; a parameter added
    since (its default keeping the old behaviour) must not turn them into other runs."""
    calls = []

    def grown(instance, *, seed=None, time_limit=None, speed=1.0, new_option=False):
        calls.append((seed, speed, new_option))
        return etop.solve(instance, "greedy")

    etop.register("grown", grown)
    instances = tiny_instances(1)
    out = tmp_path / "r.jsonl"
    with ThreadPoolExecutor(1) as pool:
        etop.run_batch(instances, ["grown"], seeds=[1, 2], executor=pool, out=out,
                       progress=False)
        records = _lines(out)
        for record in records:  # as written before new_option existed
            del record["params"]["new_option"]
        out.write_text("".join(json.dumps(record) + "\n" for record in records))
        calls.clear()
        again = etop.run_batch(instances, ["grown"], seeds=[1, 2], executor=pool, out=out,
                               progress=False)
        assert calls == [] and len(again) == 2 and len(_lines(out)) == 2
        assert len(build_report(read_results(out)).results) == 2
        # a value other than the default is another run
        etop.run_batch(instances, ["grown"], seeds=[1], executor=pool, out=out,
                       progress=False, params={"grown": {"new_option": True}})
    assert calls == [(1, 1.0, True)] and len(_lines(out)) == 3
    assert run_key("i", "grown", 1, {"speed": 1.0}) == run_key("i", "grown", 1, {})
    assert run_key("i", "grown", 1, {"speed": 2.0}) != run_key("i", "grown", 1, {})


def test_bad_batches_raise_before_running(tmp_path):
    instances = tiny_instances(2)
    for kwargs, words in [
        ({"methods": ["nope"]}, "unknown method"),
        ({"methods": ["slow"], "params": {"slow": {"speed": 1}}}, "no parameter 'speed'"),
        ({"methods": ["slow"], "time_limit": {"greedy": 1.0}}, "not among the methods"),
        ({"methods": ["slow"], "time_limit": 0.0}, "must be > 0"),
        ({"methods": ["slow"], "seeds": 0}, "seeds is 0"),
        ({"methods": ["slow", "slow"]}, "listed twice"),
        ({"methods": ["slow"], "instances": instances + instances[:1]}, "named 'tiny-0'"),
    ]:
        kwargs.setdefault("instances", instances)
        with pytest.raises(EtopError, match=words):
            etop.run_batch(out=tmp_path, progress=False, **kwargs)
    assert not (tmp_path / "results.jsonl").exists()


def test_a_corrupt_line_before_good_ones_is_an_error_not_silently_dropped(tmp_path):
    good = etop.solve(tiny_instances(1)[0], "greedy").to_json()
    path = tmp_path / "results.jsonl"
    path.write_text(f"{good}\nnot json\n{good}\n")
    with pytest.raises(EtopError, match="line 2 is not a result record"):
        read_results(path)
    path.write_text(f"{good}\n\n{good[:30]}")
    assert len(read_results(path)) == 1


def test_a_tiny_batch_runs_on_a_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    instances = tiny_instances(2)
    with (distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                   dashboard_address=None) as cluster,
          distributed.Client(cluster) as client):
        results = etop.run_batch(instances, ["greedy", "slow"], seeds=2,
                                 executor=client.get_executor(), out=tmp_path,
                                 params={"slow": {"delay": 0.0}}, progress=False)
    assert [(r.instance, r.method, r.seed) for r in results] == [
        (i.name, m, s) for i in instances for m, s in (("greedy", None), ("slow", 0),
                                                         ("slow", 1))]
    assert all(r.status != ERROR for r in results)
    _check_plans(results, instances)
    assert len(read_results(tmp_path)) == 6


def test_dask_without_distributed_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(EtopError, match=r"etop\[dask\]"):
        dask_executor("tcp://127.0.0.1:8786")


def test_cli_batch_and_report(tmp_path, capsys):
    folder = tmp_path / "instances"
    for instance in tiny_instances(2):
        etop.save_instance(instance, folder / f"{instance.name}.json")
    args = ["batch", "--instances", str(folder), "small-01", "-m", "greedy,boom",
            "--seeds", "0,1", "--time-limit", "5", "--time-limit", "greedy=2", "--jobs", "2",
            "--out", str(tmp_path / "runs"), "--quiet"]
    assert main(args) == 1  # a run ended in error: every run is recorded all the same
    assert "9 runs (3 errors) recorded" in capsys.readouterr().err
    assert main(args) == 1  # resumed: nothing left to run
    assert ": 0 new, 9 already there;" in capsys.readouterr().err
    assert len(_lines(tmp_path / "runs" / "results.jsonl")) == 9
    assert main(["report", str(tmp_path / "runs"), "-o", str(tmp_path / "report"),
                 "--instances", str(folder), "--no-plots"]) == 0
    table = capsys.readouterr().out
    assert table.splitlines()[0] == "| method | small gap | other gap |"
    assert (tmp_path / "report" / "summary.csv").read_text().startswith("scale,method,")
    assert main(["batch", "--suite", "small", "-m", "greedy", "--param", "greedy=1",
                 "--out", str(tmp_path / "x")]) == 2
    assert "METHOD.KEY=VALUE" in capsys.readouterr().err


def test_cli_batch_refuses_repeated_seeds_and_methods_it_cannot_run_before_running(
        tmp_path, capsys):
    out = tmp_path / "runs"
    assert main(["batch", "--suite", "small", "-m", "greedy,ga", "--seeds", "1,2,1",
                 "--out", str(out), "--quiet"]) == 2
    assert "seeds: seed 1 is listed more than once" in capsys.readouterr().err
    etop.register("needs-absent", Solver("needs-absent", batch_solvers.slow,
                                         requires=("etop_absent_module",),
                                         install="pip install absent"))
    assert main(["batch", "--instances", "small-00", "-m", "greedy,needs-absent",
                 "--out", str(out), "--quiet"]) == 2
    assert "needs-absent' needs etop_absent_module: pip install absent" in \
        capsys.readouterr().err
    assert not out.exists()


def test_cli_benchmark_refuses_a_smoke_run_into_the_committed_results(
        tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["benchmark", "--seeds", "1", "--limit-instances", "1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "--seeds and --limit-instances make a partial run" in err and "--out" in err
    assert list(tmp_path.iterdir()) == []


def test_cli_benchmark_smoke_run(tmp_path, capsys):
    args = ["benchmark", "--out", str(tmp_path), "--methods", "greedy", "--seeds", "1",
            "--limit-instances", "1", "--jobs", "1", "--quiet", "--no-plots"]
    assert main(args) == 0
    files = sorted(p.name for p in (tmp_path / "benchmark").iterdir())
    assert files == sorted(f"{name}.jsonl" for name in
                           ("small", "medium", "large", "medium-tight", "large-tight"))
    assert capsys.readouterr().out.startswith("| method | small gap | medium gap |")
    assert "| large-tight | 1 | 1 | 1 | 0 |" in (tmp_path / "benchmark.md").read_text()
    assert (tmp_path / "report.md").exists()


assert batch_solvers.slow  # registered at import, used by name above


@pytest.mark.parametrize("junk", [b"hello\nworld\n", b'{"a": 1}\n', b"\x00\xff\xfe\x01",
                                  b"RESULT_LINE garbage line\n"])
def test_a_results_file_with_foreign_lines_is_refused_and_left_alone(tmp_path, junk):
    path = tmp_path / "results.jsonl"
    if junk.startswith(b"RESULT_LINE"):
        good = etop.solve(tiny_instances(1)[0], "greedy").to_json().encode() + b"\n"
        junk = good + junk.removeprefix(b"RESULT_LINE ")
    path.write_bytes(junk)
    with pytest.raises(etop.EtopError, match="is not a result record"):
        etop.run_batch(tiny_instances(1), ["greedy"], out=tmp_path, progress=False)
    assert path.read_bytes() == junk
