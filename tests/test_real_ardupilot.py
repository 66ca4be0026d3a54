"""Real ArduCopter and ArduPlane SITL (issue 11): our MAVSDK code flies them, and every way they
were found to differ from the built-in ArduPilot vehicle (mavplan.sim) is checked on both sides.

Each airframe has one module-scoped session per side: ``builtin`` (the built-in vehicle, always
run) and ``real`` (the SITL build from MAVPLAN_SITL_DIR, marked ``sitl``, skipped with the
harness's reason when it is unset). A session boots the vehicle, tries to take off before its
EKF has a position (ArduCopter), flies a planned mission with ``vehicle.fly``, then uploads the
mission files with the CLI and a probe mission of awkward values, and records what the vehicle
answered; the tests assert on those records, the same assertions for both sides.

Differences checked (real ArduPilot 4.7 SITL is the reference; the built-in one was changed to
match): what a download hands back per item (``PROBE``: params dropped or cut to whole
numbers, DO items in frame 0 without position, MISSION and _INT frames normalised, altitude in
whole cm, current 0, autocontinue 1); home at seq 0; the current item (0) and
MISSION_CURRENT.total (without home) after an upload; missions refused while booting
(MAV_STATE_BOOT); parameter names and types (INT vs REAL); positions at 0,0 before the EKF
origin; ArduCopter arming on the EKF origin and refusing GUIDED until the absolute position;
after the last item (ArduCopter lands and disarms, ArduPlane loiters); arming in RTL (MAVSDK
switches to ArduCopter's BRAKE, which refuses it by name, or ArduPlane's LOITER, which arms).
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import math
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import sitl
from mavplan import cli, flightlog, formats, mission, planning, report, vehicle
from mavplan.atmosphere import eas2tas, isa
from mavplan.errors import UploadError
from mavplan.geodesy import Origin
from mavplan.scenario import random_scenario
from mavplan.sim import SimVehicle, free_udp_port
from mavplan.vehicle import flight
from mavplan.vehicle.link import Link
from mavplan.vehicle.upload import RawItem

HOME = Origin(-35.363261, 149.165230, 584.0)
SPEEDUP = {"arducopter": 20.0, "arduplane": 10.0}
"""Real SITL speed-ups, measured on 2 shared cores (load 15): the copter session took 87 s at 10,
73 s at 20 (it keeps up at about 8x); the plane's 46 s at 10 and 75 s at 20 (it fell behind)."""
BUILTIN_SPEEDUP = {"arducopter": 25.0, "arduplane": 20.0}
"""Built-in vehicle speed-ups: ArduCopter disarms 10 simulated s after arming on the ground,
so at 25 our take-off has 0.4 wall s to follow the arming; the plane's log keeps 5 samples per
simulated second at 20 (the vehicle sends at most 100 messages a wall second)."""
BUILTIN_BOOT_S = 50.0
"""Simulated boot of the built-in vehicle: origin at 22 s, position at 50 s, so there is about
a wall second to arm before the position, as on the real one."""
SESSION_TIMEOUT_S = 400.0
"""Wall seconds a vehicle lives (sessions take under 100)."""
COPTER_V_MAX_M_S = 12.0
PLANE_V_MAX_M_S = 20.0
MAV_CMD_REQUEST_MESSAGE = 512
MSG_MISSION_CURRENT = 42
SIDES = ["builtin", pytest.param("real", marks=pytest.mark.sitl)]

