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

import itertools
import time
from collections.abc import Callable

import numpy as np

from mavplan.planning.fastp4 import lower_bound
from mavplan.planning.moves import descend, improve, path_length
from mavplan.planning.order import improve as reorder
from mavplan.planning.order import open_path_order, pairwise_distances
from mavplan.planning.pricedpath import MAX_REPAIR, P4_TOL, PricedPath
from mavplan.planning.result import Plan, finish_plan
from mavplan.scenario import Scenario

Progress = Callable[[float, str], None]

RETRY = 16  # candidates priced by tentative insertion when no cheapest insertion fits
CENTRE_ORDER_MAX = 200  # polish tries the reference's order (over the centres) up to this many
NEAR_REL = 0.03  # reference prices this close above the limit are made exact
DROP = 8  # sensors the rescue tries taking out to make room for more
DROP2 = 4  # ... and two of this many (small sets)
PAIR = 4  # ... and with each of this many candidates put in first (small sets)


class FastGreedy(PricedPath):
    """One greedy run on ``scenario`` (module docstring): ``grow(limit)`` adds sensors while one
    fits; ``polish``, ``reference_prices`` and ``rescue`` are its ways out when none does."""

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

    def rescue(self, limit: float, wide: bool = True) -> bool:
        """Run when nothing fits: on a copy, take out one of the ``DROP`` sensors whose
        removal saves most (``wide`` and up to ``CENTRE_ORDER_MAX`` sensors, also two of the
        first ``DROP2``), ban them, and grow again (``regrow``); ``wide`` and up to
        ``CENTRE_ORDER_MAX`` sensors, also with each of the ``PAIR`` cheapest candidates put in
        first (a greedy step misses two that fit only together). The first copy holding more
        sensors than now is adopted. True if one was. Trials that would repeat an earlier one
        are not run: none when the plain regrow cannot put in its first sensor (nor can any of
        them), nor one whose first sensor leaves the path where the plain regrow's left it (it
        would fail the same way)."""
        if self.inside.all() or self.m == 0:
            return False
        n, p = self.npts, self.p
        saving = (
            np.hypot(*(p[1 : n - 1] - p[: n - 2]).T)
            + np.hypot(*(p[2:n] - p[1 : n - 1]).T)
            - np.hypot(*(p[2:n] - p[: n - 2]).T)
        )
        dearest = self.seq[np.argsort(-saving, kind="stable") + 1]
        small = wide and self.m <= CENTRE_ORDER_MAX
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

    def run(self, limit: float, rescue: str = "wide") -> None:
        """The whole greedy below ``limit``: grow, then exchanges and rescues (each followed by
        growing again) while one succeeds, and the certified (P4) optimum of the order.
        ``rescue``: "wide" (``rescue`` as it is), "single" (one sensor out at a time: not
        ``wide``) or "none"."""
        self.grow(limit)
        while self.exchange() or (rescue != "none" and self.rescue(limit, rescue == "wide")):
            self.grow(limit)
        if not self.certified:
            self.exact_p4()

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


def limit_for(scenario: Scenario) -> float:
    """The bound a greedy path must stay below (m). Line 8: accept d0 <= V_max·T and
    d0 < d_min (d_max at the start of every round)."""
    return min(float(np.nextafter(scenario.uav.budget_m, np.inf)), d_max(scenario))


def fast_greedy_route(
    scenario: Scenario, progress: Progress | None = None
) -> tuple[np.ndarray, np.ndarray, dict]:
    """Algorithm 1 with cheapest-insertion prices, re-optimisation and repair (module doc),
    not refereed: the path (start, a waypoint per sensor, end; m), the sensors in visiting order
    and the run's stats."""
    g = FastGreedy(scenario)
    budget = scenario.uav.budget_m
    if progress is not None:
        g.progress = lambda s: progress(min(s.length / budget, 1.0), f"|C| = {s.m}")
    g.run(limit_for(scenario))
    return _route(g)


def _route(g: PricedPath) -> tuple[np.ndarray, np.ndarray, dict]:
    """``g``'s path (m), its sensors in visiting order and its stats."""
    stats = {
        "solver": "fast",
        "working_set": g.m,
        "p4_length_m": g.length,
        # certified by fastp4: the path is within this of its order's (P4) optimum
        "gap_bound_m": P4_TOL * g.length,
        **g.counts,
    }
    return g.p[: g.npts].copy(), g.order.copy(), stats


def plan_fast_greedy(scenario: Scenario, *, progress: Progress | None = None, **_: object) -> Plan:
    """Algorithm 1 with cheapest-insertion prices, re-optimisation and repair (module doc)."""
    t0 = time.perf_counter()
    path, order, stats = fast_greedy_route(scenario, progress)
    return _finish(scenario, path, order, stats, time.perf_counter() - t0)


def path_plan(scenario: Scenario, g: PricedPath, runtime_s: float) -> Plan:
    """The refereed greedy plan of ``g``'s path on ``scenario``, its counts in the stats."""
    return _finish(scenario, *_route(g), runtime_s)


def _finish(
    scenario: Scenario, path: np.ndarray, order: np.ndarray, stats: dict, runtime_s: float
) -> Plan:
    labels = [None, *(int(i) for i in order), None]
    return finish_plan(scenario, "greedy", path, labels, runtime_s, stats)
