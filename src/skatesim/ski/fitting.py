"""Pre-processing of the ski models: the free-w Fourier fit of every input signal.

Both ski papers smooth each measured signal with a Fourier series whose
fundamental frequency ``w`` is fitted too (Bruzzo et al. 2013 eq. 19,
Bruzzo et al. (Sports Engineering) eq. 22; cos-first coefficients,
:mod:`skatesim.signals.fourier_free`), and drive their models with the
analytic series and its derivatives. :func:`fit_signal` is that step for a
trial column, with the search interval of ``w`` the published fits need.

Why the search interval is wider than the default of
:func:`~skatesim.signals.fourier_free.fit_fourier_free_w`. The published
series of Tables 3-4 (Bruzzo et al. (Sports Engineering)) include fits
whose fundamental phase over the 0.55 s window is small: ``|w| T`` =
0.34 rad for ``psi^2`` and 0.16 rad for ``psi^3`` (``w`` = -0.61 and
-0.29 rad/s; the coefficients of 10^5 rad cancel to angles of about one
radian: the series is a polynomial in disguise). The generic default
lower bound, a quarter period over the record (``w T >= pi/2``), cannot
reach them: refitting the published series sampled at 500 Hz then finds
``w`` = 2.856 rad/s (the bound) for ``psi^2``, ``phi^3``, ``psi^3``, with
Pearson r = 0.999998 but second derivatives off by up to 5.8 rad/s^2 (of
53), which moves the inverse model's resultant force by up to 47 N. With
the lower bound at a phase of :data:`W_PHASE_MIN` = 0.05 rad over the
record the refit recovers every published series to 1e-9 rad and
1e-6 rad/s^2 (``tests/test_ski_trials.py``; numbers in
``docs/models/ski-leg-inverse.md``).
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..signals.fourier_free import cos_first_coefficients, fit_fourier_free_w

__all__ = ["W_PHASE_MIN", "N_GRID", "fit_signal", "w_bounds"]

#: Smallest fundamental phase ``w T`` over the record the fit searches, rad (the published
#: fits reach 0.16 rad; see the module docstring).
W_PHASE_MIN = 0.05

#: Grid points of the ``w`` scan (log-spaced over the search interval, then refined).
N_GRID = 800


def w_bounds(tau, n_harmonics: int) -> tuple[float, float]:
    """Search interval of ``w``, rad/s: ``[W_PHASE_MIN / T, pi / (2 K dt)]``.

    ``T`` is the span of the samples and ``dt`` their median spacing (s); the
    upper bound puts the top harmonic ``K w`` at half the Nyquist frequency,
    as the default of :func:`~skatesim.signals.fourier_free.fit_fourier_free_w`.
    """
    tau = np.asarray(tau, dtype=float)
    span = float(np.ptp(tau))
    dt = float(np.median(np.diff(np.sort(tau))))
    return W_PHASE_MIN / span, np.pi / (2.0 * int(n_harmonics) * dt)


def fit_signal(tau, y, n_harmonics: int, *, name: str = "signal", unit: str = "") -> tuple:
    """Free-w Fourier fit (cos-first, eq. 19 / eq. 22) of one sampled signal.

    Parameters
    ----------
    tau : array_like, shape (N,)
        Sample times from the start of the record, s (``tau[0] = 0``).
    y : array_like, shape (N,)
        Samples (SI unit ``unit``).
    n_harmonics : int
        Harmonics ``m`` (both papers use 3).
    name, unit : str
        For messages and the quality record.

    Returns
    -------
    series : FourierSeries
        The fit, ``series(tau, deriv)`` with analytic derivatives.
    quality : dict
        ``n_harmonics``, ``w`` (rad/s), cos-first ``a0``, ``a``, ``b``,
        ``pearson_r`` (eq. 20 / eq. 23), ``rms`` (residual RMS, ``unit``),
        ``max_abs_residual``, ``unit``, ``w_bounds`` (the search interval, rad/s).

    Raises
    ------
    ParameterError
        Too few samples for the harmonics, or a fit that fails (a constant
        signal is fitted exactly; its Pearson r is NaN).

    Examples
    --------
    A slow series like the published ``psi^3`` (``w T`` = 0.16 rad) is found again:

    >>> import numpy as np
    >>> from skatesim.signals.fourier_free import fourier_cos_first
    >>> f = fourier_cos_first(0.2854, -1.6, [0.3, -0.1, 0.02], [0.2, 0.05, -0.01])
    >>> tau = np.arange(276) / 500.0
    >>> s, q = fit_signal(tau, f(tau), 3, name="psi", unit="rad")
    >>> round(q["w"], 4), bool(np.max(np.abs(s(tau, 2) - f(tau, 2))) < 1e-3)
    (0.2854, True)
    """
    from ..errors import SkatesimError

    tau = np.asarray(tau, dtype=float)
    y = np.asarray(y, dtype=float)
    if isinstance(n_harmonics, bool) or int(n_harmonics) != n_harmonics or n_harmonics < 1:
        raise ParameterError(f"n_harmonics must be an integer >= 1, got {n_harmonics!r}")
    n_harmonics = int(n_harmonics)
    if tau.size < 2 * n_harmonics + 3:
        raise ParameterError(f"{name}: {tau.size} samples are too few for a {n_harmonics}-harmonic Fourier fit "
                             f"({2 * n_harmonics + 1} amplitudes and w); record longer or use fewer harmonics")
    lo, hi = w_bounds(tau, n_harmonics)
    if not hi > lo:
        lo, hi = hi / 100.0, hi
    try:
        series, w, r = fit_fourier_free_w(tau, y, n_harmonics, w_bounds=(lo, hi), t_ref=0.0, n_grid=N_GRID)
    except SkatesimError as exc:
        raise ParameterError(f"{name}: the Fourier fit failed ({exc})") from None
    coef = cos_first_coefficients(series)
    res = series(tau) - y
    quality = {"n_harmonics": n_harmonics, "w": w, "a0": coef["a0"], "a": coef["a"], "b": coef["b"],
               "convention": "cos-first: a0 + sum a_k cos(k w t) + b_k sin(k w t), t from the start of the record",
               "pearson_r": r, "rms": series.rms, "max_abs_residual": float(np.max(np.abs(res))), "unit": unit,
               "w_bounds": [lo, hi]}
    return series, quality
