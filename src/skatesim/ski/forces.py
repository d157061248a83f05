"""Resistive forces of the ski models: quadratic air drag and Coulomb snow friction ``mu N``.

Both are force laws ``f(t, q, qd) -> (3,)`` for
:class:`skatesim.mechanics.PointForce`; they need the compiled system to
evaluate point velocities and multipliers, which they get through
:attr:`system` after the system is built (the force objects must exist
before the system, the system before the laws can be evaluated).

Snow friction (Bruzzo et al. (Sports Eng.) eq. 20, ``F = -mu F_normal``) depends on the normal
force, which is itself a constraint multiplier of the same equations: the
snow's vertical reaction on the ski, ``N = -λ_snow`` (``docs/mechanics.md``:
for ``PointOnSurface``, ``λ = -N``). Because the friction enters the
equations linearly, the coupled problem ``f = mu N(f)`` is solved *exactly*
at every evaluation: the augmented system is solved once without friction
(``N_0``) and once with a unit friction force (``N_1``), and
``f = mu N_0 / (1 - mu (N_1 - N_0))`` (no lagging, no iteration). A ski
that would be pulled off the snow (``N < 0``) gets no friction.
"""

from __future__ import annotations

import numpy as np

__all__ = ["QuadraticDrag", "CoupledSnowFriction"]


class QuadraticDrag:
    """Air drag ``F = -k |v| v`` at a body point, ``k = 1/2 rho C_d A`` (Bruzzo et al. (Sports Eng.) eq. 21, Bruzzo et al. 2013 eq. 21).

    Parameters
    ----------
    body : str
        Body name.
    point : array_like, shape (3,)
        Body-frame point whose velocity (relative to still air) is used, m.
    k : float
        ``1/2 rho C_d A``, N s²/m².
    """

    def __init__(self, body: str, point, k: float):
        self.body = body
        self.point = np.asarray(point, dtype=float).reshape(3)
        self.k = float(k)
        self.system = None

    def __call__(self, t, q, qd):
        v = self.system.point_velocity(self.body, self.point, q, qd)
        return -self.k * np.linalg.norm(v) * v


class CoupledSnowFriction:
    """Coulomb friction ``mu N`` on the ski against its sliding direction, with ``N`` from the snow multiplier.

    Parameters
    ----------
    body : str
        The ski.
    point : array_like, shape (3,)
        Body-frame point whose velocity sets the sliding direction, m.
    direction : array_like, shape (3,)
        Global unit direction of the track line (the ski slides along it).
    mu : float
        Friction coefficient, -.
    constraint : str
        Name of the ``PointOnSurface`` constraint whose multiplier is ``-N``.
    v_eps : float, default 0.01
        Speed (m/s) below which the direction is smoothed
        (``v / sqrt(v² + v_eps²)``), so the law stays continuous at rest.

    Notes
    -----
    Set :attr:`gains` to the Baumgarte ``(alpha, beta)`` the integrator uses,
    so that the normal force is the one of the stabilised equations that
    are actually integrated.
    """

    def __init__(self, body: str, point, direction, mu: float, constraint: str, v_eps: float = 0.01):
        self.body = body
        self.point = np.asarray(point, dtype=float).reshape(3)
        d = np.asarray(direction, dtype=float).reshape(3)
        self.direction = d / np.linalg.norm(d)
        self.mu = float(mu)
        self.constraint = constraint
        self.v_eps = float(v_eps)
        self.gains = (0.0, 0.0)
        self.system = None
        self._inside = False
        self._value = np.zeros(3)

    def __call__(self, t, q, qd):
        if self._inside:      # called from the two probing solves below
            return self._value
        if self.mu == 0.0:
            return np.zeros(3)
        sys = self.system
        v = float(sys.point_velocity(self.body, self.point, q, qd) @ self.direction)
        unit = -self.direction * v / np.sqrt(v * v + self.v_eps**2)
        row = sys.rows[self.constraint].start
        self._inside = True
        try:
            self._value = np.zeros(3)
            n0 = -sys.accelerations(t, q, qd, *self.gains)[1][row]
            self._value = unit
            n1 = -sys.accelerations(t, q, qd, *self.gains)[1][row]
        finally:
            self._inside = False
        den = 1.0 - self.mu * (n1 - n0)
        f = self.mu * n0 / den if den > 0 else 0.0
        return max(f, 0.0) * unit
