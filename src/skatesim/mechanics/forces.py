"""Applied forces and their generalised forces in absolute coordinates.

Virtual work gives the generalised force of a force ``F`` (global
components, N) acting at a body point ``p`` (body frame, m) on the body's
coordinates ``[R, phi]``::

    Q_R   = F
    Q_phi = Gᵀ (A p × F)           (= Ḡᵀ (p × Aᵀ F))

because ``δr_P = δR + (G δphi) × (A p)``. A torque ``T`` (N m) gives
``Q_phi = Gᵀ T`` for global components or ``Ḡᵀ T`` for body-frame
components. Gravity is the force ``m g`` at each body's centre of mass and
is handled by :class:`~skatesim.mechanics.system.System` itself.

Force and torque values are constants or callables ``f(t, q, qd)`` of the
system's full coordinate and velocity vectors (shape (n,)), returning
shape (3,); use :meth:`System.point_velocity` and friends inside them,
e.g. for air drag.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from .bodies import GROUND, RigidBody
from .rotations import angular_velocity_matrix, cross, rotation_matrix


def _name(body) -> str:
    name = body.name if isinstance(body, RigidBody) else body
    if not isinstance(name, str) or name == GROUND:
        raise ParameterError(f"forces act on a body (name or RigidBody, not {GROUND!r}), got {body!r}")
    return name


def _value(spec, what: str):
    if callable(spec):
        return spec
    v = np.array(spec, dtype=float).reshape(-1)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ParameterError(f"{what} must be 3 finite numbers or a function f(t, q, qd), got {spec!r}")
    return lambda t, q, qd: v


def _frame(frame: str) -> str:
    if frame not in ("global", "body"):
        raise ParameterError(f"frame must be 'global' or 'body', got {frame!r}")
    return frame


def _evaluate(fn, t, q, qd, what: str) -> np.ndarray:
    v = np.asarray(fn(t, q, qd), dtype=float).reshape(-1)
    if v.shape != (3,):
        raise ParameterError(f"{what} must return 3 components, got shape {v.shape}")
    return v


def point_force_generalized(angles, sequence: str, point, force) -> np.ndarray:
    """Generalised force of a global force at a body point.

    Parameters
    ----------
    angles : array_like, shape (3,)
        Euler angles of the body, rad.
    sequence : str
        Its Euler sequence.
    point : array_like, shape (3,)
        Point of application in the body frame, m.
    force : array_like, shape (3,)
        Force in global components, N.

    Returns
    -------
    ndarray, shape (6,)
        ``[Q_R (N), Q_phi (N m)]``.
    """
    A = rotation_matrix(angles, sequence)
    G = angular_velocity_matrix(angles, sequence, "global")
    force = np.asarray(force, dtype=float)
    return np.concatenate([force, G.T @ cross(A @ np.asarray(point, dtype=float), force)])


class PointForce:
    """A force acting at a body point.

    Parameters
    ----------
    body : str or RigidBody
    force : array_like, shape (3,), or callable
        N; a constant or ``force(t, q, qd) -> (3,)``.
    point : array_like, shape (3,), default (0, 0, 0)
        Point of application in the body frame, m.
    frame : {"global", "body"}
        Frame of the force components (Bruzzo et al. 2013 eqs. 22-23 give body-frame
        forces ``A F̄``).
    name : str, optional
    """

    def __init__(self, body, force, point=(0.0, 0.0, 0.0), frame="global", name=None):
        self.body = _name(body)
        self.force = _value(force, "PointForce force")
        self.point = np.array(point, dtype=float).reshape(-1)
        if self.point.shape != (3,) or not np.all(np.isfinite(self.point)):
            raise ParameterError(f"PointForce point must be 3 finite numbers (m), got {point!r}")
        self.frame = _frame(frame)
        self.name = name

    def generalized(self, t, q, qd, angles, sequence) -> np.ndarray:
        """Generalised force on the body's six coordinates, shape (6,)."""
        f = _evaluate(self.force, t, q, qd, "PointForce force")
        if self.frame == "body":
            f = rotation_matrix(angles, sequence) @ f
        return point_force_generalized(angles, sequence, self.point, f)


class BodyTorque:
    """A pure torque on a body.

    Parameters
    ----------
    body : str or RigidBody
    torque : array_like, shape (3,), or callable
        N m; a constant or ``torque(t, q, qd) -> (3,)``.
    frame : {"global", "body"}
        Frame of the torque components.
    name : str, optional
    """

    def __init__(self, body, torque, frame="global", name=None):
        self.body = _name(body)
        self.torque = _value(torque, "BodyTorque torque")
        self.frame = _frame(frame)
        self.name = name

    def generalized(self, t, q, qd, angles, sequence) -> np.ndarray:
        """Generalised force on the body's six coordinates, shape (6,)."""
        T = _evaluate(self.torque, t, q, qd, "BodyTorque torque")
        G = angular_velocity_matrix(angles, sequence, self.frame)
        return np.concatenate([np.zeros(3), G.T @ T])


class GeneralizedForce:
    """Any force law given directly as a generalised force vector.

    Parameters
    ----------
    function : callable
        ``function(t, q, qd) -> (n,)``, in N for translational and N m for
        angular coordinates.
    name : str, optional
    """

    def __init__(self, function, name=None):
        if not callable(function):
            raise ParameterError("GeneralizedForce needs a function f(t, q, qd) -> (n,)")
        self.function = function
        self.name = name
