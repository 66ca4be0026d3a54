"""``mavplan reproduce`` as a user runs it, output piped: its wall and CPU time against the
README's "about 6 minutes on 2 cores (8 CPU-minutes)", and when each figure's line appeared.

    .venv/bin/python benchmarks/reproduce_time.py        # into RESULTS.md (section reproduce)
"""

from __future__ import annotations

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
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    rows = [[f"{t:.0f}", text[:90]] for t, text in lines]
    body = (
        "## `mavplan reproduce`, output piped (`benchmarks/reproduce_time.py`)\n\n"
        f"Wall {wall / 60:.1f} min, CPU {cpu / 60:.1f} min on {os.cpu_count()} cores "
        f"({load_average(load)}). Each line of its output, with the seconds at which it came:\n\n"
        + table(["s", "line"], rows)
    )
    write_section("reproduce", body)
    print(f"wall {wall:.0f} s, CPU {cpu:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
