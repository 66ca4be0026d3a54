"""The air the built-in vehicle flies in, blown as ArduPilot SITL blows it.

SITL (SITL_State::_simulator_servos, SIM_Aircraft.cpp Aircraft::update_wind) takes a steady
wind SIM_WIND_SPD from SIM_WIND_DIR (the compass direction it comes from) and, with its default
SIM_WIND_T 0, weakens it near the ground: the speed times sqrt(h / SIM_WIND_T_ALT) below
SIM_WIND_T_ALT = 60 m of height. Measured on ArduCopter 4.7 SITL, 5 m/s from 45°, its quad at
its 10.3 m/s airspeed limit made 6.76 m/s upwind at 30 m (10.3 − 5·sqrt(0.5)) and 5.31 m/s at
70 m.

Off the ground SIM_WIND_TURB σ adds turbulence: each SITL physics step (1200 Hz) a horizontal
speed h ← 0.98·h + 10σ·N(0, 1)·0.02 (standard deviation about σ) along an azimuth drawn anew,
so white at that rate; what a vehicle shows of it is its airframe's aerodynamics filtering
that, which a point mass has not. The built-in therefore blows the gust the airframe is
carried by, a 2-D Ornstein-Uhlenbeck velocity of ``GUST_CORRELATION_S`` whose standard
deviation per axis is ``GUST_CARRIED[vehicle]``·σ, and (fixed wing) adds the pitot's share of
the turbulence to the airspeed it reads, ``PITOT_TURBULENCE``·σ. Both shares are measured on
SITL at σ = 3 m/s in 8 m/s (ArduPlane ``plane``: ground speed σ 0.72-0.84 m/s on its legs,
airspeed reading σ 1.02-1.10) and 5 m/s (ArduCopter quad: 0.23 m/s upwind at its airspeed
limit, where nothing is left to reject it; 0.04-0.10 with room). The correlation time is not
measured. Deterministic for a seed.
"""

from __future__ import annotations

import math

import numpy as np

from mavplan.wind import Wind

PROFILE_HEIGHT_M = 60.0
"""SIM_WIND_T_ALT: below this height SITL's wind is speed·sqrt(h / 60)."""
GUST_CARRIED = {"fixedwing": 0.27, "multirotor": 0.077}
"""Standard deviation per axis of the gust an airframe is carried by, per m/s of SIM_WIND_TURB."""
PITOT_TURBULENCE = 0.35
"""Standard deviation of the turbulence in a fixed wing's airspeed reading, per m/s of it."""
GUST_CORRELATION_S = 2.0


class Air:
    """A steady ``wind`` with SITL's height profile and turbulence of SIM_WIND_TURB
    ``gust_m_s`` (m/s) as a ``vehicle`` (multirotor, fixedwing) feels it, seeded by ``seed``."""

    def __init__(self, wind: Wind, gust_m_s: float, seed: int, vehicle: str) -> None:
        self.wind = wind
        self.gust_m_s = gust_m_s
        self._carried = GUST_CARRIED[vehicle] * gust_m_s
        self._pitot = PITOT_TURBULENCE * gust_m_s if vehicle == "fixedwing" else 0.0
        self._rng = np.random.default_rng(seed)
        self.gust = np.zeros(2)
        """The gust the vehicle is carried by now, east and north m/s."""
        self.pitot_error_m_s = 0.0
        """What turbulence adds to the airspeed read now (m/s)."""

    def steady(self, height_m: float) -> np.ndarray:
        """The steady wind (east, north m/s) at ``height_m`` above home."""
        w = self.wind.velocity_m_s
        if height_m < PROFILE_HEIGHT_M:
            w = w * math.sqrt(max(height_m, 0.0) / PROFILE_HEIGHT_M)
        return w

    def step(self, dt: float, height_m: float, airborne: bool) -> np.ndarray:
        """Advance the gusts by ``dt`` s; the air the vehicle is carried by at ``height_m``
        (east, north m/s): the steady wind plus, off the ground, the gust."""
        w = self.steady(height_m)
        if self.gust_m_s <= 0.0 or not airborne:
            self.gust = np.zeros(2)
            self.pitot_error_m_s = 0.0
            return w
        a = math.exp(-dt / GUST_CORRELATION_S)
        kick = self._carried * math.sqrt(1.0 - a * a) * self._rng.standard_normal(2)
        self.gust = a * self.gust + kick
        self.pitot_error_m_s = self._pitot * float(self._rng.standard_normal())
        return w + self.gust
