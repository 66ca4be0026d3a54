"""The built-in MAVLink vehicle, tested from the ground side with pymavlink and with MAVSDK 4.x."""

from __future__ import annotations

import asyncio
import json
import math
import struct
import time

import numpy as np
import pytest

from mavplan import cli
from mavplan.atmosphere import eas2tas, isa
from mavplan.errors import InputError
from mavplan.mission import PX4_TKO_PITCH_DEG
from mavplan.sim import SimVehicle, free_udp_port, parse_home, parse_url
from mavplan.sim import dynamics as dyn
from mavplan.sim.autopilots import Mode, flavour
from mavplan.sim.flight import FlightController
from mavplan.sim.params import ParamStore
from mavplan.sim.tasks import NavItem

FAST = 50.0  # speedup of the flight tests
RETRY_S = 0.3  # the test ground station's mission-protocol timeout


# =================================================================== a pymavlink ground station
class Gcs:
    """A minimal ground station on pymavlink, with its own retries like QGroundControl's."""

    def __init__(self, port: int) -> None:
        from pymavlink import mavutil
        from pymavlink.dialects.v20 import ardupilotmega as mavlink2

        self.conn = mavutil.mavlink_connection(
            f"udpin:127.0.0.1:{port}", source_system=245, source_component=190
        )
        self.conn.mav = mavlink2.MAVLink(self.conn, srcSystem=245, srcComponent=190)
        self.conn.WIRE_PROTOCOL_VERSION = "2.0"
        self.conn.first_byte = False
        self.mav = self.conn.mav
        self.log: list = []

    def close(self) -> None:
        self.conn.close()

    def recv(self, types, timeout: float = 5.0, cond=None):
        """Next message of ``types`` (str or tuple) meeting ``cond``; None on timeout."""
        types = (types,) if isinstance(types, str) else types
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            msg = self.conn.recv_match(blocking=True, timeout=0.05)
            if msg is None:
                continue
            self.log.append(msg)
            if msg.get_type() in types and (cond is None or cond(msg)):
                return msg
        return None

    def pump_until(self, predicate, timeout: float) -> bool:
        """Keep reading (so nothing overflows) until ``predicate()`` holds."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            self.recv((), timeout=0.05)
        return predicate()

    def command(self, command: int, *params: float, tries: int = 5) -> int | None:
        p = [*params, *[0.0] * (7 - len(params))]
        for confirmation in range(tries):
            self.mav.command_long_send(1, 1, command, confirmation, *p)
            ack = self.recv("COMMAND_ACK", 1.0, lambda m: m.command == command)
            if ack is not None:
                return ack.result
        return None

    def upload(self, items: list[dict], mission_type: int = 0, timeout: float = 20.0) -> int:
        """Upload with retries: COUNT until asked, the last item again until the ACK."""
        self.mav.mission_count_send(1, 1, len(items), mission_type)
        asked = False
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            msg = self.recv(("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"), RETRY_S)
            if msg is None:
                if not asked:
                    self.mav.mission_count_send(1, 1, len(items), mission_type)
                else:
                    self._send_item(items[-1], mission_type)
                continue
            if msg.get_type() == "MISSION_ACK":
                return msg.type
            asked = True
            self._send_item(items[msg.seq], mission_type)
        raise AssertionError("upload did not finish")

    def _send_item(self, it: dict, mission_type: int) -> None:
        self.mav.mission_item_int_send(
            1, 1, it["seq"], it.get("frame", 3), it["command"], int(it["seq"] == 0), 1,
            it.get("p1", 0.0), it.get("p2", 0.0), it.get("p3", 0.0), it.get("p4", 0.0),
            it.get("x", 0), it.get("y", 0), it.get("z", 0.0), mission_type,
        )  # fmt: skip

    def download(self, mission_type: int = 0, timeout: float = 20.0, integer: bool = True) -> list:
        """The vehicle's items, asked for with MISSION_REQUEST_INT (or MISSION_REQUEST)."""
        deadline = time.monotonic() + timeout
        count = None
        while count is None and time.monotonic() < deadline:
            self.mav.mission_request_list_send(1, 1, mission_type)
            msg = self.recv("MISSION_COUNT", RETRY_S)
            count = None if msg is None else msg.count
        items = []
        while len(items) < (count or 0) and time.monotonic() < deadline:
            request = (
                self.mav.mission_request_int_send if integer else self.mav.mission_request_send
            )
            request(1, 1, len(items), mission_type)
            n = len(items)
            kind = "MISSION_ITEM_INT" if integer else "MISSION_ITEM"
            msg = self.recv(kind, RETRY_S, lambda m, n=n: m.seq == n)
            if msg is not None:
                items.append(msg)
        assert count is not None and len(items) == count, "download did not finish"
        self.mav.mission_ack_send(1, 1, 0, mission_type)
        return items

    def param(self, name: str, timeout: float = 2.0):
        self.mav.param_request_read_send(1, 1, name.encode(), -1)
        return self.recv("PARAM_VALUE", timeout, lambda m: m.param_id == name)

    def set_param(self, name: str, value: float, ptype: int = 9):
        self.mav.param_set_send(1, 1, name.encode(), value, ptype)
        return self.recv("PARAM_VALUE", 2.0, lambda m: m.param_id == name)


