"""Library of holonomic constraints ``C(q, t) = 0``.

Every constraint is a small object that writes its residual with the
symbols of a :class:`~skatesim.mechanics.symbolic.SymbolicContext`; the
Jacobian ``C_q``, ``C_t`` and ``Q_d`` are derived from it by sympy
(:func:`~skatesim.mechanics.symbolic.derive_terms`), never typed in.

Bodies are given by name (or as :class:`RigidBody`); the fixed global frame
is ``"ground"`` (:data:`GROUND`), and points and directions "on the
ground" are global coordinates. Points on bodies are body-frame
coordinates, m; directions need not be unit vectors (they are
normalised).

Sign of the multipliers: the equations of motion are
``M q'' + C_qᵀ λ = Q_e + Q_v``, so the constraint's generalised force on
the bodies is ``-C_qᵀ λ`` (see :mod:`skatesim.mechanics.reactions`).

==========================  ===  ============================================================
class                       eqs  residual
==========================  ===  ============================================================
``PointOnSurface``          1    ``z_P - h(x_P, y_P, t)`` (Bruzzo et al. 2013/004 eq. C1: ``R_3 - f(t)``)
``PointOnLine``             1    ``(x_P - x0) sin(psi) - (y_P - y0) cos(psi)`` (eq. C2)
``FixedAngles``             k    ``phi_k - c_k`` (eqs. C3-C5)
``PrescribedAngles``        k    ``phi_k - phi_k(t)`` (Bruzzo et al. (Sports Eng.) C9-C11)
``Spherical``               3    ``r_Pi - r_Pj`` (eqs. C6-C8)
``Revolute``                5    ``r_Pi - r_Pj``, ``f_iᵀ h_j``, ``g_iᵀ h_j`` (Bruzzo et al. (Sports Eng.) C12-C16)
``Prismatic``               5    ``f_iᵀ h_j, g_iᵀ h_j, f_iᵀ d, g_iᵀ d, g_iᵀ f_j`` (Bruzzo et al. 2013 C9-C13)
``PrescribedDistance``      1    ``|r_Pj - r_Pi| - d(t)`` (Bruzzo et al. 2013 eq. 14)
``PrescribedPoint``         k    ``r_P[k] - f_k(t)`` (Bruzzo et al. 2013 C15-C17)
==========================  ===  ============================================================
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from ..errors import ParameterError, SkatesimError
from .bodies import GROUND, RigidBody


class ConstraintError(SkatesimError):
    """The constraints cannot be satisfied, are redundant, or make the equations singular."""


_ANGLE_LABELS = ("phi1", "phi2", "phi3")
_AXIS_LABELS = ("x", "y", "z")


def _body_name(body) -> str:
    if isinstance(body, RigidBody):
        return body.name
    if isinstance(body, str):
        return body
    raise ParameterError(f"a body must be a RigidBody or a body name (or {GROUND!r}), got {body!r}")


def _vector(value, what: str) -> np.ndarray:
    v = np.array(value, dtype=float).reshape(-1)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ParameterError(f"{what} must be 3 finite numbers, got {value!r}")
    return v


def _unit(value, what: str) -> np.ndarray:
    v = _vector(value, what)
    norm = np.linalg.norm(v)
    if norm < 1e-12:
        raise ParameterError(f"{what} must be a non-zero direction, got {value!r}")
    return v / norm


def perpendicular(axis) -> np.ndarray:
    """A unit vector perpendicular to ``axis``, by a fixed rule.

    The rule (cross product with the coordinate axis least aligned with
    ``axis``, then normalised) depends only on the components of ``axis``,
    so two bodies with equal axis components get equal perpendiculars.

    Parameters
    ----------
    axis : array_like, shape (3,)

    Returns
    -------
    ndarray, shape (3,)
    """
    h = _unit(axis, "axis")
    e = np.eye(3)[int(np.argmin(np.abs(h)))]
    f = np.cross(h, e)
    return f / np.linalg.norm(f)


def _frame(axis, normal, what: str):
    """Unit axis h, and the perpendicular pair f, g = h x f, of a joint on one body."""
    h = _unit(axis, f"{what} axis")
    if normal is None:
        f = perpendicular(h)
    else:
        n = _vector(normal, f"{what} normal")
        f = n - h * float(h @ n)
        if np.linalg.norm(f) < 1e-9 * max(np.linalg.norm(n), 1e-300):
            raise ParameterError(f"{what} normal {normal!r} must not be parallel to its axis {axis!r}")
        f = f / np.linalg.norm(f)
    return h, f, np.cross(h, f)


class Constraint:
    """Base class: a named group of holonomic constraint equations.

    Subclasses set :attr:`bodies` (names, possibly ``"ground"``),
    :attr:`labels` (one per equation), :attr:`points` (body name -> body-frame
    point, m, about which its reaction moment is reported) and implement
    :meth:`residual`.

    Parameters
    ----------
    name : str or None
        Identifier used in results (``lambda_{name}_{label}``); ``None`` lets
        the system name it ``{kind}{index}``.
    """

    kind = "constraint"

    def __init__(self, name=None):
        if name is not None and (not isinstance(name, str) or not name.isidentifier()):
            raise ParameterError(f"constraint name must be a Python identifier, got {name!r}")
        self.name = name
        self.bodies: tuple[str, ...] = ()
        self.labels: tuple[str, ...] = ()
        self.points: dict[str, np.ndarray] = {}

    @property
    def n_equations(self) -> int:
        """Number of scalar equations."""
        return len(self.labels)

    def residual(self, ctx) -> sp.Matrix:
        """Residual ``C(q, t)``, sympy Matrix of shape (n_equations, 1)."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, bodies={self.bodies})"


