"""Real autopilots for the tests: a SITL build started through our own ``sitl/`` launchers.

``MAVPLAN_SITL_DIR`` names a folder of builds laid out like ``../shared/sitl``
(``ardupilot/bin/arducopter``, ``ardupilot/bin/arduplane``, ``px4/bin/px4`` with ``px4/etc``);
``.ci/run`` sets it when that folder exists. Each autopilot runs in its own temporary working
directory, in its own process group, on an instance number whose ports are free and which no
other test process holds (a lock file per instance), and is stopped by its process group. When
the code using it fails, its logs (PX4's own ``px4.log`` too) are kept: the error names where.
``autopilots`` starts a fleet side by side the same way (one per mission file, each at its
mission's home), launched at once and waited for together; all are stopped, each by its own
process group, and when anything fails every one's logs are kept.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator, Sequence
from concurrent import futures
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import pytest

SITL_ENV = "MAVPLAN_SITL_DIR"
LAUNCHERS = Path(__file__).resolve().parent.parent / "sitl"
READY_TIMEOUT_S = 60.0
"""Wall seconds from launch to a ready autopilot (heartbeat, GPS fix, EKF position, home)."""

# name: (launcher, first arguments, build file under MAVPLAN_SITL_DIR, environment variable)
BUILDS = {
    "arducopter": ("ardupilot.sh", ["copter"], "ardupilot/bin/arducopter", "ARDUPILOT_DIR"),
    "arduplane": ("ardupilot.sh", ["plane"], "ardupilot/bin/arduplane", "ARDUPILOT_DIR"),
    "arduplane-jet": ("ardupilot.sh", ["plane-jet"], "ardupilot/bin/arduplane", "ARDUPILOT_DIR"),
    "px4": ("px4_sih.sh", [], "px4/bin/px4", "PX4_AUTOPILOT_DIR"),
    "px4-plane": ("px4_sih.sh", ["--vehicle", "fixedwing"], "px4/bin/px4", "PX4_AUTOPILOT_DIR"),
}


def build_dir(name: str) -> Path:
    """The folder of the build ``name`` (e.g. MAVPLAN_SITL_DIR/ardupilot); skips the calling
    test, with the reason, when it is not given."""
    root = os.environ.get(SITL_ENV)
    if not root:
        pytest.skip(f"real SITL: set {SITL_ENV} to a folder of SITL builds (as ../shared/sitl)")
    binary = Path(root) / BUILDS[name][2]
    if not os.access(binary, os.X_OK):
        pytest.skip(f"real SITL: no {name} build at {binary}")
    return binary.parent.parent


def _ports(name: str, instance: int) -> list[tuple[int, int]]:
    """(socket type, port) the autopilot instance binds or that we listen on for it."""
    if name.startswith("px4"):
        udp = [14540 + instance, 14580 + instance, 18570 + instance]
        return [(socket.SOCK_DGRAM, p) for p in udp]
    base = 5760 + 10 * instance
    tcp = [(socket.SOCK_STREAM, p) for p in (base, base + 2, base + 3)]
    udp = [(socket.SOCK_DGRAM, p + 10 * instance) for p in (5501, 9002)]  # RC in, simulator
    return tcp + udp


def _free(kind: int, port: int) -> bool:
    with socket.socket(socket.AF_INET, kind) as s:
        try:
            s.bind(("0.0.0.0", port))
        except OSError:
            return False
    return True


FIRST_INSTANCE = 4
"""The lowest instance number a test takes: above those the README's commands start (0 for one
vehicle, 1-3 for its fleet, on PX4's udp 14541-14543 and ArduPilot's tcp 5770-5790), where a
user's own vehicles run by hand; test_readme holds 1-3 while it flies its fleet of built-in
vehicles there (``holding_instances``), which once took over a test's two PX4s mid-flight."""
LAST_INSTANCE = {"px4": 9, "ardupilot": 99}
"""PX4 SITL sends the API link of every instance above 9 to one port, 14549 (px4-rc.mavlink)."""


def _instance_lock(family: str, instance: int) -> Path:
    """The lock file a test holds while it runs ``family``'s ("px4", "ardupilot") instance."""
    return Path(tempfile.gettempdir()) / f"mavplan-sitl-{family}-{instance}.lock"


