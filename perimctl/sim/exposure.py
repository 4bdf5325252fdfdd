"""Hazard exposure: which robots have their body inside a region other than their own.

A robot's *footprint* is the disc of its radius around its position; it is *exposed* at a
step when the footprint overlaps a region (the inside of a perimeter's curve, as its
calculated samples outline it) other than the one it is assigned to (the boundary band of
its own target is where it must go). The simulator records one flag per step and robot
(:attr:`perimctl.SimulationResult.hazard`); the summary adds them up
(``hazard_exposure_s``, ``hazard_exposure_m``, :meth:`perimctl.SimulationResult.summary`).

Perimeters change only at a perimeter update, so :class:`HazardLog` evaluates the steps
since the previous update in one batch against the regions of that interval. The
positions in the regions' bounding boxes (grown by the radius) are found by a compiled
sorted sweep (:func:`~perimctl._kernels.boxes.points_in_boxes`: each robot's positions
compared only with the boxes near their own box), so the cost grows with the robots and
the regions, not with their product. The pairs of a robot and a region other than its own are
kept, and only those are tested exactly (:func:`shapely.dwithin` on the outline; 1000
calculated samples are thinned to every 5th, whose chords stay within a millimetre of the
curve).

Examples
--------
>>> import numpy as np, perimctl as pc
>>> from perimctl.sim.exposure import HazardLog
>>> a = pc.Perimeter(pc.circle(n=40, radius=1.0, center=(0.0, 0.0)), name="A", degree=5)
>>> log = HazardLog(2, radius=0.2)
>>> pos = np.array([[[0.0, 1.1], [5.0, 0.0]]])       # robot 0 overlaps A's edge
>>> log.record(pos, np.array([[-1, -1]]), [a], {"A": 0})
>>> log.flags[:1].tolist()
[[True, False]]
>>> log.record(pos, np.array([[0, -1]]), [a], {"A": 0})   # now A is its own target
>>> log.flags[1:2].tolist()
[[False, False]]
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from .._kernels.boxes import points_in_boxes

__all__ = ["HazardLog", "exposure_totals", "leaving_rows"]


class HazardLog:
    """Growable ``(rows, R)`` exposure flags of a run, filled in batches of rows.

    Parameters
    ----------
    n_robots : int
    radius : float
        Robot radius (m): the footprint.
    capacity : int
        Initial number of rows.
    """

    def __init__(self, n_robots: int, *, radius: float, capacity: int = 256) -> None:
        self.radius = float(radius)
        self.flags = np.zeros((max(1, capacity), n_robots), dtype=bool)
        self.done = 0  # rows evaluated so far
        # id -> (perimeter, box, its outline once asked for)
        self._cache: dict[int, tuple[Any, NDArray, Any]] = {}

    def _ensure(self, rows: int) -> None:
        if rows > len(self.flags):
            grown = np.zeros((max(rows, 2 * len(self.flags)), self.flags.shape[1]), dtype=bool)
            grown[: len(self.flags)] = self.flags
            self.flags = grown

    def _outline(self, per: Any) -> shapely.Polygon:
        from ..navigation.planning import thinned_samples

        per_, box, poly = self._cache[id(per)]
        if poly is None:
            poly = shapely.Polygon(thinned_samples(per))
            if not poly.is_valid:
                poly = shapely.make_valid(poly)
            self._cache[id(per)] = (per_, box, poly)
        return poly

    def record(
        self,
        positions: NDArray[np.float64],
        assigned: NDArray[np.integer],
        perimeters: Sequence[Any],
        pid_index: Mapping[str, int],
    ) -> None:
        """Evaluate the next ``n`` rows: ``(n, R, 2)`` positions, ``(n, R)`` assigned ids.

        ``perimeters`` are the regions of those rows, ``pid_index`` maps their names to
        the ids of ``assigned`` (-1: unassigned, every region counts).
        """
        pos = np.asarray(positions, dtype=float)
        n = pos.shape[0]
        k0 = self.done
        self._ensure(k0 + n)
        self.done = k0 + n
        pers = list(perimeters)
        if not n or not pers:
            return
        if len(self._cache) > len(pers):  # (forget the regions of earlier rows: each
            # would keep its refit's output arrays alive)
            keep = {id(p) for p in pers}
            for key in [k for k in self._cache if k not in keep]:
                del self._cache[key]
        from ..navigation.planning import bounding_boxes

        new = [p for p in pers if (e := self._cache.get(id(p))) is None or e[0] is not p]
        fresh = bounding_boxes(new, self.radius)
        for q, box in zip(new, fresh, strict=True):
            self._cache[id(q)] = (q, box, None)
        if len(new) == len(pers):  # (every region new, e.g. all refitted: those rows)
            boxes = fresh
        else:
            boxes = np.array([self._cache[id(p)][1] for p in pers])  # (all cached above)
        flat = pos.reshape(-1, 2)
        li, pj = _pairs_in_boxes(pos, boxes)
        pid = np.array([pid_index[p.name] for p in pers])
        other = np.asarray(assigned).reshape(-1)[li] != pid[pj]
        li, pj = li[other], pj[other]
        if not li.size:
            return
        polys = np.array([self._outline(pers[j]) for j in pj.tolist()], dtype=object)
        hit = shapely.dwithin(polys, shapely.points(flat[li]), self.radius)
        out = self.flags[k0 : k0 + n].reshape(-1)
        out[li[hit]] = True

    def result(self, rows: int) -> NDArray[np.bool_]:
        """A copy of the first ``rows`` rows."""
        return self.flags[:rows].copy()


def _pairs_in_boxes(
    pos: NDArray[np.float64], boxes: NDArray[np.float64]
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """``(row * R + robot, box)`` of every position ``pos (n, R, 2)`` in a closed box.

    A position on an edge is in it (:func:`~perimctl._kernels.boxes.points_in_boxes`,
    compiled; it replaced an R-tree query of :class:`shapely.STRtree`, whose tree of
    ``shapely.box`` geometries was built anew at every update: the measurement is in
    ``analysis/README.md``).
    """
    return points_in_boxes(pos, boxes)


def exposure_totals(
    flags: NDArray[np.bool_], positions: NDArray[np.float64], dt: float,
    mask: NDArray[np.bool_] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:  # fmt: skip
    """Per robot: seconds and metres with the footprint in another region.

    Row ``k`` flagged counts ``dt`` and the step from row ``k`` to ``k + 1`` (the last
    row, the end of the run, counts neither); ``mask`` restricts to some rows (e.g. the
    robot in transit).

    Examples
    --------
    >>> import numpy as np
    >>> f = np.array([[True], [True], [False]])
    >>> x = np.array([[[0.0, 0.0]], [[0.1, 0.0]], [[0.3, 0.0]]])
    >>> s, m = exposure_totals(f, x, 0.5)
    >>> s.tolist(), np.round(m, 6).tolist()
    ([1.0], [0.3])
    """
    f = np.asarray(flags, dtype=bool)[:-1]
    if mask is not None:
        f = f & np.asarray(mask, dtype=bool)[:-1]
    step = np.hypot(*np.diff(np.asarray(positions)[..., :2], axis=0).transpose(2, 0, 1))
    return f.sum(axis=0) * float(dt), (step * f).sum(axis=0)


def leaving_rows(flags: NDArray[np.bool_], transit: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """The exposed rows of a robot getting out of a region it did not enter.

    A transit (a run of transit rows) that begins exposed -- the robot starts in a region,
    or a reallocation sends it away from the perimeter whose boundary it tracked -- first
    spends the run of exposed rows at its beginning getting out; those rows are *leaving*
    (the rest of a transit's exposed rows are regions the robot entered).

    Examples
    --------
    >>> import numpy as np
    >>> f = np.array([1, 1, 0, 1, 0, 1, 1], dtype=bool)[:, None]
    >>> t = np.array([1, 1, 1, 1, 0, 1, 1], dtype=bool)[:, None]
    >>> leaving_rows(f, t)[:, 0].astype(int).tolist()
    [1, 1, 0, 0, 0, 1, 1]
    """
    f = np.asarray(flags, dtype=bool)
    t = np.asarray(transit, dtype=bool)
    out = np.zeros_like(f)
    if not len(f):
        return out
    out[0] = f[0] & t[0]
    for k in range(1, len(f)):  # (T steps of vector work over the robots)
        begins = t[k] & ~t[k - 1]
        out[k] = f[k] & t[k] & (begins | out[k - 1])
    return out
