"""Keypoint presets of video formats (Pose2Sim / OpenPose / BlazePose) and the blade proxies."""

import re

import numpy as np
from markerless_files import HALPE_26, halpe_positions, write_pose2sim_trc
import pytest

from skatesim.errors import MissingSignalError, ParameterError
from skatesim.grf.blade import skate_axes
from skatesim.grf.ga import GASettings
from skatesim.io.native import read_trial
from skatesim.io.presets import (BLADE_LANDMARKS, BOOT_HEIGHT, PRESETS, complete_keypoints,
                                 detect_preset, preset_mapping, proxy_landmarks)
from skatesim.io.trc import read_trc
from skatesim.kinematics.keypoints import KEYPOINTS
from skatesim.models import point_mass_grf as pm
from skatesim.trial import Trial
from skatesim.virtual.examples import example_path

# Name lists as the tools write them (Pose2Sim skeletons.py, OpenPose doc/02_output.md,
# MediaPipe PoseLandmark), typed here independently of the module's tables.
# Pose2Sim's BODY_25 TRC: the tree's nodes (CHip for MidHip, no eyes or ears)
POSE2SIM_BODY_25 = ["CHip", "RHip", "RKnee", "RAnkle", "RBigToe", "RSmallToe", "RHeel", "LHip", "LKnee",
                    "LAnkle", "LBigToe", "LSmallToe", "LHeel", "Neck", "Nose", "RShoulder", "RElbow",
                    "RWrist", "LShoulder", "LElbow", "LWrist"]
OPENPOSE_BODY_25 = ["Nose", "Neck", "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist",
                    "MidHip", "RHip", "RKnee", "RAnkle", "LHip", "LKnee", "LAnkle", "REye", "LEye",
                    "REar", "LEar", "LBigToe", "LSmallToe", "LHeel", "RBigToe", "RSmallToe", "RHeel"]
COCO_17 = HALPE_26[:17]
MEDIAPIPE = ["NOSE", "LEFT_EYE_INNER", "LEFT_EYE", "LEFT_EYE_OUTER", "RIGHT_EYE_INNER", "RIGHT_EYE",
             "RIGHT_EYE_OUTER", "LEFT_EAR", "RIGHT_EAR", "MOUTH_LEFT", "MOUTH_RIGHT", "LEFT_SHOULDER",
             "RIGHT_SHOULDER", "LEFT_ELBOW", "RIGHT_ELBOW", "LEFT_WRIST", "RIGHT_WRIST", "LEFT_PINKY",
             "RIGHT_PINKY", "LEFT_INDEX", "RIGHT_INDEX", "LEFT_THUMB", "RIGHT_THUMB", "LEFT_HIP",
             "RIGHT_HIP", "LEFT_KNEE", "RIGHT_KNEE", "LEFT_ANKLE", "RIGHT_ANKLE", "LEFT_HEEL",
             "RIGHT_HEEL", "LEFT_FOOT_INDEX", "RIGHT_FOOT_INDEX"]
# Pose2Sim's BLAZEPOSE TRC (HALPE-style names, its own "Lknee" spelling)
POSE2SIM_BLAZEPOSE = ["RHip", "RKnee", "RAnkle", "RHeel", "RBigToe", "LHip", "Lknee", "LAnkle", "LHeel",
                      "LBigToe", "Nose", "REye", "LEye", "RShoulder", "RElbow", "RWrist", "RPinky",
                      "RIndex", "RThumb", "LShoulder", "LElbow", "LWrist", "LPinky", "LIndex", "LThumb"]
VICON_PIG = ["LFHD", "RFHD", "C7", "LSHO", "RSHO", "LASI", "RASI", "LKNE", "RKNE", "LANK", "RANK",
             "LHEE", "RHEE", "LTOE", "RTOE"]


def _camel(name):
    return re.sub(r"_(\w)", lambda m: m.group(1).upper(), name.lower())


@pytest.mark.parametrize("labels, expected", [
    (HALPE_26, "HALPE_26"),
    (HALPE_26[:3] + HALPE_26[5:], "HALPE_26"),  # an export without the ears
    (POSE2SIM_BODY_25, "BODY_25"),
    (OPENPOSE_BODY_25, "BODY_25"),
    (COCO_17, "COCO_17"),
    (MEDIAPIPE, "BLAZEPOSE"),
    ([n.lower() for n in MEDIAPIPE], "BLAZEPOSE"),
    ([_camel(n) for n in MEDIAPIPE], "BLAZEPOSE"),
    (POSE2SIM_BLAZEPOSE, "BLAZEPOSE_POSE2SIM"),
    (VICON_PIG, None),
    (list(KEYPOINTS), None),  # already skatesim's landmarks
    (["Subject:RKNE", "Nose"], None),
])
def test_presets_are_detected_from_the_name_lists_tools_write(labels, expected):
    assert detect_preset(labels) == expected


