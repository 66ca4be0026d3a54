"""Real autopilots flying a fleet at once (issue 19 item 5 and its Flights target): three
ArduCopter SITL instances and two PX4 SIH instances, each fleet planned by ``mavplan plan``
(tests/data/fleet-sitl-3.yaml, fleet-sitl-2.yaml) and flown by one ``mavplan fly --plan
plan.json --connect ID=URL ...``. Skipped unless MAVPLAN_SITL_DIR names the SITL builds
(tests/sitl.py).

Each fleet flies once (a module-scoped session; tests/fleet_sitl.py flies and measures it, as
benchmarks/fleet_flights.py does): the ArduCopters at 20x take 17 s of wall time on a quiet
machine and up to 95 s with both cores busy (the three then run at about 4x), the PX4s at 5x
45 s.
"""

from __future__ import annotations

import fleet_sitl
import pytest

pytestmark = pytest.mark.sitl

TIME_RTOL = 0.05
"""A route's flight may take this fraction longer than its planned duration, which times it
with the copter's corners (``uav.accel_m_s2`` of the scenarios): timed at V_max with turns on
the spot, these routes took 7-41 % (ArduCopter) and 31-33 % (PX4) longer; with their corners,
2-4 % less (benchmarks/fleet_flights.py)."""


@pytest.fixture(
    scope="module", params=[fleet_sitl.ARDUCOPTERS, fleet_sitl.PX4S], ids=lambda f: f.name
)
def flown(request, tmp_path_factory) -> fleet_sitl.FleetFlight:
    fleet = request.param
    f = fleet_sitl.fly(fleet, tmp_path_factory.mktemp(fleet.name))
    for vid, row in f.rows():
        print(fleet.name, vid, dict(zip(fleet_sitl.HEADER, row, strict=True)))
    print(f"{fleet.name}: ready in {f.start_wall_s:.1f} s, flown in {f.fly_wall_s:.1f} s (wall)")
    return f


def test_every_planned_disk_of_every_vehicle_is_entered(flown):
    assert list(flown.flights) == list(flown.plan.ids)
    for f in flown.flights.values():
        r = f.report
        assert r["missed"] == [] and r["k_flown"] >= r["k_planned"] == f.route.k
        assert r["reached_end"]


def test_each_top_ground_speed_is_within_its_v_max_and_5_percent(flown):
    for f in flown.flights.values():
        assert f.top_m_s <= fleet_sitl.SPEED_CAP * f.route.scenario.uav.v_max_m_s


def test_each_flight_keeps_its_t_and_its_planned_time(flown):
    for f in flown.flights.values():
        assert f.route.scenario.uav.cornering is not None  # timed with its corners
        assert f.legs_s <= f.route.scenario.uav.flight_time_s
        assert f.legs_s <= (1.0 + TIME_RTOL) * f.route.duration_s
        assert f.climb_s > 0 and f.landing_s > 0  # it took off, and landed at its end


def test_the_separation_flown_keeps_the_planned_minimum_within_5_m(flown):
    planned, flown_m = flown.planned_separation[0], flown.flown_separation[0]
    assert planned > fleet_sitl.SEPARATION_TOL_M
    assert flown_m >= planned - fleet_sitl.SEPARATION_TOL_M
