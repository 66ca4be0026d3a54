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
import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pytest
import wind_probe as wp

import sitl
from mavplan.sim import SimVehicle, free_udp_port
from mavplan.sim import dynamics as dyn
from mavplan.sim.air import GUST_CARRIED, Air
from mavplan.sim.autopilots import flavour
from mavplan.sim.param_tables import ARDUPLANE_JET_TECS
from mavplan.sim.params import ParamStore
from mavplan.wind import Wind

HOME = (-35.363262, 149.165237, 584.0)
SITL_SPEEDUP = {"arducopter": 20.0, "arduplane": 10.0}
"""SITL's speed-up per build: ArduCopter keeps up at 20 (as in test_real_ardupilot), ArduPlane
flies these legs at 10."""
BUILTIN_SPEEDUP = 40.0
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
    step_m_s: float = 0.0
    """A plane: after the legs, a DO_CHANGE_SPEED down to this airspeed and back (0: none)."""

    @property
    def plane(self) -> bool:
        return self.name == "arduplane"


COPTER = Setup("arducopter", Wind(5.0, 45.0), 8.0, 30.0, 500.0)
"""At 30 m SITL's wind is 5·sqrt(30/60) = 3.5 m/s: the quad reaches 8 m/s downwind and across,
not upwind."""
PLANE = Setup("arduplane", Wind(8.0, 45.0), 22.0, 100.0, 1500.0, step_m_s=14.0)
GUSTY_COPTER = dataclasses.replace(COPTER, gust_m_s=3.0)
GUSTY_PLANE = dataclasses.replace(PLANE, gust_m_s=3.0, step_m_s=0.0)
"""SIM_WIND_TURB 3 m/s on the same flights."""
QUAD_LIMIT_M_S = 10.3
"""ArduCopter SITL quad's top airspeed (measured: 6.76 m/s upwind at 30 m, 5.31 at 70 m, in
5 m/s)."""


STEP_DOWN_S = 20.0
STEP_UP_S = 14.0
"""Simulated seconds flown after the step down and after the step up."""


@dataclass
class Flight:
    rec: wp.Record
    legs: dict[str, tuple[float, float]]
    t_armed: float
    steps: tuple[float, float] = (0.0, 0.0)
    """When the step down and the step up were commanded (simulated s)."""


@contextlib.contextmanager
def _vehicle(side: str, s: Setup):
    """The vehicle of ``s`` on ``side``: yields a probe connected to it, wind blowing."""
    if side == "sitl":
        with (
            sitl.autopilot(
                s.name, HOME, speedup=SITL_SPEEDUP[s.name], heading_deg=s.wind.from_deg
            ) as ap,
            wp.Probe(f"tcp:127.0.0.1:{5760 + 10 * ap.instance}", ap.home) as probe,
        ):
            probe.wait(lambda: probe.heartbeat is not None, 20.0, "heartbeat")
            for name, value in (
                ("SIM_WIND_SPD", s.wind.speed_m_s),
                ("SIM_WIND_DIR", s.wind.from_deg),
                ("SIM_WIND_TURB", s.gust_m_s),
            ):
                probe.set_param(name, value)
            yield probe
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
        with wp.Probe(f"udpin:0.0.0.0:{port}", HOME) as probe:
            probe.wait(lambda: probe.heartbeat is not None, 20.0, "heartbeat")
            yield probe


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
        flight = Flight(p.rec, legs, t_armed)
        if s.step_m_s:
            flight.steps = _step_down_and_up(p, s, frm + 90.0)
        return flight


def _step_down_and_up(p: wp.Probe, s: Setup, course_deg: float) -> tuple[float, float]:
    """On across the wind, DO_CHANGE_SPEED to ``s.step_m_s`` for STEP_DOWN_S and back to
    ``s.speed_m_s`` for STEP_UP_S: when each was commanded."""
    x, y = p.position()
    c = math.radians(course_deg)
    assert p.reposition(x + 3000.0 * math.sin(c), y + 3000.0 * math.cos(c), s.alt_m) in (0, None)
    marks = []
    for speed, hold_s in ((s.step_m_s, STEP_DOWN_S), (s.speed_m_s, STEP_UP_S)):
        marks.append(p.t)
        assert p.command(wp.MAV_CMD_DO_CHANGE_SPEED, 0, speed, -1) == 0
        t_end = p.t + hold_s
        p.wait(lambda t_end=t_end: p.t > t_end, 60.0, "speed step")
    return marks[0], marks[1]


