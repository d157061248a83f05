"""Exports of a results folder that a biomechanics lab can open (OpenSim, C3D tools).

From an existing results folder (``results.csv`` + ``summary.json``, what
``skatesim analyze`` writes) :func:`export_results` writes, atomically:

``skate_forces.mot`` + ``external_loads.xml`` (format ``mot``)
    The ice (or ski) force on each skate as an OpenSim motion file in
    OpenSim's axes (x forward, y up, z right), and the OpenSim
    ``ExternalLoads`` file that applies it, one ``ExternalForce`` per skate.
    Columns ``{load}_force_vx/vy/vz`` (N), ``{load}_force_px/py/pz`` (m,
    point of application in ground), ``{load}_torque_x/y/z`` (N m).
``paths.trc`` (format ``trc``)
    Every point path of ``results.csv`` (``body``, ``skate_l``, ``com``,
    ``ankle`` ...; columns ``{p}_x, {p}_y[, {p}_z]`` whose unit is m) as TRC
    markers, **mm, OpenSim axes** (the axes OpenSim assumes for a TRC file;
    :func:`skatesim.io.trc.read_trc` with ``frame="opensim"`` reads it back
    into the project frame).
``trial.c3d`` (format ``c3d``)
    The same points (``POINT:UNITS`` mm, **project axes**: x forward, y left,
    z up, the z-up convention of most lab C3D files, stated in
    ``POINT:DESCRIPTIONS``, ``POINT:X_SCREEN`` +X / ``Y_SCREEN`` +Z and ``SKATESIM:FRAME``) and the loads as analog
    channels at the point rate, ``{load}_force_{x,y,z}`` (N),
    ``{load}_point_{x,y,z}`` (m), ``{load}_torque_{x,y,z}`` (N m), project
    axes, no ``FORCE_PLATFORM`` (the forces are not from plates).

How each model's output becomes a 3-D force at a point (``docs/export.md``):

* ``three-mass-2d`` / ``two-mass-3d``: ``F = F_T (-n_out) + F_fric t + F_z e_z``
  on the active skate, with ``t = (cos psi, sin psi, 0)`` the blade heading,
  ``n_out = s (-sin psi, cos psi, 0)`` its outward normal (s = +1 left, -1
  right), ``F_T = skate_{s}_force_lateral`` (toward the midline),
  ``F_fric = skate_{s}_force_friction`` (<= 0: against the glide) and
  ``F_z = skate_{s}_force_vertical`` (two-mass-3d) or ``m g`` while the skate
  is active (three-mass-2d: constant body height in single stance, the
  vertical part the model itself uses for its local normal force); 0 on the
  inactive skate. Point: the skate path ``skate_{s}_x, _y`` and
  ``skate_{s}_z`` (0, on the ice, when the model is planar).
* ``point-mass-grf``: ``skate_{s}_force_{x,y,z}`` as given (friction
  included); point: ``skate_{s}_x/_y/_z`` if the results have them, else the
  midpoint of the trial's ``{s}_blade_front`` and ``{s}_blade_back``
  keypoints (the trial named in ``summary["source"]``), on the result's time
  base.
* ``ski-leg-inverse``: the force of the ski on the leg
  (``force_propulsive, force_lateral, force_vertical``) at the ankle
  (``ankle_x/_y/_z``) of the pushing leg (``summary["settings"]["side"]``).
* Torques are zero: every model's contact is a point (skates) or a spherical
  ankle (ski) that transmits no moment.

Everything here except :func:`export_results` is pure (text or objects in,
text or objects out).
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from skatesim.errors import MissingSignalError, OutputError, ParameterError, TrialFormatError
from skatesim.io.atomic import atomic_output_dir

__all__ = [
    "FORMATS", "FILES", "OPENSIM_FROM_PROJECT", "Load", "parse_formats", "to_opensim",
    "loads_from_results", "point_paths", "mot_text", "external_loads_xml", "trc_text",
    "c3d_object", "export_results",
]

#: Export formats and the files each writes.
FILES = {
    "mot": ("skate_forces.mot", "external_loads.xml"),
    "trc": ("paths.trc",),
    "c3d": ("trial.c3d",),
}
FORMATS = tuple(FILES)

#: Rotation from the project frame (x forward, y left, z up) to OpenSim's
#: ground (x forward, y up, z right): ``v_opensim = OPENSIM_FROM_PROJECT @ v``,
#: i.e. ``(x, y, z)_opensim = (x, z, -y)_project``.
OPENSIM_FROM_PROJECT = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])

PROJECT_FRAME = "x forward, y left, z up"
OPENSIM_FRAME = "x forward, y up, z right (OpenSim ground)"
#: OpenSim body each load is applied to by default (the calcaneus of the
#: gait models, e.g. gait2392 / Rajagopal); change it in the XML for another model.
DEFAULT_BODY = {"l": "calcn_l", "r": "calcn_r"}
_AXES = ("x", "y", "z")


@dataclass(frozen=True, eq=False)
class Load:
    """One contact load on the skater, project frame.

    Attributes
    ----------
    name : str
        ``"skate_l"``, ``"skate_r"``, ``"ski_l"`` ...: the prefix of its columns.
    side : {"l", "r"}
    force : ndarray, shape (n, 3)
        Force of the ice/ski on the skater, N.
    point : ndarray, shape (n, 3)
        Point of application, m.
    torque : ndarray, shape (n, 3)
        Free torque about the point, N m.
    how : str
        Where force and point come from (written into the file headers).
    """

    name: str
    side: str
    force: np.ndarray
    point: np.ndarray
    torque: np.ndarray
    how: str = ""

    @property
    def body(self) -> str:
        return DEFAULT_BODY[self.side]


def parse_formats(formats) -> tuple[str, ...]:
    """``"mot,trc"`` or an iterable of names -> validated tuple (order kept, no repeats).

    Raises
    ------
    ParameterError
        An unknown format (one line naming it and the known ones).
    """
    if formats is None:
        return FORMATS
    items = formats.split(",") if isinstance(formats, str) else list(formats)
    names = [str(f).strip().lower().lstrip(".") for f in items if str(f).strip()]
    unknown = [f for f in names if f not in FILES]
    if unknown:
        raise ParameterError(f"unknown export format(s) {', '.join(repr(f) for f in unknown)}; "
                             f"known: {', '.join(FORMATS)} (e.g. --format mot,trc,c3d)")
    if not names:
        raise ParameterError(f"no export format given; known: {', '.join(FORMATS)}")
    return tuple(dict.fromkeys(names))


def to_opensim(v: np.ndarray) -> np.ndarray:
    """Vectors ``(..., 3)`` in the project frame -> OpenSim's axes ``(x, z, -y)``."""
    v = np.asarray(v, dtype=float)
    return v @ OPENSIM_FROM_PROJECT.T


