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

This script is the command line; the sections are in ``_wind_planning.py`` (k, speed),
``_wind_copter.py`` (copter) and ``_wind_fixedwing.py`` (jet, plane), what the SITL sections
share (``mavplan plan`` / ``fly`` as a user runs them, SITL's wind) in ``_wind_sitl.py``.

    .venv/bin/python benchmarks/wind.py --sections k,speed
    MAVPLAN_SITL_DIR=../shared/sitl .venv/bin/python benchmarks/wind.py --sections copter
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
from benchmarks._wind_copter import COPTER_DIRECTIONS_DEG, section_copter  # noqa: E402
from benchmarks._wind_fixedwing import (  # noqa: E402
    JET_WIND_FROM_DEG,
    PLANE_WIND_FROM_DEG,
    section_jet,
    section_plane,
)
from benchmarks._wind_planning import REPEAT_BUDGET_S, section_k, section_speed  # noqa: E402
from benchmarks._wind_sitl import FLY_TIMEOUT_S, SITL_ENV  # noqa: E402

SECTIONS = ("k", "speed", "copter", "jet", "plane")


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
