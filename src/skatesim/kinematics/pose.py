"""Pose angles from the 33 keypoints (Zhu et al.): steer, lean, knee and trunk angles.

All inputs are keypoints in the project frame (x forward, y left, z up, m),
all outputs are radians, per sample:

steer ``psi`` (``skate_l_steer``, ``skate_r_steer``)
    Heading of the blade in the horizontal plane, from ``blade_back`` to
    ``blade_front``, measured from +x, counter-clockwise positive (about +z),
    wrapped to (-pi, pi]. The project convention: an outward-pointing left
    skate has ``psi > 0``, an outward-pointing right skate ``psi < 0``. The
    paper's steer ``theta`` (Fig. 13B) is positive *outward* on both skates:
    ``theta = +psi`` (left), ``-psi`` (right); see :func:`paper_steer`.
lean (``skate_l_lean``, ``skate_r_lean``)
    Tilt of the foot plane (big toe, little toe, heel) about the blade's long
    axis, 0 upright, positive toward the athlete's midline (medial, Fig.
    13A), in (-pi, pi]. The upward foot-plane normal ``n`` is projected on the
    vertical plane across the blade; ``lean = atan2(n . m, n . z)`` with
    ``m`` the horizontal medial direction: the blade heading turned 90°
    clockwise for the left skate, counter-clockwise for the right.
knee angle (``knee_l_angle``, ``knee_r_angle``)
    Angle at the knee between thigh (knee -> hip) and shank (knee -> ankle),
    in [0, pi]; pi for a straight leg.
trunk angle (``trunk_angle``)
    Angle between the trunk (mid-hip -> neck) and the horizontal plane, in
    [-pi/2, pi/2]; pi/2 upright, 0 lying forward flat.

Degenerate geometry (coincident blade points, collinear foot points, zero
length thigh, shank or trunk) has no angle and raises
:class:`~skatesim.errors.TrialFormatError` naming the samples.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from skatesim.errors import ParameterError, TrialFormatError
from skatesim.kinematics.keypoints import KEYPOINT_INDEX, KEYPOINTS

__all__ = [
    "POSE_ANGLES",
    "blade_heading",
    "paper_steer",
    "steer_from_paper",
    "foot_normal",
    "lean_angle",
    "joint_angle",
    "knee_angle",
    "trunk_angle",
    "pose_angles",
]

#: Keys of :func:`pose_angles`, which are also trial column names.
POSE_ANGLES = (
    "skate_l_steer", "skate_r_steer", "skate_l_lean", "skate_r_lean",
    "knee_l_angle", "knee_r_angle", "trunk_angle",
)

_SIDES = ("l", "r")
# lengths below this (m) are treated as coincident points: no direction
_TINY = 1e-9
_FEW = 5


def _side(side: str) -> str:
    s = str(side).strip().lower()
    s = {"left": "l", "right": "r"}.get(s, s)
    if s not in _SIDES:
        raise ParameterError(f"side must be 'l' or 'r' (left / right skate), got {side!r}")
    return s


def _xyz(a: ArrayLike, what: str) -> np.ndarray:
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim < 1 or arr.shape[-1] != 3:
        raise ParameterError(f"{what} must have shape (N, 3) (x, y, z in m), got shape {arr.shape}")
    return arr


def _degenerate(mask: np.ndarray, what: str) -> None:
    idx = np.flatnonzero(np.ravel(mask))
    if idx.size:
        shown = ", ".join(str(int(i)) for i in idx[:_FEW])
        more = f" ({idx.size} in total)" if idx.size > _FEW else ""
        raise TrialFormatError(
            f"{what} at sample index {shown}{more}; the keypoints coincide or are collinear "
            "there, so the angle is undefined: clean those samples of the keypoint tracks"
        )


def blade_heading(back: ArrayLike, front: ArrayLike) -> np.ndarray:
    """Steer ``psi``: heading of the blade from its back to its front point.

    Parameters
    ----------
    back, front : array_like, shape (N, 3)
        Blade back and front points, project frame, m.

    Returns
    -------
    ndarray, shape (N,)
        ``atan2(dy, dx)`` of ``front - back``, rad, from +x counter-clockwise
        positive, in (-pi, pi] (not unwrapped).

    Raises
    ------
    TrialFormatError
        Where the two points coincide in the horizontal plane.
    """
    d = _xyz(front, "front") - _xyz(back, "back")
    _degenerate(np.hypot(d[..., 0], d[..., 1]) < _TINY,
                "blade back and front points have no horizontal separation")
    return np.arctan2(d[..., 1], d[..., 0])


def paper_steer(psi: ArrayLike, side: str) -> np.ndarray:
    """Paper steer ``theta`` (Zhu et al. Fig. 13B) from the project steer ``psi``.

    ``theta`` is positive away from the medial side (toes out) on both
    skates: ``theta = psi`` for the left skate, ``-psi`` for the right.

    Parameters
    ----------
    psi : array_like, shape (N,)
        Project steer, rad (counter-clockwise from +x).
    side : {"l", "r"}

    Returns
    -------
    ndarray, shape (N,)
        ``theta``, rad.
    """
    s = _side(side)
    psi = np.asarray(psi, dtype=np.float64)
    return psi.copy() if s == "l" else -psi


def steer_from_paper(theta: ArrayLike, side: str) -> np.ndarray:
    """Project steer ``psi`` from the paper's ``theta``; inverse of :func:`paper_steer`."""
    return paper_steer(theta, side)  # the map is its own inverse


