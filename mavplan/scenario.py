"""Scenario: the sensor network, the UAV's limits and the geodetic origin, with validation.

A scenario file is YAML or JSON with the keys ``name``, ``origin``, ``area_m``, ``uav``,
``defaults``, ``sensors`` and ``estimation`` (see README). A fleet gives ``fleet`` (a list of
vehicles, each an ``id`` and the keys ``uav`` takes) instead of ``uav``, or ``uav`` with
``sorties: M`` (M flights of that vehicle, one after another). ``sensors`` is either a list or
a path, relative to the scenario file, to a ``.csv`` (columns ``id`` and ``x_m,y_m`` or
``lat_deg,lon_deg``, optional ``radius_m,weight,noise_var``) or a ``.geojson`` (Point
features). Sensors given in latitude/longitude are converted to ENU through the origin, which
the scenario must then give: there is no default origin for them. Every error names the field.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from mavplan import sensorfiles
from mavplan.errors import InfeasibleError, InputError, MavplanError
from mavplan.estimation import mse_collected, sensor_weight
from mavplan.geodesy import LocalFrame, Origin
from mavplan.ioutil import is_number, read_text
from mavplan.wind import CALM, LegTimer, Wind

TOP_KEYS = {
    "name",
    "origin",
    "area_m",
    "uav",
    "fleet",
    "sorties",
    "defaults",
    "sensors",
    "estimation",
    "wind",
}
UAV_KEYS = {
    "start_m",
    "end_m",
    "v_max_m_s",
    "flight_time_s",
    "altitude_m",
    "turn_radius_m",
    "max_bank_deg",
    "start_heading_deg",
    "max_airspeed_m_s",
    "min_airspeed_m_s",
}
UAV_REQUIRED = {"start_m", "end_m", "v_max_m_s", "flight_time_s"}
VEHICLE_ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
"""A vehicle id: it names the vehicle's folder of mission files."""
WIND_KEYS = {"speed_m_s", "from_deg"}
SENSOR_KEYS = {"id", "x_m", "y_m", "radius_m", "weight", "noise_var"}
ORIGIN_KEYS = ("lat_deg", "lon_deg", "alt_m")
ESTIMATION_KEYS = {"noise_var", "signal_range", "bits"}
EXTENT_M = 2.0e7
"""Half the Earth's circumference: no coordinate or radius of a local frame is larger (m)."""
GRAVITY_M_S2 = 9.80665
DEFAULT_BANK_DEG = 30.0
"""Bank of a fixed wing's planned turns when the scenario gives neither turn radius nor bank:
PX4 (FW_R_LIM 50°) and ArduPlane (ROLL_LIMIT_DEG 45°) allow more, which leaves the autopilot
15–20° of bank to correct cross-track error and wind inside the planned turns."""


def turn_radius_for_bank(v_m_s: float, bank_deg: float) -> float:
    """Minimum turn radius (m) of a coordinated level turn at speed ``v_m_s`` (m/s) and bank
    ``bank_deg`` (degrees): ρ = v² / (g · tan φ)."""
    return v_m_s**2 / (GRAVITY_M_S2 * math.tan(math.radians(bank_deg)))


@dataclass(frozen=True)
class Sensor:
    """A sensor node: id, ENU position (m), communication radius (m), objective weight (the
    planner's priority for collecting it; it does not enter the MSE) and observation noise
    variance σᵢ² (None: the scenario's ``estimation.noise_var``)."""

    id: str
    x_m: float
    y_m: float
    radius_m: float
    weight: float = 1.0
    noise_var: float | None = None


@dataclass(frozen=True)
class UAV:
    """UAV limits: start/end (ENU m), top speed (m/s), flight time (s), altitude above home (m).

    ``turn_radius_m`` is the minimum turn radius ρ (m; 0 for a vehicle that turns on the spot,
    every multirotor); ``start_heading_deg`` fixes the heading at the start (compass degrees,
    0 = north, clockwise: the take-off direction), None leaves it to the planner.

    ``max_airspeed_m_s`` is the most airspeed the airframe flies (None: V_max), what decides its
    ground speed against a wind; ``min_airspeed_m_s`` the least (0 for a multirotor; a fixed
    wing's stall margin, ArduPlane ``AIRSPEED_MIN``, PX4 ``FW_AIRSPD_MIN``).
    """

    start_m: tuple[float, float]
    end_m: tuple[float, float]
    v_max_m_s: float
    flight_time_s: float
    altitude_m: float = 100.0
    turn_radius_m: float = 0.0
    start_heading_deg: float | None = None
    max_airspeed_m_s: float | None = None
    min_airspeed_m_s: float = 0.0

    @property
    def airspeed_max_m_s(self) -> float:
        """The most airspeed (m/s): ``max_airspeed_m_s``, or V_max when not given."""
        return self.v_max_m_s if self.max_airspeed_m_s is None else self.max_airspeed_m_s

    @property
    def start_heading_rad(self) -> float | None:
        """The fixed start heading as an ENU angle (rad from east towards north), or None."""
        if self.start_heading_deg is None:
            return None
        return math.radians(90.0 - self.start_heading_deg) % (2 * math.pi)

    @property
    def budget_m(self) -> float:
        """Path-length budget V_max·T in metres."""
        return self.v_max_m_s * self.flight_time_s

    @property
    def t_min_s(self) -> float:
        """Shortest possible flight, |qF − q0| / V_max, in seconds."""
        return math.dist(self.start_m, self.end_m) / self.v_max_m_s


