"""Issue 18's wind targets: plans made for the wind against still-air plans, planning time in
wind, and plans flown by real ArduPilot SITL builds in the wind their simulator blows.

Sections (``--sections``, default all; each rewrites its own part of RESULTS.md):

- ``k``: the paper setup (20 random layouts, N = 40, r = 200 m, V_max = 50 m/s, T = 200 s,
  airspeed up to V_max), planned with ``margin_m = 0`` in winds of 5-15 m/s from four
  directions: K of the wind-aware plan against K of the still-air plan, and against that plan
  *cut short to fit*: the longest prefix of its waypoints, then straight to qF, whose flight
  time in the wind (``LegTimer.path_time``) is within T, its K counted by
  ``geometry.first_entries``.
- ``speed``: planning time in wind against still air for the same method (greedy fast on the
  paper scenario, greedy cvxpy on a 20-sensor case, strip, zigzag).
- ``copter``: real ArduCopter SITL, SIM_WIND_SPD/SIM_WIND_DIR (SIM_WIND_TURB 0) in an extra
  defaults file, ``mavplan plan`` / ``mavplan fly`` / ``mavplan report`` as a user runs them.
- ``jet``: real ArduPlane plane-jet, the paper scenario at 50 m/s, turn-aware (the default
  30° bank), 15 m/s of wind from eight directions, the mission's airspeed per leg: issue 18's
  target row.
- ``plane``: real ArduPlane ``plane``, 15 sensors at 20 m/s, T = 240 s, 8 m/s of wind from four
  directions, turn-aware: issue 18's ArduPlane row.

The SITL sections need MAVPLAN_SITL_DIR (a folder of builds as ../shared/sitl) and are skipped,
with that message, without it; they fly one SITL at a time and take minutes each.

    .venv/bin/python benchmarks/wind.py --sections k,speed
    MAVPLAN_SITL_DIR=../shared/sitl .venv/bin/python benchmarks/wind.py --sections copter
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
from benchmarks._results import load_average, table, write_section  # noqa: E402
from mavplan import flightlog, formats, geometry, report  # noqa: E402
from mavplan.experiments import Setup, paper_scenario, random_layouts  # noqa: E402
from mavplan.geodesy import Origin  # noqa: E402
from mavplan.planning import plan  # noqa: E402
from mavplan.planning.greedy import plan_greedy  # noqa: E402
from mavplan.planning.result import Plan  # noqa: E402
from mavplan.scenario import Scenario, load, random_scenario, save  # noqa: E402
from mavplan.wind import LegTimer, Wind  # noqa: E402

SECTIONS = ("k", "speed", "copter", "jet", "plane")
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


# =================================================================== SITL sections

SITL_ENV = "MAVPLAN_SITL_DIR"
HOME_CMAC = (-35.363261, 149.165230, 584.0)
COPTER_AIRSPEED_M_S = 10.3
"""ArduCopter SITL quad's top airspeed (issue 18: GUIDED, a 25 m/s velocity setpoint, still air)."""
COPTER_SPEEDUP = 20.0
JET_SPEEDUP = 10.0
"""As tests/test_real_ardupilot.py and tests/fw_sitl.py fly them."""
SPEED_CAP = 1.05
COPTER_DIRECTIONS_DEG = (45.0, 135.0, 225.0, 315.0)


def copter_scenario(v_max_m_s: float) -> Scenario:
    """14 sensors in a 1 km square (seed 2), r = 80 m, 30 m up, T = 300 s, at ``v_max_m_s``
    with up to COPTER_AIRSPEED_M_S of airspeed, at ArduPilot's SITL home (CMAC)."""
    sc = random_scenario(
        14, 1000.0, 2, v_max_m_s=v_max_m_s, flight_time_s=300.0, radius_m=80.0, altitude_m=30.0
    )
    uav = replace(sc.uav, max_airspeed_m_s=COPTER_AIRSPEED_M_S)
    return replace(sc, name=f"copter-n14-v{v_max_m_s:g}", origin=Origin(*HOME_CMAC), uav=uav)


