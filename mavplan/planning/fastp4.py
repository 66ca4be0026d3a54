"""Fast (P4): the shortest path from a start through a fixed sequence of disks to an end.

(P4) min Σ_k |q_{k+1} − q_k| over q_k ∈ D_k = {|q − c_k| <= r_k}, q_0 = start, q_{K+1} = end,
is a second-order cone programme with a block-tridiagonal structure. It is solved here by
Clarabel called directly on a conic form built once per K (only the right-hand side depends on
the instance), and every answer is *certified* by its own dual bound:

    g(λ) = Σ_{k=0}^{K+1} φ_k(λ_{k−1} − λ_k),   φ_k(v) = v·c_k − r_k |v|,   λ_{−1} = λ_{K+1} = 0,

which is a lower bound on the optimum for any λ_0..λ_K in the unit disk (weak duality:
|x| >= λ·x for |λ| <= 1, summed by parts, then minimised over each disk). The returned path is
feasible (projected into its disks) and its length is within ``tol`` (relative) of g(λ), hence
of the optimum.

A warm start ``x0`` is first refined by exact per-waypoint updates (each waypoint moved to its
best point between its fixed neighbours, odd and even waypoints alternately, vectorised); when
the certificate closes within a few sweeps, no cone solve is needed.
"""

from __future__ import annotations

from functools import lru_cache

import clarabel
import numpy as np
import scipy.sparse as sp

from mavplan.errors import PlannerBugError

# Clarabel stops at this relative gap; the certificate then checks the requested ``tol``.
_SOLVER_TOL = 1e-11
_WARM_SWEEPS = 12
# Clarabel's static KKT regularisation, tried in turn until the certificate closes
_REGULARIZATION = (1e-8, 1e-11)


