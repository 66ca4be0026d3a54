"""Reproduction of the paper's numerical section (Sec. IV): Fig. 2, Fig. 3(a) and Fig. 3(b).

Setup as in the paper: N = 40 sensors uniform in a 4 km × 4 km square, q0 = (−2, −2) km,
qF = (2, 2) km, V_max = 50 m/s; one layout (the bundled ``missions/paper-n40.yaml``) and the
mean over ``layouts`` further random layouts.

- Fig. 2: the three trajectories at T = 400 s (r = 200 m);
- Fig. 3(a): K against T for r = 200 m, from T_min to where every scheme visits all sensors;
- Fig. 3(b): K against r at T = 200 s.

"greedy" is the paper's Algorithm 1 as written (greedy.py, its (P4) by ``Setup.solver``), not
the repaired fast greedy of ``mavplan plan``. Every point is a refereed plan. Greedy's K(T)
curve comes from one run of Algorithm 1 to completion per layout (its choices do not depend on
T); the sweeps are planned per T, each bisection starting from the band of the previous,
smaller T (their length grows with height).
Fig. 3(b) needs a greedy run per radius; it stops as soon as the budget is spent. The layouts
run in a process pool, one worker per CPU.

The fourth curve, ``search`` (beyond the paper), is a fixed number of iterations of the
iterated local search per point, seeded with greedy's plan of that point and warm-started from
its own plan of the previous, smaller T (or r): that plan still fits, so the curve never falls
below greedy and never decreases. Once it visits every sensor the rest of the curve is n.
"""

from __future__ import annotations

import csv
import io
import math
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mavplan.ioutil import write_json_atomic, write_text_atomic
from mavplan.planning import plan
from mavplan.planning.greedy import (
    GreedyStep,
    greedy_sequence,
    plan_from_sequence,
    plan_greedy,
)
from mavplan.planning.result import Plan
from mavplan.scenario import Scenario, random_scenario

Progress = Callable[[float, str], None]
METHODS = ("greedy", "strip", "zigzag")
CURVES = (*METHODS, "search")
PAPER_SEED = 2018
"""Seed of the bundled layout: `mavplan scenario random --seed 2018` is missions/paper-n40.yaml"""


@dataclass(frozen=True)
class Setup:
    """What to reproduce; times in seconds, distances in metres."""

    layouts: int = 20
    first_seed: int = 1
    n_sensors: int = 40
    side_m: float = 4000.0
    v_max_m_s: float = 50.0
    t_fig2_s: float = 400.0
    r_fig3a_m: float = 200.0
    t_step_s: float = 10.0
    t_fig3b_s: float = 200.0
    radii_m: tuple[float, ...] = (25, 50, 75, 100, 150, 200, 250, 300, 400, 500)
    solver: str = "fast"
    """(P4) solver of Algorithm 1: "fast" (certified Clarabel conic form) or "cvxpy"."""
    search_iterations: int = 100
    """Iterations of ``search`` per point of Fig. 3 (0 leaves the search curve out)."""


def paper_scenario(setup: Setup = Setup()) -> Scenario:
    """The bundled layout (identical to missions/paper-n40.yaml for the default setup)."""
    return _layout(setup, PAPER_SEED, "paper-n40")


def _layout(setup: Setup, seed: int, name: str | None = None) -> Scenario:
    return random_scenario(
        setup.n_sensors,
        setup.side_m,
        seed,
        v_max_m_s=setup.v_max_m_s,
        flight_time_s=setup.t_fig2_s,
        radius_m=setup.r_fig3a_m,
        name=name,
    )


def random_layouts(setup: Setup) -> list[Scenario]:
    """The layouts averaged over: seeds first_seed .. first_seed + layouts − 1."""
    return [_layout(setup, setup.first_seed + i) for i in range(setup.layouts)]


def time_grid(scenario: Scenario, t_end_s: float, step_s: float) -> np.ndarray:
    """T_min, then the multiples of ``step_s`` above it up to ``t_end_s`` (s)."""
    t_min = scenario.uav.t_min_s
    first, last = math.floor(t_min / step_s) + 1, math.ceil(t_end_s / step_s)
    return np.concatenate([[t_min], np.arange(first, last + 1) * step_s])


