"""The air the built-in vehicle flies in, blown as ArduPilot SITL blows it.

SITL (SITL_State::_simulator_servos, SIM_Aircraft.cpp Aircraft::update_wind) takes a steady
wind SIM_WIND_SPD from SIM_WIND_DIR (the compass direction it comes from) and, with its default
SIM_WIND_T 0, weakens it near the ground: the speed times sqrt(h / SIM_WIND_T_ALT) below
SIM_WIND_T_ALT = 60 m of height. Measured on ArduCopter 4.7 SITL, 5 m/s from 45°, its quad at
its 10.3 m/s airspeed limit made 6.76 m/s upwind at 30 m (10.3 − 5·sqrt(0.5)) and 5.31 m/s at
70 m. Off the ground SIM_WIND_TURB σ adds turbulence: each SITL physics step a horizontal speed
h ← 0.98·h + 10σ·N(0, 1)·0.02 (its standard deviation about σ) along an azimuth drawn anew each
step, and likewise a vertical one (not modelled here: the built-in's climb is commanded).

The vehicle is carried by the air it feels: the true air through a first-order lag of
``RESPONSE_S`` (the airframe's inertia against drag), so a steady wind is felt in full and the
turbulence, white at SITL's physics rate, only as a jitter; the airspeed it reads is against the
true air. Deterministic for a seed.
"""

from __future__ import annotations

import math

import numpy as np

from mavplan.wind import Wind

PROFILE_HEIGHT_M = 60.0
"""SIM_WIND_T_ALT: below this height SITL's wind is speed·sqrt(h / 60)."""
SITL_RATE_HZ = 1200.0
"""ArduPilot SITL's physics rate (SIM_RATE_HZ), the step of its turbulence filter."""
TURBULENCE_IIR = 0.98
RESPONSE_S = 1.0
"""Time constant (s) with which the airframe takes up a change of the air it flies in."""


class Air:
    """A steady ``wind`` with SITL's height profile and its turbulence of standard deviation
    ``gust_m_s`` (SIM_WIND_TURB, m/s), seeded by ``seed``."""

    def __init__(self, wind: Wind, gust_m_s: float = 0.0, seed: int = 0) -> None:
        self.wind = wind
        self.gust_m_s = gust_m_s
        self._rng = np.random.default_rng(seed)
        self._h = 0.0
        self.turbulence = np.zeros(2)
        """The turbulence of the last step, east and north m/s."""

    def steady(self, height_m: float) -> np.ndarray:
        """The steady wind (east, north m/s) at ``height_m`` above home."""
        w = self.wind.velocity_m_s
        if height_m < PROFILE_HEIGHT_M:
            w = w * math.sqrt(max(height_m, 0.0) / PROFILE_HEIGHT_M)
        return w

    def step(self, dt: float, height_m: float, airborne: bool) -> np.ndarray:
        """Advance the turbulence by ``dt`` s and return the air's velocity (east, north m/s)
        at ``height_m``: the mean over the SITL physics steps of this one."""
        w = self.steady(height_m)
        if self.gust_m_s <= 0.0 or not airborne:
            self.turbulence = np.zeros(2)
            return w
        n = max(1, round(dt * SITL_RATE_HZ))
        a = TURBULENCE_IIR
        kicks = 10.0 * self.gust_m_s * (1.0 - a) * self._rng.standard_normal(n)
        powers = a ** np.arange(1, n + 1)
        h = powers * (self._h + np.cumsum(kicks / powers))
        self._h = float(h[-1])
        azimuth = self._rng.uniform(0.0, 2.0 * math.pi, n)
        self.turbulence = np.array([np.mean(h * np.cos(azimuth)), np.mean(h * np.sin(azimuth))])
        return w + self.turbulence
