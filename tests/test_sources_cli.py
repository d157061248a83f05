"""Force files and joined sources from the command line: an OpenSim GRF file read and converted,
and a kinematic TRC joined with a force file recorded on another clock at another rate."""

import json

import numpy as np
import pytest

from skatesim.cli import main
from skatesim.io.native import read_trial

MASS = 70.0
G = 9.81
OFFSET = 0.1234  # forces + offset = kinematic clock; not a multiple of either sample step


def _z(t):
    """Height of a bouncing body (m) and its second derivative (m/s^2)."""
    w1, w2 = 2 * np.pi * 1.3, 2 * np.pi * 2.9
    z = 1.0 + 0.05 * np.sin(w1 * t) + 0.02 * np.sin(w2 * t + 0.4)
    zdd = -0.05 * w1**2 * np.sin(w1 * t) - 0.02 * w2**2 * np.sin(w2 * t + 0.4)
    return z, zdd


def _write_grf(path, t_force):
    """Two plates in OpenSim axes (x forward, y up, z right); vertical force m (z'' + g), 60/40."""
    _, zdd = _z(t_force + OFFSET)
    fz = MASS * (zdd + G)
    cols = ["time"]
    data = [t_force]
    for prefix, share, right in (("", 0.6, 0.1), ("1_", 0.4, -0.1)):
        cols += [f"{prefix}ground_force_v{a}" for a in "xyz"] + [f"{prefix}ground_force_p{a}" for a in "xyz"]
        data += [0.05 * share * fz, share * fz, 0.02 * fz * share,         # forward, up, right
                 0.3 + 0 * t_force, 0 * t_force, right + 0 * t_force]      # COP: m
    for prefix in ("", "1_"):
        cols += [f"{prefix}ground_torque_{a}" for a in "xyz"]
        data += [0 * t_force, 0.5 + 0 * t_force, 0 * t_force]
    rows = np.column_stack(data)
    head = (f"grf\nversion=1\nnRows={len(rows)}\nnColumns={len(cols)}\ninDegrees=no\nendheader\n"
            + "\t".join(cols) + "\n")
    path.write_text(head + "\n".join("\t".join(f"{v:.8f}" for v in r) for r in rows) + "\n")
    return fz


def _write_trc(path, t):
    z, _ = _z(t)
    x = 5.0 * t  # moving forward at 5 m/s
    lines = [f"PathFileType\t4\t(X/Y/Z)\t{path.name}",
             "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
             f"100\t100\t{len(t)}\t1\tm\t100\t1\t{len(t)}",
             "Frame#\tTime\tCOM\t\t", "\t\tX1\tY1\tZ1"]
    lines += [f"{i + 1}\t{ti:.3f}\t{xi:.6f}\t0.000000\t{zi:.6f}" for i, (ti, xi, zi) in enumerate(zip(t, x, z))]
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture
def files(tmp_path):
    t_force = np.arange(0, 6000) / 1000.0
    t_kin = 0.3 + np.arange(0, 500) / 100.0
    fz = _write_grf(tmp_path / "walk_grf.mot", t_force)
    _write_trc(tmp_path / "kin.trc", t_kin)
    return tmp_path, t_force, fz


def test_grf_file_info_and_convert_keep_the_magnitudes(files, capsys):
    d, t_force, fz = files
    assert main(["info", str(d / "walk_grf.mot")]) == 0
    out = capsys.readouterr().out
    assert "2 plate(s) at 1000 Hz" in out
    assert main(["convert", str(d / "walk_grf.mot"), "--out", str(d / "grf.csv")]) == 0
    tr = read_trial(d / "grf.csv")
    # OpenSim y (up) is the project z, OpenSim z (right) is the project -y.
    np.testing.assert_allclose(tr["plate1_force_z"], 0.6 * fz, atol=1e-6)
    np.testing.assert_allclose(tr["plate2_force_z"], 0.4 * fz, atol=1e-6)
    np.testing.assert_allclose(tr["plate1_force_y"], -0.02 * 0.6 * fz, atol=1e-6)
    np.testing.assert_allclose(tr["plate1_cop_y"], -0.1, atol=1e-9)
    np.testing.assert_allclose(tr.time, t_force, atol=1e-12)


