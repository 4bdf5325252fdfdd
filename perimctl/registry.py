"""The registry of parts: the names a scenario file gives the parts of a world.

A world (:class:`perimctl.World`) is built from parts: a vehicle model, a tracking law
(controller), a transit planner, an allocation policy, a collision avoidance, and the
perimeters' motion models and shape generators. Every part a scenario file can name is a
:class:`Part` of :data:`REGISTRY`, registered under its *kind* (:data:`KINDS`) and a name:
``[[robots]] model = "drone"`` names the vehicle ``"drone"``, ``[allocation] strategy =
"greedy"`` the allocation ``"greedy"``, ``shape = { kind = "star", ... }`` the shape
``"star"``. The kinds, the keys that name them and what their factories build:

==========  =============================  ============================================
kind        named by                       factory returns
==========  =============================  ============================================
vehicle     ``robots[i].model``            a :class:`perimctl.VehicleModel`
controller  ``controller.law``             a :class:`perimctl.Controller`
transit     ``navigation.transit``         a :class:`perimctl.TransitPlanner` (None:
                                           the world's straight-line default)
allocation  ``allocation.strategy``        a :class:`perimctl.AllocationPolicy`
avoidance   ``navigation.avoidance.kind``  a :class:`perimctl.CollisionAvoidance`, an
                                           :class:`perimctl.AvoidanceConfig` or a
                                           :class:`perimctl.CBFConfig`
motion      ``perimeters[j].motion.kind``  a :class:`perimctl.MotionModel`
shape       ``perimeters[j].shape.kind``   an ``(n, 2)`` array of samples
==========  =============================  ============================================

A part is a *factory* (a class or a function), a *keys class* and a one-line summary. The
keys class is a frozen dataclass whose fields are the part's scenario keys, each declared
with :func:`setting` (default, meaning, unit, bounds; :func:`key_doc` for a key without a
default): it is the one place the part's keys are written, and the scenario validator and
the scenario guide's key table read them from it. A part's keys live in the table that
names it: a vehicle's in its ``[[robots]]`` entry, a law's in ``[controller]``, an
allocation policy's in ``[allocation]``, an avoidance's in ``[navigation.avoidance]``, a
transit planner's in ``[navigation.planner]``, a shape's or a motion's in its ``{kind = ...}``
table.

To build a part, the scenario calls the factory with keyword arguments: every field of the
keys class (the file's value, else the field's default) and the *run values* the part asks
for with ``context`` (what the scenario knows besides the part's keys: a vehicle's top
speed, the controller's gain schedule, ...; :attr:`PartKind.context` lists those of each
kind). The keys class's defaults are the factory's own keyword defaults.

Registering
-----------
A part of the package is registered where it is defined, with :func:`register`::

    @dataclass(frozen=True)
    class DroneKeys:
        lag: float = setting(0.0, "velocity time constant (0: none)", unit="s", ge=0)

    @register("vehicle", "drone", keys=DroneKeys, context=("v_max",),
              summary="a multirotor at fixed altitude (holonomic)")
    @dataclass(frozen=True)
    class Drone:
        v_max: float = 0.5
        lag: float = 0.0
        ...

Adding a built-in part is then one module (and its test); the registry imports the
package's part modules (:data:`BUILTINS`) at its first lookup, so that importing
:mod:`perimctl` imports none of them.

Plug-ins
--------
Another distribution adds parts through the entry-point group ``perimctl.parts``. Each
entry point names a callable ``register(registry)``, which the registry calls once with
itself; it adds its parts with :meth:`Registry.add` (or the :meth:`Registry.register`
decorator), their origin being the distribution's name. In the distribution's
``pyproject.toml``::

    [project.entry-points."perimctl.parts"]
    quadrotor = "my_package.parts:register"

and in ``my_package/parts.py``::

    def register(registry):
        registry.add("vehicle", "quadrotor", Quadrotor, keys=QuadrotorKeys,
                     context=("v_max",), summary="a quadrotor at fixed altitude")

The registry loads the entry points once, lazily, at its first lookup (after the built-in
parts). A plug-in may not take a name that is registered already.

The registry
------------
:data:`REGISTRY` is the one registry of the process (the scenario reader's). Its state is
the parts registered so far; :meth:`Registry.temporary` is a scope whose additions (and the
entry points it finds) are forgotten when it ends, for tests; :meth:`Registry.fork` is an
independent copy.

Examples
--------
>>> import perimctl as pc
>>> part = pc.REGISTRY.get("vehicle", "drone")
>>> part.factory is pc.Drone, part.origin, [f.name for f in part.fields()]
(True, 'perimctl', ['lag'])
>>> pc.REGISTRY.names("avoidance")
('potential', 'cbf')
>>> try:
...     pc.REGISTRY.get("vehicle", "hovercraft")
... except pc.InputError as err:
...     print(err)
vehicle: no part named 'hovercraft' (registered: 'unicycle', 'drone', 'car')
"""