@contextlib.contextmanager
def holding_instances(family: str, instances: Sequence[int]) -> Iterator[None]:
    """Hold ``family``'s SITL ``instances`` (waiting for each) while the block runs: a test
    whose own vehicles use their ports (the README's fleet of built-in vehicles on PX4's
    14540+N) keeps every SITL test off them."""
    with contextlib.ExitStack() as stack:
        for instance in instances:
            fh = stack.enter_context(_instance_lock(family, instance).open("w"))
            fcntl.flock(fh, fcntl.LOCK_EX)
        yield


_ALONE_LOCK = Path(tempfile.gettempdir()) / "mavplan-sitl-alone.lock"
_alone_held = threading.Lock()
_alone_depth = 0
_alone_file = None


@contextlib.contextmanager
def _alone() -> Iterator[None]:
    """While this process runs real autopilots, every other test process (the other xdist
    worker, a benchmark) waits before starting its own: SITL builds side by side on two cores
    fall far behind their speed-up, a PX4's transfers then time out in MAVSDK's wall-clock
    time, and a ground station falling behind three sped-up ArduCopters' telemetry sees their
    landings minutes late. Held again by the same process (two fixtures' autopilots at once),
    it is let go when the last is stopped."""
    global _alone_depth, _alone_file
    with _alone_held:
        if _alone_depth == 0:
            _alone_file = _ALONE_LOCK.open("w")
            fcntl.flock(_alone_file, fcntl.LOCK_EX)
        _alone_depth += 1
    try:
        yield
    finally:
        with _alone_held:
            _alone_depth -= 1
            if _alone_depth == 0:
                _alone_file.close()
                _alone_file = None


@contextlib.contextmanager
def _instance(name: str) -> Iterator[int]:
    """An instance number (FIRST_INSTANCE..LAST_INSTANCE) held for us alone, with all its ports
    free."""
    family = "px4" if name.startswith("px4") else "ardupilot"
    for instance in range(FIRST_INSTANCE, LAST_INSTANCE[family] + 1):
        fh = _instance_lock(family, instance).open("w")
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            continue
        try:
            if all(_free(k, p) for k, p in _ports(name, instance)):
                yield instance
                return
        finally:
            fh.close()
    raise RuntimeError(f"no free SITL instance for {name}")


PATH = f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"
"""The launchers' PATH: this Python first (the mission reader of sitl/_home.sh runs it)."""

ORPHANED = ["setpriv", "--pdeathsig", "TERM"] if shutil.which("setpriv") else []
"""Run before each launcher: it is sent SIGTERM when the thread that started it dies, so that
a test process that crashes (MAVSDK can abort it) leaves no autopilot running (util-linux's
setpriv, where there is one)."""

GCS_LOCK = Path(tempfile.gettempdir()) / "mavplan-udp-14550.lock"
"""Every PX4 SITL instance sends its ground-station link to udp 14550, QGroundControl's port:
each holds this lock shared while it runs, and a test that listens there takes it exclusive."""


@contextlib.contextmanager
def gcs_port(exclusive: bool) -> Iterator[None]:
    """Hold GCS_LOCK, shared (a PX4 SITL sending to udp 14550) or ``exclusive`` (listening)."""
    with GCS_LOCK.open("a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH)
        yield


@dataclass
class Autopilot:
    """A running real autopilot: its MAVLink URL for MAVSDK, working directory and process."""

    name: str
    url: str
    workdir: Path
    process: subprocess.Popen
    instance: int
    output: Path
    home: tuple[float, float, float] = (0.0, 0.0, 0.0)
    terminated: bool = field(default=False)
    stopped: bool = field(default=False)

    @property
    def firmware(self) -> str:
        return "px4" if self.name.startswith("px4") else "ardupilot"

    def logs(self) -> list[Path]:
        """The flight logs it has written: dataflash .BIN (ArduPilot) or ULog .ulg (PX4)."""
        pattern = "log/*/*.ulg" if self.firmware == "px4" else "logs/*.BIN"
        return sorted(self.workdir.glob(pattern))

    def terminate(self) -> None:
        """Send SIGTERM to its process group once, without waiting (``stop`` waits)."""
        if not self.terminated:
            self.terminated = True
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.process.pid, signal.SIGTERM)

    def stop(self) -> None:
        """Stop its process group (SIGTERM, then SIGKILL after 10 s)."""
        if self.stopped:
            return
        self.stopped = True
        self.terminate()
        try:
            self.process.wait(10)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait()


def _tail(path: Path, lines: int = 30) -> str:
    return "\n".join(path.read_text(errors="replace").splitlines()[-lines:])


