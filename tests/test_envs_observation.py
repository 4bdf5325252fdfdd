"""Observations of the learning environments: layout, nearest slots, sectors, masks."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

import perimctl as pc
from perimctl.envs import ObservationConfig, feature_names
from perimctl.envs.observation import PerimeterGeometry, observe

M = 64


def _circle(name, centre, radius):
    return pc.Perimeter(pc.circle(n=48, radius=radius, center=centre), name=name, degree=5)


def _obs(cfg, pers, poses, *, assignment=None, params=None, idleness=None, phase=None):
    R = len(poses)
    poses = np.asarray(poses, dtype=float)
    return observe(
        cfg, PerimeterGeometry(M), poses=poses,
        phase=np.full(R, 1, np.int8) if phase is None else np.asarray(phase, np.int8),
        errors=np.full((R, 3), np.nan), params=np.full(R, np.nan) if params is None else params,
        assignment=[None] * R if assignment is None else assignment,
        perimeters={p.name: p for p in pers},
        idleness={p.name: np.zeros(M) for p in pers} if idleness is None else idleness,
    )  # fmt: skip


def test_names_match_the_size():
    cfg = ObservationConfig(perimeters=3, sectors=4)
    names = feature_names(cfg)
    assert len(names) == cfg.size == 10 + 8 * 3 + 4
    assert len(set(names)) == len(names)
    assert names[-1] == "sector3_idleness"


def test_slot_features_of_a_circle_against_the_geometry():
    """A robot 1 m outside a circle of radius 2: distance, direction, length, counts."""
    cfg = ObservationConfig(perimeters=2, sectors=4, length_scale=1.0, idleness_scale=1.0)
    A = _circle("A", (0.0, 0.0), 2.0)
    idle = {"A": np.linspace(0.0, 63.0, M)}
    f, mask, slots = _obs(cfg, [A], [[3.0, 0.0, np.pi / 2]], assignment=["A"], idleness=idle)
    names = feature_names(cfg)
    v = dict(zip(names, f[0].tolist(), strict=True))
    assert_allclose([v["x"], v["y"], v["cos_theta"], v["sin_theta"]], [3, 0, 0, 1], atol=1e-6)
    assert v["transit"] == 1.0 and v["idle"] == v["tracking"] == 0.0
    assert_allclose(v["p0_distance"], 1.0, atol=2e-3)  # 64 points: chords within 2 mm
    assert_allclose([v["p0_dx"], v["p0_dy"]], [-1.0, 0.0], atol=2e-3)
    assert_allclose(v["p0_length"], 4 * np.pi, rtol=1e-5)
    assert (v["p0_present"], v["p0_robots"], v["p0_own"]) == (1.0, 1.0, 1.0)
    assert_allclose(v["p0_idleness"], 31.5, rtol=1e-6)
    assert v["p1_present"] == v["p1_distance"] == 0.0  # an empty slot: zeros, masked
    assert_array_equal(mask, [[1, 0]])
    assert slots == [["A", None]]


def test_sectors_start_at_the_reference_point():
    """Idleness = point index; a reference at parameter 0.5 puts points 32..47 first."""
    cfg = ObservationConfig(perimeters=1, sectors=4, idleness_scale=1.0)
    A = _circle("A", (0.0, 0.0), 2.0)
    idle = {"A": np.arange(M, dtype=float)}
    for u, first in ((np.nan, 0), (0.0, 0), (0.5, 32), (0.75 + 1e-9, 48)):
        f, _, _ = _obs(cfg, [A], [[2.0, 0.0, 0.0]], assignment=["A"], params=np.array([u]),
                       idleness=idle)  # fmt: skip
        expected = [np.arange(first + 16 * j, first + 16 * (j + 1)) % M for j in range(4)]
        assert_allclose(f[0, -4:], [e.mean() for e in expected], rtol=1e-6)
    f, _, _ = _obs(cfg, [A], [[2.0, 0.0, 0.0]], assignment=[None], idleness=idle)
    assert_array_equal(f[0, -4:], 0.0)  # no perimeter of its own


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-30, 30), st.floats(-30, 30), st.floats(0.5, 3.0)),
             min_size=1, max_size=9),
    st.tuples(st.floats(-35, 35), st.floats(-35, 35)),
    st.integers(1, 4),
)  # fmt: skip
def test_slots_are_the_nearest_perimeters_nearest_first(circles, robot, K):
    """Against a brute-force distance to every boundary point of every circle."""
    pers = [_circle(f"C{j}", (x, y), r) for j, (x, y, r) in enumerate(circles)]
    cfg = ObservationConfig(perimeters=K, sectors=1, length_scale=1.0)
    f, mask, slots = _obs(cfg, pers, [[robot[0], robot[1], 0.0]])
    geo = PerimeterGeometry(M)
    _, pts, _, _, _ = geo.update({p.name: p for p in pers})
    exact = np.linalg.norm(pts - np.array(robot), axis=2).min(axis=1)
    k = min(K, len(pers))
    want = np.sort(exact)[:k]
    got = f[0, 10 + 3 : 10 + 8 * k : 8]  # the slots' distances
    assert_allclose(got, want, atol=1e-9)
    assert mask[0].sum() == k
    assert [exact[int(n[1:])] for n in slots[0][:k]] == pytest.approx(list(want), abs=1e-9)


def test_a_merge_changes_the_masks_not_the_shapes():
    from perimctl.envs import PerimeterParallelEnv

    env = PerimeterParallelEnv("merge_demo", level="control", duration=40.0)
    obs, _ = env.reset(seed=0)
    shapes, present = set(), []
    while env.agents:
        obs, *_ = env.step({})
        o = obs[env.possible_agents[0]]
        shapes.add((o["observation"].shape, o["perimeter_mask"].shape))
        present.append(int(o["perimeter_mask"].sum()))
    assert shapes == {((10 + 8 * 4 + 8,), (4,))}
    assert present[0] == 2 and present[-1] == 1  # two regions, then the merged one


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"perimeters": 0}, r"^observation.perimeters: must be an integer in 1..1024"),
        ({"sectors": 2.5}, r"^observation.sectors: must be an integer"),
        ({"length_scale": -1.0}, r"^observation.length_scale: must be a finite number > 0"),
        ({"idleness_scale": float("nan")}, r"^observation.idleness_scale"),
    ],
)
def test_bad_settings_are_one_named_line(kw, match):
    with pytest.raises(pc.InputError, match=match):
        ObservationConfig(**kw)


def test_sectors_must_divide_the_measured_points():
    from perimctl.envs import PerimeterParallelEnv

    with pytest.raises(pc.InputError, match=r"^observation.sectors: 5 must divide the idleness "
                       r"points per perimeter \(64\)"):  # fmt: skip
        PerimeterParallelEnv("single_circle", observation=ObservationConfig(sectors=5))


def test_geometry_of_batch_refitted_perimeters_matches_their_samples():
    """Refitted perimeters are read from their refit's stack: the same as their samples."""
    w = pc.World(pc.grid_scenario(8, duration=2.0))
    for _ in range(10):  # two updates: every perimeter refitted in one batch
        s = w.step()
    pers = s.perimeters
    assert any("_refit_tables" in vars(p) for p in pers.values())
    names, pts, centre, rad, length = PerimeterGeometry(M).update(pers)
    for j, n in enumerate(names):
        calc = pers[n].calculated_samples
        p = calc[(np.arange(M) * len(calc)) // M]
        assert_allclose(pts[j], p, atol=0)
        assert_allclose(centre[j], p.mean(axis=0), rtol=1e-12)
        assert_allclose(rad[j], np.linalg.norm(p - p.mean(axis=0), axis=1).mean(), rtol=1e-12)
        closed = np.vstack([calc, calc[:1]])
        assert_allclose(length[j], np.linalg.norm(np.diff(closed, axis=0), axis=1).sum(),
                        rtol=1e-12)  # fmt: skip
