"""Mission files: round trips, files other tools wrote, and third-party parsers reading ours.

Third parties: pymavlink's MAVWPLoader reads our .waypoints; MAVSDK's QGroundControl and Mission
Planner importers read our .plan and .waypoints through a System connected on loopback (a MAVSDK
instance acting as the autopilot for PX4-style missions, a pymavlink peer sending ArduPilot
heartbeats for ArduPilot ones); QGroundControl's loader rules, transcribed from its source, check
the .plan since QGroundControl itself cannot run here.
"""

from __future__ import annotations

import json
import math
import socket
import threading
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pyproj import Geod

from mavplan import formats
from mavplan import mission as M
from mavplan.errors import InputError
from mavplan.formats import geojson, kml, qgc_plan, waypoints
from mavplan.planning.result import finish_plan
from mavplan.scenario import from_dict

DATA = Path(__file__).parent / "data"
GEOD = Geod(ellps="WGS84")
KML = "{http://www.opengis.net/kml/2.2}"


@pytest.fixture(scope="module")
def plan():
    sc = from_dict(
        {
            "name": "four",
            "origin": {"lat_deg": -35.363261, "lon_deg": 149.165230, "alt_m": 584.0},
            "uav": {
                "start_m": [-300.0, -200.0],
                "end_m": [900.0, 150.0],
                "v_max_m_s": 15.0,
                "flight_time_s": 120.0,
                "altitude_m": 45.0,
            },
            "defaults": {"radius_m": 60.0},
            "sensors": [
                {"id": "n1", "x_m": 0.0, "y_m": 0.0},
                {"id": "n2", "x_m": 400.0, "y_m": -150.0, "radius_m": 90.0},
                {"id": "n3", "x_m": 700.0, "y_m": 250.0},
                {"id": "n4", "x_m": 200.0, "y_m": 900.0},
            ],
        }
    )
    wps = np.array([[-300, -200], [-30, -51], [360, -70], [690, 195], [900, 150]], float)
    return finish_plan(sc, "manual", wps, [None, 0, 1, 2, None], 0.0)


PROFILES = [
    M.VehicleProfile("px4", "multirotor", "land"),
    M.VehicleProfile("px4", "fixedwing", "loiter", acceptance_radius_m=30.0),
    M.VehicleProfile("ardupilot", "multirotor", "rtl", acceptance_radius_m=3.0),
    M.VehicleProfile("ardupilot", "fixedwing", "land"),
]
PROFILE_IDS = [f"{p.firmware}-{p.vehicle}-{p.end_action}" for p in PROFILES]


def assert_same_items(ours: tuple, theirs: tuple) -> None:
    assert len(ours) == len(theirs)
    for a, b in zip(ours, theirs, strict=True):
        assert a.matches(b), f"\n ours   {a}\n theirs {b}"


def assert_same_mission(a: M.Mission, b: M.Mission, *, fence: bool = True) -> None:
    assert_same_items(a.items, b.items)
    assert a.profile == b.profile
    assert abs(a.home_lat_deg - b.home_lat_deg) <= 1e-7
    assert abs(a.home_lon_deg - b.home_lon_deg) <= 1e-7
    assert a.home_alt_m == pytest.approx(b.home_alt_m, abs=1e-6)
    assert a.cruise_speed_m_s == b.cruise_speed_m_s
    if fence:
        assert np.allclose(a.geofence, b.geofence, atol=1e-7, rtol=0)


# --------------------------------------------------------------------------- round trips


@pytest.mark.parametrize("profile", PROFILES, ids=PROFILE_IDS)
@pytest.mark.parametrize("fmt", ["plan", "waypoints", "geojson", "kml"])
def test_readers_read_back_what_writers_wrote(tmp_path, plan, profile, fmt) -> None:
    m = M.build(plan, profile)
    path = tmp_path / f"mission{formats.EXTENSIONS[fmt]}"
    formats.write(m, path, plan=plan)
    if fmt == "waypoints":
        back = waypoints.read(path, profile.firmware, profile.vehicle)
    else:
        back = formats.read(path)
    assert_same_mission(m, back, fence=fmt != "waypoints")
    if fmt in ("geojson", "kml"):  # these keep our sensor references too
        assert [it.sensor_id for it in back.items] == [it.sensor_id for it in m.items]
    if fmt == "plan":
        assert [it.sensor_id for it in back.items] == [it.sensor_id for it in m.items]


def test_writes_are_deterministic(tmp_path, plan) -> None:
    m = M.build(plan)
    for fmt, ext in formats.EXTENSIONS.items():
        a, b = tmp_path / f"a{ext}", tmp_path / f"b{ext}"
        formats.write(m, a, plan=plan)
        formats.write(m, b, plan=plan)
        assert a.read_bytes() == b.read_bytes(), fmt


# --------------------------------------------------------------------------- .waypoints