def greedy_k_versus_t(
    scenario: Scenario, steps: list[GreedyStep], times_s: Sequence[float]
) -> np.ndarray:
    """Greedy's K at each flight time (s), read off one completed ``greedy_sequence``."""
    return np.array(
        [
            plan_from_sequence(scenario.with_overrides(flight_time_s=float(t)), steps).k
            for t in times_s
        ]
    )


def search_k_versus_t(
    scenario: Scenario, steps: list[GreedyStep], times_s: Sequence[float], iterations: int
) -> np.ndarray:
    """``search``'s K at each ascending flight time (s): ``iterations`` per time, seeded with
    greedy's plan there and with the search plan of the previous time."""
    ks: list[int] = []
    prev: list[Plan] = []
    for t in times_s:
        sc = scenario.with_overrides(flight_time_s=float(t))
        if ks and ks[-1] == scenario.n:
            ks.append(scenario.n)
            continue
        greedy = plan_from_sequence(sc, steps)
        found = _search(sc, iterations, greedy, prev)
        ks.append(found.k)
        prev = [found]
    return np.array(ks)


def _search(sc: Scenario, iterations: int, greedy: Plan, warm: list[Plan]) -> Plan:
    if greedy.k == sc.n:
        return greedy
    from mavplan.planning.search import plan_search

    return plan_search(sc, iterations=iterations, time_limit_s=1e9, greedy=greedy, warm_start=warm)


def sweep_k_versus_t(scenario: Scenario, method: str, times_s: Sequence[float]) -> np.ndarray:
    """A sweep's K at each ascending flight time (s); each bisection starts from the band that
    fitted the previous time."""
    ks, height = [], 0.0
    for t in times_s:
        p = plan(scenario.with_overrides(flight_time_s=float(t)), method, min_band_height_m=height)
        ks.append(p.k)
        height = p.stats["band_height_m"]
    return np.array(ks)


def covering_time_s(scenario: Scenario, steps: list[GreedyStep]) -> float:
    """A flight time (s) after which every method visits every sensor of the area: greedy once
    its whole sequence fits, the sweeps once their band covers the area."""
    from mavplan.geometry import path_length
    from mavplan.planning.sweep import Band, full_half_height, sweep_path

    band = Band.of(scenario)
    lengths = [s.trajectory.length_m for s in steps] + [
        path_length(sweep_path(band, m, full_half_height(band))) for m in ("strip", "zigzag")
    ]
    return max(lengths) / scenario.uav.v_max_m_s


def first_time_all(times_s: np.ndarray, k: np.ndarray, n: int) -> float | None:
    """The first flight time of the grid from which K = n on (s), or None."""
    short = np.flatnonzero(np.asarray(k) < n)
    if len(short) == 0:
        return float(times_s[0])
    return float(times_s[short[-1] + 1]) if short[-1] + 1 < len(times_s) else None


def paper_plan(scenario: Scenario, method: str, solver: str) -> Plan:
    """A plan by one of the paper's schemes; greedy is Algorithm 1 as written, its (P4) by
    ``solver``."""
    if method == "greedy":
        return plan_greedy(scenario, solver=solver)
    return plan(scenario, method)


def k_versus_r(
    scenario: Scenario,
    radii_m: Sequence[float],
    t_s: float,
    solver: str,
    search_iterations: int = 0,
) -> dict[str, np.ndarray]:
    """K of each method for every ascending sensor radius (m) at flight time ``t_s``; with
    ``search_iterations``, also ``search``, warm-started from its plan for the previous radius
    (whose waypoints lie in the smaller disks)."""
    methods = CURVES if search_iterations else METHODS
    out: dict[str, list[int]] = {m: [] for m in methods}
    prev: list[Plan] = []
    for r in radii_m:
        sc = scenario.with_overrides(flight_time_s=t_s, radius_m=float(r))
        for method in METHODS:
            p = paper_plan(sc, method, solver)
            out[method].append(p.k)
            if method == "greedy" and search_iterations:
                found = _search(sc, search_iterations, p, prev)
                out["search"].append(found.k)
                prev = [found]
    return {m: np.array(k) for m, k in out.items()}


