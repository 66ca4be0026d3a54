"""``--method strip`` and ``--method zigzag``: the paper's two benchmark trajectories.

Both sweep a band of height h centred on the line q0 -> qF. Coordinates (s, t): s along
q0 -> qF from q0, t across it (to the left). The band between q0 and qF is cut into n =
ceil(D / 2r) strips perpendicular to the line, each of width 2r with r = min r_n, centred on
the middle of q0 -> qF (so every strip centre lies between q0 and qF):

- *strip*: the UAV flies up and down the centre line of each strip in turn (boustrophedon);
  every point of the strip is within r of its centre line;
- *zig-zag*: the UAV crosses each strip as a "V", straight lines between apexes r apart along s,
  alternately at the bottom and the top of the band; parallel lines are 2r apart, which is
  again enough for every point of the band to be within r of the path.

Where the band leaves the area of interest (``area_m``, grown to contain q0 and qF) the strips
are clipped: a line or apex never reaches further across than the area does within that strip,
and the whole path is then projected pointwise onto the area, so where it would leave the area
the UAV flies along the area's border instead. Projection onto a convex set never increases a
distance to a point inside it, so clipping never loses a sensor of the area and never lengthens
the path. At h = 0 both patterns are the straight line q0 -> qF; at the full height (the band
covers the area) every sensor of the area whose position lies between q0 and qF along the line
is visited.

A closed loop (q0 = qF) has no line q0 -> qF to cut strips across, so it has no sweep: any
direction we chose would be our invention, not the paper's baseline. It is an InputError that
says so; greedy and search plan closed loops.

With a turn radius ρ > 0 (a fixed wing) the sweep's legs are flown straight and the UAV turns
at the end of each leg onto the next with the shortest Dubins path of radius ρ (a U-turn between
strips closer than 2ρ is a loop beyond the band's edge); the start heading is the first leg's
unless the scenario fixes it. The curve's length, turns included, is what must fit.

The path length grows with h, so bisection on h finds the tallest band within V_max·T (in a
wind: the path's flight time within T, priced by ``LegTimer``).
The visited set is claimed from the pattern's own model (sensors within r_n of one of its
pieces, measured in the band's frame) and checked by the referee like every plan.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from mavplan.errors import InfeasibleError, InputError
from mavplan.geometry import BOUNDARY_TOL_M, path_length
from mavplan.planning import dubins
from mavplan.planning.result import Plan, finish_dubins_plan, finish_plan
from mavplan.scenario import Scenario

Progress = Callable[[float, str], None]
PATTERNS = ("strip", "zigzag")
_HEIGHT_RESOLUTION_M = 1e-6  # bisection stops when the band height is known to 1 µm


@dataclass(frozen=True)
class Band:
    """The sweep frame of a scenario: origin q0, unit vectors u (to qF) and v (left of u),
    distance D = |qF − q0| (m), strip half-width r (m) and the area's corners in (s, t)."""

    q0: np.ndarray
    u: np.ndarray
    v: np.ndarray
    length_m: float
    half_width_m: float
    area: tuple[float, float, float, float]

    @classmethod
    def of(cls, scenario: Scenario) -> Band:
        """The band of ``scenario``; InputError for a closed loop (start = end)."""
        q0, qf = scenario.start, scenario.end
        d = float(np.linalg.norm(qf - q0))
        if d == 0:
            raise InputError(
                f"strip and zig-zag sweeps cut strips across the line from start to end, and "
                f"start = end = {list(scenario.uav.start_m)} m is a closed loop without one: "
                "plan it with --method greedy or search"
            )
        u = (qf - q0) / d
        r = float(scenario.radii.min()) if scenario.n else max(d, 1.0)
        xmin, ymin, xmax, ymax = scenario.area_m
        area = (
            min(xmin, q0[0], qf[0]),
            min(ymin, q0[1], qf[1]),
            max(xmax, q0[0], qf[0]),
            max(ymax, q0[1], qf[1]),
        )
        return cls(q0, u, np.array([-u[1], u[0]]), d, r, area)

    def to_st(self, xy: np.ndarray) -> np.ndarray:
        rel = np.asarray(xy, float).reshape(-1, 2) - self.q0
        return np.column_stack([rel @ self.u, rel @ self.v])

    def to_xy(self, st: np.ndarray) -> np.ndarray:
        st = np.asarray(st, float).reshape(-1, 2)
        return self.q0 + st[:, :1] * self.u + st[:, 1:] * self.v

    @cached_property
    def strip_centers(self) -> np.ndarray:
        """s of each strip's centre line (m): n strips of width 2r centred on q0 -> qF."""
        d, r = self.length_m, self.half_width_m
        n = max(1, math.ceil(d / (2 * r) - 1e-9))
        return d / 2 + (np.arange(n) - (n - 1) / 2) * 2 * r

    @cached_property
    def apex_grid(self) -> np.ndarray:
        """s of the zig-zag's apexes before clipping to [0, D] (m): r apart from the first
        strip's left edge to the last strip's right edge, so strip edges and centres alternate."""
        c, r = self.strip_centers, self.half_width_m
        return c[0] - r + r * np.arange(2 * len(c) + 1)

    def extents(self, s_mid: np.ndarray) -> np.ndarray:
        """Least and greatest t (m) of the area within r of each s in ``s_mid``: shape (n, 2)."""
        r = self.half_width_m
        return np.array([self.extent(s - r, s + r) for s in s_mid]).reshape(-1, 2)

    @cached_property
    def strip_extents(self) -> np.ndarray:
        return self.extents(self.strip_centers)

    @cached_property
    def apex_extents(self) -> np.ndarray:
        return self.extents(self.apex_grid)

    def extent(self, s_lo: float, s_hi: float) -> tuple[float, float]:
        """Least and greatest t of the area within s_lo <= s <= s_hi (m), at most 0 and at
        least 0 (the line q0 -> qF lies in the area)."""
        xmin, ymin, xmax, ymax = self.area
        poly = self.to_st(np.array([[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]]))
        for keep in (lambda p: p[:, 0] - s_lo, lambda p: s_hi - p[:, 0]):
            poly = _clip_half_plane(poly, keep(poly))
        if len(poly) == 0:
            return 0.0, 0.0
        return float(min(poly[:, 1].min(), 0.0)), float(max(poly[:, 1].max(), 0.0))


