"""How a plane's own path tracking flies a turn-aware plan, from the tuning the vehicle reports
(and, at the end, whether a copter accelerates as its plan was timed for).

ArduPlane follows each mission leg with its L1 controller (AP_L1_Control): it aims at a point
L1 = ζ·P·V/π ahead (NAVL1_PERIOD P, NAVL1_DAMPING ζ, ground speed V) and turns with curvature
4ζ²·sin η / L1, a law of geometry alone while the bank stays within its limit. So the shape of
its track along a plan's arcs (flown as chords, ``mission.path_points``) depends on x = L1/ρ, the
look-ahead over the plan's turn radius: the longer the period, the wider it flies the turns and
the longer its path. Fitted to the real ArduPlane plane-jet SITL (4.7) flying the paper scenario
at 50 m/s (ρ = 441.6 m, 30 m margin, 21.0 rad of turns, ζ = 0.75) at NAVL1_PERIOD 12, 17, 20,
22 and 27 s, x = 0.32-0.73 (benchmarks/tracking_period.py, RESULTS.md):

- the widest the track strays from the planned curve, WIDE_A·exp(WIDE_B·x)·ρ: 14-74 m against
  the 16-76 m measured;
- the flown length beyond the plan's, per radian of the plan's turns, (EXTRA polynomial in x)·ρ:
  -80 to +579 m against the -79 to +579 m measured (at short periods it flies the chords,
  shorter than the arcs).

Beyond that range of x, or at other margins (whose chords are longer or shorter), these are
extrapolations. The speed is not the tuning's: the legs' top ground speed was 51.3-51.4 m/s at
every period (AIRSPEED_CRUISE rounded up to whole m/s of equivalent airspeed). PX4's NPFG
(NPFG_PERIOD, NPFG_DAMPING), which bounds its period itself (NPFG_LB_PERIOD, NPFG_UB_PERIOD), has
not been measured: it is not modelled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mavplan.geometry import Arc

if TYPE_CHECKING:
    from mavplan.planning.result import Plan
    from mavplan.vehicle.link import Link

WIDE_A = 0.00884
WIDE_B = 4.024
"""The widest deviation from the curve, as a fraction of ρ: WIDE_A·exp(WIDE_B·x)."""
EXTRA = (-0.0209618, -0.0228096, 0.18756508)
"""Flown length beyond the plan's per radian of turn, as a fraction of ρ: a polynomial in x
(constant, x, x²)."""
FIT_X = (0.32, 0.73)
"""The range of x = L1/ρ the fit was measured over; beyond it the note says it extrapolates."""
HOLD_RTOL = 0.01
"""The legs may take this fraction longer than the plan's time before ``note`` speaks."""


@dataclass(frozen=True)
class Tracking:
    """What a plane with this tuning is expected to fly of a plan (metres, seconds)."""

    param: str
    period_s: float
    damping: float
    l1_m: float
    wide_m: float
    """The widest its track strays from the planned curve."""
    legs_s: float
    """The legs q0 → qF: the plan's time for the length it flies."""
    longest_period_s: float
    """The longest period whose widest deviation stays within the plan's margin."""


def predict(
    plan: Plan, period_s: float, damping: float, speed_m_s: float | None = None
) -> Tracking:
    """The tracking of ``plan`` (a turn-aware one, ρ > 0) by ArduPlane's L1 controller at
    NAVL1_PERIOD ``period_s`` and NAVL1_DAMPING ``damping``, from the fit above, flying at
    ``speed_m_s`` (the speed it was set to, default V_max)."""
    rho = plan.turn_radius_m
    v = plan.scenario.uav.v_max_m_s
    per_x = damping * v / math.pi / rho  # x per second of period
    x = period_s * per_x
    turn_rad = sum(abs(s.sweep) for s in plan.curve if isinstance(s, Arc))
    c0, c1, c2 = EXTRA
    margin = float(plan.stats.get("margin_m", 0.0))
    # the longest x within the margin, and with the legs within HOLD_RTOL of the plan's time
    x_wide = math.log(margin / (WIDE_A * rho)) / WIDE_B if margin > 0 else 0.0
    hold = (1.0 + HOLD_RTOL) * (speed_m_s or v) / v - 1.0  # length the legs may add, fraction
    c0_hold = c0 - hold * plan.length_m / (rho * turn_rad) if turn_rad > 0 else -math.inf
    roots = np.roots([c2, c1, c0_hold]) if math.isfinite(c0_hold) else []
    x_late = max((r.real for r in roots if abs(r.imag) < 1e-12), default=math.inf)
    return Tracking(
        param="NAVL1_PERIOD",
        period_s=period_s,
        damping=damping,
        l1_m=x * rho,
        wide_m=WIDE_A * math.exp(WIDE_B * x) * rho,
        legs_s=plan.duration_s
        * (v / (speed_m_s or v))
        * (1.0 + float(np.polyval([c2, c1, c0], x)) * rho * turn_rad / plan.length_m),
        longest_period_s=max(min(x_wide, x_late) / per_x, 0.0),
    )


