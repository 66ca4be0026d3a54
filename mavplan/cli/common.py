"""What the commands share: the process's start time, the flag checks and the option groups
of the mission files and of the MAVLink link."""

from __future__ import annotations

import argparse
import math
import time

from mavplan.errors import InputError

STARTED = time.perf_counter()  # start-up = time from here to a plan, less the plan's runtime
"""When the command line started (``time.perf_counter``, s)."""


def check_number(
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


def check_direction(flag: str, value: float | None) -> None:
    """InputError naming ``--flag`` unless ``value`` (None: not given) is a finite compass
    direction in degrees."""
    if value is not None and not math.isfinite(value):
        raise InputError(f"--{flag} must be a compass direction in degrees, got {value:g}")


def mission_options(p: argparse.ArgumentParser) -> None:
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


DEFAULT_CONNECT = "udpin://0.0.0.0:14540"
"""Where PX4 SITL and 'mavplan sim' send: the link of every command by default."""
CONNECT_HELP = (
    f"MAVLink URL: udpin://HOST:PORT (default {DEFAULT_CONNECT}, where PX4 SITL and 'mavplan "
    "sim' send), udpout://, tcpout://HOST:PORT (ArduPilot SITL: tcpout://127.0.0.1:5760) or "
    "serial:///dev/ttyUSB0:57600"
)


def link_options(p: argparse.ArgumentParser, connect: bool = True) -> None:
    if connect:
        p.add_argument("--connect", default=DEFAULT_CONNECT, metavar="URL", help=CONNECT_HELP)
    p.add_argument(
        "--timeout", type=float, default=10.0, help="seconds to wait for a heartbeat (default 10)"
    )
    p.add_argument(
        "--rate",
        type=float,
        default=10.0,
        help="position samples per second to request (default 10)",
    )


def profile(args: argparse.Namespace):
    from mavplan.mission import VehicleProfile

    return VehicleProfile(
        firmware=args.firmware,
        vehicle=args.vehicle,
        end_action=args.end_action,
        acceptance_radius_m=args.acceptance_radius_m,
    )
