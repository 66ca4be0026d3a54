"""The sampled DOPN (turning.py's fast phase): dynamic programming over candidate poses.

d·S … d·S + S − 1 of ``samples``; ``table`` holds the Dubins lengths between samples, a block
of S × S per ordered pair of disks, computed when first needed (``done``). A sampled tour is
a node sequence (start node first, end node last) and a sample index per node.
"""

from __future__ import annotations

import math

import numpy as np

from mavplan.planning.kernels.dubins import leg


def _block(table, done, samples, size, a, b, rho):
    if done[a, b]:
        return
    for i in range(a * size, a * size + size):
        for j in range(b * size, b * size + size):
            table[i, j] = leg(samples, i, j, rho)
    done[a, b] = True


def sampled_learn(table, done, samples, size, nodes, rho):
    """After the last sample of each of ``nodes`` changed: recompute its row and column in every
    block already computed (the rest of a block does not depend on it), in place."""
    n = len(done)
    last = size - 1
    for a in nodes:
        i = a * size + last
        for b in range(n):
            if done[a, b]:
                for j in range(b * size, b * size + size):
                    table[i, j] = leg(samples, i, j, rho)
            if done[b, a]:
                for j in range(b * size, b * size + size):
                    table[j, i] = leg(samples, j, i, rho)


def _sampled_costs(table, done, samples, size, nodes, rho):
    """Forward and backward DP over a node sequence: the shortest length from the start to each
    sample of node k (forward[k]) and from it to the end (backward[k]), shape (M, size); and the
    back pointers of the forward pass."""
    m = len(nodes)
    forward = np.zeros((m, size))
    back = np.zeros((m, size), np.int64)
    backward = np.zeros((m, size))
    _sampled_pass(table, done, samples, size, nodes, forward, back, backward, 1, m - 2, rho)
    return forward, backward, back


def _sampled_pass(table, done, samples, size, nodes, forward, back, backward, first, last, rho):
    """Fill forward[first:] (and back) and backward[:last + 1] of ``_sampled_costs`` from the
    rows before and after them, in place."""
    m = len(nodes)
    for k in range(first, m):
        a, b = nodes[k - 1], nodes[k]
        _block(table, done, samples, size, a, b, rho)
        for j in range(size):
            best, arg = math.inf, 0
            for i in range(size):
                c = forward[k - 1, i] + table[a * size + i, b * size + j]
                if c < best:
                    best, arg = c, i
            forward[k, j], back[k, j] = best, arg
    for k in range(last, -1, -1):
        a, b = nodes[k], nodes[k + 1]
        for i in range(size):
            best = math.inf
            for j in range(size):
                c = table[a * size + i, b * size + j] + backward[k + 1, j]
                if c < best:
                    best = c
            backward[k, i] = best


def sampled_dp(table, done, samples, size, nodes, rho):
    """The shortest tour of the node sequence over the samples: (sample index per node, length)."""
    m = len(nodes)
    forward, _, back = _sampled_costs(table, done, samples, size, nodes, rho)
    pick = _best_pick(forward, back, m)
    return pick, forward[m - 1, pick[m - 1]]


def _best_pick(forward, back, m):
    """The sample index per node of the shortest sampled tour, from its DP tables."""
    pick = np.zeros(m, np.int64)
    pick[m - 1] = np.argmin(forward[m - 1])
    for k in range(m - 1, 0, -1):
        pick[k - 1] = back[k, pick[k]]
    return pick


def sampled_grow(
    table,
    done,
    samples,
    size,
    nodes,
    centers,
    radii,
    weights,
    cand,
    noise,
    budget,
    gaps_priced,
    rho,
):
    """Insert candidate disks into a sampled tour while one fits: each round the one with the
    best weight per added length × its ``noise`` factor. A candidate is priced in the
    ``gaps_priced`` gaps of least straight detour (through its centre, between the samples the
    tour takes), each exactly over the samples: forward and backward DP, so every other node may
    change its sample too. Returns the new nodes and length."""
    nodes = nodes.copy()
    left = np.ones(len(cand), np.bool_)
    via_in = np.empty(size)
    forward, backward, back = _sampled_costs(table, done, samples, size, nodes, rho)
    while True:
        m = len(nodes)
        pick = _best_pick(forward, back, m)
        length = forward[m - 1, pick[m - 1]]
        px = np.empty(m)
        py = np.empty(m)
        for k in range(m):
            px[k] = samples[nodes[k] * size + pick[k], 0]
            py[k] = samples[nodes[k] * size + pick[k], 1]
        detour = np.empty(m - 1)
        best_score, best_k, best_g = -1.0, -1, -1
        for k in range(len(cand)):
            if not left[k]:
                continue
            u = cand[k]
            cx, cy = centers[u, 0], centers[u, 1]
            for g in range(m - 1):
                detour[g] = (
                    math.hypot(px[g] - cx, py[g] - cy)
                    + math.hypot(px[g + 1] - cx, py[g + 1] - cy)
                    - math.hypot(px[g + 1] - px[g], py[g + 1] - py[g])
                )
            add_u, g_u = math.inf, -1
            for g in np.argsort(detour)[:gaps_priced]:
                a, b = nodes[g], nodes[g + 1]
                if length + detour[g] - 2.0 * radii[u] > budget:
                    continue
                _block(table, done, samples, size, a, u, rho)
                _block(table, done, samples, size, u, b, rho)
                for s in range(size):
                    best = math.inf
                    for i in range(size):
                        c = forward[g, i] + table[a * size + i, u * size + s]
                        if c < best:
                            best = c
                    via_in[s] = best
                bmin = backward[g + 1].min()
                for s in range(size):
                    if via_in[s] + bmin - length >= add_u:
                        continue
                    best = math.inf
                    for j in range(size):
                        c = table[u * size + s, b * size + j] + backward[g + 1, j]
                        if c < best:
                            best = c
                    v = via_in[s] + best - length
                    if v < add_u:
                        add_u, g_u = v, g
            if g_u < 0 or length + add_u > budget:
                left[k] = False
                continue
            score = noise[k] * weights[u] / max(add_u, 1e-12)
            if score > best_score:
                best_score, best_k, best_g = score, k, g_u
        if best_k < 0:
            return nodes, length
        g = best_g
        out = np.empty(m + 1, np.int64)
        out[: g + 1] = nodes[: g + 1]
        out[g + 1] = cand[best_k]
        out[g + 2 :] = nodes[g + 1 :]
        nodes = out
        left[best_k] = False
        # the rows before the new node keep their forward values, those after it their backward
        grown_f, grown_back = np.empty((m + 1, size)), np.zeros((m + 1, size), np.int64)
        grown_b = np.zeros((m + 1, size))
        grown_f[: g + 1], grown_back[: g + 1] = forward[: g + 1], back[: g + 1]
        grown_b[g + 2 :] = backward[g + 1 :]
        forward, back, backward = grown_f, grown_back, grown_b
        _sampled_pass(table, done, samples, size, nodes, forward, back, backward, g + 1, g + 1, rho)