class _OneBody(Constraint):
    def __init__(self, body, point, name):
        super().__init__(name)
        b = _body_name(body)
        if b == GROUND:
            raise ParameterError(f"{type(self).__name__} acts on a body, not on {GROUND!r}")
        self.body = b
        self.point = _vector(point, f"{type(self).__name__} point")
        self.bodies = (b,)
        self.points = {b: self.point}


class PointOnSurface(_OneBody):
    """A body point stays on the surface ``z = h(x, y, t)``.

    Residual ``C = z_P - h(x_P, y_P, t)`` (1 equation; Bruzzo et al. 2013 eq. 3 with
    ``P`` the body origin and ``h = f_3^1(t)``).

    Parameters
    ----------
    body : str or RigidBody
    point : array_like, shape (3,), default (0, 0, 0)
        The point in the body frame, m.
    height : float, sympy.Expr, callable
        ``h``, m: a constant; a sympy expression in symbols named ``x``,
        ``y``, ``t`` (e.g. ``-sympy.tan(0.1) * x`` for an incline rising
        toward -x); a time function ``f(t, deriv=0)``; or a Python function
        ``h(x, y, t)`` built from sympy operations.
    name : str, optional
    """

    kind = "surface"

    def __init__(self, body, point=(0.0, 0.0, 0.0), height=0.0, name=None):
        super().__init__(body, point, name)
        self.height = height
        self.labels = ("z",)

    def residual(self, ctx):
        r = ctx.point(self.body, self.point)
        h = ctx.height(self.height, r[0], r[1], f"height of {self.name or self.kind}")
        return sp.Matrix([r[2] - h])


