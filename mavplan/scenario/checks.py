"""The scenario's field checks: each returns the value or raises an InputError naming the field."""

from __future__ import annotations

import math
from typing import Any

from mavplan.errors import InputError
from mavplan.ioutil import is_number

EXTENT_M = 2.0e7
"""Half the Earth's circumference: no coordinate or radius of a local frame is larger (m)."""


def _finite(name: str, v: Any) -> float:
    if not is_number(v) or not math.isfinite(v):
        raise InputError(f"{name} must be a finite number, got {v!r}")
    return float(v)


def _finite_positive(name: str, v: Any) -> float:
    v = _finite(name, v)
    if v <= 0:
        raise InputError(f"{name} must be > 0, got {v!r}")
    return v


def _nonnegative(name: str, v: Any) -> float:
    if not is_number(v) or not math.isfinite(v) or v < 0:
        raise InputError(f"{name} must be a number >= 0, got {v!r}")
    return float(v)


def _coordinate(name: str, v: Any) -> float:
    v = _finite(name, v)
    if abs(v) > EXTENT_M:
        raise InputError(f"{name} must be within ±{EXTENT_M:g} m of the origin, got {v!r}")
    return v


def _turn_radius(v: Any, name: str = "turn_radius_m") -> float:
    if not is_number(v) or not math.isfinite(v) or not 0 <= v <= EXTENT_M:
        raise InputError(f"{name} must be a number of metres from 0 to {EXTENT_M:g}, got {v!r}")
    return float(v)


def _point(name: str, v: Any) -> tuple[float, float]:
    if not isinstance(v, list | tuple) or len(v) != 2:
        raise InputError(f"{name} must be a pair [x, y] in metres, got {v!r}")
    return (_coordinate(f"{name}[0]", v[0]), _coordinate(f"{name}[1]", v[1]))


def _mapping(name: str, v: Any, allowed: set[str], required: set[str] = frozenset()) -> dict:
    if not isinstance(v, dict):
        raise InputError(f"{name} must be a mapping, got {type(v).__name__}")
    unknown = sorted(set(v) - allowed)
    if unknown:
        raise InputError(
            f"{name}: unknown key {unknown[0]!r} (allowed: {', '.join(sorted(allowed))})"
        )
    missing = sorted(required - set(v))
    if missing:
        raise InputError(f"{name}: missing key {missing[0]!r}")
    return v
