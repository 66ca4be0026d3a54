"""Planning for a vehicle with a minimum turn radius ρ > 0 (a fixed wing): the Dubins
orienteering problem with neighbourhoods (DOPN).

A tour is a visiting sequence of disks with one pose (x, y, heading) in each, between the start
and the end point (their headings free, the start's fixed when the scenario says so); consecutive
poses are joined by the shortest Dubins path of radius ρ, and the whole curve, arcs included,
must fit V_max·T. A disk pose lies on the disk's boundary (every curve entering a disk from
outside crosses it) or, for a disk the curve crosses on the way, at the crossing point nearest the
centre: such a disk is taken into the sequence at no extra length (a piece of a shortest Dubins
path is the shortest Dubins path between its ends), so re-optimising never loses it.

The poses of a sequence are optimised by dynamic programming (kernels/dubins.py): the exact shortest
tour over a grid of ``GRID_PHI`` boundary points × ``GRID_PSI`` headings per disk, then over a
small window of candidates around the current poses (multi-resolution: the window's step halves
whenever a round gains little). The current poses are candidates, so the length never grows.

``greedy``: the polyline greedy's visiting order (ρ = 0, fast), its poses by the grid: a curve
through every disk, looping where the order turns more sharply than the disks let the curve cut
(a few metres of radius, a margin, decide where). Disks are taken out while it is too long, each
time the one whose removal saves the most length per weight, in two ways (``SHRINK_REACH``):
its neighbours fixed, the whole tour re-optimised after each removal; or the two poses on
either side of it re-optimised (window) in pricing it, which prices the loops a removal unties.
Each result is grown by the paper's insertion priced in Dubins length: every round inserts
the disk with the best weight per added length, its pose the best of a grid (refined) between
its neighbours' fixed poses (the exact length of a real curve, so an insertion that fits stays
within budget), and re-optimises the window. When none fits, the best ``SQUEEZE_TRIES`` that
miss by up to ``SQUEEZE`` of the budget are inserted and re-optimised, kept if they then fit.
The better tour (weight, then length) is greedy's: neither shrink is the better everywhere.

``search``: an iterated local search on a sampled DOPN (8 boundary points × 12 headings per disk,
4 × 12, 4 × 8 or 4 × 4 where the table would not fit (``SAMPLES``), plus each disk's pose in the
best tour found, so the sampled tour of the best is never longer than it; Dubins lengths between
samples computed when first needed; a new best's poses replace the last samples and only their
lengths are recomputed). Disks small beside ρ need the fine headings: with 3 × 10 samples a tour
away from the best was priced some 13 % too long (Chao's set 64 at δ = 0.5, ρ = 1), and the walk
stalled. One iteration removes a run of consecutive disks, or the disks nearest one of them (more
while nothing improves), and grows the tour again, each insertion priced exactly over the samples
(every other disk may change its sample) with a log-normal factor on its score. The walk takes any
tour of at least its weight; after ``RESTART`` iterations without a new best it goes back to the
best, every ``FRESH_AFTER``-th time to a fresh random construction instead. Each new best becomes a
continuous tour (window DP, crossed disks taken in) and is kept if better (weight, then length) than
the best so far, greedy's to begin with: never worse than greedy. The best is grown once more at the
end. ``min-time`` is the same with an unbounded budget: every disk is visited and the search
shortens the curve (the Dubins close-enough TSP). Decisions depend only on the seed and the
iteration count; the time limit only stops the loop.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mavplan.errors import InfeasibleError, InputError
from mavplan.planning import moves
from mavplan.planning.problem import OBJECTIVES, check_options, limit_stat
from mavplan.planning.result import Plan, finish_dubins_plan
from mavplan.scenario import Scenario

Progress = Callable[[float, str], None]

GRID_PHI = 8  # boundary points per disk on the full grid
GRID_PSI = 16  # headings per pose on the full grid
PRICE_PHI = 12  # boundary points per disk when pricing an insertion
PRICE_PSI = 12  # headings per pose when pricing an insertion
PRICE_ROUNDS = 8  # halvings of the pricing grid's step around its best pose
WINDOW = 1  # the window offers (2·WINDOW + 1)² poses per disk
WINDOW_ROUNDS = 20  # rounds of the window at most ...
HALVINGS = 8  # ... the step halving after every round that saved less than 1e-4 of the length
SQUEEZE = 0.03  # insertions up to this much (relative to the budget) too long are tried ...
SQUEEZE_TRIES = 3  # ... this many of them, best score first
SHRINK_REACH = (0, 2)  # poses re-optimised on either side of a removal, per shrink of greedy
EPS_REL = 1e-9  # a tour must be shorter by this (relative) to count as shorter
SIGMA = 0.3  # spread of the log-normal factor on the search's insertion scores
RESTART = 30  # non-improving iterations before the search goes back to its best tour ...
FRESH_AFTER = 10  # ... every this many times to a fresh random construction instead
FRESH_SIGMA = 1.0  # spread of the log-normal factor of that construction
# (boundary points, headings) per disk in the search's sampled problem: the first whose table
# fits. 8 × 12 over 4 × 12 in 10 s, mean of seeds 0-9: Chao's set 64 1005 vs 974, set 66 1030 vs
# 1026; the paper's K 39 vs 38 at rho 441.6 m, 29 vs 28 at 800 m (seeds 0-2)
SAMPLES = ((8, 12), (4, 12), (4, 8), (4, 4))
GAPS_PRICED = 3  # gaps (least straight detour) where the sampled search prices a candidate
SAMPLE_TABLE_MAX = 2**26  # entries of the sampled table at most (8 bytes each: 512 MiB; blocks
# are computed when first needed, but a page holds parts of several, so a search of a few seconds
# touches nearly all of it)


@dataclass(frozen=True)
class Problem:
    """A DOPN instance: start and end points (m), disk centres (n, 2) and radii (n,) (m),
    weights (n,), the length budget (m), the turn radius ρ (m) and the start heading (rad from
    east towards north; NaN = free)."""

    start: np.ndarray
    end: np.ndarray
    centers: np.ndarray
    radii: np.ndarray
    weights: np.ndarray
    budget: float
    rho: float
    start_heading: float = math.nan

    @property
    def free(self) -> np.ndarray:
        """Disks entered at the start or the end point whatever the curve: never in a sequence."""
        gap = np.minimum(
            np.hypot(*(self.centers - self.start).T), np.hypot(*(self.centers - self.end).T)
        )
        return gap <= self.radii


@dataclass
class Tour:
    """A sequence of disk indices (K,), its poses (K + 2, 3) with the ends, and its length (m)."""

    seq: np.ndarray
    poses: np.ndarray
    length: float

    def copy(self) -> Tour:
        return Tour(self.seq.copy(), self.poses.copy(), self.length)

    def weight(self, prob: Problem) -> float:
        return float(prob.weights[self.seq].sum())


def _arrays(prob: Problem) -> tuple[np.ndarray, ...]:
    return (
        np.ascontiguousarray(prob.start, float),
        np.ascontiguousarray(prob.end, float),
        np.ascontiguousarray(prob.centers, float),
        np.ascontiguousarray(prob.radii, float),
    )


def grid_tour(prob: Problem, seq: np.ndarray) -> Tour:
    """The shortest tour of ``seq`` over the full grid of poses, window-refined."""
    start, end, centers, radii = _arrays(prob)
    seq = np.ascontiguousarray(seq, np.int64)
    poses, _ = moves.grid_tour(
        start, end, prob.start_heading, seq, centers, radii, GRID_PHI, GRID_PSI, prob.rho
    )
    tour = Tour(seq, poses, 0.0)
    refine(prob, tour)
    return tour


def refine(prob: Problem, tour: Tour, step_rad: float = 2 * math.pi / GRID_PHI) -> None:
    """Window dynamic programming on the tour's poses, in place (never longer)."""
    _, _, centers, radii = _arrays(prob)
    tour.length = moves.refine_tour(
        tour.poses,
        tour.seq,
        centers,
        radii,
        0,
        len(tour.poses) - 1,
        bool(math.isfinite(prob.start_heading)),
        step_rad,
        step_rad,
        WINDOW,
        WINDOW_ROUNDS,
        HALVINGS,
        prob.rho,
    )


