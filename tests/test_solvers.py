"""The registry: one call for every method, typed parameters, plug-ins, and the oracle itself."""

import dataclasses
import inspect
import itertools
import math
import subprocess
import sys
import tempfile

import numpy as np
import pytest
from oracle import brute_force_optimum, random_tiny_instance

import etop
from etop import EtopError, Param, Result, Solver
from etop.cli import main
from etop.result import FEASIBLE
from etop.solvers import solve_in_child


def test_builtin_solvers_are_listed_from_entry_points():
    names = etop.solvers()
    assert {"greedy", "ga", "aco", "pso", "ortools", "mip", "exact"} <= set(names)


def test_parameters_are_typed_and_validated():
    seen = {}

    def fake(instance, *, seed=None, time_limit=None, size=5, rate=0.5, mode="a"):
        seen.update(size=size, rate=rate, mode=mode)
        return Result.from_plan(instance, "fake", None, FEASIBLE)

    solver = Solver("fake", fake, {"size": Param(int, low=1),
                                   "rate": Param(float, low=0, high=1),
                                   "mode": Param(str, choices=("a", "b"))})
    instance = etop.generate("small", 0)
    solver(instance, size="7", rate="1", mode="b")
    assert seen == {"size": 7, "rate": 1.0, "mode": "b"}
    solver(instance)
    assert seen == {"size": 5, "rate": 0.5, "mode": "a"}
    for bad, words in [({"size": 0}, "below the minimum"), ({"rate": 2.0}, "above"),
                       ({"mode": "c"}, "not one of"), ({"size": "x"}, "not a valid int"),
                       ({"size": True}, "expected int"), ({"other": 1}, "no parameter")]:
        with pytest.raises(EtopError, match=words):
            solver(instance, **bad)


def test_a_plugin_function_is_registered_and_rescored():
    def cheater(instance, *, seed=None, time_limit=None, claim: float = 1e9):
        result = Result.from_plan(instance, "cheater", [[1]] + [[]] * (instance.num_uavs - 1),
                                  FEASIBLE)
        result.reward = claim  # a method's own score never reaches the result
        return result

    etop.register("cheater", cheater)
    instance = etop.generate("small", 1)
    result = etop.solve(instance, "cheater", seed=4, claim=5.0)
    assert result.reward == instance.reward[0]
    assert result.params == {"claim": 5.0} and result.seed == 4 and result.method == "cheater"


def test_a_method_solved_in_a_child_process_comes_back_rescored(children):
    """The child finds methods among the entry points; one registered only in this process
    is refused before a child starts."""
    instance = etop.generate("small", 1)
    child = solve_in_child(instance, "greedy", time_limit=30.0, seed=3)
    here = etop.solve(instance, "greedy", seed=3)
    there = child.answer()
    assert (there.method, there.routes, there.reward, there.seed) == (
        "greedy", here.routes, here.reward, 3)
    etop.register("only-here", lambda instance, *, seed=None, time_limit=None: None)
    with pytest.raises(EtopError, match="'only-here' is not an entry point"):
        solve_in_child(instance, "only-here", time_limit=30.0)
    assert len(children) == 1


def test_an_infeasible_plan_from_a_method_becomes_an_error_record():
    def overlong(instance, *, seed=None, time_limit=None):
        routes = [list(range(1, instance.n + 1))] + [[]] * (instance.num_uavs - 1)
        return Result(instance.name, "overlong", routes, 0.0, FEASIBLE)

    result = etop.register("overlong", overlong)(etop.generate("small", 1))
    assert result.status == "error" and "over tmax" in result.message


class OriginalStyleGreedy:
    """Nearest-reachable-first, written the way the original benchmark's algorithms were."""

    def __init__(self, vehicle_num, vehicles_speed, target_num, targets, time_lim):
        self.vehicle_num, self.speeds = vehicle_num, vehicles_speed
        self.targets, self.time_lim = targets, time_lim

    def run(self):
        free = set(range(1, len(self.targets)))
        assignment = []
        for speed in self.speeds:
            route, here, clock = [0], 0, 0.0
            while True:
                options = []
                for j in free:
                    leg = math.dist(self.targets[here][:2], self.targets[j][:2]) / speed
                    if clock + leg + self.targets[j][3] <= self.time_lim:
                        options.append((leg, j))
                if not options:
                    break
                leg, j = min(options)
                clock += leg + self.targets[j][3]
                route.append(j)
                free.discard(j)
                here = j
            assignment.append(route)
        return assignment, 0.01


def test_original_style_class_is_adapted():
    solver = etop.register("nearest", OriginalStyleGreedy)
    instance = etop.generate("small", 6)
    result = solver(instance, seed=1)
    assert result.status == "feasible" and result.seconds == 0.01
    assert result.reward == etop.evaluate(instance, result.routes).reward > 0
    assert all(0 not in route for route in result.routes)


