"""Force platforms of a C3D file: force, centre of pressure and free moment of each plate.

:func:`plate_signals` computes, for the ``FORCE_PLATFORM`` types 1 to 4 of
the C3D format (c3d.org, "The C3D File Format User Guide", force platform
chapter), at the analog rate and in SI units:

``plate{k}_force_{x,y,z}`` (N)
    The ground reaction force on plate ``k`` (1-based, file order): the
    force the plate exerts on the subject as the plates' channel convention
    gives it (z up and about body weight for a subject standing still, as in
    the c3d.org and ezc3d samples), in the lab axes of the file (then the
    project frame if one was asked).
``plate{k}_cop_{x,y,z}`` (m)
    The centre of pressure on the plate's surface, in lab coordinates. NaN
    where the plate-normal force is below :data:`COP_THRESHOLD_N` (10 N):
    there the CoP is a ratio of noise.
``plate{k}_moment_{x,y,z}`` (N m)
    The **free moment about the centre of pressure** (``M_c - r_cop x F``,
    the moment left when the force is applied at the CoP; OpenSim's GRF
    "torque" convention), lab axes. NaN where the CoP is NaN (plate-normal force below the threshold).

How the channels are combined (plate coordinates, then rotated):

Type 1
    channels Fx, Fy, Fz, CoPx, CoPy, Tz: the CoP is given (relative to the
    plate centre), the free moment is (0, 0, Tz).
Type 2
    Fx, Fy, Fz, Mx, My, Mz about the transducer origin; ``ORIGIN`` is the
    vector from that origin to the centre of the plate surface, so the
    moment about the centre is ``M + F x ORIGIN``.
Type 3 (Kistler, 8 channels)
    fx12, fx34, fy14, fy23, fz1..fz4 with ``ORIGIN = (a, b, az0)``:
    ``F = (fx12+fx34, fy14+fy23, sum fz)``,
    ``Mx = b (fz1+fz2-fz3-fz4)``, ``My = a (-fz1+fz2+fz3-fz4)``,
    ``Mz = b (fx34-fx12) + a (fy14-fy23)``, then ``+ F x (0, 0, az0)``;
    the CoP is corrected with ``FORCE_PLATFORM:FPCOPPOLY`` when present
    (Kistler's polynomial, as ezc3d 1.7 applies it, in mm).
Type 4
    as type 2 after multiplying the six channels (as stored) by
    ``CAL_MATRIX`` (``value[i, j]`` is row i, column j, as ezc3d 1.7 reads it);
    the products take the units of channels 1-3 (force) and 4-6 (moment).

For types 2 to 4 the CoP is ``(-My/Fz, Mx/Fz, 0)`` from the moment about
the surface centre. The plate axes come from ``CORNERS`` (x = c1 -> c0...
precisely ``x ∥ c0 - c1``, ``y ∥ c0 - c3``, ``z = x × y``), the plate centre
is the mean of the corners; this is ezc3d 1.7's convention, and the results
agree with ezc3d's ``extract_forceplat_data`` (tests/test_c3d_real_files.py).
An ``ORIGIN`` with a positive z is taken as given from the other end and
negated (ezc3d's convention; the C3D guide's z is below the surface,
negative); for type 3 only its z is. ``FORCE_PLATFORM:ZERO`` (baseline
frames) is neither read nor applied: the channels are used as the file
stores them.

Units: each channel's ``ANALOG:UNITS`` (force: N, kN; moment: N mm, N m;
length: mm, cm, m); a unit not recognised is taken as N, N x the point unit
or the point unit with a warning. ``CORNERS`` and ``ORIGIN`` are in the
point unit.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

__all__ = ["plate_signals", "COP_THRESHOLD_N", "MOMENT_CONVENTION", "SUPPORTED_TYPES"]

#: Plate-normal force below which the CoP and free moment are NaN, N.
COP_THRESHOLD_N = 10.0
#: What ``plate{k}_moment_*`` is, for ``info`` and metadata.
MOMENT_CONVENTION = ("free moment about the centre of pressure (M_centre - r_cop x F), "
                     "lab axes; NaN where the CoP is undefined (plate-normal force below the threshold)")
SUPPORTED_TYPES = (1, 2, 3, 4)

_FORCE = {"n": 1.0, "nt": 1.0, "newton": 1.0, "newtons": 1.0, "kn": 1000.0}
_MOMENT = {"nmm": 1e-3, "ntmm": 1e-3, "n.mm": 1e-3, "n*mm": 1e-3, "n mm": 1e-3,
           "nm": 1.0, "n.m": 1.0, "n*m": 1.0, "n m": 1.0, "ntm": 1.0}
_LENGTH = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}
# channel roles per type: f force, m moment, l length
_ROLES = {1: "fffllm", 2: "fffmmm", 3: "ffffffff", 4: "fffmmm"}


def _values(group, name):
    p = group.get(name) if isinstance(group, Mapping) else None
    if not isinstance(p, Mapping) or "value" not in p:
        return None
    return p["value"]


def _channel_factor(unit: str, role: str, point_factor: float) -> tuple[float, bool]:
    """SI factor of one channel and whether its unit was recognised."""
    u = unit.strip().lower()
    table = {"f": _FORCE, "m": _MOMENT, "l": _LENGTH}[role]
    if u in table:
        return table[u], True
    return {"f": 1.0, "m": point_factor, "l": point_factor}[role], False


def _plate_axes(corners: np.ndarray) -> np.ndarray:
    """Rotation R (3, 3), columns = plate axes in lab coordinates (ezc3d's convention)."""
    x = corners[0] - corners[1]
    y = corners[0] - corners[3]
    z = np.cross(x, y)
    y = np.cross(z, x)
    R = np.stack([x / np.linalg.norm(x), y / np.linalg.norm(y), z / np.linalg.norm(z)], axis=1)
    if not np.all(np.isfinite(R)):
        raise ValueError("degenerate CORNERS (two corners coincide)")
    return R


def plate_signals(params: dict, analogs: np.ndarray, analog_units: list[str],
                  point_factor: float, P: np.ndarray, *,
                  threshold: float = COP_THRESHOLD_N) -> tuple[dict, list[dict], list[str]]:
    """Force, CoP and free moment of every plate of the ``FORCE_PLATFORM`` group.

    Parameters
    ----------
    params : dict
        ezc3d's ``c3d["parameters"]``.
    analogs : ndarray, shape (C, N)
        Analog channels as ezc3d returns them (``(raw - OFFSET) * SCALE *
        GEN_SCALE``, file units), N samples at the analog rate.
    analog_units : list of str, length C
        ``ANALOG:UNITS`` of each channel.
    point_factor : float
        Metres per point unit (``CORNERS``, ``ORIGIN``).
    P : ndarray, shape (3, 3)
        File axes -> output axes (identity for the file's axes).
    threshold : float
        Plate-normal force (N) below which CoP and moment are NaN.

    Returns
    -------
    signals : dict of str to ndarray, each shape (N,)
        ``plate{k}_force_{x,y,z}`` (N), ``plate{k}_cop_{x,y,z}`` (m),
        ``plate{k}_moment_{x,y,z}`` (N m) for each plate that could be computed.
    plates : list of dict
        Per plate of ``FORCE_PLATFORM:USED``: ``plate`` (1-based), ``type``,
        ``channels`` (1-based), ``centre`` (m, output axes), ``origin`` (file
        units, as used), ``computed`` (bool), ``reason`` (if not),
        ``samples_below_threshold``.
    warnings : list of str
    """
    fp = params.get("FORCE_PLATFORM") if isinstance(params, Mapping) else None
    warnings: list[str] = []
    if not isinstance(fp, Mapping):
        return {}, [], warnings
    used = _values(fp, "USED")
    n_used = int(np.ravel(used)[0]) if used is not None and np.size(used) else 0
    if n_used <= 0:
        return {}, [], warnings
    analogs = np.asarray(analogs, dtype=float)
    n_ch = analogs.shape[0] if analogs.ndim == 2 else 0
    types = np.ravel(np.asarray(_values(fp, "TYPE") if _values(fp, "TYPE") is not None else []))
    channel = np.asarray(_values(fp, "CHANNEL") if _values(fp, "CHANNEL") is not None else [])
    corners = np.asarray(_values(fp, "CORNERS") if _values(fp, "CORNERS") is not None else [],
                         dtype=float)
    origin = np.asarray(_values(fp, "ORIGIN") if _values(fp, "ORIGIN") is not None else [],
                        dtype=float)
    cal = _values(fp, "CAL_MATRIX")
    cal = np.asarray(cal if cal is not None else [], dtype=float)
    poly = _values(fp, "FPCOPPOLY")
    poly = np.ravel(np.asarray(poly if poly is not None else [], dtype=float), order="F")
    signals: dict[str, np.ndarray] = {}
    plates: list[dict] = []
    for k in range(n_used):
        rec: dict = {"plate": k + 1, "computed": False}
        plates.append(rec)
        try:
            if k >= types.size:
                raise ValueError(f"FORCE_PLATFORM:TYPE has {types.size} value(s)")
            ptype = int(types[k])
            rec["type"] = ptype
            if ptype not in SUPPORTED_TYPES:
                raise ValueError(f"type {ptype} is not supported (types 1-4 are)")
            roles = _ROLES[ptype]
            if channel.ndim != 2 or channel.shape[1] <= k or channel.shape[0] < len(roles):
                raise ValueError(f"FORCE_PLATFORM:CHANNEL has shape {channel.shape}, "
                                 f"{len(roles)} channels are needed")
            chans = [int(c) for c in channel[:len(roles), k]]
            rec["channels"] = chans
            bad = [c for c in chans if not 1 <= c <= n_ch]
            if bad:
                raise ValueError(f"CHANNEL names analog channel(s) {bad}, the file has {n_ch}")
            if corners.ndim != 3 or corners.shape[:2] != (3, 4) or corners.shape[2] <= k:
                raise ValueError(f"FORCE_PLATFORM:CORNERS has shape {corners.shape}")
            if origin.ndim != 2 or origin.shape[0] != 3 or origin.shape[1] <= k:
                raise ValueError(f"FORCE_PLATFORM:ORIGIN has shape {origin.shape}")
            cor = corners[:, :, k].T * point_factor  # (4, 3) m, file axes
            o = origin[:, k].astype(float).copy()
            if ptype == 1:
                o[:2] = 0.0
            if o[2] > 0:
                if ptype == 3:
                    o[2] = -o[2]
                else:
                    o = -o
            rec["origin"] = o.tolist()
            o = o * point_factor
            ch = np.empty((len(roles), analogs.shape[1]))
            factors = np.empty(len(roles))
            unknown = []
            for i, (c, role) in enumerate(zip(chans, roles)):
                unit = analog_units[c - 1] if c - 1 < len(analog_units) else ""
                factors[i], known = _channel_factor(unit, role, point_factor)
                if not known:
                    unknown.append(f"{c} ({unit.strip() or 'no unit'})")
                ch[i] = analogs[c - 1]
            if ptype == 4:
                # CAL_MATRIX acts on the channels as stored; its results are in the units
                # of the channels (force, moment)
                if cal.ndim != 3 or cal.shape[:2] != (6, 6) or cal.shape[2] <= k:
                    raise ValueError(f"FORCE_PLATFORM:CAL_MATRIX has shape {cal.shape}, type 4 "
                                     "needs 6 x 6 per plate")
                # ezc3d 1.7 reads row i, column j from value[i, j] (C3D dimension order,
                # first index fastest); follow it so that both agree.
                ch = cal[:, :, k] @ ch
            ch = ch * factors[:, None]
            if unknown:
                warnings.append(
                    f"force plate {k + 1}: analog channel(s) {', '.join(unknown)} have no force, "
                    "moment or length unit; taken as N, N x point unit, point unit")
            R = _plate_axes(cor)
            centre = cor.mean(axis=0)
            with np.errstate(all="ignore"):  # CoP = M / Fz is inf/NaN where Fz ~ 0: masked below
                F, T, cop = _plate_frame(ptype, ch, o, cal, k, poly[12 * k:12 * (k + 1)])
            fz = F[2]
            low = ~(np.abs(fz) >= threshold)
            cop[:, low] = np.nan
            T[:, low] = np.nan
            F_lab = P @ (R @ F)
            cop_lab = P @ (R @ cop + centre[:, None])
            T_lab = P @ (R @ T)
            for name, arr in (("force", F_lab), ("cop", cop_lab), ("moment", T_lab)):
                for j, ax in enumerate("xyz"):
                    signals[f"plate{k + 1}_{name}_{ax}"] = arr[j]
            rec.update(computed=True, centre=(P @ centre).tolist(),
                       samples_below_threshold=int(low.sum()))
        except (ValueError, IndexError, TypeError, np.linalg.LinAlgError) as exc:
            rec["reason"] = str(exc)
            warnings.append(f"force plate {k + 1} left out: {exc}")
    return signals, plates, warnings


def _plate_frame(ptype, ch, o, cal, k, poly):
    """Force (3, N), free moment about the CoP (3, N) and CoP (3, N), plate coordinates, SI."""
    n = ch.shape[1]
    if ptype == 1:
        F = ch[0:3]
        cop = np.vstack([ch[3], ch[4], np.zeros(n)])
        T = np.vstack([np.zeros(n), np.zeros(n), ch[5]])
        return F, T, cop
    if ptype == 3:
        a, b, z0 = o
        F = np.vstack([ch[0] + ch[1], ch[2] + ch[3], ch[4] + ch[5] + ch[6] + ch[7]])
        M = np.vstack([b * (ch[4] + ch[5] - ch[6] - ch[7]),
                       a * (ch[5] + ch[6] - ch[4] - ch[7]),
                       b * (ch[1] - ch[0]) + a * (ch[2] - ch[3])])
        M = M + np.cross(F.T, np.array([0.0, 0.0, z0])).T
    else:
        F, M0 = ch[0:3], ch[3:6]  # type 4: already multiplied by CAL_MATRIX
        M = M0 + np.cross(F.T, o).T
    cx = -M[1] / F[2]
    cy = M[0] / F[2]
    if ptype == 3 and poly.size == 12 and np.any(poly != 0):
        # Kistler's CoP correction (ezc3d 1.7, after BMClab's notebook), coordinates in mm.
        xm, ym = cx * 1000.0, cy * 1000.0
        p = poly
        dx = ((p[0] * ym**4 + p[1] * ym**2 + p[2]) * xm**3
              + (p[3] * ym**4 + p[4] * ym**2 + p[5]) * xm)
        dy = ((p[6] * xm**4 + p[7] * xm**2 + p[8]) * ym**3
              + (p[9] * xm**4 + p[10] * xm**2 + p[11]) * ym)
        cx = (xm - dx) / 1000.0
        cy = (ym - dy) / 1000.0
    cop = np.vstack([cx, cy, np.zeros(n)])
    T = M - np.cross(cop.T, F.T).T
    return F, T, cop
