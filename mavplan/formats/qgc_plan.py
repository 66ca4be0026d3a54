"""QGroundControl ``.plan`` files (JSON): write ours, read ours and those QGroundControl saves.

The layout follows QGroundControl's own loader (PlanMasterController::loadFromFile,
MissionController::_loadJsonMissionFileV2, SimpleMissionItem/MissionItem::load,
GeoFenceController::load, RallyPointController::load) and MAVSDK's importer: a top-level
``fileType`` "Plan", ``version`` 1 and ``groundStation``; ``mission`` version 2 with
``firmwareType``, ``vehicleType``, speeds, ``plannedHomePosition`` [lat, lon, alt AMSL] and
``items``; ``geoFence`` version 2 and ``rallyPoints`` version 2, which QGroundControl requires.

Home is not an item in a .plan: it is ``plannedHomePosition``. For ArduPilot, whose missions
carry home as item 0, the writer drops that item and the reader puts it back (as MAVSDK does).
Each item serving a sensor carries a ``mavplanSensorId`` key, and a plan made for a wind has a
top-level ``mavplan`` object holding it (``{"wind": {"speed_m_s", "from_deg"}}``): other tools
ignore both (QGroundControl's JsonHelper::validateKeys checks only the keys it knows; MAVSDK's
importer reads only ``mission``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from mavplan.errors import InputError
from mavplan.formats import infer_profile, nan_to_none, speed_of, wind_json, wind_of
from mavplan.ioutil import read_json, write_text_atomic
from mavplan.items import (
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MissionItem,
)
from mavplan.mission import Mission

FIRMWARE_TYPE = {"px4": 12, "ardupilot": 3}  # MAV_AUTOPILOT_PX4, MAV_AUTOPILOT_ARDUPILOTMEGA
VEHICLE_TYPE = {"multirotor": 2, "fixedwing": 1}  # MAV_TYPE_QUADROTOR, MAV_TYPE_FIXED_WING
ALTITUDE_MODE_RELATIVE, ALTITUDE_MODE_ABSOLUTE = 1, 2  # QGroundControl's AltMode enum
FENCE_ACTION_HOLD = 2  # QGCFencePolygon's default fenceAction
SENSOR_KEY = "mavplanSensorId"


def to_document(mission: Mission) -> dict[str, Any]:
    """The .plan JSON document of ``mission``."""
    p = mission.profile
    items = mission.items[1:] if p.firmware == "ardupilot" else mission.items
    fence = [[lat, lon] for lat, lon in mission.geofence]
    ours = wind_json(mission)
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "mavplan",
        "mission": {
            "version": 2,
            "firmwareType": FIRMWARE_TYPE[p.firmware],
            "vehicleType": VEHICLE_TYPE[p.vehicle],
            "cruiseSpeed": mission.cruise_speed_m_s,
            "hoverSpeed": mission.cruise_speed_m_s,
            "globalPlanAltitudeMode": ALTITUDE_MODE_RELATIVE,
            "plannedHomePosition": [mission.home_lat_deg, mission.home_lon_deg, mission.home_alt_m],
            "items": [_item(it, k + 1, mission.home_alt_m) for k, it in enumerate(items)],
        },
        "geoFence": {
            "version": 2,
            "circles": [],
            "polygons": (
                [
                    {
                        "version": 1,
                        "inclusion": True,
                        "fenceAction": FENCE_ACTION_HOLD,
                        "polygon": fence,
                    }
                ]
                if fence
                else []
            ),
        },
        "rallyPoints": {"version": 2, "points": []},
        **({"mavplan": ours} if ours else {}),
    }


def _item(it: MissionItem, jump_id: int, home_alt_m: float) -> dict[str, Any]:
    params = [it.param1, it.param2, it.param3, it.param4, it.lat_deg, it.lon_deg, it.alt_m]
    d: dict[str, Any] = {
        "type": "SimpleItem",
        "command": it.command,
        "frame": it.frame,
        "params": [nan_to_none(float(v)) for v in params],
        "autoContinue": bool(it.autocontinue),
        "doJumpId": jump_id,
    }
    if it.has_position:
        relative = it.frame == MAV_FRAME_GLOBAL_RELATIVE_ALT
        d["Altitude"] = it.alt_m
        d["AltitudeMode"] = ALTITUDE_MODE_RELATIVE if relative else ALTITUDE_MODE_ABSOLUTE
        # A number, never null: QGroundControl's loader types this key as a double.
        d["AMSLAltAboveTerrain"] = it.alt_m + home_alt_m if relative else it.alt_m
    if it.sensor_id is not None:
        d[SENSOR_KEY] = it.sensor_id
    return d


def write(mission: Mission, path: str | Path) -> Path:
    """Write ``mission`` as a QGroundControl .plan file, atomically."""
    doc = to_document(mission)
    return write_text_atomic(
        path, json.dumps(doc, indent=4, sort_keys=True, allow_nan=False) + "\n"
    )


# --------------------------------------------------------------------------- reading


class _Doc:
    """Typed access to a parsed document; every error names the file and the key."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, key: str, msg: str) -> InputError:
        return InputError(f"{self.path}: {key}: {msg}")

    def get(self, obj: dict, key: str, where: str, kind: type | tuple, default: Any = ...) -> Any:
        name = f"{where}.{key}" if where else key
        if key not in obj:
            if default is ...:
                raise self.fail(name, "missing")
            return default
        v = obj[key]
        if not isinstance(v, kind) or (isinstance(v, bool) and bool not in _kinds(kind)):
            raise self.fail(name, f"expected {_kind_name(kind)}, got {json.dumps(v)[:60]}")
        return v

    def number(self, v: Any, name: str, *, null: bool = False) -> float:
        if v is None and null:
            return math.nan
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.fail(name, f"expected a number{' or null' if null else ''}, got {v!r}")
        return float(v)