@pytest.fixture
def vehicle(request):
    """``vehicle(**kw)`` -> (SimVehicle, Gcs) linked on a free port, both closed afterwards."""
    opened = []

    def make(**kw):
        port = free_udp_port()
        gcs = Gcs(port)
        sim = SimVehicle(url=f"udpout://127.0.0.1:{port}", **kw).start()
        opened.append((sim, gcs))
        assert gcs.recv("HEARTBEAT", 5.0) is not None
        return sim, gcs

    yield make
    for sim, gcs in opened:
        sim.stop()
        gcs.close()


def e7(lat_deg: float) -> int:
    return round(lat_deg * 1e7)


def square_mission(sim: SimVehicle, side_m: float = 60.0, alt_m: float = 10.0, extra=()):
    """TAKEOFF, four corners of a square east/north of home, LAND back at home (ArduPilot: home
    first). Returns (items, corners in ENU metres)."""
    corners = [(side_m, 0.0), (side_m, side_m), (0.0, side_m), (side_m / 2, side_m / 2)]
    lat, lon = sim.frame.to_geodetic([c[0] for c in corners], [c[1] for c in corners])
    items = []
    if sim.flavour.mission_home_at_seq0:
        items.append({"command": 16, "frame": 0})
    items.append({"command": 22, "z": alt_m})
    items.extend(extra)
    for la, lo in zip(lat, lon, strict=True):
        items.append({"command": 16, "x": e7(la), "y": e7(lo), "z": alt_m})
    items.append({"command": 21, "x": e7(sim.origin.lat_deg), "y": e7(sim.origin.lon_deg)})
    for seq, it in enumerate(items):
        it["seq"] = seq
    return items, corners


# =================================================================== identity
@pytest.mark.parametrize(
    ("autopilot", "vehicle_kind", "mav_autopilot", "mav_type", "ready_mode"),
    [
        ("px4", "multirotor", 12, 2, (4 << 16) | (3 << 24)),  # AUTO.LOITER (Hold)
        ("px4", "fixedwing", 12, 1, (4 << 16) | (3 << 24)),
        ("ardupilot", "multirotor", 3, 2, 0),  # STABILIZE
        ("ardupilot", "fixedwing", 3, 1, 0),  # MANUAL
    ],
)
def test_heartbeat_identity(vehicle, autopilot, vehicle_kind, mav_autopilot, mav_type, ready_mode):
    sim, gcs = vehicle(autopilot=autopilot, vehicle=vehicle_kind, speedup=20, boot_s=1.0)
    assert sim.wait_for(lambda s: s.ready, 5.0)
    hb = gcs.recv("HEARTBEAT", 3.0, lambda m: m.custom_mode == ready_mode)
    assert hb is not None
    assert (hb.autopilot, hb.type, hb.get_srcSystem(), hb.get_srcComponent()) == (
        mav_autopilot, mav_type, 1, 1,
    )  # fmt: skip
    assert hb.base_mode & 1  # MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & 128  # disarmed
    gcs.mav.command_long_send(1, 1, 512, 0, 148, 0, 0, 0, 0, 0, 0)  # REQUEST_MESSAGE
    version = gcs.recv("AUTOPILOT_VERSION", 3.0)
    assert version.capabilities & 4  # MISSION_INT: MAVSDK refuses missions without it
    encoding = 16 if autopilot == "px4" else 131072  # PARAM_ENCODE_BYTEWISE / C_CAST
    assert version.capabilities & encoding
    assert version.flight_sw_version >> 24 == (1 if autopilot == "px4" else 4)


def test_px4_custom_mode_follows_set_mode(vehicle):
    sim, gcs = vehicle(autopilot="px4", speedup=20)
    assert sim.wait_for(lambda s: s.ready, 5.0)
    assert gcs.command(176, 1, 4, 6) == 0  # DO_SET_MODE AUTO.LAND
    assert gcs.recv("HEARTBEAT", 3.0, lambda m: m.custom_mode == (4 << 16) | (6 << 24))
    assert sim.status().mode == "AUTO.LAND"
    assert gcs.command(176, 1, 4, 99) == 2  # no such sub mode: DENIED


