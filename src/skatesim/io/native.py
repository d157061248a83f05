"""Native trial format: ``NAME.csv`` plus an optional sidecar ``NAME.json``.

The CSV has a header line whose first column is ``time``, then one column per
signal (``body_x``, ``skate_l_steer``, ``skate_r_normal``, ``skate_l_contact``,
...). The sidecar holds metadata (``discipline``, ``mass`` [kg], ``height`` [m],
``sample_rate`` [Hz], ``frame``, ``units``, ``athlete``, ``session``,
``notes``). See ``docs/formats.md`` for the full description.

Reading validates everything and converts to SI (m, rad, N, s); every problem
raises one library exception naming the file, the column and the CSV line
(1-based, header = line 1) and saying how to fix it.
"""

from __future__ import annotations

import csv
import io as _io
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from skatesim.errors import ParameterError, TrialFormatError, UnitsError
from skatesim.io.atomic import write_text_atomic
from skatesim.io.jsonsafe import dumps
from skatesim.trial import Trial

__all__ = [
    "read_trial",
    "write_trial",
    "column_kind",
    "PROJECT_FRAME",
    "SI_UNITS",
    "UNIT_FACTORS",
]

#: Frame of all data inside skatesim (and of files written by :func:`write_trial`).
PROJECT_FRAME = "x forward, y left, z up"

#: Units of each quantity kind inside skatesim.
SI_UNITS = {"position": "m", "angle": "rad", "force": "N", "time": "s"}

#: Accepted units per quantity kind and their factor to SI.
UNIT_FACTORS: dict[str, dict[str, float]] = {
    "position": {"m": 1.0, "cm": 0.01, "mm": 0.001},
    "angle": {"rad": 1.0, "deg": math.pi / 180.0},
    "force": {"N": 1.0, "kN": 1000.0},
    "time": {"s": 1.0, "ms": 0.001},
}

# Plausibility limits (applied after conversion to SI).
_MAX_SPEED = 50.0  # m/s, median sample-to-sample speed of a position column
_MAX_SPAN = 10_000.0  # m, range of a position column
_MAX_ANGLE = 2.0 * math.pi  # rad
_MIN_FORCE = 5.0  # N, max |force| of a long trial with known mass
_LONG_TRIAL = 2.0  # s, "long" trial for the force check
_MAX_DT = 1.0  # s, median time step ...
_MANY_SAMPLES = 100  # ... for more than this many samples
_RATE_TOL = 0.01  # relative disagreement allowed between sidecar sample_rate and time
_FEW = 5  # how many lines to list in messages

_FRAME_ALIASES = {"xforwardyleftzup", "xforwardytotheleftzup", "xforwardytotheathletesleftzup"}

# Keys the reader computes; the writer does not store them.
_READ_DIAGNOSTICS = ("conversions", "warnings")


#: Unit (from :func:`skatesim.columns.unit_of`) -> quantity kind whose units a reader converts.
_KIND_OF_UNIT = {"s": "time", "m": "position", "rad": "angle", "N": "force"}


def column_kind(name: str) -> str | None:
    """Quantity kind of a column, from its name (the one column grammar, :mod:`skatesim.columns`).

    Parameters
    ----------
    name : str
        Column name.

    Returns
    -------
    str or None
        ``"time"``, ``"flag"`` (``_contact``), ``"force"`` (N), ``"angle"``
        (rad: ``_steer``, ``_lean``, ``_angle``, segment Euler angles
        ``_phi``/``_theta``/``_psi``, ``_roll``/``_pitch``), ``"position"``
        (m: ``_x``, ``_y``, ``_z``, ``_extension``, ``_length``); ``None``
        otherwise (read as-is, no unit conversion).

    Examples
    --------
    >>> [column_kind(c) for c in ("time", "body_x", "skate_l_lean", "skate_r_force_z", "lower_leg_psi")]
    ['time', 'position', 'angle', 'force', 'angle']
    """
    from ..columns import unit_of

    if name.endswith("_contact"):
        return "flag"
    try:
        unit = unit_of(name)
    except KeyError:
        return None
    return _KIND_OF_UNIT.get(unit)


