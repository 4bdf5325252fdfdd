"""Ring geometry kernels: is a closed polygonal ring simple? (compiled, certified predicates).

The calculated-sample polygon of a perimeter must be a valid polygon shell
(:attr:`perimctl.Perimeter.is_simple`; the thesis requires closed, non
self-intersecting perimeters, Sec. 3.1.2). :func:`_simple_ring_code` decides it with a
monotone-chain sweep whose orientation predicates carry a floating-point error bound, so
every certain answer equals the exact (GEOS) one; rings it cannot certify are left to
GEOS by the caller.

Examples
--------
>>> import numpy as np
>>> from perimctl._kernels.rings import _simple_ring_code
>>> square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
>>> int(_simple_ring_code(square))
1
>>> bow_tie = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
>>> int(_simple_ring_code(bow_tie))
0
"""

from __future__ import annotations

import numpy as np

from . import njit

__all__ = [
    "_box",
    "_chain_pair_code",
    "_clip_chain",
    "_corner_code",
    "_edge_code",
    "_mono_range",
    "_orient_sign",
    "_ring_pair_code",
    "_simple_ring_code",
    "_star_ring",
]


@njit
def _orient_sign(ax, ay, bx, by, cx, cy):  # pragma: no cover
    """Sign of the orientation of ``c`` about line ``a -> b``: +1, -1, or 0 if uncertain.

    The floating-point determinant has the exact sign when its magnitude exceeds
    ``1e-12`` times the sum of its two products' magnitudes (Shewchuk's bound for
    double inputs is ``(3 + 16 eps) eps`` times that sum, ``eps = 2^-53``), so a
    non-zero answer is the sign GEOS's exact predicate gives.
    """
    u = (bx - ax) * (cy - ay)
    v = (by - ay) * (cx - ax)
    det = u - v
    bound = 1e-12 * (abs(u) + abs(v))
    if det > bound:
        return 1
    if det < -bound:
        return -1
    return 0


@njit
def _edge_code(ax, ay, bx, by, cx, cy, dx, dy):  # pragma: no cover
    """Non-adjacent edges ``a b`` and ``c d``: 1 disjoint, 0 crossing, -1 undecided.

    Disjoint (certain) when the bounding boxes are strictly separated or both ends of
    one edge lie strictly on one side of the other's line; a proper crossing (certain)
    when all four orientation signs are certain and alternate; otherwise (touching,
    collinear) undecided.
    """
    if (
        max(ax, bx) < min(cx, dx)
        or max(cx, dx) < min(ax, bx)
        or max(ay, by) < min(cy, dy)
        or max(cy, dy) < min(ay, by)
    ):
        return 1
    s1 = _orient_sign(ax, ay, bx, by, cx, cy)
    s2 = _orient_sign(ax, ay, bx, by, dx, dy)
    if s1 * s2 > 0:
        return 1
    s3 = _orient_sign(cx, cy, dx, dy, ax, ay)
    s4 = _orient_sign(cx, cy, dx, dy, bx, by)
    if s3 * s4 > 0:
        return 1
    if s1 * s2 < 0 and s3 * s4 < 0:
        return 0
    return -1


@njit
def _corner_code(px, py, qx, qy, sx, sy):  # pragma: no cover
    """Adjacent edges ``p q`` and ``q s``: 1 when they certainly meet only at ``q``, else -1.

    Certain when the orientation of ``s`` about ``p q`` is certainly non-zero, or when
    ``(p - q) . (s - q) < 0`` with a margin ``1e-12`` of the products: an angle above
    90 degrees at ``q`` (``q + a u = q + b v`` with ``a, b > 0`` needs ``u`` and ``v``
    parallel and equally directed). A zero-length edge is undecided.
    """
    if _orient_sign(px, py, qx, qy, sx, sy) != 0:
        return 1
    u = (px - qx) * (sx - qx)
    v = (py - qy) * (sy - qy)
    if u + v < -1e-12 * (abs(u) + abs(v)):
        return 1
    return -1


