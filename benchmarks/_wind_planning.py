"""``benchmarks/wind.py`` sections k and speed: planning only, no autopilot. Section k: K of
plans made for the wind against still-air plans, and against those cut short to fit; section
speed: planning time in wind against still air for the same method."""

from __future__ import annotations

import os
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from benchmarks._results import load_average, table, write_section
from mavplan import geometry
from mavplan.experiments import Setup, paper_scenario, random_layouts
from mavplan.planning import plan
from mavplan.planning.greedy import plan_greedy
from mavplan.planning.result import Plan
from mavplan.scenario import Scenario, random_scenario
from mavplan.wind import LegTimer

T_PAPER_S = 200.0
WIND_SPEEDS_M_S = (5.0, 10.0, 15.0)
WIND_FROM_DEG = (45.0, 135.0, 225.0, 0.0)
"""From q0 = (−2, −2) km towards qF = (2, 2) km the route runs north-east: wind from 45° is a
headwind along it, 225° a tailwind, 135° a crosswind, 0° oblique."""
K_METHODS = ("greedy", "strip", "zigzag")
ALGORITHM_1 = "greedy vs Algorithm 1"
"""Greedy in wind against the still-air Algorithm 1 (``greedy.plan_greedy``), not fast greedy."""
K_GROUPS = ("greedy", ALGORITHM_1, "strip", "zigzag")


# =================================================================== section k

K_NOTE = (
    "`greedy --solver fast` in a wind keeps the best of the fast greedy's still-air plan cut "
    "short (as it is and filled), the same plan reshaped to the wind and, when it does not "
    "fit, its plan for a shorter T' reshaped (windfit.py), so it never collects less than "
    "the still-air plan cut short; against the run before this form (commit f7f4e24: the "
    "best of Algorithm 1 priced in time, the fast greedy fitted to the wind by a 6-probe "
    "secant search and the cut-short plan re-placed by (P4), 4-5x slower) it collects more in "
    "24 of 240 layout-winds and 1 less in 13, where the secant search had found a T' whose "
    "plan fitted with one more sensor (11) or Algorithm 1 priced in time did (2); that run "
    "collected less than the cut-short still-air plan in 1 (layout 2, 15 m/s from 225°: "
    "(P4) had moved the cut plan off a disk it crossed). The sweeps in wind (the same "
    "pattern, bisected on flight time) still lose to the cut-short still-air sweep by up to 4."
)
"""What section k's table showed (its run of 2026-12-22; see RESULTS.md)."""


def cut_short(still: Plan, timer: LegTimer, t_s: float) -> tuple[np.ndarray, float]:
    """``still``'s waypoints cut short to fit ``t_s`` in ``timer``'s wind: the longest prefix
    of them, then straight to the end, whose flight time is within ``t_s``; (polyline m, its
    flight time s). The whole plan when it fits."""
    wp = still.waypoints_m
    end = still.scenario.end
    if timer.path_time(wp) <= t_s:
        return wp, timer.path_time(wp)
    for i in range(len(wp) - 1, 0, -1):
        points = np.vstack([wp[:i], end])
        t = timer.path_time(points)
        if t <= t_s:
            return points, t
    raise AssertionError("the straight line from start to end does not fit T")  # validated


def k_of(polyline: np.ndarray, sc: Scenario) -> int:
    """Disks the polyline enters (``geometry.first_entries``)."""
    return len(geometry.first_entries(polyline, sc.centers, sc.radii)[0])


@dataclass(frozen=True)
class KRow:
    """One layout, one method, one wind (speed 0: still air)."""

    layout: int
    method: str
    speed_m_s: float
    from_deg: float
    k_still: int
    k_wind: int
    k_cut: int
    still_in_wind_s: float
    """The whole still-air plan's flight time in this wind, s."""
    wind_predicted_s: float
    plan_s: float


