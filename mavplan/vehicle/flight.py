"""Fly an uploaded mission: arm, take off, start, and follow it to its end while logging.

The sequence works on PX4 and ArduPilot alike: wait for a home position (ArduPilot's
``is_global_position_ok`` never turns true under MAVSDK, so on ArduPilot the EKF's own
EKF_STATUS_REPORT is awaited: ArduCopter arms on a predicted position, with home set, seconds
before its EKF has the absolute one that GUIDED and take-off need), arm,
start the mission, and wait until it has completed and the vehicle has landed (land/RTL) or
reached its final loiter point. An ArduCopter first takes off to the mission altitude in its own
takeoff mode, as it starts AUTO from the air; PX4 takes off from the mission's NAV_TAKEOFF item
(its takeoff action stops at ``MIS_TAKEOFF_ALT``, documented up to 80 m, below a 100 m mission).
"""

from __future__ import annotations

import asyncio
import contextlib
import math
from collections import deque
from collections.abc import AsyncGenerator, AsyncIterator, Callable, Iterable
from typing import TYPE_CHECKING, Any, TypeVar

from mavplan import mission as mv
from mavplan.errors import LinkError
from mavplan.progress import say

if TYPE_CHECKING:
    from mavplan.vehicle.link import Link

T = TypeVar("T")

HOME_TIMEOUT_S = 90.0
POSITION_TIMEOUT_S = 90.0
MSG_EKF_STATUS_REPORT = 193
EKF_STATUS_INTERVAL_US = 200_000
EKF_POS_HORIZ_ABS = 16
EKF_CONST_POS_MODE = 128
MAV_CMD_SET_MESSAGE_INTERVAL = 511
MAV_CMD_DO_SET_MODE = 176
ARDUCOPTER_GUIDED = 4
ARM_TIMEOUT_S = 30.0
LOITER_REACH = 1.5
"""A fixed wing is at its final loiter once within this many loiter radii of the centre: real
ArduPlane (SITL plane at 21 m/s) circles an 80 m loiter at 94 m, and may have passed the
centre before the last item is reported."""
CLIMB_RATE_FLOOR_M_S = 0.5
"""Slowest climb the takeoff wait allows for before giving up (wall-clock seconds per metre)."""


async def first(
    stream: AsyncGenerator[T, None], ok: Callable[[T], bool], timeout_s: float | None, what: str
) -> T:
    """The first value of ``stream`` for which ``ok`` holds; LinkError after ``timeout_s``
    (None: no limit)."""

    async def scan() -> T:
        async for value in stream:
            if ok(value):
                return value
        raise LinkError(f"the vehicle stopped reporting while waiting for {what}")

    try:
        return await asyncio.wait_for(scan(), timeout_s)
    except TimeoutError:
        raise LinkError(f"timed out after {timeout_s:g} s waiting for {what}") from None
    finally:
        await stream.aclose()


async def command_long(link: Link, command: int, *params: float) -> int:
    """Send COMMAND_LONG ``command`` with up to seven params (the rest 0) to the autopilot and
    return the MAV_RESULT of its COMMAND_ACK; LinkError when none comes."""
    import json

    from mavsdk.plugins.mavlink_direct import MavlinkDirectError, MavlinkMessage

    target = await link.system.get_system_id()
    fields: dict[str, float] = {"target_system": target, "target_component": 1}
    fields |= {"command": command, "confirmation": 0}
    fields |= {f"param{k}": float(v) for k, v in enumerate((*params, 0, 0, 0, 0, 0, 0, 0)[:7], 1)}
    try:
        ack = await link.mavlink_direct.send_command(
            MavlinkMessage("COMMAND_LONG", 0, 0, target, 1, json.dumps(fields))
        )
    except MavlinkDirectError as exc:
        raise LinkError(f"{link.name} did not answer command {command}: {exc}") from None
    return int(json.loads(ack.fields_json)["result"])


