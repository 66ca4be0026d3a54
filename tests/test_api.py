"""The Python face, ``import mavplan``: cheap to import, every name resolves, an option a
method does not take is refused, the referee judges outside paths, README's example runs."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from importlib import import_module
from pathlib import Path

import numpy as np
import pytest

import mavplan
from mavplan import formats, planning
from mavplan.cli import main
from mavplan.errors import InputError
from mavplan.scenario import random_scenario, save

ROOT = Path(__file__).resolve().parents[1]


def test_import_mavplan_loads_no_numerical_library():
    heavy = ["numpy", "scipy", "yaml", "pyproj", "matplotlib", "mavplan.api", "mavplan.scenario"]
    code = f"import sys, mavplan; print([m for m in {heavy!r} if m in sys.modules])"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"


def test_every_public_name_is_its_modules_own_object():
    assert mavplan.__all__ == ["__version__", *mavplan._FACE]
    for name, (module, attr) in mavplan._FACE.items():
        assert getattr(mavplan, name) is getattr(import_module(module), attr), name
        assert name in dir(mavplan)
    with pytest.raises(AttributeError, match="no attribute 'plans'"):
        mavplan.plans  # noqa: B018


def _python_blocks(section: str) -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    body = re.search(rf"^## {section}\n(.*?)^## ", text, re.S | re.M).group(1)
    return re.findall(r"^```python\n(.*?)^```", body, re.S | re.M)


def _write_flight(plan, path: Path, speed_m_s: float, dt_s: float = 1.0) -> None:
    """A JSONL flight log (the format `mavplan fly` writes) of a vehicle flying the plan's
    polyline at ``speed_m_s``, sampled every ``dt_s``."""
    p = plan.waypoints_m
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    s = np.union1d(np.arange(0.0, cum[-1], speed_m_s * dt_s), cum)
    lat, lon = plan.scenario.frame().to_geodetic(
        np.interp(s, cum, p[:, 0]), np.interp(s, cum, p[:, 1])
    )
    lines = [
        json.dumps(
            {
                "t_s": 10.0 + float(d) / speed_m_s,
                "lat_deg": float(a),
                "lon_deg": float(b),
                "rel_alt_m": 100.0,
                "ground_speed_m_s": speed_m_s,
                "item": None,
            }
        )
        for d, a, b in zip(s, lat, lon, strict=True)
    ]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def test_the_readme_python_example_runs_as_written(tmp_path, monkeypatch, capsys):
    blocks = _python_blocks("Python")
    assert len(blocks) == 2
    shutil.copytree(ROOT / "missions", tmp_path / "missions")
    monkeypatch.chdir(tmp_path)
    names: dict = {}
    exec(blocks[0], names)
    printed = capsys.readouterr().out
    plan = names["plan"]
    assert f"K = {plan.k} of 40, " in printed and plan.k > 0
    files = sorted((tmp_path / "out-python").iterdir())
    assert [f.name for f in files] == sorted(f"mission{e}" for e in formats.EXTENSIONS.values())
    assert all(f"wrote {Path('out-python') / f.name}" in printed for f in files)
    assert formats.read(tmp_path / "out-python" / "mission.waypoints").profile.firmware == (
        "ardupilot"
    )
    # the second block reads a flight: one that flew the plan exactly, at V_max
    _write_flight(plan, tmp_path / "flight.jsonl", plan.scenario.uav.v_max_m_s)
    exec(blocks[1], names)
    assert capsys.readouterr().out == f"flown K = {plan.k} of {plan.k}, missed []\n"


@pytest.fixture(scope="module")
def scenario():
    return random_scenario(12, 4000, 5, flight_time_s=250.0)


def test_plan_is_the_planners_plan(scenario):
    ours = mavplan.plan(scenario, "search", seed=2, iterations=5, margin_m=10)
    theirs = planning.plan(scenario, "search", margin_m=10, seed=2, iterations=5)
    assert ours.visited == theirs.visited and ours.stats["iterations"] == 5
    assert np.array_equal(ours.waypoints_m, theirs.waypoints_m)
    # min-time is a search: the method follows the objective
    assert mavplan.plan(scenario, objective="min-time", iterations=3).method == "search"


@pytest.mark.parametrize(
    ("method", "options", "message"),
    [
        ("greedy", {"seed": 3}, "seed=3 needs method='search', not 'greedy'"),
        ("strip", {"time_limit_s": 2.0}, "time_limit_s=2.0 needs method='search', not 'strip'"),
        ("zigzag", {"iterations": 5}, "iterations=5 needs method='search', not 'zigzag'"),
        (
            "greedy",
            {"objective": "min-time"},
            "objective='min-time' needs method='search', not 'greedy'",
        ),
        ("search", {"solver": "cvxpy"}, "solver='cvxpy' needs method='greedy', not 'search'"),
    ],
)
def test_an_option_the_method_does_not_take_is_refused(scenario, method, options, message):
    with pytest.raises(InputError) as exc:
        mavplan.plan(scenario, method, **options)
    assert str(exc.value) == message


def test_options_every_method_does_anyway_are_accepted(scenario):
    p = mavplan.plan(scenario, "strip", objective="max-weight", solver="fast")
    assert p.method == "strip"


def test_referee_judges_a_polyline_planned_elsewhere(scenario):
    c = scenario.centers
    first = int(np.argmin(np.linalg.norm(c - scenario.start, axis=1)))
    path = [scenario.start, c[first], scenario.end]
    p = mavplan.referee(scenario, path, "by hand")
    assert p.method == "by hand" and scenario.ids[first] in p.visited
    assert p.length_m == pytest.approx(
        np.linalg.norm(c[first] - scenario.start) + np.linalg.norm(scenario.end - c[first])
    )
    # the referee's verdict is the planner's: a planned path comes back with the same visits
    greedy = mavplan.plan(scenario)
    assert mavplan.referee(scenario, greedy.waypoints_m).visited == greedy.visited


@pytest.mark.parametrize(
    ("path", "message"),
    [
        ([[0.0, 0.0]], "path must be a polyline (M, 2) of finite numbers, M >= 2"),
        ([[-2000, -2000], [np.nan, 0], [2000, 2000]], "of finite numbers"),
        ([[-2000, -2000, 0], [2000, 2000, 0]], "got an array of shape (2, 3)"),
        ([[0, 0], [2000, 2000]], "the referee rejects this path: path runs [0.0, 0.0]"),
        (
            [[-2000, -2000], [-2000, 2000], [2000, -2000], [-2000, 2000], [2000, 2000]],
            "the referee rejects this path: path length 19313.708499 m exceeds the budget",
        ),
    ],
)
def test_referee_refuses_a_path_that_is_not_a_flight_of_the_scenario(scenario, path, message):
    with pytest.raises(InputError) as exc:
        mavplan.referee(scenario, path)
    assert message in str(exc.value)


def test_referee_judges_poses_with_a_turn_radius(scenario):
    curved = scenario.with_overrides(turn_radius_m=300.0)
    planned = mavplan.plan(curved)
    judged = mavplan.referee(curved, planned.poses)
    assert judged.visited == planned.visited
    assert judged.length_m == pytest.approx(planned.length_m)
    with pytest.raises(InputError, match=r"poses \(M, 3\): x_m, y_m, heading_rad"):
        mavplan.referee(curved, planned.waypoints_m)


def test_write_mission_files_writes_the_missions_cli_writes(scenario, tmp_path):
    plan = mavplan.plan(scenario, margin_m=10)
    mission = mavplan.build_mission(plan, mavplan.VehicleProfile(vehicle="multirotor"))
    written = mavplan.write_mission_files(mission, tmp_path / "py", plan)
    assert [p.suffix for p in written] == list(formats.EXTENSIONS.values())
    path = tmp_path / "sc.yaml"
    save(scenario, path)
    assert main(["plan", str(path), "-o", str(tmp_path / "cli")]) == 0
    for p in written:
        assert p.read_bytes() == (tmp_path / "cli" / p.name).read_bytes(), p.name
