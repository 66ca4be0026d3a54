"""The README as a contract: its shell blocks run as a user types them, and the figures it quotes
are the ones measured.

Every ```sh block of README.md is run, command by command and in order, by ``readme_shell``
against the built-in vehicle, in a temporary copy of the repository's root (outputs such as
``out/paper`` land there). The commands are read from README.md at collection, so an edited
README is what is run. Ports are the README's own (udp 14540 and 14550, tcp 5760): one README
run at a time holds them (a lock file), and a run whose ports another program holds fails
saying so.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
import socket
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from readme_shell import ROOT, Command, Shell, commands, make_recipe

import sitl

pytestmark = pytest.mark.readme

RESULTS = ROOT / "benchmarks" / "RESULTS.md"
SITL_RUN_ENV = "MAVPLAN_README_SITL"
SITL_BUILDS = {"PX4_AUTOPILOT_DIR": "px4", "ARDUPILOT_DIR": "arducopter"}
"""The environment variable a README command sets to a SITL tree -> the build (tests/sitl.py)."""
GCS_URL = "udpin://0.0.0.0:14550"
PORTS = [(socket.SOCK_DGRAM, 14540), (socket.SOCK_DGRAM, 14550), (socket.SOCK_STREAM, 5760)]
"""What the README's commands listen on: fly's default, a second ground station, ArduPilot's."""
HEARD_S = 2.5
"""Wall seconds udp 14540 is listened to for another vehicle (a heartbeat a second) before."""

COMMANDS = commands()


def _sitl_build(command: Command) -> str | None:
    m = re.match(r"(\w+)=\S+\s", command.text)
    return SITL_BUILDS.get(m.group(1)) if m else None


def _skip_reason(command: Command) -> str | None:
    """Why ``command`` is not run here, or None."""
    if command.kind == "example":
        return f"{command.where} is an example to copy with one's own file ({command.comment})"
    if command.kind == "make" and command.text.split()[1:] == ["test"]:
        return "make test runs this suite: running it from inside the suite would recurse"
    block = [c for c in COMMANDS if c.block == command.block and c.line <= command.line]
    if any(_sitl_build(c) for c in block):  # the block's vehicle is a real autopilot
        if not os.environ.get(sitl.SITL_ENV):
            return f"real SITL: set {sitl.SITL_ENV} to a folder of SITL builds (as ../shared/sitl)"
        if not os.environ.get(SITL_RUN_ENV):
            return (
                "real SITL: this block flies the paper plan on a real autopilot for minutes, "
                f"beyond the suite's budget (tests/test_real_*.py fly the same launchers); "
                f"{SITL_RUN_ENV}=1 runs it"
            )
    return None


def _param(command: Command):
    marks = []
    reason = _skip_reason(command)
    if reason:
        marks.append(pytest.mark.skip(reason=reason))
    elif GCS_URL in command.text:
        # Delete this branch once the built-in vehicle sends to a ground station on udp 14550
        # as PX4 does (issue 21 item 9, branch sim): then strict makes the pass fail here.
        marks.append(
            pytest.mark.xfail(
                strict=True, reason="the built-in vehicle serves one ground station (14540)"
            )
        )
    return pytest.param(command, marks=marks, id=f"{command.where} {command.text[:60]}")


@pytest.fixture(scope="module")
def shell() -> Iterator[Shell]:
    """One terminal for the whole README, holding its ports; the vehicle stopped at the end."""
    lock = Path(tempfile.gettempdir()) / "mavplan-readme.lock"
    with lock.open("w") as held, tempfile.TemporaryDirectory(prefix="readme-") as tmp:
        fcntl.flock(held, fcntl.LOCK_EX)  # another README run on this machine: wait for it
        busy = [f"{'udp' if k == socket.SOCK_DGRAM else 'tcp'} {p}" for k, p in PORTS]
        busy = [b for b, (k, p) in zip(busy, PORTS, strict=True) if not sitl._free(k, p)]
        assert not busy, f"the README's ports are in use on this machine: {', '.join(busy)}"
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.bind(("0.0.0.0", 14540))
            s.settimeout(HEARD_S)
            with contextlib.suppress(TimeoutError):
                _, sender = s.recvfrom(1024)
                pytest.fail(f"a vehicle at {sender} already sends to udp 14540, the README's port")
        terminal = Shell(Path(tmp))
        try:
            yield terminal
        finally:
            terminal.stop_vehicle()


@pytest.mark.parametrize("command", [_param(c) for c in COMMANDS])
def test_readme_command(shell: Shell, command: Command) -> None:
    """Each README command runs as written (see tests/readme_shell.py for how)."""
    text = command.text
    build = _sitl_build(command)
    if build:
        name = re.match(r"\w+", text).group(0)
        text = re.sub(r"^\w+=\S+", f"{name}={sitl.build_dir(build)}", text)
    if command.kind == "make":
        for recipe in make_recipe(command.text.split()[1]):
            shell.run(recipe, command.where)
    elif command.kind == "vehicle":
        shell.start_vehicle(text, command.where)
    elif command.kind == "interrupted":
        shell.interrupted(text, command.where)
    else:
        shell.run(text, command.where)
