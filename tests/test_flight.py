"""Whole flights: our MAVSDK code (mavplan.vehicle) and the fly/log/report/upload/demo commands
against the built-in vehicle, started here on free local ports at a high speedup.

Every flight is judged twice: by the report on the logged telemetry, and by the referee on the
vehicle's own true track (``SimVehicle.track``), which no ground-side code has touched.
"""

from __future__ import annotations

import asyncio
import functools
import json
import signal
import threading
import time
from pathlib import Path

import numpy as np
import px4_facts
import pytest
from ground import Router, assert_valid_log, mavplan_process, wait_for_lines

from mavplan import cli, flightlog, formats, geometry, mission, planning, report, vehicle
from mavplan.cornering import Cornering
from mavplan.errors import InputError, UploadError
from mavplan.scenario import random_scenario, save
from mavplan.sim import SimVehicle, free_udp_port
from mavplan.sim.autopilots import ARDUCOPTER_CORNER_SCALE, PX4_CORNER_SHARE, PX4_JERK_SHARE
from mavplan.vehicle.link import Link
from mavplan.vehicle.speed import top_speed_m_s
from mavplan.vehicle.telemetry import record

SPEEDUP = 50.0
V_MAX_M_S = 12.0
SPEED_TOL_M_S = report.SPEED_TOL_M_S
FLIGHT_TIMEOUT_S = 90.0  # wall seconds a test vehicle lives: no test flight takes a tenth of it


@functools.cache
def paper_like_plan(seed: int, v_max_m_s: float = V_MAX_M_S):
    """The paper's setup shrunk to a 600 m square (8 SNs, r = 60 m, H = 15 m) with a budget that
    leaves some sensors out, planned by the greedy algorithm with the default 10 m margin."""
    sc = random_scenario(
        8,
        600.0,
        seed,
        v_max_m_s=v_max_m_s,
        flight_time_s=1100.0 / v_max_m_s,
        radius_m=60.0,
        altitude_m=15.0,
    )
    return planning.plan(sc, "greedy", margin_m=10.0)


CORNER_RTOL = 1.05
"""A built-in copter's flight may take this much more than its plan timed with its corners."""


def corner_time_s(plan: planning.Plan, firmware: str) -> float:
    """``plan``'s time (s) with the corners (mavplan.cornering) of the built-in copter's default
    tuning, as the real autopilot's were fitted (mavplan.sim.autopilots), and the mission's 5 m
    acceptance radius."""
    radius = mission.VehicleProfile(firmware=firmware).acceptance_radius_m
    if firmware == "px4":  # MPC_ACC_HOR 3 m/s², MPC_JERK_AUTO 4 m/s³, MPC_XY_TRAJ_P 0.5
        model = Cornering(V_MAX_M_S, 3.0, PX4_JERK_SHARE * 4.0, PX4_CORNER_SHARE * 0.5 * radius)
    else:  # WPNAV_ACCEL 250 cm/s², WPNAV_JERK 1 m/s³, WPNAV_RADIUS the acceptance radius
        model = Cornering(V_MAX_M_S, 2.5, 1.0, ARDUCOPTER_CORNER_SCALE * radius)
    return model.path_time(plan.waypoints_m)


def build(plan, firmware: str) -> mission.Mission:
    return mission.build(plan, mission.VehicleProfile(firmware=firmware))


def start_vehicle(m: mission.Mission, url: str, **kw) -> SimVehicle:
    """The built-in vehicle of ``m``'s autopilot, at ``m``'s home (the plan's start). It falls
    silent after FLIGHT_TIMEOUT_S, so a flight that never ends fails on the lost link instead of
    hanging the suite."""
    home = (m.home_lat_deg, m.home_lon_deg, m.home_alt_m)
    kw.setdefault("speedup", SPEEDUP)
    sim = SimVehicle(autopilot=m.profile.firmware, url=url, home=home, **kw).start()
    watchdog = threading.Timer(FLIGHT_TIMEOUT_S, sim.stop)
    watchdog.daemon = True
    watchdog.start()
    return sim


def true_track_enu(sim: SimVehicle, plan) -> np.ndarray:
    """The vehicle's true horizontal track in the plan's ENU frame, metres."""
    t = sim.track()
    lat, lon = sim.frame.to_geodetic(t[:, 1], t[:, 2])
    x, y = plan.scenario.frame().to_enu(lat, lon)
    return np.column_stack([x, y])