from __future__ import annotations

import importlib
import re
import threading
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import Field, dataclass, field, fields, is_dataclass
from types import MappingProxyType
from typing import Any, TypeVar

from ._settings import KeyInfo, key_doc, setting
from .errors import InputError

__all__ = [
    "BUILTINS",
    "ENTRY_POINTS",
    "KINDS",
    "REGISTRY",
    "KeyInfo",
    "NoKeys",
    "Part",
    "PartKind",
    "Registry",
    "key_doc",
    "register",
    "setting",
]

_F = TypeVar("_F", bound=Callable[..., Any])

#: The entry-point group of the parts of other distributions.
ENTRY_POINTS = "perimctl.parts"

#: The package's modules that register parts (imported at the registry's first lookup, in
#: this order).
BUILTINS: tuple[str, ...] = (
    "perimctl.navigation.vehicle",
    "perimctl.navigation.keys",
    "perimctl.navigation.avoidance",
    "perimctl.allocation.policy",
    "perimctl.allocation.keys",
    "perimctl.perimeter.motion",
    "perimctl.perimeter.shapes",
)


@dataclass(frozen=True)
class PartKind:
    """One kind of part: the key that names it and the run values its factories may take.

    Attributes
    ----------
    name : str
        ``"vehicle"``, ``"controller"``, ...
    key : str
        The scenario key whose value names a part of this kind.
    returns : str
        What a factory of this kind returns.
    default : str
        The part a file gets without the key (``""``: the key is required).
    context : mapping of str to str
        The run values a part may ask for (``context=`` of :meth:`Registry.add`): name ->
        where the scenario takes it from.
    """

    name: str
    key: str
    returns: str
    default: str
    context: Mapping[str, str]


def _kind(name: str, key: str, returns: str, default: str, **context: str) -> PartKind:
    return PartKind(name, key, returns, default, MappingProxyType(context))


#: The kinds of parts, in the order of a world's parts.
KINDS: Mapping[str, PartKind] = MappingProxyType(
    {
        k.name: k
        for k in (
            _kind(
                "vehicle",
                "robots[i].model",
                "a perimctl.VehicleModel",
                "unicycle",
                v_max="the robot's top speed: robots[i].v_max, else robot.v_max (m/s)",
                w_max="the team's turn-rate limit robot.w_max (rad/s)",
                radius="the robot's footprint: robots[i].radius, else robot.radius (m)",
            ),
            _kind(
                "controller",
                "controller.law",
                "a perimctl.Controller",
                "thesis",
                schedule="the perimctl.GainSchedule of controller.xi, wn, vd_min and form",
                nonlinear="navigation.nonlinear",
                reference_speed="controller.reference_speed (m/s)",
                v_max="robot.v_max (m/s)",
                w_max="robot.w_max (rad/s)",
            ),
            _kind(
                "transit",
                "navigation.transit",
                "a perimctl.TransitPlanner (None: the world's straight-line default)",
                "straight",
                radius="robot.radius (m)",
                speed="navigation.transit_speed (m/s; None: the vehicle's top speed)",
                heading_gain="navigation.heading_gain (1/s)",
                footprints="every robot's footprint radius (m), or None when every robot is "
                "a unicycle of the shared speed and footprint",
                avoidance_margin="navigation.avoidance.margin of the potential field (m; "
                "None: another avoidance or none)",
            ),
            _kind(
                "allocation",
                "allocation.strategy",
                "a perimctl.AllocationPolicy",
                "greedy",
                travel="the transit planner's path lengths (None: straight lines)",
            ),
            _kind(
                "avoidance",
                "navigation.avoidance.kind",
                "a perimctl.CollisionAvoidance, AvoidanceConfig or CBFConfig",
                "potential",
                radius="robot.radius (m)",
                v_max="robot.v_max (m/s)",
                w_max="robot.w_max (rad/s)",
            ),
            _kind("motion", "perimeters[j].motion.kind", "a perimctl.MotionModel", "static"),
            _kind("shape", "perimeters[j].shape.kind", "an (n, 2) array of samples", ""),
        )
    }
)

