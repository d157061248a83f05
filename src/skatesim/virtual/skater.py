"""Virtual speed skater: physically consistent trials from a leg-extension pattern.

A pattern is one left stroke followed by the mirrored right stroke, period
``T`` (a stroke pair). The left skate is active on ``[0, T/2)``, the right on
``[T/2, T)``; the right skate repeats the left one half a period later with
the steer angle mirrored (``psi_r(t) = -psi_l(t - T/2)``). Each coordinate is
a smooth periodic function (a Fourier series with ``PATTERN_HARMONICS``
harmonics of ``1/T``) built from a few shape parameters:

* ``v`` (outward extension) rises from ``v_touch`` at touch-down to
  ``v_lift`` at lift-off with an extension velocity that is still growing at
  lift-off (``push_power`` > 1 makes the extension accelerate), then the leg
  is retracted during the swing;
* ``u`` (skate behind the body) goes from ``u_touch`` (skate in front) to
  ``u_lift`` during the push;
* ``psi`` (outward steer) grows from ``steer_touch`` to ``steer_lift``.

:func:`steady_pattern` finds, by shooting, the initial body velocity and the
steer gain for which a stroke maps onto the mirrored next stroke
(``vx(T/2) = vx(0)``, ``vy(T/2) = -vy(0)``) at a target mean speed: a
periodic steady state. :func:`make_trial` then integrates several strokes
with a fine RK4 step and samples positions, steer, lean, contact flags and
measured forces, with measurement noise at stated levels.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np
from scipy.optimize import least_squares

from ..errors import SkatesimError
from ..kinematics.contact import SwitchSchedule
from ..kinematics.leg_extension import ExtensionJets
from ..models.three_mass_2d import ThreeMassInputs, ThreeMassParams, _param_tuple, layout_of, simulate
from ..signals.fourier import FourierSeries, PiecewiseSeries
from ..trial import Trial

#: Harmonics of 1/T used to represent a virtual pattern.
PATTERN_HARMONICS = 6

#: The four riders of Schwab et al. Table 1 (mass kg, alpha, k1 N s^2/m^2).
RIDERS = {
    1: {"mass": 66.0, "alpha": 0.604, "k1": 0.160},
    2: {"mass": 80.0, "alpha": 0.682, "k1": 0.153},
    3: {"mass": 77.0, "alpha": 0.607, "k1": 0.112},
    4: {"mass": 84.0, "alpha": 0.686, "k1": 0.299},
}


@dataclass(frozen=True)
class Pattern:
    """Shape of the left stroke (the right one mirrors it half a period later).

    Parameters
    ----------
    period : float
        Stroke-pair period T, s (Houdijk et al. 2000: 1.30-1.36 strokes/s,
        so T = 1.47-1.54 s).
    v_touch, v_lift : float
        Outward leg extension at touch-down and lift-off, m.
    u_touch, u_lift : float
        Backward extension at touch-down (negative: skate in front) and lift-off, m.
    steer_touch, steer_lift : float
        Outward steer at touch-down and lift-off, rad.
    push_power : float
        Exponent of the push profile ``s**p`` (p > 1: extension velocity
        growing toward lift-off), -.
    swing : float
        Fraction of the swing used to retract the leg, -.
    overshoot : float
        Phase (fraction of T) by which the extension peak follows lift-off, -.
    """

    period: float = 1.5
    v_touch: float = 0.08
    v_lift: float = 0.70
    u_touch: float = -0.10
    u_lift: float = 0.10
    steer_touch: float = 0.08
    steer_lift: float = 0.06
    push_power: float = 3.5
    swing: float = 0.6
    overshoot: float = 0.05

    def shapes(self, phase: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Target u, v, steer (m, m, rad) at cycle phases in [0, 1)."""
        phase = np.mod(phase, 1.0)
        # The leg keeps extending a little after lift-off (at phase 0.5) so the
        # extension velocity is still high when the skate leaves the ice; the
        # reversal happens in the air, where it only moves the skate's mass.
        peak = 0.5 + self.overshoot
        push = phase < peak
        s = np.where(push, phase / peak, 0.0)
        rise = s**self.push_power
        # Swing: smooth return (cosine blend) over `swing` of the rest of the cycle.
        w = np.clip((phase - peak) / ((1 - peak) * self.swing), 0.0, 1.0)
        back = np.where(push, 1.0, 0.5 * (1 + np.cos(np.pi * w)))
        level = np.where(push, rise, back)
        v = self.v_touch + (self.v_lift - self.v_touch) * level
        u = self.u_touch + (self.u_lift - self.u_touch) * level
        steer = self.steer_touch + (self.steer_lift - self.steer_touch) * level
        return u, v, steer


