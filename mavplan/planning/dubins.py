"""Shortest Dubins paths: the shortest curve of bounded curvature between two poses.

A pose is (x, y, heading): ENU metres, heading in radians from east towards north. With turn
radius ρ the shortest path is one of six words of arcs (L left, R right) and a straight piece
(S): LSL, RSR, LSR, RSL, RLR, LRL (Dubins 1957; closed forms after Shkel & Lumelsky 2001).
ρ = 0 is the straight segment. Pure functions; lengths are metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mavplan.geometry import Arc, Line, Segment
from mavplan.planning.kernels.dubins import DUBINS_ZERO, PURE_ARC, TURN_EPS

TWO_PI = 2.0 * np.pi
WORDS = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")

Pose = tuple[float, float, float]


def _mod(angle: np.ndarray) -> np.ndarray:
    """Angles of turn in [0, 2π), a rounding below 2π taken as 0 (no turn, not a loop)."""
    t = np.mod(angle, TWO_PI)
    return np.where(t > TWO_PI - TURN_EPS, 0.0, t)


def _clamp(p2: np.ndarray) -> np.ndarray:
    """Squared straight pieces a rounding below 0 taken as 0 (a word with a zero-length piece:
    a path that is a piece of another); truly negative ones stay NaN (no such word)."""
    return np.where((p2 < 0) & (p2 >= DUBINS_ZERO), 0.0, p2)


def _clamp_cos(c: np.ndarray) -> np.ndarray:
    return np.where(np.abs(c) <= 1 - DUBINS_ZERO, np.clip(c, -1.0, 1.0), c)


def _words(alpha: np.ndarray, beta: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Normalised piece lengths (t, p, q) of each word, shape (6, 3, n); NaN where a word does
    not exist. ``alpha``, ``beta``: start and end headings relative to the line joining the
    poses; ``d``: their distance over ρ."""
    sa, sb, ca, cb = np.sin(alpha), np.sin(beta), np.cos(alpha), np.cos(beta)
    cab = np.cos(alpha - beta)
    out = np.full((6, 3, len(d)), np.nan)
    with np.errstate(invalid="ignore"):
        p = np.sqrt(_clamp(2 + d**2 - 2 * cab + 2 * d * (sa - sb)))  # LSL
        th = np.where(p < PURE_ARC, alpha, np.arctan2(cb - ca, d + sa - sb))
        p = np.where(p < PURE_ARC, 0.0, p)
        out[0] = _mod(th - alpha), p, _mod(beta - th)
        p = np.sqrt(_clamp(2 + d**2 - 2 * cab + 2 * d * (sb - sa)))  # RSR
        th = np.where(p < PURE_ARC, alpha, np.arctan2(ca - cb, d - sa + sb))
        p = np.where(p < PURE_ARC, 0.0, p)
        out[1] = _mod(alpha - th), p, _mod(th - beta)
        p2 = -2 + d**2 + 2 * cab + 2 * d * (sa + sb)  # LSR
        p = np.sqrt(_clamp(p2))
        th = np.arctan2(-ca - cb, d + sa + sb) - np.arctan2(-2.0, p)
        out[2] = _mod(th - alpha), p, _mod(th - beta)
        p2 = -2 + d**2 + 2 * cab - 2 * d * (sa + sb)  # RSL
        p = np.sqrt(_clamp(p2))
        th = np.arctan2(ca + cb, d - sa - sb) - np.arctan2(2.0, p)
        out[3] = _mod(alpha - th), p, _mod(beta - th)
        c = (6 - d**2 + 2 * cab + 2 * d * (sa - sb)) / 8  # RLR
        p = _mod(TWO_PI - np.arccos(_clamp_cos(c)))
        t = _mod(alpha - np.arctan2(ca - cb, d - sa + sb) + p / 2)
        out[4] = t, p, _mod(alpha - beta - t + p)
        c = (6 - d**2 + 2 * cab - 2 * d * (sa - sb)) / 8  # LRL
        p = _mod(TWO_PI - np.arccos(_clamp_cos(c)))
        t = _mod(-alpha - np.arctan2(ca - cb, d + sa - sb) + p / 2)
        out[5] = t, p, _mod(beta - alpha - t + p)
    return out


def _relative(start: np.ndarray, end: np.ndarray, rho: float):
    dx, dy = end[..., 0] - start[..., 0], end[..., 1] - start[..., 1]
    theta = np.arctan2(dy, dx)
    return _mod(start[..., 2] - theta), _mod(end[..., 2] - theta), np.hypot(dx, dy) / rho


def lengths(start: np.ndarray, end: np.ndarray, rho: float) -> np.ndarray:
    """Shortest Dubins path length (m) from each pose of ``start`` to the matching pose of
    ``end`` (arrays of shape (..., 3), broadcast together)."""
    start, end = np.broadcast_arrays(np.asarray(start, float), np.asarray(end, float))
    if rho == 0:
        return np.hypot(end[..., 0] - start[..., 0], end[..., 1] - start[..., 1])
    shape = start.shape[:-1]
    alpha, beta, d = (v.reshape(-1) for v in _relative(start, end, rho))
    pieces = _words(alpha, beta, d)
    totals = np.where(np.isnan(pieces).any(axis=1), np.inf, pieces.sum(axis=1))
    return (rho * totals.min(axis=0)).reshape(shape)


@dataclass(frozen=True)
class DubinsPath:
    """A shortest Dubins path: its word (e.g. "LSR"; "S" for ρ = 0), the length of each of its
    pieces (m) and ρ (m)."""

    start: Pose
    word: str
    pieces: tuple[float, ...]
    rho: float

    @property
    def length(self) -> float:
        return float(sum(self.pieces))

    def segments(self) -> list[Segment]:
        """The path as lines and arcs, zero-length pieces left out."""
        x, y, h = self.start
        out: list[Segment] = []
        for letter, length in zip(self.word, self.pieces, strict=True):
            if letter == "S":
                nx, ny = x + length * np.cos(h), y + length * np.sin(h)
                if length > 0:
                    out.append(Line((x, y), (float(nx), float(ny))))
                x, y = float(nx), float(ny)
                continue
            side = 1.0 if letter == "L" else -1.0
            cx, cy = x - side * self.rho * np.sin(h), y + side * self.rho * np.cos(h)
            arc = Arc(
                (float(cx), float(cy)), self.rho, h - side * np.pi / 2, side * length / self.rho
            )
            if length > 0:
                out.append(arc)
            (x, y), h = arc.end, h + arc.sweep
        return out


def shortest(start: Pose, end: Pose, rho: float) -> DubinsPath:
    """The shortest Dubins path from pose ``start`` to pose ``end`` with turn radius ``rho`` (m);
    for ρ = 0 the straight segment (word "S")."""
    a, b = np.asarray(start, float), np.asarray(end, float)
    if rho == 0:  # the heading is free: go straight at the end point
        toward = float(np.arctan2(b[1] - a[1], b[0] - a[0]))
        length = float(np.hypot(b[0] - a[0], b[1] - a[1]))
        return DubinsPath((float(a[0]), float(a[1]), toward), "S", (length,), 0.0)
    alpha, beta, d = (np.atleast_1d(v) for v in _relative(a, b, rho))
    pieces = _words(alpha, beta, d)[:, :, 0]
    best = int(np.argmin(np.where(np.isnan(pieces).any(axis=1), np.inf, pieces.sum(axis=1))))
    t, p, q = (float(rho * v) for v in pieces[best])
    return DubinsPath(tuple(float(v) for v in start), WORDS[best], (t, p, q), float(rho))
