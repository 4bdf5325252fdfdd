"""The knot samples of a perimeter a robot has visited, and the unvisited length (Sec. 3.3.5).

*Visited samples* (:class:`VisitedSamples`) are tracked per robot by knot index; a full
lap resets them. The unvisited length replaces :math:`L` in the robot's own coverage
efficiency (Eq. 3.27). Here it is the accurate spline arc length minus the arc length of
every knot interval whose both ends were visited (``rule="arc"``, :func:`unvisited_length`);
the printed Eq. 3.27 (``rule="printed"``) subtracts the chords between consecutive visited
samples, which also counts the jump between non-adjacent visited samples when the visited
set is not contiguous (erratum ``ALC-3.27-GAP``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .efficiency import AllocationError, PerimeterLike
from .exit_table import _samples, knot_segment_lengths

if TYPE_CHECKING:
    from ._cache import _AllocationCache

__all__ = ["VisitedSamples", "unvisited_length"]


@dataclass(frozen=True, eq=False)
class VisitedSamples:
    """Knot samples of one perimeter visited by one robot (Sec. 3.3.5). Immutable.

    Create with :meth:`start`; :meth:`advance` returns an updated copy.

    Attributes
    ----------
    perimeter : str
    mask : ndarray of bool, shape (n,)
        Visited knot samples (read-only).
    last : int
        Last knot index reached (-1 before the first).
    laps : int
        Completed laps (each one reset the visited set).
    max_jump : int or None
        A forward step longer than this is taken as a jump or a step backwards and
        marks only the new index (default ``None``: half the knot count).

    Examples
    --------
    >>> import perimctl as pc
    >>> v = pc.VisitedSamples.start("A", 6, index=4)
    >>> v = v.advance(1)          # 4 -> 5 -> 0 -> 1 counter-clockwise
    >>> v.visited_indices, v.laps
    ((0, 1, 4, 5), 0)
    >>> v.advance(3).laps         # 2, 3 complete the lap: reset to {3}
    1
    """

    perimeter: str
    mask: NDArray[np.bool_]
    last: int = -1
    laps: int = 0
    max_jump: int | None = None

    @classmethod
    def start(
        cls,
        perimeter: str,
        n_samples: int,
        *,
        index: int | None = None,
        max_jump: int | None = None,
    ) -> VisitedSamples:
        """Empty visited set (or just ``index``) for a perimeter with ``n_samples`` knots."""
        if int(n_samples) < 1:
            raise AllocationError(f"perimeter {perimeter!r}", "needs at least one knot sample")
        mask = np.zeros(int(n_samples), dtype=bool)
        last = -1
        if index is not None:
            last = cls._check_index(perimeter, index, mask.size)
            mask[last] = True
        mask.setflags(write=False)
        return cls(perimeter, mask, last, 0, max_jump)

    @staticmethod
    def _check_index(perimeter: str, index: int, n: int) -> int:
        i = int(index)
        if not 0 <= i < n:
            raise AllocationError(f"perimeter {perimeter!r}", f"has no knot sample {index!r}")
        return i

    @property
    def n_samples(self) -> int:
        return int(self.mask.size)

    @property
    def visited_indices(self) -> tuple[int, ...]:
        return tuple(int(i) for i in np.flatnonzero(self.mask))

    def advance(self, index: int, *, direction: Literal[1, -1] = 1) -> VisitedSamples:
        """Mark every knot from :attr:`last` to ``index`` travelling in ``direction``.

        ``direction=1`` is increasing index (counter-clockwise). When all samples are
        visited the lap is complete: :attr:`laps` increases and the set restarts
        with ``index`` only.
        """
        n = self.mask.size
        i = self._check_index(self.perimeter, index, n)
        if direction not in (1, -1):
            raise AllocationError("direction", f"must be 1 or -1, got {direction!r}")
        mask = self.mask.copy()
        last = self.last
        if last < 0:
            mask[i] = True
        else:
            steps = (direction * (i - last)) % n
            if steps > (n // 2 if self.max_jump is None else self.max_jump):
                steps = 0
                mask[i] = True
            if steps < 8:  # (a robot's reference crosses a knot or two at a time)
                for s in range(steps + 1):
                    mask[(last + direction * s) % n] = True
            else:
                mask[(last + direction * np.arange(steps + 1)) % n] = True
        laps = self.laps
        if np.count_nonzero(mask) == n:  # (all visited; a ufunc reduction costs more here)
            laps += 1
            mask[:] = False
            mask[i] = True
        mask.setflags(write=False)
        return VisitedSamples(self.perimeter, mask, i, laps, self.max_jump)

    def _check_perimeter(
        self, perimeter: PerimeterLike, cache: _AllocationCache | None
    ) -> NDArray[np.float64]:
        """The knot samples of ``perimeter``, checked to be the tracked one with our count."""
        if perimeter.name != self.perimeter:
            raise AllocationError(
                f"perimeter {perimeter.name!r}", f"is not the tracked {self.perimeter!r}"
            )
        samples = (
            cache.samples(perimeter) if cache is not None else _samples(perimeter, perimeter.name)
        )
        n = len(samples)
        if n != self.n_samples:
            raise AllocationError(
                f"perimeter {perimeter.name!r}",
                f"has {n} knot samples, the visited set has {self.n_samples}; restart it",
            )
        return samples

    def unvisited_length(
        self, perimeter: PerimeterLike, *, rule: Literal["arc", "printed"] = "arc"
    ) -> float:
        """Eq. 3.27 for ``perimeter`` (must be the tracked one); see :func:`unvisited_length`.

        Parameters
        ----------
        perimeter : PerimeterLike
            The tracked perimeter, with :attr:`n_samples` knot samples.
        rule : {"arc", "printed"}, optional
            ``"arc"`` (default): the spline arc length minus every knot interval whose
            both ends were visited. ``"printed"``: Eq. 3.27 as printed, the polyline length
            minus the chords between consecutive visited samples (erratum ``ALC-3.27-GAP``).

        Examples
        --------
        >>> import numpy as np, perimctl as pc
        >>> from perimctl.allocation.testing import AnalyticCircle as C
        >>> c = C("A", radius=1.0, n_knots=8)
        >>> v = pc.VisitedSamples.start("A", 8, index=0).advance(2)   # knots 0, 1, 2
        >>> round(v.unvisited_length(c), 6) == round(2 * np.pi * 6 / 8, 6)
        True
        """
        return self._unvisited_length(perimeter, rule, None)

    def _unvisited_length(
        self,
        perimeter: PerimeterLike,
        rule: Literal["arc", "printed"],
        cache: _AllocationCache | None,
    ) -> float:
        """:meth:`unvisited_length`; with a per-run ``cache`` the knot samples and the
        knot-interval lengths of the perimeter object are computed once."""
        samples = self._check_perimeter(perimeter, cache)
        if rule == "arc":
            seg = (
                cache.knot_segment_lengths(perimeter)
                if cache is not None
                else knot_segment_lengths(perimeter)
            )
            return unvisited_length(seg, self.mask, total=float(perimeter.length))
        if rule == "printed":
            s = samples[self.mask]
            chords = (
                float(np.sum(np.linalg.norm(np.diff(s, axis=0), axis=1))) if len(s) > 1 else 0.0
            )
            return float(perimeter.polyline_length) - chords
        raise AllocationError("rule", f"must be 'arc' or 'printed', got {rule!r}")


def unvisited_length(
    segment_lengths: ArrayLike, visited: ArrayLike, *, total: float | None = None
) -> float:
    """Unvisited length of a perimeter (Eq. 3.27, arc-length form).

    Parameters
    ----------
    segment_lengths : array_like, shape (n,)
        Length of knot interval ``i`` -> ``i + 1`` (last wraps to 0), e.g.
        :func:`knot_segment_lengths`.
    visited : array_like of bool, shape (n,)
        Visited knot samples.
    total : float, optional
        Perimeter length (default: the sum of the segments).

    Returns
    -------
    float
        ``total`` minus the intervals whose both ends are visited, at least 0.

    Examples
    --------
    Knots 0, 1, 2 and 4 of six unit intervals visited: intervals 0-1 and 1-2 count,
    the gap 2-4 does not (the printed Eq. 3.27 would subtract the chord 2-4 too):

    >>> import perimctl as pc
    >>> pc.unvisited_length([1.0] * 6, [1, 1, 1, 0, 1, 0])
    4.0
    """
    seg = np.asarray(segment_lengths, dtype=float)
    v = np.asarray(visited, dtype=bool)
    if seg.ndim != 1 or v.shape != seg.shape:
        raise AllocationError(
            "visited", f"must have the shape of segment_lengths {seg.shape}, got {v.shape}"
        )
    if not (np.isfinite(seg).all() and (seg >= 0).all()):
        raise AllocationError("segment_lengths", "must be finite and non-negative")
    L = float(seg.sum()) if total is None else float(total)
    done = float(seg[v & np.roll(v, -1)].sum()) if seg.size > 1 else 0.0
    return max(L - done, 0.0)
