"""(P4) in a steady wind: the quickest path start -> q_1 -> ... -> q_K -> end, q_k in disk k.

Each leg v_k = q_{k+1} − q_k takes t(v_k), the convex gauge of ``mavplan.wind.LegTimer``:
t >= |v| / V_max and D·t >= |L v| − w·v. Costs are in metres of budget, V_max·t (the still-air
length where the wind is calm), so the budget stays V_max·T. The programme is an SOCP:

    minimise Σ e_k  subject to  e_k >= |v_k|,  (D / V_max)·e_k + w·v_k >= |L v_k|,
                                |q_k − c_k| <= r_k.

``"cvxpy"`` builds it with cvxpy (the reference, as touring.py does for still air); ``"fast"``
hands the same cones to Clarabel directly. Both return waypoints projected into their disks and
the cost recomputed from them, so the referee agrees.
"""

from __future__ import annotations

import functools
import threading
from typing import Any

import clarabel
import numpy as np
import scipy.sparse as sp

from mavplan.errors import InputError, PlannerBugError
from mavplan.planning.touring import SOLVERS, project_into_disks
from mavplan.wind import LegTimer


def _scale(start: np.ndarray, end: np.ndarray, c: np.ndarray, r: np.ndarray) -> float:
    return max(1.0, float(np.abs(np.vstack([c - start, end - start])).max()), float(r.max()))


@functools.lru_cache(maxsize=64)
def build_wind_p4(k: int, timer: LegTimer) -> tuple[Any, dict[str, Any]]:
    """The parametrised cvxpy problem (P4) in ``timer``'s wind for K disks, as the SOCP above,
    and its parameters and variable: in units of the scale about the start (which is 0),
    ``end`` (2,), ``centers`` (K, 2), ``radii`` (K,); the variable ``q`` (K, 2). It is DPP, so
    cvxpy compiles it once per K and wind, as ``touring.build_p4`` in still air."""
    import cvxpy as cp

    ell, w, d = timer.cone
    end = cp.Parameter(2, name="end")
    centers = cp.Parameter((k, 2), name="centers")
    radii = cp.Parameter(k, nonneg=True, name="radii")
    q, e = cp.Variable((k, 2), name="q"), cp.Variable(k + 1, name="e")
    path = cp.vstack([np.zeros((1, 2)), q, cp.reshape(end, (1, 2), order="C")])
    legs = path[1:] - path[:-1]
    problem = cp.Problem(
        cp.Minimize(cp.sum(e)),
        [
            cp.norm(legs, 2, axis=1) <= e,
            cp.norm(legs @ ell.T, 2, axis=1) <= (d / timer.v_max_m_s) * e + legs @ w,
            cp.norm(q - centers, 2, axis=1) <= radii,
        ],
    )
    return problem, {"end": end, "centers": centers, "radii": radii, "q": q}


def _solve_cvxpy(timer: LegTimer, start, end, c, r) -> np.ndarray:
    import cvxpy as cp

    scale = _scale(start, end, c, r)
    problem, v = build_wind_p4(len(c), timer)
    v["end"].value = (end - start) / scale
    v["centers"].value = (c - start) / scale
    v["radii"].value = r / scale
    try:
        problem.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as exc:
        raise PlannerBugError(f"(P4) in wind with {len(c)} disks: Clarabel failed: {exc}") from None
    if problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or v["q"].value is None:
        raise PlannerBugError(
            f"(P4) in wind with {len(c)} disks: Clarabel returned {problem.status}"
        )
    return start + v["q"].value * scale


def _settings() -> clarabel.DefaultSettings:
    s = clarabel.DefaultSettings()
    s.verbose = False
    s.presolve_enable = False  # keeps the solver's data updatable (_solver)
    s.tol_gap_abs = s.tol_gap_rel = 1e-10
    s.tol_feas = 1e-10
    return s


