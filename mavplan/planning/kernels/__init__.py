"""The compiled kernels of the planners, a module per domain:

- ``polyline``: moves on a path through disks (search.py, cetsp.py);
- ``greedy``: the fast greedy's pricing and repair (fastgreedy.py);
- ``routes``: moves on a visiting order over a distance matrix (order.py);
- ``dubins``: Dubins paths and the poses of a sequence for a turn radius ρ > 0 (dubins.py,
  turning.py);
- ``sampled``: the sampled DOPN, the ρ > 0 search's fast phase (turning.py).

These modules are plain Python, the single source of the kernels: ``setup.py`` compiles the
functions named in ``EXPORTS`` ahead of time with numba into one extension module,
``mavplan.planning._kernels``, when mavplan is installed, and ``moves.py`` loads that. The
searches evaluate millions of candidate moves, which plain Python would spend in interpreter
overhead; compiling at install time keeps the compiler (and numba's import) out of every run.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

from mavplan.planning.kernels import dubins, greedy, polyline, routes, sampled

MODULES: tuple[ModuleType, ...] = (polyline, greedy, routes, dubins, sampled)

F, N = "f8", "i8"  # scalars; arrays are C-contiguous:
F1, F2, I1, B1, B2 = "f8[::1]", "f8[:, ::1]", "i8[::1]", "b1[::1]", "b1[:, ::1]"
EXPORTS: dict[str, tuple[str, ...]] = {
    # name: (return type, argument types...), numba's notation
    "best_point": ("UniTuple(f8, 3)", F, F, F, F, F, F, F),
    "lens_point": ("UniTuple(f8, 3)", F, F, F, F, F, F, F, F, F, F),
    "path_length": (F, F2),
    "two_opt": (F, F2, I1, F),
    "or_opt": (F, F2, I1, F2, F1, F),
    "touring": (F, F2, I1, F2, F1, F, N),
    "insert_crossed": (f"Tuple(({F2}, {I1}, {B1}))", F2, I1, F2, F1, I1),
    "fill": (f"Tuple(({F2}, {I1}, {B1}))", F2, I1, F2, F1, F1, I1, F, F, F1),
    "swap": ("Tuple((i8, i8, i8, f8, f8))", F2, I1, F2, F1, F1, I1, F),
    "drop_redundant": (f"Tuple(({F2}, {I1}))", F2, I1, F2, F1, I1),
    "cheapest_gaps": (f"Tuple(({I1}, {F1}, {F1}, {F1}))", F2, F2, F1, I1),
    "descend": (F, F2, I1, N, F2, F1, N, N, F, N),
    "refresh": (N, F2, I1, N, F2, I1, N, I1, I1, I1, N, F2, B2, F1, I1, I1, F2, F1),
    "insert": ("void", F2, I1, N, N, N, F2, F1),
    "improve": (F, F2, I1, N, F2, F1, N, N, F, N),
    "choose": ("UniTuple(i8, 2)", F2, I1, N, I1, F1, I1, B1, F2, F1, F, F, N, F2, I1),
    "remove": ("void", F2, I1, N, N),
    "route_cheapest_insertion": (I1, F2, I1, I1),
    "route_two_opt": ("b1", F2, I1),
    "route_or_opt": ("b1", F2, I1, N),
    "route_improve": (I1, F2, I1, N),
    "dubins_word": ("Tuple((i8, f8, f8, f8))", F, F, F, F, F, F, F),
    "dubins_length": (F, F, F, F, F, F, F, F),
    "tour_length": (F, F2, F),
    "leg_lengths": (F1, F2, F),
    "grid_tour": (f"Tuple(({F2}, f8))", F1, F1, F, I1, F2, F1, N, N, F),
    "refine_tour": (F, F2, I1, F2, F1, N, N, "b1", F, F, N, N, N, F),
    "removal": (f"Tuple((f8, {F2}))", F2, I1, F2, F1, N, N, "b1", F, N, N, N, F),
    "price_insertions": (f"Tuple(({I1}, {F1}, {F2}))", F2, F2, F1, I1, N, N, N, F),
    "crossed": (f"Tuple(({I1}, {F1}, {F2}))", F2, F2, F1, I1, F),
    "sampled_dp": (f"Tuple(({I1}, f8))", F2, B2, F2, N, I1, F),
    "sampled_learn": ("void", F2, B2, F2, N, I1, F),
    "sampled_grow": (f"Tuple(({I1}, f8))", F2, B2, F2, N, I1, F2, F1, F1, I1, F1, F, N, F),
}


def kernel(name: str) -> Callable[..., Any]:
    """The Python source of the exported kernel ``name``."""
    for module in MODULES:
        f = vars(module).get(name)
        if f is not None and f.__module__ == module.__name__:
            return f
    raise KeyError(name)


def source_digest(directory: str | os.PathLike[str] = Path(__file__).parent) -> int:
    """A 60-bit digest of the kernel sources (every ``.py`` file of ``directory``): setup.py
    compiles it into the extension, moves.py compares it with the sources beside it."""
    sha = hashlib.sha256()
    for path in sorted(Path(directory).glob("*.py")):
        sha.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return int(sha.hexdigest()[:15], 16)
