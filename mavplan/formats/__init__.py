"""Mission files, one module per format, each with ``write(mission, path)`` and ``read(path)``.

========== =================== ============================================================
format     module              opened by
========== =================== ============================================================
plan       ``qgc_plan``        QGroundControl (Plan view > Open), MAVSDK's QGC importer
waypoints  ``waypoints``       Mission Planner, MAVProxy (``wp load``), QGroundControl, pymavlink
geojson    ``geojson``         QGIS, geojson.io, any GIS (sensors, disks, path, visited flags)
kml        ``kml``             Google Earth (same layers as GeoJSON)
========== =================== ============================================================

GeoJSON and KML also take the Plan (``write(mission, path, plan=plan)``) to draw the sensors,
their disks and which of them the path visits.
"""

from __future__ import annotations

import math
from importlib import import_module
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

from mavplan.errors import InputError
from mavplan.ioutil import is_number
from mavplan.items import (
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_LOITER_UNLIM,
    MAV_CMD_NAV_RETURN_TO_LAUNCH,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    Firmware,
    MissionItem,
    VehicleKind,
)
from mavplan.mission import SPEED_TYPE_GROUND, VehicleProfile
from mavplan.wind import CALM, Wind

if TYPE_CHECKING:
    from mavplan.mission import Mission
    from mavplan.planning.result import Plan

FORMATS = {"plan": "qgc_plan", "waypoints": "waypoints", "geojson": "geojson", "kml": "kml"}
EXTENSIONS = {"plan": ".plan", "waypoints": ".waypoints", "geojson": ".geojson", "kml": ".kml"}


def module(fmt: str) -> ModuleType:
    """The module for format name ``fmt`` (plan, waypoints, geojson, kml)."""
    if fmt not in FORMATS:
        raise InputError(f"unknown mission format {fmt!r} (choose from {', '.join(FORMATS)})")
    return import_module(f"mavplan.formats.{FORMATS[fmt]}")


def format_of(path: str | Path) -> str:
    """The format name a file's extension stands for."""
    suffix = Path(path).suffix.lower()
    for fmt, ext in EXTENSIONS.items():
        if suffix == ext or (fmt == "geojson" and suffix == ".json"):
            return fmt
    raise InputError(
        f"{path}: unknown mission file extension {suffix!r} "
        f"(expected {', '.join(EXTENSIONS.values())})"
    )


def write(mission: Mission, path: str | Path, plan: Plan | None = None) -> Path:
    """Write ``mission`` in the format its extension names; ``plan`` adds the sensor layers."""
    fmt = format_of(path)
    mod = module(fmt)
    return (
        mod.write(mission, path, plan=plan)
        if fmt in ("geojson", "kml")
        else mod.write(mission, path)
    )


def read(path: str | Path) -> Mission:
    """Read a mission file of any of the formats, chosen by extension."""
    return module(format_of(path)).read(path)


def nan_to_none(v: float) -> float | None:
    """JSON has no NaN: QGroundControl and GeoJSON write it as null."""
    return None if math.isnan(v) else v


def infer_profile(
    items: list[MissionItem] | tuple[MissionItem, ...], firmware: Firmware, vehicle: VehicleKind
) -> VehicleProfile:
    """The VehicleProfile a mission's items imply: end action from the last item (a mission
    that just ends makes both autopilots hold position: loiter), acceptance radius from the last
    waypoint that sets one (the end point keeps the profile's where a turn-aware fixed-wing
    mission sets the others to where its turns start), fixed-wing takeoff pitch and loiter
    radius where present."""
    default = VehicleProfile()
    last = items[-1].command if items else None
    end_action = {
        MAV_CMD_NAV_LAND: "land",
        MAV_CMD_NAV_RETURN_TO_LAUNCH: "rtl",
    }.get(last, "loiter")
    acc = next(
        (
            it.param2
            for it in reversed(items)
            if it.command == MAV_CMD_NAV_WAYPOINT and it.param2 > 0
        ),
        default.acceptance_radius_m,
    )
    fixed_wing = vehicle == "fixedwing"
    pitch = next(
        (it.param1 for it in items if it.command == MAV_CMD_NAV_TAKEOFF and 0 < it.param1 <= 45),
        default.takeoff_pitch_deg,
    )
    loiter = next(
        (it.param3 for it in items if it.command == MAV_CMD_NAV_LOITER_UNLIM and it.param3 > 0),
        default.loiter_radius_m,
    )
    return VehicleProfile(
        firmware=firmware,
        vehicle=vehicle,
        end_action=end_action,
        acceptance_radius_m=acc,
        takeoff_pitch_deg=pitch if fixed_wing else default.takeoff_pitch_deg,
        loiter_radius_m=loiter if fixed_wing else default.loiter_radius_m,
    )


def speed_of(items: list[MissionItem] | tuple[MissionItem, ...]) -> float:
    """The first ground-speed DO_CHANGE_SPEED's speed (m/s), 0 when the mission sets none (a
    fixed wing's mission in wind sets airspeeds only)."""
    return next(
        (
            it.param2
            for it in items
            if it.command == MAV_CMD_DO_CHANGE_SPEED
            and it.param1 == SPEED_TYPE_GROUND
            and it.param2 > 0
        ),
        0.0,
    )


def wind_json(mission: Mission) -> dict[str, dict[str, float]]:
    """``{"wind": {speed_m_s, from_deg}}`` for a file's mavplan metadata, ``{}`` in still air (whose
    files stay as they were)."""
    return {} if mission.wind.calm else {"wind": mission.wind.to_json()}


def wind_of(path: Path, meta: dict) -> Wind:
    """The ``wind`` of a file's mavplan metadata (CALM without one); InputError naming the file
    and the key otherwise."""
    w = meta.get("wind")
    if w is None:
        return CALM
    if not isinstance(w, dict) or not all(is_number(w.get(k)) for k in ("speed_m_s", "from_deg")):
        raise InputError(
            f"{path}: mavplan wind must be {{speed_m_s, from_deg}} (numbers), got {w!r}"
        )
    wind = Wind(float(w["speed_m_s"]), float(w["from_deg"]))
    wind.validate(f"{path}: mavplan wind.speed_m_s", f"{path}: mavplan wind.from_deg")
    return wind


__all__ = ["EXTENSIONS", "FORMATS", "format_of", "module", "read", "write"]
