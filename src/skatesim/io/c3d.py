"""Reader of C3D motion-capture files (via ezc3d): markers, force plates, analog channels, events.

:func:`read_c3d` checks the file's structure in pure Python
(:func:`skatesim.io.c3d_check.check_c3d_structure`: a truncated or corrupted
file would crash or hang ezc3d 1.7), reads it with
`ezc3d <https://github.com/pyomeca/ezc3d>`_ (``pip install ezc3d``; imported
only when a C3D file is read) and returns a
:class:`~skatesim.io.recording.Recording`:

- ``points``: a :class:`~skatesim.trial.Trial` of the 3-D points, three
  columns per marker, ``{landmark}_x``, ``{landmark}_y``, ``{landmark}_z``, in
  **metres**, every marker of the file, NaN where it is invalid;
- ``forces``: the force plates (:mod:`skatesim.io.forceplates`) at the analog
  rate, or ``None``;
- ``analog``: the analog channels as a :class:`pandas.DataFrame` at their own
  rate (with a ``time`` column, s), or ``None``;
- ``info``: a summary dict (rates, frames, units, labels, gaps, events;
  :func:`skatesim.io.mocap.format_info` prints it).

What is converted and how (see ``docs/mocap.md``):

Points
    ``POINT:UNITS`` (``mm``, ``cm``, ``m``; case-insensitive) -> m. ezc3d
    already multiplies integer files by ``POINT:SCALE`` and returns NaN for
    points whose residual word is negative (invalid / occluded); they stay
    NaN (``info["gaps"]`` tabulates them, ``info["invalid_points"]`` counts
    them, ``info["never_valid"]`` lists markers without a valid frame); fill
    short gaps with :meth:`Trial.fill_gaps <skatesim.trial.Trial.fill_gaps>`.
    A coordinate beyond 10 km (e.g. 2.75e24 m from corrupted data) is refused,
    naming the marker and the frame.
Labels
    Stripped; repeated labels are made unique (``LABEL``, ``LABEL_2``, ...,
    :func:`skatesim.gaps.unique_labels`) before the mapping is applied, with
    a warning and ``info["renamed_labels"]``. Subject prefixes
    (``Derrick:C7``) stay in ``info["point_labels"]``.
Analog channels
    ezc3d 1.7 returns ``(raw - ANALOG:OFFSET) * ANALOG:SCALE * ANALOG:GEN_SCALE``
    for each channel (checked against the raw words of the c3d.org sample in
    ``tests/test_mocap_c3d.py``); skatesim applies nothing more except the unit
    conversion of force and moment channels to SI (``N``/``nt`` -> N,
    ``kN`` -> N, ``Nmm``/``ntmm`` -> N m, x 0.001); other units (``V``,
    ``d.u.``) are kept as they are. The analog rate must be an integer
    multiple of the point rate (C3D stores whole analog sub-frames per
    frame) and the sample count must match: otherwise the analogs and force
    plates are left out with a warning naming both rates; the points are kept.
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
    (project axis = signed file axis; must be a rotation). Force-plate
    forces, centres of pressure and moments get the same rotation.

Errors name the file and say what to do: a missing ezc3d, a structurally
broken file (truncated, pointers or sizes outside the file; a data section
shorter than the header announces is refused, naming both frame counts), a
file ezc3d refuses, SGI/MIPS processor format, no ``POINT`` group, an
unknown ``POINT:UNITS``, absurd coordinates. Warnings (also in
``info["warnings"]`` and the trial's metadata) are emitted as
:class:`~skatesim.errors.SkatesimWarning`.
"""

from __future__ import annotations

