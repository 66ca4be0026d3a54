"""The README's shell blocks as commands a test can run, and a shell that runs them as a user would.

A user reads README.md from the top and types each ```sh block's commands at the repository's
root. :func:`commands` gives those commands in order; :class:`Shell` runs them in a temporary
copy of that root (the repository's files linked in, its outputs kept apart), with the
``mavplan`` of this tree first on PATH. What a command's own comment says decides how it runs:

- ``# terminal 1 ...``: the vehicle. It runs in the background, is waited for until it says it
  is up (the launchers' ``ready`` line, the built-in vehicle's first line), and runs until the
  next vehicle in terminal 1 starts or the shell closes; it is then stopped as a user stops it,
  by a Ctrl-C (SIGINT) to its process group.
- ``# terminal N: vehicle ...`` (N > 1): one more vehicle of a fleet, beside those running, started
  and stopped as the one in terminal 1.
- ``... Ctrl-C ...``: a command that runs until the user stops it (``mavplan log``). It runs
  until it says that it is running (its line naming Ctrl-C), a few seconds more, and is then
  interrupted; it must exit 0.
- ``# example ...``: a line to copy with one's own file (a QGroundControl log): not run.
- anything else runs to its end and must exit 0.

``make TARGET`` runs the Makefile's recipe for TARGET in the installed environment (the
bootstrap of ``.venv`` before it is not repeated).
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from sitl import _tail

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"

VEHICLE_READY = re.compile(r"^(ready\b|mavplan sim: .*Ctrl-C stops)", re.M)
"""What a user waits for in terminal 1 before the next command: the SITL launchers' ``ready``
line, the built-in vehicle's first line."""
READY_TIMEOUT_S = 90.0
RUN_TIMEOUT_S = 900.0
"""Wall seconds any one command may take before it is taken as hanging."""
INTERRUPT_AFTER_S = 5.0
"""Wall seconds a command that runs until Ctrl-C runs after it said it was running."""
STOP_TIMEOUT_S = 20.0


@dataclass(frozen=True)
class Command:
    """One command of a README shell block: continuation lines joined, its comment apart."""

    block: int
    """Index of its shell block in README.md, from 0."""
    line: int
    """README.md line (from 1) where it starts."""
    text: str
    comment: str

    @property
    def where(self) -> str:
        return f"README.md:{self.line}"

    @property
    def beside(self) -> bool:
        """A vehicle that starts beside those running (a fleet's, not in terminal 1)."""
        return not re.search(r"\bterminal 1\b", self.comment)

    @property
    def kind(self) -> str:
        """ "vehicle", "interrupted", "example", "make" or "run" (see the module docstring)."""
        if self.comment.lower().startswith("example"):
            return "example"
        if re.match(r"make\s", self.text):
            return "make"
        if re.search(r"\bterminal (1\b|\d+: vehicle\b)", self.comment):
            return "vehicle"
        if "Ctrl-C" in self.comment:
            return "interrupted"
        return "run"


def split_comment(line: str) -> tuple[str, str]:
    """``line`` without its shell comment (a ``#`` starting a word outside quotes), and the
    comment's text."""
    quote = ""
    escaped = False
    for i, ch in enumerate(line):
        if escaped:
            escaped = False
        elif ch == "\\" and quote != "'":
            escaped = True
        elif quote:
            quote = "" if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (i == 0 or line[i - 1].isspace()):
            return line[:i].rstrip(), line[i + 1 :].strip()
    return line.rstrip(), ""


def commands(readme: Path = README) -> list[Command]:
    """Every command of every ```sh block of ``readme``, in order."""
    out: list[Command] = []
    block = -1
    inside = False
    pending: list[str] = []
    start = 0
    for number, raw in enumerate(readme.read_text().splitlines(), 1):
        stripped = raw.strip()
        if not inside:
            if stripped == "```sh":
                inside, block = True, block + 1
            continue
        if stripped == "```":
            inside = False
            continue
        if not pending:
            start = number
        if stripped.endswith("\\"):
            pending.append(stripped[:-1].strip())
            continue
        text, comment = split_comment(" ".join([*pending, stripped]))
        pending = []
        if text:
            out.append(Command(block, start, text, comment))
    return out


def make_recipe(target: str, makefile: Path = ROOT / "Makefile") -> list[str]:
    """The recipe lines of ``target`` in ``makefile``, ``$(BIN)/`` dropped (run on PATH)."""
    lines = makefile.read_text().splitlines()
    for i, line in enumerate(lines):
        if re.match(rf"{re.escape(target)}\s*:", line):
            recipe = []
            for body in lines[i + 1 :]:
                if not body.startswith("\t"):
                    break
                recipe.append(body.strip().replace("$(BIN)/", ""))
            return recipe
    raise LookupError(f"the Makefile has no target {target!r}")


