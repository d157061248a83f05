"""A corpus of bad native inputs and bad output folders, each built in tmp_path.

Every input either reads correctly (the values are checked against the numbers
that were written) or stops ``skatesim analyze FILE --out DIR --no-report``
with exit status 2 and exactly one message line, without a traceback and
without creating DIR (the folder listing is identical before and after).
"""

from __future__ import annotations

import codecs
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from skatesim.cli import main
from skatesim.errors import OutputError, TrialFormatError, UnitsError
from skatesim.io.atomic import atomic_output_dir, check_output_dir, protect_inputs
from skatesim.io.native import read_trial

DT = 0.01
N = 301  # 3 s at 100 Hz
SPEED = 8.6  # m/s, a long-track skater on the straight
META = {"discipline": "speed_skating", "mass": 70.0, "sample_rate": 100.0}


def skater_columns(n=N):
    """SI columns of a plausible straight-line speed-skating trial (values known exactly)."""
    t = np.arange(n) * DT
    w = 2 * np.pi / 1.5  # stroke-pair period 1.5 s
    return {
        "time": t,
        "body_x": SPEED * t,
        "body_y": 0.3 * np.sin(w * t),
        "skate_l_steer": 0.2 * np.sin(w * t),
        "skate_l_lean": 0.6 * np.cos(w * t),
        "skate_l_normal": 700.0 + 300.0 * np.sin(w * t),
    }


def table_text(cols, *, delimiter=",", decimal=".", scale=None):
    """CSV text of `cols` (each column multiplied by scale[name] if given)."""
    scale = scale or {}
    names = list(cols)
    lines = [delimiter.join(names)]
    for i in range(len(cols["time"])):
        cells = [repr(float(cols[c][i]) * scale.get(c, 1.0)) for c in names]
        if decimal == ",":
            cells = [c.replace(".", ",") for c in cells]
        lines.append(delimiter.join(cells))
    return "\n".join(lines) + "\n"


def write(tmp_path, text, name="run", sidecar=META, encoding="utf-8", sidecar_encoding="utf-8"):
    """Write NAME.csv (str or bytes) and an optional sidecar (dict, str or bytes)."""
    p = tmp_path / f"{name}.csv"
    p.write_bytes(text if isinstance(text, bytes) else text.encode(encoding))
    if sidecar is not None:
        side = sidecar if isinstance(sidecar, (str, bytes)) else json.dumps(sidecar, ensure_ascii=False)
        (tmp_path / f"{name}.json").write_bytes(side if isinstance(side, bytes) else side.encode(sidecar_encoding))
    return p


def refused_by_cli(tmp_path, capsys, path, *extra):
    """Run analyze on `path`; assert exit 2, one message line, no traceback, no output folder."""
    out = tmp_path / "out"
    before = sorted(os.listdir(tmp_path))
    code = main(["analyze", str(path), "--out", str(out), "--no-report", *extra])
    cap = capsys.readouterr()
    assert code == 2
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1, cap.err
    assert lines[0].startswith("skatesim: error: ") and "Traceback" not in cap.err
    assert not out.exists() and sorted(os.listdir(tmp_path)) == before
    return lines[0]


def assert_values(tr, cols, atol=1e-9):
    np.testing.assert_allclose(tr.time, cols["time"], atol=1e-12)
    for c in cols:
        if c != "time":
            np.testing.assert_allclose(tr[c], cols[c], atol=atol)


# ------------------------------------------------------------- read correctly
def test_good_trial_passes_every_plausibility_check(tmp_path):
    cols = skater_columns()
    tr = read_trial(write(tmp_path, table_text(cols)))
    assert_values(tr, cols)
    assert tr.metadata["source_encoding"] == "utf-8" and tr.metadata["source_delimiter"] == "comma"


def test_utf8_bom(tmp_path):
    cols = skater_columns()
    p = write(tmp_path, codecs.BOM_UTF8 + table_text(cols).encode())
    tr = read_trial(p)
    assert tr.columns[0] == "body_x"  # the BOM is not part of the first name
    assert tr.metadata["source_encoding"] == "utf-8-sig"
    assert_values(tr, cols)


