"""The referee: path length, point/segment-to-disk distances, which disks a path enters.

Every plan and every flight is judged here, independently of the planner that produced it.
Positions are ENU metres; a polyline is an (M, 2) array of vertices; a curve (a vehicle with a
turn radius) is a list of Line and Arc segments, judged exactly, not by its samples.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from mavplan.errors import PlannerBugError

# A waypoint that a solver put on a disk boundary may sit a hair outside it in floating point.
BOUNDARY_TOL_M = 1e-6
BUDGET_RTOL = 1e-6


def path_length(polyline: ArrayLike) -> float:
    """Sum of segment lengths of an (M, 2) polyline, metres."""
    p = np.asarray(polyline, float).reshape(-1, 2)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0


def segment_distances(
    a: ArrayLike, b: ArrayLike, points: ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each point to segment a–b and the parameter t ∈ [0, 1] of the closest point."""
    a, b, pts = np.asarray(a, float), np.asarray(b, float), np.asarray(points, float).reshape(-1, 2)
    d = b - a
    dd = float(d @ d)
    t = np.zeros(len(pts)) if dd == 0.0 else np.clip((pts - a) @ d / dd, 0.0, 1.0)
    closest = a + t[:, None] * d
    return np.linalg.norm(pts - closest, axis=1), t


def point_segment_distances(polyline: ArrayLike, point: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Distance from ``point`` to each segment of ``polyline`` (M-1 of them) and the parameter
    u ∈ [0, 1] of the closest point on each."""
    p = np.asarray(polyline, float).reshape(-1, 2)
    a, ab = p[:-1], np.diff(p, axis=0)
    dd = np.einsum("ij,ij->i", ab, ab)
    u = np.clip(np.einsum("ij,ij->i", point - a, ab) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    return np.hypot(*(a + u[:, None] * ab - point).T), u


def polyline_distances(polyline: ArrayLike, points: ArrayLike) -> np.ndarray:
    """Shortest distance from each point to the polyline, metres."""
    p = np.asarray(polyline, float).reshape(-1, 2)
    pts = np.asarray(points, float).reshape(-1, 2)
    if len(p) == 1:
        return np.linalg.norm(pts - p[0], axis=1)
    best = np.full(len(pts), np.inf)
    for a, b in itertools.pairwise(p):
        best = np.minimum(best, segment_distances(a, b, pts)[0])
    return best


def first_entries(
    polyline: ArrayLike, centers: ArrayLike, radii: ArrayLike, tol_m: float = BOUNDARY_TOL_M
) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the disks the polyline enters, in order of first entry, and the arc length (m)
    along the polyline at which each is first entered."""
    p = np.asarray(polyline, float).reshape(-1, 2)
    c = np.asarray(centers, float).reshape(-1, 2)
    r = np.asarray(radii, float).reshape(-1) + tol_m
    entry = np.full(len(c), np.inf)
    travelled = 0.0
    if len(p) == 1:
        entry[np.linalg.norm(c - p[0], axis=1) <= r] = 0.0
    for a, b in itertools.pairwise(p):
        seg = float(np.linalg.norm(b - a))
        todo = np.isinf(entry)
        if todo.any():
            idx = np.flatnonzero(todo)
            dist, _t = segment_distances(a, b, c[idx])
            hit = dist <= r[idx]
            if hit.any():
                # first point of the segment inside the disk: solve |a + s·u − c| = r for s
                h = idx[hit]
                u = (b - a) / seg if seg > 0 else np.zeros(2)
                rel = a - c[h]
                proj = rel @ u
                disc = np.maximum(proj**2 - (np.einsum("ij,ij->i", rel, rel) - r[h] ** 2), 0.0)
                s = np.clip(-proj - np.sqrt(disc), 0.0, seg)
                entry[h] = travelled + s
        travelled += seg
    order = np.flatnonzero(np.isfinite(entry))
    order = order[np.argsort(entry[order], kind="stable")]
    return order, entry[order]


def disks_entered(
    polyline: ArrayLike, centers: ArrayLike, radii: ArrayLike, tol_m: float = BOUNDARY_TOL_M
) -> np.ndarray:
    """Indices of the disks the polyline enters (segment-to-centre distance <= r), entry order."""
    return first_entries(polyline, centers, radii, tol_m)[0]


def check_plan(
    polyline: ArrayLike,
    waypoint_sensors: list[int | None],
    claimed: ArrayLike,
    centers: ArrayLike,
    radii: ArrayLike,
    budget_m: float,
    start: ArrayLike,
    end: ArrayLike,
    cost_m: float | None = None,
) -> None:
    """Raise PlannerBugError unless the plan is sound: it starts at ``start`` and ends at ``end``,
    its cost (its length, unless ``cost_m`` gives another: V_max times its time in a wind) is
    within ``budget_m`` (1e-6 relative), each sensor-bound waypoint lies in its disk, and the
    claimed visited set equals the set of disks the polyline really enters."""
    p = np.asarray(polyline, float).reshape(-1, 2)
    c, r = np.asarray(centers, float).reshape(-1, 2), np.asarray(radii, float)
    if len(waypoint_sensors) != len(p):
        raise PlannerBugError(f"{len(waypoint_sensors)} waypoint labels for {len(p)} waypoints")
    if cost_m is None:
        _check_ends_and_budget(p[0], p[-1], path_length(p), start, end, budget_m)
    else:
        _check_ends_and_budget(p[0], p[-1], cost_m, start, end, budget_m, "cost (V_max × time)")
    for k, i in enumerate(waypoint_sensors):
        if i is None:
            continue
        gap = float(np.linalg.norm(p[k] - c[i])) - r[i]
        if gap > BOUNDARY_TOL_M * max(1.0, r[i]):
            raise PlannerBugError(f"waypoint {k} lies {gap:.3g} m outside the disk of sensor #{i}")
    _check_claims(disks_entered(p, c, r), claimed)


def _check_ends_and_budget(
    first: ArrayLike,
    last: ArrayLike,
    length: float,
    start: ArrayLike,
    end: ArrayLike,
    budget_m: float,
    what: str = "length",
) -> None:
    first, last = np.asarray(first, float), np.asarray(last, float)
    if not (np.allclose(first, start, atol=1e-9) and np.allclose(last, end, atol=1e-9)):
        raise PlannerBugError(f"path runs {first.tolist()} -> {last.tolist()}, not start -> end")
    if length > budget_m * (1 + BUDGET_RTOL):
        raise PlannerBugError(f"path {what} {length:.6f} m exceeds the budget {budget_m:.6f} m")


def _check_claims(entered_indices: np.ndarray, claimed: ArrayLike) -> None:
    entered = set(entered_indices.tolist())
    claimed_set = {int(i) for i in np.asarray(claimed, int).reshape(-1)}
    if claimed_set != entered:
        missing = sorted(claimed_set - entered)
        extra = sorted(entered - claimed_set)
        raise PlannerBugError(
            f"claimed visits differ from the disks entered: claimed but not entered {missing}, "
            f"entered but not claimed {extra}"
        )


# ---------------------------------------------------------------- curves: lines and circular arcs
TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class Line:
    """A straight piece of a curve from ``start`` to ``end`` (ENU metres)."""

    start: tuple[float, float]
    end: tuple[float, float]

    @property
    def length(self) -> float:
        return float(np.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1]))