def _outside(prob: Problem, seq: np.ndarray, refused: set[int] = frozenset()) -> np.ndarray:
    """The disks a tour of ``seq`` could take in: neither in it, ``refused`` nor free."""
    out = ~prob.free
    out[seq] = False
    out[list(refused)] = False
    return np.flatnonzero(out).astype(np.int64)


def absorb(prob: Problem, tour: Tour) -> None:
    """Take every disk the curve enters on the way into the sequence, posed on the curve (the
    length does not change), in place."""
    cand = _outside(prob, tour.seq)
    if not len(cand):
        return
    _, _, centers, radii = _arrays(prob)
    gap, at, pose = moves.crossed(tour.poses, centers, radii, cand, prob.rho)
    hit = np.flatnonzero(gap >= 0)
    if not len(hit):
        return
    # the old poses sit at their own distance along the curve; merge by distance
    along = np.concatenate([[0.0], np.cumsum(moves.leg_lengths(tour.poses, prob.rho))])
    keys = np.concatenate([along, at[hit]])
    keys[len(along) - 1] = np.inf  # the end stays last
    order = np.argsort(keys, kind="stable")
    poses = np.concatenate([tour.poses, pose[hit]])[order]
    labels = np.concatenate([[-1], tour.seq, [-1], cand[hit]])[order]
    tour.poses = np.ascontiguousarray(poses)
    tour.seq = np.ascontiguousarray(labels[1:-1], np.int64)
    tour.length = moves.tour_length(tour.poses, prob.rho)


