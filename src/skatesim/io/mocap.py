"""Motion-capture files: one summary (``skatesim info``) and one converter (``skatesim convert``).

Supported inputs, chosen by suffix (see ``docs/mocap.md``):

``.c3d``
    :func:`skatesim.io.c3d.read_c3d` (ezc3d): points, analog channels, events.
``.trc``
    :func:`skatesim.io.trc.read_trc`: marker table (tab- or comma-separated).
``.mot`` / ``.sto``
    OpenSim motion / storage file, :func:`read_mot`: header up to
    ``endheader``, then a table whose first column is ``time``
    (generalised coordinates, in degrees when ``inDegrees=yes``). Summarised
    only: it holds joint coordinates, not points, so it is not converted.
``.csv``
    A native skatesim trial, :func:`skatesim.io.read_trial`.

:func:`file_info` returns a dict, :func:`format_info` a short text;
:func:`convert` writes ``NAME.csv`` + ``NAME.json`` (native format, points in
metres as ``{label}_x/_y/_z`` with the label in snake_case) and, when the file
has analog channels, ``NAME.analog.csv`` (``time`` plus one column per
channel, at the analog rate), all or nothing.
"""

from __future__ import annotations

import csv
import io as _io
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from skatesim.errors import ParameterError, TrialFormatError
from skatesim.io.atomic import atomic_output_dir
from skatesim.io.mapping import read_mapping
from skatesim.gaps import describe_filled, format_gap_table, point_gap_table
from skatesim.io.native import read_trial, write_trial
from skatesim.io.recording import Recording
from skatesim.io.trc import read_trc

__all__ = ["file_info", "format_info", "convert", "read_mot", "read_any", "SUFFIXES"]

#: Suffixes :func:`file_info` understands.
SUFFIXES = (".c3d", ".trc", ".mot", ".sto", ".csv")

_FEW_LABELS = 12


def _mapping(mapping):
    if mapping is None or isinstance(mapping, Mapping):
        return mapping
    return read_mapping(mapping)


def _suffix(path: Path) -> str:
    suf = path.suffix.lower()
    if suf not in SUFFIXES:
        raise TrialFormatError(
            f"{path}: unsupported file type {path.suffix or '(no suffix)'!r}; skatesim reads "
            f"{', '.join(SUFFIXES)} (C3D, TRC, OpenSim motion, native trial CSV)"
        )
    if not path.is_file():
        raise TrialFormatError(f"{path}: file not found")
    return suf


# ----------------------------------------------------------------------- MOT
from skatesim.io.opensim import read_mot  # noqa: E402  (kept here: part of this module's API)


def _is_grf(path: Path) -> bool:
    from skatesim.io.opensim import is_grf_file

    return is_grf_file(path)


#: ``--frame auto``: the vertical axis each format's files usually have (TRC from OpenSim, Pose2Sim and
#: OpenCap: y up; C3D from most motion-capture systems: z up); ``auto-y-up`` / ``auto-z-up`` say it.
_AUTO_UP = {".trc": "y", ".c3d": "z", ".csv": "z"}


def _auto_up(frame: str | None, suf: str) -> str | None:
    if frame is None or not str(frame).lower().startswith("auto"):
        return None
    f = str(frame).lower()
    if f == "auto":
        return _AUTO_UP.get(suf, "z")
    if f in ("auto-y-up", "auto-z-up"):
        return f[5]
    raise ParameterError(f"frame {frame!r}: the automatic frames are auto (y up for TRC, z up for C3D), "
                         "auto-y-up and auto-z-up")


def rotate_points(trial, P, note: str):
    """Apply ``r_new = P @ r`` to every ``{p}_x/_y/_z`` triple of `trial`; record `note` as its frame."""
    P = np.asarray(P, float)
    new = {}
    for stem in _points_of(trial.columns):
        xyz = np.stack([trial[f"{stem}_{a}"] for a in "xyz"])
        for a, row in zip("xyz", P @ xyz):
            new[f"{stem}_{a}"] = row
    meta = {"frame": "x forward, y left, z up", "frame_note": note}
    return trial.with_signals(**new).with_metadata(**meta)


