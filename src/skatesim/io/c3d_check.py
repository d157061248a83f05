"""Structural check of a C3D file in pure Python, before ezc3d reads it.

ezc3d 1.7 trusts the numbers a C3D file announces: a file cut right after
its header or inside its parameter section made it crash the process
(segmentation fault), another cut made it hang for more than a minute, and a
shifted parameter-block pointer made it allocate more than 3 GB. A truncated
data section was read as fewer frames without a word. :func:`check_c3d_structure`
reads only the header and walks the parameter section, checking every
pointer, dimension and size against the file's length, so that such a file
gives one :class:`~skatesim.errors.TrialFormatError` instead.

What is checked (C3D file format, c3d.org "The C3D File Format User Guide"):

Header (block 1, 512 bytes)
    byte 0: the parameter section's first block (1-based, >= 2), byte 1: the
    key 0x50; the header's points, analog samples per frame, first/last
    frame, scale factor, data start block, analog samples per point frame and
    frame rate (finite, > 0).
Parameter section
    its 4-byte head (number of blocks, processor type 84 Intel /
    85 DEC / 86 SGI-MIPS, the last refused as ezc3d 1.7 does not read it);
    the announced blocks inside the file; each group or parameter record
    inside the section, its next-record pointer inside the section and at
    the record's end, its data type (-1, 1, 2, 4), dimensions and data size
    inside the section; no character parameter without dimensions (ezc3d
    1.7 crashes on one); ``ANALOG:SCALE`` and ``ANALOG:OFFSET`` with a value
    per analog channel (ezc3d 1.7 crashes on a missing one).
Data section
    the data start block after the parameter section's first block and
    ``frames x (points x 4 + analog samples per frame)`` words of 2 (integer
    files, scale > 0) or 4 bytes (float files, scale < 0) inside the file. A
    shorter data section is refused, naming the frames announced and the
    whole frames present: ezc3d would otherwise read part of the frames
    silently (or not return at all).
"""

from __future__ import annotations

import math
import os
import struct
from pathlib import Path

from skatesim.errors import TrialFormatError

__all__ = ["check_c3d_structure", "patched_analog_rate", "INTEL", "DEC", "MIPS"]

INTEL, DEC, MIPS = 84, 85, 86
_BLOCK = 512
_KEY = 0x50
_MAX_DIMS = 7  # the C3D format allows at most 7 dimensions per parameter


def _dec_float(b: bytes) -> float:
    """A VAX/DEC F_floating number: IEEE single with swapped 16-bit words, times 4."""
    return struct.unpack("<f", b[2:4] + b[0:2])[0] / 4.0


class _Reader:
    def __init__(self, raw: bytes, processor: int):
        self.raw = raw
        self.processor = processor
        self.end = ">" if processor == MIPS else "<"

    def u16(self, off: int) -> int:
        return struct.unpack_from(f"{self.end}H", self.raw, off)[0]

    def i16(self, off: int) -> int:
        return struct.unpack_from(f"{self.end}h", self.raw, off)[0]

    def f32(self, off: int) -> float:
        b = self.raw[off:off + 4]
        if self.processor == DEC:
            return _dec_float(b)
        return struct.unpack(f"{self.end}f", b)[0]


def _fail(where: str, problem: str, fix: str = "re-export the file from the capture software, "
          "or copy it again if it was cut short") -> TrialFormatError:
    return TrialFormatError(f"{where}: not a readable C3D file: {problem}; {fix}")


