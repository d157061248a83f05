"""Error measures between simulated and measured signals (Schwab et al., appendix 8.3).

Notation (symbol -> code name): ``ỹ_ij -> sim[j][i]`` (simulated),
``y_ij -> meas[j][i]`` (measured), ``E_j -> mean_squared_error`` (eq. 23),
``R_j -> mean_abs_residual`` (section 5 / Table 3), ``ȳ_j -> characteristic[j]``,
``w_j -> weights[j]``, ``J_min -> j_min`` (eq. 24, dimensionless reading).

Every function ignores samples where either value is NaN (or infinite), e.g.
a force that is not measured while its skate is off the ice, and raises
:class:`~skatesim.errors.SkatesimError` on mismatched shapes or when no valid
sample remains. Errors are always ``sim - meas``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from skatesim.errors import MissingSignalError, ParameterError, SkatesimError

__all__ = [
    "mean_squared_error",
    "mean_abs_residual",
    "rmse",
    "mean_error",
    "sd_error",
    "pearson_r",
    "characteristic_value",
    "characteristic_values",
    "SEED000_CHARACTERISTIC_KINDS",
    "j_min",
    "error_table",
]

#: Characteristic-value kinds of Schwab et al., appendix 8.3, keyed by the
#: project's signal names: peak-to-peak of body x and y position, mean forward
#: velocity, peak-to-peak lateral velocity, peak measured normal force.
SEED000_CHARACTERISTIC_KINDS: dict[str, str] = {
    "body_x": "peak_to_peak",
    "body_y": "peak_to_peak",
    "body_vx": "mean",
    "body_vy": "peak_to_peak",
    "skate_l_normal": "peak",
    "skate_r_normal": "peak",
}

_KINDS = ("peak_to_peak", "mean", "peak")


def _pair(sim, meas, what: str = "") -> tuple[np.ndarray, np.ndarray]:
    """Flattened valid pairs of `sim` and `meas` (both finite)."""
    s = np.asarray(sim, dtype=float)
    m = np.asarray(meas, dtype=float)
    label = f" for {what!r}" if what else ""
    if s.shape != m.shape:
        raise SkatesimError(
            f"simulated and measured signals{label} have different shapes {s.shape} and {m.shape}; "
            "resample them onto the same time base first"
        )
    ok = np.isfinite(s) & np.isfinite(m)
    if not ok.any():
        raise SkatesimError(
            f"no sample{label} where both the simulated and the measured value are finite "
            f"({s.size} samples, all NaN/inf in at least one of them)"
        )
    return s[ok], m[ok]


def mean_squared_error(sim, meas) -> float:
    """Mean squared error ``E_j = (1/N) Σ (ỹ_i − y_i)²`` (Schwab et al., eq. 23).

    Parameters
    ----------
    sim, meas : array_like, same shape
        Simulated and measured values, same units ``u``.

    Returns
    -------
    float
        In ``u²``; ``N`` counts only pairs where both are finite.

    Examples
    --------
    >>> mean_squared_error([1.0, 2.0, 3.0], [1.0, 1.0, float("nan")])
    0.5
    """
    s, m = _pair(sim, meas)
    return float(np.mean((s - m) ** 2))


def mean_abs_residual(sim, meas) -> float:
    """Mean absolute residual ``R_j = Σ |ỹ_i − y_i| / N`` (Schwab et al., Table 3).

    Parameters
    ----------
    sim, meas : array_like, same shape
        Same units ``u``.

    Returns
    -------
    float
        In ``u``.

    Examples
    --------
    >>> mean_abs_residual([1.0, 2.0, 0.0], [1.0, 1.0, 2.0])
    1.0
    """
    s, m = _pair(sim, meas)
    return float(np.mean(np.abs(s - m)))


def rmse(sim, meas) -> float:
    """Root mean squared error ``sqrt(E_j)``, in the signals' units."""
    return float(np.sqrt(mean_squared_error(sim, meas)))


def mean_error(sim, meas) -> float:
    """Mean error (bias) ``mean(ỹ − y)``, in the signals' units."""
    s, m = _pair(sim, meas)
    return float(np.mean(s - m))


