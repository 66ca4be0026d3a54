"""Upload a Mission with MAVSDK's MissionRaw, download it back and compare it item by item.

MissionRaw carries MISSION_ITEM_INT fields unchanged, so it works on PX4 and ArduPilot alike.
ArduPilot keeps its home position in seq 0 and overwrites it, so that item is only checked to
exist. Every other item must come back exactly as the autopilot stores it
(``mission.stored_form``): PX4 as the _INT twin of its frame, 0 for the params its command has no
field for, its heading wrapped to [0, 360) degrees through float32 radians; ArduPilot with some
params dropped or cut to whole numbers and frames normalised. Apart from exactly those, every
field must be identical (command, frame, params, lat/lon integers, altitude, autocontinue).
"""

from __future__ import annotations

import asyncio
import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from mavplan import items as mv
from mavplan.errors import UploadError
from mavplan.items import COMMAND_NAMES

if TYPE_CHECKING:
    from mavplan.items import Firmware, MissionItem, VehicleKind
    from mavplan.mission import Mission
    from mavplan.vehicle.link import Link

TRANSFER_ATTEMPTS = 3
"""Whole-transfer attempts when MAVSDK gives up on a lossy link (it retries each message too)."""

_RETRYABLE = ("TIMEOUT", "PROTOCOL_ERROR", "BUSY", "TRANSFER_CANCELLED")
TRANSFER_RETRY_PAUSE_S = 2.0
"""Seconds to wait before another transfer after a failed one: PX4 keeps a broken transfer
open, refusing the next with "Busy", until 5 s of its own time have passed (seen on PX4 SIH)."""


@dataclass(frozen=True)
class RawItem:
    """The MISSION_ITEM_INT fields as they travel: float32 params and altitude, int32 lat/lon."""

    seq: int
    frame: int
    command: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float

    @classmethod
    def from_item(cls, item: MissionItem) -> RawItem:
        f32 = np.float32
        return cls(
            item.seq,
            item.frame,
            item.command,
            item.autocontinue,
            *(float(f32(v)) for v in (item.param1, item.param2, item.param3, item.param4)),
            item.x_int,
            item.y_int,
            float(f32(item.alt_m)),
        )

    @classmethod
    def from_mavsdk(cls, m: Any) -> RawItem:
        return cls(
            m.seq,
            m.frame,
            m.command,
            m.autocontinue,
            m.param1,
            m.param2,
            m.param3,
            m.param4,
            m.x,
            m.y,
            m.z,
        )

    def to_mavsdk(self, current: bool) -> Any:
        from mavsdk.plugins.mission_raw import MissionItem as MavsdkItem

        return MavsdkItem(
            seq=self.seq,
            frame=self.frame,
            command=self.command,
            current=int(current),
            autocontinue=self.autocontinue,
            param1=self.param1,
            param2=self.param2,
            param3=self.param3,
            param4=self.param4,
            x=self.x,
            y=self.y,
            z=self.z,
            mission_type=0,
        )


_FIELDS = (
    "command",
    "frame",
    "param1",
    "param2",
    "param3",
    "param4",
    "x",
    "y",
    "z",
    "autocontinue",
)


_F32_EPS = float(np.finfo(np.float32).eps)


def _same(a: float, b: float) -> bool:
    return a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))


def _same_heading(a: float, b: float) -> bool:
    """``b`` is heading ``a`` (degrees) after PX4's float32 degrees -> radians -> [0, 2π) ->
    degrees round trip: the same angle to within a few float32 roundings of it."""
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs((b - a + 180.0) % 360.0 - 180.0) <= 4 * _F32_EPS * max(abs(a), 360.0)


def expected_back(item: RawItem, firmware: Firmware, vehicle: VehicleKind) -> RawItem:
    """The item as the autopilot hands it back after storing it (``mission.stored_form``; PX4's
    heading not yet wrapped: see _same_heading)."""
    params = (item.param1, item.param2, item.param3, item.param4)
    frame, (p1, p2, p3, p4), x, y, z = mv.stored_form(
        firmware, vehicle, item.command, item.frame, params, item.x, item.y, item.z
    )
    return replace(item, frame=frame, param1=p1, param2=p2, param3=p3, param4=p4, x=x, y=y, z=z)


def compare(
    sent: list[RawItem],
    got: list[RawItem],
    firmware: Firmware,
    vehicle: VehicleKind = "multirotor",
) -> list[str]:
    """Differences between the uploaded and the downloaded mission, one line each; empty when
    the vehicle holds what it keeps of each uploaded item (``expected_back``). On ArduPilot seq 0
    (home) is only required to be present."""
    problems = []
    if len(got) != len(sent):
        problems.append(f"the vehicle holds {len(got)} items, {len(sent)} were uploaded")
    for a, b in zip(sent, got, strict=False):
        if b.seq != a.seq:
            problems.append(f"item {a.seq}: came back as seq {b.seq}")
            continue
        if firmware == "ardupilot" and a.seq == 0:
            continue
        want = expected_back(a, firmware, vehicle)
        heading = (
            firmware == "px4" and a.frame in mv.PX4_INT_FRAME and a.command in mv.PX4_KEPT_PARAMS
        )
        for name in _FIELDS:
            va, vw, vb = getattr(a, name), getattr(want, name), getattr(b, name)
            same = _same_heading if heading and name == "param4" else _same
            if not same(vw, vb):
                kept = "" if _same(va, vw) else f", kept as {vw!r}"
                problems.append(f"item {a.seq}: {name} uploaded {va!r}{kept}, downloaded {vb!r}")
    return problems