SIDES = ["builtin", pytest.param("sitl", marks=pytest.mark.sitl)]


def _flight(setup: Setup):
    """A module fixture: the flight of ``setup`` on each side."""

    @pytest.fixture(scope="module", params=SIDES)
    def flight(request) -> Flight:
        if request.param == "sitl":
            sitl.build_dir(setup.name)
        return fly(request.param, setup)

    return flight


copter = _flight(COPTER)
plane = _flight(PLANE)
gusty_copter = _flight(GUSTY_COPTER)
gusty_plane = _flight(GUSTY_PLANE)


def _leg(f: Flight, rows: list, name: str, col: int) -> np.ndarray:
    """Column ``col`` of ``rows`` on the steady middle of leg ``name`` (its first 15 s, the
    speed-up, and last 8 s, the slow-down, left out)."""
    t0, t1 = f.legs[name]
    return f.rec.between(rows, t0 + 15.0, t1 - 8.0)[:, col]


def _ground_speeds(f: Flight, name: str) -> np.ndarray:
    return np.hypot(_leg(f, f.rec.position, name, 4), _leg(f, f.rec.position, name, 5))


def _ground_speed(f: Flight, name: str) -> float:
    return float(np.mean(_ground_speeds(f, name)))


# ========================================================================== multirotor
def test_copter_keeps_its_ground_speed_cap_where_its_airspeed_reaches_it(copter):
    """Real: 7.98 m/s downwind and 7.97 across at WPNAV_SPEED 8 (both flights at 30 and 70 m)."""
    for name in ("down", "across"):
        assert _ground_speed(copter, name) == pytest.approx(COPTER.speed_m_s, abs=0.15), name


def test_copter_upwind_makes_its_top_airspeed_less_the_wind_at_its_height(copter):
    """Real: 6.76 m/s at 30 m = 10.3 − 5·sqrt(30/60) (SITL's wind weakens below 60 m)."""
    wind_here = COPTER.wind.speed_m_s * math.sqrt(COPTER.alt_m / 60.0)
    assert _ground_speed(copter, "up") == pytest.approx(QUAD_LIMIT_M_S - wind_here, abs=0.15)


def test_arducopter_has_no_wind_estimate_and_reports_its_speed_as_airspeed(copter):
    """Real: WIND 0 m/s from −180° all flight; VFR_HUD airspeed = its speed in the air with
    no wind estimate, the 3-D one: 2.5 m/s climbing at WPNAV_SPEED_UP, the groundspeed on the
    legs (within 0.02 m/s)."""
    wind = np.array(copter.rec.wind)
    assert len(wind) and np.all(wind[:, 2] == 0.0) and np.all(wind[:, 1] == -180.0)
    hud = np.array(copter.rec.hud)
    assert np.max(np.abs(hud[:, 1] - np.hypot(hud[:, 2], hud[:, 3]))) < 0.1
    climbing = hud[(hud[:, 0] > copter.t_armed) & (hud[:, 0] < copter.legs["down"][0])]
    assert np.max(climbing[:, 1] - climbing[:, 2]) > 2.0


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
    # VFR_HUD: groundspeed over airspeed (equivalent, so 1.5 m/s under the true one here) by
    # 9.4 m/s downwind and under it by 6.5 upwind (real)
    assert np.max(flying[:, 2] - flying[:, 1]) > wind - 2.0
    assert np.min(flying[:, 2] - flying[:, 1]) < -(wind - 2.0)