def best_points(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, r: np.ndarray, iters: int = 40
) -> tuple[np.ndarray, np.ndarray]:
    """The point p of the disk (c, r) minimising |a − p| + |p − b|, and that length (m).

    The exact per-waypoint update of (P4), vectorised: a, b, c broadcast with a trailing axis of
    2, r with their leading shape. When the segment a–b meets the disk, p is the segment's
    point nearest to c; otherwise p is on the circle, on the arc between the directions from c
    to a and to b, where the length's derivative in the angle changes sign once (Alhazen's
    reflection condition): Newton steps kept inside a shrinking bracket, to machine precision.
    """
    a, b, c, r = (np.asarray(x, float) for x in (a, b, c, r))
    shape = np.broadcast_shapes(a.shape, b.shape, c.shape, (*r.shape, 2))
    a, b, c = (np.broadcast_to(x, shape) for x in (a, b, c))
    r = np.broadcast_to(r, shape[:-1])
    ab = b - a
    dd = np.einsum("...i,...i->...", ab, ab)
    t = np.clip(np.einsum("...i,...i->...", c - a, ab) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    near = a + t[..., None] * ab
    off = near - c
    inside = np.einsum("...i,...i->...", off, off) <= r * r
    lo = np.arctan2(a[..., 1] - c[..., 1], a[..., 0] - c[..., 0])
    span = np.arctan2(b[..., 1] - c[..., 1], b[..., 0] - c[..., 0]) - lo
    span = (span + np.pi) % (2 * np.pi) - np.pi
    lo = np.where(span < 0, lo + span, lo)
    hi = lo + np.abs(span)
    th = 0.5 * (lo + hi)
    ax, ay, bx, by = (
        a[..., 0] - c[..., 0],
        a[..., 1] - c[..., 1],
        b[..., 0] - c[..., 0],
        b[..., 1] - c[..., 1],
    )
    r2 = r * r
    for _ in range(iters):
        nx, ny = r * np.cos(th), r * np.sin(th)
        ux, uy, vx, vy = nx - ax, ny - ay, nx - bx, ny - by
        la = np.maximum(np.hypot(ux, uy), 1e-300)
        lb = np.maximum(np.hypot(vx, vy), 1e-300)
        ga, gb = (uy * nx - ux * ny) / la, (vy * nx - vx * ny) / lb
        g = ga + gb
        h = (r2 - ux * nx - uy * ny - ga * ga) / la + (r2 - vx * nx - vy * ny - gb * gb) / lb
        lo = np.where(g < 0, th, lo)
        hi = np.where(g < 0, hi, th)
        newton = th - g / np.where(h > 0, h, 1.0)
        step = np.where((h > 0) & (newton > lo) & (newton < hi), newton, 0.5 * (lo + hi))
        done = (np.abs(step - th) <= 1e-13) | inside
        th = step
        if done.all():
            break
    circle = c + r[..., None] * np.stack((np.cos(th), np.sin(th)), axis=-1)
    p = np.where(inside[..., None], near, circle)
    pa, pb = p - a, b - p
    cost = np.sqrt(np.einsum("...i,...i->...", pa, pa)) + np.sqrt(
        np.einsum("...i,...i->...", pb, pb)
    )
    return p, cost


def phi(v: np.ndarray, c: np.ndarray, r: np.ndarray) -> np.ndarray:
    """φ(v) = min over the disk (c, r) of v·q = v·c − r|v|; arrays broadcast on a trailing 2."""
    return np.einsum("...i,...i->...", v, c) - r * np.sqrt(np.einsum("...i,...i->...", v, v))


def dual_terms(
    start: np.ndarray, end: np.ndarray, centers: np.ndarray, radii: np.ndarray, lam: np.ndarray
) -> np.ndarray:
    """The K + 2 terms φ_k(λ_{k−1} − λ_k) of the dual bound g(λ) (start, disks, end), metres."""
    z = np.zeros((1, 2))
    lam = np.asarray(lam, float).reshape(-1, 2)
    force = np.diff(np.vstack((z, lam, z)), axis=0) * -1.0
    c = np.vstack((start, centers, end))
    r = np.concatenate(([0.0], radii, [0.0]))
    return phi(force, c, r)


def into_disks(q: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Each point moved radially onto its disk if it lies outside (a hair inside, in fact)."""
    d = q - centers
    n = np.sqrt(np.einsum("ij,ij->i", d, d))
    scale = np.where(n > radii, radii / np.where(n > 0, n, 1.0) * (1 - 1e-15), 1.0)
    return centers + d * scale[:, None]


def path_with_ends(start: np.ndarray, end: np.ndarray, q: np.ndarray) -> np.ndarray:
    return np.vstack((start, q, end))


def directions(path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Segment lengths (M − 1,) and unit directions (zero for zero-length segments)."""
    d = np.diff(path, axis=0)
    n = np.sqrt(np.einsum("ij,ij->i", d, d))
    u = d / np.where(n > 0, n, 1.0)[:, None]
    return n, u


@lru_cache(maxsize=256)
def _structure(k: int):
    """Constant part of the conic form for K disks: A (CSC), objective q, cone list."""
    nq, nt = 2 * k, k + 1
    rows, cols, vals = [], [], []
    seg = np.arange(k + 1)
    # segment cone k: s = (t_k, q_{k+1} − q_k) = b − A x
    rows.append(3 * seg)
    cols.append(nq + seg)
    vals.append(-np.ones(k + 1))
    for d in (0, 1):
        nxt = seg[seg < k]  # q_{k+1} is a variable
        rows.append(3 * nxt + 1 + d)
        cols.append(2 * nxt + d)
        vals.append(-np.ones(len(nxt)))
        prv = seg[seg > 0]  # q_k is a variable
        rows.append(3 * prv + 1 + d)
        cols.append(2 * (prv - 1) + d)
        vals.append(np.ones(len(prv)))
        # disk cone j: s = (r_j, q_j − c_j)
        j = np.arange(k)
        rows.append(3 * (k + 1) + 3 * j + 1 + d)
        cols.append(2 * j + d)
        vals.append(-np.ones(k))
    m = 3 * (2 * k + 1)
    a = sp.csc_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(m, nq + nt)
    )
    p = sp.csc_matrix((nq + nt, nq + nt))
    obj = np.concatenate((np.zeros(nq), np.ones(nt)))
    cones = [clarabel.SecondOrderConeT(3)] * (2 * k + 1)
    return p, obj, a, cones


def _settings(regularization: float = 1e-8):
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.tol_gap_abs = _SOLVER_TOL
    s.tol_gap_rel = _SOLVER_TOL
    s.tol_feas = 1e-10
    s.max_iter = 100
    # near-degenerate instances (waypoints a micrometre apart) need a cleaner dual than the
    # default refinement gives for the certificate to close
    s.iterative_refinement_reltol = 1e-16
    s.iterative_refinement_abstol = 1e-16
    s.iterative_refinement_max_iter = 20
    s.static_regularization_constant = regularization
    return s


def _cone_solve(
    start: np.ndarray,
    end: np.ndarray,
    centers: np.ndarray,
    radii: np.ndarray,
    regularization: float = 1e-8,
) -> tuple[np.ndarray, np.ndarray]:
    """Clarabel on the prebuilt conic form, in coordinates shifted to the start and scaled to
    unit size. Returns waypoints (K, 2) and dual directions λ (K + 1, 2)."""
    k = len(centers)
    scale = max(
        float(np.abs(end - start).max()),
        float((np.abs(centers - start).max(axis=1) + radii).max()),
        1e-300,
    )
    s, e = np.zeros(2), (end - start) / scale
    c, r = (centers - start) / scale, radii / scale
    p, obj, a, cones = _structure(k)
    b = np.zeros(3 * (2 * k + 1))
    seg_b = b[: 3 * (k + 1)].reshape(k + 1, 3)
    seg_b[-1, 1:] += e
    seg_b[0, 1:] -= s
    disk_b = b[3 * (k + 1) :].reshape(k, 3)
    disk_b[:, 0] = r
    disk_b[:, 1:] = -c
    sol = clarabel.DefaultSolver(p, obj, a, b, cones, _settings(regularization)).solve()
    x, z = np.asarray(sol.x), np.asarray(sol.z)
    q = x[: 2 * k].reshape(k, 2) * scale + start
    lam = -z[: 3 * (k + 1)].reshape(k + 1, 3)[:, 1:]
    return q, lam


def unit_ball(lam: np.ndarray) -> np.ndarray:
    """λ scaled into the unit disk row by row (dual feasibility)."""
    n = np.sqrt(np.einsum("ij,ij->i", lam, lam))
    return lam / np.maximum(n, 1.0)[:, None]


def certify(
    start: np.ndarray,
    end: np.ndarray,
    centers: np.ndarray,
    radii: np.ndarray,
    q: np.ndarray,
    lam: np.ndarray,
) -> tuple[float, float]:
    """Length of the path through ``q`` and the dual bound g(λ) (λ made feasible), metres."""
    n, _u = directions(path_with_ends(start, end, q))
    return float(n.sum()), float(dual_terms(start, end, centers, radii, unit_ball(lam)).sum())


def lower_bound(
    start: np.ndarray, end: np.ndarray, centers: np.ndarray, radii: np.ndarray, q: np.ndarray
) -> float:
    """A lower bound on (P4) for this order: g(λ) at the directions of the path through the
    waypoints ``q`` (K, 2), which need not lie in their disks, metres."""
    path = path_with_ends(start, end, q)
    return float(dual_terms(start, end, centers, radii, unit_ball(_lam_from_path(path))).sum())


def _sweep(path: np.ndarray, centers: np.ndarray, radii: np.ndarray, parity: int) -> None:
    """Move every other waypoint (1-based index parity) to its best point between its fixed
    neighbours, in place."""
    idx = np.arange(1 + parity, len(path) - 1, 2)
    if len(idx):
        path[idx], _ = best_points(path[idx - 1], path[idx + 1], centers[idx - 1], radii[idx - 1])


def _lam_from_path(path: np.ndarray) -> np.ndarray:
    """Dual guess from a primal path: the segment directions, a zero-length segment taking
    its neighbour's direction."""
    n, u = directions(path)
    zero = n <= 1e-12 * max(1.0, float(n.sum()))
    if zero.any() and not zero.all():
        good = np.flatnonzero(~zero)
        nearest = good[np.clip(np.searchsorted(good, np.arange(len(n))), 0, len(good) - 1)]
        u = np.where(zero[:, None], u[nearest], u)
    return u


def _warm(
    start: np.ndarray,
    end: np.ndarray,
    centers: np.ndarray,
    radii: np.ndarray,
    x0: np.ndarray,
    tol: float,
) -> tuple[np.ndarray, float] | None:
    path = path_with_ends(start, end, into_disks(np.asarray(x0, float), centers, radii))
    for _ in range(_WARM_SWEEPS):
        _sweep(path, centers, radii, 0)
        _sweep(path, centers, radii, 1)
        q = path[1:-1]
        length, lower = certify(start, end, centers, radii, q, _lam_from_path(path))
        if length - lower <= tol * length:
            return q.copy(), length
    return None


def shortest_path_through_disks(
    start: np.ndarray,
    end: np.ndarray,
    centers: np.ndarray,
    radii: np.ndarray,
    *,
    x0: np.ndarray | None = None,
    tol: float = 1e-9,
) -> tuple[np.ndarray, float]:
    """Solve (P4) for disks visited in the given order: waypoints (K, 2) and the length (m).

    ``start``/``end`` are (2,) points, ``centers`` (K, 2) and ``radii`` (K,) metres. ``x0`` is
    an optional (K, 2) warm start. The length is certified within ``tol`` relative of the
    optimum by the dual bound described in the module docstring.
    """
    start = np.asarray(start, float).reshape(2)
    end = np.asarray(end, float).reshape(2)
    centers = np.asarray(centers, float).reshape(-1, 2)
    radii = np.asarray(radii, float).reshape(-1)
    if len(centers) != len(radii):
        raise ValueError(f"{len(centers)} centers but {len(radii)} radii")
    if len(centers) == 0:
        return np.zeros((0, 2)), float(np.linalg.norm(end - start))
    if x0 is not None:
        warm = _warm(start, end, centers, radii, x0, tol)
        if warm is not None:
            return warm
    for regularization in _REGULARIZATION:
        q, lam = _cone_solve(start, end, centers, radii, regularization)
        q = into_disks(q, centers, radii)
        length, lower = certify(start, end, centers, radii, q, lam)
        if length - lower <= tol * length + 1e-9:
            return q, length
    raise PlannerBugError(
        f"(P4) with {len(centers)} disks: gap {length - lower:.3g} m not certified "
        f"within {tol:g} of the length {length:.9g} m"
    )
