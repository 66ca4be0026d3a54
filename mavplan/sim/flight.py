"""The flight controller of the built-in vehicle: arming, modes, commands, and each step.

It owns the kinematic state and advances it in fixed simulated steps. It knows nothing of
MAVLink framing: the vehicle module decodes commands into calls here and turns the events
queued here (status texts, items reached, current item, home) into messages. Positions are
local ENU metres about the origin (the initial home); altitudes are metres above it.

Flying is a sequence of primitive tasks (``tasks``), each flown by the airframe's pilot
(``airframes``); the mission engine (``mission_runner``), RTL (``rtl``) and the flight modes
choose the next task when one is done; ``land_detector`` says when it is down.
"""

from __future__ import annotations

import math

from mavplan.atmosphere import eas2tas, isa
from mavplan.items import MAV_CMD_NAV_TAKEOFF
from mavplan.sim import dynamics as dyn
from mavplan.sim.air import Air
from mavplan.sim.airframes import FixedWingPilot, MultirotorPilot
from mavplan.sim.autopilots import (
    MAV_RESULT_ACCEPTED,
    MAV_RESULT_DENIED,
    MAV_RESULT_FAILED,
    MAV_RESULT_TEMPORARILY_REJECTED,
    Flavour,
    Limits,
    Mode,
)
from mavplan.sim.land_detector import LandDetector
from mavplan.sim.mission_runner import MISSION_STATE_COMPLETE, MissionRunner
from mavplan.sim.params import ParamStore
from mavplan.sim.rtl import ReturnToLaunch
from mavplan.sim.tasks import Task, goto_task, hold_task, land_task, takeoff_task
from mavplan.sim.wind_estimate import WindEstimator

MAV_SEVERITY_CRITICAL = 2
MAV_SEVERITY_WARNING = 4
MAV_SEVERITY_INFO = 6

TRACK_INTERVAL_S = 0.1
"""Simulated seconds between samples of the recorded true track."""

NEEDS_POSITION = frozenset(
    {Mode.MISSION, Mode.RTL, Mode.LAND, Mode.TAKEOFF, Mode.HOLD, Mode.GUIDED, Mode.BRAKE}
)
"""Modes refused without a position estimate."""


