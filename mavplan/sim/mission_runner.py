"""The built-in vehicle's mission engine: the uploaded items, which one is current, running
them as tasks (DO items on the way, as each firmware does), and PX4's feasibility check.

It flies through the flight controller it belongs to: it gives it tasks and texts, and the
controller hands it each finished mission task (:meth:`MissionRunner.task_done`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from mavplan.cornering import Cornering
from mavplan.items import (
    MAV_CMD_DO_CHANGE_SPEED,
    MAV_CMD_DO_JUMP,
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_LOITER_TIME,
    MAV_CMD_NAV_LOITER_UNLIM,
    MAV_CMD_NAV_RETURN_TO_LAUNCH,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
)
from mavplan.sim import dynamics as dyn
from mavplan.sim.autopilots import MAV_RESULT_ACCEPTED, MAV_RESULT_FAILED, Limits, Mode
from mavplan.sim.tasks import NavItem, Task, goto_task, hold_task, land_task, takeoff_task

if TYPE_CHECKING:
    from mavplan.sim.autopilots import Flavour
    from mavplan.sim.flight import FlightController
    from mavplan.sim.params import ParamStore

NAV_COMMANDS = frozenset(
    {
        MAV_CMD_NAV_WAYPOINT,
        MAV_CMD_NAV_LOITER_UNLIM,
        MAV_CMD_NAV_LOITER_TIME,
        MAV_CMD_NAV_RETURN_TO_LAUNCH,
        MAV_CMD_NAV_LAND,
        MAV_CMD_NAV_TAKEOFF,
    }
)
DO_COMMANDS = frozenset({MAV_CMD_DO_CHANGE_SPEED, MAV_CMD_DO_JUMP})

MISSION_STATE_NO_MISSION = 1
MISSION_STATE_NOT_STARTED = 2
MISSION_STATE_ACTIVE = 3
MISSION_STATE_PAUSED = 4
MISSION_STATE_COMPLETE = 5

MIN_RADIUS_M = 0.05
_WAITS_AT = (MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LOITER_TIME)
"""Items that hold at their position for param1 seconds once reached."""


@dataclass
class _Mission:
    items: list[NavItem] = field(default_factory=list)
    current: int = 0
    state: int = MISSION_STATE_NO_MISSION
    jumps: dict[int, int] = field(default_factory=dict)
    stage: str = ""  # "" | takeoff-first | nav | land-approach | hold | done
    checked: bool = False
    refusal: str | None = None
    """PX4's feasibility verdict (``px4_refusal``), made once the mission can be checked."""