# ---------------------------------------------------------------- from results to loads and points

def _col(results: pd.DataFrame, name: str) -> np.ndarray:
    return pd.to_numeric(results[name], errors="coerce").to_numpy(dtype=float)


def _param(summary: dict, name: str, default=None):
    p = summary.get("parameters", {}).get(name)
    if isinstance(p, dict) and isinstance(p.get("value"), (int, float)):
        return float(p["value"])
    return default


def _blade_loads(results: pd.DataFrame, summary: dict) -> list[Load]:
    """three-mass-2d / two-mass-3d: lateral + friction + vertical force on the active skate."""
    n = len(results)
    loads = []
    active = results["active"].astype(str).str.strip().to_numpy() if "active" in results else None
    for s, sign in (("l", 1.0), ("r", -1.0)):
        p = f"skate_{s}"
        if f"{p}_force_lateral" not in results:
            continue
        need = [f"{p}_x", f"{p}_y", f"{p}_steer"]
        missing = [c for c in need if c not in results]
        if missing:
            raise MissingSignalError(f"results have {p}_force_lateral but not {', '.join(missing)}: "
                                     "the blade direction and the point of application need them")
        psi = _col(results, f"{p}_steer")
        t = np.column_stack([np.cos(psi), np.sin(psi), np.zeros(n)])
        n_out = sign * np.column_stack([-np.sin(psi), np.cos(psi), np.zeros(n)])
        f_lat = _col(results, f"{p}_force_lateral")
        f_fric = _col(results, f"{p}_force_friction") if f"{p}_force_friction" in results else np.zeros(n)
        if f"{p}_force_vertical" in results:
            f_z = _col(results, f"{p}_force_vertical")
            how_z = f"vertical {p}_force_vertical"
        else:
            if active is None:
                raise MissingSignalError(f"results have no {p}_force_vertical and no 'active' column: "
                                         "the vertical force (m g on the active skate) needs one of them")
            mass, g = _param(summary, "mass"), _param(summary, "g", 9.81)
            if mass is None:
                raise MissingSignalError("summary.json has no parameters.mass: the vertical force of a planar "
                                         "model is m g on the active skate")
            f_z = np.where(active == s, mass * g, 0.0)
            how_z = f"vertical m g = {mass:g} kg x {g:g} m/s^2 while active (planar model: constant height)"
        force = f_lat[:, None] * (-n_out) + f_fric[:, None] * t + f_z[:, None] * np.array([0.0, 0.0, 1.0])
        z = _col(results, f"{p}_z") if f"{p}_z" in results else np.zeros(n)
        point = np.column_stack([_col(results, f"{p}_x"), _col(results, f"{p}_y"), z])
        how = (f"{p}_force_lateral along -n_out (toward the midline) + {p}_force_friction along the blade "
               f"(steer {p}_steer) + {how_z}; point {p}_x/_y" + ("/_z" if f"{p}_z" in results else ", z = 0 (ice)"))
        loads.append(Load(p, s, force, point, np.zeros((n, 3)), how))
    return loads


