"""``perimctl mcap LOG.npz OUT.mcap``: convert a saved simulation log to an MCAP recording.

Examples
--------
>>> from perimctl.cli import main
>>> main(["mcap", "runs/x/log.npz", "x.mcap"])  # doctest: +SKIP
"""

from __future__ import annotations

import argparse
from pathlib import Path

__all__: list[str] = []


def check_target(option: str, path: str) -> Path:
    """``path`` as a Path whose directory exists, the ``mcap`` package importable."""
    from ..errors import InputError

    p = Path(path)
    if p.suffix != ".mcap":
        raise InputError(option, f"{path!r} must end with .mcap")
    if not p.parent.is_dir():
        raise InputError(option, f"directory {str(p.parent)!r} does not exist")
    try:
        import mcap  # noqa: F401
    except ImportError:
        raise InputError(option, "needs the mcap package: pip install 'perimctl[ros]'") from None
    return p


def _cmd_mcap(args: argparse.Namespace) -> int:
    from ..sim.result import SimulationResult
    from .mcap import write_mcap

    out = check_target("OUT", args.out)
    res = SimulationResult.load(args.log)
    write_mcap(out, res)
    print(f"{args.log}: {res.n_robots} robots, {res.duration:g} s -> {out}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``mcap`` command to the ``perimctl`` parser."""
    p = subparsers.add_parser(
        "mcap",
        help="convert a simulation log (log.npz) to an MCAP recording for Foxglove",
        description="Write a log.npz of `perimctl simulate` as an MCAP file Foxglove opens.",
    )
    p.add_argument("log", metavar="LOG.npz", help="log written by perimctl simulate")
    p.add_argument("out", metavar="OUT.mcap", help="MCAP file to write")
    p.set_defaults(func=_cmd_mcap)
