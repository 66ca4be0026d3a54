"""A fixed wing's take-off in a wind (mavplan.takeoff): into the wind and round onto q0's pose
when the wind is more than a tenth of V_max and off the start heading's nose, and the mission
that flies it. The real plane-jet flies it in test_real_takeoff_wind.py."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_mission_wind import FIXED_WING, FW_IDS, windy_doc

from mavplan import geometry, planning, takeoff
from mavplan import mission as M
from mavplan.scenario import from_dict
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
