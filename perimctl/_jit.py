"""The one place that configures numba compilation for perimctl's compiled kernels.

Every kernel is compiled in nopython mode, cached on disk next to its module (the first
import in a fresh checkout compiles; later processes load the cache) and without
``fastmath`` (IEEE semantics: the kernels give the same results as the numpy code they
replaced, to rounding). Kernels are serial, with one exception: the batched refit of many
moving perimeters (:func:`perimctl.perimeter.spline._refit_batch_parallel`, used from 32
perimeters on) shares the perimeters out among numba's threads with ``prange``; each
perimeter's arithmetic is the serial one, so the results are bit-identical.

Kernels are private (``_``-prefixed) functions of the module that owns the concept; the
public, validated API of that module calls them, so there is one implementation of each
equation.

Examples
--------
>>> from perimctl._jit import njit
>>> @njit(cache=False)           # (a doctest has no file to cache into)
... def twice(x):
...     return 2.0 * x
>>> twice(1.5)
3.0
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba

__all__ = ["njit"]


def njit(fn: Callable | None = None, **options: Any) -> Any:
    """``numba.njit`` with perimctl's defaults (``cache=True``, ``nogil=True``).

    Usable bare (``@njit``) or with extra numba options (``@njit(inline="always")``).
    """
    opts = {"cache": True, "nogil": True, **options}
    if fn is None:
        return numba.njit(**opts)
    return numba.njit(**opts)(fn)
