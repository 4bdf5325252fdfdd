"""Tests of perimctl._kernels.frames: the compiled frame and closest-point kernels."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl._kernels.frames import (
    FrameTables,
    _block_radii,
    _closest_many,
    _closest_near_many,
    _frames_many,
    _nearest_samples,
    _project_near,
)
from perimctl.perimeter.fasteval import SplineTables, _tables_of


def _shapes():
    return [
        pc.Perimeter(pc.circle(n=40, radius=2.0), name="C", degree=3),
        pc.Perimeter(pc.ellipse(a=2.5, b=1.5, n=48, center=(6.0, 0.0)), name="E", degree=20),
        pc.Perimeter(
            pc.rough_circle(radius=3.0, roughness=0.1, modes=4, n=60, center=(0, 9), seed=3),
            name="R",
            degree=7,
        ),
    ]


@pytest.fixture(scope="module")
def team():
    pers = _shapes()
    batch = SplineTables().batch(pers)
    return pers, batch, _tables_of(batch)


@pytest.mark.parametrize("slot", [0, 1, 2])
def test_frames_equal_scipy_derivatives(team, slot):
    pers, _, tab = team
    u = np.linspace(-1.3, 2.7, 301)  # periodic extrapolation included
    out = np.empty((u.size, 3, 2))
    _frames_many(tab, np.full(u.size, slot, dtype=np.int64), u, out)
    spl = pers[slot].spline
    scale = np.abs(spl(np.mod(u, 1.0))).max()
    for der in range(3):
        want = spl(np.mod(u, 1.0), der)
        assert_allclose(out[:, der], want, rtol=0, atol=1e-11 * scale * 10.0**der)


@pytest.mark.parametrize("slot", [0, 1, 2])
def test_closest_point_equals_the_perimeter_method(team, slot):
    pers, _, tab = team
    rng = np.random.default_rng(slot)
    c = pers[slot].samples.mean(axis=0)
    q = c + rng.uniform(-5.0, 5.0, (200, 2))
    u, dist = np.empty(200), np.empty(200)
    _closest_many(tab, np.full(200, slot, dtype=np.int64), q, 4, 8, 1e-13, u, dist)
    ref = pers[slot].closest_point(q)
    assert_allclose(dist, ref.distance, rtol=0, atol=1e-9)
    assert_allclose(pers[slot].evaluate(u), pers[slot].evaluate(ref.param), atol=1e-7)


def test_block_radii_bound_every_member(team):
    _, _, tab = team
    calc, radii = tab[7], tab[8]
    n = calc.shape[1]
    m = int(np.sqrt(n))
    for s in range(calc.shape[0]):
        for b in range(radii.shape[1]):
            members = calc[s, b * m : min(b * m + m, n)]
            rep = calc[s, (b * m + min(b * m + m, n) - 1) // 2]
            assert_allclose(radii[s, b], np.hypot(*(members - rep).T).max(), rtol=1e-15)


@settings(max_examples=50, deadline=None)
@given(
    qx=st.floats(-8.0, 12.0),
    qy=st.floats(-6.0, 14.0),
    kq=st.integers(1, 6),
    slot=st.integers(0, 2),
)
def test_pruned_nearest_samples_are_the_brute_force_ones(qx, qy, kq, slot):
    """The block pruning is exact: the same k nearest distances as sorting all samples."""
    calc = np.stack([p.calculated_samples for p in _SHAPES])
    radii = _block_radii(calc)
    best_d, best_i = np.empty(kq), np.zeros(kq, dtype=np.int64)
    _nearest_samples(calc, radii, slot, qx, qy, best_d, best_i)
    d2 = (calc[slot, :, 0] - qx) ** 2 + (calc[slot, :, 1] - qy) ** 2
    assert_allclose(best_d, np.sort(d2)[:kq], rtol=0, atol=0)
    assert_allclose(d2[best_i], best_d, rtol=0, atol=0)


_SHAPES = _shapes()


def test_local_projection_after_a_refit(team):
    pers, _, _ = team
    per = pers[1]
    moved = per.refit(per.samples * 1.01 + 0.003)
    u0 = np.linspace(0.0, 1.0, 17, endpoint=False)
    q = per.evaluate(u0)
    u = u0.copy()
    tab = _tables_of(SplineTables().batch([moved]))
    for i in range(u.size):  # (the tracker's projection of one robot, row by row)
        u[i] = _project_near(tab, 0, q[i, 0], q[i, 1], u[i], 3, 0.05)
    ref = moved.closest_point(q)
    assert_allclose(moved.evaluate(u), moved.evaluate(ref.param), atol=1e-9)


def test_kernel_tables_are_a_frame_tables_record_that_indexes_like_the_tuple():
    batch = SplineTables().batch(_shapes())
    tab = batch.kernel_tables()
    assert isinstance(tab, FrameTables) and tab is batch.kernel_tables()  # (built once)
    assert (
        tab[7] is tab.calc and tab[8] is tab.radii and tab[:3] == (tab.key, tab.mid, tab.inv_half)
    )


@pytest.mark.parametrize("window", [0.01, 0.05, 0.3])
def test_windowed_closest_point_starts_at_the_nearest_sample_in_the_window(window):
    per = pc.Perimeter(pc.ellipse(a=2.0, b=1.0, n=50), degree=5)
    tab = SplineTables().batch([per]).kernel_tables()
    n = per.n_calculated
    rng = np.random.default_rng(7)
    q = rng.uniform(-2.5, 2.5, size=(20, 2))
    u0 = rng.uniform(0.0, 1.0, 20)
    u, dist = np.empty(20), np.empty(20)
    slot = np.zeros(20, dtype=np.int64)
    _closest_near_many(tab, slot, q, u0, window, 0, 1e-13, u, dist)  # no Newton step
    w = max(1, int(np.ceil(window * n)))
    for i in range(20):  # independent answer: argmin over the window (first on a tie)
        win = (int(np.rint(u0[i] * n)) + np.arange(-w, w + 1)) % n
        d2 = ((per.calculated_samples[win] - q[i]) ** 2).sum(axis=1)
        assert u[i] == win[int(np.argmin(d2))] / n
        assert_allclose(dist[i], np.sqrt(d2.min()), rtol=1e-12)
