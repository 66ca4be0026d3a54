"""The flight against the wind it meets: the autopilot's wind estimate, once it holds steady,
re-times the rest of the plan, and a warning says when that breaks T or V_max.

Pure logic over position samples (no link): ``fly`` feeds it live, a test can feed it a log.

The autopilot's first estimates are not the wind: ArduPilot reports none (zero) on the ground
and its EKF needs seconds of flight to converge (real ArduCopter SITL with drag fusion in 8 m/s
from 45°: the first estimate 1.2 s after lift-off, within 1 m/s of the wind at its height from
6 s on, within 0.3 m/s from 8 s; ArduPlane's closes in over half a minute); PX4's starts from
velocity minus airspeed. An estimate counts once the vehicle has departed and every estimate
of the last STABLE_WINDOW_S seconds lies within STABLE_SPREAD_M_S of their mean, which is then
the wind used.

The rest of the plan is the plan's polyline from the vehicle's position (projected on it, never
backwards) to its end. T runs from departure, or for a plan with poses (a fixed wing, which takes
off behind q0, into the wind when it blows from behind, and arrives on q0's pose) from its pass
of q0, as in ``report.analyse``: before it the whole plan is ahead and nothing of T is spent.
A multirotor caps its ground speed at V_max and flies up to its top airspeed
(``uav.max_airspeed_m_s``): the scenario's ``LegTimer`` in the estimated wind. A fixed wing
holds the airspeed its mission sets for each leg, whatever the wind does to its ground speed:
each leg is timed by ``LegTimer(inf, that airspeed, wind)``, and its fastest remaining leg over
the ground is checked against V_max.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from mavplan import geometry
from mavplan.report import PASS_RADIUS_M, describe_wind
from mavplan.wind import LegTimer, Wind

if TYPE_CHECKING:
    from mavplan.planning.result import Plan

STABLE_WINDOW_S = 10.0
"""Vehicle seconds of estimates that must agree before the estimate is used."""
STABLE_SPREAD_M_S = 1.0
"""How far (m/s, as vectors) each estimate of that window may lie from their mean."""
CHECK_INTERVAL_S = 1.0
"""Vehicle seconds between two checks."""
REWARN_WIND_M_S = 1.5
"""A warning is said again when the estimate moves this far (m/s, as vectors) from the one the
last line said."""
BUDGET_RTOL = 0.02
"""A predicted flight time less than this fraction over T is no warning: the prediction is only
as good as the airframe's airspeed limit and the estimate."""
SPEED_RTOL = 0.05
"""A fixed wing's ground speed this fraction above V_max breaks the cap (report's tolerance)."""
LOOKAHEAD_M = 200.0
"""How far along the plan past its last known progress the vehicle's position is looked for."""
NO_ESTIMATE_S = 30.0
"""Seconds after departure without any estimate before the flight says it cannot check."""


class _Progress:
    """The vehicle's progress along a polyline: the segment it is on, found by projection
    within LOOKAHEAD_M ahead of where it was last (a path may cross itself)."""

    def __init__(self, points: np.ndarray) -> None:
        self.p = np.asarray(points, float)
        self.s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(self.p, axis=0).T))])
        self.segment, self.done_m = 0, 0.0
        self.off_m = math.inf
        """How far the vehicle was from the polyline when last found on it (m)."""

    def update(self, xy: np.ndarray) -> int:
        """Feed a position (ENU m); returns the index of the segment the vehicle is on."""
        d, u = geometry.point_segment_distances(self.p, xy)
        along = self.s[:-1] + u * np.diff(self.s)
        ahead = np.arange(len(d)) >= self.segment
        ahead &= (along >= self.done_m) & (self.s[:-1] <= self.done_m + LOOKAHEAD_M)
        if ahead.any():
            j = int(np.flatnonzero(ahead)[np.argmin(d[ahead])])
            self.segment, self.done_m, self.off_m = j, float(along[j]), float(d[j])
        return self.segment

    @property
    def finished(self) -> bool:
        """Whether the vehicle has reached the polyline's end (projected on its last point)."""
        return self.done_m >= self.s[-1]

    def rest(self, xy: np.ndarray) -> np.ndarray:
        """The polyline from ``xy`` on: ``xy`` and the vertices after its segment."""
        return np.vstack([xy, self.p[self.segment + 1 :]])