PERIOD_MIN_S = 1.0
"""NAVL1_PERIOD's lowest value: a plan that needs less than it needs a wider margin instead."""


def note(plan: Plan, t: Tracking) -> str | None:
    """When the plane with tracking ``t`` will not fly ``plan`` as planned (wider than its
    margin, or legs more than HOLD_RTOL longer than its time): a sentence saying what to
    expect and what to change; None otherwise."""
    margin = float(plan.stats.get("margin_m", 0.0))
    wide, late = t.wide_m > margin, t.legs_s > plan.duration_s * (1.0 + HOLD_RTOL)
    if not (wide or late):
        return None
    uav = plan.scenario.uav
    said = (
        f"{t.param} = {t.period_s:g} s (an L1 look-ahead of {t.l1_m:.0f} m at "
        f"{uav.v_max_m_s:g} m/s, {t.l1_m / plan.turn_radius_m:.2f} of the plan's "
        f"{plan.turn_radius_m:.0f} m turn radius): ArduPlane flies this plan's turns up to "
        f"about {t.wide_m:.0f} m wide of the curve, "
    )
    if wide:
        said += (
            f"more than the {margin:g} m margin its disks were planned inside (it may miss disks), "
        )
    said += (
        f"and its legs take about {t.legs_s:.0f} s against the plan's {plan.duration_s:.0f} s "
        f"(T = {uav.flight_time_s:g} s; a model fit to ArduPlane SITL, mavplan.vehicle.tracking"
    )
    x = t.l1_m / plan.turn_radius_m
    if not FIT_X[0] <= x <= FIT_X[1]:
        said += f", extrapolated beyond the L1/ρ of {FIT_X[0]:g}-{FIT_X[1]:g} it was measured at"
    said += ")"
    fixes = []
    if t.longest_period_s >= PERIOD_MIN_S:
        fixes.append(f"set {t.param} to at most {math.floor(t.longest_period_s * 10) / 10:g} s")
    if wide:
        fixes.append(f"plan with --margin-m {math.ceil(t.wide_m):d}")
    return said + (f"; {' or '.join(fixes)}" if fixes else "")


async def _plane_note(link: Link, plan: Plan, speed_m_s: float) -> str | None:
    """Read the tracking tuning of the plane on ``link`` (ArduPlane's NAVL1_PERIOD and
    NAVL1_DAMPING; in a wind also TECS_SINK_MIN and AIRSPEED_CRUISE; nothing is changed) and
    ``note`` and ``decel_note`` what they mean for ``plan`` flown at ``speed_m_s``; None for
    other vehicles and for plans without turns (ρ = 0)."""
    if link.firmware != "ardupilot" or link.vehicle != "fixedwing" or plan.turn_radius_m <= 0:
        return None
    period = await link.param.get_param_float("NAVL1_PERIOD")
    damping = await link.param.get_param_float("NAVL1_DAMPING")
    said = [note(plan, predict(plan, period, damping, speed_m_s))]
    if not plan.scenario.wind.calm:
        from mavsdk.plugins.param import ParamError

        try:
            sink = await link.param.get_param_float("TECS_SINK_MIN")
        except ParamError:  # a vehicle without TECS's tuning has nothing to say of it
            sink = math.nan
        cruise = await link.param.get_param_float("AIRSPEED_CRUISE")
        said.append(decel_note(sink, cruise, plan))
    return "; ".join(s for s in said if s) or None