async def ekf_flags(link: Link) -> AsyncGenerator[int, None]:
    """ArduPilot's EKF_STATUS_REPORT flags, asked for at 5 Hz, as they arrive."""
    import json

    result = await command_long(
        link, MAV_CMD_SET_MESSAGE_INTERVAL, MSG_EKF_STATUS_REPORT, EKF_STATUS_INTERVAL_US
    )
    if result != 0:
        raise LinkError(f"{link.name} refused to send EKF_STATUS_REPORT (MAV_RESULT {result})")
    stream = link.mavlink_direct.subscribe_message("EKF_STATUS_REPORT")
    try:
        async for m in stream:
            yield int(json.loads(m.fields_json)["flags"])
    finally:
        await stream.aclose()


def has_position(flags: int) -> bool:
    """EKF_STATUS_REPORT flags with an absolute horizontal position, not in constant-position
    mode: what ArduPilot's GUIDED, AUTO and take-off need."""
    return bool(flags & EKF_POS_HORIZ_ABS) and not flags & EKF_CONST_POS_MODE


async def wait_for_ekf_position(link: Link) -> None:
    """ArduPilot: wait until its EKF has an absolute horizontal position (``has_position``)."""
    await first(
        ekf_flags(link),
        has_position,
        POSITION_TIMEOUT_S,
        f"{link.name}'s EKF to have an absolute position",
    )


async def arm(link: Link, timeout_s: float = ARM_TIMEOUT_S) -> None:
    """Wait until the vehicle can arm (``ready_to_arm``), then arm it (``arm_now``)."""
    await ready_to_arm(link)
    await arm_now(link, timeout_s)


async def ready_to_arm(link: Link) -> None:
    """Wait for a home position (and on ArduPilot an EKF position; an ArduCopter is then
    switched to GUIDED, where it arms and takes off)."""
    await first(
        link.telemetry.subscribe_health(),
        lambda h: h.is_home_position_ok,
        HOME_TIMEOUT_S,
        f"{link.name} to report a home position",
    )
    if link.firmware == "ardupilot":
        await wait_for_ekf_position(link)
        if link.vehicle == "multirotor":
            await guided(link)


async def arm_now(link: Link, timeout_s: float = ARM_TIMEOUT_S) -> None:
    """Arm, retrying for ``timeout_s`` wall seconds while the autopilot refuses (LinkError with
    its reasons then), and wait until its telemetry says armed: from then on, telemetry that
    says disarmed means the vehicle disarmed itself (PX4's COM_DISARM_PRFLT, ArduCopter's
    DISARM_DELAY: 10 s armed on the ground without taking off)."""
    from mavsdk.plugins.action import ActionError

    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout_s
    async with status_texts(link) as said:
        while True:
            try:
                await link.action.arm()
                break
            except ActionError as exc:
                if loop.time() > deadline:
                    reasons = await arming_problems(link) or whole_texts(said)
                    why = f"; it said: {' | '.join(reasons)}" if reasons else ""
                    raise LinkError(
                        f"{link.name} refused to arm for {timeout_s:g} s: {exc.result.name}{why}"
                    ) from None
            await asyncio.sleep(1.0)
    await first(
        link.telemetry.subscribe_armed(), bool, timeout_s, f"{link.name} to report itself armed"
    )


async def guided(link: Link) -> None:
    """ArduCopter: switch to GUIDED, where it arms and takes off. Left in AUTO by a mission
    flown before (or in RTL or LAND), MAVSDK's arm() would first switch it to BRAKE, where it
    refuses to arm ("Arm: BRAKE mode not armable"): a second flight never started."""
    from mavsdk.plugins.telemetry import FlightMode

    result = await command_long(link, MAV_CMD_DO_SET_MODE, 1, ARDUCOPTER_GUIDED)
    if result != 0:
        raise LinkError(f"{link.name} refused GUIDED mode (MAV_RESULT {result})")
    # arm() decides on the mode of the last heartbeat MAVSDK saw (GUIDED is its OFFBOARD)
    await first(
        link.telemetry.subscribe_flight_mode(),
        lambda mode: mode == FlightMode.OFFBOARD,
        POSITION_TIMEOUT_S,
        f"{link.name} to report GUIDED mode",
    )