def _kinds(kind: type | tuple) -> tuple:
    return kind if isinstance(kind, tuple) else (kind,)


def _kind_name(kind: type | tuple) -> str:
    names = {
        dict: "an object",
        list: "an array",
        str: "a string",
        bool: "true/false",
        int: "a number",
        float: "a number",
    }
    return " or ".join(dict.fromkeys(names[k] for k in _kinds(kind)))


def read(path: str | Path) -> Mission:
    """Read a .plan written by us, QGroundControl or any tool following its format."""
    path = Path(path)
    root = read_json(path)
    d = _Doc(path)
    if not isinstance(root, dict):
        raise d.fail("(top level)", "expected a JSON object")
    if d.get(root, "fileType", "", str) != "Plan":
        raise d.fail("fileType", f'expected "Plan", got {root["fileType"]!r}')
    if d.get(root, "version", "", (int, float)) != 1:
        raise d.fail("version", f"only version 1 is supported, got {root['version']!r}")
    m = d.get(root, "mission", "", dict)
    if d.get(m, "version", "mission", (int, float)) != 2:
        raise d.fail("mission.version", f"only version 2 is supported, got {m['version']!r}")
    fw_type = d.get(m, "firmwareType", "mission", (int, float))
    # ArduPilot (3) carries home as item 0; PX4 (12), generic (0) and the rest keep it apart.
    firmware = "ardupilot" if fw_type == FIRMWARE_TYPE["ardupilot"] else "px4"
    vehicle = (
        "fixedwing" if d.get(m, "vehicleType", "mission", (int, float), 2) == 1 else "multirotor"
    )
    home = d.get(m, "plannedHomePosition", "mission", list)
    if len(home) != 3:
        raise d.fail("mission.plannedHomePosition", f"expected [lat, lon, alt], got {home!r}")
    home_lat, home_lon, home_alt = (
        d.number(v, f"mission.plannedHomePosition[{i}]") for i, v in enumerate(home)
    )
    fields: list[dict[str, Any]] = []
    if firmware == "ardupilot":
        fields.append(
            dict(
                frame=MAV_FRAME_GLOBAL,
                command=MAV_CMD_NAV_WAYPOINT,
                lat_deg=home_lat,
                lon_deg=home_lon,
                alt_m=home_alt,
            )
        )
    for i, raw in enumerate(d.get(m, "items", "mission", list)):
        fields.extend(_read_item(d, raw, f"mission.items[{i}]"))
    items = tuple(MissionItem(seq=k, current=int(k == 0), **f) for k, f in enumerate(fields))
    speed_key = "cruiseSpeed" if vehicle == "fixedwing" else "hoverSpeed"
    return Mission(
        items=items,
        profile=infer_profile(items, firmware, vehicle),
        home_lat_deg=home_lat,
        home_lon_deg=home_lon,
        home_alt_m=home_alt,
        cruise_speed_m_s=speed_of(items) or float(d.get(m, speed_key, "mission", (int, float), 0)),
        geofence=_read_fence(d, d.get(root, "geoFence", "", dict)),
        name=path.stem,
        wind=wind_of(path, d.get(root, "mavplan", "", dict, {})),
    )


