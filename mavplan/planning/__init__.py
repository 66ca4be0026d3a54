"""Planners: pure functions Scenario -> Plan. No I/O, no printing.

``plan(scenario, method=...)`` dispatches by name; every planner's result passes the referee
(``geometry.check_plan``, or ``geometry.check_curve`` for a curve) before it is returned. A
scenario with a turn radius ρ > 0 (``uav.turn_radius_m``) is planned as a Dubins curve:
greedy and search by turning.py, the sweeps with turns of radius ρ at their ends.

A multirotor given its acceleration (``uav.accel_m_s2``) is timed from rest to rest, slowing
for each corner (mavplan.cornering): every method plans straight for the largest T' whose
flight so timed fits T (windfit.fit_to_wind), a fleet each vehicle's T' (fleet.plan_fleet).

In a wind (``scenario.wind`` not calm) the budget is the flight time T, every leg priced by
``LegTimer`` (a leg and its reverse differ): greedy --solver cvxpy runs Algorithm 1 with (P4)
in wind (windp4.py), --solver fast reshapes the fast greedy's still-air plans to the wind
(windfit.py), the sweeps bisect on their flight time. Search, min-time and turn-aware (ρ > 0)
planners still price length: windfit.py fits their still-air plans to T in the wind.

A fleet scenario (``scenario.fleet``: several vehicles, or sorties of one) is planned by
``fleet.plan_fleet`` into a FleetPlan, one refereed Plan per vehicle and no sensor claimed by
two (still air and straight lines: fleetgreedy.py, fleetsearch.py, and fleetmintime.py for
objective min-time).

``margin_m`` plans for a vehicle that does not fly the polyline exactly (GPS error, cross-track
error, pass-through waypoints cutting corners): the planner sees every radius shrunk to
``max(r − margin, MIN_RADIUS_FRACTION · r)``, and the resulting polyline is judged again against
the true radii, so ``visited`` lists the true disks it enters.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from mavplan.errors import InputError
from mavplan.planning.fleet import FleetPlan, load_any_plan, load_fleet_plan, plan_fleet
from mavplan.planning.result import Plan, finish_dubins_plan, finish_plan, load_plan, rejudge
from mavplan.scenario import Scenario
from mavplan.wind import CALM

Progress = Callable[[float, str], None]
"""Progress callback: fraction done in [0, 1] and a short status text."""


def _methods() -> dict[str, Callable[..., Plan]]:
    from mavplan.planning import sweep

    return {
        "greedy": _plan_greedy,
        "strip": sweep.plan_strip,
        "zigzag": sweep.plan_zigzag,
        "search": _plan_search,
    }


def _plan_greedy(scenario: Scenario, *, solver: str = "fast", **options: Any) -> Plan:
    """The paper's Algorithm 1: ``solver="fast"`` runs the incremental fast greedy
    (fastgreedy.py), ``"cvxpy"`` the readable reference (greedy.py) with cvxpy's (P4); for a
    turn radius ρ > 0 the Dubins greedy (turning.py). In a wind ``"cvxpy"`` runs Algorithm 1 as
    written with costs in time and cvxpy's (P4) in the wind; ``"fast"`` the fast greedy's
    still-air plans cut short and reshaped to the wind (``_plan_fast_greedy_in_wind``)."""
    if scenario.uav.turn_radius_m > 0:
        if solver != "fast":
            raise InputError(f"--solver {solver} plans straight lines only (turn radius 0)")
        from mavplan.planning.turning import plan_turning_greedy

        if not scenario.wind.calm:
            from mavplan.planning.windfit import fit_to_wind

            return fit_to_wind(scenario, "greedy", lambda sc: plan_turning_greedy(sc, **options))
        return plan_turning_greedy(scenario, **options)
    if solver == "fast" and scenario.wind.calm:
        from mavplan.planning.fastgreedy import plan_fast_greedy

        return plan_fast_greedy(scenario, **options)
    if solver == "fast":
        return _plan_fast_greedy_in_wind(scenario, **options)
    if solver == "cvxpy":
        from mavplan.planning.greedy import plan_greedy

        return plan_greedy(scenario, solver="cvxpy", **options)
    raise InputError(f"unknown solver {solver!r} for method greedy (choose from fast, cvxpy)")


def _plan_fast_greedy_in_wind(
    scenario: Scenario, *, progress: Progress | None = None, **_: Any
) -> Plan:
    """The best of the fast greedy's still-air path cut short to fit T in the wind, as it is
    and filled (reshaped), the same path reshaped to the wind and, when it does not fit, the
    fast greedy's path for the T' it should fit in, T' = T · (its still-air time) / (its time
    in the wind), reshaped (windfit.py)."""
    from mavplan.geometry import path_length
    from mavplan.planning.fastgreedy import fast_greedy_route
    from mavplan.planning.windfit import best_route, cut_short, reshape

    t0 = time.perf_counter()
    calm = replace(scenario, wind=CALM)
    path, order, stats = fast_greedy_route(calm, progress)
    route = (path, order.tolist())
    cut = cut_short(scenario, route)
    routes = {"cut": cut, "filled": reshape(scenario, cut)}
    flown, t = scenario.leg_timer().path_time(path), scenario.uav.flight_time_s
    if flown > t:  # else the cut is the whole route, reshaped as it is filled
        routes["reshaped"] = reshape(scenario, route)
        still_s = path_length(path) / calm.uav.v_max_m_s
        t_fit = max(scenario.uav.t_min_s, t * still_s / flown)
        shorter, order, _ = fast_greedy_route(calm.with_overrides(flight_time_s=t_fit))
        routes["fitted"] = reshape(scenario, (shorter, order.tolist()))
        stats["still_air_flight_time_s"] = t_fit
    return best_route(scenario, "greedy", routes, time.perf_counter() - t0, stats)


def _plan_search(scenario: Scenario, *, objective: str = "max-weight", **options: Any) -> Plan:
    """``max-weight``: the orienteering search (search.py); ``min-time``: the shortest flight
    entering every disk (cetsp.py); for a turn radius ρ > 0 both by turning.py."""
    from mavplan.planning.problem import OBJECTIVES

    if objective not in OBJECTIVES:
        raise InputError(f"unknown objective {objective!r} (choose from {', '.join(OBJECTIVES)})")
    if options.get("iterations") is not None and options.get("time_limit_s") is None:
        # bounded by its iterations alone, so a loaded machine plans the same (--iterations)
        options = {**options, "time_limit_s": math.inf}
    if not scenario.wind.calm:
        from mavplan.planning.windfit import fit_to_wind, time_in_wind

        if objective == "min-time":
            still = _plan_search(replace(scenario, wind=CALM), objective=objective, **options)
            return time_in_wind(scenario, "search", still)
        found = fit_to_wind(
            scenario, "search", lambda sc: _plan_search(sc, **options), _plan_greedy
        )
        greedy = _plan_greedy(scenario)  # the greedy in the wind: search is never worse
        stats = {**found.stats, "greedy_k": greedy.k, "greedy_weight": greedy.weight}
        if (found.weight, -found.duration_s) >= (greedy.weight, -greedy.duration_s):
            return replace(found, stats=stats)
        return replace(greedy, method="search", stats={**stats, "kept_greedy": True})
    if scenario.uav.turn_radius_m > 0:
        from mavplan.planning.turning import plan_turning_search

        return plan_turning_search(scenario, objective=objective, **options)
    if objective == "min-time":
        from mavplan.planning.cetsp import plan_min_time

        return plan_min_time(scenario, **options)
    from mavplan.planning.search import plan_search

    return plan_search(scenario, **options)


METHODS = ("greedy", "strip", "zigzag")
"""The paper's method and its two baselines (``search`` is the fourth method, beyond the paper)."""