async def arming_problems(link: Link, wait_s: float = 5.0) -> list[str]:
    """PX4: the problems its health and arming checks report in the current mode when it cannot
    arm there (its STATUSTEXT says only "Resolve system health failures first"); none on
    ArduPilot, which says each "PreArm: ..." as a STATUSTEXT, or when MAVSDK has no report
    within ``wait_s`` (it has one about half a second after connecting)."""
    from mavsdk.plugins.events import EventsError

    if link.firmware != "px4":
        return []
    loop = asyncio.get_running_loop()
    deadline = loop.time() + wait_s
    while (left := deadline - loop.time()) > 0:
        try:
            report = await asyncio.wait_for(link.events.get_health_and_arming_checks_report(), left)
        except (EventsError, TimeoutError):
            await asyncio.sleep(0.5)
            continue
        mode = report.current_mode_intention
        if mode.can_arm_or_run:
            return []
        return [f"{mode.mode_name}: {p.message}" for p in mode.problems]
    return []


def whole_texts(texts: Iterable[str]) -> list[str]:
    """``texts`` once each, without those held whole in another: MAVSDK 4.1 can hand on the
    first of PX4's texts over 50 bytes as its two chunks before the reassembled text."""
    once = list(dict.fromkeys(texts))
    return [t for t in once if not any(t != other and t in other for other in once)]


@contextlib.asynccontextmanager
async def status_texts(link: Link, keep: int = 6) -> AsyncIterator[deque[str]]:
    """The autopilot's last ``keep`` STATUSTEXT messages while the block runs (oldest first):
    the reasons PX4 and ArduPilot give for refusing a command ("PreArm: ...")."""
    texts: deque[str] = deque(maxlen=keep)

    async def listen() -> None:
        async for status in link.telemetry.subscribe_status_text():
            texts.append(status.text.strip())

    task = asyncio.create_task(listen())
    try:
        yield texts
    finally:
        task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await task


async def take_off(link: Link, altitude_m: float) -> None:
    """Take off to ``altitude_m`` above home and wait until within 5 % of it."""
    from mavsdk.plugins.action import ActionError

    try:
        await link.action.set_takeoff_altitude(altitude_m)
        await link.action.takeoff()
    except ActionError as exc:
        raise LinkError(f"{link.name} refused to take off: {exc.result.name}") from None
    await first(
        link.telemetry.subscribe_position(),
        lambda p: p.relative_altitude_m >= 0.95 * altitude_m,
        30.0 + altitude_m / CLIMB_RATE_FLOOR_M_S,
        f"the climb to {altitude_m:g} m",
    )


def _ends_on_ground(mission: mv.Mission) -> bool:
    """Whether ``mission`` ends with a landing (LAND or RTL), not a loiter at its end point."""
    return mission.items[-1].command in (mv.MAV_CMD_NAV_LAND, mv.MAV_CMD_NAV_RETURN_TO_LAUNCH)


async def wait_for_end(link: Link, mission: mv.Mission) -> str:
    """Wait until the mission is on its last item and the vehicle has landed (land/RTL end) or is
    at the final point (waypoint/loiter end); returns "landed" or "loitering"."""
    last = mission.items[-1]
    await first(
        link.mission_raw.subscribe_mission_progress(),
        lambda p: p.total > 0 and p.current >= p.total - 1,
        None,
        "the last mission item",
    )
    if _ends_on_ground(mission):
        from mavsdk.plugins.telemetry import LandedState

        await first(
            link.telemetry.subscribe_landed_state(),
            lambda s: s == LandedState.ON_GROUND,
            None,
            "the landing",
        )
        return "landed"
    from mavplan.geodesy import LocalFrame, Origin

    at = LocalFrame(Origin(last.lat_deg, last.lon_deg, 0.0))
    profile = mission.profile
    loiter = profile.loiter_radius_m * LOITER_REACH if profile.vehicle == "fixedwing" else 0.0
    reach = max(profile.acceptance_radius_m, loiter) + 1.0

    def near(p: Any) -> bool:
        x, y = at.to_enu(p.latitude_deg, p.longitude_deg)
        return math.hypot(float(x), float(y)) <= reach

    await first(link.telemetry.subscribe_position(), near, None, "the final point")
    return "loitering"


HEADING_TOLERANCE_DEG = 5.0
"""A fixed wing standing further than this off its mission's heading is said to: it climbs out
in the heading it stands in, beside the line through q0 that the mission's home was placed on."""


