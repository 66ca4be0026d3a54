"""Mission: the MAVLink mission items built from a Plan and a VehicleProfile.

Coordinates in items are WGS84 degrees (``lat_deg``/``lon_deg``) and metres (``alt_m``, relative
to home in frame GLOBAL_RELATIVE_ALT); on the wire MAVLink carries degrees·1e7 as integers, which
``MissionItem.x_int``/``y_int`` give.

Home is the plan's start point q0 (where the vehicle is armed), at the origin's altitude above
mean sea level: the terrain is taken as flat, so "H above home" is H above the ground everywhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, get_args

import numpy as np

from mavplan import geometry, takeoff
from mavplan.airspeeds import AIRSPEED_STEP_M_S
from mavplan.airspeeds import schedule as air_schedule
from mavplan.atmosphere import eas2tas, isa
from mavplan.errors import InputError
from mavplan.items import (
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_LOITER_UNLIM,
    MAV_CMD_NAV_RETURN_TO_LAUNCH,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL,
    MAV_FRAME_GLOBAL_RELATIVE_ALT,
    MAV_FRAME_MISSION,
    EndAction,
    Firmware,
    MissionItem,
    VehicleKind,
)
from mavplan.wind import CALM, Wind

if TYPE_CHECKING:
    from mavplan.geodesy import LocalFrame
    from mavplan.planning.result import Plan


SPEED_TYPE_AIRSPEED = 0  # DO_CHANGE_SPEED param1
SPEED_TYPE_GROUND = 1
PX4_TKO_PITCH_DEG = 10.0
"""PX4's fixed-wing climb-out pitch, FW_TKO_PITCH_MIN's default: PX4 keeps no NAV_TAKEOFF
pitch (param1), so a PX4 climb-out is planned at this one."""
LEVEL_OFF_S = 15.0
"""A fixed wing's home is also this many seconds at V_max back from q0, beyond its climb: room
for its ground roll and its level-off. The real plane-jet (ArduPlane SITL, 50 m/s, H 100 m)
rolls about 130 m, climbs at 55-56 m/s, overshoots H by 15 m and trades that height for speed,
52-52.5 m/s, for some 10 s more: stood 550 m back it passed q0 still at it (the legs' top 52.5
m/s against a cap of 52.5), stood 1100 m back it passed q0 level (51.3-51.6 m/s)."""
FIXED_WING_MIN_LEG_M = 30.0
"""A fixed wing's mission leaves out points closer than this to the one before: ArduPlane
(plane-jet at 50 m/s) flew a full loop back at several of the 1-6 m legs that a Dubins path's
slivers of turn leave at its pose points, and none with every leg 30 m or longer."""
LANDING_GLIDE_SLOPE_DEG = 4.0
"""A fixed wing lands this far beyond qF along its end heading, gliding down from H at this
slope: PX4 refuses a steeper approach than FW_LND_ANG (5° by default: "Mission rejected: the
landing glide slope is steeper than the vehicle setting"), and ArduPlane glides the same line."""
FENCE_MARGIN_M = 200.0
"""The geofence is the bounding box of the area and the path, grown by this much (plus the loiter
radius for a fixed-wing loiter at the end), so turns and overshoot stay inside it."""


@dataclass(frozen=True)
class VehicleProfile:
    """What will fly the mission: firmware, airframe, end action and acceptance radius (m).

    ``takeoff_pitch_deg`` is ArduPlane's climb-out pitch (NAV_TAKEOFF param1); PX4 keeps no
    take-off pitch and climbs at its own (PX4_TKO_PITCH_DEG), so its missions carry none;
    ``loiter_radius_m`` the fixed-wing loiter circle at the end (NAV_LOITER_UNLIM
    param3). Multirotors ignore both and get 0.
    """

    firmware: Firmware = "px4"
    vehicle: VehicleKind = "multirotor"
    end_action: EndAction = "land"
    acceptance_radius_m: float = 5.0
    takeoff_pitch_deg: float = 15.0
    loiter_radius_m: float = 80.0

    def __post_init__(self) -> None:
        for name, kind in (("firmware", Firmware), ("vehicle", VehicleKind)):
            if getattr(self, name) not in get_args(kind):
                raise InputError(
                    f"{name} must be one of {', '.join(get_args(kind))}, "
                    f"got {getattr(self, name)!r}"
                )
        if self.end_action not in get_args(EndAction):
            raise InputError(
                f"end_action must be one of {', '.join(get_args(EndAction))}, "
                f"got {self.end_action!r}"
            )
        for name, lo, hi in (
            ("acceptance_radius_m", 0.0, 1e4),
            ("takeoff_pitch_deg", 0.0, 45.0),
            ("loiter_radius_m", 0.0, 1e4),
        ):
            v = getattr(self, name)
            ok = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            if not ok or not lo < v <= hi:
                raise InputError(f"{name} must be a number in ({lo:g}, {hi:g}], got {v!r}")


@dataclass(frozen=True)
class Mission:
    """An ordered list of mission items plus what is needed to write and fly them."""

    items: tuple[MissionItem, ...]
    profile: VehicleProfile = field(default_factory=VehicleProfile)
    home_lat_deg: float = 0.0
    home_lon_deg: float = 0.0
    home_alt_m: float = 0.0
    cruise_speed_m_s: float = 0.0
    geofence: tuple[tuple[float, float], ...] = ()
    """Inclusion polygon around the area, (lat_deg, lon_deg) vertices."""
    name: str = "mission"
    wind: Wind = CALM
    """The wind the plan was made for (its airspeed items, on a fixed wing, are flown in it)."""
    air_tas_per_eas: float | None = None
    """True over equivalent airspeed of the air its airspeed items are given for (``for_air``);
    None: the standard atmosphere's at its altitude, as ``build`` writes them."""

    @property
    def start_heading_deg(self) -> float | None:
        """The mission's heading, compass degrees (0 north, clockwise) in [0, 360): the
        direction from home to its first waypoint (None without one away from home), which every
        mission file holds. Stand the vehicle in it (SITL and ``mavplan sim``: the fourth field
        of ``--home``): a fixed wing climbs out in the heading it stands in (ArduPlane holds its
        ground course; so does the built-in vehicle), and a turn-aware one's home is behind q0
        along the start heading (``build``), so that it climbs out through q0."""
        from mavplan.geodesy import WGS84

        for it in self.items:
            if it.command != MAV_CMD_NAV_WAYPOINT or it.frame == MAV_FRAME_GLOBAL:
                continue
            azimuth, _, dist = WGS84.inv(
                self.home_lon_deg, self.home_lat_deg, it.lon_deg, it.lat_deg
            )
            if dist >= MIN_SPACING_M:
                heading = azimuth % 360.0
                return 0.0 if heading >= 360.0 else heading
        return None

    @property
    def altitude_m(self) -> float:
        """The mission's flight altitude above home (its take-off altitude), metres."""
        for it in self.items:
            if it.command == MAV_CMD_NAV_TAKEOFF:
                return it.alt_m
        return max(it.alt_m for it in self.items if it.frame == MAV_FRAME_GLOBAL_RELATIVE_ALT)

    @property
    def tas_per_eas(self) -> float:
        """True over equivalent airspeed of the air the airspeed items are given for (the
        autopilots take equivalent airspeed): ``air_tas_per_eas``, or that of the standard
        atmosphere at ``altitude_m`` above home."""
        if self.air_tas_per_eas is not None:
            return self.air_tas_per_eas
        return standard_tas_per_eas(self.home_alt_m, self.altitude_m)

    @property
    def airspeeds_m_s(self) -> tuple[float, ...]:
        """True airspeeds (m/s) its airspeed items (DO_CHANGE_SPEED, speed type AIRSPEED) ask for,
        in order; empty for a mission that sets only a ground speed."""
        k = self.tas_per_eas
        return tuple(it.param2 * k for it in self.items if _is_airspeed_item(it))

    def for_air(self, tas_per_eas: float) -> Mission:
        """The mission with its airspeed items as equivalent airspeeds for air of ``tas_per_eas``
        (a vehicle's own, from its barometer) instead of the standard atmosphere's."""
        scale = self.tas_per_eas / tas_per_eas
        items = tuple(
            replace(it, param2=it.param2 * scale) if _is_airspeed_item(it) else it
            for it in self.items
        )
        return replace(self, items=items, air_tas_per_eas=tas_per_eas)

    @property
    def path_items(self) -> tuple[MissionItem, ...]:
        """The items that are vertices of the flown polyline, in order: those with a position,
        without ArduPilot's home item (where the vehicle stands, not a leg) and without an item
        at the same place as the one before (the landing or loiter at the end point)."""
        out: list[MissionItem] = []
        for it in self.items:
            if not it.has_position or it.frame == MAV_FRAME_GLOBAL:
                continue
            if out and (out[-1].lat_deg, out[-1].lon_deg) == (it.lat_deg, it.lon_deg):
                continue
            out.append(it)
        return tuple(out)

    @property
    def path_deg(self) -> np.ndarray:
        """(lat_deg, lon_deg) of the flown polyline's vertices (``path_items``), shape (M, 2)."""
        return np.array([(it.lat_deg, it.lon_deg) for it in self.path_items], float).reshape(-1, 2)


def standard_tas_per_eas(home_alt_m: float, altitude_m: float) -> float:
    """True over equivalent airspeed ``altitude_m`` metres above a home ``home_alt_m`` m above
    mean sea level, in the standard atmosphere."""
    return eas2tas(*isa(home_alt_m), altitude_m)


def _is_airspeed_item(it: MissionItem) -> bool:
    return (
        it.command == MAV_CMD_DO_CHANGE_SPEED and it.param1 == SPEED_TYPE_AIRSPEED and it.param2 > 0
    )


def climb_out_m(
    profile: VehicleProfile, altitude_m: float, v_max_m_s: float, tailwind_m_s: float = 0.0
) -> float:
    """How far behind q0 a fixed wing takes off (m): its climb to ``altitude_m`` at its take-off
    pitch (PX4: PX4_TKO_PITCH_DEG), then LEVEL_OFF_S at ``v_max_m_s``, through the air; a
    tailwind along the climb-out (m/s) carries it that much farther over the ground (real
    plane-jet SITL in 10.5-15 m/s of tailwind, stood back by the still-air distance, reached q0
    still trading its 33 m overshoot of H for speed, 1.07-1.29 V_max on the first leg). A
    headwind leaves the still-air distance: more room costs nothing."""
    pitch = profile.takeoff_pitch_deg if profile.firmware == "ardupilot" else PX4_TKO_PITCH_DEG
    air_m = altitude_m / math.tan(math.radians(pitch)) + LEVEL_OFF_S * v_max_m_s
    return air_m * max(1.0, (v_max_m_s + tailwind_m_s) / v_max_m_s)


def build(
    plan: Plan, profile: VehicleProfile | None = None, frame: LocalFrame | None = None
) -> Mission:
    """Turn a refereed Plan into MAVLink items, in order: (ArduPilot only) home as seq 0,
    NAV_TAKEOFF to H at the start, DO_CHANGE_SPEED to V_max ground speed, one pass-through
    NAV_WAYPOINT per inner vertex of the path (for greedy: each visited sensor's waypoint, in
    visiting order; for a plan with a turn radius: the points of ``path_points``), the end
    point, then the end action. ``frame`` defaults to the scenario's own LocalFrame.

    A fixed wing flying a plan with poses takes off behind q0: home is ``climb_out_m`` back
    from q0 against the start heading (its climb, then room to level off), so that the
    climb-out along that heading arrives at q0 on the start pose, level at H and V_max, where
    the plan begins, and flies on to the next point; stand the vehicle in the mission's heading
    (``Mission.start_heading_deg``): a fixed wing climbs out in the heading it stands in. In a
    wind of more than ``takeoff.WIND_LIMIT_FRACTION`` of V_max that is not on its nose it
    takes off into the wind instead and turns onto q0's pose (``takeoff.upwind``,
    ``takeoff.upwind_join``: its points, then q0, are waypoints before the plan's). Its
    waypoints' param2 is where each turn starts (``turn_start_m``).
    Otherwise home is q0 and param2 the profile's acceptance radius.

    A fixed wing in a wind (``scenario.wind`` not calm) gets airspeeds instead of the ground
    speed: after the take-off and after each waypoint, a DO_CHANGE_SPEED of speed type AIRSPEED
    with the airspeed the schedule sets on the next leg (``airspeeds.schedule``: below V_max
    by TECS's tracking error, a slower one set early enough for the airframe's rate
    ``uav.airspeed_decel_m_s2``, a faster one once the turn onto it is flown), where it differs
    from the one set by more than AIRSPEED_STEP_M_S, as an
    equivalent airspeed in the standard atmosphere at H (``Mission.tas_per_eas``;
    ``Mission.for_air`` converts them for a vehicle's own air): both autopilots fly it as their
    airspeed setpoint (ArduPlane's new_airspeed_cm, taken only within
    AIRSPEED_MIN..AIRSPEED_MAX; PX4's cruising speed, clamped to FW_AIRSPD_MIN..FW_AIRSPD_MAX),
    and then its ground speed is the plan's on every leg. There is no ground-speed item then:
    ArduPlane takes that as MIN_GROUNDSPEED, a floor that raises its airspeed target in whole
    m/s and lowers it only after 1.2 m/s (calc_airspeed_errors), which in still air drove plane-
    jet from its 47.2 m/s cruise to its 48 m/s maximum (vehicle/speed.py) and after an upwind
    leg would keep the next downwind one up to 1 m/s over the plan; PX4 reads any
    DO_CHANGE_SPEED's speed as an airspeed. A multirotor keeps its ground-speed cap in wind (it
    flies slower only where its airspeed limit holds it back, which the plan already counts)."""
    profile = profile or VehicleProfile()
    sc = plan.scenario
    frame = frame or sc.frame()
    alt = sc.uav.altitude_m
    if not alt > 0:
        raise InputError(f"uav.altitude_m must be > 0 m above home, got {alt!r}")
    fixed_wing = profile.vehicle == "fixedwing"
    pts, labels = fixed_wing_path(plan) if fixed_wing else path_points(plan)
    heading = None if plan.poses is None else float(plan.poses[0, 2])
    wind = sc.wind.velocity_m_s
    v_max = sc.uav.v_max_m_s
    if fixed_wing and heading is not None and takeoff.upwind(heading, wind, v_max):
        # into the wind, then round onto q0's pose: still air's climb-out is room to spare
        xmin, ymin, xmax, ymax = sc.area_m
        (home, s, _), arc = takeoff.upwind_join(
            pts[0], heading, wind, climb_out_m(profile, alt, v_max),
            takeoff.APPROACH_S * v_max, plan.turn_radius_m,
            np.array([0.5 * (xmin + xmax), 0.5 * (ymin + ymax)]),
        )  # fmt: skip
        join = np.vstack([home, s, *_arc_points(arc, _chord_deviation_m(plan))])
        pts, labels = np.vstack([join, pts]), (None,) * len(join) + tuple(labels)
    elif fixed_wing and heading is not None:  # climb out along the start pose, to arrive on it
        along = np.array([math.cos(heading), math.sin(heading)])
        back = climb_out_m(profile, alt, v_max, float(wind @ along))
        start = pts[0] - back * along
        # q0 becomes the take-off's start, not a waypoint: the climb-out runs through it, and
        # a plane whose climb ends past it would turn back for it
        pts[0], labels = start, (None, *labels[1:])
    airspeeds = None
    if fixed_wing and not sc.wind.calm:
        pts, labels, airspeeds = air_schedule(plan, pts, labels, FIXED_WING_MIN_LEG_M)
    lat, lon = frame.to_geodetic(pts[:, 0], pts[:, 1])
    lat, lon = lat.tolist(), lon.tolist()
    # PX4 reads a NaN yaw as "keep heading along the track"; ArduPilot ignores param4 here.
    yaw = math.nan if profile.firmware == "px4" else 0.0
    rel = MAV_FRAME_GLOBAL_RELATIVE_ALT

    items: list[MissionItem] = []

    def add(frame: int, command: int, **fields) -> None:
        items.append(
            MissionItem(
                seq=len(items), frame=frame, command=command, current=int(not items), **fields
            )
        )

    if profile.firmware == "ardupilot":
        add(
            MAV_FRAME_GLOBAL,
            MAV_CMD_NAV_WAYPOINT,
            lat_deg=lat[0],
            lon_deg=lon[0],
            alt_m=sc.origin.alt_m,
        )
    # PX4 keeps no take-off pitch (px4_stored_form): a PX4 climb-out carries none
    ardupilot_fw = fixed_wing and profile.firmware == "ardupilot"
    pitch = profile.takeoff_pitch_deg if ardupilot_fw else 0.0
    add(
        rel,
        MAV_CMD_NAV_TAKEOFF,
        param1=pitch,
        param4=yaw,
        lat_deg=lat[0],
        lon_deg=lon[0],
        alt_m=alt,
        sensor_id=labels[0],
    )
    tas_per_eas = standard_tas_per_eas(sc.origin.alt_m, alt)  # the Mission's
    flown = math.nan

    def set_airspeed(k: int) -> None:
        nonlocal flown
        if not abs(airspeeds[k] - flown) <= AIRSPEED_STEP_M_S:
            flown = float(airspeeds[k])
            add(
                MAV_FRAME_MISSION,
                MAV_CMD_DO_CHANGE_SPEED,
                param1=float(SPEED_TYPE_AIRSPEED),
                param2=round(flown / tas_per_eas, 2),
                param3=-1.0,
            )

    if airspeeds is None:
        add(
            MAV_FRAME_MISSION,
            MAV_CMD_DO_CHANGE_SPEED,
            param1=float(SPEED_TYPE_GROUND),
            param2=sc.uav.v_max_m_s,
            param3=-1.0,
        )
    else:
        set_airspeed(0)
    accept = np.full(len(pts), profile.acceptance_radius_m)
    if fixed_wing and heading is not None:
        accept[1:-1] = np.maximum(accept[1:-1], turn_start_m(pts, plan.turn_radius_m))
    for k in [*range(1, len(pts) - 1), len(pts) - 1]:
        add(
            rel,
            MAV_CMD_NAV_WAYPOINT,
            param2=float(accept[k]),
            param4=yaw,
            lat_deg=lat[k],
            lon_deg=lon[k],
            alt_m=alt,
            sensor_id=labels[k],
        )
        if airspeeds is not None and k < len(pts) - 1:
            set_airspeed(k)  # both autopilots run a DO item once the waypoint before it is reached
    end = {"lat_deg": lat[-1], "lon_deg": lon[-1]}
    touchdown = pts[-1:]
    if profile.end_action == "land" and fixed_wing:
        touchdown = _touchdown(plan, pts, alt)
        tlat, tlon = frame.to_geodetic(touchdown[:, 0], touchdown[:, 1])
        end = {"lat_deg": float(tlat[0]), "lon_deg": float(tlon[0])}
    if profile.end_action == "land":
        add(rel, MAV_CMD_NAV_LAND, param4=yaw, alt_m=0.0, **end)
    elif profile.end_action == "rtl":
        add(MAV_FRAME_MISSION, MAV_CMD_NAV_RETURN_TO_LAUNCH)
    else:
        radius = profile.loiter_radius_m if fixed_wing else 0.0
        add(rel, MAV_CMD_NAV_LOITER_UNLIM, param3=radius, param4=yaw, alt_m=alt, **end)
    return Mission(
        items=tuple(items),
        profile=profile,
        home_lat_deg=lat[0],
        home_lon_deg=lon[0],
        home_alt_m=sc.origin.alt_m,
        cruise_speed_m_s=sc.uav.v_max_m_s,
        geofence=_fence(np.vstack([pts, touchdown]), plan, profile, frame),
        name=sc.name,
        wind=sc.wind,
    )


def fixed_wing_path(plan: Plan) -> tuple[np.ndarray, tuple[str | None, ...]]:
    """``path_points`` without vertices closer than FIXED_WING_MIN_LEG_M to the one before:
    the legs a fixed wing's mission flies from q0 to qF."""
    return _spaced(*path_points(plan), FIXED_WING_MIN_LEG_M)


def _spaced(
    pts: np.ndarray, labels: tuple[str | None, ...], min_m: float
) -> tuple[np.ndarray, tuple[str | None, ...]]:
    """The polyline without inner vertices closer than ``min_m`` to the vertex kept before them;
    of such a pair a sensor's vertex is kept over an unlabelled one. The ends stay."""
    keep = [0]
    for k in range(1, len(pts) - 1):
        if np.hypot(*(pts[k] - pts[keep[-1]])) >= min_m:
            keep.append(k)
        elif labels[k] is not None and labels[keep[-1]] is None and keep[-1] != 0:
            keep[-1] = k
    last = len(pts) - 1
    near_end = np.hypot(*(pts[last] - pts[keep[-1]])) < min_m
    if len(keep) > 1 and labels[keep[-1]] is None and near_end:
        keep.pop()
    keep.append(last)
    return pts[keep], tuple(labels[k] for k in keep)


def _touchdown(plan: Plan, pts: np.ndarray, alt_m: float) -> np.ndarray:
    """Where a fixed wing lands: beyond qF along the end heading (the last pose's, or the last
    leg's), far enough for a LANDING_GLIDE_SLOPE_DEG glide from ``alt_m``; shape (1, 2)."""
    if plan.poses is not None:
        h = float(plan.poses[-1, 2])
    else:
        h = math.atan2(pts[-1, 1] - pts[-2, 1], pts[-1, 0] - pts[-2, 0]) if len(pts) > 1 else 0.0
    run = alt_m / math.tan(math.radians(LANDING_GLIDE_SLOPE_DEG))
    return pts[-1:] + run * np.array([[math.cos(h), math.sin(h)]])


MAX_PASS_RADIUS_M = 255.0
"""ArduPilot keeps a waypoint's acceptance radius (param2) in a byte of whole metres."""


def turn_start_m(pts: np.ndarray, radius_m: float) -> np.ndarray:
    """For each inner vertex of the polyline ``pts`` (M, 2), how far before it a turn of
    ``radius_m`` onto the next leg starts: r·tan(α/2) for a turn of α, in whole metres, at most
    MAX_PASS_RADIUS_M. Given as the fixed wing's acceptance radius (param2), it switches legs
    where the turn starts (ArduPlane accepts a waypoint at its param2; PX4 at least there)."""
    legs = np.diff(pts, axis=0)
    heading = np.arctan2(legs[:, 1], legs[:, 0])
    turn = np.abs((np.diff(heading) + np.pi) % (2 * np.pi) - np.pi)
    return np.minimum(np.round(radius_m * np.tan(turn / 2)), MAX_PASS_RADIUS_M)


def compass_deg(heading_rad: float) -> float:
    """A heading in radians from east towards north as compass degrees (0 north, clockwise),
    in [0, 360)."""
    return (90.0 - math.degrees(heading_rad)) % 360.0


DEFAULT_CHORD_DEVIATION_M = 2.0
"""How far a chord between mission points may cut inside an arc of the curve when the plan has
no margin of its own (``stats["margin_m"]``), metres."""


MIN_SPACING_M = 1.0
"""Mission points of a curve closer than this to the one before are left out (the end stays)."""


def arc_step_rad(radius_m: float, deviation_m: float) -> float:
    """Largest turn between points on an arc of ``radius_m`` whose chord stays within
    ``deviation_m`` of it (sagitta r·(1 − cos(Δθ/2)) <= deviation), at most 90°."""
    if deviation_m >= radius_m:
        return math.pi / 2
    return min(math.pi / 2, 2.0 * math.acos(1.0 - deviation_m / radius_m))


def _chord_deviation_m(plan: Plan) -> float:
    """How far the mission's chords may leave the plan's arcs: half its margin."""
    return 0.5 * plan.stats.get("margin_m", 0.0) or DEFAULT_CHORD_DEVIATION_M


def _arc_points(arc: geometry.Arc, deviation_m: float) -> list[tuple[float, float]]:
    """Points along ``arc`` after its start, to its end, at most ``arc_step_rad`` apart."""
    n = max(1, math.ceil(abs(arc.sweep) / arc_step_rad(arc.radius, deviation_m) - 1e-9))
    return [arc.point(arc.start_angle + arc.sweep * k / n) for k in range(1, n + 1)]


def path_points(plan: Plan) -> tuple[np.ndarray, tuple[str | None, ...]]:
    """The path the mission flies, as (M, 2) ENU metres from q0 to qF and the sensor each point
    was placed for (None for the others). A polyline plan (turn radius 0): its waypoints as they
    are. A plan with a turn radius: the ends of every line of its curve and points along every
    arc at most ``arc_step_rad`` apart, so that the chords between them leave the exact arc by
    no more than half the plan's margin, the other half being the vehicle's to track them
    (``DEFAULT_CHORD_DEVIATION_M`` without a margin); the curve's pose points keep their
    sensor labels."""
    curve = plan.curve
    if not curve:
        return np.asarray(plan.waypoints_m, float).reshape(-1, 2), plan.waypoint_sensors
    deviation = _chord_deviation_m(plan)
    pts = [curve[0].start]
    for seg in curve:
        if isinstance(seg, geometry.Line):
            pts.append(seg.end)
            continue
        pts.extend(_arc_points(seg, deviation))
    xy = np.asarray(pts, float)
    xy[0], xy[-1] = plan.scenario.start, plan.scenario.end  # exactly, not as the pieces sum up
    labels: list[str | None] = [None] * len(xy)
    for wp, sid in zip(plan.waypoints_m, plan.waypoint_sensors, strict=True):
        if sid is not None:  # a pose point: it is a junction of the curve's pieces
            labels[int(np.argmin(np.hypot(*(xy - wp).T)))] = sid
    # a piece shorter than a metre (a Dubins word's sliver of a turn) adds no point
    return _spaced(xy, tuple(labels), MIN_SPACING_M)


def _fence(pts: np.ndarray, plan: Plan, profile: VehicleProfile, frame: LocalFrame) -> tuple:
    xmin, ymin, xmax, ymax = plan.scenario.area_m
    lo = np.minimum([xmin, ymin], pts.min(axis=0))
    hi = np.maximum([xmax, ymax], pts.max(axis=0))
    grow = FENCE_MARGIN_M + (
        profile.loiter_radius_m
        if profile.vehicle == "fixedwing" and profile.end_action == "loiter"
        else 0.0
    )
    lo, hi = lo - grow, hi + grow
    x = np.array([lo[0], hi[0], hi[0], lo[0]])
    y = np.array([lo[1], lo[1], hi[1], hi[1]])
    lat, lon = frame.to_geodetic(x, y)
    return tuple((float(a), float(b)) for a, b in zip(lat, lon, strict=True))