def _series(pattern: Pattern) -> dict:
    """Fourier series (period T, no trend) of the left skate's u, v, steer.

    The coefficients are the discrete Fourier coefficients of the shapes
    over one period, so the pattern is exactly periodic (no linear term).
    """
    T = pattern.period
    n = 2000
    t = np.arange(n) * (T / n)
    k = np.arange(1, PATTERN_HARMONICS + 1)
    arg = 2 * np.pi * np.outer(t / T, k)
    out = {}
    for name, y in zip(("u", "v", "steer"), pattern.shapes(t / T)):
        a = 2 * (y @ np.sin(arg)) / n
        b = 2 * (y @ np.cos(arg)) / n
        out[name] = FourierSeries(c0=float(y.mean()), c1=0.0, a=a, b=b, period=T, t_ref=0.0, window=(0.0, T))
    return out


def _shifted(series: FourierSeries, shift: float, sign: float = 1.0) -> FourierSeries:
    """``sign * f(t - shift)`` as a FourierSeries (same period)."""
    return replace(series, t_ref=series.t_ref + shift, c0=sign * series.c0, c1=sign * series.c1,
                   a=sign * series.a, b=sign * series.b)


def pattern_inputs(pattern: Pattern, time: np.ndarray, initial_state, t_first_switch: float = 0.0,
                   ) -> ThreeMassInputs:
    """Model inputs of a pattern on a time grid, left active from ``t_first_switch``.

    ``time`` may start before the first switch (then the right skate is
    active first). Switches every T/2.
    """
    T = pattern.period
    base = _series(pattern)
    left = {k: _shifted(s, t_first_switch) for k, s in base.items()}
    right = {k: _shifted(s, t_first_switch + T / 2, -1.0 if k == "steer" else 1.0) for k, s in base.items()}
    t0, t1 = float(time[0]), float(time[-1])
    k0 = int(np.floor((t0 - t_first_switch) / (T / 2)))
    times = t_first_switch + (T / 2) * np.arange(k0 + 1, k0 + 1 + int(np.ceil((t1 - t0) / (T / 2))) + 2)
    times = times[(times > t0) & (times < t1)]
    first = "l" if (k0 % 2 == 0) else "r"
    sides = [first]
    for _ in times:
        sides.append("r" if sides[-1] == "l" else "l")
    sched = SwitchSchedule(times, tuple(sides), t0, t1, "virtual pattern")
    breaks = sched.breaks
    n = len(sides)

    def piecewise(series):
        return PiecewiseSeries(breaks, tuple([series] * n))

    return ThreeMassInputs(
        time=np.asarray(time, float), schedule=sched,
        legs={side: ExtensionJets(piecewise(d["u"]), piecewise(d["v"]), piecewise(d["steer"]))
              for side, d in (("l", left), ("r", right))},
        initial_state=np.asarray(initial_state, float),
        lean={"l": None, "r": None},
        notes={"source": "virtual pattern", "pattern": pattern},
    )


