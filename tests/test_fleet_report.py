"""`mavplan report` of a fleet (issue 19, item 4): a fleet planned by the fleet greedy, each
route flown at once on its own built-in vehicle (a PX4 and an ArduPilot one) by `mavplan fly`,
one of them through a router that records a .tlog as QGroundControl would; then the logs
reported together, by route id or in the fleet's order, in one format or mixed. Hand-made
tracks pin the separation's clock alignment, sorties and the off-route note exactly."""

from __future__ import annotations

import functools
import json
import struct
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest
from ground import Router, mavplan_process

from mavplan import cli, fleetreport, flightlog, mission, planning, report
from mavplan import scenario as S
from mavplan.api import write_mission_files
from mavplan.errors import InputError
from mavplan.planning.fleet import SEPARATION_WARN_M
from mavplan.sim import SimVehicle, free_udp_port

ROOT = Path(__file__).resolve().parent.parent
SPEEDUP = 10.0
"""Slow enough that two flights started a moment apart overlap for most of their 40 s."""
FLIGHT_TIMEOUT_S = 90.0
FIRMWARE = {"a": "px4", "b": "ardupilot"}


@functools.cache
def fleet_plan(sorties: int = 0):
    """Two copters launching 30 m apart over 6 SNs in a 300 m square (T = 45 s, V_max 10 m/s),
    planned together: 5 SNs, 1 for a and 4 for b; or that uav flying ``sorties`` sorties."""
    base = S.random_scenario(
        6, 300.0, 2, v_max_m_s=10.0, flight_time_s=45.0, radius_m=30.0, altitude_m=15.0
    ).to_dict()
    uav = base.pop("uav")
    a = {**uav, "start_m": [-150.0, -150.0], "end_m": [-150.0, -150.0]}
    b = {**uav, "start_m": [-120.0, -150.0], "end_m": [-120.0, -150.0]}
    doc = {**base, "uav": a, "sorties": sorties} if sorties else {**base, "fleet": [
        {"id": "a", **a}, {"id": "b", **b}]}  # fmt: skip
    return planning.plan(S.from_dict(doc), "greedy", margin_m=8.0)


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """The fleet flown at once, each route by its own ``mavplan fly`` process (MAVSDK's
    ctypes client flies one vehicle per process) on its own built-in vehicle: a.jsonl, b.jsonl
    (our logger) and b.tlog (the router's)."""
    d = tmp_path_factory.mktemp("fleet")
    fleet = fleet_plan()
    fleet.save(d / "plan.json")
    sims, procs = [], {}
    gcs = free_udp_port()
    router = Router([gcs], d / "b.tlog")
    try:
        for vid, route in zip(fleet.ids, fleet.routes, strict=True):
            m = mission.build(route, mission.VehicleProfile(firmware=FIRMWARE[vid]))
            write_mission_files(m, d / vid, route)
            route.save(d / vid / "plan.json")
            port = router.port if vid == "b" else free_udp_port()
            sim = SimVehicle(
                autopilot=m.profile.firmware,
                url=f"udpout://127.0.0.1:{port}",
                home=(m.home_lat_deg, m.home_lon_deg, m.home_alt_m),
                speedup=SPEEDUP,
            )
            sims.append(sim.start())
            watchdog = threading.Timer(FLIGHT_TIMEOUT_S, sim.stop)
            watchdog.daemon = True
            watchdog.start()
            procs[vid] = (
                d / vid / "mission.plan",
                f"udpin://127.0.0.1:{gcs if vid == 'b' else port}",
            )
        for vid, (path, url) in procs.items():
            procs[vid] = mavplan_process(
                "fly", str(path), "--plan", str(path.with_name("plan.json")),
                "-o", str(d / f"{vid}.jsonl"), "--connect", url,
            )  # fmt: skip
        ends = {vid: p.communicate(timeout=FLIGHT_TIMEOUT_S) for vid, p in procs.items()}
    finally:
        for p in procs.values():
            if isinstance(p, subprocess.Popen) and p.poll() is None:
                p.kill()
                p.wait()
        for sim in sims:
            sim.stop()
        router.close()
    for vid, p in procs.items():
        assert p.returncode == 0, ends[vid]
        assert "flight     landed" in ends[vid][0]
    return {"dir": d, "fleet": fleet}


