"""Tests of the 15-segment model (Zhu et al. Table 5): masses, segment and body COM."""

import numpy as np
import pytest

from skatesim.errors import ParameterError
from skatesim.kinematics.keypoints import KEYPOINT_INDEX, KEYPOINTS
from skatesim.kinematics.segments import (
    SEGMENT_NAMES,
    SEGMENTS,
    TORSO_SHARE,
    de_leva_table,
    segment_coms,
    segment_masses,
    whole_body_com,
)

# a symmetric standing pose, project frame (x forward, y left, z up), m
POSE = {
    "r_hip": (0.0, -0.1, 1.0), "l_hip": (0.0, 0.1, 1.0),
    "neck": (0.0, 0.0, 1.5), "nose": (0.1, 0.0, 1.65),
    "r_knee": (0.1, -0.1, 0.5), "l_knee": (0.1, 0.1, 0.5),
    "r_ankle": (0.0, -0.1, 0.1), "l_ankle": (0.0, 0.1, 0.1),
    "r_big_toe": (0.2, -0.08, 0.0), "r_little_toe": (0.2, -0.14, 0.0), "r_heel": (-0.05, -0.11, 0.0),
    "l_big_toe": (0.2, 0.08, 0.0), "l_little_toe": (0.2, 0.14, 0.0), "l_heel": (-0.05, 0.11, 0.0),
    "r_shoulder": (0.0, -0.2, 1.45), "l_shoulder": (0.0, 0.2, 1.45),
    "r_elbow": (0.0, -0.25, 1.15), "l_elbow": (0.0, 0.25, 1.15),
    "r_wrist": (0.1, -0.25, 0.9), "l_wrist": (0.1, 0.25, 0.9),
}


def pose_points(seed=0):
    """(1, 33, 3) points; keypoints not in POSE get random positions (they must not matter)."""
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(1, 33, 3))
    for name, xyz in POSE.items():
        p[0, KEYPOINT_INDEX[name]] = xyz
    return p


def test_segment_table_structure():
    assert len(SEGMENTS) == 15
    assert SEGMENT_NAMES[:3] == ("head", "torso", "pelvis")
    for s in SEGMENTS:
        assert sum(s.weights.values()) == pytest.approx(1.0)
        assert set(s.weights) <= set(KEYPOINTS)


def test_segment_coms_of_a_hand_built_pose():
    coms = segment_coms(pose_points())
    assert coms.shape == (1, 15, 3)
    c = dict(zip(SEGMENT_NAMES, coms[0]))
    np.testing.assert_allclose(c["head"], (0.1, 0.0, 1.65))
    np.testing.assert_allclose(c["torso"], (0.0, 0.0, 1.25))          # half-way neck / mid-hip
    np.testing.assert_allclose(c["pelvis"], (0.0, 0.0, 1.0 - 0.1477))  # 0.1477 m below mid-hip
    np.testing.assert_allclose(c["thigh_r"], (0.042, -0.1, 0.79))      # hip + 0.42 (knee - hip)
    np.testing.assert_allclose(c["shank_l"], (0.055, 0.1, 0.32))       # knee + 0.45 (ankle - knee)
    np.testing.assert_allclose(c["foot_r"], (0.35 / 3, -0.11, 0.0))
    np.testing.assert_allclose(c["upper_arm_l"], (0.0, 0.225, 1.3))
    np.testing.assert_allclose(c["forearm_r"], (0.05, -0.25, 1.025))
    np.testing.assert_allclose(c["hand_l"], (0.1, 0.25, 0.9))


def test_whole_body_com_of_the_hand_built_pose_with_participant_a_masses():
    m = segment_masses(table="zhu-a")
    com = whole_body_com(pose_points(), m)
    assert com.shape == (1, 3)
    total = 72.767
    # sum of m_i * D_i by hand (participant A masses, segment COMs above)
    x = (6.014 * 0.1 + 2 * (10.131 * 0.042 + 3.198 * 0.055 + 0.977 * 0.35 / 3
                            + 1.105 * 0.05 + 0.512 * 0.1)) / total
    z = (6.014 * 1.65 + 11.991 * 1.25 + 18.882 * 0.8523
         + 2 * (10.131 * 0.79 + 3.198 * 0.32 + 2.017 * 1.3 + 1.105 * 1.025 + 0.512 * 0.9)) / total
    np.testing.assert_allclose(com[0], (x, 0.0, z), atol=1e-12)
    assert 0.92 < z < 0.93


def test_com_translates_with_the_body_and_ignores_mass_scale():
    rng = np.random.default_rng(4)
    p = rng.normal(size=(6, 33, 3))
    m = segment_masses(75.0)
    shift = np.array([3.0, -1.5, 0.25])
    np.testing.assert_allclose(whole_body_com(p + shift, m), whole_body_com(p, m) + shift, atol=1e-12)
    np.testing.assert_allclose(segment_coms(p + shift), segment_coms(p) + shift, atol=1e-12)
    np.testing.assert_allclose(whole_body_com(p, 2.0 * m), whole_body_com(p, m), atol=1e-12)


def test_segment_masses_tables():
    a = segment_masses(table="zhu-a")
    b = segment_masses(80.0, table="zhu-b")
    assert a.sum() == pytest.approx(72.767) and b.sum() == pytest.approx(68.575)
    assert a[SEGMENT_NAMES.index("pelvis")] == 18.882
    dl = segment_masses(80.0)
    assert dl.shape == (15,) and dl.sum() == pytest.approx(80.0)
    lev = de_leva_table()
    i = SEGMENT_NAMES.index
    assert dl[i("thigh_l")] == pytest.approx(0.1416 * 80) == dl[i("thigh_r")]
    assert dl[i("head")] == pytest.approx(0.0694 * 80)
    # trunk split in participant A's torso : pelvis proportion
    assert dl[i("torso")] + dl[i("pelvis")] == pytest.approx(lev["trunk"]["mass_fraction_male"] * 80)
    assert dl[i("torso")] / dl[i("pelvis")] == pytest.approx(11.991 / 18.882)
    assert TORSO_SHARE == pytest.approx(11.991 / 30.873)
    fem = segment_masses(60.0, sex="female")
    assert fem.sum() == pytest.approx(60.0, rel=1e-3)
    assert fem[i("shank_r")] == pytest.approx(0.0481 * 60)


def test_segment_mass_errors():
    with pytest.raises(ParameterError, match="body_mass"):
        segment_masses()
    with pytest.raises(ParameterError, match="body_mass"):
        segment_masses(-3.0)
    with pytest.raises(ParameterError, match="zhu-a"):
        segment_masses(70.0, table="hanavan")
    with pytest.raises(ParameterError, match="sex"):
        segment_masses(70.0, sex="x")
    with pytest.raises(ParameterError, match=r"shape \(N, 33, 3\)"):
        segment_coms(np.zeros((5, 32, 3)))
    with pytest.raises(ParameterError, match=r"shape \(15,\)"):
        whole_body_com(np.zeros((5, 33, 3)), np.ones(14))
    with pytest.raises(ParameterError, match="non-negative"):
        whole_body_com(np.zeros((5, 33, 3)), -np.ones(15))
