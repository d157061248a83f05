"""A constrained multibody system: assembly and solution of the augmented equations.

With ``n = 6 * (number of bodies)`` absolute coordinates and ``m``
constraint equations, the accelerations and multipliers solve (Bruzzo et al. 2013
eq. 24, Bruzzo et al. (Sports Eng.) appendix eq. 1)::

    [ M    C_qᵀ ] [ q'' ]   [ Q_e + Q_v                              ]
    [ C_q  0    ] [ λ   ] = [ Q_d - 2 α (C_q q' + C_t) - β² C         ]

``M`` and ``Q_v`` come from each body's kinetic energy
(:mod:`skatesim.mechanics.bodies`), ``C``, ``C_q``, ``C_t``, ``Q_d`` from the
constraints' residuals by sympy (:mod:`skatesim.mechanics.symbolic`),
compiled once when the system is built. ``α`` and ``β`` (1/s) are the
Baumgarte gains; with them the constraint violation obeys
``C'' + 2 α C' + β² C = 0`` instead of ``C'' = 0`` (rule for choosing them:
:func:`skatesim.mechanics.integrate.baumgarte_gains`).

The full augmented matrix is solved (not a Schur complement with ``M⁻¹``),
so ``M`` may be singular where the constraints fix the offending directions,
e.g. the ski of Bruzzo et al. 2013 whose three ZXZ angles are fixed at the gimbal lock
``phi2 = 0``. A singular augmented matrix (redundant constraints, or a free
body at its Euler singularity) raises :class:`ConstraintError`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import sympy as sp

from ..errors import ParameterError
from .bodies import GROUND, RigidBody
from .constraints import Constraint, ConstraintError
from .forces import BodyTorque, GeneralizedForce, PointForce
from .rotations import angular_velocity_matrix, cross, gimbal_margin, rotation_matrix
from .symbolic import SymbolicContext, compile_terms, derive_terms


class ConstraintTerms(NamedTuple):
    """Constraint quantities at one state.

    Attributes
    ----------
    C : ndarray, shape (m,)
        Residual (units of each equation: m, rad or -).
    Cq : ndarray, shape (m, n)
        Jacobian ``dC/dq``.
    Ct : ndarray, shape (m,)
        ``dC/dt``.
    Qd : ndarray, shape (m,)
        ``-(C_q q')_q q' - 2 C_qt q' - C_tt``.
    """

    C: np.ndarray
    Cq: np.ndarray
    Ct: np.ndarray
    Qd: np.ndarray


class System:
    """Rigid bodies, constraints and applied forces, with compiled equations.

    Parameters
    ----------
    bodies : sequence of RigidBody
        In coordinate order: body ``k`` owns ``q[6k:6k+6] = [R_x, R_y, R_z,
        phi1, phi2, phi3]``.
    constraints : sequence of Constraint
        Equations in this order; multiplier rows follow it.
    forces : sequence of PointForce, BodyTorque or GeneralizedForce
        Applied forces besides gravity.
    gravity : array_like, shape (3,), default (0, 0, -9.81)
        Gravitational acceleration, global frame (z up), m/s². Standard
        gravity; pass ``(0, 0, 0)`` for none.

    Notes
    -----
    Building a system derives and compiles the constraint terms with sympy
    (tens of ms to a few s, once); the body kinetics are compiled once per
    Euler sequence and shared by all systems.

    Examples
    --------
    A pendulum: a 1 kg bob 0.5 m below a revolute joint about the y axis.

    >>> import numpy as np
    >>> from skatesim.mechanics import RigidBody, Revolute, System
    >>> bob = RigidBody("bob", 1.0, (1e-3, 1e-3, 1e-3), com=(0, 0, -0.5), sequence="ZXY")
    >>> pin = Revolute("ground", (0, 0, 0), (0, 1, 0), bob, (0, 0, 0), (0, 1, 0), name="pin")
    >>> system = System([bob], [pin])
    >>> system.coordinate_names[:3]
    ('bob_x', 'bob_y', 'bob_z')
    """

    def __init__(self, bodies, constraints=(), forces=(), gravity=(0.0, 0.0, -9.81)):
        bodies = list(bodies)
        if not bodies:
            raise ParameterError("a System needs at least one RigidBody")
        for b in bodies:
            if not isinstance(b, RigidBody):
                raise ParameterError(f"bodies must be RigidBody objects, got {b!r}")
        names = [b.name for b in bodies]
        dup = sorted({x for x in names if names.count(x) > 1})
        if dup:
            raise ParameterError(f"body names must be unique, repeated: {dup}")
        self.bodies = tuple(bodies)
        self.body_names = tuple(names)
        self._body = {b.name: b for b in bodies}
        self.n = 6 * len(bodies)

        g = np.array(gravity, dtype=float).reshape(-1)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise ParameterError(f"gravity must be 3 finite numbers (m/s^2), got {gravity!r}")
        self.gravity = g

        self.constraints = tuple(constraints)
        self.constraint_names = self._name_constraints(self.constraints)
        for c, name in zip(self.constraints, self.constraint_names):
            for b in c.bodies:
                if b != GROUND and b not in self._body:
                    raise ParameterError(f"constraint {name!r} refers to unknown body {b!r}; bodies: {names}")
        self.rows = {}
        row = 0
        for c, name in zip(self.constraints, self.constraint_names):
            self.rows[name] = slice(row, row + c.n_equations)
            row += c.n_equations
        self.m = row
        self.row_labels = tuple(
            f"{name}_{label}" for c, name in zip(self.constraints, self.constraint_names) for label in c.labels
        )

        self.forces = tuple(forces)
        for f in self.forces:
            if not isinstance(f, (PointForce, BodyTorque, GeneralizedForce)):
                raise ParameterError(f"forces must be PointForce, BodyTorque or GeneralizedForce, got {f!r}")
            if not isinstance(f, GeneralizedForce) and f.body not in self._body:
                raise ParameterError(f"a force acts on unknown body {f.body!r}; bodies: {names}")

        self.coordinate_names = tuple(c for b in bodies for c in b.coordinate_names)
        self._ctx = SymbolicContext(bodies)
        if self.m:
            residual = sp.Matrix.vstack(*[c.residual(self._ctx) for c in self.constraints])
        else:
            residual = sp.zeros(0, 1)
        self.symbolic = derive_terms(self._ctx, residual)
        self._terms = compile_terms(self._ctx, self.symbolic) if self.m else None

    # ------------------------------------------------------------------ naming
    @staticmethod
    def _name_constraints(constraints):
        names = []
        for k, c in enumerate(constraints):
            if not isinstance(c, Constraint):
                raise ParameterError(f"constraints must be Constraint objects, got {c!r}")
            names.append(c.name if c.name is not None else f"{c.kind}{k}")
        dup = sorted({x for x in names if names.count(x) > 1})
        if dup:
            raise ParameterError(f"constraint names must be unique, repeated: {dup}")
        return tuple(names)

    def body_slice(self, body) -> slice:
        """Slice of a body's six coordinates in ``q``."""
        name = body.name if isinstance(body, RigidBody) else body
        try:
            k = self.body_names.index(name)
        except ValueError:
            raise ParameterError(f"unknown body {name!r}; bodies: {list(self.body_names)}") from None
        return slice(6 * k, 6 * k + 6)

    def coordinate_index(self, name) -> int:
        """Index of a coordinate given by name (``"leg_z"``) or index."""
        if isinstance(name, (int, np.integer)):
            if not 0 <= int(name) < self.n:
                raise ParameterError(f"coordinate index {name} out of range 0..{self.n - 1}")
            return int(name)
        try:
            return self.coordinate_names.index(name)
        except ValueError:
            raise ParameterError(
                f"unknown coordinate {name!r}; coordinates are {list(self.coordinate_names)}"
            ) from None

    def pack(self, values) -> np.ndarray:
        """Build a full coordinate (or velocity) vector.

        Parameters
        ----------
        values : array_like, shape (n,), or mapping
            A full vector, or a mapping from body name to its 6 values
            and/or from coordinate name to one value (others 0). For a
            velocity vector the coordinate names stand for their rates
            (``{"leg_phi3": 2.0}`` is ``phi3' = 2 rad/s``).

        Returns
        -------
        ndarray, shape (n,)
        """
        if isinstance(values, dict):
            out = np.zeros(self.n)
            for key, v in values.items():
                if key in self._body:
                    vv = np.asarray(v, dtype=float).reshape(-1)
                    if vv.shape != (6,):
                        raise ParameterError(f"body {key!r} needs 6 values [x, y, z, phi1, phi2, phi3], got {v!r}")
                    out[self.body_slice(key)] = vv
                else:
                    out[self.coordinate_index(key)] = float(v)
            return out
        out = np.array(values, dtype=float).reshape(-1)
        if out.shape != (self.n,):
            raise ParameterError(f"expected {self.n} values ({', '.join(self.coordinate_names)}), got {out.size}")
        if not np.all(np.isfinite(out)):
            raise ParameterError("coordinates and velocities must be finite")
        return out

    # -------------------------------------------------------------- kinematics
    def _angles(self, q, name):
        s = self.body_slice(name)
        return q[s][3:]

    def rotation(self, body, q) -> np.ndarray:
        """Rotation matrix A of a body (body -> global), shape (3, 3)."""
        return rotation_matrix(self._angles(q, body), self._body[self._bname(body)].sequence)

    def _bname(self, body):
        return body.name if isinstance(body, RigidBody) else body

    def point_position(self, body, point, q) -> np.ndarray:
        """Global position of a body point (body frame, m), shape (3,), m."""
        s = self.body_slice(body)
        return q[s][:3] + self.rotation(body, q) @ np.asarray(point, dtype=float)

    def angular_velocity(self, body, q, qd, frame="global") -> np.ndarray:
        """Angular velocity of a body, shape (3,), rad/s, global or body-frame components."""
        s = self.body_slice(body)
        seq = self._body[self._bname(body)].sequence
        return angular_velocity_matrix(q[s][3:], seq, frame) @ qd[s][3:]

    def point_velocity(self, body, point, q, qd) -> np.ndarray:
        """Global velocity of a body point, shape (3,), m/s."""
        s = self.body_slice(body)
        rho = self.rotation(body, q) @ np.asarray(point, dtype=float)
        return qd[s][:3] + cross(self.angular_velocity(body, q, qd), rho)

    def com_position(self, body, q) -> np.ndarray:
        """Global position of a body's centre of mass, shape (3,), m."""
        return self.point_position(body, self._body[self._bname(body)].com, q)

    def gimbal_margins(self, q) -> np.ndarray:
        """``|det G|`` of every body (0 at its Euler singularity), shape (n_bodies,)."""
        return np.array([gimbal_margin(self._angles(q, b.name), b.sequence) for b in self.bodies])

    # ----------------------------------------------------------------- dynamics
    def constraint_terms(self, t, q, qd) -> ConstraintTerms:
        """``C, C_q, C_t, Q_d`` at one state (compiled sympy derivation).

        Parameters
        ----------
        t : float
            Time, s.
        q, qd : array_like, shape (n,)
            Coordinates (m, rad) and velocities (m/s, rad/s).

        Returns
        -------
        ConstraintTerms
        """
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        if not self.m:
            z = np.zeros(0)
            return ConstraintTerms(z, np.zeros((0, self.n)), z, z)
        return ConstraintTerms(*self._terms(t, q, qd, self._ctx.function_values(float(t))))

    def _body_dynamics(self, q, qd):
        """Assembled M, Q_v and gravity Q_g, shapes (n, n), (n,), (n,)."""
        M = np.zeros((self.n, self.n))
        Qv = np.zeros(self.n)
        Qg = np.zeros(self.n)
        for k, b in enumerate(self.bodies):
            s = slice(6 * k, 6 * k + 6)
            M[s, s], Qv[s], Qg[s] = b.dynamics(q[s][3:], qd[s], self.gravity)
        return M, Qv, Qg

    def mass_matrix(self, q) -> np.ndarray:
        """Block-diagonal mass matrix, shape (n, n)."""
        q = np.asarray(q, dtype=float)
        return self._body_dynamics(q, np.zeros(self.n))[0]

    def quadratic_velocity(self, q, qd) -> np.ndarray:
        """Quadratic-velocity vector Q_v, shape (n,), N and N m."""
        return self._body_dynamics(np.asarray(q, dtype=float), np.asarray(qd, dtype=float))[1]

    def _forces(self, t, q, qd) -> np.ndarray:
        Q = np.zeros(self.n)
        for f in self.forces:
            if isinstance(f, GeneralizedForce):
                v = np.asarray(f.function(t, q, qd), dtype=float).reshape(-1)
                if v.shape != (self.n,):
                    raise ParameterError(f"GeneralizedForce {f.name!r} must return shape ({self.n},), got {v.shape}")
                Q += v
            else:
                s = self.body_slice(f.body)
                Q[s] += f.generalized(t, q, qd, q[s][3:], self._body[f.body].sequence)
        return Q

    def applied_forces(self, t, q, qd) -> np.ndarray:
        """Generalised applied forces Q_e (gravity and the system's forces), shape (n,)."""
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        return self._body_dynamics(q, qd)[2] + self._forces(t, q, qd)

    def accelerations(self, t, q, qd, alpha=0.0, beta=0.0):
        """Solve the augmented equations for accelerations and multipliers.

        Parameters
        ----------
        t : float
            Time, s.
        q, qd : array_like, shape (n,)
            Coordinates and velocities.
        alpha, beta : float, default 0
            Baumgarte gains, 1/s.

        Returns
        -------
        qdd : ndarray, shape (n,)
            Accelerations, m/s² and rad/s².
        lam : ndarray, shape (m,)
            Lagrange multipliers (``-C_qᵀ λ`` is the constraint force).

        Raises
        ------
        ConstraintError
            If the augmented matrix is singular.
        """
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        M, Qv, Qg = self._body_dynamics(q, qd)
        rhs_top = Qg + Qv + self._forces(t, q, qd)
        if not self.m:
            try:
                return np.linalg.solve(M, rhs_top), np.zeros(0)
            except np.linalg.LinAlgError:
                raise ConstraintError(self._singular_message(t, q)) from None
        C, Cq, Ct, Qd = self.constraint_terms(t, q, qd)
        gamma = Qd - 2.0 * alpha * (Cq @ qd + Ct) - beta**2 * C
        K = np.zeros((self.n + self.m, self.n + self.m))
        K[:self.n, :self.n] = M
        K[:self.n, self.n:] = Cq.T
        K[self.n:, :self.n] = Cq
        try:
            x = np.linalg.solve(K, np.concatenate([rhs_top, gamma]))
        except np.linalg.LinAlgError:
            raise ConstraintError(self._singular_message(t, q)) from None
        return x[:self.n], x[self.n:]

    def rhs(self, t, y, alpha=0.0, beta=0.0) -> np.ndarray:
        """First-order right-hand side ``y' = [q', q'']`` for ``y = [q, q']``, shape (2n,)."""
        q, qd = y[:self.n], y[self.n:]
        qdd, _ = self.accelerations(t, q, qd, alpha, beta)
        return np.concatenate([qd, qdd])

    def _singular_message(self, t, q) -> str:
        margins = self.gimbal_margins(q)
        near = [f"{b} (|det G| = {g:.1e})" for b, g in zip(self.body_names, margins) if g < 1e-6]
        hint = (f"bodies at their Euler singularity: {', '.join(near)}; choose another sequence "
                "or fix those angles by constraints") if near else (
                "check for redundant constraints or a body whose inertia leaves a free direction")
        return f"the augmented equations are singular at t = {t:g} s: {hint}"

    def check_regular(self, t, q, qd=None, rtol=1e-12) -> None:
        """Raise ConstraintError if C_q is rank deficient or the augmented matrix is singular.

        Parameters
        ----------
        t : float
            Time, s.
        q : array_like, shape (n,)
        qd : array_like, shape (n,), optional
        rtol : float
            Relative singular-value threshold.
        """
        q = np.asarray(q, dtype=float)
        qd = np.zeros(self.n) if qd is None else np.asarray(qd, dtype=float)
        M = self.mass_matrix(q)
        if self.m:
            Cq = self.constraint_terms(t, q, qd).Cq
            sv = np.linalg.svd(Cq, compute_uv=False)
            rank = int(np.sum(sv > rtol * max(sv[0], 1e-300)))
            if rank < self.m:
                raise ConstraintError(
                    f"the {self.m} constraint equations are redundant at t = {t:g} s "
                    f"(C_q has rank {rank}); remove dependent equations (e.g. do not combine a "
                    "revolute joint with angle constraints that fix the same rotation)"
                )
            if self.m > self.n:
                raise ConstraintError(f"{self.m} constraint equations for {self.n} coordinates")
            K = np.block([[M, Cq.T], [Cq, np.zeros((self.m, self.m))]])
        else:
            K = M
        sv = np.linalg.svd(K, compute_uv=False)
        if sv[-1] <= rtol * sv[0]:
            raise ConstraintError(self._singular_message(t, q))

    # ------------------------------------------------------------------ energy
    def kinetic_energy(self, q, qd) -> float:
        """Kinetic energy ``1/2 q'ᵀ M q'``, J."""
        qd = np.asarray(qd, dtype=float)
        return 0.5 * float(qd @ self.mass_matrix(q) @ qd)

    def potential_energy(self, q) -> float:
        """Gravitational potential energy ``-Σ m_i g·r_c,i``, J (zero at the origin)."""
        q = np.asarray(q, dtype=float)
        return -float(sum(b.mass * self.gravity @ self.com_position(b.name, q) for b in self.bodies))

    # -------------------------------------------------------- initial conditions
    def _free_mask(self, keep) -> np.ndarray:
        free = np.ones(self.n, dtype=bool)
        for k in keep:
            free[self.coordinate_index(k)] = False
        return free

    def consistent_initial_conditions(self, q0, qd0=None, t0=0.0, *, keep=(), keep_velocity=(),
                                      tol=1e-12, max_iter=50):
        """Find ``q, q'`` with ``C(q, t0) = 0`` and ``C_q q' + C_t = 0`` close to a guess.

        Positions: Gauss-Newton with minimum-norm steps on the coordinates
        not in ``keep`` (those in ``keep`` are held exactly), so the result
        is close to ``q0`` (norm mixes m and rad). Velocities: the
        minimum-norm correction of ``qd0`` on the coordinates not in
        ``keep_velocity``, which is exact because the velocity equations are
        linear.

        Parameters
        ----------
        q0 : array_like, shape (n,), or mapping
            Guess (see :meth:`pack`).
        qd0 : array_like, shape (n,), or mapping, optional
            Velocity guess (default zeros).
        t0 : float
            Time, s.
        keep, keep_velocity : sequence of str or int
            Coordinates (names or indices) to hold at their guessed value.
        tol : float
            Tolerance on ``max |C|`` and ``max |C_q q' + C_t|``.
        max_iter : int
            Newton iterations.

        Returns
        -------
        q, qd : ndarray, shape (n,)

        Raises
        ------
        ConstraintError
            If the constraints cannot be satisfied with the free coordinates.
        """
        q = self.pack(q0)
        qd = np.zeros(self.n) if qd0 is None else self.pack(qd0)
        if not self.m:
            return q, qd
        free = self._free_mask(keep)
        zero = np.zeros(self.n)
        C = self.constraint_terms(t0, q, zero).C
        for _ in range(max_iter):
            if np.max(np.abs(C)) <= tol:
                break
            Cq = self.constraint_terms(t0, q, zero).Cq
            dq = np.linalg.lstsq(Cq[:, free], -C, rcond=None)[0]
            q[free] += dq
            C = self.constraint_terms(t0, q, zero).C
        if not np.max(np.abs(C)) <= tol:
            worst = self.row_labels[int(np.argmax(np.abs(C)))]
            raise ConstraintError(
                f"could not satisfy the position constraints at t = {t0:g} s: max |C| = "
                f"{np.max(np.abs(C)):.3e} (equation {worst!r}); improve the guess q0 or keep fewer "
                f"coordinates fixed (kept: {list(keep)})"
            )
        freev = self._free_mask(keep_velocity)
        _, Cq, Ct, _ = self.constraint_terms(t0, q, qd)
        dv = np.linalg.lstsq(Cq[:, freev], -(Cq @ qd + Ct), rcond=None)[0]
        qd[freev] += dv
        res = Cq @ qd + Ct
        if not np.max(np.abs(res)) <= max(tol, 1e-10 * max(1.0, np.max(np.abs(qd)))):
            raise ConstraintError(
                f"could not satisfy the velocity constraints at t = {t0:g} s: max |C_q q' + C_t| = "
                f"{np.max(np.abs(res)):.3e}; keep fewer velocities fixed (kept: {list(keep_velocity)})"
            )
        return q, qd

    def project(self, t, q, qd, iterations=3):
        """Project a state back onto the constraint manifold (minimum-norm, all coordinates free).

        Returns
        -------
        q, qd : ndarray, shape (n,)
        """
        q = np.array(q, dtype=float)
        qd = np.array(qd, dtype=float)
        if not self.m:
            return q, qd
        for _ in range(iterations):
            C, Cq, _, _ = self.constraint_terms(t, q, qd)
            q -= np.linalg.lstsq(Cq, C, rcond=None)[0]
        _, Cq, Ct, _ = self.constraint_terms(t, q, qd)
        qd -= np.linalg.lstsq(Cq, Cq @ qd + Ct, rcond=None)[0]
        return q, qd
