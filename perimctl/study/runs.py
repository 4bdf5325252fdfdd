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

import copy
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

__all__ = ["RunSpec", "expand_runs", "scenario_of"]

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


def expand_runs(spec: StudySpec) -> list[RunSpec]:
    """Every run of ``spec`` in the study's order (scenario, then point, then seed)."""
    runs: list[RunSpec] = []
    for scenario in spec.scenarios:
        for point in spec.points:
            for seed in spec.seeds:
                run = RunSpec(spec.name, len(runs), scenario, point, seed, spec.duration,
                              spec.metrics)  # fmt: skip
                runs.append(run)
    return runs


def _text(ref: str) -> tuple[str, str]:
    if ref.endswith(".toml"):
        return Path(ref).read_text(encoding="utf-8"), ref
    return (builtin_dir() / f"{ref}.toml").read_text(encoding="utf-8"), f"{ref}.toml"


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
                node[name] = value
            else:
                node = node.setdefault(name, {})
                if not isinstance(node, dict):
                    raise KeyError(key)
        else:
            seq = node.get(name)
            if not isinstance(seq, list) or int(idx) >= len(seq):
                raise KeyError(key)
            if last:
                seq[int(idx)] = value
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
        text, source = _text(run.scenario)
        doc = copy.deepcopy(tomllib.loads(text))
    where = f"{source} with " + ", ".join(f"{k} = {v!r}" for k, v in run.params)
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
