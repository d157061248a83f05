"""Rigid bodies in absolute coordinates and their mass matrix and quadratic-velocity vector.

Each body ``i`` has the six coordinates ``q_i = [R_x, R_y, R_z, phi1, phi2,
phi3]``: the position of the *body origin* in the global frame (m) and the
Euler angles of its frame (rad, sequence and convention in
:mod:`skatesim.mechanics.rotations`). The centre of mass sits at ``com`` in
the body frame, so the body origin may be a joint rather than the COM (an
offset COM is handled exactly).

Mass matrix, quadratic-velocity vector and gravity force are **derived with
sympy** from the kinetic and potential energy, never typed in::

    r_c   = R + A(phi) c                       (COM position, global)
    T     = 1/2 m r_c'·r_c' + 1/2 w_b·(I_c w_b),   w_b = Ḡ(phi) phi'
    M     = d²T / dq' dq'                      (6 x 6)
    Q_v   = dT/dq - (d(M q')/dq) q'            (Lagrange: M q'' = Q_e + Q_v + constraint forces)
    Q_g   = -dV/dq,  V = -m g·r_c             (gravity, part of Q_e)

For ``c = 0`` this gives the textbook ``M = blockdiag(m I, Ḡᵀ I_c Ḡ)`` and
``Q_v = [0; -Ḡᵀ (w_b × I_c w_b + I_c Ḡ' phi')]``; for ``c != 0`` the
translational-rotational coupling ``-m A skew(c) Ḡ`` and the corresponding
terms of Q_v appear automatically. The derivation is done once per Euler
sequence with the mass parameters as symbols and compiled with
``sympy.lambdify`` (cached, on first use; importing has no side effects).
"""

from __future__ import annotations

import functools
from dataclasses import KW_ONLY, dataclass

import numpy as np
import sympy as sp

from ..errors import ParameterError
from .rotations import angular_velocity_matrix_sym, check_sequence, rotation_matrix_sym

#: Reserved name of the fixed global frame, usable wherever a body is expected.
GROUND = "ground"


@dataclass(frozen=True, eq=False)
class RigidBody:
    """A rigid body with absolute coordinates ``[R_x, R_y, R_z, phi1, phi2, phi3]``.

    Parameters
    ----------
    name : str
        Unique identifier (a Python identifier, not ``"ground"``); used in
        coordinate names (``{name}_x``, ..., ``{name}_phi3``) and results.
    mass : float
        Mass, kg (> 0).
    inertia : array_like, shape (3,) or (3, 3)
        Inertia tensor about the centre of mass in body-frame components,
        kg m². A shape-(3,) value gives the principal moments
        ``(Ixx, Iyy, Izz)``. Must be symmetric positive semidefinite and
        satisfy the triangle inequality of its principal moments. A zero
        tensor (point mass) is allowed, but then the body's orientation
        must be fixed by constraints, or the equations are singular.
    com : array_like, shape (3,), default (0, 0, 0)
        Centre of mass in the body frame, m (body origin at the COM by
        default).
    sequence : str
        Euler sequence of the body's angles, required (no default, because
        each sequence has its own singular orientation, see
        :mod:`skatesim.mechanics.rotations`): e.g. ``"ZXZ"`` (Bruzzo et al. 2013) or
        ``"ZXY"`` (Bruzzo et al. (Sports Eng.)).

    Examples
    --------
    >>> ski = RigidBody("ski", mass=1.2, inertia=(0.001, 0.4, 0.4), sequence="ZXY")
    >>> ski.com
    array([0., 0., 0.])
    """

    name: str
    mass: float
    inertia: np.ndarray
    _: KW_ONLY
    com: np.ndarray = (0.0, 0.0, 0.0)
    sequence: str = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier() or self.name == GROUND:
            raise ParameterError(
                f"body name must be a Python identifier other than {GROUND!r}, got {self.name!r}"
            )
        if self.sequence is None:
            raise ParameterError(
                f"body {self.name!r}: give its Euler sequence, e.g. sequence='ZXY' "
                "(there is no default; each sequence is singular at a different orientation)"
            )
        object.__setattr__(self, "sequence", check_sequence(self.sequence))
        mass = float(self.mass)
        if not (np.isfinite(mass) and mass > 0):
            raise ParameterError(f"body {self.name!r}: mass must be a finite number > 0 kg, got {self.mass!r}")
        object.__setattr__(self, "mass", mass)

        inertia = np.array(self.inertia, dtype=float)
        if inertia.shape == (3,):
            inertia = np.diag(inertia)
        if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
            raise ParameterError(
                f"body {self.name!r}: inertia must be 3 principal moments or a 3x3 tensor "
                f"(kg m^2), got shape {inertia.shape}"
            )
        scale = max(float(np.max(np.abs(inertia))), 1e-300)
        if not np.allclose(inertia, inertia.T, rtol=0.0, atol=1e-12 * scale):
            raise ParameterError(f"body {self.name!r}: the inertia tensor must be symmetric")
        inertia = 0.5 * (inertia + inertia.T)
        moments = np.linalg.eigvalsh(inertia)
        tol = 1e-9 * scale
        if moments[0] < -tol:
            raise ParameterError(
                f"body {self.name!r}: the inertia tensor must be positive semidefinite, "
                f"principal moments {moments} kg m^2"
            )
        if moments[0] + moments[1] < moments[2] - tol:
            raise ParameterError(
                f"body {self.name!r}: principal moments {moments} kg m^2 violate the triangle "
                "inequality I1 + I2 >= I3 that every real mass distribution satisfies"
            )
        inertia.setflags(write=False)
        object.__setattr__(self, "inertia", inertia)

        com = np.array(self.com, dtype=float).reshape(-1)
        if com.shape != (3,) or not np.all(np.isfinite(com)):
            raise ParameterError(f"body {self.name!r}: com must be 3 finite numbers (m), got {self.com!r}")
        com.setflags(write=False)
        object.__setattr__(self, "com", com)
        object.__setattr__(self, "_params", self.parameters.tolist())

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        """``({name}_x, {name}_y, {name}_z, {name}_phi1, {name}_phi2, {name}_phi3)``."""
        return tuple(f"{self.name}_{c}" for c in ("x", "y", "z", "phi1", "phi2", "phi3"))

    @property
    def parameters(self) -> np.ndarray:
        """``[m, cx, cy, cz, Ixx, Iyy, Izz, Ixy, Ixz, Iyz]``, the argument of the compiled kinetics."""
        inertia = self.inertia
        return np.array([
            self.mass, *self.com,
            inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2],
        ])

    def dynamics(self, angles, velocities, gravity):
        """Mass matrix, quadratic-velocity vector and gravity force of the body's coordinates.

        Parameters
        ----------
        angles : array_like, shape (3,)
            Euler angles, rad.
        velocities : array_like, shape (6,)
            ``[R_x', R_y', R_z', phi1', phi2', phi3']``, m/s and rad/s.
        gravity : array_like, shape (3,)
            Gravitational acceleration, global frame, m/s².

        Returns
        -------
        M : ndarray, shape (6, 6)
            kg (translational block), kg m (coupling), kg m² (rotational).
        Qv : ndarray, shape (6,)
            Quadratic-velocity vector: N (first three), N m (conjugate to
            the angles).
        Qg : ndarray, shape (6,)
            Generalised gravity force ``-dV/dq``, ``V = -m g·r_c``.
        """
        fn = _kinetics(self.sequence)
        out = fn(
            [float(a) for a in angles], [float(v) for v in velocities],
            self._params, [float(g) for g in gravity],
        )
        return np.array(out[:36]).reshape(6, 6), np.array(out[36:42]), np.array(out[42:48])

    def mass_matrix(self, angles) -> np.ndarray:
        """Mass matrix of the body's six coordinates, shape (6, 6) (see :meth:`dynamics`)."""
        return self.dynamics(angles, np.zeros(6), np.zeros(3))[0]

    def quadratic_velocity(self, angles, velocities) -> np.ndarray:
        """Quadratic-velocity vector Q_v, shape (6,) (see :meth:`dynamics`)."""
        return self.dynamics(angles, velocities, np.zeros(3))[1]


