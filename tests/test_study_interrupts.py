"""Ctrl-C at every moment of ``perimctl study`` on a local Dask cluster.

The command runs in a subprocess of its own session and gets SIGINT the way a terminal
sends it, to the whole process group (so the worker processes get it too), at a moment
found from the file system:

* ``start-up``: the scheduler's folder is in the Dask scratch space (the cluster is
  starting), the study folder is not made yet;
* ``running``: the study folder is made (the cluster answered, the batches are sent),
  no batch has finished;
* ``gathering``: a batch's part is written, not every one;
* ``closing``: every part is written, the table is not (the cluster is shutting down).

Each time: exit code 130, exactly ``perimctl study: interrupted`` on stderr (no
"Exception ignored", no scheduler or worker log, no line from a worker), no table, no
process left of the group, and a rerun in the same folder ends the study with every run
in the table exactly once, the runs found done not run again.

The in-process parts (:class:`~perimctl.study._dask.StopOnInterrupt`, the workers'
preload, the progress line) are tested directly at the end.
"""

from __future__ import annotations

import gc
import io
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from perimctl.study import _dask as dask_driver
from perimctl.study import load_study, run_study, runner

posix = pytest.mark.skipif(os.name != "posix", reason="sends SIGINT to a process group")

N_RUNS = 4
STUDY = textwrap.dedent(
    f"""\
    # Interrupt test study: short runs, one per task.
    scenarios = ["single_circle"]
    seeds = {N_RUNS}
    duration = 2.0
    metrics = ["n_robots", "max_v_ratio"]
    """
)
INTERRUPTED = "perimctl study: interrupted\n"


def _scheduler_started(tmp: Path, out: Path) -> bool:
    return any((tmp / "dask-scratch-space").glob("scheduler-*"))


def _sent(tmp: Path, out: Path) -> bool:
    return (out / "study.json").is_file()


def _parts(out: Path) -> list[Path]:
    return sorted((out / "parts").glob("part-*.parquet"))


def _one_part(tmp: Path, out: Path) -> bool:
    return len(_parts(out)) >= 1


def _every_part(tmp: Path, out: Path) -> bool:
    return len(_parts(out)) == N_RUNS


#: moment -> (when to send SIGINT, what must not have happened yet when it is sent)
MOMENTS = {
    "start-up": (_scheduler_started, lambda tmp, out: out.exists()),
    "running": (_sent, lambda tmp, out: bool(_parts(out))),
    "gathering": (_one_part, lambda tmp, out: False),
    "closing": (_every_part, lambda tmp, out: (out / "results.parquet").exists()),
}


def _command(launcher: str) -> list[str]:
    if launcher == "module":
        return [sys.executable, "-m", "perimctl"]
    script = Path(sys.executable).with_name("perimctl")
    if not script.is_file():
        pytest.skip("no perimctl console script beside the interpreter")
    return [str(script)]


def _group_alive(pgid: int) -> list[str]:
    """The live (not zombie) processes of the process group ``pgid``."""
    alive = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            alive.append(stat.parent.name)
    return alive