_NAME = re.compile(r"[a-z][a-z0-9_]*")


@dataclass(frozen=True)
class NoKeys:
    """The keys class of a part without keys of its own."""


@dataclass(frozen=True)
class Part:
    """One registered part.

    Attributes
    ----------
    kind : str
        Its kind (a key of :data:`KINDS`).
    name : str
        The name a scenario file gives it.
    factory : callable
        Builds the part: ``factory(**preset, **keys, **context)``.
    keys : type
        Its keys class: a frozen dataclass, one field per scenario key (:class:`NoKeys`:
        none).
    summary : str
        One line for the key table and the listings.
    origin : str
        ``"perimctl"``, or the distribution that registered it.
    context : tuple of str
        The run values the factory takes besides the keys (:attr:`PartKind.context`).
    preset : mapping
        Keyword arguments always passed to the factory (one factory registered under
        several names).
    """

    kind: str
    name: str
    factory: Callable[..., Any] = field(repr=False)
    keys: type = field(repr=False)
    summary: str
    origin: str = "perimctl"
    context: tuple[str, ...] = ()
    preset: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}), repr=False)

    def fields(self) -> tuple[Field[Any], ...]:
        """The fields of the keys class (one per scenario key), in order."""
        return fields(self.keys)

    def build(self, keys: Any = None, context: Mapping[str, Any] | None = None) -> Any:
        """The part: the factory called with the keys and the run values it takes.

        Parameters
        ----------
        keys : instance of :attr:`keys`, optional
            The part's keys (None: the defaults).
        context : mapping, optional
            Run values by name; those of :attr:`context` found here are passed (the
            factory's own defaults apply to the others).

        Examples
        --------
        >>> import perimctl as pc
        >>> drone = pc.REGISTRY.get("vehicle", "drone")
        >>> drone.build(drone.keys(lag=0.2), {"v_max": 1.0, "radius": 0.3})
        Drone(v_max=1.0, lag=0.2, input_names=('vx', 'vy'))
        """
        if keys is None:
            keys = self.keys()
        elif not isinstance(keys, self.keys):
            raise InputError(
                f"{self.kind} {self.name!r}",
                f"keys must be a {self.keys.__name__}, got {type(keys).__name__}",
            )
        run = {} if context is None else context
        kwargs = {f.name: getattr(keys, f.name) for f in fields(self.keys)}
        kwargs.update((n, run[n]) for n in self.context if n in run)
        return self.factory(**self.preset, **kwargs)


