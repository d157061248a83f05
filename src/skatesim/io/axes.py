"""Axes and length units of real marker files: which way is up, forward, and what unit.

Files from video pipelines and motion-capture systems come in two families:

Y-up (OpenSim, Pose2Sim, OpenCap, many camera systems)
    y is vertical; the horizontal plane is x-z. OpenSim's convention is x
    forward, y up, z to the subject's right (the ``"opensim"`` frame of
    :func:`skatesim.io.c3d.frame_matrix`), but a video file's x is wherever the
    calibration put it: the skater may travel along -x or +z.
Z-up (Vicon, Qualisys, most C3D files)
    z is vertical, the horizontal plane is x-y, travel along any of ±x, ±y.

:func:`up_axis_matrix` gives the rotation of the named family with the file's
own horizontal axes (the ``"opensim"`` frame for Y-up, no change for Z-up);
:func:`forward_direction` finds the direction of travel from the motion
itself and returns the rotation that makes it project +x (z up, y left), with
a note when it had to guess. All matrices are proper rotations built with
:func:`skatesim.io.c3d.frame_matrix` (signed axis permutations,
``r_project = P @ r_file``).

:func:`detect_length_unit` tells mm from m (and cm) from the size of the
marker cloud: a human body spans about 1-2 m.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from skatesim.errors import ParameterError
from skatesim.io.c3d import frame_matrix
from skatesim.trial import Trial

__all__ = [
    "UP_AXES", "up_axis_matrix", "forward_direction", "detect_length_unit", "MIN_TRAVEL_RATIO",
    "LENGTH_FACTORS",
]

#: The two families: name -> (index of the vertical file axis, frame_matrix name).
UP_AXES = {"y": (1, "opensim"), "z": (2, "project")}
_UP_ALIASES = {"y-up": "y", "y_up": "y", "opensim": "y", "z-up": "z", "z_up": "z"}

#: Travel (net horizontal displacement of the markers' mean) must exceed this many
#: times the marker cloud's horizontal spread (RMS distance of the markers from
#: their mean) for the direction to be taken without a warning. A skater covers
#: 10-15 m/s, the cloud is ~0.5 m wide: over 0.5 s the ratio is >= 10; a subject
#: on a treadmill or standing still gives < 1.
MIN_TRAVEL_RATIO = 2.0

#: Factor to metres of each unit :func:`detect_length_unit` returns.
LENGTH_FACTORS = {"m": 1.0, "cm": 0.01, "mm": 0.001}


def _up(up_axis: str) -> str:
    key = str(up_axis).strip().lower()
    key = _UP_ALIASES.get(key, key)
    if key not in UP_AXES:
        raise ParameterError(
            f"unknown up axis {up_axis!r}; choose 'y' (Y-up: OpenSim, Pose2Sim, OpenCap) or "
            "'z' (Z-up: most C3D files)"
        )
    return key


def up_axis_matrix(up_axis: str) -> tuple[np.ndarray, str]:
    """Rotation of a Y-up or Z-up file to the project frame, keeping its forward axis.

    Parameters
    ----------
    up_axis : {"y", "z"}
        Vertical axis of the file (also ``"y-up"``, ``"opensim"``,
        ``"z-up"``).

    Returns
    -------
    (ndarray shape (3, 3), str)
        ``P`` with ``r_project = P @ r_file``, and the conversion note. Y-up is
        OpenSim's x forward, y up, z right -> ``(x, -z, y)``; Z-up is taken as
        already x forward, y left, z up. Use :func:`forward_direction` when
        the forward axis is not known.
    """
    P, _, conv = frame_matrix(UP_AXES[_up(up_axis)][1])
    return P, conv or "frame: z-up file taken as x forward, y left, z up (no change)"


def _points(points, min_samples: int = 2) -> np.ndarray:
    if isinstance(points, Trial):
        names = sorted({c[:-2] for c in points.columns if c[-2:] in ("_x", "_y", "_z")})
        names = [n for n in names if all(f"{n}_{a}" in points for a in "xyz")]
        if not names:
            raise ParameterError(
                f"trial {points.name!r} has no point columns (NAME_x, NAME_y, NAME_z)"
            )
        return np.stack([np.stack([points[f"{n}_{a}"] for a in "xyz"], axis=-1) for n in names], axis=1)
    arr = np.asarray(points, dtype=float)
    if arr.ndim == 2 and arr.shape[1] == 3:
        arr = arr[:, None, :]
    if arr.ndim != 3 or arr.shape[2] != 3 or arr.shape[0] < min_samples:
        raise ParameterError(
            f"points must have shape (N, M, 3) (N >= {min_samples} samples, M markers, x y z), got {arr.shape}"
        )
    return arr


def forward_direction(points_trial, up_axis: str) -> tuple[np.ndarray, str]:
    """Rotation making the skater's direction of travel project +x.

    The direction is the net horizontal displacement of the markers' mean
    (the centroid of the markers visible at each sample) from the start to the
    end of the trial, snapped to the nearest signed horizontal file axis;
    the sign comes from the motion. The result is z up (the file's `up_axis`),
    x along travel, y to the left (right-handed).

    Parameters
    ----------
    points_trial : Trial or array_like, shape (N, M, 3)
        Marker positions in the file's axes (any length unit): a trial with
        ``NAME_x/_y/_z`` columns in file axes, or an array (a single track of
        shape (N, 3) is accepted). NaN samples are ignored.
    up_axis : {"y", "z"}
        The file's vertical axis.

    Returns
    -------
    (ndarray shape (3, 3), str)
        ``P`` (a rotation, ``r_project = P @ r_file``) and a note: the axis
        assignment, the travel found and, when the direction had to be
        guessed, a line starting ``"warning:"``. Guessed means: the net travel
        is below :data:`MIN_TRAVEL_RATIO` times the marker spread (standing,
        treadmill, back and forth: the path length then exceeds the net travel
        by more than a factor 3), or the travel is more than 30 deg off the
        nearest file axis (the snapped axis is then still used). A guess keeps
        the axes of :func:`up_axis_matrix`.

    Raises
    ------
    ParameterError
        Bad `up_axis` or shape; no sample where any marker is visible.
    """
    up = _up(up_axis)
    pts = _points(points_trial)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(pts).all(axis=2)
        counts = ok.sum(axis=1)
        good = counts > 0
        if good.sum() < 2:
            raise ParameterError("forward_direction: fewer than 2 samples with a visible marker")
        centre = np.where(ok[..., None], pts, 0.0).sum(axis=1)[good] / counts[good, None]
    v = UP_AXES[up][0]
    horiz = [a for a in range(3) if a != v]
    c = centre[:, horiz]
    travel = c[-1] - c[0]
    net = float(np.hypot(*travel))
    path = float(np.sum(np.hypot(*np.diff(c, axis=0).T)))
    ptsg = pts[good][..., horiz]
    spread = float(np.sqrt(np.nanmean(np.sum((ptsg - c[:, None, :]) ** 2, axis=-1))))
    if not np.isfinite(spread):
        spread = 0.0
    names = "xyz"
    P0, conv0 = up_axis_matrix(up)
    problems = []
    if net <= MIN_TRAVEL_RATIO * spread:
        problems.append(f"the net travel ({net:.3g}) is not more than {MIN_TRAVEL_RATIO:g} x the "
                        f"marker spread ({spread:.3g}): standing or on the spot")
    elif path > 3.0 * net:
        problems.append(f"the path ({path:.3g}) is over 3 x the net travel ({net:.3g}): back and forth")
    if problems:
        return P0, (f"warning: direction of travel guessed, {'; '.join(problems)}; kept the "
                    f"{up}-up default axes ({conv0}); give the frame explicitly (e.g. --frame "
                    "'x=+y,y=-x,z=+z')")
    k = int(np.argmax(np.abs(travel)))
    fwd_axis, sign = horiz[k], float(np.sign(travel[k]))
    angle = float(np.degrees(np.arctan2(abs(travel[1 - k]), abs(travel[k]))))
    # project x = sign * forward file axis, z = up file axis, y = z x x (left).
    ex = np.zeros(3)
    ex[fwd_axis] = sign
    ez = np.zeros(3)
    ez[v] = 1.0
    ey = np.cross(ez, ex)
    spec = []
    for row in (ex, ey, ez):
        a = int(np.flatnonzero(row)[0])
        spec.append(f"{'+' if row[a] > 0 else '-'}{names[a]}")
    P, _, conv = frame_matrix(",".join(spec))
    note = (f"{conv}; direction of travel {'+' if sign > 0 else '-'}{names[fwd_axis]}_file "
            f"(net {net:.3g} over a marker spread of {spread:.3g})")
    if angle > 30.0:
        note += (f"; warning: the travel is {angle:.0f} deg off the {names[fwd_axis]} axis (diagonal "
                 "to the file axes); the nearest axis was used")
    return P, note


def detect_length_unit(points: ArrayLike) -> tuple[str, str]:
    """Length unit of marker coordinates from the size of the body.

    The size is the median over samples of the median distance of the
    markers from their median point: robust to a few stray markers (a
    calibration marker metres away, a tracking outlier) and independent of the
    travel. For a human body it is 0.15-0.7 m (a standing adult ~0.5 m, a
    crouched skater ~0.4 m), so read as plain numbers: below 5, m; 5 to 100,
    cm (in m that would be a 5-100 m body, in mm a 5-100 mm one); 100 and
    more, mm. The ranges of the three units (0.15-0.7, 15-70, 150-700) are
    a factor 7 or more from the thresholds.

    Parameters
    ----------
    points : Trial or array_like, shape (N, M, 3)
        Several markers of one body (at least 2, better 5 or more, spread
        over the body).

    Returns
    -------
    (str, str)
        ``"mm"``, ``"cm"`` or ``"m"`` and the reason (the size found, in the
        file's numbers).

    Raises
    ------
    ParameterError
        Fewer than 2 markers, or no sample with 2 visible markers.

    Examples
    --------
    >>> import numpy as np
    >>> body = np.array([[[0, 0, 0.1], [0.3, 0.1, 1.7], [0.1, -0.2, 0.9], [0, 0.2, 1.4]]]).repeat(3, axis=0)
    >>> detect_length_unit(body)[0], detect_length_unit(body * 1000)[0], detect_length_unit(body * 100)[0]
    ('m', 'mm', 'cm')
    """
    pts = _points(points, min_samples=1)
    if pts.shape[1] < 2:
        raise ParameterError("detect_length_unit needs at least 2 markers of one body (their spread "
                             "is the scale); one track cannot tell mm from m")
    ok = np.isfinite(pts).all(axis=2)
    use = ok.sum(axis=1) >= 2
    if not use.any():
        raise ParameterError("detect_length_unit: no sample with 2 visible markers")
    p = np.where(ok[use][..., None], pts[use], np.nan)
    centre = np.nanmedian(p, axis=1)
    r = np.linalg.norm(p - centre[:, None, :], axis=-1)
    size = float(np.nanmedian(np.nanmedian(r, axis=1)))
    said = f"the markers lie a median {size:.4g} units from their median point"
    if size >= 100.0:
        return "mm", f"{said}; a body's is 0.15-0.7 m, so the unit is mm"
    if size >= 5.0:
        return "cm", f"{said}; as m that is a {size:.3g} m body, as mm a {size:.3g} mm one: the unit is cm"
    return "m", f"{said}, a body's size in m (0.15-0.7 m)"
