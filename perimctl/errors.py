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

__all__ = ["CorruptFileError", "InputError", "PerimctlDeprecationWarning", "PerimctlError"]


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


class PerimctlDeprecationWarning(FutureWarning):
    """An input spelled in a way perimctl still reads but will stop reading.

    A :class:`FutureWarning` (shown by default, since its readers are the users of
    scenario files and commands, not only developers); the ``perimctl`` command prints it
    as one line, ``perimctl <command>: deprecated: <message>``.

    Examples
    --------
    >>> import warnings
    >>> import perimctl as pc
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     s = pc.load_scenario("patrol_2x6").with_overrides(transit="hazard-aware")
    >>> dict(s.navigation)["transit"], caught[0].category.__name__
    ('hazard_aware', 'PerimctlDeprecationWarning')
    """
