"""Reading one TOML value against its schema type, with one-line errors.

Each reader takes the source (file name), the key path of the value (for the
message) and the parsed value, and returns the checked value or raises
:class:`~perimctl.sim.scenario.errors.ScenarioError`. :func:`check_value` picks
the reader from a schema field's annotation (``float``, ``int``, ``bool``,
``str``, ``Literal[...]``, ``tuple[float, ...]``) and applies the bounds of its
:class:`~perimctl.sim.scenario.schema.KeyInfo` (a ``str`` key naming a part takes the
registered names of its kind, :func:`part_name`); :func:`check_setting` does that
for a named field of a schema record, :func:`part_params` for the keys of a part in the
table that names it.

Examples
--------
>>> import perimctl as pc
>>> from perimctl.sim.scenario.values import check_setting
>>> check_setting("f.toml", "simulation.dt", 1, pc.SimulationSettings, "dt")
1.0
>>> try:
...     check_setting("f.toml", "controller.xi", 1.5, pc.ControllerSettings, "xi")
... except pc.ScenarioError as err:
...     print(err)
f.toml: controller.xi: must be in (0, 1), got 1.5
"""

from __future__ import annotations

import math
import types
import warnings
from collections.abc import Mapping
from dataclasses import MISSING, fields
from functools import cache
from types import MappingProxyType
from typing import Any, Literal, Union, get_args, get_origin, get_type_hints

from ..._settings import KeyInfo, ModelSpec, freeze
from ...errors import InputError, PerimctlDeprecationWarning
from .errors import ScenarioError

__all__ = [
    "array_of_tables",
    "check_params",
    "check_setting",
    "check_value",
    "describe",
    "model_spec",
    "number",
    "part_name",
    "part_params",
    "rekeyed",
    "schema_of",
    "table",
    "text",
    "vector",
]


def describe(value: Any) -> str:
    """A parsed TOML value as the messages name it (``string 'x'``, ``an array``, ...)."""
    if isinstance(value, bool):
        return f"boolean {value!r}".lower()
    if isinstance(value, str):
        return f"string {value!r}"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "a table"
    return f"{type(value).__name__} {value!r}"


