"""Benchmark of the study runner: throughput with 1 and 2 Dask workers, and its overhead.

The built-in ``smoke`` study (12 runs; ``--runs`` multiplies its seeds) is run

* as a plain loop (``World.from_scenario(scenario_of(run)).run()`` and the metrics, run
  after run, no table): the baseline;
* by :func:`perimctl.study.run_study` with ``workers=0`` (the same loop plus validation and
  the atomic part files): the runner's own overhead;
* on a ``LocalCluster`` of 1 and of 2 worker processes (cluster start included, and reported
  on its own as ``start s``).

Every case runs in a fresh folder; a warm-up run of the plain loop loads the compiled
kernels first. Usage::

    .venv/bin/python analysis/bench_study.py [--json] [--seeds N]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import dataclasses
import json
import logging
import tempfile
import time

import perimctl as pc
from perimctl.study import expand_runs, load_study, run_metrics, run_study, scenario_of


def plain_loop(spec) -> float:
    t0 = time.perf_counter()
    for run in expand_runs(spec):
        run_metrics(pc.World.from_scenario(scenario_of(run)).run(), run.metrics)
    return time.perf_counter() - t0


def cluster_start(n: int) -> float:
    from dask.distributed import Client, LocalCluster

    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, dashboard_address=None,
                           silence_logs=logging.ERROR)  # fmt: skip
    client = Client(cluster)
    client.wait_for_workers(n)
    t = time.perf_counter() - t0
    client.close()
    cluster.close()
    return t


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object as last line")
    ap.add_argument("--seeds", type=int, default=3, help="seeds of the smoke study (default 3)")
    args = ap.parse_args(argv)
    spec = load_study("smoke")
    spec = dataclasses.replace(spec, seeds=tuple(range(args.seeds)))
    n = spec.n_runs
    plain_loop(dataclasses.replace(spec, seeds=(0,)))  # warm-up: kernels loaded
    rows = [("plain loop", plain_loop(spec), 0.0)]
    for workers in (0, 1, 2):
        start = cluster_start(workers) if workers else 0.0
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            run_study(spec, out, workers=workers, progress=None)
            rows.append((f"run_study workers={workers}", time.perf_counter() - t0, start))
    base = rows[0][1]
    print(f"{n} runs of the smoke study, OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}")
    print(f"{'case':26s} {'wall s':>7s} {'runs/s':>7s} {'vs loop':>8s} {'start s':>8s}")
    for name, t, start in rows:
        print(f"{name:26s} {t:7.2f} {n / t:7.2f} {t / base:8.2f} {start:8.2f}")
    if args.json:
        print(json.dumps({"runs": n, "cases": [
            {"case": name, "wall_s": t, "runs_per_s": n / t, "ratio_to_loop": t / base,
             "cluster_start_s": start} for name, t, start in rows]}))  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
