"""Min-time for a fleet (``--objective min-time``): every sensor collected, each route within
its vehicle's V_max·T, and lower bounds on what that takes.

Sorties (``uav:`` with ``sorties: M``): the fewest sorties, then the shortest longest flight;
M is the most allowed. Vehicles at once (``fleet:``): the shortest longest flight (makespan).

The engine is PyVRP (``fleetvrp.model``): each disk a mutually exclusive group of points
(``fleetvrp.disk_points``), each route at most its vehicle's budget; each route's waypoints
are then placed by (P4) in its visiting order (``fleetsearch.route_plan``), which only
shortens it, and its duration there is what the makespan counts.

1. Every sensor: the team orienteering (every sensor worth 1) with M sorties, or the vehicles;
   a sensor it misses gets a spare sortie of its own if one is left, else is inserted where it
   adds the least time into a (P4) route that still fits (``moves.fill``), else the cover form
   (every sensor required) is searched from there.
2. Fewer sorties: while a sortie's sensors all fit into the others' (P4) routes, it is dropped
   (``_merge``); then bisection on their number between the lower bound and the number used,
   each try the team orienteering from the routes that collect most, completed as in 1, kept
   if it collects all.
3. The makespan: bisection on a common flight time L between its lower bound and the best so
   far, the cover form with every route at most min(V_max·T, V_max·L) long, each run started
   from the best routes; a run that finds none feasible raises the lower end.

Each PyVRP run has a share of ``time_limit_s`` and of ``iterations`` (``SHARES``); bounded by
the iterations alone, the plan depends only on the scenario and the seed.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.sparse.csgraph import minimum_spanning_tree
from scipy.spatial.distance import cdist

from mavplan.errors import InfeasibleError, InputError
from mavplan.geometry import path_length
from mavplan.planning.fleetgreedy import Progress
from mavplan.planning.fleetsearch import DEFAULT_TIME_LIMIT_S, route_plan
from mavplan.planning.problem import fleet_limit_s, rerun_stats
from mavplan.planning.result import Plan
from mavplan.scenario import Scenario

FEWER = 3
"""PyVRP tries at fewer sorties after the merge (bisection on their number)."""
MERGE_TRIES = 3
"""Sorties tried each round for one fewer by moving their sensors into the others."""
BISECTIONS = 5
"""Steps of the makespan's bisection (each stops early within BISECT_RTOL)."""
BISECT_RTOL = 0.005
SHARES = {
    "sorties": {"first": 0.25, "cover": 0.15, "fewer": 0.1, "bisect": 0.06},
    "at once": {"first": 0.4, "cover": 0.2, "bisect": 0.08},
}
"""Each PyVRP run's share of the time limit and of the iterations: the first, the cover of
what it missed (if it missed any), each of FEWER (sorties) and each of BISECTIONS (in all, 1)."""
_ROUND = 1e-9  # relative slack given to the bounds against rounding in floating point


# --------------------------------------------------------------------------- lower bounds


def _check_still_air_straight(scenario: Scenario) -> None:
    """InputError for a fleet in a wind or with a vehicle that has a turn radius: what the fleet
    min-time does not plan yet."""
    if not scenario.wind.calm:
        raise InputError(
            "--objective min-time for a fleet in a wind is not planned yet: plan max-weight, "
            "or each vehicle alone (uav:) in the wind"
        )
    turning = scenario.turning_ids
    if turning:
        raise InputError(
            f"fleet vehicle {turning[0]!r} has a turn radius: a fleet's min-time plans straight "
            "lines only"
        )


def _gap(c1: np.ndarray, r1: np.ndarray, c2: np.ndarray, r2: np.ndarray) -> np.ndarray:
    """Least distance (m) between a point of disk 1 and one of disk 2, (len(c1), len(c2)):
    max(0, |c1 − c2| − r1 − r2); a point is a disk of radius 0."""
    return np.maximum(cdist(c1, c2) - r1[:, None] - r2[None, :], 0.0)


