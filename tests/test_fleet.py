"""Fleets (issue 19): fleet:/sorties: scenarios, the fleet referee, the fleet greedy, the fleet
plan.json and `mavplan plan` on a fleet."""

from __future__ import annotations

import copy
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from mavplan import planning
from mavplan import scenario as S
from mavplan.cli import main
from mavplan.errors import InfeasibleError, InputError, PlannerBugError
from mavplan.planning.fastgreedy import plan_fast_greedy
from mavplan.planning.fleet import (
    FleetPlan,
    finish_fleet,
    layered,
    load_fleet_plan,
    min_separation,
    timed_positions,
)
from mavplan.planning.fleetgreedy import Fleet
from mavplan.planning.windfit import cut_short, fit_fleet
from mavplan.wind import CALM, Wind

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "missions" / "fleet-3.yaml"


def fleet_doc(n: int = 24, seed: int = 4, t_s: float = 140.0) -> dict:
    """Three vehicles over n random sensors in 4 km × 4 km: a and c from the south-west corner
    (c with less time), b from the south-east, each flying to the opposite corner."""
    base = S.random_scenario(n, 4000.0, seed=seed, flight_time_s=t_s).to_dict()
    uav = base.pop("uav")
    b = {**uav, "start_m": [2000.0, -2000.0], "end_m": [-2000.0, 2000.0]}
    c = {**uav, "start_m": [-1970.0, -2000.0], "flight_time_s": t_s - 10}
    return {**base, "fleet": [{"id": "a", **uav}, {"id": "b", **b}, {"id": "c", **c}]}


@pytest.fixture(scope="module")
def fleet_sc() -> S.Scenario:
    return S.from_dict(fleet_doc())


@pytest.fixture(scope="module")
def fleet_plan(fleet_sc) -> FleetPlan:
    return planning.plan(fleet_sc)


# --------------------------------------------------------------------------- scenario


def test_fleet_scenario_parses_and_round_trips(tmp_path, fleet_sc):
    assert fleet_sc.fleet_ids == ["a", "b", "c"]
    assert fleet_sc.uav == fleet_sc.fleet[0].uav
    b = fleet_sc.vehicle_scenario("b")
    assert b.fleet == () and b.uav.start_m == (2000.0, -2000.0)
    assert b.sensors == fleet_sc.sensors
    for suffix in (".yaml", ".json"):
        path = S.save(fleet_sc, tmp_path / f"f{suffix}")
        assert S.load(path) == fleet_sc
    with pytest.raises(InputError, match="no vehicle 'z' in the fleet"):
        fleet_sc.vehicle_scenario("z")


def test_sorties_parse_and_round_trip(tmp_path):
    doc = S.random_scenario(10, 2000.0, seed=1).to_dict()
    sc = S.from_dict({**doc, "sorties": 3})
    assert sc.fleet_ids == ["sortie-1", "sortie-2", "sortie-3"] and sc.sorties == 3
    assert all(v.uav == sc.uav for v in sc.fleet)
    assert sc.to_dict()["sorties"] == 3 and "fleet" not in sc.to_dict()
    assert S.load(S.save(sc, tmp_path / "s.yaml")) == sc


def test_a_single_vehicle_scenario_stays_as_it_is():
    doc = S.random_scenario(10, 2000.0, seed=1).to_dict()
    sc = S.from_dict(doc)
    assert sc.fleet == () and sc.sorties == 0
    assert sc.to_dict() == doc  # no fleet keys written


def _bad(doc: dict, change) -> dict:
    doc = copy.deepcopy(doc)
    change(doc)
    return doc