DEMAND_DECEL = 0.9
"""ArduPlane's TECS lowers its airspeed demand at about DEMAND_DECEL·g·TECS_SINK_MIN /
AIRSPEED_CRUISE (AP_TECS ``_update_speed_demand``; 0.9 m/s² measured on the real ``plane`` SITL,
SINK_MIN 2, cruise 19 m/s)."""
AIRSPEED_LAG = 0.75
"""The airspeed follows a falling demand at this fraction of its rate (``plane`` SITL: 0.7 for
0.9 m/s²; plane-jet: 1.1 for 1.5)."""
DECEL_RTOL = 0.15
"""The airframe's rate may differ from the plan's by this fraction before it is said."""


def decel_note(sink_min_m_s: float, cruise_m_s: float, plan: Plan) -> str | None:
    """When an ArduPlane with TECS_SINK_MIN ``sink_min_m_s`` and AIRSPEED_CRUISE ``cruise_m_s``
    brings its airspeed down at a rate other than the plan's ``uav.airspeed_decel_m_s2`` (the
    one its airspeed schedule in the wind was made and timed for): a sentence saying what that
    does; None when within DECEL_RTOL or not known (NaN)."""
    from mavplan.scenario import GRAVITY_M_S2

    want = plan.scenario.uav.airspeed_decel
    if not (sink_min_m_s > 0 and cruise_m_s > 0):
        return None
    have = AIRSPEED_LAG * DEMAND_DECEL * GRAVITY_M_S2 * sink_min_m_s / cruise_m_s
    if abs(have - want) <= DECEL_RTOL * want:
        return None
    effect = (
        "slower than planned: it will run over V_max over the ground after the slowdowns"
        if have < want
        else "faster than planned: it slows earlier than it needs, its legs a little slower"
    )
    return (
        f"TECS_SINK_MIN = {sink_min_m_s:g} m/s at AIRSPEED_CRUISE = {cruise_m_s:g} m/s brings "
        f"its airspeed down at about {have:.2f} m/s² but the plan's airspeeds in the wind were "
        f"timed for uav.airspeed_decel_m_s2 = {want:g} m/s²: {effect}; it is not changed: plan "
        f"with uav.airspeed_decel_m_s2: {have:.2f}"
    )


ACCEL_PARAMS = {"ardupilot": ("WPNAV_ACCEL", 0.01), "px4": ("MPC_ACC_HOR", 1.0)}
"""A multirotor's horizontal acceleration in missions, and its unit in m/s² (WPNAV_ACCEL is in
cm/s²): what a plan timed with its corners (``uav.accel_m_s2``) assumes."""
ACCEL_RTOL = 0.01
"""The vehicle's acceleration may differ from the plan's by this fraction before it is said."""


def accel_note(firmware: str, value: float, plan: Plan) -> str | None:
    """When the copter's acceleration parameter (``value``, in the parameter's own unit) is
    not the plan's ``uav.accel_m_s2``: a sentence saying what that does to the plan's time."""
    want = plan.scenario.uav.accel_m_s2
    name, unit = ACCEL_PARAMS[firmware]
    have = value * unit
    if want is None or abs(have - want) <= ACCEL_RTOL * want:
        return None
    effect = (
        "slower than planned: its flight may overrun T"
        if have < want
        else "faster than planned: the plan leaves time unused"
    )
    return (
        f"{name} = {value:g}{' cm/s²' if unit != 1.0 else ' m/s²'} ({have:g} m/s²) but the plan "
        f"was timed for uav.accel_m_s2 = {want:g} m/s² (T = {plan.scenario.uav.flight_time_s:g} s"
        f", planned {plan.duration_s:.1f} s): it corners {effect}; it is not changed: set "
        f"{name} to {want / unit:g} or plan with uav.accel_m_s2: {have:g}"
    )


async def tracking_note(link: Link, plan: Plan, speed_m_s: float) -> str | None:
    """Read the tuning that decides how the vehicle on ``link`` flies ``plan`` at ``speed_m_s``
    (nothing is changed) and say when it will not fly it as planned: a plane's tracking
    (ArduPlane's NAVL1_PERIOD, NAVL1_DAMPING: ``note``) on a plan with turns, a copter's
    acceleration (``accel_note``) on a plan timed with its corners; else None."""
    if link.vehicle == "multirotor":
        if plan.scenario.uav.accel_m_s2 is None or link.firmware not in ACCEL_PARAMS:
            return None
        value = await link.param.get_param_float(ACCEL_PARAMS[link.firmware][0])
        return accel_note(link.firmware, value, plan)
    return await _plane_note(link, plan, speed_m_s)
