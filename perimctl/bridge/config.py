"""Bridge configuration files: TOML text -> a validated, immutable :class:`BridgeConfig`.

Layout (every table is optional except at least one ``[[robots]]`` and one
``[[perimeters]]``)::

    # One-line description.
    [bridge]           # rate, odom_timeout, domain_id, frame_id, stamped, status_topic,
                       # markers_topic
    [[robots]]         # name, odom = "/<name>/odom", cmd_vel = "/<name>/cmd_vel",
                       # assignment = "/<name>/assignment"
    [[perimeters]]     # name, topic = "/perimeters/<name>"
    [robot] [controller] [navigation] [allocation] [perimeter]
                       # the pipeline's settings: the same tables and keys as a
                       # scenario file (docs/guide/scenarios.md)

A built-in scenario name (``perimctl scenarios``) instead of a file is the bridge for
that scenario (:func:`bridge_config_for_scenario`): its robots and perimeters on the
default topics, its pipeline tables, ``rate = 1 / dt`` and domain 0, so
``perimctl bridge dynamic_demo`` drives what ``perimctl bridge-play dynamic_demo`` plays.

Validation is complete before the bridge joins the DDS graph: unknown keys, wrong
types, a non-positive rate or timeout (or one beyond 1000 Hz or about 30 years), a file
that is not UTF-8 text, a topic that is empty or not absolute, two
robots or perimeters with the same name or topic, and every check of the scenario
tables raise :class:`BridgeConfigError`, whose message is one line
``<file>: <key path>: <problem>`` (the command line exits with status 2).

Examples
--------
>>> from perimctl.bridge import bridge_config_from_toml
>>> cfg = bridge_config_from_toml('''
... [bridge]
... rate = 20.0
... [[robots]]
... name = "red"
... [[perimeters]]
... name = "leak"
... ''')
>>> cfg.dt, cfg.robots[0].odom, cfg.robots[0].cmd_vel, cfg.perimeters[0].topic
(0.05, '/red/odom', '/red/cmd_vel', '/perimeters/leak')
>>> try:
...     bridge_config_from_toml("[bridge]\\nrate = -1\\n", source="bad.toml")
... except Exception as err:
...     print(err)
bad.toml: bridge.rate: must be > 0, got -1
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._validate import MAX_RATE, MAX_TIME
from ..sim.scenario import Scenario, ScenarioError, scenario_from_dict

__all__ = [
    "BridgeConfig",
    "BridgeConfigError",
    "PerimeterTopic",
    "RobotTopics",
    "bridge_config_for_scenario",
    "bridge_config_from_toml",
    "load_bridge_config",
]

#: Scenario tables a bridge file may carry (the pipeline's settings).
PIPELINE_TABLES = ("robot", "controller", "navigation", "allocation", "perimeter")
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")  # a ROS 2 name token


class BridgeConfigError(ScenarioError):
    """A bridge configuration file is invalid (one line ``<file>: <key>: <problem>``)."""


@dataclass(frozen=True)
class RobotTopics:
    """The ROS 2 topics of one robot.

    Attributes
    ----------
    name : str
        Robot name (a ROS name token: letters, digits, underscores).
    odom : str
        ``nav_msgs/Odometry`` input (default ``/<name>/odom``).
    cmd_vel : str
        ``geometry_msgs/Twist`` output (default ``/<name>/cmd_vel``).
    assignment : str
        ``std_msgs/String`` output: the id of the robot's perimeter, empty if none
        (default ``/<name>/assignment``).
    """

    name: str
    odom: str
    cmd_vel: str
    assignment: str


@dataclass(frozen=True)
class PerimeterTopic:
    """One perimeter input: ``geometry_msgs/PolygonStamped``, knot samples in order."""

    name: str
    topic: str


@dataclass(frozen=True)
class BridgeConfig:
    """A validated bridge configuration.

    Attributes
    ----------
    source : str
        File the configuration came from.
    rate : float
        Command rate (Hz); the pipeline steps at ``dt = 1 / rate``.
    odom_timeout : float
        A robot whose last odometry is older than this (s) is stopped (zero command) and
        left out of the allocation until its odometry returns.
    domain_id : int
        DDS domain (``ROS_DOMAIN_ID``), 0-232.
    frame_id : str
        Frame of the published markers (the frame of odometry and perimeter samples).
    stamped : bool
        Publish ``geometry_msgs/TwistStamped`` (header stamp = that of the odometry the
        command was computed from) instead of ``geometry_msgs/Twist``.
    status_topic, markers_topic : str
        ``std_msgs/String`` messages of the bridge (stale robots, reallocations, merges)
        and the ``visualization_msgs/MarkerArray`` of the fitted perimeters.
    robots : tuple of RobotTopics
    perimeters : tuple of PerimeterTopic
    settings : Scenario
        The pipeline's settings (robot limits, controller, navigation, allocation,
        perimeter representation) as a scenario whose robots and perimeters are
        placeholders.
    """

    source: str
    rate: float
    odom_timeout: float
    domain_id: int
    frame_id: str
    stamped: bool
    status_topic: str
    markers_topic: str
    robots: tuple[RobotTopics, ...]
    perimeters: tuple[PerimeterTopic, ...]
    settings: Scenario = field(repr=False)

    @property
    def dt(self) -> float:
        """Step of the pipeline, ``1 / rate`` (s)."""
        return 1.0 / self.rate

    @property
    def robot_names(self) -> tuple[str, ...]:
        """Configured robot names, in file order."""
        return tuple(r.name for r in self.robots)


_BRIDGE_KEYS: dict[str, Any] = {
    "rate": 20.0,
    "odom_timeout": 0.5,
    "domain_id": 0,
    "frame_id": "map",
    "stamped": False,
    "status_topic": "/perimctl/status",
    "markers_topic": "/perimctl/perimeters",
}


def _table(src: str, key: str, value: Any, allowed: set[str]) -> dict[str, Any]:
    if not isinstance(value, Mapping):
        raise BridgeConfigError(src, key, f"must be a table, got {type(value).__name__}")
    unknown = sorted(set(value) - allowed)
    if unknown:
        where = f"{key}.{unknown[0]}" if key else unknown[0]
        raise BridgeConfigError(src, where, f"unknown key (allowed: {', '.join(sorted(allowed))})")
    return dict(value)


def _number(src: str, key: str, value: Any, *, most: float, unit: str) -> float:
    """``value`` as a finite float in ``(0, most]``."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise BridgeConfigError(src, key, f"must be a number, got {type(value).__name__}")
    x = float(value)
    if not math.isfinite(x):
        raise BridgeConfigError(src, key, f"must be finite, got {value!r}")
    if x <= 0:
        raise BridgeConfigError(src, key, f"must be > 0, got {value!r}")
    if x > most:
        raise BridgeConfigError(src, key, f"must be at most {most:g} {unit}, got {value!r}")
    return x


