"""How each airframe flies the primitive tasks: a multirotor hovers and flies straight at
bounded acceleration; a fixed wing keeps flying, steers by L1 guidance within its roll limit,
orbits to hold and glides in to land.

Each ``fly_<kind>`` steers the vehicle's state through one step and says whether the task is
done. The pilot reads the flight controller it serves (state, flavour, parameters, speeds).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from mavplan.cornering import Cornering
from mavplan.sim import dynamics as dyn
from mavplan.sim.autopilots import Limits
from mavplan.sim.tasks import Task

if TYPE_CHECKING:
    from mavplan.sim.flight import FlightController

ROLLOUT_DECEL_M_S2 = 3.0
STOPPED_M_S = 0.3
"""A vehicle on the ground slower than this has come to rest (landing detected)."""


class Pilot:
    """What both airframes share: the end conditions of the tasks."""

    def __init__(self, fc: FlightController) -> None:
        self.fc = fc

    def fly(self, t: Task, lim: Limits, dt: float) -> bool:
        """Fly task ``t`` for ``dt`` simulated seconds; True once it is done."""
        return getattr(self, f"fly_{t.kind}")(t, lim, dt)

    def _goto_speed(self) -> float:
        """Speed of a leg: the cruise speed, or RTL's own while returning."""
        fc = self.fc
        rtl_speed = fc.f.rtl_speed_m_s(fc.p)
        if fc.rtl.stage is not None and rtl_speed is not None:
            return rtl_speed
        return fc.cruise_m_s

    def _takeoff_done(self, t: Task) -> bool:
        s = self.fc.s
        return not s.on_ground and s.z >= t.target[2] - 0.5 * self.fc.f.altitude_acceptance_m()

    def _climb_done(self, t: Task) -> bool:
        return abs(self.fc.s.z - t.target[2]) <= self.fc.f.altitude_acceptance_m()

    def _goto_done(self, t: Task) -> bool:
        s, f = self.fc.s, self.fc.f
        tx, ty, tz = t.target
        reached = math.hypot(tx - s.x, ty - s.y) <= t.radius
        if not reached and f.passes_finish_line():
            lx, ly = tx - t.prev[0], ty - t.prev[1]
            reached = math.hypot(lx, ly) > 1e-6 and (s.x - tx) * lx + (s.y - ty) * ly > 0
        return reached and abs(s.z - tz) <= f.altitude_acceptance_m()


