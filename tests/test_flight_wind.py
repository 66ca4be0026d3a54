"""The flight knows the wind (issue 18 item 4), without a vehicle: the wind fields of a flight
log, the messages they come from, the fly-time check (WindWatch) fed known tracks, and the
report's wind keys. Real autopilots in wind: test_real_wind.py."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from mavplan import flightlog, report
from mavplan.planning import plan as make_plan
from mavplan.scenario import from_dict
from mavplan.vehicle.windwatch import NO_ESTIMATE_S, STABLE_WINDOW_S, WindWatch
from mavplan.wind import Wind

V_MAX = 10.0
BUDGET_S = 110.0


def line_scenario(**more):
    """One sensor on a 1 km line to the east, V_max 10 m/s, T = 110 s; ``more`` keys added."""
    return from_dict(
        {
            "origin": {"lat_deg": 47.0, "lon_deg": 8.0, "alt_m": 400.0},
            "uav": {
                "start_m": [0, 0],
                "end_m": [1000, 0],
                "v_max_m_s": V_MAX,
                "flight_time_s": BUDGET_S,
                **more.pop("uav", {}),
            },
            "sensors": [{"id": "a", "x_m": 500, "y_m": 0, "radius_m": 20}],
            **more,
        }
    )


@pytest.fixture(scope="module")
def line_plan():
    """The line in still air: 100 s at V_max."""
    return make_plan(line_scenario(), "greedy")


@pytest.fixture(scope="module")
def headwind_plan(tmp_path_factory):
    """The line planned for 4 m/s from the east, up to 15 m/s of airspeed (T = 110 s holds:
    10 m/s over the ground at 14 m/s), as read back from its plan.json."""
    from mavplan.planning import load_plan

    sc = line_scenario(uav={"max_airspeed_m_s": 15.0}, wind={"speed_m_s": 4.0, "from_deg": 90.0})
    path = make_plan(sc, "greedy").save(tmp_path_factory.mktemp("plan") / "plan.json")
    return load_plan(path)


# ----------------------------------------------------------------------------- log fields


def test_a_log_line_of_before_the_wind_reads_without_an_estimate():
    line = '{"t_s":1.0,"lat_deg":47.0,"lon_deg":8.0,"rel_alt_m":30.0,"ground_speed_m_s":5.0}'
    s = flightlog.FlightSample.from_json(line)
    assert s.wind is None and s.airspeed_m_s is None
    assert json.loads(s.to_json()) == {**json.loads(line), "item": None}


def test_a_sample_with_an_estimate_round_trips_and_implies_the_airspeed():
    # flying north at 10 m/s into 5 m/s from the north: 15 m/s through the air
    s = flightlog.FlightSample.at(2.0, 47.0, 8.0, 30.0, (0.0, 10.0), 3, Wind(5.0, 0.0))
    assert s.ground_speed_m_s == 10.0 and s.airspeed_m_s == pytest.approx(15.0)
    back = flightlog.FlightSample.from_json(s.to_json())
    assert back == s and back.wind == Wind(5.0, 0.0)


def test_a_sample_with_part_of_the_wind_fields_is_refused():
    line = (
        '{"t_s":1.0,"lat_deg":47.0,"lon_deg":8.0,"rel_alt_m":30.0,"ground_speed_m_s":5.0,'
        '"wind_speed_m_s":3.0}'
    )
    with pytest.raises(ValueError, match="come together"):
        flightlog.FlightSample.from_json(line)


@pytest.mark.parametrize(
    ("kind", "fields", "speed", "from_deg"),
    [
        ("WIND", {"direction": 45.0, "speed": 8.0}, 8.0, 45.0),
        ("WIND", {"direction": -135.0, "speed": 3.0}, 3.0, 225.0),  # ArduPilot: −180..180
        ("WIND_COV", {"wind_x": -4.0, "wind_y": -4.0}, math.sqrt(32.0), 45.0),  # NED velocity
        ("WIND_COV", {"wind_x": 0.0, "wind_y": 6.0}, 6.0, 270.0),  # air moving east: from west
    ],
)
def test_wind_messages_say_where_the_wind_blows_from(kind, fields, speed, from_deg):
    w = flightlog.wind_of_message(kind, fields)
    assert w.speed_m_s == pytest.approx(speed) and w.from_deg == pytest.approx(from_deg)


@pytest.mark.parametrize(
    ("kind", "fields"),
    [("WIND", {"direction": -180.0, "speed": 0.0}), ("WIND_COV", {"wind_x": 0.0, "wind_y": 0.0})],
)
def test_an_estimate_of_exactly_zero_is_none(kind, fields):
    """ArduPilot's WIND before its EKF estimates wind (on the ground; a copter without drag
    fusion, always): real ArduCopter SITL sends direction −180, speed 0."""
    assert flightlog.wind_of_message(kind, fields) is None


# ----------------------------------------------------------------------------- WindWatch


def watch_flight(plan, estimates, speed=V_MAX, dt=0.5, airspeed=None, until_s=None):
    """Feed a WindWatch a flight along the plan's line at ``speed`` from departure, one sample
    every ``dt``, with the estimate ``estimates(t)`` (Wind or None): [(t, line)]."""
    w = WindWatch(plan, None if airspeed is None else np.full(len(plan.waypoints_m) - 1, airspeed))
    p = plan.waypoints_m
    length = float(np.hypot(*(p[-1] - p[0])))
    said = []
    for t in np.arange(0.0, until_s or length / speed, dt):
        xy = p[0] + (p[-1] - p[0]) * (speed * t / length)
        line = w.update(float(t), xy, float(t), estimates(t))
        if line:
            said.append((float(t), line))
    return said


def test_a_headwind_the_calm_plan_cannot_keep_is_warned_once_it_holds(line_plan):
    # 6 m/s from the east, V_max = airspeed max = 10: 4 m/s over the ground, 250 s in all
    said = watch_flight(line_plan, lambda t: Wind(6.0, 90.0), speed=4.0)
    assert len(said) == 1
    t, line = said[0]
    assert STABLE_WINDOW_S <= t <= STABLE_WINDOW_S + 1.0
    assert line.startswith("warning: wind estimate 6 m/s from 90° (plan: calm): ")
    assert "the flight takes 250 s against T = 110 s (+140 s, +127%)" in line


def test_the_wind_the_plan_was_made_for_breaks_nothing(headwind_plan):
    assert watch_flight(headwind_plan, lambda t: Wind(4.0, 90.0)) == []


def test_a_stronger_wind_than_planned_is_warned_against_the_plans_wind(headwind_plan):
    # 9 m/s from the east at 15 m/s airspeed: 6 m/s over the ground, 1000 m in 167 s
    said = watch_flight(headwind_plan, lambda t: Wind(9.0, 90.0), speed=6.0)
    assert len(said) == 1
    line = said[0][1]
    assert line.startswith("warning: wind estimate 9 m/s from 90° (plan: 4 m/s from 90°): ")
    assert "the flight takes 167 s against T = 110 s (+57 s, +52%)" in line


def test_a_tailwind_breaks_nothing_for_a_multirotor(line_plan):
    assert watch_flight(line_plan, lambda t: Wind(6.0, 270.0)) == []


def test_estimates_that_do_not_agree_are_not_used(line_plan):
    def jumpy(t):  # ±1.5 m/s about 6 m/s from the east, every other sample
        return Wind(6.0 + (1.5 if int(t * 2) % 2 else -1.5), 90.0)

    assert watch_flight(line_plan, jumpy) == []


def test_a_wind_it_cannot_fly_against_is_said(line_plan):
    said = watch_flight(line_plan, lambda t: Wind(11.0, 90.0), until_s=30.0)
    assert len(said) == 1
    assert "is not slower than the 10 m/s the airframe flies through the air" in said[0][1]


def test_the_warning_is_said_again_when_the_wind_changes_and_when_the_plan_fits_again(line_plan):
    def changing(t):
        return Wind(6.0, 90.0) if t < 40 else Wind(8.0, 90.0) if t < 70 else Wind(1.0, 270.0)

    lines = [line for _, line in watch_flight(line_plan, changing)]
    assert len(lines) == 3
    assert "6 m/s from 90°" in lines[0] and "8 m/s from 90°" in lines[1]
    assert "1 m/s from 270° (plan: calm): the plan fits again, the flight takes" in lines[2]


def test_a_fixed_wing_at_its_airspeed_downwind_is_over_v_max(line_plan):
    # set to 10 m/s airspeed, 4 m/s from the west: 14 m/s over the ground, and faster than T
    said = watch_flight(line_plan, lambda t: Wind(4.0, 270.0), airspeed=10.0)
    assert len(said) == 1
    line = said[0][1]
    assert "at its airspeed the legs ahead are flown at up to 14.0 m/s over the ground, " in line
    assert "V_max = 10 m/s (+40%)" in line and "against T" not in line


def test_a_fixed_wing_about_its_speed_tolerance_is_warned_once(line_plan):
    # 0.3 and 0.8 m/s tailwinds by turns, 20 s each: 10.3 and 10.8 m/s over the ground, about
    # V_max + 5 %
    said = watch_flight(
        line_plan, lambda t: Wind(0.8 if int(t // 20) % 2 else 0.3, 270.0), airspeed=10.0
    )
    assert len(said) == 1 and "m/s over the ground, V_max = 10 m/s" in said[0][1]


def test_nothing_is_said_once_the_plans_end_is_passed(line_plan):
    # calm all the way to qF, then a headwind the plan could not keep while it lands beyond
    said = watch_flight(
        line_plan, lambda t: Wind(6.0 if t > 100 else 0.0, 90.0), until_s=150.0, speed=10.0
    )
    assert said == []


def test_no_estimate_at_all_is_said_once(line_plan):
    said = watch_flight(line_plan, lambda t: None)
    assert len(said) == 1 and said[0][0] > NO_ESTIMATE_S
    assert said[0][1].startswith("note: no wind estimate from the autopilot")


def test_a_fixed_wing_in_wind_holds_its_airspeed_not_its_ground_speed(line_plan, tmp_path):
    """fly's held-speed note: real ArduPlane in 8 m/s held 19.8 m/s of its 20.2 through the air,
    14.6 m/s over the ground."""
    from mavplan.vehicle import held_speed_note

    into_the_wind = samples_along(line_plan, Wind(5.4, 90.0), speed=14.6)
    path = tmp_path / "flight.jsonl"
    lines = []
    for k in range(len(into_the_wind)):
        w = flightlog.estimate(*into_the_wind.wind_m_s[k])
        s = flightlog.FlightSample.at(
            float(into_the_wind.t_s[k]), float(into_the_wind.lat_deg[k]),
            float(into_the_wind.lon_deg[k]), 30.0, (14.6, 0.0), 1, w,
        )  # fmt: skip
        lines.append(s.to_json())
    path.write_text("\n".join(lines) + "\n")
    assert held_speed_note(path, 20.0, 20.2) is None
    without = [
        json.dumps({k: v for k, v in json.loads(x).items() if "wind" not in k and "air" not in k})
        for x in lines
    ]
    path.write_text("\n".join(without) + "\n")
    assert "the aircraft held 14.6 m/s (median in flight)" in held_speed_note(path, 20.0, 20.2)


# ----------------------------------------------------------------------------- report


def samples_along(plan, wind, speed=8.0, dt=0.5):
    """A flight along the plan's line at ``speed`` with the estimate ``wind`` (or None)."""
    p = plan.waypoints_m
    length = float(np.hypot(*(p[-1] - p[0])))
    direction = (p[-1] - p[0]) / length
    out = []
    for t in np.arange(0.0, length / speed + dt, dt):
        x, y = p[0] + direction * min(speed * t, length)
        lat, lon = plan.scenario.frame().to_geodetic(x, y)
        v = tuple(direction * speed)
        out.append(flightlog.FlightSample.at(float(t), float(lat), float(lon), 30.0, v, 1, wind))
    return flightlog.Track.from_samples(out, "test", "jsonl")


