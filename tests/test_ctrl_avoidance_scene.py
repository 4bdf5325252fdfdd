"""The crossing scene of the collision study (perimctl.figures.ctrl_avoidance_scene): start
poses apart and drawn by the seed, the targets, bad arguments."""

from __future__ import annotations

import numpy as np
import pytest

from perimctl.errors import InputError
from perimctl.figures.ctrl_avoidance_scene import crossing_scene


def test_scene_start_poses_are_separated_and_vary_with_the_seed():
    a, b = crossing_scene(32, seed=0), crossing_scene(32, seed=1)
    for s in (a, b):
        ii, jj = np.triu_indices(32, 1)
        assert np.hypot(*(s.poses[ii, :2] - s.poses[jj, :2]).T).min() >= 0.85
    assert not np.allclose(a.poses, b.poses)
    np.testing.assert_array_equal(a.poses, crossing_scene(32, seed=0).poses)
    assert a.targets(3)[:, 0].tolist() == [2, 0, 2]


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: crossing_scene(33), r"^n_robots: must be an integer in 2\.\.32, got 33$"),
        (lambda: crossing_scene(8, seed=-1), r"^seed: must be an integer"),
    ],
)
def test_bad_arguments(call, match):
    with pytest.raises(InputError, match=match):
        call()
