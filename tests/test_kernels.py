"""The ahead-of-time compiled kernels: the numbers of their Python source (to rounding: the C
library's hypot and CPython's math.hypot may differ in the last bit), and arrays of the wrong
kind refused instead of misread."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from mavplan.planning import _kernels, kernels, moves
from mavplan.planning.kernels import greedy, polyline, routes


def test_compiled_kernels_give_the_numbers_of_their_python_source():
    rng = np.random.default_rng(11)
    for _ in range(50):
        args = (*(float(x) for x in rng.uniform(-50, 50, 6)), float(rng.uniform(0, 30)))
        assert moves.best_point(*args) == pytest.approx(polyline.best_point(*args), rel=1e-13)
        args = (*args, *(float(x) for x in rng.uniform(-10, 10, 2)), float(rng.uniform(0, 30)))
        assert moves.lens_point(*args) == pytest.approx(greedy.lens_point(*args), rel=1e-13)
        path = rng.uniform(0, 1000, (int(rng.integers(4, 30)), 2))
        assert moves.path_length(path) == pytest.approx(polyline.path_length(path), rel=1e-14)
        # routes are decided on a distance matrix alone: no rounding apart, the same routes
        dist = np.linalg.norm(path[:, None] - path[None], axis=-1)
        route = np.r_[0, 1 + rng.permutation(len(path) - 2), len(path) - 1]
        compiled = moves.route_improve(dist, route, 3)
        assert compiled.tolist() == routes.route_improve(dist, route, 3).tolist()
        todo = np.arange(1, len(path) - 1)
        inserted = moves.route_cheapest_insertion(dist, np.array([0, len(path) - 1]), todo)
        assert (
            inserted.tolist()
            == routes.route_cheapest_insertion(dist, np.array([0, len(path) - 1]), todo).tolist()
        )


def test_arrays_of_the_wrong_kind_are_refused():
    path = np.zeros((4, 2))
    assert moves.path_length(path) == 0.0
    for bad in (path.astype(np.float32), np.zeros((8, 2))[::2], path.ravel(), path.tolist()):
        with pytest.raises(TypeError, match="path_length: argument 0 must be a C-contiguous"):
            moves.path_length(bad)
    with pytest.raises(TypeError, match="two_opt: argument 1"):
        moves.two_opt(path, np.zeros(4, np.int32), 0.0)


def test_the_build_is_stale_when_any_kernel_source_changes(tmp_path):
    """moves.py compares this digest with the compiled one: every module of the package counts."""
    for source in Path(kernels.__file__).parent.glob("*.py"):
        shutil.copy(source, tmp_path)
    assert kernels.source_digest(tmp_path) == _kernels.source_digest()
    sources = sorted(tmp_path.glob("*.py"))
    assert {s.stem for s in sources} >= {m.__name__.rsplit(".", 1)[1] for m in kernels.MODULES}
    for source in sources:
        text = source.read_bytes()
        source.write_bytes(text + b"# changed\n")
        assert kernels.source_digest(tmp_path) != _kernels.source_digest(), source.name
        source.write_bytes(text)
