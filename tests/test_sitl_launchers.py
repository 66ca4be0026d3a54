"""The ``sitl/`` launchers: bad set-ups are refused with the reason, and each real build given in
MAVPLAN_SITL_DIR starts through its launcher at the home asked for (flights: test_real_*)."""

from __future__ import annotations

import math
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from pymavlink import mavutil

import sitl
from mavplan import mission
from mavplan.cli.flight import _mission_home
from mavplan.formats import write

HOME = (-35.363261, 149.165230, 584.0)
ROOT = Path(__file__).resolve().parents[1]


def launcher_env(**env: str) -> dict[str, str]:
    """The environment a launcher runs in: without the users' build folders, with this Python's
    ``mavplan`` first on the PATH (builtin.sh runs it), and ``env``."""
    clean = {k: v for k, v in os.environ.items() if k not in ("ARDUPILOT_DIR", "PX4_AUTOPILOT_DIR")}
    clean["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{clean.get('PATH', '')}"
    clean["PYTHONPATH"] = str(ROOT)
    return {**clean, **env}


def run_launcher(script: str, *args: str, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["bash", str(sitl.LAUNCHERS / script), *args],
        env=launcher_env(**env),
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
        (
            "ardupilot.sh",
            ["copter", "--home", "1,2,3", "--defaults", "/nonexistent/wind.parm"],
            {"ARDUPILOT_DIR": "/nonexistent"},
            "no parameter file /nonexistent/wind.parm (--defaults)",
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
        ("px4_sih.sh", ["--home", "47.38,8.52,488,45"], {}, "PX4 SIH takes no start heading"),
        ("builtin.sh", ["--speedup", "2"], {}, "usage"),
        ("builtin.sh", ["--home", "1,2,3", "--vehicle", "boat"], {}, "--vehicle must be"),
        ("builtin.sh", ["--home", "1,2,3", "--instance", "-1"], {}, "--instance must be a number"),
        ("builtin.sh", ["--mission", "x.txt"], {}, "unknown mission file extension '.txt'"),
        ("builtin.sh", ["--home", "47.38,8.52,488,400"], {}, "compass degrees 0..360"),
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


@pytest.mark.sitl
def test_ardupilot_launcher_loads_an_extra_defaults_file_after_the_vehicles(tmp_path, monkeypatch):
    """``--defaults FILE`` (a relative path: SITL runs in its own working directory) sets
    SITL's own wind, as a user blows it for a flight in wind; the vehicle's files still load."""
    (tmp_path / "wind.parm").write_text("SIM_WIND_SPD 5\nSIM_WIND_DIR 45\nSIM_WIND_TURB 0\n")
    monkeypatch.chdir(tmp_path)
    with sitl.autopilot("arducopter", HOME, defaults=[Path("wind.parm")]) as ap:
        conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{5760 + 10 * ap.instance}")
        try:
            conn.wait_heartbeat(timeout=30)
            names = ("SIM_WIND_SPD", "SIM_WIND_DIR", "SIM_WIND_TURB", "WPNAV_ACCEL")
            values = {}
            for name in names:
                conn.param_fetch_one(name)
                while name not in values:
                    msg = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=10)
                    assert msg is not None, f"no PARAM_VALUE for {name}"
                    if msg.param_id in names:
                        values[msg.param_id] = msg.param_value
        finally:
            conn.close()
    # WPNAV_ACCEL 500 comes from sitl/ardupilot/copter.parm (ArduCopter's default is 250)
    assert values == {"SIM_WIND_SPD": 5.0, "SIM_WIND_DIR": 45.0, "SIM_WIND_TURB": 0.0,
                      "WPNAV_ACCEL": 500.0}  # fmt: skip


def _free_instance() -> int:
    """A PX4 instance number N whose API port 14540+N nothing is bound to."""
    for n in range(20, 400):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            try:
                s.bind(("127.0.0.1", 14540 + n))
            except OSError:
                continue
            return n
    raise AssertionError("no free port above 14560")


def test_builtin_launcher_stands_a_plane_at_a_home_with_heading_on_its_instance_port():
    """``--home LAT,LON,ALT,HEADING --vehicle fixedwing --instance N``: a plane (heartbeat
    type 1) sending to 14540+N, as PX4 SITL instance N does, standing at that home in that
    heading."""
    n = _free_instance()
    listen = mavutil.mavlink_connection(f"udpin:127.0.0.1:{14540 + n}")
    args = ["--home", "47.38,8.52,488,45", "--vehicle", "fixedwing", "--instance", str(n)]
    proc = subprocess.Popen(
        ["bash", str(sitl.LAUNCHERS / "builtin.sh"), *args, "--speedup", "5"],
        env=launcher_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        heartbeat = listen.recv_match(type="HEARTBEAT", blocking=True, timeout=30)
        position = listen.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=30)
    finally:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
        listen.close()
    assert heartbeat is not None and heartbeat.type == 1, err
    assert position is not None, err
    assert (position.lat / 1e7, position.lon / 1e7) == pytest.approx((47.38, 8.52), abs=1e-6)
    assert position.hdg == 4500  # compass centidegrees
    assert f"on udpout://127.0.0.1:{14540 + n} and udpout://127.0.0.1:14550" in out


def test_sim_stands_at_a_missions_home_in_the_heading_its_geojson_gives(tmp_path):
    """A .plan keeps no start heading: ``mavplan sim --mission`` takes the one of the .geojson
    written beside it, as ``mavplan plan`` writes them; a .geojson gives its own."""
    m = mission.Mission(
        items=(),
        home_lat_deg=47.38,
        home_lon_deg=8.52,
        home_alt_m=488.0,
        start_heading_deg=45.0,
    )
    alone = write(m, tmp_path / "alone" / "mission.plan")
    plan = write(m, tmp_path / "mission.plan")
    geojson = write(m, tmp_path / "mission.geojson")
    assert _mission_home(geojson) == ((47.38, 8.52, 488.0), 45.0, f" (from {geojson})")
    assert _mission_home(plan) == ((47.38, 8.52, 488.0), 45.0, f" (from {geojson})")
    assert _mission_home(alone)[1:] == (0.0, "")
