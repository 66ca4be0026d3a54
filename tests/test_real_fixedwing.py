"""Turn-aware plans flown by real fixed-wing autopilots (issue 12): ArduPlane's plane-jet at the
paper's 50 m/s and PX4's SIH airplane at the speed it can hold. Skipped unless MAVPLAN_SITL_DIR
names the SITL builds (tests/sitl.py).

Each airframe flies one plan once (a module-scoped session, under a minute of wall time at a
10x speed-up); the take-off phase is judged apart from the legs (tests/fw_sitl.py).
"""

from __future__ import annotations

import math

import fw_sitl
import pytest

from mavplan import mission
from mavplan.atmosphere import eas2tas, isa

pytestmark = pytest.mark.sitl

PX4_HOLD = 0.15
"""Trimmed for 13 m/s the SIH airplane flies 11.6 m/s (PX4's TECS leaves the throttle at 0.77):
a steady 11 % under-speed."""
TIME_SLACK = 1.02
"""Legs may take 2 % more than the plan's time: the jet flies its arcs 19-22 m wide."""


@pytest.fixture(scope="module")
def jet(tmp_path_factory):
    f = fw_sitl.fly(fw_sitl.PLANE_JET, fw_sitl.jet_plan(), tmp_path_factory.mktemp("plane-jet"))
    print("plane-jet", dict(zip(fw_sitl.HEADER, f.row(), strict=True)))
    return f


@pytest.fixture(scope="module")
def px4(tmp_path_factory):
    f = fw_sitl.fly(fw_sitl.PX4_PLANE, fw_sitl.px4_plan(), tmp_path_factory.mktemp("px4-plane"))
    print("px4-plane", dict(zip(fw_sitl.HEADER, f.row(), strict=True)))
    return f


def check_flown(f: fw_sitl.Flight, hold: float) -> None:
    """Every planned disk entered, the legs within the speed cap and their median within
    ``hold`` (a fraction) of V_max: the vehicle holds V_max, not just stays below it."""
    r = f.report
    assert r["k_flown"] == r["k_planned"] == f.plan.k > 0
    assert r["missed"] == []
    v = f.plan.scenario.uav.v_max_m_s
    assert f.top_legs_m_s <= fw_sitl.SPEED_CAP * v
    assert abs(f.median_legs_m_s - v) <= hold * v


# =================================================================== ArduPlane plane-jet


def test_plane_jet_enters_every_planned_disk_at_v_max(jet):
    assert jet.result.end == "loitering"
    check_flown(jet, 0.03)
    assert jet.result.notes == []


def test_plane_jet_flies_the_legs_in_the_plans_time(jet):
    assert jet.legs_s <= TIME_SLACK * jet.plan.duration_s
    assert jet.flight_s <= jet.plan.scenario.uav.flight_time_s * TIME_SLACK + jet.takeoff_s


def test_plane_jet_airspeeds_are_true_airspeed_v_max_in_whole_numbers(jet):
    speed = jet.result.upload.speed
    assert speed.tas_per_eas > eas2tas(*isa(jet.mission.home_alt_m), 100.0)  # SITL air: 25 °C
    v = float(math.ceil(fw_sitl.JET_V_MAX_M_S / speed.tas_per_eas))
    assert [(p.name, p.value) for p in speed.params] == [
        ("AIRSPEED_MAX", v),
        ("AIRSPEED_CRUISE", v),
    ]
    assert [(p.name, p.value) for p in speed.others] == [("TKOFF_OPTIONS", 1.0)]
    assert not speed.limited


# =================================================================== PX4 SIH airplane


def test_px4_plane_accepts_the_landing_and_enters_every_disk_at_the_speed_it_holds(px4):
    assert px4.result.end == "landed"
    assert px4.mission.items[-1].command == mission.MAV_CMD_NAV_LAND
    check_flown(px4, PX4_HOLD)
    # it stands north (this SIH takes no heading) and says so; then that it cannot hold its speed
    standing, held = px4.result.notes
    heading = px4.mission.start_heading_deg
    assert standing.startswith("the plane stands at heading ")
    assert f"off the mission's {heading:.1f}° (from home to its first waypoint)" in standing
    assert held.startswith("the aircraft held ") and "cannot hold V_max = 13 m/s" in held


def test_px4_plane_trim_airspeed_is_its_true_airspeed(px4):
    speed = px4.result.upload.speed
    assert [p.name for p in speed.params] == ["FW_AIRSPD_MAX", "FW_AIRSPD_TRIM"]
    assert [p.m_s for p in speed.params] == pytest.approx([fw_sitl.PX4_V_M_S, fw_sitl.PX4_V_M_S])
    assert 1.0 < speed.tas_per_eas < 1.1
    assert px4.result.upload.notes == ()  # no warning about a take-off pitch PX4 does not keep


def test_px4_plane_refuses_a_loiter_ending_or_a_steep_glide_until_the_uploader_lifts_it():
    m = fw_sitl.px4_landing_missions()["land"]
    home = (m.home_lat_deg, m.home_lon_deg, m.home_alt_m)
    # in real time: nothing is flown, and a sped-up SIH beside a busy CI worker once refused to
    # arm for 30 s before the last start
    with fw_sitl.sitl.autopilot("px4-plane", home, speedup=1.0) as ap:
        refused, notes, started = fw_sitl.landing_rules(ap.url)
    assert refused == {"loiter": False, "steep": False}
    assert notes == (fw_sitl.LIFTED_NOTE,)
    assert started