def _check_length_unit(rec: Recording, where: str) -> None:
    """Refuse points whose spread says the file's length unit is wrong (mm data labelled m)."""
    from skatesim.errors import UnitsError
    from skatesim.io.axes import detect_length_unit

    pts = rec.points
    stems = _points_of(pts.columns) if pts is not None else []
    if len(stems) < 3:
        return
    arr = np.stack([np.stack([pts[f"{s}_{a}"] for a in "xyz"], axis=1) for s in stems], axis=1)
    try:
        unit, reason = detect_length_unit(arr)
    except ParameterError:
        return
    if unit != "m":
        stated = rec.info.get("point_units") or "m"
        raise UnitsError(
            f"{where}: the markers, read as {stated!r} and converted to metres, spread like a body "
            f"measured in {unit} ({reason}); the file's length unit is wrong: for a C3D correct POINT:UNITS "
            "(or convert with --units mm), for a TRC the Units field of its header")


def read_any(path: str | os.PathLike, *, mapping=None, frame: str | None = None,
             fill_gaps: float | None = None, preset: str | None = None,
             units: str | None = None) -> Recording:
    """Read any supported file into a :class:`~skatesim.io.recording.Recording`.

    Parameters
    ----------
    path : path-like
        ``.c3d``, ``.trc``, an OpenSim ground-reaction ``.mot``/``.sto``, or a
        native ``.csv``.
    mapping : mapping or path-like, optional
        Marker -> landmark names (or a mapping file); C3D and TRC only.
    frame : str, optional
        Axes of the file. Default: not rotated (C3D ``"file"``, TRC
        ``"project"``). C3D accepts every :func:`skatesim.io.c3d.frame_matrix`
        value, TRC ``"paper"``, ``"opensim"``/``"y-up"``, ``"project"``.
    fill_gaps : float, optional
        Longest interior gap to interpolate, s (:meth:`Trial.fill_gaps`);
        longer gaps stay NaN.
    preset : str, optional
        A keypoint format (:data:`skatesim.io.presets.PRESET_NAMES`, e.g.
        ``HALPE_26``, ``BLAZEPOSE``) or ``"auto"``: its names are mapped onto
        the landmarks of ``point-mass-grf`` and the missing ones (blade points)
        built as documented proxies (``docs/markerless_presets.md``).
    units : {"mm", "cm", "m"}, optional
        C3D only: overrides a missing or wrong ``POINT:UNITS``.

    Frames ``"auto"``, ``"auto-y-up"``, ``"auto-z-up"`` rotate the points so
    that the direction of travel is +x and up is +z
    (:func:`skatesim.io.axes.forward_direction`), with a warning when the
    direction had to be guessed. The points' spread is checked against the
    length unit (:func:`skatesim.io.axes.detect_length_unit`).

    Returns
    -------
    Recording
        ``points`` (m, NaN where a marker was not valid), ``forces`` (plate
        signals at their own rate), ``analog`` (C3D) and ``info`` (the
        :func:`file_info` dict, with ``gaps``: one row per gap of each point).

    Raises
    ------
    TrialFormatError
        Unsupported suffix, missing file, a joint-coordinate ``.mot`` (not
        points or forces), or any error of the format's reader.
    """
    path = Path(path)
    suf = _suffix(path)
    up = _auto_up(frame, suf)
    if up is not None:
        frame = "file" if suf == ".c3d" else "project"
    mapping = _mapping(mapping)
    if preset is not None:
        mapping = _preset_mapping(path, suf, preset, mapping, frame, units)
    if units is not None and suf != ".c3d":
        raise ParameterError(f"{path}: --units applies to C3D files (POINT:UNITS); a TRC states its unit in "
                             "its header, a native trial in its sidecar")
    if suf == ".c3d":
        from skatesim.io.c3d import read_c3d

        rec = read_c3d(path, mapping=mapping, frame=frame or "file", units=units)
    elif suf == ".trc":
        tr_frame = "project" if frame in (None, "file") else frame
        trial = read_trc(path, mapping=mapping, frame=tr_frame)
        rec = Recording(points=trial, info=_trc_info(path, trial))
    elif suf == ".csv":
        if mapping:
            raise ParameterError(f"{path}: a mapping applies to C3D and TRC marker names, "
                                 "not to a native trial")
        if frame not in (None, "file", "project"):
            raise ParameterError(f"{path}: native trials are always in the project frame; "
                                 f"frame={frame!r} cannot be applied")
        trial = read_trial(path)
        rec = Recording(points=trial, info=_native_info(path, trial))
    elif _is_grf(path):
        from skatesim.io.opensim import read_opensim_forces

        rec = read_opensim_forces(path, frame=frame or "opensim")
    else:
        raise TrialFormatError(
            f"{path}: this OpenSim motion file holds generalised (joint) coordinates, not marker "
            "points or ground reaction forces, so it cannot be converted to a trial; use "
            "`skatesim info` to inspect it"
        )
    if rec.points is not None:
        _check_length_unit(rec, str(path))
    if preset is not None and rec.points is not None:
        from skatesim.io.presets import complete_keypoints, resolve_preset

        name = resolve_preset(preset, rec.info.get("point_labels") or [])
        rec = _replace_points(rec, complete_keypoints(rec.points.with_metadata(keypoint_preset=name), name))
    if up is not None and rec.points is not None:
        from skatesim.errors import warn
        from skatesim.io.axes import forward_direction

        P, note = forward_direction(rec.points, up)
        rec = _replace_points(rec, rotate_points(rec.points, P, note))
        rec.info["frame"] = f"project (automatic: {note.splitlines()[0]})"
        for line in note.splitlines():
            if line.startswith("warning:"):
                rec.info.setdefault("warnings", []).append(line[len("warning:"):].strip())
                warn(line[len("warning:"):].strip())
    return _with_gaps(rec, fill_gaps)