@pytest.mark.parametrize("profile", PROFILES, ids=PROFILE_IDS)
def test_pymavlink_loader_reads_our_waypoints_field_by_field(tmp_path, plan, profile) -> None:
    from pymavlink import mavwp

    m = M.build(plan, profile)
    path = waypoints.write(m, tmp_path / "m.waypoints")
    loader = mavwp.MAVWPLoader()
    n = loader.load(str(path))
    rows = list(m.items)
    if profile.firmware == "px4":  # the file's row 0 is home, the items follow
        home = M.MissionItem(
            0, 0, 16, lat_deg=m.home_lat_deg, lon_deg=m.home_lon_deg, alt_m=m.home_alt_m
        )
        rows = [home, *rows]
    assert n == loader.count() == len(rows)
    for k, ours in enumerate(rows):
        w = loader.wp(k)
        assert (w.seq, w.current, w.frame, w.command, w.autocontinue) == (
            k,
            int(k == 0),
            ours.frame,
            ours.command,
            ours.autocontinue,
        )
        for name in ("param1", "param2", "param3", "param4"):
            a, b = getattr(ours, name), getattr(w, name)
            assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, abs=1e-8), name
        assert w.x == pytest.approx(ours.lat_deg, abs=1e-8)
        assert w.y == pytest.approx(ours.lon_deg, abs=1e-8)
        assert w.z == pytest.approx(ours.alt_m, abs=1e-6)


def test_waypoints_text_layout(plan) -> None:
    m = M.build(plan, M.VehicleProfile("ardupilot"))
    lines = waypoints.to_text(m).split("\n")
    assert lines[0] == "QGC WPL 110" and lines[-1] == ""
    rows = [ln.split("\t") for ln in lines[1:-1]]
    assert all(len(r) == 12 for r in rows)
    assert rows[0][:4] == ["0", "1", "0", "16"]  # home: seq 0, current, frame GLOBAL
    for r in rows:
        for col in (8, 9):
            assert len(r[col].split(".")[1]) >= 8


def test_reads_a_mission_planner_file() -> None:
    m = waypoints.read(DATA / "mission_planner.waypoints")
    assert [it.command for it in m.items] == [16, 22, 178, 16, 16, 20]
    assert [it.seq for it in m.items] == list(range(6))
    assert (m.home_lat_deg, m.home_lon_deg, m.home_alt_m) == (-35.363262, 149.165237, 584.09)
    assert m.items[0].frame == 0 and m.items[0].current == 1
    wp = m.items[3]
    assert (wp.lat_deg, wp.lon_deg, wp.alt_m, wp.param2) == (-35.3617894, 149.16391444, 20.0, 2.0)
    assert m.cruise_speed_m_s == 8.0
    assert m.profile == M.VehicleProfile("ardupilot", "multirotor", "rtl", acceptance_radius_m=2.0)
    # as a PX4 file, row 0 is only home
    px4 = waypoints.read(DATA / "mission_planner.waypoints", firmware="px4")
    assert [it.command for it in px4.items] == [22, 178, 16, 16, 20]
    assert px4.items[0].seq == 0 and px4.items[0].current == 1


# --------------------------------------------------------------------------- .plan


def _qgc_type(v: Any) -> str:
    if v is None:
        return "Null"
    if isinstance(v, bool):
        return "Bool"
    if isinstance(v, int | float):
        return "Double"
    return {str: "String", list: "Array", dict: "Object"}[type(v)]


def _check_keys(obj: dict, rules: list[tuple[str, str, bool]], where: str, errs: list) -> None:
    """JsonHelper::validateKeys: required keys present, present keys of the given type (a Double
    passes where Null, i.e. "double or NaN", is expected)."""
    for key, kind, required in rules:
        if key not in obj:
            if required:
                errs.append(f"{where}: missing required key {key}")
            continue
        got = _qgc_type(obj[key])
        if got != kind and not (got == "Double" and kind == "Null"):
            errs.append(f"{where}.{key}: type {got}, expected {kind}")


def _check_coordinate(v: Any, n: int, where: str, errs: list) -> None:
    """JsonHelper::loadGeoCoordinate: an array of n values, each double (or null)."""
    if not isinstance(v, list) or len(v) != n:
        errs.append(f"{where}: coordinate must be an array of {n} values")
    elif any(_qgc_type(c) not in ("Double", "Null") for c in v):
        errs.append(f"{where}: coordinate may only contain doubles")


ALTITUDE_COMMANDS = {16, 17, 21, 22}


