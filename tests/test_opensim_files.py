"""OpenSim text files: TRC time bases and duplicate labels, MOT/STO tables, GRF force files, bad files.

Every file here is written by the test itself (tmp_path) from values the test
chooses; expected values come from those values or from an independent
derivation (a rotation matrix built from cos/sin), never from the reader.
"""

from pathlib import Path

import numpy as np
import pytest

from skatesim.errors import ParameterError, SkatesimWarning, TrialFormatError, UnitsError
from skatesim.io.opensim import (
    is_grf_file,
    is_grf_table,
    read_mot,
    read_opensim_forces,
)
from skatesim.io.timebase import cell_decimals, printed_tolerance
from skatesim.io.trc import read_trc

DATA = Path(__file__).resolve().parent / "data"
SHARED = Path(__file__).resolve().parents[2] / "shared" / "data" / "mocap_samples"


# ---------------------------------------------------------------- writers
def trc_text(times, markers=("RKNE", "LKNE"), rate=60, frames=None, delim="\t", units="mm",
             values=None):
    """TRC text with the time cells exactly as given (strings) and simple linear tracks."""
    n = len(times)
    frames = list(range(1, n + 1)) if frames is None else frames
    lines = [
        delim.join(["PathFileType", "4", "(X/Y/Z)", "t.trc"]),
        delim.join(["DataRate", "CameraRate", "NumFrames", "NumMarkers", "Units",
                    "OrigDataRate", "OrigDataStartFrame", "OrigNumFrames"]),
        delim.join([str(rate), str(rate), str(n), str(len(markers)), units, str(rate), "1",
                    str(n)]),
        delim.join(["Frame#", "Time"] + [c for m in markers for c in (m, "", "")]),
        delim.join(["", ""] + [f"{a}{i + 1}" for i in range(len(markers)) for a in "XYZ"]),
        "",
    ]
    for i in range(n):
        vals = values[i] if values is not None else [
            100.0 * (m + 1) + 2.0 * i + a for m in range(len(markers)) for a in range(3)]
        lines.append(delim.join([str(frames[i]), times[i]] + [f"{v:.4f}" for v in vals]))
    return "\n".join(lines) + "\n"


def write(tmp_path, name, text, encoding="utf-8"):
    p = tmp_path / name
    p.write_bytes(text.encode(encoding) if isinstance(text, str) else text)
    return p


def times_3dec(n, rate=60):
    """OpenSim tutorial style: i / rate printed with 3 decimals (0.017, 0.033, 0.050, ...)."""
    return [f"{i / rate:.3f}" for i in range(n)]


GRF_ORDER = (  # OpenSim's Gait2354 subject01_walk1_grf.mot column order
    ["ground_force_v" + a for a in "xyz"] + ["ground_force_p" + a for a in "xyz"]
    + ["1_ground_force_v" + a for a in "xyz"] + ["1_ground_force_p" + a for a in "xyz"]
    + ["ground_torque_" + a for a in "xyz"] + ["1_ground_torque_" + a for a in "xyz"]
)


def grf_values(n, seed=3):
    """Plausible two-plate GRF values (OpenSim axes: y up), one column per GRF_ORDER name."""
    rng = np.random.default_rng(seed)
    cols = {}
    for pre, fz in (("", 700.0), ("1_", 350.0)):
        cols[pre + "ground_force_vx"] = rng.normal(0.0, 80.0, n)
        cols[pre + "ground_force_vy"] = fz + rng.normal(0.0, 30.0, n)  # vertical
        cols[pre + "ground_force_vz"] = rng.normal(40.0, 20.0, n)  # to the right
        cols[pre + "ground_force_px"] = 0.2 + 0.5 * np.linspace(0, 1, n)
        cols[pre + "ground_force_py"] = np.zeros(n)
        cols[pre + "ground_force_pz"] = (0.1 if pre else -0.1) + rng.normal(0.0, 0.01, n)
        cols[pre + "ground_torque_x"] = np.zeros(n)
        cols[pre + "ground_torque_y"] = rng.normal(0.0, 3.0, n)  # free moment about vertical
        cols[pre + "ground_torque_z"] = np.zeros(n)
    return cols


