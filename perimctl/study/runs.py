"""The runs of a study: one per (scenario, parameter point, seed), each with a stable id.

Examples
--------
>>> from perimctl.study import expand_runs, scenario_of, study_from_toml
>>> spec = study_from_toml('scenarios = ["single_circle"]\\nseeds = [3]\\nduration = 2.0\\n'
...                        '[grid]\\n"controller.wn" = [0.8, 1.2]\\n', source="s.toml")
>>> runs = expand_runs(spec)
>>> [(r.index, r.params, r.seed) for r in runs]
[(0, (('controller.wn', 0.8),), 3), (1, (('controller.wn', 1.2),), 3)]
>>> sc = scenario_of(runs[1])
>>> sc.controller.wn, sc.simulation.seed, sc.simulation.duration
(1.2, 3, 2.0)
"""

from __future__ import annotations

import hashlib
import json
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..sim import Scenario, ScenarioError, scenario_from_dict
from ..sim.scenario.files import builtin_dir, description_of
from .scenes import parse_random, random_scene
from .spec import StudyError, StudySpec

__all__ = ["RunSpec", "check_runs", "expand_runs", "scenario_of", "value_text"]

_PART = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?$")


@dataclass(frozen=True)
class RunSpec:
    """One run of a study (picklable: it is what a worker receives)."""

    study: str
    index: int
    scenario: str  #: built-in name or absolute path
    params: tuple[tuple[str, Any], ...]
    seed: int
    duration: float | None
    metrics: tuple[str, ...]

    @property
    def run_id(self) -> str:
        """Stable id: a hash of the scenario, the parameters, the seed and the duration."""
        key = json.dumps([self.scenario_name, list(map(list, self.params)), self.seed,
                          self.duration], sort_keys=True, default=str)  # fmt: skip
        return hashlib.sha1(key.encode()).hexdigest()[:16]

    @property
    def scenario_name(self) -> str:
        """The scenario's name (a file's stem)."""
        if self.scenario.endswith(".toml"):
            return Path(self.scenario).stem
        return self.scenario.replace(":", "_")


def value_text(value: Any) -> Any:
    """An axis value as the table holds it: a list value (a tuple) as its TOML-like text.

    Examples
    --------
    >>> from perimctl.study.runs import value_text
    >>> value_text((6, 0, 0.5)), value_text(1.2)
    ('[6, 0, 0.5]', 1.2)
    """
    if isinstance(value, tuple):
        return json.dumps(_thaw(value))
    return value


def _thaw(value: Any) -> Any:
    """A frozen axis value (tuples for lists) as the list a TOML file parses to."""
    if isinstance(value, tuple):
        return [_thaw(v) for v in value]
    return value


def expand_runs(spec: StudySpec) -> list[RunSpec]:
    """Every run of ``spec`` in the study's order (scenario, then point, then seed).

    ``spec`` holds at most :data:`perimctl.study.spec.MAX_RUNS` runs (checked when it was
    loaded).
    """
    runs: list[RunSpec] = []
    for scenario in spec.scenarios:
        for point in spec.points:
            for seed in spec.seeds:
                run = RunSpec(spec.name, len(runs), scenario, point, seed, spec.duration,
                              spec.metrics)  # fmt: skip
                runs.append(run)
    return runs


def _text(study: str, ref: str) -> tuple[str, dict[str, Any], str]:
    """Text, parsed document and source of a scenario file (one-line errors)."""
    if not ref.endswith(".toml"):
        text = (builtin_dir() / f"{ref}.toml").read_text(encoding="utf-8")
        return text, tomllib.loads(text), f"{ref}.toml"
    try:
        text = Path(ref).read_bytes().decode("utf-8-sig")
        return text, tomllib.loads(text), ref
    except OSError as err:
        raise StudyError(study, "", f"{ref}: cannot read: {err.strerror or err}") from None
    except UnicodeDecodeError:
        raise StudyError(study, "", f"{ref}: is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as err:
        raise StudyError(study, "", f"{ref}: invalid TOML: {' '.join(str(err).split())}") from None


def _set(doc: dict[str, Any], key: str, value: Any) -> None:
    """Write ``value`` at the key path ``key`` (``a.b[2].c``), creating tables."""
    node: Any = doc
    parts = key.split(".")
    for depth, part in enumerate(parts):
        m = _PART.match(part)
        if m is None:
            raise KeyError(key)
        name, idx = m.group(1), m.group(2)
        last = depth == len(parts) - 1
        if idx is None:
            if last:
                node[name] = _thaw(value)
            else:
                node = node.setdefault(name, {})
                if not isinstance(node, dict):
                    raise KeyError(key)
        else:
            seq = node.get(name)
            if not isinstance(seq, list) or int(idx) >= len(seq):
                raise KeyError(key)
            if last:
                seq[int(idx)] = _thaw(value)
            else:
                node = seq[int(idx)]


def scenario_of(run: RunSpec, *, check_paths: bool = True) -> Scenario:
    """The validated scenario of ``run`` (the base file with the run's values written in).

    A ``"random:RxP"`` scenario is the scene :func:`perimctl.study.scenes.random_scene`
    draws from the run's seed.

    Raises
    ------
    StudyError
        If a value makes the scenario invalid (one line naming the run and the key).
    """
    rnd = parse_random(run.scenario)
    if rnd is not None:
        text, source = "", f"{run.scenario} (seed {run.seed})"
        doc = random_scene(*rnd, seed=run.seed)
    else:
        text, doc, source = _text(run.study, run.scenario)
    where = f"{source} with " + ", ".join(
        f"{k} = {value_text(v) if isinstance(v, tuple) else repr(v)}" for k, v in run.params
    )
    try:
        for key, value in run.params:
            _set(doc, key, value)
        _set(doc, "simulation.seed", run.seed)
        if run.duration is not None:
            _set(doc, "simulation.duration", run.duration)
    except KeyError as err:
        raise StudyError(run.study, str(err.args[0]), f"has no place in {source}") from None
    try:
        return scenario_from_dict(
            doc, source=where if run.params else source, name=run.scenario_name,
            description=description_of(text), check_paths=check_paths,
        )  # fmt: skip
    except ScenarioError as err:
        raise StudyError(run.study, "", str(err)) from None


def check_runs(runs: list[RunSpec], *, source: str | None = None) -> None:
    """Validate the scenario of every run before any runs (the study's one validation path).

    A file scenario is validated once per parameter point (its seed only sets
    ``simulation.seed``); a ``"random:RxP"`` scene is drawn and validated for every seed,
    since every seed is another scene (30-70 ms each up to some 70 robots, 0.5 s at 256
    robots and 64 perimeters: a few percent of such a run).

    Parameters
    ----------
    runs : list of RunSpec
    source : str, optional
        The study file, named by the error (default: the study's name).

    Raises
    ------
    StudyError
        For the first run whose scenario is invalid (one line naming the study, the run and
        the key).
    """
    seen: set[tuple[Any, ...]] = set()
    for r in runs:
        key = (r.scenario, r.params, r.seed if parse_random(r.scenario) else None)
        if key not in seen:
            seen.add(key)
            try:
                scenario_of(r)
            except StudyError as err:
                if source is None or err.source != r.study:
                    raise
                raise StudyError(source, err.key, err.problem) from None
