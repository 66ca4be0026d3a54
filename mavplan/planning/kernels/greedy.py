"""The fast greedy's pricing and repair (fastgreedy.py): the best waypoint in the lens of two
disks, the coordinate descent of a path's waypoints, and insertion priced with certified bounds.
Paths and sequences as in polyline.py; here arrays keep their capacity and ``npts`` counts the
points in use."""

from __future__ import annotations

import math

import numpy as np

from mavplan.planning.kernels.polyline import (
    best_point,
    detour,
    or_opt,
    path_length,
    two_opt,
)

KINK_M = 1e-6  # consecutive waypoints this close (m) are moved together by the descent
SKIP_REL = 0.05  # the greedy's candidates are not priced when their cheapest insertion is this
# much (relative to the length) above the best price so far


def _same(p, i, q, k):
    return p[i, 0] == q[k, 0] and p[i, 1] == q[k, 1]


def _chord(ax, ay, bx, by, cx, cy, r):
    """Parameters [lo, hi] ⊂ [0, 1] of the part of segment a–b inside disk (c, r); lo > hi if
    none."""
    dx, dy = bx - ax, by - ay
    fx, fy = ax - cx, ay - cy
    qa = dx * dx + dy * dy
    qb = fx * dx + fy * dy
    qc = fx * fx + fy * fy - r * r
    if qa == 0.0:
        return (0.0, 1.0) if qc <= 0.0 else (1.0, 0.0)
    disc = qb * qb - qa * qc
    if disc < 0.0:
        return 1.0, 0.0
    root = math.sqrt(disc)
    return max((-qb - root) / qa, 0.0), min((-qb + root) / qa, 1.0)


def lens_point(ax, ay, bx, by, c1x, c1y, r1, c2x, c2y, r2):
    """The point x of the intersection of disks 1 and 2 minimising |a − x| + |x − b|: returns
    (x, y, length), length infinite if the disks do not meet.

    If the segment a–b meets the lens, a point there is the answer; if the best point of one
    disk lies in the other it is; otherwise the answer lies on both circles (convexity): the
    better of the two corners of the lens."""
    lo1, hi1 = _chord(ax, ay, bx, by, c1x, c1y, r1)
    lo2, hi2 = _chord(ax, ay, bx, by, c2x, c2y, r2)
    lo, hi = max(lo1, lo2), min(hi1, hi2)
    if lo <= hi:
        t = 0.5 * (lo + hi)
        x, y = ax + t * (bx - ax), ay + t * (by - ay)
        return x, y, math.hypot(bx - ax, by - ay)
    best_x, best_y, best = 0.0, 0.0, np.inf
    x, y, cost = best_point(ax, ay, bx, by, c1x, c1y, r1)
    if math.hypot(x - c2x, y - c2y) <= r2 and cost < best:
        best_x, best_y, best = x, y, cost
    x, y, cost = best_point(ax, ay, bx, by, c2x, c2y, r2)
    if math.hypot(x - c1x, y - c1y) <= r1 and cost < best:
        best_x, best_y, best = x, y, cost
    if best < np.inf:
        return best_x, best_y, best
    dx, dy = c2x - c1x, c2y - c1y
    d = math.hypot(dx, dy)
    if d == 0.0 or d > r1 + r2 or d < abs(r1 - r2):
        return best_x, best_y, best
    along = (r1 * r1 - r2 * r2 + d * d) / (2.0 * d)
    h = math.sqrt(max(r1 * r1 - along * along, 0.0)) * (1.0 - 1e-12)
    mx, my = c1x + along * dx / d, c1y + along * dy / d
    for sign in (-1.0, 1.0):
        x, y = mx - sign * h * dy / d, my + sign * h * dx / d
        cost = math.hypot(x - ax, y - ay) + math.hypot(bx - x, by - y)
        if cost < best:
            best_x, best_y, best = x, y, cost
    return best_x, best_y, best