@njit
def _ring_pair_code(pts, i, j):  # pragma: no cover
    """:func:`_edge_code` or :func:`_corner_code` of edges ``i`` and ``j`` of the closed ring."""
    n = pts.shape[0]
    i1 = (i + 1) % n
    j1 = (j + 1) % n
    if j == i1:
        return _corner_code(pts[i, 0], pts[i, 1], pts[j, 0], pts[j, 1], pts[j1, 0], pts[j1, 1])
    if i == j1:
        return _corner_code(pts[j, 0], pts[j, 1], pts[i, 0], pts[i, 1], pts[i1, 0], pts[i1, 1])
    return _edge_code(
        pts[i, 0], pts[i, 1], pts[i1, 0], pts[i1, 1], pts[j, 0], pts[j, 1], pts[j1, 0], pts[j1, 1]
    )


@njit
def _box(pts):  # pragma: no cover
    """``(xmin, ymin, xmax, ymax)`` of the points ``pts (n, 2)`` (compiled)."""
    x0 = pts[0, 0]
    x1 = x0
    y0 = pts[0, 1]
    y1 = y0
    for i in range(1, pts.shape[0]):
        x0 = min(x0, pts[i, 0])
        x1 = max(x1, pts[i, 0])
        y0 = min(y0, pts[i, 1])
        y1 = max(y1, pts[i, 1])
    return x0, y0, x1, y1


@njit
def _mono_range(pts, a0, a1, axis, sgn, lo, hi):  # pragma: no cover
    """Edges ``t0 .. t1 - 1`` of a chain monotone along ``axis`` that meet ``[lo, hi]`` there.

    The chain is edges ``a0 .. a1 - 1`` (vertices ``a0 .. a1``, modulo the ring size),
    strictly increasing along ``axis`` when ``sgn > 0``, decreasing when ``sgn < 0``,
    constant when ``sgn == 0``. An edge meets the interval when its larger end is
    ``>= lo`` and its smaller end ``<= hi``; by monotonicity these edges are consecutive,
    found by two binary searches.
    """
    n = pts.shape[0]
    m = a1 - a0
    if sgn == 0:
        v = pts[a0, axis]
        if lo <= v <= hi:
            return a0, a1
        return a0, a0
    # first edge t whose far end has reached the interval
    t_lo, t_hi = 0, m
    while t_lo < t_hi:
        t = (t_lo + t_hi) // 2
        v = pts[(a0 + t + 1) % n, axis]
        if (v >= lo) if sgn > 0 else (v <= hi):
            t_hi = t
        else:
            t_lo = t + 1
    first = t_lo
    # first edge t whose near end has passed the interval
    t_lo, t_hi = first, m
    while t_lo < t_hi:
        t = (t_lo + t_hi) // 2
        v = pts[(a0 + t) % n, axis]
        if (v > hi) if sgn > 0 else (v < lo):
            t_hi = t
        else:
            t_lo = t + 1
    return a0 + first, a0 + t_lo


@njit
def _clip_chain(pts, a0, a1, sx, sy, x0, x1, y0, y1):  # pragma: no cover
    """Edges ``c0 .. c1 - 1`` of a monotone chain whose boxes meet ``[x0, x1] x [y0, y1]``.

    ``c0 == c1`` if none (:func:`_mono_range` along ``x`` and ``y``, intersected). Every
    edge of the chain that can meet an edge of another chain lies in this range when the
    rectangle is the intersection of the two chains' boxes.
    """
    c0, c1 = _mono_range(pts, a0, a1, 0, sx, x0, x1)
    if c0 < c1:
        e0, e1 = _mono_range(pts, a0, a1, 1, sy, y0, y1)
        c0 = max(c0, e0)
        c1 = min(c1, e1)
    if c1 < c0:
        c1 = c0
    return c0, c1


