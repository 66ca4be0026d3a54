"""The coverage report: pure analysis of flight logs against the plan they flew.

Tracks here are sampled along known polylines at a known speed, so every number the report
gives has an independent expected value; one log is the built-in vehicle's, left on the ground.
Flights of the built-in vehicle are in test_flight.py.
"""

from __future__ import annotations

import asyncio
import json
import re
from dataclasses import replace

import numpy as np
import pytest

from mavplan import cli, flightlog, geometry, report
from mavplan.errors import InputError
from mavplan.planning.result import finish_plan
from mavplan.scenario import random_scenario

SPEED = 12.0
DT = 0.2
BOOT_S = 37.0  # vehicle clock at the first sample: the report must not care
ORDER = [0, 5, 2]  # the hand-made plan's sensors, by index


@pytest.fixture(scope="module")
def plan():
    sc = random_scenario(8, 1500.0, seed=3, v_max_m_s=15.0, flight_time_s=400.0, radius_m=120.0)
    pts = np.vstack([sc.start, sc.centers[ORDER], sc.end])
    return finish_plan(sc, "hand", pts, [None, *ORDER, None], 0.0)


def fly_polyline(plan, polyline, speed=SPEED, dt=DT, ground_s=2.0):
    """FlightSamples of a vehicle that waits ``ground_s`` at the first vertex, then flies the
    polyline at constant ``speed``, sampled every ``dt`` and at every vertex."""
    p = np.asarray(polyline, float)
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.union1d(np.arange(0.0, cum[-1], speed * dt), cum)
    x, y = np.interp(s, cum, p[:, 0]), np.interp(s, cum, p[:, 1])
    t = BOOT_S + ground_s + s / speed
    t = np.concatenate([BOOT_S + np.arange(0.0, ground_s, dt), t])
    x = np.concatenate([np.full(len(t) - len(s), p[0, 0]), x])
    y = np.concatenate([np.full(len(t) - len(s), p[0, 1]), y])
    lat, lon = plan.scenario.frame().to_geodetic(x, y)
    moving = np.r_[np.zeros(len(t) - len(s)), np.full(len(s), speed)]
    return [
        flightlog.FlightSample(float(a), float(b), float(c), 50.0, float(v), i)
        for i, (a, b, c, v) in enumerate(zip(t, lat, lon, moving, strict=True))
    ]


def track(samples):
    return flightlog.Track.from_samples(samples, "test", "jsonl")


def departure_s(speed=SPEED, dt=DT):
    """Arc length (m) of the last sample within STATION_RADIUS_M of the start: where the report
    puts the departure."""
    step = speed * dt
    return step * np.floor(report.STATION_RADIUS_M / step)


def test_flying_the_plan_collects_every_planned_sensor(plan):
    r = report.analyse(track(fly_polyline(plan, plan.waypoints_m)), plan)
    assert r["k_flown"] == r["k_planned"] == plan.k
    assert r["flown"] == list(plan.visited)
    assert r["missed"] == [] and r["extra"] == []
    assert r["mse"] == pytest.approx(plan.mse)
    # entries (s after departure) agree with the plan's entry arc lengths at the known speed
    for sid, d in zip(plan.visited, plan.entry_distance_m, strict=True):
        assert r["entries"][sid] == pytest.approx((d - departure_s()) / SPEED, abs=1e-3)
    # leaving the start and reaching the end each count within STATION_RADIUS_M
    slack = 2 * report.STATION_RADIUS_M / SPEED + DT
    assert r["flight_time_s"] == pytest.approx(plan.length_m / SPEED, abs=slack)
    assert r["max_ground_speed_m_s"] == pytest.approx(SPEED)
    assert r["mean_ground_speed_m_s"] == pytest.approx(SPEED, rel=1e-3)
    assert r["flown_length_m"] == pytest.approx(plan.length_m, abs=2 * report.STATION_RADIUS_M)
    assert r["reached_end"] and r["departed"]
    assert r["speed_within_v_max"]
    assert r["sample_rate_hz"] == pytest.approx(1 / DT, rel=1e-6)


