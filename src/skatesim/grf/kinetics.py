"""The point-mass kinetic model of Zhu et al. (eqs. 4–5, 11–12, 15–16).

``m a = A F + F_air(v) − m g e_z`` with ``A = T_blade − T_ice``
(:func:`skatesim.grf.blade.blade_matrix`) and ``M = m I`` (eq. 5). Eq. 16's
integrals are evaluated with the trapezoidal rule at the sample times: the
ice and gravity terms do not depend on the state, and the drag, which
depends on the simulated velocity, is resolved by fixed-point iteration, so
the result is the implicit trapezoidal solution (second order in the step),
computed for many candidate force histories at once.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ice_acceleration", "integrate", "required_force"]

_E_Z = np.array([0.0, 0.0, 1.0])


def ice_acceleration(A, F, mass: float, g: float):
    """Acceleration from the ice forces and gravity, ``(A F) / m − g e_z``.

    Parameters
    ----------
    A : ndarray, shape (N, 3, 4)
    F : ndarray, shape (..., N, 4)
        Force components (N).
    mass, g : float
        kg, m/s².

    Returns
    -------
    ndarray, shape (..., N, 3)
    """
    return np.einsum("kij,...kj->...ki", A, F) / mass - g * _E_Z


def _cumtrapz(y, dt, y0):
    """``y0 + ∫ y dt`` by the trapezoidal rule along the last axis (contiguous: fast)."""
    out = np.empty_like(y)
    out[..., 0] = 0.0
    np.cumsum(0.5 * (y[..., 1:] + y[..., :-1]) * dt, axis=-1, out=out[..., 1:])
    out += y0
    return out


def integrate(time, a_ice, p0, v0, mass: float, drag, *, tol: float = 1e-10, max_iter: int = 50):
    """Positions and velocities from eq. 16 for one or many force histories.

    Parameters
    ----------
    time : ndarray, shape (N,)
    a_ice : ndarray, shape (..., N, 3)
        :func:`ice_acceleration` (m/s²).
    p0, v0 : array_like, shape (3,)
        Initial position (m) and velocity (m/s), from the measurement.
    mass : float
    drag : callable
        Velocity (…, N, 3) → drag force (…, N, 3), N. A law with a true
        attribute ``forward_only`` (force along x from v_x alone) must also
        offer ``forward(v_x)`` → F_x; only the forward component is then iterated.
    tol : float
        Fixed-point tolerance on the velocity (m/s).

    Returns
    -------
    p, v, a : ndarray, shape (..., N, 3)
    """
    dt = np.diff(np.asarray(time, float))
    p0, v0 = np.asarray(p0, float), np.asarray(v0, float)
    # Components first, time last, so every running integral is contiguous.
    a = np.ascontiguousarray(np.moveaxis(np.asarray(a_ice, float), -1, 0))
    shape = (3,) + (1,) * (a.ndim - 1)
    v = _cumtrapz(a, dt, v0.reshape(shape))
    if not getattr(drag, "forward_only", False):
        for _ in range(max_iter):
            acc = a + np.moveaxis(drag(np.moveaxis(v, 0, -1)), -1, 0) / mass
            v_new = _cumtrapz(acc, dt, v0.reshape(shape))
            change, v = np.max(np.abs(v_new - v)), v_new
            if change < tol:
                break
        a = a + np.moveaxis(drag(np.moveaxis(v, 0, -1)), -1, 0) / mass
    else:
        for _ in range(max_iter):
            vx_new = _cumtrapz(a[0] + drag.forward(v[0]) / mass, dt, v0[0])
            change = np.max(np.abs(vx_new - v[0]))
            v[0] = vx_new
            if change < tol:
                break
        a = a.copy()
        a[0] += drag.forward(v[0]) / mass
    p = _cumtrapz(v, dt, p0.reshape(shape))
    back = lambda y: np.moveaxis(y, 0, -1)  # noqa: E731
    return back(p), back(v), back(a)


def required_force(acc, vel, mass: float, g: float, drag):
    """``b = m a_d + m g e_z − F_air(v_d)`` of eq. 13: the ice force the motion needs (N).

    Parameters
    ----------
    acc, vel : ndarray, shape (N, 3)
        Measured (desired) acceleration and velocity.

    Returns
    -------
    ndarray, shape (N, 3)
    """
    return mass * (np.asarray(acc, float) + g * _E_Z) - drag(np.asarray(vel, float))
