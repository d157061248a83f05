"""C3D reading of real laboratory recordings: every marker kept with NaN gaps, labels, force plates.

Real files (``real_sample``): ``../shared/data/real_samples`` (kineticstoolkit's tennis serve and
wheelchair racing recordings, Apache-2.0) and ``../shared/data/mocap_samples/ezc3d_FP_Type3.c3d``
(ezc3d's test file, MIT). Their twins run on excerpts made from them with ezc3d by
:func:`make_fixture_files` (``python tests/test_c3d_real_files.py`` rewrites them):

``tests/data/c3d_tennis_excerpt.c3d``
    frames 120-159 of the tennis serve (39 markers, m, 50 Hz), with the 14-frame gap of
    ``Derrick:RSHO`` at 2.68-2.94 s.
``tests/data/c3d_wheelchair_excerpt.c3d``
    frames 392-431 of the wheelchair recording (41 markers, 69.99 Hz): six probe markers never
    valid, scapula markers with short gaps.
``tests/data/c3d_fp_type3.c3d``
    ezc3d_FP_Type3.c3d rewritten by ezc3d (2 Kistler type-3 plates, 8 channels each).

Expected values are computed independently of the reader: from the file's bytes (header, data
words, residual signs), from ezc3d's raw arrays, or from forces built by hand (known answers).
"""

from __future__ import annotations

import struct
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("ezc3d", reason="ezc3d is not installed (pip install 'ezc3d>=1.7,<1.8')")

import ezc3d  # noqa: E402

from skatesim.errors import ParameterError, SkatesimWarning  # noqa: E402
from skatesim.io.c3d import read_c3d  # noqa: E402
from skatesim.io.forceplates import COP_THRESHOLD_N  # noqa: E402

HERE = Path(__file__).resolve().parent
DATA = HERE / "data"
SHARED = HERE.parents[1] / "shared" / "data"
REAL = SHARED / "real_samples"
MOCAP = SHARED / "mocap_samples"
# real_sample names are relative to conftest's SHARED_SAMPLES (mocap_samples)
TENNIS = "../real_samples/tennis_serve_nan.c3d"
WHEELCHAIR = "../real_samples/wheelchair_racing_propulsion.c3d"
FP3 = "ezc3d_FP_Type3.c3d"

TENNIS_FIX = DATA / "c3d_tennis_excerpt.c3d"
WHEEL_FIX = DATA / "c3d_wheelchair_excerpt.c3d"
FP3_FIX = DATA / "c3d_fp_type3.c3d"
UNIT = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}


# ------------------------------------------------------------------ fixture files
def _excerpt(src: Path, dst: Path, start: int, stop: int) -> None:
    """Frames [start, stop) of a point-only C3D file, rewritten by ezc3d."""
    c = ezc3d.c3d(str(src))
    out = ezc3d.c3d()
    for key in ("RATE", "LABELS", "UNITS", "DESCRIPTIONS"):
        out["parameters"]["POINT"][key]["value"] = c["parameters"]["POINT"][key]["value"]
    # invalid frames stay NaN coordinates, as in the source files (ezc3d writes them as is)
    out["data"]["points"] = np.array(c["data"]["points"][:, :, start:stop])
    out.write(str(dst))


def make_fixture_files(directory: Path = DATA) -> list[Path]:
    """Write the three fixture twins from the real samples (needs ../shared/data)."""
    _excerpt(REAL / "tennis_serve_nan.c3d", directory / TENNIS_FIX.name, 120, 160)
    _excerpt(REAL / "wheelchair_racing_propulsion.c3d", directory / WHEEL_FIX.name, 392, 432)
    c = ezc3d.c3d(str(MOCAP / FP3))
    c.write(str(directory / FP3_FIX.name))
    return [directory / p.name for p in (TENNIS_FIX, WHEEL_FIX, FP3_FIX)]


