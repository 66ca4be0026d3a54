"""``benchmarks/wind.py`` sections jet and plane: real ArduPlane SITL (plane-jet, plane) flying
turn-aware plans made for its wind, judged up to the pass of qF."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from benchmarks._results import table, write_section
from benchmarks._wind_sitl import HOME_CMAC, ROOT, Flown, airspeeds_m_s, fly_cli, plan_cli, workdir
from mavplan import airspeeds, flightlog, formats, mission, report
from mavplan.geodesy import Origin
from mavplan.planning.result import Plan
from mavplan.scenario import Scenario, load, random_scenario, save
from mavplan.wind import Wind

JET_SPEEDUP = 10.0
"""As tests/fw_sitl.py flies it."""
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
    """The plan's predicted time (s) from q0 to the mission waypoint ``item``: the airspeed
    schedule's time (``predicted_flight_s`` is its time to the end) to the point of its polyline
    nearest ``item``, by distance along that leg (the mission's own schedule, which starts at the
    take-off, may put its points in elsewhere on the same legs)."""
    sc = p.scenario
    path = mission.fixed_wing_path(p)[0]
    pts, at = airspeeds.vertex_times_s(sc, path, mission.FIXED_WING_MIN_LEG_M)
    x = np.concatenate(sc.frame().to_enu(np.array([item.lat_deg]), np.array([item.lon_deg])))
    a, leg = pts[:-1], np.diff(pts, axis=0)
    frac = np.clip(np.einsum("ij,ij->i", x - a, leg) / np.maximum((leg**2).sum(axis=1), 1e-9), 0, 1)
    k = int(np.argmin(np.linalg.norm(a + frac[:, None] * leg - x, axis=1)))
    return float(at[k] + frac[k] * (at[k + 1] - at[k]))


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
    "Each mission flies the airspeed schedule its plan is timed with (`mavplan.airspeeds`: "
    "slowdowns set early enough for `uav.airspeed_decel_m_s2`, here the default 0.7 m/s², where "
    "the jet sheds about 1.1, so `fly` says it slows earlier than it needs; speed-ups once the "
    "turn onto the faster leg is flown; legs aimed 0.9 m/s below V_max; the plan fitted to T "
    "less 2 %): the legs' top is 0.986-1.014 V_max (the run before, at commit 1686c93, a slower "
    "airspeed set 4 s ahead: 1.024-1.046) and the legs 0.8-2.0 % over the prediction, for 28-31 "
    "sensors where that run planned 29-33. "
    "In 15 m/s (more than a tenth of V_max, from 24-180° off the start heading's nose in every "
    "direction) each mission takes off into the wind (`mavplan.takeoff`), its take-off 57.8-86.0 "
    "s at up to 49.6 m/s over the ground. What the dataflash logs of the run at commit 2afeb8a "
    "showed of it: stood into the wind the parked jet is neither blown along nor turned, lifts "
    "off 69-72 m from where it stood, holds the course it stood in (ArduPlane's Holding course "
    "within 0.4° of the wind's direction) and overshoots H by 31-33 m; after 1123 m of "
    "climb-out, an arc of the plan's 441.6 m turn radius and 750 m of approach it passes q0 "
    "0.3-2.5 m off, on its line, level, at the first leg's airspeed. Every planned disk was "
    "entered, the legs kept T and the prediction and the speed cap, at airspeeds inside the "
    "window, in all eight directions. The run at commit b24ac92, "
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
"""What section jet's table showed (its run of 2026-12-22 at commit f2d53b5). The take-off's
details: the dataflash logs at 2afeb8a; before: the section at b24ac92, the weathervane angles
from its stand-back missions of 0-135° flown again that day."""


def section_jet(directions: list[float], keep: Path | None, timeout_s: float) -> None:
    """Section jet: RESULTS.md's ``wind_jet``, the paper scenario in 15 m/s from ``directions``."""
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
    "direction; its mission flies the airspeed schedule the plan is timed with "
    "(`mavplan.airspeeds`, `uav.airspeed_decel_m_s2` 0.7 m/s² by default: ArduPlane's TECS "
    "brings its airspeed demand down at 0.9·g·TECS_SINK_MIN / cruise, AP_TECS "
    "`_update_speed_demand`, 0.78 m/s² on this SITL's `plane`, and the airspeed follows 0.6-0.7 "
    "m/s² behind it; slowdowns set early enough for that over as many legs as it takes, "
    "speed-ups once the turn onto the faster leg is flown, legs aimed 0.9 m/s below V_max, the "
    "plan fitted to T less 2 %). Every planned disk was entered, the legs kept T and the "
    "prediction (+0.1 to +3.4 %) at airspeeds inside the window, and from 45°, 225° and 315° "
    "the cap (1.001-1.032 V_max); from 135° the top, 21.5 m/s (1.077), came in a steep turn "
    "downwind at the least airspeed the schedule asks (the dataflash log of the same mission "
    "flown before: banked 45-49° correcting a 37 m cross-track error, NAVL1_PERIOD 15 in "
    "plane.parm, "
    "ArduPlane's stall prevention raised its demand to about 13 m/s, and 8 m/s of tailwind "
    "took it over). The cost is K: 9-11 of 15, where the run before (commit 1686c93, a slower "
    "airspeed set 4 s ahead of its leg) planned 13 in every direction and flew 1.13-1.19 V_max: "
    "5-10 s after each step down (22.6-23.0 m/s), and from 225° 1.1 s after a step up on the "
    "chord of a turn (23.7 m/s: a leg's airspeed item is in force from the waypoint before it, "
    "where the plane starts turning onto it). Until commit 286b8ec this table read the legs "
    "5.4-7.0 % faster than predicted: their prediction took off only the plan's first segment, "
    "where they start at the mission's first waypoint after q0. Not met: the cap from 135°; "
    "next, the least airspeed a turn asks raised by its load factor at the bank the autopilot "
    "may fly there (stall prevention), or turns kept off downwind at the least airspeed."
)
"""What section plane's table showed (its run of 2026-12-22 at commit f2d53b5); the run before
and the bank from 135° from the flights and dataflash logs of that day."""


def section_plane(directions: list[float], keep: Path | None, timeout_s: float) -> None:
    """Section plane: RESULTS.md's ``wind_plane``, ``plane_scenario()`` in 8 m/s from
    ``directions``."""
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
