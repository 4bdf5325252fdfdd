"""Boundary idleness (perimctl.sim.idleness) against hand-computed cases."""

from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import perimctl as pc
from perimctl._kernels.idleness import seen_points
from perimctl.errors import InputError
from perimctl.sim.idleness import IdlenessConfig, IdlenessTracker

R_C, V, FOV, DT = 2.0, 0.5, 1.0, 0.05
LAP = 2 * np.pi * R_C / V
DWELL = 2 * (2 * np.arcsin(FOV / (2 * R_C))) * R_C / V  # the arc within FOV of the robot


def _circle(name="C", center=(0.0, 0.0), radius=R_C):
    return pc.Perimeter(pc.circle(n=60, radius=radius, center=center), name=name, degree=5)


def _run_robots(n_robots, duration, pers=None, points=120):
    per = _circle()
    pers = {"C": per} if pers is None else pers
    tr = IdlenessTracker(IdlenessConfig(points=points), fov_radius=FOV, t0=0.0, perimeters=pers)
    offs = 2 * np.pi * np.arange(n_robots) / n_robots
    for t in np.arange(DT, duration + DT / 2, DT):
        a = V / R_C * t + offs
        tr.observe(t, np.c_[R_C * np.cos(a), R_C * np.sin(a)], pers)
    return tr.log(duration)


@pytest.mark.parametrize("n_robots", [1, 2, 3])
def test_worst_idleness_is_the_gap_minus_the_dwell(n_robots):
    log = _run_robots(n_robots, 3 * LAP)
    expected = LAP / n_robots - DWELL
    worst = log.worst_since(LAP)["C"]  # steady state (every point seen once)
    assert abs(worst - expected) <= 2 * DT
    assert log.perimeter_seen[0] == 1.0


def test_mean_idleness_of_one_robot():
    # each point: 0 during the dwell, then rising to LAP - DWELL: mean (LAP - DWELL)^2 / (2 LAP)
    log = _run_robots(1, 3 * LAP)
    sel = (log.time >= LAP) & (log.time <= 3 * LAP)
    t, m = log.time[sel], log.mean[sel, 0]
    got = np.trapezoid(m, t) / (t[-1] - t[0])
    assert got == pytest.approx((LAP - DWELL) ** 2 / (2 * LAP), abs=2 * DT)


def test_never_seen_perimeter_has_its_lifetime():
    pers = {"C": _circle(), "far": _circle("far", center=(50.0, 0.0))}
    log = _run_robots(1, 20.0, pers=pers, points=32)
    j = log.perimeter_ids.index("far")
    assert log.perimeter_worst[j] == pytest.approx(20.0, abs=1e-9)
    assert log.perimeter_seen[j] == 0.0
    assert log.perimeter_mean[j] == pytest.approx(10.0, abs=DT)  # t - 0 averaged over 0..20
    assert log.run_worst == pytest.approx(20.0, abs=1e-9)
    s = log.summary()
    assert [p["name"] for p in s["perimeters"]] == ["C", "far"]
    assert set(s["perimeters"][0]) == {"name", "length", "mean_idleness", "worst_idleness",
                                       "seen_fraction", "never_seen_points"}  # fmt: skip
    assert s["perimeters"][0]["length"] == pytest.approx(2 * np.pi * R_C, rel=1e-6)
    # never seen is explicit: no worst idleness (not the lifetime), the points counted
    c, far = s["perimeters"]
    assert far["worst_idleness"] is None and far["never_seen_points"] == 32
    assert far["seen_fraction"] == 0.0 and far["mean_idleness"] == pytest.approx(10.0, abs=DT)
    n_c = round((1 - log.perimeter_seen[0]) * 32)  # 20 s: most of a 25 s lap
    assert 0 < n_c < 32 and c["never_seen_points"] == n_c and c["worst_idleness"] is None
    assert s["worst_idleness"] is None and s["never_seen_points"] == 32 + n_c
    assert s["mean_idleness"] == pytest.approx(log.run_mean)
    df = log.to_dataframe()
    assert df["never_seen_points"].tolist() == [n_c, 32]
    assert df["worst_idleness"].tolist() == pytest.approx(log.perimeter_worst.tolist())


def test_series_seen_fraction_is_the_share_ever_seen():
    """Before a point is seen the series' seen_fraction is 0 (not the 1.0 of points idle for
    less than the window: that is fresh_fraction); it grows as the robot sweeps the circle."""
    log = _run_robots(1, 2 * LAP, points=64)
    series = log.summary()["idleness"]["series"]
    k = np.searchsorted(log.time, [e["t"] for e in series])
    first, last = series[0], series[-1]
    assert 0 < first["seen_fraction"] < 0.2 and first["fresh_fraction"] == 1.0
    assert first["worst_idleness"] is None  # a point never seen yet
    assert last["seen_fraction"] == 1.0 and last["worst_idleness"] == log.worst[k[-1], 0]
    ever = [e["seen_fraction"] for e in series]
    assert ever == sorted(ever)
    np.testing.assert_allclose(ever, log.seen_ever[k, 0])
    np.testing.assert_allclose([e["fresh_fraction"] for e in series], log.seen[k, 0])