BAD_FLEETS = [
    (lambda d: d["fleet"].append(dict(d["fleet"][0])), r"fleet\[3\]: duplicate vehicle id 'a'"),
    (lambda d: d["fleet"][1].pop("id"), r"fleet\[1\]: missing key 'id'"),
    (lambda d: d["fleet"][1].update(id=""), r"fleet\[1\].id must be a non-empty string"),
    (lambda d: d["fleet"][1].update(id="../x"), r"fleet\[1\].id must be letters"),
    (lambda d: d.update(fleet=[]), "fleet must be a non-empty list"),
    (lambda d: d.update(uav=d["fleet"][0]), "give uav .* or fleet, not both"),
    (lambda d: d.update(sorties=2), "sorties needs uav"),
    (
        lambda d: d["fleet"][2].update(flight_time_s=60),
        "fleet vehicle 'c': flight_time_s = 60 s is below",
    ),
    (lambda d: d["fleet"][1].update(v_max_m_s=-1), r"fleet\[1\] \(id 'b'\).v_max_m_s must be > 0"),
    (lambda d: d["fleet"][1].update(speed=3), r"fleet\[1\]: unknown key 'speed'"),
    (lambda d: d.pop("fleet"), "missing key 'uav' .* or 'fleet'"),
]


@pytest.mark.parametrize(("change", "message"), BAD_FLEETS)
def test_bad_fleets_are_one_line_input_errors(change, message):
    with pytest.raises(InputError, match=message) as err:
        S.from_dict(_bad(fleet_doc(), change))
    assert "\n" not in str(err.value)


def test_a_vehicle_that_cannot_reach_its_end_is_infeasible_naming_it():
    with pytest.raises(InfeasibleError, match=r"fleet vehicle 'c'.*T_min"):
        S.from_dict(_bad(fleet_doc(), lambda d: d["fleet"][2].update(flight_time_s=60)))


@pytest.mark.parametrize("m", [0, -2, 1.5, True, "3"])
def test_bad_sorties(m):
    doc = S.random_scenario(5, 2000.0, seed=1).to_dict()
    with pytest.raises(InputError, match="sorties must be a whole number of flights >= 1"):
        S.from_dict({**doc, "sorties": m})