@dataclass(frozen=True)
class Vehicle:
    """One vehicle of a fleet: its id (the name of its route and of its mission files) and its
    limits."""

    id: str
    uav: UAV


@dataclass(frozen=True)
class Estimation:
    """Parameters of eq. (2): observation noise σ², signal range W, quantisation bits S."""

    noise_var: float = 1.0
    signal_range: float = 1.0
    bits: int = 10

    def validate(self) -> None:
        """Raise InputError naming the first bad field."""
        v = self.noise_var
        if not is_number(v) or not math.isfinite(v) or v < 0:
            raise InputError(f"estimation.noise_var must be a number >= 0, got {v!r}")
        _finite_positive("estimation.signal_range", self.signal_range)
        b = self.bits
        if not isinstance(b, int) or isinstance(b, bool) or not 1 <= b <= 32:
            raise InputError(f"estimation.bits must be an integer from 1 to 32, got {b!r}")


@dataclass(frozen=True)
class Scenario:
    """A complete planning problem. Positions are ENU metres about ``origin``.

    ``fleet`` is empty for one vehicle. For a fleet it holds every vehicle in the fleet's order
    and ``uav`` is the first one's; ``sorties`` > 0 says the fleet is that many flights of one
    vehicle, one after another (ids ``sortie-1`` .. ``sortie-M``), not vehicles flying at once.
    """

    name: str
    uav: UAV
    sensors: tuple[Sensor, ...]
    area_m: tuple[float, float, float, float]
    origin: Origin = field(default_factory=Origin)
    estimation: Estimation = field(default_factory=Estimation)
    wind: Wind = CALM
    fleet: tuple[Vehicle, ...] = ()
    sorties: int = 0

    @property
    def fleet_ids(self) -> list[str]:
        return [v.id for v in self.fleet]

    def vehicle_scenario(self, vehicle_id: str) -> Scenario:
        """The single-vehicle scenario of one vehicle of the fleet: the same sensors, origin,
        area and wind, its own limits."""
        for v in self.fleet:
            if v.id == vehicle_id:
                return replace(self, uav=v.uav, fleet=(), sorties=0)
        raise InputError(f"no vehicle {vehicle_id!r} in the fleet ({', '.join(self.fleet_ids)})")

    @property
    def n(self) -> int:
        return len(self.sensors)

    @property
    def ids(self) -> list[str]:
        return [s.id for s in self.sensors]

    @property
    def centers(self) -> np.ndarray:
        """Sensor positions, shape (N, 2), metres."""
        return np.array([(s.x_m, s.y_m) for s in self.sensors], float).reshape(-1, 2)

    @property
    def radii(self) -> np.ndarray:
        """Communication radii, shape (N,), metres."""
        return np.array([s.radius_m for s in self.sensors], float)

    @property
    def weights(self) -> np.ndarray:
        """Objective weights, shape (N,); all ones gives the paper's K."""
        return np.array([s.weight for s in self.sensors], float)

    @property
    def noise_vars(self) -> np.ndarray:
        """Observation noise variance σᵢ² of each sensor, shape (N,): its own ``noise_var``,
        else the scenario's."""
        e = self.estimation.noise_var
        return np.array([e if s.noise_var is None else s.noise_var for s in self.sensors], float)

    def mse(self, collected: Iterable[str]) -> float:
        """Eq. (2) for the sensors with ids ``collected``: (Σ 1/(σᵢ² + δ²))⁻¹ over their noise
        variances; inf for none."""
        index = {s.id: i for i, s in enumerate(self.sensors)}
        var = self.noise_vars[[index[sid] for sid in collected]]
        e = self.estimation
        return mse_collected(var, e.signal_range, e.bits)

    @property
    def start(self) -> np.ndarray:
        return np.array(self.uav.start_m, float)

    @property
    def end(self) -> np.ndarray:
        return np.array(self.uav.end_m, float)

    def frame(self) -> LocalFrame:
        return LocalFrame(self.origin)

    def leg_timer(self) -> LegTimer:
        """Times of straight legs for this UAV in this scenario's wind."""
        u = self.uav
        return LegTimer(u.v_max_m_s, u.airspeed_max_m_s, self.wind)

    def with_overrides(
        self,
        *,
        flight_time_s: float | None = None,
        radius_m: float | None = None,
        turn_radius_m: float | None = None,
        wind_speed_m_s: float | None = None,
        wind_from_deg: float | None = None,
    ) -> Scenario:
        """A copy with T, every sensor's radius, the turn radius and/or the wind's speed or
        direction replaced, validated again."""
        sc = self
        if wind_speed_m_s is not None or wind_from_deg is not None:
            w = sc.wind
            wind = Wind(
                w.speed_m_s if wind_speed_m_s is None else wind_speed_m_s,
                w.from_deg if wind_from_deg is None else wind_from_deg,
            )
            wind.validate("--wind-speed-m-s", "--wind-from-deg")
            sc = replace(sc, wind=replace(wind, from_deg=float(wind.from_deg) % 360.0))
        if flight_time_s is not None:
            _finite_positive("flight_time_s", flight_time_s)
            sc = sc._with_uavs(flight_time_s=float(flight_time_s))
        if turn_radius_m is not None:
            sc = sc._with_uavs(turn_radius_m=_turn_radius(turn_radius_m))
        if radius_m is not None:
            _finite_positive("radius_m", radius_m)
            sensors = tuple(replace(s, radius_m=float(radius_m)) for s in sc.sensors)
            sc = replace(sc, sensors=sensors)
        sc.validate()
        return sc

    def _with_uavs(self, **changes: Any) -> Scenario:
        """A copy with ``changes`` made to the uav and to every vehicle of the fleet."""
        fleet = tuple(replace(v, uav=replace(v.uav, **changes)) for v in self.fleet)
        return replace(self, uav=replace(self.uav, **changes), fleet=fleet)

    def validate(self) -> None:
        """Raise InputError/InfeasibleError naming the first bad field (for a fleet: the bad
        vehicle, each vehicle judged as the one vehicle of its own scenario)."""
        if self.fleet:
            self._validate_fleet()
            return
        u = self.uav
        for name in ("v_max_m_s", "flight_time_s", "altitude_m"):
            _finite_positive(f"uav.{name}", getattr(u, name))
        for name in ("start_m", "end_m"):
            _point(f"uav.{name}", getattr(u, name))
        _turn_radius(u.turn_radius_m, "uav.turn_radius_m")
        if u.start_heading_deg is not None:
            _finite("uav.start_heading_deg", u.start_heading_deg)
        if not math.isfinite(u.budget_m):
            raise InputError(
                f"uav.v_max_m_s · flight_time_s must be a finite path length, got "
                f"{u.v_max_m_s!r} m/s · {u.flight_time_s!r} s"
            )
        if u.flight_time_s < u.t_min_s * (1 - 1e-12):
            raise InfeasibleError(
                f"uav.flight_time_s = {u.flight_time_s:g} s is below the minimum "
                f"T_min = |end − start| / v_max = {u.t_min_s:.6g} s"
            )
        self._validate_wind()
        xmin, ymin, xmax, ymax = self.area_m
        for i, v in enumerate(self.area_m):
            _coordinate(f"area_m[{i}]", v)
        if xmin >= xmax or ymin >= ymax:
            raise InputError(f"area_m must be [xmin, ymin, xmax, ymax], got {list(self.area_m)}")
        seen: set[str] = set()
        for i, s in enumerate(self.sensors):
            where = f"sensors[{i}] (id {s.id!r})"
            if s.id in seen:
                raise InputError(f"{where}: duplicate sensor id {s.id!r}")
            seen.add(s.id)
            for name in ("x_m", "y_m"):
                _coordinate(f"{where}.{name}", getattr(s, name))
            if _finite_positive(f"{where}.radius_m", s.radius_m) > EXTENT_M:
                raise InputError(
                    f"{where}.radius_m must be at most {EXTENT_M:g} m, got {s.radius_m!r}"
                )
            _finite_positive(f"{where}.weight", s.weight)
        self.estimation.validate()

    def _validate_fleet(self) -> None:
        if self.uav != self.fleet[0].uav:
            raise InputError("uav must be the fleet's first vehicle")
        if self.sorties and (
            len(self.fleet) != self.sorties or any(v.uav != self.uav for v in self.fleet)
        ):
            raise InputError(f"sorties: {self.sorties} flights of one uav, got {len(self.fleet)}")
        seen: set[str] = set()
        for i, v in enumerate(self.fleet):
            if not isinstance(v.id, str) or not VEHICLE_ID.fullmatch(v.id):
                raise InputError(
                    f"fleet[{i}].id must be letters, digits, '_', '-' or '.' (it names the "
                    f"vehicle's folder), got {v.id!r}"
                )
            if v.id in seen:
                raise InputError(f"fleet[{i}]: duplicate vehicle id {v.id!r}")
            seen.add(v.id)
        for v in self.fleet:
            try:
                self.vehicle_scenario(v.id).validate()
            except MavplanError as exc:
                field = re.sub(r"^uav[.:] ?", "", str(exc))  # the vehicle's own key
                raise type(exc)(f"fleet vehicle {v.id!r}: {field}") from None

    def _validate_wind(self) -> None:
        u, w = self.uav, self.wind
        if u.max_airspeed_m_s is not None:
            _finite_positive("uav.max_airspeed_m_s", u.max_airspeed_m_s)
        v = _nonnegative("uav.min_airspeed_m_s", u.min_airspeed_m_s)
        if v > u.airspeed_max_m_s:
            raise InputError(
                f"uav: the airspeed window is empty: min_airspeed_m_s = {v:g} m/s is above "
                f"max_airspeed_m_s = {u.airspeed_max_m_s:g} m/s"
            )
        w.validate()
        if w.calm:
            return
        self.leg_timer().check()
        if v > 0 and w.speed_m_s > u.v_max_m_s - v:
            raise InputError(
                f"wind {w.describe()}: downwind a fixed wing at its min_airspeed_m_s = {v:g} m/s "
                f"would make {v + w.speed_m_s:g} m/s over the ground, above v_max_m_s = "
                f"{u.v_max_m_s:g} m/s"
            )
        t_min = self.leg_timer().path_time([u.start_m, u.end_m])
        if u.flight_time_s < t_min * (1 - 1e-12):
            raise InfeasibleError(
                f"uav.flight_time_s = {u.flight_time_s:g} s is below the {t_min:.6g} s that the "
                f"straight line from start to end takes in the wind {w.describe()}"
            )

    def to_dict(self) -> dict[str, Any]:
        """The scenario-file document (sensors inline)."""
        o, e = self.origin, self.estimation
        if self.fleet and not self.sorties:
            vehicles: dict[str, Any] = {
                "fleet": [{"id": v.id, **_uav_dict(v.uav)} for v in self.fleet]
            }
        else:
            vehicles = {"uav": _uav_dict(self.uav)}
            if self.sorties:
                vehicles["sorties"] = self.sorties
        return {
            "name": self.name,
            "origin": {"lat_deg": o.lat_deg, "lon_deg": o.lon_deg, "alt_m": o.alt_m},
            "area_m": list(self.area_m),
            **vehicles,
            "sensors": [_sensor_dict(s) for s in self.sensors],
            "estimation": {
                "noise_var": e.noise_var,
                "signal_range": e.signal_range,
                "bits": e.bits,
            },
            **({} if self.wind.calm else {"wind": self.wind.to_json()}),
        }