# =================================================================== parameters
def test_ardupilot_wpnav_speed_is_cm_s_and_sets_the_cruise(vehicle):
    sim, gcs = vehicle(autopilot="ardupilot", speedup=20, boot_s=1.0)
    pv = gcs.param("WPNAV_SPEED")
    assert (pv.param_value, pv.param_type) == (1000.0, 9)  # cm/s, REAL32
    assert sim.status().cruise_m_s == pytest.approx(10.0)
    assert gcs.set_param("WPNAV_SPEED", 1500.0).param_value == 1500.0
    assert sim.wait_for(lambda s: s.cruise_m_s == pytest.approx(15.0), 2.0)
    # 5000 cm/s is stored as sent but the copter flies no faster than the 2000 cm/s range end.
    assert gcs.set_param("WPNAV_SPEED", 5000.0).param_value == 5000.0
    assert sim.wait_for(lambda s: s.cruise_m_s == pytest.approx(20.0), 2.0)
    delay = gcs.param("DISARM_DELAY")  # an INT8, sent as a plain number (C cast)
    assert (delay.param_value, delay.param_type) == (10.0, 2)
    assert gcs.param("NO_SUCH_PARAM", timeout=0.3) is None


def test_px4_params_bytewise_ints_and_speed_limits(vehicle):
    sim, gcs = vehicle(autopilot="px4", speedup=20)
    pv = gcs.param("MAV_SYS_ID")
    assert pv.param_type == 6  # INT32, its bytes in the float field
    assert struct.unpack("<i", struct.pack("<f", pv.param_value))[0] == 1
    assert gcs.param("MPC_XY_CRUISE").param_value == 5.0
    assert gcs.param("MPC_XY_VEL_MAX").param_value == 12.0
    assert gcs.set_param("MPC_XY_CRUISE", 15.0).param_value == 15.0
    # The cruise speed never exceeds MPC_XY_VEL_MAX.
    assert sim.wait_for(lambda s: s.cruise_m_s == pytest.approx(12.0), 2.0)
    gcs.mav.param_request_list_send(1, 1)
    names = set()
    while (m := gcs.recv("PARAM_VALUE", 1.0)) is not None and len(names) < m.param_count:
        names.add(m.param_id)
    assert {"MPC_XY_CRUISE", "MPC_XY_VEL_MAX", "NAV_ACC_RAD", "MIS_TAKEOFF_ALT"} <= names


# =================================================================== mission protocol
@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_mission_round_trip(vehicle, autopilot):
    sim, gcs = vehicle(autopilot=autopilot, speedup=10, boot_s=20.0)
    items, _ = square_mission(sim)
    # ArduPilot takes a mission only once initialised (heartbeat no longer MAV_STATE_BOOT)
    assert gcs.recv("HEARTBEAT", 5.0, lambda m: m.system_status != 1)
    assert gcs.upload(items) == 0  # MAV_MISSION_ACCEPTED
    got = gcs.download()
    assert len(got) == len(items)
    first = 1 if autopilot == "ardupilot" else 0
    frame = 6 if autopilot == "px4" else 3  # PX4 answers in the _INT twin of the frame sent
    for it, m in zip(items[first:], got[first:], strict=True):
        assert (m.seq, m.command, m.frame, m.x, m.y, m.z) == (
            it["seq"], it["command"], frame, it.get("x", 0), it.get("y", 0), it.get("z", 0.0),
        )  # fmt: skip
    if autopilot == "px4":  # ... and over MISSION_ITEM in the plain frame
        assert [m.frame for m in gcs.download(integer=False)] == [3] * len(items)
    if autopilot == "ardupilot":
        # Home is seq 0: unknown yet, so 0,0 ...
        assert (got[0].x, got[0].y, got[0].frame) == (0, 0, 0)
        assert sim.wait_for(lambda s: s.home_set, 5.0)
        # ... and the vehicle's own home once it has a fix, whatever was uploaded there.
        home = gcs.download()[0]
        assert (home.x, home.y) == (e7(sim.origin.lat_deg), e7(sim.origin.lon_deg))
        assert home.z == pytest.approx(sim.origin.alt_m)
    gcs.mav.mission_clear_all_send(1, 1, 0)
    assert gcs.recv("MISSION_ACK", 2.0).type == 0
    assert len(gcs.download()) == (1 if autopilot == "ardupilot" else 0)


def test_mission_rejects_bad_items(vehicle):
    _, gcs = vehicle(autopilot="px4", speedup=10)
    bad_frame = [{"seq": 0, "command": 16, "frame": 1, "x": 1, "y": 1, "z": 5.0}]
    assert gcs.upload(bad_frame) == 2  # MAV_MISSION_UNSUPPORTED_FRAME
    bad_command = [{"seq": 0, "command": 31000, "x": 1, "y": 1}]
    assert gcs.upload(bad_command) == 3  # MAV_MISSION_UNSUPPORTED
    bad_lat = [{"seq": 0, "command": 16, "x": 910_000_000, "y": 0, "z": 5.0}]
    assert gcs.upload(bad_lat) == 10  # MAV_MISSION_INVALID_PARAM5_X
    assert len(gcs.download()) == 0  # nothing half-stored


