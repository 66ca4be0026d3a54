"""The paper's own setting flown by a plane: missions/paper-n40.yaml (V_max = 50 m/s, T = 400 s,
r = 200 m) in the built-in ArduPlane, through our MAVSDK code, as in issue 12.

The turn-aware plan (turn radius for 30° of bank at V_max) is flown into every disk it plans;
the polyline plan of the same scenario, whose corners are sharper than the plane can turn, is
not. Judged by the report on the telemetry and by the referee on the vehicle's true track.
"""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import numpy as np
import pytest
from test_flight import entered_ids

from mavplan import geometry, mission, planning
from mavplan.harness import BuiltinFlight, airframe_params, fly_builtin
from mavplan.scenario import DEFAULT_BANK_DEG, load, turn_radius_for_bank
from mavplan.sim.param_tables import ARDUPLANE_JET_TECS
from mavplan.vehicle.speed import fit_to_vehicle, top_speed_m_s

SPEEDUP = 25.0
"""The logger keeps some 75 samples per wall second: at 25 that is 3 per vehicle second, 17 m
apart at 50 m/s, dense enough for the report to judge a curve (at 100 a loaded machine left
gaps of hundreds of metres, whose chords cut inside the turns and missed disks)."""
BANK_DEG = DEFAULT_BANK_DEG
MARGIN_M = 30.0
"""The planning margin: half of it is left to the chords along arcs, half to tracking at 50 m/s."""
SPEED_RTOL = 0.05
TRACKING_RTOL = 0.01
"""How much longer than T the legs may take: a plane's tracking of the chords, its switches
and its pass by qF cost some tenths of a percent (benchmarks/RESULTS.md)."""


@functools.cache
def plans() -> tuple[planning.Plan, planning.Plan]:
    """(polyline, turn-aware) greedy plans of the paper scenario with the margin; the
    turn-aware one for rho = V_max² / (g·tan 30°), about 442 m."""
    sc = load("missions/paper-n40.yaml")
    rho = turn_radius_for_bank(sc.uav.v_max_m_s, BANK_DEG)
    turning = replace(sc, uav=replace(sc.uav, turn_radius_m=rho))
    return (
        planning.plan(sc, "greedy", margin_m=MARGIN_M),
        planning.plan(turning, "greedy", margin_m=MARGIN_M),
    )


def fly_fixedwing(plan: planning.Plan, tmp_path, firmware: str = "ardupilot") -> BuiltinFlight:
    profile = mission.VehicleProfile(firmware, "fixedwing", "loiter", takeoff_pitch_deg=15.0)
    flight = fly_builtin(plan, mission.build(plan, profile), tmp_path, speedup=SPEEDUP)
    assert flight.end == "loitering"
    return flight


def test_the_turn_aware_plan_is_flown_into_every_planned_disk(tmp_path):
    _, plan = plans()
    sc = plan.scenario
    assert plan.turn_radius_m > 2 * sc.sensors[0].radius_m  # turns wider than a disk
    f = fly_fixedwing(plan, tmp_path)

    assert f.report["missed"] == [] and f.report["k_flown"] == f.report["k_planned"] == plan.k
    assert set(plan.visited) <= entered_ids(plan, f.track[:, 1:3])
    # within T plus the take-off (the plan starts on the start pose, at H and V_max), give or
    # take the tracking: the greedy fills V_max·T to within metres
    assert f.flight_s - f.takeoff_s <= sc.uav.flight_time_s * (1 + TRACKING_RTOL)
    assert f.end_miss_m <= MARGIN_M
    # the mission legs, after the take-off, at most V_max + 5 %, in truth and in telemetry
    assert f.top_speed_m_s(takeoff=False) <= sc.uav.v_max_m_s * (1 + SPEED_RTOL)
    assert f.report["max_ground_speed_m_s"] <= sc.uav.v_max_m_s * (1 + SPEED_RTOL)


