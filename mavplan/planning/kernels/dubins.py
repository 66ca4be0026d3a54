"""Dubins paths for a turn radius ρ > 0 (dubins.py, turning.py): the shortest word between two
poses, tour lengths, and the poses of a sequence optimised by dynamic programming over sampled
boundary points and headings.

A pose is (x, y, heading): metres, heading in radians from east towards north. A tour is an
(M, 3) pose array: the start, one pose per disk of the sequence, the end. Words are numbered
as dubins.WORDS: LSL, RSR, LSR, RSL, RLR, LRL.
"""

from __future__ import annotations

import math

import numpy as np

from mavplan.planning.kernels.polyline import best_point, segment_gap

TWO_PI = 2.0 * math.pi
DUBINS_ZERO = -1e-10  # a word whose squared straight piece is this much below 0 is kept (at 0):
# rounding, on paths that are a piece of another (a word with a zero-length piece)
TURN_EPS = 1e-9  # rad
PURE_ARC = 1e-7  # an LSL or RSR whose straight piece is shorter than this (× ρ) is one arc:
# the piece is then the rounding of a square root of 0 and its direction meaningless, so the
# whole turn goes into the last arc


def _turn(angle):
    """An angle of turn in [0, 2π), a rounding below 2π taken as 0 (no turn, not a loop)."""
    t = angle % TWO_PI
    return 0.0 if t > TWO_PI - TURN_EPS else t


def dubins_word(x0, y0, h0, x1, y1, h1, rho):
    """The shortest Dubins path between two poses with turn radius ``rho`` (m): (word index,
    t, p, q), its three piece lengths in metres (Shkel & Lumelsky's closed forms)."""
    dx, dy = x1 - x0, y1 - y0
    d = math.hypot(dx, dy) / rho
    th = math.atan2(dy, dx)
    a = _turn(h0 - th)
    b = _turn(h1 - th)
    sa, sb, ca, cb = math.sin(a), math.sin(b), math.cos(a), math.cos(b)
    cab = math.cos(a - b)
    word, t, p, q, best = -1, 0.0, 0.0, 0.0, math.inf
    p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sa - sb)  # LSL
    if p2 >= DUBINS_ZERO:
        p1 = math.sqrt(max(p2, 0.0))
        u = math.atan2(cb - ca, d + sa - sb)
        if p1 < PURE_ARC:
            p1, u = 0.0, a
        t1, q1 = _turn(u - a), _turn(b - u)
        if t1 + p1 + q1 < best:
            word, t, p, q, best = 0, t1, p1, q1, t1 + p1 + q1
    p2 = 2.0 + d * d - 2.0 * cab + 2.0 * d * (sb - sa)  # RSR
    if p2 >= DUBINS_ZERO:
        p1 = math.sqrt(max(p2, 0.0))
        u = math.atan2(ca - cb, d - sa + sb)
        if p1 < PURE_ARC:
            p1, u = 0.0, a
        t1, q1 = _turn(a - u), _turn(u - b)
        if t1 + p1 + q1 < best:
            word, t, p, q, best = 1, t1, p1, q1, t1 + p1 + q1
    p2 = -2.0 + d * d + 2.0 * cab + 2.0 * d * (sa + sb)  # LSR
    if p2 >= DUBINS_ZERO:
        p1 = math.sqrt(max(p2, 0.0))
        u = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p1)
        t1, q1 = _turn(u - a), _turn(u - b)
        if t1 + p1 + q1 < best:
            word, t, p, q, best = 2, t1, p1, q1, t1 + p1 + q1
    p2 = -2.0 + d * d + 2.0 * cab - 2.0 * d * (sa + sb)  # RSL
    if p2 >= DUBINS_ZERO:
        p1 = math.sqrt(max(p2, 0.0))
        u = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p1)
        t1, q1 = _turn(a - u), _turn(b - u)
        if t1 + p1 + q1 < best:
            word, t, p, q, best = 3, t1, p1, q1, t1 + p1 + q1
    c = (6.0 - d * d + 2.0 * cab + 2.0 * d * (sa - sb)) / 8.0  # RLR
    if abs(c) <= 1.0 - DUBINS_ZERO:
        p1 = (TWO_PI - math.acos(min(max(c, -1.0), 1.0))) % TWO_PI
        t1 = _turn(a - math.atan2(ca - cb, d - sa + sb) + p1 / 2.0)
        q1 = _turn(a - b - t1 + p1)
        if t1 + p1 + q1 < best:
            word, t, p, q, best = 4, t1, p1, q1, t1 + p1 + q1
    c = (6.0 - d * d + 2.0 * cab - 2.0 * d * (sa - sb)) / 8.0  # LRL
    if abs(c) <= 1.0 - DUBINS_ZERO:
        p1 = (TWO_PI - math.acos(min(max(c, -1.0), 1.0))) % TWO_PI
        t1 = _turn(-a - math.atan2(ca - cb, d + sa - sb) + p1 / 2.0)
        q1 = _turn(b - a - t1 + p1)
        if t1 + p1 + q1 < best:
            word, t, p, q, best = 5, t1, p1, q1, t1 + p1 + q1
    return word, rho * t, rho * p, rho * q