def _wait_ready(ap: Autopilot, deadline: float) -> None:
    """Heartbeat, a 3D GPS fix, (ArduPilot) an EKF horizontal position, and a home position,
    seen on the autopilot's own MAVLink port with pymavlink; the port is closed afterwards."""
    from pymavlink import mavutil

    address = (
        f"udpin:0.0.0.0:{14540 + ap.instance}"
        if ap.firmware == "px4"
        else f"tcp:127.0.0.1:{5760 + 10 * ap.instance}"
    )
    while True:
        try:
            conn = mavutil.mavlink_connection(address, source_system=254, retries=0)
            break
        except OSError:
            if ap.process.poll() is not None or time.monotonic() > deadline:
                output = _tail(ap.output)
                raise RuntimeError(f"{ap.name} opened no MAVLink port:\n{output}") from None
            time.sleep(0.2)
    try:
        need = {"heartbeat", "gps", "home"} | ({"ekf"} if ap.firmware == "ardupilot" else set())
        asked = 0.0
        while need:
            if ap.process.poll() is not None:
                raise RuntimeError(f"{ap.name} exited:\n{_tail(ap.output)}")
            if time.monotonic() > deadline:
                missing = ", ".join(sorted(need))
                raise RuntimeError(f"{ap.name} not ready (no {missing}):\n{_tail(ap.output)}")
            if "heartbeat" not in need and time.monotonic() - asked > 1.0:
                asked = time.monotonic()
                conn.mav.request_data_stream_send(conn.target_system, 0, 0, 4, 1)
                conn.mav.command_long_send(
                    conn.target_system,
                    0,
                    512,
                    0,
                    242,
                    0,
                    0,
                    0,
                    0,
                    0,
                    0,  # REQUEST_MESSAGE HOME
                )
            msg = conn.recv_match(blocking=True, timeout=0.5)
            if msg is None:
                continue
            kind = msg.get_type()
            if kind == "HEARTBEAT" and msg.autopilot != 8:  # not a MAV_AUTOPILOT_INVALID GCS
                need.discard("heartbeat")
            elif kind == "GPS_RAW_INT" and msg.fix_type >= 3:
                need.discard("gps")
            elif kind == "EKF_STATUS_REPORT" and msg.flags & 16:  # EKF_POS_HORIZ_ABS
                need.discard("ekf")
            elif kind == "HOME_POSITION":
                ap.home = (msg.latitude * 1e-7, msg.longitude * 1e-7, msg.altitude * 1e-3)
                need.discard("home")
    finally:
        conn.close()


def _wait_launcher(ap: Autopilot, deadline: float) -> None:
    """Until the launcher prints its "ready" line: px4_sih.sh checks sitl/px4/speed.params (and
    sets those an older PX4 did not take at its start) only once PX4 answers, after its MAVLink
    is up, so a speed set before then could be overwritten."""
    while not any(line.startswith("ready") for line in ap.output.read_text().splitlines()):
        if ap.process.poll() is not None or time.monotonic() > deadline:
            raise RuntimeError(f"{ap.name}: its launcher never said ready:\n{_tail(ap.output)}")
        time.sleep(0.1)


@contextlib.contextmanager
def autopilot(
    name: str,
    home: tuple[float, float, float] | None = None,
    *,
    mission: Path | None = None,
    speedup: float = 5.0,
    heading_deg: float = 0.0,
    ready: bool = True,
    defaults: Sequence[Path] = (),
) -> Iterator[Autopilot]:
    """Start the real autopilot ``name`` (a key of BUILDS) at ``home`` (lat, lon in degrees, alt
    m AMSL; ArduPilot in ``heading_deg``) or at the home and heading of the mission file
    ``mission`` (the launcher's --mission) through its ``sitl/`` launcher, wait until it is
    ready (unless ``ready`` is False: then only until its MAVLink port is open), yield it, and
    stop it. ``defaults``: parameter files an ArduPilot build loads after its own
    (``ardupilot.sh --defaults``), as SIM_WIND_*."""
    if mission is not None:
        where = ["--mission", str(mission)]
    else:
        lat, lon, alt = home
        where = ["--home", f"{lat:.7f},{lon:.7f},{alt:.2f}"]
        if BUILDS[name][0] == "ardupilot.sh":
            where[1] += f",{heading_deg:g}"
    with _started([(name, where)], speedup, ready, defaults) as (ap,):
        yield ap


