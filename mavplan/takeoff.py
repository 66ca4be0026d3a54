"""Where a fixed wing takes off in a wind, and how it joins its plan at q0.

A fixed wing taking off across or with the wind goes wrong, as real ArduPlane plane-jet SITL
shows in 15 m/s of wind blowing down to the ground (SIM_WIND_T 1). Parked, it weathervanes: stood
in the mission's heading it had turned 21-39° towards the wind by the time it was armed, and
climbed out on that heading, off the line through q0 (20-40 m off it, or never within 50 m).
With the wind behind it, it is blown along before its roll, and ArduPlane holds the course its
GPS shows two seconds into the roll (verify_takeoff: "Holding course", update_heading_hold of
it), the drift's course; it lifts off at an airspeed, so it rolls far (780 m at 27 m/s of
airspeed + 15), and it climbs out at its take-off airspeed plus the wind, reaching q0 at 1.25
V_max over the ground and looping back for it. A field team takes off into the wind.

So in a wind of more than ``WIND_LIMIT_FRACTION`` of V_max blowing more than ``ALIGNED_DEG``
off the start heading's nose, home stands so that the take-off runs into the wind
(``upwind``): the climb-out ends at S, an arc of the plan's turn radius turns from the into-wind
heading to the start heading and ends at A, ``APPROACH_S`` at V_max before q0 on the start
pose's line, and the mission flies S, the arc, A and q0 as waypoints (``upwind_join``). All of
it is take-off, before q0, not in T. Its legs get airspeeds as the plan's do
(``airspeeds.schedule``), so the turn is flown at the plan's ground speed and the vehicle
reaches q0 level, on its line, at the first leg's airspeed. The vehicle stands in the direction
from home to S, the mission's heading (``Mission.start_heading_deg``): into the wind, where a
weathervane leaves it.
"""

from __future__ import annotations

import math

import numpy as np

from mavplan import geometry

WIND_LIMIT_FRACTION = 0.1
"""A wind of more than this share of V_max decides where a fixed wing takes off (5 m/s at the
jet's 50 m/s, about the 10 kt of tailwind light aircraft take off in at most)."""
ALIGNED_DEG = 10.0
"""A wind from within this of the start heading's nose is a headwind: the take-off runs along
the start heading, stood back by ``mission.climb_out_m``."""
APPROACH_S = 15.0
"""The join's last straight, A to q0, is this many seconds at V_max: room to roll out of its
turn onto q0's line (ArduPlane's L1 period is 12-17 s) and settle at the first leg's airspeed."""
TIE_DEG = 170.0
"""A turn of more than this either way is made on the side away from the area's centre."""


def upwind(heading_rad: float, wind_m_s: np.ndarray, v_max_m_s: float) -> bool:
    """Whether a fixed wing whose plan starts on ``heading_rad`` (rad from east) takes off into
    the wind ``wind_m_s`` (east, north m/s) and turns onto it, instead of along it."""
    if not float(np.hypot(*wind_m_s)) > WIND_LIMIT_FRACTION * v_max_m_s:
        return False
    into = math.atan2(-wind_m_s[1], -wind_m_s[0])
    off = abs((heading_rad - into + math.pi) % (2 * math.pi) - math.pi)
    return off > math.radians(ALIGNED_DEG)


def upwind_join(
    q0: np.ndarray,
    heading_rad: float,
    wind_m_s: np.ndarray,
    climb_m: float,
    approach_m: float,
    radius_m: float,
    away_from: np.ndarray,
) -> tuple[np.ndarray, geometry.Arc]:
    """The take-off into the wind ``wind_m_s`` (east, north m/s, not calm) that joins the pose
    (``q0``, ``heading_rad``): (home, S, A) as a (3, 2) array of ENU metres and the arc from S
    to A. Home is ``climb_m`` behind S against the wind, the arc of ``radius_m`` turns from the
    into-wind heading to ``heading_rad``, A is ``approach_m`` behind q0 along it. A turn of about
    half a circle goes round on the side whose centre is farther from ``away_from`` (the area's
    centre), so that the join stays outside it."""
    into = math.atan2(-wind_m_s[1], -wind_m_s[0])
    u0 = np.array([math.cos(heading_rad), math.sin(heading_rad)])
    a = np.asarray(q0, float) - approach_m * u0
    sweep = (heading_rad - into + math.pi) % (2 * math.pi) - math.pi
    sweeps = [sweep]
    if abs(sweep) > math.radians(TIE_DEG):
        sweeps.append(sweep - math.copysign(2 * math.pi, sweep))
    arcs = [_arc_ending(a, heading_rad, radius_m, s) for s in sweeps]
    arc = max(arcs, key=lambda c: float(np.hypot(*(np.array(c.center) - away_from))))
    s = np.array(arc.start)
    home = s - climb_m * np.array([math.cos(into), math.sin(into)])
    return np.vstack([home, s, a]), arc


def _arc_ending(end: np.ndarray, heading_rad: float, radius_m: float, sweep: float) -> geometry.Arc:
    """The arc of ``radius_m`` and signed ``sweep`` (rad, > 0 left) that ends at ``end`` on
    ``heading_rad``."""
    side = math.copysign(1.0, sweep)  # the centre is on the left of a left turn
    normal = side * np.array([-math.sin(heading_rad), math.cos(heading_rad)])
    center = np.asarray(end, float) + radius_m * normal
    end_angle = heading_rad - side * math.pi / 2
    return geometry.Arc((float(center[0]), float(center[1])), radius_m, end_angle - sweep, sweep)
