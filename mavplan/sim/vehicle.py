"""The built-in MAVLink vehicle: one thread running the flight controller, its links and telemetry.

Time: the simulation clock runs ``speedup`` times faster than the wall clock, in fixed
physics steps. Telemetry (``telemetry``) streams at its rates in simulated time. Protocol
timers (mission re-requests) run on the wall clock, like the ground station's own timeouts
they must match.

Links: as PX4 SITL sends to the API port (14540) and to a ground station (14550) at once,
the vehicle serves a second link when given ``gcs_url``. Each link has its own telemetry
schedule and answers what is asked on it; status texts, mission progress, home and changed
parameters go out on every link.
"""

from __future__ import annotations

import math
import select
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mavplan.errors import InputError
from mavplan.geodesy import LocalFrame, Origin
from mavplan.ioutil import is_number
from mavplan.sim import telemetry
from mavplan.sim.air import Air
from mavplan.sim.autopilots import Flavour, flavour
from mavplan.sim.flight import FlightController
from mavplan.sim.incoming import COMPONENT_ID, Incoming
from mavplan.sim.link import Link, parse_url
from mavplan.sim.mission_server import MAV_MISSION_TYPE_MISSION, MissionServer, RawItem
from mavplan.sim.params import ParamStore
from mavplan.sim.tasks import NavItem
from mavplan.sim.telemetry import MSG_HOME_POSITION, MSG_MISSION_CURRENT, Streams
from mavplan.wind import CALM, Wind

DEFAULT_URL = "udpout://127.0.0.1:14540"
PHYSICS_DT_S = 0.02
MAX_CATCH_UP_WALL_S = 0.25
POLL_S = 0.005
STATUSTEXT_CHUNK = 50
"""Bytes of text one STATUSTEXT carries."""

# Where each firmware's SITL puts its vehicle unless told otherwise.
DEFAULT_HOME = {
    "px4": Origin(47.397742, 8.545594, 488.0),
    "ardupilot": Origin(-35.363262, 149.165237, 584.0),
}


@dataclass
class Port:
    """One link of the vehicle and its own telemetry schedule."""

    link: Link
    streams: Streams


@dataclass(frozen=True)
class SimStatus:
    """A consistent snapshot of the vehicle (simulated seconds, degrees, metres, m/s)."""

    t_s: float
    armed: bool
    mode: str
    """The firmware's own name of the flight mode ("AUTO.MISSION", "AUTO", "LOITER", ...)."""
    landed_state: int
    """MAV_LANDED_STATE: 1 on ground, 2 in air, 3 taking off, 4 landing."""
    ready: bool
    home_set: bool
    lat_deg: float
    lon_deg: float
    rel_alt_m: float
    x_m: float
    y_m: float
    ground_speed_m_s: float
    cruise_m_s: float
    mission_count: int
    mission_current: int
    mission_state: int
    """MISSION_STATE: 1 none, 2 not started, 3 active, 4 paused, 5 complete."""

    @classmethod
    def of(cls, v: SimVehicle) -> SimStatus:
        """The status of vehicle ``v`` now."""
        fc, s = v.fc, v.fc.s
        lat, lon = v.frame.to_geodetic(s.x, s.y)
        return cls(
            t_s=fc.t,
            armed=fc.armed,
            mode=v.flavour.mode_name(fc.mode),
            landed_state=fc.land_detector.state,
            ready=fc.ready,
            home_set=fc.home_set,
            lat_deg=float(lat),
            lon_deg=float(lon),
            rel_alt_m=s.z - fc.home[2],
            x_m=s.x,
            y_m=s.y,
            ground_speed_m_s=s.ground_speed,
            cruise_m_s=fc.cruise_m_s,
            mission_count=len(fc.mission.items),
            mission_current=fc.mission.current,
            mission_state=fc.mission.state,
        )


def parse_home(text: str) -> tuple[Origin, float]:
    """``"47.397742,8.545594,488[,90]"`` (lat_deg, lon_deg, alt_amsl_m and, as SITL's --home,
    an optional heading in compass degrees, default 0 = north) -> (Origin, heading_deg);
    InputError if bad."""
    parts = text.split(",") if isinstance(text, str) else []
    try:
        if len(parts) not in (3, 4):
            raise ValueError
        lat, lon, alt, heading = (float(v) for v in [*parts, "0"][:4])
        if not (math.isfinite(heading) and 0.0 <= heading <= 360.0):
            raise ValueError
    except ValueError:
        raise InputError(
            "--home must be LAT,LON,ALT[,HEADING] (degrees, degrees, metres, compass degrees "
            f"0..360), got {text!r}"
        ) from None
    try:
        return Origin(lat, lon, alt), heading
    except InputError as exc:
        raise InputError(f"--home {text!r}: {exc}") from None


