"""Which skate is on the ice: the left/right switch schedule of a trial.

The planar models (Schwab et al. three-mass, van der Kruk et al. two-mass) have exactly one
active skate at a time, alternating left and right. The real skater has short
double-stance phases, so a rule is needed to place each switch. The papers
disagree:

* Schwab et al. (section 5): "At the large force drop in the measured force data a
  switch is made" -> :func:`switches_from_force_drop`;
* van der Kruk et al.: "The point of alternation is defined as the moment in time where
  the forces exerted on both skates are equal" -> :func:`switches_from_equal_force`.

When no force is measured, contact flags (:func:`switches_from_contact`) or
the skate/body kinematics (:func:`switches_from_kinematics`) are used.
:func:`detect_switches` picks a method from the signals a trial has.

All times are in seconds, forces in newtons, distances in metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import find_peaks, peak_prominences

from skatesim.errors import MissingSignalError, SkatesimError, TrialTooShortError

__all__ = [
    "SwitchSchedule",
    "switches_from_contact",
    "switches_from_force_drop",
    "switches_from_equal_force",
    "switches_from_kinematics",
    "detect_switches",
    "METHODS",
]

_OTHER = {"l": "r", "r": "l"}

#: Methods accepted by :func:`detect_switches`.
METHODS = (
    "auto",
    "contact",
    "contact-touchdown",
    "contact-midpoint",
    "force-drop",
    "equal-force",
    "kinematic",
)


@dataclass(frozen=True, eq=False)
class SwitchSchedule:
    """Left/right active-skate schedule.

    Parameters
    ----------
    times : ndarray, shape (S,)
        Switch instants in seconds, strictly increasing, within
        ``[t_start, t_end]``.
    sides : tuple of str, length S+1
        Active skate (``'l'`` or ``'r'``) in each segment, alternating:
        ``sides[0]`` before ``times[0]``, ``sides[i]`` on
        ``[times[i-1], times[i])``.
    t_start, t_end : float
        Time span of the trial, s.
    method : str
        How the switches were found (e.g. ``"contact (lift-off)"``).
    uncertainty : ndarray, shape (S,), optional
        Standard deviation of each switch instant, s, when it was estimated
        to a fraction of a sample (:mod:`skatesim.kinematics.switch_refine`);
        NaN where unknown. ``None`` (default) for per-sample rules.
    refinement : str, default "none"
        ``"kink"`` when the instants were moved to the kink of the measured
        positions after `method` found them (`method` itself is unchanged).

    Examples
    --------
    >>> s = SwitchSchedule(np.array([1.0, 2.0]), ("l", "r", "l"), 0.0, 3.0, "manual")
    >>> s.active_at([0.5, 1.0, 1.5, 2.5]).tolist()
    ['l', 'r', 'r', 'l']
    >>> s.breaks.tolist()
    [0.0, 1.0, 2.0, 3.0]
    """

    times: np.ndarray
    sides: tuple[str, ...]
    t_start: float
    t_end: float
    method: str
    uncertainty: np.ndarray | None = None
    refinement: str = "none"

    def __post_init__(self) -> None:
        times = np.array(self.times, dtype=float).reshape(-1)
        sides = tuple(str(s) for s in self.sides)
        t0, t1 = float(self.t_start), float(self.t_end)
        if not (np.isfinite(t0) and np.isfinite(t1) and t1 >= t0):
            raise SkatesimError(f"SwitchSchedule: need finite t_start <= t_end, got {t0}, {t1}")
        if len(sides) != times.size + 1:
            raise SkatesimError(
                f"SwitchSchedule: {times.size} switch times need {times.size + 1} sides, got {len(sides)}"
            )
        if any(s not in _OTHER for s in sides):
            raise SkatesimError(f"SwitchSchedule: sides must be 'l' or 'r', got {sides}")
        if any(a == b for a, b in zip(sides, sides[1:])):
            raise SkatesimError(f"SwitchSchedule: sides must alternate, got {''.join(sides)}")
        if times.size:
            if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
                raise SkatesimError(f"SwitchSchedule: switch times must be finite and strictly increasing, got {times}")
            if times[0] < t0 or times[-1] > t1:
                raise SkatesimError(
                    f"SwitchSchedule: switch times {times[0]:g}..{times[-1]:g} s outside the trial span {t0:g}..{t1:g} s"
                )
        times.setflags(write=False)
        if self.uncertainty is not None:
            unc = np.array(self.uncertainty, dtype=float).reshape(-1)
            if unc.size != times.size:
                raise SkatesimError(
                    f"SwitchSchedule: {times.size} switch times need {times.size} uncertainties, got {unc.size}"
                )
            unc.setflags(write=False)
            object.__setattr__(self, "uncertainty", unc)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "sides", sides)
        object.__setattr__(self, "t_start", t0)
        object.__setattr__(self, "t_end", t1)
        object.__setattr__(self, "method", str(self.method))
        object.__setattr__(self, "refinement", str(self.refinement))

    @property
    def n_switches(self) -> int:
        """Number of switches ``S``."""
        return int(self.times.size)

    @property
    def breaks(self) -> np.ndarray:
        """``[t_start, *times, t_end]``, shape (S+2,), s (segment boundaries)."""
        return np.concatenate([[self.t_start], self.times, [self.t_end]])

    def active_at(self, t) -> np.ndarray:
        """Active skate at times `t`.

        Parameters
        ----------
        t : float or array_like, any shape
            Times in seconds. Before the first switch ``sides[0]``, after the
            last ``sides[-1]`` (also outside ``[t_start, t_end]``).

        Returns
        -------
        ndarray of dtype '<U1', same shape as `t`
            ``'l'`` or ``'r'``; at a switch instant the NEW side is active.
        """
        t = np.asarray(t, dtype=float)
        idx = np.searchsorted(self.times, t, side="right")
        return np.asarray(self.sides, dtype="<U1")[idx]

    def segments(self) -> list[tuple[float, float, str]]:
        """``[(start, end, side), ...]`` for the S+1 segments, times in s."""
        b = self.breaks
        return [(float(b[i]), float(b[i + 1]), s) for i, s in enumerate(self.sides)]

    def __repr__(self) -> str:
        refined = "" if self.refinement == "none" else f", refinement={self.refinement!r}"
        return (
            f"SwitchSchedule({self.n_switches} switches {np.round(self.times, 3).tolist()}, "
            f"sides={''.join(self.sides)}, span={self.t_start:g}..{self.t_end:g} s, method={self.method!r}"
            f"{refined})"
        )


# --------------------------------------------------------------------------- helpers
def _time(time) -> np.ndarray:
    t = np.asarray(time, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise SkatesimError(f"time must be a 1-D array of >= 2 samples, got shape {t.shape}")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise SkatesimError("time must be finite and strictly increasing")
    return t


def _signal(x, t: np.ndarray, name: str) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.shape != t.shape:
        raise SkatesimError(f"{name} has shape {x.shape}, time has shape {t.shape}; they must match")
    return x


def _schedule_from_samples(t: np.ndarray, active: list[str], method: str) -> SwitchSchedule:
    """Switches half way between the samples where the per-sample side changes."""
    act = np.asarray(active)
    ch = np.flatnonzero(act[1:] != act[:-1]) + 1
    times = 0.5 * (t[ch - 1] + t[ch])
    sides = (str(act[0]),) + tuple(str(act[i]) for i in ch)
    return SwitchSchedule(times, sides, t[0], t[-1], method)


def _runs_end(on: np.ndarray, i: int) -> int:
    """Index of the last sample of the True-run of `on` that contains sample i."""
    off = np.flatnonzero(~on[i:])
    return on.size - 1 if off.size == 0 else i + int(off[0]) - 1


def _runs_start(on: np.ndarray, i: int) -> int:
    """Index of the first sample of the True-run of `on` that contains sample i."""
    off = np.flatnonzero(~on[: i + 1])
    return 0 if off.size == 0 else int(off[-1]) + 1


# --------------------------------------------------------------------------- contact flags
def switches_from_contact(time, contact_l, contact_r, rule: str = "liftoff") -> SwitchSchedule:
    """Switch schedule from per-skate contact flags.

    Parameters
    ----------
    time : array_like, shape (N,)
        Sample times, s, strictly increasing.
    contact_l, contact_r : array_like, shape (N,)
        Contact flags (1 = on the ice, 0 = off; values > 0.5 count as on).
        NaN is not accepted (fill gaps first).
    rule : {"liftoff", "touchdown", "midpoint"}, default "liftoff"
        Where to switch during double stance:

        * ``"liftoff"``: the previously active skate stays active until it
          lifts off (matches Schwab et al., which switches at the old skate's
          large force drop);
        * ``"touchdown"``: switch as soon as the new skate lands;
        * ``"midpoint"``: half way between the new skate's touchdown and the
          old skate's lift-off (same switches as ``"liftoff"``, moved back).

    Returns
    -------
    SwitchSchedule

    Notes
    -----
    * When neither skate is on the ice (flight, or a flag drop-out) the
      previous side stays active; after flight the switch happens when the
      other skate lands.
    * A flag change between samples ``i-1`` and ``i`` is placed half way,
      at ``(t[i-1] + t[i]) / 2``, so switch times have a resolution of half a
      sample interval.
    * Start of the trial: before the first sample with any contact, the side
      of the first contact is active. If the first contact is double stance,
      it is treated as having started at that sample: the skate that lifts
      off first is the old (active) one for ``"liftoff"``, the one that stays
      on is active for ``"touchdown"``, and for ``"midpoint"`` the switch is
      half way between that sample and the lift-off. Ties go to ``'l'``.

    Raises
    ------
    SkatesimError
        On bad shapes, NaN flags, an unknown rule, or no contact at all.

    Examples
    --------
    >>> t = np.arange(10) * 0.1
    >>> cl = [1, 1, 1, 1, 0, 0, 0, 1, 1, 1]
    >>> cr = [0, 0, 1, 1, 1, 1, 1, 1, 0, 0]
    >>> switches_from_contact(t, cl, cr).times.round(3).tolist()
    [0.35, 0.75]
    >>> switches_from_contact(t, cl, cr, rule="touchdown").times.round(3).tolist()
    [0.15, 0.65]
    """
    t = _time(time)
    raw = {}
    for side, x in (("l", contact_l), ("r", contact_r)):
        x = _signal(x, t, f"contact_{side}")
        if not np.all(np.isfinite(x)):
            raise SkatesimError(
                f"contact_{side} contains NaN; fill gaps in the contact flags (0 = off, 1 = on) first"
            )
        raw[side] = x > 0.5
    if rule not in ("liftoff", "touchdown", "midpoint"):
        raise SkatesimError(f"rule must be 'liftoff', 'touchdown' or 'midpoint', got {rule!r}")
    on = raw
    anyon = np.flatnonzero(on["l"] | on["r"])
    if anyon.size == 0:
        raise SkatesimError("neither contact flag is ever 1; cannot tell which skate is on the ice")
    i0 = int(anyon[0])
    if on["l"][i0] and on["r"][i0]:
        end_l, end_r = _runs_end(on["l"], i0), _runs_end(on["r"], i0)
        first_off = "l" if end_l <= end_r else "r"  # tie -> 'l'
        if rule == "touchdown":
            first = _OTHER[first_off] if end_l != end_r else "l"
        else:
            first = first_off
    else:
        first = "l" if on["l"][i0] else "r"

    n = t.size
    act = [first] * n
    a = first
    for i in range(i0 + 1, n):
        o = _OTHER[a]
        if rule == "touchdown":
            if on[o][i] and (not on[o][i - 1] or not on[a][i]):
                a = o
        else:  # liftoff / midpoint share the switch structure
            if on[o][i] and not on[a][i]:
                a = o
        act[i] = a
    if rule == "touchdown":
        return _schedule_from_samples(t, act, "contact (touchdown)")
    sched = _schedule_from_samples(t, act, "contact (lift-off)")
    if rule == "liftoff":
        return sched
    # midpoint: move each switch to the middle of the double stance before it
    act_arr = np.asarray(act)
    ch = np.flatnonzero(act_arr[1:] != act_arr[:-1]) + 1
    new_times = []
    for i, t_lift in zip(ch, sched.times):
        new = str(act_arr[i])
        if on[new][i - 1]:  # double stance: the new skate was already down
            j = _runs_start(on[new], i - 1)
            t_td = t[0] if j == 0 else 0.5 * (t[j - 1] + t[j])
        else:  # flight before landing: no double stance
            t_td = t_lift
        new_times.append(0.5 * (t_td + t_lift))
    return SwitchSchedule(np.asarray(new_times), sched.sides, t[0], t[-1], "contact (midpoint)")


# --------------------------------------------------------------------------- forces
def _forces(time, normal_l, normal_r) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    t = _time(time)
    f = {}
    for side, x in (("l", normal_l), ("r", normal_r)):
        x = _signal(x, t, f"normal_{side}")
        f[side] = np.where(np.isfinite(x), x, 0.0)
    return t, f


def _cross(t0, t1, y0, y1, level) -> float:
    """Linear-interpolated time where y crosses `level` between two samples."""
    if y1 == y0:
        return 0.5 * (t0 + t1)
    s = (level - y0) / (y1 - y0)
    return float(t0 + min(max(s, 0.0), 1.0) * (t1 - t0))


def switches_from_force_drop(time, normal_l, normal_r, *, threshold: float = 0.2) -> SwitchSchedule:
    """Switch at the large force drop of the active skate (Schwab et al., section 5).

    Parameters
    ----------
    time : array_like, shape (N,)
        Sample times, s.
    normal_l, normal_r : array_like, shape (N,)
        Measured normal forces on the skates, N. NaN (not measured, e.g. a
        skate off the ice) counts as 0 N.
    threshold : float, default 0.2
        Fraction (0..1) of the active skate's stroke peak force.

    Returns
    -------
    SwitchSchedule

    Notes
    -----
    The stroke peak is the running maximum of the active skate's force since
    it became active. The switch is the instant (linear interpolation between
    samples) its force falls below ``L = threshold * peak`` while the other
    skate carries at least ``L``. If the other skate is not yet loaded when
    the active one drops (flight), the switch is delayed until the other
    skate's force rises through ``L``; if the active skate is reloaded first,
    the drop is ignored. The initial side is the skate with the larger force
    at the first sample (``'l'`` on a tie).

    Examples
    --------
    >>> t = np.arange(0.0, 1.0, 0.1)
    >>> fl = [800, 900, 700, 500, 100, 0, 0, 0, 0, 0]
    >>> fr = [0, 0, 0, 200, 600, 900, 800, 700, 600, 500]
    >>> switches_from_force_drop(t, fl, fr).times.round(4).tolist()   # L = 180 N
    [0.38]
    """
    t, f = _forces(time, normal_l, normal_r)
    threshold = float(threshold)
    if not 0 < threshold < 1:
        raise SkatesimError(f"threshold must be a fraction in (0, 1) of the stroke peak, got {threshold}")
    a = "l" if f["l"][0] >= f["r"][0] else "r"
    sides = [a]
    times: list[float] = []
    peak = f[a][0]
    pending = False
    level = threshold * peak
    for i in range(1, t.size):
        fa, fo = f[a], f[_OTHER[a]]
        switch_at = None
        if not pending:
            peak = max(peak, fa[i - 1])
            level = threshold * peak
            if level > 0 and fa[i - 1] >= level > fa[i]:
                tc = _cross(t[i - 1], t[i], fa[i - 1], fa[i], level)
                fo_c = np.interp(tc, [t[i - 1], t[i]], [fo[i - 1], fo[i]])
                if fo_c >= level:
                    switch_at = tc
                elif fo[i] >= level:
                    switch_at = max(tc, _cross(t[i - 1], t[i], fo[i - 1], fo[i], level))
                else:
                    pending = True
        else:
            if fa[i] >= level:
                pending = False
            elif fo[i] >= level:
                switch_at = _cross(t[i - 1], t[i], fo[i - 1], fo[i], level)
                pending = False
        if switch_at is not None:
            if times and switch_at <= times[-1]:
                switch_at = np.nextafter(times[-1], np.inf)
            times.append(float(switch_at))
            a = _OTHER[a]
            sides.append(a)
            peak = f[a][i]
    return SwitchSchedule(np.asarray(times), tuple(sides), t[0], t[-1], "force drop")


def switches_from_equal_force(time, normal_l, normal_r, *, hysteresis: float = 0.05) -> SwitchSchedule:
    """Switch where both normal forces are equal (van der Kruk et al.).

    Parameters
    ----------
    time : array_like, shape (N,)
        Sample times, s.
    normal_l, normal_r : array_like, shape (N,)
        Normal forces, N (NaN counts as 0 N).
    hysteresis : float, default 0.05
        Noise band as a fraction of the largest force in the trial: the
        active side changes only once ``d = normal_l - normal_r`` has crossed
        zero and moved beyond ``±hysteresis * max force``.

    Returns
    -------
    SwitchSchedule

    Notes
    -----
    The skate with the larger force is active. Each switch is the linearly
    interpolated zero crossing of ``d``; if noise makes ``d`` cross zero
    several times inside the hysteresis band, the switch is placed half way
    between the first and the last of those crossings. The initial side is
    the sign of ``d`` at the first sample outside the band.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 11)
    >>> fl = 1000 * (1 - t)
    >>> fr = 1000 * t
    >>> switches_from_equal_force(t, fl, fr).times.round(6).tolist()
    [0.5]
    """
    t, f = _forces(time, normal_l, normal_r)
    d = f["l"] - f["r"]
    fmax = max(np.abs(f["l"]).max(), np.abs(f["r"]).max())
    if fmax <= 0:
        raise SkatesimError("both normal forces are zero throughout; cannot place equal-force switches")
    h = float(hysteresis) * fmax
    state = np.zeros(t.size, dtype=int)  # +1 = clearly l, -1 = clearly r, 0 = in band
    state[d > h] = 1
    state[d < -h] = -1
    clear = np.flatnonzero(state != 0)
    if clear.size == 0:
        raise SkatesimError("the force difference never leaves the hysteresis band; lower `hysteresis`")
    # zero crossings of d between samples k and k+1 (sign change or exact zero)
    sgn = np.sign(d)
    times: list[float] = []
    sides = ["l" if state[clear[0]] > 0 else "r"]
    prev_idx, prev_state = clear[0], state[clear[0]]
    for k in clear[1:]:
        if state[k] == prev_state:
            prev_idx = k
            continue
        # bracket [prev_idx, k]: find the crossings inside
        seg = slice(prev_idx, k + 1)
        ss, tt, dd = sgn[seg], t[seg], d[seg]
        cross = []
        for j in range(ss.size - 1):
            if ss[j] == 0:
                cross.append(tt[j])
            elif ss[j] * ss[j + 1] < 0:
                cross.append(_cross(tt[j], tt[j + 1], dd[j], dd[j + 1], 0.0))
        tc = 0.5 * (cross[0] + cross[-1])
        times.append(float(tc))
        sides.append(_OTHER[sides[-1]])
        prev_idx, prev_state = k, state[k]
    return SwitchSchedule(np.asarray(times), tuple(sides), t[0], t[-1], "equal force")


# --------------------------------------------------------------------------- kinematics
def _parabola_peak(t: np.ndarray, y: np.ndarray, i: int) -> tuple[float, float]:
    """Vertex (time, value) of the parabola through samples i-1, i, i+1."""
    tt = t[i - 1 : i + 2] - t[i]
    c2, c1, c0 = np.polyfit(tt, y[i - 1 : i + 2], 2)
    if c2 >= 0:
        return float(t[i]), float(y[i])
    tv = -c1 / (2 * c2)
    tv = min(max(tv, tt[0]), tt[2])
    return float(t[i] + tv), float(c0 + c1 * tv + c2 * tv**2)


def _prominent_maxima(x: np.ndarray, min_prom: float) -> np.ndarray:
    """Local maxima whose prominence is at least `min_prom`.

    Unlike the plain topographic prominence, a side whose search runs into
    the end of the record (no higher sample on that side) is not used, so a
    maximum near the start or end of a trial is judged by its complete side
    only.
    """
    peaks, _ = find_peaks(x)
    if peaks.size == 0:
        return peaks
    _, lb, rb = peak_prominences(x, peaks)
    keep = []
    for i, a, b in zip(peaks, lb, rb):
        left_drop = x[i] - x[a : i + 1].min()
        right_drop = x[i] - x[i : b + 1].min()
        left_open = not np.any(x[:i] > x[i])
        right_open = not np.any(x[i + 1 :] > x[i])
        if left_open and right_open:
            drop = max(left_drop, right_drop)
        elif left_open:
            drop = right_drop
        elif right_open:
            drop = left_drop
        else:
            drop = min(left_drop, right_drop)
        if drop >= min_prom:
            keep.append(i)
    return np.asarray(keep, dtype=int)


def switches_from_kinematics(
    time,
    lateral_l,
    lateral_r,
    *,
    min_stroke: float = 0.3,
    min_prominence: float = 0.2,
) -> SwitchSchedule:
    """Switches from the skates' lateral distance to the body (no force, no contact).

    Parameters
    ----------
    time : array_like, shape (N,)
        Sample times, s.
    lateral_l, lateral_r : array_like, shape (N,)
        Lateral distance of each skate from the body, m, e.g.
        ``|skate_l_y - body_y|``. NaN samples are not allowed as peak
        candidates (they are treated as gaps).
    min_stroke : float, default 0.3
        Shortest accepted time between two switches, s.
    min_prominence : float, default 0.2
        Minimum peak prominence as a fraction of each signal's range
        (``max - min``); smaller wiggles are ignored.

    Returns
    -------
    SwitchSchedule

    Notes
    -----
    The push-off of a skate moves it outward from the body until lift-off,
    so the push of skate ``s`` ends at a maximum of ``lateral_s``; the switch
    (to the other skate) is placed there, refined by the vertex of the
    parabola through the three samples around the maximum. Candidate maxima
    (by prominence) of both skates are merged in time order and cleaned:
    of two consecutive maxima of the same skate only the larger is kept (the
    switches must alternate), and of two switches closer than `min_stroke`
    the one with the smaller peak is dropped; this repeats until stable.
    Before the first switch the skate of that first maximum is active.
    """
    t = _time(time)
    events = []  # (time, side, value)
    for side, x in (("l", lateral_l), ("r", lateral_r)):
        x = _signal(x, t, f"lateral_{side}")
        xf = np.where(np.isfinite(x), x, -np.inf)
        finite = x[np.isfinite(x)]
        if finite.size < 3:
            raise SkatesimError(f"lateral_{side} has fewer than 3 finite samples")
        prom = float(min_prominence) * float(finite.max() - finite.min())
        for i in _prominent_maxima(xf, prom):
            if 0 < i < t.size - 1 and np.all(np.isfinite(x[i - 1 : i + 2])):
                tp, vp = _parabola_peak(t, x, int(i))
                events.append((tp, side, vp))
    events.sort()
    changed = True
    while changed and len(events) > 1:
        changed = False
        for j in range(len(events) - 1):
            e0, e1 = events[j], events[j + 1]
            if e0[1] == e1[1] or e1[0] - e0[0] < min_stroke:
                events.pop(j if e0[2] < e1[2] else j + 1)
                changed = True
                break
    if not events:
        raise SkatesimError(
            "no push-off maximum found in the lateral skate-body distances; check the signals "
            "or lower `min_prominence`"
        )
    times = np.array([e[0] for e in events])
    sides = (events[0][1],) + tuple(_OTHER[e[1]] for e in events)
    return SwitchSchedule(times, sides, t[0], t[-1], "kinematic")


# --------------------------------------------------------------------------- trial dispatcher
_REQUIRED = {
    "contact": ("skate_l_contact", "skate_r_contact"),
    "contact-touchdown": ("skate_l_contact", "skate_r_contact"),
    "contact-midpoint": ("skate_l_contact", "skate_r_contact"),
    "force-drop": ("skate_l_normal", "skate_r_normal"),
    "equal-force": ("skate_l_normal", "skate_r_normal"),
    "kinematic": ("body_y", "skate_l_y", "skate_r_y"),
}


def detect_switches(trial, method: str = "auto", *, min_switches: int = 2, refine: str = "none",
                    **options) -> SwitchSchedule:
    """Switch schedule of a trial.

    Parameters
    ----------
    trial : skatesim.trial.Trial
        Anything with ``.time`` (N,), ``trial[name]`` -> (N,), ``name in trial``
        and ``.name``.
    method : str, default "auto"
        One of :data:`METHODS`. ``"auto"``: contact flags
        (``skate_l_contact``, ``skate_r_contact``, lift-off rule) if present,
        else normal forces (``skate_l_normal``, ``skate_r_normal``, force
        drop), else kinematics from ``body_y``, ``skate_l_y``, ``skate_r_y``.
        ``"contact"`` uses the lift-off rule, ``"contact-touchdown"`` and
        ``"contact-midpoint"`` the other rules of :func:`switches_from_contact`.
    min_switches : int, default 2
        Fewer switches raise :class:`TrialTooShortError` (the models need at
        least one complete stroke between two switches).
    refine : {"none", "kink"}, default "none"
        ``"kink"``: move every switch to the common kink of the trial's
        horizontal positions, to a fraction of a sample
        (:func:`skatesim.kinematics.switch_refine.refine_schedule`; a uniform
        prior on the sample interval the contact flags bracket, or a
        Gaussian prior of SD ``dt/sqrt(12)`` around a force or kinematic
        estimate); the schedule then carries ``uncertainty`` and
        ``refinement="kink"``.
    **options
        Passed to the underlying function (e.g. ``threshold=0.3`` for
        ``"force-drop"``, ``min_stroke=0.4`` for ``"kinematic"``).

    Returns
    -------
    SwitchSchedule

    Raises
    ------
    MissingSignalError
        If the signals of an explicit method (or of every auto choice) are missing.
    TrialTooShortError
        If fewer than `min_switches` switches are found.
    SkatesimError
        On an unknown method.
    """
    if method not in METHODS:
        raise SkatesimError(f"unknown switch method {method!r}; choose one of {', '.join(METHODS)}")
    name = getattr(trial, "name", "trial")
    if method == "auto":
        for m in ("contact", "force-drop", "kinematic"):
            if all(c in trial for c in _REQUIRED[m]):
                method = m
                break
        else:
            raise MissingSignalError(
                f"trial {name!r}: cannot detect skate switches; it needs contact flags "
                "(skate_l_contact, skate_r_contact), or normal forces (skate_l_normal, skate_r_normal), "
                "or positions (body_y, skate_l_y, skate_r_y)"
            )
    missing = [c for c in _REQUIRED[method] if c not in trial]
    if missing:
        raise MissingSignalError(
            f"trial {name!r}: switch method {method!r} needs signal(s) {', '.join(missing)}, "
            "which the trial does not have"
        )
    t = np.asarray(trial.time, dtype=float)
    if method.startswith("contact"):
        rule = {"contact": "liftoff", "contact-touchdown": "touchdown", "contact-midpoint": "midpoint"}[method]
        sched = switches_from_contact(t, trial["skate_l_contact"], trial["skate_r_contact"], rule=rule, **options)
    elif method == "force-drop":
        sched = switches_from_force_drop(t, trial["skate_l_normal"], trial["skate_r_normal"], **options)
    elif method == "equal-force":
        sched = switches_from_equal_force(t, trial["skate_l_normal"], trial["skate_r_normal"], **options)
    else:
        body = np.asarray(trial["body_y"], dtype=float)
        sched = switches_from_kinematics(
            t,
            np.abs(np.asarray(trial["skate_l_y"], dtype=float) - body),
            np.abs(np.asarray(trial["skate_r_y"], dtype=float) - body),
            **options,
        )
    if refine not in ("none", "kink"):
        raise SkatesimError(f"unknown switch refinement {refine!r}; choose 'none' or 'kink'")
    if refine == "kink":
        from .switch_refine import refine_schedule
        if method.startswith("contact"):
            # The flags bracket the switch between two samples: a uniform prior on that interval.
            sched = refine_schedule(trial, sched, search=0.5)
        else:
            # No bracket: trust the first estimate to the per-sample resolution, dt/sqrt(12).
            sched = refine_schedule(trial, sched, search=2.0, prior_sd=1 / np.sqrt(12.0))
    if sched.n_switches < min_switches:
        raise TrialTooShortError(
            f"trial {name!r}: the model needs at least {min_switches} skate switches; found "
            f"{sched.n_switches} in {t[-1] - t[0]:.1f} s (method {sched.method!r}); "
            "use a longer trial covering at least one full stroke"
        )
    return sched


def double_stance(trial, schedule: SwitchSchedule, *, mass: float | None = None, g: float = 9.81,
                  threshold: float = 0.05) -> list[dict]:
    """Measured double stance around each switch, and the force on the inactive skate.

    Both skates are on the ice where both contact flags are 1, or, without
    flags, where both measured normal forces exceed ``threshold`` of the
    body weight (``mass`` needed). For every stroke (segment of the model's
    schedule) the time with both skates on the ice is reported as a share
    of the stroke, with the mean and largest measured normal force on the
    skate that the model treats as inactive during it (van der Kruk et al. section
    4.1: the double stance is about 13 % of a stroke, with a low force on
    the inactive skate).

    Returns
    -------
    list of dict
        Per segment: ``side`` (model's active skate), ``t_start``, ``t_end``,
        ``double_stance_s``, ``double_stance_share``,
        ``inactive_force_mean``, ``inactive_force_max`` (N or None),
        ``source`` ("contact flags" or "normal forces").
    """
    t = np.asarray(trial.time, float)
    if "skate_l_contact" in trial and "skate_r_contact" in trial:
        both = (np.asarray(trial["skate_l_contact"]) > 0.5) & (np.asarray(trial["skate_r_contact"]) > 0.5)
        source = "contact flags"
    elif "skate_l_normal" in trial and "skate_r_normal" in trial and mass:
        level = threshold * mass * g
        both = (np.asarray(trial["skate_l_normal"]) > level) & (np.asarray(trial["skate_r_normal"]) > level)
        source = f"normal forces above {threshold:g} of body weight"
    else:
        return []
    dt = np.gradient(t)
    out = []
    for a, b, side in schedule.segments():
        sel = (t >= a) & (t < b)
        if not sel.any():
            continue
        ds = sel & both
        other = "r" if side == "l" else "l"
        force = None
        name = f"skate_{other}_normal"
        if name in trial and ds.any():
            force = np.asarray(trial[name], float)[ds]
        dur = float(b - a)
        out.append({
            "side": side, "t_start": float(a), "t_end": float(b),
            "double_stance_s": float(np.sum(dt[ds])),
            "double_stance_share": float(np.sum(dt[ds]) / dur) if dur > 0 else None,
            "inactive_force_mean": float(np.mean(force)) if force is not None else None,
            "inactive_force_max": float(np.max(force)) if force is not None else None,
            "source": source,
        })
    return out
