"""Tests of perimctl.perimeter.refit: the batched refit, its arena and its threads."""

from __future__ import annotations

import numpy as np
import pytest

import perimctl as pc
from perimctl.errors import InputError


def test_batched_refit_is_bit_identical_to_one_refit_each():
    from perimctl.perimeter.refit import _refit_many

    rng = np.random.default_rng(5)
    th = 2 * np.pi * np.arange(40) / 40
    th[1:5] = th[5] - 0.01 * np.arange(4, 0, -1)  # drifts: falls back to a fresh fit
    pers = [
        pc.Perimeter(pc.circle(n=60), name="A", degree=20),
        pc.Perimeter(pc.ellipse(n=30, a=2.0, b=1.0), name="B", degree=3, n_calculated=77),
        pc.Perimeter(pc.circle(n=40, radius=2.0), name="C", degree=5),
        pc.Perimeter(pc.circle(n=60), name="A2", degree=20),
    ]
    rings = [p.samples + rng.normal(scale=0.003, size=p.samples.shape) for p in pers]
    rings[2] = 2.0 * np.c_[np.cos(th), np.sin(th)]
    got, pack = _refit_many(pers, rings, None)
    want = [p._refit_valid(q) for p, q in zip(pers, rings, strict=True)]
    for g, w, p in zip(got, want, pers, strict=True):
        assert g.name == w.name == p.name
        assert (g._basis is p._basis) == (w._basis is p._basis)
        assert (g.samples == w.samples).all()
        assert (g.spline.c == w.spline.c).all()
        assert (g.calculated_samples == w.calculated_samples).all()
        assert (g._power_table == w._power_table).all()
        assert g._bounds == w._bounds
        assert g.is_simple == w.is_simple
        assert g.length == w.length
        assert not g.calculated_samples.flags.writeable
        assert not g._power_table.flags.writeable
        assert g._power_table.flags.c_contiguous
    assert got[2]._basis is not pers[2]._basis  # the drifted ring was refitted afresh
    # A and A2 are equal parametrisations in distinct objects: one set of arrays, refitted
    # one after the other
    assert pers[0]._basis is not pers[3]._basis
    assert pack.which[0] == pack.which[3] != pack.which[1]  # one arena entry for A and A2
    assert pack.order.tolist() == [0, 3, 1, 2]
    again, pack2 = _refit_many(pers, rings, pack)
    assert pack2 is pack  # same parametrisations: the pack is reused
    assert all(
        (a.calculated_samples == g.calculated_samples).all()
        for a, g in zip(again, got, strict=True)
    )
    _, pack3 = _refit_many(pers[:2], rings[:2], pack)
    assert pack3 is not pack
    assert _refit_many([], [], None)[0] == []


def test_parallel_batched_refit_equals_the_serial_loop():
    from perimctl.perimeter.refit import _refit_many

    pers = [
        pc.Perimeter(pc.ellipse(n=24 + i, a=1.0 + 0.1 * i, b=1.0, center=(4.0 * i, 0.0)), degree=7)
        for i in range(6)
    ]
    rng = np.random.default_rng(3)
    rings = [p.samples + rng.normal(scale=2e-3, size=p.samples.shape) for p in pers]
    par, _ = _refit_many(pers, rings, None, threads=2)
    ser, _ = _refit_many(pers, rings, None, threads=1)
    for a, b in zip(par, ser, strict=True):
        assert (a.spline.c == b.spline.c).all()
        assert (a._power_table == b._power_table).all()
        assert (a.calculated_samples == b.calculated_samples).all()
        assert a._bounds == b._bounds and a.is_simple == b.is_simple


def test_batched_refit_outputs_are_fresh_and_read_only():
    from perimctl.perimeter.refit import _refit_many

    pers = [pc.Perimeter(pc.circle(n=30, center=(3.0 * i, 0.0)), degree=5) for i in range(3)]
    rng = np.random.default_rng(1)
    rings = [p.samples + rng.normal(scale=1e-3, size=p.samples.shape) for p in pers]
    first, pack = _refit_many(pers, rings, None)
    kept = [(q.calculated_samples.copy(), np.array(q._power_table)) for q in first]
    for k in range(5):  # later batches never write the first batch's arrays
        later, pack = _refit_many(pers, [r * (1.0 + 0.01 * (k + 1)) for r in rings], pack)
        assert later[0].calculated_samples.base is not first[0].calculated_samples.base
    for q, (calc, power) in zip(first, kept, strict=True):
        assert (q.calculated_samples == calc).all() and (q._power_table == power).all()
        assert not q.calculated_samples.flags.writeable and not q.spline.c.flags.writeable


def test_refit_arena_holds_each_parametrisation_once_and_grows_in_place():
    from perimctl.perimeter.refit import RefitPack, refit_batch

    pers = [pc.Perimeter(pc.circle(n=30 + i, center=(3.0 * i, 0.0)), degree=5) for i in range(3)]
    bases = tuple(p._basis for p in pers)
    pack = RefitPack(bases[:2])
    arena = pack.arena
    for a, b in enumerate(bases[:2]):  # the arena holds copies of the kernel's arrays
        n = b.params.size
        assert (arena.params[arena.start[a, 0] : arena.start[a, 0] + n] == b.params).all()
        got = arena.inverse_t[arena.start[a, 1] : arena.start[a, 1] + n * n].reshape(n, n)
        assert (got == b.inverse_t).all()
        assert tuple(arena.dims[a]) == b.dims
    assert not any(x.flags.writeable for x in arena)
    more = RefitPack(bases, previous=pack)  # the third is appended, the others kept
    assert more.store is pack.store
    assert more.arena.start[:2].tolist() == arena.start.tolist()
    with pytest.raises(InputError, match="rings"):
        refit_batch(pack, [p.samples for p in pers], max_drift=0.05)
    short = refit_batch(more, [pers[0].samples[:-1], *[p.samples for p in pers[1:]]], max_drift=1)
    assert short.codes.tolist() == [-2, 1, 1]  # another sample count cannot keep it


def test_refit_threads_setting_is_checked():
    from perimctl.perimeter.refit import check_threads

    assert check_threads(None) is None and check_threads(2) == 2
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(InputError, match="refit_threads"):
            check_threads(bad)


def test_refit_arena_is_not_pickled_but_rebuilt():
    import copy
    import pickle

    from perimctl.perimeter.refit import _refit_many

    pers = [pc.Perimeter(pc.circle(n=30, center=(3.0 * i, 0.0)), degree=5) for i in range(3)]
    rings = [p.samples * 1.01 for p in pers]
    want, pack = _refit_many(pers, rings, None)
    pers[0].refit(rings[0])
    assert "_arena" in pers[0]._basis.__dict__
    assert "_arena" not in pers[0]._basis.__getstate__()
    for clone in (pickle.loads(pickle.dumps((pers, pack))), copy.deepcopy((pers, pack))):
        pers2, pack2 = clone
        assert pack2.bases == tuple(p._basis for p in pers2)  # (the copies' own bases)
        assert pack2.store is not pack.store
        got, _ = _refit_many(pers2, rings, pack2)
        for g, w in zip(got, want, strict=True):
            assert (g.calculated_samples == w.calculated_samples).all()
        single = pers2[1].refit(rings[1])
        assert (single.calculated_samples == want[1].calculated_samples).all()