@dataclass(frozen=True)
class Dropped:
    """A planned (non-zero) param the autopilot does not keep as uploaded."""

    seq: int
    command: int
    param: int
    """1..4"""
    uploaded: float
    kept: float

    def __str__(self) -> str:
        name = COMMAND_NAMES.get(self.command, f"MAV_CMD_{self.command}")
        value = f"param{self.param} = {self.uploaded:g}"
        return f"item {self.seq} {name} {value} is kept as {self.kept:g}"


def dropped(sent: list[RawItem], firmware: Firmware, vehicle: VehicleKind) -> list[Dropped]:
    """Every planned (non-zero, not NaN) param of ``sent`` that the autopilot changes on storing."""
    out = []
    for a in sent[1:] if firmware == "ardupilot" else sent:
        e = expected_back(a, firmware, vehicle)
        for k in range(1, 5):
            va, ve = getattr(a, f"param{k}"), getattr(e, f"param{k}")
            if va != 0 and not math.isnan(va) and not _same(va, ve):
                out.append(Dropped(a.seq, a.command, k, va, ve))
    return out


def check_mission(mission: Mission, firmware: Firmware, vehicle_name: str) -> None:
    """Refuse, clearly, a mission the vehicle cannot take: one built for the other autopilot
    (its seq 0 is wrong) or one without items."""
    if mission.profile.firmware != firmware:
        raise UploadError(
            f"the mission was built for {mission.profile.firmware} but the vehicle is "
            f"{vehicle_name}: write it again with --firmware {firmware}"
        )
    if not mission.items:
        raise UploadError("the mission has no items")


async def _download(link: Link) -> list[Any]:
    """Download the vehicle's mission, again after a lossy-link failure, up to
    TRANSFER_ATTEMPTS times."""
    from mavsdk.plugins.mission_raw import MissionRawError

    for attempt in range(1, TRANSFER_ATTEMPTS + 1):
        try:
            return await link.mission_raw.download_mission()
        except MissionRawError as exc:
            if exc.result.name not in _RETRYABLE or attempt == TRANSFER_ATTEMPTS:
                tries = f" after {attempt} attempts" if attempt > 1 else ""
                raise UploadError(f"mission download failed{tries}: {exc.result.name}") from None
        await asyncio.sleep(TRANSFER_RETRY_PAUSE_S)
    raise AssertionError("unreachable")


async def _send(link: Link, wire: list[Any]) -> str | None:
    """One upload attempt: None when the vehicle acknowledged it, the MAVSDK result name when the
    link failed it (a lost final MISSION_ACK looks the same as a lost item); UploadError when the
    vehicle rejected the mission."""
    from mavsdk.plugins.mission_raw import MissionRawError

    try:
        with link.mission_upload_timeouts():
            await link.mission_raw.upload_mission(wire)
    except MissionRawError as exc:
        if exc.result.name not in _RETRYABLE:
            raise UploadError(f"mission upload failed: {exc.result.name}") from None
        return exc.result.name
    return None


async def upload_and_verify(link: Link, mission: Mission) -> int:
    """Upload ``mission``, download it back and compare; returns the number of items on the
    vehicle. UploadError on rejection or on any difference: never a partial success.

    After a failed attempt the vehicle's mission is downloaded all the same: when it already
    holds every item (only the final acknowledgement was lost) that is the verified success;
    otherwise the upload starts again, up to TRANSFER_ATTEMPTS times."""
    check_mission(mission, link.firmware, link.name)
    sent = [RawItem.from_item(it) for it in mission.items]
    wire = [r.to_mavsdk(current=(i == 0)) for i, r in enumerate(sent)]
    failure = None
    for _ in range(TRANSFER_ATTEMPTS):
        failure = await _send(link, wire)
        if failure is not None:
            await asyncio.sleep(TRANSFER_RETRY_PAUSE_S)
        got = await _download(link)
        problems = compare(sent, [RawItem.from_mavsdk(m) for m in got], link.firmware, link.vehicle)
        if not problems:
            return len(got)
        if failure is None:
            more = f" (and {len(problems) - 5} more)" if len(problems) > 5 else ""
            raise UploadError(
                "the mission downloaded from the vehicle differs from the one uploaded: "
                + "; ".join(problems[:5])
                + more
            )
    raise UploadError(f"mission upload failed after {TRANSFER_ATTEMPTS} attempts: {failure}")
