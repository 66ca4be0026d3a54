"""What the built-in vehicle streams, how often, and each message as its firmware fills it.

Every link has its own schedule (:class:`Streams`), as each MAVLink instance of PX4 and each
serial port of ArduPilot has: the firmware's default rates (PX4's onboard link streams by itself;
ArduPilot by group, at the rate of that group's MAV1_* parameter) until SET_MESSAGE_INTERVAL on
that link changes one. Rates are in simulated time, each message at no more than
``MAX_WALL_RATE_HZ`` on the wall clock; HEARTBEAT also at least once a wall second, so a ground
station never sees the link time out.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from mavplan.sim.autopilots import MAV_RESULT_ACCEPTED, MAV_RESULT_UNSUPPORTED, Flavour, Mode
from mavplan.sim.param_tables import AP_STREAM_PREFIX
from mavplan.sim.params import ParamStore

if TYPE_CHECKING:
    from mavplan.sim.vehicle import SimVehicle

MAX_WALL_RATE_HZ = 100.0

MSG_HEARTBEAT = 0
MSG_SYS_STATUS = 1
MSG_GPS_RAW_INT = 24
MSG_ATTITUDE = 30
MSG_LOCAL_POSITION_NED = 32
MSG_GLOBAL_POSITION_INT = 33
MSG_MISSION_CURRENT = 42
MSG_VFR_HUD = 74
MSG_WIND = 168
MSG_WIND_COV = 231
MSG_AUTOPILOT_VERSION = 148
MSG_EKF_STATUS_REPORT = 193
MSG_HOME_POSITION = 242
MSG_EXTENDED_SYS_STATE = 245

# PX4 streams these on its onboard link without being asked (Hz, simulated time).
PX4_RATES_HZ = {
    MSG_SYS_STATUS: 1.0,
    MSG_EXTENDED_SYS_STATE: 2.0,
    MSG_GPS_RAW_INT: 2.0,
    MSG_ATTITUDE: 10.0,
    MSG_LOCAL_POSITION_NED: 10.0,
    MSG_GLOBAL_POSITION_INT: 10.0,
    MSG_VFR_HUD: 4.0,
    MSG_HOME_POSITION: 0.5,
    MSG_MISSION_CURRENT: 1.0,
    MSG_WIND_COV: 10.0,  # its onboard-mode rate (mavlink_main.cpp), while EKF2 estimates wind
}
# ArduPilot streams by group, at the rate of that group's MAV1_* parameter.
AP_GROUPS = {
    MSG_SYS_STATUS: "EXT_STAT",
    MSG_GPS_RAW_INT: "EXT_STAT",
    MSG_MISSION_CURRENT: "EXT_STAT",
    MSG_GLOBAL_POSITION_INT: "POSITION",
    MSG_LOCAL_POSITION_NED: "POSITION",
    MSG_ATTITUDE: "EXTRA1",
    MSG_VFR_HUD: "EXTRA2",
    MSG_EXTENDED_SYS_STATE: "EXTRA3",
    MSG_EKF_STATUS_REPORT: "EXTRA3",
    MSG_WIND: "EXTRA3",
}
AP_STREAM_IDS = {
    2: ("EXT_STAT",),
    6: ("POSITION",),
    10: ("EXTRA1",),
    11: ("EXTRA2",),
    12: ("EXTRA3",),
}
AP_STREAM_IDS[0] = tuple(g for groups in AP_STREAM_IDS.values() for g in groups)

# MAV_SYS_STATUS_SENSOR bits: gyro, accel, mag, baro, rate/attitude/yaw/z/xy control,
# motor outputs, AHRS, battery; GPS and the pre-arm check are added when they are good.
_SENSORS_BASE = 1 | 2 | 4 | 8 | 1024 | 2048 | 4096 | 8192 | 16384 | 32768 | 0x200000 | 0x2000000
_SENSOR_GPS = 32
_SENSOR_PREARM = 0x10000000
# EKF_STATUS_REPORT flags as ArduCopter 4.7 SITL sends them: attitude, velocities and vertical
# position (in constant-position mode) until GPS is used, then horizontal position (relative,
# absolute, predicted) as well.
EKF_FLAGS_NO_POSITION = 0xA7
EKF_FLAGS_POSITION = 0x33F
MAV_STATE_BOOT = 1

STREAMED = (
    MSG_HEARTBEAT,
    MSG_SYS_STATUS,
    MSG_EXTENDED_SYS_STATE,
    MSG_GPS_RAW_INT,
    MSG_GLOBAL_POSITION_INT,
    MSG_LOCAL_POSITION_NED,
    MSG_ATTITUDE,
    MSG_VFR_HUD,
    MSG_HOME_POSITION,
    MSG_MISSION_CURRENT,
    MSG_EKF_STATUS_REPORT,
    MSG_WIND,
    MSG_WIND_COV,
)
REQUESTABLE = frozenset(STREAMED) | {MSG_AUTOPILOT_VERSION}


class Streams:
    """The telemetry schedule of one link."""

    def __init__(self, flavour: Flavour, params: ParamStore) -> None:
        self.f = flavour
        self.p = params
        self._overrides: dict[int, float | None] = {}
        self._next_due: dict[int, float] = {}
        self._last_wall: dict[int, float] = {}

    def interval_s(self, msg_id: int) -> float | None:
        """Simulated seconds between two sends of ``msg_id``, or None if not streamed."""
        if msg_id == MSG_HEARTBEAT:
            return 1.0
        if msg_id in self._overrides:
            return self._overrides[msg_id]
        if self.f.autopilot == "px4":
            rate = PX4_RATES_HZ.get(msg_id)
        else:
            group = AP_GROUPS.get(msg_id)
            rate = self.p.get(f"{AP_STREAM_PREFIX}{group}") if group else None
        return 1.0 / rate if rate else None

    def set_interval(self, msg_id: int, interval_us: float, t: float) -> int:
        """MAV_CMD_SET_MESSAGE_INTERVAL at simulated time ``t``: MAV_RESULT."""
        if msg_id not in STREAMED or msg_id == MSG_HEARTBEAT:
            return MAV_RESULT_UNSUPPORTED
        if interval_us == 0:
            self._overrides.pop(msg_id, None)
        elif interval_us < 0:
            self._overrides[msg_id] = None
        else:
            self._overrides[msg_id] = interval_us / 1e6
        self._next_due[msg_id] = t
        return MAV_RESULT_ACCEPTED

    def tick(self, now: float, t: float, send: Callable[[int], bool]) -> None:
        """Send (``send(msg_id)``: False if there was nothing to send) each message due at
        wall time ``now`` and simulated time ``t``."""
        for msg_id in STREAMED:
            interval = self.interval_s(msg_id)
            last_wall = self._last_wall.get(msg_id, -math.inf)
            if msg_id == MSG_HEARTBEAT and now - last_wall >= 1.0:
                due = True
            elif interval is None or now - last_wall < 1.0 / MAX_WALL_RATE_HZ:
                continue
            else:
                due = t >= self._next_due.get(msg_id, 0.0)
            if due and send(msg_id):
                self._last_wall[msg_id] = now
                self._next_due[msg_id] = t + (interval or 1.0)


def send(v: SimVehicle, mav, msg_id: int) -> bool:
    """Send message ``msg_id`` about vehicle ``v`` on ``mav`` now; False if there is nothing
    to send (no fix, no home)."""
    fc, s, f = v.fc, v.fc.s, v.flavour
    t_ms = int(fc.t * 1000) & 0xFFFFFFFF
    if msg_id == MSG_HEARTBEAT:
        base = f.base_mode_flags(fc.mode) | (128 if fc.armed else 0)
        state = 4 if fc.armed else 3  # MAV_STATE_ACTIVE / STANDBY
        if fc.t < f.init_s:
            state = MAV_STATE_BOOT
        mav.heartbeat_send(f.mav_type, f.mav_autopilot, base, f.custom_mode(fc.mode), state, 3)
    elif msg_id == MSG_SYS_STATUS:
        health = _SENSORS_BASE | (_SENSOR_GPS if v.gps_fix else 0)
        health |= _SENSOR_PREARM if fc.ready else 0
        present = _SENSORS_BASE | _SENSOR_GPS | _SENSOR_PREARM
        remaining = max(0, 100 - int(fc.t / 18.0)) if fc.armed else 100
        mv = int(14800 + 14 * remaining)
        mav.sys_status_send(
            present,
            present,
            health,
            250,
            mv,
            120 if fc.armed else 10,
            remaining,
            0,
            0,
            0,
            0,
            0,
            0,
        )
    elif msg_id == MSG_GPS_RAW_INT:
        if v.gps_fix:
            lat, lon, alt = v.geodetic()
            mav.gps_raw_int_send(
                int(fc.t * 1e6),
                3,
                round(lat * 1e7),
                round(lon * 1e7),
                round(alt * 1000),
                80,
                120,
                round(s.ground_speed * 100),
                _cdeg(s.track),
                12,
            )
        else:
            mav.gps_raw_int_send(int(fc.t * 1e6), 1, 0, 0, 0, 9999, 9999, 0, 65535, 3)
    elif msg_id == MSG_GLOBAL_POSITION_INT:
        if f.autopilot == "ardupilot" and not fc.home_set:
            mav.global_position_int_send(t_ms, 0, 0, 0, 0, 0, 0, 0, _cdeg(s.course))  # no origin
            return True
        if not fc.ready and f.autopilot == "px4":
            return False
        lat, lon, alt = v.geodetic()
        mav.global_position_int_send(
            t_ms,
            round(lat * 1e7),
            round(lon * 1e7),
            round(alt * 1000),
            round((s.z - fc.home[2]) * 1000),
            round(s.vy * 100),
            round(s.vx * 100),
            round(-s.vz * 100),
            _cdeg(s.course),
        )
    elif msg_id == MSG_LOCAL_POSITION_NED:
        if not fc.ready:
            return False
        mav.local_position_ned_send(t_ms, s.y, s.x, -s.z, s.vy, s.vx, -s.vz)
    elif msg_id == MSG_ATTITUDE:
        yaw = math.pi / 2 - s.course
        mav.attitude_send(t_ms, 0.0, 0.0, (yaw + math.pi) % (2 * math.pi) - math.pi, 0.0, 0.0, 0.0)
    elif msg_id == MSG_VFR_HUD:
        mav.vfr_hud_send(
            _hud_airspeed(fc),
            s.ground_speed,
            _cdeg(s.course) // 100,
            50 if fc.armed and not s.on_ground else 0,
            v.origin.alt_m + s.z,
            s.vz,
        )
    elif msg_id == MSG_WIND:
        if f.autopilot != "ardupilot":
            return False
        east, north = fc.wind_estimator.estimate
        # AP_AHRS's wind is the air's velocity; WIND says where it comes from (−180 for none)
        direction = math.degrees(math.atan2(-east, -north))
        mav.wind_send(direction, math.hypot(east, north), 0.0)
    elif msg_id == MSG_WIND_COV:
        estimate = fc.wind_estimator.estimate
        if f.autopilot != "px4" or estimate is None:
            return False
        east, north = estimate
        alt = v.origin.alt_m + s.z
        mav.wind_cov_send(int(fc.t * 1e6), north, east, 0.0, 0.0, 0.0, alt, 0.0, 0.0)
    elif msg_id == MSG_EXTENDED_SYS_STATE:
        mav.extended_sys_state_send(0, fc.land_detector.state)
    elif msg_id == MSG_HOME_POSITION:
        home = v.home_e7()
        if home is None:
            return False
        hx, hy, hz = fc.home
        mav.home_position_send(
            home[0],
            home[1],
            round(home[2] * 1000),
            hy,
            hx,
            -hz,
            [1.0, 0.0, 0.0, 0.0],
            0.0,
            0.0,
            0.0,
            int(fc.t * 1e6),
        )
    elif msg_id == MSG_EKF_STATUS_REPORT:
        if f.autopilot != "ardupilot":
            return False
        flags = EKF_FLAGS_POSITION if fc.ready else EKF_FLAGS_NO_POSITION
        mav.ekf_status_report_send(flags, 0.01, 0.01, 0.01, 0.01, 0.0)
    elif msg_id == MSG_MISSION_CURRENT:
        items = fc.mission.items
        mav.mission_current_send(
            f.mission_current_seq(max(fc.mission.current, 0), len(items)),
            len(items) - 1 if f.mission_home_at_seq0 and items else len(items),
            fc.mission.state,
            1 if fc.mode is Mode.MISSION else 0,
        )
    elif msg_id == MSG_AUTOPILOT_VERSION:
        major, minor, patch = f.version
        version = (
            (major << 24) | (minor << 16) | (patch << 8) | 255
        )  # FIRMWARE_VERSION_TYPE_OFFICIAL
        mav.autopilot_version_send(
            f.capabilities, version, 0, 0, 0, list(b"mavplan\0"), [0] * 8, [0] * 8, 0, 0, 0
        )
    else:
        return False
    return True


def _hud_airspeed(fc) -> float:
    """VFR_HUD.airspeed: ArduPlane's airspeed sensor; ArduCopter's velocity against its wind
    estimate, which is none, so its 3-D speed (GCS_MAVLINK_Copter::vfr_hud_airspeed; measured:
    2.5 m/s climbing straight up); PX4's calibrated airspeed from a sensor (a fixed wing) or
    NaN (VFR_HUD.hpp; real SIH quad: NaN)."""
    s = fc.s
    if fc.f.vehicle == "multirotor":
        return math.hypot(s.ground_speed, s.vz) if fc.f.autopilot == "ardupilot" else math.nan
    return fc.measured_airspeed_m_s / fc.tas_per_eas


def _cdeg(angle: float) -> int:
    """Math ``angle`` (rad from east) as a compass direction in centidegrees (0 north,
    clockwise): the heading, or (GPS) the course over the ground."""
    return round((90.0 - math.degrees(angle)) % 360.0 * 100) % 36000
