"""The only code that talks to a live MAVLink system (MAVSDK 4.x, asyncio inside).

Three synchronous entry points, one per command: ``upload`` (speed cap + verified mission upload),
``fly`` (upload, arm, take off, run the mission, log it) and ``log`` (log an ongoing flight).
Each opens its own ``Link``; failures are LinkError/UploadError with a message naming the cause.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Union

from mavplan import geometry
from mavplan.errors import InputError, LinkError
from mavplan.progress import say
from mavplan.vehicle.link import DEFAULT_TIMEOUT_S, Link
from mavplan.vehicle.speed import (
    SpeedSetting,
    apply_acceptance_radius,
    apply_speed_limit,
    set_param,
)
from mavplan.vehicle.telemetry import DEFAULT_RATE_HZ, LogResult, check_writable, record
from mavplan.vehicle.tracking import tracking_note
from mavplan.vehicle.upload import RawItem, check_mission, dropped, upload_and_verify
from mavplan.vehicle.windwatch import WindWatch

if TYPE_CHECKING:
    from mavplan.mission import Mission
    from mavplan.planning.result import Plan

MissionSource = Union["Mission", Callable[[str, str], "Mission"]]
"""A Mission, or a function (firmware, vehicle) -> Mission called once the autopilot is known."""


def mission_file(path: str | Path) -> MissionSource:
    """A MissionSource for the file ``path`` (.plan, .waypoints, ...), checked before connecting:
    a .plan is read now; a .waypoints file does not say which autopilot it is for, so it is read
    now to refuse a bad one, and again as the connected vehicle's once that is known."""
    from mavplan import formats
    from mavplan.formats import waypoints

    if formats.format_of(path) != "waypoints":
        return formats.read(path)
    if not Path(path).is_file():
        raise InputError(f"mission file {str(path)!r} does not exist")
    waypoints.read(path)

    def load(firmware: str, vehicle: str) -> Mission:
        return waypoints.read(path, firmware=firmware, vehicle=vehicle)

    return load


def _resolve(source: MissionSource, link: Link) -> Mission:
    return source(link.firmware, link.vehicle) if callable(source) else source


@dataclass(frozen=True)
class UploadResult:
    """A verified upload: the autopilot found, the items on the vehicle, the speed it kept, the
    warning (or None) when that speed is below V_max, and what the autopilot does with planned
    values it does not store (notes)."""

    firmware: str
    vehicle: str
    items: int
    speed: SpeedSetting
    warning: str | None
    notes: tuple[str, ...] = ()
    tracking: str | None = None
    """What the plane's own tracking tuning makes of the plan's turns and time, when they will
    not hold (``tracking.note``; ``fly`` only, which has the plan)."""


@dataclass
class FlightResult:
    """A flight: its upload, how it ended ("landed", "loitering" or "interrupted"), and the log."""

    log: LogResult
    upload: UploadResult | None = None
    end: str = "interrupted"
    notes: list[str] = field(default_factory=list)


def mission_length_m(mission: Mission) -> float:
    """Horizontal length of the mission's polyline (its positioned items), metres."""
    from mavplan.geodesy import LocalFrame, Origin

    path = mission.path_deg
    if len(path) < 2:
        return 0.0
    frame = LocalFrame(Origin(float(path[0, 0]), float(path[0, 1]), 0.0))
    x, y = frame.to_enu(path[:, 0], path[:, 1])
    return geometry.path_length(list(zip(x, y, strict=True)))


async def _prepare(
    link: Link,
    mission: Mission,
    v_max_m_s: float,
    length_m: float,
    budget_s: float | None,
    plan: Plan | None = None,
) -> UploadResult:
    """Everything that can refuse the mission is checked before anything on the vehicle changes:
    then its speed cap, what its own tracking tuning makes of ``plan`` (read, never changed),
    the parameters for what it does not store, and the verified upload. A fixed wing's airspeed
    items (a mission for a wind) go up as equivalent airspeeds for the air the vehicle measures,
    as its speed parameters do (``Mission.for_air``)."""
    check_mission(mission, link.firmware, link.name)
    speed = await apply_speed_limit(
        link, v_max_m_s, mission.home_alt_m, mission.altitude_m, mission.airspeeds_m_s
    )
    say(f"speed limit set: {speed.describe()}")
    mission = mission.for_air(speed.tas_per_eas)
    warning = speed.warning(length_m, budget_s)
    if warning:
        say(f"warning: {warning}")
    tracking = None if plan is None else await tracking_note(link, plan, speed.effective_m_s)
    if tracking:
        say(f"warning: {tracking}")
    notes = await _honour_dropped(link, mission) + await _landing_requirement(link, mission)
    items = await upload_and_verify(link, mission)
    return UploadResult(link.firmware, link.vehicle, items, speed, warning, tuple(notes), tracking)


