"""``search`` against the paper's greedy on layouts of the paper's setup (4 km square, r = 200 m,
V_max = 50 m/s, T = 200 s): uniform 40-sensor layouts and clustered 60-sensor layouts, each
search run with its default time limit. Every plan is refereed (planning.plan).

    .venv/bin/python benchmarks/search_scale.py            # 20 uniform + 5 clustered layouts
    .venv/bin/python benchmarks/search_scale.py --quick    # 3 + 1 layouts, no RESULTS.md
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks._results import table, write_section
from mavplan.planning import plan
from mavplan.planning.search import DEFAULT_TIME_LIMIT_S
from mavplan.scenario import Scenario, clustered, random_scenario

T_S, SIDE_M, RADIUS_M = 200.0, 4000.0, 200.0
TARGET_GAIN = 0.2  # the "about 20 % more nodes than the paper's greedy"
STEP_S, SCAN_LIMIT_S = 5.0, 2.0


def clustered_layout(n: int, clusters: int, seed: int, spread_m: float = 300.0) -> Scenario:
    """n sensors in Gaussian clusters (standard deviation ``spread_m``) around uniform centres,
    clipped to the square; otherwise the paper's setup."""
    sc = random_scenario(n, SIDE_M, seed, flight_time_s=T_S, radius_m=RADIUS_M)
    return replace(clustered(sc, clusters, spread_m, seed), name=f"clustered-{n}-{seed}")


def time_for(sc: Scenario, k: int) -> float:
    """The shortest T on a STEP_S grid above the scenario's (up to twice it) at which
    ``search`` (SCAN_LIMIT_S per run, seed 0) collects ``k`` sensors; inf if none."""
    t = t0 = sc.uav.flight_time_s
    while t < 2 * t0:
        t += STEP_S
        if plan(sc.with_overrides(flight_time_s=t), "search", time_limit_s=SCAN_LIMIT_S).k >= k:
            return t
    return math.inf


def run(layouts: list[tuple[str, Scenario]]) -> list[list[object]]:
    rows = []
    for name, sc in layouts:
        greedy = plan(sc, "greedy", solver="fast")
        reference = plan(sc, "greedy", solver="cvxpy")
        t0 = time.perf_counter()
        found = plan(sc, "search")
        elapsed = time.perf_counter() - t0
        reached = found.stats["history"][-1][0]
        gain = 100 * (found.k / greedy.k - 1)
        target = min(sc.n, math.ceil((1 + TARGET_GAIN) * reference.k - 1e-9))
        t_target = T_S if found.k >= target else time_for(sc, target)
        rows.append(
            [
                name,
                sc.n,
                reference.k,
                greedy.k,
                found.k,
                f"{gain:+.1f} %",
                f"{reached:.2f}",
                target,
                f"{t_target:g}",
            ]
        )
        print(
            f"{name:16s} Algorithm 1 {reference.k:3d}  greedy {greedy.k:3d}  "
            f"search {found.k:3d} ({gain:+.1f} %), "
            f"best at {reached:.2f} s of {elapsed:.1f} s; {target} at T = {t_target:g} s",
            flush=True,
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="3 uniform and 1 clustered layout")
    args = ap.parse_args(argv)
    uniform, clusters = (3, 1) if args.quick else (20, 5)
    layouts = [
        (f"uniform-40-{s}", random_scenario(40, SIDE_M, s, flight_time_s=T_S, radius_m=RADIUS_M))
        for s in range(1, uniform + 1)
    ] + [(f"clustered-60-{s}", clustered_layout(60, 6, s)) for s in range(1, clusters + 1)]
    rows = run(layouts)
    means = []
    for kind in ("uniform", "clustered"):
        part = [r for r in rows if str(r[0]).startswith(kind)]
        a, g, s = (np.mean([r[i] for r in part]) for i in (2, 3, 4))
        t = np.mean([float(r[8]) for r in part])
        means.append(
            f"{kind}: Algorithm 1 {a:.2f}, greedy {g:.2f}, search {s:.2f} "
            f"({100 * (s / g - 1):+.1f} % over greedy, {100 * (s / a - 1):+.1f} % over "
            f"Algorithm 1; {100 * TARGET_GAIN:.0f} % more at a mean T of {t:.0f} s)"
        )
    md = (
        "## search against greedy on the paper's setup (T = 200 s, r = 200 m)\n\n"
        f"`benchmarks/search_scale.py`: `plan --method search` with its default time limit "
        f"({DEFAULT_TIME_LIMIT_S:g} s, seed 0) against the paper's greedy. Uniform layouts are "
        "`mavplan scenario random --seed S` (40 sensors); clustered ones are 60 sensors in 6 "
        "Gaussian clusters (300 m spread). *Algorithm 1* is greedy with the reference (P4) solver "
        "(`--solver cvxpy`, Algorithm 1 as written); *greedy* is the default fast greedy, which "
        "search starts from. *best at* is when search found its final K. Mean K: "
        + "; ".join(means)
        + ".\n\n"
        + table(
            [
                "layout",
                "sensors",
                "Algorithm 1 K",
                "greedy K",
                "search K",
                "gain over greedy",
                "best at (s)",
                "1.2 x Algorithm 1 K",
                "T for it (s)",
            ],
            rows,
        )
        + "\n"
    )
    print(md)
    if not args.quick:
        write_section("search_scale", md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
