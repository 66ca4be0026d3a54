"""A turn-aware plan flown by a real fixed-wing SITL (ArduPlane plane-jet, PX4 SIH airplane),
judged one way for the tests (test_real_fixedwing.py) and the benchmark
(benchmarks/fixedwing_sitl.py).

The flight is split where the plan begins: the take-off phase runs from the start of the roll
until the vehicle has passed the curve's first mission waypoint after q0 (climb-out, level-off
and the join onto the curve); the legs run from there to the arrival at qF. Speeds of the two
are reported apart: the cap V_max + 5 % is a promise about the legs.
"""

from __future__ import annotations

import asyncio
import dataclasses
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import sitl
from mavplan import flightlog, geometry, mission, planning, report, scenario, vehicle
from mavplan.planning.result import Plan
from mavplan.vehicle import flight
from mavplan.vehicle.link import Link
from mavplan.vehicle.speed import set_param
from mavplan.vehicle.upload import upload_and_verify

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "missions" / "paper-n40.yaml"
SPEED_CAP = 1.05
"""Top ground speed allowed on the legs, as a multiple of V_max."""


@dataclass(frozen=True)
class Airframe:
    """A real fixed wing: its harness name, mission profile, SITL speed-up and where to stand
    it: at the mission's home, on the start heading (where its heading can be set, ArduPlane),
    or else at q0."""

    name: str
    profile: mission.VehicleProfile
    speedup: float
    at_home: bool = False


PLANE_JET = Airframe(
    "arduplane-jet",
    mission.VehicleProfile(firmware="ardupilot", vehicle="fixedwing", end_action="loiter"),
    speedup=10.0,
    at_home=True,
)
"""plane-jet climbs to 95 m 450 m after the start of its roll (TKOFF_OPTIONS 1, measured), at
55-56 m/s, overshoots H by 15 m and trades that height for speed for 10 s more: the mission's
home leaves it room for that (mission.LEVEL_OFF_S)."""
PX4_PLANE = Airframe(
    "px4-plane",
    mission.VehicleProfile(firmware="px4", vehicle="fixedwing", end_action="land"),
    speedup=10.0,
)
"""PX4's SIH airplane starts facing north (its heading cannot be set): it climbs out from q0 and
turns onto the curve."""


def paper_plan(v_max_m_s: float, margin_m: float) -> Plan:
    """The paper scenario (missions/paper-n40.yaml) at ``v_max_m_s`` with the fixed-wing default
    turn radius (scenario.DEFAULT_BANK_DEG of bank), planned ``margin_m`` inside the disks."""
    sc = scenario.load(PAPER)
    rho = scenario.turn_radius_for_bank(v_max_m_s, scenario.DEFAULT_BANK_DEG)
    uav = dataclasses.replace(sc.uav, v_max_m_s=v_max_m_s, turn_radius_m=rho)
    return planning.plan(dataclasses.replace(sc, uav=uav), "greedy", margin_m=margin_m)


JET_V_MAX_M_S = 50.0
JET_MARGIN_M = 30.0
"""Planned this far inside the disks: plane-jet strays at most 16 m from the curve of 441 m turns
(NAVL1_PERIOD 12 from sitl/ardupilot/plane-jet.parm; 22 m at the airframe's own 17, beyond the
margin from 19 s: benchmarks/tracking_period.py)."""
PX4_V_M_S = 13.0
"""What PX4's SIH airplane holds: at full throttle it levels off at 13.8-14.3 m/s true airspeed
(measured at 100 m, FW_AIRSPD_TRIM asking for 20), below its FW_AIRSPD_MAX of 20 m/s."""
PX4_MARGIN_M = 10.0
PX4_TURN_RADIUS_M = 80.0
"""The SIH airplane's loiter radius (NAV_LOITER_RAD), wider than the 30 m of a 30° bank at
13 m/s, whose turns the underpowered airframe would fly at full throttle."""


def jet_plan() -> Plan:
    """The paper scenario at JET_V_MAX_M_S, planned JET_MARGIN_M inside the disks."""
    return paper_plan(JET_V_MAX_M_S, JET_MARGIN_M)