MIN_RADIUS_FRACTION = 0.1
"""A margin never shrinks a disk below this fraction of its radius (a tiny disk stays a target)."""


def plan(
    scenario: Scenario, method: str = "greedy", *, margin_m: float = 0.0, **options: Any
) -> Plan | FleetPlan:
    """Plan ``scenario`` with the named method, planning against radii shrunk by ``margin_m``
    metres (see the module docstring); other options go to that planner. A fleet scenario
    (``scenario.fleet``) gets a FleetPlan (``fleet.plan_fleet``)."""
    table = _methods()
    if method not in table:
        raise InputError(f"unknown method {method!r} (choose from {', '.join(table)})")
    number = isinstance(margin_m, int | float) and not isinstance(margin_m, bool)
    if not (number and math.isfinite(margin_m) and margin_m >= 0):
        raise InputError(f"margin_m must be a number of metres >= 0, got {margin_m!r}")
    if scenario.fleet:
        return plan_fleet(scenario, method, margin_m=margin_m, **options)
    if scenario.uav.cornering is not None:
        return _plan_cornering(scenario, method, margin_m, options)
    if margin_m == 0:
        return table[method](scenario, **options)
    return refinish(scenario, table[method](shrink_radii(scenario, margin_m), **options), margin_m)


def _plan_cornering(scenario: Scenario, method: str, margin_m: float, options: dict) -> Plan:
    """A multirotor timed with its corners (``uav.accel_m_s2``): the method's straight plan
    for the largest T' whose flight with the corners fits T (search probes T' with greedy), or
    for min-time its straight plan, T then its time with the corners (windfit.py)."""
    from mavplan.planning.windfit import fit_to_wind, time_in_wind

    def run(sc: Scenario, name: str = method) -> Plan:
        return plan(sc, name, margin_m=margin_m, **(options if name == method else {}))

    if options.get("objective") == "min-time":
        return time_in_wind(scenario, method, run(scenario.straight()))
    probe = (lambda sc: run(sc, "greedy")) if method == "search" else None
    return fit_to_wind(scenario, method, run, probe)


def refinish(scenario: Scenario, inner: Plan, margin_m: float) -> Plan:
    """The plan ``inner``, made for ``scenario`` with radii shrunk by ``margin_m`` metres,
    refereed against the true radii of ``scenario``."""
    # a visit-all plan sets its own T (its minimum flight time): keep it
    t = inner.scenario.uav.flight_time_s
    if t != scenario.uav.flight_time_s:
        scenario = replace(scenario, uav=replace(scenario.uav, flight_time_s=t))
    stats = {
        **inner.stats,
        "margin_m": float(margin_m),
        "k_within_margin": inner.k,
        "visited_within_margin": list(inner.visited),
    }
    return rejudge(scenario, inner, stats)


def shrink_radii(scenario: Scenario, margin_m: float) -> Scenario:
    """A copy of ``scenario`` with every radius r replaced by max(r − margin_m, 0.1·r)."""
    sensors = tuple(
        replace(s, radius_m=max(s.radius_m - margin_m, MIN_RADIUS_FRACTION * s.radius_m))
        for s in scenario.sensors
    )
    return replace(scenario, sensors=sensors)


__all__ = [
    "METHODS",
    "FleetPlan",
    "Plan",
    "Progress",
    "finish_dubins_plan",
    "finish_plan",
    "load_any_plan",
    "load_fleet_plan",
    "load_plan",
    "plan",
    "plan_fleet",
    "refinish",
    "shrink_radii",
]
