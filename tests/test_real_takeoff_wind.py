"""A plane whose plan starts downwind takes off into the wind and joins q0 on its pose
(mavplan.takeoff), on the real ArduPlane plane-jet and on the built-in ArduPlane.

One flight a side: four sensors eastwards at 50 m/s with 15 m/s from the west, straight behind
the start. The real jet stands where ``sitl/ardupilot.sh --mission`` puts it (the mission's home
and heading), in SITL's wind blowing down to the ground (SIM_WIND_T 1, where a parked plane is
blown along and weathervanes); the built-in blows SITL's default profile. Both must roll into
the wind, hold that course, pass q0 on the start heading and fly the legs at no more than
V_max + 5 % over the ground, entering every planned disk. Stood along the start heading instead,
the real jet reached q0 at 1.25 V_max and looped back (benchmarks/RESULTS.md, wind_jet).
A second, short flight a side climbs out northwards in 15 m/s from the west (SITL's default
profile on both sides: no wind on the ground, all of it from 60 m): ArduPlane holds the heading
it stood in (verify_takeoff's update_heading_hold steers the yaw), so its track drifts east by
the wind over its airspeed, as the built-in's now does (it used to chase its heading round).
Skipped on the SITL side unless MAVPLAN_SITL_DIR names the builds (tests/sitl.py); about a
minute of wall time for the real jet.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from pymavlink import mavutil

import sitl
from mavplan import flightlog, formats, mission, planning, report, vehicle
from mavplan.harness import fly_builtin
from mavplan.planning.result import Plan
from mavplan.scenario import from_dict
from mavplan.wind import Wind

WIND = Wind(15.0, 270.0)
V_MAX_M_S = 50.0
SPEED_CAP = 1.05
PROFILE = mission.VehicleProfile("ardupilot", "fixedwing", "loiter")
INTO_WIND_DEG = 270.0
START_DEG = 90.0


CROSSWIND = Wind(15.0, 270.0)


def _scenario(start_deg: float, sensors: list, end: list, wind: Wind | None, t_s: float):
    """The jet's scenario at CMAC: V_max 50 m/s, airspeed 25-50 m/s, H 100 m, its 30° bank."""
    return from_dict(
        {
            "name": "takeoff-wind",
            "origin": {"lat_deg": -35.363261, "lon_deg": 149.165230, "alt_m": 584.0},
            "uav": {
                "start_m": [0.0, 0.0],
                "end_m": end,
                "v_max_m_s": V_MAX_M_S,
                "flight_time_s": t_s,
                "altitude_m": 100.0,
                "min_airspeed_m_s": 25.0,
                "max_bank_deg": 30.0,
                "start_heading_deg": start_deg,
            },
            "defaults": {"radius_m": 200.0},
            "sensors": [{"id": f"s{i}", "x_m": x, "y_m": y} for i, (x, y) in enumerate(sensors)],
            **({} if wind is None else {"wind": wind.to_json()}),
        }
    )


def northward_plan() -> Plan:
    """One sensor 2 km north, the end 3 km north, planned for still air (a take-off along the
    start heading, north)."""
    sc = _scenario(0.0, [(0.0, 2000.0)], [0.0, 3000.0], None, 120.0)
    return planning.plan(sc, "greedy", margin_m=30.0)


def downwind_plan() -> Plan:
    """Four sensors along 6 km eastwards, r = 200 m, T = 200 s, the start heading east, in
    WIND, straight behind it."""
    xy = [(1500.0, 250.0), (3000.0, -250.0), (4500.0, 250.0), (5500.0, -200.0)]
    sc = _scenario(START_DEG, xy, [6500.0, 0.0], WIND, 200.0)
    return planning.plan(sc, "greedy", margin_m=30.0)


@dataclass
class Flown:
    plan: Plan
    m: mission.Mission
    track: flightlog.Track
    report: dict
    holding_deg: float | None
    """The course ArduPlane said it held ("Holding course"), compass degrees; None: not logged."""
    passed_qf: bool
    """The track passed within report.PASS_RADIUS_M of qF (it is judged up to there)."""


def _holding_course(log: Path) -> float | None:
    mlog = mavutil.mavlink_connection(str(log))
    while (msg := mlog.recv_match(type="MSG")) is not None:
        if found := re.match(r"Holding course (\d+)", msg.Message):
            return int(found.group(1)) / 100.0
    return None