def _lines(lines: np.ndarray, idx: np.ndarray) -> str:
    """'lines 3, 4, 9 (12 in total)' for the sample indices `idx`."""
    shown = ", ".join(str(int(lines[i])) for i in idx[:_FEW])
    word = "line" if len(idx) == 1 else "lines"
    more = f" ({len(idx)} in total)" if len(idx) > _FEW else ""
    return f"{word} {shown}{more}"


def _resolve(path: str | os.PathLike) -> tuple[Path, Path]:
    path = Path(path)
    if path.suffix.lower() == ".json":
        path = path.with_suffix(".csv")
    elif path.suffix.lower() != ".csv":
        path = path.with_name(path.name + ".csv")
    return path, path.with_suffix(".json")


# --------------------------------------------------------------------- sidecar
def _positive(meta: dict, key: str, where: str) -> None:
    if key not in meta:
        return
    v = meta[key]
    ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0
    if not ok:
        raise TrialFormatError(
            f"{where}: '{key}' must be a positive number, got {v!r}; "
            f"fix or remove it in the sidecar"
        )


def _parse_units(raw: Any, where: str) -> dict[str, str]:
    """Validate the sidecar 'units' dict; return canonical unit per kind."""
    units = dict(SI_UNITS)
    if raw is None:
        return units
    if not isinstance(raw, dict):
        raise UnitsError(
            f"{where}: 'units' must be an object such as "
            f'{{"position": "mm", "angle": "deg"}}, got {raw!r}'
        )
    for kind, unit in raw.items():
        if kind not in UNIT_FACTORS:
            raise UnitsError(
                f"{where}: unknown quantity kind {kind!r} in 'units'; "
                f"accepted kinds are {', '.join(UNIT_FACTORS)}"
            )
        accepted = UNIT_FACTORS[kind]
        canon = None
        if isinstance(unit, str):
            canon = {u.lower(): u for u in accepted}.get(unit.strip().lower())
        if canon is None:
            raise UnitsError(
                f"{where}: unknown {kind} unit {unit!r} in 'units'; "
                f"accepted {kind} units are {', '.join(accepted)}"
            )
        units[kind] = canon
    return units


def _read_sidecar(json_path: Path, csv_path: Path) -> tuple[dict, dict[str, str], list[str]]:
    warnings: list[str] = []
    if not json_path.exists():
        warnings.append(
            f"no sidecar {json_path.name} next to {csv_path.name}; SI units assumed "
            "(m, rad, N, s), frame x forward, y left, z up, no mass or height known"
        )
        return {}, dict(SI_UNITS), warnings
    where = str(json_path)
    text = json_path.read_text(encoding="utf-8-sig")
    try:
        meta = json.loads(text)
    except json.JSONDecodeError as exc:
        raise TrialFormatError(
            f"{where}: not valid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}; "
            "fix the sidecar (or delete it to read the CSV with SI units assumed)"
        ) from None
    if not isinstance(meta, dict):
        raise TrialFormatError(
            f"{where}: the sidecar must be a JSON object ({{...}}) of metadata keys, "
            f"got a {type(meta).__name__}"
        )
    for key in ("mass", "height", "sample_rate"):
        _positive(meta, key, where)
    frame = meta.get("frame")
    if frame is not None:
        norm = "".join(ch for ch in str(frame).lower() if ch.isalnum())
        if not isinstance(frame, str) or norm not in _FRAME_ALIASES:
            raise TrialFormatError(
                f"{where}: frame {frame!r} is not the project frame {PROJECT_FRAME!r}; "
                "skatesim does not rotate native files: convert the data to x forward, "
                "y to the athlete's left, z up and set \"frame\" accordingly"
            )
    units = _parse_units(meta.get("units"), where)
    old = meta.get("warnings")
    if isinstance(old, list):
        warnings = [str(w) for w in old] + warnings
    return meta, units, warnings