def number(src: str, key: str, value: Any) -> float:
    """A finite number (an integer is read as a float; a boolean is not a number)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(src, key, f"must be a number, got {describe(value)}")
    x = float(value)
    if not math.isfinite(x):
        raise ScenarioError(src, key, f"must be finite, got {value!r}")
    return x


def _integer(src: str, key: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ScenarioError(src, key, f"must be an integer, got {describe(value)}")
    return int(value)


def _boolean(src: str, key: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ScenarioError(src, key, f"must be true or false, got {describe(value)}")
    return value


def text(src: str, key: str, value: Any) -> str:
    """A non-empty string."""
    if not isinstance(value, str) or not value.strip():
        raise ScenarioError(src, key, f"must be a non-empty string, got {describe(value)}")
    return value


def _choice(
    src: str, key: str, value: Any, choices: tuple[str, ...], *, quoted: bool = False
) -> str:
    """One of ``choices`` (snake_case); the kebab-case spelling is read with a deprecation."""
    if isinstance(value, str) and value not in choices:
        snake = value.replace("-", "_")
        if snake in choices:
            warnings.warn(
                f"{src}: {key}: {value!r} is spelled {snake!r} now",
                PerimctlDeprecationWarning,
                stacklevel=2,
            )
            return snake
    if not isinstance(value, str) or value not in choices:
        names = ", ".join(map(repr, choices) if quoted else choices)
        raise ScenarioError(src, key, f"must be one of {names}, got {value!r}")
    return value


def part_name(src: str, key: str, value: Any, kind: str) -> str:
    """The name of a registered part of ``kind`` (:data:`perimctl.REGISTRY`).

    Examples
    --------
    >>> part_name("f.toml", "robots[0].model", "car", "vehicle")
    'car'
    >>> try:
    ...     part_name("f.toml", "robots[0].model", "hovercraft", "vehicle")
    ... except ScenarioError as err:
    ...     print(err)
    f.toml: robots[0].model: must be one of 'unicycle', 'drone', 'car', got 'hovercraft'
    """
    from ...registry import REGISTRY

    return _choice(src, key, value, REGISTRY.names(kind), quoted=True)


def vector(src: str, key: str, value: Any, n: int) -> tuple[float, ...]:
    """An array of ``n`` finite numbers, as a tuple."""
    if not isinstance(value, list):
        raise ScenarioError(src, key, f"must be an array of {n} numbers, got {describe(value)}")
    if len(value) != n:
        raise ScenarioError(src, key, f"must have {n} numbers, got {len(value)}")
    return tuple(number(src, f"{key}[{i}]", v) for i, v in enumerate(value))


def _bounded(src: str, key: str, x: float, info: KeyInfo) -> None:
    ok = (info.gt is None or x > info.gt) and (info.ge is None or x >= info.ge)
    ok = ok and (info.lt is None or x < info.lt) and (info.le is None or x <= info.le)
    if not ok:
        why = f" ({info.why})" if info.why else ""
        shown = repr(x) if isinstance(x, int) else f"{x:g}"
        raise ScenarioError(src, key, f"must be {info.bounds()}{why}, got {shown}")


def check_value(src: str, key: str, value: Any, hint: Any, info: KeyInfo | None = None) -> Any:
    """``value`` checked against the type ``hint`` and the bounds of ``info``.

    Parameters
    ----------
    src, key : str
        Source and key path named in the error message.
    value : object
        The parsed TOML value.
    hint : type
        ``float``, ``int``, ``bool``, ``str``, ``Literal[...]`` of strings or
        ``tuple[float, ...]`` of a fixed length.
    info : KeyInfo, optional
        Bounds of a number.

    Returns
    -------
    object
        The value (``float`` for a float key, a tuple for a vector).

    Raises
    ------
    ScenarioError
        The value does not fit; the message names ``key``.
    TypeError
        ``hint`` is none of the supported types (a schema error, not an input error).
    """
    origin = get_origin(hint)
    if origin in (Union, types.UnionType):  # ``X | None``: TOML has no null, absent is None
        args = [a for a in get_args(hint) if a is not type(None)]
        if len(args) == 1:
            return check_value(src, key, value, args[0], info)
    if hint is bool:
        return _boolean(src, key, value)
    if hint is str:
        if info is not None and info.part:
            return part_name(src, key, value, info.part)
        return text(src, key, value)
    if hint is ModelSpec:
        return model_spec(src, key, value)
    if origin is Literal:
        return _choice(src, key, value, get_args(hint))
    if origin is tuple:
        vec = vector(src, key, value, len(get_args(hint)))
        if info is not None:
            for i, x in enumerate(vec):
                _bounded(src, f"{key}[{i}]", x, info)
        return vec
    if hint is int:
        out: float = _integer(src, key, value)
    elif hint is float:
        out = number(src, key, value)
    else:
        raise TypeError(f"{key}: no reader for the schema type {hint!r}")
    if info is not None:
        _bounded(src, key, out, info)
    return out


@cache
def schema_of(cls: type) -> Mapping[str, tuple[Any, KeyInfo]]:
    """Key name -> (type, :class:`KeyInfo`) of a schema record, in field order (its fields
    with key metadata: a record's ``params``, the keys of a part, are not keys of its own).

    Resolving the annotations costs a fraction of a millisecond, so it is done once
    per record class (the classes are immutable).
    """
    hints = get_type_hints(cls)
    return MappingProxyType(
        {f.name: (hints[f.name], f.metadata["key"]) for f in fields(cls) if "key" in f.metadata}
    )


def check_setting(src: str, key: str, value: Any, record: Any, name: str) -> Any:
    """``value`` checked as field ``name`` of the schema record (class or instance) ``record``."""
    cls = record if isinstance(record, type) else type(record)
    hint, info = schema_of(cls)[name]
    return check_value(src, key, value, hint, info)


def check_params(src: str, key: str, spec: ModelSpec, record: type, *, what: str) -> dict[str, Any]:
    """The parameters of a ``{kind = ..., ...}`` table checked against its key record.

    Unknown and missing keys are errors, every given value is checked like a file key
    (type, bounds); a key typed :class:`~perimctl.sim.scenario.schema.ModelSpec` (a
    nested shape table) is passed on unchecked, for the builder. ``what`` names the
    family in messages (``"shape"``, ``"motion"``).

    Returns
    -------
    dict
        Keyword arguments of the generator or model (numbers as floats, vectors as tuples).
    """
    schema = schema_of(record)
    kwargs = spec.kwargs()
    for k in kwargs:
        if k not in schema:
            raise ScenarioError(
                src,
                f"{key}.{k}",
                f"unknown key for {what} {spec.kind!r} (allowed: {', '.join(schema) or 'none'})",
            )
    required = {
        f.name for f in fields(record) if f.default is MISSING and f.default_factory is MISSING
    }
    for k, (hint, info) in schema.items():
        if k not in kwargs:
            if k in required:
                raise ScenarioError(
                    src, f"{key}.{k}", f"missing (required by {what} {spec.kind!r})"
                )
        elif hint is not ModelSpec:
            kwargs[k] = check_value(src, f"{key}.{k}", kwargs[k], hint, info)
    return kwargs


def part_params(
    src: str,
    key: str,
    tbl: Mapping[str, Any],
    kind: str,
    name: str,
    *,
    own: Mapping[str, Any] | None = None,
    shared: bool = True,
) -> tuple[tuple[str, Any], ...]:
    """The keys of the part ``name`` of ``kind`` in the table ``tbl`` at ``key``, checked.

    ``own`` are the table's own keys (name -> (type, KeyInfo): a ``[[robots]]`` entry's
    ``name``, ``pose``, ...), checked by the caller and left out here. In a ``shared`` table
    (one of own keys and a part's) a key of any other registered part of the kind is
    accepted too, checked against that part's record and kept (only that part takes it);
    otherwise the table holds the part's keys only. A key of no part, or a key the part
    requires and the table lacks, is an error.

    Returns
    -------
    tuple of (str, value)
        The given part keys in file order (numbers as floats, vectors as tuples).
    """
    from ...registry import REGISTRY

    own = {} if own is None else own
    part = REGISTRY.get(kind, name)
    mine = schema_of(part.keys)
    clash = sorted(set(mine) & set(own))
    if clash:
        raise ScenarioError(
            src, f"{key}.{clash[0]}", f"is a key of the table and of {kind} {name!r} (the "
            f"part of {part.origin} must name its key otherwise)",
        )  # fmt: skip
    others: dict[str, tuple[Any, KeyInfo]] = {}
    if shared:
        for p in REGISTRY.parts(kind):
            for k, entry in schema_of(p.keys).items():
                if k not in own:
                    others.setdefault(k, entry)
    allowed = set(own) | set(mine) | set(others)
    table(src, key, dict(tbl), allowed)
    out = []
    for k, v in tbl.items():
        if k in own:
            continue
        hint, info = mine[k] if k in mine else others[k]
        out.append((k, check_value(src, f"{key}.{k}", v, hint, info)))
    for f in part.fields():
        if f.name not in tbl and f.default is MISSING and f.default_factory is MISSING:
            raise ScenarioError(src, f"{key}.{f.name}", f"missing (required by {kind} {name!r})")
    return tuple(out)


def rekeyed(src: str, key: str, err: InputError, names: Any) -> ScenarioError:
    """A part's error at the key path of the key it names.

    ``PinchMotion.stop: must be after start`` of the table at ``perimeters[0].motion``
    becomes ``perimeters[0].motion.stop: must be after start`` when ``stop`` is one of
    ``names`` (the part's keys); an error naming no key of the table keeps the table's path
    and the whole message.
    """
    name = err.field.rsplit(".", 1)[-1]
    if name in names:
        return ScenarioError(src, f"{key}.{name}", err.problem)
    return ScenarioError(src, key, str(err))


def table(src: str, key: str, value: Any, allowed: set[str] | None) -> dict[str, Any]:
    """A TOML table whose keys are all in ``allowed`` (None: any keys)."""
    if not isinstance(value, dict):
        raise ScenarioError(src, key, f"must be a table, got {describe(value)}")
    if allowed is not None:
        for k in value:
            if k not in allowed:
                path = f"{key}.{k}" if key else k
                raise ScenarioError(
                    src, path, f"unknown key (allowed: {', '.join(sorted(allowed))})"
                )
    return value


def array_of_tables(src: str, key: str, value: Any) -> list[dict[str, Any]]:
    """A non-empty ``[[key]]`` array of tables."""
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise ScenarioError(
            src, key, f"must be an array of tables ([[{key}]]), got {describe(value)}"
        )
    if not value:
        raise ScenarioError(src, key, "needs at least one entry")
    return value


def model_spec(src: str, key: str, value: Any) -> ModelSpec:
    """A ``{kind = "...", ...}`` table as a :class:`ModelSpec` (the parameters unchecked)."""
    tbl = table(src, key, value, None)
    if "kind" not in tbl:
        raise ScenarioError(src, f"{key}.kind", 'missing (e.g. kind = "circle")')
    kind = text(src, f"{key}.kind", tbl["kind"])
    return ModelSpec(kind, tuple((k, freeze(v)) for k, v in tbl.items() if k != "kind"))
