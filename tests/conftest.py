"""Fixtures shared by several test modules."""

import numpy as np
import pytest


@pytest.fixture
def looping_box_ring() -> np.ndarray:
    """A 4 x 1 m box with 8 samples on every side: simple as a polygon, but the uneven
    spacing (0.5 m along the long sides, 0.125 m along the short ones) makes its
    degree-20 interpolant loop."""
    side = np.linspace(0.0, 1.0, 8, endpoint=False)
    return np.vstack(
        [
            np.c_[4 * side, 0 * side],
            np.c_[4 + 0 * side, side],
            np.c_[4 - 4 * side, 1 + 0 * side],
            np.c_[0 * side, 1 - side],
        ]
    )