# (command, frame, params, x, y, z) uploaded after home -> (frame, params, z) handed back.
# x/y come back unchanged for commands with a location and as 0 for the others.
WP, LOITER, LAND, TAKEOFF, RTL, SPEED = 16, 17, 21, 22, 20, 178
_X, _Y = -353622610, 1491652300
PROBE_UP = [
    (TAKEOFF, 3, (12.7, 0, 0, 0), _X, _Y, 15.0),
    (SPEED, 2, (1, 12.5, -1, 0), 0, 0, 0.0),
    (WP, 3, (2.7, 300.0, 3.5, 7), _X, _Y, 15.0),
    (WP, 6, (0, 5, 0, 0), _X, _Y, 15.257),
    (WP, 2, (0, 0, 0, 0), _X, _Y, 15.0),
    (LOITER, 3, (0, 0, -80.6, 0), _X, _Y, 15.0),
    (LAND, 3, (3.9, 0, 0, 0), _X, _Y, 0.0),
    (LAND, 3, (0, 0, 0, -2), _X, _Y, 0.0),
    (RTL, 2, (0, 0, 0, 0), 0, 0, 0.0),
    (SPEED, 3, (0, 5, 0, 0), 5, 6, 7.0),
]
_COMMON_BACK = [
    (3, (12.0, 0, 0, 0), 15.0),
    (0, (1, 12.5, -1, 0), 0.0),
    None,  # the waypoints with param2 set: per vehicle, below
    None,
    (0, (0, 0, 0, 0), 15.0),
    (3, (0, 0, -80.0, 0), 15.0),
    (3, (3.0, 0, 0, 1.0), 0.0),
    (3, (0, 0, 0, -1.0), 0.0),
    (0, (0, 0, 0, 0), 0.0),
    (0, (0, 5.0, 0, 0), 0.0),
]
PROBE_BACK = {
    "arducopter": [
        *_COMMON_BACK[:2], (3, (2.0, 0, 0, 0), 15.0), (3, (0, 0, 0, 0), 15.25), *_COMMON_BACK[4:]
    ],
    "arduplane": [
        *_COMMON_BACK[:2], (3, (0, 255.0, 3.0, 0), 15.0), (3, (0, 5.0, 0, 0), 15.25),
        *_COMMON_BACK[4:],
    ],
}  # fmt: skip
PARAM_TYPES = {
    "arducopter": {
        "WPNAV_SPEED": "REAL",
        "WPNAV_RADIUS": "REAL",
        "WPNAV_ACCEL": "REAL",
        "LAND_SPEED": "INT",
        "LAND_ALT_LOW": "INT",
        "RTL_ALT": "INT",
        "RTL_SPEED": "INT",
        "DISARM_DELAY": "INT",
        "MAV_SYSID": "INT",
        "MAV1_POSITION": "INT",  # SR0_POSITION before 4.7
    },
    "arduplane": {
        "AIRSPEED_CRUISE": "REAL",
        "AIRSPEED_MAX": "INT",
        "AIRSPEED_MIN": "INT",
        "ROLL_LIMIT_DEG": "REAL",
        "WP_RADIUS": "INT",
        "WP_LOITER_RAD": "INT",
        "TKOFF_ALT": "INT",
        "TKOFF_OPTIONS": "INT",
        "LAND_DISARMDELAY": "INT",
        "RTL_ALTITUDE": "REAL",
        "MAV_SYSID": "INT",
    },
}


# =================================================================== scenarios


def copter_plan():
    """15 sensors in a 1.2 km square, r = 120 m, H = 30 m, 12 m/s for 220 s (2.3 km, K = 11)."""
    sc = random_scenario(
        15, 1200.0, 3, v_max_m_s=COPTER_V_MAX_M_S, flight_time_s=220.0, radius_m=120.0,
        altitude_m=30.0,
    )  # fmt: skip
    return planning.plan(dataclasses.replace(sc, origin=HOME), "greedy", margin_m=10.0)


def plane_plan():
    """10 sensors in a 1.8 km square, r = 250 m (wide for a plane's turns), H = 60 m, 20 m/s
    for 250 s (3.7 km, K = 10), planned 30 m inside the disks."""
    sc = random_scenario(
        10, 1800.0, 0, v_max_m_s=PLANE_V_MAX_M_S, flight_time_s=250.0, radius_m=250.0,
        altitude_m=60.0,
    )  # fmt: skip
    return planning.plan(dataclasses.replace(sc, origin=HOME), "greedy", margin_m=30.0)


# =================================================================== one session per vehicle


@contextlib.contextmanager
def started(name: str, side: str, m: mission.Mission, heading_deg: float):
    """The vehicle ``name`` at ``m``'s home, fresh from power-on: yields its MAVSDK URL. It is
    stopped after SESSION_TIMEOUT_S, so a flight that never ends fails on the lost link instead
    of hanging the suite."""
    home = (m.home_lat_deg, m.home_lon_deg, m.home_alt_m)
    if side == "real":
        with (
            sitl.autopilot(
                name, home, speedup=SPEEDUP[name], heading_deg=heading_deg, ready=False
            ) as ap,
            _watchdog(ap.stop),
        ):
            yield ap.url
        return
    port = free_udp_port()
    kind = "fixedwing" if name == "arduplane" else "multirotor"
    with (
        SimVehicle(
            autopilot="ardupilot",
            vehicle=kind,
            url=f"udpout://127.0.0.1:{port}",
            home=home,
            speedup=BUILTIN_SPEEDUP[name],
            boot_s=BUILTIN_BOOT_S,
        ) as sim,
        _watchdog(sim.stop),
    ):
        yield f"udpin://127.0.0.1:{port}"


