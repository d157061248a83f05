"""Constrained 3D multibody core: rigid bodies in absolute coordinates with Euler angles.

Bodies (:class:`RigidBody`), constraints (:mod:`.constraints`), applied
forces (:mod:`.forces`) and gravity form a :class:`System`, whose augmented
equations (Bruzzo et al. 2013 eq. 24)::

    [M  C_qᵀ; C_q  0] [q''; λ] = [Q_e + Q_v; Q_d - 2α(C_q q' + C_t) - β² C]

are derived with sympy and compiled once; :func:`simulate` integrates them
(fixed-step RK4 or scipy's ``solve_ivp``) from consistent initial
conditions and returns a :class:`MechanicsResult` with multipliers, joint
reactions and constraint residuals. Conventions and a worked example:
``docs/mechanics.md``.

Importing this package has no side effects; sympy derivations run when a
system (or a body's kinetics) is first built.
"""

from .bodies import GROUND, RigidBody
from .constraints import (
    Constraint,
    ConstraintError,
    FixedAngles,
    PointOnLine,
    PointOnSurface,
    PrescribedAngles,
    PrescribedDistance,
    PrescribedPoint,
    Prismatic,
    Revolute,
    Spherical,
)
from .forces import BodyTorque, GeneralizedForce, PointForce
from .integrate import BAUMGARTE_BETA_MAX, BAUMGARTE_C, baumgarte_gains, evaluate, simulate
from .reactions import Reaction, joint_reactions
from .result import MechanicsResult
from .rotations import SEQUENCES, angular_velocity_matrix, gimbal_margin, rotation_matrix
from .system import ConstraintTerms, System

__all__ = [
    "GROUND", "RigidBody",
    "Constraint", "ConstraintError", "FixedAngles", "PointOnLine", "PointOnSurface",
    "PrescribedAngles", "PrescribedDistance", "PrescribedPoint", "Prismatic", "Revolute", "Spherical",
    "BodyTorque", "GeneralizedForce", "PointForce",
    "BAUMGARTE_BETA_MAX", "BAUMGARTE_C", "baumgarte_gains", "evaluate", "simulate",
    "Reaction", "joint_reactions",
    "MechanicsResult",
    "SEQUENCES", "angular_velocity_matrix", "gimbal_margin", "rotation_matrix",
    "ConstraintTerms", "System",
]
