"""Model ``ski-leg-inverse`` (Bruzzo et al., Sports Engineering): the force a skier's leg exerts on the ski.

Three rigid bodies in absolute coordinates (ZXY Euler angles, eq. 3 of
Bruzzo et al. (Sports Engineering)): the **ski** (body 1, ski plus force
binding), the **lower leg** (body 2, shank, with the foot as a point mass at
the ankle) and the **upper leg** (body 3, thigh, with the rest of the body
as a point mass at the hip, "the upper body mass concentrated at the top of
the upper leg"). 17 constraint equations (appendix 1) leave one degree of
freedom, the ski's glide along its line:

======  ==============================================  ==========================================
eqs     Bruzzo et al. (Sports Engineering)              here
======  ==============================================  ==========================================
C1      ``R_3^1 - f_3^1(t)`` (track height)             ``PointOnSurface``: ``z = v_z t`` (Table 2 rate)
C2      ``R_1^1 sin phi^1 - R_2^1 cos phi^1``           ``PointOnLine`` at the skating angle
C3-C5   ski angles constant                             ``FixedAngles (phi^1, 0, 0)``
C6-C8   spherical ankle                                 ``Spherical``
C9-11   prescribed lower-leg Euler angles (Table 3)     ``PrescribedAngles``
C12-16  revolute knee, axis = body y axes               ``knee="ball"`` (default): ``Spherical`` knee (3) and
C17     printed ``psi^2 - psi^2_fitted`` (= C11)        ``PrescribedAngles`` of the thigh, Table 4 (3);
                                                        ``knee="hinge"``: ``Revolute`` (5) and ``RelativeAngle``
                                                        ``psi^3 - psi^2 = kappa(t)`` (1)
======  ==============================================  ==========================================

The paper's revolute knee makes the thigh's roll and heading equal the
shank's and throws Table 4's ``phi^3``, ``theta^3`` away, but the published
tables are not hinge-consistent (``theta^3 - theta^2`` is 26 deg at
touch-down): the default ball knee prescribes all three thigh angles (still
17 equations and one free motion, the glide) and gives the paper's curve;
the hinge (``knee="hinge"``, with ``kappa = psi^3_fitted - psi^2_fitted``,
the knee rotation about the hinge, :mod:`skatesim.ski.joints`) is kept for
comparison. Forces
(eqs. 18-21): gravity on all bodies, snow friction ``mu N`` on the ski
against its sliding (``N`` the snow's normal reaction, solved together with
the motion, :class:`~skatesim.ski.forces.CoupledSnowFriction`), and air drag
``1/2 rho C_d A |v| v`` on body 3 at its centre of mass. The output is the
ankle reaction: the force the leg exerts on the ski and its global x
(propulsive), y (lateral) and z (vertical) components (Figs. 14-16).

Data flow (:class:`skatesim.models.base.Model`): a trial with the segment
angles (:data:`TRIAL_COLUMNS`, rad) -> :func:`inputs_from` (the free-w
Fourier fit of eq. 22 of every angle, :mod:`skatesim.ski.fitting`) ->
:func:`simulate` (pure dynamics, :class:`InverseResult`) -> ``MODEL.compare``
(Pearson r and Bland-Altman against measured binding forces
:data:`MEASURED_FORCE_COLUMNS`, if the trial has them; add them with
:func:`with_measured_forces`). The bundled example
``ski-skating-bruzzo2016`` is the published case (Tables 3-4 sampled at
500 Hz, Table 2 in its sidecar).

Geometry the paper leaves implicit (chosen so that the Table 3-4 angles
give an anatomically plausible leg; see ``docs/models/ski-leg-inverse.md``):

* ZXY is intrinsic (``A = R_z(phi) R_x(theta) R_y(psi)``, the mechanics
  core's convention);
* the lower leg's segment axis is body **+z** (ankle -> knee), its origin
  at the ankle; the upper leg's segment axis is body **+x** (knee -> hip),
  its origin at the knee. This is the only assignment of body axes for
  which the published angles put the knee above the ankle, the hip above
  the knee and the knee flexed forward (36-43 deg, extending to 20 deg at
  push-off);
* the knee hinge is the common body y axis (C15-C16 as printed);
* the paper's global frame is the project frame (X travel, Y left, Z up),
  and the push is by the **left** leg: a positive skating angle points the
  ski to the left, and the Table 3 roll ``theta^2`` tilts the leg so that
  the foot ends outside (left) of the hip. A right-leg push is the mirror
  image, :func:`mirror_angles`.

Sign of the outputs: ``force_propulsive``, ``force_lateral``,
``force_vertical`` are the global x, y, z components of the force the
**ski exerts on the leg**, i.e. minus the force the leg exerts on the ski
(columns ``leg_on_ski_x/y/z``): so ``force_vertical`` is positive while the
leg presses the ski down (about the body weight), ``force_propulsive``
positive when it drives the skier forward. ``force_resultant`` is the
magnitude of either. Measured binding forces use the same convention.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import pandas as pd
import sympy as sp

from ..errors import ParameterError
from ..mechanics import (
    FixedAngles, PointForce, PointOnLine, PointOnSurface, PrescribedAngles, Revolute, RigidBody, Spherical,
    System, baumgarte_gains, simulate as mech_simulate,
)
from ..mechanics.rotations import rotation_matrix
from ..models.base import Comparison, ModelBase, ModelResult
from ..parameters import param, parameter_info, resolve, validate_fields
from . import anthropometry as anth
from .fitting import fit_signal
from .trials import check_angles, pushing_side, record_times
from .forces import CoupledSnowFriction, QuadraticDrag
from .joints import RelativeAngle
from .timefunctions import Linear, Slot

NAME = "ski-leg-inverse"
SEQUENCE = "ZXY"
BODIES = ("ski", "lower_leg", "upper_leg")

#: Body-frame segment axes and the hinge (see the module docstring).
SHANK_AXIS = np.array([0.0, 0.0, 1.0])
THIGH_AXIS = np.array([1.0, 0.0, 0.0])
HINGE_AXIS = np.array([0.0, 1.0, 0.0])

#: Trial signals the model needs: ZXY Euler angles (rad, project frame) of the pushing leg's
#: lower leg (body 2) and upper leg (body 3), the segment frames of the module docstring.
TRIAL_COLUMNS = ("lower_leg_phi", "lower_leg_theta", "lower_leg_psi",
                 "upper_leg_phi", "upper_leg_theta", "upper_leg_psi")

#: Result columns of the force between leg and ski (force of the ski on the leg, N).
FORCE_COLUMNS = ("force_resultant", "force_propulsive", "force_lateral", "force_vertical")

#: Optional trial columns with measured binding forces (N, same sign convention as FORCE_COLUMNS).
MEASURED_FORCE_COLUMNS = tuple(f"binding_{c}" for c in FORCE_COLUMNS)

#: Optional 0/1 column: 1 where the measured binding forces exist (written by :func:`with_measured_forces`
#: when the measurement covers only part of the trial; the force columns hold 0 elsewhere).
MEASURED_FLAG = "binding_force_flag"

__all__ = ["NAME", "InverseParams", "PARAMETER_INFO", "resolve_params", "InverseInputs", "InverseResult",
           "inputs_from", "with_measured_forces", "body_elements", "build_system", "simulate", "mirror_angles",
           "to_paper_frame", "from_paper_frame", "segment_directions", "RESULT_COLUMNS", "TRIAL_COLUMNS", "KNEES", "check_knee",
           "FORCE_COLUMNS", "MEASURED_FORCE_COLUMNS", "MEASURED_FLAG", "MODEL", "SkiLegInverse"]


# --------------------------------------------------------------------------- parameters
_T2 = "Bruzzo et al. (Sports Engineering) Table 2"


@dataclass(frozen=True)
class InverseParams:
    """Parameters of ``ski-leg-inverse`` (SI units; defaults from Bruzzo et al. (Sports Engineering) Table 2).

    Parameters
    ----------
    mass : float
        Skier mass ``m``, kg (Table 2: 80). The model's leg and upper body
        carry all of it.
    height : float
        Stature, m (Table 2: 1.83); informative only (the segment lengths are
        parameters of their own).
    ski_weight : float
        Weight of ski plus force binding, N (Table 2: 24 N, "skis plus force
        bindings"; used as the mass ``24 / g`` of the one modelled ski).
    upper_leg_length, lower_leg_length : float
        Knee-hip and ankle-knee distances, m (Table 2: 0.4288, 0.4489).
    mu : float
        Snow friction coefficient, - (Table 2 and eq. 20: 0.15).
    drag_coefficient : float
        ``C_d``, - (Table 2: 1).
    frontal_area : float
        ``A_sk``, m² (not printed; 0.5 m², between the semi-squatting and
        upright ``C_d A`` of 0.27 and 0.65 m² of an 80 kg skier,
        ``/work/shared/reference/README.md``).
    air_density : float
        ``rho``, kg/m³ (Table 2: 1.316 at -5 °C).
    track_vertical_rate : float
        Rate of change of the track height, m/s (Table 2: "track vertical
        change 0.28891 m s^-1"; C1 is ``R_3^1 = f_3^1(t)``, a function of time).
    skating_angle : float
        ``phi^1``, rad (Table 2: 16.5 deg); positive: the left ski pointing left.
    duration : float
        Integration time, s (Table 2: 0-0.55 s), for inputs without a time
        base (functions); inputs from a trial span the trial.
    initial_speed : float
        Glide speed of the ski along its line at the start, m/s (not
        printed; 5 m/s, the set-up speed of the trials, section 2.5).
    ankle_height : float
        Height of the ankle joint above the ski's running surface, m (not
        printed; 0.10 m: malleolus height plus boot sole, binding and ski).
    ski_length : float
        Ski length, m (not printed; 1.85 m; only the ski's inertia, which
        does not matter because its orientation is fixed).
    g : float
        Gravitational acceleration, m/s² (9.81, so that ``m g`` = 785 N, the
        weight the paper quotes).
    """

    mass: float = param(80.0, "kg", (30.0, 150.0), _T2, doc="skier mass")
    height: float = param(1.83, "m", (1.2, 2.3), _T2, doc="stature (informative)")
    ski_weight: float = param(24.0, "N", (1.0, 100.0), _T2 + " (skis plus force bindings; mass = weight / g)",
                              doc="weight of ski plus binding")
    upper_leg_length: float = param(0.4288, "m", (0.25, 0.7), _T2, doc="knee-hip distance")
    lower_leg_length: float = param(0.4489, "m", (0.25, 0.7), _T2, doc="ankle-knee distance")
    mu: float = param(0.15, "-", (0.0, 0.5), _T2 + " and eq. 20 (Colbeck: 0.05-0.2)", doc="snow friction coefficient")
    drag_coefficient: float = param(1.0, "-", (0.0, 2.0), _T2 + " and eq. 21", doc="air drag coefficient C_d")
    frontal_area: float = param(0.5, "m^2", (0.0, 1.5),
                                "assumed (not printed): between the C_d A of 0.27 m^2 (semi-squat) and "
                                "0.65 m^2 (upright), reference README", doc="frontal area A_sk")
    air_density: float = param(1.316, "kg/m^3", (0.9, 1.5), _T2 + " (at -5 °C)", doc="air density")
    track_vertical_rate: float = param(0.28891, "m/s", (-2.0, 2.0),
                                       _T2 + " ('track vertical change'; C1 height = rate * t)",
                                       doc="rate of change of the track height")
    skating_angle: float = param(math.radians(16.5), "rad", (-0.8, 0.8), _T2 + " (16.5 deg)",
                                 doc="ski heading from the travel direction (left ski: positive)")
    duration: float = param(0.55, "s", (0.05, 5.0), _T2 + " (integration time 0-0.55 s)",
                            doc="integration time of inputs without a time base (a trial's span otherwise)")
    initial_speed: float = param(5.0, "m/s", (0.0, 15.0),
                                 "assumed (not printed): the 5 m/s set-up speed of the trials (section 2.5)",
                                 doc="glide speed of the ski at the start")
    ankle_height: float = param(0.10, "m", (0.0, 0.3),
                                "assumed (not printed): malleolus height plus boot, binding and ski",
                                doc="ankle joint above the running surface")
    ski_length: float = param(1.85, "m", (0.5, 2.5),
                              "assumed (not printed); only the ski's inertia, irrelevant at fixed orientation",
                              doc="ski length")
    g: float = param(9.81, "m/s^2", (9.7, 9.9), "standard (m g = 785 N as in Bruzzo et al. (Sports Engineering))",
                     doc="gravitational acceleration")

    def __post_init__(self) -> None:
        validate_fields(self)

    @property
    def ski_mass(self) -> float:
        """Ski plus binding mass ``ski_weight / g``, kg."""
        return self.ski_weight / self.g

    @property
    def drag_k(self) -> float:
        """``1/2 rho C_d A``, N s²/m²."""
        return 0.5 * self.air_density * self.drag_coefficient * self.frontal_area


#: Unit, default, physical range and source of every parameter (from the fields).
PARAMETER_INFO = parameter_info(InverseParams)


def resolve_params(overrides=None, case_values=None, metadata=None):
    """``InverseParams`` from user overrides, a case's (or trial's) values, the trial's mass and the defaults.

    Parameters
    ----------
    overrides : dict, optional
        ``{name: value}`` (``--set``), SI; unknown names raise.
    case_values : dict, optional
        ``{name: (value, source)}`` of a paper case (:data:`skatesim.ski.cases.CASES`).
    metadata : dict, optional
        Trial metadata: its ``parameters``, ``mass`` and ``height``
        (:func:`skatesim.parameters.trial_parameters`).

    Returns
    -------
    params : InverseParams
    info : dict
        ``{name: {"value", "unit", "source"}}``.
    """
    return resolve(InverseParams, None, NAME, overrides, metadata, case_values=case_values)


# --------------------------------------------------------------------------- frames
def mirror_angles(phi, theta, psi):
    """ZXY angles of the mirror image in the x-z plane (``y -> -y``): ``(-phi, -theta, psi)``.

    With ``M = diag(1, -1, 1)``, ``M R_z(phi) M = R_z(-phi)``,
    ``M R_x(theta) M = R_x(-theta)`` and ``M R_y(psi) M = R_y(psi)``, so
    ``M A M`` has the angles above, and segment directions along body x
    or z mirror to ``M d``.
    """
    return -np.asarray(phi, float), -np.asarray(theta, float), np.asarray(psi, float)


def to_paper_frame(xyz, side: str):
    """Project-frame vectors (..., 3) -> the paper's frame of a *left* push.

    The frame of Bruzzo et al. (Sports Engineering) is X travel, Y left, Z up, the project frame; the
    published case is a left-leg push. A right-leg push is its mirror image,
    so for ``side="r"`` ``y -> -y``. Inverse of :func:`from_paper_frame`.
    """
    xyz = np.array(xyz, dtype=float)
    if side == "r":
        xyz[..., 1] *= -1.0
    elif side != "l":
        raise ParameterError(f"side must be 'l' or 'r', got {side!r}")
    return xyz


def from_paper_frame(xyz, side: str):
    """The paper's frame (left push) -> project frame for the given leg (``y -> -y`` for ``"r"``)."""
    return to_paper_frame(xyz, side)


