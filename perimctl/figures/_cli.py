"""The driver of ``python -m perimctl.figures``: every Chapter 4 figure, table and the report.

``make figures`` runs it with the defaults: the interpolation figures and
tables (Sec. 4.1), the seven experiments from their built-in scenarios with
fixed seeds (two at a time on two cores), Fig. 4.24, and ``report/REPORT.md``.

With ``--jobs N > 1`` the experiments run in ``N`` worker processes, which already
fill the cores: each worker is started with one BLAS thread and with numba's
threaded kernels (the batched spline refit) set to one thread
(:func:`numba.set_num_threads`), since threads competing with the other workers for
the same cores make those kernels slower, not faster. With ``--jobs 1`` the
experiments run in the main process with numba's default thread count.
``make animations`` runs it with ``--animations`` (one GIF per experiment,
re-simulated with a perimeter snapshot every second).

Output layout under ``--out`` (default ``report``)::

    figures/<thesis-numbered names>.png     (perimctl.figures.FIGURE_NAMES)
    runs/<exp>/summary.json, claims.json    (log.npz too, not committed)
    runs/interpolation.json
    REPORT.md
    animations/<exp>.gif                    (--animations)

Examples
--------
>>> from perimctl.figures._cli import build_parser
>>> build_parser().parse_args(["--only", "exp3,exp7"]).only
['exp3,exp7']
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser of ``python -m perimctl.figures``."""
    p = argparse.ArgumentParser(
        prog="python -m perimctl.figures",
        description="Regenerate the thesis Chapter 4 figures, tables and report/REPORT.md.",
    )
    p.add_argument("--out", default="report", help="output directory (default: report)")
    p.add_argument(
        "--only",
        action="append",
        metavar="WHAT",
        help="exp1..exp7, 'interpolation' and/or 'vehicles' (repeatable or comma-separated); "
        "default: everything",
    )
    p.add_argument("--animations", action="store_true", help="write one GIF per experiment instead")
    p.add_argument(
        "--short",
        type=float,
        metavar="SECONDS",
        default=None,
        help="override every experiment's duration (a quick check; verdicts then refer "
        "to the short runs)",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=2,
        help="experiments run in parallel worker processes, each with serial kernels "
        "(default 2; 1 runs them in this process)",
    )
    p.add_argument(
        "--repeats", type=int, default=21, help="timing repeats for Tables 4.1-4.2 (default 21)"
    )
    return p


def _selection(only: list[str] | None) -> tuple[list[str], bool]:
    from .names import EXPERIMENTS, experiment_by_key

    if not only:
        return [s.key for s in EXPERIMENTS], True
    items = [w.strip() for arg in only for w in arg.split(",") if w.strip()]
    interp = "interpolation" in items
    keys = [w for w in items if w not in ("interpolation", "vehicles")]
    for k in keys:
        experiment_by_key(k)
    order = [s.key for s in EXPERIMENTS]
    return sorted(set(keys), key=order.index), interp


def _interpolation(out: Path, repeats: int) -> None:
    from dataclasses import asdict

    from ._io import save_figure, write_json
    from .interpolation import interpolation_timings, plot_degrees, plot_interpolation

    figs = out / "figures"
    save_figure(plot_degrees(), figs / "fig1-03b-degrees.png")
    save_figure(plot_interpolation(), figs / "fig4-01-interpolation.png")
    save_figure(plot_interpolation(reduced=True), figs / "fig4-02-interpolation-reduced.png")
    rows = interpolation_timings(repeats=repeats)
    data = {
        "degree": 20,
        "n_calculated": 1000,
        "fraction_removed": 0.15,
        "repeats": repeats,
        "rows": [
            {**{k: v for k, v in asdict(r).items() if k != "scene"}, **asdict(r.scene)}
            for r in rows
        ],
    }
    write_json(out / "runs" / "interpolation.json", data)


def _serial_kernels() -> None:
    """Initializer of every experiment worker process: numba's threaded kernels use one thread.

    The workers already keep the cores busy; a kernel spreading its loop over threads
    would only compete with the other workers.
    """
    import numba

    numba.set_num_threads(1)


def _worker_pool(jobs: int) -> ProcessPoolExecutor:
    """``jobs`` fresh (spawned) worker processes, each started by :func:`_serial_kernels`."""
    return ProcessPoolExecutor(jobs, mp_context=get_context("spawn"), initializer=_serial_kernels)


def _run_one(key: str, out: str, duration: float | None) -> tuple[str, float, int, int]:
    """Worker: run one experiment, write its log, summary, claims and three figures."""
    import matplotlib

    matplotlib.use("Agg")
    from ._io import save_figure, write_json
    from .claims import assess_experiment
    from .experiments import plot_actuators, plot_tracking_errors, plot_trajectories, run_experiment
    from .names import experiment_by_key, experiment_figure_names

    spec = experiment_by_key(key)
    res = run_experiment(spec, duration=duration)
    run = Path(out) / "runs" / key
    run.mkdir(parents=True, exist_ok=True)
    res.save(run / "log.npz")
    write_json(run / "summary.json", res.summary())
    claims = assess_experiment(key, res)
    write_json(run / "claims.json", [c.as_dict() for c in claims])
    figs = Path(out) / "figures"
    traj, act, err = experiment_figure_names(key)
    save_figure(plot_trajectories(res, n_panels=spec.panels), figs / traj)
    save_figure(plot_actuators(res), figs / act)
    save_figure(plot_tracking_errors(res), figs / err)
    n_ok = sum(c.verdict == "reproduced" for c in claims)
    return key, float(res.wall_time), n_ok, len(claims)


