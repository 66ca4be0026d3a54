"""--method search: never worse than greedy, deterministic for a seed, refereed, weighted."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mavplan import geometry
from mavplan.cli import main
from mavplan.errors import InputError
from mavplan.planning import load_plan, moves, plan
from mavplan.planning.problem import SQUEEZE_OVER, Problem, Tour
from mavplan.planning.search import local_search, plan_search, search
from mavplan.scenario import UAV, Scenario, Sensor, random_scenario, save
from mavplan.scenario import load as load_scenario

BIG_S = 1e6  # a time limit that never stops the loop: iteration counts decide
PAPER = Path(__file__).resolve().parent.parent / "missions" / "paper-n40.yaml"


def test_best_point_is_the_optimum_of_the_disk():
    rng = np.random.default_rng(5)
    th = np.linspace(0, 2 * np.pi, 100001)
    circle = np.stack((np.cos(th), np.sin(th)), axis=1)
    for _ in range(300):
        a, b, c = rng.uniform(-10, 10, (3, 2))
        r = float(rng.uniform(0, 4))
        px, py, cost = moves.best_point(*a, *b, *c, r)
        assert math.hypot(px - c[0], py - c[1]) <= r * (1 + 1e-12) + 1e-15
        assert cost == pytest.approx(math.dist(a, (px, py)) + math.dist((px, py), b), abs=1e-12)
        pts = c + r * circle
        brute = float((np.linalg.norm(pts - a, axis=1) + np.linalg.norm(pts - b, axis=1)).min())
        if geometry.segment_distances(a, b, [c])[0][0] <= r:
            brute = min(brute, math.dist(a, b))
        assert brute - 1e-6 <= cost <= brute + 1e-9  # the sampled minimum is a hair high


def _random_tour(rng: np.random.Generator, n: int) -> tuple[Problem, Tour]:
    c = rng.uniform(0, 100, (n, 2))
    prob = Problem((0, 0), (100, 100), c, rng.uniform(1, 8, n), np.ones(n), np.inf)
    order = rng.permutation(n)
    return prob, Tour(prob, np.vstack(((0, 0), c[order], (100, 100))), np.r_[-1, order, -1])


def test_moves_shorten_and_keep_every_waypoint_in_its_disk():
    rng = np.random.default_rng(2)
    for _ in range(20):
        prob, tour = _random_tour(rng, int(rng.integers(3, 30)))
        before = tour.length
        tour.shorten()
        assert tour.length <= before
        assert sorted(tour.order.tolist()) == list(range(prob.n))
        gap = np.linalg.norm(tour.path[1:-1] - prob.centers[tour.order], axis=1)
        assert (gap <= prob.radii[tour.order] * (1 + 1e-9)).all()
        assert tour.length == pytest.approx(geometry.path_length(tour.path))


def test_drop_redundant_keeps_every_disk_entered():
    rng = np.random.default_rng(4)
    for _ in range(20):
        prob, tour = _random_tour(rng, int(rng.integers(3, 40)))
        path, seq = moves.drop_redundant(
            tour.path, tour.seq, prob.centers, prob.radii, np.arange(prob.n)
        )
        assert geometry.path_length(path) <= tour.length + 1e-9
        assert len(geometry.disks_entered(path, prob.centers, prob.radii)) == prob.n
        assert seq[0] == seq[-1] == -1


def test_fill_respects_the_budget_and_counts_only_entered_disks():
    rng = np.random.default_rng(6)
    for _ in range(10):
        n = 30
        c = rng.uniform(0, 100, (n, 2))
        budget = float(rng.uniform(150, 300))
        prob = Problem((0, 0), (100, 100), c, np.full(n, 3.0), rng.uniform(1, 5, n), budget)
        tour = Tour(prob, np.array([[0.0, 0.0], [100.0, 100.0]]), np.array([-1, -1]))
        local_search(tour)
        assert tour.length <= budget
        entered = set(geometry.disks_entered(tour.path, c, prob.radii).tolist())
        assert set(tour.order.tolist()) <= entered
        assert len(set(tour.order.tolist())) == len(tour.order)


@pytest.mark.parametrize("seed", range(6))
def test_search_is_never_worse_than_greedy(seed):
    for t in (130.0, 200.0):
        sc = random_scenario(18, 4000, seed, flight_time_s=t)
        greedy = plan(sc, "greedy", solver="fast")
        found = plan_search(sc, iterations=15, time_limit_s=BIG_S, seed=seed)
        assert found.method == "search"
        assert found.weight >= greedy.weight
        assert found.length_m <= sc.uav.budget_m * (1 + 1e-6)


def test_search_beats_greedy_somewhere():
    gains = []
    for seed in (1, 3, 4):  # layouts of the paper's setup (40 sensors, r = 200 m) at T = 200 s
        sc = random_scenario(40, 4000, seed, flight_time_s=200.0, radius_m=200.0)
        greedy = plan(sc, "greedy", solver="fast")
        gains.append(plan_search(sc, iterations=100, time_limit_s=BIG_S).k - greedy.k)
    assert min(gains) >= 0
    assert max(gains) > 0


def test_squeeze_inserts_a_disk_that_fits_only_after_reoptimisation():
    # two disks either side of the line start-end; the upper one's waypoint sits 2 m inside
    # it. With that waypoint fixed the lower disk costs 1.7 m too much; re-optimised, both fit.
    c = np.array([[50.0, 5.0], [50.0, -4.0]])
    r = np.array([4.0, 4.0])
    prob = Problem((0, 0), (100, 0), c, r, np.ones(2), 100.42)  # optimum of both: 100.373 m
    tour = Tour(prob, np.array([[0.0, 0.0], [50.0, 3.0], [100.0, 0.0]]), np.array([-1, 0, -1]))
    assert not tour.fill()
    assert tour.squeeze()
    assert sorted(tour.order.tolist()) == [0, 1] and tour.length <= prob.budget
    assert sorted(geometry.disks_entered(tour.path, c, r).tolist()) == [0, 1]


def test_squeezed_swap_exchanges_for_a_heavier_disk_that_fits_only_after_reoptimisation():
    # the path visits a light disk (2) below the line and disk 0 above it, whose waypoint sits
    # 1 m inside. Disk 1 below disk 0 is heavier than disk 2 but, with disk 0's waypoint fixed,
    # costs too much in place of it; neither an insertion nor a squeeze fits all three.
    c = np.array([[50.0, 5.0], [50.0, -4.0], [25.0, -5.0]])
    r = np.array([4.0, 4.0, 4.0])
    prob = Problem((0, 0), (100, 0), c, r, np.array([2.0, 1.5, 1.0]), 100.40)
    path = np.array([[0.0, 0.0], [25.0, -1.0], [50.0, 2.0], [100.0, 0.0]])
    tour = Tour(prob, path, np.array([-1, 2, 0, -1]))
    assert not (tour.fill() or tour.swap() or tour.squeeze())
    assert tour.swap(SQUEEZE_OVER)
    assert sorted(tour.order.tolist()) == [0, 1] and tour.length <= prob.budget
    assert sorted(geometry.disks_entered(tour.path, c, r).tolist()) == [0, 1]


def test_warm_start_plans_seed_the_search():
    sc = random_scenario(30, 4000, 5, flight_time_s=180.0, radius_m=200.0)
    short = plan_search(sc.with_overrides(flight_time_s=150.0), iterations=30, time_limit_s=BIG_S)
    warm = plan_search(sc, iterations=1, time_limit_s=BIG_S, warm_start=[short])
    assert warm.weight >= short.weight
    # a warm plan that does not fit the budget is left out, not an error
    long = plan_search(sc.with_overrides(flight_time_s=400.0), iterations=1, time_limit_s=BIG_S)
    with_long = plan_search(sc, iterations=1, time_limit_s=BIG_S, warm_start=[long])
    alone = plan_search(sc, iterations=1, time_limit_s=BIG_S)
    assert with_long.visited == alone.visited
    np.testing.assert_array_equal(with_long.waypoints_m, alone.waypoints_m)


def test_noise_var_in_a_scenario_file_gives_the_weight_of_its_precision():
    from mavplan.estimation import quantization_noise_var
    from mavplan.scenario import from_dict

    doc = {
        "uav": {"start_m": [0, 0], "end_m": [1000, 0], "v_max_m_s": 10, "flight_time_s": 125},
        "estimation": {"noise_var": 0.5, "signal_range": 2.0, "bits": 4},
        "sensors": [
            {"id": "a", "x_m": 500, "y_m": 300, "radius_m": 50, "noise_var": 0.01},
            {"id": "b", "x_m": 200, "y_m": -280, "radius_m": 50},
            {"id": "c", "x_m": 800, "y_m": -280, "radius_m": 50, "noise_var": 0.2, "weight": 3},
        ],
    }
    sc = from_dict(doc)
    delta2 = quantization_noise_var(2.0, 4)
    # its precision relative to a sensor of the scenario's σ² = 0.5
    assert sc.sensors[0].weight == pytest.approx((0.5 + delta2) / (0.01 + delta2))
    assert sc.sensors[1].weight == 1.0 and sc.sensors[2].weight == 3.0  # an explicit weight wins
    p = plan_search(sc, iterations=5, time_limit_s=BIG_S)
    assert p.weight == pytest.approx(sum(s.weight for s in sc.sensors if s.id in p.visited))


def test_search_is_deterministic_for_a_seed_and_an_iteration_count():
    sc = random_scenario(25, 4000, 3, flight_time_s=180.0)
    a = plan_search(sc, seed=7, iterations=40, time_limit_s=BIG_S)
    b = plan_search(sc, seed=7, iterations=40, time_limit_s=BIG_S)
    assert a.stats["iterations"] == 40
    np.testing.assert_array_equal(a.waypoints_m, b.waypoints_m)
    assert a.visited == b.visited


@pytest.mark.parametrize("objective", ["max-weight", "min-time"])
def test_a_time_limited_run_is_reproduced_by_its_iteration_count(objective):
    sc = random_scenario(25, 4000, 8, flight_time_s=180.0)
    a = plan(sc, "search", objective=objective, seed=1, time_limit_s=1.5)
    n = a.stats["iterations"]
    b = plan(sc, "search", objective=objective, seed=1, iterations=n, time_limit_s=BIG_S)
    np.testing.assert_array_equal(a.waypoints_m, b.waypoints_m)
    assert [h[2] for h in a.stats["history"]] == [h[2] for h in b.stats["history"]]


def test_search_plans_pass_the_referee_and_reload(tmp_path):
    for seed in range(3):
        sc = random_scenario(20, 4000, seed, flight_time_s=160.0, radius_m=150.0)
        p = plan_search(sc, iterations=10, time_limit_s=BIG_S)
        labels = [None if s is None else sc.ids.index(s) for s in p.waypoint_sensors]
        claimed = [sc.ids.index(s) for s in p.visited]
        geometry.check_plan(
            p.waypoints_m, labels, claimed, sc.centers, sc.radii, sc.uav.budget_m, sc.start, sc.end
        )
        again = load_plan(p.save(tmp_path / f"plan{seed}.json"))
        assert again.visited == p.visited


def _weighted_scenario() -> Scenario:
    """Three cheap light sensors below the line start–end and one heavy sensor above it; the
    budget fits either side, not both. Weights come from per-sensor noise variances."""
    light = [Sensor(str(i), x, -280.0, 50.0, noise_var=1.0) for i, x in enumerate((200, 500, 800))]
    heavy = Sensor("heavy", 500.0, 300.0, 50.0, noise_var=0.01)
    from mavplan.estimation import sensor_weight

    sensors = tuple(
        Sensor(s.id, s.x_m, s.y_m, s.radius_m, sensor_weight(s.noise_var, 1.0, 10), s.noise_var)
        for s in (*light, heavy)
    )
    uav = UAV((0.0, 0.0), (1000.0, 0.0), 10.0, 125.0)
    sc = Scenario("weighted", uav, sensors, (-100.0, -400.0, 1100.0, 400.0))
    sc.validate()
    return sc


def test_the_weighted_objective_is_honoured():
    sc = _weighted_scenario()
    greedy = plan(sc, "greedy", solver="fast")
    found = plan_search(sc, iterations=30, time_limit_s=BIG_S)
    # greedy counts sensors (the paper's K) and takes the three light ones
    assert greedy.k == 3 and "heavy" not in greedy.visited
    assert "heavy" in found.visited
    assert found.weight > greedy.weight
    assert found.mse < greedy.mse
    assert found.weight == pytest.approx(sum(s.weight for s in sc.sensors if s.id in found.visited))


def test_problem_level_search_keeps_the_best_seed():
    sc = random_scenario(15, 4000, 2, flight_time_s=250.0)
    prob = Problem(sc.start, sc.end, sc.centers, sc.radii, sc.weights, sc.uav.budget_m)
    order = np.arange(0)
    tour, stats = search(prob, [order], iterations=5, time_limit_s=BIG_S)
    assert stats["iterations"] == 5
    assert tour.length <= prob.budget
    assert tour.value >= 1


def test_bad_search_options_are_input_errors():
    sc = random_scenario(5, 4000, 1, flight_time_s=200.0)
    for kwargs in (
        {"time_limit_s": 0},
        {"time_limit_s": -1.0},
        {"time_limit_s": float("nan")},
        {"iterations": 0},
        {"iterations": 2.5},
        {"seed": -1},
        {"objective": "fastest"},
    ):
        with pytest.raises(InputError):
            plan(sc, "search", **kwargs)


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("sc") / "s.yaml"
    save(random_scenario(12, 4000, 4, flight_time_s=200.0), path)
    return path


@pytest.mark.parametrize(
    "extra",
    [
        ["--time-limit", "0"],
        ["--time-limit", "-3"],
        ["--time-limit", "nan"],
        ["--time-limit", "soon"],
        ["--iterations", "0"],
        ["--objective", "fastest"],
        ["--objective", "min-time", "--method", "greedy"],
    ],
)
def test_cli_rejects_bad_search_options(scenario_file, tmp_path, extra, capsys):
    args = ["plan", str(scenario_file), "--method", "search", "-o", str(tmp_path / "o"), *extra]
    if "--method" in extra:
        args = ["plan", str(scenario_file), "-o", str(tmp_path / "o"), *extra]
    with pytest.raises(SystemExit) as exc:
        raise SystemExit(main(args))
    assert exc.value.code == 2
    assert not (tmp_path / "o" / "plan.json").exists()
    err = capsys.readouterr().err
    assert "error" in err and "Traceback" not in err


def test_cli_search_end_to_end(scenario_file, tmp_path, capsys):
    out = tmp_path / "o"
    args = ["plan", str(scenario_file), "--method", "search", "--iterations", "5"]
    assert main([*args, "--margin-m", "0", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "weight" in text and "search     5 iterations" in text
    p = load_plan(out / "plan.json")
    assert p.method == "search" and p.stats["iterations"] == 5


def test_visit_all_enters_every_disk_and_its_T_is_the_flight_time():
    sc = random_scenario(15, 4000, 6, flight_time_s=150.0, radius_m=150.0)  # T is replaced
    a = plan(sc, "search", objective="min-time", iterations=20, time_limit_s=BIG_S)
    b = plan(sc, "search", objective="min-time", iterations=20, time_limit_s=BIG_S)
    assert a.k == sc.n
    assert a.scenario.uav.flight_time_s == pytest.approx(a.duration_s)
    np.testing.assert_array_equal(a.waypoints_m, b.waypoints_m)


@pytest.mark.parametrize(("margin_m", "iterations"), [(0.0, 300), (10.0, 300)])
def test_visit_all_is_no_longer_than_the_all_collecting_path_of_search(margin_m, iterations):
    """The paper's 40 disks: ``--method search`` (maximising K) collects all 40 with paths the
    close-enough TSP search alone never reaches (15195 m at 300 iterations against its 15221 m
    at margin 0, 15280 m against 15409 m at 10 m); min-time walks the same walk beside it."""
    sc = load_scenario(PAPER)
    options = dict(iterations=iterations, time_limit_s=BIG_S, margin_m=margin_m)
    every = plan(sc, "search", **options)
    assert every.k == sc.n
    shortest = plan(sc, "search", objective="min-time", **options)
    assert shortest.k == sc.n and shortest.stats["walk_from_greedy"]
    assert shortest.length_m <= every.length_m * (1 + 1e-9)


def test_visit_all_is_no_longer_than_its_ruin_and_recreate_alone():
    from mavplan.planning.cetsp import RuinAndRecreate, solve

    rng = np.random.default_rng(7)
    c, r = rng.uniform(0, 100, (15, 2)), rng.uniform(2, 8, 15)
    alone = RuinAndRecreate(Problem((0, 0), (0, 0), c, r, np.ones(15), np.inf), 3)
    for _ in range(60):
        alone.step()
    tour, stats = solve((0, 0), (0, 0), c, r, seed=3, iterations=60, time_limit_s=BIG_S)
    assert stats["iterations"] == 60 and stats["runs"] == alone.runs
    assert tour.length <= alone.best.length * (1 + 1e-12)
    assert len(geometry.disks_entered(tour.path, c, r)) == 15


def test_visit_all_with_a_T_too_short_for_greedy_walks_without_a_budget():
    sc = random_scenario(12, 3000, 2, flight_time_s=100.0, radius_m=100.0)
    assert plan(sc, "greedy").k < sc.n
    p = plan(sc, "search", objective="min-time", iterations=10, time_limit_s=BIG_S)
    assert p.k == sc.n and not p.stats["walk_from_greedy"]


def test_closed_tour_of_disks_on_a_ray_reaches_the_far_disk_and_back():
    from mavplan.planning.cetsp import solve

    # start = end at the origin, disks of radius 1 centred at x = 10, 20, 30: the shortest
    # closed tour goes to x = 29 and back
    c = np.array([[10.0, 0.0], [20.0, 0.0], [30.0, 0.0]])
    tour, _ = solve((0, 0), (0, 0), c, np.ones(3), iterations=20, time_limit_s=BIG_S)
    assert tour.length == pytest.approx(58.0, abs=1e-6)
    assert len(geometry.disks_entered(tour.path, c, np.ones(3))) == 3


def test_visit_all_restarts_keep_the_best_of_every_run():
    from mavplan.planning.cetsp import MIN_RUN, solve

    rng = np.random.default_rng(4)
    c, r = rng.uniform(0, 100, (12, 2)), rng.uniform(2, 10, 12)
    first, s1 = solve((0, 0), (0, 0), c, r, iterations=MIN_RUN // 2, time_limit_s=BIG_S)
    more, s2 = solve((0, 0), (0, 0), c, r, iterations=4 * MIN_RUN, time_limit_s=BIG_S)
    assert s1["runs"] == 1 and s2["runs"] >= 2
    # the longer run repeats the shorter one's iterations first, so it can only be as short
    assert more.length <= first.length
    assert len(geometry.disks_entered(more.path, c, r)) == 12


def test_a_search_bounded_by_iterations_has_no_time_limit_unless_given():
    """--iterations N alone is the only bound (same seed and N give the same plan, however
    loaded the machine); with --time-limit too, whichever comes first."""
    from mavplan.planning.problem import check_options

    sc = random_scenario(12, 2000.0, 3, flight_time_s=120.0)
    assert plan(sc, "search", iterations=3).stats["time_limit_s"] is None
    assert plan(sc, "search", iterations=3, time_limit_s=2.0).stats["time_limit_s"] == 2.0
    with pytest.raises(InputError, match="--time-limit must be a number of seconds > 0"):
        check_options(math.inf, None, 0)
