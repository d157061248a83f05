"""Leg extension (eq. 30 of Schwab et al. in the project frame: x forward, y LEFT) and its jets."""

from __future__ import annotations

import numpy as np
import pytest

from skatesim.kinematics.leg_extension import (
    ExtensionJets,
    RelativeJets,
    blade_axes,
    extension_jets_from_relative,
    leg_extension,
    side_sign,
    skate_position,
    steer_from_velocity,
    steer_jets_from_velocity,
)
from skatesim.signals.fourier import FourierSeries, PiecewiseSeries


def test_hand_computed_geometry():
    # Steer 0: left skate outside = +y (left), right skate outside = -y; u > 0 = behind.
    x, y = skate_position(0.0, 0.0, 0.1, 0.5, 0.0, "l")
    assert (float(x), float(y)) == pytest.approx((-0.1, 0.5), abs=1e-15)
    x, y = skate_position(0.0, 0.0, 0.1, 0.5, 0.0, "r")
    assert (float(x), float(y)) == pytest.approx((-0.1, -0.5), abs=1e-15)
    # Left blade heading +y (psi = 90 deg): behind is -y, outside (left of the blade) is -x.
    x, y = skate_position(1.0, 2.0, 0.2, 0.3, np.pi / 2, "l")
    assert (float(x), float(y)) == pytest.approx((0.7, 1.8), abs=1e-15)
    # Right skate steered outward (toe to the right, psi < 0): its outward normal is the
    # blade direction turned clockwise, so a pure outward extension moves the skate to the
    # right and slightly backward.
    x, y = skate_position(0.0, 0.0, 0.0, 1.0, -0.2, "r")
    assert (float(x), float(y)) == pytest.approx((-np.sin(0.2), -np.cos(0.2)), abs=1e-15)


def test_blade_axes_are_orthonormal_and_outward():
    psi = np.linspace(-1, 1, 7)
    for side in ("l", "r"):
        t, n = blade_axes(psi, side)
        np.testing.assert_allclose(np.sum(t * t, -1), 1, atol=1e-15)
        np.testing.assert_allclose(np.sum(n * n, -1), 1, atol=1e-15)
        np.testing.assert_allclose(np.sum(t * n, -1), 0, atol=1e-15)
        # z-component of t x n: +1 for the left (n is +90 deg of t), -1 for the right.
        cross = t[:, 0] * n[:, 1] - t[:, 1] * n[:, 0]
        np.testing.assert_allclose(cross, side_sign(side), atol=1e-15)
    with pytest.raises(ValueError):
        side_sign("x")


@pytest.mark.parametrize("side", ["l", "r"])
def test_leg_extension_round_trip(side):
    rng = np.random.default_rng(42)
    n = 50
    bx, by = rng.uniform(-10, 10, (2, n))
    u, v = rng.uniform(-0.4, 0.9, (2, n))
    psi = rng.uniform(-1.0, 1.0, n)
    sx, sy = skate_position(bx, by, u, v, psi, side)
    # Leg length is preserved (u, v are orthogonal components).
    np.testing.assert_allclose(np.hypot(sx - bx, sy - by), np.hypot(u, v), rtol=1e-13)
    u2, v2 = leg_extension(bx, by, sx, sy, psi, side)
    np.testing.assert_allclose(u2, u, atol=1e-13)
    np.testing.assert_allclose(v2, v, atol=1e-13)


def test_steer_from_velocity_is_heading_and_unwrapped():
    ang = np.linspace(0, 4 * np.pi, 200)
    psi = steer_from_velocity(np.cos(ang), np.sin(ang))
    np.testing.assert_allclose(psi, ang, atol=1e-12)


# ------------------------------------------------------------------- jets vs finite differences
def rel_traj(t):
    """Smooth skate - body relative position (project frame) and its analytic derivatives."""
    r0 = np.array([-0.1 + 0.2 * np.sin(3.1 * t + 0.2), 0.4 + 0.3 * np.sin(4.3 * t)])
    r1 = np.array([0.2 * 3.1 * np.cos(3.1 * t + 0.2), 0.3 * 4.3 * np.cos(4.3 * t)])
    r2 = np.array([-0.2 * 3.1**2 * np.sin(3.1 * t + 0.2), -0.3 * 4.3**2 * np.sin(4.3 * t)])
    return np.array([r0, r1, r2])


def steer_traj(t):
    return np.array([0.1 + 0.2 * np.sin(2.7 * t + 0.4),
                     0.2 * 2.7 * np.cos(2.7 * t + 0.4),
                     -0.2 * 2.7**2 * np.sin(2.7 * t + 0.4)])