class MissionRunner:
    """The mission of flight controller ``fc``: its items, current item, state and progress."""

    def __init__(self, fc: FlightController) -> None:
        self.fc = fc
        self.f = fc.f
        self.m = _Mission()

    # ================================================================= state
    @property
    def items(self) -> list[NavItem]:
        return self.m.items

    @property
    def current(self) -> int:
        return self.m.current

    @property
    def state(self) -> int:
        """MISSION_STATE: 1 none, 2 not started, 3 active, 4 paused, 5 complete."""
        return self.m.state

    @property
    def refusal(self) -> str | None:
        """Why PX4 refuses to fly this mission, or None."""
        return self.m.refusal

    @property
    def running(self) -> bool:
        """Between the start of an item and the end of the mission."""
        return self.m.stage not in ("", "done")

    def _set_current(self, seq: int) -> None:
        if seq != self.m.current:
            self.m.current = seq
            self.fc.events.append(("current", seq))

    def check(self) -> None:
        """PX4's feasibility check of a new mission, as soon as it has a position to check from
        (a parameter changed later does not check it again)."""
        if not self.m.checked and self.fc.ready:
            self.m.checked, self.m.refusal = True, px4_refusal(self.f, self.fc.p, self.m.items)

    def pause(self) -> None:
        """The mode changes away from a running mission."""
        if self.m.state == MISSION_STATE_ACTIVE:
            self.m.state = MISSION_STATE_PAUSED

    def rewind(self) -> None:
        """ArduCopter resets its mission on disarming (before its LAND item completes):
        MISSION_CURRENT then shows the first item, still active."""
        if self.m.state in (MISSION_STATE_ACTIVE, MISSION_STATE_COMPLETE):
            self.m.jumps.clear()
            self.m.stage = ""
            self.m.state = MISSION_STATE_ACTIVE
            self._set_current(self._first_seq())

    # ================================================================= commands
    def start(self, first: int = 0) -> tuple[int, str | None]:
        """MAV_CMD_MISSION_START: AUTO now, and on ArduCopter the go-ahead to leave the ground."""
        fc = self.fc
        if not self.nav_indices():
            return MAV_RESULT_FAILED, "no mission"
        if first > 0:
            self.set_current(first)
        if fc.mode is not Mode.MISSION:
            result, why = fc.set_mode(Mode.MISSION)
            if result != MAV_RESULT_ACCEPTED:
                return result, why
        if fc.armed:
            fc.auto_armed = True
            if self.m.state == MISSION_STATE_COMPLETE:
                self.restart()
            elif fc.task is None:
                self.resume()
        return MAV_RESULT_ACCEPTED, None

    def set_current(self, seq: int) -> bool:
        """MISSION_SET_CURRENT / DO_SET_MISSION_CURRENT; False if ``seq`` is out of range."""
        fc = self.fc
        if not 0 <= seq < len(self.m.items):
            return False
        if self.f.mission_home_at_seq0 and seq == 0 and len(self.m.items) > 1:
            seq = 1
        self._set_current(seq)
        if self.m.state == MISSION_STATE_COMPLETE:
            self.m.state = MISSION_STATE_NOT_STARTED
        if fc.mode is Mode.MISSION and fc.armed and not fc.s.on_ground:
            self._advance(start=True)
        return True

    def load(self, items: list[NavItem]) -> None:
        """A new mission was uploaded complete and valid: it starts over from its first item.
        PX4 checks it only if its items changed (its mission_id is their CRC): the same mission
        uploaded again keeps the verdict its parameters gave before."""
        fc = self.fc
        same = repr(items) == repr(self.m.items)  # repr: NaN params compare equal
        checked, refusal = self.m.checked, self.m.refusal
        self.m = _Mission(items=items)
        if same:
            self.m.checked, self.m.refusal = checked, refusal
        self.check()
        self.m.state = MISSION_STATE_NOT_STARTED if self.nav_indices() else MISSION_STATE_NO_MISSION
        self.m.current = -1
        self._set_current(0)  # ArduPilot too: its current item is home until the mission runs
        if self.f.autopilot == "px4":
            fc.speed_override = None
        if fc.mode is Mode.MISSION and fc.armed and not fc.s.on_ground:
            self._advance(start=True)

    # ================================================================= running
    def _first_seq(self) -> int:
        return 1 if self.f.mission_home_at_seq0 and len(self.m.items) > 1 else 0

    def nav_indices(self) -> list[int]:
        """Indices of the navigation items (those that fly somewhere)."""
        start = 1 if self.f.mission_home_at_seq0 else 0
        items = self.m.items
        return [i for i in range(start, len(items)) if items[i].command in NAV_COMMANDS]

    def first_nav_command(self) -> int | None:
        """The command of the first navigation item from the current one on, or None."""
        for it in self.m.items[max(self.m.current, self._first_seq()) :]:
            if it.command in NAV_COMMANDS:
                return it.command
        return None

    def enter(self) -> None:
        """The vehicle switched to mission mode: a finished mission starts over."""
        if self.m.state == MISSION_STATE_COMPLETE:
            self.restart()
        else:
            self.resume()

    def restart(self) -> None:
        self.m.jumps.clear()
        self.m.state = MISSION_STATE_NOT_STARTED
        self._set_current(self._first_seq())
        self.resume()

    def resume(self) -> None:
        fc = self.fc
        self.m.stage = ""
        if not fc.armed:
            fc.task = None
            return
        if fc.s.on_ground and self.f.needs_mission_start_on_ground() and not fc.auto_armed:
            fc.task = None  # ArduCopter waits for MAV_CMD_MISSION_START
            return
        self._advance(start=True)

    def _item_xy(self, it: NavItem) -> tuple[float, float]:
        if it.x is None or it.y is None:
            return self.fc.s.x, self.fc.s.y
        return it.x, it.y

    def _run_do(self, it: NavItem) -> int | None:
        """Execute a DO item; returns the seq a DO_JUMP jumps to, or None."""
        if it.command == MAV_CMD_DO_CHANGE_SPEED:
            self.fc.change_speed(it.param1, it.param2)
        elif it.command == MAV_CMD_DO_JUMP:
            done = self.m.jumps.get(it.seq, 0)
            if it.param2 < 0 or done < it.param2:
                self.m.jumps[it.seq] = done + 1
                return int(it.param1)
        return None

    def _advance(self, start: bool = False) -> None:
        """Start the current item (``start``) or the one after it, running DO items on the way."""
        fc = self.fc
        items = self.m.items
        seq = max(self.m.current if start else self.m.current + 1, self._first_seq())
        for _ in range(10 * len(items) + 10):  # bounded: a DO_JUMP loop cannot hang us
            if not 0 <= seq < len(items) or items[seq].command in NAV_COMMANDS:
                break
            self._set_current(seq)
            jump = self._run_do(items[seq])
            if self.f.mission_sequential_do():
                fc.events.append(("reached", seq))  # PX4 reports DO items as reached too
            seq = jump if jump is not None else seq + 1
        if not 0 <= seq < len(items) or items[seq].command not in NAV_COMMANDS:
            self._complete()
            return
        self._set_current(seq)
        self.m.state = MISSION_STATE_ACTIVE
        it = items[seq]
        if self.f.announces_commands:
            fc.text(f"Mission: {seq} {_AP_COMMAND_NAMES[it.command]}")
        if not self.f.mission_sequential_do():
            k = seq + 1
            while k < len(items) and items[k].command == MAV_CMD_DO_CHANGE_SPEED:
                self._run_do(items[k])
                k += 1
        self._start_nav(it)

    def _start_nav(self, it: NavItem) -> None:
        fc, f, s = self.fc, self.f, self.fc.s
        cmd = it.command
        self.m.stage = "nav"
        if cmd == MAV_CMD_NAV_TAKEOFF:
            z = fc.home[2] + f.takeoff_altitude_m(fc.p, it.z - fc.home[2])
            if not s.on_ground and s.z >= z - f.altitude_acceptance_m():
                self.reached(it)
            else:
                fc.task = takeoff_task(s, z, it.param1)
            return
        if s.on_ground and cmd != MAV_CMD_NAV_LAND:
            # Only PX4 gets here on the ground (ArduCopter refused AUTO): it takes off by itself.
            rel = max(f.default_takeoff_altitude_m(fc.p), it.z - fc.home[2])
            self.m.stage = "takeoff-first"
            fc.task = takeoff_task(s, fc.home[2] + rel)
            return
        if cmd == MAV_CMD_NAV_RETURN_TO_LAUNCH:
            fc.rtl.start()
            return
        x, y = self._item_xy(it)
        prev = self._leg_start()
        if cmd == MAV_CMD_NAV_LAND:
            if f.vehicle == "multirotor" and math.hypot(x - s.x, y - s.y) > 1.0:
                self.m.stage = "land-approach"
                fc.task = goto_task(s, (x, y, s.z), 0.0, 0.5, prev)
            else:
                fc.task = land_task(s, x, y, fc.home[2])
            return
        nxt = _next_nav(self.m.items, it.seq)
        after = None if nxt is None else (nxt.command, self._item_xy(nxt))
        fc.task = _leg(fc, it, prev, (x, y), after)

    def _leg_start(self) -> tuple[float, float]:
        """Where the leg to a new item starts: the waypoint just reached, else here."""
        t = self.fc.task
        if t is not None and t.kind in ("goto", "hold"):
            return t.target[0], t.target[1]
        return self.fc.s.x, self.fc.s.y

    def reached(self, it: NavItem | None = None) -> None:
        """Navigation item ``it`` (default: the current one) is done."""
        fc = self.fc
        it = self.m.items[self.m.current] if it is None else it
        fc.events.append(("reached", it.seq))
        if self.f.announces_commands:
            fc.text(f"Reached command #{it.seq}")
        cmd = it.command
        if cmd == MAV_CMD_NAV_LOITER_UNLIM:
            self.m.stage = "hold"
            r = abs(it.param3) if it.param3 else fc.limits.loiter_radius_m
            x, y = self._item_xy(it)
            fc.task = hold_task((x, y, it.z), r)
            return
        if cmd in (MAV_CMD_NAV_LAND, MAV_CMD_NAV_RETURN_TO_LAUNCH) and fc.s.on_ground:
            self._complete()
            return
        self._advance()

    def _complete(self) -> None:
        fc = self.fc
        self.m.state = MISSION_STATE_COMPLETE
        self.m.stage = "done"
        px4 = self.f.autopilot == "px4"
        if fc.s.on_ground:
            if px4:
                fc.text("Mission finished, landed")
            fc.task = None
            return
        if self.f.mission_end() is Mode.RTL:
            fc.text("Mission complete, changing mode to RTL")
            fc.mode = Mode.RTL
            fc.rtl.start()
            return
        if px4:
            fc.text("Mission finished, loitering")
        fc.hold_here()

    def task_done(self, t: Task) -> None:
        """The task flown for the current item is done."""
        fc = self.fc
        it = self.m.items[self.m.current]
        stage = self.m.stage
        if stage == "takeoff-first":
            self._start_nav(it)
        elif stage == "land-approach":
            self.m.stage = "nav"
            fc.task = land_task(fc.s, *self._item_xy(it), fc.home[2])
        elif stage == "hold" or t.kind == "land":
            self.reached(it)
        elif t.kind == "goto" and it.param1 > 0 and it.command in _WAITS_AT:
            self.m.stage = "hold"
            fc.task = hold_task(t.target, fc.limits.loiter_radius_m, until=fc.t + it.param1)
        else:
            self.reached(it)