def entered_ids(plan, xy: np.ndarray) -> set[str]:
    sc = plan.scenario
    return {sc.ids[i] for i in geometry.disks_entered(xy, sc.centers, sc.radii)}


def true_max_speed(sim: SimVehicle) -> float:
    t = sim.track()
    return float(np.hypot(t[:, 4], t[:, 5]).max())


# =================================================================== flights through our code


@pytest.mark.parametrize(
    ("firmware", "seed"),
    [("px4", 1), ("px4", 2), ("px4", 3), ("ardupilot", 4), ("ardupilot", 5)],
)
def test_a_flight_collects_the_planned_sensors_within_v_max(vehicles, tmp_path, firmware, seed):
    plan = paper_like_plan(seed)
    assert 0 < plan.k < plan.scenario.n  # the budget leaves sensors out: K is a real choice
    m = build(plan, firmware)
    port = free_udp_port()
    sim = vehicles(m, f"udpout://127.0.0.1:{port}")
    log = tmp_path / "flight.jsonl"

    result = vehicle.fly(m, plan, f"udpin://127.0.0.1:{port}", log)

    up = result.upload
    assert (up.firmware, up.vehicle, up.items) == (firmware, "multirotor", len(m.items))
    assert up.warning is None and up.speed.effective_m_s == V_MAX_M_S
    assert result.end == "landed"
    assert sim.wait_for(lambda s: not s.armed, 10.0)  # it disarms by itself once landed
    # ArduCopter rewinds its mission to item 1 on disarming, which leaves it active (3)
    end = (3, 1) if firmware == "ardupilot" else (5, len(m.items) - 1)
    assert (sim.status().mission_state, sim.status().mission_current) == end
    assert sim.status().landed_state == 1
    # the report on the telemetry log
    r = report.analyse(flightlog.read_flight(log), plan)
    assert r["k_flown"] == r["k_planned"] == plan.k
    assert r["missed"] == [] and set(r["flown"]) == set(plan.visited)
    assert r["max_ground_speed_m_s"] <= V_MAX_M_S + SPEED_TOL_M_S
    assert r["reached_end"]
    # never faster than V_max allows; slower only by the accelerations and turns (it flew at V_max)
    ideal_s = plan.length_m / V_MAX_M_S
    assert ideal_s - 2 * report.STATION_RADIUS_M / V_MAX_M_S <= r["flight_time_s"]
    # and it corners as its autopilot does: 0-3 % above the plan timed with those corners
    corners_s = corner_time_s(plan, firmware)
    assert corners_s / CORNER_RTOL <= r["flight_time_s"] <= CORNER_RTOL * corners_s
    assert set(result.log.entries) == set(plan.visited)  # the live tracker agrees
    # the referee on the vehicle's true track (ground truth, not telemetry)
    assert set(plan.visited) <= entered_ids(plan, true_track_enu(sim, plan))
    assert true_max_speed(sim) <= V_MAX_M_S + SPEED_TOL_M_S
    assert len(assert_valid_log(log)) == result.log.samples


@pytest.mark.parametrize("firmware", ["px4", "ardupilot"])
def test_upload_over_a_20_percent_loss_link_verifies(vehicles, firmware):
    plan = paper_like_plan(1)
    m = build(plan, firmware)
    port = free_udp_port()
    sim = vehicles(m, f"udpout://127.0.0.1:{port}", loss=0.2, seed=7)
    up = vehicle.upload(m, f"udpin://127.0.0.1:{port}")
    assert up.items == len(m.items) and up.firmware == firmware
    assert sim.status().mission_count == len(m.items)
    assert sim.link_stats()["dropped_tx"] > 0 and sim.link_stats()["dropped_rx"] > 0


@pytest.mark.parametrize(("firmware", "other"), [("ardupilot", "px4"), ("px4", "ardupilot")])
@pytest.mark.parametrize("command", ["upload", "fly"])
def test_a_mission_for_the_other_autopilot_is_refused_before_anything_changes(
    vehicles, tmp_path, firmware, other, command
):
    plan = paper_like_plan(1)
    port = free_udp_port()
    sim = vehicles(build(plan, firmware), f"udpout://127.0.0.1:{port}")
    before = {n: sim.params.get(n) for n in sim.params.names()}
    url, log = f"udpin://127.0.0.1:{port}", tmp_path / "flight.jsonl"
    name = {"px4": "PX4", "ardupilot": "ArduPilot"}[firmware]
    with pytest.raises(UploadError, match=f"built for {other} but the vehicle is {name}"):
        if command == "upload":
            vehicle.upload(build(plan, other), url)
        else:
            vehicle.fly(build(plan, other), plan, url, log)
    assert sim.status().mission_count == 0 and not log.exists()
    after = {n: sim.params.get(n) for n in sim.params.names()}
    changed = {n for n in before if after[n] != before[n] and not n.startswith("MAV1_")}
    assert not changed  # (MAV1_* are the stream rates MAVSDK asks for on connecting)


