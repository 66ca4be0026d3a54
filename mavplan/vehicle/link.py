"""One MAVSDK session with one autopilot: connect, wait for its heartbeat, tell PX4 from ArduPilot.

MAVSDK 4.x (ctypes over libcmavsdk), asyncio flavour: ``mavsdk.asyncio``. Its configuration must be
built with ``Configuration.create_with_component_type`` (constructing ``Configuration`` directly
crashes), and its plugins wrap one ``System`` each.
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import math
from typing import TYPE_CHECKING, Any

from mavplan.errors import InputError, LinkError

if TYPE_CHECKING:
    from collections.abc import AsyncIterator

    from mavplan.items import Firmware, VehicleKind

SCHEMES = ("udpin", "udpout", "tcpin", "tcpout", "serial", "serial_flowcontrol")
DEFAULT_TIMEOUT_S = 10.0
MAV_STATE_BOOT = 1
MAVSDK_DEFAULT_TIMEOUT_S = 0.5
"""MAVSDK's wait for each answer before it retries."""
ARDUPILOT_UPLOAD_TIMEOUT_S = 1.5
"""The same during a mission upload to ArduPilot. There MAVSDK does not resend an item but waits
for the vehicle to request it again, which ArduPilot does after 1 s (PX4 after 0.25 s): with the
default, one lost item or request used up most of MAVSDK's retries."""


def check_url(url: str) -> str:
    """Return ``url`` if MAVSDK can open it (``udpin://host:port``, ``udpout://host:port``,
    ``tcpout://host:port``, ``serial:///dev/ttyX:baud``); InputError otherwise."""
    scheme, sep, rest = url.partition("://")
    if not sep or scheme not in SCHEMES or not rest:
        raise InputError(
            f"--connect {url!r} is not a MAVLink URL: use one of "
            + ", ".join(f"{s}://" for s in SCHEMES)
            + " (e.g. udpin://0.0.0.0:14540, tcpout://127.0.0.1:5760, serial:///dev/ttyUSB0:57600)"
        )
    if scheme.startswith(("udp", "tcp")):
        host, colon, port = rest.rpartition(":")
        if not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
            raise InputError(f"--connect {url!r}: expected {scheme}://HOST:PORT")
    return url


def _set_message_timeout(mavsdk: Any, timeout_s: float) -> None:
    """``Mavsdk::set_timeout_s`` through the C API (``mavsdk_set_timeout_s``), which the Python
    wrapper of MAVSDK 4.x does not expose. It reaches into the wrapper's internals (tested with
    4.1): where a release has moved them, MAVSDK keeps its own timeout and lossy uploads retry
    whole transfers instead."""
    import ctypes

    try:
        from mavsdk.cmavsdk_loader import _cmavsdk_lib

        set_timeout = _cmavsdk_lib.mavsdk_set_timeout_s
        handle = mavsdk._mavsdk._handle
    except (ImportError, AttributeError):
        return
    set_timeout.argtypes = [ctypes.c_void_p, ctypes.c_double]
    set_timeout.restype = None
    set_timeout(handle, timeout_s)


@functools.cache
def _quiet_mavsdk() -> None:
    """Give MAVSDK ``_quiet_mavsdk_log`` as its log callback, once per process: each
    ``log_subscribe`` frees the callback before it, which another link's MAVSDK thread may be
    calling at that moment (a fleet's second link crashed the process so, 1 run in 6)."""
    from mavsdk import log_subscribe

    log_subscribe(_quiet_mavsdk_log)


def _quiet_mavsdk_log(level: Any, message: str, file: str | None, line: int) -> bool:
    """MAVSDK log callback: keep warnings and errors, drop its debug and info chatter (and the
    error a UDP connection logs when it is closed while receiving)."""
    from mavsdk import LogLevel

    return level < LogLevel.WARN or "Bad file descriptor" in message


