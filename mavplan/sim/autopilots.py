"""What makes the built-in vehicle look and behave like PX4 or like ArduPilot.

Everything firmware-specific lives here: heartbeat identity, flight-mode numbering
(``custom_mode``), how the parameters (their tables are ``param_tables``) set the flight speed
and acceptance radius, mission quirks (ArduPilot's home at seq 0),
boot timing, command result codes and the status texts. The numbers are the firmware's
documented defaults (PX4 1.17 SIH, ArduCopter/ArduPlane 4.7 SITL); see each table.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from mavplan.sim.param_tables import (
    ARDUCOPTER_PARAMS,
    ARDUPLANE_PARAMS,
    PX4_FIXEDWING_PARAMS,
    PX4_MULTIROTOR_PARAMS,
)
from mavplan.sim.params import ParamSpec

MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_AUTOPILOT_PX4 = 12
MAV_TYPE_FIXED_WING = 1
MAV_TYPE_QUADROTOR = 2

MAV_RESULT_ACCEPTED = 0
MAV_RESULT_TEMPORARILY_REJECTED = 1
MAV_RESULT_DENIED = 2
MAV_RESULT_UNSUPPORTED = 3
MAV_RESULT_FAILED = 4

# MAV_PROTOCOL_CAPABILITY bits (common.xml). FTP is deliberately not claimed.
CAP_MISSION_FLOAT = 1
CAP_PARAM_FLOAT = 2
CAP_MISSION_INT = 4
CAP_COMMAND_INT = 8
CAP_PARAM_ENCODE_BYTEWISE = 16
CAP_SET_POSITION_TARGET_GLOBAL_INT = 256
CAP_MAVLINK2 = 8192
CAP_MISSION_FENCE = 16384
CAP_MISSION_RALLY = 32768
CAP_PARAM_ENCODE_C_CAST = 131072
_CAPS_COMMON = (
    CAP_MISSION_FLOAT
    | CAP_PARAM_FLOAT
    | CAP_MISSION_INT
    | CAP_COMMAND_INT
    | CAP_SET_POSITION_TARGET_GLOBAL_INT
    | CAP_MAVLINK2
    | CAP_MISSION_FENCE
    | CAP_MISSION_RALLY
)

GRAVITY_M_S2 = 9.80665


def l1_distance_m(speed: float, period_s: float, damping: float) -> float:
    """Look-ahead distance of L1 guidance (AP_L1_Control) at ground speed ``speed`` (m/s):
    period·damping·V/π, metres."""
    return max(damping * period_s * speed / math.pi, 1.0)


class Mode(enum.Enum):
    """Flight modes the vehicle implements, independent of how a firmware numbers them."""

    MANUAL = "manual"
    STABILIZED = "stabilized"
    ALTCTL = "altctl"
    POSCTL = "posctl"
    READY = "ready"
    TAKEOFF = "takeoff"
    HOLD = "hold"
    MISSION = "mission"
    RTL = "rtl"
    LAND = "land"
    GUIDED = "guided"
    BRAKE = "brake"
    """ArduCopter's: stop and hold; MAVSDK's "Hold" there, which its arm() switches to from
    AUTO, RTL and LAND."""


ARDUCOPTER_CORNER_SCALE = 1.6
"""ArduCopter's corners are as fast as a corner radius (``mavplan.cornering``) of 1.6 times
WPNAV_RADIUS: fitted to real ArduCopter 4.7 SITL flights of tests/data/fleet-sitl-3.yaml's
routes (WPNAV_ACCEL 5 m/s², WPNAV_JERK 1 m/s³, WPNAV_RADIUS 5 m: 8 m), the blend of its S-curve
legs that starts the next leg while the last one slows down: the built-in then flies those
routes 0.6-2.8 % slower than the real one."""
PX4_JERK_SHARE = 0.375
PX4_CORNER_SHARE = 0.24
"""PX4's corners: its speed at a waypoint is sqrt(a·R·cot(θ/2)), R = MPC_XY_TRAJ_P times the
acceptance radius (computeMaxSpeedInWaypoint), its speed changes jerk-limited by MPC_JERK_AUTO;
real PX4 1.17 SIH flights of tests/data/fleet-sitl-2.yaml's routes, its position control lagging
those setpoints, took as long as 0.375 of that jerk (1.5 of 4 m/s³) with 0.24 of that R (0.6 m
of 0.5 · 5 m): the built-in then flies those routes within 0.3-1.4 % of the real time."""


@dataclass(frozen=True)
class Limits:
    """Flight-envelope numbers the dynamics use, SI units, read from the parameters."""

    cruise_m_s: float
    """Horizontal speed of missions and RTL before any DO_CHANGE_SPEED."""
    max_m_s: float
    """Hard cap on horizontal speed (DO_CHANGE_SPEED cannot exceed it)."""
    min_m_s: float
    """Slowest airspeed (fixed wing) or 0 (multirotor)."""
    accel_m_s2: float
    climb_m_s: float
    sink_m_s: float
    land_m_s: float
    """Final descent speed when landing."""
    land_slow_below_m: float
    """Height under which the landing descent slows to ``land_m_s``."""
    takeoff_m_s: float
    turn_radius_m: float
    """Fixed wing: tightest turn at cruise speed; multirotor: 0."""
    loiter_radius_m: float
    jerk_m_s3: float = math.inf
    """Multirotor: how fast its horizontal acceleration changes in missions (m/s³)."""
    corner_scale: float = 1.0
    """Multirotor: the radius of its corner speeds (``mavplan.cornering``) over a waypoint's
    acceptance radius."""
    sink_min_m_s: float = 0.0
    """ArduPlane: TECS_SINK_MIN, its sink rate gliding at cruise (m/s); 0: no TECS, the
    airspeed changes at ``accel_m_s2`` (``dynamics.tecs_speed_demand``)."""


@dataclass(frozen=True)
class Flavour:
    """One autopilot and airframe: identity, modes, parameters and behaviour switches."""

    autopilot: str  # "px4" | "ardupilot"
    vehicle: str  # "multirotor" | "fixedwing"
    mav_autopilot: int
    mav_type: int
    params: tuple[ParamSpec, ...]
    param_encoding: str
    capabilities: int
    version: tuple[int, int, int]
    boot_s: float
    """Simulated seconds from power-on until GPS fix, position estimate and home."""
    boot_mode: Mode
    ready_mode: Mode | None
    """Mode switched to by itself once the position estimate is good (PX4 goes to Hold)."""
    armable_modes: frozenset[Mode]
    mission_home_at_seq0: bool
    mission_request_retry_s: float
    """Wall seconds before a missing mission item is requested again."""
    mission_transfer_timeout_s: float
    """Wall seconds without progress before an upload is abandoned."""
    arm_denied_result: int
    mode_denied_result: int
    announces_commands: bool
    """ArduPilot says "Mission: 2 WP" at each command and "Reached command #2"."""
    init_s: float = 0.0
    """Simulated seconds after power-on in MAV_STATE_BOOT (ArduPilot refuses missions then)."""
    origin_at: float = 1.0
    """Fraction of ``boot_s`` at which the estimator sets its origin and home (ArduPilot before
    it has an absolute position; PX4 together with it)."""
    rewinds_mission_on_disarm: bool = False
    """ArduCopter goes back to its first mission item on disarming (after the landing too)."""
    arms_on_origin: bool = False
    """ArduCopter arms once its EKF has an origin, on a predicted position; GUIDED and AUTO
    still wait for the absolute one ("Mode change to GUIDED failed: requires position")."""

    # ----------------------------------------------------------------- modes
    def custom_mode(self, mode: Mode) -> int:
        """HEARTBEAT.custom_mode for ``mode``."""
        if self.autopilot == "px4":
            main, sub = _PX4_MODES[mode]
            return (main << 16) | (sub << 24)
        table = _PLANE_MODES if self.vehicle == "fixedwing" else _COPTER_MODES
        return table[mode]

    def has_mode(self, mode: Mode) -> bool:
        if self.autopilot == "px4":
            return mode in _PX4_MODES
        return mode in (_PLANE_MODES if self.vehicle == "fixedwing" else _COPTER_MODES)

    def mode_from_set_mode(self, param2: float, param3: float) -> Mode | None:
        """The mode a MAV_CMD_DO_SET_MODE asks for (custom main/sub or mode number), or None."""
        if not (math.isfinite(param2) and param2 == int(param2)):
            return None
        if self.autopilot == "px4":
            sub = int(param3) if math.isfinite(param3) else 0
            for mode, (main_mode, sub_mode) in _PX4_MODES.items():
                if main_mode == int(param2) and sub_mode == sub:
                    return mode
            return None
        table = _PLANE_MODES if self.vehicle == "fixedwing" else _COPTER_MODES
        for mode, number in table.items():
            if number == int(param2):
                return mode
        return None

    def base_mode_flags(self, mode: Mode) -> int:
        """MAV_MODE_FLAG bits besides SAFETY_ARMED for ``mode``."""
        custom, stabilize, guided, auto, manual = 1, 16, 8, 4, 64
        if mode in (Mode.MANUAL,):
            return custom | manual
        if mode in (Mode.STABILIZED, Mode.ALTCTL):
            return custom | manual | stabilize
        if mode is Mode.POSCTL:
            return custom | manual | stabilize | guided
        if mode is Mode.GUIDED:
            return custom | stabilize | guided
        return custom | stabilize | guided | auto

    def mode_name(self, mode: Mode) -> str:
        """The name the firmware's own ground stations show."""
        if self.autopilot == "px4":
            return _PX4_NAMES[mode]
        return mode_name_ardupilot(mode, self.vehicle)

    # ----------------------------------------------------------------- speeds
    def limits(self, p, tas_per_eas: float = 1.0) -> Limits:
        """Envelope from the current parameters ``p`` (a ParamStore). A fixed wing's airspeed
        parameters are equivalent airspeeds: ``tas_per_eas`` (the air's sqrt(ρ0/ρ)) makes them
        the true airspeed it flies (no wind: ground speed)."""
        if self.autopilot == "px4" and self.vehicle == "multirotor":
            vmax = p.get("MPC_XY_VEL_MAX")
            return Limits(
                cruise_m_s=min(p.get("MPC_XY_CRUISE"), vmax),
                max_m_s=vmax,
                min_m_s=0.0,
                accel_m_s2=p.get("MPC_ACC_HOR"),
                jerk_m_s3=PX4_JERK_SHARE * p.get("MPC_JERK_AUTO"),
                corner_scale=PX4_CORNER_SHARE * p.get("MPC_XY_TRAJ_P"),
                climb_m_s=p.get("MPC_Z_V_AUTO_UP"),
                sink_m_s=p.get("MPC_Z_V_AUTO_DN"),
                land_m_s=p.get("MPC_LAND_SPEED"),
                land_slow_below_m=p.get("MPC_LAND_ALT1"),
                takeoff_m_s=p.get("MPC_TKO_SPEED"),
                turn_radius_m=0.0,
                loiter_radius_m=0.0,
            )
        if self.autopilot == "ardupilot" and self.vehicle == "multirotor":
            return Limits(
                cruise_m_s=p.get("WPNAV_SPEED") / 100.0,
                max_m_s=ARDUCOPTER_MAX_SPEED_M_S,
                min_m_s=0.0,
                accel_m_s2=p.get("WPNAV_ACCEL") / 100.0,
                jerk_m_s3=p.get("WPNAV_JERK"),
                corner_scale=ARDUCOPTER_CORNER_SCALE,
                climb_m_s=p.get("WPNAV_SPEED_UP") / 100.0,
                sink_m_s=p.get("WPNAV_SPEED_DN") / 100.0,
                land_m_s=p.get("LAND_SPEED") / 100.0,
                land_slow_below_m=p.get("LAND_ALT_LOW") / 100.0,
                takeoff_m_s=p.get("WPNAV_SPEED_UP") / 100.0,
                turn_radius_m=0.0,
                loiter_radius_m=0.0,
            )
        if self.autopilot == "px4":
            names = ("FW_AIRSPD_TRIM", "FW_AIRSPD_MIN", "FW_AIRSPD_MAX", "FW_R_LIM")
            climb, sink, loiter = "FW_T_CLMB_MAX", "FW_T_SINK_MAX", "NAV_LOITER_RAD"
            sink_min = 0.0
        else:
            names = ("AIRSPEED_CRUISE", "AIRSPEED_MIN", "AIRSPEED_MAX", "ROLL_LIMIT_DEG")
            climb, sink, loiter = "TECS_CLMB_MAX", "TECS_SINK_MAX", "WP_LOITER_RAD"
            sink_min = p.get("TECS_SINK_MIN")
        trim, vmin, vmax = (tas_per_eas * p.get(n) for n in names[:3])
        roll = p.get(names[3])
        cruise = min(max(trim, vmin), vmax)
        return Limits(
            cruise_m_s=cruise,
            max_m_s=vmax,
            min_m_s=vmin,
            accel_m_s2=2.0,
            climb_m_s=p.get(climb),
            sink_m_s=p.get(sink),
            land_m_s=FIXEDWING_FLARE_SINK_M_S,
            land_slow_below_m=0.0,
            takeoff_m_s=p.get(climb),
            turn_radius_m=cruise**2 / (GRAVITY_M_S2 * math.tan(math.radians(roll))),
            loiter_radius_m=p.get(loiter),
            sink_min_m_s=sink_min,
        )

    def change_speed(
        self, p, speed_type: float, requested_m_s: float, tas_per_eas: float = 1.0
    ) -> float:
        """Speed a DO_CHANGE_SPEED of ``requested_m_s`` (param1 ``speed_type``: 0 airspeed,
        1 ground speed) results in, capped like the firmware. ArduPlane takes a ground speed as
        the floor MIN_GROUNDSPEED under its cruise (plane-jet with AIRSPEED_CRUISE at 50.8 m/s
        true airspeed flew 50.7 m/s with a 50 m/s floor) and an airspeed as equivalent."""
        lim = self.limits(p, tas_per_eas)
        if self.autopilot == "ardupilot" and self.vehicle == "fixedwing":
            if speed_type == 1.0:
                requested_m_s = max(requested_m_s, lim.cruise_m_s)
            else:
                requested_m_s *= tas_per_eas
        return min(max(requested_m_s, lim.min_m_s), lim.max_m_s)

    @property
    def multirotor_airspeed_max_m_s(self) -> float:
        """A multirotor's top airspeed, its tilt limit against its drag: ArduCopter SITL's quad
        (ANGLE_MAX 30°) 10.3 m/s, PX4 SIH's (MPC_TILTMAX_AIR 45°, SIH_KDV 1 N per m/s on
        1 kg) 10.1 m/s, both measured at full tilt in still air."""
        return 10.1 if self.autopilot == "px4" else 10.3

    # ----------------------------------------------------------------- navigation
    def acceptance_radius_m(self, p, item_param2: float) -> float:
        """Horizontal distance at which a waypoint counts as reached (a fixed wing's own
        switching is ``fixedwing_switch_m``)."""
        if self.autopilot == "px4":
            return item_param2 if item_param2 > 0 else p.get("NAV_ACC_RAD")
        if self.vehicle == "multirotor":
            return p.get("WPNAV_RADIUS") / 100.0  # ArduCopter ignores the item's param2
        return item_param2 if item_param2 > 0 else p.get("WP_RADIUS")

    def guidance(self, p) -> tuple[float, float]:
        """Fixed wing lateral guidance (period s, damping), as the vehicle's parameters set it:
        ArduPlane's L1 controller (NAVL1_PERIOD, NAVL1_DAMPING) or PX4's NPFG (NPFG_PERIOD,
        NPFG_DAMPING), both flown as the L1 law (dynamics.l1_lateral_accel)."""
        prefix = "NPFG" if self.autopilot == "px4" else "NAVL1"
        return p.get(f"{prefix}_PERIOD"), p.get(f"{prefix}_DAMPING")

    def fixedwing_switch_m(self, p, item_param2: float, turn_rad: float, speed: float) -> float:
        """Fixed wing: distance to a waypoint at which it counts as reached and the turn onto
        the next leg (``turn_rad`` away) starts, at ground speed ``speed`` (m/s).

        ArduPlane (Plane::verify_nav_wp): the item's param2 when set, else
        AP_L1_Control::turn_distance: WP_RADIUS, at most the L1 distance, scaled by the turn
        over 90°; past the waypoint's finish line it is reached too (``passes_finish_line``).
        PX4 (Navigator::get_acceptance_radius): the item's radius (else NAV_ACC_RAD), at least
        NPFG's switch distance, NPFG_SW_DST_MLT (0.32) of its track-error bound V·period·damping.
        """
        period, damping = self.guidance(p)
        if self.autopilot == "px4":
            return max(self.acceptance_radius_m(p, item_param2), 0.32 * speed * period * damping)
        if item_param2 > 0:
            return item_param2
        distance_90 = min(p.get("WP_RADIUS"), l1_distance_m(speed, period, damping))
        return distance_90 * min(turn_rad, math.pi / 2) / (math.pi / 2)

    def altitude_acceptance_m(self) -> float:
        return 0.8 if self.vehicle == "multirotor" else 10.0

    def passes_finish_line(self) -> bool:
        """ArduPlane also counts a waypoint reached once it is past the line through it."""
        return self.autopilot == "ardupilot" and self.vehicle == "fixedwing"

    def default_takeoff_altitude_m(self, p) -> float:
        """Height above home of a takeoff without an altitude (PX4 Takeoff mode, ArduPlane)."""
        if self.autopilot == "px4":
            return p.get("MIS_TAKEOFF_ALT")
        return p.get("TKOFF_ALT") if "TKOFF_ALT" in p else ARDUCOPTER_DEFAULT_TAKEOFF_M

    def takeoff_altitude_m(self, p, requested_m: float) -> float:
        """Height above home a NAV_TAKEOFF item asking for ``requested_m`` climbs to.

        PX4 never takes off lower than MIS_TAKEOFF_ALT; ArduPilot uses the item's altitude.
        """
        if self.autopilot == "px4":
            return max(requested_m, p.get("MIS_TAKEOFF_ALT"))
        return requested_m if requested_m > 0 else self.default_takeoff_altitude_m(p)

    def rtl_altitude_m(self, p) -> float:
        if self.autopilot == "px4":
            return p.get("RTL_RETURN_ALT")
        if self.vehicle == "multirotor":
            return p.get("RTL_ALT") / 100.0
        return p.get("RTL_ALTITUDE")

    def rtl_speed_m_s(self, p) -> float | None:
        """RTL's own speed, or None to fly at the cruise speed."""
        if self.autopilot == "ardupilot" and self.vehicle == "multirotor":
            v = p.get("RTL_SPEED") / 100.0
            return v if v > 0 else None
        return None

    def rtl_lands(self) -> bool:
        return self.vehicle == "multirotor"

    def mission_end(self) -> Mode:
        """What happens when the last item is done and it was no landing."""
        if self.autopilot == "ardupilot" and self.vehicle == "fixedwing":
            return Mode.RTL
        return Mode.HOLD

    def mission_current_seq(self, seq: int, count: int) -> int:
        """MISSION_CURRENT.seq for the controller's current item ``seq`` of ``count``: real PX4
        1.17 SIH stays on its last item once the mission is done; ArduPilot reports as is."""
        return min(seq, count - 1) if self.autopilot == "px4" and count else seq

    def moves_home_on_landing(self) -> bool:
        """Real PX4 1.17 SIH sets home where it stands once landed and disarmed after a flight."""
        return self.autopilot == "px4"

    def disarm_after_landing_s(self, p) -> float:
        if self.autopilot == "px4":
            return p.get("COM_DISARM_LAND")
        if self.vehicle == "multirotor":
            return ARDUCOPTER_LAND_DISARM_S
        return p.get("LAND_DISARMDELAY")

    def disarm_idle_s(self, p) -> float:
        """Armed on the ground without taking off for this long disarms (0 = never)."""
        if self.autopilot == "px4":
            return p.get("COM_DISARM_PRFLT")
        if self.vehicle == "multirotor":
            return p.get("DISARM_DELAY")
        return 0.0

    def needs_mission_start_on_ground(self) -> bool:
        """ArduCopter in AUTO on the ground waits for MISSION_START (SITL has no throttle)."""
        return self.autopilot == "ardupilot" and self.vehicle == "multirotor"

    def mission_sequential_do(self) -> bool:
        """PX4 runs DO items when reached; ArduPilot runs them as the previous NAV item starts."""
        return self.autopilot == "px4"

    # ----------------------------------------------------------------- texts
    def banner(self) -> list[str]:
        v = ".".join(str(n) for n in self.version)
        if self.autopilot == "px4":
            return []
        name = "ArduPlane" if self.vehicle == "fixedwing" else "ArduCopter"
        frame = "PLANE" if self.vehicle == "fixedwing" else "QUAD/X"
        return [f"{name} V{v} (mavplan sim)", f"Frame: {frame}"]

    def ready_text(self) -> str:
        return "Ready for takeoff!" if self.autopilot == "px4" else "EKF3 IMU0 is using GPS"


