"""Knot samples of a perimeter: validation, orientation and parametrisation (Sec. 3.1.2-3.1.3).

The thesis describes a perimeter by an ordered ring of unique samples (Sec. 3.1.2) that
a closed periodic B-spline interpolates (Sec. 3.1.3). This module holds what depends on
the samples alone:

* :func:`validate_samples`: the one check of a sample ring (shape, count for the degree,
  finite, no repeated samples, a simple polygon), returning it counter-clockwise;
* :func:`signed_area`: the shoelace formula (the one implementation of the package's
  perimeter code; positive for counter-clockwise rings);
* the chord-length parameters of the samples and the periodic knot vector built on them
  (:func:`periodic_knots`, Eq. 3.1-3.3 with the knots of
  :func:`scipy.interpolate.make_interp_spline`).

Examples
--------
>>> import perimctl as pc
>>> ring = pc.perimeter.samples.validate_samples([[0, 0], [0, 1], [1, 1], [1, 0]],
...                                              name="S", degree=3)
>>> pc.perimeter.samples.signed_area(ring)        # stored counter-clockwise
1.0
"""

from __future__ import annotations

import numpy as np
import shapely
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from .._validate import MAX_LENGTH
from ..errors import InputError

__all__ = ["PerimeterError", "periodic_knots", "signed_area", "validate_samples"]


class PerimeterError(InputError):
    """Bad perimeter input; the message names the perimeter and the problem.

    Parameters
    ----------
    name : str
        Name of the offending perimeter.
    problem : str
        What is wrong, as a short phrase.

    Examples
    --------
    >>> import perimctl as pc
    >>> print(pc.PerimeterError("P2", "has 3 samples; degree 20 needs at least 21"))
    perimeter 'P2': has 3 samples; degree 20 needs at least 21
    """

    def __init__(self, name: str, problem: str) -> None:
        self.name = name
        super().__init__(f"perimeter {name!r}", problem)


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=float)
    a.setflags(write=False)
    return a


def signed_area(p: np.ndarray) -> float:
    """Signed area of the closed polygon ``p (n, 2)`` (shoelace; > 0 counter-clockwise).

    ``A = 1/2 sum_i (x_i y_{i+1} - y_i x_{i+1})``, indices modulo ``n`` (written without
    ``np.roll``: it is called on every refit).

    Examples
    --------
    >>> import numpy as np
    >>> from perimctl.perimeter.samples import signed_area
    >>> signed_area(np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 1.0]]))
    1.0
    """
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(x[:-1] @ y[1:] - y[:-1] @ x[1:] + x[-1] * y[0] - y[-1] * x[0])


def _chord_params(p: np.ndarray) -> np.ndarray:
    """Chord-length parameters of the samples in [0, 1) (module docstring of spline)."""
    d = np.linalg.norm(np.diff(p, axis=0, append=p[:1]), axis=1)
    c = np.concatenate(([0.0], np.cumsum(d)))
    return c[:-1] / c[-1]


def validate_samples(samples: ArrayLike, *, name: str, degree: int) -> np.ndarray:
    """Check a knot-sample ring and return it as a counter-clockwise float array.

    Raises :class:`PerimeterError` for a wrong shape, too few samples for the
    degree, non-finite coordinates, repeated samples (closer than ``1e-12`` of
    the ring's size) and a self-intersecting sample polygon.

    Parameters
    ----------
    samples : array_like, shape (n, 2)
        Ordered ring of samples (not closed: the last sample is not repeated).
    name : str
        Perimeter name used in error messages.
    degree : int
        Spline degree; at least ``degree + 1`` samples (and at least 3) are needed.

    Returns
    -------
    ndarray, shape (n, 2)
        The samples, counter-clockwise (reversed if the input was clockwise).

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.perimeter.samples.validate_samples([[0, 0], [0, 1], [1, 0]], name="T", degree=1)
    array([[0., 0.],
           [1., 0.],
           [0., 1.]])
    """
    try:
        p = np.array(samples, dtype=float)
    except (TypeError, ValueError) as err:
        raise PerimeterError(name, f"samples are not numeric ({err})") from None
    if p.ndim != 2 or p.shape[1] != 2:
        raise PerimeterError(name, f"samples must have shape (n, 2), got {p.shape}")
    n = p.shape[0]
    need = max(degree + 1, 3)
    if n < need:
        raise PerimeterError(name, f"has {n} samples; degree {degree} needs at least {need}")
    bad = ~np.isfinite(p).all(axis=1)
    if bad.any():
        raise PerimeterError(
            name, f"sample {int(np.flatnonzero(bad)[0])} has a NaN or infinite coordinate"
        )
    far = np.abs(p).max(axis=1) > MAX_LENGTH
    if far.any():
        raise PerimeterError(
            name,
            f"sample {int(np.flatnonzero(far)[0])} lies farther than {MAX_LENGTH:g} m from the "
            "origin (coordinates must be in [-1e+06, 1e+06] m)",
        )
    size = float(np.ptp(p, axis=0).max())
    if size == 0.0:
        raise PerimeterError(name, "all samples coincide")
    pairs = cKDTree(p).query_pairs(1e-12 * size, output_type="ndarray")
    if len(pairs):
        i, j = sorted(pairs[0])
        raise PerimeterError(name, f"samples {i} and {j} are repeated (coincide)")
    if not shapely.LinearRing(p).is_simple:
        raise PerimeterError(name, "the sample polygon is self-intersecting")
    return _orient(p)[0]


def _orient(p: np.ndarray) -> tuple[np.ndarray, bool]:
    if signed_area(p) < 0:
        return np.concatenate((p[:1], p[:0:-1])), True
    return p, False


def periodic_knots(params: np.ndarray, degree: int) -> np.ndarray:
    """Knot vector of the periodic interpolating spline with period 1.

    The same construction as :func:`scipy.interpolate.make_interp_spline`
    with ``bc_type="periodic"`` (for ``degree >= 2``): breakpoints at the
    parameters (odd degree) or at the midpoints between them (even degree),
    extended periodically by ``degree`` knots on each side.

    Parameters
    ----------
    params : ndarray, shape (n,)
        Increasing parameters in ``[0, 1)``, ``params[0] == 0``.
    degree : int

    Returns
    -------
    ndarray, shape (n + 1 + 2 degree,)

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> pc.perimeter.samples.periodic_knots(np.array([0.0, 0.25, 0.5, 0.75]), 3)
    array([-0.75, -0.5 , -0.25,  0.  ,  0.25,  0.5 ,  0.75,  1.  ,  1.25,  1.5 ,  1.75])
    """
    xc = np.concatenate((params, [1.0]))
    k = degree
    if k % 2 == 0:
        xc[1:-1] -= 0.5 * np.diff(xc)[:-1]
    dx = np.diff(xc)
    m = np.arange(k) % dx.size
    left = xc[0] - np.cumsum(dx[::-1][m])[::-1]
    right = xc[-1] + np.cumsum(dx[m])
    return np.concatenate((left, xc, right))
