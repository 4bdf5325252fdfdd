"""Tests of the perimeter merge (Sec. 3.1.3.3, Algorithm 1 corrected)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc


def star_ring(radii, center):
    n = len(radii)
    th = 2 * np.pi * np.arange(n) / n
    r = np.asarray(radii)
    return np.asarray(center) + np.c_[r * np.cos(th), r * np.sin(th)]


def check_merge(rings, res):
    out = res.samples
    ring = shapely.LinearRing(out)
    poly = shapely.Polygon(ring)
    assert ring.is_simple and poly.is_valid
    x, y = out[:, 0], out[:, 1]
    assert np.sum(x * np.roll(y, -1) - y * np.roll(x, -1)) > 0  # CCW
    allp = np.vstack(rings)
    orig = res.source >= 0
    # kept samples are original samples of the inputs
    d = np.min(np.linalg.norm(out[orig][:, None] - allp[None], axis=-1), axis=1)
    assert d.max() == 0.0
    for r in rings:
        p = shapely.Polygon(r)
        assert shapely.difference(p, poly).area <= 1e-9 * p.area
    # no kept sample lies strictly inside another input
    for k in range(len(rings)):
        for j, other in enumerate(rings):
            if j != k:
                mine = out[res.source == k]
                inside = shapely.contains_xy(shapely.Polygon(other).buffer(-1e-9), *mine.T)
                assert not inside.any()
    return poly


radii = st.lists(st.floats(0.7, 1.3), min_size=16, max_size=40)


@settings(max_examples=40, deadline=None)
@given(ra=radii, rb=radii, sep=st.floats(1.2, 2.9), ang=st.floats(0, 2 * np.pi))
def test_merge_of_random_star_pairs_is_valid_and_contains_inputs(ra, rb, sep, ang):
    a = star_ring(ra, (0.0, 0.0))
    b = star_ring(rb, (sep * np.cos(ang), sep * np.sin(ang)))
    gap = shapely.distance(shapely.Polygon(a), shapely.Polygon(b))
    d = max(0.3, 1.01 * gap)
    res = pc.merge_samples([a, b], merge_distance=d)
    poly = check_merge([a, b], res)
    assert poly.area >= shapely.union_all([shapely.Polygon(a), shapely.Polygon(b)]).area - 1e-9


def test_two_overlapping_circles_union_is_not_convex():
    a = pc.Perimeter(pc.circle(n=50, center=(-0.7, 0.0)), name="A", degree=3)
    b = pc.Perimeter(pc.circle(n=50, center=(0.7, 0.0)), name="B", degree=3)
    res = pc.merge_samples([a, b], merge_distance=0.1)
    poly = check_merge([a.samples, b.samples], res)
    assert res.dropped > 0 and not res.bridged
    disc = [shapely.Point(x, 0).buffer(1, quad_segs=64) for x in (-0.7, 0.7)]
    exact = shapely.union_all(disc)
    assert_allclose(poly.area, exact.area, rtol=5e-3)
    assert poly.convex_hull.area > poly.area * 1.03
    # the waist stays: at x = 0 the union is 2 sqrt(1 - 0.49) tall; the merged ring
    # shortcuts each crossing by a chord between neighbouring samples (spacing h)
    cut = poly.intersection(shapely.LineString([(0, -2), (0, 2)])).length
    h = np.linalg.norm(a.samples[1] - a.samples[0])
    assert 2 * np.sqrt(1 - 0.49) <= cut <= 2 * np.sqrt(1 - 0.49) + 2 * h
    m = pc.merge_perimeters([a, b], merge_distance=0.1)
    assert m.name == "A+B" and m.degree == 3 and m.is_simple


def test_concavity_of_an_input_is_kept():
    star = pc.star(n=80, points=5, inner=0.5, outer=1.0)
    circ = pc.circle(n=40, radius=0.5, center=(1.3, 0.0))
    res = pc.merge_samples([star, circ], merge_distance=0.1)
    poly = check_merge([star, circ], res)
    # the star's notches on the far side are untouched
    far = star[star[:, 0] < -0.2]
    assert np.isin(far.round(12), res.samples.round(12)).all()
    assert poly.convex_hull.area > 1.3 * poly.area


def test_touching_at_a_point():
    a = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    b = a + np.array([1.0, 1.0])  # shares the corner (1, 1)
    res = pc.merge_samples([a, b], merge_distance=0.05)
    poly = check_merge([a, b], res)
    assert poly.area >= 2.0 - 1e-12


@pytest.mark.parametrize("gap", [0.05, 0.15, 0.29])
def test_near_but_disjoint_pair_is_bridged(gap):
    a = pc.circle(n=40, center=(-1.0 - gap / 2, 0.0))
    b = pc.circle(n=40, center=(1.0 + gap / 2, 0.0))
    res = pc.merge_samples([a, b], merge_distance=0.3)
    poly = check_merge([a, b], res)
    assert res.bridged
    # the passage is closed: the origin (between the circles) is inside
    assert poly.contains(shapely.Point(0.0, 0.0))
    assert poly.convex_hull.area > 1.05 * poly.area  # not the hull


def test_three_at_once_and_groups():
    rings = [pc.circle(n=30, center=(2.05 * k, 0.0)) for k in range(3)]
    pers = [pc.Perimeter(r, name=f"P{k}", degree=3) for k, r in enumerate(rings)]
    far = pc.Perimeter(pc.circle(n=30, center=(0.0, 5.0)), name="F", degree=3)
    groups = pc.merge_groups([*pers, far], merge_distance=0.2)
    assert groups == ((0, 1, 2),)
    m = pc.merge_perimeters(pers, merge_distance=0.2)
    assert m.name == "P0+P1+P2"
    check_merge(rings, pc.merge_samples(pers, merge_distance=0.2))


def test_merge_groups_threshold():
    a = pc.Perimeter(pc.circle(n=200), degree=3)
    b = pc.Perimeter(pc.circle(n=200, center=(2.5, 0.0)), degree=3)
    d = pc.perimeter_distance(a, b)
    assert_allclose(d, 0.5, atol=1e-3)
    assert pc.merge_groups([a, b], merge_distance=d * 1.001) == ((0, 1),)
    assert pc.merge_groups([a, b], merge_distance=d * 0.999) == ()


def test_fill_spacing_bounds_new_edges():
    a = pc.circle(n=30, center=(-1.1, 0.0))
    b = pc.circle(n=30, center=(1.1, 0.0))
    res = pc.merge_samples([a, b], merge_distance=0.3, fill_spacing=0.05)
    assert res.filled > 0
    out = res.samples
    seg = np.linalg.norm(np.roll(out, -1, axis=0) - out, axis=1)
    spacing = np.linalg.norm(a[1] - a[0])
    assert seg.max() <= max(0.05, spacing) + 1e-12
    check_merge([a, b], res)


def test_merge_errors():
    a = pc.circle(n=20)
    b = pc.circle(n=20, center=(5.0, 0.0))
    with pytest.raises(pc.PerimeterError, match="not connected"):
        pc.merge_samples([a, b], merge_distance=0.1)
    with pytest.raises(pc.InputError, match="merge_distance"):
        pc.merge_samples([a, b], merge_distance=-1.0)
    with pytest.raises(pc.InputError, match="at least two"):
        pc.merge_samples([a], merge_distance=0.1)


def test_sliver_of_nearly_collinear_edges_is_filled():
    """Regression (found by hypothesis): dropping a crossing point between two nearly
    collinear edges folds the ring; the notch filling must still give a simple ring."""
    a = star_ring([1.0] * 13 + [0.75, 1.1796875] + [1.0] * 24, (0.0, 0.0))
    sep, ang = 1.201171875, 1.49609375
    b = star_ring(
        [1.0] * 16 + [0.75, 0.830078125, 0.75] + [1.0] * 11, (sep * np.cos(ang), sep * np.sin(ang))
    )
    res = pc.merge_samples([a, b], merge_distance=0.3)
    assert res.rounds >= 2
    check_merge([a, b], res)


@settings(max_examples=40, deadline=None)
@given(
    ra=st.lists(st.floats(0.5, 1.5), min_size=8, max_size=50),
    rb=st.lists(st.floats(0.5, 1.5), min_size=8, max_size=50),
    sep=st.floats(0.8, 3.2),
    ang=st.floats(0, 2 * np.pi),
)
def test_merge_of_spiky_stars(ra, rb, sep, ang):
    a = star_ring(ra, (0.0, 0.0))
    b = star_ring(rb, (sep * np.cos(ang), sep * np.sin(ang)))
    pa, pb = shapely.Polygon(a), shapely.Polygon(b)
    if pa.within(pb) or pb.within(pa) or pa.distance(pb) > 0.4:
        return
    check_merge([a, b], pc.merge_samples([a, b], merge_distance=0.4))


def rotated_octagon(center, radius=1.0):
    th = 2 * np.pi * (np.arange(8) + 0.5) / 8  # edges (not vertices) face the x axis
    return np.asarray(center) + radius * np.c_[np.cos(th), np.sin(th)]


def test_group_near_only_by_the_curves_is_bridged():
    # the cubic curves bulge past the knot octagons: curve gap < d < knot gap. The
    # detection and the bridging must use the same predicate on the same geometry.
    a = pc.Perimeter(rotated_octagon((0.0, 0.0)), name="A", degree=3)
    b = pc.Perimeter(rotated_octagon((2.3, 0.0)), name="B", degree=3)
    curve_gap = pc.perimeter_distance(a, b)
    knot_gap = shapely.distance(shapely.Polygon(a.samples), shapely.Polygon(b.samples))
    d = 0.5 * (curve_gap + knot_gap)
    assert curve_gap < d < knot_gap
    assert pc.merge_groups([a, b], merge_distance=d) == ((0, 1),)
    res = pc.merge_samples([a, b], merge_distance=d)
    assert res.bridged
    assert shapely.Polygon(res.samples).is_valid
    assert shapely.Polygon(res.samples).contains(shapely.Polygon(a.samples).buffer(-1e-9))


def test_near_pairs_is_inclusive():
    boxes = [shapely.box(0, 0, 1, 1), shapely.box(1.5, 0, 2, 1), shapely.box(2.5, 0, 3, 1)]
    i, j = pc.near_pairs(boxes, merge_distance=0.5)
    assert list(zip(i.tolist(), j.tolist(), strict=True)) == [(0, 1), (1, 2)]
    i, _ = pc.near_pairs(boxes, merge_distance=np.nextafter(0.5, 0.0))
    assert i.size == 0


@settings(max_examples=30, deadline=None)
@given(
    st.integers(12, 40),
    st.floats(0.5, 2.0),
    st.floats(0.05, 0.8),
    st.floats(-1e-9, 1e-9),
    st.floats(0.0, 2 * np.pi),
)
def test_every_detected_group_can_be_merged(n, radius, d, eps, phase):
    # gap within rounding of the threshold, in any direction: whatever the detection
    # finds, the merge bridges (one predicate); before, such groups could raise
    a = pc.Perimeter(pc.circle(n=n, radius=radius), name="A", degree=3)
    centre = (2 * radius + d * (1 + eps)) * np.array([np.cos(phase), np.sin(phase)])
    b = pc.Perimeter(pc.circle(n=n, radius=radius, center=centre), name="B", degree=3)
    for md in (pc.perimeter_distance(a, b), d):
        if pc.merge_groups([a, b], merge_distance=md):
            res = pc.merge_samples([a, b], merge_distance=md)
            assert shapely.Polygon(res.samples).is_valid
            assert res.bridged


def _groups_brute(pers, d):
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    i, j = pc.near_pairs([p.polygon for p in pers], merge_distance=d)
    if i.size == 0:
        return ()
    _, lab = connected_components(coo_matrix((np.ones(i.size), (i, j)), shape=(len(pers),) * 2))
    groups = [tuple(np.flatnonzero(lab == v).tolist()) for v in np.unique(lab)]
    return tuple(sorted(g for g in groups if len(g) > 1))


@pytest.mark.parametrize("seed", range(6))
def test_bounding_box_prefilter_keeps_the_groups_of_the_exact_predicate(seed):
    rng = np.random.default_rng(seed)
    pers = [
        pc.Perimeter(pc.circle(n=24, radius=r, center=c), degree=3, n_calculated=200)
        for c, r in zip(rng.uniform(0, 12, (14, 2)), rng.uniform(0.3, 1.2, 14), strict=True)
    ]
    for d in (0.0, 0.3, 1.0):
        assert pc.merge_groups(pers, merge_distance=d) == _groups_brute(pers, d)


def test_bounding_box_prefilter_at_the_exact_threshold():
    # two squares 0.5 apart: gap of the boxes == distance == merge distance
    a = pc.Perimeter([[0, 0], [1, 0], [1, 1], [0, 1]], degree=1, n_calculated=8)
    b = pc.Perimeter([[1.5, 0], [2.5, 0], [2.5, 1], [1.5, 1]], degree=1, n_calculated=8)
    assert pc.merge_groups([a, b], merge_distance=0.5) == ((0, 1),)
    assert pc.merge_groups([a, b], merge_distance=0.4999) == ()
