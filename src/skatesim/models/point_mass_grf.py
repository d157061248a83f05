"""Model ``point-mass-grf``: skate forces from markerless kinematics (Zhu et al.).

The skater is one point mass at the whole-body centre of mass (eqs. 4–5).
Two approaches estimate the normal and lateral force of each skate:

* :func:`unoptimized` — the default force curves (Table 4 centres) placed
  on the detected strokes and integrated from the measured initial state
  (eq. 12);
* :func:`optimized` — the genetic algorithm of Table 6 over the 10 curve
  variables of every stroke; each candidate's curves bound a least-squares
  force solve at every sample (eqs. 13–14) whose forces are integrated
  (eqs. 15–16) and scored by eq. 18.

The model object :data:`MODEL` (:class:`PointMassGrf`) follows
:class:`skatesim.models.base.Model`, so ``skatesim.analyze(trial,
model="point-mass-grf", optimize=True)`` runs it: :meth:`~PointMassGrf.inputs_from`
turns a trial with the 33 keypoints (or a COM-level trial: ``com_*``,
``skate_*_steer/lean`` and contact flags) into :class:`GrfInputs`,
:meth:`~PointMassGrf.simulate` runs the approaches into a :class:`GrfResult`,
:meth:`~PointMassGrf.compare` gives the error measures of eqs. 17–20 (and the
force errors when the trial has forces). Nothing here reads or writes files.

References
----------
.. [zhu] Zhu et al., a ground reaction force model of speed skating based on a
   non-contact measurement system (:mod:`skatesim.references`).
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..columns import with_units
from ..errors import MissingSignalError, ParameterError, TrialTooShortError
from ..grf import boxlsq, curves, ga, kinetics
from ..grf.blade import FORCE_COLUMNS, blade_matrix
from ..grf.drag import QuadraticDrag
from ..parameters import param, parameter_info, resolve, validate_fields
from .base import Comparison, ModelBase, ModelResult

NAME = "point-mass-grf"

__all__ = [
    "NAME", "PointMassParams", "PARAMETER_INFO", "resolve_params", "GrfInputs", "inputs_from",
    "Approach", "unoptimized", "optimized", "error_measures", "characteristic_values", "fitness_function",
    "drag_law", "REG", "force_errors", "energy_balance", "GrfResult", "simulate", "compare",
    "PointMassGrf", "MODEL", "RESULT_COLUMNS",
]

#: Pull of the force solve toward the candidate's curves (see :func:`optimized`), per N².
REG = 1e-6


@dataclass(frozen=True)
class PointMassParams:
    """Physical parameters of the point-mass model (Zhu et al.).

    Parameters
    ----------
    mass : float
        Body mass m, kg (Zhu et al. Table 2: 80 and 78 kg). Required.
    mu : float
        Ice friction coefficient, - (eq. 8). Default 0.005, the value used
        by ``three-mass-2d`` (the 80/20 air/ice split of Schwab et al.);
        Zhu et al. Table 2 used 0.000.
    k : float
        Air drag factor of :class:`skatesim.grf.drag.QuadraticDrag`,
        N s²/m² (eq. 9). Default 0.160, Schwab et al. Table 1 rider 1.
    g : float
        m/s². Default 9.81.
    """

    mass: float = param(None, "kg", (20.0, 250.0), "required: trial metadata 'mass' or --set mass=...",
                        doc="body mass of the skater")
    mu: float = param(0.005, "-", (0.0, 0.2),
                      "default: as three-mass-2d (Schwab et al. 80/20 air/ice split); Zhu et al. Table 2 used 0",
                      doc="ice friction coefficient (eq. 8)")
    k: float = param(0.160, "N s^2/m^2", (0.0, 2.0),
                     "default: Schwab et al. Table 1 rider 1 (quadratic drag on forward speed)",
                     doc="air drag factor, F = -k |v_x| v_x (eq. 9)")
    g: float = param(9.81, "m/s^2", (9.7, 9.9), "default: Schwab et al. Table 1",
                     doc="gravitational acceleration")

    def __post_init__(self) -> None:
        validate_fields(self)

    @property
    def weight(self) -> float:
        return self.mass * self.g


#: Unit, default, physical range and source of every parameter (from the fields).
PARAMETER_INFO = parameter_info(PointMassParams)


def resolve_params(overrides=None, metadata=None):
    """Parameters from ``--set``, then the trial's mass, then the defaults above."""
    return resolve(PointMassParams, None, NAME, overrides, metadata)


