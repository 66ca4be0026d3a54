"""Issue 19's Flights target on real autopilots: three ArduCopter SITL instances flying
tests/data/fleet-sitl-3.yaml at once, and two PX4 SIH instances flying fleet-sitl-2.yaml, each
fleet planned by ``mavplan plan`` and flown by one ``mavplan fly --connect ID=URL ...``: the
same flights and measurements as tests/test_real_fleet.py (tests/fleet_sitl.py).

One row per vehicle: its altitude layer, disks entered of those planned, top ground speed
against V_max, the flight from departure to the arrival at its end against the plan's time and
T (the climb before and the landing after apart), and its closest approach to another vehicle
of the fleet; below each table, the fleet's planned separation against the one flown.

    MAVPLAN_SITL_DIR=../shared/sitl .venv/bin/python benchmarks/fleet_flights.py [--runs N]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
import fleet_sitl  # noqa: E402

from benchmarks._results import load_average, table, write_section  # noqa: E402

FLEETS = [
    ("ArduCopter 4.7 x3", fleet_sitl.ARDUCOPTERS),
    ("PX4 1.17 SIH x2", fleet_sitl.PX4S),
]


def targets(f: fleet_sitl.FleetFlight, vid: str) -> str:
    """Which of the Flights targets one vehicle meets: every planned disk, top ground speed
    within V_max + 5 %, the flight within T, and the fleet's separation."""
    v, uav = f.flights[vid], f.flights[vid].route.scenario.uav
    missed = []
    if v.report["missed"]:
        missed.append("disks")
    if v.top_m_s > fleet_sitl.SPEED_CAP * uav.v_max_m_s:
        missed.append("speed")
    if not v.legs_s <= uav.flight_time_s:
        missed.append("T")
    if f.flown_separation[0] < f.planned_separation[0] - fleet_sitl.SEPARATION_TOL_M:
        missed.append("separation")
    return "yes" if not missed else "**no** (" + ", ".join(missed) + ")"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=1, help="flights per fleet (default 1)")
    args = ap.parse_args(argv)
    if not os.environ.get("MAVPLAN_SITL_DIR"):
        print("set MAVPLAN_SITL_DIR to a folder of SITL builds (as ../shared/sitl)")
        return 2
    before = os.getloadavg()[0]
    rows, notes, overrun = [], [], {}
    for label, fleet in FLEETS:
        for run in range(args.runs):
            with tempfile.TemporaryDirectory() as tmp:
                f = fleet_sitl.fly(fleet, Path(tmp))
            for vid, row in f.rows():
                rows.append([label, run + 1, vid, *row, targets(f, vid)])
                print(rows[-1], flush=True)
                v = f.flights[vid]
                overrun.setdefault(label, []).append(v.legs_s / v.route.duration_s - 1.0)
            (planned, pair, at), (flown, flown_pair) = f.planned_separation, f.flown_separation
            notes.append(
                f"{label}, run {run + 1}: separation planned {planned:.1f} m ({' and '.join(pair)}"
                f", {at:.1f} s after a common departure), flown {flown:.1f} m at equal times "
                f"({' and '.join(flown_pair)}); ready {f.start_wall_s:.1f} s, flown "
                f"{f.fly_wall_s:.1f} s of wall time at {fleet.speedup:g}x"
            )
    header = ["fleet", "run", "vehicle", *fleet_sitl.HEADER, "targets met"]
    body = (
        "## Fleets on real autopilots (`benchmarks/fleet_flights.py`)\n\n"
        "Issue 19's Flights target: three ArduCopter SITL instances at once on "
        "tests/data/fleet-sitl-3.yaml, two PX4 SIH at once on fleet-sitl-2.yaml (36 sensors in "
        "600 m x 600 m, r = 30 m, V_max 10 m/s, T = 100 s, launch points at corners of the "
        "field, each copter back to its own; altitude layers 10 m apart), planned by `mavplan "
        "plan` (greedy, 10 m margin) and flown by one `mavplan fly --plan plan.json --connect "
        "ID=URL ...`. Times are vehicle seconds: *flight* from the departure to the arrival at "
        "the route's end (report.analyse), the climb before it and the landing after it apart, "
        "so the target *flight ≤ T + take-off and landing* is *flight ≤ T*. Each copter is "
        "timed with its corners (`uav.accel_m_s2`, `jerk_m_s3`, `corner_radius_m` of the "
        "scenarios, mavplan.cornering): *planned s* is that time. The closest approach is of two "
        "tracks whenever flown (a lower bound of their separation at equal times); the "
        "separation flown is at equal times on the ground's clock (when our logs received each "
        "sample), against the plan's at equal times from a common departure. Targets: every "
        "planned disk entered, top ground speed ≤ 1.05 V_max, flight ≤ T, separation flown ≥ "
        "the planned minimum − 5 m.\n\n"
        + table(header, rows)
        + "\n\n"
        + "\n".join(f"- {n}" for n in notes)
        + f"\n\n{load_average(before)}.\n\n"
        "Flight against planned: "
        + ", ".join(
            f"{label} {100 * min(o):+.0f} to {100 * max(o):+.0f} %" for label, o in overrun.items()
        )
        + ". Before the corners were timed (the plan flew every leg at V_max and turned on the "
        "spot; run 2026-12-22 10:26 UTC, commit 0409770) the same fleets planned K = 33 "
        "(ArduCopter) and 17 (PX4) and flew 7-41 % and 31-33 % longer than planned: 114.8, "
        "84.4, 124.0 s and 133.4, 103.2 s, four of five over T = 100 s. The corners cost "
        "the K above: each route's straight plan is planned for a shorter T' (fleet.py).\n"
    )
    print(f"wrote {write_section('fleet_flights', body)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
