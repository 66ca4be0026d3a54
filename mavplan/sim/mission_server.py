"""The vehicle side of the MAVLink mission protocol, for missions, fences and rally points.

Upload: MISSION_COUNT -> the vehicle asks for each item with MISSION_REQUEST_INT, asking
again when an item does not arrive within the flavour's retry time, and gives up after the
transfer timeout -> MISSION_ACK. A repeated last item after the ACK (the ACK was lost) is
acknowledged again. Download: MISSION_REQUEST_LIST -> MISSION_COUNT, then MISSION_ITEM_INT
(or MISSION_ITEM) for each request; the ground drives and retries. MISSION_CLEAR_ALL clears.
An upload replaces the stored items only once complete and valid.

ArduPilot keeps home at seq 0 of the mission: whatever is uploaded there, a download returns
the current home (0, 0, 0 while home is unknown). Every other item is stored as
``mission.stored_form`` says and handed back so. ArduPilot drops params or cuts them to whole
numbers and normalises frames (current 0, autocontinue 1); while it is still initialising it
refuses any upload with MAV_MISSION_NO_SPACE ("Only 0 items are supported"). PX4 hands back the
_INT frame, only the params its command keeps, and the heading wrapped to [0, 360) degrees in
float32, as real PX4 1.17 SIH does.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np

from mavplan.items import (
    MAV_CMD_NAV_LAND,
    MAV_CMD_NAV_RETURN_TO_LAUNCH,
    MAV_CMD_NAV_TAKEOFF,
    MAV_CMD_NAV_WAYPOINT,
    MAV_FRAME_GLOBAL,
    MAV_FRAME_MISSION,
    PX4_INT_FRAME,
    PX4_KEPT_PARAMS,
    stored_form,
)
from mavplan.sim.autopilots import Flavour
from mavplan.sim.mission_runner import DO_COMMANDS, NAV_COMMANDS

MAV_MISSION_TYPE_MISSION = 0
MAV_MISSION_TYPE_FENCE = 1
MAV_MISSION_TYPE_RALLY = 2
MISSION_TYPES = (MAV_MISSION_TYPE_MISSION, MAV_MISSION_TYPE_FENCE, MAV_MISSION_TYPE_RALLY)

MAV_MISSION_ACCEPTED = 0
MAV_MISSION_ERROR = 1
MAV_MISSION_UNSUPPORTED_FRAME = 2
MAV_MISSION_UNSUPPORTED = 3
MAV_MISSION_NO_SPACE = 4
MAV_MISSION_INVALID_PARAM1 = 6
MAV_MISSION_INVALID_PARAM5_X = 10
MAV_MISSION_INVALID_PARAM6_Y = 11
MAV_MISSION_INVALID_PARAM7 = 12
MAV_MISSION_INVALID_SEQUENCE = 13
MAV_MISSION_OPERATION_CANCELLED = 15

GLOBAL_FRAMES = frozenset({0, 3, 5, 6})  # GLOBAL, GLOBAL_RELATIVE_ALT and their _INT twins
AP_LOCATION_FRAMES = GLOBAL_FRAMES | {2}  # ArduPilot reads MISSION as GLOBAL
AP_NAN_PARAM4 = frozenset({MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_LAND, MAV_CMD_NAV_TAKEOFF})
_PX4_FLOAT_FRAME = {v: k for k, v in PX4_INT_FRAME.items() if k != v}
PX4_MISSION_FRAME_COMMANDS = DO_COMMANDS | {MAV_CMD_NAV_RETURN_TO_LAUNCH}
"""The commands PX4 takes in the MISSION frame (no position), and only there."""
MAX_ITEMS = 1000
REACK_WINDOW_S = 5.0


@dataclass(frozen=True)
class RawItem:
    """A mission item exactly as MISSION_ITEM_INT carries it (x, y in degrees·1e7)."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float
    mission_type: int = MAV_MISSION_TYPE_MISSION


class Partner(NamedTuple):
    """Who a transfer is with: the link (its pymavlink MAVLink object, to answer on) and the
    ground's system and component ids. The same ground on another link is another partner."""

    mav: Any
    system: int
    component: int


@dataclass
class _Upload:
    partner: Partner
    mission_type: int
    count: int
    items: list[RawItem]
    last_request: float
    last_progress: float


