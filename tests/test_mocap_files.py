"""skatesim.io.mocap: file_info / format_info for every format, .mot reading, convert.

Tests of third-party samples (``real_sample``, ../shared/data/mocap_samples) each have a twin on
the project's fixture files in tests/data, which runs everywhere."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import skatesim
from skatesim.errors import ParameterError, TrialFormatError
from skatesim.io import read_trial
from skatesim.io.mocap import convert, file_info, format_info, read_mot

SAMPLES = Path(__file__).resolve().parents[2] / "shared" / "data" / "mocap_samples"
DATA = Path(__file__).resolve().parent / "data"
EXAMPLES = Path(skatesim.__file__).resolve().parent / "data" / "examples"


def sample(name: str) -> Path:
    """A third-party sample; only for tests marked ``real_sample`` (skipped when absent)."""
    return SAMPLES / name


def fixture(name: str) -> Path:
    """A fixture file of tests/data (always there)."""
    p = DATA / name
    assert p.is_file(), f"{p} is missing: run python tests/data/make_fixtures.py"
    return p


def needs_ezc3d():
    pytest.importorskip("ezc3d", reason="ezc3d is not installed (pip install 'ezc3d>=1.7,<1.8')")


# ------------------------------------- checks shared by a real-sample test and its twin
def _check_info_c3d_text(path, points, analogs, events, invalid):
    """``format_info`` of a C3D file names it and shows the given point, analog, event and
    invalid-point texts."""
    needs_ezc3d()
    info = file_info(path)
    text = format_info(info)
    assert f"{path.name} (C3D)" in text
    assert points in text and "mm (converted to m)" in text
    assert analogs in text and "FX1 [N]" in text
    assert events in text and invalid in text


def _check_info_trc(path, n_points, points):
    """``file_info`` / ``format_info`` of a pyomeca-style TRC file (100 Hz, mm, ASISl first)."""
    info = file_info(path)
    assert info["format"] == "trc" and info["point_rate"] == 100.0
    assert info["n_points"] == n_points and info["point_units"] == "mm"
    assert info["point_labels"][0] == "ASISl" and info["landmarks"][0] == "asisl"
    text = format_info(info)
    assert points in text and "NumFrames is 652" in text


def _check_read_mot_and_info(path, shape, times):
    """``read_mot`` / ``file_info`` of a pyomeca-style .mot file; ``convert`` refuses it."""
    table, header = read_mot(path)
    assert list(table.columns[:3]) == ["time", "thorax_tilt", "thorax_list"]
    assert table.shape == shape and header["inDegrees"] == "yes"
    np.testing.assert_allclose(table["time"].iloc[[0, -1]], times)
    assert table["thorax_tilt"].iloc[0] == pytest.approx(-27.90807185)
    info = file_info(path)
    assert info["format"] == "mot" and info["point_rate"] == pytest.approx(100.0)
    assert info["coordinate_units"].startswith("deg")
    assert "nRows is 250" in format_info(info)
    with pytest.raises(TrialFormatError, match="not marker points"):
        convert(path, "unused.csv")


def _check_convert_c3d_round_trip(path, tmp_path, plates=True, **read_csv_kwargs):
    """``convert`` of a Qualisys-style C3D file reads back (read_trial) as read_c3d gives it;
    ``read_csv_kwargs`` go to the pandas read of the analog CSV."""
    needs_ezc3d()
    out = tmp_path / "new" / "q.csv"
    files = convert(path, out)
    names = ["q.csv", "q.json"] + (["q.forces.csv", "q.forces.json"] if plates else []) + ["q.analog.csv"]
    assert [f.name for f in files] == names
    assert sorted(p.name for p in out.parent.iterdir()) == sorted(names)
    from skatesim.io.c3d import read_c3d

    rec = read_c3d(path)
    ref, analog = rec.points, rec.analog
    back = read_trial(out)
    assert back.columns == ref.columns
    np.testing.assert_array_equal(back.time, ref.time)
    for c in ref.columns:
        np.testing.assert_array_equal(back[c], ref[c])
    assert back.metadata["events"][0]["label"] == "LHS"
    assert back.metadata["analog"]["file"] == "q.analog.csv"
    assert back.metadata["analog"]["rate"] == 2000.0
    ana = pd.read_csv(tmp_path / "new" / "q.analog.csv", **read_csv_kwargs)
    assert list(ana.columns) == list(analog.columns)
    np.testing.assert_array_equal(ana.to_numpy(), analog.to_numpy())
    if not plates:
        assert rec.forces is None
        return
    # The force plates come back as a native trial at their own rate, equal to the reader's.
    forces = read_trial(out.parent / "q.forces.csv")
    assert forces.sample_rate == pytest.approx(2000.0)
    for c in rec.forces.columns:
        np.testing.assert_allclose(forces[c], rec.forces[c], rtol=0, atol=1e-9)


def _check_convert_trc_with_mapping_file(path, tmp_path):
    """``convert`` of a pyomeca-style TRC file with a JSON mapping file."""
    m = tmp_path / "map.json"
    m.write_text('{"ASISl": "l_asis", "ASISr": "r_asis"}')
    files = convert(path, tmp_path / "m.csv", mapping=m)
    assert [f.name for f in files] == ["m.csv", "m.json"]
    back = read_trial(files[0])
    assert back.columns[:6] == ["l_asis_x", "l_asis_y", "l_asis_z", "r_asis_x", "r_asis_y",
                                "r_asis_z"]
    assert abs(back["l_asis_x"][0] - 0.7337041) < 1e-9  # mm -> m, not rotated


# ------------------------------------- real samples, each with its twin on tests/data
@pytest.mark.real_sample("Sample01_Eb015pi.c3d", twin="test_info_c3d_text_of_the_fixture")
def test_info_c3d_text():
    _check_info_c3d_text(sample("Sample01_Eb015pi.c3d"), "26 at 50 Hz, 450 frames",
                         "16 channels at 200 Hz (4 per frame)", "events:    3: RIC 2.72 s",
                         "LFT1 (30)")


def test_info_c3d_text_of_the_fixture():
    _check_info_c3d_text(fixture("walk_pc_int.c3d"), "5 at 50 Hz, 30 frames",
                         "8 channels at 200 Hz (4 per frame)", "events:    3: RIC 0.12 s",
                         "LFT1 (3)")


@pytest.mark.real_sample("pyomeca_markers.trc", twin="test_info_trc_of_the_fixture")
def test_info_trc():
    _check_info_trc(sample("pyomeca_markers.trc"), 51, "51 at 100 Hz, 93 frames")


def test_info_trc_of_the_fixture():
    _check_info_trc(fixture("markers_comma.trc"), 6, "6 at 100 Hz, 12 frames")


@pytest.mark.real_sample("pyomeca_inverse_kin.mot", twin="test_read_mot_and_info_of_the_fixture")
def test_read_mot_and_info():
    _check_read_mot_and_info(sample("pyomeca_inverse_kin.mot"), (88, 26), [1.56, 2.43])


def test_read_mot_and_info_of_the_fixture():
    _check_read_mot_and_info(fixture("inverse_kin.mot"), (10, 8), [1.56, 1.65])


def test_read_mot_tab_separated_and_errors(tmp_path):
    p = tmp_path / "a.mot"
    p.write_text("walk\nversion=1\nnRows=3\ninDegrees=no\nendheader\ntime\tknee\n"
                 "0.0\t0.1\n0.01\t0.2\n0.02\t0.3\n")
    table, header = read_mot(p)
    assert table.shape == (3, 2) and header["name"] == "walk" and header["inDegrees"] == "no"
    bad = tmp_path / "b.mot"
    bad.write_text("walk\nnRows=3\ntime\tknee\n0\t1\n")
    with pytest.raises(TrialFormatError, match=r"b\.mot: no 'endheader'"):
        read_mot(bad)
    bad.write_text("walk\nendheader\ntime\tknee\n0\t1\n0.1\tx\n")
    with pytest.raises(TrialFormatError, match=r"b\.mot: line 5, column 'knee': 'x' is not a number"):
        read_mot(bad)


def test_info_native_csv():
    info = file_info(EXAMPLES / "speed-skating-3d.csv")
    assert info["format"] == "native" and info["n_frames"] > 2
    assert "body" in info["point_labels"]
    assert "(native trial)" in format_info(info)


def test_unsupported_suffix(tmp_path):
    p = tmp_path / "x.xlsx"
    p.write_text("")
    with pytest.raises(TrialFormatError, match=r"x\.xlsx: unsupported file type '.xlsx'"):
        file_info(p)


@pytest.mark.real_sample("ezc3d_Qualisys.c3d",
                         twin="test_convert_c3d_fixture_round_trips_through_read_trial")
def test_convert_c3d_round_trips_through_read_trial(tmp_path):
    _check_convert_c3d_round_trip(sample("ezc3d_Qualisys.c3d"), tmp_path)


def test_convert_c3d_fixture_round_trips_through_read_trial(tmp_path):
    _check_convert_c3d_round_trip(fixture("lab_qualisys.c3d"), tmp_path, plates=False,
                                  float_precision="round_trip")


@pytest.mark.real_sample("pyomeca_markers.trc", twin="test_convert_trc_fixture_with_mapping_file")
def test_convert_trc_with_mapping_file(tmp_path):
    _check_convert_trc_with_mapping_file(sample("pyomeca_markers.trc"), tmp_path)


def test_convert_trc_fixture_with_mapping_file(tmp_path):
    _check_convert_trc_with_mapping_file(fixture("markers_comma.trc"), tmp_path)


def test_convert_leaves_nothing_on_error(tmp_path, monkeypatch):
    needs_ezc3d()
    out = tmp_path / "deep" / "er" / "q.csv"

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr("skatesim.io.mocap._analog_csv", boom)
    with pytest.raises(OSError, match="disk full"):
        convert(fixture("forceplate.c3d"), out)
    assert not (tmp_path / "deep").exists()
    # existing outputs are kept unchanged
    keep = tmp_path / "q.csv"
    keep.write_text("old")
    with pytest.raises(OSError):
        convert(fixture("forceplate.c3d"), keep)
    assert keep.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["q.csv"]


def test_convert_refused_file_writes_nothing(tmp_path):
    needs_ezc3d()
    with pytest.raises(TrialFormatError, match="SGI/MIPS"):
        convert(fixture("walk_sgi_int.c3d"), tmp_path / "s.csv")
    assert list(tmp_path.iterdir()) == []


def test_convert_bad_output_name(tmp_path):
    with pytest.raises(ParameterError, match=".analog"):
        convert(EXAMPLES / "glide.csv", tmp_path / "x.analog.csv")
