"""Tests of the TRC reader (skatesim.io.trc)."""

from pathlib import Path

import numpy as np
import pytest

from skatesim.errors import ParameterError, SkatesimWarning, TrialFormatError, UnitsError
from skatesim.io.trc import normalise_marker_name, read_trc
from skatesim.kinematics.keypoints import keypoint_array

# third-party sample (../shared/data from the project root; absent in a clone elsewhere) and the
# project's own fixture with the same features (tests/data/make_fixtures.py)
SAMPLE = Path(__file__).resolve().parents[2] / "shared" / "data" / "mocap_samples" / "pyomeca_markers.trc"
FIXTURE = Path(__file__).resolve().parent / "data" / "markers_comma.trc"

# two markers, 5 frames at 100 Hz; coordinates in the paper frame (x left, y up, z forward), mm
ROWS = [
    # frame, time, R-Knee x y z, L Heel x y z
    (1, 0.00, -100.0, 500.0, 1000.0, 120.0, 10.0, 900.0),
    (2, 0.01, -101.0, 501.0, 1100.0, 121.0, 11.0, 1000.0),
    (3, 0.02, -102.0, 502.0, 1200.0, 122.0, 12.0, 1100.0),
    (4, 0.03, -103.0, 503.0, 1300.0, 123.0, 13.0, 1200.0),
    (5, 0.04, -104.0, 504.0, 1400.0, 124.0, 14.0, 1300.0),
]


def write_trc(tmp_path, rows=ROWS, markers=("R-Knee", "L Heel"), units="mm", rate=100,
              num_markers=None, num_frames=None, delim="\t", name="clip", blank=True,
              cell=None):
    """Write a small TRC file; `cell=(row, col, text)` replaces one data cell."""
    m = len(markers) if num_markers is None else num_markers
    nf = len(rows) if num_frames is None else num_frames
    lines = [
        delim.join(["PathFileType", "4", "(X/Y/Z)", f"{name}.trc"]),
        delim.join(["DataRate", "CameraRate", "NumFrames", "NumMarkers", "Units",
                    "OrigDataRate", "OrigDataStartFrame", "OrigNumFrames"]),
        delim.join([str(rate), str(rate), str(nf), str(m), units, str(rate), "1", str(nf)]),
        delim.join(["Frame#", "Time"] + [c for mk in markers for c in (mk, "", "")]),
        delim.join(["", ""] + [f"{a}{i + 1}" for i in range(len(markers)) for a in "XYZ"]),
    ]
    if blank:
        lines.append("")
    for r, row in enumerate(rows):
        cells = [str(int(row[0]))] + [repr(float(v)) for v in row[1:]]
        if cell is not None and cell[0] == r:
            cells[cell[1]] = cell[2]
        lines.append(delim.join(cells))
    path = tmp_path / f"{name}.trc"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_marker_names_are_normalised_to_snake_case():
    assert normalise_marker_name("R-Knee") == "r_knee"
    assert normalise_marker_name(" L  Heel ") == "l_heel"
    assert normalise_marker_name("R.Blade-Front") == "r_blade_front"


def test_reads_mm_in_the_paper_frame_into_metres_in_the_project_frame(tmp_path):
    tr = read_trc(write_trc(tmp_path), mass=80.0)
    assert tr.columns == ["r_knee_x", "r_knee_y", "r_knee_z", "l_heel_x", "l_heel_y", "l_heel_z"]
    np.testing.assert_allclose(tr.time, [0.0, 0.01, 0.02, 0.03, 0.04])
    # project x = paper z (forward), y = paper x (left), z = paper y (up); mm -> m
    np.testing.assert_allclose(tr["r_knee_x"], [1.0, 1.1, 1.2, 1.3, 1.4])
    np.testing.assert_allclose(tr["r_knee_y"], [-0.1, -0.101, -0.102, -0.103, -0.104])
    np.testing.assert_allclose(tr["r_knee_z"], [0.5, 0.501, 0.502, 0.503, 0.504])
    np.testing.assert_allclose(tr["l_heel_y"][0], 0.12)
    m = tr.metadata
    assert m["sample_rate"] == pytest.approx(100.0) and m["mass"] == 80.0
    assert m["frame"] == "x forward, y left, z up"
    assert "Zhu et al." in m["source_frame"]
    assert any(c.startswith("position: mm -> m") for c in m["conversions"])
    assert any("x = z_file, y = x_file, z = y_file" in c for c in m["conversions"])
    assert m["markers"] == {"R-Knee": "r_knee", "L Heel": "l_heel"}
    assert m["trc"]["Units"] == "mm" and "warnings" not in m


def test_project_and_opensim_frames_and_mapping(tmp_path):
    path = write_trc(tmp_path, units="m", rows=[(r[0], r[1], *[v / 1000 for v in r[2:]]) for r in ROWS])
    tr = read_trc(path, frame="project", mapping={"L Heel": "l_heel", "R-Knee": "r_knee"})
    np.testing.assert_allclose(tr["r_knee_x"], [-0.1, -0.101, -0.102, -0.103, -0.104])
    assert tr.metadata["conversions"] == []
    osim = read_trc(path, frame="y-up", mapping={"R-Knee": "knee_right"})
    # OpenSim: x forward, y up, z right -> project y = -z_file, z = y_file
    np.testing.assert_allclose(osim["knee_right_y"], -tr["r_knee_z"])
    np.testing.assert_allclose(osim["knee_right_z"], tr["r_knee_y"])
    np.testing.assert_allclose(osim["knee_right_x"], tr["r_knee_x"])
    assert keypoint_array(osim, ["knee_right", "l_heel"]).shape == (5, 2, 3)
    with pytest.raises(ParameterError, match="'RKnee'"):
        read_trc(path, mapping={"RKnee": "r_knee"})
    with pytest.raises(ParameterError, match="frame"):
        read_trc(path, frame="z-up-left")


