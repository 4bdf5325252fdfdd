"""Hazard exposure flags (perimctl.sim.exposure): the box sweep against brute force."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

import perimctl as pc
from perimctl.navigation.planning import thinned_samples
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


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n_pers=st.integers(1, 12),
    n_robots=st.integers(1, 40),
    radius=st.floats(0.05, 1.0),
)
def test_flags_match_brute_force(seed, n_pers, n_robots, radius):
    pers, index, pos, assigned = _scene(seed, n_pers, n_robots, rows=3)
    log = HazardLog(n_robots, radius=radius, capacity=1)
    log.record(pos, assigned, pers, index)
    want = _brute_flags(pos, assigned, pers, index, radius)
    np.testing.assert_array_equal(log.result(3), want)


def test_position_on_box_edge_is_tested():
    # the grown box is closed: a footprint touching the region from the box's corner
    # direction (on the box's edge) is still tested exactly
    a = pc.Perimeter(pc.circle(n=40, radius=1.0), name="A", degree=5)
    box = np.array(a._bounds)
    pos = np.array([[[box[2] + 0.2, 0.0], [box[2] + 0.2 + 1e-9, 0.0]]])
    log = HazardLog(2, radius=0.2)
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


_coord = st.floats(-50.0, 50.0, allow_nan=False).map(lambda v: round(v, 1))  # (ties likely)


@settings(max_examples=60, deadline=None)
@given(
    rows=st.integers(1, 4),
    robots=st.integers(1, 12),
    boxes=st.lists(st.tuples(_coord, _coord, st.floats(0.0, 30.0), st.floats(0.0, 8.0)),
                   max_size=15),
    seed=st.integers(0, 2**16),
)
def test_points_in_boxes_are_the_all_pairs_comparison(rows, robots, boxes, seed):
    """The sorted sweep finds exactly the (position, box) pairs of comparing every position
    with every closed box: positions on edges and corners, empty and very wide boxes."""
    from perimctl._kernels.boxes import points_in_boxes

    b = np.array([(x, y, x + w, y + h) for x, y, w, h in boxes]).reshape(-1, 4)
    rng = np.random.default_rng(seed)
    pos = np.round(rng.uniform(-60.0, 60.0, size=(rows, robots, 2)), 1)
    if len(b):  # some positions exactly on box corners and edges
        k = rng.integers(0, len(b), size=(rows, robots))
        on = rng.random((rows, robots)) < 0.5
        pos[on, 0] = b[k[on], 2]
        pos[on, 1] = b[k[on], 1]
    li, pj = points_in_boxes(pos, b)
    flat = pos.reshape(-1, 2)
    want = {
        (i, j)
        for i in range(len(flat))
        for j in range(len(b))
        if b[j, 0] <= flat[i, 0] <= b[j, 2] and b[j, 1] <= flat[i, 1] <= b[j, 3]
    }
    got = list(zip(li.tolist(), pj.tolist(), strict=True))
    assert len(got) == len(set(got)) and set(got) == want
