"""skatesim info / convert on real files from other labs (``real_sample``: skipped, with the
reason, where they are absent) and on the project's fixture files in tests/data (always)."""

from pathlib import Path

import numpy as np
import pytest

from skatesim.cli import main
from skatesim.io.native import read_trial

SAMPLES = Path(__file__).resolve().parents[2] / "shared" / "data" / "mocap_samples"
DATA = Path(__file__).resolve().parent / "data"


def _check_info_and_convert_c3d(path, tmp_path, capsys, points, analogs):
    """``skatesim info`` shows ``points`` and ``analogs``; ``convert`` writes a 50 Hz trial in
    metres and its analog CSV."""
    assert main(["info", str(path)]) == 0
    out = capsys.readouterr().out
    assert points in out and analogs in out
    assert main(["convert", str(path), "--out", str(tmp_path / "s1.csv")]) == 0
    tr = read_trial(tmp_path / "s1.csv")
    assert tr.sample_rate == pytest.approx(50.0)
    # points in metres: the walker's markers (c3d.org's, or the fixture's) lie within a few
    # metres of the origin
    xyz = np.stack([tr[c] for c in tr.columns if c.endswith(("_x", "_y", "_z"))])
    assert 0.05 < np.nanmax(np.abs(xyz)) < 10.0
    assert (tmp_path / "s1.analog.csv").exists()


@pytest.mark.real_sample("Sample01_Eb015pr.c3d", twin="test_info_and_convert_c3d_fixture")
def test_info_and_convert_c3d(tmp_path, capsys):
    _check_info_and_convert_c3d(SAMPLES / "Sample01_Eb015pr.c3d", tmp_path, capsys,
                                "26 at 50 Hz", "16 channels at 200 Hz")


def test_info_and_convert_c3d_fixture(tmp_path, capsys):
    _check_info_and_convert_c3d(DATA / "walk_pc_real.c3d", tmp_path, capsys,
                                "5 at 50 Hz", "8 channels at 200 Hz")


def test_unsupported_c3d_is_refused_without_output(tmp_path, capsys):
    assert main(["convert", str(DATA / "walk_sgi_real.c3d"), "--out", str(tmp_path / "x" / "s.csv")]) == 2
    assert "SGI/MIPS" in capsys.readouterr().err
    assert not (tmp_path / "x" / "s.csv").exists()


def test_convert_into_an_existing_folder_takes_the_inputs_name(tmp_path, capsys):
    folder = tmp_path / "converted"
    folder.mkdir()
    assert main(["convert", str(DATA / "walk_pc_real.c3d"), "--out", str(folder)]) == 0
    assert sorted(p.name for p in folder.iterdir()) == ["walk_pc_real.analog.csv", "walk_pc_real.csv",
                                                        "walk_pc_real.json"]
    assert read_trial(folder / "walk_pc_real.csv").sample_rate == pytest.approx(50.0)