def test_preset_mapping_maps_each_format_onto_the_landmarks():
    m = preset_mapping("HALPE_26", HALPE_26)
    assert m["LBigToe"] == "l_big_toe" and m["RSmallToe"] == "r_little_toe" and m["Head"] == "head"
    assert "Hip" not in m  # the mid-hip point is not a Zhu et al. landmark
    m = preset_mapping("auto", MEDIAPIPE)
    assert m["LEFT_FOOT_INDEX"] == "l_big_toe" and m["RIGHT_PINKY"] == "r_little_finger"
    assert "LEFT_EYE_INNER" not in m
    assert preset_mapping("blazepose", [n.lower() for n in MEDIAPIPE])["left_heel"] == "l_heel"
    # a repeated label is addressed by index: only its first copy is mapped
    labels = ["Nose", "LHeel", "LHeel", *HALPE_26[5:20]]
    m = preset_mapping("HALPE_26", labels)
    assert m["#1"] == "l_heel" and "#2" not in m
    with pytest.raises(ParameterError, match="unknown keypoint preset 'BODY_99'.*HALPE_26"):
        preset_mapping("BODY_99", HALPE_26)
    with pytest.raises(ParameterError, match="match none of the keypoint formats"):
        preset_mapping("auto", VICON_PIG)


def _example():
    return read_trial(example_path("speed-skating-markerless"))


def _pt(trial, name):
    return np.stack([trial[f"{name}_{a}"] for a in "xyz"], axis=1)


def _without(trial, names):
    keep = {k: v for k, v in trial.signals.items() if k[:-2] not in names}
    return Trial(trial.time, keep, metadata=trial.metadata, name=trial.name)


def test_a_pose2sim_halpe_trc_maps_into_a_trial_point_mass_grf_accepts(tmp_path):
    truth = _example()
    path = tmp_path / "skater.trc"
    write_pose2sim_trc(path, truth.time, halpe_positions(truth))
    mapping = preset_mapping("auto", HALPE_26)  # the CLI reads the names from line 4
    trial = complete_keypoints(read_trc(path, frame="opensim", mapping=mapping, mass=80.0), "HALPE_26")
    assert set(trial.metadata["keypoint_proxies"]) == {*BLADE_LANDMARKS, "r_thumb", "l_thumb",
                                                       "r_little_finger", "l_little_finger"}
    assert any("proxies" in w for w in trial.metadata["warnings"])
    # the file's axes were undone: the mapped knee is the virtual skater's knee
    np.testing.assert_allclose(_pt(trial, "r_knee"), _pt(truth, "r_knee"), atol=1e-6)
    params = pm.PointMassParams(mass=80.0)
    inputs = pm.inputs_from(trial, params)
    assert inputs.source == "keypoints" and len(inputs.strokes) == 5


def test_blade_proxies_recover_the_blade_line_of_a_tilted_skate():
    """Independent geometry: a skate with known steer and lean, foot points on its boot."""
    steer = np.radians([0.0, 8.0, -5.0, 12.0])
    lean = np.radians([-12.0, 0.0, 30.0, 45.0])
    c = np.array([[0.0, 0.3, 0.0]] * 4)
    e_f, e_n, e_l = skate_axes(steer, lean, "l")
    on = lambda f, l, n: c + f * e_f + l * e_l + n * e_n  # noqa: E731 - skate-fixed point
    pts = {"l_heel": on(-0.11, 0.0, BOOT_HEIGHT), "l_big_toe": on(0.12, 0.03, BOOT_HEIGHT),
           "l_little_toe": on(0.10, -0.03, BOOT_HEIGHT), "l_ankle": on(-0.05, 0.0, 0.14)}
    built = proxy_landmarks(pts, "toes")
    back, front = built["l_blade_back"][0], built["l_blade_front"][0]
    # both proxies lie on the blade's bottom line (z along e_n = 0, across e_l = 0)
    for p in (back, front):
        np.testing.assert_allclose(np.sum((p - c) * e_n, axis=1), 0.0, atol=1e-12)
        np.testing.assert_allclose(np.sum((p - c) * e_l, axis=1), 0.0, atol=1e-12)
    # BlazePose: no little toe; the foot tip on the blade's centre plane, lean from the ankle
    tip = on(0.12, 0.0, BOOT_HEIGHT)
    built = proxy_landmarks({"l_heel": pts["l_heel"], "l_big_toe": tip, "l_ankle": pts["l_ankle"]}, "tip")
    n = np.cross(tip - pts["l_heel"], built["l_little_toe"][0] - pts["l_heel"])
    n = np.where(n[:, 2:3] < 0, -n, n) / np.linalg.norm(n, axis=1, keepdims=True)
    np.testing.assert_allclose(np.abs(np.sum(n * e_n, axis=1)), 1.0, atol=1e-12)


