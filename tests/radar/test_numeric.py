"""Small numerical kernels (radar.numeric)."""

import numpy as np
import pytest

from radar.numeric import cis, tones


@pytest.mark.parametrize("n", [1, 2, 7, 1600, 1601])
def test_tones_are_the_exponentials_of_their_arguments(n):
    # as accurate as exp(j omega k) itself: both carry the argument's rounding, |omega k| 1e-16 rad
    omega = np.array([-3.1, -0.5, 1e-4, 0.7, 3.14159])
    got = tones(omega, n)
    assert got.shape == (5, n)
    k = np.arange(n)
    exact = np.exp(1j * omega[:, None] * k)
    assert np.max(np.abs(got - exact)) < 4e-16 * max(n, 1) * 3.2 + 1e-15
    assert np.array_equal(got[:, 0], np.ones(5))
    assert np.max(np.abs(got - cis(omega[:, None] * k))) < 4e-16 * max(n, 1) * 3.2 + 1e-15