def _replace_points(rec: Recording, points) -> Recording:
    info = dict(rec.info)
    info["warnings"] = list(dict.fromkeys([*info.get("warnings", []), *points.metadata.get("warnings", [])]))
    return Recording(points=points, forces=rec.forces, analog=rec.analog, info=info)


def _preset_mapping(path: Path, suf: str, preset: str, mapping, frame, units) -> dict:
    """The mapping of a keypoint preset onto the file's own labels (read once without a mapping)."""
    from skatesim.io.presets import preset_mapping, resolve_preset

    if mapping:
        raise ParameterError(f"{path}: give either a mapping file or a keypoint preset, not both")
    if suf not in (".trc", ".c3d"):
        raise ParameterError(f"{path}: keypoint presets apply to TRC and C3D marker names")
    if suf == ".c3d":
        from skatesim.io.c3d import read_c3d

        info = read_c3d(path, frame=frame or "file", units=units).info
        labels = info.get("unique_labels") or info.get("point_labels") or []
    else:
        labels = list(read_trc(path, frame=frame or "project").metadata.get("markers", {}))
    return preset_mapping(resolve_preset(preset, labels), labels)


def _renamed(rows) -> list[dict]:
    """Renamed duplicate labels as ``{"index", "label", "name"}`` whatever form a reader gave."""
    out = []
    for r in rows or []:
        if isinstance(r, Mapping):
            out.append({"index": r.get("index"), "label": r.get("label"), "name": r.get("name")})
        elif len(r) == 3:
            out.append({"index": r[0], "label": r[1], "name": r[2]})
        else:
            out.append({"index": None, "label": r[0], "name": r[1]})
    return out


