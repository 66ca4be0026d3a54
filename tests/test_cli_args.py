"""Option values that start with a minus: southern and western coordinates, negative numbers in
any notation. Through the real command line, as a user types them."""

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
        (["plan", PAPER, "--margin-m", "-1e-3"], "margin_m must be"),
        (["plan", PAPER, "--flight-time", "-5e1"], "flight_time_s must be"),
    ],
)
def test_negative_numbers_reach_the_validation(argv, message, tmp_path, capsys):
    assert main([*argv, "-o", str(tmp_path / "out")]) == 2
    assert message in capsys.readouterr().err
