"""The planning commands: ``scenario random``, ``plan``, ``export`` and ``reproduce``, and the
plan summary they print."""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from mavplan.cli.common import STARTED, check_direction, check_number, mission_options, profile
from mavplan.errors import InputError


def cmd_scenario_random(args: argparse.Namespace) -> int:
    from mavplan.errors import InfeasibleError
    from mavplan.scenario import EXTENT_M, random_scenario, save

    check_number("v-max", args.v_max, "a speed in m/s")
    check_number("flight-time", args.flight_time, "a number of seconds")
    check_number("radius", args.radius, "a radius in metres", at_most=EXTENT_M)
    check_number("altitude", args.altitude, "a height in metres")
    try:
        sc = random_scenario(
            args.sensors,
            args.area_m,
            args.seed,
            v_max_m_s=args.v_max,
            flight_time_s=args.flight_time,
            radius_m=args.radius,
            altitude_m=args.altitude,
        )
    except InfeasibleError:
        t_min = math.sqrt(2) * args.area_m / args.v_max
        raise InfeasibleError(
            f"--flight-time {args.flight_time:g} s is below T_min = {t_min:.6g} s, the straight "
            f"flight from corner to corner of --area-m {args.area_m:g} at --v-max {args.v_max:g}"
        ) from None
    save(sc, args.output)
    print(f"wrote {args.output}: {sc.n} sensors in {args.area_m:g} m square, seed {args.seed}")
    return 0


# --------------------------------------------------------------------------- plan
DEFAULT_MARGIN_M = 10.0
TURNING_MARGIN_M = 30.0
"""The default margin of a plan with a turn radius: ArduPlane's plane-jet at 50 m/s flew its
441 m arcs 19-40 m outside (L1 period 12-17 s) and missed a disk by 8-31 m at a 10 m margin,
none at 30 m; the built-in ArduPlane missed one by 7.7 m at 10 m, none at 20 or 30 m."""


def load_scenario(args: argparse.Namespace, fit: bool = False):
    """The scenario file with the overrides of ``args``; with ``fit``, flown at the vehicle's
    top speed when V_max is beyond it (``speed.fit_to_vehicle``, said on stdout). A fixed wing
    whose scenario gives no turn radius plans at ``scenario.DEFAULT_BANK_DEG`` at that speed;
    ``--turn-radius-m`` overrides both."""
    from mavplan import scenario
    from mavplan.errors import InfeasibleError

    check_number("flight-time", args.flight_time, "a number of seconds")
    check_number("radius", args.radius, "a radius in metres", at_most=scenario.EXTENT_M)
    check_number(
        "turn-radius-m",
        args.turn_radius_m,
        "a radius in metres",
        zero=True,
        at_most=scenario.EXTENT_M,
    )
    check_number("wind-speed-m-s", args.wind_speed_m_s, "a speed in m/s", zero=True)
    check_direction("wind-from-deg", args.wind_from_deg)
    sc = scenario.load(args.scenario)
    if fit and sc.fleet:
        raise InputError(
            f"{args.scenario}: a fleet; this command flies one vehicle (plan the fleet with "
            "'mavplan plan', each vehicle's mission files in its own folder)"
        )
    if fit:
        from mavplan.vehicle.speed import fit_to_vehicle

        t_s = sc.uav.flight_time_s
        sc, note = fit_to_vehicle(sc, args.firmware, args.vehicle)
        if note:
            print(f"speed      {note} (--keep-v-max keeps T = {t_s:g} s)")
    rho = args.turn_radius_m
    if rho is None and args.vehicle == "fixedwing" and sc.uav.turn_radius_m == 0:
        rho = scenario.turn_radius_for_bank(sc.uav.v_max_m_s, scenario.DEFAULT_BANK_DEG)
    try:
        return sc.with_overrides(
            flight_time_s=args.flight_time,
            radius_m=args.radius,
            turn_radius_m=rho,
            wind_speed_m_s=args.wind_speed_m_s,
            wind_from_deg=args.wind_from_deg,
        )
    except InfeasibleError:
        if args.flight_time is None:
            raise
        raise InfeasibleError(
            f"--flight-time {args.flight_time:g} s is below T_min = |end − start| / v_max = "
            f"{sc.uav.t_min_s:.6g} s ({args.scenario})"
        ) from None