class Registry:
    """Parts by kind and name; see the module docstring.

    Parameters
    ----------
    builtins : sequence of str
        Modules whose import registers parts, imported at the first lookup.
    group : str or None
        Entry-point group of the plug-ins loaded at the first lookup (None: none).

    Examples
    --------
    An empty registry of one's own:

    >>> from dataclasses import dataclass
    >>> from perimctl.registry import Registry, setting
    >>> @dataclass(frozen=True)
    ... class SpinKeys:
    ...     rate: float = setting(0.1, "turn rate", unit="rad/s", gt=0)
    >>> reg = Registry()
    >>> @reg.register("motion", "spin", keys=SpinKeys, summary="rotation about the origin")
    ... def spin(rate=0.1):
    ...     return ("spin", rate)
    >>> reg.names("motion"), reg.get("motion", "spin").build(SpinKeys(rate=0.3))
    (('spin',), ('spin', 0.3))
    """

    def __init__(self, *, builtins: Sequence[str] = (), group: str | None = None) -> None:
        self._parts: dict[tuple[str, str], Part] = {}
        self._builtins = tuple(builtins)
        self._group = group
        self._loaded_builtins = not self._builtins
        self._loaded_group = group is None
        self._entry_points: set[str] = set()  # those loaded (distribution:name=value)
        self._loading = False
        self._origin: str | None = None  # the distribution whose entry point is running
        self._lock = threading.RLock()

    # ------------------------------------------------------------------ registering

    def add(
        self,
        kind: str,
        name: str,
        factory: Callable[..., Any],
        *,
        keys: type | None = None,
        summary: str | None = None,
        context: Sequence[str] = (),
        preset: Mapping[str, Any] | None = None,
        origin: str | None = None,
    ) -> Part:
        """Register ``factory`` as the part ``name`` of ``kind``; returns its :class:`Part`.

        Parameters
        ----------
        kind : str
            A key of :data:`KINDS`.
        name : str
            Lower-case snake_case (``"quadrotor"``, ``"my_policy"``).
        factory : callable
            Called as ``factory(**preset, **keys, **context)``.
        keys : type, optional
            The keys class: a frozen dataclass whose every field is declared with
            :func:`setting` or :func:`key_doc` (None: no keys).
        summary : str, optional
            One line (default: the first line of the factory's docstring).
        context : sequence of str
            Run values the factory takes (names of :attr:`PartKind.context`).
        preset : mapping, optional
            Keyword arguments always passed.
        origin : str, optional
            Who registers it (default: the distribution of the entry point being loaded,
            else ``"perimctl"`` for the package's modules, else the factory's top-level
            module).

        Raises
        ------
        InputError
            A bad kind, name, keys class, context or preset, or a name registered
            already by another factory (one line naming the part).
        """
        where = f"{kind} {name!r}"
        if kind not in KINDS:
            known = ", ".join(map(repr, KINDS))
            raise InputError("registry.kind", f"must be one of {known}, got {kind!r}")
        if not isinstance(name, str) or not _NAME.fullmatch(name):
            raise InputError(
                f"{kind} name", f"must be lower-case snake_case (e.g. 'my_part'), got {name!r}"
            )
        if not callable(factory):
            raise InputError(where, f"the factory must be callable, got {type(factory).__name__}")
        keys = NoKeys if keys is None else keys
        names = _key_names(where, keys)
        ctx = tuple(context)
        allowed = KINDS[kind].context
        for n in ctx:
            if n not in allowed:
                known = ", ".join(map(repr, allowed)) or "none"
                raise InputError(where, f"no run value {n!r} for a {kind} (known: {known})")
            if n in names:
                raise InputError(where, f"{n!r} is both a key and a run value")
        pre = MappingProxyType(dict(preset or {}))
        for n in pre:
            if n in names or n in ctx:
                raise InputError(where, f"preset {n!r} is also a key or a run value")
        text = summary if summary is not None else (factory.__doc__ or "").strip()
        text = text.strip().splitlines()[0].strip().rstrip(".") if text.strip() else ""
        if not text:
            raise InputError(where, "needs a summary (or a docstring on the factory)")
        part = Part(
            kind, name, factory, keys, text, origin or self._origin or _origin_of(factory),
            ctx, pre,
        )  # fmt: skip
        with self._lock:
            old = self._parts.get((kind, name))
            if old is not None and not (old.origin == part.origin and _same(old.factory, factory)):
                raise InputError(
                    where, f"is registered already (by {old.origin}); choose another name"
                )
            self._parts[(kind, name)] = part  # (the same factory again: a reloaded module)
        return part

    def register(
        self,
        kind: str,
        name: str,
        *,
        keys: type | None = None,
        summary: str | None = None,
        context: Sequence[str] = (),
        preset: Mapping[str, Any] | None = None,
    ) -> Callable[[_F], _F]:
        """Decorator form of :meth:`add`: registers the decorated class or function."""

        def decorate(factory: _F) -> _F:
            self.add(kind, name, factory, keys=keys, summary=summary, context=context,
                     preset=preset)  # fmt: skip
            return factory

        return decorate

    # ------------------------------------------------------------------ lookup

    def get(self, kind: str, name: str) -> Part:
        """The part ``name`` of ``kind``.

        Raises
        ------
        InputError
            One line listing the registered names of ``kind``.
        """
        self.load()
        _check_kind(kind)
        part = self._parts.get((kind, name))
        if part is None:
            known = ", ".join(map(repr, self.names(kind))) or "none"
            raise InputError(kind, f"no part named {name!r} (registered: {known})")
        return part

    def names(self, kind: str) -> tuple[str, ...]:
        """The registered names of ``kind``: the kind's default first, then in order of
        registration (the package's parts, then the plug-ins')."""
        self.load()
        _check_kind(kind)
        names = [n for k, n in list(self._parts) if k == kind]
        default = KINDS[kind].default
        if default in names:
            names.remove(default)
            names.insert(0, default)
        return tuple(names)

    def parts(self, kind: str | None = None) -> tuple[Part, ...]:
        """The registered parts of ``kind`` (None: of every kind, in :data:`KINDS` order)."""
        kinds = tuple(KINDS) if kind is None else (kind,)
        return tuple(self._parts[(k, n)] for k in kinds for n in self.names(k))

    def __contains__(self, item: object) -> bool:
        """``(kind, name) in registry``."""
        self.load()
        return item in self._parts

    # ------------------------------------------------------------------ loading

    def load(self) -> None:
        """Import the built-in part modules and load the plug-ins, if not done yet.

        Every lookup calls it; the work is done once (again for the entry points after
        :meth:`temporary` began).

        Raises
        ------
        InputError
            An entry point that cannot be loaded or whose ``register(registry)`` fails
            (one line naming the entry point and its distribution).
        """
        if self._loaded_builtins and self._loaded_group:
            return
        with self._lock:
            if self._loading:  # (a part module's import looked a part up: it sees the
                return  # parts registered so far)
            self._loading = True
            try:
                if not self._loaded_builtins:
                    for module in self._builtins:
                        importlib.import_module(module)
                    self._loaded_builtins = True
                if not self._loaded_group:
                    self._load_entry_points()
                    self._loaded_group = True
            finally:
                self._loading = False

    def _load_entry_points(self) -> None:
        from importlib.metadata import entry_points

        assert self._group is not None
        for ep in entry_points(group=self._group):
            dist = ep.dist.name if ep.dist is not None else "?"
            tag = f"{dist}:{ep.name}={ep.value}"
            if tag in self._entry_points:
                continue
            where = f"entry point {ep.name!r} = {ep.value!r} of {dist} ({self._group})"
            try:
                hook = ep.load()
            except Exception as err:  # (any import error of another distribution)
                raise InputError(where, f"cannot be loaded: {_line(err)}") from err
            if not callable(hook):
                raise InputError(where, "must name a callable register(registry)")
            self._origin = dist
            try:
                hook(self)
            except Exception as err:  # (a bad part or a failing hook)
                raise InputError(where, f"register(registry) failed: {_line(err)}") from err
            finally:
                self._origin = None
            self._entry_points.add(tag)

    # ------------------------------------------------------------------ scopes

    @contextmanager
    def temporary(self) -> Iterator[Registry]:
        """A scope whose changes are undone when it ends (for tests).

        The parts registered inside it, by :meth:`add`, :meth:`register` or the entry
        points of a path added to ``sys.path`` inside it (the entry points are scanned
        again at the next lookup), are forgotten at its end; the parts registered before
        it stay.

        Examples
        --------
        >>> import perimctl as pc
        >>> with pc.REGISTRY.temporary() as reg:
        ...     part = reg.add("shape", "dot", lambda n=3: [[0.0, 0.0]] * n, summary="a dot")
        ...     "dot" in reg.names("shape")
        True
        >>> ("shape", "dot") in pc.REGISTRY
        False
        """
        self.load()
        with self._lock:
            saved = dict(self._parts), set(self._entry_points), self._loaded_group
            self._loaded_group = self._group is None
        try:
            yield self
        finally:
            with self._lock:
                self._parts, self._entry_points, self._loaded_group = saved

    def fork(self) -> Registry:
        """An independent registry holding the parts of this one (loaded first); parts
        added to either are not seen by the other.

        Examples
        --------
        >>> import perimctl as pc
        >>> mine = pc.REGISTRY.fork()
        >>> mine.get("vehicle", "car") is pc.REGISTRY.get("vehicle", "car")
        True
        """
        self.load()
        out = Registry()
        with self._lock:
            out._parts = dict(self._parts)
        return out

    def __repr__(self) -> str:
        counts = ", ".join(f"{k}: {sum(1 for kk, _ in self._parts if kk == k)}" for k in KINDS)
        return f"<Registry of parts ({counts})>"