def test_upload_with_20_percent_loss_completes(vehicle):
    sim, gcs = vehicle(autopilot="px4", speedup=10, loss=0.2, seed=3)
    center = sim.frame
    lat, lon = center.to_geodetic(np.linspace(0, 300, 15), np.linspace(0, 200, 15))
    items = [{"seq": 0, "command": 22, "z": 20.0}]
    for la, lo in zip(lat, lon, strict=True):
        items.append({"seq": len(items), "command": 16, "x": e7(la), "y": e7(lo), "z": 20.0})
    assert gcs.upload(items) == 0
    got = gcs.download()
    assert [(m.x, m.y) for m in got] == [(it.get("x", 0), it.get("y", 0)) for it in items]
    stats = sim.link_stats()
    assert stats["dropped_tx"] > 0 and stats["dropped_rx"] > 0
    assert stats["mission_requests_resent"] > 0  # the vehicle asked again for lost items


# =================================================================== flying
def _fly(sim, gcs, items, start, end_state: int = 5) -> list:
    """Upload, ``start``, and wait until disarmed with MISSION_STATE ``end_state`` (ArduCopter
    rewinds its mission on disarming, which leaves it active, 3)."""
    assert sim.wait_for(lambda s: s.ready, 10.0)
    assert gcs.upload(items) == 0
    start()

    def done() -> bool:
        status = sim.status()
        return status.mission_state == end_state and not status.armed

    assert gcs.pump_until(done, 60)
    return [m for m in gcs.log if m.get_type() in ("MISSION_ITEM_REACHED", "STATUSTEXT")]


def test_px4_mission_flies_with_speed_capped_by_mpc_xy_vel_max(vehicle):
    sim, gcs = vehicle(autopilot="px4", speedup=FAST, params={"MPC_XY_VEL_MAX": 7.0})
    items, corners = square_mission(sim, extra=[{"command": 178, "frame": 2, "p1": 1, "p2": 10}])

    def start():
        assert gcs.command(176, 1, 4, 4) == 0  # AUTO.MISSION
        assert gcs.command(400, 1) == 0  # arm: PX4 takes off into the mission

    seen = _fly(sim, gcs, items, start)
    reached = {m.seq for m in seen if m.get_type() == "MISSION_ITEM_REACHED"}
    assert reached == {it["seq"] for it in items}
    texts = [m.text for m in seen if m.get_type() == "STATUSTEXT"]
    assert "Mission finished, landed" in texts
    track = sim.track()
    speed = np.hypot(track[:, 4], track[:, 5])
    assert speed.max() <= 7.0 + 1e-9  # DO_CHANGE_SPEED 10 is capped at MPC_XY_VEL_MAX
    assert speed.max() > 6.5
    for x, y in corners:  # every pass-through waypoint is really reached (NAV_ACC_RAD 2 m)
        assert np.hypot(track[:, 1] - x, track[:, 2] - y).min() <= 2.0
    assert abs(track[-1, 1]) < 0.5 and abs(track[-1, 2]) < 0.5 and track[-1, 3] == 0.0


def test_ardupilot_mission_needs_takeoff_and_mission_start(vehicle):
    sim, gcs = vehicle(autopilot="ardupilot", speedup=FAST, params={"WPNAV_SPEED": 800.0})
    assert sim.wait_for(lambda s: s.ready, 10.0)
    no_takeoff = [{"seq": 0, "command": 16, "frame": 0}, {"seq": 1, "command": 21}]
    assert gcs.upload(no_takeoff) == 0
    assert gcs.command(400, 1) == 0  # arm in STABILIZE
    assert gcs.command(176, 1, 3) == 4  # AUTO refused on the ground: MAV_RESULT_FAILED
    assert gcs.recv("STATUSTEXT", 2.0, lambda m: m.text == "Auto: Missing Takeoff Cmd")
    assert gcs.command(400, 0) == 0
    items, corners = square_mission(sim)

    def start():
        assert gcs.command(400, 1) == 0
        assert gcs.command(176, 1, 3) == 0  # AUTO: accepted, but the copter stays down ...
        time.sleep(0.05)  # 2.5 simulated s: ArduCopter disarms by itself after DISARM_DELAY 10 s
        assert sim.status().landed_state == 1 and sim.status().armed
        assert gcs.command(300) == 0  # ... until MISSION_START

    seen = _fly(sim, gcs, items, start, end_state=3)
    assert sim.status().mission_current == 1  # rewound to the first item after home
    texts = [m.text for m in seen if m.get_type() == "STATUSTEXT"]
    assert "Mission: 1 Takeoff" in texts and "Reached command #5" in texts
    assert {m.seq for m in seen if m.get_type() == "MISSION_ITEM_REACHED"} == set(range(1, 7))
    track = sim.track()
    assert np.hypot(track[:, 4], track[:, 5]).max() <= 8.0 + 1e-9  # WPNAV_SPEED 800 cm/s
    for x, y in corners:
        assert np.hypot(track[:, 1] - x, track[:, 2] - y).min() <= 2.0  # WPNAV_RADIUS 200 cm


