"""Dubins paths against OMPL's DubinsStateSpace (an independent implementation), and curves of
lines and arcs judged exactly by the referee."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from mavplan import geometry
from mavplan.errors import PlannerBugError
from mavplan.geometry import Arc, Line
from mavplan.planning import dubins

ob = pytest.importorskip("ompl.base", reason="OMPL's Python wheel (dev extra) is the oracle")


def ompl_length(start, end, rho: float) -> float:
    space = ob.DubinsStateSpace(rho)
    a, b = space.allocState(), space.allocState()
    for state, (x, y, h) in ((a, start), (b, end)):
        state.setX(x)
        state.setY(y)
        state.setYaw(h)
    return space.distance(a, b)


def random_poses(n: int, seed: int, spread_m: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-spread_m, spread_m, (n, 2)), rng.uniform(-4, 4, n)])


@pytest.mark.parametrize(("rho", "spread_m"), [(1.0, 3.0), (1.0, 20.0), (440.0, 500.0)])
def test_shortest_lengths_equal_ompls(rho, spread_m):
    starts, ends = random_poses(300, 1, spread_m), random_poses(300, 2, spread_m)
    ours = dubins.lengths(starts, ends, rho)
    theirs = [ompl_length(a, b, rho) for a, b in zip(starts, ends, strict=True)]
    np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-9 * rho)
    for k in range(0, 300, 7):
        assert math.isclose(dubins.shortest(starts[k], ends[k], rho).length, ours[k], rel_tol=1e-9)


@pytest.mark.parametrize("seed", range(5))
def test_the_segments_join_up_and_arrive_at_the_end_pose(seed):
    rho = 50.0
    for a, b in zip(random_poses(40, seed, 200.0), random_poses(40, seed + 10, 200.0), strict=True):
        path = dubins.shortest(a, b, rho)
        segs = path.segments()
        assert np.allclose(segs[0].start, a[:2], atol=1e-9)
        for s, t in itertools.pairwise(segs):
            assert np.allclose(s.end, t.start, atol=1e-9)
        last = segs[-1]
        assert np.allclose(last.end, b[:2], atol=1e-7)
        if isinstance(last, Arc):
            heading = last.start_angle + last.sweep + math.copysign(math.pi / 2, last.sweep)
        else:
            heading = math.atan2(last.end[1] - last.start[1], last.end[0] - last.start[0])
        assert math.isclose(math.cos(heading - b[2]), 1.0, abs_tol=1e-9)
        assert math.isclose(geometry.curve_length(segs), path.length, rel_tol=1e-12)


def test_zero_radius_is_the_straight_segment():
    a, b = (0.0, 0.0, 1.0), (30.0, 40.0, -2.0)
    assert dubins.lengths(np.array(a), np.array(b), 0.0) == 50.0
    [line] = dubins.shortest(a, b, 0.0).segments()
    assert line.start == (0.0, 0.0) and np.allclose(line.end, (30.0, 40.0), atol=1e-12)


def test_arc_distances_are_exact_and_ignore_the_rest_of_the_circle():
    quarter = Arc((0.0, 0.0), 10.0, 0.0, math.pi / 2)  # (10, 0) -> (0, 10), turning left
    pts = [(20.0, 0.0), (0.0, 0.0), (-10.0, 0.0), (0.0, -3.0), (7.0, 7.0)]
    d = geometry.arc_distances(quarter, pts)
    np.testing.assert_allclose(
        d, [10.0, 10.0, math.hypot(10, 10), math.hypot(10, 3), 10 - 7 * 2**0.5]
    )


def sampled_first_entries(arc: Arc, centers, radii, n: int = 200_001) -> list[float]:
    """First entries found on a dense sampling of the arc: the independent check."""
    angles = arc.start_angle + arc.sweep * np.linspace(0.0, 1.0, n)
    pts = np.column_stack([np.cos(angles), np.sin(angles)]) * arc.radius + arc.center
    out = []
    for c, r in zip(centers, radii, strict=True):
        inside = np.flatnonzero(np.hypot(*(pts - c).T) <= r)
        out.append(inside[0] / (n - 1) * arc.length if len(inside) else math.inf)
    return out


@pytest.mark.parametrize("sweep", [math.pi / 2, -3 * math.pi / 2, 2 * math.pi])
def test_arc_entries_equal_a_dense_sampling_of_the_arc(sweep):
    arc = Arc((3.0, -2.0), 10.0, 0.4, sweep)
    rng = np.random.default_rng(7)
    centers = rng.uniform(-15, 20, (60, 2))
    radii = rng.uniform(0.5, 6.0, 60)
    order, at = geometry.curve_first_entries([arc], centers, radii, tol_m=0.0)
    sampled = sampled_first_entries(arc, centers, radii)
    assert sorted(order.tolist()) == [i for i, s in enumerate(sampled) if math.isfinite(s)]
    assert 0 < len(order) < 60
    np.testing.assert_allclose(at, [sampled[i] for i in order], atol=arc.length / 1e5)


def test_a_curve_enters_disks_in_order_along_its_lines_and_arcs():
    path = dubins.shortest((0.0, 0.0, 0.0), (0.0, 40.0, math.pi), 10.0)  # out, turn back, home
    centers, radii = [(0.0, 40.0), (60.0, 20.0), (30.0, 0.0)], [1.0, 2.0, 1.0]
    order, at = geometry.curve_first_entries(path.segments(), centers, radii)
    poly = geometry.sample_curve(path.segments(), math.radians(0.01))
    dense_order, dense_at = geometry.first_entries(poly, centers, radii)
    assert order.tolist() == dense_order.tolist()
    np.testing.assert_allclose(at, dense_at, atol=0.01)


def test_sampling_keeps_every_arc_point_within_10_degrees_of_turn():
    path = dubins.shortest((0.0, 0.0, 0.0), (0.0, 5.0, math.pi), 10.0)
    poly = geometry.sample_curve(path.segments())
    headings = np.unwrap(np.arctan2(*np.diff(poly, axis=0).T[::-1]))
    assert np.abs(np.diff(headings)).max() <= math.radians(10) + 1e-9
    assert geometry.path_length(poly) <= path.length
    assert geometry.path_length(poly) > 0.99 * path.length


def test_the_referee_rejects_a_curve_that_misses_a_disk_its_plan_claims():
    segs = dubins.shortest((0.0, 0.0, 0.0), (0.0, 40.0, math.pi), 10.0).segments()
    line = next(s for s in segs if isinstance(s, Line))
    arc = next(s for s in segs if isinstance(s, Arc))
    mid = arc.start_angle + arc.sweep / 2
    on_line = np.add(line.start, line.end) / 2
    inside_turn = np.add(arc.center, 8.5 * np.array([math.cos(mid), math.sin(mid)]))  # 1.5 m in
    length = geometry.curve_length(segs)
    ok = dict(centers=[on_line, inside_turn], radii=[1.0, 1.0], budget_m=length, start=(0, 0))
    ok["end"] = (0, 40)
    geometry.check_curve(segs, [0], **ok)
    with pytest.raises(PlannerBugError, match=r"claimed but not entered \[1\]"):
        geometry.check_curve(segs, [0, 1], **ok)
    with pytest.raises(PlannerBugError, match="exceeds the budget"):
        geometry.check_curve(segs, [0], **{**ok, "budget_m": 0.999 * length})
    with pytest.raises(PlannerBugError, match="starts"):
        geometry.check_curve([segs[0], *segs[2:]], [0], **ok)