def segment_directions(angles_lower, psi_upper, sequence: str = SEQUENCE):
    """Global unit vectors of the shank (ankle -> knee) and thigh (knee -> hip).

    Parameters
    ----------
    angles_lower : array_like, shape (..., 3)
        ``(phi^2, theta^2, psi^2)``, rad.
    psi_upper : array_like, shape (...)
        ``psi^3`` (with the revolute knee ``phi^3 = phi^2``, ``theta^3 = theta^2``).

    Returns
    -------
    shank, thigh : ndarray, shape (..., 3)
    """
    a = np.asarray(angles_lower, dtype=float)
    up = a.copy()
    up[..., 2] = np.asarray(psi_upper, dtype=float)
    return rotation_matrix(a, sequence) @ SHANK_AXIS, rotation_matrix(up, sequence) @ THIGH_AXIS


# --------------------------------------------------------------------------- bodies
def body_elements(params: InverseParams, sex: str = "male") -> dict:
    """Mass, COM and inertia of the three bodies (de Leva 1996 scaled to the skier).

    * ski: ski plus binding as a slender rod along body x, COM at the origin
      (the binding on the running surface);
    * lower leg: shank (de Leva, knee joint centre - lateral malleolus) along
      +z from the ankle, plus the foot as a point mass at the ankle (the foot
      stays on the binding; at the joint point it moves with the ski);
    * upper leg: thigh along +x from the knee, plus the rest of the body
      (``m`` minus thigh, shank and foot of the pushing leg) as a point mass
      at the hip.

    Returns
    -------
    dict
        ``{"ski", "lower_leg", "upper_leg"}`` -> :class:`~skatesim.ski.anthropometry.MassElement`,
        plus ``"parts"`` -> ``{name: mass (kg)}`` of every piece.
    """
    m, L2, L3 = params.mass, params.lower_leg_length, params.upper_leg_length
    shank = anth.segment_element("shank", m, L2, axis=SHANK_AXIS, ml_axis=HINGE_AXIS, origin_end="distal", sex=sex)
    foot_mass = anth.segment_fractions("foot", sex)["mass"] * m
    foot = anth.point_mass(foot_mass, (0.0, 0.0, 0.0), "foot")
    thigh = anth.segment_element("thigh", m, L3, axis=THIGH_AXIS, ml_axis=HINGE_AXIS, origin_end="distal", sex=sex)
    upper_body = anth.point_mass(m - shank.mass - foot.mass - thigh.mass, L3 * THIGH_AXIS, "upper body")
    ski = anth.rod_element(params.ski_mass, params.ski_length, (1.0, 0.0, 0.0), "ski and binding")
    return {"ski": ski,
            "lower_leg": anth.combine([shank, foot], "shank + foot"),
            "upper_leg": anth.combine([thigh, upper_body], "thigh + upper body"),
            "parts": {"ski and binding": ski.mass, "shank": shank.mass, "foot": foot.mass,
                      "thigh": thigh.mass, "upper body": upper_body.mass}}