ARDUCOPTER_MAX_SPEED_M_S = 20.0
"""ArduCopter's WPNAV_SPEED range tops out at 2000 cm/s; the SITL quad cannot fly faster."""
ARDUCOPTER_LAND_DISARM_S = 1.0
ARDUCOPTER_DEFAULT_TAKEOFF_M = 2.5
FIXEDWING_FLARE_SINK_M_S = 0.5

# PX4 custom main/sub modes (px4_custom_mode.h).
_PX4_MODES = {
    Mode.MANUAL: (1, 0),
    Mode.ALTCTL: (2, 0),
    Mode.POSCTL: (3, 0),
    Mode.READY: (4, 1),
    Mode.TAKEOFF: (4, 2),
    Mode.HOLD: (4, 3),
    Mode.MISSION: (4, 4),
    Mode.RTL: (4, 5),
    Mode.LAND: (4, 6),
    Mode.STABILIZED: (7, 0),
}
_PX4_NAMES = {
    Mode.MANUAL: "MANUAL",
    Mode.ALTCTL: "ALTCTL",
    Mode.POSCTL: "POSCTL",
    Mode.READY: "AUTO.READY",
    Mode.TAKEOFF: "AUTO.TAKEOFF",
    Mode.HOLD: "AUTO.LOITER",
    Mode.MISSION: "AUTO.MISSION",
    Mode.RTL: "AUTO.RTL",
    Mode.LAND: "AUTO.LAND",
    Mode.STABILIZED: "STABILIZED",
}
# ArduCopter mode numbers (Copter/mode.h) and ArduPlane mode numbers (Plane/mode.h).
_COPTER_MODES = {
    Mode.STABILIZED: 0,
    Mode.ALTCTL: 2,
    Mode.MISSION: 3,
    Mode.GUIDED: 4,
    Mode.HOLD: 5,
    Mode.RTL: 6,
    Mode.LAND: 9,
    Mode.POSCTL: 16,
    Mode.BRAKE: 17,
}
_PLANE_MODES = {
    Mode.MANUAL: 0,
    Mode.STABILIZED: 2,
    Mode.ALTCTL: 5,
    Mode.MISSION: 10,
    Mode.RTL: 11,
    Mode.HOLD: 12,
    Mode.TAKEOFF: 13,
    Mode.GUIDED: 15,
}
_COPTER_NAMES = {
    Mode.STABILIZED: "STABILIZE",
    Mode.ALTCTL: "ALT_HOLD",
    Mode.MISSION: "AUTO",
    Mode.GUIDED: "GUIDED",
    Mode.HOLD: "LOITER",
    Mode.RTL: "RTL",
    Mode.LAND: "LAND",
    Mode.POSCTL: "POSHOLD",
    Mode.BRAKE: "BRAKE",
}
_PLANE_NAMES = {
    Mode.MANUAL: "MANUAL",
    Mode.STABILIZED: "STABILIZE",
    Mode.ALTCTL: "FBWA",
    Mode.MISSION: "AUTO",
    Mode.RTL: "RTL",
    Mode.HOLD: "LOITER",
    Mode.TAKEOFF: "TAKEOFF",
    Mode.GUIDED: "GUIDED",
}