class MultirotorPilot(Pilot):
    """Hover, climb and fly legs at the parameters' speeds, braking for corners and stops."""

    def idle(self, lim: Limits, dt: float) -> None:
        """Armed on the ground, not flying."""
        self._step(0.0, 0.0, 0.0, lim, dt)

    def fly_takeoff(self, t: Task, lim: Limits, dt: float) -> bool:
        s = self.fc.s
        vx, vy = self._hold_velocity(t.target[0], t.target[1], lim)
        vz = dyn.vertical_speed(s.z, t.target[2], lim.takeoff_m_s, lim.sink_m_s)
        self._step(vx, vy, vz, lim, dt)
        return self._takeoff_done(t)

    def fly_climb(self, t: Task, lim: Limits, dt: float) -> bool:
        s = self.fc.s
        vz = dyn.vertical_speed(s.z, t.target[2], lim.climb_m_s, lim.sink_m_s)
        vx, vy = self._hold_velocity(t.target[0], t.target[1], lim)
        self._step(vx, vy, vz, lim, dt)
        return self._climb_done(t)

    def fly_goto(self, t: Task, lim: Limits, dt: float) -> bool:
        s = self.fc.s
        tx, ty, tz = t.target
        d = math.hypot(tx - s.x, ty - s.y)
        vz = dyn.vertical_speed(s.z, tz, lim.climb_m_s, lim.sink_m_s)
        cruise = self._goto_speed()
        ux, uy = dyn.track_direction(s.x, s.y, t.prev, (tx, ty), max(t.radius, 2.0))
        if t.end_speed > 0.0:
            speed = self._braking_speed(d - t.radius, t.end_speed, cruise, lim)
        else:
            speed = self._braking_speed(d, 0.0, cruise, lim)
        speed = min(cruise, speed)
        if math.isfinite(lim.jerk_m_s3):  # the leg's speed changes jerk-limited, as its path's
            speed = min(speed, dyn.path_step(s, speed, lim.accel_m_s2, lim.jerk_m_s3, dt))
        self._step(ux * speed, uy * speed, vz, lim, dt, on_path=True)
        return self._goto_done(t)

    def _step(
        self, vx: float, vy: float, vz: float, lim: Limits, dt: float, on_path: bool = False
    ) -> None:
        """One step towards the velocity (vx, vy, vz); off a mission leg (``on_path``) the
        path's speed follows the vehicle's, for the next leg to start from."""
        s = self.fc.s
        dyn.step_multirotor(s, vx, vy, vz, lim.accel_m_s2, dt, self.fc.airspeed_max_m_s)
        if not on_path:
            s.path_speed, s.path_accel = s.ground_speed, 0.0

    @staticmethod
    def _braking_speed(distance: float, end_speed: float, cruise: float, lim: Limits) -> float:
        """The highest speed from which the vehicle still slows to ``end_speed`` within
        ``distance`` m: jerk-limited (``mavplan.cornering``) when its jerk is."""
        v = dyn.braking_speed(distance, end_speed, lim.accel_m_s2)
        if not math.isfinite(lim.jerk_m_s3) or distance <= 0.0:
            return v
        ramp = Cornering(cruise, dyn.BRAKE_FRACTION * lim.accel_m_s2, lim.jerk_m_s3)
        return min(v, ramp.reach_m_s(end_speed, distance))

    def fly_hold(self, t: Task, lim: Limits, dt: float) -> bool:
        s = self.fc.s
        tx, ty, tz = t.target
        vz = dyn.vertical_speed(s.z, tz, lim.climb_m_s, lim.sink_m_s)
        vx, vy = self._hold_velocity(tx, ty, lim)
        self._step(vx, vy, vz, lim, dt)
        return self.fc.t >= t.until

    def fly_land(self, t: Task, lim: Limits, dt: float) -> bool:
        s = self.fc.s
        vx, vy = self._hold_velocity(t.target[0], t.target[1], lim)
        height = s.z - self.fc.home[2]
        vz = -(lim.sink_m_s if height > lim.land_slow_below_m else lim.land_m_s)
        self._step(vx, vy, vz, lim, dt)
        return s.on_ground

    def _hold_velocity(self, tx: float, ty: float, lim: Limits) -> tuple[float, float]:
        s = self.fc.s
        dx, dy = tx - s.x, ty - s.y
        d = math.hypot(dx, dy)
        if d < 1e-6:
            return 0.0, 0.0
        v = min(lim.max_m_s, dyn.braking_speed(d, 0.0, lim.accel_m_s2))
        return dx / d * v, dy / d * v


