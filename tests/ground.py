"""Ground-side helpers shared by the flight tests (built-in vehicle and real SITL alike): a MAVLink
UDP router with seeded loss and a cut-off per ground station, the mavplan command line in its own
process, and the check that a JSONL flight log is whole."""

from __future__ import annotations

import json
import random
import select
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

from mavplan import flightlog

NOT_LISTENING_RETRY_S = 0.5
"""A ground station found not listening is sent nothing for this long (wall seconds), so that
idle ports cost the router no time on a busy machine."""


def mavlink_frames(data: bytes) -> list[bytes]:
    """The MAVLink 1 and 2 frames a datagram holds, cut by their length fields (a frame cut
    short at the end is dropped)."""
    frames, i = [], 0
    while i + 2 <= len(data):
        magic, n = data[i], data[i + 1]
        if magic == 0xFD:
            size = 12 + n + (13 if i + 2 < len(data) and data[i + 2] & 1 else 0)
        elif magic == 0xFE:
            size = 8 + n
        else:
            i += 1  # not the start of a frame: look further
            continue
        if i + size > len(data):
            break
        frames.append(data[i : i + size])
        i += size
    return frames


class Router:
    """A MAVLink UDP router, as mavlink-router or ``mavproxy --out`` run it: the vehicle sends to
    :attr:`port` (``port`` = 0: one the OS picks); every datagram goes on to each ground-station
    port, their answers go back to the vehicle; everything the vehicle sent is recorded to a .tlog
    (8-byte big-endian µs timestamp before each message), as QGroundControl and MAVProxy write it.
    Messages are only cut apart by their length fields on the way (decoding every one of a
    sped-up PX4's would slow the forwarding on a busy machine); pymavlink reads the .tlog.

    ``loss`` maps a ground-station port to the fraction of datagrams dropped each way between it
    and the vehicle (seeded by ``seed`` and the port); :meth:`cut` stops all traffic with one, as
    when its radio goes out of range. :attr:`dropped` counts the drops per (port, direction)."""

    def __init__(
        self,
        gcs_ports: list[int],
        tlog: Path,
        *,
        port: int = 0,
        loss: dict[int, float] | None = None,
        seed: int = 0,
    ) -> None:
        self.vehicle = self._socket(port)
        self.port = self.vehicle.getsockname()[1]
        self.gcs = {p: (self._socket(), ("127.0.0.1", p)) for p in gcs_ports}
        self.loss = dict(loss or {})
        self._rng = {(p, d): random.Random(f"{seed}-{p}-{d}") for p in gcs_ports for d in "ud"}
        self.dropped = {(p, d): 0 for p in gcs_ports for d in ("up", "down")}
        self._cut: set[int] = set()
        self.vehicle.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
        self.tlog = tlog.open("wb")
        self.vehicle_addr = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    @staticmethod
    def _socket(port: int = 0) -> socket.socket:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1" if port == 0 else "0.0.0.0", port))
        return s

    def cut(self, gcs_port: int) -> None:
        """From now on nothing passes between the vehicle and the ground station on ``gcs_port``."""
        self._cut.add(gcs_port)

    def _passes(self, gcs_port: int, direction: str) -> bool:
        """Whether one datagram to ("down") or from ("up") that ground station gets through."""
        if gcs_port in self._cut:
            return False
        loss = self.loss.get(gcs_port, 0.0)
        if loss and self._rng[gcs_port, direction[0]].random() < loss:
            self.dropped[gcs_port, direction] += 1
            return False
        return True

    def _run(self) -> None:
        owner = {s: p for p, (s, _) in self.gcs.items()}
        socks = [self.vehicle, *owner]
        silent_until = dict.fromkeys(self.gcs, 0.0)
        while not self._stop.is_set():
            for s in select.select(socks, [], [], 0.05)[0]:
                try:
                    data, addr = s.recvfrom(65535)
                except OSError:  # a ground station not listening (yet): ICMP unreachable
                    silent_until[owner[s]] = time.monotonic() + NOT_LISTENING_RETRY_S
                    continue
                if s is self.vehicle:
                    self.vehicle_addr = addr
                    stamp = struct.pack(">Q", int(time.time() * 1e6))
                    self.tlog.write(b"".join(stamp + m for m in mavlink_frames(data)))
                    now = time.monotonic()
                    for p, (g, dest) in self.gcs.items():
                        if now >= silent_until[p] and self._passes(p, "down"):
                            try:
                                g.sendto(data, dest)
                            except OSError:
                                silent_until[p] = now + NOT_LISTENING_RETRY_S
                elif self.vehicle_addr is not None and self._passes(owner[s], "up"):
                    self.vehicle.sendto(data, self.vehicle_addr)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5.0)
        self.tlog.close()
        for s in [self.vehicle, *(g for g, _ in self.gcs.values())]:
            s.close()


def assert_valid_log(path: Path) -> list[dict]:
    """Every line of the JSONL log is a whole sample and the file ends with a whole line."""
    text = path.read_text(encoding="utf-8")
    assert text.endswith("\n")
    lines = text.splitlines()
    samples = [flightlog.FlightSample.from_json(line) for line in lines]
    t = [s.t_s for s in samples]
    assert t == sorted(t)
    return [json.loads(line) for line in lines]


def mavplan_process(*args: str) -> subprocess.Popen:
    """The mavplan command line in its own process (stdout and stderr piped, text)."""
    return subprocess.Popen(
        [sys.executable, "-m", "mavplan.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for_lines(path: Path, n: int, timeout_s: float, proc: subprocess.Popen) -> int:
    """Wait (wall seconds) until ``path`` has ``n`` lines, while ``proc`` keeps running."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if path.exists() and (count := path.read_bytes().count(b"\n")) >= n:
            return count
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    raise AssertionError(f"{path} did not reach {n} lines in {timeout_s} s")
