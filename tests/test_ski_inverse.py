"""Model ski-leg-inverse (Bruzzo et al., Sports Engineering): invariants, closed forms and the frame conversion."""

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from skatesim.errors import ParameterError
from skatesim.mechanics.rotations import rotation_matrix
from skatesim.ski import anthropometry as anth
from skatesim.ski import inverse as inv
from skatesim.ski.cases import bruzzo2016_inputs
from skatesim.ski.timefunctions import Constant

H = 5e-3


@pytest.fixture(scope="module")
def params():
    return inv.resolve_params()[0]


@pytest.fixture(scope="module")
def left(params):
    return inv.simulate(bruzzo2016_inputs("l"), params, h=H)


def _acc(table, name):
    t = table["time"].to_numpy()
    x = table[[f"{name}_{a}" for a in "xyz"]].to_numpy()
    return np.gradient(np.gradient(x, t, axis=0), t, axis=0)


def test_momentum_balance_of_the_leg_recomputed_from_the_results(left, params):
    """Σ m_i a_com,i (finite differences of results.csv) = F_ski_on_leg + m g + drag."""
    T, m = left.table, left.masses
    lhs = m["lower_leg"] * _acc(T, "lower_leg_com") + m["upper_leg"] * _acc(T, "upper_leg_com")
    F = T[["force_propulsive", "force_lateral", "force_vertical"]].to_numpy()
    drag = T[["drag_x", "drag_y", "drag_z"]].to_numpy()
    rhs = F + (m["lower_leg"] + m["upper_leg"]) * np.array([0.0, 0.0, -params.g]) + drag
    err = np.abs(lhs - rhs)[2:-2]            # one-sided differences at the ends
    # finite-difference error, largest in the ball knee's steep fall of the last 20 ms (7.7 N at 5 ms)
    assert err.max() < 0.01 * T["force_resultant"].max()
    # the resultant is the magnitude of the components, and the leg's force on the ski is its opposite
    np.testing.assert_allclose(T["force_resultant"], np.linalg.norm(F, axis=1), rtol=1e-12)
    np.testing.assert_allclose(T[["leg_on_ski_x", "leg_on_ski_y", "leg_on_ski_z"]].to_numpy(), -F, atol=1e-9)


def test_ski_balance_snow_force_is_normal_and_across_the_track_and_friction_is_mu_n(left, params):
    T, m = left.table, left.masses
    line = np.array([np.cos(params.skating_angle), np.sin(params.skating_angle), 0.0])
    snow = (m["ski"] * _acc(T, "ski_com") - T[["leg_on_ski_x", "leg_on_ski_y", "leg_on_ski_z"]].to_numpy()
            - T[["friction_x", "friction_y", "friction_z"]].to_numpy() - m["ski"] * np.array([0, 0, -params.g]))
    inner = slice(2, -2)
    assert np.abs(snow[inner] @ line).max() < 2.0                     # no snow force along the track
    np.testing.assert_allclose(snow[inner, 2], T["snow_normal"].to_numpy()[inner], atol=2.0)
    fr = T[["friction_x", "friction_y", "friction_z"]].to_numpy()
    N = T["snow_normal"].to_numpy()
    ok = N > 0
    np.testing.assert_allclose((fr @ line)[ok], -params.mu * N[ok], rtol=1e-5)  # eq. 20 (smoothed direction: 2e-6)
    assert np.all(np.linalg.norm(fr[~ok], axis=1) == 0.0)             # a lifting ski has no friction


def test_constraints_hold_and_the_geometry_is_kept(left, params):
    T = left.table
    assert left.diagnostics["max_residual_position"] < 1e-6
    assert left.diagnostics["max_residual_velocity"] < 1e-4
    shank = T[["knee_x", "knee_y", "knee_z"]].to_numpy() - T[["ankle_x", "ankle_y", "ankle_z"]].to_numpy()
    thigh = T[["hip_x", "hip_y", "hip_z"]].to_numpy() - T[["knee_x", "knee_y", "knee_z"]].to_numpy()
    np.testing.assert_allclose(np.linalg.norm(shank, axis=1), params.lower_leg_length, rtol=1e-7)
    np.testing.assert_allclose(np.linalg.norm(thigh, axis=1), params.upper_leg_length, rtol=1e-7)
    # the ski stays on its line and on the (rising) track
    d = T[["ski_com_x", "ski_com_y"]].to_numpy()
    assert np.abs(d[:, 0] * np.sin(params.skating_angle) - d[:, 1] * np.cos(params.skating_angle)).max() < 1e-6
    np.testing.assert_allclose(T["ski_com_z"], params.track_vertical_rate * T["time"], atol=1e-6)


@pytest.fixture(scope="module")
def hinge(params):
    return inv.simulate(bruzzo2016_inputs("l"), params, h=H, knee="hinge")


def test_c17_prescribes_the_thigh_angle_of_table_4_and_is_an_internal_knee_torque(hinge):
    """With the hinge knee (C12-C17) the thigh has phi3 = phi2, theta3 = theta2 and psi3 = psi3_fitted(t)."""
    mech = hinge.mechanics
    inputs = bruzzo2016_inputs("l")
    t = mech.t
    np.testing.assert_allclose(mech.coordinate("upper_leg_phi3"), inputs.upper_leg[2](t), atol=1e-6)
    np.testing.assert_allclose(mech.coordinate("upper_leg_phi1"), inputs.lower_leg[0](t), atol=1e-6)
    np.testing.assert_allclose(mech.coordinate("upper_leg_phi2"), inputs.lower_leg[1](t), atol=1e-6)
    r = mech.reactions["knee_angle"]
    np.testing.assert_allclose(r["lower_leg"].moment, -r["upper_leg"].moment, atol=1e-6)
    np.testing.assert_allclose(r["lower_leg"].force, 0.0, atol=1e-9)