def _topic(src: str, key: str, value: Any) -> str:
    if not isinstance(value, str):
        raise BridgeConfigError(src, key, f"must be a string, got {type(value).__name__}")
    if not value:
        raise BridgeConfigError(src, key, "missing topic (empty string)")
    parts = value.split("/")
    if not value.startswith("/") or not all(_NAME.match(p) for p in parts[1:]):
        raise BridgeConfigError(
            src, key, f"{value!r} is not an absolute ROS 2 topic name like '/robot1/odom'"
        )
    return value


def _name(src: str, key: str, value: Any) -> str:
    if not isinstance(value, str) or not _NAME.match(value):
        raise BridgeConfigError(
            src, key, f"must be a name of letters, digits and underscores, got {value!r}"
        )
    return value


def _entries(src: str, data: Mapping[str, Any], key: str) -> list[Mapping[str, Any]]:
    if key not in data:
        raise BridgeConfigError(src, key, "missing: list at least one [[" + key + "]] table")
    value = data[key]
    if not isinstance(value, list) or not value:
        raise BridgeConfigError(src, key, "missing: list at least one [[" + key + "]] table")
    return value


def _unique(src: str, key: str, values: list[str], what: str) -> None:
    seen: set[str] = set()
    for i, v in enumerate(values):
        if v in seen:
            raise BridgeConfigError(src, f"{key}[{i}]", f"{what} {v!r} is used twice")
        seen.add(v)