def px4_plan():
    """10 sensors in a 1.5 km square, r = 120 m, H = 50 m, at PX4_V_M_S for 250 s (3.25 km),
    turn radius PX4_TURN_RADIUS_M."""
    sc = scenario.random_scenario(
        10, 1500.0, 2, v_max_m_s=PX4_V_M_S, flight_time_s=250.0, radius_m=120.0, altitude_m=50.0
    )
    rho = PX4_TURN_RADIUS_M
    sc = dataclasses.replace(sc, origin=scenario.load(PAPER).origin)
    sc = dataclasses.replace(sc, uav=dataclasses.replace(sc.uav, turn_radius_m=rho))
    return planning.plan(sc, "greedy", margin_m=PX4_MARGIN_M)


@dataclass
class Flight:
    """A flown plan and what was measured (speeds m/s, times s, lengths m)."""

    plan: Plan
    mission: mission.Mission
    result: vehicle.FlightResult
    report: dict
    flight_s: float
    """From the start of the roll to the arrival at qF (its closest pass)."""
    takeoff_s: float
    """From the start of the roll until the legs begin."""
    top_takeoff_m_s: float
    top_legs_m_s: float
    median_legs_m_s: float
    legs_s: float
    """From the start of the legs to the arrival at qF."""
    flown_legs_m: float
    fly_wall_s: float

    def row(self) -> list[object]:
        r = self.report
        return [
            f"{r['k_flown']}/{r['k_planned']}",
            len(r["missed"]),
            f"{self.top_legs_m_s:.1f}",
            f"{self.median_legs_m_s:.1f}",
            f"{self.top_takeoff_m_s:.1f}",
            f"{self.takeoff_s:.1f}",
            f"{self.legs_s:.1f}",
            f"{self.flight_s:.1f}",
            f"{self.plan.scenario.uav.flight_time_s:g}",
            f"{self.fly_wall_s:.0f}",
        ]


HEADER = [
    "K flown/planned",
    "missed",
    "top legs m/s",
    "median legs m/s",
    "top take-off m/s",
    "take-off s",
    "legs s",
    "flight s",
    "T s",
    "wall s",
]


def _home(airframe: Airframe, plan: Plan, m: mission.Mission) -> tuple[float, float, float]:
    if airframe.at_home:
        return m.home_lat_deg, m.home_lon_deg, m.home_alt_m
    lat, lon = plan.scenario.frame().to_geodetic(*np.asarray(plan.scenario.start)[:, None])
    return float(lat[0]), float(lon[0]), m.home_alt_m


def set_params(url: str, params: dict[str, float]) -> None:
    """Set each of ``params`` on the vehicle on ``url`` (a user's own tuning), as a ground
    station would before the flight."""

    async def main() -> None:
        async with Link(url, 30.0) as link:
            for name, value in params.items():
                await set_param(link, name, value)

    asyncio.run(main())


def fly(
    airframe: Airframe, plan: Plan, out: Path, params: dict[str, float] | None = None
) -> Flight:
    """Fly ``plan`` in the real ``airframe`` (SITL from MAVPLAN_SITL_DIR) with vehicle.fly and
    measure it; ``params`` are set on the vehicle first."""
    m = mission.build(plan, airframe.profile)
    plan.save(out / "plan.json")
    home = _home(airframe, plan, m)
    heading = m.start_heading_deg
    with sitl.autopilot(airframe.name, home, speedup=airframe.speedup, heading_deg=heading) as ap:
        if params:
            set_params(ap.url, params)
        t0 = time.monotonic()
        result = vehicle.fly(m, plan, ap.url, out / "flight.jsonl")
        wall = time.monotonic() - t0
        for log in ap.logs():  # the autopilot's own log, kept for a look afterwards
            shutil.copy(log, out)
    track = flightlog.read_flight(out / "flight.jsonl")
    xy = report.track_enu(track, plan)
    first_leg = 1 + next(
        i
        for i, it in enumerate(m.items)
        if it.command == mission.MAV_CMD_NAV_WAYPOINT and it.frame != mission.MAV_FRAME_GLOBAL
    )
    rolling = int(np.flatnonzero(track.ground_speed_m_s > 1.0)[0])
    legs = int(np.flatnonzero(track.item >= first_leg)[0])
    # a plane passes qF rather than stopping on it: its closest approach is the arrival
    arrival = legs + int(np.argmin(np.hypot(*(xy[legs:] - np.asarray(plan.scenario.end)).T)))
    speeds = track.ground_speed_m_s
    # judge the track up to its closest pass of qF once the legs have begun, so a loiter after
    # qF enters no disk whatever the pass distance (report.PASS_RADIUS_M is 50 m)
    columns = {f.name: getattr(track, f.name) for f in dataclasses.fields(track)}
    upto = {k: v[: arrival + 1] for k, v in columns.items() if isinstance(v, np.ndarray)}
    doc = report.analyse(dataclasses.replace(track, **upto), plan)
    return Flight(
        plan=plan,
        mission=m,
        result=result,
        report=doc,
        flight_s=float(track.t_s[arrival] - track.t_s[rolling]),
        takeoff_s=float(track.t_s[legs] - track.t_s[rolling]),
        top_takeoff_m_s=float(speeds[rolling:legs].max()),
        top_legs_m_s=float(speeds[legs : arrival + 1].max()),
        median_legs_m_s=float(np.median(speeds[legs : arrival + 1])),
        legs_s=float(track.t_s[arrival] - track.t_s[legs]),
        flown_legs_m=geometry.path_length(xy[legs : arrival + 1]),
        fly_wall_s=wall,
    )