def test_comma_separated_file_without_blank_line(tmp_path):
    tr = read_trc(write_trc(tmp_path, delim=",", blank=False), frame="project")
    np.testing.assert_allclose(tr["l_heel_z"], [0.9, 1.0, 1.1, 1.2, 1.3])


def test_missing_coordinates_are_gaps_listed_by_marker_and_filled_on_request(tmp_path):
    path = write_trc(tmp_path, cell=(2, 3, ""))  # R-Knee Y (paper: up) of frame 3 empty
    with pytest.warns(SkatesimWarning, match="1 gap.*r_knee"):
        tr = read_trc(path)
    assert np.isnan(tr["r_knee_z"][2]) and np.isfinite(tr["r_knee_x"][2])
    assert tr.metadata["gaps"] == [{"signal": "r_knee", "t_start": 0.02, "t_end": 0.02,
                                    "samples": 1, "duration": pytest.approx(0.02),
                                    "where": "interior"}]
    with pytest.warns(SkatesimWarning):
        filled = read_trc(path, fill_gaps=0.05)
    # linear track: interpolation gives the exact value (paper y -> project z)
    assert filled["r_knee_z"][2] == pytest.approx(0.502)
    assert [(g["signal"], g["samples"]) for g in filled.metadata["gap_filling"]] == [("r_knee_z", 1)]
    with pytest.warns(SkatesimWarning):
        edge = read_trc(write_trc(tmp_path, cell=(0, 2, ""), name="edge"), fill_gaps=0.05)
    assert np.isnan(edge["r_knee_y"][0])  # an edge gap is never filled
    assert edge.metadata["gaps"][0]["where"] == "start"


def test_malformed_files_name_the_line(tmp_path):
    with pytest.raises(TrialFormatError, match="line 4 names 2 marker.*NumMarkers.*3"):
        read_trc(write_trc(tmp_path, num_markers=3, name="a"))
    with pytest.raises(TrialFormatError, match="line 9 has 7 cell"):
        path = write_trc(tmp_path, name="b")
        text = path.read_text().splitlines()
        text[8] = "\t".join(text[8].split("\t")[:-1])
        path.write_text("\n".join(text) + "\n")
        read_trc(path)
    with pytest.raises(TrialFormatError, match=r"line 8, marker 'L Heel' Z: 'abc'"):
        read_trc(write_trc(tmp_path, cell=(1, 7, "abc"), name="c"))
    bad = tmp_path / "d.trc"
    bad.write_text("time,x\n0,1\n1,2\n3,4\n5,6\n")
    with pytest.raises(TrialFormatError, match="line 1.*not a TRC file"):
        read_trc(bad)
    with pytest.raises(TrialFormatError, match="not found"):
        read_trc(tmp_path / "nope.trc")
    with pytest.raises(UnitsError, match="furlong"):
        read_trc(write_trc(tmp_path, units="furlong", name="e"))
    with pytest.raises(TrialFormatError, match="DataRate 50 Hz disagrees"):
        read_trc(write_trc(tmp_path, rate=50, name="f"))
    with pytest.raises(TrialFormatError, match="markers 'R-Knee' and 'r knee' both become landmark 'r_knee'"):
        read_trc(write_trc(tmp_path, markers=("R-Knee", "r knee"), name="g"))


def test_units_that_do_not_fit_the_values(tmp_path):
    # values in mm labelled m: 100 m per frame at 100 Hz
    with pytest.raises(UnitsError, match="Units"):
        read_trc(write_trc(tmp_path, units="m"))


def test_num_frames_mismatch_is_a_warning(tmp_path):
    tr = read_trc(write_trc(tmp_path, num_frames=9))
    assert tr.n_samples == 5
    assert "NumFrames is 9" in tr.metadata["warnings"][0]


def _check_pyomeca_style_file(path, n_samples, n_markers, last_time):
    """A pyomeca-style TRC file (ASISl first, 100 Hz, NumFrames 652 in the header)."""
    tr = read_trc(path, frame="project")
    assert tr.n_samples == n_samples
    assert len(tr.columns) == n_markers * 3
    assert tr.columns[:3] == ["asisl_x", "asisl_y", "asisl_z"]
    assert "clav_ant_x" in tr and "boite_gauche_ext_z" in tr
    assert tr.metadata["sample_rate"] == pytest.approx(100.0)
    # first row: ASISl 733.7041, 80.9832, 191.8668 mm
    np.testing.assert_allclose([tr["asisl_x"][0], tr["asisl_y"][0], tr["asisl_z"][0]],
                               [0.7337041, 0.0809832, 0.1918668])
    assert tr.time[-1] == pytest.approx(last_time)
    assert any("NumFrames is 652" in w for w in tr.metadata["warnings"])
    paper = read_trc(path)  # default: paper frame
    np.testing.assert_allclose(paper["asisl_x"], tr["asisl_z"])


@pytest.mark.real_sample("pyomeca_markers.trc", twin="test_comma_separated_fixture_file")
def test_pyomeca_sample_file():
    _check_pyomeca_style_file(SAMPLE, n_samples=93, n_markers=51, last_time=0.92)


def test_comma_separated_fixture_file():
    """Comma-separated, trailing empty cells, blank line after the header, NumFrames too large."""
    _check_pyomeca_style_file(FIXTURE, n_samples=12, n_markers=6, last_time=0.11)