def test_semicolon_with_decimal_commas_reads_the_values(tmp_path):
    cols = skater_columns()
    text = table_text(cols, delimiter=";", decimal=",")
    assert "0,01;0,086" in text  # really written the European way
    tr = read_trial(write(tmp_path, text, encoding="cp1252"))
    assert_values(tr, cols)
    assert tr["body_x"][1] == pytest.approx(0.086)
    md = tr.metadata
    assert (md["source_delimiter"], md["source_decimal"]) == ("semicolon", ",")
    assert "semicolon-delimited file with decimal commas: read as such" in md["warnings"]


def test_tab_delimited(tmp_path):
    cols = skater_columns()
    tr = read_trial(write(tmp_path, table_text(cols, delimiter="\t")))
    assert_values(tr, cols)
    assert tr.metadata["source_delimiter"] == "tab" and tr.metadata["source_decimal"] == "."


def test_excel_sep_line_is_honoured(tmp_path):
    cols = skater_columns()
    tr = read_trial(write(tmp_path, "sep=;\n" + table_text(cols, delimiter=";", decimal=",")))
    assert_values(tr, cols)
    tr = read_trial(write(tmp_path, "sep=\t\n" + table_text(cols, delimiter="\t"), name="tab"))
    assert_values(tr, cols)


def test_utf16_tab_text_as_excel_unicode_text(tmp_path):
    cols = skater_columns()
    data = table_text(cols, delimiter="\t", decimal=",").encode("utf-16")  # BOM + UTF-16 LE
    assert data[:2] == codecs.BOM_UTF16_LE
    tr = read_trial(write(tmp_path, data))
    assert tr.metadata["source_encoding"] == "utf-16"
    assert_values(tr, cols)


def test_latin1_file_with_a_non_ascii_column(tmp_path):
    cols = skater_columns()
    cols["température_°c"] = np.full(N, -2.5)
    tr = read_trial(write(tmp_path, table_text(cols), encoding="latin-1"))
    assert tr.metadata["source_encoding"] == "cp1252"  # cp1252 agrees with Latin-1 on these bytes
    assert "température_°c" in tr.columns and np.all(tr["température_°c"] == -2.5)
    assert any("not UTF-8: read as such" in w for w in tr.metadata["warnings"])


@pytest.mark.parametrize("encoding", ["latin-1", "utf-16"])
def test_sidecar_in_latin1_or_utf16(tmp_path, encoding):
    meta = dict(META, athlete="Sjöblom, Håkan")
    p = write(tmp_path, table_text(skater_columns()), sidecar=meta, sidecar_encoding=encoding)
    tr = read_trial(p)
    assert tr.metadata["athlete"] == "Sjöblom, Håkan" and tr.metadata["mass"] == 70.0
    assert tr.metadata["sidecar_encoding"] == ("cp1252" if encoding == "latin-1" else "utf-16")


def test_force_plate_channels_in_kN_and_N_mm(tmp_path):
    t = np.arange(200) * 0.001
    fz = 700.0 + 400.0 * np.sin(2 * np.pi * 2 * t)  # N
    cols = {"time": t, "plate1_force_x": 0.05 * fz, "plate1_force_y": -0.02 * fz, "plate1_force_z": fz,
            "plate1_cop_x": 0.1 + 0.2 * t, "plate1_cop_y": 0.05 + 0 * t, "plate1_cop_z": 0 * t,
            "plate1_moment_z": 3.0 * np.sin(2 * np.pi * 2 * t)}
    scale = {c: 1e-3 for c in cols if "force" in c} | {"plate1_moment_z": 1e3} \
        | {c: 1e3 for c in cols if "cop" in c}
    units = {"force": "kN", "moment": "N mm", "position": "mm"}
    p = write(tmp_path, table_text(cols, scale=scale), sidecar={"units": units, "mass": 70.0})
    tr = read_trial(p)
    assert_values(tr, cols, atol=1e-9)
    conv = tr.metadata["conversions"]
    assert "force: kN -> N (x 1000)" in conv and "moment: N mm -> N m (x 0.001)" in conv
    # and without sidecar: SI assumed, read as a trial of force channels
    p2 = write(tmp_path, table_text(cols), name="plates", sidecar=None)
    assert read_trial(p2).columns == [c for c in cols if c != "time"]


# ------------------------------------------------------------------- refused
def test_binary_file(tmp_path, capsys):
    p = write(tmp_path, b"PK\x03\x04\x14\x00\x06\x00" + bytes(range(256)) * 4)
    msg = refused_by_cli(tmp_path, capsys, p)
    assert "run.csv" in msg and "binary" in msg


