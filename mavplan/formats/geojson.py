"""GeoJSON (RFC 7946) mission files for QGIS, geojson.io and any GIS.

A FeatureCollection; each feature's ``kind`` property says what it is:

- ``sensor``: Point, with ``id``, ``radius_m``, ``weight``, ``visited`` and, when visited,
  ``entry_distance_m`` (arc length along the path where its disk is first entered);
- ``disk``: Polygon, the sensor's communication disk as a geodesic circle, with ``visited``;
- ``planned_path``: LineString through every positioned mission item (takeoff to end);
- ``geofence``: Polygon, the inclusion fence;
- ``home``: Point at home, altitude above mean sea level, with ``heading_deg``: the mission's
  heading to stand in there, from home to the first waypoint (``Mission.start_heading_deg``);
- ``mission_item``: one per MAVLink item (Point, or no geometry for items without a position),
  with every MAVLink field, so that ``read`` rebuilds the Mission.

Sensors and disks need the Plan (``write(mission, path, plan=plan)``). The collection carries the
vehicle profile in a foreign member ``mavplan``, and the wind the plan was made for (when there
is one) there and on ``planned_path`` as ``wind``: {speed_m_s, from_deg}. Coordinates are
[lon, lat] (and altitude in metres: above home for mission items, above mean sea level for home),
rings counter-clockwise.
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mavplan.errors import InputError
from mavplan.formats import nan_to_none, wind_json, wind_of
from mavplan.geodesy import WGS84
from mavplan.ioutil import read_json, write_text_atomic
from mavplan.items import MissionItem
from mavplan.mission import Mission, VehicleProfile

if TYPE_CHECKING:
    from mavplan.planning.result import Plan

ITEM_FIELDS = (
    "seq",
    "frame",
    "command",
    "param1",
    "param2",
    "param3",
    "param4",
    "lat_deg",
    "lon_deg",
    "alt_m",
    "current",
    "autocontinue",
    "sensor_id",
)


def _feature(kind: str, geometry: dict | None, **props: Any) -> dict[str, Any]:
    return {"type": "Feature", "geometry": geometry, "properties": {"kind": kind, **props}}


def _ring(latlon: Any) -> list[list[float]]:
    ring = [[float(lon), float(lat)] for lat, lon in latlon]
    return ring if ring[0] == ring[-1] else [*ring, ring[0]]


def _ccw(ring: list[list[float]]) -> list[list[float]]:
    area2 = sum(a[0] * b[1] - b[0] * a[1] for a, b in itertools.pairwise(ring))
    return ring if area2 > 0 else ring[::-1]


def sensor_layers(plan: Plan) -> list[tuple[dict[str, Any], list[list[float]]]]:
    """For each sensor: its properties (centre as [lon, lat] in ``lonlat``) and its disk as a
    closed counter-clockwise ring of [lon, lat]; shared by the GeoJSON and KML writers."""
    frame = plan.scenario.frame()
    entry = dict(zip(plan.visited, plan.entry_distance_m, strict=True))
    out = []
    for s in plan.scenario.sensors:
        lat, lon = frame.to_geodetic(s.x_m, s.y_m)
        props = {
            "id": s.id,
            "radius_m": s.radius_m,
            "weight": s.weight,
            "visited": s.id in entry,
            "entry_distance_m": entry.get(s.id),
            "lonlat": [float(lon), float(lat)],
        }
        ring = _ring(frame.circle(s.x_m, s.y_m, s.radius_m))
        out.append((props, ring))
    return out


def path_length_m(mission: Mission) -> float:
    """Geodesic length of the mission's positioned legs, metres."""
    pts = mission.path_deg
    return float(WGS84.line_length(pts[:, 1], pts[:, 0])) if len(pts) > 1 else 0.0


def to_document(mission: Mission, plan: Plan | None = None) -> dict[str, Any]:
    """The GeoJSON FeatureCollection of ``mission`` (and of ``plan``'s sensors when given)."""
    feats: list[dict[str, Any]] = []
    if plan is not None:
        for props, ring in sensor_layers(plan):
            lonlat = props.pop("lonlat")
            feats.append(_feature("sensor", {"type": "Point", "coordinates": lonlat}, **props))
            feats.append(
                _feature(
                    "disk",
                    {"type": "Polygon", "coordinates": [ring]},
                    id=props["id"],
                    radius_m=props["radius_m"],
                    visited=props["visited"],
                )
            )
    path = [[lon, lat] for lat, lon in mission.path_deg.tolist()]
    path_props: dict[str, Any] = {"length_m": path_length_m(mission), **wind_json(mission)}
    if plan is not None:
        path_props.update(
            method=plan.method,
            k=plan.k,
            n=plan.scenario.n,
            visited=list(plan.visited),
            planned_length_m=plan.length_m,
            duration_s=plan.duration_s,
        )
    feats.append(
        _feature("planned_path", {"type": "LineString", "coordinates": path}, **path_props)
    )
    if mission.geofence:
        fence = _ccw(_ring(mission.geofence))
        feats.append(_feature("geofence", {"type": "Polygon", "coordinates": [fence]}))
    home = [mission.home_lon_deg, mission.home_lat_deg, mission.home_alt_m]
    feats.append(
        _feature(
            "home", {"type": "Point", "coordinates": home}, heading_deg=mission.start_heading_deg
        )
    )
    for it in mission.items:
        geom = (
            {"type": "Point", "coordinates": [it.lon_deg, it.lat_deg, it.alt_m]}
            if it.has_position
            else None
        )
        props = {k: getattr(it, k) for k in ITEM_FIELDS}
        props.update({k: nan_to_none(props[k]) for k in ("param1", "param2", "param3", "param4")})
        feats.append(_feature("mission_item", geom, name=it.name, **props))
    return {
        "type": "FeatureCollection",
        "mavplan": {
            "name": mission.name,
            "profile": asdict(mission.profile),
            "cruise_speed_m_s": mission.cruise_speed_m_s,
            "start_heading_deg": mission.start_heading_deg,
            **wind_json(mission),
        },
        "features": feats,
    }


