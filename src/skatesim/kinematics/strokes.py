"""Stroke detection from knee angles and blade heights (Zhu et al., Fig. 14).

Zhu et al. find the foot-on and foot-off instants of each skate without force
or acceleration data:

* **foot-off** of a skate: a local maximum of its knee angle. At the end of
  the push-off the stance leg is fully extended, then it flexes again in the
  swing (Tomita et al.; "four extreme values of the knee angle ... three
  strokes").
* **foot-on** of the *other* skate: during double stance both blades are on
  the ice, so their front points (``l_blade_front``, ``r_blade_front``) are at
  the same height. The foot-on is the sample of smallest vertical distance
  ``|z_front_l - z_front_r|`` in the window ``[t_off - T_DS,max,
  t_off - T_DS,min]`` before that foot-off, with ``T_DS,min = 1/15`` s and
  ``T_DS,max = 1/5`` s (the paper's double-stance bounds; ``ds_min``,
  ``ds_max`` here).

Each foot-off of skate ``s`` therefore closes a stroke of ``s`` and, through
the foot-on found before it, opens a stroke of the other skate, which runs
to the next foot-off of that skate. Strokes alternate sides.

Trial edges (handled explicitly, the stroke is marked *truncated*):

* **start**: the skate of the first detected foot-off is on the ice from the
  first sample (``truncated_on=True``: its foot-on lies before the trial).
  If the foot-on window of that first foot-off reaches back before the first
  sample and the smallest distance is found at the first sample, the other
  skate's foot-on may also lie before the trial, so its stroke is marked
  ``truncated_on`` too. At the first sample the skate in contact should be
  the lower blade; if the other blade is lower by more than
  :data:`SAME_HEIGHT` a warning is recorded (its push-off may have ended
  before a knee maximum could be detected).
* **end**: the stroke opened by the last foot-on runs to the last sample
  (``truncated_off=True``). A landing after the last foot-off cannot be
  located (no later foot-off anchors its search window); that skate is taken
  as off the ice to the end.

Knee maxima are found with :func:`scipy.signal.find_peaks` and a minimum
prominence (default :data:`KNEE_PROMINENCE`, 0.2 rad = 11.5°: well above the
2-3° noise of markerless knee angles, well below the 40-70° knee extension
of a push-off). A maximum at the first or last sample is not a detected
maximum (it may continue outside the trial); next to the trial edges only the
drop on the inner side counts toward the prominence. Smooth noisy angles first
(:func:`skatesim.signals.loess.robust_loess`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.signal import find_peaks, peak_prominences

from skatesim.errors import ParameterError, TrialFormatError, TrialTooShortError
from skatesim.kinematics.contact import SwitchSchedule
from skatesim.kinematics.keypoints import keypoint_array
from skatesim.kinematics.pose import knee_angle
from skatesim.trial import Trial

__all__ = [
    "Stroke",
    "StrokeEvents",
    "DS_MIN",
    "DS_MAX",
    "KNEE_PROMINENCE",
    "SAME_HEIGHT",
    "strokes_from_signals",
    "detect_strokes",
]

#: Shortest double stance T_DS,min of Zhu et al., s.
DS_MIN = 1.0 / 15.0
#: Longest double stance T_DS,max of Zhu et al., s.
DS_MAX = 1.0 / 5.0
#: Default minimum prominence of a knee-angle maximum, rad (about 11.5°).
#: Height above the ice level below which a blade front counts as on the ice, m.
CONTACT_TOL = 0.005
KNEE_PROMINENCE = 0.2
#: A knee maximum counts as a foot-off only within this of the leg's largest knee maximum, rad (20 deg).
EXTENSION_TOL = 0.35
#: Height difference (m) below which two blade fronts count as level; Zhu et al.
#: reports < 0.01 m between the blade fronts at the end of each stroke.
SAME_HEIGHT = 0.01

_OTHER = {"l": "r", "r": "l"}
_NAME = {"l": "left", "r": "right"}
# tolerance on time comparisons, relative to the sample step
_EPS = 1e-9


@dataclass(frozen=True)
class Stroke:
    """One stroke: a skate on the ice from foot-on to foot-off.

    Parameters
    ----------
    side : {"l", "r"}
    t_on, t_off : float
        Foot-on and foot-off times, s.
    truncated_on : bool
        The foot-on lies before the trial; `t_on` is the first sample time.
    truncated_off : bool
        The stroke is still running at the last sample; `t_off` is its time.
    """

    side: str
    t_on: float
    t_off: float
    truncated_on: bool = False
    truncated_off: bool = False

    @property
    def duration(self) -> float:
        """float: ``t_off - t_on``, s (of the observed part if truncated)."""
        return self.t_off - self.t_on

    @property
    def complete(self) -> bool:
        """bool: neither end truncated."""
        return not (self.truncated_on or self.truncated_off)

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly dict (side, t_on, t_off, duration, truncation flags, complete)."""
        return {"side": self.side, "t_on": float(self.t_on), "t_off": float(self.t_off),
                "duration": float(self.duration), "truncated_on": bool(self.truncated_on),
                "truncated_off": bool(self.truncated_off), "complete": self.complete}


