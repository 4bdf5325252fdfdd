"""Scenario I/O: TOML text, parsed dicts, files and the built-in scenarios.

The built-in scenarios are the ``.toml`` files of ``perimctl/sim/scenarios/``; a
file's description is its leading comment block (the first line is what
``perimctl scenarios`` shows). Files are read with the standard library's
:mod:`tomllib`.

Examples
--------
>>> import perimctl as pc
>>> sc = pc.load_scenario("single_circle")
>>> sc.name, sc.format
('single_circle', 'perimctl-scenario/1')
>>> pc.list_scenarios()["collision_course"]
'Two robots meet head-on on the same circle; avoidance must keep them apart.'
"""

from __future__ import annotations

import tomllib
from importlib import resources
from importlib.abc import Traversable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .errors import ScenarioError

if TYPE_CHECKING:
    from .schema import Scenario
    from .validate import validate_scenario

__all__ = [
    "builtin_dir",
    "catalogue",
    "description_of",
    "first_sentence",
    "list_scenarios",
    "load_scenario",
    "scenario_from_dict",
    "scenario_from_toml",
]


def description_of(text: str) -> str:
    """The leading comment block of a TOML text, without the ``#`` marks."""
    lines = []
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("#"):
            lines.append(s.lstrip("#").strip())
        elif s:
            break
        elif lines:
            break
    return "\n".join(lines).strip()


if TYPE_CHECKING:
    scenario_from_dict = validate_scenario
    """Validate a parsed scenario (the dict :func:`tomllib.loads` returns); see
    :func:`perimctl.sim.scenario.validate.validate_scenario`."""
else:

    def __getattr__(name: str) -> Any:
        """``scenario_from_dict``: :func:`~perimctl.sim.scenario.validate.validate_scenario`,
        imported on first use (PEP 562) so that listing the built-in scenarios
        (:func:`list_scenarios`) imports neither the schema nor numpy; then cached in the
        module's globals."""
        if name == "scenario_from_dict":
            from .validate import validate_scenario

            globals()[name] = validate_scenario
            return validate_scenario
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def scenario_from_toml(
    text: str, *, source: str = "<scenario>", name: str | None = None, check_paths: bool = True
) -> Scenario:
    """Parse and validate TOML text (see :func:`scenario_from_dict`).

    The leading comment block becomes :attr:`Scenario.description`.

    Examples
    --------
    >>> import perimctl as pc
    >>> try:
    ...     pc.scenario_from_toml("[simulation]\\ndt = 0\\n", source="bad.toml")
    ... except pc.ScenarioError as err:
    ...     print(err)
    bad.toml: simulation.dt: must be > 0, got 0
    """
    text = text.removeprefix("\ufeff")  # a byte-order mark is not part of the TOML
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(source, "", f"invalid TOML: {' '.join(str(err).split())}") from None
    from .validate import validate_scenario

    return validate_scenario(
        data, source=source, name=name, description=description_of(text), check_paths=check_paths
    )


def builtin_dir() -> Traversable:
    """The directory of the built-in scenario files (package data)."""
    return resources.files("perimctl.sim") / "scenarios"


def list_scenarios() -> dict[str, str]:
    """Built-in scenarios: name -> first sentence of its description, sorted by name.

    Examples
    --------
    >>> import perimctl as pc
    >>> pc.list_scenarios()["collision_course"]
    'Two robots meet head-on on the same circle; avoidance must keep them apart.'
    """
    return catalogue(builtin_dir())


def catalogue(folder: Traversable) -> dict[str, str]:
    """The ``.toml`` files of ``folder``: stem -> first sentence of its description, by name.

    (The built-in scenarios and the built-in studies are listed this way.)
    """
    out = {}
    for entry in sorted(folder.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            desc = description_of(entry.read_text(encoding="utf-8"))
            out[entry.name[:-5]] = first_sentence(desc)
    return out


def first_sentence(text: str) -> str:
    r"""The first sentence of the first paragraph of ``text``, its lines joined.

    A sentence ends at a full stop, question or exclamation mark outside parentheses,
    followed by the end or by white space and a capital letter (so ``Sec. 4.2`` and
    ``(e.g. x)`` do not end one); with no such end the whole paragraph is returned.

    Examples
    --------
    >>> first_sentence("Experiment 1 (thesis Sec. 4.2, Figs. 4.3-4.5): a circle\n"
    ...                "expands. Second sentence.\n\nNext paragraph.")
    'Experiment 1 (thesis Sec. 4.2, Figs. 4.3-4.5): a circle expands.'
    >>> first_sentence("No full stop at all")
    'No full stop at all'
    """
    paragraph = " ".join(text.strip().split("\n\n")[0].split())
    depth = 0
    for i, ch in enumerate(paragraph):
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth = max(0, depth - 1)
        elif ch in ".?!" and depth == 0:
            rest = paragraph[i + 1 :]
            if not rest or (rest[0] == " " and rest[1:2].isupper()):
                return paragraph[: i + 1]
    return paragraph


def load_scenario(name_or_path: str | Path, *, check_paths: bool = True) -> Scenario:
    """Load and validate a scenario: a built-in name or a path to a ``.toml`` file.

    A bare name (no ``.toml`` suffix, no directory part) that is a built-in scenario
    means the built-in one, even when the working directory holds a file or folder of
    that name: write ``./name`` for a local file. A file may start with a UTF-8
    byte-order mark.

    Parameters
    ----------
    name_or_path : str or Path
        ``"single_circle"`` (see :func:`list_scenarios`) or a file path.
    check_paths : bool
        See :func:`scenario_from_dict`.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        One line naming the file, the key path and the problem.

    Examples
    --------
    >>> import perimctl as pc
    >>> sc = pc.load_scenario("single_circle")
    >>> sc.name, len(sc.robots), sc.simulation.dt
    ('single_circle', 1, 0.05)
    """
    arg = str(name_or_path)
    path = Path(arg)
    entry = builtin_dir() / f"{arg}.toml"
    looks_like_path = path.suffix == ".toml" or "/" in arg or "\\" in arg
    if not looks_like_path and entry.is_file():  # a built-in name wins over a local file
        return scenario_from_toml(
            entry.read_text(encoding="utf-8"),
            source=f"{arg}.toml",
            name=arg,
            check_paths=check_paths,
        )
    if looks_like_path or path.exists():
        if path.is_dir():
            raise ScenarioError(arg, "", "is a directory, not a scenario file (.toml)")
        if not path.is_file():
            raise ScenarioError(arg, "", "no such scenario file")
        try:
            raw = path.read_bytes()
            text = raw.decode("utf-8-sig")  # a byte-order mark is not part of the TOML
        except OSError as err:
            raise ScenarioError(arg, "", f"cannot read: {err.strerror or err}") from None
        except UnicodeDecodeError as err:
            raise ScenarioError(
                arg, "", f"is not UTF-8 text (byte {err.start}: {raw[err.start]:#04x})"
            ) from None
        return scenario_from_toml(text, source=arg, name=path.stem, check_paths=check_paths)
    known = ", ".join(list_scenarios())
    raise ScenarioError(arg, "", f"no such built-in scenario or file (built-ins: {known})")
