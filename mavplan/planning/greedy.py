"""``--method greedy``: Algorithm 1 of the paper (greedy insertion) calling Algorithm 2.

This is the readable reference of the paper's method and the oracle for faster planners: each
step of the two algorithms is a line of code below, commented with its line number.

Algorithm 2 (trajectory for a given set U_K): visiting order from the No-Return-Given-Origin-
And-End TSP heuristic of ``order.py`` over the disk centres, then (P4) of ``touring.py``.

In a wind (``Costs`` with a ``LegTimer``) every "length" below is a cost in metres of budget,
V_max times the flight time (windp4.py), so the budget stays V_max·T; the order is that of the
air-limited time's symmetric part (the rest of it sums to a constant over any path from start
to end), and (P4) is the wind's SOCP.

Greedy's choices do not depend on the budget V_max·T: each round picks the candidate of least
length, and the budget only decides whether that candidate is accepted (line 8). So the run to
completion without a budget, ``greedy_sequence``, is the whole family of runs: the run for any
T is the longest prefix of the sequence whose every step fits V_max·T (``step_for_budget``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mavplan.geometry import path_length
from mavplan.planning.order import open_path_order
from mavplan.planning.result import Plan, finish_plan
from mavplan.planning.touring import solve_p4
from mavplan.planning.windp4 import solve_wind_p4
from mavplan.scenario import Scenario
from mavplan.wind import LegTimer

Progress = Callable[[float, str], None]


@dataclass(frozen=True)
class Costs:
    """How Algorithm 2 orders and prices a set: by length in still air (``timer`` None), by
    V_max times the flight time in ``timer``'s wind."""

    timer: LegTimer | None = None

    @classmethod
    def of(cls, scenario: Scenario) -> Costs:
        return cls(None if scenario.wind.calm else scenario.leg_timer())

    def order(self, start: np.ndarray, end: np.ndarray, points: np.ndarray) -> np.ndarray:
        if self.timer is None:
            return open_path_order(start, end, points)
        ell = self.timer.cone[0]
        return open_path_order(ell @ start, ell @ end, points @ ell.T)

    def p4(self, start, end, centers, radii, solver: str) -> tuple[np.ndarray, float]:
        if self.timer is None:
            return solve_p4(start, end, centers, radii, solver)
        return solve_wind_p4(self.timer, start, end, centers, radii, solver)

    def path(self, points: np.ndarray) -> float:
        if self.timer is None:
            return path_length(points)
        return self.timer.v_max_m_s * self.timer.path_time(points)


STILL_AIR = Costs()


@dataclass(frozen=True)
class Trajectory:
    """Output of Algorithm 2: the sensors of U_K in visiting order, one waypoint each (K, 2),
    and the path cost d (m: the length in still air) from start through the waypoints to the end."""

    order: np.ndarray
    waypoints: np.ndarray
    length_m: float


@dataclass(frozen=True)
class GreedyStep:
    """The state after one insertion of Algorithm 1: the sensor added, and the trajectory for
    the working set C (``trajectory.order`` holds C in visiting order)."""

    added: int
    trajectory: Trajectory


def algorithm2(
    start: np.ndarray,
    end: np.ndarray,
    centers: np.ndarray,
    radii: np.ndarray,
    subset: list[int],
    solver: str = "cvxpy",
    costs: Costs = STILL_AIR,
) -> Trajectory:
    """Algorithm 2: a trajectory through the disks of the sensors ``subset`` (indices)."""
    u_k = np.asarray(subset, int)  # line 1: input U_K
    pi = u_k[costs.order(start, end, centers[u_k])]  # line 2: order π by the open-path TSP
    q, d_k = costs.p4(start, end, centers[pi], radii[pi], solver)  # line 3: (P4) -> q_πk, d_K
    return Trajectory(pi, q, d_k)  # lines 4-6: Q = line segments through q_πk; output Q0, d0


