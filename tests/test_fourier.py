"""Tests of the linear-plus-Fourier parametrisation (Schwab et al., eq. 16)."""

import numpy as np
import pytest
import sympy as sp

from skatesim.errors import SkatesimError
from skatesim.signals import (
    FourierSeries,
    PiecewiseSeries,
    fit_fourier,
    fit_piecewise,
    goodness_of_fit,
)
import skatesim.signals as signals

C0, C1 = 0.4, 1.7
A = np.array([0.3, -0.05, 0.02, 0.01, -0.004])
B = np.array([-0.1, 0.07, -0.03, 0.002, 0.006])
T, TREF = 1.3, 0.2


def _sympy_derivatives(max_order=3):
    """Eq. 16 written and differentiated symbolically (independent of the code)."""
    t = sp.Symbol("t")
    tau = t - TREF
    f = C0 + C1 * tau + sum(
        A[k - 1] * sp.sin(2 * k * sp.pi * tau / T) + B[k - 1] * sp.cos(2 * k * sp.pi * tau / T)
        for k in range(1, 6)
    )
    return [sp.lambdify(t, sp.diff(f, t, n), "numpy") for n in range(max_order + 1)]


def test_public_api():
    assert {"FourierSeries", "PiecewiseSeries", "fit_fourier", "fit_piecewise", "goodness_of_fit"} <= set(
        signals.__all__)
    assert all(callable(getattr(signals, name)) for name in signals.__all__)


def test_exact_recovery_of_signal_in_basis():
    t = np.arange(TREF, TREF + 1.5, 0.01)
    funcs = _sympy_derivatives()
    y = funcs[0](t)
    s = fit_fourier(t, y, period=T, n_harmonics=5, t_ref=TREF)
    assert s.c0 == pytest.approx(C0, abs=1e-9)
    assert s.c1 == pytest.approx(C1, abs=1e-9)
    np.testing.assert_allclose(s.a, A, atol=1e-9)
    np.testing.assert_allclose(s.b, B, atol=1e-9)
    assert s.rms < 1e-12 and s.r == pytest.approx(1.0, abs=1e-12)
    assert s.window == (t[0], t[-1])
    # derivatives 0..3 against the symbolic ones, also off the sample grid
    tt = np.linspace(TREF - 0.1, TREF + 1.6, 377)
    for n in range(4):
        exact = np.broadcast_to(funcs[n](tt), tt.shape)
        scale = max(1.0, np.abs(exact).max())
        np.testing.assert_allclose(s(tt, deriv=n), exact, atol=1e-9 * scale, rtol=0)


def test_derivatives_match_central_differences():
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 1.4, 0.01)
    y = np.exp(-t) * np.sin(3 * t) + 0.01 * rng.standard_normal(t.size)
    s = fit_fourier(t, y, period=1.6)
    tt = np.linspace(0.1, 1.3, 50)
    h = 1e-4
    for n in range(1, 4):
        fd = (s(tt + h, n - 1) - s(tt - h, n - 1)) / (2 * h)
        np.testing.assert_allclose(s(tt, n), fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())


def test_evaluation_shapes_and_scalar():
    s = fit_fourier(np.arange(0, 1, 0.01), np.arange(0, 1, 0.01) ** 2, period=1.0)
    assert np.shape(s(0.5)) == ()
    assert s(np.zeros((3, 4)), deriv=2).shape == (3, 4)
    with pytest.raises(SkatesimError, match="deriv"):
        s(0.5, deriv=4)


def test_default_t_ref_is_first_sample_and_nan_samples_skipped():
    t = np.arange(1.0, 2.0, 0.01)
    y = np.cos(2 * np.pi * (t - 1.0))
    y_gap = y.copy()
    y_gap[10:20] = np.nan
    s = fit_fourier(t, y_gap, period=1.0, n_harmonics=2)
    assert s.t_ref == 1.0
    np.testing.assert_allclose(s.b, [1.0, 0.0], atol=1e-10)
    np.testing.assert_allclose(s(t), y, atol=1e-10)


def _skater_body_y(t):
    w = 2 * np.pi / 1.5
    y = 0.3 * np.sin(w * t) + 0.02 * t**2
    v = 0.3 * w * np.cos(w * t) + 0.04 * t
    a = -0.3 * w**2 * np.sin(w * t) + 0.04
    return y, v, a


def _edge_errors(p, breaks):
    ev, ea = [], []
    for i, piece in enumerate(p.pieces):
        te = np.array([breaks[i], breaks[i + 1]])
        _, v, a = _skater_body_y(te)
        ev.extend(np.abs(piece(te, 1) - v))
        ea.extend(np.abs(piece(te, 2) - a))
    return max(ev), max(ea)


def test_extended_window_reduces_edge_velocity_error():
    t = np.arange(0.0, 6.0 + 1e-9, 0.01)  # 100 Hz
    y, v, _ = _skater_body_y(t)
    breaks = np.arange(0.8, 5.2, 0.7)  # strokes not commensurate with the 1.5 s period
    cut = _edge_errors(fit_piecewise(t, y, breaks, margin=0.0), breaks)
    ext = _edge_errors(fit_piecewise(t, y, breaks, margin=0.5), breaks)
    # measured: velocity 1.6 m/s -> 0.019 m/s, acceleration 42 -> 0.6 m/s^2
    assert cut[0] > 0.5
    assert ext[0] < 0.05
    assert ext[0] < cut[0] / 20
    assert ext[1] < cut[1] / 20
    # the kept pieces still reproduce the position to a few mm
    p = fit_piecewise(t, y, breaks, margin=0.5)
    inside = (t >= breaks[0]) & (t <= breaks[-1])
    rms, r = goodness_of_fit(y[inside], p(t[inside]))
    assert rms < 1e-3 and r > 0.9999
    np.testing.assert_allclose(p(t[inside], 1), v[inside], atol=0.05)


