"""Reports from the logs that real autopilots write: ArduPilot's dataflash .BIN and PX4's .ulg.

One short mission per autopilot is flown on its real SITL build (tests/sitl.py) by ``vehicle.fly``,
which records our live JSONL of the flight. The autopilot's own log must then give the live log's
K, entries and missed disks,
and copies of it damaged here (cut short, overwritten in the middle) a partial report that says
where, or a clear error when nothing is readable.
"""

from __future__ import annotations

import asyncio
import json
import re
import shutil
import struct
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import sitl
from mavplan import cli, fleetreport, flightlog, mission, planning, report, vehicle
from mavplan.errors import InputError
from mavplan.scenario import random_scenario
from mavplan.vehicle.flight import first
from mavplan.vehicle.link import Link

pytestmark = pytest.mark.sitl

FLIGHT_WALL_S = 120.0
"""Wall seconds the autopilot may take to disarm after landing before it counts as stuck."""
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


async def _until_disarmed(url: str) -> None:
    """Until the autopilot has disarmed after its landing (it then closes its log whole)."""
    async with Link(url) as link:
        await first(
            link.telemetry.subscribe_armed(), lambda armed: not armed, FLIGHT_WALL_S, "the disarm"
        )


@pytest.fixture(scope="module", params=["arducopter", "px4"])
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
        live = d / "live.jsonl"
        assert vehicle.fly(m, plan, ap.url, live).end == "landed"
        asyncio.run(_until_disarmed(ap.url))
        ap.stop()  # the autopilot closes its log
        (log,) = ap.logs()
        onboard = d / log.name
        shutil.copy(log, onboard)
    track = flightlog.read_flight(onboard)
    return {"name": name, "plan": plan, "dir": d, "live": live, "log": onboard, "track": track}


FORMAT = {"arducopter": "dataflash", "px4": "ulog"}


def departure_s(track: flightlog.Track, plan) -> float:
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
    live_track = flightlog.read_flight(flight["live"])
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
    # each log places the departure at its own last sample within 3 m of the start, and their
    # positions come from different estimator outputs: they differ by up to a live step and a
    # bit, as the entries below (seen: 0.136 s and 0.120 s against live steps of 0.104, 0.112)
    assert abs(dep - dep_live) <= live_step + 0.1
    assert onboard["entries"] == pytest.approx(live["entries"], abs=live_step + 0.1)
    assert onboard["flight_time_s"] == pytest.approx(live["flight_time_s"], abs=2 * live_step)
    assert onboard["missed_by_m"] == pytest.approx(live["missed_by_m"], abs=0.5)
    # the speed is the autopilot's own velocity estimate, as GLOBAL_POSITION_INT carries it
    assert onboard["max_ground_speed_m_s"] == pytest.approx(live["max_ground_speed_m_s"], abs=0.2)
    assert onboard["max_rel_alt_m"] == pytest.approx(live["max_rel_alt_m"], abs=0.5)


def test_the_autopilots_log_carries_its_gps_time_as_utc_where_its_gps_gives_one(flight):
    track = flight["track"]
    if flight["name"] == "px4":  # SIH's simulated GPS sends time_utc_usec 0
        assert not np.isfinite(track.utc_s).any()
        assert fleetreport.utc_clock(track) is None
        return
    known = np.isfinite(track.utc_s)  # from the first GPS message on (a POS may come before)
    assert known[int(np.argmax(known)) :].all() and known.mean() > 0.9
    _, rate, _ = fleetreport.utc_clock(track)
    assert rate == pytest.approx(1.0, abs=1e-4)  # GPS time runs on the vehicle's clock
    # SITL's GPS clock starts at the computer's clock of its launch (then runs at its speedup)
    assert abs(track.utc_s[known][0] - time.time()) < 3600.0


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
    full, part = flight["track"], flightlog.read_flight(cut)
    t_end = float(part.t_s[-1])
    # the damage adds one warning to those of the whole log (a loaded SITL may leave real gaps)
    (warning,) = set(part.warnings) - set(full.warnings)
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


