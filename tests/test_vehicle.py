"""The MAVSDK side: links, speed parameters, and mission upload with download-compare.

Everything that needs a vehicle talks to the built-in one (mavplan.sim), started here on a free
local port in each autopilot flavour; the pure parts (URL checks, comparison, parameter plans)
are tested directly.
"""

from __future__ import annotations

import asyncio
import socket
import time
from dataclasses import replace

import fw_sitl
import px4_facts
import pytest

from mavplan import cli
from mavplan import mission as mv
from mavplan.atmosphere import eas2tas, isa
from mavplan.errors import InputError, LinkError
from mavplan.sim import SimVehicle
from mavplan.vehicle import flight, upload
from mavplan.vehicle.link import Link, check_url
from mavplan.vehicle.speed import (
    PX4_PARAM_SAVE_S,
    SpeedParam,
    SpeedSetting,
    set_param,
    speed_params,
)
from mavplan.vehicle.upload import RawItem, compare, expected_back


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def free_tcp_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# --------------------------------------------------------------------------- no vehicle needed


@pytest.mark.parametrize(
    "url",
    ["udp://:14540", "udpin://0.0.0.0", "tcpout://localhost:notaport", "14540", "http://x:1"],
)
def test_bad_urls_are_input_errors_naming_the_url(url):
    with pytest.raises(InputError, match="--connect"):
        check_url(url)


@pytest.mark.parametrize(
    "url",
    [
        "udpin://0.0.0.0:14540",
        "udpout://127.0.0.1:14550",
        "tcpout://127.0.0.1:5760",
        "serial:///dev/ttyUSB0:57600",
    ],
)
def test_good_urls_pass(url):
    assert check_url(url) == url


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["missing.plan"], "missing.plan"),
        (["missing.waypoints"], "missing.waypoints' does not exist"),
        (["mission.txt"], "unknown mission file extension"),
        (["missing.plan", "--v-max", "nan"], "missing.plan"),
    ],
)
def test_cli_upload_refuses_bad_input_before_connecting(args, message, tmp_path, capsys):
    # nothing listens on the port: had it connected first, it would end in 'no heartbeat', exit 1
    url = f"udpin://127.0.0.1:{free_udp_port()}"
    code = cli.main(
        ["upload", *(str(tmp_path / a) if "." in a else a for a in args), "--connect", url]
    )
    assert code == 2
    err = capsys.readouterr().err
    assert message in err
    assert "heartbeat" not in err


@pytest.mark.parametrize("v_max", [0.0, -3.0, float("nan"), float("inf")])
def test_upload_refuses_a_bad_speed_cap_before_connecting(v_max):
    with pytest.raises(InputError, match="--v-max must be a speed > 0 m/s"):
        upload(mv.Mission(items=()), "udpin://127.0.0.1:9", v_max_m_s=v_max, timeout_s=0.1)


@pytest.mark.parametrize(
    "url",
    [
        lambda: f"udpin://127.0.0.1:{free_udp_port()}",
        lambda: f"tcpout://127.0.0.1:{free_tcp_port()}",
    ],
    ids=["udpin", "tcpout"],
)
def test_nothing_answering_fails_clearly_within_the_timeout(url):
    async def connect() -> None:
        async with Link(url(), timeout_s=1.0):
            pass

    t0 = time.monotonic()
    with pytest.raises(LinkError, match=r"no autopilot heartbeat .* within 1 s"):
        asyncio.run(connect())
    assert time.monotonic() - t0 < 5.0


def test_speed_parameters_stay_within_each_firmwares_range():
    px4 = speed_params("px4", 12.5)
    assert [(p.name, p.value) for p in px4] == [("MPC_XY_VEL_MAX", 12.5), ("MPC_XY_CRUISE", 12.5)]
    assert all(p.value == 20.0 for p in speed_params("px4", 50.0))
    (ap,) = speed_params("ardupilot", 12.5)
    assert (ap.name, ap.value, ap.m_s) == ("WPNAV_SPEED", 1250.0, 12.5)
    assert speed_params("ardupilot", 50.0)[0].value == 2000.0


def test_a_speed_limit_below_v_max_states_the_flight_time_it_implies():
    kept = SpeedSetting(50.0, 20.0, (SpeedParam("WPNAV_SPEED", 2000.0, 0.01),))
    assert kept.limited
    text = kept.warning(18000.0, 400.0)
    assert "20 m/s" in text and "V_max = 50 m/s" in text and "900 s" in text and "T = 400 s" in text
    assert SpeedSetting(12.0, 12.0, ()).warning(1000.0, 100.0) is None


