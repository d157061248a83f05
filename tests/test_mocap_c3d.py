"""C3D reading (skatesim.io.c3d) against the real third-party samples, and its errors.

Each test of a real sample (``real_sample``, read from ../shared/data/mocap_samples) has a
twin on the project's own fixture files in tests/data (made by tests/data/make_fixtures.py),
which runs everywhere; the real-sample test is skipped, with the reason, only where the
samples are absent (e.g. CI's clone)."""

from __future__ import annotations

import copy
import struct
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from skatesim.errors import (MissingSignalError, ParameterError, SkatesimError,
                             SkatesimWarning, TrialFormatError, UnitsError)

SAMPLES = Path(__file__).resolve().parents[2] / "shared" / "data" / "mocap_samples"
DATA = Path(__file__).resolve().parent / "data"

pytest.importorskip("ezc3d", reason="ezc3d is not installed (pip install 'ezc3d>=1.7,<1.8')")

from skatesim.io.c3d import frame_matrix, read_c3d  # noqa: E402
from skatesim.io.mapping import apply_mapping, read_mapping  # noqa: E402

SAMPLE01 = ["Sample01_Eb015pi.c3d", "Sample01_Eb015pr.c3d", "Sample01_Eb015vi.c3d",
            "Sample01_Eb015vr.c3d"]


WALK = ["walk_pc_int.c3d", "walk_pc_real.c3d", "walk_dec_int.c3d", "walk_dec_real.c3d"]


def sample(name: str) -> Path:
    """A third-party sample; only for tests marked ``real_sample`` (skipped when absent)."""
    return SAMPLES / name


def fixture(name: str) -> Path:
    """A fixture file of tests/data (always there)."""
    p = DATA / name
    assert p.is_file(), f"{p} is missing: run python tests/data/make_fixtures.py"
    return p


def test_samples_folder_resolves_beside_the_project():
    assert SAMPLES == Path(__file__).resolve().parents[1].parent / "shared" / "data" / "mocap_samples"


# ------------------------------------- checks shared by a real-sample test and its twin
def _check_four_processor_formats(paths, n_points, n_frames):
    """The four processor formats (``paths``, reference first) give the same points in metres."""
    reads = [read_c3d(p) for p in paths]
    ref_trial, ref_analog, ref_info = reads[0].points, reads[0].analog, reads[0].info
    assert ref_info["point_units"] == "mm" and ref_info["point_rate"] == 50.0
    assert ref_info["n_points"] == n_points and ref_info["n_frames"] == n_frames
    assert ref_trial.metadata["conversions"][0] == "position: mm -> m (x 0.001)"
    # metres: a foot marker is within a lab of a few metres, not thousands
    assert np.nanmax(np.abs(ref_trial.to_pandas().drop(columns="time").to_numpy())) < 5.0
    for rec, name in zip(reads[1:], [p.name for p in paths[1:]]):
        trial, analog, info = rec.points, rec.analog, rec.info
        assert trial.columns == ref_trial.columns, name
        assert info["invalid_points"] == ref_info["invalid_points"], name
        for c in trial.columns:
            np.testing.assert_allclose(trial[c], ref_trial[c], atol=1e-4, err_msg=f"{name} {c}")
        np.testing.assert_allclose(analog.to_numpy(), ref_analog.to_numpy(), atol=1e-3, rtol=1e-5)
        assert [e["label"] for e in info["events"]] == ["RIC", "RHS", "RTO"]


def _check_raw_points_agree(paths, has_invalid=False):
    """ezc3d's raw points (m) of ``paths`` agree, NaN (invalid) frames included;
    ``has_invalid``: also require the first file to have invalid frames."""
    import ezc3d

    pts = [ezc3d.c3d(str(p))["data"]["points"][:3] * 0.001 for p in paths]
    if has_invalid:
        assert np.isnan(pts[0]).any()
    for p in pts[1:]:
        np.testing.assert_array_equal(np.isnan(p), np.isnan(pts[0]))
        np.testing.assert_allclose(p, pts[0], atol=1e-4, equal_nan=True)