def test_ardupilot_arming_waits_for_position(vehicle):
    _, gcs = vehicle(autopilot="ardupilot", speedup=1, boot_s=60.0)
    assert gcs.command(400, 1) == 4  # MAV_RESULT_FAILED
    assert gcs.recv("STATUSTEXT", 2.0, lambda m: m.text.startswith("PreArm"))
    gps = gcs.recv("GPS_RAW_INT", 0.5)
    assert gps is None  # ArduPilot streams nothing unasked on a link MAVProxy does not manage
    assert gcs.command(511, 24, 100_000) == 0  # SET_MESSAGE_INTERVAL GPS_RAW_INT 10 Hz
    gps = gcs.recv("GPS_RAW_INT", 2.0)
    assert gps is not None and gps.fix_type < 3


def test_udpin_url_answers_the_first_sender():
    from pymavlink import mavutil

    port = free_udp_port()
    with SimVehicle(autopilot="px4", url=f"udpin://127.0.0.1:{port}", speedup=10):
        gcs = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=245)
        try:
            deadline = time.monotonic() + 5
            hb = None
            while hb is None and time.monotonic() < deadline:
                gcs.mav.heartbeat_send(6, 8, 0, 0, 4)
                hb = gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=0.3)
            assert hb is not None and hb.autopilot == 12
        finally:
            gcs.close()


# =================================================================== the flight model alone
def _controller(autopilot: str, kind: str = "multirotor"):
    f = flavour(autopilot, kind)
    fc = FlightController(f, ParamStore(f.params, f.param_encoding))
    fc.set_ready()
    return fc


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_a_fixed_wings_airspeeds_are_equivalent_and_it_flies_true_airspeed(autopilot):
    """The real plane-jet at AIRSPEED_CRUISE 50 flew 52.8 m/s over the ground at 588 m: the
    built-in plane turns its EAS parameters into TAS by the standard atmosphere where it is."""
    f = flavour(autopilot, "fixedwing")
    fc = FlightController(f, ParamStore(f.params, f.param_encoding), home_alt_m=588.0)
    fc.s.z = 100.0
    eas = f.limits(fc.p)
    k = eas2tas(*isa(688.0))
    assert k == pytest.approx(1.035, abs=0.005)
    tas = fc.limits
    assert (tas.cruise_m_s, tas.max_m_s, tas.min_m_s) == pytest.approx(
        (k * eas.cruise_m_s, k * eas.max_m_s, k * eas.min_m_s)
    )
    assert tas.turn_radius_m == pytest.approx(k**2 * eas.turn_radius_m)
    assert fc.change_speed(1.0, 1000.0) == 0 and fc.cruise_m_s == pytest.approx(tas.max_m_s)
    copter = _controller(autopilot)
    assert copter.limits == copter.f.limits(copter.p)  # a multirotor's speeds are ground speeds


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_a_ground_speed_change_is_arduplanes_floor_under_its_cruise(autopilot):
    """ArduPlane sets MIN_GROUNDSPEED from a ground-speed DO_CHANGE_SPEED: the real plane-jet,
    cruising at 50.8 m/s true airspeed, flew 50.7 m/s with a 50 m/s floor, not 50. PX4 flies
    the speed asked for; an airspeed asked of ArduPlane is an equivalent airspeed."""
    f = flavour(autopilot, "fixedwing")
    fc = FlightController(f, ParamStore(f.params, f.param_encoding), home_alt_m=1500.0)
    assert fc.tas_per_eas > 1.07
    cruise, top = fc.limits.cruise_m_s, fc.limits.max_m_s
    assert fc.change_speed(1.0, cruise - 3.0) == 0
    assert fc.cruise_m_s == pytest.approx(cruise if autopilot == "ardupilot" else cruise - 3.0)
    assert fc.change_speed(1.0, top + 5.0) == 0 and fc.cruise_m_s == pytest.approx(top)
    assert fc.change_speed(0.0, cruise - 3.0) == 0
    assert fc.cruise_m_s == pytest.approx(
        (cruise - 3.0) * fc.tas_per_eas ** (autopilot == "ardupilot")
    )


