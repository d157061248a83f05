"""The 15-segment body model of Zhu et al. (Table 5): segment COMs and masses.

Zhu et al. reduce the skater to 15 rigid segments (after Hanavan) and put
each segment's centre of mass (COM) at a fixed combination of the 33
keypoints (:data:`~skatesim.kinematics.keypoints.KEYPOINTS`); the whole-body
COM is the mass-weighted mean of the segment COMs (eq. 10)::

    COM = sum_i m_i D_i / sum_i m_i

COM rules (Table 5, ``P_i`` = keypoint ``i``, project frame, m):

============  =====================================================
segment       COM
============  =====================================================
head          nose (``P_14``)
torso         ``0.5 (neck + 0.5 (r_hip + l_hip))``
pelvis        ``0.5 (r_hip + l_hip) - 0.1477 m`` vertically
thigh         ``hip + 0.42 (knee - hip)``
shank         ``knee + 0.45 (ankle - knee)``
foot          mean of big toe, little toe and heel
upper arm     mid-point of shoulder and elbow
forearm       mid-point of elbow and wrist
hand          wrist
============  =====================================================

The torso expression of Table 5 is garbled in the source text; the reading
above (half-way between the neck and the mid-hip point) is the only one the
fragments fit. The pelvis offset ``(0, 0.1477, 0)`` is along the paper's
vertical y axis, i.e. ``-0.1477 m`` along project z, fixed in the global frame
(it does not turn with the pelvis), as printed.

Each rule is stored as weights over keypoints plus a constant offset, so all
COMs are one matrix product: ``D = W @ P + offset``.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from importlib import resources
from types import MappingProxyType
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike

from skatesim.errors import ParameterError
from skatesim.kinematics.keypoints import KEYPOINT_INDEX, KEYPOINTS

__all__ = [
    "Segment",
    "SEGMENTS",
    "SEGMENT_NAMES",
    "MASS_TABLES",
    "ZHU_MASSES",
    "PELVIS_DROP",
    "TORSO_SHARE",
    "segment_masses",
    "segment_coms",
    "whole_body_com",
    "de_leva_table",
]

#: Vertical distance (m) from the mid-hip point down to the pelvis COM (Table 5).
PELVIS_DROP = 0.1477


@dataclass(frozen=True)
class Segment:
    """One body segment: its name and COM rule.

    Parameters
    ----------
    name : str
        Segment name, e.g. ``"thigh_r"``.
    weights : mapping of str to float
        Keypoint name -> weight; the COM is ``sum_k w_k P_k + offset``. The
        weights sum to 1 (so the COM moves with the body).
    offset : tuple of 3 floats
        Constant offset in the project frame, m.
    """

    name: str
    weights: Mapping[str, float]
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)


def _seg(name, weights, offset=(0.0, 0.0, 0.0)) -> Segment:
    return Segment(name, MappingProxyType(dict(weights)), tuple(float(v) for v in offset))


def _limbs(side: str) -> dict[str, dict[str, float]]:
    s = side
    return {
        "thigh": {f"{s}_hip": 0.58, f"{s}_knee": 0.42},
        "shank": {f"{s}_knee": 0.55, f"{s}_ankle": 0.45},
        "foot": {f"{s}_big_toe": 1 / 3, f"{s}_little_toe": 1 / 3, f"{s}_heel": 1 / 3},
        "upper_arm": {f"{s}_shoulder": 0.5, f"{s}_elbow": 0.5},
        "forearm": {f"{s}_elbow": 0.5, f"{s}_wrist": 0.5},
        "hand": {f"{s}_wrist": 1.0},
    }


_R, _L = _limbs("r"), _limbs("l")

#: The 15 segments in Table 5 order (numbers 1-15).
SEGMENTS: tuple[Segment, ...] = (
    _seg("head", {"nose": 1.0}),
    _seg("torso", {"neck": 0.5, "r_hip": 0.25, "l_hip": 0.25}),
    _seg("pelvis", {"r_hip": 0.5, "l_hip": 0.5}, (0.0, 0.0, -PELVIS_DROP)),
    _seg("thigh_r", _R["thigh"]),
    _seg("thigh_l", _L["thigh"]),
    _seg("shank_r", _R["shank"]),
    _seg("shank_l", _L["shank"]),
    _seg("foot_r", _R["foot"]),
    _seg("foot_l", _L["foot"]),
    _seg("upper_arm_r", _R["upper_arm"]),
    _seg("upper_arm_l", _L["upper_arm"]),
    _seg("forearm_r", _R["forearm"]),
    _seg("forearm_l", _L["forearm"]),
    _seg("hand_r", _R["hand"]),
    _seg("hand_l", _L["hand"]),
)

#: Segment names in :data:`SEGMENTS` order.
SEGMENT_NAMES: tuple[str, ...] = tuple(s.name for s in SEGMENTS)

# (15, 33) weight matrix and (15, 3) offsets of the COM rules
_W = np.zeros((len(SEGMENTS), len(KEYPOINTS)))
for _i, _s in enumerate(SEGMENTS):
    for _k, _w in _s.weights.items():
        _W[_i, KEYPOINT_INDEX[_k]] = _w
_OFFSET = np.array([s.offset for s in SEGMENTS])
_W.setflags(write=False)
_OFFSET.setflags(write=False)

#: Table 5 segment masses (kg) of participants A (80 kg) and B (78 kg), SEGMENTS order.
#: They sum to 72.767 kg (A) and 68.575 kg (B), i.e. 91 % and 88 % of the body
#: masses of Table 2; eq. 10 divides by the sum, so the COM does not depend on that.
ZHU_MASSES: Mapping[str, tuple[float, ...]] = MappingProxyType({
    "zhu-a": (6.014, 11.991, 18.882, 10.131, 10.131, 3.198, 3.198, 0.977, 0.977,
              2.017, 2.017, 1.105, 1.105, 0.512, 0.512),
    "zhu-b": (5.850, 11.347, 17.798, 9.539, 9.539, 2.962, 2.962, 0.925, 0.925,
              1.893, 1.893, 0.987, 0.987, 0.484, 0.484),
})

#: Share of de Leva's single trunk mass given to the torso (the rest is the
#: pelvis): participant A's Table 5 proportion 11.991 / (11.991 + 18.882).
TORSO_SHARE = 11.991 / (11.991 + 18.882)

#: Accepted values of ``table`` in :func:`segment_masses`.
MASS_TABLES = ("de-leva", "zhu-a", "zhu-b")

# de Leva segment of each of the 15 segments (trunk is split, see TORSO_SHARE)
_DE_LEVA_OF = {
    "head": "head", "torso": "trunk", "pelvis": "trunk",
    "thigh": "thigh", "shank": "shank", "foot": "foot",
    "upper_arm": "upper_arm", "forearm": "forearm", "hand": "hand",
}
_DE_LEVA_FILE = "de_leva_1996_segments.csv"


def de_leva_table() -> dict[str, dict[str, float]]:
    """de Leva (1996, Table 4) segment parameters shipped with skatesim.

    Returns
    -------
    dict of str to dict
        Segment (``head``, ``trunk``, ``upper_arm``, ``forearm``, ``hand``,
        ``thigh``, ``shank``, ``foot``) -> ``{"mass_fraction_male": ...,
        "mass_fraction_female": ..., "com_from_proximal_male": ...,
        "com_from_proximal_female": ...}`` (fractions of body mass and of
        segment length). Limbs are listed once and occur twice in the body.
    """
    ref = resources.files("skatesim") / "data" / "reference" / _DE_LEVA_FILE
    text = ref.read_text(encoding="utf-8")
    out = {}
    for row in csv.DictReader(io.StringIO(text)):
        out[row["segment"]] = {k: float(v) for k, v in row.items()
                               if k.startswith(("mass_", "com_"))}
    return out


def segment_masses(body_mass: float | None = None, table: str = "de-leva",
                   sex: str = "male") -> np.ndarray:
    """Masses of the 15 segments.

    Parameters
    ----------
    body_mass : float, optional
        Athlete mass, kg. Required for ``table="de-leva"``; ignored by the
        ``zhu-*`` tables, which are absolute.
    table : {"de-leva", "zhu-a", "zhu-b"}, default "de-leva"
        ``"de-leva"``: de Leva (1996) mass fractions scaled by `body_mass`.
        De Leva has one trunk segment; it is split between torso and pelvis
        in participant A's Table 5 proportion (:data:`TORSO_SHARE`,
        11.991 : 18.882), because Table 5 splits the trunk that way and de
        Leva's own three-part trunk does not match Table 5's COM rules.
        ``"zhu-a"`` / ``"zhu-b"``: Table 5 masses of participants A / B (kg).
    sex : {"male", "female"}, default "male"
        Which de Leva fractions to use.

    Returns
    -------
    ndarray, shape (15,)
        Segment masses in kg, :data:`SEGMENTS` order. For ``"de-leva"`` they
        sum to `body_mass` (the fractions sum to 1).

    Raises
    ------
    ParameterError
        Unknown `table` or `sex`; missing or non-positive `body_mass` for
        ``"de-leva"``.
    """
    key = str(table).strip().lower().replace("_", "-")
    if key in ZHU_MASSES:
        return np.array(ZHU_MASSES[key], dtype=float)
    if key != "de-leva":
        raise ParameterError(
            f"unknown segment mass table {table!r}; choose one of {', '.join(MASS_TABLES)}"
        )
    sx = str(sex).strip().lower()
    if sx not in ("male", "female"):
        raise ParameterError(f"sex must be 'male' or 'female' for the de Leva table, got {sex!r}")
    ok = (isinstance(body_mass, (int, float)) and not isinstance(body_mass, bool)
          and np.isfinite(body_mass) and body_mass > 0)
    if not ok:
        raise ParameterError(
            f"body_mass must be a positive mass in kg for the de Leva table, got {body_mass!r}; "
            "give the athlete's mass (e.g. the trial's metadata['mass']) or use table='zhu-a'"
        )
    fractions = de_leva_table()
    col = f"mass_fraction_{sx}"
    out = np.empty(len(SEGMENTS))
    for i, name in enumerate(SEGMENT_NAMES):
        base = name[:-2] if name.endswith(("_l", "_r")) else name
        f = fractions[_DE_LEVA_OF[base]][col]
        if name == "torso":
            f *= TORSO_SHARE
        elif name == "pelvis":
            f *= 1.0 - TORSO_SHARE
        out[i] = f * body_mass
    return out


def _points(points: ArrayLike) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim < 2 or p.shape[-2:] != (len(KEYPOINTS), 3):
        raise ParameterError(
            f"points must have shape (N, {len(KEYPOINTS)}, 3) (all keypoints in KEYPOINTS "
            f"order, x y z in m), got shape {p.shape}; build it with keypoint_array(trial)"
        )
    return p


def segment_coms(points: ArrayLike) -> np.ndarray:
    """COM of each of the 15 segments (Table 5 rules).

    Parameters
    ----------
    points : array_like, shape (N, 33, 3)
        Keypoints in :data:`~skatesim.kinematics.keypoints.KEYPOINTS` order,
        project frame, m (any leading shape ``(..., 33, 3)`` works).

    Returns
    -------
    ndarray, shape (N, 15, 3)
        Segment COMs in :data:`SEGMENTS` order, project frame, m.

    Raises
    ------
    ParameterError
        If `points` does not have shape ``(..., 33, 3)``.
    """
    p = _points(points)
    return np.einsum("sk,...kd->...sd", _W, p) + _OFFSET


def whole_body_com(points: ArrayLike, masses: ArrayLike) -> np.ndarray:
    """Whole-body COM, eq. 10: mass-weighted mean of the segment COMs.

    Parameters
    ----------
    points : array_like, shape (N, 33, 3)
        Keypoints in ``KEYPOINTS`` order, project frame, m.
    masses : array_like, shape (15,)
        Segment masses in kg, :data:`SEGMENTS` order (:func:`segment_masses`).
        Only their proportions matter.

    Returns
    -------
    ndarray, shape (N, 3)
        Body COM, project frame, m.

    Raises
    ------
    ParameterError
        Wrong shapes, or masses negative, non-finite or all zero.
    """
    m = np.asarray(masses, dtype=np.float64)
    if m.shape != (len(SEGMENTS),):
        raise ParameterError(
            f"masses must have shape ({len(SEGMENTS)},) (one per segment, SEGMENTS order), "
            f"got shape {m.shape}; use segment_masses(...)"
        )
    if not np.all(np.isfinite(m)) or np.any(m < 0) or m.sum() <= 0:
        raise ParameterError(
            f"segment masses must be finite, non-negative and not all zero, got {m.tolist()}"
        )
    coms = segment_coms(points)
    return np.einsum("s,...sd->...d", m / m.sum(), coms)
