"""Sensor files a scenario names: a CSV (columns ``id`` and ``x_m,y_m`` in metres or
``lat_deg,lon_deg`` in degrees, optional ``radius_m,weight,noise_var``) or a GeoJSON of Point
features. Points in latitude/longitude are placed in ENU metres through the scenario's origin
(pyproj, ``geodesy.LocalFrame``). Each reader returns sensor records for ``scenario.from_dict``
to validate; every error names the file and the line or feature."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

from mavplan.errors import InputError
from mavplan.geodesy import LocalFrame, Origin
from mavplan.ioutil import is_number, read_text

CSV_OPTIONAL = ("radius_m", "weight", "noise_var")
CSV_COLUMNS = "id and either x_m,y_m (metres) or lat_deg,lon_deg (degrees), optional " + ",".join(
    CSV_OPTIONAL
)
ENU_DECIMALS = 6
"""Metres converted from latitude/longitude are rounded to the micrometre: far below any survey's
precision, and a position of whole micrometres converted to degrees through the origin reads back
as exactly those metres (the projection's round trip alone is off by up to about 1e-8 m)."""


def read(rel: str, base_dir: Path, origin: Origin | None) -> list[dict]:
    """Sensor records of a .csv or .geojson file; points given in latitude and longitude are
    placed through ``origin`` (None: the scenario gives no whole origin, and they are refused)."""
    path = (base_dir / rel).resolve()
    if not path.is_file():
        raise InputError(f"sensors: file {str(path)!r} does not exist")
    if path.suffix.lower() == ".csv":
        return _read_csv(path, origin)
    if path.suffix.lower() in (".geojson", ".json"):
        return _read_geojson(path, origin)
    raise InputError(f"sensors: {path.name!r} is neither .csv nor .geojson")


def _geodetic_frame(origin: Origin | None, path: Path) -> LocalFrame:
    if origin is None:
        raise InputError(
            f"{path.name}: sensors in latitude/longitude need the scenario's whole origin: "
            "{lat_deg, lon_deg, alt_m} (start_m and end_m are metres east and north of it)"
        )
    return LocalFrame(origin)


def _enu(frame: LocalFrame, lat_deg: Any, lon_deg: Any, where: str) -> tuple[float, float]:
    """East/north metres about the frame's origin (to ENU_DECIMALS) of a WGS84 point."""
    if not (is_number(lat_deg) and abs(lat_deg) <= 90.0):
        raise InputError(f"{where}: lat_deg must be a number within ±90°, got {lat_deg!r}")
    if not (is_number(lon_deg) and abs(lon_deg) <= 180.0):
        raise InputError(f"{where}: lon_deg must be a number within ±180°, got {lon_deg!r}")
    x, y = frame.to_enu(lat_deg, lon_deg)
    return round(float(x), ENU_DECIMALS), round(float(y), ENU_DECIMALS)


def _read_csv(path: Path, origin: Origin | None) -> list[dict]:
    out = []
    with io.StringIO(read_text(path), newline="") as fh:
        reader = csv.DictReader(fh)
        header = [c.strip() for c in reader.fieldnames or []]
        reader.fieldnames = header
        pairs = [p for p in (("x_m", "y_m"), ("lat_deg", "lon_deg")) if set(p) <= set(header)]
        if len(pairs) == 2:
            raise InputError(
                f"{path.name}: CSV has both x_m,y_m and lat_deg,lon_deg; give one pair "
                f"(columns: {CSV_COLUMNS})"
            )
        if "id" not in header or not pairs:
            raise InputError(
                f"{path.name}: CSV needs columns {CSV_COLUMNS}; its header is {','.join(header)!r}"
            )
        pos = pairs[0]
        extra = sorted(set(header) - {"id", *pos, *CSV_OPTIONAL})
        if extra:
            raise InputError(f"{path.name}: unknown column {extra[0]!r} (columns: {CSV_COLUMNS})")
        geo = _geodetic_frame(origin, path) if pos == ("lat_deg", "lon_deg") else None
        for line, row in enumerate(reader, start=2):
            rec: dict[str, Any] = {"id": row["id"]}
            for key in (*pos, *CSV_OPTIONAL):
                text = (row.get(key) or "").strip()
                if text:
                    try:
                        rec[key] = float(text)
                    except ValueError:
                        raise InputError(
                            f"{path.name} line {line}: {key} is not a number: {row[key]!r}"
                        ) from None
                elif key in pos:
                    raise InputError(f"{path.name} line {line}: no {key}")
            if geo is not None:
                lat, lon = rec.pop("lat_deg"), rec.pop("lon_deg")
                rec["x_m"], rec["y_m"] = _enu(geo, lat, lon, f"{path.name} line {line}")
            out.append(rec)
    return out


def _read_geojson(path: Path, origin: Origin | None) -> list[dict]:
    try:
        doc = json.loads(read_text(path))
    except json.JSONDecodeError as exc:
        raise InputError(f"{path.name}: not valid JSON: {exc}") from None
    feats = doc.get("features") if isinstance(doc, dict) else None
    if not isinstance(feats, list):
        raise InputError(f"{path.name}: expected a GeoJSON FeatureCollection")
    frame = _geodetic_frame(origin, path)
    out = []
    for i, f in enumerate(feats):
        geom = (f or {}).get("geometry") or {}
        if geom.get("type") != "Point":
            continue
        props = f.get("properties") or {}
        try:
            lon, lat = (float(v) for v in geom["coordinates"][:2])
        except (KeyError, TypeError, ValueError):
            raise InputError(f"{path.name}: feature {i} has no valid Point coordinates") from None
        x, y = _enu(frame, lat, lon, f"{path.name}: feature {i}")
        sid = props.get("id", f.get("id"))
        if sid is None:
            raise InputError(f"{path.name}: feature {i} has no id property")
        rec = {"id": sid, "x_m": x, "y_m": y}
        for key in CSV_OPTIONAL:
            if key in props:
                rec[key] = props[key]
        out.append(rec)
    return out
