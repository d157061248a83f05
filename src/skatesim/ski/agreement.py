"""Agreement between a model and a measurement: Pearson r, residuals, Bland-Altman.

Bruzzo et al. (Sports Eng.) (section 2.6 and Figs. 5-6, 12-13) judges both its Fourier fits and
its model against the measured binding force with three tools, which this
module provides on top of :mod:`skatesim.metrics` (whose sign convention it
keeps: differences are ``model - measured``):

* the Pearson correlation ``r_xy`` (Bruzzo et al. 2013 eq. 20, Bruzzo et al. (Sports Eng.) eq. 23):
  :func:`skatesim.metrics.pearson_r`;
* the residuals and their histogram (Figs. 6 and 8): :func:`residual_histogram`;
* the Bland-Altman bias and 95 % limits of agreement, ``bias ± 1.96 SD`` of
  the differences (Fig. 13): :func:`bland_altman`.
"""

from __future__ import annotations

import numpy as np

from ..errors import SkatesimError
from ..metrics import mean_error, pearson_r, rmse, sd_error

__all__ = ["bland_altman", "residual_histogram", "agreement", "LOA_FACTOR"]

#: Half-width of the 95 % limits of agreement in standard deviations (normal quantile 0.975).
LOA_FACTOR = 1.959963984540054


def _pairs(model, measured):
    m = np.asarray(model, dtype=float)
    y = np.asarray(measured, dtype=float)
    if m.shape != y.shape:
        raise SkatesimError(f"model and measured series differ in shape: {m.shape} and {y.shape}; "
                            "put them on the same time base first")
    ok = np.isfinite(m) & np.isfinite(y)
    return m[ok], y[ok]


def bland_altman(model, measured) -> dict:
    """Bland-Altman statistics of ``model - measured``.

    Parameters
    ----------
    model, measured : array_like, same shape
        Same units ``u``; pairs with a NaN are left out.

    Returns
    -------
    dict
        ``bias`` (mean difference, u), ``sd`` (sample SD of the differences,
        u), ``lower``, ``upper`` (95 % limits of agreement ``bias ∓ 1.96 sd``,
        u), ``n`` (pairs), ``within`` (fraction of pairs inside the limits),
        and the arrays ``mean`` (``(model + measured) / 2``) and ``difference``
        for the plot.

    Examples
    --------
    >>> ba = bland_altman([1.0, 2.0, 3.0, 4.0], [0.0, 1.5, 2.0, 3.5])
    >>> round(ba["bias"], 3), ba["n"]
    (0.75, 4)
    """
    m, y = _pairs(model, measured)
    if m.size < 2:
        raise SkatesimError(f"bland_altman needs at least 2 valid pairs, got {m.size}")
    bias = mean_error(m, y)
    sd = sd_error(m, y)
    d = m - y
    lower, upper = bias - LOA_FACTOR * sd, bias + LOA_FACTOR * sd
    return {"bias": bias, "sd": sd, "lower": lower, "upper": upper, "n": int(m.size),
            "within": float(np.mean((d >= lower) & (d <= upper))),
            "mean": (m + y) / 2.0, "difference": d}


def residual_histogram(residuals, bins=None) -> tuple[np.ndarray, np.ndarray]:
    """Histogram of residuals (Bruzzo et al. (Sports Eng.) Figs. 6 and 8).

    Parameters
    ----------
    residuals : array_like
        Residuals in any unit; NaN is ignored.
    bins : int or array_like, optional
        Default: about ``sqrt(n)`` bins, at least 5 and at most 40.

    Returns
    -------
    counts : ndarray of int, shape (n_bins,)
    edges : ndarray, shape (n_bins + 1,)
    """
    r = np.asarray(residuals, dtype=float).reshape(-1)
    r = r[np.isfinite(r)]
    if r.size == 0:
        raise SkatesimError("residual_histogram: no finite residuals")
    if bins is None:
        bins = int(np.clip(round(np.sqrt(r.size)), 5, 40))
    counts, edges = np.histogram(r, bins=bins)
    return counts, edges


def agreement(t, model, measured) -> dict:
    """Everything Bruzzo et al. (Sports Eng.) reports for one compared signal.

    Parameters
    ----------
    t : array_like, shape (N,)
        Times, s.
    model, measured : array_like, shape (N,)
        Same units ``u``.

    Returns
    -------
    dict
        ``pearson_r``, ``rmse`` (u), ``max_abs_difference`` (u) and the time
        it occurs (``t_max_abs_difference``, s), and the Bland-Altman
        ``bias``, ``sd``, ``lower``, ``upper``, ``within``, ``n`` (no arrays).
    """
    t = np.asarray(t, dtype=float)
    m = np.asarray(model, dtype=float)
    y = np.asarray(measured, dtype=float)
    if t.shape != m.shape:
        raise SkatesimError(f"agreement: t and the series differ in shape: {t.shape} and {m.shape}")
    ba = bland_altman(m, y)
    d = np.abs(m - y)
    d = np.where(np.isfinite(d), d, -np.inf)
    k = int(np.argmax(d))
    return {"pearson_r": pearson_r(m, y), "rmse": rmse(m, y), "max_abs_difference": float(d[k]),
            "t_max_abs_difference": float(t[k]),
            **{key: ba[key] for key in ("bias", "sd", "lower", "upper", "within", "n")}}