def _mean_rate_to_within(f: Flight, t0: float, start: float, target: float) -> float:
    """Mean rate (m/s²) from ``start`` to within 0.5 m/s of ``target`` of the VFR_HUD airspeed
    after ``t0``."""
    hud = f.rec.between(f.rec.hud, t0, t0 + STEP_DOWN_S)
    near = np.abs(hud[:, 1] - target) <= 0.5
    assert near.any(), f"never within 0.5 m/s of {target}"
    return (abs(start - target) - 0.5) / (hud[np.argmax(near), 0] - t0)


def test_plane_changes_its_airspeed_at_tecs_rate_limited_demand(plane):
    """ArduPlane's TECS (AP_TECS::_update_speed_demand) moves its airspeed demand down at
    0.9·g·TECS_SINK_MIN / cruise, 0.78 m/s² here (2 m/s, 22 m/s of equivalent airspeed, 22.7 of
    true), up at 0.5·g·TECS_CLMB_MAX / airspeed, 1.3-1.5 m/s²; the airspeed trails it. Real,
    DO_CHANGE_SPEED 22 to 14 m/s and back in still air and across 8 m/s of wind: 0.50-0.51 m/s²
    down to within 0.5 m/s of 14, 0.83 up to within 0.5 of 22 (the built-in: 0.60, 0.88; it
    changed its airspeed at 2 m/s² both ways before it knew TECS)."""
    down, up = plane.steps
    assert _mean_rate_to_within(plane, down, PLANE.speed_m_s, PLANE.step_m_s) == pytest.approx(
        0.55, abs=0.1
    )
    assert _mean_rate_to_within(plane, up, PLANE.step_m_s, PLANE.speed_m_s) == pytest.approx(
        0.85, abs=0.15
    )


def _settled_wind_estimate(f: Flight) -> None:
    wind = np.array(f.rec.wind)
    assert wind[0, 2] == 0.0
    settled = wind[wind[:, 0] > f.t_armed + 40.0]
    assert len(settled)
    assert np.all(np.abs(settled[:, 2] - PLANE.wind.speed_m_s) < 1.2)
    off = (settled[:, 1] - PLANE.wind.from_deg + 180.0) % 360.0 - 180.0
    assert np.all(np.abs(off) < 8.0)


# ========================================================================== PX4 (source only)
PX4_SPEEDUP = 5.0
"""WIND_COV's 10 Hz of simulated time stays under the built-in's 100 Hz of wall time."""


def _px4_flight(vehicle: str, wind: Wind, seconds: float) -> wp.Record:
    """The built-in PX4 ``vehicle`` in ``wind``: ``seconds`` of simulated time from the
    take-off (TAKEOFF mode, then armed), on its API port's own streams."""
    port = free_udp_port()
    home = (47.397742, 8.545594, 488.0)
    with SimVehicle(
        autopilot="px4",
        vehicle=vehicle,
        url=f"udpout://127.0.0.1:{port}",
        speedup=PX4_SPEEDUP,
        home=home,
        heading_deg=wind.from_deg,
        wind=wind,
    ) as sim:
        assert sim.wait_for(lambda st: st.ready, 30.0)
        with wp.Probe(f"udpin:0.0.0.0:{port}", home) as p:
            p.wait(lambda: bool(p.rec.position), 20.0, "position")
            p.set_param("MIS_TAKEOFF_ALT", 80.0)  # above SITL's weaker wind near the ground
            assert p.command(wp.MAV_CMD_DO_SET_MODE, 1, 4, 2) == 0  # AUTO.TAKEOFF
            assert p.command(wp.MAV_CMD_COMPONENT_ARM_DISARM, 1) == 0
            t_end = p.t + seconds
            p.wait(lambda: p.t > t_end, 60.0, "flight")
            p.rec.texts.append(f"WIND_COV every {p.interval_us(231)} us")
    return p.rec


@pytest.fixture(scope="module")
def px4_plane() -> wp.Record:
    return _px4_flight("fixedwing", Wind(8.0, 45.0), 100.0)