# --------------------------------------------------------------------------- inputs
@dataclass(frozen=True)
class GrfInputs:
    """Pre-processed trial for the force estimation.

    Attributes
    ----------
    time : ndarray (N,)
    com : ndarray (N, 3)
        Filtered (or given) centre of mass, m, project frame.
    vel, acc : ndarray (N, 3)
        Its velocity (m/s) and acceleration (m/s²), the "desired" a_d of eq. 13.
    com_raw : ndarray (N, 3) or None
        Unfiltered COM from the segment model (keypoint trials only).
    angles : dict of str -> ndarray (N,)
        ``skate_{l,r}_steer``, ``skate_{l,r}_lean`` (rad, as used) and, for
        keypoint trials, ``knee_{l,r}_angle``, ``trunk_angle`` and the raw
        (unfiltered) steer and lean under ``raw_*``.
    strokes : tuple of skatesim.grf.curves.Stroke
    events : skatesim.kinematics.strokes.StrokeEvents
        Detected strokes (keypoint trials) or the contact flags' runs (COM-level trials).
    A : ndarray (N, 3, 4)
        ``T_blade − T_ice`` of eq. 13.
    source : str
        ``"keypoints"`` or ``"com"``.
    settings : dict
        Pre-processing settings for the summary.
    measured_forces : ndarray (N, 4) or None
        Measured skate forces in :data:`FORCE_COLUMNS` order, if the trial has them.
    extra : dict
        Signals for the figures (e.g. ``front_distance``).
    """

    time: np.ndarray
    com: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    com_raw: np.ndarray | None
    angles: dict
    strokes: tuple
    events: object
    A: np.ndarray
    source: str
    settings: dict
    measured_forces: np.ndarray | None = None
    extra: dict = field(default_factory=dict)

    @property
    def contact(self) -> np.ndarray:
        """0/1 contact per skate (left, right) at the samples, shape (N, 2), from :attr:`events`."""
        c = self.events.contact(self.time)
        return np.stack([c["l"], c["r"]], axis=1).astype(float)


_COM = ("com_x", "com_y", "com_z")
_ANGLES = ("skate_l_steer", "skate_l_lean", "skate_r_steer", "skate_r_lean")


def _strokes_from_events(events) -> tuple:
    """Curve time bases; strokes cut by the trial's ends get the median full duration."""
    full = [s.t_off - s.t_on for s in events.strokes if not (s.truncated_on or s.truncated_off)]
    if not full:
        raise TrialTooShortError(
            "point-mass-grf needs at least one complete stroke (foot-on and foot-off inside the trial) "
            "to size the force curves; record a longer trial"
        )
    T = float(np.median(full))
    out = []
    for s in events.strokes:
        on, off = s.t_on, s.t_off
        c_on = off - max(T, off - on) if s.truncated_on else on
        c_off = on + max(T, off - on) if s.truncated_off else off
        out.append(curves.Stroke(side=s.side, t_on=float(on), t_off=float(off),
                                 curve_on=float(c_on), curve_off=float(c_off)))
    return tuple(out)


def _derivatives(t, y):
    v = np.gradient(y, t, axis=0, edge_order=2)
    return v, np.gradient(v, t, axis=0, edge_order=2)


