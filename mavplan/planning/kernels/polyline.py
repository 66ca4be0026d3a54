"""Moves on a path through disks (search.py, cetsp.py): the best waypoint of a disk between two
points, 2-opt, Or-opt, touring sweeps, insertion by weight per added length, exchange, and the
drop of waypoints the rest of the path makes redundant.

A path is an (M, 2) float array: the start, one waypoint per disk of the visiting sequence, the
end (metres). ``seq`` is the matching (M,) int array of disk indices, −1 at the two ends. Every
move keeps the other waypoints fixed and re-optimises only the moved one, so each score is the
exact length of a real path and an upper bound of what (P4) then achieves for the same order.
"""

from __future__ import annotations

import math

import numpy as np

# A disk counts as entered when a segment passes within r + COVER_TOL_M of its centre. Half the
# referee's tolerance (geometry.BOUNDARY_TOL_M), so whatever the search counts, the referee counts.
COVER_TOL_M = 0.5e-6


def best_point(ax, ay, bx, by, cx, cy, r):
    """The point p of the disk (c, r) minimising |a − p| + |p − b|: returns (px, py, length).

    When the segment a–b meets the disk, p is its point nearest to c. Otherwise p lies on the
    arc between the directions from c to a and to b, where the derivative of the length changes
    sign once (the reflection condition of Alhazen's problem): bracketed Newton on the angle.
    """
    dx, dy = bx - ax, by - ay
    dd = dx * dx + dy * dy
    t = 0.0
    if dd > 0.0:
        t = min(max(((cx - ax) * dx + (cy - ay) * dy) / dd, 0.0), 1.0)
    qx, qy = ax + t * dx, ay + t * dy
    if math.hypot(qx - cx, qy - cy) <= r:
        return qx, qy, math.sqrt(dd)
    if r <= 0.0:
        return cx, cy, math.hypot(cx - ax, cy - ay) + math.hypot(bx - cx, by - cy)
    lo = math.atan2(ay - cy, ax - cx)
    span = math.atan2(by - cy, bx - cx) - lo
    if span > math.pi:
        span -= 2.0 * math.pi
    elif span < -math.pi:
        span += 2.0 * math.pi
    if span < 0.0:
        lo += span
        span = -span
    hi = lo + span
    th = lo + 0.5 * span
    r2 = r * r
    for _ in range(40):
        nx, ny = r * math.cos(th), r * math.sin(th)
        ux, uy = cx + nx - ax, cy + ny - ay
        vx, vy = cx + nx - bx, cy + ny - by
        la = max(math.hypot(ux, uy), 1e-300)
        lb = max(math.hypot(vx, vy), 1e-300)
        ga = (uy * nx - ux * ny) / la
        gb = (vy * nx - vx * ny) / lb
        g = ga + gb
        h = (r2 - ux * nx - uy * ny - ga * ga) / la + (r2 - vx * nx - vy * ny - gb * gb) / lb
        if g < 0.0:
            lo = th
        else:
            hi = th
        nt = 0.5 * (lo + hi)
        if h > 0.0:
            cand = th - g / h
            if lo < cand < hi:
                nt = cand
        if abs(nt - th) <= 1e-14 * (1.0 + abs(th)):
            th = nt
            break
        th = nt
    px, py = cx + r * math.cos(th), cy + r * math.sin(th)
    return px, py, math.hypot(px - ax, py - ay) + math.hypot(bx - px, by - py)


def _dist(p, i, j):
    return math.hypot(p[i, 0] - p[j, 0], p[i, 1] - p[j, 1])


def _best_between(p, v, centers, radii, d):
    """``best_point`` of disk ``d`` between the path's points v − 1 and v + 1."""
    cx, cy = centers[d, 0], centers[d, 1]
    return best_point(p[v - 1, 0], p[v - 1, 1], p[v + 1, 0], p[v + 1, 1], cx, cy, radii[d])


def path_length(p):
    """Length of an (M, 2) polyline, metres."""
    total = 0.0
    for i in range(len(p) - 1):
        total += _dist(p, i, i + 1)
    return total


