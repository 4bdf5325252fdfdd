"""Running a study: batches of runs on Dask workers into one tidy, resumable table.

:func:`run_study` validates every run's scenario first (a bad study writes nothing), then
sends the missing runs in batches to a ``dask.distributed`` cluster -- a
:class:`~distributed.LocalCluster` over the local cores by default, an existing scheduler
by address, or (``workers=0``) a plain loop in this process -- and writes each finished
batch atomically as a part file under ``OUT/parts/``. The table ``OUT/results.parquet``
(or ``.csv``) is the union of the parts, one row per run in the study's order; a study
restarted on the same folder runs only the runs no part holds, so an interrupted study
ends with the same table as an uninterrupted one (but for the ``wall_s`` column).

Ctrl-C ends a study at any moment with ``KeyboardInterrupt`` once the finished batches are
written (the ``perimctl`` command: one line and exit code 130); on Dask, the cluster is
driven from a thread of its own and shut down first, its workers ignoring the terminal's
SIGINT (:mod:`perimctl.study._dask`). Progress is one line on standard error, rewritten in
place, when that is a terminal.

Columns: ``study, run, run_id, scenario``, one column per parameter axis (named by its key),
``seed``, the metrics (:data:`perimctl.study.METRICS`), ``wall_s``, ``status`` (``ok`` or
``error``) and ``error`` (one line, empty when ``ok``). A run that fails is recorded, it
does not stop the study.

Examples
--------
>>> import tempfile
>>> from perimctl.study import run_study, study_from_toml
>>> spec = study_from_toml('scenarios = ["single_circle"]\\nseeds = 2\\nduration = 2.0\\n'
...                        'metrics = ["n_robots", "max_v_ratio"]\\n', source="tiny.toml")
>>> with tempfile.TemporaryDirectory() as out:
...     res = run_study(spec, out, workers=0, progress=None)
>>> print(res.table[["run", "scenario", "seed", "n_robots", "status"]].to_string(index=False))
 run      scenario  seed  n_robots status
   0 single_circle     0       1.0     ok
   1 single_circle     1       1.0     ok
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._io import atomic_write_bytes, atomic_write_text
from .metrics import run_metrics
from .runs import RunSpec, check_runs, expand_runs, scenario_of, value_text
from .spec import StudyError, StudySpec

__all__ = ["StudyResult", "run_batch", "run_study"]

Progress = Callable[[int, int, int, float], None]

_FIXED = ("study", "run", "run_id", "scenario")
_TAIL = ("wall_s", "status", "error")


@dataclass(frozen=True)
class StudyResult:
    """What :func:`run_study` did.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per run (see the module docstring for the columns).
    path : Path
        The table file.
    ran, resumed, failed : int
        Runs executed now, runs found done in the folder, runs that failed.
    """

    table: Any
    path: Path
    ran: int
    resumed: int
    failed: int

    def to_dataframe(self) -> Any:
        """The table (a copy)."""
        return self.table.copy()


def _one_line(err: BaseException) -> str:
    return " ".join(f"{type(err).__name__}: {err}".split())[:500]


def _run_one(run: RunSpec) -> dict[str, Any]:
    from ..sim import World

    row: dict[str, Any] = {
        "study": run.study, "run": run.index, "run_id": run.run_id,
        "scenario": run.scenario_name,
    }  # fmt: skip
    row.update({k: value_text(v) for k, v in run.params})
    row["seed"] = run.seed
    t0 = time.perf_counter()
    try:
        res = World.from_scenario(scenario_of(run, check_paths=False)).run()
        row.update(run_metrics(res, run.metrics))
        row["status"], row["error"] = "ok", ""
    except Exception as err:  # a failed run is a row of the table, not the study's end
        row.update({m: math.nan for m in run.metrics})
        row["status"], row["error"] = "error", _one_line(err)
    row["wall_s"] = time.perf_counter() - t0
    return row


def run_batch(runs: Sequence[RunSpec]) -> list[dict[str, Any]]:
    """Run ``runs`` one after the other (the task a worker receives); one row each.

    Kernels run on one thread: the workers already fill the cores.
    """
    try:
        import numba

        numba.set_num_threads(1)
    except (ImportError, ValueError):  # pragma: no cover - numba is a dependency
        pass
    return [_run_one(r) for r in runs]


def require_extra(*modules: str) -> None:
    """Raise a one-line error when a module of the ``study`` extra is not installed."""
    import importlib.util

    missing = [m for m in modules if importlib.util.find_spec(m.split(".")[0]) is None]
    if missing:
        raise StudyError(
            "perimctl study", "", f"needs {', '.join(missing)}: install the study extra "
            "(pip install 'perimctl[study]')",
        )  # fmt: skip


def _columns(spec: StudySpec) -> list[str]:
    return [*_FIXED, *spec.axes, "seed", *spec.metrics, *_TAIL]


def _frame(rows: list[dict[str, Any]], spec: StudySpec) -> Any:
    import pandas as pd

    df = pd.DataFrame(rows, columns=_columns(spec))
    return df.sort_values("run", kind="stable").reset_index(drop=True)


def _write_table(df: Any, path: Path) -> None:
    if path.suffix == ".csv":
        atomic_write_text(path, df.to_csv(index=False))
    else:
        import io

        buf = io.BytesIO()
        df.to_parquet(buf, index=False)
        atomic_write_bytes(path, buf.getvalue())


def _import_table_writer() -> None:
    import pandas  # noqa: F401
    import pyarrow.parquet  # noqa: F401


def _read_table(path: Path) -> Any:
    """A study table (``.csv`` or ``.parquet``); one that cannot be read is one line.

    Raises
    ------
    perimctl.CorruptFileError
        Naming the file, for a truncated, corrupt or foreign file (pandas' and pyarrow's
        errors, which would otherwise end the command with a traceback).
    """
    import pandas as pd
    import pyarrow as pa

    from ..errors import CorruptFileError

    try:
        if path.suffix == ".csv":
            return pd.read_csv(path, keep_default_na=False, na_values=[""])
        return pd.read_parquet(path)
    except (OSError, ValueError, UnicodeDecodeError, pa.ArrowException) as err:
        detail = str(err).strip().splitlines()[0][:160] if str(err).strip() else ""
        raise CorruptFileError(
            f"table {str(path)!r}",
            f"cannot be read ({type(err).__name__}{': ' + detail if detail else ''})",
        ) from None


def _fingerprint(spec: StudySpec, runs: list[RunSpec]) -> dict[str, Any]:
    return {
        "format": "perimctl-study-table/1",
        "study": spec.name,
        "source": spec.source,
        "axes": list(spec.axes),
        "metrics": list(spec.metrics),
        "runs": [r.run_id for r in runs],
    }


def _check_out(out: Path, meta: dict[str, Any]) -> None:
    f = out / "study.json"
    if f.is_file():
        try:
            old = json.loads(f.read_text())
        except (OSError, json.JSONDecodeError):
            old = None
        if old != meta:
            raise StudyError("--out", "", f"{out} holds another study's table; use a new folder")
    elif out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise StudyError("--out", "", f"{out} exists and is not an empty folder or a study folder")


def _validate(spec: StudySpec, runs: list[RunSpec]) -> None:
    """Every run makes a valid scenario (before anything is written): :func:`check_runs`."""
    check_runs(runs, source=spec.source)


class _TtyProgress:
    """The default progress: one line on standard error, rewritten in place, when standard
    error is a terminal (nothing otherwise, so that a log or a pipe gets only the outcome)."""

    def __init__(self) -> None:
        self._shown = 0  # width of the line on screen, 0: none

    def __call__(self, done: int, total: int, failed: int, eta: float) -> None:
        if not sys.stderr.isatty():
            return
        eta_s = f"{eta:.0f} s" if math.isfinite(eta) else "?"
        line = f"study: {done}/{total} runs, {failed} failed, ETA {eta_s}"
        end = "\n" if done == total else ""
        text = f"{line:<{self._shown}}"  # covers the longer line it replaces
        print(f"\r{text}", end=end, file=sys.stderr, flush=True)
        self._shown = 0 if end else len(text)

    def clear(self) -> None:
        """Erase a line left on screen (the study stopped before its end)."""
        if self._shown:
            print(f"\r{'':<{self._shown}}\r", end="", file=sys.stderr, flush=True)
            self._shown = 0


_print_progress = _TtyProgress()


def _batches(runs: list[RunSpec], n_workers: int, size: int | None) -> list[list[RunSpec]]:
    if size is None:  # ~4 batches per worker: short runs share one task's overhead
        size = max(1, min(50, math.ceil(len(runs) / (4 * max(1, n_workers)))))
    return [runs[i : i + size] for i in range(0, len(runs), size)]


def run_study(
    spec: StudySpec,
    out: str | os.PathLike,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    table_format: str = "parquet",
    batch_size: int | None = None,
    progress: Progress | None = _print_progress,
) -> StudyResult:
    """Run the missing runs of ``spec`` and write the table into the folder ``out``.

    Parameters
    ----------
    spec : StudySpec
        The study (:func:`perimctl.study.load_study`).
    out : path
        The study's folder: created if missing; a folder holding this study's parts resumes.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:port``).
    workers : int, optional
        Worker processes of the local cluster (default: the machine's cores); ``0`` runs
        every batch in this process, without Dask.
    table_format : {"parquet", "csv"}
    batch_size : int, optional
        Runs per task (default: about four tasks per worker, at most 50 runs each).
    progress : callable(done, total, failed, eta_s) or None
        Called after every batch (default: one line on standard error, rewritten in
        place, when standard error is a terminal; nothing otherwise).

    Returns
    -------
    StudyResult

    Raises
    ------
    StudyError
        For a run whose scenario is invalid, a folder holding another study, a scheduler
        that does not answer or a bad option; nothing is written then.
    KeyboardInterrupt
        On Ctrl-C (SIGINT) in the main thread, at any moment: the batches finished by then
        are written (the study resumes from them) and a local cluster is shut down first,
        without a word from its scheduler or workers. A second Ctrl-C during that shutdown
        is ignored.
    """
    require_extra("pandas", "pyarrow", *(["distributed"] if workers != 0 else []))
    if table_format not in ("parquet", "csv"):
        raise StudyError("--format", "", f"must be 'parquet' or 'csv', got {table_format!r}")
    if workers is not None and (not isinstance(workers, int) or workers < 0):
        raise StudyError("--workers", "", f"must be a whole number >= 0, got {workers!r}")
    if batch_size is not None and (not isinstance(batch_size, int) or batch_size < 1):
        raise StudyError("--batch-size", "", f"must be a whole number >= 1, got {batch_size!r}")
    out = Path(out)
    runs = expand_runs(spec)
    meta = _fingerprint(spec, runs)
    _check_out(out, meta)
    _validate(spec, runs)
    parts = out / "parts"
    done: dict[str, dict[str, Any]] = {}
    if parts.is_dir():
        for f in sorted(parts.glob("part-*.parquet")):
            for row in _read_table(f).to_dict("records"):
                done[str(row["run_id"])] = row
    todo = [r for r in runs if r.run_id not in done]
    n_resumed, t0 = len(runs) - len(todo), time.perf_counter()
    n_done, failed = n_resumed, 0

    def prepare(n_threads: int = 1) -> None:
        out.mkdir(parents=True, exist_ok=True)
        parts.mkdir(exist_ok=True)
        atomic_write_text(out / "study.json", json.dumps(meta, indent=1))

    def finished(rows: list[dict[str, Any]]) -> None:
        nonlocal n_done, failed
        first = min(r["run"] for r in rows)
        _write_table(_frame(rows, spec), parts / f"part-{first:07d}.parquet")
        for r in rows:
            done[r["run_id"]] = r
        n_done += len(rows)
        failed += sum(r["status"] != "ok" for r in rows)
        if progress is not None:
            rate = (n_done - n_resumed) / max(time.perf_counter() - t0, 1e-9)
            eta = (len(runs) - n_done) / rate if rate > 0 else math.inf
            progress(n_done, len(runs), failed, eta)

    on_dask = bool(todo) and workers != 0
    from ._dask import StopOnInterrupt, run_on_dask

    # Ctrl-C: in this process, a KeyboardInterrupt right away; on Dask, a stop request the
    # loop below polls (distributed never sees it). Either way the parts written stay.
    with StopOnInterrupt(raise_first=not on_dask) as stop:
        try:
            if on_dask:
                run_on_dask(
                    run_batch, lambda n: _batches(todo, n, batch_size), scheduler=scheduler,
                    workers=workers, ready=prepare, finished=finished, stop=stop,
                    meanwhile=_import_table_writer,
                )  # fmt: skip
            else:
                prepare()
                for b in _batches(todo, 1, batch_size):
                    finished(run_batch(b))
                    stop.check()
            stop.check()
            table = _frame([done[r.run_id] for r in runs], spec)
            path = out / f"results.{table_format}"
            _write_table(table, path)
            stop.check()
        except KeyboardInterrupt:
            clear = getattr(progress, "clear", None)
            if callable(clear):
                clear()
            raise
    n_failed = int((table["status"] != "ok").sum())
    return StudyResult(table, path, ran=len(todo), resumed=n_resumed, failed=n_failed)