def _clip_half_plane(poly: np.ndarray, side: np.ndarray) -> np.ndarray:
    """The convex polygon ``poly`` cut to where the affine function with values ``side`` at its
    vertices is >= 0 (one Sutherland–Hodgman step)."""
    out = []
    for i in range(len(poly)):
        j = (i + 1) % len(poly)
        if side[i] >= 0:
            out.append(poly[i])
        if (side[i] >= 0) != (side[j] >= 0):
            out.append(poly[i] + (poly[j] - poly[i]) * (side[i] / (side[i] - side[j])))
    return np.array(out).reshape(-1, 2)


def pattern_st(band: Band, pattern: str, half_height_m: float) -> np.ndarray:
    """Vertices (s, t) of the pattern for a band of height 2·half_height_m, start and end
    included, each line or apex already clipped to the area's extent across its strip."""
    a, d = half_height_m, band.length_m
    if pattern == "strip":
        lo, hi = band.strip_extents.T
        bottom = np.column_stack([band.strip_centers, np.maximum(-a, lo)])
        top = np.column_stack([band.strip_centers, np.minimum(a, hi)])
        up = np.arange(len(bottom)) % 2 == 0  # even strips are flown upwards
        first, second = np.where(up[:, None], bottom, top), np.where(up[:, None], top, bottom)
        middle = np.stack([first, second], axis=1).reshape(-1, 2)
    elif pattern == "zigzag":
        lo, hi = band.apex_extents.T
        bottom = np.arange(len(lo)) % 2 == 0  # apexes alternate bottom (strip edges) and top
        t = np.where(bottom, np.maximum(-a, lo), np.minimum(a, hi))
        middle = np.column_stack([np.clip(band.apex_grid, 0.0, d), t])
    else:
        raise ValueError(f"unknown sweep pattern {pattern!r}")
    return np.vstack([[0.0, 0.0], middle, [d, 0.0]])