class SimVehicle:
    """A PX4- or ArduPilot-like vehicle speaking MAVLink 2 on ``url``, run in a background thread.

    ``with SimVehicle(autopilot="px4", url="udpout://127.0.0.1:14540", speedup=20) as sim:``
    starts it; leaving the block stops it. ``gcs_url`` opens a second link beside it (PX4
    SITL's ground-station port, ``udpout://127.0.0.1:14550``), served as fully as the first.
    ``home`` is (lat_deg, lon_deg, alt_amsl_m) or an Origin, ``heading_deg`` the compass
    heading it stands in there (a fixed wing takes off along it); ``boot_s`` overrides the
    simulated seconds until GPS fix and home; ``params`` overrides parameter defaults by name.
    ``wind`` blows as SITL's SIM_WIND_SPD/SIM_WIND_DIR do (weaker below 60 m), ``gust_m_s`` adds
    SITL's turbulence of that standard deviation (SIM_WIND_TURB); either gives a multirotor its
    airframe's airspeed limit (``air``). Without them the air is still, as before.
    The true flown track is :meth:`track`.
    """

    def __init__(
        self,
        autopilot: str = "px4",
        vehicle: str = "multirotor",
        url: str = DEFAULT_URL,
        speedup: float = 1.0,
        loss: float = 0.0,
        home: Origin | tuple[float, float, float] | None = None,
        heading_deg: float = 0.0,
        seed: int = 0,
        boot_s: float | None = None,
        params: dict[str, float] | None = None,
        on_text: Callable[[float, int, str], None] | None = None,
        gcs_url: str | None = None,
        wind: Wind | None = None,
        gust_m_s: float = 0.0,
    ) -> None:
        if autopilot not in ("px4", "ardupilot"):
            raise InputError(f"--autopilot must be px4 or ardupilot, got {autopilot!r}")
        if vehicle not in ("multirotor", "fixedwing"):
            raise InputError(f"--vehicle must be multirotor or fixedwing, got {vehicle!r}")
        if not (
            isinstance(speedup, int | float) and math.isfinite(speedup) and 0.1 <= speedup <= 1000
        ):
            raise InputError(f"--speedup must be a number within 0.1..1000, got {speedup!r}")
        if not (isinstance(loss, int | float) and 0.0 <= loss < 1.0):
            raise InputError(f"--loss must be a fraction within [0, 1), got {loss!r}")
        if boot_s is not None and not (math.isfinite(boot_s) and boot_s >= 0):
            raise InputError(f"boot_s must be a non-negative number, got {boot_s!r}")
        air = _air(wind, gust_m_s, seed, vehicle)
        parse_url(url)
        if gcs_url is not None:
            parse_url(gcs_url, "--gcs-url")
        self.flavour: Flavour = flavour(autopilot, vehicle)
        if home is None:
            home = DEFAULT_HOME[autopilot]
        self.origin = home if isinstance(home, Origin) else Origin(*home)
        self.frame = LocalFrame(self.origin)
        self.url = url
        self.gcs_url = gcs_url
        self.speedup = float(speedup)
        self.loss = float(loss)
        self.seed = seed
        self.boot_s = self.flavour.boot_s if boot_s is None else float(boot_s)
        self.params = ParamStore(self.flavour.params, self.flavour.param_encoding)
        for name, value in (params or {}).items():
            if name not in self.params:
                raise InputError(f"unknown {autopilot} parameter {name!r}")
            self.params.set(name, value)
        self.fc = FlightController(self.flavour, self.params, self.origin.alt_m, air)
        self.fc.s.course = math.radians(90.0 - heading_deg)
        self.system_id = 1
        self.gps_fix = False
        self._on_text = on_text
        self._texts: list[tuple[float, int, str]] = []
        self._text_id = 0
        self.lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None
        self.ports: list[Port] = []
        self.mission_server = MissionServer(
            self.flavour,
            self.system_id,
            self.home_e7,
            self._on_mission_commit,
            booted=lambda: self.fc.t >= self.flavour.init_s,
        )
        self._incoming = Incoming(self)
        self._status = SimStatus.of(self)

    # ================================================================= life cycle
    def start(self) -> SimVehicle:
        """Open the links (InputError if a URL cannot be opened) and start the thread."""
        if self._thread is not None:
            return self
        self._open()
        self._thread = threading.Thread(target=self._run_guarded, name="mavplan-sim", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop the thread and close the links; re-raises an error the thread died of."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        self._close()
        if self._error is not None:
            error, self._error = self._error, None
            raise RuntimeError("the built-in vehicle stopped on an error") from error

    def __enter__(self) -> SimVehicle:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def join(self) -> None:
        """Block until the vehicle thread ends (Ctrl-C interrupts); re-raises its error."""
        # in short waits: a Ctrl-C the kernel hands to the vehicle thread would not wake a main
        # thread blocked for good, and Python runs signal handlers in the main thread only
        while self._thread is not None and self._thread.is_alive():
            self._thread.join(timeout=0.2)
        if self._error is not None:
            raise RuntimeError("the built-in vehicle stopped on an error") from self._error

    def _open(self) -> None:
        urls = [(self.url, self.seed), (self.gcs_url, f"{self.seed}-gcs")]
        try:
            for url, seed in urls:
                if url is not None:
                    link = Link(url, self.system_id, COMPONENT_ID, self.loss, seed)
                    self.ports.append(Port(link, Streams(self.flavour, self.params)))
        except InputError:
            self._close()
            raise

    def _close(self) -> None:
        for port in self.ports:
            port.link.close()
        self.ports = []

    # ================================================================= Python API
    def status(self) -> SimStatus:
        """The latest snapshot, taken by the vehicle thread after each step."""
        with self.lock:
            return self._status

    def track(self) -> np.ndarray:
        """True flown track, one row per 0.1 simulated s: t_s, x_m, y_m, alt_m, vx, vy, vz.

        x east and y north of home in metres (see :attr:`frame` for lat/lon), altitude above
        home, velocities in m/s (ENU).
        """
        with self.lock:
            rows = list(self.fc.track)
        return np.array(rows, dtype=float).reshape(-1, 7)

    def texts(self) -> list[tuple[float, int, str]]:
        """Every STATUSTEXT sent so far: (simulated time s, MAV_SEVERITY, text)."""
        with self.lock:
            return list(self._texts)

    def link_stats(self) -> dict[str, int]:
        """Packets sent/dropped/received on the first link and mission items the vehicle had to
        request again."""
        if not self.ports:
            return {}
        link = self.ports[0].link
        return {
            "sent": link.sent,
            "dropped_tx": link.dropped_tx,
            "received": link.received,
            "dropped_rx": link.dropped_rx,
            "mission_requests_resent": self.mission_server.requests_resent,
        }

    def wait_for(
        self, predicate: Callable[[SimStatus], bool], timeout_s: float, poll_s: float = 0.02
    ) -> bool:
        """Wait (wall seconds) until ``predicate(status())`` holds; False on timeout."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self._error is not None:
                raise RuntimeError("the built-in vehicle stopped on an error") from self._error
            if predicate(self.status()):
                return True
            time.sleep(poll_s)
        return predicate(self.status())

    def geodetic(self) -> tuple[float, float, float]:
        """Where the vehicle is: latitude, longitude (degrees) and altitude AMSL (m)."""
        s = self.fc.s
        lat, lon = self.frame.to_geodetic(s.x, s.y)
        return float(lat), float(lon), self.origin.alt_m + s.z

    def home_e7(self) -> tuple[int, int, float] | None:
        """Home as MAVLink carries it (degE7, degE7, m AMSL), or None while it is unknown."""
        if not self.fc.home_set:
            return None
        hx, hy, hz = self.fc.home
        lat, lon = self.frame.to_geodetic(hx, hy)
        return round(float(lat) * 1e7), round(float(lon) * 1e7), self.origin.alt_m + hz

    def send(self, port: Port, msg_id: int) -> bool:
        """Send message ``msg_id`` on ``port`` now; False if there is nothing to send."""
        return telemetry.send(self, port.link.mav, msg_id)

    def send_all(self, msg_id: int) -> None:
        for port in self.ports:
            self.send(port, msg_id)

    # ================================================================= loop
    def _run_guarded(self) -> None:
        try:
            self._run()
        except BaseException as exc:  # reported by stop() / wait_for()
            self._error = exc

    def _run(self) -> None:
        budget = 0.0
        last = time.monotonic()
        for text in self.flavour.banner():
            self._statustext(6, text)
        while not self._stop.is_set():
            now = time.monotonic()
            budget += min(now - last, MAX_CATCH_UP_WALL_S) * self.speedup
            last = now
            with self.lock:
                while budget >= PHYSICS_DT_S:
                    budget -= PHYSICS_DT_S
                    self.fc.step(PHYSICS_DT_S)
                    self._boot_timeline()
            self._drain_events()
            for port in self.ports:
                while (msg := port.link.receive()) is not None:
                    self._incoming.handle(msg, time.monotonic(), port)
                    self._drain_events()
            self.mission_server.tick(time.monotonic())
            for port in self.ports:
                port.streams.tick(time.monotonic(), self.fc.t, lambda m, p=port: self.send(p, m))
            with self.lock:
                self._status = SimStatus.of(self)
            fds = [fd for port in self.ports if (fd := port.link.fileno()) is not None]
            if len(fds) < len(self.ports):
                time.sleep(POLL_S)
            else:
                select.select(fds, [], [], POLL_S)

    def _boot_timeline(self) -> None:
        t = self.fc.t
        if not self.gps_fix and t >= self.boot_s * (
            0.5 if self.flavour.autopilot == "px4" else 0.3
        ):
            self.gps_fix = True
        if not self.fc.home_set and t >= self.boot_s * self.flavour.origin_at:
            self.gps_fix = True
            self.fc.set_origin()
        if not self.fc.ready and t >= self.boot_s:
            self.gps_fix = True
            self.fc.set_ready()

    def _drain_events(self) -> None:
        texts, self.mission_server.texts = self.mission_server.texts, []
        for text in texts:
            self._statustext(4, text)
        events, self.fc.events = self.fc.events, []
        for ev in events:
            kind = ev[0]
            if kind == "text":
                self._statustext(ev[1], ev[2])
            elif kind == "reached":
                for port in self.ports:
                    port.link.mav.mission_item_reached_send(ev[1])
            elif kind == "current":
                self.send_all(MSG_MISSION_CURRENT)
            elif kind == "home":
                self.send_all(MSG_HOME_POSITION)

    def _statustext(self, severity: int, text: str) -> None:
        """STATUSTEXT ``text`` on every link: over 50 bytes, as MAVLink 2 chunks of one id, as
        PX4 sends it."""
        data = text.encode()
        parts = [(data, 0, 0)]
        if len(data) > STATUSTEXT_CHUNK:
            self._text_id = self._text_id % 65535 + 1
            # a last chunk shorter than a whole one ends the text (an empty one if need be)
            parts = [
                (data[at : at + STATUSTEXT_CHUNK], self._text_id, seq)
                for seq, at in enumerate(range(0, len(data) + 1, STATUSTEXT_CHUNK))
            ]
        for port in self.ports:
            for chunk, text_id, seq in parts:
                port.link.mav.statustext_send(severity, chunk, text_id, seq)
        entry = (self.fc.t, severity, text)
        with self.lock:
            self._texts.append(entry)
        if self._on_text is not None:
            self._on_text(*entry)

    # ================================================================= missions
    def _on_mission_commit(self, mission_type: int, items: list[RawItem]) -> None:
        if mission_type == MAV_MISSION_TYPE_MISSION:
            with self.lock:
                self.fc.mission.load([_nav_item(self, it) for it in items])


def _air(wind: Wind | None, gust_m_s: float, seed: int, vehicle: str) -> Air | None:
    """The moving air of a ``vehicle`` given ``wind`` and ``gust_m_s``, or None for still
    air; InputError on a bad value."""
    if wind is not None:
        wind.validate("wind")
    if not (is_number(gust_m_s) and math.isfinite(gust_m_s) and gust_m_s >= 0.0):
        raise InputError(f"gust_m_s must be a number >= 0 (m/s), got {gust_m_s!r}")
    if wind is None and gust_m_s == 0.0:
        return None
    return Air(wind or CALM, float(gust_m_s), seed, vehicle)


def _nav_item(v: SimVehicle, it: RawItem) -> NavItem:
    """A mission item as uploaded, in the vehicle's local frame."""
    if it.x == 0 and it.y == 0:
        x = y = None
    else:
        ex, ny = v.frame.to_enu(it.x / 1e7, it.y / 1e7)
        x, y = float(ex), float(ny)
    z = it.z + v.fc.home[2] if it.frame in (3, 6) else it.z - v.origin.alt_m
    return NavItem(it.seq, it.command, it.param1, it.param2, it.param3, it.param4, x, y, z)
