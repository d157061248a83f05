"""The 33 keypoints of markerless video capture (Zhu et al., Table 1) and their frame.

Zhu et al. track 33 "interest points" of the skater with a
video-based algorithm at 150 Hz. :data:`KEYPOINTS` lists them in the paper's
index order (``KEYPOINTS[i]`` is the paper's point ``P_i``), in snake_case.
Table 1 names point 9 "r-hip" a second time; from its place in the table
(between r-ankle 8 and l-knee 10) and from Table 5 (``P_9`` is the hip of the
left thigh) it is the left hip, ``l_hip``.

Frames
------
The paper writes positions with **x lateral, y vertical (up), z longitudinal
(forward)**. It does not say to which side +x points; we take the paper frame
as right-handed, which makes paper +x the athlete's **left**
(``e_x × e_y = left × up = forward = e_z``). The project frame is x forward,
y left, z up (``docs/conventions.md``), so::

    project (x, y, z) = paper (z_p, x_p, y_p)
    paper (x_p, y_p, z_p) = project (y, z, x)

Both maps are pure axis permutations (cyclic, determinant +1): no sign
changes, lengths and handedness are kept. :func:`paper_to_project` and
:func:`project_to_paper` apply them; everything inside skatesim works in the
project frame.

Trial columns
-------------
A trial carries keypoint ``NAME`` as the three position columns ``NAME_x``,
``NAME_y``, ``NAME_z`` (project frame, m). :func:`keypoint_array` stacks them
into an ``(N, K, 3)`` array; :func:`check_keypoints` rejects tracks with
implausible jumps. Gaps (NaN) never reach a :class:`~skatesim.trial.Trial`:
the readers refuse them unless asked to fill short interior gaps with
``fill_gaps=SECONDS`` (``skatesim.io.read_trial``, ``skatesim.io.trc.read_trc``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from skatesim.errors import MissingSignalError, ParameterError, TrialFormatError
from skatesim.trial import Trial

__all__ = [
    "KEYPOINTS",
    "KEYPOINT_INDEX",
    "MAX_KEYPOINT_SPEED",
    "paper_to_project",
    "project_to_paper",
    "keypoint_columns",
    "keypoint_array",
    "check_keypoints",
]

#: The 33 keypoints of Zhu et al. Table 1, in index order (``KEYPOINTS[i]`` = ``P_i``).
KEYPOINTS: tuple[str, ...] = (
    "r_shoulder", "r_elbow", "r_wrist",            # 0-2
    "l_shoulder", "l_elbow", "l_wrist",            # 3-5
    "r_hip", "r_knee", "r_ankle",                  # 6-8
    "l_hip", "l_knee", "l_ankle",                  # 9-11 (Table 1's "r-hip" at 9 is a typo)
    "head", "neck", "nose",                        # 12-14
    "r_eye", "l_eye", "r_ear", "l_ear",            # 15-18
    "r_thumb", "r_little_finger",                  # 19-20
    "l_thumb", "l_little_finger",                  # 21-22
    "r_big_toe", "r_little_toe", "r_heel",         # 23-25
    "l_big_toe", "l_little_toe", "l_heel",         # 26-28
    "r_blade_front", "r_blade_back",               # 29-30
    "l_blade_front", "l_blade_back",               # 31-32
)

#: Index of each keypoint name in :data:`KEYPOINTS`.
KEYPOINT_INDEX: dict[str, int] = {name: i for i, name in enumerate(KEYPOINTS)}

#: Default ceiling (m/s) for the sample-to-sample speed of a tracked body point.
#: Elite speed skaters reach about 15-17 m/s; a swinging foot or hand moves
#: at most a few m/s faster than the body. A left/right swap of the tracker
#: (0.2-0.4 m in one 1/150 s frame, 30-60 m/s) or a lost-and-found point
#: exceeds it.
MAX_KEYPOINT_SPEED = 30.0

_AXES = ("x", "y", "z")
# project (x, y, z) = paper (z_p, x_p, y_p): index permutations for the last axis
_PAPER_TO_PROJECT = [2, 0, 1]
_PROJECT_TO_PAPER = [1, 2, 0]
_FEW = 5


def _as_xyz(a: ArrayLike, what: str) -> np.ndarray:
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim < 1 or arr.shape[-1] != 3:
        raise ParameterError(
            f"{what}: expected an array of shape (..., 3) (x, y, z in m), got shape "
            f"{arr.shape}; put the three coordinates on the last axis"
        )
    return arr


def paper_to_project(a: ArrayLike) -> np.ndarray:
    """Convert positions from Zhu et al.'s frame to the project frame.

    Parameters
    ----------
    a : array_like, shape (..., 3)
        Points (or vectors) in the paper frame: x lateral (to the athlete's
        left), y up, z forward; m.

    Returns
    -------
    ndarray, shape (..., 3)
        The same points in the project frame, x forward, y left, z up:
        ``(x, y, z) = (z_p, x_p, y_p)``. A new array.

    Raises
    ------
    ParameterError
        If the last axis does not have length 3.

    Examples
    --------
    >>> paper_to_project([1.0, 2.0, 3.0]).tolist()
    [3.0, 1.0, 2.0]
    """
    return _as_xyz(a, "paper_to_project")[..., _PAPER_TO_PROJECT].copy()


def project_to_paper(a: ArrayLike) -> np.ndarray:
    """Convert positions from the project frame to Zhu et al.'s frame.

    Inverse of :func:`paper_to_project`.

    Parameters
    ----------
    a : array_like, shape (..., 3)
        Points in the project frame (x forward, y left, z up), m.

    Returns
    -------
    ndarray, shape (..., 3)
        Paper frame ``(x_p, y_p, z_p) = (y, z, x)`` (x lateral-left, y up,
        z forward), m.

    Raises
    ------
    ParameterError
        If the last axis does not have length 3.

    Examples
    --------
    >>> project_to_paper([3.0, 1.0, 2.0]).tolist()
    [1.0, 2.0, 3.0]
    """
    return _as_xyz(a, "project_to_paper")[..., _PROJECT_TO_PAPER].copy()


def keypoint_columns(name: str) -> tuple[str, str, str]:
    """Trial column names ``(NAME_x, NAME_y, NAME_z)`` of keypoint `name`."""
    return tuple(f"{name}_{ax}" for ax in _AXES)  # type: ignore[return-value]


def _label(trial: Trial) -> str:
    label = f"trial {trial.name!r}"
    if trial.source:
        label += f" (from {trial.source})"
    return label


def _names(names: Sequence[str] | str) -> list[str]:
    if isinstance(names, str):
        # a bare string would otherwise be iterated character by character
        return [names]
    out = [str(n) for n in names]
    if not out:
        raise ParameterError("no keypoint names given; pass at least one name, e.g. KEYPOINTS")
    return out


def keypoint_array(trial: Trial, names: Sequence[str] = KEYPOINTS) -> np.ndarray:
    """Stack keypoint tracks of a trial into one array.

    Parameters
    ----------
    trial : Trial
        Trial with columns ``{name}_x``, ``{name}_y``, ``{name}_z`` for every
        name (project frame, m).
    names : sequence of str, default :data:`KEYPOINTS`
        Keypoints to take, in the order wanted on axis 1.

    Returns
    -------
    ndarray, shape (N, K, 3)
        ``out[n, k] = (x, y, z)`` of ``names[k]`` at ``trial.time[n]``, m,
        project frame. A new array.

    Raises
    ------
    MissingSignalError
        Listing every missing keypoint with its missing axes, e.g.
        ``r_knee (x, y, z), l_heel (z)``.
    """
    names = _names(names)
    missing = []
    for name in names:
        axes = [ax for ax, col in zip(_AXES, keypoint_columns(name)) if col not in trial]
        if axes:
            missing.append(f"{name} ({', '.join(axes)})")
    if missing:
        shown = ", ".join(missing[:10])
        if len(missing) > 10:
            shown += f", ... ({len(missing)} keypoints in total)"
        raise MissingSignalError(
            f"{_label(trial)} lacks position columns of keypoint(s) {shown}; "
            "each keypoint NAME needs the columns NAME_x, NAME_y, NAME_z (m, project frame). "
            "Read markerless data with skatesim.io.trc.read_trc (map marker names to "
            "keypoint names with mapping=) or pass only the keypoints the trial has"
        )
    out = np.empty((trial.n_samples, len(names), 3))
    for k, name in enumerate(names):
        for a, col in enumerate(keypoint_columns(name)):
            out[:, k, a] = trial[col]
    return out


def check_keypoints(trial: Trial, names: Sequence[str] | None = None,
                    max_speed: float = MAX_KEYPOINT_SPEED) -> dict[str, float]:
    """Check that keypoint tracks move like points of a skater's body.

    A sample-to-sample displacement ``|p[n+1] - p[n]|`` implying a speed
    ``|p[n+1] - p[n]| / (t[n+1] - t[n])`` above `max_speed` is a jump: the
    tracker lost the point, swapped left and right, or jumped to another
    person. Such tracks must be cleaned before segment COMs or angles are
    computed from them.

    Parameters
    ----------
    trial : Trial
        Trial with keypoint columns (m, project frame). NaN never occurs in a
        trial: gaps are refused or filled by the readers (``fill_gaps=``).
    names : sequence of str, optional
        Keypoints to check. Default: every name of :data:`KEYPOINTS` whose
        three columns the trial has.
    max_speed : float, default :data:`MAX_KEYPOINT_SPEED` (30 m/s)
        Largest plausible speed of a body point, m/s. The default is about
        twice the top speed of an elite speed skater; lower it for slow
        movements, raise it for very high frame rates with noisy tracks.

    Returns
    -------
    dict of str to float
        Peak sample-to-sample speed of each checked keypoint, m/s.

    Raises
    ------
    TrialFormatError
        If a track jumps; the message names each offending keypoint (up to
        5), the time and size of its largest jump and the implied speed, and
        suggests cleaning the track or cutting the samples out and filling
        the gap.
    MissingSignalError
        If `names` lists keypoints the trial lacks, or `names` is omitted and
        the trial has no keypoint at all.
    ParameterError
        If `max_speed` is not a positive number.

    Notes
    -----
    A fixed speed ceiling is used rather than a rule relative to each
    track's median speed because body points of a skater legitimately move
    at very different speeds (the head glides, the swing foot accelerates);
    a relative rule flags normal swings of slow points. The ceiling does not
    catch small swaps at low frame rates (0.3 m at 25 Hz is 7.5 m/s).
    """
    if not (isinstance(max_speed, (int, float)) and np.isfinite(max_speed) and max_speed > 0):
        raise ParameterError(f"max_speed must be a positive speed in m/s, got {max_speed!r}")
    if names is None:
        names = [n for n in KEYPOINTS if all(c in trial for c in keypoint_columns(n))]
        if not names:
            raise MissingSignalError(
                f"{_label(trial)} has no keypoint columns (NAME_x, NAME_y, NAME_z for a name "
                "of skatesim.kinematics.keypoints.KEYPOINTS); nothing to check"
            )
    names = _names(names)
    pts = keypoint_array(trial, names)
    t = trial.time
    dt = np.diff(t)
    step = np.linalg.norm(np.diff(pts, axis=0), axis=-1)  # (N-1, K), m
    speed = step / dt[:, None]
    peaks = {name: float(speed[:, k].max()) for k, name in enumerate(names)}
    bad = [k for k in range(len(names)) if speed[:, k].max() > max_speed]
    if bad:
        parts = []
        for k in bad[:_FEW]:
            i = int(np.argmax(speed[:, k]))
            count = int(np.count_nonzero(speed[:, k] > max_speed))
            parts.append(
                f"{names[k]!r} jumps {step[i, k]:.3g} m between t = {t[i]:.6g} s and "
                f"{t[i + 1]:.6g} s ({speed[i, k]:.3g} m/s; {count} jump(s) in total)"
            )
        more = f"; {len(bad)} keypoints in total" if len(bad) > _FEW else ""
        raise TrialFormatError(
            f"{_label(trial)}: implausible keypoint track(s): {'; '.join(parts)}{more}; "
            f"a skater's body point moves at most {max_speed:g} m/s (max_speed). Clean the "
            "track (fix left/right swaps, remove the outlier samples), or blank the bad "
            "samples in the file and read it with fill_gaps=SECONDS to interpolate them"
        )
    return peaks
