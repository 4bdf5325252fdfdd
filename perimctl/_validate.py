"""Small shared validators of user input: one field, one check, one-line errors.

Each validator takes the name of the field it checks (as the user knows it:
``"radius"``, ``"robot.v_max"``, ``"RadialMotion.center"``) and the value, returns the
value converted to the type the caller computes with, and raises
:class:`perimctl.errors.InputError` ``(field, problem)`` otherwise, so every module
reports bad input with the same words. Values that are not numbers at all are reported
as such (``must be a number``: anything ``float()`` does not convert) rather than as a
``TypeError`` from numpy; other messages show the value as converted.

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

__all__ = ["finite", "nonnegative", "point2", "positive"]


def _number(field: str, value: Any) -> float:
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
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(field, f"must be 2 finite numbers, got {value!r}") from None
    if v.shape != (2,) or not np.isfinite(v).all():
        raise InputError(field, f"must be 2 finite numbers, got {value!r}")
    return v
