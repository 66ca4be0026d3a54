"""Issue 18 item 7: the paper scenario's turn-aware plan (50 m/s, 30 m margin) flown by the real
ArduPlane plane-jet SITL and by the built-in ArduPlane at several NAVL1_PERIOD values (a user's
own tuning, set before the flight), against what mavplan.vehicle.tracking predicts, the model
fit to these real flights.

Columns: the period and the L1 look-ahead over the turn radius (x); disks entered of those
planned; the legs q0 → qF (closest passes) in seconds, the model's prediction at the speed the
vehicle flew; the flown length beyond the plan's; the widest the track strays from the planned
curve, and the model's; the least depth inside a planned disk (negative: missed by so much);
the legs' top ground speed. Real SITL from its telemetry log, the built-in from its true track.

    MAVPLAN_SITL_DIR=../shared/sitl .venv/bin/python benchmarks/tracking_period.py \
        [--periods 12 17 20 22 27]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
import fw_sitl  # noqa: E402

from benchmarks._results import load_average, machine, table, write_section  # noqa: E402
from mavplan import flightlog, geometry, mission, report  # noqa: E402
from mavplan.harness import fly_builtin  # noqa: E402
from mavplan.vehicle import tracking  # noqa: E402


def measure(plan, period: float, t_s, xy, speed) -> list[object]:
    """One row from a track (times s, ENU m, ground speeds m/s) of ``plan`` at ``period``."""
    q0, qf = np.asarray(plan.scenario.start), np.asarray(plan.scenario.end)
    i0 = int(np.argmin(np.hypot(*(xy - q0).T)))
    i1 = i0 + int(np.argmin(np.hypot(*(xy[i0:] - qf).T)))
    legs = xy[i0 : i1 + 1]
    curve = geometry.sample_curve(plan.curve, math.radians(0.5))
    wide = geometry.polyline_distances(curve, legs).max()
    visited = [s for s in plan.scenario.sensors if s.id in plan.visited]
    depths = [s.radius_m - np.hypot(*(legs - (s.x_m, s.y_m)).T).min() for s in visited]
    entered = sum(d >= 0 for d in depths)
    model = tracking.predict(plan, period, 0.75, float(np.median(speed[i0:i1])))
    return [
        f"{period:g}",
        f"{model.l1_m / plan.turn_radius_m:.2f}",
        f"{entered}/{plan.k}",
        f"{t_s[i1] - t_s[i0]:.1f}",
        f"{model.legs_s:.1f}",
        f"{geometry.path_length(legs) - plan.length_m:+.0f}",
        f"{wide:.1f}",
        f"{model.wide_m:.1f}",
        f"{min(depths):.1f}",
        f"{speed[i0:i1].max():.1f}",
    ]


HEADER = [
    "NAVL1_PERIOD s",
    "L1/ρ",
    "K",
    "legs s",
    "model s",
    "length +m",
    "widest m",
    "model m",
    "least depth m",
    "top m/s",
]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--periods", type=float, nargs="+", default=[12, 17, 20, 22, 27])
    args = ap.parse_args(argv)
    if not os.environ.get("MAVPLAN_SITL_DIR"):
        print("set MAVPLAN_SITL_DIR to a folder of SITL builds (as ../shared/sitl)")
        return 2
    load = os.getloadavg()[0]
    plan = fw_sitl.jet_plan()
    m = mission.build(plan, fw_sitl.PLANE_JET.profile)
    rows = []
    for period in args.periods:  # one flight at a time: real SITL, then the built-in
        with tempfile.TemporaryDirectory() as tmp:
            fw_sitl.fly(fw_sitl.PLANE_JET, plan, Path(tmp), {"NAVL1_PERIOD": period})
            track = flightlog.read_flight(Path(tmp) / "flight.jsonl")
            xy = report.track_enu(track, plan)
            rows.append(["real", *measure(plan, period, track.t_s, xy, track.ground_speed_m_s)])
            print(rows[-1], flush=True)
            f = fly_builtin(
                plan, m, tmp, speedup=25.0, timeout_s=600.0, params={"NAVL1_PERIOD": period}
            )
            speed = np.hypot(f.track[:, 4], f.track[:, 5])
            rows.append(["built-in", *measure(plan, period, f.track[:, 0], f.track[:, 1:3], speed)])
            print(rows[-1], flush=True)
    body = (
        "## A plane's tracking period (issue 18 item 7)\n\n"
        f"{machine()}, {load_average(load)}. `benchmarks/tracking_period.py`: the paper "
        f"scenario planned for the jet (50 m/s, turn radius {plan.turn_radius_m:.1f} m, "
        f"{fw_sitl.JET_MARGIN_M:g} m margin; {plan.duration_s:.1f} s of legs), flown in still "
        "air by ArduPlane 4.7 plane-jet SITL (10x) and the built-in ArduPlane (25x) with "
        "NAVL1_PERIOD set before the flight (NAVL1_DAMPING 0.75), standing in the mission's "
        "heading; `model` is mavplan.vehicle.tracking at the speed flown.\n\n"
        + table(["vehicle", *HEADER], rows)
        + "\n\nThe period does not change the legs' speed (AIRSPEED_CRUISE rounds up to whole "
        "m/s of equivalent airspeed: 50.8 m/s true in SITL's air, 50.4 in the built-in's); it "
        "widens the turns, and from about 20 s the widest deviation passes the 30 m margin. "
        "Stood at heading 0 instead (what `sitl/ardupilot.sh --mission` did before; one "
        "flight on 2026-12-22, not rerun by this script), the real jet at 17 s never passed q0 "
        "on its climb-out, and the report, unable to split off the take-off, gave 426.2 s "
        "(roll to qF) and 55.7 m/s (the climb-out's overshoot): the issue's 426 s and 55.6 m/s."
    )
    print(f"wrote {write_section('tracking_period', body)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