def dubins_length(x0, y0, h0, x1, y1, h1, rho):
    """Length (m) of the shortest Dubins path between two poses, turn radius ``rho`` (m)."""
    _, t, p, q = dubins_word(x0, y0, h0, x1, y1, h1, rho)
    return t + p + q


def leg(poses, i, j, rho):
    return dubins_length(
        poses[i, 0], poses[i, 1], poses[i, 2], poses[j, 0], poses[j, 1], poses[j, 2], rho
    )


def tour_length(poses, rho):
    """Length (m) of the Dubins tour through an (M, 3) pose array."""
    total = 0.0
    for i in range(len(poses) - 1):
        total += leg(poses, i, i + 1, rho)
    return total


def leg_lengths(poses, rho):
    """Length (m) of each leg of the Dubins tour through an (M, 3) pose array, shape (M − 1,)."""
    out = np.empty(len(poses) - 1)
    for i in range(len(poses) - 1):
        out[i] = leg(poses, i, i + 1, rho)
    return out


def layered_shortest(cand, offsets, rho):
    """The shortest Dubins path through layers of candidate poses, one pose from each layer in
    turn (layer k is ``cand[offsets[k]:offsets[k + 1]]``): the index into ``cand`` of the pose
    taken from each layer, and the length (m). Dynamic programming, exact over the candidates;
    a pair is not measured when its straight distance already rules it out (Dubins >= straight)."""
    n_layers = len(offsets) - 1
    cost = np.zeros(len(cand))
    back = np.zeros(len(cand), np.int64)
    for k in range(1, n_layers):
        lo, hi = offsets[k - 1], offsets[k]
        order = lo + np.argsort(cost[lo:hi])
        for j in range(offsets[k], offsets[k + 1]):
            best, arg = math.inf, order[0]
            for i in order:
                if cost[i] >= best:
                    break
                e = math.hypot(cand[j, 0] - cand[i, 0], cand[j, 1] - cand[i, 1])
                if cost[i] + e >= best:
                    continue
                c = cost[i] + leg(cand, i, j, rho)
                if c < best:
                    best, arg = c, i
            cost[j], back[j] = best, arg
    lo = offsets[n_layers - 1]
    last = lo + np.argmin(cost[lo : offsets[n_layers]])
    pick = np.zeros(n_layers, np.int64)
    pick[n_layers - 1] = last
    for k in range(n_layers - 1, 0, -1):
        pick[k - 1] = back[pick[k]]
    return pick, cost[last]