import math
import os
import re
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from skatesim.errors import ParameterError, SkatesimError, TrialFormatError, UnitsError, warn
from skatesim.gaps import point_gap_table, unique_labels
from skatesim.io.c3d_check import check_c3d_structure, patched_analog_rate
from skatesim.io.forceplates import COP_THRESHOLD_N, MOMENT_CONVENTION, plate_signals
from skatesim.io.mapping import apply_mapping, normalise_marker_name, read_mapping
from skatesim.io.native import PROJECT_FRAME, SI_UNITS
from skatesim.io.recording import Recording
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
#: A coordinate farther than this from the lab origin (m) is corrupted data, not a marker.
_ABSURD_M = 1e4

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
             frame: str = "file", units: str | None = None, name: str | None = None) -> Recording:
    """Read a C3D file: points (m), force plates, analog channels (own rate) and events.

    Every marker is kept; a frame where ezc3d marks a marker invalid
    (negative residual) is NaN. Fill short gaps later with
    :meth:`skatesim.trial.Trial.fill_gaps`.

    Parameters
    ----------
    path : path-like
        The ``.c3d`` file (Intel/PC or DEC processor format; SGI/MIPS files
        are refused). Its structure is checked first
        (:func:`skatesim.io.c3d_check.check_c3d_structure`), so a truncated
        or corrupted file gives a TrialFormatError instead of crashing ezc3d.
    mapping : mapping of str to str, or path-like, optional
        Marker label (or ``"#i"``, the marker's 0-based index in the file) ->
        landmark name, or the path of a mapping file
        (:func:`skatesim.io.mapping.read_mapping`). Labels are made unique
        first (a repeated ``LABEL`` becomes ``LABEL_2``, ...), and the mapping
        addresses those unique labels. Unlisted markers get their label in
        snake_case (:func:`~skatesim.io.mapping.normalise_marker_name`; a
        subject prefix ``Derrick:C7`` gives ``derrick_c7``).
    frame : str, default "file"
        Axes of the file; see :func:`frame_matrix`. ``"file"`` keeps them.
        Points and force-plate signals get the same rotation.
    units : {"mm", "cm", "m"}, optional
        Override ``POINT:UNITS`` (for files whose units parameter is missing
        or wrong).
    name : str, optional
        Trial name; default the file stem.

    Returns
    -------
    Recording
        ``points``: Trial with ``{landmark}_x/_y/_z`` (m), shape (N,) each, in
        file order, NaN where invalid; ``time`` (s) on the file's clock.
        ``forces``: Trial at the analog rate with ``plate{k}_force_{x,y,z}``
        (N), ``plate{k}_cop_{x,y,z}`` (m), ``plate{k}_moment_{x,y,z}`` (N m,
        free moment about the CoP, see :mod:`skatesim.io.forceplates`), or
        None without (computable) plates. ``analog``: DataFrame shape
        (N * ratio, 1 + C) (``time`` and one column per channel, forces in N,
        moments in N m) or None. ``info``: the summary dict; its keys are
        listed in :func:`_from_ezc3d` (``gaps``, ``invalid_points``,
        ``never_valid``, ``renamed_labels``, ``force_plates``, ...).

    Raises
    ------
    MissingDependencyError
        ezc3d is not installed.
    TrialFormatError
        File missing, structurally broken (truncated, bad pointers or
        sizes; SGI format), refused by ezc3d, no ``POINT`` group, fewer than
        2 frames, a coordinate beyond 10 km (corrupted data; names the marker
        and frame).
    UnitsError
        ``POINT:UNITS`` is not a length unit skatesim knows.
    ParameterError
        Bad `frame` or `units`, or a mapping naming markers the file does not
        have.
    """
    path = Path(path)
    where = str(path)
    P, frame_key, frame_conv = frame_matrix(frame)
    if units is not None and TRC_UNITS.get(str(units).strip().lower()) is None:
        raise ParameterError(f"units must be 'mm', 'cm' or 'm', got {units!r}")
    if mapping is not None and not isinstance(mapping, Mapping):
        mapping = read_mapping(mapping)
    if not path.is_file():
        raise TrialFormatError(f"{where}: C3D file not found; give the path of an existing .c3d file")
    structure = check_c3d_structure(path)
    ezc3d = _import_ezc3d(where)
    version = getattr(ezc3d, "__version__", "1.7")
    fix = structure.get("analog_rate_fix")
    drop_analog = None
    try:
        if fix is None:
            c3d = ezc3d.c3d(str(path))
        else:
            # ezc3d would misread the points of this file (see c3d_check): read a copy whose
            # ANALOG:RATE agrees with the header, and leave the analogs out.
            drop_analog = (
                f"mismatched rates: ANALOG:RATE {fix['analog_rate']:g} Hz does not match the "
                f"{fix['header_ratio']} analog samples per frame of the header at POINT:RATE "
                f"{fix['point_rate']:g} Hz")
            with tempfile.TemporaryDirectory(prefix="skatesim_c3d_") as tmp:
                copy = Path(tmp) / "fixed.c3d"
                copy.write_bytes(patched_analog_rate(path.read_bytes(), fix,
                                                     structure["processor"]))
                c3d = ezc3d.c3d(str(copy))
    except Exception as exc:  # ezc3d raises RuntimeError/IOError with a plain message
        raise TrialFormatError(_describe_ezc3d_failure(where, exc, version)) from None
    return _from_ezc3d(c3d, path, mapping=mapping, P=P, frame_key=frame_key,
                       frame_conv=frame_conv, units=units, name=name, structure=structure,
                       drop_analog=drop_analog)