def fixture(path: Path) -> Path:
    assert path.is_file(), f"{path} is missing: run python tests/test_c3d_real_files.py"
    return path


def sample(name: str) -> Path:
    return MOCAP / name


def read_quiet(path, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SkatesimWarning)
        return read_c3d(path, **kw)


# ------------------------------------------------------- independent decoding of the bytes
def _raw_float_frames(path: Path):
    """(points (F, M, 4), analog (F, A) words) of an Intel float C3D file, decoded from its bytes."""
    raw = path.read_bytes()
    n_points, n_analog, first, last = struct.unpack_from("<4H", raw, 2)
    scale = struct.unpack_from("<f", raw, 12)[0]
    data_start = struct.unpack_from("<H", raw, 16)[0]
    assert raw[(raw[0] - 1) * 512 + 3] == 84 and scale < 0, "the helper reads Intel float files"
    n = last - first + 1
    words = np.frombuffer(raw, "<f4", count=n * (4 * n_points + n_analog),
                          offset=(data_start - 1) * 512).reshape(n, -1)
    return words[:, :4 * n_points].reshape(n, n_points, 4), words[:, 4 * n_points:]


def _nan_runs(mask):
    """(start, stop) of the True runs, from scratch (not skatesim.gaps)."""
    out, start = [], None
    for i, v in enumerate(list(mask) + [False]):
        if v and start is None:
            start = i
        elif not v and start is not None:
            out.append((start, i))
            start = None
    return out


# ----------------------------------------------------------------- shared checks
def _check_points_equal_raw_and_nan_where_invalid(path):
    rec = read_quiet(path)
    info, trial = rec.info, rec.points
    c = ezc3d.c3d(str(path))
    raw_pts = c["data"]["points"]
    units = c["parameters"]["POINT"]["UNITS"]["value"][0].strip().lower()
    words, _ = _raw_float_frames(path)
    # (F, M), from the bytes: a negative residual word (the C3D rule), or NaN coordinates as
    # kineticstoolkit wrote them
    invalid = (words[:, :, 3] < 0) | np.isnan(words[:, :, :3]).any(axis=2)
    assert invalid.any()
    assert info["n_points"] == raw_pts.shape[1] == len(info["landmarks"])  # every marker kept
    for m, lm in enumerate(info["landmarks"]):
        for k, ax in enumerate("xyz"):
            v = trial[f"{lm}_{ax}"]
            np.testing.assert_array_equal(np.isnan(v), invalid[:, m], err_msg=lm)
            np.testing.assert_allclose(v[~invalid[:, m]], raw_pts[k, m, ~invalid[:, m]] * UNIT[units],
                                       rtol=1e-12, err_msg=lm)
            np.testing.assert_allclose(v[~invalid[:, m]], words[~invalid[:, m], m, k] * UNIT[units],
                                       rtol=1e-6, err_msg=lm)
    counts = {info["unique_labels"][m]: int(invalid[:, m].sum())
              for m in range(invalid.shape[1]) if invalid[:, m].any()}
    assert info["invalid_points"] == counts
    return rec, invalid


def _check_gap_table_matches_nan_runs(path):
    rec, invalid = _check_points_equal_raw_and_nan_where_invalid(path)
    t = rec.points.time
    expect = []
    for m, lm in enumerate(rec.info["landmarks"]):
        for a, b in _nan_runs(invalid[:, m]):
            expect.append((lm, round(float(t[a]), 9), round(float(t[b - 1]), 9), b - a))
    got = [(g["signal"], round(g["t_start"], 9), round(g["t_end"], 9), g["samples"])
           for g in rec.info["gaps"]]
    assert got == expect
    return rec