class MissionServer:
    """Mission protocol state machine of vehicle ``system_id``, answering on the link each
    message came in on.

    ``home()`` gives (lat_e7, lon_e7, alt_amsl_m) or None while home is unknown;
    ``on_commit(mission_type, items)`` receives every complete, accepted upload or clear;
    ``booted()`` is False while the autopilot is still initialising.
    """

    def __init__(
        self,
        flavour: Flavour,
        system_id: int,
        home: Callable[[], tuple[int, int, float] | None],
        on_commit: Callable[[int, list[RawItem]], None],
        booted: Callable[[], bool] = lambda: True,
    ) -> None:
        self.f = flavour
        self.system_id = system_id
        self._home = home
        self._on_commit = on_commit
        self._booted = booted
        self.texts: list[str] = []
        """STATUSTEXTs to send (the vehicle drains them)."""
        self.stores: dict[int, list[RawItem]] = {t: [] for t in MISSION_TYPES}
        self._upload: _Upload | None = None
        self._last_done: tuple[Partner, int, int, float] | None = None
        self.requests_resent = 0

    # ----------------------------------------------------------------- helpers
    def items(self, mission_type: int = MAV_MISSION_TYPE_MISSION) -> list[RawItem]:
        """Stored items as a download returns them (ArduPilot: home at seq 0)."""
        stored = self.stores[mission_type]
        if not (self.f.mission_home_at_seq0 and mission_type == MAV_MISSION_TYPE_MISSION):
            return list(stored)
        home = self._home()
        lat, lon, alt = home if home is not None else (0, 0, 0.0)
        home_item = RawItem(
            0, MAV_FRAME_GLOBAL, MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0, lat, lon, alt
        )
        return [home_item, *stored[1:]]

    def _ack(self, partner: Partner, result: int, mission_type: int) -> None:
        partner.mav.mission_ack_send(partner.system, partner.component, result, mission_type)

    def _request(self, up: _Upload, seq: int) -> None:
        p = up.partner
        p.mav.mission_request_int_send(p.system, p.component, seq, up.mission_type)

    def _validate(self, item: RawItem) -> int:
        """MAV_MISSION_RESULT for one item as the firmware checks it on arrival."""
        if item.mission_type != MAV_MISSION_TYPE_MISSION:
            return MAV_MISSION_ACCEPTED  # fence vertices and rally points: stored as given
        if self.f.mission_home_at_seq0 and item.seq == 0:
            return MAV_MISSION_ACCEPTED  # home: overwritten anyway
        if item.command not in NAV_COMMANDS | DO_COMMANDS:
            return MAV_MISSION_UNSUPPORTED
        if self.f.autopilot == "ardupilot":
            return self._validate_ardupilot(item)
        # PX4 takes a position command only in a global frame, and RTL and DO commands only in
        # the MISSION frame; anything else is unsupported.
        no_position = item.command in PX4_MISSION_FRAME_COMMANDS
        if item.frame == MAV_FRAME_MISSION:
            return MAV_MISSION_ACCEPTED if no_position else MAV_MISSION_UNSUPPORTED
        if no_position and item.frame in GLOBAL_FRAMES:
            return MAV_MISSION_UNSUPPORTED
            return MAV_MISSION_ACCEPTED
        if item.frame not in GLOBAL_FRAMES:
            return MAV_MISSION_UNSUPPORTED_FRAME
        if abs(item.x) > 900_000_000:
            return MAV_MISSION_INVALID_PARAM5_X
        if abs(item.y) > 1_800_000_000:
            return MAV_MISSION_INVALID_PARAM6_Y
        if not all(math.isfinite(v) for v in (item.param1, item.param2, item.z)):
            return MAV_MISSION_ERROR
        return MAV_MISSION_ACCEPTED

    def _validate_ardupilot(self, item: RawItem) -> int:
        """AP_Mission's checks: params finite (param4 may be NaN on WAYPOINT, LAND, TAKEOFF);
        for a command with a location, a global frame (or MISSION), lat/lon and altitude."""
        params = (item.param1, item.param2, item.param3, item.param4)
        for k, v in enumerate(params):
            nan_ok = k == 3 and item.command in AP_NAN_PARAM4
            if math.isinf(v) or (math.isnan(v) and not nan_ok):
                return MAV_MISSION_INVALID_PARAM1 + k
        if item.command in DO_COMMANDS or item.command == MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return MAV_MISSION_ACCEPTED  # no location: frame and x/y/z are not looked at
        if abs(item.x) > 900_000_000:
            return MAV_MISSION_INVALID_PARAM5_X
        if abs(item.y) > 1_800_000_000:
            return MAV_MISSION_INVALID_PARAM6_Y
        if not math.isfinite(item.z) or abs(item.z) >= 83000:  # LOCATION_ALT_MAX_M
            return MAV_MISSION_INVALID_PARAM7
        if item.frame not in AP_LOCATION_FRAMES:
            return MAV_MISSION_UNSUPPORTED_FRAME
        return MAV_MISSION_ACCEPTED

    # ----------------------------------------------------------------- messages
    def handle(self, msg, now: float, mav) -> bool:
        """Process a mission-protocol message received at wall time ``now`` on the link of
        ``mav`` (a pymavlink MAVLink object); False if it is not one."""
        kind = msg.get_type()
        if kind not in _HANDLED:
            return False
        if getattr(msg, "target_system", 0) not in (0, self.system_id):
            return True
        partner = Partner(mav, msg.get_srcSystem(), msg.get_srcComponent())
        getattr(self, "_on_" + kind.lower())(msg, partner, now)
        return True

    def _on_mission_count(self, msg, partner, now: float) -> None:
        mission_type = getattr(msg, "mission_type", 0)
        if mission_type not in MISSION_TYPES:
            self._ack(partner, MAV_MISSION_UNSUPPORTED, mission_type)
            return
        if msg.count > MAX_ITEMS:
            self._ack(partner, MAV_MISSION_NO_SPACE, mission_type)
            return
        if self.f.autopilot == "ardupilot" and not self._booted() and msg.count > 0:
            self.texts.append("Only 0 items are supported")
            self._ack(partner, MAV_MISSION_NO_SPACE, mission_type)
            return
        if msg.count == 0:
            self._upload = None
            self._commit(partner, mission_type, [], now)
            return
        self._upload = _Upload(partner, mission_type, msg.count, [], now, now)
        self._request(self._upload, 0)

    def _on_mission_item_int(self, msg, partner, now: float) -> None:
        self._receive_item(_raw(msg, integer=True), partner, now)

    def _on_mission_item(self, msg, partner, now: float) -> None:
        self._receive_item(_raw(msg, integer=False), partner, now)

    def _receive_item(self, item: RawItem, partner, now: float) -> None:
        up = self._upload
        if up is None or up.partner != partner or item.mission_type != up.mission_type:
            done = self._last_done
            if (
                done is not None
                and done[0] == partner
                and done[1] == item.mission_type
                and item.seq == done[2] - 1
                and now - done[3] < REACK_WINDOW_S
            ):
                self._ack(partner, MAV_MISSION_ACCEPTED, item.mission_type)
            return
        expected = len(up.items)
        if item.seq != expected:
            self._request(up, expected)  # a duplicate or one from the future: ask again
            up.last_request = now
            return
        result = self._validate(item)
        if result != MAV_MISSION_ACCEPTED:
            self._upload = None
            self._ack(partner, result, up.mission_type)
            return
        up.items.append(item)
        up.last_progress = up.last_request = now
        if len(up.items) == up.count:
            self._upload = None
            self._commit(partner, up.mission_type, up.items, now)
        else:
            self._request(up, len(up.items))

    def _commit(self, partner, mission_type: int, items: list[RawItem], now: float) -> None:
        if mission_type == MAV_MISSION_TYPE_MISSION and items:
            if self.f.mission_home_at_seq0:
                items = [replace(items[0], frame=MAV_FRAME_GLOBAL), *map(self._stored, items[1:])]
            else:
                items = [self._stored(it) for it in items]
        self.stores[mission_type] = list(items)
        self._last_done = (partner, mission_type, len(items), now)
        self._ack(partner, MAV_MISSION_ACCEPTED, mission_type)
        self._on_commit(mission_type, self.items(mission_type))

    def _stored(self, it: RawItem) -> RawItem:
        """An item as this autopilot keeps it (``mission.stored_form``): PX4 with its heading
        wrapped, ArduPilot with current 0 and autocontinue 1."""
        params = (it.param1, it.param2, it.param3, it.param4)
        frame, (p1, p2, p3, p4), x, y, z = stored_form(
            self.f.autopilot, self.f.vehicle, it.command, it.frame, params, it.x, it.y, it.z
        )
        if self.f.autopilot == "px4":
            if it.frame in PX4_INT_FRAME and it.command in PX4_KEPT_PARAMS:
                p4 = px4_heading_deg(p4)
            return replace(it, frame=frame, param1=p1, param2=p2, param3=p3, param4=p4)
        return replace(
            it, frame=frame, param1=p1, param2=p2, param3=p3, param4=p4, x=x, y=y, z=z,
            current=0, autocontinue=1,
        )  # fmt: skip

    def _on_mission_request_list(self, msg, partner, now: float) -> None:
        mission_type = getattr(msg, "mission_type", 0)
        if mission_type not in MISSION_TYPES:
            self._ack(partner, MAV_MISSION_UNSUPPORTED, mission_type)
            return
        partner.mav.mission_count_send(
            partner.system, partner.component, len(self.items(mission_type)), mission_type
        )

    def _on_mission_request_int(self, msg, partner, now: float) -> None:
        self._send_item(msg, partner, integer=True)

    def _on_mission_request(self, msg, partner, now: float) -> None:
        self._send_item(msg, partner, integer=False)

    def _send_item(self, msg, partner, integer: bool) -> None:
        mission_type = getattr(msg, "mission_type", 0)
        items = self.items(mission_type) if mission_type in MISSION_TYPES else []
        if not 0 <= msg.seq < len(items):
            self._ack(partner, MAV_MISSION_INVALID_SEQUENCE, mission_type)
            return
        it = items[msg.seq]
        mav = partner.mav
        send = mav.mission_item_int_send if integer else mav.mission_item_send
        x, y = (it.x, it.y) if integer else (it.x / 1e7, it.y / 1e7)
        frame = it.frame
        if self.f.autopilot == "px4" and not integer:  # PX4 answers MISSION_ITEM in float frames
            frame = _PX4_FLOAT_FRAME.get(frame, frame)
        send(
            partner.system,
            partner.component,
            it.seq,
            frame,
            it.command,
            it.current,
            it.autocontinue,
            it.param1,
            it.param2,
            it.param3,
            it.param4,
            x,
            y,
            it.z,
            mission_type,
        )

    def _on_mission_ack(self, msg, partner, now: float) -> None:
        up = self._upload
        if up is not None and up.partner == partner and msg.type != MAV_MISSION_ACCEPTED:
            self._upload = None  # the ground cancelled its upload

    def _on_mission_clear_all(self, msg, partner, now: float) -> None:
        mission_type = getattr(msg, "mission_type", 0)
        if mission_type not in MISSION_TYPES:
            self._ack(partner, MAV_MISSION_UNSUPPORTED, mission_type)
            return
        self._upload = None
        self._commit(partner, mission_type, [], now)

    # ----------------------------------------------------------------- timers
    def tick(self, now: float) -> None:
        """Re-request a missing item, or abandon an upload that stopped making progress."""
        up = self._upload
        if up is None:
            return
        if now - up.last_progress > self.f.mission_transfer_timeout_s:
            self._upload = None
            if self.f.autopilot == "ardupilot":
                self._ack(up.partner, MAV_MISSION_OPERATION_CANCELLED, up.mission_type)
            return
        if now - up.last_request >= self.f.mission_request_retry_s:
            up.last_request = now
            self.requests_resent += 1
            self._request(up, len(up.items))