class PointOnLine(_OneBody):
    """A body point stays on a vertical plane through a horizontal line at a heading.

    Residual ``C = (x_P - x0) sin(psi) - (y_P - y0) cos(psi)`` (1 equation;
    Bruzzo et al. 2013 eq. 4 with ``x0 = y0 = 0``). ``psi`` is the heading in the
    horizontal plane from +x, counter-clockwise positive (the project's
    steer convention). Bruzzo et al. 2013 writes ``phi^1`` (the body's own first Euler
    angle) instead of ``psi``; with C3 fixing ``phi^1 = psi`` both give the
    same motion, but the split of the reaction between C2 and C3 differs.

    Parameters
    ----------
    body : str or RigidBody
    point : array_like, shape (3,), default (0, 0, 0)
        Body-frame point, m.
    heading : float or scalar spec
        ``psi``, rad (a constant, or a prescribed function of time).
    through : array_like, shape (2,), default (0, 0)
        ``(x0, y0)``, a point of the line, m.
    name : str, optional
    """

    kind = "line"

    def __init__(self, body, point=(0.0, 0.0, 0.0), heading=0.0, through=(0.0, 0.0), name=None):
        super().__init__(body, point, name)
        self.heading = heading
        through = np.array(through, dtype=float).reshape(-1)
        if through.shape != (2,) or not np.all(np.isfinite(through)):
            raise ParameterError(f"PointOnLine through must be (x0, y0) in m, got {through!r}")
        self.through = through
        self.labels = ("lateral",)

    def residual(self, ctx):
        r = ctx.point(self.body, self.point)
        psi = ctx.scalar(self.heading, f"heading of {self.name or self.kind}")
        x0, y0 = (float(v) for v in self.through)
        return sp.Matrix([(r[0] - x0) * sp.sin(psi) - (r[1] - y0) * sp.cos(psi)])


class PrescribedAngles(Constraint):
    """Some Euler angles of a body follow prescribed functions of time.

    Residual ``C_k = phi_k - phi_k(t)`` for each selected angle (Bruzzo et al. (Sports Eng.)
    eqs. 11-13).

    Parameters
    ----------
    body : str or RigidBody
    angles : sequence of scalar specs
        One value per selected index, rad: numbers, sympy expressions in
        ``t`` or functions ``f(t, deriv=0)``.
    indices : sequence of int, default (0, 1, 2)
        Which angles (0 = phi1, 1 = phi2, 2 = phi3).
    name : str, optional
    """

    kind = "angles"

    def __init__(self, body, angles, indices=(0, 1, 2), name=None):
        super().__init__(name)
        b = _body_name(body)
        if b == GROUND:
            raise ParameterError(f"{type(self).__name__} acts on a body, not on {GROUND!r}")
        indices = tuple(int(i) for i in indices)
        if not indices or len(set(indices)) != len(indices) or not all(0 <= i <= 2 for i in indices):
            raise ParameterError(f"angle indices must be distinct values of 0, 1, 2, got {indices}")
        angles = list(angles) if not np.isscalar(angles) else [angles]
        if len(angles) != len(indices):
            raise ParameterError(f"give one angle per index: {len(angles)} angles for indices {indices}")
        self.body, self.indices, self.angles = b, indices, angles
        self.bodies = (b,)
        self.labels = tuple(_ANGLE_LABELS[i] for i in indices)
        self.points = {b: np.zeros(3)}

    def residual(self, ctx):
        q = ctx.coordinates(self.body)
        return sp.Matrix([
            q[3 + i] - ctx.scalar(a, f"angle {_ANGLE_LABELS[i]} of {self.name or self.kind}")
            for i, a in zip(self.indices, self.angles)
        ])


class FixedAngles(PrescribedAngles):
    """Some Euler angles of a body are constant: ``C_k = phi_k - c_k`` (Bruzzo et al. 2013 eqs. 5-7).

    Parameters
    ----------
    body : str or RigidBody
    values : sequence of float
        The constants ``c_k``, rad, one per index.
    indices : sequence of int, default (0, 1, 2)
    name : str, optional
    """

    kind = "fixed_angles"

    def __init__(self, body, values, indices=(0, 1, 2), name=None):
        values = [values] if np.isscalar(values) else list(values)
        for v in values:
            if not np.isfinite(float(v)):
                raise ParameterError(f"fixed angles must be finite numbers (rad), got {values!r}")
        super().__init__(body, [float(v) for v in values], indices, name)


class _TwoBody(Constraint):
    def __init__(self, body_i, point_i, body_j, point_j, name):
        super().__init__(name)
        bi, bj = _body_name(body_i), _body_name(body_j)
        if bi == bj:
            raise ParameterError(f"{type(self).__name__} needs two different bodies, got {bi!r} twice")
        self.body_i, self.body_j = bi, bj
        self.point_i = _vector(point_i, f"{type(self).__name__} point_i")
        self.point_j = _vector(point_j, f"{type(self).__name__} point_j")
        self.bodies = (bi, bj)
        self.points = {b: p for b, p in ((bi, self.point_i), (bj, self.point_j)) if b != GROUND}


