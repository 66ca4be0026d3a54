"""A fixed wing's airspeed schedule in a wind (mavplan.airspeeds): where a slower or faster
leg's airspeed is asked for, at the airframe's rate ``uav.airspeed_decel_m_s2``, the time that
schedule takes (the plan's prediction and its fit to T), and plans in still air untouched."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mavplan import airspeeds as A
from mavplan import mission as M
from mavplan import planning
from mavplan.errors import InputError
from mavplan.planning.result import finish_plan
from mavplan.scenario import from_dict
from mavplan.wind import Wind

V, WIND_M_S, AIR_MAX, AIR_MIN = 20.0, 8.0, 28.0, 10.0
AIMED = V - A.TRACKING_M_S  # the ground speed aimed at on a leg the cap holds


WEST = Wind(WIND_M_S, 270.0)


def scenario(decel: float | None = None, wind: Wind = WEST, **uav):
    """A plane, V_max 20 m/s, airspeed 10-28 m/s, in 8 m/s from the west (blowing east)."""
    doc = {
        "name": "square",
        "uav": {
            "start_m": [0.0, 0.0],
            "end_m": [0.0, 0.0],
            "v_max_m_s": V,
            "flight_time_s": 1000.0,
            "max_airspeed_m_s": AIR_MAX,
            "min_airspeed_m_s": AIR_MIN,
            **({} if decel is None else {"airspeed_decel_m_s2": decel}),
            **uav,
        },
        "sensors": [{"id": "s0", "x_m": 500.0, "y_m": 500.0, "radius_m": 50.0}],
        "wind": wind.to_json(),
    }
    return from_dict(doc)


def polyline_plan(sc, pts):
    """The polyline ``pts`` as a plan of ``sc`` from its first point to its last."""
    uav = dataclasses.replace(sc.uav, start_m=tuple(pts[0]), end_m=tuple(pts[-1]))
    sc = dataclasses.replace(sc, uav=uav)
    return finish_plan(sc, "manual", np.array(pts, float), [None] * len(pts), 0.0)


# upwind (west), then north (across the wind), then downwind (east): two slowdowns
SLOWING = [(2000.0, 0.0), (0.0, 0.0), (0.0, 2000.0), (2000.0, 2000.0)]
UPWIND = AIMED + WIND_M_S
ACROSS = math.hypot(AIMED, WIND_M_S)
DOWNWIND = AIMED - WIND_M_S


def test_each_leg_aims_below_the_cap_by_the_tracking_error():
    sc = scenario()
    air, unit = A.aimed_airspeeds_m_s(sc, np.array(SLOWING))
    assert air == pytest.approx([UPWIND, ACROSS, DOWNWIND])
    assert np.allclose(unit, [[-1, 0], [0, 1], [1, 0]])
    # inside the window: a leg whose aimed airspeed is below the least flies that least
    low = scenario(min_airspeed_m_s=12.0)
    assert A.aimed_airspeeds_m_s(low, np.array(SLOWING))[0][2] == pytest.approx(12.0)


def test_a_slowdown_is_asked_its_drop_over_the_rate_and_a_settling_time_ahead():
    for decel in (0.5, 0.7, 1.5):
        sc = scenario(decel)
        p = polyline_plan(sc, SLOWING)
        out, _, air = A.schedule(p, p.waypoints_m, (None,) * 4, 30.0)
        assert air[0] == pytest.approx(UPWIND) and air[-1] == pytest.approx(DOWNWIND)
        for corner, (before, after) in ((1, (UPWIND, ACROSS)), (2, (ACROSS, DOWNWIND))):
            k = int(np.flatnonzero(np.isclose(air, after))[0])  # the first leg asked `after`
            assert air[k - 1] == pytest.approx(before)
            lead_s = (before - after) / decel + A.SETTLE_S  # at the planned ground speed
            lead_m = float(np.hypot(*(out[k] - np.array(SLOWING[corner]))))
            assert lead_m == pytest.approx(lead_s * AIMED, abs=2 * V * A.GRID_S)


def test_a_speed_up_is_asked_only_once_the_turn_onto_its_leg_is_flown():
    sc = scenario()
    back = [(0.0, 0.0), (2000.0, 0.0), (2000.0, 2000.0), (0.0, 2000.0)]  # down, across, up
    p = polyline_plan(sc, back)
    out, _, air = A.schedule(p, p.waypoints_m, (None,) * 4, 30.0)
    assert list(air) == pytest.approx([DOWNWIND, DOWNWIND, ACROSS, ACROSS, UPWIND])
    for k, corner in ((2, 1), (4, 2)):
        past_m = float(np.hypot(*(out[k] - np.array(back[corner]))))
        assert past_m == pytest.approx(A.UP_DEFER_S * AIMED, abs=2 * V * A.GRID_S)


def test_a_turn_is_asked_the_least_airspeed_of_the_headings_it_sweeps():
    sc = scenario(wind=Wind(WIND_M_S, 0.0))  # from the north: downwind is south
    diagonal = math.hypot(AIMED / math.sqrt(2), AIMED / math.sqrt(2) - WIND_M_S)
    # south-east then south-west: the turn sweeps through downwind, slower than either leg
    pts = np.array([(-1000.0, 1000.0), (0.0, 0.0), (-1000.0, -1000.0)])
    legs, _ = A.aimed_airspeeds_m_s(sc, pts)
    assert legs == pytest.approx([diagonal, diagonal])
    _, _, air = A.scheduled(sc, pts, 30.0)
    assert min(air) == pytest.approx(DOWNWIND) and air[0] == air[-1] == pytest.approx(diagonal)
    # north-east then north-west: through upwind, nothing slower than the legs
    _, _, air = A.scheduled(sc, pts * [1.0, -1.0], 30.0)
    upwind_diagonal = math.hypot(AIMED / math.sqrt(2), AIMED / math.sqrt(2) + WIND_M_S)
    assert min(air) == pytest.approx(upwind_diagonal)


def test_a_slowdown_with_no_room_is_asked_on_the_leg_before():
    sc = scenario()
    pts = [(100.0, 0.0), (0.0, 0.0), (0.0, 500.0)]  # 100 m upwind: less than its lead
    p = polyline_plan(sc, pts)
    out, _, air = A.schedule(p, p.waypoints_m, (None,) * 3, 30.0)
    assert len(out) == 3 and list(air) == pytest.approx([ACROSS, ACROSS])


def test_the_flight_of_a_straight_leg_is_its_length_at_the_aimed_ground_speed():
    for wind in (WEST, Wind(WIND_M_S, 90.0), Wind(WIND_M_S, 0.0)):
        sc = scenario(wind=wind)
        assert A.flight_s(sc, np.array([[0.0, 0.0], [-1500.0, 0.0]]), 30.0) == pytest.approx(
            1500.0 / AIMED, rel=1e-9
        )


def test_the_flight_of_a_slowdown_counts_the_airspeed_coming_down_at_the_rate():
    decel = 0.7
    sc = scenario(decel)
    pts = np.array(SLOWING[:3])  # upwind 2000 m, then across 2000 m
    lead_s = (UPWIND - ACROSS) / decel + A.SETTLE_S
    lead_m = lead_s * AIMED
    ramp_s = (UPWIND - ACROSS) / decel  # the ramp, upwind: ground = airspeed - wind
    ramp_m = ramp_s * (0.5 * (UPWIND + ACROSS) - WIND_M_S)
    rest_s = (lead_m - ramp_m) / (ACROSS - WIND_M_S)
    want = (2000.0 - lead_m) / AIMED + ramp_s + rest_s + 2000.0 / AIMED
    assert A.flight_s(sc, pts, 30.0) == pytest.approx(want, rel=2e-3)
    # slower to come down, longer; a plan never flies faster than LegTimer's time
    times = [A.flight_s(scenario(d), pts, 30.0) for d in (0.4, decel, 3.0, 100.0)]
    assert times == sorted(times, reverse=True) and times[-1] > sc.leg_timer().path_time(pts)


def test_a_plane_in_wind_is_predicted_and_fitted_with_its_schedule():
    doc_sc = scenario(flight_time_s=600.0)
    rng = np.random.default_rng(1)
    sensors = tuple(
        dataclasses.replace(doc_sc.sensors[0], id=f"s{i}", x_m=float(x), y_m=float(y))
        for i, (x, y) in enumerate(rng.uniform(-1500, 1500, (15, 2)))
    )
    sc = dataclasses.replace(doc_sc, sensors=sensors).with_overrides(turn_radius_m=70.0)
    p = planning.plan(sc, "greedy")
    flown = M.fixed_wing_path(p)[0]  # the legs its mission flies, timed with their items
    assert p.duration_s == pytest.approx(A.flight_s(sc, flown, M.FIXED_WING_MIN_LEG_M))
    assert p.duration_s > sc.leg_timer().path_time(p.timing_points)
    assert p.duration_s <= 600.0 * (1 - A.TIME_RESERVE)  # room for the tracking flying wide
    assert p.to_dict()["predicted_flight_s"] == pytest.approx(p.duration_s)
    # fitted: the still-air plan for T' shorter than T, and a slower airframe collects no more
    assert p.stats["still_air_flight_time_s"] < 600.0
    slower = dataclasses.replace(sc.uav, airspeed_decel_m_s2=0.3)
    slow = planning.plan(dataclasses.replace(sc, uav=slower), "greedy")
    assert slow.k <= p.k and slow.duration_s <= 600.0 * (1 - A.TIME_RESERVE)


def test_still_air_plans_ignore_the_airframes_rate():
    calm = scenario(wind=Wind()).with_overrides(turn_radius_m=70.0)
    a = planning.plan(calm, "greedy")
    b = planning.plan(
        dataclasses.replace(calm, uav=dataclasses.replace(calm.uav, airspeed_decel_m_s2=0.2)),
        "greedy",
    )
    assert np.array_equal(a.waypoints_m, b.waypoints_m)
    assert a.duration_s == b.duration_s == a.length_m / V
    assert "predicted_flight_s" not in a.to_dict()


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, "fast"])
def test_a_bad_rate_is_refused_naming_the_key(bad):
    with pytest.raises(InputError, match=r"uav\.airspeed_decel_m_s2"):
        scenario(bad)


def test_fly_says_when_the_airframes_tecs_slows_at_another_rate_than_planned():
    from mavplan.vehicle.tracking import decel_note

    p = polyline_plan(scenario(), SLOWING)  # the default rate, 0.7 m/s²
    assert p.scenario.uav.airspeed_decel == 0.7
    assert decel_note(2.0, 19.0, p) is None  # ArduPlane's default SINK_MIN on the plane
    assert decel_note(math.nan, 19.0, p) is None
    slow = decel_note(1.0, 19.0, p)
    assert "TECS_SINK_MIN = 1 m/s" in slow and "0.35 m/s²" in slow and "over V_max" in slow
    assert "uav.airspeed_decel_m_s2: 0.35" in slow
    fast = decel_note(10.0, 48.0, p)  # plane-jet's
    assert "1.38 m/s²" in fast and "slows earlier" in fast
