"""Reports from the logs that real autopilots write: ArduPilot's dataflash .BIN and PX4's .ulg.

One short mission per autopilot is flown on its real SITL build (tests/sitl.py) with pymavlink, as
a ground station flies it, while ``mavplan log`` records our live JSONL of the same flight on a
second link. The autopilot's own log must then give the live log's K, entries and missed disks,
and copies of it damaged here (cut short, overwritten in the middle) a partial report that says
where, or a clear error when nothing is readable.
"""

from __future__ import annotations

import functools
import json
import math
import re
import shutil
import signal
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from pymavlink import mavutil
from pymavlink.mavutil import mavlink as ml
from test_flight import mavplan_process, wait_for_lines

import sitl
from mavplan import cli, mission, planning, report
from mavplan.errors import InputError
from mavplan.scenario import random_scenario

pytestmark = pytest.mark.sitl

FLIGHT_WALL_S = 120.0
"""Wall seconds a test flight may take from upload to disarm before it counts as stuck."""
SPEEDUP = 5.0
"""Simulated seconds per wall second: the autopilots time a mission upload out in their own
seconds, so a faster one drops a ground station slowed down by a loaded machine."""


def flown_plan(flight_time_s: float):
    """A 220 m square with 6 SNs: 4 collected at T = 36 s (the mission flown), 6 at T = 55 s."""
    sc = random_scenario(
        6, 220.0, 2, v_max_m_s=10.0, flight_time_s=36.0, radius_m=30.0, altitude_m=15.0
    )
    sc = replace(sc, uav=replace(sc.uav, flight_time_s=flight_time_s))
    return planning.plan(sc, "greedy", margin_m=8.0)


def _send_heartbeat(conn) -> None:
    conn.mav.heartbeat_send(ml.MAV_TYPE_GCS, ml.MAV_AUTOPILOT_INVALID, 0, 0, 0)


def _upload(conn, m: mission.Mission, deadline: float) -> None:
    """The MAVLink mission protocol from the ground station's side, started over when the
    autopilot stops asking for items (it times out on a slow ground station)."""
    while time.monotonic() < deadline:
        conn.mav.mission_count_send(conn.target_system, conn.target_component, len(m.items))
        kinds = ["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"]
        while (msg := conn.recv_match(type=kinds, blocking=True, timeout=2)) is not None:
            if msg.get_type() == "MISSION_ACK":
                if msg.type == ml.MAV_MISSION_ACCEPTED:
                    return
                break  # e.g. a timed-out transfer: start over
            it = m.items[msg.seq]
            conn.mav.mission_item_int_send(
                conn.target_system, conn.target_component, it.seq, it.frame, it.command,
                it.current, it.autocontinue, it.param1, it.param2, it.param3, it.param4,
                it.x_int, it.y_int, it.alt_m,
            )  # fmt: skip
    raise AssertionError("mission upload did not finish")


def _until(conn, deadline: float, done, what: str, act=None) -> float:
    """Read messages until ``done(msg)``; ``act()`` (and a heartbeat) once a second meanwhile.
    Returns the vehicle time (s) of the last GLOBAL_POSITION_INT read before that message."""
    last, t_s = 0.0, math.nan
    while time.monotonic() < deadline:
        if time.monotonic() - last > 1.0:
            last = time.monotonic()
            _send_heartbeat(conn)
            if act is not None:
                act()
        msg = conn.recv_match(blocking=True, timeout=0.2)
        if msg is None or msg.get_srcComponent() != 1:
            continue
        if done(msg):
            return t_s
        if msg.get_type() == "GLOBAL_POSITION_INT":
            t_s = msg.time_boot_ms / 1000.0
    raise AssertionError(f"the autopilot never {what}")


def _armed(msg) -> bool:
    return msg.get_type() == "HEARTBEAT" and bool(msg.base_mode & ml.MAV_MODE_FLAG_SAFETY_ARMED)


def fly(ap: sitl.Autopilot, m: mission.Mission) -> float:
    """Upload ``m``, take off and fly it in AUTO until the autopilot lands and disarms; returns
    the vehicle time (s) of its last position before the disarm."""
    deadline = time.monotonic() + FLIGHT_WALL_S
    if ap.firmware == "px4":  # its GCS link answers whoever speaks to it first
        conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{18570 + ap.instance}")
        _send_heartbeat(conn)
    else:
        conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{5760 + 10 * ap.instance}")
    try:
        conn.wait_heartbeat(timeout=10)
        _upload(conn, m, deadline)
        conn.mav.request_data_stream_send(conn.target_system, 0, ml.MAV_DATA_STREAM_ALL, 4, 1)
        cmd = conn.mav.command_long_send
        sysid, comp = conn.target_system, conn.target_component
        arm = functools.partial(cmd, sysid, comp, ml.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, *[0] * 6)
        if ap.firmware == "px4":  # AUTO.MISSION (custom main mode 4, sub mode 4) takes off
            custom = ml.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            auto = functools.partial(cmd, sysid, comp, ml.MAV_CMD_DO_SET_MODE, 0, custom, 4, 4,
                                     *[0] * 4)  # fmt: skip
            _until(conn, deadline, _armed, "armed", lambda: (auto(), arm()))
        else:  # ArduCopter: take off in GUIDED, then AUTO
            guided = conn.mode_mapping()["GUIDED"]
            _until(conn, deadline,
                   lambda x: x.get_type() == "HEARTBEAT" and x.custom_mode == guided,
                   "switched to GUIDED", lambda: conn.set_mode("GUIDED"))  # fmt: skip
            _until(conn, deadline, _armed, "armed", arm)
            alt = m.items[1].alt_m
            takeoff = functools.partial(cmd, sysid, comp, ml.MAV_CMD_NAV_TAKEOFF, 0, *[0] * 6, alt)
            _until(conn, deadline,
                   lambda x: x.get_type() == "GLOBAL_POSITION_INT" and x.relative_alt > 900 * alt,
                   "climbed to the mission altitude", takeoff)  # fmt: skip
            conn.set_mode("AUTO")
        return _until(conn, deadline, lambda x: x.get_type() == "HEARTBEAT" and not _armed(x),
                      "landed and disarmed")  # fmt: skip
    finally:
        conn.close()