def _trial_blade_midpoints(summary: dict, time: np.ndarray, side: str, where: str) -> np.ndarray:
    """Midpoint of the trial's blade keypoints of ``side``, interpolated on ``time`` (project frame, m)."""
    source = summary.get("source")
    front, back = f"{side}_blade_front", f"{side}_blade_back"
    if not source or not Path(source).is_file():
        raise MissingSignalError(
            f"{where}: results have skate_{side}_force_x/y/z but no skate_{side}_x/_y/_z, and the trial named in "
            f"summary.json 'source' ({source!r}) is not there to take the point of application from its "
            f"{front}/{back} keypoints; put the trial back at that path")
    path = Path(source)
    if path.suffix.lower() == ".trc":
        from skatesim.io.trc import read_trc
        trial = read_trc(path)
    else:
        from skatesim.io.native import read_trial
        trial = read_trial(path)
    cols = [f"{k}_{a}" for k in (front, back) for a in _AXES]
    missing = [c for c in cols if c not in trial]
    if missing:
        raise MissingSignalError(f"{where}: no point of application for skate_{side}: the results have no "
                                 f"skate_{side}_x/_y/_z and the trial {path} lacks {', '.join(missing)}")
    mid = np.column_stack([(trial[f"{front}_{a}"] + trial[f"{back}_{a}"]) / 2.0 for a in _AXES])
    return np.column_stack([np.interp(time, trial.time, mid[:, k]) for k in range(3)])


def _vector_loads(results: pd.DataFrame, summary: dict, where: str) -> list[Load]:
    """point-mass-grf: ``skate_{s}_force_{x,y,z}`` in the project frame."""
    time = _col(results, "time")
    loads = []
    for s in ("l", "r"):
        p = f"skate_{s}"
        if not all(f"{p}_force_{a}" in results for a in _AXES):
            continue
        force = np.column_stack([_col(results, f"{p}_force_{a}") for a in _AXES])
        if all(f"{p}_{a}" in results for a in _AXES):
            point = np.column_stack([_col(results, f"{p}_{a}") for a in _AXES])
            how_p = f"{p}_x/_y/_z"
        else:
            point = _trial_blade_midpoints(summary, time, s, where)
            how_p = f"midpoint of the trial's {s}_blade_front and {s}_blade_back keypoints"
        loads.append(Load(p, s, force, point, np.zeros((len(time), 3)),
                          f"{p}_force_x/_y/_z (ice force, friction included); point {how_p}"))
    return loads


