"""Study files: TOML text -> a validated, immutable :class:`StudySpec`.

A study runs one or more base scenarios over parameter axes and seeds. Layout::

    # One-line description (shown by `perimctl studies`).
    format = "perimctl-study/1"       # optional; any other value is an error
    scenarios = ["exp1_expanding", "my_scene.toml"]   # built-in names or paths (relative
                                                      # to the study file), or "random:RxP"
                                                      # (a scene drawn from each seed)
    seeds = 5                         # seeds 0..4, or an explicit list [0, 7, 11]
    duration = 30.0                   # optional: overrides simulation.duration (s)
    metrics = ["tracking_rms_mean", "min_distance"]   # optional: default every metric

    [grid]                            # optional: the cartesian product of the axes
    "controller.wn" = [0.8, 1.0, 1.5]
    "allocation.strategy" = ["greedy", "optimal"]

    [sample]                          # optional (not with [grid]): random points
    n = 20                            # how many
    seed = 0                          # seed of the sampler
    "controller.xi" = { low = 0.5, high = 0.9 }       # uniform in [low, high]
    "navigation.avoidance.distance" = [0.8, 1.0]      # or a choice among values

Axis keys are scenario key paths (:data:`perimctl.SCENARIO_KEYS`); each run's scenario is
the base file with the axis values written in, validated as a scenario file is. An axis
value may be a list (``"robots[0].pose" = [[6, 0, 0], [7, 0, 3]]``; the table holds it
as the text ``[6, 0, 0]``), not a table: make each of the table's keys an axis instead.
Two axes are the study's own: ``simulation.seed`` is refused (the seeds are ``seeds``)
and ``simulation.duration`` is refused when the study sets ``duration`` (otherwise it
takes effect like any axis).

A study is bounded before anything is expanded: at most :data:`MAX_RUNS` runs
(scenarios x parameter points x seeds), and a ``"random:RxP"`` scene at most
:data:`MAX_RANDOM_PERIMETERS` perimeters and ``min(MAX_RANDOM_ROBOTS, 8 P + 8)`` robots
(enough room for the generator to place them). The runs
are derived from the study alone (same study, same runs and seeds, in any order): run
``i`` is the ``i``-th of (scenario, parameter point, seed) in file order.

Examples
--------
>>> from perimctl.study import study_from_toml
>>> spec = study_from_toml('scenarios = ["single_circle"]\\nseeds = 2\\n'
...                        '[grid]\\n"controller.wn" = [0.8, 1.2]\\n', source="s.toml")
>>> len(spec.points), spec.seeds
(2, (0, 1))
>>> try:
...     study_from_toml('scenarios = []\\n', source="bad.toml")
... except Exception as err:
...     print(err)
bad.toml: scenarios: must be a non-empty list of scenario names or paths
"""

from __future__ import annotations

import itertools
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..sim.scenario.files import catalogue, description_of
from .metrics import METRICS

__all__ = [
    "MAX_RANDOM_PERIMETERS",
    "MAX_RANDOM_ROBOTS",
    "MAX_RUNS",
    "StudyError",
    "StudySpec",
    "list_studies",
    "load_study",
    "study_from_dict",
    "study_from_toml",
]

FORMAT = "perimctl-study/1"
#: Most runs a study may have (scenarios x parameter points x seeds): a run ID, a row and
#: a validation each, checked before anything is expanded.
MAX_RUNS = 100_000
#: Most perimeters of a ``"random:RxP"`` scene.
MAX_RANDOM_PERIMETERS = 64
#: Most robots of a ``"random:RxP"`` scene (and at most ``8 P + 8``: room to place them).
MAX_RANDOM_ROBOTS = 256
#: Axes a study sets itself: key -> (the study's key, why).
_OWN_AXES = {
    "simulation.seed": ("seeds", "set by the study's seeds; use seeds = [...]"),
    "simulation.duration": ("duration", "set by the study's duration; drop one of the two"),
}
_TOP = {"format", "scenarios", "seeds", "duration", "metrics", "grid", "sample"}


class StudyError(InputError):
    """A study file (or a study option) is invalid: ``<source>: <key>: <problem>``."""

    def __init__(self, source: str, key: str, problem: str) -> None:
        self.source = source
        self.key = key
        super().__init__(f"{source}: {key}" if key else source, problem)