def _k_versus_t(
    scenario: Scenario, steps: list[GreedyStep], times_s: np.ndarray, search_iterations: int
) -> dict[str, np.ndarray]:
    """Fig. 3(a)'s curves of one layout: K of each method at each ascending flight time (s)."""
    curves = {"greedy": greedy_k_versus_t(scenario, steps, times_s)}
    curves.update({m: sweep_k_versus_t(scenario, m, times_s) for m in ("strip", "zigzag")})
    if search_iterations:
        curves["search"] = search_k_versus_t(scenario, steps, times_s, search_iterations)
    return curves


def _csv(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def _curve_csv(xname: str, x: np.ndarray, one: dict, mean: dict) -> str:
    methods = [m for m in CURVES if m in one]
    header = [xname, *methods, *(f"{m}_mean" for m in methods)]
    rows = [
        [f"{xi:g}", *(int(one[m][i]) for m in methods), *(f"{mean[m][i]:.4f}" for m in methods)]
        for i, xi in enumerate(x)
    ]
    return _csv(header, rows)


def _fig2_csv(plans: Sequence[Plan]) -> str:
    rows = [
        [p.method, p.k, f"{p.length_m:.3f}", i, f"{x:.3f}", f"{y:.3f}", p.waypoint_sensors[i] or ""]
        for p in plans
        for i, (x, y) in enumerate(p.waypoints_m)
    ]
    return _csv(["method", "k", "length_m", "vertex", "x_m", "y_m", "sensor"], rows)


def _pair(a: np.ndarray, b: np.ndarray, n: int) -> dict[str, int]:
    """How often a > b, a = b, a < b, over the points where not both visit all n."""
    open_ = ~((a >= n) & (b >= n))
    a, b = a[open_], b[open_]
    return {"greater": int(np.sum(a > b)), "equal": int(np.sum(a == b)), "less": int(np.sum(a < b))}


def compare(x: np.ndarray, curves: dict[str, np.ndarray], n: int) -> dict[str, Any]:
    """How the curves of a figure order (greedy against strip, strip against zig-zag, search
    against greedy) and where the gain of greedy over the better baseline is largest, absolute
    and as a ratio."""
    g, s, z = (np.asarray(curves[m], float) for m in METHODS)
    base = np.maximum(s, z)
    gain = g - base
    ratio = np.where(base > 0, g / np.where(base > 0, base, 1.0), np.nan)
    extra = {}
    if "search" in curves:
        found = np.asarray(curves["search"], float)
        extra = {
            "search_vs_greedy": _pair(found, g, n),
            "search_max_gain": round(float((found - g).max()), 3),
            "x_at_search_max_gain": float(x[int(np.argmax(found - g))]),
        }
    return {
        **extra,
        "greedy_vs_strip": _pair(g, s, n),
        "strip_vs_zigzag": _pair(s, z, n),
        "max_gain": round(float(gain.max()), 3),
        "x_at_max_gain": float(x[int(np.argmax(gain))]),
        "max_ratio": round(float(np.nanmax(ratio)), 3),
        "x_at_max_ratio": float(x[int(np.nanargmax(ratio))]),
    }


def reproduce(
    out_dir: str | Path,
    setup: Setup = Setup(),
    progress: Progress | None = None,
    on_figure: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Compute Fig. 2, 3(a) and 3(b), write their PNG and CSV files and summary.json to
    ``out_dir``, and return the summary. The layouts are planned in a process pool, one worker
    per CPU; every result is placed by layout, so the output does not depend on which worker
    finished first. ``on_figure`` gets one line as each figure's files are written."""
    from mavplan import plots

    t0 = time.perf_counter()
    out = Path(out_dir)
    one, many = paper_scenario(setup), random_layouts(setup)
    layouts = [one, *many]
    units, done = 1 + 3 * len(layouts), 0
    iters = setup.search_iterations
    methods = CURVES if iters else METHODS

    def tick(text: str) -> None:
        nonlocal done
        done += 1
        if progress is not None:
            progress(done / units, text)

    def written(figure: str, name: str) -> None:
        if on_figure is not None:
            took = time.perf_counter() - t0
            on_figure(f"{figure} written: {out / name}.png and .csv after {took:.0f} s")

    with ProcessPoolExecutor() as pool:
        # Fig. 2 first (short); then greedy's sequences, which the K(T) grid waits for; then
        # K versus r; K versus T last, once the grid is known
        fig2_jobs = [pool.submit(paper_plan, one, m, setup.solver) for m in METHODS]
        step_jobs = [pool.submit(greedy_sequence, sc, solver=setup.solver) for sc in layouts]
        r_jobs = [
            pool.submit(k_versus_r, sc, setup.radii_m, setup.t_fig3b_s, setup.solver, iters)
            for sc in layouts
        ]

        # Fig. 2: the three trajectories on the bundled layout at T = 400 s
        fig2 = [job.result() for job in fig2_jobs]
        title2 = f"Fig. 2: trajectories at T = {setup.t_fig2_s:g} s, r = {setup.r_fig3a_m:g} m"
        plots.save_trajectories_figure(fig2, out / "fig2.png", title2)
        write_text_atomic(out / "fig2.csv", _fig2_csv(fig2))
        tick("Fig. 2")
        written("Fig. 2", "fig2")

        # Fig. 3(a): one greedy run to completion per layout gives its whole K(T) curve
        steps = []
        for i, job in enumerate(step_jobs):
            steps.append(job.result())
            tick(f"greedy sequence, layout {i + 1}/{len(layouts)}")
        t_end = max(covering_time_s(sc, st) for sc, st in zip(layouts, steps, strict=True))
        times = time_grid(one, t_end, setup.t_step_s)
        t_jobs = [
            pool.submit(_k_versus_t, sc, st, times, iters)
            for sc, st in zip(layouts, steps, strict=True)
        ]

        n, avg, own = setup.n_sensors, f"mean of {len(many)} random layouts", "bundled layout"
        # Fig. 3(b): K versus r at T = 200 s, a budgeted greedy run per radius
        kb = []
        for i, job in enumerate(r_jobs):
            kb.append(job.result())
            tick(f"K vs r, layout {i + 1}/{len(layouts)}")
        mean_b = {m: np.mean([k[m] for k in kb[1:]], axis=0) for m in methods}
        radii = np.asarray(setup.radii_m, float)
        plots.save_curves_figure(
            radii,
            [(own, kb[0]), (avg, mean_b)],
            out / "fig3b.png",
            "communication range r (m)",
            f"Fig. 3(b): K versus r, T = {setup.t_fig3b_s:g} s",
            n,
        )
        write_text_atomic(out / "fig3b.csv", _curve_csv("r_m", radii, kb[0], mean_b))
        written("Fig. 3(b)", "fig3b")

        ka = []
        for i, job in enumerate(t_jobs):
            ka.append(job.result())
            tick(f"K vs T, layout {i + 1}/{len(layouts)}")
    mean_a = {m: np.mean([k[m] for k in ka[1:]], axis=0) for m in methods}
    plots.save_curves_figure(
        times,
        [(own, ka[0]), (avg, mean_a)],
        out / "fig3a.png",
        "flight time T (s)",
        f"Fig. 3(a): K versus T, r = {setup.r_fig3a_m:g} m",
        n,
    )
    write_text_atomic(out / "fig3a.csv", _curve_csv("T_s", times, ka[0], mean_a))
    written("Fig. 3(a)", "fig3a")

    all_at = {m: [first_time_all(times, k[m], n) for k in ka[1:]] for m in methods}
    summary = {
        "setup": asdict(setup),
        "fig2": {p.method: {"k": p.k, "length_m": round(p.length_m, 3)} for p in fig2},
        "fig3a_bundled": compare(times, ka[0], n),
        "fig3a_mean": compare(times, mean_a, n),
        "fig3b_bundled": compare(radii, kb[0], n),
        "fig3b_mean": compare(radii, mean_b, n),
        "mean_first_time_all_visited_s": {
            m: None if None in v else round(float(np.mean(v)), 1) for m, v in all_at.items()
        },
        "runtime_s": round(time.perf_counter() - t0, 1),
    }
    write_json_atomic(out / "summary.json", summary)
    return summary
