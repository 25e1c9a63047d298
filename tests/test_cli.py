"""The command line as a user runs it: real processes, exit codes, one-line errors."""

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

import etop

ETOP = [sys.executable, "-c", "import sys; from etop.cli import main; sys.exit(main())"]


def run(*args):
    # Run away from the checkout: its etop/ folder on sys.path would shadow the installed
    # package, which also holds etop.models and etop.heuristics.
    return subprocess.run([*ETOP, *map(str, args)], capture_output=True, text=True,
                          cwd=tempfile.gettempdir(), timeout=120)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli")
    instance = etop.generate("small", 3)
    etop.save_instance(instance, folder / "inst.json")
    good = json.loads((folder / "inst.json").read_text())
    plan = etop.solve(instance, "greedy").plan
    etop.save_plan(plan, folder / "plan.json", instance.name)

    def write(name, content):
        path = folder / name
        path.write_text(content if isinstance(content, str) else json.dumps(content))
        return path

    def instance_with(**changes):
        data = json.loads(json.dumps(good))
        data.update(changes)
        return data

    def plan_with(routes):
        return {"format": "etop-plan/1", "instance": instance.name, "routes": routes}

    no_reward = instance_with()
    del no_reward["targets"][4]["reward"]
    nan_text = json.dumps(instance_with()).replace('"x": ' + str(good["targets"][0]["x"]),
                                                   '"x": NaN', 1)
    routes = plan.as_lists()
    return folder, {
        "truncated JSON": (write("trunc.json", (folder / "inst.json").read_text()[:200]), None),
        "wrong format tag": (write("tag.json", instance_with(format="etop-instance/9")), None),
        "negative speed": (write("speed.json", instance_with(speeds=[10, -15, 30, 10, 10])),
                           None),
        "NaN coordinate": (write("nan.json", nan_text), None),
        "missing target field": (write("noreward.json", no_reward), None),
        "empty file": (write("empty.json", ""), None),
        "duplicate target in a plan": (None, write("dup.json", plan_with(
            [routes[0] + routes[0][:1], *routes[1:]]))),
        "target id 0 in a plan": (None, write("zero.json", plan_with([[0], [], [], [], []]))),
        "target id n+1 in a plan": (None, write("n1.json", plan_with([[31], [], [], [], []]))),
        "too many routes": (None, write("many.json", plan_with([[], [], [], [], [], []]))),
        "non-integer id": (None, write("float.json", plan_with([[1.5], [], [], [], []]))),
        "plan is a list": (None, write("list.json", [[1, 2]])),
        "missing file": (folder / "nope.json", None),
    }


BAD_INPUTS = ["truncated JSON", "wrong format tag", "negative speed", "NaN coordinate",
              "missing target field", "empty file", "duplicate target in a plan",
              "target id 0 in a plan", "target id n+1 in a plan", "too many routes",
              "non-integer id", "plan is a list", "missing file"]