def _uav_dict(u: UAV) -> dict[str, Any]:
    return {
        "start_m": list(u.start_m),
        "end_m": list(u.end_m),
        "v_max_m_s": u.v_max_m_s,
        "flight_time_s": u.flight_time_s,
        "altitude_m": u.altitude_m,
        **({"turn_radius_m": u.turn_radius_m} if u.turn_radius_m > 0 else {}),
        **({} if u.start_heading_deg is None else {"start_heading_deg": u.start_heading_deg}),
        **({} if u.max_airspeed_m_s is None else {"max_airspeed_m_s": u.max_airspeed_m_s}),
        **({"min_airspeed_m_s": u.min_airspeed_m_s} if u.min_airspeed_m_s > 0 else {}),
    }


def _sensor_dict(s: Sensor) -> dict[str, Any]:
    d: dict[str, Any] = {"id": s.id, "x_m": s.x_m, "y_m": s.y_m, "radius_m": s.radius_m}
    if s.weight != 1.0:
        d["weight"] = s.weight
    if s.noise_var is not None:
        d["noise_var"] = s.noise_var
    return d


# --------------------------------------------------------------------------- validation helpers


def _finite(name: str, v: Any) -> float:
    if not is_number(v) or not math.isfinite(v):
        raise InputError(f"{name} must be a finite number, got {v!r}")
    return float(v)