def inputs_from(trial, params: PointMassParams, *, span: float = 0.3, segments: str = "de-leva",
                ds_min: float = 1 / 15, ds_max: float = 1 / 5, stroke_span: float = 0.2) -> GrfInputs:
    """Pre-process a keypoint or COM-level trial.

    Parameters
    ----------
    trial : Trial
        Either the 33 keypoints (``r_knee_x`` ...; see
        :data:`skatesim.kinematics.keypoints.KEYPOINTS`), or ``com_x, com_y,
        com_z``, ``skate_{l,r}_steer``, ``skate_{l,r}_lean`` and
        ``skate_{l,r}_contact``.
    params : PointMassParams
    span : float
        Robust-LOESS window in seconds (COM, blade and knee angles, blade
        heights of keypoint trials; COM of COM-level trials). The default
        0.3 s was the best of 0.2/0.3/0.4 s on the virtual trial with 5 mm
        keypoint noise (force RMS 10.0/6.5/7.0 % BW): the accelerations of
        eq. 13 come from the second derivative, which a shorter window leaves
        noisy and a longer one biases.
    segments : {"de-leva", "zhu-a", "zhu-b"}
        Segment mass table (:func:`skatesim.kinematics.segments.segment_masses`).
    ds_min, ds_max : float
        Double-stance bounds of the stroke detection, s.
    stroke_span : float
        LOESS window (s) of the knee angles and blade-front heights that the
        stroke detection reads (at most ``span``).

    Returns
    -------
    GrfInputs
    """
    from ..kinematics.keypoints import KEYPOINTS, check_keypoints, keypoint_array
    from ..kinematics.segments import segment_masses, whole_body_com
    from ..signals.loess import robust_loess

    if not (np.isfinite(span) and span > 0):
        raise ParameterError(f"span must be a positive number of seconds, got {span!r}")
    t = trial.time
    rate = 1.0 / float(np.median(np.diff(t)))
    n_span = max(5, int(round(span * rate)) | 1)
    if n_span > trial.n_samples:
        raise TrialTooShortError(
            f"trial {trial.name!r} has {trial.n_samples} samples, fewer than the LOESS window of {span:g} s "
            f"({n_span} samples); use a shorter --span or a longer trial"
        )
    smooth = lambda y: robust_loess(t, y, span=n_span)  # noqa: E731
    has_kp = all(f"{k}_x" in trial for k in KEYPOINTS)
    has_com = all(c in trial for c in _COM + _ANGLES + ("skate_l_contact", "skate_r_contact"))
    settings = {"span_s": span, "span_samples": n_span, "sample_rate_hz": rate}
    extra = {}
    if has_kp:
        from ..kinematics.pose import pose_angles
        from ..kinematics.strokes import strokes_from_signals
        check_keypoints(trial)
        pts = keypoint_array(trial)
        masses = segment_masses(params.mass, table=segments)
        com_raw = whole_body_com(pts, masses)
        com = smooth(com_raw)
        raw = pose_angles(pts)
        # Blade angles and the stroke-detection signals are smoothed like the COM, so that
        # tracker noise neither enters the forces nor creates spurious knee extremes.
        angles = {k: smooth(v) for k, v in raw.items()}
        angles.update({f"raw_{k}": raw[k] for k in _ANGLES})
        # The event signals get a shorter window: a wide one shifts the knee maxima and
        # blurs the blade's lift-off (measured: 0.2 s keeps events within ~1-3 samples).
        n_ev = min(n_span, max(5, int(round(stroke_span * rate)) | 1))
        smooth_ev = lambda y: robust_loess(t, y, span=n_ev)  # noqa: E731
        for k in ("knee_l_angle", "knee_r_angle"):
            angles[k] = smooth_ev(raw[k])
        i_lf, i_rf = KEYPOINTS.index("l_blade_front"), KEYPOINTS.index("r_blade_front")
        front = smooth_ev(np.stack([pts[:, i_lf, 2], pts[:, i_rf, 2]], axis=1))
        events = strokes_from_signals(t, angles["knee_l_angle"], angles["knee_r_angle"], front[:, 0], front[:, 1],
                                      ds_min=ds_min, ds_max=ds_max)
        strokes = _strokes_from_events(events)
        extra["front_distance"] = np.abs(front[:, 0] - front[:, 1])
        settings.update({"segments": segments, "segment_masses_kg": masses, "ds_min_s": ds_min,
                         "stroke_span_s": stroke_span,
                         "ds_max_s": ds_max, "source": "33 keypoints (Zhu et al. Table 1)"})
        source = "keypoints"
    elif has_com:
        com_raw = None
        com = smooth(np.stack([trial[c] for c in _COM], axis=1))
        angles = {k: np.asarray(trial[k], float) for k in _ANGLES}
        from ..kinematics.strokes import StrokeEvents
        contact = np.stack([trial[f"skate_{s}_contact"] for s in "lr"], axis=1)
        events = StrokeEvents.from_contact(t, contact[:, 0], contact[:, 1])
        strokes = _strokes_from_events(events)
        settings.update({"source": "COM-level trial (com_*, skate_*_steer/lean, skate_*_contact)"})
        source = "com"
    else:
        missing_kp = [k for k in KEYPOINTS if f"{k}_x" not in trial]
        missing_com = [c for c in _COM + _ANGLES + ("skate_l_contact", "skate_r_contact") if c not in trial]
        raise MissingSignalError(
            f"trial {trial.name!r} has neither the 33 keypoints of Zhu et al. Table 1 (missing e.g. "
            f"{', '.join(missing_kp[:4])}: columns NAME_x/_y/_z) nor a COM-level set (missing "
            f"{', '.join(missing_com)}); see docs/models/point-mass-grf.md"
        )
    vel, acc = _derivatives(t, com)
    measured = None
    if all(c in trial for c in FORCE_COLUMNS):
        measured = np.stack([trial[c] for c in FORCE_COLUMNS], axis=1)
    A = blade_matrix(angles["skate_l_steer"], angles["skate_l_lean"], angles["skate_r_steer"],
                     angles["skate_r_lean"], params.mu)
    return GrfInputs(time=t, com=com, vel=vel, acc=acc, com_raw=com_raw, angles=angles, strokes=strokes,
                     events=events, A=A, source=source, settings=settings,
                     measured_forces=measured, extra=extra)


# --------------------------------------------------------------------------- approaches
@dataclass(frozen=True)
class Approach:
    """One approach's estimate.

    Attributes
    ----------
    name : str
        ``"unoptimized"`` or ``"optimized"``.
    forces : ndarray (N, 4)
        Skate forces (N), :data:`FORCE_COLUMNS` order, skate frame (Fig. 13).
    com, vel, acc : ndarray (N, 3)
        Simulated COM motion (eq. 16).
    params : ndarray (S, 10)
        Curve variables per stroke (fractions; :data:`curves.VARIABLES`).
    errors : dict
        :func:`error_measures`.
    info : dict
        GA run details (optimized only).
    """

    name: str
    forces: np.ndarray
    com: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    params: np.ndarray
    errors: dict
    info: dict = field(default_factory=dict)


_ERROR_VARS = ("com_x", "com_y", "com_z", "com_vx", "com_vy", "com_vz")


def characteristic_values(inputs: GrfInputs) -> np.ndarray:
    """Characteristic values ȳ of eq. 17 for com_x, com_y, com_z, com_vx, com_vy, com_vz, shape (6,).

    The measured range (max − min), as the paper states for the positions
    (eq. 18), except the forward speed: its mean. A steady skater's forward
    speed varies by ~1 %, so its range would turn a 3 cm/s error into E ~ 0.1
    (Schwab et al. appendix 8.3 also scales the forward velocity by its mean). A
    zero range counts as 1.
    """
    meas = np.concatenate([inputs.com, inputs.vel], axis=1)
    char = np.ptp(meas, axis=0)
    char[3] = np.mean(np.abs(meas[:, 3]))
    return np.where(char > 0, char, 1.0)