@contextlib.contextmanager
def autopilots(
    name: str, missions: Sequence[Path], *, speedup: float = 5.0, ready: bool = True
) -> Iterator[list[Autopilot]]:
    """Several real autopilots ``name`` side by side, one at the home and heading of each mission
    file of ``missions`` (in that order), each on an instance number of its own: all launched
    at once and waited for together, yielded, and all stopped (see ``autopilot``)."""
    with _started([(name, ["--mission", str(m)]) for m in missions], speedup, ready, ()) as aps:
        yield aps


@contextlib.contextmanager
def _started(
    starts: Sequence[tuple[str, list[str]]],
    speedup: float,
    ready: bool,
    defaults: Sequence[Path],
) -> Iterator[list[Autopilot]]:
    """Each (build name, launcher arguments placing it) of ``starts`` launched, then waited for
    (in threads: the launches boot at once), yielded and stopped by its process group; when
    anything fails, every one's logs are kept and the error names where."""
    with contextlib.ExitStack() as stack:
        stack.enter_context(_alone())
        aps: list[Autopilot] = []
        try:
            for name, where in starts:
                aps.append(_launch(stack, name, where, speedup, defaults))
            if ready:
                _wait_all(aps, time.monotonic() + READY_TIMEOUT_S)
            yield aps
        except Exception as exc:
            _stop_all(aps)
            for ap in aps:
                exc.add_note(f"{ap.name} {ap.instance}'s own logs are kept in {_keep_logs(ap)}")
            raise
        finally:
            _stop_all(aps)


def _wait_all(aps: Sequence[Autopilot], deadline: float) -> None:
    """Until every one of ``aps`` is ready (``_wait_ready``, ``_wait_launcher``), each waited
    for in a thread of its own; the first to fail stops them all, and its error is raised."""

    def wait(ap: Autopilot) -> None:
        _wait_ready(ap, deadline)
        _wait_launcher(ap, deadline)

    with ThreadPoolExecutor(len(aps)) as pool:
        waits = [pool.submit(wait, ap) for ap in aps]
        done, _ = futures.wait(waits, return_when=futures.FIRST_EXCEPTION)
        failed = [w.exception() for w in waits if w in done and w.exception()]
        if failed:
            _stop_all(aps)  # the others' waits then end at once
    if failed:
        raise failed[0]


def _stop_all(aps: Sequence[Autopilot]) -> None:
    """Stop every autopilot of ``aps``: all told at once, then each waited for."""
    for ap in aps:
        ap.terminate()
    for ap in aps:
        ap.stop()


def _launch(
    stack: contextlib.ExitStack,
    name: str,
    where: list[str],
    speedup: float,
    defaults: Sequence[Path],
) -> Autopilot:
    """Launch ``name`` through its launcher placed by ``where`` (--home or --mission), on a free
    instance number and in a working directory that ``stack`` holds and then deletes."""
    launcher, first_args, _, env_name = BUILDS[name]
    if defaults and launcher != "ardupilot.sh":
        raise ValueError(f"{name}: only ArduPilot builds take extra defaults files")
    build = build_dir(name)
    instance = stack.enter_context(_instance(name))
    if name.startswith("px4"):
        stack.enter_context(gcs_port(exclusive=False))
    work = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix=f"{name}-")))
    if launcher == "ardupilot.sh":
        url = f"tcpout://127.0.0.1:{5760 + 10 * instance}"
    else:
        url = f"udpin://0.0.0.0:{14540 + instance}"
    output = work / "launcher.log"
    cmd = [
        *ORPHANED,
        "bash",
        str(LAUNCHERS / launcher),
        *first_args,
        *where,
        *("--speedup", f"{speedup:g}"),
        *("--instance", str(instance)),
        *("--workdir", str(work)),
        *(arg for f in defaults for arg in ("--defaults", str(f))),
    ]
    with output.open("w") as out:
        process = subprocess.Popen(
            cmd,
            # the launcher reads a mission with this Python's mavplan
            env={**os.environ, "PATH": PATH, env_name: str(build)},
            stdin=subprocess.DEVNULL,
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
    ap = Autopilot(name, url, work, process, instance, output)
    stack.callback(ap.stop)  # before its folder and instance are let go
    return ap


def _keep_logs(ap: Autopilot) -> Path:
    """A new folder beside the working directory (which is deleted) holding copies of its
    ``*.log`` files: the launcher's output and, for PX4, PX4's own ``px4.log``."""
    kept = Path(tempfile.mkdtemp(prefix=f"{ap.name}-logs-"))
    for log in ap.workdir.glob("*.log"):
        shutil.copy(log, kept)
    return kept
