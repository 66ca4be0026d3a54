"""Random and clustered scenarios: the paper's uniform layouts and clustered networks."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from mavplan.errors import InputError
from mavplan.scenario.checks import _finite_positive
from mavplan.scenario.model import UAV, Scenario, Sensor


def random_scenario(
    n_sensors: int = 40,
    area_side_m: float = 4000.0,
    seed: int = 0,
    *,
    v_max_m_s: float = 50.0,
    flight_time_s: float = 400.0,
    radius_m: float = 200.0,
    altitude_m: float = 100.0,
    name: str | None = None,
) -> Scenario:
    """The paper's setup: N sensors uniform in a square centred on the origin, start and end at
    opposite corners (−a/2, −a/2) and (a/2, a/2)."""
    if not isinstance(n_sensors, int) or n_sensors < 0:
        raise InputError(f"--sensors must be a whole number >= 0, got {n_sensors!r}")
    _finite_positive("--area-m", area_side_m)
    half = area_side_m / 2
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-half, half, size=(n_sensors, 2))
    sensors = tuple(
        Sensor(str(i + 1), round(float(x), 3), round(float(y), 3), float(radius_m))
        for i, (x, y) in enumerate(xy)
    )
    uav = UAV((-half, -half), (half, half), v_max_m_s, flight_time_s, altitude_m)
    sc = Scenario(name or f"random-n{n_sensors}-s{seed}", uav, sensors, (-half, -half, half, half))
    sc.validate()
    return sc


def clustered(
    scenario: Scenario, clusters: int, spread_m: float, seed: int, hub_fraction: float = 0.8
) -> Scenario:
    """A copy of ``scenario`` with its sensors moved into ``clusters`` Gaussian groups (standard
    deviation ``spread_m`` metres) around hubs uniform in the central ``hub_fraction`` of its
    area, clipped to the area: the clustered layouts of the benchmarks and tests."""
    rng = np.random.default_rng(seed)
    xmin, ymin, xmax, ymax = scenario.area_m
    mid, half = np.array([xmax + xmin, ymax + ymin]) / 2, np.array([xmax - xmin, ymax - ymin]) / 2
    hubs = rng.uniform(mid - hub_fraction * half, mid + hub_fraction * half, (clusters, 2))
    xy = hubs[rng.integers(clusters, size=scenario.n)] + rng.normal(0, spread_m, (scenario.n, 2))
    xy = np.clip(xy, mid - half, mid + half)
    sensors = tuple(
        replace(s, x_m=float(x), y_m=float(y))
        for s, (x, y) in zip(scenario.sensors, xy, strict=True)
    )
    return replace(scenario, sensors=sensors)
