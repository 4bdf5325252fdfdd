"""Observations of the learning environments: layout, nearest slots, sectors, masks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

import perimctl as pc
from perimctl.envs import ObservationConfig, feature_names
from perimctl.envs.observation import PerimeterGeometry, idleness_rows, observe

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
    """Against a brute-force distance to every boundary point of every circle.

    The circles of a scene are disjoint (a world merges overlapping perimeters and refuses
    nested ones), so a drawn circle that meets an earlier one is dropped.
    """
    kept: list[tuple[float, float, float]] = []
    for x, y, r in circles:
        if all(math.hypot(x - a, y - b) > r + c + 0.1 for a, b, c in kept):
            kept.append((x, y, r))
    pers = [_circle(f"C{j}", (x, y), r) for j, (x, y, r) in enumerate(kept)]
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
    w = pc.World.from_scenario(pc.grid_scenario(8, duration=2.0))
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


def _reference(cfg, pers, poses, phase, params, assignment, idleness, M=M):
    """The features of the module docstring by plain loops (every candidate measured)."""
    geo = PerimeterGeometry(M)
    names, pts, centre, rad, length = geo.update({p.name: p for p in pers})
    P, K, S = len(names), cfg.perimeters, cfg.sectors
    Ls, Is = cfg.length_scale, cfg.idleness_scale
    own = [names.index(a) if a in names else -1 for a in assignment]
    counts = [float(own.count(j)) for j in range(P)]
    idle = [list(map(float, idleness[n])) for n in names]
    means = []
    for j in range(P):
        acc = 0.0
        for v in idle[j]:
            acc += v
        means.append(acc / M)
    out = np.zeros((len(poses), cfg.size), dtype=np.float32)
    slots = []
    for r, (x, y, th) in enumerate(poses):
        row = [x / Ls, y / Ls, math.cos(th), math.sin(th), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        row[4 + min(max(int(phase[r]), 0), 2)] = 1.0
        keys = [(math.sqrt((x - centre[j, 0]) ** 2 + (y - centre[j, 1]) ** 2) - rad[j], j)
                for j in range(P)]  # fmt: skip
        cand = [j for _, j in sorted(keys)[: min(P, 2 * K)]]
        near = []
        for j in cand:
            best, bm = math.inf, 0
            for m in range(M):
                dx, dy = pts[j, m, 0] - x, pts[j, m, 1] - y
                if dx * dx + dy * dy < best:
                    best, bm = dx * dx + dy * dy, m
            near.append((math.sqrt(best), j, pts[j, bm, 0] - x, pts[j, bm, 1] - y))
        near.sort()
        for d, j, vx, vy in near[:K]:
            row += [1.0, vx / Ls, vy / Ls, d / Ls, length[j] / Ls, counts[j], means[j] / Is,
                    1.0 if j == own[r] else 0.0]  # fmt: skip
        row += [0.0] * (10 + 8 * K - len(row))
        sectors = [0.0] * S
        if own[r] >= 0:
            u = params[r]
            shift = 0 if not math.isfinite(u) else math.floor((u % 1.0) * M) % M
            per = M // S
            for s in range(S):
                acc = 0.0
                for m in range(per):
                    acc += idle[own[r]][(shift + s * per + m) % M]
                sectors[s] = acc / per / Is
        out[r] = row + sectors
        slots.append([names[j] for _, j, _, _ in near[:K]] + [None] * (K - len(near[:K])))
    return out, slots


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-8, 8), st.floats(-8, 8), st.floats(0.5, 3.0),
                       st.floats(0.0, 0.6)), min_size=1, max_size=14),
    st.lists(st.tuples(st.floats(-15, 15), st.floats(-15, 15), st.floats(-4, 4),
                       st.integers(0, 2), st.floats(0, 3)), min_size=1, max_size=6),
    st.integers(1, 4),
    st.sampled_from([1, 2, 4, 8, 16]),
    st.integers(0, 2**31 - 1),
)  # fmt: skip
def test_features_equal_measuring_every_candidate_bit_for_bit(pers, robots, K, S, seed):
    """Against plain loops that measure all ``2 K`` candidates exactly (the kernel skips
    those that cannot be among the ``K`` nearest): every feature and slot, bit for bit."""
    rng = np.random.default_rng(seed)
    shapes = []
    for j, (x, y, r, wobble) in enumerate(pers):  # lobed rings: largest radius > mean
        t = np.linspace(0.0, 2 * np.pi, 48, endpoint=False)
        rr = r * (1.0 + wobble * np.cos(3 * t + j))
        shapes.append(pc.Perimeter(np.column_stack([x + rr * np.cos(t), y + rr * np.sin(t)]),
                                   name=f"C{j}", degree=5))  # fmt: skip
    poses = np.array([[x, y, th] for x, y, th, _, _ in robots])
    for i in range(0, len(poses), 2):  # every other robot next to a lobe of a perimeter
        p = shapes[int(rng.integers(len(shapes)))].samples
        poses[i, :2] = p[int(rng.integers(len(p)))] * (1.0 + rng.uniform(0.0, 0.3))
    phase = np.array([ph for *_, ph, _ in robots], dtype=np.int8)
    names = [p.name for p in shapes]
    assignment = [names[int(rng.integers(len(names)))] if rng.random() < 0.7 else None
                  for _ in robots]  # fmt: skip
    params = np.array([u for *_, u in robots])
    params[rng.random(len(robots)) < 0.3] = np.nan
    idleness = {n: rng.uniform(0.0, 90.0, M) for n in names}
    cfg = ObservationConfig(perimeters=K, sectors=S, length_scale=2.5, idleness_scale=30.0)
    f, mask, slots = observe(
        cfg, PerimeterGeometry(M), poses=poses, phase=phase, errors=np.full((len(poses), 3), 0.1),
        params=params, assignment=assignment, perimeters={p.name: p for p in shapes},
        idleness=idleness,
    )  # fmt: skip
    want, want_slots = _reference(cfg, shapes, poses, phase, params, assignment, idleness)
    want[:, 7:10] = 0.1
    assert f.tobytes() == want.tobytes()
    assert slots == want_slots
    assert_array_equal(mask, [[s is not None for s in row] for row in want_slots])


def test_a_ranking_hint_changes_nothing():
    """The kernel starts each robot's ranking from the last one: any hint (stale, out of
    range, repeated) gives the features of none."""
    rng = np.random.default_rng(1)
    pers = {f"C{j}": _circle(f"C{j}", tuple(rng.uniform(-20, 20, 2)), 1.5) for j in range(12)}
    poses = np.column_stack([rng.uniform(-20, 20, (9, 2)), rng.uniform(-3, 3, 9)])
    kw = dict(poses=poses, phase=np.full(9, 2, np.int8), errors=np.zeros((9, 3)),
              params=rng.uniform(0, 1, 9), assignment=["C1", "C4", None] * 3, perimeters=pers,
              idleness={n: rng.uniform(0, 50, M) for n in pers})  # fmt: skip
    cfg = ObservationConfig(perimeters=3, sectors=4)
    f0, m0, s0 = observe(cfg, PerimeterGeometry(M), **kw)
    geo = PerimeterGeometry(M)
    for hint in (rng.integers(-3, 15, (9, 6)), np.zeros((9, 6), np.int64), None):
        if hint is not None:
            geo.hint(9, 6)[:] = hint
        f, m, s = observe(cfg, geo, **kw)  # None: the previous call's ranking
        assert f.tobytes() == f0.tobytes() and s == s0
        assert_array_equal(m, m0)


def test_idleness_rows_follow_the_names_and_the_flat_values_the_mapping():
    a, b = np.arange(4.0), np.arange(4.0, 8.0)
    rows, flat = idleness_rows({"A": a, "B": b}, ["A", "B"], 4)
    assert_array_equal(rows, [a, b]) and flat.tolist() == [*a, *b]
    rows, flat = idleness_rows({"B": b, "A": a}, ["A", "B", "C"], 4)  # another order, one missing
    assert_array_equal(rows, [a, b, np.zeros(4)])
    assert flat.tolist() == [*b, *a]
