"""Visit-all mode (``--objective min-time``): the shortest path entering every disk.

This is the close-enough travelling salesman problem (a closed tour when start = end). The
method, in the spirit of the touring-based CETSP heuristics:

1. order the disk centres by the open-path TSP heuristic of ``order.py`` and solve (P4) for it;
2. local search until nothing changes: 2-opt, Or-opt with the moved disk's waypoint
   re-optimised between its new neighbours, touring sweeps (moves.py); then drop every waypoint
   whose disk the rest of the path still enters (the active set of the continuous problem), and
   give the disks crossed on the way a waypoint where they are crossed, so the next round keeps
   them;
3. iterated: *ruin* (take a spatial cluster of disks, or a run of the sequence, out) and
   *recreate* (cheapest insertion, with a random factor on each disk's score, of every disk the
   path no longer enters), local search; the exact (P4) solution of the order polishes every
   new best. Record-to-record travel: the next iteration starts from this one's tour if it is
   at most ACCEPT longer than the run's best, else from that best;
4. restarts: after as many iterations without a new best of the run as there are disks (at
   least MIN_RUN), a new run starts from a fresh randomised construction (recreate from the
   empty path, local search) with its own record;
5. beside it, step for step, the orienteering search of search.py (``Walk``): with a
   scenario whose T lets greedy collect every sensor, the very walk ``--method search`` makes
   (the budget V_max·T, greedy's tour as its start, the same seed), else the same moves with no
   budget from an insertion tour. Each iteration is one step of each; the answer is the shorter
   of the two bests that enter every disk. So at the same iteration count and seed it is never
   longer than the ruin and recreate alone, nor, when greedy collects every sensor, than the
   path with which ``--method search`` does. The walk's moves leave basins the ruin and
   recreate does not: on the paper's 40 disks, 15105 m against its 15221 m.

As in search.py, decisions depend only on the seed and the iteration count; the time limit
only stops the loop.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np

from mavplan.planning import moves
from mavplan.planning.fastgreedy import plan_fast_greedy
from mavplan.planning.order import open_path_order
from mavplan.planning.problem import Problem, Tour, check_options, limit_stat
from mavplan.planning.result import Plan, finish_plan
from mavplan.planning.search import Walk, problem_of
from mavplan.scenario import Scenario

Progress = Callable[[float, str], None]

DEFAULT_TIME_LIMIT_S = 5.0
SIGMA = 0.3  # spread of the log-normal factor on recreate scores
ACCEPT = 0.003  # record-to-record: go on from a tour at most 0.3 % longer than the run's best
MIN_RUN = 50  # iterations without a new best before a fresh run, on the fewest disks


def _improve(tour: Tour) -> None:
    """Local search with every disk entered: shorten, drop inactive waypoints, re-pin crossed."""
    p = tour.prob
    every = np.arange(p.n)
    for _ in range(50):
        before = tour.length
        tour.shorten()
        path, seq = moves.drop_redundant(tour.path, tour.seq, p.centers, p.radii, every)
        tour.path, tour.seq = np.ascontiguousarray(path), np.ascontiguousarray(seq)
        tour._refresh()
        tour.take_crossed()
        if before - tour.length <= 1e-10 * max(1.0, before):
            break


def _recreate(tour: Tour, rng: np.random.Generator | None) -> None:
    """Insert every disk the path does not enter, cheapest first (randomised with ``rng``)."""
    p = tour.prob
    tour.take_crossed()
    out = tour.outside()
    if len(out) == 0:
        return
    noise = np.ones(len(out)) if rng is None else np.exp(SIGMA * rng.standard_normal(len(out)))
    path, seq, _taken = moves.fill(
        tour.path, tour.seq, p.centers, p.radii, p.weights, out, np.inf, 0.0, noise
    )
    tour.path, tour.seq = np.ascontiguousarray(path), np.ascontiguousarray(seq)
    tour._refresh()


def _ruin(tour: Tour, rng: np.random.Generator) -> None:
    """Take out of the sequence a cluster of disks nearest to a random one, or a random run."""
    k = len(tour.order)
    if k < 3:
        return
    size = int(rng.integers(2, max(3, min(30, k // 5) + 1)))
    if rng.random() < 0.5:
        c = tour.prob.centers[tour.order]
        pick = c[int(rng.integers(k))]
        drop = np.argsort(np.linalg.norm(c - pick, axis=1), kind="stable")[:size]
        keep = np.ones(len(tour.seq), bool)
        keep[1 + drop] = False
        tour.path, tour.seq = tour.path[keep], tour.seq[keep]
        tour.path, tour.seq = np.ascontiguousarray(tour.path), np.ascontiguousarray(tour.seq)
        tour._refresh()
    else:
        tour.remove_run(int(rng.integers(k)), size)


class RuinAndRecreate:
    """Steps 1–4 of the module docstring, one iteration per ``step``."""

    def __init__(self, prob: Problem, seed: int) -> None:
        self.prob = prob
        tour = Tour.from_order(prob, open_path_order(prob.start, prob.end, prob.centers))
        _improve(tour)
        self.best, self.run_best, self.current = tour.copy(), tour.copy(), tour
        self.rng = np.random.default_rng(seed)
        self.it = self.last = 0
        self.runs, self.patience = 1, max(MIN_RUN, prob.n)

    def step(self) -> None:
        """One iteration: ruin, recreate, local search, acceptance, restart."""
        self.it += 1
        cur = self.current.copy()
        _ruin(cur, self.rng)
        _recreate(cur, self.rng)
        _improve(cur)
        if cur.length < self.run_best.length * (1 - 1e-12):
            cur.exact_p4()
            _improve(cur)
            self.run_best, self.last = cur.copy(), self.it
            if cur.length < self.best.length * (1 - 1e-12):
                self.best = cur.copy()
        if self.it - self.last >= self.patience:
            cur = Tour.from_order(self.prob, [])
            _recreate(cur, self.rng)
            _improve(cur)
            self.run_best, self.last, self.runs = cur.copy(), self.it, self.runs + 1
        if cur.length <= self.run_best.length * (1 + ACCEPT):
            self.current = cur
        else:
            self.current = self.run_best.copy()


def solve(
    start: np.ndarray,
    end: np.ndarray,
    centers: np.ndarray,
    radii: np.ndarray,
    *,
    walk: Problem | None = None,
    walk_seeds: Sequence = (),
    seed: int = 0,
    time_limit_s: float = DEFAULT_TIME_LIMIT_S,
    iterations: int | None = None,
    progress: Progress | None = None,
) -> tuple[Tour, dict]:
    """Shortest path start → end entering every disk (metres). ``walk`` is the problem of the
    orienteering walk beside the ruin and recreate (the same disks; default: no budget) and
    ``walk_seeds`` its start orders (step 5). Returns the tour and stats; history entries are
    (seconds from the call, iteration, length in m)."""
    t0 = time.perf_counter()
    centers = np.asarray(centers, float).reshape(-1, 2)
    prob = Problem(start, end, centers, radii, np.ones(len(centers)), np.inf)
    if walk is None:
        walk = Problem(start, end, centers, radii, prob.weights, np.inf)
    recreate = RuinAndRecreate(prob, seed)
    walker = Walk(walk, list(walk_seeds), seed, t0)
    walked = None  # the walk's best that walk_tour last made a tour of

    def walk_tour() -> Tour | None:
        """The walk's best, if new and in every disk, without its redundant waypoints."""
        nonlocal walked
        if walker.best is walked or len(walker.best.order) < prob.n:
            return None
        walked = walker.best
        found = Tour(prob, walked.path.copy(), walked.seq.copy())
        _improve(found)
        return found

    best = recreate.best
    history = [[round(time.perf_counter() - t0, 4), 0, best.length]]
    it = 0
    started = time.perf_counter()  # the time limit is on the iterations
    while True:
        for found in (recreate.best, walk_tour()):
            if found is not None and found.length < best.length * (1 - 1e-12):
                best = found
                history.append([round(time.perf_counter() - t0, 4), it, best.length])
        elapsed = time.perf_counter() - started
        if (iterations is not None and it >= iterations) or elapsed >= time_limit_s:
            break
        it += 1
        recreate.step()
        walker.step()
        if progress is not None:
            frac = elapsed / time_limit_s
            if iterations is not None:
                frac = max(frac, it / iterations)
            progress(frac, f"best {best.length:.6g} m ({len(best.order)} turns), iteration {it}")
    stats = {"iterations": it, "runs": recreate.runs, "seed": seed, "history": history}
    return best, stats


