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


def test_matmul_rows_is_the_product_in_einsums_order_without_blas():
    from radar.numeric import dot_rows, matmul_rows

    rng = np.random.default_rng(3)
    m = rng.normal(size=(3, 4))
    for shape in [(6, 3), (0, 3), (2, 5, 3), (3,)]:
        v = rng.normal(size=shape)
        got = matmul_rows(v, m)
        assert got.shape == (*shape[:-1], 4)
        np.testing.assert_array_equal(got, np.einsum("...j,jk->...k", v, m))
        np.testing.assert_allclose(got, v @ m, rtol=1e-14, atol=1e-15)
        np.testing.assert_array_equal(dot_rows(v, m[:, 1]), got[..., 1])
    z = rng.normal(size=(5, 3)) + 1j * rng.normal(size=(5, 3))
    np.testing.assert_allclose(matmul_rows(z, m), z @ m, rtol=1e-14, atol=1e-15)
