"""A whole flight of a plan in the built-in vehicle, through our MAVSDK code, judged on its truth.

A harness above both sides of the link: it drives ``mavplan.sim`` (the vehicle) with
``mavplan.vehicle`` (the client), which never import each other.

``fly_builtin`` starts the built-in vehicle at the mission's home, standing in its start heading,
flies the mission with ``mavplan.vehicle.fly`` (upload, speed cap, arm, log), stops the vehicle
and returns the report on the telemetry together with the vehicle's true track and its phases.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mavplan.sim.link import free_udp_port
from mavplan.sim.param_tables import ARDUPLANE_JET_TECS, ARDUPLANE_PARAMS
from mavplan.sim.vehicle import SimVehicle

if TYPE_CHECKING:
    from mavplan.mission import Mission
    from mavplan.planning.result import Plan
    from mavplan.wind import Wind


ARDUPLANE_PLANE_AIRSPEED_MAX_M_S = next(
    p.default for p in ARDUPLANE_PARAMS if p.name == "AIRSPEED_MAX"
)


@dataclass(frozen=True)
class BuiltinFlight:
    """A flown plan: the report dict, how the flight ended, the true track (columns t, x, y, z,
    vx, vy, vz in the plan's ENU frame: s, m, m/s) and vehicle seconds of its phases."""

    report: dict[str, Any]
    end: str
    track: np.ndarray
    roll_s: float
    """Start of the take-off (the vehicle first moves)."""
    airborne_s: float
    """End of the take-off: at H (10 m short), at 99 % of the speed the vehicle was capped at
    (V_max, or less where its parameters cannot reach it) and past q0 (a plane takes off behind
    it: its first pass, ``report.first_pass_s``), whichever comes last."""
    arrival_s: float
    """The true track's closest pass by the plan's end qF (a plane passes its last waypoint
    a few metres off, and a 10 Hz log at 50 m/s is 5 m apart: the report, judging samples
    within 3 m, may not see the arrival)."""
    end_miss_m: float
    """How far from qF that pass was, metres."""
    notes: tuple[str, ...] = ()
    """What ``fly`` warned about (``FlightResult.notes``)."""

    @property
    def flight_s(self) -> float:
        """Seconds from the take-off roll to the arrival at qF."""
        return self.arrival_s - self.roll_s

    @property
    def takeoff_s(self) -> float:
        return self.airborne_s - self.roll_s

    def top_speed_m_s(self, *, takeoff: bool) -> float:
        """Highest true ground speed during the take-off (``takeoff``) or after it, m/s."""
        t = self.track[:, 0]
        keep = t < self.airborne_s if takeoff else t >= self.airborne_s
        return float(np.hypot(self.track[keep, 4], self.track[keep, 5]).max())


def airframe_params(plan: Plan, m: Mission) -> dict[str, float]:
    """The airframe's own parameters: an ArduPlane flown faster than the ``plane`` model's
    AIRSPEED_MAX (its table's default) gets plane-jet's TECS limits, as the real flights pick
    SITL's plane-jet model for those speeds (tests/sitl.py)."""
    fast = plan.scenario.uav.airspeed_max_m_s > ARDUPLANE_PLANE_AIRSPEED_MAX_M_S
    if m.profile.firmware == "ardupilot" and m.profile.vehicle == "fixedwing" and fast:
        return dict(ARDUPLANE_JET_TECS)
    return {}


def fly_builtin(
    plan: Plan,
    m: Mission,
    out_dir: str | Path,
    *,
    speedup: float = 100.0,
    timeout_s: float = 120.0,
    params: dict[str, float] | None = None,
    wind: Wind | None = None,
) -> BuiltinFlight:
    """Fly mission ``m`` of ``plan`` in the built-in vehicle at ``speedup``, logging to
    ``out_dir``/flight.jsonl; the vehicle falls silent after ``timeout_s`` wall seconds.
    ``params`` are the vehicle's own settings it starts with (a user's tuning); ``wind`` blows
    as SITL's does (``SimVehicle``)."""
    from mavplan import flightlog, report, vehicle

    port = free_udp_port()
    sim = SimVehicle(
        autopilot=m.profile.firmware,
        vehicle=m.profile.vehicle,
        url=f"udpout://127.0.0.1:{port}",
        speedup=speedup,
        home=(m.home_lat_deg, m.home_lon_deg, m.home_alt_m),
        heading_deg=m.start_heading_deg or 0.0,
        params={**airframe_params(plan, m), **(params or {})},
        wind=wind,
    ).start()
    watchdog = threading.Timer(timeout_s, sim.stop)
    watchdog.daemon = True
    watchdog.start()
    try:
        log = Path(out_dir) / "flight.jsonl"
        result = vehicle.fly(m, plan, f"udpin://127.0.0.1:{port}", log)
        r = report.analyse(flightlog.read_flight(log), plan)
        raw = sim.track()
    finally:
        watchdog.cancel()
        sim.stop()
    lat, lon = sim.frame.to_geodetic(raw[:, 1], raw[:, 2])
    x, y = plan.scenario.frame().to_enu(lat, lon)
    track = np.column_stack([raw[:, 0], x, y, raw[:, 3:]])
    uav = plan.scenario.uav
    speed = np.hypot(track[:, 4], track[:, 5])
    moving = np.flatnonzero(speed > 0.5)
    cruise = result.upload.speed.effective_m_s if result.upload else uav.v_max_m_s
    up = np.flatnonzero((track[:, 3] >= uav.altitude_m - 10.0) & (speed >= 0.99 * cruise))
    to_end = np.hypot(x - uav.end_m[0], y - uav.end_m[1])
    closest = int(np.argmin(to_end))
    airborne = float(track[up[0], 0]) if len(up) else float(track[-1, 0])
    past_q0 = report.first_pass_s(track[:, 0], track[:, 1:3], np.asarray(uav.start_m, float))
    return BuiltinFlight(
        report=r,
        end=result.end,
        track=track,
        roll_s=float(track[moving[0], 0]) if len(moving) else 0.0,
        airborne_s=max(airborne, past_q0 or airborne),
        arrival_s=float(track[closest, 0]),
        end_miss_m=float(to_end[closest]),
        notes=tuple(result.notes),
    )
