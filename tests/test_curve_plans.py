"""Plans with a turn radius ρ > 0: the scenario keys, the curve a Plan carries, its plan.json
round trip, the referee on the exact curve, the sweeps' turns, and ρ = 0 left as it was."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from mavplan import geometry, planning, scenario
from mavplan.errors import InfeasibleError, InputError, PlannerBugError
from mavplan.planning import dubins
from mavplan.planning.result import finish_dubins_plan, load_plan

RHO = 300.0


def small(rho: float = RHO, **uav) -> scenario.Scenario:
    sc = scenario.random_scenario(8, 2000.0, seed=3, flight_time_s=120.0)
    return (
        sc.with_overrides(turn_radius_m=rho)
        if not uav
        else scenario.from_dict({**sc.to_dict(), "uav": {**sc.to_dict()["uav"], **uav}})
    )


def test_turn_radius_from_bank_and_keys():
    assert scenario.turn_radius_for_bank(50.0, 30.0) == pytest.approx(441.55, abs=0.01)
    doc = small(0.0).to_dict()
    assert "turn_radius_m" not in doc["uav"]  # ρ = 0 scenario files are unchanged
    banked = scenario.from_dict({**doc, "uav": {**doc["uav"], "max_bank_deg": 30}})
    assert banked.uav.turn_radius_m == pytest.approx(441.55, abs=0.01)
    again = scenario.from_dict(banked.to_dict())
    assert again.uav.turn_radius_m == banked.uav.turn_radius_m
    heading = scenario.from_dict({**doc, "uav": {**doc["uav"], "start_heading_deg": 450}})
    assert heading.uav.start_heading_deg == 90.0
    assert heading.uav.start_heading_rad == pytest.approx(0.0)  # east


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ({"turn_radius_m": 100, "max_bank_deg": 30}, "not both"),
        ({"turn_radius_m": -1}, "uav.turn_radius_m"),
        ({"turn_radius_m": "wide"}, "uav.turn_radius_m"),
        ({"max_bank_deg": 90}, "uav.max_bank_deg"),
        ({"max_bank_deg": 0}, "uav.max_bank_deg"),
        ({"start_heading_deg": math.nan}, "uav.start_heading_deg"),
    ],
)
def test_bad_turn_keys_are_named(extra, message):
    doc = small(0.0).to_dict()
    with pytest.raises(InputError, match=message):
        scenario.from_dict({**doc, "uav": {**doc["uav"], **extra}})


def test_a_curve_plan_carries_its_exact_curve_and_round_trips(tmp_path):
    plan = planning.plan(small(), "greedy")
    assert plan.turn_radius_m == RHO and plan.poses is not None and plan.k >= 1
    curve = plan.curve
    assert plan.length_m == pytest.approx(geometry.curve_length(curve))
    assert plan.length_m <= plan.scenario.uav.budget_m * (1 + 1e-9)
    # waypoints_m is the curve sampled at least every 10 degrees of turn, poses among them
    assert len(plan.waypoints_m) >= sum(
        math.ceil(abs(s.sweep) / math.radians(10) - 1e-9)
        for s in curve
        if isinstance(s, geometry.Arc)
    )
    for (x, y, _h), label in zip(plan.poses, plan.pose_sensors, strict=True):
        k = int(np.argmin(np.hypot(*(plan.waypoints_m - [x, y]).T)))
        assert plan.waypoint_sensors[k] == label
    order, _ = geometry.curve_first_entries(curve, plan.scenario.centers, plan.scenario.radii)
    assert plan.visited == tuple(plan.scenario.ids[i] for i in order)
    doc = json.loads(plan.save(tmp_path / "plan.json").read_text())
    assert doc["turn_radius_m"] == RHO and len(doc["poses"]) == len(plan.poses)
    assert {next(iter(s)) for s in doc["curve"]} <= {"line", "arc"}
    back = load_plan(tmp_path / "plan.json")
    assert back.visited == plan.visited and back.length_m == plan.length_m
    np.testing.assert_array_equal(back.poses, plan.poses)


def test_the_referee_rejects_a_curve_that_misses_a_claimed_disk():
    sc = small(turn_radius_m=RHO, flight_time_s=80.0)
    plan = planning.plan(sc, "greedy")
    index = {sid: i for i, sid in enumerate(sc.ids)}
    labels = [None if s is None else index[s] for s in plan.pose_sensors]
    missed = next(i for i in range(sc.n) if sc.ids[i] not in plan.visited)
    with pytest.raises(PlannerBugError, match="claimed but not entered"):
        finish_dubins_plan(sc, "greedy", plan.poses, labels, 0.0, claimed=[*labels[1:-1], missed])
    moved = plan.poses.copy()
    moved[1, :2] = sc.centers[labels[1]] + 1.01 * sc.radii[labels[1]] * np.array([1.0, 0.0])
    with pytest.raises(PlannerBugError, match="outside the disk"):
        finish_dubins_plan(sc, "greedy", moved, labels, 0.0)


def test_the_referee_judges_arcs_not_their_chords():
    """A disk the arc only grazes on its outer side is entered by the curve but not by a chord
    of it: the referee counts it."""
    path = dubins.shortest((0.0, 0.0, 0.0), (0.0, 2 * RHO, math.pi), RHO)
    (arc,) = path.segments()
    apex = np.array(arc.point(arc.start_angle + arc.sweep / 2))
    x, y = apex + 4.9 * (apex - arc.center) / RHO
    doc = small(0.0).to_dict()
    with_disk = scenario.from_dict(
        {
            **doc,
            "sensors": [{"id": "a", "x_m": float(x), "y_m": float(y), "radius_m": 5.0}],
            "uav": {**doc["uav"], "start_m": [0, 0], "end_m": [0, 2 * RHO], "turn_radius_m": RHO},
        }
    )
    poses = np.array([[0.0, 0.0, 0.0], [0.0, 2 * RHO, math.pi]])
    plan = finish_dubins_plan(with_disk, "greedy", poses, [None, None], 0.0)
    assert plan.visited == ("a",)
    assert not len(
        geometry.disks_entered(
            geometry.sample_curve(plan.curve, math.pi), with_disk.centers, with_disk.radii
        )
    )


@pytest.mark.parametrize("method", ["strip", "zigzag"])
def test_sweeps_turn_with_the_radius_at_their_ends(method):
    sc = scenario.random_scenario(30, 3000.0, seed=1, flight_time_s=450.0).with_overrides(
        turn_radius_m=100.0
    )
    plan = planning.plan(sc, method)
    assert plan.poses is not None and plan.length_m <= sc.uav.budget_m * (1 + 1e-9)
    arcs = [s for s in plan.curve if isinstance(s, geometry.Arc)]
    assert arcs and all(s.radius == 100.0 for s in arcs)
    flat = planning.plan(sc.with_overrides(turn_radius_m=0.0), method)
    assert plan.stats["band_height_m"] < flat.stats["band_height_m"]  # the turns cost length


def test_a_fixed_start_heading_is_the_first_pose():
    plan = planning.plan(small(start_heading_deg=0.0, turn_radius_m=RHO), "greedy")
    assert plan.poses[0, 2] == pytest.approx(math.pi / 2)  # north


def test_a_start_heading_that_cannot_reach_the_end_is_infeasible():
    sc = small(start_heading_deg=225.0, turn_radius_m=2000.0, flight_time_s=57.0)
    with pytest.raises(InfeasibleError):
        planning.plan(sc, "strip")


def test_margin_plans_a_curve_against_the_shrunk_disks():
    sc = small()
    plan = planning.plan(sc, "greedy", margin_m=20.0)
    inner = planning.plan(planning.shrink_radii(sc, 20.0), "greedy")
    np.testing.assert_array_equal(plan.poses, inner.poses)
    assert plan.stats["k_within_margin"] == inner.k and set(inner.visited) <= set(plan.visited)


def test_cli_fixedwing_defaults_to_a_30_degree_bank_and_zero_keeps_the_polyline(tmp_path):
    def plan_json(*args: str) -> dict:
        out = tmp_path / "-".join(args).replace("/", "_")
        subprocess.run(
            [sys.executable, "-m", "mavplan.cli", "plan", str(path), "-o", str(out), *args],
            check=True,
            capture_output=True,
        )
        return json.loads((out / "plan.json").read_text())

    path = scenario.save(small(0.0), tmp_path / "s.yaml")
    fw = plan_json("--vehicle", "fixedwing")
    assert fw["turn_radius_m"] == pytest.approx(
        scenario.turn_radius_for_bank(50.0, scenario.DEFAULT_BANK_DEG)
    )
    flat = plan_json("--vehicle", "fixedwing", "--turn-radius-m", "0")
    multi = plan_json()
    assert "poses" not in flat and flat["waypoints_m"] == multi["waypoints_m"]