class Shell:
    """A user's terminal at a temporary copy of the repository's root, ``work``."""

    def __init__(self, work: Path, env: dict[str, str] | None = None) -> None:
        self.work = work
        for entry in ROOT.iterdir():  # read-only inputs (missions/, sitl/, ...), linked in
            if not entry.name.startswith(".") and entry.name != "out":
                (work / entry.name).symlink_to(entry)
        bin_dir = work / ".bin"
        bin_dir.mkdir()
        wrapper = bin_dir / "mavplan"
        wrapper.write_text(f'#!/bin/sh\nexec "{sys.executable}" -m mavplan.cli "$@"\n')
        wrapper.chmod(0o755)
        base = dict(os.environ if env is None else env)
        python_path = [str(ROOT), *filter(None, [base.get("PYTHONPATH")])]
        self.env = {
            **base,
            "PATH": f"{bin_dir}{os.pathsep}{base.get('PATH', '')}",
            "PYTHONPATH": os.pathsep.join(python_path),
        }
        self.vehicles: list[subprocess.Popen] = []
        self.outputs: dict[str, str] = {}
        """The output of each command run, by the name it was run under."""
        self._logs = work / ".logs"
        self._logs.mkdir()

    def _start(self, text: str, name: str) -> tuple[subprocess.Popen, Path]:
        log = self._logs / f"{name}.log"
        with log.open("w") as out:
            process = subprocess.Popen(
                ["bash", "-c", text],
                cwd=self.work,
                env=self.env,
                stdin=subprocess.DEVNULL,
                stdout=out,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        return process, log

    def run(self, text: str, name: str = "command") -> str:
        """Run ``text`` to its end; its output. AssertionError unless it exits 0."""
        process, log = self._start(text, name)
        try:
            code = process.wait(RUN_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            _stop(process)
            raise AssertionError(
                f"{text!r} still ran after {RUN_TIMEOUT_S:g} s:\n{_tail(log)}"
            ) from None
        self.outputs[name] = log.read_text()
        assert code == 0, f"{text!r} exited {code}:\n{_tail(log)}"
        return self.outputs[name]

    def interrupted(self, text: str, name: str = "interrupted") -> str:
        """Run ``text`` until it says it runs (a line naming Ctrl-C), INTERRUPT_AFTER_S more, then
        Ctrl-C it; its output. AssertionError unless it said so and then exited 0."""
        process, log = self._start(text, name)
        deadline = time.monotonic() + READY_TIMEOUT_S
        try:
            while "Ctrl-C" not in log.read_text():
                if process.poll() is not None or time.monotonic() > deadline:
                    raise AssertionError(
                        f"{text!r} never said it was running (exit {process.poll()}):\n{_tail(log)}"
                    )
                time.sleep(0.1)
            time.sleep(INTERRUPT_AFTER_S)
            code = _stop(process)
        finally:
            _stop(process)
        self.outputs[name] = log.read_text()
        assert code == 0, f"{text!r} exited {code} after Ctrl-C:\n{_tail(log)}"
        return self.outputs[name]

    def start_vehicle(self, text: str, name: str = "vehicle", beside: bool = False) -> str:
        """Start ``text`` in the background, after stopping the running vehicles unless it runs
        ``beside`` them (a fleet's), and wait until it says it is up; its output so far."""
        if not beside:
            self.stop_vehicle()
        vehicle, log = self._start(text, name)
        self.vehicles.append(vehicle)
        deadline = time.monotonic() + READY_TIMEOUT_S
        while not VEHICLE_READY.search(log.read_text()):
            if vehicle.poll() is not None or time.monotonic() > deadline:
                code = vehicle.poll()
                self.stop_vehicle()
                raise AssertionError(f"{text!r} never said it was up (exit {code}):\n{_tail(log)}")
            time.sleep(0.1)
        return log.read_text()

    def stop_vehicle(self) -> None:
        """Ctrl-C the background vehicles, if any run."""
        while self.vehicles:
            _stop(self.vehicles.pop())


def _stop(process: subprocess.Popen) -> int:
    """Ctrl-C (SIGINT) the process group of ``process`` (by its PID), SIGKILL ``process`` after
    STOP_TIMEOUT_S and then what is left of its group; its exit code."""
    if process.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGINT)
        try:
            process.wait(STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
    with contextlib.suppress(ProcessLookupError):  # what it started and left behind
        os.killpg(process.pid, signal.SIGKILL)
    return process.returncode