def _interrupt(cmd: list[str], tmp: Path, out: Path, moment: str) -> tuple[int, str, str]:
    when, too_late = MOMENTS[moment]
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1]),
           "MPLBACKEND": "Agg", "TMPDIR": str(tmp)}  # fmt: skip
    proc = subprocess.Popen(
        cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 240
        while not when(tmp, out):
            assert proc.poll() is None, f"ended before {moment}: {proc.communicate()}"
            assert time.monotonic() < deadline, f"{moment} never came"
            time.sleep(0.005)
        late = too_late(tmp, out)
        os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole group
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:  # pragma: no cover - only when an assertion failed
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert not late, f"SIGINT came after {moment}"
    if Path("/proc").is_dir():
        deadline = time.monotonic() + 10
        while _group_alive(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert _group_alive(proc.pid) == [], "processes of the study outlived it"
    return proc.returncode, stdout, stderr


@posix
@pytest.mark.parametrize(
    ("moment", "launcher", "workers"),
    [
        ("start-up", "module", 1),
        ("running", "module", 1),
        ("gathering", "module", 1),
        ("closing", "module", 1),
        # again, from the console script (its workers import the script as their main
        # module, perimctl with it) and with two workers: the moment the workers are busy
        # (each run costs seconds of start-up on two cores)
        pytest.param("running", "script", 2, marks=pytest.mark.slow),
    ],
)  # fmt: skip
def test_ctrl_c_is_one_line_exit_130_and_the_study_resumes(moment, launcher, workers, tmp_path):
    study = tmp_path / "study.toml"
    study.write_text(STUDY)
    out, tmp = tmp_path / "out", tmp_path / "tmp"
    tmp.mkdir()
    cmd = [*_command(launcher), "study", str(study), "--out", str(out), "--workers",
           str(workers), "--batch-size", "1"]  # fmt: skip
    code, stdout, stderr = _interrupt(cmd, tmp, out, moment)

    assert (code, stderr, stdout) == (130, INTERRUPTED, "")
    assert not (out / "results.parquet").exists()
    written = [row for p in _parts(out) for row in pd.read_parquet(p)["run"]]
    if moment == "start-up":
        assert not out.exists()
    if moment == "closing":
        assert sorted(written) == list(range(N_RUNS))

    again = run_study(load_study(study), out, workers=0, progress=None)
    assert (again.resumed, again.ran, again.failed) == (len(written), N_RUNS - len(written), 0)
    table = pd.read_parquet(out / "results.parquet")
    assert table["run"].tolist() == list(range(N_RUNS))
    assert table["run_id"].is_unique and (table["status"] == "ok").all()
    assert sorted(int(r) for r in pd.concat(map(pd.read_parquet, _parts(out)))["run"]) == list(
        range(N_RUNS)
    )  # every run in exactly one part


# ------------------------------------------------------------------ in this process


def _sigint() -> None:
    signal.raise_signal(signal.SIGINT)


@posix
def test_the_first_sigint_raises_and_later_ones_are_ignored():
    before = signal.getsignal(signal.SIGINT)
    with dask_driver.StopOnInterrupt(raise_first=True) as stop:
        with pytest.raises(KeyboardInterrupt):
            _sigint()
        assert stop.requested
        _sigint()  # ignored: the study is already stopping
        with pytest.raises(KeyboardInterrupt):
            stop.check()
    assert signal.getsignal(signal.SIGINT) is before


@posix
def test_a_polled_stop_raises_nothing_until_checked():
    with dask_driver.StopOnInterrupt(raise_first=False) as stop:
        stop.check()
        _sigint()
        _sigint()
        assert stop.requested
        with pytest.raises(KeyboardInterrupt):
            stop.check()


class _InterruptedFinaliser:
    def __del__(self) -> None:
        _sigint()  # the handler raises inside a finaliser, where Python cannot raise


@posix
def test_an_interrupt_python_cannot_raise_is_kept_not_printed(capfd):
    with dask_driver.StopOnInterrupt(raise_first=True) as stop:
        obj = _InterruptedFinaliser()
        del obj
        gc.collect()
        assert stop.requested
        with pytest.raises(KeyboardInterrupt):
            stop.check()
    assert capfd.readouterr().err == ""


def test_nothing_is_installed_outside_the_main_thread():
    import threading

    seen = []

    def inner():
        with dask_driver.StopOnInterrupt(raise_first=True) as stop:
            seen.append((stop._installed, signal.getsignal(signal.SIGINT)))

    t = threading.Thread(target=inner)
    t.start()
    t.join()
    assert seen == [(False, signal.getsignal(signal.SIGINT))]


@posix
def test_the_workers_preload_ignores_sigint_and_silences_logging():
    import logging

    before = signal.getsignal(signal.SIGINT)
    namespace: dict = {}
    exec(dask_driver.WORKER_PRELOAD, namespace)
    try:
        namespace["dask_setup"](None)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
        assert not logging.getLogger("distributed.worker").isEnabledFor(logging.CRITICAL)
    finally:
        signal.signal(signal.SIGINT, before)
        logging.disable(logging.NOTSET)


def test_the_quiet_logs_silence_distributed_and_come_back():
    import logging

    lg = logging.getLogger("distributed.scheduler")
    level = lg.level
    with dask_driver.quiet_logs():
        assert not lg.isEnabledFor(logging.CRITICAL)
        assert not logging.getLogger("distributed").isEnabledFor(logging.CRITICAL)
    assert lg.level == level and lg.isEnabledFor(logging.CRITICAL)


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_is_a_line_on_a_terminal_erased_when_the_study_stops(monkeypatch):
    tty = _Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    progress = runner._TtyProgress()
    progress(2, 6, 0, 4.0)
    progress(3, 6, 1, float("inf"))
    shown = "study: 3/6 runs, 1 failed, ETA ?"
    lines = [line.rstrip() for line in tty.getvalue().split("\r")[1:]]
    assert lines == ["study: 2/6 runs, 0 failed, ETA 4 s", shown]
    progress.clear()
    assert tty.getvalue().endswith(f"{shown}  \r{' ' * (len(shown) + 2)}\r")  # all of it
    progress(6, 6, 1, 0.0)
    assert tty.getvalue().endswith("\rstudy: 6/6 runs, 1 failed, ETA 0 s\n")


def test_progress_prints_nothing_when_stderr_is_not_a_terminal(monkeypatch):
    pipe = io.StringIO()
    monkeypatch.setattr(sys, "stderr", pipe)
    runner._TtyProgress()(1, 2, 0, 1.0)
    assert pipe.getvalue() == ""
