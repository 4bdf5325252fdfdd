"""The compiled kernels of perimctl: the one internal boundary behind which numba code lives.

Every numba kernel of the package is defined in a module of this private subpackage, one
module per concept (power-form curves and closest points, refits, ring geometry, motion
certificates, motion models and their draws, control law cores, navigation, avoidance,
points in boxes, the team step of the simulator).
The public modules validate their input and call these kernels; no public module imports a
private name from another public package. Kernels take arrays and *parameter records*
(``typing.NamedTuple`` instances built in one place per record, by the module that owns the
concept), never raw memory addresses or long positional lists whose order must match
tuples built elsewhere.

Records cross the boundary flattened (:func:`flat`: a plain tuple, nested records
included) and the kernel rebuilds them with their constructor, which costs nothing at run
time: numba types a plain tuple on its compiled fast path, while a ``NamedTuple`` argument
is typed field by field in Python on every call (about 0.3 us a field; a step of the
simulator passes some sixty).

Compilation is configured once, by :func:`njit`: nopython mode, cached on disk next to the
kernel's module (the first import in a fresh checkout compiles; later processes load the
cache), ``nogil``, and no ``fastmath`` (IEEE semantics, so a kernel gives the same results
as the numpy code it replaced, to rounding). numba stamps a cached kernel with its own
file only, so importing this package first removes the cached kernels when any kernel
module changed since they were compiled (:mod:`perimctl._kernels._freshness`).

Examples
--------
>>> from perimctl._kernels import njit
>>> @njit(cache=False)           # (a doctest has no file to cache into)
... def twice(x):
...     return 2.0 * x
>>> twice(1.5)
3.0
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numba

from ._freshness import cache_dirs, purge_stale, source_digest

__all__ = ["flat", "njit"]


def njit(fn: Callable[..., Any] | None = None, **options: Any) -> Any:
    """``numba.njit`` with perimctl's defaults (``cache=True``, ``nogil=True``).

    Usable bare (``@njit``) or with extra numba options (``@njit(inline="always")``).
    """
    opts = {"cache": True, "nogil": True, **options}
    if fn is None:
        return numba.njit(**opts)
    return numba.njit(**opts)(fn)


def _guard_cache() -> None:
    """Remove this package's cached kernels if any kernel module changed since (see above)."""
    here = Path(__file__).parent
    digest = source_digest(here, numba.__version__)
    for folder in cache_dirs(here):
        purge_stale(folder, digest)


_guard_cache()


def flat(record: tuple[Any, ...]) -> tuple[Any, ...]:
    """``record`` (a ``NamedTuple``, possibly of records) as nested plain tuples.

    Examples
    --------
    >>> from typing import NamedTuple
    >>> from perimctl._kernels import flat
    >>> class Inner(NamedTuple):
    ...     a: float
    >>> class Outer(NamedTuple):
    ...     inner: Inner
    ...     b: int
    >>> flat(Outer(Inner(1.5), 2)), type(flat(Outer(Inner(1.5), 2))) is tuple
    (((1.5,), 2), True)
    """
    return tuple(flat(x) if isinstance(x, tuple) else x for x in record)