def test_a_straight_flight_misses_the_planned_detours_by_the_right_amount(plan):
    sc = plan.scenario
    line = np.vstack([sc.start, sc.end])
    entered = {sc.ids[i] for i in geometry.disks_entered(line, sc.centers, sc.radii)}
    missed = [sid for sid in plan.visited if sid not in entered]
    assert missed, "the plan must detour to a disk the straight line misses"
    r = report.analyse(track(fly_polyline(plan, line)), plan)
    assert r["missed"] == missed
    for sid in missed:
        i = sc.ids.index(sid)
        (ux, uy), (vx, vy) = sc.end - sc.start, sc.centers[i] - sc.start
        d = abs(ux * vy - uy * vx) / np.hypot(ux, uy)
        gap = d - sc.radii[i]  # the perpendicular foot lies inside the square's diagonal
        assert r["missed_by_m"][sid] == pytest.approx(gap, abs=1e-3)  # rounded to mm
    assert r["k_flown"] == len(entered)
    assert sorted(r["extra"]) == sorted(entered - set(plan.visited))


def test_collected_weight_is_reported_beside_k(plan):
    sc = plan.scenario
    heavy = replace(sc, sensors=tuple(replace(s, weight=1.0 + i) for i, s in enumerate(sc.sensors)))
    weighted = finish_plan(heavy, "hand", plan.waypoints_m, [None, *ORDER, None], 0.0)
    line = np.vstack([sc.start, sc.end])
    r = report.analyse(track(fly_polyline(weighted, line)), weighted)
    assert r["weight_planned"] == pytest.approx(sum(1.0 + sc.ids.index(s) for s in plan.visited))
    assert r["weight_flown"] == pytest.approx(sum(1.0 + sc.ids.index(s) for s in r["flown"]))
    assert r["weight_flown"] < r["weight_planned"]
    assert f"weight {r['weight_flown']:g} of {r['weight_planned']:g}" in report.summary(r)


def test_what_happens_after_arrival_does_not_count(plan):
    sc = plan.scenario
    unvisited = [i for i, sid in enumerate(sc.ids) if sid not in plan.visited]
    assert unvisited, "scenario needs a sensor the plan leaves out"
    back = np.vstack([plan.waypoints_m, sc.centers[unvisited[0]], sc.start])  # an RTL leg
    r = report.analyse(track(fly_polyline(plan, back)), plan)
    assert r["extra"] == [] and r["k_flown"] == plan.k
    slack = 2 * report.STATION_RADIUS_M / SPEED + DT
    assert r["flight_time_s"] == pytest.approx(plan.length_m / SPEED, abs=slack)


def test_a_round_trip_arrives_back_home_only_after_it_has_been_away():
    """Start and end at one launch point (a fleet's copters fly home), the vehicle standing a
    metre behind it: the sample that leaves the start (0.6 m apart) is within STATION_RADIUS_M
    of the end on the far side, and was taken for the arrival (real PX4 SIH stood 0.2 m off:
    0 of 16 disks, 0.1 s flown)."""
    sc = random_scenario(8, 1500.0, seed=3, v_max_m_s=15.0, flight_time_s=400.0, radius_m=120.0)
    sc = replace(sc, uav=replace(sc.uav, end_m=sc.uav.start_m))
    pts = np.vstack([sc.start, sc.centers[ORDER], sc.end])
    home = finish_plan(sc, "hand", pts, [None, *ORDER, None], 0.0)
    first_leg = pts[1] - pts[0]
    behind = pts[0] - first_leg / np.linalg.norm(first_leg)
    dt = 0.05
    r = report.analyse(track(fly_polyline(home, np.vstack([behind, pts[1:]]), dt=dt)), home)
    assert r["k_flown"] == home.k and r["missed"] == []
    slack = (2 * report.STATION_RADIUS_M + 1.0) / SPEED + dt
    assert r["flight_time_s"] == pytest.approx(home.length_m / SPEED, abs=slack)


