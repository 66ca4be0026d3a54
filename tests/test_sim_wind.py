"""The built-in vehicle in wind against real ArduPilot SITL in the same wind (issue 18 item 5).

Each behaviour the built-in copies is checked on both sides with one flight per side: the same
pymavlink probe (wind_probe.py) flies the ArduCopter quad and the ArduPlane ``plane`` along a
downwind, an upwind and a crosswind leg, SITL blowing SIM_WIND_SPD/SIM_WIND_DIR, the built-in
given the same wind. Tolerances are the real ones' spread, measured (see each test).
PX4 SIH has no wind: the PX4 flavour's WIND_COV and airspeed follow PX4's source and are
checked on the built-in only (test_px4_*).
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass

import numpy as np
import pytest
import wind_probe as wp

import sitl
from mavplan.sim import SimVehicle, free_udp_port
from mavplan.wind import Wind

HOME = (-35.363262, 149.165237, 584.0)
SITL_SPEEDUP = 10.0
BUILTIN_SPEEDUP = 20.0
BUILTIN_BOOT_S = 5.0


@dataclass(frozen=True)
class Setup:
    """One wind test flight: airframe, wind, gusts (SIM_WIND_TURB), speed, height, leg length."""

    name: str
    wind: Wind
    speed_m_s: float
    """WPNAV_SPEED (copter, ground) or AIRSPEED_CRUISE (plane, air), m/s."""
    alt_m: float
    leg_m: float
    gust_m_s: float = 0.0

    @property
    def plane(self) -> bool:
        return self.name == "arduplane"


COPTER = Setup("arducopter", Wind(5.0, 45.0), 8.0, 30.0, 500.0)
"""At 30 m SITL's wind is 5·sqrt(30/60) = 3.5 m/s: the quad reaches 8 m/s downwind and across,
not upwind."""
PLANE = Setup("arduplane", Wind(8.0, 45.0), 22.0, 100.0, 1500.0)
GUSTY_PLANE = Setup("arduplane", Wind(8.0, 45.0), 22.0, 100.0, 1500.0, gust_m_s=3.0)
QUAD_LIMIT_M_S = 10.3
"""ArduCopter SITL quad's top airspeed (measured: 6.76 m/s upwind at 30 m, 5.31 at 70 m, in
5 m/s)."""


@dataclass
class Flight:
    rec: wp.Record
    legs: dict[str, tuple[float, float]]
    t_armed: float


@contextlib.contextmanager
def _vehicle(side: str, s: Setup):
    """The vehicle of ``s`` on ``side``: yields a probe connected to it, wind blowing."""
    if side == "sitl":
        with sitl.autopilot(s.name, HOME, speedup=SITL_SPEEDUP, heading_deg=s.wind.from_deg) as ap:
            probe = wp.Probe(f"tcp:127.0.0.1:{5760 + 10 * ap.instance}", ap.home)
            try:
                probe.wait(lambda: probe.heartbeat is not None, 20.0, "heartbeat")
                for name, value in (
                    ("SIM_WIND_SPD", s.wind.speed_m_s),
                    ("SIM_WIND_DIR", s.wind.from_deg),
                    ("SIM_WIND_TURB", s.gust_m_s),
                ):
                    probe.set_param(name, value)
                yield probe
            finally:
                probe.close()
        return
    port = free_udp_port()
    with SimVehicle(
        autopilot="ardupilot",
        vehicle="fixedwing" if s.plane else "multirotor",
        url=f"udpout://127.0.0.1:{port}",
        speedup=BUILTIN_SPEEDUP,
        home=HOME,
        heading_deg=s.wind.from_deg,
        boot_s=BUILTIN_BOOT_S,
        wind=s.wind,
        gust_m_s=s.gust_m_s,
    ) as sim:
        assert sim.wait_for(lambda st: st.ready, 30.0)
        probe = wp.Probe(f"udpin:0.0.0.0:{port}", HOME)
        try:
            probe.wait(lambda: probe.heartbeat is not None, 20.0, "heartbeat")
            yield probe
        finally:
            probe.close()


def fly(side: str, s: Setup) -> Flight:
    """Take off, then fly downwind, upwind and across the wind, ``s.leg_m`` each."""
    with _vehicle(side, s) as p:
        p.stream(4.0)
        speed = ("AIRSPEED_CRUISE", s.speed_m_s) if s.plane else ("WPNAV_SPEED", s.speed_m_s * 100)
        p.set_param(*speed)
        if s.plane:
            p.set_param("TKOFF_ALT", s.alt_m)
        mode = wp.ARDUPLANE_TAKEOFF if s.plane else wp.ARDUCOPTER_GUIDED
        p.wait(lambda: p.command(wp.MAV_CMD_DO_SET_MODE, 1, mode) == 0, 60.0, "mode")
        p.wait(lambda: p.command(wp.MAV_CMD_COMPONENT_ARM_DISARM, 1) == 0, 60.0, "arm")
        t_armed = p.t
        if not s.plane:
            assert p.command(wp.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, s.alt_m) == 0
        p.wait(lambda: p.alt > s.alt_m - 6.0, 120.0, "climb")  # the built-in levels at 95
        if s.plane:
            assert p.command(wp.MAV_CMD_DO_SET_MODE, 1, wp.ARDUPLANE_GUIDED) == 0
        frm = s.wind.from_deg
        legs = {}
        for name, course in (("down", frm + 180.0), ("up", frm), ("across", frm + 90.0)):
            arrive = 200.0 if s.plane else 30.0  # a plane circles the point
            legs[name] = wp.fly_leg(p, course % 360.0, s.leg_m, s.alt_m, 400.0, arrive)
        return Flight(p.rec, legs, t_armed)


SIDES = ["builtin", pytest.param("sitl", marks=pytest.mark.sitl)]


@pytest.fixture(scope="module", params=SIDES)
def copter(request) -> Flight:
    if request.param == "sitl":
        sitl.build_dir(COPTER.name)
    return fly(request.param, COPTER)


@pytest.fixture(scope="module", params=SIDES)
def plane(request) -> Flight:
    if request.param == "sitl":
        sitl.build_dir(PLANE.name)
    return fly(request.param, PLANE)


def _leg(f: Flight, rows: list, name: str, col: int) -> np.ndarray:
    """Column ``col`` of ``rows`` on the steady middle of leg ``name`` (its first 15 s, the
    speed-up, and last 8 s, the slow-down, left out)."""
    t0, t1 = f.legs[name]
    return f.rec.between(rows, t0 + 15.0, t1 - 8.0)[:, col]


def _ground_speed(f: Flight, name: str) -> float:
    return float(
        np.mean(np.hypot(_leg(f, f.rec.position, name, 4), _leg(f, f.rec.position, name, 5)))
    )


# ========================================================================== multirotor
def test_copter_keeps_its_ground_speed_cap_where_its_airspeed_reaches_it(copter):
    """Real: 7.98 m/s downwind and 7.97 across at WPNAV_SPEED 8 (both flights at 30 and 70 m)."""
    for name in ("down", "across"):
        assert _ground_speed(copter, name) == pytest.approx(COPTER.speed_m_s, abs=0.15), name


def test_copter_upwind_makes_its_top_airspeed_less_the_wind_at_its_height(copter):
    """Real: 6.76 m/s at 30 m = 10.3 − 5·sqrt(30/60) (SITL's wind weakens below 60 m)."""
    wind_here = COPTER.wind.speed_m_s * math.sqrt(COPTER.alt_m / 60.0)
    assert _ground_speed(copter, "up") == pytest.approx(QUAD_LIMIT_M_S - wind_here, abs=0.15)


def test_arducopter_has_no_wind_estimate_and_reports_ground_speed_as_airspeed(copter):
    """Real: WIND 0 m/s from −180° all flight; VFR_HUD airspeed = groundspeed (within 0.02)."""
    wind = np.array(copter.rec.wind)
    assert len(wind) and np.all(wind[:, 2] == 0.0) and np.all(wind[:, 1] == -180.0)
    hud = np.array(copter.rec.hud)
    assert np.max(np.abs(hud[:, 1] - hud[:, 2])) < 0.05


# ========================================================================== fixed wing
def test_plane_holds_its_airspeed_on_every_leg(plane):
    """Real: VFR_HUD airspeed 21.99-22.00 m/s mean on each leg at AIRSPEED_CRUISE 22."""
    for name in ("down", "up", "across"):
        airspeed = float(np.mean(_leg(plane, plane.rec.hud, name, 1)))
        assert airspeed == pytest.approx(PLANE.speed_m_s, abs=0.3), name


def test_plane_ground_speed_is_its_airspeed_plus_or_minus_the_wind(plane):
    """Real: 31.44 m/s downwind, 15.47 upwind (half the difference 7.99 for 8 m/s of wind),
    22.44 across (the air's 23.45 m/s crabbing against 8 m/s makes 22.04)."""
    down, up, across = (_ground_speed(plane, n) for n in ("down", "up", "across"))
    wind = PLANE.wind.speed_m_s
    assert (down - up) / 2.0 == pytest.approx(wind, abs=0.4)
    assert across == pytest.approx(math.sqrt(((down + up) / 2.0) ** 2 - wind**2), abs=0.6)
    hud = np.array(plane.rec.hud)
    flying = hud[hud[:, 0] > plane.legs["down"][0]]
    assert np.max(flying[:, 2] - flying[:, 1]) > wind - 1.0  # downwind ground speed > airspeed
    assert np.min(flying[:, 2] - flying[:, 1]) < -(wind - 1.0)


def test_arduplane_wind_estimate_says_where_the_wind_comes_from_once_settled(plane):
    """Real: 0 m/s on the ground; 40 s after arming and on, 7.3-8.7 m/s from 39-46° (in 8 m/s
    from 45°); WIND.direction is where it comes from."""
    wind = np.array(plane.rec.wind)
    assert wind[0, 2] == 0.0
    settled = wind[wind[:, 0] > plane.t_armed + 40.0]
    assert len(settled)
    assert np.all(np.abs(settled[:, 2] - PLANE.wind.speed_m_s) < 1.2)
    off = (settled[:, 1] - PLANE.wind.from_deg + 180.0) % 360.0 - 180.0
    assert np.all(np.abs(off) < 8.0)
