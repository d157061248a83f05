"""Bad and hostile C3D files never crash or hang the process: one clear error each.

ezc3d 1.7 crashed (segmentation fault) on a file cut right after its header or inside its
parameter section, on a character parameter without dimensions and on a missing ANALOG:SCALE;
it hung on another cut and allocated more than 3 GB for a shifted parameter block.
:mod:`skatesim.io.c3d_check` checks the structure before ezc3d sees the file. The corpus tests
read every damaged file in ONE child process (a crash shows as the child dying; a hang as its
timeout) and check each outcome:

- a file cut anywhere before the end of its data: TrialFormatError naming the file;
- flipped bytes in the parameter section, a shifted parameter-block pointer, changed header
  words: read, or a skatesim error (never another exception type);
- corrupted coordinates (2.75e24 m): refused, naming the marker and the frame.

The corpus is built from the Sample01-like fixtures of tests/data (walk_pc_int/real.c3d, made by
make_fixtures.py, and the ezc3d-written c3d_fp_type3.c3d); the big random sweep is ``slow``.
"""

from __future__ import annotations

import json
import random
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from skatesim.errors import TrialFormatError
from skatesim.io.c3d_check import check_c3d_structure

DATA = Path(__file__).resolve().parent / "data"
WALK_INT = DATA / "walk_pc_int.c3d"
WALK_REAL = DATA / "walk_pc_real.c3d"
FP3 = DATA / "c3d_fp_type3.c3d"

_CHILD = r"""
import json, sys, warnings
warnings.simplefilter("ignore")
from skatesim.errors import SkatesimError
from skatesim.io.c3d import read_c3d
for line in sys.stdin:
    p = line.strip()
    if not p:
        continue
    print(json.dumps({"path": p, "start": True}), flush=True)
    try:
        r = read_c3d(p)
        out = {"path": p, "outcome": "ok", "frames": r.points.n_samples}
    except SkatesimError as e:
        out = {"path": p, "outcome": type(e).__name__, "msg": str(e)}
    except BaseException as e:  # any other exception type is a failure of the reader
        out = {"path": p, "outcome": "other:" + type(e).__name__, "msg": str(e)}
    print(json.dumps(out), flush=True)
"""


def read_in_child(paths: list[Path], timeout: float = 120.0) -> dict[str, dict]:
    """Read `paths` with read_c3d in one child process; fail on a crash or a hang."""
    pytest.importorskip("ezc3d")
    proc = subprocess.run([sys.executable, "-c", _CHILD], input="\n".join(map(str, paths)) + "\n",
                          capture_output=True, text=True, timeout=timeout)
    results, last = {}, None
    for line in proc.stdout.splitlines():
        d = json.loads(line)
        if d.get("start"):
            last = d["path"]
        else:
            results[d["path"]] = d
            last = None
    assert proc.returncode == 0 and last is None, (
        f"the reader died (return code {proc.returncode}) on {last}: {proc.stderr[-2000:]}")
    assert len(results) == len(paths)
    return results


def _layout(raw: bytes):
    p_off = (raw[0] - 1) * 512
    p_end = p_off + raw[p_off + 2] * 512
    data_start = struct.unpack_from("<H", raw, 16)[0]
    return p_off, p_end, (data_start - 1) * 512


def _need(raw: bytes) -> int:
    """Bytes a complete file needs (header counts; Intel files), derived here independently."""
    n_points, n_analog, first, last = struct.unpack_from("<4H", raw, 2)
    scale = struct.unpack_from("<f", raw, 12)[0]
    word = 2 if scale > 0 else 4
    return _layout(raw)[2] + (last - first + 1) * (4 * n_points + n_analog) * word


def build_corpus(src: Path, out: Path, *, n_cuts: int, n_flips: int, seed: int) -> dict[str, str]:
    """Damaged copies of `src` in `out`: {file name: kind}."""
    raw = src.read_bytes()
    p_off, p_end, d_off = _layout(raw)
    need = _need(raw)
    out.mkdir(parents=True, exist_ok=True)
    rng = random.Random(seed)
    cases: dict[str, bytes] = {}
    kinds: dict[str, str] = {}

    def add(name, data, kind):
        cases[name], kinds[name] = data, kind

    cuts = {0, 1, 2, 100, 511, 512, 513, 516, 520, p_off + 50, p_end - 1, p_end, d_off, d_off + 1,
            need - 1}
    cuts |= {int(x) for x in np.linspace(0, need - 1, n_cuts)}
    for c in sorted(cuts):
        add(f"cut_{c:07d}.c3d", raw[:c], "cut")
    for k in range(n_flips):
        b = bytearray(raw)
        for _ in range(rng.choice([1, 1, 2, 3])):
            b[rng.randrange(p_off, p_end)] = rng.randrange(256)
        add(f"flip_{k:03d}.c3d", bytes(b), "flip")
    for block in (0, 1, raw[0] + 1, raw[0] + 2, raw[0] + 5, 255):
        b = bytearray(raw)
        b[0] = block
        add(f"pblock_{block:03d}.c3d", bytes(b), "pointer")
    for word, value in ((1, 60000), (2, 65000), (4, 65535), (8, 1), (8, 0), (8, 9999), (9, 0)):
        b = bytearray(raw)
        struct.pack_into("<H", b, 2 * word, value)
        add(f"hword_{word}_{value}.c3d", bytes(b), "header")
    for name, pos, value in (("proc", p_off + 3, 99), ("nblocks", p_off + 2, 200),
                             ("nblocks0", p_off + 2, 0), ("key", 1, 0x51)):
        b = bytearray(raw)
        b[pos] = value
        add(f"param_{name}.c3d", bytes(b), "header")
    for name, data in cases.items():
        (out / name).write_bytes(data)
    return kinds