@contextlib.contextmanager
def _watchdog(stop):
    timer = threading.Timer(SESSION_TIMEOUT_S, stop)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()


async def _mission_current(link: Link) -> tuple[int, int, int]:
    """(seq, total, mission_state) of MISSION_CURRENT, asked for until one comes."""
    import json

    stream = link.mavlink_direct.subscribe_message("MISSION_CURRENT")
    nxt = asyncio.ensure_future(anext(stream))
    try:
        for _ in range(20):
            assert (
                await flight.command_long(link, MAV_CMD_REQUEST_MESSAGE, MSG_MISSION_CURRENT) == 0
            )
            done, _ = await asyncio.wait({nxt}, timeout=0.5)
            if done:
                m = json.loads(nxt.result().fields_json)
                return m["seq"], m["total"], m["mission_state"]
        raise AssertionError("no MISSION_CURRENT")
    finally:
        nxt.cancel()
        await stream.aclose()


async def _param_type(link: Link, name: str) -> str | None:
    """ "REAL" or "INT" as the vehicle reports ``name``'s type, None when it has no such one."""
    from mavsdk.plugins.param import ParamError

    try:
        await link.param.get_param_float(name)
        return "REAL"
    except ParamError as exc:
        if exc.result.name != "WRONG_TYPE":
            return None
    await link.param.get_param_int(name)
    return "INT"


async def _early(url: str) -> dict:
    """ArduCopter from power-on: arm as soon as it lets us, then ask for a take-off."""
    from mavsdk.plugins.action import ActionError

    out: dict = {"texts": []}
    async with Link(url, 30.0) as link:

        async def texts() -> None:
            async for t in link.telemetry.subscribe_status_text():
                out["texts"].append((t.type.name, t.text))

        async def flags() -> None:
            async for f in flight.ekf_flags(link):
                out["flags"] = f

        tasks = [asyncio.create_task(texts()), asyncio.create_task(flags())]
        try:
            await flight.first(
                link.telemetry.subscribe_health(), lambda h: h.is_home_position_ok, 60, "home"
            )
            for _ in range(300):  # at most a minute
                with contextlib.suppress(ActionError):
                    await link.action.arm()
                    break
                await asyncio.sleep(0.2)
            else:
                raise AssertionError("never armed")
            out["flags_at_arm"] = out.get("flags")
            try:
                await link.action.set_takeoff_altitude(10.0)
                await link.action.takeoff()
                out["takeoff"] = "accepted"
            except ActionError as exc:
                out["takeoff"] = exc.result.name
            out["flags_after_takeoff"] = out.get("flags")
            await asyncio.sleep(0.5)  # the status text follows the refusal
            await link.action.disarm()
        finally:
            for t in tasks:
                t.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
    return out


async def _probe(url: str, name: str) -> dict:
    """Parameter types, and the round trip of the probe mission (on the ground)."""
    from mavsdk.plugins.mission_raw import MissionItem

    out: dict = {}
    async with Link(url, 30.0) as link:
        await flight.first(
            link.telemetry.subscribe_health(), lambda h: h.is_home_position_ok, 60, "home"
        )
        out["types"] = {p: await _param_type(link, p) for p in PARAM_TYPES[name]}
        items = [(WP, 0, (0, 0, 0, 0), 0, 0, 0.0), *PROBE_UP]
        wire = [
            MissionItem(seq, f, c, int(seq == 0), 1, *p, x, y, z, 0)
            for seq, (c, f, p, x, y, z) in enumerate(items)
        ]
        await link.mission_raw.upload_mission(wire)
        got = await link.mission_raw.download_mission()
        out["probe"] = [RawItem.from_mavsdk(g) for g in got]
        out["probe_current"] = [(g.current, g.autocontinue) for g in got]
        out["current_after_upload"] = await _mission_current(link)
    return out