def _ski_loads(results: pd.DataFrame, summary: dict) -> list[Load]:
    """ski-leg-inverse: force of the ski on the leg at the ankle."""
    cols = ["force_propulsive", "force_lateral", "force_vertical", "ankle_x", "ankle_y", "ankle_z"]
    if not all(c in results for c in cols):
        return []
    side = str(summary.get("settings", {}).get("side") or summary.get("side") or "l").lower()[:1]
    side = side if side in ("l", "r") else "l"
    force = np.column_stack([_col(results, c) for c in cols[:3]])
    point = np.column_stack([_col(results, c) for c in cols[3:]])
    return [Load(f"ski_{side}", side, force, point, np.zeros_like(force),
                 "force of the ski on the leg (force_propulsive, force_lateral, force_vertical); point ankle_x/_y/_z; "
                 "torque 0 (spherical ankle)")]


def loads_from_results(results: pd.DataFrame, summary: dict, *, where: str = "results") -> list[Load]:
    """The contact loads (force, point, torque per skate or ski) of a result table.

    Parameters
    ----------
    results : pandas.DataFrame
        ``results.csv`` (columns in the project's grammar, SI, project frame).
    summary : dict
        ``summary.json`` (for the mass, g, the pushing side and the trial's path).
    where : str
        Name of the results folder for the messages.

    Returns
    -------
    list of Load
        One per skate/ski with a force, left first. Arrays have shape (n, 3), n = rows of ``results``.

    Raises
    ------
    MissingSignalError
        The results hold no force at all (one line naming the columns looked for), or a force without
        what its point of application or direction needs.
    """
    if "time" not in results:
        raise MissingSignalError(f"{where}: results.csv has no 'time' column")
    loads = _blade_loads(results, summary) or _vector_loads(results, summary, where) or _ski_loads(results, summary)
    if not loads:
        model = summary.get("model") or "this model"
        raise MissingSignalError(
            f"{where}: no skate or ski force to export: {model!r} results have none of skate_{{l,r}}_force_lateral "
            "(+ steer, path), skate_{l,r}_force_x/_y/_z, or force_propulsive/lateral/vertical with ankle_x/_y/_z "
            "(export --format trc writes the paths alone)")
    for ld in loads:
        for what, arr in (("force", ld.force), ("point", ld.point), ("torque", ld.torque)):
            bad = ~np.isfinite(arr).all(axis=1)
            if bad.any():
                t = _col(results, "time")[bad]
                raise TrialFormatError(f"{where}: {ld.name} {what} is not finite at {int(bad.sum())} samples "
                                       f"({t.min():.4g}-{t.max():.4g} s); OpenSim cannot apply a NaN load")
    return loads


def point_paths(results: pd.DataFrame, summary: dict, loads=()) -> dict[str, np.ndarray]:
    """Point paths ``{name: (n, 3)}`` (project frame, m) of a result table.

    A point is every ``{p}_x, {p}_y`` pair whose unit (``summary["column_units"]``, else the column
    grammar) is m; ``{p}_z`` is used when present, else z = 0 (planar models: the ice plane; the model
    has no heights). Load points not already among them are added under the load's name.
    """
    from skatesim.columns import unit_of
    units = dict(summary.get("column_units") or {})

    def unit(c):
        if c in units:
            return units[c]
        try:
            return unit_of(c)
        except KeyError:
            return None

    n = len(results)
    out = {}
    for c in results.columns:
        if not c.endswith("_x"):
            continue
        p = c[:-2]
        if f"{p}_y" not in results or unit(c) != "m" or unit(f"{p}_y") != "m":
            continue
        z = _col(results, f"{p}_z") if f"{p}_z" in results and unit(f"{p}_z") == "m" else np.zeros(n)
        out[p] = np.column_stack([_col(results, c), _col(results, f"{p}_y"), z])
    for ld in loads:
        out.setdefault(ld.name, ld.point)
    return out


