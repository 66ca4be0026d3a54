"""The flight knows the wind (issue 18 item 4), on real ArduCopter SITL in its own wind.

One flight: a plan made for still air (V_max 10 m/s, T = 50 s for its 40 s) flown by
``vehicle.fly`` through SITL's 8 m/s from 45°, with the EKF's drag fusion on (ArduPilot's own
``copter-wind-estimates.parm`` values; without them ArduCopter estimates no wind). SITL scales
its wind by sqrt(height / SIM_WIND_T_ALT) below SIM_WIND_T_ALT (default 60 m: 5.7 m/s at 30 m):
set to 10 m, the copter flies its 30 m legs in the whole 8 m/s. (Blown at full speed down to
the ground, SIM_WIND_T 1, it landed and never disarmed.) The legs run east, into the wind's
north-east quarter, where this copter at its top airspeed makes about 4 m/s over the ground.
A ground station's .tlog of the same flight is written beside it by a pymavlink listener on
SITL's second MAVLink port, as MAVProxy would.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import sitl
from mavplan import flightlog, mission, planning, report, vehicle
from mavplan.geodesy import Origin
from mavplan.scenario import from_dict
from mavplan.vehicle.link import Link
from mavplan.vehicle.speed import set_param
from mavplan.vehicle.windwatch import WindWatch
from mavplan.wind import Wind

pytestmark = pytest.mark.sitl

HOME = Origin(-35.363261, 149.165230, 584.0)
SITL_WIND = Wind(8.0, 45.0)
WIND_PARAMS = {
    "SIM_WIND_SPD": SITL_WIND.speed_m_s,
    "SIM_WIND_DIR": SITL_WIND.from_deg,
    "SIM_WIND_TURB": 0.0,
    "SIM_WIND_T_ALT": 10.0,
    "EK3_DRAG_BCOEF_X": 9.5,
    "EK3_DRAG_BCOEF_Y": 9.5,
    "EK3_DRAG_MCOEF": 0.082,
}
SPEEDUP = 20.0
SESSION_TIMEOUT_S = 300.0
"""Wall seconds the SITL lives: a flight that never ends fails on the lost link instead of
hanging the suite (the flight takes under a minute)."""
SPEED_TOL_M_S = 0.5
DIRECTION_TOL_DEG = 6.0
"""How near the EKF's mean estimate over the legs lies to SITL's wind: measured 7.86-7.87 m/s
from 42.9° in every log of five flights (0.13 m/s and 2.1° off)."""


def calm_plan():
    """Two sensors on a 400 m line to the east, V_max 10 m/s, T = 50 s (40 s in still air),
    30 m up."""
    sc = from_dict(
        {
            "name": "across-the-wind",
            "origin": {"lat_deg": HOME.lat_deg, "lon_deg": HOME.lon_deg, "alt_m": HOME.alt_m},
            "uav": {
                "start_m": [0, 0],
                "end_m": [400, 0],
                "v_max_m_s": 10.0,
                "flight_time_s": 50.0,
                "altitude_m": 30.0,
            },
            "sensors": [
                {"id": "a", "x_m": 130, "y_m": 0, "radius_m": 30},
                {"id": "b", "x_m": 260, "y_m": 0, "radius_m": 30},
            ],
        }
    )
    return planning.plan(sc, "greedy")


async def _set_params(url: str, params: dict[str, float]) -> dict[str, float]:
    async with Link(url, 30.0) as link:
        return {name: await set_param(link, name, value) for name, value in params.items()}


TLOG_LISTENER = """
import select, sys, time
from pymavlink import mavutil
conn = mavutil.mavlink_connection(sys.argv[1], source_system=250)
conn.setup_logfile(sys.argv[2])
conn.wait_heartbeat(timeout=30)
for stream, hz in ((0, 0), (6, 10), (2, 2), (12, 2)):  # none; POSITION, EXT_STATUS, EXTRA3
    conn.mav.request_data_stream_send(conn.target_system, 1, stream, hz, int(hz > 0))
print("listening", flush=True)
until, deadline, latest = None, None, 0.0
while until is None or (latest < until and time.monotonic() < deadline):
    msg = conn.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=0.2)
    if msg is not None:
        latest = msg.time_boot_ms / 1000.0
    if until is None and select.select([sys.stdin], [], [], 0)[0]:
        until, deadline = float(sys.stdin.readline()), time.monotonic() + 60.0
