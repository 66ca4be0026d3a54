"""A fleet plan flown at once by real copters, three ArduCopter SITL or two PX4 SIH, through
``mavplan fly --plan plan.json --connect ID=URL ...``, and measured one way for the tests
(test_real_fleet.py) and the benchmark (benchmarks/fleet_flights.py).

The scenarios are tests/data/fleet-sitl-3.yaml and fleet-sitl-2.yaml, planned by ``mavplan
plan``; each vehicle's autopilot starts at its own mission's home (``sitl.autopilots``). Each
flight is judged by the single-vehicle report against its own route (disks entered, top ground
speed and flight time from departure to the arrival at its end, as report.analyse measures
them), with its climb before the departure and its landing after the arrival timed apart. The
separation flown is the closest approach of two vehicles' tracks whenever each was there
(``closest_approach_m``): a lower bound of their distance at equal times on any clock, which
the sped-up simulators, each on its own boot clock, do not share exactly. The separation the
plan promises (at equal times) is judged at equal times on the ground's clock (our logs' UTC,
when each sample was received), the one clock they share: the closest approach of the routes
whenever flown may be far below it (two routes that cross at different times).
"""

from __future__ import annotations

import itertools
import shutil
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import sitl
from mavplan import cli, flightlog, geometry, report
from mavplan.planning.fleet import FleetPlan, load_fleet_plan, min_separation
from mavplan.planning.result import Plan

DATA = Path(__file__).resolve().parent / "data"
SPEED_CAP = 1.05
"""Top ground speed allowed, as a multiple of each vehicle's V_max (issue 19's Flights target)."""
SEPARATION_TOL_M = 5.0
"""Separation flown may fall this far below the planned minimum (issue 19's Flights target)."""
AIRBORNE_M = 1.0
"""A sample this high above home (m) is in the air: the climb and landing are timed from it."""
FLIGHT_TIMEOUT_S = 300.0
"""Wall seconds after which every autopilot is stopped, so a flight that never ends fails. The
flights take 15-90 s; ``fly`` sees a landing late, though (MAVSDK's landed state: ArduCopters
110-260 s of vehicle time after they disarmed), and once, with both cores overloaded (load
19), a PX4 pair's only when this stopped them: that run took 300 s and passed."""


@dataclass(frozen=True)
class Fleet:
    """Real copters flying tests/data/fleet-sitl-``vehicles``.yaml: the harness's build name,
    the firmware the missions are written for, and the SITL speed-up."""

    name: str
    firmware: str
    vehicles: int
    speedup: float

    @property
    def scenario(self) -> Path:
        return DATA / f"fleet-sitl-{self.vehicles}.yaml"


ARDUCOPTERS = Fleet("arducopter", "ardupilot", 3, 20.0)
"""Three ArduCopter SITL instances: idle on the ground they hold 20x on two shared cores (40 %
of a core each; asked for 40 they reach 15-16x); the flight takes 10 s of wall time on a quiet
machine, 70 s with both cores busy (they then run at about 4x)."""
PX4S = Fleet("px4", "px4", 2, 5.0)
"""Two PX4 SIH instances: at 8x one of two mission transfers timed out on two busy cores (PX4
keeps its transfer timeouts in its own sped-up time), and at 8 they ran at about 5 anyway."""


@dataclass(frozen=True)
class VehicleFlight:
    """One vehicle's flight against its route (times s of vehicle time, speeds m/s)."""

    route: Plan
    report: dict
    climb_s: float
    """From leaving the ground to the departure from its start."""
    landing_s: float
    """From the arrival at its end to the ground."""

    @property
    def legs_s(self) -> float:
        """From the departure to the arrival at its end: the part the plan's T and V_max
        promise (report.analyse's flight time)."""
        return float(self.report["flight_time_s"])

    @property
    def top_m_s(self) -> float:
        return float(self.report["max_ground_speed_m_s"])


@dataclass(frozen=True)
class FleetFlight:
    """A fleet plan flown at once: each vehicle's flight, the separations and what it cost."""

    plan: FleetPlan
    flights: dict[str, VehicleFlight]
    planned_separation: tuple[float, tuple[str, str], float]
    """fleet.min_separation of the plan: metres, the pair, seconds after a common departure."""
    approaches: dict[tuple[str, str], float]
    """The closest approach of each pair's tracks (m)."""
    simultaneous: dict[tuple[str, str], float]
    """The smallest distance of each pair at equal times on the ground's clock (m)."""
    start_wall_s: float
    """From launching the autopilots until all were ready."""
    fly_wall_s: float
    """The whole ``mavplan fly``: connecting, uploads, take-offs, flights and landings."""

    @property
    def flown_separation(self) -> tuple[float, tuple[str, str]]:
        """The smallest distance of two vehicles at equal times (m, on the ground's clock: the
        one clock the sped-up simulators share) and the pair: what the plan's separation at
        equal times promises."""
        return min((gap, pair) for pair, gap in self.simultaneous.items())

    @property
    def closest_approach(self) -> tuple[float, tuple[str, str]]:
        """The smallest closest approach of two tracks whenever flown (m) and the pair."""
        return min((gap, pair) for pair, gap in self.approaches.items())

    def rows(self) -> list[tuple[str, list[object]]]:
        """(vehicle id, a row under HEADER) for each vehicle in the fleet's order."""
        out = []
        for vid, f in self.flights.items():
            uav, r = f.route.scenario.uav, f.report
            gap, (a, b) = min((g, p) for p, g in self.approaches.items() if vid in p)
            out.append((vid, [
                f"{uav.altitude_m:g}",
                f"{r['k_flown']}/{r['k_planned']}",
                len(r["missed"]),
                f"{f.top_m_s:.2f}",
                f"{f.top_m_s / uav.v_max_m_s:.3f}",
                f"{f.route.duration_s:.1f}",
                f"{f.legs_s:.1f}",
                f"{f.legs_s / f.route.duration_s:.2f}",
                f"{uav.flight_time_s:g}",
                f"{f.legs_s / uav.flight_time_s:.2f}",
                f"{f.climb_s:.1f}",
                f"{f.landing_s:.1f}",
                f"{gap:.1f} ({b if a == vid else a})",
            ]))  # fmt: skip
        return out


