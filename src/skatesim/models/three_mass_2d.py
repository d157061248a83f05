"""The ``three-mass-2d`` speed-skating model (Schwab et al.).

Three point masses in the horizontal plane: upper body ``(1-alpha) m`` and
two skates ``alpha m / 2`` each. The skates move relative to the body by the
prescribed leg extensions ``(u, v)`` and steer angle of each skate; the
active skate may not slip sideways (non-holonomic constraint), which leaves
one degree of freedom. Air drag ``k1 v^2`` is shared by mass fraction, each
share against its own mass's velocity; Coulomb ice friction ``mu m g`` acts
at the active skate along its blade. See ``docs/models/three-mass-2d.md``.

Data flow: :func:`inputs_from` (trial -> :class:`ThreeMassInputs`, all
pre-processing), :func:`simulate` (pure dynamics -> :class:`ThreeMassResult`),
then :func:`compare` (result vs the trial's measured signals).

Frames. The public API is in the project frame (x forward, y left, z up;
steer = heading from +x, counter-clockwise). The equations are generated in
the paper's frame (:mod:`skatesim.models.three_mass_equations`), converted
by :func:`to_paper_frame` / :func:`from_paper_frame`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import pandas as pd

from ..errors import ParameterError, SkatesimError
from ..kinematics.contact import SwitchSchedule, detect_switches
from ..parameters import param, parameter_info, resolve, validate_fields
from ..kinematics.leg_extension import RelativeJets, leg_extension, steer_from_velocity
from ..kinematics.plausibility import check_forward_speed
from ..signals.fourier import PiecewiseSeries, fit_piecewise, fit_polynomial_piecewise
from . import three_mass_equations as eqs
from .base import Comparison, ModelBase, ModelResult

NAME = "three-mass-2d"

#: Trial signals the model needs (positions in the project frame, m).
REQUIRED_SIGNALS = ("body_x", "body_y", "skate_l_x", "skate_l_y", "skate_r_x", "skate_r_y")

SIDES = ("l", "r")


# --------------------------------------------------------------------------- parameters
@dataclass(frozen=True)
class ThreeMassParams:
    """Physical parameters of the three-mass model (Schwab, Fintelman & den Braver, Table 1).

    Parameters
    ----------
    mass : float
        Total mass m of the skater, kg (measured; Table 1: 66, 80, 77,
        84 kg). No default: it must come from the trial's metadata or the user.
    alpha : float
        Mass distribution coefficient, -: body ``(1-alpha) m``, each skate
        ``alpha m / 2`` (section 3.4). Default 0.604 (Table 1, rider 1).
    k1 : float
        Air drag coefficient ``1/2 rho C_d A``, N s^2/m^2 (eq. 10).
        Default 0.160 (Table 1, rider 1).
    mu : float
        Coulomb ice friction coefficient, - (eq. 9). The paper prints no
        value; default 0.005 from its 80/20 air/ice split (section 3.5)
        evaluated for rider 1 (66 kg, k1 = 0.160) at 32 km/h:
        0.25 k1 v^2 / (m g) = 0.0049.
    g : float
        Gravitational acceleration, m/s^2. Default 9.81 (Table 1).

    References
    ----------
    .. [schwab] Schwab, Fintelman & den Braver, Speed skating modeling (:mod:`skatesim.references`).
    """

    #: Mass layout of the generated equations (:func:`three_mass_equations.masses_and_drag`).
    layout: ClassVar[str] = "three-mass"
    #: Name of the mass-distribution coefficient in the generated functions' argument list.
    mass_coefficient_name: ClassVar[str] = "alpha"

    mass: float = param(None, "kg", (20.0, 250.0), "required: trial metadata 'mass' or --set mass=...",
                        fit=(30.0, 150.0), doc="total mass of the skater")
    alpha: float = param(0.604, "-", (0.0, 1.0), "default: Schwab et al. Table 1, rider 1", fit=(0.0, 1.0),
                         doc="mass fraction of the two skates")
    k1: float = param(0.160, "N s^2/m^2", (0.0, 2.0), "default: Schwab et al. Table 1, rider 1",
                      fit=(0.1, 0.3), doc="air drag coefficient 1/2 rho C_d A")
    mu: float = param(0.005, "-", (0.0, 0.2),
                      "default: Schwab et al. section 3.5 80/20 air/ice split, rider 1 at 32 km/h (0.0049)",
                      fit=(0.0, 0.05), doc="Coulomb ice friction coefficient")
    g: float = param(9.81, "m/s^2", (9.7, 9.9), "default: Schwab et al. Table 1", fit=(9.7, 9.9),
                     doc="gravitational acceleration")

    def __post_init__(self) -> None:
        validate_fields(self)

    @property
    def mass_coefficient(self) -> float:
        """The layout's mass-distribution coefficient (alpha here), -."""
        return getattr(self, self.mass_coefficient_name)


#: Unit, default, physical range, fit bounds and source of every parameter (from the fields).
PARAMETER_INFO = parameter_info(ThreeMassParams)


def _field(name: str, **changes):
    """A field of :class:`ThreeMassParams` declared again for a related model (same meaning)."""
    i = {**PARAMETER_INFO[name], **changes}
    return param(i["default"], i["unit"], i["range"], i["source"], fit=i["fit_bounds"], doc=i["doc"])


def resolve_params(overrides=None, metadata=None) -> tuple[ThreeMassParams, dict]:
    """Parameters from user overrides, then trial metadata (mass), then defaults.

    Parameters
    ----------
    overrides : dict, optional
        ``{name: value}`` given by the user (``--set``); unknown names raise.
    metadata : dict, optional
        Trial metadata; its ``mass`` (kg) is used when not overridden.

    Returns
    -------
    params : ThreeMassParams
    info : dict
        ``{name: {"value", "unit", "source"}}`` for the summary.
    """
    return resolve(ThreeMassParams, None, NAME, overrides, metadata)


# --------------------------------------------------------------------------- frames
def to_paper_frame(y, steer_l, steer_r):
    """Project-frame lateral coordinate and steer angles -> Schwab et al.'s frame.

    The paper's y axis points to the skater's right and both its steer angles
    are positive outward: ``y_p = -y``, ``theta_LS = psi_l``,
    ``theta_RS = -psi_r``. x, u and v are the same in both frames.
    """
    return -np.asarray(y, float), np.asarray(steer_l, float), -np.asarray(steer_r, float)


def from_paper_frame(y_p, theta_l, theta_r):
    """Inverse of :func:`to_paper_frame`."""
    return -np.asarray(y_p, float), np.asarray(theta_l, float), -np.asarray(theta_r, float)