def _check_tennis(path, gap_start, gap_samples):
    rec = _check_gap_table_matches_nan_runs(path)
    info = rec.info
    assert info["point_labels"][0] == "Derrick:C7" and info["landmarks"][0] == "derrick_c7"
    assert info["point_units"] == "m" and info["point_rate"] == 50.0 and rec.forces is None
    rsho = [g for g in info["gaps"] if g["signal"] == "derrick_rsho"]
    first = rsho[0]
    assert abs(first["t_start"] - gap_start) < 1e-6 and first["samples"] == gap_samples
    assert abs(first["duration"] - (gap_samples + 1) / 50.0) < 1e-9  # valid to valid frame
    assert first["where"] == "interior" and info["never_valid"] == []
    # the caller fills gaps later; a 0.3 s limit bridges this one
    filled = rec.points.fill_gaps(0.3)
    a = int(round((gap_start - rec.points.time[0]) * 50))
    assert np.all(np.isfinite(filled["derrick_rsho_x"][a:a + gap_samples]))


def _check_wheelchair(path):
    with pytest.warns(SkatesimWarning, match=r"never valid.*Probe1"):
        rec = read_c3d(path)
    info = rec.info
    assert info["never_valid"] == [f"Probe{i}" for i in range(1, 7)]
    for i in range(1, 7):
        assert np.isnan(rec.points[f"probe{i}_x"]).all()  # kept, all NaN
    assert abs(info["point_rate"] - 69.99261474609375) < 1e-9
    np.testing.assert_allclose(np.diff(rec.points.time), 1 / info["point_rate"])
    assert "dropped_points" not in info
    _check_gap_table_matches_nan_runs(path)


def _check_fp_type3_against_raw_channels_and_ezc3d(path):
    rec = read_quiet(path)
    F = rec.forces
    c = ezc3d.c3d(str(path), extract_forceplat_data=True)
    ana = c["parameters"]["ANALOG"]
    fp = c["parameters"]["FORCE_PLATFORM"]
    assert list(fp["TYPE"]["value"]) == [3, 3]
    # 1. vertical force from the raw words of the file: sum of the four fz channels x SCALE
    _, words = _raw_float_frames(path)
    n_ch = len(ana["LABELS"]["value"])
    ratio = words.shape[1] // n_ch
    samples = words.reshape(-1, ratio, n_ch).reshape(-1, n_ch)  # (F * ratio, C), channel fastest
    scale = np.asarray(ana["SCALE"]["value"]) * ana["GEN_SCALE"]["value"][0]
    volts = (samples - np.asarray(ana["OFFSET"]["value"])) * scale
    for k in range(2):
        ch = volts[:, fp["CHANNEL"]["value"][:8, k] - 1]  # fx12, fx34, fy14, fy23, fz1..fz4
        Fp = np.stack([ch[:, 0] + ch[:, 1], ch[:, 2] + ch[:, 3], ch[:, 4:8].sum(axis=1)])
        Fl = np.vstack([F[f"plate{k + 1}_force_{a}"] for a in "xyz"])
        # the magnitude does not depend on the plate's orientation
        np.testing.assert_allclose(np.linalg.norm(Fl, axis=0), np.linalg.norm(Fp, axis=0), rtol=1e-9)
        # the plate's z points down (CORNERS, levelled to 0.1 degree), so the lab's vertical
        # force is -sum(fz) to within the tilt times the shear force
        tilt = 2e-3 * np.linalg.norm(Fp[:2], axis=0)
        assert np.all(np.abs(Fl[2] + Fp[2]) <= tilt + 1e-9)
    assert abs(F["plate1_force_z"].max() - 886.7066) < 1e-3  # about a body weight
    assert F.metadata["sample_rate"] == 1000.0 and len(F.time) == 8
    # 2. force, CoP and free moment against ezc3d's own force-plate module (mm, N mm)
    for k, pl in enumerate(c["data"]["platform"]):
        g = {n: np.vstack([F[f"plate{k + 1}_{n}_{a}"] for a in "xyz"]) for n in ("force", "cop", "moment")}
        np.testing.assert_allclose(g["force"], pl["force"], atol=1e-9)
        ok = np.abs(pl["force"][2]) >= COP_THRESHOLD_N
        np.testing.assert_array_equal(np.isfinite(g["cop"][0]), ok)
        np.testing.assert_allclose(g["cop"][:, ok], pl["center_of_pressure"][:, ok] / 1000, atol=1e-9)
        np.testing.assert_allclose(g["moment"][:, ok], pl["Tz"][:, ok] / 1000, atol=1e-9)
    assert not np.isfinite(F["plate2_cop_x"]).any()  # plate 2 is unloaded (|Fz| < 1.1 N)
    plates = rec.info["force_plates"]
    assert [p["type"] for p in plates] == [3, 3] and plates[1]["samples_below_threshold"] == 8
    assert "free moment about the centre of pressure" in rec.info["force_moment"]


