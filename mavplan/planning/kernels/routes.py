"""Moves on a visiting order (order.py): cheapest insertion, 2-opt and Or-opt on a route.

A route is an int array of node indices into a distance matrix ``dist`` (any metric) whose
first and last entries are the fixed endpoints and never move.
"""

from __future__ import annotations

import numpy as np

IMPROVE_EPS_M = 1e-7  # a route move must save more than this (metres): no cycling on round-off


def route_cheapest_insertion(dist, route, todo):
    """Insert every node of ``todo`` into ``route``, each time the (node, edge) pair of least
    added length (ties: the first node of ``todo``, then the first edge). Returns the route."""
    m, k = len(route), len(todo)
    r = np.empty(m + k, np.int64)
    r[:m] = route
    left = todo.copy()
    for n in range(k, 0, -1):
        best, bi, be = np.inf, 0, 0
        for i in range(n):
            x = left[i]
            for e in range(m - 1):
                cost = dist[x, r[e]] + dist[x, r[e + 1]] - dist[r[e], r[e + 1]]
                if cost < best:
                    best, bi, be = cost, i, e
        for j in range(m, be + 1, -1):
            r[j] = r[j - 1]
        r[be + 1] = left[bi]
        m += 1
        left[bi : n - 1] = left[bi + 1 : n]
    return r


def route_two_opt(dist, route):
    """The best 2-opt move (reverse route[a+1 .. b], which replaces edges (a, a+1) and (b, b+1)
    by (a, b) and (a+1, b+1); ties: the lowest a, then b), made in place if it shortens the
    route by more than IMPROVE_EPS_M. True if it did."""
    m = len(route)
    if m < 4:
        return False
    best, ba, bb = np.inf, 0, 0
    for a in range(m - 1):
        for b in range(a + 1, m - 1):
            delta = (
                dist[route[a], route[b]]
                + dist[route[a + 1], route[b + 1]]
                - dist[route[a], route[a + 1]]
                - dist[route[b], route[b + 1]]
            )
            if delta < best:
                best, ba, bb = delta, a, b
    if best >= -IMPROVE_EPS_M:
        return False
    route[ba + 1 : bb + 1] = route[ba + 1 : bb + 1][::-1].copy()
    return True


def route_or_opt(dist, route, max_run):
    """The best Or-opt move (a run of 1..``max_run`` interior nodes moved, possibly reversed,
    to an edge outside it; ties: shortest run, forward, first run, first edge), made in place
    if it shortens the route by more than IMPROVE_EPS_M. True if it did."""
    m = len(route)
    best, bs, brun, be, brev = -IMPROVE_EPS_M, -1, 0, 0, False
    for run in range(1, min(max_run, m - 2) + 1):
        for rev in (False, True):
            low, ls, le = np.inf, 0, 0
            for f in range(1, m - run):
                last = f + run - 1
                # length saved by cutting the run out and joining its neighbours
                gain = (
                    dist[route[f - 1], route[f]]
                    + dist[route[last], route[last + 1]]
                    - dist[route[f - 1], route[last + 1]]
                )
                for e in range(m - 1):
                    if f - 1 <= e <= last:  # the run's own edges and the two beside it
                        continue
                    head, tail = (route[last], route[f]) if rev else (route[f], route[last])
                    added = (
                        dist[route[e], head]
                        + dist[tail, route[e + 1]]
                        - dist[route[e], route[e + 1]]
                    )
                    if added - gain < low:
                        low, ls, le = added - gain, f, e
            if low < best:
                best, bs, brun, be, brev = low, ls, run, le, rev
    if bs < 0:
        return False
    seg = route[bs : bs + brun].copy()
    if brev:
        seg = seg[::-1].copy()
    rest = np.concatenate((route[:bs], route[bs + brun :]))
    at = be + 1 if be < bs else be + 1 - brun  # position in ``rest`` right after the edge
    route[:at] = rest[:at]
    route[at : at + brun] = seg
    route[at + brun :] = rest[at:]
    return True


def route_improve(dist, route, max_run):
    """2-opt and Or-opt (best improvement) until neither shortens the route, endpoints fixed.
    Returns the improved copy."""
    r = route.copy()
    while True:
        moved = False
        while route_two_opt(dist, r):
            moved = True
        while route_or_opt(dist, r, max_run):
            moved = True
        if not moved:
            return r
