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
from itertools import combinations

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


def _best_cut(
    p: np.ndarray,
    *,
    delta: float,
    min_area: float,
    spacing: float,
    min_samples: int,
    min_separation: float,
) -> SplitPlan | None:
    n = p.shape[0]
    gaps = find_gaps(p, delta=delta)
    best: SplitPlan | None = None
    for i, j in combinations(gaps.tolist(), 2):
        a_idx = np.arange(i + 1, j + 1)
        b_idx = np.arange(j + 1, i + 1 + n) % n
        if a_idx.size < 2 or b_idx.size < 2:
            continue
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
        if best is None or cut < best.cut_length:
            best = SplitPlan(gaps=(i, j), pieces=(pa, pb), areas=(aa, ab), cut_length=cut)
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