def error_measures(inputs: GrfInputs, com, vel) -> dict:
    """Residuals R (eq. 19), errors E (eq. 17) and total error J (eq. 20).

    The characteristic value is the measured range (max − min), as the paper
    states for the positions, except for the forward speed ``com_vx``, scaled
    by its mean (as Schwab et al. appendix 8.3 does). ``E`` is a
    dimensionless fraction (the values Table 2 prints under "%"), ``J`` is in
    percent (``100 * mean(E)``), as Table 2's J.
    """
    sim = np.concatenate([com, vel], axis=1)
    meas = np.concatenate([inputs.com, inputs.vel], axis=1)
    char = characteristic_values(inputs)
    R = np.mean(np.abs(sim - meas), axis=0)
    E = np.mean((sim - meas) ** 2, axis=0) / char ** 2
    return {
        "R": dict(zip(_ERROR_VARS, R.tolist())),
        "R_units": {v: ("m" if "_v" not in v else "m/s") for v in _ERROR_VARS},
        "E": dict(zip(_ERROR_VARS, E.tolist())),
        "characteristic": dict(zip(_ERROR_VARS, char.tolist())),
        "J": float(100.0 * np.mean(E)),
        "fitness": float(np.sum(E[:3])),
    }


def drag_law(params: PointMassParams, drag=None):
    """The air-drag law used: ``drag`` if given (any callable v (…, N, 3) -> F (…, N, 3)),
    else :class:`QuadraticDrag` with the parameter ``k`` (eq. 9 is pluggable)."""
    return QuadraticDrag(params.k) if drag is None else drag


def _simulate(inputs: GrfInputs, params: PointMassParams, forces, drag=None):
    drag = drag_law(params, drag)
    a_ice = kinetics.ice_acceleration(inputs.A, forces, params.mass, params.g)
    return kinetics.integrate(inputs.time, a_ice, inputs.com[0], inputs.vel[0], params.mass, drag)


def _finish(name, inputs, params, forces, p, info=None, drag=None) -> Approach:
    com, vel, acc = _simulate(inputs, params, forces, drag)
    return Approach(name=name, forces=forces, com=com, vel=vel, acc=acc, params=np.asarray(p),
                    errors=error_measures(inputs, com, vel), info=info or {})


def unoptimized(inputs: GrfInputs, params: PointMassParams, *, drag=None) -> Approach:
    """The simple approach: default curves on the detected strokes, integrated (eq. 12).

    ``drag``: optional air-drag law (see :func:`drag_law`)."""
    layout = curves.stroke_layout(inputs.time, inputs.strokes)
    p = np.tile(curves.DEFAULT, (len(inputs.strokes), 1))
    forces = curves.curve_values(layout, p, len(inputs.time)) * params.weight
    return _finish("unoptimized", inputs, params, forces, p, drag=drag)


def fitness_function(inputs: GrfInputs, params: PointMassParams, *, solver: str = "exact", drag=None):
    """Eq. 18 for a batch of GA candidates, and the force solve behind it.

    Returns
    -------
    fitness : callable
        ``fitness(X)`` with X (P, 10 S) → (P,).
    forces : callable
        ``forces(X)`` → (P, N, 4): eqs. 13–14 solved at every sample.

    Notes
    -----
    The four forces of a double-stance sample are under-determined by the
    three equations of motion; among the least-squares solutions the one
    closest to the candidate's curves is taken (a pull of weight
    :data:`REG` per N², far too small to change the residual).
    ``solver="lsq_linear"`` solves every sample with
    :func:`scipy.optimize.lsq_linear` instead (the benchmark's reference).
    """
    N = len(inputs.time)
    S = len(inputs.strokes)
    W = params.weight
    layout = curves.stroke_layout(inputs.time, inputs.strokes)
    on = curves.contact_mask(layout, N)
    drag = drag_law(params, drag)
    b = kinetics.required_force(inputs.acc, inputs.vel, params.mass, params.g, drag)
    if solver == "exact":
        prepared = boxlsq.BoxLSQ(inputs.A, REG)
    elif solver != "lsq_linear":
        raise ParameterError(f"solver must be 'exact' or 'lsq_linear', got {solver!r}")
    meas = inputs.com
    char2 = characteristic_values(inputs)[:3] ** 2  # eq. 18: the positions only

    def forces(X):
        X = np.atleast_2d(X).reshape(-1, S, 10)
        cv = curves.curve_values(layout, X, N)
        lo, hi = curves.force_bounds(cv, on, W)
        if solver == "exact":
            return prepared.solve(b, lo, hi, cv * W)
        return _lsq_linear_all(inputs.A, b, lo, hi, cv * W)

    def fitness(X):
        F = forces(X)
        a_ice = kinetics.ice_acceleration(inputs.A, F, params.mass, params.g)
        p, _, _ = kinetics.integrate(inputs.time, a_ice, inputs.com[0], inputs.vel[0], params.mass, drag)
        return np.sum(np.mean((p - meas) ** 2, axis=-2) / char2, axis=-1)

    return fitness, forces