# ------------------------------------------------------------------------- CSV
def _read_table(csv_path: Path) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Parse the CSV into header, (N, C) float array (NaN for gaps), (N,) line numbers."""
    where = str(csv_path)
    text = csv_path.read_text(encoding="utf-8-sig")
    if not text.strip():
        raise TrialFormatError(
            f"{where}: the file is empty; a trial file needs a header line starting "
            "with 'time' and at least 2 data rows"
        )
    reader = csv.reader(_io.StringIO(text, newline=""))
    header: list[str] | None = None
    rows: list[list[str]] = []
    lines: list[int] = []
    for row in reader:
        if not row or (len(row) == 1 and not row[0].strip()):
            continue  # blank line
        if header is None and all(not c.strip() for c in row):
            continue  # blank line before the header
        if header is None:
            header = [c.strip() for c in row]
            header_line = reader.line_num
            continue
        if len(row) != len(header):
            raise TrialFormatError(
                f"{where}: line {reader.line_num} has {len(row)} cells but the header "
                f"(line {header_line}) has {len(header)} columns; every row needs one "
                "value per column (leave a cell empty for a missing value)"
            )
        rows.append(row)
        lines.append(reader.line_num)
    if header is None:
        raise TrialFormatError(
            f"{where}: the file has no header; a trial file needs a header line starting "
            "with 'time' and at least 2 data rows"
        )
    if header[0] != "time":
        hint = (
            "move the 'time' column to the front"
            if "time" in header
            else "the first column must be named 'time' (seconds, or ms with units.time)"
        )
        raise TrialFormatError(
            f"{where}: line {header_line} (header): first column is {header[0]!r}, "
            f"expected 'time'; {hint}"
        )
    for j, name in enumerate(header):
        if not name:
            raise TrialFormatError(
                f"{where}: line {header_line} (header): column {j + 1} has no name; "
                "give every column a name"
            )
        if name in header[:j]:
            first = header.index(name) + 1
            raise TrialFormatError(
                f"{where}: line {header_line} (header): duplicate column name {name!r} "
                f"(columns {first} and {j + 1}); rename or remove one of them"
            )
    if len(rows) < 2:
        raise TrialFormatError(
            f"{where}: {len(rows)} data row(s) after the header; a trial needs at least 2"
        )
    data = np.empty((len(rows), len(header)), dtype=np.float64)
    for j, name in enumerate(header):
        col = [r[j] if r[j].strip() else "nan" for r in rows]
        try:
            data[:, j] = np.array(col, dtype=np.float64)
        except ValueError:
            data[:, j] = [_cell(c, name, lines[i], where) for i, c in enumerate(col)]
    return header, data, np.asarray(lines, dtype=np.int64)


def _cell(text: str, column: str, line: int, where: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise TrialFormatError(
            f"{where}: column {column!r}, line {line}: {text.strip()!r} is not a number; "
            "write plain decimal numbers with '.' as decimal separator "
            "(leave the cell empty for a missing value)"
        ) from None


# ------------------------------------------------------------------------ gaps
def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) index pairs (stop exclusive) of True runs in `mask`."""
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))


def _fill_gaps(header, data, t, lines, fill_gaps, where) -> list[dict]:
    bad = ~np.isfinite(data[:, 1:])
    cols = [j for j in range(bad.shape[1]) if bad[:, j].any()]
    if not cols:
        return []
    if fill_gaps is None:
        parts = [
            f"{header[j + 1]!r} ({_lines(lines, np.flatnonzero(bad[:, j]))})" for j in cols
        ]
        raise TrialFormatError(
            f"{where}: missing or non-finite values (empty, NaN or inf) in column(s) "
            f"{'; '.join(parts)}; re-export without gaps, or read with "
            "fill_gaps=SECONDS to interpolate interior gaps up to that length"
        )
    filled = []
    n = len(t)
    for j in cols:
        name = header[j + 1]
        v = data[:, j + 1]
        for a, b in _runs(bad[:, j]):
            span = f"t = {t[a]:.6g} to {t[b - 1]:.6g} s (lines {lines[a]}-{lines[b - 1]}, {b - a} samples)"
            if a == 0 or b == n:
                edge = "start" if a == 0 else "end"
                raise TrialFormatError(
                    f"{where}: column {name!r}: gap at the {edge} of the trial, {span}; "
                    "gaps at the start or end cannot be interpolated: trim those rows "
                    "(or drop the column)"
                )
            length = t[b] - t[a - 1]
            if length > fill_gaps * (1 + 1e-9):
                raise TrialFormatError(
                    f"{where}: column {name!r}: gap {span} is {length:.6g} s long "
                    f"(between the valid samples at lines {lines[a - 1]} and {lines[b]}), "
                    f"longer than fill_gaps={fill_gaps:g} s; raise fill_gaps if "
                    "interpolating that long is acceptable, or trim the trial"
                )
            if column_kind(name) == "flag" and v[a - 1] != v[b]:
                raise TrialFormatError(
                    f"{where}: column {name!r}: contact flag changes inside the gap {span}; "
                    "a flag gap is filled only when the flag is the same on both sides"
                )
            filled.append(
                {"column": name, "t_start": float(t[a]), "t_end": float(t[b - 1]),
                 "samples": int(b - a)}
            )
        good = np.isfinite(v)
        v[~good] = np.interp(t[~good], t[good], v[good])
    return filled


