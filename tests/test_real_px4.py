"""Real PX4 SIH (quadrotor) started through our launcher sitl/px4_sih.sh (tests/sitl.py): the
behaviours the built-in vehicle copies from it (px4_facts), `mavplan upload` of both mission files,
an upload over a lossy link, and one whole flight by our code with a logger whose link is cut.

One PX4 instance serves every test of this module (``real_px4``). A Router of our own sits where
PX4 sends its MAVLink (udp 14540+N) and gives each ground station its own port: the flight, the
logger (cut mid-flight), the lossy uploader (seeded loss each way) and the checks.
"""

from __future__ import annotations

import dataclasses
import json
import signal
import threading
import time

import px4_facts
import pytest
from ground import Router, assert_valid_log, mavplan_process, wait_for_lines

import sitl
from mavplan import flightlog, formats, mission, planning, report, vehicle
from mavplan.errors import UploadError
from mavplan.geodesy import Origin
from mavplan.scenario import random_scenario
from mavplan.sim import free_udp_port

pytestmark = pytest.mark.sitl

SPEEDUP = 5.0
"""PX4_SIM_SPEED_FACTOR. Measured on 2 busy shared cores: at 5 a 256 s flight took 66-81 s of
wall time, at 10 hardly less (SIH cannot keep up), while PX4's 5 s mission-transfer timeout, kept
in its own time, shrinks to half a second of wall time and transfers failed."""
V_MAX_M_S = 10.0
"""The SIH quadrotor's own top speed: 45° of tilt (MPC_TILTMAX_AIR) against its drag (SIH_KDV
1 N per m/s on 1 kg) holds it near 10 m/s, whatever MPC_XY_VEL_MAX allows (at 12 it flew 10.1)."""
LOSS = 0.2
"""Fraction of the datagrams dropped each way on the lossy ground station's link."""
FLIGHT_TIMEOUT_S = 400.0
"""Wall seconds after which the real autopilot is stopped, so a flight that never ends fails."""


def copter_plan() -> planning.Plan:
    """15 sensors over 1 km by Lake Geneva, r = 150 m, V_max = 10 m/s, T = 170 s, H = 30 m,
    planned greedily 10 m inside the disks: K = 13, 1.6 km of path."""
    sc = random_scenario(
        15, 1000.0, 2, v_max_m_s=V_MAX_M_S, flight_time_s=170.0, radius_m=150.0, altitude_m=30.0
    )
    sc = dataclasses.replace(sc, origin=Origin(46.5197, 6.6323, 400.0))
    return planning.plan(sc, "greedy", margin_m=10.0)


def _cli_upload(path, url: str) -> tuple[int, str, str]:
    proc = mavplan_process("upload", str(path), "--connect", url)
    stdout, stderr = proc.communicate(timeout=120)
    return proc.returncode, stdout, stderr


@pytest.fixture(scope="module")
def real_px4(tmp_path_factory):
    """Everything the tests of this module look at, from one real PX4 SIH run."""
    d = tmp_path_factory.mktemp("px4")
    plan = copter_plan()
    m = mission.build(plan, mission.VehicleProfile(firmware="px4"))
    plan.save(d / "plan.json")
    for ext in ("plan", "waypoints"):
        formats.write(m, d / f"mission.{ext}", plan=plan)
    out: dict = {"plan": plan, "mission": m, "dir": d}
    home = (m.home_lat_deg, m.home_lon_deg, m.home_alt_m)
    with sitl.autopilot("px4", home, speedup=SPEEDUP) as ap:
        watchdog = threading.Timer(FLIGHT_TIMEOUT_S, ap.stop)
        watchdog.daemon = True
        watchdog.start()
        ports = {name: free_udp_port() for name in ("fly", "logger", "lossy", "checks")}
        url = {name: f"udpin://127.0.0.1:{p}" for name, p in ports.items()}
        router = Router(
            list(ports.values()),
            d / "flight.tlog",
            port=int(ap.url.rsplit(":", 1)[1]),
            loss={ports["lossy"]: LOSS},
            seed=11,
        )
        logger = None
        try:
            out["round_trip"] = px4_facts.mission_round_trip(url["checks"])
            out["refused"] = px4_facts.upload_results(url["checks"])
            out["params"] = px4_facts.param_facts(url["checks"])
            for ext in ("plan", "waypoints"):
                out[f"cli_{ext}"] = _cli_upload(d / f"mission.{ext}", url["checks"])
                out[f"held_{ext}"] = px4_facts.download(url["checks"])
            try:
                out["lossy"] = vehicle.upload(m, url["lossy"])
            except UploadError as exc:
                out["lossy"] = exc
            out["lossy_dropped"] = {
                way: router.dropped[ports["lossy"], way] for way in ("up", "down")
            }
            out["held_lossy"] = px4_facts.download(url["checks"])

            log = d / "logger.jsonl"
            logger = mavplan_process(
                "log", "--plan", str(d / "plan.json"), "-o", str(log), "--connect", url["logger"]
            )
            wait_for_lines(log, 1, 60.0, logger)
            cut_at = len(m.items) // 2

            def cut_mid_flight() -> None:
                while logger.poll() is None:
                    whole = [line for line in log.read_text().splitlines(True) if line[-1] == "\n"]
                    if any((json.loads(line)["item"] or 0) >= cut_at for line in whole):
                        router.cut(ports["logger"])
                        out["lines_at_cut"] = log.read_bytes().count(b"\n")
                        return
                    time.sleep(0.2)

            cutter = threading.Thread(target=cut_mid_flight, daemon=True)
            cutter.start()
            out["result"] = vehicle.fly(m, plan, url["fly"], d / "fly.jsonl")
            px4_facts.wait_settled(url["checks"])  # so that the tlog holds the end of the flight
            cutter.join(10.0)
            stdout, stderr = logger.communicate(timeout=60.0)  # it ends on the lost link
            out["logger"] = (logger.returncode, stdout, stderr)
            out["ulg"] = ap.logs()
        finally:
            if logger is not None and logger.poll() is None:
                logger.send_signal(signal.SIGKILL)
                logger.wait()
            watchdog.cancel()
            router.close()
    return out