def test_greedy_is_feasible_and_below_the_optimum():
    rng = np.random.default_rng(11)
    for i in range(40):
        instance = random_tiny_instance(rng, f"tiny-{i}")
        if rng.random() < 0.3:
            instance = instance.replace(end=(float(rng.integers(-30, 30)), 0.0))
        result = etop.solve(instance, "greedy")
        assert result.status == "feasible"
        assert etop.evaluate(instance, result.routes).feasible
        assert result.reward <= brute_force_optimum(instance)[0] + 1e-9
    for scale in ("small", "medium", "large"):
        instance = etop.generate(scale, 1)
        assert etop.evaluate(instance, etop.solve(instance, "greedy").routes).feasible


def test_oracle_agrees_with_permutation_brute_force():
    """The oracle's subset DP against plain enumeration of ordered routes (n <= 5)."""
    rng = np.random.default_rng(5)
    for _ in range(25):
        instance = random_tiny_instance(rng)
        if instance.n > 5 or instance.num_uavs > 2:
            continue
        best = 0.0
        targets = range(1, instance.n + 1)
        for owners in itertools.product(range(instance.num_uavs + 1), repeat=instance.n):
            groups = [[t for t, o in zip(targets, owners, strict=True) if o == k]
                      for k in range(instance.num_uavs)]
            orders = [list(itertools.permutations(g)) for g in groups]
            for routes in itertools.product(*orders):
                evaluation = etop.evaluate(instance, routes)
                if evaluation.feasible:
                    best = max(best, evaluation.reward)
        value, plan = brute_force_optimum(instance)
        assert value == pytest.approx(best)
        assert etop.evaluate(instance, plan).feasible
        assert etop.evaluate(instance, plan).reward == pytest.approx(value)


def test_warm_up_runs_once_per_process_before_the_first_run():
    events = []

    def run(instance, *, seed=None, time_limit=None):
        events.append("run")
        return Result.from_plan(instance, "warm", None, FEASIBLE)

    solver = Solver("warm", run, warm_up=lambda: events.append("warm-up"))
    instance = etop.generate("small", 0, num_targets=3)
    solver(instance)
    solver(instance)
    assert events == ["warm-up", "run", "run"]
    for name in ("exact", "ga", "aco", "pso"):
        assert etop.get_solver(name).warm_up is not None, name


BUILTIN = ("greedy", "ga", "aco", "pso", "ortools", "mip", "exact")


@pytest.mark.parametrize("name", BUILTIN)
def test_parameter_defaults_are_the_solver_functions_own(name):
    """One source of defaults: the function's signature; a Param spec carries none."""
    solver = etop.get_solver(name)
    signature = inspect.signature(solver.function).parameters
    expected = {key: p.default for key, p in signature.items()
                if p.default is not inspect.Parameter.empty and key not in ("seed", "time_limit")}
    assert dict(solver.defaults) == expected
    assert set(solver.params) == set(expected)
    assert solver.validate({}) == expected
    assert "default" not in {f.name for f in dataclasses.fields(Param)}


def test_a_spec_must_name_a_parameter_and_accept_its_default():
    def run(instance, *, seed=None, time_limit=None, rate: float = 0.5):
        return Result.from_plan(instance, "spec", None, FEASIBLE)

    with pytest.raises(EtopError, match="'size' is not a keyword parameter"):
        Solver("spec", run, {"size": Param(int, low=1)})
    with pytest.raises(EtopError, match="rate: 0.5 is above the maximum 0.25"):
        Solver("spec", run, {"rate": Param(float, high=0.25)})
    with pytest.raises(EtopError, match="'seed' is not a parameter"):
        Solver("spec", run, {"seed": Param(int)})
    # A parameter without a spec is typed by its default, as for a plain function.
    assert Solver("spec", run).params["rate"].type is float


NAN, INF = math.nan, math.inf


@pytest.mark.parametrize(("spec", "value", "words"), [
    (Param(float), NAN, "not a finite number"),
    (Param(float), INF, "not a finite number"),
    (Param(float), -INF, "not a finite number"),
    (Param(float), "nan", "not a finite number"),
    (Param(float), "-inf", "not a finite number"),
    (Param(float), "1e400", "not a finite number"),
    (Param(float), 10**400, "not a finite number"),
    (Param(float, low=0.0), np.float64(NAN), "not a finite number"),
    (Param(float, allow_inf=True), NAN, "not a finite number"),
    (Param(float, high=1.0), 1.5, "above the maximum 1"),
    (Param(int, low=1), 0, "below the minimum 1"),
    (Param(int), 2.0, "expected int"),
    (Param(int), True, "expected int"),
    (Param(float), False, "expected float"),
    (Param(bool), 1, "expected bool"),
    (Param(int), None, "expected int"),
    (Param(int), "none", "not a valid int"),
    (Param(object), "x", "API only"),
])
def test_param_parse_refuses(spec, value, words):
    with pytest.raises(EtopError, match=words):
        spec.parse("p", value)