def qgc_loader_errors(doc: Any) -> list[str]:
    """QGroundControl's rules for loading a .plan, transcribed from its source
    (PlanMasterController::loadFromFile, JsonHelper::validateExternalQGCJsonFile,
    MissionController::_loadJsonMissionFileV2, MissionItem::load, SimpleMissionItem::load,
    GeoFenceController::load, QGCFencePolygon::loadFromJson, RallyPointController::load) and
    MAVSDK's importer (mission version 2). AMSLAltAboveTerrain is held to the strict rule (a
    double) that QGroundControl's newer validator applies."""
    errs: list[str] = []
    if not isinstance(doc, dict):
        return ["root is not an object"]
    _check_keys(doc, [("groundStation", "String", True)], "", errs)
    _check_keys(doc, [("fileType", "String", True), ("version", "Double", True)], "", errs)
    if doc.get("fileType") != "Plan":
        errs.append("fileType must be Plan")
    if doc.get("version") != 1:
        errs.append("version must be 1")
    top = [("mission", "Object", True), ("geoFence", "Object", True)]
    _check_keys(doc, [*top, ("rallyPoints", "Object", True)], "", errs)
    if errs:
        return errs
    m = doc["mission"]
    _check_keys(
        m,
        [
            ("plannedHomePosition", "Array", True),
            ("items", "Array", True),
            ("firmwareType", "Double", True),
            ("vehicleType", "Double", False),
            ("cruiseSpeed", "Double", False),
            ("hoverSpeed", "Double", False),
            ("globalPlanAltitudeMode", "Double", False),
        ],
        "mission",
        errs,
    )
    if m.get("version") != 2:
        errs.append("mission.version must be 2")
    _check_coordinate(m.get("plannedHomePosition"), 3, "mission.plannedHomePosition", errs)
    for i, it in enumerate(m.get("items", [])):
        w = f"mission.items[{i}]"
        if not isinstance(it, dict):
            errs.append(f"{w}: not an object")
            continue
        _check_keys(
            it,
            [
                ("type", "String", True),
                ("frame", "Double", True),
                ("command", "Double", True),
                ("params", "Array", True),
                ("autoContinue", "Bool", True),
                ("doJumpId", "Double", False),
            ],
            w,
            errs,
        )
        if it.get("type") != "SimpleItem":
            errs.append(f"{w}.type must be SimpleItem")
        params = it.get("params", [])
        if len(params) != 7:
            errs.append(f"{w}.params must contain 7 values")
        if any(_qgc_type(p) not in ("Double", "Null") for p in params[:4]):
            errs.append(f"{w}.params[0..3] must be double or null")
        alt_keys = ("AltitudeMode", "Altitude", "AMSLAltAboveTerrain")
        if it.get("command") in ALTITUDE_COMMANDS and any(k in it for k in alt_keys):
            _check_keys(it, [(k, "Double", True) for k in alt_keys], w, errs)
    f = doc["geoFence"]
    _check_keys(
        f,
        [
            ("version", "Double", True),
            ("circles", "Array", True),
            ("polygons", "Array", True),
            ("breachReturn", "Array", False),
        ],
        "geoFence",
        errs,
    )
    if f.get("version") != 2:
        errs.append("geoFence.version must be 2")
    for i, poly in enumerate(f.get("polygons", [])):
        w = f"geoFence.polygons[{i}]"
        rules = [("version", "Double", True), ("inclusion", "Bool", True)]
        _check_keys(poly, [*rules, ("fenceAction", "Double", True)], w, errs)
        if poly.get("version") != 1:
            errs.append(f"{w}.version must be 1")
        _check_keys(poly, [("polygon", "Array", True)], w, errs)
        for j, v in enumerate(poly.get("polygon", [])):
            _check_coordinate(v, 2, f"{w}.polygon[{j}]", errs)
    r = doc["rallyPoints"]
    _check_keys(r, [("version", "Double", True), ("points", "Array", True)], "rallyPoints", errs)
    if r.get("version") != 2:
        errs.append("rallyPoints.version must be 2")
    for j, v in enumerate(r.get("points", [])):
        _check_coordinate(v, 3, f"rallyPoints.points[{j}]", errs)
    return errs


@pytest.mark.parametrize("profile", PROFILES, ids=PROFILE_IDS)
def test_plan_passes_qgroundcontrol_loader_rules(tmp_path, plan, profile) -> None:
    m = M.build(plan, profile)
    doc = json.loads(qgc_plan.write(m, tmp_path / "m.plan").read_text())
    assert qgc_loader_errors(doc) == []
    mis = doc["mission"]
    assert mis["firmwareType"] == {"px4": 12, "ardupilot": 3}[profile.firmware]
    assert mis["vehicleType"] == {"multirotor": 2, "fixedwing": 1}[profile.vehicle]
    assert mis["cruiseSpeed"] == mis["hoverSpeed"] == 15.0
    assert mis["plannedHomePosition"] == [m.home_lat_deg, m.home_lon_deg, 584.0]
    skip = 1 if profile.firmware == "ardupilot" else 0  # home is plannedHomePosition, not an item
    assert len(mis["items"]) == len(m.items) - skip
    assert [i["doJumpId"] for i in mis["items"]] == list(range(1, len(mis["items"]) + 1))
    assert doc["geoFence"]["polygons"][0]["inclusion"] is True
    assert doc["geoFence"]["circles"] == [] and doc["rallyPoints"]["points"] == []