def mode_name_ardupilot(mode: Mode, vehicle: str) -> str:
    return (_PLANE_NAMES if vehicle == "fixedwing" else _COPTER_NAMES)[mode]


_COPTER_ARMABLE = frozenset({Mode.STABILIZED, Mode.ALTCTL, Mode.POSCTL, Mode.HOLD, Mode.GUIDED})
_PX4_ARMABLE = frozenset(
    {
        Mode.MANUAL,
        Mode.STABILIZED,
        Mode.ALTCTL,
        Mode.POSCTL,
        Mode.READY,
        Mode.TAKEOFF,
        Mode.HOLD,
        Mode.MISSION,
    }
)


def flavour(autopilot: str, vehicle: str = "multirotor") -> Flavour:
    """The Flavour of ``autopilot`` (px4, ardupilot) flying ``vehicle`` (multirotor, fixedwing)."""
    fixedwing = vehicle == "fixedwing"
    if autopilot == "px4":
        return Flavour(
            autopilot="px4",
            vehicle=vehicle,
            mav_autopilot=MAV_AUTOPILOT_PX4,
            mav_type=MAV_TYPE_FIXED_WING if fixedwing else MAV_TYPE_QUADROTOR,
            params=PX4_FIXEDWING_PARAMS if fixedwing else PX4_MULTIROTOR_PARAMS,
            param_encoding="bytewise",
            capabilities=_CAPS_COMMON | CAP_PARAM_ENCODE_BYTEWISE,
            version=(1, 17, 0),
            boot_s=1.0,
            boot_mode=Mode.MANUAL,
            ready_mode=Mode.HOLD,
            armable_modes=_PX4_ARMABLE,
            mission_home_at_seq0=False,
            mission_request_retry_s=0.25,
            mission_transfer_timeout_s=5.0,
            arm_denied_result=MAV_RESULT_TEMPORARILY_REJECTED,
            mode_denied_result=MAV_RESULT_DENIED,
            announces_commands=False,
        )
    if autopilot == "ardupilot":
        return Flavour(
            autopilot="ardupilot",
            vehicle=vehicle,
            mav_autopilot=MAV_AUTOPILOT_ARDUPILOTMEGA,
            mav_type=MAV_TYPE_FIXED_WING if fixedwing else MAV_TYPE_QUADROTOR,
            params=ARDUPLANE_PARAMS if fixedwing else ARDUCOPTER_PARAMS,
            param_encoding="cast",
            capabilities=_CAPS_COMMON | CAP_PARAM_ENCODE_C_CAST,
            version=(4, 7, 0),
            boot_s=25.0,
            boot_mode=Mode.MANUAL if fixedwing else Mode.STABILIZED,
            ready_mode=None,
            armable_modes=frozenset(set(_PLANE_MODES) - {Mode.RTL})
            if fixedwing
            else _COPTER_ARMABLE,
            mission_home_at_seq0=True,
            mission_request_retry_s=1.0,
            mission_transfer_timeout_s=8.0,
            arm_denied_result=MAV_RESULT_FAILED,
            mode_denied_result=MAV_RESULT_FAILED,
            announces_commands=True,
            init_s=1.0,
            origin_at=0.45,
            arms_on_origin=not fixedwing,
            rewinds_mission_on_disarm=not fixedwing,
        )
    raise ValueError(f"unknown autopilot {autopilot!r}")
