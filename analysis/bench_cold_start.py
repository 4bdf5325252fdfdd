"""Cold start: the first run of a fresh checkout, when numba compiles every kernel it uses.

Each repeat copies the package into a new temporary folder (no ``__pycache__``, so no
compiled kernel) and runs two short simulations there in a new process, timing the whole
process (CPU from the operating system's accounting, and wall). With ``--vs REF`` the
package of git revision ``REF`` is run in turn with the working tree's (A B A B ...), and
the ratio is given pair by pair, so a comparison holds on a machine whose speed drifts.

Usage::

    .venv/bin/python analysis/bench_cold_start.py [--repeats 4] [--vs REF] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from io import BytesIO
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

WORKLOAD = (
    "import perimctl as pc\n"
    "assert pc.__file__.startswith({prefix!r}), pc.__file__\n"
    "for name in ('dynamic_demo', 'exp3_split'):\n"
    "    pc.World.from_scenario(pc.load_scenario(name)).run(duration=2.0)\n"
)


def _export(ref: str, dest: Path) -> None:
    """The ``perimctl/`` folder of git revision ``ref`` into ``dest``."""
    data = subprocess.run(
        ["git", "-C", str(ROOT), "archive", ref, "perimctl"], check=True, capture_output=True
    ).stdout
    with tarfile.open(fileobj=BytesIO(data)) as tar:
        tar.extractall(dest, filter="data")


def _one(source: Path) -> tuple[float, float]:
    """(CPU s, wall s) of the workload on a fresh copy of ``source/perimctl``."""
    with tempfile.TemporaryDirectory(prefix="perimctl-cold-") as tmp:
        skip = shutil.ignore_patterns("__pycache__")
        shutil.copytree(source / "perimctl", Path(tmp) / "perimctl", ignore=skip)
        env = {**os.environ, "PYTHONPATH": tmp, "OPENBLAS_NUM_THREADS": "1"}
        env.pop("NUMBA_CACHE_DIR", None)
        code = WORKLOAD.format(prefix=tmp)
        t0 = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-c", code], cwd=tmp, env=env)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        if status != 0:
            raise SystemExit(f"bench_cold_start: the workload failed in {source}")
        return usage.ru_utime + usage.ru_stime, wall


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=4)
    p.add_argument("--vs", metavar="REF", help="git revision to compare with, in turn")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    if args.repeats < 1:
        raise SystemExit("bench_cold_start: --repeats must be at least 1")
    rows: dict[str, list[tuple[float, float]]] = {"A": [], "B": []}
    with tempfile.TemporaryDirectory(prefix="perimctl-ref-") as ref_dir:
        if args.vs:
            _export(args.vs, Path(ref_dir))
        for _ in range(args.repeats):
            rows["A"].append(_one(ROOT))
            if args.vs:
                rows["B"].append(_one(Path(ref_dir)))
    out: dict[str, object] = {}
    for key, vals in rows.items():
        if vals:
            cpu, wall = zip(*vals, strict=True)
            out[key] = {"cpu_s": list(cpu), "wall_s": list(wall)}
    if args.vs:
        ratios = [a[0] / b[0] for a, b in zip(rows["A"], rows["B"], strict=True)]
        out["cpu_ratio_A_over_B"] = ratios
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    for key, label in (("A", "working tree"), ("B", f"revision {args.vs}")):
        if rows[key]:
            cpu, wall = zip(*rows[key], strict=True)
            print(
                f"{label:>24}: CPU s min {min(cpu):.1f} median {statistics.median(cpu):.1f} "
                f"max {max(cpu):.1f}; wall s median {statistics.median(wall):.1f}"
            )
    if args.vs:
        r = out["cpu_ratio_A_over_B"]
        assert isinstance(r, list)
        print(
            f"{'CPU ratio A/B':>24}: min {min(r):.3f} median {statistics.median(r):.3f} "
            f"max {max(r):.3f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
