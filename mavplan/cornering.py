"""A multirotor's time along a polyline: it slows down for each corner and speeds up again.

The planners' still-air model flies every leg at V_max and turns on the spot. A real copter's
waypoint navigation (ArduCopter AC_WPNav with its S-curves, PX4 FlightTaskAuto) accelerates
at most ``accel`` m/s², its acceleration changing at most ``jerk`` m/s³, and passes a corner
at a speed that falls with the turn:

- the corner speed of a turn by θ (the heading change, 0 straight on, π back the way it came)
  is c(θ) = sqrt(a · R · cot(θ/2)), at most V_max: the speed of a circle tangent to both legs
  ``corner_radius_m`` R from the corner held at lateral acceleration a. It is PX4's
  computeMaxSpeedInWaypoint (R = MPC_XY_TRAJ_P · the acceptance radius, a = MPC_ACC_HOR) and
  near what ArduCopter's blend of two S-curve legs gives (it starts the next leg while the
  last decelerates, as long as the blend stays within WPNAV_RADIUS of the corner);
- each leg is flown as if from rest to rest (ArduCopter plans each leg so, and blends them;
  PX4 must be able to stop within the leg ahead): the speed at a vertex is at most what the
  vehicle reaches from rest within half of either leg beside it;
- the flight starts and ends at rest (the departure from a hover over the start, the arrival
  in a stop over the end);
- between vertices the speed follows the fastest jerk-limited profile: a change of speed by
  Δv takes Δv/a + a/j seconds (2·sqrt(Δv/j) when Δv < a²/j) and covers the mean of the two
  speeds times that.

The time of a polyline is the sum of its legs' times on that profile (``leg_times``); without
corners, at full speed on long legs, it is length/V_max plus what the starts and stops cost.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

BISECTIONS = 48
"""Halvings of a speed interval (m/s) when a speed is solved for: 2⁻⁴⁸ of V_max."""


@dataclass(frozen=True)
class Cornering:
    """A multirotor's horizontal limits: top speed ``v_max_m_s``, acceleration ``accel_m_s2``,
    jerk ``jerk_m_s3`` (inf: the acceleration changes at once) and the corner radius
    ``corner_radius_m`` of its corner speeds (module docstring)."""

    v_max_m_s: float
    accel_m_s2: float
    jerk_m_s3: float = math.inf
    corner_radius_m: float = 2.5

    def change_time_s(self, dv_m_s: float) -> float:
        """Seconds to change speed by ``dv_m_s`` (m/s, either sign) on the jerk-limited ramp."""
        dv, a, j = abs(dv_m_s), self.accel_m_s2, self.jerk_m_s3
        if dv == 0.0:
            return 0.0
        if dv >= a * a / j:
            return dv / a + a / j
        return 2.0 * math.sqrt(dv / j)

    def change_m(self, v0_m_s: float, v1_m_s: float) -> float:
        """Metres covered changing speed from ``v0_m_s`` to ``v1_m_s`` (m/s)."""
        return 0.5 * (v0_m_s + v1_m_s) * self.change_time_s(v1_m_s - v0_m_s)

    def reach_m_s(self, v0_m_s: float, length_m: float) -> float:
        """The highest speed (m/s, at most V_max) reached from ``v0_m_s`` within ``length_m``
        metres, or slowed from to ``v0_m_s`` within them (the ramp is symmetric)."""
        v = self.v_max_m_s
        if self.change_m(v0_m_s, v) <= length_m:
            return v
        lo, hi = v0_m_s, v
        for _ in range(BISECTIONS):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self.change_m(v0_m_s, mid) <= length_m else (lo, mid)
        return lo

    def corner_m_s(self, turn_rad: float) -> float:
        """The speed (m/s) at a corner turning by ``turn_rad`` (0 straight on, π reversing)."""
        half = 0.5 * abs(turn_rad)
        if half <= 0.0:
            return self.v_max_m_s
        if half >= 0.5 * math.pi:
            return 0.0
        cot = math.cos(half) / math.sin(half)
        return min(self.v_max_m_s, math.sqrt(self.accel_m_s2 * self.corner_radius_m * cot))

    def leg_time_s(self, length_m: float, v_in_m_s: float, v_out_m_s: float) -> float:
        """Seconds over a leg of ``length_m`` entered at ``v_in_m_s`` and left at ``v_out_m_s``
        (each reachable from the other within it): up to the highest speed the leg allows,
        cruise, down."""
        if length_m <= 0.0:
            return 0.0
        top = self.v_max_m_s
        ramps = self.change_m(v_in_m_s, top) + self.change_m(top, v_out_m_s)
        if ramps > length_m:  # no cruise at V_max: the highest peak that fits
            lo, hi = max(v_in_m_s, v_out_m_s), top
            for _ in range(BISECTIONS):
                mid = 0.5 * (lo + hi)
                fits = self.change_m(v_in_m_s, mid) + self.change_m(mid, v_out_m_s) <= length_m
                lo, hi = (mid, hi) if fits else (lo, mid)
            top = lo
            ramps = self.change_m(v_in_m_s, top) + self.change_m(top, v_out_m_s)
        cruise = max(0.0, length_m - ramps) / top if top > 0 else 0.0
        return self.change_time_s(top - v_in_m_s) + self.change_time_s(top - v_out_m_s) + cruise

    def vertex_speeds(self, points: ArrayLike) -> np.ndarray:
        """The speed (m/s) at each vertex of the polyline ``points`` (M, 2) m: 0 at its ends,
        each corner's speed, at most what half of either leg beside it allows from rest, and
        what the vertices before and after it allow (a forward and a backward pass). A point
        repeated takes the speed of the one before it (the corner is where the path turns)."""
        p = np.asarray(points, float).reshape(-1, 2)
        lengths = np.hypot(*np.diff(p, axis=0).T)
        moves = np.flatnonzero(lengths > 0)
        if not len(moves):
            return np.zeros(len(p))
        # the distinct vertices: the start of each leg that moves, and the end of the last one
        q = np.vstack((p[moves], p[moves[-1] + 1]))
        n = lengths[moves]
        legs = np.diff(q, axis=0)
        heading = np.arctan2(legs[:, 1], legs[:, 0])
        v = np.zeros(len(q))
        for k in range(1, len(q) - 1):
            turn = math.remainder(heading[k] - heading[k - 1], 2 * math.pi)
            v[k] = min(
                self.corner_m_s(turn),
                self.reach_m_s(0.0, 0.5 * n[k - 1]),
                self.reach_m_s(0.0, 0.5 * n[k]),
            )
        for k in range(1, len(q)):
            v[k] = min(v[k], self.reach_m_s(v[k - 1], n[k - 1]))
        for k in range(len(q) - 2, -1, -1):
            v[k] = min(v[k], self.reach_m_s(v[k + 1], n[k]))
        # back onto every vertex of p: each takes the speed of the distinct vertex it repeats
        which = np.cumsum(np.concatenate(([0], lengths > 0)))
        return v[which]

    def leg_times(self, points: ArrayLike) -> np.ndarray:
        """Seconds over each leg of the polyline ``points`` (M, 2) m, from rest to rest."""
        p = np.asarray(points, float).reshape(-1, 2)
        lengths = np.hypot(*np.diff(p, axis=0).T)
        v = self.vertex_speeds(p)
        return np.array(
            [self.leg_time_s(float(n), float(v[k]), float(v[k + 1])) for k, n in enumerate(lengths)]
        )

    def path_time(self, points: ArrayLike) -> float:
        """Seconds along the polyline ``points`` (M, 2) m, from rest to rest."""
        return float(self.leg_times(points).sum())

    def turn_time_s(self, turn_rad: float, in_m: float, out_m: float) -> float:
        """Seconds a corner turning by ``turn_rad`` between legs of ``in_m`` and ``out_m``
        metres adds to them: their time through it, against straight on, both flown between
        vertices passed at V_max."""
        v = self.v_max_m_s

        def through(turn: float) -> float:
            c = self.corner_m_s(turn)
            c = min(c, self.reach_m_s(0.0, 0.5 * in_m), self.reach_m_s(0.0, 0.5 * out_m))
            c = min(c, self.reach_m_s(v, in_m), self.reach_m_s(v, out_m))
            return self.leg_time_s(in_m, v, c) + self.leg_time_s(out_m, c, v)

        return through(turn_rad) - through(0.0)
