"""MCAP recordings: written by ``simulate --mcap`` and ``perimctl mcap``, read back with the
``mcap`` reader and compared with the result object."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("mcap")

import perimctl as pc
from perimctl.cli import main
from perimctl.recording import CHANNELS, read_mcap, write_mcap


@pytest.fixture(scope="module")
def merge_run():
    """A short run with a merge event (two perimeters, two robots)."""
    return pc.World.from_scenario(pc.load_scenario("merge_demo")).run(duration=12.0)


def _check_against(rec, res, t0=0.0):
    assert rec.robot_names == res.robot_names
    np.testing.assert_allclose(rec.time, t0 + res.time, atol=1e-9)
    np.testing.assert_allclose(rec.poses[..., :2], res.poses[..., :2], atol=1e-12)
    dth = np.angle(np.exp(1j * (rec.poses[..., 2] - res.poses[..., 2])))
    np.testing.assert_allclose(dth, 0.0, atol=1e-9)
    np.testing.assert_allclose(rec.commands, res.commands, atol=1e-12, equal_nan=True)
    np.testing.assert_allclose(rec.errors, res.errors, atol=1e-12, equal_nan=True)
    phase = np.array(res.phase_names, dtype=object)[res.phase]
    assert (rec.phases == phase).all()
    ids = np.array([*res.perimeter_ids, ""], dtype=object)[res.assigned]
    assert (rec.assigned == ids).all()
    # the perimeters of every snapshot, at its time
    assert len(rec.perimeters) == len(res.snapshots)
    for snap in res.snapshots:
        got = rec.perimeters[round(t0 + snap.t, 9)]
        assert sorted(got) == sorted(snap.calculated)
        for pid, c in snap.calculated.items():
            np.testing.assert_allclose(got[pid], c, atol=1e-12)
    kinds = [m.split(":")[0] for _, m in rec.events]
    assert kinds.count("merge") == sum(e.kind == "merge" for e in res.events)
    assert kinds.count("swap") == len(res.swaps)


def test_round_trip(tmp_path, merge_run):
    res = merge_run
    assert any(e.kind == "merge" for e in res.events)  # the run exercises events
    rec = read_mcap(write_mcap(tmp_path / "run.mcap", res))
    _check_against(rec, res)
    assert rec.metadata["scenario"] == "merge_demo"
    want = {p.format(robot=n): s for p, s in CHANNELS.items() for n in res.robot_names}
    assert rec.schemas == want
    assert rec.schemas["/perimeters"] == "foxglove.SceneUpdate"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]  # no temp left


def test_segments_of_a_bridge_run(tmp_path, merge_run):
    """Segments are offset by their start times, extra lines land on /events."""
    rec = read_mcap(
        write_mcap(tmp_path / "b.mcap", [(5.0, merge_run)], messages=[(6.5, "robot x: stale")])
    )
    _check_against(rec, merge_run, t0=5.0)
    assert (6.5, "robot x: stale") in [(round(t, 9), m) for t, m in rec.events]


def test_simulate_and_convert_cli(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "single_circle", "--duration", "3", "--out", str(out),
                 "--mcap", str(tmp_path / "sim.mcap")]) == 0  # fmt: skip
    res = pc.SimulationResult.load(out / "log.npz")
    _check_against(read_mcap(tmp_path / "sim.mcap"), res)
    assert main(["mcap", str(out / "log.npz"), str(tmp_path / "conv.mcap")]) == 0
    a, b = read_mcap(tmp_path / "sim.mcap"), read_mcap(tmp_path / "conv.mcap")
    np.testing.assert_array_equal(a.poses, b.poses)
    assert json.loads(b.metadata["robot_names"]) == ["red"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["mcap", "nothere.npz", "{tmp}/x.mcap"], "cannot read"),
        (["mcap", "{tmp}/log.npz", "{tmp}/x.txt"], "must end with .mcap"),
        (["simulate", "single_circle", "--mcap", "{tmp}/no/dir/x.mcap"], "does not exist"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(tmp_path, capsys, argv, message):
    pc.World.from_scenario(
        pc.load_scenario("single_circle")
    ).run(duration=0.5).save(tmp_path / "log.npz")
    code = main([a.format(tmp=tmp_path) for a in argv])
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "no").exists()