@njit
def _chain_pair_code(pts, a0, a1, sa, b0, b1, sb, axis):  # pragma: no cover
    """Worst :func:`_ring_pair_code` over edges of two monotone chains overlapping along ``axis``.

    Chain ``a`` is edges ``a0 .. a1 - 1``, ordered along ``axis`` increasingly when
    ``sa > 0`` (else decreasingly); likewise ``b``. Both chains' edge intervals along
    ``axis`` are sorted by both ends, so a merge-like sweep visits every pair whose
    intervals overlap (only those can meet).
    """
    n = pts.shape[0]
    na = a1 - a0
    nb = b1 - b0
    code = 1
    tb = 0
    for ta in range(na):
        i = a0 + ta if sa > 0 else a1 - 1 - ta
        i1 = (i + 1) % n
        lo_a = min(pts[i, axis], pts[i1, axis])
        hi_a = max(pts[i, axis], pts[i1, axis])
        while tb < nb:  # b edges entirely before this a edge are before all later ones
            j = b0 + tb if sb > 0 else b1 - 1 - tb
            j1 = (j + 1) % n
            if max(pts[j, axis], pts[j1, axis]) < lo_a:
                tb += 1
            else:
                break
        for t in range(tb, nb):
            j = b0 + t if sb > 0 else b1 - 1 - t
            j1 = (j + 1) % n
            if min(pts[j, axis], pts[j1, axis]) > hi_a:
                break
            c = _ring_pair_code(pts, min(i, j), max(i, j))
            if c == 0:
                return 0
            if c < 0:
                code = -1
    return code


@njit
def _star_ring(pts):  # pragma: no cover
    """Whether the closed ring ``pts (n, 2)`` is certainly star-shaped about its vertex
    mean ``c`` (then it is simple; compiled, O(n)).

    With ``d_i = p_i - c`` (a floating-point difference has a relative error of at most
    the unit roundoff ``u``, and the sign of the exact one), every consecutive pair must
    turn counter-clockwise with ``d_i x d_{i+1} > 1e-12 |d_i| |d_{i+1}|`` (far above the
    ``~10 u`` relative error of the computed cross product: the exact one is positive
    too), and the polar angle must pass the ray of angle 0 exactly once (the winding
    number about ``c``, counted without any trigonometry). Then the vertex angles
    increase strictly through one turn: each edge spans its own angular sector (under
    pi) and meets each ray of it once, so non-adjacent edges cannot meet and adjacent
    ones meet only at their shared vertex. False is no verdict (the monotone-chain sweep
    of :func:`_simple_ring_code` decides).
    """
    n = pts.shape[0]
    if n < 3:
        return False
    cx = 0.0
    cy = 0.0
    for i in range(n):
        cx += pts[i, 0]
        cy += pts[i, 1]
    cx /= n
    cy /= n
    passes = 0
    ax = pts[n - 1, 0] - cx
    ay = pts[n - 1, 1] - cy
    up_a = ay > 0.0 or (ay == 0.0 and ax > 0.0)  # polar angle in [0, pi)
    for i in range(n):
        bx = pts[i, 0] - cx
        by = pts[i, 1] - cy
        cr = ax * by - ay * bx
        if not (cr > 0.0 and cr * cr > 1e-24 * (ax * ax + ay * ay) * (bx * bx + by * by)):
            return False
        up_b = by > 0.0 or (by == 0.0 and bx > 0.0)
        if up_b and not up_a:  # from [pi, 2 pi) into [0, pi): past the angle 2 pi
            passes += 1
        ax, ay, up_a = bx, by, up_b
    return passes == 1