def grid_tour(start, end, start_heading, seq, centers, radii, n_phi, n_psi, rho):
    """The shortest Dubins tour from the point ``start`` to the point ``end`` through the disks
    ``seq`` in order, over a grid of ``n_phi`` boundary points × ``n_psi`` headings per disk
    (headings of the ends likewise; the start's is fixed when ``start_heading`` is finite):
    (M, 3) poses and length (m)."""
    k = len(seq)
    per = n_phi * n_psi
    n_first = 1 if math.isfinite(start_heading) else n_psi
    cand = np.empty((n_first + k * per + n_psi, 3))
    offsets = np.empty(k + 3, np.int64)
    offsets[0] = 0
    for j in range(n_first):
        h = start_heading if n_first == 1 else TWO_PI * j / n_psi
        cand[j, 0], cand[j, 1], cand[j, 2] = start[0], start[1], h
    c = n_first
    for layer in range(k):
        offsets[layer + 1] = c
        d = seq[layer]
        # the headings start from the direction from the previous disk's centre to the next's
        bx, by = (
            (start[0], start[1])
            if layer == 0
            else (centers[seq[layer - 1], 0], centers[seq[layer - 1], 1])
        )
        fx, fy = (
            (end[0], end[1])
            if layer == k - 1
            else (centers[seq[layer + 1], 0], centers[seq[layer + 1], 1])
        )
        tangent = math.atan2(fy - by, fx - bx)
        for i in range(n_phi):
            phi = TWO_PI * i / n_phi
            px = centers[d, 0] + radii[d] * math.cos(phi)
            py = centers[d, 1] + radii[d] * math.sin(phi)
            for j in range(n_psi):
                cand[c, 0], cand[c, 1], cand[c, 2] = px, py, tangent + TWO_PI * j / n_psi
                c += 1
    offsets[k + 1] = c
    for j in range(n_psi):
        cand[c, 0], cand[c, 1], cand[c, 2] = end[0], end[1], TWO_PI * j / n_psi
        c += 1
    offsets[k + 2] = c
    pick, length = layered_shortest(cand, offsets, rho)
    return cand[pick].copy(), length


def refine_tour(
    poses, seq, centers, radii, lo, hi, fixed_start, dphi, dpsi, width, rounds, halvings_max, rho
):
    """Multi-resolution dynamic programming on a window around the current poses ``lo`` to
    ``hi``, in place (the poses beside them stay fixed): each round offers every disk pose
    (2·width + 1)² candidates (its current point or boundary points ``dphi`` apart in polar
    angle about the centre, × headings ``dpsi`` apart around its own), each end its heading only
    (the start none when ``fixed_start``), takes the shortest path over them, and halves both
    steps. The current poses are candidates, so the length never grows. Returns the length (m)
    of the path from pose lo − 1 to pose hi + 1 (the whole tour's for 0 and M − 1)."""
    m = len(poses)
    a, b = max(lo - 1, 0), min(hi + 1, m - 1)
    length = 0.0
    for k in range(a, b):
        length += leg(poses, k, k + 1, rho)
    if lo > hi:
        return length
    n = b - a + 1
    side = 2 * width + 1
    cand = np.empty((n * side * side, 3))
    offsets = np.empty(n + 1, np.int64)
    halvings = 0
    for _ in range(rounds):
        c = 0
        for k in range(a, b + 1):
            offsets[k - a] = c
            x, y, h = poses[k, 0], poses[k, 1], poses[k, 2]
            if k < lo or k > hi or (k == 0 and fixed_start) or m == 1:
                cand[c, 0], cand[c, 1], cand[c, 2] = x, y, h
                c += 1
                continue
            if k == 0 or k == m - 1:
                for j in range(-width, width + 1):
                    cand[c, 0], cand[c, 1], cand[c, 2] = x, y, h + j * dpsi
                    c += 1
                continue
            d = seq[k - 1]
            cx, cy, r = centers[d, 0], centers[d, 1], radii[d]
            phi0 = math.atan2(y - cy, x - cx)
            for i in range(-width, width + 1):
                px, py = x, y
                if i != 0:
                    px = cx + r * math.cos(phi0 + i * dphi)
                    py = cy + r * math.sin(phi0 + i * dphi)
                for j in range(-width, width + 1):
                    cand[c, 0], cand[c, 1], cand[c, 2] = px, py, h + j * dpsi
                    c += 1
        offsets[n] = c
        pick, new = layered_shortest(cand[:c], offsets, rho)
        if new < length * (1.0 - 1e-4):
            halvings += 0  # the same step again: the window moved
        else:
            halvings += 1
            dphi *= 0.5
            dpsi *= 0.5
        if new < length:
            for k in range(n):
                poses[a + k, 0], poses[a + k, 1] = cand[pick[k], 0], cand[pick[k], 1]
                poses[a + k, 2] = cand[pick[k], 2] % TWO_PI
            length = new
        if halvings >= halvings_max:
            break
    return length