def _mavplan(*args: str) -> subprocess.CompletedProcess:
    """``mavplan ARGS`` in a fresh process, as a user types it (this tree's mavplan)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "mavplan.cli", *args], capture_output=True,
                          text=True, env=env)  # fmt: skip


@dataclass
class Planned:
    """``mavplan plan`` of a scenario in a wind (None: still air): its plan or its refusal."""

    out: Path
    wind: Wind | None
    plan: Plan | None
    refusal: str = ""


def plan_cli(sc_file: Path, out: Path, wind: Wind | None, *extra: str) -> Planned:
    """``mavplan plan SC_FILE -o OUT --firmware ardupilot [--wind-...] EXTRA`` (a plan already
    in OUT, a ``--keep`` folder, is taken as it is)."""
    from mavplan.planning import load_plan

    if (out / "plan.json").exists():
        return Planned(out, wind, load_plan(out / "plan.json"))

    flags = [] if wind is None else ["--wind-speed-m-s", f"{wind.speed_m_s:g}",
                                     "--wind-from-deg", f"{wind.from_deg:g}"]  # fmt: skip
    done = _mavplan("plan", str(sc_file), "-o", str(out), "--firmware", "ardupilot", *flags, *extra)
    if done.returncode != 0:
        return Planned(out, wind, None, done.stderr.strip().splitlines()[-1])
    return Planned(out, wind, load_plan(out / "plan.json"))


def _wind_parm(path: Path, wind: Wind) -> Path:
    """SITL's own steady wind, the same at every height (SIM_WIND_T 1: by default SITL weakens
    it below 60 m as sqrt(h / 60), where the plan assumes the wind it is given)."""
    path.write_text(
        f"SIM_WIND_SPD {wind.speed_m_s:g}\nSIM_WIND_DIR {wind.from_deg:g}\n"
        "SIM_WIND_TURB 0\nSIM_WIND_T 1\n"
    )
    return path


@dataclass
class Flown:
    """A ``mavplan fly`` of a planned mission by real SITL in ``sitl_wind``, and its report."""

    planned: Planned
    sitl_wind: Wind
    dir: Path
    """Its flight.jsonl, report/, flown.json, the SITL's wind file and its dataflash log."""
    report: dict
    wall_s: float
    stopped: bool
    """``mavplan fly`` was stopped by Ctrl-C after FLY_TIMEOUT_S (the vehicle never disarmed)."""


FLY_TIMEOUT_S = 900.0
"""Default wall seconds ``mavplan fly`` may take before it is stopped by Ctrl-C: a copter landed in
SITL's wind at ground level (SIM_WIND_T 1) can slide on and never disarm."""


def fly_cli(
    name: str, planned: Planned, sitl_wind: Wind, speedup: float, timeout_s: float
) -> Flown:
    """Start the real ``name`` SITL at the mission's home blowing ``sitl_wind``, then ``mavplan
    fly out/mission.plan --plan out/plan.json --connect ... --report DIR/report``, DIR a
    folder of the plan's named after the wind; a flight whose flown.json is there already (a
    ``--keep`` folder) is not flown again. After ``timeout_s`` wall seconds ``fly`` gets a
    Ctrl-C and the report comes from ``mavplan report`` of its log, as a user would make it."""
    import sitl  # tests/sitl.py: the launchers, an instance of our own, stopped by its group

    out = planned.out
    flown = out / f"flown-{sitl_wind.speed_m_s:g}-from-{sitl_wind.from_deg:g}"
    if not (flown / "flown.json").exists():
        flown.mkdir(exist_ok=True)
        m = formats.read(out / "mission.geojson")
        home = (m.home_lat_deg, m.home_lon_deg, m.home_alt_m)
        parm = _wind_parm(flown / "sitl-wind.parm", sitl_wind)
        heading = m.start_heading_deg or 0.0
        with sitl.autopilot(name, home, speedup=speedup, heading_deg=heading,
                            defaults=[parm]) as ap:  # fmt: skip
            t0 = time.monotonic()
            cmd = ["fly", str(out / "mission.plan"), "--plan", str(out / "plan.json"),
                   "--connect", ap.url, "-o", str(flown / "flight.jsonl")]  # fmt: skip
            fly = subprocess.Popen(
                [sys.executable, "-m", "mavplan.cli", *cmd, "--report", str(flown / "report")],
                env={**os.environ, "PYTHONPATH": str(ROOT)},
                # Ctrl-C reaches it even when this script runs in the background (SIGINT ignored)
                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
            )
            try:
                code, stopped = fly.wait(timeout_s), False
            except subprocess.TimeoutExpired:
                fly.send_signal(signal.SIGINT)
                code, stopped = fly.wait(60), True
            wall = time.monotonic() - t0
            for log in ap.logs():
                shutil.copy(log, flown)
        if stopped:
            done = _mavplan("report", str(flown / "flight.jsonl"), "--plan",
                            str(out / "plan.json"), "-o", str(flown / "report"))  # fmt: skip
            code = done.returncode
        if code != 0:
            raise RuntimeError(f"mavplan fly/report of {flown} failed ({code})")
        (flown / "flown.json").write_text(json.dumps({"wall_s": wall, "stopped": stopped}))
    doc = json.loads((flown / "report" / "report.json").read_text())
    run = json.loads((flown / "flown.json").read_text())
    return Flown(planned, sitl_wind, flown, doc, run["wall_s"], run["stopped"])