def write(mission: Mission, path: str | Path, plan: Plan | None = None) -> Path:
    """Write ``mission`` (and ``plan``'s sensors, disks and visited flags) as GeoJSON."""
    doc = to_document(mission, plan)
    feats = doc.pop("features")
    head = json.dumps(doc, allow_nan=False)[:-1]  # one feature per line keeps it diffable
    body = ",\n".join(json.dumps(f, allow_nan=False) for f in feats)
    return write_text_atomic(path, f'{head}, "features": [\n{body}\n]}}\n')


def read(path: str | Path) -> Mission:
    """Rebuild the Mission from a GeoJSON file this module wrote."""
    path = Path(path)
    doc = read_json(path)
    if isinstance(doc, dict) and "scenario_spec" in doc:
        beside = path.parent / "mission"
        raise InputError(
            f"{path}: a plan (plan.json of 'mavplan plan'), not a mission: use the mission "
            f"written beside it, {beside}.plan (or {beside}.waypoints)"
        )
    if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection":
        raise InputError(f"{path}: type: expected a GeoJSON FeatureCollection")
    meta = doc.get("mavplan")
    if not isinstance(meta, dict) or not isinstance(meta.get("profile"), dict):
        raise InputError(f"{path}: mavplan.profile: missing (not a mission written by mavplan)")
    try:
        profile = VehicleProfile(**meta["profile"])
    except TypeError as exc:
        raise InputError(f"{path}: mavplan.profile: {exc}") from None
    feats = doc.get("features")
    if not isinstance(feats, list):
        raise InputError(f"{path}: features: expected an array")
    items, home, fence = [], None, ()
    for i, f in enumerate(feats):
        props = (f or {}).get("properties") or {}
        kind = props.get("kind")
        if kind == "mission_item":
            items.append(_item(path, i, props))
        elif kind == "home":
            home = _coords(path, i, f, 3)
        elif kind == "geofence":
            ring = _coords(path, i, f, None)
            fence = tuple((lat, lon) for lon, lat in ring[:-1])
    if home is None:
        raise InputError(f"{path}: features: no feature of kind 'home'")
    items.sort(key=lambda it: it.seq)
    if [it.seq for it in items] != list(range(len(items))):
        raise InputError(f"{path}: mission_item seq values are not 0..{len(items) - 1}")
    return Mission(
        items=tuple(items),
        profile=profile,
        home_lat_deg=home[1],
        home_lon_deg=home[0],
        home_alt_m=home[2],
        cruise_speed_m_s=float(meta.get("cruise_speed_m_s", 0.0)),
        geofence=fence,
        name=str(meta.get("name", path.stem)),
        wind=wind_of(path, meta),
    )


def _coords(path: Path, i: int, f: dict, n: int | None) -> Any:
    geom = f.get("geometry") or {}
    c = geom.get("coordinates")
    try:
        if n is not None:
            vals = [float(v) for v in c]
            if len(vals) != n:
                raise ValueError
            return vals
        return [[float(v) for v in pt[:2]] for pt in c[0]]
    except (TypeError, ValueError, IndexError):
        raise InputError(f"{path}: features[{i}].geometry.coordinates: malformed: {c!r}") from None


def _item(path: Path, i: int, props: dict) -> MissionItem:
    where = f"{path}: features[{i}].properties"
    missing = [k for k in ITEM_FIELDS if k not in props]
    if missing:
        raise InputError(f"{where}: missing {missing[0]!r}")
    vals: dict[str, Any] = {}
    for k in ITEM_FIELDS:
        v = props[k]
        if k == "sensor_id":
            vals[k] = None if v is None else str(v)
        elif k in ("seq", "frame", "command", "current", "autocontinue"):
            if isinstance(v, bool) or not isinstance(v, int):
                raise InputError(f"{where}.{k}: expected an integer, got {v!r}")
            vals[k] = v
        elif v is None and k.startswith("param"):
            vals[k] = math.nan
        elif isinstance(v, bool) or not isinstance(v, int | float):
            raise InputError(f"{where}.{k}: expected a number, got {v!r}")
        else:
            vals[k] = float(v)
    return MissionItem(**vals)
