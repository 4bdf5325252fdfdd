"""Exception hierarchy shared by every part of the pipeline.

Every error raised for bad *user input* derives from :class:`PerimctlError`, so
the command line can turn it into one clear line and exit code 2 instead of a
traceback. Messages name the offending item (a perimeter, a robot, a key path)
and the problem.

Examples
--------
>>> import perimctl as pc
>>> try:
...     raise pc.InputError("robots[2].pose", "must have 3 finite numbers")
... except pc.PerimctlError as err:
...     print(err)
robots[2].pose: must have 3 finite numbers
"""

from __future__ import annotations

__all__ = ["CorruptFileError", "InputError", "PerimctlError"]


class PerimctlError(Exception):
    """Base class of all errors perimctl raises for invalid input."""


class InputError(PerimctlError, ValueError):
    """A named input field has an invalid value.

    Parameters
    ----------
    field : str
        Where the problem is (``"perimeter 'A'"``, ``"robots[2].pose"``, ``"xi"``).
    problem : str
        What is wrong with it, as a short phrase.
    """

    def __init__(self, field: str, problem: str) -> None:
        self.field = field
        self.problem = problem
        super().__init__(f"{field}: {problem}")


class CorruptFileError(InputError):
    """A file perimctl reads is truncated, corrupt, or not the kind of file expected.

    Parameters
    ----------
    what : str
        The file as the message names it (``"log 'runs/a/log.npz'"``).
    problem : str
        What is wrong (``"truncated or corrupt (not a readable .npz archive)"``).

    Examples
    --------
    >>> import perimctl as pc
    >>> print(pc.CorruptFileError("log 'a.npz'", "truncated or corrupt"))
    log 'a.npz': truncated or corrupt
    """