def test_loader_rules_catch_what_qgroundcontrol_refuses(tmp_path, plan) -> None:
    doc = qgc_plan.to_document(M.build(plan))
    broken = [
        lambda d: d.pop("geoFence"),
        lambda d: d.pop("groundStation"),
        lambda d: d.update(version=2),
        lambda d: d["mission"].pop("firmwareType"),
        lambda d: d["mission"]["items"][0]["params"].pop(),
        lambda d: d["mission"]["items"][0].update(autoContinue=1),
        lambda d: d["mission"]["items"][0].update(AMSLAltAboveTerrain=None),
        lambda d: d["mission"]["items"][1]["params"].__setitem__(0, "1"),
        lambda d: d["mission"]["plannedHomePosition"].pop(),
        lambda d: d["geoFence"]["polygons"][0].pop("inclusion"),
        lambda d: d["rallyPoints"].update(version=1.5),
    ]
    for k, breaker in enumerate(broken):
        d = json.loads(json.dumps(doc))
        breaker(d)
        assert qgc_loader_errors(d), f"breaker {k} not caught"


def test_reads_a_file_qgroundcontrol_saved() -> None:
    m = qgc_plan.read(DATA / "qgc_saved.plan")
    assert [it.command for it in m.items] == [22, 178, 16, 16, 16, 20]  # the survey expanded
    assert [it.seq for it in m.items] == list(range(6))
    assert [it.current for it in m.items] == [1, 0, 0, 0, 0, 0]
    assert math.isnan(m.items[0].param4)  # null yaw
    assert (m.items[0].lat_deg, m.items[0].lon_deg, m.items[0].alt_m) == (
        -35.3632621,
        149.1652374,
        30.0,
    )
    assert m.items[3].alt_m == 40.0 and m.items[4].lon_deg == 149.16622459888458
    assert (m.home_lat_deg, m.home_alt_m) == (-35.3632621, 584.0899658203125)
    assert m.cruise_speed_m_s == 6.5  # DO_CHANGE_SPEED wins over hoverSpeed
    assert m.profile.firmware == "px4" and m.profile.end_action == "rtl"
    assert len(m.geofence) == 4 and m.geofence[0] == (-35.36050123, 149.16102214)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda t: t[:-40], r"line \d+ column \d+: not valid JSON"),
        (lambda t: t.replace('"fileType": "Plan"', '"fileType": "Mission"'), "fileType"),
        (lambda t: t.replace('"version": 1\n}', '"version": 3\n}'), r"^.*m\.plan: version"),
        (lambda t: t.replace('"mission"', '"missions"'), "mission: missing"),
        (lambda t: t.replace('"type": "SimpleItem"', '"type": "Waypoint"', 1), r"items\[0\]\.type"),
        (lambda t: t.replace('"autoContinue": true', '"autoContinue": 1', 1), "autoContinue"),
        (lambda t: t.replace('"params": [', '"params": [1, ', 1),
         r"items\[0\]\.params: expected 7"),
        (lambda t: t.replace('"plannedHomePosition": [', '"plannedHomePosition": ["x", '),
         r"plannedHomePosition: expected \[lat, lon, alt\]"),
        (lambda t: t.replace("            584.0\n        ]", "            null\n        ]"),
         r"plannedHomePosition\[2\]: expected a number"),
    ],
)  # fmt: skip
def test_malformed_plan_names_file_and_key(tmp_path, plan, edit, message) -> None:
    path = tmp_path / "m.plan"
    qgc_plan.write(M.build(plan), path)
    path.write_text(edit(path.read_text()))
    with pytest.raises(InputError, match=message) as err:
        qgc_plan.read(path)
    assert str(path) in str(err.value)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("QGC WPL 120\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t3\t1\n", r"line 1: expected the header"),
        ("QGC WPL 110\n", "no rows"),
        ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t3\n", r"line 2: expected 12"),
        ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t3\t1\n\n1\t0\t3\tx\t0\t0\t0\t0\t1\t2\t3\t1\n",
         r"line 4: command is not an integer: 'x'"),
        ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\tzero\t1\t2\t3\t1\n",
         r"line 2: param4 is not a number"),
        ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t1\t2\t3\t1\n2\t0\t3\t16\t0\t0\t0\t0\t1\t2\t3\t1\n",
         r"line 3: seq is 2, expected 1"),
        ("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t95\t2\t3\t1\n", r"line 2: lat must be within"),
    ],
)  # fmt: skip
def test_malformed_waypoints_name_file_and_line(tmp_path, text, message) -> None:
    path = tmp_path / "bad.waypoints"
    path.write_text(text)
    with pytest.raises(InputError, match=message) as err:
        waypoints.read(path)
    assert str(path) in str(err.value)