def test_fly_to_an_unwritable_log_is_refused_before_connecting(tmp_path):
    plan = paper_like_plan(1)
    (tmp_path / "file").write_text("")
    with pytest.raises(InputError, match=r"cannot write the flight log .*file is not a writable"):
        vehicle.fly(build(plan, "px4"), plan, "udpin://127.0.0.1:1", tmp_path / "file" / "f.jsonl")


def test_a_vehicle_slower_than_v_max_is_reported_before_the_upload(vehicles):
    plan = paper_like_plan(1, v_max_m_s=30.0)
    m = build(plan, "px4")
    port = free_udp_port()
    vehicles(m, f"udpout://127.0.0.1:{port}")
    up = vehicle.upload(m, f"udpin://127.0.0.1:{port}", budget_s=plan.scenario.uav.flight_time_s)
    top = top_speed_m_s("px4")
    assert up.speed.effective_m_s == top == 20.0
    length = vehicle.mission_length_m(m)
    assert up.warning == (
        f"the vehicle's speed limit 20 m/s is below V_max = 30 m/s: the {length:.0f} m path will "
        f"take at least {length / top:.0f} s instead of at most T = "
        f"{plan.scenario.uav.flight_time_s:g} s"
    )


def test_the_logger_keeps_10_samples_per_second_of_vehicle_time(vehicles, tmp_path):
    plan = paper_like_plan(1)
    port = free_udp_port()
    vehicles(build(plan, "px4"), f"udpout://127.0.0.1:{port}", speedup=5.0)

    async def log_for(wall_s: float):
        async with Link(f"udpin://127.0.0.1:{port}") as link:
            stop = asyncio.Event()
            asyncio.get_running_loop().call_later(wall_s, stop.set)
            return await record(link, plan, tmp_path / "f.jsonl", stop=stop, rate_hz=10.0)

    result = asyncio.run(log_for(2.0))
    t = flightlog.read_flight(tmp_path / "f.jsonl").t_s
    assert len(t) == result.samples >= 50  # 2 wall seconds are 10 vehicle seconds
    assert 0.09 <= np.median(np.diff(t)) <= 0.2  # 10 Hz asked, at least 5 Hz required


# =================================================================== loggers beside the flight


@pytest.fixture(scope="module")
def routed_flight(tmp_path_factory):
    """One PX4 flight flown by ``vehicle.fly`` with two ``mavplan log`` processes beside it on
    the same router: one killed with SIGKILL mid-flight, one stopped by SIGINT (Ctrl-C) after
    the landing; the router records a .tlog of the whole flight."""
    d = tmp_path_factory.mktemp("routed")
    plan = paper_like_plan(2)
    plan.save(d / "plan.json")
    m = build(plan, "px4")
    ports = [free_udp_port() for _ in range(3)]
    router = Router(ports, d / "flight.tlog")
    sim = start_vehicle(m, f"udpout://127.0.0.1:{router.port}")
    out = {"plan": plan, "dir": d, "sim": sim}
    loggers = {}
    try:
        for name, port in zip(("killed", "interrupted"), ports[1:], strict=True):
            loggers[name] = mavplan_process(
                "log",
                "--plan",
                str(d / "plan.json"),
                "-o",
                str(d / f"{name}.jsonl"),
                "--connect",
                f"udpin://127.0.0.1:{port}",
            )
        for name, proc in loggers.items():
            wait_for_lines(d / f"{name}.jsonl", 1, 30.0, proc)

        def kill_mid_flight() -> None:
            sim.wait_for(lambda s: s.mission_current >= 3, FLIGHT_TIMEOUT_S)
            out["lines_before_kill"] = (d / "killed.jsonl").read_bytes().count(b"\n")
            out["mission_item_at_kill"] = sim.status().mission_current
            loggers["killed"].send_signal(signal.SIGKILL)

        killer = threading.Thread(target=kill_mid_flight, daemon=True)
        killer.start()
        out["result"] = vehicle.fly(m, plan, f"udpin://127.0.0.1:{ports[0]}", d / "fly.jsonl")
        killer.join(10.0)
        time.sleep(0.5)  # the interrupted logger sees the vehicle on the ground after landing
        loggers["interrupted"].send_signal(signal.SIGINT)
        for name, proc in loggers.items():
            stdout, stderr = proc.communicate(timeout=30.0)
            out[name] = (proc.returncode, stdout, stderr)
    finally:
        for proc in loggers.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        sim.stop()
        router.close()
    return out


