"""The paper's setting flown by a plane (issue 12): missions/paper-n40.yaml (N = 40, r = 200 m,
V_max = 50 m/s, T = 400 s; for PX4, whose FW_AIRSPD_MAX stops at 40 m/s, the same 20 km at
40 m/s) in the built-in fixed wing of each ``--autopilot``, through our
MAVSDK code (``mavplan.harness.fly_builtin``), with the polyline plan and the turn-aware
plan (turn radius for ``--bank`` degrees at V_max), greedy, at each ``--margin``.

K flown and missed are the report's, on the telemetry; flight time is from the take-off roll
to the true track's closest pass by qF, against T plus the take-off (until at H and V_max
and past q0);
top speeds are the true track's, on the mission legs and during the take-off apart.

    .venv/bin/python benchmarks/fixedwing_flight.py            # the table, into RESULTS.md
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from benchmarks._results import table, write_section  # noqa: E402
from mavplan import mission, planning  # noqa: E402
from mavplan.harness import fly_builtin  # noqa: E402
from mavplan.scenario import load, turn_radius_for_bank  # noqa: E402
from mavplan.vehicle.speed import fit_to_vehicle  # noqa: E402

SCENARIO = ROOT / "missions" / "paper-n40.yaml"


def row(
    autopilot: str, label: str, plan: planning.Plan, margin: float, speedup: float
) -> list[object]:
    profile = mission.VehicleProfile(autopilot, "fixedwing", "loiter")
    m = mission.build(plan, profile)
    with tempfile.TemporaryDirectory() as out:
        f = fly_builtin(plan, m, out, speedup=speedup)
    r, uav = f.report, plan.scenario.uav
    missed = ", ".join(f"{sid} ({r['missed_by_m'][sid]:.1f} m)" for sid in r["missed"]) or "–"
    return [
        autopilot,
        label,
        f"{margin:g}",
        f"{plan.turn_radius_m:.0f}",
        r["k_planned"],
        r["k_flown"],
        missed,
        f"{f.flight_s:.1f} ({f.end_miss_m:.1f} m off qF)",
        f"{uav.flight_time_s:g} + {f.takeoff_s:.1f}",
        f"{f.top_speed_m_s(takeoff=False):.2f}",
        f"{f.top_speed_m_s(takeoff=True):.2f}",
        len(m.items),
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--margin", type=float, nargs="+", default=[10.0, 20.0, 30.0])
    ap.add_argument("--bank", type=float, default=30.0, help="bank angle of the plan's turns")
    ap.add_argument("--speedup", type=float, default=25.0)
    ap.add_argument("--autopilot", nargs="+", default=["ardupilot", "px4"])
    args = ap.parse_args()
    rows = []
    t0 = time.perf_counter()
    for autopilot in args.autopilot:
        sc, _ = fit_to_vehicle(load(SCENARIO), autopilot, "fixedwing")
        rho = turn_radius_for_bank(sc.uav.v_max_m_s, args.bank)
        turning = replace(sc, uav=replace(sc.uav, turn_radius_m=rho))
        for margin in args.margin:
            polyline = planning.plan(sc, "greedy", margin_m=margin)
            curve = planning.plan(turning, "greedy", margin_m=margin)
            for label, plan in (("polyline (rho = 0)", polyline), ("turn-aware", curve)):
                rows.append(row(autopilot, label, plan, margin, args.speedup))
                print(*rows[-1], sep=" | ")
    header = [
        "autopilot",
        "plan",
        "margin (m)",
        "rho (m)",
        "K planned",
        "K flown",
        "missed (by)",
        "flight (s)",
        "T + take-off (s)",
        "top speed, legs (m/s)",
        "top speed, take-off (m/s)",
        "items",
    ]
    body = (
        "## Fixed wing at the paper's 50 m/s (`benchmarks/fixedwing_flight.py`)\n\n"
        f"{SCENARIO.name}, greedy, the built-in fixed wing at speed-up {args.speedup:g}, end "
        "action loiter: ArduPlane (ROLL_LIMIT_DEG 65, L1 period 17 s, AIRSPEED_CRUISE and "
        "AIRSPEED_MAX set by the uploader for 50 m/s true airspeed, rounded up to whole "
        "equivalent m/s), PX4 (FW_R_LIM 50, NPFG period 10 s, FW_AIRSPD_MAX at most 40 m/s: "
        "planned, as `mavplan demo` does, for the same 20 km at 40 m/s, T = 500 s). The "
        "turn-aware plan "
        f"turns at rho = V_max^2 / (g tan {args.bank:g} deg) (`mavplan plan --vehicle "
        "fixedwing`'s default bank). "
        f"{len(rows)} flights in {time.perf_counter() - t0:.0f} s of wall time.\n\n"
        + table(header, rows)
    )
    print(write_section("fixedwing_flight", body))


if __name__ == "__main__":
    main()