def foot_normal(big_toe: ArrayLike, little_toe: ArrayLike, heel: ArrayLike) -> np.ndarray:
    """Unit normal of the foot plane through three foot points, pointing up.

    Parameters
    ----------
    big_toe, little_toe, heel : array_like, shape (N, 3)
        Project frame, m.

    Returns
    -------
    ndarray, shape (N, 3)
        Unit normal with ``n_z >= 0`` (the winding of the three points
        differs between feet, so the sign is fixed by pointing it up).

    Raises
    ------
    TrialFormatError
        Where the three points are (nearly) collinear.
    """
    h = _xyz(heel, "heel")
    n = np.cross(_xyz(big_toe, "big_toe") - h, _xyz(little_toe, "little_toe") - h)
    length = np.linalg.norm(n, axis=-1)
    _degenerate(length < _TINY, "foot points (big toe, little toe, heel) span no plane")
    n = n / length[..., None]
    return np.where(n[..., 2:3] < 0, -n, n)


def lean_angle(normal: ArrayLike, psi: ArrayLike, side: str) -> np.ndarray:
    """Lean: tilt of the foot-plane normal about the blade axis, medial positive.

    Parameters
    ----------
    normal : array_like, shape (N, 3)
        Upward foot-plane normal (:func:`foot_normal`), project frame.
    psi : array_like, shape (N,)
        Blade heading (project steer), rad.
    side : {"l", "r"}

    Returns
    -------
    ndarray, shape (N,)
        ``atan2(n . m, n . z)``, rad: 0 with the normal vertical, positive
        when it tilts toward the midline. ``m`` is the horizontal medial
        direction, ``(sin psi, -cos psi, 0)`` for the left skate (heading
        turned clockwise) and ``(-sin psi, cos psi, 0)`` for the right. The
        normal's component along the blade (toe up or down) does not count.
    """
    s = _side(side)
    n = _xyz(normal, "normal")
    psi = np.asarray(psi, dtype=np.float64)
    sign = 1.0 if s == "l" else -1.0
    medial = n[..., 0] * sign * np.sin(psi) - n[..., 1] * sign * np.cos(psi)
    return np.arctan2(medial, n[..., 2])


