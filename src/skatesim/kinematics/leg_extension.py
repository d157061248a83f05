"""Leg extensions (u, v) and steer angles from positions, in the project frame.

Project frame: x forward, y to the skater's left, z up. For skate ``s`` with
steer (heading) angle ``psi`` (from +x, counter-clockwise), blade direction
``t = (cos psi, sin psi)`` and outward normal ``n_out`` (``+90 deg`` from
``t`` for the left skate, ``-90 deg`` for the right)::

    r_skate = r_body - u t + v n_out                                  (1)

so ``u`` is how far the skate is *behind* the body along its blade and ``v``
how far it is *outside* the body across its blade. This is eq. 30 of seed
000 written in the project frame (the paper's y axis points to the right and
its right-skate steer angle is mirrored: ``theta_LS = psi_l``,
``theta_RS = -psi_r``; see :mod:`skatesim.models.three_mass_2d`).
"""

from __future__ import annotations

import numpy as np

_SIGN = {"l": 1.0, "r": -1.0}


def side_sign(side: str) -> float:
    """+1 for the left skate, -1 for the right (outward is +y for the left)."""
    try:
        return _SIGN[side]
    except KeyError:
        raise ValueError(f"side must be 'l' or 'r', got {side!r}") from None


def blade_axes(steer, side: str) -> tuple[np.ndarray, np.ndarray]:
    """Unit blade direction and outward normal, each shape (..., 2)."""
    steer = np.asarray(steer, dtype=float)
    c, s = np.cos(steer), np.sin(steer)
    sg = side_sign(side)
    t = np.stack([c, s], axis=-1)
    n_out = sg * np.stack([-s, c], axis=-1)
    return t, n_out


def leg_extension(body_x, body_y, skate_x, skate_y, steer, side: str):
    """Invert eq. (1): leg extensions from positions and steer.

    Parameters
    ----------
    body_x, body_y, skate_x, skate_y : array_like, shape (N,)
        Positions in m, project frame.
    steer : array_like, shape (N,)
        Skate heading in rad (from +x, counter-clockwise).
    side : {'l', 'r'}

    Returns
    -------
    u, v : ndarray, shape (N,)
        Backward and outward leg extension in m.
    """
    t, n_out = blade_axes(steer, side)
    rx = np.asarray(skate_x, float) - np.asarray(body_x, float)
    ry = np.asarray(skate_y, float) - np.asarray(body_y, float)
    u = -(rx * t[..., 0] + ry * t[..., 1])
    v = rx * n_out[..., 0] + ry * n_out[..., 1]
    return u, v


def skate_position(body_x, body_y, u, v, steer, side: str):
    """Eq. (1): skate position from body position, leg extensions and steer (m)."""
    t, n_out = blade_axes(steer, side)
    u = np.asarray(u, float)
    v = np.asarray(v, float)
    x = np.asarray(body_x, float) - u * t[..., 0] + v * n_out[..., 0]
    y = np.asarray(body_y, float) - u * t[..., 1] + v * n_out[..., 1]
    return x, y


def steer_from_velocity(vx, vy):
    """Skate heading from its velocity (eq. 31 of Schwab et al., project frame), rad.

    Valid for a skate on the ice, whose velocity lies along its blade (no
    lateral slip). Unwrapped so that it is continuous in time.
    """
    return np.unwrap(np.arctan2(np.asarray(vy, float), np.asarray(vx, float)))


# --------------------------------------------------------------------------- jets
# A "jet" here is a value with its first and second time derivatives, shape
# (3, 3, n): [derivative order 0..2][u, v, steer][time]. The models need the
# leg-extension coordinates as jets on each segment between skate switches.

def extension_jets_from_relative(r, steer):
    """Jets of (u, v, steer) from jets of the relative position and the steer.

    Parameters
    ----------
    r : ndarray, shape (3, 2, n)
        ``skate - body`` (x, y) and its first two derivatives, m, m/s, m/s^2.
    steer : ndarray, shape (3, n)
        Steer angle and its first two derivatives, rad, rad/s, rad/s^2.
    side : see :func:`extension_jets`.

    Returns
    -------
    ndarray, shape (3, 3, n)
        ``[order][u, v_signed_left, steer]`` where the middle entry is the
        projection on the LEFT normal ``(-sin, cos)``; multiply by the side
        sign to get v. Product rule on eq. (1): ``u = -r.t``,
        ``v = sign * r.nl`` with ``t' = psi' nl`` and ``nl' = -psi' t``.
    """
    p, dp, ddp = steer
    c, s = np.cos(p), np.sin(p)
    t = np.array([c, s])
    nl = np.array([-s, c])
    r0, r1, r2 = r
    dot = lambda a, b: a[0] * b[0] + a[1] * b[1]  # noqa: E731
    u = -dot(r0, t)
    du = -(dot(r1, t) + dp * dot(r0, nl))
    ddu = -(dot(r2, t) + 2 * dp * dot(r1, nl) + ddp * dot(r0, nl) - dp**2 * dot(r0, t))
    w = dot(r0, nl)
    dw = dot(r1, nl) - dp * dot(r0, t)
    ddw = dot(r2, nl) - 2 * dp * dot(r1, t) - ddp * dot(r0, t) - dp**2 * dot(r0, nl)
    return np.array([[u, w, p], [du, dw, dp], [ddu, ddw, ddp]])