class Link:
    """``async with Link(url, timeout_s) as link``: a connected autopilot with its plugins.

    On entry it waits at most ``timeout_s`` seconds for an autopilot heartbeat and raises
    LinkError when none comes. ``firmware`` is "px4" or "ardupilot" from the heartbeat's
    autopilot type; ``vehicle`` "multirotor" or "fixedwing". An ArduPilot that is still
    initialising (heartbeat state MAV_STATE_BOOT: it refuses missions with "Only 0 items are
    supported") is waited for, as long again.
    """

    def __init__(self, url: str, timeout_s: float = DEFAULT_TIMEOUT_S) -> None:
        self.url = check_url(url)
        self.timeout_s = float(timeout_s)
        self.firmware: Firmware = "px4"
        self.vehicle: VehicleKind = "multirotor"
        self._mavsdk: Any = None
        self._plugins: dict[str, Any] = {}
        self.system: Any = None

    async def __aenter__(self) -> Link:
        from mavsdk.asyncio import ComponentType, Configuration, Mavsdk, MavsdkConnectionError

        _quiet_mavsdk()
        config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        self._mavsdk = Mavsdk(config)
        try:
            await self._mavsdk.add_any_connection(self.url)
        except MavsdkConnectionError as exc:
            self._close()
            raise LinkError(f"cannot open {self.url}: {exc}") from None
        try:
            self.system = await self._mavsdk.first_autopilot(timeout_s=self.timeout_s)
            if self.system is None:
                raise LinkError(
                    f"no autopilot heartbeat on {self.url} within {self.timeout_s:g} s "
                    "(is the vehicle or SITL running and sending to this address?)"
                )
            await self._identify()
        except BaseException:
            self._close()
            raise
        return self

    async def __aexit__(self, *exc: object) -> None:
        self._close()

    def _close(self) -> None:
        if self._mavsdk is not None:
            self.system = None
            self._plugins.clear()
            self._mavsdk.destroy()
            self._mavsdk = None

    async def _identify(self) -> None:
        from mavsdk.asyncio import Autopilot, Vehicle

        autopilot = Autopilot.UNKNOWN
        for _ in range(20):  # the heartbeat that revealed the system normally carries it
            autopilot = await self.system.autopilot_type()
            if autopilot != Autopilot.UNKNOWN:
                break
            await asyncio.sleep(0.1)
        if autopilot == Autopilot.PX4:
            self.firmware = "px4"
        elif autopilot == Autopilot.ARDUPILOT:
            self.firmware = "ardupilot"
        else:
            raise LinkError(
                f"the system on {self.url} is neither PX4 nor ArduPilot "
                f"(autopilot type {autopilot.name}); mavplan flies only those two"
            )
        kind = await self.system.vehicle_type()
        self.vehicle = "fixedwing" if kind == Vehicle.FIXED_WING else "multirotor"
        if self.firmware == "ardupilot":
            await self._wait_booted()

    async def _heartbeats(self) -> AsyncIterator[dict[str, Any]]:
        """The vehicle's HEARTBEAT fields (a dict), one as each comes; LinkError when none comes
        for ``timeout_s``."""
        import json

        stream = self.mavlink_direct.subscribe_message("HEARTBEAT")
        target = await self.system.get_system_id()
        try:
            while True:
                try:
                    m = await asyncio.wait_for(anext(stream), self.timeout_s)
                except TimeoutError:
                    raise LinkError(
                        f"no heartbeat from {self.name} on {self.url} for {self.timeout_s:g} s"
                    ) from None
                if m.system_id == target:
                    yield json.loads(m.fields_json)
        finally:
            await stream.aclose()

    async def _wait_booted(self) -> None:
        beats = self._heartbeats()
        try:
            async with asyncio.timeout(self.timeout_s):
                async for beat in beats:
                    if beat["system_status"] != MAV_STATE_BOOT:
                        return
        except (TimeoutError, LinkError):
            raise LinkError(
                f"ArduPilot on {self.url} was still initialising after {self.timeout_s:g} s"
            ) from None
        finally:
            await beats.aclose()

    async def wait_vehicle_seconds(self, seconds: float) -> None:
        """Wait until at least ``seconds`` of the vehicle's own time have passed, counted in its
        heartbeats (one a second of its clock, which a sped-up SITL runs fast): the first may
        come at once, each next one a vehicle second later. LinkError when they stop."""
        beats = self._heartbeats()
        try:
            for _ in range(math.ceil(seconds) + 1):
                await anext(beats)
        finally:
            await beats.aclose()

    @contextlib.contextmanager
    def mission_upload_timeouts(self):
        """Within, on ArduPilot: MAVSDK waits ARDUPILOT_UPLOAD_TIMEOUT_S for each answer."""
        if self.firmware != "ardupilot":
            yield
            return
        _set_message_timeout(self._mavsdk, ARDUPILOT_UPLOAD_TIMEOUT_S)
        try:
            yield
        finally:
            if self._mavsdk is not None:
                _set_message_timeout(self._mavsdk, MAVSDK_DEFAULT_TIMEOUT_S)

    @property
    def name(self) -> str:
        """ "PX4" or "ArduPilot", for messages."""
        return "PX4" if self.firmware == "px4" else "ArduPilot"

    # Plugins are created on first use; each wraps this link's system.
    def _plugin(self, name: str, factory: Any) -> Any:
        if self.system is None:
            raise LinkError(f"the link to {self.url} is closed")
        if name not in self._plugins:
            self._plugins[name] = factory(self.system)
        return self._plugins[name]

    @property
    def mission_raw(self) -> Any:
        from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync

        return self._plugin("mission_raw", MissionRawAsync)

    @property
    def param(self) -> Any:
        from mavsdk.asyncio.plugins.param import ParamAsync

        return self._plugin("param", ParamAsync)

    @property
    def action(self) -> Any:
        from mavsdk.asyncio.plugins.action import ActionAsync

        return self._plugin("action", ActionAsync)

    @property
    def telemetry(self) -> Any:
        from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

        return self._plugin("telemetry", TelemetryAsync)

    @property
    def events(self) -> Any:
        from mavsdk.asyncio.plugins.events import EventsAsync

        return self._plugin("events", EventsAsync)

    @property
    def mavlink_direct(self) -> Any:
        from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync

        return self._plugin("mavlink_direct", MavlinkDirectAsync)
