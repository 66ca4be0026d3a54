"""The commands that meet a vehicle: ``sim``, ``upload``, ``fly``, ``log``, ``report`` and
``demo`` (a fleet plan's ``fly`` and ``report``: ``fleet.py``)."""

from __future__ import annotations

import argparse
import threading
import time
from pathlib import Path

from mavplan.cli.common import (
    CONNECT_HELP,
    DEFAULT_CONNECT,
    STARTED,
    check_direction,
    check_number,
    link_options,
    mission_options,
)
from mavplan.cli.fleet import connections, fly_fleet_plan, report_fleet
from mavplan.cli.plan import load_scenario, plan_options, plan_scenario, summary, write_outputs
from mavplan.errors import InputError


# --------------------------------------------------------------------------- sim
def cmd_sim(args: argparse.Namespace) -> int:
    from mavplan.sim import SimVehicle, parse_home

    announced = threading.Event()  # the vehicle's texts come after the line that says it runs

    def show(t_s: float, severity: int, text: str) -> None:
        announced.wait()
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
        wind=_sim_wind(args),
        gust_m_s=args.wind_gust_m_s,
    )
    o = sim.origin
    links = args.url if gcs_url is None else f"{args.url} and {gcs_url}"
    with sim:
        try:  # a Ctrl-C as soon as the line below is out stops as cleanly as a later one
            print(
                f"mavplan sim: {args.autopilot} {args.vehicle} at {o.lat_deg:.6f},"
                f"{o.lon_deg:.6f},{o.alt_m:g} heading {heading:g}{source} on {links}, "
                f"speedup {args.speedup:g}, loss {args.loss:g}{_air_text(args)} (Ctrl-C stops)",
                flush=True,
            )
            announced.set()
            sim.join()
        except KeyboardInterrupt:
            print("mavplan sim: stopped", flush=True)
        finally:
            announced.set()  # a vehicle thread waiting to say something can stop
    return 0


def _sim_wind(args: argparse.Namespace):
    """The Wind of ``sim --wind-speed-m-s --wind-from-deg`` (both or neither), or None."""
    from mavplan.wind import Wind

    speed, from_deg = args.wind_speed_m_s, args.wind_from_deg
    check_number("wind-speed-m-s", speed, "a speed in m/s", zero=True)
    check_direction("wind-from-deg", from_deg)
    check_number("wind-gust-m-s", args.wind_gust_m_s, "a speed in m/s", zero=True)
    if speed is None and from_deg is None:
        return None
    if speed is None or from_deg is None:
        raise InputError("give --wind-speed-m-s and --wind-from-deg together")
    return Wind(speed, from_deg % 360.0)


def _air_text(args: argparse.Namespace) -> str:
    """How the air blows, for the start line ("" in still air)."""
    wind = _sim_wind(args)
    text = "" if wind is None else f", wind {wind.describe()}"
    return text + (f", gusts σ {args.wind_gust_m_s:g} m/s" if args.wind_gust_m_s else "")