@dataclass(frozen=True)
class StrokeEvents:
    """Detected strokes of both skates.

    Parameters
    ----------
    strokes : tuple of Stroke
        In order of foot-on; sides alternate.
    t_start, t_end : float
        Time span of the trial, s.
    foot_off : tuple of (str, float)
        Detected foot-offs (knee maxima): side and time, s.
    foot_on : tuple of (str, float, bool)
        Foot-ons found before each foot-off: side, time (s) and whether it
        may lie before the trial start.
    parameters : dict
        ``ds_min``, ``ds_max`` (s) and ``prominence`` (rad) used.
    warnings : tuple of str
        Doubtful spots (merged same-side maxima, start ambiguity).

    Examples
    --------
    >>> ev = StrokeEvents((Stroke("l", 0.0, 0.5, truncated_on=True), Stroke("r", 0.4, 1.0)),
    ...                   0.0, 1.0, (("l", 0.5),), (("r", 0.4, False),), {})
    >>> ev.double_stance()
    [(0.4, 0.5)]
    >>> ev.contact([0.3, 0.45, 0.7])["l"].tolist()
    [1, 1, 0]
    """

    strokes: tuple[Stroke, ...]
    t_start: float
    t_end: float
    foot_off: tuple[tuple[str, float], ...] = ()
    foot_on: tuple[tuple[str, float, bool], ...] = ()
    parameters: dict[str, float] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "strokes", tuple(self.strokes))
        object.__setattr__(self, "foot_off", tuple(self.foot_off))
        object.__setattr__(self, "foot_on", tuple(self.foot_on))
        object.__setattr__(self, "warnings", tuple(self.warnings))
        object.__setattr__(self, "parameters", dict(self.parameters))

    @classmethod
    def from_contact(cls, time: ArrayLike, contact_l: ArrayLike, contact_r: ArrayLike) -> "StrokeEvents":
        """Strokes from contact flags: each run of 1s of a skate is one stroke.

        Parameters
        ----------
        time : array_like, shape (N,)
        contact_l, contact_r : array_like, shape (N,)
            0/1 flags.

        Returns
        -------
        StrokeEvents
            A run touching the first (last) sample is ``truncated_on``
            (``truncated_off``); ``foot_on``/``foot_off`` list the run ends
            inside the trial.
        """
        t = np.asarray(time, dtype=float)
        strokes, ons, offs = [], [], []
        for side, flags in (("l", contact_l), ("r", contact_r)):
            on = np.asarray(flags, dtype=float) > 0.5
            d = np.diff(np.concatenate(([0], on.astype(np.int8), [0])))
            for i0, i1 in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1):
                strokes.append(Stroke(side, float(t[i0]), float(t[i1]), truncated_on=bool(i0 == 0),
                                      truncated_off=bool(i1 == t.size - 1)))
                if i0 > 0:
                    ons.append((side, float(t[i0]), False))
                if i1 < t.size - 1:
                    offs.append((side, float(t[i1])))
        return cls(tuple(sorted(strokes, key=lambda s: s.t_on)), float(t[0]), float(t[-1]),
                   tuple(sorted(offs, key=lambda e: e[1])), tuple(sorted(ons, key=lambda e: e[1])))

    def of_side(self, side: str) -> list[Stroke]:
        """Strokes of skate `side` (``'l'`` or ``'r'``), in time order."""
        return [s for s in self.strokes if s.side == side]

    def contact(self, time: ArrayLike) -> dict[str, np.ndarray]:
        """Contact flags of both skates at `time`.

        Parameters
        ----------
        time : array_like, shape (N,)
            Times, s.

        Returns
        -------
        dict ``{"l": ndarray, "r": ndarray}``, each shape (N,), int 0/1
            1 where ``t_on <= time <= t_off`` of a stroke of that skate
            (both ends inclusive, so foot-on and foot-off samples count as
            contact).
        """
        t = np.asarray(time, dtype=float)
        tol = _EPS * max(1.0, abs(self.t_end - self.t_start))
        out = {}
        for side in ("l", "r"):
            flag = np.zeros(t.shape, dtype=int)
            for s in self.of_side(side):
                flag[(t >= s.t_on - tol) & (t <= s.t_off + tol)] = 1
            out[side] = flag
        return out

    def double_stance(self) -> list[tuple[float, float]]:
        """Intervals with both skates on the ice, ``[(t_start, t_end), ...]`` in s, sorted."""
        out = []
        for a in self.of_side("l"):
            for b in self.of_side("r"):
                lo, hi = max(a.t_on, b.t_on), min(a.t_off, b.t_off)
                if hi > lo:
                    out.append((float(lo), float(hi)))
        return sorted(out)

    def switch_schedule(self, rule: str = "foot-on") -> SwitchSchedule:
        """Single-active-skate schedule for the planar models.

        Parameters
        ----------
        rule : {"foot-on", "foot-off", "midpoint"}
            Where in each double stance the active skate changes: at the
            landing of the new skate, at the lift-off of the old one, or
            half way.

        Returns
        -------
        SwitchSchedule
        """
        if rule not in ("foot-on", "foot-off", "midpoint"):
            raise ParameterError(f"rule must be 'foot-on', 'foot-off' or 'midpoint', got {rule!r}")
        times, sides = [], [self.strokes[0].side]
        for prev, new in zip(self.strokes, self.strokes[1:]):
            on, off = new.t_on, prev.t_off
            t = {"foot-on": on, "foot-off": off, "midpoint": 0.5 * (on + off)}[rule]
            times.append(min(max(t, self.t_start), self.t_end))
            sides.append(new.side)
        return SwitchSchedule(np.array(times), tuple(sides), self.t_start, self.t_end,
                              f"strokes ({rule})")

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly dict: strokes, events, double stance, parameters, warnings."""
        return {
            "t_start": float(self.t_start),
            "t_end": float(self.t_end),
            "strokes": [s.to_dict() for s in self.strokes],
            "foot_off": [{"side": s, "time": float(t)} for s, t in self.foot_off],
            "foot_on": [{"side": s, "time": float(t), "truncated": bool(tr)}
                        for s, t, tr in self.foot_on],
            "double_stance": [[a, b] for a, b in self.double_stance()],
            "parameters": {k: float(v) for k, v in self.parameters.items()},
            "warnings": list(self.warnings),
        }


# ------------------------------------------------------------------ detection
def _positive(value, name: str) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value)
    if not ok or value <= 0:
        raise ParameterError(f"{name} must be a positive number, got {value!r}")
    return float(value)


def _signal(x, n: int, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.shape != (n,):
        raise ParameterError(f"{name} has shape {a.shape}, time has shape ({n},); they must match")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise ParameterError(
            f"{name} has {bad.size} non-finite value(s) (first at sample index {int(bad[0])}); "
            "fill or remove the gaps first"
        )
    return a


def _knee_maxima(k: np.ndarray, prominence: float) -> np.ndarray:
    """Indices of knee-angle maxima with at least `prominence` (rad).

    As :func:`scipy.signal.find_peaks` with ``prominence=``, except next to
    the trial edges: where the lowest point on one side of a maximum is the
    first (or last) sample, the angle may have been lower outside the trial,
    so only the drop on the other side counts (a push-off just after the
    start is still found). If both bases are trial edges the larger drop
    counts.
    """
    peaks, _ = find_peaks(k)
    if peaks.size == 0:
        return peaks
    _, lb, rb = peak_prominences(k, peaks)
    left, right = k[peaks] - k[lb], k[peaks] - k[rb]
    open_l, open_r = lb == 0, rb == k.size - 1
    eff = np.where(open_l & open_r, np.maximum(left, right),
                   np.where(open_l, right, np.where(open_r, left, np.minimum(left, right))))
    return peaks[eff >= prominence]


def _crossing(t, h, lo, hi, tol, rising):
    """Time at which height ``h`` leaves (rising) or reaches (falling) the ice in ``[lo, hi)``.

    Returns None when the samples show no clear crossing (no sample on the ice
    next to one clearly off it, ``>= 4 tol``).
    """
    lo, hi = max(0, lo), min(len(t), hi)
    if hi - lo < 3:
        return None
    seg = h[lo:hi]
    if rising:
        high = np.flatnonzero(seg >= 4 * tol)
        if high.size == 0:
            return None
        first_high = high[0]
        low = np.flatnonzero(seg[:first_high] < tol)
        if low.size == 0:
            return None
        a, b = low[-1], first_high
    else:
        low = np.flatnonzero(seg < tol)
        if low.size == 0:
            return None
        first_low = low[0]
        high = np.flatnonzero(seg[:first_low] >= 4 * tol)
        if high.size == 0:
            return None
        a, b = high[-1], first_low
    idx = np.arange(lo + min(a, b), lo + max(a, b) + 1)
    mid = idx[(h[idx] >= tol) & (h[idx] <= 4 * tol)]
    if mid.size >= 2:
        slope, icpt = np.polyfit(t[mid], np.sqrt(h[mid]), 1)
        if slope != 0:
            est = -icpt / slope
            # The crossing of zero height may lie beyond the last sample below tol, but
            # by at most two samples (noise makes longer extrapolations erratic).
            span = 2.0 * float(np.median(np.diff(t[idx]))) if idx.size > 1 else 0.0
            lo_t, hi_t = (t[idx[0]] - span, t[idx[-1]]) if rising else (t[idx[0]], t[idx[-1]] + span)
            return float(np.clip(est, lo_t, hi_t))
    # too few samples in the band: the last sample on the ice
    return float(t[lo + (a if rising else b)])


def strokes_from_signals(time: ArrayLike, knee_l: ArrayLike, knee_r: ArrayLike,
                         front_z_l: ArrayLike, front_z_r: ArrayLike, *,
                         ds_min: float = DS_MIN, ds_max: float = DS_MAX,
                         prominence: float = KNEE_PROMINENCE,
                         refine: bool = True, contact_tol: float = CONTACT_TOL) -> StrokeEvents:
    """Detect strokes from knee angles and blade-front heights (Zhu et al., Fig. 14).

    Parameters
    ----------
    time : array_like, shape (N,)
        Sample times, s, strictly increasing.
    knee_l, knee_r : array_like, shape (N,)
        Knee angles, rad (pi = straight leg), e.g. from
        :func:`skatesim.kinematics.pose.knee_angle`.
    front_z_l, front_z_r : array_like, shape (N,)
        Heights (project z) of ``l_blade_front`` and ``r_blade_front``, m.
    ds_min, ds_max : float, default 1/15 and 1/5
        Shortest and longest double stance, s: the foot-on of the other
        skate is searched in ``[t_off - ds_max, t_off - ds_min]``.
    prominence : float, default :data:`KNEE_PROMINENCE` (0.2 rad)
        Minimum prominence of a knee maximum, rad.
    refine : bool, default True
        Refine both events with the blade's own height (see Notes); False
        gives the paper's rules alone (knee maximum; closest blade-front
        heights in the window), at sample times.
    contact_tol : float, default :data:`CONTACT_TOL` (0.005 m)
        A blade front less than this above its skate's ice level is on the ice.

    Returns
    -------
    StrokeEvents
        See the module docstring for the edge rules.

    Notes
    -----
    The knee is still extending when the blade leaves the ice (measured on the
    virtual skater: its maximum comes about 30 ms after lift-off), and in a
    double stance both blade fronts are level for the whole overlap, so the
    window minimum of their distance falls anywhere in it. With ``refine``,
    each event is moved to where the blade's height (above that skate's ice
    level, the 5th percentile of its front height) crosses the contact level:
    the lift-off searched from 0.2 s before to 0.1 s after the knee maximum (and kept
    only within 0.1 s before to 0.05 s after it), the landing in
    the foot-on window widened by 0.15 s before and 0.05 s after. The crossing time is estimated between
    samples by fitting ``sqrt(height)`` linearly against time on the samples
    between ``contact_tol`` and ``4 contact_tol`` (a blade leaves or reaches
    the ice with a continuous velocity, so its height starts quadratically).
    Where the height shows no clear crossing the paper's rule stands.

    Raises
    ------
    TrialTooShortError
        If neither knee angle has a maximum (no complete push-off).
    TrialFormatError
        If two successive foot-offs (left and right) are less than `ds_min`
        apart, so no foot-on can lie between them.
    ParameterError
        Bad shapes, non-finite values, ``ds_min >= ds_max`` or non-positive
        parameters.
    """
    t = np.asarray(time, dtype=float)
    if t.ndim != 1 or t.size < 3:
        raise TrialTooShortError(
            f"stroke detection needs a time base of at least 3 samples, got shape {t.shape}"
        )
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ParameterError("time must be finite and strictly increasing")
    n = t.size
    knees = {"l": _signal(knee_l, n, "knee_l"), "r": _signal(knee_r, n, "knee_r")}
    zl, zr = _signal(front_z_l, n, "front_z_l"), _signal(front_z_r, n, "front_z_r")
    ds_min = _positive(ds_min, "ds_min")
    ds_max = _positive(ds_max, "ds_max")
    prominence = _positive(prominence, "prominence")
    if ds_min >= ds_max:
        raise ParameterError(
            f"ds_min ({ds_min:g} s) must be shorter than ds_max ({ds_max:g} s): they bound "
            "the double-stance duration"
        )
    tol = _EPS * float(np.median(np.diff(t)))
    dist = np.abs(zl - zr)
    warnings: list[str] = []

    # foot-offs: knee maxima of both legs, merged in time order
    offs = []
    for side, k in knees.items():
        peaks = _knee_maxima(k, prominence)
        if peaks.size:
            # A push-off ends with the leg nearly straight; a knee maximum far below this
            # leg's best extension is a bump during the glide, not a foot-off.
            keep = k[peaks] >= np.max(k[peaks]) - EXTENSION_TOL
            if not np.all(keep):
                warnings.append(
                    f"{int(np.sum(~keep))} {_NAME[side]} knee maxima more than "
                    f"{np.degrees(EXTENSION_TOL):.0f} deg below that leg's largest extension "
                    f"(at t = {', '.join(f'{t[i]:.6g}' for i in peaks[~keep])} s) were taken as glide "
                    "movements, not push-offs")
            peaks = peaks[keep]
        offs += [(int(i), side) for i in peaks]
    if not offs:
        raise TrialTooShortError(
            f"no complete push-off found: neither knee angle has a local maximum with "
            f"prominence >= {prominence:g} rad over the trial ({t[0]:.6g} to {t[-1]:.6g} s, "
            f"{n} samples); stroke detection needs at least one push-off (the knee "
            "extending and flexing again). Use a longer trial, or lower `prominence`"
        )
    offs.sort()
    # strokes alternate: of two successive maxima of the same knee keep the higher
    merged: list[tuple[int, str]] = []
    for i, side in offs:
        if merged and merged[-1][1] == side:
            j = merged[-1][0]
            keep = i if knees[side][i] > knees[side][j] else j
            warnings.append(
                f"two successive {_NAME[side]} knee maxima at t = {t[j]:.6g} s and "
                f"{t[i]:.6g} s without a {_NAME[_OTHER[side]]} one between; kept the "
                f"higher (t = {t[keep]:.6g} s). Smooth the knee angles or raise prominence "
                "if this is noise"
            )
            merged[-1] = (keep, side)
        else:
            merged.append((i, side))

    # Foot-offs of the two skates closer than ds_min leave no room for a landing: one is
    # spurious. Next to the trial's ends a knee maximum is judged on one side only, so the
    # one nearer an end is dropped.
    k = 1
    while k < len(merged):
        (i0, s0), (i1, s1) = merged[k - 1], merged[k]
        if t[i1] - t[i0] <= ds_min + tol:
            drop = k - 1 if min(i0, n - 1 - i0) < min(i1, n - 1 - i1) else k
            i_d, s_d = merged[drop]
            warnings.append(
                f"{_NAME[s0]} and {_NAME[s1]} knee maxima at t = {t[i0]:.6g} s and {t[i1]:.6g} s are "
                f"closer than ds_min = {ds_min:.3g} s, leaving no time for a landing; dropped the "
                f"{_NAME[s_d]} one at t = {t[i_d]:.6g} s (nearer the trial's end)")
            del merged[drop]
            # removing one may put two of the same side next to each other: keep the higher
            j = max(drop - 1, 0)
            if j + 1 < len(merged) and merged[j][1] == merged[j + 1][1]:
                a, b = merged[j], merged[j + 1]
                merged[j:j + 2] = [a if knees[a[1]][a[0]] >= knees[b[1]][b[0]] else b]
            k = max(k - 1, 1)
        else:
            k += 1

    foot_on: list[tuple[int, str, bool]] = []
    for k, (i_off, side) in enumerate(merged):
        other = _OTHER[side]
        lo_t, hi_t = t[i_off] - ds_max, t[i_off] - ds_min
        window = (t >= lo_t - tol) & (t <= hi_t + tol)
        if k > 0:
            # the other skate lands after its own previous foot-off
            i_prev = merged[k - 1][0]
            window &= np.arange(n) > i_prev
        idx = np.flatnonzero(window)
        if idx.size == 0 and k == 0:
            # the whole window lies before the first sample: the other skate
            # landed before the trial started
            foot_on.append((0, other, True))
            continue
        if idx.size == 0:
            raise TrialFormatError(
                f"foot-offs of the {_NAME[other]} skate (t = {t[i_prev]:.6g} s) "
                f"and the {_NAME[side]} skate (t = {t[i_off]:.6g} s) are only "
                f"{t[i_off] - t[i_prev]:.3g} s apart, not more than ds_min = {ds_min:.3g} s, "
                f"so the {_NAME[other]} skate cannot land in between; the knee maxima "
                "are probably noise: smooth the knee angles or raise prominence"
            )
        before_start = lo_t < t[0] - tol
        j = int(idx[np.argmin(dist[idx])])
        foot_on.append((j, other, bool(before_start and j == 0)))

    # event times: the paper's sample times, optionally refined by the blade heights
    t_off = [float(t[i]) for i, _ in merged]
    t_on = [float(t[j]) for j, _, _ in foot_on]
    if refine:
        heights = {"l": zl - np.percentile(zl, 5), "r": zr - np.percentile(zr, 5)}
        dt = float(np.median(np.diff(t)))
        for k, (i, side) in enumerate(merged):
            lo = max(0, i - int(round(0.2 / dt)))
            if k > 0:
                lo = max(lo, int(np.searchsorted(t, t_on[k - 1])) if foot_on[k - 1][1] == side else lo)
            hi = min(n, i + int(round(0.1 / dt)) + 1)
            if k + 1 < len(merged):
                hi = min(hi, merged[k + 1][0])
            est = _crossing(t, heights[side], lo, hi, contact_tol, rising=True)
            # A lift-off far before the knee maximum is a noise excursion of the height.
            if est is not None and t[i] - 0.1 <= est <= t[i] + 0.05:
                t_off[k] = est
        for k, (j, side, trunc) in enumerate(foot_on):
            if trunc:
                continue
            i_off = merged[k][0]
            # The knee maximum lags the lift-off, so the landing can lie before the paper's
            # window; search from 0.15 s earlier (but after this skate's previous lift-off).
            lo = int(np.searchsorted(t, t[i_off] - ds_max - 0.15))
            hi = int(np.searchsorted(t, t[i_off] - ds_min + 0.05))
            if k > 0:
                lo = max(lo, merged[k - 1][0] + 1)
            est = _crossing(t, heights[side], lo, min(hi, i_off), contact_tol, rising=False)
            if est is not None:
                t_on[k] = est

    strokes = [Stroke(merged[0][1], float(t[0]), t_off[0], truncated_on=True)]
    for k, (j_on, side, trunc) in enumerate(foot_on):
        if k + 1 < len(merged):
            strokes.append(Stroke(side, t_on[k], t_off[k + 1], truncated_on=trunc))
        else:
            strokes.append(Stroke(side, t_on[k], float(t[-1]), truncated_on=trunc, truncated_off=True))

    first = merged[0][1]
    z0 = {"l": zl[0], "r": zr[0]}
    if z0[_OTHER[first]] < z0[first] - SAME_HEIGHT and not foot_on[0][2]:
        warnings.append(
            f"at the first sample the {_NAME[_OTHER[first]]} blade front is "
            f"{z0[first] - z0[_OTHER[first]]:.3g} m lower than the {_NAME[first]} one, but the "
            f"first push-off found is the {_NAME[first]} skate's: the {_NAME[_OTHER[first]]} "
            "skate may still be on the ice at the start (its push-off ending before a knee "
            f"maximum could be detected); the first stroke is taken as the {_NAME[first]} skate's"
        )
    return StrokeEvents(
        strokes=tuple(strokes),
        t_start=float(t[0]),
        t_end=float(t[-1]),
        foot_off=tuple((side, t_off[k]) for k, (_, side) in enumerate(merged)),
        foot_on=tuple((side, t_on[k], trunc) for k, (_, side, trunc) in enumerate(foot_on)),
        parameters={"ds_min": ds_min, "ds_max": ds_max, "prominence": prominence,
                    "refine": float(refine), "contact_tol": contact_tol},
        warnings=tuple(warnings),
    )


_NEEDED = ("l_hip", "l_knee", "l_ankle", "r_hip", "r_knee", "r_ankle",
           "l_blade_front", "r_blade_front")


def detect_strokes(trial: Trial, *, ds_min: float = DS_MIN, ds_max: float = DS_MAX,
                   prominence: float = KNEE_PROMINENCE, refine: bool = True,
                   contact_tol: float = CONTACT_TOL) -> StrokeEvents:
    """Detect strokes in a trial with keypoint columns (Zhu et al., Fig. 14).

    Parameters
    ----------
    trial : Trial
        Needs the position columns (``NAME_x/_y/_z``, m, project frame) of
        ``l_hip``, ``l_knee``, ``l_ankle``, ``r_hip``, ``r_knee``,
        ``r_ankle``, ``l_blade_front`` and ``r_blade_front``.
    ds_min, ds_max, prominence, refine, contact_tol
        See :func:`strokes_from_signals`.

    Returns
    -------
    StrokeEvents

    Raises
    ------
    MissingSignalError
        If keypoint columns are missing (all listed).
    TrialTooShortError, TrialFormatError, ParameterError
        See :func:`strokes_from_signals`.

    Notes
    -----
    The angles are used as they are; smooth noisy tracks first (e.g. with
    :func:`skatesim.signals.loess.robust_loess`) so that tracker noise does
    not create knee maxima.
    """
    p = keypoint_array(trial, _NEEDED)
    knee_l = knee_angle(p[:, 0], p[:, 1], p[:, 2])
    knee_r = knee_angle(p[:, 3], p[:, 4], p[:, 5])
    return strokes_from_signals(trial.time, knee_l, knee_r, p[:, 6, 2], p[:, 7, 2],
                                ds_min=ds_min, ds_max=ds_max, prominence=prominence, refine=refine,
                                contact_tol=contact_tol)
