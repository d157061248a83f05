"""Glide test: air drag ``k1`` and ice friction ``mu`` from a recorded glide (Schwab, Fintelman & den
Braver, appendix 8.5).

The skater stops pushing and glides straight along the lane in skating
posture. With the resistive force of Schwab, Fintelman & den Braver section 3.5
(eqs. 9–10),

.. math::

    m \\dot v = -(k_1 v^2 + \\mu m g),

two estimators are offered:

``paper`` (:func:`estimate_paper`, appendix 8.5, eqs. 25–27)
    A straight line ``v = -a tau + b`` is fitted to the speed (``tau = t - t0``,
    ``t0`` the first sample of the window, so ``b`` is the speed at the window
    start); ``F_friction = m a``; ``k1 = beta F / vbar^2`` (eq. 26) and
    ``mu = (1 - beta) F / (m g)`` (eq. 27). The split ``beta`` (paper: 0.8) is
    an *assumption*: the line carries one number (the mean deceleration), so
    it cannot separate the two terms. The paper's "velocity of the centre of
    mass" in eq. 26 is taken as the mean speed ``vbar`` over the fit window;
    ``k1_rms`` uses the RMS speed instead (closer to the mean of ``v^2``,
    which is what the mean deceleration measures).
``ode`` (:func:`estimate_ode`)
    The closed-form solution of the ODE (:func:`glide_model_speed`) is fitted
    to the speed by bounded least squares over ``(v0, k1, mu)``. The change of
    deceleration with speed (the curvature of ``v(t)``) separates the two
    terms, so both are identified without ``beta``; ``beta`` is then implied,
    ``beta = k1 vbar^2 / (k1 vbar^2 + mu m g)``.

The speed comes from :func:`fit_glide_speed`: a Legendre polynomial fitted by
least squares to each position coordinate (degree one above the BIC choice
among 2..10), differentiated analytically; speed ``= hypot(x', y')``. Because the smoother
is linear, the covariance of the speed samples is known exactly (``F F^T``
with ``F = sigma D R^-1``, ``V = QR`` the design matrix, ``D`` its time
derivative, ``sigma`` from the position residuals). The estimators use it
(sandwich covariance) so that their standard errors are honest although the
smoothed speed samples are strongly correlated.

Notation (symbol -> code name): ``m -> mass`` [kg], ``g -> g`` [m/s^2],
``k_1 -> k1`` [N s^2/m^2 = kg/m], ``mu -> mu`` [-], ``beta -> beta`` [-],
``a -> a`` [m/s^2], ``b -> b`` [m/s], ``v_0 -> v0`` [m/s], ``vbar -> v_mean``.
See ``docs/glide.md``.

:func:`analyze_glide` computes and returns a :class:`GlideResult` (a
:class:`~skatesim.models.base.ModelResult`: ``.t``, ``.table`` with units,
``.diagnostics``, ``.success``, ``.message``, plus ``.estimates``);
:func:`write_glide` writes it. The text summary, the figure and the HTML page
are in :mod:`skatesim.report.glide` (imported only when writing; the names
``format_glide``, ``fig_glide`` and ``render_glide_report`` here forward to it).
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np
import pandas as pd
from numpy.polynomial import legendre as _leg
from scipy.optimize import least_squares

from skatesim.columns import with_units
from skatesim.errors import ParameterError, SkatesimError
from skatesim.io.atomic import atomic_output_dir
from skatesim.io.jsonsafe import dumps
from skatesim.models.base import ModelResult
from skatesim.trial import Trial

__all__ = [
    "GlideSpeed",
    "PaperEstimate",
    "OdeEstimate",
    "GlideResult",
    "glide_model_speed",
    "glide_model_position",
    "glide_stop_time",
    "fit_glide_speed",
    "glide_speed",
    "estimate_paper",
    "estimate_ode",
    "analyze_glide",
    "write_glide",
    "GLIDE_FILES",
    "MIN_DURATION",
    "DEFAULT_BETA",
    "K1_BOUNDS",
    "MU_BOUNDS",
]

#: Shortest glide analysed, s.
MIN_DURATION = 2.0
#: Friction split of Schwab, Fintelman & den Braver appendix 8.5 (80 % air, 20 % ice; section 3.5).
DEFAULT_BETA = 0.8
#: Search bounds of the ODE fit (kg/m and dimensionless).
K1_BOUNDS = (0.0, 2.0)
MU_BOUNDS = (0.0, 0.2)

_MAX_DEGREE = 10
_MIN_SPEED = 0.5  # m/s; below this the skater has (nearly) stopped
_MAX_RISING = 0.2  # largest fraction of the window in which the speed may rise
_MAX_POSITION_RMS = 0.05  # m; position fit residual above which the trial is no glide
_SMALL = 1e-4  # |c t| below which series replace tan/sin quotients
_PARAM_NAMES = ("v0", "k1", "mu")


# ============================================================ closed form
def _quotients(c: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """tan(ct)/c, sin(ct)/c, 1 - cos(ct), each finite as c -> 0 (series)."""
    z = c * t
    small = np.abs(z) < _SMALL
    safe_c = c if c > 0 else 1.0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        tan_c = np.where(small, t * (1.0 + z * z / 3.0), np.tan(z) / safe_c)
        sin_c = np.where(small, t * (1.0 - z * z / 6.0), np.sin(z) / safe_c)
    one_minus_cos = 2.0 * np.sin(0.5 * z) ** 2
    return tan_c, sin_c, one_minus_cos


def _check_model_params(v0, k1, mu, mass, g) -> None:
    for name, val in (("v0", v0), ("k1", k1), ("mu", mu), ("mass", mass), ("g", g)):
        if not np.isfinite(val):
            raise ParameterError(f"glide model: {name} must be finite, got {val!r}")
    if mass <= 0 or g <= 0:
        raise ParameterError(f"glide model: mass and g must be > 0, got mass={mass!r}, g={g!r}")
    if k1 < 0 or mu < 0:
        raise ParameterError(f"glide model: k1 and mu must be >= 0, got k1={k1!r}, mu={mu!r}")
    if v0 < 0:
        raise ParameterError(f"glide model: v0 must be >= 0 m/s, got {v0!r}")


def glide_stop_time(*, v0: float, k1: float, mu: float, mass: float, g: float = 9.81) -> float:
    """Time (s after the start) at which the glide ``m v' = -(k1 v^2 + mu m g)`` stops.

    ``atan(v0/a)/c`` with ``a = sqrt(mu m g / k1)``, ``c = sqrt(mu g k1 / m)``;
    ``v0/(mu g)`` if ``k1 = 0``; infinite if ``mu = 0`` (pure drag never stops).
    """
    _check_model_params(v0, k1, mu, mass, g)
    if mu == 0:
        return math.inf
    if k1 == 0:
        return v0 / (mu * g)
    a = math.sqrt(mu * mass * g / k1)
    c = math.sqrt(mu * g * k1 / mass)
    return math.atan(v0 / a) / c


def glide_model_speed(t, *, v0: float, k1: float, mu: float, mass: float, g: float = 9.81) -> np.ndarray:
    """Closed-form speed of the glide ``m v' = -(k1 v^2 + mu m g)``, ``v(0) = v0``.

    ``v(t) = a tan(atan(v0/a) - c t)`` with ``a = sqrt(mu m g / k1)`` and
    ``c = sqrt(mu g k1 / m)``, evaluated in the equivalent form
    ``v = (v0 - mu g T) / (1 + v0 (k1/m) T)``, ``T = tan(c t)/c``, which stays
    exact in the limits ``mu -> 0`` (``v0 / (1 + k1 v0 t / m)``) and ``k1 -> 0``
    (``v0 - mu g t``). After the stop the speed is 0.

    Parameters
    ----------
    t : array_like
        Time since the start of the glide, s (>= 0).
    v0 : float
        Speed at ``t = 0``, m/s.
    k1 : float
        Air drag factor, N s^2/m^2 (kg/m).
    mu : float
        Ice friction coefficient, dimensionless.
    mass : float
        Skater mass, kg.
    g : float, default 9.81
        Gravity, m/s^2.

    Returns
    -------
    ndarray, same shape as `t`
        Speed in m/s.

    Examples
    --------
    >>> v = glide_model_speed([0.0, 5.0], v0=9.0, k1=0.16, mu=0.005, mass=66.0)
    >>> [round(float(x), 4) for x in v]
    [9.0, 7.8926]
    """
    _check_model_params(v0, k1, mu, mass, g)
    t = np.asarray(t, dtype=float)
    c = math.sqrt(mu * g * k1 / mass)
    tan_c, _, _ = _quotients(c, t)
    num = v0 - mu * g * tan_c
    den = 1.0 + v0 * (k1 / mass) * tan_c
    with np.errstate(divide="ignore", invalid="ignore"):
        v = num / den
    moving = (c * t < 0.5 * math.pi) & (num > 0) & (den > 0)
    return np.where(moving, v, 0.0)


def glide_model_position(t, *, v0: float, k1: float, mu: float, mass: float, g: float = 9.81) -> np.ndarray:
    """Closed-form distance travelled in the glide (integral of :func:`glide_model_speed`).

    ``x(t) = (m/k1) ln(cos(atan(v0/a) - c t) / cos(atan(v0/a)))``, evaluated as
    ``(m/k1) log1p(v0 (k1/m) sin(ct)/c - (1 - cos(ct)))``; ``k1 = 0`` gives
    ``v0 t - mu g t^2 / 2``. Constant after the stop. Same parameters as
    :func:`glide_model_speed`; returns metres, ``x(0) = 0``.
    """
    _check_model_params(v0, k1, mu, mass, g)
    t = np.asarray(t, dtype=float)
    t_eff = np.minimum(t, glide_stop_time(v0=v0, k1=k1, mu=mu, mass=mass, g=g))
    if k1 == 0:
        return v0 * t_eff - 0.5 * mu * g * t_eff**2
    c = math.sqrt(mu * g * k1 / mass)
    _, sin_c, omc = _quotients(c, t_eff)
    return (mass / k1) * np.log1p(v0 * (k1 / mass) * sin_c - omc)


# ============================================================ speed from positions
@dataclass(frozen=True, eq=False)
class GlideSpeed:
    """Forward speed of the glide from a smooth fit of the body position.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times, s.
    v : ndarray, shape (N,)
        Speed ``hypot(x', y')``, m/s.
    cov_factor : ndarray, shape (N, r)
        ``F`` with ``Cov(v) = F F^T`` (m/s), from the position noise the fit
        leaves (linearised for the hypot).
    columns : tuple of str
        Position signals used (``body_x`` and, if present, ``body_y``).
    degrees : dict
        Polynomial degree per column (BIC choice + 1).
    position_rms : dict
        Residual RMS of the position fit per column, m (an estimate of the
        position noise).
    method : str
        One-line description.
    """

    t: np.ndarray
    v: np.ndarray
    cov_factor: np.ndarray
    columns: tuple[str, ...]
    degrees: dict
    position_rms: dict
    method: str

    @property
    def v_se(self) -> np.ndarray:
        """Standard error of each speed sample, m/s."""
        return np.sqrt(np.sum(self.cov_factor**2, axis=1))


def _poly_fit(u: np.ndarray, y: np.ndarray, half_span: float, max_degree: int):
    """Legendre fit of y(u), degree BIC + 1; returns degree, y', y'', factor F, residual RMS."""
    n = u.size
    best = None
    for deg in range(2, min(max_degree, n - 3) + 1):
        V = _leg.legvander(u, deg)
        Q, R = np.linalg.qr(V)
        coef = np.linalg.solve(R, Q.T @ y)
        rss = float(np.sum((V @ coef - y) ** 2))
        bic = n * math.log(max(rss / n, 1e-300)) + (deg + 1) * math.log(n)
        if best is None or bic < best[0]:
            best = (bic, deg)
    deg = min(best[1] + 1, max_degree, n - 3)  # one above BIC: truncation bias << noise
    V = _leg.legvander(u, deg)
    Q, R = np.linalg.qr(V)
    coef = np.linalg.solve(R, Q.T @ y)
    rss = float(np.sum((V @ coef - y) ** 2))
    eye = np.eye(deg + 1)
    D1 = np.column_stack([_leg.legval(u, _leg.legder(eye[j])) for j in range(deg + 1)]) / half_span
    D2 = np.column_stack([_leg.legval(u, _leg.legder(eye[j], 2)) for j in range(deg + 1)]) / half_span**2
    sigma = math.sqrt(rss / (n - deg - 1))
    factor = sigma * np.linalg.solve(R.T, D1.T).T  # sigma D1 R^-1
    return deg, D1 @ coef, D2 @ coef, factor, math.sqrt(rss / n)