conn.logfile.close()
"""
"""A ground station's .tlog: pymavlink on SITL's second MAVLink port (positions, mission state
and the wind only), in a process of its own. Told the vehicle time of the flight's last sample,
it reads on until it has logged it: on a loaded machine it lags seconds behind the vehicle, and
stopped at once it lost the last minute of flight."""


@contextlib.contextmanager
def _tlog(instance: int, path: Path):
    """Yields a function to call with the vehicle time (s) the .tlog must reach."""
    url = f"tcp:127.0.0.1:{5762 + 10 * instance}"
    listener = subprocess.Popen(
        [sys.executable, "-c", TLOG_LISTENER, url, str(path)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )

    def finish(t_s: float) -> None:
        listener.stdin.write(f"{t_s}\n")
        listener.stdin.flush()
        listener.wait(90)

    try:
        assert listener.stdout.readline().strip() == "listening"
        yield finish
    finally:
        if listener.poll() is None:
            listener.kill()
            listener.wait()


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    d = tmp_path_factory.mktemp("copter-wind")
    plan = calm_plan()
    plan.save(d / "plan.json")
    m = mission.build(plan, mission.VehicleProfile(firmware="ardupilot"))
    home = (m.home_lat_deg, m.home_lon_deg, m.home_alt_m)
    with sitl.autopilot("arducopter", home, speedup=SPEEDUP) as ap:
        watchdog = threading.Timer(SESSION_TIMEOUT_S, ap.stop)
        watchdog.daemon = True
        watchdog.start()
        kept = asyncio.run(_set_params(ap.url, WIND_PARAMS))
        try:
            with _tlog(ap.instance, d / "flight.tlog") as finish_tlog:
                t0 = time.monotonic()
                result = vehicle.fly(m, plan, ap.url, d / "flight.jsonl")
                wall = time.monotonic() - t0
                finish_tlog(float(flightlog.read_flight(d / "flight.jsonl").t_s[-1]))
        finally:
            watchdog.cancel()
        for log in ap.logs():
            shutil.copy(log, d / "flight.BIN")
    print(f"copter in wind: {wall:.0f} wall s, notes {result.log.wind_notes}")
    return {"dir": d, "plan": plan, "result": result, "kept": kept}


def _estimate_over_the_legs(track: flightlog.Track, plan) -> Wind:
    r = report.analyse(track, plan)
    assert r["wind_estimated"] is not None
    return Wind(**r["wind_estimated"])


def _near_sitl_wind(w: Wind) -> bool:
    off = (w.from_deg - SITL_WIND.from_deg + 180.0) % 360.0 - 180.0
    return abs(w.speed_m_s - SITL_WIND.speed_m_s) <= SPEED_TOL_M_S and abs(off) <= (
        DIRECTION_TOL_DEG
    )


def test_sitl_kept_the_wind_and_the_drag_fusion(flown):
    assert flown["kept"] == pytest.approx(WIND_PARAMS, abs=1e-6)


@pytest.mark.parametrize("log", ["flight.jsonl", "flight.tlog", "flight.BIN"])
def test_every_log_of_the_flight_holds_estimates_near_the_sitl_wind(flown, log):
    track = flightlog.read_flight(flown["dir"] / log)
    assert report.analyse(track, flown["plan"])["reached_end"]  # the whole flight
    assert track.has_wind
    w = _estimate_over_the_legs(track, flown["plan"])
    assert _near_sitl_wind(w), w


def test_the_airspeed_flown_is_the_copters_top_airspeed_into_the_wind(flown):
    """Ground velocity − estimate: this copter at its top airspeed makes 4 m/s over the ground
    at 45° into an 8 m/s wind (measured: 10.9 m/s mean airspeed, 3.96 m/s ground speed)."""
    r = report.analyse(flightlog.read_flight(flown["dir"] / "flight.jsonl"), flown["plan"])
    assert 10.0 <= r["mean_airspeed_m_s"] <= 11.5
    assert r["mean_ground_speed_m_s"] < 8.0
    assert r["flight_time_s"] > r["flight_time_budget_s"]


def test_fly_warns_that_the_calm_plan_breaks_t_and_says_by_how_much(flown):
    notes = flown["result"].log.wind_notes
    assert notes, "no wind warning"
    first = notes[0]
    assert first.startswith("warning: wind estimate ") and "(plan: calm)" in first
    assert "against T = 50 s (+" in first
    assert len(notes) <= 3  # said again only when it changes materially


def test_the_report_shows_planned_and_estimated_wind_and_the_predicted_time(flown):
    d, plan = flown["dir"], flown["plan"]
    doc = report.write_report(flightlog.read_flight(d / "flight.jsonl"), plan, d / "report")
    text = report.summary(doc)
    assert doc["wind_planned"] == {"speed_m_s": 0.0, "from_deg": 0.0}
    assert doc["predicted_flight_s"] == pytest.approx(plan.length_m / 10.0, abs=1e-3)
    assert "wind       planned calm, estimated " in text
    assert f"predicted {plan.length_m / 10.0:.1f} s (+" in text
    assert math.isfinite(doc["max_airspeed_m_s"])
    assert (d / "report" / "report.png").stat().st_size > 0


def test_the_tlog_and_the_jsonl_agree_on_the_estimate(flown):
    d, plan = flown["dir"], flown["plan"]
    a, b = (
        _estimate_over_the_legs(flightlog.read_flight(d / f), plan)
        for f in ("flight.jsonl", "flight.tlog")
    )
    assert np.linalg.norm(a.velocity_m_s - b.velocity_m_s) < 0.3


def _replay(track: flightlog.Track, plan) -> list[str]:
    """What fly's wind check says fed a recorded log, sample by sample."""
    cov, watch = report.Coverage(plan), WindWatch(plan)
    xy = report.track_enu(track, plan)
    said = []
    for k, t in enumerate(track.t_s.tolist()):
        cov.update(t, *xy[k])
        if cov.t_departure is None or cov.done:
            continue
        line = watch.update(
            t, xy[k], cov.since_departure(t), flightlog.estimate(*track.wind_m_s[k])
        )
        if line:
            said.append(line)
    return said


@pytest.mark.parametrize("log", ["flight.tlog", "flight.BIN"])
def test_the_wind_check_fed_a_recorded_log_warns_as_the_flight_did(flown, log):
    said = _replay(flightlog.read_flight(flown["dir"] / log), flown["plan"])
    live = flown["result"].log.wind_notes
    assert said and said[0].split(":")[0] == live[0].split(":")[0] == "warning"
    assert "against T = 50 s (+" in said[0]
