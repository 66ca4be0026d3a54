"""The fleet greedy and search (issue 19) on the paper's setup scaled: what the joint rounds and
the sequential plans collect, what is kept, against one vehicle alone, what the search adds,
and the time to plan.

Cases: missions/fleet-3.yaml (three copters, 36 sensors); N = 200 in 8 km × 8 km with 4
vehicles flying at once (the paper's corner-to-corner uav, launch points 30 m apart); N = 1000
in 20 km × 20 km with 10 sorties of one vehicle. Radii 200 m (the example: its own 50 m),
margin 0.

    .venv/bin/python benchmarks/fleet_greedy.py            # the table, into RESULTS.md
    .venv/bin/python benchmarks/fleet_greedy.py --quick    # the two small cases, printed only
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from benchmarks._results import load_average, table, write_section  # noqa: E402
from mavplan import planning  # noqa: E402
from mavplan import scenario as S  # noqa: E402

SEARCH_TARGET_S = 30.0  # issue 19: the time to plan for search


def vehicles_at_once(n: int, side_m: float, t_s: float, vehicles: int) -> S.Scenario:
    doc = S.random_scenario(n, side_m, seed=1, flight_time_s=t_s).to_dict()
    uav = doc.pop("uav")
    fleet = [
        {"id": f"v{i + 1}", **uav, "start_m": [uav["start_m"][0] + 30.0 * i, uav["start_m"][1]]}
        for i in range(vehicles)
    ]
    return S.from_dict({**doc, "fleet": fleet})


def sorties_case(n: int, side_m: float, t_s: float, sorties: int) -> S.Scenario:
    doc = S.random_scenario(n, side_m, seed=1, flight_time_s=t_s).to_dict()
    return S.from_dict({**doc, "sorties": sorties})


def cases(quick: bool) -> list[tuple[str, S.Scenario]]:
    out = [
        ("fleet-3.yaml, 3 copters", S.load(ROOT / "missions" / "fleet-3.yaml")),
        ("N 200, 8 km, 4 vehicles, T 400 s", vehicles_at_once(200, 8000.0, 400.0, 4)),
    ]
    if not quick:
        out.append(("N 1000, 20 km, 10 sorties, T 800 s", sorties_case(1000, 20000.0, 800.0, 10)))
    return out


def timed(sc: S.Scenario, *args: str) -> tuple[Any, float, float]:
    """``planning.plan(sc, *args)``, its wall-clock and its CPU seconds."""
    t0, c0 = time.perf_counter(), time.process_time()
    found = planning.plan(sc, *args)
    return found, time.perf_counter() - t0, time.process_time() - c0


def run(name: str, sc: S.Scenario) -> list[object]:
    fleet, fleet_s, fleet_cpu = timed(sc)
    alone, alone_s, _ = timed(sc.vehicle_scenario(sc.fleet_ids[0]))
    searched, search_s, search_cpu = timed(sc, "search")
    w = fleet.stats["candidate_weights"]
    (sequential,) = (v for k, v in w.items() if k.startswith("sequential"))
    return [
        name,
        sc.n,
        f"{alone.k} ({alone_s:.1f} s)",
        f"{w['joint']:g}",
        f"{sequential:g}",
        f"**{fleet.k}** ({fleet.stats['kept']})",
        f"{fleet_s:.1f} ({fleet_cpu:.1f})",
        f"{searched.stats['search_weight']:g}",
        f"**{searched.k}** ({searched.stats['kept']})",
        f"{search_s:.1f} ({search_cpu:.1f})",
    ]


def verdict(rows: list[list[object]]) -> str:
    """One line: the search's time against issue 19's 30 s, case by case."""
    slow = [f"{r[0]}: {r[-1]} s" for r in rows if float(str(r[-1]).split()[0]) > SEARCH_TARGET_S]
    if not slow:
        return f"Target: search <= {SEARCH_TARGET_S:g} s on every case: met."
    return f"Target: search <= {SEARCH_TARGET_S:g} s: missed on " + "; ".join(slow) + "."


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the two small cases, not saved")
    args = ap.parse_args()
    before = os.getloadavg()[0]
    rows = [run(name, sc) for name, sc in cases(args.quick)]
    header = ["case", "N", "one vehicle: K (time)", "joint K", "sequential K", "greedy K", "s",
              "orienteering K", "search K", "s"]  # fmt: skip
    body = (
        "## Fleet greedy (benchmarks/fleet_greedy.py)\n\n"
        "K of the joint rounds (each round the cheapest insertion over every route) and of the "
        "sequential plan (first the vehicle whose own single greedy collects most, then each "
        "other the whole single greedy over what the ones before it left); the fleet keeps "
        "the better. One vehicle: "
        "the fleet's first vehicle alone. *Search* (`--method search`, its default 10 s): "
        "PyVRP's team orienteering over points of each disk, (P4) per route, the better of "
        "that (*orienteering K*) and the greedy kept, so its s holds the fleet greedy's again. "
        "s: the whole fleet plan, wall clock (in brackets its CPU seconds), on a machine whose "
        "2 cores other sessions share (the load below); the search's orienteering runs for its "
        "wall-clock limit, so a loaded machine gives it fewer iterations.\n\n"
        + table(header, rows)
        + f"\n\n{load_average(before)}. {verdict(rows)}"
    )
    print(body)
    if not args.quick:
        write_section("fleet_greedy", body)


if __name__ == "__main__":
    main()
