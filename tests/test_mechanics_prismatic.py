"""Prismatic joints on the multibody core against closed forms.

A sled on a frictionless incline of angle ``a`` (prismatic joint to the
ground) accelerates at ``g sin(a)`` along the slope, and the joint pushes
with ``m g cos(a)`` along the incline normal. A slider on a rail whose
orientation is fixed by ZXZ angles at their singular value ``phi2 = 0`` (the
ski of Bruzzo et al. 2013) is solvable although the rail's mass matrix is singular.
"""

from __future__ import annotations

import numpy as np
import pytest

from skatesim.mechanics import (
    FixedAngles,
    PrescribedPoint,
    Prismatic,
    RigidBody,
    System,
    rotation_matrix,
    simulate,
)

G = 9.81


@pytest.mark.parametrize("method", ["RK4", "Radau"])
def test_sled_on_an_incline_follows_the_closed_form(method):
    a, m = 0.3, 5.0
    com = np.array([0.1, 0.05, 0.2])             # offset COM: the joint must also hold a moment
    down = np.array([np.cos(a), 0.0, -np.sin(a)])
    normal = np.array([np.sin(a), 0.0, np.cos(a)])
    sled = RigidBody("sled", m, (0.2, 0.3, 0.4), com=com, sequence="ZXY")
    rail = Prismatic("ground", (0, 0, 0), down, sled, (0, 0, 0), (1, 0, 0),
                     normal_i=normal, normal_j=(0, 0, 1), name="rail")
    system = System([sled], [rail], gravity=(0, 0, -G))
    s0, v0 = 0.2, 1.5
    q0 = np.concatenate([s0 * down, [0.0, 0.0, a]])      # ZXY: phi3 = a turns body x onto the slope
    qd0 = np.concatenate([v0 * down, np.zeros(3)])
    res = simulate(system, (0.0, 1.0), q0 * 1.01, qd0 * 0.99, method=method, h=0.01,
                   rtol=1e-10, atol=1e-12)
    assert res.success
    # the guess was off the manifold; compare with the closed form from the corrected start
    s = res.q[:, :3] @ down
    s_start, v_start = s[0], res.qd[0, :3] @ down
    assert s_start == pytest.approx(1.01 * s0, abs=0.01) and v_start == pytest.approx(0.99 * v0, rel=1e-6)
    np.testing.assert_allclose(s, s_start + v_start * res.t + 0.5 * G * np.sin(a) * res.t**2, atol=1e-7)
    np.testing.assert_allclose(res.q[:, 3:], np.broadcast_to([0, 0, a], (len(res.t), 3)), atol=1e-9)
    r = res.reactions["rail"]["sled"]
    F = m * G * np.cos(a) * normal
    np.testing.assert_allclose(r.force, np.broadcast_to(F, r.force.shape), atol=1e-7)
    A = rotation_matrix([0, 0, a], "ZXY")
    # no rotation: moment about the COM vanishes, so T_P = (r_C - r_P) x F
    np.testing.assert_allclose(r.moment, np.broadcast_to(np.cross(A @ com, F), r.moment.shape), atol=1e-7)


def test_slider_on_a_rail_fixed_at_the_zxz_singularity():
    m_rail, m_slider, heading = 1.2, 3.0, 0.4
    rail = RigidBody("ski", m_rail, (0.001, 0.2, 0.2), sequence="ZXZ")
    slider = RigidBody("slider", m_slider, (0.02, 0.02, 0.02), sequence="ZXY")
    system = System(
        [rail, slider],
        [PrescribedPoint(rail, (0, 0, 0), [0.0, 0.0, 0.0], name="place"),
         FixedAngles(rail, [heading, 0.0, 0.0], name="orient"),      # phi2 = 0: gimbal lock of ZXZ
         Prismatic(rail, (0, 0, 0.1), (1, 0, 0), slider, (0, 0, 0), (1, 0, 0),
                   normal_i=(0, 0, 1), normal_j=(0, 0, 1), name="slide")],
        gravity=(0, 0, -G),
    )
    assert np.linalg.matrix_rank(system.mass_matrix(np.zeros(12))) < 12    # singular M, regular system
    along = np.array([np.cos(heading), np.sin(heading), 0.0])
    q0 = np.concatenate([np.zeros(3), [heading, 0, 0], [0, 0, 0.1], [heading, 0, 0]])
    qd0 = np.concatenate([np.zeros(6), 1.5 * along, np.zeros(3)])
    res = simulate(system, (0.0, 0.5), q0, qd0, method="RK4", h=0.005)
    np.testing.assert_allclose(res.q[:, 6:9], np.outer(1.5 * res.t, along) + [0, 0, 0.1], atol=1e-10)
    slide = res.reactions["slide"]["slider"]
    np.testing.assert_allclose(slide.force, np.broadcast_to([0, 0, m_slider * G], slide.force.shape), atol=1e-8)
    place = res.reactions["place"]["ski"]
    np.testing.assert_allclose(place.force, np.broadcast_to([0, 0, (m_rail + m_slider) * G], place.force.shape),
                               atol=1e-8)
    # at the singular orientation the moments of the ski cannot be recovered from Euler-angle torques
    assert np.all(np.isnan(res.reactions["orient"]["ski"].moment))
    assert res.diagnostics["min_gimbal_margin"]["ski"] == 0.0
