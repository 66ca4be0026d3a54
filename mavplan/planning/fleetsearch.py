"""The fleet search: PyVRP's team orienteering (fleetvrp.solve_top) over points of each disk,
then each route's waypoints placed by (P4) in its visiting order, and the better of that and
the fleet greedy kept (weight, then the sum of the routes' times), so it is never worse; in a
wind, after both are fitted to it (``windfit.fit_fleet``).

Each disk is its centre and a ring of points at its edge (``fleetvrp.disk_points``): the
orienteering picks which disks each vehicle visits, in which order, at one of those points; the
route's length there bounds what (P4) then makes of it, so every route fits its V_max·T.
With a turn radius, the search is the vehicles planned one after another by the single
turn-aware search (``fleetgreedy.one_after_another``, the time limit shared between them).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from mavplan.planning.fastp4 import shortest_path_through_disks
from mavplan.planning.fleet import best_fleet, finish_fleet
from mavplan.planning.fleetgreedy import Progress, one_after_another, plan_fleet_greedy
from mavplan.planning.problem import fleet_limit_s, rerun_stats
from mavplan.planning.result import Plan, finish_plan
from mavplan.scenario import Scenario
from mavplan.wind import CALM

DEFAULT_TIME_LIMIT_S = 10.0
"""Seconds the orienteering may search by default (issue 19: 10 s per benchmark instance)."""


def plan_fleet_search(
    scenario: Scenario,
    *,
    seed: int = 0,
    time_limit_s: float | None = None,
    iterations: int | None = None,
    progress: Progress | None = None,
    **_: object,
) -> tuple[list[Plan], dict[str, Any]]:
    """The fleet search (module docstring): the refereed routes in the fleet's order and stats
    (the orienteering's and the greedy's weights, which was kept). ``iterations`` alone bounds
    the orienteering by its iteration count, so a loaded machine plans the same."""
    time_limit_s = fleet_limit_s(time_limit_s, iterations, seed, DEFAULT_TIME_LIMIT_S)
    greedy, greedy_stats = plan_fleet_greedy(scenario, progress=progress)
    if progress is not None:
        progress(0.5, "team orienteering")
    if scenario.turning_ids:
        share = time_limit_s / len(scenario.fleet)
        options = dict(seed=seed, time_limit_s=share, iterations=iterations)
        _, found = one_after_another(scenario, "search", **options)
    else:
        found = _orienteering(scenario, seed, time_limit_s, iterations)
    fleets = {
        "search": finish_fleet(scenario, "search", found, 0.0),
        "greedy": finish_fleet(scenario, "search", greedy, 0.0),
    }
    kept = best_fleet(fleets)
    stats = {
        "kept": kept,
        "search_weight": fleets["search"].weight,
        "greedy_weight": fleets["greedy"].weight,
        "greedy_kept": greedy_stats["kept"],
        **rerun_stats(seed, time_limit_s, iterations),
    }
    routes = found if kept == "search" else [replace(p, method="search") for p in greedy]
    return routes, stats


def _orienteering(
    scenario: Scenario, seed: int, time_limit_s: float, iterations: int | None
) -> list[Plan]:
    """PyVRP's team orienteering over points of each disk, each route's waypoints then placed
    by (P4); in a wind, the routes fitted to it (``windfit.fit_fleet``)."""
    from mavplan.planning.fleetvrp import disk_points, solve_top

    groups = [disk_points(c, r) for c, r in zip(scenario.centers, scenario.radii, strict=True)]
    calm = replace(scenario, wind=CALM)  # the orienteering prices length
    vehicles = [calm.vehicle_scenario(vid) for vid in scenario.fleet_ids]
    visits = solve_top(
        groups,
        scenario.weights,
        np.array([v.start for v in vehicles]),
        np.array([v.end for v in vehicles]),
        [v.uav.budget_m for v in vehicles],
        time_limit_s=time_limit_s,
        seed=seed,
        iterations=iterations,
    )
    found = [route_plan(v, route) for v, route in zip(vehicles, visits, strict=True)]
    if scenario.wind.calm:
        return found
    from mavplan.planning.windfit import fit_fleet

    return fit_fleet(scenario, found)


def route_plan(vehicle: Scenario, visits: list[tuple[int, np.ndarray]]) -> Plan:
    """One vehicle's refereed route through the disks of ``visits``, in their order, the
    waypoints placed by (P4) from the orienteering's points."""
    order = [i for i, _ in visits]
    if not order:
        path = np.vstack([vehicle.start, vehicle.end])
    else:
        x0 = np.array([p for _, p in visits], float)
        q, _ = shortest_path_through_disks(
            vehicle.start, vehicle.end, vehicle.centers[order], vehicle.radii[order], x0=x0
        )
        path = np.vstack([vehicle.start, q, vehicle.end])
    return finish_plan(vehicle, "search", path, [None, *order, None], 0.0, {"solver": "pyvrp"})