def clamp_to_area(polyline: np.ndarray, area: tuple[float, float, float, float]) -> np.ndarray:
    """The polyline (M, 2) projected pointwise onto the rectangle ``area`` (xmin, ymin, xmax,
    ymax): segments are split where they cross a side's line, then every vertex is clamped; on
    each piece the projection is affine, so the result is exact. Repeated vertices are dropped."""
    p = np.asarray(polyline, float).reshape(-1, 2)
    lo, hi = np.array(area[:2]), np.array(area[2:])
    a, d = p[:-1], np.diff(p, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.concatenate([(lo - a) / d, (hi - a) / d], axis=1)
    tau[~((tau > 0) & (tau < 1))] = np.nan  # nan also where d = 0
    tau = np.concatenate([np.zeros((len(a), 1)), np.sort(tau, axis=1)], axis=1)
    pieces = a[:, None, :] + tau[:, :, None] * d[:, None, :]
    q = np.clip(np.vstack([pieces[np.isfinite(tau)], p[-1:]]), lo, hi)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(q, axis=0), axis=1) > 1e-9])
    q = q[keep]
    return q if len(q) > 1 else np.vstack([q, q])


def sweep_path(band: Band, pattern: str, half_height_m: float) -> np.ndarray:
    """The flown polyline (M, 2) in ENU metres for a band of height 2·half_height_m."""
    if half_height_m <= 0:
        return band.to_xy(np.array([[0.0, 0.0], [band.length_m, 0.0]]))
    path = clamp_to_area(band.to_xy(pattern_st(band, pattern, half_height_m)), band.area)
    path[0], path[-1] = band.to_xy(np.array([[0.0, 0.0], [band.length_m, 0.0]]))
    return path


def full_half_height(band: Band) -> float:
    """Half-height (m) beyond which the clipped pattern no longer changes."""
    lo, hi = band.extent(-math.inf, math.inf)
    return max(-lo, hi)


def leg_poses(path: np.ndarray, start_heading: float | None = None) -> np.ndarray:
    """Poses (x, y, heading rad) at both ends of each leg of the polyline ``path``, heading
    along the leg, so that the Dubins curve through them flies every leg straight and turns
    after it; ``start_heading`` (rad), when fixed, is the heading of the first pose."""
    p = np.asarray(path, float).reshape(-1, 2)
    d = np.diff(p, axis=0)
    keep = np.hypot(d[:, 0], d[:, 1]) > 0
    a, b, d = p[:-1][keep], p[1:][keep], d[keep]
    if not len(d):  # start = end and nothing to sweep
        return np.array([[*p[0], start_heading or 0.0], [*p[0], start_heading or 0.0]])
    h = np.arctan2(d[:, 1], d[:, 0])
    poses = np.stack([np.column_stack([a, h]), np.column_stack([b, h])], axis=1).reshape(-1, 3)
    if start_heading is not None:
        poses = np.vstack([[*p[0], start_heading], poses])
    return poses


def turning_length(path: np.ndarray, rho: float, start_heading: float | None = None) -> float:
    """Length (m) of the curve that flies the legs of ``path`` and turns between them with
    radius ``rho`` (m); the polyline's own length for ρ = 0."""
    if rho == 0:
        return path_length(path)
    q = leg_poses(path, start_heading)
    return float(dubins.lengths(q[:-1], q[1:], rho).sum())


def tallest_band(
    band: Band,
    pattern: str,
    budget_m: float,
    lower_m: float = 0.0,
    length: Callable[[np.ndarray], float] = path_length,
) -> float:
    """Largest half-height (m) whose path fits ``budget_m``, by bisection (the ``length`` of
    the path, m, grows with the height). ``lower_m``: a half-height known to fit, e.g. the
    answer for a smaller budget."""
    top = full_half_height(band)
    if top <= 0 or length(sweep_path(band, pattern, top)) <= budget_m:
        return top
    lo, hi = lower_m, top
    if lo > 0 and length(sweep_path(band, pattern, lo)) > budget_m:
        lo = 0.0  # not a valid lower bound after all
    while hi - lo > _HEIGHT_RESOLUTION_M:
        mid = 0.5 * (lo + hi)
        if length(sweep_path(band, pattern, mid)) <= budget_m:
            lo = mid
        else:
            hi = mid
    return lo