@dataclass(frozen=True)
class StudySpec:
    """A validated study.

    Attributes
    ----------
    name, source, description : str
    scenarios : tuple of str
        Built-in scenario names or absolute paths.
    points : tuple of tuple of (key, value)
        The parameter points (the grid's product or the samples); one empty point when
        the study has no axes.
    seeds : tuple of int
    duration : float or None
        Simulated time of every run (None: each scenario's own).
    metrics : tuple of str
        Metric columns of the table (:data:`perimctl.study.METRICS`).
    axes : tuple of str
        The parameter keys, in file order (the table's parameter columns).
    """

    name: str
    source: str
    description: str
    scenarios: tuple[str, ...]
    points: tuple[tuple[tuple[str, Any], ...], ...]
    seeds: tuple[int, ...]
    duration: float | None
    metrics: tuple[str, ...]
    axes: tuple[str, ...]

    @property
    def n_runs(self) -> int:
        """Number of runs: scenarios x points x seeds."""
        return len(self.scenarios) * len(self.points) * len(self.seeds)


def _err(src: str, key: str, problem: str) -> StudyError:
    return StudyError(src, key, problem)


def _scenario_ref(src: str, base: Path | None, i: int, value: Any) -> str:
    from ..sim import list_scenarios

    key = f"scenarios[{i}]"
    if not isinstance(value, str) or not value:
        raise _err(src, key, f"must be a scenario name or path, got {value!r}")
    if value in list_scenarios():
        return value
    from .scenes import parse_random

    rnd = parse_random(value)
    if rnd is not None:
        robots, perimeters = rnd
        if min(rnd) < 1:
            raise _err(src, key, f"{value!r}: a random scene needs >= 1 robot and perimeter")
        if perimeters > MAX_RANDOM_PERIMETERS:
            raise _err(src, key, f"{value!r}: at most {MAX_RANDOM_PERIMETERS} perimeters")
        most = min(MAX_RANDOM_ROBOTS, 8 * perimeters + 8)
        if robots > most:
            raise _err(src, key, f"{value!r}: at most {most} robots with {perimeters} "
                       f"perimeter{'s' * (perimeters > 1)} (8 P + 8, at most "
                       f"{MAX_RANDOM_ROBOTS})")  # fmt: skip
        return value
    path = Path(value)
    if not path.is_absolute() and base is not None:
        path = base / path
    if path.suffix != ".toml" or not path.is_file():
        raise _err(src, key, f"{value!r} is neither a built-in scenario nor a .toml file")
    try:
        raw = path.read_bytes()
        tomllib.loads(raw.decode("utf-8-sig"))
    except OSError as err:
        raise _err(src, key, f"{value!r}: cannot read: {err.strerror or err}") from None
    except UnicodeDecodeError as err:
        raise _err(src, key, f"{value!r} is not UTF-8 text (byte {err.start}: "
                   f"{raw[err.start]:#04x})") from None  # fmt: skip
    except tomllib.TOMLDecodeError as err:
        raise _err(src, key, f"{value!r}: invalid TOML: {' '.join(str(err).split())}") from None
    return str(path.resolve())


def _seeds(src: str, value: Any) -> tuple[int, ...]:
    if isinstance(value, bool):
        raise _err(src, "seeds", f"must be a count >= 1 or a list of seeds, got {value!r}")
    if isinstance(value, int):
        if value < 1:
            raise _err(src, "seeds", f"must be a count >= 1 or a list of seeds, got {value}")
        if value > MAX_RUNS:
            raise _err(src, "seeds", f"{value} seeds, more than the limit of {MAX_RUNS} runs")
        return tuple(range(value))
    if isinstance(value, list) and value:
        ok = all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in value)
        if ok and len(set(value)) == len(value):
            return tuple(value)
    raise _err(src, "seeds", f"must be a count >= 1 or distinct seeds >= 0, got {value!r}")