def _with_gaps(rec: Recording, fill_gaps: float | None) -> Recording:
    """Fill the gaps asked for, and put the gap table of what is left into ``info``."""
    points, forces = rec.points, rec.forces
    info = dict(rec.info)
    if fill_gaps is not None:
        # Beside points, plate signals are not filled: their NaN (a CoP where the plate is unloaded) is
        # deliberate. A file of forces alone (a GRF .mot) is filled like any trial.
        if points is not None:
            points = points.fill_gaps(fill_gaps)
        else:
            forces = forces.fill_gaps(fill_gaps)
        main = points if points is not None else forces
        info["gap_filling"] = list(main.metadata.get("gap_filling", []))
        info["gap_fill_limit_s"] = float(fill_gaps)
    info["renamed_labels"] = _renamed(info.get("renamed_labels"))
    if forces is not None:
        plates = sorted({int(c[5:c.index("_")]) for c in forces.columns
                         if c.startswith("plate") and c[5:c.index("_")].isdigit()})
        peaks = []
        for k in plates:
            fz = forces.signals.get(f"plate{k}_force_z")
            peaks.append(float(np.nanmax(np.abs(fz))) if fz is not None and np.isfinite(fz).any() else None)
        info["forces"] = {"n_plates": len(plates), "rate": float(forces.sample_rate), "columns": forces.columns,
                          "peak_force_z": peaks}
    main = points if points is not None else forces
    info["gaps"] = point_gap_table(main.time, main.signals) if main is not None else []
    if forces is not None and points is not None:
        info["force_gaps"] = point_gap_table(forces.time, forces.signals)
    return Recording(points=points, forces=forces, analog=rec.analog, info=info)


def _points_of(columns) -> list[str]:
    cols = set(columns)
    out = []
    for c in columns:
        if c.endswith("_x") and c[:-2] + "_y" in cols and c[:-2] + "_z" in cols:
            out.append(c[:-2])
    return out


def _trc_info(path: Path, trial) -> dict:
    meta = trial.metadata
    trc = meta.get("trc", {})
    units = next((v for k, v in trc.items() if k.lower() == "units"), "")
    return {
        "path": str(path), "format": "trc", "point_rate": float(meta["sample_rate"]),
        "n_frames": trial.n_samples, "time_start": float(trial.time[0]),
        "duration": trial.duration, "point_units": str(units).strip(),
        "n_points": len(meta.get("markers", {})),
        "point_labels": list(meta.get("markers", {})),
        "landmarks": list(meta.get("markers", {}).values()),
        "analog_rate": None, "analog_labels": [], "analog_units": [], "n_analog_samples": 0,
        "events": [], "invalid_points": {},
        "frame": f"{meta.get('frame')} (file: {meta.get('source_frame')})",
        "conversions": list(meta.get("conversions", [])),
        "warnings": list(meta.get("warnings", [])),
        "time_base": meta.get("time_base"),
        "renamed_labels": list(meta.get("renamed_labels", [])),
        **{k: meta[k] for k in ("first_frame", "encoding", "delimiter") if k in meta},
    }


def _native_info(path: Path, trial) -> dict:
    meta = trial.metadata
    pts = _points_of(trial.columns)
    return {
        "path": str(path), "format": "native", "point_rate": trial.sample_rate,
        "n_frames": trial.n_samples, "time_start": float(trial.time[0]),
        "duration": trial.duration, "point_units": "m (SI after reading)",
        "n_points": len(pts), "point_labels": pts, "landmarks": pts,
        "columns": trial.columns,
        "analog_rate": None, "analog_labels": [], "analog_units": [], "n_analog_samples": 0,
        "events": list(meta.get("events", [])) if isinstance(meta.get("events"), list) else [],
        "invalid_points": {},
        "frame": meta.get("frame", "x forward, y left, z up"),
        "conversions": list(meta.get("conversions", [])),
        "warnings": list(meta.get("warnings", [])),
    }


def _mot_info(path: Path) -> dict:
    table, header = read_mot(path)
    t = table["time"].to_numpy()
    rate = header.get("sample_rate")
    warnings = list(header["warnings"])
    if rate is None:
        warnings.append("time is not evenly sampled")
    deg = str(header.get("inDegrees", "")).strip().lower()
    units = {"yes": "deg (rotational coordinates)", "no": "rad (rotational coordinates)"}.get(
        deg, "not stated (no inDegrees line)")
    return {
        "path": str(path), "format": "mot", "name": header["name"],
        "point_rate": rate, "n_frames": len(table), "time_start": float(t[0]),
        "duration": float(t[-1] - t[0]), "point_units": None,
        "coordinate_units": units, "columns": [c for c in table.columns if c != "time"],
        "n_points": 0, "point_labels": [], "landmarks": [],
        "analog_rate": None, "analog_labels": [], "analog_units": [], "n_analog_samples": 0,
        "events": [], "invalid_points": {}, "frame": None,
        "conversions": [], "warnings": warnings, "time_base": header.get("time_base"),
        "note": header.get("coordinates_note"),
        "header": {k: v for k, v in header.items() if k not in ("warnings",)},
    }