def _lsq_linear_all(A, b, lo, hi, x_ref):
    """Reference: one :func:`scipy.optimize.lsq_linear` call per sample and candidate."""
    from scipy.optimize import lsq_linear
    r = np.sqrt(REG)
    out = np.zeros(lo.shape)
    eye = r * np.eye(4)
    for c in range(lo.shape[0]):
        for k in range(lo.shape[1]):
            l, h = lo[c, k], hi[c, k]
            free = l < h
            if not free.any():
                out[c, k] = l
                continue
            Ak = np.vstack([A[k], eye])
            bk = np.concatenate([b[k], r * x_ref[c, k]]) - Ak[:, ~free] @ l[~free]
            res = lsq_linear(Ak[:, free], bk, bounds=(l[free], h[free]), method="bvls")
            out[c, k, free] = res.x
            out[c, k, ~free] = l[~free]
    return out


def optimized(inputs: GrfInputs, params: PointMassParams, settings: ga.GASettings = ga.GASettings(),
              *, callback=None, workers: int = 1, drag=None) -> Approach:
    """The optimised approach: GA (Table 6) over the curve variables of every stroke.

    Parameters
    ----------
    inputs : GrfInputs
    params : PointMassParams
    settings : skatesim.grf.ga.GASettings
    callback : callable, optional
        ``callback(generation, best_fitness)`` (progress bar).
    drag : callable, optional
        Air-drag law (see :func:`drag_law`).
    workers : int
        Threads that evaluate a generation's candidates in parts (numpy
        releases the GIL in its array loops, so 2 threads on 2 cores give
        about 1.6x). The result does not depend on it.

    Returns
    -------
    Approach
        Forces of the best candidate's bounded solve, its simulated COM,
        its curve variables, and ``info`` with the GA's generations,
        evaluations, stopping reason and run time.
    """
    S = len(inputs.strokes)
    fitness, forces = fitness_function(inputs, params, drag=drag)
    lower, upper = np.tile(curves.LOWER, S), np.tile(curves.UPPER, S)
    if not (isinstance(workers, int) and workers >= 1):
        raise ParameterError(f"workers must be a positive integer, got {workers!r}")
    t0 = _time.perf_counter()
    if workers == 1:
        res = ga.minimize(fitness, lower, upper, settings, x0=np.tile(curves.DEFAULT, S), callback=callback)
    else:
        from concurrent.futures import ThreadPoolExecutor
        with ThreadPoolExecutor(workers) as pool:
            def parallel(X):
                parts = np.array_split(X, workers)
                return np.concatenate(list(pool.map(fitness, parts)))
            res = ga.minimize(parallel, lower, upper, settings, x0=np.tile(curves.DEFAULT, S), callback=callback)
    elapsed = _time.perf_counter() - t0
    F = forces(res.x[None])[0]
    info = {"generations": res.generations, "evaluations": res.evaluations, "stopped": res.stopped,
            "fitness": res.fitness, "time_s": elapsed, "workers": workers, "history": res.history.tolist(),
            "settings": settings.to_dict()}
    return _finish("optimized", inputs, params, F, res.x.reshape(S, 10), info, drag=drag)


# --------------------------------------------------------------------------- outputs
def force_errors(estimated, measured, weight: float) -> dict:
    """RMS and peak error of each force component against measured (or true) forces.

    Parameters
    ----------
    estimated, measured : ndarray, shape (N, 4)
        :data:`FORCE_COLUMNS` order, N.
    weight : float
        Body weight m g, N.

    Returns
    -------
    dict
        Per column ``rmse_N``, ``rmse_pct_bw``, ``max_abs_pct_bw``, ``bias_pct_bw``;
        and ``all`` (the four components together).
    """
    e = np.asarray(estimated, float) - np.asarray(measured, float)
    out = {}
    for j, c in enumerate(FORCE_COLUMNS):
        out[c] = {"rmse_N": float(np.sqrt(np.mean(e[:, j] ** 2))),
                  "rmse_pct_bw": float(100 * np.sqrt(np.mean(e[:, j] ** 2)) / weight),
                  "max_abs_pct_bw": float(100 * np.max(np.abs(e[:, j])) / weight),
                  "bias_pct_bw": float(100 * np.mean(e[:, j]) / weight)}
    out["all"] = {"rmse_N": float(np.sqrt(np.mean(e ** 2))),
                  "rmse_pct_bw": float(100 * np.sqrt(np.mean(e ** 2)) / weight)}
    return out


def global_forces(inputs: GrfInputs, forces) -> dict:
    """Each skate's ice force on the skater in the project frame (N), ``{"l": (N, 3), "r": (N, 3)}``.

    The columns of eq. 13's ``A`` for that skate times its two force
    components (ice friction included).
    """
    return {s: np.einsum("kij,kj->ki", inputs.A[:, :, 2 * k:2 * k + 2], forces[:, 2 * k:2 * k + 2])
            for k, s in enumerate("lr")}


def _trapezoid_work(time, force, vel) -> float:
    """``Σ dt · ½(F_k + F_k+1) · ½(v_k + v_k+1)``: the work that matches the trapezoidal integration."""
    dt = np.diff(time)
    f = 0.5 * (force[1:] + force[:-1])
    v = 0.5 * (vel[1:] + vel[:-1])
    return float(np.sum(dt * np.einsum("ki,ki->k", f, v)))


