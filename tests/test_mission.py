"""mission.build: Plan -> MAVLink items; planning.plan(margin_m=...): robust waypoints."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from pyproj import Geod

from mavplan import mission as M
from mavplan import planning
from mavplan.errors import InputError
from mavplan.planning.result import finish_plan
from mavplan.scenario import from_dict

GEOD = Geod(ellps="WGS84")


@pytest.fixture(scope="module")
def scenario():
    return from_dict(
        {
            "name": "three",
            "origin": {"lat_deg": 47.397742, "lon_deg": 8.545594, "alt_m": 488.0},
            "uav": {
                "start_m": [-100.0, -50.0],
                "end_m": [1000.0, 0.0],
                "v_max_m_s": 12.0,
                "flight_time_s": 200.0,
                "altitude_m": 60.0,
            },
            "defaults": {"radius_m": 50.0},
            "sensors": [
                {"id": "a", "x_m": 300.0, "y_m": 100.0},
                {"id": "b", "x_m": 700.0, "y_m": -120.0, "radius_m": 80.0},
                {"id": "far", "x_m": 500.0, "y_m": 2000.0},
            ],
        }
    )


@pytest.fixture(scope="module")
def plan(scenario):
    # waypoints on the boundaries of a and b, as the P4 optimum places them
    wps = np.array([[-100.0, -50.0], [300.0, 50.0], [700.0, -40.0], [1000.0, 0.0]])
    return finish_plan(scenario, "manual", wps, [None, 0, 1, None], 0.0)


def test_px4_items_in_order(scenario, plan) -> None:
    m = M.build(plan, M.VehicleProfile("px4", "multirotor", "land", acceptance_radius_m=4.0))
    cmds = [it.command for it in m.items]
    assert cmds == [22, 178, 16, 16, 16, 21]
    assert [it.seq for it in m.items] == list(range(6))
    assert [it.current for it in m.items] == [1, 0, 0, 0, 0, 0]
    assert all(it.autocontinue == 1 for it in m.items)
    assert [it.sensor_id for it in m.items] == [None, None, "a", "b", None, None]
    frame = scenario.frame()
    lat, lon = frame.to_geodetic(plan.waypoints_m[:, 0], plan.waypoints_m[:, 1])
    takeoff, speed, *wps, land = m.items
    # takeoff to H at the start; the start is home
    assert takeoff.frame == M.MAV_FRAME_GLOBAL_RELATIVE_ALT and takeoff.alt_m == 60.0
    assert (takeoff.lat_deg, takeoff.lon_deg) == (lat[0], lon[0])
    assert (m.home_lat_deg, m.home_lon_deg, m.home_alt_m) == (lat[0], lon[0], 488.0)
    assert takeoff.param1 == 0.0 and math.isnan(takeoff.param4)
    # ground speed V_max, throttle unchanged
    assert (speed.frame, speed.param1, speed.param2, speed.param3) == (2, 1.0, 12.0, -1.0)
    assert m.cruise_speed_m_s == 12.0
    # pass-through waypoints at H, in visiting order, then the end point
    for k, it in enumerate(wps, start=1):
        assert it.frame == M.MAV_FRAME_GLOBAL_RELATIVE_ALT and it.alt_m == 60.0
        assert (it.lat_deg, it.lon_deg) == (lat[k], lon[k])
        assert (it.param1, it.param2, it.param3) == (0.0, 4.0, 0.0)  # no hold, pass through
        assert math.isnan(it.param4)  # PX4: yaw along the track
    assert land.frame == M.MAV_FRAME_GLOBAL_RELATIVE_ALT and land.alt_m == 0.0
    assert (land.lat_deg, land.lon_deg) == (lat[-1], lon[-1])
    assert m.name == "three"


def test_ardupilot_puts_home_at_seq_0(plan) -> None:
    m = M.build(plan, M.VehicleProfile("ardupilot", "multirotor", "rtl"))
    home = m.items[0]
    assert (home.seq, home.frame, home.command, home.current) == (0, 0, 16, 1)
    assert (home.lat_deg, home.lon_deg, home.alt_m) == (m.home_lat_deg, m.home_lon_deg, 488.0)
    assert [it.command for it in m.items] == [16, 22, 178, 16, 16, 16, 20]
    assert [it.current for it in m.items] == [1, 0, 0, 0, 0, 0, 0]
    rtl = m.items[-1]
    assert rtl.frame == M.MAV_FRAME_MISSION and (rtl.lat_deg, rtl.lon_deg) == (0.0, 0.0)
    assert all(it.param4 == 0.0 for it in m.items)  # no NaN for ArduPilot
    # the path excludes the home item: takeoff, three waypoints (RTL has no position)
    assert len(m.path_deg) == 4


@pytest.mark.parametrize("vehicle", ["multirotor", "fixedwing"])
def test_loiter_end_and_fixed_wing_params(plan, vehicle) -> None:
    prof = M.VehicleProfile("px4", vehicle, "loiter", takeoff_pitch_deg=12.0, loiter_radius_m=90)
    m = M.build(plan, prof)
    takeoff, loiter = m.items[0], m.items[-1]
    assert loiter.command == M.MAV_CMD_NAV_LOITER_UNLIM and loiter.alt_m == 60.0
    fw = vehicle == "fixedwing"
    assert loiter.param3 == (90.0 if fw else 0.0)
    assert takeoff.param1 == 0.0  # PX4 keeps no take-off pitch: none is written
    ardupilot = M.build(plan, replace(prof, firmware="ardupilot")).items[1]
    assert ardupilot.param1 == (12.0 if fw else 0.0)


def test_waypoints_lie_in_the_true_disks_on_the_ellipsoid(scenario, plan) -> None:
    frame = scenario.frame()
    m = M.build(plan)
    for it in m.items:
        if it.sensor_id is None:
            continue
        s = next(s for s in scenario.sensors if s.id == it.sensor_id)
        lat, lon = frame.to_geodetic(s.x_m, s.y_m)
        _, _, d = GEOD.inv(float(lon), float(lat), it.lon_deg, it.lat_deg)
        assert d <= s.radius_m + 1e-3
    # the flown legs are as long on the ellipsoid as the plan in the plane
    pts = m.path_deg
    assert GEOD.line_length(pts[:, 1], pts[:, 0]) == pytest.approx(plan.length_m, rel=1e-5)


def test_geofence_surrounds_area_and_path(scenario, plan) -> None:
    m = M.build(plan)
    assert len(m.geofence) == 4
    frame = scenario.frame()
    x, y = frame.to_enu(*np.array(m.geofence).T)
    a = np.array(scenario.area_m).reshape(2, 2)
    lo = np.minimum(a[0], plan.waypoints_m.min(axis=0)) - M.FENCE_MARGIN_M
    hi = np.maximum(a[1], plan.waypoints_m.max(axis=0)) + M.FENCE_MARGIN_M
    assert [x.min(), y.min()] == pytest.approx(lo.tolist(), abs=1e-6)
    assert [x.max(), y.max()] == pytest.approx(hi.tolist(), abs=1e-6)


def test_sweep_turns_get_waypoints_without_a_sensor(scenario) -> None:
    wps = np.array([[-100.0, -50.0], [300.0, 60.0], [300.0, -200.0], [1000.0, 0.0]])
    p = finish_plan(scenario, "manual", wps, [None, None, None, None], 0.0)
    m = M.build(p)
    assert [it.command for it in m.items] == [22, 178, 16, 16, 16, 21]
    assert all(it.sensor_id is None for it in m.items)
    assert set(p.visited) == {"a", "b"}  # entered on the way, served without a waypoint


def test_start_equal_to_end_gives_a_single_leg(scenario) -> None:
    sc = replace(scenario, uav=replace(scenario.uav, end_m=scenario.uav.start_m))
    p = finish_plan(sc, "manual", np.array([sc.uav.start_m]), [None], 0.0)
    m = M.build(p)
    assert [it.command for it in m.items] == [22, 178, 16, 21]


def test_non_positive_altitude_is_refused(scenario, plan) -> None:
    bad = replace(plan, scenario=replace(scenario, uav=replace(scenario.uav, altitude_m=0.0)))
    with pytest.raises(InputError, match=r"uav\.altitude_m"):
        M.build(bad)
    doc = scenario.to_dict()
    doc["uav"]["altitude_m"] = -5
    with pytest.raises(InputError, match=r"uav\.altitude_m"):
        from_dict(doc)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"firmware": "apm"}, "firmware"),
        ({"vehicle": "helicopter"}, "vehicle"),
        ({"end_action": "hover"}, "end_action"),
        ({"acceptance_radius_m": 0.0}, "acceptance_radius_m"),
        ({"acceptance_radius_m": float("nan")}, "acceptance_radius_m"),
        ({"takeoff_pitch_deg": 60.0}, "takeoff_pitch_deg"),
        ({"loiter_radius_m": -3.0}, "loiter_radius_m"),
    ],
)
def test_bad_profile_is_refused_naming_the_field(kwargs, field) -> None:
    with pytest.raises(InputError, match=field):
        M.VehicleProfile(**kwargs)


def test_item_matching_tolerates_float32_and_nan() -> None:
    a = M.MissionItem(3, 3, 16, param2=5.0, param4=math.nan, lat_deg=47.1, lon_deg=8.2, alt_m=60.0)
    b = replace(a, lat_deg=47.1 + 5e-8, alt_m=float(np.float32(60.0000001)), param4=float("nan"))
    assert a.matches(b) and b.matches(a)
    assert not a.matches(replace(a, lat_deg=47.1 + 2e-7))
    assert not a.matches(replace(a, param4=0.0))
    assert not a.matches(replace(a, command=17))
    assert a.matches(replace(a, sensor_id="x"))  # ours, not MAVLink's
    assert (a.x_int, a.y_int) == (471000000, 82000000)


# --------------------------------------------------------------------------- margin


def test_margin_shrinks_radii_with_a_floor(scenario) -> None:
    sc = planning.shrink_radii(scenario, 10.0)
    assert sc.radii.tolist() == [40.0, 70.0, 40.0]
    assert planning.shrink_radii(scenario, 70.0).radii.tolist() == [5.0, 10.0, 5.0]
    assert scenario.radii.tolist() == [50.0, 80.0, 50.0]  # the original is untouched


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf"), "10", True])
def test_bad_margin_is_refused(scenario, bad) -> None:
    with pytest.raises(InputError, match="margin_m"):
        planning.plan(scenario, "greedy", margin_m=bad)


def test_margin_keeps_waypoints_a_margin_deep_and_judges_true_disks() -> None:
    sc = from_dict(
        {
            "name": "margin",
            "uav": {
                "start_m": [0.0, 0.0],
                "end_m": [2000.0, 0.0],
                "v_max_m_s": 20.0,
                "flight_time_s": 115.0,
            },
            "defaults": {"radius_m": 100.0},
            "sensors": [
                {"id": str(i), "x_m": x, "y_m": y}
                for i, (x, y) in enumerate(
                    [(400, 250), (900, -300), (1300, 200), (1700, -150), (1000, 900)]
                )
            ],
        }
    )
    tight = planning.plan(sc, "greedy")
    robust = planning.plan(sc, "greedy", margin_m=15.0)
    assert robust.scenario is sc  # judged against the true radii
    c, r = sc.centers, sc.radii
    idx = {s: i for i, s in enumerate(sc.ids)}

    def depth(p):
        return [
            r[idx[s]] - float(np.linalg.norm(w - c[idx[s]]))
            for w, s in zip(p.waypoints_m, p.waypoint_sensors, strict=True)
            if s is not None
        ]

    assert min(depth(tight)) < 1e-3  # the optimum rides the disk boundaries
    assert min(depth(robust)) >= 15.0 - 1e-6
    assert robust.stats["margin_m"] == 15.0
    assert set(robust.stats["visited_within_margin"]) <= set(robust.visited)
    assert robust.stats["k_within_margin"] == len(robust.stats["visited_within_margin"])
    assert robust.length_m <= sc.uav.budget_m * (1 + 1e-6)


# --------------------------------------------------------------------------- turn-aware plans


@pytest.fixture(scope="module")
def curved(scenario):
    """The scenario planned for a 120 m turn radius, with the default 10 m margin."""
    turning = replace(scenario, uav=replace(scenario.uav, turn_radius_m=120.0))
    return planning.plan(turning, "greedy", margin_m=10.0)


def test_arc_steps_keep_the_chord_within_the_deviation() -> None:
    for radius, deviation in ((442.0, 5.0), (120.0, 1.0), (60.0, 25.0)):
        step = M.arc_step_rad(radius, deviation)
        sagitta = radius * (1 - math.cos(step / 2))
        assert sagitta <= deviation + 1e-9
        assert step == math.pi / 2 or sagitta == pytest.approx(deviation, rel=1e-9)
    assert M.arc_step_rad(10.0, 50.0) == math.pi / 2  # never coarser than a quarter turn


def test_turn_start_is_where_an_arc_of_the_radius_leaves_the_leg() -> None:
    """On a regular polygon about a circle of radius r the turn at each corner starts
    r·tan(α/2) before it, α the polygon's turn: there the arc of radius r touches the leg."""
    alpha = math.radians(20.0)
    angles = np.arange(6) * alpha
    r_out = 100.0 / math.cos(alpha / 2)  # corners of the polygon circumscribed about r = 100
    pts = np.column_stack([r_out * np.cos(angles), r_out * np.sin(angles)])
    assert M.turn_start_m(pts, 100.0) == pytest.approx([round(100 * math.tan(alpha / 2))] * 4)
    assert M.turn_start_m(np.array([[0, 0], [1, 0], [2, 0]]), 1e6).tolist() == [0.0]
    assert M.turn_start_m(np.array([[0, 0], [10, 0], [0, 0.01]]), 1e6).tolist() == [255.0]


