"""Command-line interface: ``perimctl <command> ...``.

Each part of the pipeline that offers commands has a private ``_cli`` module
with ``register(subparsers)``; this module only assembles them and turns every
:class:`~perimctl.errors.PerimctlError` into one line on stderr and exit code 2.

Examples
--------
>>> from perimctl.cli import main
>>> main(["--version"])  # doctest: +SKIP
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from collections.abc import Callable, Sequence
from typing import Any

from . import _startup
from .errors import PerimctlDeprecationWarning, PerimctlError

__all__ = ["build_parser", "main"]

#: Modules contributing subcommands, in the order ``--help`` lists them.
_COMMAND_MODULES = (
    "perimctl.control._cli",
    "perimctl.sim._cli",
    "perimctl.study._cli",
    "perimctl.bridge._cli",
    "perimctl.recording._cli",
)


class _Parser(argparse.ArgumentParser):
    """Argument parser whose usage errors exit with code 2 and one line."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The full ``perimctl`` argument parser."""
    from . import __version__

    parser = _Parser(prog="perimctl", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"perimctl {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in _COMMAND_MODULES:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as err:
            if err.name != name:
                raise
            continue
        mod.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the process exit code.

    A :class:`~perimctl.errors.PerimctlError` is one line on stderr and exit code 2;
    Ctrl-C at any moment (building the parser, loading, simulating, writing) is the
    line ``perimctl <command>: interrupted`` and exit code 130 (128 + SIGINT).
    """
    command = ""
    try:
        _startup.release()  # from here on, Ctrl-C is handled below
        parser = build_parser()
        args = parser.parse_args(argv)
        command = args.command
        with warnings.catch_warnings():
            warnings.showwarning = _deprecation_line(command, warnings.showwarning)
            return int(args.func(args) or 0)
    except PerimctlError as err:
        print(f"perimctl {command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return _interrupted(command)


def _deprecation_line(command: str, show: Callable[..., None]) -> Callable[..., None]:
    """``warnings.showwarning`` that prints a deprecated spelling as one line on stderr."""

    def one_line(message: Any, category: type[Warning], *args: Any, **kwargs: Any) -> None:
        if issubclass(category, PerimctlDeprecationWarning):
            print(f"perimctl {command}: deprecated: {message}", file=sys.stderr)
        else:
            show(message, category, *args, **kwargs)

    return one_line


def _interrupted(command: str) -> int:
    """Report Ctrl-C in one line; exit code 130.

    CPython marks a ``KeyboardInterrupt`` that leaves code ``exec`` ran from a string
    (scipy runs ``exec("from numpy import *")`` while it is imported) as unhandled, even
    when it is caught later, and ``python -m perimctl`` then ends by SIGINT (status -2 to
    a parent process) instead of with the code returned here. Every such evaluation first
    clears the mark, so an empty one forgets it.
    """
    exec("")  # (see above: forget an interrupt that escaped an exec, it is handled here)
    print(f"perimctl{' ' + command if command else ''}: interrupted", file=sys.stderr)
    return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