def _check_kind(kind: str) -> None:
    if kind not in KINDS:
        raise InputError("kind", f"must be one of {', '.join(map(repr, KINDS))}, got {kind!r}")


def _key_names(where: str, keys: Any) -> tuple[str, ...]:
    """The field names of a keys class, after checking it is one."""
    if not (isinstance(keys, type) and is_dataclass(keys)):
        raise InputError(where, f"keys must be a frozen dataclass, got {keys!r}")
    params: Any = vars(keys).get("__dataclass_params__")
    if params is None or not params.frozen:
        raise InputError(where, f"keys {keys.__name__} must be a frozen dataclass")
    out = []
    for f in fields(keys):
        if not isinstance(f.metadata.get("key"), KeyInfo):
            raise InputError(
                where, f"key {keys.__name__}.{f.name} has no KeyInfo: declare it with "
                "setting(...) or field(metadata=key_doc(...))",
            )  # fmt: skip
        if not _NAME.fullmatch(f.name):
            raise InputError(where, f"key {keys.__name__}.{f.name}: must be lower-case snake_case")
        out.append(f.name)
    return tuple(out)


def _origin_of(factory: Callable[..., Any]) -> str:
    """The top-level package of the module defining ``factory`` (its ``__module__``)."""
    top = str(getattr(factory, "__module__", None) or "?").split(".")[0]
    return "perimctl" if top == "perimctl" else top


