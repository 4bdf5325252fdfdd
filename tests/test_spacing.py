"""Even spacing on a shared perimeter (perimctl.sim.spacing)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import perimctl as pc
from perimctl.errors import InputError
from perimctl.sim.spacing import SpacingConfig, spacing_speeds


@settings(max_examples=60, deadline=None)
@given(u=st.lists(st.floats(0, 1, exclude_max=True), min_size=1, max_size=8),
       gain=st.floats(0.05, 5.0), m=st.floats(0.01, 0.95))  # fmt: skip
def test_speeds_stay_within_the_bounds_and_balance(u, gain, m):
    cfg = SpacingConfig(gain=gain, max_change=m)
    v = spacing_speeds(np.array(u), 0.3, cfg)
    assert np.all(v >= 0.3 * (1 - m) - 1e-12) and np.all(v <= 0.3 * (1 + m) + 1e-12)
    even = (np.arange(len(u)) / len(u) + u[0]) % 1.0  # equal gaps: everybody at v_0
    np.testing.assert_allclose(spacing_speeds(even, 0.3, cfg), 0.3, atol=1e-12)


def _world(spacing):
    per = pc.Perimeter(pc.circle(n=60, radius=3.0), name="C", degree=5)
    ps = pc.PerimeterSet([per], merge_distance=0.5, split_delta=0.5, fov_area=np.pi)
    a = np.deg2rad([0.0, 25.0, 50.0])  # bunched on one side, 4 m from the centre
    poses = np.c_[4 * np.cos(a), 4 * np.sin(a), a + np.pi / 2]
    return pc.World(ps, pc.Team(poses), spacing=spacing, duration=240.0)


def _gaps(res):
    k = np.flatnonzero((res.phase == res.phase_code("tracking")).all(axis=1))[-1]
    ang = np.sort(np.mod(np.arctan2(res.poses[k, :, 1], res.poses[k, :, 0]), 2 * np.pi))
    return np.diff(np.append(ang, ang[0] + 2 * np.pi))


def test_converges_to_equal_gaps_within_the_limits():
    res = _world(SpacingConfig()).run()
    gaps = _gaps(res)
    np.testing.assert_allclose(gaps, 2 * np.pi / 3, atol=0.05 * 2 * np.pi / 3)
    assert np.all(np.abs(res.commands[..., 0]) <= res.v_max * (1 + 1e-12))
    assert np.all(np.abs(res.commands[..., 1]) <= res.w_max * (1 + 1e-12))
    # evenly spaced, every boundary point waits at most a third of a lap (minus the view)
    lap = 2 * np.pi * 3.0 / 0.3
    tail = res.idleness.worst_since(180.0)["C"]
    assert tail < lap / 3


def test_without_spacing_the_gaps_stay_uneven():
    gaps = _gaps(_world(None).run())
    assert np.ptp(gaps) > 0.5  # still bunched: the spacing controller is what evens them


def test_bad_settings():
    with pytest.raises(InputError, match=r"spacing\.gain"):
        SpacingConfig(gain=0.0)
    per = pc.Perimeter(pc.circle(n=60, radius=3.0), name="C", degree=5)
    ps = pc.PerimeterSet([per], merge_distance=0.5, split_delta=0.5, fov_area=np.pi)
    with pytest.raises(InputError, match=r"spacing\.max_change"):
        pc.World(ps, pc.Team([[4.0, 0.0, 0.0]]), spacing=SpacingConfig(max_change=0.9))


def test_the_feed_forward_is_the_spaced_reference_speed():
    # each reference advances by its own v_i dt along the curve, and the feed-forward
    # (reference column 3, v_d) is that same v_i: reference and feed-forward agree
    res = _world(SpacingConfig()).run(duration=60.0)
    trk = res.phase == res.phase_code("tracking")
    both = trk[:-2] & trk[1:-1]  # (the last row is the final state, without a step)
    step = np.linalg.norm(res.references[1:-1, :, :2] - res.references[:-2, :, :2], axis=-1)
    vd = res.references[:-2, :, 3]
    np.testing.assert_allclose(step[both], vd[both] * res.dt, rtol=2e-3, atol=1e-6)
    spread = np.where(both.all(axis=1), np.ptp(vd, axis=1), 0.0)
    assert spread.max() > 0.05  # the robots' reference speeds differ while they spread
    v0, m = 0.3, SpacingConfig().max_change
    assert vd[both].max() <= v0 * (1 + m) + 1e-12


def test_reference_speeds_per_perimeter_group():
    from perimctl.sim.spacing import spacing_reference_speeds

    u = np.array([0.1, 0.7, 0.2, 0.9, 0.5])
    pid = np.array([2, 0, 2, 0, -1])
    cfg = SpacingConfig()
    v = spacing_reference_speeds(u, pid, 0.3, cfg)
    np.testing.assert_allclose(v[[0, 2]], spacing_speeds(u[[0, 2]], 0.3, cfg), rtol=0, atol=0)
    np.testing.assert_allclose(v[[1, 3]], spacing_speeds(u[[1, 3]], 0.3, cfg), rtol=0, atol=0)
    assert v[4] == 0.3


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 100_000), n=st.integers(0, 40), groups=st.integers(1, 6),
       ties=st.booleans())  # fmt: skip
def test_reference_speeds_equal_spacing_speeds_group_by_group(seed, n, groups, ties):
    from perimctl.sim.spacing import spacing_reference_speeds

    rng = np.random.default_rng(seed)
    u = rng.uniform(0.0, 1.0, size=n)
    if ties:  # equal parameters: the order among ties must be spacing_speeds' own
        u = np.round(u, 1)
    pid = rng.integers(-1, groups, size=n)
    cfg = SpacingConfig(gain=float(rng.uniform(0.1, 3.0)), max_change=0.4)
    got = spacing_reference_speeds(u, pid, 0.3, cfg)
    want = np.full(n, 0.3)
    w = [x % 1.0 for x in u.tolist()]  # (a parameter of 1.0, after rounding, is 0.0)
    for g in range(groups):  # the law written out, robot by robot (an independent answer)
        sel = np.flatnonzero(pid == g)
        if sel.size < 2:
            continue
        ring = sorted(sel.tolist(), key=lambda i: (w[i], i))  # (ties: by index)
        for k, i in enumerate(ring):
            nxt, prv = ring[(k + 1) % len(ring)], ring[k - 1]
            ahead = (w[nxt] - w[i]) % 1.0
            behind = (w[i] - w[prv]) % 1.0
            e = cfg.gain * 0.5 * len(ring) * (ahead - behind)
            want[i] = 0.3 * (1.0 + min(max(e, -cfg.max_change), cfg.max_change))
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
    for g in range(groups):  # and each perimeter's group is spacing_speeds of it alone
        sel = np.flatnonzero(pid == g)
        np.testing.assert_array_equal(got[sel], spacing_speeds(u[sel], 0.3, cfg))