# =================================================================== what the built-in copies


def test_real_px4_hands_a_mission_back_as_the_builtin_vehicle_does(real_px4):
    assert px4_facts.same_items(real_px4["round_trip"], px4_facts.PX4_HANDS_BACK)


def test_real_px4_refuses_the_missions_the_builtin_vehicle_refuses(real_px4):
    assert real_px4["refused"] == dict.fromkeys(px4_facts.PX4_REFUSES, "UNSUPPORTED")


def test_real_px4_answers_parameter_requests_as_the_builtin_vehicle_does(real_px4):
    assert real_px4["params"] == px4_facts.PX4_PARAM_FACTS


def test_real_px4_refuses_to_arm_in_land_mode_naming_its_check():
    with sitl.autopilot("px4", px4_facts.HOME, speedup=SPEEDUP) as ap:
        said = px4_facts.arm_refusal(ap.url)
    assert said.startswith("PX4 refused to arm for 2 s: " + px4_facts.PX4_ARM_DENIED)
    # the check's own words come from PX4's health and arming report, which the built-in lacks
    assert "it said: Land: Mode not suitable for arming" in said


# =================================================================== uploads


@pytest.mark.parametrize("ext", ["plan", "waypoints"])
def test_cli_upload_of_each_mission_file_is_verified_on_real_px4(real_px4, ext):
    m, path = real_px4["mission"], real_px4["dir"] / f"mission.{ext}"
    rc, stdout, stderr = real_px4[f"cli_{ext}"]
    assert rc == 0, stderr
    assert f"uploaded   {len(m.items)} items to px4 multirotor, verified by download" in stdout
    assert stdout.count("\n") == 1  # the speed cap is said once, on stderr as fly says it
    assert "speed limit set: MPC_XY_VEL_MAX = 10, MPC_XY_CRUISE = 10\n" in stderr
    sent = (
        formats.waypoints.read(path, firmware="px4") if ext == "waypoints" else formats.read(path)
    )
    held = real_px4[f"held_{ext}"]  # the file's items: .waypoints keeps lat/lon to 8 decimals
    assert [(h.command, h.x, h.y, h.z) for h in held] == [
        (it.command, it.x_int, it.y_int, pytest.approx(it.alt_m)) for it in sent.items
    ]


def test_an_upload_over_a_lossy_link_verifies_or_fails_clearly(real_px4):
    assert min(real_px4["lossy_dropped"].values()) > 0  # the link really lost datagrams each way
    result, m = real_px4["lossy"], real_px4["mission"]
    if isinstance(result, UploadError):
        assert str(result).startswith(("mission upload failed", "mission download failed"))
    else:
        assert result.items == len(m.items)
        held = real_px4["held_lossy"]
        assert [(h.seq, h.command, h.x, h.y) for h in held] == [
            (it.seq, it.command, it.x_int, it.y_int) for it in m.items
        ]


# =================================================================== the flight


def test_the_real_flight_collects_every_planned_sensor_within_v_max(real_px4):
    plan, result = real_px4["plan"], real_px4["result"]
    assert 0 < plan.k < plan.scenario.n
    assert result.upload.speed.effective_m_s == V_MAX_M_S and result.upload.warning is None
    assert result.end == "landed"
    r = report.analyse(flightlog.read_flight(real_px4["dir"] / "fly.jsonl"), plan)
    assert r["k_flown"] == r["k_planned"] == plan.k
    assert r["missed"] == [] and set(r["flown"]) == set(plan.visited)
    assert r["max_ground_speed_m_s"] <= 1.05 * V_MAX_M_S
    assert r["flight_time_s"] <= 1.25 * plan.length_m / V_MAX_M_S  # it flew at V_max
    assert r["reached_end"]
    assert set(result.log.entries) == set(plan.visited)  # the live tracker agrees
    assert len(assert_valid_log(real_px4["dir"] / "fly.jsonl")) == result.log.samples
    assert real_px4["ulg"]  # PX4 wrote its own log of the flight


def test_a_logger_whose_link_is_cut_mid_flight_ends_cleanly_with_its_log_whole(real_px4):
    d = real_px4["dir"]
    rc, _, stderr = real_px4["logger"]
    assert rc == 1 and "Traceback" not in stderr, stderr
    samples = assert_valid_log(d / "logger.jsonl")
    assert f"link lost ({len(samples)} samples logged to {d / 'logger.jsonl'})" in stderr
    assert len(samples) >= real_px4["lines_at_cut"] > 0
    # it stopped with the cut, long before the landing; every line is a position PX4 really sent
    fly = flightlog.read_flight(d / "fly.jsonl")
    assert samples[-1]["t_s"] < fly.t_s[-1] and samples[-1]["item"] < fly.item[-1]
    tlog = flightlog.read_flight(d / "flight.tlog")
    sent = dict(zip(tlog.t_s.tolist(), zip(tlog.lat_deg, tlog.lon_deg, strict=True), strict=True))
    for s in samples:
        assert sent[s["t_s"]] == pytest.approx((s["lat_deg"], s["lon_deg"]), abs=1e-9)


def test_real_px4_ends_a_landing_mission_as_the_builtin_vehicle_does(real_px4):
    end = px4_facts.mission_end(real_px4["dir"] / "flight.tlog")
    assert end == px4_facts.px4_mission_end(len(real_px4["mission"].items))