FLAGS = {
    "objective": "--objective",
    "solver": "--solver",
    "seed": "--seed",
    "time_limit_s": "--time-limit",
    "iterations": "--iterations",
}
"""The flag of each planning option of ``mavplan.plan``."""


def plan_scenario(args: argparse.Namespace, sc=None):
    """Plan ``sc`` (default: the scenario file of ``args`` with its overrides) as ``args`` say;
    a flag the method does not take is refused, naming the method that takes it."""
    from mavplan import planning
    from mavplan.api import method_options
    from mavplan.progress import ProgressLine

    given = {name: getattr(args, flag[2:].replace("-", "_")) for name, flag in FLAGS.items()}
    method, options, refused = method_options(args.method, **given)
    if refused:
        name, value, owner = refused[0]
        shown = f"{value:g}" if isinstance(value, float) else value
        raise InputError(f"{FLAGS[name]} {shown} needs --method {owner}, not {method!r}")
    check_number("margin-m", args.margin_m, "a number of metres", zero=True)
    check_number("layer-m", args.layer_m, "a height in metres", zero=True)
    if sc is None:
        sc = load_scenario(args)
    if sc.fleet:
        if args.layer_m is not None:
            options["layer_m"] = args.layer_m
    elif args.layer_m is not None:
        raise InputError(f"--layer-m {args.layer_m:g} needs a fleet scenario (fleet: or sorties:)")
    with ProgressLine(f"planning ({method})") as bar:
        margin = args.margin_m
        if margin is None:
            margin = TURNING_MARGIN_M if sc.uav.turn_radius_m > 0 else DEFAULT_MARGIN_M
        return planning.plan(sc, method, progress=bar, margin_m=margin, **options)


def summary(plan, startup_s: float | None = None) -> str:
    """The one-screen text summary of a plan; ``startup_s``: the process's time before it, s."""
    import numpy as np

    sc = plan.scenario
    st = plan.stats
    mse = "inf (nothing collected)" if plan.k == 0 else f"{plan.mse:.6g}"
    length = f"length     {plan.length_m:.1f} m of budget {sc.uav.budget_m:.1f} m"
    duration = (
        f"time       {plan.duration_s:.1f} s of T = {sc.uav.flight_time_s:g} s "
        f"at {sc.uav.v_max_m_s:g} m/s"
    )
    if not sc.wind.calm:
        length = f"length     {plan.length_m:.1f} m (the budget is T: every leg timed in the wind)"
        duration = (
            f"time       {plan.duration_s:.1f} s of T = {sc.uav.flight_time_s:g} s in the wind, "
            f"ground speed at most {sc.uav.v_max_m_s:g} m/s"
        )
    if sc.uav.cornering is not None:  # mavplan.cornering
        duration += f", from rest to rest, slowing for each corner at {sc.uav.accel_m_s2:g} m/s²"
    if st.get("objective") == "min-time":
        duration = f"time       {plan.duration_s:.1f} s: the shortest flight entering every disk"
    lines = [
        f"scenario   {sc.name}  ({sc.n} sensors)",
        f"method     {plan.method}",
        f"collected  K = {plan.k} of {sc.n}, weight {plan.weight:.6g} of {sum(sc.weights):.6g}",
        length,
        duration,
        f"MSE        {mse}",
        f"runtime    {plan.runtime_s:.3f} s",
    ]
    if not sc.wind.calm:
        air = sc.leg_timer().airspeeds(np.diff(plan.timing_points, axis=0))
        lines.insert(
            5,
            f"wind       {sc.wind.describe()}: airspeed {air.min():.1f}-{air.max():.1f} m/s "
            f"(the airframe's limit {sc.uav.airspeed_max_m_s:g})",
        )
    if plan.turn_radius_m > 0:
        turns = f"turns      radius {plan.turn_radius_m:.1f} m: length counts every arc"
        if "max_bank_deg" in st:
            turns += f"; in the wind they need up to {st['max_bank_deg']:.1f}° of bank"
        lines.insert(4, turns)
    lines += _run_lines(st, startup_s)
    if "greedy_k" in st:
        lines.append(f"greedy     K = {st['greedy_k']}, weight {st['greedy_weight']:.6g}")
    if plan.stats.get("margin_m"):
        lines.insert(
            3,
            f"margin     {plan.stats['margin_m']:g} m: K = {plan.stats['k_within_margin']} "
            "entered at least that deep",
        )
        warning = _margin_warning(sc, plan.stats["margin_m"])
        if warning:
            lines.insert(4, warning)
    return "\n".join(lines)


