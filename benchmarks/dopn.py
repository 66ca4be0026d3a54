"""The Dubins orienteering problem with neighbourhoods (turn radius rho > 0): ``greedy`` and
``search`` on Chao's sets 64 and 66 against the published VNS-DOPN rewards (Penicka, Faigl, Vana,
Saska; rho = 1.0, delta = 0.5: set 64 budget 45 -> 930, set 66 budget 60 -> 940), and the paper
scenario's K against rho.

A Chao file becomes a scenario (V_max = 1, T = the budget, every disk of radius delta, weight =
reward, start heading free, end heading free) planned by ``mavplan.planning.plan`` as the CLI
plans it, so every result is refereed on its exact curve (lines and arcs) before it is reported.

    .venv/bin/python benchmarks/dopn.py            # both anchors 10 s each, rho sweep; RESULTS.md
    .venv/bin/python benchmarks/dopn.py --quick    # 2 s each, rho 0 and 440 only, no RESULTS.md
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks._results import table, write_section
from benchmarks.opn import instance_path
from mavplan import scenario as scenario_mod
from mavplan.planning import plan
from mavplan.scenario import Scenario

ANCHORS = {(64, 45): 930, (66, 60): 940}  # (set, budget) -> VNS-DOPN reward, rho 1, delta 0.5
RHO, DELTA = 1.0, 0.5
PAPER = Path(__file__).resolve().parents[1] / "missions" / "paper-n40.yaml"
PAPER_RHOS = (0.0, 100.0, 200.0, 440.0, 800.0)


def chao_scenario(chao_set: int, budget: int, delta: float, rho: float) -> Scenario:
    """One Chao file as a scenario: V_max 1, T the budget, radius ``delta``, turn radius ``rho``."""
    rows = [line.split() for line in instance_path(chao_set, budget).read_text().splitlines()]
    rows = [r for r in rows if r]
    doc = {
        "name": f"chao{chao_set}-{budget}",
        "uav": {
            "start_m": [float(rows[1][0]), float(rows[1][1])],
            "end_m": [float(rows[2][0]), float(rows[2][1])],
            "v_max_m_s": 1.0,
            "flight_time_s": float(rows[0][0]),
            "turn_radius_m": rho,
        },
        "sensors": [
            {"id": str(i), "x_m": float(r[0]), "y_m": float(r[1]), "radius_m": delta}
            | {"weight": float(r[2])}
            for i, r in enumerate(rows[3:])
        ],
    }
    return scenario_mod.from_dict(doc)


def _timed(sc: Scenario, method: str, **options) -> tuple[object, float]:
    t0 = time.perf_counter()
    p = plan(sc, method, **options)
    return p, time.perf_counter() - t0


def anchors(time_limit_s: float, seed: int) -> list[dict]:
    out = []
    for (chao_set, budget), published in ANCHORS.items():
        sc = chao_scenario(chao_set, budget, DELTA, RHO)
        g, g_s = _timed(sc, "greedy")
        s, s_s = _timed(sc, "search", greedy=g, seed=seed, time_limit_s=time_limit_s)
        best_at = next(t for t, _it, w, _l in s.stats["history"] if w >= s.weight - 1e-9)
        row = dict(
            instance=f"set {chao_set}, budget {budget}",
            published=published,
            greedy=g.weight,
            greedy_s=g_s,
            search=s.weight,
            search_s=s_s,
            best_at=best_at,
            iterations=s.stats["iterations"],
            length=s.length_m,
        )
        print(row, flush=True)
        out.append(row)
    return out


def rho_sweep(rhos, time_limit_s: float, seed: int) -> list[dict]:
    base = scenario_mod.load(PAPER)
    out = []
    for rho in rhos:
        sc = base.with_overrides(turn_radius_m=rho)
        plan(sc, "greedy")  # warm: the row times a second run
        g, g_s = _timed(sc, "greedy")
        s, s_s = _timed(sc, "search", greedy=g, seed=seed, time_limit_s=time_limit_s)
        m, m_s = _timed(sc, "search", objective="min-time", seed=seed, time_limit_s=time_limit_s)
        row = dict(
            rho=rho,
            greedy_k=g.k,
            greedy_s=g_s,
            search_k=s.k,
            search_s=s_s,
            min_time_s=m.duration_s,
            min_time_k=m.k,
            min_time_run_s=m_s,
        )
        print(row, flush=True)
        out.append(row)
    return out


def section(anchor_rows: list[dict], sweep_rows: list[dict], time_limit_s: float, seed: int) -> str:
    parts = [
        "## Dubins orienteering with neighbourhoods (turn radius > 0)\n",
        f"`benchmarks/dopn.py`: `greedy`, then `search` (seed {seed}, "
        f"{time_limit_s:g} s after greedy) through `planning.plan`, every plan refereed on its "
        "exact curve. Chao's sets at rho = 1.0, delta = 0.5 against VNS-DOPN (Penicka, Faigl, "
        "Vana, Saska), start and end headings free.\n",
        table(
            [
                "instance",
                "VNS-DOPN",
                "greedy",
                "greedy (s)",
                "search",
                "search (s)",
                "best at (s)",
                "iterations",
            ],
            [
                [
                    r["instance"],
                    r["published"],
                    f"{r['greedy']:.0f}",
                    f"{r['greedy_s']:.2f}",
                    f"{r['search']:.0f}",
                    f"{r['search_s']:.2f}",
                    f"{r['best_at']:.2f}",
                    r["iterations"],
                ]
                for r in anchor_rows
            ],
        )
        + "\n",
        f"Paper scenario (`missions/paper-n40.yaml`, N = 40, r = 200 m, V_max·T = 20 km) against "
        f"the turn radius rho: K of greedy (second run, warm) and of search ({time_limit_s:g} s), "
        "and the `--objective min-time` flight (every disk) at V_max. rho = 0 is today's "
        "polyline planners.\n",
        table(
            [
                "rho (m)",
                "greedy K",
                "greedy (s)",
                "search K",
                "search (s)",
                "min-time T (s)",
                "min-time (s)",
            ],
            [
                [
                    f"{r['rho']:g}",
                    r["greedy_k"],
                    f"{r['greedy_s']:.2f}",
                    r["search_k"],
                    f"{r['search_s']:.2f}",
                    f"{r['min_time_s']:.1f}",
                    f"{r['min_time_run_s']:.2f}",
                ]
                for r in sweep_rows
            ],
        )
        + "\n",
    ]
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="2 s each, rho 0 and 440, no RESULTS.md")
    ap.add_argument("--time-limit", type=float, default=None, help="seconds per search")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    limit = args.time_limit or (2.0 if args.quick else 10.0)
    rows = anchors(limit, args.seed)
    sweep = rho_sweep((0.0, 440.0) if args.quick else PAPER_RHOS, limit, args.seed)
    md = section(rows, sweep, limit, args.seed)
    print(md)
    if not args.quick:
        write_section("dopn", md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