# --------------------------------------------------------------------------- inputs
@dataclass(frozen=True)
class ThreeMassInputs:
    """Everything :func:`simulate` needs, pre-processed once per trial.

    Attributes
    ----------
    time : ndarray, shape (N,)
        Output (sample) times, s.
    schedule : SwitchSchedule
        Active skate per segment; ``schedule.breaks`` are the breaks of
        every input series.
    legs : dict of {'l', 'r'} -> ExtensionJets or RelativeJets
        Leg extensions (m) and steer angles (rad), project frame, with
        analytic first and second derivatives; piece ``k`` is valid on
        segment ``k`` of the schedule.
    initial_state : ndarray, shape (4,)
        Body ``x, y, vx, vy`` at ``time[0]`` (m, m/s), project frame; the
        velocity is projected on the first active skate's constraint.
    lean : dict of side -> ndarray (N,) or None
        Lean angles (rad, positive medial) for the local normal force.
    measured : dict of name -> ndarray (N,)
        Measured counterparts of the outputs for comparison (body position
        samples, fitted body velocity and acceleration, measured forces).
    samples : dict of name -> ndarray (N,)
        Raw (unparametrised) u, v, steer per side, for figures.
    notes : dict
        How the inputs were made (steer source, fit settings, fit quality).
    vertical : dict
        Models with vertical motion: ``{"z": PiecewiseSeries}`` of the body
        height (m), empty for the planar model.
    """

    time: np.ndarray
    schedule: SwitchSchedule
    legs: dict
    initial_state: np.ndarray
    lean: dict = field(default_factory=dict)
    measured: dict = field(default_factory=dict)
    samples: dict = field(default_factory=dict)
    notes: dict = field(default_factory=dict)
    vertical: dict = field(default_factory=dict)

    def prescribed(self, segment: int, times) -> np.ndarray:
        """Prescribed coordinates of one segment at ``times``, paper frame.

        Returns
        -------
        ndarray, shape (18, n)
            Rows in :data:`three_mass_equations.ARGUMENTS` order 5..22:
            ``uL vL thL uR vR thR``, then first, then second derivatives.
        """
        times = np.asarray(times, float)
        jl = self.legs["l"].jets(segment, times)
        jr = self.legs["r"].jets(segment, times)
        jr[:, 2] *= -1.0          # paper frame: theta_RS = -psi_r
        return np.concatenate([jl, jr], axis=1).reshape(18, times.size)

    def prescribed_at_samples(self) -> np.ndarray:
        """Prescribed coordinates at the sample times (piece by active segment), (18, N)."""
        idx = np.searchsorted(self.schedule.times, self.time, side="right")
        out = np.empty((18, self.time.size))
        for k in range(len(self.schedule.sides)):
            sel = idx == k
            if sel.any():
                out[:, sel] = self.prescribed(k, self.time[sel])
        return out


def stroke_pair_period(schedule: SwitchSchedule) -> float:
    """Stroke-pair period T (s): twice the median time between switches."""
    if schedule.n_switches < 2:
        raise SkatesimError("need at least 2 switches to estimate the stroke period")
    return 2.0 * float(np.median(np.diff(schedule.times)))


def select_harmonics(t, y, breaks, *, margin, period, min_window, candidates=range(5, 13)):
    """Piecewise eq. 16 fit with the number of harmonics chosen per piece by BIC.

    The Bayesian information criterion ``n ln(RSS/n) + p ln n`` with
    ``p = 2K + 2`` coefficients balances residual against the number of
    coefficients: on noise-free data it takes the richest basis that stays
    well determined, on noisy data it stops where extra harmonics only fit
    noise (whose second derivative the model would turn into force).
    Candidates whose basis is rank deficient are skipped.
    """
    fits = {}
    for K in candidates:
        try:
            fits[K] = fit_piecewise(t, y, breaks, margin=margin, period=period, n_harmonics=K,
                                    min_window=min_window)
        except SkatesimError:
            continue
    if not fits:
        raise SkatesimError("no number of harmonics in 5..12 gives a well-determined fit; "
                            "the segments between skate switches are too short for the sample rate")
    pieces = []
    for i in range(len(breaks) - 1):
        best, best_score = None, np.inf
        for K, f in fits.items():
            piece = f.pieces[i]
            w0, w1 = piece.window
            n = np.count_nonzero((t >= w0) & (t <= w1))
            p = 2 * K + 2
            if n <= p + 2:
                continue
            score = n * np.log(max(piece.rms, 1e-300) ** 2) + p * np.log(n)
            if score < best_score * (1 - 1e-9):
                best, best_score = piece, score
        pieces.append(best if best is not None else next(iter(fits.values())).pieces[i])
    return PiecewiseSeries(np.asarray(breaks, float), tuple(pieces))


def fit_across_switches(t, y, breaks, *, period, min_window, margin=0.25, n_harmonics="auto"):
    """Eq. 16 stroke by stroke for a signal that is smooth across switches.

    Relative skate motion, steer and body height are smooth across the
    switches, so each stroke is fitted on a window extended by ``margin``
    (section 4.1) and at least ``min_window`` long. (Absolute horizontal
    positions have a kink at every switch, the velocity projection; they
    are fitted per segment with polynomials instead.)
    """
    y = np.asarray(y, float)
    if n_harmonics != "auto":
        return fit_piecewise(t, y, breaks, margin=margin, period=period, n_harmonics=int(n_harmonics),
                             min_window=min_window)
    return select_harmonics(t, y, breaks, margin=margin, period=period, min_window=min_window)


#: Edge segments with fewer samples than this are merged into their neighbour.
MIN_EDGE_SAMPLES = 5


def _merge_tiny_edges(schedule: SwitchSchedule, t: np.ndarray) -> SwitchSchedule:
    """Drop a switch that leaves fewer than MIN_EDGE_SAMPLES at a trial edge.

    A trial that starts (or ends) a few samples from a switch holds too
    little of that partial stroke to estimate its blade heading; those
    samples are given to the neighbouring stroke instead (the projection on
    the new skate then happens at the first sample), which costs far less
    accuracy than a heading guessed from two or three samples.
    """
    times, sides = list(schedule.times), list(schedule.sides)
    unc = None if schedule.uncertainty is None else list(schedule.uncertainty)
    if len(times) > 2 and np.count_nonzero(t < times[0]) < MIN_EDGE_SAMPLES:
        times, sides = times[1:], sides[1:]
        unc = None if unc is None else unc[1:]
    if len(times) > 2 and np.count_nonzero(t >= times[-1]) < MIN_EDGE_SAMPLES:
        times, sides = times[:-1], sides[:-1]
        unc = None if unc is None else unc[:-1]
    if len(times) == schedule.n_switches:
        return schedule
    return SwitchSchedule(np.array(times), tuple(sides), schedule.t_start, schedule.t_end,
                          schedule.method + f" (edge segments under {MIN_EDGE_SAMPLES} samples merged)",
                          uncertainty=unc, refinement=schedule.refinement)


