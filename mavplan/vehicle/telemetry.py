"""The telemetry logger: one JSON line per position sample, and live disk entries as they happen.

Positions are the vehicle's GLOBAL_POSITION_INT messages, taken whole through MAVSDK's
MavlinkDirect plugin so that each sample carries the vehicle's own ``time_boot_ms`` (a sped-up
simulator then logs vehicle time, as a .tlog of the same flight would). The stream only flows
after its rate is requested (``Telemetry.set_rate_position``). Samples before the vehicle has a
home position are not logged: ArduPilot sends positions about 0°N 0°E until its EKF has an
origin (ArduCopter exactly 0, 0; ArduPlane drifting near it). Each line is written and flushed
on its own: a killed logger leaves every line it wrote.

Each sample carries the autopilot's latest wind estimate: ArduPilot's WIND (#168, ardupilotmega)
or PX4's WIND_COV (#231), asked for at WIND_RATE_HZ and taken whole through MavlinkDirect, whose
message set holds both. MAVSDK's own ``Telemetry.subscribe_wind`` reads only WIND_COV, so it
never reports ArduPilot's estimate. A second MAVLink connection (pymavlink) beside MAVSDK's is
not an option: a TCP or serial link has one end, which MAVSDK holds.
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from mavplan.errors import InputError, LinkError
from mavplan.flightlog import FlightSample, wind_of_message
from mavplan.progress import SPEAKER, ProgressLine, say
from mavplan.report import Coverage

if TYPE_CHECKING:
    from mavplan.planning.result import Plan
    from mavplan.vehicle.link import Link
    from mavplan.vehicle.windwatch import WindWatch
    from mavplan.wind import Wind

DEFAULT_RATE_HZ = 10.0
WIND_RATE_HZ = 2.0
WIND_MESSAGES = {"ardupilot": ("WIND", 168), "px4": ("WIND_COV", 231)}
"""Each firmware's wind estimate message: name and id."""
STALL_TIMEOUT_S = 10.0
"""Wall-clock seconds without a position sample after which the link counts as lost."""


def check_writable(path: str | Path) -> None:
    """InputError, as FlightLog's, when a flight log cannot be written at ``path``; creates
    nothing (so that a flight refused for it has changed nothing)."""
    p = Path(path).absolute()
    folder = next(a for a in p.parents if a.exists())
    if p.is_dir():
        problem = "it is a folder"
    elif p.exists() and not os.access(p, os.W_OK):
        problem = "it is not writable"
    elif not p.exists() and not (folder.is_dir() and os.access(folder, os.W_OK | os.X_OK)):
        problem = f"{folder} is not a writable folder"
    else:
        return
    raise InputError(f"cannot write the flight log {str(path)!r}: {problem}")


class FlightLog:
    """Append-only JSONL file of FlightSample lines, each flushed as it is written."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._fh: TextIO = self.path.open("w", encoding="utf-8")
        except OSError as exc:
            raise InputError(f"cannot write the flight log {str(self.path)!r}: {exc}") from None
        self.samples = 0

    def write(self, sample: FlightSample) -> None:
        self._fh.write(sample.to_json() + "\n")
        self._fh.flush()
        self.samples += 1

    def close(self) -> None:
        self._fh.close()


@dataclass
class LogResult:
    """What a logging run produced: the log path, its sample count and the live entries
    (sensor id -> seconds after departure)."""

    path: Path
    samples: int = 0
    entries: dict[str, float] = field(default_factory=dict)
    reached_end: bool = False
    wind_notes: list[str] = field(default_factory=list)
    """What the wind check said during the flight (warnings and notes), in order."""


class FleetTally:
    """The disks a fleet's flights enter, counted together (distinct sensors, whichever vehicle
    entered them) against the fleet's ``planned`` K, and one live line for all of them: each
    vehicle's state after its id, the bar their mean progress."""

    def __init__(self, planned: int) -> None:
        self.planned = planned
        self.entered: set[str] = set()
        self._states: dict[str, tuple[float, str]] = {}
        self.line = ProgressLine("fleet")

    def enter(self, sensor_id: str) -> str:
        """Count ``sensor_id`` in; the running total to say after its entry."""
        self.entered.add(sensor_id)
        return f" (fleet {len(self.entered)} of {self.planned})"

    def show(self, vehicle_id: str, fraction: float, text: str) -> None:
        self._states[vehicle_id] = (fraction, text)
        fractions = [f for f, _ in self._states.values()]
        self.line(
            sum(fractions) / len(fractions),
            "  ".join(f"{vid}: {t}" for vid, (_, t) in self._states.items()),
        )


class _MissionItem:
    """The current mission item, kept up to date from MissionRaw's progress stream."""

    def __init__(self) -> None:
        self.current: int | None = None
        self.total = 0

    async def follow(self, link: Link) -> None:
        async for progress in link.mission_raw.subscribe_mission_progress():
            self.current, self.total = progress.current, progress.total


class _Home:
    """Whether the vehicle has reported a home position yet (its positions mean nothing before)."""

    def __init__(self) -> None:
        self.known = False

    async def follow(self, link: Link) -> None:
        async for health in link.telemetry.subscribe_health():
            if health.is_home_position_ok:
                self.known = True
                return


