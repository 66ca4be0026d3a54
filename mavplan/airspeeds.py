"""A fixed wing's airspeed schedule in a wind, and the time it takes to fly it.

A plan times each leg at the airspeed that keeps its ground speed within V_max in the wind
(``LegTimer.airspeeds``). An autopilot changes its airspeed only at a limited rate: ArduPlane's
TECS lowers its airspeed demand at about 0.9·g·TECS_SINK_MIN / AIRSPEED_CRUISE (AP_TECS
``_update_speed_demand``) and the airspeed follows at 0.6-0.7 m/s² on the real ``plane`` SITL
(TECS_SINK_MIN 2), 1.1 on plane-jet (10), 0.7 m/s over the demand (2.1 at the 90th percentile),
and overshoots by about 0.9 m/s for 8 s after a speed-up. Told a slower airspeed where the
slower leg starts it ran up to 1.19 V_max over the ground. So the mission's airspeed items
follow a schedule made for the airframe's rate ``uav.airspeed_decel_m_s2`` (a):

- each leg is asked the airspeed that flies its planned ground speed, at most V_max −
  TRACKING_M_S over the ground: room for what TECS flies over its demand;
- a step up is deferred UP_DEFER_S of flight past where the faster leg starts: the plane is
  still turning onto it there, heading as the leg before (a chord across the wind planned
  faster, flown still downwind, made its top);
- a step down is set early enough to be flown SETTLE_S before the slower leg: from the point
  where the plane, coming down at a, first has to (the most a leg may be flown at, backwards
  from each slower leg, grows by a per second of flight), over as many legs as that takes.

The flight of that schedule (``flight_s``) holds the airspeed each point is told and changes it
at a down and SPEED_UP_FACTOR·a up, on a grid of GRID_S of flight: the plan's prediction and its
fit to T (the largest T' whose plan flown so fits, windfit.fit_to_wind) count the early
slowdowns and the late speed-ups. The mission sets the schedule's airspeed on each of its legs
(``schedule``), with a point put in where the airspeed changes and room allows.
"""

from __future__ import annotations

import math
from collections import deque
from typing import TYPE_CHECKING

import numpy as np

from mavplan.errors import InputError

if TYPE_CHECKING:
    from mavplan.planning.result import Plan
    from mavplan.scenario import Scenario

AIRSPEED_STEP_M_S = 0.5
"""A fixed wing in wind gets a new airspeed item only where a leg's airspeed differs from the one
last set by more than this (m/s): a leg flown that much off its airspeed is that much off its
ground speed at most (2.5 % at 20 m/s, 1 % at 50), inside the plan's 5 % on time and speed and
inside what TECS holds anyway, while the chords of an arc, whose airspeed drifts with every few
degrees of heading, would otherwise each get an item."""
TRACKING_M_S = 0.9
"""Ground speed (m/s) the schedule keeps below V_max: ArduPlane's airspeed runs 0.7 m/s over its
demand (median) and 0.9 over it after a speed-up."""
UP_DEFER_S = 3.0
"""Seconds of flight past the start of a faster leg before its airspeed is asked for."""
SETTLE_S = 1.5
"""Seconds of flight before a slower leg by which the airspeed is to be down to it."""
SPEED_UP_FACTOR = 1.5
"""A speed-up is flown this many times faster than ``uav.airspeed_decel_m_s2``: TECS raises its
demand at a rate its climb limit sets (TECS_CLMB_MAX), and the real ``plane`` SITL's airspeed
rose at 0.8-1.2 m/s² (median) where it fell at 0.7-0.9."""
TIME_RESERVE = 0.02
"""A fixed wing's plan in a wind is fitted to T less this fraction (windfit.fit_to_wind): the
real ArduPlane SITL flew the legs of such plans 0.2-3.5 % over the schedule's time, its L1
tracking (NAVL1_PERIOD, which only ``fly`` reads: vehicle/tracking.py) flying wider than the
planned curve."""
SWEEP_STEPS = 9
"""Headings a turn's sweep is sampled at, its ends included."""
GRID_S = 0.1
"""Step (s of flight at V_max) of the grid the schedule is made and flown on."""