def bridge_config_from_dict(data: Mapping[str, Any], *, source: str = "<bridge>") -> BridgeConfig:
    """Validate a parsed bridge configuration (see the module docstring)."""
    src = source
    _table(src, "", data, {"bridge", "robots", "perimeters", *PIPELINE_TABLES})
    b = {**_BRIDGE_KEYS, **_table(src, "bridge", data.get("bridge", {}), set(_BRIDGE_KEYS))}
    rate = _number(src, "bridge.rate", b["rate"], most=MAX_RATE, unit="Hz")
    timeout = _number(src, "bridge.odom_timeout", b["odom_timeout"], most=MAX_TIME, unit="s")
    dom = b["domain_id"]
    if isinstance(dom, bool) or not isinstance(dom, int) or not 0 <= dom <= 232:
        raise BridgeConfigError(src, "bridge.domain_id", f"must be an integer 0-232, got {dom!r}")
    if not isinstance(b["stamped"], bool):
        raise BridgeConfigError(
            src, "bridge.stamped", f"must be true or false, got {b['stamped']!r}"
        )
    if not isinstance(b["frame_id"], str) or not b["frame_id"]:
        raise BridgeConfigError(src, "bridge.frame_id", "must be a non-empty string")
    status = _topic(src, "bridge.status_topic", b["status_topic"])
    markers = _topic(src, "bridge.markers_topic", b["markers_topic"])

    robots = []
    for i, r in enumerate(_entries(src, data, "robots")):
        key = f"robots[{i}]"
        r = _table(src, key, r, {"name", "odom", "cmd_vel", "assignment"})
        if "name" not in r:
            raise BridgeConfigError(src, f"{key}.name", "missing")
        name = _name(src, f"{key}.name", r["name"])
        robots.append(
            RobotTopics(
                name,
                *(
                    _topic(src, f"{key}.{k}", r.get(k, f"/{name}/{k}"))
                    for k in ("odom", "cmd_vel", "assignment")
                ),
            )
        )
    _unique(src, "robots", [r.name for r in robots], "robot name")
    pers = []
    for i, p in enumerate(_entries(src, data, "perimeters")):
        key = f"perimeters[{i}]"
        p = _table(src, key, p, {"name", "topic"})
        if "name" not in p:
            raise BridgeConfigError(src, f"{key}.name", "missing")
        name = _name(src, f"{key}.name", p["name"])
        pers.append(
            PerimeterTopic(name, _topic(src, f"{key}.topic", p.get("topic", f"/perimeters/{name}")))
        )
    _unique(src, "perimeters", [p.name for p in pers], "perimeter name")
    topics = [t for r in robots for t in (r.odom, r.cmd_vel, r.assignment)]
    topics += [p.topic for p in pers] + [status, markers]
    _unique(src, "topics", topics, "topic")

    settings = _settings(src, data, 1.0 / rate)
    return BridgeConfig(
        source=src,
        rate=rate,
        odom_timeout=timeout,
        domain_id=int(dom),
        frame_id=b["frame_id"],
        stamped=b["stamped"],
        status_topic=status,
        markers_topic=markers,
        robots=tuple(robots),
        perimeters=tuple(pers),
        settings=settings,
    )


def _settings(src: str, data: Mapping[str, Any], dt: float) -> Scenario:
    """The pipeline tables validated as a scenario (placeholder robot and perimeter)."""
    doc: dict[str, Any] = {k: data[k] for k in PIPELINE_TABLES if k in data}
    # perimeter snapshots (the recording's perimeters over time) once a second
    doc["simulation"] = {"dt": dt, "duration": max(1.0, dt), "seed": 0, "snapshot_interval": 1.0}
    doc["robots"] = [{"name": "placeholder", "pose": [1e3, 1e3, 0.0]}]
    # samples closer than split_delta (the loader refuses wider gaps: they would split)
    delta = (
        doc.get("perimeter", {}).get("split_delta", 0.5)
        if isinstance(doc.get("perimeter"), dict)
        else 0.5
    )
    ok = isinstance(delta, int | float) and not isinstance(delta, bool) and 0 < delta < math.inf
    n = max(40, min(100_000, math.ceil(2 * math.pi / (0.5 * delta)))) if ok else 40
    doc["perimeters"] = [
        {"name": "placeholder", "shape": {"kind": "circle", "radius": 1.0, "n": n}}
    ]
    try:
        return scenario_from_dict(doc, source=src, name=Path(src).stem, check_paths=False)
    except BridgeConfigError:
        raise
    except ScenarioError as err:
        # [simulation] is made here from bridge.rate: a problem with it is one of the rate,
        # and a cross-key problem that names its step names the rate it comes from
        key = "bridge.rate" if err.key.split(".")[0] == "simulation" else err.key
        problem = err.problem.replace(
            f"simulation.dt = {dt:g} s", f"the step 1 / bridge.rate = {dt:g} s"
        ).replace("simulation.dt", "the step 1 / bridge.rate")
        raise BridgeConfigError(src, key, problem) from None