class Spherical(_TwoBody):
    """Spherical (ball) joint: point ``P_i`` of body i coincides with ``P_j`` of body j.

    Residual ``C = R_i + A_i p_i - R_j - A_j p_j`` (3 equations, Bruzzo et al. 2013
    eq. 8). Either body may be ``"ground"`` (its point is then global).

    Parameters
    ----------
    body_i, body_j : str or RigidBody
    point_i, point_j : array_like, shape (3,)
        The joint point in each body's frame, m.
    name : str, optional
    """

    kind = "spherical"

    def __init__(self, body_i, point_i, body_j, point_j, name=None):
        super().__init__(body_i, point_i, body_j, point_j, name)
        self.labels = _AXIS_LABELS

    def residual(self, ctx):
        return ctx.point(self.body_i, self.point_i) - ctx.point(self.body_j, self.point_j)


class Revolute(_TwoBody):
    """Revolute (hinge) joint: a common point and a common axis.

    Residuals (5 equations, Bruzzo et al. (Sports Eng.) eqs. 14-16): ``r_Pi - r_Pj`` (3) and
    ``f_iᵀ h_j``, ``g_iᵀ h_j``, where ``h_j`` is body j's axis and ``f_i``,
    ``g_i`` are two unit vectors of body i perpendicular to its axis.

    Parameters
    ----------
    body_i, body_j : str or RigidBody
    point_i, point_j : array_like, shape (3,)
        A point of the hinge axis in each body's frame, m.
    axis_i, axis_j : array_like, shape (3,)
        The hinge direction in each body's frame.
    name : str, optional
    """

    kind = "revolute"

    def __init__(self, body_i, point_i, axis_i, body_j, point_j, axis_j, name=None):
        super().__init__(body_i, point_i, body_j, point_j, name)
        self.axis_i, self.f_i, self.g_i = _frame(axis_i, None, "Revolute body_i")
        self.axis_j = _unit(axis_j, "Revolute body_j axis")
        self.labels = ("x", "y", "z", "axis_f", "axis_g")

    def residual(self, ctx):
        d = ctx.point(self.body_i, self.point_i) - ctx.point(self.body_j, self.point_j)
        h_j = ctx.direction(self.body_j, self.axis_j)
        f_i = ctx.direction(self.body_i, self.f_i)
        g_i = ctx.direction(self.body_i, self.g_i)
        return sp.Matrix([d[0], d[1], d[2], f_i.dot(h_j), g_i.dot(h_j)])


class Prismatic(_TwoBody):
    """Prismatic (sliding) joint: one relative translation along a common axis.

    Residuals (5 equations, Bruzzo et al. 2013 eqs. 9-13, with ``r_1^2 = f_i``,
    ``r_2^2 = g_i``, ``r_3^3 = h_j``, ``r_1^3 = f_j``, ``r_Align = d``)::

        f_iᵀ h_j = 0,  g_iᵀ h_j = 0          axes parallel
        f_iᵀ d   = 0,  g_iᵀ d   = 0          P_j on the axis of body i, d = r_Pj - r_Pi
        g_iᵀ f_j = 0                         no relative rotation about the axis

    ``h_i`` (axis of body i), ``f_i`` (its normal) and ``g_i = h_i × f_i``
    are fixed on body i; ``h_j``, ``f_j`` on body j. The joint is assembled
    when ``h_j ∥ h_i`` and ``f_j ∥ f_i``. By default each normal comes from
    its axis by the same rule (:func:`perpendicular`), so two bodies whose
    axis components agree are assembled with equal orientations.

    Parameters
    ----------
    body_i, body_j : str or RigidBody
        Either may be ``"ground"`` (then its point/axis are global).
    point_i, point_j : array_like, shape (3,)
        A point on the sliding axis in each body's frame, m.
    axis_i, axis_j : array_like, shape (3,)
        The sliding direction in each body's frame.
    normal_i, normal_j : array_like, shape (3,), optional
        Reference normals (made perpendicular to the axis).
    name : str, optional
    """

    kind = "prismatic"

    def __init__(self, body_i, point_i, axis_i, body_j, point_j, axis_j,
                 normal_i=None, normal_j=None, name=None):
        super().__init__(body_i, point_i, body_j, point_j, name)
        self.axis_i, self.f_i, self.g_i = _frame(axis_i, normal_i, "Prismatic body_i")
        self.axis_j, self.f_j, _ = _frame(axis_j, normal_j, "Prismatic body_j")
        self.labels = ("axis_f", "axis_g", "offset_f", "offset_g", "twist")

    def residual(self, ctx):
        d = ctx.point(self.body_j, self.point_j) - ctx.point(self.body_i, self.point_i)
        f_i = ctx.direction(self.body_i, self.f_i)
        g_i = ctx.direction(self.body_i, self.g_i)
        h_j = ctx.direction(self.body_j, self.axis_j)
        f_j = ctx.direction(self.body_j, self.f_j)
        return sp.Matrix([f_i.dot(h_j), g_i.dot(h_j), f_i.dot(d), g_i.dot(d), g_i.dot(f_j)])