def test_stray_quote_names_the_line(tmp_path, capsys):
    lines = table_text(skater_columns()).splitlines()
    lines[6] = lines[6].replace(",", ',"', 1)  # file line 7
    p = write(tmp_path, "\n".join(lines) + "\n")
    msg = refused_by_cli(tmp_path, capsys, p)
    assert "line 7" in msg and "quote" in msg and "field larger" not in msg


def test_ambiguous_decimal_marks(tmp_path, capsys):
    text = table_text(skater_columns(), delimiter=";", decimal=",")
    text = text.replace("0,086", "0.086", 1)
    msg = refused_by_cli(tmp_path, capsys, write(tmp_path, text))
    assert "mixes decimal marks" in msg and "semicolon" in msg


@pytest.mark.parametrize("sidecar, words", [
    ("[" * 100_000 + "]" * 100_000, "nested"),  # RecursionError inside the json module
    (json.dumps({"notes": json.loads("[" * 40 + "]" * 40)}), "nested more than"),
    ('{"mass": 70,, "discipline": "speed_skating"}', "not valid JSON at line 1"),
    (b"\x00\x01\x02binary", "binary"),
])
def test_bad_sidecars(tmp_path, capsys, sidecar, words):
    p = write(tmp_path, table_text(skater_columns()), sidecar=sidecar)
    msg = refused_by_cli(tmp_path, capsys, p)
    assert "run.json" in msg and words in msg


def test_mm_labelled_m(tmp_path, capsys):
    cols = skater_columns()
    p = write(tmp_path, table_text(cols, scale={"body_x": 1000.0, "body_y": 1000.0}))
    msg = refused_by_cli(tmp_path, capsys, p)
    assert "'body_x'" in msg and '"position"' in msg and "'mm' or 'cm'" in msg


def test_cm_labelled_mm(tmp_path, capsys):
    cols = skater_columns()
    meta = dict(META, units={"position": "mm"})
    p = write(tmp_path, table_text(cols, scale={"body_x": 100.0, "body_y": 100.0}), sidecar=meta)
    msg = refused_by_cli(tmp_path, capsys, p)
    # 8.6 m/s forward (plus the sway) written in cm and read as mm is 0.86 m/s; in cm it is right
    assert "is 0.86" in msg and "it would be 8.6" in msg and "2-20 m/s" in msg
    assert '"units": {"position": "cm"}' in msg
    assert "speed_range" in msg


def test_steer_in_degrees_labelled_rad(tmp_path, capsys):
    cols = skater_columns()
    cols["skate_l_steer"] = 5.0 * np.sin(np.arange(N) * DT * 4)  # 5 deg peak: < 2 pi, but > 1 rad
    msg = refused_by_cli(tmp_path, capsys, write(tmp_path, table_text(cols)))
    assert "'skate_l_steer'" in msg and '"angle": "deg"' in msg


def test_angles_in_rad_labelled_deg(tmp_path, capsys):
    cols = skater_columns()  # steer 0.2 rad, lean 0.6 rad peak
    meta = dict(META, units={"angle": "deg"})
    msg = refused_by_cli(tmp_path, capsys, write(tmp_path, table_text(cols), sidecar=meta))
    assert "'skate_l_steer'" in msg and '"angle": "rad"' in msg


def test_newtons_labelled_kN(tmp_path, capsys):
    meta = dict(META, units={"force": "kN"})
    msg = refused_by_cli(tmp_path, capsys, write(tmp_path, table_text(skater_columns()), sidecar=meta))
    # peak 1000 "kN" = 1e6 N, in body weights of 70 kg:
    assert f"{1e6 / (70 * 9.81):.3g} body weights" in msg
    assert "'skate_l_normal'" in msg and '"force": "N"' in msg


def leg_markers(n=50):
    """A standing subject's right and left hip, knee and ankle (m): thigh 0.45 m, shank 0.42 m."""
    t = np.arange(n) * DT
    cols = {"time": t}
    for side, y in (("r", -0.1), ("l", 0.1)):
        for joint, z in (("hip", 0.92), ("knee", 0.47), ("ankle", 0.05)):
            cols[f"{side}_{joint}_x"] = 0.01 * np.sin(3 * t)
            cols[f"{side}_{joint}_y"] = np.full(n, y)
            cols[f"{side}_{joint}_z"] = np.full(n, z)
    return cols