def _fly(side: str, out: Path, plan: Plan, wind: Wind, ground_wind: bool) -> Flown:
    """Fly ``plan``'s mission on ``side`` in ``wind`` (SITL's: down to the ground with
    ``ground_wind``, SIM_WIND_T 1, else its default profile, the built-in's)."""
    m = mission.build(plan, PROFILE)
    path = out / "mission.plan"
    formats.write(m, path)
    log = out / "flight.jsonl"
    holding = None
    if side == "sitl":
        parm = out / "wind.parm"
        parm.write_text(
            f"SIM_WIND_SPD {wind.speed_m_s:g}\nSIM_WIND_DIR {wind.from_deg:g}\n"
            f"SIM_WIND_TURB 0\nSIM_WIND_T {int(ground_wind)}\n"
        )
        with sitl.autopilot("arduplane-jet", mission=path, speedup=10.0, defaults=[parm]) as ap:
            vehicle.fly(formats.read(path), plan, ap.url, log)
            bins = ap.logs()
            holding = _holding_course(bins[-1]) if bins else None
    else:
        # at a speed-up the log keeps up with (a 25 m climb lasts 2 s)
        fly_builtin(plan, formats.read(path), out, speedup=10.0, timeout_s=300.0, wind=wind)
    track = flightlog.read_flight(log)
    xy = report.track_enu(track, plan)
    # judged up to its closest pass of qF, not the loiter after it (fly's log may end there)
    to_end = np.hypot(*(xy - plan.scenario.end).T)
    closest = int(np.argmin(to_end))
    passed = bool(to_end[closest] <= report.PASS_RADIUS_M)
    if passed:
        cut = {f.name: getattr(track, f.name) for f in dataclasses.fields(track)}
        cut = {k: v[: closest + 1] for k, v in cut.items() if isinstance(v, np.ndarray)}
        track = dataclasses.replace(track, **cut)
    return Flown(plan, m, track, report.analyse(track, plan), holding, passed)


SIDES = ["builtin", pytest.param("sitl", marks=pytest.mark.sitl)]


def _flown_on(request, tmp_path_factory, name: str, plan: Plan, wind: Wind, ground: bool) -> Flown:
    """A module fixture's flight on the side ``request.param`` (the SITL side skipped without
    the builds)."""
    if request.param == "sitl":
        sitl.build_dir("arduplane-jet")
    out = tmp_path_factory.mktemp(f"{name}-{request.param}")
    return _fly(request.param, out, plan, wind, ground)


@pytest.fixture(scope="module", params=SIDES)
def flown(request, tmp_path_factory) -> Flown:
    return _flown_on(request, tmp_path_factory, "downwind", downwind_plan(), WIND, True)


@pytest.fixture(scope="module", params=SIDES)
def across(request, tmp_path_factory) -> Flown:
    return _flown_on(request, tmp_path_factory, "crosswind", northward_plan(), CROSSWIND, False)


def _course_deg(v: np.ndarray) -> float:
    return math.degrees(math.atan2(v[0], v[1])) % 360.0


def _off_deg(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


def test_the_mission_stands_the_plane_into_the_wind(flown):
    assert flown.m.start_heading_deg == pytest.approx(INTO_WIND_DEG, abs=0.01)
    if flown.holding_deg is not None:  # real ArduPlane: the course its GPS showed in the roll
        assert _off_deg(flown.holding_deg, INTO_WIND_DEG) < 5.0


def test_it_rolls_and_climbs_out_into_the_wind(flown):
    f = flown
    xy = report.track_enu(f.track, f.plan)
    home = xy[0]
    up = int(np.flatnonzero(f.track.rel_alt_m > 50.0)[0])
    assert _off_deg(_course_deg(xy[up] - home), INTO_WIND_DEG) < 10.0
    # into 15 m/s it is at 50 m within a few hundred metres of where it stood
    assert np.hypot(*(xy[up] - home)) < 600.0


def test_it_passes_q0_on_the_start_heading_and_enters_every_planned_disk(flown):
    f, r = flown, flown.report
    assert r["missed"] == [] and r["k_flown"] >= f.plan.k > 0
    assert r["takeoff_s"] is not None  # passed within report.PASS_RADIUS_M of q0 after it
    xy = report.track_enu(f.track, f.plan)
    t_q0 = report.first_pass_s(f.track.t_s, xy, f.plan.scenario.start)
    i = int(np.searchsorted(f.track.t_s, t_q0))
    assert _off_deg(_course_deg(xy[i + 2] - xy[i - 2]), START_DEG) < 10.0


def test_the_legs_keep_the_speed_cap_and_t(flown):
    f, r = flown, flown.report
    xy = report.track_enu(f.track, f.plan)
    t_q0 = report.first_pass_s(f.track.t_s, xy, f.plan.scenario.start)
    legs = f.track.t_s >= t_q0
    assert f.passed_qf
    assert f.track.ground_speed_m_s[legs].max() <= SPEED_CAP * V_MAX_M_S
    assert r["flight_time_s"] <= f.plan.scenario.uav.flight_time_s


def test_in_a_crosswind_it_holds_its_heading_and_drifts_with_the_wind(across):
    """From 60 m (all of SITL's wind) to the end of the climb the track runs east of north by
    atan(15 / airspeed), 15-17° at the jet's 50-55 m/s; holding the course it would be 0."""
    f = across
    assert _off_deg(f.m.start_heading_deg, 0.0) < 0.01
    xy = report.track_enu(f.track, f.plan)
    alt = f.track.rel_alt_m
    top = int(np.argmax(alt >= 95.0))
    climb = np.flatnonzero(alt[: top + 1] >= 60.0)
    assert len(climb) >= 3
    course = _course_deg(xy[climb[-1]] - xy[climb[0]])
    ground = float(np.median(f.track.ground_speed_m_s[climb]))
    air = math.sqrt(ground**2 - CROSSWIND.speed_m_s**2)  # heading north, the wind across it
    drift = math.degrees(math.atan2(CROSSWIND.speed_m_s, air))
    assert course == pytest.approx(drift, abs=4.0)
    assert course > 8.0
