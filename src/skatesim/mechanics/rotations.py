"""Euler-angle rotations: the rotation matrix A and the angular-velocity matrices G, Ḡ.

Convention (one for the whole mechanics core)
---------------------------------------------
A sequence ``"abc"`` (e.g. ``"ZXZ"``, ``"ZXY"``) of the angles
``phi = (phi1, phi2, phi3)`` means **intrinsic** rotations (rotating axes):
first rotate by ``phi1`` about the global axis ``a``, then by ``phi2`` about
the *once-rotated* axis ``b'``, then by ``phi3`` about the *twice-rotated*
axis ``c''``. All rotations are right-handed (counter-clockwise positive
looking down the axis) and active. The same orientation is obtained by
extrinsic rotations (fixed global axes) in the reversed order: ``phi3``
about global ``c``, then ``phi2`` about global ``b``, then ``phi1`` about
global ``a``. It equals scipy's ``Rotation.from_euler("ZXZ", phi)``
(upper-case letters = intrinsic), which the tests check.

The rotation matrix maps body-frame components to global components::

    A(phi) = R_a(phi1) @ R_b(phi2) @ R_c(phi3),     r_global = R + A @ r_body

and the angular velocity follows from the composition of the three
rotation rates, each about its own current axis::

    omega_global = G(phi) @ phi_dot,   G = [e_a,  R_a e_b,  R_a R_b e_c]
    omega_body   = Gb(phi) @ phi_dot,  Gb = A^T G = [R_c^T R_b^T e_a,  R_c^T e_b,  e_c]

with ``skew(omega_global) = A_dot A^T`` and ``skew(omega_body) = A^T A_dot``
(checked by finite differences in the tests). For ``"ZXZ"`` this is
Shabana's (1998) ``G = [[0, cos phi, sin theta sin phi], [0, sin phi,
-sin theta cos phi], [1, 0, cos theta]]``.

Singularities: ``det G = det Gb = sin(phi2)`` (up to sign) for the proper
Euler sequences (``a == c``: ZXZ, ZYZ, XYX, ...) and ``cos(phi2)`` for the
Tait-Bryan sequences (``a, b, c`` all different: ZXY, ZYX, XYZ, ...). So
``"ZXZ"`` is singular at ``phi2 = 0`` (a body aligned with the global frame)
and ``"ZXY"`` at ``phi2 = ±pi/2``. At a singular orientation the mass matrix
in Euler-angle coordinates is singular; choose a sequence whose singularity
the motion avoids, or fix the angles by constraints (Bruzzo et al. 2013 fixes all
three ZXZ angles of the ski at the singular ``phi2 = 0``, which is
admissible because the fixed-angle rows make the augmented matrix regular).

Both numeric (numpy, broadcasting over leading axes) and symbolic (sympy)
forms are provided; the symbolic ones feed the derivation of constraint
Jacobians and of the body mass matrix in :mod:`skatesim.mechanics.bodies`.
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from ..errors import ParameterError

_AXES = {"X": 0, "Y": 1, "Z": 2}

#: The twelve admissible sequences: six proper Euler, six Tait-Bryan.
SEQUENCES = tuple(
    a + b + c
    for a in "XYZ" for b in "XYZ" for c in "XYZ"
    if a != b and b != c
)


def check_sequence(sequence) -> str:
    """Validate an Euler sequence name and return it in upper case.

    Parameters
    ----------
    sequence : str
        Three axis letters, e.g. ``"ZXZ"`` or ``"zxy"``; two consecutive
        letters must differ.

    Returns
    -------
    str
        The sequence in upper case.

    Raises
    ------
    ParameterError
        If the sequence is not one of :data:`SEQUENCES`.
    """
    if not isinstance(sequence, str) or sequence.upper() not in SEQUENCES:
        raise ParameterError(
            f"unknown Euler sequence {sequence!r}; use one of {', '.join(SEQUENCES)} "
            "(intrinsic rotations, e.g. 'ZXZ' as in Bruzzo et al. 2013 or 'ZXY' as in Bruzzo et al. (Sports Eng.))"
        )
    return sequence.upper()


def is_proper_euler(sequence: str) -> bool:
    """True for the sequences whose first and last axes coincide (e.g. ZXZ)."""
    sequence = check_sequence(sequence)
    return sequence[0] == sequence[2]


# --------------------------------------------------------------------- numeric

def _elementary(axis: int, angle: np.ndarray) -> np.ndarray:
    """Right-handed rotation matrices about a coordinate axis, shape (..., 3, 3)."""
    c, s = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(angle), np.zeros_like(angle)
    if axis == 0:
        rows = [[one, zero, zero], [zero, c, -s], [zero, s, c]]
    elif axis == 1:
        rows = [[c, zero, s], [zero, one, zero], [-s, zero, c]]
    else:
        rows = [[c, -s, zero], [s, c, zero], [zero, zero, one]]
    return np.moveaxis(np.array(rows, dtype=float), (0, 1), (-2, -1))


def _elementary1(axis: int, angle: float) -> np.ndarray:
    """Fast path of :func:`_elementary` for one scalar angle, shape (3, 3)."""
    c, s = math.cos(angle), math.sin(angle)
    if axis == 0:
        return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    if axis == 1:
        return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _angles(angles) -> np.ndarray:
    phi = np.asarray(angles, dtype=float)
    if phi.shape[-1:] != (3,):
        raise ParameterError(f"Euler angles must have shape (..., 3), got {phi.shape}")
    return phi


def rotation_matrix(angles, sequence: str) -> np.ndarray:
    """Rotation matrix A (body-frame components -> global components).

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Euler angles ``(phi1, phi2, phi3)``, rad.
    sequence : str
        Intrinsic sequence, e.g. ``"ZXZ"``.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        ``A = R_a(phi1) R_b(phi2) R_c(phi3)``, orthonormal with det +1.

    Examples
    --------
    >>> import numpy as np
    >>> A = rotation_matrix([np.pi / 2, 0.0, 0.0], "ZXY")
    >>> np.round(A @ [1.0, 0.0, 0.0], 12)   # body x points along global y
    array([0., 1., 0.])
    """
    seq = check_sequence(sequence)
    phi = _angles(angles)
    a, b, c = (_AXES[k] for k in seq)
    if phi.ndim == 1:  # the integrators call this per state; avoid the broadcasting machinery
        return _elementary1(a, phi[0]) @ _elementary1(b, phi[1]) @ _elementary1(c, phi[2])
    return _elementary(a, phi[..., 0]) @ _elementary(b, phi[..., 1]) @ _elementary(c, phi[..., 2])


def angular_velocity_matrix(angles, sequence: str, frame: str = "global") -> np.ndarray:
    """Matrix G (``omega_global = G phi_dot``) or Ḡ (``omega_body = Ḡ phi_dot``).

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Euler angles, rad.
    sequence : str
        Intrinsic sequence, e.g. ``"ZXZ"``.
    frame : {"global", "body"}
        ``"global"`` gives G (angular velocity in global components),
        ``"body"`` gives Ḡ = Aᵀ G (body-frame components).

    Returns
    -------
    ndarray, shape (..., 3, 3)
        Columns are the unit rotation axes of ``phi1, phi2, phi3`` in the
        requested frame (1/1: rad/s per rad/s).
    """
    seq = check_sequence(sequence)
    phi = _angles(angles)
    a, b, c = (_AXES[k] for k in seq)
    eye = np.eye(3)
    elementary = _elementary1 if phi.ndim == 1 else _elementary
    Ra = elementary(a, phi[..., 0])
    Rb = elementary(b, phi[..., 1])
    Rc = elementary(c, phi[..., 2])
    if frame == "global":
        cols = [np.broadcast_to(eye[a], phi.shape), Ra @ eye[b], Ra @ Rb @ eye[c]]
    elif frame == "body":
        RcT = np.swapaxes(Rc, -1, -2)
        RbT = np.swapaxes(Rb, -1, -2)
        cols = [(RcT @ RbT) @ eye[a], RcT @ eye[b], np.broadcast_to(eye[c], phi.shape)]
    else:
        raise ParameterError(f"frame must be 'global' or 'body', got {frame!r}")
    if phi.ndim == 1:
        return np.array(cols).T
    return np.stack(cols, axis=-1)


def gimbal_margin(angles, sequence: str) -> np.ndarray:
    """Distance from the Euler singularity, ``|det G|`` in [0, 1].

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        Euler angles, rad.
    sequence : str
        Intrinsic sequence.

    Returns
    -------
    ndarray, shape (...)
        ``|sin(phi2)|`` for proper Euler sequences, ``|cos(phi2)|`` for
        Tait-Bryan sequences; 0 at gimbal lock.
    """
    phi = _angles(angles)
    if is_proper_euler(sequence):
        return np.abs(np.sin(phi[..., 1]))
    return np.abs(np.cos(phi[..., 1]))


def cross(a, b) -> np.ndarray:
    """Cross product of two 3-vectors, shape (3,) (cheaper than ``np.cross`` per call)."""
    a1, a2, a3 = (float(x) for x in a)
    b1, b2, b3 = (float(x) for x in b)
    return np.array([a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1])


def skew(v) -> np.ndarray:
    """Cross-product matrix, ``skew(a) @ b == cross(a, b)``, shape (..., 3, 3)."""
    v = np.asarray(v, dtype=float)
    z = np.zeros_like(v[..., 0])
    rows = [[z, -v[..., 2], v[..., 1]], [v[..., 2], z, -v[..., 0]], [-v[..., 1], v[..., 0], z]]
    return np.moveaxis(np.array(rows), (0, 1), (-2, -1))


# -------------------------------------------------------------------- symbolic

def _elementary_sym(axis: int, angle) -> sp.Matrix:
    c, s = sp.cos(angle), sp.sin(angle)
    if axis == 0:
        return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == 1:
        return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def rotation_matrix_sym(angles, sequence: str) -> sp.Matrix:
    """Symbolic rotation matrix A, same convention as :func:`rotation_matrix`.

    Parameters
    ----------
    angles : sequence of 3 sympy expressions
        ``(phi1, phi2, phi3)``, rad.
    sequence : str
        Intrinsic sequence.

    Returns
    -------
    sympy.Matrix, shape (3, 3)
    """
    seq = check_sequence(sequence)
    a, b, c = (_AXES[k] for k in seq)
    return _elementary_sym(a, angles[0]) * _elementary_sym(b, angles[1]) * _elementary_sym(c, angles[2])


def angular_velocity_matrix_sym(angles, sequence: str, frame: str = "global") -> sp.Matrix:
    """Symbolic G or Ḡ, same convention as :func:`angular_velocity_matrix`.

    Parameters
    ----------
    angles : sequence of 3 sympy expressions
        Euler angles, rad.
    sequence : str
        Intrinsic sequence.
    frame : {"global", "body"}

    Returns
    -------
    sympy.Matrix, shape (3, 3)
    """
    seq = check_sequence(sequence)
    a, b, c = (_AXES[k] for k in seq)
    e = sp.eye(3)
    Ra = _elementary_sym(a, angles[0])
    Rb = _elementary_sym(b, angles[1])
    Rc = _elementary_sym(c, angles[2])
    if frame == "global":
        cols = [e[:, a], Ra * e[:, b], Ra * Rb * e[:, c]]
    elif frame == "body":
        cols = [Rc.T * Rb.T * e[:, a], Rc.T * e[:, b], e[:, c]]
    else:
        raise ParameterError(f"frame must be 'global' or 'body', got {frame!r}")
    return sp.Matrix.hstack(*cols)