def _heading_at_switch_samples(t, heading, breaks, fx, fy, steer_fit, *, min_window):
    """Refit the steer piece of a segment that ends exactly on a sample.

    A sample lying on a switch belongs to both neighbouring fit windows, but
    the piecewise velocity there is the NEW segment's (after the velocity
    jump), whose direction is not the old skate's blade. Left in, that one
    sample bends the end of the old skate's steer fit, which shows as a
    speed error of several cm/s per such switch; the old segment's piece is
    refitted with the heading of its own velocity piece at that sample.
    """
    pieces = list(steer_fit.pieces)
    changed = False
    for k in range(len(breaks) - 2):
        b = breaks[k + 1]
        i = int(np.searchsorted(t, b))
        if i < t.size and abs(t[i] - b) <= 1e-9 * max(1.0, abs(b)):
            y = heading.copy()
            own = float(np.arctan2(fy.pieces[k](t[i:i + 1], 1)[0], fx.pieces[k](t[i:i + 1], 1)[0]))
            # Same branch as the unwrapped heading before it.
            ref = heading[i - 1] if i > 0 else heading[i]
            y[i] = own + 2 * np.pi * np.round((ref - own) / (2 * np.pi))
            refit = fit_polynomial_piecewise(t, y, breaks, degrees=range(1, 5), min_window=min_window)
            pieces[k] = refit.pieces[k]
            changed = True
    return PiecewiseSeries(steer_fit.breaks, tuple(pieces)) if changed else steer_fit


def _heading_beyond_noise(t, heading, steer_fit, fx, fy):
    """Per segment: does the smoothed heading leave out more than noise?

    The low-degree smoothing of the heading (degrees 1..4) is there to keep
    position noise out of the steer rate. It also bends a heading with more
    structure than a quartic by up to 0.3 mrad in a 0.75 s stroke, which
    costs 2 mm/s of forward speed over six strokes. When the positions
    leave no noise to smooth, that bias is all the smoothing adds, and the
    tangent of the segment's own fitted skate path (the blade direction of a
    skate that does not slip) is used instead.

    The test: the heading scatter that the position-fit residual ``sigma``
    explains is about ``sigma / (|v| dt sqrt(n))`` rad (velocity noise of a
    fit over n samples, as an angle at speed |v|); a smoothing residual
    several times larger is structure, not noise.

    Returns
    -------
    list of bool
        One per piece of ``steer_fit``; True: use the path tangent.
    """
    dt = float(np.median(np.diff(t)))
    out = []
    for k, piece in enumerate(steer_fit.pieces):
        w0, w1 = piece.window
        sel = (t >= w0) & (t <= w1)
        n = int(np.count_nonzero(sel))
        px, py = fx.pieces[k], fy.pieces[k]
        if n < 10:
            out.append(False)
            continue
        ts = t[sel]
        speed = float(np.median(np.hypot(px(ts, 1), py(ts, 1))))
        sigma = max(px.rms, py.rms)
        resid = float(np.sqrt(np.mean((heading[sel] - piece(ts)) ** 2)))
        if not (np.isfinite(resid) and np.isfinite(sigma)) or speed <= 0:
            out.append(False)
            continue
        out.append(resid > 5.0 * sigma / (speed * dt * np.sqrt(n)))
    return out


