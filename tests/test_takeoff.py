"""A fixed wing's take-off in a wind (mavplan.takeoff): into the wind and round onto q0's pose
when the wind is more than a tenth of V_max and off the start heading's nose, the mission that
flies it, and the built-in ArduPlane's take-off as the real one flies it (heading hold, climb
through the air). The real plane-jet flies it in test_real_takeoff_wind.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_mission_wind import FIXED_WING, FW_IDS, windy_doc

from mavplan import geometry, planning, takeoff
from mavplan import mission as M
from mavplan.scenario import from_dict
from mavplan.sim.air import Air
from mavplan.sim.autopilots import Mode, flavour
from mavplan.sim.flight import FlightController
from mavplan.sim.params import ParamStore
from mavplan.sim.tasks import NavItem
from mavplan.wind import Wind

EAST = 0.0


def unit(angle: float) -> np.ndarray:
    return np.array([math.cos(angle), math.sin(angle)])


@pytest.mark.parametrize(
    ("wind", "upwind"),
    [
        (Wind(15.0, 270.0), True),  # straight behind an eastbound start
        (Wind(15.0, 225.0), True),
        (Wind(15.0, 0.0), True),  # across: a parked plane weathervanes into it
        (Wind(15.0, 105.0), True),  # 15° off the nose
        (Wind(15.0, 95.0), False),  # 5° off the nose: a headwind, taken along the heading
        (Wind(15.0, 90.0), False),
        (Wind(5.0, 270.0), False),  # 5 m/s: 10 % of V_max, not more
        (Wind(5.1, 270.0), True),
        (Wind(), False),
    ],
)
def test_a_plane_takes_off_into_a_wind_over_a_tenth_of_v_max_unless_on_its_nose(wind, upwind):
    assert takeoff.upwind(EAST, wind.velocity_m_s, 50.0) is upwind


@pytest.mark.parametrize("from_deg", [270.0, 225.0, 315.0, 250.0, 290.0])
def test_the_join_climbs_out_into_the_wind_and_turns_onto_q0s_pose(from_deg):
    wind = Wind(15.0, from_deg).velocity_m_s
    q0, rho = np.array([100.0, 200.0]), 400.0
    (home, s, a), arc = takeoff.upwind_join(
        q0, EAST, wind, 1000.0, 750.0, rho, q0 + np.array([2000.0, 0.0])
    )
    into = -wind / np.linalg.norm(wind)
    assert np.allclose(s - home, 1000.0 * into)  # the climb-out runs straight into the wind
    assert np.allclose(arc.start, s) and np.allclose(arc.end, a)
    assert np.allclose(q0 - a, [750.0, 0.0])  # A is 750 m behind q0 on its line
    assert arc.radius == rho

    # the arc leaves S on the into-wind heading and reaches A on the start heading
    def tangent(angle: float) -> np.ndarray:
        return math.copysign(1.0, arc.sweep) * unit(angle + math.pi / 2)

    assert np.allclose(tangent(arc.start_angle), into)
    assert np.allclose(tangent(arc.start_angle + arc.sweep), unit(EAST))
    # the shorter way round, or for half a circle the side away from the area
    turn = math.acos(float(np.clip(into @ unit(EAST), -1.0, 1.0)))
    assert abs(arc.sweep) == pytest.approx(turn, abs=1e-9)


def test_half_a_circle_goes_round_on_the_side_away_from_the_area():
    wind = Wind(15.0, 270.0).velocity_m_s  # straight behind: 180° either way
    q0 = np.zeros(2)
    for side in (1.0, -1.0):
        area = np.array([0.0, side * 3000.0])
        _, arc = takeoff.upwind_join(q0, EAST, wind, 1000.0, 750.0, 400.0, area)
        assert np.sign(arc.center[1]) == -side
        assert abs(arc.sweep) == pytest.approx(math.pi)


@pytest.fixture(scope="module")
def tailwind_plan():
    """The windy scenario of test_mission_wind (V_max 20 m/s, airspeed 12-26, start (-1000,
    -1000) heading north-east, turn radius 150 m) in 8 m/s from 225°: 8 m/s behind the start."""
    doc = windy_doc(turn_radius_m=150.0)
    doc["wind"] = Wind(8.0, 225.0).to_json()
    return planning.plan(from_dict(doc), "greedy")


def _enu(m: M.Mission, plan) -> np.ndarray:
    frame = plan.scenario.frame()
    lat, lon = m.path_deg.T
    return np.column_stack(frame.to_enu(lat, lon))


@pytest.mark.parametrize("profile", FIXED_WING, ids=FW_IDS)
def test_a_tailwind_start_is_flown_into_the_wind_then_round_to_q0(tailwind_plan, profile):
    plan, sc = tailwind_plan, tailwind_plan.scenario
    h0 = float(plan.poses[0, 2])
    assert float(sc.wind.velocity_m_s @ unit(h0)) > 0.1 * sc.uav.v_max_m_s
    m = M.build(plan, profile)
    # stood into the wind: the mission's heading is where the wind comes from
    assert m.start_heading_deg == pytest.approx(225.0, abs=0.01)
    xy = _enu(m, plan)
    at_q0 = np.flatnonzero(np.hypot(*(xy - sc.start).T) < 1e-3)
    assert len(at_q0) == 1
    q = int(at_q0[0])
    f = int(np.flatnonzero(np.hypot(*(xy - sc.end).T) < 1e-3)[0])  # a landing goes on past qF
    join, legs = xy[: q + 1], xy[q : f + 1]
    # the legs from q0 on are the plan's, as a plane taking off along its heading flies them
    assert geometry.path_length(legs) == pytest.approx(
        geometry.path_length(M._spaced(*M.path_points(plan), M.FIXED_WING_MIN_LEG_M)[0]), rel=0.05
    )
    # home, S (the still-air climb-out into the wind), the arc, A, q0
    climb = M.climb_out_m(profile, sc.uav.altitude_m, sc.uav.v_max_m_s)
    into = -sc.wind.velocity_m_s / sc.wind.speed_m_s
    assert np.allclose(join[1] - join[0], climb * into, atol=1e-3)
    approach = takeoff.APPROACH_S * sc.uav.v_max_m_s
    assert np.allclose(join[-1] - join[-2], approach * unit(h0), atol=1e-3)
    # the arc's chords stay on the plan's turn radius, none shorter than a fixed wing's least leg
    _, arc = takeoff.upwind_join(
        sc.start, h0, sc.wind.velocity_m_s, climb, approach, plan.turn_radius_m,
        np.array([0.0, 0.0]),
    )  # fmt: skip
    on_arc = join[1:-1]
    assert np.allclose(np.hypot(*(on_arc - arc.center).T), plan.turn_radius_m, atol=1e-6)
    assert np.hypot(*np.diff(xy, axis=0).T).min() >= M.FIXED_WING_MIN_LEG_M
    # nothing before the approach comes near q0: the report's legs begin at its one pass
    assert np.hypot(*(join[:-2] - sc.start).T).min() > 2 * 50.0
    # the take-off's legs get airspeeds that hold V_max over the ground, as the plan's do
    timer = sc.leg_timer()
    air = [it.param2 * m.tas_per_eas for it in m.items if it.command == M.MAV_CMD_DO_CHANGE_SPEED]
    assert max(air) <= sc.uav.airspeed_max_m_s + 1e-6
    assert min(air) >= sc.uav.min_airspeed_m_s - 1e-6
    ground = np.hypot(*np.diff(join, axis=0).T) / timer.times(np.diff(join, axis=0))
    assert ground.max() <= sc.uav.v_max_m_s + 1e-6


def test_below_the_limit_a_tailwind_stands_the_plane_farther_back_along_its_heading():
    # 1.8 m/s from 225°: under a tenth of V_max behind the north-east start
    doc = windy_doc(turn_radius_m=150.0)
    doc["wind"] = Wind(1.8, 225.0).to_json()
    plan = planning.plan(from_dict(doc), "greedy")
    sc, profile = plan.scenario, FIXED_WING[0]
    h0 = float(plan.poses[0, 2])
    tailwind = float(sc.wind.velocity_m_s @ unit(h0))
    assert 0.0 < tailwind <= 0.1 * sc.uav.v_max_m_s
    m = M.build(plan, profile)
    x, y = sc.frame().to_enu(m.home_lat_deg, m.home_lon_deg)
    still = M.climb_out_m(profile, sc.uav.altitude_m, sc.uav.v_max_m_s)
    back = still * (1 + tailwind / sc.uav.v_max_m_s)
    assert np.allclose([x, y], sc.start - back * unit(h0), atol=1e-3)
    assert m.start_heading_deg == pytest.approx(M.compass_deg(h0), abs=0.5)


# ============================================== the built-in ArduPlane's take-off in a wind


def _climb_out(autopilot: str, wind: Wind, heading_deg: float) -> np.ndarray:
    """A built-in fixed wing's take-off to 100 m (NAV_TAKEOFF at 15° of pitch) standing in
    ``heading_deg`` in ``wind`` (SITL's profile: none on the ground, full from 60 m): its track
    (t, x, y, z, vx, vy, vz), then its heading (rad) and airspeed (m/s)."""
    f = flavour(autopilot, "fixedwing")
    air = Air(wind, 0.0, 0, "fixedwing")
    fc = FlightController(f, ParamStore(f.params, f.param_encoding), air=air)
    fc.set_ready()
    fc.s.course = math.radians(90.0 - heading_deg)
    home = [NavItem(0, 16)] if autopilot == "ardupilot" else []
    n = len(home)
    fc.mission.load([*home, NavItem(n, 22, param1=15.0, z=100.0),
                     NavItem(n + 1, 16, x=0.0, y=20_000.0, z=100.0),
                     NavItem(n + 2, 21, x=0.0, y=25_000.0)])  # fmt: skip
    assert fc.arm()[0] == 0 and fc.set_mode(Mode.MISSION)[0] == 0
    rows = []
    while fc.t < 300.0 and (fc.task is None or fc.task.kind == "takeoff"):
        fc.step(0.02)
        s = fc.s
        rows.append((fc.t, s.x, s.y, s.z, s.vx, s.vy, s.vz, s.course, s.airspeed))
    return np.array(rows)


def test_the_builtin_arduplane_holds_its_heading_in_a_crosswind_and_drifts():
    """ArduPlane's verify_takeoff holds the course its GPS showed two seconds into the roll with
    update_heading_hold, which steers the yaw: aloft in a crosswind it crabs no more, its track
    drifts downwind (the real plane-jet does so too: test_real_takeoff_wind).
    The built-in PX4 plane holds the course over the ground instead."""
    wind = Wind(15.0, 270.0)  # from the west across a northbound climb-out
    ap, px4 = _climb_out("ardupilot", wind, 0.0), _climb_out("px4", wind, 0.0)
    north = math.pi / 2
    assert np.allclose(ap[:, 7], north, atol=1e-9)  # the heading never moves
    top = ap[-1]
    drift = math.atan2(top[5], top[4]) - north  # track left of the heading: negative, to the east
    assert drift == pytest.approx(-math.atan2(15.0, top[8]), abs=0.02)
    assert top[1] > 50.0  # blown east of the runway's line
    track = math.atan2(px4[-1, 5], px4[-1, 4])
    assert track == pytest.approx(north, abs=0.02)  # PX4's flavour crabs to keep its course
    assert abs(px4[-1, 1]) < 0.2 * abs(top[1])


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_a_builtin_plane_climbs_through_the_air_upwind_and_downwind_alike(autopilot):
    """A fixed wing climbs at its take-off pitch through the air (TECS holds pitch and airspeed,
    not a gradient over the ground): upwind and downwind it reaches H in the same time, over
    the ground sooner upwind. Climbing at the ground speed's gradient, as the built-in did,
    made it climb faster downwind."""
    up = _climb_out(autopilot, Wind(10.0, 0.0), 0.0)
    down = _climb_out(autopilot, Wind(10.0, 180.0), 0.0)
    lift = [r[np.flatnonzero(r[:, 3] > 1.0)] for r in (up, down)]
    climb_s = [a[-1, 0] - a[0, 0] for a in lift]
    assert climb_s[0] == pytest.approx(climb_s[1], rel=0.03)
    for a in lift:
        steady = a[a[:, 0] > a[0, 0] + 6.0]  # past the pull-up (3 m/s² of vertical speed)
        gradient = np.median(steady[:, 6] / steady[:, 8])
        assert gradient == pytest.approx(math.tan(math.radians(15.0)), rel=0.02)
    assert up[-1, 2] < down[-1, 2] - 200.0


def test_a_headwind_on_the_nose_leaves_the_plane_stood_back_along_its_heading():
    still_plan = planning.plan(from_dict(windy_doc(turn_radius_m=150.0)), "greedy")
    h0 = float(still_plan.poses[0, 2])
    doc = windy_doc(turn_radius_m=150.0, start_heading_deg=M.compass_deg(h0))
    doc["wind"] = Wind(8.0, M.compass_deg(h0) + 5.0).to_json()  # 5° off the nose
    plan = planning.plan(from_dict(doc), "greedy")
    sc, profile = plan.scenario, FIXED_WING[0]
    assert float(plan.poses[0, 2]) == pytest.approx(h0, abs=1e-6)
    m = M.build(plan, profile)
    x, y = sc.frame().to_enu(m.home_lat_deg, m.home_lon_deg)
    back = M.climb_out_m(profile, sc.uav.altitude_m, sc.uav.v_max_m_s)  # a headwind adds none
    assert np.allclose([x, y], sc.start - back * unit(h0), atol=1e-3)


# ========================================================== fly's wind check after such a start


def _walk(points: np.ndarray, times: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Positions every ``dt`` s along ``points``, leg k taking ``times[k]`` s: (t, xy)."""
    edges = np.concatenate([[0.0], np.cumsum(times)])
    t = np.arange(0.0, edges[-1], dt)
    k = np.minimum(np.searchsorted(edges, t, side="right") - 1, len(times) - 1)
    u = ((t - edges[k]) / times[k])[:, None]
    return t, points[k] + u * (points[k + 1] - points[k])


@pytest.mark.parametrize(
    ("estimate", "warned"), [(Wind(8.0, 225.0), False), (Wind(9.0, 45.0), True)]
)
def test_the_wind_check_counts_t_from_the_pass_of_q0_not_the_take_off(estimate, warned):
    """The take-off into the wind and round to q0 is not in T: flown at the plan's pace in the
    plan's wind nothing is said, where counting its 60-odd seconds broke T; a headwind after q0
    still is."""
    from mavplan.vehicle.windwatch import WindWatch

    doc = windy_doc(turn_radius_m=150.0, flight_time_s=230.0)
    doc["wind"] = Wind(8.0, 225.0).to_json()
    plan = planning.plan(from_dict(doc), "greedy")
    sc = plan.scenario
    m = M.build(plan, FIXED_WING[0])
    xy = _enu(m, plan)
    join = xy[: int(np.flatnonzero(np.hypot(*(xy - sc.start).T) < 1e-3)[0]) + 1]
    t_join, p_join = _walk(join, np.hypot(*np.diff(join, axis=0).T) / 20.0, 0.5)
    legs = plan.waypoints_m
    t_legs, p_legs = _walk(legs, sc.leg_timer().times(np.diff(legs, axis=0)), 0.5)
    assert t_join[-1] + t_legs[-1] > 1.05 * sc.uav.flight_time_s > t_legs[-1]
    watch = WindWatch(plan, plan.leg_airspeeds_m_s)
    said = []
    for t, p in zip([*t_join, *(t_join[-1] + 0.5 + t_legs)], [*p_join, *p_legs], strict=True):
        line = watch.update(float(t), p, float(t), estimate if t > t_join[-1] else Wind(8.0, 225.0))
        said += [line] if line else []
    assert bool(said) is warned
    if warned:
        assert "against T = 230 s" in said[0]
