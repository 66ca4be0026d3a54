"""Plans in a wind from the planners that price length (search, min-time, turn-aware greedy).

Those planners choose by path length, which a wind makes asymmetric. Until they price time
themselves, a plan in a wind is their still-air plan for the largest flight time T' whose plan,
flown in the wind (every leg timed by ``LegTimer``, a curve sampled every degree), still fits T:
T' by a secant search with a quick planner (``probe``), then the planner itself at T', stepped down
while its plan does not fit. A polyline's waypoints are then re-placed in their disks by (P4) in
the wind, which only shortens its time. ``min-time`` needs no T': its still-air order, timed (and
for a polyline re-placed) in the wind.

A turn-aware plan flies its arcs at the ground speed the wind allows in each direction (at most
V_max), so its turns need no more bank than in still air except for the along-track speed
changes: ``max_bank_deg`` in the stats is the most bank any arc then needs.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from mavplan.planning.result import Plan, finish_dubins_plan, finish_plan
from mavplan.planning.windp4 import solve_wind_p4
from mavplan.scenario import GRAVITY_M_S2, Scenario
from mavplan.wind import CALM

PROBES = 6
CLOSE_ENOUGH = 5e-3  # a T' whose plan flies within this fraction of T is taken


def flight_time_s(plan: Plan, scenario: Scenario) -> float:
    """Seconds ``plan``'s path takes in ``scenario``'s wind (a curve sampled every degree)."""
    return scenario.leg_timer().path_time(plan.timing_points)


def max_bank_deg(plan: Plan, scenario: Scenario) -> float:
    """The most bank (degrees) the curve's arcs need at the ground speeds of the wind: the
    acceleration over the ground, less its part along the air velocity, over g."""
    legs = np.diff(plan.timing_points, axis=0)
    t = scenario.leg_timer().times(legs)
    keep = t > 0
    ground, t = legs[keep] / t[keep, None], t[keep]
    if len(t) < 2:
        return 0.0
    accel = np.diff(ground, axis=0) / (0.5 * (t[1:] + t[:-1]))[:, None]
    air = ground[1:] - scenario.wind.velocity_m_s
    along = np.einsum("ij,ij->i", accel, air) / np.linalg.norm(air, axis=1)
    lateral = np.sqrt(np.maximum(np.einsum("ij,ij->i", accel, accel) - along**2, 0.0))
    return float(np.degrees(np.arctan(lateral.max() / GRAVITY_M_S2)))


def fit_to_wind(
    scenario: Scenario,
    method: str,
    run: Callable[[Scenario], Plan],
    probe: Callable[[Scenario], Plan] | None = None,
) -> Plan:
    """``run``'s still-air plan for the largest T' whose flight in ``scenario``'s wind fits its
    T (module docstring), refereed in the wind. ``probe`` (default ``run``) finds T'."""
    t0 = time.perf_counter()
    calm = replace(scenario, wind=CALM)
    probe = probe or run
    t_max = scenario.uav.flight_time_s

    made: dict[tuple[float, int], Plan] = {}

    def at(t_s: float, planner: Callable[[Scenario], Plan]) -> Plan:
        key = (t_s, id(planner))
        if key not in made:
            made[key] = planner(calm.with_overrides(flight_time_s=t_s))
        return made[key]

    # T' by the secant of the flight time in T' (a plan's time grows about in proportion),
    # kept inside the bracket of the tallest T' that fits and the lowest that does not
    fits, fails = scenario.uav.t_min_s, math.inf
    t = t_max
    for _ in range(PROBES):
        flown = flight_time_s(at(t, probe), scenario)
        if flown <= t_max:
            fits = max(fits, t)
            if flown >= t_max * (1 - CLOSE_ENOUGH) or t >= t_max:
                break
        else:
            fails = min(fails, t)
        t = t * t_max / flown
        if not fits < t < fails:
            t = 0.5 * (fits + min(fails, t_max))
    best_t = fits
    plan = at(best_t, run)
    while flight_time_s(plan, scenario) > t_max and best_t > scenario.uav.t_min_s:
        best_t = max(scenario.uav.t_min_s, best_t * 0.99 * t_max / flight_time_s(plan, scenario))
        plan = at(best_t, run)
    stats = {**plan.stats, "still_air_flight_time_s": best_t}
    return _in_wind(scenario, method, plan, time.perf_counter() - t0, stats)