def wait_for_vehicle_time(path: Path, t_s: float, timeout_s: float, proc) -> None:
    """Until the live log at ``path`` holds a sample at vehicle time ``t_s`` or later."""
    deadline = time.monotonic() + timeout_s
    while report.read_flight(path).t_s[-1] < t_s:
        assert proc.poll() is None and time.monotonic() < deadline, f"{path} stopped before {t_s} s"
        time.sleep(0.2)


@pytest.fixture(
    scope="module",
    # each flight's tests on one xdist worker (make test runs --dist loadgroup): one flight each
    params=[pytest.param(n, marks=pytest.mark.xdist_group(n)) for n in ("arducopter", "px4")],
)
def flight(request, tmp_path_factory):
    """One real flight of ``flown_plan(36)``: the autopilot's own log and our live JSONL of it."""
    name = request.param
    d = tmp_path_factory.mktemp(name)
    plan = flown_plan(36.0)
    plan.save(d / "plan.json")
    start = mission.build(plan)  # the plan's start is home for either autopilot
    home = (start.home_lat_deg, start.home_lon_deg, start.home_alt_m)
    with sitl.autopilot(name, home, speedup=SPEEDUP) as ap:
        m = mission.build(plan, mission.VehicleProfile(firmware=ap.firmware))
        second = f"tcpout://127.0.0.1:{5762 + 10 * ap.instance}"  # ArduPilot's second port
        link = ap.url if ap.firmware == "px4" else second
        live = d / "live.jsonl"
        logger = mavplan_process(
            "log", "--plan", str(d / "plan.json"), "-o", str(live), "--connect", link
        )
        try:
            wait_for_lines(live, 1, 30.0, logger)
            landed_s = fly(ap, m)
            wait_for_vehicle_time(live, landed_s, 60.0, logger)  # a loaded machine makes it lag
        finally:
            logger.send_signal(signal.SIGINT)
            _, stderr = logger.communicate(timeout=30)
        assert logger.returncode == 0, stderr
        ap.stop()  # the autopilot closes its log
        (log,) = ap.logs()
        onboard = d / log.name
        shutil.copy(log, onboard)
    track = report.read_flight(onboard)
    return {"name": name, "plan": plan, "dir": d, "live": live, "log": onboard, "track": track}


FORMAT = {"arducopter": "dataflash", "px4": "ulog"}


def departure_s(track: report.Track, plan) -> float:
    """Vehicle time (s) at which the report puts the departure."""
    cov = report.Coverage(plan)
    for t, (x, y) in zip(track.t_s.tolist(), report.track_enu(track, plan), strict=True):
        cov.update(t, x, y)
        if cov.t_departure is not None:
            return cov.t_departure
    raise AssertionError("the vehicle never departed")


def entered_at_s(r: dict, t_departure_s: float) -> dict[str, float]:
    """The report's entries as vehicle times (s)."""
    return {sid: t_departure_s + t for sid, t in r["entries"].items()}


@pytest.mark.parametrize("planned_t_s", [36.0, 55.0], ids=["plan-flown", "wider-plan"])
def test_the_autopilots_log_gives_the_live_logs_k_entries_and_missed_disks(flight, planned_t_s):
    plan = flown_plan(planned_t_s)
    live_track = report.read_flight(flight["live"])
    live = report.analyse(live_track, plan)
    onboard_track = flight["track"]
    onboard = report.analyse(onboard_track, plan)
    assert onboard["format"] == FORMAT[flight["name"]] and onboard["warnings"] == []
    assert live["k_flown"] > 0 and live["reached_end"]
    if planned_t_s > 36.0:
        assert live["missed"], "the wider plan needs disks that this flight misses"
    for key in ("k_flown", "flown", "missed", "extra", "departed", "reached_end"):
        assert onboard[key] == live[key], key
    # the moments of entry agree; the report counts them from the departure, which each log
    # samples at its own rate (the live one at 10 Hz, with the pauses of its link)
    dep_live, dep = departure_s(live_track, plan), departure_s(onboard_track, plan)
    assert entered_at_s(onboard, dep) == pytest.approx(entered_at_s(live, dep_live), abs=0.1)
    live_step = float(np.diff(live_track.t_s).max())
    assert abs(dep - dep_live) <= live_step
    assert onboard["entries"] == pytest.approx(live["entries"], abs=live_step + 0.1)
    assert onboard["flight_time_s"] == pytest.approx(live["flight_time_s"], abs=2 * live_step)
    assert onboard["missed_by_m"] == pytest.approx(live["missed_by_m"], abs=0.5)
    # the speed is the autopilot's own velocity estimate, as GLOBAL_POSITION_INT carries it
    assert onboard["max_ground_speed_m_s"] == pytest.approx(live["max_ground_speed_m_s"], abs=0.2)
    assert onboard["max_rel_alt_m"] == pytest.approx(live["max_rel_alt_m"], abs=0.5)


