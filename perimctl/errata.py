"""The errata: where the thesis (the specification) is wrong or ambiguous.

Each part of the pipeline records its findings as immutable :class:`Erratum`
entries in its own ``errata`` module (``perimctl.perimeter.errata``,
``perimctl.control.errata``, ...). :func:`all_errata` collects them in thesis
order; the notebooks show the ones of their section and the report renders all
of them with :func:`to_markdown`.

Examples
--------
>>> import perimctl as pc
>>> e = pc.Erratum(id="X", where="Eq. 9.9", printed="a = b", correct="a = c",
...                evidence="derived", status="corrected")
>>> print(pc.errata.to_markdown([e]).splitlines()[0])
| id | where | printed | correct | evidence | status |
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Iterable
from dataclasses import dataclass

__all__ = ["KINDS", "Erratum", "all_errata", "errata_for", "to_markdown"]

#: Subpackages that may define an ``errata`` module with an ``ERRATA`` tuple.
_SOURCES = ("perimeter", "control", "allocation", "navigation", "sim", "figures")

#: What an entry records: an error or ambiguity of the thesis, or a design addition of
#: ours that the thesis does not have (it changes or extends the method, the thesis is not
#: wrong there).
KINDS = ("thesis", "design")


@dataclass(frozen=True)
class Erratum:
    """One discrepancy between the thesis and a verified implementation.

    Attributes
    ----------
    id : str
        Short stable identifier, e.g. ``"E3.20"``.
    where : str
        Thesis location: equation, algorithm or section (``"Eq. 3.20"``).
    printed : str
        What the thesis says.
    correct : str
        What is correct (and implemented).
    evidence : str
        How we know: derivation, counter-example, the test that demonstrates it.
    status : str
        ``"corrected"`` (implemented the correct form), ``"clarified"``
        (ambiguity resolved, choice documented), ``"both"`` (correct form is
        the default, thesis form kept as an option for reproduction) or ``"changed"``
        (a different rule than the thesis's, not a correction of it).
    kind : str
        ``"thesis"`` (default): the thesis is wrong or ambiguous here. ``"design"``: an
        addition of ours (a safety layer, a governor, a simulation detail) that the thesis
        does not describe; recorded so a reader knows where the implementation goes beyond
        the text, but not an error of the thesis.
    """

    id: str
    where: str
    printed: str
    correct: str
    evidence: str
    status: str = "corrected"
    kind: str = "thesis"


def _sort_key(e: Erratum) -> tuple:
    nums = [int(n) for n in re.findall(r"\d+", e.where)] or [999]
    return (nums, e.id)


def all_errata() -> tuple[Erratum, ...]:
    """Every recorded erratum of every part of the pipeline, in thesis order.

    Returns
    -------
    tuple of Erratum
    """
    found: list[Erratum] = []
    for name in _SOURCES:
        try:
            mod = importlib.import_module(f"perimctl.{name}.errata")
        except ModuleNotFoundError:
            continue
        found.extend(getattr(mod, "ERRATA", ()))
    return tuple(sorted(found, key=_sort_key))


def errata_for(where: str) -> tuple[Erratum, ...]:
    """The errata whose location contains ``where`` (e.g. ``"3.3.4"`` or ``"Eq. 3.2"``)."""
    return tuple(e for e in all_errata() if where in e.where or where in e.id)


def _cell(text: str) -> str:
    return text.replace("|", r"\|").replace("\n", " ")


def to_markdown(errata: Iterable[Erratum] | None = None, *, kind: str | None = None) -> str:
    """Render errata as a Markdown table (all of them by default; only ``kind`` if given)."""
    rows = all_errata() if errata is None else tuple(errata)
    if kind is not None:
        rows = tuple(e for e in rows if e.kind == kind)
    lines = [
        "| id | where | printed | correct | evidence | status |",
        "|---|---|---|---|---|---|",
    ]
    for e in rows:
        cells = (e.id, e.where, e.printed, e.correct, e.evidence, e.status)
        lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    return "\n".join(lines)