# --------------------------------------------------------------------------- inputs
@dataclass(frozen=True, eq=False)
class InverseInputs:
    """Prescribed kinematics: ZXY Euler angle functions of the leg bodies in the paper's frame (left push).

    Attributes
    ----------
    lower_leg : tuple of 3 callables
        ``phi^2(tau), theta^2(tau), psi^2(tau)``, rad, ``f(tau, deriv=0)``
        (Table 3), ``tau`` the time from the start of the record, s.
    upper_leg : tuple of 3 callables
        ``phi^3, theta^3, psi^3``, rad (Table 4). With the ball knee (the
        default) all three are prescribed; with ``knee="hinge"`` only
        ``psi^3`` enters (the knee angle ``psi^3 - psi^2``), ``phi^3`` and
        ``theta^3`` then follow from the revolute knee and are kept for comparison.
    side : {"l", "r"}
        Leg to simulate; ``"r"`` mirrors the left-leg functions (:func:`mirror_angles`).
    source : str
        Where the inputs come from.
    t0 : float
        Time of ``tau = 0`` on the trial's clock, s (output times are ``t0 + tau``).
    span : float or None
        Length of the record, s: the simulated window is ``[0, span]``; None
        (functions without a time base): ``params.duration``.
    fits : dict
        Per trial column: the free-w Fourier fit (eq. 22) and its quality (:func:`skatesim.ski.fitting.fit_signal`).
    measured : dict
        Measured binding forces of the trial, ``{"time": (N,) s, column: (N,) N, ...}``
        (:data:`MEASURED_FORCE_COLUMNS`; ``"valid"``: (N,) bool), empty without.
    notes : dict
        How the inputs were made.
    """

    lower_leg: tuple
    upper_leg: tuple
    side: str = "l"
    source: str = ""
    t0: float = 0.0
    span: float | None = None
    fits: dict = field(default_factory=dict)
    measured: dict = field(default_factory=dict)
    notes: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.side not in ("l", "r"):
            raise ParameterError(f"side must be 'l' or 'r', got {self.side!r}")
        if len(self.lower_leg) != 3 or len(self.upper_leg) != 3:
            raise ParameterError("give three Euler angle functions (phi, theta, psi) for each leg body")
        for f in (*self.lower_leg, *self.upper_leg):
            if not callable(f):
                raise ParameterError(f"Euler angle inputs must be functions f(t, deriv=0), got {f!r}")
        if self.span is not None and not (np.isfinite(self.span) and self.span > 0):
            raise ParameterError(f"span must be a positive number of seconds, got {self.span!r}")

    def project_angles(self):
        """The prescribed functions in the project frame: lower-leg angles and the knee angle.

        Returns
        -------
        lower : tuple of 3 callables
            ``phi^2, theta^2, psi^2`` of the simulated leg (mirrored for ``"r"``).
        knee : callable
            ``kappa = psi^3 - psi^2`` (invariant under the mirror).
        upper : tuple of 3 callables
            Measured ``phi^3, theta^3, psi^3`` of the simulated leg.
        """
        s = -1.0 if self.side == "r" else 1.0
        phi2, th2, psi2 = self.lower_leg
        phi3, th3, psi3 = self.upper_leg
        lower = (Linear([(s, phi2)]), Linear([(s, th2)]), psi2)
        upper = (Linear([(s, phi3)]), Linear([(s, th3)]), psi3)
        return lower, Linear([(1.0, psi3), (-1.0, psi2)]), upper


