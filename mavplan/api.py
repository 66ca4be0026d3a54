"""The functions behind ``import mavplan`` that are not another module's own (see __init__.py).

``plan`` names every planning option and refuses one its method does not take (the planners
themselves ignore options they do not know); ``referee`` judges a path planned elsewhere as
every planner's path is judged; ``write_mission_files`` writes one mission in every format.
Positions are ENU metres about the scenario's origin, times seconds.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from mavplan import formats, planning
from mavplan.errors import InputError, PlannerBugError
from mavplan.planning.result import finish_dubins_plan, finish_plan

if TYPE_CHECKING:
    from mavplan.mission import Mission
    from mavplan.planning.fleet import FleetPlan
    from mavplan.planning.result import Plan
    from mavplan.scenario import Scenario

TAKES = {
    "greedy": ("solver",),
    "strip": (),
    "zigzag": (),
    "search": ("objective", "seed", "time_limit_s", "iterations"),
}
"""The options each method takes (besides ``margin_m`` and ``progress``, which all take)."""

UNASKED = {"objective": "max-weight", "solver": "fast"}
"""Option values that ask for nothing a method does not do anyway."""


def method_options(
    method: str | None, **given: Any
) -> tuple[str, dict[str, Any], list[tuple[str, Any, str]]]:
    """The method to run (``method``, default greedy, or search for objective min-time), the
    options of ``given`` it takes (None values dropped), and (name, value, the method that
    takes it) for each given option it does not take."""
    given = {name: value for name, value in given.items() if value is not None}
    method = method or ("search" if given.get("objective") == "min-time" else "greedy")
    takes = TAKES.get(method)
    if takes is None:  # an unknown method: planning.plan names the ones it knows
        return method, given, []
    owner = {name: m for m, names in TAKES.items() for name in names}
    refused = [
        (name, value, owner[name])
        for name, value in given.items()
        if name not in takes and value != UNASKED.get(name)
    ]
    return method, {name: v for name, v in given.items() if name in takes}, refused


def plan(
    scenario: Scenario,
    method: str | None = None,
    *,
    objective: str = "max-weight",
    margin_m: float = 0.0,
    solver: str = "fast",
    seed: int | None = None,
    time_limit_s: float | None = None,
    iterations: int | None = None,
    layer_m: float | None = None,
    progress: Callable[[float, str], None] | None = None,
) -> Plan | FleetPlan:
    """Plan a flight over ``scenario``; the path is refereed before it is returned.

    ``method``: ``"greedy"`` (the paper's Algorithm 1, the default), ``"strip"`` or
    ``"zigzag"`` (the paper's baselines), or ``"search"`` (iterated local search seeded with
    greedy, never worse; the default for objective min-time).
    ``objective``: ``"max-weight"`` collects the most weight within T; ``"min-time"``
    (search only) the shortest flight entering every disk, whatever T.
    ``margin_m``: plan against every disk shrunk by this many metres, so that a real
    autopilot's flight still enters them; ``Plan.visited`` counts the true disks. 0 (the
    default) is the paper's exact problem; ``mavplan plan`` uses 10 m (30 m with a turn radius).
    ``solver`` (greedy only): ``"fast"``, or ``"cvxpy"`` for Algorithm 1 as written (slow).
    ``seed`` (default 0), ``time_limit_s`` (seconds of search after its greedy start, default
    5) and ``iterations`` (stop after this many; with the seed, reproduces a plan): search only.
    ``progress(fraction, text)`` is called as the planner goes.

    A fleet scenario (``fleet:``, or ``uav:`` with ``sorties:``) gets a ``FleetPlan``, one
    refereed route per vehicle, planned by greedy or search; with objective min-time every
    sensor in the fewest sorties (as many routes as it uses) or the shortest longest flight,
    each route within its T; ``layer_m`` (fleets only, default 10) puts vehicles that fly at
    once that many metres above each other.

    Raises ``InputError`` for a bad option, one the method does not take included, and
    ``InfeasibleError`` when T is below the time from start to end."""
    method, options, refused = method_options(
        method,
        objective=objective,
        solver=solver,
        seed=seed,
        time_limit_s=time_limit_s,
        iterations=iterations,
    )
    if refused:
        name, value, owner = refused[0]
        raise InputError(f"{name}={value!r} needs method={owner!r}, not {method!r}")
    if layer_m is not None:
        if not scenario.fleet:
            raise InputError(f"layer_m={layer_m!r} needs a fleet scenario (fleet: or sorties:)")
        options["layer_m"] = layer_m
    return planning.plan(scenario, method, margin_m=margin_m, progress=progress, **options)


def referee(scenario: Scenario, path: ArrayLike, method: str = "own") -> Plan:
    """Judge a path planned elsewhere and return it as a Plan (K, length, MSE, plan.json).

    ``path``: for a scenario without a turn radius, the polyline (M, 2) in metres; with turn
    radius ρ > 0 (``scenario.uav.turn_radius_m``), poses (M, 3): x, y (m) and heading (rad,
    from east towards north), consecutive poses joined by the shortest Dubins path. Either
    runs from the scenario's start to its end (first and last rows, within 1e-9 m), no longer
    than the budget V_max·T (1e-6 relative). ``Plan.visited`` lists every disk the path
    enters, in the order it enters them. Raises ``InputError`` saying what is wrong."""
    columns = 3 if scenario.uav.turn_radius_m > 0 else 2
    p = np.asarray(path, float)
    if p.ndim != 2 or p.shape[1] != columns or len(p) < 2 or not np.isfinite(p).all():
        shape = "poses (M, 3): x_m, y_m, heading_rad" if columns == 3 else "a polyline (M, 2)"
        raise InputError(
            f"path must be {shape} of finite numbers, M >= 2 (turn radius "
            f"{scenario.uav.turn_radius_m:g} m), got an array of shape {p.shape}"
        )
    finish = finish_dubins_plan if columns == 3 else finish_plan
    try:
        return finish(scenario, method, p, [None] * len(p), 0.0)
    except PlannerBugError as exc:
        raise InputError(f"the referee rejects this path: {exc}") from None


def write_mission_files(
    mission: Mission, folder: str | Path, plan: Plan | None = None
) -> list[Path]:
    """Write ``mission`` into ``folder`` as mission.plan (QGroundControl), mission.waypoints
    (Mission Planner), mission.geojson and mission.kml, each atomically; with the ``plan`` it
    was built from, the GeoJSON and KML also show the sensors and their disks. Returns the
    paths written."""
    folder = Path(folder)
    return [
        formats.write(mission, folder / f"mission{ext}", plan=plan)
        for ext in formats.EXTENSIONS.values()
    ]
