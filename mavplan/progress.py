"""A live progress line on a terminal; silent when stderr is piped or redirected."""

from __future__ import annotations

import sys
import time
from contextvars import ContextVar
from typing import TextIO

SPEAKER: ContextVar[str] = ContextVar("speaker", default="")
"""Whose lines ``say`` says: a fleet's vehicle id, set in the asyncio task flying it (and so in
the tasks that one starts), put before each line; "" for a single vehicle."""


class ProgressLine:
    """Callable ``(fraction, text)`` drawing ``label [####....] 42% text`` on one line."""

    def __init__(self, label: str, stream: TextIO | None = None, width: int = 24) -> None:
        self.label, self.width = label, width
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty()
        self._last = 0.0

    def __call__(self, fraction: float, text: str = "") -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if now - self._last < 0.1 and fraction < 1.0:
            return
        self._last = now
        fraction = min(max(fraction, 0.0), 1.0)
        filled = round(fraction * self.width)
        bar = "#" * filled + "." * (self.width - filled)
        self.stream.write(f"\r{self.label} [{bar}] {fraction:4.0%} {text}\x1b[K")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\r\x1b[K")
            self.stream.flush()

    def __enter__(self) -> ProgressLine:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def say(text: str) -> None:
    """A line of live status on stderr that stays when the progress line is redrawn, after
    ``SPEAKER``'s id when there is one."""
    if who := SPEAKER.get():
        text = f"{who}: {text}"
    sys.stderr.write(f"\r\x1b[K{text}\n" if sys.stderr.isatty() else f"{text}\n")
    sys.stderr.flush()
