"""Objects from scenario specs: shape samples, motion models and the fitted perimeters.

A ``{kind = ..., ...}`` shape table names a generator of
:mod:`perimctl.perimeter.shapes`; a motion table names one of
:data:`~perimctl.sim.scenario.schema.MOTION_KINDS` (a model of
:mod:`perimctl.perimeter.motion`). Every error a generator or a model raises for its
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
from .schema import MOTION_KINDS, MOTION_PARAMS, SHAPE_PARAMS, ModelSpec
from .values import check_params, model_spec, vector

if TYPE_CHECKING:
    from .schema import Scenario

__all__ = ["build_motion", "build_motion_one", "fit_perimeters", "shape_kinds", "shape_samples"]


def shape_kinds() -> tuple[str, ...]:
    """Names of the shape generators a ``shape`` table may name (file order of the module)."""
    from ...perimeter import shapes

    return tuple(n for n in getattr(shapes, "__all__", ()) if n != "radial_shape")


def shape_samples(src: str, key: str, spec: ModelSpec) -> np.ndarray:
    """Samples from the :mod:`perimctl.perimeter.shapes` generator named ``spec.kind``.

    Returns
    -------
    ndarray, shape (n, 2)
        A fresh, writable float array.
    """
    from ...perimeter import shapes

    names = shape_kinds()
    fn = getattr(shapes, spec.kind, None) if spec.kind in names else None
    if fn is None:
        raise ScenarioError(
            src, f"{key}.kind", f"unknown shape {spec.kind!r} (known: {', '.join(names)})"
        )
    kwargs = spec.kwargs()
    if spec.kind in SHAPE_PARAMS:
        kwargs = check_params(src, key, spec, SHAPE_PARAMS[spec.kind], what="shape")
    try:
        pts = fn(**kwargs)
    except InputError as err:
        raise _rekeyed(src, key, err, kwargs) from None
    except (TypeError, ValueError) as err:
        raise ScenarioError(src, key, str(err).splitlines()[0]) from None
    return np.array(pts, dtype=float).reshape(-1, 2)


def build_motion_one(src: str, key: str, spec: ModelSpec) -> Any:
    """The motion model of one ``{kind = ..., ...}`` table at ``key``."""
    from ... import perimeter

    if spec.kind not in MOTION_KINDS:
        raise ScenarioError(
            src,
            f"{key}.kind",
            f"unknown motion {spec.kind!r} (known: {', '.join(sorted(MOTION_KINDS))})",
        )
    cls_name, allowed = MOTION_KINDS[spec.kind]
    kwargs = spec.kwargs()
    for k in kwargs:
        if k not in allowed:
            raise ScenarioError(
                src,
                f"{key}.{k}",
                f"unknown key for motion {spec.kind!r} (allowed: {', '.join(allowed) or 'none'})",
            )
    if spec.kind in MOTION_PARAMS:
        kwargs = check_params(src, key, spec, MOTION_PARAMS[spec.kind], what="motion")
    elif "center" in kwargs:
        kwargs["center"] = vector(src, f"{key}.center", kwargs["center"], 2)
    if spec.kind == "morph":
        if "target" not in kwargs:
            raise ScenarioError(
                src, f"{key}.target", 'missing (a shape table, e.g. { kind = "star", ... })'
            )
        kwargs["target"] = shape_samples(
            src, f"{key}.target", model_spec(src, f"{key}.target", kwargs["target"])
        )
    if spec.kind == "noise":
        kwargs["model"] = perimeter.StaticMotion()
    try:
        return getattr(perimeter, cls_name)(**kwargs)
    except InputError as err:
        raise _rekeyed(src, key, err, kwargs) from None
    except (TypeError, ValueError) as err:
        raise ScenarioError(src, key, str(err).splitlines()[0]) from None


def _rekeyed(src: str, key: str, err: InputError, kwargs: dict[str, Any]) -> ScenarioError:
    """A generator's or model's error at the key path of the parameter it names.

    ``PinchMotion.stop: must be after start`` of the table at ``perimeters[0].motion``
    becomes ``perimeters[0].motion.stop: must be after start``; an error naming no
    parameter of the table keeps the table's path and the whole message.
    """
    name = err.field.rsplit(".", 1)[-1]
    if name in kwargs:
        return ScenarioError(src, f"{key}.{name}", err.problem)
    return ScenarioError(src, key, str(err))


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
