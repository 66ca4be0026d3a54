"""Every flight log mavplan reads, into one ``Track``: ours and the autopilot's.

- our JSONL (one ``FlightSample`` per line, written by ``mavplan log``/``fly``);
- a MAVLink telemetry log (.tlog, as QGroundControl and MAVProxy save it), through pymavlink;
- the logs the autopilot itself writes, with the field's own readers (pymavlink's DFReader,
  pyulog): ArduPilot dataflash (.BIN) and PX4 ULog (.ulg), from the messages that the
  autopilot's GLOBAL_POSITION_INT is made of, so a report of the on-board log gives the K,
  entries and missed disks of the live log of that flight:

  - ArduPilot: ``POS`` (the AHRS/EKF position: Lat, Lng, RelHomeAlt), the horizontal velocity
    VN, VE of ``XKF1`` from the primary EKF3 core (``XKF4.PI``), the current mission item from
    ``MISE`` (mission items as they start; NAV commands only, as MISSION_CURRENT counts them),
    the wind estimate VWN, VWE of that core's ``XKF2`` (the air's velocity, as WIND reports it).
  - PX4: ``vehicle_global_position`` (lat, lon), ``vehicle_local_position`` (vx, vy; z against
    ``home_position.z`` for the altitude above home), ``mission_result.seq_current``, the wind
    estimate ``wind`` (windspeed_north, windspeed_east: what WIND_COV reports).

Each sample carries the autopilot's latest wind estimate (ArduPilot's WIND: the direction it
blows from and its speed; PX4's WIND_COV: the air's velocity north and east) and the airspeed it
implies, ``|ground velocity − wind|`` (horizontal, true airspeed), or none before the first
estimate. An estimate of exactly zero is none: ArduPilot reports 0 while its EKF estimates no
wind (on the ground, and always on a copter without drag fusion, EK3_DRAG_BCOEF_X/Y = 0).

Times are the vehicle's own boot clock in seconds (``GLOBAL_POSITION_INT.time_boot_ms``;
``TimeUS``, ``timestamp`` in µs), so a sped-up simulator gives vehicle time. Beside it, each
sample carries UTC where the log knows it (``utc_s``, UNIX seconds), the clock on which logs of
vehicles flying at once are put side by side: when a ground station received it (our JSONL: the
logger's clock; a .tlog: the time stamp before each message) or the autopilot's GPS time
(ArduPilot's ``GPS`` GWk, GMS of the first receiver once it has a fix; PX4's
``vehicle_gps_position.time_utc_usec``, 0 without a fix and in SIH). A simulator's GPS time
runs at its speedup from its start, so only the ground's clock lines up sped-up vehicles.

An on-board log that stops while the vehicle is still armed (a truncated file, or damage the
reader cannot pass) or that has a hole in its position samples (damage the reader skipped) is
read as far as it goes, with a warning in ``Track.warnings`` that says where. A message the
damage begins inside is read whole by either reader, its tail as the damage left it: erased
flash (0xff bytes) reads as NaN floats, so samples with a value no log holds are dropped.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import sys
from collections.abc import Iterator
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from mavplan.errors import InputError
from mavplan.ioutil import is_number
from mavplan.wind import Wind

GAP_FACTOR = 5.0
"""A pause between position samples longer than this many times their median interval is a hole
in the log (damaged data that the reader skipped)."""

MAV_CMD_NAV_LAST = 95
"""MAVLink command ids below this are NAV commands: the ones MISSION_CURRENT reports."""

PX4_ARMING_STATE_ARMED = 2
"""vehicle_status.arming_state when armed."""

GPS_EPOCH_UNIX_S = 315_964_800
"""The GPS epoch (1980-01-06 00:00 UTC) in UNIX seconds."""
GPS_UTC_LEAP_S = 18
"""Seconds GPS time runs ahead of UTC (since 2017-01-01), as pymavlink's DFReader takes it."""
GPS_FIX_3D = 3
"""ArduPilot's GPS.Status from a 3D fix on (the GPS week and time are valid)."""