def descend(p, seq, npts, centers, radii, first, last, eps, max_moves):
    """Coordinate descent of (P4) for the fixed order, in place: starting with waypoints
    first..last, a waypoint moves to its best point between its neighbours when that saves more
    than ``eps`` metres, and its neighbours are then revisited. Returns the length saved."""
    queue = np.empty(npts, np.int64)
    queued = np.zeros(npts, np.bool_)
    head = tail = count = 0
    for v in range(max(first, 1), min(last, npts - 2) + 1):
        queue[tail] = v
        tail = (tail + 1) % npts
        queued[v] = True
        count += 1
    saved = 0.0
    moves = 0
    while count > 0 and moves < max_moves:
        v = queue[head]
        head = (head + 1) % npts
        count -= 1
        queued[v] = False
        d = seq[v]
        cx, cy, r = centers[d, 0], centers[d, 1], radii[d]
        x, y, cost = best_point(p[v - 1, 0], p[v - 1, 1], p[v + 1, 0], p[v + 1, 1], cx, cy, r)
        here = math.hypot(p[v, 0] - p[v - 1, 0], p[v, 1] - p[v - 1, 1]) + math.hypot(
            p[v + 1, 0] - p[v, 0], p[v + 1, 1] - p[v, 1]
        )
        if here - cost > eps:
            p[v, 0], p[v, 1] = x, y
            saved += here - cost
            moves += 1
            lo, hi = v - 1, v + 1
        elif v + 2 < npts and math.hypot(p[v + 1, 0] - p[v, 0], p[v + 1, 1] - p[v, 1]) <= KINK_M:
            # a waypoint on its successor: coordinate moves stall at such kinks (the length is
            # not differentiable there), so move the two together within both disks
            e = seq[v + 1]
            x, y, cost = lens_point(
                p[v - 1, 0], p[v - 1, 1], p[v + 2, 0], p[v + 2, 1], cx, cy, r,
                centers[e, 0], centers[e, 1], radii[e],
            )  # fmt: skip
            here += math.hypot(p[v + 2, 0] - p[v + 1, 0], p[v + 2, 1] - p[v + 1, 1])
            if not here - cost > eps:
                continue
            p[v, 0], p[v, 1], p[v + 1, 0], p[v + 1, 1] = x, y, x, y
            saved += here - cost
            moves += 1
            lo, hi = v - 1, v + 2
        else:
            continue
        for w in (lo, v, v + 1, hi):
            if 1 <= w <= npts - 2 and not queued[w]:
                queue[tail] = w
                tail = (tail + 1) % npts
                queued[w] = True
                count += 1
    return saved


def _end_key(seq, i, npts, n):
    """Identity of path point i: its sensor, n for the start, n + 1 for the end."""
    if i == 0:
        return n
    if i == npts - 1:
        return n + 1
    return seq[i]


def refresh(
    p, seq, npts, oldp, oldseq, oldnpts, oldslot, slot, free, nfree, table, exact, best, arg,
    todo, centers, radii,
):  # fmt: skip
    """Carry the candidate × segment table from the old path (oldp, oldseq, oldslot) to the new
    one (p, seq): a segment whose two end points are unchanged keeps its column (``slot``), the
    others get fresh columns, computed for every candidate in ``todo``. ``best``/``arg`` hold
    each candidate's least added length and its column. Returns the new count of free columns.

    ``table[u, s]`` is the length added by u in the segment of column s, exact where ``exact``
    and a lower bound elsewhere (filled in only when it could be u's least)."""
    n = len(centers)
    oldpos = np.full(n + 2, -1, np.int64)
    for i in range(oldnpts):
        oldpos[_end_key(oldseq, i, oldnpts, n)] = i
    kept = np.zeros(len(free), np.bool_)
    fresh = np.zeros(npts - 1, np.bool_)
    for j in range(npts - 1):
        a, b = _end_key(seq, j, npts, n), _end_key(seq, j + 1, npts, n)
        i = oldpos[a]
        s = -1
        if i >= 0 and _same(p, j, oldp, i):
            if i + 1 < oldnpts and _end_key(oldseq, i + 1, oldnpts, n) == b:
                s = oldslot[i] if _same(p, j + 1, oldp, i + 1) else -1
            elif i >= 1 and _end_key(oldseq, i - 1, oldnpts, n) == b:
                s = oldslot[i - 1] if _same(p, j + 1, oldp, i - 1) else -1
        if s >= 0:
            kept[s] = True
            slot[j] = s
        else:
            fresh[j] = True
    for i in range(oldnpts - 1):
        if not kept[oldslot[i]]:
            free[nfree] = oldslot[i]
            nfree += 1
    for j in range(npts - 1):
        if fresh[j]:
            nfree -= 1
            slot[j] = free[nfree]
    seg = np.zeros(npts - 1)  # the fresh segments' lengths
    for j in range(npts - 1):
        if fresh[j]:
            seg[j] = math.hypot(p[j, 0] - p[j + 1, 0], p[j, 1] - p[j + 1, 1])
    for u in todo:
        if arg[u] < 0 or not kept[arg[u]]:
            best[u], arg[u] = np.inf, -1
            while True:  # least over the kept columns, made exact lazily
                lo, at = np.inf, -1
                for j in range(npts - 1):
                    if not fresh[j] and table[u, slot[j]] < lo:
                        lo, at = table[u, slot[j]], j
                if at < 0:
                    break
                if exact[u, slot[at]]:
                    best[u], arg[u] = lo, slot[at]
                    break
                table[u, slot[at]] = detour(p, at, u, centers, radii)[2]
                exact[u, slot[at]] = True
        _fresh_columns(p, npts, u, fresh, seg, slot, table, exact, best, arg, centers, radii)
    return nfree