@pytest.mark.parametrize(("spec", "value", "expected"), [
    (Param(float, allow_inf=True), "inf", INF),
    (Param(float), np.float32(0.5), 0.5),
    (Param(float), 3, 3.0),
    (Param(int), np.int64(4), 4),
    (Param(bool), "off", False),
    (Param(bool), np.bool_(True), True),
    (Param(str, choices=("a", "b")), "b", "b"),
])
def test_param_parse_accepts(spec, value, expected):
    parsed = spec.parse("p", value)
    assert parsed == expected and type(parsed) is type(expected)


def test_none_is_accepted_only_where_the_default_is_none():
    pso = etop.get_solver("pso")
    assert pso.validate({"particles": "none", "iterations": None})["particles"] is None
    with pytest.raises(EtopError, match="w_start: expected float"):
        pso.validate({"w_start": None})


def test_a_plain_function_gets_the_same_checks():
    def plugin(instance, *, seed=None, time_limit=None, rate: float = 0.5, rounds: int = 3):
        return Result.from_plan(instance, "plugin", None, FEASIBLE)

    solver = etop.register("finite-plugin", plugin)
    instance = etop.generate("small", 0, num_targets=3)
    for bad, words in [({"rate": NAN}, "rate: nan is not a finite"),
                       ({"rate": "inf"}, "rate: inf is not a finite"),
                       ({"rounds": 1.5}, "rounds: expected int")]:
        with pytest.raises(EtopError, match=words):
            solver(instance, **bad)
    assert solver(instance, rate="0.25").params == {"rate": 0.25, "rounds": 3}


@pytest.mark.parametrize("limit", ["5", NAN, INF, 0, -1.0, True, [5]])
def test_a_bad_time_limit_is_an_etop_error(limit):
    with pytest.raises(EtopError, match="time limit must be > 0 seconds and finite"):
        etop.solve(etop.generate("small", 0, num_targets=3), "ga", time_limit=limit)


def test_a_method_out_of_memory_is_an_etop_error():
    def hungry(instance, *, seed=None, time_limit=None):
        raise MemoryError("Unable to allocate 8.00 TiB for an array")

    solver = etop.register("hungry", hungry)
    with pytest.raises(EtopError, match="solver 'hungry' ran out of memory on 'small-00' "
                                        r"\(Unable to allocate 8.00 TiB"):
        solver(etop.suite("small")[0])


def test_seed_and_time_limit_are_no_solver_parameters():
    for name in ("seed", "time_limit"):
        with pytest.raises(EtopError, match=f"{name} is not a solver parameter"):
            etop.get_solver("ga").validate({name: 3})


#: Bad ``--param`` values through the real command line: one line, exit 2, the solver never
#: runs. (The PSO cases that crashed the process are in the subprocess test below.)
HOSTILE_PARAMS = [
    ("ga", "mutation_rate=nan", "mutation_rate: nan is not a finite number"),
    ("ga", "crossover_rate=nan", "crossover_rate: nan is not a finite number"),
    ("ga", "crossover_rate=inf", "crossover_rate: inf is not a finite number"),
    ("ga", "pop_size=none", "pop_size: 'none' is not a valid int"),
    ("ga", "seed=3", "seed is not a solver parameter; use --seed"),
    ("ga", "time_limit=3", "time_limit is not a solver parameter; use --time-limit"),
    ("aco", "alpha=nan", "alpha: nan is not a finite number"),
    ("aco", "eta=nan", "eta: nan is not a finite number"),
    ("aco", "base_evaporation=nan", "base_evaporation: nan is not a finite number"),
    ("aco", "beta=inf", "beta: inf is not a finite number"),
    ("aco", "beta=1e3", "beta: 1000.0 is above the maximum 10"),
    ("aco", "alpha=50", "alpha: 50.0 is above the maximum 10"),
    ("exact", "max_nodes=0", "max_nodes: 0 is below the minimum 1"),
    ("exact", "cuts=maybe", "cuts: 'maybe' is not"),
    ("exact", "warm_start=[[1]]", "warm_start: takes a Python value (API only)"),
    ("mip", "mip_gap=nan", "mip_gap: nan is not a finite number"),
    ("pso", "init_velocity=nan", "init_velocity: nan is not a finite number"),
    ("pso", "init_velocity=2", "init_velocity: 2.0 is above the maximum 1"),
    ("pso", "c2=1e6", "c2: 1000000.0 is above the maximum 10"),
    ("pso", "w_end=1.5", "w_end: 1.5 is above the maximum 1"),
    ("ga", "pop_size=1000000000000", "solver 'ga' ran out of memory on 'small-00'"),
]