def estimate(east_m_s: float, north_m_s: float) -> Wind | None:
    """The wind estimate whose air moves at (east, north) m/s; None when the autopilot estimates
    none (exactly zero, see module doc) or the values are unreadable."""
    if not (math.isfinite(east_m_s) and math.isfinite(north_m_s)) or east_m_s == north_m_s == 0:
        return None
    return Wind.from_velocity(float(east_m_s), float(north_m_s))


def wind_of_message(kind: str, msg: Any) -> Wind | None:
    """The wind estimate in an ArduPilot WIND or PX4 WIND_COV message (pymavlink object or a
    dict of its fields), None when the autopilot estimates none (exactly zero)."""
    get = msg.get if isinstance(msg, dict) else lambda k: getattr(msg, k)
    if kind == "WIND":
        speed, towards = float(get("speed")), math.radians(get("direction") + 180.0)
        east, north = speed * math.sin(towards), speed * math.cos(towards)
    else:  # WIND_COV: NED
        east, north = float(get("wind_y")), float(get("wind_x"))
    return estimate(east, north)


WIND_FIELDS = ("wind_speed_m_s", "wind_from_deg", "airspeed_m_s")
"""The optional fields of a sample that carries a wind estimate (logs before them lack them)."""


@dataclass(frozen=True)
class FlightSample:
    """One position sample: one line of a JSONL flight log.

    ``t_s`` is vehicle time (s), ``rel_alt_m`` the altitude above home (m), ``ground_speed_m_s``
    the horizontal speed (m/s) and ``item`` the current mission item (None when unknown). With
    a wind estimate (see module doc): its speed (m/s), the compass direction it blows from (°)
    and the airspeed it implies (m/s); all three None without one. ``utc_s``: UTC of the sample
    (UNIX seconds, see module doc), None where the log gives none.
    """

    t_s: float
    lat_deg: float
    lon_deg: float
    rel_alt_m: float
    ground_speed_m_s: float
    item: int | None = None
    wind_speed_m_s: float | None = None
    wind_from_deg: float | None = None
    airspeed_m_s: float | None = None
    utc_s: float | None = None

    @property
    def wind(self) -> Wind | None:
        """The wind estimate the sample carries, if any."""
        if self.wind_speed_m_s is None or self.wind_from_deg is None:
            return None
        return Wind(self.wind_speed_m_s, self.wind_from_deg)

    def to_json(self) -> str:
        """The sample as one JSON line (no newline); without wind fields or ``utc_s`` when it
        has none."""
        doc = asdict(self)
        if self.wind is None:
            for k in WIND_FIELDS:
                del doc[k]
        if self.utc_s is None:
            del doc["utc_s"]
        return json.dumps(doc, allow_nan=False, separators=(",", ":"))

    @classmethod
    def from_json(cls, line: str) -> FlightSample:
        """Parse one JSON line; ValueError saying what is wrong when it is not a sample."""
        try:
            doc = json.loads(line)
        except json.JSONDecodeError as exc:
            raise ValueError(f"not JSON ({exc.msg} at column {exc.colno})") from None
        names = [f.name for f in fields(cls)]
        required = names[:5]
        if not isinstance(doc, dict):
            raise ValueError(f"expected a JSON object with {', '.join(required)}")
        missing = [k for k in required if k not in doc]
        if missing:
            raise ValueError(f"missing {', '.join(missing)}")
        unknown = [k for k in doc if k not in names]
        if unknown:
            raise ValueError(f"unknown field {unknown[0]!r} (a sample has {', '.join(names)})")
        for k in required + [k for k in (*WIND_FIELDS, "utc_s") if doc.get(k) is not None]:
            if not (is_number(doc[k]) and math.isfinite(doc[k])):
                raise ValueError(f"{k} must be a finite number, got {json.dumps(doc[k])}")
        item = doc.get("item")
        if item is not None and not (isinstance(item, int) and not isinstance(item, bool)):
            raise ValueError(f"item must be an integer or null, got {json.dumps(item)}")
        given = [k for k in WIND_FIELDS if doc.get(k) is not None]
        if given and len(given) < len(WIND_FIELDS):
            raise ValueError(f"{', '.join(WIND_FIELDS)} come together; only {', '.join(given)}")
        return cls(**doc)

    @classmethod
    def at(
        cls,
        t_s: float,
        lat_deg: float,
        lon_deg: float,
        rel_alt_m: float,
        velocity_en_m_s: tuple[float, float],
        item: int | None,
        wind: Wind | None,
        utc_s: float | None = None,
    ) -> FlightSample:
        """A sample from the horizontal ground velocity (east, north) m/s and the wind estimate
        (or None) at that time: its ground speed and the airspeed the two imply; ``utc_s`` as
        the log gives it (None: it gives none)."""
        e, n = velocity_en_m_s
        extra: dict[str, float] = {}
        if wind is not None:
            we, wn = wind.velocity_m_s
            extra = {
                "wind_speed_m_s": round(float(wind.speed_m_s), 3),
                "wind_from_deg": round(float(wind.from_deg), 2),
                "airspeed_m_s": round(math.hypot(e - we, n - wn), 3),
            }
        return cls(t_s, lat_deg, lon_deg, rel_alt_m, math.hypot(e, n), item, **extra, utc_s=utc_s)

    @classmethod
    def from_global_position_int(
        cls, msg: Any, item: int | None, wind: Wind | None = None, utc_s: float | None = None
    ) -> FlightSample:
        """From a GLOBAL_POSITION_INT message (pymavlink object or a dict of its fields), the
        latest wind estimate (None: none yet) and when it was received (UNIX s, or None)."""
        get = msg.get if isinstance(msg, dict) else lambda k: getattr(msg, k)
        return cls.at(
            get("time_boot_ms") / 1000.0,
            get("lat") / 1e7,
            get("lon") / 1e7,
            get("relative_alt") / 1000.0,
            (get("vy") / 100.0, get("vx") / 100.0),
            item,
            wind,
            utc_s,
        )


