"""Files in and out: atomic writing (an interrupted run never leaves a truncated file behind),
reading text and JSON, and the type check of a number read from one."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from mavplan.errors import InputError


def write_atomic(
    path: str | os.PathLike, write: Callable[[IO], Any], *, binary: bool = False
) -> Path:
    """Call ``write(fh)`` on a temporary file beside ``path``, then rename it over ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the mode open() would
    try:
        with os.fdopen(
            fd, "wb" if binary else "w", **({} if binary else {"encoding": "utf-8"})
        ) as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return write_atomic(path, lambda fh: fh.write(text))


def write_json_atomic(path: str | os.PathLike, doc: Any) -> Path:
    """Write ``doc`` as indented JSON to ``path`` atomically."""
    return write_text_atomic(path, json.dumps(doc, indent=2, allow_nan=False) + "\n")


def read_text(path: str | os.PathLike) -> str:
    """The UTF-8 text of the file ``path`` (a byte-order mark is dropped); InputError naming the
    file when it cannot be read or is not UTF-8."""
    try:
        return Path(path).read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(
            f"{path}: not UTF-8 text (byte {exc.object[exc.start]:#04x} at offset {exc.start})"
        ) from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None


def read_json(path: str | os.PathLike) -> Any:
    """The JSON document in the file ``path``; InputError naming the file, with the line and
    column, when it is not JSON (or cannot be read: ``read_text``)."""
    try:
        return json.loads(read_text(path))
    except json.JSONDecodeError as exc:
        raise InputError(
            f"{path} line {exc.lineno} column {exc.colno}: not valid JSON: {exc.msg}"
        ) from None


def is_number(v: Any) -> bool:
    """Whether ``v``, a value parsed from JSON or YAML, is a number (int or float, not bool)."""
    return isinstance(v, int | float) and not isinstance(v, bool)
