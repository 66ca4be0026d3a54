"""A fleet's min-time plan (issue 19, planning/fleetmintime.py): every sensor collected, the
fewest sorties and the shortest longest flight, and the lower bounds printed beside them:
never above the optimum found by brute force on tiny cases, nor above what the planner flies."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

from mavplan import planning
from mavplan import scenario as S
from mavplan.cli import main
from mavplan.errors import InfeasibleError, InputError
from mavplan.planning.fastp4 import shortest_path_through_disks
from mavplan.planning.fleet import load_fleet_plan
from mavplan.planning.fleetmintime import (
    makespan_lower_bound_s,
    sortie_lower_bound,
    walk_bound_m,
)

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "missions" / "fleet-3.yaml"


def tiny_doc(seed: int, n: int = 5) -> dict:
    """n disks of 40-90 m in 1 km × 600 m between a start and an end 1 km apart."""
    rng = np.random.default_rng(seed)
    sensors = [
        {
            "id": f"s{i}",
            "x_m": float(x),
            "y_m": float(y),
            "radius_m": float(rad),
        }
        for i, (x, y, rad) in enumerate(
            zip(
                rng.uniform(0, 1000, n),
                rng.uniform(-300, 300, n),
                rng.uniform(40, 90, n),
                strict=True,
            )
        )
    ]
    uav = {"start_m": [0.0, 0.0], "end_m": [1000.0, 0.0], "v_max_m_s": 10.0}
    return {"uav": {**uav, "flight_time_s": 120.0}, "sensors": sensors}


def shortest_m(start, end, centers, radii, subset) -> float:
    """The shortest path start → end entering every disk of ``subset`` (m), by every order."""
    if not subset:
        return math.dist(start, end)
    return min(
        shortest_path_through_disks(start, end, centers[list(o)], radii[list(o)])[1]
        for o in itertools.permutations(subset)
    )


def set_partitions(items: list[int]):
    if not items:
        yield []
        return
    first, rest = items[0], items[1:]
    for part in set_partitions(rest):
        for k in range(len(part)):
            yield [*part[:k], [first, *part[k]], *part[k + 1 :]]
        yield [[first], *part]


def brute_force_sorties(sc: S.Scenario) -> tuple[int, float]:
    """The fewest sorties and, with that many, the shortest longest flight (s)."""
    c, r, u = sc.centers, sc.radii, sc.uav
    length = {
        sub: shortest_m(sc.start, sc.end, c, r, sub)
        for k in range(1, sc.n + 1)
        for sub in itertools.combinations(range(sc.n), k)
    }
    best = (math.inf, math.inf)
    for part in set_partitions(list(range(sc.n))):
        longest = max(length[tuple(sorted(b))] for b in part)
        if longest <= u.budget_m * (1 + 1e-9):
            best = min(best, (len(part), longest / u.v_max_m_s))
    return best


@pytest.mark.parametrize("seed", [1, 5, 7])
def test_sortie_bounds_are_below_the_brute_force_optimum_and_the_plan_reaches_it(seed):
    sc = S.from_dict({**tiny_doc(seed), "sorties": 4})
    fewest, makespan = brute_force_sorties(sc.vehicle_scenario("sortie-1"))
    assert fewest >= 2  # one sortie cannot take every disk: the count is a real question
    lower, _ = sortie_lower_bound(sc.vehicle_scenario("sortie-1"))
    assert 1 <= lower <= fewest
    assert makespan_lower_bound_s([sc.vehicle_scenario("sortie-1")] * fewest) <= makespan

    f = planning.plan(sc, "search", objective="min-time", iterations=300)
    st = f.stats
    assert f.k == sc.n and f.scenario.sorties == len(f.routes) == fewest
    assert st["sorties_lower_bound"] == lower and st["sorties_allowed"] == 4
    assert st["makespan_lower_bound_s"] <= makespan * (1 + 1e-9)
    assert st["makespan_s"] >= makespan * (1 - 1e-6)  # no plan beats the optimum
    assert st["makespan_s"] == max(r.duration_s for r in f.routes)
    for route in f.routes:
        assert route.duration_s <= sc.uav.flight_time_s * (1 + 1e-9)


@pytest.mark.parametrize("seed", [4, 5])
def test_makespan_bound_of_vehicles_at_once_is_below_the_brute_force_optimum(seed):
    doc = tiny_doc(seed)
    a = {**doc["uav"], "flight_time_s": 200.0}
    b = {**a, "start_m": [0.0, 250.0], "end_m": [900.0, -250.0], "v_max_m_s": 8.0}
    sc = S.from_dict({"sensors": doc["sensors"], "fleet": [{"id": "a", **a}, {"id": "b", **b}]})
    vehicles = [sc.vehicle_scenario(v) for v in ("a", "b")]
    c, r = sc.centers, sc.radii
    best = math.inf
    for mine in itertools.product((0, 1), repeat=sc.n):
        times = []
        for k, v in enumerate(vehicles):
            sub = tuple(i for i in range(sc.n) if mine[i] == k)
            length = shortest_m(v.start, v.end, c, r, sub)
            times.append(length / v.uav.v_max_m_s if length <= v.uav.budget_m else math.inf)
        best = min(best, max(times))
    assert math.isfinite(best)
    bound = makespan_lower_bound_s(vehicles)
    assert 0 < bound <= best

    f = planning.plan(sc, "search", objective="min-time", iterations=300, layer_m=0)
    assert f.k == sc.n and f.stats["makespan_lower_bound_s"] == bound
    assert f.stats["makespan_s"] >= best * (1 - 1e-6)


def test_the_walk_bound_is_below_the_shortest_path_through_every_disk():
    sc = S.from_dict(tiny_doc(6, n=6))
    best = shortest_m(sc.start, sc.end, sc.centers, sc.radii, tuple(range(sc.n)))
    bound = walk_bound_m([sc.start, sc.end], sc.centers, sc.radii)
    assert 0.5 * best < bound <= best


# --------------------------------------------------------------------------- larger plans


@pytest.fixture(scope="module")
def sortie_plan():
    doc = S.random_scenario(30, 4000.0, seed=2, flight_time_s=170.0).to_dict()
    return planning.plan(S.from_dict({**doc, "sorties": 6}), "search", objective="min-time",
                         iterations=400, seed=1)  # fmt: skip


def test_sorties_collect_every_sensor_in_no_more_than_needed(sortie_plan, tmp_path):
    f, st = sortie_plan, sortie_plan.stats
    assert f.k == 30 and f.method == "search"
    assert st["sorties_lower_bound"] <= f.scenario.sorties == len(f.routes) <= 6
    assert f.ids == tuple(f"sortie-{i + 1}" for i in range(len(f.routes)))
    assert st["makespan_lower_bound_s"] <= st["makespan_s"] <= 170.0
    assert "min_separation_m" not in st  # one after another
    again = load_fleet_plan(f.save(tmp_path / "plan.json"))  # the referee, again
    assert again.k == 30 and again.stats == json.loads(json.dumps(st))


def test_min_time_is_reproduced_by_its_seed_and_iterations(sortie_plan):
    doc = S.random_scenario(30, 4000.0, seed=2, flight_time_s=170.0).to_dict()
    sc = S.from_dict({**doc, "sorties": 6})
    again = planning.plan(sc, "search", objective="min-time", iterations=400, seed=1)
    assert again.to_dict()["routes"] == sortie_plan.to_dict()["routes"]


def test_too_few_sorties_is_a_one_line_error_naming_the_bound(tmp_path, capsys):
    doc = S.random_scenario(30, 4000.0, seed=2, flight_time_s=170.0).to_dict()
    with pytest.raises(InfeasibleError, match=r"1 sorties collect \d+ of the 30 sensors"):
        planning.plan(S.from_dict({**doc, "sorties": 1}), "search", objective="min-time",
                      iterations=200)  # fmt: skip
    path = S.save(S.from_dict({**doc, "sorties": 1}), tmp_path / "one.yaml")
    argv = ["plan", str(path), "--objective", "min-time", "--iterations", "200"]
    assert main([*argv, "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "at least" in err and "lower bound" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "o").exists()  # nothing written


def test_a_sensor_out_of_every_sorties_reach_is_named():
    doc = S.random_scenario(30, 4000.0, seed=2, flight_time_s=130.0).to_dict()
    with pytest.raises(InfeasibleError, match=r"sensor '\d+' is out of reach of a sortie"):
        planning.plan(S.from_dict({**doc, "sorties": 9}), "search", objective="min-time",
                      iterations=100)  # fmt: skip


def test_min_time_needs_method_search():
    sc = S.load(EXAMPLE)
    with pytest.raises(
        InputError, match=r"--objective min-time needs --method search, not 'greedy'"
    ):
        planning.plan(sc, "greedy", objective="min-time")


def test_cli_plans_a_fleet_min_time(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["plan", str(EXAMPLE), "--objective", "min-time", "--iterations", "300", "-o", str(out)]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "min-time   every sensor collected, the longest flight" in text
    assert "lower bound" in text and "reproduces it" in text
    fleet = load_fleet_plan(out / "plan.json")
    assert fleet.k == 36 and fleet.stats["objective"] == "min-time"
    st = fleet.stats
    assert st["makespan_lower_bound_s"] <= st["makespan_s"]
    assert st["makespan_s"] == pytest.approx(max(r.duration_s for r in fleet.routes))
    assert all((out / vid / "mission.plan").is_file() for vid in fleet.ids)


def test_no_sensors_is_one_direct_sortie():
    doc = {**S.random_scenario(3, 2000.0, seed=1).to_dict(), "sensors": [], "sorties": 2}
    f = planning.plan(S.from_dict(doc), "search", objective="min-time", iterations=50)
    assert len(f.routes) == 1 and f.k == 0 and len(f.routes[0].waypoints_m) == 2
    assert f.stats["makespan_lower_bound_s"] <= f.stats["makespan_s"]
