"""The reproduction on a scaled-down setup: files, their columns, and the curves' properties."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from mavplan.experiments import (
    Setup,
    first_time_all,
    greedy_k_versus_t,
    k_versus_r,
    paper_plan,
    paper_scenario,
    random_layouts,
    reproduce,
    time_grid,
)
from mavplan.planning.greedy import greedy_sequence
from mavplan.scenario import random_scenario

TINY = Setup(layouts=2, n_sensors=8, t_step_s=50.0, radii_m=(100.0, 300.0), solver="cvxpy")


def test_reproduce_writes_every_figure_and_csv(tmp_path):
    seen, lines = [], []
    summary = reproduce(
        tmp_path, TINY, progress=lambda f, text: seen.append(f), on_figure=lines.append
    )
    assert [line.split(" written: ")[0] for line in lines] == ["Fig. 2", "Fig. 3(b)", "Fig. 3(a)"]
    assert f"{tmp_path / 'fig3a'}.png and .csv after " in lines[-1]
    for name in ("fig2", "fig3a", "fig3b"):
        assert (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
    assert seen[-1] == 1.0 and seen == sorted(seen)
    assert json.loads((tmp_path / "summary.json").read_text()) == json.loads(json.dumps(summary))

    rows = list(csv.DictReader((tmp_path / "fig3a.csv").open()))
    t = np.array([float(r["T_s"]) for r in rows])
    assert t[0] == pytest.approx(random_scenario(8, 4000, 0).uav.t_min_s, abs=1e-3)
    for m in ("greedy", "strip", "zigzag", "search"):
        k = np.array([int(r[m]) for r in rows])
        mean = np.array([float(r[f"{m}_mean"]) for r in rows])
        assert np.all(np.diff(k) >= 0) and np.all(np.diff(mean) >= 0)
        assert k[-1] == 8 and mean[-1] == 8  # the grid runs until every scheme visits all
    for name in ("fig3a", "fig3b"):
        for r in csv.DictReader((tmp_path / f"{name}.csv").open()):
            assert int(r["search"]) >= int(r["greedy"])
            assert float(r["search_mean"]) >= float(r["greedy_mean"])
    assert [float(r["r_m"]) for r in csv.DictReader((tmp_path / "fig3b.csv").open())] == [100, 300]
    fig2 = list(csv.DictReader((tmp_path / "fig2.csv").open()))
    assert {r["method"] for r in fig2} == {"greedy", "strip", "zigzag"}
    assert set(summary["fig3a_mean"]["greedy_vs_strip"]) == {"greater", "equal", "less"}
    assert summary["fig3a_mean"]["search_vs_greedy"]["less"] == 0

    # the pool's results, placed by layout, are what the same functions give in this process
    one = paper_scenario(TINY)
    fig3b = list(csv.DictReader((tmp_path / "fig3b.csv").open()))
    direct = k_versus_r(one, TINY.radii_m, TINY.t_fig3b_s, TINY.solver, TINY.search_iterations)
    for m, k in direct.items():
        assert [int(r[m]) for r in fig3b] == k.tolist()
    times = [one.uav.t_min_s, *t[1:]]  # the CSV's T_min is rounded
    greedy = greedy_k_versus_t(one, greedy_sequence(one, solver=TINY.solver), times)
    assert [int(r["greedy"]) for r in rows] == greedy.tolist()
    for p in (paper_plan(one, m, TINY.solver) for m in ("greedy", "strip", "zigzag")):
        assert summary["fig2"][p.method] == {"k": p.k, "length_m": round(p.length_m, 3)}


def test_the_search_curve_rises_above_greedy_on_a_paper_layout():
    from mavplan.experiments import greedy_k_versus_t, search_k_versus_t
    from mavplan.planning.greedy import greedy_sequence

    sc = random_scenario(40, 4000, 1, flight_time_s=200.0, radius_m=200.0)
    steps = greedy_sequence(sc, solver="fast")
    times = [160.0, 200.0, 240.0]
    greedy = greedy_k_versus_t(sc, steps, times)
    found = search_k_versus_t(sc, steps, times, 30)
    assert np.all(found >= greedy) and np.any(found > greedy)
    assert np.all(np.diff(found) >= 0)


def test_time_grid_and_first_time_all():
    sc = random_scenario(3, 4000, 0)
    grid = time_grid(sc, 301.0, 50.0)
    assert grid[0] == sc.uav.t_min_s and grid[1:].tolist() == [150, 200, 250, 300, 350]
    assert first_time_all(grid, np.array([1, 2, 3, 3, 3, 3]), 3) == 200
    assert first_time_all(grid, np.array([1, 2, 2, 2, 2, 2]), 3) is None


def test_both_figures_plan_greedy_as_the_papers_algorithm_1():
    # a layout where mavplan's repaired fast greedy collects 3 more than Algorithm 1 at T = 200 s
    setup = Setup(layouts=1, first_seed=3)
    (sc,) = random_layouts(setup)
    k_a = greedy_k_versus_t(sc, greedy_sequence(sc, solver="fast"), [200.0])
    k_b = k_versus_r(sc, [200.0], 200.0, "fast")["greedy"]
    assert k_a.tolist() == k_b.tolist() == [21]
