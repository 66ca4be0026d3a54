"""Point-mass flight models in the local ENU frame (x east, y north, z up; metres, seconds).

A multirotor follows a commanded ground velocity with bounded horizontal and vertical
acceleration; in wind it reaches only the ground velocities its airspeed limit allows
(``reachable``), and a change of the wind it is carried by moves it until its controller
catches up. A fixed wing flies at a commanded airspeed along its heading, its ground velocity
that plus the wind, and turns its heading at a rate limited by its bank angle; guidance steers
its ground track (``State.crab`` is the angle from heading to track). The guidance helpers turn
a target point into such a command. Everything here is pure and deterministic; in still air
the wind terms are exact zeros.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mavplan.sim.autopilots import GRAVITY_M_S2, Limits, l1_distance_m

VERTICAL_ACCEL_M_S2 = 3.0
BRAKE_FRACTION = 0.8
"""Braking profiles plan with this share of the acceleration limit, leaving room to correct."""
SETTLE_GAIN_1_S = 1.0
"""Proportional gain near a stop target, so that the final approach converges smoothly."""
TECS_AIRSPEED_LAG_S = 1.7
"""ArduPlane's airspeed follows its TECS demand (``tecs_speed_demand``) as a first-order lag of
this time constant: real ArduPlane 4.7 SITL's ``plane`` (dataflash TECS sp against spdem, a
DO_CHANGE_SPEED from 22 to 14 m/s and back in still air) trailed its demand by 1.3-1.4 m/s
while it came down at 0.78 m/s², by 2.0-2.2 m/s while it went up at 1.3-1.5, and was within
0.1 m/s of it 6-7 s after the demand stopped (it also overshot a speed-up by 1 m/s for some
10 s, which this lag leaves out)."""


@dataclass
class State:
    """Kinematic state: position (m), ground velocity (m/s), course (rad, math angle from east:
    a multirotor's direction of motion, a fixed wing's heading), the wind it is carried by
    (m/s) and a fixed wing's crab angle from heading to ground track (rad, > 0 to the left)."""

    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    vx: float = 0.0
    vy: float = 0.0
    vz: float = 0.0
    course: float = math.pi / 2
    on_ground: bool = True
    wx: float = 0.0
    wy: float = 0.0
    crab: float = 0.0
    path_speed: float = 0.0
    path_accel: float = 0.0
    """A multirotor's speed (m/s) and acceleration (m/s²) along its mission leg, when its
    path's speed changes are jerk-limited (``path_step``)."""
    speed_demand: float = 0.0
    """ArduPlane's rate-limited airspeed demand (TECS ``_TAS_dem_adj``, true m/s)."""

    @property
    def ground_speed(self) -> float:
        return math.hypot(self.vx, self.vy)

    @property
    def airspeed(self) -> float:
        """Speed through the air it is carried by (m/s)."""
        return math.hypot(self.vx - self.wx, self.vy - self.wy)

    @property
    def track(self) -> float:
        """Direction of the ground velocity (rad, math angle from east)."""
        return self.course + self.crab


def reachable(
    vx: float, vy: float, wind: tuple[float, float], airspeed_max: float
) -> tuple[float, float]:
    """The ground velocity (m/s) along (vx, vy), no faster than it, that an airspeed of at most
    ``airspeed_max`` makes good in ``wind`` (east, north m/s): the command itself when it is
    within reach, else the fastest along its direction; against a wind too strong for any,
    the reachable velocity nearest the command (it drifts)."""
    speed = math.hypot(vx, vy)
    wx, wy = wind
    off = math.hypot(vx - wx, vy - wy)
    if off <= airspeed_max:
        return vx, vy
    if speed > 0.0:
        ux, uy = vx / speed, vy / speed
        along = ux * wx + uy * wy
        disc = airspeed_max**2 - (wx * wx + wy * wy) + along * along
        reach = along + math.sqrt(disc) if disc >= 0.0 else -1.0
        if reach >= 0.0:
            return ux * reach, uy * reach
    k = airspeed_max / off
    return wx + k * (vx - wx), wy + k * (vy - wy)