def _same(a: Callable[..., Any], b: Callable[..., Any]) -> bool:
    """The same factory (or the same one of a reloaded module)."""
    if a is b:
        return True

    def qual(f: Any) -> tuple[str, str]:
        return (getattr(f, "__module__", ""), getattr(f, "__qualname__", repr(f)))

    return qual(a) == qual(b)


def _line(err: BaseException) -> str:
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0]}" if text else type(err).__name__


#: The registry of the process: the package's parts and those of the installed plug-ins.
REGISTRY = Registry(builtins=BUILTINS, group=ENTRY_POINTS)


def register(
    kind: str,
    name: str,
    *,
    keys: type | None = None,
    summary: str | None = None,
    context: Sequence[str] = (),
    preset: Mapping[str, Any] | None = None,
) -> Callable[[_F], _F]:
    """Decorator: register the decorated class or function as a part of :data:`REGISTRY`.

    See :meth:`Registry.add` for the parameters.

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> import perimctl as pc
    >>> @dataclass(frozen=True)
    ... class SquareKeys:
    ...     side: float = pc.setting(1.0, "side length", unit="m", gt=0)
    >>> with pc.REGISTRY.temporary():
    ...     @pc.register("shape", "square", keys=SquareKeys, summary="a square")
    ...     def square(side=1.0):
    ...         return [[0.0, 0.0], [side, 0.0], [side, side], [0.0, side]]
    ...     pc.REGISTRY.get("shape", "square").build(SquareKeys(side=2.0))[2]
    [2.0, 2.0]
    """
    return REGISTRY.register(kind, name, keys=keys, summary=summary, context=context,
                             preset=preset)  # fmt: skip
