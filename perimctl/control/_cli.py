"""The ``perimctl design`` command: design and verify the tracking controller at a point.

Examples
--------
>>> from perimctl.cli import main
>>> main(["design", "--xi", "0.7", "--wn", "1.0", "--vd", "0.4", "--wd", "0.1", "--json"])
... # doctest: +ELLIPSIS
{"xi": 0.7, "wn": 1.0, "vd": 0.4, "wd": 0.1, "k1": 1.4, "k2": 2.475..., "k3": 1.4, ...}
0
"""

from __future__ import annotations

import argparse
import json

__all__ = ["register"]


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``design`` command to the ``perimctl`` parser.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``parser.add_subparsers()``.

    Returns
    -------
    argparse.ArgumentParser
        The ``design`` sub-parser (its ``func`` default runs the command).
    """
    p = subparsers.add_parser(
        "design",
        help="design the tracking controller at an operating point and verify it (Sec. 3.3.4)",
        description=(
            "Compute the gains k1, k2, k3 (Eq. 3.21-3.22, signed v_d) that place the poles of "
            "the linearised tracking loop (Eq. 3.16) at the roots of Eq. 3.17, and verify them "
            "with python-control: eigenvalues, ct.place, ct.damp, margin, Lyapunov. Exit code "
            "0 if every check passes, 1 if one fails, 2 for invalid parameters."
        ),
    )
    p.add_argument("--xi", type=float, default=0.7, help="damping ratio in (0, 1) [0.7]")
    p.add_argument("--wn", type=float, default=1.0, help="natural frequency > |w_d| [1.0]")
    p.add_argument("--vd", type=float, required=True, help="feed-forward v_d (m/s), non-zero")
    p.add_argument("--wd", type=float, required=True, help="feed-forward w_d (rad/s)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_run)
    return p


def _run(args: argparse.Namespace) -> int:
    from .verify import verify_design

    result = verify_design(xi=args.xi, wn=args.wn, vd=args.vd, wd=args.wd)
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(result.summary())
    return 0 if result.passed else 1
