"""FleetPlan: the plan of a fleet (``Scenario.fleet``), one route per vehicle or sortie.

Each route is a Plan of its own, refereed alone by ``finish_plan`` for its vehicle's scenario
(``Scenario.vehicle_scenario``); the fleet's referee adds the rule that no sensor is claimed
(``waypoint_sensors``) by two routes. K, weight and MSE count the distinct sensors visited by
any route. Vehicles that fly at the same time (``fleet:``, not sorties) fly in altitude layers
(``layered``), and the plan reports the smallest horizontal distance between any two of them at
equal times (``min_separation``), each flying its route at V_max from departure.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from mavplan.errors import InputError, PlannerBugError
from mavplan.planning.result import (
    Collected,
    Plan,
    is_fleet_document,
    plan_from_dict,
    read_plan_json,
)
from mavplan.scenario import Scenario, from_dict

LAYER_M = 10.0
"""Default altitude step between vehicles flying at once (m): ArduCopter and PX4 hold their
altitude within a metre or two, so 10 m keeps a clear gap with GPS altitude error."""
SEPARATION_WARN_M = 20.0
"""A planned horizontal separation below this (m) is reported as a warning."""


@dataclass(frozen=True)
class FleetPlan(Collected):
    """A refereed plan for a fleet scenario: ``routes[i]`` is vehicle ``ids[i]``'s Plan (for
    ``scenario.vehicle_scenario(ids[i])``), in the fleet's order. K, weight and MSE count the
    distinct sensors any route visits."""

    scenario: Scenario
    method: str
    routes: tuple[Plan, ...]
    ids: tuple[str, ...]
    runtime_s: float
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def visited(self) -> tuple[str, ...]:
        """Distinct sensors entered by any route, route by route in order of first entry."""
        return tuple(dict.fromkeys(s for r in self.routes for s in r.visited))

    def to_dict(self) -> dict[str, Any]:
        """The plan.json document: fleet totals and ``routes``, each a single plan.json's keys
        but its ``scenario_spec`` (the fleet's, for vehicle ``id``), with the vehicle's ``id``."""
        sc = self.scenario
        return {
            "scenario": sc.name,
            "method": self.method,
            "k": self.k,
            "n": sc.n,
            "weight": round(self.weight, 9),
            "visited": list(self.visited),
            "mse": None if math.isinf(self.mse) else self.mse,
            "runtime_s": round(self.runtime_s, 4),
            "stats": self.stats,
            "routes": [  # each route's scenario is the fleet's vehicle_scenario(id)
                {"id": vid, **_without_spec(route.to_dict())}
                for vid, route in zip(self.ids, self.routes, strict=True)
            ],
            "scenario_spec": sc.to_dict(),
        }

    def save(self, path: str | Path) -> Path:
        from mavplan.ioutil import write_json_atomic

        return write_json_atomic(path, self.to_dict())


def _without_spec(doc: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in doc.items() if k != "scenario_spec"}


def finish_fleet(
    scenario: Scenario,
    method: str,
    routes: list[Plan],
    runtime_s: float,
    stats: dict[str, Any] | None = None,
) -> FleetPlan:
    """Referee a fleet's routes (each already a refereed Plan, in the fleet's order) and wrap
    them in a FleetPlan: each is for its vehicle's scenario, and no sensor is claimed twice.
    Adds the planned separation of the vehicles flying at once to the stats."""
    ids = tuple(scenario.fleet_ids)
    if len(routes) != len(ids):
        raise PlannerBugError(f"{len(routes)} routes for a fleet of {len(ids)}")
    owner: dict[str, str] = {}
    for vid, route in zip(ids, routes, strict=True):
        if route.scenario != scenario.vehicle_scenario(vid):
            raise PlannerBugError(f"route {vid!r} is not planned for vehicle {vid!r}")
        for sid in dict.fromkeys(s for s in route.waypoint_sensors if s is not None):
            if sid in owner:
                raise PlannerBugError(
                    f"sensor {sid!r} is claimed by routes {owner[sid]!r} and {vid!r}"
                )
            owner[sid] = vid
    stats = dict(stats or {})
    if not scenario.sorties and len(routes) > 1:
        gap, pair, t = min_separation(routes, list(ids))
        stats["min_separation_m"] = round(gap, 3)
        stats["min_separation_between"] = list(pair)
        stats["min_separation_at_s"] = round(t, 3)
    return FleetPlan(scenario, method, tuple(routes), ids, float(runtime_s), stats)


def best_fleet(fleets: dict[str, FleetPlan]) -> str:
    """The name of the fleet plan that collects the most weight, then flies the least time in
    all (the sum of its routes' durations, s); the first of equals."""

    def value(name: str) -> tuple[float, float]:
        f = fleets[name]
        return f.weight, -sum(p.duration_s for p in f.routes)

    return max(fleets, key=value)


def layered(scenario: Scenario, layer_m: float = LAYER_M) -> Scenario:
    """The fleet with vehicles that fly at once in altitude layers ``layer_m`` metres apart:
    the i-th vehicle (from 0) at the first one's altitude + i·layer_m, unless its own altitude
    differs from the first one's (then it keeps its own). Sorties, one after another, and a
    single vehicle are returned as they are."""
    if not (isinstance(layer_m, int | float) and math.isfinite(layer_m) and layer_m >= 0):
        raise InputError(f"layer_m must be a number of metres >= 0, got {layer_m!r}")
    if not scenario.fleet or scenario.sorties or layer_m == 0:
        return scenario
    base = scenario.fleet[0].uav.altitude_m
    fleet = tuple(
        replace(v, uav=replace(v.uav, altitude_m=base + i * layer_m))
        if v.uav.altitude_m == base
        else v
        for i, v in enumerate(scenario.fleet)
    )
    sc = replace(scenario, uav=fleet[0].uav, fleet=fleet)
    sc.validate()
    return sc


def timed_positions(route: Plan, times_s: np.ndarray) -> np.ndarray:
    """Where ``route``'s vehicle is (m, (len(times_s), 2)) at each time (s from departure),
    flying its path (a curve sampled every degree) at V_max (in a wind, as timed in it) and
    waiting at its end once there."""
    p, t = _track(route)
    return np.column_stack([np.interp(times_s, t, p[:, 0]), np.interp(times_s, t, p[:, 1])])


def min_separation(routes: list[Plan], ids: list[str]) -> tuple[float, tuple[str, str], float]:
    """The smallest horizontal distance (m) between two vehicles at equal times, each flying
    its route as ``timed_positions`` has it from a common departure: the distance, the pair and
    the time (s). Exact: between the vertex times of both paths the two move linearly."""
    best = (math.inf, ("", ""), 0.0)
    for a in range(len(routes)):
        for b in range(a + 1, len(routes)):
            t = np.union1d(_track(routes[a])[1], _track(routes[b])[1])
            gap, at = closest_approach(
                t, timed_positions(routes[a], t) - timed_positions(routes[b], t)
            )
            if gap < best[0]:
                best = (gap, (ids[a], ids[b]), at)
    return best


def closest_approach(t_s: np.ndarray, d_m: np.ndarray) -> tuple[float, float]:
    """The smallest length (m) of a horizontal offset ``d_m`` (len(t_s), 2) between two
    vehicles, given at the increasing times ``t_s`` (s) and linear between them, and its time."""
    d0, d1 = d_m[:-1], d_m[1:]
    v = d1 - d0
    vv = np.einsum("ij,ij->i", v, v)
    s = np.clip(-np.einsum("ij,ij->i", d0, v) / np.where(vv > 0, vv, 1.0), 0.0, 1.0)
    if not len(v):
        return float(np.hypot(*d_m[0])), float(t_s[0])
    closest = np.hypot(*(d0 + s[:, None] * v).T)
    j = int(np.argmin(closest))
    return float(closest[j]), float(t_s[j] + s[j] * (t_s[j + 1] - t_s[j]))


def _track(route: Plan) -> tuple[np.ndarray, np.ndarray]:
    """``route``'s path (m: its polyline, a curve sampled every degree) and the seconds from
    departure to each of its points at V_max (in a wind, or slowing for a multirotor's corners,
    each leg as ``Scenario.leg_times_s`` times it)."""
    p, sc = route.timing_points, route.scenario
    if sc.uav.cornering is not None or not sc.wind.calm:
        return p, np.concatenate(([0.0], np.cumsum(sc.leg_times_s(p))))
    legs = np.hypot(*np.diff(p, axis=0).T)
    return p, np.concatenate(([0.0], np.cumsum(legs))) / route.scenario.uav.v_max_m_s


def plan_fleet(
    scenario: Scenario,
    method: str = "greedy",
    *,
    margin_m: float = 0.0,
    layer_m: float = LAYER_M,
    **options: Any,
) -> FleetPlan:
    """Plan a fleet scenario with ``method`` (``"greedy"``: fleetgreedy.py; ``"search"``:
    fleetsearch.py, or fleetmintime.py for ``objective="min-time"``), its vehicles flying at
    once in layers ``layer_m`` metres apart (``layered``), against disks shrunk by ``margin_m``
    metres (as ``planning.plan``); each route is refereed against the true disks. A min-time
    plan of sorties has as many as it uses."""
    from mavplan.planning import refinish, shrink_radii

    if not scenario.fleet:
        raise InputError("plan_fleet needs a fleet scenario (fleet: or uav: with sorties:)")
    if method not in ("greedy", "search"):
        raise InputError(f"method {method!r} plans one vehicle; a fleet: greedy or search")
    solver = options.pop("solver", "fast")
    if solver != "fast":
        raise InputError(f"--solver {solver} plans one vehicle; a fleet plans with fast")
    from mavplan.planning.problem import OBJECTIVES

    objective = options.pop("objective", "max-weight")
    if objective not in OBJECTIVES:
        raise InputError(f"unknown objective {objective!r} (choose from {', '.join(OBJECTIVES)})")
    if objective == "min-time" and method != "search":
        raise InputError(f"--objective min-time needs --method search, not {method!r}")
    if any(v.uav.cornering is not None for v in scenario.fleet):
        if objective == "min-time":
            raise InputError(
                "--objective min-time for a fleet timed with its corners (accel_m_s2) is not "
                "planned yet: plan max-weight"
            )
        return _plan_cornering(scenario, method, margin_m, layer_m, options)
    from mavplan.planning.fleetgreedy import plan_fleet_greedy
    from mavplan.planning.fleetmintime import plan_fleet_min_time
    from mavplan.planning.fleetsearch import plan_fleet_search

    t0 = time.perf_counter()
    scenario = layered(scenario, layer_m)
    inner = shrink_radii(scenario, margin_m) if margin_m else scenario
    planner = {"greedy": plan_fleet_greedy, "search": plan_fleet_search}[method]
    if objective == "min-time":
        planner = plan_fleet_min_time
    routes, stats = planner(inner, **options)
    if scenario.sorties and len(routes) < scenario.sorties:  # min-time: the sorties it needs
        scenario = replace(scenario, fleet=scenario.fleet[: len(routes)], sorties=len(routes))
    if margin_m:
        routes = [
            refinish(scenario.vehicle_scenario(vid), r, margin_m)
            for vid, r in zip(scenario.fleet_ids, routes, strict=True)
        ]
    if layer_m and not scenario.sorties:
        stats = {**stats, "layer_m": float(layer_m)}
    return finish_fleet(scenario, method, routes, time.perf_counter() - t0, stats)


CORNER_ROUNDS = 8
"""Fleets planned at most, each with its vehicles' T' moved towards their T with corners."""
CORNER_CLOSE = 5e-3
"""A route whose flight with its corners is within this fraction under its T is settled."""


def _plan_cornering(
    scenario: Scenario, method: str, margin_m: float, layer_m: float, options: dict[str, Any]
) -> FleetPlan:
    """A fleet of multirotors timed with their corners (``accel_m_s2``): the fleet planned
    straight with each vehicle's T' (at first its T), each T' then moved by the secant of its
    route's flight from rest to rest, slowing for each corner, towards its T, inside the
    bracket of the tallest T' that fitted and the lowest that did not (for sorties one T' for
    all: the least), and the fleet planned again; of the fleets whose every route fits, the
    one of most weight, then least time, each route refereed with its corners. A fleet of
    which no route fits within CORNER_ROUNDS keeps lowering its T'."""
    from mavplan.planning import rejudge

    t0 = time.perf_counter()
    target = layered(scenario, layer_m)
    vehicles = [target.vehicle_scenario(vid) for vid in target.fleet_ids]
    t_max = np.array([v.uav.flight_time_s for v in vehicles])
    t_min = np.array([v.straight().uav.t_min_s for v in vehicles])
    fits, fails = t_min.copy(), np.full_like(t_max, math.inf)
    planned, best, rounds = t_max.copy(), None, 0
    while True:
        rounds += 1
        fleet = tuple(
            replace(v, uav=replace(v.uav.straight(), flight_time_s=float(t)))
            for v, t in zip(scenario.fleet, planned, strict=True)
        )
        straight = replace(scenario.straight(), uav=fleet[0].uav, fleet=fleet)
        found = plan_fleet(straight, method, margin_m=margin_m, layer_m=layer_m, **options)
        pairs = zip(vehicles, found.routes, strict=True)
        flown = np.array([float(v.leg_times_s(r.waypoints_m).sum()) for v, r in pairs])
        ok = flown <= t_max
        if ok.all():
            value = (found.weight, -float(flown.sum()))
            if best is None or value > best[0]:
                best = (value, found, planned.copy())
        fits[ok] = np.maximum(fits[ok], planned[ok])
        fails[~ok] = np.minimum(fails[~ok], planned[~ok])
        settled = (ok & ((flown >= (1 - CORNER_CLOSE) * t_max) | (planned >= t_max))) | (
            fails - fits <= CORNER_CLOSE * t_max
        )
        if settled.all() and best is not None:
            break
        if rounds >= CORNER_ROUNDS and best is not None:
            break
        step = planned * t_max / flown
        inside = (fits < step) & (step < fails)
        step = np.where(inside, step, 0.5 * (fits + np.minimum(fails, t_max)))
        if rounds >= CORNER_ROUNDS:  # nothing fitted yet: only lower the routes that overrun
            step = np.where(ok, planned, np.maximum(t_min, 0.995 * planned * t_max / flown))
        step = np.minimum(step, t_max)
        planned = np.full_like(planned, step.min()) if scenario.sorties else step
    _, found, planned = best
    stats = {
        **found.stats,
        "still_air_flight_time_s": [round(float(t), 6) for t in planned],
        "corner_rounds": rounds,
    }
    routes = [
        rejudge(v, r, {**r.stats, "still_air_flight_time_s": float(t)})
        for v, r, t in zip(vehicles, found.routes, planned, strict=True)
    ]
    return finish_fleet(target, method, routes, time.perf_counter() - t0, stats)


def load_fleet_plan(path: str | Path) -> FleetPlan:
    """Read a fleet plan.json written by ``FleetPlan.save``; every route and the fleet are
    refereed again. InputError naming the file for anything else."""
    path = Path(path)
    return fleet_plan_from_dict(read_plan_json(path), path)


def load_any_plan(path: str | Path) -> Plan | FleetPlan:
    """The plan.json at ``path``, one vehicle's (``load_plan``) or a fleet's
    (``load_fleet_plan``), whichever it is."""
    path = Path(path)
    doc = read_plan_json(path)
    return fleet_plan_from_dict(doc, path) if is_fleet_document(doc) else plan_from_dict(doc, path)


def fleet_plan_from_dict(doc: Any, path: Path) -> FleetPlan:
    """The FleetPlan of a fleet plan.json document ``doc`` read from ``path`` (named in every
    error), every route and the fleet refereed again."""
    try:
        spec, routes = doc["scenario_spec"], doc["routes"]
    except (KeyError, TypeError) as exc:
        raise InputError(f"{path}: not a mavplan fleet plan.json (missing key {exc})") from None
    scenario = from_dict(spec, path.parent, source=f"{path}:scenario_spec")
    ids = scenario.fleet_ids
    if not ids:
        raise InputError(f"{path}: scenario_spec has no fleet: read it with load_plan")
    if not (
        isinstance(routes, list) and [r.get("id") for r in routes if isinstance(r, dict)] == ids
    ):
        raise InputError(f"{path}: routes must be one per vehicle in the fleet's order ({ids})")
    plans = []
    for i, r in enumerate(routes):
        try:
            plans.append(plan_from_dict(r, path, scenario.vehicle_scenario(ids[i])))
        except InputError as exc:
            raise InputError(f"routes[{i}] (id {ids[i]!r}): {exc}") from None
    stats, runtime = doc.get("stats") or {}, doc.get("runtime_s", 0.0)
    if not isinstance(stats, dict) or not isinstance(runtime, int | float):
        raise InputError(f"{path}: stats must be an object and runtime_s a number of seconds")
    try:
        return finish_fleet(scenario, str(doc.get("method", "unknown")), plans, runtime, stats)
    except PlannerBugError as exc:
        raise InputError(f"{path}: the referee rejects this fleet plan: {exc}") from None