def _still_plans(sc: Scenario) -> dict[str, Plan]:
    """Each K row group's still-air plan: the method's own, and for ``algorithm 1`` the paper's
    Algorithm 1 as written with (P4) by Clarabel, which greedy prices in time in a wind."""
    plans = {m: plan(sc, m, margin_m=0) for m in K_METHODS}
    plans[ALGORITHM_1] = plan_greedy(sc, solver="fast")
    return plans


def _k_layout(args: tuple[int, Scenario]) -> list[KRow]:
    index, sc = args
    still = _still_plans(sc)
    rows = [
        KRow(index, label, 0.0, 0.0, p.k, p.k, p.k, p.duration_s, p.duration_s, p.runtime_s)
        for label, p in still.items()
    ]
    for speed in WIND_SPEEDS_M_S:
        for from_deg in WIND_FROM_DEG:
            sw = sc.with_overrides(wind_speed_m_s=speed, wind_from_deg=from_deg)
            timer = sw.leg_timer()
            windy = {}
            for method in K_METHODS:
                t0 = time.perf_counter()
                windy[method] = (plan(sw, method, margin_m=0), time.perf_counter() - t0)
            windy[ALGORITHM_1] = windy["greedy"]
            for label, p0 in still.items():
                pw, wall = windy[label]
                cut, _ = cut_short(p0, timer, sc.uav.flight_time_s)
                rows.append(
                    KRow(index, label, speed, from_deg, p0.k, pw.k, k_of(cut, sc),
                         timer.path_time(p0.waypoints_m), pw.duration_s, wall)
                )  # fmt: skip
    return rows


def section_k(layouts: int, workers: int) -> None:
    """Section k: RESULTS.md's ``wind_k``, ``layouts`` random layouts planned in ``workers``
    processes."""
    scs = [
        sc.with_overrides(flight_time_s=T_PAPER_S) for sc in random_layouts(Setup(layouts=layouts))
    ]
    load_before = os.getloadavg()[0]
    rows: list[KRow] = []
    with ProcessPoolExecutor(workers) as pool:
        for done in pool.map(_k_layout, enumerate(scs, 1)):
            rows += done
            for r in done:
                print(r, flush=True)
    out = []
    worst_all = []
    for method in K_GROUPS:
        mine = [r for r in rows if r.method == method]
        winds = sorted({(r.speed_m_s, r.from_deg) for r in mine})
        for speed, from_deg in winds:
            rs = [r for r in mine if (r.speed_m_s, r.from_deg) == (speed, from_deg)]
            diff = [r.k_wind - r.k_cut for r in rs]
            worst_all += [(r, d) for r, d in zip(rs, diff, strict=True) if d < 0]
            over = [r.still_in_wind_s / T_PAPER_S for r in rs]
            out.append(
                [
                    method,
                    "calm" if speed == 0 else f"{speed:g} from {from_deg:g}°",
                    f"{statistics.mean(r.k_still for r in rs):.2f}",
                    f"{statistics.mean(r.k_wind for r in rs):.2f}",
                    f"{statistics.mean(r.k_cut for r in rs):.2f}",
                    f"{min(diff):+d} / {statistics.mean(diff):+.2f} / {max(diff):+d}",
                    sum(d < 0 for d in diff),
                    f"{statistics.mean(over):.3f} / {max(over):.3f}",
                    f"{max(r.wind_predicted_s for r in rs):.1f}",
                ]
            )
    header = [
        "method",
        "wind (m/s from)",
        "K still air",
        "K wind-aware",
        "K still-air plan cut short",
        "wind-aware − cut short: min / mean / max",
        "layouts wind-aware < cut short",
        "still-air plan's time in the wind / T: mean / max",
        "wind-aware predicted s: max",
    ]
    verdicts = []
    for method in K_GROUPS:
        losses = [(r, d) for r, d in worst_all if r.method == method]
        cases = sum(1 for r in rows if r.method == method and r.speed_m_s > 0)
        if not losses:
            verdicts.append(f"{method}: never less, {cases} layout-winds")
            continue
        r, d = min(losses, key=lambda rd: rd[1])
        verdicts.append(
            f"{method}: less in {len(losses)} of {cases} layout-winds (worst {d:+d}: layout "
            f"{r.layout}, {r.speed_m_s:g} m/s from {r.from_deg:g}°)"
        )
    verdict = "Wind-aware against cut short: " + "; ".join(verdicts) + "."
    body = "\n\n".join(
        [
            "## Wind: K on the paper setup (`benchmarks/wind.py --sections k`)",
            f"{layouts} random layouts of the paper setup (`mavplan.experiments`, seeds 1-"
            f"{layouts}: N = 40 in 4 km × 4 km, r = 200 m, V_max = 50 m/s, T = {T_PAPER_S:g} s, "
            "airspeed up to V_max), planned with `margin_m = 0`. *Cut short*: the longest prefix "
            "of the still-air plan's waypoints, then straight to qF, whose flight time in the wind "
            "(`LegTimer.path_time`) fits T; its K is the disks it enters "
            "(`geometry.first_entries`). K columns are means over the layouts; the "
            "route runs north-east, so wind from 45° is a headwind along it and 225° a tailwind. "
            f"*{ALGORITHM_1}*: the same wind-aware greedy plans against the still-air plans of "
            "the paper's Algorithm 1 as written (`greedy.plan_greedy`), which greedy prices in "
            "time in a wind; in still air `mavplan plan` runs the repaired fast greedy instead.",
            table(header, out),
            verdict + f" Planned in {workers} processes; {load_average(load_before)}.",
            K_NOTE,
        ]
    )
    print(f"wrote {write_section('wind_k', body)}")