def _coverage(out: Path) -> bool:
    from ..sim import SimulationResult
    from ._io import save_figure
    from .names import COVERAGE_EXPERIMENTS
    from .summary import coverage_series, plot_coverage

    series = {}
    for key in COVERAGE_EXPERIMENTS:
        log = out / "runs" / key / "log.npz"
        if log.is_file():
            series[key] = coverage_series(SimulationResult.load(log))
    if not series:
        return False
    save_figure(plot_coverage(series), out / "figures" / "fig4-24-coverage.png")
    return True


def _animations(out: Path, keys: list[str], duration: float | None) -> None:
    from .animate import save_animation
    from .experiments import run_experiment
    from .names import experiment_by_key

    for key in keys:
        # re-run with a perimeter snapshot every second so the boundary moves smoothly
        res = run_experiment(experiment_by_key(key), duration=duration, snapshot_interval=1.0)
        path = save_animation(res, out / "animations" / f"{key}.gif")
        print(f"  {path}", flush=True)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (1 if an experiment failed)."""
    import matplotlib

    matplotlib.use("Agg")
    from ..errors import InputError
    from ._io import write_text
    from .report import build_report

    args = build_parser().parse_args(argv)
    t0 = time.perf_counter()
    out = Path(args.out)
    try:
        keys, interp = _selection(args.only)
    except InputError as err:
        print(f"python -m perimctl.figures: {err}", file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    if args.animations:
        _animations(out, keys, args.short)
        print(f"animations written in {time.perf_counter() - t0:.1f} s")
        return 0
    status = 0
    if interp:
        t = time.perf_counter()
        _interpolation(out, args.repeats)
        print(
            f"interpolation figures and Tables 4.1-4.2: {time.perf_counter() - t:.1f} s", flush=True
        )
    if keys:
        jobs = max(1, min(args.jobs, len(keys)))
        if jobs == 1:
            results = []
            for k in keys:
                try:
                    results.append(_run_one(k, str(out), args.short))
                except Exception as err:
                    _record_failure(out, k, err)
                    status = 1
                else:
                    _print_run(results[-1])
        else:
            # one BLAS thread per worker: the workers already fill the cores
            for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
                os.environ.setdefault(var, "1")
            with _worker_pool(jobs) as pool:
                futs = {k: pool.submit(_run_one, k, str(out), args.short) for k in keys}
                for k, f in futs.items():
                    try:
                        _print_run(f.result())
                    except Exception as err:
                        _record_failure(out, k, err)
                        status = 1
    if _coverage(out):
        print("Fig. 4.24 (coverage) written", flush=True)
    if not args.only or any("vehicles" in a for a in args.only):  # other vehicles' page
        from .vehicles import build_vehicles_report

        t = time.perf_counter()
        build_vehicles_report(out, duration=args.short)
        print(f"VEHICLES.md written in {time.perf_counter() - t:.1f} s", flush=True)
    total = time.perf_counter() - t0
    full = not args.only and args.short is None
    from .vehicles import REPORT_LINK

    text = build_report(out, total_time_s=total if full else None)
    if (out / "VEHICLES.md").exists():
        text = text.rstrip("\n") + "\n\n" + REPORT_LINK + "\n"
    write_text(out / "REPORT.md", text)
    print(f"report written to {out / 'REPORT.md'}")
    print(f"total time {total:.1f} s")
    return status


def _record_failure(out: Path, key: str, err: BaseException) -> None:
    """A failed run replaces the experiment's old results, so the report cannot show stale ones."""
    from ._io import write_json
    from .claims import Claim

    print(f"{key}: FAILED: {type(err).__name__}: {err}", file=sys.stderr)
    run = out / "runs" / key
    from .names import experiment_figure_names

    for name in ("summary.json", "log.npz"):
        (run / name).unlink(missing_ok=True)
    for name in experiment_figure_names(key):
        (out / "figures" / name).unlink(missing_ok=True)
    run.mkdir(parents=True, exist_ok=True)
    msg = f"{type(err).__name__}: {err}".splitlines()[0]
    claim = Claim(
        "the experiment runs to the end",
        "runs",
        f"failed: {msg}",
        "differs",
        "the simulation raised an error; no figures or measurements for this run",
    )
    write_json(run / "claims.json", [claim.as_dict()])


def _print_run(r: tuple[str, float, int, int]) -> None:
    key, wall, n_ok, n = r
    print(f"{key}: simulated in {wall:.1f} s; {n_ok}/{n} claims reproduced", flush=True)