def file_info(path: str | os.PathLike, *, mapping=None, frame: str | None = None,
              preset: str | None = None, units: str | None = None) -> dict:
    """Summary of a supported file (rates, frames, units, labels, events).

    Parameters
    ----------
    path : path-like
        ``.c3d``, ``.trc``, ``.mot``/``.sto`` or native ``.csv``.
    mapping : mapping or path-like, optional
        Marker -> landmark names (C3D, TRC).
    frame : str, optional
        Axes of the file (see :func:`read_any`).

    Returns
    -------
    dict
        ``path``, ``format`` (``"c3d"``, ``"trc"``, ``"mot"``, ``"native"``),
        ``point_rate`` (Hz), ``n_frames``, ``time_start`` and ``duration`` (s),
        ``point_units`` (as stored), ``n_points``, ``point_labels``,
        ``landmarks``, ``analog_rate`` (Hz or None), ``analog_labels``,
        ``analog_units``, ``n_analog_samples``, ``events`` (list of dicts
        ``context``, ``label``, ``time``, ``description``),
        ``invalid_points`` (label -> invalid frames), ``gaps`` (rows of
        :func:`skatesim.gaps.point_gap_table`), ``renamed_labels``, ``forces``,
        ``frame``, ``conversions``, ``warnings``; ``.mot`` adds ``columns``,
        ``coordinate_units`` and ``header``.

    Raises
    ------
    TrialFormatError, UnitsError, ParameterError, MissingDependencyError
        From the format's reader (messages name the file).
    """
    path = Path(path)
    suf = _suffix(path)
    if suf in (".mot", ".sto") and not _is_grf(path):
        return _mot_info(path)
    return read_any(path, mapping=mapping, frame=frame, preset=preset, units=units).info


def _labels(labels, units=None) -> str:
    items = [f"{lab} [{u}]" if u else str(lab)
             for lab, u in zip(labels, units or [""] * len(labels))]
    text = ", ".join(items[:_FEW_LABELS])
    if len(items) > _FEW_LABELS:
        text += f", ... ({len(items)} in total)"
    return text or "(none)"


