"""A fleet's min-time plan (issue 19, `--objective min-time`) on the paper's setup scaled:
the sorties used against their lower bound, the longest flight against its lower bound, and
the time to plan.

Cases (as benchmarks/fleet_greedy.py builds them, radii 200 m, margin 0): N = 200 in
8 km × 8 km with 4 vehicles flying at once (T 400 s, as the max-weight table, at the fleet
search's default time limit and at 30 s; T 600 s), and N = 1000 in 20 km × 20 km with sorties
of one vehicle (T 800 s, at most 30 allowed; the default limit and 30 s).

    .venv/bin/python benchmarks/fleet_min_time.py            # the table, into RESULTS.md
    .venv/bin/python benchmarks/fleet_min_time.py --quick    # N 200 at the default, printed only
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from benchmarks._results import load_average, table, write_section  # noqa: E402
from benchmarks.fleet_greedy import sorties_case, vehicles_at_once  # noqa: E402
from mavplan import planning  # noqa: E402
from mavplan.errors import InfeasibleError  # noqa: E402
from mavplan.planning.fleetsearch import DEFAULT_TIME_LIMIT_S  # noqa: E402


def run(name: str, sc, limit_s: float) -> list[object]:
    t0 = time.perf_counter()
    try:
        f = planning.plan(sc, "search", objective="min-time", time_limit_s=limit_s)
    except InfeasibleError as exc:  # no cover found: the row says so
        wall = time.perf_counter() - t0
        return [name, f"{limit_s:g}", f"none: {exc}".split(" in the best")[0], "", "", "",
                f"{wall:.1f}"]  # fmt: skip
    wall = time.perf_counter() - t0
    st = f.stats
    sorties = (
        f"**{len(f.routes)}** / {st['sorties_lower_bound']} ({st['sorties_bound_by']}), "
        f"at most {st['sorties_allowed']}"
        if sc.sorties
        else f"{len(f.routes)} at once"
    )
    ratio = st["makespan_s"] / st["makespan_lower_bound_s"]
    return [
        name,
        f"{limit_s:g}",
        f"{f.k} of {sc.n}",
        sorties,
        f"{st['makespan_s']:.1f} / {st['makespan_lower_bound_s']:.1f} ({ratio:.3f})",
        st["solves"],
        f"{wall:.1f}",
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N 200 at the default, not saved")
    args = ap.parse_args()
    default = DEFAULT_TIME_LIMIT_S
    n200 = "N 200, 8 km, 4 vehicles at once"
    runs = [
        (f"{n200}, T 400 s", vehicles_at_once(200, 8000.0, 400.0, 4), default),
        (f"{n200}, T 600 s", vehicles_at_once(200, 8000.0, 600.0, 4), default),
    ]
    if not args.quick:
        sorties = sorties_case(1000, 20000.0, 800.0, 30)
        runs[1:1] = [(f"{n200}, T 400 s", runs[0][1], 30.0)]
        runs += [("N 1000, 20 km, sorties, T 800 s", sorties, t) for t in (default, 30.0)]
    before = os.getloadavg()[0]
    rows = [run(name, sc, limit) for name, sc, limit in runs]
    header = ["case", "time limit s", "K", "routes: sorties used / lower bound",
              "longest flight s / lower bound (ratio)", "PyVRP runs", "s to plan"]  # fmt: skip
    body = (
        "## Fleet min-time (benchmarks/fleet_min_time.py)\n\n"
        "`--objective min-time` on a fleet: every sensor collected, the fewest sorties and then "
        "the shortest longest flight (vehicles at once: the shortest longest flight), each "
        "route within its T (fleetmintime.py): PyVRP's team orienteering over points of each "
        "disk with what it misses given a spare sortie, inserted into a (P4) route or covered; "
        "for sorties a bisection on their number; then the longest flight bisected (every "
        "route within a shrinking limit), (P4) per route. Lower bounds (plan.json `stats`): "
        "sorties from the length of a walk entering every disk (*length*) or from far disks "
        "no sortie enters two of; the longest flight from the hardest disk to reach, a pair "
        "one vehicle must share, or the walk's length. Radii 200 m, margin 0, seed 0, at most "
        "30 sorties allowed. s to plan: wall clock, model and bounds included (the machine's load "
        "below: times on a shared machine are longer and less steady).\n\n"
        + table(header, rows)
        + f"\n\n{load_average(before)}."
    )
    print(body)
    if not args.quick:
        write_section("fleet_min_time", body)


if __name__ == "__main__":
    main()
