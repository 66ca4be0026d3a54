"""The primitive tasks the built-in vehicle flies, and the mission items it flies them from.

A task is one of ``takeoff`` (climb at the spot), ``climb``, ``goto`` (follow the leg from
``prev`` to ``target``, reached inside ``radius``), ``hold`` (hover, or orbit for a fixed wing,
until ``until``) and ``land``. Positions are local ENU metres about the origin; z is metres up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mavplan.mission import PX4_TKO_PITCH_DEG
from mavplan.sim import dynamics as dyn


@dataclass(frozen=True)
class NavItem:
    """A mission item in the local frame: x/y metres east/north (None: "where I am"), z up."""

    seq: int
    command: int
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: float | None = None
    y: float | None = None
    z: float = 0.0


@dataclass
class Task:
    kind: str  # takeoff | climb | goto | hold | land
    target: tuple[float, float, float]
    prev: tuple[float, float] = (0.0, 0.0)
    radius: float = 0.0
    end_speed: float = 0.0
    until: float = math.inf
    orbit_radius: float = 0.0
    pitch_rad: float = 0.0
    course: float = 0.0
    """A take-off's course (rad from east): the heading the vehicle stood in."""


def takeoff_task(s: dyn.State, z: float, pitch_deg: float = 0.0) -> Task:
    """Climb from where ``s`` stands to ``z``; a fixed wing climbs out at the flight-path angle
    ``pitch_deg`` (NAV_TAKEOFF param1), or PX4's FW_TKO_PITCH_MIN default without one, on the
    course it stands in."""
    pitch = pitch_deg if pitch_deg > 0 else PX4_TKO_PITCH_DEG
    return Task("takeoff", (s.x, s.y, z), pitch_rad=math.radians(pitch), course=s.course)


def goto_task(
    s: dyn.State,
    target: tuple[float, float, float],
    end_speed: float,
    radius: float,
    prev: tuple[float, float] | None = None,
) -> Task:
    """Fly the leg from ``prev`` (default: where ``s`` is) to ``target``, arriving at
    ``end_speed`` m/s within ``radius`` metres."""
    start = prev if prev is not None else (s.x, s.y)
    return Task("goto", target, prev=start, radius=radius, end_speed=end_speed)


def land_task(s: dyn.State, x: float, y: float, ground_z: float) -> Task:
    """Land at (x, y) on ground ``ground_z`` metres up, approaching from where ``s`` is."""
    return Task("land", (x, y, ground_z), prev=(s.x, s.y))


def hold_task(
    target: tuple[float, float, float], orbit_radius: float, until: float = math.inf
) -> Task:
    """Hover at ``target`` (a fixed wing orbits it at ``orbit_radius`` m) until ``until`` s."""
    return Task("hold", target, orbit_radius=orbit_radius, until=until)
