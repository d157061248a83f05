"""Measured binding forces for ``ski-leg-inverse``: reading, unit checks, time alignment.

A binding-force measurement (a force binding, an instrumented plate under
the boot) is usually recorded by its own system: its own file layout, its
own clock, often milliseconds and kilonewtons. This module turns such a file
into the trial columns :data:`~skatesim.ski.inverse.MEASURED_FORCE_COLUMNS`
(N, on the trial's clock) and lines it up in time with the model:

1. :func:`read_measured` reads the file with skatesim's text reading
   (encoding, delimiter and decimal comma detected,
   :mod:`skatesim.io.textfile`).
2. :func:`with_measured_forces` finds the time column (:data:`TIME_NAMES`)
   and the force columns (:data:`FORCE_ALIASES`), detects milliseconds and
   kilonewtons (:func:`time_unit`, :func:`force_unit`), checks the overlap
   with the trial and interpolates onto the trial's time base. Every
   conversion is recorded in ``metadata["measured_forces"]`` and said in one
   warning line; every failure is one line naming the file and the fix.
3. :func:`align_measured` (after simulating: the model's resultant is the
   only signal of the trial with the measured curve's shape) finds the clock
   offset that maximises the Pearson correlation of the measured and the
   simulated resultant, to a fraction of a sample, and shifts the measured
   series; :func:`compare_forces` is the model's comparison with that
   alignment (offset and correlations in every row of the summary's
   ``measured_forces``).

Why align at all, and what it costs: the measured file's clock is another
system's clock, and a constant offset between clocks is the rule, not the
exception. But the offset that best lines up the curves also absorbs any
*timing* error of the model: an offset of a few samples may be the model's
error, not the clock's. The offset is therefore reported, with the
correlation before and after (``pearson_r_unaligned``); ``align=False``
keeps the file's clock.

The forward model ``ski-leg-forward`` (Bruzzo et al. 2013) is refused
(:func:`check_model`): it predicts a representative stride from force
profiles, not the recorded one, so a point-by-point comparison with a
recorded force is meaningless.
"""

from __future__ import annotations

import os
import re

import numpy as np
import pandas as pd

from ..errors import ParameterError, SkatesimError, warn
from ..signals.align import parabolic_peak

__all__ = ["TIME_NAMES", "FORCE_ALIASES", "read_measured", "with_measured_forces", "time_unit", "force_unit",
           "align_measured", "compare_forces", "check_model", "MAX_KN_PEAK", "MS_SPAN_RATIO"]

#: Accepted names of the time column (after lower-casing and removing a unit in brackets); ``time_ms`` is ms.
TIME_NAMES = ("time", "t", "time_s", "time_ms", "t_s", "t_ms")

#: Result column -> accepted column names of a measured-force file (lower case, a unit suffix such as
#: ``_N``, ``_kN``, ``[kN]`` or ``(N)`` removed first). ``binding_force_*`` (the trial columns) and
#: the result names ``force_*`` are the canonical ones; the others are common lab spellings.
FORCE_ALIASES = {
    "force_resultant": ("force_resultant", "binding_force_resultant", "resultant", "f_resultant", "fres",
                        "f_res", "ftot", "f_tot", "f_total", "force_total", "total_force", "force_magnitude",
                        "f_mag"),
    "force_propulsive": ("force_propulsive", "binding_force_propulsive", "propulsive", "f_propulsive", "fx",
                         "f_x", "force_x", "binding_force_x"),
    "force_lateral": ("force_lateral", "binding_force_lateral", "lateral", "f_lateral", "fy", "f_y", "force_y",
                      "binding_force_y"),
    "force_vertical": ("force_vertical", "binding_force_vertical", "vertical", "f_vertical", "fz", "f_z",
                       "force_z", "binding_force_z"),
}

#: A peak |force| below this (in the file's numbers) with a body weight of >= 100 N means kilonewtons.
MAX_KN_PEAK = 5.0

#: Measured time span / trial span in [1/MS_SPAN_RATIO[1]..] ~ 1000: the file's time is in milliseconds.
MS_SPAN_RATIO = (200.0, 5000.0)

_UNIT = re.compile(r"^(?P<name>.*?)\s*(?:[\[(]\s*(?P<br>[a-zA-Z]+)\s*[\])]|_(?P<suf>kn|n|ms|s))?\s*$",
                   re.IGNORECASE)


