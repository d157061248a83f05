"""Write the small motion-capture fixtures in this folder (run: ``python tests/data/make_fixtures.py``).

Every file here is made by this script from numbers it computes (numpy and the standard
library only; it does not import skatesim), so the data belongs to the project (MIT) and a
fresh clone has it. They stand in for the third-party samples of ``../shared/data``
(which CI's clone does not have) and reproduce the features the readers' tests need:

``walk_{pc,dec,sgi}_{int,real}.c3d``
    One synthetic recording stored six ways, like the c3d.org sample suite: PC (Intel),
    DEC (VAX) and SGI (MIPS, big-endian) processor formats, integer and real data.
    5 points at 50 Hz, 30 frames, millimetres; point ``LFT1`` is invalid (residual < 0)
    for 3 interior frames; 8 analog channels at 200 Hz (4 per frame) with
    ANALOG:SCALE/OFFSET/GEN_SCALE and units ``nt``/``ntmm``/``d.u.``; three events
    (RIC, RHS, RTO) in the C3D header only.
``lab_qualisys.c3d``
    A Qualisys-style PC real file: 6 points at 200 Hz, 20 frames starting at header frame
    705, 8 analog channels (``FP1_FX`` ...) in V at 2000 Hz, an ``EVENT`` group, a
    ``MANUFACTURER`` group.
``forceplate.c3d``
    2 frames at 250 Hz, 3 points, 16 force channels in N at 1000 Hz.
``markers_comma.trc``
    A TRC in mm, comma-separated with trailing empty cells, a blank line after the header,
    ``NumFrames`` (652) larger than the 12 frames stored.
``inverse_kin.mot``
    An OpenSim motion file, comma-separated with trailing empty cells, ``inDegrees=yes``,
    ``nRows`` (250) larger than the 10 rows stored.

The output is deterministic: ``tests/test_data_fixtures.py`` re-runs this script into a
temporary folder and checks that it gives these files byte for byte.
"""

from __future__ import annotations

import struct
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

INTEL, DEC, MIPS = 84, 85, 86


# --------------------------------------------------------------------- C3D writer
class _Enc:
    """Numbers in one processor format."""

    def __init__(self, processor: int):
        self.processor = processor
        self.end = ">" if processor == MIPS else "<"

    def i16(self, *v) -> bytes:
        return struct.pack(f"{self.end}{len(v)}h", *[int(x) for x in v])

    def u16(self, *v) -> bytes:
        return struct.pack(f"{self.end}{len(v)}H", *[int(x) for x in v])

    def f32(self, *v) -> bytes:
        if self.processor != DEC:
            return struct.pack(f"{self.end}{len(v)}f", *[float(x) for x in v])
        out = b""
        for x in v:  # VAX F_floating: IEEE of 4 x, 16-bit words swapped
            b = struct.pack("<f", 4.0 * float(x))
            out += b[2:4] + b[0:2]
        return out


def _param(enc: _Enc, group_id: int, name: str, kind: str, value, desc: str = "") -> bytes:
    """One parameter record without its 'offset to next' field: (head, tail)."""
    if kind == "char":
        items = [value] if isinstance(value, str) else list(value)
        width = max([len(s) for s in items] + [1])
        data = b"".join(s.ljust(width).encode("ascii") for s in items)
        dtype, dims = -1, ([width] if isinstance(value, str) else [width, len(items)])
    elif kind in ("int", "float"):
        arr = np.asarray(value, dtype=float)
        dims = list(arr.shape[::-1])  # C3D: first dimension varies fastest
        flat = arr.ravel()  # row-major of (d_last, ..., d_first) == first dimension fastest
        dtype = 2 if kind == "int" else 4
        data = enc.i16(*flat) if kind == "int" else enc.f32(*flat)
    else:
        raise ValueError(kind)
    nb = name.encode("ascii")
    head = struct.pack("bb", len(nb), group_id) + nb
    body = struct.pack("bB", dtype, len(dims)) + bytes(dims) + data
    body += struct.pack("B", len(desc)) + desc.encode("ascii")
    return head, body


