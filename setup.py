"""Build step of mavplan (metadata is in pyproject.toml): numba compiles the kernels of
``mavplan/planning/kernels.py`` ahead of time into the extension ``mavplan.planning._kernels``,
so no run pays for the compiler or imports numba."""

import importlib.util
import inspect
import sys
from pathlib import Path

from numba import njit
from numba.pycc import CC
from setuptools import setup

SOURCE = Path(__file__).resolve().parent / "mavplan" / "planning" / "kernels.py"


def kernels_extension():
    """The extension module of the kernels named in kernels.EXPORTS, plus ``source_digest()``,
    the digest of the source it was built from (moves.py refuses a stale build)."""
    # loaded by path (the package's own imports are not installed yet); numba's CC looks the
    # module up by its name
    spec = importlib.util.spec_from_file_location("mavplan.planning.kernels", SOURCE)
    source = sys.modules[spec.name] = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(source)
    functions = {
        name: f
        for name, f in vars(source).items()
        if inspect.isfunction(f) and f.__module__ == source.__name__
    }
    digest = source.source_digest(SOURCE)
    for name, f in functions.items():
        setattr(source, name, njit(f))  # kernels call each other compiled
    cc = CC("_kernels", source_module=spec.name)
    for name, (returns, *args) in source.EXPORTS.items():
        cc.export(name, f"{returns}({', '.join(args)})")(functions[name])
    cc.export("source_digest", "i8()")(lambda: digest)
    return cc.distutils_extension()


setup(ext_modules=[kernels_extension()])
