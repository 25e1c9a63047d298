"""GA, ACO and PSO: feasibility and optimality bounds on random instances, reproducibility,
parameter validation, the shared decoder against a per-route recomputation, histories."""

import subprocess
import sys
import tempfile

import numpy as np
import pytest
from oracle import brute_force_optimum, tiny_instances, with_end_point

import etop
from etop import EtopError, evaluate
from etop.heuristics import decode
from etop.heuristics.aco import heuristic_matrix

#: Tiny budgets: the tests check behaviour, not quality.
BUDGETS = {
    "ga": {"pop_size": 10, "max_generations": 15},
    "aco": {"groups": 6, "iterations": 4},
    "pso": {"particles": 8, "iterations": 15},
}
METHODS = sorted(BUDGETS)


@pytest.mark.parametrize("method", METHODS)
def test_plans_are_feasible_and_never_beat_the_optimum(method):
    for index, instance in enumerate(tiny_instances(25, seed=11)):
        optimum, _ = brute_force_optimum(instance)
        result = etop.solve(instance, method, seed=index, **BUDGETS[method])
        evaluation = evaluate(instance, result.routes)
        assert evaluation.feasible, (instance, result.routes, evaluation.violations)
        assert result.status == "feasible"
        assert result.reward == evaluation.reward <= optimum + 1e-9
        # The method's own best (its history) is what the evaluator gives its plan.
        assert result.history[-1][1] == pytest.approx(result.reward)


#: Share of the brute-force optimum (summed over the tiny instances) that each method reaches
#: with the paper's parameters: GA and PSO find every optimum; the paper's ants stop at the
#: first target they pick that does not fit, so ACO misses a few.
OPTIMUM_SHARE = {"ga": 1.0, "aco": 0.9, "pso": 1.0}


@pytest.mark.parametrize("method", METHODS)
def test_the_papers_parameters_reach_the_optimum_on_tiny_instances(method):
    instances = tiny_instances(25, seed=11)
    optima = [brute_force_optimum(instance)[0] for instance in instances]
    results = [etop.solve(instance, method, seed=index)
               for index, instance in enumerate(instances)]
    rewards = [result.reward for result in results]
    assert sum(rewards) >= OPTIMUM_SHARE[method] * sum(optima) - 1e-9, (rewards, optima)
    if OPTIMUM_SHARE[method] == 1.0:
        assert rewards == pytest.approx(optima)
    for instance, result in zip(instances, results, strict=True):
        best = [reward for _, reward in result.history]
        assert best == sorted(best)
        assert best[-1] == pytest.approx(evaluate(instance, result.routes).reward)


@pytest.mark.parametrize("method", METHODS)
def test_plans_are_feasible_with_an_end_point_and_on_generated_instances(method):
    cases = [with_end_point(i) for i in tiny_instances(8, seed=5)]
    cases += [etop.generate("small", seed) for seed in range(3)]
    cases.append(etop.generate("small", 9, num_targets=0))
    cases.append(etop.generate("small", 8, num_uavs=1, num_targets=7))
    for index, instance in enumerate(cases):
        result = etop.solve(instance, method, seed=index, **BUDGETS[method])
        evaluation = evaluate(instance, result.routes)
        assert evaluation.feasible, (instance, result.routes)
        assert result.status == "feasible"
        if instance.n:
            assert result.history[-1][1] == pytest.approx(evaluation.reward) == result.reward


@pytest.mark.parametrize("method", METHODS)
def test_same_seed_same_plan(method):
    instance = etop.generate("small", 4)
    first, second = (etop.solve(instance, method, seed=7, **BUDGETS[method]) for _ in range(2))
    assert first.routes == second.routes
    assert [b for _, b in first.history] == [b for _, b in second.history]
    assert first.seed == 7


def test_different_seeds_give_different_plans():
    instance = etop.generate("small", 4)
    for method in METHODS:
        plans = {str(etop.solve(instance, method, seed=s, **BUDGETS[method]).routes)
                 for s in range(4)}
        assert len(plans) > 1, method


@pytest.mark.parametrize("method", METHODS)
def test_history_is_one_entry_per_iteration_and_non_decreasing(method):
    instance = etop.generate("small", 2)
    result = etop.solve(instance, method, seed=3, **BUDGETS[method])
    history = np.array(result.history)
    expected = {"ga": 15, "aco": 4, "pso": 15}[method]
    assert history.shape == (expected, 2)
    assert np.all(np.diff(history[:, 0]) >= 0)
    assert np.all(np.diff(history[:, 1]) >= 0)
    assert history[-1, 1] == evaluate(instance, result.routes).reward == result.reward > 0