def test_piecewise_windows_period_choice_and_clipping():
    t = np.arange(0.0, 3.0 + 1e-9, 0.01)
    y, _, _ = _skater_body_y(t)
    breaks = [0.0, 1.0, 2.0, 3.0]
    p = fit_piecewise(t, y, breaks, margin=0.5)
    assert p.pieces[0].window == pytest.approx((0.0, 1.5))  # clipped at the data start
    assert p.pieces[1].window == pytest.approx((0.5, 2.5))
    assert p.pieces[2].window == pytest.approx((1.5, 3.0))  # clipped at the data end
    assert p.pieces[1].period == pytest.approx(2.0)
    assert p.pieces[1].t_ref == pytest.approx(0.5)
    q = fit_piecewise(t, y, breaks, margin=0.5, period=1.5)
    assert all(pc.period == 1.5 for pc in q.pieces)
    r = fit_piecewise(t, y, breaks, margin=0.5, period="piece")
    assert all(pc.period == pytest.approx(1.0) for pc in r.pieces)
    with pytest.raises(SkatesimError, match="period"):
        fit_piecewise(t, y, breaks, period="stroke")
    with pytest.raises(SkatesimError, match="margin"):
        fit_piecewise(t, y, breaks, margin=-0.1)
    with pytest.raises(SkatesimError, match="increasing"):
        fit_piecewise(t, y, [0.0, 2.0, 1.0])


def test_piecewise_evaluation_uses_the_right_piece():
    # three constant pieces: value tells which piece was used
    pieces = tuple(
        FourierSeries(c0=float(k), c1=0.0, a=np.zeros(1), b=np.zeros(1), period=1.0, t_ref=0.0, window=(0, 1))
        for k in range(3)
    )
    p = PiecewiseSeries(breaks=np.array([0.0, 1.0, 2.0, 3.0]), pieces=pieces)
    tt = np.array([-1.0, 0.0, 0.999, 1.0, 1.5, 2.0, 3.0, 4.0])
    np.testing.assert_array_equal(p(tt), [0, 0, 0, 1, 1, 2, 2, 2])
    assert p(np.ones((2, 2)) * 1.5).shape == (2, 2)
    with pytest.raises(SkatesimError, match="pieces"):
        PiecewiseSeries(breaks=np.array([0.0, 1.0]), pieces=pieces)


def test_piecewise_matches_single_fits_elementwise():
    t = np.arange(0.0, 4.0, 0.01)
    y, _, _ = _skater_body_y(t)
    breaks = [0.5, 1.3, 2.2, 3.5]
    p = fit_piecewise(t, y, breaks)
    tt = np.linspace(0.0, 4.0, 3001)
    for n in range(3):
        slow = np.array([p.pieces[int(np.clip(np.searchsorted(breaks, x, "right") - 1, 0, 2))](x, n) for x in tt])
        np.testing.assert_allclose(p(tt, n), slow, rtol=1e-12, atol=1e-12)


def test_goodness_of_fit_known_cases():
    rms, r = goodness_of_fit([0.0, 1.0, 2.0], [0.0, 1.0, 3.0])
    assert rms == pytest.approx(np.sqrt(1 / 3))
    assert r == pytest.approx(9 / np.sqrt(84), rel=1e-12)  # cov 3, var 2 and 42/9
    y = np.array([1.0, 3.0, 2.0, 5.0])
    assert goodness_of_fit(y, y) == (0.0, pytest.approx(1.0))
    assert goodness_of_fit(y, -y)[1] == pytest.approx(-1.0)
    assert goodness_of_fit(y, y + 0.5)[0] == pytest.approx(0.5)
    assert np.isnan(goodness_of_fit(y, np.full(4, 2.0))[1])
    assert goodness_of_fit([1.0, np.nan, 3.0], [1.0, 7.0, 4.0])[0] == pytest.approx(np.sqrt(0.5))
    with pytest.raises(SkatesimError, match="shape"):
        goodness_of_fit([1.0, 2.0], [1.0])


def test_errors_for_bad_input():
    t = np.arange(11) * 0.01
    with pytest.raises(SkatesimError, match="11 valid samples but 12 unknowns"):
        fit_fourier(t, np.sin(t), period=1.0, n_harmonics=5)
    fit_fourier(t, np.sin(t), period=1.0, n_harmonics=4)  # 10 unknowns: fine
    y = np.sin(t)
    y[0] = np.nan
    with pytest.raises(SkatesimError, match="10 valid samples"):
        fit_fourier(t, y, period=1.0, n_harmonics=5)
    for bad in (0.0, -1.0, np.nan):
        with pytest.raises(SkatesimError, match="period"):
            fit_fourier(t, np.sin(t), period=bad, n_harmonics=1)
    with pytest.raises(SkatesimError, match="same length"):
        fit_fourier(t, t[:-1], period=1.0, n_harmonics=1)
    # period equal to the sample spacing aliases: sin/cos columns are constant/zero
    with pytest.raises(SkatesimError, match="rank deficient"):
        fit_fourier(np.arange(50) * 0.01, np.arange(50.0), period=0.01, n_harmonics=1)
    # a piece with too few samples names the piece
    with pytest.raises(SkatesimError, match="piece 1"):
        fit_piecewise(np.arange(0, 1, 0.01), np.zeros(100), [0.0, 0.9, 0.95], margin=0.0)