def _items() -> list[RawItem]:
    items = [
        mv.MissionItem(0, mv.MAV_FRAME_GLOBAL, mv.MAV_CMD_NAV_WAYPOINT, lat_deg=47.1, lon_deg=8.1),
        mv.MissionItem(
            1,
            mv.MAV_FRAME_GLOBAL_RELATIVE_ALT,
            mv.MAV_CMD_NAV_TAKEOFF,
            param4=float("nan"),
            lat_deg=47.1,
            lon_deg=8.1,
            alt_m=100.0,
        ),
        mv.MissionItem(
            2,
            mv.MAV_FRAME_GLOBAL_RELATIVE_ALT,
            mv.MAV_CMD_NAV_WAYPOINT,
            param2=5.0,
            lat_deg=47.1012345,
            lon_deg=8.1054321,
            alt_m=100.0,
        ),
    ]
    return [RawItem.from_item(it) for it in items]


def test_compare_accepts_what_each_autopilot_stores():
    sent = _items()
    px4_kept = [expected_back(r, "px4", "multirotor") for r in sent]
    assert compare(sent, px4_kept, "px4") == []
    home = RawItem(0, 0, 16, 1, 0, 0, 0, 0, 473977420, 85455940, 488.0)  # overwritten by AP
    assert compare(sent, [home, *px4_kept[1:]], "px4") != []  # PX4 has no home item
    kept = [home, *(expected_back(r, "ardupilot", "multirotor") for r in sent[1:])]
    assert (kept[1].param4, kept[2].param2) == (0.0, 0.0)  # ArduCopter stores neither
    assert compare(sent, kept, "ardupilot") == []
    # handing back what ArduCopter never stores is not ArduCopter's answer
    assert compare(sent, [home, *sent[1:]], "ardupilot") == [
        "item 1: param4 uploaded nan, kept as 0.0, downloaded nan",
        "item 2: param2 uploaded 5.0, kept as 0.0, downloaded 5.0",
    ]


def test_compare_names_every_difference():
    sent = _items()
    back = [replace(it, frame={0: 5, 3: 6}[it.frame]) for it in sent]  # PX4's _INT frames
    moved = replace(back[2], x=sent[2].x + 1)
    problems = compare(sent, [back[0], back[1], moved], "px4")
    assert problems == [f"item 2: x uploaded {sent[2].x}, downloaded {sent[2].x + 1}"]
    assert compare(sent, back[:2], "px4") == ["the vehicle holds 2 items, 3 were uploaded"]


def test_compare_accepts_exactly_what_px4_stores_and_nothing_looser():
    sent, back = px4_facts.PROBE_MISSION, px4_facts.PX4_HANDS_BACK
    assert compare(sent, back, "px4") == []
    # an autopilot handing the items back as sent is not PX4: the frames and dropped params show
    problems = compare(sent, sent, "px4")
    assert "item 0: frame uploaded 3, kept as 6, downloaded 3" in problems
    assert "item 0: param1 uploaded 15.0, kept as 0.0, downloaded 15.0" in problems
    assert "item 3: frame uploaded 0, kept as 5, downloaded 0" in problems
    assert not any(p.startswith(("item 1:", "item 8:")) for p in problems)  # MISSION frame
    # the heading is compared as an angle, to float32 rounding and no further
    for yaw, ok in ((270.0, True), (-90.0, True), (270.0001, True), (270.01, False)):
        got = [*back[:2], replace(back[2], param4=yaw), *back[3:]]
        assert (compare(sent, got, "px4") == []) is ok, yaw
    assert compare(sent, [*back[:6], replace(back[6], param4=0.0), *back[7:]], "px4") == [
        "item 6: param4 uploaded nan, downloaded 0.0"
    ]


@pytest.fixture
def builtin_px4():
    """The URL of a built-in PX4 vehicle at px4_facts.HOME."""
    port = free_udp_port()
    url = f"udpout://127.0.0.1:{port}"
    with SimVehicle(autopilot="px4", url=url, speedup=10, home=px4_facts.HOME):
        yield f"udpin://127.0.0.1:{port}"


def test_a_link_opened_beside_another_keeps_the_mavsdk_log_callback_it_may_be_calling(
    builtin_px4,
):
    """A fleet's links open at once: each subscribing MAVSDK's log again freed the callback
    another link's MAVSDK thread was calling, and the process segfaulted (real ArduCopters and
    PX4 SIH, 2 fleets of 3 runs)."""
    from mavsdk import logging as mavsdk_logging

    port = free_udp_port()
    url = f"udpout://127.0.0.1:{port}"

    async def main() -> tuple[object, object]:
        async with Link(builtin_px4, 30.0):
            first = mavsdk_logging._log_callback_ref
            async with Link(f"udpin://127.0.0.1:{port}", 30.0):
                return first, mavsdk_logging._log_callback_ref

    with SimVehicle(autopilot="px4", url=url, speedup=10, home=px4_facts.HOME):
        first, second = asyncio.run(main())
    assert first is not None and second is first


def test_the_builtin_px4_hands_a_mission_back_as_real_px4_stores_it(builtin_px4):
    got = px4_facts.mission_round_trip(builtin_px4)
    assert px4_facts.same_items(got, px4_facts.PX4_HANDS_BACK)