def inputs_from(trial, *, n_harmonics: int = 3, side: str | None = None) -> InverseInputs:
    """The model's inputs from a trial: the free-w Fourier fit (eq. 22) of every segment angle.

    Parameters
    ----------
    trial : Trial
        With :data:`TRIAL_COLUMNS` (ZXY angles of the pushing leg's segments,
        rad, project frame; any rate and duration; the record is one push,
        ``t = 0`` at its first sample) and optionally
        :data:`MEASURED_FORCE_COLUMNS` (N).
    n_harmonics : int, default 3
        Harmonics of each fit (Tables 3-4: 3).
    side : {"l", "r"}, optional
        The pushing leg of the record; default the metadata's ``side``, else
        ``"l"``. A right-leg record is mirrored into the paper's left-push
        frame (:func:`mirror_angles`) and simulated as the right leg.

    Returns
    -------
    InverseInputs

    Raises
    ------
    MissingSignalError
        The trial lacks angle columns (all missing ones are named).
    UnitsError
        Angles beyond 2 pi (degrees).
    """
    trial.require(*TRIAL_COLUMNS, model=NAME)
    check_angles(trial, TRIAL_COLUMNS, NAME)
    side = pushing_side(side, trial.metadata)
    t0, tau, span = record_times(trial)
    ang = {c: np.asarray(trial[c], dtype=float) for c in TRIAL_COLUMNS}
    if side == "r":                      # into the paper's left-push frame
        for seg in ("lower_leg", "upper_leg"):
            p, th, ps = mirror_angles(ang[f"{seg}_phi"], ang[f"{seg}_theta"], ang[f"{seg}_psi"])
            ang[f"{seg}_phi"], ang[f"{seg}_theta"], ang[f"{seg}_psi"] = p, th, ps
    series, fits = {}, {}
    for c in TRIAL_COLUMNS:
        series[c], fits[c] = fit_signal(tau, ang[c], n_harmonics, name=c, unit="rad")
    measured = _measured_forces(trial)
    notes = {"n_harmonics": int(n_harmonics), "side": side, "t0": t0, "span": span,
             "sample_rate": float(trial.sample_rate), "samples": trial.n_samples,
             "fit": "free-w Fourier series (Bruzzo et al. (Sports Engineering) eq. 22, cos-first), "
                    "skatesim.ski.fitting.fit_signal",
             "frame": "right-leg record mirrored into the paper's left-push frame" if side == "r"
             else "left-leg record: the paper's frame",
             "fit_quality": {c: {"pearson_r": f["pearson_r"], "rms": f["rms"], "w": f["w"]} for c, f in fits.items()},
             "measured_forces": sorted(k for k in measured if k.startswith("binding_")),
             "published_series": trial.metadata.get("published_series"),
             "measured_resultant": measured.pop("_resultant_note", None)}
    return InverseInputs(lower_leg=tuple(series[c] for c in TRIAL_COLUMNS[:3]),
                         upper_leg=tuple(series[c] for c in TRIAL_COLUMNS[3:]), side=side,
                         source=f"trial {trial.name!r}: segment angles fitted with the free-w Fourier series "
                                f"of eq. 22 ({int(n_harmonics)} harmonics)",
                         t0=t0, span=span, fits=fits, measured=measured, notes=notes)


