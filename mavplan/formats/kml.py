"""KML 2.2 mission files for Google Earth: the same layers as the GeoJSON file.

Folders: Sensors (green when visited, red when missed), Communication disks (geodesic circles on
the ground), Planned path (at the mission altitude above ground; its description names the wind
the plan was made for), Geofence, and Mission items (one placemark per MAVLink item, its fields
in ExtendedData, so that ``read`` rebuilds the Mission; the Document's ``mavplan`` data holds the
profile, home, fence and wind). Coordinates are ``lon,lat,alt``. Written with the standard
library's ElementTree.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mavplan.errors import InputError
from mavplan.formats import wind_json, wind_of
from mavplan.formats.geojson import ITEM_FIELDS, path_length_m, sensor_layers
from mavplan.ioutil import write_text_atomic
from mavplan.items import MAV_FRAME_GLOBAL, MissionItem
from mavplan.mission import Mission, VehicleProfile

if TYPE_CHECKING:
    from mavplan.planning.result import Plan

NS = "http://www.opengis.net/kml/2.2"
_Q = f"{{{NS}}}"
STYLES = {  # KML colours are aabbggrr
    "visited": ("ff14b414", "5014b414"),
    "missed": ("ff1e1edc", "401e1edc"),
    "path": ("ff00d7ff", None),
    "fence": ("ffff7f00", None),
}


def _sub(parent: ET.Element, tag: str, text: Any = None, **attrs: str) -> ET.Element:
    el = ET.SubElement(parent, tag, attrs)
    if text is not None:
        el.text = str(text)
    return el


def _coords(points: Any) -> str:
    return " ".join(",".join(repr(float(v)) for v in p) for p in points)


def _placemark(
    folder: ET.Element, name: str, style: str | None = None, description: str | None = None
) -> ET.Element:
    """A Placemark with its children in the order the KML 2.2 schema wants them."""
    pm = _sub(folder, "Placemark")
    _sub(pm, "name", name)
    if description:
        _sub(pm, "description", description)
    if style:
        _sub(pm, "styleUrl", f"#{style}")
    return pm


def _data(parent: ET.Element, values: dict[str, Any]) -> None:
    ext = _sub(parent, "ExtendedData")
    for k, v in values.items():
        d = _sub(ext, "Data", name=k)
        _sub(d, "value", "" if v is None else v)


def to_element(mission: Mission, plan: Plan | None = None) -> ET.Element:
    """The KML document of ``mission`` (and of ``plan``'s sensors when given)."""
    root = ET.Element("kml", xmlns=NS)
    doc = _sub(root, "Document")
    _sub(doc, "name", mission.name)
    for sid, (line, poly) in STYLES.items():
        st = _sub(doc, "Style", id=sid)
        _sub(_sub(st, "IconStyle"), "color", line)
        ls = _sub(st, "LineStyle")
        _sub(ls, "color", line)
        _sub(ls, "width", 3 if sid == "path" else 2)
        ps = _sub(st, "PolyStyle")
        if poly:
            _sub(ps, "color", poly)
        else:
            _sub(ps, "fill", 0)
    _data(
        doc,
        {
            "mavplan": json.dumps(
                {
                    "profile": asdict(mission.profile),
                    "cruise_speed_m_s": mission.cruise_speed_m_s,
                    "home": [mission.home_lat_deg, mission.home_lon_deg, mission.home_alt_m],
                    "geofence": [list(v) for v in mission.geofence],
                    "start_heading_deg": mission.start_heading_deg,
                    **wind_json(mission),
                }
            )
        },
    )
    if plan is not None:
        sensors = _sub(doc, "Folder")
        _sub(sensors, "name", f"Sensors ({plan.k} of {plan.scenario.n} visited)")
        disks = _sub(doc, "Folder")
        _sub(disks, "name", "Communication disks")
        for props, ring in sensor_layers(plan):
            style = "visited" if props["visited"] else "missed"
            entry = props["entry_distance_m"]
            desc = f"radius {props['radius_m']:g} m, weight {props['weight']:g}, " + (
                f"visited ({entry:.1f} m along the path)" if entry is not None else "missed"
            )
            pm = _placemark(sensors, f"SN {props['id']}", style, desc)
            _data(pm, {k: props[k] for k in ("id", "radius_m", "weight", "visited")})
            _sub(_sub(pm, "Point"), "coordinates", _coords([props["lonlat"]]))
            pm = _placemark(disks, f"disk {props['id']}", style)
            poly = _sub(pm, "Polygon")
            _sub(poly, "altitudeMode", "clampToGround")
            ring_el = _sub(_sub(poly, "outerBoundaryIs"), "LinearRing")
            _sub(ring_el, "coordinates", _coords(ring))
    folder = _sub(doc, "Folder")
    _sub(folder, "name", "Planned path")
    desc = f"{path_length_m(mission):.1f} m"
    if plan is not None:
        desc += f", {plan.method}, K = {plan.k}, {plan.duration_s:.1f} s at V_max"
    if not mission.wind.calm:
        desc += f" in the wind {mission.wind.describe()}"
    pm = _placemark(folder, "planned path", "path", desc)
    line = _sub(pm, "LineString")
    _sub(line, "altitudeMode", "relativeToGround")
    _sub(
        line,
        "coordinates",
        _coords((it.lon_deg, it.lat_deg, it.alt_m) for it in mission.path_items),
    )
    if mission.geofence:
        folder = _sub(doc, "Folder")
        _sub(folder, "name", "Geofence")
        pm = _placemark(folder, "inclusion fence", "fence")
        ring = [(lon, lat) for lat, lon in (*mission.geofence, mission.geofence[0])]
        poly = _sub(pm, "Polygon")
        _sub(poly, "altitudeMode", "clampToGround")
        _sub(_sub(_sub(poly, "outerBoundaryIs"), "LinearRing"), "coordinates", _coords(ring))
    folder = _sub(doc, "Folder")
    _sub(folder, "name", "Mission items")
    for it in mission.items:
        label = f"{it.seq} {it.name}" + (f" (SN {it.sensor_id})" if it.sensor_id else "")
        pm = _placemark(folder, label)
        _data(pm, {k: getattr(it, k) for k in ITEM_FIELDS})
        if it.has_position:
            pt = _sub(pm, "Point")
            absolute = it.frame == MAV_FRAME_GLOBAL
            _sub(pt, "altitudeMode", "absolute" if absolute else "relativeToGround")
            _sub(pt, "coordinates", _coords([(it.lon_deg, it.lat_deg, it.alt_m)]))
    return root


def write(mission: Mission, path: str | Path, plan: Plan | None = None) -> Path:
    """Write ``mission`` (and ``plan``'s sensors, disks and visited flags) as KML."""
    root = to_element(mission, plan)
    ET.indent(root)
    text = ET.tostring(root, encoding="unicode", xml_declaration=False)
    return write_text_atomic(path, '<?xml version="1.0" encoding="UTF-8"?>\n' + text + "\n")


def read(path: str | Path) -> Mission:
    """Rebuild the Mission from a KML file this module wrote."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except OSError as exc:
        raise InputError(f"{path}: cannot read KML file: {exc}") from None
    except ET.ParseError as exc:
        line, col = exc.position
        raise InputError(f"{path} line {line} column {col}: not valid XML: {exc}") from None
    doc = root.find(f"{_Q}Document")
    if root.tag != f"{_Q}kml" or doc is None:
        raise InputError(f"{path}: not a KML 2.2 document (no kml/Document element)")
    meta_text = _values(doc).get("mavplan")
    try:
        meta = json.loads(meta_text or "")
        profile = VehicleProfile(**meta["profile"])
        lat, lon, alt = (float(v) for v in meta["home"])
        fence = tuple((float(a), float(b)) for a, b in meta.get("geofence", []))
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise InputError(
            f"{path}: Document ExtendedData 'mavplan' missing or malformed ({exc}); "
            "not a mission written by mavplan"
        ) from None
    items = []
    for pm in doc.iter(f"{_Q}Placemark"):
        vals = _values(pm)
        if "command" in vals:
            items.append(_item(path, pm, vals))
    items.sort(key=lambda it: it.seq)
    if [it.seq for it in items] != list(range(len(items))):
        raise InputError(f"{path}: mission item seq values are not 0..{len(items) - 1}")
    return Mission(
        items=tuple(items),
        profile=profile,
        home_lat_deg=lat,
        home_lon_deg=lon,
        home_alt_m=alt,
        cruise_speed_m_s=float(meta.get("cruise_speed_m_s", 0.0)),
        geofence=fence,
        name=(doc.findtext(f"{_Q}name") or path.stem),
        wind=wind_of(path, meta),
    )


def _values(el: ET.Element) -> dict[str, str]:
    ext = el.find(f"{_Q}ExtendedData")
    if ext is None:
        return {}
    return {d.get("name", ""): d.findtext(f"{_Q}value") or "" for d in ext.findall(f"{_Q}Data")}


def _item(path: Path, pm: ET.Element, vals: dict[str, str]) -> MissionItem:
    name = pm.findtext(f"{_Q}name")
    out: dict[str, Any] = {}
    for k in ITEM_FIELDS:
        if k not in vals:
            raise InputError(f"{path}: Placemark {name!r}: ExtendedData lacks {k!r}")
        v = vals[k]
        try:
            if k == "sensor_id":
                out[k] = v or None
            elif k in ("seq", "frame", "command", "current", "autocontinue"):
                out[k] = int(v)
            else:
                out[k] = float(v)
        except ValueError:
            raise InputError(f"{path}: Placemark {name!r}: {k} is not a number: {v!r}") from None
    if not all(math.isfinite(out[k]) for k in ("lat_deg", "lon_deg")):
        raise InputError(f"{path}: Placemark {name!r}: lat/lon must be finite")
    return MissionItem(**out)
