"""``--method search``: iterated local search for the orienteering problem with neighbourhoods.

The state is a visiting sequence of disks with one waypoint in each. Every disk the path enters
is in the sequence (a disk crossed on the way gets a waypoint on the crossing segment, at no
extra length), so re-optimising the waypoints never loses a collected sensor.

One iteration (after Vansteenwegen et al.'s ILS for the orienteering problem, with continuous
waypoints as in Penicka et al.'s VNS for the OP with neighbourhoods):

1. *shake*: remove a run of consecutive disks (random start, length growing while no iteration
   improves, reset on improvement);
2. *local search* until nothing changes: shorten (2-opt, Or-opt with the moved disk's waypoint
   re-optimised between its new neighbours, Gauss–Seidel touring sweeps), take in the disks the
   path now crosses, then insert the unvisited disk with the best weight per added length whose
   insertion still fits the budget; then exchange a visited disk for an outside one (swap);
   then *squeeze*: insert the best disk that is up to 2 % of the budget too long with its
   neighbours fixed, shorten the whole path, and keep it if it now fits; last the same for the
   exchange that gains the most weight (a squeezed swap);
3. keep the best (collected weight, then length); every new best is polished with the exact
   (P4) solution of its order and searched again; after a number of non-improving iterations
   the walk goes back to the best, and the time after that restarts from a random
   construction (insertion with a wide log-normal factor on each score) instead.

Every score with neighbours held fixed is the exact length of a real path, hence an upper
bound of the (P4) optimum of the same order: an accepted move is always within budget (a
squeezed path is measured after its re-optimisation).
Decisions depend only on the seed and the iteration count; the time limit only stops the
loop, so a run that stopped after n iterations is reproduced exactly by ``iterations=n``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import numpy as np

from mavplan.errors import InputError
from mavplan.planning import moves
from mavplan.planning.fastp4 import shortest_path_through_disks
from mavplan.planning.result import Plan, finish_plan
from mavplan.scenario import Scenario

Progress = Callable[[float, str], None]

EPS_REL = 1e-10
DEFAULT_TIME_LIMIT_S = 5.0
SIGMA = 0.3
RESTART = 30  # non-improving iterations before the walk leaves its current tour
RESTART_SIGMA = 1.0
SQUEEZE_OVER = 0.02


class Problem:
    """An orienteering problem with disk neighbourhoods, in metres."""

    def __init__(self, start, end, centers, radii, weights, budget: float) -> None:
        self.start = np.asarray(start, float).reshape(2)
        self.end = np.asarray(end, float).reshape(2)
        self.centers = np.ascontiguousarray(np.asarray(centers, float).reshape(-1, 2))
        self.radii = np.ascontiguousarray(np.asarray(radii, float).reshape(-1))
        self.weights = np.ascontiguousarray(np.asarray(weights, float).reshape(-1))
        self.budget = float(budget)
        # the kernels accumulate lengths; keep a hair of slack for their rounding
        self.inner_budget = self.budget * (1 - 1e-9)
        detour = np.array(
            [
                moves.best_point(*self.start, *self.end, *c, r)[2]
                for c, r in zip(self.centers, self.radii, strict=True)
            ]
        )
        self.reachable = np.flatnonzero(detour <= self.inner_budget)

    @property
    def n(self) -> int:
        return len(self.centers)


class Tour:
    """A path start → waypoints → end with ``seq`` naming each waypoint's disk (−1 at the ends)."""

    def __init__(self, prob: Problem, path: np.ndarray, seq: np.ndarray) -> None:
        self.prob = prob
        self.path = np.ascontiguousarray(path, float)
        self.seq = np.ascontiguousarray(seq, np.int64)
        self.length = moves.path_length(self.path)

    @classmethod
    def from_order(cls, prob: Problem, order) -> Tour:
        """The tour through the disks ``order`` with waypoints at their centres, re-optimised."""
        order = np.asarray(order, np.int64).reshape(-1)
        path = np.vstack((prob.start, prob.centers[order], prob.end))
        tour = cls(prob, path, np.concatenate(([-1], order, [-1])))
        tour.exact_p4()
        return tour

    def copy(self) -> Tour:
        return Tour(self.prob, self.path.copy(), self.seq.copy())

    @property
    def order(self) -> np.ndarray:
        return self.seq[1:-1]

    @property
    def value(self) -> float:
        return float(self.prob.weights[self.order].sum())

    def key(self) -> tuple[float, float]:
        """Ordering of solutions: more weight, then shorter."""
        return (round(self.value, 9), -round(self.length, 9))

    def _refresh(self) -> None:
        self.length = moves.path_length(self.path)

    def outside(self) -> np.ndarray:
        """Reachable disks not in the sequence."""
        reach = self.prob.reachable
        return reach[~np.isin(reach, self.order)]

    # ------------------------------------------------------------------ moves
    def exact_p4(self) -> None:
        """Replace the waypoints by the exact (P4) optimum for the order if that is shorter."""
        if len(self.order) == 0:
            return
        p = self.prob
        pts, _length = shortest_path_through_disks(
            p.start, p.end, p.centers[self.order], p.radii[self.order], x0=self.path[1:-1]
        )
        path = np.vstack((p.start, pts, p.end))
        if moves.path_length(path) < self.length:
            self.path = np.ascontiguousarray(path)
            self._refresh()

    def shorten(self) -> None:
        """2-opt, Or-opt and touring sweeps until none saves length."""
        p = self.prob
        eps = EPS_REL * max(1.0, self.length)
        for _ in range(20):
            saved = moves.two_opt(self.path, self.seq, eps)
            saved += moves.or_opt(self.path, self.seq, p.centers, p.radii, eps)
            saved += moves.touring(self.path, self.seq, p.centers, p.radii, 1e-9, 50)
            if saved <= eps:
                break
        self._refresh()

    def take_crossed(self) -> None:
        """Put every disk the path enters into the sequence."""
        out = self.outside()
        if len(out):
            p = self.prob
            self.path, self.seq, _ = moves.insert_crossed(
                self.path, self.seq, p.centers, p.radii, out
            )
            self._refresh()

    def fill(self, rng: np.random.Generator | None = None, sigma: float = 0.0) -> bool:
        """Insert disks by best weight per added length while they fit; True if any did.
        With ``rng``, each candidate's score is scaled by a log-normal factor of spread sigma."""
        out = self.outside()
        if len(out) == 0:
            return False
        p = self.prob
        noise = np.ones(len(out)) if rng is None else np.exp(sigma * rng.standard_normal(len(out)))
        self.path, self.seq, taken = moves.fill(
            self.path, self.seq, p.centers, p.radii, p.weights, out, p.inner_budget, 1.0, noise
        )
        self._refresh()
        return bool(taken.any())

    def swap(self, over: float = 0.0) -> bool:
        """Exchange a sequence disk for an outside one: the best exchange that gains weight, or
        keeps it and shortens the path, within the budget with the neighbours held fixed.
        With ``over`` > 0, the exchange that gains the most weight at most ``over`` of the
        budget too long instead, kept only if the whole path shortened then fits."""
        out = self.outside()
        if len(out) == 0 or len(self.order) == 0:
            return False
        p = self.prob
        limit = p.inner_budget + over * p.budget
        v, k, g, x, y = moves.swap(self.path, self.seq, p.centers, p.radii, p.weights, out, limit)
        if v < 0:
            return False
        path = np.delete(self.path, v, axis=0)
        seq = np.delete(self.seq, v)
        at = g + 1 if g < v else g  # gap g of the old path, in the path without v
        trial = Tour(p, np.insert(path, at, (x, y), axis=0), np.insert(seq, at, out[k]))
        if over:
            return self._adopt_if_fits(trial)
        self.path, self.seq, self.length = trial.path, trial.seq, trial.length
        return True

    def _adopt_if_fits(self, trial: Tour) -> bool:
        """Shorten ``trial`` and take it over if it then fits the budget."""
        trial.shorten()
        if trial.length > self.prob.inner_budget:
            return False
        self.path, self.seq, self.length = trial.path, trial.seq, trial.length
        return True

    def squeeze(self) -> bool:
        """Insert the disk of best weight per added length among those that do not fit with
        their neighbours fixed (at most SQUEEZE_OVER of the budget too long), then shorten the
        whole path; keep it, and return True, if it now fits."""
        out = self.outside()
        if len(out) == 0:
            return False
        p = self.prob
        gap, xs, ys, added = moves.cheapest_gaps(self.path, p.centers, p.radii, out)
        excess = self.length + added - p.inner_budget
        fits = (excess > 0) & (excess <= SQUEEZE_OVER * p.budget)
        if not fits.any():
            return False
        k = int(np.argmax(np.where(fits, p.weights[out] / np.maximum(added, 1e-12), -np.inf)))
        at = gap[k] + 1
        path = np.insert(self.path, at, (xs[k], ys[k]), axis=0)
        return self._adopt_if_fits(Tour(p, path, np.insert(self.seq, at, out[k])))

    def remove_run(self, start: int, count: int) -> None:
        """Drop ``count`` consecutive disks of the sequence from position ``start`` (cyclic)."""
        k = len(self.order)
        if k == 0:
            return
        drop = 1 + (start + np.arange(min(count, k))) % k
        keep = np.ones(len(self.seq), bool)
        keep[drop] = False
        self.path = np.ascontiguousarray(self.path[keep])
        self.seq = np.ascontiguousarray(self.seq[keep])
        self._refresh()


