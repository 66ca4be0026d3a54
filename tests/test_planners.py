"""The planner core: open-path order, (P4), Algorithm 1 and the two sweep baselines."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from mavplan import geometry
from mavplan.errors import InputError
from mavplan.planning import plan
from mavplan.planning.greedy import (
    algorithm1,
    greedy_sequence,
    plan_from_sequence,
    plan_greedy,
    step_for_budget,
    trajectory_plan,
)
from mavplan.planning.moves import route_or_opt, route_two_opt
from mavplan.planning.order import (
    cheapest_insertion,
    improve,
    open_path_order,
    pairwise_distances,
    route_length,
)
from mavplan.planning.sweep import Band, full_half_height, sweep_path, tallest_band
from mavplan.planning.touring import project_into_disks, solve_p4
from mavplan.scenario import Scenario, Sensor, random_scenario

START, END = np.array([-2000.0, -2000.0]), np.array([2000.0, 2000.0])


def small(seed: int, n: int = 12, t: float = 300.0, r: float = 200.0) -> Scenario:
    return random_scenario(n, 4000, seed, flight_time_s=t, radius_m=r)


# --------------------------------------------------------------------------- order


def test_open_path_order_is_a_permutation_near_the_brute_force_optimum():
    rng = np.random.default_rng(3)
    gaps = []
    for _ in range(60):
        pts = rng.uniform(-1.0, 1.0, (int(rng.integers(2, 7)), 2))
        k = len(pts)
        dist = pairwise_distances(np.vstack([START / 2000, pts, END / 2000]))
        order = open_path_order(START / 2000, END / 2000, pts)
        assert sorted(order.tolist()) == list(range(k))
        length = route_length(dist, [0, *(order + 1), k + 1])
        best = min(
            route_length(dist, [0, *(np.array(p) + 1), k + 1])
            for p in itertools.permutations(range(k))
        )
        gaps.append(length / best - 1)
    assert max(gaps) < 0.1
    assert np.mean(np.array(gaps) < 1e-9) > 0.9  # optimal on most small instances


def test_local_search_moves_fix_a_crossing_and_a_misplaced_node():
    # nodes on a line 0..5; route with a reversed pair and a node far from its place
    nodes = np.array([[0.0, 0], [1, 0], [2, 0], [3, 0], [4, 0], [5, 0]])
    dist = pairwise_distances(nodes)
    crossed = np.array([0, 3, 2, 1, 4, 5])
    assert route_two_opt(dist, crossed) and crossed.tolist() == [0, 1, 2, 3, 4, 5]
    misplaced = np.array([0, 2, 3, 4, 1, 5])
    moved = misplaced.copy()
    assert route_or_opt(dist, moved, 3)
    assert route_length(dist, moved) < route_length(dist, misplaced)
    assert improve(dist, misplaced).tolist() == [0, 1, 2, 3, 4, 5]
    straight = np.arange(6)
    assert not route_two_opt(dist, straight) and not route_or_opt(dist, straight, 3)
    assert straight.tolist() == list(range(6))


def test_cheapest_insertion_keeps_the_endpoints_fixed():
    rng = np.random.default_rng(0)
    nodes = rng.uniform(0, 1, (9, 2))
    dist = pairwise_distances(nodes)
    route = improve(dist, cheapest_insertion(dist, [0, 8], np.arange(1, 8)))
    assert route[0] == 0 and route[-1] == 8 and sorted(route.tolist()) == list(range(9))
    assert open_path_order(START, END, np.zeros((0, 2))).tolist() == []


# --------------------------------------------------------------------------- (P4)


def test_p4_single_disk_matches_the_closed_form():
    # disk centred 600 m above the midpoint of a 2 km segment: the optimum touches the disk's
    # lowest point, giving 2·sqrt(1000² + (600 − r)²)
    q, length = solve_p4([-1000, 0], [1000, 0], [[0, 600]], [200])
    assert length == pytest.approx(2 * math.hypot(1000, 400), rel=1e-7)
    np.testing.assert_allclose(q, [[0, 400]], atol=1e-3)


def test_p4_disk_crossed_by_the_line_costs_nothing_and_k0_is_the_straight_line():
    q, length = solve_p4([-1000, 0], [1000, 0], [[100, 50]], [200])
    # the length is second order in the waypoint's offset from the line: 1e-8 relative allows cm
    assert geometry.segment_distances([-1000, 0], [1000, 0], q)[0][0] <= 0.1
    assert length == pytest.approx(2000, rel=1e-8)
    q0, l0 = solve_p4([-1000, 0], [1000, 0], np.zeros((0, 2)), [])
    assert q0.shape == (0, 2) and l0 == 2000


def test_p4_waypoints_inside_their_disks_and_solvers_agree():
    rng = np.random.default_rng(5)
    c = rng.uniform(-2000, 2000, (15, 2))
    c = c[open_path_order(START, END, c)]
    r = rng.uniform(50, 300, 15)
    q, length = solve_p4(START, END, c, r, solver="cvxpy")
    assert np.all(np.linalg.norm(q - c, axis=1) <= r + 1e-9)
    assert length == pytest.approx(geometry.path_length(np.vstack([START, q, END])))
    qf, lf = solve_p4(START, END, c, r, solver="fast")
    assert np.all(np.linalg.norm(qf - c, axis=1) <= r + 1e-9)
    assert lf == pytest.approx(length, rel=1e-6)


def test_p4_unknown_solver_and_projection():
    with pytest.raises(InputError, match="unknown"):
        solve_p4(START, END, [[0, 0]], [1], solver="gurobi")
    q = project_into_disks([[3.0, 4.0], [0.1, 0.0]], [[0, 0], [0, 0]], [1.0, 1.0])
    np.testing.assert_allclose(q, [[0.6, 0.8], [0.1, 0.0]])


# --------------------------------------------------------------------------- Algorithm 1


def hand_made(t: float) -> Scenario:
    """Start (0, 0), end (1000, 0): sensor 'a' on the line, 'b' above it, 'c' below it."""
    from mavplan.scenario import UAV

    sensors = (
        Sensor("a", 500, 30, 100),
        Sensor("b", 500, 500, 100),
        Sensor("c", 500, -300, 100),
    )
    uav = UAV((0.0, 0.0), (1000.0, 0.0), 10.0, t)
    return Scenario("hand", uav, sensors, (-100.0, -600.0, 1100.0, 600.0))


def test_greedy_hand_made_order_of_insertion():
    steps = greedy_sequence(hand_made(1000))
    # a is free, then c (nearer the line), then b
    assert [s.added for s in steps] == [0, 2, 1]
    assert steps[0].trajectory.length_m == pytest.approx(1000, rel=1e-8)
    lengths = [s.trajectory.length_m for s in steps]
    assert lengths == sorted(lengths)
    # a budget between the 2nd and 3rd lengths stops after two insertions
    mid = (lengths[1] + lengths[2]) / 2
    p = plan_greedy(hand_made(mid / 10))
    assert set(p.visited) == {"a", "c"} and p.length_m <= mid
    assert plan_greedy(hand_made(1000)).k == 3


def test_greedy_sequence_agrees_with_budgeted_runs():
    for seed in (1, 2):
        sc = small(seed)
        steps = greedy_sequence(sc)
        for t in (sc.uav.t_min_s * 1.01, 150.0, 220.0, 300.0):
            s_t = sc.with_overrides(flight_time_s=t)
            direct, read = plan_greedy(s_t), plan_from_sequence(s_t, steps)
            assert direct.visited == read.visited
            np.testing.assert_allclose(direct.waypoints_m, read.waypoints_m)


def test_greedy_k_non_decreasing_in_t_and_large_t_visits_all():
    for seed in (3, 4, 5):
        sc = small(seed, n=20)
        steps = greedy_sequence(sc)
        ks = [trajectory_plan(sc, s.trajectory, 0.0).k for s in steps]
        assert ks == sorted(ks)
        budgets = np.linspace(sc.uav.t_min_s, 600, 40) * sc.uav.v_max_m_s
        counts = [step_for_budget(steps, b) for b in budgets]
        assert counts == sorted(counts)
        assert len(steps) == sc.n  # run to completion inserts every sensor
    assert plan_greedy(small(6, t=2000)).k == 12


def test_algorithm1_without_sensors_is_the_straight_line():
    traj = algorithm1(START, END, np.zeros((0, 2)), np.zeros(0), math.inf)
    assert traj.order.size == 0 and traj.length_m == pytest.approx(math.dist(START, END))


# --------------------------------------------------------------------------- sweeps


@pytest.mark.parametrize("method", ["strip", "zigzag"])
def test_sweep_length_grows_with_height_and_full_height_visits_all(method):
    for seed in range(6):
        sc = random_scenario(40, 4000, seed)
        band = Band.of(sc)
        top = full_half_height(band)
        lengths = [
            geometry.path_length(sweep_path(band, method, h)) for h in np.linspace(0, top, 50)
        ]
        assert np.all(np.diff(lengths) > 0)
        assert lengths[0] == pytest.approx(math.dist(START, END), rel=1e-12)
        big = plan(sc.with_overrides(flight_time_s=3000), method)
        assert big.k == 40 and big.stats["band_height_m"] == pytest.approx(2 * top)


@pytest.mark.parametrize("method", ["strip", "zigzag"])
def test_sweep_k_non_decreasing_in_t_on_many_seeds(method):
    for seed in range(10):
        sc = random_scenario(40, 4000, 100 + seed, radius_m=150 + 10 * seed)
        band = Band.of(sc)
        ks, prev = [], 0.0
        for t in np.linspace(sc.uav.t_min_s, 2000, 25):
            p = plan(sc.with_overrides(flight_time_s=float(t)), method)  # refereed
            assert p.length_m <= t * 50 * (1 + 1e-9)
            half = tallest_band(band, method, t * 50, lower_m=prev)
            assert half >= prev
            prev = half
            ks.append(p.k)
        assert ks == sorted(ks)


def test_sweeps_beat_each_other_in_the_papers_order_at_equal_length():
    # at equal band height the zig-zag is longer than the strip, so within the same budget the
    # strip sweeps a taller band
    sc = random_scenario(40, 4000, 7)
    band = Band.of(sc)
    assert tallest_band(band, "strip", 20000) > tallest_band(band, "zigzag", 20000)


# --------------------------------------------------------------------------- all methods


@pytest.mark.parametrize("method", ["greedy", "strip", "zigzag"])
def test_t_min_gives_the_straight_line(method):
    sc = random_scenario(12, 4000, 11)
    sc = sc.with_overrides(flight_time_s=sc.uav.t_min_s)
    p = plan(sc, method)
    seg = geometry.segment_distances(START, END, p.waypoints_m)[0]
    assert seg.max() <= 1e-6
    assert p.length_m == pytest.approx(math.dist(START, END), rel=1e-9)
    straight = geometry.disks_entered(np.vstack([START, END]), sc.centers, sc.radii)
    assert sorted(p.visited) == sorted(sc.ids[i] for i in straight)


@pytest.mark.parametrize("method", ["greedy", "strip", "zigzag"])
def test_no_sensors_gives_k0_straight_line(method):
    sc = random_scenario(0, 4000, 0)
    p = plan(sc, method)
    assert p.k == 0 and p.length_m == pytest.approx(math.dist(START, END))
    assert math.isinf(p.mse)


def test_methods_pass_the_referee_on_random_seeds_with_mixed_radii():
    rng = np.random.default_rng(9)
    for seed in range(4):
        sc = random_scenario(10, 4000, 200 + seed, flight_time_s=250)
        sensors = tuple(Sensor(s.id, s.x_m, s.y_m, float(rng.uniform(80, 400))) for s in sc.sensors)
        sc = Scenario(sc.name, sc.uav, sensors, sc.area_m)
        ks = {m: plan(sc, m).k for m in ("greedy", "strip", "zigzag")}  # each is refereed
        assert all(0 <= k <= 10 for k in ks.values())


def test_unknown_method_is_input_error():
    with pytest.raises(InputError, match="unknown method 'tsp'"):
        plan(small(0), "tsp")