# Reading, unit checks and time alignment of measured binding forces: skatesim.ski.measured.
from .measured import _measured_forces, compare_forces, with_measured_forces  # noqa: E402


# --------------------------------------------------------------------------- system
class _Compiled:
    """A compiled system with its input slots and force laws (reused across runs)."""

    def __init__(self, params: InverseParams, side: str, knee: str = "ball"):
        self.params, self.side, self.knee = params, side, knee
        els = body_elements(params)
        self.elements = els
        L2, L3, ha = params.lower_leg_length, params.upper_leg_length, params.ankle_height
        heading = params.skating_angle if side == "l" else -params.skating_angle
        self.heading = heading
        self.line = np.array([math.cos(heading), math.sin(heading), 0.0])
        self.ankle_on_ski = np.array([0.0, 0.0, ha])
        self.knee_on_shank = L2 * SHANK_AXIS
        self.hip_on_thigh = L3 * THIGH_AXIS
        self.bodies = {name: RigidBody(name, els[name].mass, els[name].inertia, com=els[name].com, sequence=SEQUENCE)
                       for name in BODIES}
        self.slots = [Slot(n) for n in ("phi2", "theta2", "psi2")]
        self.knee_slot = Slot("knee angle")
        self.upper_slots = [Slot(n) for n in ("phi3", "theta3", "psi3")]
        t = sp.Symbol("t")
        constraints = [
            PointOnSurface("ski", height=params.track_vertical_rate * t, name="snow"),              # C1
            PointOnLine("ski", heading=heading, name="track"),                                     # C2
            FixedAngles("ski", [heading, 0.0, 0.0], name="ski_angles"),                            # C3-C5
            Spherical("ski", self.ankle_on_ski, "lower_leg", (0.0, 0.0, 0.0), name="ankle"),       # C6-C8
            PrescribedAngles("lower_leg", self.slots, name="lower_leg_angles"),                    # C9-C11
        ]
        if knee == "hinge":
            constraints += [
                Revolute("lower_leg", self.knee_on_shank, HINGE_AXIS, "upper_leg", (0.0, 0.0, 0.0),
                         HINGE_AXIS, name="knee"),                                                  # C12-C16
                RelativeAngle("lower_leg", "upper_leg", 2, self.knee_slot, name="knee_angle"),      # C17
            ]
        else:
            # ball knee: the thigh follows its own three measured angles (Table 4); 3 + 3 equations
            # replace the hinge's 5 + 1, so still 17 in all and one free motion (the glide)
            constraints += [
                Spherical("lower_leg", self.knee_on_shank, "upper_leg", (0.0, 0.0, 0.0), name="knee"),
                PrescribedAngles("upper_leg", self.upper_slots, name="upper_leg_angles"),
            ]
        self.drag = QuadraticDrag("upper_leg", els["upper_leg"].com, params.drag_k)
        self.friction = CoupledSnowFriction("ski", (0.0, 0.0, 0.0), self.line, params.mu, "snow")
        forces = [PointForce("upper_leg", self.drag, point=els["upper_leg"].com, name="drag"),
                  PointForce("ski", self.friction, name="friction")]
        self.system = System([self.bodies[n] for n in BODIES], constraints, forces,
                             gravity=(0.0, 0.0, -params.g))
        self.drag.system = self.system
        self.friction.system = self.system

    def set_inputs(self, lower, knee, upper=None):
        for slot, f in zip(self.slots, lower):
            slot.fn = _Memo(f)
        self.knee_slot.fn = _Memo(knee)
        if upper is not None:
            for slot, f in zip(self.upper_slots, upper):
                slot.fn = _Memo(f)


