"""Visiting order for an open path with fixed start and end (No-Return-Given-Origin-And-End TSP).

Heuristic (Algorithm 2, line 2 of the paper): *cheapest insertion* builds a path from the start
to the end by repeatedly inserting the (point, edge) pair that adds the least length, then local
search with both endpoints held fixed improves it until neither move helps:

- *2-opt*: reverse a run of interior nodes (replaces two edges), best improvement, O(M²) per pass;
- *Or-opt*: move a run of 1 to 3 consecutive nodes, possibly reversed, to another edge, best
  improvement, O(M²) per pass.

The moves are compiled kernels (``route_*`` in kernels/routes.py). Everything is
deterministic: ties go to the lowest index.

The pieces work on a *route*: an int array of node indices into a distance matrix ``dist``
(any metric), whose first and last entries are the fixed endpoints and never move. They are
public so that incremental planners can insert into and repair routes of their own.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from mavplan.planning import moves


def pairwise_distances(nodes: ArrayLike) -> np.ndarray:
    """Euclidean distance matrix of an (M, 2) array of points, metres."""
    p = np.asarray(nodes, float).reshape(-1, 2)
    return np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1)


def route_length(dist: np.ndarray, route: ArrayLike) -> float:
    """Length of a route (sum of consecutive distances), metres."""
    r = np.asarray(route, int)
    return float(dist[r[:-1], r[1:]].sum())


def cheapest_insertion(dist: np.ndarray, route: ArrayLike, todo: ArrayLike) -> np.ndarray:
    """Insert every node of ``todo`` into ``route``, each time the (node, edge) pair of least added
    length. O(K) steps of O(K·M) each."""
    return moves.route_cheapest_insertion(
        np.ascontiguousarray(dist, float),
        np.asarray(route, np.int64).reshape(-1),
        np.asarray(todo, np.int64).reshape(-1),
    )


def improve(dist: np.ndarray, route: ArrayLike, max_run: int = 3) -> np.ndarray:
    """2-opt and Or-opt (best improvement) until neither shortens the route; endpoints fixed."""
    r = np.asarray(route, np.int64).reshape(-1)
    return moves.route_improve(np.ascontiguousarray(dist, float), r, max_run)


def open_path_order(start: ArrayLike, end: ArrayLike, points: ArrayLike) -> np.ndarray:
    """Visiting order of ``points`` (K, 2) on a short open path start -> ... -> end (metres):
    cheapest insertion, then 2-opt / Or-opt. Returns a permutation of range(K)."""
    pts = np.asarray(points, float).reshape(-1, 2)
    k = len(pts)
    if k <= 1:
        return np.arange(k)
    nodes = np.vstack([np.asarray(start, float).reshape(1, 2), pts, np.reshape(end, (1, 2))])
    dist = pairwise_distances(nodes)
    route = cheapest_insertion(dist, [0, k + 1], np.arange(1, k + 1))
    return improve(dist, route)[1:-1] - 1