def _run(fc, until, limit_s: float = 2000.0) -> None:
    while fc.t < limit_s and not until(fc):
        fc.step(0.02)


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_fixedwing_flies_the_mission_and_lands(autopilot):
    fc = _controller(autopilot, "fixedwing")
    home = [NavItem(0, 16)] if autopilot == "ardupilot" else []
    n = len(home)
    pts = [(800.0, 0.0), (800.0, 800.0), (0.0, 800.0)]
    items = [*home, NavItem(n, 22, z=40.0)]
    items += [NavItem(n + 1 + k, 16, x=x, y=y, z=60.0) for k, (x, y) in enumerate(pts)]
    items.append(NavItem(len(items), 21, x=-400.0, y=0.0))
    fc.mission.load(items)
    assert fc.arm()[0] == 0 and fc.set_mode(Mode.MISSION)[0] == 0
    _run(fc, lambda c: c.mission.state == 5 and not c.armed)
    assert fc.mission.state == 5 and not fc.armed
    track = np.array(fc.track)
    speed = np.hypot(track[:, 4], track[:, 5])
    assert speed.max() <= fc.limits.max_m_s + 1e-9
    # where each corner's 90° turn starts: PX4 NPFG's switch distance; ArduPlane WP_RADIUS
    accept = fc.f.fixedwing_switch_m(fc.p, 0.0, math.pi / 2, fc.limits.cruise_m_s)
    for x, y in pts:
        assert np.hypot(track[:, 1] - x, track[:, 2] - y).min() <= accept + 1.0
    assert math.hypot(fc.s.x + 400.0, fc.s.y) < 60.0  # touched down at the point, rolled out


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_fixedwing_converges_onto_its_leg_within_the_bank_limit(autopilot):
    """L1 guidance (AP_L1_Control's law, each firmware's period): 300 m off a leg and headed
    across it, the plane turns onto it at no more than its roll limit and settles without
    crossing it by more than a few metres."""
    f = flavour(autopilot, "fixedwing")
    p = ParamStore(f.params, f.param_encoding)
    s = dyn.State(x=0.0, y=300.0, vx=40.0, course=0.0, on_ground=False, z=100.0)
    bank = math.radians(p.get("FW_R_LIM" if autopilot == "px4" else "ROLL_LIMIT_DEG"))
    dt, ys, courses = 0.02, [], []
    for _ in range(int(120 / dt)):
        accel = dyn.l1_lateral_accel(s, (0.0, 0.0), (10_000.0, 0.0), *f.guidance(p))
        dyn.step_fixedwing_lateral(s, accel, 40.0, 0.0, 2.0, bank, dt)
        ys.append(s.y)
        courses.append(s.course)
    rate = np.abs(np.diff(courses)) / dt
    assert rate.max() <= 9.80665 * math.tan(bank) / 40.0 + 1e-9
    assert abs(ys[-1]) < 1.0 and min(ys) > -0.05 * 300.0
    assert abs(math.remainder(courses[-1], 2 * math.pi)) < 0.01


def test_fixedwing_switches_legs_where_each_firmware_does():
    """ArduPlane: the item's acceptance radius when set, else WP_RADIUS (at most L1) scaled by
    the turn over 90°; PX4: the item's radius, at least NPFG's switch distance."""
    ap, px4 = flavour("ardupilot", "fixedwing"), flavour("px4", "fixedwing")
    pa, pp = (ParamStore(f.params, f.param_encoding) for f in (ap, px4))
    assert ap.fixedwing_switch_m(pa, 120.0, 0.1, 50.0) == 120.0
    assert ap.fixedwing_switch_m(pa, 0.0, math.pi / 2, 50.0) == pa.get("WP_RADIUS")
    assert ap.fixedwing_switch_m(pa, 0.0, math.pi / 4, 50.0) == pa.get("WP_RADIUS") / 2
    assert ap.fixedwing_switch_m(pa, 0.0, math.pi, 5.0) == pytest.approx(17 * 0.75 * 5 / math.pi)
    assert px4.fixedwing_switch_m(pp, 0.0, 0.1, 50.0) == pytest.approx(0.32 * 50 * 10 * 0.7)
    assert px4.fixedwing_switch_m(pp, 300.0, 0.1, 50.0) == 300.0


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
@pytest.mark.parametrize(("heading_deg", "pitch_deg"), [(0.0, 15.0), (135.0, 10.0), (270.0, 0.0)])
def test_fixedwing_takes_off_along_its_heading_at_the_takeoff_pitch(
    autopilot, heading_deg, pitch_deg
):
    """It climbs out in the heading it stands in, at NAV_TAKEOFF's pitch (10° without one): H
    is reached about H / tan(pitch) from where it left the ground."""
    fc = _controller(autopilot, "fixedwing")
    fc.s.course = math.radians(90.0 - heading_deg)
    if autopilot == "px4":  # a mission without a landing, as the uploader lets PX4 take it
        fc.p.set("MIS_TKO_LAND_REQ", 0)
    home = [NavItem(0, 16)] if autopilot == "ardupilot" else []
    fc.mission.load([*home, NavItem(len(home), 22, param1=pitch_deg, z=80.0)])
    assert fc.arm()[0] == 0 and fc.set_mode(Mode.MISSION)[0] == 0
    _run(fc, lambda c: ("reached", len(home)) in c.events, limit_s=200.0)
    track = np.array(fc.track)
    lifted = track[np.flatnonzero(track[:, 3] > 0)[0], 1:3]
    along = math.radians(90.0 - heading_deg)
    dx, dy = fc.s.x - lifted[0], fc.s.y - lifted[1]
    assert abs(math.remainder(math.atan2(dy, dx) - along, 2 * math.pi)) < 1e-6
    pitch = math.radians(pitch_deg or PX4_TKO_PITCH_DEG)
    assert math.hypot(dx, dy) == pytest.approx(fc.s.z / math.tan(pitch), rel=0.1)


