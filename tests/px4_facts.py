"""What real PX4 (1.17 SIH, seen through MAVSDK) does, as data and as checks that run against any
PX4 on a MAVLink URL: the built-in vehicle in the normal suite, the real one in test_real_px4.py.
When the two disagree, the built-in vehicle is wrong (DESIGN.md, "Real autopilots in tests")."""

from __future__ import annotations

import asyncio
import math
import time
from dataclasses import dataclass

from mavplan.vehicle.link import Link
from mavplan.vehicle.speed import set_param
from mavplan.vehicle.upload import RawItem

HOME = (47.3977, 8.5456, 488.0)
"""Where the vehicles of these checks stand (lat, lon degrees, alt m AMSL)."""
_LAT, _LON = 473977000, 85456000
NAN = math.nan

# seq, frame, command, autocontinue, param1..4, x, y, z
PROBE_MISSION = [
    RawItem(0, 3, 22, 1, 15.0, 3.0, 4.0, 400.0, _LAT, _LON, 30.0),  # TAKEOFF, pitch 15
    RawItem(1, 2, 178, 1, 1.0, 10.0, -1.0, 1.0, 3, 4, 5.0),  # DO_CHANGE_SPEED, MISSION frame
    RawItem(2, 3, 16, 1, 2.0, 5.0, 7.0, -90.0, _LAT + 10000, _LON, 30.0),  # WAYPOINT, yaw -90
    RawItem(3, 0, 16, 1, 0.0, 0.0, 0.0, 45.0, _LAT + 20000, _LON, 520.0),  # GLOBAL (AMSL) frame
    RawItem(4, 3, 16, 1, 0.0, 0.0, 0.0, 10.0, _LAT + 30000, _LON, 30.0),
    RawItem(5, 3, 16, 1, 0.0, 0.0, 0.0, 360.0, _LAT + 30000, _LON + 100, 30.0),
    RawItem(6, 3, 16, 1, 0.0, 5.0, 0.0, NAN, _LAT + 30000, _LON + 200, 30.0),  # as mavplan builds
    RawItem(7, 6, 17, 1, 5.0, 6.0, 80.0, 10.0, _LAT + 40000, _LON, 30.0),  # LOITER_UNLIM, _INT
    RawItem(8, 2, 20, 1, 1.0, 2.0, 3.0, 4.0, 0, 0, 0.0),  # RTL, MISSION frame
    RawItem(9, 3, 21, 1, 3.0, 1.0, 4.0, -180.0, _LAT, _LON, 0.0),  # LAND, abort alt 3
]
PX4_HANDS_BACK = [
    RawItem(0, 6, 22, 1, 0.0, 0.0, 0.0, 39.9999885559082, _LAT, _LON, 30.0),
    PROBE_MISSION[1],
    RawItem(2, 6, 16, 1, 2.0, 5.0, 0.0, 270.0, _LAT + 10000, _LON, 30.0),
    RawItem(3, 5, 16, 1, 0.0, 0.0, 0.0, 45.0, _LAT + 20000, _LON, 520.0),
    RawItem(4, 6, 16, 1, 0.0, 0.0, 0.0, 9.999999046325684, _LAT + 30000, _LON, 30.0),
    RawItem(5, 6, 16, 1, 0.0, 0.0, 0.0, 0.0, _LAT + 30000, _LON + 100, 30.0),
    RawItem(6, 6, 16, 1, 0.0, 5.0, 0.0, NAN, _LAT + 30000, _LON + 200, 30.0),
    RawItem(7, 6, 17, 1, 0.0, 0.0, 80.0, 9.999999046325684, _LAT + 40000, _LON, 30.0),
    PROBE_MISSION[8],
    RawItem(9, 6, 21, 1, 0.0, 1.0, 0.0, 180.0, _LAT, _LON, 0.0),
]
"""PROBE_MISSION as real PX4 1.17 SIH handed it back on download over MISSION_ITEM_INT."""


TRIES = 3
TRANSIENT = ("TIMEOUT", "PROTOCOL_ERROR", "BUSY")
"""MAVSDK results of a transfer that broke on the way, not of the vehicle's answer."""
RETRY_PAUSE_S = 2.0
"""Wall seconds before trying again: PX4 keeps a broken transfer open, answering "Busy", until
5 s of its own time have passed (1 s of ours at speed-up 5)."""


def _run(main, tries: int = TRIES):
    """``asyncio.run(main())``, again after MAVSDK timed out or PX4 abandoned the transfer, which
    a ground process on a busy machine can make happen to a sped-up PX4."""
    from mavsdk.plugins.mission_raw import MissionRawError
    from mavsdk.plugins.param import ParamError

    for attempt in range(1, tries + 1):
        try:
            return asyncio.run(main())
        except (MissionRawError, ParamError) as exc:
            if exc.result.name not in TRANSIENT or attempt == tries:
                raise
            time.sleep(RETRY_PAUSE_S)
    raise AssertionError("unreachable")


