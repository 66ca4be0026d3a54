"""Command line: parse arguments, call the library, print, set the exit code.

Exit codes: 0 success, 2 bad input, 1 failure at run time. Tracebacks only with ``--debug``.
Heavy libraries (cvxpy, matplotlib, mavsdk) are imported inside the commands that use them.
``common`` holds what the commands share, ``plan`` the planning commands, ``flight`` those that
meet a vehicle, ``fleet`` what ``fly`` and ``report`` do with a fleet plan.
"""

from __future__ import annotations

import argparse
import re
import sys

from mavplan import __version__
from mavplan.cli import flight, plan
from mavplan.errors import MavplanError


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

    plan.add_commands(sub)
    flight.add_commands(sub)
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
