"""Ctrl-C at several moments of ``perimctl simulate``: exit 130, one line, no half result set.

Each test starts the command in a subprocess, waits until it reaches the moment under
test (start-up: right away, while the package is still importing; simulating and
writing: a marker line the child prints from a wrapped stage) and sends SIGINT.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from perimctl.cli import main

pytestmark = pytest.mark.skipif(os.name != "posix", reason="sends SIGINT to a child process")

SCENE = textwrap.dedent(
    """\
    # Interrupt test scene.
    [simulation]
    duration = 2.0

    [[robots]]
    pose = [4.0, 0.0, 1.5707963267948966]

    [[perimeters]]
    shape = { kind = "circle", radius = 2.0, n = 40 }
    """
)

#: The child: ``perimctl simulate`` through main(), with the stage ``WHERE`` announced on
#: stdout and then held (sleep) so that the signal arrives inside it.
CHILD = textwrap.dedent(
    """\
    import sys, time
    import perimctl.sim._cli as cli
    import perimctl.sim.world as world
    from perimctl.cli import main

    where = sys.argv[1]

    def hold():
        print("MARK", flush=True)
        time.sleep(60)

    if where == "simulating":
        run = world.World.run
        def slow_run(self, *a, **k):
            hold()
            return run(self, *a, **k)
        world.World.run = slow_run
    elif where == "writing":
        write = cli._write_result_set
        def slow_write(result, folder):
            result.save(folder / "log.npz")  # a new log is already in the staging folder
            hold()
            return write(result, folder)
        cli._write_result_set = slow_write
    sys.exit(main(["simulate", *sys.argv[2:]]))
    """
)


def _env() -> dict[str, str]:
    root = str(Path(__file__).resolve().parents[1])
    return {**os.environ, "PYTHONPATH": root, "MPLBACKEND": "Agg"}


def _run_until(cmd: list[str], *, marker: bool, cwd: Path) -> subprocess.CompletedProcess:
    proc = subprocess.Popen(
        cmd, cwd=cwd, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    if marker:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        assert line.strip() == "MARK", (line, proc.stderr.read() if proc.stderr else "")
    else:
        time.sleep(0.3)  # the package takes far longer than this to import
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(SCENE)
    return path


def test_interrupt_during_start_up_is_one_line_and_exit_130(scene, tmp_path):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "perimctl", "simulate", str(scene), "--out", str(out)]
    res = _run_until(cmd, marker=False, cwd=tmp_path)
    assert res.returncode == 130, res.stderr
    # the start-up guard's line while the package imports; main's, naming the command,
    # once the lazily importing package has already reached it
    assert res.stderr.strip().splitlines() in (["perimctl: interrupted"],
                                                ["perimctl simulate: interrupted"])  # fmt: skip
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.toml"]


@pytest.mark.parametrize("where", ["simulating", "writing"])
def test_interrupt_keeps_the_previous_complete_set(where, scene, tmp_path):
    out = tmp_path / "run"
    assert main(["simulate", str(scene), "--out", str(out)]) == 0  # the previous run
    before = _snapshot(out)
    assert sorted(before) == ["log.npz", "summary.json", "trajectory.png"]

    cmd = [sys.executable, "-c", CHILD, where, str(scene), "--out", str(out), "--seed", "7"]
    res = _run_until(cmd, marker=True, cwd=tmp_path)
    assert res.returncode == 130, res.stderr
    assert res.stderr.strip().splitlines() == ["perimctl simulate: interrupted"]
    assert _snapshot(out) == before  # the previous set, byte for byte
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "scene.toml"]  # no staging


def test_interrupt_while_writing_a_fresh_folder_leaves_nothing(scene, tmp_path):
    out = tmp_path / "new" / "run"
    cmd = [sys.executable, "-c", CHILD, "writing", str(scene), "--out", str(out)]
    res = _run_until(cmd, marker=True, cwd=tmp_path)
    assert res.returncode == 130, res.stderr
    assert res.stderr.strip().splitlines() == ["perimctl simulate: interrupted"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.toml"]  # parents removed too