SET_BY_UPLOAD = {
    "arducopter": ("WPNAV_SPEED", "WPNAV_RADIUS"),
    "arduplane": ("AIRSPEED_MAX", "AIRSPEED_CRUISE", "TKOFF_OPTIONS"),
}
"""The parameters an upload sets on each airframe (speed cap, acceptance radius, take-off)."""


async def _values(url: str, names: tuple[str, ...]) -> dict[str, float]:
    """The parameters ``names`` as the vehicle reports them."""
    async with Link(url, 30.0) as link:
        return {
            n: await link.param.get_param_float(n)
            if await _param_type(link, n) == "REAL"
            else float(await link.param.get_param_int(n))
            for n in names
        }


def _upload_of_a_px4_mission(url: str, name: str, plan, profile: mission.VehicleProfile) -> dict:
    """``vehicle.upload`` of the plan's PX4 mission: its refusal, and the parameters an upload
    sets as read before and after it."""
    before = asyncio.run(_values(url, SET_BY_UPLOAD[name]))
    try:
        vehicle.upload(mission.build(plan, dataclasses.replace(profile, firmware="px4")), url)
        refusal = None
    except UploadError as exc:
        refusal = str(exc)
    after = asyncio.run(_values(url, SET_BY_UPLOAD[name]))
    return {"refusal": refusal, "before": before, "after": after}


RTL_MODE = {"arducopter": 6, "arduplane": 11}
"""ArduPilot's custom mode number of RTL."""


async def _arm_in_rtl(url: str, name: str) -> str:
    """MAVSDK's arm() on the landed vehicle in RTL, tried for 5 s: "armed" (disarmed again at
    once) or its last result. It first switches an ArduPilot in AUTO, RTL or LAND to its
    "Hold" (ArduCopter BRAKE, ArduPlane LOITER); where that switch failed, it answered twice
    and MAVSDK 4.1 aborted the process (std::future_error). The vehicle is left in mode 0
    (ArduCopter STABILIZE, ArduPlane MANUAL), where it booted."""
    from mavsdk.plugins.action import ActionError
    from mavsdk.plugins.telemetry import FlightMode

    async with Link(url, 30.0) as link:
        await flight.wait_for_ekf_position(link)  # RTL requires it
        assert await flight.command_long(link, flight.MAV_CMD_DO_SET_MODE, 1, RTL_MODE[name]) == 0
        rtl = link.telemetry.subscribe_flight_mode()
        await flight.first(rtl, lambda m: m == FlightMode.RETURN_TO_LAUNCH, 10.0, "RTL")
        try:
            for _ in range(5):  # real ArduPlane refused the arming sent with its switch to LOITER
                try:
                    await link.action.arm()
                    await link.action.disarm()
                    return "armed"
                except ActionError as exc:
                    refused = exc.result.name
                await asyncio.sleep(1.0)
            return refused
        finally:
            assert await flight.command_long(link, flight.MAV_CMD_DO_SET_MODE, 1, 0) == 0


async def _after_flight(url: str) -> dict:
    """The vehicle's current item and arming state (from its heartbeat) once the flight ended."""
    import json

    async with Link(url, 30.0) as link:
        target = await link.system.get_system_id()
        heartbeat = await flight.first(
            link.mavlink_direct.subscribe_message("HEARTBEAT"),
            lambda m: m.system_id == target,
            10.0,
            "a heartbeat",
        )
        out = {
            "current_after_flight": await _mission_current(link),
            "armed_after_flight": bool(json.loads(heartbeat.fields_json)["base_mode"] & 128),
        }
        if link.vehicle == "multirotor":  # landed in AUTO: would a second flight arm?
            await flight.arm(link, 10.0)
            await link.action.disarm()
            out["armed_again"] = True
        return out


