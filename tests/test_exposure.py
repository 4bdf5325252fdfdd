"""Hazard exposure flags (perimctl.sim.exposure): the R-tree pair search against brute force."""

from __future__ import annotations

import contextlib

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

import perimctl as pc
from perimctl.navigation.planning import thinned_samples
from perimctl.sim import exposure
from perimctl.sim.exposure import HazardLog


def _brute_flags(pos, assigned, pers, pid_index, radius):
    """Every (position, region) pair tested exactly: no boxes, no index (independent)."""
    n, r = pos.shape[:2]
    out = np.zeros((n, r), dtype=bool)
    for p in pers:
        region = shapely.Polygon(thinned_samples(p))
        pid = pid_index[p.name]
        d = shapely.distance(region, shapely.points(pos.reshape(-1, 2))).reshape(n, r)
        out |= (d <= radius) & (assigned != pid)
    return out


def _scene(seed, n_pers, n_robots, rows):
    rng = np.random.default_rng(seed)
    pers = []
    for j in range(n_pers):
        c = rng.uniform(-10.0, 10.0, size=2)
        ring = pc.circle(n=30, radius=float(rng.uniform(0.5, 2.0)), center=c)
        pers.append(pc.Perimeter(ring, name=f"P{j}", degree=3, n_calculated=200))
    pos = rng.uniform(-12.0, 12.0, size=(rows, n_robots, 2))
    assigned = rng.integers(-1, n_pers, size=(rows, n_robots))
    return pers, {p.name: j for j, p in enumerate(pers)}, pos, assigned


@contextlib.contextmanager
def _pair_search(dense_pairs):
    """Force the R-tree (0) or the all-pairs comparison (huge) of the pair search."""
    was = exposure.DENSE_PAIRS
    exposure.DENSE_PAIRS = dense_pairs
    try:
        yield
    finally:
        exposure.DENSE_PAIRS = was


@pytest.mark.parametrize("dense_pairs", [0, 10**12], ids=["rtree", "all-pairs"])
@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n_pers=st.integers(1, 12),
    n_robots=st.integers(1, 40),
    radius=st.floats(0.05, 1.0),
)
def test_flags_match_brute_force(dense_pairs, seed, n_pers, n_robots, radius):
    pers, index, pos, assigned = _scene(seed, n_pers, n_robots, rows=3)
    log = HazardLog(n_robots, radius=radius, capacity=1)
    with _pair_search(dense_pairs):
        log.record(pos, assigned, pers, index)
    want = _brute_flags(pos, assigned, pers, index, radius)
    np.testing.assert_array_equal(log.result(3), want)


@pytest.mark.parametrize("dense_pairs", [0, 10**12], ids=["rtree", "all-pairs"])
def test_position_on_box_edge_is_tested(dense_pairs):
    # the grown box is closed: a footprint touching the region from the box's corner
    # direction (on the box's edge) is still tested exactly
    a = pc.Perimeter(pc.circle(n=40, radius=1.0), name="A", degree=5)
    box = np.array(a._bounds)
    pos = np.array([[[box[2] + 0.2, 0.0], [box[2] + 0.2 + 1e-9, 0.0]]])
    log = HazardLog(2, radius=0.2)
    with _pair_search(dense_pairs):
        log.record(pos, np.full((1, 2), -1), [a], {"A": 0})
    assert log.result(1).tolist() == [[True, False]]


@pytest.mark.parametrize("own", [0, -1])
def test_own_target_does_not_count(own):
    a = pc.Perimeter(pc.circle(n=40, radius=1.0), name="A", degree=5)
    log = HazardLog(1, radius=0.2)
    log.record(np.zeros((2, 1, 2)), np.full((2, 1), own), [a], {"A": 0})
    assert log.result(2)[:, 0].tolist() == [own == -1] * 2


def test_batches_append_rows_and_grow():
    pers, index, pos, assigned = _scene(3, 5, 7, rows=9)
    log = HazardLog(7, radius=0.3, capacity=2)
    for lo in range(0, 9, 4):  # uneven batches of rows, the log grows past its capacity
        log.record(pos[lo : lo + 4], assigned[lo : lo + 4], pers, index)
    assert log.done == 9
    np.testing.assert_array_equal(log.result(9), _brute_flags(pos, assigned, pers, index, 0.3))
