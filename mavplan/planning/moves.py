"""The kernels of the package ``kernels``, compiled ahead of time (setup.py builds ``_kernels``
when mavplan is installed), with their array arguments checked: the compiled code reads an
array by the declared dtype and layout without looking, so a wrong one would be misread, not
refused."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from mavplan.planning import kernels

try:
    from mavplan.planning import _kernels
except ImportError as exc:
    raise ImportError(
        "mavplan's compiled kernels are missing: install mavplan (make, or pip install -e .)"
    ) from exc
if _kernels.source_digest() != kernels.source_digest():
    raise ImportError(
        f"{Path(kernels.__file__).parent} changed since its kernels were compiled: rebuild them "
        "(make, or pip install -e .)"
    )

_DTYPES = {"f8": np.dtype(np.float64), "i8": np.dtype(np.int64), "b1": np.dtype(np.bool_)}


def _checked(name: str) -> Callable[..., Any]:
    """The compiled kernel ``name``, refusing arrays that do not match its signature."""
    compiled = getattr(_kernels, name)
    arrays = [
        (i, _DTYPES[a[:2]], a.count(",") + 1)
        for i, a in enumerate(kernels.EXPORTS[name][1:])
        if "[" in a
    ]

    def call(*args: Any) -> Any:
        for i, dtype, ndim in arrays:
            a = args[i]
            if not (
                isinstance(a, np.ndarray)
                and a.dtype == dtype
                and a.ndim == ndim
                and a.flags.c_contiguous
            ):
                got = f"{a.dtype} {a.ndim}-D" if isinstance(a, np.ndarray) else type(a).__name__
                raise TypeError(
                    f"{name}: argument {i} must be a C-contiguous {ndim}-D {dtype} array, got {got}"
                )
        return compiled(*args)

    call.__name__ = call.__qualname__ = name
    call.__doc__ = kernels.kernel(name).__doc__
    return call


globals().update({name: _checked(name) for name in kernels.EXPORTS})
__all__ = list(kernels.EXPORTS)
