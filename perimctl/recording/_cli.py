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
    """Check an MCAP target before any work: ``path`` as a Path.

    The one check of every command that writes a recording (``perimctl mcap``,
    ``simulate --mcap``, ``bridge --mcap``): the name ends with ``.mcap``, the target
    can be written atomically (:func:`perimctl._io.check_output_file`: no folder, its
    directory exists and is writable) and the ``mcap`` package is importable.

    Parameters
    ----------
    option : str
        The option or argument naming the target (``"--mcap"``, ``"OUT"``).
    path : str
        The target as given.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    perimctl.InputError
        One line naming ``option`` and the problem.
    """
    from .._io import check_output_file
    from ..errors import InputError

    p = Path(path)
    if p.suffix != ".mcap":
        raise InputError(option, f"{path!r} must end with .mcap")
    check_output_file(p, label=option)
    try:
        import mcap  # noqa: F401
    except ImportError:
        raise InputError(option, "needs the mcap package: pip install 'perimctl[ros]'") from None
    return p


def _cmd_mcap(args: argparse.Namespace) -> int:
    from ..sim.result import SimulationResult
    from .mcap import check_recordable, write_mcap

    out = check_target("OUT", args.out)
    res = SimulationResult.load(args.log)
    check_recordable(res, f"log {args.log!r}")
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