def _check_invalid_points(path, n_invalid):
    """LFT1's ``n_invalid`` invalid frames are kept as NaN (the marker is not dropped), tabulated
    in ``info["gaps"]``, and ``trial.fill_gaps`` bridges them afterwards."""
    import ezc3d

    rec = read_c3d(path)
    trial, info = rec.points, rec.info
    assert info["invalid_points"]["LFT1"] == n_invalid
    assert "dropped_points" not in info and "lft1_x" in trial
    raw_invalid = np.isnan(ezc3d.c3d(str(path))["data"]["points"][0, info["point_labels"].index("LFT1")])
    np.testing.assert_array_equal(np.isnan(trial["lft1_x"]), raw_invalid)
    assert raw_invalid.sum() == n_invalid
    rows = [g for g in info["gaps"] if g["signal"] == "lft1"]
    assert sum(g["samples"] for g in rows) == n_invalid
    assert any("fill_gaps" in w for w in trial.metadata["warnings"])
    interior = [g for g in rows if g["where"] == "interior"]
    if interior:  # the fixture's gap is interior; Sample01's are at the ends
        filled = trial.fill_gaps(max(g["duration"] for g in interior))
        assert np.isfinite(filled["lft1_x"]).sum() == trial.n_samples - sum(
            g["samples"] for g in rows if g["where"] != "interior")


def _check_analog_scale_offset_and_gen_scale(path, n_channels, n_frames, nonzero=False):
    """First analog sub-frame of the PC integer file ``path`` decoded by hand equals ezc3d's
    value; ``nonzero``: also require every decoded value to be non-zero."""
    import ezc3d

    raw = path.read_bytes()
    head = struct.unpack("<256H", raw[:512])
    n_points, start = head[1], head[8]
    off = (start - 1) * 512 + n_points * 4 * 2
    words = np.frombuffer(raw[off:off + 2 * n_channels], "<i2").astype(float)
    c = ezc3d.c3d(str(path))
    a = c["parameters"]["ANALOG"]
    expect = ((words - a["OFFSET"]["value"][:n_channels]) * a["SCALE"]["value"][:n_channels]
              * a["GEN_SCALE"]["value"][0])
    if nonzero:
        assert np.all(expect != 0.0)
    np.testing.assert_allclose(c["data"]["analogs"][0, :n_channels, 0], expect, rtol=1e-6)
    # and read_c3d adds only the unit conversion (ntmm -> N m)
    rec = read_c3d(path)
    analog, info = rec.analog, rec.info
    np.testing.assert_allclose(analog["fz1"].iloc[0], expect[2], rtol=1e-6)
    np.testing.assert_allclose(analog["mx1"].iloc[0], expect[3] * 0.001, rtol=1e-6)
    assert info["analog_units"][:6] == ["N", "N", "N", "N m", "N m", "N m"]
    assert info["analog_rate"] == 200.0 and len(analog) == 4 * n_frames
    np.testing.assert_allclose(np.diff(analog["time"].to_numpy()), 1 / 200.0)


def _check_sgi_refused(path):
    """An SGI/MIPS file is refused with a message naming it and the supported formats."""
    with pytest.raises(TrialFormatError) as err:
        read_c3d(path)
    msg = str(err.value)
    assert str(path) in msg and "SGI/MIPS" in msg and "not support" in msg
    assert "PC (Intel) or DEC" in msg


def _check_readable_format(path, ref_path, n_points):
    """``path`` reads (mm, 50 Hz, ``n_points`` points) to the same points as ``ref_path``."""
    rec = read_c3d(path)
    trial, info = rec.points, rec.info
    assert (info["n_points"] == n_points and info["point_rate"] == 50.0
            and info["point_units"] == "mm")
    ref = read_c3d(ref_path).points
    assert trial.columns == ref.columns
    for c in trial.columns:
        np.testing.assert_allclose(trial[c], ref[c], atol=1e-3)


def _check_points_analogs_rates_and_events(path, n_points, n_frames, n_analog, analog_shape,
                                           labels, contexts=None):
    """A Qualisys-style file: 200 Hz points, 2000 Hz analogs, first frame 704, events ``labels``
    (and, if given, their ``contexts``) within the trial, file axes kept."""
    rec = read_c3d(path)
    trial, analog, info = rec.points, rec.analog, rec.info
    assert (info["n_points"] == n_points and info["point_rate"] == 200.0
            and info["n_frames"] == n_frames)
    assert info["analog_rate"] == 2000.0 and len(info["analog_labels"]) == n_analog
    assert analog.shape == analog_shape and list(analog.columns[:2]) == ["time", "fp1_fx"]
    assert info["first_frame"] == 704
    np.testing.assert_allclose(trial.time[0], 704 / 200.0)
    np.testing.assert_allclose(analog["time"].iloc[0], trial.time[0])
    assert [e["label"] for e in info["events"]] == labels
    if contexts is not None:
        assert [e["context"] for e in info["events"]] == contexts
    times = [e["time"] for e in info["events"]]
    assert trial.time[0] <= min(times) and max(times) <= trial.time[-1]
    assert "l_ias_x" in trial and trial.metadata["markers"]["L_IAS"] == "l_ias"
    assert info["frame"].startswith("file axes, not converted")
    assert "frame" not in trial.metadata  # the file's axes are not claimed to be the project frame


