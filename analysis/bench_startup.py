"""Start-up of the ``perimctl`` command: light commands against ``python -c "import numpy"``.

Times, in the same run and in turn (one of each per round, so a machine whose speed drifts
affects every command alike), whole processes: ``python -c "import numpy"`` (the
baseline), ``perimctl --help``, ``perimctl scenarios`` and ``perimctl design --help``
(``python -m perimctl`` of this working tree, with this interpreter). Wall time around the
process, and its CPU time (user + system, from the operating system's accounting) -- the
more stable measure on a loaded machine. One untimed round first (bytecode caches, file
cache). Prints min and median per command and their ratios to the baseline.

Usage::

    .venv/bin/python analysis/bench_startup.py [--repeats 10] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: label -> the command's arguments after the interpreter
COMMANDS = {
    "python -c 'import numpy'": ["-c", "import numpy"],
    "perimctl --help": ["-m", "perimctl", "--help"],
    "perimctl scenarios": ["-m", "perimctl", "scenarios"],
    "perimctl design --help": ["-m", "perimctl", "design", "--help"],
}
BASELINE = "python -c 'import numpy'"


def _one(args: list[str]) -> tuple[float, float]:
    """(wall s, CPU s) of one process ``sys.executable *args``."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OPENBLAS_NUM_THREADS": "1"}
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, *args], cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )  # fmt: skip
    assert proc.stderr is not None
    err = proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.stderr.close()
    if status != 0:
        raise SystemExit(f"bench_startup: {' '.join(args)} failed:\n{err.decode()}")
    return wall, usage.ru_utime + usage.ru_stime


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=10, help="timed rounds (default 10)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead")
    args = p.parse_args(argv)
    if args.repeats < 1:
        raise SystemExit("bench_startup: --repeats must be at least 1")
    for cmd in COMMANDS.values():  # untimed round
        _one(cmd)
    runs: dict[str, list[tuple[float, float]]] = {label: [] for label in COMMANDS}
    for _ in range(args.repeats):
        for label, cmd in COMMANDS.items():
            runs[label].append(_one(cmd))
    stats = {}
    for label, vals in runs.items():
        wall, cpu = zip(*vals, strict=True)
        stats[label] = {
            "wall_s": list(wall),
            "cpu_s": list(cpu),
            "wall_min_s": min(wall),
            "wall_median_s": statistics.median(wall),
            "cpu_min_s": min(cpu),
            "cpu_median_s": statistics.median(cpu),
        }
    base = stats[BASELINE]
    for s in stats.values():
        for key in ("wall_min_s", "wall_median_s", "cpu_min_s", "cpu_median_s"):
            s[key.removesuffix("_s") + "_ratio"] = s[key] / base[key]
    if args.json:
        print(json.dumps({"repeats": args.repeats, "commands": stats}, indent=1))
        return 0
    print(f"{args.repeats} rounds; ratio = this command / {BASELINE} (same statistic)")
    head = f"{'command':<26} {'wall min':>9} {'median':>8} {'ratio':>11} "
    head += f"{'CPU min':>9} {'median':>8} {'ratio':>11}"
    print(head)
    for label, s in stats.items():
        print(
            f"{label:<26} {s['wall_min_s']:8.3f}s {s['wall_median_s']:7.3f}s "
            f"{s['wall_min_ratio']:5.2f}/{s['wall_median_ratio']:<5.2f} "
            f"{s['cpu_min_s']:8.3f}s {s['cpu_median_s']:7.3f}s "
            f"{s['cpu_min_ratio']:5.2f}/{s['cpu_median_ratio']:<5.2f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