def test_the_routed_flight_landed_with_every_planned_sensor(routed_flight):
    result, plan = routed_flight["result"], routed_flight["plan"]
    assert result.end == "landed" and set(result.log.entries) == set(plan.visited)


def test_the_builtin_px4_ends_a_landing_mission_as_real_px4(routed_flight):
    end = px4_facts.mission_end(routed_flight["dir"] / "flight.tlog")
    assert end == px4_facts.px4_mission_end(len(build(routed_flight["plan"], "px4").items))


def test_a_killed_logger_leaves_a_valid_log_up_to_its_last_line(routed_flight):
    d = routed_flight["dir"]
    rc, _, _ = routed_flight["killed"]
    assert rc == -signal.SIGKILL
    assert routed_flight["mission_item_at_kill"] < len(build(routed_flight["plan"], "px4").items)
    samples = assert_valid_log(d / "killed.jsonl")
    assert len(samples) >= routed_flight["lines_before_kill"] > 0
    # each line it wrote is a position the vehicle really sent (as the router recorded it)
    tlog = flightlog.read_flight(d / "flight.tlog")
    sent = dict(zip(tlog.t_s.tolist(), zip(tlog.lat_deg, tlog.lon_deg, strict=True), strict=True))
    for s in samples:
        assert sent[s["t_s"]] == pytest.approx((s["lat_deg"], s["lon_deg"]), abs=1e-9)
    assert flightlog.read_flight(d / "killed.jsonl").t_s[-1] == samples[-1]["t_s"]


def test_ctrl_c_stops_the_logger_cleanly_and_keeps_the_log(routed_flight):
    d, plan = routed_flight["dir"], routed_flight["plan"]
    rc, stdout, stderr = routed_flight["interrupted"]
    assert rc == 0, stderr
    samples = assert_valid_log(d / "interrupted.jsonl")
    assert f"logged     {len(samples)} samples to {d / 'interrupted.jsonl'}" in stdout
    assert f"{plan.k} of {plan.k} planned SNs entered" in stdout
    assert "Traceback" not in stderr
    for sid in plan.visited:  # the live entry lines, as the flight went
        assert f"entered SN {sid} at t=" in stderr


def test_a_logger_on_the_ground_station_port_watches_the_flight_fly_flies(vehicles, tmp_path):
    """As PX4 SITL does, the built-in vehicle serves an API port and a ground station's at once:
    ``vehicle.fly`` flies on one while ``mavplan log`` watches on the other, and both see the
    same whole flight."""
    plan = paper_like_plan(2)
    plan.save(tmp_path / "plan.json")
    m = build(plan, "px4")
    api, gcs = free_udp_port(), free_udp_port()
    vehicles(m, f"udpout://127.0.0.1:{api}", gcs_url=f"udpout://127.0.0.1:{gcs}")
    logger = mavplan_process(
        "log", "--plan", str(tmp_path / "plan.json"), "-o", str(tmp_path / "gcs.jsonl"),
        "--connect", f"udpin://127.0.0.1:{gcs}",
    )  # fmt: skip
    try:
        wait_for_lines(tmp_path / "gcs.jsonl", 1, 30.0, logger)
        result = vehicle.fly(m, plan, f"udpin://127.0.0.1:{api}", tmp_path / "fly.jsonl")
        time.sleep(0.5)  # the logger sees the vehicle on the ground after landing
        logger.send_signal(signal.SIGINT)
        _, stderr = logger.communicate(timeout=30.0)
    finally:
        if logger.poll() is None:
            logger.kill()
            logger.wait()
    assert result.end == "landed" and set(result.log.entries) == set(plan.visited)
    assert logger.returncode == 0, stderr
    flown, watched = (flightlog.read_flight(tmp_path / f) for f in ("fly.jsonl", "gcs.jsonl"))
    assert watched.t_s[0] <= flown.t_s[0] and watched.t_s[-1] >= flown.t_s[-1]
    for sid in plan.visited:  # the watcher's live entry lines, as the flight went
        assert f"entered SN {sid} at t=" in stderr
    a, b = report.analyse(flown, plan), report.analyse(watched, plan)
    assert a["k_flown"] == b["k_flown"] == plan.k and set(a["entries"]) == set(b["entries"])