@dataclass(frozen=True)
class Arc:
    """A circular piece of a curve: ``center`` and ``radius`` (m), the polar angle of its start
    point about the centre (rad, from east towards north) and its signed ``sweep`` (rad: > 0 turns
    left, counter-clockwise; < 0 turns right)."""

    center: tuple[float, float]
    radius: float
    start_angle: float
    sweep: float

    def point(self, angle: float) -> tuple[float, float]:
        return (
            self.center[0] + self.radius * float(np.cos(angle)),
            self.center[1] + self.radius * float(np.sin(angle)),
        )

    @property
    def start(self) -> tuple[float, float]:
        return self.point(self.start_angle)

    @property
    def end(self) -> tuple[float, float]:
        return self.point(self.start_angle + self.sweep)

    @property
    def length(self) -> float:
        return self.radius * abs(self.sweep)


Segment = Line | Arc


def curve_length(segments: list[Segment]) -> float:
    """Length of a curve of lines and arcs, metres."""
    return float(sum(s.length for s in segments))


def _arc_offsets(arc: Arc, angles: np.ndarray) -> np.ndarray:
    """How far along the arc's sweep (rad, >= 0) each polar angle lies from its start."""
    direction = 1.0 if arc.sweep >= 0 else -1.0
    return np.mod(direction * (angles - arc.start_angle), TWO_PI)


def arc_distances(arc: Arc, points: ArrayLike) -> np.ndarray:
    """Exact distance from each point to the arc (not its whole circle), metres."""
    pts = np.asarray(points, float).reshape(-1, 2)
    rel = pts - np.asarray(arc.center)
    rho = np.hypot(rel[:, 0], rel[:, 1])
    on_sweep = _arc_offsets(arc, np.arctan2(rel[:, 1], rel[:, 0])) <= abs(arc.sweep)
    to_ends = np.minimum(
        np.linalg.norm(pts - np.asarray(arc.start), axis=1),
        np.linalg.norm(pts - np.asarray(arc.end), axis=1),
    )
    # a point at the centre is r from every point of the arc
    return np.where(on_sweep | (rho == 0.0), np.abs(rho - arc.radius), to_ends)