# ------------------------------------------------------------------ real samples
@pytest.mark.real_sample(TENNIS, twin="test_tennis_excerpt_points_gaps_and_labels")
def test_tennis_serve_points_gaps_and_labels():
    _check_tennis(sample(TENNIS), gap_start=2.68, gap_samples=14)
    rec = read_quiet(sample(TENNIS))
    assert len([g for g in rec.info["gaps"] if g["signal"] == "derrick_rsho"]) == 10


@pytest.mark.real_sample(WHEELCHAIR, twin="test_wheelchair_excerpt_never_valid_markers_are_kept")
def test_wheelchair_never_valid_markers_are_kept():
    _check_wheelchair(sample(WHEELCHAIR))


@pytest.mark.real_sample(FP3, twin="test_fp_type3_copy_plates_against_raw_channels_and_ezc3d")
def test_fp_type3_plates_against_raw_channels_and_ezc3d():
    _check_fp_type3_against_raw_channels_and_ezc3d(sample(FP3))


@pytest.mark.real_sample("Sample01_Eb015pi.c3d", "Sample02_pc_real.c3d", "ezc3d_Qualisys.c3d",
                         twin="test_synthetic_plates_recover_the_known_load")
@pytest.mark.parametrize("name", ["Sample01_Eb015pi.c3d", "Sample02_pc_real.c3d",
                                  "ezc3d_Qualisys.c3d"])
def test_type2_plates_agree_with_ezc3d(name):
    path = sample(name)
    rec = read_quiet(path)
    c = ezc3d.c3d(str(path), extract_forceplat_data=True)
    f = UNIT[rec.info["point_units"]]
    assert [p["type"] for p in rec.info["force_plates"]] == [2, 2]
    for k, pl in enumerate(c["data"]["platform"]):
        F = np.vstack([rec.forces[f"plate{k + 1}_force_{a}"] for a in "xyz"])
        C = np.vstack([rec.forces[f"plate{k + 1}_cop_{a}"] for a in "xyz"])
        T = np.vstack([rec.forces[f"plate{k + 1}_moment_{a}"] for a in "xyz"])
        np.testing.assert_allclose(F, pl["force"], atol=1e-9)
        ok = np.isfinite(C[0])
        assert ok.any()
        np.testing.assert_allclose(C[:, ok], pl["center_of_pressure"][:, ok] * f, atol=1e-9)
        np.testing.assert_allclose(T[:, ok], pl["Tz"][:, ok] * f, atol=1e-9)
        assert 700 < np.max(F[2]) < 900  # a walking subject's vertical force peak, N


# ------------------------------------------------------------------ fixture twins
def test_tennis_excerpt_points_gaps_and_labels():
    # the excerpt starts at frame 120 of the serve, on a clock that starts at 0
    _check_tennis(fixture(TENNIS_FIX), gap_start=2.68 - 120 / 50, gap_samples=14)


def test_wheelchair_excerpt_never_valid_markers_are_kept():
    _check_wheelchair(fixture(WHEEL_FIX))