def _mission_home(path: Path) -> tuple[tuple[float, float, float], float, str]:
    """Home (lat_deg, lon_deg, alt_amsl_m) and heading (compass degrees: the mission's, from
    home to its first waypoint, 0 without one) of the mission ``path``, and where the heading
    came from."""
    from mavplan import formats

    m = formats.read(path)
    home = (m.home_lat_deg, m.home_lon_deg, m.home_alt_m)
    if m.start_heading_deg is None:
        return home, 0.0, ""
    return home, m.start_heading_deg, f" (from {path})"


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
    from mavplan.planning import FleetPlan, load_any_plan

    plan = load_any_plan(args.plan)
    connect = connections(args.connect)
    if isinstance(plan, FleetPlan):
        return fly_fleet_plan(args, plan, connect)
    if args.mission is None:
        raise InputError(
            "give the mission file to fly: the mission.plan (or .waypoints) 'mavplan plan' "
            f"wrote beside {args.plan}"
        )
    if isinstance(connect, dict):
        raise InputError(
            f"--connect {', '.join(f'{k}=...' for k in connect)}: a single vehicle's plan "
            "flies on one connection, --connect URL"
        )
    out = Path(args.output or "flight.jsonl")
    return _fly_and_report(
        vehicle.mission_file(args.mission),
        plan,
        connect or DEFAULT_CONNECT,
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
    from mavplan.planning import FleetPlan, load_any_plan

    plan = load_any_plan(args.plan)
    out = Path(args.output)
    if isinstance(plan, FleetPlan):
        report_fleet(plan, args.flight, args.flights or [], out)
    else:
        if args.flights:
            raise InputError(
                f"--flight ID=PATH ties a log to a route of a fleet plan; {args.plan} is one "
                "vehicle's: give its log alone"
            )
        if len(args.flight) != 1:
            raise InputError(
                f"{args.plan} is one vehicle's plan: give one flight log, got {len(args.flight)}"
            )
        doc = report.write_report(flightlog.read_flight(args.flight[0]), plan, out)
        print(report.summary(doc))
    print(f"wrote      {out / 'report.json'}, {out / 'report.png'}, {out / 'report.html'}")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    from mavplan import formats
    from mavplan.harness import airframe_params
    from mavplan.sim import SimVehicle, free_udp_port

    out = Path(args.output)
    sc = load_scenario(args, fit=not args.keep_v_max)
    plan = plan_scenario(args, sc)
    startup_s = time.perf_counter() - STARTED - plan.runtime_s
    files = write_outputs(plan, args, out)
    print(summary(plan, startup_s))
    print(f"missions   {', '.join(str(m) for m in files)}")
    flown = formats.read(out / "mission.plan")  # fly what a user would load, as written
    port = free_udp_port()
    with SimVehicle(
        autopilot=args.firmware,
        vehicle=args.vehicle,
        url=f"udpout://127.0.0.1:{port}",
        speedup=args.speedup,
        home=(flown.home_lat_deg, flown.home_lon_deg, flown.home_alt_m),
        heading_deg=flown.start_heading_deg or 0.0,
        params=airframe_params(plan, flown),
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


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Add this module's commands to the subcommands ``sub`` of the top parser."""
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
        help="stand at this mission's home, in its heading (from home to its first waypoint)",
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
        "--seed",
        type=int,
        default=0,
        help="seed of the packet-loss and turbulence generators (default 0)",
    )
    sm.add_argument(
        "--wind-speed-m-s",
        type=float,
        metavar="S",
        help="steady wind, m/s, as SITL's SIM_WIND_SPD (weaker below 60 m, as there); with "
        "--wind-from-deg",
    )
    sm.add_argument(
        "--wind-from-deg",
        type=float,
        metavar="D",
        help="compass direction the wind blows from, degrees (SIM_WIND_DIR)",
    )
    sm.add_argument(
        "--wind-gust-m-s",
        type=float,
        default=0.0,
        metavar="G",
        help="turbulence as SITL's SIM_WIND_TURB: standard deviation, m/s (default 0)",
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
    link_options(up)
    up.set_defaults(func=cmd_upload)

    fl = sub.add_parser(
        "fly",
        help="upload, arm, take off, fly the mission and log it",
        description="Upload a mission, arm, take off, fly it and log the flight (JSONL), "
        "optionally writing the coverage report. A fleet plan flies every vehicle at once, or "
        "its sorties one after another (Enter between them).",
    )
    fl.add_argument(
        "mission",
        nargs="?",
        help="mission file (.plan or .waypoints); none for a fleet plan, which flies each "
        "vehicle's <plan folder>/<id>/mission.plan",
    )
    fl.add_argument("--plan", required=True, help="plan.json the mission was written from")
    fl.add_argument(
        "-o",
        "--output",
        help="flight log to write, JSONL (default flight.jsonl); for a fleet a folder, one "
        "<id>.jsonl per vehicle or sortie (default: the plan's folder)",
    )
    fl.add_argument(
        "--report",
        metavar="DIR",
        help="also write the coverage report into DIR (a fleet: each vehicle's in DIR/<id>)",
    )
    fl.add_argument(
        "--connect",
        action="append",
        metavar="URL|ID=URL|FILE.yaml",
        help=f"{CONNECT_HELP}. A fleet flying at once: ID=URL for each vehicle (repeated), or a "
        "YAML file mapping each id to its URL; sorties: one URL",
    )
    link_options(fl, connect=False)
    fl.set_defaults(func=cmd_fly)

    lg = sub.add_parser(
        "log",
        help="log a flight (JSONL) and show disk entries live; Ctrl-C stops",
        description="Log a flight someone else flies (JSONL) and show each disk entered as it "
        "happens; Ctrl-C stops.",
    )
    lg.add_argument("--plan", required=True, help="plan.json of the mission being flown")
    lg.add_argument("-o", "--output", default="flight.jsonl", help="flight log to write, JSONL")
    link_options(lg)
    lg.set_defaults(func=cmd_log)

    rep = sub.add_parser(
        "report",
        help="coverage report of a flight log, or of a fleet's logs",
        description="The coverage report of a flight log against its plan: report.json, "
        "report.png and report.html. With a fleet's plan.json, one report of all its routes: "
        "each route's log given as --flight ID=PATH (a route without one is reported as not "
        "flown), or one log per route in the fleet's order.",
    )
    rep.add_argument(
        "flight",
        nargs="*",
        metavar="LOG",
        help="flight log: our .jsonl, a MAVLink .tlog (QGC, MAVProxy), or the autopilot's own "
        "log (ArduPilot .BIN, PX4 .ulg); for a fleet, one per route in the fleet's order",
    )
    rep.add_argument(
        "--flight",
        dest="flights",
        action="append",
        metavar="ID=PATH",
        help="a fleet route's log (repeated, any format); a route left out is reported as not "
        "flown",
    )
    rep.add_argument("--plan", required=True, help="plan.json of the mission or fleet flown")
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
    plan_options(dm)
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
    mission_options(dm)
    link_options(dm, connect=False)
    dm.set_defaults(func=cmd_demo)