def test_the_report_of_a_plan_made_for_wind_predicts_in_it(headwind_plan):
    r = report.analyse(samples_along(headwind_plan, Wind(4.0, 90.0), speed=10.0), headwind_plan)
    assert r["wind_planned"] == {"speed_m_s": 4.0, "from_deg": 90.0}
    assert r["predicted_flight_s"] == pytest.approx(100.0, abs=1e-3)
    assert r["predicted_in_estimate_s"] == pytest.approx(100.0, abs=1e-3)
    assert r["mean_airspeed_m_s"] == pytest.approx(14.0)
    text = report.summary(r)
    assert "wind       planned 4 m/s from 90°, estimated 4 m/s from 90° (the autopilot's)" in text


def test_the_report_shows_both_winds_the_airspeed_and_the_predicted_times(line_plan):
    r = report.analyse(samples_along(line_plan, Wind(6.0, 90.0)), line_plan)
    assert r["wind_planned"] == {"speed_m_s": 0.0, "from_deg": 0.0}
    assert r["wind_estimated"] == {"speed_m_s": 6.0, "from_deg": 90.0}
    assert r["mean_airspeed_m_s"] == pytest.approx(14.0) and r["max_airspeed_m_s"] == (
        pytest.approx(14.0)
    )
    assert r["predicted_flight_s"] == pytest.approx(100.0, abs=1e-3)
    assert r["predicted_in_estimate_s"] == pytest.approx(250.0, abs=1e-3)  # 1 km at 4 m/s
    text = report.summary(r)
    assert "wind       planned calm, estimated 6 m/s from 90° (the autopilot's)" in text
    assert "airspeed   max 14.00 m/s, mean 14.00 m/s (ground velocity − wind estimate)" in text
    assert "; predicted 100.0 s (+25%), 250.0 s in the estimated wind" in text


def test_a_still_air_plan_and_a_log_without_estimates_report_no_wind(line_plan):
    r = report.analyse(samples_along(line_plan, None), line_plan)
    assert r["wind_estimated"] is None and r["max_airspeed_m_s"] is None
    assert r["predicted_in_estimate_s"] is None
    text = report.summary(r)
    assert "wind  " not in text and "airspeed" not in text
    assert "; predicted 100.0 s (+25%)\n" in text