def _margin_warning(sc, margin_m: float) -> str | None:
    """A warning line when ``margin_m`` (m) shrinks disks of ``sc`` by more than half their
    radius (radii below twice the margin, e.g. a scenario in other units than metres), else None."""
    from mavplan.planning import shrink_radii

    true, planned = sc.radii, shrink_radii(sc, margin_m).radii
    hit = planned < true / 2
    if not hit.any():
        return None
    cut = 100 * (1 - planned[hit] / true[hit])
    return (
        f"warning    --margin-m {margin_m:g} shrinks {int(hit.sum())} of {sc.n} disks by more "
        f"than half: by {_span(cut, '.0f')} % (radius {_span(true[hit])} m planned as "
        f"{_span(planned[hit])} m); --margin-m 0 plans the true disks"
    )


def _span(values, spec: str = ".3g") -> str:
    """``"a"`` or ``"a–b"``: the least and greatest of ``values`` formatted by ``spec``."""
    lo, hi = format(min(values), spec), format(max(values), spec)
    return lo if lo == hi else f"{lo}–{hi}"


def _run_lines(st: dict, startup_s: float | None) -> list[str]:
    """The summary's start-up line (``startup_s``, when given) and, for a search bounded by
    its iterations, how to reproduce it."""
    lines = []
    if startup_s is not None:
        lines.append(f"start-up   {startup_s:.3f} s before planning (imports, scenario)")
    if "iterations" in st:
        lines.append(
            f"search     {st['iterations']} iterations, seed {st['seed']} (rerun with "
            f"--iterations {st['iterations']} reproduces it)"
        )
    return lines


def fleet_summary(fleet, startup_s: float | None = None) -> str:
    """The text summary of a FleetPlan: the fleet's totals, then one line per route."""
    from mavplan.planning.fleet import SEPARATION_WARN_M

    sc, st = fleet.scenario, fleet.stats
    kind = f"{sc.sorties} sorties" if sc.sorties else f"{len(fleet.routes)} vehicles at once"
    mse = "inf (nothing collected)" if fleet.k == 0 else f"{fleet.mse:.6g}"
    lines = [
        f"scenario   {sc.name}  ({sc.n} sensors, {kind})",
        f"method     {fleet.method} (fleet)",
        f"collected  K = {fleet.k} of {sc.n}, weight {fleet.weight:.6g} of {sum(sc.weights):.6g}",
    ]
    if st.get("objective") == "min-time":
        lines.append(_min_time_line(fleet))
    margin = fleet.routes[0].stats.get("margin_m")
    if margin:
        lines.append(f"margin     {margin:g} m (every disk planned that much smaller)")
    speed, at = "at", "at V_max"
    if any(v.uav.cornering is not None for v in sc.fleet):
        at = "as timed with the corners"
    if not sc.wind.calm:
        lines.append(f"wind       {sc.wind.describe()}: every leg of every route timed in it")
        speed, at = "in the wind, ground speed at most", "as timed in the wind"
    width = max(5, *(len(vid) + 1 for vid in fleet.ids))  # sortie-10 stays apart from K
    for vid, r in zip(fleet.ids, fleet.routes, strict=True):
        u = r.scenario.uav
        own = len({s for s in r.waypoint_sensors if s is not None})
        lines.append(
            f"route {vid:<{width}s}K = {r.k} ({own} its own), length {r.length_m:.1f} m, "
            f"time {r.duration_s:.1f} s of T = {u.flight_time_s:g} s {speed} "
            f"{u.v_max_m_s:g} m/s, altitude {u.altitude_m:g} m"
            + (f", turns of radius {u.turn_radius_m:g} m" if u.turn_radius_m > 0 else "")
            + (f", corners at {u.accel_m_s2:g} m/s²" if u.cornering is not None else "")
        )
    times = [r.duration_s for r in fleet.routes]
    lines.append(
        f"total      length {sum(r.length_m for r in fleet.routes):.1f} m, flight time "
        f"{sum(times):.1f} s (the longest flight {max(times):.1f} s)"
    )
    lines.append(f"MSE        {mse}")
    if "min_separation_m" in st:
        a, b = st["min_separation_between"]
        gap = st["min_separation_m"]
        lines.append(
            f"separation {gap:.1f} m at least, horizontally ({a} and {b}, "
            f"{st['min_separation_at_s']:.1f} s after a common departure {at})"
        )
        if gap < SEPARATION_WARN_M:
            lines.append(
                f"warning    {a} and {b} come within {gap:.1f} m of each other (below "
                f"{SEPARATION_WARN_M:g} m): they rely on their altitude layers"
            )
    lines.append(f"runtime    {fleet.runtime_s:.3f} s")
    lines += _run_lines(st, startup_s)
    return "\n".join(lines)