def leg_airspeeds_m_s(plan: Plan, pts: np.ndarray) -> np.ndarray:
    """True airspeed (m/s) each leg of the polyline ``pts`` (M, 2) is flown at to keep the plan's
    ground speed in its wind (``LegTimer.airspeeds``, as ``Plan.leg_airspeeds_m_s``, at most the
    airframe's max airspeed by the timer's making); InputError naming the first leg below its
    ``min_airspeed_m_s``, which a scenario's validation keeps any leg at V_max above."""
    u = plan.scenario.uav
    air = plan.scenario.leg_timer().airspeeds(np.diff(pts, axis=0))
    lo, hi = u.min_airspeed_m_s, u.airspeed_max_m_s
    bad = np.flatnonzero(air < lo * (1 - 1e-9))
    if len(bad):
        k = int(bad[0])
        raise InputError(
            f"leg {k + 1} of the mission needs {air[k]:.2f} m/s of airspeed in the wind "
            f"{plan.scenario.wind.describe()}, outside the airframe's window "
            f"[{lo:g}, {hi:g}] m/s (uav.min_airspeed_m_s, uav.max_airspeed_m_s)"
        )
    return air


def aimed_airspeeds_m_s(sc: Scenario, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each leg of the polyline ``pts`` (M, 2) m: the airspeed (m/s) that flies its planned
    ground speed (``LegTimer``), at most V_max − TRACKING_M_S over the ground, inside the
    airframe's window; and the leg's unit direction (M − 1, 2; zero for a leg of no length)."""
    legs = np.diff(np.asarray(pts, float).reshape(-1, 2), axis=0)
    u, w = sc.uav, sc.wind.velocity_m_s
    length = np.linalg.norm(legs, axis=1)
    t = sc.leg_timer().times(legs)
    ground = np.where(t > 0, length / np.where(t > 0, t, 1.0), u.v_max_m_s)
    aim = np.minimum(ground, u.v_max_m_s - TRACKING_M_S)
    unit = legs / np.where(length > 0, length, 1.0)[:, None]
    air = np.linalg.norm(aim[:, None] * unit - w, axis=1)
    return np.clip(air, u.min_airspeed_m_s, u.airspeed_max_m_s), unit


def _grid(pts: np.ndarray, step_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The legs of ``pts`` cut into pieces of at most ``step_m``: each piece's leg and length."""
    length = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    n = np.maximum(1, np.ceil(length / step_m)).astype(int)
    leg = np.repeat(np.arange(len(length)), n)
    return leg, (length / n)[leg]


def _window_min(values: list[float], start: list[float], end: list[float], span: float) -> list:
    """For each piece i (times ``start``/``end``, increasing): the least value of the pieces
    that end after start[i] − ``span`` and start no later than start[i]."""
    out, window = [], deque()
    for i, v in enumerate(values):
        while window and values[window[-1]] >= v:
            window.pop()
        window.append(i)
        while end[window[0]] <= start[i] - span:
            window.popleft()
        out.append(values[window[0]])
    return out


def _commands(air: list[float], dt: list[float], rate: float) -> list[float]:
    """The airspeed each piece is told (module docstring), from the airspeed ``air`` aimed at
    on each piece, flown for ``dt`` seconds each as planned, the airframe's rate ``rate``."""
    end = np.cumsum(dt).tolist()
    start = [0.0, *end[:-1]]
    late = _window_min(air, start, end, UP_DEFER_S)
    # the least of the next SETTLE_S: the same window run backwards in time
    back = [-t for t in reversed(end)]
    settled = _window_min(late[::-1], back, [-t for t in reversed(start)], SETTLE_S)[::-1]
    told = settled[:]
    most = settled[-1]
    for i in range(len(air) - 2, -1, -1):
        reach = most + rate * dt[i]
        if reach < settled[i]:  # coming down at the rate to the slower airspeed after it
            most, told[i] = reach, told[i + 1]
        else:
            most = settled[i]
    return told


def _told(sc: Scenario, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[float]]:
    """The schedule on the grid of ``pts``: each piece's leg and length (m) and the airspeed
    it is told (m/s). A leg's first piece aims at the least airspeed of the headings the plane
    turns through onto it, from the leg before's (SWEEP_STEPS of them)."""
    air, unit = aimed_airspeeds_m_s(sc, pts)
    leg, piece = _grid(pts, sc.uav.v_max_m_s * GRID_S)
    dt = piece / _ground(unit, sc.wind.velocity_m_s, air)[leg]
    aim = air[leg]
    if len(unit) > 1:
        a, b = unit[:-1], unit[1:]
        turn = np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], np.einsum("ij,ij->i", a, b))
        frac = np.linspace(0.0, 1.0, SWEEP_STEPS)
        start = np.arctan2(a[:, 1], a[:, 0])
        ang = start[:, None] + turn[:, None] * frac  # (legs - 1, steps)
        swept = np.stack((np.cos(ang), np.sin(ang)), axis=-1).reshape(-1, 2)
        ends = np.stack((np.zeros_like(swept), swept))  # unit legs along each heading swept
        least = aimed_airspeeds_m_s(sc, ends.transpose(1, 0, 2).reshape(-1, 2))[0][::2]
        first = np.searchsorted(leg, np.arange(1, len(unit)))
        aim[first] = np.minimum(aim[first], least.reshape(-1, SWEEP_STEPS).min(axis=1))
    return leg, piece, _commands(aim.tolist(), dt.tolist(), sc.uav.airspeed_decel)


