"""The vehicle's MAVLink 2 link: URL parsing, a pymavlink connection, and packet loss.

URLs follow MAVSDK's spelling: ``udpout://HOST:PORT`` sends to a ground station listening
there (PX4 SITL's default, ``udpout://127.0.0.1:14540``), ``udpin://HOST:PORT`` listens and
answers whoever sends first, ``tcpin://HOST:PORT`` accepts one TCP client (ArduPilot SITL's
``tcp:5760``). pymavlink's ``udpout:HOST:PORT`` spelling is accepted too.

Loss drops each packet with probability ``loss`` in each direction, from seeded generators,
after framing: the sequence numbers the peer sees show the gaps, as on a real radio link.
"""

from __future__ import annotations

import random
import socket

from mavplan.errors import InputError

SCHEMES = ("udpout", "udpin", "tcpin")


def parse_url(url: str, option: str = "--url") -> tuple[str, str, int]:
    """``"udpout://127.0.0.1:14540"`` -> ("udpout", "127.0.0.1", 14540); InputError naming
    ``option`` if bad."""
    if not isinstance(url, str) or ":" not in url:
        raise InputError(f"{option} must look like udpout://HOST:PORT, got {url!r}")
    scheme, rest = url.split(":", 1)
    rest = rest[2:] if rest.startswith("//") else rest
    if scheme not in SCHEMES:
        raise InputError(
            f"{option} scheme must be one of {', '.join(s + '://' for s in SCHEMES)}, got {url!r}"
        )
    host, sep, port_text = rest.rpartition(":")
    if not sep or not host:
        raise InputError(f"{option} needs HOST:PORT after {scheme}://, got {url!r}")
    try:
        port = int(port_text)
    except ValueError:
        raise InputError(f"{option} port must be a number, got {port_text!r} in {url!r}") from None
    if not 1 <= port <= 65535:
        raise InputError(f"{option} port must be within 1..65535, got {port} in {url!r}")
    return scheme, host, port


def free_udp_port(host: str = "127.0.0.1") -> int:
    """A UDP port on ``host`` that nothing is bound to right now (the OS picks it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


class Link:
    """A pymavlink connection speaking MAVLink 2 (ardupilotmega dialect) with injected loss."""

    def __init__(
        self, url: str, system_id: int, component_id: int, loss: float, seed: int | str
    ) -> None:
        from pymavlink import mavutil
        from pymavlink.dialects.v20 import ardupilotmega as mavlink2

        scheme, host, port = parse_url(url)
        if not 0.0 <= loss < 1.0:
            raise InputError(f"--loss must be within [0, 1), got {loss!r}")
        try:
            self.conn = mavutil.mavlink_connection(
                f"{scheme}:{host}:{port}",
                source_system=system_id,
                source_component=component_id,
            )
        except OSError as exc:
            raise InputError(f"cannot open {url}: {exc.strerror or exc}") from None
        # MAVLink 2 on this connection only, without switching pymavlink's global dialect.
        self.conn.mav = mavlink2.MAVLink(self.conn, srcSystem=system_id, srcComponent=component_id)
        self.conn.mav.robust_parsing = True
        self.conn.WIRE_PROTOCOL_VERSION = "2.0"
        self.conn.first_byte = False
        self.mav = self.conn.mav
        self.mavlink = mavlink2
        self.loss = loss
        self._rx_rng = random.Random(f"{seed}-rx")
        self._tx_rng = random.Random(f"{seed}-tx")
        self.sent = self.dropped_tx = self.received = self.dropped_rx = 0
        write = self.conn.write

        def lossy_write(buf: bytes) -> None:
            self.sent += 1
            if self.loss and self._tx_rng.random() < self.loss:
                self.dropped_tx += 1
                return
            write(buf)

        self.conn.write = lossy_write

    def fileno(self) -> int | None:
        """File descriptor to wait on, or None if there is none yet (TCP before a client)."""
        fd = getattr(self.conn, "fd", None)
        return fd if isinstance(fd, int) and fd >= 0 else None

    def receive(self):
        """Next received message that survived the loss, or None if nothing is waiting."""
        while True:
            msg = self.conn.recv_msg()
            if msg is None:
                return None
            if msg.get_type() == "BAD_DATA":
                continue
            self.received += 1
            if self.loss and self._rx_rng.random() < self.loss:
                self.dropped_rx += 1
                continue
            return msg

    def close(self) -> None:
        self.conn.close()