def _next_nav(items: list[NavItem], seq: int) -> NavItem | None:
    """The navigation item after ``seq``, or None (none, or a DO_JUMP first)."""
    for it in items[seq + 1 :]:
        if it.command in NAV_COMMANDS:
            return it
        if it.command == MAV_CMD_DO_JUMP:
            return None
    return None


def _leg(
    fc: FlightController,
    it: NavItem,
    prev: tuple[float, float],
    xy: tuple[float, float],
    after: tuple[int, tuple[float, float]] | None,
) -> Task:
    """The leg from ``prev`` to waypoint ``it`` at ``xy``: reached where the firmware switches
    to the next leg (``after``: its command and position), arriving at the speed of the turn
    onto it (a pass-through waypoint) or stopped."""
    f = fc.f
    radius = max(f.acceptance_radius_m(fc.p, it.param2), MIN_RADIUS_M)
    end_speed, turn = 0.0, math.pi / 2  # ArduPlane's next_turn_angle without a next leg
    if (
        it.command == MAV_CMD_NAV_WAYPOINT
        and it.param1 <= 0
        and after is not None
        and after[0] in (MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LAND)
    ):
        lim = fc.limits
        turn = dyn.turn_angle(prev, xy, after[1])
        if f.vehicle == "fixedwing":
            end_speed = dyn.corner_speed(prev, xy, after[1], radius, fc.cruise_m_s, lim.accel_m_s2)
        else:
            end_speed = _copter_corner_speed(lim, fc.cruise_m_s, radius, prev, xy, after[1], turn)
    if f.vehicle == "fixedwing":
        radius = f.fixedwing_switch_m(fc.p, it.param2, turn, fc.cruise_m_s)
    return goto_task(fc.s, (*xy, it.z), end_speed, radius, prev)


