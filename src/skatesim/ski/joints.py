"""A constraint the mechanics core does not have: one Euler angle of a body relative to another's.

Bruzzo et al. (Sports Eng.) prescribes the knee angle with its constraint C17, but prints it as
``psi^2 - psi^2_fitted``, a repeat of C11 that cannot prescribe anything
new (and would make the equations redundant). The knee is a revolute joint
about the common body y axis (C15-C16 keep body 3's y axis perpendicular to
body 2's x and z axes), and with the ZXY sequence the *last* rotation of
both bodies is about that axis, so on the joint's manifold

    A^3 = A^2 R_y(psi^3 - psi^2)

and ``psi^3 - psi^2`` *is* the knee rotation. C17 therefore reads
``(psi^3 - psi^2) - kappa(t) = 0`` with the fitted knee angle
``kappa = psi^3_fitted - psi^2_fitted`` (Tables 3-4). Given C11 this is the
same motion as ``psi^3 - psi^3_fitted = 0``; the relative form is chosen
because its multiplier is an *internal* knee torque (equal and opposite on
the shank and the thigh), not a torque from the ground on the thigh.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from ..errors import ParameterError
from ..mechanics import Constraint
from ..mechanics.bodies import GROUND, RigidBody

__all__ = ["RelativeAngle"]

_LABELS = ("phi1", "phi2", "phi3")


def _name(body) -> str:
    name = body.name if isinstance(body, RigidBody) else body
    if not isinstance(name, str) or name == GROUND:
        raise ParameterError(f"RelativeAngle acts between two bodies (not {GROUND!r}), got {body!r}")
    return name


class RelativeAngle(Constraint):
    """``phi_k(body_j) - phi_k(body_i) - angle(t) = 0`` for one Euler angle index ``k``.

    Parameters
    ----------
    body_i, body_j : str or RigidBody
        The two bodies (``body_j``'s angle minus ``body_i``'s).
    index : {0, 1, 2}
        Which Euler angle (0 = phi1, 1 = phi2, 2 = phi3).
    angle : scalar spec
        The prescribed difference, rad: number, sympy expression in ``t`` or
        ``f(t, deriv=0)``.
    name : str, optional

    Notes
    -----
    The multiplier ``λ`` (N m) puts the generalised torque ``+λ`` on
    ``body_i``'s and ``-λ`` on ``body_j``'s angle ``k``: for a hinge about the
    axis of that angle it is a joint torque, ``-λ`` acting on ``body_j``.
    """

    kind = "relative_angle"

    def __init__(self, body_i, body_j, index: int, angle, name=None):
        super().__init__(name)
        bi, bj = _name(body_i), _name(body_j)
        if bi == bj:
            raise ParameterError(f"RelativeAngle needs two different bodies, got {bi!r} twice")
        if int(index) != index or not 0 <= int(index) <= 2:
            raise ParameterError(f"RelativeAngle index must be 0, 1 or 2, got {index!r}")
        self.body_i, self.body_j, self.index, self.angle = bi, bj, int(index), angle
        self.bodies = (bi, bj)
        self.labels = (_LABELS[self.index],)
        self.points = {bi: np.zeros(3), bj: np.zeros(3)}

    def residual(self, ctx):
        qi, qj = ctx.coordinates(self.body_i), ctx.coordinates(self.body_j)
        target = ctx.scalar(self.angle, f"relative angle of {self.name or self.kind}")
        return sp.Matrix([qj[3 + self.index] - qi[3 + self.index] - target])
