"""What ``benchmarks/wind.py``'s real-SITL sections (copter, jet, plane) share: ``mavplan plan``
and ``mavplan fly`` run as a user runs them, the SITL blowing its own steady wind, the folders
flights are kept in, and the airspeed measured from a track."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mavplan import formats
from mavplan.planning.result import Plan
from mavplan.wind import Wind

ROOT = Path(__file__).resolve().parents[1]
SITL_ENV = "MAVPLAN_SITL_DIR"
HOME_CMAC = (-35.363261, 149.165230, 584.0)


def _mavplan(*args: str) -> subprocess.CompletedProcess:
    """``mavplan ARGS`` in a fresh process, as a user types it (this tree's mavplan)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "mavplan.cli", *args], capture_output=True,
                          text=True, env=env)  # fmt: skip


@dataclass
class Planned:
    """``mavplan plan`` of a scenario in a wind (None: still air): its plan or its refusal."""

    out: Path
    wind: Wind | None
    plan: Plan | None
    refusal: str = ""


def plan_cli(sc_file: Path, out: Path, wind: Wind | None, *extra: str) -> Planned:
    """``mavplan plan SC_FILE -o OUT --firmware ardupilot [--wind-...] EXTRA`` (a plan already
    in OUT, a ``--keep`` folder, is taken as it is)."""
    from mavplan.planning import load_plan

    if (out / "plan.json").exists():
        return Planned(out, wind, load_plan(out / "plan.json"))

    flags = [] if wind is None else ["--wind-speed-m-s", f"{wind.speed_m_s:g}",
                                     "--wind-from-deg", f"{wind.from_deg:g}"]  # fmt: skip
    done = _mavplan("plan", str(sc_file), "-o", str(out), "--firmware", "ardupilot", *flags, *extra)
    if done.returncode != 0:
        return Planned(out, wind, None, done.stderr.strip().splitlines()[-1])
    return Planned(out, wind, load_plan(out / "plan.json"))


def _wind_parm(path: Path, wind: Wind) -> Path:
    """SITL's own steady wind, the same at every height (SIM_WIND_T 1: by default SITL weakens
    it below 60 m as sqrt(h / 60), where the plan assumes the wind it is given)."""
    path.write_text(
        f"SIM_WIND_SPD {wind.speed_m_s:g}\nSIM_WIND_DIR {wind.from_deg:g}\n"
        "SIM_WIND_TURB 0\nSIM_WIND_T 1\n"
    )
    return path


@dataclass
class Flown:
    """A ``mavplan fly`` of a planned mission by real SITL in ``sitl_wind``, and its report."""

    planned: Planned
    sitl_wind: Wind
    dir: Path
    """Its flight.jsonl, report/, flown.json, the SITL's wind file and its dataflash log."""
    report: dict
    wall_s: float
    stopped: bool
    """``mavplan fly`` was stopped by Ctrl-C after FLY_TIMEOUT_S (the vehicle never disarmed)."""


FLY_TIMEOUT_S = 900.0
"""Default wall seconds ``mavplan fly`` may take before it is stopped by Ctrl-C: a copter landed in
SITL's wind at ground level (SIM_WIND_T 1) can slide on and never disarm."""


def fly_cli(
    name: str, planned: Planned, sitl_wind: Wind, speedup: float, timeout_s: float
) -> Flown:
    """Start the real ``name`` SITL at the mission's home blowing ``sitl_wind``, then ``mavplan
    fly out/mission.plan --plan out/plan.json --connect ... --report DIR/report``, DIR a
    folder of the plan's named after the wind; a flight whose flown.json is there already (a
    ``--keep`` folder) is not flown again. After ``timeout_s`` wall seconds ``fly`` gets a
    Ctrl-C and the report comes from ``mavplan report`` of its log, as a user would make it."""
    import sitl  # tests/sitl.py: the launchers, an instance of our own, stopped by its group

    out = planned.out
    flown = out / f"flown-{sitl_wind.speed_m_s:g}-from-{sitl_wind.from_deg:g}"
    if not (flown / "flown.json").exists():
        flown.mkdir(exist_ok=True)
        m = formats.read(out / "mission.geojson")
        home = (m.home_lat_deg, m.home_lon_deg, m.home_alt_m)
        parm = _wind_parm(flown / "sitl-wind.parm", sitl_wind)
        heading = m.start_heading_deg or 0.0
        with sitl.autopilot(name, home, speedup=speedup, heading_deg=heading,
                            defaults=[parm]) as ap:  # fmt: skip
            t0 = time.monotonic()
            cmd = ["fly", str(out / "mission.plan"), "--plan", str(out / "plan.json"),
                   "--connect", ap.url, "-o", str(flown / "flight.jsonl")]  # fmt: skip
            fly = subprocess.Popen(
                [sys.executable, "-m", "mavplan.cli", *cmd, "--report", str(flown / "report")],
                env={**os.environ, "PYTHONPATH": str(ROOT)},
                # Ctrl-C reaches it even when this script runs in the background (SIGINT ignored)
                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
            )
            try:
                code, stopped = fly.wait(timeout_s), False
            except subprocess.TimeoutExpired:
                fly.send_signal(signal.SIGINT)
                code, stopped = fly.wait(60), True
            wall = time.monotonic() - t0
            for log in ap.logs():
                shutil.copy(log, flown)
        if stopped:
            done = _mavplan("report", str(flown / "flight.jsonl"), "--plan",
                            str(out / "plan.json"), "-o", str(flown / "report"))  # fmt: skip
            code = done.returncode
        if code != 0:
            raise RuntimeError(f"mavplan fly/report of {flown} failed ({code})")
        (flown / "flown.json").write_text(json.dumps({"wall_s": wall, "stopped": stopped}))
    doc = json.loads((flown / "report" / "report.json").read_text())
    run = json.loads((flown / "flown.json").read_text())
    return Flown(planned, sitl_wind, flown, doc, run["wall_s"], run["stopped"])


@contextlib.contextmanager
def workdir(keep: Path | None, name: str) -> Iterator[Path]:
    """``keep / name`` (kept: plans, missions, flight logs, SITL logs), else a temporary one."""
    if keep is not None:
        (keep / name).mkdir(parents=True, exist_ok=True)
        yield keep / name
        return
    with tempfile.TemporaryDirectory(prefix=f"wind-{name}-") as tmp:
        yield Path(tmp)


def airspeeds_m_s(t_s: np.ndarray, xy: np.ndarray, wind: Wind) -> np.ndarray:
    """Airspeed flown in SITL's steady ``wind``: |ground velocity − wind|, the ground velocity
    from the track's positions over about a second (t s, ENU m)."""
    dt = float(np.median(np.diff(t_s)))
    k = max(1, round(0.5 / dt))
    i = np.arange(len(t_s))
    a, b = np.clip(i - k, 0, len(t_s) - 1), np.clip(i + k, 0, len(t_s) - 1)
    span = np.where(t_s[b] > t_s[a], t_s[b] - t_s[a], np.inf)
    v = (xy[b] - xy[a]) / span[:, None]
    return np.linalg.norm(v - wind.velocity_m_s, axis=1)