def _from_ezc3d(c3d, path: Path, *, mapping, P, frame_key, frame_conv, units, name,
                structure=None, drop_analog=None) -> Recording:
    """Build the Recording from ezc3d's dict.

    ``info`` keys: ``path``, ``format`` (``"c3d"``), ``point_rate`` (Hz),
    ``n_frames``, ``first_frame`` (0-based), ``time_start``, ``duration`` (s),
    ``point_units`` (of the file), ``n_points``, ``point_labels`` (stripped,
    as stored, subject prefixes kept), ``unique_labels`` (after
    de-duplication, what a mapping addresses), ``renamed_labels`` (list of
    ``{"index", "label", "name"}``), ``landmarks``, ``markers`` (unique label
    -> landmark), ``gaps`` (:func:`skatesim.gaps.point_gap_table` rows, per
    landmark), ``invalid_points`` (unique label -> invalid frames),
    ``never_valid`` (unique labels of markers with no valid frame),
    ``analog_rate``, ``analog_labels``, ``analog_units``, ``n_analog_samples``,
    ``analog_dropped`` (reason, or None), ``force_plates`` (per plate, see
    :func:`skatesim.io.forceplates.plate_signals`), ``force_rate`` (Hz or
    None), ``force_moment`` (the moment convention), ``cop_threshold_n``,
    ``events``, ``frame``, ``conversions``, ``warnings``, ``manufacturer``,
    ``structure`` (:func:`skatesim.io.c3d_check.check_c3d_structure`).
    """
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
    if structure and structure.get("n_frames") not in (None, n_frames):
        warnings.append(
            f"the C3D header announces {structure['n_frames']} frames, ezc3d read {n_frames}")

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
        raise UnitsError(
            f"{where}: {source} is {unit_text!r}, not a length unit skatesim knows (accepted: "
            "mm, cm, m); if you know the unit, read with units='mm' (CLI: correct the file)"
        )
    unit_canon = {1.0: "m", 0.01: "cm", 0.001: "mm"}[factor]

    # ---- labels: unique before mapping, then landmarks
    labels = [lab.strip() for lab in _strings(point, "LABELS")[:n_points]]
    labels += [f"point_{i + 1}" for i in range(len(labels), n_points)]
    labels = [lab if lab else f"point_{i + 1}" for i, lab in enumerate(labels)]
    unique, renamed = unique_labels(labels)
    if renamed:
        shown = ", ".join(f"#{i} {old!r} -> {new!r}" for i, old, new in renamed[:_FEW])
        more = f", ... ({len(renamed)} in total)" if len(renamed) > _FEW else ""
        warnings.append(
            f"repeated marker label(s) renamed to keep every marker: {shown}{more}; address "
            "them by these names or by index ('#i') in a mapping")
    landmarks = apply_mapping(unique, mapping, where=where)

    # ---- coordinates (F, M, 3), m, project/file frame
    xyz = np.moveaxis(pts[:3], 0, -1).transpose(1, 0, 2) * factor  # (F, M, 3)
    xyz = xyz @ P.T
    conversions = []
    if factor != 1.0:
        conversions.append(f"position: {unit_canon} -> m (x {factor:.10g})")
    if frame_conv:
        conversions.append(frame_conv)
    with np.errstate(invalid="ignore"):
        absurd = np.abs(np.where(np.isfinite(xyz), xyz, 0.0)) > _ABSURD_M
    if absurd.any() or np.isinf(xyz).any():
        f, m = (np.argwhere(absurd.any(axis=2) | np.isinf(xyz).any(axis=2))[0]).tolist()
        raise TrialFormatError(
            f"{where}: marker {unique[m]!r} at frame {f} (t = {t[f]:.6g} s) is at "
            f"{np.round(xyz[f, m], 3).tolist()} m, more than {_ABSURD_M:g} m from the lab "
            f"origin: the point data are corrupted (or POINT:UNITS/SCALE are wrong); "
            "re-export the file"
        )

    # ---- invalid frames stay NaN
    bad = ~np.isfinite(xyz).all(axis=2)  # (F, M)
    xyz[bad] = np.nan
    invalid = {unique[m]: int(bad[:, m].sum()) for m in range(n_points) if bad[:, m].any()}
    never = [unique[m] for m in range(n_points) if bad[:, m].all()]
    if never:
        shown = ", ".join(never[:_FEW]) + (f", ... ({len(never)} in total)"
                                          if len(never) > _FEW else "")
        warnings.append(
            f"{len(never)} marker(s) never valid in the file (all NaN): {shown}")
    signals = {}
    for m in range(n_points):
        for k, ax in enumerate("xyz"):
            signals[f"{landmarks[m]}_{ax}"] = xyz[:, m, k]
    gaps = point_gap_table(t, signals)
    n_gappy = len(invalid) - len(never)
    quiet = []  # in info["warnings"] but not emitted: gaps are ordinary in real recordings
    if n_gappy:
        quiet.append(len(warnings))
        warnings.append(
            f"{n_gappy} marker(s) have invalid frames (NaN), {len(gaps)} gap(s) in all; fill "
            "short gaps with --fill-gaps SECONDS (Trial.fill_gaps in Python)")

    # ---- analog channels and force plates
    analog_df, analog_info, raw_analog = _analog(c3d, params, where, rate, n_frames,
                                                 first_frame, warnings, drop_analog)
    forces, plates = None, []
    if raw_analog is not None:
        plate_sig, plates, plate_warn = plate_signals(
            params, raw_analog, analog_info.get("file_units", []), factor, P)
        warnings.extend(plate_warn)
        if plate_sig:
            forces = Trial(analog_df["time"].to_numpy(), plate_sig, metadata={
                "sample_rate": analog_info["rate"],
                "units": {"force": "N", "cop": "m", "moment": "N m", "time": "s"},
                "moment": MOMENT_CONVENTION,
                "cop_threshold_n": COP_THRESHOLD_N,
                "force_plates": plates,
                "conversions": list(conversions),
            }, name=(name or path.stem) + "_forces", source=where)
    else:
        fp = params.get("FORCE_PLATFORM", {})
        if isinstance(fp, Mapping) and (_scalar(fp, "USED", 0) or 0) > 0:
            warnings.append(f"{int(_scalar(fp, 'USED', 0))} force plate(s) left out: "
                            "their analog channels are not usable")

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

    manu = params.get("MANUFACTURER", {})
    c3d_meta = {
        "first_frame": first_frame,
        "point_rate": rate,
        "point_units": unit_canon,
        "point_scale": _scalar(point, "SCALE"),
        "screen": screen,
        "manufacturer": " ".join(_strings(manu, "COMPANY") + _strings(manu, "SOFTWARE")).strip()
        if isinstance(manu, Mapping) else "",
        "analog": {k: v for k, v in analog_info.items() if k not in ("labels", "file_units")},
    }
    markers = {unique[m]: landmarks[m] for m in range(n_points)}
    meta: dict[str, Any] = {
        "sample_rate": rate,
        "source_frame": source_frame,
        "units": dict(SI_UNITS),
        "conversions": conversions,
        "markers": markers,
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
        if forces is not None:
            forces.metadata["frame"] = PROJECT_FRAME
    if renamed:
        meta["renamed_labels"] = [{"index": i, "label": o, "name": n} for i, o, n in renamed]
    if never:
        meta["never_valid"] = list(never)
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
        "point_labels": labels,
        "unique_labels": unique,
        "renamed_labels": [{"index": i, "label": o, "name": n} for i, o, n in renamed],
        "landmarks": landmarks,
        "markers": markers,
        "gaps": gaps,
        "invalid_points": invalid,
        "never_valid": never,
        "analog_rate": analog_info.get("rate"),
        "analog_labels": analog_info.get("labels", []),
        "analog_units": analog_info.get("units", []),
        "n_analog_samples": analog_info.get("n_samples", 0),
        "analog_dropped": analog_info.get("dropped"),
        "force_plates": plates,
        "force_rate": analog_info.get("rate") if forces is not None else None,
        "force_moment": MOMENT_CONVENTION if forces is not None else None,
        "cop_threshold_n": COP_THRESHOLD_N if forces is not None else None,
        "events": events,
        "frame": frame_text,
        "conversions": conversions + analog_info.get("conversions", []),
        "warnings": warnings,
        "manufacturer": c3d_meta["manufacturer"],
        "structure": dict(structure) if structure else {},
    }
    for i, w in enumerate(warnings):
        if i not in quiet:
            warn(f"{where}: {w}", stacklevel=4)
    return Recording(points=trial, forces=forces, analog=analog_df, info=info)


