"""Ctrl-C while the ``perimctl`` command is still importing the package: one line, exit 130.

Importing perimctl (numpy, scipy, numba, shapely, matplotlib) takes a second or two
before :func:`perimctl.cli.main` can catch anything; an interrupt in that window would
print a ``KeyboardInterrupt`` traceback. :func:`guard` -- run when this module is
imported, the first import of the package's ``__init__`` -- installs, *only when this
process is the perimctl command*
(``python -m perimctl`` or the ``perimctl`` console script, told apart from any other
program by its command line) and Ctrl-C has Python's default handler, a SIGINT handler
that prints ``perimctl: interrupted`` and ends the process with status 130;
:func:`release` -- called by :func:`perimctl.cli.main` inside the block that handles
Ctrl-C itself -- puts Python's default handler back. In every other process (a library
user, the tests, a notebook) both do nothing.

Examples
--------
>>> from perimctl import _startup
>>> _startup.launched_as_cli(["python", "-c", "import perimctl"], "python")
False
>>> _startup.launched_as_cli(["python", "-m", "perimctl", "simulate"], "-m")
True
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["guard", "launched_as_cli", "release"]


def launched_as_cli(orig_argv: Sequence[str], argv0: str) -> bool:
    """Whether the command line is ``python -m perimctl ...`` or the ``perimctl`` script."""
    args = list(orig_argv)
    if "-m" in args[1:] and args.index("-m") + 1 < len(args):
        return args[args.index("-m") + 1] == "perimctl"
    return Path(argv0).name.removesuffix(".exe") == "perimctl"


def _interrupted(signum: int, frame: Any) -> None:  # pragma: no cover - runs in a subprocess
    try:
        sys.stderr.write("perimctl: interrupted\n")
        sys.stderr.flush()
    finally:
        os._exit(130)


def guard() -> None:
    """Install the start-up SIGINT handler if this process is the perimctl command."""
    if not launched_as_cli(getattr(sys, "orig_argv", sys.argv), sys.argv[0]):
        return
    try:
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            signal.signal(signal.SIGINT, _interrupted)
    except ValueError:  # not the main thread
        pass


def release() -> None:
    """Undo :func:`guard` (Ctrl-C raises ``KeyboardInterrupt`` again); else do nothing."""
    try:
        if signal.getsignal(signal.SIGINT) is _interrupted:
            signal.signal(signal.SIGINT, signal.default_int_handler)
    except ValueError:  # not the main thread
        pass


guard()
