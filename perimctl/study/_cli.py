"""``perimctl study``, ``perimctl studies`` and ``perimctl study-plot``.

Examples
--------
>>> from perimctl.cli import main
>>> main(["studies"])  # doctest: +ELLIPSIS
allocation_strategies ...
0
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

__all__: list[str] = []


def _cmd_study(args: argparse.Namespace) -> int:
    from .runner import run_study
    from .spec import load_study

    spec = load_study(args.study)
    res = run_study(
        spec, args.out, scheduler=args.scheduler, workers=args.workers,
        table_format=args.format, batch_size=args.batch_size,
    )  # fmt: skip
    print(f"{res.path}: {len(res.table)} runs ({res.ran} run now, {res.resumed} resumed, "
          f"{res.failed} failed)")  # fmt: skip
    return 0


def _cmd_studies(args: argparse.Namespace) -> int:
    from .spec import list_studies

    for name, desc in list_studies().items():
        print(f"{name:22s} {desc}")
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    from .runner import require_extra

    require_extra("pandas", "pyarrow")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    from .._io import atomic_path
    from .spec import StudyError

    folder = Path(args.dir)
    table = next((folder / f"results.{x}" for x in ("parquet", "csv")
                  if (folder / f"results.{x}").is_file()), None)  # fmt: skip
    if table is None:
        raise StudyError(str(folder), "", "holds no results.parquet or results.csv")
    df = pd.read_parquet(table) if table.suffix == ".parquet" else pd.read_csv(table)
    meta: dict[str, list[str]] = {"metrics": [], "axes": []}
    if (folder / "study.json").is_file():
        import json

        meta = json.loads((folder / "study.json").read_text())
    metrics = args.metric or meta["metrics"] or ["tracking_rms_mean"]
    params: list[str | None] = [*meta["axes"]] or [None]
    from .plot import plot_study

    written = []
    for m in metrics:
        for p in params:
            fig, ax = plt.subplots(figsize=(5, 3.5))
            plot_study(df, m, p, ax=ax)
            name = f"{m}__{(p or 'seed').replace('.', '_')}.png"
            with atomic_path(folder / name) as tmp:
                fig.savefig(tmp, dpi=100, format="png")
            plt.close(fig)
            written.append(name)
    more = ", ..." if len(written) > 3 else ""
    print(f"{folder}: {len(written)} figures ({', '.join(written[:3])}{more})")
    return 0


def _workers(value: str) -> int:
    try:
        n = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 0, got {value!r}") from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 0, got {n}")
    return n


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("study", help="run a study (a grid or sample of scenario parameters "
                       "and seeds) on Dask into one table")  # fmt: skip
    p.add_argument("study", help="built-in study name (perimctl studies) or a .toml path")
    p.add_argument("--out", required=True, help="study folder (created; resumed if it holds "
                   "this study's parts)")  # fmt: skip
    p.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler "
                   "(default: a local cluster)")  # fmt: skip
    p.add_argument("--workers", type=_workers, default=None,
                   help=f"local worker processes (default {os.cpu_count()}; 0: no Dask)")
    p.add_argument("--format", choices=("parquet", "csv"), default="parquet")
    p.add_argument("--batch-size", type=_workers, default=None, help="runs per task")
    p.set_defaults(func=_cmd_study)
    q = sub.add_parser("studies", help="list the built-in studies")
    q.set_defaults(func=_cmd_studies)
    r = sub.add_parser("study-plot", help="the standard figures of a study folder")
    r.add_argument("dir", help="a study folder (perimctl study --out)")
    r.add_argument("--metric", action="append", help="metric to plot (repeatable; default all)")
    r.set_defaults(func=_cmd_plot)
