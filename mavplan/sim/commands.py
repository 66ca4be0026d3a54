"""The built-in vehicle's command protocol: COMMAND_LONG and COMMAND_INT decoded into calls on
its flight controller, mission, telemetry schedule and home, with each firmware's MAV_RESULT.

A command's COMMAND_ACK goes back on the link it came from; a message it asks for follows
the ACK there.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from mavplan.sim.autopilots import (
    MAV_RESULT_ACCEPTED,
    MAV_RESULT_DENIED,
    MAV_RESULT_FAILED,
    MAV_RESULT_UNSUPPORTED,
    Mode,
)
from mavplan.sim.telemetry import MSG_AUTOPILOT_VERSION, MSG_HOME_POSITION, REQUESTABLE

if TYPE_CHECKING:
    from mavplan.sim.vehicle import Port, SimVehicle

FORCE_MAGIC = 21196.0
"""param2 of MAV_CMD_COMPONENT_ARM_DISARM that skips the checks (and disarms in the air)."""

MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_DO_SET_MODE = 176
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_CMD_DO_SET_HOME = 179
MAV_CMD_DO_REPOSITION = 192
MAV_CMD_DO_SET_MISSION_CURRENT = 224
MAV_CMD_MISSION_START = 300
MAV_CMD_COMPONENT_ARM_DISARM = 400
MAV_CMD_GET_HOME_POSITION = 410
MAV_CMD_GET_MESSAGE_INTERVAL = 510
MAV_CMD_SET_MESSAGE_INTERVAL = 511
MAV_CMD_REQUEST_MESSAGE = 512
MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES = 520


def execute(
    v: SimVehicle, port: Port, command: int, p: list[float], int_frame: int | None
) -> tuple[int, Callable[[], object] | None]:
    """(MAV_RESULT, message to send after the ACK or None) for one command that came in on
    ``port``; ``p`` its seven params, ``int_frame`` the frame of a COMMAND_INT (else None)."""
    fc, f = v.fc, v.flavour
    if command == MAV_CMD_COMPONENT_ARM_DISARM:
        force = p[1] == FORCE_MAGIC
        if p[0] == 1.0:
            return fc.arm(force)[0], None
        return fc.disarm(force), None
    if command == MAV_CMD_DO_SET_MODE:
        mode = f.mode_from_set_mode(p[1], p[2]) if int(p[0]) & 1 else None
        if mode is None:
            return f.mode_denied_result, None
        return fc.set_mode(mode)[0], None
    if command == MAV_CMD_NAV_TAKEOFF:
        alt = p[6] if math.isfinite(p[6]) else None
        if alt is not None and f.autopilot == "px4":
            alt -= v.origin.alt_m + fc.home[2]  # PX4's takeoff altitude is AMSL
        return fc.takeoff(alt)[0], None
    if command == MAV_CMD_NAV_LAND:
        return fc.land()[0], None
    if command == MAV_CMD_NAV_RETURN_TO_LAUNCH:
        return fc.set_mode(Mode.RTL)[0], None
    if command == MAV_CMD_MISSION_START:
        first = int(p[0]) if math.isfinite(p[0]) and p[0] > 0 else 0
        return fc.mission.start(first)[0], None
    if command == MAV_CMD_DO_CHANGE_SPEED:
        return fc.change_speed(p[0], p[1]), None
    if command == MAV_CMD_DO_SET_MISSION_CURRENT:
        ok = math.isfinite(p[0]) and fc.mission.set_current(int(p[0]))
        return (MAV_RESULT_ACCEPTED if ok else MAV_RESULT_DENIED), None
    if command == MAV_CMD_DO_SET_HOME:
        return _set_home(v, p, int_frame), None
    if command == MAV_CMD_DO_REPOSITION:
        target = position_of(v, p, int_frame)
        if target is None:
            return MAV_RESULT_DENIED, None
        return fc.reposition(*target), None
    if command == MAV_CMD_SET_MESSAGE_INTERVAL:
        return port.streams.set_interval(int(p[0]), p[1], fc.t), None
    if command == MAV_CMD_GET_MESSAGE_INTERVAL:
        msg_id = int(p[0])
        interval = port.streams.interval_s(msg_id)
        us = -1 if interval is None else round(interval * 1e6)
        return MAV_RESULT_ACCEPTED, lambda: port.link.mav.message_interval_send(msg_id, us)
    if command in (
        MAV_CMD_REQUEST_MESSAGE,
        MAV_CMD_GET_HOME_POSITION,
        MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
    ):
        msg_id = {
            MAV_CMD_GET_HOME_POSITION: MSG_HOME_POSITION,
            MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: MSG_AUTOPILOT_VERSION,
        }.get(command, int(p[0]) if math.isfinite(p[0]) else -1)
        if msg_id not in REQUESTABLE:
            return MAV_RESULT_UNSUPPORTED, None
        if msg_id == MSG_HOME_POSITION and not fc.home_set:
            return MAV_RESULT_FAILED, None
        return MAV_RESULT_ACCEPTED, lambda: v.send(port, msg_id)
    return MAV_RESULT_UNSUPPORTED, None


def position_of(
    v: SimVehicle, p: list[float], int_frame: int | None
) -> tuple[float, float, float] | None:
    """(x, y, z) in the local frame from a command's lat/lon/alt, or None if invalid."""
    lat, lon, alt = p[4], p[5], p[6]
    if int_frame is not None:
        lat, lon = lat / 1e7, lon / 1e7
    if not (math.isfinite(lat) and math.isfinite(lon)) or (lat == 0 and lon == 0):
        return None
    x, y = v.frame.to_enu(lat, lon)
    if not math.isfinite(alt):
        z = v.fc.s.z
    elif int_frame in (3, 6):
        z = alt + v.fc.home[2]
    else:
        z = alt - v.origin.alt_m
    return float(x), float(y), z


def _set_home(v: SimVehicle, p: list[float], int_frame: int | None) -> int:
    s = v.fc.s
    if p[0] == 1.0:
        v.fc.set_home(s.x, s.y, s.z)
        return MAV_RESULT_ACCEPTED
    position = position_of(v, p, int_frame)
    if position is None:
        return MAV_RESULT_DENIED
    v.fc.set_home(*position)
    return MAV_RESULT_ACCEPTED