def removal(
    poses, seq, centers, radii, k, reach, fixed_start, step, width, rounds, halvings_max, rho
):
    """Disk ``k`` of the sequence taken out of the tour, the ``reach`` poses on either side of
    it re-optimised (``refine_tour`` from steps ``step``; the poses beyond stay fixed): the
    length saved (m) and the (M − 1, 3) poses without it."""
    m = len(poses)
    out = np.empty((m - 1, 3))
    out[: k + 1] = poses[: k + 1]
    out[k + 1 :] = poses[k + 2 :]
    rest = np.empty(len(seq) - 1, np.int64)
    rest[:k] = seq[:k]
    rest[k:] = seq[k + 1 :]
    a, b = max(k - reach, 0), min(k + 2 + reach, m - 1)
    before = 0.0
    for i in range(a, b):
        before += leg(poses, i, i + 1, rho)
    after = refine_tour(
        out, rest, centers, radii, k + 1 - reach, k + reach, fixed_start,
        step, step, width, rounds, halvings_max, rho,
    )  # fmt: skip
    return before - after, out


def _via(ax, ay, ah, bx, by, bh, px, py, ph, rho):
    return dubins_length(ax, ay, ah, px, py, ph, rho) + dubins_length(px, py, ph, bx, by, bh, rho)


def price_insertions(poses, centers, radii, cand, n_phi, n_psi, rounds, rho):
    """The cheapest insertion of each candidate disk into the tour, its neighbours' poses fixed:
    the best of ``n_phi`` boundary points × ``n_psi`` headings in every gap (gaps and points
    whose straight detour rules them out are skipped), then the best one refined over ``rounds``
    halvings of the grid step. Returns, per candidate, the gap g (insert after pose g; −1 if
    none), the length added (m) and the pose (x, y, heading)."""
    m = len(poses)
    n = len(cand)
    direct = np.empty(m - 1)
    for g in range(m - 1):
        direct[g] = leg(poses, g, g + 1, rho)
    gaps = np.full(n, -1, np.int64)
    added = np.full(n, math.inf)
    pose = np.zeros((n, 3))
    bound = np.empty(m - 1)
    for k in range(n):
        d = cand[k]
        cx, cy, r = centers[d, 0], centers[d, 1], radii[d]
        for g in range(m - 1):
            bound[g] = (
                best_point(poses[g, 0], poses[g, 1], poses[g + 1, 0], poses[g + 1, 1], cx, cy, r)[2]
                - direct[g]
            )
        best_phi, best_psi = 0.0, 0.0
        for g in np.argsort(bound):
            if bound[g] >= added[k]:
                break
            ax, ay, ah = poses[g, 0], poses[g, 1], poses[g, 2]
            bx, by, bh = poses[g + 1, 0], poses[g + 1, 1], poses[g + 1, 2]
            for i in range(n_phi):
                phi = TWO_PI * i / n_phi
                px, py = cx + r * math.cos(phi), cy + r * math.sin(phi)
                eb = math.hypot(bx - px, by - py)
                if math.hypot(px - ax, py - ay) + eb - direct[g] >= added[k]:
                    continue
                for j in range(n_psi):
                    psi = TWO_PI * j / n_psi
                    la = dubins_length(ax, ay, ah, px, py, psi, rho)
                    if la + eb - direct[g] >= added[k]:
                        continue
                    v = la + dubins_length(px, py, psi, bx, by, bh, rho) - direct[g]
                    if v < added[k]:
                        added[k], gaps[k], best_phi, best_psi = v, g, phi, psi
        g = gaps[k]
        if g < 0:
            continue
        ax, ay, ah = poses[g, 0], poses[g, 1], poses[g, 2]
        bx, by, bh = poses[g + 1, 0], poses[g + 1, 1], poses[g + 1, 2]
        dphi, dpsi = TWO_PI / n_phi / 2.0, TWO_PI / n_psi / 2.0
        for _ in range(rounds):
            moved = True
            while moved:
                moved = False
                for di in range(-1, 2):
                    for dj in range(-1, 2):
                        if di == 0 and dj == 0:
                            continue
                        phi, psi = best_phi + di * dphi, best_psi + dj * dpsi
                        px, py = cx + r * math.cos(phi), cy + r * math.sin(phi)
                        v = _via(ax, ay, ah, bx, by, bh, px, py, psi, rho) - direct[g]
                        if v < added[k] - 1e-12:
                            added[k], best_phi, best_psi, moved = v, phi, psi, True
            dphi *= 0.5
            dpsi *= 0.5
        pose[k, 0] = cx + r * math.cos(best_phi)
        pose[k, 1] = cy + r * math.sin(best_phi)
        pose[k, 2] = best_psi % TWO_PI
    return gaps, added, pose


