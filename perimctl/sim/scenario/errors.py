"""The one error of scenario files: ``<file>: <key path>: <problem>`` on one line.

Examples
--------
>>> import perimctl as pc
>>> print(pc.ScenarioError("bad.toml", "robots[2].pose", "must have 3 numbers, got 2"))
bad.toml: robots[2].pose: must have 3 numbers, got 2
>>> isinstance(pc.ScenarioError("bad.toml", "", "invalid TOML"), pc.InputError)
True
"""

from __future__ import annotations

from ...errors import InputError

__all__ = ["ScenarioError"]


class ScenarioError(InputError):
    """A scenario file is invalid.

    The command line catches it (an :class:`~perimctl.InputError`) and exits with
    status 2 after printing the one-line message.

    Parameters
    ----------
    source : str
        The file (or built-in name) the scenario came from.
    key : str
        Key path of the offending item, e.g. ``"robots[2].pose"`` (may be empty
        when the whole file is at fault).
    problem : str
        What is wrong, as a short phrase.
    """

    def __init__(self, source: str, key: str, problem: str) -> None:
        self.source = source
        self.key = key
        super().__init__(f"{source}: {key}" if key else source, problem)