def test_unreadable_files_are_input_errors(tmp_path) -> None:
    for mod, name in ((qgc_plan, "x.plan"), (waypoints, "x.waypoints")):
        with pytest.raises(InputError, match="cannot read"):
            mod.read(tmp_path / name)
    with pytest.raises(InputError, match="cannot read"):
        geojson.read(tmp_path / "x.geojson")
    with pytest.raises(InputError, match="cannot read"):
        kml.read(tmp_path)  # a directory
    with pytest.raises(InputError, match="unknown mission file extension"):
        formats.read(tmp_path / "x.txt")


# --------------------------------------------------------------------------- MAVSDK


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextmanager
def mavsdk_system(autopilot: str) -> Iterator[Any]:
    """A MAVSDK ground station connected on loopback to an autopilot: another MAVSDK instance
    (``generic``, which MAVSDK treats like PX4: no home item) or a pymavlink peer sending
    ArduPilot heartbeats (``ardupilot``)."""
    from mavsdk import ComponentType, Configuration, ConnectionResult, Mavsdk

    port = _free_udp_port()
    gcs = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    stop = threading.Event()
    peer = beat = None
    try:
        assert gcs.add_any_connection(f"udpin://127.0.0.1:{port}") == ConnectionResult.SUCCESS
        if autopilot == "generic":
            peer = Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT))
            assert peer.add_any_connection(f"udpout://127.0.0.1:{port}") == 0
        else:
            from pymavlink import mavutil

            link = mavutil.mavlink_connection(
                f"udpout:127.0.0.1:{port}", source_system=1, source_component=1
            )
            ml = mavutil.mavlink

            def heartbeats() -> None:
                while not stop.is_set():
                    link.mav.heartbeat_send(
                        ml.MAV_TYPE_QUADROTOR, ml.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 3
                    )
                    stop.wait(0.2)
                link.close()

            beat = threading.Thread(target=heartbeats, daemon=True)
            beat.start()
        system = gcs.first_autopilot(10.0)
        assert system is not None, "no autopilot heartbeat on loopback"
        yield system
    finally:
        stop.set()
        if beat is not None:
            beat.join()
        if peer is not None:
            peer.destroy()
        gcs.destroy()


def _mavsdk_matches(ours: M.MissionItem, theirs: Any) -> bool:
    def same(a: float, b: float) -> bool:
        return (math.isnan(a) and math.isnan(b)) or math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-6)

    return (
        (theirs.seq, theirs.frame, theirs.command) == (ours.seq, ours.frame, ours.command)
        and (theirs.current, theirs.autocontinue) == (ours.current, ours.autocontinue)
        and all(same(getattr(ours, p), getattr(theirs, p)) for p in ("param1", "param2",
                                                                       "param3", "param4"))
        and (theirs.x, theirs.y) == (ours.x_int, ours.y_int)
        and same(ours.alt_m, theirs.z)
        and theirs.mission_type == 0
    )  # fmt: skip


def test_mavsdk_imports_our_px4_plan_and_waypoints(tmp_path, plan) -> None:
    from mavsdk.plugins.mission_raw import MissionRaw

    m = M.build(plan, M.VehicleProfile("px4", "multirotor", "land"))
    plan_path = qgc_plan.write(m, tmp_path / "m.plan")
    wp_path = waypoints.write(m, tmp_path / "m.waypoints")
    with mavsdk_system("generic") as system:
        importer = MissionRaw(system)
        data = importer.import_qgroundcontrol_mission(str(plan_path))
        theirs = data.mission_items
        assert len(theirs) == len(m.items)
        for ours, it in zip(m.items, theirs, strict=True):
            assert _mavsdk_matches(ours, it), f"\n ours   {ours}\n mavsdk {it}"
        fence = [(it.x, it.y) for it in data.geofence_items]
        assert fence == [(round(a * 1e7), round(b * 1e7)) for a, b in m.geofence]
        assert {it.command for it in data.geofence_items} == {5001}  # inclusion vertices
        assert {it.param1 for it in data.geofence_items} == {4.0}  # vertex count
        assert data.rally_items == []
        # its Mission Planner importer keeps every row: home row first, then our items
        rows = importer.import_mission_planner_mission(str(wp_path)).mission_items
        assert len(rows) == len(m.items) + 1
        assert (rows[0].command, rows[0].x, rows[0].y) == (16, m.items[0].x_int, m.items[0].y_int)
        for ours, it in zip(m.items, rows[1:], strict=True):
            shifted = replace(ours, seq=ours.seq + 1, current=0)
            assert _mavsdk_matches(shifted, it), f"\n ours   {shifted}\n mavsdk {it}"
        # and it reads the QGroundControl-saved fixture as our reader does
        saved = qgc_plan.read(DATA / "qgc_saved.plan")
        theirs = importer.import_qgroundcontrol_mission(str(DATA / "qgc_saved.plan"))
        for ours, it in zip(saved.items, theirs.mission_items, strict=True):
            assert _mavsdk_matches(ours, it), f"\n ours   {ours}\n mavsdk {it}"


