"""Geometric safety of moved sample rings: the checks a motion step must pass.

The thesis requires every perimeter to be a closed curve without self-intersections
(Sec. 3.1.2) and lets its knot samples move (Sec. 3.1.4). Whatever a motion model
proposes, the :class:`~perimctl.PerimeterSet` only applies a step whose moved ring of
samples is still valid:

* :func:`rings_ok` checks many rings at once: each must be finite, simple, of non-zero
  area, with no two samples within ``min_distance``. A compiled certificate
  (:mod:`perimctl._kernels.certificates`) decides every ring whose answer floating point
  certifies; the rest (touching or collinear edges, samples at about ``min_distance``)
  get the exact test (``cKDTree`` and vectorised GEOS predicates). Both give the same
  answers.
* :func:`safe_displacement` applies one proposed displacement, halving it up to
  ``max_halvings`` times while the moved ring fails, and rejecting it (the samples do
  not move) if no fraction passes; :class:`MotionStep` reports what was applied.

These are properties of rings of points, not of any motion model: the models live in
:mod:`perimctl.perimeter.motion` (which re-exports these names).

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> p = pc.circle(n=8)
>>> d = np.zeros_like(p); d[0] = [-2.0, 0.0]    # sample 0 would jump across the ring
>>> step = pc.safe_displacement(p, d, min_distance=1e-9)
>>> step.scale, step.shrunk
(0.5, True)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from .._kernels.certificates import ring_certificates

__all__ = ["MotionStep", "rings_ok", "safe_displacement"]


@dataclass(frozen=True)
class MotionStep:
    """Outcome of :func:`safe_displacement`.

    Attributes
    ----------
    samples : ndarray, shape (n, 2)
        The new samples (the old ones if the step was rejected).
    scale : float
        Fraction of the proposed displacement that was applied (1, 1/2, ... or 0).

    Examples
    --------
    >>> import numpy as np
    >>> from perimctl.perimeter.certificates import MotionStep
    >>> s = MotionStep(np.zeros((3, 2)), 0.25)
    >>> s.shrunk, s.rejected
    (True, False)
    """

    samples: np.ndarray
    scale: float

    @property
    def shrunk(self) -> bool:
        """The step was applied only partially (0 < scale < 1)."""
        return 0.0 < self.scale < 1.0

    @property
    def rejected(self) -> bool:
        """The step was rejected entirely (the samples did not move)."""
        return self.scale == 0.0


def _ring_ok(p: np.ndarray, min_distance: float) -> bool:
    return bool(rings_ok([p], min_distance=min_distance)[0][0])


def _rings_ok_exact(
    rings: Sequence[np.ndarray], min_distance: float
) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """:func:`rings_ok` by cKDTree and vectorised GEOS predicates (the exact branch)."""
    m = len(rings)
    ok = np.zeros(m, dtype=bool)
    size = np.full(m, np.nan)
    if m == 0:
        return ok, size
    lens = np.array([len(r) for r in rings])
    allp = np.concatenate([np.asarray(r, dtype=float) for r in rings])
    ids = np.repeat(np.arange(m), lens)
    finite = np.bincount(ids, weights=~np.isfinite(allp).all(axis=1), minlength=m) == 0
    if not finite.any():
        return ok, size
    sel = finite[ids]
    p, pid = allp[sel], ids[sel]
    close = np.zeros(m, dtype=bool)
    pairs = cKDTree(p).query_pairs(min_distance, output_type="ndarray")
    if len(pairs):
        same = pid[pairs[:, 0]] == pid[pairs[:, 1]]
        close[pid[pairs[same, 0]]] = True
    fin = np.flatnonzero(finite)
    lr = shapely.linearrings(p, indices=np.searchsorted(fin, pid))
    area = shapely.area(shapely.polygons(lr))
    ok[fin] = ~close[fin] & shapely.is_simple(lr) & (np.abs(area) > 0)
    b = shapely.bounds(lr)
    size[fin] = np.maximum(b[:, 2] - b[:, 0], b[:, 3] - b[:, 1])
    return ok, size


def _x_order(x: np.ndarray, offsets: np.ndarray, lens: np.ndarray) -> np.ndarray:
    """Indices into ``x`` sorting every ring's slice ``offsets[r] : offsets[r + 1]`` by x.

    One row-wise ``argsort`` per distinct ring length (rings of a set mostly share one),
    which is several times faster than one ``lexsort`` over all rings.
    """
    order = np.empty(x.size, dtype=np.int64)
    for n in np.unique(lens):
        idx = offsets[:-1][lens == n][:, None] + np.arange(n)
        order[idx] = np.take_along_axis(idx, np.argsort(x[idx], axis=1), axis=1)
    return order


def rings_ok(
    rings: Sequence[np.ndarray], *, min_distance: float
) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """The check of :func:`safe_displacement` for many sample rings at once.

    A ring passes when it is finite, simple (the closed, non-self-intersecting
    perimeter of thesis Sec. 3.1.2), of non-zero area and has no two samples within
    ``min_distance``. A compiled test decides every ring whose answer floating point
    certifies (:func:`perimctl._kernels.certificates.ring_certificates`: all pairs of
    samples, and the edges by monotone chains); the rest (touching or collinear edges,
    samples at about ``min_distance``) get the exact test: one ``cKDTree`` over those
    rings (pairs of different rings ignored) and vectorised GEOS predicates. Both give
    the same answers.

    Parameters
    ----------
    rings : sequence of array_like, each shape (n, 2)
        The sample rings (closed implicitly: the last sample joins the first).
    min_distance : float
        Smallest allowed distance between two samples of one ring.

    Returns
    -------
    ok : ndarray of bool, shape (m,)
    size : ndarray, shape (m,)
        Largest bounding-box side of each ring (``nan`` for non-finite rings).

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> bow = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
    >>> pc.rings_ok([pc.circle(n=8), bow], min_distance=1e-9)[0].tolist()
    [True, False]
    """
    m = len(rings)
    if m == 0:
        return np.zeros(0, dtype=bool), np.zeros(0)
    arrs = [np.asarray(r, dtype=float) for r in rings]
    if any(a.ndim != 2 or a.shape[1:] != (2,) for a in arrs):
        return _rings_ok_exact(arrs, min_distance)
    lens = np.array([a.shape[0] for a in arrs], dtype=np.int64)
    offsets = np.zeros(m + 1, dtype=np.int64)
    np.cumsum(lens, out=offsets[1:])
    pts = np.ascontiguousarray(np.concatenate(arrs), dtype=float)
    return _rings_ok_stacked(pts, offsets, arrs, min_distance)


def _rings_ok_stacked(
    pts: np.ndarray, offsets: np.ndarray, arrs: Sequence[np.ndarray], min_distance: float
) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """:func:`rings_ok` of the rings ``arrs`` given also stacked: ``pts (N, 2)`` float64,
    C-contiguous, ring ``r`` in rows ``offsets[r] : offsets[r + 1]`` (int64)."""
    m = len(arrs)
    lens = np.diff(offsets)
    codes = np.empty(m, dtype=np.int64)
    size = np.empty(m)
    order = _x_order(pts[:, 0], offsets, lens)
    ring_certificates(pts, offsets, order, float(min_distance), codes, size)
    ok = codes == 1
    todo = np.flatnonzero(codes < 0)
    if todo.size:
        ok[todo], size[todo] = _rings_ok_exact([arrs[k] for k in todo.tolist()], min_distance)
    return ok, size


def safe_displacement(
    samples: np.ndarray,
    displacement: np.ndarray,
    *,
    min_distance: float,
    max_halvings: int = 4,
) -> MotionStep:
    """Apply a displacement unless it would break the sample ring.

    The step is accepted when the moved ring passes :func:`rings_ok` (simple, no
    self-intersection, no two samples closer than ``min_distance``); otherwise it is
    halved up to ``max_halvings`` times, and rejected (samples unchanged) if no
    fraction is safe. The current ring is assumed valid.

    Parameters
    ----------
    samples : array_like, shape (n, 2)
        The current (valid) sample ring.
    displacement : array_like, shape (n, 2)
        The proposed displacement of each sample (a motion model's ``displace``).
    min_distance : float
        Smallest allowed distance between two samples after the step.
    max_halvings : int, optional
        How often an unsafe step is halved before it is rejected.

    Returns
    -------
    MotionStep
        The new samples and the fraction of ``displacement`` applied.

    Examples
    --------
    >>> import numpy as np
    >>> import perimctl as pc
    >>> p = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    >>> d = np.zeros_like(p); d[1] = [-0.5, 1.5]           # would cross the ring
    >>> pc.safe_displacement(p, d, min_distance=1e-9).scale
    0.5
    """
    p = np.asarray(samples, dtype=float)
    d = np.asarray(displacement, dtype=float)
    if not d.any():
        return MotionStep(p, 1.0)
    scale = 1.0
    for _ in range(max_halvings + 1):
        q = p + scale * d
        if _ring_ok(q, min_distance):
            return MotionStep(q, scale)
        scale *= 0.5
    return MotionStep(p, 0.0)
