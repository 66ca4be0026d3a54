"""Flying a fleet plan (issue 19): ``vehicle.fly_fleet`` and ``mavplan fly --plan fleet/plan.json``
against several built-in vehicles at once, each on its own free port at a high speedup, and
sorties one after another on one vehicle with Enter between them.

Every route is judged in its own log and on its vehicle's true track (``SimVehicle.track``).
"""

from __future__ import annotations

import functools
import io
import re
import signal
import threading
from pathlib import Path

import pytest
from ground import assert_valid_log, mavplan_process, wait_for_lines
from test_flight import FLIGHT_TIMEOUT_S, entered_ids, true_track_enu

from mavplan import cli, flightlog, formats, mission, planning, report, vehicle
from mavplan import scenario as S
from mavplan.errors import UploadError
from mavplan.sim import SimVehicle, free_udp_port

STARTS_M = ([-30.0, -30.0], [0.0, -30.0], [30.0, -30.0])


def fleet_doc(vehicles: int = 3, sorties: int = 0) -> dict:
    """9 sensors (r = 60 m) in 600 m × 600 m; ``vehicles`` copters (12 m/s, T = 50 s) from
    launch points 30 m apart near the middle, each back to its own; or the first flying
    ``sorties``."""
    doc = S.random_scenario(
        9, 600.0, 1, v_max_m_s=12.0, flight_time_s=80.0, radius_m=60.0, altitude_m=15.0
    ).to_dict()
    uav = {**doc.pop("uav"), "flight_time_s": 50.0}
    if sorties:
        return {
            **doc,
            "uav": {**uav, "end_m": STARTS_M[0], "start_m": STARTS_M[0]},
            "sorties": sorties,
        }
    fleet = [
        {"id": vid, **uav, "start_m": p, "end_m": p}
        for vid, p in zip("abc", STARTS_M[:vehicles], strict=False)
    ]
    return {**doc, "fleet": fleet}


@functools.cache
def fleet_plan(vehicles: int = 3, sorties: int = 0) -> planning.FleetPlan:
    return planning.plan(S.from_dict(fleet_doc(vehicles, sorties)), margin_m=10.0)


def planned(tmp_path: Path, vehicles: int = 3, sorties: int = 0) -> Path:
    """The fleet's plan.json and mission files as 'mavplan plan' writes them (the planner's
    default margin, 10 m); its plan.json."""
    scenario = S.save(S.from_dict(fleet_doc(vehicles, sorties)), tmp_path / "fleet.yaml")
    assert cli.main(["plan", str(scenario), "-o", str(tmp_path / "out")]) == 0
    return tmp_path / "out" / "plan.json"


def start_fleet(vehicles, plan_json: Path, **kw) -> tuple[dict[str, SimVehicle], dict[str, str]]:
    """A built-in vehicle at each route's home (its mission.plan's), on a free port each: the
    vehicles and their URLs by id."""
    sims, urls = {}, {}
    for vid in planning.load_fleet_plan(plan_json).ids:
        port = free_udp_port()
        m = formats.read(plan_json.parent / vid / "mission.plan")
        sims[vid] = vehicles(m, f"udpout://127.0.0.1:{port}", **kw)
        urls[vid] = f"udpin://127.0.0.1:{port}"
    return sims, urls


def entry_lines(stderr: str) -> list[tuple[str, str, int, int]]:
    """(vehicle id, sensor id, fleet count, fleet K) of each entry line said."""
    pattern = r"^(\S+): entered SN (\S+) at t=.* \(fleet (\d+) of (\d+)\)$"
    return [(v, s, int(n), int(k)) for v, s, n, k in re.findall(pattern, stderr, re.M)]


def assert_route_flown(route, log: Path, sim: SimVehicle) -> None:
    """The route's log and its vehicle's true track entered every disk the route plans."""
    assert_valid_log(log)
    r = report.analyse(flightlog.read_flight(log), route)
    assert r["k_flown"] == r["k_planned"] == route.k and r["missed"] == []
    assert r["max_ground_speed_m_s"] <= route.scenario.uav.v_max_m_s + report.SPEED_TOL_M_S
    assert set(route.visited) <= entered_ids(route, true_track_enu(sim, route))


# =================================================================== at once