@dataclass(frozen=True)
class Track:
    """A flown track: arrays of equal length, one entry per sample, in time order."""

    t_s: np.ndarray
    lat_deg: np.ndarray
    lon_deg: np.ndarray
    rel_alt_m: np.ndarray
    ground_speed_m_s: np.ndarray
    item: np.ndarray
    """Current mission item per sample, −1 when unknown."""
    wind_m_s: np.ndarray
    """The wind estimate per sample as the air's velocity (east, north), shape (M, 2), m/s;
    NaN rows where the log has none."""
    airspeed_m_s: np.ndarray
    """The airspeed the estimate implies per sample (m/s), NaN where there is none."""
    utc_s: np.ndarray
    """UTC per sample, UNIX seconds (see module doc), NaN where the log gives none."""
    source: str = ""
    format: str = "jsonl"
    warnings: tuple[str, ...] = ()
    """What the reader found wrong with the log (cut short, damaged), each saying where."""

    def __len__(self) -> int:
        return len(self.t_s)

    @classmethod
    def from_samples(cls, samples: list[FlightSample], source: str, fmt: str) -> Track:
        """Sort by time and drop samples that repeat an earlier timestamp (duplicated packets)."""
        samples = sorted(samples, key=lambda s: s.t_s)
        kept = [s for i, s in enumerate(samples) if i == 0 or s.t_s > samples[i - 1].t_s]
        if not kept:
            raise InputError(f"{source}: no position samples in the flight log")

        def col(name: str) -> np.ndarray:
            return np.array([getattr(s, name) for s in kept], float)

        items = np.array([-1 if s.item is None else s.item for s in kept], int)
        winds = [s.wind for s in kept]
        wind = np.array([[math.nan] * 2 if w is None else w.velocity_m_s for w in winds], float)
        airspeed = np.array([math.nan if s.airspeed_m_s is None else s.airspeed_m_s for s in kept])
        utc = np.array([math.nan if s.utc_s is None else s.utc_s for s in kept], float)
        return cls(
            col("t_s"),
            col("lat_deg"),
            col("lon_deg"),
            col("rel_alt_m"),
            col("ground_speed_m_s"),
            items,
            wind.reshape(-1, 2),
            airspeed,
            utc,
            source,
            fmt,
        )

    @property
    def has_wind(self) -> bool:
        """Whether any sample carries a wind estimate."""
        return bool(np.isfinite(self.wind_m_s[:, 0]).any())


