"""The command line as a user meets it: option values that start with a minus (southern and
western coordinates, negative numbers in any notation), errors that name the flag typed, and
--help that gives every command a description and every option its default."""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from mavplan.cli import build_parser, main
from mavplan.sim import free_udp_port

PAPER = str(Path(__file__).parents[1] / "missions" / "paper-n40.yaml")


@pytest.mark.parametrize(
    "home",
    ["-35.363261,149.165230,584", "-34.603700,-58.381600,25", "-.500000,-.250000,0"],
)
def test_sim_takes_a_southern_home_as_a_separate_word(home):
    url = f"udpout://127.0.0.1:{free_udp_port()}"
    proc = subprocess.Popen(
        [sys.executable, "-m", "mavplan.cli", "sim", "--home", home, "--url", url],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        first = proc.stdout.readline()
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            out, err = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()  # a failed test leaves no vehicle behind
            proc.communicate()
            raise
    lat, lon, alt = (float(v) for v in home.split(","))
    assert first.startswith(f"mavplan sim: px4 multirotor at {lat:.6f},{lon:.6f},{alt:g} "), err
    assert proc.returncode == 0 and "mavplan sim: stopped" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["scenario", "random", "--area-m", "-4e3"], "--area-m must be > 0"),
        (["plan", PAPER, "--margin-m", "-1e-3"], "--margin-m must be a number of metres >= 0"),
        (["plan", PAPER, "--flight-time", "-5e1"], "--flight-time must be a number of seconds"),
    ],
)
def test_negative_numbers_reach_the_validation(argv, message, tmp_path, capsys):
    assert main([*argv, "-o", str(tmp_path / "out")]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--v-max", "-1"], "--v-max must be a speed in m/s > 0, got -1"),
        (["--flight-time", "nan"], "--flight-time must be a number of seconds > 0, got nan"),
        (["--radius", "0"], "--radius must be a radius in metres > 0 and at most 2e+07, got 0"),
        (["--altitude", "-100"], "--altitude must be a height in metres > 0, got -100"),
        (
            ["--flight-time", "100"],
            "--flight-time 100 s is below T_min = 113.137 s, the straight flight from corner "
            "to corner of --area-m 4000 at --v-max 50",
        ),
    ],
)
def test_scenario_random_errors_name_the_flag(argv, message, tmp_path, capsys):
    out = tmp_path / "s.yaml"
    assert main(["scenario", "random", *argv, "-o", str(out)]) == 2
    assert capsys.readouterr().err == f"mavplan: error: {message}\n" and not out.exists()


def _commands(parser: argparse.ArgumentParser, prefix: str = "mavplan"):
    """(name, parser) of every command and subcommand below ``parser``."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield f"{prefix} {name}", sub
                yield from _commands(sub, f"{prefix} {name}")


def test_every_command_has_a_description():
    for name, parser in _commands(build_parser()):
        assert parser.description, name


def test_help_gives_every_option_its_default_and_no_empty_one():
    checked = 0
    for name, parser in _commands(build_parser()):
        text = parser.format_help()
        assert "(default None)" not in text and "(default False)" not in text, name
        formatter = parser._get_formatter()
        for action in parser._actions:
            default = action.default
            if not action.option_strings or default in (None, argparse.SUPPRESS):
                continue
            if default is False:
                continue
            shown = " ".join(formatter._format_action(action).split())
            value = f"{default:g}" if isinstance(default, float) else str(default)
            assert "default" in shown and value in shown, (name, action.dest, shown)
            checked += 1
    assert checked > 30