async def _honour_dropped(link: Link, mission: Mission) -> list[str]:
    """Planned values the autopilot will not store: ArduCopter's waypoint acceptance radius is
    set as WPNAV_RADIUS instead (the smallest planned one); the others are warned about."""
    from mavplan.items import MAV_CMD_NAV_WAYPOINT

    lost = dropped([RawItem.from_item(it) for it in mission.items], link.firmware, link.vehicle)
    radii = [d for d in lost if d.command == MAV_CMD_NAV_WAYPOINT and d.param == 2]
    notes = []
    if radii and link.firmware == "ardupilot" and link.vehicle == "multirotor":
        radius = min(d.uploaded for d in radii)
        kept = await apply_acceptance_radius(link, radius)
        notes.append(
            f"ArduCopter keeps no acceptance radius per waypoint: {radius:g} m set as "
            f"WPNAV_RADIUS = {kept.value:g} cm for all of them"
        )
        lost = [d for d in lost if d not in radii]
    notes += [f"warning: {d}" for d in lost]
    for note in notes:
        say(note)
    return notes


PX4_LANDING_REQUIRED = "MIS_TKO_LAND_REQ"
"""PX4's mission check: 2 and above require a landing (its fixed-wing default is 2), so it
refuses a mission that ends in a loiter or RTL: "Mission rejected: Landing waypoint/pattern
required"."""


async def _landing_requirement(link: Link, mission: Mission) -> list[str]:
    """PX4 fixed wing, a mission without NAV_LAND: lift a landing requirement (set
    MIS_TKO_LAND_REQ to 0) and say so; nothing otherwise. PX4 checks a mission only when its
    items change, not when a parameter does: the vehicle's mission is cleared, so that the
    same mission already on it (refused before the lift) is checked again when uploaded."""
    from mavsdk.plugins.param import ParamError

    from mavplan.items import MAV_CMD_NAV_LAND

    if link.firmware != "px4" or link.vehicle != "fixedwing":
        return []
    if any(it.command == MAV_CMD_NAV_LAND for it in mission.items):
        return []
    try:
        required = await link.param.get_param_int(PX4_LANDING_REQUIRED)
    except ParamError:  # an older PX4 without the check
        return []
    if required < 2:
        return []
    kept = await set_param(link, PX4_LANDING_REQUIRED, 0)
    await link.mission_raw.clear_mission()
    note = (
        f"PX4 requires a landing in every mission ({PX4_LANDING_REQUIRED} = {required}) and "
        f"this one ends with {mission.items[-1].name}: {PX4_LANDING_REQUIRED} set to "
        f"{kept:g} (no requirement); plan with --end-action land for a mission landing"
    )
    say(note)
    return [note]


def upload(
    source: MissionSource,
    url: str,
    *,
    v_max_m_s: float | None = None,
    budget_s: float | None = None,
    timeout_s: float = DEFAULT_TIMEOUT_S,
) -> UploadResult:
    """Connect, cap the speed at ``v_max_m_s`` (default: the mission's cruise speed), upload the
    mission and verify it by download."""
    if v_max_m_s is not None and not (math.isfinite(v_max_m_s) and v_max_m_s > 0):
        raise InputError(f"--v-max must be a speed > 0 m/s, got {v_max_m_s!r}")

    async def main() -> UploadResult:
        async with _connect(url, timeout_s) as link:
            mission = _resolve(source, link)
            v = v_max_m_s if v_max_m_s is not None else mission.cruise_speed_m_s
            if not v or v <= 0:
                raise InputError("the mission sets no speed: give V_max with --v-max")
            return await _prepare(link, mission, v, mission_length_m(mission), budget_s)

    return asyncio.run(main())


async def _cancel(*tasks: asyncio.Task) -> None:
    for task in tasks:
        if not task.done():
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task


@contextlib.asynccontextmanager
async def _connect(url: str, timeout_s: float):
    async with Link(url, timeout_s) as link:
        say(f"connected to {link.name} {link.vehicle} on {link.url}")
        yield link