def insert(prob: Problem, tour: Tour, disk: int, gap: int, pose: np.ndarray) -> Tour:
    """A copy of the tour with ``disk`` at ``pose`` after pose ``gap``, re-optimised (window)."""
    poses = np.insert(tour.poses, gap + 1, pose, axis=0)
    seq = np.insert(tour.seq, gap, disk)
    out = Tour(np.ascontiguousarray(seq, np.int64), np.ascontiguousarray(poses), 0.0)
    out.length = moves.tour_length(out.poses, prob.rho)
    refine(prob, out, 2 * math.pi / GRID_PHI / 2)
    return out


def grow(
    prob: Problem, tour: Tour, rng: np.random.Generator | None = None, budget: float | None = None
) -> Tour:
    """Insert disks while one fits (module docstring); ``rng`` puts a log-normal factor on each
    score. Returns the grown tour."""
    budget = prob.budget if budget is None else budget
    _, _, centers, radii = _arrays(prob)
    refused: set[int] = set()
    absorb(prob, tour)
    while True:
        cand = _outside(prob, tour.seq, refused)
        if not len(cand):
            return tour
        gaps, added, pose = moves.price_insertions(
            tour.poses, centers, radii, cand, PRICE_PHI, PRICE_PSI, PRICE_ROUNDS, prob.rho
        )
        score = prob.weights[cand] / np.maximum(added, 1e-9 * (1 + tour.length))
        if rng is not None:
            score = score * rng.lognormal(0.0, SIGMA, len(score))
        score[gaps < 0] = -np.inf
        fits = tour.length + added <= budget
        if fits.any():
            k = int(np.argmax(np.where(fits, score, -np.inf)))
            tour = insert(prob, tour, int(cand[k]), int(gaps[k]), pose[k])
            absorb(prob, tour)
            continue
        near = np.flatnonzero(tour.length + added <= budget * (1 + SQUEEZE))
        grown = False
        for k in near[np.argsort(-score[near], kind="stable")][:SQUEEZE_TRIES]:
            trial = insert(prob, tour, int(cand[k]), int(gaps[k]), pose[k])
            if trial.length <= budget:
                tour, grown = trial, True
                absorb(prob, tour)
                break
        if not grown:
            return tour


def empty_tour(prob: Problem) -> Tour:
    """The tour of no disk: start to end, headings chosen."""
    return grid_tour(prob, np.zeros(0, np.int64))


def shrink(prob: Problem, tour: Tour, reach: int) -> None:
    """Take disks out, in place, while the curve is longer than the budget: each time the one
    whose removal saves the most length per weight, the ``reach`` poses on either side of it
    re-optimised (window); with ``reach`` 0 (its neighbours fixed) the whole tour is re-optimised
    after each removal, otherwise once at the end."""
    _, _, centers, radii = _arrays(prob)
    fixed_start = bool(math.isfinite(prob.start_heading))
    step = 2 * math.pi / GRID_PHI

    def removal(k: int) -> tuple[float, np.ndarray]:
        return moves.removal(
            tour.poses, tour.seq, centers, radii, k, reach, fixed_start,
            step, WINDOW, WINDOW_ROUNDS, HALVINGS, prob.rho,
        )  # fmt: skip

    saved = np.full(len(tour.seq), np.nan)
    while tour.length > prob.budget and len(tour.seq):
        for k in np.flatnonzero(np.isnan(saved)):
            saved[k] = removal(int(k))[0]
        k = int(np.argmin(prob.weights[tour.seq] / np.maximum(saved, 1e-9 * tour.length)))
        tour.poses = removal(k)[1]
        tour.seq = np.ascontiguousarray(np.delete(tour.seq, k))
        tour.length = moves.tour_length(tour.poses, prob.rho)
        saved = np.delete(saved, k)
        if reach == 0:
            refine(prob, tour)
            saved[:] = np.nan
        else:  # the disks whose removal reads a pose that moved
            saved[max(k - 2 * reach - 1, 0) : k + 2 * reach + 1] = np.nan
    if reach:
        refine(prob, tour)


