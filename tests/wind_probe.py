"""Fly a vehicle along straight legs in wind over raw MAVLink (pymavlink) and record what it
says: the same probe flies the built-in vehicle and a real SITL, so a test compares like with
like (test_sim_wind.py).

Every sample is stamped with the autopilot's own clock (time_boot_ms of the latest
GLOBAL_POSITION_INT), in simulated seconds.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from pymavlink import mavutil

from mavplan.geodesy import LocalFrame, Origin

ARDUCOPTER_GUIDED = 4
ARDUPLANE_TAKEOFF = 13
ARDUPLANE_GUIDED = 15
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_CMD_DO_REPOSITION = 192
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_COMPONENT_ARM_DISARM = 400
MAV_CMD_DO_SET_MODE = 176
MAV_CMD_GET_MESSAGE_INTERVAL = 510
MAV_CMD_SET_MESSAGE_INTERVAL = 511


@dataclass
class Record:
    """What the vehicle said, each row stamped with its clock (s)."""

    position: list[tuple[float, ...]] = field(default_factory=list)
    """t, x east m, y north m, rel alt m, vx east, vy north (m/s)."""
    hud: list[tuple[float, float, float, float]] = field(default_factory=list)
    """t, airspeed, groundspeed, climb (m/s)."""
    wind: list[tuple[float, float, float]] = field(default_factory=list)
    """t, WIND.direction (deg), WIND.speed (m/s) — ArduPilot."""
    wind_cov: list[tuple[float, float, float]] = field(default_factory=list)
    """t, WIND_COV.wind_x (north), wind_y (east) (m/s) — PX4."""
    texts: list[str] = field(default_factory=list)

    def between(self, rows: list, t0: float, t1: float) -> np.ndarray:
        a = np.array(rows, float).reshape(len(rows), -1) if rows else np.zeros((0, 3))
        return a[(a[:, 0] >= t0) & (a[:, 0] <= t1)] if len(a) else a


class Probe:
    """One pymavlink connection to the vehicle at ``address`` with home ``home``."""

    def __init__(self, address: str, home: tuple[float, float, float]) -> None:
        self.conn = mavutil.mavlink_connection(address, source_system=250, retries=30)
        self.frame = LocalFrame(Origin(*home))
        self.home = home
        self.t = 0.0
        self.rec = Record()
        self.alt = 0.0
        self.heartbeat = None
        self._acks: dict[int, int] = {}
        self.intervals: dict[int, int] = {}
        """MESSAGE_INTERVAL answers: message id -> interval (µs)."""

    def close(self) -> None:
        self.conn.close()

    def __enter__(self) -> Probe:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ receiving
    def pump(self, wall_s: float = 0.05) -> None:
        """Read what arrives for ``wall_s`` wall seconds."""
        end = time.monotonic() + wall_s
        while True:
            msg = self.conn.recv_match(blocking=True, timeout=max(0.0, end - time.monotonic()))
            if msg is None:
                if time.monotonic() >= end:
                    return
                continue
            self._take(msg)

    def _take(self, msg) -> None:
        kind = msg.get_type()
        if kind == "GLOBAL_POSITION_INT":
            self.t = msg.time_boot_ms / 1000.0
            if msg.lat != 0 or msg.lon != 0:
                x, y = self.frame.to_enu(msg.lat * 1e-7, msg.lon * 1e-7)
                self.alt = msg.relative_alt / 1000.0
                self.rec.position.append(
                    (self.t, float(x), float(y), self.alt, msg.vy / 100.0, msg.vx / 100.0)
                )
        elif kind == "VFR_HUD":
            self.rec.hud.append((self.t, msg.airspeed, msg.groundspeed, msg.climb))
        elif kind == "WIND":
            self.rec.wind.append((self.t, msg.direction, msg.speed))
        elif kind == "WIND_COV":
            self.rec.wind_cov.append((self.t, msg.wind_x, msg.wind_y))
        elif kind == "STATUSTEXT":
            self.rec.texts.append(msg.text)
        elif kind == "HEARTBEAT" and msg.autopilot != 8:
            self.heartbeat = msg
        elif kind == "MESSAGE_INTERVAL":
            self.intervals[msg.message_id] = msg.interval_us
        elif kind == "COMMAND_ACK":
            self._acks[msg.command] = msg.result

    def wait(self, predicate, wall_timeout_s: float, what: str) -> None:
        deadline = time.monotonic() + wall_timeout_s
        while not predicate():
            if time.monotonic() > deadline:
                raise TimeoutError(
                    f"{what}: not within {wall_timeout_s:g} wall s; {self.rec.texts[-5:]}"
                )
            self.pump()

    # ------------------------------------------------------------------ sending
    def command(self, command: int, *params: float, wall_timeout_s: float = 30.0) -> int:
        """COMMAND_LONG, resent each wall second until acknowledged: its MAV_RESULT (a real
        PX4 SIH on two loaded cores once left an arm unanswered for 10 s)."""
        p = [*params, *([0.0] * (7 - len(params)))]
        self._acks.pop(command, None)
        deadline = time.monotonic() + wall_timeout_s
        while command not in self._acks:
            if time.monotonic() > deadline:
                raise TimeoutError(f"no COMMAND_ACK for {command}")
            self.conn.mav.command_long_send(self.conn.target_system, 1, command, 0, *p)
            sent = time.monotonic()
            while command not in self._acks and time.monotonic() - sent < 1.0:
                self.pump()
        return self._acks[command]

    def set_param(self, name: str, value: float, wall_timeout_s: float = 10.0) -> None:
        """PARAM_SET until PARAM_VALUE says so."""
        deadline = time.monotonic() + wall_timeout_s
        while time.monotonic() < deadline:
            self.conn.mav.param_set_send(
                self.conn.target_system,
                1,
                name.encode(),
                value,
                mavutil.mavlink.MAV_PARAM_TYPE_REAL32,
            )
            msg = self.conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=1.0)
            if msg is not None and msg.param_id == name and abs(msg.param_value - value) < 1e-3:
                return
        raise TimeoutError(f"{name} not set to {value}")

    def stream(self, rate_hz: float = 4.0) -> None:
        """Every ArduPilot stream group at ``rate_hz`` (as MAVProxy asks)."""
        self.conn.mav.request_data_stream_send(self.conn.target_system, 1, 0, int(rate_hz), 1)

    def interval_us(self, msg_id: int) -> int:
        """The interval the vehicle streams ``msg_id`` at (GET_MESSAGE_INTERVAL), µs."""
        assert self.command(MAV_CMD_GET_MESSAGE_INTERVAL, msg_id) == 0
        self.wait(lambda: msg_id in self.intervals, 5.0, "MESSAGE_INTERVAL")
        return self.intervals[msg_id]

    def reposition(self, x: float, y: float, alt_rel: float) -> int | None:
        """DO_REPOSITION (COMMAND_INT, relative altitude) to local (x, y): its MAV_RESULT, or
        None when no answer came within a wall second."""
        lat, lon = self.frame.to_geodetic(x, y)
        self._acks.pop(MAV_CMD_DO_REPOSITION, None)
        self.conn.mav.command_int_send(
            self.conn.target_system,
            1,
            6,
            MAV_CMD_DO_REPOSITION,
            0,
            0,
            -1,
            1,
            0,
            math.nan,
            round(float(lat) * 1e7),
            round(float(lon) * 1e7),
            alt_rel,
        )
        sent = time.monotonic()
        while MAV_CMD_DO_REPOSITION not in self._acks and time.monotonic() - sent < 1.0:
            self.pump()
        return self._acks.get(MAV_CMD_DO_REPOSITION)

    def position(self) -> tuple[float, float]:
        row = self.rec.position[-1]
        return row[1], row[2]


def fly_leg(
    probe: Probe,
    course_deg: float,
    length_m: float,
    alt_m: float,
    timeout_s: float,
    arrive_m: float = 30.0,
) -> tuple[float, float]:
    """Reposition ``length_m`` along compass ``course_deg`` from here; wait until within
    ``arrive_m`` of it (a plane circles it at its loiter radius). (t_start, t_end) of the leg,
    simulated seconds."""
    x0, y0 = probe.position()
    c = math.radians(course_deg)
    tx, ty = x0 + length_m * math.sin(c), y0 + length_m * math.cos(c)
    t0 = probe.t
    result = probe.reposition(tx, ty, alt_m)
    if result not in (None, 0):
        raise RuntimeError(f"DO_REPOSITION refused ({result}): {probe.rec.texts[-5:]}")

    def near() -> bool:
        x, y = probe.position()
        return math.hypot(tx - x, ty - y) < arrive_m

    last = time.monotonic()
    while not near():
        if time.monotonic() - last > 2.0:  # a reposition lost on the way is sent again
            probe.reposition(tx, ty, alt_m)
            last = time.monotonic()
        probe.pump(0.2)
        if probe.t - t0 > timeout_s:
            raise TimeoutError(f"leg {course_deg}° not flown in {timeout_s} s")
    return t0, probe.t