def energy_balance(inputs: GrfInputs, params: PointMassParams, approach: Approach, drag=None) -> dict:
    """Work of every force on the simulated COM and the change of its kinetic energy, J.

    With the trapezoidal rule of eq. 16, ``m (v_k+1 − v_k) = ½ dt (F_k + F_k+1)``,
    so the kinetic energy changes by exactly the work
    ``Σ dt · ½(F_k + F_k+1) · ½(v_k + v_k+1)`` of the forces: ``residual`` is
    what is left of the balance (rounding and the drag iteration's tolerance).

    Returns
    -------
    dict
        ``work_skates`` (normal and lateral skate forces), ``work_ice`` (ice
        friction, eq. 8), ``work_air`` (the drag law), ``work_gravity``,
        ``delta_kinetic`` and ``residual`` (``delta_kinetic`` minus the works).
    """
    t, v, F = inputs.time, approach.vel, approach.forces
    drag = drag_law(params, drag)
    ice = np.einsum("kij,kj->ki", inputs.A, F)
    a = inputs.angles
    A0 = blade_matrix(a["skate_l_steer"], a["skate_l_lean"], a["skate_r_steer"], a["skate_r_lean"], 0.0)
    skates = np.einsum("kij,kj->ki", A0, F)
    gravity = np.zeros_like(v)
    gravity[:, 2] = -params.mass * params.g
    works = {"work_skates": _trapezoid_work(t, skates, v), "work_ice": _trapezoid_work(t, ice - skates, v),
             "work_air": _trapezoid_work(t, drag(v), v), "work_gravity": _trapezoid_work(t, gravity, v)}
    dke = float(0.5 * params.mass * (np.sum(v[-1] ** 2) - np.sum(v[0] ** 2)))
    return {**works, "delta_kinetic": dke, "residual": float(dke - sum(works.values()))}


#: Column order of results.csv (after ``time``); with ``optimize`` the ``unopt_*`` columns follow.
RESULT_COLUMNS = (
    "com_x", "com_y", "com_z", "com_sim_x", "com_sim_y", "com_sim_z", "com_sim_vx", "com_sim_vy", "com_sim_vz",
    *FORCE_COLUMNS, "skate_l_contact", "skate_r_contact",
    "skate_l_force_x", "skate_l_force_y", "skate_l_force_z", "skate_r_force_x", "skate_r_force_y",
    "skate_r_force_z",
)


@dataclass(frozen=True, kw_only=True, eq=False, repr=False)
class GrfResult(ModelResult):
    """Output of :func:`simulate`: the approaches and the results table of the final one.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times, s.
    approaches : dict of str -> Approach
        ``"unoptimized"`` and, with ``optimize``, ``"optimized"``.
    final : str
        The approach whose forces and COM fill the table (``"optimized"`` if run).
    columns : dict of name -> ndarray (N,)
        The ``results.csv`` columns (:data:`RESULT_COLUMNS`, then ``unopt_*``).
    drag : callable
        The air-drag law used.
    params : PointMassParams
        The parameters simulated with (the body weight of the force errors).
    energy : dict
        :func:`energy_balance` of the final approach, J.
    diagnostics : dict
        Approaches run and, with ``optimize``, the genetic algorithm's
        generations, evaluations, stopping reason, seed and run time.
    """

    approaches: dict
    final: str
    columns: dict
    drag: object = None
    params: PointMassParams | None = None

    @property
    def approach(self) -> Approach:
        """The final approach."""
        return self.approaches[self.final]

    def _table(self) -> pd.DataFrame:
        return pd.DataFrame({"time": self.t, **self.columns})


def _result_columns(inputs: GrfInputs, approaches: dict, final: str) -> dict:
    fin = approaches[final]
    res = {}
    for i, ax in enumerate("xyz"):
        res[f"com_{ax}"] = inputs.com[:, i]
    for i, ax in enumerate("xyz"):
        res[f"com_sim_{ax}"] = fin.com[:, i]
    for i, ax in enumerate("xyz"):
        res[f"com_sim_v{ax}"] = fin.vel[:, i]
    for j, c in enumerate(FORCE_COLUMNS):
        res[c] = fin.forces[:, j]
    for k, s in enumerate("lr"):
        res[f"skate_{s}_contact"] = inputs.contact[:, k].astype(int)
    glob = global_forces(inputs, fin.forces)
    for s in "lr":
        for i, ax in enumerate("xyz"):
            res[f"skate_{s}_force_{ax}"] = glob[s][:, i]
    if final != "unoptimized":
        uo = approaches["unoptimized"]
        for i, ax in enumerate("xyz"):
            res[f"unopt_com_sim_{ax}"] = uo.com[:, i]
        for j, c in enumerate(FORCE_COLUMNS):
            res[f"unopt_{c}"] = uo.forces[:, j]
    return res