def inputs_from(trial, *, switching: str = "auto", margin: float = 0.25, period="pair",
                n_harmonics="auto", refine_switches: str = "kink") -> ThreeMassInputs:
    """Pre-process a trial into model inputs (section 4.1 and appendix 8.7).

    Steps: find the active skate per segment (``switching``, see
    :func:`skatesim.kinematics.contact.detect_switches`); fit the skate
    positions relative to the body (x and y) with eq. 16 stroke by stroke on
    windows extended by ``margin`` (fraction of the stroke) and cut back;
    steer angles from the ``skate_*_steer`` columns (eq. 16 fit) if present,
    else from the direction of the skate velocity (eq. 31) of per-segment
    polynomial fits of the absolute skate positions, smoothed per segment
    (or, on a segment whose positions leave no noise to smooth, the exact
    tangent of that segment's fitted skate path, :func:`_heading_beyond_noise`);
    the leg extensions u, v and their derivatives then follow analytically
    from the relative position and the steer (eq. 30 inverted,
    :class:`skatesim.kinematics.leg_extension.RelativeJets`). Absolute body
    positions are fitted per segment with polynomials for the measured
    velocity and acceleration (their velocity jumps at every switch).

    Parameters
    ----------
    trial : skatesim.trial.Trial
        Needs :data:`REQUIRED_SIGNALS`; optional ``skate_*_steer``,
        ``skate_*_lean``, ``skate_*_contact``, ``skate_*_normal``.
    switching : str
        Switch method for :func:`detect_switches`.
    refine_switches : {"kink", "none"}, default "kink"
        ``"kink"``: every switch instant is then estimated to a fraction of
        a sample from the common kink of the measured horizontal positions
        (:mod:`skatesim.kinematics.switch_refine`), with its uncertainty in
        ``schedule.uncertainty``; ``"none"``: the per-sample rule of the
        switch method (half a sample resolution).
    margin : float
        Fit-window extension on each side, fraction of the stroke.
    period : "pair", "window", "piece" or float
        Fundamental period T of eq. 16. Default ``"pair"``: the stroke-pair
        period estimated from the switches (every signal of a steady
        skater repeats after one left and one right stroke), so the
        harmonics match the motion. Windows are at least one pair period
        long (partial strokes at the trial ends are fitted on a window
        grown into the data).
    n_harmonics : int or "auto"
        Harmonics of eq. 16 (5 in the paper). ``"auto"`` (default) chooses
        5..12 per piece by the Bayesian information criterion
        (:func:`select_harmonics`): a pattern sharper than 5 harmonics of
        the stroke-pair period otherwise biases the forces by tens of
        percent (see ``docs/models/three-mass-2d.md``).

    Returns
    -------
    ThreeMassInputs
    """
    trial.require(*REQUIRED_SIGNALS, model=NAME)
    t = np.asarray(trial.time, float)
    check_forward_speed(t, trial["body_x"], trial["body_y"], what=f"model {NAME!r} on {trial.name!r}")
    detected = detect_switches(trial, switching, refine=refine_switches)
    schedule = _merge_tiny_edges(detected, t)
    breaks = schedule.breaks
    T_pair = stroke_pair_period(schedule)
    T_fit = T_pair if period == "pair" else period

    def fit(y):
        return fit_across_switches(t, y, breaks, period=T_fit, min_window=T_pair, margin=margin,
                                   n_harmonics=n_harmonics)

    def fit_absolute(y, degrees=range(3, 16)):
        # Fitted on the detected segments, so that a merged tiny edge segment
        # (whose kink is real) does not bend the fit of its neighbour; the
        # neighbour's piece then also serves the merged samples.
        full = fit_polynomial_piecewise(t, np.asarray(y, float), detected.breaks, degrees=degrees,
                                        min_window=min_absolute_window, short_piece=40)
        first = int(np.searchsorted(detected.times, schedule.times[0]))
        pieces = full.pieces[first:first + len(schedule.sides)]
        return PiecewiseSeries(breaks, pieces)

    # Absolute-position windows never cross a switch (kink).
    min_absolute_window = 0.0
    body_fit = {c: fit_absolute(trial[f"body_{c}"]) for c in ("x", "y")}
    legs, samples, steer_source, quality = {}, {}, {}, {}
    bx, by = (np.asarray(trial[f"body_{c}"], float) for c in ("x", "y"))
    for side in SIDES:
        sx, sy = (np.asarray(trial[f"skate_{side}_{c}"], float) for c in ("x", "y"))
        rel_x, rel_y = fit(sx - bx), fit(sy - by)
        steer_fit = None
        if f"skate_{side}_steer" in trial:
            steer_fit = fit(trial[f"skate_{side}_steer"])
            steer_source[side] = f"column skate_{side}_steer (eq. 16 fit)"
        else:
            # Eq. 31 on the skate path fitted segment by segment (the skate
            # velocity jumps at switches); the heading samples are then
            # smoothed with a low-degree polynomial per segment, since the
            # model needs the steer rate and its derivative as well.
            # Degrees 3..9 here (1..9 on short edge pieces): higher degrees follow
            # the noise into the heading, lower ones bias it (docs/validation.md).
            fx, fy = fit_absolute(sx, range(3, 10)), fit_absolute(sy, range(3, 10))
            heading = steer_from_velocity(fx(t, 1), fy(t, 1))
            steer_fit = fit_polynomial_piecewise(t, heading, breaks, degrees=range(1, 5),
                                                 min_window=min_absolute_window)
            steer_fit = _heading_at_switch_samples(t, heading, breaks, fx, fy, steer_fit,
                                                   min_window=min_absolute_window)
            # Where the positions hold no noise to smooth, the tangent of a
            # skate path fitted with the body's degrees (3..15) replaces the
            # smoothed heading (see _heading_beyond_noise).
            px, py = fit_absolute(sx), fit_absolute(sy)
            tangent = _heading_beyond_noise(t, heading, steer_fit, px, py)
            legs[side] = RelativeJets(side, rel_x, rel_y, body_fit["x"], body_fit["y"], steer_fit,
                                      skate_path=(px, py), tangent=tangent)
            steer_source[side] = ("direction of the fitted skate velocity (eq. 31), per-stroke polynomial"
                                  + (f"; path tangent on {sum(tangent)} of {len(tangent)} segments"
                                     if any(tangent) else ""))
        if side not in legs:
            legs[side] = RelativeJets(side, rel_x, rel_y, body_fit["x"], body_fit["y"], steer_fit)
        # Raw samples of u, v, steer for the figures (steer from the fits).
        idx = np.searchsorted(schedule.times, t, side="right")
        psi = np.empty_like(t)
        for k in range(len(schedule.sides)):
            sel = idx == k
            if sel.any():
                psi[sel] = legs[side].steer_jets(k, t[sel])[0]
        if f"skate_{side}_steer" in trial:
            psi = np.asarray(trial[f"skate_{side}_steer"], float)
        uu, vv = leg_extension(bx, by, sx, sy, psi, side)
        samples[f"skate_{side}_u_meas"], samples[f"skate_{side}_v_meas"], samples[f"skate_{side}_steer_meas"] = uu, vv, psi
        for q, series in (("rel_x", rel_x), ("rel_y", rel_y), ("steer", steer_fit)):
            if series is not None:
                quality[f"skate_{side}_{q}"] = {"rms": float(max(p.rms for p in series.pieces)),
                                                "r_min": float(min(p.r for p in series.pieces))}

    measured = {
        "body_x": np.asarray(trial["body_x"], float),
        "body_y": np.asarray(trial["body_y"], float),
        "body_vx": body_fit["x"](t, 1), "body_vy": body_fit["y"](t, 1),
        "body_ax": body_fit["x"](t, 2), "body_ay": body_fit["y"](t, 2),
    }
    for side in SIDES:
        for kind in ("normal", "lateral"):
            name = f"skate_{side}_{kind}"
            if name in trial:
                measured[name] = np.asarray(trial[name], float)
        for c in ("x", "y"):
            measured[f"skate_{side}_{c}"] = np.asarray(trial[f"skate_{side}_{c}"], float)
    lean = {side: (np.asarray(trial[f"skate_{side}_lean"], float)
                   if f"skate_{side}_lean" in trial else None) for side in SIDES}
    x0 = np.array([body_fit["x"](t[0]), body_fit["y"](t[0]), body_fit["x"](t[0], 1), body_fit["y"](t[0], 1)],
                  dtype=float).reshape(4)
    for name, series in (("body_x", body_fit["x"]), ("body_y", body_fit["y"])):
        quality[name] = {"rms": float(max(p.rms for p in series.pieces)),
                         "r_min": float(min(p.r for p in series.pieces))}
    notes = {"steer_source": steer_source, "margin": margin, "period": period,
             "period_s": float(T_fit) if not isinstance(T_fit, str) else T_fit, "stroke_pair_period": T_pair,
             "n_harmonics": n_harmonics, "switching": schedule.method, "refine_switches": schedule.refinement,
             "fit_quality": quality}
    return ThreeMassInputs(time=t, schedule=schedule, legs=legs, initial_state=x0,
                           lean=lean, measured=measured, samples=samples, notes=notes)