@dataclass(frozen=True)
class Forecast:
    """What the estimated wind makes of the rest of the flight."""

    wind: Wind
    total_s: float
    """Predicted flight time from departure to the end, s (inf when it cannot fly against it)."""
    top_ground_speed_m_s: float | None
    """A fixed wing's fastest remaining leg over the ground (m/s); None for a multirotor."""
    over_t: bool
    over_v_max: bool
    cannot: bool

    @property
    def breaches(self) -> set[str]:
        """Which promises it breaks: "T", "V_max", "headway"."""
        flags = (("T", self.over_t), ("V_max", self.over_v_max), ("headway", self.cannot))
        return {name for name, broken in flags if broken}

    @property
    def broken(self) -> bool:
        return bool(self.breaches)


class WindWatch:
    """Feed it every position sample (``update``); it returns the line to say, if any.

    ``airspeeds_m_s`` are the true airspeeds a fixed wing flies each segment of the plan's
    ``waypoints_m`` at (its legs are then timed at them); None for a multirotor (timed with the
    plan's V_max and the airframe's top airspeed).
    """

    def __init__(self, plan: Plan, airspeeds_m_s: np.ndarray | None = None) -> None:
        sc = plan.scenario
        self.scenario, self.planned = sc, sc.wind
        self.v_max_m_s, self.budget_s = sc.uav.v_max_m_s, sc.uav.flight_time_s
        self.airspeeds_m_s = None if airspeeds_m_s is None else np.asarray(airspeeds_m_s, float)
        self.progress = _Progress(plan.waypoints_m)
        self.behind_q0 = plan.poses is not None
        self.t_q0: float | None = None
        self.window: deque[tuple[float, np.ndarray]] = deque()
        self.last_check_s = -math.inf
        self.said: Forecast | None = None
        self.estimates = 0
        self.noted_none = False

    def stable(self) -> Wind | None:
        """The mean of the last STABLE_WINDOW_S of estimates when they agree, else None."""
        if not self.window or self.window[-1][0] - self.window[0][0] < STABLE_WINDOW_S:
            return None
        v = np.array([w for _, w in self.window])
        mean = v.mean(axis=0)
        if np.hypot(*(v - mean).T).max() > STABLE_SPREAD_M_S:
            return None
        return Wind.from_velocity(float(mean[0]), float(mean[1]))

    def top_airspeed_m_s(self) -> float:
        """The airspeed (m/s) the slowest leg ahead is flown at most: the one to fly against."""
        if self.airspeeds_m_s is None:
            return self.scenario.uav.airspeed_max_m_s
        return float(self.airspeeds_m_s[self.progress.segment :].min())

    def forecast(self, wind: Wind, xy: np.ndarray, since_departure_s: float | None) -> Forecast:
        """The rest of the plan from ``xy`` (ENU m) in ``wind``, ``since_departure_s`` of T flown
        (None: on the way to q0, the whole plan ahead)."""
        if wind.speed_m_s >= self.top_airspeed_m_s():
            return Forecast(wind, math.inf, None, True, False, True)
        ahead = self.progress.p if since_departure_s is None else self.progress.rest(xy)
        legs = np.diff(ahead, axis=0)
        first = 0 if since_departure_s is None else self.progress.segment
        since_departure_s = since_departure_s or 0.0
        if self.airspeeds_m_s is None:
            times = replace(self.scenario, wind=wind).leg_timer().times(legs)
        else:
            airspeeds = self.airspeeds_m_s[first:]
            times = np.array(
                [LegTimer(math.inf, a, wind).times(v) for v, a in zip(legs, airspeeds, strict=True)]
            )
        length = np.hypot(*legs.T)
        total = since_departure_s + float(times.sum())
        moving = length > 0
        ground = None
        if self.airspeeds_m_s is not None and moving.any():
            ground = float((length[moving] / times[moving]).max())
        over_t = total > self.budget_s * (1 + BUDGET_RTOL)
        over_v = ground is not None and ground > self.v_max_m_s * (1 + SPEED_RTOL)
        return Forecast(wind, total, ground, over_t, over_v, False)

    def _flown_s(self, t_s: float, xy: np.ndarray, since_departure_s: float) -> float | None:
        """Seconds of T flown: since departure, or with poses since the pass of q0 (within
        PASS_RADIUS_M, or found past it on the plan, as close to it); None before that pass."""
        if not self.behind_q0:
            return since_departure_s
        pr = self.progress
        near = np.hypot(*(xy - pr.p[0])) <= PASS_RADIUS_M
        passed = near or (pr.done_m > PASS_RADIUS_M and pr.off_m <= PASS_RADIUS_M)
        if self.t_q0 is None and passed:
            self.t_q0 = t_s
        return None if self.t_q0 is None else t_s - self.t_q0

    def update(
        self,
        t_s: float,
        xy: np.ndarray,
        since_departure_s: float,
        estimate: Wind | None,
    ) -> str | None:
        """One position sample after departure: vehicle time (s), ENU position (m), seconds
        since departure and the autopilot's latest wind estimate (None: none)."""
        xy = np.asarray(xy, float)
        self.progress.update(xy)
        flown_s = self._flown_s(t_s, xy, since_departure_s)
        if estimate is not None:
            self.estimates += 1
            self.window.append((t_s, estimate.velocity_m_s))
            while len(self.window) > 1 and t_s - self.window[1][0] >= STABLE_WINDOW_S:
                self.window.popleft()  # keep the newest that span STABLE_WINDOW_S
        elif since_departure_s > NO_ESTIMATE_S and not self.estimates and not self.noted_none:
            self.noted_none = True
            return (
                f"note: no wind estimate from the autopilot {NO_ESTIMATE_S:g} s into the flight: "
                "the flight is not checked against the wind (ArduCopter estimates it only with "
                "drag fusion, EK3_DRAG_BCOEF_X/Y and EK3_DRAG_MCOEF; a PX4 multicopter with "
                "EKF2_DRAG_CTRL)"
            )
        if self.progress.finished or t_s - self.last_check_s < CHECK_INTERVAL_S:
            return None  # past the plan's end (landing, loitering) there is nothing to time
        self.last_check_s = t_s
        wind = self.stable()
        if wind is None:
            return None
        f = self.forecast(wind, xy, flown_s)
        if not self._material(f):
            return None
        self.said = f
        return self.describe(f)

    def _material(self, f: Forecast) -> bool:
        """Whether ``f`` is worth a line: a broken plan first seen; after a line, a breach the
        last line did not say, a plan that fits again (within T and V_max themselves: no line
        flickers about their tolerances), or a wind REWARN_WIND_M_S from the last line's. The
        prediction alone drifts as the flight goes, where the airframe is faster or slower
        through the air than its limits say: that is no news about the wind."""
        last = self.said
        if last is None:
            return f.broken
        if not f.broken:
            g = f.top_ground_speed_m_s
            within = f.total_s <= self.budget_s and (g is None or g <= self.v_max_m_s)
            return last.broken and within
        if f.breaches - last.breaches:
            return True
        return float(np.linalg.norm(f.wind.velocity_m_s - last.wind.velocity_m_s)) > (
            REWARN_WIND_M_S
        )

    def describe(self, f: Forecast) -> str:
        """The line for ``f`` (see ``update``)."""
        head = f"wind estimate {describe_wind(f.wind)} (plan: {describe_wind(self.planned)})"
        if f.cannot:
            return (
                f"warning: {head} is not slower than the {self.top_airspeed_m_s():g} m/s the "
                "airframe flies through the air: it cannot fly the plan's legs against it"
            )
        clauses = []
        t, budget = f.total_s, self.budget_s
        if f.over_t:
            clauses.append(
                f"the flight takes {t:.0f} s against T = {budget:g} s "
                f"(+{t - budget:.0f} s, +{t / budget - 1:.0%})"
            )
        if f.over_v_max:
            g, v = f.top_ground_speed_m_s, self.v_max_m_s
            clauses.append(
                f"at its airspeed the legs ahead are flown at up to {g:.1f} m/s over the "
                f"ground, V_max = {v:g} m/s (+{g / v - 1:.0%})"
            )
        if not clauses:
            return f"{head}: the plan fits again, the flight takes {t:.0f} s of T = {budget:g} s"
        return f"warning: {head}: " + "; ".join(clauses)
