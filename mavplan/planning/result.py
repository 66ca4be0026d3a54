"""Plan: the validated output of every planner, and its plan.json form."""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from mavplan import geometry
from mavplan.errors import InputError, PlannerBugError
from mavplan.scenario import EXTENT_M, Scenario, from_dict


class Collected:
    """K, weight and MSE of the sensors ``visited`` (ids) of ``scenario``: a plan's or a
    fleet's."""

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
        """Estimation MSE of eq. (2) over the collected sensors' noise variances."""
        return self.scenario.mse(self.visited)


@dataclass(frozen=True)
class Plan(Collected):
    """A refereed trajectory for one scenario. Positions are ENU metres, times seconds.

    ``waypoints_m`` is the whole polyline, start and end included; ``waypoint_sensors`` names, for
    each vertex, the sensor whose disk it was placed in (None for start, end and sweep turns).
    ``visited`` lists every sensor whose disk the polyline enters, in order of first entry.

    With a turn radius ρ > 0 (``scenario.uav.turn_radius_m``) the plan is a curve: ``poses``
    (M, 3) holds x, y (m) and heading (rad, from east towards north) of the start, of one point
    in each visited disk (``pose_sensors`` names it) and of the end; ``curve`` joins consecutive
    poses by the shortest Dubins path. ``waypoints_m`` is then that curve sampled at least
    every 10° of turn (the poses among its vertices, labelled), and ``visited`` the disks the
    exact curve enters. ρ = 0 plans have no poses.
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
    pose_sensors: tuple[str | None, ...] = ()

    @property
    def turn_radius_m(self) -> float:
        return self.scenario.uav.turn_radius_m

    @cached_property
    def curve(self) -> list[geometry.Segment]:
        """The exact lines and arcs of a ρ > 0 plan (empty for ρ = 0)."""
        if self.poses is None:
            return []
        return [s for path in _dubins_paths(self.poses, self.turn_radius_m) for s in path]

    @property
    def length_m(self) -> float:
        if self.poses is not None:
            return geometry.curve_length(self.curve)
        return geometry.path_length(self.waypoints_m)

    @property
    def timing_points(self) -> np.ndarray:
        """The path as it is timed in a wind: ``waypoints_m``, a curve sampled every degree."""
        if self.poses is None or not self.curve:  # no curve: start and end at one point
            return self.waypoints_m
        return geometry.sample_curve(self.curve, math.radians(1.0))

    @property
    def leg_times_s(self) -> np.ndarray:
        """Seconds to fly each segment of ``waypoints_m`` in the scenario's wind (at V_max, or
        slower where the airspeed limit holds the vehicle back), or from rest to rest slowing
        for each corner (``uav.accel_m_s2``)."""
        return self.scenario.leg_times_s(self.waypoints_m)

    @property
    def leg_airspeeds_m_s(self) -> np.ndarray:
        """Airspeed (m/s) each segment of ``waypoints_m`` is flown at in ``leg_times_s``."""
        return self.scenario.leg_timer().airspeeds(np.diff(self.waypoints_m, axis=0))

    @cached_property
    def duration_s(self) -> float:
        """Predicted flight time from start to end, seconds: the length at V_max in still air,
        the sum of ``leg_times_s`` for a multirotor's corners, in a wind the flight of a fixed
        wing's airspeed schedule (a curve: ``flight_time_s``) or the sum of ``leg_times_s``."""
        return flight_time_s(self, self.scenario)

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
            **({} if self.poses is None else self._curve_dict()),
            **({} if sc.wind.calm else {"wind": sc.wind.to_json()}),
            **(
                {}
                if sc.wind.calm and sc.uav.cornering is None
                else {"predicted_flight_s": round(self.duration_s, 6)}
            ),
        }

    def _curve_dict(self) -> dict[str, Any]:
        """plan.json keys of a ρ > 0 plan: the poses at full precision (the curve is rebuilt
        from them on loading) and, for readers, the curve's lines and arcs."""
        return {
            "turn_radius_m": self.turn_radius_m,
            "poses": [[float(v) for v in p] for p in self.poses],
            "pose_sensors": list(self.pose_sensors),
            "curve": [_segment_dict(s) for s in self.curve],
        }

    def save(self, path: str | Path) -> Path:
        from mavplan.ioutil import write_json_atomic

        return write_json_atomic(path, self.to_dict())


