"""Flights flown together, phase by phase: a fleet's vehicles at once, its sorties one after
another (``fly_fleet``), and ``fly``'s one vehicle alone as a group of one (``Flight``,
``fly_at_once``)."""

from __future__ import annotations

import asyncio
import contextlib
import math
from collections.abc import Awaitable, Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

from mavplan.errors import InputError, LinkError, MavplanError
from mavplan.progress import SPEAKER, say
from mavplan.vehicle.flight import cancel
from mavplan.vehicle.link import DEFAULT_TIMEOUT_S, Link, check_url
from mavplan.vehicle.prepare import (
    MissionSource,
    UploadResult,
    open_link,
    prepare_upload,
    resolve_mission,
)
from mavplan.vehicle.telemetry import (
    DEFAULT_RATE_HZ,
    FleetTally,
    LogResult,
    check_writable,
    record,
)
from mavplan.vehicle.windwatch import WindWatch

if TYPE_CHECKING:
    from mavplan.mission import Mission
    from mavplan.planning.fleet import FleetPlan
    from mavplan.planning.result import Plan

T = TypeVar("T")


@dataclass
class FlightResult:
    """A flight: its upload, how it ended ("landed", "loitering", "interrupted", or in a fleet
    "failed", with its ``error``), and the log."""

    log: LogResult
    upload: UploadResult | None = None
    end: str = "interrupted"
    notes: list[str] = field(default_factory=list)
    error: MavplanError | None = None
    """What ended the flight early in the air (``fly`` raises it; in a fleet, the others fly on)."""


@dataclass
class FleetResult:
    """A fleet's flights by vehicle (or sortie) id, in the fleet's order: every vehicle's when
    they fly at once; the sorties flown, up to where they stopped (``stopped``: the user said
    no more)."""

    flights: dict[str, FlightResult]
    stopped: bool = False

    @property
    def entered(self) -> list[str]:
        """The distinct sensors whose disks any flight entered (live), in the fleet's order."""
        return list(dict.fromkeys(s for f in self.flights.values() for s in f.log.entries))


def fly_fleet(
    sources: Mapping[str, MissionSource],
    fleet: FleetPlan,
    connect: Mapping[str, str] | str,
    out: str | Path,
    *,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    rate_hz: float = DEFAULT_RATE_HZ,
    next_sortie: Callable[[str, FlightResult, str], bool] | None = None,
) -> FleetResult:
    """Fly every route of ``fleet``, each vehicle's mission ``sources[id]`` as ``fly`` flies one,
    logged to ``out``/<id>.jsonl; each line said starts with the vehicle's id, and each disk
    entry gives the fleet's running total. Ctrl-C stops and keeps every log.

    Vehicles that fly at once (``fleet:``): ``connect`` maps each id to its own URL. All are
    connected and uploaded, then all made ready to arm, then all armed, then all missions
    started together, in one event loop. One failing before take-off stops the fleet before
    any takes off (those armed are disarmed): its error is raised, naming it. One failing in
    flight ends "failed" (``error``), and the others fly on.

    Sorties (``uav:`` with ``sorties:``): ``connect`` is the one URL; each sortie is flown on
    its own connection once the one before has ended and ``next_sortie(flown id, its result,
    next id)`` returned True (the battery swap; False stops, ``FleetResult.stopped``; None:
    straight on). A sortie that fails or is interrupted ends the sorties.

    Everything is checked before connecting: InputError for a missing mission, an unknown,
    missing or shared connection, a log that cannot be written."""
    ids, out = list(fleet.ids), Path(out)
    if sorted(sources) != sorted(ids):
        raise InputError(f"missions for {sorted(sources)}, not for the fleet's {ids}")
    urls = _fleet_urls(fleet, connect)
    logs = {vid: out / f"{vid}.jsonl" for vid in ids}
    for log_path in logs.values():
        check_writable(log_path)
    tally = FleetTally(fleet.k)
    flights = [
        Flight(sources[vid], route, urls[vid], logs[vid], vid)
        for vid, route in zip(ids, fleet.routes, strict=True)
    ]
    if not fleet.scenario.sorties:
        fly_at_once(flights, timeout_s, rate_hz, tally)
        return FleetResult({f.vid: f.result for f in flights})
    result = FleetResult({})
    for flight in flights:
        if result.flights:
            flown, last = next(reversed(result.flights.items()))
            if last.end not in ("landed", "loitering"):
                break
            if next_sortie is not None and not next_sortie(flown, last, flight.vid):
                result.stopped = True
                break
        result.flights[flight.vid] = flight.result
        fly_at_once([flight], timeout_s, rate_hz, tally)
    return result