class FlightController:
    """Flight logic of one vehicle; call :meth:`step` with the fixed simulated step (s)."""

    def __init__(
        self,
        flavour: Flavour,
        params: ParamStore,
        home_alt_m: float = 0.0,
        air: Air | None = None,
    ) -> None:
        self.f = flavour
        self.p = params
        self.home_alt_m = home_alt_m  # AMSL: the air's density makes airspeeds true ones
        self.air = air
        """The moving air, or None: still air, and no airspeed limit on a multirotor."""
        self.s = dyn.State()
        self.wind_estimator = WindEstimator(flavour)
        self.t = 0.0
        self.ready = False
        self.armed = False
        self.mode = flavour.boot_mode
        self.home = (0.0, 0.0, 0.0)
        self.home_set = False
        self.mission = MissionRunner(self)
        self.pilot = (FixedWingPilot if flavour.vehicle == "fixedwing" else MultirotorPilot)(self)
        self.speed_override: float | None = None
        self.land_detector = LandDetector(self)
        self.events: list[tuple] = []
        self.track: list[tuple[float, ...]] = []
        self.task: Task | None = None
        """The primitive being flown, None on the ground."""
        self.rtl = ReturnToLaunch(self)
        self.auto_armed = False
        """ArduCopter's go-ahead (MISSION_START) to fly its mission from the ground."""
        self._takeoff_alt_rel = flavour.default_takeoff_altitude_m(params)
        self._next_track = 0.0

    # ================================================================= events and state
    def text(self, text: str, severity: int = MAV_SEVERITY_INFO) -> None:
        """Queue a STATUSTEXT."""
        self.events.append(("text", severity, text))

    @property
    def tas_per_eas(self) -> float:
        """True over equivalent airspeed in the standard atmosphere where the vehicle is."""
        if self.f.vehicle != "fixedwing":
            return 1.0
        return eas2tas(*isa(self.home_alt_m + self.s.z))

    @property
    def airspeed_max_m_s(self) -> float:
        """A multirotor's airspeed limit in moving air (its airframe's), else none (m/s)."""
        if self.air is None or self.f.vehicle != "multirotor":
            return math.inf
        return self.f.multirotor_airspeed_max_m_s

    @property
    def measured_airspeed_m_s(self) -> float:
        """The true airspeed a pitot reads, turbulence included (m/s)."""
        error = self.air.pitot_error_m_s if self.air is not None else 0.0
        return self.s.airspeed + error

    @property
    def limits(self) -> Limits:
        return self.f.limits(self.p, self.tas_per_eas)

    @property
    def cruise_m_s(self) -> float:
        """Horizontal speed the vehicle flies missions at now (m/s)."""
        if self.speed_override is not None:
            return self.speed_override
        return self.limits.cruise_m_s

    def set_origin(self) -> None:
        """The estimator's origin, which is home: called by the vehicle's boot timeline (on
        PX4 together with the position estimate)."""
        self.set_home(self.s.x, self.s.y, self.s.z)
        if self.f.autopilot == "ardupilot":
            self.text("EKF3 IMU0 origin set")

    def set_ready(self) -> None:
        """GPS fix and absolute position estimate: called by the vehicle's boot timeline."""
        self.ready = True
        if not self.home_set:
            self.set_origin()
        self.mission.check()
        self.text(self.f.ready_text())
        if self.f.ready_mode is not None and self.mode is self.f.boot_mode:
            self.mode = self.f.ready_mode

    def set_home(self, x: float, y: float, z: float) -> None:
        self.home = (x, y, z)
        self.home_set = True
        self.events.append(("home",))

    # ================================================================= commands
    def arm(self, force: bool = False) -> tuple[int, str | None]:
        """MAV_CMD_COMPONENT_ARM_DISARM(1): (MAV_RESULT, reason text or None)."""
        if self.armed:
            return MAV_RESULT_ACCEPTED, None
        px4 = self.f.autopilot == "px4"
        reason = None
        # real PX4 1.17 says which check failed only as an EVENT, which this vehicle lacks
        failed_check = "Arming denied: Resolve system health failures first"
        if not self.s.on_ground:
            reason = "Arming denied: vehicle in air" if px4 else "Arm: Vehicle in air"
        elif not force and not (self.home_set if self.f.arms_on_origin else self.ready):
            reason = failed_check if px4 else "PreArm: Need Position Estimate"
        elif not force and self.mode not in self.f.armable_modes:
            reason = failed_check if px4 else f"Arm: {self.f.mode_name(self.mode)} mode not armable"
        if reason:
            self.text(reason, MAV_SEVERITY_CRITICAL)
            return self.f.arm_denied_result, reason
        self.armed = True
        self.land_detector.armed()
        self.auto_armed = False
        self.text("Armed by external command" if px4 else "Arming motors")
        if self.mode is Mode.MISSION:
            self.mission.resume()
        elif self.mode is Mode.TAKEOFF:
            self.task = takeoff_task(self.s, self.home[2] + self._takeoff_alt_rel)
        return MAV_RESULT_ACCEPTED, None

    def disarm(self, force: bool = False, reason: str = "external command") -> int:
        """MAV_CMD_COMPONENT_ARM_DISARM(0): disarming in the air needs the force magic."""
        if not self.armed:
            return MAV_RESULT_ACCEPTED
        if not self.s.on_ground and not force:
            self.text("Disarming denied: not landed", MAV_SEVERITY_CRITICAL)
            return MAV_RESULT_DENIED if self.f.autopilot == "px4" else MAV_RESULT_FAILED
        self.armed = False
        self.auto_armed = False
        self.task = None
        self.rtl.stage = None
        if self.land_detector.took_off and self.s.on_ground and self.f.moves_home_on_landing():
            self.set_home(self.s.x, self.s.y, self.s.z)
        self.text(f"Disarmed by {reason}" if self.f.autopilot == "px4" else "Disarming motors")
        if self.f.rewinds_mission_on_disarm:
            self.mission.rewind()
        return MAV_RESULT_ACCEPTED

    def set_mode(self, mode: Mode) -> tuple[int, str | None]:
        """MAV_CMD_DO_SET_MODE with a mode this flavour has: (MAV_RESULT, reason or None)."""
        if mode is self.mode:
            if mode is Mode.MISSION and self.mission.state == MISSION_STATE_COMPLETE:
                self.mission.restart()
            return MAV_RESULT_ACCEPTED, None
        if mode in NEEDS_POSITION and not self.ready:
            return self._deny_mode(
                mode, "no position estimate" if self.f.autopilot == "px4" else "requires position"
            )
        if mode is Mode.MISSION:
            if not self.mission.nav_indices():
                return self._deny_mode(mode, "no mission")
            refusal = self.mission.refusal  # checked at upload or, uploaded before, at the position
            if refusal is not None:
                # real PX4 1.17 drops the reason's STATUSTEXT (it sends it as an EVENT only)
                self.text("Switching to Mission is currently not available", MAV_SEVERITY_CRITICAL)
                return self.f.mode_denied_result, refusal
            if (
                self.f.needs_mission_start_on_ground()
                and self.s.on_ground
                and self.mission.first_nav_command() != MAV_CMD_NAV_TAKEOFF
            ):
                self.text("Auto: Missing Takeoff Cmd", MAV_SEVERITY_CRITICAL)
                return self.f.mode_denied_result, "Auto: Missing Takeoff Cmd"
        if self.mode is Mode.MISSION:
            self.mission.pause()
        self.mode = mode
        self.rtl.stage = None
        if self.f.autopilot == "ardupilot":
            self.speed_override = None  # ArduPilot forgets DO_CHANGE_SPEED on a mode change
        self._enter_mode()
        return MAV_RESULT_ACCEPTED, None

    def _deny_mode(self, mode: Mode, why: str) -> tuple[int, str]:
        text = f"Mode change to {self.f.mode_name(mode)} failed: {why}"
        px4 = self.f.autopilot == "px4"
        self.text(text, MAV_SEVERITY_CRITICAL if px4 else MAV_SEVERITY_WARNING)
        return self.f.mode_denied_result, text

    def takeoff(self, altitude_rel_m: float | None) -> tuple[int, str | None]:
        """MAV_CMD_NAV_TAKEOFF sent as a command; ``altitude_rel_m`` above home or None."""
        px4 = self.f.autopilot == "px4"
        if not self.armed:
            return (MAV_RESULT_TEMPORARILY_REJECTED if px4 else MAV_RESULT_FAILED), "not armed"
        alt = altitude_rel_m if altitude_rel_m is not None and altitude_rel_m > 0 else None
        if not px4 and self.f.vehicle == "multirotor":
            if self.mode is not Mode.GUIDED:
                return MAV_RESULT_FAILED, "takeoff needs GUIDED"
            if not self.s.on_ground:
                return MAV_RESULT_FAILED, "already flying"
            self.task = takeoff_task(self.s, self.home[2] + (alt or 1.0))
            return MAV_RESULT_ACCEPTED, None
        self._takeoff_alt_rel = alt or self.f.default_takeoff_altitude_m(self.p)
        self.mode = Mode.TAKEOFF
        self.rtl.stage = None
        self.task = takeoff_task(self.s, self.home[2] + self._takeoff_alt_rel)
        return MAV_RESULT_ACCEPTED, None

    def land(self) -> tuple[int, str | None]:
        """MAV_CMD_NAV_LAND sent as a command: land where the vehicle is."""
        if not self.f.has_mode(Mode.LAND):
            return MAV_RESULT_FAILED, "no LAND mode"
        return self.set_mode(Mode.LAND)

    def change_speed(self, speed_type: float, speed_m_s: float) -> int:
        """MAV_CMD_DO_CHANGE_SPEED: ground/air speed (m/s), capped by the vehicle limits."""
        if speed_type in (2.0, 3.0):  # climb / descent speed: accepted, not modelled
            return MAV_RESULT_ACCEPTED
        if speed_m_s == -2.0:
            self.speed_override = None
        elif speed_m_s > 0:
            self.speed_override = self.f.change_speed(
                self.p, speed_type, speed_m_s, self.tas_per_eas
            )
        return MAV_RESULT_ACCEPTED

    def reposition(self, x: float, y: float, z: float) -> int:
        """MAV_CMD_DO_REPOSITION: fly there and hold (PX4 Hold / ArduPilot GUIDED)."""
        if not self.armed or self.s.on_ground:
            return MAV_RESULT_DENIED
        self.mode = Mode.HOLD if self.f.autopilot == "px4" else Mode.GUIDED
        self.rtl.stage = None
        self.task = goto_task(self.s, (x, y, z), end_speed=0.0, radius=1.0)
        return MAV_RESULT_ACCEPTED

    # ================================================================= modes
    def _enter_mode(self) -> None:
        mode = self.mode
        if mode is Mode.MISSION:
            self.mission.enter()
        elif mode is Mode.RTL:
            self.rtl.start()
        elif mode is Mode.LAND:
            on_ground = self.s.on_ground
            self.task = None if on_ground else land_task(self.s, self.s.x, self.s.y, self.home[2])
        elif mode is Mode.TAKEOFF:
            self._takeoff_alt_rel = self.f.default_takeoff_altitude_m(self.p)
            if self.armed:
                self.task = takeoff_task(self.s, self.home[2] + self._takeoff_alt_rel)
        else:
            self.hold_here()

    def hold_here(self) -> None:
        """Hold where the vehicle is (nothing to fly on the ground)."""
        if self.s.on_ground:
            self.task = None
            return
        s = self.s
        self.task = hold_task((s.x, s.y, s.z), self.limits.loiter_radius_m)

    # ================================================================= stepping
    def step(self, dt: float) -> None:
        """Advance the simulation by ``dt`` simulated seconds."""
        self.t += dt
        done = None
        if self.air is not None:
            self._blow(dt)
        if self.armed:
            done = self._fly(dt)
        else:
            dyn.step_unpowered(self.s, dt)
        self.land_detector.update()
        s = self.s
        self.wind_estimator.update(dt, (s.wx, s.wy), s.airspeed, self.armed, not s.on_ground)
        if done is not None and done is self.task:
            self._task_done(done)
        if self.t >= self._next_track:
            self._next_track = self.t + TRACK_INTERVAL_S
            s = self.s
            self.track.append((self.t, s.x, s.y, s.z, s.vx, s.vy, s.vz))

    def _blow(self, dt: float) -> None:
        """The air the vehicle is carried by now."""
        s = self.s
        air = self.air.step(dt, s.z - self.home[2], not s.on_ground)
        dyn.carry(s, (float(air[0]), float(air[1])))

    def _fly(self, dt: float) -> Task | None:
        """Fly the current task for one step; returns it if it is finished."""
        lim = self.limits
        if self.task is None and not self.s.on_ground:
            self.hold_here()
        t = self.task
        if t is None:
            self.pilot.idle(lim, dt)
            self.land_detector.idle()
            return None
        if t.kind == "takeoff":
            self.land_detector.took_off = True
        return t if self.pilot.fly(t, lim, dt) else None

    def _task_done(self, t: Task) -> None:
        if self.rtl.stage is not None:
            self.rtl.task_done(t)
        elif self.mode is Mode.MISSION and self.mission.running:
            self.mission.task_done(t)
        elif t.kind == "takeoff":
            if self.f.autopilot == "px4" and self.mode is Mode.TAKEOFF:
                self.mode = Mode.HOLD
            self.hold_here()
        elif t.kind == "goto":
            self.task = hold_task(t.target, self.limits.loiter_radius_m)
        else:
            self.task = None