class _Memo:
    """``f(t, deriv)`` remembering its last scalar values: one RK4 stage asks each prescribed angle for
    the same ``(t, deriv)`` several times (constraint terms, the friction's probing solves); the
    Fourier sums were a third of the run time. Arrays pass through."""

    __slots__ = ("f", "cache")

    def __init__(self, f):
        self.f, self.cache = f, {}

    def __call__(self, t, deriv: int = 0):
        if np.ndim(t):
            return self.f(t, deriv)
        key = (float(t), int(deriv))
        v = self.cache.get(key)
        if v is None:
            if len(self.cache) > 64:
                self.cache.clear()
            v = self.cache[key] = self.f(t, deriv)
        return v


#: Parameters that do not enter the compiled equations (set per run).
_RUNTIME = ("mu", "drag_coefficient", "frontal_area", "air_density", "duration", "initial_speed")


def build_system(params: InverseParams, side: str = "l", knee: str = "ball") -> _Compiled:
    """The compiled 3-body system for these parameters (cached per process; ~0.5 s to build).

    Masses, geometry, skating angle, track and the knee (:data:`KNEES`) are
    compiled in; friction, drag, duration and initial speed are set per run.
    """
    if side not in ("l", "r"):
        raise ParameterError(f"side must be 'l' or 'r', got {side!r}")
    knee = check_knee(knee)
    key = dataclasses.replace(params, **{k: PARAMETER_INFO[k]["default"] for k in _RUNTIME})
    comp = _build(key, side, knee)
    comp.drag.k = params.drag_k
    comp.friction.mu = params.mu
    return comp


@functools.lru_cache(maxsize=8)
def _build(params: InverseParams, side: str, knee: str) -> _Compiled:
    return _Compiled(params, side, knee)


#: Knee joints of the model: ``"ball"`` (spherical knee, the thigh follows its own three measured
#: angles, Table 4; the default) and ``"hinge"`` (the paper's revolute knee C12-C16 with the knee
#: angle C17; the thigh's roll and heading then follow the shank's, Table 4's phi^3, theta^3 unused).
KNEES = ("ball", "hinge")


def check_knee(knee) -> str:
    """``knee`` if it is one of :data:`KNEES`, else a :class:`ParameterError` naming them."""
    if knee not in KNEES:
        raise ParameterError(f"knee must be one of {', '.join(repr(k) for k in KNEES)}, got {knee!r} "
                             "('ball': the thigh follows its three measured angles; 'hinge': the paper's "
                             "revolute knee)")
    return knee


# --------------------------------------------------------------------------- result
#: Leading columns of the results table (more follow, see :func:`simulate`).
RESULT_COLUMNS = ("time", "force_propulsive", "force_lateral", "force_vertical", "force_resultant",
                  "leg_on_ski_x", "leg_on_ski_y", "leg_on_ski_z")


@dataclass(frozen=True, kw_only=True, eq=False)
class InverseResult(ModelResult):
    """Output of :func:`simulate` (:class:`skatesim.models.base.ModelResult`).

    Attributes
    ----------
    t : ndarray, shape (N,)
        Output times on the trial's clock, s.
    table : pandas.DataFrame
        ``results.csv`` columns (project frame, SI; units in ``attrs["units"]``):
        ``time``; the force of the ski on the leg ``force_propulsive,
        force_lateral, force_vertical`` (global x, y, z) and
        ``force_resultant``; the force of the leg on the ski
        ``leg_on_ski_x/y/z``; ``snow_normal`` (snow's upward force on the
        ski), ``friction_x/y/z`` (on the ski), ``drag_x/y/z`` (on the upper
        leg); ``knee_torque`` (C17 multiplier, N m); centres of mass
        ``{ski,lower_leg,upper_leg}_com_{x,y,z}`` and of the skier (lower +
        upper leg) ``com_x/y/z``; joints ``ankle_*``, ``knee_*``, ``hip_*``;
        ``ski_speed`` (along the track line); ``knee_flexion`` (rad, 0 =
        straight); ``residual_position``, ``residual_velocity`` (max over
        equations, m or rad and m/s or rad/s).
    data : pandas.DataFrame
        The same columns without units (``table`` is a copy with them).
    measured : pandas.DataFrame
        The thigh as measured (fitted Table 4 angles ``upper_leg_phi/theta/psi``)
        and the hip it implies from the simulated knee (``hip_meas_x/y/z``),
        ``thigh_angle_difference`` (rad, angle between the model's and the measured thigh), for comparison.
    masses : dict
        Body name -> mass, kg.
    mechanics : MechanicsResult
    energy : dict
        Empty (the model's prescribed motion does work that is not computed).
    diagnostics : dict
        Step, Baumgarte gains, residual maxima, knee flexion range.
    """

    data: pd.DataFrame
    measured: pd.DataFrame
    masses: dict
    mechanics: object
    #: ``knee_comparison`` and ``precision_band`` (:mod:`skatesim.ski.summary`) when ``MODEL.simulate`` made them.
    extras: dict = field(default_factory=dict)
    #: The leg's force on the ski: its ``_x/_y/_z`` names would read as positions.
    unit_overrides: ClassVar[dict] = {"leg_on_ski_x": "N", "leg_on_ski_y": "N", "leg_on_ski_z": "N"}

    def _table(self) -> pd.DataFrame:
        return self.data.copy()