def _min_time_line(fleet) -> str:
    """The summary line of a fleet's min-time plan: sorties and the longest flight, each with
    its lower bound."""
    st = fleet.stats
    longest = (
        f"the longest flight {st['makespan_s']:.1f} s (lower bound "
        f"{st['makespan_lower_bound_s']:.1f} s)"
    )
    if not fleet.scenario.sorties:
        return f"min-time   every sensor collected, {longest}"
    return (
        f"min-time   every sensor in {fleet.scenario.sorties} sorties (lower bound "
        f"{st['sorties_lower_bound']}, at most {st['sorties_allowed']} allowed), {longest}"
    )


def cmd_plan(args: argparse.Namespace) -> int:
    plan = plan_scenario(args)
    startup_s = time.perf_counter() - STARTED - plan.runtime_s
    out = Path(args.output)
    fleet = plan.scenario.fleet
    missions = (write_fleet_outputs if fleet else write_outputs)(plan, args, out)
    if args.json:
        print(json.dumps(plan.to_dict(), indent=2))
    else:
        print((fleet_summary if fleet else summary)(plan, startup_s))
        print(f"wrote      {out / 'plan.json'}, {out / 'plan.png'}")
        print(f"missions   {', '.join(str(m) for m in missions)}")
    return 0


# --------------------------------------------------------------------------- mission files
def write_outputs(plan, args: argparse.Namespace, out: Path) -> list[Path]:
    """plan.json, plan.png, and mission.plan, .waypoints, .geojson and .kml (returned) in
    ``out``. The mission is built first, so a plan that cannot become one writes nothing."""
    from mavplan import mission, plots
    from mavplan.api import write_mission_files

    m = mission.build(plan, profile(args))
    plan.save(out / "plan.json")
    plots.save_plan_figure(plan, out / "plan.png")
    return write_mission_files(m, out, plan)


def write_fleet_outputs(fleet, args: argparse.Namespace, out: Path) -> list[Path]:
    """plan.json and plan.png of the fleet in ``out``, and each route's mission files in
    ``out/<id>/`` (returned). Every mission is built first: a route that cannot become one
    writes nothing."""
    from mavplan import mission, plots
    from mavplan.api import write_mission_files

    missions = [mission.build(r, profile(args)) for r in fleet.routes]
    fleet.save(out / "plan.json")
    plots.save_fleet_figure(fleet, out / "plan.png")
    return [
        path
        for vid, m, r in zip(fleet.ids, missions, fleet.routes, strict=True)
        for path in write_mission_files(m, out / vid, r)
    ]


def cmd_export(args: argparse.Namespace) -> int:
    from mavplan import formats, mission
    from mavplan.planning import load_plan

    plan = load_plan(args.plan)
    ext = formats.EXTENSIONS[args.format]
    path = Path(args.output) if args.output else Path(args.plan).with_name(f"mission{ext}")
    if formats.format_of(path) != args.format:
        raise InputError(f"-o {path}: a {args.format} file must end in {ext}")
    m = mission.build(plan, profile(args))
    formats.write(m, path, plan=plan)
    print(f"wrote {path}: {len(m.items)} mission items, {m.profile.firmware} {m.profile.vehicle}")
    return 0