def _split_unit(column: str) -> tuple[str, str | None]:
    """``("force_resultant", "kn")`` from ``"Force_Resultant [kN]"`` / ``"force_resultant_kN"``."""
    text = str(column).strip()
    m = _UNIT.match(text)
    name, unit = m.group("name"), (m.group("br") or m.group("suf"))
    name = re.sub(r"[\s\-]+", "_", name.strip().lower())
    if name in ("time", "t") and unit is None:
        return name, None
    # "time_s" / "time_ms" / "t_ms" keep their unit; a bare "n"/"s" is a name, not a unit
    if not name:
        return text.lower(), None
    return name, unit.lower() if unit else None


def _accepted_list() -> str:
    return "; ".join(f"{k}: {', '.join(v[2:6])}..." if len(v) > 6 else f"{k}: {', '.join(v[2:])}"
                     for k, v in FORCE_ALIASES.items())


def read_measured(path) -> tuple[pd.DataFrame, dict]:
    """Read a measured-force text table (CSV, semicolon or tab, any common encoding, decimal comma).

    Parameters
    ----------
    path : path-like

    Returns
    -------
    table : pandas.DataFrame
        The cells as read (strings stripped; numeric conversion and checks in
        :func:`with_measured_forces`).
    info : dict
        ``encoding``, ``delimiter``, ``decimal``.

    Raises
    ------
    ParameterError
        Missing, unreadable, binary file, or a header only.
    """
    from ..io.textfile import DELIMITER_NAMES, decimal_comma_cells, read_text, sniff_delimiter, split_rows

    where = f"measured-force file {os.fspath(path)}"
    if os.path.isdir(path):
        raise ParameterError(f"{where}: is a folder; give the measured-force file itself")
    if not os.path.isfile(path):
        raise ParameterError(f"{where}: not found; check the path given to --measured")
    text, enc = read_text(path, error=ParameterError, what="a measured-force table (CSV)")
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if not lines:
        raise ParameterError(f"{where}: empty; give a table with a time column and force columns")
    delim = sniff_delimiter(lines[0])
    rows = list(split_rows(text, delim, where, error=ParameterError))
    header = [c.strip().strip('"') for c in rows[0][1]]
    data = [r for _, r in rows[1:]]
    if not data:
        raise ParameterError(f"{where}: a header and no data rows")
    comma = decimal_comma_cells(rows[1:], delim, where, error=ParameterError)
    width = len(header)
    for (number, r) in rows[1:]:
        if len(r) != width:
            raise ParameterError(f"{where}: line {number} has {len(r)} cells, the header {width}; "
                                 f"fix that row (delimiter: {DELIMITER_NAMES.get(delim, delim)})")
    cells = [[c.strip().replace(",", ".") if comma else c.strip() for c in r] for r in data]
    table = pd.DataFrame(cells, columns=header)
    return table, {"encoding": enc, "delimiter": DELIMITER_NAMES.get(delim, delim),
                   "decimal": "comma" if comma else "point"}


def time_unit(span: float, trial_span: float, header_unit: str | None, where: str, column: str) -> float:
    """Factor to seconds of a measured time column (1 or 1e-3), from its header or its span.

    Milliseconds when the header says so (``time_ms``, ``time [ms]``), or when
    a header without a unit spans ~1000 times the trial (between
    :data:`MS_SPAN_RATIO` times). A header that says seconds with such a span
    is refused (one of the two is wrong).
    """
    ratio = span / trial_span if trial_span > 0 else 1.0
    looks_ms = MS_SPAN_RATIO[0] <= ratio <= MS_SPAN_RATIO[1]
    if header_unit == "ms":
        return 1e-3
    if header_unit == "s":
        if looks_ms:
            raise ParameterError(f"{where}: column {column!r} says seconds but spans {span:g}, {ratio:.0f} times "
                                 f"the trial's {trial_span:g} s; if it is in ms, name it 'time_ms'")
        return 1.0
    return 1e-3 if looks_ms else 1.0