def check_c3d_structure(path: str | os.PathLike) -> dict:
    """Check the header and parameter section of a C3D file against its size.

    Parameters
    ----------
    path : path-like
        The ``.c3d`` file.

    Returns
    -------
    dict
        What the header announces: ``processor`` (``"intel"``, ``"dec"``),
        ``n_points``, ``analog_per_frame`` (analog samples of all channels in
        one point frame), ``first_frame`` and ``last_frame`` (1-based, as
        stored), ``n_frames``, ``scale``, ``integer`` (bool), ``data_start``
        (block, 1-based), ``frame_rate`` (Hz), ``parameter_block``,
        ``parameter_blocks``, ``bytes_per_frame``, ``file_size`` (bytes),
        ``n_records`` (groups and parameters walked), ``analog_rate_fix``
        (None, or where ``ANALOG:RATE`` disagrees with the header's analog
        samples per frame: ``analog_rate``, ``point_rate`` (Hz),
        ``header_ratio``, the byte ``offset`` and ``dtype`` of the value;
        see :func:`patched_analog_rate`).

    Raises
    ------
    TrialFormatError
        One line naming the file and the first inconsistency found (and the
        numbers involved); SGI/MIPS files with a message that says to
        re-export them as PC (Intel) or DEC files.
    """
    path = Path(path)
    where = str(path)
    try:
        size = path.stat().st_size
        with open(path, "rb") as fh:
            head = fh.read(_BLOCK)
    except OSError as exc:
        raise TrialFormatError(f"{where}: cannot read the file ({exc.strerror or exc})") from None
    if size < 2 * _BLOCK or len(head) < _BLOCK:
        raise _fail(where, f"{size} bytes, shorter than a header block and a parameter block "
                    f"({2 * _BLOCK} bytes)")
    p_block, key = head[0], head[1]
    if key != _KEY:
        raise _fail(where, f"the header's second byte is 0x{key:02x}, not the C3D key 0x50 "
                    "(is it a C3D file?)", "check that the file is a C3D file")
    if p_block < 2:
        raise _fail(where, f"the header points to parameter block {p_block} (must be >= 2)")
    p_off = (p_block - 1) * _BLOCK
    if p_off + 4 > size:
        raise _fail(where, f"the header points to parameter block {p_block} at byte {p_off}, "
                    f"beyond the end of the file ({size} bytes)")
    with open(path, "rb") as fh:
        fh.seek(p_off)
        phead = fh.read(4)
    n_blocks, proc = phead[2], phead[3]
    # The section's own key byte (0x50) is not checked: ezc3d ignores it and writes 0 there.
    if proc == MIPS:
        raise TrialFormatError(
            f"{where}: cannot read this C3D file: it is stored in the SGI/MIPS (big-endian) "
            "processor format, which the C3D reader (ezc3d 1.7) does not support; re-export it "
            "from the capture software (or convert it with another C3D tool) as a PC (Intel) or "
            "DEC C3D file")
    if proc not in (INTEL, DEC):
        raise _fail(where, f"unknown processor type {proc} in the parameter section "
                    "(84 Intel, 85 DEC, 86 SGI/MIPS)")
    if n_blocks < 1:
        raise _fail(where, "the parameter section announces 0 blocks")
    p_end = p_off + n_blocks * _BLOCK
    if p_end > size:
        raise _fail(where, f"the parameter section announces {n_blocks} block(s) "
                    f"(bytes {p_off}-{p_end}) but the file has only {size} bytes")
    with open(path, "rb") as fh:
        fh.seek(0)
        raw = fh.read(p_end)
    rd = _Reader(raw, proc)
    n_points = rd.u16(2)
    analog_per_frame = rd.u16(4)
    first, last = rd.u16(6), rd.u16(8)
    scale = rd.f32(12)
    data_start = rd.u16(16)
    analog_ratio = rd.u16(18)
    rate = rd.f32(20)
    if not (math.isfinite(scale) and math.isfinite(rate)):
        raise _fail(where, f"the header's scale ({scale!r}) or frame rate ({rate!r}) is not a "
                    "finite number")
    if rate <= 0 or rate > 1e6:
        raise _fail(where, f"the header's frame rate is {rate:g} Hz")

    # ---- the parameter records: every pointer and size inside [p_off + 4, p_end)
    params = _walk_parameters(rd, where, p_off + 4, p_end)

    n_frames = last - first + 1 if last >= first else 0
    # Files with more than 65535 frames store the count in POINT:FRAMES (or as a float in
    # POINT:LONG_FRAMES); the header's 16-bit last frame is then saturated.
    for key_ in ("LONG_FRAMES", "FRAMES"):
        v = params.get(("POINT", key_))
        if v is not None and last == 0xFFFF and v > n_frames:
            n_frames = int(v)
            break
    if data_start <= p_block:
        raise _fail(where, f"the header's data start block {data_start} is not after the "
                    f"parameter section (block {p_block})")
    word = 2 if scale > 0 else 4
    bytes_per_frame = (4 * n_points + analog_per_frame) * word
    d_off = (data_start - 1) * _BLOCK
    need = d_off + n_frames * bytes_per_frame
    if need > size:
        have = max(0, (size - d_off) // bytes_per_frame) if bytes_per_frame else 0
        raise _fail(
            where, f"the data section is shorter than the header announces: {n_frames} frames "
            f"of {bytes_per_frame} bytes from block {data_start} need {need} bytes, the file has "
            f"{size} (only {have} whole frame(s) of {n_frames})")
    if analog_per_frame:
        if not analog_ratio or analog_per_frame % analog_ratio:
            raise _fail(where, f"the header announces {analog_per_frame} analog samples per frame "
                        f"in {analog_ratio} sub-frame(s): not a whole number of channels")
        n_channels = analog_per_frame // analog_ratio
        dims = params.get("dims", {})
        for key_ in ("SCALE", "OFFSET"):
            # ezc3d 1.7 reads one value per channel without checking (a missing or short
            # ANALOG:SCALE crashed it).
            dt_dims = dims.get(("ANALOG", key_))
            count = 0
            if dt_dims is not None:
                count = 1
                for d in dt_dims[1]:
                    count *= d
            if count < n_channels:
                raise _fail(where, f"ANALOG:{key_} has {count} value(s) for the {n_channels} "
                            "analog channels the header announces")
    analog_rate_fix = None
    a_rate = params.get(("ANALOG", "RATE"))
    if analog_per_frame and a_rate is not None and abs(a_rate / rate - analog_ratio) > 1e-6:
        # ezc3d 1.7 takes the analog samples per frame from ANALOG:RATE / POINT:RATE, not from
        # the header, and then misreads the points too (frames shift); the reader reads a copy
        # whose ANALOG:RATE agrees with the header and leaves the analogs out.
        off, dtype = params["offsets"][("ANALOG", "RATE")]
        analog_rate_fix = {"analog_rate": a_rate, "point_rate": rate,
                           "header_ratio": analog_ratio, "offset": off, "dtype": dtype}
    return {
        "analog_rate_fix": analog_rate_fix,
        "processor": "intel" if proc == INTEL else "dec",
        "n_points": n_points, "analog_per_frame": analog_per_frame,
        "analog_ratio": analog_ratio,
        "first_frame": first, "last_frame": last, "n_frames": n_frames,
        "scale": scale, "integer": scale > 0, "data_start": data_start, "frame_rate": rate,
        "parameter_block": p_block, "parameter_blocks": n_blocks,
        "bytes_per_frame": bytes_per_frame, "file_size": size,
        "n_records": params.get(("", "n_records"), 0),
    }


def patched_analog_rate(raw: bytes, fix: dict, processor: str) -> bytes:
    """The file's bytes with ``ANALOG:RATE`` = header samples per frame x point rate.

    ezc3d 1.7 derives the analog samples per frame from ``ANALOG:RATE``; a
    rate that disagrees with the header makes it misread the points.
    """
    value = fix["header_ratio"] * fix["point_rate"]
    out = bytearray(raw)
    if fix["dtype"] == 2:
        struct.pack_into("<H", out, fix["offset"], int(round(value)) & 0xFFFF)
    elif processor == "dec":
        b = struct.pack("<f", 4.0 * value)
        out[fix["offset"]:fix["offset"] + 4] = b[2:4] + b[0:2]
    else:
        struct.pack_into("<f", out, fix["offset"], value)
    return bytes(out)


def _walk_parameters(rd: _Reader, where: str, start: int, end: int) -> dict:
    """Walk the group/parameter records as ezc3d does; return a few integer parameters.

    Returns ``{(group, name): first value}`` for 1-element numeric parameters
    of the POINT group (for the frame count of long files),
    ``("", "n_records")`` and ``"dims"``: ``{(group, name): (type, dims)}``.
    """
    raw = rd.raw
    pos = start
    groups: dict[int, str] = {}
    found: dict = {}
    n = 0
    while True:
        if pos + 2 > end:
            raise _fail(where, f"parameter record {n + 1} at byte {pos} runs past the end of the "
                        f"parameter section (byte {end})")
        n_char = struct.unpack_from("b", raw, pos)[0]
        if n_char == 0:
            break
        gid = struct.unpack_from("b", raw, pos + 1)[0]
        n_char = abs(n_char)
        name_end = pos + 2 + n_char
        if name_end + 2 > end:
            raise _fail(where, f"parameter record {n + 1} at byte {pos} (name of {n_char} "
                        f"characters) runs past the end of the parameter section (byte {end})")
        # exact case: ezc3d 1.7 looks names up case-sensitively
        name = raw[pos + 2:name_end].decode("ascii", "replace").strip()
        if gid == 0:
            raise _fail(where, f"parameter record {n + 1} ({name!r}) at byte {pos} has group id 0")
        nxt_field = name_end
        offset = rd.i16(nxt_field)
        body = nxt_field + 2
        if gid < 0:  # a group: description length and description
            if body + 1 > end:
                raise _fail(where, f"group {name!r} at byte {pos} runs past the end of the "
                            f"parameter section (byte {end})")
            desc = raw[body]
            body_end = body + 1 + desc
            groups[-gid] = name
        else:
            if body + 2 > end:
                raise _fail(where, f"parameter {name!r} at byte {pos} runs past the end of the "
                            f"parameter section (byte {end})")
            dtype = struct.unpack_from("b", raw, body)[0]
            n_dims = raw[body + 1]
            if dtype not in (-1, 1, 2, 4):
                raise _fail(where, f"parameter {name!r} at byte {pos} has data type {dtype} "
                            "(expected -1, 1, 2 or 4)")
            if n_dims > _MAX_DIMS:
                raise _fail(where, f"parameter {name!r} at byte {pos} has {n_dims} dimensions "
                            f"(at most {_MAX_DIMS})")
            if body + 2 + n_dims > end:
                raise _fail(where, f"parameter {name!r} at byte {pos} runs past the end of the "
                            f"parameter section (byte {end})")
            dims = list(raw[body + 2:body + 2 + n_dims])
            count = 1
            for d in dims:
                count *= d
            data_off = body + 2 + n_dims
            data_len = count * abs(dtype)
            if data_off + data_len + 1 > end:
                raise _fail(where, f"parameter {name!r} at byte {pos} announces dimensions "
                            f"{dims} ({data_len} bytes of data), past the end of the parameter "
                            f"section (byte {end})")
            if dtype == -1 and n_dims == 0:
                # ezc3d 1.7 crashes (segmentation fault) on a character parameter without
                # dimensions.
                raise _fail(where, f"parameter {name!r} at byte {pos} is a character parameter "
                            "without dimensions")
            desc = raw[data_off + data_len]
            body_end = data_off + data_len + 1 + desc
            found.setdefault("dims", {})[(groups.get(gid, f"group {gid}"), name)] = (dtype, dims)
            if count == 1 and dtype in (2, 4) and groups.get(gid) in ("POINT", "ANALOG"):
                v = rd.u16(data_off) if dtype == 2 else rd.f32(data_off)
                if math.isfinite(v):
                    found[(groups[gid], name)] = v
                    found.setdefault("offsets", {})[(groups[gid], name)] = (data_off, dtype)
        if body_end > end:
            raise _fail(where, f"record {name!r} at byte {pos} (description) runs past the end of "
                        f"the parameter section (byte {end})")
        n += 1
        if offset == 0:
            break
        nxt = nxt_field + offset
        if not (start <= nxt < end) or nxt <= nxt_field:
            raise _fail(where, f"record {name!r} at byte {pos} points to its next record at byte "
                        f"{nxt}, outside the parameter section (bytes {start}-{end})")
        if nxt != body_end:
            # ezc3d 1.7 refuses this too ("the format is not standard").
            raise _fail(where, f"record {name!r} at byte {pos} ends at byte {body_end} but points "
                        f"to its next record at byte {nxt}")
        pos = nxt
    found[("", "n_records")] = n
    return found
