"""Virtual glide: a skater gliding straight under ``m v' = -(k1 v^2 + mu m g)``.

The trial is the exact closed-form solution (no integration error), sampled
and optionally disturbed by white position noise, for testing and
demonstrating the glide test (:mod:`skatesim.identify.glide`, Schwab et al.
appendix 8.5). Defaults are virtual rider 1 of Schwab et al. Table 1 (66 kg,
``k1 = 0.160`` kg/m, ``mu = 0.005``) gliding from 9 m/s for 10 s.
"""

from __future__ import annotations

import math

import numpy as np

from skatesim.errors import ParameterError
from skatesim.identify.glide import glide_model_position, glide_model_speed, glide_stop_time
from skatesim.trial import Trial

__all__ = ["make_glide_trial", "true_beta"]


def true_beta(v, *, k1: float, mu: float, mass: float, g: float = 9.81, speed: str = "mean") -> float:
    """Air share of the friction at the mean (or RMS) speed of `v`.

    ``beta = k1 vbar^2 / (k1 vbar^2 + mu m g)`` with ``vbar = mean(v)``
    (``speed="mean"``, the convention of :func:`skatesim.identify.glide.estimate_paper`)
    or ``vbar^2 = mean(v^2)`` (``speed="rms"``).
    """
    v = np.asarray(v, dtype=float)
    if speed == "mean":
        v2 = float(np.mean(v)) ** 2
    elif speed == "rms":
        v2 = float(np.mean(v**2))
    else:
        raise ParameterError(f"true_beta: speed must be 'mean' or 'rms', got {speed!r}")
    return k1 * v2 / (k1 * v2 + mu * mass * g)


def make_glide_trial(*, mass: float = 66.0, k1: float = 0.160, mu: float = 0.005, g: float = 9.81,
                     v0: float = 9.0, duration: float = 10.0, sample_rate: float = 100.0,
                     noise_position: float = 0.0, seed: int = 0,
                     name: str = "glide") -> tuple[Trial, dict]:
    """A virtual glide trial from the closed-form solution of the glide ODE.

    ``v(t) = a tan(atan(v0/a) - c t)``, ``x(t) = (m/k1) ln(cos(atan(v0/a) - c t) /
    cos(atan(v0/a)))`` with ``a = sqrt(mu m g / k1)``, ``c = sqrt(mu g k1 / m)``;
    ``body_x = x``, ``body_y = 0``, each plus white Gaussian noise of SD
    `noise_position` (seeded).

    Parameters
    ----------
    mass : float, default 66.0
        Skater mass, kg.
    k1 : float, default 0.160
        Air drag factor, kg/m.
    mu : float, default 0.005
        Ice friction coefficient.
    g : float, default 9.81
        Gravity, m/s^2.
    v0 : float, default 9.0
        Speed at t = 0, m/s.
    duration : float, default 10.0
        Length of the trial, s; the skater must still move at the end.
    sample_rate : float, default 100.0
        Hz.
    noise_position : float, default 0.0
        SD of the position noise on ``body_x`` and ``body_y``, m.
    seed : int, default 0
        Seed of :func:`numpy.random.default_rng` for the noise.
    name : str, default "glide"
        Trial name.

    Returns
    -------
    trial : Trial
        Signals ``body_x``, ``body_y`` (m); metadata with ``mass``,
        ``sample_rate``, ``frame``, ``units``, ``discipline``, ``notes`` and
        ``truth = {k1, mu, mass, g, v0}``.
    truth : dict
        ``k1, mu, mass, g, v0``, ``t_stop`` (s), ``v_end``, ``v_mean``,
        ``v_rms`` (m/s), ``beta_true`` (mean-speed split) and ``beta_true_rms``,
        and the noise-free arrays ``time``, ``speed``, ``position``.

    Raises
    ------
    ParameterError
        For non-physical parameters or a duration past the stop.

    Examples
    --------
    >>> trial, truth = make_glide_trial(duration=4.0)
    >>> trial.columns, round(truth["beta_true"], 3)
    (['body_x', 'body_y'], 0.783)
    """
    for key, val in (("duration", duration), ("sample_rate", sample_rate)):
        if not (math.isfinite(val) and val > 0):
            raise ParameterError(f"make_glide_trial: {key} must be > 0, got {val!r}")
    if not (math.isfinite(noise_position) and noise_position >= 0):
        raise ParameterError(f"make_glide_trial: noise_position must be >= 0 m, got {noise_position!r}")
    if not k1 > 0:
        raise ParameterError(f"make_glide_trial: k1 must be > 0 kg/m, got {k1!r}")
    t_stop = glide_stop_time(v0=v0, k1=k1, mu=mu, mass=mass, g=g)
    if duration >= t_stop:
        raise ParameterError(
            f"make_glide_trial: the skater stops after {t_stop:.4g} s, before the end of the "
            f"{duration:g} s trial; shorten duration or raise v0")
    n = int(round(duration * sample_rate)) + 1
    t = np.arange(n) / sample_rate
    x = glide_model_position(t, v0=v0, k1=k1, mu=mu, mass=mass, g=g)
    v = glide_model_speed(t, v0=v0, k1=k1, mu=mu, mass=mass, g=g)
    rng = np.random.default_rng(seed)
    body_x = x + noise_position * rng.standard_normal(n)
    body_y = noise_position * rng.standard_normal(n)
    meta = {
        "discipline": "long-track speed skating (glide test)",
        "mass": float(mass),
        "sample_rate": float(sample_rate),
        "frame": "x forward, y left, z up",
        "units": {"position": "m", "angle": "rad", "force": "N", "time": "s"},
        "athlete": "virtual skater (skatesim.virtual.glide)",
        "notes": (
            "Generated by skatesim.virtual.glide.make_glide_trial: straight glide in skating posture, "
            "exact closed-form solution of m dv/dt = -(k1 v^2 + mu m g) (Schwab et al. appendix 8.5) "
            f"with m = {mass:g} kg, k1 = {k1:g} kg/m, mu = {mu:g}, g = {g:g} m/s^2, v0 = {v0:g} m/s; "
            f"white Gaussian position noise SD {noise_position:g} m on body_x and body_y, seed {seed}."
        ),
        "truth": {"k1": float(k1), "mu": float(mu), "mass": float(mass), "g": float(g), "v0": float(v0)},
    }
    trial = Trial(t, {"body_x": body_x, "body_y": body_y}, metadata=meta, name=name)
    truth = {
        "k1": float(k1), "mu": float(mu), "mass": float(mass), "g": float(g), "v0": float(v0),
        "t_stop": float(t_stop), "v_end": float(v[-1]), "v_mean": float(np.mean(v)),
        "v_rms": float(np.sqrt(np.mean(v**2))),
        "beta_true": true_beta(v, k1=k1, mu=mu, mass=mass, g=g),
        "beta_true_rms": true_beta(v, k1=k1, mu=mu, mass=mass, g=g, speed="rms"),
        "time": t, "speed": v, "position": x,
    }
    return trial, truth
