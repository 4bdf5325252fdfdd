"""Perimeter split (thesis Sec. 3.1.3.4, Algorithms 2-3).

A perimeter splits when neighbouring knot samples are **farther** apart than
``delta`` (the text's ``|s_k - s_{k+1}| > delta``; Algorithm 2 line 8 prints
``<``, erratum PER-SPLIT-CMP) **and** both resulting pieces enclose an area
larger than the robot's field of view ``lambda`` (``min_area``).

Pieces (erratum PER-SPLIT-ARCS): a closed ring of samples is cut into two
closed pieces by **two** gaps. A gap pair ``(i, i+1)``, ``(j, j+1)`` splits
the ring into the contiguous arcs ``i+1 .. j`` and ``j+1 .. i``; each arc is
closed by a new edge (``j -> i+1`` and ``i -> j+1``). Algorithm 3's rule
"assign every sample to the nearer of fS, sS" is not used because on wiggly
shapes it yields non-contiguous sets (see :func:`assign_samples_thesis`,
kept for comparison, and the test that demonstrates it). A single gap does
not split (it leaves one open chain, which is still one closed perimeter).

Among all admissible gap pairs (both pieces simple, farther apart than
``min_separation`` (erratum PER-SPLIT-SEP), with at least
``min_samples`` samples and area > ``min_area``) the one with the shortest
total length of the two closing edges is taken (the cut across the
narrowest waist; pairing gaps that do not face each other gives long
diagonal cuts); then each piece is split again recursively (more than two
gaps). Pieces' closing edges get **deterministic** intermediate samples
every ``fill_spacing`` (default ``delta / 2``) so that a fresh piece does not
split again at once (the thesis adds random calculated samples, Algorithm 2
lines 28-37). Areas are those of the pieces' sample polygons.

Examples
--------
>>> import numpy as np
>>> import perimctl as pc
>>> left = pc.circle(n=20, center=(-2.0, 0.0))[[*range(16, 20), *range(0, 5)]]
>>> ring = np.vstack((pc.circle(n=20, center=(2.0, 0.0))[6:15], left))
>>> [len(p) for p in pc.split_samples(ring, delta=1.5, min_area=0.5)]
[11, 11]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import ArrayLike

from .._kernels.merge import _rings_with_gaps  # noqa: F401  (old import path)
from ..errors import InputError
from .merge import near_pairs
from .samples import signed_area
from .spline import Perimeter

__all__ = [
    "SplitPlan",
    "assign_samples_thesis",
    "find_gaps",
    "split_name",
    "split_perimeter",
    "split_samples",
]


def find_gaps(samples: ArrayLike, *, delta: float) -> np.ndarray:
    """Indices ``i`` with ``|s_i - s_{i+1}| > delta`` (ring order, closing edge included).

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.find_gaps([[0, 0], [1, 0], [1, 3], [0, 1]], delta=1.5).tolist()
    [1, 2]
    """
    p = np.asarray(samples, dtype=float)
    d = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)
    return np.flatnonzero(d > delta)


def _close(arc: np.ndarray, spacing: float) -> np.ndarray:
    """Arc plus equally spaced points on its closing edge (last -> first)."""
    a, b = arc[-1], arc[0]
    m = int(np.ceil(np.linalg.norm(b - a) / spacing))
    if m <= 1:
        return arc
    w = (np.arange(1, m) / m)[:, None]
    return np.vstack((arc, a + w * (b - a)))


@dataclass(frozen=True)
class SplitPlan:
    """A chosen cut of one ring: the gap pair and the two closed pieces."""

    gaps: tuple[int, int]
    pieces: tuple[np.ndarray, np.ndarray]
    areas: tuple[float, float]
    cut_length: float


def _candidates(
    p: np.ndarray, gaps: np.ndarray, *, min_area: float, spacing: float, min_samples: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Gap pairs that may be admissible, cheapest cut first: ``(i, j, cut, rank)`` arrays.

    ``rank`` is the position of the pair in :func:`itertools.combinations` of the gaps.

    All pairs at once (vectorised): the sizes of the two arcs (exact), their sample
    counts with the closing-edge fill and their areas (shoelace prefix sums; closing
    fill points are collinear, so they add no area) as *lenient* bounds -- the exact
    checks of :func:`_best_cut` decide -- and the cut length. Sorted stably by cut, so
    pairs of equal cut keep the order of :func:`itertools.combinations`.
    """
    n = p.shape[0]
    a, b = np.triu_indices(gaps.size, 1)
    i, j = gaps[a], gaps[b]
    size_a = j - i
    size_b = n - size_a
    q = p - p.mean(axis=0)  # centred: smaller rounding in the cross products
    nxt = np.roll(q, -1, axis=0)
    cross = q[:, 0] * nxt[:, 1] - q[:, 1] * nxt[:, 0]
    pref = np.concatenate(([0.0], np.cumsum(cross)))
    i1, j1 = (i + 1) % n, (j + 1) % n

    def cr(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return q[u, 0] * q[v, 1] - q[u, 1] * q[v, 0]

    area_a = 0.5 * (pref[j] - pref[i + 1] + cr(j, i1))
    area_b = 0.5 * (pref[n] - (pref[j + 1] - pref[i]) + cr(i, j1))
    edge_a = np.hypot(*(p[i1] - p[j]).T)  # closing edge of arc a: j -> i + 1
    edge_b = np.hypot(*(p[j1] - p[i]).T)  # closing edge of arc b: i -> j + 1
    fill_a = np.maximum(np.ceil(edge_a / spacing) - 1.0, 0.0)
    fill_b = np.maximum(np.ceil(edge_b / spacing) - 1.0, 0.0)
    tol = 1e-6 * (abs(0.5 * pref[n]) + min_area) + 1e-12
    keep = (size_a >= 2) & (size_b >= 2)
    keep &= (size_a + fill_a + 1 >= min_samples) & (size_b + fill_b + 1 >= min_samples)
    keep &= (area_a > min_area - tol) & (area_b > min_area - tol)
    cut = edge_a + edge_b
    order = np.flatnonzero(keep)
    order = order[np.argsort(cut[order], kind="stable")]
    return i[order], j[order], cut[order], order


def _best_cut(
    p: np.ndarray,
    *,
    delta: float,
    min_area: float,
    spacing: float,
    min_samples: int,
    min_separation: float,
) -> SplitPlan | None:
    """The admissible gap pair with the shortest cut (the first of equal cuts), or None.

    The candidates come cheapest cut first (:func:`_candidates`), so the search stops
    at the first admissible pair (and the few whose cut ties with it) instead of
    testing the geometry of every pair of gaps: when nothing can split, the pairs the
    vectorised bounds leave are tested once each.
    """
    n = p.shape[0]
    gaps = find_gaps(p, delta=delta)
    if gaps.size < 2:
        return None
    cand = _candidates(p, gaps, min_area=min_area, spacing=spacing, min_samples=min_samples)
    best: SplitPlan | None = None
    best_rank = -1
    for i, j, est, r in zip(*(c.tolist() for c in cand), strict=True):
        if best is not None and est > best.cut_length * (1.0 + 1e-9) + 1e-12:
            break  # sorted by cut: nothing later can be shorter (or tie)
        a_idx = np.arange(i + 1, j + 1)
        b_idx = np.arange(j + 1, i + 1 + n) % n
        pa, pb = _close(p[a_idx], spacing), _close(p[b_idx], spacing)
        if min(len(pa), len(pb)) < min_samples:
            continue
        aa, ab = signed_area(pa), signed_area(pb)
        if not (aa > min_area and ab > min_area):
            continue
        ra, rb = shapely.LinearRing(pa), shapely.LinearRing(pb)
        if not (ra.is_simple and rb.is_simple):
            continue
        # disjoint and farther apart than min_separation (the complement of the
        # inclusive merge predicate, so the pieces are not merged back at once)
        if near_pairs([shapely.Polygon(ra), shapely.Polygon(rb)], merge_distance=min_separation)[
            0
        ].size:
            continue
        cut = float(np.linalg.norm(p[j] - p[(i + 1) % n]) + np.linalg.norm(p[i] - p[(j + 1) % n]))
        if best is None or cut < best.cut_length or (cut == best.cut_length and r < best_rank):
            best = SplitPlan(gaps=(i, j), pieces=(pa, pb), areas=(aa, ab), cut_length=cut)
            best_rank = r
    return best


def split_samples(
    samples: ArrayLike,
    *,
    delta: float,
    min_area: float,
    fill_spacing: float | None = None,
    min_samples: int = 3,
    min_separation: float = 0.0,
) -> tuple[np.ndarray, ...]:
    """Split a counter-clockwise sample ring at its gaps (see module docstring).

    Parameters
    ----------
    samples : array_like, shape (n, 2)
        Counter-clockwise ring (e.g. :attr:`Perimeter.samples`).
    delta : float
        Gap threshold: neighbours farther apart than ``delta`` form a gap.
    min_area : float
        The field-of-view area lambda: both pieces must enclose more.
    fill_spacing : float, optional
        Spacing of intermediate samples on the closing edges, ``<= delta``
        (default ``delta / 2``).
    min_samples : int
        Minimum samples per piece (``degree + 1`` for fitting).
    min_separation : float
        The pieces' sample polygons must be farther apart than this (strictly);
        the evolving set passes its merge distance (erratum PER-SPLIT-SEP).
        ``0`` only requires disjoint pieces.

    Returns
    -------
    tuple of ndarray
        The pieces (CCW), ordered by the ring index of their first sample; a
        single element (the input) if there is no valid split.

    Examples
    --------
    >>> import perimctl as pc
    >>> len(pc.split_samples(pc.circle(n=30), delta=0.5, min_area=0.1))
    1
    """
    p = np.asarray(samples, dtype=float)
    if not (np.isfinite(delta) and delta > 0):
        raise InputError("split_delta", f"must be positive, got {delta!r}")
    if not (np.isfinite(min_area) and min_area >= 0):
        raise InputError("fov_area", f"must be >= 0, got {min_area!r}")
    spacing = 0.5 * delta if fill_spacing is None else float(fill_spacing)
    if not 0 < spacing <= delta:
        raise InputError("fill_spacing", f"must be in (0, delta], got {fill_spacing!r}")
    if not (np.isfinite(min_separation) and min_separation >= 0):
        raise InputError("min_separation", f"must be a finite number >= 0, got {min_separation!r}")
    plan = _best_cut(
        p,
        delta=delta,
        min_area=min_area,
        spacing=spacing,
        min_samples=min_samples,
        min_separation=float(min_separation),
    )
    if plan is None:
        return (p,)
    out: list[np.ndarray] = []
    for piece in plan.pieces:
        out.extend(
            split_samples(
                piece,
                delta=delta,
                min_area=min_area,
                fill_spacing=spacing,
                min_samples=min_samples,
                min_separation=min_separation,
            )
        )
    # deterministic order: by index in the parent ring of each piece's first sample
    first = [int(np.argmin(np.linalg.norm(p - q[0], axis=1))) for q in out]
    return tuple(out[k] for k in np.argsort(first, kind="stable"))


def split_name(parent: str, k: int) -> str:
    """Name of the ``k``-th (0-based) piece of a split of ``parent``: ``parent.1``, ...

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.split_name("P3", 0), pc.split_name("P3", 1)
    ('P3.1', 'P3.2')
    """
    return f"{parent}.{k + 1}"


def split_perimeter(
    perimeter: Perimeter,
    *,
    delta: float,
    fov_area: float,
    fill_spacing: float | None = None,
    merge_distance: float = 0.0,
) -> tuple[Perimeter, ...]:
    """Split a perimeter (Algorithm 2, corrected); ``(perimeter,)`` if it does not split.

    The pieces are named with :func:`split_name` and keep the parent's degree
    and number of calculated samples. With ``merge_distance`` the split only
    happens if no two pieces would merge again: their sample polygons are
    farther apart than ``merge_distance`` (choice of the cut) and so are their
    fitted curves (:func:`~perimctl.near_pairs`, the merge predicate itself);
    erratum PER-SPLIT-SEP.

    Examples
    --------
    >>> import perimctl as pc
    >>> per = pc.Perimeter(pc.circle(n=30), name="P3", degree=3)
    >>> pc.split_perimeter(per, delta=0.5, fov_area=0.1)[0] is per
    True
    """
    pieces = split_samples(
        perimeter.samples,
        delta=delta,
        min_area=fov_area,
        fill_spacing=fill_spacing,
        min_samples=max(perimeter.degree + 1, 3),
        min_separation=merge_distance,
    )
    if len(pieces) == 1:
        return (perimeter,)
    out = tuple(
        Perimeter(
            q,
            name=split_name(perimeter.name, k),
            degree=perimeter.degree,
            n_calculated=perimeter.n_calculated,
        )
        for k, q in enumerate(pieces)
    )
    # the curves bulge past the sample polygons: the merge predicate decides
    near, _ = near_pairs([q.polygon for q in out], merge_distance=merge_distance)
    if near.size:
        return (perimeter,)
    return out


def assign_samples_thesis(
    samples: ArrayLike, first: int, second: int, *, seed: int = 0
) -> np.ndarray:
    """Algorithm 3 as printed: assign each sample to the nearer of ``fS``/``sS``.

    Returns a boolean mask, True for the set of ``fS`` (``samples[first]``).
    Ties go to the smaller set so far, then to a seeded coin. Kept to
    document erratum PER-SPLIT-ARCS: the sets need not be contiguous arcs.

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.assign_samples_thesis([[0, 0], [1, 0], [3, 0], [4, 0]], 1, 2).tolist()
    [True, True, False, False]
    """
    p = np.asarray(samples, dtype=float)
    rng = np.random.default_rng(seed)
    df = np.linalg.norm(p - p[first], axis=1)
    ds = np.linalg.norm(p - p[second], axis=1)
    mask = np.zeros(p.shape[0], dtype=bool)
    nf = ns = 0
    for k in range(p.shape[0]):  # sequential: ties depend on the counts so far
        if df[k] < ds[k] or (df[k] == ds[k] and (nf < ns or (nf == ns and rng.random() < 0.5))):
            mask[k] = True
            nf += 1
        else:
            ns += 1
    return mask
