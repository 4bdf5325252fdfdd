"""Sec. 4.1's curve claims (Fig. 4.1 smooth fits, Fig. 1.3 degrees) can fail."""

from __future__ import annotations

import numpy as np

import perimctl.figures as pf
from perimctl.figures.fit_claims import (
    degree_claim,
    degree_comparison,
    fit_quality,
    smooth_fit_claim,
)


def test_smooth_fit_holds_on_the_scenes_and_fails_on_a_wiggle():
    rows = fit_quality()
    assert smooth_fit_claim(rows).verdict == pf.REPRODUCED
    assert all(r["max_sample_distance"] < 1e-6 for r in rows)
    bad = [dict(rows[0], curvature_ratio=3.0), *rows[1:]]
    assert smooth_fit_claim(bad).verdict == pf.DIFFERS
    loose = [dict(rows[0], max_sample_distance=0.05), *rows[1:]]
    assert smooth_fit_claim(loose).verdict == pf.DIFFERS
    looped = [dict(rows[0], simple=False), *rows[1:]]
    c = smooth_fit_claim(looped)
    assert c.verdict == pf.DIFFERS and "self-intersecting" in c.measured


def test_uneven_samples_make_the_degree_20_curve_wiggle():
    # a circle with a cluster of samples and a long gap: the high-degree fit overshoots
    a = np.r_[np.linspace(0, 0.6, 16), np.linspace(3.5, 2 * np.pi, 10, endpoint=False)]
    ring = 4.0 * np.c_[np.cos(a), np.sin(a)]
    from perimctl.figures.fit_claims import _quality

    q = _quality(ring, 20, 1000)
    assert q["max_curvature"] / q["max_sample_curvature"] > 1.5


def test_degrees_differ_but_all_interpolate():
    rows = degree_comparison()
    c = degree_claim(rows)
    assert c.verdict == pf.REPRODUCED
    assert [r["degree"] for r in rows] == [1, 2, 3, 5, 10, 20]
    # the same curve at every degree: nothing to compare
    same = [dict(r, distance_to_next=0.0 if r["distance_to_next"] is not None else None)
            for r in rows]  # fmt: skip
    assert degree_claim(same).verdict == pf.DIFFERS