def same_items(a: list[RawItem], b: list[RawItem]) -> bool:
    """Field-for-field equal, NaN equal to NaN."""

    def key(it: RawItem) -> tuple:
        return tuple(
            "nan" if isinstance(v, float) and math.isnan(v) else v for v in vars(it).values()
        )

    return [key(it) for it in a] == [key(it) for it in b]


def download(url: str) -> list[RawItem]:
    """The mission the vehicle on ``url`` holds, downloaded through MAVSDK."""

    async def main() -> list[RawItem]:
        async with Link(url) as link:
            return [RawItem.from_mavsdk(m) for m in await link.mission_raw.download_mission()]

    return _run(main)


def mission_round_trip(url: str, items: list[RawItem] = PROBE_MISSION) -> list[RawItem]:
    """Upload ``items`` raw through MAVSDK (first one current) and download them again."""

    async def main() -> list[RawItem]:
        async with Link(url) as link:
            wire = [it.to_mavsdk(current=(i == 0)) for i, it in enumerate(items)]
            await link.mission_raw.upload_mission(wire)
            return [RawItem.from_mavsdk(m) for m in await link.mission_raw.download_mission()]

    return _run(main)


@dataclass(frozen=True)
class ParamFacts:
    """How the vehicle answers parameter requests through MAVSDK."""

    above_range_kept: float
    """MPC_XY_VEL_MAX read back after setting 25 m/s (documented range 0..20)."""
    below_range_kept: float
    """MPC_XY_CRUISE read back after setting 2 m/s (documented range 3..20)."""
    float_as_int: str
    """MAVSDK's result reading the float MPC_XY_VEL_MAX as an integer."""
    int_as_float: str
    """MAVSDK's result reading the integer MAV_SYS_ID as a float."""
    defaults: dict[str, float]


PX4_PARAM_FACTS = ParamFacts(
    25.0,
    2.0,
    "WRONG_TYPE",
    "WRONG_TYPE",
    {"NAV_ACC_RAD": 2.0, "MIS_TAKEOFF_ALT": 2.5, "COM_DISARM_LAND": 2.0, "MPC_ACC_HOR": 3.0},
)
"""What real PX4 1.17 SIH answered: out-of-range values are stored as set (the controllers clamp
them in use), types are enforced, and these are its defaults."""


def param_facts(url: str) -> ParamFacts:
    """Ask the vehicle on ``url`` what PX4_PARAM_FACTS records, and restore the two speeds."""
    from mavsdk.plugins.param import ParamError

    async def result_of(call) -> str:
        try:
            await call
        except ParamError as exc:
            return exc.result.name
        return "SUCCESS"

    async def main() -> ParamFacts:
        async with Link(url) as link:
            p = link.param
            kept = {n: await p.get_param_float(n) for n in ("MPC_XY_VEL_MAX", "MPC_XY_CRUISE")}
            # through mavplan's own set_param, which lets PX4 store each change before the next
            facts = ParamFacts(
                await set_param(link, "MPC_XY_VEL_MAX", 25.0),
                await set_param(link, "MPC_XY_CRUISE", 2.0),
                await result_of(p.get_param_int("MPC_XY_VEL_MAX")),
                await result_of(p.get_param_float("MAV_SYS_ID")),
                {n: await p.get_param_float(n) for n in PX4_PARAM_FACTS.defaults},
            )
            for name, value in kept.items():
                await set_param(link, name, value)
            return facts

    return _run(main)


_TAKEOFF = RawItem(0, 3, 22, 1, 0.0, 0.0, 0.0, 0.0, _LAT, _LON, 30.0)
PX4_REFUSES = {
    "RTL in a global frame": [_TAKEOFF, RawItem(1, 3, 20, 1, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0)],
    "DO_CHANGE_SPEED in a global frame": [
        _TAKEOFF,
        RawItem(1, 3, 178, 1, 1.0, 10.0, -1.0, 0.0, 0, 0, 0.0),
    ],
    "a waypoint in the MISSION frame": [
        _TAKEOFF,
        RawItem(1, 2, 16, 1, 0.0, 0.0, 0.0, 0.0, _LAT, _LON, 30.0),
    ],
    "a local frame": [RawItem(0, 1, 16, 1, 0.0, 0.0, 0.0, 0.0, 1, 1, 30.0)],
    "an unknown command": [RawItem(0, 3, 31000, 1, 0.0, 0.0, 0.0, 0.0, _LAT, _LON, 30.0)],
}
"""Missions real PX4 1.17 SIH refused (MAVSDK: UNSUPPORTED); it took PROBE_MISSION whole, with
RTL and DO_CHANGE_SPEED in the MISSION frame."""


