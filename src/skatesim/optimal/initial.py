"""Initial guesses: from a virtual skater (``steady_pattern``) or a measured trial.

Both give a :class:`~skatesim.optimal.problem.FourierPattern` and the body
velocity of its periodic steady state in the optimiser's own discretisation
(:func:`periodic_velocity`), so ``speed_initial`` is the speed the initial
technique really reaches in the model the optimiser uses.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from ..errors import SkatesimError, TrialTooShortError
from ..models.three_mass_2d import ThreeMassParams, inputs_from, simulate, stroke_pair_period
from ..virtual.skater import Pattern, _series, steady_pattern
from .problem import FourierPattern
from .transcription import stroke_grid, switch_projection

__all__ = ["pattern_from_virtual", "pattern_from_trial", "periodic_velocity", "stroke_speed"]


def pattern_from_virtual(params: ThreeMassParams, pattern: Pattern | None = None, *, speed: float = 8.6,
                         ) -> tuple[FourierPattern, np.ndarray]:
    """The virtual skater's steady pattern (:func:`steady_pattern`) as a FourierPattern.

    Returns
    -------
    pattern : FourierPattern
    velocity : ndarray, shape (2,)
        Body velocity after the switch to the left skate, m/s.
    """
    pat, state0 = steady_pattern(params, pattern, speed=speed)
    s = _series(pat)
    coeffs = {k: np.concatenate([[s[k].c0], s[k].a, s[k].b]) for k in ("u", "v", "steer")}
    return FourierPattern(pat.period, coeffs["u"], coeffs["v"], coeffs["steer"]), state0[2:].copy()


def pattern_from_trial(trial, *, n_harmonics: int = 6, switching: str = "auto",
                       height: bool = False) -> tuple[FourierPattern, np.ndarray]:
    """Fold a trial's leg extensions into one symmetric periodic pattern.

    The raw leg extensions and steer of both legs (``inputs_from(trial).samples``)
    are expressed in the phase since the last switch to the left skate (the
    right leg shifted by half a period, its steer mirrored) and fitted by one
    Fourier series per coordinate with ``n_harmonics`` harmonics of the
    stroke-pair period (twice the median time between switches). With
    ``height=True`` (two-mass-3d) the body height ``body_z`` is folded over
    the phase of each stroke and fitted in harmonics of the stroke time.

    Returns
    -------
    pattern : FourierPattern
    velocity : ndarray, shape (2,)
        A rough guess of the body velocity after a left switch (mean
        measured forward speed, lateral from the measured body velocity).
    """
    inputs = inputs_from(trial, switching=switching)
    sched = inputs.schedule
    T = stroke_pair_period(sched)
    lefts = [t for t, side in zip(sched.times, sched.sides[1:]) if side == "l"]
    if not lefts:
        raise TrialTooShortError("the trial has no switch to the left skate; need at least one stroke pair")
    tL = float(lefts[0])
    t = inputs.time
    H = int(n_harmonics)
    phases, ys = [], {"u": [], "v": [], "steer": []}
    for side, shift, sgn in (("l", 0.0, 1.0), ("r", T / 2, -1.0)):
        u = inputs.samples.get(f"skate_{side}_u_meas")
        if u is None:
            raise SkatesimError("the trial's inputs carry no raw leg extensions to fold into a pattern")
        ok = np.isfinite(u) & np.isfinite(inputs.samples[f"skate_{side}_v_meas"]) & \
            np.isfinite(inputs.samples[f"skate_{side}_steer_meas"])
        phases.append(np.mod(t[ok] - tL - shift, T))
        ys["u"].append(u[ok])
        ys["v"].append(inputs.samples[f"skate_{side}_v_meas"][ok])
        ys["steer"].append(sgn * inputs.samples[f"skate_{side}_steer_meas"][ok])
    ph = np.concatenate(phases)
    if ph.size < 4 * H + 4:
        raise TrialTooShortError(f"only {ph.size} usable samples to fold into a {H}-harmonic pattern")
    w = 2 * np.pi * np.outer(ph, np.arange(1, H + 1)) / T
    A = np.column_stack([np.ones(ph.size), np.sin(w), np.cos(w)])
    coeffs = {k: np.linalg.lstsq(A, np.concatenate(v), rcond=None)[0] for k, v in ys.items()}
    if height:
        z = np.asarray(trial["body_z"], float)
        ok = np.isfinite(z)
        phz = np.mod(np.asarray(trial.time, float)[ok] - tL, T / 2)
        wz = 4 * np.pi * np.outer(phz, np.arange(1, H + 1)) / T
        Az = np.column_stack([np.ones(phz.size), np.sin(wz), np.cos(wz)])
        coeffs["height"] = np.linalg.lstsq(Az, z[ok], rcond=None)[0]
    vx = float(np.nanmean(inputs.measured.get("body_vx", np.array([8.0]))))
    return (FourierPattern(T, coeffs["u"], coeffs["v"], coeffs["steer"], coeffs.get("height")),
            np.array([vx, 0.3]))


def stroke_speed(pattern: FourierPattern, params, velocity, n_steps: int):
    """One left stroke from ``velocity``: mean speed (m/s) and the mirrored post-switch velocity."""
    t = stroke_grid(pattern, n_steps)
    res = simulate(pattern.inputs(t, [0.0, 0.0, velocity[0], velocity[1]]), params)
    c = res.columns
    v_plus, _, _ = switch_projection(pattern, params, [c["body_vx"][-1], c["body_vy"][-1]])
    return float(c["body_x"][-1] / (pattern.period / 2)), np.array([v_plus[0], -v_plus[1]])


def periodic_velocity(pattern: FourierPattern, params, guess, n_steps: int) -> tuple[np.ndarray, float]:
    """Body velocity of the pattern's periodic steady state (shooting on two unknowns).

    Returns
    -------
    velocity : ndarray, shape (2,)
        m/s after the switch to the left skate.
    speed : float
        Mean forward speed, m/s.

    Raises
    ------
    SkatesimError
        If no periodic state is found (the pattern cannot sustain a glide).
    """
    def residual(v):
        return stroke_speed(pattern, params, v, n_steps)[1] - v

    sol = least_squares(residual, np.asarray(guess, float), bounds=([0.5, -5.0], [30.0, 5.0]),
                        xtol=1e-13, ftol=1e-13, gtol=1e-13)
    if np.max(np.abs(sol.fun)) > 1e-7:
        raise SkatesimError(f"the initial pattern has no periodic steady state (residual "
                            f"{np.abs(sol.fun).max():.2g} m/s); start from another trial or pattern")
    return sol.x, stroke_speed(pattern, params, sol.x, n_steps)[0]