def run_report(d: Path, *args: str, out: str = "report") -> dict:
    assert cli.main(["report", "--plan", str(d / "plan.json"), "-o", str(d / out), *args]) == 0
    return json.loads((d / out / "report.json").read_text())


def logs(d: Path, b: str = "b.jsonl") -> list[str]:
    return ["--flight", f"a={d / 'a.jsonl'}", "--flight", f"b={d / b}"]


def test_the_fleet_report_counts_each_sensor_once_and_each_route_as_its_own_flight(flown, capsys):
    d, fleet = flown["dir"], flown["fleet"]
    r = run_report(d, *logs(d))
    out = capsys.readouterr().out
    # each route's section is the single-vehicle report of its log against its own route
    for vid, route, section in zip(fleet.ids, fleet.routes, r["routes"], strict=True):
        single = report.analyse(flightlog.read_flight(d / f"{vid}.jsonl"), route)
        assert section == {"id": vid, **json.loads(json.dumps(single))}
        assert section["k_flown"] == section["k_planned"] == route.k > 0
        assert section["speed_within_v_max"] and section["reached_end"]
        assert f"{vid:<10} K = {route.k} of {route.k}" in out
    # the fleet's totals: every sensor entered by any vehicle, once
    flown_ids = {s for section in r["routes"] for s in section["flown"]}
    assert r["flown"] == [s for s in fleet.scenario.ids if s in flown_ids]
    assert r["k_flown"] == len(flown_ids) == r["k_planned"] == fleet.k
    assert r["missed"] == [] and r["not_flown"] == []
    assert r["mse"] == pytest.approx(fleet.scenario.mse(r["flown"]))
    assert r["mse_planned"] == pytest.approx(fleet.mse)
    assert set(r["entered_by"]) == flown_ids
    assert r["min_separation_planned_m"] == fleet.stats["min_separation_m"]
    assert r["min_separation_between"] == ["a", "b"] and r["min_separation_m"] > 0
    assert (d / "report" / "report.png").stat().st_size > 10_000
    html = (d / "report" / "report.html").read_text()
    assert "Fleet flight report" in html and str(d / "b.jsonl") in html
    assert f"fleet      2 routes: K = {fleet.k} of {fleet.k} planned" in out
    assert f"separation {r['min_separation_m']:.1f} m flown (a and b" in out


def test_the_live_logs_carry_the_ground_clock_of_a_sped_up_vehicle(flown):
    d = flown["dir"]
    tracks = {name: flightlog.read_flight(d / name) for name in ("a.jsonl", "b.jsonl", "b.tlog")}
    for track in tracks.values():
        assert np.isfinite(track.utc_s).all()
        # UTC seconds per vehicle second: the vehicle's clock runs SPEEDUP times the ground's,
        # or slower when the processor is short (it then skips time), never faster
        _, rate, _ = fleetreport.utc_clock(track)
        assert rate > 0.95 / SPEEDUP
    # the router stamped each of b's messages before it passed it on to the logger
    lag = logger_lag_s(d)
    assert (lag >= -0.001).all()  # the logger keeps milliseconds


def test_a_tlog_gives_its_stamps_as_utc_and_no_position_before_home(tmp_path):
    from pymavlink.dialects.v20 import common

    mav = common.MAVLink(None, srcSystem=1, srcComponent=1)
    frame = fleet_plan().scenario.frame()
    lat, lon = frame.to_geodetic(np.arange(5.0), np.zeros(5))
    with (tmp_path / "f.tlog").open("wb") as fh:

        def put(stamp_s: float, msg) -> None:
            fh.write(struct.pack(">Q", round(stamp_s * 1e6)) + msg.pack(mav))

        for k in range(3):  # ArduPilot before its EKF has an origin
            put(
                1000.0 + k,
                common.MAVLink_global_position_int_message(k * 1000, 0, 0, 0, 0, 0, 0, 0, 0),
            )
        put(
            1003.0,
            common.MAVLink_home_position_message(
                round(lat[0] * 1e7), round(lon[0] * 1e7), 0, 0, 0, 0, [1, 0, 0, 0], 0, 0, 0
            ),
        )
        for k in range(5):
            put(
                1003.5 + k,
                common.MAVLink_global_position_int_message(
                    (3 + k) * 1000, round(lat[k] * 1e7), round(lon[k] * 1e7), 0, 0, 0, 0, 0, 0
                ),
            )
    track = flightlog.read_flight(tmp_path / "f.tlog")
    assert track.t_s.tolist() == [3.0, 4.0, 5.0, 6.0, 7.0]
    assert track.utc_s.tolist() == [1003.5, 1004.5, 1005.5, 1006.5, 1007.5]


