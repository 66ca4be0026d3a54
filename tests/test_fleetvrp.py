"""The fleet engine (planning/fleetvrp.py): PyVRP on the team orienteering problem with
neighbourhoods. Optimum by brute force on a tiny case, budgets and the one-visit rule checked by
lengths computed here, determinism, bad input, and one of Chao's instances."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from benchmarks.fleet_top import load, reward
from mavplan.errors import InputError
from mavplan.planning.fleetvrp import _NEIGHBOURS, _neighbours, disk_points, solve_top

TOP = Path(__file__).resolve().parents[1] / "benchmarks" / "data" / "top"


def _length(start, points, end) -> float:
    path = [tuple(start), *(tuple(p) for p in points), tuple(end)]
    return sum(math.dist(a, b) for a, b in itertools.pairwise(path))


def _brute_force(pts, prizes, start, end, budgets) -> float:
    """Best total prize of two routes start -> end, by every subset and order."""
    n = len(pts)
    shortest = {}
    for k in range(n + 1):
        for sub in itertools.combinations(range(n), k):
            shortest[frozenset(sub)] = min(
                _length(start, [pts[i] for i in order], end)
                for order in itertools.permutations(sub)
            )
    best = 0.0
    for a, la in shortest.items():
        if la > budgets[0]:
            continue
        for b, lb in shortest.items():
            if lb <= budgets[1] and not a & b:
                best = max(best, sum(prizes[i] for i in a | b))
    return best


def _check_routes(routes, groups, starts, ends, budgets):
    seen = []
    for v, route in enumerate(routes):
        for i, p in route:
            assert any(np.array_equal(p, q) for q in groups[i]), "a point not of its group"
        seen += [i for i, _ in route]
        assert _length(starts[v], [p for _, p in route], ends[v]) <= budgets[v] + 1e-9
    assert len(seen) == len(set(seen)), "a sensor visited twice"
    return seen


@pytest.fixture
def tiny():
    rng = np.random.default_rng(7)
    pts = rng.uniform(0, 10, size=(7, 2))
    prizes = rng.integers(1, 10, size=7).astype(float)
    start, end = np.array([0.0, 0.0]), np.array([10.0, 0.0])
    budgets = [16.0, 13.0]
    return pts, prizes, start, end, budgets


def test_tiny_top_finds_the_brute_force_optimum(tiny):
    pts, prizes, start, end, budgets = tiny
    groups = [p[None] for p in pts]
    starts, ends = np.array([start, start]), np.array([end, end])
    routes = solve_top(groups, prizes, starts, ends, budgets, time_limit_s=10, iterations=3000)
    seen = _check_routes(routes, groups, starts, ends, budgets)
    optimum = _brute_force(pts, prizes, start, end, budgets)
    assert 0 < optimum < prizes.sum()  # the budgets bind: not every sensor fits
    assert sum(prizes[i] for i in seen) == optimum


def test_deterministic_for_a_seed(tiny):
    pts, prizes, start, end, budgets = tiny
    groups = [disk_points(p, 1.0) for p in pts]
    starts, ends = np.array([start, [0.0, 3.0]]), np.array([end, end])
    runs = [
        solve_top(groups, prizes, starts, ends, budgets, time_limit_s=30, iterations=400, seed=3)
        for _ in range(2)
    ]
    assert any(runs[0])
    assert [[(i, p.tolist()) for i, p in r] for r in runs[0]] == [
        [(i, p.tolist()) for i, p in r] for r in runs[1]
    ]
    _check_routes(runs[0], groups, starts, ends, budgets)


def test_a_disk_out_of_reach_at_its_centre_is_collected_at_its_edge():
    # centre (5, 4): start -> centre -> end is 12.8 m, over the 11 m budget; the disk's outer
    # ring has the point (5, 0.5), 10.05 m that way.
    groups = [disk_points([5.0, 4.0], 3.5, rings=2, per_ring=8)]
    starts, ends = np.array([[0.0, 0.0]]), np.array([[10.0, 0.0]])
    assert _length(starts[0], [[5.0, 4.0]], ends[0]) > 11.0
    routes = solve_top(groups, [1.0], starts, ends, [11.0], time_limit_s=5, iterations=200)
    assert [i for i, _ in routes[0]] == [0]
    _check_routes(routes, groups, starts, ends, [11.0])


def test_disk_points_lie_in_the_disk():
    pts = disk_points([2.0, -1.0], 4.0, rings=3, per_ring=5)
    assert pts.shape == (1 + 5 * (1 + 2 + 3), 2)
    assert np.all(np.linalg.norm(pts - [2.0, -1.0], axis=1) <= 4.0 + 1e-12)
    assert disk_points([2.0, -1.0], 0.0).tolist() == [[2.0, -1.0]]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"prizes": [1.0]}, "prizes for 2 sensors"),
        ({"budgets_m": [20.0, 20.0]}, "budgets for 1 vehicles"),
        ({"budgets_m": [-1.0]}, "budgets_m must be finite and >= 0"),
        ({"budgets_m": [float("nan")]}, "budgets_m must be finite"),
        ({"prizes": [1.0, float("nan")]}, "prizes must be finite"),
        ({"groups": [np.array([[1.0, np.nan]]), np.array([[2.0, 2.0]])]}, "NaN"),
        ({"groups": [np.zeros((0, 2)), np.array([[2.0, 2.0]])]}, "groups[0]"),
        ({"ends": [[10.0, 0.0], [0.0, 0.0]]}, "expected 1"),
        ({"budgets_m": [5.0]}, "cannot reach its end"),
        ({"time_limit_s": 0.0}, "time_limit_s"),
    ],
)
def test_bad_input_is_an_input_error(kwargs, message):
    args = {
        "groups": [np.array([[1.0, 1.0]]), np.array([[2.0, 2.0]])],
        "prizes": [1.0, 2.0],
        "starts": [[0.0, 0.0]],
        "ends": [[10.0, 0.0]],
        "budgets_m": [20.0],
        "time_limit_s": 1.0,
    } | kwargs
    with pytest.raises(InputError, match=message.replace("[", r"\[").replace("]", r"\]")):
        solve_top(**args)


def test_a_chao_instance_routes_check_out():
    m, tmax, rows = load(TOP / "p7.2.d.txt")
    assert (m, tmax, rows.shape) == (2, 40.0, (102, 3))
    groups = [r[None, :2] for r in rows[1:-1]]
    starts, ends = np.repeat(rows[:1, :2], m, axis=0), np.repeat(rows[-1:, :2], m, axis=0)
    routes = solve_top(
        groups, rows[1:-1, 2], starts, ends, [tmax] * m, time_limit_s=3, iterations=2000
    )
    _check_routes(routes, groups, starts, ends, [tmax] * m)
    got = reward(rows, m, tmax, routes)
    assert got >= 0.95 * 190  # the reference reward of p7.2.d is 190


def test_a_route_exactly_at_its_budget_is_within_it():
    # start -> (3, 4) -> end is 5 + 5 = 10 m, the budget; the other point is 0.001 m too far
    groups = [np.array([[3.0, 4.0]]), np.array([[3.0, -4.0005]])]
    starts, ends = np.array([[0.0, 0.0], [0.0, 0.0]]), np.array([[6.0, 0.0], [6.0, 0.0]])
    routes = solve_top(
        groups, [1.0, 5.0], starts, ends, [10.0, 10.0], time_limit_s=5, iterations=200
    )
    assert sorted(i for r in routes for i, _ in r) == [0]


def test_the_neighbourhood_is_each_points_nearest_outside_its_own_disk():
    rng = np.random.default_rng(3)
    groups = [disk_points(c, 40.0) for c in rng.uniform(0, 1000, size=(30, 2))]
    xy = np.vstack(groups)
    owner = np.repeat(np.arange(len(groups)), [len(g) for g in groups])
    near = _neighbours(xy, owner)
    assert len(near) == len(xy)
    for activity, found in near.items():
        i = activity.idx
        others = np.flatnonzero(owner != owner[i])
        d = np.linalg.norm(xy[others] - xy[i], axis=1)
        idx = [a.idx for a in found]
        assert len(idx) == _NEIGHBOURS and all(a.is_client() for a in found)
        assert owner[idx].tolist().count(owner[i]) == 0
        got = np.linalg.norm(xy[idx] - xy[i], axis=1)
        assert np.all(np.diff(got) >= 0), "nearest first"
        assert np.isclose(got[-1], np.sort(d)[_NEIGHBOURS - 1]), "the nearest, none skipped"