# ------------------------------------------------------------------------ time
def check_time_base(t, lines, *, where: str, max_jitter: float, time_unit: str = "s",
                    sample_rate: float | None = None, column: str = "column 'time'",
                    rate_name: str = "sidecar sample_rate") -> None:
    """Refuse a time base that is not finite, strictly increasing and evenly sampled.

    Shared by the readers (native CSV, TRC); each error names the file, the
    column and the line.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Times, s.
    lines : sequence of int, shape (N,)
        File line of each sample.
    where : str
        The file, for messages.
    max_jitter : float
        Largest relative deviation of a step from the median step.
    time_unit : str
        The unit the file claimed ("s" or "ms"), for the unit hints.
    sample_rate : float, optional
        Rate the file's header or sidecar states, Hz; checked against the times.
    column, rate_name : str
        How the messages name the time column and the stated rate.
    """
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise TrialFormatError(
            f"{where}: {column}: missing or non-finite time stamp at "
            f"{_lines(lines, bad)}; every row needs a time (gaps are filled only in signals)"
        )
    dt = np.diff(t)
    dup = np.flatnonzero(dt == 0)
    back = np.flatnonzero(dt < 0)
    if dup.size and (not back.size or dup[0] < back[0]):
        i = int(dup[0]) + 1
        raise TrialFormatError(
            f"{where}: {column}: duplicate time stamp {float(t[i])!r} at lines "
            f"{lines[i - 1]} and {lines[i]} ({dup.size} duplicate(s) in total); "
            "remove the repeated rows"
        )
    if back.size:
        i = int(back[0]) + 1
        raise TrialFormatError(
            f"{where}: {column}: time goes backwards at line {lines[i]} "
            f"({float(t[i])!r} after {float(t[i - 1])!r} at line {lines[i - 1]}); rows must be sorted "
            "by strictly increasing time"
        )
    med = float(np.median(dt))
    if time_unit == "s" and med > _MAX_DT and len(t) > _MANY_SAMPLES:
        raise UnitsError(
            f"{where}: {column} is labelled seconds but its median step is {med:g} s "
            f"over {len(t)} samples; the values look like milliseconds: set "
            '"units": {"time": "ms"} in the sidecar'
        )
    dev = np.abs(dt - med) / med
    jit = np.flatnonzero(dev > max_jitter)
    if jit.size:
        i = int(jit[0]) + 1
        raise TrialFormatError(
            f"{where}: {column}: irregular sampling at line {lines[i]}: "
            f"dt = {dt[i - 1]:.6g} s, expected {med:.6g} s (median) within "
            f"{max_jitter:.3g} relative ({jit.size} irregular step(s) in total); "
            "resample the trial to a constant rate, fill dropped rows with empty cells "
            "(then use fill_gaps), or raise max_jitter"
        )
    rate = sample_rate
    if rate is not None:
        actual = 1.0 / med
        if abs(actual - rate) > _RATE_TOL * rate:
            hint = ""
            ratio = rate / actual
            if time_unit == "s" and 900 < ratio < 1100:
                hint = ' (the time column looks like ms: set "units": {"time": "ms"})'
            elif time_unit == "ms" and 0.0009 < ratio < 0.0011:
                hint = ' (the time column looks like seconds: set "units": {"time": "s"})'
            raise TrialFormatError(
                f"{where}: {rate_name} {rate:g} Hz disagrees with {column} "
                f"(median step {med:.6g} s = {actual:.6g} Hz) by more than "
                f"{_RATE_TOL:.0%}{hint}; correct {rate_name} or the times"
            )


