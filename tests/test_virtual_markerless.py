"""The virtual markerless skater (Zhu et al.): consistency of keypoints, COM, forces and angles.

Each test checks a physical or geometric property against an independent
computation: the Table-5 COM of the generated keypoints against the integrated
COM, Newton's second law by finite differences, the blade kinematics on the
ice, the pose angles recovered by ``skatesim.kinematics.pose``, and the round
trip through the estimator's trapezoidal integrator.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from skatesim.errors import ParameterError
from skatesim.grf import curves, kinetics
from skatesim.grf.blade import FORCE_COLUMNS, blade_matrix
from skatesim.grf.drag import QuadraticDrag
from skatesim.io.native import read_trial, write_trial
from skatesim.kinematics.keypoints import KEYPOINT_INDEX, KEYPOINTS, keypoint_array
from skatesim.kinematics.pose import pose_angles
from skatesim.kinematics.segments import segment_masses, whole_body_com
from skatesim.virtual.markerless import MarkerlessPattern, make_markerless_trial

E_Z = np.array([0.0, 0.0, 1.0])


@pytest.fixture(scope="module")
def exact():
    """Default skater, noise-free keypoints."""
    return make_markerless_trial(noise=0.0, seed=0)


@pytest.fixture(scope="module")
def exact_300():
    """The same pattern sampled at 300 Hz (RK4 still at 10x the output rate)."""
    return make_markerless_trial(noise=0.0, pattern=MarkerlessPattern(sample_rate=300.0))


@pytest.fixture(scope="module")
def noisy():
    return make_markerless_trial(noise=0.005, seed=3)


def _rhs(truth):
    """(A F + drag) / m - g e_z from the truth angles and forces, (N, 3)."""
    A = blade_matrix(truth.steer[:, 0], truth.lean[:, 0], truth.steer[:, 1], truth.lean[:, 1], truth.mu)
    return (np.einsum("nij,nj->ni", A, truth.forces) + QuadraticDrag(truth.k)(truth.vel)) / truth.mass \
        - truth.g * E_Z


def _points(truth, name):
    return truth.keypoints[:, KEYPOINT_INDEX[name]]


# --------------------------------------------------------------------------- COM and dynamics
def test_keypoint_com_equals_truth_com(exact):
    trial, truth = exact
    pts = keypoint_array(trial)
    com = whole_body_com(pts, segment_masses(truth.mass))
    assert np.max(np.abs(com - truth.com)) < 1e-7
    stored = np.column_stack([trial[f"true_com_{a}"] for a in "xyz"])
    np.testing.assert_array_equal(stored, truth.com)
    assert trial.columns[:3 * len(KEYPOINTS)] == [f"{k}_{a}" for k in KEYPOINTS for a in "xyz"]


def test_com_is_matched_for_another_segment_table():
    trial, truth = make_markerless_trial(noise=0.0, segments="zhu-a")
    com = whole_body_com(keypoint_array(trial), segment_masses(table="zhu-a"))
    assert np.max(np.abs(com - truth.com)) < 1e-7


def test_newton_second_law_by_finite_differences(exact, exact_300):
    """m a = A F + drag - m g: exactly for the stored acceleration, and for the second difference
    of the sampled COM within its O(h^2) error, which falls ~4x when the rate doubles."""
    errs = []
    for trial, truth in (exact, exact_300):
        rhs = _rhs(truth)
        assert np.max(np.abs(truth.acc - rhs)) < 1e-9
        h = 1.0 / trial.sample_rate
        fd = (truth.com[2:] - 2.0 * truth.com[1:-1] + truth.com[:-2]) / h ** 2
        errs.append(np.max(np.abs(fd - rhs[1:-1])))
        # the forces are a sizeable part of the motion: 6 m/s^2 laterally, 3 m/s^2 vertically
        assert np.max(np.abs(rhs[:, 1])) > 3.0
    assert errs[0] < 0.03
    assert 3.0 < errs[0] / errs[1] < 5.0


def test_round_trip_with_the_estimators_integrator(exact, exact_300):
    """kinetics.integrate (trapezoidal, implicit drag) of the truth forces at the output rate
    reproduces the fine-step RK4 COM within millimetres, with second-order convergence."""
    errs = []
    for _, truth in (exact, exact_300):
        A = blade_matrix(truth.steer[:, 0], truth.lean[:, 0], truth.steer[:, 1], truth.lean[:, 1], truth.mu)
        a_ice = kinetics.ice_acceleration(A, truth.forces, truth.mass, truth.g)
        p, v, _ = kinetics.integrate(truth.time, a_ice, truth.com[0], truth.vel[0], truth.mass,
                                     QuadraticDrag(truth.k))
        errs.append(np.max(np.abs(p - truth.com)))
    assert errs[0] < 3e-3
    assert 3.0 < errs[0] / errs[1] < 5.0


def test_motion_is_a_plausible_steady_straight_skate(exact):
    trial, truth = exact
    vx = truth.vel[:, 0]
    assert 9.0 < vx.mean() < 13.0
    assert np.ptp(vx) / vx.mean() < 0.03
    sway = np.ptp(truth.com[:, 1])
    assert 0.2 < sway < 0.5
    assert np.ptp(truth.com[:, 2]) < 0.1
    # the COM sways toward the skate on the ice: leftmost in left strokes, rightmost in right ones
    for s in truth.strokes[1:-1]:
        m = (truth.time >= s.t_on) & (truth.time <= s.t_off)
        y = truth.com[m, 1]
        assert (y.max() - truth.com[:, 1].mean() if s.side == "l" else truth.com[:, 1].mean() - y.min()) > 0.1
    # strokes alternate, double stances inside the [1/15, 1/5] s of Zhu et al.
    sides = [s.side for s in truth.strokes]
    assert all(a != b for a, b in zip(sides, sides[1:]))
    for a, b in zip(truth.strokes, truth.strokes[1:]):
        assert 1 / 15 <= a.curve_off - b.curve_on <= 1 / 5
        both = (truth.contact[:, 0] > 0) & (truth.contact[:, 1] > 0)
        assert both.any()
    assert 2.3 <= trial.duration <= 2.6
    assert sum(1 for s in truth.strokes if s.t_on == s.curve_on and s.t_off == s.curve_off) == 3


# --------------------------------------------------------------------------- forces
def test_truth_forces_are_the_curves_with_params_inside_table4(exact):
    trial, truth = exact
    assert truth.params.shape == (5, 10)
    assert np.all(truth.params >= curves.LOWER) and np.all(truth.params <= curves.UPPER)
    np.testing.assert_allclose(trial.metadata["virtual"]["params"], truth.params)
    layout = curves.stroke_layout(truth.time, truth.strokes)
    F = curves.curve_values(layout, truth.params, trial.n_samples) * truth.mass * truth.g
    np.testing.assert_allclose(truth.forces, F, atol=1e-9)
    np.testing.assert_array_equal(np.column_stack([trial[c] for c in FORCE_COLUMNS]), truth.forces)
    # zero off the ice, contact flags as the strokes
    for k, side in enumerate("lr"):
        off = truth.contact[:, k] == 0
        assert np.all(truth.forces[off, 2 * k:2 * k + 2] == 0.0)
        np.testing.assert_array_equal(trial[f"skate_{side}_contact"], truth.contact[:, k])
    W = truth.mass * truth.g
    assert 1.0 < truth.forces[:, 0::2].max() / W < 1.5


def test_shape_noise_leaves_the_family_smoothly():
    trial, truth = make_markerless_trial(noise=0.0, shape_noise=0.05, seed=7)
    layout = curves.stroke_layout(truth.time, truth.strokes)
    family = curves.curve_values(layout, truth.params, trial.n_samples) * truth.mass * truth.g
    dev = (truth.forces - family) / (truth.mass * truth.g)
    assert 0.01 < np.max(np.abs(dev)) < 0.3
    assert np.all(truth.forces[:, 0::2] >= 0.0)
    # the deviation vanishes at foot-on and foot-off (no force steps)
    for s in truth.strokes[1:-1]:
        col = 0 if s.side == "l" else 2
        for t_edge in (s.t_on, s.t_off):
            i = int(np.argmin(np.abs(truth.time - t_edge)))
            assert np.all(np.abs(dev[i, col:col + 2]) < 1e-3)
    assert np.max(np.abs(truth.acc - _rhs(truth))) < 1e-9


def test_given_truth_params_are_used_verbatim(exact):
    _, base = exact
    given = base.params.copy()
    given[:, 8] = [0.55, 0.6, 0.52, 0.58, 0.56]     # lateral F2 per stroke
    trial, truth = make_markerless_trial(noise=0.0, truth_params=given)
    np.testing.assert_array_equal(truth.params, given)
    layout = curves.stroke_layout(truth.time, truth.strokes)
    F = curves.curve_values(layout, given, trial.n_samples) * truth.mass * truth.g
    np.testing.assert_allclose(truth.forces, F, atol=1e-9)
    assert np.ptp(truth.vel[:, 0]) / truth.vel[:, 0].mean() < 0.03
    # other normal shapes: the normal Scale is re-solved (inside Table 4) to keep the COM level
    given[:, 0] = [0.15, 0.2, 0.17, 0.22, 0.16]     # normal t1 per stroke
    _, truth = make_markerless_trial(noise=0.0, truth_params=given, solve_scale=True)
    np.testing.assert_array_equal(np.delete(truth.params, 4, axis=1), np.delete(given, 4, axis=1))
    assert np.all((truth.params[:, 4] >= 0.7) & (truth.params[:, 4] <= 1.3))
    assert np.ptp(truth.com[:, 2]) < 0.1
    with pytest.raises(ParameterError, match="Table 4"):
        bad = given.copy()
        bad[2, 3] = 1.6
        make_markerless_trial(noise=0.0, truth_params=bad)
    with pytest.raises(ParameterError, match="shape"):
        make_markerless_trial(noise=0.0, truth_params=given[:3])


# --------------------------------------------------------------------------- skeleton
def test_stance_blades_on_the_ice_and_gliding_without_sideways_slip(exact):
    trial, truth = exact
    h = 1.0 / trial.sample_rate
    for k, side in enumerate("lr"):
        on = truth.contact[:, k] > 0
        front, back = _points(truth, f"{side}_blade_front"), _points(truth, f"{side}_blade_back")
        assert np.all(front[on, 2] == 0.0) and np.all(back[on, 2] == 0.0)
        np.testing.assert_allclose(np.linalg.norm(front - back, axis=1), 0.4, atol=1e-12)
        centre = 0.5 * (front + back)
        v = (centre[2:, :2] - centre[:-2, :2]) / (2 * h)
        psi = truth.steer[1:-1, k]
        across = v[:, 0] * -np.sin(psi) + v[:, 1] * np.cos(psi)
        along = v[:, 0] * np.cos(psi) + v[:, 1] * np.sin(psi)
        inner = on[1:-1] & on[2:] & on[:-2]
        assert np.max(np.abs(across[inner])) < 1e-3       # m/s, while gliding at ~12 m/s
        assert np.all(along[inner] > 9.0)
        # outward relative to the COM during the stroke (the steer carries it out)
        outward = (1.0 if side == "l" else -1.0) * (centre[:, 1] - truth.com[:, 1])
        for s in truth.strokes[1:-1]:
            if s.side == side:
                i_on, i_off = np.searchsorted(truth.time, [s.t_on, s.t_off])
                assert outward[i_off - 1] - outward[i_on] > 0.4
        # swing: lifted 5-15 cm
        assert 0.05 <= front[~on, 2].max() <= 0.15
    both = (truth.contact[:, 0] > 0) & (truth.contact[:, 1] > 0)
    dz = _points(truth, "l_blade_front")[:, 2] - _points(truth, "r_blade_front")[:, 2]
    assert np.all(dz[both] == 0.0)
    # the skates never cross: the left blade stays left of the right one
    assert np.min(truth.blades[:, 0, 1] - truth.blades[:, 1, 1]) > 0.1


def test_pose_angles_recover_the_truth_steer_and_lean(exact):
    _, truth = exact
    ang = pose_angles(truth.keypoints)
    for k, side in enumerate("lr"):
        np.testing.assert_allclose(ang[f"skate_{side}_steer"], truth.steer[:, k], atol=1e-10)
        np.testing.assert_allclose(ang[f"skate_{side}_lean"], truth.lean[:, k], atol=1e-10)
    # the ranges of Zhu et al. on the ice: outward steer 0..10 deg, lean from the outer edge at
    # touchdown (-10..-20 deg) to 40..50 deg at push-off
    for s in truth.strokes[1:-1]:
        k = 0 if s.side == "l" else 1
        m = (truth.time >= s.t_on) & (truth.time <= s.t_off)
        theta = truth.steer[m, k] * (1.0 if s.side == "l" else -1.0)
        assert np.degrees(theta.min()) > -1.0 and np.degrees(theta.max()) < 11.0
        lean = np.degrees(truth.lean[m, k])
        assert -20.0 < lean[0] < -10.0 and 40.0 < lean[-1] < 50.0
    # skating crouch: trunk forward, knees bent
    assert np.all(np.degrees(ang["trunk_angle"]) < 35.0)


def test_legs_most_extended_at_foot_off(exact):
    _, truth = exact
    ang = pose_angles(truth.keypoints)
    t = truth.time
    thigh = np.linalg.norm(_points(truth, "l_knee") - _points(truth, "l_hip"), axis=1)
    shank = np.linalg.norm(_points(truth, "l_ankle") - _points(truth, "l_knee"), axis=1)
    np.testing.assert_allclose(thigh, 0.245 * truth.height, atol=1e-9)
    np.testing.assert_allclose(shank, 0.246 * truth.height, atol=1e-9)
    for s in truth.strokes[1:-1]:
        knee = np.degrees(ang[f"knee_{s.side}_angle"])
        i_on, i_off = np.searchsorted(t, [s.t_on, s.t_off])
        stroke = slice(i_on, i_off + 8)
        i_max = i_on + int(np.argmax(knee[stroke]))
        # the maximum comes just after the lift-off (the leg is still extending then)
        assert 0 <= i_max - i_off <= 5
        assert knee[i_max] > 140.0 and 95.0 < knee[i_on] < 115.0


def test_detect_strokes_finds_the_true_events(exact):
    strokes_mod = pytest.importorskip("skatesim.kinematics.strokes")
    trial, truth = exact
    ev = strokes_mod.detect_strokes(trial)
    assert not ev.warnings
    assert [s.side for s in ev.strokes] == [s.side for s in truth.strokes]
    rate = trial.sample_rate
    for det, true in zip(ev.strokes, truth.strokes):
        # the blade-height refinement puts both events within two samples of the truth
        if not det.truncated_on:
            assert abs(det.t_on - true.curve_on) * rate <= 2.0
        if not det.truncated_off:
            assert abs(det.t_off - true.curve_off) * rate <= 2.0
    # the paper's rules alone: landing at the first level sample, foot-off at the knee maximum,
    # a few samples after the lift-off (see test_legs_most_extended...)
    raw = strokes_mod.detect_strokes(trial, refine=False)
    for det, true in zip(raw.strokes, truth.strokes):
        if not det.truncated_off:
            assert 0.0 <= (det.t_off - true.curve_off) * rate <= 5.0


# --------------------------------------------------------------------------- noise, seeds, io
def test_noise_level_and_seeds(noisy):
    trial, truth = noisy
    resid = keypoint_array(trial) - truth.keypoints
    assert resid.std() == pytest.approx(0.005, rel=0.05)
    assert abs(resid.mean()) < 2e-4
    again, truth2 = make_markerless_trial(noise=0.005, seed=3)
    for c in trial.columns:
        np.testing.assert_array_equal(again[c], trial[c])
    other, truth3 = make_markerless_trial(noise=0.005, seed=4)
    assert np.max(np.abs(keypoint_array(other) - keypoint_array(trial))) > 0.01
    # the noise seed does not change the truth
    np.testing.assert_array_equal(truth3.com, truth.com)
    np.testing.assert_array_equal(truth3.forces, truth.forces)
    meta = trial.metadata
    assert meta["virtual"]["seed"] == 3 and meta["virtual"]["noise_m"] == 0.005
    assert meta["mass"] == 80.0 and meta["height"] == 1.8 and meta["sample_rate"] == 150.0
    assert {"mu", "k", "params", "strokes"} <= set(meta["virtual"])


def test_native_round_trip_and_bundled_example(noisy, tmp_path):
    trial, _ = noisy
    csv, _ = write_trial(trial, tmp_path / "markerless.csv")
    back = read_trial(csv)
    for c in trial.columns:
        np.testing.assert_array_equal(back[c], trial[c])
    np.testing.assert_allclose(back.metadata["virtual"]["params"], trial.metadata["virtual"]["params"])

    from skatesim.virtual.examples import EXAMPLES, example_path
    assert "speed-skating-markerless" in EXAMPLES
    ex = read_trial(example_path("speed-skating-markerless"))
    assert ex.metadata["mass"] == 80.0 and round(ex.sample_rate) == 150
    com = whole_body_com(keypoint_array(ex), segment_masses(80.0))
    true = np.column_stack([ex[f"true_com_{a}"] for a in "xyz"])
    assert np.max(np.abs(com - true)) < 0.02     # 5 mm keypoint noise, averaged over segments


def test_pattern_and_argument_checks():
    with pytest.raises(ParameterError, match="double_stance"):
        MarkerlessPattern(double_stance=0.03)
    with pytest.raises(ParameterError, match="substeps"):
        MarkerlessPattern(substeps=4)
    with pytest.raises(ParameterError, match="Table 4"):
        MarkerlessPattern(params=(0.18, 0.95, 0.78, 1.10, 1.5, 0.12, -0.03, 0.85, 0.5, 0.7))
    with pytest.raises(ParameterError, match="lead"):
        replace(MarkerlessPattern(), lead=0.6)
    with pytest.raises(ParameterError, match="noise"):
        make_markerless_trial(noise=-1.0)
