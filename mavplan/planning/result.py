"""Plan: the validated output of every planner, and its plan.json form."""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mavplan import geometry
from mavplan.errors import InputError, PlannerBugError
from mavplan.estimation import mse as mse_homogeneous
from mavplan.estimation import mse_weighted
from mavplan.scenario import EXTENT_M, Scenario, from_dict


@dataclass(frozen=True)
class Plan:
    """A refereed trajectory for one scenario. Positions are ENU metres, times seconds.

    ``waypoints_m`` is the whole polyline, start and end included; ``waypoint_sensors`` names, for
    each vertex, the sensor whose disk it was placed in (None for start, end and sweep turns).
    ``visited`` lists every sensor whose disk the polyline enters, in order of first entry.
    """

    scenario: Scenario
    method: str
    waypoints_m: np.ndarray
    waypoint_sensors: tuple[str | None, ...]
    visited: tuple[str, ...]
    entry_distance_m: tuple[float, ...]
    runtime_s: float
    stats: dict[str, Any] = field(default_factory=dict)
    poses: np.ndarray | None = None
    """(M, 3) x, y (m), heading (rad from east towards north): start, one per visited disk, end;
    None for rho = 0. STAND-IN for the lead's turn-aware Plan API until it lands on main."""

    @property
    def turn_radius_m(self) -> float:
        """Minimum turn radius rho the plan was made for, metres (0: a polyline)."""
        return float(self.stats.get("turn_radius_m", 0.0))

    @property
    def curve(self) -> list[geometry.Segment]:
        """The exact lines and arcs: shortest Dubins paths between consecutive poses."""
        from mavplan.planning import dubins

        if self.poses is None or self.turn_radius_m == 0:
            return []
        rho = self.turn_radius_m
        return [
            seg
            for a, b in itertools.pairwise(self.poses)
            for seg in dubins.shortest(tuple(a), tuple(b), rho).segments()
        ]

    @property
    def length_m(self) -> float:
        curve = self.curve
        return geometry.curve_length(curve) if curve else geometry.path_length(self.waypoints_m)

    @property
    def duration_s(self) -> float:
        """Flight time at V_max, seconds."""
        return self.length_m / self.scenario.uav.v_max_m_s

    @property
    def k(self) -> int:
        return len(self.visited)

    @property
    def weight(self) -> float:
        """Collected weight Σ w_i over the visited sensors (= K for unit weights)."""
        w = {s.id: s.weight for s in self.scenario.sensors}
        return float(sum(w[i] for i in self.visited))

    @property
    def mse(self) -> float:
        """Estimation MSE from the collected sensors (eq. 2, or its heterogeneous form)."""
        sensors = {s.id: s for s in self.scenario.sensors}
        if any(sensors[i].noise_var is not None for i in self.visited):
            return mse_weighted([sensors[i].weight for i in self.visited])
        e = self.scenario.estimation
        return mse_homogeneous(self.k, e.noise_var, e.signal_range, e.bits)

    def to_dict(self) -> dict[str, Any]:
        """The plan.json document."""
        sc = self.scenario
        return {
            "scenario": sc.name,
            "method": self.method,
            "v_max_m_s": sc.uav.v_max_m_s,
            "flight_time_s": sc.uav.flight_time_s,
            "length_m": round(self.length_m, 6),
            "duration_s": round(self.duration_s, 6),
            "k": self.k,
            "n": sc.n,
            "weight": round(self.weight, 9),
            "visited": list(self.visited),
            "entry_distance_m": [round(d, 6) for d in self.entry_distance_m],
            "waypoints_m": [[round(float(x), 6), round(float(y), 6)] for x, y in self.waypoints_m],
            "waypoint_sensors": list(self.waypoint_sensors),
            "mse": None if math.isinf(self.mse) else self.mse,
            "runtime_s": round(self.runtime_s, 4),
            "stats": self.stats,
            "scenario_spec": sc.to_dict(),
        }

    def save(self, path: str | Path) -> Path:
        from mavplan.ioutil import write_json_atomic

        return write_json_atomic(path, self.to_dict())


def finish_plan(
    scenario: Scenario,
    method: str,
    waypoints_m: np.ndarray,
    waypoint_sensors: list[int | None],
    runtime_s: float,
    stats: dict[str, Any] | None = None,
    claimed: list[int] | None = None,
) -> Plan:
    """Referee a planner's polyline and wrap it in a Plan.

    ``waypoint_sensors`` holds sensor indices (or None); ``claimed`` is the planner's own visited
    set (indices). When None, the claim is the waypoint sensors plus any disk the polyline crosses
    on the way, and the referee still checks that each waypoint sensor is really entered.
    """
    p = np.asarray(waypoints_m, float).reshape(-1, 2)
    c, r = scenario.centers, scenario.radii
    order, entry = geometry.first_entries(p, c, r)
    if claimed is None:
        claimed = sorted({i for i in waypoint_sensors if i is not None} | set(order.tolist()))
    geometry.check_plan(
        p, waypoint_sensors, claimed, c, r, scenario.uav.budget_m, scenario.start, scenario.end
    )
    ids = scenario.ids
    return Plan(
        scenario=scenario,
        method=method,
        waypoints_m=p,
        waypoint_sensors=tuple(None if i is None else ids[i] for i in waypoint_sensors),
        visited=tuple(ids[i] for i in order),
        entry_distance_m=tuple(float(d) for d in entry),
        runtime_s=float(runtime_s),
        stats=dict(stats or {}),
    )