def fly(
    source: MissionSource,
    plan: Plan,
    url: str,
    out: str | Path,
    *,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    rate_hz: float = DEFAULT_RATE_HZ,
) -> FlightResult:
    """Upload ``mission`` (speed capped at the plan's V_max), arm, take off, fly it and log the
    flight to ``out`` until it has landed or is loitering at the end, warning when the wind the
    autopilot estimates breaks the plan's T or V_max (``WindWatch``; the lines said are in
    ``log.wind_notes``). Ctrl-C stops and keeps the log (``end`` is then "interrupted")."""
    from mavplan.vehicle.flight import operate, standing_note

    check_writable(out)
    result = FlightResult(LogResult(Path(out)))
    uav = plan.scenario.uav

    async def main() -> None:
        async with _connect(url, timeout_s) as link:
            mission = _resolve(source, link)
            result.upload = await _prepare(
                link, mission, uav.v_max_m_s, plan.length_m, uav.flight_time_s, plan
            )
            if result.upload.tracking:
                result.notes.append(result.upload.tracking)
            say(f"uploaded {result.upload.items} mission items, downloaded and verified")
            note = await standing_note(link, mission)
            if note:
                say(f"warning: {note}")
                result.notes.append(note)
            stop = asyncio.Event()
            watch = WindWatch(plan, _fixed_wing_airspeeds(plan, result.upload))
            logger = asyncio.create_task(
                record(link, plan, out, stop=stop, rate_hz=rate_hz, result=result.log, watch=watch)
            )
            flight = asyncio.create_task(operate(link, mission))
            try:
                await asyncio.wait({logger, flight}, return_when=asyncio.FIRST_COMPLETED)
                if logger.done():
                    logger.result()  # raises the logger's LinkError
                    raise LinkError("the telemetry logger stopped before the flight ended")
                result.end = flight.result()
                stop.set()
                await logger
            finally:
                await _cancel(flight, logger)

    with contextlib.suppress(KeyboardInterrupt):
        asyncio.run(main())
    fixed_wing = result.upload is not None and result.upload.vehicle == "fixedwing"
    if fixed_wing and plan.scenario.wind.calm:  # in a planned wind each leg has its own airspeed
        note = held_speed_note(out, uav.v_max_m_s, result.upload.speed.effective_m_s)
        if note and result.end != "interrupted":
            say(f"warning: {note}")
            result.notes.append(note)
    return result


def _fixed_wing_airspeeds(plan: Plan, upload: UploadResult):
    """The true airspeed a fixed wing flies each segment of the plan at: in a plan made for a
    wind, the one planned for it (``Plan.leg_airspeeds_m_s``, what its mission's airspeed items
    ask for); in still air, the one its speed parameters were set to. None for a multirotor."""
    import numpy as np

    if upload.vehicle != "fixedwing":
        return None
    if not plan.scenario.wind.calm:
        return plan.leg_airspeeds_m_s
    return np.full(len(plan.waypoints_m) - 1, upload.speed.effective_m_s)


HELD_FRACTION = 0.95
"""A fixed wing holding less than this fraction of its set speed is said not to hold it."""


def held_speed_note(log_path: str | Path, v_max_m_s: float, set_m_s: float) -> str | None:
    """When a fixed wing's logged speed (its median over the samples above half the set speed
    ``set_m_s``) stayed below HELD_FRACTION of it: a sentence saying it cannot hold V_max and
    what to plan for instead; None otherwise. The speed is the airspeed where the log has the
    autopilot's wind estimate (in wind the ground speed is not what the aircraft holds), the
    ground speed elsewhere."""
    import numpy as np

    from mavplan.flightlog import read_flight

    track = read_flight(log_path)
    speeds, what = track.ground_speed_m_s, "median in flight"
    if track.has_wind:
        speeds, what = track.airspeed_m_s[np.isfinite(track.airspeed_m_s)], "median airspeed"
    flying = speeds[speeds > 0.5 * set_m_s]
    if not len(flying) or np.median(flying) >= HELD_FRACTION * set_m_s:
        return None
    held = float(np.median(flying))
    return (
        f"the aircraft held {held:.1f} m/s ({what}), not the {set_m_s:.1f} m/s it "
        f"was set to: it cannot hold V_max = {v_max_m_s:g} m/s and the flight took about "
        f"{v_max_m_s / held - 1:.0%} longer than planned; plan at the speed it holds "
        f"(uav.v_max_m_s: {math.floor(held):d})"
    )


def log(
    plan: Plan,
    url: str,
    out: str | Path,
    *,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    rate_hz: float = DEFAULT_RATE_HZ,
) -> LogResult:
    """Log the vehicle on ``url`` to ``out`` against ``plan`` until Ctrl-C; returns what was
    logged (the log keeps every line written)."""
    check_writable(out)
    result = LogResult(Path(out))

    async def main() -> None:
        async with _connect(url, timeout_s) as link:
            say("logging; Ctrl-C stops")
            await record(link, plan, out, rate_hz=rate_hz, result=result)

    with contextlib.suppress(KeyboardInterrupt):
        asyncio.run(main())
    return result


__all__ = [
    "FlightResult",
    "Link",
    "LogResult",
    "MissionSource",
    "UploadResult",
    "fly",
    "log",
    "mission_file",
    "upload",
]