def _structure(k: int, timer: LegTimer) -> tuple[sp.csc_matrix, np.ndarray, list]:
    """The conic form's constant part for K disks: A (CSC), objective, cones. x = (q_1..q_K,
    e_0..e_K); leg j is v_j = p_{j+1} − p_j = G_j x + g_j (p_0 = start, p_{K+1} = end); each
    cone is s = b − A x: the cap (e_j, v_j), the air ((D/V) e_j + w·v_j, L v_j), the disks
    (r_i, q_i − c_i)."""
    ell, w, d = timer.cone
    nq, n = 2 * k, 3 * k + 1
    gm = np.zeros((k + 1, 2, n))
    j = np.arange(k)
    for dim in (0, 1):
        gm[j, dim, 2 * j + dim] = 1.0
        gm[j + 1, dim, 2 * j + dim] = -1.0
    pick_e = np.zeros((k + 1, n))
    pick_e[np.arange(k + 1), nq + np.arange(k + 1)] = 1.0
    legs = np.concatenate(
        (
            -pick_e[:, None, :],
            -gm,
            (-(d / timer.v_max_m_s) * pick_e - np.einsum("i,jin->jn", w, gm))[:, None, :],
            -np.einsum("ai,jin->jan", ell, gm),
        ),
        axis=1,
    )
    disks = np.zeros((k, 3, n))
    disks[j, 1, 2 * j] = disks[j, 2, 2 * j + 1] = -1.0
    a = sp.csc_matrix(np.concatenate((legs.reshape(-1, n), disks.reshape(-1, n))))
    obj = np.concatenate((np.zeros(nq), np.ones(k + 1)))
    return a, obj, [clarabel.SecondOrderConeT(3)] * (3 * k + 2)


_SOLVERS = threading.local()


def _solver(k: int, timer: LegTimer) -> clarabel.DefaultSolver:
    """This thread's Clarabel solver for K disks in ``timer``'s wind, set up (equilibrated,
    factorised symbolically) once: each solve only replaces b, which is all that differs."""
    cache = _SOLVERS.__dict__.setdefault("by_shape", {})
    key = (k, timer)
    if key not in cache:
        if len(cache) >= 64:
            cache.clear()
        a, obj, cones = _structure(k, timer)
        n = a.shape[1]
        cache[key] = clarabel.DefaultSolver(
            sp.csc_matrix((n, n)), obj, a, np.zeros(a.shape[0]), cones, _settings()
        )
    return cache[key]


def _solve_fast(timer: LegTimer, start, end, c, r) -> np.ndarray:
    """Clarabel on the conic form of ``_structure``; only the right-hand side b is built here."""
    k = len(c)
    ell, w, _ = timer.cone
    scale = _scale(start, end, c, r)
    g = np.zeros((k + 1, 2))
    g[k] = (end - start) / scale
    legs_b = np.concatenate((np.zeros((k + 1, 1)), g, (g @ w)[:, None], g @ ell.T), axis=1)
    disks_b = np.concatenate(((r / scale)[:, None], -(c - start) / scale), axis=1)
    b = np.concatenate((legs_b.reshape(-1), disks_b.reshape(-1)))
    solver = _solver(k, timer)
    solver.update(b=b)
    sol = solver.solve()
    if str(sol.status) not in ("Solved", "AlmostSolved"):
        raise PlannerBugError(f"(P4) in wind with {k} disks: Clarabel returned {sol.status}")
    return start + np.asarray(sol.x[: 2 * k]).reshape(k, 2) * scale


def solve_wind_p4(
    timer: LegTimer, start, end, centers, radii, solver: str = "fast"
) -> tuple[np.ndarray, float]:
    """Waypoints (K, 2) inside the disks, visited in the given order, and the cost (m: V_max
    times the flight time) of start -> waypoints -> end in ``timer``'s wind."""
    s, e = np.asarray(start, float).reshape(2), np.asarray(end, float).reshape(2)
    c, r = np.asarray(centers, float).reshape(-1, 2), np.asarray(radii, float).reshape(-1)
    if solver not in SOLVERS:
        raise InputError(f"unknown (P4) solver {solver!r} (choose from {', '.join(SOLVERS)})")
    if len(c) == 0:
        q = np.zeros((0, 2))
    else:
        q = (_solve_cvxpy if solver == "cvxpy" else _solve_fast)(timer, s, e, c, r)
        q = project_into_disks(q, c, r)
    return q, timer.v_max_m_s * timer.path_time(np.vstack([s, q, e]))