def flight_time_s(plan: Plan, scenario: Scenario) -> float:
    """Seconds ``plan``'s path takes flown by ``scenario``'s vehicle (``Plan.duration_s``): the
    length at V_max in still air, from rest to rest with a multirotor's corners
    (``uav.accel_m_s2``), in a wind the airspeed schedule of a fixed wing's mission (a curve:
    ``airspeeds.flight_s`` along ``mission.fixed_wing_path``) or every leg at the most
    ground speed ``LegTimer`` allows."""
    if scenario.uav.cornering is not None:
        return float(scenario.leg_times_s(plan.waypoints_m).sum())
    if scenario.wind.calm:
        return plan.length_m / scenario.uav.v_max_m_s
    if scenario.uav.turn_radius_m > 0 and plan.poses is not None:
        from mavplan.airspeeds import flight_s
        from mavplan.mission import FIXED_WING_MIN_LEG_M, fixed_wing_path

        return flight_s(scenario, fixed_wing_path(plan)[0], FIXED_WING_MIN_LEG_M)
    return scenario.leg_timer().path_time(plan.timing_points)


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
    u = scenario.uav
    cost = None
    if not scenario.wind.calm or u.cornering is not None:
        cost = u.v_max_m_s * float(scenario.leg_times_s(p).sum())
    geometry.check_plan(
        p, waypoint_sensors, claimed, c, r, u.budget_m, scenario.start, scenario.end, cost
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


def _dubins_paths(poses: np.ndarray, rho: float) -> list[list[geometry.Segment]]:
    from mavplan.planning.dubins import shortest

    return [shortest(tuple(a), tuple(b), rho).segments() for a, b in itertools.pairwise(poses)]


def _segment_dict(s: geometry.Segment) -> dict[str, Any]:
    if isinstance(s, geometry.Line):
        return {"line": {"start_m": _xy(s.start), "end_m": _xy(s.end)}}
    return {
        "arc": {
            "center_m": _xy(s.center),
            "radius_m": round(s.radius, 6),
            "start_angle_deg": round(math.degrees(s.start_angle), 6),
            "sweep_deg": round(math.degrees(s.sweep), 6),
        }
    }


def _xy(p: tuple[float, float]) -> list[float]:
    return [round(float(p[0]), 6), round(float(p[1]), 6)]


def finish_dubins_plan(
    scenario: Scenario,
    method: str,
    poses: np.ndarray,
    pose_sensors: list[int | None],
    runtime_s: float,
    stats: dict[str, Any] | None = None,
    claimed: list[int] | None = None,
) -> Plan:
    """Referee a planner's poses for turn radius ρ = ``scenario.uav.turn_radius_m`` > 0 and
    wrap them in a Plan.

    ``poses`` (M, 3): start, one pose per disk of ``pose_sensors`` (sensor indices, None for
    start and end), end. The referee (``geometry.check_curve``) judges the exact Dubins curve
    through them: it runs start -> end (with the scenario's start heading when it fixes one),
    fits the budget, each labelled pose lies in its disk, and ``claimed`` (default: every disk
    the curve enters) is what it enters."""
    rho = scenario.uav.turn_radius_m
    q = np.asarray(poses, float).reshape(-1, 3)
    if not rho > 0:
        raise PlannerBugError(f"a curve plan needs a turn radius > 0, got {rho!r}")
    if len(pose_sensors) != len(q) or len(q) < 2:
        raise PlannerBugError(f"{len(pose_sensors)} pose labels for {len(q)} poses (need >= 2)")
    fixed = scenario.uav.start_heading_rad
    if fixed is not None and abs(math.remainder(q[0, 2] - fixed, 2 * math.pi)) > 1e-9:
        raise PlannerBugError(f"start heading {q[0, 2]!r} rad, not the scenario's {fixed!r}")
    c, r = scenario.centers, scenario.radii
    for k, i in enumerate(pose_sensors):
        if i is not None:
            gap = float(np.hypot(*(q[k, :2] - c[i]))) - r[i]
            if gap > geometry.BOUNDARY_TOL_M * max(1.0, r[i]):
                raise PlannerBugError(f"pose {k} lies {gap:.3g} m outside the disk of sensor #{i}")
    paths = _dubins_paths(q, rho)
    points, labels = [q[0, :2]], [pose_sensors[0]]
    for path, label, pose in zip(paths, pose_sensors[1:], q[1:], strict=True):
        samples = geometry.sample_curve(path)[1:] if path else pose[None, :2]
        points.extend(samples)
        labels.extend([None] * (len(samples) - 1) + [label])
    here = (float(q[0, 0]), float(q[0, 1]))
    segments = [s for path in paths for s in path] or [geometry.Line(here, here)]
    order, entry = geometry.curve_first_entries(segments, c, r)
    if claimed is None:
        claimed = order.tolist()
    cost = None
    if not scenario.wind.calm:
        timed = geometry.sample_curve(segments, math.radians(1.0))
        cost = scenario.uav.v_max_m_s * scenario.leg_timer().path_time(timed)
    geometry.check_curve(
        segments, claimed, c, r, scenario.uav.budget_m, scenario.start, scenario.end, cost
    )
    ids = scenario.ids
    return Plan(
        scenario=scenario,
        method=method,
        waypoints_m=np.asarray(points, float),
        waypoint_sensors=tuple(None if i is None else ids[i] for i in labels),
        visited=tuple(ids[i] for i in order),
        entry_distance_m=tuple(float(d) for d in entry),
        runtime_s=float(runtime_s),
        stats=dict(stats or {}),
        poses=q,
        pose_sensors=tuple(None if i is None else ids[i] for i in pose_sensors),
    )


def read_plan_json(path: str | Path) -> Any:
    """The JSON document of the plan file ``path``; InputError naming it when it does not
    exist, is a mission file or is not JSON."""
    from mavplan.ioutil import read_text

    path = Path(path)
    if not path.is_file():
        raise InputError(f"plan file {str(path)!r} does not exist")
    if path.suffix.lower() in (".plan", ".waypoints", ".geojson", ".kml"):
        raise InputError(
            f"{path}: a mission file, not a plan: give the plan.json that 'mavplan plan' "
            "wrote beside it"
        )
    try:
        return json.loads(read_text(path))
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not valid JSON: {exc}") from None


def is_fleet_document(doc: Any) -> bool:
    """Whether a plan.json document is a fleet's (``FleetPlan.to_dict``: it has ``routes``)."""
    return isinstance(doc, dict) and "routes" in doc


def load_plan(path: str | Path) -> Plan:
    """Read a plan.json written by ``Plan.save``; the referee checks it again. InputError naming
    the file for anything that is not such a plan, or that the referee rejects."""
    path = Path(path)
    doc = read_plan_json(path)
    if is_fleet_document(doc):
        raise InputError(
            f"{path}: a fleet plan, not one vehicle's (read it with load_fleet_plan; each "
            "vehicle's mission files are in the folder of its id beside it)"
        )
    return plan_from_dict(doc, path)


def rejudge(scenario: Scenario, plan: Plan, stats: dict[str, Any] | None = None) -> Plan:
    """``plan`` (made for a scenario with other radii or a subset of the sensors) refereed for
    ``scenario``, with ``stats`` (default its own)."""
    index = {sid: i for i, sid in enumerate(scenario.ids)}
    stats = dict(plan.stats) if stats is None else stats
    if plan.poses is not None:
        labels = [None if s is None else index[s] for s in plan.pose_sensors]
        return finish_dubins_plan(scenario, plan.method, plan.poses, labels, plan.runtime_s, stats)
    labels = [None if s is None else index[s] for s in plan.waypoint_sensors]
    return finish_plan(scenario, plan.method, plan.waypoints_m, labels, plan.runtime_s, stats)


def plan_from_dict(doc: Any, path: Path | str, scenario: Scenario | None = None) -> Plan:
    """The Plan of a plan.json document ``doc`` read from ``path`` (named in every error),
    refereed again, for ``scenario`` (a fleet's route) or the document's ``scenario_spec``."""
    path = Path(path)
    try:
        wps, labels = doc["waypoints_m"], doc["waypoint_sensors"]
        if scenario is None:
            spec = doc["scenario_spec"]
            scenario = from_dict(spec, path.parent, source=f"{path}:scenario_spec")
    except (KeyError, TypeError) as exc:
        raise InputError(f"{path}: not a mavplan plan.json (missing key {exc})") from None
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
        if scenario.uav.turn_radius_m > 0:
            poses, pose_labels = _curve_keys(path, doc, index)
            return finish_dubins_plan(
                scenario, str(doc.get("method", "unknown")), poses, pose_labels, runtime, stats
            )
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


def _curve_keys(path: Path, doc: dict, index: dict[str, int]) -> tuple[np.ndarray, list]:
    """The poses and pose labels of a ρ > 0 plan.json, InputError naming the key if bad."""
    poses, labels = doc.get("poses"), doc.get("pose_sensors")
    if not (
        isinstance(poses, list)
        and len(poses) >= 2
        and all(isinstance(p, list) and len(p) == 3 and all(map(_coordinate, p)) for p in poses)
    ):
        raise InputError(
            f"{path}: a plan with turn_radius_m > 0 needs poses: a list of at least two "
            "[x_m, y_m, heading_rad]"
        )
    if not (
        isinstance(labels, list)
        and len(labels) == len(poses)
        and all(s is None or (isinstance(s, str) and s in index) for s in labels)
    ):
        raise InputError(f"{path}: pose_sensors must list a sensor id or null for each pose")
    return np.asarray(poses, float), [None if s is None else index[s] for s in labels]


def _finite(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _coordinate(v: Any) -> bool:
    return _finite(v) and abs(v) <= EXTENT_M
