"""Team orienteering: the fleet engine (planning/fleetvrp.py, PyVRP) on Chao, Golden and Wasil's
benchmark sets 4-7 (2-4 vehicles) against the reference reward of each instance
(``data/top/reference_rewards.csv``; see ``data/top/README.md`` for what it is and its source).

Every route is checked again here, by its own length computation, against tmax, and no point
may be visited twice, before its reward counts. Instances whose end is out of reach of the start
within tmax (reward 0, no route at all) are left out of the table and counted in its caption.

    .venv/bin/python benchmarks/fleet_top.py                    # every instance, 10 s each
    .venv/bin/python benchmarks/fleet_top.py --every 3 --time 8 # every 3rd instance, 8 s each
"""

from __future__ import annotations

import argparse
import csv
import itertools
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks._results import load_average, table, write_section
from mavplan.planning.fleetvrp import solve_top

DATA = Path(__file__).with_name("data") / "top"
SETS = ("p4", "p5", "p6", "p7")


def load(path: Path) -> tuple[int, float, np.ndarray]:
    """Vehicles m, budget tmax and the (n, 3) rows x, y, score (first the start, last the end)."""
    lines = path.read_text().split("\n")
    n, m, tmax = (float(lines[k].split()[1]) for k in range(3))
    rows = np.array([[float(v) for v in line.split()] for line in lines[3 : 3 + int(n)]])
    return int(m), tmax, rows


def references() -> dict[str, int]:
    with (DATA / "reference_rewards.csv").open() as f:
        return {row["instance"]: int(row["reward"]) for row in csv.DictReader(f)}


def reward(rows: np.ndarray, m: int, tmax: float, routes) -> int:
    """The score of ``routes`` after checking them independently of the solver."""
    start, end, score = rows[0, :2], rows[-1, :2], rows[:, 2]
    seen: set[int] = set()
    for route in routes:
        idx = [i + 1 for i, _ in route]  # sensor i is row i + 1
        if seen & set(idx) or len(set(idx)) != len(idx):
            raise AssertionError("a point visited twice")
        seen |= set(idx)
        path = np.vstack([start, rows[idx, :2], end])
        length = sum(math.hypot(*(b - a)) for a, b in itertools.pairwise(path))
        if length > tmax + 1e-9:
            raise AssertionError(f"route of length {length} over tmax {tmax}")
    return int(sum(score[i] for i in seen))


def run(names: list[str], time_limit_s: float, seed: int) -> list[dict]:
    ref = references()
    out = []
    for name in names:
        m, tmax, rows = load(DATA / f"{name}.txt")
        if np.hypot(*(rows[-1, :2] - rows[0, :2])) > tmax:
            out.append({"name": name, "skipped": True})
            continue
        groups = [r[None, :2] for r in rows[1:-1]]
        t0 = time.perf_counter()
        routes = solve_top(
            groups,
            rows[1:-1, 2],
            np.repeat(rows[:1, :2], m, axis=0),
            np.repeat(rows[-1:, :2], m, axis=0),
            [tmax] * m,
            time_limit_s=time_limit_s,
            seed=seed,
        )
        dt = time.perf_counter() - t0
        got = reward(rows, m, tmax, routes)
        out.append({"name": name, "skipped": False, "reward": got, "ref": ref[name], "time": dt})
        print(f"{name}: {got} (reference {ref[name]}) in {dt:.1f} s", flush=True)
    return out


def summary(rows: list[dict]) -> list[object]:
    done = [r for r in rows if not r["skipped"]]
    at = sum(r["reward"] >= r["ref"] for r in done)
    pct = [100.0 if r["ref"] == 0 else 100.0 * r["reward"] / r["ref"] for r in done]
    return [
        len(done),
        f"{at} ({100 * at / max(len(done), 1):.0f} %)",
        f"{np.mean(pct):.2f} %",
        f"{min(pct):.1f} %",
        f"{np.mean([r['time'] for r in done]):.1f} s",
    ]


def verdict(rows: list[dict]) -> str:
    """One line: each target of issue 19 against what this run measured."""
    done = [r for r in rows if not r["skipped"]]
    at = 100 * sum(r["reward"] >= r["ref"] for r in done) / max(len(done), 1)
    pct = np.mean([100.0 if r["ref"] == 0 else 100.0 * r["reward"] / r["ref"] for r in done])
    slow = max((r["time"] for r in done), default=0.0)
    ok = {True: "met", False: "missed"}
    return (
        f"Targets: at/above on {at:.0f} % of instances (>= 90 %: {ok[at >= 90]}), mean "
        f"{pct:.2f} % (>= 99.5 %: {ok[pct >= 99.5]}), slowest {slow:.1f} s "
        f"(<= 10 s: {ok[slow <= 10]})."
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--time", type=float, default=10.0, help="time limit per instance (s)")
    ap.add_argument("--every", type=int, default=1, help="run every k-th instance of each set")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    load0 = os.getloadavg()[0]
    names = sorted(p.stem for p in DATA.glob("p*.txt") if p.stem.split(".")[0] in SETS)
    names = [n for k, n in enumerate(names) if k % args.every == 0]
    res = run(names, args.time, args.seed)
    header = ["set", "instances", "at/above reference", "mean % of reference", "worst", "mean time"]
    body = [[s, *summary([r for r in res if r["name"].startswith(s + ".")])] for s in SETS]
    body.append(["all", *summary(res)])
    skipped = sum(r["skipped"] for r in res)
    which = (
        "every instance" if args.every == 1 else f"one instance in {args.every} (sorted by name)"
    )
    text = (
        "## Team orienteering (Chao, Golden and Wasil sets 4-7), `benchmarks/fleet_top.py`\n\n"
        f"PyVRP engine `solve_top`, {which} of sets 4-7, {args.time:g} s each, seed "
        f"{args.seed}, one run. Reference: the reward listed per instance in "
        "`benchmarks/data/top/reference_rewards.csv` (Chao et al.'s results, see the README "
        "there: not necessarily the best known today). Targets of issue 19: at or above the "
        "best-known reward on >= 90 % of instances, >= 99.5 % of it on average, <= 10 s each. "
        f"{skipped} instance(s) whose end is out of the start's reach in tmax (reward 0) left "
        f"out; {load_average(load0)}.\n\n" + table(header, body) + "\n\n" + verdict(res)
    )
    print(text)
    write_section("fleet_top", text)


if __name__ == "__main__":
    main()
