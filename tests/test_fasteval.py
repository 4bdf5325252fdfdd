"""Tests of perimctl.perimeter.fasteval: batched frames and closest points equal scipy's."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import perimctl as pc
from perimctl.perimeter.fasteval import SplineTables


def _perimeters(degree):
    return [
        pc.Perimeter(pc.circle(n=40, radius=2.0), name="C", degree=degree),
        pc.Perimeter(pc.ellipse(a=2.5, b=1.5, n=48), name="E", degree=degree),
        pc.Perimeter(pc.star(n=30), name="S", degree=degree),
    ]


@pytest.mark.parametrize("degree", [1, 2, 3, 5, 20])
def test_frames_equal_scipy_derivatives(degree):
    pers = _perimeters(degree)
    batch = SplineTables().batch([pers[2], None, pers[0], pers[1], pers[0]])
    assert batch.slot.tolist() == [0, -1, 1, 2, 1]
    rng = np.random.default_rng(1)
    slot = rng.integers(0, 3, 300)
    u = rng.uniform(-2.0, 3.0, 300)  # periodic extrapolation too
    got = batch.frames(slot, u)
    for s, per in enumerate(batch.perimeters):
        m = slot == s
        for der in (0, 1, 2):
            ref = per.spline(u[m], der)
            scale = max(np.abs(ref).max(), 1.0)
            np.testing.assert_allclose(got[der][m], ref, rtol=0, atol=1e-11 * scale)


def test_frames_at_knots_and_period_end():
    per = pc.Perimeter(pc.circle(n=24), degree=20)
    batch = SplineTables().batch([per])
    u = np.concatenate((per.knot_params, [np.nextafter(1.0, 0.0), 1.0, -1e-17]))
    p, d1, _ = batch.frames(np.zeros(u.size, dtype=int), u)
    np.testing.assert_allclose(p, per.spline(u), atol=1e-12)
    np.testing.assert_allclose(d1, per.spline(u, 1), atol=1e-10)


def test_frames_of_a_circle_are_analytic():
    # degree-20 interpolation of 60 circle samples: r = 1, |P_u| = 2 pi, P_uu = -(2 pi)^2 P
    per = pc.Perimeter(pc.circle(n=60), degree=20)
    u = np.linspace(0, 1, 37, endpoint=False)
    p, d1, d2 = SplineTables().batch([per]).frames(np.zeros(37, dtype=int), u)
    np.testing.assert_allclose(np.hypot(*p.T), 1.0, atol=1e-9)
    np.testing.assert_allclose(np.hypot(*d1.T), 2 * np.pi, rtol=1e-6)
    np.testing.assert_allclose(d2, -((2 * np.pi) ** 2) * p, atol=1e-4)


def test_two_dimensional_parameters():
    pers = _perimeters(5)
    batch = SplineTables().batch(pers)
    u = np.array([[0.1, 0.2], [0.3, 0.4], [0.5, 0.6]])
    p, d1, d2 = batch.frames(np.array([0, 1, 2]), u)
    assert p.shape == d1.shape == d2.shape == (3, 2, 2)
    np.testing.assert_allclose(p[1], pers[1].spline(u[1]), atol=1e-12)


@pytest.mark.parametrize(("candidates", "iterations"), [(1, 0), (4, 8), (2, 3)])
def test_closest_point_matches_perimeter_method(candidates, iterations):
    pers = _perimeters(20)
    batch = SplineTables().batch(pers)
    rng = np.random.default_rng(2)
    q = rng.uniform(-4.0, 4.0, (60, 2))
    slot = rng.integers(0, 3, 60)
    u, dist = batch.closest_point(slot, q, candidates=candidates, iterations=iterations)
    for s, per in enumerate(pers):
        m = slot == s
        cp = per.closest_point(q[m], candidates=candidates, iterations=iterations)
        du = np.mod(u[m] - cp.param + 0.5, 1.0) - 0.5
        np.testing.assert_allclose(du, 0.0, atol=1e-12)
        np.testing.assert_allclose(dist[m], cp.distance, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(
    x=st.floats(-5, 5),
    y=st.floats(-5, 5),
)
def test_closest_point_distance_is_minimal(x, y):
    per = pc.Perimeter(pc.ellipse(a=2.5, b=1.5, n=48), degree=5)
    u, dist = SplineTables().batch([per]).closest_point(np.array([0]), np.array([[x, y]]))
    dense = per.spline(np.linspace(0, 1, 20001))
    assert dist[0] <= np.hypot(dense[:, 0] - x, dense[:, 1] - y).min() + 1e-9
    np.testing.assert_allclose(np.hypot(*(per.spline(u)[0] - [x, y])), dist[0], atol=1e-12)


def test_refits_share_the_parametrisation_and_prune_forgets():
    tables = SplineTables()
    per = pc.Perimeter(pc.circle(n=30), degree=7)
    moved = per.refit(per.samples * 1.2)
    other = pc.Perimeter(pc.star(n=30), degree=7)
    tables.batch([per, moved, other])
    assert tables.n_parametrisations == 2
    tables.prune([moved])
    assert tables.n_parametrisations == 1
    p = tables.batch([moved]).frames(np.array([0]), np.array([0.25]))[0]
    np.testing.assert_allclose(p, moved.spline([0.25]), atol=1e-12)


def test_bad_entry_is_rejected():
    with pytest.raises(pc.InputError, match=r"perimeters\[1\]"):
        SplineTables().batch([None, "P1"])


def _kernel_nearest(batch, slot, q, k):
    """The compiled block-pruned search of the batch for every query (indices, nearest first)."""
    from perimctl._kernels.frames import _nearest_samples

    tab = batch.kernel_tables()
    out = np.empty((q.shape[0], k), dtype=np.int64)
    best_d = np.empty(k)
    for r in range(q.shape[0]):
        _nearest_samples(tab[7], tab[8], int(slot[r]), q[r, 0], q[r, 1], best_d, out[r])
    return out


@pytest.mark.parametrize(("n_calculated", "k"), [(1000, 1), (1000, 4), (50, 4), (10, 4), (7, 1)])
def test_block_pruned_search_finds_the_brute_force_nearest_samples(n_calculated, k):
    pers = [
        pc.Perimeter(pc.star(n=30), degree=3, n_calculated=n_calculated),
        pc.Perimeter(pc.ellipse(a=3.0, b=0.5, n=40), degree=3, n_calculated=n_calculated),
    ]
    batch = SplineTables().batch(pers)
    rng = np.random.default_rng(k)
    q = rng.uniform(-4.0, 4.0, (200, 2))
    slot = rng.integers(0, 2, 200)
    got = _kernel_nearest(batch, slot, q, k)
    calc = np.stack([p.calculated_samples for p in pers])[slot]
    d2 = ((calc - q[:, None, :]) ** 2).sum(-1)
    want = np.sort(d2, axis=1)[:, :k]
    np.testing.assert_array_equal(np.take_along_axis(d2, got, axis=1), want)


def test_mixed_degrees_in_one_batch():
    a = pc.Perimeter(pc.circle(n=30), degree=3)
    b = pc.Perimeter(pc.star(n=30), degree=8)
    batch = SplineTables().batch([a, b])
    u = np.linspace(0.0, 1.0, 11)
    for s, per in enumerate((a, b)):
        got = batch.frames(np.full(u.size, s), u)
        for der in (0, 1, 2):
            np.testing.assert_allclose(got[der], per.spline(u, der), atol=1e-9)


def test_more_candidates_than_blocks_falls_back_to_all_samples():
    per = pc.Perimeter(pc.circle(n=8), degree=3, n_calculated=4)  # 2 blocks of 2
    batch = SplineTables().batch([per])
    q = np.array([[0.3, 0.1], [2.0, -1.0]])
    got = _kernel_nearest(batch, np.zeros(2, dtype=int), q, 3)
    d2 = ((per.calculated_samples[None] - q[:, None]) ** 2).sum(-1)
    np.testing.assert_array_equal(got, np.argsort(d2, axis=1)[:, :3])


@pytest.mark.parametrize("degree", [1, 4, 20])
def test_power_kernel_equals_the_batched_matrix_product(degree):
    per = pc.Perimeter(pc.ellipse(a=2.0, b=1.0, n=45), degree=degree)
    tables = SplineTables()
    pieces = per._basis.power_form
    a = per._power_table
    c = per.spline.c
    win = c[np.arange(pieces.left.size)[:, None] + np.arange(degree + 1)]
    np.testing.assert_allclose(a, pieces.matrix @ win, rtol=0, atol=1e-12 * np.abs(c).max())
    batch = tables.batch([per])
    assert batch._power.flags.c_contiguous and batch._power.dtype == np.float64


def _refitted(count=4):
    from perimctl.perimeter.refit import _refit_many

    pers = [
        pc.Perimeter(pc.star(n=36, center=(4.0 * i, 0.0)), name=f"P{i}", degree=5)
        for i in range(count)
    ]
    rings = [p.samples * 1.02 + 0.01 for p in pers]
    moved, _ = _refit_many(pers, rings, None)
    return moved


def _copied(pers):
    """The tables of ``pers`` as a batch of copies of them (no refit record: concatenated)."""
    import pickle

    return SplineTables().batch([pickle.loads(pickle.dumps(p)) for p in pers])


@pytest.mark.parametrize("order", [[0, 1, 2, 3], [2, 0, 3, 1], [3, 2, 1, 0]])
def test_batch_of_one_refit_uses_its_outputs_in_ring_order(order):
    moved = _refitted()
    batch = SplineTables().batch([moved[i] for i in order] + [None, moved[order[0]]])
    # slots in ring order, whatever the order of the entries; the slot map says where
    assert batch.perimeters == tuple(moved)
    assert batch.slot.tolist() == [*order, -1, order[0]]
    tab = batch.kernel_tables()
    stacked = moved[0]._refit_tables
    assert tab.power is stacked.power and tab.calc is stacked.calc  # nothing copied
    ref = _copied(moved).kernel_tables()
    for got, want in zip(tab, ref, strict=True):
        np.testing.assert_array_equal(got, want)
    rng = np.random.default_rng(3)
    u = rng.uniform(-1.0, 2.0, 40)
    slot = rng.integers(0, len(moved), 40)
    p, d1, _ = batch.frames(slot, u)
    for s, per in enumerate(batch.perimeters):
        m = slot == s
        np.testing.assert_allclose(p[m], per.spline(u[m]), rtol=0, atol=1e-12)
        np.testing.assert_allclose(d1[m], per.spline(u[m], 1), rtol=0, atol=1e-10)


def test_batch_of_part_of_a_refit_or_of_mixed_origin_concatenates():
    moved = _refitted()
    other = pc.Perimeter(pc.circle(n=30, center=(0.0, 9.0)), name="O", degree=5)
    for pers in (moved[:3], [*moved[:3], other], [*moved, other]):
        batch = SplineTables().batch(pers)
        assert batch.slot.tolist() == list(range(len(pers)))  # first-seen order, as ever
        tab = batch.kernel_tables()
        assert not np.shares_memory(tab.power, moved[0]._refit_tables.power)
        for got, want in zip(tab, _copied(pers).kernel_tables(), strict=True):
            np.testing.assert_array_equal(got, want)


def test_refit_record_is_not_pickled_and_needs_every_ring_kept():
    import pickle

    from perimctl.perimeter.refit import _refit_many

    moved = _refitted(2)
    again = pickle.loads(pickle.dumps(moved[0])).__dict__
    assert "_refit_tables" not in again and "_refit_ring" not in again
    # a ring that cannot keep its parametrisation (another sample count) is refitted
    # on its own: no record for the others either (its rows of the outputs are unwritten)
    pers = [pc.Perimeter(pc.circle(n=30, center=(4.0 * i, 0.0)), degree=3) for i in range(2)]
    rings = [pers[0].samples * 1.01, pc.circle(n=34, center=(4.0, 0.0))]
    got, _ = _refit_many(pers, rings, None)
    assert all("_refit_tables" not in q.__dict__ for q in got)
    assert SplineTables().batch(got).slot.tolist() == [0, 1]