def joint_angle(joint: ArrayLike, a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """Angle at `joint` between the rays to `a` and to `b`, in [0, pi].

    Uses ``atan2(|u x v|, u . v)``, accurate also near 0 and pi.

    Parameters
    ----------
    joint, a, b : array_like, shape (N, 3)
        Project frame, m.

    Returns
    -------
    ndarray, shape (N,)
        Angle, rad.

    Raises
    ------
    TrialFormatError
        Where `a` or `b` coincides with `joint`.
    """
    j = _xyz(joint, "joint")
    u = _xyz(a, "a") - j
    v = _xyz(b, "b") - j
    _degenerate((np.linalg.norm(u, axis=-1) < _TINY) | (np.linalg.norm(v, axis=-1) < _TINY),
                "a segment of the joint angle has zero length")
    return np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), np.sum(u * v, axis=-1))


def knee_angle(hip: ArrayLike, knee: ArrayLike, ankle: ArrayLike) -> np.ndarray:
    """Knee angle between thigh (knee -> hip) and shank (knee -> ankle); pi = straight.

    Parameters
    ----------
    hip, knee, ankle : array_like, shape (N, 3)
        Project frame, m.

    Returns
    -------
    ndarray, shape (N,)
        rad, in [0, pi].
    """
    return joint_angle(knee, hip, ankle)


def trunk_angle(mid_hip: ArrayLike, neck: ArrayLike) -> np.ndarray:
    """Angle of the trunk (mid-hip -> neck) above the horizontal plane.

    Parameters
    ----------
    mid_hip, neck : array_like, shape (N, 3)
        Project frame, m.

    Returns
    -------
    ndarray, shape (N,)
        ``atan2(dz, |(dx, dy)|)``, rad, in [-pi/2, pi/2]; pi/2 upright.
    """
    d = _xyz(neck, "neck") - _xyz(mid_hip, "mid_hip")
    _degenerate(np.linalg.norm(d, axis=-1) < _TINY, "neck and mid-hip point coincide")
    return np.arctan2(d[..., 2], np.hypot(d[..., 0], d[..., 1]))


def _points(points: ArrayLike) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 3 or p.shape[1:] != (len(KEYPOINTS), 3):
        raise ParameterError(
            f"points must have shape (N, {len(KEYPOINTS)}, 3) (all keypoints in KEYPOINTS "
            f"order, x y z in m), got shape {p.shape}; build it with keypoint_array(trial)"
        )
    return p


def pose_angles(points: ArrayLike) -> dict[str, np.ndarray]:
    """All pose angles of Zhu et al. from the 33 keypoints.

    Parameters
    ----------
    points : array_like, shape (N, 33, 3)
        Keypoints in :data:`~skatesim.kinematics.keypoints.KEYPOINTS` order,
        project frame, m.

    Returns
    -------
    dict of str to ndarray, each shape (N,)
        ``skate_l_steer``, ``skate_r_steer`` (project steer ``psi``),
        ``skate_l_lean``, ``skate_r_lean``, ``knee_l_angle``,
        ``knee_r_angle``, ``trunk_angle``; rad (see the module docstring).

    Raises
    ------
    ParameterError
        Wrong shape of `points`.
    TrialFormatError
        Degenerate geometry at some samples (named).
    """
    p = _points(points)

    def P(name: str) -> np.ndarray:
        return p[:, KEYPOINT_INDEX[name]]

    out: dict[str, np.ndarray] = {}
    for s in _SIDES:
        out[f"skate_{s}_steer"] = blade_heading(P(f"{s}_blade_back"), P(f"{s}_blade_front"))
    for s in _SIDES:
        n = foot_normal(P(f"{s}_big_toe"), P(f"{s}_little_toe"), P(f"{s}_heel"))
        out[f"skate_{s}_lean"] = lean_angle(n, out[f"skate_{s}_steer"], s)
    for s in _SIDES:
        out[f"knee_{s}_angle"] = knee_angle(P(f"{s}_hip"), P(f"{s}_knee"), P(f"{s}_ankle"))
    out["trunk_angle"] = trunk_angle(0.5 * (P("r_hip") + P("l_hip")), P("neck"))
    return {k: out[k] for k in POSE_ANGLES}
