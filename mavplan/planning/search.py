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

import time
from collections.abc import Callable, Sequence

import numpy as np

from mavplan.planning.fastgreedy import plan_fast_greedy
from mavplan.planning.problem import SQUEEZE_OVER, Problem, Tour, check_options, limit_stat
from mavplan.planning.result import Plan, finish_plan
from mavplan.scenario import Scenario

Progress = Callable[[float, str], None]

DEFAULT_TIME_LIMIT_S = 5.0
SIGMA = 0.3
RESTART = 30  # non-improving iterations before the walk leaves its current tour
RESTART_SIGMA = 1.0


def local_search(tour: Tour, rng: np.random.Generator | None = None, sigma: float = 0.0) -> None:
    """Shorten, take in crossed disks and fill, until no insertion fits."""
    for _ in range(1000):
        tour.shorten()
        tour.take_crossed()
        if not (tour.fill(rng, sigma) or tour.swap() or tour.squeeze() or tour.swap(SQUEEZE_OVER)):
            break


class Walk:
    """The iterated local search of the module docstring from the given feasible visiting
    orders (disk index arrays), one iteration per ``step``. ``best`` is never worse than the
    best seed; ``history`` entries are (seconds from ``t0``, iteration, weight)."""

    def __init__(self, prob: Problem, seeds: list, seed: int, t0: float) -> None:
        self.prob, self.t0 = prob, t0
        self.rng = np.random.default_rng(seed)
        starts = [Tour.from_order(prob, s) for s in seeds]
        starts = [s for s in starts if s.length <= prob.budget]
        grown = [s.copy() for s in starts]
        grown.append(Tour.from_order(prob, []))
        for s in grown:
            local_search(s)
        self.best = max(starts + grown, key=Tour.key).copy()
        self.history = [[round(time.perf_counter() - t0, 4), 0, self.best.value]]
        self.current = self.best.copy()
        self.run, self.stall, self.it = 1, 0, 0

    def step(self) -> None:
        """One iteration: shake, local search, keep a new best or walk on (restarts)."""
        self.it += 1
        current, rng = self.current, self.rng
        k = len(current.order)
        if k:
            current.remove_run(int(rng.integers(k)), self.run)
        local_search(current, rng, SIGMA)
        if current.key() > self.best.key():
            current.exact_p4()
            local_search(current)
            if current.value > self.best.value:
                self.history.append(
                    [round(time.perf_counter() - self.t0, 4), self.it, current.value]
                )
            self.best = current.copy()
            self.run, self.stall = 1, 0
        else:
            self.stall += 1
            self.run = self.run + 1 if self.run < max(1, len(current.order) // 3) else 1
            if self.stall % RESTART == 0:
                # alternately intensify around the best and restart from a random construction
                if (self.stall // RESTART) % 2:
                    self.current = self.best.copy()
                else:
                    self.current = Tour.from_order(self.prob, [])
                    local_search(self.current, rng, RESTART_SIGMA)


def search(
    prob: Problem,
    seeds: list,
    *,
    seed: int = 0,
    time_limit_s: float = 5.0,
    iterations: int | None = None,
    progress: Progress | None = None,
) -> tuple[Tour, dict]:
    """Iterated local search (``Walk``) from the given feasible visiting orders.

    Stops after ``iterations`` iterations or ``time_limit_s`` seconds of them (counted from the
    first, after the seeds' local search), whichever comes first. Returns the best tour found
    (never worse than the best seed) and statistics; history times are from the call, seconds.
    """
    walk = Walk(prob, seeds, seed, time.perf_counter())
    started = time.perf_counter()
    while iterations is None or walk.it < iterations:
        elapsed = time.perf_counter() - started
        if elapsed >= time_limit_s:
            break
        walk.step()
        if progress is not None:
            frac = elapsed / time_limit_s
            if iterations is not None:
                frac = max(frac, walk.it / iterations)
            best = walk.best
            progress(frac, f"best {best.value:.6g} ({len(best.order)} nodes), iteration {walk.it}")
    return walk.best, {"iterations": walk.it, "seed": seed, "history": walk.history}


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


def plan_search(
    scenario: Scenario,
    *,
    seed: int = 0,
    time_limit_s: float = DEFAULT_TIME_LIMIT_S,
    iterations: int | None = None,
    progress: Progress | None = None,
    greedy: Plan | None = None,
    warm_start: Sequence[Plan] = (),
    **_: object,
) -> Plan:
    """Maximise the collected weight within V_max·T by iterated local search, seeded with the
    paper's greedy plan (so never worse than it; see the module docstring). The search stops
    after ``iterations`` or ``time_limit_s`` seconds of iterations (after the greedy seed),
    whichever is first.

    ``greedy`` is the greedy plan of this scenario when the caller has it already;
    ``warm_start`` plans (of the same sensors, e.g. for a shorter T) seed the search as well,
    each one whose visiting order fits this budget."""
    check_options(time_limit_s, iterations, seed)
    t0 = time.perf_counter()
    if greedy is None:
        greedy = plan_fast_greedy(scenario)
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
        time_limit_s=limit_stat(time_limit_s),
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
