"""Helpers shared by the markerless tests: a Pose2Sim-style HALPE_26 TRC of the virtual skater."""

import numpy as np

#: HALPE_26 names as Pose2Sim writes them (skeletons.py), typed independently of skatesim's tables.
HALPE_26 = ["Nose", "LEye", "REye", "LEar", "REar", "LShoulder", "RShoulder", "LElbow", "RElbow",
            "LWrist", "RWrist", "LHip", "RHip", "LKnee", "RKnee", "LAnkle", "RAnkle", "Head", "Neck",
            "Hip", "LBigToe", "RBigToe", "LSmallToe", "RSmallToe", "LHeel", "RHeel"]

def _pt(trial, name):
    return np.stack([trial[f"{name}_{a}"] for a in "xyz"], axis=1)


# Where the HALPE_26 keypoints of the virtual skater are (its own keypoints; the mid-hip "Hip").
def halpe_positions(trial):
    own = {"Nose": "nose", "Head": "head", "Neck": "neck"}
    for s, S in (("l", "L"), ("r", "R")):
        for part, lm in (("Eye", "eye"), ("Ear", "ear"), ("Shoulder", "shoulder"), ("Elbow", "elbow"),
                         ("Wrist", "wrist"), ("Hip", "hip"), ("Knee", "knee"), ("Ankle", "ankle"),
                         ("BigToe", "big_toe"), ("SmallToe", "little_toe"), ("Heel", "heel")):
            own[S + part] = f"{s}_{lm}"
    pos = {name: _pt(trial, own[name]) for name in HALPE_26 if name != "Hip"}
    pos["Hip"] = 0.5 * (_pt(trial, "l_hip") + _pt(trial, "r_hip"))
    return pos


def write_pose2sim_trc(path, time, positions):
    """A Pose2Sim-style TRC: tab-separated, Y-up OpenSim axes (x forward, y up, z right), m."""
    names = list(positions)
    n, rate = len(time), 1.0 / np.median(np.diff(time))
    lines = ["PathFileType\t4\t(X/Y/Z)\tskater.trc",
             "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
             f"{rate:.6g}\t{rate:.6g}\t{n}\t{len(names)}\tm\t{rate:.6g}\t0\t{n}",
             "Frame#\tTime\t" + "\t\t\t".join(names) + "\t\t",
             "\t\t" + "\t".join(f"X{i + 1}\tY{i + 1}\tZ{i + 1}" for i in range(len(names))),
             ""]
    for i in range(n):
        cells = [str(i), f"{time[i]:.6f}"]
        for name in names:
            x, y, z = positions[name][i]
            cells += [f"{x:.6f}", f"{z:.6f}", f"{-y:.6f}"]  # OpenSim: (x, y_up, z_right)
        lines.append("\t".join(cells))
    path.write_text("\n".join(lines) + "\n")