def _arc_entries(arc: Arc, c: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Distance along the arc (m) at which it first comes within r of each centre; inf if never."""
    rel = c - np.asarray(arc.center)
    d = np.hypot(rel[:, 0], rel[:, 1])
    entry = np.full(len(c), np.inf)
    start_in = np.linalg.norm(c - np.asarray(arc.start), axis=1) <= r
    entry[start_in] = 0.0
    todo = ~start_in & (d > 0)
    if not todo.any() or arc.radius == 0:
        return entry
    i = np.flatnonzero(todo)
    # on the circle, |p(θ) − c|² = R² + d² − 2Rd·cos(θ − α) <= r² for |θ − α| <= β
    kappa = (arc.radius**2 + d[i] ** 2 - r[i] ** 2) / (2 * arc.radius * d[i])
    ok = kappa <= 1.0
    i, kappa = i[ok], kappa[ok]
    alpha = np.arctan2(rel[i, 1], rel[i, 0])
    beta = np.arccos(np.clip(kappa, -1.0, 1.0))
    first = alpha - beta if arc.sweep >= 0 else alpha + beta  # where the sweep crosses in
    s = _arc_offsets(arc, first)
    hit = s <= abs(arc.sweep)
    entry[i[hit]] = arc.radius * s[hit]
    return entry


def curve_first_entries(
    segments: list[Segment], centers: ArrayLike, radii: ArrayLike, tol_m: float = BOUNDARY_TOL_M
) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the disks the curve enters, in order of first entry, and the distance along the
    curve (m) of each first entry: judged on the exact lines and arcs, never on samples."""
    c = np.asarray(centers, float).reshape(-1, 2)
    r = np.asarray(radii, float).reshape(-1) + tol_m
    entry = np.full(len(c), np.inf)
    travelled = 0.0
    for seg in segments:
        todo = np.flatnonzero(np.isinf(entry))
        if len(todo):
            if isinstance(seg, Line):
                order, at = first_entries(np.array([seg.start, seg.end]), c[todo], r[todo], 0.0)
                entry[todo[order]] = travelled + at
            else:
                entry[todo] = travelled + _arc_entries(seg, c[todo], r[todo])
        travelled += seg.length
    order = np.flatnonzero(np.isfinite(entry))
    order = order[np.argsort(entry[order], kind="stable")]
    return order, entry[order]


def sample_curve(segments: list[Segment], max_turn_rad: float = np.radians(10.0)) -> np.ndarray:
    """The curve as an (M, 2) polyline: line ends, and points on every arc at most
    ``max_turn_rad`` of turn apart (start and end included)."""
    points = [segments[0].start] if segments else []
    for seg in segments:
        if isinstance(seg, Line):
            points.append(seg.end)
            continue
        n = max(1, int(np.ceil(abs(seg.sweep) / max_turn_rad - 1e-9)))
        angles = seg.start_angle + seg.sweep * np.arange(1, n + 1) / n
        points.extend(seg.point(float(a)) for a in angles)
    return np.asarray(points, float).reshape(-1, 2)


def check_curve(
    segments: list[Segment],
    claimed: ArrayLike,
    centers: ArrayLike,
    radii: ArrayLike,
    budget_m: float,
    start: ArrayLike,
    end: ArrayLike,
    cost_m: float | None = None,
) -> None:
    """Raise PlannerBugError unless the curve is sound: its pieces join up from ``start`` to
    ``end``, its length (arcs included; or ``cost_m``, V_max times its time in a wind) is within
    ``budget_m``, and the claimed visited set equals the set of disks its exact lines and arcs
    enter."""
    if not segments:
        raise PlannerBugError("the curve has no segments")
    for k, (a, b) in enumerate(itertools.pairwise(segments)):
        if not np.allclose(a.end, b.start, atol=1e-6):
            raise PlannerBugError(f"curve segment {k + 1} starts {b.start}, not at {a.end}")
    ends = (segments[0].start, segments[-1].end)
    if cost_m is None:
        _check_ends_and_budget(*ends, curve_length(segments), start, end, budget_m)
    else:
        _check_ends_and_budget(*ends, cost_m, start, end, budget_m, "cost (V_max × time)")
    c, r = np.asarray(centers, float).reshape(-1, 2), np.asarray(radii, float)
    _check_claims(curve_first_entries(segments, c, r)[0], claimed)
