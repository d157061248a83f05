"""The ``two-mass-3d`` speed-skating model (van der Kruk et al.).

Two point masses: the upper body B, ``(1 - eta) m``, and the active skate
S, ``eta m`` (van der Kruk et al.: eta = 0.5, the mass "distributed equally"); the
inactive skate carries no mass. The leg extension (w, u, v, theta) is the
input: ``w`` the height of B above the skate on the ice, ``u, v, theta`` as
in the planar model. Air drag ``k1 v^2`` acts on B only (van der Kruk et al.), Coulomb
ice friction ``mu m g`` at the active skate along its blade.

Horizontal dynamics: the same generated equations as ``three-mass-2d``
with the ``two-mass`` mass layout (:func:`three_mass_equations.masses_and_drag`),
integrated by the same RK4-with-projection loop; the vertical dynamics are
decoupled (the skate stays on the ice, z = 0, and B follows the prescribed
height), so the vertical ice force is solved analytically,
``F_z = m_B (g + z_B'') + m_S g``, and with the lateral force ``F_T`` and
the lean angle ``phi`` the local forces of the skate frame follow:
normal ``N = F_z cos(phi) + F_T sin(phi)``, lateral
``L = F_T cos(phi) - F_z sin(phi)``.

Frames: van der Kruk et al. has Y along the lane and X across it; the project frame
(x forward, y left, z up) is used throughout and the conversion
(:func:`to_paper_frame`) is tested.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from ..errors import ParameterError
from ..parameters import param, parameter_info, resolve, validate_fields
from . import three_mass_2d as tm
from .three_mass_2d import SIDES, ThreeMassResult, fit_across_switches

NAME = "two-mass-3d"

#: Trial signals the model needs (project frame, m).
REQUIRED_SIGNALS = tm.REQUIRED_SIGNALS + ("body_z",)

@dataclass(frozen=True)
class TwoMassParams:
    """Physical parameters of the two-mass model (van der Kruk et al.).

    Parameters
    ----------
    mass : float
        Total mass m, kg (no default).
    eta : float
        Mass distribution: skate S ``eta m``, body B ``(1 - eta) m``, -.
        Default 0.5 (van der Kruk et al. section 2.3: "distributed equally").
    k1 : float
        Air drag coefficient on B, N s^2/m^2. Default 0.160 (Schwab et al.
        Table 1, rider 1; van der Kruk et al. print none).
    mu : float
        Coulomb ice friction coefficient, -. Default 0.005 (as three-mass-2d).
    g : float
        m/s^2, default 9.81.

    References
    ----------
    .. [vanderkruk] van der Kruk et al., Two body dynamic model for speed skating (:mod:`skatesim.references`).
    """

    layout: ClassVar[str] = "two-mass"
    mass_coefficient_name: ClassVar[str] = "eta"
    mass_coefficient = tm.ThreeMassParams.mass_coefficient

    mass: float = tm._field("mass")
    eta: float = param(0.5, "-", (0.0, 1.0),
                       "default: van der Kruk et al. section 2.3 (mass distributed equally over B and S)",
                       fit=(0.0, 1.0), doc="mass fraction of the active skate")
    k1: float = tm._field("k1", source="default: Schwab et al. Table 1, rider 1 (van der Kruk et al. print none)")
    mu: float = tm._field("mu")
    g: float = tm._field("g", source="default: standard gravity")

    def __post_init__(self) -> None:
        validate_fields(self)


#: mass, k1, mu and g mean the same as in three-mass-2d; only eta is this model's own.
PARAMETER_INFO = parameter_info(TwoMassParams)


def resolve_params(overrides=None, metadata=None):
    """Parameters from ``--set``, then the trial's mass, then the defaults above."""
    return resolve(TwoMassParams, None, NAME, overrides, metadata)


def to_paper_frame(x, y):
    """Project frame (x forward, y left) -> van der Kruk et al. (X across the lane to the right, Y along it)."""
    return -np.asarray(y, float), np.asarray(x, float)


def from_paper_frame(X, Y):
    """Inverse of :func:`to_paper_frame`."""
    return np.asarray(Y, float), -np.asarray(X, float)


def inputs_from(trial, *, switching: str = "auto", margin: float = 0.25, period="pair", n_harmonics="auto",
                refine_switches: str = "kink"):
    """Pre-process a 3D trial: the planar inputs plus the body height.

    ``switching="auto"`` uses van der Kruk et al.'s rule, the moment the measured
    normal forces of both skates are equal, when the trial has them; else
    contact flags; else kinematics. The body height ``body_z`` is fitted with
    eq. 16 like the leg extensions (smooth across switches); the skate on the
    ice is at z = 0, so ``w = body_z`` there (skate heights, when given, are
    only reported). ``refine_switches`` as in
    :func:`skatesim.models.three_mass_2d.inputs_from` (this model is about
    seven times more sensitive to a misplaced switch: half the mass moves
    to the new skate).
    """
    trial.require(*REQUIRED_SIGNALS, model=NAME)
    if switching == "auto":
        if "skate_l_normal" in trial and "skate_r_normal" in trial:
            switching = "equal-force"
        elif "skate_l_contact" in trial and "skate_r_contact" in trial:
            switching = "contact"
        else:
            switching = "kinematic"
    base = tm.inputs_from(trial, switching=switching, margin=margin, period=period, n_harmonics=n_harmonics,
                          refine_switches=refine_switches)
    t = base.time
    T_pair = base.notes["stroke_pair_period"]
    z = fit_across_switches(t, trial["body_z"], base.schedule.breaks, period=T_pair, min_window=T_pair,
                            margin=margin, n_harmonics=n_harmonics)
    measured = dict(base.measured)
    measured["body_z"] = np.asarray(trial["body_z"], float)
    measured["body_vz"] = z(t, 1)
    for side in SIDES:
        n_name, l_name = f"skate_{side}_normal", f"skate_{side}_lateral"
        if n_name in trial:
            normal = np.asarray(trial[n_name], float)
            lateral = np.asarray(trial[l_name], float) if l_name in trial else np.zeros_like(normal)
            measured[f"skate_{side}_force_total"] = np.hypot(normal, lateral)
    notes = dict(base.notes)
    notes["fit_quality"] = dict(notes.get("fit_quality", {}),
                                body_z={"rms": float(max(p.rms for p in z.pieces)),
                                        "r_min": float(min(p.r for p in z.pieces))})
    return replace(base, measured=measured, vertical={"z": z}, notes=notes)