class _WindEstimate:
    """The autopilot's latest wind estimate (None before the first, or while it has none)."""

    def __init__(self) -> None:
        self.latest: Wind | None = None

    async def follow(self, link: Link) -> None:
        import json

        from mavplan.vehicle.flight import MAV_CMD_SET_MESSAGE_INTERVAL, command_long

        name, msg_id = WIND_MESSAGES[link.firmware]
        stream = link.mavlink_direct.subscribe_message(name)
        target = await link.system.get_system_id()
        try:
            try:
                result = await command_long(
                    link, MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / WIND_RATE_HZ
                )
                refusal = f"MAV_RESULT {result}" if result != 0 else None
            except LinkError as exc:
                refusal = str(exc)
            if refusal:
                say(f"note: {link.name} does not send {name} ({refusal}): no wind estimate logged")
                return
            async for m in stream:
                if m.system_id == target:
                    self.latest = wind_of_message(name, json.loads(m.fields_json))
        finally:
            await stream.aclose()


async def record(
    link: Link,
    plan: Plan,
    out: str | Path,
    *,
    stop: asyncio.Event | None = None,
    rate_hz: float = DEFAULT_RATE_HZ,
    stall_timeout_s: float = STALL_TIMEOUT_S,
    result: LogResult | None = None,
    watch: WindWatch | None = None,
    tally: FleetTally | None = None,
) -> LogResult:
    """Log positions to ``out`` until ``stop`` is set (or the task is cancelled, e.g. by Ctrl-C),
    printing each disk entry of ``plan`` as it happens, and what ``watch`` says of the wind.
    LinkError when the stream stalls. ``result``, when given, is filled in even if the task is
    cancelled. In a fleet (``tally``, and the vehicle's id as ``progress.SPEAKER``), each entry
    also gives the fleet's running total, and the live line is the fleet's."""
    from mavsdk.plugins.telemetry import TelemetryError

    log = FlightLog(out)
    result = result or LogResult(log.path)
    try:
        await link.telemetry.set_rate_position(rate_hz)
    except TelemetryError as exc:
        say(f"warning: {link.name} refused a {rate_hz:g} Hz position rate: {exc.result.name}")
    frame = plan.scenario.frame()
    coverage = Coverage(plan)
    item, home, wind = _MissionItem(), _Home(), _WindEstimate()
    follower = asyncio.create_task(item.follow(link))
    home_follower = asyncio.create_task(home.follow(link))
    wind_follower = asyncio.create_task(wind.follow(link))
    stream = link.mavlink_direct.subscribe_message("GLOBAL_POSITION_INT")
    stopped = asyncio.ensure_future((stop or asyncio.Event()).wait())
    nxt: asyncio.Future | None = None
    who = SPEAKER.get()
    try:
        with ProgressLine("flight") if tally is None else contextlib.nullcontext() as line:
            bar = line if tally is None else functools.partial(tally.show, who)
            while True:
                nxt = asyncio.ensure_future(anext(stream))
                done, _ = await asyncio.wait(
                    {nxt, stopped}, timeout=stall_timeout_s, return_when=asyncio.FIRST_COMPLETED
                )
                if nxt not in done:
                    if stopped in done:
                        break
                    raise LinkError(
                        f"no position from the vehicle on {link.url} for {stall_timeout_s:g} s: "
                        f"link lost ({log.samples} samples logged to {log.path})"
                    )
                if not home.known:
                    continue
                sample = FlightSample.from_global_position_int(
                    json.loads(nxt.result().fields_json), item.current, wind.latest
                )
                log.write(sample)
                x, y = frame.to_enu(sample.lat_deg, sample.lon_deg)
                for sid, t in coverage.update(sample.t_s, float(x), float(y)):
                    tag = "" if sid in plan.visited else " (not planned)"
                    total = "" if tally is None else tally.enter(sid)
                    n = len(coverage.entries)
                    say(f"entered SN {sid} at t={t:.1f} s — {n}/{plan.k}{tag}{total}")
                departed = coverage.t_departure is not None and not coverage.done
                if watch is not None and departed:
                    since = coverage.since_departure(sample.t_s)
                    line = watch.update(sample.t_s, (float(x), float(y)), since, wind.latest)
                    if line:
                        say(line)
                        result.wind_notes.append(line)
                fraction = (item.current or 0) / item.total if item.total else 0.0
                bar(
                    fraction,
                    f"t={coverage.since_departure(sample.t_s):.0f} s  "
                    f"SN {len(coverage.entries)}/{plan.k}  "
                    f"{sample.ground_speed_m_s:.1f} m/s  alt {sample.rel_alt_m:.0f} m",
                )
    finally:
        for task in (stopped, follower, home_follower, wind_follower, nxt):
            if task is not None and not task.done():
                task.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await task
        await stream.aclose()
        log.close()
        result.samples = log.samples
        result.entries = dict(coverage.entries)
        result.reached_end = coverage.done
    return result
