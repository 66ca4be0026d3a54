"""Plans in a wind from still-air plans: the planners that price length (search, min-time,
turn-aware greedy) and the fast greedy.

Those planners choose by path length, which a wind makes asymmetric. Until they price time
themselves, a plan in a wind is their still-air plan for the largest flight time T' whose plan,
flown in the wind (every leg timed by ``LegTimer``, a curve sampled every degree), still fits T:
T' by a secant search with a quick planner (``probe``), then the planner itself at T', stepped down
while its plan does not fit. A polyline's waypoints are then re-placed in their disks by (P4) in
the wind, which only shortens its time. ``min-time`` needs no T': its still-air order, timed (and
for a polyline re-placed) in the wind.

The fast greedy's routes (a waypoint in each disk) are reshaped instead (``reshape``), which
costs a small part of a greedy run: sensors taken out while the route does not fit, the one
saving most seconds first, then put in while one fits, priced in seconds by cheapest insertion,
with (P4) in the wind re-placing the waypoints; ``best_route`` keeps the best of such routes.

A turn-aware plan flies its arcs at the ground speed the wind allows in each direction (at most
V_max), so its turns need no more bank than in still air except for the along-track speed
changes: ``max_bank_deg`` in the stats is the most bank any arc then needs.

A multirotor timed with its corners (``uav.accel_m_s2``, mavplan.cornering) is fitted the same
way (``fit_to_wind``, ``time_in_wind``): every planner's straight plan for the largest T' whose
flight from rest to rest, slowing for each corner, fits T; its waypoints stay where they are.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Collection
from dataclasses import replace

import numpy as np

from mavplan.airspeeds import TIME_RESERVE
from mavplan.geometry import BOUNDARY_TOL_M
from mavplan.planning.result import Plan, finish_dubins_plan, finish_plan, flight_time_s
from mavplan.planning.windp4 import solve_wind_p4
from mavplan.scenario import GRAVITY_M_S2, Scenario
from mavplan.wind import CALM

PROBES = 6
CLOSE_ENOUGH = 5e-3  # a T' whose plan flies within this fraction of T is taken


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
    T (module docstring; a fixed wing's airspeed schedule, T less ``airspeeds.TIME_RESERVE``),
    refereed in the wind. ``probe`` (default ``run``) finds T'."""
    t0 = time.perf_counter()
    calm = replace(scenario, wind=CALM).straight()
    probe = probe or run
    t_max = scenario.uav.flight_time_s
    if scenario.uav.turn_radius_m > 0 and not scenario.wind.calm:  # a fixed wing's schedule
        t_max *= 1.0 - TIME_RESERVE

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
    # none fitted: from the next T', stepped down below
    best_t = fits if fits > scenario.uav.t_min_s else t
    plan = at(best_t, run)
    while flight_time_s(plan, scenario) > t_max and best_t > scenario.uav.t_min_s:
        best_t = max(scenario.uav.t_min_s, best_t * 0.99 * t_max / flight_time_s(plan, scenario))
        plan = at(best_t, run)
    stats = {**plan.stats, "still_air_flight_time_s": best_t}
    return _in_wind(scenario, method, plan, time.perf_counter() - t0, stats)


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
    if not scenario.wind.calm and None not in labels[1:-1]:  # every inner vertex in a disk
        p = _replaced(scenario, p, labels[1:-1])
    if not check:
        scenario = replace(scenario, uav=replace(scenario.uav, flight_time_s=math.inf))
    return finish_plan(scenario, method, p, labels, runtime_s, stats)


def _replaced(scenario: Scenario, p: np.ndarray, seq: list[int]) -> np.ndarray:
    """Polyline ``p`` (m) with its inner vertices, one in each disk of ``seq`` in order,
    re-placed by (P4) in the wind, when that is quicker."""
    if not seq:
        return p
    timer = scenario.leg_timer()
    q, _ = solve_wind_p4(timer, p[0], p[-1], scenario.centers[seq], scenario.radii[seq])
    trial = np.vstack((p[:1], q, p[-1:]))
    return trial if timer.path_time(trial) < timer.path_time(p) else p


