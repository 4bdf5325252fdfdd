"""Small shared validators of user input: one field, one check, one-line errors.

Each validator takes the name of the field it checks (as the user knows it:
``"radius"``, ``"robot.v_max"``, ``"RadialMotion.center"``) and the value, returns the
value converted to the type the caller computes with, and raises
:class:`perimctl.errors.InputError` ``(field, problem)`` otherwise, so every module
reports bad input with the same words. Values that are not numbers at all are reported
as such (``must be a number``: a string, a boolean, a list, anything ``float()`` does not
convert) rather than as a ``TypeError`` from numpy; other messages show the value as
converted. A string such as ``"1.5"`` or ``"nan"`` is not a number here (``float()`` would
accept it) and neither is ``True`` (a switch is not a magnitude).

Magnitudes far beyond any robot scene are refused too: :data:`MAX_LENGTH` (m) bounds
coordinates and lengths, :data:`MAX_SPEED` (m/s) speeds. Beyond them the squared
distances of the geometry (k-d trees, spline fits) lose all precision or overflow
float64, so a typo of a few orders of magnitude is an error naming the range instead of
an overflow deep inside scipy.

Examples
--------
>>> from perimctl._validate import finite, nonnegative, point2, positive
>>> positive("radius", 2)
2.0
>>> nonnegative("speed", 0.0), finite("rate", -1.5)
(0.0, -1.5)
>>> point2("center", (1, 2)).tolist()
[1.0, 2.0]
>>> positive("radius", 0.0)
Traceback (most recent call last):
    ...
perimctl.errors.InputError: radius: must be a finite number > 0, got 0.0
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .errors import InputError

__all__ = [
    "MAX_GAIN",
    "MAX_LAPS",
    "MAX_LENGTH",
    "MAX_MODES",
    "MAX_POINTS",
    "MAX_RATE",
    "MAX_SAMPLES",
    "MAX_SMOOTH",
    "MAX_SPEED",
    "MAX_TIME",
    "boolean",
    "bounded",
    "finite",
    "integer",
    "nonnegative",
    "optional",
    "point2",
    "positive",
]

#: Largest coordinate or length (m) accepted anywhere (1000 km).
MAX_LENGTH = 1e6
#: Largest speed (m/s) accepted anywhere.
MAX_SPEED = 1e3
#: Largest angular rate or frequency (rad/s) accepted anywhere.
MAX_RATE = 1e3
#: Latest time (s) a motion model starts or stops at (about 30 years).
MAX_TIME = 1e9
#: Most samples a shape generator makes (a thesis perimeter has 100).
MAX_SAMPLES = 100_000
#: Most tips of a star shape.
MAX_POINTS = 1000
#: Most Fourier modes of a rough circle.
MAX_MODES = 1000
#: Longest smoothing kernel (in samples) of a random walk or a noisy motion.
MAX_SMOOTH = 1e4
#: Largest dimensionless controller gain accepted anywhere (the spacing gain).
MAX_GAIN = 1e3
#: Most laps a patrol policy keeps a robot on one perimeter (``lap_fraction``).
MAX_LAPS = 1e6


def _number(field: str, value: Any) -> float:
    if isinstance(value, bool | np.bool_ | str | bytes):
        raise InputError(field, f"must be a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InputError(field, f"must be a number, got {value!r}") from None


def finite(field: str, value: Any) -> float:
    """``value`` as a finite float.

    Raises
    ------
    InputError
        ``"<field>: must be a finite number, got <value>"`` (or ``must be a number``).

    Examples
    --------
    >>> from perimctl._validate import finite
    >>> finite("rate", 3)
    3.0
    """
    v = _number(field, value)
    if not math.isfinite(v):
        raise InputError(field, f"must be a finite number, got {v!r}")
    return v


def positive(field: str, value: Any) -> float:
    """``value`` as a finite float ``> 0``.

    Raises
    ------
    InputError
        ``"<field>: must be a finite number > 0, got <value>"`` (or ``must be a number``).

    Examples
    --------
    >>> from perimctl._validate import positive
    >>> positive("width", 0.5)
    0.5
    """
    v = _number(field, value)
    if not math.isfinite(v) or v <= 0.0:
        raise InputError(field, f"must be a finite number > 0, got {v!r}")
    return v


def nonnegative(field: str, value: Any) -> float:
    """``value`` as a finite float ``>= 0``.

    Raises
    ------
    InputError
        ``"<field>: must be a finite number >= 0, got <value>"`` (or ``must be a number``).

    Examples
    --------
    >>> from perimctl._validate import nonnegative
    >>> nonnegative("sigma", 0)
    0.0
    """
    v = _number(field, value)
    if not math.isfinite(v) or v < 0.0:
        raise InputError(field, f"must be a finite number >= 0, got {v!r}")
    return v


def bounded(
    field: str,
    value: Any,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
) -> float:
    """``value`` as a finite float within the given bounds (``> gt``, ``>= ge``, ...).

    Raises
    ------
    InputError
        ``"<field>: must be a finite number in [0, 1), got <value>"`` (the bounds as given).

    Examples
    --------
    >>> from perimctl._validate import bounded
    >>> bounded("roughness", 0.2, ge=0, lt=1)
    0.2
    >>> bounded("roughness", 1.0, ge=0, lt=1)
    Traceback (most recent call last):
        ...
    perimctl.errors.InputError: roughness: must be a finite number in [0, 1), got 1.0
    """
    v = _number(field, value)
    ok = math.isfinite(v)
    ok = ok and (gt is None or v > gt) and (ge is None or v >= ge)
    ok = ok and (lt is None or v < lt) and (le is None or v <= le)
    if not ok:
        raise InputError(field, f"must be a finite number {_range(gt, ge, lt, le)}, got {v!r}")
    return v


def _range(gt: float | None, ge: float | None, lt: float | None, le: float | None) -> str:
    lo = f"({gt:g}" if gt is not None else f"[{ge:g}" if ge is not None else None
    hi = f"{lt:g})" if lt is not None else f"{le:g}]" if le is not None else None
    if lo is not None and hi is not None:
        return f"in {lo}, {hi}"
    if lo is not None:
        return f"{'>' if gt is not None else '>='} {lo[1:]}"
    if hi is not None:
        return f"{'<' if lt is not None else '<='} {hi[:-1]}"
    return ""


def integer(field: str, value: Any, *, ge: int | None = None, le: int | None = None) -> int:
    """``value`` as an ``int`` (not a float, not a boolean) within ``[ge, le]``.

    Raises
    ------
    InputError
        ``"<field>: must be an integer >= 3, got <value>"``.

    Examples
    --------
    >>> from perimctl._validate import integer
    >>> integer("n", 40, ge=3)
    40
    >>> integer("n", 4.5, ge=3)
    Traceback (most recent call last):
        ...
    perimctl.errors.InputError: n: must be an integer >= 3, got 4.5
    """
    ok = isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)
    ok = ok and (ge is None or value >= ge) and (le is None or value <= le)
    if not ok:
        rng = _range(None, ge, None, le)
        raise InputError(field, f"must be an integer{' ' + rng if rng else ''}, got {value!r}")
    return int(value)


def boolean(field: str, value: Any) -> bool:
    """``value`` if it is ``True`` or ``False`` (a string such as ``"no"`` is not).

    Examples
    --------
    >>> from perimctl._validate import boolean
    >>> boolean("smooth", False)
    False
    >>> boolean("smooth", "no")
    Traceback (most recent call last):
        ...
    perimctl.errors.InputError: smooth: must be true or false, got 'no'
    """
    if not isinstance(value, bool | np.bool_):
        raise InputError(field, f"must be true or false, got {value!r}")
    return bool(value)


def optional(check: Any, field: str, value: Any, **bounds: Any) -> Any:
    """``None``, or ``check(field, value, **bounds)`` (an optional setting).

    Examples
    --------
    >>> from perimctl._validate import bounded, optional
    >>> optional(bounded, "stop", None, ge=0) is None, optional(bounded, "stop", 3, ge=0)
    (True, 3.0)
    """
    return None if value is None else check(field, value, **bounds)


def point2(field: str, value: Any) -> NDArray[np.float64]:
    """``value`` as a float array of shape ``(2,)`` with finite entries (a planar point).

    Raises
    ------
    InputError
        ``"<field>: must be 2 finite numbers, got <value>"``.

    Examples
    --------
    >>> from perimctl._validate import point2
    >>> point2("center", [0, -1.5]).tolist()
    [0.0, -1.5]
    """
    try:
        if isinstance(value, str | bytes) or any(
            isinstance(x, bool | np.bool_ | str | bytes)
            for x in np.ravel(np.asarray(value, dtype=object))
        ):
            raise TypeError
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(field, f"must be 2 finite numbers, got {value!r}") from None
    if v.shape != (2,) or not np.isfinite(v).all():
        raise InputError(field, f"must be 2 finite numbers, got {value!r}")
    if np.abs(v).max() > MAX_LENGTH:
        raise InputError(
            field, f"must be 2 numbers in [-{MAX_LENGTH:g}, {MAX_LENGTH:g}] m, got {value!r}"
        )
    return v