# --------------------------------------------------------------------------- result
@dataclass(frozen=True, kw_only=True, eq=False, repr=False)
class ThreeMassResult(ModelResult):
    """Output of :func:`simulate`.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times, s.
    columns : dict of name -> ndarray (N,)
        The ``results.csv`` columns (project frame, SI), see :data:`RESULT_COLUMNS`.
    table : pandas.DataFrame
        ``time`` and the columns in :data:`RESULT_COLUMNS` order, with units in ``attrs["units"]``.
    energy : dict
        Work of the legs, air drag, ice friction, switch losses, change of
        kinetic energy and the balance residual, J.
    strokes : list of dict
        Per segment: side, start, end, duration, leg work, average (eq. 28)
        and peak leg power, mean forward speed.
    diagnostics : dict
        Step, steps taken, constraint residuals before/after projection.
    success : bool
    message : str
    """

    columns: dict
    strokes: list = field(default_factory=list)

    def _table(self) -> pd.DataFrame:
        data = {"time": self.t}
        data.update({k: self.columns[k] for k in RESULT_COLUMNS if k in self.columns})
        data.update({k: v for k, v in self.columns.items() if k not in data})
        return pd.DataFrame(data)


#: Column order of results.csv (after ``time``); more columns follow.
RESULT_COLUMNS = (
    "body_x", "body_y", "body_vx", "body_vy", "body_ax", "body_ay",
    "skate_l_x", "skate_l_y", "skate_r_x", "skate_r_y",
    "skate_l_force_lateral", "skate_r_force_lateral", "skate_l_normal", "skate_r_normal",
    "skate_l_leg_power", "skate_r_leg_power", "active",
    "skate_l_vx", "skate_l_vy", "skate_r_vx", "skate_r_vy",
    "skate_l_ax", "skate_l_ay", "skate_r_ax", "skate_r_ay",
    "skate_l_steer", "skate_r_steer", "skate_l_u", "skate_l_v", "skate_r_u", "skate_r_v",
    "skate_l_force_friction", "skate_r_force_friction", "kinetic_energy",
)


def _param_tuple(p):
    """Parameters in generated-function order; the mass coefficient is the layout's (alpha or eta)."""
    return (p.mass, p.mass_coefficient, p.k1, p.mu, p.g)


def layout_of(params) -> str:
    """Mass layout of a parameter set (a property of its class): ``three-mass`` or ``two-mass``."""
    return type(params).layout


def fit_initial_state(inputs: ThreeMassInputs, params: ThreeMassParams, *, window: float | None = None,
                      substeps: int = 1) -> np.ndarray:
    """Initial body state that makes the model follow the measured start of the trial.

    The position at ``time[0]`` and the velocity across the first skate's
    blade are fixed by the data and the no-slip constraint; the one free
    quantity, the speed along the blade, is found by least squares between
    the simulated and measured body positions over ``window`` seconds
    (default: up to the end of the first complete stroke). This uses every
    sample of the first stroke instead of the fitted velocity at the first
    sample, where any parametrisation is least accurate (section 4.1).

    Returns
    -------
    ndarray, shape (4,)
        ``x, y, vx, vy`` at ``time[0]``, m and m/s, project frame.
    """
    from dataclasses import replace
    from scipy.optimize import least_squares

    t = inputs.time
    if window is None:
        times = inputs.schedule.times
        t_end = times[1] if times.size > 1 else t[-1]
    else:
        t_end = t[0] + window
    m = max(int(np.searchsorted(t, t_end, side="right")), 3)
    mx, my = inputs.measured["body_x"][:m], inputs.measured["body_y"][:m]
    x0 = np.asarray(inputs.initial_state, float).copy()
    # Blade frame of the first active skate at t0 (paper frame -> project frame).
    pre = inputs.prescribed(0, t[:1])[:, 0]
    side = inputs.schedule.sides[0]
    Df, dp = eqs.constraint_row_function(side, "math")(x0[0], -x0[1], x0[2], -x0[3], *pre, *_param_tuple(params))
    n_p = np.array(Df) / np.hypot(*Df)
    t_p = np.array([n_p[1], -n_p[0]]) * np.sign(n_p[1] or 1.0)  # forward along the blade
    v_perp = -n_p * dp / np.hypot(*Df)
    short = replace(inputs, time=t[:m], lean={s: None for s in SIDES}, measured={})

    def state(speed):
        v = v_perp + speed * t_p
        return np.array([x0[0], x0[1], v[0], -v[1]])

    def residual(z):
        res = simulate(replace(short, initial_state=state(z[0])), params, substeps=substeps)
        ex = res.columns["body_x"] - mx
        ey = res.columns["body_y"] - my
        # Offsets of the start position are free too (solved in closed form).
        return np.concatenate([ex - ex.mean(), ey - ey.mean()])

    speed0 = float(np.dot(t_p, [x0[2], -x0[3]]))
    sol = least_squares(residual, [speed0], x_scale=[1.0], xtol=1e-10, ftol=1e-12)
    final = simulate(replace(short, initial_state=state(sol.x[0])), params, substeps=substeps)
    out = state(sol.x[0])
    out[0] -= float(np.mean(final.columns["body_x"] - mx))
    out[1] -= float(np.mean(final.columns["body_y"] - my))
    return out


def initial_state(inputs: ThreeMassInputs, params: ThreeMassParams, *, substeps: int = 1) -> ThreeMassInputs:
    """``inputs`` with the initial state of :func:`fit_initial_state` (unchanged without measured positions).

    This is the explicit step that :func:`skatesim.analyze` and the parameter
    fit take before :func:`simulate`, which itself integrates from
    ``inputs.initial_state`` as given.
    """
    from dataclasses import replace
    if "body_x" not in inputs.measured:
        return inputs
    return replace(inputs, initial_state=fit_initial_state(inputs, params, substeps=substeps))