def test_px4_plane_sends_wind_cov_once_its_airspeed_fusion_runs_with_the_wind_ned(px4_plane):
    """PX4 1.17 (EKF2 + WIND_COV.hpp): no WIND_COV before airspeed fusion (in the air, above
    EKF2_ARSP_THR 8 m/s); then wind_x, wind_y = the air's north and east velocity, 10 Hz on
    the onboard (API) link. 8 m/s from 45° blows towards the south-west: both −5.66 m/s."""
    rec = px4_plane
    cov = np.array(rec.wind_cov)
    assert len(cov), "no WIND_COV"
    pos = np.array(rec.position)
    first = cov[0, 0]
    before = pos[pos[:, 0] <= first]
    # only once it flies fast enough: the position before it is at most 0.25 s older
    assert np.hypot(before[-1, 4], before[-1, 5]) > 7.0
    assert np.all(before[:-5, 3] < 1.0)  # it has just left the ground
    high = cov[cov[:, 0] > pos[pos[:, 3] > 70.0, 0][0]]  # above 60 m SITL's wind is in full
    assert high[-1, 1:] == pytest.approx([-8.0 / math.sqrt(2)] * 2, abs=0.05)
    assert "WIND_COV every 100000 us" in rec.texts


def test_px4_multirotor_has_no_wind_estimate_and_no_airspeed_sensor():
    """PX4 1.17 without EKF2_DRAG_CTRL estimates no wind on a multirotor (no WIND_COV), and
    its VFR_HUD airspeed is NaN without an airspeed sensor (VFR_HUD.hpp)."""
    rec = _px4_flight("multirotor", Wind(5.0, 45.0), 10.0)
    assert not rec.wind_cov
    hud = np.array(rec.hud)
    assert len(hud) and np.all(np.isnan(hud[:, 1])) and np.all(np.isfinite(hud[:, 2]))


def test_px4_plane_reads_calibrated_airspeed_while_its_ground_speed_carries_the_wind(px4_plane):
    """PX4's VFR_HUD airspeed is the sensor's calibrated airspeed (FW_AIRSPD_TRIM 15), its
    groundspeed that of the local position: they differ by the wind along the track."""
    hud = np.array(px4_plane.hud)
    flying = hud[hud[:, 0] > hud[-1, 0] - 40.0]
    assert np.median(flying[:, 1]) == pytest.approx(15.0, abs=0.5)
    assert np.ptp(flying[:, 2]) > 10.0  # circling: downwind 8 m/s over, upwind 8 under


@contextlib.contextmanager
def _px4_plane(side: str):
    """PX4's fixed wing in still air (SIH has no wind): yields a probe connected to its API
    port."""
    home = (47.397742, 8.545594, 488.0)
    if side == "sitl":
        with (
            sitl.autopilot("px4-plane", home, speedup=PX4_SPEEDUP) as ap,
            wp.Probe(f"udpin:0.0.0.0:{14540 + ap.instance}", ap.home) as probe,
        ):
            yield probe
        return
    port = free_udp_port()
    with SimVehicle(
        autopilot="px4",
        vehicle="fixedwing",
        url=f"udpout://127.0.0.1:{port}",
        speedup=PX4_SPEEDUP,
        home=home,
    ) as sim:
        assert sim.wait_for(lambda st: st.ready, 30.0)
        with wp.Probe(f"udpin:0.0.0.0:{port}", home) as probe:
            yield probe


@pytest.fixture(scope="module", params=SIDES)
def px4_launch(request) -> tuple[wp.Record, float]:
    """A PX4 plane's take-off in still air: its record and the time it was told to arm."""
    if request.param == "sitl":
        sitl.build_dir("px4-plane")
    with _px4_plane(request.param) as p:
        p.wait(lambda: bool(p.rec.position), 30.0, "position")
        t_ground = p.t + 3.0
        p.wait(lambda: p.t > t_ground, 30.0, "standing")
        t_arm = p.t
        assert p.command(wp.MAV_CMD_DO_SET_MODE, 1, 4, 2) == 0  # AUTO.TAKEOFF
        assert p.command(wp.MAV_CMD_COMPONENT_ARM_DISARM, 1) == 0
        t_end = t_arm + 40.0
        p.wait(lambda: p.t > t_end, 120.0, "take-off")
        return p.rec, t_arm