STORED = {
    "px4": lambda t, lat, lon: (struct.pack("<dd", lat, lon), 0),
    "arducopter": lambda t, lat, lon: (
        struct.pack("<Qii", round(t * 1e6), round(lat * 1e7), round(lon * 1e7)),
        8,
    ),
}
"""A position sample (time s, latitude, longitude) as each log stores it, and where its latitude
is in those bytes: PX4's vehicle_global_position lat, lon side by side as doubles (degrees);
ArduPilot's POS TimeUS (µs) then Lat, Lng as int32 (1e-7 degrees): without its time, the same
Lat, Lng also matches a TERR message of that moment."""
VALUES_BYTES = {"px4": 20, "arducopter": 16}
"""Bytes from a position message's latitude to the end of its altitude: PX4's lat, lon (double)
and alt (float); ArduPilot's Lat, Lng (int32), Alt and RelHomeAlt (float)."""


def position_offset(flight, at: int) -> tuple[int, float]:
    """Byte offset of the latitude of a position sample stored within 100 kB after ``at``, and the
    sample's time (s). Only samples within 5 s of the time at ``at`` (as ``mid_flight`` takes it)
    are looked for: home_position stores the position at the start again."""
    data, full = flight["log"].read_bytes(), flight["track"]
    t0, t1 = float(full.t_s[0]), float(full.t_s[-1])
    near = np.abs(full.t_s - (t0 + (t1 - t0) * at / len(data))) < 5.0
    for t, lat, lon in zip(full.t_s[near], full.lat_deg[near], full.lon_deg[near], strict=True):
        stored, lat_at = STORED[flight["name"]](t, lat, lon)
        if (offset := data.find(stored, at, at + 100_000)) >= 0:
            return offset + lat_at, float(t)
    raise AssertionError("no position of the track is stored within 100 kB after the offset")


def test_a_position_whose_values_are_erased_is_skipped_and_said(flight, tmp_path):
    lo, t_hit = position_offset(flight, mid_flight(flight)[0])
    hi = lo + VALUES_BYTES[flight["name"]]

    def erase(b: bytearray) -> None:
        b[lo:hi] = b"\xff" * (hi - lo)

    full = flight["track"]
    part = flightlog.read_flight(damaged(flight, tmp_path, "erased", erase))
    assert np.setdiff1d(full.t_s, part.t_s).tolist() == [t_hit]
    (warning,) = set(part.warnings) - set(full.warnings)
    assert warning == (
        "the log is damaged: 1 position sample(s) with unreadable values skipped, "
        f"the first at t = {t_hit:.1f} s"
    )
    r_full, r = report.analyse(full, flight["plan"]), report.analyse(part, flight["plan"])
    for key in ("k_flown", "flown", "missed", "reached_end"):
        assert r[key] == r_full[key], key


def test_a_log_overwritten_in_the_middle_is_read_around_the_damage_and_says_where(flight, tmp_path):
    at, end = mid_flight(flight, width_s=3.0)
    # the damage starts inside a position message, whose tail then reads as erased flash
    lo, t_hit = position_offset(flight, at)
    hi = lo + end - at

    def overwrite(b: bytearray) -> None:
        b[lo:hi] = b"\xff" * (hi - lo)  # as an interrupted card write leaves erased flash

    plan = flight["plan"]
    full = flight["track"]
    part = flightlog.read_flight(damaged(flight, tmp_path, "holed", overwrite))
    lost = np.setdiff1d(full.t_s, part.t_s)
    assert t_hit in lost
    columns = (part.t_s, part.lat_deg, part.lon_deg, part.rel_alt_m, part.ground_speed_m_s)
    assert all(np.isfinite(c).all() for c in columns)
    a = float(part.t_s[part.t_s < lost.min()][-1])  # the last position before the damage
    assert np.array_equal(part.t_s[part.t_s <= a], full.t_s[full.t_s <= a])
    # the damage adds one warning to those of the whole log (a loaded SITL may leave real gaps)
    (warning,) = set(part.warnings) - set(full.warnings)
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
        flightlog.read_flight(cut)