def fit_glide_speed(trial: Trial, *, window: tuple[float, float] | None = None,
                    max_degree: int = _MAX_DEGREE) -> GlideSpeed:
    """Forward speed of a glide from the body position, with its covariance.

    Each of ``body_x`` and (if present) ``body_y`` is fitted on the window by
    a least-squares Legendre polynomial, and differentiated analytically. The
    degree is one above the one BIC picks among 2..`max_degree` (capped at
    `max_degree`): BIC alone leaves a truncation bias of up to ~2 standard
    errors in the ODE fit on long glides; one more degree removes it at a
    small cost in variance (see ``docs/glide.md``); speed ``= hypot(x', y')`` (``|x'|``
    without ``body_y``). A glide's position is smooth and slowly curving, so a
    low-order polynomial follows it to well below 5 mm noise while averaging
    the noise over the whole window (no filter cut-off to choose).

    Parameters
    ----------
    trial : Trial
        Needs ``body_x`` (m); ``body_y`` is used if present.
    window : (float, float), optional
        ``(t0, t1)`` in s, the glide part of the trial; default the whole trial.
    max_degree : int, default 10
        Highest polynomial degree tried.

    Returns
    -------
    GlideSpeed

    Raises
    ------
    MissingSignalError
        Without ``body_x``.
    TrialTooShortError
        If the window lasts less than 2 s.
    SkatesimError
        If the speed does not decrease (not a glide), rises during more than
        20 % of the window or a position fit leaves more than 5 cm RMS (the
        skater is still pushing: strokes sway the body), or falls below
        0.5 m/s (the skater stopped: end the window before the stop).

    Examples
    --------
    >>> from skatesim.virtual.glide import make_glide_trial
    >>> trial, truth = make_glide_trial(duration=4.0)
    >>> sp = fit_glide_speed(trial)
    >>> round(float(sp.v[0]), 3)
    9.0
    """
    trial.require("body_x", model="glide test")
    if window is not None:
        t0, t1 = (float(w) for w in window)
        if not t1 > t0:
            raise ParameterError(f"glide window must be (t0, t1) with t1 > t0, got {window!r}")
        trial = trial.slice(t0, t1)
    trial.require_duration(MIN_DURATION, "the glide test")
    t = np.array(trial.time)
    half = 0.5 * (t[-1] - t[0])
    u = (t - t[0]) / half - 1.0
    columns = tuple(c for c in ("body_x", "body_y") if c in trial)
    fits = {c: _poly_fit(u, np.asarray(trial[c]), half, max_degree) for c in columns}
    dx, ddx, fx = fits["body_x"][1:4]
    if "body_y" in fits:
        dy, ddy, fy = fits["body_y"][1:4]
    else:
        dy, ddy, fy = np.zeros_like(dx), np.zeros_like(dx), np.zeros((t.size, 0))
    v = np.hypot(dx, dy)
    if float(np.min(v)) < _MIN_SPEED:
        i = int(np.argmin(v))
        raise SkatesimError(
            f"trial {trial.name!r}: the glide speed falls to {v[i]:.3g} m/s at t = {t[i]:.4g} s "
            f"(below {_MIN_SPEED:g} m/s: the skater has stopped or is not moving); "
            "choose a window that ends before the stop"
        )
    wobbly = {c: fits[c][4] for c in columns if fits[c][4] > _MAX_POSITION_RMS}
    if wobbly:
        c, r = max(wobbly.items(), key=lambda kv: kv[1])
        raise SkatesimError(
            f"trial {trial.name!r}: {c} is not a smooth glide: a degree-{fits[c][0]} polynomial "
            f"leaves {r * 100:.3g} cm RMS (more than {_MAX_POSITION_RMS * 100:g} cm); the skater "
            "seems to be still pushing (strokes sway the body). Select the part after the last "
            "push with window=(t0, t1)"
        )
    ux, uy = dx / v, dy / v
    factor = np.hstack([ux[:, None] * fx, uy[:, None] * fy])
    accel = ux * ddx + uy * ddy  # dv/dt along the path
    slope = np.polyfit(t - t[0], v, 1)[0]
    rising = float(np.mean(accel > 0))
    if slope >= 0:
        raise SkatesimError(
            f"trial {trial.name!r}: the speed does not decrease over the window "
            f"({v[0]:.3g} -> {v[-1]:.3g} m/s, mean slope {slope:+.3g} m/s^2); this is not a glide. "
            "Select the part after the last push with window=(t0, t1)"
        )
    if rising > _MAX_RISING:
        raise SkatesimError(
            f"trial {trial.name!r}: the speed rises during {rising:.0%} of the window "
            f"(more than {_MAX_RISING:.0%}); the skater seems to be still pushing. "
            "Select the part after the last push with window=(t0, t1)"
        )
    degrees = {c: int(fits[c][0]) for c in columns}
    rms = {c: float(fits[c][4]) for c in columns}
    method = ("Legendre polynomial least-squares fit of "
              + " and ".join(f"{c} (degree {degrees[c]})" for c in columns)
              + ", degree = BIC choice + 1, analytic derivative; speed = hypot of the derivatives")
    return GlideSpeed(t=t, v=v, cov_factor=factor, columns=columns, degrees=degrees,
                      position_rms=rms, method=method)