def _copter_row(f: Flown) -> list[object]:
    p, r = f.planned.plan, f.report
    t = p.scenario.uav.flight_time_s
    v = p.scenario.uav.v_max_m_s
    flight = r["flight_time_s"]
    doc = json.loads((f.planned.out / "plan.json").read_text())
    pred = doc.get("predicted_flight_s", doc["duration_s"])  # a still-air plan.json has none
    top = r["max_ground_speed_m_s"]
    track = flightlog.read_flight(f.dir / "flight.jsonl")
    xy = report.track_enu(track, p)
    at_end = np.flatnonzero(np.hypot(*(xy - p.scenario.end).T) <= report.STATION_RADIUS_M)
    upto = int(at_end[0]) if len(at_end) else len(track)
    cruise = track.rel_alt_m[:upto] >= 0.9 * p.scenario.uav.altitude_m
    air = airspeeds_m_s(track.t_s, xy, f.sitl_wind)[:upto][cruise]
    ok = (not r["missed"] and flight is not None and flight <= SPEED_CAP * t
          and abs(flight / pred - 1) <= 0.05 and top <= SPEED_CAP * v)  # fmt: skip
    return [
        f"{v:g}",
        "still air" if f.planned.wind is None else f.planned.wind.describe(),
        f.sitl_wind.describe(),
        f"{r['k_flown']}/{r['k_planned']}",
        len(r["missed"]),
        f"{pred:.1f}",
        "—" if flight is None else f"{flight:.1f}",
        "—" if flight is None else f"{flight / t:.3f}",
        "—" if flight is None else f"{100 * (flight / pred - 1):+.1f} %",
        f"{top:.1f} / {r['mean_ground_speed_m_s']:.1f}",
        f"{top / v:.3f}",
        f"{np.percentile(air, 99):.1f}",
        f"{f.wall_s:.0f}" + (" (Ctrl-C: never disarmed)" if f.stopped else ""),
        "yes" if ok else "**no**",
    ]


COPTER_HEADER = [
    "V_max m/s",
    "plan's wind",
    "SITL's wind",
    "K flown/planned",
    "missed",
    "predicted s",
    "flight s",
    "flight / T",
    "flight vs predicted",
    "top / mean ground m/s",
    "top / V_max",
    "airspeed m/s (99th pct)",
    "wall s",
    "targets met",
]


@contextlib.contextmanager
def workdir(keep: Path | None, name: str) -> Iterator[Path]:
    """``keep / name`` (kept: plans, missions, flight logs, SITL logs), else a temporary one."""
    if keep is not None:
        (keep / name).mkdir(parents=True, exist_ok=True)
        yield keep / name
        return
    with tempfile.TemporaryDirectory(prefix=f"wind-{name}-") as tmp:
        yield Path(tmp)