def simulate(inputs: GrfInputs, params: PointMassParams, *, optimize: bool = False,
             ga: ga.GASettings = ga.GASettings(), workers: int = 1, drag=None,
             show_progress: bool = False) -> GrfResult:
    """Run the unoptimised approach and, with ``optimize``, the genetic algorithm.

    Parameters
    ----------
    inputs : GrfInputs
    params : PointMassParams
    optimize : bool
        Also run the optimised approach (GA of Table 6); the table then holds
        its forces and COM, and the unoptimised ones as ``unopt_*``.
    ga : skatesim.grf.ga.GASettings
        Table 6 settings and seed.
    workers : int
        Threads for the GA's candidate evaluations (same result for any value).
    drag : callable, optional
        Air-drag law replacing the default quadratic one (eq. 9 is pluggable):
        velocity (…, N, 3) -> force (…, N, 3), N; give it a ``describe()``
        method for the summary.
    show_progress : bool
        Progress bar of the GA on standard error.

    Returns
    -------
    GrfResult
    """
    from ..progress import ProgressBar

    settings = ga
    law = drag_law(params, drag)
    approaches = {"unoptimized": unoptimized(inputs, params, drag=law)}
    diagnostics = {"approaches": ["unoptimized"], "final": "unoptimized"}
    message = "unoptimised approach (default force curves, eq. 12)"
    if optimize:
        bar = ProgressBar(settings.maxgen, label="genetic algorithm", enabled=show_progress)
        opt = optimized(inputs, params, settings, callback=lambda g, f: bar.update(g, f"best fitness {f:.3g}"),
                        workers=workers, drag=law)
        bar.close(opt.info["stopped"])
        approaches["optimized"] = opt
        info = {k: v for k, v in opt.info.items() if k != "history"}
        diagnostics = {"approaches": ["unoptimized", "optimized"], "final": "optimized",
                       "genetic_algorithm": {**info, "seed": settings.seed}}
        message = f"optimised approach (genetic algorithm, Table 6): {opt.info['stopped']}"
    final = "optimized" if optimize else "unoptimized"
    return GrfResult(t=inputs.time, approaches=approaches, final=final,
                     columns=_result_columns(inputs, approaches, final), drag=law, params=params,
                     energy=energy_balance(inputs, params, approaches[final], law),
                     diagnostics=diagnostics, success=True, message=message)


#: Units of the error measures of :func:`compare` by variable.
_ERROR_UNITS = {v: ("m/s" if "_v" in v else "m") for v in _ERROR_VARS}
_COMPARE_COLUMNS = ("unit", "R", "RMSE", "bias", "E", "E_percent", "characteristic",
                    "rmse_pct_bw", "max_abs_pct_bw", "bias_pct_bw")


def compare(result: GrfResult, inputs: GrfInputs) -> Comparison:
    """Error measures of the final approach against the filtered measured COM.

    One row per variable: ``com_x ... com_vz`` with ``R`` (mean absolute
    residual, eq. 19), ``RMSE``, ``bias`` (mean of simulated − measured), ``E``
    (eq. 17, fraction), ``E_percent`` and the ``characteristic`` value; when
    the trial has forces (measured, or the truth of a virtual trial) also
    ``skate_l_normal ... skate_r_lateral`` with ``R``, ``RMSE``, ``bias`` in N
    and the RMS, largest and mean error in % body weight. The objective is the
    eq. 18 fitness, ``E(x) + E(y) + E(z)``.
    """
    fin = result.approach
    err = fin.errors
    sim = np.concatenate([fin.com, fin.vel], axis=1)
    meas = np.concatenate([inputs.com, inputs.vel], axis=1)
    rows = {}
    for j, v in enumerate(_ERROR_VARS):
        e = sim[:, j] - meas[:, j]
        rows[v] = {"unit": _ERROR_UNITS[v], "R": err["R"][v], "RMSE": float(np.sqrt(np.mean(e ** 2))),
                   "bias": float(np.mean(e)), "E": err["E"][v], "E_percent": 100 * err["E"][v],
                   "characteristic": err["characteristic"][v]}
    fe = None
    if inputs.measured_forces is not None:
        fe = force_errors(fin.forces, inputs.measured_forces, result.params.weight)
        e = fin.forces - inputs.measured_forces
        for j, c in enumerate(FORCE_COLUMNS):
            rows[c] = {"unit": "N", "R": float(np.mean(np.abs(e[:, j]))), "RMSE": fe[c]["rmse_N"],
                       "bias": float(np.mean(e[:, j])), "rmse_pct_bw": fe[c]["rmse_pct_bw"],
                       "max_abs_pct_bw": fe[c]["max_abs_pct_bw"], "bias_pct_bw": fe[c]["bias_pct_bw"]}
    table = pd.DataFrame.from_dict(rows, orient="index").reindex(columns=list(_COMPARE_COLUMNS))
    table.index.name = "variable"
    details = {"approach": result.final, "J_percent": err["J"], "fitness_eq18": err["fitness"],
               "force_error_vs_measured": fe}
    return Comparison(table=table, objective=err["fitness"], objective_name="fitness (Zhu et al. eq. 18)",
                      details=details)


def _approach_summary(a: Approach, inputs: GrfInputs, params: PointMassParams) -> dict:
    d = {"R": a.errors["R"], "R_units": a.errors["R_units"], "E": a.errors["E"],
         "E_percent": {k: 100 * v for k, v in a.errors["E"].items()}, "J": a.errors["J"],
         "fitness_eq18": a.errors["fitness"], "characteristic": a.errors["characteristic"],
         "peak_force_pct_bw": {c: float(100 * np.max(a.forces[:, j]) / params.weight)
                               for j, c in enumerate(FORCE_COLUMNS)}}
    if inputs.measured_forces is not None:
        d["force_error_vs_measured"] = force_errors(a.forces, inputs.measured_forces, params.weight)
    return d