def _copter_corner_speed(
    lim: Limits,
    cruise_m_s: float,
    radius_m: float,
    prev: tuple[float, float],
    xy: tuple[float, float],
    nxt: tuple[float, float],
    turn_rad: float,
) -> float:
    """A multirotor's speed (m/s) at the waypoint ``xy`` between the legs from ``prev`` and to
    ``nxt``, turning by ``turn_rad``: its corner speed for a corner radius of ``corner_scale``
    acceptance radii, and what it reaches from rest in half of either leg (``mavplan.cornering``:
    both autopilots plan a leg so that they can stop within it)."""
    model = Cornering(cruise_m_s, lim.accel_m_s2, lim.jerk_m_s3, lim.corner_scale * radius_m)
    legs = (math.dist(prev, xy), math.dist(xy, nxt))
    return min(model.corner_m_s(turn_rad), *(model.reach_m_s(0.0, 0.5 * n) for n in legs))


def px4_refusal(f: Flavour, p: ParamStore, items: list[NavItem]) -> str | None:
    """Why PX4's mission feasibility check refuses the fixed-wing mission ``items``, or None: a
    landing approached from a waypoint more steeply than FW_LND_ANG (+0.1°), or from below; a
    landing or take-off that MIS_TKO_LAND_REQ requires and the mission lacks (0: none,
    1: take-off, 2: landing, 3: both, 4 and 5 on the ground: both or neither)."""
    if f.autopilot != "px4" or f.vehicle != "fixedwing":
        return None
    landing = takeoff = False
    for prev, it in itertools.pairwise([None, *items]):
        takeoff |= it.command == MAV_CMD_NAV_TAKEOFF
        if it.command != MAV_CMD_NAV_LAND or prev is None:
            continue
        landing = True
        if prev.command != MAV_CMD_NAV_WAYPOINT or prev.x is None or it.x is None:
            continue
        drop = prev.z - it.z
        if drop <= 0:
            return "Mission rejected: the approach waypoint must be above the landing point"
        slope = drop / max(math.hypot(prev.x - it.x, prev.y - it.y), 1e-9)
        if slope > math.tan(math.radians(p.get("FW_LND_ANG") + 0.1)):
            return "Mission rejected: the landing glide slope is steeper than FW_LND_ANG"
    required = int(p.get("MIS_TKO_LAND_REQ"))
    missing = {
        1: not takeoff,
        2: not landing,
        3: not (takeoff and landing),
        4: takeoff != landing,
        5: takeoff != landing,
    }
    if missing.get(required, False):
        return f"Mission rejected: MIS_TKO_LAND_REQ {required} wants a take-off or landing"
    return None


_AP_COMMAND_NAMES = {
    MAV_CMD_NAV_WAYPOINT: "WP",
    MAV_CMD_NAV_LOITER_UNLIM: "LoitUnlim",
    MAV_CMD_NAV_LOITER_TIME: "LoitTime",
    MAV_CMD_NAV_RETURN_TO_LAUNCH: "RTL",
    MAV_CMD_NAV_LAND: "Land",
    MAV_CMD_NAV_TAKEOFF: "Takeoff",
}