def greedy_tour(prob: Problem, order: np.ndarray) -> Tour:
    """The greedy tour (module docstring) from a visiting ``order`` of disks (the polyline
    greedy's); raises InfeasibleError when even the shortest curve from start to end is longer
    than the budget."""
    shortest = empty_tour(prob).length
    if shortest > prob.budget:
        raise InfeasibleError(
            f"the shortest curve from start to end at turn radius {prob.rho:g} m is "
            f"{shortest:.1f} m, longer than V_max·T = {prob.budget:.1f} m"
        )
    order = np.asarray(order, np.int64)
    curve = grid_tour(prob, order[~prob.free[order]])
    best = None
    for reach in SHRINK_REACH:
        tour = curve.copy()
        shrink(prob, tour, reach)
        tour = grow(prob, tour)
        if best is None or _better(tour, best, prob):
            best = tour
    return best


def _better(a: Tour, b: Tour, prob: Problem) -> bool:
    wa, wb = a.weight(prob), b.weight(prob)
    return wa > wb + 1e-9 or (wa >= wb - 1e-9 and a.length < b.length * (1 - EPS_REL))


class Sampled:
    """The sampled DOPN of a problem (kernels/sampled.py): the first boundary points × headings of
    ``SAMPLES`` whose table fits, per disk; the start and end points as two more nodes (n, n + 1)
    with their headings sampled (the start's fixed when the problem fixes it)."""

    def __init__(self, prob: Problem) -> None:
        n = len(prob.centers)
        self.prob = prob
        phi_n, psi_n = Sampled.sampling(n)
        self.size = phi_n * psi_n + 1  # the last: the disk's pose in the best tour
        self.centers = np.ascontiguousarray(np.vstack([prob.centers, prob.start, prob.end]), float)
        self.radii = np.concatenate([prob.radii, [0.0, 0.0]])
        self.weights = np.concatenate([prob.weights, [0.0, 0.0]])
        phi = np.repeat(np.arange(phi_n) * 2 * np.pi / phi_n, psi_n)
        psi = np.tile(np.arange(psi_n) * 2 * np.pi / psi_n, phi_n)
        phi, psi = np.append(phi, 0.0), np.append(psi, 0.0)
        x = self.centers[:, None, 0] + self.radii[:, None] * np.cos(phi)
        y = self.centers[:, None, 1] + self.radii[:, None] * np.sin(phi)
        h = np.broadcast_to(psi, x.shape).copy()
        if math.isfinite(prob.start_heading):
            h[n] = prob.start_heading
        self.samples = np.ascontiguousarray(np.stack([x, y, h], axis=-1).reshape(-1, 3))
        m = len(self.samples)
        self.table = np.empty((m, m))
        self.done = np.zeros((n + 2, n + 2), bool)
        self.ends = (n, n + 1)

    def learn(self, tour: Tour) -> None:
        """Make each pose of ``tour`` its disk's (and its end's) last sample, so that the sampled
        tour of its sequence is at most as long as it."""
        nodes = self.nodes(tour.seq)
        self.samples[nodes * self.size + self.size - 1] = tour.poses
        moves.sampled_learn(self.table, self.done, self.samples, self.size, nodes, self.prob.rho)

    @staticmethod
    def sampling(n: int) -> tuple[int, int] | None:
        """(Boundary points, headings) per disk for n disks: the first of ``SAMPLES`` whose
        sample table stays within ``SAMPLE_TABLE_MAX`` entries, None if none does."""
        fit = [s for s in SAMPLES if ((n + 2) * (s[0] * s[1] + 1)) ** 2 <= SAMPLE_TABLE_MAX]
        return fit[0] if fit else None

    @staticmethod
    def fits(prob: Problem) -> bool:
        """Whether this problem has a sampled DOPN (``sampling``)."""
        return Sampled.sampling(len(prob.centers)) is not None

    def nodes(self, seq: np.ndarray) -> np.ndarray:
        return np.concatenate([[self.ends[0]], seq, [self.ends[1]]]).astype(np.int64)

    def grow(
        self, nodes: np.ndarray, noise_of: Callable[[int], np.ndarray], budget: float
    ) -> tuple[np.ndarray, float]:
        """Insert disks into the node sequence while one fits (``kernels.sampled.sampled_grow``)."""
        cand = _outside(self.prob, nodes[1:-1])
        nodes, length = moves.sampled_grow(
            self.table, self.done, self.samples, self.size, nodes, self.centers, self.radii,
            self.weights, cand, noise_of(len(cand)), budget, GAPS_PRICED, self.prob.rho,
        )  # fmt: skip
        return nodes, length

    def tour(self, nodes: np.ndarray) -> Tour:
        """The continuous tour of a node sequence: its sampled poses, window-refined."""
        pick, _ = moves.sampled_dp(
            self.table, self.done, self.samples, self.size, nodes, self.prob.rho
        )
        poses = np.ascontiguousarray(self.samples[nodes * self.size + pick])
        tour = Tour(np.ascontiguousarray(nodes[1:-1]), poses, 0.0)
        tour.length = moves.tour_length(poses, self.prob.rho)
        refine(self.prob, tour)
        return tour


