"""One run of the collision study (perimctl.figures.ctrl_avoidance_measure): the collision
counter against a brute-force count, and bad arguments of the counter and of a run."""

from __future__ import annotations

import math

import numpy as np
import pytest

from perimctl.errors import InputError
from perimctl.figures.ctrl_avoidance_measure import count_collisions, run_scene
from perimctl.figures.ctrl_avoidance_scene import crossing_scene


def brute_force_entries(traj, threshold):
    """Pair entries into ``d < threshold``, one instant and one pair at a time."""
    t_n, r_n = traj.shape[:2]
    entries = contact = 0
    for i in range(r_n):
        for j in range(i + 1, r_n):
            was = False
            for k in range(t_n):
                dx, dy = traj[k, i, 0] - traj[k, j, 0], traj[k, i, 1] - traj[k, j, 1]
                now = math.hypot(dx, dy) < threshold
                entries += now and not was
                contact += now
                was = now
    return entries, contact


def test_two_robots_passing_through_each_other():
    x = np.linspace(-2.0, 2.0, 81)
    traj = np.stack([np.column_stack((x, 0 * x)), np.column_stack((-x, 0 * x + 0.1))], axis=1)
    c = count_collisions(traj, 0.4)
    assert (c.collisions, c.contact_steps) == brute_force_entries(traj, 0.4) == (1, 7)
    assert c.min_distance == pytest.approx(0.1)
    # back and forth three times: three entries
    back = np.concatenate([traj, traj[::-1], traj])
    assert count_collisions(back, 0.4).collisions == brute_force_entries(back, 0.4)[0] == 3


def test_counter_matches_brute_force_on_random_walks():
    rng = np.random.default_rng(7)
    steps = rng.normal(0.0, 0.08, (300, 6, 2))
    traj = np.cumsum(steps, axis=0) + rng.uniform(-1.0, 1.0, (1, 6, 2))
    traj = np.concatenate([traj, rng.uniform(-3, 3, (300, 6, 1))], axis=2)  # (T, R, 3)
    c = count_collisions(traj, 0.4)
    assert (c.collisions, c.contact_steps) == brute_force_entries(traj, 0.4)
    assert c.collisions > 3
    ii, jj = np.triu_indices(6, 1)
    assert c.min_distance == pytest.approx(
        np.hypot(*(traj[:, ii, :2] - traj[:, jj, :2]).transpose(2, 0, 1)).min()
    )
    # a pair already in contact at the first row counts once
    start = np.zeros((3, 2, 2))
    assert count_collisions(start, 0.4).collisions == 1
    assert count_collisions(np.zeros((5, 1, 2)), 0.4).collisions == 0


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: count_collisions(np.zeros((4, 2)), 0.4), r"^positions: must have shape"),
        (lambda: count_collisions(np.full((2, 2, 2), np.nan), 0.4), r"^positions: contain NaN"),
        (lambda: count_collisions(np.zeros((2, 2, 2)), 0.0), r"^threshold: must be a finite"),
        (lambda: run_scene("bogus", crossing_scene(4), duration=1.0), r"^variant: must be one"),
        (lambda: run_scene("none", "scene", duration=1.0), r"^scene: must be a CrossingScene"),
        (lambda: run_scene("none", crossing_scene(4), duration=0.01), r"^duration: 0\.01 s"),
    ],
)
def test_bad_arguments(call, match):
    with pytest.raises(InputError, match=match):
        call()