def logger_lag_s(d: Path) -> np.ndarray:
    """Per sample of b.jsonl: UTC s from the router's stamp of that message to our logger's."""
    live, routed = (flightlog.read_flight(d / name) for name in ("b.jsonl", "b.tlog"))
    stamped = dict(zip(routed.t_s.tolist(), routed.utc_s.tolist(), strict=True))
    return np.array(
        [u - stamped[t] for t, u in zip(live.t_s.tolist(), live.utc_s.tolist(), strict=True)]
    )


def test_a_mixed_report_jsonl_and_tlog_gives_the_same_fleet(flown):
    d = flown["dir"]
    same = run_report(d, *logs(d), out="jsonl")
    mixed = run_report(d, *logs(d, "b.tlog"), out="mixed")
    assert mixed["routes"][1]["format"] == "tlog"
    for key in ("k_flown", "flown", "missed", "entered_by", "mse", "min_separation_between"):
        assert mixed[key] == same[key], key
    # the router stamped b's messages as it passed them on, our logger as MAVSDK handed them
    # over, later by logger_lag_s: b's two tracks on UTC differ by that lag in vehicle time
    # (÷ its clock's rate), in which the two vehicles close by at most 2·V_max
    lag_s = float(logger_lag_s(d).mean()) / same["clocks"]["b"]["utc_s_per_vehicle_s"]
    off_m = 2 * fleet_plan().scenario.uav.v_max_m_s * lag_s
    assert mixed["min_separation_m"] == pytest.approx(same["min_separation_m"], abs=off_m + 1.0)
    assert mixed["routes"][1]["entries"] == pytest.approx(same["routes"][1]["entries"], abs=0.5)


def test_logs_in_the_fleets_order_are_the_same_report(flown):
    d = flown["dir"]
    named = run_report(d, *logs(d), out="named")
    listed = run_report(d, str(d / "a.jsonl"), str(d / "b.jsonl"), out="listed")
    assert listed == named


