"""Algorithm 1 of the paper, fast: greedy insertion with compiled prices and repair.

The greedy rule is the paper's: every round adds the sensor whose addition gives the shortest
path, and the run stops when no addition fits V_max·T (or reaches d_max). What changes is how a
candidate u is priced. Instead of a TSP over C ∪ {u} and a (P4) from scratch:

1. *cheapest insertion*: u's waypoint at its best point between two consecutive path points,
   every other waypoint fixed (the exact length of a real path, an upper bound of the (P4)
   optimum of that order). The added lengths live in a candidate × segment table; a segment
   keeps its column while its two end points stay where they were, so a round recomputes only
   the columns of segments that changed (a triangle-inequality bound first, the exact best
   point only where it could be the candidate's least; bounds are made exact lazily).
2. *re-optimised price*: the ``PRICED`` candidates of least cheapest insertion are inserted on
   scratch arrays and the waypoints re-optimised by coordinate descent from the new one
   outwards; the shortest result wins the round (``choose``).

After each insertion the path is re-optimised (descent; 2-opt and Or-opt of moves.py). Descent
(each waypoint moved to its best point between its neighbours) is (P4) for the order to a
tolerance, except where two waypoints meet: the length is not differentiable there and single
moves stall, so such pairs are moved together inside both disks (``lens_point``).

When no cheapest insertion fits, the stop is checked before it is taken (``grow``): the
cheapest candidates are priced by tentative insertion with full repair, the order gets its
certified (P4) optimum (fastp4), other orders are tried (``polish``), and, up to
``CENTRE_ORDER_MAX`` sensors, candidates are priced as the reference prices them (Algorithm 2's
order over the centres). Then a rescue (one-for-one swaps that shorten the path; take one sensor
out and grow again, alone or with a candidate put in first) so that the greedy does not end a
sensor short of the reference. The final path is the certified (P4) optimum of its order.
"""

from __future__ import annotations

import copy
import itertools
import time
from collections.abc import Callable

import numpy as np

from mavplan.planning.fastp4 import lower_bound, shortest_path_through_disks
from mavplan.planning.moves import (
    choose,
    descend,
    improve,
    insert,
    path_length,
    refresh,
    remove,
    swap,
)
from mavplan.planning.order import improve as reorder
from mavplan.planning.order import open_path_order, pairwise_distances
from mavplan.planning.result import Plan, finish_plan
from mavplan.scenario import Scenario

Progress = Callable[[float, str], None]

EPS_REL = 1e-10  # moves saving less than this (relative to the length) are not made
P4_TOL = 1e-9  # the final path is the (P4) optimum of its order to this, relative, certified
PRICED = 8  # candidates of least cheapest insertion priced with re-optimisation each round
RETRY = 16  # candidates priced by tentative insertion when no cheapest insertion fits
MAX_REPAIR = 50  # rounds of 2-opt / Or-opt / descent after one insertion
CENTRE_ORDER_MAX = 200  # polish tries the reference's order (over the centres) up to this many
NEAR_REL = 0.03  # reference prices this close above the limit are made exact
DROP = 8  # sensors the rescue tries taking out to make room for more
DROP2 = 4  # ... and two of this many (small sets)
PAIR = 4  # ... and with each of this many candidates put in first (small sets)


