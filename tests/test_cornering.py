"""A multirotor's time with its corners (mavplan.cornering) against hand-computed cases, and the
planners keeping T with it (uav.accel_m_s2)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from mavplan import cli
from mavplan.cornering import Cornering
from mavplan.errors import InputError
from mavplan.planning import load_any_plan, plan
from mavplan.scenario import from_dict, load

DATA = Path(__file__).resolve().parent / "data"


def test_speed_changes_by_hand() -> None:
    ramp = Cornering(10.0, 2.5)  # no jerk limit: Δv / a
    assert ramp.change_time_s(10.0) == pytest.approx(4.0)
    assert ramp.change_m(0.0, 10.0) == pytest.approx(20.0)  # v² / 2a
    jerky = Cornering(10.0, 2.5, jerk_m_s3=1.0)
    assert jerky.change_time_s(-10.0) == pytest.approx(10 / 2.5 + 2.5)  # Δv ≥ a²/j = 6.25
    assert jerky.change_time_s(4.0) == pytest.approx(2 * math.sqrt(4.0))  # Δv < a²/j
    assert jerky.change_m(2.0, 6.0) == pytest.approx(4.0 * 4.0)  # mean speed 4 m/s for 4 s
    # from rest within 10 m: v²/2a = 10 m at 7.07 m/s
    assert ramp.reach_m_s(0.0, 10.0) == pytest.approx(math.sqrt(50.0))


def test_straight_flights_from_rest_to_rest() -> None:
    m = Cornering(10.0, 2.5)
    # 200 m: 4 s up over 20 m, 160 m at 10 m/s, 4 s down
    assert m.path_time([[0, 0], [200, 0]]) == pytest.approx(24.0)
    # 20 m never reaches V_max: up to 7.07 m/s over 10 m and down, 2 × 2.83 s
    assert m.path_time([[0, 0], [20, 0]]) == pytest.approx(2 * math.sqrt(50.0) / 2.5)
    # a waypoint straight on, or repeated, costs nothing
    assert m.path_time([[0, 0], [80, 0], [200, 0]]) == pytest.approx(24.0)
    assert m.path_time([[0, 0], [80, 0], [80, 0], [200, 0]]) == pytest.approx(24.0)
    assert m.path_time([[5, 5], [5, 5]]) == 0.0


def test_turn_times_by_hand() -> None:
    m = Cornering(10.0, 2.5)
    # back the way it came: to a stop and up again, each 4 s over 20 m, against 2 s at V_max
    assert m.corner_m_s(math.pi) == 0.0
    assert m.turn_time_s(math.pi, 100.0, 100.0) == pytest.approx(4.0)
    # 90° at a = 2 m/s², R = 8 m: c = sqrt(2 · 8 · cot 45°) = 4 m/s; 10 -> 4 m/s takes 3 s over
    # 21 m (2.1 s at V_max): 0.9 s on each side
    square = Cornering(10.0, 2.0, corner_radius_m=8.0)
    assert square.corner_m_s(math.pi / 2) == pytest.approx(4.0)
    assert square.turn_time_s(-math.pi / 2, 100.0, 100.0) == pytest.approx(1.8)
    # a gentle turn whose corner speed is above V_max costs nothing; straight on neither
    assert square.turn_time_s(math.radians(5.0), 100.0, 100.0) == 0.0
    assert square.turn_time_s(0.0, 100.0, 100.0) == 0.0
    # with jerk: 10 -> 4 m/s takes 3 + 2/1 s over 35 m (3.5 s at V_max): 1.5 s on each side
    jerky = Cornering(10.0, 2.0, jerk_m_s3=1.0, corner_radius_m=8.0)
    assert jerky.turn_time_s(math.pi / 2, 100.0, 100.0) == pytest.approx(3.0)


def test_a_path_is_its_straight_time_and_its_turns() -> None:
    m = Cornering(10.0, 2.0, jerk_m_s3=1.0, corner_radius_m=8.0)
    pts = np.array([[0, 0], [200, 0], [200, 200], [0, 200]], float)
    # rest to rest 600 m: 600/10 plus the start and the stop (each 7 s over 35 m: 3.5 s lost)
    straight = 60.0 + 2 * 3.5
    turns = 2 * m.turn_time_s(math.pi / 2, 200.0, 200.0)
    assert m.path_time(pts) == pytest.approx(straight + turns)
    assert m.leg_times(pts).sum() == pytest.approx(m.path_time(pts))
    # speeds: at rest at the ends, the corner speed at the corners
    assert m.vertex_speeds(pts).tolist() == pytest.approx([0.0, 4.0, 4.0, 0.0])


def test_short_legs_limit_the_speed_at_a_vertex() -> None:
    m = Cornering(10.0, 2.5)
    # straight on between 20 m legs: each leg as from rest to rest, 7.07 m/s at most
    v = m.vertex_speeds([[0, 0], [20, 0], [40, 0], [240, 0]])
    assert v[1] == pytest.approx(math.sqrt(50.0))
    assert v[2] == pytest.approx(math.sqrt(50.0))


def _scenario(**uav: float) -> dict:
    rng = np.random.default_rng(3)
    xy = rng.uniform(-400, 400, size=(30, 2))
    return {
        "name": "corners",
        "uav": {
            "start_m": [-450, -450],
            "end_m": [450, 450],
            "v_max_m_s": 10.0,
            "flight_time_s": 200.0,
            "altitude_m": 30.0,
            **uav,
        },
        "defaults": {"radius_m": 30.0},
        "sensors": [
            {"id": f"s{i}", "x_m": float(x), "y_m": float(y)} for i, (x, y) in enumerate(xy)
        ],
    }


@pytest.mark.parametrize("method", ["greedy", "search", "strip"])
def test_planners_keep_t_with_the_corners(method: str) -> None:
    sc = from_dict(_scenario(accel_m_s2=2.5, jerk_m_s3=1.0, corner_radius_m=5.0))
    options = {"iterations": 30, "seed": 0} if method == "search" else {}
    p = plan(sc, method, margin_m=5.0, **options)
    model = sc.uav.cornering
    assert p.duration_s == pytest.approx(model.path_time(p.waypoints_m))
    assert p.duration_s <= sc.uav.flight_time_s
    assert p.to_dict()["predicted_flight_s"] == pytest.approx(p.duration_s)
    # the straight plan for the same T overruns it once its corners are timed
    plain = plan(sc.straight(), method, margin_m=5.0, **options)
    assert model.path_time(plain.waypoints_m) > sc.uav.flight_time_s
    assert p.k <= plain.k


def test_min_time_with_the_corners_is_timed_with_them() -> None:
    sc = from_dict(_scenario(accel_m_s2=2.5))
    p = plan(sc, "search", objective="min-time", iterations=20, seed=0)
    assert p.k == sc.n
    assert p.scenario.uav.flight_time_s == pytest.approx(p.duration_s)
    assert p.duration_s > p.length_m / sc.uav.v_max_m_s


def test_fleet_routes_keep_their_t_with_the_corners(tmp_path: Path) -> None:
    sc = load(DATA / "fleet-sitl-3.yaml")
    fp = plan(sc, "greedy", margin_m=10.0)
    for route in fp.routes:
        model = route.scenario.uav.cornering
        assert model is not None
        assert route.duration_s == pytest.approx(model.path_time(route.waypoints_m))
        assert route.duration_s <= route.scenario.uav.flight_time_s
    fp.save(tmp_path / "plan.json")  # read back and refereed again, with the corners
    again = load_any_plan(tmp_path / "plan.json")
    assert [r.duration_s for r in again.routes] == pytest.approx([r.duration_s for r in fp.routes])
    plain = plan(sc.straight(), "greedy", margin_m=10.0)
    assert fp.k < plain.k  # the straight plan, timed with corners, overruns T


@pytest.mark.parametrize(
    ("uav", "message"),
    [
        ({"jerk_m_s3": 1.0}, "uav.jerk_m_s3 needs uav.accel_m_s2"),
        ({"accel_m_s2": 0.0}, "uav.accel_m_s2"),
        ({"accel_m_s2": 2.0, "turn_radius_m": 50.0}, "a vehicle with a turn radius"),
        ({"accel_m_s2": 0.01}, "below the"),
    ],
)
def test_bad_corner_keys_are_refused(uav: dict, message: str) -> None:
    with pytest.raises(Exception, match=message):
        from_dict(_scenario(**uav))


def test_corners_and_wind_together_are_refused(tmp_path: Path, capsys) -> None:
    doc = _scenario(accel_m_s2=2.5)
    doc["wind"] = {"speed_m_s": 3.0, "from_deg": 90.0}
    with pytest.raises(InputError, match="not planned together"):
        from_dict(doc)
    import yaml

    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(_scenario(accel_m_s2=2.5)))
    rc = cli.main(["plan", str(path), "--wind-speed-m-s", "3", "-o", str(tmp_path / "out")])
    assert rc == 2
    assert "not planned together" in capsys.readouterr().err


def test_no_accel_key_plans_as_before() -> None:
    doc = _scenario()
    sc = from_dict(doc)
    assert sc.uav.cornering is None and sc.straight() == sc
    p = plan(sc, "greedy")
    assert p.duration_s == p.length_m / sc.uav.v_max_m_s
    assert "predicted_flight_s" not in p.to_dict()
    with_keys = from_dict(_scenario(accel_m_s2=2.5)).straight()
    assert replace(with_keys, name=sc.name) == sc


def test_the_builtin_path_speed_ramps_as_the_model_does() -> None:
    from mavplan.sim import dynamics as dyn

    s, dt, speeds = dyn.State(), 0.01, {}
    for k in range(1, 701):
        dyn.path_step(s, 10.0, 2.5, 1.0, dt)
        speeds[k] = s.path_speed
    # from rest at a = 2.5 m/s², j = 1 m/s³: 2.5 s of rising acceleration (3.125 m/s), 1.5 s at
    # 2.5 m/s² (6.875 m/s), 2.5 s of falling acceleration: 10 m/s at Δv / a + a / j = 6.5 s
    assert speeds[250] == pytest.approx(3.125, abs=0.02)
    assert speeds[400] == pytest.approx(6.875, abs=0.03)
    assert speeds[600] == pytest.approx(10.0 - 1.0 * 0.5**2 / 2, abs=0.02)  # j·τ²/2 to go
    assert speeds[660] == 10.0 and s.path_accel == 0.0
    assert Cornering(10.0, 2.5, 1.0).change_time_s(10.0) == pytest.approx(6.5)


@pytest.mark.parametrize(
    ("firmware", "vehicles", "vid", "params"),
    [("ardupilot", 3, "c", {"WPNAV_ACCEL": 500.0}), ("px4", 2, "a", None)],
)
def test_the_builtin_copter_flies_a_plan_timed_with_its_corners(
    tmp_path: Path, firmware: str, vehicles: int, vid: str, params: dict | None
) -> None:
    """The built-in ArduCopter (WPNAV_ACCEL as sitl/ardupilot/copter.parm sets it) and PX4 fly
    a route of the real-SITL fleets, timed with those autopilots' corners, within T and 5 % of
    its planned time (the real ones: 2-4 % under it, tests/test_real_fleet.py)."""
    from mavplan import mission
    from mavplan.harness import fly_builtin

    fp = plan(load(DATA / f"fleet-sitl-{vehicles}.yaml"), "greedy", margin_m=10.0)
    route = fp.routes[fp.ids.index(vid)]
    m = mission.build(route, mission.VehicleProfile(firmware, "multirotor"))
    flight = fly_builtin(route, m, tmp_path, speedup=40.0, timeout_s=300.0, params=params)
    r = flight.report
    assert r["missed"] == [] and r["reached_end"]
    assert r["flight_time_s"] <= route.scenario.uav.flight_time_s
    assert abs(r["flight_time_s"] / route.duration_s - 1.0) <= 0.05
    # turning on the spot at V_max, the plan would have promised 5-30 % less
    assert route.length_m / route.scenario.uav.v_max_m_s < 0.95 * r["flight_time_s"]
    # its acceleration is the plan's: fly has nothing to say of it
    assert not [n for n in flight.notes if "WPNAV_ACCEL" in n or "MPC_ACC_HOR" in n]


def test_fly_reads_the_copters_acceleration_and_says_when_it_is_not_the_plans(
    tmp_path: Path,
) -> None:
    """The built-in ArduCopter at its default WPNAV_ACCEL (250 cm/s²) flying a plan timed for
    5 m/s²: fly warns, and leaves the parameter as it was."""
    from mavplan import mission
    from mavplan.harness import fly_builtin
    from mavplan.vehicle.tracking import accel_note

    fp = plan(load(DATA / "fleet-sitl-3.yaml"), "greedy", margin_m=10.0)
    route = fp.routes[fp.ids.index("b")]
    assert accel_note("ardupilot", 500.0, route) is None  # 500 cm/s² = the plan's 5 m/s²
    assert accel_note("px4", 5.0, route) is None
    said = accel_note("px4", 3.0, route)
    assert said is not None and "MPC_ACC_HOR = 3 m/s²" in said and "overrun T" in said
    m = mission.build(route, mission.VehicleProfile("ardupilot", "multirotor"))
    flight = fly_builtin(route, m, tmp_path, speedup=40.0, timeout_s=300.0)
    notes = [n for n in flight.notes if "WPNAV_ACCEL" in n]
    assert notes == [accel_note("ardupilot", 250.0, route)]
    assert "WPNAV_ACCEL = 250 cm/s² (2.5 m/s²)" in notes[0] and "set WPNAV_ACCEL to 500" in notes[0]
    # slower to accelerate than planned, it overruns the planned time
    assert flight.report["flight_time_s"] > route.duration_s
