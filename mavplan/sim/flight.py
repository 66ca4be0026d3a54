"""The flight controller of the built-in vehicle: arming, modes, mission execution, landing.

It owns the kinematic state and advances it in fixed simulated steps. It knows nothing of
MAVLink framing: the vehicle module decodes commands into calls here and turns the events
queued here (status texts, items reached, current item, home) into messages. Positions are
local ENU metres about the origin (the initial home); altitudes are metres above it.

Flying is a sequence of primitive tasks: ``takeoff`` (climb at the spot), ``climb``,
``goto`` (follow the leg from ``prev`` to ``target``, reached inside ``radius``),
``hold`` (hover, or orbit for a fixed wing, until ``until``) and ``land``. The mission engine,
RTL and the flight modes choose the next task when one is done.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

from mavplan.atmosphere import eas2tas, isa
from mavplan.mission import (
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_DO_JUMP,
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_LOITER_TIME,
    MAV_CMD_NAV_LOITER_UNLIM,
    MAV_CMD_NAV_RETURN_TO_LAUNCH,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    PX4_TKO_PITCH_DEG,
)
from mavplan.sim import dynamics as dyn
from mavplan.sim.autopilots import (
    MAV_RESULT_ACCEPTED,
    MAV_RESULT_DENIED,
    MAV_RESULT_FAILED,
    MAV_RESULT_TEMPORARILY_REJECTED,
    Flavour,
    Limits,
    Mode,
)
from mavplan.sim.params import ParamStore

NAV_COMMANDS = frozenset(
    {
        MAV_CMD_NAV_WAYPOINT,
        MAV_CMD_NAV_LOITER_UNLIM,
        MAV_CMD_NAV_LOITER_TIME,
        MAV_CMD_NAV_RETURN_TO_LAUNCH,
        MAV_CMD_NAV_LAND,
        MAV_CMD_NAV_TAKEOFF,
    }
)
DO_COMMANDS = frozenset({MAV_CMD_DO_CHANGE_SPEED, MAV_CMD_DO_JUMP})
SUPPORTED_COMMANDS = NAV_COMMANDS | DO_COMMANDS

MAV_SEVERITY_CRITICAL = 2
MAV_SEVERITY_WARNING = 4
MAV_SEVERITY_INFO = 6

LANDED_ON_GROUND = 1
LANDED_IN_AIR = 2
LANDED_TAKEOFF = 3
LANDED_LANDING = 4

MISSION_STATE_NO_MISSION = 1
MISSION_STATE_NOT_STARTED = 2
MISSION_STATE_ACTIVE = 3
MISSION_STATE_PAUSED = 4
MISSION_STATE_COMPLETE = 5

ROLLOUT_DECEL_M_S2 = 3.0
STOPPED_M_S = 0.3
"""A vehicle on the ground slower than this has come to rest (landing detected)."""
TRACK_INTERVAL_S = 0.1
"""Simulated seconds between samples of the recorded true track."""
MIN_RADIUS_M = 0.05


NEEDS_POSITION = frozenset(
    {Mode.MISSION, Mode.RTL, Mode.LAND, Mode.TAKEOFF, Mode.HOLD, Mode.GUIDED, Mode.BRAKE}
)
"""Modes refused without a position estimate."""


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
class _Task:
    kind: str  # takeoff | climb | goto | hold | land
    target: tuple[float, float, float]
    prev: tuple[float, float] = (0.0, 0.0)
    radius: float = 0.0
    end_speed: float = 0.0
    until: float = math.inf
    orbit_radius: float = 0.0
    pitch_rad: float = 0.0


@dataclass
class _Mission:
    items: list[NavItem] = field(default_factory=list)
    current: int = 0
    state: int = MISSION_STATE_NO_MISSION
    jumps: dict[int, int] = field(default_factory=dict)
    stage: str = ""  # "" | takeoff-first | nav | land-approach | hold | done
    checked: bool = False
    refusal: str | None = None
    """PX4's feasibility verdict (``_px4_refusal``), made once the mission can be checked."""


