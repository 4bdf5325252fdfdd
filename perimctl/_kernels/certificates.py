"""Ring-certificate kernels: which sample rings are certainly valid, certainly not, or undecided.

:func:`perimctl.rings_ok` checks many moved sample rings at once (finite, no two samples
within ``min_distance``, simple, non-zero area). :func:`ring_certificates` decides every
ring whose answer floating point certifies and leaves the rest to the exact (cKDTree and
GEOS) branch of :mod:`perimctl.perimeter.certificates`; every certain answer equals the
exact one.

Examples
--------
>>> import numpy as np
>>> from perimctl._kernels.certificates import ring_certificates
>>> square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
>>> bow_tie = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
>>> pts = np.concatenate((square, bow_tie))
>>> offsets = np.array([0, 4, 8])
>>> order = np.lexsort((pts[:, 0], np.repeat([0, 1], 4)))
>>> codes, sizes = np.empty(2, dtype=np.int64), np.empty(2)
>>> ring_certificates(pts, offsets, order, 1e-9, codes, sizes)
>>> codes.tolist(), sizes.tolist()
([1, 0], [1.0, 1.0])
"""

from __future__ import annotations

import numpy as np

from . import njit
from .rings import _simple_ring_code

__all__ = ["ring_certificates"]


@njit
def ring_certificates(pts, offsets, order, min_distance, codes, sizes):  # pragma: no cover
    """Certified :func:`perimctl.rings_ok` answers of the rings packed in ``pts``.

    Ring ``r`` is ``pts[offsets[r] : offsets[r + 1]]`` (``offsets`` int64, ``m + 1``
    entries); ``order[offsets[r] : offsets[r + 1]]`` are the indices (into ``pts``) of
    ring ``r``'s samples in order of increasing x (any order among ties), sorted by the
    caller with numpy (:func:`perimctl.perimeter.certificates._x_order`): sorting outside
    the kernel spares compiling numba's sort, a large part of a fresh checkout's first
    run. Fills the caller's ``codes`` (int64, ``(m,)``: 1 passes, 0 fails, -1
    undecided: the exact test must decide) and ``sizes`` (``(m,)``: the largest
    bounding-box side, ``nan`` if not finite); filling arrays the caller allocated saves
    boxing two new arrays per call. Certified conclusions, each exact:

    * a non-finite coordinate fails;
    * a pair of samples fails when identical or when its squared distance is below
      ``min_distance^2 (1 - 1e-9)``; all pairs pass when every squared distance exceeds
      ``min_distance^2 (1 + 1e-9)`` (the margins exceed the rounding of the squared
      distances, so the KD-tree's ``distance <= min_distance`` agrees);
    * pairs of edges are decided by the monotone-chain test of the curves
      (:func:`perimctl._kernels.rings._simple_ring_code`: certified orientation signs,
      bounding boxes; touching, collinear overlaps and zero-length edges undecided);
    * a ring whose edges meet only at shared vertices is a simple polygon (Jordan), so
      its area is positive; the shoelace area must also exceed ``1e-9 size^2`` (else
      undecided) so that the float area test of the exact branch agrees.

    Everything else (touching, collinear overlaps, near-coincident samples) is left to
    the exact branch.
    """
    m = offsets.size - 1
    r2 = min_distance * min_distance
    r2_lo = r2 * (1.0 - 1e-9)
    r2_hi = r2 * (1.0 + 1e-9)
    tiny = min_distance > 0 and (r2 == 0.0 or r2 > 1e300)
    for r in range(m):
        o0 = offsets[r]
        n = offsets[r + 1] - o0
        sizes[r] = np.nan
        finite = True
        for i in range(o0, o0 + n):
            if not (np.isfinite(pts[i, 0]) and np.isfinite(pts[i, 1])):
                finite = False
        if not finite:
            codes[r] = 0
            continue
        xmin = pts[o0, 0]
        xmax = xmin
        ymin = pts[o0, 1]
        ymax = ymin
        for i in range(o0, o0 + n):
            xmin = min(xmin, pts[i, 0])
            xmax = max(xmax, pts[i, 0])
            ymin = min(ymin, pts[i, 1])
            ymax = max(ymax, pts[i, 1])
        size = max(xmax - xmin, ymax - ymin)
        sizes[r] = size
        if n < 3 or tiny:
            codes[r] = -1
            continue
        code = 1
        # pairs of samples, swept in order of x: once (x_j - x_i)^2 > r2_hi the pair and
        # every later one pass (the rounded d2 >= the rounded dx^2), so only pairs that
        # can fail or be undecided are visited; the outcome (0 if any pair fails, else -1
        # if any is undecided) does not depend on the order they are visited in
        srt = order[o0 : o0 + n]
        for a in range(n):
            i = srt[a]
            for b in range(a + 1, n):
                j = srt[b]
                dx = pts[j, 0] - pts[i, 0]
                if dx * dx > r2_hi:
                    break
                dy = pts[j, 1] - pts[i, 1]
                d2 = dx * dx + dy * dy
                if (dx == 0.0 and dy == 0.0) or d2 < r2_lo:
                    code = 0
                    break
                if d2 <= r2_hi:
                    code = -1
            if code == 0:
                break
        if code == 0:
            codes[r] = 0
            continue
        # pairs of edges: the monotone-chain test of the curves (same certificates)
        e = _simple_ring_code(pts[o0 : o0 + n])
        if e == 0:
            codes[r] = 0
            continue
        if e < 0:
            code = -1
        if code == 1:
            area = 0.0
            for i in range(n):
                j = o0 + (i + 1) % n
                area += pts[o0 + i, 0] * pts[j, 1] - pts[o0 + i, 1] * pts[j, 0]
            if not abs(0.5 * area) > 1e-9 * size * size:
                code = -1
        codes[r] = code