def _parameter_section(enc: _Enc, groups: list[tuple[str, list[tuple]]]) -> bytes:
    records = []
    for gid, (gname, params) in enumerate(groups, start=1):
        gb = gname.encode("ascii")
        records.append((struct.pack("bb", len(gb), -gid) + gb, struct.pack("B", 0)))
        for p in params:
            records.append(_param(enc, gid, *p))
    out = b""
    for k, (head, body) in enumerate(records):
        nxt = 0 if k == len(records) - 1 else len(body) + 2  # from the start of the offset field
        out += head + enc.i16(nxt) + body
    return out


def write_c3d(path: Path, *, processor: int, integer: bool, points_mm: np.ndarray,
              invalid: np.ndarray, labels: list[str], rate: float, scale: float,
              analog_raw: np.ndarray | None = None, analog_labels=(), analog_units=(),
              analog_scale=(), analog_offset=(), gen_scale: float = 1.0, ratio: int = 1,
              first_frame: int = 1, header_events=(), event_group=None,
              manufacturer=None, x_screen="+X", y_screen="+Z") -> None:
    """Write a C3D file.

    points_mm: (F, M, 3) coordinates (integer files: multiples of `scale`);
    invalid: (F, M) bool, stored with residual -1; analog_raw: (F * ratio, C) raw values
    (integers for integer files), with ``value = (raw - offset) * scale * gen_scale``.
    """
    enc = _Enc(processor)
    n_frames, n_points = points_mm.shape[:2]
    n_analog = 0 if analog_raw is None else analog_raw.shape[1]
    point_scale = abs(scale) if integer else -abs(scale)

    # data section
    frames = []
    for f in range(n_frames):
        if integer:
            words = []
            for m in range(n_points):
                if invalid[f, m]:
                    words += [0, 0, 0, -1]
                else:
                    q = np.rint(points_mm[f, m] / abs(scale)).astype(int)
                    assert np.all(np.abs(q) < 32767), "point out of the int16 range"
                    words += [*q, 0]
            rec = enc.i16(*words)
            if n_analog:
                rec += enc.i16(*analog_raw[f * ratio:(f + 1) * ratio].ravel())
        else:
            vals = []
            for m in range(n_points):
                vals += [0.0, 0.0, 0.0, -1.0] if invalid[f, m] else [*points_mm[f, m], 0.0]
            rec = enc.f32(*vals)
            if n_analog:
                rec += enc.f32(*analog_raw[f * ratio:(f + 1) * ratio].ravel())
        frames.append(rec)
    data = b"".join(frames)

    # parameter section (its size decides DATA_START: fixed point iteration, 2 passes)
    data_start = 3
    for _ in range(3):
        point = [
            ("USED", "int", n_points),
            ("SCALE", "float", point_scale),
            ("RATE", "float", rate),
            ("DATA_START", "int", data_start),
            ("FRAMES", "int", n_frames),
            ("LABELS", "char", list(labels)),
            ("DESCRIPTIONS", "char", ["" for _ in labels]),
            ("UNITS", "char", "mm"),
            ("X_SCREEN", "char", x_screen),
            ("Y_SCREEN", "char", y_screen),
        ]
        groups = [("POINT", point)]
        if n_analog:
            groups.append(("ANALOG", [
                ("USED", "int", n_analog),
                ("LABELS", "char", list(analog_labels)),
                ("DESCRIPTIONS", "char", ["" for _ in analog_labels]),
                ("SCALE", "float", list(analog_scale)),
                ("OFFSET", "int", list(analog_offset)),
                ("GEN_SCALE", "float", gen_scale),
                ("UNITS", "char", list(analog_units)),
                ("RATE", "float", rate * ratio),
                ("FORMAT", "char", "SIGNED"),
                ("BITS", "int", 16),
            ]))
        if event_group:
            labels_e = [e[0] for e in event_group]
            times = [[divmod(e[1], 60.0)[0], divmod(e[1], 60.0)[1]] for e in event_group]
            groups.append(("EVENT", [
                ("USED", "int", len(event_group)),
                ("CONTEXTS", "char", [e[2] for e in event_group]),
                ("LABELS", "char", labels_e),
                ("DESCRIPTIONS", "char", ["" for _ in event_group]),
                ("TIMES", "float", times),
            ]))
        if manufacturer:
            groups.append(("MANUFACTURER", [("COMPANY", "char", manufacturer[0]),
                                            ("SOFTWARE", "char", manufacturer[1])]))
        params = _parameter_section(enc, groups)
        n_blocks = (4 + len(params) + 511) // 512
        if data_start == 2 + n_blocks:
            break
        data_start = 2 + n_blocks
    block = struct.pack("BBBB", 1, 80, n_blocks, processor) + params
    block = block.ljust(512 * n_blocks, b"\0")

    # header (block 1): 256 16-bit words
    h = bytearray(512)
    h[0:2] = bytes([2, 80])
    h[2:12] = enc.u16(n_points, n_analog * ratio, first_frame, first_frame + n_frames - 1, 10)
    h[12:16] = enc.f32(point_scale)
    h[16:20] = enc.u16(data_start, ratio)
    h[20:24] = enc.f32(rate)
    if header_events:
        h[298:302] = enc.u16(12345, len(header_events))
        for k, (label, t) in enumerate(header_events):
            h[304 + 4 * k:308 + 4 * k] = enc.f32(t)
            h[376 + k] = 1
            h[396 + 4 * k:400 + 4 * k] = label.ljust(4)[:4].encode("ascii")
    out = bytes(h) + block + data
    out = out.ljust((len(out) + 511) // 512 * 512, b"\0")
    path.write_bytes(out)


# ---------------------------------------------------------------- the recordings
WALK_SCALE = 1.0 / 12.0  # mm per integer unit (0.08333 mm), as in the c3d.org samples
WALK_LABELS = ["RFT1", "RFT2", "LFT1", "LFT2", "HEAD"]
WALK_ANALOG = ["FX1", "FY1", "FZ1", "MX1", "MY1", "MZ1", "CH7", "CH8"]
WALK_UNITS = ["nt", "nt", "nt", "ntmm", "ntmm", "ntmm", "d.u.", "d.u."]
WALK_SCALES = [-0.86, -0.884, -1.488, -239.36, -241.1, -120.5, 1.0, 1.0]
WALK_RATE, WALK_FRAMES, WALK_RATIO = 50.0, 30, 4


def walk_data():
    """Points (F, M, 3) in mm on the integer grid, invalid mask, raw analog words."""
    t = np.arange(WALK_FRAMES) / WALK_RATE
    base = np.array([[120.0, 80.0, 40.0], [250.0, 95.0, 30.0], [100.0, -90.0, 45.0],
                     [230.0, -100.0, 35.0], [180.0, 0.0, 1650.0]])
    pts = np.empty((WALK_FRAMES, len(WALK_LABELS), 3))
    for m in range(len(WALK_LABELS)):
        pts[:, m, 0] = base[m, 0] + 1200.0 * t + 15.0 * np.sin(2 * np.pi * 1.1 * t + m)
        pts[:, m, 1] = base[m, 1] + 8.0 * np.cos(2 * np.pi * 0.9 * t + m)
        pts[:, m, 2] = base[m, 2] + 25.0 * np.sin(2 * np.pi * 1.3 * t + 0.5 * m) ** 2
    pts = np.rint(pts / WALK_SCALE) * WALK_SCALE  # integer and real files hold the same points
    invalid = np.zeros((WALK_FRAMES, len(WALK_LABELS)), bool)
    invalid[11:14, WALK_LABELS.index("LFT1")] = True  # an interior gap of 3 frames (0.08 s)
    n = WALK_FRAMES * WALK_RATIO
    k = np.arange(n)
    raw = np.empty((n, len(WALK_ANALOG)), dtype=int)
    for c in range(len(WALK_ANALOG)):  # 12-bit words around the 2048 offset
        raw[:, c] = 2048 + np.rint(600 * np.sin(2 * np.pi * k / (37.0 + 5 * c) + c + 0.3)).astype(int)
    return pts, invalid, raw


WALK_EVENTS = [("RIC", 0.12), ("RHS", 0.30), ("RTO", 0.46)]


def write_walk(directory: Path) -> list[Path]:
    pts, invalid, raw = walk_data()
    out = []
    for proc, pname in ((INTEL, "pc"), (DEC, "dec"), (MIPS, "sgi")):
        for integer in (True, False):
            path = directory / f"walk_{pname}_{'int' if integer else 'real'}.c3d"
            write_c3d(path, processor=proc, integer=integer, points_mm=pts, invalid=invalid,
                      labels=WALK_LABELS, rate=WALK_RATE, scale=WALK_SCALE, analog_raw=raw,
                      analog_labels=WALK_ANALOG, analog_units=WALK_UNITS,
                      analog_scale=WALK_SCALES, analog_offset=[2048] * len(WALK_ANALOG),
                      gen_scale=0.5, ratio=WALK_RATIO, header_events=WALK_EVENTS)
            out.append(path)
    return out


LAB_LABELS = ["L_IAS", "L_IPS", "R_IPS", "R_IAS", "SNJ", "SXS"]
LAB_ANALOG = ["FP1_FX", "FP1_FY", "FP1_FZ", "FP1_MX", "FP1_MY", "FP1_MZ", "Nothing", "Channel_08"]
LAB_RATE, LAB_FRAMES, LAB_RATIO, LAB_FIRST = 200.0, 20, 10, 705  # header frame numbers are 1-based
LAB_EVENTS = [("LHS", 3.5225, "Left"), ("RTO", 3.54, "Right"), ("RHS", 3.5625, "Right"),
              ("LTO", 3.6, "Left")]


def write_lab(directory: Path) -> Path:
    t = np.arange(LAB_FRAMES) / LAB_RATE
    base = np.array([[-120.0, 110.0, 960.0], [-250.0, 60.0, 1000.0], [-250.0, -60.0, 1000.0],
                     [-120.0, -110.0, 960.0], [-60.0, 0.0, 1420.0], [-20.0, 0.0, 1250.0]])
    pts = base[None] + np.stack([1300.0 * t, 5.0 * np.sin(2 * np.pi * 2 * t),
                                 10.0 * np.cos(2 * np.pi * 2 * t)], axis=1)[:, None, :]
    n = LAB_FRAMES * LAB_RATIO
    k = np.arange(n)
    raw = np.stack([0.1 * (c + 1) * np.sin(2 * np.pi * k / 50.0 + c) for c in range(len(LAB_ANALOG))],
                   axis=1).astype(np.float32)
    path = directory / "lab_qualisys.c3d"
    write_c3d(path, processor=INTEL, integer=False, points_mm=pts,
              invalid=np.zeros(pts.shape[:2], bool), labels=LAB_LABELS, rate=LAB_RATE,
              scale=0.076, analog_raw=raw, analog_labels=LAB_ANALOG,
              analog_units=["V"] * len(LAB_ANALOG), analog_scale=[1.0] * len(LAB_ANALOG),
              analog_offset=[0] * len(LAB_ANALOG), gen_scale=1.0, ratio=LAB_RATIO,
              first_frame=LAB_FIRST, event_group=LAB_EVENTS,
              manufacturer=("Qualisys-like", "make_fixtures.py"), x_screen="+X", y_screen="+Z")
    return path


def write_forceplate(directory: Path) -> Path:
    pts = np.array([[[10.0, 20.0, 30.0], [110.0, 20.0, 30.0], [10.0, 120.0, 30.0]],
                    [[10.5, 20.0, 30.0], [110.5, 20.0, 30.0], [10.5, 120.0, 30.0]]])
    n_ch, ratio = 16, 4
    raw = (np.arange(2 * ratio)[:, None] * 0.01 + np.arange(n_ch)[None, :] * 0.1).astype(np.float32)
    path = directory / "forceplate.c3d"
    write_c3d(path, processor=INTEL, integer=False, points_mm=pts,
              invalid=np.zeros((2, 3), bool), labels=["LPSIS", "RPSIS", "LASIS"], rate=250.0,
              scale=0.037, analog_raw=raw,
              analog_labels=[f"Channel_{i + 1:02d}" for i in range(n_ch)],
              analog_units=["N"] * n_ch, analog_scale=[-131.0 + i for i in range(n_ch)],
              analog_offset=[0] * n_ch, gen_scale=1.0, ratio=ratio, first_frame=1166)
    return path


# ------------------------------------------------------------------ TRC and MOT
TRC_MARKERS = ["ASISl", "ASISr", "PSISl", "CLAV_ant", "BOITE_gauche_ext", "EPICl"]


def write_trc(directory: Path) -> Path:
    n, rate = 12, 100.0
    t = np.arange(n) / rate
    width = 2 + 3 * len(TRC_MARKERS) + 3  # trailing empty cells, as a spreadsheet export has

    def row(cells):
        cells = [str(c) for c in cells]
        return ",".join(cells + [""] * (width - len(cells)))

    lines = [row(["PathFileType", 4, "(X/Y/Z)", "markers_comma.trc"]),
             row(["DataRate", "CameraRate", "NumFrames", "NumMarkers", "Units", "OrigDataRate",
                  "OrigDataStartFrame", "OrigNumFrames"]),
             row([100, 100, 652, len(TRC_MARKERS), "mm", 100, 0, 652]),
             row(["Frame#", "Time"] + [c for mk in TRC_MARKERS for c in (mk, "", "")]),
             row(["", ""] + [f"{a}{i + 1}" for i in range(len(TRC_MARKERS)) for a in "XYZ"]),
             ""]
    base = np.array([[733.7041, 80.9832, 191.8668], [735.25, 82.5, -40.125], [560.5, 90.0, 150.0],
                     [760.0, 420.0, 80.0], [300.0, 310.5, 600.0], [700.0, 150.0, 400.0]])
    for i in range(n):
        vals = (base + np.array([2.5, -1.25, 0.5]) * i).ravel()
        lines.append(row([i + 1, f"{t[i]:.2f}"] + [f"{v:.4f}" for v in vals]))
    path = directory / "markers_comma.trc"
    path.write_text("\n".join(lines) + "\n", encoding="ascii")
    return path


MOT_COLUMNS = ["time", "thorax_tilt", "thorax_list", "thorax_rotation", "thorax_tx", "thorax_ty",
               "thorax_tz", "elbow_flexion"]


def write_mot(directory: Path) -> Path:
    n = 10
    width = len(MOT_COLUMNS)

    def row(cells):
        cells = [str(c) for c in cells]
        return ",".join(cells + [""] * (width - len(cells)))

    lines = [row(["Coordinates"]), row(["version=1"]), row(["nRows=250"]),
             row([f"nColumns={width}"]), row(["inDegrees=yes"]), row([]),
             row(["Units are S.I. units (second, meters, Newtons, ...)"]),
             row(["Angles are in degrees."]), row([]), row(["endheader"]), row(MOT_COLUMNS)]
    for i in range(n):
        t = 1.56 + 0.01 * i
        vals = [-27.90807185 - 0.2 * i, -5.48905351 - 0.03 * i, 15.19796161 - 0.07 * i,
                -0.61262157 + 0.0003 * i, 0.59430148 - 0.0008 * i, 0.11781027 - 0.0005 * i,
                80.0 + 1.5 * i]
        lines.append(row([f"{t:.2f}"] + [f"{v:.8f}" for v in vals]))
    path = directory / "inverse_kin.mot"
    path.write_text("\n".join(lines) + "\n", encoding="ascii")
    return path


def write_all(directory: Path = HERE) -> list[Path]:
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    return [*write_walk(directory), write_lab(directory), write_forceplate(directory),
            write_trc(directory), write_mot(directory)]


if __name__ == "__main__":
    for p in write_all(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE):
        print(f"{p} ({p.stat().st_size} bytes)")
