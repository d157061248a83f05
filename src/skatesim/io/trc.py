"""Reader of TRC marker files (motion capture / markerless keypoints).

A TRC file (OpenSim, Motion Analysis, pose-estimation exports) is a text
table, tab- or comma-separated::

    PathFileType  4  (X/Y/Z)  NAME.trc
    DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  ...
    150       150         300        33          mm     150           ...
    Frame#  Time  R-Knee            L-Knee            ...
                  X1     Y1     Z1  X2     Y2     Z2  ...
    (optional blank line)
    1       0.0   512.3  903.1  ...

:func:`read_trc` turns it into a :class:`~skatesim.trial.Trial` with three
position columns per marker, ``{keypoint}_x``, ``{keypoint}_y``,
``{keypoint}_z``, in metres and in the project frame (x forward, y left,
z up). The keypoint name is the marker name mapped with ``mapping`` or,
by default, normalised to snake_case (lower case, runs of other characters
than letters and digits become ``_``: ``"R-Knee"`` -> ``r_knee``,
``"L.Heel"`` -> ``l_heel``; ``"RKnee"`` stays ``rknee``: give a mapping).

Frames (``frame=``):

``"paper"`` (default)
    Zhu et al.'s axes: x lateral (athlete's left), y up, z forward
    (right-handed); converted with
    :func:`skatesim.kinematics.keypoints.paper_to_project`.
``"opensim"`` (alias ``"y-up"``)
    OpenSim's ground frame: x forward, y up, z to the athlete's right:
    ``(x, y, z) = (x_o, -z_o, y_o)``.
``"project"``
    Already x forward, y left, z up: no change.

Every conversion (units, frame) is recorded in ``metadata["conversions"]``;
``metadata["frame"]`` is the project frame of the values, and
``metadata["source_frame"]`` says what the file used.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Mapping

import numpy as np

from skatesim.errors import ParameterError, TrialFormatError, UnitsError
from skatesim.io.mapping import apply_mapping, normalise_marker_name
from skatesim.io.native import PROJECT_FRAME, SI_UNITS, _fill_gaps, check_time_base
from skatesim.trial import Trial

__all__ = ["read_trc", "normalise_marker_name", "TRC_FRAMES", "TRC_UNITS"]

#: Accepted ``Units`` values of a TRC header and their factor to metres.
TRC_UNITS = {
    "m": 1.0, "meter": 1.0, "meters": 1.0, "metre": 1.0, "metres": 1.0,
    "cm": 0.01, "centimeter": 0.01, "centimeters": 0.01,
    "mm": 0.001, "millimeter": 0.001, "millimeters": 0.001,
}

#: Accepted ``frame`` values: description, and for each project axis the
#: (source axis, sign) it comes from.
TRC_FRAMES: dict[str, tuple[str, tuple[tuple[int, float], ...]]] = {
    "paper": ("x lateral (left), y up, z forward (Zhu et al.)", ((2, 1.0), (0, 1.0), (1, 1.0))),
    "opensim": ("x forward, y up, z right (OpenSim)", ((0, 1.0), (2, -1.0), (1, 1.0))),
    "project": (PROJECT_FRAME, ((0, 1.0), (1, 1.0), (2, 1.0))),
}
_FRAME_ALIASES = {"y-up": "opensim", "y_up": "opensim", "seed": "paper"}
_FORMULA = {
    "paper": "x = z_file, y = x_file, z = y_file",
    "opensim": "x = x_file, y = -z_file, z = y_file",
}

# plausibility limits after conversion (as in the native reader)
_MAX_SPEED = 50.0  # m/s, median sample-to-sample speed of a marker
_MAX_SPAN = 10_000.0  # m, range of a marker coordinate
_FEW = 5


def _split(line: str, delim: str) -> list[str]:
    return [c.strip() for c in line.rstrip("\r\n").split(delim)]


def _header_value(keys: dict[str, str], key: str, where: str, required: bool = True):
    v = keys.get(key.lower())
    if v is None or v == "":
        if required:
            raise TrialFormatError(
                f"{where}: line 2/3 (header): no {key} value; the TRC header needs "
                "DataRate, NumMarkers and Units (keys on line 2, values on line 3)"
            )
        return None
    return v


def _number(text: str, key: str, where: str, integer: bool = False) -> float:
    try:
        v = float(text)
    except ValueError:
        raise TrialFormatError(
            f"{where}: line 3 (header values): {key} = {text!r} is not a number"
        ) from None
    if not math.isfinite(v) or v <= 0 or (integer and v != int(v)):
        kind = "positive integer" if integer else "positive number"
        raise TrialFormatError(f"{where}: line 3 (header values): {key} = {text!r} must be a {kind}")
    return int(v) if integer else v


def _frame(frame: str) -> str:
    key = str(frame).strip().lower()
    key = _FRAME_ALIASES.get(key, key)
    if key not in TRC_FRAMES:
        raise ParameterError(
            f"unknown frame {frame!r}; choose 'paper' (x left, y up, z forward), 'opensim' "
            "(alias 'y-up': x forward, y up, z right) or 'project' (x forward, y left, z up)"
        )
    return key


def read_trc(path: str | os.PathLike, *, mapping: Mapping[str, str] | None = None,
             frame: str = "paper", mass: float | None = None,
             fill_gaps: float | None = None, max_jitter: float = 0.01,
             name: str | None = None) -> Trial:
    """Read a TRC marker file into a trial (m, project frame).

    Parameters
    ----------
    path : path-like
        The ``.trc`` file (tab- or comma-separated).
    mapping : mapping of str to str, optional
        TRC marker name -> keypoint name (e.g. ``{"RKnee": "r_knee"}``).
        Markers not listed get their normalised name
        (:func:`normalise_marker_name`).
    frame : {"paper", "opensim", "project"}, default "paper"
        Axes of the file (see the module docstring); ``"y-up"`` is an alias
        of ``"opensim"``.
    mass : float, optional
        Athlete mass, kg, stored as ``metadata["mass"]``.
    fill_gaps : float, optional
        Longest interior gap, s, to fill by linear interpolation (the time
        between the valid samples on either side). Without it any empty or
        NaN coordinate is an error. Gaps at the start or end are never filled.
    max_jitter : float, default 0.01
        Largest allowed relative deviation of a time step from the median.
    name : str, optional
        Trial name; default the file stem.

    Returns
    -------
    Trial
        Columns ``{keypoint}_x/_y/_z`` (m, project frame) in marker order.
        ``metadata``: ``sample_rate`` (Hz, from the Time column), ``frame``
        (the project frame), ``source_frame``, ``units`` (SI),
        ``conversions`` (list of str), ``markers`` (marker -> keypoint),
        ``trc`` (the header fields), ``mass`` if given, ``gap_filling`` if
        gaps were filled, ``warnings`` if any (e.g. a NumFrames that
        disagrees with the rows found).

    Raises
    ------
    TrialFormatError
        Missing file, not a TRC file, malformed header (names the line),
        marker count disagreeing with NumMarkers, a row with the wrong number
        of cells or a non-numeric cell (names the line and marker), bad Time
        column, gaps without `fill_gaps` (names marker, time and line), gaps
        too long or at the edges, duplicate keypoint names.
    UnitsError
        Unknown Units, or positions implausible for the stated Units.
    ParameterError
        Unknown `frame`, bad `mapping`, `mass`, `fill_gaps` or `max_jitter`.
    """
    if fill_gaps is not None and not (isinstance(fill_gaps, (int, float)) and
                                      math.isfinite(fill_gaps) and fill_gaps > 0):
        raise ParameterError(f"fill_gaps must be a positive number of seconds, got {fill_gaps!r}")
    if not (isinstance(max_jitter, (int, float)) and math.isfinite(max_jitter) and max_jitter >= 0):
        raise ParameterError(f"max_jitter must be a non-negative fraction, got {max_jitter!r}")
    if mass is not None and not (isinstance(mass, (int, float)) and not isinstance(mass, bool)
                                 and math.isfinite(mass) and mass > 0):
        raise ParameterError(f"mass must be a positive number of kg, got {mass!r}")
    fkey = _frame(frame)
    path = Path(path)
    where = str(path)
    if not path.is_file():
        raise TrialFormatError(f"{where}: TRC file not found; give the path of an existing .trc file")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        text = path.read_text(encoding="latin-1")
    lines = text.splitlines()
    if len(lines) < 5:
        raise TrialFormatError(
            f"{where}: {len(lines)} line(s); a TRC file has 5 header lines (PathFileType, "
            "header keys, header values, marker names, X1 Y1 Z1 labels) and then data rows"
        )
    first = lines[0]
    delim = "\t" if "\t" in first else ("," if "," in first else None)
    cells1 = _split(first, delim) if delim else first.split()
    if not cells1 or cells1[0].lower() != "pathfiletype":
        raise TrialFormatError(
            f"{where}: line 1 starts with {cells1[0] if cells1 else ''!r}, not 'PathFileType'; "
            "this is not a TRC file (or its first line is missing)"
        )
    if delim is None:
        raise TrialFormatError(
            f"{where}: line 1: no tab or comma separator found; TRC files are tab- (or comma-) "
            "separated"
        )

    # ---- header keys / values (lines 2, 3)
    keys_row, vals_row = _split(lines[1], delim), _split(lines[2], delim)
    keys = {}
    for j, k in enumerate(keys_row):
        if k:
            keys[k.lower()] = vals_row[j] if j < len(vals_row) else ""
    rate = _number(_header_value(keys, "DataRate", where), "DataRate", where)
    n_markers = _number(_header_value(keys, "NumMarkers", where), "NumMarkers", where, integer=True)
    unit_text = _header_value(keys, "Units", where)
    factor = TRC_UNITS.get(unit_text.strip().lower())
    if factor is None:
        raise UnitsError(
            f"{where}: line 3 (header values): Units = {unit_text!r} is not a length unit "
            "skatesim knows; accepted: m, cm, mm"
        )
    n_frames_text = _header_value(keys, "NumFrames", where, required=False)
    n_frames = _number(n_frames_text, "NumFrames", where, integer=True) if n_frames_text else None
    header_info = {k_orig: (vals_row[j] if j < len(vals_row) else "")
                   for j, k_orig in enumerate(keys_row) if k_orig}
    header_info["PathFileType"] = [c for c in cells1[1:] if c]

    # ---- marker names (line 4) and coordinate labels (line 5)
    names_row = _split(lines[3], delim)
    if len(names_row) < 2 or names_row[0].lower() != "frame#" or names_row[1].lower() != "time":
        raise TrialFormatError(
            f"{where}: line 4 must start with 'Frame#' and 'Time' followed by the marker "
            f"names, found {names_row[:2]}"
        )
    found = [(j, c) for j, c in enumerate(names_row[2:]) if c]
    if len(found) != n_markers:
        raise TrialFormatError(
            f"{where}: line 4 names {len(found)} marker(s) but NumMarkers (line 3) is "
            f"{n_markers}; correct NumMarkers or the marker-name row"
        )
    misplaced = [c for j, c in found if j % 3 != 0]
    if misplaced or [j for j, _ in found] != list(range(0, 3 * n_markers, 3)):
        raise TrialFormatError(
            f"{where}: line 4: marker names must stand every third cell after 'Time' "
            f"(one name per X, Y, Z triplet); misplaced: {', '.join(misplaced) or 'order'}"
        )
    markers = [c for _, c in found]
    labels = [c for c in _split(lines[4], delim)[2:] if c]
    if len(labels) != 3 * n_markers:
        raise TrialFormatError(
            f"{where}: line 5 has {len(labels)} coordinate label(s) (X1 Y1 Z1 ...), expected "
            f"3 x NumMarkers = {3 * n_markers}"
        )
    kp_names = apply_mapping(markers, mapping, where=where)

    # ---- data rows
    width = 2 + 3 * n_markers
    rows, line_no = [], []
    for ln, raw in enumerate(lines[5:], start=6):
        cells = _split(raw, delim)
        if not any(cells):
            continue  # blank line (e.g. after the header)
        if len(cells) < width:
            raise TrialFormatError(
                f"{where}: line {ln} has {len(cells)} cell(s), expected {width} (Frame#, Time "
                f"and X, Y, Z of {n_markers} markers); leave missing values empty but keep "
                "the separators"
            )
        extra = [c for c in cells[width:] if c]
        if extra:
            raise TrialFormatError(
                f"{where}: line {ln} has {width + len(extra)} or more non-empty cells, expected "
                f"{width}; extra values {extra[:3]}"
            )
        rows.append(cells[:width])
        line_no.append(ln)
    if len(rows) < 2:
        raise TrialFormatError(f"{where}: {len(rows)} data row(s); a trial needs at least 2")
    lines_arr = np.asarray(line_no, dtype=np.int64)
    data = np.empty((len(rows), width - 1))  # time + 3M coordinates (Frame# dropped)
    for j in range(1, width):
        col = [r[j] if r[j] else "nan" for r in rows]
        try:
            data[:, j - 1] = np.array(col, dtype=np.float64)
        except ValueError:
            for i, c in enumerate(col):
                try:
                    float(c)
                except ValueError:
                    what = "Time" if j == 1 else (
                        f"marker {markers[(j - 2) // 3]!r} {'XYZ'[(j - 2) % 3]}")
                    raise TrialFormatError(
                        f"{where}: line {line_no[i]}, {what}: {c!r} is not a number; write "
                        "plain decimal numbers (leave the cell empty for a missing value)"
                    ) from None
    warnings = []
    if n_frames is not None and n_frames != len(rows):
        warnings.append(
            f"header NumFrames is {n_frames} but the file has {len(rows)} data rows; "
            "the rows found were read"
        )

    # ---- time
    t = data[:, 0]
    check_time_base(t, lines_arr, where=where, max_jitter=max_jitter, time_unit=None, sample_rate=rate,
                    column="column 'Time'", rate_name="header DataRate")
    dt = np.diff(t)
    actual = 1.0 / float(np.median(dt))

    # ---- units and frame
    xyz = data[:, 1:].reshape(len(rows), n_markers, 3) * factor
    perm = TRC_FRAMES[fkey][1]
    xyz = np.stack([sign * xyz[..., src] for src, sign in perm], axis=-1)
    conversions = []
    if factor != 1.0:
        conversions.append(f"position: {unit_text.strip()} -> m (x {factor:.10g})")
    if fkey != "project":
        conversions.append(
            f"frame: {TRC_FRAMES[fkey][0]} -> {PROJECT_FRAME}: {_FORMULA[fkey]}"
        )

    # ---- gaps
    cols = [f"{kp}_{ax}" for kp in kp_names for ax in "xyz"]
    table = np.column_stack([t, xyz.reshape(len(rows), -1)])
    missing = ~np.isfinite(table[:, 1:])
    if missing.any() and fill_gaps is None:
        parts = []
        per_marker = missing.reshape(len(rows), n_markers, 3).any(axis=2)
        bad_m = np.flatnonzero(per_marker.any(axis=0))
        for m in bad_m[:_FEW]:
            rows_m = np.flatnonzero(per_marker[:, m])
            shown = ", ".join(f"{t[i]:.6g} s (line {lines_arr[i]})" for i in rows_m[:3])
            more = f", ... ({rows_m.size} samples)" if rows_m.size > 3 else ""
            parts.append(f"marker {markers[m]!r} ({kp_names[m]}) at t = {shown}{more}")
        also = f"; {bad_m.size} markers in total" if bad_m.size > _FEW else ""
        raise TrialFormatError(
            f"{where}: missing marker coordinates: {'; '.join(parts)}{also}; clean the export, "
            "or read with fill_gaps=SECONDS to interpolate interior gaps up to that length"
        )
    filled = _fill_gaps(["time", *cols], table, t, lines_arr, fill_gaps, where) if missing.any() else []
    xyz = table[:, 1:].reshape(len(rows), n_markers, 3)

    # ---- plausibility of the stated units
    step = np.linalg.norm(np.diff(xyz, axis=0), axis=-1) / dt[:, None]
    speed = np.median(step, axis=0)
    span = np.max(np.ptp(xyz, axis=0), axis=-1)
    worst = int(np.argmax(np.maximum(speed / _MAX_SPEED, span / _MAX_SPAN)))
    if speed[worst] > _MAX_SPEED or span[worst] > _MAX_SPAN:
        raise UnitsError(
            f"{where}: marker {markers[worst]!r} moves at a median {speed[worst]:.4g} m/s and "
            f"spans {span[worst]:.4g} m with Units = {unit_text!r} (limits {_MAX_SPEED:g} m/s, "
            f"{_MAX_SPAN:g} m); the values look like a smaller unit: correct Units on line 3 "
            "(e.g. mm)"
        )

    signals = {col: xyz[:, m, a] for m in range(n_markers) for a, col in
               enumerate(cols[3 * m: 3 * m + 3])}
    meta = {
        "sample_rate": actual,
        "frame": PROJECT_FRAME,
        "source_frame": TRC_FRAMES[fkey][0],
        "units": dict(SI_UNITS),
        "conversions": conversions,
        "markers": dict(zip(markers, kp_names)),
        "trc": header_info,
    }
    if mass is not None:
        meta["mass"] = float(mass)
    if filled:
        meta["gap_filling"] = filled
    if warnings:
        meta["warnings"] = warnings
    return Trial(t, signals, metadata=meta, name=name or path.stem, source=where)