def test_ga_stops_after_the_stall_limit():
    instance = etop.generate("small", 1, num_targets=6)
    result = etop.solve(instance, "ga", seed=0, stall_generations=5)
    best = [b for _, b in result.history]
    last_improvement = max(i for i in range(len(best)) if i == 0 or best[i] > best[i - 1])
    assert len(best) == last_improvement + 1 + 5


@pytest.mark.parametrize(("method", "endless"), [
    ("ga", {"stall_generations": 10**9}), ("aco", {"iterations": 10**6, "groups": 2}),
    ("pso", {"iterations": 10**6}),
])
def test_time_limit_stops_early(method, endless):
    instance = etop.generate("small", 1)
    result = etop.solve(instance, method, seed=0, time_limit=0.05, **endless)
    assert result.status == "time_limit"
    assert 0 < len(result.history) < 10**6
    assert evaluate(instance, result.routes).feasible


@pytest.mark.parametrize(("method", "params", "words"), [
    ("ga", {"population": 10}, "no parameter 'population'"),
    ("ga", {"pop_size": 1}, "below the minimum"),
    ("ga", {"mutation_rate": 1.5}, "above the maximum"),
    ("ga", {"pop_size": 2.5}, "expected int"),
    ("aco", {"groups": 0}, "below the minimum"),
    ("aco", {"ants": 3}, "no parameter 'ants'"),
    ("pso", {"r1": -0.1}, "below the minimum"),
    ("pso", {"iterations": "many"}, "not a valid int"),
])
def test_bad_parameters_raise(method, params, words):
    with pytest.raises(EtopError, match=words):
        etop.solve(etop.generate("small", 0), method, **params)


def test_parameters_parse_from_text():
    solver = etop.get_solver("ga")
    assert solver.validate({"pop_size": "30"})["pop_size"] == 30
    assert etop.get_solver("pso").validate({})["particles"] is None


def per_route_decode(instance, order, cuts):
    """Independent recomputation: split, then fly each route in plain Python, stopping at the
    first target whose time (with the end leg, if any) would exceed tmax."""
    bounds = [0, *sorted(cuts), len(order)]
    plan = []
    for k in range(instance.num_uavs):
        route = []
        for target in order[bounds[k]:bounds[k + 1]]:
            trial = [*route, target]
            if etop.route_time(instance, k, trial) > instance.tmax + instance.tolerance:
                break
            route = trial
        plan.append(route)
    return plan


def lehmer(digits, n):
    rest = list(range(1, n + 1))
    return [rest.pop(d) for d in [*digits, *[0] * (n - len(digits))]]


def test_decoder_matches_a_per_route_recomputation():
    rng = np.random.default_rng(3)
    cases = tiny_instances(30, seed=2) + [etop.generate("small", 1), etop.generate("large", 1)]
    cases += [with_end_point(i) for i in tiny_instances(10, seed=4)]
    for instance in cases:
        n, K = instance.n, instance.num_uavs
        tables = decode.Tables.of(instance)
        population = 20
        digits = np.stack([rng.integers(0, n - np.arange(n - 1)) for _ in range(population)]) \
            if n > 1 else np.zeros((population, 0), dtype=np.int64)
        cuts = rng.integers(0, n + 1, size=(population, K - 1))
        orders = decode.orderings(digits, n)
        rewards, kept = decode.score(tables, orders, cuts)
        assert np.array_equal(decode.rewards(tables, digits, cuts), rewards)
        for p in range(population):
            assert orders[p].tolist() == lehmer(digits[p].tolist(), n)
            expected = per_route_decode(instance, orders[p].tolist(), cuts[p].tolist())
            plan = decode.routes(orders[p], cuts[p], kept[p])
            assert plan == expected
            assert rewards[p] == pytest.approx(evaluate(instance, plan).reward)


def test_aco_heuristic_is_the_papers_formula_and_stays_finite():
    instance = etop.generate("small", 0)
    h = heuristic_matrix(instance)
    k, i, j = 2, 4, 7
    expected = (instance.speeds[k] * instance.reward[j - 1]
                / (instance.dist[i, j] * instance.service[j - 1]))
    assert h[instance.uav_class[k], i, j] == pytest.approx(expected)
    assert np.all(h[:, :, 0] == 0)
    # Co-located targets on the depot with no service time: d = t = 0 everywhere.
    degenerate = instance.replace(service=np.zeros(instance.n), x=np.zeros(instance.n),
                                  y=np.zeros(instance.n))
    h = heuristic_matrix(degenerate)
    assert np.isfinite(h).all() and np.all(h[:, :, 1:] > 0)
    result = etop.solve(degenerate, "aco", seed=1, **BUDGETS["aco"])
    assert result.reward == degenerate.total_reward