def _arc_nearest(ox, oy, big_r, a0, sweep, cx, cy):
    """The polar angle about (ox, oy) of the point of an arc nearest to (cx, cy), and its
    distance: the arc starts at polar angle ``a0`` and sweeps ``sweep`` (rad, signed)."""
    alpha = math.atan2(cy - oy, cx - ox)
    side = 1.0 if sweep >= 0.0 else -1.0
    if (side * (alpha - a0)) % TWO_PI <= abs(sweep):
        return alpha, abs(math.hypot(cx - ox, cy - oy) - big_r)
    e0 = math.hypot(ox + big_r * math.cos(a0) - cx, oy + big_r * math.sin(a0) - cy)
    a1 = a0 + sweep
    e1 = math.hypot(ox + big_r * math.cos(a1) - cx, oy + big_r * math.sin(a1) - cy)
    return (a0, e0) if e0 <= e1 else (a1, e1)


def crossed(poses, centers, radii, cand, rho):
    """Which candidate disks the Dubins tour enters on the way, and where: per candidate the gap
    (−1 if not entered), the distance along the tour (m) and the pose of the point of the first
    leg that enters it nearest to its centre (a pose inside the disk on the curve itself)."""
    n = len(cand)
    gap = np.full(n, -1, np.int64)
    at = np.zeros(n)
    pose = np.zeros((n, 3))
    travelled = 0.0
    for g in range(len(poses) - 1):
        word, t, p, q = dubins_word(
            poses[g, 0], poses[g, 1], poses[g, 2],
            poses[g + 1, 0], poses[g + 1, 1], poses[g + 1, 2], rho,
        )  # fmt: skip
        x, y, h = poses[g, 0], poses[g, 1], poses[g, 2]
        along = travelled
        for piece in range(3):
            length = t if piece == 0 else (p if piece == 1 else q)
            turn = _turn_of(word, piece)
            if turn == 0:
                ex, ey = x + length * math.cos(h), y + length * math.sin(h)
                for k in range(n):
                    d = cand[k]
                    if gap[k] >= 0:
                        continue
                    e, s = segment_gap(x, y, ex, ey, centers[d, 0], centers[d, 1])
                    if e <= radii[d]:
                        gap[k], at[k] = g, along + s * length
                        pose[k, 0], pose[k, 1], pose[k, 2] = x + s * (ex - x), y + s * (ey - y), h
                x, y = ex, ey
            else:
                ox, oy = x - turn * rho * math.sin(h), y + turn * rho * math.cos(h)
                a0 = h - turn * math.pi / 2.0
                sweep = turn * length / rho
                for k in range(n):
                    d = cand[k]
                    if gap[k] >= 0:
                        continue
                    ang, e = _arc_nearest(ox, oy, rho, a0, sweep, centers[d, 0], centers[d, 1])
                    if e <= radii[d]:
                        gap[k] = g
                        at[k] = along + rho * ((turn * (ang - a0)) % TWO_PI)
                        pose[k, 0] = ox + rho * math.cos(ang)
                        pose[k, 1] = oy + rho * math.sin(ang)
                        pose[k, 2] = (ang + turn * math.pi / 2.0) % TWO_PI
                x, y = ox + rho * math.cos(a0 + sweep), oy + rho * math.sin(a0 + sweep)
                h = h + sweep
            along += length
        travelled = along
    return gap, at, pose


def _turn_of(word, piece):
    """+1 for a left turn, −1 for a right turn, 0 for the straight piece of a Dubins word."""
    letters = (
        (1, 0, 1), (-1, 0, -1), (1, 0, -1), (-1, 0, 1), (-1, 1, -1), (1, -1, 1)
    )  # fmt: skip
    return letters[word][piece]
