"""Kinematics: leg extensions and steer (eqs. 30-31 of Schwab et al.), active-skate detection,
and the markerless keypoint kinematics of Zhu et al. (keypoints, 15-segment COM, pose
angles, stroke detection)."""

from .contact import SwitchSchedule, detect_switches
from .keypoints import KEYPOINTS, check_keypoints, keypoint_array, paper_to_project, project_to_paper
from .leg_extension import leg_extension, skate_position, steer_from_velocity
from .pose import pose_angles
from .segments import SEGMENTS, segment_coms, segment_masses, whole_body_com
from .strokes import Stroke, StrokeEvents, detect_strokes, strokes_from_signals

__all__ = [
    "SwitchSchedule", "detect_switches", "leg_extension", "skate_position", "steer_from_velocity",
    "KEYPOINTS", "check_keypoints", "keypoint_array", "paper_to_project", "project_to_paper",
    "SEGMENTS", "segment_coms", "segment_masses", "whole_body_com",
    "pose_angles",
    "Stroke", "StrokeEvents", "detect_strokes", "strokes_from_signals",
]