def format_info(info: Mapping) -> str:
    """Short human-readable text of a :func:`file_info` dict (several lines, no trailing newline)."""
    fmt = {"c3d": "C3D", "trc": "TRC", "mot": "OpenSim motion", "native": "native trial",
           "opensim-grf": "OpenSim ground reaction forces"}.get(
        info.get("format"), str(info.get("format")))
    out = [f"{info.get('path')} ({fmt})"]
    rate = info.get("point_rate")
    t0, dur = info.get("time_start", 0.0), info.get("duration", 0.0)
    span = f"{t0:.6g} to {t0 + dur:.6g} s"
    if info.get("format") == "opensim-grf":
        out.append(f"  forces:    {info.get('n_plates')} plate(s) at {info.get('force_rate'):.6g} Hz, "
                   f"{info.get('n_samples')} samples ({span})")
        for pl in info.get("plates", []):
            prefix = pl.get("prefix") or "(no prefix)"
            out.append(f"  plate {pl['plate']}:   OpenSim columns {prefix}ground_force_* -> "
                       f"plate{pl['plate']}_force/cop/moment_x,y,z")
        out.append(f"  frame:     {info.get('frame')}")
    elif info.get("format") == "mot":
        out.append(f"  rows:      {info['n_frames']} at {rate:.6g} Hz ({span})" if rate
                   else f"  rows:      {info['n_frames']} ({span})")
        out.append(f"  units:     {info.get('coordinate_units')}; translations in m")
        out.append(f"  columns:   {_labels(info.get('columns', []))}")
    else:
        rate_text = f"{rate:.6g} Hz" if rate else "an uneven rate"
        out.append(f"  points:    {info.get('n_points')} at {rate_text}, {info['n_frames']} "
                   f"frames ({span})")
        units = info.get("point_units")
        out.append(f"  units:     {units}" + ("" if units and units.startswith("m ") or units == "m"
                                               else " (converted to m)"))
        out.append(f"  frame:     {info.get('frame')}")
        out.append(f"  labels:    {_labels(info.get('point_labels', []))}")
        if list(info.get("landmarks", [])) != list(info.get("point_labels", [])):
            out.append(f"  landmarks: {_labels(info.get('landmarks', []))}")
    if info.get("analog_labels"):
        ratio = info["analog_rate"] / rate if rate else float("nan")
        out.append(f"  analog:    {len(info['analog_labels'])} channels at "
                   f"{info['analog_rate']:.6g} Hz ({ratio:g} per frame), "
                   f"{info.get('n_analog_samples')} samples")
        out.append(f"  channels:  {_labels(info['analog_labels'], info.get('analog_units'))}")
    elif info.get("format") in ("c3d",):
        out.append("  analog:    none")
    events = info.get("events") or []
    if events:
        ev = ", ".join(
            f"{(e.get('context') + ' ') if e.get('context') else ''}{e.get('label')} "
            f"{e.get('time'):.4g} s" for e in events[:_FEW_LABELS])
        more = f", ... ({len(events)} in total)" if len(events) > _FEW_LABELS else ""
        out.append(f"  events:    {len(events)}: {ev}{more}")
    elif info.get("format") == "c3d":
        out.append("  events:    none")
    inv = info.get("invalid_points") or {}
    if inv:
        items = ", ".join(f"{k} ({v})" for k, v in list(inv.items())[:_FEW_LABELS])
        more = f", ... ({len(inv)} in total)" if len(inv) > _FEW_LABELS else ""
        out.append(f"  invalid:   {len(inv)} point(s) with invalid frames: {items}{more}")
    for r in info.get("renamed_labels") or []:
        at = f"marker {r['index']} " if r.get("index") is not None else ""
        out.append(f"  renamed:   {at}{r['label']!r} -> {r['name']!r} (duplicate label)")
    forces = info.get("forces") or {}
    if forces and info.get("format") != "opensim-grf":
        kinds = {p.get("plate"): p.get("type") for p in info.get("force_plates") or []}
        peaks = ", ".join(f"plate {k} (type {kinds[k]}) {v:.4g} N" if kinds.get(k) else f"plate {k} {v:.4g} N"
                          for k, v in enumerate(forces.get("peak_force_z", []), start=1) if v is not None)
        out.append(f"  forces:    {forces.get('n_plates')} plate(s) at {forces.get('rate'):.6g} Hz as "
                   f"plate{{k}}_force/cop/moment_x,y,z (N, m, N m); peak |F_z|: {peaks or 'none'}")
        if info.get("force_moment"):
            out.append(f"  moments:   {info['force_moment']}")
    gaps = info.get("gaps")
    if gaps:
        n_pts = len({g["signal"] for g in gaps})
        out.append(f"  gaps:      {len(gaps)} gap(s) in {n_pts} signal(s) (NaN kept; --fill-gaps SECONDS "
                   "fills interior ones):")
        out += ["    " + line for line in format_gap_table(gaps, limit=15).splitlines()]
    elif gaps is not None:
        out.append("  gaps:      none")
    if info.get("gap_filling"):
        out.append(f"  filled:    {describe_filled(info['gap_filling'], info.get('gap_fill_limit_s'))}")
    if info.get("time_base"):
        out.append(f"  time base: {info['time_base']}")
    if info.get("note"):
        out.append(f"  note:      {info['note']}")
    for c in info.get("conversions") or []:
        out.append(f"  converted: {c}")
    for w in info.get("warnings") or []:
        out.append(f"  warning:   {w}")
    return "\n".join(out)


# ------------------------------------------------------------------- convert
def _analog_csv(analog) -> str:
    buf = _io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([str(c) for c in analog.columns])
    cols = [[repr(float(x)) if math.isfinite(x) else "" for x in analog[c].to_numpy().tolist()]
            for c in analog.columns]
    w.writerows(zip(*cols))
    return buf.getvalue()