def _fresh_columns(p, npts, u, fresh, seg, slot, table, exact, best, arg, centers, radii):
    """Candidate u's entries in the fresh columns, and its least (``best``/``arg``) over them
    and the kept ones: the least kept value unless a fresh exact value is below it, then the
    first such column in path order with the least value. Every bound is filled in first and
    an exact value is computed only where the bound does not exceed the least exact value
    found so far, starting at the least bound's column: on a path moved as a whole (a (P4)
    reset) that takes about one exact value per candidate where a sweep in path order, against
    the least so far, took about forty. The result depends only on the exact values, not on
    which were computed (the bounds never exceed them), so it is the sweep's. The bound is
    ``detour_bound``'s, each point's distance to u's centre computed once (``seg``: the fresh
    segments' lengths)."""
    cx, cy, r = centers[u, 0], centers[u, 1], radii[u]
    first, low = -1, np.inf
    here, at_point = 0.0, -1  # the distance from point at_point to u's centre
    for j in range(npts - 1):
        if fresh[j]:
            s = slot[j]
            a = here if at_point == j else math.hypot(p[j, 0] - cx, p[j, 1] - cy)
            here, at_point = math.hypot(p[j + 1, 0] - cx, p[j + 1, 1] - cy), j + 1
            table[u, s] = a + here - 2.0 * r - seg[j]
            exact[u, s] = False
            if table[u, s] < low:
                first, low = j, table[u, s]
    kept = best[u]
    if first < 0 or not low < kept:
        return
    s = slot[first]
    table[u, s], exact[u, s] = detour(p, first, u, centers, radii)[2], True
    value, at = table[u, s], first
    for j in range(npts - 1):
        s = slot[j]
        if fresh[j] and j != first and table[u, s] < kept and table[u, s] <= value:
            table[u, s], exact[u, s] = detour(p, j, u, centers, radii)[2], True
            if table[u, s] < value or (table[u, s] == value and j < at):
                value, at = table[u, s], j
    if value < kept:
        best[u], arg[u] = value, slot[at]


def insert(p, seq, npts, u, j, centers, radii):
    """Put sensor u, at its best point, between path points j and j + 1 (arrays have room)."""
    x, y, _cost = best_point(
        p[j, 0], p[j, 1], p[j + 1, 0], p[j + 1, 1], centers[u, 0], centers[u, 1], radii[u]
    )
    for i in range(npts, j + 1, -1):
        p[i, 0], p[i, 1], seq[i] = p[i - 1, 0], p[i - 1, 1], seq[i - 1]
    p[j + 1, 0], p[j + 1, 1], seq[j + 1] = x, y, u


def improve(p, seq, npts, centers, radii, first, last, eps, rounds):
    """Descent from waypoints first..last, then 2-opt, Or-opt and descent over the whole path
    until none saves more than ``eps`` (at most ``rounds`` times). Returns the length saved."""
    m = npts - 2
    saved = descend(p, seq, npts, centers, radii, first, last, eps, 50 * (m + 2))
    pv, sv = p[:npts], seq[:npts]
    for _ in range(rounds):
        gain = two_opt(pv, sv, eps)
        gain += or_opt(pv, sv, centers, radii, eps)
        if gain <= eps:
            break
        saved += gain + descend(p, seq, npts, centers, radii, 1, m, eps, 50 * (m + 2))
    return saved


def reoptimised(p, seq, npts, u, j, centers, radii, eps, tp, ts):
    """Length of the path with u inserted into segment j and the waypoints re-optimised by
    descent from there (on the scratch arrays tp, ts)."""
    tp[:npts] = p[:npts]
    ts[:npts] = seq[:npts]
    insert(tp, ts, npts, u, j, centers, radii)
    descend(tp, ts, npts + 1, centers, radii, j, j + 2, eps, 50 * (npts + 1))
    return path_length(tp[: npts + 1])


def choose(p, seq, npts, slot, best, arg, inside, centers, radii, limit, eps, priced, tp, ts):
    """The greedy choice: among the ``priced`` candidates of least cheapest insertion (ties:
    lowest index), the one whose insertion, re-optimised by descent, gives the shortest path
    below ``limit``. Returns (u, segment), (−1, −1) if none; (−2, −2) if even the least
    cheapest insertion is not below ``limit``."""
    n = len(best)
    top = np.full(priced, -1, np.int64)
    count = 0
    for u in range(n):
        if inside[u] or best[u] == np.inf:
            continue
        k = min(count, priced - 1)
        if count >= priced and best[u] >= best[top[k]]:
            continue
        while k > 0 and best[top[k - 1]] > best[u]:
            top[k] = top[k - 1]
            k -= 1
        top[k] = u
        count = min(count + 1, priced)
    length = path_length(p[:npts])
    if count == 0 or not length + best[top[0]] < limit:
        return -2, -2
    where = np.full(len(slot) + 1, -1, np.int64)
    for j in range(npts - 1):
        where[slot[j]] = j
    bu, bj, bl = -1, -1, limit
    for k in range(count):
        u = top[k]
        if length + best[u] - SKIP_REL * length >= bl:
            break
        j = where[arg[u]]
        price = reoptimised(p, seq, npts, u, j, centers, radii, eps, tp, ts)
        if price < bl - eps or (price < bl + eps and u < bu):
            bu, bj, bl = u, j, price
    return bu, bj


def remove(p, seq, npts, v):
    """Take path point v out (arrays keep their size)."""
    for i in range(v, npts - 1):
        p[i, 0], p[i, 1], seq[i] = p[i + 1, 0], p[i + 1, 1], seq[i + 1]
