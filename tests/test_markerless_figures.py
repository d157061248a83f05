"""Tests of the markerless-kinematics figures (Zhu et al., Figs. 2-4)."""

import io

import numpy as np
import pytest
from matplotlib.figure import Figure

from skatesim.errors import ParameterError
from skatesim.kinematics.strokes import strokes_from_signals
from skatesim.report.markerless_figures import (
    fig_com_raw_filtered,
    fig_pose_angles,
    fig_stroke_detection,
)

T = np.arange(0, 541) / 150.0


def _events():
    kl = 1.7 + 0.6 * np.cos(2 * np.pi * (T - 0.5) / 1.4)
    kr = 1.7 + 0.6 * np.cos(2 * np.pi * (T - 1.2) / 1.4)
    dz = 0.05 * np.sin(np.pi * (T - 0.38) / 0.7)
    return kl, kr, dz, strokes_from_signals(T, kl, kr, dz, np.zeros_like(T))


def _png(fig):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=40)
    return buf.getvalue()


def test_com_figure_has_three_panels():
    rng = np.random.default_rng(9)
    com = np.column_stack([10 * T, 0.3 * np.sin(4 * T), 0.9 + 0.02 * np.cos(8 * T)])
    fig = fig_com_raw_filtered(T, com + 0.01 * rng.standard_normal(com.shape), com)
    assert isinstance(fig, Figure) and len(fig.axes) == 3
    # panel (A) is lateral: the filtered curve is com[:, 1]
    np.testing.assert_allclose(fig.axes[0].lines[1].get_ydata(), com[:, 1])
    assert _png(fig)[:4] == b"\x89PNG"
    assert len(fig_com_raw_filtered(T, com).axes) == 3
    with pytest.raises(ParameterError, match="com_raw"):
        fig_com_raw_filtered(T, com[:, :2])


def test_pose_figure_has_two_panels_in_degrees():
    kl, kr, dz, ev = _events()
    angles = {"skate_l_steer": 0.1 + 0 * T, "skate_r_steer": -0.1 + 0 * T,
              "skate_l_lean": 0.2 * np.sin(T), "skate_r_lean": -0.2 * np.sin(T)}
    fig = fig_pose_angles(T, angles, events=ev, convention="paper")
    assert len(fig.axes) == 2
    steer_lines = fig.axes[0].lines
    # paper convention: both skates +0.1 rad outward = 5.73 deg
    np.testing.assert_allclose(steer_lines[0].get_ydata()[0], np.rad2deg(0.1))
    np.testing.assert_allclose(steer_lines[1].get_ydata()[0], np.rad2deg(0.1))
    _png(fig)
    proj = fig_pose_angles(T, {"skate_l_steer": angles["skate_r_steer"]})
    np.testing.assert_allclose(proj.axes[0].lines[0].get_ydata()[0], -np.rad2deg(0.1))
    with pytest.raises(ParameterError, match="convention"):
        fig_pose_angles(T, angles, convention="other")


def test_stroke_figure_marks_events():
    kl, kr, dz, ev = _events()
    fig = fig_stroke_detection(T, kl, kr, np.abs(dz), ev)
    assert len(fig.axes) == 2
    ax = fig.axes[0]
    n_on = sum(not s.truncated_on for s in ev.strokes)
    n_off = sum(not s.truncated_off for s in ev.strokes)
    assert sum(line.get_gid() == "foot_on" for line in ax.lines) == n_on == 5
    assert sum(line.get_gid() == "foot_off" for line in ax.lines) == n_off == 5
    assert sum(line.get_linestyle() == "--" for line in ax.lines if line.get_gid() == "foot_on") == n_on
    labels = [tx.get_text() for tx in ax.texts]
    assert labels == ["left", "right", "left", "right", "left", "right"]
    _png(fig)
    with pytest.raises(ParameterError, match="StrokeEvents"):
        fig_stroke_detection(T, kl, kr, dz, {"strokes": []})


def test_report_of_a_com_level_analysis(tmp_path):
    """The point-mass-grf report without keypoints: no raw-COM or stroke-detection figure, the rest."""
    from skatesim.analysis import analyze, write_analysis
    from skatesim.io.native import read_trial
    from skatesim.kinematics.keypoints import keypoint_array
    from skatesim.kinematics.pose import pose_angles
    from skatesim.trial import Trial
    from skatesim.virtual.examples import example_path

    ex = read_trial(example_path("speed-skating-markerless"))
    ang = pose_angles(keypoint_array(ex))
    sig = {f"com_{a}": ex[f"true_com_{a}"] for a in "xyz"}
    sig.update({k: ang[k] for k in ("skate_l_steer", "skate_l_lean", "skate_r_steer", "skate_r_lean")})
    sig.update({f"skate_{s}_contact": ex[f"skate_{s}_contact"] for s in "lr"})
    trial = Trial(ex.time, sig, metadata={"mass": 80.0}, name="com-level")
    a = analyze(trial, model="point-mass-grf")
    write_analysis(a, tmp_path / "out")
    names = {p.name for p in (tmp_path / "out").iterdir()}
    assert {"report.html", "fig_pose.png", "fig_forces_unoptimized.png", "fig_com_approaches.png"} <= names
    assert not {"fig_com.png", "fig_strokes.png", "fig_forces_optimized.png"} & names
    html = (tmp_path / "out" / "report.html").read_text()
    assert "Table 2 layout" in html and "com-level" in html