def search(
    prob: Problem,
    start: Tour,
    *,
    seed: int = 0,
    time_limit_s: float = 5.0,
    iterations: int | None = None,
    progress: Progress | None = None,
    budget: float | None = None,
) -> tuple[Tour, dict]:
    """Iterated local search from ``start`` (module docstring): the best tour and stats."""
    budget = prob.budget if budget is None else budget
    rng = np.random.default_rng(seed)
    best = start.copy()
    t0 = time.perf_counter()
    history = [(0.0, 0, best.weight(prob), best.length)]
    sampled = Sampled(prob)
    sampled.learn(best)
    nodes = sampled.nodes(best.seq)
    _, length = moves.sampled_dp(
        sampled.table, sampled.done, sampled.samples, sampled.size, nodes, prob.rho
    )
    cur = top = (best.weight(prob), -length, nodes)
    it, stale, run = 0, 0, 1

    def noise(n: int) -> np.ndarray:
        return rng.lognormal(0.0, SIGMA, n)

    def wide(n: int) -> np.ndarray:
        return rng.lognormal(0.0, FRESH_SIGMA, n)

    while iterations is None or it < iterations:
        elapsed = time.perf_counter() - t0
        if iterations is None and elapsed >= time_limit_s:
            break
        it += 1
        nodes = cur[2]
        k = len(nodes) - 2
        if k:
            size = min(k, run + int(rng.integers(0, 1 + k // 8)))
            at = 1 + int(rng.integers(0, k - size + 1))
            if it % 2 == 0:  # the disks nearest to one of them
                c = prob.centers[nodes[1:-1]]
                near = np.argsort(np.hypot(*(c - c[at - 1]).T), kind="stable")[:size]
                nodes = np.delete(nodes, 1 + near)
            else:
                nodes = np.delete(nodes, np.s_[at : at + size])
        nodes, length = sampled.grow(nodes, noise, budget)
        trial = (prob.weights[nodes[1:-1]].sum(), -length, nodes)
        if trial[0] >= cur[0] - 1e-9:  # equal weight, any length: the walk moves sideways
            cur = trial
        if trial[:2] > top[:2]:
            top = trial
            tour = sampled.tour(nodes)
            absorb(prob, tour)
            if _better(tour, best, prob):
                best = tour
                sampled.learn(best)
                history.append((time.perf_counter() - t0, it, best.weight(prob), best.length))
            stale, run = 0, 1
        else:
            stale += 1
            if stale % (RESTART * FRESH_AFTER) == 0:
                empty = sampled.nodes(np.zeros(0, np.int64))
                fresh, length = sampled.grow(empty, wide, budget)
                cur = (prob.weights[fresh[1:-1]].sum(), -length, fresh)
                run = 1
            elif stale % RESTART == 0:
                cur = top
                run += 1
        if progress is not None:
            frac = elapsed / time_limit_s if iterations is None else it / iterations
            progress(
                min(frac, 1.0),
                f"best {best.weight(prob):g} ({len(best.seq)} disks), iteration {it}",
            )
    best = grow(prob, best, None, budget)
    history.append((time.perf_counter() - t0, it, best.weight(prob), best.length))
    return best, {"iterations": it, "seed": seed, "history": history}


# ------------------------------------------------------------------------------ the planners
def problem_of(scenario: Scenario, budget: float | None = None) -> Problem:
    """The DOPN of a scenario: its disks, weights, V_max·T (or ``budget``), ρ, start heading."""
    heading = scenario.uav.start_heading_rad
    return Problem(
        scenario.start,
        scenario.end,
        scenario.centers,
        scenario.radii,
        scenario.weights,
        scenario.uav.budget_m if budget is None else budget,
        scenario.uav.turn_radius_m,
        math.nan if heading is None else heading,
    )


def _polyline_order(scenario: Scenario, flight_time_s: float | None = None) -> np.ndarray:
    """The visiting order of the polyline greedy (ρ = 0) of the scenario, or of it with T
    replaced."""
    from mavplan.planning.fastgreedy import plan_fast_greedy

    flat = scenario.with_overrides(turn_radius_m=0.0, flight_time_s=flight_time_s)
    index = {sid: i for i, sid in enumerate(scenario.ids)}
    return np.array([index[s] for s in plan_fast_greedy(flat).waypoint_sensors if s], np.int64)


def _finish(scenario: Scenario, method: str, tour: Tour, t0: float, stats: dict) -> Plan:
    labels = [None, *(int(i) for i in tour.seq), None]
    stats = {"solver": "turning", "turn_radius_m": scenario.uav.turn_radius_m, **stats}
    return finish_dubins_plan(scenario, method, tour.poses, labels, time.perf_counter() - t0, stats)


def plan_turning_greedy(
    scenario: Scenario, *, progress: Progress | None = None, **_: object
) -> Plan:
    """Greedy for a vehicle with turn radius ρ > 0 (module docstring): the polyline greedy's
    order made a Dubins curve within V_max·T, disks taken out and put in priced in Dubins length."""
    t0 = time.perf_counter()
    tour = greedy_tour(problem_of(scenario), _polyline_order(scenario))
    if progress is not None:
        progress(1.0, f"K = {len(tour.seq)}")
    return _finish(scenario, "greedy", tour, t0, {})


def _tour_of(plan: Plan) -> Tour:
    index = {sid: i for i, sid in enumerate(plan.scenario.ids)}
    seq = np.array([index[s] for s in plan.pose_sensors[1:-1]], np.int64)
    poses = np.ascontiguousarray(plan.poses, float)
    return Tour(seq, poses, moves.tour_length(poses, plan.scenario.uav.turn_radius_m))


def plan_turning_search(
    scenario: Scenario,
    *,
    objective: str = "max-weight",
    seed: int = 0,
    time_limit_s: float = 5.0,
    iterations: int | None = None,
    progress: Progress | None = None,
    greedy: Plan | None = None,
    **_: object,
) -> Plan:
    """``search`` for ρ > 0 (module docstring), from the greedy plan (never worse than it);
    ``min-time``: the shortest curve entering every disk, T then its duration at V_max."""
    if objective not in OBJECTIVES:
        raise InputError(f"unknown objective {objective!r} (choose from {', '.join(OBJECTIVES)})")
    check_options(time_limit_s, iterations, seed)
    t0 = time.perf_counter()
    options = dict(seed=seed, time_limit_s=time_limit_s, iterations=iterations, progress=progress)
    if objective == "min-time":
        prob = problem_of(scenario, math.inf)
        start = greedy_tour(prob, _polyline_order(scenario, 1e12 / scenario.uav.v_max_m_s))
        best, stats = search(prob, start, **options) if Sampled.fits(prob) else (start, {})
        t_min_s = best.length / scenario.uav.v_max_m_s
        sc = scenario.with_overrides(flight_time_s=t_min_s) if t_min_s > 0 else scenario
        stats.update(
            objective="min-time", min_flight_time_s=t_min_s, time_limit_s=limit_stat(time_limit_s)
        )
        return _finish(sc, "search", best, t0, stats)
    if greedy is None:
        greedy = plan_turning_greedy(scenario)
    prob = problem_of(scenario)
    start = _tour_of(greedy)
    best, stats = search(prob, start, **options) if Sampled.fits(prob) else (start, {})
    stats.update(
        time_limit_s=limit_stat(time_limit_s), greedy_k=greedy.k, greedy_weight=greedy.weight
    )
    return _finish(scenario, "search", best, t0, stats)
