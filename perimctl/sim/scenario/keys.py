"""The key table of scenario files, rendered from the schema and the registered parts.

:data:`SCENARIO_KEYS` lists every key of a file as ``(key path, unit, default,
meaning)``: the defaults are the schema records' field defaults (those of
:class:`perimctl.TrackerConfig` for ``[navigation]``) and those of the keys classes of
the registered parts (:data:`perimctl.REGISTRY`: the vehicle models, laws, planners,
avoidances, allocation policies, shapes and motions), the units, meanings and bounds their
:class:`~perimctl.sim.scenario.schema.KeyInfo` metadata. A key of a part is shown in the
table that names the part, its meaning starting with the parts that take it. :func:`readme_table`
renders it as the markdown table of the scenario guide, ``docs/guide/scenarios.md``
(between the
``<!-- scenario-keys:start -->`` and ``<!-- scenario-keys:end -->`` markers).
Regenerate that table after changing the schema with::

    python -m perimctl.sim.scenario --readme-table

(it prints the table; a test compares it with the guide).

Examples
--------
>>> from perimctl.sim.scenario.keys import SCENARIO_KEYS, readme_table
>>> SCENARIO_KEYS[1]
('simulation.duration', 's', '60', 'simulated time (in (0, 1e+09])')
>>> print(readme_table().splitlines()[3])
| `simulation.duration` | s | 60 | simulated time (in (0, 1e+09]) |
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping
from dataclasses import MISSING, Field, fields
from typing import TYPE_CHECKING, Any, Literal, get_origin, get_type_hints

from ..._settings import KeyInfo
from .schema import (
    AVOIDANCE_KIND_DOC,
    FILE_TABLES,
    FORMAT,
    NAVIGATION_DOCS,
    NamesPart,
    TransitSettings,
)

__all__ = ["SCENARIO_KEYS", "readme_table", "scenario_keys"]

Row = tuple[str, str, str, str]

if TYPE_CHECKING:
    #: Every key of a scenario file: (key path, unit, default, meaning) (module ``__getattr__``).
    SCENARIO_KEYS: tuple[Row, ...]

#: Prefix of the key paths of a table in the key table (arrays of tables are indexed).
_PREFIX = {"robots": "robots[i]", "perimeters": "perimeters[j]"}


def _value(x: Any) -> str:
    """A default as the table shows it (``60`` for 60.0, ``true``, ``pi/8`` via ``shown``)."""
    if isinstance(x, bool):
        return str(x).lower()
    if isinstance(x, tuple):
        return "[" + ", ".join(_value(v) for v in x) + "]"
    if isinstance(x, float):
        short = f"{x:g}"
        return short if float(short) == x else repr(x)
    return str(x)


def _meaning(info: KeyInfo, hint: Any) -> str:
    from ...registry import REGISTRY

    text = info.meaning
    if "<shape>" in text or "<motion>" in text:
        text = text.replace("<shape>", "|".join(REGISTRY.names("shape")))
        text = text.replace("<motion>", "|".join(REGISTRY.names("motion")))
    if info.part:  # the registered parts of the kind, with their summaries
        text += ", one of " + "; ".join(f"{p.name}: {p.summary}" for p in REGISTRY.parts(info.part))
    if info.aliases and get_origin(hint) is Literal:
        text += "; aliases: " + ", ".join(f"{a} = {n}" for a, n in info.aliases)
    rules = ", ".join(r for r in (info.bounds(), info.also) if r)
    if rules:
        text += f" ({rules}: {info.why})" if info.why else f" ({rules})"
    return text


def _default(info: KeyInfo, f: Field) -> str:
    if info.shown is not None:
        return info.shown
    if f.default is MISSING:
        return "required"
    alias = dict(info.aliases)
    if f.default in alias:
        return f"{alias[f.default]} (= {f.default})"
    return _value(f.default)


def _record_rows(prefix: str, cls: type) -> Iterator[Row]:
    """The rows of the keys of a record (its fields with key metadata)."""
    hints = get_type_hints(cls)
    for f in fields(cls):
        info = f.metadata.get("key")
        if isinstance(info, KeyInfo):
            yield (f"{prefix}.{f.name}", info.unit, _default(info, f),
                   _meaning(info, hints[f.name]))  # fmt: skip


def _part_rows(prefix: str, kind: str) -> Iterator[Row]:
    """The keys of the registered parts of ``kind`` in the table at ``prefix``.

    One row per key and variant: the parts whose record declares the key alike (unit,
    default, meaning) share a row, whose meaning starts with their names. The first variant
    of a key (in the order of the registry) is ``prefix.key``, another one
    ``prefix.key (part, ...)``.
    """
    from ...registry import REGISTRY

    variants: dict[str, list[tuple[tuple[str, str, str], list[str]]]] = {}
    for part in REGISTRY.parts(kind):
        for key, *row in _record_rows(prefix, part.keys):
            same = variants.setdefault(key, [])
            match = next((names for r, names in same if r == tuple(row)), None)
            if match is None:
                same.append(((row[0], row[1], row[2]), [part.name]))
            else:
                match.append(part.name)
    for key, same in variants.items():
        for i, ((unit, default, meaning), names) in enumerate(same):
            who = ", ".join(names)
            yield (key if i == 0 else f"{key} ({who})", unit, default, f"{who}: {meaning}")


def _config_rows(
    prefix: str, cls: type, docs: Mapping[str, KeyInfo], skip: tuple[str, ...] = ()
) -> Iterator[Row]:
    for f in fields(cls):
        if f.name in skip:
            continue
        info = docs[f.name]
        if info.shown is not None:
            default = info.shown
        elif f.default is not MISSING:
            default = _value(f.default)
        else:
            default = "-"
        yield (f"{prefix}.{f.name}", info.unit, default, info.meaning)


def scenario_keys() -> tuple[Row, ...]:
    """Every key of a scenario file: ``(key path, unit, default, meaning)``, in table order.

    The keys of the parts are those of the parts registered now (:data:`perimctl.REGISTRY`,
    plug-ins included).

    Raises
    ------
    KeyError
        A field of :class:`perimctl.TrackerConfig` has no entry in ``NAVIGATION_DOCS``
        (document it there).
    """
    from ...navigation import TrackerConfig

    rows = [("format", "-", FORMAT, "file format version; a file without it is read as version 1")]
    for name, cls in FILE_TABLES.items():
        if cls is None:
            rows += _config_rows("navigation", TrackerConfig, NAVIGATION_DOCS, skip=("speed",))
            k = AVOIDANCE_KIND_DOC
            rows.append(("navigation.avoidance.kind", k.unit, "potential", _meaning(k, str)))
            rows += _part_rows("navigation.avoidance", "avoidance")
            rows += _record_rows("navigation", TransitSettings)
            rows += _part_rows("navigation.planner", "transit")
            continue
        prefix = _PREFIX.get(name, name)
        rows += _record_rows(prefix, cls)
        if issubclass(cls, NamesPart):
            rows += _part_rows(prefix, cls.KIND)
        elif name == "perimeters":
            rows += _part_rows(f"{prefix}.shape", "shape")
            rows += _part_rows(f"{prefix}.motion", "motion")
    return tuple(rows)


def __getattr__(name: str) -> Any:
    """``SCENARIO_KEYS``: :func:`scenario_keys` at the first access (PEP 562; the package's
    parts and the installed plug-ins'), then kept in the module's globals. A part registered
    later in the process is in :func:`scenario_keys` and :func:`readme_table`."""
    if name == "SCENARIO_KEYS":
        keys = globals()[name] = scenario_keys()
        return keys
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def readme_table(keys: tuple[Row, ...] | None = None) -> str:
    """The markdown key table of the scenario guide (no trailing newline; ``keys`` default:
    :func:`scenario_keys`).

    Examples
    --------
    >>> readme_table().splitlines()[:2]
    ['| key | unit | default | meaning |', '|---|---|---|---|']
    """

    def cell(s: str) -> str:
        return s.replace("|", "\\|")

    def code(s: str) -> str:
        if s in ("-", "required") or s[:1].isdigit():
            return s
        alias = re.fullmatch(r"(\S+) \(= (\S+)\)", s)
        return f"`{alias[1]}` (= `{alias[2]}`)" if alias else f"`{s}`"

    lines = ["| key | unit | default | meaning |", "|---|---|---|---|"]
    for key, unit, default, meaning in scenario_keys() if keys is None else keys:
        lines.append(f"| `{key}` | {cell(unit)} | {cell(code(default))} | {cell(meaning)} |")
    return "\n".join(lines)
