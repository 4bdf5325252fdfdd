"""Shapes and motion models from specs; the fitted initial perimeters."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

import perimctl as pc
from perimctl.perimeter import shapes
from perimctl.sim.scenario.builders import (
    build_motion,
    build_motion_one,
    fit_perimeters,
    shape_kinds,
    shape_samples,
)


def test_shape_kinds_are_the_generators_but_the_callable_one():
    assert set(shape_kinds()) == set(shapes.__all__) - {"radial_shape"}
    assert "circle" in shape_kinds()


@pytest.mark.parametrize(
    "kind,params",
    [
        ("circle", (("radius", 2.0), ("n", 30))),
        ("ellipse", (("a", 3.0), ("b", 1.0), ("n", 40), ("center", (1.0, 2.0)))),
        ("star", (("n", 50), ("inner", 1.5), ("outer", 2.5))),
    ],
)
def test_shape_samples_are_the_generators_output(kind, params):
    spec = pc.ModelSpec(kind, params)
    got = shape_samples("s.toml", "perimeters[0].shape", spec)
    want = np.asarray(getattr(shapes, kind)(**spec.kwargs()), dtype=float)
    assert got.shape == want.shape and got.flags.writeable
    assert_allclose(got, want, rtol=0, atol=0)


def test_circle_samples_lie_on_the_circle():
    pts = shape_samples("s", "k", pc.ModelSpec("circle", (("radius", 2.0), ("n", 30))))
    assert_allclose(np.hypot(*pts.T), 2.0, atol=1e-12)


@pytest.mark.parametrize(
    "spec,pattern",
    [
        (pc.ModelSpec("blob"), r"^s: k\.kind: must be one of 'circle', 'ellipse', .*got 'blob'$"),
        (pc.ModelSpec("circle", (("radius", -1.0),)), r"^s: k\.radius: must be in \(0, 1e\+06\]"),
        (
            pc.ModelSpec("circle", (("colour", "red"),)),
            r"^s: k\.colour: unknown key for shape 'circle'",
        ),
    ],
)
def test_bad_shapes_name_the_key(spec, pattern):
    with pytest.raises(pc.ScenarioError, match=pattern):
        shape_samples("s", "k", spec)


def test_one_motion_is_the_model_itself_and_several_are_summed():
    walk = pc.ModelSpec("random_walk", (("speed", 0.02),))
    grow = pc.ModelSpec("radial", (("rate", 0.01), ("center", (0.0, 0.0))))
    one = build_motion([walk])
    assert isinstance(one, pc.RandomWalkMotion) and one.speed == 0.02
    both = build_motion([walk, grow])
    assert isinstance(both, pc.ComposedMotion)
    assert [type(m) for m in both.models] == [pc.RandomWalkMotion, pc.RadialMotion]
    assert build_motion([]) is None


@pytest.mark.parametrize(
    "spec,pattern",
    [
        (
            pc.ModelSpec("spin"),
            r"^m: motion\.kind: must be one of 'static', 'noise', 'random_walk', 'radial', "
            r"'morph', 'pinch', got 'spin'$",
        ),
        (pc.ModelSpec("static", (("rate", 1.0),)), r"motion\.rate: unknown key .*allowed: none"),
        (
            pc.ModelSpec("radial", (("rate", 0.1), ("center", (1.0,)))),
            r"motion\.center: must have 2",
        ),
        (pc.ModelSpec("morph", (("start", 0.0),)), r"motion\.target: missing"),
    ],
)
def test_bad_motions_name_the_key(spec, pattern):
    with pytest.raises(pc.ScenarioError, match=pattern):
        build_motion_one("m", "motion", spec)


def test_noise_wraps_a_static_model():
    m = build_motion([pc.ModelSpec("noise", (("sigma", 0.01),))])
    assert isinstance(m, pc.NoisyMotion)


def test_fit_perimeters_fits_every_source_with_the_scenario_settings():
    sc = pc.load_scenario("exp4_merge", check_paths=False)
    fitted = fit_perimeters(sc)
    assert [p.name for p in fitted] == [p.name for p in sc.perimeters]
    for p, src in zip(fitted, sc.perimeters, strict=True):
        assert p.degree == sc.perimeter.degree
        assert len(p.calculated_samples) == sc.perimeter.n_calculated
        assert_allclose(np.sort(p.samples, axis=0), np.sort(src.samples, axis=0), atol=0)