def _axis_key(src: str, table: str, key: str, value: Any = None) -> str:
    from ..sim import SCENARIO_KEYS

    known = {k[0] for k in SCENARIO_KEYS}
    if key not in known and not key.startswith(("perimeters[", "robots[")):
        if isinstance(value, dict) and table == "grid":
            raise _err(src, f"{table}.{key}", "is a table, not an axis: quote a dotted axis "
                       f'key ("{key}.<key>" = [...])')  # fmt: skip
        raise _err(src, f"{table}.{key}", "is not a scenario key (see perimctl.SCENARIO_KEYS)")
    return key


def _freeze(src: str, key: str, value: Any) -> Any:
    """An axis value as a hashable one: lists become tuples; a table is refused."""
    if isinstance(value, list):
        return tuple(_freeze(src, key, v) for v in value)
    if isinstance(value, dict):
        raise _err(src, key, "a table cannot be an axis value; make each of its keys an "
                   f"axis instead ({key.split('.', 1)[1]}.<key>)")  # fmt: skip
    return value


def _grid(src: str, table: Any) -> tuple[tuple[str, ...], list[tuple[tuple[str, Any], ...]]]:
    if not isinstance(table, dict) or not table:
        raise _err(src, "grid", "must be a table of at least one axis")
    axes, values = [], []
    for key, vals in table.items():
        axes.append(_axis_key(src, "grid", key, vals))
        if not isinstance(vals, list) or not vals:
            raise _err(src, f"grid.{key}", "must be a non-empty list of values")
        if len(vals) > MAX_RUNS:
            raise _err(src, f"grid.{key}", f"{len(vals)} values, more than the limit of "
                       f"{MAX_RUNS} runs")  # fmt: skip
        frozen = [_freeze(src, f"grid.{key}", v) for v in vals]
        if min(len(set(frozen)), len(set(map(repr, frozen)))) < len(frozen):
            raise _err(src, f"grid.{key}", "holds the same value twice (the same runs)")
        values.append(frozen)
    size = math.prod(len(v) for v in values)
    if size > MAX_RUNS:
        dims = " x ".join(str(len(v)) for v in values)
        raise _err(src, "grid", f"{dims} = {size} points, more than the limit of {MAX_RUNS} runs")
    points = [tuple(zip(axes, combo, strict=True)) for combo in itertools.product(*values)]
    return tuple(axes), points


def _sample(src: str, table: Any) -> tuple[tuple[str, ...], list[tuple[tuple[str, Any], ...]]]:
    if not isinstance(table, dict):
        raise _err(src, "sample", "must be a table")
    t = dict(table)
    n, seed = t.pop("n", None), t.pop("seed", 0)
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise _err(src, "sample.n", f"must be a whole number >= 1, got {n!r}")
    if n > MAX_RUNS:
        raise _err(src, "sample.n", f"{n} points, more than the limit of {MAX_RUNS} runs")
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise _err(src, "sample.seed", f"must be a whole number >= 0, got {seed!r}")
    if not t:
        raise _err(src, "sample", "needs at least one axis besides n and seed")
    rng = np.random.default_rng(seed)
    axes = []
    draws: list[list[Any]] = []
    for key, spec in t.items():
        axes.append(_axis_key(src, "sample", key))
        if isinstance(spec, dict):
            if set(spec) != {"low", "high"}:
                raise _err(src, f"sample.{key}", "a range is { low = ..., high = ... }")
            lo, hi = spec["low"], spec["high"]
            ok = all(isinstance(v, int | float) and not isinstance(v, bool) for v in (lo, hi))
            if not ok or not (math.isfinite(lo) and math.isfinite(hi)) or not lo < hi:
                raise _err(src, f"sample.{key}", f"needs finite low < high, got {lo!r}, {hi!r}")
            draws.append([float(x) for x in rng.uniform(lo, hi, n)])
        elif isinstance(spec, list) and spec:
            frozen = [_freeze(src, f"sample.{key}", v) for v in spec]
            draws.append([frozen[int(j)] for j in rng.integers(0, len(spec), n)])
        else:
            raise _err(src, f"sample.{key}", "must be a {low, high} range or a list of values")
    points = [tuple(zip(axes, (d[i] for d in draws), strict=True)) for i in range(n)]
    return tuple(axes), points