def test_fp_type3_copy_plates_against_raw_channels_and_ezc3d():
    _check_fp_type3_against_raw_channels_and_ezc3d(fixture(FP3_FIX))


# ------------------------------------------------- synthetic files with known answers
def _write(path, *, labels, pts_mm, rate=100.0, analog=None, analog_rate=None, units=None,
           plates=None):
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [rate]
    c["parameters"]["POINT"]["LABELS"]["value"] = tuple(labels)
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    pts = np.zeros((4, len(labels), pts_mm.shape[0]))
    pts[:3] = np.moveaxis(pts_mm, 0, -1).transpose(1, 0, 2)
    c["data"]["points"] = pts
    if analog is not None:
        c["parameters"]["ANALOG"]["RATE"]["value"] = [analog_rate]
        c["parameters"]["ANALOG"]["LABELS"]["value"] = tuple(f"ch{i + 1}" for i in range(len(analog)))
        c["parameters"]["ANALOG"]["UNITS"]["value"] = tuple(units)
        c["data"]["analogs"] = analog[None]
    if plates:
        c["parameters"]["FORCE_PLATFORM"]["USED"]["value"] = np.array([len(plates)], dtype=int)
        for key in ("TYPE", "CHANNEL", "CORNERS", "ORIGIN", "CAL_MATRIX"):
            vals = [p[key] for p in plates]
            c["parameters"]["FORCE_PLATFORM"][key]["value"] = (
                np.array(vals) if key == "TYPE" else np.stack(vals, axis=-1))
    c.write(str(path))
    return path


# Plate axes in the lab: x_p = lab y, y_p = lab x, z_p = -lab z (a plate whose z points down).
_R = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
_CENTRE_MM = np.array([400.0, 300.0, 0.0])
_HALF_MM = (200.0, 300.0)  # half width along x_p, half length along y_p


def _corners_mm():
    w, l_ = _HALF_MM
    local = [(w, l_), (-w, l_), (-w, -l_), (w, -l_)]  # c0 - c1 along x_p, c0 - c3 along y_p
    return np.stack([_CENTRE_MM + _R @ np.array([a, b, 0.0]) for a, b in local], axis=1)  # (3, 4)


def _known_load(n):
    """Lab-frame ground reaction force (N), CoP (m, on the surface), free moment (N m), (3, n)."""
    s = np.arange(n) / n
    fz = 700.0 * np.sin(np.pi * s) ** 2  # starts unloaded (below the CoP threshold)
    F = np.vstack([40.0 * np.cos(3 * s), -25.0 * s, fz])
    cop = np.vstack([0.40 + 0.05 * s, 0.30 - 0.08 * s, np.zeros(n)])
    T = np.vstack([np.zeros(n), np.zeros(n), 3.0 * np.sin(2 * np.pi * s)])
    return F, cop, T


def _channels(ptype, F, cop, T, origin_mm, cal=None):
    """Analog channels (file units N, N mm, mm) of a plate of type `ptype` carrying the load."""
    Fp, Tp = _R.T @ F, _R.T @ T
    cp = _R.T @ (cop - _CENTRE_MM[:, None] / 1000)  # CoP in plate coordinates, m
    Mc = np.cross(cp.T, Fp.T).T + Tp  # moment about the surface centre, N m
    o = origin_mm / 1000
    if ptype == 1:
        return np.vstack([Fp, cp[0] * 1000, cp[1] * 1000, Tp[2] * 1000]), ["N"] * 3 + ["mm", "mm", "Nmm"]
    if ptype in (2, 4):
        Mo = Mc - np.cross(Fp.T, o).T  # M_centre = M_origin + F x origin
        ch = np.vstack([Fp, Mo * 1000])
        if ptype == 4:
            ch = np.linalg.solve(cal, ch)  # the plate stores raw signals; CAL makes F, M
        return ch, ["N"] * 3 + ["Nmm"] * 3
    a, b, z0 = o
    Mr = Mc - np.cross(Fp.T, np.array([0.0, 0.0, z0])).T
    A = np.array([[1, 1, 1, 1], [b, b, -b, -b], [-a, a, a, -a], [1, -1, 1, -1]], float)
    fz = np.linalg.solve(A, np.vstack([Fp[2], Mr[0], Mr[1], np.zeros(F.shape[1])]))
    dfx = Mr[2] / b  # fx34 - fx12, with fy14 = fy23
    ch = np.vstack([(Fp[0] - dfx) / 2, (Fp[0] + dfx) / 2, Fp[1] / 2, Fp[1] / 2, fz])
    return ch, ["N"] * 8


