"""Fourier series with a free fundamental frequency (Bruzzo et al. 2013 eq. 19, Bruzzo et al. (Sports Eng.) eq. 22).

The ski-skating papers fit measured forces and Euler angles with

.. math::

    y(t) = a_0 + \\sum_{k=1}^{m} a_k \\cos(k w t) + b_k \\sin(k w t)

where the fundamental frequency ``w`` (rad/s) is a fitted unknown, like the
amplitudes (MATLAB's ``fourierN`` model, which the papers used). The papers
*print* the sine and cosine the other way round (``a_k sin + b_k cos``), but
the published coefficients of Bruzzo et al. (Sports Eng.) (Tables 3-4) only give smooth,
plausible angles in the cos-first reading above: read the printed way the
angles reach millions of degrees (``/work/shared/DESIGN.md``; tested in
``tests/test_ski_fourier_free.py``). So everything here uses the cos-first
convention: ``a`` multiplies cosines, ``b`` sines.

The result is returned as the project's :class:`~skatesim.signals.fourier.FourierSeries`
(``c1 = 0``, ``period = 2 pi / |w|``; its ``a`` are *sine* and its ``b``
*cosine* amplitudes, Schwab et al. naming), so it has analytic derivatives and
can drive the multibody constraints directly. :func:`fourier_cos_first`
converts published cos-first coefficients, including a negative ``w``
(Table 3 and 4 print ``w < 0`` for the angles ``psi``).

Fitting (:func:`fit_fourier_free_w`) is *variable projection*: for a given
``w`` the amplitudes are a linear least-squares problem, so they are
eliminated and only the residual sum of squares ``S(w)`` is minimised over
``w`` (a scan over a grid, then a bounded scalar refinement). The Pearson
correlation of eq. 20 (Bruzzo et al. 2013) / eq. 23 (Bruzzo et al. (Sports Eng.)) between data and fit
is returned with it.

Notation (symbol -> code): ``w -> w`` (rad/s), ``a_0 -> a0``, ``a_k ->
a[k-1]`` (cos), ``b_k -> b[k-1]`` (sin), ``m -> n_harmonics``, ``r_xy -> r``.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

from ..errors import SkatesimError
from ..metrics import pearson_r
from .fourier import FourierSeries

__all__ = ["fourier_cos_first", "cos_first_coefficients", "fit_fourier_free_w", "sum_of_squares"]


def fourier_cos_first(w, a0, a, b, *, t_ref: float = 0.0, window=None) -> FourierSeries:
    """A :class:`FourierSeries` from cos-first coefficients ``a0 + Σ a_k cos(k w τ) + b_k sin(k w τ)``.

    Parameters
    ----------
    w : float
        Fundamental angular frequency, rad/s, non-zero; a negative ``w`` is
        allowed (``cos`` is even, so only the sine amplitudes change sign).
    a0 : float
        Constant term, signal units.
    a, b : array_like, shape (K,)
        Cosine and sine amplitudes of harmonics ``k = 1..K``, signal units.
    t_ref : float, default 0
        Time origin ``τ = t - t_ref``, s (the papers' tables use ``t`` from
        the start of the push, i.e. ``t_ref = 0``).
    window : tuple of float, optional
        Time span (s) the coefficients are valid on; default ``(t_ref, t_ref + 2 pi/|w|)``.

    Returns
    -------
    FourierSeries
        With ``c0 = a0``, ``c1 = 0``, sine amplitudes ``FourierSeries.a`` and
        cosine amplitudes ``FourierSeries.b``, ``period = 2 pi / |w|``.

    Examples
    --------
    >>> s = fourier_cos_first(-2.0, 1.0, [0.5], [0.25])
    >>> import numpy as np
    >>> t = 0.3
    >>> bool(np.isclose(s(t), 1.0 + 0.5 * np.cos(-2.0 * t) + 0.25 * np.sin(-2.0 * t)))
    True
    """
    try:
        w = float(w)
        a0 = float(a0)
    except (TypeError, ValueError):
        raise SkatesimError(f"fourier_cos_first: w and a0 must be numbers, got w={w!r}, a0={a0!r}") from None
    a = np.asarray(a, dtype=float).reshape(-1)
    b = np.asarray(b, dtype=float).reshape(-1)
    if not (np.isfinite(w) and w != 0.0):
        raise SkatesimError(f"fourier_cos_first: w must be a finite, non-zero angular frequency (rad/s), got {w!r}")
    if a.shape != b.shape:
        raise SkatesimError(f"fourier_cos_first: a and b need the same length, got {a.size} and {b.size}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b)) and np.isfinite(a0)):
        raise SkatesimError("fourier_cos_first: coefficients must be finite")
    sign = 1.0 if w > 0 else -1.0
    period = 2.0 * np.pi / abs(w)
    if window is None:
        window = (float(t_ref), float(t_ref) + period)
    return FourierSeries(c0=a0, c1=0.0, a=sign * b, b=a, period=period, t_ref=float(t_ref),
                         window=(float(window[0]), float(window[1])))


def cos_first_coefficients(series: FourierSeries) -> dict:
    """The cos-first coefficients ``w, a0, a, b`` of a series (inverse of :func:`fourier_cos_first`).

    ``w > 0`` is returned (``2 pi / period``). A linear term ``c1`` has no
    place in eq. 19/22 and raises.

    Returns
    -------
    dict
        ``{"w": rad/s, "a0": ..., "a": [cos amplitudes], "b": [sin amplitudes]}``.
    """
    if series.c1 != 0.0:
        raise SkatesimError("cos_first_coefficients: the series has a linear term c1, which eq. 19/22 does not")
    return {"w": 2.0 * np.pi / series.period, "a0": series.c0, "a": series.b.tolist(), "b": series.a.tolist()}


def _design(tau: np.ndarray, w: float, n_harmonics: int) -> np.ndarray:
    ph = np.outer(tau, w * np.arange(1, n_harmonics + 1))
    return np.column_stack([np.ones_like(tau), np.cos(ph), np.sin(ph)])


def _solve(tau, y, w, n_harmonics):
    A = _design(tau, w, n_harmonics)
    coef, _, rank, sv = np.linalg.lstsq(A, y, rcond=None)
    r = y - A @ coef
    return coef, float(r @ r), rank, sv


def sum_of_squares(t, y, w: float, n_harmonics: int, t_ref: float = 0.0) -> float:
    """Residual sum of squares ``S(w)`` of the best fit at a fixed ``w`` (amplitudes eliminated).

    Parameters
    ----------
    t, y : array_like, shape (N,)
        Times (s) and samples.
    w : float
        Fundamental angular frequency, rad/s.
    n_harmonics : int
    t_ref : float
        Time origin, s.

    Returns
    -------
    float
        Signal units squared.
    """
    tau = np.asarray(t, dtype=float) - t_ref
    return _solve(tau, np.asarray(y, dtype=float), float(w), int(n_harmonics))[1]


def _check(t, y, n_harmonics):
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or t.shape != y.shape:
        raise SkatesimError(f"fit_fourier_free_w: t and y must be 1-D of equal length, got {t.shape} and {y.shape}")
    if isinstance(n_harmonics, bool) or int(n_harmonics) != n_harmonics or n_harmonics < 1:
        raise SkatesimError(f"fit_fourier_free_w: n_harmonics must be an integer >= 1, got {n_harmonics!r}")
    n_harmonics = int(n_harmonics)
    if not np.all(np.isfinite(t)):
        raise SkatesimError("fit_fourier_free_w: t contains NaN or inf; times must be finite")
    ok = np.isfinite(y)
    n_unknown = 2 * n_harmonics + 1
    if ok.sum() < n_unknown + 2:
        raise SkatesimError(
            f"fit_fourier_free_w: {int(ok.sum())} valid samples for {n_unknown} amplitudes and w; "
            "give more samples or fewer harmonics")
    tt, yy = t[ok], y[ok]
    if np.ptp(tt) <= 0:
        raise SkatesimError("fit_fourier_free_w: the samples must span a time interval > 0 s")
    return tt, yy, n_harmonics


def fit_fourier_free_w(t, y, n_harmonics: int, w0: float | None = None, *, w_bounds=None,
                       t_ref: float | None = None, n_grid: int = 400):
    """Least-squares Fourier fit with a free fundamental frequency (Bruzzo et al. 2013 eq. 19, Bruzzo et al. (Sports Eng.) eq. 22).

    Minimises ``Σ (y_i - a0 - Σ_k [a_k cos(k w τ_i) + b_k sin(k w τ_i)])²``
    over ``w`` and the amplitudes, ``τ = t - t_ref``. The amplitudes are
    eliminated (linear least squares for each ``w``), and ``S(w)`` is
    minimised by a grid scan followed by a bounded Brent refinement around
    the best grid point.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times, s.
    y : array_like, shape (N,)
        Samples (any unit); NaN samples are left out.
    n_harmonics : int
        Number of harmonics ``m`` (Bruzzo et al. (Sports Eng.) Tables 3-4 use 3).
    w0 : float, optional
        Starting guess for ``w``, rad/s (> 0). With it only
        ``[w0/1.5, 1.5 w0]`` is searched; without it the whole ``w_bounds``.
    w_bounds : tuple of float, optional
        Search interval for ``w``, rad/s. Default from the span ``S`` and the
        sample spacing ``dt``: ``[pi / (2 S), pi / (2 m dt)]`` (a quarter
        period over the record up to the top harmonic at half the Nyquist
        frequency).
    t_ref : float, optional
        Time origin, s; default ``min(t)``.
    n_grid : int, default 400
        Grid points of the scan (log-spaced).

    Returns
    -------
    series : FourierSeries
        The fit (``c1 = 0``; cos-first coefficients via
        :func:`cos_first_coefficients`), with residual RMS and Pearson r.
    w : float
        Fitted fundamental angular frequency, rad/s (> 0).
    r : float
        Pearson correlation of data and fit, eq. 20 (Bruzzo et al. 2013) / eq. 23 (Bruzzo et al. (Sports Eng.)).

    Raises
    ------
    SkatesimError
        Bad shapes, too few samples, or an empty search interval.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 0.55, 551)
    >>> y = 800 + 150 * np.cos(9.0 * t) - 60 * np.sin(18.0 * t)
    >>> s, w, r = fit_fourier_free_w(t, y, 2)
    >>> round(w, 6), round(r, 9)
    (9.0, 1.0)
    """
    tt, yy, K = _check(t, y, n_harmonics)
    t_ref = float(tt.min()) if t_ref is None else float(t_ref)
    tau = tt - t_ref
    span = float(np.ptp(tt))
    if w0 is not None:
        w0 = float(w0)
        if not (np.isfinite(w0) and w0 > 0):
            raise SkatesimError(f"fit_fourier_free_w: w0 must be > 0 rad/s, got {w0!r}")
        lo, hi = w0 / 1.5, w0 * 1.5
    elif w_bounds is not None:
        lo, hi = (float(v) for v in w_bounds)
    else:
        dt = float(np.median(np.diff(np.sort(tt))))
        lo, hi = np.pi / (2.0 * span), np.pi / (2.0 * K * dt)
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
        raise SkatesimError(f"fit_fourier_free_w: the w search interval must be 0 < lo < hi rad/s, got ({lo}, {hi})")

    n_unknown = 2 * K + 1

    def cost(w):
        coef, ss, rank, _ = _solve(tau, yy, w, K)
        # an (almost) aliased or collinear basis fits nothing better and makes the amplitudes meaningless
        return ss if rank == n_unknown else np.inf

    grid = np.geomspace(lo, hi, max(int(n_grid), 8))
    costs = np.array([cost(w) for w in grid])
    if not np.any(np.isfinite(costs)):
        raise SkatesimError("fit_fourier_free_w: the Fourier basis is rank deficient for every w searched; "
                            "give more or better spread samples")
    k = int(np.nanargmin(np.where(np.isfinite(costs), costs, np.nan)))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    best_w, best_c = grid[k], costs[k]
    if b > a:
        res = minimize_scalar(cost, bounds=(a, b), method="bounded",
                              options={"xatol": 1e-10 * max(1.0, b)})
        if np.isfinite(res.fun) and res.fun <= best_c:
            best_w = float(res.x)
    coef, ss, _, _ = _solve(tau, yy, best_w, K)
    fit = _design(tau, best_w, K) @ coef
    r = pearson_r(yy, fit)
    rms = float(np.sqrt(ss / yy.size))
    series = FourierSeries(c0=coef[0], c1=0.0, a=coef[1 + K:], b=coef[1:1 + K], period=2 * np.pi / best_w,
                           t_ref=t_ref, window=(float(tt.min()), float(tt.max())), rms=rms, r=r)
    return series, float(best_w), r