def simulate(inputs: InverseInputs, params: InverseParams, *, h: float = 1e-3, output_every: int = 1,
             knee: str = "ball") -> InverseResult:
    """Run the inverse model over the record (``[0, inputs.span]``, or ``[0, params.duration]``).

    Parameters
    ----------
    inputs : InverseInputs
        Prescribed Euler angles (the paper's frame, left push; mirrored for ``side="r"``).
    params : InverseParams
    h : float, default 1e-3
        RK4 step, s (Baumgarte gains by the core's rule).
    output_every : int, default 1
        Keep every k-th step.
    knee : {"ball", "hinge"}, default "ball"
        ``"ball"``: spherical knee, the thigh follows its three measured
        angles (``upper_leg``); ``"hinge"``: the paper's revolute knee
        (C12-C16) with the knee angle ``psi^3 - psi^2`` (C17), the thigh's
        roll and heading then equal the shank's (:data:`KNEES`).

    Returns
    -------
    InverseResult

    Raises
    ------
    ParameterError
        Bad arguments; ``ConstraintError`` if the prescribed motion cannot be assembled.
    """
    if not isinstance(inputs, InverseInputs):
        raise ParameterError(f"inputs must be InverseInputs, got {type(inputs).__name__}")
    if not isinstance(params, InverseParams):
        raise ParameterError(f"params must be InverseParams, got {type(params).__name__}")
    span = params.duration if inputs.span is None else float(inputs.span)
    comp = build_system(params, inputs.side, knee)
    lower, kappa, upper = inputs.project_angles()
    comp.set_inputs(lower, kappa, upper)
    sysm = comp.system
    alpha, beta = baumgarte_gains(h)
    comp.friction.gains = (alpha, beta)

    a0 = np.array([float(f(0.0)) for f in lower])
    A2 = rotation_matrix(a0, SEQUENCE)
    ankle = comp.ankle_on_ski
    if knee == "hinge":
        a3 = a0.copy()
        a3[2] = a0[2] + float(kappa(0.0))
    else:
        a3 = np.array([float(f(0.0)) for f in upper])
    q0 = {"ski": [0.0, 0.0, 0.0, comp.heading, 0.0, 0.0],
          "lower_leg": [*ankle, *a0],
          "upper_leg": [*(ankle + A2 @ comp.knee_on_shank), *a3]}
    v0 = params.initial_speed * comp.line
    qd0 = {"ski_x": v0[0], "ski_y": v0[1]}
    res = mech_simulate(sysm, (0.0, span), q0, qd0, method="RK4", h=h, alpha=alpha, beta=beta,
                        keep_velocity=("ski_x", "ski_y"), output_every=output_every)
    table, measured = _tables(comp, res, upper, inputs.t0)
    masses = {n: comp.bodies[n].mass for n in BODIES}
    diag = {k: v for k, v in res.diagnostics.items()}
    diag["h"] = float(h)
    diag["knee"] = knee
    diag["window"] = [float(inputs.t0), float(inputs.t0 + span)]
    diag["knee_flexion_range_deg"] = [float(np.degrees(table["knee_flexion"].min())),
                                      float(np.degrees(table["knee_flexion"].max()))]
    return InverseResult(t=table["time"].to_numpy(), data=table, measured=measured, masses=masses, mechanics=res,
                         diagnostics=diag, success=bool(res.success), message=str(res.message))


def _tables(comp: _Compiled, res, upper_measured, t0: float = 0.0):
    """Results and thigh-comparison tables; ``res.t`` is the time from the start of the record."""
    sysm = comp.system
    t, q, qd = res.t, res.q, res.qd
    n = t.size
    cols = {"time": t0 + t}
    F_leg_on_ski = res.reactions["ankle"]["ski"].force
    F_on_leg = -F_leg_on_ski
    cols["force_propulsive"] = F_on_leg[:, 0]
    cols["force_lateral"] = F_on_leg[:, 1]
    cols["force_vertical"] = F_on_leg[:, 2]
    cols["force_resultant"] = np.linalg.norm(F_on_leg, axis=1)
    for a, ax in enumerate("xyz"):
        cols[f"leg_on_ski_{ax}"] = F_leg_on_ski[:, a]
    cols["snow_normal"] = res.reactions["snow"]["ski"].force[:, 2]
    fr = np.array([comp.friction(t[i], q[i], qd[i]) for i in range(n)])
    dr = np.array([comp.drag(t[i], q[i], qd[i]) for i in range(n)])
    for a, ax in enumerate("xyz"):
        cols[f"friction_{ax}"] = fr[:, a]
    for a, ax in enumerate("xyz"):
        cols[f"drag_{ax}"] = dr[:, a]
    if comp.knee == "hinge":
        cols["knee_torque"] = res.lam[:, sysm.rows["knee_angle"].start]
    else:
        # the same quantity as the hinge's C17 multiplier: minus the moment about the thigh's body y
        # axis that prescribing the thigh needs (the generalised force on psi^3 is -lambda there)
        cols["knee_torque"] = -res.reactions["upper_leg_angles"]["upper_leg"].moment_body[:, 1]
    masses = {b: comp.bodies[b].mass for b in BODIES}
    coms = {b: np.array([sysm.com_position(b, q[i]) for i in range(n)]) for b in BODIES}
    for b in BODIES:
        for a, ax in enumerate("xyz"):
            cols[f"{b}_com_{ax}"] = coms[b][:, a]
    skier = (masses["lower_leg"] * coms["lower_leg"] + masses["upper_leg"] * coms["upper_leg"]) / (
        masses["lower_leg"] + masses["upper_leg"])
    for a, ax in enumerate("xyz"):
        cols[f"com_{ax}"] = skier[:, a]
    joints = {
        "ankle": np.array([sysm.point_position("lower_leg", (0, 0, 0), q[i]) for i in range(n)]),
        "knee": np.array([sysm.point_position("upper_leg", (0, 0, 0), q[i]) for i in range(n)]),
        "hip": np.array([sysm.point_position("upper_leg", comp.hip_on_thigh, q[i]) for i in range(n)]),
    }
    for j, arr in joints.items():
        for a, ax in enumerate("xyz"):
            cols[f"{j}_{ax}"] = arr[:, a]
    cols["ski_speed"] = qd[:, 0:3] @ comp.line
    shank = joints["knee"] - joints["ankle"]
    thigh = joints["hip"] - joints["knee"]
    cosang = np.sum(shank * thigh, axis=1) / (np.linalg.norm(shank, axis=1) * np.linalg.norm(thigh, axis=1))
    cols["knee_flexion"] = np.arccos(np.clip(cosang, -1.0, 1.0))
    cols["residual_position"] = np.max(np.abs(res.residuals["position"]), axis=1)
    cols["residual_velocity"] = np.max(np.abs(res.residuals["velocity"]), axis=1)
    table = pd.DataFrame(cols)

    # the thigh as measured (the fitted Table 4 angles), hung from the simulated knee
    ang3 = np.column_stack([np.asarray(f(t), dtype=float) for f in upper_measured])
    d_meas = rotation_matrix(ang3, SEQUENCE) @ THIGH_AXIS
    hip_meas = joints["knee"] + comp.params.upper_leg_length * d_meas
    meas = {"time": t0 + t}
    for k, name in enumerate(("upper_leg_phi", "upper_leg_theta", "upper_leg_psi")):
        meas[name] = ang3[:, k]
    for a, ax in enumerate("xyz"):
        meas[f"hip_meas_{ax}"] = hip_meas[:, a]
    dmod = thigh / np.linalg.norm(thigh, axis=1)[:, None]
    meas["thigh_angle_difference"] = np.arccos(np.clip(np.sum(dmod * d_meas, axis=1), -1.0, 1.0))
    return table, pd.DataFrame(meas)


