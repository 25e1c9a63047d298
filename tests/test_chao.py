"""The Chao TOP benchmark as package data: names, files, best-known values, suites, the CLI and
the report."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

import etop
from etop import EtopError, Result, chao
from etop.cli import main
from etop.cli_batch import load_instances
from etop.report import build_report, instance_bounds, scale_of
from etop.result import FEASIBLE

#: Files per set, from the table in etop/data/top_chao/SOURCE.md.
SET_SIZES = {1: 54, 2: 33, 3: 60, 4: 60, 5: 78, 6: 42, 7: 60}


def test_every_instance_loads_and_has_a_best_known_value():
    names = chao.names()
    assert len(names) == sum(SET_SIZES.values()) == 387
    for name in names:
        instance = chao.load(name)
        set_number, uavs, _ = name.removeprefix("p").split(".")
        assert instance.name == name and instance.num_uavs == int(uavs)
        assert chao.set_number(name) == int(set_number)
        assert instance.end is not None and all(instance.speeds == 1)
        best = chao.best_known(name)
        assert math.isfinite(best) and 0 <= best <= instance.total_reward


def test_names_list_the_packaged_files_set_by_set_in_natural_order():
    files = {entry.name.removesuffix(".txt")
             for folder in chao.SET_FOLDERS.values()
             for entry in (chao.data_folder() / folder).iterdir()}
    assert set(chao.names()) == files
    assert {number: len(chao.names(number)) for number in SET_SIZES} == SET_SIZES
    four = chao.names(4)
    assert four[:2] == ["p4.2.a", "p4.2.b"] and four[19:21] == ["p4.2.t", "p4.3.a"]
    assert chao.names() == [name for number in SET_SIZES for name in chao.names(number)]


def test_best_known_values_are_those_of_the_csv():
    assert chao.best_known("p4.2.a") == 206 and chao.best_known("p1.2.a") == 0


@pytest.mark.parametrize("call, words", [
    (lambda: chao.load("p8.2.a"), "'p8.2.a' is not a Chao TOP instance name"),
    (lambda: chao.best_known("p4.2"), "such as 'p4.2.a'"),
    (lambda: chao.names(8), "the sets are 1 to 7"),
    (lambda: etop.suite("chao-8"), "unknown suite 'chao-8'"),
    (lambda: etop.SUITES["chao-2"].instance("p4.2.a"),
     "suite 'chao-2' holds p2.2.a .. p2.4.k; no 'p4.2.a'"),
])
def test_unknown_names_are_one_line_errors(call, words):
    with pytest.raises(EtopError, match=words) as caught:
        call()
    assert "\n" not in str(caught.value)


def test_chao_suites_are_registered_with_the_generated_ones():
    assert [name for name in etop.SUITES if name.startswith("chao")] == [
        *(f"chao-{number}" for number in SET_SIZES), "chao"]
    two = etop.suite("chao-2")
    assert [instance.name for instance in two] == chao.names(2)
    assert two[4] == chao.load(two[4].name) == etop.suite_instance(two[4].name)
    assert etop.SUITES["chao"].members() == chao.names()


def test_a_bare_chao_name_resolves_like_a_suite_member(tmp_path, monkeypatch):
    assert etop.resolve_instance("p5.3.k") == chao.load("p5.3.k")
    assert etop.resolve_instance("small-03") == etop.suite_instance("small-03")
    monkeypatch.chdir(tmp_path)
    renamed = chao.load("p2.2.b").replace(name="a file wins")
    etop.save_instance(renamed, "p5.3.k")
    assert etop.resolve_instance("p5.3.k") == renamed
    instances = load_instances(["chao-2"], ["p4.2.a", "medium-01"])
    assert [i.name for i in instances] == [*chao.names(2), "p4.2.a", "medium-01"]


def test_cli_suite_writes_every_member_of_a_set(tmp_path, capsys):
    assert main(["suite", "chao-2", "-o", str(tmp_path)]) == 0
    files = sorted(tmp_path.glob("*.json"))
    assert len(files) == 33
    assert capsys.readouterr().out.split() == [str(tmp_path / f"{n}.json") for n in chao.names(2)]
    assert etop.load_instance(tmp_path / "p2.3.f.json") == chao.load("p2.3.f")


def test_cli_show_reads_a_chao_instance_from_the_package():
    shown = subprocess.run([sys.executable, "-m", "etop.cli", "show", "p4.2.a"],
                           capture_output=True, text=True, timeout=120)
    assert shown.returncode == 0, shown.stderr
    instance = chao.load("p4.2.a")
    lines = shown.stdout.splitlines()
    assert lines[0].split() == ["instance", "p4.2.a"]
    assert f"targets n     {instance.n}" in lines
    assert f"end point     ({instance.end[0]:g}, {instance.end[1]:g})" in lines


@pytest.mark.parametrize("argv, words", [
    (["show", "p4.2.z"], "'small-03' or 'medium-tight-09', or a Chao TOP instance name such as "
                         "'p4.2.a'"),
    (["solve", "p4.2", "-m", "greedy"], "such as 'p4.2.a'"),
    (["batch", "--instances", "chao-9", "-m", "greedy"],
     "suite 'chao' holds p1.2.a .. p7.4.t; no 'chao-9'"),
])
def test_cli_names_the_accepted_forms_for_an_unknown_name(argv, words, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    name = next(arg for arg in argv if arg.startswith(("p4", "chao")))
    assert err.count("\n") == 1 and err.startswith(f"etop: error: {name}: no such file, and ")
    assert words in err


def test_report_scale_of_a_chao_instance_is_its_set():
    assert scale_of("p4.2.a") == "chao-4" and scale_of("p7.4.t") == "chao-7"
    assert scale_of("small-03") == "small" and scale_of("p4.2") == "other"
    instance = chao.load("p4.2.a")
    runs = [Result.from_plan(instance, "greedy", None, FEASIBLE),
            Result.from_plan(etop.suite_instance("small-03"), "greedy", None, FEASIBLE)]
    report = build_report(runs)
    assert report.scales == ["small", "chao-4"]
    assert {row["scale"] for row in report.summary} == {"small", "chao-4"}
    bound = instance_bounds(runs)["p4.2.a"]
    assert (bound.value, bound.source) == (instance.reachable_reward, "reachable reward")
