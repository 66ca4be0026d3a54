"""The ``sitl/`` launchers: bad set-ups are refused with the reason, and each real build given in
MAVPLAN_SITL_DIR starts through its launcher at the home asked for (flights: test_real_*)."""

from __future__ import annotations

import asyncio
import dataclasses
import math
import os
import shutil
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from pymavlink import mavutil

import sitl
from mavplan import cli, formats, mission, planning, scenario
from mavplan.cli.flight import _mission_home
from mavplan.formats import write
from mavplan.geodesy import LocalFrame, Origin
from mavplan.sim import SimVehicle, free_udp_port
from mavplan.vehicle.flight import standing_note
from mavplan.vehicle.link import Link

HOME = (-35.363261, 149.165230, 584.0)
HOME_TOL_M = 3.0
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
        ("px4_sih.sh", ["--mission", "x.txt"], {}, "unknown mission file extension '.txt'"),
        ("ardupilot.sh", ["plane", "--mission", "x.txt"], {}, "unknown mission file extension"),
        ("px4_sih.sh", ["--mission", "m.plan", "--home", "1,2,3"], {}, "not both"),
        ("ardupilot.sh", ["plane", "--home", "1,2,3", "--mission", "m.plan"], {}, "not both"),
        ("builtin.sh", ["--mission", "m.plan", "--home", "1,2,3"], {}, "not both"),
        ("builtin.sh", ["--speedup", "2"], {}, "usage"),
        ("builtin.sh", ["--home", "1,2,3", "--vehicle", "boat"], {}, "--vehicle must be"),
        ("builtin.sh", ["--home", "1,2,3", "--instance", "-1"], {}, "--instance must be a number"),
        ("builtin.sh", ["--mission", "x.txt"], {}, "unknown mission file extension '.txt'"),
        ("builtin.sh", ["--home", "47.38,8.52,488,400"], {}, "compass degrees 0..360"),
        (
            "builtin.sh",
            ["--home", "1,2,3", "--wind-speed-m-s", "-1", "--wind-from-deg", "45"],
            {},
            "--wind-speed-m-s must be a speed in m/s >= 0",
        ),
        ("builtin.sh", ["--home", "1,2,3", "--wind-gust-m-s"], {}, "usage"),
    ],
)
def test_a_launcher_refuses_a_bad_setup_with_the_reason(script, args, env, says):
    done = run_launcher(script, *args, **env)
    assert done.returncode == 2, done
    assert says in done.stderr


@pytest.mark.sitl
@pytest.mark.parametrize("name", sorted(sitl.BUILDS))
def test_each_real_build_starts_through_its_launcher_at_the_home_asked_for(name):
    """Within HOME_TOL_M: PX4 takes its home from its first GPS fixes, which SIH's GPS noise
    moves (0.94 m seen)."""
    with sitl.autopilot(name, HOME, speedup=5) as ap:
        lat, lon, alt = ap.home
        east, north = LocalFrame(Origin(*HOME)).to_enu(lat, lon)
        assert math.hypot(east, north) < HOME_TOL_M, (east, north)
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


def test_an_old_px4_sih_refuses_a_start_heading_it_cannot_take():
    """The PX4 SIH of MAVPLAN_SITL_DIR (1.17-dev) has no SIH_LOC_YAW0: its px4-rc.sihsim reads
    no PX4_HOME_YAW, so an explicit heading is refused before PX4 starts."""
    build = sitl.build_dir("px4")
    done = run_launcher("px4_sih.sh", "--home", "47.38,8.52,488,45", PX4_AUTOPILOT_DIR=str(build))
    assert done.returncode == 2, done
    assert "this PX4 SIH takes no start heading" in done.stderr