# --------------------------------------------------------------------------- our JSONL, a .tlog


def read_jsonl(path: str | Path) -> Track:
    """Read our JSONL flight log. A last line cut short by a killed logger is ignored; any other
    bad line is an InputError naming the line."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").split("\n")
    except UnicodeDecodeError:
        raise InputError(
            f"{path}: not a JSONL flight log (not text); flight logs are read by their suffix: "
            ".jsonl, .tlog, .BIN (ArduPilot), .ulg (PX4)"
        ) from None
    samples = []
    for n, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            samples.append(FlightSample.from_json(line))
        except ValueError as exc:
            if n == len(lines):  # the unterminated last line of a log whose writer died
                break
            raise InputError(f"{path} line {n}: not a flight sample: {exc}") from None
    return Track.from_samples(samples, str(path), "jsonl")


def read_tlog(path: str | Path) -> Track:
    """Read GLOBAL_POSITION_INT (with MISSION_CURRENT for the item, WIND or WIND_COV for the
    wind estimate, the log's time stamp for its UTC) from a MAVLink .tlog.

    Only the system and component that sent the first GLOBAL_POSITION_INT are used, so a log that
    also holds a ground station's own traffic or a second vehicle is read for one vehicle. As our
    logger, positions before the vehicle's first HOME_POSITION are dropped when it sends one:
    ArduPilot sends positions about 0°N 0°E until its EKF has an origin.
    """
    from pymavlink import mavutil

    path = Path(path)
    try:
        mlog = mavutil.mavlink_connection(str(path), robust_parsing=True)
    except OSError as exc:
        raise InputError(f"{path}: cannot open as a MAVLink log: {exc}") from None
    samples: list[FlightSample] = []
    source: tuple[int, int] | None = None
    item: int | None = None
    wind: Wind | None = None
    homed_at: int | None = None  # samples before the first HOME_POSITION
    kinds = ["GLOBAL_POSITION_INT", "MISSION_CURRENT", "WIND", "WIND_COV", "HOME_POSITION"]
    try:
        while True:
            msg = mlog.recv_match(type=kinds)
            if msg is None:
                break
            sender = (msg.get_srcSystem(), msg.get_srcComponent())
            kind = msg.get_type()
            if kind != "GLOBAL_POSITION_INT":
                if source is None or sender == source:
                    if kind == "MISSION_CURRENT":
                        item = int(msg.seq)
                    elif kind == "HOME_POSITION":
                        homed_at = len(samples) if homed_at is None else homed_at
                    else:
                        wind = wind_of_message(kind, msg)
                continue
            if source is None:
                source = sender
            if sender == source:
                samples.append(
                    FlightSample.from_global_position_int(msg, item, wind, msg._timestamp)
                )
    finally:
        mlog.close()
    return Track.from_samples(samples[homed_at or 0 :], str(path), "tlog")


# --------------------------------------------------------------------------- on-board logs


def _readable(s: FlightSample) -> bool:
    """Whether every value of the sample is one a log can hold (see module doc)."""
    values = (s.t_s, s.lat_deg, s.lon_deg, s.rel_alt_m, s.ground_speed_m_s)
    return all(map(math.isfinite, values)) and abs(s.lat_deg) <= 90 and abs(s.lon_deg) <= 180


def _warnings(track: Track, armed_at_end: bool, unreadable_t_s: list[float]) -> tuple[str, ...]:
    """What a reader of the report must know about a log that is not whole (see module doc);
    ``unreadable_t_s`` are the times of the samples dropped as unreadable."""
    t = track.t_s
    dt = np.diff(t)
    holes = np.flatnonzero(dt > GAP_FACTOR * float(np.median(dt))) if len(dt) else []
    out = [
        f"the log is damaged: no position between t = {t[i]:.1f} s and t = {t[i + 1]:.1f} s "
        "(the reader skipped what it could not read)"
        for i in holes
    ]
    # one unreadable inside a hole is part of it, one past the last is in the log's end
    alone = [
        u
        for u in unreadable_t_s
        if t[0] < u < t[-1] and not any(t[i] < u < t[i + 1] for i in holes)
    ]
    if alone:
        out.append(
            f"the log is damaged: {len(alone)} position sample(s) with unreadable values "
            f"skipped, the first at t = {alone[0]:.1f} s"
        )
    if armed_at_end:
        out.append(
            f"the log is cut short: it stops at t = {t[-1]:.1f} s with the vehicle still "
            f"armed, {track.rel_alt_m[-1]:.1f} m above home (the file ends, or is unreadable from "
            f"there on); the report covers t = {t[0]:.1f}-{t[-1]:.1f} s"
        )
    return tuple(out)


def _track(samples: list[FlightSample], path: Path, fmt: str, armed_at_end: bool) -> Track:
    readable, unreadable_t_s = [], []
    for s in samples:
        if _readable(s):
            readable.append(s)
        else:
            unreadable_t_s.append(s.t_s)
    if not readable:
        raise InputError(f"{path}: no position sample in the {fmt} log has readable values")
    track = Track.from_samples(readable, str(path), fmt)
    return replace(track, warnings=_warnings(track, armed_at_end, unreadable_t_s))


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Silence a reader's chatter about each byte it cannot parse (pymavlink's compiled
    dataflash indexer writes it to file descriptor 2 from C, its Python parts to sys.stderr):
    the Track's warnings say what matters to the user."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 2)
        with contextlib.redirect_stderr(io.StringIO()):
            yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def read_dataflash(path: str | Path) -> Track:
    """Read an ArduPilot dataflash log (.BIN) with pymavlink's DFReader (see module doc).

    The log counts as armed from its start (ArduPilot opens it on arming) until an ``ARM``
    message says otherwise. InputError when it is not a dataflash log or holds no position."""
    from pymavlink import DFReader

    path = Path(path)
    samples: list[FlightSample] = []
    armed, primary, item = True, 0, None
    velocity: tuple[float, float] | None = None
    wind: Wind | None = None
    utc_offset_s: float | None = None  # UTC − TimeUS of the latest GPS fix
    kinds = ["POS", "XKF1", "XKF2", "XKF4", "MISE", "ARM", "GPS"]
    with _quiet():
        try:
            log = DFReader.DFReader_binary(str(path))
        except Exception as exc:  # a reader of untrusted bytes may fail in any way
            raise InputError(f"{path}: not a readable ArduPilot dataflash log ({exc})") from None
        if "POS" not in log.name_to_id:
            raise InputError(f"{path}: not an ArduPilot dataflash log with positions (no POS)")
        try:
            while (msg := log.recv_match(type=kinds)) is not None:
                kind = msg.get_type()
                if kind == "XKF4":
                    primary = msg.PI
                elif kind == "XKF1" and primary == msg.C:
                    velocity = (msg.VE, msg.VN)
                elif kind == "XKF2" and primary == msg.C:
                    wind = estimate(msg.VWE, msg.VWN)
                elif kind == "MISE" and msg.CId < MAV_CMD_NAV_LAST:
                    item = int(msg.CNum)
                elif kind == "ARM":
                    armed = bool(msg.ArmState)
                elif kind == "GPS" and getattr(msg, "I", 0) == 0 and msg.Status >= GPS_FIX_3D:
                    gps_s = GPS_EPOCH_UNIX_S + 604_800 * msg.GWk + msg.GMS / 1e3 - GPS_UTC_LEAP_S
                    utc_offset_s = gps_s - msg.TimeUS / 1e6
                elif kind == "POS" and velocity is not None:
                    t = msg.TimeUS / 1e6
                    utc = None if utc_offset_s is None else t + utc_offset_s
                    samples.append(
                        FlightSample.at(
                            t, msg.Lat, msg.Lng, msg.RelHomeAlt, velocity, item, wind, utc
                        )
                    )
        finally:
            log.close()
    if not samples:
        raise InputError(f"{path}: no position samples (POS with an EKF3 velocity XKF1)")
    return _track(samples, path, "dataflash", armed)


def _latest(log: Any, topic: str, field: str, t_us: np.ndarray, default: float) -> np.ndarray:
    """``field`` of ``topic`` (first instance) as last published at or before each time (µs),
    ``default`` before its first sample or when the log has no such topic."""
    data = next((d.data for d in log.data_list if d.name == topic and d.multi_id == 0), None)
    if data is None:
        return np.full(len(t_us), default)
    i = np.searchsorted(data["timestamp"], t_us, side="right") - 1
    return np.where(i >= 0, data[field][np.maximum(i, 0)], default)


def _utc_offset_s(log: Any, t_us: np.ndarray) -> np.ndarray:
    """UTC − boot time (s) of the latest ``vehicle_gps_position`` with a UTC time at or before
    each time (µs); NaN before the first and in a log without one."""
    gps = next(
        (d.data for d in log.data_list if d.name == "vehicle_gps_position" and d.multi_id == 0),
        None,
    )
    if gps is None or not (gps["time_utc_usec"] > 0).any():
        return np.full(len(t_us), math.nan)
    known = gps["time_utc_usec"] > 0
    stamp = gps["timestamp"][known]
    offset = (gps["time_utc_usec"][known].astype(float) - stamp.astype(float)) / 1e6
    i = np.searchsorted(stamp, t_us, side="right") - 1
    return np.where(i >= 0, offset[np.maximum(i, 0)], math.nan)


def read_ulog(path: str | Path) -> Track:
    """Read a PX4 ULog (.ulg) with pyulog (see module doc). InputError when it is not a ULog or
    holds no position."""
    from pyulog import ULog

    path = Path(path)
    topics = [
        "vehicle_global_position",
        "vehicle_local_position",
        "home_position",
        "mission_result",
        "vehicle_status",
        "wind",
        "vehicle_gps_position",
    ]
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # pyulog prints what it skips
            log = ULog(str(path), topics)
    except Exception as exc:  # a reader of untrusted bytes may fail in any way
        raise InputError(f"{path}: not a readable PX4 ULog ({exc})") from None
    gpos = next((d.data for d in log.data_list if d.name == topics[0] and d.multi_id == 0), None)
    if gpos is None:
        raise InputError(f"{path}: no vehicle_global_position in the ULog")
    valid = gpos["lat_lon_valid"] == 1  # erased flash reads as -1
    t = gpos["timestamp"][valid]
    lat, lon = gpos["lat"][valid], gpos["lon"][valid]
    vx, vy, z = (_latest(log, "vehicle_local_position", f, t, math.nan) for f in ("vx", "vy", "z"))
    home_z = _latest(log, "home_position", "z", t, 0.0)
    item = _latest(log, "mission_result", "seq_current", t, -1)
    wn, we = (_latest(log, "wind", f, t, math.nan) for f in ("windspeed_north", "windspeed_east"))
    utc = t / 1e6 + _utc_offset_s(log, t)
    samples = [
        FlightSample.at(
            t[k] / 1e6,
            lat[k],
            lon[k],
            -(z[k] - home_z[k]),
            (vy[k], vx[k]),
            None if item[k] < 0 else int(item[k]),
            estimate(we[k], wn[k]),
            float(utc[k]) if math.isfinite(utc[k]) else None,
        )
        for k in np.flatnonzero(np.isfinite(z)).tolist()
    ]
    if not samples:
        raise InputError(f"{path}: no valid position samples in the ULog")
    armed = _latest(log, "vehicle_status", "arming_state", t[-1:], 0)[0] == PX4_ARMING_STATE_ARMED
    return _track(samples, path, "ulog", bool(armed))


def read_flight(path: str | Path) -> Track:
    """Read a flight log by its suffix: ``.tlog`` (MAVLink), ``.bin`` (ArduPilot dataflash),
    ``.ulg`` (PX4 ULog) or anything else as our JSONL."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"flight log {str(path)!r} does not exist")
    readers = {
        ".tlog": read_tlog,
        ".bin": read_dataflash,
        ".ulg": read_ulog,
    }
    return readers.get(path.suffix.lower(), read_jsonl)(path)
