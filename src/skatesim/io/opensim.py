"""OpenSim text tables: motion / storage files (``.mot``, ``.sto``) and ground reaction forces.

An OpenSim ``.mot``/``.sto`` file is a header ending with a line
``endheader``, a column-name line whose first name is ``time``, then one row
per sample (tab-, space-, comma- or semicolon-separated)::

    subject01_walk1_grf.mot
    version=1
    nRows=1500
    nColumns=19
    inDegrees=yes
    endheader
    time  ground_force_vx ground_force_vy ground_force_vz ground_force_px ...

Two kinds of table are handled:

joint coordinates (inverse kinematics output)
    :func:`read_mot` returns the table as written. Angles stay in degrees
    when ``inDegrees=yes``: the file does not say which columns are
    rotational, so they are not converted and such a table is not turned
    into a trial.
ground reaction forces
    Per force set, columns ``{prefix}ground_force_v{x,y,z}`` (force, N),
    ``{prefix}ground_force_p{x,y,z}`` (point of application, the centre of
    pressure, m) and ``{prefix}ground_torque_{x,y,z}`` (torque at that point,
    N m). OpenSim's examples (Gait2354 / gait10dof18musc
    ``subject01_walk1_grf.mot``) use the prefixes ``""`` and ``"1_"``
    (further plates ``"2_"``, ...); other tools write ``"l_"``/``"r_"``,
    ``"L_"``/``"R_"`` or a body name (``"calcn_r_"``). :func:`read_opensim_forces`
    turns them into force signals ``plate{k}_force_{x,y,z}``,
    ``plate{k}_cop_{x,y,z}``, ``plate{k}_moment_{x,y,z}`` in the project frame
    (x forward, y left, z up), plates numbered from 1 by the order of their
    first force column in the file.

Text robustness (shared with :mod:`skatesim.io.trc`): a UTF-8 byte-order
mark is removed and noted; a file that is not UTF-8 is decoded as Latin-1
and that is noted; UTF-16 and binary files are refused with one line; the
delimiter is detected and named.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from skatesim.errors import ParameterError, TrialFormatError, UnitsError, warn
from skatesim.gaps import point_gap_table, unique_labels
from skatesim.io.recording import Recording
from skatesim.io.textfile import DELIMITER_NAMES as _TEXT_DELIMITERS
from skatesim.io.textfile import read_text
from skatesim.io.timebase import infer_time_base
from skatesim.trial import Trial

__all__ = [
    "read_mot",
    "read_opensim_forces",
    "is_grf_table",
    "is_grf_file",
    "grf_plates",
    "decode_text",
    "detect_delimiter",
    "FORCE_FRAMES",
    "DELIMITER_NAMES",
]

PROJECT_FRAME = "x forward, y left, z up"

#: Names of the delimiters the readers detect.
DELIMITER_NAMES = {**_TEXT_DELIMITERS, None: "whitespace"}

#: Accepted ``frame`` values of :func:`read_opensim_forces`: description, and
#: for each project axis the (source axis, sign) it comes from.
FORCE_FRAMES: dict[str, tuple[str, tuple[tuple[int, float], ...]]] = {
    "opensim": ("x forward, y up, z right (OpenSim ground)", ((0, 1.0), (2, -1.0), (1, 1.0))),
    "project": (PROJECT_FRAME, ((0, 1.0), (1, 1.0), (2, 1.0))),
}
_FRAME_ALIASES = {"y-up": "opensim", "y_up": "opensim", "file": "opensim"}
_FORMULA = {"opensim": "x = x_file, y = -z_file, z = y_file"}

# {prefix}ground_force_v{x,y,z} / {prefix}ground_force_p{x,y,z} / {prefix}ground_torque_{x,y,z}
_GRF_RE = re.compile(r"^(?P<prefix>.*?)ground_(?:(?P<fp>force_[vp])|(?P<tq>torque_|moment_))(?P<axis>[xyz])$",
                     re.IGNORECASE)
_KIND = {"force_v": "force", "force_p": "cop", "torque_": "moment", "moment_": "moment"}
_UNITS = {"force": "N", "cop": "m", "moment": "N m"}
_MAX_COP = 20.0  # m: a COP farther from the origin than this is in mm, not m
_FEW = 3


# ------------------------------------------------------------------ text
def decode_text(path: Path, what: str) -> tuple[str, str]:
    """Read a text file robustly (:func:`skatesim.io.textfile.read_text`: BOM, UTF-16, cp1252, Latin-1).

    Parameters
    ----------
    path : Path
    what : str
        What the file should be (``"TRC file"``), for messages.

    Returns
    -------
    (str, str)
        The content (byte-order mark removed) and the encoding used.

    Raises
    ------
    TrialFormatError
        Missing file, binary content, or undecodable text.
    """
    if not Path(path).is_file():
        raise TrialFormatError(f"{path}: file not found; give the path of an existing {what}")
    return read_text(path, what=f"a {what}")


def detect_delimiter(line: str) -> str | None:
    """The delimiter of a header line: tab, semicolon, comma, or None (whitespace).

    Tabs win (OpenSim writes tabs); a semicolon beats a comma because a
    semicolon-separated export may use decimal commas.
    """
    for d in ("\t", ";", ","):
        if d in line:
            return d
    return None


def split_cells(line: str, delim: str | None) -> list[str]:
    """Cells of a line (stripped; whitespace-separated when `delim` is None)."""
    line = line.rstrip("\r\n")
    if delim is None:
        return line.split()
    return [c.strip() for c in line.split(delim)]


def _isfloat(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def decimal_comma_hint(cell: str, delim: str | None) -> str:
    """A hint when a non-numeric cell looks like a decimal comma (``"0,017"``)."""
    if re.fullmatch(r"[+-]?\d+,\d+(?:[eE][+-]?\d+)?", cell.strip()):
        return (f" (it looks like a decimal comma in a {DELIMITER_NAMES[delim]}-separated file: "
                "export with '.' as the decimal separator)")
    return ""


# ------------------------------------------------------------------- MOT
def read_mot(path: str | os.PathLike):
    """Read an OpenSim motion (``.mot``) or storage (``.sto``) file.

    Parameters
    ----------
    path : path-like
        The file: header lines up to a line ``endheader``, then a column-name
        line starting with ``time`` and data rows (tab-, space-, comma- or
        semicolon-separated; the delimiter is detected from the column-name
        line).

    Returns
    -------
    table : pandas.DataFrame, shape (N, C)
        ``time`` (s) and the other columns as written (angles in degrees if
        ``inDegrees=yes``: not converted, the file gives no way to tell
        rotational from translational coordinates). Empty cells are NaN.
        Duplicate column names are made unique (``NAME_2``, ...).
    header : dict
        ``name`` (first line), the ``key=value`` pairs (e.g. ``version``,
        ``nRows``, ``nColumns``, ``inDegrees``), ``notes`` (other lines),
        ``kind`` (``"grf"`` or ``"coordinates"``), ``encoding``,
        ``delimiter`` (``"tab"``, ``"comma"``, ``"semicolon"``,
        ``"whitespace"``), ``sample_rate`` (Hz, or None for irregular times),
        ``time_base`` (how the rate was found, or why there is none),
        ``renamed_labels`` (list of ``[old, new]``), ``coordinates_note``
        (for joint-coordinate tables) and ``warnings``.

    Raises
    ------
    TrialFormatError
        Missing file, binary or UTF-16 content, no ``endheader``, no ``time``
        column, a row with the wrong cell count or a non-numeric cell (names
        the line and column), fewer than 2 rows.
    """
    import pandas as pd

    path = Path(path)
    names, data, lines_no, header = _read_table(path)
    table = pd.DataFrame(data, columns=names)
    header["_lines"] = lines_no
    tb = _mot_time_base(path, table, header)
    header.pop("_lines")
    if tb is not None:
        header["time_base"] = (tb.note.replace("rebuilt at", "regular at", 1)
                               + "; the table keeps the times as written")
    return table, header


def _read_table(path: Path):
    where = str(path)
    text, encoding = decode_text(path, "OpenSim .mot/.sto file")
    lines = text.splitlines()
    warnings: list[str] = []
    if encoding not in ("utf-8", "utf-8-sig"):
        _note(warnings, where, f"the file is not UTF-8; decoded as {encoding}")

    def header_cells(line):
        return [c for c in split_cells(line, detect_delimiter(line)) if c]

    end = None
    for i, line in enumerate(lines):
        cells = header_cells(line)
        if cells and cells[0].lower() == "endheader":
            end = i
            break
    if end is None:
        hint = ""
        if lines and lines[0].split() and lines[0].split()[0].lower().startswith("pathfiletype"):
            hint = " (this looks like a TRC marker file: give it a .trc suffix)"
        raise TrialFormatError(
            f"{where}: no 'endheader' line{hint}; an OpenSim .mot/.sto file has header lines "
            "ending with 'endheader', then the column names (time first) and the data")
    header: dict[str, Any] = {"name": (header_cells(lines[0]) or [""])[0] if end > 0 else "",
                              "notes": [], "warnings": warnings, "encoding": encoding}
    for line in lines[1:end]:
        # the line as written, without the empty trailing cells a spreadsheet export adds
        text_line = line.strip().rstrip(",;\t").strip()
        if not text_line:
            continue
        if "=" in text_line and " " not in text_line.split("=", 1)[0].strip():
            k, v = text_line.split("=", 1)
            header[k.strip()] = v.strip().strip(",;\t").strip()
        else:
            header["notes"].append(text_line)
    k = end + 1
    while k < len(lines) and not lines[k].strip().strip(",;\t"):
        k += 1
    if k >= len(lines):
        raise TrialFormatError(f"{where}: no column names after 'endheader' (line {end + 1})")
    delim = detect_delimiter(lines[k])
    header["delimiter"] = DELIMITER_NAMES[delim]
    names = split_cells(lines[k], delim)
    while names and names[-1] == "":
        names.pop()
    if not names or names[0].lower() != "time":
        raise TrialFormatError(
            f"{where}: line {k + 1}: the first column is {names[0] if names else ''!r}, expected "
            f"'time' ({DELIMITER_NAMES[delim]}-separated column names after 'endheader')")
    empty = [j for j, n in enumerate(names) if not n]
    if empty:
        raise TrialFormatError(
            f"{where}: line {k + 1}: column {empty[0] + 1} has no name; every column needs one")
    unique, renamed = unique_labels(names)
    header["renamed_labels"] = [[old, new] for _, old, new in renamed]
    if renamed:
        msg = (f"duplicate column name(s) {', '.join(sorted({o for _, o, _ in renamed}))} made "
               f"unique: {', '.join(f'{o} -> {n} (column {i + 1})' for i, o, n in renamed[:_FEW])}")
        _note(header["warnings"], where, msg)
    rows, line_no = [], []
    for ln in range(k + 1, len(lines)):
        if not lines[ln].strip().strip(",;\t"):
            continue
        row = split_cells(lines[ln], delim)
        while len(row) > len(names) and row[-1] == "":
            row.pop()
        if len(row) != len(names):
            other = detect_delimiter(lines[ln])
            hint = ""
            if other != delim and other is not None:
                hint = (f"; this row is {DELIMITER_NAMES[other]}-separated but the column names "
                        f"(line {k + 1}) are {DELIMITER_NAMES[delim]}-separated")
            raise TrialFormatError(
                f"{where}: line {ln + 1} has {len(row)} cells but the column names (line {k + 1}) "
                f"have {len(names)}{hint}; every row needs one value per column (empty cells are "
                "allowed for missing values)")
        vals = []
        for j, c in enumerate(row):
            if not c:
                vals.append(math.nan)
                continue
            try:
                vals.append(float(c))
            except ValueError:
                raise TrialFormatError(
                    f"{where}: line {ln + 1}, column {names[j]!r}: {c!r} is not a number"
                    f"{decimal_comma_hint(c, delim)}") from None
        rows.append(vals)
        line_no.append(ln + 1)
    if len(rows) < 2:
        raise TrialFormatError(f"{where}: {len(rows)} data row(s); at least 2 are needed")
    data = np.asarray(rows, dtype=float)
    n_rows = header.get("nRows")
    if n_rows is not None and str(n_rows).isdigit() and int(n_rows) != len(rows):
        header["warnings"].append(
            f"header nRows is {n_rows} but the file has {len(rows)} data rows; the rows found "
            "were read")
    n_cols = header.get("nColumns")
    if n_cols is not None and str(n_cols).isdigit() and int(n_cols) != len(names):
        header["warnings"].append(
            f"header nColumns is {n_cols} but the column-name line has {len(names)} names; "
            "the names found were used")
    header["kind"] = "grf" if is_grf_table(unique) else "coordinates"
    if header["kind"] == "coordinates":
        deg = str(header.get("inDegrees", "")).strip().lower()
        header["coordinates_note"] = (
            "joint coordinates " + ("in degrees (inDegrees=yes)" if deg == "yes" else
                                    "in radians (inDegrees=no)" if deg == "no" else
                                    "(no inDegrees line)")
            + " are kept as written and not converted to a trial: the file does not say "
            "which columns are rotational")
    # raw time cells for the time base
    header["_time_cells"] = [split_cells(lines[ln - 1], delim)[0] for ln in line_no]
    return unique, data, line_no, header


def _mot_time_base(path: Path, table, header, require_regular: bool = False):
    cells = header.pop("_time_cells")
    t = table["time"].to_numpy()
    n_rows = header.get("nRows")
    n_rows = int(n_rows) if n_rows is not None and str(n_rows).isdigit() else None
    tb = infer_time_base(t, cells, lines=header["_lines"], where=str(path), n_rows=n_rows,
                         require_regular=require_regular)
    if tb is None:
        header["sample_rate"] = None
        header["time_base"] = "irregular times (kept as written): no constant sample rate"
    else:
        header["sample_rate"] = tb.rate
        header["time_base"] = tb.note
    return tb


# ------------------------------------------------------------------- GRF
def grf_plates(columns) -> list[dict]:
    """Force sets of an OpenSim GRF table, in file order.

    Parameters
    ----------
    columns : sequence of str
        Column names (``time`` and others).

    Returns
    -------
    list of dict
        One per prefix that has force columns, ordered by its first force
        column: ``prefix`` (as written, e.g. ``""``, ``"1_"``, ``"l_"``),
        ``force``, ``cop``, ``moment`` (each a dict axis -> column name,
        possibly incomplete or empty).
    """
    sets: dict[str, dict] = {}
    order: list[str] = []
    for c in columns:
        m = _GRF_RE.match(str(c))
        if not m:
            continue
        prefix = m.group("prefix")
        kind = _KIND[(m.group("fp") or m.group("tq")).lower()]
        key = prefix.lower()
        s = sets.setdefault(key, {"prefix": prefix, "force": {}, "cop": {}, "moment": {}})
        s[kind][m.group("axis").lower()] = c
        if kind == "force" and key not in order:
            order.append(key)
    return [sets[k] for k in order]


def is_grf_table(columns) -> bool:
    """Whether a table's columns hold at least one complete OpenSim force set.

    A force set is ``{prefix}ground_force_vx``, ``..._vy``, ``..._vz``
    (any prefix, case-insensitive).
    """
    return any(len(p["force"]) == 3 for p in grf_plates(columns))


def is_grf_file(path: str | os.PathLike) -> bool:
    """Whether an OpenSim ``.mot``/``.sto`` file is a ground-reaction-force table.

    Reads only the header and the column-name line.

    Parameters
    ----------
    path : path-like

    Returns
    -------
    bool
        True when the column names hold a complete force set
        (:func:`is_grf_table`).

    Raises
    ------
    TrialFormatError
        Missing file, binary or UTF-16 content, no ``endheader`` or no
        column names after it (the same one-line messages as :func:`read_mot`).
    """
    path = Path(path)
    text, _ = decode_text(path, "OpenSim .mot/.sto file")
    lines = text.splitlines()
    for i, line in enumerate(lines):
        cells = [c for c in split_cells(line, detect_delimiter(line)) if c]
        if cells and cells[0].lower() == "endheader":
            for nxt in lines[i + 1:]:
                if nxt.strip().strip(",;\t"):
                    return is_grf_table(split_cells(nxt, detect_delimiter(nxt)))
            raise TrialFormatError(f"{path}: no column names after 'endheader' (line {i + 1})")
    raise TrialFormatError(
        f"{path}: no 'endheader' line; an OpenSim .mot/.sto file has header lines ending with "
        "'endheader', then the column names (time first) and the data")


def _frame(frame: str) -> str:
    key = _FRAME_ALIASES.get(str(frame).strip().lower(), str(frame).strip().lower())
    if key not in FORCE_FRAMES:
        raise ParameterError(
            f"unknown frame {frame!r} for an OpenSim force file; choose 'opensim' (x forward, "
            "y up, z right; the OpenSim ground frame) or 'project' (x forward, y left, z up)")
    return key


def read_opensim_forces(path: str | os.PathLike, frame: str = "opensim", *,
                        name: str | None = None) -> Recording:
    """Read an OpenSim ground-reaction-force ``.mot``/``.sto`` file into force signals.

    Parameters
    ----------
    path : path-like
        The file (see the module docstring for the column names).
    frame : {"opensim", "project"}, default "opensim"
        Axes of the file: OpenSim's ground frame (x forward, y up, z right),
        converted with ``(x, y, z)_project = (x, -z, y)_opensim``; or already
        the project frame. ``"y-up"`` and ``"file"`` are aliases of
        ``"opensim"``.
    name : str, optional
        Trial name; default the file stem.

    Returns
    -------
    Recording
        ``points=None``; ``forces``: a :class:`~skatesim.trial.Trial` with,
        per plate ``k`` (numbered from 1 by the order of the force sets in
        the file), ``plate{k}_force_{x,y,z}`` (N), ``plate{k}_cop_{x,y,z}``
        (m) and ``plate{k}_moment_{x,y,z}`` (N m; the torque about the COP,
        OpenSim's ``ground_torque`` convention) when the file has them, on a
        time base rebuilt at the file's rate; ``info``: ``path``, ``format``
        (``"opensim-grf"``), ``name``, ``force_rate`` (Hz), ``n_samples``,
        ``time_start``, ``duration`` (s), ``time_base``, ``n_plates``,
        ``plates`` (list of dicts ``plate``, ``prefix``, ``signals``),
        ``column_map`` (OpenSim column -> {``signal``, ``sign``}),
        ``other_columns``, ``frame``, ``source_frame``, ``conversions``,
        ``units``, ``moment_point``, ``gaps`` (rows of
        :func:`skatesim.gaps.point_gap_table`), ``renamed_labels``,
        ``encoding``, ``delimiter``, ``header``, ``warnings``, and the keys
        every :func:`skatesim.io.mocap.file_info` dict has (``point_rate``
        None, ``n_frames``, ``n_points`` 0, empty label/analog/event lists).
        The trial's metadata holds the GRF keys (not the empty file_info
        ones, not ``path``) plus ``sample_rate``.

    Raises
    ------
    TrialFormatError
        Any :func:`read_mot` error; no complete force set (a joint-coordinate
        file, say so); an incomplete force or COP vector (names the missing
        column); dropped frames or irregular times (names the lines).
    UnitsError
        COP values that look like millimetres.
    ParameterError
        Unknown `frame`.
    """
    fkey = _frame(frame)
    path = Path(path)
    where = str(path)
    names, data, line_no, header = _read_table(path)
    plates = grf_plates(names)
    if not any(len(p["force"]) == 3 for p in plates):
        what = header.get("coordinates_note", "no force columns")
        raise TrialFormatError(
            f"{where}: no OpenSim force set (columns [PREFIX]ground_force_vx/vy/vz) in this "
            f"table; it looks like a joint-coordinate file ({what}); read it with read_mot")
    import pandas as pd

    table = pd.DataFrame(data, columns=names)
    header["_lines"] = line_no
    tb = _mot_time_base(path, table, header, require_regular=True)
    header.pop("_lines")
    perm = FORCE_FRAMES[fkey][1]
    signals: dict[str, np.ndarray] = {}
    column_map: dict[str, dict] = {}
    plate_info = []
    used: set[str] = set()
    for k, p in enumerate(plates, start=1):
        entry = {"plate": k, "prefix": p["prefix"], "signals": {}}
        for kind in ("force", "cop", "moment"):
            cols = p[kind]
            if not cols:
                continue
            if len(cols) < 3:
                missing = [f"{p['prefix']}{_column_stem(kind)}{a}" for a in "xyz" if a not in cols]
                raise TrialFormatError(
                    f"{where}: force set {p['prefix'] or '(no prefix)'!r} (plate {k}) has "
                    f"{', '.join(cols[a] for a in 'xyz' if a in cols)} but no "
                    f"{', '.join(missing)}; a {kind} vector needs all three components")
            src = [table[cols[a]].to_numpy() for a in "xyz"]
            for a_out, (a_src, sign) in zip("xyz", perm):
                sig = f"plate{k}_{kind}_{a_out}"
                signals[sig] = sign * src[a_src] + 0.0  # + 0.0: no negative zeros
                col = cols["xyz"[a_src]]
                column_map[col] = {"signal": sig, "sign": int(sign)}
                entry["signals"][sig] = ("-" if sign < 0 else "") + col
                used.add(col)
        plate_info.append(entry)
    cop_cols = [c for c in signals if "_cop_" in c]
    if cop_cols:
        far = max(float(np.nanmax(np.abs(signals[c]))) if np.isfinite(signals[c]).any() else 0.0
                  for c in cop_cols)
        if far > _MAX_COP:
            raise UnitsError(
                f"{where}: a centre of pressure (ground_force_p columns) lies {far:.4g} from the "
                f"origin; OpenSim writes metres, and more than {_MAX_COP:g} m looks like "
                "millimetres: convert the COP columns to m")
    other = [c for c in names if c != "time" and c not in used]
    conversions = []
    if fkey != "project":
        conversions.append(f"frame: {FORCE_FRAMES[fkey][0]} -> {PROJECT_FRAME}: {_FORMULA[fkey]}"
                           " (forces, COP and torques)")
    gaps = point_gap_table(tb.time, signals)
    warnings = list(header["warnings"])
    if gaps:
        holed = sorted({g["signal"] for g in gaps})
        _note(warnings, where, f"{len(gaps)} gap(s) (empty or NaN cells) in {', '.join(holed[:6])}"
                        f"{' ...' if len(holed) > 6 else ''}; kept as NaN")
    units = {"time": "s"}
    units.update({s: _UNITS[s.split("_")[1]] for s in signals})
    info = {
        "path": where, "format": "opensim-grf", "name": header.get("name", ""),
        "force_rate": tb.rate, "n_samples": int(tb.time.size),
        "time_start": float(tb.time[0]), "duration": float(tb.time[-1] - tb.time[0]),
        "time_base": tb.note, "n_plates": len(plate_info), "plates": plate_info,
        "column_map": column_map, "other_columns": other,
        "frame": PROJECT_FRAME, "source_frame": FORCE_FRAMES[fkey][0],
        "conversions": conversions, "units": units,
        "moment_point": "the centre of pressure (OpenSim ground_torque is the torque applied at "
                        "the ground_force_p point)",
        "gaps": gaps, "renamed_labels": header.get("renamed_labels", []),
        "encoding": header["encoding"], "delimiter": header["delimiter"],
        "header": {k: v for k, v in header.items() if k not in ("warnings",)},
        "warnings": warnings,
    }
    meta = {k: v for k, v in info.items() if k not in ("path",)}
    # the keys every file_info dict has (skatesim.io.mocap.file_info), for a file without points
    info.update({
        "point_rate": None, "n_frames": int(tb.time.size), "point_units": None, "n_points": 0,
        "point_labels": [], "landmarks": [], "analog_rate": None, "analog_labels": [],
        "analog_units": [], "n_analog_samples": 0, "events": [], "invalid_points": {},
        "dropped_points": {},
    })
    meta["sample_rate"] = tb.rate
    forces = Trial(tb.time, signals, metadata=meta, name=name or path.stem, source=where)
    return Recording(points=None, forces=forces, analog=None, info=info)


def _note(warnings: list, where: str, msg: str) -> None:
    """Add a warning to a summary list and emit it (every summary warning is also emitted)."""
    warnings.append(msg)
    warn(f"{where}: {msg}")


def _column_stem(kind: str) -> str:
    return {"force": "ground_force_v", "cop": "ground_force_p", "moment": "ground_torque_"}[kind]