def damaged(flight, tmp_path, name: str, change) -> Path:
    """A copy of the flight's log with its bytes changed by ``change(bytearray)``."""
    data = bytearray(flight["log"].read_bytes())
    change(data)
    path = tmp_path / f"{name}{flight['log'].suffix}"
    path.write_bytes(bytes(data))
    return path


def mid_flight(flight, width_s: float = 0.0) -> tuple[int, int]:
    """Byte offsets of the log around the middle of the flight (between departure and arrival),
    ``width_s`` of vehicle time apart, taking the log as written at a steady rate: near enough
    to land inside the flight, which is what the tests need."""
    full = flight["track"]
    r = report.analyse(full, flight["plan"])
    mid = departure_s(full, flight["plan"]) + r["flight_time_s"] / 2
    t0, t1 = float(full.t_s[0]), float(full.t_s[-1])
    size = flight["log"].stat().st_size
    return tuple(int(size * (t - t0) / (t1 - t0)) for t in (mid, mid + width_s))


def test_a_log_cut_short_reports_the_flight_up_to_the_cut_and_says_where(flight, tmp_path, capsys):
    plan = flight["plan"]
    at, _ = mid_flight(flight)
    cut = damaged(flight, tmp_path, "cut", lambda b: b.__delitem__(slice(at, None)))
    full, part = flight["track"], report.read_flight(cut)
    t_end = float(part.t_s[-1])
    (warning,) = part.warnings
    assert f"cut short: it stops at t = {t_end:.1f} s with the vehicle still armed" in warning
    r_full, r = report.analyse(full, plan), report.analyse(part, plan)
    assert r["warnings"] == [warning] and not r["reached_end"]
    # every disk entered before the cut, as the whole log has it; none after
    before = {s: t for s, t in r_full["entries"].items() if t <= r["flight_time_s"]}
    assert r["entries"] == before
    assert np.array_equal(part.t_s, full.t_s[: len(part)])

    out = tmp_path / "report"
    argv = ["report", str(cut), "--plan", str(flight["dir"] / "plan.json"), "-o", str(out)]
    assert cli.main(argv) == 0
    assert f"warning    {warning}" in capsys.readouterr().out
    assert json.loads((out / "report.json").read_text())["warnings"] == [warning]
    assert "cut short" in (out / "report.html").read_text()


def test_a_log_overwritten_in_the_middle_is_read_around_the_damage_and_says_where(flight, tmp_path):
    lo, hi = mid_flight(flight, width_s=3.0)

    def overwrite(b: bytearray) -> None:
        b[lo:hi] = b"\xff" * (hi - lo)  # as an interrupted card write leaves erased flash

    plan = flight["plan"]
    full = flight["track"]
    part = report.read_flight(damaged(flight, tmp_path, "holed", overwrite))
    lost = np.setdiff1d(full.t_s, part.t_s)
    assert len(lost)
    a = float(part.t_s[part.t_s < lost.min()][-1])  # the last position before the damage
    assert np.array_equal(part.t_s[part.t_s <= a], full.t_s[full.t_s <= a])
    (warning,) = part.warnings
    r_full, r = report.analyse(full, plan), report.analyse(part, plan)
    if "damaged" in warning or flight["name"] == "px4":  # pyulog finds the next sync marker
        b = float(part.t_s[part.t_s > a][0])
        assert f"damaged: no position between t = {a:.1f} s and t = {b:.1f} s" in warning
        assert lost.max() < b and part.t_s[-1] == full.t_s[-1]  # read on to the end
        assert r["reached_end"] == r_full["reached_end"]
    else:  # pymavlink's indexer stops where a false header after the damage names no message
        assert f"cut short: it stops at t = {a:.1f} s" in warning and part.t_s[-1] == a
    t_dep = departure_s(full, plan)
    before = {s: t for s, t in r_full["entries"].items() if t_dep + t < a}
    assert {s: r["entries"][s] for s in before} == before


def test_a_log_cut_to_its_first_kilobyte_is_a_clear_error(flight, tmp_path):
    cut = damaged(flight, tmp_path, "head", lambda b: b.__delitem__(slice(1024, None)))
    with pytest.raises(InputError, match=f"^{re.escape(str(cut))}: "):
        report.read_flight(cut)