def test_a_fleet_of_px4_and_ardupilot_flies_at_once_each_route_in_its_own_log(
    vehicles, tmp_path, capsys
):
    fleet = fleet_plan()
    firmware = {"a": "px4", "b": "ardupilot", "c": "px4"}
    missions = {
        vid: mission.build(route, mission.VehicleProfile(firmware=firmware[vid]))
        for vid, route in zip(fleet.ids, fleet.routes, strict=True)
    }
    assert all(route.k > 0 for route in fleet.routes)
    ports = {vid: free_udp_port() for vid in fleet.ids}
    sims = {vid: vehicles(m, f"udpout://127.0.0.1:{ports[vid]}") for vid, m in missions.items()}

    urls = {vid: f"udpin://127.0.0.1:{port}" for vid, port in ports.items()}
    result = vehicle.fly_fleet(missions, fleet, urls, tmp_path / "flight")

    assert list(result.flights) == ["a", "b", "c"] and not result.stopped
    for vid, route in zip(fleet.ids, fleet.routes, strict=True):
        flight = result.flights[vid]
        assert (flight.end, flight.upload.firmware) == ("landed", firmware[vid])
        assert flight.log.path == tmp_path / "flight" / f"{vid}.jsonl"
        assert set(flight.log.entries) == set(route.visited)
        assert_route_flown(route, flight.log.path, sims[vid])
    assert set(result.entered) == set(fleet.visited)
    err = capsys.readouterr().err
    # every vehicle armed before any mission started: they take off together
    lines = err.splitlines()
    armed = [i for i, line in enumerate(lines) if re.match(r"[abc]: armed ", line)]
    started = [i for i, line in enumerate(lines) if re.match(r"[abc]: mission started", line)]
    assert len(armed) == len(started) == 3 and max(armed) < min(started)
    # each entry said after its vehicle's id, with the fleet's running total
    entries = entry_lines(err)
    for vid in fleet.ids:
        assert {s for v, s, _, _ in entries if v == vid} == set(result.flights[vid].log.entries)
    counts = [n for _, _, n, _ in entries]
    assert counts == sorted(counts) and counts[-1] == len(result.entered)
    assert {k for *_, k in entries} == {fleet.k}


def test_cli_flies_a_fleet_from_a_yaml_of_its_connections(vehicles, tmp_path, capsys):
    plan_json = planned(tmp_path, vehicles=2)
    sims, urls = start_fleet(vehicles, plan_json)
    connections = tmp_path / "fleet.yaml"
    connections.write_text("".join(f"{vid}: {url}\n" for vid, url in urls.items()))

    code = cli.main(["fly", "--plan", str(plan_json), "--connect", str(connections)])

    out = capsys.readouterr().out
    assert code == 0, out
    fleet = planning.load_fleet_plan(plan_json)
    for vid, route in zip(fleet.ids, fleet.routes, strict=True):
        log = plan_json.parent / f"{vid}.jsonl"  # -o defaults to the plan's folder
        assert f"flight     {vid} landed; {route.k} SNs entered" in out
        assert_route_flown(route, log, sims[vid])
    assert f"fleet      {fleet.k} SNs entered of the {fleet.k} planned, by 2 of 2 vehicles" in out


def test_one_vehicle_lost_in_flight_is_reported_and_the_others_fly_on(vehicles, tmp_path, capsys):
    plan_json = planned(tmp_path, vehicles=2)
    sims, urls = start_fleet(vehicles, plan_json)
    fleet = planning.load_fleet_plan(plan_json)
    argv = ["fly", "--plan", str(plan_json), "-o", str(tmp_path / "logs")]
    argv += [a for vid, url in urls.items() for a in ("--connect", f"{vid}={url}")]
    argv += ["--report", str(tmp_path / "report")]

    def cut_a() -> None:  # a falls silent once it flies its mission
        if sims["a"].wait_for(lambda s: s.mission_current >= 2, FLIGHT_TIMEOUT_S):
            sims["a"].stop()

    cutter = threading.Thread(target=cut_a, daemon=True)
    cutter.start()
    code = cli.main(argv)
    cutter.join()

    captured = capsys.readouterr()
    assert code == 1, captured
    assert re.search(
        r"^a: failed in flight: no position from the vehicle on \S+ for 10 s", captured.err, re.M
    )
    assert re.search(r"^failed     a: no position from the vehicle", captured.out, re.M)
    b = fleet.routes[1]
    assert f"flight     b landed; {b.k} SNs entered" in captured.out
    assert_route_flown(b, tmp_path / "logs" / "b.jsonl", sims["b"])
    assert_valid_log(tmp_path / "logs" / "a.jsonl")  # kept, every line whole
    assert (tmp_path / "report" / "b" / "report.json").exists()
    assert not (tmp_path / "report" / "a").exists()