def force_unit(peak: float, weight: float, header_units: set, where: str) -> float:
    """Factor to newtons of the measured forces (1 or 1000), from the headers or the peak value.

    Kilonewtons when a header says ``kN``, or when no header gives a unit and
    the largest |force| is below :data:`MAX_KN_PEAK` while the body weight is
    at least 100 N (a leg's binding force is of the order of the body weight).
    """
    if len(header_units) > 1:
        raise ParameterError(f"{where}: force columns in different units ({', '.join(sorted(header_units))}); "
                             "give all of them in N or all in kN")
    unit = next(iter(header_units), None)
    small = weight >= 100.0 and peak < MAX_KN_PEAK
    if unit == "kn":
        return 1000.0
    if unit == "n":
        if small:
            raise ParameterError(f"{where}: the forces say N but peak at {peak:g} for a body weight of "
                                 f"{weight:.0f} N; if they are in kN, name the columns e.g. 'force_resultant_kN'")
        return 1.0
    return 1000.0 if small else 1.0


def with_measured_forces(trial, measured, *, weight: float | None = None, where: str | None = None):
    """The trial with measured binding forces added, interpolated on its time base.

    Parameters
    ----------
    trial : Trial
    measured : pandas.DataFrame or path-like
        A table (or text file: :func:`read_measured`) with a time column
        (:data:`TIME_NAMES`; s, or ms: detected) and any of the force
        columns of :data:`FORCE_ALIASES` (N, or kN: detected), in the sign
        convention of the results (the force of the ski on the leg: vertical
        positive while the leg presses down).
    weight : float, optional
        Body weight, N, for the kN check (default ``trial.metadata["mass"]``
        times 9.81, else 785 N, the paper's skier).
    where : str, optional
        The file, for messages (default: the path, or "measured forces").

    Returns
    -------
    Trial
        With the ``binding_force_*`` columns (N, linear interpolation). Where
        the measurement does not cover the trial the columns hold 0 and the
        0/1 column ``binding_force_flag`` marks the covered samples; the
        comparison uses only those. ``metadata["measured_forces"]`` says where
        they came from and which conversions were made.

    Raises
    ------
    ParameterError
        Unreadable file, no time or known force column, duplicated columns,
        non-numeric or non-finite values, times not increasing, mixed or
        contradictory units, or no time overlap with the trial (both spans
        named).
    """
    from .inverse import FORCE_COLUMNS, MEASURED_FLAG

    read_info = {}
    if isinstance(measured, (str, os.PathLike)):
        where = where or f"measured-force file {os.fspath(measured)}"
        measured, read_info = read_measured(measured)
    elif isinstance(measured, tuple) and len(measured) == 2:   # what read_measured returns
        measured, read_info = measured
    where = where or "measured forces"
    if not isinstance(measured, pd.DataFrame):
        raise ParameterError(f"measured forces must be a DataFrame or a CSV path, got {type(measured).__name__}")
    cols = [str(c).strip() for c in measured.columns]
    measured = measured.set_axis(cols, axis=1)
    alias = {a: k for k, names in FORCE_ALIASES.items() for a in names}
    time_col, time_hdr_unit, found, units, unknown = None, None, {}, {}, []
    for c in cols:
        name, unit = _split_unit(c)
        full = f"{name}_{unit}" if unit else name
        if full in TIME_NAMES or name in ("time", "t"):
            if time_col is not None:
                raise ParameterError(f"{where}: two time columns, {time_col!r} and {c!r}; keep one")
            time_col = c
            time_hdr_unit = unit if unit else ("ms" if full.endswith("_ms") else "s" if full.endswith("_s") else None)
            continue
        target = alias.get(name)
        if target is None and unit is not None:
            target = alias.get(full)   # e.g. "f_res" is not split, "force_n" -> "force" + n
        if target is None:
            unknown.append(c)
            continue
        target = f"binding_{target}"
        if target in found:
            raise ParameterError(f"{where}: columns {found[target]!r} and {c!r} are both the measured {target}")
        found[target] = c
        if unit in ("n", "kn"):
            units[c] = unit
    if time_col is None:
        raise ParameterError(f"{where}: no 'time' column (accepted names: {', '.join(TIME_NAMES)}); "
                             f"columns are {cols}")
    if not found:
        raise ParameterError(f"{where}: none of the force columns are known ({', '.join(cols)}); name them "
                             f"{', '.join(FORCE_COLUMNS)} (N) or an alias - {_accepted_list()}")

    def numeric(c):
        v = pd.to_numeric(measured[c], errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            raise ParameterError(f"{where}: column {c!r} has {bad.size} empty, non-numeric or non-finite value(s) "
                                 f"(first at data row {int(bad[0]) + 1}); remove or fill those rows")
        return v

    tm = numeric(time_col)
    if tm.size < 2 or np.any(np.diff(tm) <= 0):
        raise ParameterError(f"{where}: {time_col!r} must have at least 2 strictly increasing values "
                             "(sort the rows by time, remove repeated times)")
    t = np.asarray(trial.time, dtype=float)
    conversions = []
    k_t = time_unit(float(tm[-1] - tm[0]), float(t[-1] - t[0]), time_hdr_unit, where, time_col)
    if k_t != 1.0:
        why = "its header says ms" if time_hdr_unit == "ms" else \
            f"it spans {tm[-1] - tm[0]:g}, ~1000 times the trial's {t[-1] - t[0]:g} s"
        conversions.append(f"time {time_col!r} in ms ({why}): divided by 1000")
        tm = tm * k_t
    values = {target: numeric(c) for target, c in found.items()}
    if weight is None:
        mass = trial.metadata.get("mass")
        weight = float(mass) * 9.81 if isinstance(mass, (int, float)) and mass > 0 else 785.0
    peak = max(float(np.max(np.abs(v))) for v in values.values())
    k_f = force_unit(peak, float(weight), set(units.values()), where)
    if k_f != 1.0:
        why = "the headers say kN" if units else \
            f"the largest |force| is {peak:g}, for a body weight of {weight:.0f} N"
        conversions.append(f"forces in kN ({why}): multiplied by 1000")
        values = {k: v * k_f for k, v in values.items()}
    tol = 1e-9 * max(1.0, float(np.max(np.abs(t))))
    covered = (t >= tm[0] - tol) & (t <= tm[-1] + tol)
    if not covered.any():
        raise ParameterError(f"{where}: its time {tm[0]:g}-{tm[-1]:g} s does not overlap trial {trial.name!r} "
                             f"({t[0]:g}-{t[-1]:g} s); subtract the clock offset from its time column so the "
                             "two overlap (the alignment then finds the rest)")
    new = {target: np.where(covered, np.interp(t, tm, v), 0.0) for target, v in values.items()}
    if not covered.all() or MEASURED_FLAG in trial:
        new[MEASURED_FLAG] = covered.astype(float)
    if unknown:
        conversions.append(f"ignored column(s) {', '.join(repr(c) for c in unknown)}: not a known name")
    info = {"source": where, "time_span": [float(tm[0]), float(tm[-1])], "columns": dict(found),
            "time_column": time_col, "samples_covered": int(covered.sum()), "samples": int(t.size),
            "interpolation": "linear onto the trial's time base", "conversions": conversions, **read_info}
    for line in conversions:
        warn(f"{where}: {line}")
    return trial.with_signals(**new).with_metadata(measured_forces=info)


def _measured_forces(trial) -> dict:
    """``InverseInputs.measured`` from the trial's ``binding_force_*`` columns (see :class:`InverseInputs`)."""
    from .inverse import MEASURED_FLAG, MEASURED_FORCE_COLUMNS

    have = [c for c in MEASURED_FORCE_COLUMNS if c in trial]
    if not have:
        return {}
    out = {"time": np.asarray(trial.time, dtype=float)}
    for c in have:
        out[c] = np.asarray(trial[c], dtype=float)
    comps = [f"binding_force_{k}" for k in ("propulsive", "lateral", "vertical")]
    if "binding_force_resultant" not in out and all(c in out for c in comps):
        out["binding_force_resultant"] = np.linalg.norm(np.column_stack([out[c] for c in comps]), axis=1)
        out["_resultant_note"] = "binding_force_resultant: magnitude of the measured components"
    out["valid"] = (np.asarray(trial[MEASURED_FLAG]) > 0.5) if MEASURED_FLAG in trial \
        else np.ones(trial.n_samples, dtype=bool)
    return out


# --------------------------------------------------------------------------- alignment
def _pearson(x, y) -> float:
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3:
        return float("nan")
    a, b = x[ok] - x[ok].mean(), y[ok] - y[ok].mean()
    den = np.sqrt((a @ a) * (b @ b))
    return float(a @ b / den) if den > 0 else float("nan")


def align_measured(t_model, model, t_meas, meas, *, max_lag: float | None = None,
                   min_overlap: float = 0.6) -> dict:
    """Clock offset ``d`` that best lines up a measured curve with the model's: ``t_model = t_meas + d``.

    The Pearson correlation of ``meas`` against the model interpolated at
    ``t_meas + d`` (over the samples inside the model's window) is scanned
    over ``d`` in steps of the finer of the two sample intervals; the peak is
    refined by a parabola through the best three points. An offset below a
    quarter of the measured sample interval is reported as 0 (below what the
    samples resolve).

    Parameters
    ----------
    t_model, model : array_like, shape (M,)
        Model times (s, increasing) and the model's resultant (N).
    t_meas, meas : array_like, shape (N,)
        Measured times (s, increasing, the valid samples only) and resultant (N).
    max_lag : float, optional
        Largest |d| searched, s (default a quarter of the model's window).
    min_overlap : float, default 0.6
        Least overlap for an offset to be tried, as a fraction of the shorter span.

    Returns
    -------
    dict
        ``offset_s`` (d), ``pearson_r`` (at d), ``pearson_r_unaligned`` (at
        0), ``sample_interval_s`` (measured), ``search_s`` ([lo, hi]),
        ``at_search_edge`` (bool: then d is not applied, ``applied``
        False), ``applied``.
    """
    tq, q = np.asarray(t_model, float), np.asarray(model, float)
    tm, y = np.asarray(t_meas, float), np.asarray(meas, float)
    span_q, span_m = tq[-1] - tq[0], tm[-1] - tm[0]
    dt_m = float(np.median(np.diff(tm))) if tm.size > 1 else span_q
    dt = min(dt_m, float(np.median(np.diff(tq))))
    ml = 0.25 * span_q if max_lag is None else float(max_lag)
    need = min_overlap * min(span_q, span_m)
    lo = max(-ml, tq[0] - tm[-1] + need)
    hi = min(ml, tq[-1] - tm[0] - need)

    def r_at(d):
        return _pearson(np.interp(tm + d, tq, q, left=np.nan, right=np.nan), y)

    r0 = r_at(0.0)
    info = {"offset_s": 0.0, "pearson_r": r0, "pearson_r_unaligned": r0, "sample_interval_s": dt_m,
            "search_s": [float(lo), float(hi)], "at_search_edge": False, "applied": False}
    if hi < lo:
        info["note"] = "no offset gives enough overlap; the file's clock is kept"
        return info
    lags = np.unique(np.concatenate([np.arange(0.0, lo - 0.5 * dt, -dt)[::-1], np.arange(0.0, hi + 0.5 * dt, dt)]))
    lags = lags[(lags >= lo - 1e-12) & (lags <= hi + 1e-12)]
    r = np.array([r_at(d) for d in lags])
    if not np.isfinite(r).any():
        info["note"] = "no offset gives a correlation; the file's clock is kept"
        return info
    j = int(np.nanargmax(r))
    d, peak = parabolic_peak(lags, r, j)
    if d != float(lags[j]):
        peak = r_at(d)  # the correlation at the refined offset itself, not the parabola's vertex
    edge = bool(j == 0 or j == len(lags) - 1)
    if abs(d) < 0.25 * dt_m:
        d, peak = 0.0, r0
    info.update(offset_s=d, pearson_r=peak, at_search_edge=edge, applied=not edge)
    if edge:
        info.update(offset_s=0.0, pearson_r=r0,
                    note=f"best offset {d:+.4f} s is at the edge of the search ({lo:+.3f}..{hi:+.3f} s); "
                         "the file's clock is kept")
    return info


def compare_forces(result, inputs, *, align: bool = True):
    """Pearson r and Bland-Altman of the model's forces against the measured binding forces, aligned in time.

    Drop-in for :func:`skatesim.ski.inverse.compare_forces` with the clock
    alignment of :func:`align_measured` first (``align``; on the resultant, else
    the vertical force, else the one measured component):
    ``inputs.measured["time"]`` is shifted in place by the offset (so the
    tables and figures made after the comparison show the aligned curve) and
    ``inputs.measured["alignment"]`` records it. Every row of
    ``details["measured_forces"]`` carries ``time_offset_s`` and
    ``pearson_r_unaligned``; ``details["alignment"]`` the whole record.
    """
    from ..models.base import Comparison
    from .agreement import agreement
    from .inverse import MEASURED_FORCE_COLUMNS

    m = inputs.measured
    if not m:
        return Comparison.empty("the trial has no measured binding forces ("
                                + ", ".join(MEASURED_FORCE_COLUMNS) + ", N); add them with "
                                "skatesim.ski.inverse.with_measured_forces or the CLI's --measured")
    t_res = np.asarray(result.t, dtype=float)
    table = result.data
    ali = m.get("alignment")
    # the resultant carries the curve's shape best; without it the vertical (about the body weight), then any
    on = next((c for c in ("binding_force_resultant", "binding_force_vertical", *MEASURED_FORCE_COLUMNS) if c in m),
              None)
    if align and ali is None and on is not None:
        ok = m["valid"]
        ali = align_measured(t_res, table[on[len("binding_"):]].to_numpy(), m["time"][ok], m[on][ok])
        ali["signal"] = on[len("binding_"):]
        m["time_file_clock"] = m["time"]
        m["time"] = m["time"] + ali["offset_s"]
        m["alignment"] = ali
    tm = m["time"]
    inside = m["valid"] & (tm >= t_res[0]) & (tm <= t_res[-1])
    rows = {}
    for c in MEASURED_FORCE_COLUMNS:
        if c not in m or inside.sum() < 3:
            continue
        name = c[len("binding_"):]
        model = np.interp(tm[inside], t_res, table[name].to_numpy())
        rows[name] = {"unit": "N", "measured_column": c, **agreement(tm[inside], model, m[c][inside])}
        if ali is not None:
            tf = m["time_file_clock"]
            ins0 = m["valid"] & (tf >= t_res[0]) & (tf <= t_res[-1])
            r0 = _pearson(np.interp(tf[ins0], t_res, table[name].to_numpy()), m[c][ins0]) \
                if ins0.sum() >= 3 else float("nan")
            rows[name].update(time_offset_s=ali["offset_s"], pearson_r_unaligned=r0)
    if not rows:
        return Comparison.empty("fewer than 3 measured binding-force samples inside the simulated window")
    if ali is not None:
        if ali["applied"] and ali["offset_s"] != 0.0:
            warn(f"measured binding forces shifted by {ali['offset_s']:+.4f} s to line up with the model's "
                 f"{ali['signal'].replace('force_', '')} force (Pearson r {ali['pearson_r_unaligned']:.3f} on the "
                 f"file's clock, {ali['pearson_r']:.3f} aligned); the offset also absorbs any timing error of "
                 "the model")
        elif ali.get("note"):
            warn(f"measured binding forces not aligned: {ali['note']}")
    df = pd.DataFrame.from_dict(rows, orient="index")
    df.index.name = "variable"
    r = rows.get("force_resultant", {}).get("pearson_r")
    return Comparison(table=df, objective=r, objective_name="Pearson r of the resultant force, model vs measured "
                      "(Bruzzo et al. (Sports Engineering) eq. 23)" if r is not None else "",
                      details={"measured_forces": rows, "pairs": "measured samples, model interpolated on them",
                               "resultant": inputs.notes.get("measured_resultant"), "alignment": ali})


# --------------------------------------------------------------------------- models
def check_model(models) -> None:
    """Refuse ``--measured`` for every model but ``ski-leg-inverse`` (one line each, with what to do)."""
    for name in models:
        if name == "ski-leg-forward":
            raise SkatesimError(
                "--measured does not apply to ski-leg-forward: the forward model predicts a representative "
                "stride from force profiles, not the recorded one, so a point-by-point comparison with the "
                "recorded binding force is meaningless; compare its travel velocity with the trial's measured "
                "COM velocity instead, or run --model ski-leg-inverse on the recorded segment angles with "
                "--measured")
        if name != "ski-leg-inverse":
            raise SkatesimError(f"--measured (binding forces) applies to --model ski-leg-inverse only, not {name!r}; "
                                "remove --measured or choose ski-leg-inverse")