def section_copter(
    directions: list[float], contrast: list[float], keep: Path | None, timeout_s: float
) -> None:
    rows, notes = [], []
    with workdir(keep, "copter") as work:
        sc_file = save(copter_scenario(8.0), work / "copter-v8.yaml")
        calm = plan_cli(sc_file, work / "calm", None)
        notes.append(f"still air: K = {calm.plan.k} of 14, predicted {calm.plan.duration_s:.1f} s")
        flights = []
        for d in directions:
            w = Wind(5.0, d)
            planned = plan_cli(sc_file, work / f"wind-{d:g}", w)
            if planned.plan is None:
                notes.append(f"{w.describe()}: refused: {planned.refusal}")
                continue
            flights.append((planned, w))
        flights += [(calm, Wind(5.0, d)) for d in contrast]
        fast = save(copter_scenario(10.0), work / "copter-v10.yaml")
        for d in COPTER_DIRECTIONS_DEG:
            w = Wind(10.0, d)
            planned = plan_cli(fast, work / f"v10-wind-{d:g}", w)
            if planned.plan is None:
                notes.append(f"V_max 10, {w.describe()}: `mavplan plan` refuses: {planned.refusal}")
            else:
                notes.append(
                    f"V_max 10, {w.describe()}: planned K = {planned.plan.k} of 14, "
                    f"predicted {planned.plan.duration_s:.1f} s (flown below)"
                )
                flights.append((planned, w))
        for planned, w in flights:
            f = fly_cli("arducopter", planned, w, COPTER_SPEEDUP, timeout_s)
            rows.append(_copter_row(f))
            print(rows[-1], flush=True)
    body = "\n\n".join(
        [
            "## Wind: ArduCopter SITL (`benchmarks/wind.py --sections copter`)",
            "Real ArduCopter 4.7 SITL (quad, top airspeed about 10.3 m/s) blowing its own steady "
            "wind (an extra `sitl/ardupilot.sh --defaults` file: SIM_WIND_SPD, SIM_WIND_DIR, "
            "SIM_WIND_TURB 0, SIM_WIND_T 1 so the wind is the same at 30 m as aloft), flying "
            "what `mavplan plan SCENARIO --firmware ardupilot --wind-speed-m-s S "
            "--wind-from-deg D` made (default 10 m margin), with `mavplan fly ... --report`, "
            f"speed-up {COPTER_SPEEDUP:g}. Scenario: 14 sensors in a 1 km square (seed 2), "
            "r = 80 m, T = 300 s, `uav.max_airspeed_m_s` 10.3; start (−500, −500), end "
            "(500, 500): wind from 45° is a headwind along the route. Flight time from "
            "departure to arrival at qF (report.json); *predicted* is plan.json's "
            "`predicted_flight_s` (its duration for the still-air plan). Targets: no planned "
            "disk missed, flight ≤ 1.05 T and within 5 % of the prediction, top ground speed "
            "≤ 1.05 V_max.",
            "Plans: " + "; ".join(notes) + ".",
            table(COPTER_HEADER, rows),
            "*Airspeed* is |ground velocity − SITL's wind| from the track at cruise height, "
            "before qF. In this SITL the quad flies 10.8-11.0 m/s of airspeed upwind and across "
            "the wind, more than the 10.3 m/s measured in still air and given to the plan, so "
            "there it beats the prediction by 2-5 % (conservative; 135° falls just outside the "
            "5 % window on the fast side); downwind it holds the V_max cap and takes 2-3 % "
            "longer than predicted (acceleration and the waypoints' turns). The still-air plan "
            "in the headwind overruns T by 18 %. At V_max 10 in 10 m/s of wind the plan is "
            "refused with the reason for three of the four directions; with the tailwind it is "
            "made, flown within T (0.79 T) with every planned disk entered, but 7.6 % slower "
            "than predicted and touching 1.05 V_max. After landing at qF in a 10 m/s wind at "
            "ground level (SIM_WIND_T 1) the copter slid on and never disarmed, so `fly` was "
            "stopped by Ctrl-C and the report made from its log with `mavplan report`; the flight "
            "time ends at the arrival at qF, before the landing.",
        ]
    )
    print(f"wrote {write_section('wind_copter', body)}")


def airspeeds_m_s(t_s: np.ndarray, xy: np.ndarray, wind: Wind) -> np.ndarray:
    """Airspeed flown in SITL's steady ``wind``: |ground velocity − wind|, the ground velocity
    from the track's positions over about a second (t s, ENU m)."""
    dt = float(np.median(np.diff(t_s)))
    k = max(1, round(0.5 / dt))
    i = np.arange(len(t_s))
    a, b = np.clip(i - k, 0, len(t_s) - 1), np.clip(i + k, 0, len(t_s) - 1)
    span = np.where(t_s[b] > t_s[a], t_s[b] - t_s[a], np.inf)
    v = (xy[b] - xy[a]) / span[:, None]
    return np.linalg.norm(v - wind.velocity_m_s, axis=1)


JET_WIND_FROM_DEG = (0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0)
JET_PLAN_FLAGS = ("--vehicle", "fixedwing", "--end-action", "loiter")
JET_AIRSPEED_MIN_M_S = 25.0
"""plane-jet's AIRSPEED_MIN (its SITL defaults): the bottom of its airspeed window."""
PLANE_AIRSPEED_M_S = (10.0, 28.0)
"""ArduPlane ``plane``'s airspeed window given to the plan: its AIRSPEED_MIN (SITL defaults),
and a top that flies 20 m/s over the ground into 8 m/s of wind (the uploader raises
AIRSPEED_MAX to it)."""
PLANE_WIND_FROM_DEG = (45.0, 135.0, 225.0, 315.0)


def plane_scenario() -> Scenario:
    """Issue 18's ArduPlane row: 15 sensors in 1.6 km (seed 3), r = 80 m, V_max 20 m/s, T =
    240 s, H 100 m, airspeed 10-28 m/s, at CMAC."""
    sc = random_scenario(
        15, 1600.0, 3, v_max_m_s=20.0, flight_time_s=240.0, radius_m=80.0, altitude_m=100.0
    )
    lo, hi = PLANE_AIRSPEED_M_S
    uav = replace(sc.uav, min_airspeed_m_s=lo, max_airspeed_m_s=hi)
    return replace(sc, name="plane-n15-v20", origin=Origin(*HOME_CMAC), uav=uav)


