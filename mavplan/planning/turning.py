"""Planning for a vehicle with a minimum turn radius ρ > 0 (a fixed wing): the Dubins
orienteering problem with neighbourhoods.

Each visited disk gets a point on its boundary and a heading; consecutive poses are joined by
the shortest Dubins path (dubins.py), and the whole curve, arcs included, must fit V_max·T.

For a fixed visiting order the poses are chosen on a grid of ``POSITIONS`` boundary points ×
``HEADINGS`` headings per disk by dynamic programming over the sequence (the exact shortest
path through the grid), then refined by coordinate descent around each pose with its
neighbours fixed. The order and the set come from the polyline greedy (Algorithm 1); sensors
are then taken out while the curve is too long (the one whose removal saves most length per
weight) and put back in while one fits.
"""

from __future__ import annotations

import itertools
import time

import numpy as np

from mavplan.errors import InfeasibleError, InputError
from mavplan.planning import Progress, dubins
from mavplan.planning.result import Plan, finish_dubins_plan
from mavplan.scenario import Scenario

POSITIONS = 12
HEADINGS = 12
REFINE_ROUNDS = 4


def _grid(centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Candidate poses of each disk, shape (n, POSITIONS · HEADINGS, 3)."""
    phi = np.arange(POSITIONS) * 2 * np.pi / POSITIONS
    psi = np.arange(HEADINGS) * 2 * np.pi / HEADINGS
    ph, ps = (a.reshape(-1) for a in np.meshgrid(phi, psi, indexing="ij"))
    x = centers[:, None, 0] + radii[:, None] * np.cos(ph)
    y = centers[:, None, 1] + radii[:, None] * np.sin(ph)
    return np.stack([x, y, np.broadcast_to(ps, x.shape)], axis=-1)


def _at(point: np.ndarray, heading: float | None) -> np.ndarray:
    """Candidate poses at a point: the fixed heading, or HEADINGS of them."""
    psi = np.arange(HEADINGS) * 2 * np.pi / HEADINGS if heading is None else np.array([heading])
    return np.column_stack([np.full(len(psi), point[0]), np.full(len(psi), point[1]), psi])


class Curve:
    """Dubins curves through a scenario's disks in a given order (module docstring)."""

    def __init__(self, scenario: Scenario) -> None:
        self.sc = scenario
        self.rho = scenario.uav.turn_radius_m
        self.heading = scenario.uav.start_heading_rad
        self.start, self.end = scenario.start, scenario.end
        self.centers, self.radii = scenario.centers, scenario.radii
        self.weights = scenario.weights
        self.budget = scenario.uav.budget_m

    def poses(self, order: np.ndarray) -> tuple[np.ndarray, float]:
        """The shortest curve over the grid through the disks of ``order``, refined: poses
        (K + 2, 3) and its length (m)."""
        layers = [
            _at(self.start, self.heading),
            *_grid(self.centers[order], self.radii[order]),
            _at(self.end, None),
        ]
        cost = np.zeros(len(layers[0]))
        back = []
        for a, b in itertools.pairwise(layers):
            total = cost[:, None] + dubins.lengths(a[:, None, :], b[None, :, :], self.rho)
            back.append(np.argmin(total, axis=0))
            cost = total.min(axis=0)
        pick = [int(np.argmin(cost))]
        for arg in reversed(back):
            pick.append(int(arg[pick[-1]]))
        poses = np.array([layer[i] for layer, i in zip(layers, reversed(pick), strict=True)])
        return self._refine(poses, order)

    def _refine(self, poses: np.ndarray, order: np.ndarray) -> tuple[np.ndarray, float]:
        """Coordinate descent: each pose moved to the best of a finer grid around it, its
        neighbours fixed; the step halves every round."""
        poses = poses.copy()
        dphi, dpsi = 2 * np.pi / POSITIONS, 2 * np.pi / HEADINGS
        steps = np.linspace(-1.0, 1.0, 5)
        last = len(poses) - 1
        for _ in range(REFINE_ROUNDS):
            for k in range(len(poses)):
                x, y, h = poses[k]
                if k == 0 and self.heading is not None:
                    continue
                if k in (0, last):
                    trial = np.column_stack([np.full(5, x), np.full(5, y), h + dpsi * steps])
                else:
                    c, r = self.centers[order[k - 1]], self.radii[order[k - 1]]
                    phi0 = np.arctan2(y - c[1], x - c[0])
                    a, b = (
                        v.reshape(-1) for v in np.meshgrid(phi0 + dphi * steps, h + dpsi * steps)
                    )
                    trial = np.column_stack([c[0] + r * np.cos(a), c[1] + r * np.sin(a), b])
                cost = np.zeros(len(trial))
                if k > 0:
                    cost += dubins.lengths(poses[k - 1][None, :], trial, self.rho)
                if k < last:
                    cost += dubins.lengths(trial, poses[k + 1][None, :], self.rho)
                poses[k] = trial[int(np.argmin(cost))]
            dphi, dpsi = dphi / 2, dpsi / 2
        return poses, float(dubins.lengths(poses[:-1], poses[1:], self.rho).sum())

    def shrink(self, order: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """Take sensors out of ``order`` while its curve is longer than the budget."""
        poses, length = self.poses(order)
        while length > self.budget and len(order):
            kept = dubins.lengths(poses[:-2], poses[2:], self.rho)
            via = dubins.lengths(poses[:-2], poses[1:-1], self.rho) + dubins.lengths(
                poses[1:-1], poses[2:], self.rho
            )
            saved = np.maximum(via - kept, 1e-9)
            order = np.delete(order, int(np.argmin(self.weights[order] / saved)))
            poses, length = self.poses(order)
        return order, poses, length

    def grow(
        self, order: np.ndarray, poses: np.ndarray, length: float
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """Put sensors in while one fits: cheapest insertion between two fixed poses first,
        confirmed by re-optimising the whole order."""
        refused: set[int] = set()
        while True:
            todo = np.array(
                [i for i in range(self.sc.n) if i not in set(order.tolist()) | refused], int
            )
            if not len(todo):
                return order, poses, length
            grid = _grid(self.centers[todo], self.radii[todo])  # (u, m, 3)
            direct = dubins.lengths(poses[:-1], poses[1:], self.rho)  # (g,)
            into = dubins.lengths(poses[:-1, None, None, :], grid[None], self.rho)  # (g, u, m)
            out = dubins.lengths(grid[None], poses[1:, None, None, :], self.rho)
            added = (into + out).min(axis=2) - direct[:, None]  # (g, u)
            gap, u = np.unravel_index(np.argmin(added), added.shape)
            if length + added[gap, u] > self.budget * 1.05:
                return order, poses, length
            trial = np.insert(order, gap, todo[u])
            trial_poses, trial_length = self.poses(trial)
            if trial_length <= self.budget:
                order, poses, length = trial, trial_poses, trial_length
            else:
                refused.add(int(todo[u]))


def _finish(curve: Curve, method: str, order, poses, t0: float, stats: dict) -> Plan:
    labels = [None, *(int(i) for i in order), None]
    stats = {"solver": "turning", "turn_radius_m": curve.rho, **stats}
    return finish_dubins_plan(curve.sc, method, poses, labels, time.perf_counter() - t0, stats)


def _polyline_order(scenario: Scenario) -> np.ndarray:
    from mavplan.planning.fastgreedy import plan_fast_greedy

    flat = scenario.with_overrides(turn_radius_m=0.0)
    index = {sid: i for i, sid in enumerate(scenario.ids)}
    return np.array([index[s] for s in plan_fast_greedy(flat).waypoint_sensors if s], int)


def plan_turning_greedy(scenario: Scenario, *, progress: Progress | None = None, **_) -> Plan:
    """Greedy for a vehicle with turn radius ρ > 0: the polyline greedy's order, made a Dubins
    curve that fits V_max·T by taking sensors out and putting others back in."""
    t0 = time.perf_counter()
    curve = Curve(scenario)
    order, poses, length = curve.shrink(_polyline_order(scenario))
    if length > curve.budget:
        raise InfeasibleError(
            f"the shortest curve start -> end at turn radius {curve.rho:g} m is {length:.1f} m, "
            f"longer than V_max·T = {curve.budget:.1f} m"
        )
    order, poses, length = curve.grow(order, poses, length)
    if progress is not None:
        progress(1.0, f"K = {len(order)}")
    return _finish(curve, "greedy", order, poses, t0, {})


def plan_turning_search(
    scenario: Scenario, *, objective: str = "max-weight", greedy: Plan | None = None, **_
) -> Plan:
    """``search`` for ρ > 0: for now the greedy curve (never worse than greedy)."""
    if objective != "max-weight":
        raise InputError(f"--objective {objective} is not yet planned for a turn radius > 0")
    t0 = time.perf_counter()
    plan = greedy or plan_turning_greedy(scenario)
    curve = Curve(scenario)
    index = {sid: i for i, sid in enumerate(scenario.ids)}
    order = [index[s] for s in plan.pose_sensors if s is not None]
    return _finish(
        curve, "search", order, plan.poses, t0, {"greedy_k": plan.k, "greedy_weight": plan.weight}
    )