def _check_force_platform_analog_channels(path):
    rec = read_c3d(path)
    trial, analog, info = rec.points, rec.analog, rec.info
    assert info["analog_rate"] == 1000.0 and info["point_rate"] == 250.0
    assert analog.shape == (8, 17) and set(info["analog_units"]) == {"N"}
    assert trial.n_samples == 2
    assert np.all(np.isfinite(analog.to_numpy()))


def _check_frame_conversion_and_mapping(path, missing_match):
    ref = read_c3d(path).points
    rec = read_c3d(path, frame="x=-y,y=x,z=z", mapping={"L_IAS": "l_asis", "r_ias": "r_asis"})
    conv, info = rec.points, rec.info
    np.testing.assert_allclose(conv["l_asis_x"], -ref["l_ias_y"])
    np.testing.assert_allclose(conv["l_asis_y"], ref["l_ias_x"])
    assert "r_asis_z" in conv and conv.metadata["frame"] == "x forward, y left, z up"
    assert any(c.startswith("frame:") for c in info["conversions"])
    with pytest.raises(ParameterError, match="reflection"):
        frame_matrix("x=y,y=x,z=z")
    with pytest.raises(ParameterError, match="unknown frame"):
        read_c3d(path, frame="sideways")
    with pytest.raises(ParameterError, match=missing_match):
        read_c3d(path, mapping={"RKNE": "r_knee"})


def _check_mapping_file_through_read_c3d(path, tmp_path):
    m = tmp_path / "lab.csv"
    m.write_text("marker,landmark\n# pelvis\nL_IAS,l_asis\nR_IAS,r_asis\n")
    rec = read_c3d(path, mapping=m)
    assert rec.info["landmarks"][0] == "l_asis" and "r_asis_x" in rec.points


# ------------------------------------------------------ tests on the third-party samples
@pytest.mark.real_sample(*SAMPLE01,
                         twin="test_walk_four_processor_formats_give_the_same_points_in_metres")
def test_sample01_four_processor_formats_give_the_same_points_in_metres():
    _check_four_processor_formats([sample(n) for n in SAMPLE01], n_points=26, n_frames=450)


@pytest.mark.real_sample(*SAMPLE01, twin="test_walk_raw_points_agree_including_invalid_frames")
def test_sample01_raw_points_agree_including_invalid_frames():
    _check_raw_points_agree([sample(n) for n in SAMPLE01])


@pytest.mark.real_sample(SAMPLE01[0],
                         twin="test_walk_invalid_points_are_reported_and_dropped_or_refused")
def test_invalid_points_are_reported_and_dropped_or_refused():
    _check_invalid_points(sample(SAMPLE01[0]), 30)


@pytest.mark.real_sample("Sample01_Eb015pi.c3d",
                         twin="test_walk_ezc3d_applies_analog_scale_offset_and_gen_scale")
def test_ezc3d_applies_analog_scale_offset_and_gen_scale():
    """First analog sub-frame of the PC integer file decoded by hand equals ezc3d's value."""
    _check_analog_scale_offset_and_gen_scale(sample("Sample01_Eb015pi.c3d"), n_channels=16,
                                             n_frames=450)


@pytest.mark.real_sample("Sample02_sgi_int.c3d", "Sample02_sgi_real.c3d",
                         twin="test_walk_sgi_files_are_refused_with_a_clear_message")
@pytest.mark.parametrize("name", ["Sample02_sgi_int.c3d", "Sample02_sgi_real.c3d"])
def test_sgi_files_are_refused_with_a_clear_message(name):
    _check_sgi_refused(sample(name))


@pytest.mark.real_sample("Sample02_dec_int.c3d", "Sample02_dec_real.c3d", "Sample02_pc_int.c3d",
                         "Sample02_pc_real.c3d", twin="test_walk_readable_formats")
@pytest.mark.parametrize("name", ["Sample02_dec_int.c3d", "Sample02_dec_real.c3d",
                                  "Sample02_pc_int.c3d", "Sample02_pc_real.c3d"])
