"""The driver of ``python -m perimctl.figures``: every Chapter 3-4 figure, table and the report.

``make figures`` runs it with the defaults: the interpolation figures and
tables (Sec. 4.1), the Chapter 3 figures, the seven experiments from their built-in
scenarios (the reference run of each, with its three figures, plus
:data:`~perimctl.figures.N_SEEDS` - 1 variants with other noise seeds and start poses,
each also run without collision avoidance), Fig. 4.24, and ``report/REPORT.md``.

Every job runs in a pool of ``--jobs`` worker processes (default: the number of cores):
each worker is started with one BLAS thread and with numba's threaded kernels set to
one thread (:func:`numba.set_num_threads`), since threads competing with the other
workers for the same cores make those kernels slower, not faster. With ``--jobs 1``
everything runs in the main process.

``REPORT.md`` depends only on the code: wall times and the interpolation timings,
which change from run to run, go to ``TIMINGS.md`` (Tables 4.1-4.2 with their numbers
and verdicts, and the jobs' wall times; also copied to ``runs/timings.md``).
``make animations`` runs it with ``--animations`` (one GIF per experiment,
re-simulated with a perimeter snapshot every second).

Other figure generators register in :data:`FIGURE_JOBS` (a label and a function
``f(out: Path) -> None`` named ``"module:function"``), so they run in the same pool.

Output layout under ``--out`` (default ``report``)::

    figures/<thesis-numbered names>.png     (perimctl.figures.FIGURE_NAMES)
    runs/<exp>/summary.json, claims.json, seeds.json   (log.npz too; runs/ is not committed)
    runs/interpolation.json, runs/timings.md
    TIMINGS.md                              (Tables 4.1-4.2: numbers, verdicts, wall times)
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
import importlib
import os
import sys
import time
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path
from typing import Any

__all__ = ["FIGURE_JOBS", "build_parser", "main"]

#: Extra figure jobs of ``make figures``: (label, ``"module:function"``); the function
#: takes the output directory and writes its figures under ``out / "figures"``.
FIGURE_JOBS: tuple[tuple[str, str], ...] = (
    ("Chapter 3 figures (3.4-3.7, 3.9)", "perimctl.figures.chapter3:write_chapter3_figures"),
)

#: Pages of their own beside ``REPORT.md``: (``--only`` name, ``"module:function"`` called
#: as ``f(out, duration=...)``, ``"module:LINK"``: the line ``REPORT.md`` ends with when
#: the page exists, page file name).
PAGE_JOBS: tuple[tuple[str, str, str, str], ...] = (
    (
        "vehicles",
        "perimctl.figures.vehicles:build_vehicles_report",
        "perimctl.figures.vehicles:REPORT_LINK",
        "VEHICLES.md",
    ),
    (
        "transit",
        "perimctl.figures.transit:write_transit_report",
        "perimctl.figures.transit:TRANSIT_LINK",
        "TRANSIT.md",
    ),
    (
        "controllers",
        "perimctl.figures.controllers:write_controllers_report",
        "perimctl.figures.controllers:CONTROLLERS_LINK",
        "CONTROLLERS.md",
    ),
)


#: Pages only ``--only`` runs (their study takes longer than the rest of ``make figures``):
#: ``make controllers`` runs ``--only controllers``.
OPT_IN_PAGES: tuple[str, ...] = ("controllers",)


def build_parser() -> argparse.ArgumentParser:
    """The command-line parser of ``python -m perimctl.figures``."""
    from .seeds import N_SEEDS

    p = argparse.ArgumentParser(
        prog="python -m perimctl.figures",
        description="Regenerate the thesis Chapter 3-4 figures, tables and report/REPORT.md.",
    )
    p.add_argument("--out", default="report", help="output directory (default: report)")
    p.add_argument(
        "--only",
        action="append",
        metavar="WHAT",
        help="exp1..exp7, 'interpolation', 'chapter3' and/or a page "
        f"({', '.join(p[0] for p in PAGE_JOBS)}) (repeatable or comma-separated); "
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
        "--seeds",
        type=int,
        default=N_SEEDS,
        help=f"runs per experiment, the reference one included (default {N_SEEDS})",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=max(1, os.cpu_count() or 1),
        help="worker processes, each with serial kernels (default: the number of cores; "
        "1 runs everything in this process)",
    )
    p.add_argument(
        "--repeats", type=int, default=21, help="timing repeats for Tables 4.1-4.2 (default 21)"
    )
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="a progress bar of the jobs on stderr (default: only when stderr is a terminal)",
    )
    return p


def _selection(only: list[str] | None) -> tuple[list[str], bool, bool, list[str]]:
    from ..errors import InputError
    from .names import EXPERIMENTS, experiment_by_key

    pages = [p[0] for p in PAGE_JOBS]
    if not only:
        default = [p for p in pages if p not in OPT_IN_PAGES]
        return [s.key for s in EXPERIMENTS], True, True, default
    items = [w.strip() for arg in only for w in arg.split(",") if w.strip()]
    interp = "interpolation" in items
    ch3 = "chapter3" in items
    chosen = [p for p in pages if p in items]
    keys = [w for w in items if w not in ("interpolation", "chapter3", *pages)]
    for k in keys:
        experiment_by_key(k)
    if not (keys or interp or ch3 or chosen):
        raise InputError("--only", "names nothing to regenerate")
    order = [s.key for s in EXPERIMENTS]
    return sorted(set(keys), key=order.index), interp, ch3, chosen


def _interpolation(out: str, repeats: int) -> float:
    """Job: Figs. 1.3b, 4.1, 4.2 and the Tables 4.1-4.2 measurements; returns its wall time."""
    from dataclasses import asdict

    from ._io import save_figure, write_json
    from .fit_claims import degree_comparison, fit_quality
    from .interpolation import interpolation_timings, plot_degrees, plot_interpolation

    t0 = time.perf_counter()
    figs = Path(out) / "figures"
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
        "fits": fit_quality(),
        "degrees": degree_comparison(),
    }
    write_json(Path(out) / "runs" / "interpolation.json", data)
    return time.perf_counter() - t0


#: Experiments re-run with the reduced sample sets (the shapes Fig. 4.2 says suffer most).
REDUCED_TRACKING = ("exp2", "exp5")


def _reduced_tracking(out: str, duration: float | None) -> float:
    """Job: Sec. 4.1's tracking claim on the reduced sample sets; writes its claim."""
    from ..sim import World, load_scenario
    from ._io import write_json
    from .claims import reduced_tracking_claim
    from .names import experiment_by_key
    from .seeds import reduced_samples

    t0 = time.perf_counter()
    full, red = {}, {}
    for key in REDUCED_TRACKING:
        sc = load_scenario(experiment_by_key(key).scenario)
        if duration is not None:
            sc = sc.with_overrides(duration=duration)
        full[key] = World.from_scenario(sc).run()
        red[key] = World.from_scenario(reduced_samples(sc)).run()
    from .windows import judge_study

    claim = reduced_tracking_claim(full, red)
    study = judge_study("sec4.1", lambda: [reduced_tracking_claim(full, red)], [claim.as_dict()])
    write_json(Path(out) / "runs" / "reduced_tracking.json", {**claim.as_dict(), "windows": study})
    return time.perf_counter() - t0


