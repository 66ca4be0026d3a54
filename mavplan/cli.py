"""Command line: parse arguments, call the library, print, set the exit code.

Exit codes: 0 success, 2 bad input, 1 failure at run time. Tracebacks only with ``--debug``.
Heavy libraries (cvxpy, matplotlib, mavsdk) are imported inside the commands that use them.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import time
from pathlib import Path

from mavplan import __version__
from mavplan.errors import InputError, MavplanError

_STARTED = time.perf_counter()  # start-up = time from here to a plan, less the plan's runtime


# --------------------------------------------------------------------------- scenario
def _check_number(
    flag: str, value: float | None, unit: str, *, zero: bool = False, at_most: float | None = None
) -> None:
    """InputError naming ``--flag`` unless ``value`` (None: not given) is a number of ``unit``
    above 0 (at least 0 with ``zero``) and at most ``at_most``. The library checks each value
    again, naming the scenario's field; here the user hears of the flag they typed."""
    if value is None:
        return
    low = value >= 0 if zero else value > 0
    if not (math.isfinite(value) and low and (at_most is None or value <= at_most)):
        bound = ">= 0" if zero else "> 0"
        if at_most is not None:
            bound += f" and at most {at_most:g}"
        raise InputError(f"--{flag} must be {unit} {bound}, got {value:g}")


def cmd_scenario_random(args: argparse.Namespace) -> int:
    from mavplan.errors import InfeasibleError
    from mavplan.scenario import EXTENT_M, random_scenario, save

    _check_number("v-max", args.v_max, "a speed in m/s")
    _check_number("flight-time", args.flight_time, "a number of seconds")
    _check_number("radius", args.radius, "a radius in metres", at_most=EXTENT_M)
    _check_number("altitude", args.altitude, "a height in metres")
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


def _load_scenario(args: argparse.Namespace, fit: bool = False):
    """The scenario file with the overrides of ``args``; with ``fit``, flown at the vehicle's
    top speed when V_max is beyond it (``speed.fit_to_vehicle``, said on stdout). A fixed wing
    whose scenario gives no turn radius plans at ``scenario.DEFAULT_BANK_DEG`` at that speed;
    ``--turn-radius-m`` overrides both."""
    from mavplan import scenario
    from mavplan.errors import InfeasibleError

    _check_number("flight-time", args.flight_time, "a number of seconds")
    _check_number("radius", args.radius, "a radius in metres", at_most=scenario.EXTENT_M)
    _check_number(
        "turn-radius-m",
        args.turn_radius_m,
        "a radius in metres",
        zero=True,
        at_most=scenario.EXTENT_M,
    )
    sc = scenario.load(args.scenario)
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
            flight_time_s=args.flight_time, radius_m=args.radius, turn_radius_m=rho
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


def _plan_scenario(args: argparse.Namespace, sc=None):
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
    _check_number("margin-m", args.margin_m, "a number of metres", zero=True)
    if sc is None:
        sc = _load_scenario(args)
    with ProgressLine(f"planning ({method})") as bar:
        margin = args.margin_m
        if margin is None:
            margin = TURNING_MARGIN_M if sc.uav.turn_radius_m > 0 else DEFAULT_MARGIN_M
        return planning.plan(sc, method, progress=bar, margin_m=margin, **options)


def summary(plan, startup_s: float | None = None) -> str:
    """The one-screen text summary of a plan; ``startup_s``: the process's time before it, s."""
    sc = plan.scenario
    mse = "inf (nothing collected)" if plan.k == 0 else f"{plan.mse:.6g}"
    lines = [
        f"scenario   {sc.name}  ({sc.n} sensors)",
        f"method     {plan.method}",
        f"collected  K = {plan.k} of {sc.n}, weight {plan.weight:.6g} of {sum(sc.weights):.6g}",
        f"length     {plan.length_m:.1f} m of budget {sc.uav.budget_m:.1f} m",
        f"time       {plan.duration_s:.1f} s of T = {sc.uav.flight_time_s:g} s "
        f"at {sc.uav.v_max_m_s:g} m/s",
        f"MSE        {mse}",
        f"runtime    {plan.runtime_s:.3f} s",
    ]
    if plan.turn_radius_m > 0:
        lines.insert(4, f"turns      radius {plan.turn_radius_m:.1f} m: length counts every arc")
    if startup_s is not None:
        lines.append(f"start-up   {startup_s:.3f} s before planning (imports, scenario)")
    st = plan.stats
    if st.get("objective") == "min-time":
        lines[4] = f"time       {plan.duration_s:.1f} s: the shortest flight entering every disk"
    if "iterations" in st:
        lines.append(
            f"search     {st['iterations']} iterations, seed {st['seed']} (rerun with "
            f"--iterations {st['iterations']} reproduces it)"
        )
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