def reach_m(
    start: np.ndarray, end: np.ndarray, centers: np.ndarray, radii: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each disk, a lower bound (m) on the shortest path start → end that enters it:
    max(|end − start|, gap(start, disk) + gap(disk, end)), and those two gaps (m). Valid: the
    path passes a point p of the disk, and |start − p| ≥ gap(start, disk), |p − end| ≥
    gap(disk, end)."""
    one = np.zeros(1)
    ga = _gap(np.reshape(start, (1, 2)), one, centers, radii)[0]
    gb = _gap(np.reshape(end, (1, 2)), one, centers, radii)[0]
    return np.maximum(ga + gb, math.dist(start, end)), ga, gb


def _pair_reach_m(i: int, js: np.ndarray, ga, gb, centers, radii) -> np.ndarray:
    """A lower bound (m) on the shortest path start → end entering disk i and each disk of
    ``js``: whichever it enters first, gap(start, first) + gap(first, second) + gap(second,
    end) (the path passes a point of each, in that order)."""
    g = _gap(centers[[i]], radii[[i]], centers[js], radii[js])[0]
    return np.minimum(ga[i] + g + gb[js], ga[js] + g + gb[i])


def walk_bound_m(depots: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> float:
    """A lower bound (m) on the length of any walk that passes every point of ``depots`` and
    enters every disk: the largest, over subsets S of the disks (the disks thinned to centres
    at least s apart, for several s), of the minimum spanning tree over S and the depots with
    the gaps (``_gap``) as edge lengths.

    Valid: order the depots and one point of each disk of S by the walk's first pass; the walk
    is at least the polyline through them in that order (triangle inequality), a spanning path
    whose every edge is at least its gap, so at least the gaps' minimum spanning tree."""
    depots = np.unique(np.asarray(depots, float).reshape(-1, 2), axis=0)
    if len(centers) == 0:
        nodes_c, nodes_r = depots, np.zeros(len(depots))
        return _mst(nodes_c, nodes_r)
    best = 0.0
    r = float(np.median(radii))
    for s in (0.0, *(k * r for k in (2, 3, 4, 6, 8, 12))):
        keep = _thinned(centers, s)
        nodes_c = np.vstack([depots, centers[keep]])
        nodes_r = np.concatenate([np.zeros(len(depots)), radii[keep]])
        best = max(best, _mst(nodes_c, nodes_r))
    return best


def _thinned(centers: np.ndarray, spacing_m: float) -> np.ndarray:
    """Indices of the centres kept in order, each at least ``spacing_m`` from those before."""
    if spacing_m <= 0:
        return np.arange(len(centers))
    kept = [0]
    for i in range(1, len(centers)):
        if np.min(np.hypot(*(centers[kept] - centers[i]).T)) >= spacing_m:
            kept.append(i)
    return np.array(kept)


def _mst(centers: np.ndarray, radii: np.ndarray) -> float:
    if len(centers) < 2:
        return 0.0
    # a zero entry is no edge to scipy: the least positive float keeps touching disks joined
    w = np.maximum(_gap(centers, radii, centers, radii), np.nextafter(0.0, 1.0))
    np.fill_diagonal(w, 0.0)
    return float(minimum_spanning_tree(w).sum())


def sortie_lower_bound(scenario: Scenario) -> tuple[int, str]:
    """A lower bound on the number of sorties (routes start → end of at most B = V_max·T m)
    that together enter every disk, and what gives it (``"length"`` or ``"far disks"``):

    - length: the sorties joined end to end, every other one flown backwards, are one walk
      through start, end and every disk, at most M·B long, so M ≥ ``walk_bound_m`` / B;
    - far disks: two disks conflict when no sortie enters both (``_pair_reach_m`` > B); disks
      in pairwise conflict need a sortie each. The set is grown greedily, farthest first.

    InfeasibleError if some disk is out of every sortie's reach (``reach_m`` > B)."""
    u = scenario.uav
    c, r, b = scenario.centers, scenario.radii, u.budget_m * (1 + _ROUND)
    reach, ga, gb = reach_m(scenario.start, scenario.end, c, r)
    if np.any(reach > b):
        i = int(np.argmax(reach))
        raise InfeasibleError(
            f"sensor {scenario.ids[i]!r} is out of reach of a sortie: at least {reach[i]:.1f} m "
            f"to enter its disk, and V_max·T = {u.budget_m:.1f} m"
        )
    length = math.ceil(walk_bound_m([scenario.start, scenario.end], c, r) / b)
    clique: list[int] = []
    for i in np.argsort(-reach, kind="stable"):
        if not clique or np.all(_pair_reach_m(int(i), np.array(clique), ga, gb, c, r) > b):
            clique.append(int(i))
    far = len(clique)
    return (length, "length") if length >= far else (far, "far disks")


def makespan_lower_bound_s(vehicles: list[Scenario]) -> float:
    """A lower bound (s) on the longest flight of ``vehicles`` (each flying start → end at
    V_max, every one of them) that together enter every disk, the largest of:

    - the longest direct flight start → end;
    - each disk: the least, over the vehicles, of ``reach_m`` / V_max (someone enters it);
    - pigeonhole: of any V + 1 disks two are entered by one vehicle v, whose flight is at
      least ``_pair_reach_m`` / V_max of that pair (the set is grown greedily, farthest first);
    - length: the routes joined in the vehicles' order, each from the end nearer to where the
      one before finished, are one walk through every depot and disk, the joins included, so
      the routes' total Σ L_v ≥ ``walk_bound_m`` − joins, and Σ L_v ≤ makespan · Σ V_max."""
    sc = vehicles[0]
    c, r = sc.centers, sc.radii
    speeds = np.array([v.uav.v_max_m_s for v in vehicles])
    direct = max(v.uav.t_min_s for v in vehicles)
    if sc.n == 0:
        return direct
    reach = [reach_m(v.start, v.end, c, r) for v in vehicles]
    alone = np.min([rv[0] / s for rv, s in zip(reach, speeds, strict=True)], axis=0)

    def pair_s(i: int, js: np.ndarray) -> np.ndarray:
        each = zip(reach, speeds, strict=True)
        return np.min([_pair_reach_m(i, js, ga, gb, c, r) / s for (_, ga, gb), s in each], axis=0)

    pigeon = 0.0
    if sc.n > len(vehicles):
        chosen = [int(np.argmax(alone))]
        closest = pair_s(chosen[0], np.arange(sc.n))
        closest[chosen[0]] = -np.inf
        while len(chosen) <= len(vehicles):
            i = int(np.argmax(closest))
            chosen.append(i)
            closest = np.minimum(closest, pair_s(i, np.arange(sc.n)))
            closest[chosen] = -np.inf
        pigeon = min(
            float(pair_s(i, np.array(chosen[k + 1 :])).min()) for k, i in enumerate(chosen[:-1])
        )
    joins, at = 0.0, vehicles[0].end
    for v in vehicles[1:]:
        near, far = sorted((v.start, v.end), key=lambda p: math.dist(at, p))
        joins, at = joins + math.dist(at, near), far
    depots = [p for v in vehicles for p in (v.start, v.end)]
    length = (walk_bound_m(depots, c, r) - joins) / speeds.sum()
    return max(direct, float(alone.max()), pigeon, length) * (1 - _ROUND)


# --------------------------------------------------------------------------- the planner


def plan_fleet_min_time(
    scenario: Scenario,
    *,
    seed: int = 0,
    time_limit_s: float | None = None,
    iterations: int | None = None,
    progress: Progress | None = None,
    **_: object,
) -> tuple[list[Plan], dict[str, Any]]:
    """The fleet's min-time plan (module docstring): the refereed routes (for sorties, as many
    as it uses, at most ``scenario.sorties``) and stats: the longest flight and its lower bound,
    and for sorties the number allowed and its lower bound. InfeasibleError when no plan found
    collects every sensor."""
    _check_still_air_straight(scenario)
    time_limit_s = fleet_limit_s(time_limit_s, iterations, seed, DEFAULT_TIME_LIMIT_S)
    from mavplan.planning.fleetvrp import RUNS, disk_points, model

    shares = SHARES["sorties" if scenario.sorties else "at once"]

    def share(part: str) -> dict[str, Any]:
        its = None if iterations is None else max(1, int(iterations * shares[part]))
        return {"time_limit_s": time_limit_s * shares[part], "iterations": its, "seed": seed}

    def say(step: int, text: str) -> None:
        if progress is not None:
            progress(step / (2 + FEWER + BISECTIONS), text)

    sorties = scenario.sorties
    vehicles = [scenario.vehicle_scenario(vid) for vid in scenario.fleet_ids]
    types = vehicles[:1] if sorties else vehicles  # sorties: one vehicle type, M of it
    counts = [sorties] if sorties else [1] * len(vehicles)
    stats: dict[str, Any] = {"objective": "min-time"}
    if sorties:
        lower, how = sortie_lower_bound(vehicles[0])
        stats |= {"sorties_allowed": sorties, "sorties_lower_bound": lower}
        stats["sorties_bound_by"] = how

    def done(plans: list[Plan], low_s: float, solves: int) -> dict[str, Any]:
        return stats | {
            "makespan_s": max(p.duration_s for p in plans),
            "makespan_lower_bound_s": low_s,
            "solves": solves,
            **rerun_stats(seed, time_limit_s, iterations),
        }

    if not scenario.n:  # nothing to collect: each vehicle, or one sortie, flies start → end
        plans = [route_plan(v, []) for v in types]
        return plans, done(plans, makespan_lower_bound_s(types), 0)
    groups = [disk_points(c, r) for c, r in zip(scenario.centers, scenario.radii, strict=True)]
    vrp = model(
        groups,
        np.array([v.start for v in types]),
        np.array([v.end for v in types]),
        [v.uav.budget_m for v in types],
        counts,
    )
    say(0, "every sensor: team orienteering")
    found = vrp.search(vrp.b, counts, cover=False, runs=RUNS, **share("first"))
    solves = 1
    best, plans = _complete(vrp, found, counts, types, sorties, scenario)
    if _missing(plans, scenario):  # the cover from there: every sensor required
        say(1, "every sensor: the cover")
        found = vrp.search(vrp.b, counts, cover=True, initial=best, **share("cover"))
        solves += 1
        if found is not None:
            best, plans = found, _plans(vrp, found, types, sorties)
    missing = _missing(plans, scenario)
    if missing:
        who = f"{sorties} sorties" if sorties else f"the {len(vehicles)} vehicles"
        raise InfeasibleError(
            f"{who} collect {scenario.n - len(missing)} of the {scenario.n} sensors in the "
            "best plan found, every route within its V_max·T"
            + (f" (all need at least {lower} sorties by the lower bound)" if sorties else "")
            + ": search longer (--time-limit), give more flight time or vehicles, or plan "
            "--objective max-weight"
        )
    if sorties:
        say(solves, "fewer sorties: the smallest into the others")
        plans = _merge(plans, scenario, lower)
        best = _clients(vrp, plans, types, sorties)
        low_m = lower
        for _ in range(FEWER):
            if low_m >= len(plans):
                break
            m = (low_m + len(plans)) // 2
            say(solves, f"{m} sorties")
            kept = sorted(best[0], key=len)[-m:]  # the m that collect most
            found = vrp.search(vrp.b, [m], cover=False, initial=[kept], **share("fewer"))
            solves += 1
            fewer = _complete(vrp, found, [m], types, sorties, scenario)
            if _missing(fewer[1], scenario):
                low_m = m + 1
            else:
                best, plans = fewer
        counts = [len(plans)]
    flying = [p.scenario for p in plans]
    low = low_s = makespan_lower_bound_s(flying)
    speeds = np.array([v.uav.v_max_m_s for v in types])
    for _step in range(BISECTIONS):
        high = max(p.duration_s for p in plans)
        if high - low <= BISECT_RTOL * high:
            break
        mid = 0.5 * (low + high)
        say(solves, f"the longest flight within {mid:.0f} s")
        found = vrp.search(speeds * mid, counts, cover=True, initial=best, **share("bisect"))
        solves += 1
        if found is None:
            low = mid
            continue
        best, plans = found, _plans(vrp, found, types, sorties)
    return plans, done(plans, low_s, solves)


def _complete(vrp, found, counts: list[int], types: list[Scenario], sorties: int, scenario):
    """The PyVRP routes ``found`` (or none) and their Plans, each sensor they miss given a
    spare route (``_spare``) or inserted into a (P4) route (``_insert``) where it fits."""
    best = _spare(vrp, found or [[] for _ in types], counts, scenario.n)
    plans = _plans(vrp, best, types, sorties)
    missing = _missing(plans, scenario)
    if missing:
        plans = _insert(plans, missing, scenario)
        best = _clients(vrp, plans, types, sorties)
    return best, plans


def _spare(vrp, routes: list[list[list[int]]], counts: list[int], n: int):
    """``routes`` with each sensor they miss given a route of its own, at its nearest point, by
    a vehicle type with a route to spare that reaches it."""
    routes = [[r for r in rs if r] for rs in routes]
    for i in sorted(set(range(n)) - {int(vrp.owner[c]) for rs in routes for r in rs for c in r}):
        for v, rs in enumerate(routes):
            if len(rs) < counts[v]:
                ways = [(_length(vrp, [c], v), int(c)) for c in np.flatnonzero(vrp.owner == i)]
                length, c = min(ways)
                if length <= vrp.b[v]:
                    rs.append([c])
                    break
    return routes


def _length(vrp, clients: list[int], v: int) -> float:
    """Length (m) of a route of type v through the points of ``clients``."""
    from mavplan.planning.fleetvrp import route_length

    return route_length(vrp.s[v], [vrp.xy[vrp.n_dep + c] for c in clients], vrp.e[v])


def _plans(vrp, routes: list[list[list[int]]], types: list[Scenario], sorties: int):
    """The refereed Plan of each route (for sorties, each route of the one type in turn; a
    vehicle at once without a route flies start → end), its waypoints placed by (P4)."""
    if sorties:
        pairs = [(0, r) for r in routes[0] if r]
    else:
        pairs = [(v, found[0] if found else []) for v, found in enumerate(routes)]
    return [route_plan(types[v], vrp.visits(r, v, vrp.b[v])) for v, r in pairs]


def _missing(plans: list[Plan], scenario: Scenario) -> list[int]:
    """Indices of the sensors no route of ``plans`` claims."""
    claimed = {s for p in plans for s in p.waypoint_sensors}
    return [i for i, sid in enumerate(scenario.ids) if sid not in claimed]


def _path(plan: Plan, scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """A route's polyline and the sensor index of each vertex (−1 at the ends)."""
    index = {sid: i for i, sid in enumerate(scenario.ids)}
    seq = [-1 if s is None else index[s] for s in plan.waypoint_sensors]
    return np.ascontiguousarray(plan.waypoints_m), np.array(seq, np.int64)


def _insert(plans: list[Plan], missing: list[int], scenario: Scenario) -> list[Plan]:
    """``plans`` with each sensor of ``missing`` in turn inserted into the route where it adds
    the least flight time and that route still fits its V_max·T (``moves.fill``: the new
    waypoint at its best point between its neighbours); those it fits nowhere stay out."""
    from mavplan.planning import moves

    paths = [_path(p, scenario) for p in plans]
    changed: set[int] = set()
    c, r, w = scenario.centers, scenario.radii, scenario.weights
    for i in missing:
        options = []
        for k, (path, seq) in enumerate(paths):
            u = plans[k].scenario.uav
            grown, order, taken = moves.fill(
                path, seq, c, r, w, np.array([i]), u.budget_m, 1.0, np.ones(1)
            )
            if taken[0]:
                added = (path_length(grown) - path_length(path)) / u.v_max_m_s
                options.append((added, k, grown, order))
        if options:
            _, k, grown, order = min(options, key=lambda o: o[:2])
            paths[k] = (np.ascontiguousarray(grown), np.ascontiguousarray(order))
            changed.add(k)
    return [
        route_plan(p.scenario, list(zip(seq[1:-1].tolist(), path[1:-1], strict=True)))
        if k in changed
        else p
        for k, (p, (path, seq)) in enumerate(zip(plans, paths, strict=True))
    ]


def _merge(plans: list[Plan], scenario: Scenario, lower: int) -> list[Plan]:
    """``plans`` (sorties) with, while more than ``lower``, a sortie dropped whose sensors all
    fit into the others (``_insert``): each round the MERGE_TRIES that claim fewest are tried."""
    index = {sid: i for i, sid in enumerate(scenario.ids)}
    while len(plans) > lower:
        own = [[index[s] for s in p.waypoint_sensors if s is not None] for p in plans]
        for k in sorted(range(len(plans)), key=lambda k: len(own[k]))[:MERGE_TRIES]:
            moved = _insert([*plans[:k], *plans[k + 1 :]], own[k], scenario)
            if not _missing(moved, scenario):
                plans = moved
                break
        else:
            return plans
    return plans


def _clients(vrp, plans: list[Plan], types: list[Scenario], sorties: int):
    """``plans`` as PyVRP routes to start from (``Model.search``'s form): each waypoint as the
    candidate point of its sensor nearest to it."""
    routes: list[list[list[int]]] = [[] for _ in types]
    for k, plan in enumerate(plans):
        path, seq = _path(plan, plan.scenario)
        clients = []
        for i, q in zip(seq[1:-1], path[1:-1], strict=True):
            own = np.flatnonzero(vrp.owner == i)
            clients.append(int(own[np.argmin(np.hypot(*(vrp.xy[vrp.n_dep + own] - q).T))]))
        routes[0 if sorties else k].append(clients)
    return routes
