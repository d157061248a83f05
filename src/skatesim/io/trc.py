"""Reader of TRC marker files (motion capture / markerless keypoints).

A TRC file (OpenSim, Motion Analysis, pose-estimation exports) is a text
table, tab-separated (comma and semicolon are read too)::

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

Time base: the rows are sampled at the header ``DataRate`` (``CameraRate``
when DataRate is empty). Each printed time must lie within half a unit of
its last printed decimal of ``t0 + i / DataRate`` (OpenSim's 60 Hz tutorial
files print 0.017, 0.033, 0.050, ...); the trial's time is then rebuilt from
the rate (:func:`skatesim.io.timebase.regular_time_base`,
``metadata["time_base"]``). ``Frame#`` must count up by one. A dropped frame
(a Frame# jump, or a time step of about ``k / DataRate`` with ``k >= 2``) or
times off the grid are refused, naming the lines.

Gaps and labels: empty or NaN coordinates stay NaN (``metadata["gaps"]``,
rows of :func:`skatesim.gaps.point_gap_table`); ``fill_gaps=`` fills short
interior gaps. A duplicated marker name is made unique (``RKNE_2``) with a
warning (``metadata["renamed_labels"]``).

Text: tab-, comma- or semicolon-separated (``metadata["delimiter"]``);
UTF-8 with or without byte-order mark, else Latin-1 with a warning
(``metadata["encoding"]``), see :func:`skatesim.io.textfile.decode_text`.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Mapping

import numpy as np

from skatesim.errors import ParameterError, TrialFormatError, UnitsError
from skatesim.gaps import point_gap_table, unique_labels
from skatesim.io.mapping import apply_mapping, normalise_marker_name
from skatesim.io.native import PROJECT_FRAME, SI_UNITS
from skatesim.io.opensim import DELIMITER_NAMES, _isfloat, _note, decimal_comma_hint, decode_text
from skatesim.io.timebase import printed_tolerance, regular_time_base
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
_RATE_TOL = 0.01  # relative: header rate vs the Time column, beyond the printed rounding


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
             fill_gaps: float | None = None, max_jitter: float = 0.0,
             name: str | None = None) -> Trial:
    """Read a TRC marker file into a trial (m, project frame).

    Parameters
    ----------
    path : path-like
        The ``.trc`` file (tab-, comma- or semicolon-separated; the delimiter
        is detected from line 1 and recorded).
    mapping : mapping of str to str, optional
        TRC marker name -> keypoint name (e.g. ``{"RKnee": "r_knee"}``).
        Markers not listed get their normalised name
        (:func:`normalise_marker_name`). A duplicated marker name is first
        made unique (``RKNE``, ``RKNE_2``; :func:`skatesim.gaps.unique_labels`),
        and the mapping applies to the unique names.
    frame : {"paper", "opensim", "project"}, default "paper"
        Axes of the file (see the module docstring); ``"y-up"`` is an alias
        of ``"opensim"``.
    mass : float, optional
        Athlete mass, kg, stored as ``metadata["mass"]``.
    fill_gaps : float, optional
        Longest interior gap, s, to fill by linear interpolation
        (:meth:`Trial.fill_gaps`). Without it empty or NaN coordinates stay
        NaN (gaps, listed in ``metadata["gaps"]``). Gaps at the start or end
        are never filled.
    max_jitter : float, default 0
        Extra allowed deviation of a printed time from ``t0 + i / DataRate``,
        as a fraction of the sample period, on top of the printed precision.
    name : str, optional
        Trial name; default the file stem.

    Returns
    -------
    Trial
        Columns ``{keypoint}_x/_y/_z`` (m, project frame) in marker order, on
        the time base ``t0 + i / DataRate`` rebuilt from the header rate
        (the printed times lie within their printed precision of it).
        ``metadata``: ``sample_rate`` (Hz, the header DataRate),
        ``time_base`` (how the time base was rebuilt), ``frame`` (the
        project frame), ``source_frame``, ``units`` (SI), ``conversions``
        (list of str), ``markers`` (unique marker name -> keypoint),
        ``renamed_labels`` (list of ``[index, old, new]`` for duplicated
        marker names), ``gaps`` (rows of
        :func:`skatesim.gaps.point_gap_table`, before any filling),
        ``first_frame`` (Frame# of the first row), ``encoding``,
        ``delimiter``, ``trc`` (the header fields), ``mass`` if given,
        ``gap_filling`` if gaps were filled, ``warnings`` if any (a
        NumFrames that disagrees with the rows found, duplicate names, gaps,
        a Latin-1 file); each warning is also emitted as a SkatesimWarning.

    Raises
    ------
    TrialFormatError
        Missing file, binary or UTF-16 content, not a TRC file, malformed
        header (names the line), marker count disagreeing with NumMarkers, a
        row with the wrong number of cells or a non-numeric cell (names the
        line and marker), missing or non-increasing times, a dropped frame (a
        Frame# jump or a time step of k >= 2 samples; names the lines), times
        off the DataRate grid by more than their printed precision (names the
        line), duplicate keypoint names after mapping.
    UnitsError
        Unknown Units, or positions implausible for the stated Units.
    ParameterError
        Unknown `frame`, bad `mapping`, `mass`, `fill_gaps` or `max_jitter`.
    """
    if fill_gaps is not None and not (isinstance(fill_gaps, (int, float)) and
                                      math.isfinite(fill_gaps) and fill_gaps > 0):
        raise ParameterError(f"fill_gaps must be a positive number of seconds, got {fill_gaps!r}")
    if not (isinstance(max_jitter, (int, float)) and math.isfinite(max_jitter) and
            0 <= max_jitter < 0.5):
        raise ParameterError(f"max_jitter must be a fraction of a sample period in [0, 0.5), "
                             f"got {max_jitter!r}")
    if mass is not None and not (isinstance(mass, (int, float)) and not isinstance(mass, bool)
                                 and math.isfinite(mass) and mass > 0):
        raise ParameterError(f"mass must be a positive number of kg, got {mass!r}")
    fkey = _frame(frame)
    path = Path(path)
    where = str(path)
    text, encoding = decode_text(path, "TRC file")
    warnings: list[str] = []
    if encoding not in ("utf-8", "utf-8-sig"):
        _note(warnings, where, f"the file is not UTF-8; decoded as {encoding}")
    lines = text.splitlines()
    if len(lines) < 5:
        raise TrialFormatError(
            f"{where}: {len(lines)} line(s); a TRC file has 5 header lines (PathFileType, "
            "header keys, header values, marker names, X1 Y1 Z1 labels) and then data rows"
        )
    first = lines[0]
    word = first.strip()[:12]
    if word.lower() != "pathfiletype":
        raise TrialFormatError(
            f"{where}: line 1 starts with {first.strip()[:20]!r}, not 'PathFileType'; "
            "this is not a TRC file (or its first line is missing)"
        )
    after = first.strip()[12:13]
    delim = after if after in ("\t", ",", ";") else None
    if delim is None:
        raise TrialFormatError(
            f"{where}: line 1: 'PathFileType' is followed by "
            f"{'a space' if after == ' ' else repr(after)}, not by a tab, comma or semicolon; "
            "TRC files are tab-separated (comma and semicolon are also read): re-export the "
            "file with tabs"
        )
    cells1 = _split(first.strip(), delim)

    # ---- header keys / values (lines 2, 3)
    keys_row, vals_row = _split(lines[1], delim), _split(lines[2], delim)
    keys = {}
    for j, k in enumerate(keys_row):
        if k:
            keys[k.lower()] = vals_row[j] if j < len(vals_row) else ""
    rate_key = "DataRate"
    if not keys.get("datarate") and keys.get("camerarate"):
        rate_key = "CameraRate"
        _note(warnings, where, "header has no DataRate value; the CameraRate was used as the "
              "sample rate of the rows")
    rate = _number(_header_value(keys, rate_key, where), rate_key, where)
    camera = keys.get("camerarate")
    if camera and rate_key == "DataRate" and _isfloat(camera) and float(camera) != rate:
        _note(warnings, where, f"header CameraRate {camera} Hz differs from DataRate {rate:g} Hz; "
              "the rows are sampled at DataRate")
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
    markers, renamed = unique_labels([c for _, c in found])
    if renamed:
        _note(warnings, where,
              f"duplicate marker name(s) on line 4 made unique: "
              + ", ".join(f"{old} -> {new} (marker {i + 1})" for i, old, new in renamed[:_FEW])
              + (f", ... ({len(renamed)} in total)" if len(renamed) > _FEW else ""))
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
            other = "\t" if "\t" in raw else (";" if ";" in raw else ("," if "," in raw else None))
            hint = ""
            if other != delim:
                hint = (f" (this line is {DELIMITER_NAMES[other]}-separated, the header "
                        f"{DELIMITER_NAMES[delim]}-separated)")
            raise TrialFormatError(
                f"{where}: line {ln} has {len(cells)} cell(s), expected {width} (Frame#, Time "
                f"and X, Y, Z of {n_markers} markers){hint}; leave missing values empty but keep "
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
                        f"{where}: line {line_no[i]}, {what}: {c!r} is not a number"
                        f"{decimal_comma_hint(c, delim)}; write plain decimal numbers (leave the "
                        "cell empty for a missing value)"
                    ) from None
    if n_frames is not None and n_frames != len(rows):
        warnings.append(
            f"header NumFrames is {n_frames} but the file has {len(rows)} data rows; "
            "the rows found were read"
        )

    # ---- frame numbers: consecutive, else a frame was dropped
    first_frame = _check_frames([r[0] for r in rows], line_no, where, warnings)

    # ---- time: the printed times must lie on t0 + i / rate within their printed precision
    t_cells = [r[1] for r in rows]
    t_file = data[:, 0]
    _check_rate(t_file, t_cells, rate, rate_key, line_no, where)
    tb = regular_time_base(t_file, t_cells, rate, lines=line_no, where=where,
                           column="column 'Time'", rate_name=f"header {rate_key}",
                           max_jitter=max_jitter)
    t = tb.time

    # ---- units and frame
    xyz = data[:, 1:].reshape(len(rows), n_markers, 3) * factor
    perm = TRC_FRAMES[fkey][1]
    xyz = np.stack([sign * xyz[..., src] for src, sign in perm], axis=-1) + 0.0
    conversions = []
    if factor != 1.0:
        conversions.append(f"position: {unit_text.strip()} -> m (x {factor:.10g})")
    if fkey != "project":
        conversions.append(
            f"frame: {TRC_FRAMES[fkey][0]} -> {PROJECT_FRAME}: {_FORMULA[fkey]}"
        )
    _check_plausible(xyz, 1.0 / rate, markers, unit_text, where)

    cols = [f"{kp}_{ax}" for kp in kp_names for ax in "xyz"]
    signals = {col: xyz[:, m, a] for m in range(n_markers) for a, col in
               enumerate(cols[3 * m: 3 * m + 3])}
    gaps = point_gap_table(t, signals)
    if gaps:
        holed = list(dict.fromkeys(g["signal"] for g in gaps))
        _note(warnings, where,
              f"{len(gaps)} gap(s) (empty or NaN coordinates) in {len(holed)} marker(s): "
              f"{', '.join(holed[:_FEW])}{' ...' if len(holed) > _FEW else ''}; kept as NaN "
              "(see metadata['gaps']; --fill-gaps SECONDS, or read_trc(fill_gaps=SECONDS), fills short interior gaps)")
    meta = {
        "sample_rate": float(rate),
        "time_base": tb.note,
        "frame": PROJECT_FRAME,
        "source_frame": TRC_FRAMES[fkey][0],
        "units": dict(SI_UNITS),
        "conversions": conversions,
        "markers": dict(zip(markers, kp_names)),
        "renamed_labels": [[i, old, new] for i, old, new in renamed],
        "gaps": gaps,
        "first_frame": first_frame,
        "encoding": encoding,
        "delimiter": DELIMITER_NAMES[delim],
        "trc": header_info,
    }
    if mass is not None:
        meta["mass"] = float(mass)
    if warnings:
        meta["warnings"] = warnings
    trial = Trial(t, signals, metadata=meta, name=name or path.stem, source=where)
    if fill_gaps is not None and gaps:
        trial = trial.fill_gaps(fill_gaps)
    return trial


def _check_frames(cells, lines, where, warnings) -> int | None:
    """Frame# must count up by one; a jump is a dropped frame. Returns the first frame number."""
    try:
        frames = np.array([float(c) for c in cells])
    except ValueError:
        bad = next(i for i, c in enumerate(cells) if not _isfloat(c))
        warnings.append(f"column Frame# is not numeric ({cells[bad]!r} on line {lines[bad]}); "
                        "frame numbers were not checked")
        return None
    if not np.all(np.isfinite(frames)) or np.any(frames != np.round(frames)):
        warnings.append("column Frame# has empty or non-integer cells; frame numbers were not "
                        "checked")
        return None
    step = np.diff(frames)
    bad = np.flatnonzero(step != 1)
    if bad.size:
        j = int(bad[0])
        if step[j] > 1:
            what = f"jumps from {int(frames[j])} to {int(frames[j + 1])} ({int(step[j]) - 1} frame(s) dropped)"
        else:
            what = f"goes from {int(frames[j])} to {int(frames[j + 1])} (not counting up)"
        raise TrialFormatError(
            f"{where}: column Frame# {what} between lines {lines[j]} and {lines[j + 1]} "
            f"({bad.size} break(s) in total); frames must be consecutive: insert the missing "
            "rows with empty coordinates (they become gaps)"
        )
    return int(frames[0])


def _check_rate(t, cells, rate, rate_key, lines, where) -> None:
    """Refuse a header rate that disagrees with the Time column beyond rounding (e.g. a wrong DataRate)."""
    dt = np.diff(t)
    if dt.size == 0 or not np.all(np.isfinite(dt)) or np.any(dt <= 0):
        return  # the time-base check names the line
    med = float(np.median(dt))
    # The rate over the whole column (in sample periods, so a dropped frame does not bias it):
    # its error is the printed rounding of the first and last time over the span, far smaller
    # than that of one printed step.
    periods = float(np.sum(np.maximum(np.rint(dt / med), 1.0)))
    span = float(t[-1] - t[0])
    actual = periods / span
    tol_cells = printed_tolerance(cells)
    tol = _RATE_TOL + float(tol_cells[0] + tol_cells[-1]) / span
    if abs(actual - rate) > tol * rate:
        raise TrialFormatError(
            f"{where}: header {rate_key} {rate:g} Hz disagrees with column 'Time' "
            f"({actual:.6g} Hz over {span:.6g} s, median step {med:.6g} s) by more than "
            f"{_RATE_TOL:.0%} plus the printed precision; correct {rate_key} on line 3 or the times"
        )


def _check_plausible(xyz, period, markers, unit_text, where) -> None:
    """Refuse positions that move or spread too much for the stated Units (NaN-aware)."""
    with np.errstate(invalid="ignore"):
        step = np.linalg.norm(np.diff(xyz, axis=0), axis=-1) / period
    n_m = xyz.shape[1]
    speed = np.zeros(n_m)
    span = np.zeros(n_m)
    for m in range(n_m):
        s = step[:, m]
        s = s[np.isfinite(s)]
        speed[m] = float(np.median(s)) if s.size else 0.0
        v = xyz[:, m, :]
        ok = np.isfinite(v).all(axis=1)
        span[m] = float(np.max(np.ptp(v[ok], axis=0))) if ok.sum() >= 2 else 0.0
    worst = int(np.argmax(np.maximum(speed / _MAX_SPEED, span / _MAX_SPAN)))
    if speed[worst] > _MAX_SPEED or span[worst] > _MAX_SPAN:
        raise UnitsError(
            f"{where}: marker {markers[worst]!r} moves at a median {speed[worst]:.4g} m/s and "
            f"spans {span[worst]:.4g} m with Units = {unit_text!r} (limits {_MAX_SPEED:g} m/s, "
            f"{_MAX_SPAN:g} m); the values look like a smaller unit: correct Units on line 3 "
            "(e.g. mm)"
        )
