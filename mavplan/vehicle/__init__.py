"""The only code that talks to a live MAVLink system (MAVSDK 4.x, asyncio inside).

Synchronous entry points, one per command: ``upload`` (speed cap + verified mission upload),
``fly`` (upload, arm, take off, run the mission, log it), ``fly_fleet`` (the same for every route
of a fleet plan: at once, or sortie after sortie; ``fleet.py``) and ``log`` (log an ongoing
flight). Each opens its own ``Link`` per vehicle; failures are LinkError/UploadError with a
message naming the cause. What comes before the flight (the mission source, the connection, the
checked upload) is ``prepare.py``. ``fly`` and ``fly_fleet`` share one path: a group of flights
(one vehicle alone) flown phase by phase together (``fleet.fly_at_once``).
"""

from __future__ import annotations

import asyncio
import contextlib
import math
from pathlib import Path
from typing import TYPE_CHECKING

from mavplan import geometry
from mavplan.errors import InputError
from mavplan.progress import say
from mavplan.vehicle.fleet import (
    FleetResult,
    Flight,
    FlightResult,
    fly_at_once,
    fly_fleet,
    held_speed_note,
)
from mavplan.vehicle.link import DEFAULT_TIMEOUT_S, Link
from mavplan.vehicle.prepare import (
    MissionSource,
    UploadResult,
    mission_file,
    open_link,
    prepare_upload,
    resolve_mission,
)
from mavplan.vehicle.telemetry import DEFAULT_RATE_HZ, LogResult, check_writable, record

if TYPE_CHECKING:
    from mavplan.mission import Mission
    from mavplan.planning.result import Plan


def mission_length_m(mission: Mission) -> float:
    """Horizontal length of the mission's polyline (its positioned items), metres."""
    from mavplan.geodesy import LocalFrame, Origin

    path = mission.path_deg
    if len(path) < 2:
        return 0.0
    frame = LocalFrame(Origin(float(path[0, 0]), float(path[0, 1]), 0.0))
    x, y = frame.to_enu(path[:, 0], path[:, 1])
    return geometry.path_length(list(zip(x, y, strict=True)))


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
        async with open_link(url, timeout_s) as link:
            mission = resolve_mission(source, link)
            v = v_max_m_s if v_max_m_s is not None else mission.cruise_speed_m_s
            if not v or v <= 0:
                raise InputError("the mission sets no speed: give V_max with --v-max")
            return await prepare_upload(link, mission, v, mission_length_m(mission), budget_s)

    return asyncio.run(main())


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
    check_writable(out)
    flight = Flight(source, plan, url, Path(out))
    fly_at_once([flight], timeout_s, rate_hz)
    if flight.result.error is not None:
        raise flight.result.error
    return flight.result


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
        async with open_link(url, timeout_s) as link:
            say("logging; Ctrl-C stops")
            await record(link, plan, out, rate_hz=rate_hz, result=result)

    with contextlib.suppress(KeyboardInterrupt):
        asyncio.run(main())
    return result


__all__ = [
    "FleetResult",
    "FlightResult",
    "Link",
    "LogResult",
    "MissionSource",
    "UploadResult",
    "fly",
    "fly_fleet",
    "held_speed_note",
    "log",
    "mission_file",
    "mission_length_m",
    "upload",
]
