"""MAVLink mission items: the commands and frames mavplan writes, ``MissionItem``, and what each
autopilot keeps of an item when it stores it (PX4's and ArduPilot's stored forms), which uploads
are verified against and the built-in vehicle hands back."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

Firmware = Literal["px4", "ardupilot"]
VehicleKind = Literal["multirotor", "fixedwing"]
EndAction = Literal["land", "rtl", "loiter"]

# MAVLink enums used here (common.xml); pymavlink's mavutil.mavlink has the same values.
MAV_FRAME_GLOBAL = 0
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_FRAME_GLOBAL_INT = 5
MAV_FRAME_GLOBAL_RELATIVE_ALT_INT = 6
MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_LOITER_UNLIM = 17
MAV_CMD_NAV_LOITER_TIME = 19
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_DO_JUMP = 177
MAV_CMD_DO_CHANGE_SPEED = 178

COMMAND_NAMES = {
    MAV_CMD_NAV_WAYPOINT: "NAV_WAYPOINT",
    MAV_CMD_NAV_LOITER_UNLIM: "NAV_LOITER_UNLIM",
    MAV_CMD_NAV_RETURN_TO_LAUNCH: "NAV_RETURN_TO_LAUNCH",
    MAV_CMD_NAV_LAND: "NAV_LAND",
    MAV_CMD_NAV_TAKEOFF: "NAV_TAKEOFF",
    MAV_CMD_DO_CHANGE_SPEED: "DO_CHANGE_SPEED",
}
POSITION_COMMANDS = frozenset(
    {MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LOITER_UNLIM, MAV_CMD_NAV_LAND, MAV_CMD_NAV_TAKEOFF}
)
"""Commands whose x/y/z are a position (the others carry no location)."""

# How PX4 stores a mission item and hands it back on download (mavlink_mission.cpp,
# parse_mavlink_mission_item / format_mavlink_mission_item, seen on PX4 1.17 SIH): an item in a
# global frame keeps its position, but only the params its command has a field for (the others
# come back 0), its heading param4 is stored in radians wrapped to [0, 2π) and handed back in
# degrees, and its frame comes back as the _INT twin, because MISSION_ITEM_INT carries it.
# MISSION-frame items (DO_CHANGE_SPEED, RTL) come back as sent.
PX4_INT_FRAME = {
    MAV_FRAME_GLOBAL: MAV_FRAME_GLOBAL_INT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT: MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    MAV_FRAME_GLOBAL_INT: MAV_FRAME_GLOBAL_INT,
    MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
}
"""Frame PX4 hands back over MISSION_ITEM_INT for each frame it takes a position in."""
PX4_KEPT_PARAMS = {
    MAV_CMD_NAV_WAYPOINT: (1, 2, 4),  # hold time, acceptance radius, yaw (not the pass radius)
    MAV_CMD_NAV_LOITER_UNLIM: (3, 4),  # loiter radius, yaw
    MAV_CMD_NAV_LAND: (2, 4),  # precision-land mode, yaw (not the abort altitude)
    MAV_CMD_NAV_TAKEOFF: (4,),  # yaw only: the takeoff pitch is not kept
}
"""Positioned commands -> the params (1..4) PX4 stores and hands back; param4 is a heading."""


def px4_stored_form(
    frame: int, command: int, params: tuple[float, float, float, float]
) -> tuple[int, tuple[float, float, float, float]]:
    """(frame, param1..4) PX4 hands an item back with, the heading param4 not yet wrapped."""
    if frame not in PX4_INT_FRAME:
        return frame, params
    kept = PX4_KEPT_PARAMS.get(command, (1, 2, 3, 4))
    p1, p2, p3, p4 = (v if i in kept else 0.0 for i, v in enumerate(params, 1))
    return PX4_INT_FRAME[frame], (p1, p2, p3, p4)


@dataclass(frozen=True)
class MissionItem:
    """One MAVLink mission item (MISSION_ITEM_INT fields), degrees and metres."""

    seq: int
    frame: int
    command: int
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    lat_deg: float = 0.0
    lon_deg: float = 0.0
    alt_m: float = 0.0
    current: int = 0
    autocontinue: int = 1
    sensor_id: str | None = None

    @property
    def x_int(self) -> int:
        """Latitude as MAVLink's degrees·1e7 integer."""
        return round(self.lat_deg * 1e7)

    @property
    def y_int(self) -> int:
        """Longitude as MAVLink's degrees·1e7 integer."""
        return round(self.lon_deg * 1e7)

    @property
    def has_position(self) -> bool:
        """True when x/y/z are a location (a NAV command in a global frame)."""
        return self.command in POSITION_COMMANDS and self.frame != MAV_FRAME_MISSION

    @property
    def name(self) -> str:
        """Short MAVLink command name, e.g. ``NAV_WAYPOINT``."""
        return COMMAND_NAMES.get(self.command, f"MAV_CMD_{self.command}")

    def matches(
        self, other: MissionItem, *, latlon_tol_deg: float = 1e-7, rel_tol: float = 1e-6
    ) -> bool:
        """Same MAVLink item: integer fields equal, lat/lon within ``latlon_tol_deg``, params and
        altitude equal to ``rel_tol`` (MAVLink carries them as float32), NaN equal to NaN.
        ``sensor_id`` is ours, not MAVLink's, and is not compared."""
        ints = ("seq", "frame", "command", "current", "autocontinue")
        if any(getattr(self, k) != getattr(other, k) for k in ints):
            return False
        if not (
            abs(self.lat_deg - other.lat_deg) <= latlon_tol_deg
            and abs(self.lon_deg - other.lon_deg) <= latlon_tol_deg
        ):
            return False
        for k in ("param1", "param2", "param3", "param4", "alt_m"):
            a, b = getattr(self, k), getattr(other, k)
            if not (
                (math.isnan(a) and math.isnan(b))
                or math.isclose(a, b, rel_tol=rel_tol, abs_tol=1e-6)
            ):
                return False
        return True


