"""Running a study: batches of runs on Dask workers into one tidy, resumable table.

:func:`run_study` validates every run's scenario first (a bad study writes nothing), then
sends the missing runs in batches to a ``dask.distributed`` cluster -- a
:class:`~distributed.LocalCluster` over the local cores by default, an existing scheduler
by address, or (``workers=0``) a plain loop in this process -- and writes each finished
batch atomically as a part file under ``OUT/parts/``. The table ``OUT/results.parquet``
(or ``.csv``) is the union of the parts, one row per run in the study's order; a study
restarted on the same folder runs only the runs no part holds, so an interrupted study
ends with the same table as an uninterrupted one (but for the ``wall_s`` column).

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
import logging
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
from .runs import RunSpec, expand_runs, scenario_of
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
    row.update(dict(run.params))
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


def _read_table(path: Path) -> Any:
    import pandas as pd

    return pd.read_csv(path, keep_default_na=False, na_values=[""]) if path.suffix == ".csv" \
        else pd.read_parquet(path)  # fmt: skip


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
    """Every (scenario, point) pair makes a valid scenario (before anything is written)."""
    seen = set()
    for r in runs:
        key = (r.scenario, r.params)
        if key not in seen:
            seen.add(key)
            scenario_of(r)


def _print_progress(done: int, total: int, failed: int, eta: float) -> None:
    end = "\n" if done == total or not sys.stderr.isatty() else ""
    eta_s = f"{eta:.0f} s" if math.isfinite(eta) else "?"
    print(f"\rstudy: {done}/{total} runs, {failed} failed, ETA {eta_s}   ", end=end,
          file=sys.stderr, flush=True)  # fmt: skip


def _client(scheduler: str | None, workers: int | None) -> tuple[Any, Any]:
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout="5s"), None
        except (OSError, TimeoutError) as err:
            raise StudyError("--scheduler", "", f"no Dask scheduler answers at {scheduler!r} "
                             f"({type(err).__name__})") from None  # fmt: skip
    n = workers if workers is not None else (os.cpu_count() or 1)
    cluster = LocalCluster(
        n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
        silence_logs=logging.ERROR,
    )  # fmt: skip
    return Client(cluster), cluster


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
        Called after every batch (default: one line on standard error).

    Returns
    -------
    StudyResult

    Raises
    ------
    StudyError
        For a run whose scenario is invalid, a folder holding another study, a scheduler
        that does not answer or a bad option; nothing is written then.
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
    client = cluster = None
    try:
        if todo and workers != 0:
            client, cluster = _client(scheduler, workers)
        out.mkdir(parents=True, exist_ok=True)
        parts.mkdir(exist_ok=True)
        atomic_write_text(out / "study.json", json.dumps(meta, indent=1))
        n_workers = len(client.scheduler_info()["workers"]) if client is not None else 1
        batches = _batches(todo, n_workers, batch_size)
        total, t0 = len(runs), time.perf_counter()
        n_done, failed = len(runs) - len(todo), 0

        def finished(rows: list[dict[str, Any]]) -> None:
            nonlocal n_done, failed
            first = min(r["run"] for r in rows)
            _write_table(_frame(rows, spec), parts / f"part-{first:07d}.parquet")
            for r in rows:
                done[r["run_id"]] = r
            n_done += len(rows)
            failed += sum(r["status"] != "ok" for r in rows)
            if progress is not None:
                rate = (n_done - (len(runs) - len(todo))) / max(time.perf_counter() - t0, 1e-9)
                progress(n_done, total, failed, (total - n_done) / rate if rate > 0 else math.inf)

        if client is None:
            for b in batches:
                finished(run_batch(b))
        else:
            from dask.distributed import as_completed

            futures = client.map(run_batch, batches, pure=False)
            for fut in as_completed(futures):
                finished(fut.result())
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    rows = [done[r.run_id] for r in runs]
    table = _frame(rows, spec)
    path = out / f"results.{table_format}"
    _write_table(table, path)
    n_failed = int((table["status"] != "ok").sum())
    return StudyResult(table, path, ran=len(todo), resumed=len(runs) - len(todo), failed=n_failed)