def test_bad_fleet_file_exits_2(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    S.save(S.from_dict(fleet_doc()), path)
    text = path.read_text().replace("id: b", "id: a")
    path.write_text(text)
    assert main(["plan", str(path), "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "duplicate vehicle id 'a'" in err and len(err.splitlines()) == 1


# --------------------------------------------------------------------------- the referee


def test_referee_catches_a_sensor_claimed_twice(fleet_sc):
    # each vehicle planned alone: their plans claim some sensors in common
    alone = [plan_fast_greedy(fleet_sc.vehicle_scenario(v)) for v in fleet_sc.fleet_ids]
    claims = [{s for s in p.waypoint_sensors if s} for p in alone]
    assert claims[0] & (claims[1] | claims[2])
    with pytest.raises(PlannerBugError, match=r"claimed by routes 'a' and '[bc]'"):
        finish_fleet(fleet_sc, "greedy", alone, 0.0)


def test_referee_wants_each_route_for_its_vehicle(fleet_sc, fleet_plan):
    routes = list(fleet_plan.routes)
    with pytest.raises(PlannerBugError, match="route 'a' is not planned for vehicle 'a'"):
        finish_fleet(fleet_sc, "greedy", [routes[1], routes[0], routes[2]], 0.0)


def test_loading_a_plan_with_a_double_claim_is_refused(tmp_path):
    doc = S.random_scenario(20, 4000.0, seed=2, flight_time_s=130.0).to_dict()
    f = planning.plan(S.from_dict({**doc, "sorties": 2}))
    saved = f.to_dict()
    saved["routes"][1] = {**saved["routes"][0], "id": "sortie-2"}  # the same flight twice
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(saved))
    with pytest.raises(InputError, match=r"rejects this fleet plan: sensor .* claimed by routes"):
        load_fleet_plan(path)


# --------------------------------------------------------------------------- the fleet greedy


def test_fleet_greedy_never_claims_twice_and_beats_each_vehicle_alone(fleet_sc, fleet_plan):
    claims = [[s for s in r.waypoint_sensors if s] for r in fleet_plan.routes]
    flat = [s for c in claims for s in c]
    assert len(flat) == len(set(flat))
    for vid, route in zip(fleet_plan.ids, fleet_plan.routes, strict=True):
        alone = plan_fast_greedy(fleet_sc.vehicle_scenario(vid))
        assert fleet_plan.weight >= alone.weight
        assert route.length_m <= route.scenario.uav.budget_m * (1 + 1e-9)
    assert fleet_plan.k > max(len(c) for c in claims)  # more than any one route
    kinds = set(fleet_plan.stats["candidate_weights"])
    assert (
        len(kinds) == 2
        and "joint" in kinds
        and kinds - {"joint"}
        <= {
            "sequential-a",
            "sequential-b",
            "sequential-c",
        }
    )


def test_the_joint_greedy_alone_never_claims_twice_and_fills_every_route(fleet_sc):
    joint = Fleet(fleet_sc)
    joint.grow()
    f = finish_fleet(fleet_sc, "greedy", joint.plans(), 0.0)  # the referee passes
    assert all(r.k > 0 for r in f.routes)


def test_sequential_starts_with_the_single_greedy(fleet_sc):
    seq = Fleet(fleet_sc)
    seq.run(1)
    seq.sequential(1)
    plans = seq.plans()
    single = plan_fast_greedy(fleet_sc.vehicle_scenario("b"))
    assert np.array_equal(plans[1].waypoints_m, single.waypoints_m)
    finish_fleet(fleet_sc, "greedy", plans, 0.0)  # the others took none of b's sensors
    assert all(p.k > 0 for p in plans)


def test_two_vehicles_with_tiny_flight_times_get_what_they_can():
    # a flies y = 0 and b flies y = 500, each with 0.1 % to spare: only the disks on their lines
    sensors = [
        {"id": "a1", "x_m": 300.0, "y_m": 0.0},
        {"id": "a2", "x_m": 700.0, "y_m": 5.0},
        {"id": "b1", "x_m": 500.0, "y_m": 500.0},
        {"id": "far", "x_m": 500.0, "y_m": 250.0},
    ]
    veh = {"end_m": [1000.0, 0.0], "v_max_m_s": 10.0, "flight_time_s": 100.1}
    doc = {
        "fleet": [
            {"id": "a", "start_m": [0.0, 0.0], **veh},
            {"id": "b", "start_m": [0.0, 500.0], **veh, "end_m": [1000.0, 500.0]},
        ],
        "defaults": {"radius_m": 20.0},
        "sensors": sensors,
    }
    f = planning.plan(S.from_dict(doc))
    assert [sorted(r.visited) for r in f.routes] == [["a1", "a2"], ["b1"]]
    assert f.k == 3 and "far" not in f.visited


def test_sorties_plan_one_after_another(tmp_path):
    doc = S.random_scenario(30, 4000.0, seed=2, flight_time_s=130.0).to_dict()
    sc = S.from_dict({**doc, "sorties": 3})
    f = planning.plan(sc)
    single = planning.plan(S.from_dict(doc))
    assert f.ids == ("sortie-1", "sortie-2", "sortie-3")
    assert f.k > single.k
    assert {r.scenario.uav.altitude_m for r in f.routes} == {sc.uav.altitude_m}  # no layers
    assert "min_separation_m" not in f.stats  # never in the air together


@pytest.fixture(scope="module")
def turning_sc() -> S.Scenario:
    """fleet-3's first 16 sensors and two of its vehicles, fixed wings: 20 m/s, turn radius
    60 m, T = 120 s."""
    sc = S.load(EXAMPLE)
    uav = {"v_max_m_s": 20.0, "turn_radius_m": 60.0, "flight_time_s": 120.0}
    fleet = tuple(replace(v, uav=replace(v.uav, **uav)) for v in sc.fleet[:2])
    return replace(sc, uav=fleet[0].uav, fleet=fleet, sensors=sc.sensors[:16])


def test_a_turning_fleet_flies_curves_and_beats_its_best_vehicle_alone(turning_sc):
    greedy = planning.plan(turning_sc)
    searched = planning.plan(turning_sc, "search", iterations=10)
    for fleet in (greedy, searched):
        claims = [[s for s in r.pose_sensors if s] for r in fleet.routes]
        assert len({s for c in claims for s in c}) == sum(map(len, claims))
        assert all(r.poses is not None and r.turn_radius_m == 60.0 for r in fleet.routes)
        assert all(r.duration_s <= 120.0 * (1 + 1e-9) for r in fleet.routes)
    alone = max(planning.plan(turning_sc.vehicle_scenario(v)).weight for v in greedy.ids)
    assert greedy.weight >= alone
    assert (searched.weight, -sum(r.duration_s for r in searched.routes)) >= (
        greedy.weight,
        -sum(r.duration_s for r in greedy.routes),
    )


WIND = Wind(5.0, 45.0)


@pytest.fixture(scope="module")
def windy_sc() -> S.Scenario:
    return replace(S.load(EXAMPLE), wind=WIND)


@pytest.mark.parametrize("method", ["greedy", "search"])
def test_a_fleet_in_wind_fits_every_route_in_it_and_beats_its_best_vehicle_alone(windy_sc, method):
    fleet = planning.plan(windy_sc, method, iterations=200, seed=0)
    claims = [[s for s in r.waypoint_sensors if s] for r in fleet.routes]
    assert len({s for c in claims for s in c}) == sum(map(len, claims))
    for vid, r in zip(fleet.ids, fleet.routes, strict=True):
        assert r.scenario == fleet.scenario.vehicle_scenario(vid)
        assert r.scenario.wind == WIND  # refereed in the wind
        assert r.duration_s == pytest.approx(r.scenario.leg_timer().path_time(r.waypoints_m))
        assert r.duration_s <= r.scenario.uav.flight_time_s
    alone = max(planning.plan(windy_sc.vehicle_scenario(v)).weight for v in fleet.ids)
    assert fleet.weight >= alone
    calm = planning.plan(replace(windy_sc, wind=CALM), method, iterations=200, seed=0)
    assert fleet.k < calm.k  # a copter at its airspeed limit gets less done in a 5 m/s wind


def test_fitting_still_air_routes_to_a_wind_keeps_at_least_each_route_cut_short(
    windy_sc,
):
    calm = planning.plan(replace(windy_sc, wind=CALM))
    fitted = fit_fleet(
        windy_sc, [replace(r, scenario=replace(r.scenario, wind=WIND)) for r in calm.routes]
    )
    index = {sid: i for i, sid in enumerate(windy_sc.ids)}
    cut = 0
    for vid, r in zip(calm.ids, calm.routes, strict=True):
        sc = windy_sc.vehicle_scenario(vid)
        seq = [index[s] for s in r.waypoint_sensors[1:-1]]
        cut += len(cut_short(sc, (r.waypoints_m, seq))[1])
        assert fitted[calm.ids.index(vid)].duration_s <= sc.uav.flight_time_s
    own = [{s for s in r.waypoint_sensors if s} for r in fitted]
    assert sum(map(len, own)) == len(set().union(*own)) >= cut


def test_cli_plans_a_fleet_in_wind_and_its_plan_reloads(tmp_path, capsys):
    out = tmp_path / "o"
    args = ["plan", str(EXAMPLE), "-o", str(out), "--wind-speed-m-s", "5", "--wind-from-deg", "45"]
    assert main(args) == 0
    said = capsys.readouterr().out
    assert "wind       5 m/s from 45°: every leg of every route timed in it" in said
    doc = json.loads((out / "plan.json").read_text())
    assert all(r["wind"] == {"speed_m_s": 5.0, "from_deg": 45.0} for r in doc["routes"])
    back = load_fleet_plan(out / "plan.json")  # refereed again, in the wind
    assert [r.duration_s for r in back.routes] == pytest.approx(
        [r["predicted_flight_s"] for r in doc["routes"]]
    )
    assert main([*args[:-4], "--wind-speed-m-s", "12", "--wind-from-deg", "45"]) == 2
    assert "fleet vehicle 'a': wind 12 m/s from 45° is not slower than" in capsys.readouterr().err


def test_margin_plans_smaller_disks_and_judges_the_true_ones(fleet_sc, fleet_plan):
    f = planning.plan(fleet_sc, margin_m=30.0)
    assert f.scenario.sensors == fleet_sc.sensors  # judged against the true disks
    for r in f.routes:
        assert r.stats["margin_m"] == 30.0 and r.stats["k_within_margin"] <= r.k
        inside = [
            np.hypot(*(p - f.scenario.centers[f.scenario.ids.index(s)])) <= 170.0 + 1e-6
            for p, s in zip(r.waypoints_m, r.waypoint_sensors, strict=True)
            if s is not None
        ]
        assert all(inside)  # every waypoint 30 m inside its 200 m disk


# --------------------------------------------------------------------------- layers, separation


def test_layers_put_vehicles_flying_at_once_apart(fleet_sc, fleet_plan):
    assert [r.scenario.uav.altitude_m for r in fleet_plan.routes] == [100.0, 110.0, 120.0]
    own = replace(
        fleet_sc,
        fleet=(
            *fleet_sc.fleet[:2],
            replace(fleet_sc.fleet[2], uav=replace(fleet_sc.fleet[2].uav, altitude_m=70.0)),
        ),
    )
    assert [v.uav.altitude_m for v in layered(own, 15.0).fleet] == [100.0, 115.0, 70.0]
    assert layered(fleet_sc, 0.0) == fleet_sc


def test_min_separation_is_the_least_distance_at_equal_times(fleet_plan):
    gap, pair, at = min_separation(list(fleet_plan.routes), list(fleet_plan.ids))
    longest = max(r.duration_s for r in fleet_plan.routes)
    t = np.linspace(0.0, longest, 20001)
    pos = {v: timed_positions(r, t) for v, r in zip(fleet_plan.ids, fleet_plan.routes, strict=True)}
    sampled = min(
        float(np.hypot(*(pos[a] - pos[b]).T).min()) for a, b in [("a", "b"), ("a", "c"), ("b", "c")]
    )
    # between samples a vehicle moves at most 50 m/s · dt < 0.5 m
    assert gap <= sampled + 1e-9 and sampled - gap < 0.5
    assert gap <= 30.0  # a and c take off 30 m apart
    assert set(pair) <= {"a", "b", "c"} and 0.0 <= at <= longest
    assert fleet_plan.stats["min_separation_m"] == pytest.approx(gap, abs=1e-3)


# --------------------------------------------------------------------------- plan.json, CLI


def test_plan_json_round_trip(tmp_path, fleet_plan):
    path = fleet_plan.save(tmp_path / "plan.json")
    doc = json.loads(path.read_text())
    assert [r["id"] for r in doc["routes"]] == ["a", "b", "c"]
    assert {"waypoints_m", "waypoint_sensors", "visited", "length_m", "duration_s"} <= set(
        doc["routes"][0]
    )
    assert (doc["k"], doc["n"], doc["weight"]) == (fleet_plan.k, 24, fleet_plan.weight)
    again = load_fleet_plan(path).to_dict()
    for route, same in zip(doc["routes"], again["routes"], strict=True):
        # the waypoints are stored to the micrometre: entry distances move by that much
        assert same.pop("entry_distance_m") == pytest.approx(route.pop("entry_distance_m"))
    assert again == doc
    with pytest.raises(InputError, match="a fleet plan, not one vehicle's"):
        planning.load_plan(path)


def test_cli_writes_every_file_and_third_parties_read_them(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["plan", str(EXAMPLE), "-o", str(out), "--firmware", "ardupilot"]) == 0
    text = capsys.readouterr().out
    for vid in "abc":
        assert f"route {vid}" in text
    assert "separation" in text and "total" in text
    assert (out / "plan.json").is_file() and (out / "plan.png").stat().st_size > 10_000
    fleet = load_fleet_plan(out / "plan.json")
    assert fleet.k == 36  # three copters collect all 36 sensors
    from pymavlink import mavwp

    for vid, route in zip(fleet.ids, fleet.routes, strict=True):
        folder = out / vid
        for name in ("mission.plan", "mission.waypoints", "mission.geojson", "mission.kml"):
            assert (folder / name).stat().st_size > 0
        qgc = json.loads((folder / "mission.plan").read_text())
        alts = {i["Altitude"] for i in qgc["mission"]["items"] if i.get("Altitude")}
        assert alts == {route.scenario.uav.altitude_m}
        loader = mavwp.MAVWPLoader()
        assert loader.load(str(folder / "mission.waypoints")) == len(qgc["mission"]["items"]) + 1
        assert {round(loader.wp(k).z, 3) for k in range(1, loader.count())} >= alts
    assert [r.scenario.uav.altitude_m for r in fleet.routes] == [40.0, 50.0, 60.0]


def test_cli_layer_flag(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["plan", str(EXAMPLE), "-o", str(out), "--layer-m", "25", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [v["altitude_m"] for v in doc["scenario_spec"]["fleet"]] == [40.0, 65.0, 90.0]
    assert not any("scenario_spec" in r for r in doc["routes"])  # one copy of the sensors
    single = tmp_path / "one.yaml"
    S.save(S.load(EXAMPLE).vehicle_scenario("a"), single)
    assert main(["plan", str(single), "-o", str(out), "--layer-m", "5"]) == 2
    assert "--layer-m 5 needs a fleet scenario" in capsys.readouterr().err


# --------------------------------------------------------------------------- search


@pytest.fixture(scope="module")
def searched(fleet_sc) -> FleetPlan:
    return planning.plan(fleet_sc, "search", iterations=300, seed=1)


def test_fleet_search_is_never_worse_than_greedy_and_claims_nothing_twice(searched, fleet_plan):
    assert searched.method == "search"
    assert searched.weight >= fleet_plan.weight
    st = searched.stats
    assert st["greedy_weight"] == fleet_plan.weight
    assert st["kept"] in ("search", "greedy") and st["iterations"] == 300
    kept = st["search_weight"] if st["kept"] == "search" else st["greedy_weight"]
    assert searched.weight == kept == max(st["search_weight"], st["greedy_weight"])
    claims = [s for r in searched.routes for s in r.waypoint_sensors if s]
    assert len(claims) == len(set(claims))
    for route in searched.routes:
        assert route.length_m <= route.scenario.uav.budget_m * (1 + 1e-9)


def test_fleet_search_bounded_by_iterations_is_reproduced_by_its_seed(fleet_sc, searched):
    again = planning.plan(fleet_sc, "search", iterations=300, seed=1)
    assert again.to_dict()["routes"] == searched.to_dict()["routes"]


def test_the_orienteering_routes_alone_are_refereed_and_fit(fleet_sc):
    from mavplan.planning.fleetsearch import plan_fleet_search

    routes, stats = plan_fleet_search(fleet_sc, iterations=300, seed=1)
    found = finish_fleet(fleet_sc, "search", routes, 0.0)  # the referee, again
    assert found.weight == max(stats["search_weight"], stats["greedy_weight"])


@pytest.mark.parametrize(
    ("options", "says"),
    [
        ({"method": "strip"}, "a fleet: greedy or search"),
        ({"method": "greedy", "objective": "min-time"}, "min-time needs --method search"),
        ({"method": "search", "iterations": 0}, "--iterations must be a whole number"),
    ],
)
def test_a_fleet_refuses_what_it_cannot_plan(fleet_sc, options, says):
    options = dict(options)
    with pytest.raises(InputError, match=says):
        planning.plan(fleet_sc, options.pop("method"), **options)


def test_cli_plans_a_fleet_by_search(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["plan", str(EXAMPLE), "--method", "search", "--iterations", "200", "-o", str(out)]
    assert main(argv) == 0
    assert "method     search (fleet)" in capsys.readouterr().out
    fleet = load_fleet_plan(out / "plan.json")
    assert fleet.method == "search" and fleet.k == 36
    assert all((out / vid / "mission.plan").is_file() for vid in fleet.ids)