def test_end_actions_loiter_and_rtl():
    fc = _controller("px4")
    fc.mission.load(
        [NavItem(0, 22, z=10.0), NavItem(1, 16, x=50.0, y=0.0, z=10.0), NavItem(2, 17, x=50.0,
         y=50.0, z=10.0)]
    )  # fmt: skip
    fc.arm()
    fc.set_mode(Mode.MISSION)
    _run(fc, lambda c: c.mission.current == 2 and c.task is not None and c.task.kind == "hold")
    _run(fc, lambda c: False, limit_s=fc.t + 30.0)
    assert fc.armed and fc.land_detector.state == 2
    assert math.hypot(fc.s.x - 50.0, fc.s.y - 50.0) < 0.5  # loitering at the last point
    assert fc.set_mode(Mode.RTL)[0] == 0
    _run(fc, lambda c: not c.armed)
    assert math.hypot(fc.s.x, fc.s.y) < 0.5 and fc.s.z == 0.0
    assert max(row[3] for row in fc.track) >= 60.0 - 0.8  # climbed to RTL_RETURN_ALT first


def test_px4_mission_without_landing_ends_loitering():
    fc = _controller("px4")
    fc.mission.load([NavItem(0, 22, z=5.0), NavItem(1, 16, x=30.0, y=0.0, z=5.0)])
    fc.arm()
    fc.set_mode(Mode.MISSION)
    _run(fc, lambda c: c.mission.state == 5)
    assert ("text", 6, "Mission finished, loitering") in fc.events
    assert fc.armed and not fc.s.on_ground


def test_px4_disarms_itself_when_armed_and_left_on_the_ground():
    fc = _controller("px4")
    fc.arm()
    _run(fc, lambda c: not c.armed, limit_s=30.0)
    assert not fc.armed and 10.0 <= fc.t <= 10.5  # COM_DISARM_PRFLT


# =================================================================== inputs
@pytest.mark.parametrize(
    ("url", "message"),
    [
        ("udp://:14540", "scheme"),
        ("udpout://127.0.0.1", "HOST:PORT"),
        ("udpout://127.0.0.1:x", "port must be a number"),
        ("udpout://127.0.0.1:70000", "1..65535"),
    ],
)
def test_bad_urls_are_input_errors(url, message):
    with pytest.raises(InputError, match=message):
        parse_url(url)


def test_bad_options_are_input_errors(capsys):
    with pytest.raises(InputError, match="speedup"):
        SimVehicle(speedup=0)
    with pytest.raises(InputError, match="loss"):
        SimVehicle(loss=1.0)
    with pytest.raises(InputError, match="parameter 'WPNAV_SPEED'"):
        SimVehicle(autopilot="px4", params={"WPNAV_SPEED": 1.0})
    with pytest.raises(InputError, match="--home"):
        parse_home("47.3,8.5")
    with pytest.raises(InputError, match=r"HEADING\] .*0\.\.360"):
        parse_home("47.3,8.5,400,361")
    origin, heading = parse_home("47.3,8.5,400,135")
    assert (origin.lat_deg, origin.lon_deg, origin.alt_m, heading) == (47.3, 8.5, 400.0, 135.0)
    assert parse_home("47.3,8.5,400")[1] == 0.0
    stands = SimVehicle(vehicle="fixedwing", heading_deg=135.0).fc.s.course
    assert math.degrees(stands) == pytest.approx(90.0 - 135.0)
    assert cli.main(["sim", "--url", "tcp://x:1"]) == 2
    assert "scheme" in capsys.readouterr().err
    assert cli.main(["sim", "--gcs-url", "udpout://x"]) == 2
    assert "--gcs-url needs HOST:PORT" in capsys.readouterr().err
    assert cli.main(["sim", "--home", "1,2,3", "--mission", "m.plan"]) == 2
    assert "--mission or --home, not both" in capsys.readouterr().err
    assert parse_url("udpout://127.0.0.1:14540") == ("udpout", "127.0.0.1", 14540)