def test_a_fixed_wing_takes_off_behind_q0_and_switches_where_turns_start(curved) -> None:
    profile = M.VehicleProfile("ardupilot", "fixedwing", "loiter", takeoff_pitch_deg=20.0)
    m = M.build(curved, profile)
    sc, frame = curved.scenario, curved.scenario.frame()
    x, y = frame.to_enu(m.home_lat_deg, m.home_lon_deg)
    h0 = curved.poses[0, 2]
    back = sc.uav.altitude_m / math.tan(math.radians(20.0)) + M.LEVEL_OFF_S * sc.uav.v_max_m_s
    assert back == M.climb_out_m(profile, sc.uav.altitude_m, sc.uav.v_max_m_s)
    assert np.allclose([x, y], sc.start - back * np.array([math.cos(h0), math.sin(h0)]), atol=1e-3)
    assert m.start_heading_deg == pytest.approx(M.compass_deg(h0), abs=0.5)  # to wp 1
    takeoff = next(it for it in m.items if it.name == "NAV_TAKEOFF")
    assert (takeoff.lat_deg, takeoff.lon_deg, takeoff.param1) == (
        m.home_lat_deg,
        m.home_lon_deg,
        20,
    )
    wps = [it for it in m.items if it.name == "NAV_WAYPOINT" and it.frame != 0]
    xy = np.column_stack(frame.to_enu([w.lat_deg for w in wps], [w.lon_deg for w in wps]))
    pts = np.vstack([[x, y], xy])
    expected = np.maximum(M.turn_start_m(pts, curved.turn_radius_m), profile.acceptance_radius_m)
    assert [w.param2 for w in wps[:-1]] == pytest.approx(expected.tolist())
    assert wps[-1].param2 == profile.acceptance_radius_m  # qF: no next leg to turn onto
    assert max(w.param2 for w in wps) > profile.acceptance_radius_m
    # every visited sensor's pose is a labelled waypoint (as on the polyline plans)
    assert {w.sensor_id for w in wps if w.sensor_id} == {s for s in curved.pose_sensors if s}
    # a multirotor flies the same points from q0 itself, with the profile's radius
    mr = M.build(curved, M.VehicleProfile("px4", "multirotor", "land"))
    assert mr.start_heading_deg == pytest.approx(m.start_heading_deg, abs=0.5)
    assert (mr.home_lat_deg, mr.home_lon_deg) == tuple(frame.to_geodetic(*sc.start))
    assert {it.param2 for it in mr.items if it.name == "NAV_WAYPOINT"} == {5.0}


