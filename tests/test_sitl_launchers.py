"""The ``sitl/`` launchers: bad set-ups are refused with the reason, and each real build given in
MAVPLAN_SITL_DIR starts through its launcher at the home asked for (flights: test_real_*)."""

from __future__ import annotations

import math
import os
import subprocess

import pytest

import sitl

HOME = (-35.363261, 149.165230, 584.0)


def run_launcher(script: str, *args: str, **env: str) -> subprocess.CompletedProcess:
    clean = {k: v for k, v in os.environ.items() if k not in ("ARDUPILOT_DIR", "PX4_AUTOPILOT_DIR")}
    return subprocess.run(
        ["bash", str(sitl.LAUNCHERS / script), *args],
        env={**clean, **env},
        capture_output=True,
        text=True,
        timeout=30,
    )


@pytest.mark.parametrize(
    ("script", "args", "env", "says"),
    [
        ("ardupilot.sh", ["copter", "--home", "1,2,3"], {}, "set ARDUPILOT_DIR"),
        (
            "ardupilot.sh",
            ["copter", "--home", "1,2,3"],
            {"ARDUPILOT_DIR": "/nonexistent"},
            "no arducopter SITL binary at /nonexistent/bin/arducopter",
        ),
        ("ardupilot.sh", ["boat", "--home", "1,2,3"], {}, "usage"),
        (
            "ardupilot.sh",
            ["copter", "--home", "1,2,3", "--instance", "x"],
            {},
            "--instance must be a number",
        ),
        ("px4_sih.sh", ["--home", "1,2,3"], {}, "set PX4_AUTOPILOT_DIR"),
        (
            "px4_sih.sh",
            ["--home", "1,2,3"],
            {"PX4_AUTOPILOT_DIR": "/nonexistent"},
            "no PX4 SITL binary at /nonexistent/build/px4_sitl_default/bin/px4",
        ),
        ("px4_sih.sh", ["--home", "1,2,3", "--vehicle", "boat"], {}, "--vehicle must be"),
        ("px4_sih.sh", ["--mission", "x.txt"], {}, "neither a .plan nor a .waypoints"),
    ],
)
def test_a_launcher_refuses_a_bad_setup_with_the_reason(script, args, env, says):
    done = run_launcher(script, *args, **env)
    assert done.returncode == 2, done
    assert says in done.stderr


@pytest.mark.sitl
@pytest.mark.parametrize("name", sorted(sitl.BUILDS))
def test_each_real_build_starts_through_its_launcher_at_the_home_asked_for(name):
    with sitl.autopilot(name, HOME, speedup=5) as ap:
        lat, lon, alt = ap.home
        assert math.isclose(lat, HOME[0], abs_tol=1e-5)
        assert math.isclose(lon, HOME[1], abs_tol=1e-5)
        assert abs(alt - HOME[2]) < 2.0
    assert ap.process.poll() is not None