@pytest.mark.parametrize("ptype", [1, 2, 3, 4])
def test_synthetic_plates_recover_the_known_load(tmp_path, ptype):
    n_frames, ratio = 10, 10
    n = n_frames * ratio
    F, cop, T = _known_load(n)
    origin = np.array([0.0, 0.0, -40.0]) if ptype != 3 else np.array([210.0, 350.0, -53.0])
    if ptype == 2:
        origin = np.array([1.5, -2.0, -41.0])
    cal = None
    if ptype == 4:
        rng = np.random.default_rng(4)
        cal = np.eye(6) * 2.0 + 0.1 * rng.normal(size=(6, 6))
    ch, units = _channels(ptype, F, cop, T, origin, cal)
    nch = ch.shape[0]
    plate = {"TYPE": ptype, "CHANNEL": np.arange(1, nch + 1) if nch == 8 else
             np.concatenate([np.arange(1, 7), [0, 0]]),
             "CORNERS": _corners_mm(), "ORIGIN": origin,
             "CAL_MATRIX": cal if cal is not None else np.zeros((6, 6))}
    plate["CHANNEL"] = plate["CHANNEL"][:8] if nch == 8 else np.arange(1, 7)
    pts = np.zeros((n_frames, 1, 3)) + 100.0
    path = _write(tmp_path / f"t{ptype}.c3d", labels=["M1"], pts_mm=pts, analog=ch,
                  analog_rate=100.0 * ratio, units=units, plates=[plate])
    rec = read_quiet(path)
    Fr = rec.forces
    got = {k: np.vstack([Fr[f"plate1_{k}_{a}"] for a in "xyz"]) for k in ("force", "cop", "moment")}
    np.testing.assert_allclose(got["force"], F, atol=1e-3)  # float32 channels
    loaded = F[2] >= COP_THRESHOLD_N
    assert (~loaded).any() and loaded.any()
    np.testing.assert_array_equal(np.isfinite(got["cop"][0]), loaded)
    np.testing.assert_allclose(got["cop"][:, loaded], cop[:, loaded], atol=1e-5)
    np.testing.assert_allclose(got["moment"][:, loaded], T[:, loaded], atol=1e-3)
    np.testing.assert_allclose(Fr.time[:ratio + 1], np.arange(ratio + 1) / (100.0 * ratio))
    # the same rotation as the points: project x = -file y, y = file x
    rot = read_quiet(path, frame="x=-y,y=x,z=z")
    np.testing.assert_allclose(rot.forces["plate1_force_x"], -Fr["plate1_force_y"])
    np.testing.assert_allclose(rot.forces["plate1_cop_y"], Fr["plate1_cop_x"])
    np.testing.assert_allclose(rot.points["m1_x"], -rec.points["m1_y"])


def test_unsupported_plate_type_is_a_warning_not_a_failure(tmp_path):
    n = 20
    plate = {"TYPE": 7, "CHANNEL": np.arange(1, 7), "CORNERS": _corners_mm(),
             "ORIGIN": np.zeros(3), "CAL_MATRIX": np.zeros((6, 6))}
    path = _write(tmp_path / "t7.c3d", labels=["M1"], pts_mm=np.ones((2, 1, 3)),
                  analog=np.ones((6, n)), analog_rate=1000.0, units=["N"] * 6, plates=[plate])
    with pytest.warns(SkatesimWarning, match=r"force plate 1 left out: type 7"):
        rec = read_c3d(path)
    assert rec.forces is None and rec.analog is not None and rec.points.n_samples == 2
    assert rec.info["force_plates"][0]["computed"] is False