def bridge_config_from_toml(text: str, *, source: str = "<bridge>") -> BridgeConfig:
    """Parse and validate TOML text (see the module docstring)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise BridgeConfigError(source, "", f"invalid TOML: {' '.join(str(err).split())}") from None
    return bridge_config_from_dict(data, source=source)


def _builtin_scenario(arg: str) -> bool:
    """A bare name (no ``.toml``, no directory part) of a built-in scenario."""
    from ..sim.scenario.files import builtin_dir

    if Path(arg).suffix == ".toml" or "/" in arg or "\\" in arg or not arg:
        return False
    return (builtin_dir() / f"{arg}.toml").is_file()


def bridge_config_for_scenario(name: str) -> BridgeConfig:
    """The bridge for built-in scenario ``name``: what ``perimctl bridge-play`` plays of it.

    Its robots and perimeters on the default topics (``/<robot>/odom``, ``/<robot>/cmd_vel``,
    ``/<robot>/assignment``, ``/perimeters/<perimeter>``), its ``[robot]``,
    ``[controller]``, ``[navigation]``, ``[allocation]`` and ``[perimeter]`` tables,
    ``rate = 1 / dt`` of its ``[simulation]`` and the defaults of every other
    ``[bridge]`` key (domain 0).

    Parameters
    ----------
    name : str
        A built-in scenario (see :func:`perimctl.list_scenarios`).

    Raises
    ------
    BridgeConfigError
        If ``name`` is no built-in scenario, or one whose robots carry their own vehicle
        model or limits (the bridge drives every robot with the ``[robot]`` limits).

    Examples
    --------
    >>> from perimctl.bridge.config import bridge_config_for_scenario
    >>> cfg = bridge_config_for_scenario("merge_demo")
    >>> cfg.robot_names, cfg.rate, cfg.perimeters[0].topic, cfg.domain_id
    (('red', 'blue'), 20.0, '/perimeters/L', 0)
    """
    from ..sim.scenario.files import builtin_dir, list_scenarios, load_scenario

    src = f"{name}.toml"
    if not _builtin_scenario(name):
        known = ", ".join(list_scenarios())
        raise BridgeConfigError(name, "", f"no such built-in scenario (built-ins: {known})")
    sc = load_scenario(name)
    data = tomllib.loads((builtin_dir() / src).read_text(encoding="utf-8"))
    for i, r in enumerate(data.get("robots", [])):
        own = sorted(set(r) - {"name", "colour", "pose"})
        if own:
            raise BridgeConfigError(
                src, f"robots[{i}].{own[0]}",
                "the bridge drives every robot with the [robot] limits (no per-robot "
                "settings): write a bridge configuration file",
            )  # fmt: skip
    doc: dict[str, Any] = {k: data[k] for k in PIPELINE_TABLES if k in data}
    doc["bridge"] = {"rate": 1.0 / sc.simulation.dt}
    doc["robots"] = [{"name": n} for n in sc.robot_names]
    doc["perimeters"] = [{"name": p.name} for p in sc.perimeters]
    return bridge_config_from_dict(doc, source=src)


def load_bridge_config(path: str | Path) -> BridgeConfig:
    """Read and validate a bridge configuration file, or the bridge of a built-in scenario.

    A bare name (no ``.toml`` suffix, no directory part) of a built-in scenario means
    :func:`bridge_config_for_scenario` of it, as :func:`perimctl.load_scenario` reads it
    (write ``./name`` for a local file of that name).
    """
    if _builtin_scenario(str(path)):
        return bridge_config_for_scenario(str(path))
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        raise BridgeConfigError(str(p), "", f"cannot read: {err.strerror or err}") from None
    except UnicodeDecodeError as err:
        raise BridgeConfigError(
            str(p), "", f"is not UTF-8 text (byte 0x{err.object[err.start]:02x} at offset "
            f"{err.start}): a bridge configuration is a TOML file",
        ) from None  # fmt: skip
    return bridge_config_from_toml(text, source=str(p))