HEADER = [
    "H m",
    "K flown/planned",
    "missed",
    "top m/s",
    "top / V_max",
    "planned s",
    "flight s",
    "flight / planned",
    "T s",
    "flight / T",
    "climb s",
    "landing s",
    "closest approach m (to)",
]
"""The columns of ``FleetFlight.rows``: times in vehicle seconds; the flight runs from the
departure to the arrival at the route's end (the climb before it and the landing after it
apart); the closest approach is to any other vehicle of the fleet, whenever flown."""


def closest_approach_m(a: np.ndarray, b: np.ndarray) -> float:
    """The closest two tracks (m, (n, 2) ENU) come to each other, each sample of ``b`` against
    the polyline of ``a``, whenever either was there."""
    return float(geometry.polyline_distances(a, b).min())


def simultaneous_m(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> float:
    """The smallest distance (m) of two tracks, each (ground-clock times s, ENU (n, 2) m), at
    equal times while both were logged, each linear between its samples."""
    (ta, xa), (tb, xb) = a, b
    t = np.union1d(ta, tb)
    t = t[(t >= max(ta[0], tb[0])) & (t <= min(ta[-1], tb[-1]))]
    pa = np.column_stack([np.interp(t, ta, xa[:, 0]), np.interp(t, ta, xa[:, 1])])
    pb = np.column_stack([np.interp(t, tb, xb[:, 0]), np.interp(t, tb, xb[:, 1])])
    return float(np.hypot(*(pa - pb).T).min()) if len(t) else float("nan")


def _airborne_s(track: flightlog.Track, xy: np.ndarray, route: Plan) -> tuple[float, float]:
    """(climb, landing) seconds of ``track`` (``xy`` its ENU positions): from its first sample
    in the air to its departure, and from its arrival at the route's end (both as
    report.analyse finds them) to its last sample in the air."""
    cov = report.Coverage(route)
    for t, (x, y) in zip(track.t_s.tolist(), xy, strict=True):
        cov.update(t, x, y)
    up = track.t_s[track.rel_alt_m > AIRBORNE_M]
    if cov.t_departure is None or cov.t_arrival is None or not len(up):
        return np.nan, np.nan
    return cov.t_departure - float(up[0]), float(up[-1]) - cov.t_arrival


def fly(fleet: Fleet, out: Path) -> FleetFlight:
    """Plan ``fleet``'s scenario with ``mavplan plan`` into ``out``, start one autopilot per
    vehicle at its mission's home, fly them all at once with ``mavplan fly`` (logs in
    ``out/logs``, with each autopilot's own log), and measure every flight."""
    plan_dir, logs = out / "plan", out / "logs"
    args = ["plan", str(fleet.scenario), "-o", str(plan_dir), "--firmware", fleet.firmware]
    if cli.main(args) != 0:
        raise RuntimeError(f"mavplan {' '.join(args)} failed")
    fp = load_fleet_plan(plan_dir / "plan.json")
    missions = [plan_dir / vid / "mission.plan" for vid in fp.ids]
    t0 = time.monotonic()
    with sitl.autopilots(fleet.name, missions, speedup=fleet.speedup) as aps:
        t1 = time.monotonic()
        watchdog = threading.Timer(FLIGHT_TIMEOUT_S, lambda: [ap.stop() for ap in aps])
        watchdog.daemon = True
        watchdog.start()
        try:
            connect = [f"--connect={vid}={ap.url}" for vid, ap in zip(fp.ids, aps, strict=True)]
            rc = cli.main(["fly", "--plan", str(plan_dir / "plan.json"), *connect, "-o", str(logs)])
        finally:
            watchdog.cancel()
        wall = time.monotonic() - t1
        if rc != 0:  # raised here, the harness keeps the autopilots' own logs
            raise RuntimeError(f"mavplan fly of the fleet exited {rc}")
        for vid, ap in zip(fp.ids, aps, strict=True):
            for log in ap.logs():
                shutil.copy(log, logs / f"{vid}{log.suffix}")
    flights, xy, ground = {}, {}, {}
    for vid, route in zip(fp.ids, fp.routes, strict=True):
        track = flightlog.read_flight(logs / f"{vid}.jsonl")
        xy[vid] = report.track_enu(track, route)
        ground[vid] = (np.asarray(track.utc_s, float), xy[vid])
        airborne = _airborne_s(track, xy[vid], route)
        flights[vid] = VehicleFlight(route, report.analyse(track, route), *airborne)
    approaches = {
        (a, b): closest_approach_m(xy[a], xy[b]) for a, b in itertools.combinations(fp.ids, 2)
    }
    simultaneous = {
        (a, b): simultaneous_m(ground[a], ground[b]) for a, b in itertools.combinations(fp.ids, 2)
    }
    planned = min_separation(list(fp.routes), list(fp.ids))
    return FleetFlight(fp, flights, planned, approaches, simultaneous, t1 - t0, wall)