def test_a_route_left_out_is_reported_as_not_flown(flown, capsys):
    d, fleet = flown["dir"], flown["fleet"]
    r = run_report(d, "--flight", f"b={d / 'b.jsonl'}", out="only-b")
    a, b = fleet.routes
    assert r["not_flown"] == ["a"] and r["routes"][0]["source"] is None
    assert r["k_flown"] == b.k and set(r["missed"]) == set(a.visited)
    assert r["min_separation_m"] is None
    assert f"a          not flown (no log): 0 of {a.k} planned" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--flight", "c={d}/a.jsonl"], "no route 'c' in the fleet (a, b)"),
        (["--flight", "a={d}/a.jsonl", "--flight", "a={d}/b.jsonl"], "route 'a' is given two"),
        (["--flight", "a={d}/a.jsonl", "--flight", "b={d}/a.jsonl"], "of routes 'a' and 'b'"),
        (["{d}/a.jsonl"], "take 2 logs in that order, got 1"),
        (["{d}/a.jsonl", "--flight", "b={d}/b.jsonl"], "not both"),
        (["--flight", "{d}/a.jsonl"], "expected ID=PATH"),
        (["a={d}/a.jsonl", "b={d}/b.jsonl"], "is given as --flight a="),
        ([], "give each route's log"),
        (["--flight", "a={d}/a.jsonl", "--flight", "b={d}/none.BIN"], "does not exist"),
    ],
)
def test_bad_fleet_input_is_one_line_and_writes_nothing(flown, capsys, args, message):
    d = flown["dir"]
    out = d / "bad"
    argv = ["report", "--plan", str(d / "plan.json"), "-o", str(out)]
    assert cli.main(argv + [a.format(d=d) for a in args]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err
    assert not out.exists()


def test_a_single_vehicle_plan_takes_one_plain_log(flown, tmp_path, capsys):
    d, fleet = flown["dir"], flown["fleet"]
    fleet.routes[1].save(tmp_path / "plan.json")
    argv = ["report", "--plan", str(tmp_path / "plan.json"), "-o", str(tmp_path / "r")]
    assert cli.main([*argv, "--flight", f"b={d / 'b.jsonl'}"]) == 2
    assert "is one vehicle's: give its log alone" in capsys.readouterr().err
    assert cli.main([*argv, str(d / "a.jsonl"), str(d / "b.jsonl")]) == 2
    assert "give one flight log, got 2" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
    assert cli.main([*argv, str(d / "b.jsonl")]) == 0
    single = report.analyse(flightlog.read_flight(d / "b.jsonl"), fleet.routes[1])
    assert json.loads((tmp_path / "r" / "report.json").read_text()) == json.loads(
        json.dumps(single)
    )


# --------------------------------------------------------------------------- hand-made tracks


def straight(route, start_m, end_m, boot_s: float, utc0_s: float, rate: float | None, speed=10.0):
    """A Track flying from ``start_m`` to ``end_m`` (ENU m) at ``speed`` after 2 s on the
    ground, sampled every 0.1 vehicle s from ``boot_s``, whose UTC is utc0_s + rate·(t − boot_s)
    (``rate`` None: no UTC)."""
    p0, p1 = np.asarray(start_m, float), np.asarray(end_m, float)
    length = float(np.hypot(*(p1 - p0)))
    t = np.arange(0.0, 2.0 + length / speed + 1e-9, 0.1)
    s = np.clip((t - 2.0) * speed, 0.0, length)
    xy = p0 + np.outer(s / length, p1 - p0)
    lat, lon = route.scenario.frame().to_geodetic(xy[:, 0], xy[:, 1])
    samples = [
        flightlog.FlightSample(
            boot_s + ti, la, lo, 15.0, speed if 0 < si < length else 0.0,
            utc_s=None if rate is None else utc0_s + rate * ti,
        )
        for ti, si, la, lo in zip(t.tolist(), s.tolist(), lat.tolist(), lon.tolist(), strict=True)
    ]  # fmt: skip
    return flightlog.Track.from_samples(samples, f"{boot_s}.jsonl", "jsonl")


def test_the_separation_lines_the_logs_up_on_utc_whatever_their_boot_clocks_and_speedups():
    fleet = fleet_plan()
    a, b = fleet.routes
    # a flies east along y = 0 from x = -100, b west from x = +100 along y = 40, both at 10 m/s
    # of UTC and both leaving at UTC 1002: they pass 40 m apart at UTC 1012. a's vehicle clock
    # runs 10 times UTC's (a sped-up simulator logged on the ground: 1 m per vehicle second,
    # leaving at vehicle time 37 + 2 = UTC 1001.8 + 0.1·2), b's boots 500 s later
    ta = straight(a, (-100, 0), (100, 0), 37.0, utc0_s=1001.8, rate=0.1, speed=1.0)
    tb = straight(b, (100, 40), (-100, 40), boot_s=537.0, utc0_s=1000.0, rate=1.0)
    r = fleetreport.analyse_fleet({"a": ta, "b": tb}, fleet)
    assert r["min_separation_m"] == pytest.approx(40.0, abs=0.05)
    assert r["min_separation_at_utc_s"] == pytest.approx(1012.0, abs=0.05)
    assert r["separation_kept"] == (fleet.stats["min_separation_m"] - 5.0 <= 40.0)
    # b half a minute later: the two never flew at once
    late = straight(b, (100, 40), (-100, 40), boot_s=537.0, utc0_s=1030.0, rate=1.0)
    r = fleetreport.analyse_fleet({"a": ta, "b": late}, fleet)
    assert r["min_separation_m"] is None
    assert r["separation_notes"] == ["a and b did not fly at once"]
    # a log without UTC cannot be lined up with the others
    blind = straight(b, (100, 40), (-100, 40), boot_s=537.0, utc0_s=0.0, rate=None)
    r = fleetreport.analyse_fleet({"a": ta, "b": blind}, fleet)
    assert r["min_separation_m"] is None and "holds no UTC time" in r["separation_notes"][0]


def flying(route, polyline, name: str, speed=10.0) -> flightlog.Track:
    """A Track of ``route``'s vehicle flying ``polyline`` (ENU m) at ``speed`` from vehicle
    time 0, its UTC 1000 s later."""
    p = np.asarray(polyline, float)
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    s = np.union1d(np.arange(0.0, cum[-1], 1.0), cum)
    lat, lon = route.scenario.frame().to_geodetic(
        np.interp(s, cum, p[:, 0]), np.interp(s, cum, p[:, 1])
    )
    samples = [
        flightlog.FlightSample(t, la, lo, 15.0, speed, utc_s=1000.0 + t)
        for t, la, lo in zip((s / speed).tolist(), lat.tolist(), lon.tolist(), strict=True)
    ]
    return flightlog.Track.from_samples(samples, name, "jsonl")


def test_sorties_have_no_separation_and_a_sensor_off_route_is_named_and_counted_once():
    fleet = fleet_plan(sorties=2)
    one, two = fleet.routes
    assert one.k and two.k
    # on the same clock, sortie-2 flies sortie-1's route up to its way home, then its own
    over = np.vstack([one.waypoints_m[:-1], two.waypoints_m[1:]])
    tracks = {
        "sortie-1": flying(one, one.waypoints_m, "one.jsonl"),
        "sortie-2": flying(two, over, "two.jsonl"),
    }
    r = fleetreport.analyse_fleet(tracks, fleet)
    assert r["min_separation_m"] is None and r["min_separation_planned_m"] is None
    assert r["separation_notes"] == ["sorties fly one after another: no separation"]
    assert r["off_route"] == {s: ["sortie-2"] for s in one.visited}
    assert all(r["entered_by"][s] == ["sortie-1", "sortie-2"] for s in one.visited)
    assert r["k_flown"] == len(r["flown"]) == len(set(one.visited) | set(two.visited))
    assert "sortie-2: entered " not in fleetreport.fleet_summary(r)
    assert f"off route  {one.visited[0]} by sortie-2" in fleetreport.fleet_summary(r)


def test_tracks_flying_the_plan_from_one_departure_fly_its_planned_separation():
    fleet = planning.plan(S.load(ROOT / "missions" / "fleet-3.yaml"), "greedy", margin_m=10.0)
    tracks = {
        vid: flying(r, r.waypoints_m, vid, r.scenario.uav.v_max_m_s)
        for vid, r in zip(fleet.ids, fleet.routes, strict=True)
    }
    r = fleetreport.analyse_fleet(tracks, fleet)
    assert r["k_flown"] == fleet.k and r["missed"] == []
    # the plan's separation is exact between the routes' vertices at V_max; so is the flown one
    # between samples, which hold those vertices
    assert r["min_separation_m"] == pytest.approx(fleet.stats["min_separation_m"], abs=0.01)
    assert r["min_separation_between"] == fleet.stats["min_separation_between"]
    assert r["min_separation_at_utc_s"] == pytest.approx(
        1000.0 + fleet.stats["min_separation_at_s"], abs=0.01
    )
    assert r["separation_kept"] is True
    close = r["min_separation_m"] < SEPARATION_WARN_M
    assert any("closer than 20 m" in w for w in r["warnings"]) == close


def test_an_unknown_route_id_is_an_input_error_in_python_too():
    fleet = fleet_plan()
    track = straight(fleet.routes[0], (-150, -150), (-100, -150), 0.0, 0.0, 1.0)
    with pytest.raises(InputError, match=r"no route 'z' in the fleet plan \(its routes: a, b\)"):
        fleetreport.analyse_fleet({"z": track}, fleet)