def test_ga_mutation_hits_each_gene_with_the_given_rate():
    from etop.heuristics.ga import _breed, _draws_needed

    rng = np.random.default_rng(0)
    pop_size, length, rate = 1000, 50, 0.05
    parents = np.zeros((pop_size, length), dtype=np.int64)
    highs = np.full(length, 10**9)  # a redrawn gene is then almost surely non-zero
    uniforms = rng.random(_draws_needed(pop_size, length))
    trial, fitness, changed, cursor = _breed(uniforms, 0, parents, np.ones(pop_size), pop_size,
                                             False, highs, 0, 0.0, rate)
    assert trial.shape == (pop_size, length) and np.all(fitness == 1)
    mutated = trial != 0
    assert abs(mutated.mean() - rate) < 0.004  # about 4 standard deviations
    assert abs(mutated[:, 0].mean() - rate) < 0.03 and abs(mutated[:, -1].mean() - rate) < 0.03
    assert np.array_equal(changed, mutated.any(axis=1))
    assert cursor == pop_size // 2 + 1 + 2 * mutated.sum()  # pair draws, first gap, 2 a hit


#: Run in a process of its own: on an out-of-bounds read a kernel may crash the interpreter.
KERNEL_ABUSE = """
import numpy as np
import etop
from etop.heuristics import decode
from etop.heuristics.ga import _breed, _draws_needed
from etop.heuristics.pso import _encode, _move, solve_pso

nan, inf = np.nan, np.inf
instance = etop.generate("small", 0, num_targets=7, num_uavs=3)
n, K = instance.n, instance.num_uavs
tables = decode.Tables.of(instance)

x = np.array([[nan, inf, -inf, -1.0, 2.0, 0.5, 1e300, nan, -inf]])
codes, cuts = _encode(x, n)
assert np.all((0 <= codes) & (codes <= n - 1 - np.arange(n))), codes
assert np.all((0 <= cuts) & (cuts <= n)), cuts

v = np.array([[nan, inf, -inf, 1e308, -1e308, 0.0, 1.0, nan, 5.0]])
_move(x, v, x.copy(), np.full((1, x.shape[1]), nan), inf, nan, 1e308)
assert np.all((0.0 <= x) & (x <= 0.999)), x

wild = np.array([[10**15, -10**15, 3, -1, 99, 0, 7], [-5, 10**12, -10**12, 2, 0, 0, 0]])
wild_cuts = np.array([[-10**15, 10**15], [n + 1, -1]])
tame = np.minimum(np.maximum(wild, 0), n - 1 - np.arange(n))
tame_cuts = np.clip(wild_cuts, 0, n)
assert np.array_equal(decode.orderings(wild, n), decode.orderings(tame, n))
assert np.array_equal(decode.rewards(tables, wild, wild_cuts),
                      decode.rewards(tables, tame, tame_cuts))
orders = decode.orderings(tame, n)
wild_score, tame_score = decode.score(tables, orders, wild_cuts), decode.score(tables, orders,
                                                                               tame_cuts)
assert all(np.array_equal(a, b) for a, b in zip(wild_score, tame_score))
for p in range(2):
    assert (decode.routes(orders[p], wild_cuts[p], tame_score[1][p])
            == decode.routes(orders[p], tame_cuts[p], tame_score[1][p]))

# GA roulette: fitness that is no positive number (a row the deadline cut off scores -inf)
# weighs nothing, and every pick is a row of the population.
parents = np.repeat(np.arange(6)[:, None], 4, axis=1)
uniforms = np.random.default_rng(0).random(_draws_needed(6, 4))
for fit in ([nan] * 6, [-inf, 2.0, nan, inf, -1.0, 1.0]):
    trial, _, _, _ = _breed(uniforms, 0, parents, np.array(fit), 6, True, np.full(4, 5), 1,
                            0.0, 0.0)
    chosen = trial[:6, 0]
    assert np.all(trial[:6] == chosen[:, None]), trial
    assert set(chosen.tolist()) <= set([i for i, f in enumerate(fit) if 0 < f < inf] or [0]), trial

# The solver function itself, called without the registry's checks.
for bad in ({"w_start": nan}, {"c1": inf}, {"c2": nan, "w_end": inf}, {"w_start": 1e300}):
    result = solve_pso(instance, seed=0, iterations=30, **bad)
    assert etop.evaluate(instance, result.routes).feasible, (bad, result.routes)
print("kernels held")
"""


def test_kernels_never_index_out_of_bounds_whatever_numbers_reach_them():
    """NaN, infinite or out-of-range numbers reaching the compiled PSO, GA and decoding
    kernels are clamped into range (flooring a NaN position to an index would read outside
    the ordering and crash the process)."""
    result = subprocess.run([sys.executable, "-c", KERNEL_ABUSE], capture_output=True,
                            text=True, cwd=tempfile.gettempdir(), timeout=300)
    assert result.returncode == 0 and "kernels held" in result.stdout, (
        result.returncode, result.stderr[-2000:])