def _target(spec: str) -> Any:
    mod, _, name = spec.partition(":")
    return getattr(importlib.import_module(mod), name)


def _page_job(target: str, out: str, duration: float | None) -> float:
    """Job: one entry of :data:`PAGE_JOBS`; returns its wall time."""
    t0 = time.perf_counter()
    _target(target)(Path(out), duration=duration)
    return time.perf_counter() - t0


def _figure_job(target: str, out: str) -> float:
    """Job: one entry of :data:`FIGURE_JOBS`; returns its wall time."""
    t0 = time.perf_counter()
    _target(target)(Path(out))
    return time.perf_counter() - t0


def _serial_kernels() -> None:
    """Initializer of every worker process: numba's threaded kernels use one thread.

    The workers already keep the cores busy; a kernel spreading its loop over threads
    would only compete with the other workers.
    """
    import matplotlib

    matplotlib.use("Agg")
    import numba

    numba.set_num_threads(1)


def _worker_pool(jobs: int) -> ProcessPoolExecutor:
    """``jobs`` fresh (spawned) worker processes, each started by :func:`_serial_kernels`."""
    return ProcessPoolExecutor(jobs, mp_context=get_context("spawn"), initializer=_serial_kernels)


def _run_reference(key: str, out: str, duration: float | None) -> dict[str, Any]:
    """Job: the reference run of one experiment: its log, summary, claims and three figures."""
    import matplotlib

    matplotlib.use("Agg")
    from ..sim import load_scenario
    from ._io import save_figure, write_json
    from .claims import evidence_for, tracking_demand
    from .experiments import plot_actuators, plot_tracking_errors, plot_trajectories
    from .names import experiment_by_key, experiment_figure_names
    from .seeds import assess_variant

    t0 = time.perf_counter()
    spec = experiment_by_key(key)
    study: dict[str, Any] = {}
    res, claims = assess_variant(
        key, load_scenario(spec.scenario), 0, duration=duration, windows=study
    )
    run = Path(out) / "runs" / key
    run.mkdir(parents=True, exist_ok=True)
    res.save(run / "log.npz")
    summary = res.summary()
    summary.pop("wall_time_s", None)  # run-to-run noise: kept out of the committed report
    write_json(run / "summary.json", summary)  # full precision: REPORT.md formats from it
    write_json(run / "claims.json", claims)
    figs = Path(out) / "figures"
    traj, act, err = experiment_figure_names(key)
    save_figure(plot_trajectories(res, n_panels=spec.panels), figs / traj)
    sc = load_scenario(spec.scenario)
    demand = tracking_demand(res, evidence_for(sc, None))
    save_figure(plot_actuators(res, demand), figs / act)
    save_figure(plot_tracking_errors(res), figs / err)
    wall = time.perf_counter() - t0
    return {"index": 0, "seed": res.seed, "claims": claims, "windows": study, "wall": wall}