def plan_min_time(
    scenario: Scenario,
    *,
    seed: int = 0,
    time_limit_s: float = DEFAULT_TIME_LIMIT_S,
    iterations: int | None = None,
    progress: Progress | None = None,
    **_: object,
) -> Plan:
    """The shortest flight entering every sensor's disk; the plan's T is its own duration at
    V_max (the scenario's flight time is ignored)."""
    check_options(time_limit_s, iterations, seed)
    t0 = time.perf_counter()
    greedy = plan_fast_greedy(scenario)
    walk, seeds = None, []
    if greedy.k == scenario.n:  # --method search's own walk (step 5)
        index = {sid: i for i, sid in enumerate(scenario.ids)}
        walk = problem_of(scenario)
        seeds = [np.array([index[s] for s in greedy.waypoint_sensors if s is not None], int)]
    tour, stats = solve(
        scenario.start,
        scenario.end,
        scenario.centers,
        scenario.radii,
        walk=walk,
        walk_seeds=seeds,
        seed=seed,
        time_limit_s=time_limit_s,
        iterations=iterations,
        progress=progress,
    )
    uav = scenario.uav
    t_min_s = tour.length / uav.v_max_m_s
    # a zero-length flight (start = end inside every disk) keeps the scenario's own T
    sc = scenario.with_overrides(flight_time_s=t_min_s if t_min_s > 0 else uav.flight_time_s)
    stats.update(
        objective="min-time",
        time_limit_s=limit_stat(time_limit_s),
        min_flight_time_s=t_min_s,
        walk_from_greedy=walk is not None,
    )
    labels = [None, *(int(i) for i in tour.order), None]
    return finish_plan(sc, "search", tour.path, labels, time.perf_counter() - t0, stats)