def test_sample02_readable_formats(name):
    _check_readable_format(sample(name), sample("Sample02_pc_real.c3d"), n_points=36)


@pytest.mark.real_sample("ezc3d_Qualisys.c3d", twin="test_lab_points_analogs_rates_and_events")
def test_qualisys_points_analogs_rates_and_events():
    _check_points_analogs_rates_and_events(
        sample("ezc3d_Qualisys.c3d"), n_points=55, n_frames=340, n_analog=69,
        analog_shape=(3400, 70),
        labels=["LHS", "RTO", "RHS", "LTO", "LHS", "RTO", "RHS"])


@pytest.mark.real_sample("ezc3d_FP_Type3.c3d", twin="test_forceplate_fixture_analog_channels")
def test_force_platform_file_analog_channels():
    _check_force_platform_analog_channels(sample("ezc3d_FP_Type3.c3d"))


@pytest.mark.real_sample("ezc3d_Qualisys.c3d", twin="test_lab_frame_conversion_and_mapping")
def test_frame_conversion_and_mapping():
    _check_frame_conversion_and_mapping(sample("ezc3d_Qualisys.c3d"),
                                        r"ezc3d_Qualisys\.c3d.*'RKNE'.*does not have")


@pytest.mark.real_sample("ezc3d_Qualisys.c3d", twin="test_lab_mapping_file_through_read_c3d")
def test_mapping_file_through_read_c3d(tmp_path):
    _check_mapping_file_through_read_c3d(sample("ezc3d_Qualisys.c3d"), tmp_path)


# -------------------------------------------- twins on the fixture files (always run)
def test_walk_four_processor_formats_give_the_same_points_in_metres():
    _check_four_processor_formats([fixture(n) for n in WALK], n_points=5, n_frames=30)


def test_walk_raw_points_agree_including_invalid_frames():
    _check_raw_points_agree([fixture(n) for n in WALK], has_invalid=True)


def test_walk_invalid_points_are_reported_and_dropped_or_refused():
    _check_invalid_points(fixture(WALK[0]), 3)


def test_walk_ezc3d_applies_analog_scale_offset_and_gen_scale():
    """First analog sub-frame of the PC integer fixture decoded by hand equals ezc3d's value."""
    _check_analog_scale_offset_and_gen_scale(fixture("walk_pc_int.c3d"), n_channels=8,
                                             n_frames=30, nonzero=True)


@pytest.mark.parametrize("name", ["walk_sgi_int.c3d", "walk_sgi_real.c3d"])
def test_walk_sgi_files_are_refused_with_a_clear_message(name):
    _check_sgi_refused(fixture(name))


@pytest.mark.parametrize("name", WALK)
def test_walk_readable_formats(name):
    _check_readable_format(fixture(name), fixture("walk_pc_real.c3d"), n_points=5)


def test_lab_points_analogs_rates_and_events():
    _check_points_analogs_rates_and_events(
        fixture("lab_qualisys.c3d"), n_points=6, n_frames=20, n_analog=8, analog_shape=(200, 9),
        labels=["LHS", "RTO", "RHS", "LTO"], contexts=["Left", "Right", "Right", "Left"])


def test_forceplate_fixture_analog_channels():
    _check_force_platform_analog_channels(fixture("forceplate.c3d"))


def test_lab_frame_conversion_and_mapping():
    _check_frame_conversion_and_mapping(fixture("lab_qualisys.c3d"),
                                        r"lab_qualisys\.c3d.*'RKNE'.*does not have")


def test_lab_mapping_file_through_read_c3d(tmp_path):
    _check_mapping_file_through_read_c3d(fixture("lab_qualisys.c3d"), tmp_path)


# ------------------------------------------------------------- synthetic errors
def _fake(monkeypatch, mutate):
    import ezc3d

    real = ezc3d.c3d(str(fixture("forceplate.c3d")))
    d = {"header": copy.deepcopy(dict(real["header"])),
         "parameters": copy.deepcopy(dict(real["parameters"])),
         "data": {k: np.array(v) if not isinstance(v, dict) else v for k, v in real["data"].items()}}
    mutate(d)
    fake = types.SimpleNamespace(c3d=lambda p: d, __version__="1.7.x")
    monkeypatch.setattr("skatesim.io.c3d._import_ezc3d", lambda where: fake)
    return fixture("forceplate.c3d")


