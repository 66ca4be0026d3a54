"""Before a flight: the mission to fly (a file is read for the autopilot that answers), the
connection, and everything checked and set on the vehicle up to the verified upload
(``prepare_upload``), shared by ``upload``, ``fly`` and ``fly_fleet``."""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Union

from mavplan.errors import InputError
from mavplan.progress import say
from mavplan.vehicle.link import Link
from mavplan.vehicle.speed import (
    SpeedSetting,
    apply_acceptance_radius,
    apply_speed_limit,
    set_param,
)
from mavplan.vehicle.tracking import tracking_note
from mavplan.vehicle.upload import RawItem, check_mission, dropped, upload_and_verify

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


def resolve_mission(source: MissionSource, link: Link) -> Mission:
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


@contextlib.asynccontextmanager
async def open_link(url: str, timeout_s: float):
    """The open Link to ``url``, said once connected."""
    async with Link(url, timeout_s) as link:
        say(f"connected to {link.name} {link.vehicle} on {link.url}")
        yield link


async def prepare_upload(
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