def _read_item(d: _Doc, raw: Any, where: str) -> list[dict[str, Any]]:
    if not isinstance(raw, dict):
        raise d.fail(where, "expected an object")
    kind = d.get(raw, "type", where, str)
    if kind == "ComplexItem":
        # Surveys and scans: QGroundControl stores the items they expand to, as MAVSDK reads them.
        tsc = d.get(raw, "TransectStyleComplexItem", where, dict)
        sub = d.get(tsc, "Items", f"{where}.TransectStyleComplexItem", list)
        out = []
        for j, s in enumerate(sub):
            out.extend(_read_item(d, s, f"{where}.TransectStyleComplexItem.Items[{j}]"))
        return out
    if kind != "SimpleItem":
        raise d.fail(f"{where}.type", f'expected "SimpleItem" or "ComplexItem", got {kind!r}')
    params = d.get(raw, "params", where, list)
    if len(params) != 7:
        raise d.fail(f"{where}.params", f"expected 7 values, got {len(params)}")
    p = [d.number(v, f"{where}.params[{k}]", null=True) for k, v in enumerate(params)]
    command = d.get(raw, "command", where, (int, float))
    frame = d.get(raw, "frame", where, (int, float))
    if command != int(command) or frame != int(frame):
        raise d.fail(where, f"command and frame must be integers, got {command!r}, {frame!r}")
    sensor = raw.get(SENSOR_KEY)
    return [
        {
            "frame": int(frame),
            "command": int(command),
            "param1": p[0],
            "param2": p[1],
            "param3": p[2],
            "param4": p[3],
            # A null position means "none" (MAVSDK sends 0); a null altitude stays NaN.
            "lat_deg": 0.0 if math.isnan(p[4]) else p[4],
            "lon_deg": 0.0 if math.isnan(p[5]) else p[5],
            "alt_m": p[6],
            "autocontinue": int(d.get(raw, "autoContinue", where, bool)),
            "sensor_id": sensor if isinstance(sensor, str) else None,
        }
    ]


def _read_fence(d: _Doc, fence: dict) -> tuple[tuple[float, float], ...]:
    if fence.get("version") != 2:  # QGroundControl ignores version 1 fences too
        return ()
    for i, poly in enumerate(d.get(fence, "polygons", "geoFence", list)):
        where = f"geoFence.polygons[{i}]"
        if not isinstance(poly, dict):
            raise d.fail(where, "expected an object")
        if not d.get(poly, "inclusion", where, bool, True):
            continue
        pts = d.get(poly, "polygon", where, list)
        out = []
        for j, v in enumerate(pts):
            if not isinstance(v, list) or len(v) != 2:
                raise d.fail(f"{where}.polygon[{j}]", f"expected [lat, lon], got {v!r}")
            out.append(
                (
                    d.number(v[0], f"{where}.polygon[{j}][0]"),
                    d.number(v[1], f"{where}.polygon[{j}][1]"),
                )
            )
        return tuple(out)
    return ()