def _ground(unit: np.ndarray, w: np.ndarray, air: np.ndarray) -> np.ndarray:
    """Ground speed (m/s) of legs of direction ``unit`` at airspeed ``air`` in the wind ``w``."""
    along = unit @ w
    return along + np.sqrt(np.maximum(air**2 - np.maximum(float(w @ w) - along**2, 0.0), 0.0))


def scheduled(
    sc: Scenario, pts: np.ndarray, min_leg_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The polyline ``pts`` (M, 2) m with a point put in where the schedule's airspeed changes
    along a leg and leaves ``min_leg_m`` on both sides of it; for each of its vertices the
    vertex of ``pts`` it is (-1 for one put in); and the true airspeed (m/s) to set on each of
    its legs: the least the schedule tells along it (a step down that found no room is set on
    the leg before, a step up on the next)."""
    leg, piece, told = _told(sc, pts)
    out_pts, out_from, out_air = [pts[0]], [0], []
    first = np.searchsorted(leg, np.arange(len(pts)))  # each leg's first piece
    for k in range(len(pts) - 1):
        a, b = int(first[k]), int(first[k + 1])
        length = float(piece[a] * (b - a))
        cuts, last = [a], 0.0
        for j in range(a + 1, b):
            at = float(piece[a] * (j - a))
            if told[j] != told[j - 1] and at - last >= min_leg_m and length - at >= min_leg_m:
                cuts.append(j)
                last = at
        for c, d in zip(cuts, [*cuts[1:], b], strict=True):
            if c > a:
                out_pts.append(pts[k] + (pts[k + 1] - pts[k]) * ((c - a) / (b - a)))
                out_from.append(-1)
            out_air.append(min(told[c:d]))
        out_pts.append(pts[k + 1])
        out_from.append(k + 1)
    return np.array(out_pts), np.array(out_from), np.array(out_air)


def vertex_times_s(
    sc: Scenario, pts: np.ndarray, min_leg_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """The mission's polyline of ``pts`` (M, 2) m as ``scheduled`` puts it (its airspeed items
    ``min_leg_m`` apart), and the seconds a fixed wing flying it in the scenario's wind takes to
    each of its vertices: its airspeed starts at the first item and moves to the one set on
    each leg at ``uav.airspeed_decel_m_s2`` down, SPEED_UP_FACTOR times that up."""
    pts = np.asarray(pts, float).reshape(-1, 2)
    if len(pts) < 2:
        return pts, np.zeros(len(pts))
    out, _, air = scheduled(sc, pts, min_leg_m)
    leg, piece = _grid(out, sc.uav.v_max_m_s * GRID_S)
    unit = aimed_airspeeds_m_s(sc, out)[1]
    w = sc.wind.velocity_m_s
    along = unit @ w
    cross2 = np.maximum(float(w @ w) - along**2, 0.0)
    rate, f, total = sc.uav.airspeed_decel, float(air[0]), 0.0
    at = np.zeros(len(out))
    for k, c, a, x2, s in zip(
        leg.tolist(),
        air[leg].tolist(),
        along[leg].tolist(),
        cross2[leg].tolist(),
        piece.tolist(),
        strict=True,
    ):
        dt = s / (a + math.sqrt(max(f * f - x2, 0.0)))
        total += dt
        at[k + 1] = total
        f = max(c, f - rate * dt) if f > c else min(c, f + SPEED_UP_FACTOR * rate * dt)
    return out, at


def flight_s(sc: Scenario, pts: np.ndarray, min_leg_m: float) -> float:
    """Seconds a fixed wing takes to fly the mission of the polyline ``pts`` (M, 2) m in the
    scenario's wind (``vertex_times_s`` to its last vertex)."""
    return float(vertex_times_s(sc, pts, min_leg_m)[1][-1])


def schedule(
    plan: Plan, pts: np.ndarray, labels: tuple[str | None, ...], min_leg_m: float
) -> tuple[np.ndarray, tuple[str | None, ...], np.ndarray]:
    """``scheduled`` for the mission of ``plan``: the polyline ``pts`` (``labels`` per vertex)
    with the points put in (unlabelled), and the true airspeed (m/s) to set on each leg;
    InputError when a leg's planned airspeed is below the airframe's window."""
    leg_airspeeds_m_s(plan, pts)
    out, src, air = scheduled(plan.scenario, pts, min_leg_m)
    return out, tuple(None if k < 0 else labels[k] for k in src), air
