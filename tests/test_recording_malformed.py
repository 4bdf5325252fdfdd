"""Malformed input to the MCAP recordings: ``perimctl mcap`` and ``simulate --mcap``.

Every case is refused in one line naming the argument, option or file and array, with
exit code 2, before any work: no recording, no ``--out`` folder, no temporary file.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mcap")

from perimctl.cli import main
from perimctl.errors import InputError
from perimctl.recording import write_mcap
from perimctl.sim.result import SimulationResult, _example_result


def _files(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def _refused(argv: list[str], tmp_path: Path, capsys, name: str) -> str:
    """Run ``perimctl ARGV``; assert exit 2, one stderr line naming ``name``, nothing
    written into ``tmp_path``; the line."""
    before = _files(tmp_path)
    code = main([a.format(tmp=tmp_path) for a in argv])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert name in err, err
    assert _files(tmp_path) == before
    return err


@pytest.fixture
def log(tmp_path: Path) -> Path:
    """A valid simulation log, and a folder named like a recording beside it."""
    path = tmp_path / "log.npz"
    _example_result().save(path)
    (tmp_path / "folder.mcap").mkdir()
    return path


TARGETS = [
    ("{tmp}/folder.mcap", "OUT: '"),  # a folder
    ("{tmp}/log.npz/x.mcap", "lies under the file"),  # under a file
]


@pytest.mark.parametrize(("target", "message"), TARGETS, ids=[t[0] for t in TARGETS])
def test_bad_mcap_target(target, message, log, tmp_path, capsys):
    err = _refused(["mcap", str(log), target], tmp_path, capsys, "OUT:")
    assert message in err


@pytest.mark.skipif(not Path("/sys").is_dir(), reason="needs /sys")
def test_mcap_into_an_unwritable_folder(log, tmp_path, capsys):
    """``/sys`` refuses new files even to root (where a read-only mode would not)."""
    try:
        Path("/sys/.perimctl-probe").touch()
    except OSError:
        pass
    else:  # pragma: no cover - a writable /sys
        Path("/sys/.perimctl-probe").unlink()
        pytest.skip("/sys is writable here")
    err = _refused(["mcap", str(log), "/sys/run.mcap"], tmp_path, capsys, "OUT:")
    assert "cannot write into '/sys'" in err


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root writes anywhere")
def test_mcap_into_a_read_only_folder(log, tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        err = _refused(["mcap", str(log), f"{ro}/run.mcap"], tmp_path, capsys, "OUT:")
    finally:
        ro.chmod(0o755)
    assert "permission denied" in err


def _corrupt(res: SimulationResult, key: str, value: float) -> SimulationResult:
    a = np.array(getattr(res, key), dtype=float)
    a[1, 0, 0] = value
    return dataclasses.replace(res, **{key: a})


CORRUPT = [("poses", np.nan), ("poses", np.inf), ("commands", np.nan), ("commands", -np.inf)]


@pytest.mark.parametrize(("key", "value"), CORRUPT, ids=[f"{k} {v}" for k, v in CORRUPT])
def test_log_with_non_finite_values(key, value, tmp_path, capsys):
    path = tmp_path / "bad.npz"
    _corrupt(_example_result(), key, value).save(path)
    err = _refused(["mcap", str(path), "{tmp}/out.mcap"], tmp_path, capsys, f"'{path}'")
    assert f"{key}: {value!r}" in err and "step 1 of robot 'r'" in err, err


@pytest.mark.parametrize(("key", "value"), CORRUPT, ids=[f"{k} {v}" for k, v in CORRUPT])
def test_write_mcap_refuses_what_json_cannot_hold(key, value, tmp_path):
    with pytest.raises(InputError, match=f"recording: {key}: "):
        write_mcap(tmp_path / "out.mcap", _corrupt(_example_result(), key, value))
    assert _files(tmp_path) == []


SIMULATE = [
    ("{tmp}/folder.mcap", "is a folder"),
    ("{tmp}/log.npz/x.mcap", "lies under the file"),
    ("{tmp}/run/x.mcap", "lies in the result folder"),  # into --out (made below)
]


@pytest.mark.parametrize(("target", "message"), SIMULATE, ids=[t[1] for t in SIMULATE])
def test_simulate_checks_the_mcap_target_first(target, message, log, tmp_path, capsys):
    (tmp_path / "run").mkdir()  # (an empty --out folder is a valid result folder)
    argv = ["simulate", "single_circle", "--duration", "2", "--out", "{tmp}/run",
            "--mcap", target]  # fmt: skip
    err = _refused(argv, tmp_path, capsys, "--mcap:")
    assert message in err
    assert _files(tmp_path / "run") == []  # no result set: the run never started


def test_simulate_without_out_checks_the_mcap_target_first(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "folder.mcap").mkdir()
    _refused(["simulate", "single_circle", "--mcap", "folder.mcap"], tmp_path, capsys, "--mcap:")
    assert not (tmp_path / "runs").exists()


def test_log_with_a_broken_clock_or_step(tmp_path, capsys):
    # a NaN in the log's clock was a traceback (the message stamps), a NaN step an
    # accepted log: the log's reader refuses both, for every command that reads logs
    import json

    good = _example_result().save(tmp_path / "good.npz")
    with np.load(good) as z:
        data = {k: z[k] for k in z.files}
    t = np.array(data["time"], dtype=float)
    t[2] = np.nan
    np.savez(tmp_path / "clock.npz", **{**data, "time": t})
    meta = json.loads(str(data["meta"]))
    np.savez(tmp_path / "step.npz", **{**data, "meta": np.array(json.dumps({**meta, "dt": -1.0}))})
    good.unlink()
    err = _refused(["mcap", "{tmp}/clock.npz", "{tmp}/out.mcap"], tmp_path, capsys, "clock.npz")
    assert "time: nan at step 2 (a run's clock is finite and never goes back)" in err, err
    err = _refused(["mcap", "{tmp}/step.npz", "{tmp}/out.mcap"], tmp_path, capsys, "step.npz")
    assert "meta.dt: -1.0 is not a step" in err, err