def _check_outcomes(results, kinds, out: Path):
    for name, kind in kinds.items():
        r = results[str(out / name)]
        assert not r["outcome"].startswith("other:"), (name, r)
        if r["outcome"] != "ok":
            msg = r["msg"]
            assert str(out / name) in msg and "\n" not in msg and "Traceback" not in msg, (name, msg)
        if kind == "cut":
            assert r["outcome"] == "TrialFormatError", (name, r)


def test_damaged_copies_give_one_clear_error_and_never_crash(tmp_path):
    corpora = {src: build_corpus(src, tmp_path / src.stem, n_cuts=12, n_flips=12, seed=11)
               for src in (WALK_INT, WALK_REAL, FP3)}
    paths = [tmp_path / src.stem / n for src, kinds in corpora.items() for n in kinds]
    results = read_in_child(paths, timeout=60.0)
    for src, kinds in corpora.items():
        _check_outcomes(results, kinds, tmp_path / src.stem)
    cuts = [p for p in paths if p.name.startswith("cut_")]
    assert len(cuts) >= 3 * 20
    assert all(results[str(p)]["outcome"] == "TrialFormatError" for p in cuts)


@pytest.mark.slow
@pytest.mark.parametrize("src", [WALK_INT, WALK_REAL, FP3], ids=lambda p: p.name)
def test_big_sweep_of_damaged_copies(tmp_path, src):
    kinds = build_corpus(src, tmp_path, n_cuts=300, n_flips=400, seed=2026)
    results = read_in_child([tmp_path / n for n in kinds], timeout=600.0)
    _check_outcomes(results, kinds, tmp_path)


# ------------------------------------------------------------ the checks one by one
def _cut(tmp_path, src, n):
    p = tmp_path / f"cut{n}.c3d"
    p.write_bytes(src.read_bytes()[:n])
    return p


def test_cut_right_after_the_header(tmp_path):
    with pytest.raises(TrialFormatError, match=r"cut512\.c3d: not a readable C3D file: 512 bytes"):
        check_c3d_structure(_cut(tmp_path, WALK_INT, 512))


def test_cut_inside_the_parameter_section(tmp_path):
    raw = FP3.read_bytes()  # 13 parameter blocks
    p_off, p_end, _ = _layout(raw)
    n = p_off + 2000
    assert n < p_end
    with pytest.raises(TrialFormatError,
                       match=rf"parameter section announces {(p_end - p_off) // 512} block\(s\) "
                             rf"\(bytes {p_off}-{p_end}\) but the file has only {n} bytes"):
        check_c3d_structure(_cut(tmp_path, FP3, n))


def test_short_data_section_is_refused_naming_both_frame_counts(tmp_path):
    raw = WALK_REAL.read_bytes()
    n_points, n_analog, first, last = struct.unpack_from("<4H", raw, 2)
    per_frame = (4 * n_points + n_analog) * 4
    d_off = _layout(raw)[2]
    n = d_off + 17 * per_frame + 100  # 17 whole frames and a part of the 18th
    with pytest.raises(TrialFormatError,
                       match=rf"shorter than the header announces: {last - first + 1} frames.*"
                             r"only 17 whole frame\(s\) of 30"):
        check_c3d_structure(_cut(tmp_path, WALK_REAL, n))


def test_shifted_parameter_block_pointer(tmp_path):
    b = bytearray(WALK_INT.read_bytes())
    b[0] += 2  # points into the data section
    p = tmp_path / "shifted.c3d"
    p.write_bytes(bytes(b))
    with pytest.raises(TrialFormatError, match=r"shifted\.c3d: not a readable C3D file"):
        check_c3d_structure(p)


def test_record_pointer_outside_the_section(tmp_path):
    b = bytearray(WALK_INT.read_bytes())
    p_off = _layout(bytes(b))[0]
    pos = p_off + 4  # the first record: the POINT group; its next pointer follows the name
    n = abs(struct.unpack_from("b", b, pos)[0])
    struct.pack_into("<h", b, pos + 2 + n, 30000)
    p = tmp_path / "pointer.c3d"
    p.write_bytes(bytes(b))
    with pytest.raises(TrialFormatError, match="outside the parameter section"):
        check_c3d_structure(p)


def test_not_a_c3d_file(tmp_path):
    p = tmp_path / "notes.c3d"
    p.write_bytes(b"hello, this is text" * 100)
    with pytest.raises(TrialFormatError, match=r"notes\.c3d: .*not the C3D key 0x50"):
        check_c3d_structure(p)


def test_check_reports_the_layout_of_a_good_file():
    s = check_c3d_structure(WALK_INT)
    assert (s["n_points"], s["n_frames"], s["integer"], s["processor"]) == (5, 30, True, "intel")
    assert s["bytes_per_frame"] == (4 * 5 + 8 * 4) * 2 and s["analog_rate_fix"] is None


def test_absurd_coordinates_are_refused_naming_marker_and_frame(tmp_path):
    pytest.importorskip("ezc3d")
    from skatesim.io.c3d import read_c3d

    raw = bytearray(WALK_REAL.read_bytes())
    n_points, n_analog = struct.unpack_from("<2H", raw, 2)
    d_off = _layout(bytes(raw))[2]
    frame, marker = 7, 3  # LFT2
    pos = d_off + frame * (4 * n_points + n_analog) * 4 + marker * 16
    struct.pack_into("<f", raw, pos, 2.75e27)  # mm: 2.75e24 m, as seen in a corrupted real file
    p = tmp_path / "absurd.c3d"
    p.write_bytes(bytes(raw))
    with pytest.raises(TrialFormatError, match=r"absurd\.c3d: marker 'LFT2' at frame 7 .*corrupted"):
        read_c3d(p)