# =================================================================== section speed

SPEED_NOTE = (
    "Issue 18's target, planning time in wind within 2x of still air for the same method, "
    "holds for `greedy --solver fast`: 1.9x against a headwind, where it runs the fast "
    "greedy twice (its still-air plan, and its plan for the shorter T' the wind leaves), "
    "about 1.04x with the tailwind, where the still-air plan fits and is only reshaped "
    "(before this form, with Algorithm 1 priced in time and a 6-probe secant search, "
    "10-14x); the headwind cases are close to the limit, a third fast greedy run would "
    "break it. It holds for the sweeps (about 1.05x), for Algorithm 1 with Clarabel's (P4) "
    "(0.8-1.1x: fewer sensors fit in a wind, so it runs fewer rounds) and for the cvxpy "
    "reference (0.84-1.04x; 4-5x at commit 286b8ec, which built and compiled cvxpy's (P4) "
    "anew for each of a plan's 200 or so (P4) in a wind, 80 % of its time, where it is "
    "now compiled once per K and wind, as in still air). The table's runs follow a warm-up; "
    "a plan in a fresh process also compiles (P4) once for each K it reaches, in still air "
    "as in a wind (measured apart, n20 with --solver cvxpy: 0.62 s of CPU calm, 0.57-0.73 s "
    "in the three winds). Timed on a shared machine (load average above): the ratios matter "
    "more than the seconds."
)
"""What section speed's table showed (its run of 2026-12-22)."""


REPEAT_BUDGET_S = 2.0
"""Repeat a timed plan while the runs so far took less than this, seconds (planner_speed's rule)."""


def _timed(scs: list[Scenario], run, repeats: int) -> list[tuple[float, float, int]]:
    """For each scenario: the median wall time and median CPU time of this process (s) of up to
    ``repeats`` runs of ``run(sc)``, and the K it plans. The scenarios take turns, one run each
    per round, so that a change of load on a shared machine hits them alike; rounds start while
    the runs so far took under REPEAT_BUDGET_S of wall time per scenario."""
    walls: list[list[float]] = [[] for _ in scs]
    cpus: list[list[float]] = [[] for _ in scs]
    ks = [0] * len(scs)
    while len(walls[0]) < repeats and sum(map(sum, walls)) < REPEAT_BUDGET_S * len(scs):
        for i, sc in enumerate(scs):
            t0, c0 = time.perf_counter(), time.process_time()
            ks[i] = run(sc).k
            walls[i].append(time.perf_counter() - t0)
            cpus[i].append(time.process_time() - c0)
    return [
        (statistics.median(w), statistics.median(c), k)
        for w, c, k in zip(walls, cpus, ks, strict=True)
    ]