# --------------------------------------------------------------------------- the model object
class PointMassGrf(ModelBase):
    """The ``point-mass-grf`` model object (:class:`skatesim.models.base.Model`; Zhu et al.).

    Examples
    --------
    >>> import skatesim
    >>> a = skatesim.analyze(skatesim.example("speed-skating-markerless"), model="point-mass-grf")  # doctest: +SKIP
    >>> a.comparison.objective          # eq. 18 fitness of the unoptimised approach  # doctest: +SKIP
    """

    name = NAME
    Params = PointMassParams
    references = ("zhu",)
    report = "markerless"
    example = "speed-skating-markerless"
    description = "point mass at the body COM, skate forces from markerless kinematics (Zhu et al.)"

    # The contract -------------------------------------------------------
    def inputs_from(self, trial, *, params: PointMassParams | None = None, span: float = 0.3,
                    segments: str = "de-leva", ds_min: float = 1 / 15, ds_max: float = 1 / 5,
                    stroke_span: float = 0.2) -> GrfInputs:
        """:func:`inputs_from`; ``params`` default: the defaults with the trial's mass."""
        if params is None:
            params, _ = resolve_params(None, trial.metadata)
        return inputs_from(trial, params, span=span, segments=segments, ds_min=ds_min, ds_max=ds_max,
                           stroke_span=stroke_span)

    def simulate(self, inputs: GrfInputs, params: PointMassParams, *, optimize: bool = False,
                 ga: ga.GASettings = ga.GASettings(), workers: int = 1, drag=None,
                 show_progress: bool = False) -> GrfResult:
        """:func:`simulate`."""
        return simulate(inputs, params, optimize=optimize, ga=ga, workers=workers, drag=drag,
                        show_progress=show_progress)

    def compare(self, result: GrfResult, inputs: GrfInputs) -> Comparison:
        """:func:`compare` (the eq. 18 fitness of the final approach, force errors if measured)."""
        return compare(result, inputs)

    def tables(self, inputs: GrfInputs, result: GrfResult) -> dict:
        """``measured`` (filtered COM, its derivatives, raw COM, the trial's forces) and ``inputs``
        (blade and knee angles, blade-front distance, contact) DataFrames with units."""
        t = inputs.time
        meas = {"time": t}
        for i, ax in enumerate("xyz"):
            meas[f"com_{ax}"] = inputs.com[:, i]
            meas[f"com_v{ax}"] = inputs.vel[:, i]
            meas[f"com_a{ax}"] = inputs.acc[:, i]
            if inputs.com_raw is not None:
                meas[f"com_raw_{ax}"] = inputs.com_raw[:, i]
        if inputs.measured_forces is not None:
            for j, c in enumerate(FORCE_COLUMNS):
                meas[c] = inputs.measured_forces[:, j]
        inp = {"time": t, **{k: v for k, v in inputs.angles.items()}, **inputs.extra}
        for k, s in enumerate("lr"):
            inp[f"skate_{s}_contact"] = inputs.contact[:, k]
        return {"measured": with_units(pd.DataFrame(meas)), "inputs": with_units(pd.DataFrame(inp))}

    def summarize(self, trial, inputs: GrfInputs, params: PointMassParams, provenance: dict, result: GrfResult,
                  comparison: Comparison, settings: dict) -> dict:
        """The model's part of ``summary.json``: drag law, settings, strokes, approaches (Table 2),
        force parameters (Table 3), the GA run and the error reduction."""
        approaches = result.approaches
        uo = approaches["unoptimized"]
        drag = result.drag
        strokes = [{"stroke": i + 1, "side": s.side, "t_on": s.t_on, "t_off": s.t_off,
                    "duration": s.t_off - s.t_on, "curve_on": s.curve_on, "curve_off": s.curve_off,
                    "truncated": bool(s.curve_on != s.t_on or s.curve_off != s.t_off)}
                   for i, s in enumerate(inputs.strokes)]
        out = {
            "drag_law": drag.describe() if hasattr(drag, "describe") else repr(drag),
            "settings": {**inputs.settings, "force_curves": "half-cosine through the Table 4 characteristic "
                         f"points, mid-stroke normal dip {curves.DIP:g} x mean peak (docs/models/point-mass-grf.md)",
                         "table4": curves.TABLE4, "force_solve_pull_per_N2": REG},
            "input": inputs.source,
            "strokes": strokes,
            "stroke_events": inputs.events.to_dict(),
            "mean_speed_measured": float(np.mean(inputs.vel[:, 0])),
            "approaches": {name: _approach_summary(a, inputs, params) for name, a in approaches.items()},
            "unoptimized_parameters": curves.table3(uo.params, inputs.strokes),
            "energy": result.energy,
            "warnings": list(inputs.events.warnings),
        }
        if "optimized" in approaches:
            opt = approaches["optimized"]
            out["optimized_parameters"] = curves.table3(opt.params, inputs.strokes)
            out["genetic_algorithm"] = {k: v for k, v in opt.info.items() if k != "history"}
            out["genetic_algorithm"]["best_fitness_history"] = opt.info["history"]
            j_uo, j_o = uo.errors["J"], opt.errors["J"]
            out["error_reduction_percent"] = float(100 * (j_uo - j_o) / j_uo) if j_uo > 0 else None
        return out


#: The ``point-mass-grf`` model (registered in :data:`skatesim.models.MODELS`).
MODEL = PointMassGrf()
