"""A fixed wing's airspeed schedule in a wind: the airspeed its mission sets for each leg so that
its ground speed is the plan's, slowing down early enough for the autopilot to get there.

A plan times each leg at the airspeed that keeps its ground speed within V_max in the wind
(``LegTimer.airspeeds``). An autopilot reaches a lower airspeed only over seconds: real
ArduPlane plane-jet SITL in 15 m/s of wind, told 5 m/s less on each chord of an arc turning
downwind, ran 3-4 s behind and touched 1.06-1.08 V_max over the ground on every one of eight
wind directions. So a slower leg's airspeed is set SLOW_LEAD_S before it starts: on the leg
before, from a point put in that far ahead of its end when the leg is longer, else on the whole
of it. A faster leg's airspeed is set where it starts, as before: speeding up late only costs
time, which the plan's prediction then underestimates by at most a few seconds a slowdown.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from mavplan.errors import InputError

if TYPE_CHECKING:
    from mavplan.planning.result import Plan

AIRSPEED_STEP_M_S = 0.5
"""A fixed wing in wind gets a new airspeed item only where a leg's airspeed differs from the one
last set by more than this (m/s): a leg flown that much off its airspeed is that much off its
ground speed at most (2.5 % at 20 m/s, 1 % at 50), inside the plan's 5 % on time and speed and
inside what TECS holds anyway, while the chords of an arc, whose airspeed drifts with every few
degrees of heading, would otherwise each get an item."""
SLOW_LEAD_S = 4.0
"""Seconds of flight before a slower leg at which its airspeed is set (module docstring)."""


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


def schedule(
    plan: Plan, pts: np.ndarray, labels: tuple[str | None, ...], min_leg_m: float
) -> tuple[np.ndarray, tuple[str | None, ...], np.ndarray]:
    """The polyline ``pts`` (M, 2; ``labels`` per vertex) with a point put in SLOW_LEAD_S ahead
    of each slowdown on a leg long enough to keep ``min_leg_m`` on both sides of it, and the
    true airspeed (m/s) to set on each leg of that polyline."""
    air = leg_airspeeds_m_s(plan, pts)
    times = plan.scenario.leg_timer().times(np.diff(pts, axis=0))
    lengths = np.hypot(*np.diff(pts, axis=0).T)
    out_pts, out_labels, out_air = [pts[0]], [labels[0]], []
    for k in range(len(air)):
        nxt = air[k + 1] if k + 1 < len(air) else air[k]
        if nxt >= air[k] - AIRSPEED_STEP_M_S:
            out_air.append(air[k])
        else:
            lead_m = SLOW_LEAD_S * lengths[k] / times[k]
            if lengths[k] - lead_m >= min_leg_m and lead_m >= min_leg_m:
                out_pts.append(pts[k + 1] + (pts[k] - pts[k + 1]) * (lead_m / lengths[k]))
                out_labels.append(None)
                out_air.append(air[k])
            out_air.append(nxt)
        out_pts.append(pts[k + 1])
        out_labels.append(labels[k + 1])
    return np.array(out_pts), tuple(out_labels), np.array(out_air)