@njit
def _simple_ring_code(pts, max_chains=256):  # pragma: no cover
    """Whether the closed ring ``pts (n, 2)`` is simple: 1 yes, 0 no, -1 undecided (compiled).

    A ring certainly star-shaped about its vertex mean (:func:`_star_ring`, one pass) is
    simple at once. Otherwise:
    The edges are cut into maximal runs of equal direction quadrant (signs of ``dx``
    and ``dy``, exact for floating-point differences): in such a *monotone chain*
    non-adjacent edges have strictly separated ``x`` (or ``y``) ranges and adjacent
    ones point into the same quadrant, so they cannot fold back; no pair inside a chain
    can meet except at a shared vertex. Pairs of chains whose bounding boxes (their end
    points) are strictly separated cannot meet either; the remaining pairs are swept
    (:func:`_chain_pair_code`) and every overlapping pair of edges is decided by
    :func:`_ring_pair_code`. The ring is simple when every pair is certainly disjoint or
    meets only at its shared vertex; one certain proper crossing makes it not simple;
    anything else (touching, collinear or zero-length edges, a non-finite coordinate,
    more than ``max_chains`` chains) is undecided. A simple ring of at least 3 vertices
    is a valid polygon shell (GEOS: no self-intersection or self-touching), which is
    what :attr:`Perimeter.is_simple` asks.
    """
    n = pts.shape[0]
    if n < 3:
        return -1
    for i in range(n):
        if not (np.isfinite(pts[i, 0]) and np.isfinite(pts[i, 1])):
            return -1
    if _star_ring(pts):  # (most perimeters: one O(n) pass instead of the sweep)
        return 1
    start = np.empty(n + 1, dtype=np.int64)
    sx = np.empty(n, dtype=np.int64)
    sy = np.empty(n, dtype=np.int64)
    m = 0
    px = 0
    py = 0
    for i in range(n):
        j = (i + 1) % n
        dx = pts[j, 0] - pts[i, 0]
        dy = pts[j, 1] - pts[i, 1]
        qx = 1 if dx > 0 else (-1 if dx < 0 else 0)
        qy = 1 if dy > 0 else (-1 if dy < 0 else 0)
        if qx == 0 and qy == 0:
            return -1  # repeated sample: GEOS decides
        if i == 0 or qx != px or qy != py or qx == 0 or qy == 0:
            if m >= max_chains:
                return -1
            start[m] = i
            sx[m] = qx
            sy[m] = qy
            m += 1
            px = qx
            py = qy
    start[m] = n
    code = 1
    for a in range(m):
        a0 = start[a]
        a1 = start[a + 1]
        ea = a1 % n
        ax0 = min(pts[a0, 0], pts[ea, 0])
        ax1 = max(pts[a0, 0], pts[ea, 0])
        ay0 = min(pts[a0, 1], pts[ea, 1])
        ay1 = max(pts[a0, 1], pts[ea, 1])
        for b in range(a + 1, m):
            b0 = start[b]
            b1 = start[b + 1]
            eb = b1 % n
            if (
                max(pts[b0, 0], pts[eb, 0]) < ax0
                or ax1 < min(pts[b0, 0], pts[eb, 0])
                or max(pts[b0, 1], pts[eb, 1]) < ay0
                or ay1 < min(pts[b0, 1], pts[eb, 1])
            ):
                continue
            # only edges inside the intersection of the two boxes can meet
            x0 = max(ax0, min(pts[b0, 0], pts[eb, 0]))
            x1 = min(ax1, max(pts[b0, 0], pts[eb, 0]))
            y0 = max(ay0, min(pts[b0, 1], pts[eb, 1]))
            y1 = min(ay1, max(pts[b0, 1], pts[eb, 1]))
            c0, c1 = _clip_chain(pts, a0, a1, sx[a], sy[a], x0, x1, y0, y1)
            d0, d1 = _clip_chain(pts, b0, b1, sx[b], sy[b], x0, x1, y0, y1)
            if c0 == c1 or d0 == d1:
                continue
            if sx[a] != 0 and sx[b] != 0 and (sy[a] == 0 or sy[b] == 0 or x1 - x0 <= y1 - y0):
                c = _chain_pair_code(pts, c0, c1, sx[a], d0, d1, sx[b], 0)
            elif sy[a] != 0 and sy[b] != 0:
                c = _chain_pair_code(pts, c0, c1, sy[a], d0, d1, sy[b], 1)
            else:  # a vertical and a horizontal chain: every pair
                c = 1
                for i in range(c0, c1):
                    for j in range(d0, d1):
                        cc = _ring_pair_code(pts, i, j)
                        if cc == 0:
                            return 0
                        if cc < 0:
                            c = -1
            if c == 0:
                return 0
            if c < 0:
                code = -1
    return code