def swept_sensors(band: Band, path: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> list:
    """The sweep's own claim: sensors within r_n of a piece of the path, each piece taken as
    the rectangle along it (|across| <= r_n over its length) plus a disk of r_n at each end,
    measured in the band's (s, t) frame. Same boundary tolerance as the referee."""
    p, w = band.to_st(path), band.to_st(centers)
    reach = np.asarray(radii, float) + BOUNDARY_TOL_M
    hit = np.linalg.norm(w - p[0], axis=1) <= reach
    for a, b in itertools.pairwise(p):
        seg = b - a
        length = float(np.hypot(*seg))
        rel = w - a
        if length > 0:
            along = rel @ seg / length
            across = np.abs(rel[:, 0] * seg[1] - rel[:, 1] * seg[0]) / length
            hit |= (along >= 0) & (along <= length) & (across <= reach)
        hit |= np.linalg.norm(w - b, axis=1) <= reach
    return np.flatnonzero(hit).tolist()


def _plan_sweep(
    scenario: Scenario, pattern: str, progress: Progress | None, lower_m: float = 0.0
) -> Plan:
    t0 = time.perf_counter()
    band = Band.of(scenario)
    rho, heading = scenario.uav.turn_radius_m, scenario.uav.start_heading_rad
    budget = scenario.uav.budget_m
    if turning_length(sweep_path(band, pattern, 0.0), rho, heading) > budget:
        raise InfeasibleError(
            f"even the straight line start -> end, with its turn onto it from the fixed start "
            f"heading, is longer than V_max·T = {budget:.1f} m"
        )
    timer = None if scenario.wind.calm else scenario.leg_timer()

    def length(path: np.ndarray) -> float:
        if timer is not None:  # V_max times the time in the wind (a polyline: ρ = 0)
            return timer.v_max_m_s * timer.path_time(path)
        return turning_length(path, rho, heading)

    # with no sensor there is nothing to sweep for: fly the straight line
    half = tallest_band(band, pattern, budget, lower_m, length) if scenario.n else 0.0
    path = sweep_path(band, pattern, half)
    if progress is not None:
        progress(1.0, f"band height {2 * half:.1f} m")
    stats = {"band_height_m": 2 * half, "strips": len(band.strip_centers)}
    if rho > 0:
        poses = leg_poses(path, heading)
        return finish_dubins_plan(
            scenario, pattern, poses, [None] * len(poses), time.perf_counter() - t0, stats
        )
    claimed = swept_sensors(band, path, scenario.centers, scenario.radii)
    return finish_plan(
        scenario,
        pattern,
        path,
        [None] * len(path),
        time.perf_counter() - t0,
        stats,
        claimed=claimed,
    )


def plan_strip(
    scenario: Scenario,
    *,
    progress: Progress | None = None,
    min_band_height_m: float = 0.0,
    **_: object,
) -> Plan:
    """Strip-based benchmark: the tallest boustrophedon over the strips within V_max·T.
    ``min_band_height_m``: a band height known to fit (e.g. the answer for a smaller T)."""
    return _plan_sweep(scenario, "strip", progress, min_band_height_m / 2)


def plan_zigzag(
    scenario: Scenario,
    *,
    progress: Progress | None = None,
    min_band_height_m: float = 0.0,
    **_: object,
) -> Plan:
    """Zig-zag benchmark: the tallest zig-zag over the same strips within V_max·T.
    ``min_band_height_m``: a band height known to fit (e.g. the answer for a smaller T)."""
    return _plan_sweep(scenario, "zigzag", progress, min_band_height_m / 2)
