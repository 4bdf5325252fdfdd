"""SimulationResult: identical .npz round trip, exact summary keys and values, plot."""

from __future__ import annotations

import json
import zipfile

import matplotlib
import numpy as np
import pytest
from numpy.testing import assert_array_equal

import perimctl as pc
from perimctl.sim.result import _ARRAYS, _example_result

matplotlib.use("Agg")

SUMMARY_KEYS = {
    "scenario",
    "seed",
    "duration",
    "dt",
    "wall_time_s",
    "steps_per_second",
    "min_interrobot_distance",
    "robot_radius",
    "robots",
    "events",
    "coverage",
    "hazard_exposure_s",
    "hazard_exposure_m",
    "hazard_exposure_transit_s",
    "transit_time_s",
}
ROBOT_KEYS = {
    "name",
    "inputs",
    "max_abs_v",
    "max_abs_w",
    "time_to_converge",
    "rms_tracking_error",
    "final_perimeter",
    "hazard_exposure_s",
    "hazard_exposure_m",
    "hazard_exposure_transit_s",
    "transit_time_s",
    "started_inside",
    "time_leaving_s",
}


def _hand_made(T=41, dt=0.1):
    """Two robots, scripted: robot a converges at t = 1.0 s, robot b never tracks."""
    rng = np.random.default_rng(1)
    t = np.arange(T) * dt
    poses = np.zeros((T, 2, 3))
    poses[:, 0, 0] = t  # a moves along x
    poses[:, 1, 0] = 10.0 - t  # b comes towards it: closest at the end, 10 - 2*4 = 2 m
    commands = rng.uniform(-0.3, 0.3, (T, 2, 2))
    commands[7, 1, 0] = -0.45  # the largest |v| of b
    errors = np.zeros((T, 2, 3))
    errors[:, 0, 0] = np.where(t < 1.0 - 1e-9, 1.0, 0.03)  # converged from row 10
    errors[:, 0, 1] = np.where(t < 1.0 - 1e-9, 0.0, 0.04)  # |e| = 0.05 after convergence
    errors[:, 1, :2] = 0.1  # small, but b is never tracking
    assigned = np.zeros((T, 2), dtype=np.int16)
    assigned[20:, 0] = 1  # a moves to perimeter 'B' (split child) at row 20
    assigned[:, 1] = -1
    phase = np.zeros((T, 2), dtype=np.int8)
    phase[5:, 0] = 1
    n_per = np.where(t < 2.0 - 1e-9, 1, 2).astype(np.int16)
    circle = np.c_[np.cos(np.linspace(0, 6, 30)), np.sin(np.linspace(0, 6, 30))]
    snaps = (
        pc.PerimeterSnapshot(0.0, {"A": circle}, {"A": circle[::2]}),
        pc.PerimeterSnapshot(
            2.0, {"B": circle + 1, "C": circle - 1}, {"B": circle[::3] + 1, "C": circle[:5] - 1}
        ),
    )
    return pc.SimulationResult(
        scenario="hand",
        seed=7,
        dt=dt,
        robot_names=("a", "b"),
        robot_colours=("red", "C1"),
        robot_radius=0.2,
        v_max=0.5,
        w_max=np.pi / 8,
        time=t,
        poses=poses,
        commands=commands,
        references=rng.normal(size=(T, 2, 5)),
        errors=errors,
        assigned=assigned,
        perimeter_ids=("A", "B", "C"),
        phase=phase,
        phase_names=("transit", "tracking"),
        n_perimeters=n_per,
        events=(pc.EventRecord(2.0, "split", ("A",), ("B", "C")),),
        swaps=(pc.SwapRecord(3.0, "a", "B", "C"),),
        snapshots=snaps,
        wall_time=0.5,
    )


def test_save_load_round_trip_is_identical(tmp_path):
    res = _hand_made()
    path = res.save(tmp_path / "log.npz")
    back = pc.SimulationResult.load(path)
    for name in _ARRAYS:
        a, b = getattr(res, name), getattr(back, name)
        assert_array_equal(a, b)
        assert a.dtype == b.dtype
    for name in (
        "scenario",
        "seed",
        "dt",
        "robot_names",
        "robot_colours",
        "robot_radius",
        "v_max",
        "w_max",
        "perimeter_ids",
        "phase_names",
        "events",
        "swaps",
        "wall_time",
    ):
        assert getattr(res, name) == getattr(back, name), name
    assert len(back.snapshots) == 2
    for s, b in zip(res.snapshots, back.snapshots, strict=True):
        assert s.t == b.t and s.ids == b.ids
        for pid in s.ids:
            assert_array_equal(s.samples[pid], b.samples[pid])
            assert_array_equal(s.calculated[pid], b.calculated[pid])
    assert back.summary() == res.summary()