def test_ctrl_c_stops_the_fleet_and_keeps_every_log(vehicles, tmp_path):
    plan_json = planned(tmp_path, vehicles=2)
    _, urls = start_fleet(vehicles, plan_json, speedup=10.0)
    logs = tmp_path / "logs"
    proc = mavplan_process(
        "fly", "--plan", str(plan_json), "-o", str(logs),
        *(a for vid, url in urls.items() for a in ("--connect", f"{vid}={url}")),
    )  # fmt: skip
    try:
        for vid in urls:
            wait_for_lines(logs / f"{vid}.jsonl", 20, FLIGHT_TIMEOUT_S, proc)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=30.0)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, stderr
    for vid in urls:
        samples = assert_valid_log(logs / f"{vid}.jsonl")
        line = f"stopped    {vid} by Ctrl-C; its log keeps {len(samples)} samples: "
        assert line + str(logs / f"{vid}.jsonl") in stdout
    assert "Traceback" not in stderr


# =================================================================== refused before take-off


def test_a_vehicle_without_a_peer_stops_the_fleet_before_any_take_off(vehicles, tmp_path, capsys):
    plan_json = planned(tmp_path, vehicles=2)
    sims, urls = start_fleet(vehicles, plan_json)
    nobody = f"udpin://127.0.0.1:{free_udp_port()}"
    argv = ["fly", "--plan", str(plan_json), "-o", str(tmp_path / "logs"), "--timeout", "1"]
    argv += ["--connect", f"a={urls['a']}", "--connect", f"b={nobody}"]

    assert cli.main(argv) == 1

    err = capsys.readouterr().err
    assert f"mavplan: error: b: no autopilot heartbeat on {nobody} within 1 s" in err
    assert err.rstrip().endswith(": no vehicle of the fleet took off")
    status = sims["a"].status()
    assert not status.armed and status.mission_count == 0 and sims["a"].track()[:, 3].max() < 1
    assert not (tmp_path / "logs").exists()


def test_a_refused_upload_stops_the_fleet_before_any_take_off(vehicles, tmp_path):
    fleet = fleet_plan(vehicles=2)
    missions = {
        vid: mission.build(route, mission.VehicleProfile(firmware="px4"))
        for vid, route in zip(fleet.ids, fleet.routes, strict=True)
    }
    ports = {vid: free_udp_port() for vid in fleet.ids}
    sims = {vid: vehicles(m, f"udpout://127.0.0.1:{ports[vid]}") for vid, m in missions.items()}
    missions["b"] = mission.build(fleet.routes[1], mission.VehicleProfile(firmware="ardupilot"))
    urls = {vid: f"udpin://127.0.0.1:{port}" for vid, port in ports.items()}

    with pytest.raises(UploadError, match=r"^b: .*built for ardupilot but the vehicle is PX4"):
        vehicle.fly_fleet(missions, fleet, urls, tmp_path / "logs")

    for sim in sims.values():
        assert not sim.status().armed and sim.track()[:, 3].max() < 1
    assert sims["a"].status().mission_count == len(missions["a"].items)  # a was ready: it waited
    assert sims["b"].status().mission_count == 0
    assert not (tmp_path / "logs").exists()


@pytest.fixture(scope="module")
def plans(tmp_path_factory) -> dict[str, Path]:
    """plan.json of a 3-vehicle fleet, of 2 sorties and of one vehicle, as 'mavplan plan'
    writes them."""
    tmp = tmp_path_factory.mktemp("plans")
    single = tmp / "single"
    S.save(S.random_scenario(5, 600.0, 1, flight_time_s=60.0), tmp / "one.yaml")
    assert cli.main(["plan", str(tmp / "one.yaml"), "-o", str(single)]) == 0
    return {
        "fleet": planned(tmp / "fleet"),
        "sorties": planned(tmp / "sorties", sorties=2),
        "single": single / "plan.json",
    }