def cmd_plan(args: argparse.Namespace) -> int:
    plan = _plan_scenario(args)
    startup_s = time.perf_counter() - _STARTED - plan.runtime_s
    out = Path(args.output)
    missions = _write_outputs(plan, args, out)
    if args.json:
        print(json.dumps(plan.to_dict(), indent=2))
    else:
        print(summary(plan, startup_s))
        print(f"wrote      {out / 'plan.json'}, {out / 'plan.png'}")
        print(f"missions   {', '.join(str(m) for m in missions)}")
    return 0


# --------------------------------------------------------------------------- mission files
def _profile(args: argparse.Namespace):
    from mavplan.mission import VehicleProfile

    return VehicleProfile(
        firmware=args.firmware,
        vehicle=args.vehicle,
        end_action=args.end_action,
        acceptance_radius_m=args.acceptance_radius_m,
    )


def _write_outputs(plan, args: argparse.Namespace, out: Path) -> list[Path]:
    """plan.json, plan.png, and mission.plan, .waypoints, .geojson and .kml (returned) in
    ``out``. The mission is built first, so a plan that cannot become one writes nothing."""
    from mavplan import mission, plots
    from mavplan.api import write_mission_files

    m = mission.build(plan, _profile(args))
    plan.save(out / "plan.json")
    plots.save_plan_figure(plan, out / "plan.png")
    return write_mission_files(m, out, plan)


def cmd_export(args: argparse.Namespace) -> int:
    from mavplan import formats, mission
    from mavplan.planning import load_plan

    plan = load_plan(args.plan)
    ext = formats.EXTENSIONS[args.format]
    path = Path(args.output) if args.output else Path(args.plan).with_name(f"mission{ext}")
    if formats.format_of(path) != args.format:
        raise InputError(f"-o {path}: a {args.format} file must end in {ext}")
    m = mission.build(plan, _profile(args))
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


def _mission_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--firmware",
        choices=("px4", "ardupilot"),
        default="px4",
        help="autopilot the mission is for (default px4)",
    )
    p.add_argument(
        "--vehicle",
        choices=("multirotor", "fixedwing"),
        default="multirotor",
        help="airframe (default multirotor)",
    )
    p.add_argument(
        "--end-action",
        choices=("land", "rtl", "loiter"),
        default="land",
        help="after the end point: land there, return to launch, or loiter (default land)",
    )
    p.add_argument(
        "--acceptance-radius-m",
        type=float,
        default=5.0,
        metavar="M",
        help="waypoint acceptance radius, m (default 5)",
    )


# --------------------------------------------------------------------------- sim
def cmd_sim(args: argparse.Namespace) -> int:
    from mavplan.sim import SimVehicle, parse_home

    def show(t_s: float, severity: int, text: str) -> None:
        print(f"[{t_s:9.1f} s] {text}", flush=True)

    if args.mission and args.home:
        raise InputError("give --mission or --home, not both")
    home, heading, source = None, 0.0, ""
    if args.home:
        home, heading = parse_home(args.home)
    elif args.mission:
        home, heading, source = _mission_home(Path(args.mission))
    gcs_url = None if args.gcs_url == "none" else args.gcs_url
    sim = SimVehicle(
        autopilot=args.autopilot,
        vehicle=args.vehicle,
        url=args.url,
        speedup=args.speedup,
        loss=args.loss,
        home=home,
        heading_deg=heading,
        seed=args.seed,
        on_text=show,
        gcs_url=gcs_url,
    )
    o = sim.origin
    links = args.url if gcs_url is None else f"{args.url} and {gcs_url}"
    with sim:
        try:  # a Ctrl-C as soon as the line below is out stops as cleanly as a later one
            print(
                f"mavplan sim: {args.autopilot} {args.vehicle} at {o.lat_deg:.6f},"
                f"{o.lon_deg:.6f},{o.alt_m:g} heading {heading:g}{source} on {links}, "
                f"speedup {args.speedup:g}, loss {args.loss:g} (Ctrl-C stops)",
                flush=True,
            )
            sim.join()
        except KeyboardInterrupt:
            print("mavplan sim: stopped", flush=True)
    return 0