def px4_heading_deg(deg: float) -> float:
    """A heading as PX4 stores and returns it: float32 radians wrapped to [0, 2π) (matrix::wrap),
    back in degrees; NaN ("keep the heading") stays NaN."""
    f = np.float32
    rad = f(deg) * (f(math.pi) / f(180))
    two_pi = f(2 * math.pi)
    if not f(0) <= rad < two_pi:
        rad = rad - two_pi * np.floor(rad * (f(1) / two_pi))
    return float(rad * (f(180) / f(math.pi)))


def _raw(msg, integer: bool) -> RawItem:
    x, y = (msg.x, msg.y) if integer else (round(msg.x * 1e7), round(msg.y * 1e7))
    return RawItem(
        seq=msg.seq,
        frame=msg.frame,
        command=msg.command,
        current=msg.current,
        autocontinue=msg.autocontinue,
        param1=msg.param1,
        param2=msg.param2,
        param3=msg.param3,
        param4=msg.param4,
        x=int(x),
        y=int(y),
        z=msg.z,
        mission_type=getattr(msg, "mission_type", 0),
    )


_HANDLED = frozenset(
    {
        "MISSION_COUNT",
        "MISSION_ITEM_INT",
        "MISSION_ITEM",
        "MISSION_REQUEST_LIST",
        "MISSION_REQUEST_INT",
        "MISSION_REQUEST",
        "MISSION_ACK",
        "MISSION_CLEAR_ALL",
    }
)
