"""The planners for a turn radius ρ > 0 (turning.py) and their compiled Dubins kernels: lengths
against OMPL, a piece of a shortest path is the shortest path between its ends (the property
taking crossed disks in relies on), plans refereed on their exact curve, search never worse
than greedy and reproducible, min-time entering every disk, a tiny ρ about the polyline's K."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mavplan import geometry, planning, scenario
from mavplan.geometry import Arc
from mavplan.planning import dubins, moves, turning


def poses(n: int, seed: int, spread_m: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-spread_m, spread_m, (n, 2)), rng.uniform(-4, 4, n)])


@pytest.mark.parametrize(("rho", "spread_m"), [(1.0, 3.0), (440.0, 500.0)])
def test_compiled_lengths_and_words_equal_ompl_and_the_numpy_form(rho, spread_m):
    ob = pytest.importorskip("ompl.base", reason="OMPL's Python wheel (dev extra) is the oracle")
    space = ob.DubinsStateSpace(rho)
    a_state, b_state = space.allocState(), space.allocState()
    for a, b in zip(poses(200, 3, spread_m), poses(200, 4, spread_m), strict=True):
        for state, (x, y, h) in ((a_state, a), (b_state, b)):
            state.setX(x)
            state.setY(y)
            state.setYaw(h)
        ours = moves.dubins_length(*a, *b, rho)
        assert ours == pytest.approx(space.distance(a_state, b_state), rel=1e-9, abs=1e-9 * rho)
        word, *pieces = moves.dubins_word(*a, *b, rho)
        path = dubins.shortest(tuple(a), tuple(b), rho)
        assert sum(pieces) == pytest.approx(path.length, rel=1e-9)
        assert dubins.WORDS[word] == path.word


def pose_along(segments, s: float) -> tuple[float, float, float]:
    """The pose at distance ``s`` along a curve of lines and arcs (independent of the kernels)."""
    for seg in segments:
        if s <= seg.length or seg is segments[-1]:
            if isinstance(seg, Arc):
                angle = seg.start_angle + math.copysign(s / seg.radius, seg.sweep)
                x, y = seg.point(angle)
                return x, y, angle + math.copysign(math.pi / 2, seg.sweep)
            h = math.atan2(seg.end[1] - seg.start[1], seg.end[0] - seg.start[0])
            return seg.start[0] + s * math.cos(h), seg.start[1] + s * math.sin(h), h
        s -= seg.length
    raise AssertionError("unreachable")


@pytest.mark.parametrize("rho", [1.0, 300.0])
def test_a_piece_of_a_shortest_path_is_the_shortest_path_between_its_ends(rho):
    """Split anywhere, also at piece ends (a pure arc left: no stray 2π loop, no lost word)."""
    for a, b in zip(poses(60, 5, 3 * rho), poses(60, 6, 3 * rho), strict=True):
        path = dubins.shortest(tuple(a), tuple(b), rho)
        segs = path.segments()
        ends = np.cumsum([s.length for s in segs])
        for s in [*np.linspace(0.05, 0.95, 5) * path.length, *ends[:-1]]:
            mid = pose_along(segs, float(s))
            first = moves.dubins_length(*a, *mid, rho)
            second = moves.dubins_length(*mid, *b, rho)
            assert first + second == pytest.approx(path.length, rel=1e-7, abs=1e-7 * rho)
            assert dubins.lengths(np.array(mid), b, rho) == pytest.approx(second, abs=1e-7 * rho)


def paper(rho: float) -> scenario.Scenario:
    sc = scenario.random_scenario(25, 3000.0, seed=11, flight_time_s=250.0)
    return sc.with_overrides(turn_radius_m=rho)


def test_crossed_disks_are_taken_in_without_changing_the_length():
    sc = paper(300.0)
    prob = turning.problem_of(sc)
    rng = np.random.default_rng(2)
    taken = 0
    for _ in range(10):
        tour = turning.grid_tour(prob, rng.choice(sc.n, 5, replace=False).astype(np.int64))
        before, k = tour.length, len(tour.seq)
        turning.absorb(prob, tour)
        assert tour.length == pytest.approx(before, rel=1e-9)
        taken += len(tour.seq) - k
        segs = [s for a, b in zip(tour.poses, tour.poses[1:], strict=False)
                for s in dubins.shortest(tuple(a), tuple(b), prob.rho).segments()]  # fmt: skip
        entered, _ = geometry.curve_first_entries(segs, sc.centers, sc.radii)
        assert set(entered.tolist()) - set(tour.seq.tolist()) <= set(np.flatnonzero(prob.free))
    assert taken > 0


def test_a_removal_saves_at_least_its_fixed_neighbours_saving_and_moves_only_its_reach():
    sc = paper(300.0)
    prob = turning.problem_of(sc)
    tour = turning.grid_tour(prob, np.array([3, 7, 1, 12, 9, 20, 5, 16], np.int64))
    _, _, centers, radii = turning._arrays(prob)
    p, gains = tour.poses, []
    for k in range(len(tour.seq)):

        def removal(reach, k=k):
            return moves.removal(
                p, tour.seq, centers, radii, k, reach, False, 0.8, 1, 20, 8, prob.rho
            )

        fixed, kept = removal(0)
        legs = [
            moves.dubins_length(*p[a], *p[b], prob.rho) for a, b in ((k, k + 1), (k + 1, k + 2))
        ]
        assert fixed == pytest.approx(sum(legs) - moves.dubins_length(*p[k], *p[k + 2], prob.rho))
        np.testing.assert_array_equal(kept, np.delete(p, k + 1, axis=0))
        saved, moved = removal(2)
        assert saved >= fixed - 1e-9 * tour.length
        assert moves.tour_length(moved, prob.rho) == pytest.approx(tour.length - saved, rel=1e-12)
        outside = np.r_[: max(k - 1, 0), k + 4 : len(kept)]  # beyond the two poses either side
        np.testing.assert_array_equal(moved[outside], kept[outside])
        gains.append(saved - fixed)
    assert max(gains) > 0.01 * tour.length  # re-optimising the reach pays somewhere


def test_greedy_loses_few_disks_to_a_margin_on_the_paper_scenario():
    """paper-n40 as a fixed wing at the default bank (rho 442 m): planning 30 m inside the
    200 m disks dropped greedy's K from 38 to 29 when it shrank its first curve (through the
    polyline's order, looping where the smaller disks no longer cut its sharp turns) with
    neighbours fixed only."""
    sc = scenario.load("missions/paper-n40.yaml")
    rho = scenario.turn_radius_for_bank(sc.uav.v_max_m_s, scenario.DEFAULT_BANK_DEG)
    sc = sc.with_overrides(turn_radius_m=rho)
    k0 = planning.plan(sc, "greedy").k
    k30 = planning.plan(sc, "greedy", margin_m=30.0).stats["k_within_margin"]
    assert k0 >= 37 and k30 >= k0 - 2


def test_greedy_and_search_are_refereed_and_search_is_never_worse():
    sc = paper(300.0)
    greedy = planning.plan(sc, "greedy")  # finish_dubins_plan referees the exact curve
    assert greedy.k >= 5 and greedy.length_m <= sc.uav.budget_m * (1 + 1e-9)
    found = planning.plan(sc, "search", greedy=greedy, iterations=30)
    assert found.weight >= greedy.weight
    again = planning.plan(sc, "search", greedy=greedy, iterations=30)
    assert again.visited == found.visited
    np.testing.assert_array_equal(again.poses, found.poses)


def diamond() -> turning.Problem:
    """Chao's set 64 (the diamond) at budget 45, delta 0.5, rho 1: disks small beside the turn
    radius, where the search's sampled DOPN needs fine headings (benchmarks/dopn.py)."""
    c = np.array(
        [(x, y) for x in range(-7, 8) for y in range(-7, 8)
         if abs(x) + abs(y) <= 7 and (x + y) % 2 and abs(y) != 7],
        float,
    )  # fmt: skip
    weights = 3.0 * (np.abs(c[:, 0]) + 7 - np.abs(c[:, 1]))
    return turning.Problem(
        np.array([0.0, -7.0]), np.array([0.0, 7.0]), c, np.full(len(c), 0.5), weights, 45.0, 1.0
    )