@pytest.mark.parametrize(("method", "param", "words"), HOSTILE_PARAMS)
def test_bad_params_on_the_command_line_are_one_line_errors(method, param, words, capsys):
    status = main(["solve", "small-00", "--method", method, "--param", param,
                   "--time-limit", "1"])
    out, err = capsys.readouterr()
    assert (status, out) == (2, "")
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("etop: error: ") and words in lines[0], err


def _etop(*args: str) -> subprocess.CompletedProcess:
    """The command line in a process of its own: a crash shows as its exit status."""
    return subprocess.run([sys.executable, "-c", "import sys; from etop.cli import main; "
                           "sys.exit(main())", *args], capture_output=True, text=True,
                          cwd=tempfile.gettempdir(), timeout=120)


@pytest.mark.parametrize("param", ["w_start=nan", "c1=inf", "w_end=-inf", "c2=nan"])
def test_pso_non_finite_coefficients_are_refused_not_a_crash(param):
    result = _etop("solve", "small-00", "--method", "pso", "--param", param)
    assert result.returncode == 2, (result.returncode, result.stderr)
    assert result.stderr.splitlines() == [
        f"etop: error: parameter {param.partition('=')[0]}: "
        f"{float(param.partition('=')[2])} is not a finite number"]


def test_a_batch_refuses_a_non_finite_parameter_before_any_run(tmp_path):
    result = _etop("batch", "--suite", "small", "--methods", "pso", "--param",
                   "pso.w_start=nan", "--out", str(tmp_path), "--quiet")
    assert result.returncode == 2, (result.returncode, result.stderr)
    assert result.stderr.splitlines() == ["etop: error: parameter w_start: nan is not a "
                                          "finite number"]
    assert not (tmp_path / "results.jsonl").exists()


def test_solvers_listing_shows_every_parameter_with_its_default_and_range(capsys):
    assert main(["solvers"]) == 0
    listing = capsys.readouterr().out
    flat = " ".join(listing.split())  # long lines wrap
    for name in BUILTIN:
        solver = etop.get_solver(name)
        for key, spec in solver.params.items():
            optional = solver.defaults[key] is None
            assert f"{key}=" in listing, (name, key)
            assert " ".join(spec.describe(optional=optional).split()) in flat, (name, key)
    assert "w_start=0.9 " in listing and "float in [0, 1]" in listing
    assert "particles=none " in listing and "int >= 1, or none" in listing
    assert max(map(len, listing.splitlines())) <= 100


def test_a_method_whose_optional_module_is_missing_says_what_to_install(capsys):
    from etop.cli_batch import _available

    def needs_extra(instance, *, seed=None, time_limit=None):
        raise AssertionError("must not run")

    solver = etop.Solver("needs-extra", needs_extra, requires=("no_such_module_for_etop",),
                         install="pip install no-such-module")
    etop.register("needs-extra", solver)
    assert solver.missing() == ["no_such_module_for_etop"]
    with pytest.raises(EtopError, match="'needs-extra' needs no_such_module_for_etop: pip "
                                        "install no-such-module"):
        etop.solve(etop.generate("small", 0, num_targets=3), "needs-extra")
    assert _available(["greedy", "needs-extra"]) == ["greedy"]
    assert "needs-extra left out" in capsys.readouterr().err


def test_ctrl_c_inside_a_compiled_kernel_stops_the_caller():
    # numba's object mode (the labelling reads the clock through it) turns the
    # KeyboardInterrupt raised by the SIGINT handler into a SystemError; the registry
    # raises the KeyboardInterrupt again, so that a batch stops instead of recording a
    # failed run and going on.
    import _thread
    import threading
    import time

    import numba

    from etop.models.labelling import now

    @numba.njit
    def spin(deadline):
        count = 0
        while now() < deadline:
            count += 1
        return count

    def spinning(instance, *, seed=None, time_limit=None):
        spin(time.perf_counter() + 30.0)
        return Result.from_plan(instance, "spinning", None, FEASIBLE)

    spin(time.perf_counter())  # compiled before the clock starts
    etop.register("spinning", spinning)
    timer = threading.Timer(0.2, _thread.interrupt_main)
    started = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        etop.solve(etop.generate("small", 0), "spinning")
    assert time.perf_counter() - started < 10.0
