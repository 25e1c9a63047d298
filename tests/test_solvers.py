"""The registry: one call for every method, typed parameters, plug-ins, and the oracle itself."""

import itertools
import math

import numpy as np
import pytest
from oracle import brute_force_optimum, random_tiny_instance

import etop
from etop import EtopError, Param, Result, Solver
from etop.result import FEASIBLE


def test_builtin_solvers_are_listed_from_entry_points():
    names = etop.solvers()
    assert {"greedy", "ga", "aco", "pso", "ortools", "mip", "exact"} <= set(names)


def test_parameters_are_typed_and_validated():
    seen = {}

    def fake(instance, *, seed=None, time_limit=None, size, rate, mode):
        seen.update(size=size, rate=rate, mode=mode)
        return Result.from_plan(instance, "fake", None, FEASIBLE)

    solver = Solver("fake", fake, {"size": Param(int, 5, low=1),
                                   "rate": Param(float, 0.5, low=0, high=1),
                                   "mode": Param(str, "a", choices=("a", "b"))})
    instance = etop.generate("small", 0)
    solver(instance, size="7", rate="1", mode="b")
    assert seen == {"size": 7, "rate": 1.0, "mode": "b"}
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