def parse_align(value: str | None):
    """``xcorr``, ``event:LABEL`` or ``offset:SECONDS`` -> (kind, argument).

    Raises
    ------
    ParameterError
        Anything else.
    """
    text = (value or "xcorr").strip()
    kind, _, arg = text.partition(":")
    if kind == "xcorr" and not arg:
        return "xcorr", None
    if kind == "event" and arg:
        return "event", arg
    if kind == "offset":
        try:
            return "offset", float(arg)
        except ValueError:
            pass
    raise ParameterError(f"--align must be xcorr, event:LABEL or offset:SECONDS (forces + offset = "
                         f"kinematic clock), got {value!r}")


def join_forces(points, force_path: str | os.PathLike, *, align: str | None = None, mass: float | None = None,
                com: str | None = None, frame: str | None = None, fill_gaps: float | None = None):
    """Join the force signals of another file onto the time base of `points`.

    Parameters
    ----------
    points : Trial
        The kinematic trial (its clock is kept).
    force_path : path-like
        A file with force signals: C3D with force plates, OpenSim GRF
        ``.mot``/``.sto`` or a native CSV of ``plate{k}_force_*`` channels.
    align : str, optional
        ``xcorr`` (default: m·(a_z + g) of `com` against the total vertical
        force), ``event:LABEL`` (an event both files hold) or ``offset:SECONDS``.
    mass : float, optional
        kg, for ``xcorr`` (default: the trial's ``mass``).
    com : str, optional
        Point or signal whose height stands for the centre of mass (``xcorr``).

    Returns
    -------
    (Trial, dict)
        The joined trial and the report of :func:`skatesim.signals.align.join`.
    """
    from skatesim.signals.align import given_offset, join, offset_from_event, offset_from_xcorr

    kind, arg = parse_align(align)
    frec = read_any(force_path, frame=frame, fill_gaps=fill_gaps)
    forces = frec.forces if frec.forces is not None else frec.points
    if forces is None or not any(c.startswith("plate") for c in forces.columns):
        raise TrialFormatError(f"{force_path}: no force signals (plate1_force_x ...) to join; give a C3D "
                               "with force platforms, an OpenSim GRF .mot/.sto or a CSV of plate channels")
    if frec.info.get("events") and "events" not in forces.metadata:
        forces = forces.with_metadata(events=frec.info["events"])
    if kind == "offset":
        offset = given_offset(arg)
    elif kind == "event":
        offset = offset_from_event(points, forces, arg)
    else:
        offset = offset_from_xcorr(points, forces, mass=mass, **({"com": com} if com else {}))
    return join(points, forces, offset=offset)


