"""sng.comfort.savgol_filter against scipy.signal.savgol_filter's documented behaviour (mode
"interp", the default, which NAVSIM's pdm_comfort_metrics.py uses), and against scipy itself where
it is installed (it is not in the project's venv: that test is skipped there)."""

from __future__ import annotations

import numpy as np
import pytest

from sng.comfort import savgol_filter, savgol_matrix


def test_scipy_docstring_example() -> None:
    """scipy's savgol_filter docstring: x = [2, 2, 5, 2, 1, 0, 1, 4, 9], window 5, order 2 ->
    [1.66, 3.17, 3.54, 2.86, 0.66, 0.17, 1., 4., 9.] (2 decimals; the last five samples are a
    parabola, which the edge fit keeps)."""
    x = np.array([2, 2, 5, 2, 1, 0, 1, 4, 9], float)
    np.testing.assert_allclose(savgol_filter(x, 5, 2),
                               [1.66, 3.17, 3.54, 2.86, 0.66, 0.17, 1.0, 4.0, 9.0], atol=0.005)


def test_scipy_coefficients() -> None:
    """savgol_coeffs(5, 2) = [-0.08571429, 0.34285714, 0.48571429, 0.34285714, -0.08571429] and,
    deriv=1, [0.2, 0.1, 0, -0.1, -0.2] in convolution order (= reversed on the samples): the
    interior rows of the filter matrix."""
    m = savgol_matrix(9, 5, 2)
    np.testing.assert_allclose(m[4, 2:7], [-0.08571429, 0.34285714, 0.48571429, 0.34285714,
                                           -0.08571429], atol=1e-8)
    d = savgol_matrix(9, 5, 2, deriv=1)
    np.testing.assert_allclose(d[4, 2:7], [-0.2, -0.1, 0.0, 0.1, 0.2], atol=1e-12)


@pytest.mark.parametrize("window", [6, 8])
def test_even_window_evaluates_the_interior_half_a_sample_late(window: int) -> None:
    """scipy >= 1.8 accepts even windows (scipy PR 14342); the interior is evaluated at the
    window's middle, half a sample after the output index, the edges at the samples (scipy
    issue 24512: a parabola t^2, order 2, comes out as (i + 0.5)^2 inside, exact at the ends)."""
    i = np.arange(20, dtype=float)
    y = savgol_filter(i**2, window, 2)
    half = window // 2
    np.testing.assert_allclose(y[:half], i[:half] ** 2, atol=1e-9)
    np.testing.assert_allclose(y[-half:], i[-half:] ** 2, atol=1e-9)
    np.testing.assert_allclose(y[half:-half], (i[half:-half] + 0.5) ** 2, atol=1e-9)


def test_polynomials_and_derivatives_are_reproduced() -> None:
    """An order-p fit reproduces a degree-p polynomial and its derivatives (odd window), with
    delta scaling the derivative; window = all samples: one fit for every output."""
    t = 0.1 * np.arange(41)
    y = 1.0 - 2.0 * t + 0.7 * t**2
    np.testing.assert_allclose(savgol_filter(y, 41, 2), y, atol=1e-9)
    np.testing.assert_allclose(savgol_filter(y, 41, 2, deriv=1, delta=0.1), -2.0 + 1.4 * t,
                               atol=1e-9)
    np.testing.assert_allclose(savgol_filter(y, 5, 3, deriv=2, delta=0.1), 1.4, atol=1e-8)
    np.testing.assert_array_equal(savgol_filter(y, 5, 1, deriv=2), 0.0)   # deriv > order: 0
    batch = np.stack([y, 2 * y])
    np.testing.assert_allclose(savgol_filter(batch, 7, 2)[1], 2 * savgol_filter(y, 7, 2))


def test_degenerate_sizes_and_bad_arguments() -> None:
    for n in (1, 2, 3, 100):
        x = np.arange(n, dtype=float)
        window, order = (1, 0) if n < 3 else (3, 1)
        np.testing.assert_allclose(savgol_filter(x, window, order), x, atol=1e-9)
    assert savgol_filter(np.zeros((0, 5)), 5, 2).shape == (0, 5)
    with pytest.raises(ValueError, match="window must be an int in \\[1, n = 4\\]"):
        savgol_filter(np.zeros(4), 5, 2)
    with pytest.raises(ValueError, match="polyorder must be an int in \\[0, window = 3\\)"):
        savgol_filter(np.zeros(4), 3, 3)
    with pytest.raises(ValueError, match="delta must be finite and > 0, got nan"):
        savgol_filter(np.zeros(4), 3, 2, deriv=1, delta=float("nan"))
    assert np.isnan(savgol_filter(np.array([0.0, np.nan, 0.0, 0.0, 0.0]), 5, 2)).all()


@pytest.mark.parametrize("window, polyorder, deriv", [(41, 2, 0), (8, 2, 0), (41, 2, 1),
                                                      (5, 2, 1), (5, 3, 2), (6, 2, 1)])
def test_equals_scipy_where_installed(window: int, polyorder: int, deriv: int) -> None:
    signal = pytest.importorskip("scipy.signal")
    x = np.random.default_rng(window + 10 * deriv).normal(size=(3, 41))
    want = signal.savgol_filter(x, window, polyorder, deriv=deriv, delta=0.1, axis=-1)
    np.testing.assert_allclose(savgol_filter(x, window, polyorder, deriv, 0.1), want,
                               atol=1e-9)
