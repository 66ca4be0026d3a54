"""The command line as a user meets it: option values that start with a minus (southern and
western coordinates, negative numbers in any notation), and errors that name the flag typed."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import pytest

from mavplan.cli import main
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
        out, err = proc.communicate(timeout=30)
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
