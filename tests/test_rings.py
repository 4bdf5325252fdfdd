"""Ring kernels (perimctl._kernels.rings): the star-shaped certificate against GEOS."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from perimctl._kernels.rings import _simple_ring_code, _star_ring


def _polar(angles, radii, center=(0.0, 0.0)):
    return np.ascontiguousarray(
        np.c_[center[0] + radii * np.cos(angles), center[1] + radii * np.sin(angles)]
    )


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 100_000), n=st.integers(3, 300), rough=st.floats(0.0, 0.9),
       far=st.sampled_from([0.0, 1e3, 1e6]))  # fmt: skip
def test_star_rings_are_certified_and_geos_agrees(seed, n, rough, far):
    rng = np.random.default_rng(seed)
    ang = np.sort(rng.uniform(0.0, 2 * np.pi, size=n))
    if np.diff(np.append(ang, ang[0] + 2 * np.pi)).max() >= np.pi:
        return  # (a sector of pi or more: not star-shaped about every inner point)
    ring = _polar(ang, 1.0 + rough * rng.uniform(-1.0, 1.0, size=n), (far, -far))
    if _star_ring(ring):
        assert shapely.Polygon(ring).is_valid
        assert _simple_ring_code(ring) == 1


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 100_000), n=st.integers(3, 40), jitter=st.floats(0.0, 3.0))
def test_never_certifies_a_ring_geos_rejects(seed, n, jitter):
    # jittered circles: from star-shaped to badly self-crossing
    rng = np.random.default_rng(seed)
    ang = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    ring = np.ascontiguousarray(_polar(ang, np.ones(n)) + jitter * rng.normal(size=(n, 2)))
    if _star_ring(ring):
        assert shapely.Polygon(ring).is_valid


def test_a_ring_winding_twice_is_not_certified():
    ring = _polar(np.linspace(0.0, 4 * np.pi, 9, endpoint=False), np.ones(9))
    assert not shapely.Polygon(ring).is_valid  # every turn strictly counter-clockwise
    assert not _star_ring(ring) and _simple_ring_code(ring) == 0


@pytest.mark.parametrize(
    ("ring", "star", "code"),
    [
        ([[0, 0], [1, 0], [1, 1], [0, 1]], True, 1),  # square
        ([[0, 0], [0, 1], [1, 1], [1, 0]], False, 1),  # clockwise: the sweep decides
        ([[0, 0], [4, 0], [4, 1], [1, 1], [1, 3], [4, 3], [4, 4], [0, 4]], False, 1),  # a C
        ([[0, 0], [1, 0], [2, 0], [2, 1]], True, 1),  # collinear edges (the sweep: undecided)
        ([[0, 0], [2, 0], [1, 0], [1, 1]], False, -1),  # folding back: GEOS decides (invalid)
    ],
)
def test_certificate_and_code_on_small_rings(ring, star, code):
    r = np.ascontiguousarray(ring, dtype=float)
    assert _star_ring(r) is star
    assert _simple_ring_code(r) == code