HEADING_RATE_HZ = 2.0
"""GLOBAL_POSITION_INT (its heading) asked for at this rate before arming: ArduPilot sends it
only once asked; the logger asks again at its own rate."""


async def standing_note(link: Link, mission: mv.Mission) -> str | None:
    """A fixed wing standing more than HEADING_TOLERANCE_DEG off the mission's heading (from
    home to its first waypoint, ``Mission.start_heading_deg``): a sentence with both headings;
    None otherwise (a multirotor, or a mission without a heading). Read before arming."""
    want = mission.start_heading_deg
    if link.vehicle != "fixedwing" or want is None:
        return None
    await link.telemetry.set_rate_position(HEADING_RATE_HZ)
    stands = (
        await first(
            link.telemetry.subscribe_heading(),
            lambda h: math.isfinite(h.heading_deg),
            HOME_TIMEOUT_S,
            f"{link.name} to report its heading",
        )
    ).heading_deg % 360.0
    off = (stands - want + 180.0) % 360.0 - 180.0
    if abs(off) <= HEADING_TOLERANCE_DEG:
        return None
    return (
        f"the plane stands at heading {stands:.1f}°, {abs(off):.1f}° off the mission's "
        f"{want:.1f}° (from home to its first waypoint): it climbs out in the heading it stands "
        f"in, off the line through q0; stand it in {want:.1f}° (SITL: the launchers' --mission, "
        f"or --home LAT,LON,ALT,{want:.1f})"
    )


async def cancel(*tasks: asyncio.Future) -> None:
    """Cancel those of ``tasks`` not done yet and wait until they are."""
    for task in tasks:
        if not task.done():
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task


DISARM_GRACE_S = 2.0
"""Wall seconds the mission's progress may lag a disarm before the disarm is taken as the end
of a mission not flown to its last item."""


async def _disarmed(link: Link, mission: mv.Mission) -> str:
    """Wait until the vehicle reports itself disarmed: "landed" when its mission was then on its
    last item (or got there within DISARM_GRACE_S) and ends on the ground; LinkError otherwise
    (it disarmed itself before take-off, or the mission was cut short)."""
    current = -1

    async def progress() -> None:
        nonlocal current
        async for p in link.mission_raw.subscribe_mission_progress():
            if p.total > 0:
                current = max(current, p.current - (p.total - 1))

    watch = asyncio.ensure_future(progress())
    try:
        await first(link.telemetry.subscribe_armed(), lambda armed: not armed, None, "a disarm")
        loop = asyncio.get_running_loop()
        deadline = loop.time() + DISARM_GRACE_S
        while current < 0 and loop.time() < deadline:
            await asyncio.sleep(0.1)
    finally:
        watch.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await watch
    if current >= 0 and _ends_on_ground(mission):
        return "landed"
    raise LinkError(
        f"{link.name} disarmed before its mission's end (an autopilot disarms a vehicle armed "
        "on the ground that does not take off within its delay, 10 s by default)"
    )


async def operate(link: Link, mission: mv.Mission) -> str:
    """On an armed vehicle: take off (ArduCopter), start the uploaded ``mission`` and wait for
    its end (``wait_for_end``), or for a disarm (``_disarmed``: the landing seen by it, when the
    landed state comes late; a vehicle that disarmed itself before it flew the mission fails)."""
    from mavsdk.plugins.mission_raw import MissionRawError

    if link.vehicle == "multirotor" and link.firmware == "ardupilot":
        alt = mission.altitude_m
        await take_off(link, alt)
        say(f"took off to {alt:g} m")
    try:
        await link.mission_raw.start_mission()
    except MissionRawError as exc:
        raise LinkError(f"{link.name} did not start the mission: {exc.result.name}") from None
    say("mission started")
    ends = [asyncio.ensure_future(wait_for_end(link, mission))]
    ends.append(asyncio.ensure_future(_disarmed(link, mission)))
    try:
        done, _ = await asyncio.wait(ends, return_when=asyncio.FIRST_COMPLETED)
    finally:
        await cancel(*ends)
    return done.pop().result()