def simulate(inputs: ThreeMassInputs, params: ThreeMassParams, *, substeps: int = 1) -> ThreeMassResult:
    """Integrate the model with fixed-step RK4 and velocity projection.

    The step is the sample interval divided by ``substeps`` (section 4.2:
    the paper uses the sample time, 0.01 s); a step that contains a skate
    switch is split at the switch. After every step the body velocity is
    projected on the active skate's no-slip constraint (appendix 8.2: the
    minimum-norm change of the generalised velocities, one linear step
    since the constraint is linear in the velocities), and at every switch
    on the new skate's constraint. The work of legs, air and ice are
    integrated alongside the state with the same RK4 steps.

    Parameters
    ----------
    inputs : ThreeMassInputs
    params : ThreeMassParams
    substeps : int, default 1
        RK4 steps per sample interval.

    The integration starts from ``inputs.initial_state`` as given (pure
    dynamics); :func:`initial_state` fits it to the measurement first.

    Returns
    -------
    ThreeMassResult
    """
    substeps = int(substeps)
    if substeps < 1:
        raise ParameterError(f"substeps must be a positive integer, got {substeps}")
    t_s = inputs.time
    n = t_s.size
    pt = _param_tuple(params)
    sched = inputs.schedule
    x_init = inputs.initial_state
    segments = [(max(a, t_s[0]), min(b, t_s[-1]), s) for a, b, s in sched.segments()]
    segments = [seg for k, seg in enumerate(segments) if k == 0 or seg[0] < t_s[-1]]
    # Fine grid: every sample interval split into `substeps` equal steps.
    frac = np.arange(substeps) / substeps
    fine = (t_s[:-1, None] + np.diff(t_s)[:, None] * frac[None, :]).reshape(-1)
    fine = np.append(fine, t_s[-1])
    sample_of_fine = np.full(fine.size, -1)
    sample_of_fine[::substeps] = np.arange(n)

    layout = layout_of(params)
    rhs = {s: eqs.rhs_function(s, "math", layout) for s in SIDES}
    projections = {s: eqs.projection_function(s, "math", layout) for s in SIDES}
    kinetic_of = {s: eqs.kinetic_energy_function("math", layout, s) for s in SIDES}
    prev_side = None

    x, y_p = float(x_init[0]), -float(x_init[1])
    vx, vy = float(x_init[2]), -float(x_init[3])
    W = [0.0, 0.0, 0.0, 0.0]           # leg l, leg r, air, ice (J)
    states = np.full((n, 8), np.nan)
    switch_loss = 0.0
    input_jump = 0.0
    drift = 0.0
    res_before = 0.0
    res_after = 0.0
    n_steps = 0
    ke_start = None
    prev_pre = None

    def project(pre, side, vx, vy):
        vx, vy, c, _ = projections[side](x, y_p, vx, vy, *pre, *pt)
        return vx, vy, c

    for k, (ta, tb, side) in enumerate(segments):
        inner = fine[(fine > ta) & (fine < tb)]
        nodes = np.concatenate([[ta], inner, [tb]]) if tb > ta else np.array([ta])
        node_sample = np.full(nodes.size, -1)
        hit = np.searchsorted(fine, nodes)
        hit = np.clip(hit, 0, fine.size - 1)
        exact = np.isclose(fine[hit], nodes, rtol=0, atol=1e-12)
        node_sample[exact] = sample_of_fine[hit[exact]]
        mids = 0.5 * (nodes[:-1] + nodes[1:])
        # Inputs at every RK4 stage time of the segment, in one vectorised call.
        pre_all = list(zip(*inputs.prescribed(k, np.concatenate([nodes, mids])).tolist()))
        pre_nodes, pre_mids = pre_all[:nodes.size], pre_all[nodes.size:]
        f = rhs[side]
        proj = projections[side]
        # Switch (or start): re-impose the new active skate's constraint.
        p0 = pre_nodes[0]
        if prev_pre is not None:
            # The kinetic energy of the old configuration, then of the new one
            # (in the two-mass layout the skate mass moves to the new skate).
            ke_old = kinetic_of[prev_side](x, y_p, vx, vy, *prev_pre, *pt)
            kinetic = kinetic_of[side]
            ke_mid = kinetic(x, y_p, vx, vy, *p0, *pt)
            vx, vy, _ = project(p0, side, vx, vy)
            ke_new = kinetic(x, y_p, vx, vy, *p0, *pt)
            input_jump += ke_mid - ke_old
            switch_loss += ke_new - ke_mid
        else:
            vx, vy, _ = project(p0, side, vx, vy)
            kinetic = kinetic_of[side]
            ke_start = kinetic(x, y_p, vx, vy, *p0, *pt)
        if node_sample[0] >= 0:
            states[node_sample[0]] = (x, y_p, vx, vy, *W)
        for i in range(nodes.size - 1):
            h = nodes[i + 1] - nodes[i]
            pa, pm, pb = pre_nodes[i], pre_mids[i], pre_nodes[i + 1]
            x, y_p, vx, vy, dW, _ = eqs.rk4_step(f, x, y_p, vx, vy, h, (*pa, *pt), (*pm, *pt), (*pb, *pt))
            for j in range(4):
                W[j] += dW[j]
            vx, vy, c, d_ke = proj(x, y_p, vx, vy, *pb, *pt)
            drift += d_ke
            res_before = max(res_before, c)
            n_steps += 1
            s_idx = node_sample[i + 1]
            if s_idx >= 0 and not (i + 1 == nodes.size - 1 and k + 1 < len(segments)):
                states[s_idx] = (x, y_p, vx, vy, *W)
        prev_pre, prev_side = pre_nodes[-1], side
    ke_end = kinetic_of[prev_side](x, y_p, vx, vy, *prev_pre, *pt)

    cols = _outputs(inputs, params, states)
    # Residual of the constraint at the recorded samples (after projection).
    res_after = float(np.nanmax(np.abs(cols.pop("_constraint"))))
    work_l, work_r, work_air, work_ice = (float(states[-1, 4 + j]) for j in range(4))
    delta_ke = ke_end - ke_start
    terms = work_l + work_r + work_air + work_ice + switch_loss + input_jump + drift
    energy = {
        "work_legs": work_l + work_r, "work_leg_l": work_l, "work_leg_r": work_r,
        "work_air": work_air, "work_ice": work_ice,
        "switch_loss": switch_loss, "input_jump": input_jump, "projection_drift": drift,
        "kinetic_start": ke_start, "kinetic_end": ke_end, "delta_kinetic": delta_ke,
        "residual": delta_ke - terms,
    }
    strokes = _strokes(inputs, cols, states)
    diagnostics = {
        "step": float(np.median(np.diff(t_s))) / substeps, "substeps": substeps, "n_steps": n_steps,
        "constraint_residual_before_projection_max": res_before,
        "constraint_residual_max": res_after,
        "integrator": "fixed-step RK4 with velocity projection (Schwab et al. section 4.2, appendix 8.2)",
    }
    return ThreeMassResult(t=t_s.copy(), columns=cols, energy=energy, strokes=strokes,
                           diagnostics=diagnostics, success=True, message="integrated")