class FixedWingPilot(Pilot):
    """Roll out and climb along the heading, follow legs by L1 guidance, orbit, glide in."""

    @property
    def bank_limit(self) -> float:
        """The fixed wing's roll limit (FW_R_LIM / ROLL_LIMIT_DEG), radians."""
        fc = self.fc
        return math.radians(fc.p.get("FW_R_LIM" if fc.f.autopilot == "px4" else "ROLL_LIMIT_DEG"))

    def idle(self, lim: Limits, dt: float) -> None:
        """Armed on the ground, not flying."""
        s = self.fc.s
        dyn.step_fixedwing(s, s.course, 0.0, 0.0, 3.0, 0.5, dt)

    def fly_takeoff(self, t: Task, lim: Limits, dt: float) -> bool:
        """Roll until its airspeed lifts it, climb at the take-off pitch through the air (its
        climb gradient over the ground is flatter downwind, steeper upwind). ArduPlane holds a
        heading (verify_takeoff: update_heading_hold of the course its GPS showed 2 s into the
        roll, the heading it stands in unless the wind moved it), so in a crosswind it drifts;
        PX4's flavour holds that course over the ground."""
        s = self.fc.s
        rolling = s.on_ground and s.airspeed < lim.min_m_s
        climb = 0.0 if rolling else s.airspeed * math.tan(t.pitch_rad)
        accel = lim.accel_m_s2 + 1.0
        s.speed_demand = s.airspeed  # TECS starts its demand where the take-off leaves it
        if self.fc.f.autopilot == "ardupilot":
            err = (t.course - s.course + math.pi) % (2 * math.pi) - math.pi
            turn = math.copysign(math.inf, err)
            dyn.step_fixedwing_lateral(s, turn, lim.cruise_m_s, climb, accel, 0.3, dt, err)
        else:
            dyn.step_fixedwing(s, t.course, lim.cruise_m_s, climb, accel, 0.3, dt)
        return self._takeoff_done(t)

    def fly_climb(self, t: Task, lim: Limits, dt: float) -> bool:
        s = self.fc.s
        vz = dyn.vertical_speed(s.z, t.target[2], lim.climb_m_s, lim.sink_m_s)
        dx, dy = dyn.orbit_direction(s.x, s.y, t.target[0], t.target[1], lim.loiter_radius_m)
        self._step(math.atan2(dy, dx), self.fc.cruise_m_s, vz, lim, dt)
        return self._climb_done(t)

    def fly_goto(self, t: Task, lim: Limits, dt: float) -> bool:
        s = self.fc.s
        tx, ty, tz = t.target
        vz = dyn.vertical_speed(s.z, tz, lim.climb_m_s, lim.sink_m_s)
        cruise = self._goto_speed()
        accel = dyn.l1_lateral_accel(s, t.prev, (tx, ty), *self.fc.f.guidance(self.fc.p))
        speed, rate = self._airspeed(cruise, lim, dt)
        dyn.step_fixedwing_lateral(s, accel, speed, vz, rate, self.bank_limit, dt)
        return self._goto_done(t)

    def fly_hold(self, t: Task, lim: Limits, dt: float) -> bool:
        s = self.fc.s
        tx, ty, tz = t.target
        vz = dyn.vertical_speed(s.z, tz, lim.climb_m_s, lim.sink_m_s)
        dx, dy = dyn.orbit_direction(s.x, s.y, tx, ty, t.orbit_radius or lim.loiter_radius_m)
        self._step(math.atan2(dy, dx), self.fc.cruise_m_s, vz, lim, dt)
        return self.fc.t >= t.until

    def fly_land(self, t: Task, lim: Limits, dt: float) -> bool:
        """Turn towards the landing point at height, glide down once lined up, roll out."""
        s = self.fc.s
        tx, ty, tz = t.target
        if s.on_ground:
            dyn.step_fixedwing(s, s.course, 0.0, 0.0, ROLLOUT_DECEL_M_S2, 0.3, dt)
            return s.ground_speed < STOPPED_M_S
        d = math.hypot(tx - s.x, ty - s.y)
        bearing = math.atan2(ty - s.y, tx - s.x)
        error = abs((bearing - s.track + math.pi) % (2 * math.pi) - math.pi)
        if d < 2 * lim.turn_radius_m and (error > math.pi / 2 or d < 1.0):
            accel, vz = 0.0, -lim.sink_m_s  # over or past the point: put it down
        else:
            accel = dyn.l1_lateral_accel(s, t.prev, (tx, ty), *self.fc.f.guidance(self.fc.p))
            if error < math.radians(30):
                glide = (s.z - tz) * s.ground_speed / max(d, 1.0)
                vz = -min(lim.sink_m_s, max(lim.land_m_s, glide))
            else:
                vz = 0.0
        speed, rate = self._airspeed(0.5 * (lim.min_m_s + lim.cruise_m_s), lim, dt)
        dyn.step_fixedwing_lateral(s, accel, speed, vz, rate, self.bank_limit, dt)
        return False

    def _step(self, course: float, speed: float, vz: float, lim: Limits, dt: float) -> None:
        speed, rate = self._airspeed(speed, lim, dt)
        dyn.step_fixedwing(self.fc.s, course, speed, vz, rate, self.bank_limit, dt)

    def _airspeed(self, target: float, lim: Limits, dt: float) -> tuple[float, float]:
        """The airspeed (true m/s) to fly towards ``target`` this step and the rate (m/s²) to
        get there: ArduPlane's TECS demand (``dynamics.tecs_speed_demand``), which its airspeed
        follows with a lag of ``dynamics.TECS_AIRSPEED_LAG_S``; PX4's flavour ``target`` at
        the airframe's acceleration limit."""
        s = self.fc.s
        if not lim.sink_min_m_s:
            return target, lim.accel_m_s2
        s.speed_demand = dyn.tecs_speed_demand(s.speed_demand, target, s.airspeed, lim, dt)
        return s.speed_demand, abs(s.speed_demand - s.airspeed) / dyn.TECS_AIRSPEED_LAG_S