def _fleet_urls(fleet: FleetPlan, connect: Mapping[str, str] | str) -> dict[str, str]:
    """Each vehicle's URL of ``connect`` (see ``fly_fleet``); InputError for a bad one."""
    ids = list(fleet.ids)
    if fleet.scenario.sorties:
        if not isinstance(connect, str):
            raise InputError(
                f"the {len(ids)} sorties fly one after another on one connection: give "
                "--connect URL, not one per sortie"
            )
        return {vid: check_url(connect) for vid in ids}
    if isinstance(connect, str):
        raise InputError(
            f"the fleet's {len(ids)} vehicles fly at once, each on its own connection: give "
            f"--connect ID=URL for each of {', '.join(ids)} (or a YAML file of them)"
        )
    for vid, url in connect.items():
        if vid not in ids:
            raise InputError(
                f"--connect {vid}={url}: no vehicle {vid!r} in the fleet ({', '.join(ids)})"
            )
        try:
            check_url(url)
        except InputError as exc:
            raise InputError(f"vehicle {vid}: {exc}") from None
    missing = [vid for vid in ids if vid not in connect]
    if missing:
        raise InputError(
            f"no connection for {', '.join(missing)}: give --connect ID=URL for each of "
            f"{', '.join(ids)}"
        )
    owner: dict[str, str] = {}
    for vid in ids:
        url = connect[vid]
        if url in owner:
            raise InputError(
                f"{owner[url]} and {vid} are both on {url}: each vehicle needs its own"
            )
        owner[url] = vid
    return {vid: connect[vid] for vid in ids}


@dataclass(eq=False)
class Flight:
    """One vehicle's flight, in the phases ``fly_at_once`` runs for all of a group together:
    connect, prepare (upload and checks), start logging, get ready (what arming needs), arm,
    fly (take off, run the mission, log it to its end). ``vid`` names it in a fleet ("" alone)."""

    source: MissionSource
    plan: Plan
    url: str
    out: Path
    vid: str = ""
    result: FlightResult = field(init=False)
    armed: bool = field(default=False, init=False)
    link: Link = field(init=False)
    mission: Mission = field(init=False)
    logger: asyncio.Task | None = field(default=None, init=False)
    stop: asyncio.Event = field(default_factory=asyncio.Event, init=False)

    def __post_init__(self) -> None:
        self.result = FlightResult(LogResult(self.out))

    async def connect(self, stack: contextlib.AsyncExitStack, timeout_s: float) -> None:
        self.link = await stack.enter_async_context(open_link(self.url, timeout_s))

    async def prepare(self) -> None:
        from mavplan.vehicle.flight import standing_note

        link, plan, uav = self.link, self.plan, self.plan.scenario.uav
        self.mission = resolve_mission(self.source, link)
        up = await prepare_upload(
            link, self.mission, uav.v_max_m_s, plan.length_m, uav.flight_time_s, plan
        )
        self.result.upload = up
        if up.tracking:
            self.result.notes.append(up.tracking)
        say(f"uploaded {up.items} mission items, downloaded and verified")
        note = await standing_note(link, self.mission)
        if note:
            say(f"warning: {note}")
            self.result.notes.append(note)

    async def start_logging(self, rate_hz: float, tally: FleetTally | None) -> None:
        watch = WindWatch(self.plan, _fixed_wing_airspeeds(self.plan, self.result.upload))
        self.logger = asyncio.create_task(
            record(
                self.link,
                self.plan,
                self.out,
                stop=self.stop,
                rate_hz=rate_hz,
                result=self.result.log,
                watch=watch,
                tally=tally,
            )
        )

    async def get_ready(self) -> None:
        from mavplan.vehicle.flight import ready_to_arm

        await self._beside_logger(ready_to_arm(self.link))

    async def arm(self) -> None:
        from mavplan.vehicle.flight import arm_now

        await self._beside_logger(arm_now(self.link))
        self.armed = True
        say(f"armed {self.link.name}")

    async def disarm(self) -> None:
        from mavsdk.plugins.action import ActionError

        try:
            await self.link.action.disarm()
            say("disarmed")
        except ActionError as exc:
            say(f"warning: {self.link.name} refused to disarm: {exc.result.name}")

    async def fly(self) -> None:
        """Take off, run the mission and log it to its end; a failure ends the flight "failed"
        with its error (said in a fleet, raised by ``fly`` alone)."""
        from mavplan.vehicle.flight import arm_now, operate

        try:
            if not await self.link.telemetry.armed():
                say("disarmed itself, armed too long on the ground: arming again")
                await self._beside_logger(arm_now(self.link))
            self.result.end = await self._beside_logger(operate(self.link, self.mission))
            self.stop.set()
            await self.logger
        except MavplanError as exc:
            self.result.end, self.result.error = "failed", exc
            await cancel(self.logger)  # its log ends here
            if self.vid:
                say(f"failed in flight: {exc}")

    async def _beside_logger(self, step: Awaitable[T]) -> T:
        """``step``'s result; LinkError when the logger ends first (its own error, if any)."""
        task = asyncio.ensure_future(step)
        try:
            await asyncio.wait({self.logger, task}, return_when=asyncio.FIRST_COMPLETED)
            if self.logger.done():
                self.logger.result()  # raises the logger's LinkError
                raise LinkError("the telemetry logger stopped before the flight ended")
            return task.result()
        finally:
            await cancel(task)

    def finish(self) -> None:
        """After the flight: a fixed wing that did not hold its set speed is warned about."""
        result, uav = self.result, self.plan.scenario.uav
        fixed_wing = result.upload is not None and result.upload.vehicle == "fixedwing"
        if not fixed_wing or not self.plan.scenario.wind.calm:
            return  # in a planned wind each leg has its own airspeed
        note = held_speed_note(self.out, uav.v_max_m_s, result.upload.speed.effective_m_s)
        if note and result.end in ("landed", "loitering"):
            said = SPEAKER.set(self.vid)
            say(f"warning: {note}")
            SPEAKER.reset(said)
            result.notes.append(note)