@pytest.mark.parametrize("side", ["l", "r"])
def test_extension_jets_from_relative_match_finite_differences(side):
    t = np.linspace(0.0, 2.0, 9)
    h = 1e-4
    jets = extension_jets_from_relative(rel_traj(t), steer_traj(t))
    jets[:, 1] *= side_sign(side)

    def uv(tt):
        r = rel_traj(tt)[0]
        return np.array(leg_extension(0.0, 0.0, r[0], r[1], steer_traj(tt)[0], side))

    np.testing.assert_allclose(jets[0, :2], uv(t), atol=1e-14)
    d1 = (uv(t + h) - uv(t - h)) / (2 * h)
    d2 = (uv(t + h) - 2 * uv(t) + uv(t - h)) / h**2
    np.testing.assert_allclose(jets[1, :2], d1, atol=1e-6)
    np.testing.assert_allclose(jets[2, :2], d2, atol=1e-5)
    np.testing.assert_allclose(jets[:, 2], steer_traj(t), atol=1e-15)


def test_steer_jets_from_velocity_match_finite_differences():
    def vel(t):
        v = np.array([9.0 + 0.5 * np.sin(2.0 * t), 1.2 * np.sin(3.0 * t + 0.3)])
        a = np.array([1.0 * np.cos(2.0 * t), 3.6 * np.cos(3.0 * t + 0.3)])
        j = np.array([-2.0 * np.sin(2.0 * t), -10.8 * np.sin(3.0 * t + 0.3)])
        return np.array([v, a, j])

    t = np.linspace(0.0, 3.0, 13)
    h = 1e-4
    jets = steer_jets_from_velocity(vel(t))
    psi = lambda tt: np.arctan2(vel(tt)[0, 1], vel(tt)[0, 0])  # noqa: E731
    np.testing.assert_allclose(jets[0], psi(t), atol=1e-14)
    np.testing.assert_allclose(jets[1], (psi(t + h) - psi(t - h)) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(jets[2], (psi(t + h) - 2 * psi(t) + psi(t - h)) / h**2, atol=1e-5)
    # Scalar input (no unwrap) works too.
    one = steer_jets_from_velocity(vel(0.4))
    np.testing.assert_allclose(one, steer_jets_from_velocity(vel(np.array([0.4])))[:, 0], atol=1e-15)


def _const(value):
    return FourierSeries(c0=value, c1=0.0, a=[0.0], b=[0.0], period=1.0, t_ref=0.0, window=(0.0, 1.0))


def test_extension_jets_of_constant_series():
    pw = lambda v: PiecewiseSeries(np.array([0.0, 1.0]), (_const(v),))  # noqa: E731
    jets = ExtensionJets(pw(0.1), pw(0.4), pw(-0.2)).jets(0, np.array([0.2, 0.5]))
    assert jets.shape == (3, 3, 2)
    np.testing.assert_allclose(jets[0], [[0.1, 0.1], [0.4, 0.4], [-0.2, -0.2]], atol=1e-15)
    np.testing.assert_allclose(jets[1:], 0.0, atol=1e-15)


def _fourier_of(fun, period=4.0):
    """A FourierSeries equal to c0 + c1 t + a sin(w t) + b cos(w t) (one harmonic)."""
    c0, c1, a, b = fun
    return FourierSeries(c0=c0, c1=c1, a=[a], b=[b], period=period, t_ref=0.0, window=(0.0, period))


@pytest.mark.parametrize("side", ["l", "r"])
def test_relative_jets_with_velocity_steer_is_the_skate_heading(side):
    """RelativeJets without a steer signal: the steer is the direction of the skate velocity
    (eq. 31), so the skate velocity has no component across the blade."""
    br = np.array([0.0, 2.0])
    pw = lambda f: PiecewiseSeries(br, (_fourier_of(f),))  # noqa: E731
    body_x, body_y = pw((0.0, 9.0, 0.0, 0.0)), pw((0.0, 0.0, 0.3, 0.0))
    rel_x = pw((-0.05, 0.0, 0.1, 0.02))
    rel_y = pw((side_sign(side) * 0.4, 0.0, 0.0, side_sign(side) * 0.2))
    jets = RelativeJets(side, rel_x, rel_y, body_x, body_y, steer=None)
    t = np.linspace(0.1, 1.9, 10)
    j = jets.jets(0, t)
    psi = j[0, 2]
    svx = body_x(t, 1) + rel_x(t, 1)
    svy = body_y(t, 1) + rel_y(t, 1)
    np.testing.assert_allclose(-np.sin(psi) * svx + np.cos(psi) * svy, 0.0, atol=1e-12)
    # And u, v reproduce the relative position through eq. (1).
    sx, sy = skate_position(0.0, 0.0, j[0, 0], j[0, 1], psi, side)
    np.testing.assert_allclose(sx, rel_x(t), atol=1e-13)
    np.testing.assert_allclose(sy, rel_y(t), atol=1e-13)
    # First derivatives consistent with finite differences of u.
    h = 1e-5
    u_p = jets.jets(0, t + h)[0, 0]
    u_m = jets.jets(0, t - h)[0, 0]
    np.testing.assert_allclose(j[1, 0], (u_p - u_m) / (2 * h), atol=1e-7)