def _finite_positive(name: str, v: Any) -> float:
    v = _finite(name, v)
    if v <= 0:
        raise InputError(f"{name} must be > 0, got {v!r}")
    return v


def _nonnegative(name: str, v: Any) -> float:
    if not is_number(v) or not math.isfinite(v) or v < 0:
        raise InputError(f"{name} must be a number >= 0, got {v!r}")
    return float(v)


def _coordinate(name: str, v: Any) -> float:
    v = _finite(name, v)
    if abs(v) > EXTENT_M:
        raise InputError(f"{name} must be within ±{EXTENT_M:g} m of the origin, got {v!r}")
    return v


def _turn_radius(v: Any, name: str = "turn_radius_m") -> float:
    if not is_number(v) or not math.isfinite(v) or not 0 <= v <= EXTENT_M:
        raise InputError(f"{name} must be a number of metres from 0 to {EXTENT_M:g}, got {v!r}")
    return float(v)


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


def _point(name: str, v: Any) -> tuple[float, float]:
    if not isinstance(v, list | tuple) or len(v) != 2:
        raise InputError(f"{name} must be a pair [x, y] in metres, got {v!r}")
    return (_coordinate(f"{name}[0]", v[0]), _coordinate(f"{name}[1]", v[1]))


def _mapping(name: str, v: Any, allowed: set[str], required: set[str] = frozenset()) -> dict:
    if not isinstance(v, dict):
        raise InputError(f"{name} must be a mapping, got {type(v).__name__}")
    unknown = sorted(set(v) - allowed)
    if unknown:
        raise InputError(
            f"{name}: unknown key {unknown[0]!r} (allowed: {', '.join(sorted(allowed))})"
        )
    missing = sorted(required - set(v))
    if missing:
        raise InputError(f"{name}: missing key {missing[0]!r}")
    return v


