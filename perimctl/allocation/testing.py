"""A reference :class:`~perimctl.allocation.PerimeterLike`: the analytic circle.

The allocation needs little of a perimeter (:class:`~perimctl.allocation.PerimeterLike`:
a name, knot samples and their parameters, two lengths, arc length and closest points).
:class:`AnalyticCircle` provides exactly that in closed form -- :math:`L = 2 \\pi r`, the
polyline length of :math:`m` calculated samples :math:`2 m r \\sin(\\pi / m)` (Eq. 3.4),
the distance of a point :math:`p` is :math:`|\\,|p - c| - r\\,|` (Eq. 3.6) -- independent of
the B-spline implementation. The examples of :mod:`perimctl.allocation` use it so their
numbers can be checked by hand; use it the same way to test an allocation policy
(:mod:`perimctl.allocation.policy`) or any code written against ``PerimeterLike``. It is
not a ``perimctl.Perimeter``: paths that need B-splines (batched closest points,
merges and splits) take the per-perimeter route or do not apply.

Examples
--------
>>> from perimctl.allocation import PerimeterLike
>>> from perimctl.allocation.testing import AnalyticCircle
>>> c = AnalyticCircle("A", center=(1.0, 0.0), radius=2.0, n_knots=8)
>>> isinstance(c, PerimeterLike)
True
>>> c.samples.shape, round(c.length, 6)
((8, 2), 12.566371)
>>> float(c.closest_point([[1.0, 5.0]]).distance[0])
3.0
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["AnalyticCircle", "CircleClosestPoint"]


@dataclass(frozen=True)
class CircleClosestPoint:
    """Closest point of a circle to query points: parameter, point, distance."""

    param: NDArray[np.float64]
    point: NDArray[np.float64]
    distance: NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class AnalyticCircle:
    """Counter-clockwise circle ``center + radius (cos 2 pi u, sin 2 pi u)``, ``u`` in [0, 1).

    Parameters
    ----------
    name : str
    center : (float, float)
    radius : float
    n_knots : int, optional
        Number of knot samples (equally spaced in ``u``).
    n_calculated : int, optional
        Number of calculated samples for :attr:`polyline_length`.
    phase : float, optional
        Parameter offset of knot 0 (turns).
    """

    name: str
    center: tuple[float, float] = (0.0, 0.0)
    radius: float = 1.0
    n_knots: int = 24
    n_calculated: int = 1000
    phase: float = 0.0
    knot_params: NDArray[np.float64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "knot_params", np.arange(self.n_knots) / self.n_knots)

    def evaluate(self, u: ArrayLike, der: int = 0) -> NDArray[np.float64]:
        """Point (``der=0``) or ``der``-th derivative with respect to ``u``."""
        a = 2 * np.pi * (np.asarray(u, dtype=float) + self.phase)
        w = 2 * np.pi
        k = der % 4
        c, s = np.cos(a), np.sin(a)
        base = [(c, s), (-s, c), (-c, -s), (s, -c)][k]
        out = self.radius * w**der * np.stack(base, axis=-1)
        return out + (np.asarray(self.center, dtype=float) if der == 0 else 0.0)

    @property
    def samples(self) -> NDArray[np.float64]:
        return self.evaluate(self.knot_params)

    @property
    def calculated_samples(self) -> NDArray[np.float64]:
        return self.evaluate(np.arange(self.n_calculated) / self.n_calculated)

    @property
    def length(self) -> float:
        return float(2 * np.pi * self.radius)

    @property
    def polyline_length(self) -> float:
        m = self.n_calculated
        return float(2 * m * self.radius * np.sin(np.pi / m))

    @property
    def area(self) -> float:
        return float(np.pi * self.radius**2)

    def arclength(self, u: ArrayLike) -> NDArray[np.float64]:
        """Arc length from ``u = 0`` to ``u``."""
        return 2 * np.pi * self.radius * np.asarray(u, dtype=float)

    def closest_point(self, points: ArrayLike) -> CircleClosestPoint:
        """Closest point of the circle to each point (shape ``(k, 2)``)."""
        p = np.atleast_2d(np.asarray(points, dtype=float)) - np.asarray(self.center, dtype=float)
        ang = np.arctan2(p[:, 1], p[:, 0])
        u = np.mod(ang / (2 * np.pi) - self.phase, 1.0)
        r = np.hypot(p[:, 0], p[:, 1])
        return CircleClosestPoint(u, self.evaluate(u), np.abs(r - self.radius))