def steer_jets_from_velocity(vel):
    """Jets of the heading of a velocity (eq. 31) from its derivatives.

    Parameters
    ----------
    vel : ndarray, shape (3, 2, n)
        Velocity (x, y) and its first two derivatives.

    Returns
    -------
    ndarray, shape (3, n)
        ``psi = atan2(vy, vx)``, ``psi'`` and ``psi''`` (rad, rad/s, rad/s^2).
    """
    (vx, vy), (ax, ay), (jx, jy) = vel
    q = vx**2 + vy**2
    num = vx * ay - vy * ax
    psi = np.unwrap(np.arctan2(vy, vx)) if np.ndim(vx) else np.arctan2(vy, vx)
    dpsi = num / q
    dnum = vx * jy - vy * jx
    dq = 2 * (vx * ax + vy * ay)
    ddpsi = (dnum * q - num * dq) / q**2
    return np.array([psi, dpsi, ddpsi])


class ExtensionJets:
    """Leg extension given directly as piecewise series of u, v, steer.

    Parameters
    ----------
    u, v, steer : PiecewiseSeries
        m, m, rad; one piece per segment between skate switches.
    """

    def __init__(self, u, v, steer):
        self.u, self.v, self.steer = u, v, steer

    def jets(self, piece: int, times) -> np.ndarray:
        """(3, 3, n) jets of (u, v, steer) from piece ``piece`` at ``times``."""
        times = np.asarray(times, float)
        series = (self.u.pieces[piece], self.v.pieces[piece], self.steer.pieces[piece])
        return np.array([[s(times, d) for s in series] for d in range(3)])


class RelativeJets:
    """Leg extension from fitted positions (Schwab et al. section 4.1, eq. 30-31).

    The skate position relative to the body is fitted (x and y), so the
    inertia of the skate mass follows the measured motion whatever steer is
    used to express it; the steer comes from a fitted steer signal or, by
    eq. 31, from the direction of the fitted skate velocity (valid while the
    skate is on the ice; for the airborne skate it is just the angle that
    expresses the measured relative position as u, v).

    Parameters
    ----------
    side : {'l', 'r'}
    rel_x, rel_y : PiecewiseSeries
        ``skate - body`` positions, m.
    body_x, body_y : PiecewiseSeries
        Body positions, m (for the skate velocity).
    steer : PiecewiseSeries or None
        Fitted steer angle, rad; None to use the velocity direction.
    skate_path : tuple of PiecewiseSeries or None
        Fitted absolute skate position (x, y), m, one piece per segment. On
        the pieces chosen by ``tangent`` the steer is the direction of this
        path's velocity, analytically (eq. 31 with its derivatives,
        :func:`steer_jets_from_velocity`): each segment uses the tangent of
        its own fitted path, up to and including a sample on a switch.
    tangent : sequence of bool or None
        Per piece, True to take the steer from ``skate_path`` instead of
        ``steer``. Default: every piece when ``steer`` is None and
        ``skate_path`` is given, none otherwise.
    """

    def __init__(self, side, rel_x, rel_y, body_x, body_y, steer=None, skate_path=None, tangent=None):
        self.side = side
        self.sign = side_sign(side)
        self.rel = (rel_x, rel_y)
        self.body = (body_x, body_y)
        self.steer = steer
        self.skate_path = skate_path
        if tangent is None:
            n = len(rel_x.pieces)
            tangent = [skate_path is not None and steer is None] * n
        if any(tangent) and skate_path is None:
            raise ValueError("RelativeJets: tangent pieces need skate_path")
        self.tangent = tuple(bool(x) for x in tangent)

    def steer_jets(self, piece: int, times) -> np.ndarray:
        """(3, n) steer angle and derivatives, rad."""
        times = np.asarray(times, float)
        if self.steer is not None and not self.tangent[piece]:
            s = self.steer.pieces[piece]
            return np.array([s(times, d) for d in range(3)])
        if self.tangent[piece]:
            vel = np.array([[self.skate_path[c].pieces[piece](times, d) for c in range(2)] for d in (1, 2, 3)])
            return steer_jets_from_velocity(vel)
        vel = np.array([[self.body[c].pieces[piece](times, d) + self.rel[c].pieces[piece](times, d)
                         for c in range(2)] for d in (1, 2, 3)])
        return steer_jets_from_velocity(vel)

    def jets(self, piece: int, times) -> np.ndarray:
        """(3, 3, n) jets of (u, v, steer) from piece ``piece`` at ``times``."""
        times = np.asarray(times, float)
        r = np.array([[self.rel[c].pieces[piece](times, d) for c in range(2)] for d in range(3)])
        out = extension_jets_from_relative(r, self.steer_jets(piece, times))
        out[:, 1] *= self.sign
        return out