def segment_gap(ax, ay, bx, by, cx, cy):
    """Distance from c to the segment a–b and the parameter t ∈ [0, 1] of the nearest point."""
    dx, dy = bx - ax, by - ay
    dd = dx * dx + dy * dy
    t = 0.0
    if dd > 0.0:
        t = min(max(((cx - ax) * dx + (cy - ay) * dy) / dd, 0.0), 1.0)
    return math.hypot(ax + t * dx - cx, ay + t * dy - cy), t


def _segments(p):
    """The length of each segment of path p: entry j is |p[j] − p[j + 1]| (m)."""
    seg = np.empty(max(len(p) - 1, 0))
    for j in range(len(p) - 1):
        seg[j] = _dist(p, j, j + 1)
    return seg


def two_opt(p, seq, eps):
    """First-improvement 2-opt on the interior of an open path (ends fixed), in place.
    Waypoints move with their disks and are not re-optimised. Returns the length saved."""
    m = len(p)
    saved = 0.0
    seg = _segments(p)  # the segments' lengths, made again after each move
    improved = True
    while improved:
        improved = False
        for i in range(m - 3):
            dij = seg[i]
            for j in range(i + 2, m - 1):
                gain = dij + seg[j] - _dist(p, i, j) - _dist(p, i + 1, j + 1)
                if gain > eps:
                    lo, hi = i + 1, j
                    while lo < hi:
                        for c in range(2):
                            p[lo, c], p[hi, c] = p[hi, c], p[lo, c]
                        seq[lo], seq[hi] = seq[hi], seq[lo]
                        lo += 1
                        hi -= 1
                    saved += gain
                    improved = True
                    seg = _segments(p)
                    dij = seg[i]
    return saved


def _move_vertex(p, seq, v, j, px, py):
    """Take vertex v out and put it, at (px, py), into the gap (j, j + 1) of the old indexing."""
    d = seq[v]
    if j > v:
        for k in range(v, j):
            p[k, 0], p[k, 1], seq[k] = p[k + 1, 0], p[k + 1, 1], seq[k + 1]
        at = j
    else:
        for k in range(v, j + 1, -1):
            p[k, 0], p[k, 1], seq[k] = p[k - 1, 0], p[k - 1, 1], seq[k - 1]
        at = j + 1
    p[at, 0], p[at, 1], seq[at] = px, py, d


def or_opt(p, seq, centers, radii, eps):
    """Relocate single disks to the gap where their re-optimised waypoint saves most length
    (their own gap included, which re-optimises the waypoint in place), in place, until no move
    saves more than ``eps``. Returns the length saved."""
    m = len(p)
    saved = 0.0
    seg = _segments(p)  # the segments' lengths, made again after each move
    near = np.empty(m)  # each point's distance to the moved disk's centre
    improved = True
    while improved:
        improved = False
        for v in range(1, m - 1):
            d = seq[v]
            cx, cy, r = centers[d, 0], centers[d, 1], radii[d]
            here = _dist(p, v - 1, v) + _dist(p, v, v + 1)
            ipx, ipy, icost = best_point(
                p[v - 1, 0], p[v - 1, 1], p[v + 1, 0], p[v + 1, 1], cx, cy, r
            )
            saving = here - _dist(p, v - 1, v + 1)
            best_gain, best_j, bx, by = here - icost, -1, ipx, ipy
            for k in range(m):
                near[k] = math.hypot(p[k, 0] - cx, p[k, 1] - cy)
            for j in range(m - 1):
                if j == v - 1 or j == v:
                    continue
                lb = near[j] + near[j + 1] - 2.0 * r - seg[j]
                if saving - lb <= best_gain:
                    continue
                qx, qy, cost = best_point(p[j, 0], p[j, 1], p[j + 1, 0], p[j + 1, 1], cx, cy, r)
                gain = saving - (cost - seg[j])
                if gain > best_gain:
                    best_gain, best_j, bx, by = gain, j, qx, qy
            if best_gain > eps:
                if best_j < 0:
                    p[v, 0], p[v, 1] = bx, by
                else:
                    _move_vertex(p, seq, v, best_j, bx, by)
                saved += best_gain
                improved = True
                seg = _segments(p)
    return saved


