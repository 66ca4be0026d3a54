"""mavplan: UAV data-collection trajectories for sensor networks, from plan to flown mission.

The Python face, one function per step; positions are ENU metres about the scenario's
origin, times seconds (README.md, "Python", has an example the test suite runs):

    load_scenario(path), random_scenario(n, side_m, seed)   -> Scenario
    plan(scenario, method, ...), referee(scenario, path)     -> Plan, refereed; load_plan(path)
    plan(fleet_scenario, ...)                                -> FleetPlan; load_fleet_plan(path)
    build_mission(plan, VehicleProfile(...))                 -> Mission (MAVLink items)
    write_mission_files(mission, folder, plan)               -> mission.plan, .waypoints, ...
    read_flight(path)                                        -> Track (.jsonl, .tlog, .BIN, .ulg)
    analyse_flight(track, plan), write_report(track, plan, folder) -> the report document
    analyse_fleet_flights(tracks, fleet), write_fleet_report(tracks, fleet, folder)
                                                             -> the fleet's (tracks: id -> Track)

Every name is imported on first use (PEP 562), so ``import mavplan`` loads no numerical
library: the command line starts through this module too.
"""

from __future__ import annotations

from importlib import import_module

__version__ = "0.1.0"

TYPE_CHECKING = False  # typing's own constant, without importing typing: the CLI starts here
if TYPE_CHECKING:
    from typing import Any

_FACE = {
    "load_scenario": ("mavplan.scenario", "load"),
    "random_scenario": ("mavplan.scenario", "random_scenario"),
    "plan": ("mavplan.api", "plan"),
    "referee": ("mavplan.api", "referee"),
    "load_plan": ("mavplan.planning.result", "load_plan"),
    "load_fleet_plan": ("mavplan.planning.fleet", "load_fleet_plan"),
    "build_mission": ("mavplan.mission", "build"),
    "write_mission_files": ("mavplan.api", "write_mission_files"),
    "read_flight": ("mavplan.flightlog", "read_flight"),
    "analyse_flight": ("mavplan.report", "analyse"),
    "write_report": ("mavplan.report", "write_report"),
    "analyse_fleet_flights": ("mavplan.fleetreport", "analyse_fleet"),
    "write_fleet_report": ("mavplan.fleetreport", "write_fleet_report"),
    "Scenario": ("mavplan.scenario", "Scenario"),
    "Plan": ("mavplan.planning.result", "Plan"),
    "FleetPlan": ("mavplan.planning.fleet", "FleetPlan"),
    "VehicleProfile": ("mavplan.mission", "VehicleProfile"),
    "Mission": ("mavplan.mission", "Mission"),
    "Track": ("mavplan.flightlog", "Track"),
    "MavplanError": ("mavplan.errors", "MavplanError"),
    "InputError": ("mavplan.errors", "InputError"),
}
"""Each public name: (module, name there)."""

__all__ = ["__version__", *_FACE]


def __getattr__(name: str) -> Any:
    if name not in _FACE:
        # an AttributeError lets ``from mavplan import geometry`` import the submodule
        raise AttributeError(f"module 'mavplan' has no attribute {name!r}")
    module, attr = _FACE[name]
    value = getattr(import_module(module), attr)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_FACE})