def _outputs(inputs: ThreeMassInputs, params: ThreeMassParams, states: np.ndarray) -> dict:
    """Output columns at the samples from the integrated states (vectorised)."""
    t = inputs.time
    pre = inputs.prescribed_at_samples()
    active = inputs.schedule.active_at(t)
    pt = _param_tuple(params)
    x, y_p, vx, vy = states[:, 0], states[:, 1], states[:, 2], states[:, 3]
    base = (x, y_p, vx, vy, *pre, *pt)
    pos, vel = eqs.kinematics_function("numpy")(*base)
    pos = [np.broadcast_to(np.asarray(p, float), t.shape) for p in pos]
    vel = [np.broadcast_to(np.asarray(p, float), t.shape) for p in vel]
    out = {name: np.full(t.shape, np.nan) for name in ("ax", "ay", "lam", "Pl", "Pr", "c")}
    for side in SIDES:
        sel = active == side
        if not sel.any():
            continue
        args = [np.asarray(a)[sel] if np.ndim(a) else a for a in base]
        vals = eqs.rhs_function(side, "numpy", layout_of(params))(*args)
        for name, val in zip(("ax", "ay", "lam", "Pl", "Pr"), vals):
            out[name][sel] = val
        Df, dp = eqs.constraint_row_function(side, "numpy")(*args)
        out["c"][sel] = np.asarray(Df[0]) * args[2] + np.asarray(Df[1]) * args[3] + dp
    # Skate accelerations: body acceleration plus the prescribed relative ones.
    rel_acc = _relative_accelerations(pre)
    m, g = params.mass, params.g
    cols = {
        "body_x": x, "body_y": -y_p, "body_vx": vx, "body_vy": -vy,
        "body_ax": out["ax"], "body_ay": -out["ay"],
        "skate_l_x": pos[2], "skate_l_y": -pos[3], "skate_r_x": pos[4], "skate_r_y": -pos[5],
        "skate_l_vx": vel[2], "skate_l_vy": -vel[3], "skate_r_vx": vel[4], "skate_r_vy": -vel[5],
        "skate_l_ax": out["ax"] + rel_acc[0], "skate_l_ay": -(out["ay"] + rel_acc[1]),
        "skate_r_ax": out["ax"] + rel_acc[2], "skate_r_ay": -(out["ay"] + rel_acc[3]),
        "skate_l_leg_power": out["Pl"], "skate_r_leg_power": out["Pr"],
        "active": active.astype(object),
    }
    _, steer_l, steer_r = from_paper_frame(np.zeros_like(t), pre[2], pre[5])
    cols["skate_l_steer"], cols["skate_r_steer"] = steer_l, steer_r
    cols["skate_l_u"], cols["skate_l_v"], cols["skate_r_u"], cols["skate_r_v"] = pre[0], pre[1], pre[3], pre[4]
    for side in SIDES:
        on = active == side
        # -lambda: the constraint force +lambda*G points to the skate's outside.
        lateral = np.where(on, -out["lam"], 0.0)
        cols[f"skate_{side}_force_lateral"] = lateral
        cols[f"skate_{side}_force_friction"] = np.where(on, -params.mu * m * g, 0.0)
        lean = inputs.lean.get(side)
        if lean is None:
            cols[f"skate_{side}_normal"] = np.full(t.shape, np.nan)
        else:
            # Blade-plane axis tilted medially by the lean angle: the ice force
            # (lateral F_T toward the midline, vertical m g) projected on it.
            cols[f"skate_{side}_normal"] = np.where(on, m * g * np.cos(lean) + lateral * np.sin(lean), 0.0)
    ke = np.zeros(t.shape)
    for side in SIDES:
        sel = active == side
        if sel.any():
            args = [np.asarray(a)[sel] if np.ndim(a) else a for a in base]
            ke[sel] = eqs.kinetic_energy_function("numpy", layout_of(params), side)(*args)
    cols["kinetic_energy"] = ke
    cols["_constraint"] = out["c"]
    return cols


def _relative_accelerations(pre: np.ndarray) -> tuple:
    """Second derivative of (skate - body) in the paper frame from the prescribed jets."""
    res = []
    for off in (0, 3):
        u, v, th = pre[off], pre[off + 1], pre[off + 2]
        du, dv, dth = pre[6 + off], pre[7 + off], pre[8 + off]
        ddu, ddv, ddth = pre[12 + off], pre[13 + off], pre[14 + off]
        sgn = 1.0 if off == 0 else -1.0
        # Relative position (eq. 30): rx = -cos th u - sin th v, ry = sgn (sin th u - cos th v).
        c, s = np.cos(th), np.sin(th)
        ax = -(ddu * c - 2 * du * s * dth - u * (s * ddth + c * dth**2)) \
             - (ddv * s + 2 * dv * c * dth + v * (c * ddth - s * dth**2))
        ay = sgn * ((ddu * s + 2 * du * c * dth + u * (c * ddth - s * dth**2))
                    - (ddv * c - 2 * dv * s * dth - v * (s * ddth + c * dth**2)))
        res.extend([ax, ay])
    return tuple(res)


def _strokes(inputs: ThreeMassInputs, cols: dict, states: np.ndarray) -> list:
    t = inputs.time
    out = []
    breaks = np.clip(inputs.schedule.breaks, t[0], t[-1])
    for k, side in enumerate(inputs.schedule.sides):
        a, b = breaks[k], breaks[k + 1]
        sel = (t >= a) & (t < b) if k + 1 < len(inputs.schedule.sides) else (t >= a) & (t <= b)
        if np.count_nonzero(sel) < 2:
            continue
        idx = np.flatnonzero(sel)
        j = 4 if side == "l" else 5
        i1 = min(idx[-1] + 1, t.size - 1)
        work = float(states[i1, j] - states[idx[0], j])
        dur = float(t[i1] - t[idx[0]])
        power = cols[f"skate_{side}_leg_power"][sel]
        out.append({
            "side": side, "t_start": float(a), "t_end": float(b), "duration": float(b - a),
            "complete": bool(0 < k < len(inputs.schedule.sides) - 1),
            "work_leg": work, "power_avg": work / dur if dur > 0 else float("nan"),
            "power_peak": float(np.nanmax(power)),
            "speed_mean": float((cols["body_x"][i1] - cols["body_x"][idx[0]]) / dur) if dur > 0 else float("nan"),
        })
    return out