class FastGreedy:
    """One greedy run on ``scenario``: ``step(limit)`` adds the next sensor.

    The path: points ``p[:npts]`` (start, waypoints, end) and ``seq[:npts]`` (sensor of each
    waypoint, −1 at the two ends); segment j joins points j and j + 1 and owns column
    ``slot[j]`` of the candidate × segment table of added lengths."""

    def __init__(self, scenario: Scenario) -> None:
        self.c = np.ascontiguousarray(scenario.centers, float).reshape(-1, 2)
        self.r = np.ascontiguousarray(scenario.radii, float)
        n = self.n = len(self.r)
        self.p = np.zeros((n + 2, 2))
        self.p[0], self.p[1] = scenario.start, scenario.end
        self.seq = np.full(n + 2, -1, np.int64)
        self.npts = 2
        self.slot = np.zeros(n + 1, np.int64)
        self.free = np.arange(n + 1, dtype=np.int64)[::-1].copy()
        self.nfree = n + 1
        self.table = np.full((n, n + 1), np.inf)
        self.exact = np.zeros((n, n + 1), np.bool_)
        self.best = np.full(n, np.inf)
        self.arg = np.full(n, -1, np.int64)
        self.inside = np.zeros(n, np.bool_)
        self.counts = {"tentative": 0, "p4_resets": 0, "swaps": 0, "rescued": 0}
        self.certified = True  # the waypoints are the certified (P4) optimum of the order
        self.progress: Callable[[FastGreedy], None] | None = None  # told after each insertion
        # (P4) optima by order (sensor indices as bytes), shared by the copies of a rescue
        self.solved: dict[bytes, tuple[np.ndarray, float]] = {}
        self._refresh(np.zeros((0, 2)), np.zeros(0, np.int64), 0, np.zeros(0, np.int64))

    @property
    def m(self) -> int:
        return self.npts - 2

    @property
    def order(self) -> np.ndarray:
        return self.seq[1 : self.npts - 1]

    @property
    def length(self) -> float:
        return float(path_length(self.p[: self.npts]))

    def eps(self) -> float:
        return EPS_REL * max(self.length, 1.0)

    def _snapshot(self) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
        n = self.npts
        return self.p[:n].copy(), self.seq[:n].copy(), n, self.slot[: n - 1].copy()

    def _at(self, snapshot: tuple[np.ndarray, np.ndarray, int, np.ndarray]) -> bool:
        """True if the path is the one of ``snapshot``, point for point."""
        p, seq, npts, _slot = snapshot
        return (
            self.npts == npts
            and np.array_equal(self.p[:npts], p)
            and np.array_equal(self.seq[:npts], seq)
        )

    def _refresh(self, oldp, oldseq, oldnpts, oldslot) -> None:
        self.certified = False
        todo = np.flatnonzero(~self.inside)
        self.nfree = refresh(
            self.p, self.seq, self.npts, oldp, oldseq, oldnpts, oldslot, self.slot, self.free,
            self.nfree, self.table, self.exact, self.best, self.arg, todo, self.c, self.r,
        )  # fmt: skip

    def _position(self, u: int) -> int:
        """The segment holding u's cheapest insertion."""
        return int(np.flatnonzero(self.slot[: self.npts - 1] == self.arg[u])[0])

    def _add(self, u: int, j: int) -> None:
        """Insert u into segment j, re-optimise, and carry the table over."""
        old = self._snapshot()
        insert(self.p, self.seq, self.npts, u, j, self.c, self.r)
        self.npts += 1
        self.inside[u] = True
        improve(self.p, self.seq, self.npts, self.c, self.r, j, j + 2, self.eps(), MAX_REPAIR)
        self._refresh(*old)
        if self.progress is not None:
            self.progress(self)

    def step(self, limit: float) -> bool:
        """Add the candidate of ``choose`` (the greedy rule, priced with re-optimisation);
        False if none gives a path below ``limit``."""
        tp, ts = np.empty_like(self.p), np.empty_like(self.seq)
        u, j = choose(
            self.p, self.seq, self.npts, self.slot, self.best, self.arg, self.inside, self.c,
            self.r, limit, self.eps(), PRICED, tp, ts,
        )  # fmt: skip
        if u < 0:
            return False
        self._add(int(u), int(j))
        return True

    def cheapest(self, count: int) -> np.ndarray:
        """The ``count`` candidates of least cheapest insertion (ties: lowest index)."""
        cand = np.flatnonzero(~self.inside)
        return cand[np.lexsort((cand, self.best[cand]))][:count]

    def tentative(self, limit: float, cand: np.ndarray) -> bool:
        """Run when no cheapest insertion fits: the candidates ``cand`` are each inserted on
        a copy and re-optimised (descent, 2-opt, Or-opt); the one giving the shortest path, if
        any is below ``limit``, is adopted. True if one was."""
        best_len, best_trial = limit, None
        for u in cand:
            self.counts["tentative"] += 1
            p, seq = self.p.copy(), self.seq.copy()
            j = self._position(int(u))
            insert(p, seq, self.npts, int(u), j, self.c, self.r)
            improve(p, seq, self.npts + 1, self.c, self.r, j, j + 2, self.eps(), MAX_REPAIR)
            length = float(path_length(p[: self.npts + 1]))
            if length < best_len:
                best_len, best_trial = length, (int(u), p, seq)
        if best_trial is None:
            return False
        u, p, seq = best_trial
        self._adopt(p, seq, self.npts + 1, u)
        return True

    def _adopt(self, p: np.ndarray, seq: np.ndarray, npts: int, added: int = -1) -> None:
        old = self._snapshot()
        self.p, self.seq, self.npts = p, seq, npts
        if added >= 0:
            self.inside[added] = True
        self._refresh(*old)

    def exact_p4(self) -> bool:
        """Replace the waypoints by the certified (P4) optimum of the order; True if that
        shortened the path by more than the tolerance of the moves."""
        order = self.order
        if self.certified or len(order) == 0:
            return False
        before = self.length
        q, length = self.p4(order)
        if length < before:
            p = self.p.copy()
            p[1 : self.npts - 1] = q
            self._adopt(p, self.seq.copy(), self.npts)
            self.counts["p4_resets"] += 1
        self.certified = True  # ours is shorter than a certified path, or is that path
        return before - length > self.eps()

    def p4(self, order: np.ndarray) -> tuple[np.ndarray, float]:
        """The certified (P4) optimum from the start through the disks of ``order`` to the end:
        waypoints and length (m), solved once per order."""
        key = order.tobytes()
        if key not in self.solved:
            # no warm start: descent leaves the waypoints at a coordinate-wise optimum, where
            # the warm refinement cannot close the certificate; Clarabel goes straight there
            self.solved[key] = shortest_path_through_disks(
                self.p[0], self.p[self.npts - 1], self.c[order], self.r[order], tol=P4_TOL
            )
        return self.solved[key]

    def copy(self) -> FastGreedy:
        """A copy to try changes on: its own path, table and counts; the same solved (P4)."""
        twin = copy.copy(self)
        for name, value in vars(self).items():
            if isinstance(value, np.ndarray):
                setattr(twin, name, value.copy())
        twin.counts = dict(self.counts)
        return twin

    def exchange(self) -> bool:
        """Swap one sensor of the path for a candidate where that makes the path shorter
        (moves.swap with equal weights); True if one was made."""
        cand = np.flatnonzero(~self.inside)
        if len(cand) == 0 or self.m == 0:
            return False
        pv, sv = self.p[: self.npts], self.seq[: self.npts]
        ones = np.ones(self.n)
        v, k, g, x, y = swap(pv, sv, self.c, self.r, ones, cand, self.length)
        if v < 0:
            return False
        before = self.length
        p, seq = self.p.copy(), self.seq.copy()
        out = int(seq[v])
        u = int(cand[k])
        # remove v, then put u into gap g of the old indexing (g == v − 1: the merged gap)
        keep = np.r_[0:v, v + 1 : self.npts]
        pts, ids = p[keep], seq[keep]
        at = g + 1 if g < v else g
        pts = np.insert(pts, at, (x, y), axis=0)
        ids = np.insert(ids, at, u)
        npts = self.npts
        p[:npts], seq[:npts] = pts, ids
        improve(p, seq, npts, self.c, self.r, 1, npts - 2, self.eps(), MAX_REPAIR)
        if path_length(p[:npts]) >= before - self.eps():
            return False
        old = self._snapshot()
        self.p, self.seq = p, seq
        self.inside[u] = True
        self._forget(out)
        self._refresh(*old)
        self.counts["swaps"] += 1
        return True

    def _reordered(self, orders: list[np.ndarray]) -> tuple[float, np.ndarray, np.ndarray]:
        """The shortest of the paths through these orders (waypoints from the centres,
        re-optimised): (length, points, sensors)."""
        best = (np.inf, self.p, self.seq)
        for order in orders:
            n = len(order) + 2
            p, s = np.zeros_like(self.p), np.full_like(self.seq, -1)
            p[0], p[n - 1] = self.p[0], self.p[self.npts - 1]
            s[1 : n - 1] = order
            p[1 : n - 1] = self.c[order]
            improve(p, s, n, self.c, self.r, 1, n - 2, self.eps(), MAX_REPAIR)
            length = float(path_length(p[:n]))
            if length < best[0]:
                best = (length, p, s)
        return best

    def _centre_order(self, seq: np.ndarray) -> np.ndarray:
        """The reference's Algorithm 2 order of these sensors (open path over the centres)."""
        return seq[open_path_order(self.p[0], self.p[self.npts - 1], self.c[seq])]

    def polish(self) -> bool:
        """Other orders of the same sensors, each re-optimised: the open-path heuristic of
        order.py over the current waypoints and, up to ``CENTRE_ORDER_MAX`` sensors, over the
        disk centres (the reference's Algorithm 2 order). True if one was shorter."""
        if self.m < 3 or self.inside.all():  # nothing left to make room for
            return False
        n, seq = self.npts, self.order.copy()
        route = reorder(pairwise_distances(self.p[:n]), np.arange(n))[1:-1] - 1
        orders = [seq[route]]
        if self.m <= CENTRE_ORDER_MAX:
            orders.append(self._centre_order(seq))
        length, p, s = self._reordered(orders)
        if not length < self.length - self.eps():
            return False
        self._adopt(p, s, n)
        return True

    def reference_prices(self, limit: float, count: int) -> bool:
        """Run when nothing fits, up to ``CENTRE_ORDER_MAX`` sensors: the ``count`` cheapest
        candidates priced as the reference does, the Algorithm 2 order of C ∪ {u} over the
        centres with its (P4): by descent from the centres, and exactly when that is within
        ``NEAR_REL`` above the limit and could be the shortest yet. The shortest below
        ``limit`` is adopted. True if one was."""
        if self.inside.all() or self.m >= CENTRE_ORDER_MAX:
            return False
        n, ends = self.npts + 1, self.p[[0, self.npts - 1]]
        best = (limit, None, None, -1)
        for u in self.cheapest(count):
            order = self._centre_order(np.append(self.order, u))
            cs, rs = self.c[order], self.r[order]
            p, s = np.zeros_like(self.p), np.full_like(self.seq, -1)
            p[0], p[n - 1], p[1 : n - 1], s[1 : n - 1] = ends[0], ends[1], cs, order
            descend(p, s, n, self.c, self.r, 1, n - 2, self.eps(), 50 * n)
            length = float(path_length(p[:n]))
            # not solved where the dual bound at these directions shows it cannot win (a
            # margin of P4_TOL for the rounding of either)
            if best[0] <= length < limit * (1 + NEAR_REL) and lower_bound(
                *ends, cs, rs, p[1 : n - 1]
            ) <= best[0] * (1 + P4_TOL):
                q, exact = self.p4(order)
                if exact < length:
                    p[1 : n - 1], length = q, exact
            if length < best[0]:
                best = (length, p, s, int(u))
        if best[1] is None:
            return False
        self._adopt(best[1], best[2], n, best[3])
        return True

    def rescue(self, limit: float) -> bool:
        """Run when nothing fits: on a copy, take out one of the ``DROP`` sensors whose
        removal saves most (up to ``CENTRE_ORDER_MAX`` sensors, also two of the first
        ``DROP2``), ban them, and grow again (``regrow``); up to ``CENTRE_ORDER_MAX`` sensors,
        also with each of the ``PAIR`` cheapest candidates put in first (a greedy step misses
        two that fit only together). The first copy holding more sensors than now is adopted.
        True if one was. Trials that would repeat an earlier one are not run: none when the
        plain regrow cannot put in its first sensor (nor can any of them), nor one whose first
        sensor leaves the path where the plain regrow's left it (it would fail the same way)."""
        if self.inside.all() or self.m == 0:
            return False
        n, p = self.npts, self.p
        saving = (
            np.hypot(*(p[1 : n - 1] - p[: n - 2]).T)
            + np.hypot(*(p[2:n] - p[1 : n - 1]).T)
            - np.hypot(*(p[2:n] - p[: n - 2]).T)
        )
        dearest = self.seq[np.argsort(-saving, kind="stable") + 1]
        small = self.m <= CENTRE_ORDER_MAX
        outs = [[int(u)] for u in dearest[:DROP]]
        if small:
            outs += [[int(a), int(b)] for a, b in itertools.combinations(dearest[:DROP2], 2)]
        for out in outs:
            base = self.copy()
            for u in out:
                base.drop(int(np.flatnonzero(base.seq[: base.npts] == u)[0]))
            base.inside[out] = True  # banned from the refill: they would come straight back
            for first in [-1, *(base.cheapest(PAIR) if small else [])]:
                trial = base.copy()
                if first < 0:
                    # every trial of this out starts with one of these insertions
                    if not (trial.step(limit) or trial.tentative(limit, base.cheapest(PAIR))):
                        break
                    started = trial._snapshot()
                elif not trial.tentative(limit, np.array([first])) or trial._at(started):
                    continue  # none fits, or where the first trial was: it would fail again
                trial.regrow(limit, self.m + 1)
                if trial.m > self.m:
                    for u in out:
                        trial.release(u)
                    trial.counts["rescued"] += 1
                    self.__dict__.update(trial.__dict__)
                    return True
        return False

    def drop(self, v: int) -> int:
        """Take the sensor at path point v out (a candidate again), re-optimise; returns it."""
        old = self._snapshot()
        u = int(self.seq[v])
        remove(self.p, self.seq, self.npts, v)
        self.npts -= 1
        improve(self.p, self.seq, self.npts, self.c, self.r, v - 1, v, self.eps(), MAX_REPAIR)
        self._forget(u)
        self._refresh(*old)
        return u

    def release(self, u: int) -> None:
        """Make u, outside the path, a candidate again (after a ban)."""
        self._forget(u)
        self._refresh(*self._snapshot())

    def _forget(self, u: int) -> None:
        """u is a candidate whose row is stale: every entry becomes a (trivial) bound, made
        exact lazily by the next refresh."""
        self.inside[u] = False
        self.table[u], self.exact[u], self.arg[u] = -np.inf, False, -1

    def grow(self, limit: float, count: int = RETRY) -> None:
        """``steps``, then ``unstick``, for the ``count`` cheapest candidates: until nothing
        fits."""
        self.steps(limit, count)
        self.unstick(limit, count)

    def steps(self, limit: float, count: int) -> None:
        """Greedy steps and, when one finds nothing, re-priced steps for the ``count``
        cheapest candidates, until neither adds a sensor."""
        while self.step(limit) or self.tentative(limit, self.cheapest(count)):
            pass

    def unstick(self, limit: float, count: int) -> None:
        """Run when ``steps`` found nothing: an exact (P4) reset, other orders and the
        reference's prices, each only when the previous found nothing, and ``steps`` again
        after any that changed the path."""
        while self.exact_p4() or self.polish() or self.reference_prices(limit, count):
            self.steps(limit, count)

    def regrow(self, limit: float, need: int) -> None:
        """``grow`` for a rescue trial, which counts only if it reaches ``need`` sensors:
        ``steps`` for the ``PAIR`` cheapest, then ``unstick`` once it is one short."""
        self.steps(limit, PAIR)
        if self.m == need - 1:
            self.unstick(limit, PAIR)