def local_search(tour: Tour, rng: np.random.Generator | None = None, sigma: float = 0.0) -> None:
    """Shorten, take in crossed disks and fill, until no insertion fits."""
    for _ in range(1000):
        tour.shorten()
        tour.take_crossed()
        if not (tour.fill(rng, sigma) or tour.swap() or tour.squeeze() or tour.swap(SQUEEZE_OVER)):
            break


def search(
    prob: Problem,
    seeds: list,
    *,
    seed: int = 0,
    time_limit_s: float = 5.0,
    iterations: int | None = None,
    progress: Progress | None = None,
) -> tuple[Tour, dict]:
    """Iterated local search from the given feasible visiting orders (disk index arrays).

    Stops after ``iterations`` iterations or ``time_limit_s`` seconds of them (counted from the
    first, after the seeds' local search), whichever comes first. Returns the best tour found
    (never worse than the best seed) and statistics; history times are from the call, seconds.
    """
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    starts = [Tour.from_order(prob, s) for s in seeds]
    starts = [s for s in starts if s.length <= prob.budget]
    grown = [s.copy() for s in starts]
    grown.append(Tour.from_order(prob, []))
    for s in grown:
        local_search(s)
    best = max(starts + grown, key=Tour.key).copy()
    history = [[round(time.perf_counter() - t0, 4), 0, best.value]]
    current = best.copy()
    run, stall, it = 1, 0, 0
    started = time.perf_counter()
    while iterations is None or it < iterations:
        elapsed = time.perf_counter() - started
        if elapsed >= time_limit_s:
            break
        it += 1
        k = len(current.order)
        if k:
            current.remove_run(int(rng.integers(k)), run)
        local_search(current, rng, SIGMA)
        if current.key() > best.key():
            current.exact_p4()
            local_search(current)
            if current.value > best.value:
                history.append([round(time.perf_counter() - t0, 4), it, current.value])
            best = current.copy()
            run, stall = 1, 0
        else:
            stall += 1
            run = run + 1 if run < max(1, len(current.order) // 3) else 1
            if stall % RESTART == 0:
                # alternately intensify around the best and restart from a random construction
                if (stall // RESTART) % 2:
                    current = best.copy()
                else:
                    current = Tour.from_order(prob, [])
                    local_search(current, rng, RESTART_SIGMA)
        if progress is not None:
            frac = elapsed / time_limit_s
            if iterations is not None:
                frac = max(frac, it / iterations)
            progress(frac, f"best {best.value:.6g} ({len(best.order)} nodes), iteration {it}")
    stats = {"iterations": it, "seed": seed, "history": history}
    return best, stats


def problem_of(scenario: Scenario) -> Problem:
    """The search problem of a scenario: its disks, weights and path budget V_max·T."""
    return Problem(
        scenario.start,
        scenario.end,
        scenario.centers,
        scenario.radii,
        scenario.weights,
        scenario.uav.budget_m,
    )


def check_options(time_limit_s: float, iterations: int | None, seed: int) -> None:
    """Raise InputError for a time limit that is not a positive number of seconds, an iteration
    count that is not a positive whole number, or a seed that is not a whole number."""
    number = isinstance(time_limit_s, int | float) and not isinstance(time_limit_s, bool)
    if not (number and math.isfinite(time_limit_s) and time_limit_s > 0):
        raise InputError(f"--time-limit must be a number of seconds > 0, got {time_limit_s!r}")
    if iterations is not None and (
        not isinstance(iterations, int) or isinstance(iterations, bool) or iterations < 1
    ):
        raise InputError(f"--iterations must be a whole number >= 1, got {iterations!r}")
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise InputError(f"--seed must be a whole number >= 0, got {seed!r}")


OBJECTIVES = ("max-weight", "min-time")


def plan_search(
    scenario: Scenario,
    *,
    objective: str = "max-weight",
    seed: int = 0,
    time_limit_s: float = DEFAULT_TIME_LIMIT_S,
    iterations: int | None = None,
    progress: Progress | None = None,
    greedy: Plan | None = None,
    warm_start: Sequence[Plan] = (),
    **_: object,
) -> Plan:
    """``max-weight``: maximise the collected weight within V_max·T by iterated local search,
    seeded with the paper's greedy plan (so never worse than it; see the module docstring).
    ``min-time``: the shortest flight entering every disk (cetsp.py); T is then its duration.
    The search stops after ``iterations`` or ``time_limit_s`` seconds of iterations (after the
    greedy seed), whichever is first.

    ``greedy`` is the greedy plan of this scenario when the caller has it already;
    ``warm_start`` plans (of the same sensors, e.g. for a shorter T) seed the search as well,
    each one whose visiting order fits this budget."""
    from mavplan.planning import plan

    if objective not in OBJECTIVES:
        raise InputError(f"unknown objective {objective!r} (choose from {', '.join(OBJECTIVES)})")
    check_options(time_limit_s, iterations, seed)
    if objective == "min-time":
        from mavplan.planning.cetsp import plan_min_time

        return plan_min_time(
            scenario, seed=seed, time_limit_s=time_limit_s, iterations=iterations, progress=progress
        )
    t0 = time.perf_counter()
    if greedy is None:
        greedy = plan(scenario, "greedy", solver="fast")
    index = {sid: i for i, sid in enumerate(scenario.ids)}
    seeds = [
        np.array([index[s] for s in p.waypoint_sensors if s is not None], int)
        for p in (greedy, *warm_start)
    ]
    prob = problem_of(scenario)

    def report(frac: float, text: str) -> None:
        if progress is not None:
            progress(frac, text)

    best, stats = search(
        prob,
        seeds,
        seed=seed,
        time_limit_s=time_limit_s,
        iterations=iterations,
        progress=report,
    )
    stats.update(
        time_limit_s=time_limit_s,
        greedy_k=greedy.k,
        greedy_weight=greedy.weight,
    )
    labels = [None, *(int(i) for i in best.order), None]
    found = finish_plan(scenario, "search", best.path, labels, time.perf_counter() - t0, stats)
    if (found.weight, -found.length_m) < (greedy.weight, -greedy.length_m):
        # the referee's count can only differ from the search's at the tolerance: keep greedy's
        labels = [None if s is None else index[s] for s in greedy.waypoint_sensors]
        stats["kept_greedy"] = True
        found = finish_plan(
            scenario, "search", greedy.waypoints_m, labels, time.perf_counter() - t0, stats
        )
    return found
