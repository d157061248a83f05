"""Up axis, direction of travel and length unit of marker files (skatesim.io.axes)."""

import numpy as np
import pytest

from skatesim.errors import ParameterError
from skatesim.io.axes import detect_length_unit, forward_direction, up_axis_matrix
from skatesim.io.native import read_trial
from skatesim.kinematics.keypoints import KEYPOINTS, keypoint_array
from skatesim.trial import Trial
from skatesim.virtual.examples import example_path


@pytest.fixture(scope="module")
def skater():
    """The virtual markerless skater's 33 keypoints, project frame (x forward ~12 m/s), m."""
    return keypoint_array(read_trial(example_path("speed-skating-markerless")), KEYPOINTS)


def _to_file(project, axes):
    """File coordinates from project ones; `axes[i]` = (file axis, sign) of project axis i."""
    out = np.empty_like(project)
    for i, (a, sign) in enumerate(axes):
        out[..., a] = sign * project[..., i]
    return out


@pytest.mark.parametrize("up, axes, travel", [
    # Y-up file, skater moving along -x_file: x = -x_f, y = z_f (left), z = y_f
    ("y", [(0, -1.0), (2, 1.0), (1, 1.0)], "-x_file"),
    # Y-up file, skater moving along +z_file: x = z_f, y = x_f, z = y_f
    ("y", [(2, 1.0), (0, 1.0), (1, 1.0)], "+z_file"),
    # Z-up file, skater moving along -y_file: x = -y_f, y = x_f, z = z_f
    ("z", [(1, -1.0), (0, 1.0), (2, 1.0)], "-y_file"),
])
def test_forward_direction_recovers_the_project_frame(skater, up, axes, travel):
    file = _to_file(skater, axes)
    P, note = forward_direction(file, up)
    assert np.isclose(np.linalg.det(P), 1.0)
    np.testing.assert_allclose(file @ P.T, skater, atol=1e-12)
    assert f"direction of travel {travel}" in note and "warning" not in note


def test_stationary_or_back_and_forth_motion_gives_a_warning(skater):
    # the same skater on a treadmill: the forward travel of the body removed
    com_x = skater[:, :, 0].mean(axis=1, keepdims=True)
    still = skater.copy()
    still[:, :, 0] -= com_x - com_x[0]
    P, note = forward_direction(_to_file(still, [(0, 1.0), (2, -1.0), (1, 1.0)]), "y")
    assert note.startswith("warning: direction of travel guessed") and "standing" in note
    np.testing.assert_array_equal(P, up_axis_matrix("y")[0])
    # back and forth along x, ending 3 m from the start: path 5x the net travel
    t = np.linspace(0.0, 1.0, 200)
    body = np.random.default_rng(1).normal(0.0, 0.2, (1, 10, 3))
    x = 3.0 * np.sin(2 * np.pi * 1.25 * t)
    pts = body + x[:, None, None] * np.array([1.0, 0.0, 0.0])
    P, note = forward_direction(pts, "z")
    assert "back and forth" in note and note.startswith("warning")


def test_forward_direction_accepts_a_single_track_and_ignores_gaps():
    t = np.linspace(0.0, 2.0, 50)
    track = np.stack([0.1 * t, -12.0 * t, np.full_like(t, 1.0)], axis=1)
    track[10:15] = np.nan
    rng = np.random.default_rng(2)
    pts = track[:, None, :] + rng.normal(0, 0.3, (1, 5, 3))
    P, note = forward_direction(pts, "z")
    assert "-y_file" in note
    np.testing.assert_allclose(P @ [0.0, -1.0, 0.0], [1.0, 0.0, 0.0])
    with pytest.raises(ParameterError, match="up axis"):
        forward_direction(pts, "x")


@pytest.mark.parametrize("scale, unit", [(1.0, "m"), (100.0, "cm"), (1000.0, "mm")])
def test_detect_length_unit_from_the_size_of_the_body(skater, scale, unit):
    found, reason = detect_length_unit(skater * scale)
    assert found == unit, reason


def test_detect_length_unit_of_a_single_frame_and_its_limits(skater):
    assert detect_length_unit(skater[:1] * 1000.0)[0] == "mm"
    with pytest.raises(ParameterError, match="at least 2 markers"):
        detect_length_unit(skater[:, :1])


def test_forward_direction_and_unit_of_a_trial_in_file_axes(skater):
    file = _to_file(skater, [(2, -1.0), (0, -1.0), (1, 1.0)]) * 1000.0  # Y-up, travel -z, mm
    t = np.arange(len(file)) / 150.0
    sig = {f"{n}_{a}": file[:, k, i] for k, n in enumerate(KEYPOINTS) for i, a in enumerate("xyz")}
    trial = Trial(t, sig, name="file-axes")
    P, note = forward_direction(trial, "y")
    assert "-z_file" in note
    np.testing.assert_allclose(file @ P.T / 1000.0, skater, atol=1e-12)
    assert detect_length_unit(trial)[0] == "mm"