def carry(s: State, wind: tuple[float, float]) -> None:
    """The air ``s`` is carried by becomes ``wind`` (east, north m/s): its change moves the
    vehicle with it before its controller answers."""
    s.vx += wind[0] - s.wx
    s.vy += wind[1] - s.wy
    s.wx, s.wy = wind


def _limit(dx: float, dy: float, limit: float) -> tuple[float, float]:
    n = math.hypot(dx, dy)
    if n <= limit or n == 0.0:
        return dx, dy
    return dx * limit / n, dy * limit / n


def path_step(s: State, target: float, accel: float, jerk: float, dt: float) -> float:
    """Advance the speed along the path ``s.path_speed`` (m/s) by ``dt`` towards ``target``,
    its acceleration ``s.path_accel`` changing at most ``jerk``·dt towards the most that still
    comes down to zero as the speed reaches the target (sqrt(2·jerk·error), at most
    ``accel``), as a multirotor's S-curve path does; returns the new speed."""
    e = target - s.path_speed
    want = math.copysign(min(accel, math.sqrt(2.0 * jerk * abs(e))), e)
    s.path_accel = _approach(s.path_accel, want, jerk * dt)
    step = s.path_accel * dt
    if abs(step) >= abs(e) and step * e >= 0.0:  # there: hold the speed
        s.path_speed, s.path_accel = target, 0.0
    else:
        s.path_speed = max(0.0, s.path_speed + step)
    return s.path_speed


def tecs_speed_demand(
    demand: float, target: float, airspeed: float, lim: Limits, dt: float
) -> float:
    """ArduPlane's airspeed demand ``demand`` (true m/s) moved ``dt`` towards ``target`` the way
    AP_TECS::_update_speed_demand (4.6+) limits its rate at true ``airspeed``: up at half the
    climb's energy rate, 0.5·g·TECS_CLMB_MAX / airspeed; down at 0.9 of the glide's,
    0.9·g·TECS_SINK_MIN / cruise up to the cruise airspeed, 0.9·g·TECS_SINK_MAX / AIRSPEED_MAX
    from the maximum up, linear between (its ``linear_interpolate``: at or below the maximum
    the latter when the two are equal)."""
    up = 0.5 * GRAVITY_M_S2 * lim.climb_m_s / max(airspeed, 3.0)
    at_cruise = 0.9 * GRAVITY_M_S2 * lim.sink_min_m_s / lim.cruise_m_s
    at_max = 0.9 * GRAVITY_M_S2 * lim.sink_m_s / lim.max_m_s
    lo, hi = lim.cruise_m_s, lim.max_m_s
    if lo >= hi:
        down = at_max if airspeed <= hi else at_cruise
    else:
        share = min(max((airspeed - lo) / (hi - lo), 0.0), 1.0)
        down = at_cruise + share * (at_max - at_cruise)
    return min(max(target, demand - down * dt), demand + up * dt)


def _approach(value: float, target: float, step: float) -> float:
    return min(value + step, target) if target > value else max(value - step, target)


def step_multirotor(
    s: State,
    vx: float,
    vy: float,
    vz: float,
    accel: float,
    dt: float,
    airspeed_max: float = math.inf,
) -> None:
    """Advance ``s`` by ``dt`` towards ground velocity (vx, vy, vz) with the acceleration
    limits, as far as ``airspeed_max`` (m/s) reaches in the wind ``s`` is carried by."""
    vx, vy = reachable(vx, vy, (s.wx, s.wy), airspeed_max)
    dvx, dvy = _limit(vx - s.vx, vy - s.vy, accel * dt)
    s.vx += dvx
    s.vy += dvy
    s.vz = _approach(s.vz, vz, VERTICAL_ACCEL_M_S2 * dt)
    _integrate(s, dt)
    if s.ground_speed > 0.3:
        s.course = math.atan2(s.vy, s.vx)


def step_fixedwing(
    s: State,
    course: float,
    speed: float,
    vz: float,
    accel: float,
    max_bank_rad: float,
    dt: float,
) -> None:
    """Advance ``s``: airspeed towards ``speed``, ground track towards ``course`` at the bank
    limit."""
    err = (course - s.track + math.pi) % (2 * math.pi) - math.pi
    step_fixedwing_lateral(s, math.copysign(math.inf, err), speed, vz, accel, max_bank_rad, dt, err)