def _run_variant(key: str, index: int, duration: float | None) -> dict[str, Any]:
    """Job: variant ``index`` of one experiment (with and without the field): its claims."""
    from ..sim import load_scenario
    from .names import experiment_by_key
    from .seeds import assess_variant

    t0 = time.perf_counter()
    spec = experiment_by_key(key)
    study: dict[str, Any] = {}
    res, claims = assess_variant(
        key, load_scenario(spec.scenario), index, duration=duration, windows=study
    )
    wall = time.perf_counter() - t0
    return {"index": index, "seed": res.seed, "claims": claims, "windows": study, "wall": wall}


def _run_reading(key: str, reading: str, index: int, duration: float | None) -> dict[str, Any]:
    """Job: variant ``index`` of one experiment under an alternative reading: its claims."""
    from ..sim import load_scenario
    from .conventions import with_reading
    from .names import experiment_by_key
    from .seeds import assess_variant

    t0 = time.perf_counter()
    sc = with_reading(load_scenario(experiment_by_key(key).scenario), reading)
    res, claims = assess_variant(key, sc, index, duration=duration)
    wall = time.perf_counter() - t0
    return {"index": index, "seed": res.seed, "claims": claims, "wall": wall}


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


class _Runner:
    """Runs jobs in a process pool (or inline with one job) and keeps their futures.

    With a terminal on stderr (or ``progress=True``) a tqdm bar counts the finished jobs
    (its total grows as jobs are submitted) and :meth:`say` prints above it.
    """

    def __init__(self, jobs: int, *, progress: bool | None = None) -> None:
        from ..sim.progress import draws_on

        self.pool = _worker_pool(jobs) if jobs > 1 else None
        self.bar: Any = None
        if draws_on(sys.stderr, progress):
            from tqdm import tqdm

            self.bar = tqdm(
                total=0, desc="figures", unit="job", file=sys.stderr, dynamic_ncols=True
            )

    def submit(self, fn: Callable[..., Any], *args: Any) -> Future:
        if self.bar is not None:
            self.bar.total += 1
            self.bar.refresh()
        if self.pool is not None:
            f = self.pool.submit(fn, *args)
        else:
            f = Future()
            try:
                f.set_result(fn(*args))
            except Exception as err:  # reported by the caller, like a worker's error
                f.set_exception(err)
        if self.bar is not None:
            f.add_done_callback(lambda _: self.bar.update(1))
        return f

    def say(self, text: str, *, file: Any = None) -> None:
        """Print a line (stdout by default) without breaking the progress bar."""
        stream = sys.stdout if file is None else file
        if self.bar is not None:
            self.bar.write(text, file=stream)
        else:
            print(text, file=stream, flush=True)

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown()
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (1 if an experiment failed, 2 for bad options)."""
    import matplotlib

    matplotlib.use("Agg")
    from ..errors import InputError
    from ._io import write_json, write_text
    from .conventions import ALTERNATIVES, CONVENTION_EXPERIMENTS, N_CONVENTION_SEEDS
    from .report import build_report, run_timings_markdown

    args = build_parser().parse_args(argv)
    t0 = time.perf_counter()
    out = Path(args.out)
    try:
        keys, interp, ch3, pages = _selection(args.only)
        if args.seeds < 1:
            raise InputError("--seeds", f"must be >= 1, got {args.seeds}")
        if args.jobs < 1:
            raise InputError("--jobs", f"must be >= 1, got {args.jobs}")
    except InputError as err:
        print(f"python -m perimctl.figures: {err}", file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    if args.animations:
        _animations(out, keys, args.short)
        print(f"animations written in {time.perf_counter() - t0:.1f} s")
        return 0
    # one BLAS thread per worker: the workers already fill the cores
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    status = 0
    runner = _Runner(args.jobs, progress=args.progress)
    say = runner.say
    walls: dict[str, float] = {}
    try:
        side: dict[str, Future] = {}
        if interp:
            side["interpolation figures and Tables 4.1-4.2"] = runner.submit(
                _interpolation, str(out), args.repeats
            )
            side["tracking on the reduced sample sets"] = runner.submit(
                _reduced_tracking, str(out), args.short
            )
        if ch3:
            for label, target in FIGURE_JOBS:
                side[label] = runner.submit(_figure_job, target, str(out))
        for name, target, _, page in PAGE_JOBS:
            if name in pages:
                side[page] = runner.submit(_page_job, target, str(out), args.short)
        refs = {k: runner.submit(_run_reference, k, str(out), args.short) for k in keys}
        variants = {
            k: [runner.submit(_run_variant, k, i, args.short) for i in range(1, args.seeds)]
            for k in keys
        }
        n_conv = min(args.seeds, N_CONVENTION_SEEDS)
        readings = {
            k: {
                r.key: [runner.submit(_run_reading, k, r.key, i, args.short) for i in range(n_conv)]
                for r in ALTERNATIVES
            }
            for k in keys
            if k in CONVENTION_EXPERIMENTS
        }
        for label, f in side.items():
            try:
                walls[label] = f.result()
                say(f"{label}: {walls[label]:.1f} s")
            except Exception as err:
                say(f"{label}: FAILED: {type(err).__name__}: {err}", file=sys.stderr)
                status = 1
        for k in keys:
            try:
                ref = refs[k].result()
            except Exception as err:
                _record_failure(out, k, err, say)
                status = 1
                continue
            got = [ref]
            for f in variants[k]:
                try:
                    got.append(f.result())
                except Exception as err:
                    got.append({"index": -1, "seed": None, "claims": [_failed_claim(err)]})
            walls[k] = sum(g.get("wall", 0.0) for g in got)
            write_json(
                out / "runs" / k / "seeds.json",
                [
                    {key: g[key] for key in ("index", "seed", "claims", "windows") if key in g}
                    for g in got
                ],
            )
            if k in readings:
                conv: dict[str, list[dict[str, Any]]] = {}
                for name, fs in readings[k].items():
                    conv[name] = []
                    for f in fs:
                        try:
                            g = f.result()
                        except Exception as err:
                            g = {"index": -1, "seed": None, "claims": [_failed_claim(err)]}
                        walls[k] += g.get("wall", 0.0)
                        conv[name].append({key: g[key] for key in ("index", "seed", "claims")})
                write_json(out / "runs" / k / "conventions.json", conv)
            n_ok = sum(c["verdict"] == "reproduced" for c in ref["claims"])
            say(
                f"{k}: {n_ok}/{len(ref['claims'])} claims reproduced (reference seed); "
                f"{len(got)} runs in {walls[k]:.1f} s of worker time"
            )
    finally:
        runner.close()
    if _coverage(out):
        print("Fig. 4.24 (coverage) written", flush=True)
    old = out / "REPORT.md"
    if keys or interp or ch3 or not old.exists():
        text = build_report(out)
    else:  # pages only: the experiments' report stays as it is (its runs may not be here)
        text = old.read_text(encoding="utf-8")
    for _, _, link, page in PAGE_JOBS:  # one line per page of its own that exists
        line = _target(link)
        if (out / page).exists() and line not in text:
            text = text.rstrip("\n") + "\n\n" + line + "\n"
    write_text(out / "REPORT.md", text)
    total = time.perf_counter() - t0
    walls["total (wall clock)"] = total
    timings = run_timings_markdown(out, walls, jobs=args.jobs)
    write_text(out / "runs" / "timings.md", timings)
    if interp:  # the page of Tables 4.1-4.2 beside the report (it changes from run to run)
        write_text(out / "TIMINGS.md", timings)
    print(f"report written to {out / 'REPORT.md'} (timings: {out / 'TIMINGS.md'})")
    print(f"total time {total:.1f} s")
    return status


def _failed_claim(err: BaseException) -> dict[str, str]:
    from .claims import Claim

    msg = f"{type(err).__name__}: {err}".splitlines()[0]
    return Claim(
        "the experiment runs to the end",
        "runs",
        f"failed: {msg}",
        "differs",
        "the simulation raised an error; no figures or measurements for this run",
        id="runs",
    ).as_dict()


def _record_failure(
    out: Path, key: str, err: BaseException, say: Callable[..., None] = print
) -> None:
    """A failed run replaces the experiment's old results, so the report cannot show stale ones."""
    from ._io import write_json
    from .names import experiment_figure_names

    say(f"{key}: FAILED: {type(err).__name__}: {err}", file=sys.stderr)
    run = out / "runs" / key
    for name in ("summary.json", "log.npz", "seeds.json"):
        (run / name).unlink(missing_ok=True)
    for name in experiment_figure_names(key):
        (out / "figures" / name).unlink(missing_ok=True)
    run.mkdir(parents=True, exist_ok=True)
    write_json(run / "claims.json", [_failed_claim(err)])