def convert(path: str | os.PathLike, out_csv: str | os.PathLike, *, mapping=None,
            frame: str | None = None, fill_gaps: float | None = None, forces=None,
            align: str | None = None, mass: float | None = None, com: str | None = None,
            preset: str | None = None, units: str | None = None) -> list[Path]:
    """Convert a C3D, TRC, OpenSim GRF (or native) file into the native trial format.

    Parameters
    ----------
    path : path-like
        Input ``.c3d``, ``.trc``, ground-reaction ``.mot``/``.sto`` or ``.csv``.
    out_csv : path-like
        ``NAME.csv`` (or ``NAME``); its folder is created if needed. An
        existing folder gets ``INPUT_STEM.csv`` inside it.
    mapping : mapping or path-like, optional
        Marker -> landmark names, or a mapping file (:mod:`skatesim.io.mapping`).
    frame : str, optional
        Axes of the input (see :func:`read_any`); default: not rotated.
    preset, units : str, optional
        Keypoint preset and C3D length unit (see :func:`read_any`).
    fill_gaps : float, optional
        Longest interior gap to interpolate, s. Every marker is kept; what is
        not filled stays empty (NaN) and is listed in the sidecar's ``gaps``.
    forces, align, mass, com : optional
        A second file whose force signals are joined onto the points' time
        base (:func:`join_forces`); the sidecar's ``alignment`` records the
        clock offset, how it was found, its quality and the resampling filter.

    Returns
    -------
    list of Path
        ``NAME.csv`` + ``NAME.json`` (the points, or the forces of a file that
        has no points); with force plates beside points ``NAME.forces.csv`` +
        ``NAME.forces.json`` (a native trial at the plates' rate); with analog
        channels ``NAME.analog.csv`` (``time`` in s and one column per channel
        at the analog rate; the sidecar's ``analog`` entry gives file, rate,
        labels and units).

    Raises
    ------
    TrialFormatError, UnitsError, ParameterError, MissingDependencyError
        From the reader. On any error no output file is created or changed.

    Notes
    -----
    All files are written through :func:`skatesim.io.atomic.atomic_output_dir`:
    staged, then moved into place; on failure nothing is left (nor any output
    folder this call created). The input file is never overwritten.
    The native format's sidecar always states the project frame; if the
    input's axes were not converted (``frame`` not given for a C3D file), the
    sidecar says so in ``frame_note`` and ``source_frame``.
    """
    out = Path(out_csv)
    if out.is_dir():  # an existing folder: the trial takes the input's name inside it
        out = out / f"{Path(path).stem}.csv"
    if out.suffix.lower() == ".csv":
        stem = out.name[: -len(out.suffix)]
    else:
        stem = out.name
    for reserved in (".analog", ".forces"):
        if stem.endswith(reserved):
            raise ParameterError(f"{out}: the output name must not end in {reserved!r} (reserved for "
                                 "the files written beside the trial)")
    if not stem:
        raise ParameterError(f"{out}: give an output name NAME.csv")
    rec = read_any(path, mapping=mapping, frame=frame, fill_gaps=fill_gaps, preset=preset, units=units)
    info = rec.info
    trial = rec.points if rec.points is not None else rec.forces
    plates = rec.forces if rec.points is not None else None
    analog = rec.analog
    if forces is not None:
        if rec.points is None:
            raise ParameterError(f"{path}: has no points to join forces onto; give the kinematic file first")
        trial, _ = join_forces(trial, forces, align=align, mass=mass, com=com, fill_gaps=fill_gaps)
    elif align is not None:
        raise ParameterError("--align needs --forces FILE (the force recording to join)")
    forces = plates
    folder = out.parent.resolve() if str(out.parent) else Path.cwd()
    names = [f"{stem}.csv", f"{stem}.json"]
    if forces is not None:
        names += [f"{stem}.forces.csv", f"{stem}.forces.json"]
    if analog is not None:
        names.append(f"{stem}.analog.csv")
    source = Path(path).resolve()
    if any((folder / n).resolve() == source for n in names):
        from skatesim.errors import OutputError

        raise OutputError(f"{out}: converting would overwrite the input file {path}; give another --out name")
    extra: dict[str, Any] = {"source_file": str(Path(path)), "gaps": info.get("gaps", [])}
    for key in ("renamed_labels", "never_valid", "gap_filling", "gap_fill_limit_s", "time_base"):
        if info.get(key):
            extra[key] = info[key]
    with atomic_output_dir(folder) as stage:
        if analog is not None:
            ana = info.get("analog_units") or []
            cols = [c for c in analog.columns if c != "time"]
            extra["analog"] = {
                "file": names[-1], "rate": info.get("analog_rate"),
                "n_samples": len(analog),
                "channels": [{"column": c, "label": lab, "unit": u}
                             for c, lab, u in zip(cols, info.get("analog_labels", []), ana)],
                "scale_offset": "(raw - OFFSET) * SCALE * GEN_SCALE applied (ezc3d)",
            }
        if forces is not None:
            extra["forces"] = {"file": names[2], "rate": float(forces.sample_rate),
                               "columns": forces.columns, **(info.get("forces") or {})}
            write_trial(forces.with_metadata(source_file=str(Path(path)), points_file=names[0]),
                        stage / names[2])
        write_trial(trial.with_metadata(**extra), stage / names[0])
        if analog is not None:
            (stage / names[-1]).write_text(_analog_csv(analog), encoding="utf-8")
    return [folder / n for n in names]