#: Fitting the initial state is the planar model's (the height is prescribed, not fitted).
initial_state = tm.initial_state


def simulate(inputs, params: TwoMassParams, *, substeps: int = 1) -> ThreeMassResult:
    """Integrate the horizontal dynamics (shared RK4 loop) and solve the vertical forces.

    Returns
    -------
    ThreeMassResult
        Columns of ``three-mass-2d`` (with the two-mass layout) plus
        ``body_z, body_vz, body_az``, ``skate_*_force_vertical`` (ice force on
        the active skate along +z), ``skate_*_normal`` and
        ``skate_*_force_local_lateral`` (skate frame, with lean),
        ``skate_*_force_total`` (magnitude of the ice force: lateral,
        vertical and friction). The energy gains the vertical work of the
        legs.
    """
    if not isinstance(params, TwoMassParams):
        raise ParameterError("two-mass-3d needs TwoMassParams (mass, eta, k1, mu, g)")
    if "z" not in inputs.vertical:
        raise ParameterError("two-mass-3d needs inputs with the body height: use two_mass_3d.inputs_from")
    res = tm.simulate(inputs, params, substeps=substeps)
    t = res.t
    z = inputs.vertical["z"]
    zb, vz, az = z(t), z(t, 1), z(t, 2)
    m, g = params.mass, params.g
    mB, mS = (1 - params.eta) * m, params.eta * m
    cols = dict(res.columns)
    cols["body_z"], cols["body_vz"], cols["body_az"] = zb, vz, az
    F_z = mB * (g + az) + mS * g
    for side in SIDES:
        on = cols["active"] == side
        F_T = cols[f"skate_{side}_force_lateral"]
        F_f = cols[f"skate_{side}_force_friction"]
        cols[f"skate_{side}_force_vertical"] = np.where(on, F_z, 0.0)
        cols[f"skate_{side}_z"] = np.zeros_like(t)
        lean = inputs.lean.get(side)
        if lean is None:
            cols[f"skate_{side}_normal"] = np.full(t.shape, np.nan)
            cols[f"skate_{side}_force_local_lateral"] = np.full(t.shape, np.nan)
        else:
            cols[f"skate_{side}_normal"] = np.where(on, F_z * np.cos(lean) + F_T * np.sin(lean), 0.0)
            cols[f"skate_{side}_force_local_lateral"] = np.where(on, F_T * np.cos(lean) - F_z * np.sin(lean), 0.0)
        cols[f"skate_{side}_force_total"] = np.where(on, np.sqrt(F_T**2 + F_z**2 + F_f**2), 0.0)
    # Vertical work of the legs: the body height is prescribed, so it is the
    # change of vertical kinetic and potential energy of B, piece by piece;
    # jumps of the fitted height at the switches are reported apart.
    energy = dict(res.energy)
    breaks = np.clip(inputs.schedule.breaks, t[0], t[-1])
    e = lambda piece, tt: 0.5 * mB * piece(tt, 1) ** 2 + mB * g * piece(tt)  # noqa: E731
    work_vertical, jump = 0.0, 0.0
    for k, piece in enumerate(z.pieces):
        a, b = breaks[k], breaks[k + 1]
        work_vertical += float(e(piece, np.array([b]))[0] - e(piece, np.array([a]))[0])
        if k > 0:
            jump += float(e(piece, np.array([a]))[0] - e(z.pieces[k - 1], np.array([a]))[0])
    energy["work_leg_vertical"] = work_vertical
    energy["vertical_input_jump"] = jump
    energy["delta_vertical_energy"] = float(e(z.pieces[-1], t[-1:])[0] - e(z.pieces[0], t[:1])[0])
    return replace(res, columns=cols, energy=energy)


class TwoMass3D(tm.SpeedSkatingModel):
    """The ``two-mass-3d`` model object: the speed-skating model with van der Kruk et al.'s layout and height."""

    name = NAME
    Params = TwoMassParams
    references = ("vanderkruk", "schwab")
    example = "speed-skating-3d"
    description = "3D two-mass speed skater driven by leg extension (van der Kruk et al.)"


#: The ``two-mass-3d`` model (registered in :data:`skatesim.models.MODELS`).
MODEL = TwoMass3D(sys.modules[__name__])
