"""The paper's Algorithm 1 grown to a fleet: greedy insertion into several routes at once.

Each vehicle's route is a ``FastGreedy`` path (fastgreedy.py) on its own scenario, priced as
the single greedy prices it (the greedy step with re-optimisation, else tentative insertion
of the cheapest candidates). Every round each route's best insertion is found, and the one
that adds the least flight time (its added length over the vehicle's V_max) is taken (ties:
the earlier route, then the lower sensor index); the sensor is then banned from every other
route. When no insertion fits any route, each route is re-optimised (certified (P4) optimum,
other orders) and the rounds go on while that makes room; at last each route runs the single
greedy's exchanges among the sensors no route holds (not its rescues: with ten routes they were
a fifth of the fleet greedy's time at N = 1000, and on every case of benchmarks/fleet_greedy.py
the sequential plan below collected at least what the rounds with rescues did).

The sequential plan is computed beside it: each distinct vehicle's own single greedy plan is
made, the one collecting the most weight (ties: the shortest flight) is the first route, and
each other vehicle in turn, round the fleet's order, gets the whole single greedy over what the
ones before it left, its rescue narrowed to one sensor out at a time (the wide rescue's pairs
and put-in-first trials were over a quarter of the fleet greedy's time at N = 1000 with ten
sorties, and on every case of benchmarks/fleet_greedy.py the narrow one collected as much or
more: 780 sensors there, was 767). The better of the two is kept, so a fleet never collects
less than its best vehicle's own greedy plan.

In a wind or with a turn radius the vehicles are planned one after another by the single
greedy, which plans in the wind and turn-aware (``one_after_another``, the best vehicle first);
for straight lines in a wind the still-air plan fitted to the wind (``windfit.fit_fleet``: each
route cut short or reshaped) is the other candidate and the better is kept.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from mavplan.planning.fastgreedy import RETRY, FastGreedy, Progress, limit_for, path_plan
from mavplan.planning.fleet import best_fleet, finish_fleet
from mavplan.planning.result import Plan, rejudge
from mavplan.scenario import Scenario
from mavplan.wind import CALM


class Fleet:
    """One ``FastGreedy`` route per vehicle of ``scenario.fleet``; a sensor held by a route is
    banned (``inside``) in every other route."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenarios = [scenario.vehicle_scenario(v) for v in scenario.fleet_ids]
        self.routes = [FastGreedy(sc) for sc in self.scenarios]
        self.limits = [limit_for(sc) for sc in self.scenarios]
        self.speeds = [sc.uav.v_max_m_s for sc in self.scenarios]

    def claim(self, i: int) -> None:
        """Ban route i's sensors from every other route."""
        held = self.routes[i].order
        for j, g in enumerate(self.routes):
            if j != i:
                g.inside[held] = True

    def trial(self, i: int) -> tuple[float, int, FastGreedy] | None:
        """Route i's best insertion on a copy: (added time s, sensor, the copy), or None."""
        g = self.routes[i]
        t = g.copy()
        if not (t.step(self.limits[i]) or t.tentative(self.limits[i], t.cheapest(RETRY))):
            return None
        u = int(np.flatnonzero(t.inside & ~g.inside)[0])
        return (t.length - g.length) / self.speeds[i], u, t

    def rounds(self) -> None:
        """Take the cheapest insertion over all routes until none fits."""
        trials = [self.trial(i) for i in range(len(self.routes))]
        while True:
            options = [(t[0], i, t[1]) for i, t in enumerate(trials) if t is not None]
            if not options:
                return
            _, i, u = min(options)
            self.routes[i] = trials[i][2]
            for j, t in enumerate(trials):
                if j == i:
                    continue
                self.routes[j].inside[u] = True
                if t is not None and t[1] == u:
                    trials[j] = self.trial(j)
                elif t is not None:
                    t[2].inside[u] = True
            trials[i] = self.trial(i)

    def grow(self) -> None:
        """Rounds, re-optimising every route while that makes room for more, then each
        route's exchanges (fastgreedy's ``run`` without rescues) among the free sensors."""
        self.rounds()
        while any([g.exact_p4() or g.polish() for g in self.routes]):
            self.rounds()
        for i, g in enumerate(self.routes):
            g.run(self.limits[i], rescue="none")
            self.claim(i)

    def run(self, i: int, rescue: str = "wide") -> None:
        """Route i: the whole single greedy (its ``rescue``) over the sensors no other route
        holds."""
        self.routes[i].run(self.limits[i], rescue)
        self.claim(i)

    def sequential(self, first: int) -> None:
        """After route ``first`` (run), every other route in turn round the fleet's order, each
        with the single greedy's narrow rescue (one sensor out at a time)."""
        n = len(self.routes)
        for k in range(1, n):
            self.run((first + k) % n, "single")

    def first_value(self, i: int) -> tuple[float, float]:
        """Route i's claimed weight and minus its flight time (s): larger is better."""
        g = self.routes[i]
        return float(self.scenarios[i].weights[g.order].sum()), -g.length / self.speeds[i]

    def plans(self) -> list[Plan]:
        return [path_plan(sc, g, 0.0) for sc, g in zip(self.scenarios, self.routes, strict=True)]


