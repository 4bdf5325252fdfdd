"""The ``perimctl`` command's start-up: Ctrl-C while importing (one line, exit 130), one
BLAS thread.

Importing :mod:`perimctl.cli` takes a moment (a fraction of a second: the package loads its
subpackages on first use, inside :func:`perimctl.cli.main`) before ``main`` can catch
anything; an interrupt in that window would print a ``KeyboardInterrupt`` traceback.
:func:`guard` -- run when this module is imported, the first import of the package's
``__init__`` -- installs, *only when this process is the perimctl command*
(``python -m perimctl`` or the ``perimctl`` console script, told apart from any other
program by its command line) and Ctrl-C has Python's default handler, a SIGINT handler
that prints ``perimctl: interrupted`` and ends the process with status 130;
:func:`release` -- called by :func:`perimctl.cli.main` inside the block that handles
Ctrl-C itself -- puts Python's default handler back. In every other process (a library
user, the tests, a notebook) both do nothing.

The command also sets the BLAS thread counts of :data:`SERIAL_BLAS` to one before numpy
loads, unless the environment sets them (:func:`blas_defaults`): the same seed then gives
the same bits as ``make figures`` and ``make test``, which set them too.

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
from collections.abc import Container, Mapping, Sequence
from pathlib import Path
from typing import Any

__all__ = ["SERIAL_BLAS", "blas_defaults", "guard", "launched_as_cli", "release"]

#: The BLAS thread counts the perimctl command sets to 1 (when not set) before numpy loads.
#: Threaded LAPACK solves of 100 samples or more round differently from serial ones (a
#: split's fresh fit then differs in the last bits, and so does the run after it), and
#: the many tiny solves of a simulation are faster on one thread.
SERIAL_BLAS = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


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


def blas_defaults(environ: Mapping[str, str], modules: Container[str]) -> dict[str, str]:
    """The variables of :data:`SERIAL_BLAS` to set to ``"1"``: those not in ``environ``,
    while numpy is not in ``modules`` (BLAS reads them once, when it loads).

    Examples
    --------
    >>> from perimctl._startup import blas_defaults
    >>> blas_defaults({"MKL_NUM_THREADS": "4"}, {"sys"})
    {'OPENBLAS_NUM_THREADS': '1'}
    >>> blas_defaults({}, {"numpy"})
    {}
    """
    if "numpy" in modules:
        return {}
    return {name: "1" for name in SERIAL_BLAS if name not in environ}


def guard() -> None:
    """If this process is the perimctl command: one BLAS thread unless the environment
    says otherwise (:data:`SERIAL_BLAS`), and the start-up SIGINT handler."""
    if not launched_as_cli(getattr(sys, "orig_argv", sys.argv), sys.argv[0]):
        return
    os.environ.update(blas_defaults(os.environ, sys.modules))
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
