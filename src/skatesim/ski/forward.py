"""Model ``ski-leg-forward`` (Bruzzo et al. 2013): the skier's centre of mass over many strides.

Three rigid bodies (Bruzzo et al. 2013 eq. 1): the **ski** (body 1), the **lower
leg** (body 2) and the **upper leg + upper body** (body 3), joined by a
spherical ankle and a *prismatic* knee (the leg is a telescoping strut whose
length is the leg extension). The leg's motion relative to the ski is
prescribed; the prescribed push-off force and the snow friction and air drag
drive the one remaining degree of freedom, the glide of the ski along its
line. Strides alternate between the left and the right leg, and the sign of
the skating angle with them.

======  =================================================  ====================================================
eqs     Bruzzo et al. 2013                                 here
======  =================================================  ====================================================
C1      ``R_3^1 - f_3^1(t)`` (eq. 3)                       ``PointOnSurface`` (level track, ``f = 0``)
C2      ``R_1^1 sin phi^1 - R_2^1 cos phi^1`` (eq. 4)      ``PointOnLine`` at the skating angle ``±phi_s``
C3-C5   ski ZXZ angles constant (eqs. 5-7)                 ``PrescribedAngles (±phi_s, 0, 0)`` (ZXZ)
C6-C8   spherical ankle (eq. 8)                            ``Spherical``
C9-13   prismatic knee (eqs. 9-13)                         ``Prismatic`` along the leg axis (body z)
C14     ``l_ex(t) = |R_3 - R_1|`` (eq. 14)                 ``PrescribedDistance`` ski origin - hip
C15-17  global trajectory of body 2's origin (eqs. 15-17)  lower-leg orientation relative to the ground (below)
======  =================================================  ====================================================

**C15-C17 as printed cannot be used.** Prescribing the *global* trajectory
of body 2's origin fixes where the knee is in space; with the ankle on the
ski's line and the shank's length fixed, that fixes the ski's position too,
so the travel would be an input and the remaining degree of freedom an
unphysical spin of the leg about its own axis. (Prescribing the origin
relative to the ski instead gives only two independent equations, because
the origin's distance from the ankle is fixed, and leaves the spin free.)
What the constraints are meant to do - "constraining the relative
orientation of the second and first body", "the leg rotation about the axis
representing the travel direction" - is done here by prescribing the lower
leg's three ZXY Euler angles: heading 0 (the leg's plane faces the travel
direction), roll ``theta^2(t)`` about the travel direction and pitch
``psi^2(t)`` forward. That fixes the knee's trajectory relative to the ankle
and all three rotations, and leaves the glide as the one degree of freedom.
The legs use ZXY (the sequence of Bruzzo et al. (Sports Engineering))
because ZXZ is singular for a vertical leg; the ski keeps Bruzzo et al.
2013's ZXZ (fixed at its singular ``phi2 = 0``, which the mechanics core
handles).

Forces (eqs. 18-23): gravity; the push-off force ``F(t)`` in body 3's frame
along the leg (body +z, ankle -> hip) at body 3's COM (eq. 23,
``A^3 F_push``); the snow friction ``F_fr(t)`` on the ski along its body
x axis against its glide (eq. 22, ``A^1 F_friction``); air drag ``1/2 rho
C_d A |v| v`` at body 3's COM. ``F`` and ``F_fr`` are prescribed time
profiles (the paper takes them from the binding measurements and fits them
with eq. 19); the bundled case uses the representative profiles of
:func:`representative_profiles`.

Data flow (:class:`skatesim.models.base.Model`): a trial of one stride with
:data:`TRIAL_COLUMNS` -> :func:`inputs_from` (the free-w Fourier fit of
eq. 19 of every profile, :mod:`skatesim.ski.fitting`) -> :func:`simulate`
(``params.strides`` alternating strides, :class:`ForwardResult`) ->
``MODEL.compare`` (the travel velocity against a measured COM velocity
``com_vx`` / ``com_x`` of the trial, if it has one). The bundled example
``ski-skating-bruzzo2013`` is one representative stride at 1 kHz with
Tables 1-2 in its sidecar.

Stride switches: at the end of each stride the other leg lands. The new
ski is placed so that the hip continues from where it was (the profiles
return the hip height to its start value), and the velocities are those of
a plastic touchdown: the skier's linear momentum along the new ski's line
is kept, the momentum across it and vertically is taken by the snow, and
the prescribed relative velocities of the new stride start (an impulsive
projection onto the new constraints).

Issue 14: the representative leg roll is read with the thigh's own Table 4
angles (:data:`LEG_READING`); :func:`simulate` reports the asymptote of the
per-stride speeds (:func:`steady_speed`, ``result.steady``) beside the
travel velocity and warns when the snow's normal force is negative
(:func:`snow_normal_check`); :func:`forward_sensitivity` (``sensitivity=True``
of ``MODEL.simulate``) shows how the travel velocity depends on the push
scale, the friction coefficient and the roll range, the inputs the paper
does not print (report section: :mod:`skatesim.report.ski_forward`).

Frame: the paper's global frame (X along the travel, Z up, the ski's line
at ``phi^1`` from X) is the project frame (x forward, y left, z up); a
positive skating angle is the left ski pointing left, so left strides use
``+phi_s`` and right strides ``-phi_s`` with the lower leg's roll and
heading mirrored (:func:`side_sign`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import pandas as pd

from ..errors import ParameterError
from ..models.base import Comparison, ModelBase, ModelResult
from ..mechanics import (
    PointForce, PointOnLine, PointOnSurface, PrescribedAngles, PrescribedDistance, Prismatic, RigidBody,
    Spherical, System, baumgarte_gains, simulate as mech_simulate,
)
from ..mechanics.rotations import rotation_matrix
from . import anthropometry as anth
from .forces import QuadraticDrag
from ..parameters import param, parameter_info, resolve, validate_fields
from .timefunctions import Constant, Linear, Slot

NAME = "ski-leg-forward"
BODIES = ("ski", "lower_leg", "upper_leg")
SKI_SEQUENCE = "ZXZ"
LEG_SEQUENCE = "ZXY"
LEG_AXIS = np.array([0.0, 0.0, 1.0])
ML_AXIS = np.array([0.0, 1.0, 0.0])

__all__ = ["NAME", "ForwardParams", "PARAMETER_INFO", "resolve_params", "ForwardInputs", "ForwardResult",
           "inputs_from", "fit_profiles", "representative_profiles", "representative_inputs", "body_elements",
           "build_system", "simulate", "side_sign", "closed_form_glide", "to_paper_frame", "from_paper_frame",
           "RESULT_COLUMNS", "TRIAL_COLUMNS", "PROFILE_COLUMNS", "MODEL", "SkiLegForward", "LEG_READING",
           "steady_speed", "snow_normal_check", "snow_normal_warning", "forward_sensitivity", "add_forward_summary",
           "SENSITIVITY_FACTORS"]


# --------------------------------------------------------------------------- parameters
_T1, _T2 = "Bruzzo et al. 2013 Table 1", "Bruzzo et al. 2013 Table 2"


@dataclass(frozen=True)
class ForwardParams:
    """Parameters of ``ski-leg-forward`` (SI units; defaults from Bruzzo et al. 2013 Tables 1-2 where it has them).

    Parameters
    ----------
    mass : float
        Skier mass, kg (Table 1: 80).
    upper_leg_length, lower_leg_length : float
        m (Table 1: 0.6, 0.5). The leg extension ``l_ex`` may not exceed
        their sum plus the ankle height.
    phase_time : float
        Duration of one stride (push-off phase), s (Table 2: 0.59), for
        profiles without a time base; a trial's stride spans the trial.
    skating_angle : float
        ``|phi^1|``, rad (Table 2: ±15 deg); left strides ``+``, right ``-``.
    initial_speed : float
        Speed along the first ski's line at ``t = 0``, m/s (Table 2: 0, from rest).
    strides : float
        Number of strides (Table 2: 30); an integer.
    ski_weight : float
        Ski plus binding weight, N (Bruzzo et al. 2013 does not print it;
        Bruzzo et al. (Sports Engineering) Table 2's 24 N for the same equipment).
    drag_coefficient : float
        ``C_d``, - (Bruzzo et al. 2013: 0.5).
    frontal_area : float
        ``A``, m² (not printed: "the rectangular dimensions of the upper
        body"; 0.45 m shoulder width x 0.8 m trunk and head = 0.36 m²).
    air_density : float
        kg/m³ (not printed; Bruzzo et al. (Sports Engineering) Table 2's
        1.316 for the same ski tunnel).
    ankle_height : float
        Ankle above the running surface, m (not printed; 0.10 m).
    g : float
        m/s².
    """

    mass: float = param(80.0, "kg", (30.0, 150.0), _T1, doc="skier mass")
    upper_leg_length: float = param(0.6, "m", (0.2, 1.0), _T1, doc="upper leg (hip - knee)")
    lower_leg_length: float = param(0.5, "m", (0.2, 1.0), _T1, doc="lower leg (knee - ankle)")
    phase_time: float = param(0.59, "s", (0.1, 3.0), _T2,
                              doc="stride duration of profiles without a time base (a trial's span otherwise)")
    skating_angle: float = param(math.radians(15.0), "rad", (0.0, 0.8), _T2 + " (±15 deg)",
                                 doc="ski heading from the travel direction (magnitude)")
    initial_speed: float = param(0.0, "m/s", (0.0, 15.0), _T2, doc="speed along the first ski at t = 0")
    strides: float = param(30.0, "-", (1.0, 1000.0), _T2, doc="number of strides (whole number)")
    ski_weight: float = param(24.0, "N", (1.0, 100.0),
                              "Bruzzo et al. (Sports Engineering) Table 2 (same equipment; Bruzzo et al. 2013 "
                              "does not print it)", doc="weight of ski plus binding")
    drag_coefficient: float = param(0.5, "-", (0.0, 2.0), "Bruzzo et al. 2013 (after its ref. 10)",
                                    doc="air drag coefficient C_d")
    frontal_area: float = param(0.36, "m^2", (0.0, 1.5),
                                "assumed: upper-body rectangle 0.45 m x 0.8 m (Bruzzo et al. 2013 prints no value)",
                                doc="frontal area A")
    air_density: float = param(1.316, "kg/m^3", (0.9, 1.5),
                               "Bruzzo et al. (Sports Engineering) Table 2 (same tunnel; Bruzzo et al. 2013 prints "
                               "no value)", doc="air density")
    ankle_height: float = param(0.10, "m", (0.0, 0.3), "assumed (not printed)", doc="ankle above the running surface")
    g: float = param(9.81, "m/s^2", (9.7, 9.9), "standard", doc="gravitational acceleration")

    def __post_init__(self) -> None:
        validate_fields(self)
        if self.strides != int(self.strides):
            raise ParameterError(f"strides must be a whole number, got {self.strides:g}")

    @property
    def ski_mass(self) -> float:
        """kg."""
        return self.ski_weight / self.g

    @property
    def drag_k(self) -> float:
        """``1/2 rho C_d A``, N s²/m²."""
        return 0.5 * self.air_density * self.drag_coefficient * self.frontal_area


#: Unit, default, physical range and source of every parameter (from the fields).
PARAMETER_INFO = parameter_info(ForwardParams)


def resolve_params(overrides=None, case_values=None, metadata=None):
    """``ForwardParams`` from user overrides, a case's (or trial's) values, the trial's mass and the defaults."""
    return resolve(ForwardParams, None, NAME, overrides, metadata, case_values=case_values)


# --------------------------------------------------------------------------- frames
def side_sign(side: str) -> float:
    """Sign of the skating angle, the leg heading and the roll for a stride of the given leg.

    The profiles are given for a **left** stride (the paper's positive
    skating angle, the left ski pointing left). The right stride is its
    mirror image ``y -> -y``: skating angle, leg heading and roll change
    sign, the pitch does not (:func:`skatesim.ski.inverse.mirror_angles`).

    Returns
    -------
    sign : float
        ``+1`` (left) or ``-1`` (right), the factor of the skating angle,
        the leg heading and the roll.
    """
    if side == "l":
        return 1.0
    if side == "r":
        return -1.0
    raise ParameterError(f"side must be 'l' or 'r', got {side!r}")


def to_paper_frame(xyz, side: str):
    """Project frame -> the paper's frame of a *left* stride (``y -> -y`` for a right stride)."""
    xyz = np.array(xyz, dtype=float)
    if side_sign(side) < 0:
        xyz[..., 1] *= -1.0
    return xyz


def from_paper_frame(xyz, side: str):
    """Inverse of :func:`to_paper_frame` (the same mirror)."""
    return to_paper_frame(xyz, side)


# --------------------------------------------------------------------------- bodies
def body_elements(params: ForwardParams, sex: str = "male") -> dict:
    """Mass, COM and inertia of the three bodies (de Leva 1996 scaled to the skier).

    * ski: ski and binding as a rod along body x (``ski_weight / g``);
    * lower leg: shank along +z from the ankle (origin) plus the foot as a
      point mass at the ankle;
    * upper leg + upper body: origin at the hip, thigh along -z from it,
      the rest of the body (``m`` minus thigh, shank, foot) a point mass at
      the hip.

    Returns
    -------
    dict
        ``{"ski", "lower_leg", "upper_leg"}`` -> MassElement, ``"parts"`` -> masses (kg).
    """
    m, L2, L3 = params.mass, params.lower_leg_length, params.upper_leg_length
    shank = anth.segment_element("shank", m, L2, axis=LEG_AXIS, ml_axis=ML_AXIS, origin_end="distal", sex=sex)
    foot = anth.point_mass(anth.segment_fractions("foot", sex)["mass"] * m, (0.0, 0.0, 0.0), "foot")
    thigh = anth.segment_element("thigh", m, L3, axis=-LEG_AXIS, ml_axis=ML_AXIS, origin_end="proximal", sex=sex)
    upper = anth.point_mass(m - shank.mass - foot.mass - thigh.mass, (0.0, 0.0, 0.0), "upper body")
    ski = anth.rod_element(params.ski_mass, 1.85, (1.0, 0.0, 0.0), "ski and binding")
    return {"ski": ski, "lower_leg": anth.combine([shank, foot], "shank + foot"),
            "upper_leg": anth.combine([thigh, upper], "thigh + upper body"),
            "parts": {"ski and binding": ski.mass, "shank": shank.mass, "foot": foot.mass, "thigh": thigh.mass,
                      "upper body": upper.mass}}


# --------------------------------------------------------------------------- inputs
#: Profile name (of :class:`ForwardInputs`) -> trial column (the model's required signals).
PROFILE_COLUMNS = {"roll": "lower_leg_roll", "pitch": "lower_leg_pitch", "extension": "leg_extension",
                   "push_force": "leg_push_force", "friction_force": "ski_friction_force"}

#: Trial signals the model needs: one stride of the lower leg's roll and pitch (rad), the leg
#: extension ski origin - hip (m), the push-off force along the leg (N) and the snow friction (N).
TRIAL_COLUMNS = tuple(PROFILE_COLUMNS.values())

_UNITS = {"roll": "rad", "pitch": "rad", "extension": "m", "push_force": "N", "friction_force": "N"}


@dataclass(frozen=True, eq=False)
class ForwardInputs:
    """Prescribed profiles of one (left) stride, ``t`` in ``[0, T]`` s from the start of the stride.

    Attributes
    ----------
    roll : callable
        Lower-leg roll ``theta^2(t)`` about the travel direction, rad
        (positive: the hip to the right of the ankle, the foot pushed out
        to the left).
    pitch : callable
        Lower-leg pitch ``psi^2(t)``, rad (positive: the hip ahead of the ankle).
    extension : callable
        Leg extension ``l_ex(t) = |R_3 - R_1|``, ski origin to hip, m.
    push_force : callable
        ``F(t)``, N, along the leg in body 3's frame (pushing the hip away from the ski).
    friction_force : callable
        ``F_fr(t) >= 0``, N, on the ski against its glide.
    fits : dict
        How each profile was obtained (eq. 19 coefficients, Pearson r).
    samples : pandas.DataFrame or None
        The sampled profiles the fits were made from (left-stride convention, for the report).
    source : str
    side : {"l", "r"}
        The leg of the recorded stride (the first simulated stride by default);
        the profiles are stored as a left stride (a right one is mirrored).
    phase_time : float or None
        Stride duration ``T``, s: the trial's span; None: ``params.phase_time``.
    measured : dict
        Measured counterparts in the trial: ``{"travel_velocity": m/s, "travel_velocity_source": column}``.
    notes : dict
    """

    roll: object
    pitch: object
    extension: object
    push_force: object
    friction_force: object
    fits: dict = field(default_factory=dict)
    samples: object = None
    source: str = ""
    side: str = "l"
    phase_time: float | None = None
    measured: dict = field(default_factory=dict)
    notes: dict = field(default_factory=dict)

    def __post_init__(self):
        for name in ("roll", "pitch", "extension", "push_force", "friction_force"):
            if not callable(getattr(self, name)):
                raise ParameterError(f"ForwardInputs.{name} must be a function f(t, deriv=0)")
        side_sign(self.side)
        if self.phase_time is not None and not (np.isfinite(self.phase_time) and self.phase_time > 0):
            raise ParameterError(f"phase_time must be a positive number of seconds, got {self.phase_time!r}")


def fit_profiles(samples: pd.DataFrame, *, n_harmonics: int = 3, source: str = "", side: str = "l",
                 phase_time: float | None = None, measured: dict | None = None,
                 notes: dict | None = None) -> ForwardInputs:
    """:class:`ForwardInputs` from sampled profiles, each fitted with the free-w Fourier series of eq. 19.

    Parameters
    ----------
    samples : pandas.DataFrame
        ``time`` (s from the start of the stride) and ``roll, pitch,
        extension, push_force, friction_force`` (left-stride convention; SI).
    n_harmonics : int, default 3
    source, side, phase_time, measured, notes
        Stored in the inputs (see :class:`ForwardInputs`).
    """
    from .fitting import fit_signal

    t = samples["time"].to_numpy(dtype=float)
    fits, series = {}, {}
    for name in PROFILE_COLUMNS:
        series[name], fits[name] = fit_signal(t, samples[name].to_numpy(dtype=float), n_harmonics,
                                              name=PROFILE_COLUMNS[name], unit=_UNITS[name])
    return ForwardInputs(roll=series["roll"], pitch=series["pitch"], extension=series["extension"],
                         push_force=series["push_force"], friction_force=series["friction_force"],
                         fits=fits, samples=samples, source=source, side=side, phase_time=phase_time,
                         measured=dict(measured or {}), notes={"n_harmonics": int(n_harmonics), **(notes or {})})


def inputs_from(trial, *, n_harmonics: int = 3, side: str | None = None) -> ForwardInputs:
    """The model's inputs from a trial of one stride: the free-w Fourier fit (eq. 19) of every profile.

    Parameters
    ----------
    trial : Trial
        One stride (any rate and duration; ``t = 0`` at its first sample)
        with :data:`TRIAL_COLUMNS`; optionally a measured ``com_vx`` (m/s)
        or ``com_x`` (m) of the skier's centre of mass for the comparison of
        the travel velocity.
    n_harmonics : int, default 3
        Harmonics of each fit (Bruzzo et al. 2013: 3).
    side : {"l", "r"}, optional
        The leg of the stride; default the metadata's ``side``, else ``"l"``.
        A right stride is mirrored into the left-stride convention (roll
        negated); the simulation starts with that leg.

    Returns
    -------
    ForwardInputs

    Raises
    ------
    MissingSignalError
        The trial lacks profile columns (all missing ones are named).
    UnitsError
        Angles beyond 2 pi (degrees).
    ParameterError
        A negative leg extension or friction force.
    """
    from .trials import check_angles, pushing_side, record_times

    trial.require(*TRIAL_COLUMNS, model=NAME)
    check_angles(trial, ("lower_leg_roll", "lower_leg_pitch"), NAME)
    side = pushing_side(side, trial.metadata)
    t0, tau, span = record_times(trial)
    data = {name: np.asarray(trial[col], dtype=float) for name, col in PROFILE_COLUMNS.items()}
    if np.any(data["extension"] <= 0):
        raise ParameterError(f"model {NAME}: leg_extension of trial {trial.name!r} must be positive (m)")
    if np.any(data["friction_force"] < 0):
        raise ParameterError(f"model {NAME}: ski_friction_force of trial {trial.name!r} must be >= 0 (N, the "
                             "magnitude of the friction against the glide)")
    if side == "r":
        data["roll"] = -data["roll"]
    samples = pd.DataFrame({"time": tau, **data})
    measured = {}
    if "com_vx" in trial:
        measured = {"travel_velocity": float(np.mean(trial["com_vx"])), "travel_velocity_source": "mean of com_vx"}
    elif "com_x" in trial:
        x = trial["com_x"]
        measured = {"travel_velocity": float((x[-1] - x[0]) / span),
                    "travel_velocity_source": "(com_x[-1] - com_x[0]) / duration"}
    notes = {"side": side, "t0": t0, "span": span, "sample_rate": float(trial.sample_rate),
             "samples": trial.n_samples,
             "fit": "free-w Fourier series (Bruzzo et al. 2013 eq. 19, cos-first), skatesim.ski.fitting.fit_signal",
             "frame": "right stride mirrored into the left-stride convention (roll negated)" if side == "r"
             else "left stride"}
    return fit_profiles(samples, n_harmonics=n_harmonics, side=side, phase_time=span, measured=measured, notes=notes,
                        source=f"trial {trial.name!r}: one stride fitted with the free-w Fourier series of eq. 19 "
                               f"({int(n_harmonics)} harmonics)")


#: Representative resultant leg force of one push, (phase fraction, force / body weight): a skating
#: resultant as Bruzzo et al. (Sports Engineering) describe their measured one - a touch-down peak,
#: a valley while gliding, a dwell, the push peak at 85 % of the phase (0.47 of 0.55 s), the mean
#: near the body weight.
PUSH_SHAPE = ((0.0, 0.55), (0.1, 0.95), (0.22, 1.1), (0.4, 0.9), (0.5, 0.82), (0.64, 0.88), (0.75, 1.1),
              (0.85, 1.35), (0.93, 1.15), (1.0, 0.6))

#: Snow friction coefficient of the representative friction profile ``mu F(t) cos(roll) cos(pitch)``
#: (Myklebust, Losnegard and Hallén 2022: 0.022-0.029 measured in V2 skating; reference README).
FRICTION_MU = 0.025

#: Hip height dip during the stride, m: ``H(tau) = H0 - DIP sin^2(pi tau)``.
HIP_DIP = 0.05

#: Fraction of the full leg (shank + thigh) used at lift-off (the leg nearly straight).
LIFT_OFF_EXTENSION = 0.97


#: Default reading of the thigh for the representative leg direction
#: (:func:`skatesim.ski.cases.bruzzo2016_leg_direction`): the thigh's own Table 4 angles.
LEG_READING = "thigh"


def _sports_engineering_leg_direction(knee: str = LEG_READING, n: int = 1101):
    """Roll and pitch of the ankle -> hip line of the Bruzzo et al. (Sports Engineering) case (Tables 3-4,
    kinematics only; :func:`skatesim.ski.cases.bruzzo2016_leg_direction`). Returns ``tau``, roll, pitch (rad).
    """
    from .cases import bruzzo2016_leg_direction

    return bruzzo2016_leg_direction(knee, n)


def representative_profiles(params: ForwardParams, *, rate: float = 1000.0, knee: str = LEG_READING,
                            push_scale: float = 1.0, mu: float | None = None,
                            roll_range: float | None = None) -> pd.DataFrame:
    """The documented representative stride of the bundled Bruzzo et al. 2013 case, sampled.

    Bruzzo et al. 2013 drives its model with measured push-off and friction
    forces and measured leg kinematics, none of which it prints. The
    representative stride (``tau = t / T`` the phase fraction, ``T =
    params.phase_time``, sampled at ``rate`` Hz):

    * leg direction: roll and pitch at constant rates from the touch-down
      to the lift-off posture of the ankle-hip line of the Bruzzo et al.
      (Sports Engineering) case (same group, same technique; Tables 3-4
      turned into the hip position, :func:`skatesim.ski.cases.bruzzo2016_leg_direction`).
      Default ``knee="thigh"``, the thigh's own Table 4 angles: roll
      1.7 -> 30.7 deg (range 29.0 deg), pitch -5.7 -> 16.2 deg;
      ``knee="hinge"`` (the former reading, the thigh's roll and heading
      forced to the shank's): roll -11.3 -> 29.0 deg (40.4 deg), pitch
      -6.4 -> 15.0 deg;
    * hip height ``H = H0 - 0.05 sin²(pi tau)`` (a dip while gliding, back
      to the start height at lift-off so that strides join continuously),
      ``H0`` such that the leg is at 97 % of its length at lift-off; the leg
      extension ``l_ex`` follows from ``H`` and the leg direction;
    * push-off force ``F = m g s(tau)``, ``s`` the monotone cubic through
      :data:`PUSH_SHAPE` (touch-down peak, glide valley, dwell, push peak
      at 85 % of the phase as Bruzzo et al. (Sports Engineering) describe
      their measured resultant);
    * friction ``F_fr = 0.025 F cos(roll) cos(pitch)`` (``mu`` times the
      vertical part of the leg force; :data:`FRICTION_MU`).

    Parameters
    ----------
    params : ForwardParams
    rate : float, default 1000
        Sampling rate, Hz (the papers' 1 kHz).
    knee : {"thigh", "hinge"}, default "thigh"
        Reading of the thigh in Tables 3-4 for the leg direction.
    push_scale : float, default 1
        Factor on the push-off force (the friction follows it: ``mu`` times
        the vertical part of the leg force).
    mu : float, optional
        Friction coefficient of the friction profile; default :data:`FRICTION_MU`.
    roll_range : float, optional
        Lift-off minus touch-down roll, rad; default the reading's. The roll
        keeps its midpoint; the hip height follows the same rule (97 % of
        the leg at lift-off, the same dip), and the leg extension with it.

    Returns
    -------
    pandas.DataFrame
        ``time`` (s), ``roll``, ``pitch`` (rad), ``extension`` (m),
        ``push_force``, ``friction_force`` (N), ``hip_height`` (m).

    Raises
    ------
    ParameterError
        The profile would over-extend the leg.
    """
    from scipy.interpolate import PchipInterpolator

    T = params.phase_time
    t = np.arange(int(round(T * rate)) + 1) / float(rate)
    tau = t / T
    if not (np.isfinite(push_scale) and push_scale >= 0):
        raise ParameterError(f"push_scale must be a non-negative number, got {push_scale!r}")
    mu = FRICTION_MU if mu is None else float(mu)
    if not (np.isfinite(mu) and mu >= 0):
        raise ParameterError(f"mu must be a non-negative number, got {mu!r}")
    _, roll4, pitch4 = _sports_engineering_leg_direction(knee)
    # constant angular rates between the touch-down and lift-off postures of the Bruzzo et al. (Sports
    # Engineering) case: the simplest profile through the two published postures
    r0, r1 = float(roll4[0]), float(roll4[-1])
    if roll_range is not None:
        mid = 0.5 * (r0 + r1)
        r0, r1 = mid - 0.5 * float(roll_range), mid + 0.5 * float(roll_range)
    roll = r0 + (r1 - r0) * tau
    pitch = pitch4[0] + (pitch4[-1] - pitch4[0]) * tau
    uz = np.cos(roll) * np.cos(pitch)
    ha = params.ankle_height
    leg = params.lower_leg_length + params.upper_leg_length
    H0 = ha + LIFT_OFF_EXTENSION * leg * uz[-1]
    H = H0 - HIP_DIP * np.sin(np.pi * tau) ** 2
    d = (H - ha) / uz                                  # ankle -> hip along the leg
    u = np.column_stack([np.sin(pitch), -np.sin(roll) * np.cos(pitch), uz])
    ext = np.linalg.norm(np.array([0.0, 0.0, ha]) + d[:, None] * u, axis=1)
    if np.max(ext) > leg + ha:
        raise ParameterError("the representative leg extension exceeds the leg length; lengthen the legs")
    shape = PchipInterpolator(*np.array(PUSH_SHAPE).T)
    push = push_scale * params.mass * params.g * shape(tau)
    fric = mu * push * uz
    return pd.DataFrame({"time": t, "roll": roll, "pitch": pitch, "extension": ext, "push_force": push,
                         "friction_force": fric, "hip_height": H})


def representative_inputs(params: ForwardParams, *, n_harmonics: int = 3, rate: float = 1000.0) -> ForwardInputs:
    """:func:`representative_profiles` fitted with eq. 19 (:func:`fit_profiles`): the bundled case's inputs.

    The same as ``MODEL.inputs_from`` of the bundled trial
    ``ski-skating-bruzzo2013`` (which stores these samples), except that the
    stride duration is ``params.phase_time`` rather than the trial's span.
    """
    samples = representative_profiles(params, rate=rate)
    inputs = fit_profiles(samples, n_harmonics=n_harmonics,
                          source="representative profiles (docs/models/ski-leg-forward.md), eq. 19 fits")
    leg = params.lower_leg_length + params.upper_leg_length + params.ankle_height
    if np.max(inputs.extension(samples["time"].to_numpy())) > leg:
        raise ParameterError("the representative leg extension exceeds the leg length; lengthen the legs")
    return inputs


# --------------------------------------------------------------------------- system
class _Compiled:
    def __init__(self, params: ForwardParams):
        self.params = params
        els = body_elements(params)
        self.elements = els
        self.bodies = {
            "ski": RigidBody("ski", els["ski"].mass, els["ski"].inertia, com=els["ski"].com, sequence=SKI_SEQUENCE),
            "lower_leg": RigidBody("lower_leg", els["lower_leg"].mass, els["lower_leg"].inertia,
                                   com=els["lower_leg"].com, sequence=LEG_SEQUENCE),
            "upper_leg": RigidBody("upper_leg", els["upper_leg"].mass, els["upper_leg"].inertia,
                                   com=els["upper_leg"].com, sequence=LEG_SEQUENCE),
        }
        self.ankle_on_ski = np.array([0.0, 0.0, params.ankle_height])
        self.slots = {n: Slot(n) for n in ("heading", "leg_heading", "roll", "pitch", "extension")}
        s = self.slots
        constraints = [
            PointOnSurface("ski", height=0.0, name="snow"),                                        # C1
            PointOnLine("ski", heading=s["heading"], name="track"),                                # C2
            PrescribedAngles("ski", [s["heading"], 0.0, 0.0], name="ski_angles"),                  # C3-C5
            Spherical("ski", self.ankle_on_ski, "lower_leg", (0.0, 0.0, 0.0), name="ankle"),       # C6-C8
            Prismatic("lower_leg", (0.0, 0.0, 0.0), LEG_AXIS, "upper_leg", (0.0, 0.0, 0.0), LEG_AXIS,
                      name="knee"),                                                                 # C9-C13
            PrescribedDistance("ski", (0.0, 0.0, 0.0), "upper_leg", (0.0, 0.0, 0.0), s["extension"],
                               name="extension"),                                                   # C14
            PrescribedAngles("lower_leg", [s["leg_heading"], s["roll"], s["pitch"]], name="leg_angles"),  # C15-C17
        ]
        self.push_fn = None
        self.friction_fn = None
        self.drag = QuadraticDrag("upper_leg", els["upper_leg"].com, params.drag_k)
        forces = [PointForce("upper_leg", self._push, point=els["upper_leg"].com, frame="body", name="push"),
                  PointForce("ski", self._friction, frame="body", name="friction"),
                  PointForce("upper_leg", self.drag, point=els["upper_leg"].com, name="drag")]
        self.system = System([self.bodies[n] for n in BODIES], constraints, forces, gravity=(0.0, 0.0, -params.g))
        self.drag.system = self.system

    def _push(self, t, q, qd):
        return np.array([0.0, 0.0, float(self.push_fn(t))])

    def _friction(self, t, q, qd):
        A = rotation_matrix(q[3:6], SKI_SEQUENCE)
        v = float(qd[0:3] @ A[:, 0])
        return np.array([-float(self.friction_fn(t)) * v / math.sqrt(v * v + 1e-4), 0.0, 0.0])

    def set_stride(self, inputs: ForwardInputs, side: str, skating_angle: float):
        sign = side_sign(side)
        self.slots["heading"].fn = Constant(sign * skating_angle)
        self.slots["leg_heading"].fn = Constant(0.0)
        self.slots["roll"].fn = Linear([(sign, inputs.roll)])
        self.slots["pitch"].fn = inputs.pitch
        self.slots["extension"].fn = inputs.extension
        self.push_fn = inputs.push_force
        self.friction_fn = inputs.friction_force
        return sign


#: Parameters that do not enter the compiled equations (set per run).
_RUNTIME = ("phase_time", "skating_angle", "initial_speed", "strides", "drag_coefficient", "frontal_area",
            "air_density")


def build_system(params: ForwardParams) -> _Compiled:
    """The compiled system for these parameters (cached per process; both legs share it).

    Only the mass and geometry parameters are compiled in; phase time,
    skating angle, speeds, strides and drag are set per run, so changing
    them does not rebuild the system (about 1 s).
    """
    key = dataclasses.replace(params, **{k: PARAMETER_INFO[k]["default"] for k in _RUNTIME})
    comp = _build(key)
    comp.drag.k = params.drag_k
    return comp


@functools.lru_cache(maxsize=8)
def _build(params: ForwardParams) -> _Compiled:
    return _Compiled(params)


# --------------------------------------------------------------------------- closed form
def closed_form_glide(t, v0: float, mass: float, friction: float, k: float):
    """Speed of a glide decelerated by constant friction and quadratic drag: ``M v' = -F - k v²``.

    ``v(t) = sqrt(F/k) tan(atan(v0 sqrt(k/F)) - sqrt(F k) t / M)`` until it
    stops (``k, F > 0``); ``v0 - F t / M`` for ``k = 0``.

    Parameters
    ----------
    t : array_like
        s.
    v0 : float
        m/s.
    mass : float
        kg.
    friction : float
        N.
    k : float
        N s²/m².

    Returns
    -------
    ndarray
        m/s (0 after the stop).
    """
    t = np.asarray(t, dtype=float)
    if k == 0:
        return np.maximum(v0 - friction * t / mass, 0.0)
    if friction == 0:
        return v0 / (1.0 + k * v0 * t / mass)
    a = math.sqrt(friction / k)
    arg = math.atan(v0 / a) - math.sqrt(friction * k) * t / mass
    return np.where(arg > 0, a * np.tan(np.maximum(arg, 0.0)), 0.0)


# --------------------------------------------------------------------------- simulate
#: Leading columns of ``results.csv``.
RESULT_COLUMNS = ("time", "com_x", "com_y", "com_z", "com_vx", "com_vy", "com_vz")


@dataclass(frozen=True, kw_only=True, eq=False)
class ForwardResult(ModelResult):
    """Output of :func:`simulate` (:class:`skatesim.models.base.ModelResult`).

    Attributes
    ----------
    t : ndarray, shape (N,)
        Output times, s (each switch time twice, see ``table``).
    table : pandas.DataFrame
        ``time, com_x, com_y, com_z, com_vx, com_vy, com_vz`` (the skier's
        centre of mass: lower + upper leg bodies, project frame), then
        ``stride``, ``side``, ``{ski,lower_leg,upper_leg}_com_{x,y,z}``,
        ``system_com_*`` and ``system_com_v*`` (with the ski), ``push_force``
        (N, along the leg), ``friction_force`` (N, along the ski's x axis, signed), ``hip_x/y/z``,
        ``ankle_x/y/z``, ``knee_x/y/z`` (top of the shank, ``lower_leg_length`` up the leg axis),
        ``drag_x/y/z``, ``ski_speed``, ``leg_extension``, ``roll``, ``pitch``,
        ``snow_normal``, ``kinetic_energy``, ``push_power``, ``friction_power``,
        ``drag_power``, ``residual_position``, ``residual_velocity``; units in
        ``attrs["units"]``. The touch-down is instantaneous, so each switch
        time appears twice: the last state of the old stride and the first of
        the new one.
    data : pandas.DataFrame
        The same without units.
    travel_velocity : float
        Mean forward COM velocity over the last strides, m/s (:attr:`settings`).
    strides : list of dict
        Per stride: side, start/end time, mean ``com_vx``, kinetic energy before
        and after the touch-down at its start.
    masses : dict
        Body -> mass, kg.
    settings : dict
        Conventions and the travel velocity's definition.
    energy : dict
        Work of push, friction, drag, touch-down losses, kinetic energies, and
        the rest (work of the prescribed motion and gravity), J.
    residuals : dict
        Maximum constraint residuals.
    measured : pandas.DataFrame
        ``time`` only (the model has no measured counterpart on its time base).
    inputs : pandas.DataFrame
        The stride's samples and their eq. 19 fits (``{name}_fit``).
    warnings : list of str
        Includes a line when the snow's normal force is negative (:func:`snow_normal_warning`).
    steady : dict
        The asymptote of the per-stride speeds (:func:`steady_speed`): ``travel_velocity_steady`` m/s,
        ``ratio``, ``uncertainty``, ...
    snow_normal : dict
        :func:`snow_normal_check` of the run (N, s).
    sensitivity : dict or None
        :func:`forward_sensitivity` when asked for (``sensitivity=True``).
    """

    data: pd.DataFrame
    travel_velocity: float
    strides: list
    masses: dict
    settings: dict
    residuals: dict
    measured: pd.DataFrame
    inputs: pd.DataFrame
    warnings: list = field(default_factory=list)
    steady: dict = field(default_factory=dict)
    snow_normal: dict = field(default_factory=dict)
    sensitivity: dict | None = None
    #: ``stride`` is a count (the grammar of skatesim.columns does not know it).
    unit_overrides: ClassVar[dict] = {"stride": "-"}

    def _table(self) -> pd.DataFrame:
        return self.data.copy()


def _check_extension(inputs: ForwardInputs, params: ForwardParams, T: float) -> None:
    """The prescribed leg extension must fit the leg (shank + thigh + ankle height) over the stride."""
    tt = np.linspace(0.0, T, 201)
    ext = np.asarray(inputs.extension(tt), dtype=float)
    leg = params.lower_leg_length + params.upper_leg_length + params.ankle_height
    if np.max(ext) > leg:
        k = int(np.argmax(ext))
        raise ParameterError(f"the leg extension reaches {ext[k]:.3f} m at {tt[k]:.3f} s of the stride, more than the "
                             f"leg allows ({leg:.3f} m = lower_leg_length + upper_leg_length + ankle_height); "
                             "check the extension or set the segment lengths (--set)")


def _momentum(sysm, q, qd, masses):
    return sum(masses[b] * sysm.point_velocity(b, sysm._body[b].com, q, qd) for b in BODIES)


def _stride_start(comp: _Compiled, p: ForwardParams, inputs: ForwardInputs, side: str, hip_xy, P_before):
    """Consistent positions and the plastic-touch-down velocities at the start of a stride."""
    sign = comp.set_stride(inputs, side, p.skating_angle)
    heading = sign * p.skating_angle
    e = np.array([math.cos(heading), math.sin(heading), 0.0])
    leg = np.array([0.0, sign * float(inputs.roll(0.0)), float(inputs.pitch(0.0))])
    A2 = rotation_matrix(leg, LEG_SEQUENCE)
    u = A2 @ LEG_AXIS
    pa = comp.ankle_on_ski
    l0 = float(inputs.extension(0.0))
    pu = float(pa @ u)
    disc = pu * pu - pa @ pa + l0 * l0
    if disc < 0:
        raise ParameterError(f"leg extension {l0:.3f} m is shorter than the ankle height {pa[2]:.3f} m allows")
    d = -pu + math.sqrt(disc)
    hip_rel = pa + d * u
    # the compiled track line runs through the origin, so every stride is simulated with its ski
    # starting at the origin and shifted afterwards by ``offset`` (everything is translation invariant)
    offset = np.array([hip_xy[0] - hip_rel[0], hip_xy[1] - hip_rel[1], 0.0])
    q0 = {"ski": [0.0, 0.0, 0.0, heading, 0.0, 0.0], "lower_leg": [*pa, *leg], "upper_leg": [*hip_rel, *leg]}
    sysm = comp.system
    q, qd_p = sysm.consistent_initial_conditions(q0, None, 0.0)
    J = np.zeros(sysm.n)
    for b in BODIES:
        sl = sysm.body_slice(b)
        J[sl.start:sl.start + 3] = e
    M = sum(comp.bodies[b].mass for b in BODIES)
    masses = {b: comp.bodies[b].mass for b in BODIES}
    s_dot = (float(P_before @ e) - float(_momentum(sysm, q, qd_p, masses) @ e)) / M
    return q, qd_p + s_dot * J, e, offset


def simulate(inputs: ForwardInputs, params: ForwardParams, *, h: float = 5e-3, first_side: str | None = None,
             output_every: int = 2, last_strides: int = 10) -> ForwardResult:
    """Run ``params.strides`` alternating strides from the initial speed.

    Parameters
    ----------
    inputs : ForwardInputs
        Profiles of one left stride (mirrored for right strides).
    params : ForwardParams
    h : float, default 5e-3
        RK4 step, s.
    first_side : {"l", "r"}, optional
        Leg of the first stride; default the inputs' (the trial's) side.
    output_every : int, default 2
        Keep every k-th step in the output.
    last_strides : int, default 10
        The travel velocity is the mean forward COM velocity over the last
        ``min(last_strides, strides // 2)`` strides (at least one), after the
        velocity has settled (Bruzzo et al. 2013: "after the velocity of the skier
        model remained constant").

    Returns
    -------
    ForwardResult
    """
    if not isinstance(inputs, ForwardInputs):
        raise ParameterError(f"inputs must be ForwardInputs, got {type(inputs).__name__}")
    if not isinstance(params, ForwardParams):
        raise ParameterError(f"params must be ForwardParams, got {type(params).__name__}")
    first_side = inputs.side if first_side is None else first_side
    side_sign(first_side)
    T = params.phase_time if inputs.phase_time is None else float(inputs.phase_time)
    _check_extension(inputs, params, T)
    comp = build_system(params)
    sysm = comp.system
    masses = {b: comp.bodies[b].mass for b in BODIES}
    M = sum(masses.values())
    n_strides = int(params.strides)
    alpha, beta = baumgarte_gains(h)
    side = first_side
    hip_xy = np.zeros(2)
    # from rest or with the initial speed along the first ski's line
    sign0 = side_sign(first_side)
    e0 = np.array([math.cos(sign0 * params.skating_angle), math.sin(sign0 * params.skating_angle), 0.0])
    P = M * params.initial_speed * e0
    frames, strides, warnings = [], [], []
    max_res = {"position": 0.0, "velocity": 0.0}
    work = {"push": 0.0, "friction": 0.0, "drag": 0.0}
    ke_loss = 0.0
    ke_prev = 0.5 * M * params.initial_speed**2
    for k in range(n_strides):
        q0, qd0, e, offset = _stride_start(comp, params, inputs, side, hip_xy, P)
        ke0 = sysm.kinetic_energy(q0, qd0)
        res = mech_simulate(sysm, (0.0, T), q0, qd0, method="RK4", h=h, alpha=alpha, beta=beta,
                            output_every=output_every)
        df = _stride_frame(comp, res, k, side, T, offset)
        frames.append(df)            # the switch time appears twice: before and after the touch-down
        for key in max_res:
            max_res[key] = max(max_res[key], res.diagnostics[f"max_residual_{key}"])
        tt = df["time"].to_numpy()
        work["push"] += float(np.trapezoid(df["push_power"], tt))
        work["friction"] += float(np.trapezoid(df["friction_power"], tt))
        work["drag"] += float(np.trapezoid(df["drag_power"], tt))
        strides.append({"stride": k + 1, "side": side, "t_start": k * T, "t_end": (k + 1) * T,
                        "mean_com_vx": float(np.mean(df["com_vx"])),
                        "kinetic_energy_before_touchdown": ke_prev, "kinetic_energy_after_touchdown": ke0,
                        "touchdown_loss": ke_prev - ke0})
        ke_loss += max(ke_prev - ke0, 0.0)
        q_end, qd_end = res.q[-1], res.qd[-1]
        P = _momentum(sysm, q_end, qd_end, masses)
        ke_prev = sysm.kinetic_energy(q_end, qd_end)
        hip_xy = sysm.point_position("upper_leg", (0.0, 0.0, 0.0), q_end)[:2] + offset[:2]
        side = "r" if side == "l" else "l"
    table = pd.concat(frames, ignore_index=True)
    n_last = max(1, min(int(last_strides), n_strides // 2))
    last = table["stride"] > n_strides - n_last
    travel = float(np.mean(table.loc[last, "com_vx"]))
    settings = {
        "travel_velocity_definition": f"mean forward (x) velocity of the skier's COM over the last {n_last} "
                                      f"of {n_strides} strides",
        "baumgarte_alpha": alpha, "baumgarte_beta": beta,
        "euler_sequences": {"ski": SKI_SEQUENCE, "lower_leg": LEG_SEQUENCE, "upper_leg": LEG_SEQUENCE},
        "c15_c17": "lower-leg ZXY angles (heading 0, roll, pitch) prescribed instead of the global "
                   "trajectory of body 2's origin",
        "touchdown": "plastic: skier momentum along the new ski line kept",
        "com_definition": "skier = lower leg + upper leg/upper body (ski excluded)",
        "push_direction": "along the leg (body 3 +z, ankle -> hip) at body 3's COM",
    }
    energy = {"work_push": work["push"], "work_friction": work["friction"], "work_drag": work["drag"],
              "touchdown_losses": ke_loss, "final_kinetic_energy": ke_prev,
              "initial_kinetic_energy": 0.5 * M * params.initial_speed**2}
    # what remains is the work of the rheonomic (prescribed-motion) constraints and of gravity
    energy["work_constraints_and_gravity"] = (energy["final_kinetic_energy"] - energy["initial_kinetic_energy"]
                                            - work["push"] - work["friction"] - work["drag"] + ke_loss)
    measured = pd.DataFrame({"time": table["time"]})
    inp = inputs.samples.copy() if isinstance(inputs.samples, pd.DataFrame) else pd.DataFrame()
    if not inp.empty:
        t_s = inp["time"].to_numpy()
        for name in ("roll", "pitch", "extension", "push_force", "friction_force"):
            inp[f"{name}_fit"] = np.asarray(getattr(inputs, name)(t_s), dtype=float)
    if travel <= 0:
        warnings.append("the skier does not move forward on average")
    snow = snow_normal_check(table, T)
    snow_warning = snow_normal_warning(snow, T)
    if snow_warning:
        warnings.append(snow_warning)
    steady = steady_speed([st["mean_com_vx"] for st in strides])
    steady["per_stride_definition"] = "mean forward COM velocity of each stride (strides[k]['mean_com_vx'])"
    v_inf = steady["travel_velocity_steady"]
    if v_inf is not None and abs(v_inf - travel) > 0.01 * max(abs(travel), 1e-9):
        warnings.append(f"the speed has not settled after {n_strides} strides: the travel velocity {travel:.2f} m/s "
                        f"(last {n_last} strides) is below the steady speed {v_inf:.2f} ± {steady['uncertainty']:.2g} "
                        f"m/s the per-stride speeds approach (gain ratio {steady['ratio']:.3f} per stride; "
                        "travel_velocity_steady)" if v_inf > travel else
                        f"the speed has not settled after {n_strides} strides: the travel velocity {travel:.2f} m/s "
                        f"(last {n_last} strides) is above the steady speed {v_inf:.2f} ± {steady['uncertainty']:.2g} "
                        f"m/s the per-stride speeds approach (ratio {steady['ratio']:.3f}; travel_velocity_steady)")
    settings["first_side"] = first_side
    settings["phase_time"] = T
    diag = {"h": float(h), "method": "RK4", "baumgarte_alpha": alpha, "baumgarte_beta": beta,
            "max_residual_position": max_res["position"], "max_residual_velocity": max_res["velocity"],
            "phase_time": T, "strides": n_strides}
    return ForwardResult(t=table["time"].to_numpy(), data=table, travel_velocity=travel, strides=strides,
                         masses=masses, settings=settings, energy=energy,
                         residuals={"max_position": max_res["position"], "max_velocity": max_res["velocity"]},
                         measured=measured, inputs=inp, warnings=warnings, diagnostics=diag, steady=steady,
                         snow_normal=snow,
                         success=travel > 0, message="" if travel > 0 else "the skier does not move forward")


def _stride_frame(comp: _Compiled, res, k: int, side: str, T: float, offset) -> pd.DataFrame:
    sysm = comp.system
    t, q, qd = res.t, res.q, res.qd.copy()
    n = t.size
    q = q.copy()
    for b in BODIES:                      # back from the stride's local origin
        sl = sysm.body_slice(b)
        q[:, sl.start:sl.start + 2] += offset[:2]
    masses = {b: comp.bodies[b].mass for b in BODIES}
    coms = {b: np.array([sysm.com_position(b, q[i]) for i in range(n)]) for b in BODIES}
    vcoms = {b: np.array([sysm.point_velocity(b, sysm._body[b].com, q[i], qd[i]) for i in range(n)])
             for b in BODIES}
    m23 = masses["lower_leg"] + masses["upper_leg"]
    com = (masses["lower_leg"] * coms["lower_leg"] + masses["upper_leg"] * coms["upper_leg"]) / m23
    vcom = (masses["lower_leg"] * vcoms["lower_leg"] + masses["upper_leg"] * vcoms["upper_leg"]) / m23
    cols = {"time": k * T + t}
    for a, ax in enumerate("xyz"):
        cols[f"com_{ax}"] = com[:, a]
    for a, ax in enumerate("xyz"):
        cols[f"com_v{ax}"] = vcom[:, a]
    cols["stride"] = np.full(n, k + 1)
    cols["side"] = np.full(n, side)
    for b in BODIES:
        for a, ax in enumerate("xyz"):
            cols[f"{b}_com_{ax}"] = coms[b][:, a]
    M = sum(masses.values())
    sc = sum(masses[b] * coms[b] for b in BODIES) / M
    svc = sum(masses[b] * vcoms[b] for b in BODIES) / M
    for a, ax in enumerate("xyz"):
        cols[f"system_com_{ax}"] = sc[:, a]
    for a, ax in enumerate("xyz"):
        cols[f"system_com_v{ax}"] = svc[:, a]
    push = np.array([float(comp.push_fn(ti)) for ti in t])
    fr = np.array([comp._friction(t[i], q[i], qd[i])[0] for i in range(n)])
    drag = np.array([comp.drag(t[i], q[i], qd[i]) for i in range(n)])
    cols["push_force"] = push
    cols["friction_force"] = fr
    for a, ax in enumerate("xyz"):
        cols[f"drag_{ax}"] = drag[:, a]
    ski_sl = sysm.body_slice("ski")
    x_ski = np.array([rotation_matrix(q[i, ski_sl][3:], SKI_SEQUENCE)[:, 0] for i in range(n)])
    v_ski = qd[:, ski_sl][:, :3]
    cols["ski_speed"] = np.sum(v_ski * x_ski, axis=1)
    hip = np.array([sysm.point_position("upper_leg", (0, 0, 0), q[i]) for i in range(n)])
    for a, ax in enumerate("xyz"):
        cols[f"hip_{ax}"] = hip[:, a]
    # ankle and the top of the shank (the telescoping knee has no fixed knee point) for the stick figures
    knee_on_shank = comp.params.lower_leg_length * LEG_AXIS
    for name, point in (("ankle", (0.0, 0.0, 0.0)), ("knee", knee_on_shank)):
        xyz = np.array([sysm.point_position("lower_leg", point, q[i]) for i in range(n)])
        for a, ax in enumerate("xyz"):
            cols[f"{name}_{ax}"] = xyz[:, a]
    cols["leg_extension"] = np.linalg.norm(hip - q[:, ski_sl][:, :3], axis=1)
    leg_sl = sysm.body_slice("lower_leg")
    cols["roll"] = q[:, leg_sl][:, 4]
    cols["pitch"] = q[:, leg_sl][:, 5]
    cols["snow_normal"] = res.reactions["snow"]["ski"].force[:, 2]
    cols["kinetic_energy"] = np.array([sysm.kinetic_energy(q[i], qd[i]) for i in range(n)])
    # powers of the applied forces (for the energy summary)
    up = sysm.body_slice("upper_leg")
    u_leg = np.array([rotation_matrix(q[i, up][3:], LEG_SEQUENCE)[:, 2] for i in range(n)])
    cols["push_power"] = push * np.sum(u_leg * vcoms["upper_leg"], axis=1)
    cols["friction_power"] = fr * cols["ski_speed"]
    cols["drag_power"] = np.sum(drag * vcoms["upper_leg"], axis=1)
    cols["residual_position"] = np.max(np.abs(res.residuals["position"]), axis=1)
    cols["residual_velocity"] = np.max(np.abs(res.residuals["velocity"]), axis=1)
    return pd.DataFrame(cols)


# --------------------------------------------------------------------------- steady speed, snow force
def steady_speed(v, *, n_fit: int = 10) -> dict:
    """Asymptote of a per-stride speed sequence: least-squares fit of ``v_k = v_inf - A r^k``.

    The strides of this model approach their steady state geometrically (each
    stride's gain is a fixed fraction ``r`` of the previous one: the
    touch-down keeps ``cos 30 deg`` of the glide and friction and drag grow
    with the speed), so the asymptote is estimated from the last strides
    rather than read off the last one.

    Method: over the last ``min(n_fit, len(v))`` strides (``k`` their
    indices), ``v_inf`` and ``A`` are linear for a given ``r``; ``r`` is the
    minimiser of the residual sum of squares on ``(0, 1)`` (bounded scalar
    search, then the linear solve). For an exactly geometric sequence this
    is exact. Uncertainty (1 SD): the least-squares standard error of
    ``v_inf`` (Jacobian of the three parameters, residual variance) combined
    with the difference to Aitken's delta-squared of the last three strides
    (both estimate the same limit; they differ where the ratio drifts).

    Parameters
    ----------
    v : array_like, shape (K,)
        Mean speed of each stride, m/s, in order.
    n_fit : int, default 10
        Strides used (the last ones; at least 4 needed).

    Returns
    -------
    dict
        ``travel_velocity_steady`` (m/s, or None), ``ratio`` ``r`` (-),
        ``amplitude`` ``A`` (m/s, at ``k = 0``), ``uncertainty`` (m/s),
        ``aitken`` (m/s), ``last_gain`` (m/s, last stride minus the one
        before), ``strides_used``, ``method``, ``note``.
    """
    from scipy.optimize import minimize_scalar

    v = np.asarray(v, dtype=float)
    out = {"travel_velocity_steady": None, "ratio": None, "amplitude": None, "uncertainty": None,
           "aitken": None, "last_gain": float(v[-1] - v[-2]) if v.size >= 2 else None,
           "strides_used": 0,
           "method": "least-squares fit of v_k = v_inf - A r^k on the last strides (r on (0, 1), then v_inf, A "
                     "linear); uncertainty: its standard error combined with the difference to Aitken's "
                     "delta-squared of the last three strides"}
    n = int(min(max(int(n_fit), 4), v.size))
    if v.size < 4 or not np.all(np.isfinite(v)):
        out["note"] = f"{v.size} strides: at least 4 finite per-stride speeds are needed for the asymptote"
        return out
    k = np.arange(v.size - n, v.size, dtype=float)
    y = v[-n:]
    k0 = k[0]                       # r^(k - k0) keeps the powers of order one

    def solve(r):
        X = np.column_stack([np.ones(n), -r ** (k - k0)])
        coef, *_ = np.linalg.lstsq(X, y, rcond=None)
        return coef, float(np.sum((X @ coef - y) ** 2))

    opt = minimize_scalar(lambda r: solve(r)[1], bounds=(1e-6, 1.0 - 1e-9), method="bounded",
                          options={"xatol": 1e-12})
    r = float(opt.x)
    # the bounded search stops near sqrt(eps) in r; a few Gauss-Newton steps on all three parameters
    # make an exactly geometric sequence come out to rounding
    (v_inf, a0), ssr = solve(r)
    x = np.array([v_inf, a0, r])
    for _ in range(20):
        e = k - k0
        model = x[0] - x[1] * x[2] ** e
        Jg = np.column_stack([np.ones(n), -x[2] ** e, -x[1] * e * x[2] ** np.maximum(e - 1, 0)])
        step, *_ = np.linalg.lstsq(Jg, y - model, rcond=None)
        x_new = x + step
        if not (0.0 < x_new[2] < 1.0):
            break
        ssr_new = float(np.sum((x_new[0] - x_new[1] * x_new[2] ** e - y) ** 2))
        if ssr_new > ssr:
            break
        x, ssr = x_new, ssr_new
        if np.all(np.abs(step) <= 1e-15 * (1.0 + np.abs(x))):
            break
    v_inf, a0, r = (float(c) for c in x)
    # Jacobian of v_inf - a0 r^(k-k0) in (v_inf, a0, r)
    J = np.column_stack([np.ones(n), -r ** (k - k0), -a0 * (k - k0) * r ** np.maximum(k - k0 - 1, 0)])
    dof = max(n - 3, 1)
    s2 = ssr / dof
    try:
        cov = s2 * np.linalg.inv(J.T @ J)
        se = float(math.sqrt(max(cov[0, 0], 0.0)))
    except np.linalg.LinAlgError:
        se = float("inf")
    d1, d2 = v[-2] - v[-3], v[-1] - v[-2]
    aitken = float(v[-1] - d2 * d2 / (d2 - d1)) if abs(d2 - d1) > 1e-15 else float(v[-1])
    unc = float(math.hypot(se, v_inf - aitken))
    out.update({"travel_velocity_steady": float(v_inf), "ratio": r, "amplitude": float(a0 / r ** k0) if r > 0 else None,
                "uncertainty": unc, "aitken": aitken, "strides_used": n})
    if r > 0.98:
        out["note"] = (f"per-stride gain ratio {r:.3f} is close to 1: the speed is far from its steady state, "
                       "the asymptote is an uncertain extrapolation (run more strides)")
    else:
        out["note"] = (f"the per-stride gain shrinks by a factor {r:.3f} each stride; remaining gain after the "
                       f"last stride {float(v_inf - v[-1]):+.3f} m/s")
    return out


def snow_normal_check(table: pd.DataFrame, T: float) -> dict:
    """Where the snow's normal force on the ski is negative (the snow would have to pull the ski down).

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`simulate`'s table (``time``, ``stride``, ``snow_normal`` N).
    T : float
        Stride duration, s.

    Returns
    -------
    dict
        ``mean``, ``min`` (N), ``t_min`` (s of the run), ``phase_min`` (s
        from its stride's start), ``negative_strides`` (count of strides
        with a negative value), ``strides``, ``negative_fraction`` (of the
        simulated time, -), ``negative_windows_last_stride`` (``[t0, t1]`` s from
        the stride's start of each run of negative values in the last stride).
    """
    t = table["time"].to_numpy(dtype=float)
    N = table["snow_normal"].to_numpy(dtype=float)
    stride = table["stride"].to_numpy()
    neg_time, total = 0.0, 0.0
    neg_strides = 0
    for s in np.unique(stride):
        m = stride == s
        ts, ns = t[m], N[m]
        total += ts[-1] - ts[0]
        # time-weighted share below zero (trapezoid of the indicator on the output grid)
        ind = (ns < 0).astype(float)
        neg_time += float(np.sum(0.5 * (ind[1:] + ind[:-1]) * np.diff(ts)))
        neg_strides += int(np.any(ns < 0))
    from ..gaps import runs

    k = int(np.argmin(N))
    last = stride == stride[-1]
    tl, nl = t[last] - t[last][0], N[last]
    windows = [[float(tl[a]), float(tl[b - 1])] for a, b in runs(nl < 0)]
    return {"mean": float(np.mean(N)), "min": float(N[k]), "t_min": float(t[k]),
            "phase_min": float(t[k] - (stride[k] - 1) * T), "negative_strides": neg_strides,
            "strides": int(np.unique(stride).size),
            "negative_fraction": float(neg_time / total) if total > 0 else 0.0,
            "negative_windows_last_stride": windows}


def snow_normal_warning(check: dict, T: float) -> str | None:
    """One line when :func:`snow_normal_check` found a negative snow normal force; None otherwise."""
    if check["min"] >= 0:
        return None
    w = check["negative_windows_last_stride"]
    where = ("in the last stride over " + ", ".join(f"{a:.3f}-{b:.3f} s" for a, b in w) + f" of its {T:.3f} s"
             if w else "not in the last stride")
    return (f"the snow's normal force on the ski is negative (the ski would lift off; the model holds it on the "
            f"snow) in {check['negative_strides']} of {check['strides']} strides, "
            f"{100 * check['negative_fraction']:.0f} % of the time, down to {check['min']:.0f} N "
            f"(at {check['phase_min']:.3f} s of a stride; mean {check['mean']:.0f} N), {where}: the prescribed push "
            "along the leg and the leg's motion pull the ski up harder than gravity holds it down, so those parts "
            "of the strides are not physical for a gliding ski")


# --------------------------------------------------------------------------- sensitivity
#: Values of the sensitivity sweep, relative to the defaults (one parameter at a time).
SENSITIVITY_FACTORS = {"push_scale": (0.8, 1.2), "mu": (0.6, 1.4), "roll_range": (0.8, 1.2)}


class _Scaled:
    """``c * f(t, ...)`` for a prescribed profile (keeps ``f``'s call signature, derivatives too)."""

    def __init__(self, f, c: float):
        self.f, self.c = f, float(c)

    def __call__(self, t, *args, **kwargs):
        return self.c * np.asarray(self.f(t, *args, **kwargs), dtype=float)


def _effective_mu(samples: pd.DataFrame) -> float:
    """``sum F_fr / sum F cos(roll) cos(pitch)``: the friction coefficient the samples imply (0 without push)."""
    nz = samples["push_force"].to_numpy() * np.cos(samples["roll"].to_numpy()) * np.cos(samples["pitch"].to_numpy())
    den = float(np.sum(nz))
    return float(np.sum(samples["friction_force"].to_numpy()) / den) if den > 0 else 0.0


def _with_roll_range(inputs: ForwardInputs, params: ForwardParams, factor: float) -> ForwardInputs:
    """The inputs with the roll's excursion about its midpoint scaled by ``factor``, the hip height kept.

    The hip height over the stride (from the samples' roll, pitch and
    extension with the ankle at ``ankle_height`` above the binding) and the
    pitch are kept; the leg extension follows from the new roll. The roll
    and the extension are refitted with eq. 19 (same harmonics).
    """
    from .fitting import fit_signal

    s = inputs.samples
    t = s["time"].to_numpy(dtype=float)
    roll, pitch, ext = (s[c].to_numpy(dtype=float) for c in ("roll", "pitch", "extension"))
    ha = params.ankle_height

    def unit(r):
        return np.column_stack([np.sin(pitch), -np.sin(r) * np.cos(pitch), np.cos(r) * np.cos(pitch)])

    u = unit(roll)
    # |ankle + d u| = ext with the ankle at (0, 0, ha): d from the quadratic (the hip beyond the ankle)
    pu = ha * u[:, 2]
    d = -pu + np.sqrt(pu * pu - ha * ha + ext * ext)
    H = ha + d * u[:, 2]
    mid = 0.5 * (roll.min() + roll.max())
    roll_new = mid + factor * (roll - mid)
    u2 = unit(roll_new)
    d2 = (H - ha) / u2[:, 2]
    ext_new = np.linalg.norm(np.array([0.0, 0.0, ha]) + d2[:, None] * u2, axis=1)
    n_h = int(inputs.notes.get("n_harmonics", 3))
    fr, qr = fit_signal(t, roll_new, n_h, name=PROFILE_COLUMNS["roll"], unit="rad")
    fe, qe = fit_signal(t, ext_new, n_h, name=PROFILE_COLUMNS["extension"], unit="m")
    samples = s.copy()
    samples["roll"], samples["extension"] = roll_new, ext_new
    return dataclasses.replace(inputs, roll=fr, extension=fe, samples=samples,
                               fits={**inputs.fits, "roll": qr, "extension": qe})


def forward_sensitivity(inputs: ForwardInputs, params: ForwardParams, *, reference: ForwardResult | None = None,
                        strides: int = 6, h: float = 1e-2, factors: dict | None = None) -> dict:
    """How the travel velocity depends on the inputs Bruzzo et al. 2013 does not print, one at a time.

    Three knobs around the trial's values (:data:`SENSITIVITY_FACTORS`):
    ``push_scale`` (factor on the push-off force alone, the friction profile
    kept, so that each row changes one measured input of the paper; with the
    friction following the load instead, the push's component along the ski,
    17 N on average for the bundled case, is almost cancelled by the 18 N of
    friction it adds), ``mu`` (factor on the friction profile, reported as
    friction / vertical leg force; the
    trial's value is the ratio of its samples, 0.025 for the bundled case)
    and ``roll_range`` (lift-off minus touch-down roll of the leg, rad;
    scaled about its midpoint with the hip height kept and the extension
    recomputed).

    Cost: 30 strides from rest per value would take minutes. Each value is
    instead run for ``strides`` strides at step ``h`` from a **warm start**
    (the first ski gliding at the reference run's steady glide speed), where
    the approach to the steady state is geometric from the first strides;
    ``travel_velocity_steady`` is the :func:`steady_speed` asymptote of
    strides 2..``strides``. ``travel_velocity`` (the analysis' definition:
    the mean over the last strides of ``params.strides`` strides from rest)
    is that asymptote times the reference run's ratio ``travel_velocity /
    travel_velocity_steady`` (0.977 for the bundled case): an approximation
    that assumes the same relative shortfall after 30 strides.

    Parameters
    ----------
    inputs : ForwardInputs
        With ``samples`` (from :func:`inputs_from` / :func:`fit_profiles`).
    params : ForwardParams
    reference : ForwardResult, optional
        The full run with these inputs (its steady speed, travel velocity
        and last glide speed); default: simulated here (``params.strides``
        from rest at ``h``, the slow part).
    strides : int, default 6
        Strides per value (at least 5).
    h : float, default 1e-2
        RK4 step, s.
    factors : dict, optional
        Overrides of :data:`SENSITIVITY_FACTORS` (relative to the trial's values).

    Returns
    -------
    dict
        ``rows``: list of ``{"parameter", "value", "unit", "factor",
        "travel_velocity", "travel_velocity_steady", "ratio", "uncertainty"}``
        (m/s; the trial's value once per parameter, sharing one run);
        ``settings``: strides, ``h``, the warm-start speed, the definitions,
        the check of the default row against the reference, the seconds it took.
    """
    import time as _time

    t_start = _time.perf_counter()
    factors = {**SENSITIVITY_FACTORS, **(factors or {})}
    if not isinstance(inputs.samples, pd.DataFrame) or inputs.samples.empty:
        raise ParameterError("the sensitivity needs the inputs' samples (inputs_from a trial)")
    n_run = max(int(strides), 5)
    if reference is None:
        reference = simulate(inputs, params, h=h, output_every=5)
    v_ref = reference.steady.get("travel_velocity_steady")
    if v_ref is None:
        raise ParameterError("the sensitivity needs a reference run of at least 4 strides (its steady speed)")
    last = reference.data[reference.data["stride"] == reference.data["stride"].iloc[-1]]
    v_last = float(reference.strides[-1]["mean_com_vx"])
    v0 = max(float(last["ski_speed"].iloc[0]) * v_ref / v_last, 0.0) if v_last > 0 else 0.0
    shortfall = float(reference.travel_velocity) / v_ref
    p = dataclasses.replace(params, strides=float(n_run), initial_speed=v0)
    mu0 = _effective_mu(inputs.samples)
    roll = inputs.samples["roll"].to_numpy(dtype=float)
    range0 = float(roll.max() - roll.min())

    def run(inp):
        res = simulate(inp, p, h=h, output_every=5)
        v = np.array([st["mean_com_vx"] for st in res.strides])[1:]     # the first stride is the warm start's
        fit = steady_speed(v, n_fit=v.size)
        vs = fit["travel_velocity_steady"]
        return (None if vs is None else vs * shortfall), vs, fit

    cache = {}

    def row(name, value, unit, factor, make):
        key = "default" if factor == 1.0 else (name, factor)
        if key not in cache:
            cache[key] = run(make())
        tv, tvs, fit = cache[key]
        return {"parameter": name, "value": float(value), "unit": unit, "factor": float(factor),
                "travel_velocity": tv, "travel_velocity_steady": tvs, "ratio": fit["ratio"],
                "uncertainty": fit["uncertainty"]}

    def push(f):
        return lambda: dataclasses.replace(inputs, push_force=_Scaled(inputs.push_force, f))

    def fric(f):
        return lambda: dataclasses.replace(inputs, friction_force=_Scaled(inputs.friction_force, f))

    def rollr(f):
        return lambda: _with_roll_range(inputs, params, f)

    rows = []
    for f in sorted({1.0, *factors["push_scale"]}):
        rows.append(row("push_scale", f, "-", f, push(f)))
    for f in sorted({1.0, *factors["mu"]}):
        rows.append(row("mu", f * mu0, "-", f, fric(f)))
    for f in sorted({1.0, *factors["roll_range"]}):
        rows.append(row("roll_range", f * range0, "rad", f, rollr(f)))
    n_full = int(params.strides)
    return {"rows": rows, "settings": {
        "strides": n_run, "h": float(h), "runs": len(cache), "seconds": _time.perf_counter() - t_start,
        "warm_start_speed": v0, "defaults": {"push_scale": 1.0, "mu": mu0, "roll_range": range0},
        "reference": {"travel_velocity": float(reference.travel_velocity), "travel_velocity_steady": v_ref,
                      "strides": len(reference.strides)},
        "default_row_minus_reference_steady": cache["default"][1] - v_ref if cache["default"][1] is not None
        else None,
        "travel_velocity": f"travel_velocity_steady x {shortfall:.4f} (the reference run's travel velocity after "
                           f"{n_full} strides from rest over its steady speed); an approximation",
        "travel_velocity_steady": f"asymptote of strides 2-{n_run} from a warm start at {v0:.3f} m/s along the "
                                  "first ski (skatesim.ski.forward.steady_speed)",
        "push_scale": "factor on the push-off force alone (the friction profile kept: one input at a time)",
        "mu": "friction / vertical part of the leg force (the trial's: sum F_fr / sum F cos(roll) cos(pitch))",
        "roll_range": "lift-off minus touch-down roll of the lower leg, scaled about its midpoint, the hip height "
                      "kept and the extension recomputed",
    }}


# --------------------------------------------------------------------------- model object
def compare_travel_velocity(result: ForwardResult, inputs: ForwardInputs) -> Comparison:
    """The model's travel velocity against the trial's measured mean COM velocity (``com_vx`` or ``com_x``)."""
    v_m = inputs.measured.get("travel_velocity")
    if v_m is None:
        return Comparison.empty("the trial has no measured centre-of-mass motion (com_vx, m/s, or com_x, m) to "
                                "compare the travel velocity with")
    v = float(result.travel_velocity)
    row = {"unit": "m/s", "model": v, "measured": v_m, "difference": v - v_m,
           "relative_difference": (v - v_m) / v_m if v_m else None,
           "measured_from": inputs.measured.get("travel_velocity_source")}
    df = pd.DataFrame.from_dict({"travel_velocity": row}, orient="index")
    df.index.name = "variable"
    return Comparison(table=df, objective=v - v_m, objective_name="travel velocity, model - measured (m/s)",
                      details={"travel_velocity": row})


def add_forward_summary(summary: dict, result: ForwardResult) -> dict:
    """The keys of issue 14 added to :func:`skatesim.ski.summary.forward_summary`'s dict (a new dict).

    ``travel_velocity_steady`` (m/s, beside ``travel_velocity``) and
    ``travel_velocity_steady_fit`` (:func:`steady_speed`), ``snow_normal``
    (:func:`snow_normal_check`; its warning is already in ``warnings``
    through ``result.warnings``), and, when computed, ``sensitivity`` (rows)
    and ``sensitivity_settings`` (:func:`forward_sensitivity`).
    """
    out = {}
    for key, value in summary.items():
        out[key] = value
        if key == "travel_velocity":
            out["travel_velocity_steady"] = result.steady.get("travel_velocity_steady")
            out["travel_velocity_steady_uncertainty"] = result.steady.get("uncertainty")
    out.setdefault("travel_velocity_steady", result.steady.get("travel_velocity_steady"))
    out["travel_velocity_steady_fit"] = dict(result.steady)
    out["snow_normal"] = dict(result.snow_normal)
    if result.sensitivity is not None:
        out["sensitivity"] = result.sensitivity["rows"]
        out["sensitivity_settings"] = result.sensitivity["settings"]
    return out


class SkiLegForward(ModelBase):
    """The ``ski-leg-forward`` model object (:class:`skatesim.models.base.Model`)."""

    name = NAME
    Params = ForwardParams
    references = ("bruzzo2013",)
    report = "ski"
    example = "ski-skating-bruzzo2013"
    description = "skier's centre of mass over many strides from one prescribed stride (Bruzzo et al. 2013)"
    #: Trial signals the model needs.
    required = TRIAL_COLUMNS

    def inputs_from(self, trial, *, n_harmonics: int = 3, side: str | None = None) -> ForwardInputs:
        return inputs_from(trial, n_harmonics=n_harmonics, side=side)

    def simulate(self, inputs, params, *, h: float = 5e-3, first_side: str | None = None, output_every: int = 2,
                 last_strides: int = 10, sensitivity: bool = False, sensitivity_strides: int = 6) -> ForwardResult:
        """:func:`simulate`; with ``sensitivity=True`` also :func:`forward_sensitivity` (7 warm-started runs
        of ``sensitivity_strides`` strides at h = 10 ms) in ``result.sensitivity``."""
        res = simulate(inputs, params, h=h, first_side=first_side, output_every=output_every,
                       last_strides=last_strides)
        if sensitivity:
            res = dataclasses.replace(res, sensitivity=forward_sensitivity(inputs, params, reference=res,
                                                                           strides=sensitivity_strides))
        return res

    def compare(self, result, inputs) -> Comparison:
        return compare_travel_velocity(result, inputs)

    def tables(self, inputs, result) -> dict:
        """``measured`` (time only) and ``inputs`` (the stride's samples and fits, stride time base)."""
        return {"measured": result.measured, "inputs": result.inputs}

    def summarize(self, trial, inputs, params, provenance, result, comparison, settings) -> dict:
        from .summary import forward_summary
        base = forward_summary(trial, inputs, params, provenance, result, comparison, settings)
        return add_forward_summary(base, result)


#: The ``ski-leg-forward`` model (registered in :data:`skatesim.models.MODELS`).
MODEL = SkiLegForward()
