"""`mavplan plan` end to end on a scenario file: outputs, --json, and bad input (exit code 2)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mavplan.cli import main

MAVPLAN = [sys.executable, "-m", "mavplan.cli"]
KEYS = {
    "scenario",
    "method",
    "v_max_m_s",
    "flight_time_s",
    "length_m",
    "duration_s",
    "visited",
    "waypoints_m",
    "mse",
    "runtime_s",
}


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("sc") / "small.yaml"
    done = subprocess.run(
        [*MAVPLAN, "scenario", "random", "--sensors", "12", "--seed", "5", "-o", str(path)],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "12 sensors" in done.stdout
    return path


def test_plan_writes_plan_json_and_png(scenario_file, tmp_path):
    out = tmp_path / "out"
    t0 = time.perf_counter()
    done = subprocess.run(
        [*MAVPLAN, "plan", str(scenario_file), "--flight-time", "250", "-o", str(out)],
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - t0
    assert done.returncode == 0, done.stderr
    doc = json.loads((out / "plan.json").read_text())
    assert set(doc) >= KEYS
    assert doc["method"] == "greedy" and doc["flight_time_s"] == 250
    assert doc["length_m"] <= 250 * 50 * (1 + 1e-6)
    assert doc["duration_s"] == pytest.approx(doc["length_m"] / 50)
    assert doc["waypoints_m"][0] == [-2000, -2000] and doc["waypoints_m"][-1] == [2000, 2000]
    assert f"K = {len(doc['visited'])} of 12" in done.stdout
    assert (out / "plan.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the printed runtime is the plan's own; the start-up before it is printed apart
    runtime, startup = (
        float(re.search(rf"^{label}\s+([0-9.]+) s", done.stdout, re.M).group(1))
        for label in ("runtime", "start-up")
    )
    # printed to 1 ms, stored to 0.1 ms: the two roundings differ by up to 0.55 ms
    assert runtime == pytest.approx(doc["runtime_s"], abs=5.5e-4 + 1e-9)
    assert startup > 0 and runtime + startup < wall


@pytest.mark.parametrize("method", ["strip", "zigzag"])
def test_plan_json_flag_prints_the_document(scenario_file, tmp_path, capsys, method):
    out = tmp_path / method
    assert main(["plan", str(scenario_file), "--method", method, "--json", "-o", str(out)]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads((out / "plan.json").read_text())
    assert printed["method"] == method and set(printed) >= KEYS


def test_radius_override_changes_the_plan(scenario_file, tmp_path, capsys):
    main(
        [
            "plan",
            str(scenario_file),
            "--method",
            "strip",
            "--radius",
            "400",
            "--json",
            "-o",
            str(tmp_path / "a"),
        ]
    )
    wide = json.loads(capsys.readouterr().out)
    assert {s["radius_m"] for s in wide["scenario_spec"]["sensors"]} == {400}


def test_bad_input_exit_code_2_one_line_no_output(tmp_path):
    out = tmp_path / "out"
    done = subprocess.run(
        [*MAVPLAN, "plan", str(tmp_path / "missing.yaml"), "-o", str(out)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "missing.yaml" in done.stderr
    assert "Traceback" not in done.stderr and not out.exists()


BAD_ARGS = [
    (["--flight-time", "50"], "--flight-time 50 s is below T_min = |end − start| / v_max = "),
    (["--flight-time", "nan"], "--flight-time must be a number of seconds > 0, got nan"),
    (["--radius", "-5"], "--radius must be a radius in metres > 0 and at most 2e+07, got -5"),
    (["--radius", "3e7"], "--radius must be a radius in metres > 0 and at most 2e+07, got 3e+07"),
    (["--turn-radius-m", "-1"], "--turn-radius-m must be a radius in metres >= 0 and at most"),
    (["--margin-m", "inf"], "--margin-m must be a number of metres >= 0, got inf"),
    (["--method", "tsp"], "unknown method 'tsp'"),
    # options of the search alone: greedy and the sweeps plan once, with no randomness
    (["--seed", "3"], "--seed 3 needs --method search, not 'greedy'"),
    (["--method", "greedy", "--time-limit", "2"], "--time-limit 2 needs --method search, not"),
    (["--method", "strip", "--iterations", "9"], "--iterations 9 needs --method search, not 'st"),
    (["--method", "zigzag", "--seed", "0"], "--seed 0 needs --method search, not 'zigzag'"),
    (["--method", "search", "--solver", "cvxpy"], "--solver cvxpy needs --method greedy, not 's"),
]


@pytest.mark.parametrize(("extra", "message"), BAD_ARGS, ids=[a[1] for a in BAD_ARGS])
def test_bad_options_exit_2(scenario_file, tmp_path, capsys, extra, message):
    out = tmp_path / "out"
    assert main(["plan", str(scenario_file), *extra, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and err.startswith("mavplan: error:")
    assert not out.exists()


def test_bad_scenario_file_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "name: x\nuav: {start_m: [0, 0], end_m: [1, 1], v_max_m_s: 5,\n"
        "  flight_time: 10}\nsensors: []\n"
    )
    assert main(["plan", str(bad), "-o", str(tmp_path / "o")]) == 2
    assert "unknown key 'flight_time'" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.fixture(scope="module")
def closed_loop_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("loop") / "loop.yaml"
    path.write_text(
        "name: loop\nuav: {start_m: [0, 0], end_m: [0, 0], v_max_m_s: 10, flight_time_s: 300}\n"
        "defaults: {radius_m: 50}\nsensors:\n"
        + "".join(
            f"  - {{id: '{i}', x_m: {x}, y_m: {y}}}\n"
            for i, (x, y) in enumerate([(400, 0), (-400, 0), (0, 400), (0, -400), (300, 300)])
        )
    )
    return path


@pytest.mark.parametrize("method", ["strip", "zigzag"])
def test_sweeps_refuse_a_closed_loop_with_exit_2(closed_loop_file, tmp_path, capsys, method):
    out = tmp_path / "out"
    assert main(["plan", str(closed_loop_file), "--method", method, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "start = end = [0.0, 0.0] m is a closed loop" in err and err.count("\n") == 1
    assert "--method greedy or search" in err and not out.exists()


def test_greedy_plans_the_closed_loop_the_sweeps_refuse(closed_loop_file, tmp_path, capsys):
    assert main(["plan", str(closed_loop_file), "--json", "-o", str(tmp_path / "out")]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["waypoints_m"][0] == doc["waypoints_m"][-1] == [0, 0] and doc["k"] >= 2


def test_summary_warns_when_the_margin_swallows_small_disks(tmp_path, capsys):
    # benchmark units: disks of radius 0.5 and 15 shrink to 0.05 and 5 under the default 10 m
    path = tmp_path / "units.yaml"
    path.write_text(
        "name: units\nuav: {start_m: [0, 0], end_m: [10, 10], v_max_m_s: 1, flight_time_s: 40}\n"
        "defaults: {radius_m: 0.5}\nsensors:\n  - {id: a, x_m: 2, y_m: 3}\n"
        "  - {id: b, x_m: 5, y_m: 4}\n  - {id: c, x_m: 7, y_m: 8, radius_m: 15}\n"
        "  - {id: d, x_m: 3, y_m: 9, radius_m: 30}\n"
    )
    assert main(["plan", str(path), "--method", "strip", "-o", str(tmp_path / "a")]) == 0
    warnings = [line for line in capsys.readouterr().out.splitlines() if "warning" in line]
    assert warnings == [
        "warning    --margin-m 10 shrinks 3 of 4 disks by more than half: by 67–90 % (radius "
        "0.5–15 m planned as 0.05–5 m); --margin-m 0 plans the true disks"
    ]
    assert main(["plan", str(path), "--margin-m", "0.4", "-o", str(tmp_path / "b")]) == 0
    assert "shrinks 2 of 4 disks by more than half: by 80 % (radius 0.5 m planned as 0.1 m)" in (
        capsys.readouterr().out
    )
    for margin in ("0.25", "0"):  # 0.25 shrinks by half, not more
        assert main(["plan", str(path), "--margin-m", margin, "-o", str(tmp_path / "c")]) == 0
        assert "warning" not in capsys.readouterr().out


def test_plan_draws_its_figure_without_pyplot_or_the_libraries_it_does_not_use(
    scenario_file, tmp_path
):
    # pyplot's import alone cost more than a plan; the other libraries serve other commands
    unused = ["matplotlib.pyplot", "cvxpy", "mavsdk", "pymavlink", "pyulog", "numba"]
    code = (
        "import sys; from mavplan.cli import main; "
        f"rc = main(['plan', {str(scenario_file)!r}, '-o', {str(tmp_path / 'out')!r}]); "
        f"print(rc, [m for m in {unused!r} if m in sys.modules])"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.splitlines()[-1] == "0 []", done.stderr
    assert (tmp_path / "out" / "plan.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
