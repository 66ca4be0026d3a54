"""The fleet's combinatorial engine: the team orienteering problem with neighbourhoods by PyVRP.

Each sensor is an optional, mutually exclusive group of candidate points (a sample of its disk;
one point when the radius is 0) whose prize is the sensor's weight; each vehicle is a vehicle
type of its own with its start and end depot and its budget as the maximum route length. PyVRP
minimises distance cost plus uncollected prizes; the prizes here are scaled so that one unit of
prize outweighs the length of every route together, so the objective is the total prize and the
length only breaks ties (shorter routes leave room for more sensors). The same model has a
second form, the cover (``Model.cover``): every group required, the total length minimised,
which the fleet's min-time planner (fleetmintime.py) searches with tighter limits per route.
A vehicle type may have several vehicles (the sorties of one vehicle).

PyVRP works in integers. Lengths are scaled conservatively: every edge is rounded *up* and every
budget *down* (a value within 1e-12 relative of an integer counting as that integer, so that a
route exactly at its budget stays feasible), so a route within its integer budget is within its
budget in metres; the routes are checked again in floating point before they are returned. The
scale is as fine as the integer range leaves room for beside the prizes and penalties (a budget
in 10^7 steps on Chao's instances, in about 3·10^5 on 1000 disks of 7 points and 10 vehicles).
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
import pyvrp
from pyvrp import PenaltyParams
from pyvrp.search import LocalSearch, PerturbationManager
from pyvrp.solve import SolveParams
from pyvrp.stop import MaxIterations, MaxRuntime, MultipleCriteria
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

from mavplan.errors import InfeasibleError, InputError, PlannerBugError

Route = list[tuple[int, np.ndarray]]

# PyVRP warns of overflow past pyvrp.constants.MAX_VALUE (2^44) for any cost; the total prize,
# scaled, stays below it.
_MAX_COST = float(pyvrp.constants.MAX_VALUE)
_MAX_ROUTE_INT = 1e7  # finest integer resolution of one budget
_SAFE_PRODUCT = 9.2e17  # a tenth of int64: bound on (distance penalty) x (excess distance)
_PRIZE_RES = 1e4  # prizes that are not small integers are scaled so the largest is this
_LENGTH_RTOL = 1e-9  # relative slack of the float check on returned routes (summation order)
# Independent PyVRP runs of the min-time planner's orienteering, each with its share of the time
# and iterations. The team orienteering (solve_top) makes one: with the starting penalty below,
# one run of 8000 iterations collected more than two of 4000 on Chao's instances.
RUNS = 2
# The orienteering's starting penalty per unit of excess length: the mean prize for an excess of
# this fraction of the mean budget. PyVRP's default start (5e4) sat far above the level its
# penalty manager settles at (about this), so most of a short run searched only feasible routes.
_START_EXCESS = 0.01
_NEIGHBOURS = 50  # PyVRP's default granular neighbourhood size
_MIN_RUN_S = 0.05  # the least time solve_top leaves PyVRP after making the model
_EXACT = 1e-12  # relative: a length or budget this close to an integer count is that integer


def disk_points(center: Sequence[float], radius: float, *, rings: int = 1, per_ring: int = 6):
    """Candidate points of a disk (m): its centre and ``rings`` concentric rings out to its
    edge, ring k (of radius k·radius/rings) with k·per_ring points evenly spaced. A radius of 0
    gives the centre alone. Returns an (m, 2) array."""
    c = np.asarray(center, dtype=float)
    if c.shape != (2,) or not np.all(np.isfinite(c)):
        raise InputError(f"disk centre must be two finite numbers, got {center!r}")
    if not np.isfinite(radius) or radius < 0:
        raise InputError(f"disk radius must be finite and >= 0, got {radius!r}")
    if rings < 1 or per_ring < 1:
        raise InputError(f"rings and per_ring must be >= 1, got {rings}, {per_ring}")
    pts = [c]
    if radius > 0:
        for k in range(1, rings + 1):
            n = k * per_ring
            a = 2 * np.pi * (np.arange(n) + 0.5 * (k % 2)) / n
            pts.extend(c + (radius * k / rings) * np.column_stack([np.cos(a), np.sin(a)]))
    return np.array(pts)


def _points(name: str, value, rows: int | None = None) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim != 2 or a.shape[1] != 2 or len(a) < 1:
        raise InputError(f"{name} must be an (n, 2) array of points, got shape {a.shape}")
    if rows is not None and len(a) != rows:
        raise InputError(f"{name} has {len(a)} points, expected {rows} (one per vehicle)")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} has a NaN or infinite coordinate")
    return a


def _check(groups, prizes, starts, ends, budgets_m):
    """The inputs as arrays (prizes None: none), or InputError naming the bad one."""
    pts = [_points(f"groups[{i}]", g) for i, g in enumerate(groups)]
    w = None
    if prizes is not None:
        w = np.asarray(prizes, dtype=float)
        if w.shape != (len(pts),):
            raise InputError(f"{w.size} prizes for {len(pts)} sensors (groups)")
        if not np.all(np.isfinite(w)) or np.any(w < 0):
            raise InputError("prizes must be finite and >= 0")
    s = _points("starts", starts)
    e = _points("ends", ends, len(s))
    b = np.asarray(budgets_m, dtype=float)
    if b.shape != (len(s),):
        raise InputError(f"{b.size} budgets for {len(s)} vehicles")
    if not np.all(np.isfinite(b)) or np.any(b < 0):
        raise InputError("budgets_m must be finite and >= 0")
    direct = np.linalg.norm(e - s, axis=1)
    if np.any(direct > b):
        v = int(np.argmax(direct > b))
        raise InputError(
            f"vehicle {v} cannot reach its end: {direct[v]:.1f} m direct, budget {b[v]:.1f} m"
        )
    return pts, w, s, e, b


def _check_stop(time_limit_s: float, iterations: int | None) -> None:
    bounded = iterations is not None and time_limit_s == np.inf
    if not (np.isfinite(time_limit_s) or bounded) or not time_limit_s > 0:
        raise InputError(
            f"time_limit_s must be > 0 (inf only with iterations), got {time_limit_s!r}"
        )


def _integer_prizes(w: np.ndarray) -> np.ndarray:
    """Prizes as integers: unchanged when they are small integers (Chao's scores), else scaled
    so that the largest is _PRIZE_RES."""
    if np.all(w == np.round(w)) and w.max(initial=0) <= _PRIZE_RES:
        return w.astype(np.int64)
    top = w.max(initial=0)
    return np.round(w * (_PRIZE_RES / top)).astype(np.int64) if top > 0 else w.astype(np.int64)


class _Penalty(PenaltyParams):
    """PyVRP's penalty parameters with a raised cap and a starting penalty of our own.

    The default cap (1e5 per unit of excess distance) is far below one prize here: a route over
    its budget by a hair would always look better than every feasible one. PyVRP starts at the
    middle of [min, max]; from a raised cap that start would forbid every infeasible step, so
    it starts at ``start`` (None: PyVRP's default start, for the cover, which has no prizes)."""

    start: float | None = None

    def midpoint_penalties(self, data: pyvrp.ProblemData) -> tuple[list[float], float, float]:
        if self.start is None:
            return PenaltyParams().midpoint_penalties(data)
        return [self.start] * data.num_load_dimensions, self.start, self.start


def _neighbours(xy: np.ndarray, owner: np.ndarray) -> dict[pyvrp.Activity, list[pyvrp.Activity]]:
    """PyVRP's granular neighbourhood of clients at ``xy`` (m or any unit), each client's
    ``_NEIGHBOURS`` nearest outside its own group (sensor ``owner``), nearest first, as PyVRP's
    ``compute_neighbours`` makes it here (no time windows; prizes do not enter) but by a k-d
    tree: on 7000 points PyVRP's took 8 s, longer than a short run."""
    n = len(xy)
    size = int(np.bincount(owner).max())
    k = min(n, _NEIGHBOURS + size)
    _, near = cKDTree(xy).query(xy, k=k)
    near = np.asarray(near).reshape(n, k)
    client = [pyvrp.Activity(pyvrp.ActivityType.CLIENT, i) for i in range(n)]
    return {
        client[i]: [client[j] for j in row[owner[row] != owner[i]][:_NEIGHBOURS]]
        for i, row in enumerate(near)
    }


def route_length(start: np.ndarray, points: Sequence[np.ndarray], end: np.ndarray) -> float:
    """Length (m) of the polyline start, points..., end."""
    path = np.vstack([start, *points, end]) if len(points) else np.vstack([start, end])
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


class Model:
    """The PyVRP model of sensors as mutually exclusive groups of candidate points (prize
    ``prizes[i]``) and of vehicle types (``counts[v]`` vehicles from ``s[v]`` to ``e[v]``, each
    route at most ``b[v]`` m), in two forms sharing the distances: ``data``, the team
    orienteering (every group optional and worth its prize, one prize unit outweighing every
    route's length together), and ``cover``, every group required (the least length in all).
    Points no vehicle reaches within its budget are left out (``missing``: the sensors left
    with none)."""

    def __init__(self, pts, prizes, s, e, b, counts) -> None:
        self.s, self.e, self.b, self.counts = s, e, b, np.asarray(counts, np.int64)
        prize_int = _integer_prizes(prizes)
        depot_xy = np.unique(np.vstack([s, e]), axis=0)
        self.start_depot = [int(np.flatnonzero((depot_xy == p).all(axis=1))[0]) for p in s]
        self.end_depot = [int(np.flatnonzero((depot_xy == p).all(axis=1))[0]) for p in e]
        cand = np.vstack(pts)
        owner = np.repeat(np.arange(len(pts)), [len(p) for p in pts])
        # a point no vehicle can visit within its budget is left out of the model
        via = np.linalg.norm(cand[:, None] - s[None], axis=2) + np.linalg.norm(
            cand[:, None] - e[None], axis=2
        )
        keep = (via <= b[None]).any(axis=1)
        self.owner = owner[keep]
        self.missing = np.setdiff1d(np.arange(len(pts)), self.owner)
        self._neighbours: dict[pyvrp.Activity, list[pyvrp.Activity]] | None = None
        self.n_dep = len(depot_xy)
        self.xy = np.vstack([depot_xy, cand[keep]])
        if not keep.any():
            return

        # The finest scale at which (total prize) x (length of all routes) stays below
        # _MAX_COST and the distance penalty (up to the largest prize per unit of excess, so
        # that no excess pays) times an excess (at most every edge of a route) stays in int64.
        top = max(int(prize_int.max()), 1)
        total = max(int(prize_int.sum()), int(self.counts.sum()) + 1)
        per_budget = min(
            _MAX_ROUTE_INT,
            np.sqrt(_SAFE_PRODUCT / (top * self.counts.sum() * (len(self.owner) + 2))),
        )
        room = _MAX_COST / total - 1
        fleet_m = max(float((self.counts * b).sum()), 1e-9)
        self.scale = min(per_budget / max(float(b.max()), 1e-9), room / fleet_m)
        budget_int = self.integer(b)
        dist = cdist(self.xy, self.xy)
        cap = int(budget_int.max()) + 1  # an edge longer than every budget is as good as absent
        for factor in (self.scale, 1 - _EXACT):  # in place: 7000 points make 0.4 GB arrays
            np.multiply(dist, factor, out=dist)
        dist_int = np.empty(dist.shape, np.int64)  # whole numbers up to cap: cast exactly
        np.minimum(np.ceil(dist, out=dist), cap, out=dist_int, casting="unsafe")
        del dist
        np.fill_diagonal(dist_int, 0)
        unit = int((self.counts * budget_int).sum()) + 1  # outweighs every route's length
        self.penalty = _Penalty(max_penalty=float(top * unit))
        paid = prize_int[self.owner]
        if paid.any():
            excess = _START_EXCESS * float(budget_int.mean())
            self.penalty.start = float(paid[paid > 0].mean()) * unit / max(excess, 1.0)

        locations = [pyvrp.Location(x=float(x), y=float(y)) for x, y in self.xy]
        depots = [pyvrp.Depot(location=k) for k in range(self.n_dep)]
        sensors, group_of = np.unique(self.owner, return_inverse=True)
        self._group_of = group_of
        forms = {}
        for required in (False, True):
            groups = [pyvrp.ClientGroup(required=required) for _ in sensors]
            clients = []
            for c, (i, g) in enumerate(zip(self.owner, group_of, strict=True)):
                prize = 0 if required else int(prize_int[i]) * unit
                clients.append(
                    pyvrp.Client(location=self.n_dep + c, prize=prize, required=False, group=int(g))
                )
                groups[g].add_client(c)
            forms[required] = (clients, groups)
        zero = np.zeros_like(dist_int)
        types = self.vehicle_types(b, self.counts)
        self.data = pyvrp.ProblemData(
            locations, forms[False][0], depots, types, [dist_int], [zero], forms[False][1]
        )
        self._cover_form = forms[True]
        self._cover: pyvrp.ProblemData | None = None

    @property
    def cover(self) -> pyvrp.ProblemData:
        """The cover form of ``data`` (made when first asked for: a copy of the distances)."""
        if self._cover is None:
            clients, groups = self._cover_form
            self._cover = self.data.replace(clients=clients, groups=groups)
        return self._cover

    def integer(self, lengths_m: np.ndarray) -> np.ndarray:
        """Lengths (m) in PyVRP's integer units, rounded down (within _EXACT: up)."""
        return np.floor(np.asarray(lengths_m) * self.scale * (1 + _EXACT)).astype(np.int64)

    def vehicle_types(self, limits_m: np.ndarray, counts) -> list[pyvrp.VehicleType]:
        """The vehicle types, ``counts[v]`` of type v, each route at most ``limits_m[v]`` m."""
        return [
            pyvrp.VehicleType(
                num_available=int(counts[v]),
                start_depot=self.start_depot[v],
                end_depot=self.end_depot[v],
                max_distance=int(lim),
            )
            for v, lim in enumerate(self.integer(limits_m))
        ]

    def search(
        self,
        limits_m: np.ndarray,
        counts: Sequence[int],
        *,
        cover: bool,
        time_limit_s: float,
        iterations: int | None,
        seed: int,
        runs: int = 1,
        initial: list[list[list[int]]] | None = None,
    ) -> list[list[list[int]]] | None:
        """The best feasible solution of ``runs`` independent PyVRP runs (most prize, then
        least length, then the earlier run), each with its share of ``time_limit_s`` (its
        set-up counted: the k-th ends by k shares of the time since the call) and of
        ``iterations``, of the team orienteering or (``cover``) the cover, with at most
        ``counts[v]`` routes of type v, each at most ``limits_m[v]`` m (at most the budgets),
        from ``initial`` (as returned); per type its routes' client indices, or None if none
        found is feasible."""
        _check_stop(time_limit_s, iterations)
        t0 = time.perf_counter()
        data = self.cover if cover else self.data
        limits = np.minimum(limits_m, self.b)
        if not (np.array_equal(limits, self.b) and np.array_equal(counts, self.counts)):
            data = data.replace(vehicle_types=self.vehicle_types(limits, counts))
        warm = None
        if initial is not None:
            warm = pyvrp.Solution(
                data, [pyvrp.Route(data, r, v) for v, rs in enumerate(initial) for r in rs if r]
            )
        found = []
        for run in range(runs):
            deadline = t0 + time_limit_s * (run + 1) / runs
            share = None if iterations is None else max(iterations // runs, 1)
            sol = self._run(data, cover, deadline, share, seed * runs + run, warm)
            if sol.is_feasible():
                found.append((sol.prizes(), -sol.distance(), -run, sol))
        if not found:
            return None
        routes: list[list[list[int]]] = [[] for _ in self.s]
        for r in max(found, key=lambda f: f[:3])[3].routes():
            routes[r.vehicle_type()].append([a.idx for a in r if a.is_client()])
        return routes

    def _run(
        self, data, cover: bool, deadline: float, iterations: int | None, seed: int, warm
    ) -> pyvrp.Solution:
        """The best solution of one PyVRP run as ``pyvrp.solve`` makes it, stopped at the
        ``deadline`` (``time.perf_counter`` seconds; inf: none) or after ``iterations``, the
        granular neighbourhood (``_neighbours``) computed once (it depends on neither the form
        nor the vehicle types)."""
        params = SolveParams(penalty=self.penalty)
        if self._neighbours is None:
            self._neighbours = _neighbours(self.xy[self.n_dep :], self._group_of)
        rng = pyvrp.RandomNumberGenerator(seed=seed)
        perturb = PerturbationManager(params.perturbation)
        ls = LocalSearch(data, rng, self._neighbours, perturb)
        for op in params.operators:
            if op.supports(data):
                ls.add_operator(op(data))
        start = PenaltyParams() if cover else params.penalty
        pm = pyvrp.PenaltyManager(start.midpoint_penalties(data), params.penalty)
        if warm is None:  # as pyvrp.solve: a random start, improved
            warm = ls(
                pyvrp.Solution.make_random(data, rng), pm.max_cost_evaluator(), exhaustive=True
            )
        stops = [] if deadline == np.inf else [MaxRuntime(max(deadline - time.perf_counter(), 0))]
        if iterations is not None:
            stops.append(MaxIterations(iterations))
        stop = stops[0] if len(stops) == 1 else MultipleCriteria(stops)
        return pyvrp.IteratedLocalSearch(data, pm, ls, warm, params.ils).run(stop, False).best

    def visits(self, clients: list[int], v: int, limit_m: float) -> Route:
        """The visits (sensor, point) of a route of type v by ``clients``, checked in floating
        point to be at most ``limit_m`` m long."""
        route = [(int(self.owner[c]), self.xy[self.n_dep + c].copy()) for c in clients]
        length = route_length(self.s[v], [p for _, p in route], self.e[v])
        if length > limit_m * (1 + _LENGTH_RTOL):
            raise PlannerBugError(f"vehicle {v}: route {length:.6f} m over its {limit_m:.6f} m")
        return route


def solve_top(
    groups: Sequence[np.ndarray],
    prizes: Sequence[float],
    starts: np.ndarray,
    ends: np.ndarray,
    budgets_m: Sequence[float],
    *,
    time_limit_s: float,
    seed: int = 0,
    iterations: int | None = None,
) -> list[Route]:
    """Team orienteering with neighbourhoods: per vehicle, the ordered visits (sensor index,
    chosen point) of routes from ``starts[v]`` to ``ends[v]`` no longer than ``budgets_m[v]``
    (m), each sensor visited at most once in all, maximising the total prize.

    ``groups[i]`` is an (m_i, 2) array of sensor i's candidate points (m). The search (one PyVRP
    run) stops after ``iterations`` PyVRP iterations or ``time_limit_s`` seconds in all (the
    model's making included), whichever comes first; with the iteration count binding, the
    answer depends only on the inputs and ``seed``.
    """
    t0 = time.perf_counter()
    pts, w, s, e, b = _check(groups, prizes, starts, ends, budgets_m)
    _check_stop(time_limit_s, iterations)
    ones = np.ones(len(s), np.int64)
    model = Model(pts, w, s, e, b, ones)
    routes: list[list[int]] = [[] for _ in range(len(s))]
    if len(model.owner):
        # the model's making counts against the time limit (on 7000 points, seconds)
        left = max(time_limit_s - (time.perf_counter() - t0), _MIN_RUN_S)
        stop = {"time_limit_s": left, "iterations": iterations, "seed": seed}
        found = model.search(b, ones, cover=False, **stop)
        if found is not None:
            routes = [r[0] if r else [] for r in found]
    return [model.visits(r, v, b[v]) for v, r in enumerate(routes)]


def model(
    groups: Sequence[np.ndarray],
    starts: np.ndarray,
    ends: np.ndarray,
    budgets_m: Sequence[float],
    counts: Sequence[int],
) -> Model:
    """The model (``Model``) of every sensor worth 1, at one of its ``groups[i]`` points (m),
    for ``counts[v]`` vehicles of type v from ``starts[v]`` to ``ends[v]``, each route at most
    ``budgets_m[v]`` m. InfeasibleError naming a sensor none of whose points any vehicle
    reaches."""
    pts, _, s, e, b = _check(groups, None, starts, ends, budgets_m)
    c = np.asarray(counts)
    if c.shape != (len(s),) or np.any(c < 1) or not np.all(c == np.round(c)):
        raise InputError(f"counts must be one whole number >= 1 per vehicle type, got {counts!r}")
    found = Model(pts, np.ones(len(pts)), s, e, b, c.astype(np.int64))
    if len(found.missing):
        raise InfeasibleError(
            f"sensor {int(found.missing[0])}: no vehicle reaches any of its points within "
            "its budget"
        )
    return found