def mot_text(columns, values, times, name="walk_grf.mot", delim="\t", extra_header=()):
    lines = [name, "version=1", f"nRows={len(times)}", f"nColumns={len(columns) + 1}",
             "inDegrees=yes", *extra_header, "endheader", delim.join(["time", *columns])]
    for i, t in enumerate(times):
        lines.append(delim.join([t] + [f"{values[c][i]:.6f}" for c in columns]))
    return "\n".join(lines) + "\n"


def rotation_x(angle):
    """Right-handed rotation about x by `angle` rad."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


# ------------------------------------------------------------- time bases
def test_printed_precision_of_cells():
    assert [cell_decimals(c) for c in ("0.017", "2", "-1.50", "1.5e-03", "1.5E3")] == [3, 0, 2, 4, -2]
    # a stripped "1" between 3-decimal neighbours is known to 0.001 s, not to 1 s
    np.testing.assert_allclose(printed_tolerance(["0.983", "1", "1.017"]), [5e-4, 5e-4, 5e-4])


def test_60hz_trc_with_3_decimal_times_gets_the_exact_time_base(tmp_path):
    cells = times_3dec(150)
    # the printed steps really are irregular (0.016 / 0.017 s): a step check would refuse them
    steps = np.diff([float(c) for c in cells])
    assert steps.min() == pytest.approx(0.016) and steps.max() == pytest.approx(0.017)
    tr = read_trc(write(tmp_path, "tut.trc", trc_text(cells)), frame="project")
    assert np.max(np.abs(tr.time - np.arange(150) / 60.0)) <= 1e-12
    assert tr.metadata["sample_rate"] == 60.0
    assert tr.metadata["time_base"] == ("rebuilt from header DataRate 60 Hz; file times printed "
                                        "to 0.001 s")
    assert tr.metadata["first_frame"] == 1 and tr.metadata["delimiter"] == "tab"
    assert tr.metadata["gaps"] == [] and not tr.has_gaps
    # mm -> m on a linear track: RKNE x of frame i is 100 + 2 i mm
    np.testing.assert_allclose(tr["rkne_x"], (100.0 + 2.0 * np.arange(150)) / 1000.0)


def test_trc_starting_off_zero_keeps_its_grid(tmp_path):
    cells = [f"{(i + 30) / 60:.3f}" for i in range(40)]  # starts at 0.500
    tr = read_trc(write(tmp_path, "late.trc", trc_text(cells, frames=list(range(31, 71)))))
    assert np.max(np.abs(tr.time - (np.arange(40) + 30) / 60.0)) <= 1e-12
    assert tr.metadata["first_frame"] == 31


def test_dropped_frame_is_refused_naming_the_lines(tmp_path):
    cells = times_3dec(60)
    del cells[20]  # frame 21 (t = 0.333 s) missing; the Frame# column renumbered
    path = write(tmp_path, "drop.trc", trc_text(cells))
    with pytest.raises(TrialFormatError) as err:
        read_trc(path)
    msg = str(err.value)
    # data start on line 7: row 20 (0-based 19) is line 26, the next row line 27
    assert "dropped frame" in msg and "between lines 26 and 27" in msg and "1 frame(s) missing" in msg
    assert "\n" not in msg


def test_gap_in_frame_numbers_is_a_dropped_frame(tmp_path):
    cells = times_3dec(30)
    del cells[10]
    frames = list(range(1, 11)) + list(range(12, 31))
    with pytest.raises(TrialFormatError, match=r"Frame# jumps from 10 to 12 \(1 frame\(s\) dropped\) "
                                               r"between lines 16 and 17"):
        read_trc(write(tmp_path, "fr.trc", trc_text(cells, frames=frames)))


def test_jitter_above_the_printed_precision_is_refused(tmp_path):
    # 4 decimals claim 0.0001 s precision; one time 0.0004 s late is off the 60 Hz grid
    cells = [f"{i / 60:.4f}" for i in range(60)]
    cells[25] = f"{25 / 60 + 0.0004:.4f}"
    with pytest.raises(TrialFormatError, match=r"irregular sampling at line 32: .*printed to 0.0001 s"):
        read_trc(write(tmp_path, "jit.trc", trc_text(cells)))
    # the same 3-decimal rounding printed with a 4th zero digit now claims more than it has
    padded = [f"{float(c):.4f}" for c in times_3dec(60)]
    with pytest.raises(TrialFormatError, match="irregular sampling"):
        read_trc(write(tmp_path, "pad.trc", trc_text(padded)))
    # ... unless the user allows clock jitter of a fraction of a period
    tr = read_trc(write(tmp_path, "pad2.trc", trc_text(padded)), max_jitter=0.05)
    assert np.max(np.abs(tr.time - np.arange(60) / 60.0)) <= 1e-12
    with pytest.raises(ParameterError, match="max_jitter"):
        read_trc(write(tmp_path, "pad3.trc", trc_text(padded)), max_jitter=2.0)


def test_wrong_data_rate_is_refused(tmp_path):
    with pytest.raises(TrialFormatError, match="DataRate 50 Hz disagrees with column 'Time'"):
        read_trc(write(tmp_path, "r.trc", trc_text(times_3dec(60), rate=50)))


# -------------------------------------------------------- TRC labels/gaps
def test_duplicate_marker_names_are_made_unique_with_a_warning(tmp_path):
    text = trc_text(times_3dec(10), markers=("RKNE", "LKNE", "RKNE"))
    with pytest.warns(SkatesimWarning, match="duplicate marker name.*RKNE -> RKNE_2"):
        tr = read_trc(write(tmp_path, "dup.trc", text), frame="project")
    assert tr.columns == ["rkne_x", "rkne_y", "rkne_z", "lkne_x", "lkne_y", "lkne_z",
                          "rkne_2_x", "rkne_2_y", "rkne_2_z"]
    assert tr.metadata["renamed_labels"] == [[2, "RKNE", "RKNE_2"]]
    assert any("RKNE -> RKNE_2" in w for w in tr.metadata["warnings"])
    # the third marker's own values, not the first's: marker 3 x of frame 0 is 300 mm
    assert tr["rkne_2_x"][0] == pytest.approx(0.3) and tr["rkne_x"][0] == pytest.approx(0.1)


def test_empty_and_nan_cells_are_gaps_per_marker(tmp_path):
    vals = [[100.0 + i, 200.0, 300.0, 400.0, 500.0 + i, 600.0] for i in range(12)]
    text = trc_text(times_3dec(12), values=vals).splitlines()
    for row in (10, 11, 12):  # frames 4-6 of LKNE Y empty (data rows start on line 7)
        cells = text[row].split("\t")
        cells[6] = ""
        text[row] = "\t".join(cells)
    cells = text[17].split("\t")
    cells[2] = "NaN"  # RKNE X of the last frame
    text[17] = "\t".join(cells)
    with pytest.warns(SkatesimWarning, match="2 gap"):
        tr = read_trc(write(tmp_path, "gap.trc", "\n".join(text) + "\n"), frame="project")
    gaps = {g["signal"]: g for g in tr.metadata["gaps"]}
    assert gaps["lkne"]["samples"] == 3 and gaps["lkne"]["where"] == "interior"
    assert gaps["lkne"]["t_start"] == pytest.approx(4 / 60)
    assert gaps["rkne"]["where"] == "end"
    assert np.isnan(tr["lkne_y"][4:7]).all() and np.isfinite(tr["lkne_x"]).all()
    with pytest.warns(SkatesimWarning):
        filled = read_trc(write(tmp_path, "gap2.trc", "\n".join(text) + "\n"), frame="project",
                          fill_gaps=0.1)
    # LKNE Y is 500 + i mm: a linear track, so interpolation gives the dropped values back
    np.testing.assert_allclose(filled["lkne_y"][4:7], (500.0 + np.arange(4, 7)) / 1000.0)
    assert np.isnan(filled["rkne_x"][-1])  # an end gap is never filled


# --------------------------------------------------------------- MOT / STO
def test_mot_rate_is_derived_from_the_times(tmp_path):
    cols = ["knee_angle_r", "pelvis_tx"]
    vals = {"knee_angle_r": np.linspace(0, 60, 90), "pelvis_tx": np.linspace(0, 1, 90)}
    path = write(tmp_path, "ik.mot", mot_text(cols, vals, times_3dec(90), name="Coordinates"))
    table, header = read_mot(path)
    assert header["sample_rate"] == 60.0 and header["kind"] == "coordinates"
    assert "60 Hz" in header["time_base"] and "nRows" in header["time_base"]
    assert "not converted" in header["coordinates_note"] and "degrees" in header["coordinates_note"]
    assert table["knee_angle_r"].iloc[-1] == pytest.approx(60.0)
    np.testing.assert_array_equal(table["time"], [float(c) for c in times_3dec(90)])  # as written
    assert not is_grf_file(path)
    with pytest.raises(TrialFormatError, match="joint-coordinate file.*read_mot"):
        read_opensim_forces(path)


def test_irregular_sto_is_read_without_a_rate(tmp_path):
    t = np.cumsum(np.r_[0.0, np.random.default_rng(5).uniform(0.001, 0.02, 40)])
    cells = [f"{v:.6f}" for v in t]
    path = write(tmp_path, "states.sto", mot_text(["q"], {"q": np.sin(t)}, cells))
    table, header = read_mot(path)
    assert header["sample_rate"] is None and "irregular" in header["time_base"]
    assert len(table) == 41


def test_duplicate_mot_columns_are_renamed(tmp_path):
    vals = {"q": np.arange(5.0)}
    text = mot_text(["q"], vals, times_3dec(5)).replace("time\tq", "time\tq\tq")
    lines = text.splitlines()
    lines = lines[:7] + [ln + "\t9" for ln in lines[7:]]
    with pytest.warns(SkatesimWarning, match="q -> q_2"):
        table, header = read_mot(write(tmp_path, "d.mot", "\n".join(lines) + "\n"))
    assert list(table.columns) == ["time", "q", "q_2"] and header["renamed_labels"] == [["q", "q_2"]]
    assert (table["q_2"] == 9).all()


@pytest.mark.real_sample("pyomeca_inverse_kin.mot", twin="test_fixture_mot_time_base")
def test_pyomeca_mot_time_base():
    table, header = read_mot(SHARED / "pyomeca_inverse_kin.mot")
    assert header["sample_rate"] == 100.0 and header["delimiter"] == "comma"
    assert header["kind"] == "coordinates" and len(table) == 88


def test_fixture_mot_time_base():
    table, header = read_mot(DATA / "inverse_kin.mot")
    assert header["sample_rate"] == 100.0 and header["delimiter"] == "comma"
    assert header["kind"] == "coordinates" and len(table) == 10
    assert header["notes"][0] == "Units are S.I. units (second, meters, Newtons, ...)"


# --------------------------------------------------------------------- GRF
def test_two_plate_grf_mot_becomes_project_frame_force_signals(tmp_path):
    n = 200
    vals = grf_values(n)
    cells = [f"{i / 600:.6f}" for i in range(n)]  # 600 Hz force plates
    path = write(tmp_path, "subject01_walk1_grf.mot", mot_text(GRF_ORDER, vals, cells))
    assert is_grf_file(path) and is_grf_table(["time", *GRF_ORDER])
    rec = read_opensim_forces(path)
    assert rec.points is None and rec.analog is None
    f = rec.forces
    assert rec.info["force_rate"] == 600.0 and f.metadata["sample_rate"] == 600.0
    assert np.max(np.abs(f.time - np.arange(n) / 600.0)) <= 1e-12
    assert rec.info["n_plates"] == 2
    assert [p["prefix"] for p in rec.info["plates"]] == ["", "1_"]
    # independent rotation: OpenSim (y up, z right) -> project (z up, y left) is +90 deg about x
    R = rotation_x(np.pi / 2)
    for k, pre in ((1, ""), (2, "1_")):
        for kind, stem in (("force", "ground_force_v"), ("cop", "ground_force_p"),
                           ("moment", "ground_torque_")):
            src = np.stack([vals[f"{pre}{stem}{a}"] for a in "xyz"])
            src = np.round(src, 6)  # as printed
            expect = R @ src
            got = np.stack([f[f"plate{k}_{kind}_{a}"] for a in "xyz"])
            np.testing.assert_allclose(got, expect, atol=1e-9)
            # a rotation keeps magnitudes
            np.testing.assert_allclose(np.linalg.norm(got, axis=0), np.linalg.norm(src, axis=0))
    # the vertical force comes out in z; a force to the right (+z OpenSim) points to -y
    np.testing.assert_allclose(f["plate1_force_z"], np.round(vals["ground_force_vy"], 6))
    np.testing.assert_allclose(f["plate2_force_y"], -np.round(vals["1_ground_force_vz"], 6))
    assert np.mean(f["plate1_force_z"]) > 600 and np.mean(f["plate1_force_y"]) < 0
    # COP stays in metres (0.2 .. 0.7 m forward); plate 1 (right foot, z = -0.1) lies to the left?
    # no: OpenSim z = -0.1 is 0.1 m to the LEFT, so project y = +0.1
    assert 0.19 < f["plate1_cop_x"].min() and f["plate1_cop_x"].max() < 0.71
    np.testing.assert_allclose(np.mean(f["plate1_cop_y"]), 0.1, atol=0.005)
    cmap = rec.info["column_map"]
    assert cmap["1_ground_force_vz"] == {"signal": "plate2_force_y", "sign": -1}
    assert cmap["ground_force_vy"] == {"signal": "plate1_force_z", "sign": 1}
    assert cmap["ground_torque_y"] == {"signal": "plate1_moment_z", "sign": 1}
    assert rec.info["units"]["plate1_cop_x"] == "m" and rec.info["units"]["plate2_moment_z"] == "N m"
    assert "x = x_file, y = -z_file, z = y_file" in rec.info["conversions"][0]
    assert rec.info["gaps"] == [] and rec.info["other_columns"] == []
    # frame="project": no rotation
    raw = read_opensim_forces(path, frame="project").forces
    np.testing.assert_allclose(raw["plate1_force_y"], np.round(vals["ground_force_vy"], 6))
    with pytest.raises(ParameterError, match="unknown frame"):
        read_opensim_forces(path, frame="paper")


def test_left_right_prefixes_are_numbered_in_file_order(tmp_path):
    n = 30
    base = grf_values(n, seed=9)
    cols, vals = [], {}
    for side, pre in (("r_", ""), ("l_", "1_")):
        for stem in ("ground_force_v", "ground_force_p"):
            for a in "xyz":
                cols.append(f"{side}{stem}{a}")
                vals[cols[-1]] = base[f"{pre}{stem}{a}"]
    cols.append("extra_signal")
    vals["extra_signal"] = np.ones(n)
    rec = read_opensim_forces(write(tmp_path, "lr.sto", mot_text(cols, vals, times_3dec(n, 100),
                                                                 delim=" ")))
    assert [p["prefix"] for p in rec.info["plates"]] == ["r_", "l_"]
    assert rec.info["delimiter"] == "whitespace" and rec.info["other_columns"] == ["extra_signal"]
    assert "plate1_moment_x" not in rec.forces  # no torque columns in this file
    np.testing.assert_allclose(rec.forces["plate2_force_z"], np.round(base["1_ground_force_vy"], 6))


def test_grf_gaps_incomplete_sets_and_mm_cop(tmp_path):
    n = 40
    vals = grf_values(n)
    cells = [f"{i / 100:.2f}" for i in range(n)]
    text = mot_text(GRF_ORDER, vals, cells).splitlines()
    cells5 = text[7 + 5].split("\t")  # 6 header lines, the column names, then the rows
    cells5[2] = ""  # ground_force_vy of row 5 empty
    text[7 + 5] = "\t".join(cells5)
    with pytest.warns(SkatesimWarning, match="gap"):
        rec = read_opensim_forces(write(tmp_path, "g.mot", "\n".join(text) + "\n"))
    assert [(g["signal"], g["samples"]) for g in rec.info["gaps"]] == [("plate1_force", 1)]
    assert np.isnan(rec.forces["plate1_force_z"][5])
    cols = [c for c in GRF_ORDER if c != "1_ground_force_pz"]
    with pytest.raises(TrialFormatError, match="no 1_ground_force_pz"):
        read_opensim_forces(write(tmp_path, "i.mot", mot_text(cols, vals, cells)))
    mm = dict(vals)
    for pre in ("", "1_"):
        mm[pre + "ground_force_px"] = vals[pre + "ground_force_px"] * 1000
    with pytest.raises(UnitsError, match="millimetres"):
        read_opensim_forces(write(tmp_path, "mm.mot", mot_text(GRF_ORDER, mm, cells)))
    dropped = cells[:10] + cells[11:]
    sub = {c: np.delete(v, 10) for c, v in vals.items()}
    with pytest.raises(TrialFormatError, match="dropped frame.*between lines 17 and 18"):
        read_opensim_forces(write(tmp_path, "dr.mot", mot_text(GRF_ORDER, sub, dropped)))


# ------------------------------------------------------------ bad files
def _mot(**kw):
    vals = {"q": np.arange(5.0)}
    return mot_text(["q"], vals, times_3dec(5), **kw)


BAD_MOT = {
    "no_endheader": (_mot().replace("endheader\n", ""), "no 'endheader' line"),
    "cell_count": (_mot().replace("0.050\t3.000000", "0.050\t3.000000\t7"),
                   "line 11 has 3 cells but the column names .line 7. have 2"),
    "non_numeric": (_mot().replace("0.033\t2.000000", "0.033\tabc"),
                    "line 10, column 'q': 'abc' is not a number"),
    "one_row": ("\n".join(_mot().splitlines()[:8]) + "\n", "1 data row"),
    "no_time": (_mot().replace("time\tq", "t\tq"), "expected 'time'"),
    "trc_as_mot": (trc_text(times_3dec(5)), "looks like a TRC marker file"),
}


@pytest.mark.parametrize("case", sorted(BAD_MOT))
def test_bad_mot_files_get_one_clear_line(tmp_path, case):
    text, pattern = BAD_MOT[case]
    with pytest.raises(TrialFormatError, match=pattern) as err:
        read_mot(write(tmp_path, f"{case}.mot", text))
    assert "\n" not in str(err.value) and str(tmp_path) in str(err.value)


def test_encodings_bom_latin1_utf16_binary(tmp_path):
    bom = write(tmp_path, "bom.mot", b"\xef\xbb\xbf" + _mot().encode())
    table, header = read_mot(bom)
    assert header["encoding"] == "utf-8-sig" and header["name"] == "walk_grf.mot"
    latin = write(tmp_path, "lat.mot", _mot(extra_header=("Sujet: Ren\xe9e",)), encoding="latin-1")
    with pytest.warns(SkatesimWarning, match="not UTF-8"):
        table, header = read_mot(latin)
    assert header["encoding"] == "cp1252"  # what European Excel writes; a superset of Latin-1's letters
    assert "Sujet: Ren\xe9e" in header["notes"]
    trc_latin = write(tmp_path, "lat.trc", trc_text(times_3dec(6), markers=("Genou\xe9", "K")),
                      encoding="latin-1")
    with pytest.warns(SkatesimWarning, match="not UTF-8"):
        tr = read_trc(trc_latin)
    assert "Genou\xe9" in tr.metadata["markers"]
    u16_table, u16 = read_mot(write(tmp_path, "u16.mot", _mot(), encoding="utf-16"))
    assert u16["encoding"] == "utf-16"
    np.testing.assert_array_equal(u16_table.to_numpy(), read_mot(bom)[0].to_numpy())
    with pytest.raises(TrialFormatError, match="binary content"):
        read_trc(write(tmp_path, "bin.trc", b"\x02P\x00\x00" * 64))
    with pytest.raises(TrialFormatError, match="not found"):
        read_mot(tmp_path / "none.mot")


def test_delimiters_are_detected_and_named(tmp_path):
    semi = read_trc(write(tmp_path, "s.trc", trc_text(times_3dec(8), delim=";")))
    assert semi.metadata["delimiter"] == "semicolon" and semi.n_samples == 8
    comma = read_trc(write(tmp_path, "c.trc", trc_text(times_3dec(8), delim=",")))
    np.testing.assert_array_equal(comma["rkne_x"], semi["rkne_x"])
    # decimal commas in a semicolon export
    text = trc_text(times_3dec(8), delim=";").replace("0.050", "0,050")
    with pytest.raises(TrialFormatError, match="line 10, Time: '0,050'.*decimal comma"):
        read_trc(write(tmp_path, "dc.trc", text))
    # one row written with commas in a tab file
    lines = trc_text(times_3dec(8)).splitlines()
    lines[9] = lines[9].replace("\t", ",")
    with pytest.raises(TrialFormatError, match="line 10 has 1 cell.*comma-separated, the header tab"):
        read_trc(write(tmp_path, "mix.trc", "\n".join(lines) + "\n"))
    spaces = trc_text(times_3dec(8)).replace("\t", " ")
    with pytest.raises(TrialFormatError, match="followed by a space"):
        read_trc(write(tmp_path, "sp.trc", spaces))
    mixed = _mot().splitlines()
    mixed[10] = mixed[10].replace("\t", ",")
    with pytest.raises(TrialFormatError, match="line 11 has 1 cells.*comma-separated.*tab-separated"):
        read_mot(write(tmp_path, "mix.mot", "\n".join(mixed) + "\n"))
    _, header = read_mot(write(tmp_path, "semi.mot", _mot(delim=";")))
    assert header["delimiter"] == "semicolon"