# ---------------------------------------------------------------- plausibility
def _plausibility(name, kind, v, t, units, meta, where) -> None:
    unit = units.get(kind)
    if kind == "position":
        span = float(np.max(v) - np.min(v))
        speed = float(np.median(np.abs(np.diff(v)) / np.diff(t)))
        if speed > _MAX_SPEED or span > _MAX_SPAN:
            smaller = {"m": "'mm' or 'cm'", "cm": "'mm'"}.get(unit)
            fix = (f'set "units": {{"position": {smaller}}} in the sidecar'
                   if smaller else "check the data: no smaller accepted unit exists")
            raise UnitsError(
                f"{where}: column {name!r} (position, labelled {unit!r}) implies a median "
                f"speed of {speed:.4g} m/s and spans {span:.4g} m (limits {_MAX_SPEED:g} m/s, "
                f"{_MAX_SPAN:g} m); the values look like smaller units: {fix}"
            )
    elif kind == "angle":
        peak = float(np.max(np.abs(v)))
        if peak > _MAX_ANGLE:
            fix = ('set "units": {"angle": "deg"} in the sidecar' if unit == "rad"
                   else "check the data")
            raise UnitsError(
                f"{where}: column {name!r} (angle, labelled {unit!r}) reaches |value| = "
                f"{peak:.4g} rad > 2*pi; the values look like degrees: {fix} "
                "(if the angle is unwrapped over several turns, wrap it to (-pi, pi])"
            )
    elif kind == "force" and unit == "N" and meta.get("mass") is not None:
        peak = float(np.max(np.abs(v)))
        if 0.0 < peak < _MIN_FORCE and t[-1] - t[0] >= _LONG_TRIAL:
            raise UnitsError(
                f"{where}: column {name!r} (force, labelled 'N') never exceeds "
                f"{peak:.4g} N over {t[-1] - t[0]:.3g} s for an athlete of {meta['mass']:g} kg; "
                'the values look like kilonewtons: set "units": {"force": "kN"} in the sidecar'
            )


