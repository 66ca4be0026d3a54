"""Orienteering with neighbourhoods: ``search`` on Chao's sets 64 and 66 against the best
published rewards (VNS of Penicka, Faigl, Vana and Saska for the Dubins OP with neighbourhoods,
rho = 0).

Each file gives the path budget, a start, an end and nodes ``x y reward``; a node counts when the
path enters the disk of radius delta around it. delta = 0 is passing through the point: the disks
then have radius 0 exactly (the move kernels place the waypoint on the point; the referee counts a
segment within geometry.BOUNDARY_TOL_M of it). Every result is judged again by the referee
(``geometry.disks_entered``, path length within the budget) before it is reported.

    .venv/bin/python benchmarks/opn.py            # every budget, delta 0.5 and 0.0, 10 s each
    .venv/bin/python benchmarks/opn.py --quick    # a few budgets, 2 s each, no RESULTS.md
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks._results import table, write_section
from mavplan import geometry
from mavplan.planning.search import Problem, search

DATA = Path(__file__).with_name("data") / "opn"
SETS = {64: "chao_set64-diamond", 66: "chao_set66-square"}

# best published rewards, read from the README of the benchmark data: (set, delta) -> budgets


def _rewards(budgets: range, values: str) -> dict[int, int]:
    return dict(zip(budgets, (int(v) for v in values.split()), strict=True))


_B64, _B66 = range(15, 81, 5), range(5, 131, 5)
PUBLISHED: dict[tuple[int, float], dict[int, int]] = {
    (64, 0.0): _rewards(_B64, "96 294 390 474 576 714 816 900 984 1062 1116 1188 1236 1284"),
    (64, 0.5): _rewards(_B64, "204 432 564 714 888 1068 1164 1248 1320" + " 1344" * 5),
    (66, 0.0): _rewards(
        _B66,
        "10 40 120 205 280 400 465 545 650 730 815 915 980 1060 1140 1215 1270 1340 1395 "
        "1455 1520 1550 1595 1625 1670 1680",
    ),
    (66, 0.5): _rewards(
        _B66,
        "20 70 160 265 390 495 605 725 830 920 1035 1155 1255 1350 1445 1535 1605 1635"
        + " 1680" * 8,
    ),
}
QUICK = {64: (25, 45, 60), 66: (30, 60, 85)}


def instance_path(chao_set: int, budget: int) -> Path:
    width = 3 if chao_set == 66 else 2
    return DATA / SETS[chao_set] / f"chao_set_{chao_set}_1_{budget:0{width}d}.txt"


def load(path: Path, delta: float) -> Problem:
    """The OP with neighbourhoods of one Chao file, every disk of radius ``delta``."""
    rows = [line.split() for line in path.read_text().splitlines() if line.strip()]
    budget = float(rows[0][0])
    start, end = (float(rows[1][0]), float(rows[1][1])), (float(rows[2][0]), float(rows[2][1]))
    nodes = np.array([[float(v) for v in r[:3]] for r in rows[3:]])
    return Problem(start, end, nodes[:, :2], np.full(len(nodes), delta), nodes[:, 2], budget)


def referee(prob: Problem, path: np.ndarray) -> float:
    """The reward of the disks the path really enters; raises if it breaks the budget or does
    not run from start to end."""
    length = geometry.path_length(path)
    if length > prob.budget * (1 + geometry.BUDGET_RTOL):
        raise AssertionError(f"path length {length} exceeds the budget {prob.budget}")
    if not (np.allclose(path[0], prob.start) and np.allclose(path[-1], prob.end)):
        raise AssertionError("path does not run from start to end")
    return float(prob.weights[geometry.disks_entered(path, prob.centers, prob.radii)].sum())


def run(chao_set: int, delta: float, budgets, time_limit_s: float, seed: int) -> list[dict]:
    out = []
    for b in budgets:
        prob = load(instance_path(chao_set, b), delta)
        t0 = time.perf_counter()
        tour, stats = search(prob, [], seed=seed, time_limit_s=time_limit_s)
        elapsed = time.perf_counter() - t0
        value = referee(prob, tour.path)
        # the time at which the final value was first reached
        reached = next(t for t, _it, v in stats["history"] if v >= value - 1e-9)
        pub = PUBLISHED[(chao_set, delta)][b]
        out.append(
            dict(
                budget=b,
                ours=value,
                published=pub,
                ratio=value / pub,
                length=tour.length,
                seconds=elapsed,
                reached=reached,
                iterations=stats["iterations"],
            )
        )
        print(
            f"set {chao_set} delta {delta} budget {b:3d}: {value:6.0f} vs {pub:5d} "
            f"({100 * value / pub:6.2f} %), best at {reached:5.2f} s, "
            f"{stats['iterations']} iterations",
            flush=True,
        )
    return out


def section(results: dict[tuple[int, float], list[dict]], time_limit_s: float, seed: int) -> str:
    parts = [
        "## Orienteering with neighbourhoods (Chao sets 64 and 66)\n",
        f"`benchmarks/opn.py`: `search` (seed {seed}, time limit {time_limit_s:g} s per "
        "instance, started from the empty path) against the best published reward (VNS of "
        "Penicka et al., rho = 0, about 20 min per instance). *best at* is when the final value "
        "was first reached. delta = 0 uses disks of radius 0 (pass through the point).\n",
    ]
    for (chao_set, delta), rows in results.items():
        reached = sum(r["ours"] >= r["published"] for r in rows)
        worst = min(r["ratio"] for r in rows)
        parts.append(
            f"### Set {chao_set}, delta = {delta:g}: reached or beat the published reward on "
            f"{reached} of {len(rows)} budgets ({100 * reached / len(rows):.0f} %), "
            f"worst {100 * worst:.2f} %\n"
        )
        parts.append(
            table(
                ["budget", "ours", "published", "ours/published", "best at (s)", "iterations"],
                [
                    [
                        r["budget"],
                        f"{r['ours']:.0f}",
                        r["published"],
                        f"{100 * r['ratio']:.2f} %",
                        f"{r['reached']:.2f}",
                        r["iterations"],
                    ]
                    for r in rows
                ],
            )
            + "\n"
        )
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="three budgets per set, 2 s each")
    ap.add_argument("--time-limit", type=float, default=None, help="seconds per instance")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--delta", type=float, action="append", help="radius (repeatable)")
    ap.add_argument("--set", type=int, choices=sorted(SETS), action="append", dest="sets")
    ap.add_argument("--no-write", action="store_true", help="do not update RESULTS.md")
    args = ap.parse_args(argv)
    limit = args.time_limit or (2.0 if args.quick else 10.0)
    results = {}
    for delta in args.delta or [0.5, 0.0]:
        for chao_set in args.sets or sorted(SETS):
            budgets = QUICK[chao_set] if args.quick else sorted(PUBLISHED[(chao_set, delta)])
            results[(chao_set, delta)] = run(chao_set, delta, budgets, limit, args.seed)
    md = section(results, limit, args.seed)
    print(md)
    if not (args.quick or args.no_write or args.delta or args.sets):
        write_section("opn", md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