def algorithm1(
    start: np.ndarray,
    end: np.ndarray,
    centers: np.ndarray,
    radii: np.ndarray,
    budget_m: float,
    *,
    solver: str = "cvxpy",
    costs: Costs = STILL_AIR,
    progress: Progress | None = None,
    on_insert: Callable[[GreedyStep], None] | None = None,
) -> Trajectory:
    """Algorithm 1: greedy insertion for (P2) with path budget ``budget_m`` = V_max·T (m).

    Returns the trajectory Q* through U_K*. ``budget_m = inf`` runs to completion;
    ``on_insert`` sees the state after each insertion (line 12)."""
    n = len(centers)
    universe = set(range(n))
    solves, total = 0, n * (n + 1) // 2  # at most N + (N-1) + ... + 1 (P3) solves
    c_set: set[int] = set()  # line 1: C <- ∅
    d_min = 0.0  # line 2: d_min <- 0, d_max <- length over w_0 = q0, w_1 .. w_N, w_N+1 = qF
    d_max = costs.path(np.vstack([start, centers, end]))
    # The paper leaves Q* unset when no insertion is ever accepted; it is then the path for C = ∅.
    q_star = algorithm2(start, end, centers, radii, [], solver, costs)
    while c_set != universe and d_min < d_max:  # line 3
        d_min, u_star = d_max, c_set  # line 4: d_min <- d_max; U_K* <- C
        added = -1
        for k in sorted(universe - c_set):  # line 5: for each u_k in U \ C
            u_k = c_set | {k}  # line 6: U_K <- C ∪ {u_k}
            q0 = algorithm2(start, end, centers, radii, sorted(u_k), solver, costs)  # line 7: (P3)
            solves += 1
            if q0.length_m <= budget_m and q0.length_m < d_min:  # line 8
                d_min, q_star, u_star, added = q0.length_m, q0, u_k, k  # line 9
        c_set = u_star  # line 12: C <- U_K*
        if progress is not None:
            progress(solves / max(total, 1), f"|C| = {len(c_set)}, d = {d_min:.1f} m")
        if added >= 0 and on_insert is not None:
            on_insert(GreedyStep(added, q_star))
    return q_star  # line 14: output Q*, U_K* (= C, the sensors of q_star.order)


def _inputs(scenario: Scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    return scenario.start, scenario.end, scenario.centers, scenario.radii


def greedy_sequence(
    scenario: Scenario, *, solver: str = "cvxpy", progress: Progress | None = None
) -> list[GreedyStep]:
    """Algorithm 1 run to completion (no budget): the state after every insertion, in order.

    Step m holds the working set of size m + 1; ``scenario.uav.flight_time_s`` is ignored."""
    steps: list[GreedyStep] = []
    algorithm1(
        *_inputs(scenario),
        math.inf,
        solver=solver,
        costs=Costs.of(scenario),
        progress=progress,
        on_insert=steps.append,
    )
    return steps


def step_for_budget(steps: list[GreedyStep], budget_m: float) -> int:
    """Number of insertions Algorithm 1 makes with path budget ``budget_m`` (m): it stops at the
    first step whose least-length candidate exceeds the budget."""
    for m, step in enumerate(steps):
        if step.trajectory.length_m > budget_m:
            return m
    return len(steps)


def trajectory_plan(
    scenario: Scenario,
    trajectory: Trajectory,
    runtime_s: float,
    method: str = "greedy",
    solver: str | None = None,
) -> Plan:
    """Referee a trajectory of Algorithm 2 for ``scenario`` and wrap it in a Plan (``solver``,
    when known, is recorded in its stats)."""
    p = np.vstack([scenario.start, trajectory.waypoints, scenario.end])
    labels: list[int | None] = [None, *(int(i) for i in trajectory.order), None]
    key = "p4_length_m" if scenario.wind.calm else "p4_cost_m"
    stats = {"working_set": len(trajectory.order), key: trajectory.length_m}
    if solver is not None:
        stats = {"solver": solver, **stats}
    return finish_plan(scenario, method, p, labels, runtime_s, stats)


def plan_from_sequence(scenario: Scenario, steps: list[GreedyStep]) -> Plan:
    """The greedy plan for ``scenario``'s own T, read off a completed ``greedy_sequence``."""
    m = step_for_budget(steps, scenario.uav.budget_m)
    if m == 0:
        traj = algorithm2(*_inputs(scenario), [], costs=Costs.of(scenario))
    else:
        traj = steps[m - 1].trajectory
    return trajectory_plan(scenario, traj, 0.0)


def plan_greedy(
    scenario: Scenario, *, solver: str = "cvxpy", progress: Progress | None = None, **_: object
) -> Plan:
    """Plan with the paper's Algorithm 1 within V_max·T (in the scenario's wind: within T); (P4)
    by ``solver`` ("cvxpy"/"fast")."""
    t0 = time.perf_counter()
    traj = algorithm1(
        *_inputs(scenario),
        scenario.uav.budget_m,
        solver=solver,
        costs=Costs.of(scenario),
        progress=progress,
    )
    return trajectory_plan(scenario, traj, time.perf_counter() - t0, solver=solver)