def test_mavsdk_imports_our_ardupilot_plan_with_home_first(tmp_path, plan) -> None:
    from mavsdk import Autopilot
    from mavsdk.plugins.mission_raw import MissionRaw

    m = M.build(plan, M.VehicleProfile("ardupilot", "multirotor", "rtl"))
    path = qgc_plan.write(m, tmp_path / "m.plan")
    with mavsdk_system("ardupilot") as system:
        assert system.autopilot_type() == Autopilot.ARDUPILOT
        theirs = MissionRaw(system).import_qgroundcontrol_mission(str(path)).mission_items
    assert len(theirs) == len(m.items)
    # MAVSDK rebuilds home from plannedHomePosition as GLOBAL_INT (same meaning as our GLOBAL)
    # and flags the first item of the file as current, where Mission Planner flags home.
    home, first = theirs[0], theirs[1]
    assert (home.seq, home.frame, home.command, home.current) == (0, 5, 16, 0)
    assert (home.x, home.y, home.z) == (m.items[0].x_int, m.items[0].y_int, 584.0)
    assert first.current == 1
    for ours, it in zip(m.items[1:], theirs[1:], strict=True):
        expect = replace(ours, current=int(ours.seq == 1))
        assert _mavsdk_matches(expect, it), f"\n ours   {expect}\n mavsdk {it}"


# --------------------------------------------------------------------------- GeoJSON, KML


def test_geojson_layers(tmp_path, plan) -> None:
    m = M.build(plan)
    doc = json.loads(geojson.write(m, tmp_path / "m.geojson", plan=plan).read_text())
    assert doc["type"] == "FeatureCollection"
    by_kind: dict[str, list] = {}
    for f in doc["features"]:
        assert f["type"] == "Feature"
        by_kind.setdefault(f["properties"]["kind"], []).append(f)
    sensors = {f["properties"]["id"]: f for f in by_kind["sensor"]}
    disks = {f["properties"]["id"]: f for f in by_kind["disk"]}
    assert set(sensors) == set(disks) == {"n1", "n2", "n3", "n4"}
    assert {s for s, f in sensors.items() if f["properties"]["visited"]} == set(plan.visited)
    assert sensors["n4"]["properties"]["entry_distance_m"] is None
    frame = plan.scenario.frame()
    for s in plan.scenario.sensors:
        lon, lat = sensors[s.id]["geometry"]["coordinates"]
        x, y = frame.to_enu(lat, lon)
        assert (float(x), float(y)) == pytest.approx((s.x_m, s.y_m), abs=1e-6)
        ring = np.array(disks[s.id]["geometry"]["coordinates"][0])
        assert (ring[0] == ring[-1]).all() and len(ring) > 30
        _, _, d = GEOD.inv(np.full(len(ring), lon), np.full(len(ring), lat), ring[:, 0], ring[:, 1])
        assert np.abs(d - s.radius_m).max() < 1e-6
        area2 = np.sum(ring[:-1, 0] * ring[1:, 1] - ring[1:, 0] * ring[:-1, 1])
        assert area2 > 0  # counter-clockwise (RFC 7946 right-hand rule)
        assert disks[s.id]["properties"]["visited"] == (s.id in plan.visited)
    (path,) = by_kind["planned_path"]
    coords = np.array(path["geometry"]["coordinates"])
    assert path["geometry"]["type"] == "LineString" and len(coords) == len(plan.waypoints_m)
    x, y = frame.to_enu(coords[:, 1], coords[:, 0])
    assert np.allclose(np.column_stack([x, y]), plan.waypoints_m, atol=1e-6)
    assert path["properties"]["k"] == plan.k and path["properties"]["visited"] == list(plan.visited)
    assert path["properties"]["length_m"] == pytest.approx(plan.length_m, rel=1e-5)
    assert len(by_kind["mission_item"]) == len(m.items)
    assert len(by_kind["geofence"]) == 1 and len(by_kind["home"]) == 1


def test_kml_layers(tmp_path, plan) -> None:
    m = M.build(plan, M.VehicleProfile("ardupilot"))
    root = ET.parse(kml.write(m, tmp_path / "m.kml", plan=plan)).getroot()
    assert root.tag == f"{KML}kml"
    folders = {f.findtext(f"{KML}name"): f for f in root.iter(f"{KML}Folder")}
    assert set(folders) == {
        f"Sensors ({plan.k} of 4 visited)",
        "Communication disks",
        "Planned path",
        "Geofence",
        "Mission items",
    }
    sensors = folders[f"Sensors ({plan.k} of 4 visited)"].findall(f"{KML}Placemark")
    styles = {p.findtext(f"{KML}name"): p.findtext(f"{KML}styleUrl") for p in sensors}
    assert styles == {
        f"SN {s}": "#visited" if s in plan.visited else "#missed" for s in ("n1", "n2", "n3", "n4")
    }
    for pm in folders["Communication disks"].findall(f"{KML}Placemark"):
        ring = pm.findtext(f".//{KML}LinearRing/{KML}coordinates").split()
        assert ring[0] == ring[-1] and len(ring) == 73
    line = folders["Planned path"].find(f".//{KML}LineString")
    assert line.findtext(f"{KML}altitudeMode") == "relativeToGround"
    pts = np.array(
        [[float(v) for v in p.split(",")] for p in line.findtext(f"{KML}coordinates").split()]
    )
    assert np.allclose(pts[:, :2], m.path_deg[:, ::-1], atol=1e-12)  # lon,lat order
    assert (pts[:, 2] == 45.0).all()  # at H above ground (the landing is at the end point)
    assert len(folders["Mission items"].findall(f"{KML}Placemark")) == len(m.items)
    assert "Style" in {el.tag.removeprefix(KML) for el in root.find(f"{KML}Document")}