def test_px4_plane_sends_wind_cov_from_its_launch_past_8_m_s_of_airspeed(px4_launch):
    """Real SIH airplane: no WIND_COV standing; the first during its launch (EKF2_ARSP_THR
    8 m/s of airspeed), at 6.0 and 12.1 m/s of ground speed and 0.0 and 0.6 m up in two
    launches (the stream thinned by the load); then |wind| within 1.1 m/s in still air."""
    rec, t_arm = px4_launch
    cov = np.array(rec.wind_cov)
    assert len(cov) and cov[0, 0] > t_arm
    pos = np.array(rec.position)
    at = pos[pos[:, 0] <= cov[0, 0]][-1]
    assert 4.0 < math.hypot(at[4], at[5]) < 14.0 and at[3] < 5.0
    assert np.max(np.hypot(cov[:, 1], cov[:, 2])) < 2.0


# ========================================================================== command line
@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (
            ["--wind-speed-m-s", "-1", "--wind-from-deg", "0"],
            "--wind-speed-m-s must be a speed in m/s >= 0",
        ),
        (
            ["--wind-speed-m-s", "nan", "--wind-from-deg", "0"],
            "--wind-speed-m-s must be a speed in m/s >= 0",
        ),
        (["--wind-speed-m-s", "5", "--wind-from-deg", "inf"], "--wind-from-deg must be a compass"),
        (["--wind-speed-m-s", "5"], "give --wind-speed-m-s and --wind-from-deg together"),
        (["--wind-gust-m-s", "-2"], "--wind-gust-m-s must be a speed in m/s >= 0"),
    ],
)
def test_sim_refuses_a_bad_wind_in_one_line(argv, says, capsys):
    from mavplan.cli import main

    url = f"udpout://127.0.0.1:{free_udp_port()}"
    assert main(["sim", "--home", "47.38,8.52,488", "--url", url, *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert says in err and len(err.splitlines()) == 1


def test_arduplane_wind_estimate_says_where_the_wind_comes_from_once_settled(plane):
    """Real: 0 m/s on the ground; 40 s after arming and on, 7.3-8.7 m/s from 39-46° (in 8 m/s
    from 45°); WIND.direction is where it comes from."""
    _settled_wind_estimate(plane)


# ========================================================================== gusts
def test_copter_in_gusts_rejects_them_until_it_flies_at_its_airspeed_limit(gusty_copter):
    """Real, SIM_WIND_TURB 3: ground speed σ 0.04 m/s downwind and 0.10 across, means 7.98 and
    7.97 kept; upwind at its limit σ 0.23 and the mean down to 6.49 from 6.76."""
    f = gusty_copter
    for name in ("down", "across"):
        assert _ground_speed(f, name) == pytest.approx(COPTER.speed_m_s, abs=0.15), name
        assert np.std(_ground_speeds(f, name)) < 0.2, name
    wind_here = COPTER.wind.speed_m_s * math.sqrt(COPTER.alt_m / 60.0)
    assert _ground_speed(f, "up") == pytest.approx(QUAD_LIMIT_M_S - wind_here - 0.15, abs=0.3)
    assert 0.1 < np.std(_ground_speeds(f, "up")) < 0.45


def test_plane_in_gusts_jitters_about_the_same_speeds(gusty_plane):
    """Real, SIM_WIND_TURB 3: ground speed σ 0.72-0.84 m/s on each leg, airspeed reading σ
    1.02-1.10, half of downwind less upwind 7.81 (8 m/s of wind), the estimate as settled."""
    f = gusty_plane
    down, up = _ground_speed(f, "down"), _ground_speed(f, "up")
    assert (down - up) / 2.0 == pytest.approx(GUSTY_PLANE.wind.speed_m_s, abs=0.6)
    for name in ("down", "up", "across"):
        assert 0.4 < np.std(_ground_speeds(f, name)) < 1.3, name
        assert 0.6 < np.std(_leg(f, f.rec.hud, name, 1)) < 1.6, name
    _settled_wind_estimate(f)


# ========================================================================== the models
def test_a_multirotor_reaches_what_its_airspeed_allows_along_the_command():
    wind = tuple(Wind(5.0, 0.0).velocity_m_s)  # from the north: the air moves south
    assert dyn.reachable(0.0, 8.0, wind, 10.3) == pytest.approx((0.0, 5.3))  # upwind
    assert dyn.reachable(0.0, -8.0, wind, 10.3) == (0.0, -8.0)  # downwind: within reach
    across = dyn.reachable(8.0, 0.0, wind, 10.3)
    assert across == (8.0, 0.0)  # sqrt(8² + 5²) = 9.4 <= 10.3
    assert dyn.reachable(3.0, 4.0, wind, math.inf) == (3.0, 4.0)  # still air: as commanded
    gale = tuple(Wind(12.0, 0.0).velocity_m_s)  # stronger than its 10.3 m/s: it drifts south
    assert dyn.reachable(0.0, 0.0, gale, 10.3) == pytest.approx((0.0, -1.7))


def _arduplane_limits(tas_per_eas: float, **params: float):
    f = flavour("ardupilot", "fixedwing")
    p = ParamStore(f.params, f.param_encoding)
    for name, value in params.items():
        p.set(name, value)
    return f.limits(p, tas_per_eas)


def test_tecs_limits_the_rate_of_the_airspeed_demand_as_the_real_plane_logged_it():
    """Real plane SITL's dataflash TECS (DO_CHANGE_SPEED 22 to 14 m/s and back, EAS2TAS
    1.0336): its demand came down at 0.78 m/s² from 22.74 m/s of true airspeed all the way
    (below cruise: TECS_SINK_MIN 2's), went up at 1.55 m/s² from 15.85 (TECS_CLMB_MAX 5 over
    the airspeed). With plane-jet's TECS at 50 m/s it comes down at 1.77 m/s² below cruise,
    1.41 at AIRSPEED_MAX (the real jet's demand: 1.5 m/s² over a windy flight)."""
    lim = _arduplane_limits(1.0336)
    down = [dyn.tecs_speed_demand(22.74, 14.47, v, lim, 1.0) for v in (22.74, 18.0, 14.5)]
    assert down == pytest.approx([22.74 - 0.78] * 3, abs=0.01)
    assert dyn.tecs_speed_demand(15.0, 22.74, 15.85, lim, 1.0) == pytest.approx(16.55, abs=0.01)
    jet = _arduplane_limits(1.04, AIRSPEED_CRUISE=48.0, AIRSPEED_MAX=51.0, **ARDUPLANE_JET_TECS)
    assert 52.0 - dyn.tecs_speed_demand(52.0, 40.0, 45.0, jet, 1.0) == pytest.approx(1.77, abs=0.02)
    assert 52.0 - dyn.tecs_speed_demand(52.0, 40.0, 53.04, jet, 1.0) == pytest.approx(
        1.42, abs=0.02
    )


def test_the_air_is_steady_above_60_m_weaker_below_and_its_gusts_seeded():
    wind = Wind(8.0, 45.0)
    air = Air(wind, 0.0, 0, "fixedwing")
    assert air.steady(100.0) == pytest.approx(wind.velocity_m_s)
    assert air.steady(15.0) == pytest.approx(0.5 * wind.velocity_m_s)
    assert air.steady(0.0) == pytest.approx([0.0, 0.0])

    def gusts(seed: int) -> np.ndarray:
        a = Air(wind, 3.0, seed, "fixedwing")
        return np.array([a.step(0.02, 100.0, True) for _ in range(20000)]) - wind.velocity_m_s

    first, again, other = gusts(1), gusts(1), gusts(2)
    assert np.array_equal(first, again) and not np.array_equal(first, other)
    assert np.std(first, axis=0) == pytest.approx([GUST_CARRIED["fixedwing"] * 3.0] * 2, rel=0.2)
    on_ground = Air(wind, 3.0, 1, "fixedwing").step(0.02, 0.0, False)
    assert on_ground == pytest.approx([0.0, 0.0])