# --------------------------------------------------------------------------- model object
def measured_on(t, inputs: InverseInputs) -> dict:
    """Measured binding forces interpolated on the times ``t`` (NaN outside the measurement), by result column."""
    m = inputs.measured
    out = {}
    if not m:
        return out
    tm, ok = m["time"], m["valid"]
    for c in MEASURED_FORCE_COLUMNS:
        if c in m:
            y = np.interp(t, tm, np.where(ok, m[c], np.nan), left=np.nan, right=np.nan)
            out[c[len("binding_"):]] = y
    return out


class SkiLegInverse(ModelBase):
    """The ``ski-leg-inverse`` model object (:class:`skatesim.models.base.Model`)."""

    name = NAME
    Params = InverseParams
    references = ("bruzzo_se",)
    report = "ski"
    example = "ski-skating-bruzzo2016"
    description = ("force of a skier's leg on the ski from its prescribed segment angles "
                   "(Bruzzo et al., Sports Engineering)")
    #: Trial signals the model needs.
    required = TRIAL_COLUMNS

    def inputs_from(self, trial, *, n_harmonics: int = 3, side: str | None = None) -> InverseInputs:
        return inputs_from(trial, n_harmonics=n_harmonics, side=side)

    def simulate(self, inputs, params, *, h: float = 2.5e-3, output_every: int = 1, knee: str = "ball",
                 compare_knees: bool | None = None, precision_band: int | None = None,
                 band_seed: int = 0) -> InverseResult:
        """:func:`simulate`, plus (options) the other knee's run and the band of the printed precision.

        ``compare_knees``: also run the other knee (:data:`KNEES`) and keep
        its features (``result.extras["knee_comparison"]``); default: for a
        trial with the published coefficients (the paper case). ``precision_band``:
        that many draws of the published coefficients within their printed
        precision (``result.extras["precision_band"]``, about 1 s each);
        default 0 (``precision_band=32`` for the paper case's band).
        """
        from .summary import knee_comparison, precision_band as band

        res = simulate(inputs, params, h=h, output_every=output_every, knee=knee)
        paper = bool(inputs.notes.get("published_series"))
        if compare_knees is None:
            compare_knees = paper
        if compare_knees:
            res.extras["knee_comparison"] = knee_comparison(inputs, params, res, h=h)
        if precision_band:
            res.extras["precision_band"] = band(inputs, params, res, int(precision_band), seed=band_seed)
        return res

    def compare(self, result, inputs) -> Comparison:
        return compare_forces(result, inputs)

    def tables(self, inputs, result) -> dict:
        """``measured`` (thigh comparison, Fourier fit of the resultant, measured forces) and ``inputs``
        (the fitted angle functions of the simulated leg), both on the result's time base."""
        from .summary import resultant_fourier

        t = np.asarray(result.t, dtype=float)
        meas = result.measured.copy()
        meas["force_resultant_fourier"] = resultant_fourier(result, inputs.notes.get("n_harmonics", 3))[1]
        for name, y in measured_on(t, inputs).items():
            meas[f"{name}_measured"] = y
        kc = result.extras.get("knee_comparison")
        if kc:
            other = kc["curve_other"]
            meas[f"force_resultant_{other['knee']}_knee"] = np.interp(t, other["time"], other["force_resultant"])
        band = result.extras.get("precision_band")
        if band:
            for k in ("p05", "p95", "min", "max"):
                meas[f"force_resultant_band_{k}"] = band["curve"][k]
        return {"measured": meas, "inputs": inputs_frame(t, inputs)}

    def summarize(self, trial, inputs, params, provenance, result, comparison, settings) -> dict:
        from .summary import inverse_summary
        return inverse_summary(trial, inputs, params, provenance, result, comparison, settings)


def inputs_frame(t, inputs: InverseInputs) -> pd.DataFrame:
    """The prescribed functions of the simulated leg (project frame) at the times ``t`` (trial clock)."""
    lower, knee, upper = inputs.project_angles()
    tau = np.asarray(t, dtype=float) - inputs.t0
    cols = {"time": np.asarray(t, dtype=float)}
    for name, f in zip(TRIAL_COLUMNS[:3], lower):
        cols[name] = np.asarray(f(tau), dtype=float)
    cols["knee_angle"] = np.asarray(knee(tau), dtype=float)
    for name, f in zip(TRIAL_COLUMNS[3:], upper):
        cols[name] = np.asarray(f(tau), dtype=float)
    return pd.DataFrame(cols)


#: The ``ski-leg-inverse`` model (registered in :data:`skatesim.models.MODELS`).
MODEL = SkiLegInverse()