class FlightController:
    """Flight logic of one vehicle; call :meth:`step` with the fixed simulated step (s)."""

    def __init__(self, flavour: Flavour, params: ParamStore, home_alt_m: float = 0.0) -> None:
        self.f = flavour
        self.p = params
        self.home_alt_m = home_alt_m  # AMSL: the air's density makes airspeeds true ones
        self.s = dyn.State()
        self.t = 0.0
        self.ready = False
        self.armed = False
        self.mode = flavour.boot_mode
        self.home = (0.0, 0.0, 0.0)
        self.home_set = False
        self.m = _Mission()
        self.speed_override: float | None = None
        self.landed_state = LANDED_ON_GROUND
        self.events: list[tuple] = []
        self.track: list[tuple[float, ...]] = []
        self._task: _Task | None = None
        self._rtl_stage: str | None = None
        self._armed_at = 0.0
        self._touchdown_at: float | None = None
        self._took_off = False
        self._auto_armed = False
        self._takeoff_alt_rel = flavour.default_takeoff_altitude_m(params)
        self._next_track = 0.0

    # ================================================================= events and state
    def _text(self, text: str, severity: int = MAV_SEVERITY_INFO) -> None:
        self.events.append(("text", severity, text))

    def _set_current(self, seq: int) -> None:
        if seq != self.m.current:
            self.m.current = seq
            self.events.append(("current", seq))

    @property
    def tas_per_eas(self) -> float:
        """True over equivalent airspeed in the standard atmosphere where the vehicle is."""
        if self.f.vehicle != "fixedwing":
            return 1.0
        return eas2tas(*isa(self.home_alt_m + self.s.z))

    @property
    def limits(self) -> Limits:
        return self.f.limits(self.p, self.tas_per_eas)

    @property
    def cruise_m_s(self) -> float:
        """Horizontal speed the vehicle flies missions at now (m/s)."""
        if self.speed_override is not None:
            return self.speed_override
        return self.limits.cruise_m_s

    @property
    def mission_items(self) -> list[NavItem]:
        return self.m.items

    @property
    def mission_current(self) -> int:
        return self.m.current

    @property
    def mission_state(self) -> int:
        return self.m.state

    def set_origin(self) -> None:
        """The estimator's origin, which is home: called by the vehicle's boot timeline (on
        PX4 together with the position estimate)."""
        self.set_home(self.s.x, self.s.y, self.s.z)
        if self.f.autopilot == "ardupilot":
            self._text("EKF3 IMU0 origin set")

    def set_ready(self) -> None:
        """GPS fix and absolute position estimate: called by the vehicle's boot timeline."""
        self.ready = True
        if not self.home_set:
            self.set_origin()
        self._check_mission()
        self._text(self.f.ready_text())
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
            self._text(reason, MAV_SEVERITY_CRITICAL)
            return self.f.arm_denied_result, reason
        self.armed = True
        self._armed_at = self.t
        self._took_off = False
        self._auto_armed = False
        self._touchdown_at = None
        self._text("Armed by external command" if px4 else "Arming motors")
        if self.mode is Mode.MISSION:
            self._mission_resume()
        elif self.mode is Mode.TAKEOFF:
            self._task = self._takeoff_task(self.home[2] + self._takeoff_alt_rel)
        return MAV_RESULT_ACCEPTED, None

    def disarm(self, force: bool = False, reason: str = "external command") -> int:
        """MAV_CMD_COMPONENT_ARM_DISARM(0): disarming in the air needs the force magic."""
        if not self.armed:
            return MAV_RESULT_ACCEPTED
        if not self.s.on_ground and not force:
            self._text("Disarming denied: not landed", MAV_SEVERITY_CRITICAL)
            return MAV_RESULT_DENIED if self.f.autopilot == "px4" else MAV_RESULT_FAILED
        self.armed = False
        self._auto_armed = False
        self._task = None
        self._rtl_stage = None
        if self._took_off and self.s.on_ground and self.f.moves_home_on_landing():
            self.set_home(self.s.x, self.s.y, self.s.z)
        self._text(f"Disarmed by {reason}" if self.f.autopilot == "px4" else "Disarming motors")
        if self.f.rewinds_mission_on_disarm and self.m.state in (
            MISSION_STATE_ACTIVE,
            MISSION_STATE_COMPLETE,
        ):
            # ArduCopter resets its mission on disarming (before its LAND item completes):
            # MISSION_CURRENT then shows the first item, still active
            self.m.jumps.clear()
            self.m.stage = ""
            self.m.state = MISSION_STATE_ACTIVE
            self._set_current(self._first_seq())
        return MAV_RESULT_ACCEPTED

    def set_mode(self, mode: Mode) -> tuple[int, str | None]:
        """MAV_CMD_DO_SET_MODE with a mode this flavour has: (MAV_RESULT, reason or None)."""
        if mode is self.mode:
            if mode is Mode.MISSION and self.m.state == MISSION_STATE_COMPLETE:
                self._mission_restart()
            return MAV_RESULT_ACCEPTED, None
        if mode in NEEDS_POSITION and not self.ready:
            return self._deny_mode(
                mode, "no position estimate" if self.f.autopilot == "px4" else "requires position"
            )
        if mode is Mode.MISSION:
            if not self._nav_indices():
                return self._deny_mode(mode, "no mission")
            refusal = self.m.refusal  # checked at upload or, uploaded before, at the position
            if refusal is not None:
                # real PX4 1.17 drops the reason's STATUSTEXT (it sends it as an EVENT only)
                self._text("Switching to Mission is currently not available", MAV_SEVERITY_CRITICAL)
                return self.f.mode_denied_result, refusal
            if (
                self.f.needs_mission_start_on_ground()
                and self.s.on_ground
                and self._first_nav_command() != MAV_CMD_NAV_TAKEOFF
            ):
                self._text("Auto: Missing Takeoff Cmd", MAV_SEVERITY_CRITICAL)
                return self.f.mode_denied_result, "Auto: Missing Takeoff Cmd"
        if self.mode is Mode.MISSION and self.m.state == MISSION_STATE_ACTIVE:
            self.m.state = MISSION_STATE_PAUSED
        self.mode = mode
        self._rtl_stage = None
        if self.f.autopilot == "ardupilot":
            self.speed_override = None  # ArduPilot forgets DO_CHANGE_SPEED on a mode change
        self._enter_mode()
        return MAV_RESULT_ACCEPTED, None

    def _check_mission(self) -> None:
        """PX4's feasibility check of a new mission, as soon as it has a position to check from
        (a parameter changed later does not check it again)."""
        if not self.m.checked and self.ready:
            self.m.checked, self.m.refusal = True, self._px4_refusal()

    def _px4_refusal(self) -> str | None:
        """Why PX4's mission feasibility check refuses the fixed-wing mission, or None: a landing
        approached from a waypoint more steeply than FW_LND_ANG (+0.1°), or from below; a
        landing or take-off that MIS_TKO_LAND_REQ requires and the mission lacks (0: none,
        1: take-off, 2: landing, 3: both, 4 and 5 on the ground: both or neither)."""
        if self.f.autopilot != "px4" or self.f.vehicle != "fixedwing":
            return None
        items = self.m.items
        landing = takeoff = False
        for prev, it in itertools.pairwise([None, *items]):
            takeoff |= it.command == MAV_CMD_NAV_TAKEOFF
            if it.command != MAV_CMD_NAV_LAND or prev is None:
                continue
            landing = True
            if prev.command != MAV_CMD_NAV_WAYPOINT or prev.x is None or it.x is None:
                continue
            drop = prev.z - it.z
            if drop <= 0:
                return "Mission rejected: the approach waypoint must be above the landing point"
            slope = drop / max(math.hypot(prev.x - it.x, prev.y - it.y), 1e-9)
            if slope > math.tan(math.radians(self.p.get("FW_LND_ANG") + 0.1)):
                return "Mission rejected: the landing glide slope is steeper than FW_LND_ANG"
        required = int(self.p.get("MIS_TKO_LAND_REQ"))
        missing = {
            1: not takeoff,
            2: not landing,
            3: not (takeoff and landing),
            4: takeoff != landing,
            5: takeoff != landing,
        }
        if missing.get(required, False):
            return f"Mission rejected: MIS_TKO_LAND_REQ {required} wants a take-off or landing"
        return None

    def _deny_mode(self, mode: Mode, why: str) -> tuple[int, str]:
        text = f"Mode change to {self.f.mode_name(mode)} failed: {why}"
        px4 = self.f.autopilot == "px4"
        self._text(text, MAV_SEVERITY_CRITICAL if px4 else MAV_SEVERITY_WARNING)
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
            self._task = self._takeoff_task(self.home[2] + (alt or 1.0))
            return MAV_RESULT_ACCEPTED, None
        self._takeoff_alt_rel = alt or self.f.default_takeoff_altitude_m(self.p)
        self.mode = Mode.TAKEOFF
        self._rtl_stage = None
        self._task = self._takeoff_task(self.home[2] + self._takeoff_alt_rel)
        return MAV_RESULT_ACCEPTED, None

    def land(self) -> tuple[int, str | None]:
        """MAV_CMD_NAV_LAND sent as a command: land where the vehicle is."""
        if not self.f.has_mode(Mode.LAND):
            return MAV_RESULT_FAILED, "no LAND mode"
        return self.set_mode(Mode.LAND)

    def mission_start(self, first: int = 0) -> tuple[int, str | None]:
        """MAV_CMD_MISSION_START: AUTO now, and on ArduCopter the go-ahead to leave the ground."""
        if not self._nav_indices():
            return MAV_RESULT_FAILED, "no mission"
        if first > 0:
            self.set_current_item(first)
        if self.mode is not Mode.MISSION:
            result, why = self.set_mode(Mode.MISSION)
            if result != MAV_RESULT_ACCEPTED:
                return result, why
        if self.armed:
            self._auto_armed = True
            if self.m.state == MISSION_STATE_COMPLETE:
                self._mission_restart()
            elif self._task is None:
                self._mission_resume()
        return MAV_RESULT_ACCEPTED, None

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
        self._rtl_stage = None
        self._task = self._goto_task((x, y, z), end_speed=0.0, radius=1.0)
        return MAV_RESULT_ACCEPTED

    def set_current_item(self, seq: int) -> bool:
        """MISSION_SET_CURRENT / DO_SET_MISSION_CURRENT; False if ``seq`` is out of range."""
        if not 0 <= seq < len(self.m.items):
            return False
        if self.f.mission_home_at_seq0 and seq == 0 and len(self.m.items) > 1:
            seq = 1
        self._set_current(seq)
        if self.m.state == MISSION_STATE_COMPLETE:
            self.m.state = MISSION_STATE_NOT_STARTED
        if self.mode is Mode.MISSION and self.armed and not self.s.on_ground:
            self._mission_advance(start=True)
        return True

    def load_mission(self, items: list[NavItem]) -> None:
        """A new mission was uploaded complete and valid: it starts over from its first item.
        PX4 checks it only if its items changed (its mission_id is their CRC): the same mission
        uploaded again keeps the verdict its parameters gave before."""
        same = repr(items) == repr(self.m.items)  # repr: NaN params compare equal
        checked, refusal = self.m.checked, self.m.refusal
        self.m = _Mission(items=items)
        if same:
            self.m.checked, self.m.refusal = checked, refusal
        self._check_mission()
        self.m.state = (
            MISSION_STATE_NOT_STARTED if self._nav_indices() else MISSION_STATE_NO_MISSION
        )
        self.m.current = -1
        self._set_current(0)  # ArduPilot too: its current item is home until the mission runs
        if self.f.autopilot == "px4":
            self.speed_override = None
        if self.mode is Mode.MISSION and self.armed and not self.s.on_ground:
            self._mission_advance(start=True)

    # ================================================================= modes
    def _enter_mode(self) -> None:
        mode = self.mode
        if mode is Mode.MISSION:
            if self.m.state == MISSION_STATE_COMPLETE:
                self._mission_restart()
            else:
                self._mission_resume()
        elif mode is Mode.RTL:
            self._rtl_start()
        elif mode is Mode.LAND:
            self._task = None if self.s.on_ground else self._land_task(self.s.x, self.s.y)
        elif mode is Mode.TAKEOFF:
            self._takeoff_alt_rel = self.f.default_takeoff_altitude_m(self.p)
            if self.armed:
                self._task = self._takeoff_task(self.home[2] + self._takeoff_alt_rel)
        else:
            self._hold_here()

    def _hold_here(self) -> None:
        if self.s.on_ground:
            self._task = None
            return
        s = self.s
        self._task = _Task("hold", (s.x, s.y, s.z), orbit_radius=self.limits.loiter_radius_m)

    # ================================================================= task makers
    def _takeoff_task(self, z: float, pitch_deg: float = 0.0) -> _Task:
        """Climb to ``z``; a fixed wing climbs out at the flight-path angle ``pitch_deg``
        (NAV_TAKEOFF param1), or PX4's FW_TKO_PITCH_MIN default without one."""
        pitch = pitch_deg if pitch_deg > 0 else PX4_TKO_PITCH_DEG
        return _Task("takeoff", (self.s.x, self.s.y, z), pitch_rad=math.radians(pitch))

    def _goto_task(
        self,
        target: tuple[float, float, float],
        end_speed: float,
        radius: float,
        prev: tuple[float, float] | None = None,
    ) -> _Task:
        start = prev if prev is not None else (self.s.x, self.s.y)
        return _Task("goto", target, prev=start, radius=radius, end_speed=end_speed)

    def _land_task(self, x: float, y: float) -> _Task:
        return _Task("land", (x, y, self.home[2]), prev=(self.s.x, self.s.y))

    # ================================================================= mission
    def _first_seq(self) -> int:
        return 1 if self.f.mission_home_at_seq0 and len(self.m.items) > 1 else 0

    def _nav_indices(self) -> list[int]:
        start = 1 if self.f.mission_home_at_seq0 else 0
        items = self.m.items
        return [i for i in range(start, len(items)) if items[i].command in NAV_COMMANDS]

    def _first_nav_command(self) -> int | None:
        for it in self.m.items[max(self.m.current, self._first_seq()) :]:
            if it.command in NAV_COMMANDS:
                return it.command
        return None

    def _mission_restart(self) -> None:
        self.m.jumps.clear()
        self.m.state = MISSION_STATE_NOT_STARTED
        self._set_current(self._first_seq())
        self._mission_resume()

    def _mission_resume(self) -> None:
        self.m.stage = ""
        if not self.armed:
            self._task = None
            return
        if self.s.on_ground and self.f.needs_mission_start_on_ground() and not self._auto_armed:
            self._task = None  # ArduCopter waits for MAV_CMD_MISSION_START
            return
        self._mission_advance(start=True)

    def _item_xy(self, it: NavItem) -> tuple[float, float]:
        if it.x is None or it.y is None:
            return self.s.x, self.s.y
        return it.x, it.y

    def _next_nav(self, seq: int) -> NavItem | None:
        for it in self.m.items[seq + 1 :]:
            if it.command in NAV_COMMANDS:
                return it
            if it.command == MAV_CMD_DO_JUMP:
                return None
        return None

    def _run_do(self, it: NavItem) -> int | None:
        """Execute a DO item; returns the seq a DO_JUMP jumps to, or None."""
        if it.command == MAV_CMD_DO_CHANGE_SPEED:
            self.change_speed(it.param1, it.param2)
        elif it.command == MAV_CMD_DO_JUMP:
            done = self.m.jumps.get(it.seq, 0)
            if it.param2 < 0 or done < it.param2:
                self.m.jumps[it.seq] = done + 1
                return int(it.param1)
        return None

    def _mission_advance(self, start: bool = False) -> None:
        """Start the current item (``start``) or the one after it, running DO items on the way."""
        items = self.m.items
        seq = max(self.m.current if start else self.m.current + 1, self._first_seq())
        for _ in range(10 * len(items) + 10):  # bounded: a DO_JUMP loop cannot hang us
            if not 0 <= seq < len(items) or items[seq].command in NAV_COMMANDS:
                break
            self._set_current(seq)
            jump = self._run_do(items[seq])
            if self.f.mission_sequential_do():
                self.events.append(("reached", seq))  # PX4 reports DO items as reached too
            seq = jump if jump is not None else seq + 1
        if not 0 <= seq < len(items) or items[seq].command not in NAV_COMMANDS:
            self._mission_complete()
            return
        self._set_current(seq)
        self.m.state = MISSION_STATE_ACTIVE
        it = items[seq]
        if self.f.announces_commands:
            self._text(f"Mission: {seq} {_AP_COMMAND_NAMES[it.command]}")
        if not self.f.mission_sequential_do():
            k = seq + 1
            while k < len(items) and items[k].command == MAV_CMD_DO_CHANGE_SPEED:
                self._run_do(items[k])
                k += 1
        self._start_nav(it)

    def _start_nav(self, it: NavItem) -> None:
        cmd = it.command
        self.m.stage = "nav"
        if cmd == MAV_CMD_NAV_TAKEOFF:
            z = self.home[2] + self.f.takeoff_altitude_m(self.p, it.z - self.home[2])
            if not self.s.on_ground and self.s.z >= z - self.f.altitude_acceptance_m():
                self._nav_reached(it)
            else:
                self._task = self._takeoff_task(z, it.param1)
            return
        if self.s.on_ground and cmd != MAV_CMD_NAV_LAND:
            # Only PX4 gets here on the ground (ArduCopter refused AUTO): it takes off by itself.
            rel = max(self.f.default_takeoff_altitude_m(self.p), it.z - self.home[2])
            self.m.stage = "takeoff-first"
            self._task = self._takeoff_task(self.home[2] + rel)
            return
        if cmd == MAV_CMD_NAV_RETURN_TO_LAUNCH:
            self._rtl_start()
            return
        x, y = self._item_xy(it)
        prev = self._leg_start()
        if cmd == MAV_CMD_NAV_LAND:
            if self.f.vehicle == "multirotor" and math.hypot(x - self.s.x, y - self.s.y) > 1.0:
                self.m.stage = "land-approach"
                self._task = self._goto_task((x, y, self.s.z), 0.0, 0.5, prev)
            else:
                self._task = self._land_task(x, y)
            return
        radius = max(self.f.acceptance_radius_m(self.p, it.param2), MIN_RADIUS_M)
        end_speed, turn = 0.0, math.pi / 2  # ArduPlane's next_turn_angle without a next leg
        nxt = self._next_nav(it.seq)
        if (
            cmd == MAV_CMD_NAV_WAYPOINT
            and it.param1 <= 0
            and nxt is not None
            and nxt.command in (MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LAND)
        ):
            lim = self.limits
            end_speed = dyn.corner_speed(
                prev, (x, y), self._item_xy(nxt), radius, self.cruise_m_s, lim.accel_m_s2
            )
            turn = dyn.turn_angle(prev, (x, y), self._item_xy(nxt))
        if self.f.vehicle == "fixedwing":
            radius = self.f.fixedwing_switch_m(self.p, it.param2, turn, self.cruise_m_s)
        self._task = self._goto_task((x, y, it.z), end_speed, radius, prev)

    def _leg_start(self) -> tuple[float, float]:
        """Where the leg to a new item starts: the waypoint just reached, else here."""
        t = self._task
        if t is not None and t.kind in ("goto", "hold"):
            return t.target[0], t.target[1]
        return self.s.x, self.s.y

    def _nav_reached(self, it: NavItem) -> None:
        self.events.append(("reached", it.seq))
        if self.f.announces_commands:
            self._text(f"Reached command #{it.seq}")
        cmd = it.command
        if cmd == MAV_CMD_NAV_LOITER_UNLIM:
            self.m.stage = "hold"
            r = abs(it.param3) if it.param3 else self.limits.loiter_radius_m
            x, y = self._item_xy(it)
            self._task = _Task("hold", (x, y, it.z), orbit_radius=r)
            return
        if cmd in (MAV_CMD_NAV_LAND, MAV_CMD_NAV_RETURN_TO_LAUNCH) and self.s.on_ground:
            self._mission_complete()
            return
        self._mission_advance()

    def _mission_complete(self) -> None:
        self.m.state = MISSION_STATE_COMPLETE
        self.m.stage = "done"
        px4 = self.f.autopilot == "px4"
        if self.s.on_ground:
            if px4:
                self._text("Mission finished, landed")
            self._task = None
            return
        if self.f.mission_end() is Mode.RTL:
            self._text("Mission complete, changing mode to RTL")
            self.mode = Mode.RTL
            self._rtl_start()
            return
        if px4:
            self._text("Mission finished, loitering")
        self._hold_here()

    def _mission_task_done(self, t: _Task) -> None:
        it = self.m.items[self.m.current]
        stage = self.m.stage
        if stage == "takeoff-first":
            self._start_nav(it)
        elif stage == "land-approach":
            self.m.stage = "nav"
            self._task = self._land_task(*self._item_xy(it))
        elif stage == "hold" or t.kind == "land":
            self._nav_reached(it)
        elif (
            t.kind == "goto"
            and it.param1 > 0
            and it.command
            in (
                MAV_CMD_NAV_WAYPOINT,
                MAV_CMD_NAV_LOITER_TIME,
            )
        ):
            self.m.stage = "hold"
            r = self.limits.loiter_radius_m
            self._task = _Task("hold", t.target, orbit_radius=r, until=self.t + it.param1)
        else:
            self._nav_reached(it)

    # ================================================================= RTL
    def _rtl_start(self) -> None:
        if self.s.on_ground:
            self._task = None
            return
        self._rtl_stage = "climb"
        z = max(self.s.z, self.home[2] + self.f.rtl_altitude_m(self.p))
        self._task = _Task("climb", (self.s.x, self.s.y, z))

    def _rtl_task_done(self, t: _Task) -> None:
        hx, hy, _ = self.home
        if self._rtl_stage == "climb":
            self._rtl_stage = "return"
            self._task = self._goto_task((hx, hy, t.target[2]), 0.0, 1.0)
        elif self._rtl_stage == "return" and self.f.rtl_lands():
            self._rtl_stage = "land"
            self._task = self._land_task(hx, hy)
        elif self._rtl_stage == "return":
            self._rtl_stage = "loiter"
            r = self.limits.loiter_radius_m
            self._task = _Task("hold", (hx, hy, self.s.z), orbit_radius=r)
        elif self._rtl_stage == "land":
            self._rtl_stage = None
            self._task = None
            if self.mode is Mode.MISSION:
                self._nav_reached(self.m.items[self.m.current])

    # ================================================================= stepping
    def step(self, dt: float) -> None:
        """Advance the simulation by ``dt`` simulated seconds."""
        self.t += dt
        done = None
        if self.armed:
            done = self._fly(dt)
        else:
            dyn.step_unpowered(self.s, dt)
        self._update_landed()
        if done is not None and done is self._task:
            self._task_done(done)
        if self.t >= self._next_track:
            self._next_track = self.t + TRACK_INTERVAL_S
            s = self.s
            self.track.append((self.t, s.x, s.y, s.z, s.vx, s.vy, s.vz))

    def _fly(self, dt: float) -> _Task | None:
        """Fly the current task for one step; returns it if it is finished."""
        lim = self.limits
        if self._task is None and not self.s.on_ground:
            self._hold_here()
        t = self._task
        if t is None:
            self._ground_idle(lim, dt)
            return None
        return t if getattr(self, f"_fly_{t.kind}")(t, lim, dt) else None

    def _task_done(self, t: _Task) -> None:
        if self._rtl_stage is not None:
            self._rtl_task_done(t)
        elif self.mode is Mode.MISSION and self.m.stage not in ("", "done"):
            self._mission_task_done(t)
        elif t.kind == "takeoff":
            if self.f.autopilot == "px4" and self.mode is Mode.TAKEOFF:
                self.mode = Mode.HOLD
            self._hold_here()
        elif t.kind == "goto":
            self._task = _Task("hold", t.target, orbit_radius=self.limits.loiter_radius_m)
        else:
            self._task = None

    def _ground_idle(self, lim: Limits, dt: float) -> None:
        if self.f.vehicle == "fixedwing":
            dyn.step_fixedwing(self.s, self.s.course, 0.0, 0.0, 3.0, 0.5, dt)
        else:
            dyn.step_multirotor(self.s, 0.0, 0.0, 0.0, lim.accel_m_s2, dt)
        idle = self.f.disarm_idle_s(self.p)
        if not self._took_off and idle > 0 and self.t - self._armed_at > idle:
            self.disarm(reason="auto preflight disarming")

    # ----------------------------------------------------------------- primitives
    def _fly_takeoff(self, t: _Task, lim: Limits, dt: float) -> bool:
        s = self.s
        self._took_off = True
        if self.f.vehicle == "fixedwing":
            rolling = s.on_ground and s.ground_speed < lim.min_m_s
            climb = 0.0 if rolling else s.ground_speed * math.tan(t.pitch_rad)
            dyn.step_fixedwing(s, s.course, lim.cruise_m_s, climb, lim.accel_m_s2 + 1.0, 0.3, dt)
        else:
            vx, vy = self._hold_velocity(t.target[0], t.target[1], lim)
            vz = dyn.vertical_speed(s.z, t.target[2], lim.takeoff_m_s, lim.sink_m_s)
            dyn.step_multirotor(s, vx, vy, vz, lim.accel_m_s2, dt)
        return not s.on_ground and s.z >= t.target[2] - 0.5 * self.f.altitude_acceptance_m()

    def _fly_climb(self, t: _Task, lim: Limits, dt: float) -> bool:
        s = self.s
        vz = dyn.vertical_speed(s.z, t.target[2], lim.climb_m_s, lim.sink_m_s)
        if self.f.vehicle == "fixedwing":
            dx, dy = dyn.orbit_direction(s.x, s.y, t.target[0], t.target[1], lim.loiter_radius_m)
            self._step_fw(math.atan2(dy, dx), self.cruise_m_s, vz, lim, dt)
        else:
            vx, vy = self._hold_velocity(t.target[0], t.target[1], lim)
            dyn.step_multirotor(s, vx, vy, vz, lim.accel_m_s2, dt)
        return abs(s.z - t.target[2]) <= self.f.altitude_acceptance_m()

    def _fly_goto(self, t: _Task, lim: Limits, dt: float) -> bool:
        s = self.s
        tx, ty, tz = t.target
        d = math.hypot(tx - s.x, ty - s.y)
        vz = dyn.vertical_speed(s.z, tz, lim.climb_m_s, lim.sink_m_s)
        cruise = self.cruise_m_s
        rtl_speed = self.f.rtl_speed_m_s(self.p)
        if self._rtl_stage is not None and rtl_speed is not None:
            cruise = rtl_speed
        if self.f.vehicle == "fixedwing":
            accel = dyn.l1_lateral_accel(s, t.prev, (tx, ty), *self.f.guidance())
            dyn.step_fixedwing_lateral(s, accel, cruise, vz, lim.accel_m_s2, self._bank_limit, dt)
        else:
            ux, uy = dyn.track_direction(s.x, s.y, t.prev, (tx, ty), max(t.radius, 2.0))
            if t.end_speed > 0.0:
                speed = dyn.braking_speed(d - t.radius, t.end_speed, lim.accel_m_s2)
            else:
                speed = dyn.braking_speed(d, 0.0, lim.accel_m_s2)
            speed = min(cruise, speed)
            dyn.step_multirotor(s, ux * speed, uy * speed, vz, lim.accel_m_s2, dt)
        reached = math.hypot(tx - s.x, ty - s.y) <= t.radius
        if not reached and self.f.passes_finish_line():
            lx, ly = tx - t.prev[0], ty - t.prev[1]
            reached = math.hypot(lx, ly) > 1e-6 and (s.x - tx) * lx + (s.y - ty) * ly > 0
        return reached and abs(s.z - tz) <= self.f.altitude_acceptance_m()

    def _fly_hold(self, t: _Task, lim: Limits, dt: float) -> bool:
        s = self.s
        tx, ty, tz = t.target
        vz = dyn.vertical_speed(s.z, tz, lim.climb_m_s, lim.sink_m_s)
        if self.f.vehicle == "fixedwing":
            dx, dy = dyn.orbit_direction(s.x, s.y, tx, ty, t.orbit_radius or lim.loiter_radius_m)
            self._step_fw(math.atan2(dy, dx), self.cruise_m_s, vz, lim, dt)
        else:
            vx, vy = self._hold_velocity(tx, ty, lim)
            dyn.step_multirotor(s, vx, vy, vz, lim.accel_m_s2, dt)
        return self.t >= t.until

    def _fly_land(self, t: _Task, lim: Limits, dt: float) -> bool:
        if self.f.vehicle == "fixedwing":
            return self._fly_land_fixedwing(t, lim, dt)
        s = self.s
        vx, vy = self._hold_velocity(t.target[0], t.target[1], lim)
        height = s.z - self.home[2]
        vz = -(lim.sink_m_s if height > lim.land_slow_below_m else lim.land_m_s)
        dyn.step_multirotor(s, vx, vy, vz, lim.accel_m_s2, dt)
        return s.on_ground

    def _fly_land_fixedwing(self, t: _Task, lim: Limits, dt: float) -> bool:
        """Turn towards the landing point at height, glide down once lined up, roll out."""
        s = self.s
        tx, ty, tz = t.target
        if s.on_ground:
            dyn.step_fixedwing(s, s.course, 0.0, 0.0, ROLLOUT_DECEL_M_S2, 0.3, dt)
            return s.ground_speed < STOPPED_M_S
        d = math.hypot(tx - s.x, ty - s.y)
        bearing = math.atan2(ty - s.y, tx - s.x)
        error = abs((bearing - s.course + math.pi) % (2 * math.pi) - math.pi)
        if d < 2 * lim.turn_radius_m and (error > math.pi / 2 or d < 1.0):
            accel, vz = 0.0, -lim.sink_m_s  # over or past the point: put it down
        else:
            accel = dyn.l1_lateral_accel(s, t.prev, (tx, ty), *self.f.guidance())
            if error < math.radians(30):
                glide = (s.z - tz) * s.ground_speed / max(d, 1.0)
                vz = -min(lim.sink_m_s, max(lim.land_m_s, glide))
            else:
                vz = 0.0
        speed = 0.5 * (lim.min_m_s + lim.cruise_m_s)
        dyn.step_fixedwing_lateral(s, accel, speed, vz, lim.accel_m_s2, self._bank_limit, dt)
        return False

    @property
    def _bank_limit(self) -> float:
        """The fixed wing's roll limit (FW_R_LIM / ROLL_LIMIT_DEG), radians."""
        return math.radians(
            self.p.get("FW_R_LIM" if self.f.autopilot == "px4" else "ROLL_LIMIT_DEG")
        )

    def _step_fw(self, course: float, speed: float, vz: float, lim: Limits, dt: float) -> None:
        dyn.step_fixedwing(self.s, course, speed, vz, lim.accel_m_s2, self._bank_limit, dt)

    def _hold_velocity(self, tx: float, ty: float, lim: Limits) -> tuple[float, float]:
        s = self.s
        dx, dy = tx - s.x, ty - s.y
        d = math.hypot(dx, dy)
        if d < 1e-6:
            return 0.0, 0.0
        v = min(lim.max_m_s, dyn.braking_speed(d, 0.0, lim.accel_m_s2))
        return dx / d * v, dy / d * v

    # ----------------------------------------------------------------- landed state
    def _update_landed(self) -> None:
        task = self._task.kind if self._task is not None else None
        if not self.s.on_ground:
            self.landed_state = {"takeoff": LANDED_TAKEOFF, "land": LANDED_LANDING}.get(
                task, LANDED_IN_AIR
            )
            return
        if self.s.ground_speed >= STOPPED_M_S:
            return  # still rolling out: not landed yet
        if self.landed_state != LANDED_ON_GROUND:
            self.landed_state = LANDED_ON_GROUND
            if self._took_off:
                self._touchdown_at = self.t
                if self.f.autopilot == "px4":
                    self._text("Landing detected")
        if (
            self.armed
            and self._touchdown_at is not None
            and task != "takeoff"
            and self.t - self._touchdown_at >= self.f.disarm_after_landing_s(self.p)
        ):
            self._touchdown_at = None
            self.disarm(reason="landing")


_AP_COMMAND_NAMES = {
    MAV_CMD_NAV_WAYPOINT: "WP",
    MAV_CMD_NAV_LOITER_UNLIM: "LoitUnlim",
    MAV_CMD_NAV_LOITER_TIME: "LoitTime",
    MAV_CMD_NAV_RETURN_TO_LAUNCH: "RTL",
    MAV_CMD_NAV_LAND: "Land",
    MAV_CMD_NAV_TAKEOFF: "Takeoff",
}
