"""Checks of the sympy derivation of the three-mass model (Schwab et al., appendix 8.1/8.7).

Everything here is in the paper frame (x forward, y to the RIGHT, both steer
angles positive outward), like :mod:`skatesim.models.three_mass_equations`.
The generated functions are compared with

* finite differences of the mass positions ``T(q(t))`` along a smooth
  trajectory (velocities, accelerations, constraint convective terms);
* an independent numeric solution of the reduced equations built from
  linear momentum of the whole skater plus the no-slip constraint of the
  active skate differentiated in time, with the kinematics done by finite
  differences of eq. 30;
* the project-frame geometry of :mod:`skatesim.kinematics.leg_extension`.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from skatesim.kinematics.leg_extension import skate_position
from skatesim.models import three_mass_equations as eqs

M_TOT, ALPHA, K1, MU, G = 66.0, 0.604, 0.160, 0.005, 9.81
PARAMS = (M_TOT, ALPHA, K1, MU, G)
MASSES = np.array([(1 - ALPHA) * M_TOT, ALPHA * M_TOT / 2, ALPHA * M_TOT / 2])  # body, L, R


def positions_eq30(q):
    """Eq. 30 of Schwab et al. written out directly (paper frame), shape (6,)."""
    xB, yB, uL, vL, thL, uR, vR, thR = q
    return np.array([
        xB, yB,
        xB - np.cos(thL) * uL - np.sin(thL) * vL,
        yB + np.sin(thL) * uL - np.cos(thL) * vL,
        xB - np.cos(thR) * uR - np.sin(thR) * vR,
        yB - np.sin(thR) * uR + np.cos(thR) * vR,
    ])


def outward_normal_paper(side, th):
    """Unit direction of the no-slip constraint, eqs. 7-8 (paper frame)."""
    if side == "l":
        return np.array([-np.sin(th), -np.cos(th)])
    return np.array([-np.sin(th), np.cos(th)])


# ----------------------------------------------------------------------- a smooth trajectory
# q(t) with analytic first and second derivatives (sum of sines, distinct frequencies).
_AMP = np.array([0.3, 0.2, 0.12, 0.25, 0.15, 0.10, 0.30, 0.12])
_OFF = np.array([0.0, 0.0, 0.02, 0.40, 0.10, -0.05, 0.35, 0.08])
_W = np.array([1.3, 2.1, 3.7, 2.9, 4.1, 3.3, 2.3, 4.7])
_PH = np.array([0.1, 0.7, 0.3, 1.1, 0.5, 0.9, 0.2, 1.3])
_LIN = np.array([9.0, 0.4, 0, 0, 0, 0, 0, 0])


def traj(t):
    q = _OFF + _LIN * t + _AMP * np.sin(_W * t + _PH)
    qd = _LIN + _AMP * _W * np.cos(_W * t + _PH)
    qdd = -_AMP * _W**2 * np.sin(_W * t + _PH)
    return q, qd, qdd


def args_of(q, qd, qdd):
    """Arguments in eqs.ARGUMENTS order (all 27)."""
    return (*q[:2], *qd[:2], *q[2:], *qd[2:], *qdd[2:], *PARAMS)


def test_argument_order_is_documented():
    assert eqs.ARGUMENTS[:4] == ("xB", "yB", "vxB", "vyB")
    assert len(eqs.ARGUMENTS) == 27 and eqs.ARGUMENTS[-5:] == ("m", "alpha", "k1", "mu", "g")
    assert len(eqs.OUTPUTS) == 10
    f = eqs.rhs_function("l", "numpy")
    q, qd, qdd = traj(0.37)
    assert len(f(*args_of(q, qd, qdd))) == len(eqs.OUTPUTS)


def test_generated_positions_are_eq30_and_velocities_match_finite_differences():
    kin = eqs.kinematics_function("numpy")
    h = 1e-5
    for t in (0.0, 0.37, 1.21, 2.5):
        q, qd, qdd = traj(t)
        pos, vel = kin(*args_of(q, qd, qdd))
        np.testing.assert_allclose(np.asarray(pos, float), positions_eq30(q), rtol=0, atol=1e-13)
        fd = (positions_eq30(traj(t + h)[0]) - positions_eq30(traj(t - h)[0])) / (2 * h)
        np.testing.assert_allclose(np.asarray(vel, float), fd, rtol=0, atol=1e-8)


def test_jacobian_and_convective_terms_give_the_second_time_derivative_of_T():
    """T_q qdd + h (eq. 20) == d^2/dt^2 T(q(t)) by central differences."""
    d = eqs.derive("l")
    s = d["symbols"]
    names = ("xB", "yB", "uL", "vL", "thL", "uR", "vR", "thR")
    dnames = ("vxB", "vyB", "duL", "dvL", "dthL", "duR", "dvR", "dthR")
    args = [s[n] for n in names + dnames]
    J = sp.lambdify(args, d["jacobian"], "numpy")
    hfun = sp.lambdify(args, d["h"], "numpy")
    hstep = 1e-3
    for t in (0.05, 0.61, 1.7):
        q, qd, qdd = traj(t)
        acc = np.asarray(J(*q, *qd), float) @ qdd + np.asarray(hfun(*q, *qd), float).ravel()
        fd = (positions_eq30(traj(t + hstep)[0]) - 2 * positions_eq30(traj(t)[0])
              + positions_eq30(traj(t - hstep)[0])) / hstep**2
        np.testing.assert_allclose(acc, fd, rtol=0, atol=2e-5)
        # The convective terms alone are not negligible (the check would be vacuous otherwise).
        assert np.max(np.abs(np.asarray(hfun(*q, *qd), float))) > 0.05


@pytest.mark.parametrize("side", ["l", "r"])
def test_constraint_row_and_its_convective_term(side):
    """D qdot == n . xdot_skate (eqs. 7-8) and d/dt (D qdot) == D qdd + h_c."""
    d = eqs.derive(side)
    s = d["symbols"]
    names = ("xB", "yB", "uL", "vL", "thL", "uR", "vR", "thR")
    dnames = ("vxB", "vyB", "duL", "dvL", "dthL", "duR", "dvR", "dthR")
    args = [s[n] for n in names + dnames]
    D = sp.lambdify(args, d["D"], "numpy")
    hc = sp.lambdify(args, d["h_c"], "numpy")
    k = 2 if side == "l" else 4
    th_idx = 4 if side == "l" else 7

    def c_of(t):
        q, qd, _ = traj(t)
        return float(np.asarray(D(*q, *qd), float).ravel() @ qd)

    hstep = 1e-5
    for t in (0.2, 0.9, 1.4):
        q, qd, qdd = traj(t)
        # Independent: constraint as the velocity of the skate across its blade.
        xdot = (positions_eq30(traj(t + hstep)[0]) - positions_eq30(traj(t - hstep)[0])) / (2 * hstep)
        n = outward_normal_paper(side, q[th_idx])
        assert c_of(t) == pytest.approx(float(n @ xdot[k:k + 2]), abs=1e-8)
        lhs = (c_of(t + hstep) - c_of(t - hstep)) / (2 * hstep)
        rhs = float(np.asarray(D(*q, *qd), float).ravel() @ qdd + hc(*q, *qd))
        assert lhs == pytest.approx(rhs, abs=1e-6)


def test_constraint_row_function_matches_derivation():
    rng = np.random.default_rng(7)
    for side in ("l", "r"):
        f = eqs.constraint_row_function(side, "math")
        th_idx = 4 if side == "l" else 7
        k = 2 if side == "l" else 4
        for _ in range(5):
            q = rng.uniform(-0.5, 0.5, 8)
            qd = rng.uniform(-2, 2, 8)
            qdd = rng.uniform(-5, 5, 8)
            Df, dp = f(*args_of(q, qd, qdd))
            c = Df[0] * qd[0] + Df[1] * qd[1] + dp
            _, vel = eqs.kinematics_function("numpy")(*args_of(q, qd, qdd))
            n = outward_normal_paper(side, q[th_idx])
            assert c == pytest.approx(float(n @ np.asarray(vel, float)[k:k + 2]), abs=1e-12)


# ----------------------------------------------------------------------- independent numeric solve
def numeric_rhs(side, q, qd, qdd_p):
    """Reduced equations solved numerically from first principles.

    Unknowns ``(axB, ayB, lam)``. Equations: total linear momentum of the
    three masses (the leg forces are internal), with the constraint force
    ``lam * n`` on the active skate, and the no-slip constraint
    ``n(theta) . xdot_s = 0`` differentiated once in time. Kinematics of the
    skates by finite differences of eq. 30.
    """
    qdd = np.concatenate([[0.0, 0.0], qdd_p])
    e = 1e-6
    J = np.empty((6, 8))
    for j in range(8):
        dq = np.zeros(8)
        dq[j] = e
        J[:, j] = (positions_eq30(q + dq) - positions_eq30(q - dq)) / (2 * e)
    eps = 1e-3
    h = (positions_eq30(q + eps * qd) - 2 * positions_eq30(q) + positions_eq30(q - eps * qd)) / eps**2
    xdot = J @ qd
    rel_acc = J @ qdd + h          # accelerations of the masses when the body does not accelerate
    k = {"l": 2, "r": 4}[side]
    th_idx = {"l": 4, "r": 7}[side]
    th, dth = q[th_idx], qd[th_idx]
    n = outward_normal_paper(side, th)
    dn = (outward_normal_paper(side, th + e) - outward_normal_paper(side, th - e)) / (2 * e)

    f = np.zeros(6)
    for i, mi in enumerate(MASSES):
        v = xdot[2 * i:2 * i + 2]
        f[2 * i:2 * i + 2] += -(mi / M_TOT) * K1 * np.linalg.norm(v) * v
    vs = xdot[k:k + 2]
    f_ice = -MU * M_TOT * G * vs / np.linalg.norm(vs)
    f[k:k + 2] += f_ice

    A = np.zeros((3, 3))
    b = np.zeros(3)
    A[0, 0] = A[1, 1] = MASSES.sum()
    A[:2, 2] = -n
    b[:2] = f.reshape(3, 2).sum(axis=0) - sum(MASSES[i] * rel_acc[2 * i:2 * i + 2] for i in range(3))
    A[2, :2] = n
    b[2] = -(n @ rel_acc[k:k + 2] + dth * dn @ vs)
    axB, ayB, lam = np.linalg.solve(A, b)

    xdd = rel_acc + np.tile([axB, ayB], 3)
    P_leg, F_legs = [], {}
    for kk, mi in ((2, MASSES[1]), (4, MASSES[2])):
        F_legs[kk] = mi * xdd[kk:kk + 2] - f[kk:kk + 2] - (lam * n if kk == k else 0.0)
        P_leg.append(float(F_legs[kk] @ (xdot[kk:kk + 2] - xdot[0:2])))
    P_air = float((f - np.concatenate([np.zeros(k), f_ice, np.zeros(4 - k)])) @ xdot)
    P_ice = float(f_ice @ vs)
    # Push of the active leg and the lean's lever arm, along the outward normal.
    pos = positions_eq30(q).reshape(3, 2)
    com = (MASSES[:, None] * pos).sum(axis=0) / MASSES.sum()
    F_push = float(F_legs[k] @ n)
    w_push = float((xdot[k:k + 2] - xdot[0:2]) @ n)
    d_com = float((pos[k // 2] - com) @ n)
    return np.array([axB, ayB, lam, P_leg[0], P_leg[1], P_air, P_ice, F_push, w_push, d_com])


def random_state_on_manifold(rng, side):
    """Random q, qdot, qdd_p with the active skate gliding forward without lateral slip."""
    q = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1),
                  rng.uniform(-0.2, 0.2), rng.uniform(0.05, 0.7), rng.uniform(-0.1, 0.3),
                  rng.uniform(-0.2, 0.2), rng.uniform(0.05, 0.7), rng.uniform(-0.1, 0.3)])
    qd = np.concatenate([[rng.uniform(7, 11), 0.0], rng.uniform(-1.5, 1.5, 6)])
    qdd_p = rng.uniform(-10, 10, 6)
    # Choose vyB so that the active skate has no velocity across its blade (eqs. 7-8).
    k = {"l": 2, "r": 4}[side]
    th = q[{"l": 4, "r": 7}[side]]
    n = outward_normal_paper(side, th)
    _, vel = eqs.kinematics_function("numpy")(*args_of(q, qd, np.concatenate([[0, 0], qdd_p])))
    vs = np.asarray(vel, float)[k:k + 2]
    qd[1] = -(n @ vs) / n[1]
    return q, qd, qdd_p


@pytest.mark.parametrize("side", ["l", "r"])
def test_generated_rhs_matches_independent_numeric_solution(side):
    rng = np.random.default_rng(2024 if side == "l" else 2025)
    f_math = eqs.rhs_function(side, "math")
    for _ in range(8):
        q, qd, qdd_p = random_state_on_manifold(rng, side)
        qdd = np.concatenate([[0.0, 0.0], qdd_p])
        ref = numeric_rhs(side, q, qd, qdd_p)
        got = np.array(f_math(*args_of(q, qd, qdd)), float)
        # accelerations m/s^2, lambda N, powers W
        np.testing.assert_allclose(got[:2], ref[:2], rtol=0, atol=1e-5)
        np.testing.assert_allclose(got[2], ref[2], rtol=0, atol=1e-5 * M_TOT * G)
        np.testing.assert_allclose(got[3:8], ref[3:8], rtol=0, atol=1e-4 * M_TOT * G)
        np.testing.assert_allclose(got[8:], ref[8:], rtol=0, atol=1e-6)
        # The constraint force is not trivially zero in these states.
        assert abs(ref[2]) > 1.0


def test_numpy_and_math_rhs_agree_vectorised():
    rng = np.random.default_rng(11)
    states = [random_state_on_manifold(rng, "r") for _ in range(6)]
    cols = np.array([args_of(q, qd, np.concatenate([[0, 0], qdd])) for q, qd, qdd in states]).T
    vec = np.array(eqs.rhs_function("r", "numpy")(*cols), float)
    for j in range(len(states)):
        np.testing.assert_allclose(vec[:, j], eqs.rhs_function("r", "math")(*cols[:, j]), rtol=1e-12, atol=1e-9)


def test_kinetic_energy_function_is_half_m_v_squared():
    rng = np.random.default_rng(5)
    q, qd, qdd_p = random_state_on_manifold(rng, "l")
    a = args_of(q, qd, np.concatenate([[0, 0], qdd_p]))
    _, vel = eqs.kinematics_function("numpy")(*a)
    v = np.asarray(vel, float).reshape(3, 2)
    expected = 0.5 * float(np.sum(MASSES * np.sum(v**2, axis=1)))
    assert eqs.kinetic_energy_function("math")(*a) == pytest.approx(expected, rel=1e-13)


def test_paper_frame_positions_agree_with_project_frame_leg_extension():
    """Eq. 30 (paper frame, sympy) == eq. (1) of leg_extension (project frame) after y -> -y,
    theta_LS = psi_l, theta_RS = -psi_r."""
    rng = np.random.default_rng(3)
    kin = eqs.kinematics_function("numpy")
    for _ in range(20):
        bx, by = rng.uniform(-5, 5, 2)
        ul, vl, ur, vr = rng.uniform(-0.3, 0.8, 4)
        psi_l, psi_r = rng.uniform(-0.6, 0.6, 2)
        q = np.array([bx, -by, ul, vl, psi_l, ur, vr, -psi_r])
        pos, _ = kin(*args_of(q, np.zeros(8), np.zeros(8)))
        pos = np.asarray(pos, float)
        lx, ly = skate_position(bx, by, ul, vl, psi_l, "l")
        rx, ry = skate_position(bx, by, ur, vr, psi_r, "r")
        np.testing.assert_allclose([pos[2], -pos[3], pos[4], -pos[5]], [lx, ly, rx, ry], atol=1e-13)


def test_outward_extension_puts_skates_outside_in_paper_frame():
    """Geometry: steer 0, u = 0, v > 0 -> left skate at the body's left (paper y < yB), right at its right."""
    kin = eqs.kinematics_function("numpy")
    q = np.array([1.0, 2.0, 0.0, 0.5, 0.0, 0.0, 0.4, 0.0])
    pos, _ = kin(*args_of(q, np.zeros(8), np.zeros(8)))
    np.testing.assert_allclose(pos, [1.0, 2.0, 1.0, 1.5, 1.0, 2.4], atol=1e-14)
    # u > 0: skate behind the body.
    q = np.array([1.0, 2.0, 0.3, 0.0, 0.0, 0.2, 0.0, 0.0])
    pos, _ = kin(*args_of(q, np.zeros(8), np.zeros(8)))
    np.testing.assert_allclose(pos, [1.0, 2.0, 0.7, 2.0, 0.8, 2.0], atol=1e-14)


def test_derive_rejects_unknown_side():
    with pytest.raises(ValueError):
        eqs.derive("x")
