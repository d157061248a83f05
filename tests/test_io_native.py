"""Tests of the native trial format (skatesim.io.native) and atomic output."""

import json
import math
import os

import numpy as np
import pytest

import skatesim.io as sio
from skatesim.errors import ParameterError, TrialFormatError, UnitsError
from skatesim.io import atomic_output_dir, read_trial, write_bytes_atomic, write_text_atomic, write_trial
from skatesim.trial import Trial

DT = 0.01


def skater(n=301, seed=0):
    """A plausible speed-skating trial in SI units (10 m/s, 100 Hz)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    w = 2 * np.pi * 0.7
    sig = {
        "body_x": 10.0 * t,
        "body_y": 0.4 * np.sin(w * t),
        "skate_l_x": 10.0 * t + 0.1 * rng.standard_normal(n) * 0.01,
        "skate_l_y": 0.3 + 0.4 * np.sin(w * t),
        "skate_l_steer": 0.15 * np.sin(w * t),
        "skate_l_lean": 0.5 * np.cos(w * t),
        "skate_l_normal": 700.0 + 200.0 * np.sin(w * t),
        "skate_l_lateral": 30.0 * np.sin(w * t),
        "skate_l_contact": (np.sin(w * t) > 0).astype(float),
    }
    meta = {"discipline": "speed_skating", "mass": 72.5, "height": 1.82,
            "sample_rate": 100.0, "athlete": "A. Skater", "session": "s1", "notes": "test"}
    return Trial(t, sig, metadata=meta, name="lap")


def write_csv(tmp_path, rows, header="time,body_x,body_y", name="run", sidecar=None):
    """Write NAME.csv from a header and rows (lists or strings); optional sidecar dict/str."""
    p = tmp_path / f"{name}.csv"
    lines = [header] + [r if isinstance(r, str) else ",".join(map(str, r)) for r in rows]
    p.write_text("\n".join(lines) + "\n")
    if sidecar is not None:
        text = sidecar if isinstance(sidecar, str) else json.dumps(sidecar)
        (tmp_path / f"{name}.json").write_text(text)
    return p


def regular_rows(n=20, dt=DT, f=lambda t: (2.0 * t, 0.1)):
    return [[repr(round(i * dt, 10)), *map(repr, f(i * dt))] for i in range(n)]


# ----------------------------------------------------------------- round trip
def test_round_trip(tmp_path):
    tr = skater()
    csv_p, json_p = write_trial(tr, tmp_path / "out" / "lap.csv")
    assert csv_p.name == "lap.csv" and json_p.name == "lap.json"
    assert sorted(p.name for p in csv_p.parent.iterdir()) == ["lap.csv", "lap.json"]
    back = read_trial(csv_p)
    assert back.name == "lap" and back.source == str(csv_p)
    assert back.columns == tr.columns
    np.testing.assert_array_equal(back.time, tr.time)
    for c in tr.columns:
        np.testing.assert_array_equal(back[c], tr[c])  # bit-exact
    for k, v in tr.metadata.items():
        assert back.metadata[k] == v
    assert back.metadata["units"] == {"position": "m", "angle": "rad", "force": "N", "time": "s"}
    assert back.metadata["conversions"] == []
    assert "warnings" not in back.metadata
    # the file itself: time first, flags as integers, SI units in the sidecar
    assert csv_p.read_text().splitlines()[0].startswith("time,body_x,")
    side = json.loads(json_p.read_text())
    assert side["units"]["position"] == "m" and side["frame"] == "x forward, y left, z up"
    # a second write/read cycle is stable
    again = read_trial(write_trial(back, tmp_path / "again.csv")[0])
    np.testing.assert_array_equal(again["skate_l_normal"], tr["skate_l_normal"])


def test_no_sidecar_warns_and_assumes_si(tmp_path):
    p = write_csv(tmp_path, regular_rows())
    tr = read_trial(p)
    assert tr.metadata["units"]["position"] == "m"
    assert any("no sidecar" in w and "SI units assumed" in w for w in tr.metadata["warnings"])
    assert tr.n_samples == 20 and tr.sample_rate == pytest.approx(100.0)


def test_io_exports():
    assert set(sio.__all__) == {"read_trial", "write_trial", "atomic_output_dir",
                                "write_text_atomic", "write_bytes_atomic"}


# -------------------------------------------------------------- bad CSV files
def test_missing_file(tmp_path):
    with pytest.raises(TrialFormatError, match="nothere.csv.*not found"):
        read_trial(tmp_path / "nothere.csv")


def test_empty_file(tmp_path):
    p = tmp_path / "empty.csv"
    p.write_text("")
    with pytest.raises(TrialFormatError, match="empty.csv.*empty"):
        read_trial(p)


def test_header_without_time_first(tmp_path):
    p = write_csv(tmp_path, [[0.0, 1.0]], header="body_x,time", name="hdr")
    with pytest.raises(TrialFormatError) as e:
        read_trial(p)
    msg = str(e.value)
    assert "hdr.csv" in msg and "line 1" in msg and "'body_x'" in msg and "move the 'time'" in msg


def test_duplicate_columns(tmp_path):
    p = write_csv(tmp_path, regular_rows(), header="time,body_x,body_x", name="dup")
    with pytest.raises(TrialFormatError) as e:
        read_trial(p)
    msg = str(e.value)
    assert "dup.csv" in msg and "line 1" in msg and "duplicate column name 'body_x'" in msg


def test_non_numeric_cell(tmp_path):
    rows = regular_rows()
    rows[4][2] = "abc"  # data row 5 -> file line 6
    p = write_csv(tmp_path, rows, name="txt")
    with pytest.raises(TrialFormatError) as e:
        read_trial(p)
    msg = str(e.value)
    assert "txt.csv" in msg and "'body_y'" in msg and "line 6" in msg and "'abc'" in msg


def test_ragged_row(tmp_path):
    rows = regular_rows()
    rows[2] = rows[2][:2]
    p = write_csv(tmp_path, rows, name="rag")
    with pytest.raises(TrialFormatError, match=r"rag.csv: line 4 has 2 cells"):
        read_trial(p)


def test_too_few_rows(tmp_path):
    p = write_csv(tmp_path, regular_rows(1), name="one")
    with pytest.raises(TrialFormatError, match="one.csv.*at least 2"):
        read_trial(p)


def test_gaps_are_kept_as_nan_and_tabulated(tmp_path):
    rows = regular_rows()
    rows[3][1] = ""
    rows[4][1] = "nan"
    rows[10][2] = "NaN"
    p = write_csv(tmp_path, rows, name="gap")
    tr = read_trial(p)
    assert np.isnan(tr["body_x"][[3, 4]]).all() and np.isnan(tr["body_y"][10])
    assert np.isfinite(np.delete(tr["body_x"], [3, 4])).all()
    # body_x/body_y are not a full x/y/z triple, so each is tabulated on its own
    gaps = tr.metadata["gaps"]
    assert [(g["signal"], g["samples"], g["where"]) for g in gaps] == [
        ("body_x", 2, "interior"), ("body_y", 1, "interior")]
    assert gaps[0]["t_start"] == pytest.approx(0.03) and gaps[0]["t_end"] == pytest.approx(0.04)
    assert any("2 gap(s) kept as missing values" in w for w in tr.metadata["warnings"])


def test_gaps_of_a_point_are_grouped(tmp_path):
    rows = [[repr(i * DT), repr(2.0 * i * DT), "0.1", "1.0"] for i in range(20)]
    rows[5][2] = ""  # y missing: the point 'body' is missing at that sample
    p = write_csv(tmp_path, rows, header="time,body_x,body_y,body_z", name="pt")
    (g,) = read_trial(p).metadata["gaps"]
    assert g["signal"] == "body" and g["samples"] == 1 and g["t_start"] == pytest.approx(0.05)


def test_infinite_values_are_refused(tmp_path):
    rows = regular_rows()
    rows[10][2] = "inf"
    rows[12][2] = "-inf"
    p = write_csv(tmp_path, rows, name="inf")
    with pytest.raises(TrialFormatError) as e:
        read_trial(p)
    msg = str(e.value)
    assert "inf.csv" in msg and "'body_y'" in msg and "lines 12, 14" in msg and "empty" in msg


def test_gap_filling_is_exact_for_linear_signal(tmp_path):
    rows = regular_rows(30, f=lambda t: (3.0 * t - 1.0, 0.5))
    for i in (10, 11, 12):
        rows[i][1] = ""
    p = write_csv(tmp_path, rows, name="fill")
    tr = read_trial(p, fill_gaps=0.05)
    np.testing.assert_allclose(tr["body_x"], 3.0 * tr.time - 1.0, rtol=0, atol=1e-12)
    (rec,) = tr.metadata["gap_filling"]
    assert rec["signal"] == "body_x" and rec["samples"] == 3 and rec["method"] == "linear"
    assert rec["t_start"] == pytest.approx(0.10) and rec["t_end"] == pytest.approx(0.12)
    assert tr.metadata["gaps"] == [] and not tr.has_gaps


def test_gap_filling_leaves_long_and_edge_gaps(tmp_path):
    rows = regular_rows(30)
    for i in range(10, 20):
        rows[i][1] = ""
    rows[0][2] = ""
    rows[25][2] = ""
    p = write_csv(tmp_path, rows, name="long")
    tr = read_trial(p, fill_gaps=0.05)
    # the 0.11 s interior gap is longer than 0.05 s and the edge gap cannot be bridged
    assert np.isnan(tr["body_x"][10:20]).all() and np.isnan(tr["body_y"][0])
    assert np.isfinite(tr["body_y"][25])  # the short interior gap was filled
    left = {(g["signal"], g["where"]): g for g in tr.metadata["gaps"]}
    assert set(left) == {("body_x", "interior"), ("body_y", "start")}
    assert left[("body_x", "interior")]["duration"] == pytest.approx(0.11)
    assert [r["signal"] for r in tr.metadata["gap_filling"]] == ["body_y"]
    with pytest.raises(ParameterError):
        read_trial(p, fill_gaps=-1.0)


def test_contact_flag_gap_is_allowed(tmp_path):
    rows = [[repr(i * DT), "1" if i < 5 else "0"] for i in range(10)]
    rows[7][1] = ""
    p = write_csv(tmp_path, rows, header="time,skate_l_contact", name="flaggap")
    tr = read_trial(p)
    assert np.isnan(tr["skate_l_contact"][7])
    assert read_trial(p, fill_gaps=0.05)["skate_l_contact"][7] == 0.0


def test_duplicate_and_backwards_time(tmp_path):
    rows = regular_rows()
    rows[5][0] = rows[4][0]
    p = write_csv(tmp_path, rows, name="dupt")
    with pytest.raises(TrialFormatError) as e:
        read_trial(p)
    msg = str(e.value)
    assert "dupt.csv" in msg and "'time'" in msg and "duplicate time stamp" in msg and "lines 6 and 7" in msg

    rows = regular_rows()
    rows[5][0] = "0.01"
    p = write_csv(tmp_path, rows, name="back")
    with pytest.raises(TrialFormatError) as e:
        read_trial(p)
    msg = str(e.value)
    assert "back.csv" in msg and "'time'" in msg and "backwards at line 7" in msg


def test_irregular_sampling(tmp_path):
    rows = regular_rows()
    del rows[8]  # a dropped sample: dt doubles between file lines 9 and 10
    p = write_csv(tmp_path, rows, name="jit")
    with pytest.raises(TrialFormatError) as e:
        read_trial(p)
    msg = str(e.value)
    assert "jit.csv" in msg and "'time'" in msg and "line 10" in msg
    assert "dt = 0.02 s" in msg and "expected 0.01 s" in msg
    assert read_trial(p, max_jitter=1.5).n_samples == 19


def test_contact_flag_must_be_zero_or_one(tmp_path):
    rows = [[repr(i * DT), "1" if i < 5 else "0"] for i in range(10)]
    rows[7][1] = "0.5"
    p = write_csv(tmp_path, rows, header="time,skate_l_contact", name="flag")
    with pytest.raises(TrialFormatError) as e:
        read_trial(p)
    msg = str(e.value)
    assert "flag.csv" in msg and "'skate_l_contact'" in msg and "line 9" in msg and "0.5" in msg


# --------------------------------------------------------------------- sidecar
def test_invalid_json_sidecar(tmp_path):
    p = write_csv(tmp_path, regular_rows(), name="bj", sidecar='{\n  "mass": 70,\n  oops\n}')
    with pytest.raises(TrialFormatError) as e:
        read_trial(p)
    msg = str(e.value)
    assert "bj.json" in msg and "line 3" in msg and "column 3" in msg


@pytest.mark.parametrize("key, value", [("mass", -70), ("height", "tall"), ("sample_rate", 0)])
def test_sidecar_numbers_must_be_positive(tmp_path, key, value):
    p = write_csv(tmp_path, regular_rows(), name="neg", sidecar={key: value})
    with pytest.raises(TrialFormatError, match=f"neg.json.*'{key}' must be a positive number"):
        read_trial(p)


def test_sample_rate_disagreeing(tmp_path):
    p = write_csv(tmp_path, regular_rows(), name="sr", sidecar={"sample_rate": 120})
    with pytest.raises(TrialFormatError, match=r"sr.csv.*sample_rate 120 Hz.*100 Hz"):
        read_trial(p)
    p = write_csv(tmp_path, regular_rows(), name="sr2", sidecar={"sample_rate": 100.5})
    assert read_trial(p).metadata["sample_rate"] == 100.5  # within 1 %


def test_unknown_units(tmp_path):
    p = write_csv(tmp_path, regular_rows(), name="u", sidecar={"units": {"position": "inch"}})
    with pytest.raises(UnitsError) as e:
        read_trial(p)
    assert "u.json" in str(e.value) and "'inch'" in str(e.value) and "m, cm, mm" in str(e.value)
    p = write_csv(tmp_path, regular_rows(), name="u2", sidecar={"units": {"speed": "m/s"}})
    with pytest.raises(UnitsError, match="position, angle, force, time"):
        read_trial(p)


def test_foreign_frame_is_refused(tmp_path):
    p = write_csv(tmp_path, regular_rows(), name="fr", sidecar={"frame": "x forward, y right, z up"})
    with pytest.raises(TrialFormatError, match="fr.json.*not the project frame"):
        read_trial(p)
    p = write_csv(tmp_path, regular_rows(), name="fr2", sidecar={"frame": "X forward; Y left; Z up"})
    assert read_trial(p).metadata["frame"] == "X forward; Y left; Z up"


# ----------------------------------------------------------------------- units
def test_mm_deg_kN_ms_converted_and_recorded(tmp_path):
    tr = skater()
    rows = []
    for i in range(tr.n_samples):
        rows.append([
            repr(float(tr.time[i]) * 1000.0),
            repr(float(tr["body_x"][i]) * 1000.0),
            repr(math.degrees(tr["skate_l_lean"][i])),
            repr(float(tr["skate_l_normal"][i]) / 1000.0),
        ])
    units = {"position": "mm", "angle": "deg", "force": "kN", "time": "ms"}
    p = write_csv(tmp_path, rows, header="time,body_x,skate_l_lean,skate_l_normal", name="conv",
                  sidecar={"units": units, "mass": 72.5, "sample_rate": 100})
    back = read_trial(p)
    np.testing.assert_allclose(back.time, tr.time, atol=1e-12)
    np.testing.assert_allclose(back["body_x"], tr["body_x"], atol=1e-12)
    np.testing.assert_allclose(back["skate_l_lean"], tr["skate_l_lean"], atol=1e-12)
    np.testing.assert_allclose(back["skate_l_normal"], tr["skate_l_normal"], atol=1e-9)
    conv = back.metadata["conversions"]
    assert "position: mm -> m (x 0.001)" in conv
    assert any(c.startswith("angle: deg -> rad (x 0.01745329") for c in conv)
    assert "force: kN -> N (x 1000)" in conv and "time: ms -> s (x 0.001)" in conv
    assert back.metadata["units"] == {"position": "m", "angle": "rad", "force": "N", "time": "s"}


def test_positions_in_mm_labelled_m(tmp_path):
    p = write_csv(tmp_path, regular_rows(f=lambda t: (10000.0 * t, 300.0)), name="mm")
    with pytest.raises(UnitsError) as e:
        read_trial(p)
    msg = str(e.value)
    assert "mm.csv" in msg and "'body_x'" in msg and "'mm' or 'cm'" in msg


def test_angles_in_degrees_labelled_rad(tmp_path):
    rows = [[repr(i * DT), repr(30.0 * math.sin(i / 5))] for i in range(40)]
    p = write_csv(tmp_path, rows, header="time,skate_r_steer", name="deg")
    with pytest.raises(UnitsError) as e:
        read_trial(p)
    msg = str(e.value)
    assert "deg.csv" in msg and "'skate_r_steer'" in msg and '"deg"' in msg


def test_forces_in_kN_labelled_N(tmp_path):
    rows = [[repr(i * DT), repr(0.7 + 0.2 * math.sin(i / 10))] for i in range(300)]
    p = write_csv(tmp_path, rows, header="time,skate_l_normal", name="kn", sidecar={"mass": 70})
    with pytest.raises(UnitsError) as e:
        read_trial(p)
    msg = str(e.value)
    assert "kn.csv" in msg and "'skate_l_normal'" in msg and '"kN"' in msg
    # without mass the check is not applied
    p = write_csv(tmp_path, rows, header="time,skate_l_normal", name="kn2")
    assert read_trial(p).n_samples == 300


def test_time_in_ms_labelled_s(tmp_path):
    rows = [[repr(i * 10.0), "0.0"] for i in range(150)]
    p = write_csv(tmp_path, rows, header="time,body_x", name="ms")
    with pytest.raises(UnitsError) as e:
        read_trial(p)
    msg = str(e.value)
    assert "ms.csv" in msg and "'time'" in msg and '"ms"' in msg


# ---------------------------------------------------------------------- atomic
def test_write_text_and_bytes_atomic(tmp_path):
    p = tmp_path / "a.txt"
    p.write_text("old")
    write_text_atomic(p, "new\n")
    assert p.read_text() == "new\n"
    write_bytes_atomic(tmp_path / "b.bin", b"\x00\x01")
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    assert sorted(os.listdir(tmp_path)) == ["a.txt", "b.bin"]


def test_atomic_output_dir_success_replaces_and_keeps_others(tmp_path):
    out = tmp_path / "results"
    out.mkdir()
    (out / "summary.json").write_text("old")
    (out / "keep.txt").write_text("keep")
    with atomic_output_dir(out) as d:
        assert d.parent == tmp_path and d != out
        (d / "summary.json").write_text("{}")
        (d / "results.csv").write_text("time\n")
        (d / "figs").mkdir()
        (d / "figs" / "f.png").write_bytes(b"png")
        assert (out / "summary.json").read_text() == "old"  # nothing visible yet
    assert (out / "summary.json").read_text() == "{}"
    assert (out / "keep.txt").read_text() == "keep"
    assert (out / "figs" / "f.png").read_bytes() == b"png"
    assert sorted(os.listdir(tmp_path)) == ["results"]  # staging folder removed


def test_atomic_output_dir_failure_leaves_nothing(tmp_path):
    out = tmp_path / "new" / "results"
    with pytest.raises(RuntimeError):
        with atomic_output_dir(out) as d:
            (d / "results.csv").write_text("partial")
            raise RuntimeError("model failed")
    assert os.listdir(tmp_path) == []

    out = tmp_path / "existing"
    out.mkdir()
    (out / "summary.json").write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_output_dir(out) as d:
            (d / "summary.json").write_text("new")
            raise RuntimeError("boom")
    assert os.listdir(tmp_path) == ["existing"]
    assert os.listdir(out) == ["summary.json"] and (out / "summary.json").read_text() == "old"


# ------------------------------------------------------ force plates, spellings
def test_force_plate_columns_have_their_own_kinds():
    from skatesim.columns import unit_of
    from skatesim.io.native import column_kind
    for k in (1, 2, 12):
        for a in "xyz":
            assert (unit_of(f"plate{k}_force_{a}"), column_kind(f"plate{k}_force_{a}")) == ("N", "force")
            assert (unit_of(f"plate{k}_cop_{a}"), column_kind(f"plate{k}_cop_{a}")) == ("m", "position")
            assert (unit_of(f"plate{k}_moment_{a}"), column_kind(f"plate{k}_moment_{a}")) == ("N m", "moment")


@pytest.mark.parametrize("spelling", ["N mm", "Nmm", "n.mm", "N*mm"])
def test_moment_unit_spellings(tmp_path, spelling):
    rows = [[repr(i * DT), repr(5000.0 * math.sin(i / 7))] for i in range(50)]
    p = write_csv(tmp_path, rows, header="time,plate1_moment_x", name="mom",
                  sidecar={"units": {"moment": spelling}})
    tr = read_trial(p)
    np.testing.assert_allclose(tr["plate1_moment_x"], [5.0 * math.sin(i / 7) for i in range(50)], atol=1e-12)
    assert tr.metadata["units"]["moment"] == "N m"
    back = read_trial(write_trial(tr, tmp_path / "w" / "mom.csv")[0])
    np.testing.assert_array_equal(back["plate1_moment_x"], tr["plate1_moment_x"])


def test_moment_in_N_mm_labelled_N_m(tmp_path):
    rows = [[repr(i * DT), repr(300_000.0 * math.sin(i / 7))] for i in range(50)]
    p = write_csv(tmp_path, rows, header="time,plate1_moment_x", name="mom", sidecar={"mass": 70})
    with pytest.raises(UnitsError, match=r"'plate1_moment_x'.*\"N mm\""):
        read_trial(p)


def test_cop_in_mm_labelled_m(tmp_path):
    rows = [[repr(i * DT), repr(100.0 + 300.0 * i / 50)] for i in range(50)]
    p = write_csv(tmp_path, rows, header="time,plate1_cop_x", name="cop")
    with pytest.raises(UnitsError, match=r"centre of pressure.*'mm' or 'cm'"):
        read_trial(p)


def test_plate_shear_force_is_not_checked_as_kN(tmp_path):
    # a small shear force over 3 s is physical; only the vertical channel is checked
    rows = [[repr(i * DT), repr(2.0 * math.sin(i / 9)), repr(700.0 + 50 * math.sin(i / 9))] for i in range(300)]
    p = write_csv(tmp_path, rows, header="time,plate1_force_x,plate1_force_z", name="pl", sidecar={"mass": 70})
    assert read_trial(p).n_samples == 300


def test_speed_range_must_be_two_numbers(tmp_path):
    p = write_csv(tmp_path, regular_rows(), name="sr", sidecar={"speed_range": [5]})
    with pytest.raises(TrialFormatError, match="'speed_range' must be"):
        read_trial(p)


def test_steer_on_a_curve_is_not_taken_for_degrees(tmp_path):
    # a quarter circle of radius 25 m at 10 m/s: the blade heading follows the path past 1 rad
    n = 400
    rows = []
    for i in range(n):
        phi = 10.0 * i * DT / 25.0
        rows.append([repr(i * DT), repr(25 * math.sin(phi)), repr(25 * (1 - math.cos(phi))),
                     repr(phi + 0.2 * math.sin(i / 10))])
    p = write_csv(tmp_path, rows, header="time,body_x,body_y,skate_l_steer", name="curve",
                  sidecar={"discipline": "speed_skating"})
    tr = read_trial(p)
    assert tr["skate_l_steer"].max() > 1.5