def study_from_dict(
    data: Mapping[str, Any], *, source: str = "<study>", name: str | None = None,
    description: str = "", base: Path | None = None,
) -> StudySpec:  # fmt: skip
    """Validate a parsed study (the dict :func:`tomllib.loads` returns)."""
    src = source
    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise _err(src, unknown[0], f"unknown key (allowed: {', '.join(sorted(_TOP))})")
    if data.get("format", FORMAT) != FORMAT:
        raise _err(src, "format", f"must be {FORMAT!r} (or absent), got {data['format']!r}")
    scen = data.get("scenarios")
    if not isinstance(scen, list) or not scen:
        raise _err(src, "scenarios", "must be a non-empty list of scenario names or paths")
    scenarios = tuple(_scenario_ref(src, base, i, s) for i, s in enumerate(scen))
    seeds = _seeds(src, data.get("seeds", 1))
    duration = data.get("duration")
    if duration is not None:
        ok = isinstance(duration, int | float) and not isinstance(duration, bool)
        if not ok or not math.isfinite(duration) or duration <= 0:
            raise _err(src, "duration", f"must be a number of seconds > 0, got {duration!r}")
        duration = float(duration)
    metrics = data.get("metrics", list(METRICS))
    if not isinstance(metrics, list) or not metrics:
        raise _err(src, "metrics", "must be a non-empty list of metric names")
    for m in metrics:
        if m not in METRICS:
            raise _err(src, "metrics", f"unknown metric {m!r} (known: {', '.join(METRICS)})")
    if "grid" in data and "sample" in data:
        raise _err(src, "sample", "a study has [grid] or [sample], not both")
    axes: tuple[str, ...] = ()
    points: list[tuple[tuple[str, Any], ...]] = [()]
    if "grid" in data:
        axes, points = _grid(src, data["grid"])
    elif "sample" in data:
        axes, points = _sample(src, data["sample"])
    table = "grid" if "grid" in data else "sample"
    for axis in axes:
        own, why = _OWN_AXES.get(axis, ("", ""))
        if own == "seeds" or (own == "duration" and duration is not None):
            raise _err(src, f"{table}.{axis}", why)
    total = len(scenarios) * len(points) * len(seeds)
    if total > MAX_RUNS:
        factors = {"scenarios": len(scenarios), table: len(points), "seeds": len(seeds)}
        key = max(factors, key=lambda k: factors[k])
        raise _err(src, "sample.n" if key == "sample" else key,
                   f"{len(scenarios)} scenarios x {len(points)} points x {len(seeds)} seeds "
                   f"= {total} runs, more than the limit of {MAX_RUNS}")  # fmt: skip
    return StudySpec(
        name=name or Path(src).stem,
        source=src,
        description=description,
        scenarios=scenarios,
        points=tuple(points),
        seeds=seeds,
        duration=duration,
        metrics=tuple(dict.fromkeys(metrics)),
        axes=axes,
    )


def study_from_toml(
    text: str, *, source: str = "<study>", name: str | None = None, base: Path | None = None
) -> StudySpec:
    """Parse and validate study TOML text (see the module docstring)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise _err(source, "", f"invalid TOML: {' '.join(str(err).split())}") from None
    return study_from_dict(
        data, source=source, name=name, description=description_of(text), base=base
    )


def _builtin_dir() -> Any:
    return resources.files("perimctl.study") / "studies"


def list_studies() -> dict[str, str]:
    """Built-in studies: name -> first line of its description.

    Examples
    --------
    >>> from perimctl.study import list_studies
    >>> "smoke" in list_studies()
    True
    """
    return catalogue(_builtin_dir())


def load_study(name_or_path: str | Path) -> StudySpec:
    """Load a built-in study by name or a study file by path.

    Raises
    ------
    StudyError
        One line naming the file, the key and the problem.
    """
    ref = str(name_or_path)
    if ref in list_studies():
        entry = _builtin_dir() / f"{ref}.toml"
        return study_from_toml(entry.read_text(encoding="utf-8"), source=f"{ref}.toml", name=ref)
    path = Path(ref)
    if not path.is_file():
        raise StudyError(ref, "", "no such study file or built-in study")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise StudyError(ref, "", f"cannot read: {err}") from None
    return study_from_toml(text, source=str(path), name=path.stem, base=path.parent)