@pytest.mark.parametrize("factor, label, right", [(1000.0, "m", "mm"), (100.0, "mm", "cm")])
def test_segment_lengths_between_markers(tmp_path, capsys, factor, label, right):
    cols = leg_markers()
    scale = {c: factor for c in cols if c != "time"}
    p = write(tmp_path, table_text(cols, scale=scale), sidecar={"units": {"position": label}})
    msg = refused_by_cli(tmp_path, capsys, p)
    assert "limb segments" in msg and f'"units": {{"position": "{right}"}}' in msg
    # median of the four segment lengths 0.45, 0.42, 0.45, 0.42 m, in the right unit
    assert "it would be 0.435 m" in msg
    tr = read_trial(write(tmp_path, table_text(cols), name="si", sidecar=None))
    assert tr["r_knee_z"][0] == 0.47


def test_stationary_trial(tmp_path, capsys):
    cols = skater_columns()
    rng = np.random.default_rng(3)
    cols["body_x"] = 0.005 * rng.standard_normal(N)  # marker noise around a standing skater
    msg = refused_by_cli(tmp_path, capsys, write(tmp_path, table_text(cols)))
    assert "stationary" in msg and "speed_range" in msg


def test_speed_range_null_lets_a_treadmill_trial_through(tmp_path):
    cols = skater_columns()
    cols["body_x"] = 0 * cols["body_x"]
    tr = read_trial(write(tmp_path, table_text(cols), sidecar=dict(META, speed_range=None)))
    assert np.all(tr["body_x"] == 0)


def test_time_not_increasing(tmp_path, capsys):
    lines = table_text(skater_columns()).splitlines()
    lines[10], lines[11] = lines[11], lines[10]
    msg = refused_by_cli(tmp_path, capsys, write(tmp_path, "\n".join(lines) + "\n"))
    assert "backwards" in msg and "line 12" in msg


def test_nan_time(tmp_path, capsys):
    lines = table_text(skater_columns()).splitlines()
    lines[20] = "," + lines[20].split(",", 1)[1]
    msg = refused_by_cli(tmp_path, capsys, write(tmp_path, "\n".join(lines) + "\n"))
    assert "time stamp" in msg and "line 21" in msg


def test_trial_too_short(tmp_path, capsys):
    lines = table_text(skater_columns()).splitlines()[:2]
    msg = refused_by_cli(tmp_path, capsys, write(tmp_path, "\n".join(lines) + "\n"))
    assert "at least 2" in msg


@pytest.mark.slow  # a fresh interpreter importing the analysis stack: about 5 s
def test_one_line_from_a_real_process(tmp_path):
    """The installed entry point, not only cli.main: one stderr line, status 2."""
    p = write(tmp_path, b"\x00" * 64)
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "skatesim.cli", "analyze", str(p), "--out", str(out),
                        "--no-report"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "binary" in r.stderr and not out.exists()