def test_coco_17_is_refused_for_lack_of_foot_points():
    truth = _example()
    feet = [f"{s}_{p}" for s in "lr" for p in ("heel", "big_toe", "little_toe", "blade_front",
                                               "blade_back")]
    with pytest.raises(MissingSignalError, match="heel and big toe.*HALPE_26, BODY_25"):
        complete_keypoints(_without(truth, feet + ["neck", "head"]), "COCO_17")


# Measured on the bundled virtual markerless trial (5 mm keypoint noise), unoptimised approach:
# steer differs from the blade's by 0.63/0.77 deg RMS (the toes' mid-point lies 2.5 mm lateral
# of the blade line), the BlazePose lean (from the ankle) by 2.6 deg RMS, strokes are found at
# most 4 samples (27 ms) apart, and the forces differ by 4.8 % BW RMS (HALPE_26) and 5.6 % BW
# (BlazePose), all of it from the shifted stroke timing (the unoptimised curves' peaks are the
# same, < 0.1 % BW apart). The bounds leave ~1.5x margin for changes of the smoothing or the
# detector, well below the difference the big toe alone makes (7 deg of steer).
BOUNDS = {"HALPE_26": dict(steer=1.2, lean=0.5, force=7.5),
          "BLAZEPOSE": dict(steer=1.2, lean=4.0, force=8.5)}


def _proxy_trials(truth):
    halpe = complete_keypoints(_without(truth, BLADE_LANDMARKS), "HALPE_26")
    tip = {f"{s}_big_toe_{a}": 0.5 * (truth[f"{s}_big_toe_{a}"] + truth[f"{s}_little_toe_{a}"])
           for s in "lr" for a in "xyz"}  # BlazePose's foot_index: the tip of the forefoot
    blaze = _without(truth.with_signals(**tip), [*BLADE_LANDMARKS, "l_little_toe", "r_little_toe"])
    return {"HALPE_26": halpe, "BLAZEPOSE": complete_keypoints(blaze, "BLAZEPOSE")}


def test_proxy_force_estimate_stays_near_the_blade_estimate():
    truth = _example()
    params = pm.PointMassParams(mass=truth.metadata["mass"])
    base = pm.inputs_from(truth, params)
    f_base = pm.unoptimized(base, params).forces
    for name, trial in _proxy_trials(truth).items():
        b = BOUNDS[name]
        inp = pm.inputs_from(trial, params)
        for s in "lr":
            d_steer = inp.angles[f"skate_{s}_steer"] - base.angles[f"skate_{s}_steer"]
            d_lean = inp.angles[f"skate_{s}_lean"] - base.angles[f"skate_{s}_lean"]
            assert np.degrees(np.sqrt(np.mean(d_steer ** 2))) < b["steer"], (name, s)
            assert np.degrees(np.sqrt(np.mean(d_lean ** 2))) < b["lean"], (name, s)
        assert [s.side for s in inp.strokes] == [s.side for s in base.strokes]
        for a, c in zip(inp.strokes, base.strokes):
            assert abs(a.t_on - c.t_on) <= 6 / 150 and abs(a.t_off - c.t_off) <= 6 / 150
        f = pm.unoptimized(inp, params).forces
        rms_pct = 100 * np.sqrt(np.mean((f - f_base) ** 2)) / params.weight
        assert rms_pct < b["force"], (name, rms_pct)
        assert np.max(np.abs(f.max(axis=0) - f_base.max(axis=0))) < 0.01 * params.weight


# Optimised approach (small GA, 80 x 40): proxy vs blade 8.8 % BW RMS (HALPE_26) and 7.2 % BW
# (BlazePose), with 5.1 % BW between two GA seeds on the same blade trial; against the truth
# forces blade 8.3, HALPE_26 7.3, BlazePose 6.9 % BW. Bound: the proxy estimate is no further
# from the truth than the blade estimate plus 3 % BW (the GA's run-to-run scatter).
@pytest.mark.slow
def test_optimised_proxy_estimate_is_as_close_to_the_truth_as_the_blade_estimate():
    truth = _example()
    params = pm.PointMassParams(mass=truth.metadata["mass"])
    ga = GASettings(nind=80, subpop=4, maxgen=40, seed=3)
    base = pm.inputs_from(truth, params)
    rms = lambda f, i: 100 * np.sqrt(np.mean((f - i.measured_forces) ** 2)) / params.weight  # noqa: E731
    e_blade = rms(pm.optimized(base, params, ga).forces, base)
    for name, trial in _proxy_trials(truth).items():
        inp = pm.inputs_from(trial, params)
        assert rms(pm.optimized(inp, params, ga).forces, inp) < e_blade + 3.0, name


def test_presets_have_distinct_names_and_map_only_to_known_landmarks():
    for p in PRESETS.values():
        names = [n.split("|")[0] for n in p.names]
        assert len(set(names)) == len(names)
        assert set(preset_mapping(p.name, names).values()) <= set(KEYPOINTS)
    # a complete Zhu et al. trial passes through unchanged
    truth = _example()
    assert complete_keypoints(truth) is truth
