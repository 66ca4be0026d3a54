"""The fast greedy's state (fastgreedy.py): a path through disks with the candidate × segment
table of cheapest insertions, and the moves on it that keep the table current: the greedy step
priced with re-optimisation, tentative insertion with full repair, one-for-one exchange, removal,
and the certified (P4) optimum of the order."""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Self

import numpy as np

from mavplan.planning.fastp4 import shortest_path_through_disks
from mavplan.planning.moves import (
    choose,
    improve,
    insert,
    path_length,
    refresh,
    remove,
    swap,
)
from mavplan.scenario import Scenario

EPS_REL = 1e-10  # moves saving less than this (relative to the length) are not made
P4_TOL = 1e-9  # the final path is the (P4) optimum of its order to this, relative, certified
PRICED = 8  # candidates of least cheapest insertion priced with re-optimisation each round
MAX_REPAIR = 50  # rounds of 2-opt / Or-opt / descent after one insertion
COLUMNS = 32  # columns the table starts with (one per segment), doubled when the path needs more


class PricedPath:
    """A path on ``scenario`` and the prices of inserting each candidate into it.

    The path: points ``p[:npts]`` (start, waypoints, end) and ``seq[:npts]`` (sensor of each
    waypoint, −1 at the two ends); segment j joins points j and j + 1 and owns column
    ``slot[j]`` of the candidate × segment table of added lengths. The table has a column per
    segment up to the most the path has had (``_room``), not one per possible segment: the
    copies a rescue makes copy what is in use."""

    def __init__(self, scenario: Scenario) -> None:
        self.c = np.ascontiguousarray(scenario.centers, float).reshape(-1, 2)
        self.r = np.ascontiguousarray(scenario.radii, float)
        n = self.n = len(self.r)
        self.p = np.zeros((n + 2, 2))
        self.p[0], self.p[1] = scenario.start, scenario.end
        self.seq = np.full(n + 2, -1, np.int64)
        self.npts = 2
        self.slot = np.zeros(n + 1, np.int64)
        cols = min(COLUMNS, n + 1)
        self.free = np.arange(cols, dtype=np.int64)[::-1].copy()
        self.nfree = cols
        self.table = np.full((n, cols), np.inf)
        self.exact = np.zeros((n, cols), np.bool_)
        self.best = np.full(n, np.inf)
        self.arg = np.full(n, -1, np.int64)
        self.inside = np.zeros(n, np.bool_)
        self.counts = {"tentative": 0, "p4_resets": 0, "swaps": 0, "rescued": 0}
        self.certified = True  # the waypoints are the certified (P4) optimum of the order
        self.progress: Callable[[PricedPath], None] | None = None  # told after each insertion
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

    def _room(self, segments: int) -> None:
        """At least ``segments`` columns in the table: the new ones taken from the free stack
        after every free old one, so each segment gets the column it would in a full table."""
        cols = self.table.shape[1]
        if segments <= cols:
            return
        more = min(max(2 * cols, segments), self.n + 1) - cols
        self.table = np.hstack([self.table, np.full((self.n, more), np.inf)])
        self.exact = np.hstack([self.exact, np.zeros((self.n, more), np.bool_)])
        new = np.arange(cols + more - 1, cols - 1, -1, dtype=np.int64)
        self.free = np.concatenate(
            [new, self.free[: self.nfree], np.zeros(cols - self.nfree, np.int64)]
        )
        self.nfree += more

    def _refresh(self, oldp, oldseq, oldnpts, oldslot) -> None:
        self.certified = False
        self._room(self.npts - 1)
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

    def copy(self) -> Self:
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