# --------------------------------------------------------------------------- reproduce
def cmd_reproduce(args: argparse.Namespace) -> int:
    from mavplan import experiments
    from mavplan.progress import ProgressLine, say

    if args.layouts < 1:
        raise InputError(f"--layouts must be at least 1, got {args.layouts}")
    setup = experiments.Setup(layouts=args.layouts, solver=args.solver)
    with ProgressLine("reproducing") as bar:
        summary = experiments.reproduce(args.output, setup, progress=bar, on_figure=say)
    out = Path(args.output)
    f2 = summary["fig2"]
    print(
        f"Fig. 2 (T = {setup.t_fig2_s:g} s): "
        + ", ".join(f"{m} K = {v['k']}" for m, v in f2.items())
    )
    for fig in ("fig3a", "fig3b"):
        c = summary[f"{fig}_mean"]
        gs, sz = c["greedy_vs_strip"], c["strip_vs_zigzag"]
        print(
            f"{fig} (mean of {setup.layouts}): greedy > strip at {gs['greater']}, = at "
            f"{gs['equal']}, < at {gs['less']} points; strip > zig-zag at {sz['greater']}, = at "
            f"{sz['equal']}, < at {sz['less']}; largest gain {c['max_gain']:.1f} at "
            f"{c['x_at_max_gain']:g}, largest ratio {c['max_ratio']:.2f} at {c['x_at_max_ratio']:g}"
        )
        if "search_vs_greedy" in c:
            sg = c["search_vs_greedy"]
            print(
                f"{fig} (mean of {setup.layouts}): search > greedy at {sg['greater']}, = at "
                f"{sg['equal']}, < at {sg['less']} points; largest gain {c['search_max_gain']:.1f} "
                f"at {c['x_at_search_max_gain']:g}"
            )
    print(
        f"wrote {out}/fig2, fig3a, fig3b (.png, .csv) and summary.json in {summary['runtime_s']} s"
    )
    return 0


