"""Tests of the perimeter split (Sec. 3.1.3.4, Algorithms 2-3 corrected)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc


def arc(center, radius, a0, a1, n):
    th = np.radians(np.linspace(a0, a1, n))
    return np.asarray(center) + radius * np.c_[np.cos(th), np.sin(th)]


def lobes(centers, radius=1.0, opening=30.0, n=24):
    """Ring of lobes along the x axis joined by gaps at the top and bottom: the lobe
    arcs are contiguous, and neighbouring lobes are joined by two long edges."""
    parts = []
    # bottom run (left to right), each lobe's lower arc; then top run back
    k = len(centers)
    for i, c in enumerate(centers):
        lo = 180.0 + opening if i > 0 else 90.0 + opening
        hi = 360.0 - opening if i < k - 1 else 360.0
        parts.append(arc(c, radius, lo, hi, n // 2))
    for i, c in reversed(list(enumerate(centers))):
        lo = opening if i < k - 1 else 0.0
        hi = 180.0 - opening if i > 0 else 90.0 + opening - 1.0
        parts.append(
            arc(c, radius, lo, hi, n // 2)[1:] if i == k - 1 else arc(c, radius, lo, hi, n // 2)
        )
    p = np.vstack(parts)
    keep = np.r_[True, np.linalg.norm(np.diff(p, axis=0), axis=1) > 1e-9]
    return p[keep]


def contiguous(mask):
    """True when the True entries form one circular run."""
    return int(np.sum(mask != np.roll(mask, 1))) <= 2


def test_find_gaps_is_strictly_greater():
    p = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert pc.find_gaps(p, delta=1.0).tolist() == []
    assert pc.find_gaps(p, delta=0.999).tolist() == [0, 1, 2, 3]


def test_two_lobes_split_into_contiguous_valid_pieces():
    ring = lobes([(-1.6, 0.0), (1.6, 0.0)])
    assert shapely.LinearRing(ring).is_simple
    gaps = pc.find_gaps(ring, delta=0.8)
    assert len(gaps) == 2
    pieces = pc.split_samples(ring, delta=0.8, min_area=1.0, fill_spacing=0.2)
    assert len(pieces) == 2
    polys = [shapely.Polygon(q) for q in pieces]
    assert all(p.is_valid for p in polys)
    assert not polys[0].intersects(polys[1])
    assert all(p.area > 1.0 for p in polys)
    # original samples of each piece form one contiguous arc of the parent ring
    for q in pieces:
        member = (np.linalg.norm(ring[:, None] - q[None], axis=-1) == 0).any(axis=1)
        assert contiguous(member)
    # closing edges carry intermediate samples no farther apart than fill_spacing
    for q in pieces:
        seg = np.linalg.norm(np.roll(q, -1, axis=0) - q, axis=1)
        spacing = np.linalg.norm(ring[1] - ring[0])
        assert seg.max() <= max(0.2, spacing) + 1e-12
        assert len(pc.split_samples(q, delta=0.8, min_area=1.0)) == 1  # no split again
    # the pieces together keep every original sample
    assert sum(len(q) for q in pieces) >= len(ring)


def test_split_perimeter_names_and_degree():
    per = pc.Perimeter(lobes([(-1.6, 0.0), (1.6, 0.0)], n=40), name="P3", degree=3)
    out = pc.split_perimeter(per, delta=0.8, fov_area=1.0)
    assert [p.name for p in out] == ["P3.1", "P3.2"]
    assert all(p.degree == 3 and p.is_simple for p in out)
    # deterministic: same input, same pieces
    again = pc.split_perimeter(per, delta=0.8, fov_area=1.0)
    for a, b in zip(out, again, strict=True):
        assert_allclose(a.samples, b.samples, atol=0)


def test_single_gap_does_not_split():
    p = pc.circle(n=30)
    p = np.vstack((p[:20], p[20:] * 1.0))
    p = p[np.r_[0:12, 18:30]]  # one long edge 11 -> 12
    assert len(pc.find_gaps(p, delta=0.5)) == 1
    assert len(pc.split_samples(p, delta=0.5, min_area=0.01)) == 1


def test_too_small_pieces_do_not_split():
    ring = lobes([(-1.6, 0.0), (1.6, 0.0)])
    lobe_area = shapely.Polygon(pc.split_samples(ring, delta=0.8, min_area=0.0)[0]).area
    assert len(pc.split_samples(ring, delta=0.8, min_area=lobe_area * 1.01)) == 1
    assert len(pc.split_samples(ring, delta=0.8, min_area=lobe_area * 0.99)) == 2


def test_three_lobes_split_into_three():
    ring = lobes([(-3.2, 0.0), (0.0, 0.0), (3.2, 0.0)], n=30)
    assert len(pc.find_gaps(ring, delta=0.8)) == 4
    pieces = pc.split_samples(ring, delta=0.8, min_area=1.0)
    assert len(pieces) == 3
    polys = [shapely.Polygon(q) for q in pieces]
    assert all(p.is_valid and p.area > 1.0 for p in polys)
    for a, b in [(0, 1), (0, 2), (1, 2)]:
        assert not polys[a].intersects(polys[b])
    xs = sorted(float(p.centroid.x) for p in polys)
    assert_allclose(xs, [-3.2, 0.0, 3.2], atol=0.3)


def test_thesis_assignment_is_not_contiguous_on_a_curled_arc():
    """Erratum PER-SPLIT-ARCS: Algorithm 3 assigns by distance to fS and sS; a piece
    whose arc curls back near the other gap end gets samples of the wrong piece."""
    # a hook: the right lobe's arc curls around, ending near the left lobe's gap end
    left = arc((-1.5, 0.0), 1.0, 60, 300, 16)
    right = arc((1.5, 0.0), 1.4, 240, 480 + 60, 30)  # curls past the top toward the left
    ring = np.vstack((left, right))
    assert shapely.LinearRing(ring).is_simple
    gaps = pc.find_gaps(ring, delta=0.9)
    i = int(gaps[0])
    mask = pc.assign_samples_thesis(ring, i, (i + 1) % len(ring))
    assert not contiguous(mask)
    pieces = pc.split_samples(ring, delta=0.9, min_area=0.5)
    for q in pieces:
        member = (np.linalg.norm(ring[:, None] - q[None], axis=-1) == 0).any(axis=1)
        assert contiguous(member)


@settings(max_examples=30, deadline=None)
@given(
    sep=st.floats(1.45, 3.0),
    r2=st.floats(0.6, 1.4),
    n=st.integers(16, 40),
    opening=st.floats(20.0, 50.0),
)
def test_random_lobes_split_valid_disjoint_and_large(sep, r2, n, opening):
    ring = lobes([(-sep, 0.0), (sep, 0.0)], opening=opening, n=n)
    if not shapely.LinearRing(ring).is_simple:
        return
    lam = 0.5
    pieces = pc.split_samples(ring, delta=0.5, min_area=lam)
    polys = [shapely.Polygon(q) for q in pieces]
    assert all(p.is_valid for p in polys)
    if len(pieces) > 1:
        assert all(p.area > lam for p in polys)
        for a in range(len(polys)):
            for b in range(a + 1, len(polys)):
                assert not polys[a].intersects(polys[b])


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"delta": 0.0, "min_area": 1.0}, "split_delta"),
        ({"delta": 1.0, "min_area": -1.0}, "fov_area"),
        ({"delta": 1.0, "min_area": 1.0, "fill_spacing": 2.0}, "fill_spacing"),
    ],
)
def test_bad_split_parameters(kw, match):
    with pytest.raises(pc.InputError, match=match):
        pc.split_samples(pc.circle(n=10), **kw)


def test_min_separation_is_the_complement_of_the_merge_predicate():
    ring = lobes([(-1.6, 0.0), (1.6, 0.0)])
    pieces = pc.split_samples(ring, delta=0.8, min_area=1.0)
    sep = shapely.distance(shapely.Polygon(pieces[0]), shapely.Polygon(pieces[1]))
    assert sep > 0.5
    below, above = sep * (1 - 1e-9), sep * (1 + 1e-9)
    assert len(pc.split_samples(ring, delta=0.8, min_area=1.0, min_separation=below)) == 2
    # pieces within min_separation would be merged back: no split
    assert len(pc.split_samples(ring, delta=0.8, min_area=1.0, min_separation=above)) == 1
    with pytest.raises(pc.InputError, match="min_separation"):
        pc.split_samples(ring, delta=0.8, min_area=1.0, min_separation=-1.0)


def test_split_perimeter_vetoes_pieces_whose_curves_would_merge():
    per = pc.Perimeter(lobes([(-1.6, 0.0), (1.6, 0.0)], n=40), name="P", degree=3)
    out = pc.split_perimeter(per, delta=0.8, fov_area=1.0)
    curve_gap = pc.perimeter_distance(*out)
    knot_gap = shapely.distance(shapely.Polygon(out[0].samples), shapely.Polygon(out[1].samples))
    assert curve_gap < knot_gap  # the fitted pieces bulge towards each other
    d = 0.5 * (curve_gap + knot_gap)
    assert pc.split_perimeter(per, delta=0.8, fov_area=1.0, merge_distance=d) == (per,)
    near = 0.9 * curve_gap
    assert len(pc.split_perimeter(per, delta=0.8, fov_area=1.0, merge_distance=near)) == 2


@pytest.mark.parametrize("delta", [0.05, 0.3, 1.0, 2.9])
def test_rings_with_gaps_kernel_agrees_with_find_gaps(delta):
    from perimctl._kernels.merge import _rings_with_gaps

    rng = np.random.default_rng(3)
    rings = [rng.uniform(0, 3, (k, 2)) for k in (3, 5, 17, 40)]
    rings.append(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]))  # closing edge sqrt 2
    offsets = np.concatenate(([0], np.cumsum([len(r) for r in rings]))).astype(np.int64)
    got = _rings_with_gaps(np.concatenate(rings), offsets, delta)
    assert got.tolist() == [pc.find_gaps(r, delta=delta).size > 0 for r in rings]


def _best_cut_reference(p, *, delta, min_area, spacing, min_samples, min_separation):
    """The exhaustive search over all gap pairs (the definition the fast search must meet)."""
    from itertools import combinations

    import shapely

    from perimctl.perimeter.merge import near_pairs
    from perimctl.perimeter.samples import signed_area
    from perimctl.perimeter.split import _close

    n = p.shape[0]
    best = None
    for i, j in combinations(pc.find_gaps(p, delta=delta).tolist(), 2):
        a_idx, b_idx = np.arange(i + 1, j + 1), np.arange(j + 1, i + 1 + n) % n
        if a_idx.size < 2 or b_idx.size < 2:
            continue
        pa, pb = _close(p[a_idx], spacing), _close(p[b_idx], spacing)
        if min(len(pa), len(pb)) < min_samples:
            continue
        if not (signed_area(pa) > min_area and signed_area(pb) > min_area):
            continue
        ra, rb = shapely.LinearRing(pa), shapely.LinearRing(pb)
        if not (ra.is_simple and rb.is_simple):
            continue
        polys = [shapely.Polygon(ra), shapely.Polygon(rb)]
        if near_pairs(polys, merge_distance=min_separation)[0].size:
            continue
        cut = float(np.linalg.norm(p[j] - p[(i + 1) % n]) + np.linalg.norm(p[i] - p[(j + 1) % n]))
        if best is None or cut < best[1]:
            best = ((i, j), cut)
    return best


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(12, 60),
    seed=st.integers(0, 2**16),
    keep=st.floats(0.3, 1.0),
    delta=st.floats(0.2, 1.5),
    min_area=st.floats(0.0, 3.0),
    min_separation=st.floats(0.0, 0.5),
    min_samples=st.integers(3, 8),
)
def test_fast_split_search_picks_the_cut_of_the_exhaustive_search(
    n, seed, keep, delta, min_area, min_separation, min_samples
):
    """The sorted, early-exit search returns the pair the exhaustive search returns."""
    from perimctl.perimeter.split import _best_cut

    rng = np.random.default_rng(seed)
    ring = pc.rough_circle(n=n, radius=3.0, roughness=0.3, seed=seed)
    mask = rng.random(n) < keep
    mask[:3] = True
    p = ring[mask]
    kw = dict(
        delta=delta,
        min_area=min_area,
        spacing=delta / 2,
        min_samples=min_samples,
        min_separation=min_separation,
    )
    want = _best_cut_reference(p, **kw)
    got = _best_cut(p, **kw)
    if want is None:
        assert got is None
    else:
        assert got is not None and got.gaps == want[0] and got.cut_length == want[1]
