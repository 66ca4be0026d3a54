"""``mavplan reproduce`` as a user runs it, output piped: its wall and CPU time, when each
figure's line appeared, and the figures of its summary.json and CSVs that the README quotes.

    .venv/bin/python benchmarks/reproduce_time.py        # into RESULTS.md (section reproduce)
"""

from __future__ import annotations

import csv
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from benchmarks._results import load_average, table, write_section  # noqa: E402


def _flat(doc: dict, prefix: str = "") -> list[list[object]]:
    """(dotted key, value) rows of a nested summary.json."""
    rows = []
    for key, value in doc.items():
        if isinstance(value, dict):
            rows += _flat(value, f"{prefix}{key}.")
        else:
            rows.append([f"{prefix}{key}", value])
    return rows


def figures(out: Path) -> str:
    """The summary's setup and figures (Fig. 2, and the means over the layouts), and the mean
    Fig. 3(a) where the zig-zag is above the strip."""
    summary = json.loads((out / "summary.json").read_text())
    for key in ("fig3a_bundled", "fig3b_bundled"):
        summary.pop(key)
    ahead = [
        [r["T_s"], r["strip_mean"], r["zigzag_mean"]]
        for r in csv.DictReader((out / "fig3a.csv").open())
        if float(r["zigzag_mean"]) > float(r["strip_mean"])
    ]
    return (
        "summary.json (gain and ratio: greedy against the better of strip and zig-zag; "
        "x is T in s for fig3a, r in m for fig3b):\n\n"
        + table(["key", "value"], _flat(summary))
        + "\n\nMean Fig. 3(a) where the zig-zag is above the strip:\n\n"
        + table(["T (s)", "strip", "zig-zag"], ahead)
    )


def main() -> int:
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as out:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        child = subprocess.Popen(
            [sys.executable, "-m", "mavplan.cli", "reproduce", "-o", out],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,  # the per-figure lines: stdout to a pipe is buffered
            text=True,
            cwd=tempfile.gettempdir(),
        )
        lines = [(time.perf_counter() - t0, line.rstrip()) for line in child.stdout]
        if child.wait() != 0:
            raise SystemExit(f"mavplan reproduce exited {child.returncode}")
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        quoted = figures(Path(out))
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    rows = [[f"{t:.0f}", text] for t, text in lines]
    body = (
        "## `mavplan reproduce`, output piped (`benchmarks/reproduce_time.py`)\n\n"
        f"Wall {wall / 60:.1f} min, CPU {cpu / 60:.1f} min on {os.cpu_count()} cores "
        f"({load_average(load)}). Each line of its output, with the seconds at which it came:\n\n"
        + table(["s", "line"], rows)
        + "\n\n"
        + quoted
    )
    write_section("reproduce", body)
    print(f"wall {wall:.0f} s, CPU {cpu:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