ANALYSIS_KEYS_ONLY = ("source", "format", "samples", "sample_rate_hz", "log_duration_s")
"""What a report says of the log it read rather than of the flight."""


def test_a_tlog_of_the_flight_gives_the_same_report_as_its_jsonl(routed_flight):
    d, plan = routed_flight["dir"], routed_flight["plan"]
    from_tlog = report.analyse(flightlog.read_flight(d / "flight.tlog"), plan)
    assert from_tlog["format"] == "tlog" and from_tlog["samples"] > 100
    for log in ("fly.jsonl", "interrupted.jsonl"):
        from_jsonl = report.analyse(flightlog.read_flight(d / log), plan)
        for key in ANALYSIS_KEYS_ONLY:
            del from_jsonl[key]
        assert from_jsonl == {k: v for k, v in from_tlog.items() if k not in ANALYSIS_KEYS_ONLY}
    assert from_tlog["k_flown"] == plan.k and from_tlog["missed"] == []


# =================================================================== the command line


def write_inputs(tmp_path: Path, plan, firmware: str) -> tuple[Path, Path]:
    """plan.json and mission.plan as 'mavplan plan' writes them."""
    plan.save(tmp_path / "plan.json")
    formats.write(build(plan, firmware), tmp_path / "mission.plan", plan=plan)
    return tmp_path / "plan.json", tmp_path / "mission.plan"


def test_cli_fly_warns_of_a_slow_vehicle_before_arming_then_flies_and_reports(vehicles, tmp_path):
    plan = paper_like_plan(3, v_max_m_s=24.0)
    plan_json, mission_plan = write_inputs(tmp_path, plan, "px4")
    port = free_udp_port()
    vehicles(build(plan, "px4"), f"udpout://127.0.0.1:{port}")
    proc = mavplan_process(
        "fly", str(mission_plan), "--plan", str(plan_json), "-o", str(tmp_path / "f.jsonl"),
        "--report", str(tmp_path / "report"), "--connect", f"udpin://127.0.0.1:{port}",
    )  # fmt: skip
    stdout, stderr = proc.communicate(timeout=FLIGHT_TIMEOUT_S)
    assert proc.returncode == 0, stderr
    warning = stderr.index(
        f"warning: the vehicle's speed limit 20 m/s is below V_max = 24 m/s: the "
        f"{plan.length_m:.0f} m path will take at least {plan.length_m / 20:.0f} s"
    )
    assert warning < stderr.index("armed PX4")
    assert "flight     landed" in stdout
    r = json.loads((tmp_path / "report" / "report.json").read_text())
    assert r["k_flown"] == r["k_planned"] == plan.k
    assert r["max_ground_speed_m_s"] <= 20.0 + SPEED_TOL_M_S
    assert (tmp_path / "report" / "report.png").stat().st_size > 10_000
    html = (tmp_path / "report" / "report.html").read_text()
    assert "data:image/png;base64," in html and f"{plan.k} flown / {plan.k} planned" in html


def test_cli_fly_ctrl_c_keeps_the_log(vehicles, tmp_path):
    plan = paper_like_plan(4)
    plan_json, mission_plan = write_inputs(tmp_path, plan, "px4")
    port = free_udp_port()
    sim = vehicles(build(plan, "px4"), f"udpout://127.0.0.1:{port}")
    log = tmp_path / "f.jsonl"
    proc = mavplan_process(
        "fly", str(mission_plan), "--plan", str(plan_json), "-o", str(log),
        "--connect", f"udpin://127.0.0.1:{port}",
    )  # fmt: skip
    try:
        assert sim.wait_for(lambda s: s.mission_current >= 3, FLIGHT_TIMEOUT_S)
        wait_for_lines(log, 10, 10.0, proc)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=30.0)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, stderr
    samples = assert_valid_log(log)
    assert f"stopped    by Ctrl-C; the log keeps {len(samples)} samples: {log}" in stdout
    assert "Traceback" not in stderr