def d_max(scenario: Scenario) -> float:
    """Algorithm 1's d_max: from the start through every sensor in index order to the end, m."""
    pts = np.vstack((scenario.start, scenario.centers, scenario.end))
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


def plan_fast_greedy(scenario: Scenario, *, progress: Progress | None = None, **_: object) -> Plan:
    """Algorithm 1 with cheapest-insertion prices, re-optimisation and repair (module doc)."""
    t0 = time.perf_counter()
    g = FastGreedy(scenario)
    budget = scenario.uav.budget_m
    if progress is not None:
        g.progress = lambda s: progress(min(s.length / budget, 1.0), f"|C| = {s.m}")
    # line 8: accept d0 <= V_max·T and d0 < d_min (d_max at the start of every round)
    limit = min(float(np.nextafter(budget, np.inf)), d_max(scenario))
    g.grow(limit)
    while g.exchange() or g.rescue(limit):
        g.grow(limit)
    if not g.certified:
        g.exact_p4()
    order = g.order.copy()
    path = g.p[: g.npts].copy()
    stats = {
        "solver": "fast",
        "working_set": g.m,
        "p4_length_m": g.length,
        # certified by fastp4: the path is within this of its order's (P4) optimum
        "gap_bound_m": P4_TOL * g.length,
        **g.counts,
    }
    labels = [None, *(int(i) for i in order), None]
    return finish_plan(scenario, "greedy", path, labels, time.perf_counter() - t0, stats)