def first_leg_item(items, p: Plan) -> int:
    """Index of the NAV_WAYPOINT ending the plan's first leg (from q0): the first after home
    or, after a take-off into the wind (``mavplan.takeoff``), the first after q0's."""
    wps = [i for i, it in enumerate(items) if it.command == 16 and it.frame != 0]
    x, y = p.scenario.frame().to_enu(
        np.array([items[i].lat_deg for i in wps]), np.array([items[i].lon_deg for i in wps])
    )
    at_q0 = np.flatnonzero(np.hypot(x - p.scenario.start[0], y - p.scenario.start[1]) < 1.0)
    return wps[int(at_q0[0]) + 1] if len(at_q0) else wps[0]


def planned_to_s(p: Plan, item) -> float:
    """The plan's time (s) from q0 to where its path first passes within 5 m of its closest to
    the waypoint ``item`` (a mission point of the path: on it, give or take a chord's cut)."""
    pts = p.timing_points
    at = p.scenario.frame().to_enu(np.array([item.lat_deg]), np.array([item.lon_deg]))
    d = np.hypot(pts[:, 0] - at[0][0], pts[:, 1] - at[1][0])
    k = int(np.flatnonzero(d <= d.min() + 5.0)[0])
    return p.scenario.leg_timer().path_time(pts[: k + 1])


def _fixed_wing_row(f: Flown, airspeed_min_m_s: float) -> list[object]:
    """The jet's flight judged up to its closest pass of qF (a plane flies past its end point;
    a plan of straight lines is judged arrived only within 3 m of it)."""
    p = f.planned.plan
    track = flightlog.read_flight(f.dir / "flight.jsonl")
    xy = report.track_enu(track, p)
    t_pass = report.first_pass_s(track.t_s, xy, p.scenario.end)
    upto = len(track) if t_pass is None else int(np.searchsorted(track.t_s, t_pass)) + 1
    cut = replace(track, **{k: getattr(track, k)[:upto] for k in
                            ("t_s", "lat_deg", "lon_deg", "rel_alt_m", "ground_speed_m_s",
                             "item")})  # fmt: skip
    r = report.analyse(cut, p)
    items = formats.read(f.planned.out / "mission.plan").items
    first_leg = 1 + first_leg_item(items, p)
    legs = slice(int(np.flatnonzero(cut.item >= first_leg)[0]), upto)
    ground = cut.ground_speed_m_s[legs]
    air = airspeeds_m_s(cut.t_s, xy[:upto], f.sitl_wind)[legs]
    doc = json.loads((f.planned.out / "plan.json").read_text())
    pred = doc["predicted_flight_s"]
    pred_legs = pred - planned_to_s(p, items[first_leg - 1])  # its leg starts in the climb
    legs_s = float(cut.t_s[upto - 1] - cut.t_s[legs.start])
    t, v = p.scenario.uav.flight_time_s, p.scenario.uav.v_max_m_s
    met = (
        not r["missed"]
        and t_pass is not None
        and legs_s <= t
        and abs(legs_s / pred_legs - 1) <= 0.05
        and ground.max() <= 1.05 * v
        and air.min() >= airspeed_min_m_s
        and air.max() <= 1.05 * p.scenario.uav.airspeed_max_m_s
    )
    return [
        f.planned.wind.describe(),
        f"{r['k_flown']}/{r['k_planned']}",
        len(r["missed"]),
        f"{pred:.1f}",
        f"{r['flight_time_s']:.1f}",
        "—"
        if r["takeoff_s"] is None
        else f"{r['takeoff_s']:.1f} / {r['takeoff_max_ground_speed_m_s']:.1f}",
        f"{pred_legs:.1f}",
        f"{legs_s:.1f}",
        f"{100 * (legs_s / pred_legs - 1):+.1f} %",
        f"{ground.max():.1f} / {np.median(ground):.1f}",
        f"{ground.max() / p.scenario.uav.v_max_m_s:.3f}",
        f"{air.min():.1f}-{air.max():.1f} / {np.median(air):.1f}",
        "—" if t_pass is None else "yes",
        f"{f.wall_s:.0f}",
        "yes" if met else "**no**",
    ]


JET_HEADER = [
    "wind (plan and SITL)",
    "K flown/planned",
    "missed",
    "predicted s",
    "flight s (report)",
    "take-off s / top ground m/s",
    "legs predicted s",
    "legs s",
    "legs vs predicted",
    "ground m/s on the legs: top / median",
    "top / V_max",
    "airspeed m/s: range / median",
    "passed qF",
    "wall s",
    "targets met",
]