def load_plan(path: str | Path) -> Plan:
    """Read a plan.json written by ``Plan.save``; the referee checks it again. InputError naming
    the file for anything that is not such a plan, or that the referee rejects."""
    from mavplan.ioutil import read_text

    path = Path(path)
    if not path.is_file():
        raise InputError(f"plan file {str(path)!r} does not exist")
    try:
        doc = json.loads(read_text(path))
        spec, wps, labels = doc["scenario_spec"], doc["waypoints_m"], doc["waypoint_sensors"]
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not valid JSON: {exc}") from None
    except (KeyError, TypeError) as exc:
        raise InputError(f"{path}: not a mavplan plan.json (missing key {exc})") from None
    scenario = from_dict(spec, path.parent, source=f"{path}:scenario_spec")
    if not (
        isinstance(wps, list)
        and len(wps) >= 2
        and all(isinstance(w, list) and len(w) == 2 and all(map(_coordinate, w)) for w in wps)
    ):
        raise InputError(
            f"{path}: waypoints_m must be a list of at least two [x, y], metres within "
            f"±{EXTENT_M:g} of the origin"
        )
    index = {sid: i for i, sid in enumerate(scenario.ids)}
    if not isinstance(labels, list) or not all(
        s is None or (isinstance(s, str) and s in index) for s in labels
    ):
        raise InputError(f"{path}: waypoint_sensors must list the scenario's sensor ids or null")
    stats, runtime = doc.get("stats") or {}, doc.get("runtime_s", 0.0)
    if not isinstance(stats, dict) or not _finite(runtime):
        raise InputError(f"{path}: stats must be an object and runtime_s a number of seconds")
    try:
        return finish_plan(
            scenario,
            str(doc.get("method", "unknown")),
            np.asarray(wps, float),
            [None if s is None else index[s] for s in labels],
            runtime,
            stats,
        )
    except PlannerBugError as exc:
        raise InputError(f"{path}: the referee rejects this plan: {exc}") from None


def _finite(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _coordinate(v: Any) -> bool:
    return _finite(v) and abs(v) <= EXTENT_M


def turn_aware_from(polyline: Plan, rho: float) -> Plan:
    """STAND-IN for the lead's planner until it lands: a rho > 0 Plan through the vertices of a
    polyline Plan, each vertex a pose headed from its predecessor towards its successor, joined
    by shortest Dubins paths; visited vertices are dropped (the one whose removal saves the most
    length first) until the curve fits V_max·T. Refereed like any curve."""
    from mavplan.planning import dubins

    sc = polyline.scenario
    pts = np.asarray(polyline.waypoints_m, float)
    labels = list(polyline.waypoint_sensors)

    def poses_of(keep: list[int]) -> np.ndarray:
        p = pts[keep]
        ahead = np.vstack([p[1:] - p[:-1], p[-1:] - p[-2:-1]])
        behind = np.vstack([p[1:2] - p[:1], p[1:] - p[:-1]])
        h = np.arctan2(ahead[:, 1] + behind[:, 1], ahead[:, 0] + behind[:, 0])
        return np.column_stack([p, h])

    def length(poses: np.ndarray) -> float:
        return float(dubins.lengths(poses[:-1], poses[1:], rho).sum())

    keep = list(range(len(pts)))
    while length(poses_of(keep)) > sc.uav.budget_m and len(keep) > 2:
        cost = [length(poses_of(keep[:k] + keep[k + 1 :])) for k in range(1, len(keep) - 1)]
        del keep[1 + int(np.argmin(cost))]
    poses = poses_of(keep)
    wps, wp_labels = [pts[0]], [None]
    index = {sid: i for i, sid in enumerate(sc.ids)}
    for k, (a, b) in enumerate(itertools.pairwise(poses)):
        sampled = geometry.sample_curve(dubins.shortest(tuple(a), tuple(b), rho).segments())
        wps.extend(sampled[1:])
        wp_labels.extend([None] * (len(sampled) - 2))
        last = labels[keep[k + 1]]
        wp_labels.append(None if last is None else index[last])
    base = finish_plan(
        sc,
        f"{polyline.method}+dubins",
        np.asarray(wps),
        wp_labels,
        polyline.runtime_s,
        {**polyline.stats, "turn_radius_m": float(rho)},
    )
    plan = Plan(**{**base.__dict__, "poses": poses})
    order, entry = geometry.curve_first_entries(plan.curve, sc.centers, sc.radii)
    geometry.check_curve(plan.curve, order, sc.centers, sc.radii, sc.uav.budget_m, sc.start, sc.end)
    return Plan(
        **{
            **plan.__dict__,
            "visited": tuple(sc.ids[i] for i in order),
            "entry_distance_m": tuple(float(d) for d in entry),
        }
    )