def glide_speed(trial: Trial, *, window: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Forward speed of a glide, ``(t [s], v [m/s])``; see :func:`fit_glide_speed`."""
    sp = fit_glide_speed(trial, window=window)
    return sp.t, sp.v


# ============================================================ estimators
def _check_tv(t, v, what: str, cov_factor=None) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    t = np.asarray(t, dtype=float)
    v = np.asarray(v, dtype=float)
    if t.ndim != 1 or t.shape != v.shape:
        raise SkatesimError(f"{what}: t and v must be 1-D of the same length, got {t.shape} and {v.shape}")
    if t.size < 5:
        raise SkatesimError(f"{what}: need at least 5 samples, got {t.size}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
        raise SkatesimError(f"{what}: t and v must be finite (fill or cut gaps first)")
    if np.any(np.diff(t) <= 0):
        raise SkatesimError(f"{what}: t must be strictly increasing")
    if cov_factor is not None:
        cov_factor = np.asarray(cov_factor, dtype=float)
        if cov_factor.ndim != 2 or cov_factor.shape[0] != t.size:
            raise SkatesimError(
                f"{what}: v_cov_factor must have shape (N, r) with N = {t.size}, got {cov_factor.shape}")
    return t, v, cov_factor


def _check_mass_g(mass, g, what: str) -> tuple[float, float]:
    try:
        mass, g = float(mass), float(g)
    except (TypeError, ValueError):
        raise ParameterError(f"{what}: mass and g must be numbers, got {mass!r}, {g!r}") from None
    if not (math.isfinite(mass) and mass > 0):
        raise ParameterError(f"{what}: mass must be > 0 kg, got {mass!r}")
    if not (math.isfinite(g) and g > 0):
        raise ParameterError(f"{what}: g must be > 0 m/s^2, got {g!r}")
    return mass, g


def _r2_rms(v: np.ndarray, fit: np.ndarray) -> tuple[float, float]:
    res = v - fit
    ss_tot = float(np.sum((v - v.mean()) ** 2))
    r2 = 1.0 - float(np.sum(res**2)) / ss_tot if ss_tot > 0 else float("nan")
    return r2, float(np.sqrt(np.mean(res**2)))


@dataclass(frozen=True)
class PaperEstimate:
    """Result of the paper's glide estimator (Schwab, Fintelman & den Braver, appendix 8.5, eqs. 25–27).

    Attributes (SI): ``a`` deceleration (m/s^2, eq. 25 ``v = -a tau + b``),
    ``b`` speed at ``t0`` (m/s), ``a_se`` its standard error, ``t0`` window
    start (s), ``r2`` and ``residual_rms`` (m/s) of the line, ``force``
    ``F_friction = m a`` (N), ``v_mean`` / ``v_rms`` mean and RMS speed of the
    window (m/s), ``k1 = beta F / v_mean^2`` (eq. 26) and ``k1_rms = beta F /
    v_rms^2`` (kg/m), ``mu = (1 - beta) F / (m g)`` (eq. 27), ``k1_se`` /
    ``mu_se`` statistical standard errors given ``beta`` (they exclude the
    bias of a wrong ``beta``), ``beta``, ``mass`` (kg), ``g``, ``se_method``.
    """

    beta: float
    a: float
    b: float
    a_se: float
    t0: float
    r2: float
    residual_rms: float
    force: float
    v_mean: float
    v_rms: float
    k1: float
    k1_se: float
    k1_rms: float
    mu: float
    mu_se: float
    mass: float
    g: float
    se_method: str

    def speed(self, t) -> np.ndarray:
        """Fitted line ``-a (t - t0) + b`` at times `t` (s), m/s."""
        return self.b - self.a * (np.asarray(t, dtype=float) - self.t0)

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def estimate_paper(t, v, *, mass: float, beta: float = DEFAULT_BETA, g: float = 9.81,
                   v_cov_factor=None) -> PaperEstimate:
    """The glide estimator of Schwab, Fintelman & den Braver: line fit, assumed friction split (eqs. 25–27).

    Parameters
    ----------
    t, v : array_like, shape (N,)
        Time (s) and speed (m/s) of the glide.
    mass : float
        Skater mass, kg.
    beta : float, default 0.8
        Assumed share of air drag in the total friction at the mean speed (eq. 26).
    g : float, default 9.81
        Gravity, m/s^2.
    v_cov_factor : ndarray, shape (N, r), optional
        ``F`` with ``Cov(v) = F F^T`` (e.g. :attr:`GlideSpeed.cov_factor`);
        without it the speed errors are taken as independent and the standard
        error of ``a`` comes from the line's residuals.

    Returns
    -------
    PaperEstimate

    Raises
    ------
    ParameterError
        For a bad mass, g or beta (outside [0, 1]).
    SkatesimError
        If the fitted deceleration is not positive (not a glide).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 10, 101)
    >>> p = estimate_paper(t, 9.0 - 0.25 * t, mass=66.0)
    >>> round(p.a, 6), round(p.force, 3), round(p.mu, 5)
    (0.25, 16.5, 0.0051)
    """
    t, v, cov_factor = _check_tv(t, v, "estimate_paper", v_cov_factor)
    mass, g = _check_mass_g(mass, g, "estimate_paper")
    beta = float(beta)
    if not (0.0 <= beta <= 1.0):
        raise ParameterError(f"estimate_paper: beta is the air share of the friction, in [0, 1]; got {beta!r}")
    tau = t - t[0]
    tc = tau - tau.mean()
    sxx = float(np.sum(tc**2))
    slope = float(np.sum(tc * v)) / sxx
    a = -slope
    b = float(v.mean() - slope * tau.mean())
    if a <= 0:
        raise SkatesimError(
            f"estimate_paper: the fitted deceleration is {a:.3g} m/s^2 (speed not decreasing); "
            "this is not a glide")
    r2, rms = _r2_rms(v, b - a * tau)
    w = tc / sxx
    if cov_factor is not None:
        a_se = float(np.linalg.norm(w @ cov_factor))
        se_method = "sandwich with the speed covariance from the position fit"
    else:
        a_se = float(math.sqrt(np.sum((v - (b - a * tau)) ** 2) / (t.size - 2) / sxx))
        se_method = "line residuals, independent samples"
    force = mass * a
    v_mean = float(v.mean())
    v_rms = float(np.sqrt(np.mean(v**2)))
    return PaperEstimate(
        beta=beta, a=a, b=b, a_se=a_se, t0=float(t[0]), r2=r2, residual_rms=rms, force=force,
        v_mean=v_mean, v_rms=v_rms,
        k1=beta * force / v_mean**2, k1_se=beta * mass * a_se / v_mean**2,
        k1_rms=beta * force / v_rms**2,
        mu=(1.0 - beta) * force / (mass * g), mu_se=(1.0 - beta) * a_se / g,
        mass=mass, g=g, se_method=se_method,
    )


@dataclass(frozen=True, eq=False)
class OdeEstimate:
    """Result of the direct ODE fit (:func:`estimate_ode`).

    Attributes (SI): ``v0`` speed at ``t0`` (m/s), ``k1`` (kg/m), ``mu`` (-),
    their standard errors ``v0_se``, ``k1_se``, ``mu_se``, ``cov`` (3x3, order
    ``v0, k1, mu``), ``corr_k1_mu``, ``beta_implied = k1 v_mean^2 / (k1
    v_mean^2 + mu m g)`` with ``beta_implied_se`` (delta method) and
    ``beta_implied_rms`` (same with the RMS speed), ``v_mean``, ``r2``,
    ``residual_rms`` (m/s), ``t0`` (s), ``mass``, ``g``, ``success``,
    ``message``, ``nfev``, ``at_bound`` (names of parameters on a search
    bound: their standard errors are not meaningful), ``se_method``.
    """

    v0: float
    k1: float
    mu: float
    v0_se: float
    k1_se: float
    mu_se: float
    cov: np.ndarray
    corr_k1_mu: float
    beta_implied: float
    beta_implied_se: float
    beta_implied_rms: float
    v_mean: float
    r2: float
    residual_rms: float
    t0: float
    mass: float
    g: float
    success: bool
    message: str
    nfev: int
    at_bound: tuple[str, ...]
    se_method: str

    def speed(self, t) -> np.ndarray:
        """Fitted closed-form speed at times `t` (s), m/s."""
        return glide_model_speed(np.asarray(t, dtype=float) - self.t0, v0=self.v0, k1=self.k1,
                                 mu=self.mu, mass=self.mass, g=self.g)

    def to_dict(self) -> dict:
        d = dict(self.__dict__)
        d["cov"] = np.asarray(self.cov).tolist()
        d["at_bound"] = list(self.at_bound)
        return d


def _ode_model(theta, tau, mass, g):
    v0, k1, mu = theta
    return glide_model_speed(tau, v0=max(v0, 0.0), k1=k1, mu=mu, mass=mass, g=g)


def _jacobian(theta, tau, mass, g, lo, hi, scale) -> np.ndarray:
    cols = []
    for j in range(3):
        h = 1e-6 * scale[j]
        up, dn = np.array(theta, float), np.array(theta, float)
        if theta[j] - h < lo[j]:  # one-sided at a lower bound
            up[j] += h
            cols.append((_ode_model(up, tau, mass, g) - _ode_model(dn, tau, mass, g)) / h)
            continue
        if theta[j] + h > hi[j]:
            dn[j] -= h
            cols.append((_ode_model(up, tau, mass, g) - _ode_model(dn, tau, mass, g)) / h)
            continue
        up[j] += h
        dn[j] -= h
        cols.append((_ode_model(up, tau, mass, g) - _ode_model(dn, tau, mass, g)) / (2 * h))
    return np.column_stack(cols)


def estimate_ode(t, v, *, mass: float, g: float = 9.81, v_cov_factor=None) -> OdeEstimate:
    """Fit ``k1`` and ``mu`` directly: closed-form glide speed, bounded least squares.

    Minimises ``sum (v_i - v(t_i - t0; v0, k1, mu))^2`` with
    :func:`scipy.optimize.least_squares` (trust region reflective), bounds
    ``k1`` in [0, 2] kg/m, ``mu`` in [0, 0.2], ``v0`` free; start from the line
    fit split 80/20. Covariance from the Jacobian ``J`` at the optimum (central
    differences): ``(J^T J)^-1 J^T (F F^T) J (J^T J)^-1`` with the speed
    covariance factor `v_cov_factor` if given (correct for smoothed,
    correlated speed samples), otherwise ``s^2 (J^T J)^-1`` with ``s^2 = RSS /
    (N - 3)`` (only valid for independent speed errors).

    Parameters
    ----------
    t, v : array_like, shape (N,)
        Time (s) and speed (m/s) of the glide.
    mass : float
        Skater mass, kg.
    g : float, default 9.81
        Gravity, m/s^2.
    v_cov_factor : ndarray, shape (N, r), optional
        ``F`` with ``Cov(v) = F F^T`` (:attr:`GlideSpeed.cov_factor`).

    Returns
    -------
    OdeEstimate

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 10, 201)
    >>> v = glide_model_speed(t, v0=9.0, k1=0.16, mu=0.005, mass=66.0)
    >>> e = estimate_ode(t, v, mass=66.0)
    >>> round(e.k1, 4), round(e.mu, 5)
    (0.16, 0.005)
    """
    t, v, cov_factor = _check_tv(t, v, "estimate_ode", v_cov_factor)
    mass, g = _check_mass_g(mass, g, "estimate_ode")
    tau = t - t[0]
    tc = tau - tau.mean()
    a_lin = -float(np.sum(tc * v) / np.sum(tc**2))
    if a_lin <= 0:
        raise SkatesimError(
            f"estimate_ode: the speed does not decrease (mean slope {-a_lin:+.3g} m/s^2); "
            "this is not a glide")
    v_mean = float(v.mean())
    force = mass * a_lin
    k1_0 = float(np.clip(DEFAULT_BETA * force / v_mean**2, 1e-3, K1_BOUNDS[1] * 0.99))
    mu_0 = float(np.clip((1 - DEFAULT_BETA) * force / (mass * g), 1e-5, MU_BOUNDS[1] * 0.99))
    v0_0 = float(v.mean() + a_lin * tau.mean())
    lo = np.array([-np.inf, K1_BOUNDS[0], MU_BOUNDS[0]])
    hi = np.array([np.inf, K1_BOUNDS[1], MU_BOUNDS[1]])
    scale = np.array([max(abs(v0_0), 1.0), max(k1_0, 1e-2), max(mu_0, 1e-3)])

    def resid(theta):
        return _ode_model(theta, tau, mass, g) - v

    sol = least_squares(resid, [v0_0, k1_0, mu_0], bounds=(lo, hi), x_scale=scale,
                        method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=2000)
    theta = sol.x
    J = _jacobian(theta, tau, mass, g, lo, hi, scale)
    fit = _ode_model(theta, tau, mass, g)
    r = v - fit
    JtJ_inv = np.linalg.pinv(J.T @ J)
    if cov_factor is not None:
        B = J.T @ cov_factor
        cov = JtJ_inv @ B @ B.T @ JtJ_inv
        se_method = "sandwich with the speed covariance from the position fit"
    else:
        s2 = float(np.sum(r**2)) / (t.size - 3)
        cov = s2 * JtJ_inv
        se_method = "s^2 (J^T J)^-1, independent speed samples"
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    den = se[1] * se[2]
    corr = float(cov[1, 2] / den) if den > 0 else float("nan")
    v0, k1, mu = (float(x) for x in theta)
    air, ice = k1 * v_mean**2, mu * mass * g
    total = air + ice
    beta = air / total if total > 0 else float("nan")
    grad = np.array([0.0, v_mean**2 * ice / total**2, -mass * g * air / total**2]) if total > 0 else np.zeros(3)
    beta_se = float(math.sqrt(max(float(grad @ cov @ grad), 0.0)))
    ms = float(np.mean(v**2))
    beta_rms = k1 * ms / (k1 * ms + ice) if (k1 * ms + ice) > 0 else float("nan")
    tol = 1e-8
    at_bound = tuple(n for n, x, l_, h_, s in zip(_PARAM_NAMES, theta, lo, hi, scale)
                     if abs(x - l_) <= tol * s or abs(h_ - x) <= tol * s)
    r2, rms = _r2_rms(v, fit)
    return OdeEstimate(
        v0=v0, k1=k1, mu=mu, v0_se=float(se[0]), k1_se=float(se[1]), mu_se=float(se[2]),
        cov=cov, corr_k1_mu=corr, beta_implied=float(beta), beta_implied_se=beta_se,
        beta_implied_rms=float(beta_rms), v_mean=v_mean, r2=r2, residual_rms=rms, t0=float(t[0]),
        mass=mass, g=g, success=bool(sol.success), message=str(sol.message), nfev=int(sol.nfev),
        at_bound=at_bound, se_method=se_method,
    )


# ============================================================ analysis
@dataclass(frozen=True, kw_only=True, eq=False)
class GlideResult(ModelResult):
    """Everything the glide test found for one trial (a :class:`~skatesim.models.base.ModelResult`).

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times of the analysed window, s.
    table : pandas.DataFrame
        ``time`` (s), ``speed_measured``, ``speed_paper``, ``speed_ode`` (m/s):
        the speed from the position fit and both estimators' models at the
        samples (``glide.csv``); ``attrs["units"]`` gives every unit.
    estimates : pandas.DataFrame
        ``k1`` and ``mu`` of both estimators with their standard errors (index
        ``paper``, ``ode``; ``attrs["units"]``).
    diagnostics : dict
        The ODE fit's solver details and the speed fit's degrees and residuals.
    success, message
        The ODE fit's convergence and solver message.
    trial : str
        Trial name.
    source : str or None
        Where the trial came from.
    mass : float
        Mass used, kg; ``mass_source`` says where it came from.
    mass_source : str
        ``"argument"`` or ``"trial metadata"``.
    g : float
        Gravity, m/s^2.
    beta : float
        Split assumed by the paper estimator.
    window : (float, float)
        Analysed time span, s.
    speed : GlideSpeed
        The speed signal both estimators were fitted to.
    paper : PaperEstimate
        Appendix 8.5 estimator (needs `beta`).
    ode : OdeEstimate
        Direct fit of the glide ODE (identifies both coefficients).
    truth : dict or None
        ``metadata["truth"]`` of a virtual trial, for comparison.
    warnings : tuple of str
    """

    trial: str
    source: str | None
    mass: float
    mass_source: str
    g: float
    beta: float
    window: tuple[float, float]
    speed: GlideSpeed
    paper: PaperEstimate
    ode: OdeEstimate
    truth: dict | None = None
    warnings: tuple[str, ...] = field(default_factory=tuple)
    #: The table's speed columns are named by what they are (not ``{point}_speed``).
    unit_overrides: ClassVar[dict] = {"speed_measured": "m/s", "speed_paper": "m/s", "speed_ode": "m/s"}

    def _table(self) -> pd.DataFrame:
        t = self.speed.t
        return pd.DataFrame({"time": t, "speed_measured": self.speed.v,
                             "speed_paper": self.paper.speed(t), "speed_ode": self.ode.speed(t)})

    @property
    def estimates(self) -> pd.DataFrame:
        """``k1`` (kg/m), ``mu`` (-) and their standard errors, the split ``beta`` (assumed by the
        paper, implied by the ODE fit), ``r2`` and ``residual_rms`` (m/s), one row per estimator."""
        p, o = self.paper, self.ode
        df = pd.DataFrame(
            {"k1": [p.k1, o.k1], "k1_se": [p.k1_se, o.k1_se], "mu": [p.mu, o.mu], "mu_se": [p.mu_se, o.mu_se],
             "beta": [p.beta, o.beta_implied], "r2": [p.r2, o.r2], "residual_rms": [p.residual_rms, o.residual_rms]},
            index=pd.Index(["paper", "ode"], name="estimator"))
        return with_units(df, {"k1": "kg/m", "k1_se": "kg/m", "mu": "-", "mu_se": "-", "beta": "-", "r2": "-",
                               "residual_rms": "m/s"})

    @property
    def summary(self) -> dict:
        """The ``summary.json`` content (the same as :meth:`to_dict`)."""
        return self.to_dict()

    def to_dict(self) -> dict:
        """The ``summary.json`` content (JSON-ready)."""
        sp = self.speed
        return {
            "analysis": "glide",
            "trial": self.trial,
            "source": self.source,
            "model": "m dv/dt = -(k1 v^2 + mu m g)  (Schwab, Fintelman & den Braver, section 3.5, appendix 8.5)",
            "inputs": {"mass": self.mass, "mass_source": self.mass_source, "g": self.g,
                       "beta": self.beta, "window": list(self.window),
                       "n_samples": int(sp.t.size)},
            "speed": {"method": sp.method, "columns": list(sp.columns), "degrees": sp.degrees,
                      "position_rms": sp.position_rms, "v_start": float(sp.v[0]),
                      "v_end": float(sp.v[-1]), "v_mean": float(np.mean(sp.v)),
                      "v_se_median": float(np.median(sp.v_se))},
            "paper": self.paper.to_dict(),
            "ode": self.ode.to_dict(),
            "truth": self.truth,
            "units": {"k1": "N s^2/m^2 (kg/m)", "mu": "1", "mass": "kg", "g": "m/s^2", "a": "m/s^2",
                      "speed": "m/s", "force": "N", "time": "s"},
            "warnings": list(self.warnings),
        }

    def __repr__(self) -> str:
        state = "ok" if self.success else f"ODE fit failed: {self.message}"
        return (f"<GlideResult {self.trial!r}: {self.t.size} samples, {self.window[0]:.3f}-{self.window[1]:.3f} s; "
                f"ODE k1 = {self.ode.k1:.4g} kg/m, mu = {self.ode.mu:.4g}; paper (beta {self.paper.beta:g}) "
                f"k1 = {self.paper.k1:.4g} kg/m, mu = {self.paper.mu:.4g}; {state}>")


def _mass_from(trial: Trial, mass) -> tuple[float, str]:
    if mass is not None:
        src = "argument"
    else:
        mass = trial.metadata.get("mass")
        src = "trial metadata"
        if mass is None:
            raise ParameterError(
                f"the glide test needs the skater's mass, and trial {trial.name!r} has no 'mass' in "
                "its metadata; give it with --set mass=66 (kg) on the command line, mass=66 in "
                "analyze_glide, or add \"mass\" to the trial's sidecar JSON")
    try:
        m = float(mass)
    except (TypeError, ValueError):
        raise ParameterError(f"mass ({src}) must be a number of kg, got {mass!r}; use --set mass=66") from None
    if not (math.isfinite(m) and 20.0 <= m <= 200.0):
        raise ParameterError(f"mass ({src}) must be a skater's mass in kg (20..200), got {mass!r}; "
                             "use --set mass=66")
    return m, src


def analyze_glide(trial: Trial, *, mass: float | None = None, beta: float = DEFAULT_BETA,
                  g: float = 9.81, window: tuple[float, float] | None = None) -> GlideResult:
    """Run the glide test on a trial: speed, paper estimator and ODE fit.

    Parameters
    ----------
    trial : Trial
        Glide trial with ``body_x`` (and optionally ``body_y``), m.
    mass : float, optional
        Skater mass in kg; default ``trial.metadata["mass"]``.
    beta : float, default 0.8
        Air share assumed by the paper estimator (eq. 26).
    g : float, default 9.81
        Gravity, m/s^2.
    window : (float, float), optional
        Glide part of the trial, s; default all of it.

    Returns
    -------
    GlideResult

    Raises
    ------
    ParameterError
        No mass (names ``--set mass=``), or bad beta / g.
    MissingSignalError, TrialTooShortError, SkatesimError
        See :func:`fit_glide_speed`.
    """
    m, src = _mass_from(trial, mass)
    sp = fit_glide_speed(trial, window=window)
    paper = estimate_paper(sp.t, sp.v, mass=m, beta=beta, g=g, v_cov_factor=sp.cov_factor)
    ode = estimate_ode(sp.t, sp.v, mass=m, g=g, v_cov_factor=sp.cov_factor)
    warnings = []
    if not ode.success:
        warnings.append(f"ODE fit did not converge: {ode.message}")
    if ode.at_bound:
        warnings.append(f"ODE fit ended on a search bound for {', '.join(ode.at_bound)}; "
                        "its standard errors are not meaningful (k1 in [0, 2], mu in [0, 0.2])")
    for name, est, se in (("k1", ode.k1, ode.k1_se), ("mu", ode.mu, ode.mu_se)):
        if est > 0 and se > 0.25 * est:
            warnings.append(f"ODE estimate of {name} is uncertain: standard error {se / est:.0%} "
                            f"of the value (corr(k1, mu) = {ode.corr_k1_mu:+.3f}); a longer glide "
                            "over a wider speed range separates k1 and mu better")
    truth = trial.metadata.get("truth")
    truth = dict(truth) if isinstance(truth, Mapping) else None
    from ..errors import warn
    for w in warnings:
        warn(w)
    diagnostics = {"ode": {"success": ode.success, "message": ode.message, "nfev": ode.nfev,
                           "at_bound": list(ode.at_bound), "se_method": ode.se_method},
                   "speed": {"method": sp.method, "degrees": dict(sp.degrees),
                             "position_rms": dict(sp.position_rms)}}
    return GlideResult(t=sp.t, diagnostics=diagnostics, success=bool(ode.success), message=str(ode.message),
                       trial=trial.name, source=trial.source, mass=m, mass_source=src, g=float(g),
                       beta=paper.beta, window=(float(sp.t[0]), float(sp.t[-1])), speed=sp,
                       paper=paper, ode=ode, truth=truth, warnings=tuple(warnings))


# ============================================================ output
#: Files :func:`write_glide` writes, in order.
GLIDE_FILES = ("glide.csv", "summary.json", "fig_glide.png", "report.html")


def write_glide(result: GlideResult, out_dir: str | os.PathLike) -> list[Path]:
    """Write ``glide.csv``, ``summary.json``, ``fig_glide.png``, ``report.html`` atomically.

    All four files appear in `out_dir` together, or (on error) none do;
    other files already in `out_dir` are kept. Output is deterministic (no
    timestamps). The figure and the page come from :mod:`skatesim.report.glide`.

    Returns
    -------
    list of Path
        The written files, in the order above.
    """
    from ..report import glide as report_glide
    from ..report.html import figure_png

    out_dir = Path(out_dir)
    with atomic_output_dir(out_dir) as stage:
        buf = io.StringIO()
        result.table.to_csv(buf, index=False, lineterminator="\n", float_format="%.10g")
        (stage / GLIDE_FILES[0]).write_text(buf.getvalue(), encoding="utf-8")
        (stage / GLIDE_FILES[1]).write_text(dumps(result.to_dict()), encoding="utf-8")
        png = figure_png(report_glide.fig_glide(result))
        (stage / GLIDE_FILES[2]).write_bytes(png)
        (stage / GLIDE_FILES[3]).write_text(report_glide.render_glide_report(result, png), encoding="utf-8")
    return [out_dir / n for n in GLIDE_FILES]


# Presentation lives in skatesim.report.glide; these names forward to it (imported on first use,
# so importing this module loads no plotting code).
def fig_glide(result: GlideResult):
    """:func:`skatesim.report.glide.fig_glide` (kept here for compatibility)."""
    from ..report.glide import fig_glide as _fig
    return _fig(result)


def format_glide(result: GlideResult) -> str:
    """:func:`skatesim.report.glide.format_glide` (kept here for compatibility)."""
    from ..report.glide import format_glide as _fmt
    return _fmt(result)


def render_glide_report(result: GlideResult, png: bytes | None = None) -> str:
    """:func:`skatesim.report.glide.render_glide_report` (kept here for compatibility)."""
    from ..report.glide import render_glide_report as _render
    return _render(result, png)
