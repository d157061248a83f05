"""Switch instants to a fraction of a sample, from the kink of the measured positions.

Contact flags (or any per-sample rule) place a skate switch only to within one
sample interval. In the single-stance models (Schwab et al. three-mass,
van der Kruk et al. two-mass) the body velocity jumps at the switch: the
velocity is projected on the new skate's no-slip constraint. The relative
skate motion is smooth across the switch, so every absolute horizontal
position (body and both skates) is continuous there with a jump in its
slope: a kink, at the same instant in all of them.

:func:`refine_switch_times` fits, around each switch, every position signal
with two polynomials of degree ``d`` joined continuously at an unknown
instant ``tau`` (truncated power basis
``sum_j a_j s^j + sum_{j>=1} b_j max(s, 0)^j``, ``s = t - tau``), one ``tau``
shared by all signals. For a given ``tau`` the fit is linear; ``tau`` is the
minimum of the summed squared residual over a search interval around the
first estimate. Its standard deviation is the Gauss-Newton one, with the
linear coefficients profiled out (noise level from the residual).

Times in seconds, positions in metres.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.optimize import minimize_scalar

from ..errors import SkatesimError
from .contact import SwitchSchedule

__all__ = ["refine_switch_times", "refine_schedule", "KINK_SIGNALS", "REFINE_OPTIONS"]

#: Position signals whose kink marks a switch (project frame, m).
KINK_SIGNALS = ("body_x", "body_y", "skate_l_x", "skate_l_y", "skate_r_x", "skate_r_y")

#: Accepted values of the ``refine`` option of :func:`skatesim.kinematics.contact.detect_switches`.
REFINE_OPTIONS = ("none", "kink")


def _basis(s: np.ndarray, degree: int) -> np.ndarray:
    """Truncated power basis at offsets ``s`` (s), shape (n, 2*degree+1)."""
    sp = np.maximum(s, 0.0)
    cols = [s**j for j in range(degree + 1)] + [sp**j for j in range(1, degree + 1)]
    return np.stack(cols, axis=-1)


def _dbasis(s: np.ndarray, degree: int) -> np.ndarray:
    """Derivative of :func:`_basis` with respect to ``s``."""
    sp = np.maximum(s, 0.0)
    cols = [np.zeros_like(s)] + [j * s ** (j - 1) for j in range(1, degree + 1)]
    cols += [j * sp ** (j - 1) * (s > 0) for j in range(1, degree + 1)]
    return np.stack(cols, axis=1)


def _rss(tau, t: np.ndarray, Y: np.ndarray, degree: int, scale: float):
    """Summed squared residual of the window fit with the kink at each ``tau`` (scalar or (G,))."""
    taus = np.atleast_1d(np.asarray(tau, float))
    A = _basis((t[None, :] - taus[:, None]) / scale, degree)  # (G, n, p)
    Q, _ = np.linalg.qr(A)
    r = Y[None] - Q @ (np.swapaxes(Q, 1, 2) @ Y[None])
    out = np.sum(r**2, axis=(1, 2))
    return float(out[0]) if np.ndim(tau) == 0 else out


def _fit_at(tau, t, Y, degree, scale):
    """Window fit with the kink at ``tau``: (coefficients, residuals, basis, offsets)."""
    s = (t - tau) / scale
    A = _basis(s, degree)
    coef, *_ = np.linalg.lstsq(A, Y, rcond=None)
    return coef, Y - A @ coef, A, s


def _one_switch(t, Y, lo, hi, degree, scale, grid=101, prior=None):
    """Kink instant in [lo, hi] for the window samples ``t``, ``Y`` (n, m).

    The search interval is a uniform prior (e.g. the sample interval that
    the contact flags bracket); the likelihood is Gaussian in the window
    residual, ``exp(-(RSS(tau) - RSS_min) / (2 sigma^2))`` with ``sigma^2``
    from the best fit. A sharp likelihood (the usual case: a clear velocity
    jump, low noise) gives the least-squares instant and its Gauss-Newton
    SD; a flat one (noise comparable to the kink) gives the posterior mean
    and SD, which tend to the middle of the interval and
    ``(hi - lo) / sqrt(12)``, so the estimate is never worse than the
    interval it started from. With ``prior = (centre, sd)`` the prior is
    Gaussian instead (a first estimate of known precision but no hard
    bracket, e.g. an equal-force crossing).
    """
    Y = Y - Y.mean(axis=0)  # the constant is in the basis; smaller numbers, same residual
    taus = np.linspace(lo, hi, grid)
    vals = _rss(taus, t, Y, degree, scale)
    i = int(np.argmin(vals))
    a, b = taus[max(i - 1, 0)], taus[min(i + 1, grid - 1)]
    tau, best = float(taus[i]), float(vals[i])
    if b > a:
        sol = minimize_scalar(_rss, bounds=(a, b), method="bounded", args=(t, Y, degree, scale),
                              options={"xatol": 1e-7 * (hi - lo)})
        if sol.fun <= best:
            tau, best = float(sol.x), float(sol.fun)
    coef, r, A, s = _fit_at(tau, t, Y, degree, scale)
    n, m = Y.shape
    dof = n * m - (A.shape[1] * m + 1)
    sigma2 = max(best, 1e-300) / max(dof, 1)
    # Gauss-Newton SD of tau, the linear coefficients profiled out:
    # d model / d tau = -(dA/ds @ coef) / scale, one column per signal.
    g = -(_dbasis(s, degree) @ coef) / scale
    Q, _ = np.linalg.qr(A)
    info = float(np.sum((g - Q @ (Q.T @ g)) ** 2))
    sd = float(np.sqrt(sigma2 / info)) if info > 0 else float("inf")
    # Posterior on the grid: uniform prior on [lo, hi], or Gaussian (centre, SD).
    logw = -(vals - best) / (2 * sigma2)
    if prior is not None:
        logw = logw - 0.5 * ((taus - prior[0]) / prior[1]) ** 2
    w = np.exp(logw - logw.max())
    w /= w.sum()
    mean = float(np.sum(w * taus))
    post_sd = float(np.sqrt(np.sum(w * (taus - mean) ** 2)))
    step = (hi - lo) / (grid - 1)
    how = "least squares"
    if post_sd > 3 * step or not np.isfinite(sd):
        tau, sd, how = mean, post_sd, "posterior mean"
        coef, r, A, s = _fit_at(tau, t, Y, degree, scale)
    # Slope jump of each signal at tau (m/s): the first truncated coefficient.
    jump = coef[degree + 1] / scale
    return tau, sd, float(np.sqrt(sigma2)), jump, how


def refine_switch_times(time, signals, times, *, half_window: int = 15, degree: int = 4,
                        search: float = 0.5, prior_sd: float | None = None) -> dict:
    """Switch instants from the common kink of position signals.

    Parameters
    ----------
    time : array_like, shape (N,)
        Sample times, s, strictly increasing, about uniform.
    signals : sequence of array_like, each shape (N,)
        Positions that kink at the switches (e.g. :data:`KINK_SIGNALS`), m.
        NaN samples are left out of the window they fall in.
    times : array_like, shape (S,)
        First estimates of the switch instants, s.
    half_window : int, default 15
        Samples on each side of the estimate used in the fit (cut back so a
        window never reaches half way to a neighbouring switch).
    degree : int, default 4
        Polynomial degree on each side of the kink.
    search : float, default 0.5
        The instant is searched within ``search`` sample intervals of the
        first estimate, a uniform prior (contact flags bracket the switch
        between two samples and the first estimate is their midpoint, so 0.5
        covers that interval exactly).
    prior_sd : float, optional
        Sample intervals. Given: the first estimate is trusted to this SD (a
        Gaussian prior, inside the search interval) instead of a hard
        bracket; the kink then moves it only as far as the data support.
        Use it for estimates without a bracket (force or kinematic rules).

    Returns
    -------
    dict
        ``times`` (S,) refined instants, s; ``sd`` (S,) their standard
        deviation, s; ``sd_samples`` (S,) the same in sample intervals;
        ``shift`` (S,) refined minus first estimate, s; ``rms`` (S,) residual
        RMS of the window fit, m; ``slope_jump`` (S, M) jump of each signal's
        velocity at the switch, m/s; ``how`` (S,) ``"least squares"`` (sharp
        kink), ``"posterior mean"`` (kink lost in the noise: the estimate
        falls back toward the middle of the search interval) or ``"first
        estimate (window too short)"``; ``dt`` the sample interval, s.

    Raises
    ------
    SkatesimError
        On bad shapes, or a window with too few finite samples.
    """
    t = np.asarray(time, float)
    Y = np.stack([np.asarray(s, float) for s in signals], axis=1)
    if t.ndim != 1 or Y.shape[0] != t.size:
        raise SkatesimError(f"time {t.shape} and signals {Y.shape} do not match")
    times = np.asarray(times, float).reshape(-1)
    dt = float(np.median(np.diff(t)))
    out_t, sd, rms, jumps, hows = [], [], [], [], []
    for k, t0 in enumerate(times):
        # Keep the window clear of the neighbouring switches (their kinks).
        left = times[k - 1] if k > 0 else -np.inf
        right = times[k + 1] if k + 1 < times.size else np.inf
        w0 = max(t0 - half_window * dt, 0.5 * (left + t0))
        w1 = min(t0 + half_window * dt, 0.5 * (t0 + right))
        sel = (t >= w0) & (t <= w1) & np.all(np.isfinite(Y), axis=1)
        lo, hi = t0 - search * dt, t0 + search * dt
        n_left = np.count_nonzero(sel & (t < lo))
        n_right = np.count_nonzero(sel & (t > hi))
        if n_left < degree + 2 or n_right < degree + 2:
            # Too close to a trial edge or a gap to fit both sides: keep the first estimate.
            out_t.append(float(t0)); sd.append(float("nan")); rms.append(float("nan"))
            jumps.append(np.full(Y.shape[1], np.nan)); hows.append("first estimate (window too short)")
            continue
        prior = None if prior_sd is None else (float(t0), float(prior_sd) * dt)
        tau, s_, r_, j_, how = _one_switch(t[sel], Y[sel], lo, hi, degree, scale=half_window * dt,
                                           prior=prior)
        out_t.append(tau); sd.append(s_); rms.append(r_); jumps.append(j_); hows.append(how)
    out_t = np.asarray(out_t)
    sd = np.asarray(sd)
    return {"times": out_t, "sd": sd, "sd_samples": sd / dt, "shift": out_t - times,
            "rms": np.asarray(rms), "slope_jump": np.asarray(jumps), "how": hows, "dt": dt}


def refine_schedule(trial, schedule: SwitchSchedule, *, signals=KINK_SIGNALS, **options) -> SwitchSchedule:
    """``schedule`` with every switch moved to the kink of the trial's positions.

    Parameters
    ----------
    trial : skatesim.trial.Trial
        Needs the ``signals`` (default :data:`KINK_SIGNALS`); those it lacks
        are skipped, and with none the schedule is returned unchanged.
    schedule : SwitchSchedule
        First estimate (e.g. from contact flags).
    **options
        Passed to :func:`refine_switch_times`.

    Returns
    -------
    SwitchSchedule
        Same sides and method; ``times`` refined, ``uncertainty`` their SD
        (s), ``refinement="kink"``. A refined instant that would leave the order
        of the switches or the trial span keeps its first estimate.
    """
    names = [s for s in signals if s in trial]
    if not names or schedule.n_switches == 0:
        return schedule
    t = np.asarray(trial.time, float)
    r = refine_switch_times(t, [trial[s] for s in names], schedule.times, **options)
    new = r["times"].copy()
    sd = r["sd"].copy()
    bad = ~np.isfinite(new) | (new <= schedule.t_start) | (new >= schedule.t_end)
    new[bad] = schedule.times[bad]
    sd[bad] = np.nan
    if np.any(np.diff(new) <= 0):
        return schedule
    return replace(schedule, times=new, uncertainty=sd, refinement="kink")