def test_the_sampled_dopn_prices_a_tour_near_its_continuous_length():
    """Without the best tour's poses to learn from, the samples alone make the greedy tour's
    sequence at most 5 % longer (3 points × 10 headings made it 13 % longer, so the search priced
    every change far too high and stalled at 906 on set 64)."""
    prob = diamond()
    tour = turning.greedy_tour(prob, np.argsort(np.hypot(*(prob.centers - prob.start).T)))
    sampled = turning.Sampled(prob)
    _, length = moves.sampled_dp(
        sampled.table, sampled.done, sampled.samples, sampled.size, sampled.nodes(tour.seq), 1.0
    )
    assert length <= 1.05 * tour.length


def test_learning_a_tour_updates_every_computed_length_of_its_poses():
    prob = diamond()
    sampled = turning.Sampled(prob)
    first = sampled.nodes(np.arange(0, 20, 2))
    moves.sampled_dp(sampled.table, sampled.done, sampled.samples, sampled.size, first, 1.0)
    sampled.learn(turning.grid_tour(prob, np.arange(1, 20, 3)))  # shares nodes with the first
    size, computed = sampled.size, np.argwhere(sampled.done)
    assert len(computed) == len(first) - 1
    for a, b in computed:
        rows, cols = np.arange(a * size, a * size + size), np.arange(b * size, b * size + size)
        want = [[moves.dubins_length(*sampled.samples[i], *sampled.samples[j], 1.0) for j in cols]
                for i in rows]  # fmt: skip
        np.testing.assert_allclose(sampled.table[np.ix_(rows, cols)], want, rtol=1e-12)


