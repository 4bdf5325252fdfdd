"""Power-form kernels (perimctl._kernels.power): Horner's rule against independent answers."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from perimctl._kernels.power import _horner_calc


def _plain_horner(power, g, z):
    """One row at a time, the powers from k down (the arithmetic the kernel must keep)."""
    out = np.empty((g.size, 2))
    k = power.shape[1] - 1
    for r in range(g.size):
        x, y = power[g[r], k]
        for q in range(k - 1, -1, -1):
            x = x * z[r] + power[g[r], q, 0]
            y = y * z[r] + power[g[r], q, 1]
        out[r] = x, y
    return out


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n_int=st.integers(1, 6), k=st.integers(0, 21),
       rows=st.integers(0, 40))  # fmt: skip
def test_horner_rows_in_blocks_equal_one_row_at_a_time(seed, n_int, k, rows):
    # runs of 0..n rows on an interval: blocks of four and the remainder
    rng = np.random.default_rng(seed)
    power = rng.normal(size=(n_int, k + 1, 2))
    g = np.sort(rng.integers(0, n_int, size=rows)).astype(np.int64)
    z = rng.uniform(-1.0, 1.0, size=rows)
    calc = np.empty((rows, 2))
    _horner_calc(power, g, z, calc)
    np.testing.assert_array_equal(calc, _plain_horner(power, g, z))
    for c in range(2):  # and the polynomial itself (numpy's own evaluation)
        want = [np.polynomial.polynomial.polyval(z[r], power[g[r], :, c]) for r in range(rows)]
        assert_allclose(calc[:, c], want, rtol=1e-12, atol=1e-12 * np.abs(power).sum())