def _one_stroke(pattern: Pattern, params: ThreeMassParams, vx0: float, vy0: float, step: float):
    T = pattern.period
    n = int(round(T / 2 / step))
    t = np.linspace(0.0, T / 2, n + 1)
    # The stroke starts just after the switch to the left skate at t = 0.
    inputs = pattern_inputs(pattern, t, [0.0, 0.0, vx0, vy0], t_first_switch=0.0)
    res = simulate(inputs, params)
    return res


def steady_pattern(params: ThreeMassParams, pattern: Pattern | None = None, *, speed: float = 8.6,
                   step: float = 0.005) -> tuple[Pattern, np.ndarray]:
    """Shoot for a periodic steady state at a target mean forward speed.

    Unknowns: initial body velocity (vx0, vy0) right after the switch to the
    left skate, and a gain on the push amplitude ``v_lift - v_touch``.
    Conditions: the stroke maps onto the mirrored next one,
    ``vx(T/2) = vx0`` and ``vy(T/2) = -vy0`` (velocity after the switch
    projection at T/2), and the stroke's mean forward speed equals ``speed``.

    Parameters
    ----------
    params : ThreeMassParams
    pattern : Pattern, optional
        Starting shape (default :class:`Pattern`).
    speed : float
        Target mean forward speed, m/s (8.6 m/s = 31 km/h).
    step : float
        RK4 step, s.

    Returns
    -------
    pattern : Pattern
        The pattern with the push gain applied.
    state0 : ndarray, shape (4,)
        Body ``x, y, vx, vy`` at the start of a left stroke (x = y = 0),
        project frame.
    """
    pattern = pattern or Pattern()
    T = pattern.period

    def scaled(gain):
        return replace(pattern, v_lift=pattern.v_touch + gain * (pattern.v_lift - pattern.v_touch))

    def residual(z):
        vx0, vy0, gain = z
        p = scaled(gain)
        res = _one_stroke(p, params, vx0, vy0, step)
        vx_end, vy_end = _post_switch_velocity(p, params, res)
        mean = res.columns["body_x"][-1] / (T / 2)
        return [vx_end - vx0, vy_end + vy0, mean - speed]

    sol = least_squares(residual, x0=[speed, 0.5, 1.0], bounds=([1.0, -3.0, 0.2], [20.0, 3.0, 2.0]),
                        xtol=1e-12, ftol=1e-12, gtol=1e-12)
    if np.max(np.abs(sol.fun)) > 1e-6:
        raise SkatesimError(
            f"no periodic steady state at {speed} m/s for this pattern and skater "
            f"(residual {np.round(sol.fun, 6).tolist()}); try another target speed or pattern"
        )
    vx0, vy0, gain = sol.x
    return scaled(gain), np.array([0.0, 0.0, vx0, vy0])


def _post_switch_velocity(pattern, params, res):
    """Body velocity right after the projection on the right skate at T/2."""
    from ..models import three_mass_equations as eqs
    T = pattern.period
    t = np.array([T / 2])
    inputs = pattern_inputs(pattern, np.array([T / 2 - 1e-9, T / 2 + 1e-9]), [0, 0, 0, 0], 0.0)
    pre = inputs.prescribed(1, t)[:, 0]
    vx, vy = res.columns["body_vx"][-1], -res.columns["body_vy"][-1]
    Df, dp = eqs.constraint_row_function("r", "math")(0.0, 0.0, vx, vy, *pre, *_param_tuple(params))
    c = Df[0] * vx + Df[1] * vy + dp
    k = c / (Df[0] ** 2 + Df[1] ** 2)
    return vx - k * Df[0], -(vy - k * Df[1])


def _height_series(pattern: Pattern, lead: float, height) -> FourierSeries:
    """Body height: a stroke-periodic series, lowest in mid-glide (m)."""
    z0, a1, a2 = height
    T = pattern.period
    a = np.zeros(PATTERN_HARMONICS)
    b = np.zeros(PATTERN_HARMONICS)
    b[1] = a1          # harmonic 2 of the pair period = stroke frequency
    if PATTERN_HARMONICS > 3:
        b[3] = a2
    return FourierSeries(c0=z0, c1=0.0, a=a, b=b, period=T, t_ref=lead, window=(0.0, T))