def step_fixedwing_lateral(
    s: State,
    lateral_accel: float,
    speed: float,
    vz: float,
    accel: float,
    max_bank_rad: float,
    dt: float,
    max_turn: float = math.inf,
) -> None:
    """Advance ``s``: speed towards ``speed``; turn with ``lateral_accel`` (m/s², > 0 to the
    left) limited by the bank, a = g·tan(bank), and by ``max_turn`` (rad) in this step. ``speed``
    is the airspeed, and the heading turns at a / airspeed; the ground velocity is the air
    velocity plus the wind ``s`` is carried by."""
    v = _approach(s.airspeed, speed, accel * dt)
    if v > 1.0:
        limit = GRAVITY_M_S2 * math.tan(max_bank_rad)
        turn = max(-limit, min(limit, lateral_accel)) / v * dt
        s.course += max(-abs(max_turn), min(abs(max_turn), turn))
    c, n = math.cos(s.course), math.sin(s.course)
    s.vx, s.vy = v * c + s.wx, v * n + s.wy
    s.crab = math.atan2(c * s.wy - n * s.wx, v + c * s.wx + n * s.wy)
    s.vz = _approach(s.vz, vz, VERTICAL_ACCEL_M_S2 * dt)
    _integrate(s, dt)


def _angle_to(s: State, dx: float, dy: float) -> float:
    """Angle (rad, > 0 to the left) from the ground track of ``s`` to the direction (dx, dy)."""
    c, n = math.cos(s.course), math.sin(s.course)
    return math.atan2(c * dy - n * dx, c * dx + n * dy) - s.crab


def l1_lateral_accel(
    s: State,
    prev: tuple[float, float],
    target: tuple[float, float],
    period_s: float,
    damping: float,
) -> float:
    """Lateral acceleration (m/s², > 0 to the left) that follows the leg ``prev``→``target``
    the way ArduPlane's L1 controller does (AP_L1_Control::update_waypoint) with guidance
    ``period_s`` and ``damping`` ζ: aim at a point one L1 distance ahead on the leg,
    a = 4ζ²·V²/L1·sin η, with η the angle from the course to that point, the cross-track part
    limited to 45°; far behind the leg's start it heads for the start, far past its end for
    the end."""
    v = max(s.ground_speed, 1.0)
    l1 = l1_distance_m(v, period_s, damping)
    ax, ay = s.x - prev[0], s.y - prev[1]
    lx, ly = target[0] - prev[0], target[1] - prev[1]
    length = math.hypot(lx, ly)
    dist_a = math.hypot(ax, ay)
    if length < 1e-6:
        eta = _angle_to(s, target[0] - s.x, target[1] - s.y)
    else:
        ux, uy = lx / length, ly / length
        along = ax * ux + ay * uy
        if dist_a > l1 and along / dist_a < -math.sqrt(0.5):
            eta = _angle_to(s, -ax, -ay)
        elif along > length + 3.0 * v:
            eta = _angle_to(s, target[0] - s.x, target[1] - s.y)
        else:
            cross = ux * ay - uy * ax  # > 0: left of the leg
            heading_off = _angle_to(s, ux, uy)  # course to leg direction
            eta = heading_off - math.asin(max(-math.sqrt(0.5), min(math.sqrt(0.5), cross / l1)))
    eta = max(-math.pi / 2, min(math.pi / 2, eta))
    return 4.0 * damping**2 * v * v / l1 * math.sin(eta)


def step_unpowered(s: State, dt: float) -> None:
    """Motors off: on the ground nothing moves, in the air the vehicle falls."""
    if s.on_ground:
        s.vx = s.vy = s.vz = 0.0
        return
    s.vz -= GRAVITY_M_S2 * dt
    _integrate(s, dt)


def _integrate(s: State, dt: float) -> None:
    s.x += s.vx * dt
    s.y += s.vy * dt
    s.z += s.vz * dt
    if s.z <= 0.0 and s.vz <= 0.0:
        s.z, s.vz = 0.0, 0.0
        s.on_ground = True
    elif s.z > 0.0:
        s.on_ground = False


