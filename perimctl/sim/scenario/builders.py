"""Objects from scenario specs: shape samples, motion models and the fitted perimeters.

A ``{kind = ..., ...}`` shape table names a registered shape generator, a motion table a
registered motion model (parts of kind ``"shape"`` and ``"motion"`` of
:data:`perimctl.REGISTRY`: the generators of :mod:`perimctl.perimeter.shapes` and the
models of :mod:`perimctl.perimeter.motion`, and those of plug-ins). A table's keys are
checked against the part's keys class; a key typed
:class:`~perimctl.sim.scenario.schema.ModelSpec` (a morph's ``target``) is a nested shape
table, whose samples the model gets. Every error a generator or a model raises for its
parameters becomes a :class:`~perimctl.sim.scenario.errors.ScenarioError` naming the
key path of the table.

Examples
--------
>>> import perimctl as pc
>>> from perimctl.sim.scenario.builders import build_motion
>>> build_motion([pc.ModelSpec("random_walk", (("speed", 0.02),))]).speed
0.02
>>> build_motion([]) is None
True
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ...errors import InputError
from .errors import ScenarioError
from .schema import ModelSpec
from .values import check_params, model_spec, part_name, rekeyed, schema_of

if TYPE_CHECKING:
    from .schema import Scenario

__all__ = ["build_motion", "build_motion_one", "fit_perimeters", "shape_kinds", "shape_samples"]


def shape_kinds() -> tuple[str, ...]:
    """Names of the shape generators a ``shape`` table may name (the registered shapes)."""
    from ...registry import REGISTRY

    return REGISTRY.names("shape")


def _part(src: str, key: str, kind: str, spec: ModelSpec) -> Any:
    from ...registry import REGISTRY

    return REGISTRY.get(kind, part_name(src, f"{key}.kind", spec.kind, kind))


def _call(src: str, key: str, part: Any, kwargs: dict[str, Any]) -> Any:
    """The part's factory called with the table's keys (its own defaults for the others)."""
    try:
        return part.factory(**part.preset, **kwargs)
    except InputError as err:
        raise rekeyed(src, key, err, kwargs) from None
    except (TypeError, ValueError) as err:
        raise ScenarioError(src, key, str(err).splitlines()[0]) from None


def shape_samples(src: str, key: str, spec: ModelSpec) -> np.ndarray:
    """Samples from the registered shape generator named ``spec.kind``.

    Returns
    -------
    ndarray, shape (n, 2)
        A fresh, writable float array.
    """
    part = _part(src, key, "shape", spec)
    pts = _call(src, key, part, check_params(src, key, spec, part.keys, what="shape"))
    return np.array(pts, dtype=float).reshape(-1, 2)


def build_motion_one(src: str, key: str, spec: ModelSpec) -> Any:
    """The motion model of one ``{kind = ..., ...}`` table at ``key``."""
    part = _part(src, key, "motion", spec)
    kwargs = check_params(src, key, spec, part.keys, what="motion")
    for name, (hint, _) in schema_of(part.keys).items():
        if hint is ModelSpec and name in kwargs:  # a nested shape table: its samples
            kwargs[name] = shape_samples(
                src, f"{key}.{name}", model_spec(src, f"{key}.{name}", kwargs[name])
            )
    return _call(src, key, part, kwargs)


def build_motion(
    spec: Sequence[ModelSpec], *, source: str = "<scenario>", key: str = "motion"
) -> Any:
    """The motion model of a perimeter: its models summed in order (None if static).

    Parameters
    ----------
    spec : sequence of ModelSpec
        ``PerimeterSource.motion``.
    source, key : str
        Named in error messages.

    Returns
    -------
    perimctl.MotionModel or None
        One model, a :class:`perimctl.ComposedMotion` of several, or None for none.
    """
    from ... import perimeter

    models = [build_motion_one(source, key, m) for m in spec]
    if not models:
        return None
    if len(models) == 1:
        return models[0]
    return perimeter.ComposedMotion(tuple(models))


def fit_perimeters(sc: Scenario) -> tuple:
    """The initial perimeters of ``sc`` fitted as :class:`perimctl.Perimeter`."""
    from ...perimeter import Perimeter

    out = []
    for j, p in enumerate(sc.perimeters):
        try:
            out.append(
                Perimeter(
                    p.samples,
                    name=p.name,
                    degree=sc.perimeter.degree,
                    n_calculated=sc.perimeter.n_calculated,
                )
            )
        except InputError as err:
            key = f"perimeters[{j}].{'samples' if p.shape is None else 'shape'}"
            raise ScenarioError(sc.source, key, err.problem) from None
    return tuple(out)