def _fixed_wing_flights(
    name: str,
    sc_file: Path,
    winds: list[Wind],
    work: Path,
    speedup: float,
    timeout_s: float,
    airspeed_min_m_s: float,
) -> tuple[list[list[object]], list[str]]:
    """Plan ``sc_file`` turn-aware in each wind and fly it by real ``name`` SITL in the same:
    the table's rows and a note per plan."""
    rows, notes = [], []
    n = load(sc_file).n
    for w in winds:
        planned = plan_cli(sc_file, work / f"{name}-{w.from_deg:g}", w, *JET_PLAN_FLAGS)
        if planned.plan is None:
            notes.append(f"{w.describe()}: refused: {planned.refusal}")
            continue
        air = planned.plan.leg_airspeeds_m_s
        notes.append(
            f"{w.describe()}: K = {planned.plan.k} of {n}, predicted "
            f"{planned.plan.duration_s:.1f} s, legs planned at {air.min():.1f}-"
            f"{air.max():.1f} m/s of airspeed"
        )
        f = fly_cli(name, planned, w, speedup, timeout_s)
        rows.append(_fixed_wing_row(f, airspeed_min_m_s))
        print(rows[-1], flush=True)
    return rows, notes


JET_NOTE = (
    "In 15 m/s (more than a tenth of V_max, from 24-180° off the start heading's nose in every "
    "direction) each mission takes off into the wind (`mavplan.takeoff`): stood into it the "
    "parked jet is neither blown along nor turned, lifts off 69-72 m from where it stood, holds "
    "the course it stood in (ArduPlane's Holding course within 0.4° of the wind's direction) "
    "and overshoots H by 31-33 m; after 1123 m of climb-out, an arc of the plan's 441.6 m turn "
    "radius and 750 m of approach it passes q0 0.3-2.5 m off, on its line, level, at the first "
    "leg's airspeed (from 225°: 34.7 m/s of airspeed, 49.8 over the ground), its take-off "
    "58.5-79.9 s at up to 50.0 m/s over the ground. Every "
    "planned disk was entered, the legs kept T and the prediction and the speed cap, at "
    "airspeeds inside the window, in all eight directions. The run before (commit b24ac92), "
    "stood along the start heading and back by (V + tailwind)/V, missed the cap on the three "
    "downwind take-offs, 180°, 225° and 270° (1.055, 1.253 and 1.058 V_max): from 225° the "
    "jet, blown along the runway at 13.6 m/s before its roll, held that drift's course "
    '(ArduPlane\'s "Holding course", 29.7° where it stood in 44.6°), rolled some 780 m at 27 '
    "m/s of airspeed plus the tailwind and passed 350 m beside q0 at 67 m/s over the ground, "
    "then looped back (its dataflash log). Parked across or against the wind (SIM_WIND_T 1 "
    "blows down to the ground), stood in the start heading the jet had weathervaned 21-67° "
    "towards the wind by the time it was armed (`fly`'s warning; 0°: 38.8°, 45°: 20.8°, 90°: "
    "33.5°, 135°: 66.9°) and climbed out off the line through q0, never within 50 m of it from "
    "0° and 90°, where the report's flight then ran from the roll (432.9 and 423.7 s)."
)
"""What section jet's table showed (its run of 2026-12-22). Before: the section at b24ac92; the
weathervane angles from the stand-back missions of 0-135° (b24ac92's) flown again that day."""


def section_jet(directions: list[float], keep: Path | None, timeout_s: float) -> None:
    paper = ROOT / "missions" / "paper-n40.yaml"
    with workdir(keep, "jet") as work:
        rows, notes = _fixed_wing_flights(
            "arduplane-jet", paper, [Wind(15.0, d) for d in directions], work, JET_SPEEDUP,
            timeout_s, JET_AIRSPEED_MIN_M_S,
        )  # fmt: skip
    body = "\n\n".join(
        [
            "## Wind: ArduPlane plane-jet SITL (`benchmarks/wind.py --sections jet`)",
            "Issue 18's fixed-wing target row. `mavplan plan missions/paper-n40.yaml --firmware "
            "ardupilot --vehicle fixedwing --end-action loiter --wind-speed-m-s 15 --wind-from-"
            "deg D` (V_max 50 m/s, T = 400 s, airspeed up to V_max by default, the default 30° "
            "bank's turn radius, 441.6 m at 50 m/s, arcs flown at the ground speed the wind "
            "allows; the mission sets each leg's airspeed; the default margin, 30 m for a fixed "
            "wing), flown with `mavplan fly` by real ArduPlane 4.7 plane-jet SITL at speed-up "
            f"{JET_SPEEDUP:g} in the same wind (SIM_WIND_* as for the copter), stood in the "
            "mission's heading. *flight* is the report's: from the pass of q0 (within 50 m; "
            "*take-off*, from the roll to there, apart), or from the roll when the track never "
            "passed that close, to the closest pass of qF; the *legs* run from the first "
            "waypoint after q0 to there, against the plan's prediction for the same stretch (its "
            "time from the point of its path nearest that waypoint); airspeed is |ground "
            "velocity − SITL's wind| from the track. "
            "Targets: no planned disk missed, legs within T and within 5 % of the prediction, "
            f"ground speed on the legs ≤ 1.05 V_max, airspeed within [{JET_AIRSPEED_MIN_M_S:g}, "
            "1.05 × the airframe's limit].",
            "Plans: " + "; ".join(notes) + ".",
            table(JET_HEADER, rows),
            JET_NOTE,
        ]
    )
    print(f"wrote {write_section('wind_jet', body)}")