# ------------------------------------------------------------------ what ArduPilot stores

RawFields = tuple[int, tuple[float, float, float, float], int, int, float]
"""(frame, (param1..param4), x, y, z) of a MISSION_ITEM_INT."""

_AP_LOCATION_COMMANDS = frozenset(
    {
        MAV_CMD_NAV_WAYPOINT,
        MAV_CMD_NAV_LOITER_UNLIM,
        MAV_CMD_NAV_LOITER_TIME,
        MAV_CMD_NAV_LAND,
        MAV_CMD_NAV_TAKEOFF,
    }
)
_AP_RELATIVE_FRAMES = {MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT}
_AP_ABSOLUTE_FRAMES = {MAV_FRAME_GLOBAL, MAV_FRAME_MISSION, MAV_FRAME_GLOBAL_INT}


def _u16(v: float) -> float:
    """A float stored in ArduPilot's uint16 ``p1`` (C conversion: truncation, x86 wrap-around)."""
    return float(int(v) & 0xFFFF)


def ardupilot_stored(
    vehicle: VehicleKind,
    command: int,
    frame: int,
    params: tuple[float, float, float, float],
    x: int,
    y: int,
    z: float,
) -> RawFields | None:
    """The fields ArduPilot hands back for an uploaded MISSION_ITEM_INT, or None for a command
    this model does not cover.

    ArduPilot (AP_Mission::mavlink_int_to_mission_cmd / mission_cmd_to_mavlink_int, 4.7) keeps
    only some params per command, in its own integer types, and re-creates the others as 0:
    NAV_WAYPOINT keeps param1 (delay, whole seconds) on ArduCopter and param2/param3
    (acceptance/pass-by radius, whole metres up to 255) on ArduPlane; NAV_TAKEOFF param1
    (pitch, whole degrees); NAV_LAND param1 (abort altitude, whole metres) and only the sign of
    param4 (-1 or 1); NAV_LOITER_UNLIM param3 (radius, whole metres, with its sign);
    NAV_LOITER_TIME param1 (whole seconds), the sign of param3 and param4 > 0;
    DO_CHANGE_SPEED param1 (a byte) with param2/param3 as floats; DO_JUMP param1/param2 as
    integers. A location keeps x and y and the altitude in whole centimetres (truncated), in
    frame GLOBAL_RELATIVE_ALT or GLOBAL (MISSION and the _INT frames become GLOBAL or
    GLOBAL_RELATIVE_ALT); any other command comes back in frame GLOBAL with x = y = z = 0.
    Values are float32, as MAVLink carries them.
    """
    f32 = np.float32
    p1, p2, p3, p4 = (float(f32(v)) for v in params)
    if not all(math.isfinite(v) for v in (p1, p2, p3)) or math.isinf(p4):
        return None  # refused on upload (MAV_MISSION_INVALID_PARAMn): never stored
    out = [0.0, 0.0, 0.0, 0.0]
    if command == MAV_CMD_NAV_WAYPOINT:
        if vehicle == "fixedwing":
            out[1], out[2] = min(255.0, _u16(p2)), min(255.0, _u16(p3))
        else:
            out[0] = _u16(p1)
    elif command == MAV_CMD_NAV_LOITER_UNLIM:
        out[2] = -_u16(abs(p3)) if p3 < 0 else _u16(abs(p3))
    elif command == MAV_CMD_NAV_LOITER_TIME:
        out[0], out[2], out[3] = _u16(p1), (-1.0 if p3 < 0 else 1.0), float(p4 > 0)
    elif command == MAV_CMD_NAV_LAND:
        out[0], out[3] = _u16(p1), (-1.0 if p4 < 0 else 1.0)
    elif command == MAV_CMD_NAV_TAKEOFF:
        out[0] = _u16(p1)
    elif command == MAV_CMD_DO_CHANGE_SPEED:
        out[0], out[1], out[2] = float(int(p1) & 0xFF), p2, p3
    elif command == MAV_CMD_DO_JUMP:
        out[0], out[1] = _u16(p1), float(np.int16(int(p2) & 0xFFFF))
    elif command != MAV_CMD_NAV_RETURN_TO_LAUNCH:
        return None
    if command not in _AP_LOCATION_COMMANDS:
        return MAV_FRAME_GLOBAL, (out[0], out[1], out[2], out[3]), 0, 0, 0.0
    if frame in _AP_RELATIVE_FRAMES:
        stored_frame = MAV_FRAME_GLOBAL_RELATIVE_ALT
    elif frame in _AP_ABSOLUTE_FRAMES:
        stored_frame = MAV_FRAME_GLOBAL
    else:
        return None
    alt_cm = np.int32(f32(z) * f32(100.0))  # C float -> int32 truncates towards zero
    return stored_frame, (out[0], out[1], out[2], out[3]), x, y, float(f32(alt_cm) / f32(100.0))


def stored_form(
    firmware: Firmware,
    vehicle: VehicleKind,
    command: int,
    frame: int,
    params: tuple[float, float, float, float],
    x: int,
    y: int,
    z: float,
) -> RawFields:
    """The fields an autopilot hands an uploaded MISSION_ITEM_INT back with: PX4's stored form
    (``px4_stored_form``, its heading param4 not yet wrapped) or ArduPilot's
    (``ardupilot_stored``; the item's own fields for a command that model does not cover). The
    upload check and the built-in vehicle both take it from here."""
    if firmware == "px4":
        stored_frame, kept = px4_stored_form(frame, command, params)
        return stored_frame, kept, x, y, z
    stored = ardupilot_stored(vehicle, command, frame, params, x, y, z)
    return (frame, params, x, y, z) if stored is None else stored