class PrescribedDistance(_TwoBody):
    """The distance between two points follows ``d(t)`` (leg extension, Bruzzo et al. 2013 eq. 14).

    Residual ``C = |r_Pj - r_Pi| - d(t)`` (1 equation). Written with the
    norm rather than its square so that the multiplier is a force (N): the
    reaction on body j is ``-λ u`` with ``u`` the unit vector from ``P_i`` to
    ``P_j`` (``λ > 0``: the points are pulled together, tension; a pushing
    leg has ``λ < 0``). Undefined when the points coincide.

    Parameters
    ----------
    body_i, body_j : str or RigidBody
    point_i, point_j : array_like, shape (3,)
        Body-frame points, m.
    distance : scalar spec
        ``d(t)``, m: a number, sympy expression in ``t`` or ``f(t, deriv=0)``.
    name : str, optional
    """

    kind = "distance"

    def __init__(self, body_i, point_i, body_j, point_j, distance, name=None):
        super().__init__(body_i, point_i, body_j, point_j, name)
        self.distance = distance
        self.labels = ("d",)

    def residual(self, ctx):
        d = ctx.point(self.body_j, self.point_j) - ctx.point(self.body_i, self.point_i)
        target = ctx.scalar(self.distance, f"distance of {self.name or self.kind}")
        return sp.Matrix([sp.sqrt(d.dot(d)) - target])


class PrescribedPoint(_OneBody):
    """Components of a body point follow a prescribed trajectory ``r(t)`` (Bruzzo et al. 2013 eqs. 15-17).

    Residual ``C_k = r_P[k] - f_k(t)`` for each selected global axis.

    Parameters
    ----------
    body : str or RigidBody
    point : array_like, shape (3,)
        Body-frame point, m.
    trajectory : sequence of scalar specs
        One per axis, m: numbers, sympy expressions in ``t`` or
        ``f(t, deriv=0)``.
    axes : sequence of int, default (0, 1, 2)
        Global axes (0 = x, 1 = y, 2 = z).
    name : str, optional
    """

    kind = "trajectory"

    def __init__(self, body, point, trajectory, axes=(0, 1, 2), name=None):
        super().__init__(body, point, name)
        axes = tuple(int(a) for a in axes)
        if not axes or len(set(axes)) != len(axes) or not all(0 <= a <= 2 for a in axes):
            raise ParameterError(f"trajectory axes must be distinct values of 0, 1, 2, got {axes}")
        trajectory = list(trajectory)
        if len(trajectory) != len(axes):
            raise ParameterError(f"give one trajectory component per axis: {len(trajectory)} for axes {axes}")
        self.axes, self.trajectory = axes, trajectory
        self.labels = tuple(_AXIS_LABELS[a] for a in axes)

    def residual(self, ctx):
        r = ctx.point(self.body, self.point)
        return sp.Matrix([
            r[a] - ctx.scalar(f, f"trajectory {_AXIS_LABELS[a]} of {self.name or self.kind}")
            for a, f in zip(self.axes, self.trajectory)
        ])