# ------------------------------------------------------------- output folders
def _listing(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def test_out_is_an_existing_file(tmp_path):
    f = tmp_path / "results"
    f.write_text("keep")
    before = _listing(tmp_path)
    with pytest.raises(OutputError, match="is an existing file"):
        with atomic_output_dir(f) as d:
            (d / "summary.json").write_text("{}")
    assert _listing(tmp_path) == before and f.read_text() == "keep"


def test_out_parent_is_a_file(tmp_path):
    f = tmp_path / "notes.txt"
    f.write_text("x")
    before = _listing(tmp_path)
    with pytest.raises(OutputError, match="notes.txt is a file"):
        check_output_dir(f / "a" / "b")
    with pytest.raises(OutputError):
        with atomic_output_dir(f / "run") as d:
            (d / "summary.json").write_text("{}")
    assert _listing(tmp_path) == before


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root may write anywhere")
def test_out_not_writable(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        before = _listing(tmp_path)
        with pytest.raises(OutputError, match="not writable"):
            with atomic_output_dir(ro / "new" / "run") as d:
                (d / "x").write_text("1")
        assert _listing(tmp_path) == before
    finally:
        ro.chmod(0o755)


def test_out_not_writable_as_reported_by_the_os(tmp_path, monkeypatch):
    """The same refusal where chmod cannot show it (as root): the OS says 'no access'."""
    (tmp_path / "existing").mkdir()
    before = _listing(tmp_path)
    monkeypatch.setattr(os, "access", lambda path, mode: False)
    for out in (tmp_path / "existing", tmp_path / "new" / "run"):
        with pytest.raises(OutputError, match="not writable"):
            with atomic_output_dir(out) as d:
                (d / "x").write_text("1")
    assert _listing(tmp_path) == before


def test_input_inside_out_with_an_output_name(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    inp = out / "results.csv"
    inp.write_text("time,body_x\n0,0\n0.01,0.1\n")
    (out / "other.txt").write_text("keep")
    before = {p: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(OutputError) as e:
        with atomic_output_dir(out, inputs=[inp]) as d:
            (d / "summary.json").write_text("{}")  # would be new: fine on its own
            (d / "results.csv").write_text("time\n")
    assert "would overwrite the input file" in str(e.value) and "results.csv" in str(e.value)
    # nothing moved, not even summary.json
    assert {p: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(os.listdir(tmp_path)) == ["out"]
    # the sidecar of a native input is protected with it
    (out / "results.json").write_text("{}")
    with pytest.raises(OutputError, match="results.json"):
        with atomic_output_dir(out, inputs=[inp]) as d:
            (d / "results.json").write_text("[]")


def test_out_is_an_input_file(tmp_path):
    inp = tmp_path / "run.csv"
    inp.write_text("x")
    with pytest.raises(OutputError, match="is an input file"):
        check_output_dir(inp, inputs=[inp])


def test_os_errors_while_writing_become_output_errors(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(OutputError, match="cannot write"):
        with atomic_output_dir(out) as d:
            raise PermissionError(13, "Permission denied", str(d / "x"))
    assert os.listdir(tmp_path) == []
    # a staged file where a folder of that name already exists in out
    out.mkdir()
    (out / "figs").mkdir()
    with pytest.raises(OutputError, match="is a folder"):
        with atomic_output_dir(out) as d:
            (d / "figs").write_text("not a folder")
    assert _listing(tmp_path) == ["out", "out/figs"]


def _glide_input(tmp_path):
    from skatesim.virtual.examples import example_path
    src = example_path("glide")
    for suffix in (".csv", ".json"):
        (tmp_path / f"glide{suffix}").write_bytes(src.with_suffix(suffix).read_bytes())
    return tmp_path / "glide.csv"


def test_glide_out_dot_does_not_overwrite_its_input_with_protect_inputs(tmp_path, capsys, monkeypatch):
    """`skatesim glide glide.csv --out .`: writing glide.csv results would replace the trial."""
    inp = _glide_input(tmp_path)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    monkeypatch.chdir(tmp_path)
    with protect_inputs([inp]):  # what the CLI must do around each command
        code = main(["glide", "glide.csv", "--out", "."])
    cap = capsys.readouterr()
    assert code == 2 and "would overwrite the input file" in cap.err
    assert len(cap.err.strip().splitlines()) == 1
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_glide_out_dot_refused_by_the_cli_itself(tmp_path, capsys, monkeypatch):
    inp = _glide_input(tmp_path)
    before = inp.read_bytes()
    monkeypatch.chdir(tmp_path)
    code = main(["glide", "glide.csv", "--out", "."])
    capsys.readouterr()
    assert code == 2 and inp.read_bytes() == before


def test_cli_out_existing_file_is_one_line(tmp_path, capsys):
    """Through the CLI: an output folder that is a file stops with one line and keeps the file."""
    inp = _glide_input(tmp_path)
    f = tmp_path / "out-file"
    f.write_text("keep")
    before = _listing(tmp_path)
    code = main(["glide", str(inp), "--out", str(f)])
    cap = capsys.readouterr()
    assert code == 2 and len(cap.err.strip().splitlines()) == 1 and "is an existing file" in cap.err
    assert _listing(tmp_path) == before and f.read_text() == "keep"


def test_units_errors_are_units_errors(tmp_path):
    """The plausibility refusals are UnitsError (a ValueError) for library users."""
    meta = dict(META, units={"position": "mm"})
    p = write(tmp_path, table_text(skater_columns(), scale={"body_x": 100.0, "body_y": 100.0}), sidecar=meta)
    with pytest.raises(UnitsError):
        read_trial(p)
    with pytest.raises(TrialFormatError):
        read_trial(write(tmp_path, b"\x00\x00", name="bin"))
    assert math.isfinite(read_trial(write(tmp_path, table_text(skater_columns()), name="ok")).duration)