def test_a_log_cut_short_reports_what_was_flown(plan):
    samples = fly_polyline(plan, plan.waypoints_m)
    r = report.analyse(track(samples[: len(samples) // 3]), plan)
    assert not r["reached_end"] and not r["within_budget"]
    assert r["k_flown"] < plan.k
    assert set(r["flown"]) <= set(plan.visited)


def test_speeding_is_flagged(plan):
    fast = plan.scenario.uav.v_max_m_s + 2 * report.SPEED_TOL_M_S
    r = report.analyse(track(fly_polyline(plan, plan.waypoints_m, speed=fast)), plan)
    assert r["max_ground_speed_m_s"] == pytest.approx(fast)
    assert not r["speed_within_v_max"]


def test_jsonl_round_trip_and_a_torn_last_line(plan, tmp_path):
    samples = fly_polyline(plan, plan.waypoints_m)
    path = tmp_path / "flight.jsonl"
    text = "".join(s.to_json() + "\n" for s in samples)
    path.write_text(text + samples[0].to_json()[:17], encoding="utf-8")  # killed mid-write
    t = flightlog.read_flight(path)
    assert len(t) == len(samples)
    assert t.t_s[0] == samples[0].t_s and t.lat_deg[-1] == samples[-1].lat_deg
    assert report.analyse(t, plan)["k_flown"] == plan.k


@pytest.mark.parametrize(
    ("bad", "says"),
    [
        ('{"t_s": 1.0, "lat_deg": 47.4}', "missing lon_deg, rel_alt_m, ground_speed_m_s"),
        ('{"t_s": 1.0, "lat_deg": "north"}', "missing lon_deg, rel_alt_m, ground_speed_m_s"),
        (
            '{"t_s":1,"lat_deg":"north","lon_deg":8,"rel_alt_m":5,"ground_speed_m_s":2}',
            'lat_deg must be a finite number, got "north"',
        ),
        (
            '{"t_s":1,"lat_deg":47,"lon_deg":8,"rel_alt_m":5,"ground_speed_m_s":2,"item":1.5}',
            "item must be an integer or null, got 1.5",
        ),
        (
            '{"t_s":1,"lat_deg":47,"lon_deg":8,"rel_alt_m":5,"ground_speed_m_s":2,"alt":3}',
            "unknown field 'alt'",
        ),
        ("[1, 2, 3]", "expected a JSON object with t_s, lat_deg"),
        ("t_s=1.0", "not JSON"),
    ],
)
def test_a_bad_line_inside_the_log_is_one_line_naming_file_line_and_fault(
    plan, tmp_path, capfd, bad, says
):
    lines = [s.to_json() for s in fly_polyline(plan, plan.waypoints_m)[:5]]
    lines[2] = bad
    path = tmp_path / "flight.jsonl"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(InputError) as info:
        flightlog.read_flight(path)
    assert str(info.value).startswith(f"{path} line 3: not a flight sample: {says}")
    plan.save(tmp_path / "plan.json")
    argv = ["report", str(path), "--plan", str(tmp_path / "plan.json"), "-o", str(tmp_path / "r")]
    assert cli.main(argv) == 2
    err = capfd.readouterr().err
    assert err.count("\n") == 1 and f"line 3: not a flight sample: {says}" in err
    assert not (tmp_path / "r").exists()


def test_missing_or_empty_logs_are_input_errors(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        flightlog.read_flight(tmp_path / "nope.jsonl")
    (tmp_path / "empty.jsonl").write_text("", encoding="utf-8")
    with pytest.raises(InputError, match="no position samples"):
        flightlog.read_flight(tmp_path / "empty.jsonl")


def test_a_vehicle_that_never_departed_has_no_flight_time(plan, tmp_path, capsys):
    """A real log of the built-in vehicle left on the ground (logged, never armed): the report
    says it never departed, with the log's length, and claims no flight time."""
    from mavplan.sim import SimVehicle, free_udp_port
    from mavplan.vehicle.link import Link
    from mavplan.vehicle.telemetry import record

    sc = plan.scenario
    lat, lon = sc.frame().to_geodetic(*sc.start)
    port = free_udp_port()
    home = (float(lat), float(lon), sc.origin.alt_m)
    sim = SimVehicle(url=f"udpout://127.0.0.1:{port}", home=home, speedup=20.0).start()

    async def log_a_while() -> None:
        async with Link(f"udpin://127.0.0.1:{port}") as link:
            stop = asyncio.Event()
            asyncio.get_running_loop().call_later(1.5, stop.set)
            await record(link, plan, tmp_path / "ground.jsonl", stop=stop)

    try:
        asyncio.run(log_a_while())
    finally:
        sim.stop()
    t = flightlog.read_flight(tmp_path / "ground.jsonl").t_s
    assert len(t) >= 20
    plan.save(tmp_path / "plan.json")
    argv = ["report", str(tmp_path / "ground.jsonl"), "--plan", str(tmp_path / "plan.json")]
    assert cli.main([*argv, "-o", str(tmp_path / "r")]) == 0
    length = t[-1] - t[0]
    out = capsys.readouterr().out
    assert (
        f"time       never departed: the vehicle stayed within 3 m of where the {length:.1f} s "
        f"log starts (T = {sc.uav.flight_time_s:g} s)\n"
    ) in out
    assert "mean - m/s" in out
    doc = json.loads((tmp_path / "r" / "report.json").read_text())
    assert doc["flight_time_s"] is None and doc["mean_ground_speed_m_s"] is None
    assert not doc["departed"] and not doc["reached_end"] and not doc["within_budget"]
    assert doc["log_duration_s"] == pytest.approx(length, abs=1e-3)
    assert doc["k_flown"] == 0 and doc["missed"] == list(plan.visited)
    assert "never departed" in (tmp_path / "r" / "report.html").read_text()


def test_live_coverage_matches_the_offline_report(plan):
    samples = fly_polyline(plan, plan.waypoints_m)
    cov = report.Coverage(plan)
    frame = plan.scenario.frame()
    live = []
    for s in samples:
        x, y = frame.to_enu(s.lat_deg, s.lon_deg)
        live += cov.update(s.t_s, float(x), float(y))
    r = report.analyse(track(samples), plan)
    assert [sid for sid, _ in live] == r["flown"]
    assert {sid: round(t, 3) for sid, t in live} == r["entries"]


@pytest.mark.parametrize(
    ("name", "content", "says"),
    [
        ("flight.BIN", b"not a log\n" * 100, "not an ArduPilot dataflash log with positions"),
        ("flight.bin", np.random.default_rng(1).bytes(20_000), "not an ArduPilot dataflash log"),
        ("flight.BIN", b"", "not a readable ArduPilot dataflash log"),
        ("flight.ulg", b'{"t_s": 1.0}\n', "not a readable PX4 ULog"),
        ("flight.ulg", b"", "not a readable PX4 ULog"),
        ("flight.log", np.random.default_rng(2).bytes(2_000), "not a JSONL flight log"),
    ],
)
def test_a_file_that_is_not_the_log_its_suffix_says_is_a_clear_error(
    plan, tmp_path, capfd, name, content, says
):
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(InputError, match=f"^{re.escape(str(path))}: {says}"):
        flightlog.read_flight(path)
    plan.save(tmp_path / "plan.json")
    argv = ["report", str(path), "--plan", str(tmp_path / "plan.json"), "-o", str(tmp_path / "r")]
    assert cli.main(argv) == 2
    out, err = capfd.readouterr()
    assert f"mavplan: error: {path}: {says}" in err
    assert "Traceback" not in err and "bad header" not in out + err


def curved_plan():
    """A hand-made plan with a turn radius (50 m): the module plan's sensors, each pose heading
    along the leg after it; and the polyline through its points."""
    from mavplan.planning.result import finish_dubins_plan

    sc = random_scenario(8, 1500.0, seed=3, v_max_m_s=15.0, flight_time_s=400.0, radius_m=120.0)
    sc = sc.with_overrides(turn_radius_m=50.0)
    pts = np.vstack([sc.start, sc.centers[ORDER], sc.end])
    heads = np.arctan2(*np.diff(pts, axis=0).T[::-1])
    poses = np.column_stack([pts, [*heads, heads[-1]]])
    return finish_dubins_plan(sc, "hand", poses, [None, *ORDER, None], 0.0), pts


def test_a_plane_arrives_where_it_passes_the_end_point_not_only_on_it():
    """A plan with a turn radius is flown past qF: the closest pass within PASS_RADIUS_M ends
    the flight (a disk entered on the loiter after it does not count); a multirotor's plan
    still needs a sample within STATION_RADIUS_M."""
    plan, pts = curved_plan()
    sc, poses = plan.scenario, plan.poses
    flown = geometry.sample_curve(plan.curve, np.radians(2.0))
    h = poses[-1, 2]
    side = 20.0 * np.array([-np.sin(h), np.cos(h)])  # passing 20 m to the left of qF
    beyond = sc.end + 400.0 * np.array([np.cos(h), np.sin(h)])
    unplanned = next(i for i in range(sc.n) if sc.ids[i] not in plan.visited)
    path = np.vstack(
        [
            flown[:-1] + side * np.linspace(0, 1, len(flown) - 1)[:, None],
            sc.end + side,
            beyond,
            sc.centers[unplanned],
        ]
    )
    r = report.analyse(track(fly_polyline(plan, path)), plan)
    assert r["reached_end"] and sc.ids[unplanned] not in r["flown"]
    ends = geometry.path_length(path[:-2])
    assert r["flight_time_s"] == pytest.approx(ends / SPEED, abs=2 * DT)
    flat = finish_plan(sc.with_overrides(turn_radius_m=0.0), "hand", pts, [None, *ORDER, None], 0.0)
    assert not report.analyse(track(fly_polyline(flat, path)), flat)["reached_end"]


def test_a_planes_take_off_behind_q0_is_reported_apart_from_its_legs():
    """A fixed wing climbs out from behind q0 through it (mission.build): the take-off, faster
    here, runs to its pass of q0; flight time, speeds and length are the legs' from there."""
    plan, _ = curved_plan()
    sc, heads = plan.scenario, plan.poses[:, 2]
    ahead = np.array([np.cos(heads[0]), np.sin(heads[0])])
    climb = fly_polyline(plan, [sc.start - 600.0 * ahead, sc.start - ahead], speed=1.2 * SPEED)
    shift = climb[-1].t_s - BOOT_S + DT
    legs = [
        replace(s, t_s=s.t_s + shift) for s in fly_polyline(plan, plan.waypoints_m, ground_s=0.0)
    ]
    r = report.analyse(track(climb + legs), plan)
    assert r["k_flown"] == plan.k and r["reached_end"]
    lead = 600.0 - departure_s(1.2 * SPEED)
    assert r["takeoff_s"] == pytest.approx(lead / (1.2 * SPEED), abs=2 * DT)
    assert r["flight_time_s"] == pytest.approx(plan.length_m / SPEED, abs=2 * DT)
    assert r["max_ground_speed_m_s"] == SPEED and r["speed_within_v_max"]
    assert r["takeoff_max_ground_speed_m_s"] == pytest.approx(1.2 * SPEED)
    assert r["within_budget"]
    assert "q0 to qF (take-off" in report.summary(r)
    flat = report.analyse(track(fly_polyline(plan, plan.waypoints_m)), replace(plan, poses=None))
    assert flat["takeoff_s"] is None
    from_q0 = report.analyse(track(fly_polyline(plan, plan.waypoints_m)), plan)
    assert from_q0["takeoff_s"] is None  # took off at q0: nothing to set apart
