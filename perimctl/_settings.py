"""The schema of one key: a dataclass field with a default, a meaning, a unit and bounds.

Every key of a scenario file is a field of a frozen dataclass: the tables of the file
(:mod:`perimctl.sim.scenario.schema`) and the *keys classes* of the parts a file names
(:mod:`perimctl.registry`: a vehicle model, a tracking law, a shape generator, ...). A
field's default is the key's default; its metadata, a :class:`KeyInfo` attached with
:func:`setting` (or :func:`key_doc` for a key without a default), holds the unit, the
meaning and the bounds of the value. The scenario validator checks a file against these
fields and the key table of the scenario guide is rendered from them. The value type of a
key is its annotation: ``float``, ``int``, ``bool``, ``str``, a ``Literal`` of choices,
``tuple[float, ...]`` of a fixed length (each entry within the bounds), ``X | None`` (absent
from the file: None) or :class:`ModelSpec` (a nested ``{kind = ..., ...}`` table of a
shape).

This module imports nothing but the standard library, so that the modules defining parts
declare their keys without importing the scenario package.

Examples
--------
>>> from dataclasses import dataclass
>>> from perimctl._settings import key_info, setting
>>> @dataclass(frozen=True)
... class LagKeys:
...     lag: float = setting(0.0, "velocity time constant (0: none)", unit="s", ge=0)
>>> LagKeys().lag, key_info(LagKeys, "lag").unit, key_info(LagKeys, "lag").bounds()
(0.0, 's', '>= 0')
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, TypeVar

__all__ = ["KeyInfo", "ModelSpec", "freeze", "key_doc", "key_info", "setting", "thaw"]

_T = TypeVar("_T")


@dataclass(frozen=True)
class KeyInfo:
    """What the schema says about one key besides its type and default.

    Attributes
    ----------
    meaning : str
        One phrase for the key table.
    unit : str
        Unit of the value (``"-"``: none).
    gt, ge, lt, le : float or None
        Bounds of a number: ``> gt``, ``>= ge``, ``< lt``, ``<= le`` (an upper
        bound is also how a resource limit is declared).
    why : str
        Reason shown after a violated bound, e.g. ``"C2 paths need degree 3+"``.
    shown : str or None
        The default as the key table shows it, when not the value itself
        (``"pi/8"``, ``"robot<i>"``, ``"required"``).
    aliases : tuple of (str, str)
        ``(alias, name)`` pairs of a choice key: the alias is accepted and means
        the same as ``name``.
    also : str
        A rule relating the key to others (``"<= duration"``), for the key table;
        :mod:`~perimctl.sim.scenario.validate` checks it.
    part : str
        For a key whose value names a part (``[[robots]] model``, ``[controller] law``,
        ...): the kind of part (:data:`perimctl.registry.KINDS`); its values are the
        registered names of that kind.
    """

    meaning: str
    unit: str = "-"
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    why: str = ""
    shown: str | None = None
    aliases: tuple[tuple[str, str], ...] = ()
    also: str = ""
    le: float | None = None
    part: str = ""

    def bounds(self) -> str:
        """The bounds as a phrase (``"> 0"``, ``"in (0, 1)"``, ``">= 3"``; empty if none).

        Examples
        --------
        >>> KeyInfo("m", gt=0).bounds(), KeyInfo("-", ge=16).bounds()
        ('> 0', '>= 16')
        >>> KeyInfo("-", gt=0, le=5).bounds()
        'in (0, 5]'
        """
        lo = f"({self.gt:g}" if self.gt is not None else None
        lo = f"[{self.ge:g}" if lo is None and self.ge is not None else lo
        hi = f"{self.lt:g})" if self.lt is not None else None
        hi = f"{self.le:g}]" if hi is None and self.le is not None else hi
        if lo is not None and hi is not None:
            return f"in {lo}, {hi}"
        parts = []
        if self.gt is not None:
            parts.append(f"> {self.gt:g}")
        if self.ge is not None:
            parts.append(f">= {self.ge:g}")
        if self.lt is not None:
            parts.append(f"< {self.lt:g}")
        if self.le is not None:
            parts.append(f"<= {self.le:g}")
        return ", ".join(parts)


def setting(
    default: _T,
    meaning: str,
    *,
    unit: str = "-",
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    why: str = "",
    shown: str | None = None,
    aliases: tuple[tuple[str, str], ...] = (),
    also: str = "",
    part: str = "",
) -> _T:
    """A dataclass field with a default and its :class:`KeyInfo` (the schema of one key).

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> @dataclass(frozen=True)
    ... class T:
    ...     step: float = setting(0.1, "a step", unit="s", gt=0)
    >>> T().step, key_info(T, "step").bounds()
    (0.1, '> 0')
    """
    info = KeyInfo(meaning, unit, gt, ge, lt, why, shown, aliases, also, le, part)
    out: Any = field(default=default, metadata={"key": info})  # typed as the default for mypy
    return out


def key_doc(
    meaning: str,
    *,
    unit: str = "-",
    shown: str = "required",
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
) -> dict[str, KeyInfo]:
    """Field metadata of a key without a default: ``field(metadata=key_doc(...))``.

    ``shown`` is the default the key table shows (``"required"``; a reader may fill one
    in per entry, e.g. ``robot<i>``).

    Examples
    --------
    >>> from dataclasses import dataclass, field
    >>> @dataclass(frozen=True)
    ... class T:
    ...     speed: float = field(metadata=key_doc("largest speed", unit="m/s", ge=0))
    >>> key_info(T, "speed").shown, key_info(T, "speed").bounds()
    ('required', '>= 0')
    """
    return {"key": KeyInfo(meaning, unit, gt=gt, ge=ge, lt=lt, le=le, shown=shown)}


def key_info(cls: type, name: str) -> KeyInfo:
    """The :class:`KeyInfo` of field ``name`` of the schema record ``cls``.

    Raises
    ------
    KeyError
        The field does not exist or has no key metadata.
    """
    for f in fields(cls):
        if f.name == name:
            info = f.metadata.get("key")
            if isinstance(info, KeyInfo):
                return info
            break
    raise KeyError(f"{cls.__name__}.{name} has no key metadata")


def freeze(value: Any) -> Any:
    """A parsed TOML value with lists as tuples and tables as ``(key, value)`` tuples.

    Examples
    --------
    >>> freeze({"kind": "circle", "center": [1.0, 2.0]})
    (('kind', 'circle'), ('center', (1.0, 2.0)))
    """
    if isinstance(value, list):
        return tuple(freeze(v) for v in value)
    if isinstance(value, dict):
        return tuple((k, freeze(v)) for k, v in value.items())
    return value


def thaw(value: Any) -> Any:
    """The inverse of :func:`freeze` (fresh lists and dicts).

    Examples
    --------
    >>> thaw((("kind", "circle"), ("center", (1.0, 2.0))))
    {'kind': 'circle', 'center': [1.0, 2.0]}
    """
    if isinstance(value, tuple):
        if value and all(
            isinstance(v, tuple) and len(v) == 2 and isinstance(v[0], str) for v in value
        ):
            return {k: thaw(v) for k, v in value}
        return [thaw(v) for v in value]
    return value


@dataclass(frozen=True)
class ModelSpec:
    """A ``{kind = "...", ...}`` table naming a part: a shape generator or a motion model.

    A key annotated ``ModelSpec`` (the ``target`` of a morph) holds a nested shape table:
    the scenario reader passes the samples of that shape to the part.

    Attributes
    ----------
    kind : str
        The generator / model name.
    params : tuple of (str, value)
        Its keyword arguments, in file order (lists become tuples).

    Examples
    --------
    >>> ModelSpec("circle", (("radius", 2.0), ("center", (1.0, 0.0)))).kwargs()
    {'radius': 2.0, 'center': [1.0, 0.0]}
    """

    kind: str
    params: tuple[tuple[str, Any], ...] = ()

    def kwargs(self) -> dict[str, Any]:
        """The parameters as a fresh keyword-argument dict."""
        return {k: thaw(v) for k, v in self.params}