@functools.cache
def kinetics_sym(sequence: str):
    """Symbolic kinetic energy, mass matrix and Q_v of one body (Lagrange's equations).

    Parameters
    ----------
    sequence : str
        Intrinsic Euler sequence.

    Returns
    -------
    dict
        ``phi`` (3 symbols), ``dq`` (6 velocity symbols ``[R', phi']``),
        ``params`` (10 symbols ``m, cx, cy, cz, Ixx, Iyy, Izz, Ixy, Ixz,
        Iyz``), ``g`` (3 gravity symbols), ``T`` (kinetic energy), ``V``
        (gravity potential, zero at the origin), ``M`` (6 x 6), ``Qv`` (6 x 1),
        ``Qg = -dV/dq`` (6 x 1).
    """
    sequence = check_sequence(sequence)
    phi = sp.symbols("phi1:4", real=True)
    dR = sp.symbols("dR1:4", real=True)
    dphi = sp.symbols("dphi1:4", real=True)
    m, cx, cy, cz, Ixx, Iyy, Izz, Ixy, Ixz, Iyz = params = sp.symbols(
        "m cx cy cz Ixx Iyy Izz Ixy Ixz Iyz", real=True)
    c = sp.Matrix([cx, cy, cz])
    inertia = sp.Matrix([[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]])

    A = rotation_matrix_sym(phi, sequence)
    A_dot = sum((A.diff(p) * dp for p, dp in zip(phi, dphi)), sp.zeros(3, 3))
    v_com = sp.Matrix(dR) + A_dot * c
    w_body = angular_velocity_matrix_sym(phi, sequence, "body") * sp.Matrix(dphi)
    T = (m * v_com.dot(v_com) + (w_body.T * inertia * w_body)[0, 0]) / 2

    q = list(sp.symbols("R1:4", real=True)) + list(phi)  # R does not appear in T
    dq = list(dR) + list(dphi)
    p = sp.Matrix([sp.diff(T, v) for v in dq])
    M = p.jacobian(dq)
    Qv = sp.Matrix([sp.diff(T, x) for x in q]) - p.jacobian(q) * sp.Matrix(dq)

    g = sp.symbols("g1:4", real=True)
    V = -m * sp.Matrix(g).dot(sp.Matrix(q[:3]) + A * c)
    Qg = -sp.Matrix([sp.diff(V, x) for x in q])
    return {"phi": phi, "dq": dq, "params": params, "g": g, "T": T, "V": V, "M": M, "Qv": Qv, "Qg": Qg}


@functools.cache
def _kinetics(sequence: str):
    """Compiled ``(phi, dq, params, g) -> [M (36, row-major), Qv (6), Qg (6)]`` for one sequence.

    Scalar ``math`` code on Python floats: this is evaluated once per body
    per right-hand side, where numpy's per-call overhead would dominate.
    """
    d = kinetics_sym(sequence)
    exprs = list(d["M"]) + list(d["Qv"]) + list(d["Qg"])
    return sp.lambdify((d["phi"], d["dq"], d["params"], d["g"]), exprs, modules="math", cse=True)