def test_the_builtin_px4_answers_parameter_requests_as_real_px4(builtin_px4):
    assert px4_facts.param_facts(builtin_px4) == px4_facts.PX4_PARAM_FACTS


def test_a_px4_parameter_change_is_given_px4_param_save_s_of_the_vehicles_time():
    """PX4 SITL froze for good when a parameter change met its storing of the one before:
    set_param returns from a change only once PX4_PARAM_SAVE_S of the vehicle's own clock have
    passed, so that the next change comes after PX4 has stored this one."""
    port = free_udp_port()
    url = f"udpout://127.0.0.1:{port}"
    with SimVehicle(autopilot="px4", url=url, speedup=10, home=px4_facts.HOME) as sim:

        async def main() -> tuple[float, float]:
            async with Link(f"udpin://127.0.0.1:{port}") as link:
                start = sim.fc.t
                kept = await set_param(link, "MPC_XY_CRUISE", 7.0)
                return kept, sim.fc.t - start

        kept, vehicle_s = asyncio.run(main())
    assert kept == 7.0
    assert vehicle_s >= PX4_PARAM_SAVE_S


def test_the_builtin_px4_refuses_the_missions_real_px4_refuses(builtin_px4):
    assert px4_facts.upload_results(builtin_px4) == dict.fromkeys(
        px4_facts.PX4_REFUSES, "UNSUPPORTED"
    )


def test_a_refusal_quotes_each_text_once_and_no_chunk_of_another():
    text = px4_facts.PX4_ARM_DENIED_TEXT
    chunks = [text[:50], text[50:], text, "PreArm: Need Position Estimate", text]
    assert flight.whole_texts(chunks) == [text, "PreArm: Need Position Estimate"]


def test_the_builtin_px4_refuses_to_arm_in_land_mode_saying_what_real_px4_says(builtin_px4):
    said = px4_facts.arm_refusal(builtin_px4)
    assert px4_facts.PX4_ARM_DENIED + px4_facts.PX4_ARM_DENIED_TEXT in said


def test_air_density_ratio_follows_the_standard_atmosphere_and_the_air_it_is_given():
    assert isa(0.0) == pytest.approx((101325.0, 288.15))
    assert isa(11000.0)[0] == pytest.approx(22632.0, rel=1e-3)  # the tropopause, textbook value
    assert eas2tas(*isa(0.0)) == pytest.approx(1.0, abs=1e-4)
    # 588 m: ArduPlane's own EAS2TAS there (plane-jet's TECS: 50 -> 51.4 m/s demanded)
    assert eas2tas(*isa(488.0), 100.0) == pytest.approx(51.4 / 50.0, abs=1e-3)
    # the same pressure in SITL's 25 °C air: what its 52.8 m/s over the ground at 50 implies
    assert eas2tas(94455.0, 298.15) == pytest.approx(52.8 / 50.0, abs=3e-3)


def test_fixed_wing_airspeeds_are_equivalent_airspeeds_whole_numbers_on_arduplane():
    px4 = speed_params("px4", 20.0, "fixedwing", 1.05)
    assert [(p.name, p.value, p.m_s) for p in px4] == [
        ("FW_AIRSPD_MAX", pytest.approx(20.0 / 1.05), pytest.approx(20.0)),
        ("FW_AIRSPD_TRIM", pytest.approx(20.0 / 1.05), pytest.approx(20.0)),
    ]
    ap = speed_params("ardupilot", 50.0, "fixedwing", 1.06)  # 47.17 EAS
    assert [(p.name, p.value) for p in ap] == [("AIRSPEED_MAX", 48.0), ("AIRSPEED_CRUISE", 48.0)]
    assert min(p.m_s for p in ap) >= 50.0  # at or above V_max: the plan's time holds
    assert speed_params("ardupilot", 48.0 * 1.06, "fixedwing", 1.06)[0].value == 48.0
    assert speed_params("px4", 60.0, "fixedwing", 1.0)[0].value == 40.0  # documented range


def test_a_builtin_px4_plane_keeps_px4s_landing_rules_and_the_uploader_lifts_them():
    """As the real SIH airplane (test_real_fixedwing.py): a loiter ending or a glide steeper than
    FW_LND_ANG is refused at start; vehicle.upload lifts the landing requirement and says so."""
    m = fw_sitl.px4_landing_missions()["land"]
    port = free_udp_port()
    with SimVehicle(
        autopilot="px4",
        vehicle="fixedwing",
        url=f"udpout://127.0.0.1:{port}",
        home=(m.home_lat_deg, m.home_lon_deg, m.home_alt_m),
    ):
        refused, notes, started = fw_sitl.landing_rules(f"udpin://127.0.0.1:{port}")
    assert refused == {"loiter": False, "steep": False}
    assert [n for n in notes if "MIS_TKO_LAND_REQ" in n] == [fw_sitl.LIFTED_NOTE]
    assert started
