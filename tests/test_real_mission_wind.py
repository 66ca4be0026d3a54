"""A fixed wing's mission for a wind (issue 18 item 3) on the real autopilots: ArduPlane's
``plane`` and PX4's SIH airplane take its airspeed items, hand them back as sent (converted for
the air they measure), keep the airspeed maximum it needs, and refuse through the uploader a
mission whose downwind airspeed is below their own minimum. Skipped unless MAVPLAN_SITL_DIR names
the SITL builds (tests/sitl.py); nothing is flown: each autopilot runs some 20 s."""

from __future__ import annotations

import math

import numpy as np
import pytest
from px4_facts import download

import sitl
from mavplan import mission, planning, vehicle
from mavplan.errors import UploadError
from mavplan.scenario import from_dict
from mavplan.wind import Wind

pytestmark = pytest.mark.sitl

# name: profile, V_max, the airspeed window, the wind; then a window reaching below the vehicle's
# minimum (ArduPlane plane.parm: AIRSPEED_MIN 10; PX4: FW_AIRSPD_MIN 10), with the wind it allows
CASES = {
    "arduplane": (
        mission.VehicleProfile("ardupilot", "fixedwing", "loiter"),
        20.0,
        (12.0, 25.0),
        Wind(8.0, 225.0),
        (8.0, Wind(12.0, 225.0)),
    ),
    "px4-plane": (
        mission.VehicleProfile("px4", "fixedwing", "land"),
        13.0,
        (10.5, 15.0),
        Wind(2.5, 225.0),
        (8.0, Wind(5.0, 225.0)),
    ),
}
HOMES = {"arduplane": (-35.363261, 149.165230, 584.0), "px4-plane": (47.3977, 8.5456, 488.0)}


def windy_plan(name: str, v_max: float, window: tuple[float, float], wind: Wind):
    lat, lon, alt = HOMES[name]
    rng = np.random.default_rng(7)
    xy = rng.uniform(-600.0, 600.0, (6, 2))
    return planning.plan(
        from_dict(
            {
                "name": f"{name}-wind",
                "origin": {"lat_deg": lat, "lon_deg": lon, "alt_m": alt},
                "uav": {
                    "start_m": [-700.0, -700.0],
                    "end_m": [700.0, 700.0],
                    "v_max_m_s": v_max,
                    "flight_time_s": 5000.0 / v_max,
                    "altitude_m": 60.0,
                    "min_airspeed_m_s": window[0],
                    "max_airspeed_m_s": window[1],
                },
                "defaults": {"radius_m": 60.0},
                "sensors": [{"id": f"s{i}", "x_m": x, "y_m": y} for i, (x, y) in enumerate(xy)],
                "wind": wind.to_json(),
            }
        ),
        "greedy",
    )


@pytest.mark.parametrize("name", list(CASES))
def test_a_real_fixed_wing_takes_the_airspeeds_of_a_windy_mission(name):
    profile, v_max, window, wind, (low, low_wind) = CASES[name]
    good = mission.build(windy_plan(name, v_max, window, wind), profile)
    too_slow = mission.build(windy_plan(name, v_max, (low, window[1]), low_wind), profile)
    assert len(good.airspeeds_m_s) > 2 and min(too_slow.airspeeds_m_s) < 10.0
    with sitl.autopilot(name, (good.home_lat_deg, good.home_lon_deg, good.home_alt_m)) as ap:
        with pytest.raises(UploadError, match="outside the vehicle's window at") as refused:
            vehicle.upload(too_slow, ap.url)
        up = vehicle.upload(good, ap.url)  # uploaded, downloaded and compared item for item
        back = download(ap.url)
    word = "ArduPlane would ignore" if name == "arduplane" else "PX4 would clamp"
    assert word in str(refused.value)
    ratio = up.speed.tas_per_eas
    assert 1.0 < ratio < 1.1
    top, cruise = up.speed.params
    if name == "arduplane":
        most = max(v_max, *good.airspeeds_m_s)
        assert (top.name, top.value) == ("AIRSPEED_MAX", math.ceil(most / ratio - 1e-6))
        assert (cruise.name, cruise.value) == ("AIRSPEED_CRUISE", math.ceil(v_max / ratio))
    else:
        assert top.name == "FW_AIRSPD_MAX"
        assert top.m_s == pytest.approx(max(good.airspeeds_m_s), abs=1e-4)
        assert cruise.m_s == pytest.approx(v_max, abs=1e-4)
    # the vehicle holds each airspeed item as sent: the leg's true airspeed as its own EAS
    speed = [(it.param1, it.param2) for it in back if it.command == mission.MAV_CMD_DO_CHANGE_SPEED]
    assert [p1 for p1, _ in speed] == [0.0] * len(good.airspeeds_m_s)
    assert [p2 * ratio for _, p2 in speed] == pytest.approx(good.airspeeds_m_s, rel=1e-6)