PLANE_NOTE = (
    "With 28 m/s of airspeed the plane holds 20 m/s over the ground in 8 m/s from any "
    "direction, so the plan is the still-air one in every wind, its legs flown at 12-28 m/s "
    "through the air. Every planned disk was entered, the legs kept T and the prediction "
    "(+1.4 to +3.2 %), but the plane touched 1.13-1.19 V_max over the ground: from 45°, 135° and "
    "315° 5-10 s after an airspeed item stepped down (22.6-23.0 m/s), from 225° 1.1 s after one "
    "stepped up on the chord of a turn (23.7 m/s). Until commit "
    "286b8ec this table read the legs 5.4-7.0 % faster than predicted: the prediction for them "
    "took off only the plan's first segment, a 0.1 m sliver of turn at q0, where they start at "
    "the mission's first waypoint after q0, 399 m (20 s) on for this plan; the jet's rows "
    "carried the same error, 2.0-2.7 % (8-11 s). What the real plane does at a step down (its "
    "dataflash log, from 225°, AIRSPEED_CRUISE 19 and AIRSPEED_MAX 27 of equivalent airspeed "
    "as uploaded): "
    "TECS brings its airspeed demand down at 1.0-1.3 m/s² above cruise and 0.9 below it (AP_TECS "
    "`_update_speed_demand`: 0.9·g·TECS_SINK_MIN / cruise, 2 m/s here, rising towards 0.9·g·"
    "TECS_SINK_MAX / AIRSPEED_MAX), and its airspeed follows 0.7 m/s over it (median; 2.1 at "
    "the 90th percentile) at 0.6-0.7 m/s² (plane-jet, SINK_MIN 10: its demand 1.5 m/s², its "
    "airspeed 1.1, from its flight from 225°): told 26, then 17.6, then 13.5 m/s on the chords "
    "of a turn downwind it took 16 s to get there and ran at up to 22.2 m/s over the ground "
    "(1.11 V_max), where the mission's 4 s lead asks for it. Its top, 23.8 m/s (1.19), was a "
    "chord's: a leg's airspeed item is in force from the waypoint before it, where the plane "
    "starts turning onto it, so on a 65 m chord across the wind planned at 16 m/s it flew that "
    "while still heading downwind; past a speed-up TECS also overshoots by about 0.9 m/s for 8 "
    "s (20.0 for 19.2 on a straight leg: 21.0 over the ground). Tried on the flight from 225° "
    "(not kept): each slowdown set 2 s + drop / 0.7 m/s² ahead, over as many legs as it needs, "
    "and each turn flown at the least airspeed of its heading sweep: top 1.087 V_max, legs "
    "+11.8 %; the same at 1.0 m/s² and 1 s: 1.127, +7.2 %; the turns alone with the 4 s lead: "
    "1.130, +6.6 %; against 1.188 and +3.4 % as it is. An airframe that sheds 14 m/s in 20 s "
    "cannot keep both a cap set leg by leg and a prediction that changes its airspeed at once. "
    "Not met: the speed cap's 5 %; next, a plan and a prediction timed with the airframe's "
    "deceleration (its TECS_SINK_MIN, read by `fly`), so that the early slowdowns are in the "
    "time the plan is made to fit."
)
"""What section plane's table showed (its run of 2026-12-22): the dataflash numbers from the
flight from 225° at commit 286b8ec; the tried schedules flown that day from a patch."""