def plan_options(p: argparse.ArgumentParser) -> None:
    """The planning options shared by 'plan' and 'demo'."""
    p.add_argument(
        "--method",
        help="greedy (the paper's, default), strip, zigzag or search (best plan in --time-limit)",
    )
    p.add_argument(
        "--solver",
        choices=("fast", "cvxpy"),
        default="fast",
        help="--method greedy: fast (incremental insertion with certified (P4) prices, "
        "default; in a wind Algorithm 1 as written with (P4) by Clarabel directly) or cvxpy "
        "(the paper's Algorithm 1 as written, (P4) through cvxpy; slow)",
    )
    p.add_argument(
        "--objective",
        choices=("max-weight", "min-time"),
        default="max-weight",
        help="max-weight: collect the most weight within T (default); min-time: the shortest "
        "flight that collects every sensor (ignores T; implies --method search); for a fleet, "
        "every sensor in the fewest sorties, then the shortest longest flight, each within T",
    )
    p.add_argument("--seed", type=int, help="random seed of --method search (default 0)")
    p.add_argument(
        "--time-limit",
        type=float,
        metavar="S",
        help="seconds --method search iterates after its greedy start (default 5)",
    )
    p.add_argument(
        "--iterations",
        type=int,
        metavar="N",
        help="stop --method search after N iterations: same seed and N give the same plan "
        "(default: stop at --time-limit)",
    )
    p.add_argument(
        "--flight-time", type=float, metavar="S", help="override T, s (default: the scenario's)"
    )
    p.add_argument(
        "--radius",
        type=float,
        metavar="M",
        help="override every sensor's radius, m (default: the scenario's)",
    )
    p.add_argument(
        "--wind-speed-m-s",
        type=float,
        metavar="S",
        help="plan in a steady wind of S m/s (default: the scenario's wind, else calm)",
    )
    p.add_argument(
        "--wind-from-deg",
        type=float,
        metavar="D",
        help="compass direction the wind blows from, degrees (default: the scenario's, else 0)",
    )
    p.add_argument(
        "--turn-radius-m",
        type=float,
        metavar="R",
        help="minimum turn radius of the vehicle, m: plans a curve of lines and arcs a fixed "
        "wing can fly (default: the scenario's uav.turn_radius_m or uav.max_bank_deg; for "
        "--vehicle fixedwing without either, a 30° bank at V_max; 0 plans straight lines)",
    )
    p.add_argument(
        "--layer-m",
        type=float,
        metavar="M",
        help="a fleet whose vehicles fly at once: each vehicle M metres above the one before "
        "it in the fleet's order (one that gives its own altitude keeps it; default 10; 0 "
        "flies all at their own altitudes)",
    )
    p.add_argument(
        "--margin-m",
        type=float,
        metavar="M",
        help="plan against disks shrunk by M metres so a real autopilot still enters them: "
        "GPS error (~3 m) + cross-track error (~2 m) + the corner a pass-through waypoint cuts "
        "(up to the acceptance radius, 5 m); 0 gives the paper's exact optimum (default 10, "
        "30 for a plan with a turn radius: a real plane flies its arcs 20-40 m wide)",
    )


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Add this module's commands to the subcommands ``sub`` of the top parser."""
    sc = sub.add_parser(
        "scenario",
        help="create scenario files",
        description="Create scenario files (YAML or JSON) that 'mavplan plan' reads.",
    )
    scs = sc.add_subparsers(dest="scenario_command", required=True, metavar="KIND")
    r = scs.add_parser(
        "random",
        help="the paper's random setup for any seed",
        description="The paper's random setup: sensors uniform in a square centred on the "
        "origin, start and end at opposite corners (-a/2, -a/2) and (a/2, a/2).",
    )
    r.add_argument("--sensors", type=int, default=40, help="number of sensors (default 40)")
    r.add_argument("--area-m", type=float, default=4000.0, help="side a of the square, m")
    r.add_argument("--seed", type=int, default=0, help="seed of the sensor layout")
    r.add_argument("--v-max", type=float, default=50.0, help="top speed, m/s (default 50)")
    r.add_argument("--flight-time", type=float, default=400.0, help="T, s (default 400)")
    r.add_argument("--radius", type=float, default=200.0, help="disk radius, m (default 200)")
    r.add_argument("--altitude", type=float, default=100.0, help="H above home, m (default 100)")
    r.add_argument("-o", "--output", required=True, help="scenario file to write (.yaml/.json)")
    r.set_defaults(func=cmd_scenario_random)

    pl = sub.add_parser(
        "plan",
        help="plan a trajectory for a scenario",
        description="Plan a trajectory for a scenario: print its summary and write plan.json, "
        "plan.png and the mission files (.plan, .waypoints, .geojson, .kml) into the output "
        "directory.",
    )
    pl.add_argument("scenario", help="scenario file (.yaml or .json)")
    plan_options(pl)
    pl.add_argument("-o", "--output", default="out", help="output directory")
    pl.add_argument("--json", action="store_true", help="print plan.json to stdout")
    mission_options(pl)
    pl.set_defaults(func=cmd_plan)

    ex = sub.add_parser(
        "export",
        help="write a mission file from a plan.json",
        description="Write one mission file, for a firmware and airframe, from a plan.json.",
    )
    ex.add_argument("plan", help="plan.json written by 'mavplan plan'")
    ex.add_argument(
        "--format",
        choices=("plan", "waypoints", "geojson", "kml"),
        required=True,
        help="QGroundControl .plan, Mission Planner .waypoints, GeoJSON or KML",
    )
    ex.add_argument("-o", "--output", help="file to write (default mission.<ext> beside plan.json)")
    mission_options(ex)
    ex.set_defaults(func=cmd_export)

    rp = sub.add_parser(
        "reproduce",
        help="the paper's Fig. 2, 3(a) and 3(b) as PNG and CSV",
        description="Redo the paper's numerical section: Fig. 2, 3(a) and 3(b) as PNG and CSV, "
        "and summary.json, over the bundled layout and random ones.",
    )
    rp.add_argument("-o", "--output", default="out/reproduce", help="output directory")
    rp.add_argument(
        "--layouts", type=int, default=20, help="random layouts to average over (default 20)"
    )
    rp.add_argument(
        "--solver", choices=("fast", "cvxpy"), default="fast", help="(P4) solver (default fast)"
    )
    rp.set_defaults(func=cmd_reproduce)