def small_case() -> Scenario:
    """20 sensors at the paper's density (a 2828 m square), r = 200 m, 50 m/s, T = 140 s."""
    return random_scenario(20, 2828.0, 1, flight_time_s=140.0, radius_m=200.0, name="n20")


def section_speed(repeats: int) -> None:
    """Section speed: RESULTS.md's ``wind_speed``, up to ``repeats`` timed runs per cell."""
    paper = paper_scenario().with_overrides(flight_time_s=T_PAPER_S)
    cases = [
        ("greedy --solver fast", paper, lambda s: plan(s, "greedy", margin_m=0)),
        (
            "Algorithm 1, (P4) by Clarabel",
            paper,
            lambda s: plan_greedy(s, solver="fast"),
        ),
        ("greedy --solver cvxpy", small_case(), lambda s: plan(s, "greedy", solver="cvxpy")),
        ("strip", paper, lambda s: plan(s, "strip", margin_m=0)),
        ("zigzag", paper, lambda s: plan(s, "zigzag", margin_m=0)),
    ]
    winds = [(5.0, 45.0), (15.0, 45.0), (10.0, 225.0)]
    plan(small_case(), "greedy", solver="cvxpy")  # imports and first solves: not timed
    plan(paper.with_overrides(wind_speed_m_s=5.0), "greedy", margin_m=0)
    load_before = os.getloadavg()[0]
    rows = []
    for label, sc, run in cases:
        windy = [sc.with_overrides(wind_speed_m_s=v, wind_from_deg=d) for v, d in winds]
        (still_s, still_cpu, still_k), *timed = _timed([sc, *windy], run, repeats)
        rows.append([label, f"{sc.name} N={sc.n}", "calm", f"{still_s:.3f}", f"{still_cpu:.3f}",
                     still_k, "", ""])  # fmt: skip
        print(rows[-1], flush=True)
        for (speed, from_deg), (wall, cpu, k) in zip(winds, timed, strict=True):
            rows.append(["", "", f"{speed:g} from {from_deg:g}°", f"{wall:.3f}", f"{cpu:.3f}", k,
                         f"{wall / still_s:.2f}x", f"{cpu / still_cpu:.2f}x"])  # fmt: skip
            print(rows[-1], flush=True)
    header = ["method", "case", "wind (m/s)", "wall s (median)", "CPU s (median)", "K",
              "wind / calm: wall", "CPU"]  # fmt: skip
    body = "\n\n".join(
        [
            "## Wind: planning time (`benchmarks/wind.py --sections speed`)",
            f"The same method in still air and in wind, `margin_m = 0`, T = {T_PAPER_S:g} s on "
            "the paper scenario (missions/paper-n40.yaml), T = 140 s on a 20-sensor layout at "
            f"the paper's density for the cvxpy reference; the median of up to {repeats} runs in "
            "this process after a warm-up, still air and the winds taking turns (while under "
            f"{REPEAT_BUDGET_S:g} s a scenario), in wall time and in this process's CPU time "
            "(which other work on a shared machine disturbs less). "
            "`greedy --solver fast` is the incremental fast greedy in still air and, in a wind, "
            "the best of its still-air plan cut short to fit (as it is and filled), the same "
            "plan reshaped to the wind (sensors out by the seconds they save, in by the seconds "
            "they add, (P4) in the wind) and, when the still-air plan does not fit, its plan "
            "for the T' it should fit in, reshaped: one or two fast greedy runs. The row "
            "*Algorithm 1, (P4) "
            "by Clarabel* runs Algorithm 1 as written priced in time, with (P4) as the wind's "
            "SOCP, in still air too (`greedy.plan_greedy(solver='fast')`).",
            table(header, rows),
            load_average(load_before) + ".",
            SPEED_NOTE,
        ]
    )
    print(f"wrote {write_section('wind_speed', body)}")