# =================================================================== MAVSDK 4.x as the ground
async def _mavsdk_flight(sim: SimVehicle, port: int) -> dict:
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync, MavlinkMessage
    from mavsdk.asyncio.plugins.mission_raw import MissionItem, MissionRawAsync
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    out: dict = {}
    ardupilot = sim.flavour.autopilot == "ardupilot"
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(f"udpin://127.0.0.1:{port}")
        system = await mavsdk.first_autopilot(timeout_s=10.0)
        assert system is not None
        out["autopilot"] = int(await system.autopilot_type())
        telemetry, action = TelemetryAsync(system), ActionAsync(system)
        mission, param = MissionRawAsync(system), ParamAsync(system)
        await telemetry.set_rate_position(10.0)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:
            health = await telemetry.health()
            if health.is_home_position_ok and (health.is_armable or ardupilot):
                break
            await asyncio.sleep(0.05)
        out["health"] = health
        name, value = ("WPNAV_SPEED", 600.0) if ardupilot else ("MPC_XY_CRUISE", 6.0)
        await param.set_param_float(name, value)
        out["param"] = await param.get_param_float(name)
        items, _ = square_mission(sim, side_m=40.0)
        raw = [
            MissionItem(it["seq"], it.get("frame", 3), it["command"], int(it["seq"] == 0), 1,
                        it.get("p1", 0.0), it.get("p2", 0.0), 0.0, 0.0, it.get("x", 0),
                        it.get("y", 0), it.get("z", 0.0), 0)
            for it in items
        ]  # fmt: skip
        await mission.upload_mission(raw)
        out["uploaded"] = items
        out["downloaded"] = [
            (i.seq, i.command, i.frame, i.x, i.y, i.z) for i in await mission.download_mission()
        ]
        # ArduCopter arms on its EKF origin but flies AUTO only with an absolute position
        assert sim.wait_for(lambda s: s.ready, 10.0)
        for _ in range(50):  # ArduPilot: no SYS_STATUS unasked, so retry arming (as in SITL)
            try:
                await action.arm()
                break
            except Exception:
                await asyncio.sleep(0.1)
        await mission.start_mission()
        if ardupilot:
            fields = {"target_system": 1, "target_component": 1, "command": 300,
                      "confirmation": 0, **{f"param{k}": 0 for k in range(1, 8)}}  # fmt: skip
            ack = await MavlinkDirectAsync(system).send_command(
                MavlinkMessage("COMMAND_LONG", 245, 190, 1, 1, json.dumps(fields))
            )
            out["mission_start"] = json.loads(ack.fields_json)["result"]
        progress = []
        async for p in mission.subscribe_mission_progress():
            progress.append((p.current, p.total))
            if p.total > 0 and p.current == p.total:
                break
        out["progress"] = progress
        out["position"] = await telemetry.position()
        async for armed in telemetry.subscribe_armed():
            if not armed:
                break
        out["landed_state"] = int(await telemetry.landed_state())
        out["in_air"] = await telemetry.in_air()
    return out


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_mavsdk_flies_a_mission(autopilot):
    port = free_udp_port()
    with SimVehicle(
        autopilot=autopilot, url=f"udpout://127.0.0.1:{port}", speedup=30, boot_s=10.0
    ) as sim:
        out = asyncio.run(asyncio.wait_for(_mavsdk_flight(sim, port), 60.0))
        status = sim.status()
    assert out["autopilot"] == (1 if autopilot == "px4" else 2)  # mavsdk.Autopilot
    health = out["health"]
    assert health.is_home_position_ok
    if autopilot == "px4":
        assert health.is_armable and health.is_global_position_ok and health.is_local_position_ok
    else:  # as in ArduPilot SITL without MAVProxy: no SYS_STATUS unasked
        assert not health.is_global_position_ok
        assert out["mission_start"] == 0
    assert out["param"] == pytest.approx(600.0 if autopilot == "ardupilot" else 6.0)
    up = out["uploaded"]
    first = 1 if autopilot == "ardupilot" else 0
    int_frame = {3: 6, 0: 5} if autopilot == "px4" else {}  # PX4 answers in the _INT frames
    assert out["downloaded"][first:] == [
        (it["seq"], it["command"], int_frame.get(it.get("frame", 3), it.get("frame", 3)),
         it.get("x", 0), it.get("y", 0), it.get("z", 0.0)) for it in up[first:]
    ]  # fmt: skip
    assert out["progress"][-1] == (len(up), len(up))
    assert out["landed_state"] == 1 and not out["in_air"]
    # ArduCopter rewinds its mission to item 1 on disarming, which leaves it active
    end = (3, 1) if autopilot == "ardupilot" else (5, len(up) - 1)
    assert (status.mission_state, status.mission_current) == end and not status.armed
    assert out["position"].latitude_deg == pytest.approx(sim.origin.lat_deg, abs=1e-3)