def test_merged_perimeter_inherits_the_last_seen_times():
    a, b = _circle("A", (-3.0, 0.0), 1.0), _circle("B", (3.0, 0.0), 1.0)
    tr = IdlenessTracker(IdlenessConfig(points=16), fov_radius=1.5, t0=0.0,
                         perimeters={"A": a, "B": b})  # fmt: skip
    tr.observe(1.0, np.array([[-3.0, 0.0]]), {"A": a, "B": b})  # A all seen at t = 1, B never
    ab = pc.Perimeter(pc.ellipse(n=80, a=4.2, b=1.0), name="AB", degree=5)
    ev = SimpleNamespace(kind="merge", before=("A", "B"), after=("AB",))
    tr.observe(5.0, np.array([[100.0, 0.0]]), {"AB": ab}, [ev])
    log = tr.log(5.0)
    j = log.perimeter_ids.index("AB")
    prof = log.profiles[-1, j]
    x = ab.calculated_samples[(np.arange(16) * ab.n_calculated) // 16, 0]
    np.testing.assert_allclose(prof[x < -2.5], 4.0)  # seen at 1 (A's side): idle 4 s
    np.testing.assert_allclose(prof[x > 2.5], 5.0)  # B's side: never seen since t = 0
    assert log.gone[log.perimeter_ids.index("A")] == 5.0


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(0, 30), m=st.integers(0, 200),
       radius=st.floats(0.1, 5.0))  # fmt: skip
def test_kernel_equals_brute_force(seed, n, m, radius):
    rng = np.random.default_rng(seed)
    robots = rng.uniform(-20, 20, (n, 2))
    pts = rng.uniform(-25, 25, (m, 2))
    got = seen_points(pts, robots, radius)
    if n == 0:
        assert not got.any()
        return
    d = np.hypot(pts[:, None, 0] - robots[None, :, 0], pts[:, None, 1] - robots[None, :, 1])
    np.testing.assert_array_equal(got, (d <= radius).any(axis=1))


def test_world_result_summary_and_round_trip(tmp_path):
    sc = pc.load_scenario("single_circle").with_overrides(duration=8.0)
    res = pc.World.from_scenario(sc).run()
    log = res.idleness
    assert log is not None and log.perimeter_ids == res.perimeter_ids
    np.testing.assert_allclose(np.diff(log.time), 1.0, atol=1e-9)  # once a second (default)
    s = res.summary()
    assert {"perimeters", "mean_idleness", "worst_idleness", "never_seen_points",
            "idleness"} <= set(s)  # fmt: skip
    assert log.perimeter_worst[0] <= 8.0 + 1e-9
    back = pc.SimulationResult.load(res.save(tmp_path / "log.npz"))
    assert back.idleness is not None
    assert back.summary()["perimeters"] == s["perimeters"]
    assert back.summary()["idleness"] == s["idleness"]
    np.testing.assert_array_equal(back.idleness.seen_ever, log.seen_ever)
    np.testing.assert_array_equal(back.idleness.profiles, log.profiles)
    ax = log.plot()
    assert ax.images and ax.images[0].get_array().shape == log.profiles[:, 0].shape
    w = pc.World.from_scenario(sc)
    off = pc.World(w.perimeters, w.team, idleness=None).run(duration=1.0)
    assert off.idleness is None and "perimeters" not in off.summary()


def test_bad_settings():
    with pytest.raises(InputError, match=r"idleness\.window"):
        IdlenessConfig(window=0.0)
    sc = pc.load_scenario("single_circle")
    w = pc.World.from_scenario(sc)
    with pytest.raises(InputError, match=r"idleness\.interval"):
        pc.World(w.perimeters, w.team, idleness=IdlenessConfig(interval=0.07))
    with pytest.raises(InputError, match="idleness: must be"):
        pc.World(w.perimeters, w.team, idleness="yes")


def test_points_of_one_batched_refit_equal_each_perimeters_points():
    """The refits of one update get their boundary points from the stacked calculated
    samples in one indexing: the same points as one perimeter at a time."""
    from perimctl.perimeter.refit import _refit_many
    from perimctl.sim.idleness import IdlenessConfig, IdlenessTracker, _points_of

    pers = [pc.Perimeter(pc.star(n=30, center=(5.0 * i, 0.0)), name=f"P{i}") for i in range(3)]
    moved, _ = _refit_many(pers, [p.samples * 1.01 for p in pers], None)
    assert all("_refit_tables" in q.__dict__ for q in moved)
    cfg = IdlenessConfig(points=37)
    tr = IdlenessTracker(cfg, fov_radius=0.5, t0=0.0, perimeters={p.name: p for p in pers})
    tr.observe(1.0, np.array([[0.0, 0.0]]), {p.name: p for p in moved})
    for q in moved:
        np.testing.assert_array_equal(tr._pts[q.name], _points_of(q, 37))
        assert tr.bounds[q.name].obj is q
