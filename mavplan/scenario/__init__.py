"""Scenario: the sensor network, the UAV's limits and the geodetic origin, with validation.

A scenario file is YAML or JSON with the keys ``name``, ``origin``, ``area_m``, ``uav``,
``defaults``, ``sensors`` and ``estimation`` (see README). A fleet gives ``fleet`` (a list of
vehicles, each an ``id`` and the keys ``uav`` takes) instead of ``uav``, or ``uav`` with
``sorties: M`` (M flights of that vehicle, one after another). ``sensors`` is either a list or
a path, relative to the scenario file, to a ``.csv`` (columns ``id`` and ``x_m,y_m`` or
``lat_deg,lon_deg``, optional ``radius_m,weight,noise_var``) or a ``.geojson`` (Point
features). Sensors given in latitude/longitude are converted to ENU through the origin, which
the scenario must then give: there is no default origin for them. Every error names the field.
"""

from mavplan.scenario.checks import EXTENT_M
from mavplan.scenario.generate import clustered, random_scenario
from mavplan.scenario.model import (
    DEFAULT_BANK_DEG,
    GRAVITY_M_S2,
    UAV,
    Estimation,
    Scenario,
    Sensor,
    Vehicle,
    turn_radius_for_bank,
)
from mavplan.scenario.parse import bounding_box, from_dict, load, save

__all__ = [
    "DEFAULT_BANK_DEG",
    "EXTENT_M",
    "GRAVITY_M_S2",
    "UAV",
    "Estimation",
    "Scenario",
    "Sensor",
    "Vehicle",
    "bounding_box",
    "clustered",
    "from_dict",
    "load",
    "random_scenario",
    "save",
    "turn_radius_for_bank",
]
