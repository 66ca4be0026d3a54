"""The problem the polyline searches share (search.py, cetsp.py): disks with weights and a path
budget, a tour through them with its moves (moves.py kernels), and the check of the search
options (with the fleet searches' default time limit and the stats that rerun them:
fleetsearch.py, fleetmintime.py)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mavplan.errors import InputError
from mavplan.planning import moves
from mavplan.planning.fastp4 import shortest_path_through_disks

EPS_REL = 1e-10  # moves saving less than this (relative to the length) are not made
SQUEEZE_OVER = 0.02  # a squeezed insertion may be this much of the budget too long at first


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


def check_options(time_limit_s: float, iterations: int | None, seed: int) -> None:
    """Raise InputError for a time limit that is not a positive number of seconds (no limit,
    inf, only with ``iterations``), an iteration count that is not a positive whole number, or
    a seed that is not a whole number."""
    number = isinstance(time_limit_s, int | float) and not isinstance(time_limit_s, bool)
    bounded = iterations is not None and time_limit_s == math.inf
    if not (number and (math.isfinite(time_limit_s) or bounded) and time_limit_s > 0):
        raise InputError(f"--time-limit must be a number of seconds > 0, got {time_limit_s!r}")
    if iterations is not None and (
        not isinstance(iterations, int) or isinstance(iterations, bool) or iterations < 1
    ):
        raise InputError(f"--iterations must be a whole number >= 1, got {iterations!r}")
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise InputError(f"--seed must be a whole number >= 0, got {seed!r}")


def limit_stat(time_limit_s: float) -> float | None:
    """The time limit as plan.json records it: None for none (a search bounded by iterations)."""
    return time_limit_s if math.isfinite(time_limit_s) else None


def fleet_limit_s(
    time_limit_s: float | None, iterations: int | None, seed: int, default_s: float
) -> float:
    """The seconds a fleet search may run: ``time_limit_s``; without one, no limit (inf) when
    ``iterations`` bounds it, else ``default_s``. The options checked (``check_options``)."""
    if time_limit_s is None:
        time_limit_s = math.inf if iterations is not None else default_s
    check_options(time_limit_s, iterations, seed)
    return time_limit_s


def rerun_stats(seed: int, time_limit_s: float, iterations: int | None) -> dict[str, Any]:
    """What a fleet search's stats keep of its options to rerun it: the seed, the time limit
    (None: none) and the iterations when they bounded it."""
    return {
        "seed": seed,
        "time_limit_s": limit_stat(time_limit_s),
        **({} if iterations is None else {"iterations": iterations}),
    }


OBJECTIVES = ("max-weight", "min-time")
