"""Reader of C3D motion-capture files (via ezc3d): markers, analog channels, events.

:func:`read_c3d` reads a C3D file with `ezc3d <https://github.com/pyomeca/ezc3d>`_
(``pip install ezc3d``; imported only when a C3D file is read) and returns

- a :class:`~skatesim.trial.Trial` of the 3-D points, three columns per point,
  ``{landmark}_x``, ``{landmark}_y``, ``{landmark}_z``, in **metres**;
- the analog channels as a :class:`pandas.DataFrame` at their own rate (with
  a ``time`` column, s), or ``None`` if the file has none;
- an ``info`` dict (rates, frames, units, labels, events, invalid points;
  :func:`skatesim.io.mocap.format_info` prints it).

What is converted and how (see ``docs/mocap.md``):

Points
    ``POINT:UNITS`` (``mm``, ``cm``, ``m``; case-insensitive) -> m. ezc3d
    already multiplies integer files by ``POINT:SCALE`` and returns NaN for
    points whose residual word is negative (invalid / occluded); skatesim
    counts those per point (``info["invalid_points"]``), interpolates
    interior gaps up to ``fill_gaps`` seconds and drops points that still have
    gaps (listed in ``info["dropped_points"]`` and the trial's warnings), or
    raises with ``on_gaps="error"``.
Analog channels
    ezc3d 1.7 returns ``(raw - ANALOG:OFFSET) * ANALOG:SCALE * ANALOG:GEN_SCALE``
    for each channel (checked against the raw words of the c3d.org sample in
    ``tests/test_mocap_c3d.py``); skatesim applies nothing more except the unit
    conversion of force and moment channels to SI (``N``/``nt`` -> N,
    ``kN`` -> N, ``Nmm``/``ntmm`` -> N m, x 0.001); other units (``V``,
    ``d.u.``) are kept as they are. The analog rate must be an integer
    multiple of the point rate (C3D stores whole analog sub-frames per frame).
Events
    The ``EVENT`` group (``CONTEXTS``, ``LABELS``, ``DESCRIPTIONS``, ``TIMES``
    = minutes and seconds), or, without it, the up to 18 events of the C3D
    header. Times are seconds on the file's clock, the same clock as the
    trial's ``time``.
Time
    ``time[i] = (first_frame + i) / point_rate`` with ``first_frame`` the
    0-based number of the first stored frame (the header's 1-based value
    minus 1), so the time base and the event times agree.
Frame
    ``frame="file"`` (default) keeps the lab's axes as stored (C3D has no
    standard; ``POINT:X_SCREEN``/``Y_SCREEN`` are reported). ``"project"``
    states that the file already is x forward, y left, z up; ``"opensim"`` /
    ``"y-up"`` converts x forward, y up, z right; ``"paper"`` converts Zhu et al.'s
    x left, y up, z forward; or give the axes explicitly as ``"x=+y,y=-x,z=+z"``
    (project axis = signed file axis; must be a rotation).

Errors name the file and say what to do: a missing ezc3d, a file ezc3d
refuses (e.g. SGI/MIPS processor format), no ``POINT`` group, an unknown
``POINT:UNITS``, point and analog rates that do not fit together.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from skatesim.errors import ParameterError, SkatesimError, TrialFormatError, UnitsError
from skatesim.io.mapping import apply_mapping, read_mapping
from skatesim.io.native import PROJECT_FRAME, SI_UNITS
from skatesim.io.mapping import normalise_marker_name
from skatesim.io.trc import TRC_UNITS
from skatesim.trial import Trial

__all__ = [
    "read_c3d", "frame_matrix", "MissingDependencyError", "ANALOG_UNITS", "EZC3D_REQUIREMENT",
]

#: The pip requirement of the C3D reader.
EZC3D_REQUIREMENT = "ezc3d>=1.7,<1.8"

#: Analog units converted to SI: lower-case unit -> (SI unit, factor).
ANALOG_UNITS: dict[str, tuple[str, float]] = {
    "n": ("N", 1.0), "nt": ("N", 1.0), "newton": ("N", 1.0), "newtons": ("N", 1.0),
    "kn": ("N", 1000.0),
    "nmm": ("N m", 0.001), "ntmm": ("N m", 0.001), "n.mm": ("N m", 0.001),
    "n*mm": ("N m", 0.001), "n mm": ("N m", 0.001),
    "nm": ("N m", 1.0), "n.m": ("N m", 1.0), "n*m": ("N m", 1.0), "n m": ("N m", 1.0),
    "ntm": ("N m", 1.0),
}

_RATE_TOL = 0.01
_FEW = 5

_NAMED_FRAMES = {
    # name: (description of the file's axes, project axis <- (file axis, sign))
    "project": (PROJECT_FRAME, ((0, 1.0), (1, 1.0), (2, 1.0))),
    "opensim": ("x forward, y up, z right (OpenSim)", ((0, 1.0), (2, -1.0), (1, 1.0))),
    "paper": ("x lateral (left), y up, z forward (Zhu et al.)", ((2, 1.0), (0, 1.0), (1, 1.0))),
}
_FRAME_ALIASES = {"y-up": "opensim", "y_up": "opensim"}


class MissingDependencyError(SkatesimError):
    """An optional dependency (ezc3d for C3D files) is not installed."""


def _import_ezc3d(where: str):
    try:
        import ezc3d  # noqa: PLC0415 - optional dependency, imported lazily
    except ImportError:
        raise MissingDependencyError(
            f"{where}: reading C3D files needs the ezc3d package, which is not installed; "
            f'install it with: pip install "{EZC3D_REQUIREMENT}"'
        ) from None
    return ezc3d


# ------------------------------------------------------------------- frames
def frame_matrix(frame: str) -> tuple[np.ndarray, str, str]:
    """Matrix taking file coordinates to project coordinates.

    Parameters
    ----------
    frame : str
        ``"file"`` (keep the file's axes), ``"project"``, ``"opensim"``
        (alias ``"y-up"``), ``"paper"``, or an explicit axis assignment
        ``"x=+y,y=-x,z=+z"`` (also ``"+y,-x,+z"``): each project axis is the
        signed file axis named.

    Returns
    -------
    (ndarray shape (3, 3), str, str)
        ``P`` with ``r_project = P @ r_file`` (a signed permutation, det +1);
        the key (``"file"``, ``"project"``, ... or ``"custom"``); a
        description of the conversion for ``metadata["conversions"]``
        (empty if none).

    Raises
    ------
    ParameterError
        Unknown name, malformed assignment, or one that is a reflection.
    """
    key = str(frame).strip().lower()
    key = _FRAME_ALIASES.get(key, key)
    if key == "file":
        return np.eye(3), "file", ""
    if key in _NAMED_FRAMES:
        desc, perm = _NAMED_FRAMES[key]
        P = np.zeros((3, 3))
        for i, (src, sign) in enumerate(perm):
            P[i, src] = sign
        conv = "" if key == "project" else f"frame: {desc} -> {PROJECT_FRAME}"
        return P, key, conv
    parts = [p.strip() for p in key.replace(" ", "").split(",")]
    P = np.zeros((3, 3))
    ok = len(parts) == 3
    terms = []
    if ok:
        for i, part in enumerate(parts):
            m = re.fullmatch(r"(?:([xyz])=)?([+-]?)([xyz])", part)
            if not m or (m.group(1) and m.group(1) != "xyz"[i]):
                ok = False
                break
            P[i, "xyz".index(m.group(3))] = -1.0 if m.group(2) == "-" else 1.0
            terms.append(f"{'xyz'[i]} = {'-' if m.group(2) == '-' else ''}{m.group(3)}_file")
    if not ok or not np.allclose(np.abs(P).sum(axis=0), 1.0):
        raise ParameterError(
            f"unknown frame {frame!r}; choose 'file' (keep the file's axes), 'project' "
            "(x forward, y left, z up), 'opensim'/'y-up' (x forward, y up, z right), 'paper' "
            "(x left, y up, z forward) or give the axes as 'x=+y,y=-x,z=+z' (each project axis "
            "is a signed file axis)"
        )
    if np.linalg.det(P) < 0:
        raise ParameterError(
            f"frame {frame!r} is a reflection (determinant -1), not a rotation; flip the sign "
            "of one axis so that the result is right-handed"
        )
    return P, "custom", f"frame: file axes -> {PROJECT_FRAME}: {', '.join(terms)}"


# ------------------------------------------------------------------ helpers
def _value(group: Mapping, name: str, default=None):
    p = group.get(name)
    if not isinstance(p, Mapping) or "value" not in p:
        return default
    return p["value"]


def _scalar(group, name, default=None):
    v = _value(group, name)
    if v is None:
        return default
    arr = np.asarray(v).ravel()
    if arr.size == 0:
        return default
    try:
        return float(arr[0])
    except (TypeError, ValueError):
        return default


def _strings(group, name) -> list[str]:
    """LABELS plus LABELS2, LABELS3, ... (C3D splits more than 255 labels)."""
    out: list[str] = []
    k = 1
    while True:
        key = name if k == 1 else f"{name}{k}"
        v = _value(group, key)
        if v is None:
            break
        out.extend(str(s) for s in (v if isinstance(v, (list, tuple)) else list(np.ravel(v))))
        k += 1
    return out


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))


def _unique_names(names: list[str]) -> list[str]:
    seen: dict[str, int] = {}
    out = []
    for n in names:
        if n in seen:
            seen[n] += 1
            n = f"{n}_{seen[n]}"
        seen.setdefault(n, 1)
        out.append(n)
    return out


def _describe_ezc3d_failure(where: str, exc: Exception, version: str) -> str:
    msg = str(exc).strip() or type(exc).__name__
    if "MIPS" in msg or "processor type" in msg.lower():
        return (
            f"{where}: cannot read this C3D file: it is stored in the SGI/MIPS (big-endian) "
            f"processor format, which ezc3d {version} does not support (ezc3d says: {msg!r}); "
            "re-export it from the capture software (or convert it with another C3D tool) as "
            "a PC (Intel) or DEC C3D file"
        )
    return (
        f"{where}: ezc3d {version} could not read the file ({type(exc).__name__}: {msg}); "
        "check that it is a complete C3D file"
    )


def _events(c3d: Mapping, params: Mapping) -> list[dict[str, Any]]:
    ev = params.get("EVENT")
    events: list[dict[str, Any]] = []
    if isinstance(ev, Mapping) and (_scalar(ev, "USED", 0) or 0) > 0:
        n = int(_scalar(ev, "USED", 0))
        labels = _strings(ev, "LABELS")
        contexts = _strings(ev, "CONTEXTS")
        descr = _strings(ev, "DESCRIPTIONS")
        times = np.asarray(_value(ev, "TIMES", []), dtype=float)
        if times.ndim == 2 and times.shape[0] == 2:
            secs = 60.0 * times[0] + times[1]
        else:
            secs = times.ravel()
        for i in range(min(n, secs.size)):
            events.append({
                "context": contexts[i].strip() if i < len(contexts) else "",
                "label": labels[i].strip() if i < len(labels) else "",
                "time": float(secs[i]),
                "description": descr[i].strip() if i < len(descr) else "",
            })
        return events
    head = c3d.get("header", {}).get("events", {}) if isinstance(c3d.get("header"), Mapping) else {}
    labels = list(head.get("events_label", ()))
    times = list(head.get("events_time", ()))
    for lab, t in zip(labels, times):
        if str(lab).strip():
            events.append({"context": "", "label": str(lab).strip(), "time": float(t),
                           "description": "from the C3D header"})
    return events


# -------------------------------------------------------------------- reader
def read_c3d(path: str | os.PathLike, *, mapping: Mapping[str, str] | str | os.PathLike | None = None,
             frame: str = "file", units: str | None = None, fill_gaps: float | None = None,
             on_gaps: str = "drop", name: str | None = None):
    """Read a C3D file: points (m), analog channels (own rate) and events.

    Parameters
    ----------
    path : path-like
        The ``.c3d`` file (Intel/PC or DEC processor format; ezc3d 1.7 refuses
        SGI/MIPS files).
    mapping : mapping of str to str, or path-like, optional
        Marker label -> landmark name, or the path of a mapping file
        (:func:`skatesim.io.mapping.read_mapping`). Unlisted markers get their
        label in snake_case (:func:`~skatesim.io.mapping.normalise_marker_name`).
    frame : str, default "file"
        Axes of the file; see :func:`frame_matrix`. ``"file"`` keeps them.
    units : {"mm", "cm", "m"}, optional
        Override ``POINT:UNITS`` (for files whose units parameter is missing
        or wrong).
    fill_gaps : float, optional
        Longest interior gap of a point, s (time between the valid frames on
        either side), to fill by linear interpolation.
    on_gaps : {"drop", "error"}, default "drop"
        What to do with a point that still has invalid frames: leave it out
        of the trial (listed in ``info["dropped_points"]`` and the warnings)
        or raise.
    name : str, optional
        Trial name; default the file stem.

    Returns
    -------
    trial : Trial
        Columns ``{landmark}_x/_y/_z`` (m) in file order; ``time`` (s) on the
        file's clock. ``metadata``: ``sample_rate`` (Hz), ``frame``,
        ``source_frame``, ``units`` (SI), ``conversions``, ``markers`` (label
        -> landmark), ``events``, ``c3d`` (file details), ``gap_filling`` and
        ``warnings`` if any.
    analog : pandas.DataFrame or None
        Shape (N * ratio, 1 + C): ``time`` (s) and one column per analog
        channel (label in snake_case), scale/offset applied, forces in N and
        moments in N m; ``None`` if the file has no analog channels.
    info : dict
        Summary: ``path``, ``format`` (``"c3d"``), ``point_rate``, ``n_frames``,
        ``first_frame``, ``time_start``, ``duration``, ``point_units``,
        ``point_labels``, ``landmarks``, ``analog_rate``, ``analog_labels``,
        ``analog_units``, ``n_analog_samples``, ``events``, ``invalid_points``
        (label -> invalid frames), ``dropped_points``, ``frame``,
        ``conversions``, ``warnings``.

    Raises
    ------
    MissingDependencyError
        ezc3d is not installed.
    TrialFormatError
        File missing or refused by ezc3d (e.g. SGI format), no ``POINT``
        group, fewer than 2 frames, point and analog rates that do not fit,
        a point with gaps under ``on_gaps="error"``, or no usable point left.
    UnitsError
        ``POINT:UNITS`` is not a length unit skatesim knows.
    ParameterError
        Bad `frame`, `fill_gaps`, `on_gaps`, `units`, or a mapping naming
        markers the file does not have.
    """
    path = Path(path)
    where = str(path)
    if on_gaps not in ("drop", "error"):
        raise ParameterError(f"on_gaps must be 'drop' or 'error', got {on_gaps!r}")
    if fill_gaps is not None and not (isinstance(fill_gaps, (int, float))
                                      and math.isfinite(fill_gaps) and fill_gaps > 0):
        raise ParameterError(f"fill_gaps must be a positive number of seconds, got {fill_gaps!r}")
    P, frame_key, frame_conv = frame_matrix(frame)
    if mapping is not None and not isinstance(mapping, Mapping):
        mapping = read_mapping(mapping)
    if not path.is_file():
        raise TrialFormatError(f"{where}: C3D file not found; give the path of an existing .c3d file")
    ezc3d = _import_ezc3d(where)
    version = getattr(ezc3d, "__version__", "1.7")
    try:
        c3d = ezc3d.c3d(str(path))
    except Exception as exc:  # ezc3d raises RuntimeError/IOError with a plain message
        raise TrialFormatError(_describe_ezc3d_failure(where, exc, version)) from None
    return _from_ezc3d(c3d, path, mapping=mapping, P=P, frame_key=frame_key,
                       frame_conv=frame_conv, units=units, fill_gaps=fill_gaps,
                       on_gaps=on_gaps, name=name)


def _from_ezc3d(c3d, path: Path, *, mapping, P, frame_key, frame_conv, units, fill_gaps,
                on_gaps, name):
    where = str(path)
    params = c3d.get("parameters", {}) if isinstance(c3d, Mapping) else {}
    header = c3d.get("header", {}) if isinstance(c3d, Mapping) else {}
    point = params.get("POINT")
    data = c3d.get("data", {})
    if not isinstance(point, Mapping) or "points" not in data:
        raise TrialFormatError(
            f"{where}: the C3D file has no POINT group (no 3-D marker data); skatesim needs "
            "marker trajectories: export the trial with its markers"
        )
    pts = np.asarray(data["points"], dtype=float)
    if pts.ndim != 3 or pts.shape[0] < 3:
        raise TrialFormatError(f"{where}: unexpected POINT data shape {pts.shape} from ezc3d")
    n_points, n_frames = int(pts.shape[1]), int(pts.shape[2])
    if n_points == 0:
        raise TrialFormatError(
            f"{where}: POINT:USED is 0, the file holds no 3-D points; skatesim needs marker "
            "trajectories"
        )
    if n_frames < 2:
        raise TrialFormatError(f"{where}: {n_frames} frame(s); a trial needs at least 2")
    warnings: list[str] = []

    # ---- rates
    hp = header.get("points", {}) if isinstance(header, Mapping) else {}
    rate_param = _scalar(point, "RATE")
    rate_head = float(hp.get("frame_rate", 0.0) or 0.0)
    rate = rate_param if rate_param and rate_param > 0 else rate_head
    if not rate or rate <= 0 or not math.isfinite(rate):
        raise TrialFormatError(
            f"{where}: no valid point rate (POINT:RATE = {rate_param!r}, header "
            f"{rate_head!r}); the file cannot be timed"
        )
    if rate_head > 0 and abs(rate_head - rate) > _RATE_TOL * rate:
        raise TrialFormatError(
            f"{where}: mismatched rates: POINT:RATE is {rate:g} Hz but the C3D header says "
            f"{rate_head:g} Hz; the file is inconsistent, re-export it"
        )
    first_frame = int(hp.get("first_frame", 0) or 0)
    t = (first_frame + np.arange(n_frames)) / rate

    # ---- units
    unit_text = units
    if unit_text is None:
        u = _strings(point, "UNITS")
        unit_text = u[0] if u else ""
        source = "POINT:UNITS"
    else:
        source = "units="
    factor = TRC_UNITS.get(str(unit_text).strip().lower())
    if factor is None:
        if units is not None:
            raise ParameterError(f"units must be 'mm', 'cm' or 'm', got {units!r}")
        raise UnitsError(
            f"{where}: {source} is {unit_text!r}, not a length unit skatesim knows (accepted: "
            "mm, cm, m); if you know the unit, read with units='mm' (CLI: correct the file)"
        )
    unit_canon = {1.0: "m", 0.01: "cm", 0.001: "mm"}[factor]

    # ---- labels and landmarks
    labels = _strings(point, "LABELS")[:n_points]
    labels += [f"point_{i + 1}" for i in range(len(labels), n_points)]
    landmarks = apply_mapping(labels, mapping, where=where)

    # ---- coordinates (F, M, 3), m, project/file frame
    xyz = np.moveaxis(pts[:3], 0, -1).transpose(1, 0, 2) * factor  # (F, M, 3)
    xyz = xyz @ P.T
    conversions = []
    if factor != 1.0:
        conversions.append(f"position: {unit_canon} -> m (x {factor:.10g})")
    if frame_conv:
        conversions.append(frame_conv)

    # ---- invalid points, gap filling
    bad = ~np.isfinite(xyz).all(axis=2)  # (F, M)
    invalid = {labels[m].strip(): int(bad[:, m].sum()) for m in range(n_points) if bad[:, m].any()}
    filled, dropped = [], {}
    keep = []
    for m in range(n_points):
        if not bad[:, m].any():
            keep.append(m)
            continue
        runs = _runs(bad[:, m])
        fillable = []
        reason = None
        for a, b in runs:
            if a == 0 or b == n_frames:
                reason = f"invalid at the {'start' if a == 0 else 'end'} ({t[a]:.6g}-{t[b - 1]:.6g} s)"
                break
            length = t[b] - t[a - 1]
            if fill_gaps is None or length > fill_gaps * (1 + 1e-9):
                reason = (f"gap of {length:.6g} s at {t[a]:.6g}-{t[b - 1]:.6g} s"
                          + ("" if fill_gaps is None else f" > fill_gaps={fill_gaps:g} s"))
                break
            fillable.append((a, b))
        if reason is not None:
            if on_gaps == "error":
                raise TrialFormatError(
                    f"{where}: point {labels[m].strip()!r} has {int(bad[:, m].sum())} invalid "
                    f"frame(s) of {n_frames} ({reason}); read with fill_gaps=SECONDS to "
                    "interpolate interior gaps, or on_gaps='drop' to leave the point out"
                )
            dropped[labels[m].strip()] = f"{int(bad[:, m].sum())} invalid frame(s) of {n_frames}: {reason}"
            continue
        good = ~bad[:, m]
        for k in range(3):
            v = xyz[:, m, k]
            v[~good] = np.interp(t[~good], t[good], v[good])
        for a, b in fillable:
            filled.append({"column": landmarks[m], "t_start": float(t[a]),
                           "t_end": float(t[b - 1]), "samples": int(b - a)})
        keep.append(m)
    if dropped:
        shown = "; ".join(f"{k} ({v})" for k, v in list(dropped.items())[:_FEW])
        more = f"; ... ({len(dropped)} in total)" if len(dropped) > _FEW else ""
        warnings.append(
            f"{len(dropped)} point(s) left out because of invalid (residual < 0) frames: "
            f"{shown}{more}; read with fill_gaps=SECONDS to interpolate interior gaps"
        )
    if not keep:
        raise TrialFormatError(
            f"{where}: every point has invalid frames ({len(dropped)} points); nothing usable "
            "is left: read with fill_gaps=SECONDS to interpolate interior gaps"
        )

    # ---- analog channels
    analog_df, analog_info = _analog(c3d, params, where, rate, n_frames, first_frame, warnings)

    # ---- events, frame description
    events = _events(c3d, params)
    xs, ys = _strings(point, "X_SCREEN"), _strings(point, "Y_SCREEN")
    screen = f"POINT:X_SCREEN {xs[0] if xs else '?'}, Y_SCREEN {ys[0] if ys else '?'}"
    if frame_key == "file":
        frame_text = f"file axes, not converted ({screen})"
        source_frame = frame_text
    else:
        frame_text = PROJECT_FRAME
        source_frame = (_NAMED_FRAMES[frame_key][0] if frame_key in _NAMED_FRAMES
                        else "custom axes") + f" ({screen})"

    signals = {}
    for m in keep:
        for k, ax in enumerate("xyz"):
            signals[f"{landmarks[m]}_{ax}"] = xyz[:, m, k]
    manu = params.get("MANUFACTURER", {})
    c3d_meta = {
        "first_frame": first_frame,
        "point_rate": rate,
        "point_units": unit_canon,
        "point_scale": _scalar(point, "SCALE"),
        "screen": screen,
        "manufacturer": " ".join(_strings(manu, "COMPANY") + _strings(manu, "SOFTWARE")).strip()
        if isinstance(manu, Mapping) else "",
        "analog": {k: v for k, v in analog_info.items() if k != "labels"},
    }
    meta: dict[str, Any] = {
        "sample_rate": rate,
        "source_frame": source_frame,
        "units": dict(SI_UNITS),
        "conversions": conversions,
        "markers": {labels[m].strip(): landmarks[m] for m in keep},
        "events": events,
        "c3d": c3d_meta,
    }
    if frame_key == "file":
        meta["frame_note"] = (
            "axes as stored in the C3D file, not converted to the project frame "
            f"({screen}); read with frame=... to convert"
        )
    else:
        meta["frame"] = PROJECT_FRAME
    if filled:
        meta["gap_filling"] = filled
    if dropped:
        meta["dropped_points"] = dropped
    if warnings:
        meta["warnings"] = list(warnings)
    trial = Trial(t, signals, metadata=meta, name=name or path.stem, source=where)

    info = {
        "path": where,
        "format": "c3d",
        "point_rate": rate,
        "n_frames": n_frames,
        "first_frame": first_frame,
        "time_start": float(t[0]),
        "duration": float(t[-1] - t[0]),
        "point_units": unit_canon,
        "n_points": n_points,
        "point_labels": [lab.strip() for lab in labels],
        "landmarks": landmarks,
        "analog_rate": analog_info.get("rate"),
        "analog_labels": analog_info.get("labels", []),
        "analog_units": analog_info.get("units", []),
        "n_analog_samples": analog_info.get("n_samples", 0),
        "events": events,
        "invalid_points": invalid,
        "dropped_points": dropped,
        "frame": frame_text,
        "conversions": conversions + analog_info.get("conversions", []),
        "warnings": warnings,
        "manufacturer": c3d_meta["manufacturer"],
    }
    return trial, analog_df, info


def _analog(c3d, params, where, rate, n_frames, first_frame, warnings):
    """Analog DataFrame (or None) and a summary dict."""
    import pandas as pd

    ana = params.get("ANALOG")
    arr = np.asarray(c3d.get("data", {}).get("analogs", np.zeros((1, 0, 0))), dtype=float)
    if not isinstance(ana, Mapping) or arr.ndim != 3 or arr.shape[1] == 0 or arr.shape[2] == 0:
        return None, {}
    n_ch, n_s = int(arr.shape[1]), int(arr.shape[2])
    head = c3d.get("header", {}).get("analogs", {})
    a_rate = _scalar(ana, "RATE") or float(head.get("frame_rate", 0.0) or 0.0)
    if not a_rate or a_rate <= 0:
        raise TrialFormatError(
            f"{where}: the file has {n_ch} analog channel(s) but no valid ANALOG:RATE "
            f"({a_rate!r}); the analog data cannot be timed"
        )
    ratio = a_rate / rate
    if abs(ratio - round(ratio)) > 1e-6 * max(ratio, 1.0) or round(ratio) < 1:
        raise TrialFormatError(
            f"{where}: mismatched rates: ANALOG:RATE {a_rate:g} Hz is not a whole multiple of "
            f"POINT:RATE {rate:g} Hz (ratio {ratio:.6g}); C3D stores whole analog sub-frames "
            "per point frame, so the file is inconsistent: re-export it"
        )
    ratio = int(round(ratio))
    if n_s != n_frames * ratio:
        raise TrialFormatError(
            f"{where}: mismatched rates: {n_s} analog samples for {n_frames} point frames at "
            f"{ratio} analog samples per frame ({a_rate:g} Hz / {rate:g} Hz), expected "
            f"{n_frames * ratio}; the file is inconsistent: re-export it"
        )
    labels = _strings(ana, "LABELS")[:n_ch]
    labels += [f"analog_{i + 1}" for i in range(len(labels), n_ch)]
    units = _strings(ana, "UNITS")[:n_ch]
    units += [""] * (n_ch - len(units))
    names = _unique_names([normalise_marker_name(lab) or f"analog_{i + 1}"
                           for i, lab in enumerate(labels)])
    t = first_frame / rate + np.arange(n_s) / a_rate
    cols = {"time": t}
    out_units, conv = [], {}
    for i in range(n_ch):
        u = units[i].strip()
        si, f = ANALOG_UNITS.get(u.lower(), (u, 1.0))
        cols[names[i]] = arr[0, i] * f
        out_units.append(si)
        if f != 1.0 or si != u:
            conv.setdefault(f"analog: {u} -> {si} (x {f:g})", []).append(names[i])
    n_bad = int((~np.isfinite(arr)).sum())
    if n_bad:
        warnings.append(f"{n_bad} non-finite analog value(s)")
    df = pd.DataFrame(cols)
    info = {
        "rate": a_rate,
        "samples_per_frame": ratio,
        "n_samples": n_s,
        "labels": [lab.strip() for lab in labels],
        "columns": names,
        "units": out_units,
        "conversions": [f"{k} for {len(v)} channel(s)" for k, v in conv.items()],
        "scale_offset": "(raw - ANALOG:OFFSET) * ANALOG:SCALE * ANALOG:GEN_SCALE, applied by ezc3d",
    }
    return df, info
