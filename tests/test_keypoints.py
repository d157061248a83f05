"""Tests of the 33-keypoint definitions, the paper <-> project frame and track checks."""

import numpy as np
import pytest

from skatesim.errors import MissingSignalError, ParameterError, TrialFormatError
from skatesim.io import read_trial
from skatesim.kinematics.keypoints import (
    KEYPOINT_INDEX,
    KEYPOINTS,
    check_keypoints,
    keypoint_array,
    keypoint_columns,
    paper_to_project,
    project_to_paper,
)
from skatesim.trial import Trial


def test_keypoint_table_order_and_names():
    assert len(KEYPOINTS) == 33 == len(set(KEYPOINTS))
    # spot checks against Table 1 (index 9 is the left hip, Table 1's typo)
    assert KEYPOINTS[0] == "r_shoulder"
    assert KEYPOINTS[6] == "r_hip" and KEYPOINTS[9] == "l_hip"
    assert KEYPOINTS[14] == "nose" and KEYPOINTS[13] == "neck"
    assert KEYPOINTS[23:26] == ("r_big_toe", "r_little_toe", "r_heel")
    assert KEYPOINTS[29:] == ("r_blade_front", "r_blade_back", "l_blade_front", "l_blade_back")
    assert all(KEYPOINT_INDEX[n] == i for i, n in enumerate(KEYPOINTS))
    # every left point has its right counterpart and vice versa
    sided = {n[2:] for n in KEYPOINTS if n[:2] in ("l_", "r_")}
    for base in sided:
        assert f"l_{base}" in KEYPOINTS and f"r_{base}" in KEYPOINTS


def test_paper_frame_axes_map_to_project_axes():
    # paper: x lateral (athlete's left), y up, z forward
    left_p, up_p, fwd_p = np.eye(3)
    np.testing.assert_array_equal(paper_to_project(fwd_p), [1, 0, 0])   # forward = project +x
    np.testing.assert_array_equal(paper_to_project(left_p), [0, 1, 0])  # left = project +y
    np.testing.assert_array_equal(paper_to_project(up_p), [0, 0, 1])    # up = project +z
    # right-handed on both sides: the conversion is a rotation (det +1)
    m = np.stack([paper_to_project(e) for e in np.eye(3)], axis=1)
    assert np.linalg.det(m) == pytest.approx(1.0)
    np.testing.assert_allclose(np.cross(left_p, up_p), fwd_p)


def test_frame_round_trip_keeps_shape():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(4, 33, 3))
    b = paper_to_project(a)
    assert b.shape == a.shape
    np.testing.assert_array_equal(project_to_paper(b), a)
    np.testing.assert_array_equal(paper_to_project(project_to_paper(a)), a)
    # distances are kept
    np.testing.assert_allclose(np.linalg.norm(b, axis=-1), np.linalg.norm(a, axis=-1))
    with pytest.raises(ParameterError, match=r"shape \(\.\.\., 3\)"):
        paper_to_project(np.zeros((4, 2)))


def _trial(points, names, dt=0.01, **kw):
    t = np.arange(points.shape[0]) * dt
    sig = {}
    for k, n in enumerate(names):
        for a, col in enumerate(keypoint_columns(n)):
            sig[col] = points[:, k, a]
    return Trial(t, sig, **kw)


def test_keypoint_array_stacks_columns_in_requested_order():
    rng = np.random.default_rng(2)
    pts = rng.normal(size=(5, 3, 3))
    names = ["r_knee", "l_heel", "nose"]
    tr = _trial(pts, names)
    np.testing.assert_array_equal(keypoint_array(tr, names), pts)
    np.testing.assert_array_equal(keypoint_array(tr, ["nose", "r_knee"]), pts[:, [2, 0]])


def test_keypoint_array_lists_all_missing_columns():
    pts = np.zeros((3, 2, 3))
    tr = _trial(pts, ["r_knee", "l_heel"])
    tr = Trial(tr.time, {k: v for k, v in tr.signals.items() if k != "l_heel_z"})
    with pytest.raises(MissingSignalError) as err:
        keypoint_array(tr, ["r_knee", "l_heel", "nose"])
    msg = str(err.value)
    assert "l_heel (z)" in msg and "nose (x, y, z)" in msg and "r_knee" not in msg.split("lacks")[1].split(";")[0]


def _walking(n=200, dt=1 / 150, seed=3):
    """Keypoints moving forward at 12 m/s with small tracking noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    names = ["r_knee", "l_knee", "nose"]
    base = np.array([[0.0, -0.1, 0.5], [0.0, 0.1, 0.5], [0.1, 0.0, 1.6]])
    pts = base[None] + np.stack([12.0 * t, 0 * t, 0 * t], axis=1)[:, None, :]
    pts = pts + 0.002 * rng.standard_normal(pts.shape)
    return pts, names


def test_check_keypoints_accepts_plausible_tracks_and_reports_peaks():
    pts, names = _walking()
    peaks = check_keypoints(_trial(pts, names, dt=1 / 150))
    assert set(peaks) == set(names)
    assert all(11.0 < v < 20.0 for v in peaks.values())


def test_check_keypoints_rejects_a_left_right_swap():
    pts, names = _walking()
    dt = 1 / 150
    # the tracker swaps the knees (0.2 m apart) for samples 120-124
    pts[120:125, [0, 1]] = pts[120:125, [1, 0]]
    with pytest.raises(TrialFormatError) as err:
        check_keypoints(_trial(pts, names, dt=dt, name="swap"))
    msg = str(err.value)
    assert "'r_knee'" in msg and "'l_knee'" in msg and "'nose'" not in msg
    assert f"t = {119 * dt:.6g} s" in msg or f"t = {124 * dt:.6g} s" in msg
    assert "jumps 0.2" in msg and "fill_gaps" in msg
    # a generous ceiling lets it through
    check_keypoints(_trial(pts, names, dt=dt), max_speed=100.0)
    with pytest.raises(ParameterError):
        check_keypoints(_trial(pts, names, dt=dt), max_speed=0.0)


def test_check_keypoints_without_keypoint_columns():
    tr = Trial([0.0, 0.01], {"body_x": [0.0, 0.1]})
    with pytest.raises(MissingSignalError, match="no keypoint columns"):
        check_keypoints(tr)


def test_native_reader_keeps_keypoint_gaps_and_fills_short_ones_on_request(tmp_path):
    t = np.arange(10) * 0.01
    x = 1.0 + 10.0 * t  # linear: interpolation reproduces it exactly
    rows = ["time,r_knee_x,r_knee_y,r_knee_z"]
    for i, (ti, xi) in enumerate(zip(t.tolist(), x.tolist())):
        xs = "" if i in (4, 5) else repr(xi)
        rows.append(f"{ti!r},{xs},0.1,0.5")
    path = tmp_path / "kp.csv"
    path.write_text("\n".join(rows) + "\n")
    kept = read_trial(path)
    assert np.isnan(kept["r_knee_x"][[4, 5]]).all()
    (gap,) = kept.metadata["gaps"]
    assert gap["signal"] == "r_knee" and gap["samples"] == 2 and gap["duration"] == pytest.approx(0.03)
    tr = read_trial(path, fill_gaps=0.05)
    np.testing.assert_allclose(keypoint_array(tr, ["r_knee"])[:, 0, 0], x, rtol=0, atol=1e-12)
    assert tr.metadata["gap_filling"][0]["signal"] == "r_knee_x"
    # 0.03 s between the valid samples is longer than 0.02 s: the gap stays.
    assert np.isnan(read_trial(path, fill_gaps=0.02)["r_knee_x"][[4, 5]]).all()