def sd_error(sim, meas, ddof: int = 1) -> float:
    """Standard deviation of the error ``ỹ − y`` (Bland–Altman spread).

    Parameters
    ----------
    sim, meas : array_like, same shape
    ddof : int, default 1
        Delta degrees of freedom (1 = sample standard deviation).

    Returns
    -------
    float
        In the signals' units.

    Raises
    ------
    SkatesimError
        If fewer than ``ddof + 1`` valid pairs remain.
    """
    s, m = _pair(sim, meas)
    if s.size <= ddof:
        raise SkatesimError(f"sd_error: need more than {ddof} valid samples, got {s.size}")
    return float(np.std(s - m, ddof=ddof))


def pearson_r(a, b) -> float:
    """Pearson correlation coefficient of two signals (valid pairs only).

    Returns NaN if either signal is constant over the valid pairs.

    Examples
    --------
    >>> round(pearson_r([1.0, 2.0, 3.0], [2.0, 4.0, 6.5]), 6)
    0.997949
    """
    x, y = _pair(a, b)
    dx, dy = x - x.mean(), y - y.mean()
    den = np.sqrt(np.sum(dx**2) * np.sum(dy**2))
    return float(np.sum(dx * dy) / den) if den > 0 else float("nan")


def characteristic_value(meas, kind: str) -> float:
    """Characteristic value ``ȳ_j`` of a measured signal (Schwab et al., appendix 8.3).

    Parameters
    ----------
    meas : array_like
        Measured signal (NaN ignored).
    kind : {"peak_to_peak", "mean", "peak"}
        ``max − min``; ``|mean|``; ``max |value|``.

    Returns
    -------
    float
        In the signal's units, >= 0.

    Examples
    --------
    >>> characteristic_value([-1.0, 3.0, float("nan")], "peak_to_peak")
    4.0
    >>> characteristic_value([-1.0, -3.0], "mean"), characteristic_value([-1.0, -3.0], "peak")
    (2.0, 3.0)
    """
    y = np.asarray(meas, dtype=float)
    y = y[np.isfinite(y)]
    if kind not in _KINDS:
        raise SkatesimError(f"characteristic_value: kind must be one of {_KINDS}, got {kind!r}")
    if y.size == 0:
        raise SkatesimError("characteristic_value: the measured signal has no finite sample")
    if kind == "peak_to_peak":
        return float(y.max() - y.min())
    if kind == "mean":
        return float(abs(y.mean()))
    return float(np.abs(y).max())


def characteristic_values(meas: Mapping, kinds: Mapping[str, str] | None = None) -> dict[str, float]:
    """Characteristic values for several measured signals.

    Parameters
    ----------
    meas : mapping of str to array_like
        Measured signals (a dict or a :class:`~skatesim.trial.Trial`).
    kinds : mapping of str to str, optional
        Signal name -> kind (see :func:`characteristic_value`). Default: the
        entries of :data:`SEED000_CHARACTERISTIC_KINDS` whose signals are
        present in `meas`.

    Returns
    -------
    dict of str to float
    """
    if kinds is None:
        kinds = {k: v for k, v in SEED000_CHARACTERISTIC_KINDS.items() if k in meas}
    missing = [k for k in kinds if k not in meas]
    if missing:
        raise MissingSignalError(f"characteristic_values: measured signals missing: {', '.join(missing)}")
    return {k: characteristic_value(meas[k], kind) for k, kind in kinds.items()}


def _variables(sim: Mapping, meas: Mapping, characteristic: Mapping) -> list[str]:
    names = list(characteristic)
    if not names:
        raise SkatesimError("no variables: `characteristic` is empty")
    miss_s = [n for n in names if n not in sim]
    miss_m = [n for n in names if n not in meas]
    if miss_s or miss_m:
        parts = []
        if miss_s:
            parts.append("simulated: " + ", ".join(miss_s))
        if miss_m:
            parts.append("measured: " + ", ".join(miss_m))
        raise MissingSignalError("signals missing for the error function (" + "; ".join(parts) + ")")
    for n in names:
        c = float(characteristic[n])
        if not (np.isfinite(c) and c > 0):
            raise SkatesimError(
                f"characteristic value of {n!r} must be finite and > 0 to normalise its error, got {c!r}"
            )
    return names