@pytest.mark.parametrize(
    ("name", "text", "message"),
    [
        ("a.geojson", '{"type": "Feature"}', "FeatureCollection"),
        ("b.geojson", '{"type": "FeatureCollection", "features": []}', "mavplan.profile"),
        ("c.geojson", '{"type": "FeatureCollection",\n "features": [}', r"line 2 column"),
        ("d.kml", "<kml xmlns='http://www.opengis.net/kml/2.2'><Document>\n<name>x</Document></kml>",
         r"line 2 column \d+: not valid XML"),
        ("e.kml", "<kml xmlns='http://www.opengis.net/kml/2.2'><Document/></kml>",
         "not a mission written by mavplan"),
    ],
)  # fmt: skip
def test_malformed_geojson_and_kml(tmp_path, name, text, message) -> None:
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(InputError, match=message) as err:
        formats.read(path)
    assert str(path) in str(err.value)


# --------------------------------------------------------------------------- command line


def test_cli_export_writes_each_format(tmp_path, plan, capsys) -> None:
    from mavplan.cli import main

    plan.save(tmp_path / "plan.json")
    for fmt, ext in formats.EXTENSIONS.items():
        argv = ["export", str(tmp_path / "plan.json"), "--format", fmt, "--firmware", "ardupilot"]
        assert main([*argv, "--end-action", "rtl", "--acceptance-radius-m", "3"]) == 0
        path = tmp_path / f"mission{ext}"
        back = waypoints.read(path) if fmt == "waypoints" else formats.read(path)
        want = M.build(plan, M.VehicleProfile("ardupilot", "multirotor", "rtl", 3.0))
        assert_same_mission(want, back, fence=fmt != "waypoints")
    out = tmp_path / "elsewhere" / "x.plan"
    assert main(["export", str(tmp_path / "plan.json"), "--format", "plan", "-o", str(out)]) == 0
    assert qgc_plan.read(out).profile.firmware == "px4"
    assert main(["export", str(tmp_path / "plan.json"), "--format", "kml", "-o", str(out)]) == 2
    assert "must end in .kml" in capsys.readouterr().err


def test_a_plan_for_a_mission_or_a_mission_for_a_plan_names_the_file_to_give(
    tmp_path, plan, capsys
) -> None:
    from mavplan.cli import main

    plan.save(tmp_path / "plan.json")
    formats.write(M.build(plan, M.VehicleProfile()), tmp_path / "mission.plan")
    pj, mp, url = str(tmp_path / "plan.json"), str(tmp_path / "mission.plan"), "udpin://0.0.0.0:1"
    mission = tmp_path / "mission"
    for argv in (["upload", pj, "--connect", url], ["fly", pj, "--plan", pj, "--connect", url]):
        assert main(argv) == 2  # refused before connecting
        err = capsys.readouterr().err
        assert err == (
            f"mavplan: error: {pj}: a plan (plan.json of 'mavplan plan'), not a mission: use the "
            f"mission written beside it, {mission}.plan (or {mission}.waypoints)\n"
        )
    for argv in (["export", mp, "--format", "kml"], ["fly", mp, "--plan", mp, "--connect", url]):
        assert main(argv) == 2
        assert capsys.readouterr().err == (
            f"mavplan: error: {mp}: a mission file, not a plan: give the plan.json that "
            "'mavplan plan' wrote beside it\n"
        )
    assert not (tmp_path / "mission.kml").exists()


def test_cli_plan_writes_the_four_mission_files(tmp_path, capsys) -> None:
    pytest.importorskip("mavplan.plots")  # plan.png comes from the plotting module
    from mavplan.cli import main
    from mavplan.scenario import save

    sc = from_dict(
        {
            "name": "cli",
            "uav": {"start_m": [0, 0], "end_m": [1500, 0], "v_max_m_s": 15, "flight_time_s": 130},
            "defaults": {"radius_m": 80},
            "sensors": [{"id": str(i), "x_m": 300.0 * i, "y_m": 150.0 * (-1) ** i}
                        for i in range(1, 5)],
        }
    )  # fmt: skip
    save(sc, tmp_path / "sc.yaml")
    out = tmp_path / "out"
    argv = ["plan", str(tmp_path / "sc.yaml"), "-o", str(out), "--firmware", "ardupilot"]
    assert main([*argv, "--margin-m", "12"]) == 0
    text = capsys.readouterr().out
    assert "margin     12 m" in text and "mission.kml" in text
    for ext in formats.EXTENSIONS.values():
        assert (out / f"mission{ext}").is_file()
    from mavplan.planning import load_plan

    p = load_plan(out / "plan.json")
    m = qgc_plan.read(out / "mission.plan")
    assert m.profile.firmware == "ardupilot" and m.items[0].frame == M.MAV_FRAME_GLOBAL
    assert_same_items(M.build(p, m.profile).items, m.items)