def _mission_home(path: Path) -> tuple[tuple[float, float, float], float, str]:
    """Home (lat_deg, lon_deg, alt_amsl_m) and start heading (compass degrees) of mission
    ``path``, and where the heading came from (a .plan or .waypoints keeps none: then from the
    .geojson written beside it, if there is one)."""
    from mavplan import formats

    m = formats.read(path)
    heading, source = m.start_heading_deg, f" (from {path})"
    beside = path.with_suffix(".geojson")
    if heading is None and path.suffix.lower() in (".plan", ".waypoints") and beside.exists():
        heading, source = formats.read(beside).start_heading_deg, f" (from {beside})"
    if heading is None:
        heading, source = 0.0, ""
    return (m.home_lat_deg, m.home_lon_deg, m.home_alt_m), heading, source


# --------------------------------------------------------------------------- fly
def cmd_upload(args: argparse.Namespace) -> int:
    from mavplan import vehicle

    up = vehicle.upload(
        vehicle.mission_file(args.mission),
        args.connect,
        v_max_m_s=args.v_max,
        timeout_s=args.timeout,
    )
    # the speed cap and its warning were said as they were set, in fly's words
    print(f"uploaded   {up.items} items to {up.firmware} {up.vehicle}, verified by download")
    return 0


def _fly_and_report(
    source,
    plan,
    url: str,
    log_path: Path,
    timeout_s: float,
    rate_hz: float,
    report_dir: Path | None,
) -> int:
    """Fly ``source`` with ``plan`` on ``url`` (shared by 'fly' and 'demo'), then report."""
    from mavplan import flightlog, report, vehicle

    result = vehicle.fly(source, plan, url, log_path, timeout_s=timeout_s, rate_hz=rate_hz)
    log = result.log
    if result.end == "interrupted":
        print(f"stopped    by Ctrl-C; the log keeps {log.samples} samples: {log_path}")
        return 130
    print(
        f"flight     {result.end}; {len(log.entries)} SNs entered, {log.samples} samples "
        f"logged to {log_path}"
    )
    if report_dir is not None:
        doc = report.write_report(flightlog.read_flight(log_path), plan, report_dir)
        print(report.summary(doc))
        print(f"wrote      {report_dir / 'report.json'}, report.png, report.html")
    return 0


def cmd_fly(args: argparse.Namespace) -> int:
    from mavplan import vehicle
    from mavplan.planning import load_plan

    plan = load_plan(args.plan)
    out = Path(args.output)
    return _fly_and_report(
        vehicle.mission_file(args.mission),
        plan,
        args.connect,
        out,
        args.timeout,
        args.rate,
        Path(args.report) if args.report else None,
    )


def cmd_log(args: argparse.Namespace) -> int:
    from mavplan import vehicle
    from mavplan.planning import load_plan

    plan = load_plan(args.plan)
    result = vehicle.log(plan, args.connect, args.output, timeout_s=args.timeout, rate_hz=args.rate)
    print(
        f"logged     {result.samples} samples to {result.path}; {len(result.entries)} of "
        f"{plan.k} planned SNs entered"
    )
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from mavplan import flightlog, report
    from mavplan.planning import load_plan

    plan = load_plan(args.plan)
    doc = report.write_report(flightlog.read_flight(args.flight), plan, args.output)
    print(report.summary(doc))
    out = Path(args.output)
    print(f"wrote      {out / 'report.json'}, {out / 'report.png'}, {out / 'report.html'}")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    from mavplan import formats
    from mavplan.sim import SimVehicle, free_udp_port

    out = Path(args.output)
    sc = _load_scenario(args, fit=not args.keep_v_max)
    plan = _plan_scenario(args, sc)
    startup_s = time.perf_counter() - _STARTED - plan.runtime_s
    files = _write_outputs(plan, args, out)
    print(summary(plan, startup_s))
    print(f"missions   {', '.join(str(m) for m in files)}")
    flown = formats.read(out / "mission.plan")  # fly what a user would load, as written
    # a .plan has no start heading: a plane stands in the one its GeoJSON gives, as it would
    heading = formats.read(out / "mission.geojson").start_heading_deg
    port = free_udp_port()
    with SimVehicle(
        autopilot=args.firmware,
        vehicle=args.vehicle,
        url=f"udpout://127.0.0.1:{port}",
        speedup=args.speedup,
        home=(flown.home_lat_deg, flown.home_lon_deg, flown.home_alt_m),
        heading_deg=heading or 0.0,
    ):
        print(f"vehicle    built-in {args.firmware} {args.vehicle}, speedup {args.speedup:g}")
        return _fly_and_report(
            flown,
            plan,
            f"udpin://127.0.0.1:{port}",
            out / "flight.jsonl",
            args.timeout,
            args.rate,
            out,
        )