def test_cli_upload_verifies_and_reports_success(vehicles, tmp_path, capsys):
    plan = paper_like_plan(5)
    _, mission_plan = write_inputs(tmp_path, plan, "ardupilot")
    port = free_udp_port()
    vehicles(build(plan, "ardupilot"), f"udpout://127.0.0.1:{port}")
    assert cli.main(["upload", str(mission_plan), "--connect", f"udpin://127.0.0.1:{port}"]) == 0
    out, err = capsys.readouterr()
    n = len(build(plan, "ardupilot").items)
    assert out == f"uploaded   {n} items to ardupilot multirotor, verified by download\n"
    assert "\nspeed limit set: WPNAV_SPEED = 1200\n" in err  # once, in fly's words
    assert "uploaded" not in err


def test_cli_upload_rejected_by_the_vehicle_is_a_failure(vehicles, tmp_path, capsys):
    plan = paper_like_plan(5)
    m = build(plan, "px4")
    path = formats.write(m, tmp_path / "mission.waypoints")
    rows = [line.split("\t") for line in path.read_text().splitlines()]
    waypoint = [i for i, cols in enumerate(rows) if cols[3:4] == ["16"]][1]
    rows[waypoint][3] = "31000"  # a command PX4 does not know: it NACKs the item
    path.write_text("".join("\t".join(cols) + "\n" for cols in rows))
    port = free_udp_port()
    sim = vehicles(m, f"udpout://127.0.0.1:{port}")
    assert cli.main(["upload", str(path), "--connect", f"udpin://127.0.0.1:{port}"]) == 1
    err = capsys.readouterr().err
    assert "\nmavplan: error: mission upload failed: " in err and "Traceback" not in err
    assert sim.status().mission_count == 0  # nothing half-stored, nothing claimed


def test_cli_connecting_where_nothing_answers_fails_within_the_timeout(tmp_path, capsys):
    _, mission_plan = write_inputs(tmp_path, paper_like_plan(1), "px4")
    url = f"udpin://127.0.0.1:{free_udp_port()}"
    t0 = time.monotonic()
    rc = cli.main(["upload", str(mission_plan), "--connect", url, "--timeout", "1"])
    assert rc == 1 and time.monotonic() - t0 < 5.0
    err = capsys.readouterr().err
    assert err == (
        f"mavplan: error: no autopilot heartbeat on {url} within 1 s (is the vehicle or SITL "
        "running and sending to this address?)\n"
    )


def test_cli_report_of_a_jsonl_and_a_tlog(routed_flight, tmp_path, capsys):
    d, plan = routed_flight["dir"], routed_flight["plan"]
    for log in ("fly.jsonl", "flight.tlog"):
        out = tmp_path / log
        assert (
            cli.main(["report", str(d / log), "--plan", str(d / "plan.json"), "-o", str(out)]) == 0
        )
        text = capsys.readouterr().out
        assert f"flown      K = {plan.k} of {plan.k} planned" in text
        assert json.loads((out / "report.json").read_text())["k_flown"] == plan.k
    assert cli.main(["report", str(tmp_path / "none.jsonl"), "--plan", str(d / "plan.json")]) == 2
    assert "flight log" in capsys.readouterr().err


def test_demo_flies_the_path_budget_at_the_vehicles_top_speed(tmp_path, capsys):
    sc = random_scenario(
        8, 600.0, 6, v_max_m_s=30.0, flight_time_s=40.0, radius_m=60.0, altitude_m=15.0
    )
    save(sc, tmp_path / "scenario.yaml")
    out = tmp_path / "demo"
    argv = ["demo", str(tmp_path / "scenario.yaml"), "-o", str(out), "--speedup", str(SPEEDUP)]
    assert cli.main(argv) == 0
    text = capsys.readouterr().out
    assert "V_max = 30 m/s is beyond a px4 multirotor (at most 20 m/s): flying the same 1200 m " \
        "budget at 20 m/s, T = 60 s" in text  # fmt: skip
    r = json.loads((out / "report.json").read_text())
    assert (r["v_max_m_s"], r["flight_time_budget_s"]) == (20.0, 60.0)
    assert r["k_flown"] == r["k_planned"] > 0 and r["speed_within_v_max"]
    assert {p.name for p in out.iterdir()} >= {
        "plan.json", "mission.plan", "mission.waypoints", "mission.geojson", "mission.kml",
        "flight.jsonl", "report.json", "report.png", "report.html",
    }  # fmt: skip
