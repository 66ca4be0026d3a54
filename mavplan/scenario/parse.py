"""Scenario files: YAML/JSON documents to a Scenario and back, sensors from CSV or GeoJSON."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from mavplan import sensorfiles
from mavplan.errors import InputError
from mavplan.estimation import sensor_weight
from mavplan.geodesy import Origin
from mavplan.ioutil import is_number, read_text
from mavplan.scenario.checks import (
    _finite,
    _finite_positive,
    _mapping,
    _nonnegative,
    _point,
    _turn_radius,
)
from mavplan.scenario.model import (
    CORNER_KEYS,
    ESTIMATION_KEYS,
    ORIGIN_KEYS,
    SENSOR_KEYS,
    TOP_KEYS,
    UAV,
    UAV_KEYS,
    UAV_REQUIRED,
    WIND_KEYS,
    Estimation,
    Scenario,
    Sensor,
    Vehicle,
    turn_radius_for_bank,
)
from mavplan.wind import CALM, Wind


def _uav_turn_radius(u: dict, where: str = "uav") -> float:
    """ρ from ``uav.turn_radius_m`` or ``uav.max_bank_deg`` (at most one of them), else 0."""
    if "turn_radius_m" in u and "max_bank_deg" in u:
        raise InputError(f"{where}: give turn_radius_m or max_bank_deg, not both")
    if "max_bank_deg" in u:
        bank = u["max_bank_deg"]
        if not is_number(bank) or not 0 < bank < 90:
            raise InputError(
                f"{where}.max_bank_deg must be a number of degrees in (0, 90), got {bank!r}"
            )
        return turn_radius_for_bank(_finite_positive(f"{where}.v_max_m_s", u["v_max_m_s"]), bank)
    return _turn_radius(u.get("turn_radius_m", 0.0), f"{where}.turn_radius_m")


def from_dict(doc: Any, base_dir: Path | None = None, source: str = "scenario") -> Scenario:
    """Build and validate a Scenario from a parsed scenario document."""
    doc = _mapping(source, doc, TOP_KEYS, {"sensors"})
    name = doc.get("name", "scenario")
    if not isinstance(name, str) or not name:
        raise InputError(f"name must be a non-empty string, got {name!r}")
    o = (
        _mapping("origin", doc["origin"], set(ORIGIN_KEYS), {"lat_deg", "lon_deg"})
        if "origin" in doc
        else {}
    )
    origin = Origin(**{k: _finite(f"origin.{k}", o[k]) for k in ORIGIN_KEYS if k in o})
    # sensors in latitude/longitude are placed only through an origin the scenario gives whole
    geo_origin = origin if len(o) == len(ORIGIN_KEYS) else None
    fleet, sorties = _vehicles(doc, source)
    uav = fleet[0].uav if fleet else _uav("uav", doc["uav"])
    defaults = _mapping("defaults", doc.get("defaults") or {}, {"radius_m", "weight"})
    default_radius = defaults.get("radius_m")
    if default_radius is not None:
        default_radius = _finite_positive("defaults.radius_m", default_radius)
    default_weight = _finite_positive("defaults.weight", defaults.get("weight", 1.0))
    est = _mapping("estimation", doc.get("estimation") or {}, ESTIMATION_KEYS)
    estimation = Estimation(**est)
    estimation.validate()  # sensor weights are computed from it
    raw = doc["sensors"]
    if isinstance(raw, str):
        raw = sensorfiles.read(raw, base_dir or Path("."), geo_origin)
    elif raw is None:
        raw = []
    elif not isinstance(raw, list):
        raise InputError("sensors must be a list or a path to a .csv or .geojson file")
    sensors = tuple(
        _sensor(i, s, default_radius, default_weight, estimation) for i, s in enumerate(raw)
    )
    if "area_m" in doc:
        a = doc["area_m"]
        if not isinstance(a, list | tuple) or len(a) != 4:
            raise InputError(f"area_m must be [xmin, ymin, xmax, ymax], got {a!r}")
        area = tuple(_finite(f"area_m[{i}]", v) for i, v in enumerate(a))
    else:
        area = bounding_box(uav, sensors, [v.uav for v in fleet])
    sc = Scenario(
        name, uav, sensors, area, origin, estimation, _wind(doc.get("wind")), fleet, sorties
    )
    sc.validate()
    return sc


def _uav(where: str, doc: Any) -> UAV:
    """A UAV from the mapping ``doc`` (the ``uav`` key, or one vehicle of ``fleet``)."""
    u = _mapping(where, doc, UAV_KEYS, UAV_REQUIRED)
    return UAV(
        start_m=_point(f"{where}.start_m", u["start_m"]),
        end_m=_point(f"{where}.end_m", u["end_m"]),
        v_max_m_s=_finite_positive(f"{where}.v_max_m_s", u["v_max_m_s"]),
        flight_time_s=_finite_positive(f"{where}.flight_time_s", u["flight_time_s"]),
        altitude_m=_finite_positive(f"{where}.altitude_m", u.get("altitude_m", 100.0)),
        turn_radius_m=_uav_turn_radius(u, where),
        start_heading_deg=(
            None
            if u.get("start_heading_deg") is None
            else _finite(f"{where}.start_heading_deg", u["start_heading_deg"]) % 360.0
        ),
        max_airspeed_m_s=(
            None
            if u.get("max_airspeed_m_s") is None
            else _finite_positive(f"{where}.max_airspeed_m_s", u["max_airspeed_m_s"])
        ),
        min_airspeed_m_s=_nonnegative(f"{where}.min_airspeed_m_s", u.get("min_airspeed_m_s", 0.0)),
        airspeed_decel_m_s2=(
            None
            if u.get("airspeed_decel_m_s2") is None
            else _finite_positive(f"{where}.airspeed_decel_m_s2", u["airspeed_decel_m_s2"])
        ),
        **{k: _finite_positive(f"{where}.{k}", u[k]) for k in CORNER_KEYS if u.get(k) is not None},
    )


def _vehicles(doc: dict, source: str) -> tuple[tuple[Vehicle, ...], int]:
    """The fleet of a scenario document and its number of sorties (both empty/0 for one
    vehicle): from ``fleet``, or from ``uav`` with ``sorties``."""
    if "fleet" in doc and "uav" in doc:
        raise InputError("give uav (one vehicle, or with sorties) or fleet, not both")
    if "fleet" not in doc and "uav" not in doc:
        raise InputError(f"{source}: missing key 'uav' (one vehicle) or 'fleet' (several)")
    if "sorties" in doc:
        m = doc["sorties"]
        if "uav" not in doc:
            raise InputError("sorties needs uav: the one vehicle that flies them")
        if isinstance(m, bool) or not isinstance(m, int) or m < 1:
            raise InputError(f"sorties must be a whole number of flights >= 1, got {m!r}")
        uav = _uav("uav", doc["uav"])
        return tuple(Vehicle(f"sortie-{i + 1}", uav) for i in range(m)), m
    if "uav" in doc:
        return (), 0
    raw = doc["fleet"]
    if not isinstance(raw, list) or not raw:
        raise InputError("fleet must be a non-empty list of vehicles, each with an id")
    fleet = []
    for i, v in enumerate(raw):
        v = _mapping(f"fleet[{i}]", v, UAV_KEYS | {"id"}, UAV_REQUIRED | {"id"})
        vid = v["id"]
        if isinstance(vid, bool) or not isinstance(vid, str | int) or str(vid) == "":
            raise InputError(f"fleet[{i}].id must be a non-empty string, got {vid!r}")
        vid = str(vid)
        where = f"fleet[{i}] (id {vid!r})"
        fleet.append(Vehicle(vid, _uav(where, {k: x for k, x in v.items() if k != "id"})))
    return tuple(fleet), 0


def _wind(doc: Any) -> Wind:
    if doc is None:
        return CALM
    w = _mapping("wind", doc, WIND_KEYS, WIND_KEYS)
    wind = Wind(w["speed_m_s"], w["from_deg"])
    wind.validate()
    return Wind(float(wind.speed_m_s), float(wind.from_deg) % 360.0)


def bounding_box(
    uav: UAV, sensors: tuple[Sensor, ...], others: Iterable[UAV] = ()
) -> tuple[float, float, float, float]:
    """Bounding box of start, end (of ``uav`` and of the ``others``) and every sensor (grown
    to a non-degenerate box)."""
    ends = [p for u in (uav, *others) for p in (u.start_m, u.end_m)]
    pts = np.array(ends + [(s.x_m, s.y_m) for s in sensors], float)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = np.where(hi - lo > 0, 0.0, 1.0)
    return (
        float(lo[0] - pad[0]),
        float(lo[1] - pad[1]),
        float(hi[0] + pad[0]),
        float(hi[1] + pad[1]),
    )


def _sensor(
    i: int, s: Any, default_radius: float | None, default_weight: float, est: Estimation
) -> Sensor:
    where = f"sensors[{i}]"
    s = _mapping(where, s, SENSOR_KEYS, {"id", "x_m", "y_m"})
    sid = s["id"]
    if isinstance(sid, bool) or not isinstance(sid, str | int) or str(sid) == "":
        raise InputError(f"{where}.id must be a non-empty string, got {sid!r}")
    sid = str(sid)
    where = f"sensors[{i}] (id {sid!r})"
    radius = s.get("radius_m", default_radius)
    if radius is None:
        raise InputError(f"{where}: no radius_m and no defaults.radius_m")
    noise_var = s.get("noise_var")
    if noise_var is not None and (
        not is_number(noise_var) or not math.isfinite(noise_var) or noise_var < 0
    ):
        raise InputError(f"{where}.noise_var must be a finite number >= 0, got {noise_var!r}")
    if "weight" in s:
        weight = _finite_positive(f"{where}.weight", s["weight"])
    elif noise_var is not None:
        # its precision relative to a sensor of the scenario's noise: what minimises the MSE
        own, common = (
            sensor_weight(v, est.signal_range, est.bits) for v in (noise_var, est.noise_var)
        )
        weight = default_weight * own / common
    else:
        weight = default_weight
    return Sensor(
        id=sid,
        x_m=_finite(f"{where}.x_m", s["x_m"]),
        y_m=_finite(f"{where}.y_m", s["y_m"]),
        radius_m=_finite_positive(f"{where}.radius_m", radius),
        weight=weight,
        noise_var=None if noise_var is None else float(noise_var),
    )


def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file (.yaml, .yml or .json)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"scenario file {str(path)!r} does not exist")
    text = read_text(path)
    if path.suffix.lower() == ".json":
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"{path}: not valid JSON: {exc}") from None
    else:
        import yaml

        try:
            doc = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f" line {mark.line + 1} column {mark.column + 1}" if mark else ""
            problem = getattr(exc, "problem", None) or " ".join(str(exc).split())
            raise InputError(f"{path}{where}: not valid YAML: {problem}") from None
    return from_dict(doc, path.parent, source=str(path))


def save(scenario: Scenario, path: str | Path) -> Path:
    """Write the scenario as YAML (or JSON for a .json path), atomically."""
    from mavplan.ioutil import write_text_atomic

    path = Path(path)
    doc = scenario.to_dict()
    if path.suffix.lower() == ".json":
        text = json.dumps(doc, indent=2) + "\n"
    else:
        import yaml

        text = yaml.safe_dump(doc, sort_keys=False)
    return write_text_atomic(path, text)