# ---------------------------------------------------------------- file texts

def _fmt(v: float) -> str:
    return repr(float(v)) if math.isfinite(v) else "NaN"


def mot_columns(loads) -> list[str]:
    """The .mot columns after ``time``, in file order."""
    cols = []
    for ld in loads:
        cols += [f"{ld.name}_force_v{a}" for a in _AXES]
        cols += [f"{ld.name}_force_p{a}" for a in _AXES]
        cols += [f"{ld.name}_torque_{a}" for a in _AXES]
    return cols


def mot_text(time: np.ndarray, loads, name: str = "skate_forces") -> str:
    """OpenSim ``.mot`` text of ``loads`` (converted to OpenSim's axes), tab-separated, full precision.

    Header: ``name``, ``version=1``, ``nRows``, ``nColumns`` (time included), ``inDegrees=no``, then the
    skatesim comment lines (frame, units, sources) and ``endheader``.
    """
    time = np.asarray(time, dtype=float)
    blocks = [time[:, None]]
    for ld in loads:
        blocks += [to_opensim(ld.force), to_opensim(ld.point), to_opensim(ld.torque)]
    data = np.hstack(blocks)
    cols = ["time", *mot_columns(loads)]
    head = [name, "version=1", f"nRows={data.shape[0]}", f"nColumns={data.shape[1]}", "inDegrees=no",
            f"# skatesim export: {OPENSIM_FRAME}; (x, y, z)_opensim = (x, z, -y)_project",
            "# units: force N (force_v*), point m (force_p*, in ground), torque N m"]
    head += [f"# {ld.name}: {ld.how}" for ld in loads]
    head.append("endheader")
    lines = ["\t".join(cols)] + ["\t".join(_fmt(v) for v in row) for row in data]
    return "\n".join(head + lines) + "\n"


def external_loads_xml(loads, datafile: str = "skate_forces.mot", name: str = "skate_loads") -> str:
    """OpenSim ``ExternalLoads`` XML: one ``ExternalForce`` per load, forces and points in ground.

    ``applied_to_body`` is :data:`DEFAULT_BODY` (``calcn_l`` / ``calcn_r``); the identifiers are the
    column prefixes of :func:`mot_text` (``{load}_force_v``, ``{load}_force_p``, ``{load}_torque_``).
    """
    root = ET.Element("OpenSimDocument", Version="40000")
    el = ET.SubElement(root, "ExternalLoads", name=name)
    objs = ET.SubElement(el, "objects")
    for ld in loads:
        f = ET.SubElement(objs, "ExternalForce", name=ld.name)
        for tag, text in (("applied_to_body", ld.body), ("force_expressed_in_body", "ground"),
                          ("point_expressed_in_body", "ground"), ("force_identifier", f"{ld.name}_force_v"),
                          ("point_identifier", f"{ld.name}_force_p"), ("torque_identifier", f"{ld.name}_torque_"),
                          ("data_source_name", datafile)):
            ET.SubElement(f, tag).text = text
    ET.SubElement(el, "groups")
    ET.SubElement(el, "datafile").text = datafile
    ET.indent(root, space="\t")
    return '<?xml version="1.0" encoding="UTF-8" ?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _uniform_rate(time: np.ndarray, where: str) -> float:
    dt = np.diff(time)
    if len(dt) == 0 or not (dt > 0).all():
        raise TrialFormatError(f"{where}: results.csv time must increase and have at least 2 rows")
    med = float(np.median(dt))
    if np.abs(dt - med).max() > 1e-6 * max(med, 1e-12) + 1e-9:
        raise TrialFormatError(f"{where}: results.csv time is not uniform (steps {dt.min():.6g}-{dt.max():.6g} s); "
                               "TRC and C3D need one frame rate")
    # results.csv prints times to 9 significant digits, so 1/step is off by ~1e-9 relative: a rate within
    # 1e-7 of a 6-digit value is that value (149.99999993 -> 150); frame times are then t0 + i / rate.
    rate = 1.0 / med
    nice = float(f"{rate:.6g}")
    return nice if abs(nice - rate) <= 1e-7 * rate else rate


