"""What a plane's own tracking tuning makes of a turn-aware plan (issue 18 item 7): the model
(mavplan.vehicle.tracking) against the real ArduPlane jet flights it was fit to, what ``fly``
reads and says before the upload (built-in and real ArduPlane), and the built-in plane's
tracking at the period it reports, against the real one's.
"""

from __future__ import annotations

import asyncio
import functools
import math

import fw_sitl
import numpy as np
import pytest

import sitl
from mavplan import geometry, mission
from mavplan.harness import fly_builtin
from mavplan.sim import SimVehicle, free_udp_port
from mavplan.vehicle import tracking
from mavplan.vehicle.link import Link

JET_SPEED_M_S = 48 * 1.059
"""What ``fly`` sets the real jet to for V_max = 50 m/s: AIRSPEED_CRUISE 48 m/s equivalent
airspeed, 50.8 m/s true in SITL's air (test_real_fixedwing)."""
MEASURED = {12.0: (392.5, 15.5), 17.0: (395.5, 22.1), 20.0: (398.1, 33.8), 22.0: (399.9, 44.2)}
MEASURED[27.0] = (405.5, 75.5)
"""The real plane-jet SITL flying jet_plan() at NAVL1_PERIOD (s): its legs q0 → qF (s) and the
widest its track strayed from the planned curve (m) (benchmarks/tracking_period.py)."""


@functools.cache
def jet_plan():
    return fw_sitl.jet_plan()


@pytest.mark.parametrize("period", sorted(MEASURED))
def test_the_model_gives_the_real_jet_flights_it_was_fit_to(period):
    legs_s, wide_m = MEASURED[period]
    t = tracking.predict(jet_plan(), period, 0.75, JET_SPEED_M_S)
    assert t.legs_s == pytest.approx(legs_s, rel=0.005)
    assert t.wide_m == pytest.approx(wide_m, abs=4.0)


def test_fly_speaks_only_where_the_plan_will_not_hold():
    """Up to 18.7 s the jet keeps the paper plan's 30 m margin and time; at 20 s it flies its
    turns about 34 m wide (the real one: 33.8 m), at 27 s also late."""
    plan = jet_plan()
    for period in (12.0, 17.0, 18.7):
        assert tracking.note(plan, tracking.predict(plan, period, 0.75, JET_SPEED_M_S)) is None
    wide = tracking.note(plan, tracking.predict(plan, 20.0, 0.75, JET_SPEED_M_S))
    assert wide.startswith("NAVL1_PERIOD = 20 s (an L1 look-ahead of 239 m at 50 m/s, 0.54 of")
    assert "about 34 m wide of the curve, more than the 30 m margin" in wide
    assert wide.endswith("set NAVL1_PERIOD to at most 18.7 s or plan with --margin-m 35")
    late = tracking.predict(plan, 27.0, 0.75, JET_SPEED_M_S)
    assert late.legs_s > 1.01 * plan.duration_s
    assert f"its legs take about {late.legs_s:.0f} s against the plan's 400 s" in tracking.note(
        plan, late
    )
    beyond = tracking.note(plan, tracking.predict(plan, 40.0, 0.75, JET_SPEED_M_S))
    assert "extrapolated beyond the L1/ρ of 0.32-0.73 it was measured at)" in beyond


def read_note(url: str, plan) -> tuple[str | None, float]:
    """``fly``'s tracking note for ``plan`` on the vehicle on ``url``, and its NAVL1_PERIOD
    read back afterwards."""

    async def main():
        async with Link(url, 30.0) as link:
            note = await tracking.tracking_note(link, plan, JET_SPEED_M_S)
            return note, await link.param.get_param_float("NAVL1_PERIOD")

    return asyncio.run(main())


@pytest.mark.parametrize(("period", "warned"), [(17.0, False), (27.0, True)])
def test_fly_reads_the_builtin_planes_tracking_period_and_leaves_it(period, warned):
    port = free_udp_port()
    url = f"udpout://127.0.0.1:{port}"
    with SimVehicle("ardupilot", "fixedwing", url=url, params={"NAVL1_PERIOD": period}):
        note, kept = read_note(f"udpin://127.0.0.1:{port}", jet_plan())
    assert (note is not None) == warned and kept == period
    if warned:
        assert note.startswith("NAVL1_PERIOD = 27 s")


@pytest.mark.sitl
def test_fly_reads_the_real_jets_tracking_period_and_leaves_it():
    """sitl/ardupilot/plane-jet.parm's 12 s holds the paper plan; a user's 27 s is said."""
    plan = jet_plan()
    m = mission.build(plan, fw_sitl.PLANE_JET.profile)
    with sitl.autopilot("arduplane-jet", (m.home_lat_deg, m.home_lon_deg, m.home_alt_m)) as ap:
        assert read_note(ap.url, plan) == (None, 12.0)
        fw_sitl.set_params(ap.url, {"NAVL1_PERIOD": 27.0})
        note, kept = read_note(ap.url, plan)
    assert kept == 27.0
    assert note.startswith("NAVL1_PERIOD = 27 s") and "--margin-m 74" in note


def test_the_builtin_plane_flies_a_long_period_as_the_real_one_does(tmp_path):
    """At NAVL1_PERIOD 27 s the built-in ArduPlane flies the paper plan's turns wide and its
    legs late as the real jet does (within the model's fit of it), and ``fly`` said so before
    the upload."""
    plan = jet_plan()
    m = mission.build(plan, fw_sitl.PLANE_JET.profile)
    f = fly_builtin(plan, m, tmp_path, speedup=25.0, timeout_s=600.0, params={"NAVL1_PERIOD": 27})
    assert f.end == "loitering"
    (note,) = f.notes
    assert note.startswith("NAVL1_PERIOD = 27 s")
    xy, t = f.track[:, 1:3], f.track[:, 0]
    q0, qf = np.asarray(plan.scenario.start), np.asarray(plan.scenario.end)
    i0 = int(np.argmin(np.hypot(*(xy - q0).T)))
    i1 = i0 + int(np.argmin(np.hypot(*(xy[i0:] - qf).T)))
    curve = geometry.sample_curve(plan.curve, math.radians(0.5))
    wide = geometry.polyline_distances(curve, xy[i0 : i1 + 1]).max()
    speed = float(np.median(np.hypot(*f.track[i0:i1, 4:6].T)))
    expected = tracking.predict(plan, 27.0, 0.75, speed)
    assert t[i1] - t[i0] == pytest.approx(expected.legs_s, rel=0.01)
    assert wide == pytest.approx(expected.wide_m, rel=0.25)
