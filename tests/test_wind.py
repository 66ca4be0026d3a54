"""Wind: the leg-time gauge, the scenario's wind and airspeed keys, (P4) in wind and the plans
timed in it (issue 18 items 1 and 2)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from ground import mavplan_process

from mavplan import airspeeds, geometry, mission, planning
from mavplan.errors import InfeasibleError, InputError
from mavplan.planning.touring import solve_p4
from mavplan.planning.windp4 import solve_wind_p4
from mavplan.scenario import from_dict, random_scenario
from mavplan.wind import CALM, LegTimer, Wind


def _legs(n: int = 200, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).normal(0.0, 500.0, (n, 2))


def test_from_deg_is_where_the_wind_blows_from():
    assert Wind(10, 0).velocity_m_s == pytest.approx([0.0, -10.0])  # from the north: southwards
    assert Wind(10, 90).velocity_m_s == pytest.approx([-10.0, 0.0])  # from the east: westwards
    for d in (0.0, 45.0, 200.0, 359.0):
        w = Wind.from_velocity(*Wind(7.5, d).velocity_m_s)
        assert (w.speed_m_s, w.from_deg) == pytest.approx((7.5, d))


@pytest.mark.parametrize(
    ("wind", "air"), [(Wind(5, 45), 10.3), (Wind(15, 200), 50.0), (Wind(9.9, 0), 10.0)]
)
def test_a_leg_takes_the_least_time_both_limits_allow(wind, air):
    timer = LegTimer(10.0 if air < 20 else 50.0, air, wind)
    v = _legs()
    t = timer.times(v)
    ground = v / t[:, None]
    airspeed = np.linalg.norm(ground - wind.velocity_m_s, axis=1)
    speed = np.linalg.norm(ground, axis=1)
    assert np.all(airspeed <= air * (1 + 1e-12)) and np.all(speed <= timer.v_max_m_s * (1 + 1e-12))
    # the least such time: one of the two limits is met exactly
    tight = np.minimum(air - airspeed, timer.v_max_m_s - speed)
    assert np.all(np.abs(tight) < 1e-9)
    assert np.allclose(timer.airspeeds(v), airspeed)
    # not symmetric: a leg and its reverse differ
    assert not np.allclose(t, timer.times(-v))
    # the cone form the SOCP uses gives the air bound
    ell, w, d = timer.cone
    t_air = (np.linalg.norm(v @ ell.T, axis=1) - v @ w) / d
    assert np.allclose(t, np.maximum(np.linalg.norm(v, axis=1) / timer.v_max_m_s, t_air))


def test_still_air_times_are_length_over_v_max():
    v = _legs()
    assert np.allclose(LegTimer(10.0, 12.0).times(v), np.linalg.norm(v, axis=1) / 10.0)


def _doc(**uav) -> dict:
    return {
        "uav": {
            "start_m": [0, 0],
            "end_m": [1000, 0],
            "v_max_m_s": 20,
            "flight_time_s": 200,
            **uav,
        },
        "sensors": [{"id": "a", "x_m": 500, "y_m": 300, "radius_m": 50}],
    }


def test_the_scenario_reads_its_wind_and_airspeed_window():
    doc = _doc(max_airspeed_m_s=25, min_airspeed_m_s=12)
    doc["wind"] = {"speed_m_s": 6, "from_deg": 405}
    sc = from_dict(doc)
    assert sc.wind == Wind(6.0, 45.0)
    assert (sc.uav.airspeed_max_m_s, sc.uav.min_airspeed_m_s) == (25.0, 12.0)
    again = from_dict(json.loads(json.dumps(sc.to_dict())))
    assert again == sc
    plain = from_dict(_doc())
    assert plain.wind == CALM and plain.uav.airspeed_max_m_s == 20.0
    assert "wind" not in plain.to_dict()


@pytest.mark.parametrize(
    ("wind", "uav", "words"),
    [
        ({"speed_m_s": -1, "from_deg": 0}, {}, "wind.speed_m_s must be a number >= 0"),
        ({"speed_m_s": float("nan"), "from_deg": 0}, {}, "wind.speed_m_s"),
        ({"speed_m_s": 3, "from_deg": "north"}, {}, "wind.from_deg must be a compass direction"),
        ({"speed_m_s": 3}, {}, "wind: missing key 'from_deg'"),
        ({"speed_m_s": 3, "from_deg": 0, "gust": 2}, {}, "wind: unknown key 'gust'"),
        ({"speed_m_s": 20, "from_deg": 0}, {}, "cannot fly against it"),
        (None, {"max_airspeed_m_s": -3}, "uav.max_airspeed_m_s must be > 0"),
        (None, {"min_airspeed_m_s": 30, "max_airspeed_m_s": 25}, "airspeed window is empty"),
        ({"speed_m_s": 9, "from_deg": 0}, {"min_airspeed_m_s": 12}, "above v_max_m_s"),
    ],
)
def test_bad_wind_or_airspeeds_are_refused_by_name(wind, uav, words):
    doc = _doc(**uav)
    if wind is not None:
        doc["wind"] = wind
    with pytest.raises(InputError, match=words):
        from_dict(doc)


def test_a_flight_time_too_short_for_the_headwind_is_infeasible():
    doc = _doc(flight_time_s=60)  # 1000 m at 20 m/s: 50 s in still air
    from_dict(doc)
    doc["wind"] = {"speed_m_s": 8, "from_deg": 90}  # from the east, the way it flies
    with pytest.raises(InfeasibleError, match="in the wind 8 m/s from 90°"):
        from_dict(doc)


def test_p4_in_wind_by_clarabel_agrees_with_the_cvxpy_reference():
    # cvxpy compiles (P4) once per K and wind: the winds and the instances of each K take
    # turns, so each solve reuses a problem compiled for other data
    rng = np.random.default_rng(3)
    s, e = np.array([-2000.0, -2000.0]), np.array([2000.0, 2000.0])
    timers = [LegTimer(50.0, 55.0, Wind(10, 45)), LegTimer(50.0, 60.0, Wind(15, 250))]
    timers.append(LegTimer(20.0, 21.0, Wind(12, 160)))  # the air bounds most legs
    for k in (1, 3, 6, 9):
        for _ in range(2):
            c, r = rng.uniform(-2000, 2000, (k, 2)), rng.uniform(50, 300, k)
            for timer in timers:
                q_fast, cost_fast = solve_wind_p4(timer, s, e, c, r, "fast")
                q_ref, cost_ref = solve_wind_p4(timer, s, e, c, r, "cvxpy")
                assert cost_fast == pytest.approx(cost_ref, rel=1e-6)
                for q in (q_fast, q_ref):
                    assert np.all(np.linalg.norm(q - c, axis=1) <= r * (1 + 1e-9))
    # calm: V_max times the time is the length, and (P4) in wind is (P4)
    for solver in ("fast", "cvxpy"):
        _, calm = solve_wind_p4(LegTimer(50.0, 55.0), s, e, c, r, solver)
        assert calm == pytest.approx(solve_p4(s, e, c, r, "fast")[1], rel=1e-7)


def _windy(wind: Wind, **uav):
    sc = random_scenario(15, 1500.0, 4, v_max_m_s=10.0, flight_time_s=300.0, radius_m=120.0)
    return dataclasses.replace(sc, wind=wind, uav=dataclasses.replace(sc.uav, **uav))


@pytest.mark.parametrize("method", ["greedy", "strip", "zigzag"])
def test_plans_in_wind_keep_t_and_both_speed_limits(method):
    sc = _windy(Wind(5.0, 135.0), max_airspeed_m_s=10.3)
    sc.validate()
    p = planning.plan(sc, method, margin_m=0.0)
    t = p.leg_times_s
    legs = np.diff(p.waypoints_m, axis=0)
    ground = legs / t[:, None]
    assert p.duration_s == pytest.approx(t.sum())
    assert p.duration_s <= sc.uav.flight_time_s * (1 + 1e-6)
    assert np.all(np.linalg.norm(ground, axis=1) <= 10.0 * (1 + 1e-9))
    assert np.all(np.linalg.norm(ground - sc.wind.velocity_m_s, axis=1) <= 10.3 * (1 + 1e-9))
    d = p.to_dict()
    assert d["wind"] == {"speed_m_s": 5.0, "from_deg": 135.0}
    assert d["predicted_flight_s"] == pytest.approx(p.duration_s)


def test_greedy_in_wind_by_both_solvers_and_against_the_still_air_plan_cut_short():
    small = random_scenario(7, 1500.0, 5, v_max_m_s=10.0, flight_time_s=250.0, radius_m=120.0)
    small = dataclasses.replace(small, wind=Wind(5.0, 135.0))
    fast = planning.plan(small, "greedy", margin_m=0.0)
    ref = planning.plan(small, "greedy", solver="cvxpy", margin_m=0.0)
    # fast: the best of the fast greedy's still-air plan cut short (and filled) and reshaped, and
    # its plan for a shorter T' reshaped; here it collects what Algorithm 1 in the wind does
    assert fast.stats["wind_plan"] in ("cut", "filled", "reshaped", "fitted")
    assert fast.weight >= ref.weight
    sc = _windy(Wind(5.0, 135.0))
    fast = planning.plan(sc, "greedy", margin_m=0.0)
    # the still-air plan takes longer than T in this wind: cut short to fit (its longest prefix
    # of waypoints, then straight to the end, that fits T), it collects no more
    calm = planning.plan(dataclasses.replace(sc, wind=CALM), "greedy", margin_m=0.0)
    timer = sc.leg_timer()
    assert timer.path_time(calm.waypoints_m) > sc.uav.flight_time_s
    for m in range(len(calm.waypoints_m) - 1, 0, -1):
        cut = np.vstack((calm.waypoints_m[:m], sc.end))
        if timer.path_time(cut) <= sc.uav.flight_time_s:
            break
    cut_short = len(geometry.first_entries(cut, sc.centers, sc.radii)[0])
    assert cut_short < calm.k
    assert fast.k >= cut_short


@pytest.mark.parametrize("more_time", [1.0, 1.5])
def test_a_still_air_route_reshaped_to_the_wind_fits_t_and_is_filled(more_time):
    from mavplan.planning.fastgreedy import fast_greedy_route
    from mavplan.planning.windfit import best_route, cut_short, reshape

    still = _windy(CALM)
    east, north = still.end - still.start  # the wind blows from the end: a headwind
    wind = Wind(1.5, math.degrees(math.atan2(east, north)) % 360.0)
    sc = dataclasses.replace(still, wind=wind).with_overrides(
        flight_time_s=more_time * still.uav.flight_time_s
    )
    path, order, _ = fast_greedy_route(still)
    timer, t = sc.leg_timer(), sc.uav.flight_time_s
    p, seq = reshape(sc, (path, order.tolist()))
    assert timer.path_time(p) <= t and len(p) == len(seq) + 2
    assert np.all(np.hypot(*(p[1:-1] - sc.centers[seq]).T) <= sc.radii[seq] * (1 + 1e-9))
    # in T the headwind takes sensors out of the still-air route; in 1.5 T there is room for more
    assert (timer.path_time(path) > t) == (more_time == 1.0)
    assert (len(seq) < len(order)) == (more_time == 1.0)
    assert (len(seq) > len(order)) == (more_time > 1.0)
    # the best route is refereed in the wind, and collects no less than the route cut short
    cut = cut_short(sc, (path, order.tolist()))
    best = best_route(sc, "greedy", {"cut": cut, "reshaped": (p, seq)}, 0.0, {})
    assert best.k >= len(geometry.first_entries(cut[0], sc.centers, sc.radii)[0])
    assert best.k >= len(seq) and best.duration_s <= t


def test_a_calm_wind_plans_exactly_as_still_air():
    sc = _windy(CALM)
    calm = dataclasses.replace(sc, wind=Wind(0.0, 135.0))
    for method in ("greedy", "strip"):
        a, b = planning.plan(sc, method), planning.plan(calm, method)
        assert np.array_equal(a.waypoints_m, b.waypoints_m) and a.visited == b.visited
        assert "wind" not in b.to_dict()


@pytest.mark.parametrize(
    ("method", "options", "turn_radius_m"),
    [
        ("search", {"iterations": 20}, 0.0),
        ("greedy", {}, 60.0),
        ("search", {"iterations": 10}, 60.0),
    ],
)
def test_plans_that_price_length_are_fitted_to_t_in_the_wind(method, options, turn_radius_m):
    sc = _windy(Wind(5.0, 135.0)).with_overrides(turn_radius_m=turn_radius_m)
    p = planning.plan(sc, method, margin_m=0.0, **options)
    timed = sc.leg_timer().path_time(p.timing_points)
    if turn_radius_m:  # a fixed wing: timed with its airspeed schedule, T less a reserve
        flown = airspeeds.flight_s(sc, mission.fixed_wing_path(p)[0], mission.FIXED_WING_MIN_LEG_M)
        assert p.duration_s == pytest.approx(flown) and flown > timed
        assert flown <= sc.uav.flight_time_s * (1 - airspeeds.TIME_RESERVE) * (1 + 1e-6)
    else:
        assert p.duration_s == pytest.approx(timed)
        assert timed <= sc.uav.flight_time_s * (1 + 1e-6)
    assert p.stats.get("kept_greedy") or p.stats["still_air_flight_time_s"] < sc.uav.flight_time_s
    if turn_radius_m:
        # arcs at the wind's ground speeds need about the still-air bank of ρ at V_max
        planned = math.degrees(math.atan(10.0**2 / (60.0 * 9.80665)))
        assert planned - 1e-6 <= p.stats["max_bank_deg"] <= planned + 5.0
    calm = planning.plan(dataclasses.replace(sc, wind=CALM), method, margin_m=0.0, **options)
    assert sc.leg_timer().path_time(calm.timing_points) > sc.uav.flight_time_s
    if method == "search":  # never worse than greedy in the same wind
        greedy = planning.plan(sc, "greedy", margin_m=0.0)
        assert (p.weight, -p.duration_s) >= (greedy.weight, -greedy.duration_s)
        assert p.stats["greedy_k"] == greedy.k


def test_min_time_in_wind_visits_every_disk_and_sets_t_to_its_flight():
    sc = _windy(Wind(5.0, 135.0))
    p = planning.plan(sc, "search", objective="min-time", iterations=10, margin_m=0.0)
    assert p.k == sc.n
    assert p.scenario.uav.flight_time_s == pytest.approx(p.duration_s)
    still = planning.plan(
        dataclasses.replace(sc, wind=CALM), "search", objective="min-time", iterations=10
    )
    # the same order, its waypoints re-placed by (P4) in the wind: never slower
    assert p.duration_s <= sc.leg_timer().path_time(still.waypoints_m) + 1e-9


def test_cli_plans_in_the_wind_it_is_given(tmp_path):
    sc = tmp_path / "s.yaml"
    proc = mavplan_process(
        "scenario",
        "random",
        "--sensors",
        "8",
        "--area-m",
        "1500",
        "--v-max",
        "10",
        "--flight-time",
        "300",
        "--radius",
        "120",
        "-o",
        str(sc),
    )
    assert proc.wait(60) == 0
    proc = mavplan_process(
        "plan",
        str(sc),
        "-o",
        str(tmp_path / "out"),
        "--wind-speed-m-s",
        "4",
        "--wind-from-deg",
        "270",
    )
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert "wind       4 m/s from 270°" in out
    doc = json.loads((tmp_path / "out" / "plan.json").read_text())
    assert doc["wind"] == {"speed_m_s": 4.0, "from_deg": 270.0}
    assert math.isfinite(doc["predicted_flight_s"]) and doc["predicted_flight_s"] <= 300.0
    for flags, words in (
        (["--wind-speed-m-s", "-2"], "--wind-speed-m-s must be a speed in m/s >= 0"),
        (["--wind-speed-m-s", "12"], "cannot fly against it"),
        (["--wind-from-deg", "nan"], "--wind-from-deg must be a compass direction"),
    ):
        proc = mavplan_process("plan", str(sc), "-o", str(tmp_path / "bad"), *flags)
        out, err = proc.communicate(timeout=60)
        assert proc.returncode == 2 and words in err, err
        assert not (tmp_path / "bad").exists()
