"""Fourier fits with a free fundamental frequency (Bruzzo et al. 2013 eq. 19, Bruzzo et al. (Sports Engineering)
eq. 22) and agreement tools."""

import numpy as np
import pytest

from skatesim.errors import SkatesimError
from skatesim.metrics import pearson_r
from skatesim.signals.fourier_free import (
    cos_first_coefficients, fit_fourier_free_w, fourier_cos_first, sum_of_squares,
)
from skatesim.ski.agreement import LOA_FACTOR, agreement, bland_altman, residual_histogram

W, A0 = 7.3, 800.0
A = np.array([120.0, -40.0, 15.0])   # cos
B = np.array([-60.0, 25.0, 8.0])     # sin


def _signal(t, w=W):
    k = np.arange(1, 4)
    return A0 + np.cos(np.outer(t, k * w)) @ A + np.sin(np.outer(t, k * w)) @ B


def test_free_w_fit_recovers_known_frequency_and_coefficients():
    t = np.arange(0.0, 0.5505, 0.001)
    series, w, r = fit_fourier_free_w(t, _signal(t), 3)
    assert w == pytest.approx(W, rel=1e-7)
    c = cos_first_coefficients(series)
    assert c["a0"] == pytest.approx(A0, rel=1e-7)
    np.testing.assert_allclose(c["a"], A, rtol=1e-6, atol=1e-5)
    np.testing.assert_allclose(c["b"], B, rtol=1e-6, atol=1e-5)
    assert r == pytest.approx(1.0, abs=1e-12)
    # a start value near the truth converges to the same fit
    _, w2, _ = fit_fourier_free_w(t, _signal(t), 3, w0=6.0)
    assert w2 == pytest.approx(W, rel=1e-7)


def test_free_w_fit_with_noise_is_a_least_squares_minimum():
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 0.59, 0.001)
    y = _signal(t) + rng.normal(0.0, 10.0, t.size)
    series, w, r = fit_fourier_free_w(t, y, 3)
    # less than one period of the fundamental: w is only loosely determined by noisy data,
    # but the fit must be at least as good as the true frequency
    assert w == pytest.approx(W, rel=0.05)
    assert sum_of_squares(t, y, w, 3) <= sum_of_squares(t, y, W, 3)
    # r is eq. 20 between the samples and the returned series
    assert r == pytest.approx(pearson_r(y, series(t)), rel=1e-12)
    assert series.rms == pytest.approx(np.sqrt(np.mean((series(t) - y) ** 2)), rel=1e-12)
    # the fitted w minimises S(w) locally (amplitudes eliminated)
    s0 = sum_of_squares(t, y, w, 3)
    for dw in (-1e-3, 1e-3):
        assert sum_of_squares(t, y, w + dw, 3) >= s0


def test_cos_first_series_with_negative_w_and_its_derivatives():
    w, a0, a, b = -0.61263, 3.0, [0.5, -0.2], [0.1, 0.3]
    s = fourier_cos_first(w, a0, a, b)
    t = np.linspace(0.0, 0.55, 12)
    k = np.arange(1, 3)
    direct = a0 + np.cos(np.outer(t, k * w)) @ a + np.sin(np.outer(t, k * w)) @ b
    np.testing.assert_allclose(s(t), direct, rtol=1e-13)
    h = 1e-5
    np.testing.assert_allclose(s(t, 1), (s(t + h) - s(t - h)) / (2 * h), rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(s(t, 2), (s(t + h, 1) - s(t - h, 1)) / (2 * h), rtol=1e-6, atol=1e-8)
    back = fourier_cos_first(**cos_first_coefficients(s))
    np.testing.assert_allclose(back(t), s(t), rtol=1e-13)


def test_fit_errors_are_skatesim_errors():
    t = np.linspace(0, 1, 50)
    with pytest.raises(SkatesimError, match="n_harmonics"):
        fit_fourier_free_w(t, t, 0)
    with pytest.raises(SkatesimError, match="valid samples"):
        fit_fourier_free_w(t[:5], t[:5], 3)
    with pytest.raises(SkatesimError, match="same length|1-D"):
        fit_fourier_free_w(t, t[:-1], 2)
    with pytest.raises(SkatesimError, match="w0"):
        fit_fourier_free_w(t, np.sin(5 * t), 1, w0=-1.0)
    with pytest.raises(SkatesimError, match="non-zero"):
        fourier_cos_first(0.0, 1.0, [1.0], [1.0])


def test_bland_altman_recovers_offset_and_limits():
    rng = np.random.default_rng(7)
    meas = 800 + 100 * np.sin(np.linspace(0, 6, 20000))
    model = meas + 12.0 + rng.normal(0.0, 5.0, meas.size)
    ba = bland_altman(model, meas)
    assert ba["bias"] == pytest.approx(12.0, abs=0.15)
    assert ba["sd"] == pytest.approx(5.0, rel=0.02)
    assert ba["upper"] - ba["bias"] == pytest.approx(LOA_FACTOR * ba["sd"])
    assert ba["bias"] - ba["lower"] == pytest.approx(LOA_FACTOR * ba["sd"])
    assert ba["within"] == pytest.approx(0.95, abs=0.01)       # normal differences
    a = agreement(np.arange(meas.size) * 1e-3, model, meas)
    assert a["pearson_r"] > 0.99 and a["bias"] == pytest.approx(ba["bias"])
    counts, edges = residual_histogram(model - meas)
    assert counts.sum() == meas.size and edges.size == counts.size + 1
    with pytest.raises(SkatesimError):
        bland_altman([1.0, 2.0], [1.0])