def _analog(c3d, params, where, rate, n_frames, first_frame, warnings, drop_reason=None):
    """Analog DataFrame (or None), a summary dict, and ezc3d's channels (C, N) or None.

    Inconsistent analog timing (ANALOG:RATE not a whole multiple of the point
    rate, or a sample count that does not match) costs the analogs (and so
    the force plates), with a warning, not the points.
    """
    import pandas as pd

    ana = params.get("ANALOG")
    arr = np.asarray(c3d.get("data", {}).get("analogs", np.zeros((1, 0, 0))), dtype=float)
    if not isinstance(ana, Mapping) or arr.ndim != 3 or arr.shape[1] == 0 or arr.shape[2] == 0:
        return None, {}, None
    n_ch, n_s = int(arr.shape[1]), int(arr.shape[2])
    head = c3d.get("header", {}).get("analogs", {})
    a_rate = _scalar(ana, "RATE") or float(head.get("frame_rate", 0.0) or 0.0)

    def drop(reason):
        warnings.append(f"analog channels and force plates left out: {reason}; the points are "
                        "kept (re-export the file to recover the analogs)")
        return None, {"rate": a_rate, "dropped": reason, "n_samples": 0}, None

    if drop_reason:
        a_rate = None  # the file's ANALOG:RATE is named in the reason
        return drop(drop_reason)
    if not a_rate or a_rate <= 0 or not math.isfinite(a_rate):
        return drop(f"{n_ch} analog channel(s) but no valid ANALOG:RATE ({a_rate!r})")
    ratio = a_rate / rate
    if abs(ratio - round(ratio)) > 1e-6 * max(ratio, 1.0) or round(ratio) < 1:
        return drop(
            f"mismatched rates: ANALOG:RATE {a_rate:g} Hz is not a whole multiple of "
            f"POINT:RATE {rate:g} Hz (ratio {ratio:.6g}); C3D stores whole analog sub-frames "
            "per point frame")
    ratio = int(round(ratio))
    if n_s != n_frames * ratio:
        return drop(
            f"mismatched rates: {n_s} analog samples for {n_frames} point frames, but "
            f"ANALOG:RATE {a_rate:g} Hz / POINT:RATE {rate:g} Hz = {ratio} samples per frame "
            f"needs {n_frames * ratio}")
    labels = [lab.strip() for lab in _strings(ana, "LABELS")[:n_ch]]
    labels += [f"analog_{i + 1}" for i in range(len(labels), n_ch)]
    units = _strings(ana, "UNITS")[:n_ch]
    units += [""] * (n_ch - len(units))
    names, _ = unique_labels([normalise_marker_name(lab) or f"analog_{i + 1}"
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
        "labels": labels,
        "columns": names,
        "units": out_units,
        "file_units": [u.strip() for u in units],
        "conversions": [f"{k} for {len(v)} channel(s)" for k, v in conv.items()],
        "scale_offset": "(raw - ANALOG:OFFSET) * ANALOG:SCALE * ANALOG:GEN_SCALE, applied by ezc3d",
        "dropped": None,
    }
    return df, info, arr[0]
