"""Digests of the plans and mission files mavplan writes for a fixed set of scenarios and
options: a refactor that must not change a plan compares the digests before and after.

    python benchmarks/plan_digests.py > before.tsv   # on the old commit
    python benchmarks/plan_digests.py > after.tsv    # on the new one
    diff before.tsv after.tsv                        # no output: every file bit-identical

plan.json is digested without its timings (``runtime_s`` and the search's wall-clock stats);
the mission files (.plan, .waypoints, .geojson, .kml) byte for byte. Search runs are bounded by
``--iterations``, so they are deterministic.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAPER = str(ROOT / "missions" / "paper-n40.yaml")
FILES = ("mission.plan", "mission.waypoints", "mission.geojson", "mission.kml")
SEARCH = ["--method", "search", "--iterations", "30", "--seed", "1"]

# (name, scenario: the paper's or a random one's (sensors, area_m, seed, T), plan options)
CASES: list[tuple[str, object, list[str]]] = [
    ("paper-greedy", PAPER, []),
    ("paper-greedy-m0", PAPER, ["--margin-m", "0"]),
    ("paper-greedy-cvxpy-T200", PAPER, ["--solver", "cvxpy", "--flight-time", "200"]),
    ("paper-greedy-T200", PAPER, ["--flight-time", "200"]),
    ("paper-strip", PAPER, ["--method", "strip"]),
    ("paper-zigzag", PAPER, ["--method", "zigzag", "--flight-time", "300"]),
    ("paper-search-T200", PAPER, [*SEARCH, "--flight-time", "200"]),
    ("paper-min-time", PAPER, ["--objective", "min-time", "--iterations", "30", "--seed", "1"]),
    ("paper-ardupilot", PAPER, ["--firmware", "ardupilot", "--end-action", "rtl"]),
    ("paper-fw-greedy", PAPER, ["--vehicle", "fixedwing", "--firmware", "ardupilot"]),
    ("paper-fw-search", PAPER, ["--vehicle", "fixedwing", *SEARCH[:2], "--iterations", "5"]),
    ("paper-fw-strip", PAPER, ["--vehicle", "fixedwing", "--method", "strip"]),
    (
        "paper-fw-min-time",
        PAPER,
        ["--vehicle", "fixedwing", "--objective", "min-time", "--iterations", "5"],
    ),
    ("rand200-greedy", (200, 8000, 3, 600), []),
    ("rand40s5-search", (40, 4000, 5, 250), SEARCH),
    ("rand60s9-greedy-rho", (60, 4000, 9, 300), ["--turn-radius-m", "150"]),
]


def _digest_plan(path: Path) -> str:
    doc = json.loads(path.read_text())
    doc.pop("runtime_s", None)
    stats = doc.get("stats", {})
    for key in [k for k in stats if k.endswith("_s") or "time" in k]:
        stats.pop(key)
    # the search's history is (seconds, iteration, weight): keep what does not depend on the clock
    stats["history"] = [entry[1:] for entry in stats.get("history", [])]
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]


def run(tmp: Path) -> list[str]:
    mavplan = [sys.executable, "-m", "mavplan.cli"]
    rows = []
    for name, scenario, options in CASES:
        if not isinstance(scenario, str):
            n, area, seed, t = scenario
            path = tmp / f"{name}.yaml"
            subprocess.run(
                [
                    *mavplan,
                    "scenario",
                    "random",
                    "--sensors",
                    str(n),
                    "--area-m",
                    str(area),
                    "--seed",
                    str(seed),
                    "--flight-time",
                    str(t),
                    "-o",
                    str(path),
                ],
                check=True,
                capture_output=True,
            )
            scenario = str(path)
        out = tmp / name
        subprocess.run(
            [*mavplan, "plan", scenario, *options, "-o", str(out)], check=True, capture_output=True
        )
        digests = [_digest_plan(out / "plan.json")]
        digests += [hashlib.sha256((out / f).read_bytes()).hexdigest()[:16] for f in FILES]
        rows.append("\t".join([name, *digests]))
    return rows


if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as tmp:
        print("\t".join(["case", "plan.json", *FILES]))
        print("\n".join(run(Path(tmp))))
