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
import re
from pathlib import Path
from typing import Any

__all__: list[str] = []


_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")
_HOST = re.compile(r"^(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9]([A-Za-z0-9.-]*[A-Za-z0-9])?)$")


def _check_scheduler(address: str | None) -> None:
    """Refuse a ``--scheduler`` that is not ``[scheme://]host:port`` (one line)."""
    from .spec import StudyError

    if address is None:
        return
    rest = address
    if "://" in address:
        scheme, rest = address.split("://", 1)
        if scheme not in _SCHEMES:
            raise StudyError("--scheduler", "", f"{address!r}: unknown protocol {scheme!r} "
                             f"(known: {', '.join(_SCHEMES)})")  # fmt: skip
    host, sep, port = rest.rpartition(":") if not rest.endswith("]") else (rest, "", "")
    if not sep:
        host, port = rest, ""
    # (a port is required: Dask's client knows no default one and raises for a bare host)
    if not _HOST.match(host) or not (port.isdigit() and 0 < int(port) < 65536):
        raise StudyError("--scheduler", "", f"{address!r} is not a scheduler address "
                         "([tcp://]host:port, e.g. tcp://127.0.0.1:8786)")  # fmt: skip


def _check_out(out: str) -> None:
    """Refuse an ``--out`` that cannot become a folder (one line, before any work): the
    folder itself (a study resumed) or its nearest existing parent must take new entries
    (:func:`perimctl._io.probe_folder`, which makes and removes a hidden folder)."""
    from .._io import probe_folder
    from .spec import StudyError

    path = Path(out)
    if path.exists() and not path.is_dir():
        raise StudyError("--out", "", f"{out} exists and is not a folder")
    parent = path.absolute()
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise StudyError("--out", "", f"{out} is under {parent}, a file, not a folder")
    probe_folder(parent, label="--out")


def _cmd_study(args: argparse.Namespace) -> int:
    from .runner import run_study
    from .spec import load_study

    _check_out(args.out)
    _check_scheduler(args.scheduler)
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


def _plot_name(parameter: str | None) -> str:
    return re.sub(r"[^A-Za-z0-9_]+", "_", parameter or "seed").strip("_") + ".png"


def _cmd_plot(args: argparse.Namespace) -> int:
    from .runner import _read_table, require_extra

    require_extra("pandas", "pyarrow")
    import json

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .._io import atomic_path
    from .metrics import METRICS
    from .plot import _constant_columns, study_figure
    from .spec import StudyError

    folder = Path(args.dir)
    table = next((folder / f"results.{x}" for x in ("parquet", "csv")
                  if (folder / f"results.{x}").is_file()), None)  # fmt: skip
    if table is None:
        raise StudyError(str(folder), "", "holds no results.parquet or results.csv")
    df = _read_table(table)
    meta: dict[str, Any] = {}
    if (folder / "study.json").is_file():
        try:
            meta = json.loads((folder / "study.json").read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError):
            raise StudyError(str(folder / "study.json"), "", "is not a study's description "
                             "(perimctl study writes it)") from None  # fmt: skip
    cols = list(df.columns)
    axes = meta.get("axes")
    if axes is None:  # the parameter columns lie between scenario and seed
        axes = cols[cols.index("scenario") + 1 : cols.index("seed")] \
            if {"scenario", "seed"} <= set(cols) else []  # fmt: skip
    metrics = args.metric or meta.get("metrics") or [m for m in METRICS if m in cols]
    missing = [m for m in [*metrics, *axes] if m not in cols]
    if missing:
        known = ", ".join(m for m in cols if m in METRICS)
        raise StudyError(str(table), "--metric" if missing[0] in metrics else "",
                         f"has no column {missing[0]!r} (its metrics: {known})")  # fmt: skip
    same_axes, _ = _constant_columns(df, axes)
    same, unmeasured = _constant_columns(df, metrics, by="scenario")
    skipped = [*same_axes, *same]
    if len(same) + len(unmeasured) == len(metrics):
        print(f"{folder}: no figures: every metric is the same in every run or never "
              f"measured ({', '.join(metrics)})")  # fmt: skip
        return 0
    study = meta.get("study") or (str(df["study"].iloc[0]) if "study" in cols and len(df)
                                  else folder.name)  # fmt: skip
    written = []
    for p in [a for a in axes if a not in same_axes] or [None]:
        fig = study_figure(df, p, metrics, study=study, skip=list(same_axes))
        name = _plot_name(p)
        with atomic_path(folder / name) as tmp:
            fig.savefig(tmp, dpi=100, format="png")
        plt.close(fig)
        written.append(name)
    more = ", ..." if len(written) > 3 else ""
    notes = [f"; same in every run of a scenario, not plotted: {', '.join(skipped)}"
             if skipped else "",
             f"; never measured, not plotted: {', '.join(unmeasured)}" if unmeasured else ""]
    print(f"{folder}: {len(written)} figure{'s' * (len(written) > 1)} "
          f"({', '.join(written[:3])}{more}){''.join(notes)}")  # fmt: skip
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
    r = sub.add_parser("study-plot", help="the standard figures of a study folder: one per "
                       "parameter, a panel per metric")  # fmt: skip
    r.add_argument("dir", help="a study folder (perimctl study --out)")
    r.add_argument("--metric", action="append", help="metric to plot (repeatable; default all "
                   "the study records)")  # fmt: skip
    r.set_defaults(func=_cmd_plot)