def upload_results(url: str, missions: dict[str, list[RawItem]] = PX4_REFUSES) -> dict[str, str]:
    """MAVSDK's result of uploading each of ``missions`` to the vehicle on ``url``."""
    from mavsdk.plugins.mission_raw import MissionRawError

    async def main() -> dict[str, str]:
        out = {}
        async with Link(url) as link:
            for name, items in missions.items():
                wire = [it.to_mavsdk(current=(i == 0)) for i, it in enumerate(items)]
                for attempt in range(1, TRIES + 1):
                    try:
                        await link.mission_raw.upload_mission(wire)
                        out[name] = "SUCCESS"
                    except MissionRawError as exc:
                        out[name] = exc.result.name
                    # a refusal is PX4's answer; a broken transfer (a loaded machine) is tried again
                    if out[name] not in TRANSIENT or attempt == TRIES:
                        break
                    await asyncio.sleep(RETRY_PAUSE_S)
        return out

    return _run(main)


@dataclass(frozen=True)
class MissionEnd:
    """What a vehicle reported last in a .tlog of a flight whose mission ends with NAV_LAND."""

    current: int
    """MISSION_CURRENT.seq"""
    total: int
    custom_mode: int
    """HEARTBEAT.custom_mode (PX4: main mode << 16 | sub mode << 24)."""
    armed: bool
    home_at_landing: bool
    """HOME_POSITION within 2 m of the last GLOBAL_POSITION_INT."""


def px4_mission_end(items: int) -> MissionEnd:
    """How real PX4 1.17 SIH ended an ``items``-item mission that lands: still in AUTO.MISSION
    on its last item (not one past it), disarmed, and home moved to where it landed. (Its
    MISSION_CURRENT.mission_state turned from 3, active, to 5, complete, only a moment after
    the landing, so it is not part of this check.)"""
    return MissionEnd(items - 1, items, (4 << 16) | (4 << 24), False, True)


def _distance_m(lat_a: float, lon_a: float, lat_b: float, lon_b: float) -> float:
    from mavplan.geodesy import LocalFrame, Origin

    x, y = LocalFrame(Origin(lat_a, lon_a, 0.0)).to_enu(lat_b, lon_b)
    return math.hypot(float(x), float(y))


def mission_end(tlog) -> MissionEnd:
    """The MissionEnd recorded in the .tlog ``tlog`` (read with pymavlink)."""
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    last = {}
    while (msg := conn.recv_match()) is not None:
        if msg.get_type() != "HEARTBEAT" or msg.autopilot != 8:  # not a ground station's
            last[msg.get_type()] = msg
    cur, beat, home, pos = (
        last[k] for k in ("MISSION_CURRENT", "HEARTBEAT", "HOME_POSITION", "GLOBAL_POSITION_INT")
    )
    here = _distance_m(pos.lat * 1e-7, pos.lon * 1e-7, home.latitude * 1e-7, home.longitude * 1e-7)
    return MissionEnd(cur.seq, cur.total, beat.custom_mode, bool(beat.base_mode & 128), here <= 2.0)


def wait_settled(url: str, timeout_s: float = 60.0) -> None:
    """Wait (at most ``timeout_s`` wall seconds each) until the vehicle on ``url`` has disarmed
    after its landing and reports its home where it stands: the state mission_end reads."""
    from mavplan.vehicle.flight import first

    async def main() -> None:
        async with Link(url) as link:
            t = link.telemetry
            await first(t.subscribe_armed(), lambda armed: not armed, timeout_s, "the disarm")
            p = await first(t.subscribe_position(), lambda _: True, timeout_s, "a position")
            await first(
                t.subscribe_home(),
                lambda h: (
                    _distance_m(p.latitude_deg, p.longitude_deg, h.latitude_deg, h.longitude_deg)
                    <= 2.0
                ),
                timeout_s,
                "home at the landing point",
            )

    asyncio.run(main())


PX4_LAND_MODE = (1, 4, 6)
"""DO_SET_MODE params: custom mode, AUTO main mode, LAND sub mode."""
PX4_HOLD_MODE = (1, 4, 3)
"""The same for AUTO.LOITER, which PX4 calls Hold."""
PX4_ARM_DENIED = "COMMAND_DENIED; it said: "
PX4_ARM_DENIED_TEXT = "Arming denied: Resolve system health failures first"
"""Real PX4 1.17 SIH's STATUSTEXT for any failed arming check; the check itself it sends only
as an EVENT, which MAVSDK's health and arming report (``flight.arming_problems``) holds."""


def arm_refusal(url: str, timeout_s: float = 2.0) -> str:
    """The LinkError of ``flight.arm`` on the landed vehicle on ``url`` switched to AUTO.LAND,
    a mode PX4 does not arm in; the vehicle is left in Hold."""
    from mavplan.errors import LinkError
    from mavplan.vehicle import flight

    async def main() -> str:
        async with Link(url) as link:
            t = link.telemetry
            await flight.first(t.subscribe_health(), lambda h: h.is_home_position_ok, 60.0, "home")
            set_mode = flight.MAV_CMD_DO_SET_MODE
            assert await flight.command_long(link, set_mode, *PX4_LAND_MODE) == 0
            try:
                await flight.arm(link, timeout_s)
            except LinkError as exc:
                return str(exc)
            finally:
                assert await flight.command_long(link, set_mode, *PX4_HOLD_MODE) == 0
        raise AssertionError("PX4 armed in AUTO.LAND")

    return asyncio.run(main())
