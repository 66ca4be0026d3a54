"""Mission Planner / MAVProxy ``.waypoints`` files ("QGC WPL 110"), written and read.

One header line ``QGC WPL 110``, then one tab-separated row per item: seq, current, frame,
command, param1..4, lat, lon, alt, autocontinue. Row 0 is always home (frame 0, absolute
altitude), as Mission Planner and ArduPilot expect; for an ArduPilot mission that row is the
mission's own item 0, for PX4 it is written from the mission's home and the items follow from
seq 1. Latitudes and longitudes carry 8 decimals (about 1 mm).

The format does not say which autopilot it is for, so ``read`` takes ``firmware`` (ArduPilot by
default, the format's home) and ``vehicle``.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

from mavplan.errors import InputError
from mavplan.formats import infer_profile, speed_of
from mavplan.ioutil import read_text, write_text_atomic
from mavplan.items import MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL, Firmware, MissionItem, VehicleKind
from mavplan.mission import Mission

HEADER = "QGC WPL 110"
FIELDS = (
    "seq",
    "current",
    "frame",
    "command",
    "param1",
    "param2",
    "param3",
    "param4",
    "lat",
    "lon",
    "alt",
    "autocontinue",
)


def _row(it: MissionItem, seq: int, current: int) -> str:
    def f(v: float, decimals: int) -> str:
        return "nan" if math.isnan(v) else f"{v:.{decimals}f}"

    cols = [str(seq), str(current), str(it.frame), str(it.command)]
    cols += [f(v, 8) for v in (it.param1, it.param2, it.param3, it.param4, it.lat_deg, it.lon_deg)]
    cols += [f(it.alt_m, 6), str(it.autocontinue)]
    return "\t".join(cols)


def to_text(mission: Mission) -> str:
    """The .waypoints text of ``mission`` (LF line endings)."""
    if mission.profile.firmware == "ardupilot":
        rows = list(mission.items)
    else:
        home = MissionItem(
            seq=0,
            frame=MAV_FRAME_GLOBAL,
            command=MAV_CMD_NAV_WAYPOINT,
            lat_deg=mission.home_lat_deg,
            lon_deg=mission.home_lon_deg,
            alt_m=mission.home_alt_m,
        )
        rows = [home, *mission.items]
    lines = [HEADER] + [_row(it, k, int(k == 0)) for k, it in enumerate(rows)]
    return "\n".join(lines) + "\n"


def write(mission: Mission, path: str | Path) -> Path:
    """Write ``mission`` as a QGC WPL 110 file, atomically."""
    return write_text_atomic(path, to_text(mission))


def read(
    path: str | Path, firmware: Firmware = "ardupilot", vehicle: VehicleKind = "multirotor"
) -> Mission:
    """Read a QGC WPL 110 file (ours, Mission Planner's with CRLF and 6-decimal home, MAVProxy's).
    For ``firmware="px4"`` row 0 becomes the mission's home and the items start at row 1."""
    path = Path(path)
    lines = read_text(path).splitlines()
    if not lines or lines[0].strip() != HEADER:
        first = lines[0].strip() if lines else ""
        raise InputError(f"{path} line 1: expected the header {HEADER!r}, got {first!r}")
    rows: list[MissionItem] = []
    for n, line in enumerate(lines[1:], start=2):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        cols = line.split()
        if len(cols) != len(FIELDS):
            raise InputError(
                f"{path} line {n}: expected {len(FIELDS)} tab-separated fields "
                f"({', '.join(FIELDS)}), got {len(cols)}"
            )
        rows.append(_parse_row(path, n, cols, len(rows)))
    if not rows:
        raise InputError(f"{path}: no rows after the header (row 0 must be home)")
    home = rows[0]
    # ArduPilot keeps home as item 0; for PX4 it is only the mission's home position.
    items = rows if firmware == "ardupilot" else [replace(it, seq=it.seq - 1) for it in rows[1:]]
    items = [replace(it, current=int(it.seq == 0)) for it in items]
    return Mission(
        items=tuple(items),
        profile=infer_profile(items, firmware, vehicle),
        home_lat_deg=home.lat_deg,
        home_lon_deg=home.lon_deg,
        home_alt_m=home.alt_m,
        cruise_speed_m_s=speed_of(items),
        name=path.stem,
    )


def _parse_row(path: Path, n: int, cols: list[str], index: int) -> MissionItem:
    ints, floats = {}, {}
    for name, text in zip(FIELDS, cols, strict=True):
        if name in ("seq", "current", "frame", "command", "autocontinue"):
            try:
                ints[name] = int(text)
            except ValueError:
                raise InputError(f"{path} line {n}: {name} is not an integer: {text!r}") from None
        else:
            try:
                floats[name] = float(text)
            except ValueError:
                raise InputError(f"{path} line {n}: {name} is not a number: {text!r}") from None
    if ints["seq"] != index:
        raise InputError(f"{path} line {n}: seq is {ints['seq']}, expected {index} (rows in order)")
    for name, bound in (("lat", 90.0), ("lon", 180.0)):
        if not abs(floats[name]) <= bound:
            raise InputError(
                f"{path} line {n}: {name} must be within ±{bound:g}°, got {floats[name]!r}"
            )
    if index == 0 and ints["command"] == 0:
        ints["command"] = MAV_CMD_NAV_WAYPOINT  # Mission Planner writes an unset home as command 0
    return MissionItem(
        seq=ints["seq"],
        frame=ints["frame"],
        command=ints["command"],
        param1=floats["param1"],
        param2=floats["param2"],
        param3=floats["param3"],
        param4=floats["param4"],
        lat_deg=floats["lat"],
        lon_deg=floats["lon"],
        alt_m=floats["alt"],
        current=ints["current"],
        autocontinue=ints["autocontinue"],
    )