@pytest.fixture(scope="module")
def plane_mission(tmp_path_factory) -> tuple[mission.Mission, dict[str, Path]]:
    """A turn-aware ArduPlane mission (8 sensors, 20 m/s, turn radius 100 m) and its files in
    every format, as ``mavplan plan`` writes them (by extension), and its PX4 .plan ("px4")."""
    sc = scenario.random_scenario(
        8, 1500.0, 3, v_max_m_s=20.0, flight_time_s=200.0, radius_m=120.0, altitude_m=60.0
    )
    sc = dataclasses.replace(sc, uav=dataclasses.replace(sc.uav, turn_radius_m=100.0))
    plan = planning.plan(sc, "greedy", margin_m=20.0)
    m = mission.build(plan, mission.VehicleProfile("ardupilot", "fixedwing", "loiter"))
    out = tmp_path_factory.mktemp("plane")
    files = {ext: write(m, out / f"mission{ext}", plan) for ext in formats.EXTENSIONS.values()}
    px4 = mission.build(plan, mission.VehicleProfile("px4", "fixedwing", "land"))
    files["px4"] = write(px4, out / "mission-px4.plan", plan)
    return m, files


def test_every_mission_file_holds_the_heading_the_launchers_stand_a_plane_in(plane_mission):
    """From home to the first waypoint: the start pose's heading, up to tenths of a degree;
    ``mavplan sim --mission`` (builtin.sh) and sitl/_home.sh (ardupilot.sh, px4_sih.sh) read it
    from each file."""
    m, files = plane_mission
    heading = m.start_heading_deg
    assert 10.0 < heading < 350.0  # not the north a launcher stood it in before
    for path in (files[ext] for ext in formats.EXTENSIONS.values()):
        home, got, source = _mission_home(path)
        assert got == pytest.approx(heading, abs=1e-3) and source == f" (from {path})"
        assert home == pytest.approx((m.home_lat_deg, m.home_lon_deg, m.home_alt_m), abs=1e-6)
        script = f'here={sitl.LAUNCHERS}; . "$here/_home.sh"; mission_home "$1"'
        done = subprocess.run(
            ["bash", "-c", script, "-", str(path)],
            env=launcher_env(),
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert done.returncode == 0, done.stderr
        lat, lon, alt, hdg = map(float, done.stdout.split())
        assert (lat, lon, alt) == pytest.approx(home, abs=1e-6)
        assert hdg == pytest.approx(heading, abs=0.006)


def test_sim_stands_a_missions_plane_in_its_heading(plane_mission):
    """``sitl/builtin.sh --mission FILE.plan``, as the README runs it: the built-in plane stands
    at the home and in the heading of the file, and ``fly`` finds nothing to warn about; stood
    40° off, ``fly`` says so with both headings (vehicle.flight.standing_note)."""
    m, files = plane_mission
    n = _free_instance()
    args = ["--mission", str(files[".plan"]), "--vehicle", "fixedwing", "--instance", str(n)]
    proc = subprocess.Popen(
        ["bash", str(sitl.LAUNCHERS / "builtin.sh"), *args, "--autopilot", "ardupilot"],
        env=launcher_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        note = standing(f"udpin://127.0.0.1:{14540 + n}", m)
    finally:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    assert note is None, err
    assert f"heading {m.start_heading_deg:g} (from {files['.plan']})" in out
    off = (m.start_heading_deg + 40.0) % 360.0
    port = free_udp_port()
    home = (m.home_lat_deg, m.home_lon_deg, m.home_alt_m)
    url = f"udpout://127.0.0.1:{port}"
    with SimVehicle("ardupilot", "fixedwing", url=url, home=home, heading_deg=off):
        note = standing(f"udpin://127.0.0.1:{port}", m)
    assert note.startswith(
        f"the plane stands at heading {off:.1f}°, 40.0° off the mission's "
        f"{m.start_heading_deg:.1f}° (from home to its first waypoint)"
    )


def standing(url: str, m: mission.Mission) -> str | None:
    """What ``fly`` says, before arming, of how the vehicle on ``url`` stands for ``m``."""

    async def main() -> str | None:
        async with Link(url, 30.0) as link:
            return await standing_note(link, m)

    return asyncio.run(main())


@pytest.mark.sitl
@pytest.mark.parametrize(("name", "ext"), [("arduplane-jet", ".plan"), ("arduplane", ".waypoints")])
def test_ardupilot_launcher_stands_a_real_plane_in_its_missions_heading(plane_mission, name, ext):
    """``sitl/ardupilot.sh plane-jet --mission FILE`` (the README's command): real ArduPlane
    stands in the mission's heading, and ``fly`` finds nothing to warn about."""
    m, files = plane_mission
    with sitl.autopilot(name, mission=files[ext], speedup=5) as ap:
        assert ap.home[:2] == pytest.approx((m.home_lat_deg, m.home_lon_deg), abs=1e-5)
        assert abs(ap.home[2] - m.home_alt_m) < 2.0
        assert standing(ap.url, m) is None


@pytest.mark.sitl
def test_fly_says_when_a_real_plane_stands_off_its_missions_heading(plane_mission):
    """Real ArduPlane stood 40° off the mission's heading (``--home LAT,LON,ALT,HDG``)."""
    m, _ = plane_mission
    home = (m.home_lat_deg, m.home_lon_deg, m.home_alt_m)
    off = (m.start_heading_deg - 40.0) % 360.0
    with sitl.autopilot("arduplane-jet", home, heading_deg=off, speedup=5) as ap:
        note = standing(ap.url, m)
    assert note is not None
    stands = float(note.split("heading ")[1].split("°")[0])
    assert abs(math.remainder(stands - off, 360.0)) < 2.0
    assert f"off the mission's {m.start_heading_deg:.1f}° (from home to its first waypoint)" in note


@pytest.mark.sitl
def test_a_real_px4_plane_that_takes_no_heading_stands_north_and_fly_says_so(plane_mission):
    """``sitl/px4_sih.sh --vehicle fixedwing --mission FILE`` with a SIH that has no
    SIH_LOC_YAW0 (MAVPLAN_SITL_DIR's 1.17-dev): the launcher warns, the plane stands north, and
    ``fly``'s check before arming says so with both headings."""
    _, files = plane_mission
    px4 = formats.read(files["px4"])
    with sitl.autopilot("px4-plane", mission=files["px4"], speedup=5) as ap:
        note = standing(ap.url, px4)
        said = ap.output.read_text()
    assert "warning: this PX4 SIH takes no start heading" in said
    assert f"not in the mission's heading {round(px4.start_heading_deg, 2):g}" in said
    assert note is not None and note.startswith("the plane stands at heading ")
    stands = float(note.split("heading ")[1].split("°")[0])
    assert abs(math.remainder(stands, 360.0)) < 2.0


@pytest.mark.sitl
def test_when_the_code_using_a_fleet_fails_every_autopilots_logs_are_kept_and_all_stopped(tmp_path):
    """``sitl.autopilots``: two PX4 SIH side by side, each at its own mission's home (a fleet
    plan of tests/data/fleet-sitl-2.yaml); the code using them fails, and both are stopped
    with their logs kept (flights: test_real_fleet.py)."""
    scenario_file = ROOT / "tests" / "data" / "fleet-sitl-2.yaml"
    assert cli.main(["plan", str(scenario_file), "-o", str(tmp_path)]) == 0
    files = [tmp_path / vid / "mission.plan" for vid in "ab"]
    with pytest.raises(ZeroDivisionError) as failed, sitl.autopilots("px4", files) as aps:
        assert len({ap.instance for ap in aps}) == 2
        for ap, f in zip(aps, files, strict=True):
            m = formats.read(f)
            assert ap.home[:2] == pytest.approx((m.home_lat_deg, m.home_lon_deg), abs=1e-5)
        raise ZeroDivisionError
    kept = [Path(note.rsplit(" ", 1)[1]) for note in failed.value.__notes__]
    assert len(kept) == 2
    assert all((k / "launcher.log").is_file() and (k / "px4.log").is_file() for k in kept)
    assert all(ap.process.poll() is not None for ap in aps)
    for k in kept:
        shutil.rmtree(k)
