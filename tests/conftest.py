"""Suite-wide pytest hooks."""

from __future__ import annotations

import pytest

REAL_SITL_GROUP = "real-sitl"
"""The xdist group of every test marked ``sitl``: the real autopilots fly on one worker, one
module after another, while the other worker runs the rest (tests/sitl.py keeps other test
processes' autopilots from flying beside them as well)."""


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Keep the tests that share a module-scoped fixture on one xdist worker (``make test`` runs
    ``--dist loadgroup``): each worker builds such a fixture anew, so a real SITL flight that a
    module's tests look at was flown once per worker, both at once. The tests of real
    autopilots all share one worker (REAL_SITL_GROUP)."""
    for item in items:
        if item.get_closest_marker("sitl"):
            item.add_marker(pytest.mark.xdist_group(REAL_SITL_GROUP))
        if item.get_closest_marker("xdist_group"):
            continue
        defs = item._fixtureinfo.name2fixturedefs
        shared = sorted(n for n in item.fixturenames if n in defs and defs[n][-1].scope == "module")
        if not shared:
            continue
        params = item.callspec.params if hasattr(item, "callspec") else {}
        key = ",".join(f"{n}={params[n]}" if n in params else n for n in shared)
        item.add_marker(pytest.mark.xdist_group(f"{item.module.__name__}:{key}"))


@pytest.fixture
def vehicles():
    """``vehicles(mission, url, **kw)`` starts a built-in vehicle (test_flight.start_vehicle);
    all are stopped afterwards."""
    from test_flight import start_vehicle

    started = []

    def make(m, url: str, **kw):
        started.append(start_vehicle(m, url, **kw))
        return started[-1]

    yield make
    for sim in started:
        sim.stop()