def test_duplicate_labels_become_label_2_and_can_be_mapped_by_index(tmp_path):
    labels = ["RKNE", "RKNE", "LKNE", "RKNE", "RKNE_2x"]
    pts = np.arange(3 * 5 * 3, dtype=float).reshape(3, 5, 3)  # (F, M, 3) mm, marker-distinct
    path = _write(tmp_path / "dup.c3d", labels=labels, pts_mm=pts)
    with pytest.warns(SkatesimWarning, match=r"repeated marker label.*'RKNE' -> 'RKNE_2'"):
        rec = read_c3d(path)
    info = rec.info
    assert info["unique_labels"] == ["RKNE", "RKNE_2", "LKNE", "RKNE_3", "RKNE_2x"]
    assert info["renamed_labels"] == [{"index": 1, "label": "RKNE", "name": "RKNE_2"},
                                      {"index": 3, "label": "RKNE", "name": "RKNE_3"}]
    assert info["point_labels"] == labels
    # each copy keeps its own data: marker 3 (RKNE_3) is the file's 4th point
    np.testing.assert_allclose(rec.points["rkne_3_x"], pts[:, 3, 0] / 1000)
    m = read_quiet(path, mapping={"RKNE_2": "r_knee_b", "#3": "r_knee_c"})
    assert m.info["landmarks"][:4] == ["rkne", "r_knee_b", "lkne", "r_knee_c"]
    np.testing.assert_allclose(m.points["r_knee_c_z"], pts[:, 3, 2] / 1000)
    with pytest.raises(ParameterError, match="#9"):
        read_quiet(path, mapping={"#9": "x"})


def _param_data_offset(raw: bytes, group: str, name: str) -> int:
    """Byte offset of a parameter's data in an Intel C3D file (a walk written for the test)."""
    pos = (raw[0] - 1) * 512 + 4
    groups = {}
    while True:
        nc, gid = struct.unpack_from("bb", raw, pos)
        nc = abs(nc)
        pname = raw[pos + 2:pos + 2 + nc].decode()
        off = struct.unpack_from("<h", raw, pos + 2 + nc)[0]
        body = pos + 4 + nc
        if gid < 0:
            groups[-gid] = pname
        elif groups.get(gid) == group and pname == name:
            return body + 2 + raw[body + 1]
        pos = pos + 2 + nc + off


def test_inconsistent_analog_rate_keeps_the_points(tmp_path):
    n_frames, ratio = 6, 10
    pts = np.random.default_rng(7).normal(500.0, 50.0, size=(n_frames, 2, 3))
    path = _write(tmp_path / "rate.c3d", labels=["A", "B"], pts_mm=pts,
                  analog=np.ones((3, n_frames * ratio)), analog_rate=1000.0, units=["V"] * 3)
    raw = bytearray(path.read_bytes())
    struct.pack_into("<f", raw, _param_data_offset(bytes(raw), "ANALOG", "RATE"), 1234.5)
    path.write_bytes(bytes(raw))
    with pytest.warns(SkatesimWarning, match=r"1234\.5 Hz.*100 Hz"):
        rec = read_c3d(path)
    assert rec.analog is None and rec.forces is None
    np.testing.assert_allclose(rec.points["b_y"], pts[:, 1, 1] / 1000, rtol=1e-6)
    assert "1234.5" in rec.info["analog_dropped"]


if __name__ == "__main__":  # rewrite the fixture twins from ../shared/data
    for p in make_fixture_files():
        print(p, p.stat().st_size, "bytes")