def touring(p, seq, centers, radii, rtol, max_sweeps):
    """Gauss–Seidel sweeps re-optimising each waypoint between its neighbours, in place, until a
    sweep saves less than ``rtol`` of the length. Returns the length saved."""
    saved = 0.0
    for _ in range(max_sweeps):
        sweep = 0.0
        for v in range(1, len(p) - 1):
            d = seq[v]
            px, py, cost = _best_between(p, v, centers, radii, d)
            here = _dist(p, v - 1, v) + _dist(p, v, v + 1)
            if cost < here:
                p[v, 0], p[v, 1] = px, py
                sweep += here - cost
        saved += sweep
        if sweep <= rtol * path_length(p):
            break
    return saved


def insert_crossed(p, seq, centers, radii, cand):
    """Give each candidate disk that the path already enters a waypoint on the entering segment
    (the point nearest its centre): the length does not change and later re-optimisations keep
    the disk. Returns the new (path, seq) and a mask of the candidates taken."""
    n = len(cand)
    taken = np.zeros(n, np.bool_)
    seg_of = np.full(n, -1, np.int64)
    key = np.empty(n)
    qs = np.empty((n, 2))
    m = len(p)
    count = 0
    for k in range(n):
        d = cand[k]
        for s in range(m - 1):
            g, t = segment_gap(
                p[s, 0], p[s, 1], p[s + 1, 0], p[s + 1, 1], centers[d, 0], centers[d, 1]
            )
            if g <= radii[d] + COVER_TOL_M:
                taken[k] = True
                seg_of[k] = s
                key[k] = s + t
                qs[k, 0] = p[s, 0] + t * (p[s + 1, 0] - p[s, 0])
                qs[k, 1] = p[s, 1] + t * (p[s + 1, 1] - p[s, 1])
                count += 1
                break
    if count == 0:
        return p, seq, taken
    keys = np.empty(m + count)
    allp = np.empty((m + count, 2))
    alls = np.empty(m + count, np.int64)
    for i in range(m):
        keys[i] = i
        allp[i, 0], allp[i, 1], alls[i] = p[i, 0], p[i, 1], seq[i]
    c = m
    for k in range(n):
        if taken[k]:
            keys[c] = key[k] if key[k] < m - 1 else m - 1.5
            allp[c, 0], allp[c, 1], alls[c] = qs[k, 0], qs[k, 1], cand[k]
            c += 1
    order = np.argsort(keys, kind="mergesort")
    return allp[order].copy(), alls[order].copy(), taken


def detour(p, g, d, centers, radii):
    """Best waypoint for disk d inserted into the gap (g, g + 1) of path p and the length it adds:
    (x, y, added length)."""
    x, y, cost = best_point(
        p[g, 0], p[g, 1], p[g + 1, 0], p[g + 1, 1], centers[d, 0], centers[d, 1], radii[d]
    )
    return x, y, cost - _dist(p, g, g + 1)


def detour_bound(p, g, d, centers, radii):
    """A cheap lower bound of the length ``detour`` adds (triangle inequality)."""
    cx, cy = centers[d, 0], centers[d, 1]
    return (
        math.hypot(p[g, 0] - cx, p[g, 1] - cy)
        + math.hypot(p[g + 1, 0] - cx, p[g + 1, 1] - cy)
        - 2.0 * radii[d]
        - _dist(p, g, g + 1)
    )