def _session(name: str, side: str, plan, profile: mission.VehicleProfile, d: Path) -> dict:
    m = mission.build(plan, profile)
    plan.save(d / "plan.json")
    formats.write(m, d / "mission.plan", plan)
    formats.write(m, d / "mission.waypoints", plan)
    out: dict = {"plan": plan, "mission": m, "dir": d}
    t0 = time.monotonic()
    with started(name, side, m, m.start_heading_deg) as url:  # take off towards the first leg
        if name == "arducopter":
            out["early"] = asyncio.run(_early(url))
        out |= asyncio.run(_probe(url, name))
        out["px4_mission"] = _upload_of_a_px4_mission(url, name, plan, profile)
        out["arm_in_rtl"] = asyncio.run(_arm_in_rtl(url, name))
        t1 = time.monotonic()
        out["result"] = vehicle.fly(m, plan, url, d / "flight.jsonl")
        out["fly_wall_s"] = time.monotonic() - t1
        out |= asyncio.run(_after_flight(url))
        out["cli"] = [
            cli.main(["upload", str(d / f), "--connect", url])
            for f in ("mission.plan", "mission.waypoints")
        ]
    out["session_wall_s"] = time.monotonic() - t0
    out["report"] = report.analyse(flightlog.read_flight(d / "flight.jsonl"), plan)
    return out


@pytest.fixture(scope="module", params=SIDES)
def copter(request, tmp_path_factory):
    d = tmp_path_factory.mktemp(f"arducopter-{request.param}")
    profile = mission.VehicleProfile(firmware="ardupilot")
    return _session("arducopter", request.param, copter_plan(), profile, d)


@pytest.fixture(scope="module", params=SIDES)
def plane(request, tmp_path_factory):
    d = tmp_path_factory.mktemp(f"arduplane-{request.param}")
    profile = mission.VehicleProfile(firmware="ardupilot", vehicle="fixedwing", end_action="loiter")
    return _session("arduplane", request.param, plane_plan(), profile, d)


def _numbers(name: str, s: dict) -> str:
    """The measured numbers of a session, for ``pytest -s``."""
    r = s["report"]
    return (
        f"{name}: K {r['k_flown']}/{r['k_planned']}, top {r['max_ground_speed_m_s']:.2f} m/s, "
        f"flight {r['flight_time_s']:.0f} s (vehicle), fly {s['fly_wall_s']:.0f} s of "
        f"{s['session_wall_s']:.0f} s wall"
    )


# =================================================================== ArduCopter


def test_arducopter_arms_on_its_ekf_origin_but_refuses_guided_until_the_position(copter):
    early = copter["early"]
    assert not flight.has_position(early["flags_at_arm"])
    assert not flight.has_position(early["flags_after_takeoff"])
    assert early["takeoff"] == "FAILED"
    assert ("WARNING", "Mode change to GUIDED failed: requires position") in early["texts"]


def test_arducopter_refuses_to_arm_in_the_brake_mode_mavsdk_takes_it_to_from_rtl(copter):
    assert copter["arm_in_rtl"] == "FAILED"  # "Arm: BRAKE mode not armable"


def test_arducopter_left_in_auto_by_its_flight_arms_again_for_the_next(copter):
    assert copter["armed_again"]  # flight.arm switches it to GUIDED: BRAKE would refuse


def test_arducopter_flight_collects_every_planned_sensor_within_v_max(copter):
    r, result = copter["report"], copter["result"]
    print(_numbers("arducopter", copter))
    assert result.end == "landed"
    assert r["k_flown"] == r["k_planned"] == copter["plan"].k
    assert r["missed"] == []
    assert r["max_ground_speed_m_s"] <= 1.05 * COPTER_V_MAX_M_S
    assert r["flown_length_m"] < 1.5 * r["planned_length_m"]  # no sample before the origin


def test_arducopter_speed_cap_and_acceptance_radius_are_set_and_read_back(copter):
    up = copter["result"].upload
    assert [(p.name, p.value) for p in up.speed.params] == [("WPNAV_SPEED", 1200.0)]
    assert up.speed.effective_m_s == COPTER_V_MAX_M_S and up.warning is None
    assert up.notes == (
        "ArduCopter keeps no acceptance radius per waypoint: 5 m set as WPNAV_RADIUS = 500 cm "
        "for all of them",
    )


def test_arducopter_lands_disarms_and_rewinds_its_mission(copter):
    n = len(copter["mission"].items)
    assert not copter["armed_after_flight"]
    # disarming rewinds the mission to its first item and leaves it active (MISSION_STATE 3);
    # total leaves home out
    assert copter["current_after_flight"] == (1, n - 1, 3)


def test_cli_uploads_of_the_plan_and_waypoints_files_verify(copter):
    assert copter["cli"] == [0, 0]


# =================================================================== ArduPlane