def test_larger_problems_get_fewer_samples_within_the_table_limit():
    sizes = (40, 150, 200, 400, 500)
    samplings = [turning.Sampled.sampling(n) for n in sizes]
    assert samplings == [(8, 12), (4, 12), (4, 8), (4, 4), None]
    for n, (phi, psi) in zip(sizes, samplings[:-1], strict=False):
        assert ((n + 2) * (phi * psi + 1)) ** 2 <= turning.SAMPLE_TABLE_MAX


def test_a_time_limited_search_is_reproduced_by_its_iteration_count():
    prob = diamond()
    start = turning.greedy_tour(prob, np.argsort(np.hypot(*(prob.centers - prob.start).T)))
    # long enough to find better tours on the way, on a busy machine too
    for limit_s in (2.0, 8.0, 32.0):
        timed, stats = turning.search(prob, start, seed=2, time_limit_s=limit_s)
        if len(stats["history"]) > 3:
            break
    assert len(stats["history"]) > 3
    counted, again = turning.search(prob, start, seed=2, iterations=stats["iterations"])
    assert [h[1:] for h in again["history"]] == [h[1:] for h in stats["history"]]
    np.testing.assert_array_equal(counted.poses, timed.poses)


def test_min_time_enters_every_disk_and_sets_t_to_its_duration():
    sc = paper(300.0)
    plan = planning.plan(sc, "search", objective="min-time", iterations=10)
    assert plan.k == sc.n
    assert plan.scenario.uav.flight_time_s == pytest.approx(plan.duration_s)
    assert plan.length_m == pytest.approx(geometry.curve_length(plan.curve))


def test_a_tiny_turn_radius_plans_about_the_polyline_k():
    flat = planning.plan(paper(0.0), "greedy")
    tiny = planning.plan(paper(0.01), "greedy")
    assert tiny.poses is not None and flat.poses is None
    assert tiny.k >= flat.k - 1