def test_saved_file_has_no_pickled_objects(tmp_path):
    path = _hand_made().save(tmp_path / "log.npz")
    with np.load(path, allow_pickle=False) as z:  # would raise on object arrays
        assert set(z.files) >= set(_ARRAYS) | {"meta", "snap_samples", "snap_calculated"}
        assert all(z[k].dtype != object for k in z.files)
    with zipfile.ZipFile(path) as zf:
        assert all(n.endswith(".npy") for n in zf.namelist())


def test_save_is_atomic_and_leaves_no_temp_files(tmp_path):
    res = _hand_made()
    res.save(tmp_path / "log.npz")
    res.save(tmp_path / "log.npz")  # overwrite in place
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.npz"]


def test_load_rejects_other_files(tmp_path):
    p = tmp_path / "x.npz"
    np.savez(p, a=np.zeros(3))
    with pytest.raises(pc.InputError, match="is not a perimctl simulation log"):
        pc.SimulationResult.load(p)


def test_summary_keys_are_exactly_the_documented_keys():
    s = _hand_made().summary()
    assert set(s) == SUMMARY_KEYS
    assert all(set(r) == ROBOT_KEYS for r in s["robots"])
    assert all(set(e) == {"t", "kind", "before", "after"} for e in s["events"])
    assert all(set(c) == {"t", "n_perimeters", "n_covered", "n_tracking"} for c in s["coverage"])
    json.dumps(s)  # JSON-serialisable as is


def test_summary_values_match_the_script():
    res = _hand_made()
    s = res.summary()
    assert s["scenario"] == "hand" and s["seed"] == 7
    assert s["duration"] == pytest.approx(4.0)
    assert s["steps_per_second"] == pytest.approx(40 / 0.5)
    assert s["min_interrobot_distance"] == pytest.approx(2.0)
    a, b = s["robots"]
    assert a["time_to_converge"] == pytest.approx(1.0)
    assert a["rms_tracking_error"] == pytest.approx(0.05)
    assert a["final_perimeter"] == "B"
    assert b["time_to_converge"] is None and b["rms_tracking_error"] is None
    assert b["final_perimeter"] is None
    assert a["inputs"] == b["inputs"] == ["v", "w"]  # no vehicle models: a unicycle's commands
    assert b["max_abs_v"] == pytest.approx(0.45)
    assert a["max_abs_w"] == pytest.approx(np.abs(res.commands[:, 0, 1]).max())
    assert s["events"] == [{"t": 2.0, "kind": "split", "before": ["A"], "after": ["B", "C"]}]
    cov = s["coverage"]
    assert [c["t"] for c in cov] == pytest.approx([0.0, 1.0, 2.0, 3.0, 4.0])
    assert [c["n_perimeters"] for c in cov] == [1, 1, 2, 2, 2]
    assert [c["n_tracking"] for c in cov] == [0, 1, 1, 1, 1]
    assert [c["n_covered"] for c in cov] == [0, 1, 1, 1, 1]


def test_interrobot_distance_matches_brute_force():
    rng = np.random.default_rng(0)
    T, R = 7, 5
    res = _hand_made()
    poses = rng.normal(size=(T, R, 3))
    from dataclasses import replace

    res = replace(
        res,
        robot_names=tuple("abcde"),
        robot_colours=("k",) * R,
        time=np.arange(T) * 0.1,
        poses=poses,
        commands=np.zeros((T, R, 2)),
        references=np.zeros((T, R, 5)),
        errors=np.zeros((T, R, 3)),
        assigned=np.zeros((T, R), np.int16),
        phase=np.zeros((T, R), np.int8),
        n_perimeters=np.ones(T, np.int16),
    )
    brute = [
        min(
            np.hypot(*(poses[k, i, :2] - poses[k, j, :2]))
            for i in range(R)
            for j in range(i + 1, R)
        )
        for k in range(T)
    ]
    np.testing.assert_allclose(res.interrobot_distance(), brute, rtol=1e-12)


def test_shape_mismatch_is_rejected():
    res = _hand_made()
    from dataclasses import replace

    with pytest.raises(ValueError, match="commands has shape"):
        replace(res, commands=np.zeros((3, 2, 2)))


def test_plot_returns_axes_with_paths_and_perimeters():
    ax = _hand_made().plot()
    assert isinstance(ax, matplotlib.axes.Axes)
    labels = [line.get_label() for line in ax.get_lines()]
    assert "a" in labels and "b" in labels
    assert any(lbl.startswith("perimeters at t = ") for lbl in labels)
    assert any("split" in t.get_text() for t in ax.texts)
    matplotlib.pyplot.close(ax.figure)