def fill(p, seq, centers, radii, weights, cand, budget, power, noise):
    """Insert candidate disks one at a time, each time the one with the best weight^power per
    added length (waypoint optimised between its fixed neighbours) that keeps the length within
    ``budget``; ``noise`` (one factor per candidate) multiplies the scores, to randomise.
    Returns the new (path, seq) and the mask of candidates inserted."""
    n = len(cand)
    m = len(p)
    cap = m + n
    pp = np.empty((cap, 2))
    ss = np.empty(cap, np.int64)
    pp[:m] = p
    ss[:m] = seq
    length = path_length(p)
    delta = np.full((n, cap), np.inf)
    qx = np.empty((n, cap))
    qy = np.empty((n, cap))
    taken = np.zeros(n, np.bool_)
    for k in range(n):
        for g in range(m - 1):
            # the length only grows while filling: a gap that cannot fit now never will
            if length + detour_bound(pp, g, cand[k], centers, radii) <= budget:
                qx[k, g], qy[k, g], delta[k, g] = detour(pp, g, cand[k], centers, radii)
    while True:
        best, bk, bg = -1.0, -1, -1
        for k in range(n):
            if taken[k]:
                continue
            wk = weights[cand[k]] ** power * noise[k]
            for g in range(m - 1):
                dl = delta[k, g]
                if length + dl <= budget:
                    score = wk / max(dl, 1e-12)
                    if score > best:
                        best, bk, bg = score, k, g
        if bk < 0:
            break
        taken[bk] = True
        length += delta[bk, bg]
        # open position bg + 1 in the path and in the per-gap tables
        for i in range(m, bg + 1, -1):
            pp[i, 0], pp[i, 1], ss[i] = pp[i - 1, 0], pp[i - 1, 1], ss[i - 1]
        pp[bg + 1, 0], pp[bg + 1, 1], ss[bg + 1] = qx[bk, bg], qy[bk, bg], cand[bk]
        m += 1
        for k in range(n):
            if taken[k]:
                continue
            for g in range(m - 2, bg + 1, -1):
                delta[k, g], qx[k, g], qy[k, g] = delta[k, g - 1], qx[k, g - 1], qy[k, g - 1]
            for g in range(bg, bg + 2):
                delta[k, g] = np.inf
                if length + detour_bound(pp, g, cand[k], centers, radii) <= budget:
                    qx[k, g], qy[k, g], delta[k, g] = detour(pp, g, cand[k], centers, radii)
    return pp[:m].copy(), ss[:m].copy(), taken


def swap(p, seq, centers, radii, weights, cand, budget):
    """Best single exchange of a sequence disk for an outside candidate: the candidate's
    waypoint goes into the best gap of the path without the removed disk (with its neighbours
    fixed). Improving means more weight within ``budget``, or the same weight and shorter.
    Returns (position, candidate index, gap, x, y) of the best exchange, position −1 if none."""
    m = len(p)
    n = len(cand)
    length = path_length(p)
    saving = np.empty(m)
    slack = budget - length
    for v in range(1, m - 1):
        saving[v] = _dist(p, v - 1, v) + _dist(p, v, v + 1) - _dist(p, v - 1, v + 1)
        slack = max(slack, budget - length + saving[v])
    # per candidate, the three cheapest gaps of the current path (among those that may fit)
    top = np.full((n, 3), -1, np.int64)
    topd = np.full((n, 3), np.inf)
    topx = np.empty((n, 3))
    topy = np.empty((n, 3))
    for k in range(n):
        for g in range(m - 1):
            if detour_bound(p, g, cand[k], centers, radii) > slack:
                continue
            x, y, dl = detour(p, g, cand[k], centers, radii)
            for s in range(3):
                if dl < topd[k, s]:
                    for t in range(2, s, -1):
                        top[k, t], topd[k, t] = top[k, t - 1], topd[k, t - 1]
                        topx[k, t], topy[k, t] = topx[k, t - 1], topy[k, t - 1]
                    top[k, s], topd[k, s], topx[k, s], topy[k, s] = g, dl, x, y
                    break
    bw, bl, bv, bk, bg, bx, by = 0.0, 0.0, -1, -1, -1, 0.0, 0.0
    min_gain = 1e-9 * max(1.0, length)
    for v in range(1, m - 1):
        wv = weights[seq[v]]
        for k in range(n):
            dw = weights[cand[k]] - wv
            if dw < bw - 1e-12 or dw < -1e-12:  # cannot beat the best, or loses weight
                continue
            # cheapest gap away from v, or the merged gap (v − 1, v + 1)
            dl, g, x, y = np.inf, -1, 0.0, 0.0
            for s in range(3):
                if top[k, s] >= 0 and top[k, s] != v - 1 and top[k, s] != v:
                    dl, g, x, y = topd[k, s], top[k, s], topx[k, s], topy[k, s]
                    break
            d = cand[k]
            # the merged gap's detour only where its bound (below the detour) could make it the
            # cheapest gap within the budget and the best exchange yet: else the exchange is
            # kept by neither that gap nor any gap dearer than the bound
            bound = (
                math.hypot(p[v - 1, 0] - centers[d, 0], p[v - 1, 1] - centers[d, 1])
                + math.hypot(p[v + 1, 0] - centers[d, 0], p[v + 1, 1] - centers[d, 1])
                - 2.0 * radii[d]
                - _dist(p, v - 1, v + 1)
            )
            if bound < dl:
                low = length - saving[v] + bound
                if low > budget or (dw <= bw + 1e-12 and length - low <= bl):
                    continue
                mx, my, mcost = _best_between(p, v, centers, radii, d)
                mdl = mcost - _dist(p, v - 1, v + 1)
                if mdl < dl:
                    dl, g, x, y = mdl, v - 1, mx, my
            new_len = length - saving[v] + dl
            if new_len > budget:
                continue
            gl = length - new_len
            improving = dw > 1e-12 or gl > min_gain
            better = dw > bw + 1e-12 or (dw >= bw - 1e-12 and gl > bl)
            if improving and better:
                bw, bl, bv, bk, bg, bx, by = dw, gl, v, k, g, x, y
    return bv, bk, bg, bx, by