def test_posture_of_the_published_angles_is_anatomical(left):
    T = left.table
    assert np.all(T["hip_z"] > T["knee_z"]) and np.all(T["knee_z"] > T["ankle_z"])
    flex = np.degrees(T["knee_flexion"])
    assert 10 < flex.min() and flex.max() < 60
    # the knee flexes forward: it lies ahead of the ankle-hip line in the leg's sagittal plane
    a, k, h = (T[[f"{j}_{c}" for c in "xyz"]].to_numpy() for j in ("ankle", "knee", "hip"))
    ah = h - a
    s = (k - a) - ah * (np.sum((k - a) * ah, axis=1) / np.sum(ah * ah, axis=1))[:, None]
    assert np.all(s[:, 0] > 0)


def test_right_leg_is_the_mirror_image(left, params):
    right = inv.simulate(bruzzo2016_inputs("r"), params, h=H)
    L, R = left.table, right.table
    for c in ("force_propulsive", "force_vertical", "force_resultant", "com_x", "com_z", "snow_normal"):
        np.testing.assert_allclose(R[c], L[c], rtol=1e-6, atol=1e-6)
    for c in ("force_lateral", "com_y", "hip_y"):
        np.testing.assert_allclose(R[c], -L[c], rtol=1e-6, atol=1e-6)
    xyz = L[["hip_x", "hip_y", "hip_z"]].to_numpy()
    np.testing.assert_allclose(inv.to_paper_frame(R[["hip_x", "hip_y", "hip_z"]].to_numpy(), "r"), xyz, atol=1e-6)
    np.testing.assert_allclose(inv.from_paper_frame(inv.to_paper_frame(xyz, "r"), "r"), xyz)


def test_mirror_angles_mirror_the_segment_directions():
    rng = np.random.default_rng(5)
    ang = rng.uniform(-1.0, 1.0, (20, 3))
    psi3 = rng.uniform(-2.0, 0.0, 20)
    sh, th = inv.segment_directions(ang, psi3)
    m = np.column_stack(inv.mirror_angles(*ang.T))
    sh_m, th_m = inv.segment_directions(m, psi3)
    M = np.diag([1.0, -1.0, 1.0])
    np.testing.assert_allclose(sh_m, sh @ M, atol=1e-12)
    np.testing.assert_allclose(th_m, th @ M, atol=1e-12)
    # ZXY is intrinsic, as scipy's upper-case sequences
    np.testing.assert_allclose(rotation_matrix(ang[0], "ZXY"), Rotation.from_euler("ZXY", ang[0]).as_matrix(),
                               atol=1e-12)


def test_static_leg_glides_with_closed_form_friction_deceleration(params):
    """Constant angles, no drag, level track: M v' = -mu M g, the leg carries its weight."""
    p = dataclasses.replace(params, mu=0.1, frontal_area=0.0, track_vertical_rate=0.0, duration=0.3)
    c = [Constant(v) for v in (0.05, 0.1, 0.3)]
    up = [Constant(v) for v in (0.05, 0.1, -1.9)]
    res = inv.simulate(inv.InverseInputs(tuple(c), tuple(up)), p, h=1e-2)
    T, m = res.table, res.masses
    t = T["time"].to_numpy()
    np.testing.assert_allclose(T["ski_speed"], p.initial_speed - p.mu * p.g * t, rtol=1e-5)
    m_leg = m["lower_leg"] + m["upper_leg"]
    np.testing.assert_allclose(T["force_vertical"], m_leg * p.g, rtol=1e-6)
    line = np.array([np.cos(p.skating_angle), np.sin(p.skating_angle), 0.0])
    F = T[["force_propulsive", "force_lateral", "force_vertical"]].to_numpy()
    np.testing.assert_allclose(F @ line, -m_leg * p.mu * p.g, rtol=1e-5)
    np.testing.assert_allclose(T["snow_normal"], sum(m.values()) * p.g, rtol=1e-6)


def test_body_masses_and_inertia_from_de_leva(params):
    els = inv.body_elements(params)
    assert els["lower_leg"].mass + els["upper_leg"].mass == pytest.approx(params.mass)
    assert els["ski"].mass == pytest.approx(24.0 / 9.81)
    f = anth.segment_fractions("thigh")
    assert els["parts"]["thigh"] == pytest.approx(f["mass"] * params.mass)
    # parallel-axis theorem against a direct sum over two point masses
    e = anth.combine([anth.point_mass(2.0, (0, 0, 0)), anth.point_mass(3.0, (0, 0, 1.0))])
    assert e.com[2] == pytest.approx(0.6)
    assert e.inertia[0, 0] == pytest.approx(2 * 0.36 + 3 * 0.16)
    assert e.inertia[2, 2] == pytest.approx(0.0)
    shank = anth.segment_element("shank", 80.0, 0.45, axis=(0, 0, 1), ml_axis=(0, 1, 0), origin_end="distal")
    assert shank.com[2] == pytest.approx(0.45 * (1 - 0.4459))
    assert shank.inertia[1, 1] == pytest.approx(shank.mass * (0.255 * 0.45) ** 2)


def test_parameter_errors():
    with pytest.raises(ParameterError, match="outside its physical range"):
        inv.InverseParams(mu=2.0)
    with pytest.raises(ParameterError, match="unknown parameter"):
        inv.resolve_params({"muu": 0.1})
    with pytest.raises(ParameterError, match="side"):
        inv.InverseInputs((Constant(0),) * 3, (Constant(0),) * 3, side="x")