def test_the_builtin_px4_plane_flies_the_plan_made_for_its_top_speed(tmp_path):
    """PX4's fixed wing tops out at FW_AIRSPD_MAX = 40 m/s: planned as `mavplan demo` plans
    it, the same 20 km at 40 m/s (T = 500 s) turning at the default bank's radius at 40 m/s, it
    enters every planned disk on NPFG's switching, within that T plus the take-off and its own
    cap."""
    sc, note = fit_to_vehicle(load("missions/paper-n40.yaml"), "px4", "fixedwing")
    assert sc.uav.v_max_m_s == top_speed_m_s("px4", "fixedwing") == 40.0
    assert sc.uav.budget_m == 20000.0 and "T = 500 s" in note
    rho = turn_radius_for_bank(40.0, BANK_DEG)
    plan = planning.plan(
        replace(sc, uav=replace(sc.uav, turn_radius_m=rho)), "greedy", margin_m=MARGIN_M
    )
    assert plan.k > plans()[1].k  # tighter turns at 40 m/s: more disks in the same 20 km
    f = fly_fixedwing(plan, tmp_path, "px4")
    assert f.report["missed"] == [] and f.report["k_flown"] == plan.k
    assert set(plan.visited) <= entered_ids(plan, f.track[:, 1:3])
    assert f.flight_s - f.takeoff_s <= sc.uav.flight_time_s * (1 + TRACKING_RTOL)
    assert f.top_speed_m_s(takeoff=False) <= sc.uav.v_max_m_s * (1 + SPEED_RTOL)


def test_the_polyline_plan_of_the_same_scenario_misses_disks(tmp_path):
    """The regression of issue 12: corners sharper than the plane can turn are overshot."""
    plan, _ = plans()
    assert plan.turn_radius_m == 0
    f = fly_fixedwing(plan, tmp_path)
    assert f.report["missed"] and f.report["k_flown"] < f.report["k_planned"]
    assert not set(plan.visited) <= entered_ids(plan, f.track[:, 1:3])
    assert min(f.report["missed_by_m"].values()) > 0


@pytest.mark.parametrize("deviation_m", [1.0, 5.0, 15.0])
def test_mission_points_keep_every_chord_within_the_deviation_of_the_curve(deviation_m):
    _, plan = plans()
    turned = replace(plan, stats={**plan.stats, "margin_m": 2 * deviation_m})
    pts, labels = mission.path_points(turned)
    dense = geometry.sample_curve(plan.curve, math.radians(0.5))
    # every chord midpoint is within the deviation of the curve, every point on it
    mid = 0.5 * (pts[1:] + pts[:-1])
    assert geometry.polyline_distances(dense, mid).max() <= deviation_m + 0.05
    assert geometry.polyline_distances(dense, pts).max() <= 0.05
    # the curve's pose points are mission points, labelled with their sensors
    poses = [(p[:2], s) for p, s in zip(plan.waypoints_m, plan.waypoint_sensors, strict=True) if s]
    for p, sid in poses:
        k = int(np.argmin(np.hypot(*(pts - p).T)))
        assert labels[k] == sid and np.hypot(*(pts[k] - p)) < mission.MIN_SPACING_M
    assert (pts[0] == plan.scenario.start).all() and (pts[-1] == plan.scenario.end).all()


def test_the_builtin_arduplane_flies_the_jets_speeds_with_plane_jets_tecs():
    """At 50 m/s the built-in ArduPlane takes plane-jet.parm's TECS limits (its demand comes
    down at 0.9·g·10/V, not the plane's 0.9·g·2/V = 0.35 m/s²); PX4's flavour has no TECS."""
    polyline, _ = plans()
    for firmware, params in (("ardupilot", ARDUPLANE_JET_TECS), ("px4", {})):
        m = mission.build(polyline, mission.VehicleProfile(firmware, "fixedwing", "loiter"))
        assert airframe_params(polyline, m) == params
