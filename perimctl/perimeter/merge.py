"""Perimeter merge (thesis Sec. 3.1.3.3, Algorithm 1), done with shapely.

Two perimeters merge when their curves intersect or come closer than the
merge distance (the diameter of the circle circumscribing the robot). The
"closer than" graph over all perimeters is built with a shapely ``STRtree``
(``dwithin`` query on the calculated-sample polygons) and each connected
component merges at once (:func:`merge_groups`), so three or more perimeters
can merge in one step.

How a group is merged (:func:`merge_samples`), instead of Algorithm 1's
convex-hull walk (erratum PER-MERGE):

1. the knot-sample polygons of the group are united;
2. every pair of the group that is near (:func:`near_pairs`, the same
   inclusive predicate on the same calculated-sample polygons as the
   detection) but whose knot-sample polygons do not overlap (disjoint or
   touching) gets a *bridge*: the convex hull of the knot samples of each side
   that are within the merge distance of the other (at least the two nearest,
   plus their ring neighbours), so the union is one polygon and the narrow
   passage between them is filled;
3. the exterior ring of the union is walked; its vertices that are original
   knot samples are kept in ring order, the crossing points created by the
   union are dropped, and every sample inside the union (or on a hole) is
   discarded. Dropping a crossing point means adding the notch triangle
   between it and its two neighbouring samples; where that chord cuts another
   edge (thin slivers of nearly collinear edges) the new crossings are filled
   in the same way, round after round, so the region only grows
   (``MergeResult.rounds``).
   Concavities away from the passage are kept: the result is not the convex
   hull;
4. the result is checked to be a simple polygon that covers every input
   sample polygon (otherwise :class:`~perimctl.PerimeterError`).

Optionally (``fill_spacing``), the new edges created by the merge that are
longer than ``fill_spacing`` get equally spaced intermediate samples, so that
a fresh merge is not split again at once at its own bridge; the evolving set
uses this with ``fill_spacing = split_delta / 2`` and flags it in the result.

Examples
--------
>>> import perimctl as pc
>>> a = pc.Perimeter(pc.circle(n=40, center=(-0.8, 0.0)), name="A", degree=3)
>>> b = pc.Perimeter(pc.circle(n=40, center=(0.8, 0.0)), name="B", degree=3)
>>> m = pc.merge_perimeters([a, b], merge_distance=0.2)
>>> m.name, m.polygon.is_valid, m.area > a.area
('A+B', True, True)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .._kernels.merge import _box_candidates
from ..errors import InputError
from .samples import signed_area
from .spline import Perimeter, PerimeterError

__all__ = [
    "MergeResult",
    "merge_groups",
    "merge_name",
    "merge_perimeters",
    "merge_samples",
    "near_pairs",
    "perimeter_distance",
]


def _check_distance(merge_distance: float) -> float:
    if not (np.isfinite(merge_distance) and merge_distance >= 0):
        raise InputError("merge_distance", f"must be a finite number >= 0, got {merge_distance!r}")
    return float(merge_distance)


def perimeter_distance(a: Perimeter, b: Perimeter) -> float:
    """Distance between two perimeter curves (0 when they intersect or one is inside).

    Measured on the calculated-sample polygons (the path the robots follow).

    Examples
    --------
    >>> import perimctl as pc
    >>> a = pc.Perimeter(pc.circle(n=60), degree=3)
    >>> b = pc.Perimeter(pc.circle(n=60, center=(3.0, 0.0)), degree=3)
    >>> round(pc.perimeter_distance(a, b), 4)
    1.0
    """
    return float(shapely.distance(a.polygon, b.polygon))


def near_pairs(
    geometries: Sequence[shapely.Geometry], *, merge_distance: float
) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs ``i < j`` of geometries that intersect or are within ``merge_distance``.

    The one merge predicate of the package (``distance <= merge_distance``,
    inclusive, GEOS ``dwithin`` through a shapely ``STRtree``): both the
    detection (:func:`merge_groups`) and the bridging of a group
    (:func:`merge_samples`) use it on the same geometries (the perimeters'
    calculated-sample polygons), so a group found by the detection is always
    connected when it is merged (erratum PER-MERGE-DIST).

    Examples
    --------
    >>> import shapely
    >>> import perimctl as pc
    >>> boxes = [shapely.box(0, 0, 1, 1), shapely.box(1.5, 0, 2, 1), shapely.box(5, 0, 6, 1)]
    >>> [a.tolist() for a in pc.near_pairs(boxes, merge_distance=0.5)]
    [[0], [1]]
    """
    d = _check_distance(merge_distance)
    geoms = np.asarray(geometries, dtype=object)
    if geoms.size < 2:
        empty = np.zeros(0, dtype=int)
        return empty, empty
    i, j = shapely.STRtree(geoms).query(geoms, predicate="dwithin", distance=d)
    keep = i < j
    order = np.lexsort((j[keep], i[keep]))
    return i[keep][order], j[keep][order]