def trc_text(time: np.ndarray, points: dict, name: str = "paths.trc", where: str | None = None) -> str:
    """TRC text of ``points`` (project frame, m) in **mm and OpenSim axes** (x forward, y up, z right)."""
    time = np.asarray(time, dtype=float)
    rate = _uniform_rate(time, where or name)
    labels = list(points)
    n = len(time)
    rate_s = f"{rate:.10g}"
    lines = [f"PathFileType\t4\t(X/Y/Z)\t{name}",
             "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
             f"{rate_s}\t{rate_s}\t{n}\t{len(labels)}\tmm\t{rate_s}\t1\t{n}",
             "Frame#\tTime\t" + "\t".join(f"{lab}\t\t" for lab in labels),
             "\t\t" + "\t".join(f"X{i}\tY{i}\tZ{i}" for i in range(1, len(labels) + 1)),
             ""]
    xyz = [to_opensim(points[lab]) * 1000.0 for lab in labels]
    frame_time = time[0] + np.arange(n) / rate  # on the DataRate grid (TRC readers check it)
    for i in range(n):
        vals = "\t".join(f"{v:.12g}" if math.isfinite(v) else "" for p in xyz for v in p[i])
        lines.append(f"{i + 1}\t{_fmt(frame_time[i])}\t{vals}")
    return "\n".join(lines) + "\n"


def c3d_object(time: np.ndarray, points: dict, loads=(), where: str = "trial.c3d"):
    """An ``ezc3d.c3d`` holding ``points`` (mm, project axes) and the loads as analog channels.

    Analogs (one sample per frame, ``ANALOG:RATE = POINT:RATE``, scale 1, offset 0, project axes):
    ``{load}_force_{x,y,z}`` N, ``{load}_point_{x,y,z}`` m, ``{load}_torque_{x,y,z}`` N m.
    ``SKATESIM:START_TIME`` (s) is the time of the first frame; ``SKATESIM:FRAME`` the axes.
    """
    import ezc3d  # noqa: PLC0415 - a core dependency, imported where it is used

    time = np.asarray(time, dtype=float)
    rate = _uniform_rate(time, where)
    labels = list(points)
    n = len(time)
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [rate]
    c["parameters"]["POINT"]["LABELS"]["value"] = labels
    c["parameters"]["POINT"]["DESCRIPTIONS"]["value"] = [f"{lab} path, {PROJECT_FRAME}" for lab in labels]
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    # the C3D way of saying "z up, x forward" to viewers (Mokka, Visual3D, ezc3d users)
    c.add_parameter("POINT", "X_SCREEN", ["+X"], "x forward")
    c.add_parameter("POINT", "Y_SCREEN", ["+Z"], "z up")
    pts = np.ones((4, len(labels), n))
    for j, lab in enumerate(labels):
        pts[:3, j, :] = np.asarray(points[lab], dtype=float).T * 1000.0
    c["data"]["points"] = pts
    if loads:
        names, units, desc, rows = [], [], [], []
        for ld in loads:
            for what, arr, unit in (("force", ld.force, "N"), ("point", ld.point, "m"), ("torque", ld.torque, "N m")):
                for k, a in enumerate(_AXES):
                    names.append(f"{ld.name}_{what}_{a}")
                    units.append(unit)
                    desc.append(f"{ld.name} {what} {a} ({PROJECT_FRAME})")
                    rows.append(arr[:, k])
        c["parameters"]["ANALOG"]["RATE"]["value"] = [rate]
        c["parameters"]["ANALOG"]["LABELS"]["value"] = names
        c["parameters"]["ANALOG"]["DESCRIPTIONS"]["value"] = desc
        c["parameters"]["ANALOG"]["UNITS"]["value"] = units
        c["data"]["analogs"] = np.asarray(rows, dtype=float)[None, :, :]
    c.add_parameter("SKATESIM", "START_TIME", [float(time[0])], "time of the first frame, s")
    c.add_parameter("SKATESIM", "FRAME", [PROJECT_FRAME], "axes of points and analogs")
    return c


