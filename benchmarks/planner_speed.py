"""Planner speed: the fast greedy (``--method greedy --solver fast``) against the reference
Algorithm 1 with cvxpy's (P4) (``--solver cvxpy``), run in this process on the same instances.

Layouts: ``paper`` keeps the paper's density (40 nodes per 4 km x 4 km, so N = 1000 is a 20 km
square), ``clustered`` puts the same number of nodes into N/20 Gaussian groups in that square;
r = 200 m, V_max = 50 m/s, start and end at opposite corners. T is set so that about half the
nodes fit (the K/N column shows how near); N = 40 also runs the bundled paper scenario
(missions/paper-n40.yaml, T = 400 s). Times are the planner alone, after imports and a warm-up
(the median of up to 5 runs while they take under 1 s in all, so a 15 ms plan is not one
sample's noise);
memory is the process's peak resident set so far (rows are run fast first, by increasing N).
The fast planner's kernels are compiled when mavplan is installed; its first call in a process
(the warm-up) is reported apart. ``benchmarks/startup.py`` measures whole processes.

    .venv/bin/python benchmarks/planner_speed.py            # the full table, into RESULTS.md
    .venv/bin/python benchmarks/planner_speed.py --quick    # N = 40 and 100 only, no RESULTS.md
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from benchmarks._results import load_average, table, write_section  # noqa: E402
from mavplan.planning import plan  # noqa: E402
from mavplan.scenario import Scenario, clustered, load, random_scenario  # noqa: E402

SIZES = (40, 100, 200, 500, 1000, 2000)
QUICK_SIZES = (40, 100)
REFERENCE_MAX_N = 100  # the reference grows like N³: beyond this it takes hours
REPEATS = 5
REPEAT_BUDGET_S = 1.0  # repeat a plan while the runs so far took less than this, seconds
PAPER_SIDE_M, PAPER_N = 4000.0, 40
# extra path per node that lets about half the nodes in (calibrated on the fast greedy)
HALF_PER_NODE = {"paper": 0.43, "clustered": 0.12}


def side_m(n: int) -> float:
    """Side of the square holding n nodes at the paper's density, metres."""
    return PAPER_SIDE_M * math.sqrt(n / PAPER_N)


def instance(layout: str, n: int, seed: int = 1) -> Scenario:
    """The benchmark instance: n nodes in the paper-density square, T for about half of them."""
    side = side_m(n)
    spacing = side / math.sqrt(n)
    budget = math.sqrt(2) * side + HALF_PER_NODE[layout] * (n / 2) * spacing
    t = round(budget / 50.0, 1)
    sc = random_scenario(n, side, seed, flight_time_s=t, radius_m=200.0, name=f"{layout}-n{n}")
    if layout == "clustered":
        sc = clustered(sc, max(1, n // 20), 0.04 * side, seed)
    return sc


def run(sc: Scenario, solver: str) -> dict[str, object]:
    """Plan ``sc``; the wall time is the median of up to REPEATS runs started within
    REPEAT_BUDGET_S (one run for anything slower), the same rule for both solvers."""
    walls = []
    while len(walls) < REPEATS and sum(walls) < REPEAT_BUDGET_S:
        t0 = time.perf_counter()
        p = plan(sc, "greedy", solver=solver)
        walls.append(time.perf_counter() - t0)
    wall = statistics.median(walls)
    # ru_maxrss is in KiB on Linux, in bytes on macOS
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    peak_mb = rss / (2**20 if sys.platform == "darwin" else 2**10)
    return {"wall": wall, "k": p.k, "n": sc.n, "t": sc.uav.flight_time_s, "peak_mb": peak_mb}


def help_time_s(repeats: int = 5) -> float:
    """Best wall time of ``mavplan --help`` in a fresh process, seconds."""
    exe = Path(sys.executable).with_name("mavplan")
    cmd = [str(exe), "--help"] if exe.exists() else [sys.executable, "-m", "mavplan.cli", "--help"]
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        best = min(best, time.perf_counter() - t0)
    return best


def warm_up() -> float:
    """Imports, Clarabel's and cvxpy's first solves: none of it belongs to a timed run. Returns
    the fast planner's warm-up time, seconds."""
    sc = random_scenario(6, 4000, 0, flight_time_s=200.0)
    t0 = time.perf_counter()
    plan(sc, "greedy", solver="fast")
    fast_s = time.perf_counter() - t0
    plan(sc, "greedy", solver="cvxpy")
    return fast_s


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="N = 40 and 100 only; no RESULTS.md")
    args = ap.parse_args(argv)
    sizes = QUICK_SIZES if args.quick else SIZES
    load_before = os.getloadavg()[0]
    warm_s = warm_up()
    cases: list[tuple[str, Scenario]] = [("paper scenario", load(ROOT / "missions/paper-n40.yaml"))]
    cases += [(layout, instance(layout, n)) for n in sizes for layout in ("paper", "clustered")]
    fast = {}
    for name, sc in cases:
        fast[name, sc.n] = run(sc, "fast")
        r = fast[name, sc.n]
        print(f"fast   {name:15s} N={sc.n:5d} {r['wall']:8.3f} s  K={r['k']}", flush=True)
    ref = {}
    for name, sc in cases:
        if sc.n <= REFERENCE_MAX_N and not (args.quick and sc.n > PAPER_N):
            ref[name, sc.n] = run(sc, "cvxpy")
            r = ref[name, sc.n]
            print(f"cvxpy  {name:15s} N={sc.n:5d} {r['wall']:8.3f} s  K={r['k']}", flush=True)
    rows = []
    for name, sc in cases:
        f, r = fast[name, sc.n], ref.get((name, sc.n))
        for method, res in (("fast", f), ("cvxpy (reference)", r)):
            if res is None:
                continue
            rows.append(
                [
                    name,
                    sc.n,
                    f"{res['t']:g}",
                    method,
                    f"{res['wall']:.3f}",
                    res["k"],
                    f"{res['k'] / max(sc.n, 1):.2f}",
                    f"{r['wall'] / f['wall']:.0f}x" if r and method == "fast" else "",
                    f"{res['peak_mb']:.0f}",
                ]
            )
    header = ["layout", "N", "T (s)", "solver", "wall (s)", "K", "K/N", "speed-up", "peak RSS MB"]
    lost = [key for key in ref if fast[key]["k"] < ref[key]["k"]]
    help_s = help_time_s()
    body = "\n\n".join(
        [
            "## Planner speed (`benchmarks/planner_speed.py`)",
            table(header, rows),
            f"K lost against the reference: {len(lost)} of {len(ref)} instances where both ran"
            + (f" ({', '.join(f'{a} N={b}' for a, b in lost)})" if lost else "")
            + f". `mavplan --help`: {help_s:.3f} s (best of 5). Fast planner's first call"
            + f" in the process: {warm_s:.2f} s. The machine's {load_average(load_before)}.",
        ]
    )
    print(body)
    if not args.quick:
        print(f"wrote {write_section('planner_speed', body)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