@pytest.mark.parametrize("align, tol", [(f"offset:{OFFSET}", 1e-9), ("xcorr", 1e-3)])
def test_trc_joined_with_grf_on_its_own_clock(files, capsys, align, tol):
    d, _, _ = files
    args = ["convert", str(d / "kin.trc"), "--out", str(d / "joined.csv"), "--forces", str(d / "walk_grf.mot"),
            "--align", align, "--mass", str(MASS), "--com", "com"]
    assert main(args) == 0, capsys.readouterr().err
    printed = capsys.readouterr().out
    assert "clock offset" in printed
    side = json.loads((d / "joined.json").read_text())
    assert side["alignment"]["offset_s"] == pytest.approx(OFFSET, abs=tol)
    tr = read_trial(d / "joined.csv")
    assert tr.sample_rate == pytest.approx(100.0)
    # On the kinematic clock the total vertical force is m (z'' + g) of the kinematic height.
    total = tr["plate1_force_z"] + tr["plate2_force_z"]
    _, zdd = _z(tr.time)
    ok = np.isfinite(total)
    assert ok.sum() > 400
    # Resampling 1000 -> 100 Hz low-passes at 40 Hz: the 1.3 and 2.9 Hz motion passes unchanged.
    np.testing.assert_allclose(total[ok], MASS * (zdd[ok] + G), rtol=0, atol=0.02 * MASS * G)


def test_align_without_forces_and_bad_align_are_refused(files, capsys):
    d, _, _ = files
    assert main(["convert", str(d / "kin.trc"), "--out", str(d / "x.csv"), "--align", "xcorr"]) == 2
    assert "--forces" in capsys.readouterr().err
    assert main(["convert", str(d / "kin.trc"), "--out", str(d / "x.csv"), "--forces", str(d / "walk_grf.mot"),
                 "--align", "sideways"]) == 2
    assert "event:LABEL" in capsys.readouterr().err
    assert not (d / "x.csv").exists()


def _pose2sim_file(tmp_path):
    from markerless_files import halpe_positions, write_pose2sim_trc

    from skatesim.virtual.examples import example_path

    truth = read_trial(example_path("speed-skating-markerless"))
    path = tmp_path / "skater.trc"
    write_pose2sim_trc(path, truth.time, halpe_positions(truth))
    return truth, path


def test_markerless_trc_by_preset_from_the_command_line(tmp_path, capsys):
    """A Pose2Sim HALPE_26 file (Y-up) is analysed by point-mass-grf with --preset auto, blade proxies named."""
    _, path = _pose2sim_file(tmp_path)
    out = tmp_path / "out"
    args = ["analyze", str(path), "--model", "point-mass-grf", "--preset", "auto", "--frame", "opensim",
            "--set", "mass=80", "--out", str(out), "--no-report"]
    assert main(args) == 0, capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert any("proxies" in w for w in summary["warnings"])
    assert summary["parameters"]["mass"]["value"] == 80.0


def test_frame_auto_finds_forward_in_a_y_up_file(tmp_path, capsys):
    truth, path = _pose2sim_file(tmp_path)
    assert main(["convert", str(path), "--frame", "auto", "--preset", "HALPE_26", "--out", str(tmp_path / "k.csv")]) == 0
    tr = read_trial(tmp_path / "k.csv")
    # The skater travels along +x and z is up: the converted knee is the virtual skater's knee.
    for a in "xyz":
        np.testing.assert_allclose(tr[f"r_knee_{a}"], truth[f"r_knee_{a}"], atol=1e-6)


def test_millimetres_labelled_metres_in_a_trc_are_refused(tmp_path, capsys):
    truth, path = _pose2sim_file(tmp_path)
    text = path.read_text().splitlines()
    rows = [text[i] if i < 6 else "\t".join(c if j < 2 else f"{float(c) * 1000:.3f}"
                                             for j, c in enumerate(text[i].split("\t")))
            for i in range(len(text))]
    path.write_text("\n".join(rows) + "\n")
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err
    assert "mm" in err and "Units" in err and len(err.strip().splitlines()) == 1
