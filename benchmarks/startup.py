"""Start-up: ``mavplan plan`` as a whole process, the greedy on partial-coverage layouts, and a
short ``--method search`` from cold.

Each command runs in a fresh process (``python -m mavplan.cli``). *warm* is the median of
``--repeats`` runs after one untimed run; *first run* runs a fresh copy of the package (no
bytecode, no numba cache where a tree still compiles at run time) with an empty matplotlib
cache: the first run after an install, for a user who never ran matplotlib. CPU is the
child's user + system time, less sensitive than the wall time to other load on a shared
machine, which is given (load average) with each table. The partial-coverage rows plan 40
sensors of the paper's setup (``mavplan scenario random --seed S``) at several T, one process
per seed: *warm* is the median of three plans after the first; a process's first call is its
first plan (the smallest T).

    .venv/bin/python benchmarks/startup.py                   # the tables, into RESULTS.md
    .venv/bin/python benchmarks/startup.py --tree ../other   # another checkout; no RESULTS.md
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from benchmarks._results import load_average, table, write_section  # noqa: E402

SCENARIO = ROOT / "missions" / "paper-n40.yaml"
FLIGHT_TIMES_S = (150, 175, 200, 225, 250)
SEEDS = range(1, 21)


def _env(tree: Path | None, fresh: Path | None = None) -> dict[str, str]:
    """The environment of a run of ``tree`` (default: the installed mavplan); with ``fresh``,
    of a copy of its package made there, with an empty matplotlib cache."""
    env = dict(os.environ)
    if fresh is not None:
        source = (tree or ROOT) / "mavplan"
        shutil.copytree(source, fresh / "mavplan", ignore=shutil.ignore_patterns("__pycache__"))
        env["MPLCONFIGDIR"] = str(fresh / "matplotlib")
        tree = fresh
    if tree is not None:
        env["PYTHONPATH"] = str(tree)
    return env


def run(args: list[str], env: dict[str, str]) -> dict[str, float | str]:
    """One process: wall and CPU seconds, and its output."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    # not from ROOT: `python -m` and `-c` put the working directory first on sys.path
    out = subprocess.run(
        args, env=env, capture_output=True, text=True, check=True, cwd=tempfile.gettempdir()
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    return {"wall": wall, "cpu": cpu, "out": out.stdout}


def _seconds(text: str, label: str) -> str:
    m = re.search(rf"^{label}\s+([0-9.]+) s", text, re.M)
    return m.group(1) if m else "–"


def processes(tree: Path | None, repeats: int) -> list[list[object]]:
    """Rows: command, case, wall, CPU, the runtime and start-up it printed."""
    exe = [sys.executable, "-m", "mavplan.cli"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = str(Path(tmp) / "out")
        commands = {
            "mavplan --help": [*exe, "--help"],
            "mavplan plan missions/paper-n40.yaml": [*exe, "plan", str(SCENARIO), "-o", out],
            "mavplan plan ... --method search --time-limit 2": [
                *exe,
                "plan",
                str(SCENARIO),
                "-o",
                out,
                "--method",
                "search",
                "--time-limit",
                "2",
            ],
        }
        for name, args in commands.items():
            with tempfile.TemporaryDirectory() as fresh:
                first = run(args, _env(tree, Path(fresh)))
            run(args, _env(tree))
            warm = [run(args, _env(tree)) for _ in range(repeats)]
            for case, runs in (("first run", [first]), (f"warm (median of {repeats})", warm)):
                mid = sorted(runs, key=lambda r: r["wall"])[len(runs) // 2]
                its = re.search(r"^search\s+(\d+) iterations", mid["out"], re.M)
                rows.append(
                    [
                        name,
                        case,
                        f"{statistics.median(r['wall'] for r in runs):.2f}",
                        f"{statistics.median(r['cpu'] for r in runs):.2f}",
                        _seconds(mid["out"], "runtime"),
                        _seconds(mid["out"], "start-up"),
                        its.group(1) if its else "",
                    ]
                )
                print(rows[-1], flush=True)
    return rows


GREEDY = """
import json, statistics, sys, time
from mavplan.planning import plan
from mavplan.scenario import random_scenario
seed = int(sys.argv[1])
rows = []
for t in json.loads(sys.argv[2]):
    sc = random_scenario(40, 4000, seed, flight_time_s=t)
    walls, cpus, ks = [], [], set()
    for _ in range(4):
        t0, c0 = time.perf_counter(), time.process_time()
        ks.add(plan(sc, "greedy").k)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    rows.append([t, walls[0], statistics.median(walls[1:]), statistics.median(cpus[1:]), *ks])
print(json.dumps(rows))
"""


def greedy(tree: Path | None) -> list[dict[str, float]]:
    """Per layout and T: the greedy's first call and warm wall time, warm CPU time (s), K."""
    found = []
    for seed in SEEDS:
        args = [sys.executable, "-c", GREEDY, str(seed), json.dumps(FLIGHT_TIMES_S)]
        out = run(args, _env(tree))["out"]
        for t, first, warm, cpu, k in json.loads(out):
            found.append({"seed": seed, "t": t, "first": first, "warm": warm, "cpu": cpu, "k": k})
        print(f"seed {seed}: {json.loads(out)}", flush=True)
    return found


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tree", type=Path, help="measure this checkout instead (no RESULTS.md)")
    ap.add_argument("--repeats", type=int, default=7, help="warm runs per command (default 7)")
    args = ap.parse_args(argv)
    load = os.getloadavg()[0]
    procs = processes(args.tree, args.repeats)
    found = greedy(args.tree)
    load = load_average(load)
    header = ["command", "case", "wall (s)", "CPU (s)", "runtime (s)", "start-up (s)", "iterations"]
    rows = []
    for t in FLIGHT_TIMES_S:
        at = [f for f in found if f["t"] == t]
        rows.append(
            [
                t,
                len(at),
                f"{statistics.median(f['warm'] for f in at):.3f}",
                f"{max(f['warm'] for f in at):.3f}",
                f"{statistics.median(f['cpu'] for f in at):.3f}",
                f"{max(f['cpu'] for f in at):.3f}",
                f"{statistics.mean(f['k'] for f in at):.2f}",
            ]
        )
    ks = ", ".join(str(f["k"]) for f in found)
    firsts = [f["first"] for f in found if f["t"] == FLIGHT_TIMES_S[0]]
    body = "\n\n".join(
        [
            "## Start-up (`benchmarks/startup.py`)",
            f"Whole processes (`python -m mavplan.cli`; {load}):",
            table(header, procs),
            f"Greedy on 40 sensors of the paper's setup, seeds {SEEDS.start}-{SEEDS.stop - 1}:",
            table(
                [
                    "T (s)",
                    "layouts",
                    "warm median (s)",
                    "warm max (s)",
                    "CPU median (s)",
                    "CPU max (s)",
                    "mean K",
                ],
                rows,
            ),
            f"First call of a process (T = {FLIGHT_TIMES_S[0]} s): median "
            f"{statistics.median(firsts):.3f} s, max {max(firsts):.3f} s. K per layout "
            f"(seed-major, T = {', '.join(map(str, FLIGHT_TIMES_S))}): {ks}.",
        ]
    )
    print(body)
    if args.tree is None:
        print(f"wrote {write_section('startup', body)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
