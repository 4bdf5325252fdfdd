"""Tests of the geometric safety of moved sample rings (rings_ok, safe_displacement)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl._kernels.certificates import ring_certificates
from perimctl._kernels.rings import _simple_ring_code
from perimctl.perimeter import certificates, motion
from perimctl.perimeter.certificates import MotionStep, _rings_ok_exact, _x_order


def test_the_certificates_are_their_own_module():
    for name in certificates.__all__:
        assert name not in motion.__all__  # one home: perimctl.perimeter.certificates
        assert getattr(pc, name) is getattr(certificates, name)


@pytest.mark.parametrize(
    ("scale", "shrunk", "rejected"), [(1.0, False, False), (0.5, True, False), (0.0, False, True)]
)
def test_motion_step_flags(scale, shrunk, rejected):
    step = MotionStep(np.zeros((3, 2)), scale)
    assert (step.shrunk, step.rejected) == (shrunk, rejected)


def test_safe_displacement_without_motion_is_the_full_step():
    p = pc.circle(n=8)
    step = pc.safe_displacement(p, np.zeros_like(p), min_distance=1e-9)
    assert step.scale == 1.0
    assert_allclose(step.samples, p, atol=0)


@pytest.mark.parametrize("halvings", [0, 1, 3])
def test_safe_displacement_halves_until_the_ring_is_simple(halvings):
    # a square whose corner 1 is pushed across the opposite edge: after the full step and
    # the half step two edges cross, after a quarter step none does
    p = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    d = np.zeros_like(p)
    d[1] = [-3.0, 0.5]
    step = pc.safe_displacement(p, d, min_distance=1e-9, max_halvings=halvings)
    want = 0.25 if halvings >= 2 else 0.0
    assert step.scale == want
    assert_allclose(step.samples, p + want * d, atol=0)
    assert shapely.LinearRing(step.samples).is_simple


def test_safe_displacement_rejects_crossing_and_duplicates():
    p = pc.circle(n=8)
    cross = np.zeros_like(p)
    cross[0] = [-2.0, 0.0]  # sample 0 jumps across the ring
    st_ = pc.safe_displacement(p, cross, min_distance=1e-9)
    assert st_.shrunk and st_.scale == 0.5
    assert shapely.LinearRing(st_.samples).is_simple
    dup = np.zeros_like(p)
    dup[0] = p[1] - p[0]  # would coincide with sample 1 (all halvings are fine)
    assert pc.safe_displacement(p, dup, min_distance=1e-9).scale == 0.5
    swap = np.zeros_like(p)
    swap[0], swap[4] = p[4] - p[0], p[0] - p[4]  # swapping two samples twists the ring
    res = pc.safe_displacement(p, swap, min_distance=1e-9, max_halvings=0)
    assert res.rejected
    assert_allclose(res.samples, p, atol=0)


def test_rings_ok_agrees_with_safe_displacement_ring_by_ring():
    rng = np.random.default_rng(3)
    rings = []
    for k in range(40):
        p = pc.circle(n=12, radius=1.0, center=(3.0 * (k % 5), 0.0))  # rings overlap
        p = p + rng.normal(scale=0.25 if k % 2 else 0.02, size=p.shape)
        if k % 7 == 3:
            p[4] = p[5] + 1e-4  # two samples closer than min_distance
        if k % 11 == 5:
            p[2, 0] = np.nan
        rings.append(p)
    ok, size = pc.rings_ok(rings, min_distance=1e-3)
    for p, good, sz in zip(rings, ok, size, strict=True):
        # safe_displacement(p - d0, d0) tests exactly the ring p at full scale
        d0 = np.full_like(p, 1e-3)
        step = pc.safe_displacement(p - d0, d0, min_distance=1e-3, max_halvings=0)
        assert bool(good) == (step.scale == 1.0)
        if np.isfinite(p).all():
            assert_allclose(sz, np.ptp(p, axis=0).max(), rtol=1e-12)
    assert 0 < ok.sum() < len(rings)
    assert pc.rings_ok([], min_distance=1e-3)[0].shape == (0,)


def _codes(rings, min_distance):
    lens = [len(r) for r in rings]
    offsets = np.concatenate(([0], np.cumsum(lens))).astype(np.int64)
    pts = np.ascontiguousarray(np.concatenate(rings), dtype=float)
    # a stable order of x (lexsort), where rings_ok uses an unstable argsort: the codes
    # must not depend on the order among ties
    order = np.lexsort((pts[:, 0], np.repeat(np.arange(len(rings)), lens)))
    codes, sizes = np.empty(len(rings), dtype=np.int64), np.empty(len(rings))
    ring_certificates(pts, offsets, order, float(min_distance), codes, sizes)
    return codes, sizes


@pytest.mark.parametrize("lens", [[5], [3, 3, 3], [4, 7, 4, 9, 7]])
def test_x_order_sorts_every_ring_by_x(lens):
    rng = np.random.default_rng(len(lens))
    x = rng.integers(0, 4, sum(lens)).astype(float)  # many ties
    offsets = np.concatenate(([0], np.cumsum(lens))).astype(np.int64)
    order = _x_order(x, offsets, np.array(lens))
    for r in range(len(lens)):
        lo, hi = offsets[r], offsets[r + 1]
        assert sorted(order[lo:hi].tolist()) == list(range(lo, hi))
        assert np.all(np.diff(x[order[lo:hi]]) >= 0)


def _assert_same_as_exact(rings, min_distance):
    ok, size = pc.rings_ok(rings, min_distance=min_distance)
    ok_x, size_x = _rings_ok_exact(rings, min_distance)
    assert ok.tolist() == ok_x.tolist()
    np.testing.assert_array_equal(size, size_x)
    codes, _ = _codes(rings, min_distance)
    decided = codes >= 0
    assert (codes[decided] == 1).tolist() == ok_x[decided].tolist()
    return codes


_SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [2.0, 2.0], [0.0, 2.0]])
_ADVERSARIAL = {
    "bowtie": (np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]), 0),
    "collinear square": (_SQUARE, 1),
    "vertex on an edge": (np.array([[0, 0], [2, 0], [2, 2], [1, 0], [0, 2]], dtype=float), -1),
    "spike": (np.array([[0, 0], [2, 0], [1, 0], [1, 1]], dtype=float), -1),
    "duplicate": (np.array([[0, 0], [1, 0], [1, 0], [1, 1]], dtype=float), 0),
    "close pair": (np.array([[0, 0], [1, 0], [1, 1e-10], [0, 1]], dtype=float), 0),
    "pair at the distance": (np.array([[0, 0], [1, 0], [1, 1e-6], [0, 1]], dtype=float), -1),
    "nan": (np.array([[0, 0], [1, 0], [np.nan, 1], [0, 1]], dtype=float), 0),
    "all collinear": (np.array([[0, 0], [1, 0], [2, 0]], dtype=float), -1),
    "triangle": (np.array([[0, 0], [1, 0], [0, 1]], dtype=float), 1),
    "sliver": (np.array([[0, 0], [1, 0], [2, 1e-12]], dtype=float), -1),
}


@pytest.mark.parametrize("case", sorted(_ADVERSARIAL))
def test_ring_certificates_on_adversarial_rings(case):
    ring, code = _ADVERSARIAL[case]
    codes = _assert_same_as_exact([ring, pc.circle(n=12)], 1e-6)
    assert codes.tolist() == [code, 1]


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6)), min_size=3, max_size=9),
    st.sampled_from([0.0, 1e-9, 1.0, 1.5]),
)
def test_ring_certificates_agree_with_geos_on_grid_rings(points, min_distance):
    # small integer grids: many touching, collinear and coincident configurations
    ring = np.array(points, dtype=float)
    _assert_same_as_exact([ring], min_distance)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.integers(4, 80), st.floats(0.0, 0.6))
def test_ring_certificates_agree_with_geos_on_random_rings(seed, n, jitter):
    rng = np.random.default_rng(seed)
    th = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = 1.0 + jitter * rng.uniform(-1, 1, n)
    ring = np.c_[r * np.cos(th), r * np.sin(th)] + jitter * rng.normal(size=(n, 2))
    _assert_same_as_exact([ring, pc.circle(n=n)], 1e-3)


def _pair_code_all_pairs(ring, min_distance):
    """The sample-pair part of the certificate by visiting every pair (the reference)."""
    r2 = min_distance * min_distance
    code = 1
    for i in range(len(ring)):
        for j in range(i + 1, len(ring)):
            dx, dy = ring[j] - ring[i]
            d2 = dx * dx + dy * dy
            if (dx == 0.0 and dy == 0.0) or d2 < r2 * (1.0 - 1e-9):
                return 0
            if d2 <= r2 * (1.0 + 1e-9):
                code = -1
    return code


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.integers(4, 60), st.sampled_from([1e-6, 0.05, 0.3]))
def test_ring_certificates_sample_pairs_sweep_equals_all_pairs(seed, n, min_distance):
    # rings with pairs well inside, at about and just beyond min_distance (x ties too)
    rng = np.random.default_rng(seed)
    th = np.sort(rng.uniform(0, 2 * np.pi, n))
    ring = np.round(np.c_[np.cos(th), np.sin(th)], 2)
    k = rng.integers(0, n)
    ring[k] = ring[k - 1] + min_distance * np.array([0.0, 1.0 + rng.choice([-1e-6, 0, 1e-12])])
    codes, _ = _codes([ring], min_distance)
    want = _pair_code_all_pairs(ring, min_distance)
    # the edges and the area can only make it worse (pass -> undecided -> fails)
    rank = {0: 0, -1: 1, 1: 2}
    assert rank[int(codes[0])] <= rank[want]
    if want == 0:
        assert codes[0] == 0
    if _simple_ring_code(np.ascontiguousarray(ring)) == 1:  # edges certainly fine: equal
        assert codes[0] == want
