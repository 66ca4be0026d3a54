"""Build step of mavplan (metadata is in pyproject.toml): numba compiles the kernels of the
package ``mavplan/planning/kernels/`` (a module per domain) ahead of time into one extension,
``mavplan.planning._kernels``, so no run pays for the compiler or imports numba."""

import importlib.util
import inspect
import sys
import types
from pathlib import Path

from numba import njit
from numba.pycc import CC
from setuptools import setup

SOURCE = Path(__file__).resolve().parent / "mavplan" / "planning" / "kernels"


def kernels_extension():
    """The extension module of the kernels named in kernels.EXPORTS, plus ``source_digest()``,
    the digest of the sources it was built from (moves.py refuses a stale build)."""
    # the package is loaded by path: mavplan is not importable in the build environment (its
    # dependencies are not installed there), so its parents are empty stand-ins; the kernel
    # modules import each other by name, and numba's CC looks the package up by its name
    for parent in ("mavplan", "mavplan.planning"):
        if parent not in sys.modules:
            sys.modules[parent] = types.ModuleType(parent)
            sys.modules[parent].__path__ = []
    name = "mavplan.planning.kernels"
    spec = importlib.util.spec_from_file_location(
        name, SOURCE / "__init__.py", submodule_search_locations=[str(SOURCE)]
    )
    package = sys.modules[name] = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(package)
    sources = {kernel: package.kernel(kernel) for kernel in package.EXPORTS}
    compiled = {
        f: njit(f)
        for module in package.MODULES
        for f in vars(module).values()
        if inspect.isfunction(f) and f.__module__ == module.__name__
    }
    # kernels call each other compiled, within a module and across modules
    for module in package.MODULES:
        for key, value in list(vars(module).items()):
            if inspect.isfunction(value) and value in compiled:
                setattr(module, key, compiled[value])
    digest = package.source_digest(SOURCE)
    cc = CC("_kernels", source_module=name)
    for kernel, (returns, *args) in package.EXPORTS.items():
        cc.export(kernel, f"{returns}({', '.join(args)})")(sources[kernel])
    cc.export("source_digest", "i8()")(lambda: digest)
    return cc.distutils_extension(depends=[str(p) for p in sorted(SOURCE.glob("*.py"))])


setup(ext_modules=[kernels_extension()])
