"""Missions that fly the plan's timing in wind (issue 18 item 3): a fixed wing's airspeed per leg
(DO_CHANGE_SPEED, speed type AIRSPEED, as equivalent airspeed), the speed parameters that let it be
flown, the wind in the mission files, and the built-in vehicle taking such a mission. The real
autopilots take it in test_real_mission_wind.py."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from test_formats import assert_same_mission, mavsdk_system, qgc_loader_errors

from mavplan import airspeeds, formats, planning, vehicle
from mavplan import mission as M
from mavplan.atmosphere import eas2tas, isa
from mavplan.errors import InputError, UploadError
from mavplan.formats import qgc_plan, waypoints
from mavplan.scenario import from_dict
from mavplan.sim import SimVehicle, free_udp_port
from mavplan.vehicle.speed import speed_params
from mavplan.wind import Wind

FIXED_WING = [
    M.VehicleProfile("ardupilot", "fixedwing", "loiter"),
    M.VehicleProfile("px4", "fixedwing", "land"),
]
FW_IDS = ["ardupilot", "px4"]
WIND = Wind(8.0, 45.0)


def windy_doc(**uav) -> dict:
    """Nine sensors over 2 km, V_max 20 m/s, a 12..26 m/s airspeed window, 8 m/s from the NE."""
    rng = np.random.default_rng(4)
    xy = rng.uniform(-900.0, 900.0, (9, 2))
    return {
        "name": "windy",
        "origin": {"lat_deg": -35.363261, "lon_deg": 149.165230, "alt_m": 584.0},
        "uav": {
            "start_m": [-1000.0, -1000.0],
            "end_m": [1000.0, 1000.0],
            "v_max_m_s": 20.0,
            "flight_time_s": 330.0,
            "altitude_m": 60.0,
            "max_airspeed_m_s": 26.0,
            "min_airspeed_m_s": 12.0,
            **uav,
        },
        "defaults": {"radius_m": 80.0},
        "sensors": [{"id": f"s{i}", "x_m": x, "y_m": y} for i, (x, y) in enumerate(xy)],
        "wind": WIND.to_json(),
    }


@pytest.fixture(scope="module")
def windy():
    return planning.plan(from_dict(windy_doc()), "greedy")


def commanded(m: M.Mission) -> list[float]:
    """The true airspeed (m/s) in force on each leg of the mission's path, from the take-off on:
    the last airspeed item before the leg's end (both autopilots run a DO item once the item
    before it is done)."""
    out, now = [], math.nan
    for it in m.items:
        if it.command == M.MAV_CMD_DO_CHANGE_SPEED:
            assert it.param1 == M.SPEED_TYPE_AIRSPEED
            now = it.param2 * m.tas_per_eas
        elif it.command == M.MAV_CMD_NAV_WAYPOINT and it.frame != M.MAV_FRAME_GLOBAL:
            out.append(now)
    return out


@pytest.mark.parametrize("profile", FIXED_WING, ids=FW_IDS)
def test_a_fixed_wing_in_wind_flies_each_leg_at_its_planned_airspeed(windy, profile):
    m = M.build(windy, profile)
    # the legs a fixed wing flies: the plan's, without vertices under 30 m from the one before
    flown, labels = M._spaced(*M.path_points(windy), M.FIXED_WING_MIN_LEG_M)
    planned = airspeeds.leg_airspeeds_m_s(windy, flown)
    assert m.wind == WIND
    speed = [it for it in m.items if it.command == M.MAV_CMD_DO_CHANGE_SPEED]
    assert {it.param1 for it in speed} == {M.SPEED_TYPE_AIRSPEED}  # no ground speed at all
    assert all(it.frame == M.MAV_FRAME_MISSION and it.param3 == -1.0 for it in speed)
    # after the take-off, then only where the planned airspeed changes by more than the step
    assert m.items[m.items.index(speed[0]) - 1].command == M.MAV_CMD_NAV_TAKEOFF
    air = np.array(commanded(m))
    pts, _, scheduled = airspeeds.schedule(windy, flown, labels, M.FIXED_WING_MIN_LEG_M)
    assert len(air) == len(scheduled) == len(pts) - 1
    assert np.all(np.abs(air - scheduled) <= airspeeds.AIRSPEED_STEP_M_S + 0.01)
    steps = np.abs(np.diff([it.param2 * m.tas_per_eas for it in speed]))
    assert len(speed) < len(planned) and np.all(steps > airspeeds.AIRSPEED_STEP_M_S)
    # each item is a leg's own airspeed, as the equivalent airspeed at H above the origin
    k = eas2tas(*isa(584.0), 60.0)
    assert m.tas_per_eas == pytest.approx(k) and 1.02 < k < 1.05
    aimed, _ = airspeeds.aimed_airspeeds_m_s(windy.scenario, flown)
    for it in speed:  # one the schedule aims at (V_max less TECS's tracking over the ground)
        assert np.min(np.abs(it.param2 * k - aimed)) < 0.01
    assert m.airspeeds_m_s == pytest.approx([it.param2 * k for it in speed])
    # inside the airframe's window, upwind at its most, and on the plan's ground speed
    u = windy.scenario.uav
    assert np.all((planned >= u.min_airspeed_m_s) & (planned <= u.airspeed_max_m_s + 1e-9))
    assert max(planned) == pytest.approx(26.0)
    legs = np.diff(windy.waypoints_m, axis=0)
    ground = np.linalg.norm(legs, axis=1) / windy.leg_times_s
    assert np.all(ground <= 20.0 + 1e-9)


def test_the_schedule_keeps_every_planned_vertex_and_never_asks_more_than_planned(windy):
    pts, labels = M.path_points(windy)
    planned = airspeeds.leg_airspeeds_m_s(windy, pts)
    out, out_labels, air = airspeeds.schedule(windy, pts, labels, 30.0)
    kept = [int(np.flatnonzero(np.all(out == p, axis=1))[0]) for p in pts]
    assert kept == sorted(kept) and [out_labels[k] for k in kept] == list(labels)
    added = sorted(set(range(len(out))) - set(kept))
    assert added and all(out_labels[k] is None for k in added)
    for k in added:  # put in with room on both sides
        assert min(np.hypot(*(out[k] - out[k - 1])), np.hypot(*(out[k + 1] - out[k]))) >= 30 - 1e-6
    for j in range(len(planned)):
        assert np.all(air[kept[j] : kept[j + 1]] <= planned[j] + 1e-9)


def test_still_air_and_a_multirotor_keep_the_ground_speed_cap(windy):
    calm = dataclasses.replace(windy, scenario=dataclasses.replace(windy.scenario, wind=Wind()))
    for plan, profile in [
        (calm, FIXED_WING[0]),
        (calm, FIXED_WING[1]),
        (windy, M.VehicleProfile("px4", "multirotor", "land")),
        (windy, M.VehicleProfile("ardupilot", "multirotor", "rtl")),
    ]:
        m = M.build(plan, profile)
        speed = [it for it in m.items if it.command == M.MAV_CMD_DO_CHANGE_SPEED]
        assert [(it.param1, it.param2) for it in speed] == [(M.SPEED_TYPE_GROUND, 20.0)]
        assert m.airspeeds_m_s == () and m.for_air(1.07).items == m.items


def test_a_leg_below_the_airspeed_window_is_refused_naming_it(windy):
    sc = windy.scenario  # a plan whose scenario no longer matches the window it was made in
    uav = dataclasses.replace(sc.uav, min_airspeed_m_s=20.5)  # 19.8 m/s is flown downwind
    bad = dataclasses.replace(windy, scenario=dataclasses.replace(sc, uav=uav))
    with pytest.raises(InputError, match=r"^leg \d+ of the mission needs 19\.8\d m/s") as e:
        M.build(bad, FIXED_WING[0])
    assert "8 m/s from 45°, outside the airframe's window [20.5, 26] m/s" in str(e.value)
    M.build(bad, M.VehicleProfile("px4", "multirotor"))  # a multirotor has no such window


def test_the_airspeed_items_are_converted_for_the_vehicles_own_air(windy):
    m = M.build(windy, FIXED_WING[0])
    there = m.for_air(1.06)  # SITL's 25 °C air: thinner than the standard atmosphere's
    assert there.airspeeds_m_s == pytest.approx(m.airspeeds_m_s) and there.tas_per_eas == 1.06
    eas = [it.param2 for it in there.items if it.command == M.MAV_CMD_DO_CHANGE_SPEED]
    assert eas == pytest.approx([a / 1.06 for a in m.airspeeds_m_s])  # the same true airspeeds
    changed = [(a, b) for a, b in zip(m.items, there.items, strict=True) if a != b]
    assert changed and all(a.command == M.MAV_CMD_DO_CHANGE_SPEED for a, _ in changed)


def test_the_airspeed_maximum_is_the_missions_highest_airspeed():
    ap = speed_params("ardupilot", 20.0, "fixedwing", 1.03, 26.0)
    assert [(p.name, p.value) for p in ap] == [("AIRSPEED_MAX", 26.0), ("AIRSPEED_CRUISE", 20.0)]
    px4 = speed_params("px4", 20.0, "fixedwing", 1.03, 26.0)
    assert [(p.name, p.m_s) for p in px4] == [
        ("FW_AIRSPD_MAX", pytest.approx(26.0)),
        ("FW_AIRSPD_TRIM", pytest.approx(20.0)),
    ]
    assert speed_params("ardupilot", 20.0, "fixedwing", 1.03, 12.0) == speed_params(
        "ardupilot", 20.0, "fixedwing", 1.03
    )  # never below V_max


# --------------------------------------------------------------------------- files


@pytest.mark.parametrize("profile", FIXED_WING, ids=FW_IDS)
@pytest.mark.parametrize("fmt", ["plan", "geojson", "kml"])
def test_the_files_carry_the_wind_and_read_it_back(tmp_path, windy, profile, fmt):
    m = M.build(windy, profile)
    path = formats.write(m, tmp_path / f"m{formats.EXTENSIONS[fmt]}", plan=windy)
    back = formats.read(path)
    assert_same_mission(m, back)
    assert back.wind == WIND and back.airspeeds_m_s == pytest.approx(m.airspeeds_m_s)
    text = path.read_text()
    assert '"speed_m_s": 8.0' in text and '"from_deg": 45.0' in text
    if fmt == "plan":
        doc = json.loads(text)
        assert doc["mavplan"] == {"wind": {"speed_m_s": 8.0, "from_deg": 45.0}}
        assert qgc_loader_errors(doc) == []
        assert back.cruise_speed_m_s == 20.0  # cruiseSpeed: the mission sets no ground speed
    if fmt == "kml":
        assert "in the wind 8 m/s from 45°" in text


def test_a_waypoints_file_has_no_room_for_the_wind(tmp_path, windy):
    m = M.build(windy, FIXED_WING[0])
    back = waypoints.read(waypoints.write(m, tmp_path / "m.waypoints"), "ardupilot", "fixedwing")
    assert back.wind == Wind() and back.cruise_speed_m_s == 0.0  # upload asks for --v-max
    assert back.airspeeds_m_s == pytest.approx(m.airspeeds_m_s)


def test_still_air_files_have_no_wind_key(tmp_path, windy):
    calm = dataclasses.replace(windy, scenario=dataclasses.replace(windy.scenario, wind=Wind()))
    m = M.build(calm, FIXED_WING[0])
    for fmt in ("plan", "geojson", "kml"):
        path = formats.write(m, tmp_path / f"m{formats.EXTENSIONS[fmt]}", plan=calm)
        text = path.read_text()
        assert '"wind"' not in text and "in the wind" not in text
        assert formats.read(path).wind == Wind()


@pytest.mark.parametrize(
    "bad", [{"speed_m_s": -1, "from_deg": 0}, {"speed_m_s": 5}, "8 from 45", {"speed_m_s": 5,
            "from_deg": float("inf")}]
)  # fmt: skip
def test_a_bad_wind_in_a_file_is_refused_naming_the_file(tmp_path, windy, bad):
    m = M.build(windy, FIXED_WING[0])
    path = qgc_plan.write(m, tmp_path / "m.plan")
    doc = json.loads(path.read_text())
    doc["mavplan"]["wind"] = bad
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match=r"m\.plan: mavplan wind"):
        qgc_plan.read(path)


def test_mavsdk_imports_a_windy_plan_item_for_item(tmp_path, windy):
    from mavsdk.plugins.mission_raw import MissionRaw

    m = M.build(windy, FIXED_WING[1])
    path = qgc_plan.write(m, tmp_path / "m.plan")
    with mavsdk_system("generic") as system:
        theirs = MissionRaw(system).import_qgroundcontrol_mission(str(path)).mission_items
    assert [(it.command, it.param1, it.param2) for it in theirs] == [
        (it.command, it.param1, pytest.approx(it.param2, rel=1e-6)) for it in m.items
    ]


# --------------------------------------------------------------------------- the built-in vehicle


def upload_builtin(m: M.Mission, params: dict | None = None) -> vehicle.UploadResult:
    port = free_udp_port()
    home = (m.home_lat_deg, m.home_lon_deg, m.home_alt_m)
    with SimVehicle(
        autopilot=m.profile.firmware,
        vehicle="fixedwing",
        url=f"udpout://127.0.0.1:{port}",
        speedup=10,
        home=home,
        params=params,
    ):
        return vehicle.upload(m, f"udpin://127.0.0.1:{port}", v_max_m_s=20.0)


@pytest.mark.parametrize("profile", FIXED_WING, ids=FW_IDS)
def test_the_builtin_vehicle_takes_a_windy_mission_with_room_for_its_airspeeds(windy, profile):
    m = M.build(windy, profile)
    up = upload_builtin(m)  # uploaded, downloaded and compared item for item
    assert up.items == len(m.items)
    top, cruise = up.speed.params
    assert cruise.m_s >= 20.0 - 1e-9  # V_max, as in still air
    if profile.firmware == "ardupilot":  # a whole number, at or above the upwind legs' 26 m/s
        assert top.name == "AIRSPEED_MAX" and top.value == math.ceil(26.0 / up.speed.tas_per_eas)
    else:
        assert top.name == "FW_AIRSPD_MAX" and top.m_s == pytest.approx(26.0, abs=0.01)


def test_the_builtin_arduplane_refuses_airspeeds_below_its_minimum(windy):
    m = M.build(windy, FIXED_WING[0])
    with pytest.raises(UploadError, match="outside the vehicle's window") as e:
        upload_builtin(m, params={"AIRSPEED_MIN": 20.0})  # 19.8 m/s is flown downwind
    assert "AIRSPEED_MIN = 20" in str(e.value) and "ArduPlane would ignore" in str(e.value)