def _link_options(p: argparse.ArgumentParser, connect: bool = True) -> None:
    if connect:
        p.add_argument(
            "--connect",
            default="udpin://0.0.0.0:14540",
            metavar="URL",
            help="MAVLink URL: udpin://HOST:PORT (default udpin://0.0.0.0:14540, where PX4 SITL "
            "and 'mavplan sim' send), udpout://, tcpout://HOST:PORT (ArduPilot SITL: "
            "tcpout://127.0.0.1:5760) or serial:///dev/ttyUSB0:57600",
        )
    p.add_argument(
        "--timeout", type=float, default=10.0, help="seconds to wait for a heartbeat (default 10)"
    )
    p.add_argument(
        "--rate",
        type=float,
        default=10.0,
        help="position samples per second to request (default 10)",
    )


def _plan_options(p: argparse.ArgumentParser) -> None:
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
        "default) or cvxpy (the paper's Algorithm 1 as written, (P4) through cvxpy; slow)",
    )
    p.add_argument(
        "--objective",
        choices=("max-weight", "min-time"),
        default="max-weight",
        help="max-weight: collect the most weight within T (default); min-time: the shortest "
        "flight that collects every sensor (ignores T; implies --method search)",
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
        "--turn-radius-m",
        type=float,
        metavar="R",
        help="minimum turn radius of the vehicle, m: plans a curve of lines and arcs a fixed "
        "wing can fly (default: the scenario's uav.turn_radius_m or uav.max_bank_deg; for "
        "--vehicle fixedwing without either, a 30° bank at V_max; 0 plans straight lines)",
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


# --------------------------------------------------------------------------- parser
class _HelpFormatter(argparse.HelpFormatter):
    """Says every option's default: a help text that names none gets ``(default X)``; one whose
    default is None or False (nothing given, a flag not set) gets nothing."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text, default = action.help or "", action.default
        if not action.option_strings or "default" in text:
            return text
        if default is None or default is False or default is argparse.SUPPRESS:
            return text
        shown = f"{default:g}" if isinstance(default, float) else default
        return f"{text} (default {shown})"


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser that takes any word starting with a minus and a digit as a value, not
    an option: ``--home -35.36,149.17,584`` and ``--flight-time -1e3`` (Python 3.11's argparse
    knows only plain negative numbers; newer ones use this same pattern). No option of mavplan
    starts with a digit; subcommand parsers inherit the class, and its help formatter, which
    says each option's default."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", _HelpFormatter)
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"-\.?\d")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="mavplan",
        description="Plan UAV data-collection flights over sensor networks, write the missions "
        "ground stations load, fly them on PX4/ArduPilot (or the built-in vehicle) and report.",
        epilog="Start with 'mavplan plan missions/paper-n40.yaml -o out'; "
        "'mavplan COMMAND --help' for each command.",
    )
    p.add_argument("--version", action="version", version=f"mavplan {__version__}")
    p.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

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
    _plan_options(pl)
    pl.add_argument("-o", "--output", default="out", help="output directory")
    pl.add_argument("--json", action="store_true", help="print plan.json to stdout")
    _mission_options(pl)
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
    _mission_options(ex)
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

    sm = sub.add_parser(
        "sim",
        help="run the built-in MAVLink vehicle (PX4 or ArduPilot flavour)",
        description="Run the built-in MAVLink vehicle until Ctrl-C: a PX4- or ArduPilot-like "
        "multirotor or fixed wing that sends to --url (PX4 SITL's API port) and, as PX4 SITL, "
        "to a ground station on --gcs-url, serving both.",
    )
    sm.add_argument(
        "--autopilot", choices=("px4", "ardupilot"), default="px4", help="(default px4)"
    )
    sm.add_argument(
        "--vehicle",
        choices=("multirotor", "fixedwing"),
        default="multirotor",
        help="(default multirotor)",
    )
    sm.add_argument("--speedup", type=float, default=1.0, help="clock speed factor (default 1)")
    sm.add_argument(
        "--loss", type=float, default=0.0, help="fraction of packets dropped each way (default 0)"
    )
    sm.add_argument(
        "--home",
        metavar="LAT,LON,ALT[,HEADING]",
        help="home, degrees and metres AMSL, and the compass heading it stands in (default 0)",
    )
    sm.add_argument(
        "--mission",
        metavar="FILE",
        help="stand at this mission's home, in its start heading (.geojson and .kml keep it; "
        "for a .plan or .waypoints, the .geojson beside it)",
    )
    sm.add_argument(
        "--url",
        default="udpout://127.0.0.1:14540",
        help="udpout://HOST:PORT (default udpout://127.0.0.1:14540, PX4 SITL's API port), "
        "udpin://HOST:PORT or tcpin://HOST:PORT",
    )
    sm.add_argument(
        "--gcs-url",
        default="udpout://127.0.0.1:14550",
        help="second link, for a ground station or a logger, as PX4 SITL's "
        "(default udpout://127.0.0.1:14550; none: no second link)",
    )
    sm.add_argument(
        "--seed", type=int, default=0, help="seed of the packet-loss generator (default 0)"
    )
    sm.set_defaults(func=cmd_sim)

    up = sub.add_parser(
        "upload",
        help="cap the speed, upload a mission and verify it by download",
        description="Cap the vehicle's speed, upload a mission file and verify it by "
        "downloading it again.",
    )
    up.add_argument("mission", help="mission file (.plan or .waypoints)")
    up.add_argument("--v-max", type=float, help="speed cap, m/s (default: the mission's speed)")
    _link_options(up)
    up.set_defaults(func=cmd_upload)

    fl = sub.add_parser(
        "fly",
        help="upload, arm, take off, fly the mission and log it",
        description="Upload a mission, arm, take off, fly it and log the flight (JSONL), "
        "optionally writing the coverage report.",
    )
    fl.add_argument("mission", help="mission file (.plan or .waypoints)")
    fl.add_argument("--plan", required=True, help="plan.json the mission was written from")
    fl.add_argument("-o", "--output", default="flight.jsonl", help="flight log to write, JSONL")
    fl.add_argument("--report", metavar="DIR", help="also write the coverage report into DIR")
    _link_options(fl)
    fl.set_defaults(func=cmd_fly)

    lg = sub.add_parser(
        "log",
        help="log a flight (JSONL) and show disk entries live; Ctrl-C stops",
        description="Log a flight someone else flies (JSONL) and show each disk entered as it "
        "happens; Ctrl-C stops.",
    )
    lg.add_argument("--plan", required=True, help="plan.json of the mission being flown")
    lg.add_argument("-o", "--output", default="flight.jsonl", help="flight log to write, JSONL")
    _link_options(lg)
    lg.set_defaults(func=cmd_log)

    rep = sub.add_parser(
        "report",
        help="coverage report of a flight log",
        description="The coverage report of a flight log against its plan: report.json, "
        "report.png and report.html.",
    )
    rep.add_argument(
        "flight",
        help="flight log: our .jsonl, a MAVLink .tlog (QGC, MAVProxy), or the autopilot's own "
        "log (ArduPilot .BIN, PX4 .ulg)",
    )
    rep.add_argument("--plan", required=True, help="plan.json of the mission flown")
    rep.add_argument("-o", "--output", default="out/report", help="output directory")
    rep.set_defaults(func=cmd_report)

    dm = sub.add_parser(
        "demo",
        help="plan a scenario, write its missions, fly them in the built-in vehicle, report",
        description="The whole chain in one command: plan a scenario, write its missions, fly "
        "the .plan in the built-in vehicle and write the coverage report.",
    )
    dm.add_argument("scenario", help="scenario file (.yaml or .json)")
    dm.add_argument("-o", "--output", default="out/demo", help="output directory")
    _plan_options(dm)
    dm.add_argument(
        "--speedup",
        type=float,
        default=50.0,
        help="built-in vehicle's clock speed factor (default 50)",
    )
    dm.add_argument(
        "--keep-v-max",
        action="store_true",
        help="plan and judge the flight with the scenario's V_max and T even when the vehicle "
        "cannot fly that fast (default: the same path budget at the vehicle's top speed)",
    )
    _mission_options(dm)
    _link_options(dm, connect=False)
    dm.set_defaults(func=cmd_demo)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except MavplanError as exc:
        if args.debug:
            raise
        print(f"mavplan: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("mavplan: interrupted", file=sys.stderr)
        return 130


def _entry() -> None:
    sys.exit(main())


if __name__ == "__main__":
    _entry()