def braking_speed(distance: float, end_speed: float, accel: float) -> float:
    """Highest speed from which ``accel`` still slows to ``end_speed`` within ``distance``."""
    v = math.sqrt(end_speed**2 + 2.0 * BRAKE_FRACTION * accel * max(distance, 0.0))
    if end_speed <= 0.0:
        v = min(v, SETTLE_GAIN_1_S * distance)
    return v


def corner_speed(
    prev: tuple[float, float],
    wp: tuple[float, float],
    nxt: tuple[float, float] | None,
    radius: float,
    cruise: float,
    accel: float,
) -> float:
    """Speed at which to reach ``wp``'s acceptance circle so the turn to ``nxt`` stays round.

    An arc of radius R = v²/a that is tangent to both legs touches them R·tan(θ/2) from the
    corner; asking that this be the acceptance radius gives v = sqrt(a·r / tan(θ/2)).
    A stop (no next leg) or a reversal gives 0.
    """
    if nxt is None or radius <= 0.0:
        return 0.0
    theta = turn_angle(prev, wp, nxt)
    if theta < 1e-3:
        return cruise
    if theta > math.pi - 1e-3:
        return 0.0
    return min(cruise, math.sqrt(accel * radius / math.tan(theta / 2.0)))


def turn_angle(
    prev: tuple[float, float], wp: tuple[float, float], nxt: tuple[float, float]
) -> float:
    """How far the course turns at ``wp`` from the leg prev→wp onto wp→nxt, radians in [0, π]."""
    a2 = math.atan2(nxt[1] - wp[1], nxt[0] - wp[0])
    a1 = (
        a2
        if math.hypot(wp[0] - prev[0], wp[1] - prev[1]) < 1e-6
        else math.atan2(wp[1] - prev[1], wp[0] - prev[0])
    )
    return abs((a2 - a1 + math.pi) % (2 * math.pi) - math.pi)


def track_direction(
    x: float,
    y: float,
    prev: tuple[float, float],
    target: tuple[float, float],
    lookahead: float,
) -> tuple[float, float]:
    """Unit vector towards a point ``lookahead`` metres ahead on the leg prev→target.

    The aim point never goes past ``target``, so the vehicle never cuts towards the next leg.
    """
    lx, ly = target[0] - prev[0], target[1] - prev[1]
    length = math.hypot(lx, ly)
    if length > 1e-6:
        ux, uy = lx / length, ly / length
        along = (x - prev[0]) * ux + (y - prev[1]) * uy
        reach = min(max(along, 0.0) + lookahead, length)
        ax, ay = prev[0] + ux * reach, prev[1] + uy * reach
    else:
        ax, ay = target
    dx, dy = ax - x, ay - y
    n = math.hypot(dx, dy)
    if n < 1e-9:
        dx, dy = target[0] - x, target[1] - y
        n = math.hypot(dx, dy)
        if n < 1e-9:
            return 0.0, 0.0
    return dx / n, dy / n


def vertical_speed(z: float, z_target: float, climb: float, sink: float) -> float:
    """Climb (+) or sink (−) rate towards ``z_target`` with a braking profile."""
    err = z_target - z
    v = braking_speed(abs(err), 0.0, VERTICAL_ACCEL_M_S2)
    return min(v, climb) if err > 0 else -min(v, sink)


def orbit_direction(x: float, y: float, cx: float, cy: float, radius: float) -> tuple[float, float]:
    """Unit course vector to join and follow a clockwise circle about (cx, cy)."""
    rx, ry = x - cx, y - cy
    d = math.hypot(rx, ry)
    if d < 1e-6:
        return 1.0, 0.0
    rx, ry = rx / d, ry / d
    if d > 2.0 * radius:
        return -rx, -ry
    tx, ty = ry, -rx  # clockwise tangent
    k = max(-2.0, min(2.0, 2.0 * (d - radius) / radius))
    dx, dy = tx - k * rx, ty - k * ry
    n = math.hypot(dx, dy)
    return dx / n, dy / n
