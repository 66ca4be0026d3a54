"""``benchmarks/wind.py`` section copter: real ArduCopter SITL flying plans made for its wind
(and the still-air plan in it)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from benchmarks._results import table, write_section
from benchmarks._wind_sitl import HOME_CMAC, Flown, airspeeds_m_s, fly_cli, plan_cli, workdir
from mavplan import flightlog, report
from mavplan.geodesy import Origin
from mavplan.scenario import Scenario, random_scenario, save
from mavplan.wind import Wind

COPTER_AIRSPEED_M_S = 10.3
"""ArduCopter SITL quad's top airspeed (issue 18: GUIDED, a 25 m/s velocity setpoint, still air)."""
COPTER_SPEEDUP = 20.0
"""As tests/test_real_ardupilot.py flies it."""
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


def section_copter(
    directions: list[float], contrast: list[float], keep: Path | None, timeout_s: float
) -> None:
    """Section copter: RESULTS.md's ``wind_copter``, plans for 5 m/s from ``directions`` and the
    still-air plan in 5 m/s from ``contrast`` (V_max 8), and V_max 10 in 10 m/s."""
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
