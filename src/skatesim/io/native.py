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
import math
import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from skatesim.errors import ParameterError, TrialFormatError, UnitsError
from skatesim.gaps import point_gap_table
from skatesim.io.atomic import write_text_atomic
from skatesim.io.jsonsafe import dumps
from skatesim.io.textfile import DELIMITER_NAMES, decimal_comma_cells, read_json, read_text, sniff_delimiter, split_rows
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

#: Units of each quantity kind inside skatesim (written to every sidecar; a trial with
#: moment columns also gets ``"moment": "N m"``, see :data:`_ALL_SI`).
SI_UNITS = {"position": "m", "angle": "rad", "force": "N", "time": "s"}
# Every kind a sidecar may name, with its SI unit.
_ALL_SI = {**SI_UNITS, "moment": "N m"}

#: Accepted units per quantity kind and their factor to SI.
UNIT_FACTORS: dict[str, dict[str, float]] = {
    "position": {"m": 1.0, "cm": 0.01, "mm": 0.001},
    "angle": {"rad": 1.0, "deg": math.pi / 180.0},
    "force": {"N": 1.0, "kN": 1000.0},
    "time": {"s": 1.0, "ms": 0.001},
    "moment": {"N m": 1.0, "N mm": 0.001, "kN m": 1000.0},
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

_G = 9.81  # m/s^2
_MAX_BODY_WEIGHTS = 20.0  # peak force above this many body weights: the values look like N labelled kN
_ASSUMED_MASS = 100.0  # kg, for the force and moment limits when the sidecar gives no mass
_MAX_MOMENT_ARM = 1.0  # m, moment limit = _MAX_BODY_WEIGHTS body weights at this arm
_MAX_COP_SPAN = 5.0  # m, range of a centre-of-pressure column (plates are under a metre)
_MAX_STEER = 1.0  # rad, a steer this far off the path heading: degrees labelled rad
_MIN_STEER_DEG = 0.5  # deg, a varying steer that never exceeds this is radians labelled deg
_MIN_LEAN_DEG = 2.0  # deg, the same for lean (skating leans reach tens of degrees)
_SEGMENT_RANGE = (0.1, 1.0)  # m, median limb-segment length between markers
_SPEED_WINDOW = 0.2  # s, window of the forward-speed estimate (averages out marker noise)

#: Forward speed range (m/s, median) implied by the sidecar "discipline"; "speed_range" overrides.
DISCIPLINE_SPEEDS = {"speed skating": (2.0, 20.0), "ski skating": (1.0, 12.0)}

# Points whose horizontal path is the athlete's forward motion, in order of preference.
_PATH_POINTS = ("body", "com", "pelvis", "mid_hip", "true_com")
# Marker pairs that are one limb segment; l_/r_ prefix or _l/_r suffix.
_SEGMENTS = (("hip", "knee"), ("knee", "ankle"), ("shoulder", "elbow"), ("elbow", "wrist"))

_FRAME_ALIASES = {"xforwardyleftzup", "xforwardytotheleftzup", "xforwardytotheathletesleftzup"}

# Keys the reader computes; the writer does not store them (a re-read recomputes them).
_READ_DIAGNOSTICS = ("conversions", "warnings", "gaps", "source_encoding", "source_delimiter",
                     "source_decimal", "sidecar_encoding")


#: Unit (from :func:`skatesim.columns.unit_of`) -> quantity kind whose units a reader converts.
_KIND_OF_UNIT = {"s": "time", "m": "position", "rad": "angle", "N": "force", "N m": "moment"}


def column_kind(name: str) -> str | None:
    """Quantity kind of a column, from its name (the one column grammar, :mod:`skatesim.columns`).

    Parameters
    ----------
    name : str
        Column name.

    Returns
    -------
    str or None
        ``"time"``, ``"flag"`` (``_contact``), ``"force"`` (N: ``_normal``,
        ``_lateral``, ``_force``, force-plate ``plate{k}_force_{x,y,z}``),
        ``"moment"`` (N m: ``plate{k}_moment_{x,y,z}``, ``_moment``,
        ``_torque``), ``"angle"`` (rad: ``_steer``, ``_lean``, ``_angle``,
        segment Euler angles ``_phi``/``_theta``/``_psi``, ``_roll``/``_pitch``),
        ``"position"`` (m: ``_x``, ``_y``, ``_z``, ``plate{k}_cop_{x,y,z}``,
        ``_extension``, ``_length``); ``None`` otherwise (read as-is, no unit
        conversion).

    Examples
    --------
    >>> [column_kind(c) for c in ("time", "body_x", "skate_l_lean", "skate_r_force_z", "lower_leg_psi")]
    ['time', 'position', 'angle', 'force', 'angle']
    >>> [column_kind(c) for c in ("plate1_force_x", "plate2_cop_y", "plate1_moment_z")]
    ['force', 'position', 'moment']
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


def _unit_key(unit: str) -> str:
    """Spelling-insensitive unit key: 'N m', 'Nm', 'N.m', 'n*m' -> 'nm'."""
    return "".join(ch for ch in unit.lower() if ch.isalnum())


def _parse_units(raw: Any, where: str) -> dict[str, str]:
    """Validate the sidecar 'units' dict; return canonical unit per kind."""
    units = dict(_ALL_SI)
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
            canon = {_unit_key(u): u for u in accepted}.get(_unit_key(unit))
        if canon is None:
            raise UnitsError(
                f"{where}: unknown {kind} unit {unit!r} in 'units'; "
                f"accepted {kind} units are {', '.join(accepted)}"
            )
        units[kind] = canon
    return units


def _speed_range(meta: dict, where: str) -> tuple[tuple[float, float] | None, str]:
    """Forward-speed range to check (m/s) and where it comes from; None: no check."""
    if "speed_range" in meta:
        r = meta["speed_range"]
        if r is None:
            return None, ""
        ok = (isinstance(r, list) and len(r) == 2
              and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in r)
              and 0 <= r[0] < r[1])
        if not ok:
            raise TrialFormatError(
                f"{where}: 'speed_range' must be [LOW, HIGH] in m/s with 0 <= LOW < HIGH "
                f"(or null to skip the forward-speed check), got {r!r}"
            )
        return (float(r[0]), float(r[1])), f"sidecar speed_range {r[0]:g}-{r[1]:g} m/s"
    disc = meta.get("discipline")
    if not isinstance(disc, str):
        return None, ""
    norm = " ".join(disc.lower().replace("_", " ").replace("-", " ").split())
    for key in ("ski skating", "speed skating"):
        if key in norm or (key == "ski skating" and "ski" in norm and "skat" in norm):
            lo, hi = DISCIPLINE_SPEEDS[key]
            return (lo, hi), f"discipline {disc!r} ({lo:g}-{hi:g} m/s)"
    return None, ""


def _read_sidecar(json_path: Path, csv_path: Path) -> tuple[dict, dict[str, str], list[str]]:
    warnings: list[str] = []
    if not json_path.exists():
        warnings.append(
            f"no sidecar {json_path.name} next to {csv_path.name}; SI units assumed "
            "(m, rad, N, s), frame x forward, y left, z up, no mass or height known"
        )
        return {}, dict(_ALL_SI), warnings
    where = str(json_path)
    meta, enc = read_json(json_path, hint="or delete it to read the CSV with SI units assumed")
    if not isinstance(meta, dict):
        raise TrialFormatError(
            f"{where}: the sidecar must be a JSON object ({{...}}) of metadata keys, "
            f"got a {type(meta).__name__}"
        )
    meta = dict(meta)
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
    _speed_range(meta, where)  # validate early
    old = meta.get("warnings")
    if isinstance(old, list):
        warnings = [str(w) for w in old] + warnings
    if enc not in ("utf-8", "utf-8-sig"):
        warnings.append(f"sidecar {json_path.name} is {enc} text, not UTF-8: read as such")
    meta["sidecar_encoding"] = enc
    return meta, units, warnings


# ------------------------------------------------------------------------- CSV
def _read_table(csv_path: Path) -> tuple[list[str], np.ndarray, np.ndarray, dict]:
    """Parse the CSV into header, (N, C) float array (NaN for gaps), (N,) line numbers, format.

    The format dict holds ``encoding``, ``delimiter`` (name) and ``decimal``.
    """
    where = str(csv_path)
    text, encoding = read_text(csv_path, what="a CSV table")
    if not text.strip():
        raise TrialFormatError(
            f"{where}: the file is empty; a trial file needs a header line starting "
            "with 'time' and at least 2 data rows"
        )
    lines_all = text.splitlines()
    delimiter = None
    first = next(i for i, ln in enumerate(lines_all) if ln.strip())
    m = lines_all[first].lstrip(" ").rstrip("\r ")
    if m.lower().startswith("sep=") and len(m) <= 5:
        # Excel's "sep=;" first line names the delimiter; keep line numbers by blanking it.
        delimiter = m[4:] or ","
        lines_all[first] = ""
        text = "\n".join(lines_all)
        first = next((i for i, ln in enumerate(lines_all) if ln.strip()), None)
        if first is None:
            raise TrialFormatError(f"{where}: the file has only a 'sep=' line; a trial file needs "
                                   "a header line starting with 'time' and at least 2 data rows")
    if delimiter is None:
        delimiter = sniff_delimiter(lines_all[first])
    if delimiter not in DELIMITER_NAMES:
        raise TrialFormatError(
            f"{where}: 'sep={delimiter}' names an unsupported delimiter; use comma, semicolon or tab"
        )
    dname = DELIMITER_NAMES[delimiter]
    rows_iter = split_rows(text, delimiter, where)
    header_line, header = next(rows_iter)
    header = [c.strip() for c in header]
    rows: list[list[str]] = []
    lines: list[int] = []
    for number, row in rows_iter:
        if all(not c.strip() for c in row):
            continue  # a row of empty cells (spreadsheets write ';;;')
        if len(row) != len(header):
            hint = ""
            if delimiter == "," and len(row) > len(header):
                hint = ("; a decimal comma in a comma-delimited file splits numbers: export with "
                        "'.' as decimal mark or with ';' as delimiter")
            raise TrialFormatError(
                f"{where}: line {number} has {len(row)} cells but the header "
                f"(line {header_line}) has {len(header)} columns ({dname}-delimited file); every "
                f"row needs one value per column (leave a cell empty for a missing value){hint}"
            )
        rows.append(row)
        lines.append(number)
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
            first_j = header.index(name) + 1
            raise TrialFormatError(
                f"{where}: line {header_line} (header): duplicate column name {name!r} "
                f"(columns {first_j} and {j + 1}); rename or remove one of them"
            )
    if len(rows) < 2:
        raise TrialFormatError(
            f"{where}: {len(rows)} data row(s) after the header; a trial needs at least 2"
        )
    comma = decimal_comma_cells(zip(lines, rows), delimiter, where)
    data = np.empty((len(rows), len(header)), dtype=np.float64)
    for j, name in enumerate(header):
        col = [r[j].strip() or "nan" for r in rows]
        if comma:
            col = [c.replace(",", ".") for c in col]
        try:
            data[:, j] = np.array(col, dtype=np.float64)
        except ValueError:
            data[:, j] = [_cell(c, rows[i][j], name, lines[i], where, dname, comma)
                          for i, c in enumerate(col)]
    fmt = {"encoding": encoding, "delimiter": dname, "decimal": "," if comma else "."}
    return header, data, np.asarray(lines, dtype=np.int64), fmt


def _cell(text: str, raw: str, column: str, line: int, where: str, dname: str, comma: bool) -> float:
    try:
        return float(text)
    except ValueError:
        mark = "','" if comma else "'.'"
        raise TrialFormatError(
            f"{where}: column {column!r}, line {line}: {raw.strip()!r} is not a number; "
            f"write plain decimal numbers ({dname}-delimited file, {mark} as decimal mark; "
            "leave the cell empty for a missing value)"
        ) from None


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
def _finite(v: np.ndarray) -> np.ndarray:
    return v[np.isfinite(v)]


def _better_unit(kind: str, unit: str, value: float, lo: float, hi: float) -> tuple[str, float] | None:
    """The accepted unit of `kind` that would bring `value` (computed as if in `unit`) into [lo, hi].

    When several do, the one closest to the middle of the range (on a log scale) wins.
    """
    factors = UNIT_FACTORS[kind]
    best = None
    for cand, f in factors.items():
        if cand == unit or value <= 0:
            continue
        v = value * f / factors[unit]
        if lo <= v <= hi:
            mid = math.sqrt(lo * hi) if lo > 0 else hi / 2
            score = abs(math.log(v / mid))
            if best is None or score < best[0]:
                best = (score, cand, v)
    return None if best is None else (best[1], best[2])


def _is_plate(name: str, quantity: str) -> bool:
    return re.fullmatch(rf"plate\d+_{quantity}_[xyz]", name) is not None


def _mass(meta: dict) -> tuple[float, str]:
    m = meta.get("mass")
    if m is None:
        return _ASSUMED_MASS, f" (no mass in the sidecar: {_ASSUMED_MASS:g} kg assumed)"
    return float(m), ""


def _plausibility(name, kind, v, raw, t, units, meta, where) -> None:
    """Per-column checks that the values fit the units they are labelled with (SI `v`, file `raw`)."""
    unit = units.get(kind)
    fv = _finite(v)
    if fv.size < 2:
        return
    if kind == "position" and _is_plate(name, "cop"):
        span = float(np.max(fv) - np.min(fv))
        if span > _MAX_COP_SPAN:
            smaller = {"m": "'mm' or 'cm'", "cm": "'mm'"}.get(unit)
            fix = (f'set "units": {{"position": {smaller}}} in the sidecar'
                   if smaller else "check the data")
            raise UnitsError(
                f"{where}: column {name!r} (centre of pressure, labelled {unit!r}) spans "
                f"{span:.4g} m, more than a force plate ({_MAX_COP_SPAN:g} m); the values look "
                f"like smaller units: {fix}"
            )
    elif kind == "position":
        span = float(np.max(fv) - np.min(fv))
        steps = np.abs(np.diff(v)) / np.diff(t)
        steps = _finite(steps)
        speed = float(np.median(steps)) if steps.size else 0.0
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
        peak = float(np.max(np.abs(fv)))
        if peak > _MAX_ANGLE:
            fix = ('set "units": {"angle": "deg"} in the sidecar' if unit == "rad"
                   else "check the data")
            raise UnitsError(
                f"{where}: column {name!r} (angle, labelled {unit!r}) reaches |value| = "
                f"{peak:.4g} rad > 2*pi; the values look like degrees: {fix} "
                "(if the angle is unwrapped over several turns, wrap it to (-pi, pi])"
            )
        limit = {"_steer": _MIN_STEER_DEG, "_lean": _MIN_LEAN_DEG}.get(name[name.rfind("_"):])
        fraw = _finite(raw)
        if unit == "deg" and limit is not None and np.ptp(fraw) > 0:
            peak_deg = float(np.max(np.abs(fraw)))
            if peak_deg < limit:
                raise UnitsError(
                    f"{where}: column {name!r} (angle, labelled 'deg') varies but never exceeds "
                    f"{peak_deg:.3g} deg (a skating {name[name.rfind('_') + 1:]} reaches more "
                    f"than {limit:g} deg); the values look like radians: set "
                    '"units": {"angle": "rad"} in the sidecar'
                )
    elif kind == "force":
        peak = float(np.max(np.abs(fv)))
        mass, assumed = _mass(meta)
        bw = peak / (mass * _G)
        if bw > _MAX_BODY_WEIGHTS:
            fix = ('the values look like newtons: set "units": {"force": "N"} in the sidecar'
                   if unit == "kN" else "check the data (and the sidecar mass)")
            raise UnitsError(
                f"{where}: column {name!r} (force, labelled {unit!r}) peaks at {peak:.4g} N = "
                f"{bw:.3g} body weights of {mass:g} kg{assumed} (limit {_MAX_BODY_WEIGHTS:g}); {fix}"
            )
        vertical = not _is_plate(name, "force") or name.endswith("_z")
        if unit == "N" and meta.get("mass") is not None and vertical:
            if 0.0 < peak < _MIN_FORCE and t[-1] - t[0] >= _LONG_TRIAL:
                raise UnitsError(
                    f"{where}: column {name!r} (force, labelled 'N') never exceeds "
                    f"{peak:.4g} N over {t[-1] - t[0]:.3g} s for an athlete of {meta['mass']:g} kg; "
                    'the values look like kilonewtons: set "units": {"force": "kN"} in the sidecar'
                )
    elif kind == "moment":
        peak = float(np.max(np.abs(fv)))
        mass, assumed = _mass(meta)
        limit = _MAX_BODY_WEIGHTS * mass * _G * _MAX_MOMENT_ARM
        if peak > limit:
            fix = ('the values look like N mm: set "units": {"moment": "N mm"} in the sidecar'
                   if unit != "N mm" else "check the data")
            raise UnitsError(
                f"{where}: column {name!r} (moment, labelled {unit!r}) peaks at {peak:.4g} N m, "
                f"more than {_MAX_BODY_WEIGHTS:g} body weights of {mass:g} kg{assumed} at "
                f"{_MAX_MOMENT_ARM:g} m ({limit:.4g} N m); {fix}"
            )


def _path(signals: dict, t: np.ndarray):
    """(point, speed, heading) of the athlete's path over short windows, or None.

    speed : ndarray, m/s, forward (x) displacement over ~_SPEED_WINDOW divided by its
    duration: averaging over a window keeps marker noise from inflating a slow speed, and
    the lateral sway of a skater (or of a slide board) is not forward motion.
    heading : ndarray, rad, direction of the horizontal displacement from +x, where the
    point moves faster than 0.5 m/s horizontally.
    """
    for p in _PATH_POINTS:
        if f"{p}_x" in signals:
            break
    else:
        return None
    x = signals[f"{p}_x"]
    y = signals.get(f"{p}_y", np.zeros_like(x))
    dt = float(np.median(np.diff(t)))
    k = max(1, int(round(_SPEED_WINDOW / dt)))
    if len(t) <= k:
        k = len(t) - 1
    dx, dy, dtk = x[k:] - x[:-k], y[k:] - y[:-k], t[k:] - t[:-k]
    speed = np.abs(dx) / dtk
    moving = np.hypot(dx, dy) / dtk > 0.5  # m/s: where the heading means something
    heading = np.arctan2(dy, dx)
    ok = np.isfinite(speed) & np.isfinite(heading)
    if not ok.any():
        return None
    return p, speed[ok], heading[ok & moving]


def _trial_plausibility(signals: dict, raw: dict, t: np.ndarray, units: dict, meta: dict,
                        where: str) -> None:
    """Checks across columns: forward speed for the discipline, steer on a straight path, segment lengths."""
    unit = units["position"]
    path = _path(signals, t)
    rng, source = _speed_range(meta, where)
    if path is not None and rng is not None:
        point, speed, _ = path
        s = float(np.median(speed))
        lo, hi = rng
        if not lo <= s <= hi:
            better = _better_unit("position", unit, s, lo, hi)
            if better:
                fix = (f"in {better[0]!r} it would be {better[1]:.3g} m/s: set "
                       f'"units": {{"position": "{better[0]}"}} in the sidecar')
            else:
                still = " (the trial looks stationary)" if s < 0.2 * lo else ""
                fix = f"no accepted position unit brings it into range{still}: check the data and 'discipline'"
            raise UnitsError(
                f"{where}: median forward speed of {point!r} is {s:.3g} m/s with positions "
                f"labelled {unit!r}, outside the range of the {source}; {fix}; for a treadmill or "
                'unusual trial set "speed_range": [LOW, HIGH] (m/s) or null in the sidecar'
            )
    if path is not None and units["angle"] == "rad":
        point, _, heading = path
        # Steer is measured from +x; a blade is never more than ~1 rad off the direction of travel.
        travel = float(np.max(np.abs(heading))) if heading.size else 0.0
        for name, v in signals.items():
            if not name.endswith("_steer"):
                continue
            fv = _finite(v)
            peak = float(np.max(np.abs(fv))) if fv.size else 0.0
            if peak - travel > _MAX_STEER:
                raise UnitsError(
                    f"{where}: column {name!r} (steer, labelled 'rad') reaches |value| = {peak:.3g} "
                    f"rad while the path of {point!r} heads at most {travel:.2g} rad from +x; a blade "
                    f"more than {_MAX_STEER:g} rad off the direction of travel is implausible: the "
                    'values look like degrees: set "units": {"angle": "deg"} in the sidecar'
                )
    lengths = []
    names = []
    for a, b in _SEGMENTS:
        for pa, pb in ((f"{s}_{a}", f"{s}_{b}") for s in "lr"):
            for qa, qb in ((pa, pb), (pa[2:] + "_" + pa[0], pb[2:] + "_" + pb[0])):
                cols = [f"{q}_{c}" for q in (qa, qb) for c in "xyz"]
                if all(c in signals for c in cols):
                    d = np.sqrt(sum((signals[f"{qa}_{c}"] - signals[f"{qb}_{c}"]) ** 2 for c in "xyz"))
                    d = _finite(d)
                    if d.size:
                        lengths.append(float(np.median(d)))
                        names.append(f"{qa}-{qb}")
    if lengths:
        med = float(np.median(lengths))
        lo, hi = _SEGMENT_RANGE
        if not lo <= med <= hi:
            better = _better_unit("position", unit, med, lo, hi)
            fix = (f"in {better[0]!r} it would be {better[1]:.3g} m: set "
                   f'"units": {{"position": "{better[0]}"}} in the sidecar' if better
                   else "no accepted position unit brings it into range: check the marker names and data")
            raise UnitsError(
                f"{where}: the median length of the limb segments between markers "
                f"({', '.join(names[:4])}{', ...' if len(names) > 4 else ''}) is {med:.3g} m with "
                f"positions labelled {unit!r}, outside {lo:g}-{hi:g} m; {fix}"
            )


# ---------------------------------------------------------------------- public
def read_trial(path: str | os.PathLike, *, fill_gaps: float | None = None,
               max_jitter: float = 0.01) -> Trial:
    """Read a native trial (``NAME.csv`` + optional ``NAME.json``), validated, in SI.

    The CSV may be UTF-8 (with or without BOM), UTF-16 or cp1252/Latin-1 text,
    comma-, semicolon- or tab-delimited (detected from the header line; an
    Excel ``sep=;`` first line is honoured), with decimal commas when the
    delimiter is ``;`` or tab. Empty cells and ``NaN`` are kept as gaps (NaN);
    ``inf`` is refused.

    Parameters
    ----------
    path : path-like
        The CSV file (``NAME.csv``); ``NAME`` or ``NAME.json`` are accepted too.
    fill_gaps : float, optional
        Longest interior gap, in seconds, to fill by linear interpolation
        (:meth:`Trial.fill_gaps`). A gap's length is the time between the valid
        samples on either side of it; longer gaps and gaps at the start or end
        stay NaN.
    max_jitter : float, default 0.01
        Largest allowed relative deviation of any time step from the median step.

    Returns
    -------
    Trial
        ``name`` is the file stem, ``source`` the CSV path. ``metadata`` holds the
        sidecar keys, with ``units`` set to SI, ``conversions`` (list of str, one per
        converted quantity kind), ``source_encoding``, ``source_delimiter``
        (``"comma"``, ``"semicolon"``, ``"tab"``), ``source_decimal`` (``"."`` or
        ``","``), ``sidecar_encoding`` (with a sidecar), ``gaps`` (the gaps left,
        rows of :func:`skatesim.gaps.point_gap_table`), ``gap_filling`` (only if
        something was filled) and ``warnings`` (list of str; only if any).

    Raises
    ------
    TrialFormatError
        Missing/empty/binary/malformed file, bad header, non-numeric or infinite
        cell, bad time column, invalid sidecar (message names file, column and line).
    UnitsError
        Unknown unit in the sidecar, or values implausible for their units (the
        message names the sidecar setting that fixes it).
    ParameterError
        Invalid `fill_gaps` or `max_jitter`.
    """
    if fill_gaps is not None and not (isinstance(fill_gaps, (int, float)) and math.isfinite(fill_gaps)
                                      and fill_gaps > 0):
        raise ParameterError(f"fill_gaps must be a positive number of seconds, got {fill_gaps!r}")
    if not (math.isfinite(max_jitter) and max_jitter >= 0):
        raise ParameterError(f"max_jitter must be a non-negative fraction, got {max_jitter!r}")
    csv_path, json_path = _resolve(path)
    where = str(csv_path)
    if not csv_path.is_file():
        what = "is a folder, not a trial file" if csv_path.is_dir() else "trial file not found"
        raise TrialFormatError(
            f"{where}: {what}; give the path of an existing NAME.csv "
            "(its metadata is read from NAME.json beside it)"
        )
    meta, units, warnings = _read_sidecar(json_path, csv_path)
    header, data, lines, fmt = _read_table(csv_path)

    t = data[:, 0] * UNIT_FACTORS["time"][units["time"]]
    check_time_base(t, lines, where=where, max_jitter=max_jitter, time_unit=units["time"],
                    sample_rate=meta.get("sample_rate"))
    for j, name in enumerate(header[1:], start=1):
        inf = np.flatnonzero(np.isinf(data[:, j]))
        if inf.size:
            raise TrialFormatError(
                f"{where}: column {name!r}: infinite value at {_lines(lines, inf)}; leave the cell "
                "empty (or write NaN) for a missing value, which is read as a gap"
            )

    conversions: list[str] = []
    for kind, unit in units.items():
        factor = UNIT_FACTORS[kind][unit]
        if factor != 1.0 and (kind == "time" or any(column_kind(c) == kind for c in header)):
            conversions.append(f"{kind}: {unit} -> {_ALL_SI[kind]} (x {factor:.10g})")

    signals: dict[str, np.ndarray] = {}
    raw: dict[str, np.ndarray] = {}
    unknown = []
    for j, name in enumerate(header[1:], start=1):
        kind = column_kind(name)
        v = data[:, j]
        raw[name] = v
        if kind == "flag":
            wrong = np.flatnonzero(np.isfinite(v) & (v != 0) & (v != 1))
            if wrong.size:
                raise TrialFormatError(
                    f"{where}: column {name!r} is a contact flag and must be 0 or 1, "
                    f"found {float(v[wrong[0]])!r} at {_lines(lines, wrong)}; write 1 for "
                    "contact, 0 for no contact"
                )
        elif kind in UNIT_FACTORS:
            v = v * UNIT_FACTORS[kind][units[kind]]
            _plausibility(name, kind, v, raw[name], t, units, meta, where)
        else:
            unknown.append(name)
        signals[name] = v
    _trial_plausibility(signals, raw, t, units, meta, where)
    if unknown:
        warnings.append(
            f"column(s) {', '.join(unknown)} have no recognised name suffix "
            "(_x/_y/_z, _steer/_lean/_angle, _normal/_lateral/_force, plate{k}_force/_cop/_moment, "
            "_contact); read as-is without unit conversion"
        )
    if fmt["delimiter"] != "comma" or fmt["decimal"] == ",":
        commas = " with decimal commas" if fmt["decimal"] == "," else ""
        warnings.append(f"{fmt['delimiter']}-delimited file{commas}: read as such")
    if fmt["encoding"] not in ("utf-8", "utf-8-sig"):
        warnings.append(f"{csv_path.name} is {fmt['encoding']} text, not UTF-8: read as such")

    meta = dict(meta)
    meta["units"] = dict(SI_UNITS)
    if any(column_kind(c) == "moment" for c in header):
        meta["units"]["moment"] = _ALL_SI["moment"]
    meta["conversions"] = conversions
    meta["source_encoding"] = fmt["encoding"]
    meta["source_delimiter"] = fmt["delimiter"]
    meta["source_decimal"] = fmt["decimal"]
    meta.pop("gaps", None)
    meta.pop("warnings", None)
    trial = Trial(t, signals, metadata=meta, name=csv_path.stem, source=where)
    if fill_gaps is not None:
        trial = trial.fill_gaps(fill_gaps)
    gaps = point_gap_table(trial.time, trial.signals)
    extra: dict[str, Any] = {"gaps": gaps}
    if gaps:
        holed = list(dict.fromkeys(g["signal"] for g in gaps))
        more = f", ... ({len(holed)} in total)" if len(holed) > _FEW else ""
        filled = f" after filling gaps up to {fill_gaps:g} s" if fill_gaps is not None else ""
        warnings.append(
            f"{len(gaps)} gap(s) kept as missing values (NaN){filled} in {', '.join(holed[:_FEW])}{more} "
            "(metadata 'gaps'); a model refuses gaps in the signals it needs: fill short ones "
            "with fill_gaps=SECONDS or analyse a window without them"
        )
    if warnings:
        extra["warnings"] = warnings
    return trial.with_metadata(**extra)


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
    if any(column_kind(c) == "moment" for c in trial.columns):
        meta["units"]["moment"] = _ALL_SI["moment"]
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