def px4_landing_missions() -> dict[str, mission.Mission]:
    """px4_plan() as three missions for PX4's mission check: ending in a loiter, landing along
    the 4° glide mavplan builds, and landing along a glide steeper than FW_LND_ANG's 5° (the
    touchdown moved to a fifth of its distance from the last waypoint: about 19°)."""
    plan = px4_plan()
    land = mission.build(plan, PX4_PLANE.profile)
    loiter = mission.build(plan, dataclasses.replace(PX4_PLANE.profile, end_action="loiter"))
    items = list(land.items)
    i = next(k for k, it in enumerate(items) if it.command == mission.MAV_CMD_NAV_LAND)
    prev, touch = items[i - 1], items[i]
    items[i] = dataclasses.replace(
        touch,
        lat_deg=prev.lat_deg + 0.2 * (touch.lat_deg - prev.lat_deg),
        lon_deg=prev.lon_deg + 0.2 * (touch.lon_deg - prev.lon_deg),
    )
    return {"loiter": loiter, "steep": dataclasses.replace(land, items=items), "land": land}


def starts(url: str, missions: dict[str, mission.Mission]) -> dict[str, bool]:
    """Upload each mission as it is (``upload_and_verify``, no parameter changed: PX4's own
    checks apply) to the vehicle on ``url``, arm, start it: whether it started (PX4 denies a
    mission that fails its check), disarming after a refusal. The last one may be left flying."""
    from mavsdk.plugins.mission_raw import MissionRawError

    async def main() -> dict[str, bool]:
        out = {}
        async with Link(url, 30.0) as link:
            for name, m in missions.items():
                await upload_and_verify(link, m)
                await flight.arm(link)
                try:
                    await link.mission_raw.start_mission()
                    out[name] = True
                except MissionRawError:
                    out[name] = False
                    await link.action.disarm()
        return out

    return asyncio.run(main())


LIFTED_NOTE = (
    "PX4 requires a landing in every mission (MIS_TKO_LAND_REQ = 2) and this one ends with "
    "NAV_LOITER_UNLIM: MIS_TKO_LAND_REQ set to 0 (no requirement); plan with --end-action land "
    "for a mission landing"
)
"""What vehicle.upload says when it lifts PX4's landing requirement for a loiter ending."""


def landing_rules(url: str) -> tuple[dict[str, bool], tuple[str, ...], bool]:
    """PX4's landing rules on the plane on ``url``, the same for the built-in and the real one:
    whether the steep and the loiter-ending missions start as they are (``starts``), the notes
    of ``vehicle.upload`` of the loiter-ending one, still the vehicle's refused mission (it
    lifts the landing requirement), and whether that one then starts."""
    missions = px4_landing_missions()
    refused = starts(url, {k: missions[k] for k in ("steep", "loiter")})
    notes = vehicle.upload(missions["loiter"], url).notes
    return refused, notes, starts(url, {"loiter": missions["loiter"]})["loiter"]