def cut_to_fit(scenario: Scenario, method: str, plan: Plan) -> Plan:
    """A still-air polyline cut short to fit T in ``scenario``'s wind: its longest prefix of
    waypoints, then straight to the end, whose flight fits, re-placed by (P4) in the wind."""
    timer, p = scenario.leg_timer(), plan.waypoints_m
    index = {sid: i for i, sid in enumerate(scenario.ids)}
    labels = [None if s is None else index[s] for s in plan.waypoint_sensors]
    for m in range(len(p) - 1, 0, -1):
        cut = np.vstack((p[:m], p[-1:]))
        if timer.path_time(cut) <= scenario.uav.flight_time_s:
            break
    still = finish_plan(
        replace(scenario, wind=CALM, uav=replace(scenario.uav, flight_time_s=math.inf)),
        method,
        cut,
        [*labels[:m], None],
        plan.runtime_s,
        dict(plan.stats),
    )
    return _in_wind(scenario, method, still, plan.runtime_s, dict(plan.stats))


def best_of(plans: dict[str, Plan], runtime_s: float) -> Plan:
    """The plan of most weight, then least flight time, of ``plans`` (named by how they were
    made: its ``wind_plan`` stat), with the time all of them took."""
    name, best = max(plans.items(), key=lambda kv: (kv[1].weight, -kv[1].duration_s))
    stats = {**best.stats, "wind_plan": name, **{f"k_{n}": p.k for n, p in plans.items()}}
    return replace(best, runtime_s=runtime_s, stats=stats)


def time_in_wind(scenario: Scenario, method: str, plan: Plan) -> Plan:
    """A visit-all (min-time) still-air plan, timed in ``scenario``'s wind: T becomes that."""
    t0 = time.perf_counter()
    moved = _in_wind(scenario, method, plan, 0.0, dict(plan.stats), check=False)
    t = moved.duration_s
    sc = replace(scenario, uav=replace(scenario.uav, flight_time_s=t))
    stats = {**plan.stats, "min_flight_time_s": t}
    return _in_wind(sc, method, moved, plan.runtime_s + time.perf_counter() - t0, stats)


def _in_wind(
    scenario: Scenario, method: str, plan: Plan, runtime_s: float, stats: dict, check: bool = True
) -> Plan:
    index = {sid: i for i, sid in enumerate(scenario.ids)}
    if plan.poses is not None:
        labels = [None if s is None else index[s] for s in plan.pose_sensors]
        out = finish_dubins_plan(scenario, method, plan.poses, labels, runtime_s, stats)
        out.stats["max_bank_deg"] = round(max_bank_deg(out, scenario), 3)
        return out
    labels = [None if s is None else index[s] for s in plan.waypoint_sensors]
    p = plan.waypoints_m.copy()
    inner = [k for k, s in enumerate(labels) if s is not None]
    if inner and len(inner) == len(p) - 2:  # every vertex but the ends is in a disk
        idx = [labels[k] for k in inner]
        q, _ = solve_wind_p4(
            scenario.leg_timer(), p[0], p[-1], scenario.centers[idx], scenario.radii[idx]
        )
        trial = p.copy()
        trial[inner] = q
        if scenario.leg_timer().path_time(trial) < scenario.leg_timer().path_time(p):
            p = trial
    if not check:
        scenario = replace(scenario, uav=replace(scenario.uav, flight_time_s=math.inf))
    return finish_plan(scenario, method, p, labels, runtime_s, stats)
