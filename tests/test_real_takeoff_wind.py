"""A plane whose plan starts downwind takes off into the wind and joins q0 on its pose
(mavplan.takeoff), on the real ArduPlane plane-jet and on the built-in ArduPlane.

One flight a side: four sensors eastwards at 50 m/s with 15 m/s from the west, straight behind
the start. The real jet stands where ``sitl/ardupilot.sh --mission`` puts it (the mission's home
and heading), in SITL's wind blowing down to the ground (SIM_WIND_T 1, where a parked plane is
blown along and weathervanes); the built-in blows SITL's default profile. Both must roll into
the wind, hold that course, pass q0 on the start heading and fly the legs at no more than
V_max + 5 % over the ground, entering every planned disk. Stood along the start heading instead,
the real jet reached q0 at 1.25 V_max and looped back (benchmarks/RESULTS.md, wind_jet).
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


def downwind_plan() -> Plan:
    """Four sensors along 6 km eastwards, r = 200 m, V_max 50 m/s, airspeed 25-50 m/s, T =
    200 s, the start heading east (into the 15 m/s from the west's lee), the jet's 30° bank."""
    xy = [(1500.0, 250.0), (3000.0, -250.0), (4500.0, 250.0), (5500.0, -200.0)]
    sc = from_dict(
        {
            "name": "downwind-start",
            "origin": {"lat_deg": -35.363261, "lon_deg": 149.165230, "alt_m": 584.0},
            "uav": {
                "start_m": [0.0, 0.0],
                "end_m": [6500.0, 0.0],
                "v_max_m_s": V_MAX_M_S,
                "flight_time_s": 200.0,
                "altitude_m": 100.0,
                "min_airspeed_m_s": 25.0,
                "max_bank_deg": 30.0,
                "start_heading_deg": START_DEG,
            },
            "defaults": {"radius_m": 200.0},
            "sensors": [{"id": f"s{i}", "x_m": x, "y_m": y} for i, (x, y) in enumerate(xy)],
            "wind": WIND.to_json(),
        }
    )
    return planning.plan(sc, "greedy", margin_m=30.0)


@dataclass
class Flown:
    plan: Plan
    m: mission.Mission
    track: flightlog.Track
    report: dict
    holding_deg: float | None
    """The course ArduPlane said it held ("Holding course"), compass degrees; None: not logged."""


def _holding_course(log: Path) -> float | None:
    mlog = mavutil.mavlink_connection(str(log))
    while (msg := mlog.recv_match(type="MSG")) is not None:
        if found := re.match(r"Holding course (\d+)", msg.Message):
            return int(found.group(1)) / 100.0
    return None


def _fly(side: str, out: Path) -> Flown:
    plan = downwind_plan()
    m = mission.build(plan, PROFILE)
    path = out / "mission.plan"
    formats.write(m, path)
    log = out / "flight.jsonl"
    holding = None
    if side == "sitl":
        parm = out / "wind.parm"
        parm.write_text(
            f"SIM_WIND_SPD {WIND.speed_m_s:g}\nSIM_WIND_DIR {WIND.from_deg:g}\n"
            "SIM_WIND_TURB 0\nSIM_WIND_T 1\n"
        )
        with sitl.autopilot("arduplane-jet", mission=path, speedup=10.0, defaults=[parm]) as ap:
            vehicle.fly(formats.read(path), plan, ap.url, log)
            bins = ap.logs()
            holding = _holding_course(bins[-1]) if bins else None
    else:
        fly_builtin(plan, formats.read(path), out, speedup=50.0, timeout_s=300.0, wind=WIND)
    track = flightlog.read_flight(log)
    xy = report.track_enu(track, plan)
    t_end = report.first_pass_s(track.t_s, xy, plan.scenario.end)
    assert t_end is not None, "never passed qF"
    upto = int(np.searchsorted(track.t_s, t_end)) + 1
    cut = {f.name: getattr(track, f.name) for f in dataclasses.fields(track)}
    cut = {k: v[:upto] for k, v in cut.items() if isinstance(v, np.ndarray)}
    track = dataclasses.replace(track, **cut)
    return Flown(plan, m, track, report.analyse(track, plan), holding)


@pytest.fixture(scope="module", params=["builtin", pytest.param("sitl", marks=pytest.mark.sitl)])
def flown(request, tmp_path_factory) -> Flown:
    if request.param == "sitl":
        sitl.build_dir("arduplane-jet")
    return _fly(request.param, tmp_path_factory.mktemp(f"downwind-{request.param}"))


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
    assert f.track.ground_speed_m_s[legs].max() <= SPEED_CAP * V_MAX_M_S
    assert r["flight_time_s"] <= f.plan.scenario.uav.flight_time_s