# --------------------------------------------------------------------------- the model object
def switching_summary(schedule: SwitchSchedule, time) -> dict:
    """The ``switching`` block of the summary: method, instants, sides and their uncertainty.

    ``uncertainty_s`` / ``uncertainty_samples`` (per switch, 1 SD, s and
    sample intervals; None where unknown) and their largest values come from
    the kink refinement (:mod:`skatesim.kinematics.switch_refine`); without
    it a per-sample rule is only known to within one sample interval, so the
    uncertainty is given as that of a uniform error over one interval,
    ``dt / sqrt(12)``, with ``uncertainty_source`` saying which applies.
    """
    t = np.asarray(time, float)
    dt = float(np.median(np.diff(t))) if t.size > 1 else float("nan")
    out = {"method": schedule.method, "refinement": schedule.refinement, "times": schedule.times.tolist(),
           "sides": list(schedule.sides)}
    if schedule.uncertainty is not None:
        unc = np.asarray(schedule.uncertainty, float)
        source = "kink of the measured positions (skatesim.kinematics.switch_refine), 1 SD"
    else:
        unc = np.full(schedule.n_switches, dt / np.sqrt(12.0))
        source = "per-sample rule: uniform over one sample interval, dt/sqrt(12)"
    finite = unc[np.isfinite(unc)]
    out["uncertainty_s"] = [float(u) if np.isfinite(u) else None for u in unc]
    out["uncertainty_samples"] = [float(u / dt) if np.isfinite(u) else None for u in unc]
    out["uncertainty_max_s"] = float(finite.max()) if finite.size else None
    out["uncertainty_max_samples"] = float(finite.max() / dt) if finite.size else None
    out["uncertainty_source"] = source
    return out


def metrics_frame(errors: dict) -> pd.DataFrame:
    """:func:`skatesim.comparison.error_measures` as a DataFrame by variable (E, R, RMSE, ..., unit)."""
    rows = {v: {k: m.get(k) for k in ("unit", "E", "E_normalised", "R", "RMSE", "mean_error", "sd_error",
                                      "pearson_r", "characteristic")}
            for v, m in errors["variables"].items()}
    df = pd.DataFrame.from_dict(rows, orient="index")
    df.index.name = "variable"
    return df


class SpeedSkatingModel(ModelBase):
    """The ``three-mass-2d`` model object (:class:`skatesim.models.base.Model`).

    ``two-mass-3d`` is the same class with its own parameter type and steps.
    """

    name = NAME
    Params = ThreeMassParams
    references = ("schwab",)
    report = "speed-skating"
    example = "speed-skating-straight"
    description = "2D three-point-mass speed skater driven by leg extension (Schwab, Fintelman & den Braver)"

    def __init__(self, module=None):
        import sys
        self._m = module or sys.modules[__name__]

    # The contract -------------------------------------------------------
    def inputs_from(self, trial, *, switching: str = "auto", n_harmonics="auto", margin: float = 0.25,
                    period="pair", refine_switches: str = "kink"):
        return self._m.inputs_from(trial, switching=switching, n_harmonics=n_harmonics, margin=margin,
                                   period=period, refine_switches=refine_switches)

    def initial_state(self, inputs, params, *, substeps: int = 1):
        return initial_state(inputs, params, substeps=substeps)

    def simulate(self, inputs, params, *, substeps: int = 1):
        return self._m.simulate(inputs, params, substeps=substeps)

    def compare(self, result, inputs):
        from ..comparison import error_measures
        errors = error_measures(result.columns, inputs.measured)
        return Comparison(table=metrics_frame(errors), objective=errors["J_min"],
                          objective_name="J_min (Schwab et al. eq. 24)", details=errors)

    def tables(self, inputs, result) -> dict:
        """``measured`` and ``inputs`` DataFrames for the report (same time base as the result)."""
        t = inputs.time
        cols = result.columns
        measured = pd.DataFrame({"time": t, **{k: v for k, v in inputs.measured.items()}})
        inputs_df = pd.DataFrame({"time": t, "skate_l_u": cols["skate_l_u"], "skate_l_v": cols["skate_l_v"], "skate_l_steer": cols["skate_l_steer"],
                                  "skate_r_u": cols["skate_r_u"], "skate_r_v": cols["skate_r_v"], "skate_r_steer": cols["skate_r_steer"],
                                  **inputs.samples})
        return {"measured": measured, "inputs": inputs_df}

    def summarize(self, trial, inputs, params, provenance, result, comparison, settings) -> dict:
        from ..comparison import table1
        from ..kinematics.contact import double_stance
        from ..physiology import Limits, check_limits

        warnings = []
        if all(inputs.lean.get(s) is None for s in "lr"):
            warnings.append("the trial has no lean angles (skate_l_lean, skate_r_lean): local normal forces "
                            "are not computed and J_min leaves them out")
        elif not all(f"skate_{s}_normal" in inputs.measured for s in "lr"):
            warnings.append("the trial has no measured normal forces: J_min leaves them out")
        for name, q in inputs.notes.get("fit_quality", {}).items():
            if q["r_min"] is not None and np.isfinite(q["r_min"]) and q["r_min"] < 0.8:
                warnings.append(f"the eq. 16 fit of {name} is poor (Pearson r {q['r_min']:.2f} on some stroke); "
                                "check that signal for jumps or noise")
        results = result.columns
        physiology, phys_warnings = check_limits(result.table, result.strokes, settings.get("limits") or Limits())
        warnings += phys_warnings
        t = inputs.time
        duration = float(t[-1] - t[0])
        x = np.asarray(results["body_x"], float)
        complete = [s for s in result.strokes if s["complete"]]
        errors = comparison.details
        return {
            "settings": {"switching": settings.get("switching", "auto"),
                         "refine_switches": inputs.notes.get("refine_switches", "none"),
                         "n_harmonics": settings.get("n_harmonics", "auto"),
                         "substeps": settings.get("substeps", 1),
                         "period": inputs.notes.get("period"), "period_s": inputs.notes.get("period_s"),
                         "margin": inputs.notes.get("margin"), "steer_source": inputs.notes.get("steer_source"),
                         "initial_state": "speed along the first blade fitted to the first stroke "
                                          "(skatesim.models.three_mass_2d.initial_state)"},
            "switching": switching_summary(inputs.schedule, inputs.time),
            "mean_speed": float((x[-1] - x[0]) / duration),
            "mean_speed_kmh": float((x[-1] - x[0]) / duration) * 3.6,
            "mean_speed_measured": float((inputs.measured["body_x"][-1] - inputs.measured["body_x"][0]) / duration),
            "stroke_time_mean": float(np.mean([s["duration"] for s in complete])) if complete else None,
            "strokes": result.strokes,
            "physiology": physiology,
            "metrics": errors,
            "table1": table1(errors),
            "double_stance": double_stance(trial, inputs.schedule, mass=params.mass, g=params.g),
            "energy": result.energy,
            "fit_quality": inputs.notes.get("fit_quality"),
            "warnings": warnings,
        }


#: The ``three-mass-2d`` model (registered in :data:`skatesim.models.MODELS`).
MODEL = SpeedSkatingModel()