def test_unknown_point_units(monkeypatch):
    def mut(d):
        d["parameters"]["POINT"]["UNITS"]["value"] = ["inch"]
    path = _fake(monkeypatch, mut)
    with pytest.raises(UnitsError, match=r"forceplate\.c3d.*POINT:UNITS is 'inch'.*units='mm'"):
        read_c3d(path)
    assert read_c3d(path, units="mm").info["point_units"] == "mm"


def test_mismatched_rates_cost_the_analogs_not_the_points(monkeypatch):
    def mut(d):
        d["parameters"]["ANALOG"]["RATE"]["value"] = np.array([900.0])
    path = _fake(monkeypatch, mut)
    with pytest.warns(SkatesimWarning, match=r"analog.*left out.*900 Hz.*250 Hz"):
        rec = read_c3d(path)
    assert rec.analog is None and rec.forces is None
    assert rec.points.n_samples == 2 and "lpsis_x" in rec.points
    assert "900" in rec.info["analog_dropped"] and "250" in rec.info["analog_dropped"]


def test_point_rate_disagrees_with_header(monkeypatch):
    def mut(d):
        d["parameters"]["POINT"]["RATE"]["value"] = np.array([100.0])
    with pytest.raises(TrialFormatError, match="mismatched rates: POINT:RATE is 100"):
        read_c3d(_fake(monkeypatch, mut))


def test_missing_point_group(monkeypatch):
    def mut(d):
        del d["parameters"]["POINT"]
    with pytest.raises(TrialFormatError, match=r"forceplate\.c3d: .*no POINT group"):
        read_c3d(_fake(monkeypatch, mut))


def test_missing_ezc3d_gives_install_hint(monkeypatch):
    monkeypatch.setitem(sys.modules, "ezc3d", None)  # makes `import ezc3d` raise ImportError
    with pytest.raises(SkatesimError, match=r"pip install \"ezc3d>=1.7,<1.8\""):
        read_c3d(fixture("forceplate.c3d"))


def test_importing_skatesim_io_does_not_import_ezc3d():
    import subprocess

    code = ("import sys, skatesim, skatesim.io, skatesim.io.c3d, skatesim.io.mocap; "
            "print('ezc3d' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_missing_file():
    with pytest.raises(TrialFormatError, match="not found"):
        read_c3d("/nonexistent/x.c3d")


# ------------------------------------------------------------------ mapping
def test_read_mapping_json_and_csv(tmp_path):
    j = tmp_path / "m.json"
    j.write_text('{"RKNE": "r_knee", "RANK": "r_ankle"}')
    assert read_mapping(j) == {"RKNE": "r_knee", "RANK": "r_ankle"}
    c = tmp_path / "m.txt"
    c.write_text("RKNE\tr_knee\n\nRANK\tr_ankle\n")
    assert read_mapping(c) == {"RKNE": "r_knee", "RANK": "r_ankle"}


@pytest.mark.parametrize("text,suffix,match", [
    ('{"RKNE": "r knee"}', ".json", "landmark name 'r knee'"),
    ('{"RKNE": "r_knee", "RKNE": "x"}', ".json", "more than once"),
    ('["RKNE"]', ".json", "must be an object"),
    ("{bad", ".json", "not valid JSON at line 1"),
    ("RKNE,r_knee\nRKJC,r_knee\n", ".csv", "line 2: markers 'RKNE' and 'RKJC' are both mapped"),
    ("RKNE,r_knee,extra\n", ".csv", "line 1 has 3 cell"),
    ("# nothing\n", ".csv", "lists no markers"),
])
def test_read_mapping_errors(tmp_path, text, suffix, match):
    p = tmp_path / f"m{suffix}"
    p.write_text(text)
    with pytest.raises(TrialFormatError, match=match) as err:
        read_mapping(p)
    assert str(p) in str(err.value)


def test_apply_mapping_errors():
    labels = ["RKNE ", "R-Ankle", "rkne2"]
    assert apply_mapping(labels, {"rkne": "r_knee"}) == ["r_knee", "r_ankle", "rkne2"]
    with pytest.raises(ParameterError, match="'LKNE'.*does not have.*RKNE, R-Ankle"):
        apply_mapping(labels, {"LKNE": "l_knee"}, where="t.c3d")
    with pytest.raises(TrialFormatError, match="both become landmark 'r_ankle'"):
        apply_mapping(labels, {"RKNE": "r_ankle"})
    with pytest.raises(MissingSignalError, match="l_hip.*add the lab's marker names"):
        apply_mapping(labels, required=["l_hip"])
    with pytest.raises(TrialFormatError, match="not found"):
        read_mapping("/nonexistent/map.json")