# ---------------------------------------------------------------- the folder-level export

def _read_results(results_dir: Path):
    if not results_dir.is_dir():
        raise OutputError(f"{results_dir}: not a results folder (give the --out folder of 'skatesim analyze')")
    csv, js = results_dir / "results.csv", results_dir / "summary.json"
    if not csv.is_file():
        other = sorted(p.name for p in results_dir.glob("*.csv"))
        hint = (f" (it has {', '.join(other)}: a result without paths and forces, e.g. a glide)"
                if other else " (give the --out folder of 'skatesim analyze')")
        raise MissingSignalError(f"{results_dir}: no results.csv to export{hint}")
    try:
        results = pd.read_csv(csv)
    except (ValueError, pd.errors.ParserError) as exc:
        raise TrialFormatError(f"{csv}: not a readable CSV ({exc})") from None
    summary = {}
    if js.is_file():
        try:
            summary = json.loads(js.read_text(encoding="utf-8"))
        except (ValueError, UnicodeDecodeError) as exc:
            raise TrialFormatError(f"{js}: not readable JSON ({exc})") from None
    return results, summary


def export_results(results_dir, formats=FORMATS, out=None) -> list[Path]:
    """Write lab formats of an existing results folder.

    Parameters
    ----------
    results_dir : path-like
        A folder with ``results.csv`` and ``summary.json`` (``skatesim analyze --out``).
    formats : str or iterable of str
        Any of ``"mot"`` (``skate_forces.mot`` + ``external_loads.xml``), ``"trc"`` (``paths.trc``),
        ``"c3d"`` (``trial.c3d``); a comma-separated string is accepted.
    out : path-like, optional
        Output folder (default: ``results_dir``). Files are written all or nothing; other files in it stay.

    Returns
    -------
    list of Path
        The files written, in format order.

    Raises
    ------
    ParameterError
        An unknown format.
    MissingSignalError
        No results.csv, or (mot) no force in the results.
    """
    formats = parse_formats(formats)
    results_dir = Path(results_dir)
    out = Path(out) if out is not None else results_dir
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: is a file; give a folder for the exports")
    results, summary = _read_results(results_dir)
    where = str(results_dir)
    if "time" in results:
        # A row repeated at the same time is an event (ski-leg-forward's touch-down: the state before
        # and after the impact); files with one frame per time keep the state after it.
        t = _col(results, "time")
        keep = np.append(np.diff(t) != 0, True)
        results = results.loc[keep].reset_index(drop=True)
    time = _col(results, "time") if "time" in results else None
    if time is None:
        raise MissingSignalError(f"{where}: results.csv has no 'time' column")
    try:
        loads = loads_from_results(results, summary, where=where)
    except MissingSignalError:
        if "mot" in formats:
            raise
        loads = []  # trc/c3d: the paths alone
    points = point_paths(results, summary, loads)
    if not points and ("trc" in formats or "c3d" in formats):
        raise MissingSignalError(f"{where}: results.csv has no point path ({{p}}_x, {{p}}_y in m) to write as markers")
    texts: dict[str, str] = {}
    if "mot" in formats:
        texts["skate_forces.mot"] = mot_text(time, loads, name="skate_forces")
        texts["external_loads.xml"] = external_loads_xml(loads, datafile="skate_forces.mot")
    if "trc" in formats:
        texts["paths.trc"] = trc_text(time, points, name="paths.trc", where=where)
    c3d = c3d_object(time, points, loads, where=where) if "c3d" in formats else None
    written = []
    with atomic_output_dir(out) as stage:
        for fmt in formats:
            for fname in FILES[fmt]:
                if fname in texts:
                    (stage / fname).write_text(texts[fname], encoding="utf-8", newline="\n")
                else:
                    c3d.write(str(stage / fname))
                written.append(out / fname)
    return written
