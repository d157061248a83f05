"""Model ski-leg-forward (Bruzzo et al. 2013): closed-form glide, momentum balance, touch-downs, mirror image."""

import dataclasses

import numpy as np
import pytest

from skatesim.errors import ParameterError
from skatesim.mechanics.rotations import rotation_matrix
from skatesim.ski import forward as fwd
from skatesim.ski.timefunctions import Constant


@pytest.fixture(scope="module")
def params():
    return fwd.resolve_params({"strides": 2})[0]


@pytest.fixture(scope="module")
def inputs(params):
    return fwd.representative_inputs(params)


@pytest.fixture(scope="module")
def two_strides(inputs, params):
    return fwd.simulate(inputs, params, h=5e-3, output_every=1)


def _static(push=0.0, friction=20.0):
    return fwd.ForwardInputs(roll=Constant(0.1), pitch=Constant(0.05), extension=Constant(1.0),
                             push_force=Constant(push), friction_force=Constant(friction))


def test_zero_push_glide_decelerates_by_friction_and_drag_as_in_closed_form(params):
    p = dataclasses.replace(params, strides=1.0, initial_speed=5.0, phase_time=1.2)
    res = fwd.simulate(_static(), p, h=1e-2, output_every=1)
    T = res.table
    M = sum(res.masses.values())
    v = fwd.closed_form_glide(T["time"].to_numpy(), 5.0, M, 20.0, p.drag_k)
    np.testing.assert_allclose(T["ski_speed"], v, rtol=2e-5)
    # all bodies move together along the ski's line: the skier's CM too
    line = np.array([np.cos(p.skating_angle), np.sin(p.skating_angle)])
    np.testing.assert_allclose(T[["com_vx", "com_vy"]].to_numpy() @ line, v, rtol=2e-5)
    np.testing.assert_allclose(T["com_vx"] * line[1] - T["com_vy"] * line[0], 0.0, atol=1e-8)
    # no friction and no drag: momentum is conserved
    q = dataclasses.replace(p, frontal_area=0.0, phase_time=0.5)
    still = fwd.simulate(_static(friction=0.0), q, h=1e-2).table
    np.testing.assert_allclose(still["ski_speed"], 5.0, rtol=1e-9)


def test_momentum_along_the_ski_changes_only_by_the_applied_forces(two_strides):
    res = two_strides
    M = sum(res.masses.values())
    for stride, T in res.table.groupby("stride"):
        t = T["time"].to_numpy()
        sign = 1.0 if T["side"].iloc[0] == "l" else -1.0
        psi = sign * np.radians(15.0)
        e = np.array([np.cos(psi), np.sin(psi), 0.0])
        P = M * T[["system_com_vx", "system_com_vy", "system_com_vz"]].to_numpy() @ e
        dP = np.gradient(P, t)
        u = rotation_matrix(np.column_stack([0 * t, T["roll"], T["pitch"]]), "ZXY")[:, :, 2]
        F = (T["push_force"].to_numpy() * (u @ e) + T["friction_force"].to_numpy()
             + T[["drag_x", "drag_y", "drag_z"]].to_numpy() @ e)
        inner = slice(2, -2)
        assert np.abs(dP - F)[inner].max() < 0.01 * np.abs(F).max(), stride


def test_touchdown_keeps_the_momentum_along_the_new_ski_and_the_hip_position(two_strides):
    T, M = two_strides.table, sum(two_strides.masses.values())
    first = T[T["stride"] == 1].iloc[-1]
    second = T[T["stride"] == 2].iloc[0]
    assert first["time"] == pytest.approx(second["time"])
    e_new = np.array([np.cos(np.radians(-15.0)), np.sin(np.radians(-15.0)), 0.0])
    v1 = first[["system_com_vx", "system_com_vy", "system_com_vz"]].to_numpy(float)
    v2 = second[["system_com_vx", "system_com_vy", "system_com_vz"]].to_numpy(float)
    assert M * v2 @ e_new == pytest.approx(M * v1 @ e_new, rel=1e-9, abs=1e-9)
    assert second["hip_x"] == pytest.approx(first["hip_x"], abs=1e-9)
    assert second["hip_y"] == pytest.approx(first["hip_y"], abs=1e-9)
    assert second["hip_z"] == pytest.approx(first["hip_z"], abs=2e-3)   # profiles return the hip height
    assert two_strides.residuals["max_position"] < 1e-6


def test_starting_with_the_right_leg_is_the_mirror_image(two_strides, inputs, params):
    right = fwd.simulate(inputs, params, h=5e-3, output_every=1, first_side="r").table
    left = two_strides.table
    for c in ("com_x", "com_z", "com_vx", "push_force", "ski_speed", "hip_z"):
        np.testing.assert_allclose(right[c], left[c], rtol=1e-7, atol=1e-8)
    for c in ("com_y", "com_vy", "hip_y", "roll"):
        np.testing.assert_allclose(right[c], -left[c], rtol=1e-7, atol=1e-8)
    xyz = left[["com_x", "com_y", "com_z"]].to_numpy()
    np.testing.assert_allclose(fwd.from_paper_frame(fwd.to_paper_frame(xyz, "r"), "r"), xyz)


def test_representative_inputs_are_fitted_by_eq19_and_physical(inputs, params):
    for name, fit in inputs.fits.items():
        assert fit["pearson_r"] > 0.99, name
    s = inputs.samples
    leg = params.lower_leg_length + params.upper_leg_length + params.ankle_height
    assert s["extension"].max() < leg
    weight = params.mass * params.g
    assert 0.8 < s["push_force"].mean() / weight < 1.1
    assert s["hip_height"].iloc[0] == pytest.approx(s["hip_height"].iloc[-1])
    ratio = s["friction_force"] / s["push_force"]
    assert ratio.max() <= fwd.FRICTION_MU + 1e-12


def test_forward_errors():
    with pytest.raises(ParameterError, match="whole number"):
        fwd.ForwardParams(strides=2.5)
    with pytest.raises(ParameterError, match="side"):
        fwd.side_sign("x")
    with pytest.raises(ParameterError, match="function"):
        fwd.ForwardInputs(roll=1.0, pitch=Constant(0), extension=Constant(1), push_force=Constant(0),
                          friction_force=Constant(0))