@dataclass(frozen=True)
class Noise:
    """Measurement noise added to a virtual trial (white, Gaussian, SD).

    Parameters
    ----------
    position : float
        Positions, m.
    steer : float
        Steer angles (when the trial carries them), rad.
    lean : float
        Lean angles, rad (Schwab et al. section 6.1: IMU lean error < 2 deg RMS).
    force : float
        Measured normal and lateral forces, N (van der Kruk et al. 2016:
        instrumented klapskate calibration RMS error 42 N normal).
    """

    position: float = 0.0
    steer: float = 0.0
    lean: float = 0.0
    force: float = 0.0


#: Noise of the bundled example: 5 mm positions, 2 deg lean, 42 N forces.
EXAMPLE_NOISE = Noise(position=0.005, steer=0.0, lean=float(np.radians(2.0)), force=42.0)


def make_trial(params: ThreeMassParams, *, pattern: Pattern | None = None, speed: float = 8.6,
               n_strokes: int = 8, sample_rate: float = 100.0, lead: float = 0.3,
               double_stance: float = 0.08, noise: Noise = Noise(), seed: int = 0,
               include_steer: bool = False, substeps: int = 10, name: str = "virtual-skater",
               height: tuple = (0.95, 0.03, 0.015)):
    """A virtual trial of a skater in periodic steady state on the straight.

    The truth is integrated with RK4 at ``1/(sample_rate*substeps)`` from the
    steady state of :func:`steady_pattern`, then sampled at ``sample_rate``.
    The trial starts ``lead`` seconds before the first left touch-down-switch
    (inside a right stroke) and covers ``n_strokes`` full strokes after it.

    Parameters
    ----------
    params : ThreeMassParams
        The skater (e.g. ``ThreeMassParams(**RIDERS[1])``).
    pattern : Pattern, optional
    speed : float
        Target mean forward speed, m/s.
    n_strokes : int
        Complete strokes after the first switch.
    sample_rate : float
        Hz.
    lead : float
        Time before the first switch, s (< T/2).
    double_stance : float
        The new skate touches the ice this long before the old one lifts
        off (contact flags; the model switches at lift-off), s.
    noise : Noise
    seed : int
        Seed of the noise generator.
    height : (z0, a1, a2)
        Two-mass (3D) skaters only: body height ``z0 + a1 cos(w s) + a2 cos(2 w s)``
        with ``w = 2 pi / (T/2)`` and ``s`` the time since the last switch, m.
    include_steer : bool
        Also write ``skate_*_steer`` columns (otherwise a user's pipeline
        must derive steer from the skate velocity, eq. 31).
    substeps : int
        RK4 steps per sample for the truth.
    name : str

    Returns
    -------
    trial : Trial
        Measured signals: positions, lean, contact flags, normal and lateral
        forces (noisy as requested); metadata with the true parameters.
    truth : ThreeMassResult
        The noise-free model solution at the sample times.
    """
    pattern, state0 = steady_pattern(params, pattern, speed=speed)
    T = pattern.period
    if not 0 < lead < T / 2:
        raise SkatesimError(f"lead must be between 0 and T/2 = {T / 2:g} s, got {lead}")
    dt = 1.0 / sample_rate
    # State `lead` before a left switch = state at T - lead of a cycle from state0.
    n_cycle = int(round(T * sample_rate)) * substeps
    cyc_t = np.linspace(0.0, T, n_cycle + 1)
    cycle = simulate(pattern_inputs(pattern, cyc_t, state0, 0.0), params)
    i0 = int(np.argmin(np.abs(cyc_t - (T - lead))))
    c = cycle.columns
    x0 = [0.0, c["body_y"][i0], c["body_vx"][i0], c["body_vy"][i0]]

    n = int(np.floor((lead + n_strokes * T / 2 + 0.5 * T / 2) * sample_rate)) + 1
    t = np.arange(n) * dt
    inputs = pattern_inputs(pattern, t, x0, t_first_switch=lead)
    three_d = layout_of(params) == "two-mass"
    if three_d:
        from ..models import two_mass_3d
        z = _height_series(pattern, lead, height)
        inputs = replace(inputs, vertical={"z": PiecewiseSeries(inputs.schedule.breaks,
                                                                (z,) * len(inputs.schedule.sides))})
        truth = two_mass_3d.simulate(inputs, params, substeps=substeps)
    else:
        truth = simulate(inputs, params, substeps=substeps)
    cols = truth.columns
    m, g = params.mass, params.g
    rng = np.random.default_rng(seed)

    signals = {}
    names = ("body_x", "body_y", "skate_l_x", "skate_l_y", "skate_r_x", "skate_r_y")
    if three_d:
        names += ("body_z",)
    for name_ in names:
        signals[name_] = cols[name_] + noise.position * rng.standard_normal(n)
    sched = inputs.schedule
    for side in ("l", "r"):
        on = cols["active"] == side
        lateral = cols[f"skate_{side}_force_lateral"]
        vertical = cols[f"skate_{side}_force_vertical"] if three_d else np.full(n, m * g)
        # The blade leans so that the ice force lies in the blade plane.
        lean = np.where(on, np.arctan2(lateral, vertical), 0.0)
        normal = np.where(on, np.hypot(lateral, vertical), 0.0)
        if three_d:
            # The swing skate is lifted (up to 8 cm), the skate on the ice is at z = 0.
            swing = np.clip(np.sin(np.pi * ((t - lead) % (T / 2)) / (T / 2)), 0, None)
            signals[f"skate_{side}_z"] = np.where(on, 0.0, 0.08 * swing) + noise.position * rng.standard_normal(n)
            # The incoming skate takes up to 15 % of the body weight during the
            # double stance (van der Kruk et al.: "the force on the inactive skate is low").
            for t_sw, new_side in zip(sched.times, sched.sides[1:]):
                if new_side == side:
                    ds = (t >= t_sw - double_stance) & (t < t_sw)
                    normal = np.where(ds, 0.15 * m * g * (t - (t_sw - double_stance)) / double_stance, normal)
        if include_steer:
            signals[f"skate_{side}_steer"] = cols[f"skate_{side}_steer"] + noise.steer * rng.standard_normal(n)
        signals[f"skate_{side}_lean"] = lean + noise.lean * rng.standard_normal(n)
        signals[f"skate_{side}_normal"] = normal + noise.force * rng.standard_normal(n)
        signals[f"skate_{side}_lateral"] = noise.force * rng.standard_normal(n)
        # Contact: on the ice while active, and `double_stance` before that.
        contact = on.copy()
        for t_sw, new_side in zip(sched.times, sched.sides[1:]):
            if new_side == side:
                contact |= (t >= t_sw - double_stance) & (t < t_sw)
        signals[f"skate_{side}_contact"] = contact.astype(float)
    metadata = {
        "discipline": "long-track speed skating (straight)",
        "mass": m,
        "sample_rate": sample_rate,
        "frame": "x forward, y left, z up",
        "units": {"position": "m", "angle": "rad", "force": "N", "time": "s"},
        "athlete": "virtual skater (skatesim.virtual)",
        "notes": (
            f"Generated by skatesim.virtual.make_trial: {'two-mass-3d' if three_d else 'three-mass-2d'} "
            f"model, RK4 at "
            f"{dt / substeps:g} s, periodic steady state at {speed:g} m/s, stroke pair period {T:g} s, "
            f"double stance {double_stance:g} s. Noise SD: position {noise.position:g} m, lean "
            f"{noise.lean:g} rad, forces {noise.force:g} N, seed {seed}."
        ),
        "truth": {**asdict(params), "switch_times": [float(x) for x in sched.times]},
    }
    return Trial(t, signals, metadata, name=name), truth
