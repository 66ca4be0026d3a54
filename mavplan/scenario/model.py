"""The scenario's values: sensors, the UAV (or a fleet of them), the estimation settings and the
wind, each validated where it is made."""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from mavplan.cornering import Cornering
from mavplan.errors import InfeasibleError, InputError, MavplanError
from mavplan.estimation import mse_collected
from mavplan.geodesy import LocalFrame, Origin
from mavplan.ioutil import is_number
from mavplan.scenario.checks import (
    EXTENT_M,
    _coordinate,
    _finite,
    _finite_positive,
    _nonnegative,
    _point,
    _turn_radius,
)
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
    "accel_m_s2",
    "jerk_m_s3",
    "corner_radius_m",
    "airspeed_decel_m_s2",
}


CORNER_KEYS = ("accel_m_s2", "jerk_m_s3", "corner_radius_m")
"""A multirotor's horizontal acceleration, jerk and corner radius (``mavplan.cornering``)."""


UAV_REQUIRED = {"start_m", "end_m", "v_max_m_s", "flight_time_s"}


VEHICLE_ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
"""A vehicle id: it names the vehicle's folder of mission files."""


WIND_KEYS = {"speed_m_s", "from_deg"}


SENSOR_KEYS = {"id", "x_m", "y_m", "radius_m", "weight", "noise_var"}


ORIGIN_KEYS = ("lat_deg", "lon_deg", "alt_m")


ESTIMATION_KEYS = {"noise_var", "signal_range", "bits"}


GRAVITY_M_S2 = 9.80665


DEFAULT_AIRSPEED_DECEL_M_S2 = 0.7
"""How fast a fixed wing's airspeed comes down (m/s²) when ``uav.airspeed_decel_m_s2`` is not
given: ArduPlane's default TECS_SINK_MIN (2 m/s) on a small plane (cruise near 20 m/s), whose
airspeed the real SITL brought down at 0.7-0.9 m/s² (median; mavplan.airspeeds)."""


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
    ``airspeed_decel_m_s2`` is how fast a fixed wing's airspeed follows a lower (or higher)
    airspeed asked of it (None: DEFAULT_AIRSPEED_DECEL_M_S2), what its airspeed schedule in a
    wind is timed with (mavplan.airspeeds).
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
    accel_m_s2: float | None = None
    jerk_m_s3: float | None = None
    corner_radius_m: float | None = None
    airspeed_decel_m_s2: float | None = None

    @property
    def airspeed_decel(self) -> float:
        """``airspeed_decel_m_s2``, or DEFAULT_AIRSPEED_DECEL_M_S2 when not given (m/s²)."""
        d = self.airspeed_decel_m_s2
        return DEFAULT_AIRSPEED_DECEL_M_S2 if d is None else d

    @property
    def cornering(self) -> Cornering | None:
        """The time model of a multirotor that slows for its corners (``accel_m_s2`` given;
        jerk default unlimited, corner radius default ``Cornering``'s), else None: every leg at
        V_max, turns on the spot."""
        if self.accel_m_s2 is None:
            return None
        extra = {} if self.corner_radius_m is None else {"corner_radius_m": self.corner_radius_m}
        jerk = math.inf if self.jerk_m_s3 is None else self.jerk_m_s3
        return Cornering(self.v_max_m_s, self.accel_m_s2, jerk, **extra)

    def straight(self) -> UAV:
        """The same vehicle timed without its corners (no ``accel_m_s2``, jerk, corner radius)."""
        return replace(self, accel_m_s2=None, jerk_m_s3=None, corner_radius_m=None)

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

    @property
    def turning_ids(self) -> list[str]:
        """The fleet's vehicles with a turn radius (ρ > 0), in the fleet's order: what its
        straight-line planners leave to the single turn-aware ones."""
        return [v.id for v in self.fleet if v.uav.turn_radius_m > 0]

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

    def straight(self) -> Scenario:
        """This scenario with every vehicle timed without its corners (``UAV.straight``): what
        the planners that price length plan for."""
        fleet = tuple(replace(v, uav=v.uav.straight()) for v in self.fleet)
        return replace(self, uav=self.uav.straight(), fleet=fleet)

    def leg_times_s(self, points: Any) -> np.ndarray:
        """Seconds over each leg of the polyline ``points`` (M, 2) m: from rest to rest with
        the corners of a multirotor given ``uav.accel_m_s2``, else each leg in the wind."""
        cornering = self.uav.cornering
        if cornering is not None:
            return cornering.leg_times(points)
        return self.leg_timer().times(np.diff(np.asarray(points, float).reshape(-1, 2), axis=0))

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
        self._validate_cornering()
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

    def _validate_cornering(self) -> None:
        u = self.uav
        for name in CORNER_KEYS:
            if getattr(u, name) is not None:
                _finite_positive(f"uav.{name}", getattr(u, name))
        if u.accel_m_s2 is None:
            given = [n for n in CORNER_KEYS[1:] if getattr(u, n) is not None]
            if given:
                raise InputError(f"uav.{given[0]} needs uav.accel_m_s2 (a copter's acceleration)")
            return
        if u.turn_radius_m > 0:
            raise InputError(
                "uav.accel_m_s2 times a multirotor's corners: a vehicle with a turn radius "
                "(a fixed wing) has none"
            )
        if not self.wind.calm:
            raise InputError(
                "uav.accel_m_s2 and a wind are not planned together yet: give one of them"
            )
        t_min = u.cornering.path_time([u.start_m, u.end_m])
        if u.flight_time_s < t_min * (1 - 1e-12):
            raise InfeasibleError(
                f"uav.flight_time_s = {u.flight_time_s:g} s is below the {t_min:.6g} s the "
                f"straight line from start to end takes from rest to rest at "
                f"uav.accel_m_s2 = {u.accel_m_s2:g} m/s²"
            )

    def _validate_wind(self) -> None:
        u, w = self.uav, self.wind
        for name in ("max_airspeed_m_s", "airspeed_decel_m_s2"):
            if getattr(u, name) is not None:
                _finite_positive(f"uav.{name}", getattr(u, name))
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
        **{k: getattr(u, k) for k in CORNER_KEYS if getattr(u, k) is not None},
        **({} if u.airspeed_decel_m_s2 is None else {"airspeed_decel_m_s2": u.airspeed_decel_m_s2}),
    }


def _sensor_dict(s: Sensor) -> dict[str, Any]:
    d: dict[str, Any] = {"id": s.id, "x_m": s.x_m, "y_m": s.y_m, "radius_m": s.radius_m}
    if s.weight != 1.0:
        d["weight"] = s.weight
    if s.noise_var is not None:
        d["noise_var"] = s.noise_var
    return d