@pytest.mark.parametrize(("until", "expected"), [(None, [0.5, 1.0]), (0.6, [0.5]), (0.2, [])])
def test_mark_swaps_draws_one_diamond_per_swap_up_to_until(until, expected):
    import dataclasses

    import matplotlib.pyplot as plt

    base = _example_result()
    swaps = (pc.SwapRecord(0.5, "r", "A", "B"), pc.SwapRecord(1.0, "r", "B", "A"))
    res = dataclasses.replace(base, swaps=swaps)
    fig, ax = plt.subplots()
    res.mark_swaps(ax, until=until)
    diamonds = [ln for ln in ax.lines if ln.get_marker() == "D"]
    # each diamond sits at the robot's logged position at its swap time
    at = [np.searchsorted(res.time, t - 1e-9) for t in expected]
    got = np.array([np.r_[ln.get_xdata(), ln.get_ydata()] for ln in diamonds]).reshape(-1, 2)
    want = res.poses[at, 0, :2].reshape(-1, 2)
    np.testing.assert_allclose(got, want, atol=1e-12)
    assert [t.get_text() for t in ax.texts] == [f"swap {t:.1f} s" for t in expected]
    plt.close(fig)


def test_to_dataframe_is_the_log_row_by_row():
    res = pc.World.from_scenario(pc.load_scenario("split_demo")).run(duration=3.0)
    df = res.to_dataframe()
    T, R = res.assigned.shape
    assert len(df) == T * R
    k, r = T - 1, R - 1
    row = df.iloc[k * R + r]
    assert row["t"] == res.time[k] and row["robot"] == res.robot_names[r]
    np.testing.assert_array_equal(row[["x", "y", "theta"]].to_numpy(float), res.poses[k, r])
    np.testing.assert_array_equal(row[["v", "w"]].to_numpy(float), res.commands[k, r])
    assert row["phase"] == res.phase_names[res.phase[k, r]]
    assert row["perimeter"] == res.assigned_id(k, r)
    s = res.summary_dataframe()
    assert s["name"].tolist() == list(res.robot_names)


@pytest.mark.parametrize("cut", [0, 10, 0.5, -5])
def test_truncated_logs_raise_the_named_error(cut, tmp_path):
    path = _example_result().save(tmp_path / "log.npz")
    data = path.read_bytes()
    n = (
        cut
        if isinstance(cut, int) and cut >= 0
        else int(len(data) * cut)
        if cut > 0
        else len(data) + cut
    )
    path.write_bytes(data[:n])
    with pytest.raises(
        pc.CorruptFileError, match=r"^log '.*log\.npz': (truncated or corrupt|is not)"
    ):
        pc.SimulationResult.load(path)


def test_a_corrupt_member_raises_the_named_error(tmp_path):
    path = _example_result().save(tmp_path / "log.npz")
    data = bytearray(path.read_bytes())
    data[len(data) // 3 : len(data) // 3 + 64] = bytes(64)  # zeros inside a compressed member
    path.write_bytes(bytes(data))
    with pytest.raises(pc.CorruptFileError, match=r"truncated or corrupt"):
        pc.SimulationResult.load(path)


def _edited_log(tmp_path, **changes):
    """A saved example log with arrays or meta entries replaced (an edited file)."""
    path = _example_result().save(tmp_path / "log.npz")
    with np.load(path) as z:
        data = {k: z[k] for k in z.files}
    meta = json.loads(str(data["meta"]))
    for key, value in changes.items():
        if key.startswith("meta."):
            meta[key[5:]] = value
        else:
            data[key] = value(data[key]) if callable(value) else value
    data["meta"] = np.array(json.dumps(meta))
    np.savez(path, **data)
    return path


def _with(k, value):
    def edit(a):
        a = np.array(a, dtype=float)
        a[k] = value
        return a

    return edit


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"time": _with(1, np.nan)}, r"time: nan at step 1 \(a run's clock is finite"),
        ({"time": _with(2, -1.0)}, r"time: -1.0 at step 2 \(a run's clock"),  # goes back
        ({"time": _with(0, np.inf)}, r"time: inf at step 0"),
        ({"meta.dt": float("nan")}, r"meta\.dt: nan is not a step"),
        ({"meta.dt": -0.05}, r"meta\.dt: -0\.05 is not a step"),
        ({"meta.dt": "0.05"}, r"meta\.dt: '0\.05' is not a step"),
        ({"poses": lambda a: a[:, :, :2]}, r"poses: shape \(\d+, 1, 2\), not \(\d+, 1, 3\)"),
        ({"commands": lambda a: a[:-1]}, r"commands: shape \(\d+, 1, 2\), not"),
        ({"time": lambda a: a[:, None]}, r"time: shape \(\d+, 1\) of float64, not a 1-D clock"),
    ],
)
def test_a_log_whose_clock_step_or_shapes_no_run_writes_is_refused(tmp_path, changes, message):
    # a NaN in the clock was a traceback in perimctl mcap (its stamps), a NaN or negative
    # step an accepted log (and a recording from it)
    path = _edited_log(tmp_path, **changes)
    with pytest.raises(pc.CorruptFileError, match=rf"^log '.*log\.npz': {message}"):
        pc.SimulationResult.load(path)
