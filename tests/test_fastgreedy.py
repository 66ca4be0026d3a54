"""The fast greedy (fastgreedy.py) against the reference Algorithm 1 (greedy.py), and the fast
(P4) solver against cvxpy.

The reference runs with the fast (P4) in most cases (it returns the same optimum as cvxpy, to
the tolerance checked below, in a fraction of the time) and with cvxpy on a few. Every plan is
judged by the referee inside ``finish_plan``.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from mavplan.cli import main
from mavplan.errors import InputError
from mavplan.planning import plan
from mavplan.planning.fastgreedy import FastGreedy, d_max, plan_fast_greedy
from mavplan.planning.fastp4 import best_points, lower_bound, shortest_path_through_disks
from mavplan.planning.greedy import plan_greedy
from mavplan.planning.moves import lens_point
from mavplan.planning.order import open_path_order
from mavplan.planning.touring import solve_p4
from mavplan.scenario import Scenario, clustered, load, random_scenario

PAPER = "missions/paper-n40.yaml"


def mixed_radii(sc: Scenario, seed: int) -> Scenario:
    rng = np.random.default_rng(seed)
    radii = rng.uniform(60.0, 450.0, sc.n)
    sensors = tuple(replace(s, radius_m=float(r)) for s, r in zip(sc.sensors, radii, strict=True))
    return replace(sc, sensors=sensors)


def layout(kind: str, seed: int) -> Scenario:
    rng = np.random.default_rng(1000 + seed)
    n, t = int(rng.integers(15, 31)), float(rng.uniform(130.0, 300.0))
    sc = random_scenario(n, 4000, seed, flight_time_s=t, radius_m=float(rng.uniform(100, 300)))
    if kind == "mixed":
        sc = mixed_radii(sc, seed)
    elif kind == "clustered":
        sc = clustered(sc, clusters=4, spread_m=250.0, seed=seed, hub_fraction=0.75)
    return sc


def assert_not_worse(fast, ref) -> None:
    assert fast.k >= ref.k, (fast.k, ref.k, fast.length_m, ref.length_m)
    assert fast.weight >= ref.weight
    assert fast.length_m <= fast.scenario.uav.budget_m * (1 + 1e-9)


# --------------------------------------------------------------------------- greedy


def test_paper_scenario_against_the_cvxpy_reference():
    sc = load(PAPER)
    fast, ref = plan(sc, "greedy"), plan(sc, "greedy", solver="cvxpy")
    assert fast.stats["solver"] == "fast" and ref.stats["solver"] == "cvxpy"
    assert_not_worse(fast, ref)
    assert fast.k == 40  # T = 400 s reaches every node of the paper's layout
    shared = {"solver", "working_set", "p4_length_m"}
    assert shared <= set(fast.stats) and shared <= set(ref.stats)
    assert json.dumps(fast.to_dict())  # plan.json stays serialisable


@pytest.mark.parametrize("t", [150.0, 200.0, 260.0])
def test_paper_layout_at_shorter_flight_times(t):
    sc = load(PAPER).with_overrides(flight_time_s=t)
    assert_not_worse(plan_fast_greedy(sc), plan_greedy(sc, solver="fast"))


@pytest.mark.parametrize("kind", ["uniform", "mixed", "clustered"])
def test_never_fewer_nodes_than_the_reference_on_random_layouts(kind):
    for seed in range(16):
        sc = layout(kind, seed)
        assert_not_worse(plan_fast_greedy(sc), plan_greedy(sc, solver="fast"))


@pytest.mark.parametrize("seed", [3, 4])
def test_against_the_cvxpy_reference_on_random_layouts(seed):
    sc = random_scenario(14, 4000, seed, flight_time_s=200.0)
    assert_not_worse(plan_fast_greedy(sc), plan_greedy(sc, solver="cvxpy"))


def test_certificate_and_determinism():
    sc = layout("mixed", 11)
    a, b = plan_fast_greedy(sc), plan_fast_greedy(sc)
    np.testing.assert_array_equal(a.waypoints_m, b.waypoints_m)
    assert a.visited == b.visited
    # the path is the exact (P4) optimum of its order
    order = [sc.ids.index(s) for s in a.waypoint_sensors[1:-1]]
    _q, best = solve_p4(sc.start, sc.end, sc.centers[order], sc.radii[order], "fast")
    assert a.length_m == pytest.approx(best, rel=1e-7)


def test_budget_limits_and_empty_cases():
    sc = random_scenario(12, 4000, 2)
    t_min = sc.with_overrides(flight_time_s=sc.uav.t_min_s)
    p = plan_fast_greedy(t_min)
    assert p.length_m == pytest.approx(sc.uav.t_min_s * sc.uav.v_max_m_s, rel=1e-9)
    assert plan_fast_greedy(sc.with_overrides(flight_time_s=3000.0)).k == 12
    empty = random_scenario(0, 4000, 0)
    assert plan_fast_greedy(empty).k == 0
    g = FastGreedy(sc)
    assert g.m == 0 and g.length == pytest.approx(float(np.hypot(*(sc.end - sc.start))))


def test_insertion_table_holds_each_candidates_cheapest_insertion():
    """The table carried across rounds (only changed segments recomputed, bounds made exact
    lazily) gives every candidate the least added length over all segments of the path."""
    sc = layout("mixed", 5)
    g = FastGreedy(sc)
    limit = 0.7 * min(sc.uav.budget_m, d_max(sc))  # leaves candidates outside

    def check() -> None:
        p = g.p[: g.npts]
        for u in np.flatnonzero(~g.inside):
            _x, cost = best_points(p[:-1], p[1:], sc.centers[u], np.full(g.npts - 1, sc.radii[u]))
            added = cost - np.linalg.norm(np.diff(p, axis=0), axis=1)
            assert g.best[u] == pytest.approx(added.min(), rel=1e-9, abs=1e-7)

    rounds = 0
    while g.step(limit):
        rounds += 1
        check()
    assert rounds >= 5 and (~g.inside).sum() >= 3
    # a sensor taken out, banned while others go in, then a candidate again
    u = g.drop(3)
    check()
    g.inside[u] = True
    assert g.step(np.inf) and g.step(np.inf)
    g.release(u)
    check()


def test_lens_point_is_the_best_point_of_two_disks():
    rng = np.random.default_rng(4)
    for _ in range(200):
        a, b = rng.uniform(-1000, 1000, (2, 2))
        c1, c2 = rng.uniform(-300, 300, (2, 2))
        r1, r2 = rng.uniform(50, 400, 2)
        x, y, cost = lens_point(*a, *b, *c1, r1, *c2, r2)
        if np.hypot(*(c2 - c1)) > r1 + r2:
            assert cost == np.inf
            continue
        assert np.hypot(x - c1[0], y - c1[1]) <= r1 + 1e-6
        assert np.hypot(x - c2[0], y - c2[1]) <= r2 + 1e-6
        assert cost == pytest.approx(np.hypot(*(a - (x, y))) + np.hypot(*(b - (x, y))))
        # no sampled point of the lens does better
        t = rng.uniform(0, 2 * np.pi, 4000)
        s = r1 * np.sqrt(rng.uniform(0, 1, 4000))
        pts = c1 + np.c_[s * np.cos(t), s * np.sin(t)]
        pts = pts[np.hypot(*(pts - c2).T) <= r2]
        if len(pts):
            lengths = np.hypot(*(pts - a).T) + np.hypot(*(pts - b).T)
            assert cost <= lengths.min() + 1e-6


def test_unknown_solver_is_input_error():
    with pytest.raises(InputError, match="unknown solver 'gurobi'"):
        plan(random_scenario(3, 4000, 0), "greedy", solver="gurobi")


def test_cli_solver_option(tmp_path, capsys):
    path = tmp_path / "sc.json"
    assert main(["scenario", "random", "--sensors", "8", "--seed", "1", "-o", str(path)]) == 0
    ks = {}
    for solver in ("fast", "cvxpy"):
        out = tmp_path / solver
        args = ["plan", str(path), "--solver", solver, "--flight-time", "200", "-o", str(out)]
        assert main([*args, "--margin-m", "0"]) == 0
        doc = json.loads((out / "plan.json").read_text())
        assert doc["stats"]["solver"] == solver
        ks[solver] = doc["k"]
    assert ks["fast"] >= ks["cvxpy"]
    capsys.readouterr()
    assert main(["plan", str(path), "--method", "strip", "--solver", "cvxpy"]) == 2
    assert "--solver cvxpy needs --method greedy" in capsys.readouterr().err


# --------------------------------------------------------------------------- (P4)


def test_fast_p4_agrees_with_cvxpy_on_random_instances():
    rng = np.random.default_rng(21)
    start, end = np.array([-2000.0, -2000.0]), np.array([2000.0, 2000.0])
    for trial in range(12):
        k = int(rng.integers(1, 26))
        c = rng.uniform(-2000, 2000, (k, 2))
        c = c[open_path_order(start, end, c)] if trial % 2 else c  # good and bad orders
        r = rng.uniform(20, 500, k) if trial % 3 else np.full(k, 200.0)
        _q, ref = solve_p4(start, end, c, r, "cvxpy")
        q, length = solve_p4(start, end, c, r, "fast")
        assert np.all(np.linalg.norm(q - c, axis=1) <= r * (1 + 1e-12))
        assert length == pytest.approx(ref, rel=1e-6)


def test_lower_bound_is_below_the_p4_optimum_and_meets_it_there():
    rng = np.random.default_rng(5)
    start, end = np.array([-2000.0, -2000.0]), np.array([2000.0, 2000.0])
    tight = 0
    for _ in range(12):
        k = int(rng.integers(1, 26))
        c = rng.uniform(-2000, 2000, (k, 2))
        r = rng.uniform(20, 500, k)
        q, length = shortest_path_through_disks(start, end, c, r)
        # at any waypoints, in their disks or not (the centres, random points), it is below
        for guess in (c, q + rng.normal(0, 300, q.shape), rng.uniform(-2000, 2000, (k, 2))):
            assert lower_bound(start, end, c, r, guess) <= length * (1 + 1e-12)
        # at the optimum, where no two waypoints meet (there the directions are a guess), it is
        # the optimum
        if np.linalg.norm(np.diff(np.vstack((start, q, end)), axis=0), axis=1).min() > 1.0:
            tight += 1
            assert lower_bound(start, end, c, r, q) == pytest.approx(length, rel=1e-6)
    assert tight >= 4