def test_arduplane_flight_reports_what_it_collected(plane):
    r, result = plane["report"], plane["result"]
    print(_numbers("arduplane", plane))
    assert result.end == "loitering"
    assert r["k_flown"] == r["k_planned"] == plane["plan"].k
    assert r["flown_length_m"] < 1.5 * r["planned_length_m"]  # no sample before the origin
    speeds = flightlog.read_flight(plane["dir"] / "flight.jsonl").ground_speed_m_s
    assert np.median(speeds[speeds > 5.0]) <= 1.1 * PLANE_V_MAX_M_S  # cruise near AIRSPEED_CRUISE


def test_arduplane_airspeeds_are_set_in_their_own_types_and_read_back(plane):
    up = plane["result"].upload
    ratio = up.speed.tas_per_eas  # from the vehicle's barometer, or the standard atmosphere
    assert eas2tas(*isa(HOME.alt_m), 60.0) == pytest.approx(1.032, abs=1e-3)
    assert 1.03 <= ratio <= 1.07  # SITL's air is 25 °C, its barometer reads the board's 30 °C
    v = float(math.ceil(PLANE_V_MAX_M_S / ratio))  # the equivalent airspeed, a whole number
    assert [(p.name, p.value) for p in up.speed.params] == [
        ("AIRSPEED_MAX", v),
        ("AIRSPEED_CRUISE", v),
    ]
    assert [(p.name, p.value) for p in up.speed.others] == [("TKOFF_OPTIONS", 1.0)]
    assert PLANE_V_MAX_M_S <= up.speed.effective_m_s == pytest.approx(v * ratio)
    assert not up.speed.limited and up.warning is None and up.notes == ()


def test_arduplane_arms_in_the_loiter_mode_mavsdk_takes_it_to_from_rtl(plane):
    assert plane["arm_in_rtl"] == "armed"


def test_arduplane_keeps_loitering_at_the_last_item(plane):
    n = len(plane["mission"].items)
    assert plane["armed_after_flight"]
    assert plane["current_after_flight"] == (n - 1, n - 1, 3)  # MISSION_STATE_ACTIVE


def test_arduplane_cli_uploads_verify(plane):
    assert plane["cli"] == [0, 0]


# =================================================================== both


def check_download(s: dict, name: str) -> None:
    got = s["probe"]
    assert len(got) == 1 + len(PROBE_UP)
    assert (got[0].frame, got[0].command) == (0, WP)  # home, at its own position
    m = s["mission"]  # home: where the vehicle stands (the mission's start), not what was sent
    assert abs(got[0].x - m.items[0].x_int) < 100 and abs(got[0].y - m.items[0].y_int) < 100
    for up, back, g in zip(PROBE_UP, PROBE_BACK[name], got[1:], strict=True):
        command, _, _, x, y, _ = up
        frame, params, z = back
        located = command not in (RTL, SPEED)
        want = (command, frame, *map(float, params), x if located else 0, y if located else 0, z)
        assert (g.command, g.frame, g.param1, g.param2, g.param3, g.param4, g.x, g.y, g.z) == (
            pytest.approx(want)
        ), g.seq
    assert set(s["probe_current"]) == {(0, 1)}  # current 0, autocontinue 1 on every item
    # after the upload the current item is home, and MISSION_CURRENT.total leaves home out
    assert s["current_after_upload"][:2] == (0, len(PROBE_UP))


def test_arducopter_download_hands_back_what_it_stores(copter):
    check_download(copter, "arducopter")


def test_arduplane_download_hands_back_what_it_stores(plane):
    check_download(plane, "arduplane")


def check_refused_before_any_change(s: dict) -> None:
    got = s["px4_mission"]
    assert got["refusal"] == (
        "the mission was built for px4 but the vehicle is ArduPilot: write it again with "
        "--firmware ardupilot"
    )
    assert got["after"] == got["before"]


def test_arducopter_refuses_a_px4_mission_before_changing_a_parameter(copter):
    check_refused_before_any_change(copter)


def test_arduplane_refuses_a_px4_mission_before_changing_a_parameter(plane):
    check_refused_before_any_change(plane)


def test_arducopter_parameters_have_its_names_and_types(copter):
    assert copter["types"] == PARAM_TYPES["arducopter"]


def test_arduplane_parameters_have_its_names_and_types(plane):
    assert plane["types"] == PARAM_TYPES["arduplane"]
