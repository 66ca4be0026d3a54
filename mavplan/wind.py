"""Steady horizontal wind, and what it does to the time of a straight leg over the ground.

A vehicle with airspeeds up to ``airspeed_max`` in a wind of velocity w makes good the ground
velocity g = a + w for any air velocity |a| <= airspeed_max; the speed cap V_max holds over the
ground, |g| <= V_max. A straight leg v (metres, ENU) therefore takes the least t with

    |v − t·w| <= airspeed_max·t   and   |v| <= V_max·t,

the gauge of the lens of feasible ground velocities: convex and positively homogeneous in v, but
not symmetric (a leg and its reverse differ). With D = airspeed_max² − |w|² > 0 the first bound is
t >= (|L v| − w·v) / D, L = sqrt(w wᵀ + D·I), a second-order cone in v; ``LegTimer`` evaluates it
and hands (P4) its cone data. In still air with airspeed_max >= V_max it is |v| / V_max.

Directions: ``from_deg`` is the compass direction the wind blows from (0 = from the north,
clockwise), as forecasts and autopilots state it; vectors are ENU (x east, y north), m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from mavplan.errors import InputError
from mavplan.ioutil import is_number


@dataclass(frozen=True)
class Wind:
    """A steady horizontal wind: ``speed_m_s`` from the compass direction ``from_deg``."""

    speed_m_s: float = 0.0
    from_deg: float = 0.0

    def validate(
        self, speed_name: str = "wind.speed_m_s", from_name: str = "wind.from_deg"
    ) -> None:
        """Raise InputError naming the first bad field (by the names given)."""
        s, d = self.speed_m_s, self.from_deg
        if not is_number(s) or not math.isfinite(s) or s < 0:
            raise InputError(f"{speed_name} must be a number >= 0 (m/s), got {s!r}")
        if not is_number(d) or not math.isfinite(d):
            raise InputError(f"{from_name} must be a compass direction in degrees, got {d!r}")

    @property
    def calm(self) -> bool:
        """No wind at all: every plan is then exactly the still-air plan."""
        return self.speed_m_s == 0.0

    @property
    def velocity_m_s(self) -> np.ndarray:
        """The air's velocity (east, north), m/s: it blows towards ``from_deg`` + 180°."""
        th = math.radians(self.from_deg)
        return np.array([-self.speed_m_s * math.sin(th), -self.speed_m_s * math.cos(th)])

    @classmethod
    def from_velocity(cls, east_m_s: float, north_m_s: float) -> Wind:
        """The wind whose air moves at (east, north) m/s."""
        speed = math.hypot(east_m_s, north_m_s)
        if speed == 0.0:
            return cls()
        return cls(speed, math.degrees(math.atan2(-east_m_s, -north_m_s)) % 360.0)

    def to_json(self) -> dict[str, float]:
        return {"speed_m_s": float(self.speed_m_s), "from_deg": float(self.from_deg)}

    def describe(self) -> str:
        """``"8 m/s from 45°"``, or ``"calm"``."""
        return "calm" if self.calm else f"{self.speed_m_s:g} m/s from {self.from_deg:g}°"


CALM = Wind()


@dataclass(frozen=True)
class LegTimer:
    """Times of straight legs over the ground for one vehicle in one wind.

    ``v_max_m_s`` is the ground-speed cap, ``airspeed_max_m_s`` the most airspeed the vehicle
    flies; ``wind`` must be slower than ``airspeed_max_m_s`` (checked by ``check``)."""

    v_max_m_s: float
    airspeed_max_m_s: float
    wind: Wind = CALM

    def check(self) -> None:
        """InputError when the vehicle cannot make headway against the wind."""
        if self.wind.speed_m_s >= self.airspeed_max_m_s:
            raise InputError(
                f"wind {self.wind.describe()} is not slower than the airframe's "
                f"uav.max_airspeed_m_s = {self.airspeed_max_m_s:g} m/s: it cannot fly against it"
            )

    @property
    def _d(self) -> float:
        return self.airspeed_max_m_s**2 - self.wind.speed_m_s**2

    @property
    def cone(self) -> tuple[np.ndarray, np.ndarray, float]:
        """(L, w, D) with t_air(v) = (|L v| − w·v) / D: the air bound as a second-order cone."""
        w, d = self.wind.velocity_m_s, self._d
        n = float(np.linalg.norm(w))
        u = w / n if n > 0 else np.zeros(2)
        sd = math.sqrt(d)
        ell = sd * np.eye(2) + (self.airspeed_max_m_s - sd) * np.outer(u, u)
        return ell, w, d

    def times(self, legs: ArrayLike) -> np.ndarray:
        """Seconds to fly each leg (..., 2) metres: the larger of the cap's and the air's."""
        v = np.asarray(legs, float)
        w, d = self.wind.velocity_m_s, self._d
        n2 = np.einsum("...i,...i->...", v, v)
        vw = v @ w
        t_air = (np.sqrt(vw * vw + d * n2) - vw) / d
        return np.maximum(np.sqrt(n2) / self.v_max_m_s, t_air)

    def path_time(self, points: ArrayLike) -> float:
        """Seconds along a polyline (M, 2) metres."""
        p = np.asarray(points, float).reshape(-1, 2)
        return float(self.times(np.diff(p, axis=0)).sum())

    def airspeeds(self, legs: ArrayLike) -> np.ndarray:
        """Airspeed (m/s) each leg is flown at when flown in ``times``: |v / t − w|."""
        v = np.asarray(legs, float)
        t = self.times(v)
        g = v / np.where(t > 0, t, 1.0)[..., None]
        return np.linalg.norm(g - self.wind.velocity_m_s, axis=-1)