def merge_groups(
    perimeters: Sequence[Perimeter], *, merge_distance: float
) -> tuple[tuple[int, ...], ...]:
    """Groups (index tuples, size >= 2) of perimeters that must merge.

    Connected components of the graph whose edges join perimeters whose curves
    intersect or are within ``merge_distance`` (STRtree ``dwithin`` query).

    Examples
    --------
    >>> import perimctl as pc
    >>> ps = [pc.Perimeter(pc.circle(n=30, center=(3.0 * k, 0.0)), degree=3) for k in range(3)]
    >>> pc.merge_groups(ps, merge_distance=1.5)
    ((0, 1, 2),)
    >>> pc.merge_groups(ps, merge_distance=0.5)
    ()
    """
    d = _check_distance(merge_distance)
    n = len(perimeters)
    if n < 2:
        return ()
    # only perimeters whose bounding boxes are within d of another's can be near: the
    # distance of two sets is at least the gap between their bounding boxes
    box = np.array([p._bounds for p in perimeters])
    sub = np.flatnonzero(_box_candidates(box, d))
    if sub.size < 2:
        return ()
    i, j = near_pairs([perimeters[k].polygon for k in sub.tolist()], merge_distance=d)
    i, j = sub[i], sub[j]
    if i.size == 0:
        return ()
    graph = coo_matrix((np.ones(i.size), (i, j)), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    groups = []
    for lab in np.unique(labels):
        members = tuple(int(k) for k in np.flatnonzero(labels == lab))
        if len(members) > 1:
            groups.append(members)
    return tuple(sorted(groups))


def merge_name(names: Sequence[str]) -> str:
    """Deterministic name of a merged perimeter: the input names joined by ``+``.

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.merge_name(["P1", "P2"])
    'P1+P2'
    """
    return "+".join(names)


@dataclass(frozen=True)
class MergeResult:
    """Samples of a merged perimeter.

    Attributes
    ----------
    samples : ndarray, shape (m, 2)
        Boundary samples, counter-clockwise. Original knot samples of the
        inputs, plus (only with ``fill_spacing``) intermediate samples on the
        new edges.
    source : ndarray of int, shape (m,)
        Index of the input each sample comes from; ``-1`` for filled samples.
    dropped : int
        Number of input samples discarded (inside the union or in the passage).
    bridged : bool
        Whether a near-but-disjoint pair needed a bridge.
    filled : int
        Number of intermediate samples added on new edges.
    rounds : int
        Rounds of notch filling (0 without crossings, 1 when the chords that
        replace the crossing points cut nothing, more for thin slivers).
    """

    samples: np.ndarray
    source: np.ndarray
    dropped: int
    bridged: bool
    filled: int
    rounds: int = 0

    def plot(self, ax=None, **kwargs):
        """Plot the merged ring, kept samples coloured by source; returns the Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        c = np.vstack((self.samples, self.samples[:1]))
        ax.plot(c[:, 0], c[:, 1], "-", color="0.5", **kwargs)
        ax.scatter(self.samples[:, 0], self.samples[:, 1], c=self.source, s=8, cmap="tab10")
        ax.set_aspect("equal")
        return ax


def _near_samples(p: np.ndarray, other: shapely.Polygon, d: float) -> np.ndarray:
    dist = shapely.distance(other, shapely.points(p))
    thr = max(d, np.partition(dist, 1)[1])
    idx = dist <= thr
    idx = idx | np.roll(idx, 1) | np.roll(idx, -1)
    return p[idx]


def _fill_edges(p: np.ndarray, new_edge: np.ndarray, spacing: float):
    out, src_mask = [], []
    for k in range(p.shape[0]):
        a, b = p[k], p[(k + 1) % p.shape[0]]
        out.append(a[None, :])
        src_mask.append(np.array([True]))
        if new_edge[k]:
            m = int(np.ceil(np.linalg.norm(b - a) / spacing))
            if m > 1:
                w = (np.arange(1, m) / m)[:, None]
                out.append(a + w * (b - a))
                src_mask.append(np.zeros(m - 1, dtype=bool))
    return np.vstack(out), np.concatenate(src_mask)


def _fill_notches(
    union: shapely.Polygon, tree: cKDTree, tol: float, max_iter: int
) -> tuple[np.ndarray, int]:
    """Exterior ring of ``union`` with only original vertices.

    Every run of non-original vertices (crossing points created by the union)
    between two original samples ``a`` and ``b`` is replaced by the chord
    ``a -> b`` by adding the convex hull of ``a, X..., b`` (a notch outside the
    union at a reflex crossing) to the region, and the exterior is walked
    again until all its vertices are original samples (chords that cut other
    edges create new crossings, filled in the next round). The region only
    grows, so it still contains every input.
    """
    geom = shapely.Polygon(union.exterior)
    rounds = 0
    for _ in range(max_iter):
        ext = shapely.get_coordinates(geom.exterior)[:-1]
        orig = tree.query(ext)[0] <= tol
        if orig.all() or not orig.any():
            break
        start = int(np.argmax(orig))
        ext, orig = np.roll(ext, -start, axis=0), np.roll(orig, -start)
        n = ext.shape[0]
        fills = []
        k = 0
        while k < n:
            if orig[k]:
                k += 1
                continue
            j = k
            while j < n and not orig[j]:
                j += 1
            run = ext[[*range(k - 1, j), j % n]]
            hull = shapely.MultiPoint(run).convex_hull
            if isinstance(hull, shapely.Polygon) and hull.area > 0:
                fills.append(hull)
            k = j
        if not fills:
            break
        merged = shapely.union_all([geom, *fills])
        if not isinstance(merged, shapely.Polygon):  # pragma: no cover - fills overlap geom
            break
        geom = shapely.Polygon(merged.exterior)
        rounds += 1
    ext = shapely.get_coordinates(geom.exterior)[:-1]
    return ext[tree.query(ext)[0] <= tol], rounds


def merge_samples(
    perimeters: Sequence[Perimeter | np.ndarray],
    *,
    merge_distance: float,
    fill_spacing: float | None = None,
    name: str | None = None,
    max_iter: int = 50,
) -> MergeResult:
    """Boundary samples of the merge of a group of perimeters (see module docstring).

    Parameters
    ----------
    perimeters : sequence of Perimeter or (n_i, 2) arrays
        The group (normally one component of :func:`merge_groups`).
    merge_distance : float
        Merge distance; pairs within it (:func:`near_pairs` on the curves'
        polygons for Perimeter inputs, on the sample polygons for arrays) are
        bridged by their knot samples within it of the other input.
    fill_spacing : float, optional
        If given, new edges longer than this get intermediate samples.
    name : str, optional
        Name used in error messages (default: the merge name).
    max_iter : int
        Maximum rounds of notch filling.

    Returns
    -------
    MergeResult

    Examples
    --------
    >>> import perimctl as pc
    >>> r = pc.merge_samples([pc.circle(n=20), pc.circle(n=20, center=(1.5, 0))],
    ...                      merge_distance=0.1)
    >>> r.dropped > 0, r.bridged, bool((r.source >= 0).all())
    (True, False, True)
    """
    d = _check_distance(merge_distance)
    if len(perimeters) < 2:
        raise InputError("perimeters", "a merge needs at least two perimeters")
    rings, names, curves = [], [], []
    for k, p in enumerate(perimeters):
        if isinstance(p, Perimeter):
            rings.append(np.asarray(p.samples))
            names.append(p.name)
            curves.append(p.polygon)
        else:
            rings.append(np.asarray(p, dtype=float))
            names.append(f"#{k}")
            curves.append(shapely.Polygon(rings[-1]))
    label = name or merge_name(names)
    polys = [shapely.Polygon(r) for r in rings]
    parts = list(polys)
    bridged = False
    # the same predicate and geometry as the detection (merge_groups): a pair near
    # there is bridged here, so the union is connected whenever the group is
    for a, b in zip(*near_pairs(curves, merge_distance=d), strict=True):
        if shapely.intersection(polys[a], polys[b]).area > 0:
            continue
        pts = np.vstack(
            (_near_samples(rings[a], polys[b], d), _near_samples(rings[b], polys[a], d))
        )
        parts.append(shapely.MultiPoint(pts).convex_hull)
        bridged = True
    union = shapely.union_all(parts)
    if not isinstance(union, shapely.Polygon):
        raise PerimeterError(label, "merge group is not connected within the merge distance")
    allp = np.vstack(rings)
    src = np.concatenate([np.full(len(r), k) for k, r in enumerate(rings)])
    size = float(np.ptp(allp, axis=0).max())
    tree = cKDTree(allp)
    ext, rounds = _fill_notches(union, tree, 1e-9 * size, max_iter)
    idx = tree.query(ext)[1]
    _, first = np.unique(idx, return_index=True)
    idx = idx[np.sort(first)]
    out = allp[idx]
    out_src = src[idx]
    # orient counter-clockwise
    if signed_area(out) < 0:
        out, out_src, idx = out[::-1], out_src[::-1], idx[::-1]
    filled = 0
    if fill_spacing is not None:
        if not fill_spacing > 0:
            raise InputError("fill_spacing", f"must be positive, got {fill_spacing!r}")
        # an edge is new unless it joins consecutive samples of the same input ring
        offs = np.concatenate(([0], np.cumsum([len(r) for r in rings])))
        loc = idx - offs[out_src]
        nxt_loc, nxt_src = np.roll(loc, -1), np.roll(out_src, -1)
        nring = np.array([len(rings[s]) for s in out_src])
        old = (nxt_src == out_src) & (nxt_loc == (loc + 1) % nring)
        out2, is_src = _fill_edges(out, ~old, float(fill_spacing))
        full_src = np.full(out2.shape[0], -1)
        full_src[is_src] = out_src
        filled = int((~is_src).sum())
        out, out_src = out2, full_src
    ring = shapely.LinearRing(out)
    result = shapely.Polygon(ring)
    if len(out) < 3 or not ring.is_simple or not result.is_valid:
        raise PerimeterError(label, "merge produced a self-intersecting sample ring")
    for k, p in enumerate(polys):
        if shapely.difference(p, result).area > 1e-9 * p.area:
            raise PerimeterError(label, f"merge result does not contain input {names[k]!r}")
    return MergeResult(
        samples=out,
        source=out_src,
        dropped=int(allp.shape[0] - idx.size),
        bridged=bridged,
        filled=filled,
        rounds=rounds,
    )


def merge_perimeters(
    perimeters: Sequence[Perimeter],
    *,
    merge_distance: float,
    name: str | None = None,
    fill_spacing: float | None = None,
) -> Perimeter:
    """Merge a group of perimeters into one :class:`Perimeter` (Sec. 3.1.3.3).

    The new perimeter has the degree and number of calculated samples of the
    first input and the name :func:`merge_name` of the inputs unless given.

    Examples
    --------
    >>> import perimctl as pc
    >>> a = pc.Perimeter(pc.circle(n=30), name="P1", degree=3)
    >>> b = pc.Perimeter(pc.circle(n=30, center=(2.1, 0)), name="P2", degree=3)
    >>> pc.merge_perimeters([a, b], merge_distance=0.2).name
    'P1+P2'
    """
    if not all(isinstance(p, Perimeter) for p in perimeters):
        raise InputError("perimeters", "must be Perimeter objects")
    label = name or merge_name([p.name for p in perimeters])
    res = merge_samples(perimeters, merge_distance=merge_distance, fill_spacing=fill_spacing)
    first = perimeters[0]
    return Perimeter(res.samples, name=label, degree=first.degree, n_calculated=first.n_calculated)