async def _each(flights: list[Flight], step: Callable[[Flight], Awaitable[None]]) -> None:
    """Run ``step`` for every flight at once, each in its vehicle's name (``SPEAKER``); once all
    have ended, raise the first error, naming every vehicle that failed (in a fleet)."""

    async def named(f: Flight) -> None:
        SPEAKER.set(f.vid)
        await step(f)

    outcomes = await asyncio.gather(*(named(f) for f in flights), return_exceptions=True)
    failed = [
        (f, e) for f, e in zip(flights, outcomes, strict=True) if isinstance(e, BaseException)
    ]
    if not failed:
        return
    first = failed[0][1]
    if not isinstance(first, MavplanError) or not failed[0][0].vid:
        raise first
    raise type(first)("; ".join(f"{f.vid}: {e}" for f, e in failed)) from None


def fly_at_once(
    flights: list[Flight], timeout_s: float, rate_hz: float, tally: FleetTally | None = None
) -> None:
    """Fly ``flights`` together in one event loop, phase by phase (``Flight``): every vehicle
    connected, then every one prepared, then logged, then ready to arm, then armed (at once, so
    that none waits armed on the ground for the others until it disarms itself), then flown.
    A failure before
    the flight phase stops all of them (those armed are disarmed) and is raised; Ctrl-C stops
    them and keeps every log."""

    async def main() -> None:
        async with contextlib.AsyncExitStack() as stack:
            try:
                try:
                    await _each(flights, lambda f: f.connect(stack, timeout_s))
                    await _each(flights, Flight.prepare)
                    await _each(flights, lambda f: f.start_logging(rate_hz, tally))
                    await _each(flights, Flight.get_ready)
                    await _each(flights, Flight.arm)
                except MavplanError as exc:
                    armed = [f for f in flights if f.armed]
                    await _each(armed, Flight.disarm)
                    if len(flights) == 1:
                        raise
                    again = f", {', '.join(f.vid for f in armed)} disarmed again" if armed else ""
                    raise type(exc)(f"{exc}: no vehicle of the fleet took off{again}") from None
                await _each(flights, Flight.fly)
            finally:
                await cancel(*(f.logger for f in flights if f.logger is not None))

    try:
        with contextlib.suppress(KeyboardInterrupt):
            asyncio.run(main())
    finally:
        if tally is not None:
            tally.line.close()
    for f in flights:
        f.finish()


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