RING = 16
"""Points on a disk's rim at which an insertion is priced (with the point nearest the leg)."""
_RIM = np.exp(2j * np.pi * np.arange(RING) / RING)
_RIM = np.stack((_RIM.real, _RIM.imag), axis=1)


def _offsets(p: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """From each centre c (N, 2) to the nearest point of each leg of polyline ``p``: the
    offset (N, legs, 2) and its length (N, legs), metres."""
    a, leg = p[:-1], np.diff(p, axis=0)
    along = np.einsum("nli,li->nl", c[:, None] - a, leg) / np.maximum(
        np.einsum("li,li->l", leg, leg), 1e-12
    )
    off = a + np.clip(along, 0.0, 1.0)[..., None] * leg - c[:, None]
    return off, np.linalg.norm(off, axis=-1)


def _prices(
    scenario: Scenario, p: np.ndarray, cand: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each sensor of ``cand`` and each leg of polyline ``p``: whether the leg enters its
    disk, and its cheapest insertion into the leg in the wind, the seconds it adds and the point
    (m): the best of ``RING`` points on the rim and the point of the disk nearest the leg (free
    when it is on the leg). Shapes (C, legs), (C, legs), (C, legs, 2)."""
    timer, c, r = scenario.leg_timer(), scenario.centers[cand], scenario.radii[cand]
    off, dist = _offsets(p, c)
    near = c[:, None] + off * np.minimum(1.0, r[:, None] / np.maximum(dist, 1e-12))[..., None]
    ring = c[:, None] + r[:, None, None] * _RIM
    rim = np.broadcast_to(ring[:, None], (*near.shape[:2], RING, 2))
    pts = np.concatenate((rim, near[:, :, None]), axis=2)  # (C, legs, RING + 1, 2)
    a, b = p[:-1, None], p[1:, None]
    added = timer.times(pts - a) + timer.times(b - pts) - timer.times(p[1:] - p[:-1])[:, None]
    best = added.argmin(axis=2)[..., None]
    point = np.take_along_axis(pts, best[..., None], axis=2)[:, :, 0]
    return dist <= r[:, None], np.take_along_axis(added, best, axis=2)[..., 0], point


Route = tuple[np.ndarray, list[int]]
"""A polyline (M, 2) m from start to end, and the sensor of the disk each inner vertex is in."""


def cut_short(scenario: Scenario, route: Route) -> Route:
    """``route`` cut short to fit T in ``scenario``'s wind: its longest prefix of waypoints,
    then straight to the end, whose flight fits (the whole route if it fits)."""
    timer, (p, seq) = scenario.leg_timer(), route
    for m in range(len(p) - 1, 0, -1):
        cut = np.vstack((p[:m], p[-1:]))
        if timer.path_time(cut) <= scenario.uav.flight_time_s:
            break
    return cut, seq[: m - 1]


def reshape(scenario: Scenario, route: Route, taken: Collection[int] = ()) -> Route:
    """``route`` made to fit T in ``scenario``'s wind and filled: while it does not fit, the
    waypoint saving most seconds per weight is taken out; then, while one fits, the sensor
    adding least seconds per weight is put in at its cheapest insertion (``_prices``), of those
    not ``taken`` (by another route); the waypoints are re-placed by (P4) in the wind after the
    cuts and whenever nothing more fits, until that frees no room."""
    timer, t_max, weight = scenario.leg_timer(), scenario.uav.flight_time_s, scenario.weights
    p, seq = route[0].copy(), list(route[1])
    while seq and timer.path_time(p) > t_max:
        t = timer.times(np.diff(p, axis=0))
        saved = t[:-1] + t[1:] - timer.times(p[2:] - p[:-2])
        k = int(np.argmax(saved / weight[seq]))
        p, seq = np.delete(p, k + 1, axis=0), seq[:k] + seq[k + 1 :]
    p, replaced = _replaced(scenario, p, seq), True
    cand = np.setdiff1d(np.arange(scenario.n), [*seq, *taken]).astype(int)
    table = _prices(scenario, p, cand)
    while len(cand):
        entered, added, point = table
        leg = added.argmin(axis=1)
        cheapest = added[np.arange(len(cand)), leg]
        fits = ~entered.any(axis=1) & (timer.path_time(p) + cheapest <= t_max)
        if not fits.any():
            if replaced:
                break
            p, replaced = _replaced(scenario, p, seq), True
            table = _prices(scenario, p, cand)
            continue
        k = int(np.argmin(np.where(fits, cheapest / weight[cand], np.inf)))
        j = int(leg[k])
        p = np.insert(p, j + 1, point[k, j], axis=0)
        seq.insert(j, int(cand[k]))
        cand = np.delete(cand, k)
        # only leg j changed, into two: price them, keep the others' prices
        new = _prices(scenario, p[j : j + 3], cand)
        table = tuple(
            np.concatenate((rest[:, :j], fresh, rest[:, j + 1 :]), axis=1)
            for rest, fresh in zip((np.delete(t, k, axis=0) for t in table), new, strict=True)
        )
        replaced = False
    return p, seq


def best_route(
    scenario: Scenario,
    method: str,
    routes: dict[str, Route],
    runtime_s: float,
    stats: dict,
    taken: Collection[int] = (),
) -> Plan:
    """The route of most weight (the disks it enters, but those ``taken`` by another route),
    then least flight time, of ``routes`` that fit T in ``scenario``'s wind (named by how they
    were made: its ``wind_plan`` stat), refereed in the wind."""
    timer, r = scenario.leg_timer(), scenario.radii
    weight = scenario.weights
    weight[list(taken)] = 0.0
    scored = {}
    for name, (p, _) in routes.items():
        # the disks it enters, as the referee counts them (geometry.first_entries)
        entered = (_offsets(p, scenario.centers)[1] <= (r + BOUNDARY_TOL_M)[:, None]).any(axis=1)
        scored[name] = (float(weight[entered].sum()), -timer.path_time(p)), int(entered.sum())
    name = max(scored, key=lambda n: scored[n][0])
    p, seq = routes[name]
    stats = {**stats, "wind_plan": name, **{f"k_{n}": k for n, (_, k) in scored.items()}}
    return finish_plan(scenario, method, p, [None, *seq, None], runtime_s, stats)


def fit_fleet(scenario: Scenario, routes: list[Plan]) -> list[Plan]:
    """A fleet's still-air routes (in the fleet's order) fitted to ``scenario``'s wind: each in
    turn the better (``best_route``) of itself cut short and reshaped over the sensors no other
    route holds, then, while that collects more, each again over the sensors the others let go.
    Each is refereed for its vehicle's scenario in the wind."""
    t0 = time.perf_counter()
    index = {sid: i for i, sid in enumerate(scenario.ids)}
    scenarios = [scenario.vehicle_scenario(vid) for vid in scenario.fleet_ids]
    fitted: list[Route] = []
    for r in routes:
        keep = [k for k, s in enumerate(r.waypoint_sensors[1:-1], 1) if s is not None]
        fitted.append((r.waypoints_m[[0, *keep, -1]], [index[r.waypoint_sensors[k]] for k in keep]))
    names = ["still-air"] * len(routes)
    collected = -1.0
    while True:
        for i, sc in enumerate(scenarios):
            taken = {u for j, (_, seq) in enumerate(fitted) if j != i for u in seq}
            options = {"cut": cut_short(sc, fitted[i]), "reshaped": reshape(sc, fitted[i], taken)}
            name = best_route(sc, "", options, 0.0, {}, taken).stats["wind_plan"]
            if not np.array_equal(options[name][0], fitted[i][0]):
                names[i], fitted[i] = name, options[name]
        total = float(sum(scenario.weights[seq].sum() for _, seq in fitted))
        if total <= collected:
            break
        collected = total
    runtime = time.perf_counter() - t0
    return [
        finish_plan(
            sc,
            r.method,
            p,
            [None, *seq, None],
            r.runtime_s + runtime / len(routes),
            {**r.stats, "wind_plan": name},
        )
        for sc, r, (p, seq), name in zip(scenarios, routes, fitted, names, strict=True)
    ]