def _enters(p, i, j, centers, radii, d):
    g, _t = segment_gap(p[i, 0], p[i, 1], p[j, 0], p[j, 1], centers[d, 0], centers[d, 1])
    return g <= radii[d] + COVER_TOL_M


def drop_redundant(p, seq, centers, radii, disks):
    """Remove waypoints whose removal leaves every disk of ``disks`` (indices) entered by the
    path, the removed waypoint's own disk included; largest saving first. Returns the new
    (path, seq); the length can only shrink (triangle inequality)."""
    m = len(p)
    n = len(disks)
    cnt = np.zeros(n, np.int64)
    for s in range(m - 1):
        for k in range(n):
            if _enters(p, s, s + 1, centers, radii, disks[k]):
                cnt[k] += 1
    saving = np.zeros(m)
    for v in range(1, m - 1):
        saving[v] = _dist(p, v - 1, v) + _dist(p, v, v + 1) - _dist(p, v - 1, v + 1)
    prev = np.arange(m) - 1
    nxt = np.arange(m) + 1
    keep = np.ones(m, np.bool_)
    lose_a = np.zeros(n, np.bool_)
    lose_b = np.zeros(n, np.bool_)
    gain = np.zeros(n, np.bool_)
    for v in np.argsort(-saving):
        if v == 0 or v == m - 1 or saving[v] <= 0.0:
            continue
        a, b = prev[v], nxt[v]
        ok = True
        for k in range(n):
            d = disks[k]
            lose_a[k] = _enters(p, a, v, centers, radii, d)
            lose_b[k] = _enters(p, v, b, centers, radii, d)
            gain[k] = False
            if lose_a[k] or lose_b[k]:
                gain[k] = _enters(p, a, b, centers, radii, d)
                if cnt[k] - lose_a[k] - lose_b[k] + gain[k] <= 0:
                    ok = False
                    break
        if not ok:
            continue
        for k in range(n):
            if lose_a[k] or lose_b[k]:
                cnt[k] += gain[k] - lose_a[k] - lose_b[k]
            elif _enters(p, a, b, centers, radii, disks[k]):
                cnt[k] += 1
        keep[v] = False
        nxt[a], prev[b] = b, a
    return p[keep].copy(), seq[keep].copy()


def cheapest_gaps(p, centers, radii, cand):
    """For each candidate disk, its cheapest gap of path p with neighbours fixed: arrays
    (gap, x, y, added length)."""
    n = len(cand)
    gap = np.full(n, -1, np.int64)
    xs = np.empty(n)
    ys = np.empty(n)
    added = np.full(n, np.inf)
    for k in range(n):
        for g in range(len(p) - 1):
            if detour_bound(p, g, cand[k], centers, radii) >= added[k]:
                continue
            x, y, dl = detour(p, g, cand[k], centers, radii)
            if dl < added[k]:
                gap[k], xs[k], ys[k], added[k] = g, x, y, dl
    return gap, xs, ys, added