@pytest.mark.parametrize(
    ("which", "connect", "message"),
    [
        ("fleet", [], "the fleet's 3 vehicles fly at once, each on its own connection: give "
         "--connect ID=URL for each of a, b, c"),
        ("fleet", ["udpin://127.0.0.1:9"], "give --connect ID=URL for each of a, b, c"),
        ("fleet", ["a=udpin://127.0.0.1:9", "b=udpin://127.0.0.1:10"], "no connection for c"),
        ("fleet", ["a=udpin://127.0.0.1:9", "b=udpin://127.0.0.1:10", "c=udpin://127.0.0.1:11",
                   "d=udpin://127.0.0.1:12"], "--connect d=udpin://127.0.0.1:12: no vehicle 'd'"),
        ("fleet", ["a=udpin://127.0.0.1:9", "a=udpin://127.0.0.1:10"], "'a' is given twice"),
        ("fleet", ["a="], "--connect 'a=': expected ID=URL"),
        ("fleet", ["=udpin://127.0.0.1:9"], "expected ID=URL"),
        ("fleet", ["a=udpin://127.0.0.1:9", "b=udpin:/x", "c=udpin://127.0.0.1:11"],
         "vehicle b: --connect 'udpin:/x' is not a MAVLink URL"),
        ("fleet", ["a=udpin://127.0.0.1:9", "b=udpin://127.0.0.1:9", "c=udpin://127.0.0.1:11"],
         "a and b are both on udpin://127.0.0.1:9"),
        ("fleet", ["a=udpin://127.0.0.1:9", "udpin://127.0.0.1:10"], "not both"),
        ("fleet", ["missing.yaml"], "--connect missing.yaml: the file does not exist"),
        ("sorties", ["sortie-1=udpin://127.0.0.1:9", "sortie-2=udpin://127.0.0.1:10"],
         "the 2 sorties fly one after another on one connection: give --connect URL"),
        ("single", ["a=udpin://127.0.0.1:9"], "a single vehicle's plan flies on one connection"),
        ("single", ["udpin://127.0.0.1:9", "udpin://127.0.0.1:10"], "give one URL"),
    ],
)  # fmt: skip
def test_bad_connections_are_refused_before_connecting(plans, which, connect, message, capsys):
    argv = ["fly", "--plan", str(plans[which]), "--timeout", "30"]
    if which == "single":
        argv.insert(1, str(plans["single"].with_name("mission.plan")))
    code = cli.main([*argv, *(a for c in connect for a in ("--connect", c))])
    err = capsys.readouterr().err
    assert code == 2 and message in err, err
    assert err.count("\n") == 1


def test_a_yaml_of_connections_must_map_ids_to_urls(plans, tmp_path, capsys):
    bad = tmp_path / "fleet.yaml"
    bad.write_text("- udpin://127.0.0.1:9\n")
    assert cli.main(["fly", "--plan", str(plans["fleet"]), "--connect", str(bad)]) == 2
    assert "expected a mapping of vehicle ids to MAVLink URLs" in capsys.readouterr().err


def test_a_fleet_plan_takes_no_mission_file_and_a_folder_for_its_logs(plans, capsys):
    fleet = str(plans["fleet"])
    mission_plan = str(plans["fleet"].parent / "a" / "mission.plan")
    assert cli.main(["fly", mission_plan, "--plan", fleet, "--connect", "a=udpin://1.2.3.4:9"]) == 2
    assert "a fleet plan flies each vehicle's own mission" in capsys.readouterr().err
    assert cli.main(["fly", "--plan", fleet, "-o", "f.jsonl"]) == 2
    assert "-o f.jsonl: a fleet writes one log per vehicle, DIR/<id>.jsonl" in (
        capsys.readouterr().err
    )
    assert cli.main(["fly", "--plan", str(plans["single"])]) == 2
    assert "give the mission file to fly" in capsys.readouterr().err


# =================================================================== sorties


@pytest.mark.parametrize(("typed", "flown"), [("\n", 2), ("", 1)])
def test_sorties_fly_one_after_another_with_enter_between(
    vehicles, tmp_path, capsys, monkeypatch, typed, flown
):
    plan_json = planned(tmp_path, sorties=2)
    fleet = planning.load_fleet_plan(plan_json)
    assert all(route.k > 0 for route in fleet.routes)
    port = free_udp_port()
    sim = vehicles(formats.read(plan_json.parent / "sortie-1" / "mission.plan"),
                   f"udpout://127.0.0.1:{port}")  # fmt: skip
    monkeypatch.setattr("sys.stdin", io.StringIO(typed))  # Enter, or the end of the input

    code = cli.main(["fly", "--plan", str(plan_json), "--connect", f"udpin://127.0.0.1:{port}"])

    out = capsys.readouterr().out
    assert code == 0, out
    assert out.count("sortie     sortie-1 landed; change the battery, then press Enter to fly "
                     "sortie-2 (Ctrl-D stops)") == 1  # fmt: skip
    for vid, route in list(zip(fleet.ids, fleet.routes, strict=True))[:flown]:
        assert f"flight     {vid} landed; {route.k} SNs entered" in out
        r = report.analyse(flightlog.read_flight(plan_json.parent / f"{vid}.jsonl"), route)
        assert r["k_flown"] == r["k_planned"] == route.k
    if flown == 1:
        assert "stopped    before sortie-2: not flown" in out
        assert not (plan_json.parent / "sortie-2.jsonl").exists()
    assert f"by {flown} of 2 sorties" in out
    assert sim.status().mission_count == len(
        formats.read(plan_json.parent / f"sortie-{flown}" / "mission.plan").items
    )
