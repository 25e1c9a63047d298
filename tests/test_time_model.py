"""Every copy of the time model agrees with the evaluator, the one reference.

Methods compute route times in their own compiled or vectorised code; each copy is checked
here against :func:`etop.evaluate.route_time` and :attr:`etop.Instance.max_route_time` on
random routes, with and without an end point. (The GA/PSO decoder has its own recomputation
test in test_heuristics.py.)
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import etop
from etop.evaluate import route_time
from etop.heuristics import aco, decode, greedy, ortools_routing
from etop.heuristics.search import SearchData, SearchState, kernels
from etop.models import flow_mip, pricing


def _instances():
    base = etop.generate("small", 4, num_targets=12, num_uavs=3)
    return [base, base.replace(end=(700.0, -300.0), name="with-end")]


def _random_routes(instance, rng, count=40):
    for _ in range(count):
        size = int(rng.integers(1, instance.n + 1))
        yield int(rng.integers(instance.num_uavs)), [int(t) for t in
                                                     rng.permutation(instance.n)[:size] + 1]


@pytest.fixture(params=_instances(), ids=lambda i: i.name)
def instance(request):
    return request.param


def test_the_build_limit_is_inside_the_evaluators_limit(instance):
    assert instance.tmax < instance.build_limit < instance.max_route_time
    assert instance.max_route_time - instance.build_limit == pytest.approx(
        instance.tolerance / 2)


def test_alns_kernels(instance):
    data = SearchData.from_instance(instance)
    rng = np.random.default_rng(1)
    for k, route in _random_routes(instance, rng):
        array = np.array(route, dtype=np.int64)
        got = kernels.route_time(data.dist, data.speeds[k], data.service, array, array.size,
                                 data.end)
        assert got == pytest.approx(route_time(instance, k, route), rel=1e-12)
        # insertion and removal times are differences of route times
        j, pos = route[-1], int(rng.integers(0, len(route)))
        rest = np.array(route[:-1], dtype=np.int64)
        added = kernels.insertion_time(data.dist, data.speeds[k], data.service, rest,
                                       rest.size, data.end, j, min(pos, rest.size))
        inserted = [*route[:-1]]
        inserted.insert(min(pos, rest.size), j)
        assert added == pytest.approx(route_time(instance, k, inserted)
                                      - route_time(instance, k, route[:-1]), abs=1e-9)
        saved = kernels.removal_time(data.dist, data.speeds[k], data.service, array,
                                     array.size, data.end, pos)
        assert saved == pytest.approx(route_time(instance, k, route)
                                      - route_time(instance, k, route[:pos] + route[pos + 1:]),
                                      abs=1e-9)


def test_alns_exchange_times_are_the_cheapest_route_times_after_the_trade(instance):
    """kernels.exchange_times (O(1) from its insertion cache) against every place tried with
    the evaluator, for routes of one target and more; the cache is used again after the
    exchange it priced is made (kernels.exchange must forget both routes)."""
    data = SearchData.from_instance(instance)
    rng = np.random.default_rng(7)
    for _ in range(20):
        order = [int(t) for t in rng.permutation(instance.n) + 1]
        cut = int(rng.integers(1, instance.n))
        a, b = (int(k) for k in rng.choice(instance.num_uavs, 2, replace=False))
        routes = [[] for _ in range(instance.num_uavs)]
        routes[a], routes[b] = order[:cut], order[cut:]
        state = SearchState.from_routes(data, routes)
        cache = kernels.insertion_cache(data.reward.size, instance.num_uavs)
        for _ in range(2):
            plan = state.plan().routes
            p, q = int(rng.integers(len(plan[a]))), int(rng.integers(len(plan[b])))
            new_a, new_b, place_a, place_b = kernels.exchange_times(
                data.dist, data.speeds, data.service, state.routes, state.lengths,
                state.times, data.end, cache, a, p, b, q)
            for k, mine, theirs, got, place in ((a, p, plan[b][q], new_a, place_a),
                                                (b, q, plan[a][p], new_b, place_b)):
                rest = list(plan[k][:mine] + plan[k][mine + 1:])
                times = [route_time(instance, k, rest[:at] + [theirs] + rest[at:])
                         for at in range(len(rest) + 1)]
                assert got == pytest.approx(min(times), abs=1e-9)
                assert times[place] == pytest.approx(min(times), abs=1e-9)
            kernels.exchange(state.routes, state.lengths, state.owner, cache, a, p, b, q,
                             place_a, place_b)
            state.refresh(data)
            assert state.times[a] == pytest.approx(new_a, abs=1e-9)
            assert state.times[b] == pytest.approx(new_b, abs=1e-9)


def test_exact_pricing_routes_fit_the_time_limit(instance):
    # The ng-route labelling sums leg and service times its own way; every elementary
    # route it prices must fit as the evaluator sums it.
    rng = np.random.default_rng(2)
    n = instance.n
    for k in range(instance.num_uavs):
        end_leg = (instance.leg_times(k)[: n + 1, n + 1] if instance.end is not None
                   else np.zeros(n + 1))
        pricer = pricing.ClassPricer(instance.leg_times(k)[: n + 1, : n + 1],
                                     instance.service_with_depot[: n + 1],
                                     np.concatenate([[False], instance.reachable[k]]),
                                     instance.build_limit, end_leg)
        values = np.concatenate([[0.0], rng.random(n) * 10])
        exact, _, routes = pricer.price(values, 0.0, eps=1e-6, max_labels=10**6,
                                        max_columns=50)
        assert exact and routes
        for route in routes:
            if len(set(route)) == len(route):
                assert route_time(instance, k, list(route)) <= instance.build_limit + 1e-9


def test_flow_mip_leg_coefficients(instance):
    rng = np.random.default_rng(3)
    groups = flow_mip._groups(instance, speed_classes=False)
    for k, route in _random_routes(instance, rng):
        leg = groups[k].leg  # leg[i, 0]: the way from i to the end (or nothing)
        path = [0, *route, 0]
        model_time = sum(leg[a, b] for a, b in zip(path, path[1:], strict=False)) + sum(
            instance.service[t - 1] for t in route)
        assert model_time == pytest.approx(route_time(instance, k, route), rel=1e-12)


def test_ortools_ticks_never_undercount(instance):
    ticks, capacity = ortools_routing.time_ticks(instance, 10**6)
    scale = 10**6 / instance.tmax
    assert capacity == math.floor(instance.tmax * scale)
    rng = np.random.default_rng(4)
    for k, route in _random_routes(instance, rng):
        path = [0, *route, instance.n + 1]
        counted = sum(int(ticks[instance.uav_class[k], a, b])
                      for a, b in zip(path, path[1:], strict=False))
        exact = route_time(instance, k, route) * scale
        assert exact - 1e-6 <= counted <= exact + len(path)
        if counted <= capacity:  # feasible for OR-Tools means feasible for the evaluator
            assert route_time(instance, k, route) <= instance.max_route_time


def test_aco_construction_keeps_the_prefix_that_fits(instance):
    """One ant led along a fixed order keeps exactly the longest prefix that fits."""
    rng = np.random.default_rng(5)
    tables = decode.Tables.of(instance)
    n = instance.n
    for _ in range(20):
        order = [int(t) for t in rng.permutation(n) + 1]
        weights = np.zeros((instance.num_uavs, n + 1, n + 1))
        for a, b in zip([0, *order], order, strict=False):
            weights[0, a, b] = 1.0
        draws = np.full((1, instance.num_uavs, n + 1), 0.5)
        paths = np.zeros((instance.num_uavs, n), dtype=np.int64)
        lengths = np.zeros(instance.num_uavs, dtype=np.int64)
        gains = np.zeros(instance.num_uavs)
        aco._construct(weights, tables.dist, tables.speeds, tables.service, tables.reward,
                       tables.end_dist, tables.limit, draws, paths, lengths, gains, 0, 1)
        kept = int(lengths[0])
        assert list(paths[0, :kept]) == order[:kept]
        assert route_time(instance, 0, order[:kept]) <= instance.build_limit
        if kept < n:
            assert route_time(instance, 0, order[:kept + 1]) > instance.build_limit


def test_exact_pricing_enumerates_only_and_all_feasible_routes():
    instance = etop.generate("small", 9, num_targets=7, num_uavs=2)
    instance = instance.replace(tmax=instance.tmax * 0.5)
    for with_end in (False, True):
        if with_end:
            instance = instance.replace(end=(200.0, 100.0))
        n, k = instance.n, 0
        end_leg = (instance.leg_times(k)[:, n + 1] if instance.end is not None
                   else np.zeros(n + 1))
        pricer = pricing.ClassPricer(instance.leg_times(k)[: n + 1, : n + 1],
                                     instance.service_with_depot[: n + 1],
                                     np.concatenate([[False], instance.reachable[k]]),
                                     instance.build_limit, end_leg[: n + 1])
        values = np.concatenate([[0.0], np.ones(n)])
        complete, routes, _ = pricer.enumerate(values, 0.0, 1.0, max_labels=10**6)
        assert complete
        found = {frozenset(route) for route in routes}
        for route in routes:
            assert route_time(instance, k, list(route)) <= instance.build_limit
        # every feasible set of up to 3 targets is found (some order of it fits)
        for size in (1, 2, 3):
            for subset in itertools.combinations(range(1, n + 1), size):
                fits = any(route_time(instance, k, list(p)) <= instance.build_limit
                           for p in itertools.permutations(subset))
                assert fits == (frozenset(subset) in found), subset


def test_greedy_stops_only_when_nothing_fits(instance):
    routes, complete = greedy.greedy_routes(instance)
    assert complete
    assert etop.evaluate(instance, routes).feasible
    served = {t for route in routes for t in route}
    for j in set(range(1, instance.n + 1)) - served:
        for k, route in enumerate(routes):
            for pos in range(len(route) + 1):
                trial = route[:pos] + [j] + route[pos:]
                assert route_time(instance, k, trial) > instance.build_limit