# --------------------------------------------------------------------------- loading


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


def random_scenario(
    n_sensors: int = 40,
    area_side_m: float = 4000.0,
    seed: int = 0,
    *,
    v_max_m_s: float = 50.0,
    flight_time_s: float = 400.0,
    radius_m: float = 200.0,
    altitude_m: float = 100.0,
    name: str | None = None,
) -> Scenario:
    """The paper's setup: N sensors uniform in a square centred on the origin, start and end at
    opposite corners (−a/2, −a/2) and (a/2, a/2)."""
    if not isinstance(n_sensors, int) or n_sensors < 0:
        raise InputError(f"--sensors must be a whole number >= 0, got {n_sensors!r}")
    _finite_positive("--area-m", area_side_m)
    half = area_side_m / 2
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-half, half, size=(n_sensors, 2))
    sensors = tuple(
        Sensor(str(i + 1), round(float(x), 3), round(float(y), 3), float(radius_m))
        for i, (x, y) in enumerate(xy)
    )
    uav = UAV((-half, -half), (half, half), v_max_m_s, flight_time_s, altitude_m)
    sc = Scenario(name or f"random-n{n_sensors}-s{seed}", uav, sensors, (-half, -half, half, half))
    sc.validate()
    return sc


def clustered(
    scenario: Scenario, clusters: int, spread_m: float, seed: int, hub_fraction: float = 0.8
) -> Scenario:
    """A copy of ``scenario`` with its sensors moved into ``clusters`` Gaussian groups (standard
    deviation ``spread_m`` metres) around hubs uniform in the central ``hub_fraction`` of its
    area, clipped to the area: the clustered layouts of the benchmarks and tests."""
    rng = np.random.default_rng(seed)
    xmin, ymin, xmax, ymax = scenario.area_m
    mid, half = np.array([xmax + xmin, ymax + ymin]) / 2, np.array([xmax - xmin, ymax - ymin]) / 2
    hubs = rng.uniform(mid - hub_fraction * half, mid + hub_fraction * half, (clusters, 2))
    xy = hubs[rng.integers(clusters, size=scenario.n)] + rng.normal(0, spread_m, (scenario.n, 2))
    xy = np.clip(xy, mid - half, mid + half)
    sensors = tuple(
        replace(s, x_m=float(x), y_m=float(y))
        for s, (x, y) in zip(scenario.sensors, xy, strict=True)
    )
    return replace(scenario, sensors=sensors)