def section_plane(directions: list[float], keep: Path | None, timeout_s: float) -> None:
    with workdir(keep, "plane") as work:
        sc_file = save(plane_scenario(), work / "plane-n15-v20.yaml")
        rows, notes = _fixed_wing_flights(
            "arduplane", sc_file, [Wind(8.0, d) for d in directions], work, JET_SPEEDUP,
            timeout_s, PLANE_AIRSPEED_M_S[0],
        )  # fmt: skip
    body = "\n\n".join(
        [
            "## Wind: ArduPlane plane SITL (`benchmarks/wind.py --sections plane`)",
            "Issue 18's ArduPlane `plane` row: `plane_scenario()` (15 sensors in 1.6 km, r = 80 "
            "m, V_max 20 m/s, T = 240 s, H 100 m, airspeed 10-28 m/s) planned with `--firmware "
            "ardupilot --vehicle fixedwing --end-action loiter --wind-speed-m-s 8 --wind-from-deg"
            " D` (the default 30° bank's turn radius, 70.6 m at 20 m/s; the default margin, 30 m "
            "for a fixed wing) and flown by real ArduPlane 4.7 `plane` SITL at speed-up "
            f"{JET_SPEEDUP:g} in the same wind, measured as the jet's rows above. Targets: no "
            "planned disk missed, legs within T and within 5 % of the prediction, ground speed on"
            f" the legs ≤ 1.05 V_max, airspeed within [{PLANE_AIRSPEED_M_S[0]:g}, 1.05 × "
            f"{PLANE_AIRSPEED_M_S[1]:g}].",
            "Plans: " + "; ".join(notes) + ".",
            table(JET_HEADER, rows),
            PLANE_NOTE,
        ]
    )
    print(f"wrote {write_section('wind_plane', body)}")


# =================================================================== main


def _degrees(text: str) -> list[float]:
    return [float(d) for d in text.split(",") if d.strip()]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--sections",
        default=",".join(SECTIONS),
        help=f"comma-separated sections to run, of {', '.join(SECTIONS)} (default all)",
    )
    ap.add_argument("--layouts", type=int, default=20, help="section k: layouts (default 20)")
    ap.add_argument(
        "--workers", type=int, default=os.cpu_count() or 1,
        help="section k: planning processes (default: one per CPU)",
    )  # fmt: skip
    ap.add_argument(
        "--repeats", type=int, default=9,
        help=f"section speed: runs per cell at most, while under {REPEAT_BUDGET_S:g} s (9)",
    )  # fmt: skip
    ap.add_argument(
        "--directions", type=_degrees, default=list(COPTER_DIRECTIONS_DEG),
        help="section copter: wind directions (from, degrees) of 5 m/s, comma-separated "
        "(default 45,135,225,315)",
    )  # fmt: skip
    ap.add_argument(
        "--contrast", type=_degrees, default=[45.0, 225.0],
        help="section copter: directions of 5 m/s the still-air plan is also flown in (default "
        "45,225; '' for none)",
    )  # fmt: skip
    ap.add_argument(
        "--keep", type=Path, default=None,
        help="SITL sections: keep plans, missions and flight logs under this folder; a plan or "
        "flight already kept there is reused (default: a temporary folder, removed)",
    )  # fmt: skip
    ap.add_argument(
        "--fly-timeout", type=float, default=FLY_TIMEOUT_S,
        help=f"SITL sections: wall seconds before a 'mavplan fly' gets a Ctrl-C (default "
        f"{FLY_TIMEOUT_S:g})",
    )  # fmt: skip
    ap.add_argument(
        "--plane-directions", type=_degrees, default=list(PLANE_WIND_FROM_DEG),
        help="section plane: directions (from, degrees) of 8 m/s (default 45,135,225,315)",
    )  # fmt: skip
    ap.add_argument(
        "--jet-directions", type=_degrees, default=list(JET_WIND_FROM_DEG),
        help="section jet: directions (from, degrees) of 15 m/s (default every 45°)",
    )  # fmt: skip
    args = ap.parse_args(argv)
    chosen = [s.strip() for s in args.sections.split(",") if s.strip()]
    bad = [s for s in chosen if s not in SECTIONS]
    if bad:
        ap.error(f"unknown section(s) {', '.join(bad)} (choose from {', '.join(SECTIONS)})")
    if "k" in chosen:
        section_k(args.layouts, args.workers)
    if "speed" in chosen:
        section_speed(args.repeats)
    sitl_sections = [s for s in chosen if s in ("copter", "jet", "plane")]
    if sitl_sections and not os.environ.get(SITL_ENV):
        print(f"skipped {', '.join(sitl_sections)}: set {SITL_ENV} to a folder of SITL builds "
              "(as ../shared/sitl) to fly them")  # fmt: skip
        return 0
    if "copter" in chosen:
        section_copter(args.directions, args.contrast, args.keep, args.fly_timeout)
    if "jet" in chosen:
        section_jet(args.jet_directions, args.keep, args.fly_timeout)
    if "plane" in chosen:
        section_plane(args.plane_directions, args.keep, args.fly_timeout)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