# ---------------------------------------------------------------------- public
def read_trial(path: str | os.PathLike, *, fill_gaps: float | None = None,
               max_jitter: float = 0.01) -> Trial:
    """Read a native trial (``NAME.csv`` + optional ``NAME.json``), validated, in SI.

    Parameters
    ----------
    path : path-like
        The CSV file (``NAME.csv``); ``NAME`` or ``NAME.json`` are accepted too.
    fill_gaps : float, optional
        Longest interior gap, in seconds, to fill by linear interpolation. A gap's
        length is the time between the valid samples on either side of it. Without
        it any empty/NaN/inf cell is an error.
    max_jitter : float, default 0.01
        Largest allowed relative deviation of any time step from the median step.

    Returns
    -------
    Trial
        ``name`` is the file stem, ``source`` the CSV path. ``metadata`` holds the
        sidecar keys, with ``units`` set to SI, ``conversions`` (list of str, one per
        converted quantity kind), ``gap_filling`` (list of dicts ``column``,
        ``t_start``, ``t_end``, ``samples``; only if something was filled) and
        ``warnings`` (list of str; only if any).

    Raises
    ------
    TrialFormatError
        Missing/empty/malformed file, bad header, non-numeric cell, gaps, bad time
        column, invalid sidecar (message names file, column and line).
    UnitsError
        Unknown unit in the sidecar, or values implausible for their units.
    ParameterError
        Invalid `fill_gaps` or `max_jitter`.
    """
    if fill_gaps is not None and not (math.isfinite(fill_gaps) and fill_gaps > 0):
        raise ParameterError(f"fill_gaps must be a positive number of seconds, got {fill_gaps!r}")
    if not (math.isfinite(max_jitter) and max_jitter >= 0):
        raise ParameterError(f"max_jitter must be a non-negative fraction, got {max_jitter!r}")
    csv_path, json_path = _resolve(path)
    where = str(csv_path)
    if not csv_path.is_file():
        raise TrialFormatError(
            f"{where}: trial file not found; give the path of an existing NAME.csv "
            "(its metadata is read from NAME.json beside it)"
        )
    meta, units, warnings = _read_sidecar(json_path, csv_path)
    header, data, lines = _read_table(csv_path)

    t = data[:, 0] * UNIT_FACTORS["time"][units["time"]]
    check_time_base(t, lines, where=where, max_jitter=max_jitter, time_unit=units["time"],
                    sample_rate=meta.get("sample_rate"))
    filled = _fill_gaps(header, data, t, lines, fill_gaps, where)

    conversions: list[str] = []
    for kind, unit in units.items():
        factor = UNIT_FACTORS[kind][unit]
        if factor != 1.0 and (kind == "time" or any(column_kind(c) == kind for c in header)):
            conversions.append(f"{kind}: {unit} -> {SI_UNITS[kind]} (x {factor:.10g})")

    signals: dict[str, np.ndarray] = {}
    unknown = []
    for j, name in enumerate(header[1:], start=1):
        kind = column_kind(name)
        v = data[:, j]
        if kind == "flag":
            wrong = np.flatnonzero((v != 0) & (v != 1))
            if wrong.size:
                raise TrialFormatError(
                    f"{where}: column {name!r} is a contact flag and must be 0 or 1, "
                    f"found {float(v[wrong[0]])!r} at {_lines(lines, wrong)}; write 1 for "
                    "contact, 0 for no contact"
                )
        elif kind in UNIT_FACTORS:
            v = v * UNIT_FACTORS[kind][units[kind]]
            _plausibility(name, kind, v, t, units, meta, where)
        else:
            unknown.append(name)
        signals[name] = v
    if unknown:
        warnings.append(
            f"column(s) {', '.join(unknown)} have no recognised name suffix "
            "(_x/_y/_z, _steer/_lean/_angle, _normal/_lateral/_force, _contact); "
            "read as-is without unit conversion"
        )

    meta = dict(meta)
    meta["units"] = dict(SI_UNITS)
    meta["conversions"] = conversions
    if filled:
        meta["gap_filling"] = filled
    if warnings:
        meta["warnings"] = warnings
    else:
        meta.pop("warnings", None)
    return Trial(t, signals, metadata=meta, name=csv_path.stem, source=where)


def write_trial(trial: Trial, path: str | os.PathLike) -> tuple[Path, Path]:
    """Write `trial` as ``NAME.csv`` + ``NAME.json`` (SI units), each atomically.

    Floats are written with :func:`repr` (shortest text that round-trips
    exactly); contact flags as ``0``/``1``. The sidecar holds the trial's
    metadata with ``units`` set to SI and ``frame`` to the project frame;
    read-time diagnostics (``conversions``, ``warnings``) are not stored.

    Parameters
    ----------
    trial : Trial
        Trial to write (already SI, project frame).
    path : path-like
        ``NAME.csv`` (or ``NAME``); the folder is created if needed.

    Returns
    -------
    (Path, Path)
        Paths of the CSV and the JSON sidecar.

    Raises
    ------
    TrialFormatError
        If a metadata value cannot be stored as JSON.
    """
    csv_path, json_path = _resolve(path)
    csv_path.parent.mkdir(parents=True, exist_ok=True)

    cols = [("time", trial.time)] + list(trial.signals.items())
    text_cols = []
    for name, v in cols:
        if column_kind(name) == "flag" and np.all((v == 0) | (v == 1)):
            text_cols.append(["1" if x else "0" for x in v.tolist()])
        else:
            text_cols.append([repr(x) for x in v.tolist()])
    buf = _io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([c for c, _ in cols])
    w.writerows(zip(*text_cols))

    meta = {k: v for k, v in trial.metadata.items() if k not in _READ_DIAGNOSTICS}
    meta["units"] = dict(SI_UNITS)
    meta.setdefault("frame", PROJECT_FRAME)
    try:
        side = dumps(meta)
    except (TypeError, ValueError) as exc:
        raise TrialFormatError(
            f"{json_path}: cannot store metadata of trial {trial.name!r} as JSON ({exc}); "
            "keep metadata to numbers, strings, lists and dicts"
        ) from None
    write_text_atomic(csv_path, buf.getvalue())
    write_text_atomic(json_path, side)
    return csv_path, json_path
