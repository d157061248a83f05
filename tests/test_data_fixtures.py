"""The fixture files of tests/data are what tests/data/make_fixtures.py writes, byte for byte."""

import importlib.util
from pathlib import Path

DATA = Path(__file__).resolve().parent / "data"


def _make_fixtures():
    spec = importlib.util.spec_from_file_location("make_fixtures", DATA / "make_fixtures.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


#: Excerpts of third-party files, written by ``python tests/test_c3d_real_files.py`` from ../shared/data
#: (which CI does not have), so they are checked there against their source, not rebuilt here.
EXCERPTS = {"c3d_tennis_excerpt.c3d", "c3d_wheelchair_excerpt.c3d", "c3d_fp_type3.c3d"}


def test_fixture_files_are_reproduced_by_the_script(tmp_path):
    written = _make_fixtures().write_all(tmp_path)
    names = sorted(p.name for p in written)
    kept = sorted(p.name for p in DATA.iterdir()
                  if p.suffix in (".c3d", ".trc", ".mot") and p.name not in EXCERPTS)
    assert names == kept
    for name in names:
        assert (tmp_path / name).read_bytes() == (DATA / name).read_bytes(), (
            f"tests/data/{name} differs from what make_fixtures.py writes; rerun "
            "python tests/data/make_fixtures.py")


def test_fixture_files_are_small():
    assert all(p.stat().st_size < 300_000 for p in DATA.iterdir())