def test_a_fixed_wing_mission_has_no_leg_under_30_m_and_lands_on_a_4_degree_glide_beyond_qf():
    from mavplan.geodesy import LocalFrame
    from mavplan.scenario import random_scenario

    sc = random_scenario(8, 2000.0, 3, flight_time_s=120.0).with_overrides(turn_radius_m=300.0)
    p = planning.plan(sc, "greedy", margin_m=10.0)
    gaps = np.hypot(*np.diff(np.asarray(p.waypoints_m), axis=0).T)
    assert gaps.min() < 5.0  # the curve's samples keep the slivers of its Dubins turns
    m = M.build(p, M.VehicleProfile(vehicle="fixedwing", end_action="land"))
    frame = LocalFrame(sc.origin)
    wps = [it for it in m.items if it.command == M.MAV_CMD_NAV_WAYPOINT]
    xy = np.column_stack(frame.to_enu(np.array([w.lat_deg for w in wps]), [w.lon_deg for w in wps]))
    assert np.hypot(*np.diff(xy, axis=0).T).min() >= M.FIXED_WING_MIN_LEG_M - 1e-6
    assert {w.sensor_id for w in wps} - {None} == {s for s in p.waypoint_sensors if s}
    land = m.items[-1]
    assert land.command == M.MAV_CMD_NAV_LAND and land.alt_m == 0.0
    tx, ty = frame.to_enu(np.array([land.lat_deg]), np.array([land.lon_deg]))
    run = np.array([tx[0], ty[0]]) - np.asarray(sc.end)
    h = p.poses[-1, 2]
    assert run @ [math.cos(h), math.sin(h)] == pytest.approx(
        sc.uav.altitude_m / math.tan(math.radians(M.LANDING_GLIDE_SLOPE_DEG)), abs=0.5
    )  # straight on along the end heading
    mr = M.build(p, M.VehicleProfile(end_action="land"))  # a multirotor lands on qF
    qf = [it for it in mr.items if it.command == M.MAV_CMD_NAV_WAYPOINT][-1]
    assert (mr.items[-1].lat_deg, mr.items[-1].lon_deg) == (qf.lat_deg, qf.lon_deg)