def _distinct(scenario: Scenario) -> dict[Any, int]:
    """Each distinct vehicle of the fleet (sorties and twins are one) -> its first index."""
    firsts: dict[Any, int] = {}
    for i, v in enumerate(scenario.fleet):
        firsts.setdefault(v.uav, i)
    return firsts


def plan_fleet_greedy(
    scenario: Scenario, *, progress: Progress | None = None, **_: object
) -> tuple[list[Plan], dict[str, Any]]:
    """The fleet greedy (module docstring) on a fleet scenario: the refereed routes in the
    fleet's order, and stats (each candidate's weight, which was kept). ``progress`` hears of
    each candidate plan as it starts."""
    if not scenario.wind.calm or scenario.turning_ids:
        return _beyond_still_air(scenario, progress)
    firsts = _distinct(scenario)
    if progress is not None:
        progress(0.0, "joint rounds")
    joint = Fleet(scenario)
    joint.grow()
    candidates = {"joint": joint.plans()}
    starts = {}
    for k, i in enumerate(firsts.values()):
        if progress is not None:
            progress((k + 1) / (len(firsts) + 2), f"{scenario.fleet[i].id} alone")
        starts[i] = Fleet(scenario)
        starts[i].run(i)
    first = max(starts, key=lambda i: starts[i].first_value(i))
    if progress is not None:
        progress(
            (len(firsts) + 1) / (len(firsts) + 2), f"the others after {scenario.fleet[first].id}"
        )
    starts[first].sequential(first)
    candidates[f"sequential-{scenario.fleet[first].id}"] = starts[first].plans()
    fleets = {
        name: finish_fleet(scenario, "greedy", plans, 0.0) for name, plans in candidates.items()
    }
    kept = best_fleet(fleets)
    stats = {"kept": kept, "candidate_weights": {name: f.weight for name, f in fleets.items()}}
    return candidates[kept], stats


def one_after_another(scenario: Scenario, method: str, **options: Any) -> tuple[str, list[Plan]]:
    """The fleet planned one vehicle after another by the single planner ``method`` (with
    ``options``), which plans in the wind and with the turn radius a vehicle has: each distinct
    vehicle's own plan, the best (weight, then time) first, then each other in the fleet's order
    over the sensors the ones before it left. Its name and the routes in the fleet's order."""
    from mavplan.planning import plan

    vehicles = [scenario.vehicle_scenario(v) for v in scenario.fleet_ids]
    firsts = _distinct(scenario)
    own = {i: plan(vehicles[i], method, **options) for i in firsts.values()}
    first = max(own, key=lambda i: (own[i].weight, -own[i].duration_s))
    made = {first: own[first]}
    held = set(own[first].visited)
    for k in range(1, len(vehicles)):
        i = (first + k) % len(vehicles)
        left = replace(vehicles[i], sensors=tuple(s for s in scenario.sensors if s.id not in held))
        made[i] = rejudge(vehicles[i], plan(left, method, **options))
        held |= set(made[i].visited)
    return f"one-after-another-{scenario.fleet[first].id}", [made[i] for i in range(len(made))]


def _beyond_still_air(
    scenario: Scenario, progress: Progress | None
) -> tuple[list[Plan], dict[str, Any]]:
    """The fleet greedy in a wind or with a turn radius: the vehicles planned one after another
    by the single greedy (``one_after_another``) and, for straight lines, the better of that
    and the still-air fleet greedy's plan fitted to the wind (``windfit.fit_fleet``)."""
    candidates, stats = {}, {}
    if not scenario.turning_ids:
        from mavplan.planning.windfit import fit_fleet

        routes, stats = plan_fleet_greedy(replace(scenario, wind=CALM), progress=progress)
        candidates["fitted"] = fit_fleet(scenario, routes)
    name, routes = one_after_another(scenario, "greedy")
    candidates[name] = routes
    fleets = {
        name: finish_fleet(scenario, "greedy", plans, 0.0) for name, plans in candidates.items()
    }
    kept = best_fleet(fleets)
    weights = {**stats.get("candidate_weights", {}), **{n: f.weight for n, f in fleets.items()}}
    return candidates[kept], {"kept": kept, "candidate_weights": weights}