# --------------------------------------------------------------------------- turn-aware plans


@pytest.fixture(scope="module")
def curved(plan):
    """The fixture's scenario planned with a 60 m turn radius."""
    from mavplan import planning

    sc = plan.scenario
    return planning.plan(replace(sc, uav=replace(sc.uav, turn_radius_m=60.0)), "greedy")


@pytest.mark.parametrize("profile", PROFILES, ids=PROFILE_IDS)
@pytest.mark.parametrize("fmt", ["plan", "waypoints", "geojson", "kml"])
def test_each_format_carries_the_curve_of_a_turn_aware_plan(tmp_path, curved, profile, fmt):
    from pymavlink import mavwp

    from mavplan import geometry

    m = M.build(curved, profile)
    path = formats.write(m, tmp_path / f"mission{formats.EXTENSIONS[fmt]}", plan=curved)
    if fmt == "waypoints":
        back = waypoints.read(path, profile.firmware, profile.vehicle)
        loader = mavwp.MAVWPLoader()  # a third-party reader sees the same positions
        loader.load(str(path))
        theirs = [(w.x, w.y) for w in map(loader.wp, range(loader.count())) if w.frame == 3]
        theirs = [p for k, p in enumerate(theirs) if k == 0 or p != theirs[k - 1]]
        assert np.allclose(theirs, [(it.lat_deg, it.lon_deg) for it in m.path_items], atol=1e-8)
    else:
        back = formats.read(path)
    assert_same_mission(m, back, fence=fmt != "waypoints")
    # every file holds the mission's heading, from home to the first waypoint: the start
    # pose's, up to the first chord's tenths of a degree
    assert back.start_heading_deg == pytest.approx(m.start_heading_deg, abs=1e-3)
    assert back.start_heading_deg == pytest.approx(M.compass_deg(curved.poses[0, 2]), abs=0.5)
    frame = curved.scenario.frame()
    x, y = frame.to_enu(*back.path_deg.T)
    xy = np.column_stack([x, y])
    dense = geometry.sample_curve(curved.curve, math.radians(0.5))
    points, labels = M.path_points(curved)
    if profile.vehicle == "fixedwing":  # no leg under FIXED_WING_MIN_LEG_M, lands beyond qF
        points = M._spaced(points, labels, M.FIXED_WING_MIN_LEG_M)[0]
        if profile.end_action == "land":
            xy = xy[:-1]
    if profile.vehicle == "fixedwing":  # the climb-out along the start heading, through q0
        uav = curved.scenario.uav
        back_m = M.climb_out_m(profile, uav.altitude_m, uav.v_max_m_s)
        assert np.hypot(*(xy[0] - curved.scenario.start)) == pytest.approx(back_m, abs=0.01)
        heading = np.arctan2(*(curved.scenario.start - xy[0])[::-1]) - curved.poses[0, 2]
        assert math.remainder(heading, 2 * math.pi) == pytest.approx(0, abs=1e-4)
        xy, points = xy[1:], points[1:]
    assert geometry.polyline_distances(dense, xy).max() <= 0.01  # every point on the curve
    assert len(xy) == len(points)
    if profile.vehicle == "multirotor":  # the arcs, not only the poses
        assert len(xy) > len(curved.poses)
    lat, lon = frame.to_geodetic(dense[:, 0], dense[:, 1])
    fence = np.array(m.geofence)
    assert (fence.min(axis=0) < np.column_stack([lat, lon]).min(axis=0)).all()
    assert (fence.max(axis=0) > np.column_stack([lat, lon]).max(axis=0)).all()


def test_a_polyline_plan_builds_the_mission_it_always_did(plan):
    """rho = 0: the items are the plan's vertices as they are, home at q0."""
    m = M.build(plan, M.VehicleProfile("ardupilot", "fixedwing", "loiter"))
    x, y = plan.scenario.frame().to_enu(*m.path_deg.T)
    assert np.allclose(np.column_stack([x, y]), plan.waypoints_m, atol=1e-6)
    assert [m.home_lat_deg, m.home_lon_deg] == m.path_deg[0].tolist()
    dx, dy = plan.waypoints_m[1] - plan.waypoints_m[0]  # the heading: along the first leg
    assert m.start_heading_deg == pytest.approx(M.compass_deg(math.atan2(dy, dx)), abs=0.05)