def j_min(
    sim: Mapping,
    meas: Mapping,
    characteristic: Mapping[str, float],
    weights: Mapping[str, float] | None = None,
) -> float:
    """Net dimensionless error ``J`` of Schwab et al., eq. 24 (dimensionless reading).

    .. math::

        J = \\frac{\\sum_j w_j \\, E_j / \\bar y_j^2}{\\sum_j w_j}, \\qquad
        E_j = \\frac{1}{N_j} \\sum_i (\\tilde y_{ij} - y_{ij})^2

    Eq. 24 as printed divides by ``Σ_j w_j ȳ_j²``, which would leave ``J``
    dimensional (and mixing m, m/s and N); the paper states ``J_min`` is
    dimensionless, reasonably scaled and independent of the number of
    samples, so the denominator is read as ``Σ_j w_j``: ``J`` is the weighted
    mean of the normalised errors ``E_j / ȳ_j²``. (Schwab et al.'s Table 2
    additionally divides by the number of variables; with equal weights that
    is already this mean.) Minimising it over parameters is unaffected by the
    reading choice when weights are fixed.

    Parameters
    ----------
    sim, meas : mapping of str to array_like
        Simulated and measured signals; only the variables named in
        `characteristic` are used (others are ignored). ``sim[j]`` and
        ``meas[j]`` must have the same shape; NaN pairs are skipped.
    characteristic : mapping of str to float
        ``ȳ_j`` per variable, in that variable's units, > 0 (see
        :func:`characteristic_value`; Schwab et al. uses peak-to-peak body x, y,
        mean forward velocity, peak-to-peak lateral velocity, peak normal force).
    weights : mapping of str to float, optional
        ``w_j >= 0`` for every variable (Schwab et al.: all 1, the default).

    Returns
    -------
    float
        Dimensionless, >= 0; 0 for identical signals.

    Raises
    ------
    MissingSignalError
        If a variable is missing from `sim` or `meas`.
    ParameterError
        If weights are missing, unknown, negative or all zero.
    SkatesimError
        On shape mismatches, no valid samples, or a characteristic value <= 0.

    Examples
    --------
    >>> sim = {"x": [0.0, 1.0], "f": [100.0, 300.0]}
    >>> meas = {"x": [0.0, 0.0], "f": [100.0, 200.0]}
    >>> j_min(sim, meas, {"x": 1.0, "f": 200.0})   # (0.5/1 + 5000/40000) / 2
    0.3125
    """
    names = _variables(sim, meas, characteristic)
    if weights is None:
        w = {n: 1.0 for n in names}
    else:
        unknown = [k for k in weights if k not in characteristic]
        missing = [n for n in names if n not in weights]
        if unknown or missing:
            raise ParameterError(
                "weights must name exactly the variables of `characteristic`"
                + (f"; missing: {', '.join(missing)}" if missing else "")
                + (f"; unknown: {', '.join(map(str, unknown))}" if unknown else "")
            )
        w = {n: float(weights[n]) for n in names}
        bad = [n for n, v in w.items() if not (np.isfinite(v) and v >= 0)]
        if bad:
            raise ParameterError(f"weights must be finite and >= 0; bad for: {', '.join(bad)}")
    wsum = sum(w.values())
    if wsum <= 0:
        raise ParameterError("weights sum to zero; give at least one variable a positive weight")
    total = 0.0
    for n in names:
        if w[n] == 0:
            continue
        s, m = _pair(sim[n], meas[n], n)
        total += w[n] * float(np.mean((s - m) ** 2)) / float(characteristic[n]) ** 2
    return total / wsum


def error_table(sim: Mapping, meas: Mapping, characteristic: Mapping[str, float]) -> dict[str, dict]:
    """All error measures per variable.

    Parameters
    ----------
    sim, meas, characteristic
        As in :func:`j_min`.

    Returns
    -------
    dict of str to dict
        Per variable: ``n`` (valid samples), ``E`` (eq. 23, u²), ``R``
        (mean absolute residual, u), ``RMSE`` (u), ``mean_error`` (u,
        sim − meas), ``sd_error`` (u, ddof 1; NaN if n < 2), ``r`` (Pearson),
        ``characteristic`` (ȳ_j, u) and ``E_normalised`` (E/ȳ², dimensionless;
        its mean over variables is :func:`j_min` with equal weights).
    """
    names = _variables(sim, meas, characteristic)
    table: dict[str, dict] = {}
    for n in names:
        s, m = _pair(sim[n], meas[n], n)
        e = s - m
        E = float(np.mean(e**2))
        c = float(characteristic[n])
        table[n] = {
            "n": int(s.size),
            "E": E,
            "R": float(np.mean(np.abs(e))),
            "RMSE": float(np.sqrt(E)),
            "mean_error": float(np.mean(e)),
            "sd_error": float(np.std(e, ddof=1)) if s.size > 1 else float("nan"),
            "r": pearson_r(s, m),
            "characteristic": c,
            "E_normalised": E / c**2,
        }
    return table