@pytest.mark.parametrize("case", BAD_INPUTS)
def test_malformed_input_gives_one_line_and_exit_2(files, case):
    folder, table = files
    instance_file, plan_file = table[case]
    instance_file = instance_file or folder / "inst.json"
    plan_file = plan_file or folder / "plan.json"
    result = run("evaluate", instance_file, plan_file)
    assert result.returncode == 2, (case, result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("etop: error: "), result.stderr
    assert "Traceback" not in result.stderr
    named = Path(instance_file if table[case][0] else plan_file).name
    assert named in lines[0], lines[0]


def test_a_plan_made_for_another_instance_is_flagged(files):
    folder, _ = files
    result = run("evaluate", "small-03", folder / "plan.json")
    assert result.returncode in (0, 1)
    assert "was made for instance 'small-seed3', not 'small-03'" in result.stderr


def test_plot_refuses_a_plan_that_does_not_fit_the_instance(files):
    folder, table = files
    result = run("plot", folder / "inst.json", table["target id n+1 in a plan"][1],
                 "-o", folder / "bad.png")
    assert result.returncode == 2 and "unknown target 31" in result.stderr
    assert not (folder / "bad.png").exists()


def test_evaluate_exit_codes_and_json(files):
    folder, _ = files
    result = run("evaluate", folder / "inst.json", folder / "plan.json", "--json")
    assert result.returncode == 0
    data = json.loads(result.stdout)
    assert set(data) == {"reward", "feasible", "route_times", "violations"}
    assert data["feasible"] is True and len(data["route_times"]) == 5
    instance = etop.load_instance(folder / "inst.json")
    slow = min(range(5), key=lambda k: instance.speeds[k])
    routes = [[] for _ in range(5)]
    routes[slow] = list(range(1, instance.n + 1))
    etop.save_plan(routes, folder / "over.json")
    result = run("evaluate", folder / "inst.json", folder / "over.json", "--json")
    assert result.returncode == 1
    data = json.loads(result.stdout)
    assert data["feasible"] is False and "over tmax" in data["violations"][0]


def test_evaluate_takes_the_output_of_solve_json_and_explains_a_bare_list(files):
    folder, _ = files
    solved = run("solve", folder / "inst.json", "-m", "greedy", "--json")
    assert solved.returncode == 0
    (folder / "solved.json").write_text(solved.stdout)
    result = run("evaluate", folder / "inst.json", folder / "solved.json", "--json")
    assert result.returncode == 0
    assert json.loads(result.stdout)["reward"] == json.loads(solved.stdout)["reward"]
    (folder / "bare.json").write_text(json.dumps(json.loads(solved.stdout)["routes"]))
    result = run("evaluate", folder / "inst.json", folder / "bare.json")
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
    assert '"format": "etop-plan/1"' in result.stderr and "not a bare list" in result.stderr


def test_generate_solve_evaluate_plot(tmp_path):
    assert run("generate", "--scale", "small", "--seed", "3", "-o", tmp_path / "i.json"
               ).returncode == 0
    assert etop.load_instance(tmp_path / "i.json") == etop.generate("small", 3)
    solved = run("solve", tmp_path / "i.json", "--method", "greedy", "-o", tmp_path / "p.json",
                 "--json")
    assert solved.returncode == 0, solved.stderr
    record = json.loads(solved.stdout)
    assert {"instance", "method", "params", "seed", "routes", "reward", "bound", "status",
            "seconds", "history", "message"} <= set(record)
    check = run("evaluate", tmp_path / "i.json", tmp_path / "p.json", "--json")
    assert json.loads(check.stdout)["reward"] == record["reward"]
    plotted = run("plot", tmp_path / "i.json", tmp_path / "p.json", "-o", tmp_path / "f.png")
    assert plotted.returncode == 0
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    suite = run("suite", "small", "-o", tmp_path / "suite")
    assert suite.returncode == 0 and len(list((tmp_path / "suite").glob("small-*.json"))) == 10
    shown = run("show", "small-04")
    assert shown.returncode == 0 and "reachable" in shown.stdout


def test_a_seed_for_a_deterministic_method_gets_a_note():
    noted = run("solve", "small-00", "--method", "greedy", "--seed", "3")
    assert noted.returncode == 0
    assert noted.stderr == "etop: note: method 'greedy' is deterministic: --seed changes nothing\n"
    assert run("solve", "small-00", "--method", "greedy").stderr == ""


@pytest.mark.parametrize("args, words", [
    (["solve", "small-00", "--method", "no-such"], "unknown method 'no-such'"),
    (["solve", "small-00", "--method", "greedy", "--param", "beam=3"], "no parameter 'beam'"),
    (["solve", "small-00", "--method", "greedy", "--param", "oops"], "key=value"),
    (["solve", "small-00", "--method", "greedy", "--time-limit", "-1"], "time limit"),
    (["solve", "small-99", "--method", "greedy"], "no 'small-99'"),
    (["generate", "--scale", "huge"], "unknown scale"),
    (["generate", "--seed", "x"], "invalid int value"),
    (["frobnicate"], "invalid choice"),
    (["solve", "small-00", "--method", "greedy", "--seed", "-1"], "seed must be an integer"),
    (["solve", "small-00", "--method", "greedy", "--time-limit", "inf"], "finite"),
    (["solve", "small-00", "--method", "greedy", "-o", tempfile.gettempdir()], "a directory"),
    (["generate", "-o", tempfile.gettempdir()], "a directory"),
    (["plot", "small-00", "-o", "fig.txt"], "written as an image"),
    (["batch", "--suite", "small", "--methods", "greedy", "--seeds=-1,2"], "seed must be"),
    (["benchmark", "--limit-instances", "0"], "--limit-instances is 0"),
    # an empty path would be the current folder: read all of it, or write into it
    (["solve", "", "--method", "greedy"], "argument instance: empty"),
    (["report", ""], "argument results: empty"),
    (["batch", "--suite", "small", "--methods", "greedy", "--out", ""], "--out/-o: empty"),
    (["batch", "--suite", " , ", "--methods", "greedy"], "--suite ' , ' names no suite"),
    (["show", "small-03.json"], "small-03.json: no such file"),
])
def test_bad_options_give_one_line_and_exit_2(args, words):
    result = run(*args)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], result.stderr


def test_help_on_every_command():
    for command in ["generate", "suite", "show", "evaluate", "solve", "bound", "plot",
                    "solvers"]:
        result = run(command, "--help")
        assert result.returncode == 0 and "usage: etop" in result.stdout, command


def test_solve_json_is_clean_json_for_every_solver_family():
    """No solver library may print a banner into --json output (HiGHS does by default)."""
    for method in ("exact", "mip", "ortools"):
        result = run("solve", "small-03", "--method", method, "--time-limit", "2", "--json")
        assert result.returncode == 0, result.stderr
        record = json.loads(result.stdout)
        assert record["method"] == method
        assert etop.evaluate(etop.suite_instance("small-03"), record["routes"]).feasible


def test_the_checkout_resolves_models_and_heuristics_like_the_installed_package():
    """Python started in the repository root imports the checkout's etop/ first."""
    root = Path(__file__).resolve().parents[1]
    result = subprocess.run(
        [sys.executable, "-c", "import etop.models.route_exact, etop.heuristics.greedy, etop; "
         "print(etop.solve(etop.generate('small', 1), 'greedy').status)"],
        capture_output=True, text=True, cwd=root, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "feasible"
