"""Join sources recorded at different rates and start times into one trial.

A lab records kinematics (markers, a COM path: 100–250 Hz) and forces (force
plates, instrumented skates or bindings: 1000–2000 Hz) on two clocks. This
module puts them on one time base, in three pure steps:

1. :func:`resample` a trial onto a new time base. Going down in rate, each
   valid stretch of each signal is first low-passed with a zero-lag
   Butterworth filter (4th order, applied forward and backward, cutoff
   0.8 × the new Nyquist frequency by default) so that nothing above the new
   Nyquist frequency folds back; then it is interpolated (cubic spline by
   default, or linear). NaN gaps stay NaN: a filter or an interpolation never
   reaches across a gap.
2. Find the clock offset: from an event both sources carry
   (:func:`offset_from_event`), as a given number (:func:`given_offset`), or
   by cross-correlating ``m (z'' + g)`` of the kinematic COM with the total
   vertical force (:func:`offset_from_xcorr`).
3. :func:`join` shifts the force clock by the offset, resamples the forces
   onto the kinematic time base (or both onto a given rate), keeps the overlap
   and merges the signals, with a report of what was done.

Clock convention: an ``offset`` (s) is added to the force trial's time to put
it on the kinematic clock, ``t_kin = t_force + offset``.

Examples
--------
>>> import numpy as np
>>> from skatesim.trial import Trial
>>> t = np.arange(0, 2, 0.001)
>>> tr = Trial(t, {"f": np.sin(2 * np.pi * 2 * t)})
>>> out = resample(tr, np.arange(0.5, 1.5, 0.01))
>>> round(out.sample_rate, 6), out.metadata["resampling"]["filter"]
(100.0, '4th-order zero-lag Butterworth low-pass at 40 Hz')
>>> bool(np.allclose(out["f"], np.sin(2 * np.pi * 2 * out.time), atol=1e-3))
True
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import signal as _sig
from scipy.interpolate import CubicSpline

from skatesim.errors import (
    MissingSignalError,
    ParameterError,
    TrialFormatError,
    TrialTooShortError,
    warn,
)
from skatesim.gaps import runs
from skatesim.parameters import positive_number
from skatesim.trial import Trial

__all__ = [
    "parabolic_peak",
    "DEFAULT_ORDER",
    "DEFAULT_CUTOFF_FRACTION",
    "XCORR_CUTOFF_HZ",
    "ClockOffset",
    "uniform_time",
    "lowpass",
    "zero_lag_gain",
    "resample",
    "given_offset",
    "offset_from_event",
    "offset_from_xcorr",
    "join",
    "format_join_report",
]

#: Order of the Butterworth low-pass (each pass; forward + backward doubles the roll-off).
DEFAULT_ORDER = 4
#: Anti-alias cutoff as a fraction of the new Nyquist frequency.
DEFAULT_CUTOFF_FRACTION = 0.8
#: Low-pass applied to both COM position and force before cross-correlating (Hz).
XCORR_CUTOFF_HZ = 10.0
#: Standard gravity (m/s^2) used for m (z'' + g).
G = 9.81
#: Cross-correlation quality below which :func:`offset_from_xcorr` warns.
MIN_GOOD_CORRELATION = 0.9
#: Residual RMS / force SD above which :func:`offset_from_xcorr` warns.
MAX_GOOD_RESIDUAL = 0.3

_METHODS = ("cubic", "linear")
_INTERP_TEXT = {
    "cubic": "cubic spline (not-a-knot) within each valid stretch; never across a gap",
    "linear": "linear within each valid stretch; never across a gap",
}
#: A time step more than this times the median step is a break (dropped rows): a gap.
_BREAK = 1.5
#: Relative jitter of the time step tolerated before filtering (the filter assumes a uniform rate).
_JITTER = 0.01


# ---------------------------------------------------------------- helpers
def _is_flag(name: str) -> bool:
    # Contact flags (0/1) must stay 0/1: nearest sample, never a filter or a spline.
    return name.endswith("_contact") or name.endswith("_flag")


def _rate_of(time: np.ndarray) -> float:
    # Ten significant digits: 1000 Hz, not 999.9999999999991 Hz, in records and reports.
    return float(f"{1.0 / np.median(np.diff(time)):.10g}")


def _ordinal(n: int) -> str:
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def _fmt_hz(x: float) -> str:
    return f"{x:.4g}"


def _trial_label(tr: Trial) -> str:
    return f"trial {tr.name!r}" + (f" (from {tr.source})" if tr.source else "")


def uniform_time(t0: float, t1: float, rate: float) -> np.ndarray:
    """Uniform time base from `t0` to at most `t1` (s) at `rate` (Hz).

    Returns
    -------
    ndarray, shape (N,)
        ``t0 + k / rate`` for ``k = 0, 1, ...`` while ``<= t1`` (to within 1e-9 of a step).

    Raises
    ------
    ParameterError
        If `rate` is not a positive number.
    """
    rate = _positive(rate, "rate (Hz)")
    n = int(np.floor((t1 - t0) * rate + 1e-9)) + 1
    return t0 + np.arange(max(n, 0)) / rate


def _positive(x, what: str) -> float:
    """`x` as a positive finite float; `what` is ``"name (unit)"`` for the message."""
    name, _, unit = what.partition(" (")
    return positive_number(name, x, unit.rstrip(")") or "-", kind="the")


def _stretches(time: np.ndarray, values: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges (start, stop) of the finite runs of `values`, also split at time breaks."""
    ok = np.isfinite(values)
    dt = np.diff(time)
    med = np.median(dt)
    cut = np.flatnonzero(dt > _BREAK * med) + 1  # a new stretch starts after each break
    out = []
    for a, b in runs(ok):
        inner = cut[(cut > a) & (cut < b)]
        edges = [a, *inner.tolist(), b]
        out.extend(zip(edges[:-1], edges[1:]))
    return out


def _butter(cutoff_hz: float, fs: float, order: int) -> np.ndarray:
    return _sig.butter(order, cutoff_hz, btype="low", fs=fs, output="sos")


def zero_lag_gain(freq: ArrayLike, cutoff_hz: float, fs: float, order: int = DEFAULT_ORDER) -> np.ndarray:
    """Amplitude gain of the forward-backward Butterworth low-pass at `freq` (Hz).

    The filter runs once forward and once backward, so its gain is the squared
    magnitude of the single-pass digital Butterworth response: 0.5 (-6 dB) at
    the cutoff, and its phase is zero.

    Parameters
    ----------
    freq : array_like
        Frequencies, Hz (below ``fs / 2``).
    cutoff_hz, fs : float
        Design cutoff and sampling rate, Hz.
    order : int
        Order of each pass.

    Returns
    -------
    ndarray
        Gain (1 = passed unchanged), same shape as `freq`.
    """
    f = np.atleast_1d(np.asarray(freq, dtype=float))
    _, h = _sig.sosfreqz(_butter(cutoff_hz, fs, order), worN=f, fs=fs)
    return np.abs(h) ** 2 if np.ndim(freq) else float(np.abs(h[0]) ** 2)


def _reach(sos: np.ndarray) -> int:
    """Samples until the filter's impulse response has decayed below 1 % of its peak."""
    n = 4096
    imp = np.zeros(n)
    imp[0] = 1.0
    h = np.abs(_sig.sosfilt(sos, imp))
    big = np.flatnonzero(h > 0.01 * h.max())
    return int(big[-1]) + 1 if big.size else 1


def _check_uniform(time: np.ndarray, what: str) -> None:
    dt = np.diff(time)
    med = np.median(dt)
    inside = dt[dt <= _BREAK * med]  # breaks are gaps, handled as such
    dev = np.max(np.abs(inside - med)) / med if inside.size else 0.0
    if dev > _JITTER:
        raise ParameterError(
            f"{what}: the time step varies by {100 * dev:.2g} % of its median "
            f"({med:.6g} s); a low-pass filter needs a uniform rate: resample it "
            "without filtering first (a higher target rate), or fix the time stamps"
        )


def lowpass(time: ArrayLike, values: ArrayLike, cutoff_hz: float, *,
            order: int = DEFAULT_ORDER) -> np.ndarray:
    """Zero-lag Butterworth low-pass of one signal, each valid stretch on its own.

    The filter (``scipy.signal.sosfiltfilt``, odd extension at both ends of
    each stretch) is applied separately to every run of finite samples, so a
    NaN gap stays NaN and never smears into its neighbours. A time step more
    than 1.5 × the median step (dropped rows) also ends a stretch. Stretches
    of fewer than 3 samples cannot be filtered and become NaN.

    Parameters
    ----------
    time : array_like, shape (N,)
        Sample times, s (uniform apart from breaks).
    values : array_like, shape (N,)
        The signal; NaN marks a gap.
    cutoff_hz : float
        Design cutoff, Hz (gain 0.5 there, :func:`zero_lag_gain`).
    order : int, default 4
        Order of each pass.

    Returns
    -------
    ndarray, shape (N,)
        The filtered signal, NaN where `values` is NaN (and in stretches too short to filter).

    Raises
    ------
    ParameterError
        If the cutoff is not below the Nyquist frequency, or the time step is not uniform.
    """
    t = np.asarray(time, dtype=float)
    v = np.asarray(values, dtype=float)
    fs = _rate_of(t)
    cutoff_hz = _positive(cutoff_hz, "low-pass cutoff (Hz)")
    if cutoff_hz >= fs / 2:
        raise ParameterError(
            f"low-pass cutoff {cutoff_hz:g} Hz must be below the Nyquist frequency "
            f"{fs / 2:g} Hz of a signal sampled at {fs:g} Hz"
        )
    _check_uniform(t, "low-pass filter")
    sos = _butter(cutoff_hz, fs, int(order))
    pad = 3 * _reach(sos)
    out = np.full_like(v, np.nan)
    for a, b in _stretches(t, v):
        n = b - a
        if n < 3:
            continue
        out[a:b] = _sig.sosfiltfilt(sos, v[a:b], padtype="odd", padlen=min(pad, n - 1))
    return out


def _interp_stretches(t_old: np.ndarray, v: np.ndarray, t_new: np.ndarray, method: str,
                      stretches: list[tuple[int, int]]) -> np.ndarray:
    out = np.full(t_new.shape, np.nan)
    tol = 1e-6 * float(np.median(np.diff(t_old)))  # float noise of shifted clocks
    for a, b in stretches:
        lo, hi = t_old[a], t_old[b - 1]
        sel = (t_new >= lo - tol) & (t_new <= hi + tol)
        if not sel.any():
            continue
        tq = np.clip(t_new[sel], lo, hi)
        n = b - a
        if n == 1:
            out[sel] = v[a]
        elif method == "nearest":
            idx = np.clip(np.searchsorted(t_old[a:b], tq), 1, n - 1)
            left = t_old[a:b][idx - 1]
            right = t_old[a:b][idx]
            pick = np.where(tq - left <= right - tq, idx - 1, idx)
            out[sel] = v[a:b][pick]
        elif method == "cubic" and n >= 4:
            out[sel] = CubicSpline(t_old[a:b], v[a:b], bc_type="not-a-knot")(tq)
        else:
            out[sel] = np.interp(tq, t_old[a:b], v[a:b])
    return out


# ---------------------------------------------------------------- resample
def resample(trial: Trial, time: ArrayLike, *, method: str = "cubic",
             cutoff_hz: float | None = None, order: int = DEFAULT_ORDER,
             cutoff_fraction: float = DEFAULT_CUTOFF_FRACTION) -> Trial:
    """Resample a trial onto a new time base, without aliasing and without bridging gaps.

    Going down in rate (new rate below the trial's), every signal is first
    low-passed by :func:`lowpass` (zero-lag Butterworth of order `order`, at
    `cutoff_hz`, by default ``cutoff_fraction`` × the new Nyquist frequency);
    going up, or at the same rate, it is only interpolated. Interpolation is a
    cubic spline (``method="cubic"``, not-a-knot) or linear, always within one
    valid stretch: a new sample that falls in a gap, or outside the trial,
    is NaN. Flags (``*_contact``, ``*_flag``) take the nearest sample and are
    never filtered.

    Parameters
    ----------
    trial : Trial
        The trial to resample (uniform rate if it must be filtered).
    time : array_like, shape (M,)
        The new time base, s (same clock as ``trial.time``), strictly increasing.
    method : {"cubic", "linear"}
        Interpolation.
    cutoff_hz : float, optional
        Low-pass cutoff when going down in rate (default: `cutoff_fraction` × new Nyquist).
    order : int, default 4
        Butterworth order of each pass.
    cutoff_fraction : float, default 0.8
        Default cutoff as a fraction of the new Nyquist frequency.

    Returns
    -------
    Trial
        Same name, source and metadata, new time base, plus
        ``metadata["resampling"]``: ``from_hz``, ``to_hz``, ``filter`` (text,
        or "none (not downsampling)"), ``cutoff_hz``, ``order``, ``passes``,
        ``gain_at_new_nyquist`` and ``..._db`` (stated attenuation of the
        filter at the new Nyquist frequency), ``edge_reach_s`` (samples within
        this of a gap or an end are affected by the filter's end treatment),
        ``interpolation``, ``flags``.

    Raises
    ------
    ParameterError
        Unknown `method`, a bad cutoff, or a non-uniform trial that must be filtered.
    TrialFormatError
        If `time` is not a valid time base.
    """
    if method not in _METHODS:
        raise ParameterError(f"resample method must be one of {', '.join(_METHODS)}, got {method!r}")
    t_new = Trial(time, {}, name=f"{trial.name} (new time base)").time
    from_hz = _rate_of(trial.time)
    to_hz = _rate_of(t_new)
    down = to_hz < from_hz * (1 - 1e-9)
    record: dict[str, Any] = {"from_hz": from_hz, "to_hz": to_hz}
    if down:
        fc = (cutoff_fraction * to_hz / 2) if cutoff_hz is None else _positive(cutoff_hz, "cutoff_hz")
        if fc >= from_hz / 2:
            raise ParameterError(
                f"{_trial_label(trial)}: cutoff {fc:g} Hz is not below the Nyquist "
                f"frequency {from_hz / 2:g} Hz of the trial"
            )
        _check_uniform(trial.time, _trial_label(trial))
        sos = _butter(fc, from_hz, int(order))
        gain = zero_lag_gain(to_hz / 2, fc, from_hz, int(order)) if to_hz / 2 < from_hz / 2 else float("nan")
        record.update({
            "filter": f"{_ordinal(int(order))}-order zero-lag Butterworth low-pass at {_fmt_hz(fc)} Hz",
            "cutoff_hz": float(fc), "order": int(order), "passes": 2,
            "gain_at_new_nyquist": float(gain),
            "gain_at_new_nyquist_db": float(20 * np.log10(gain)) if gain > 0 else float("-inf"),
            "edge_reach_s": _reach(sos) / from_hz,
        })
    else:
        record.update({"filter": "none (not downsampling)", "cutoff_hz": None, "order": None,
                       "passes": 0})
    record["interpolation"] = method
    record["interpolation_detail"] = _INTERP_TEXT[method]
    record["flags"] = "nearest sample, not filtered"

    new: dict[str, np.ndarray] = {}
    for name, v in trial.signals.items():
        flag = _is_flag(name)
        vals = lowpass(trial.time, v, record["cutoff_hz"], order=int(order)) if down and not flag else v
        st = _stretches(trial.time, vals)
        new[name] = _interp_stretches(trial.time, vals, t_new, "nearest" if flag else method, st)
    meta = dict(trial.metadata)
    meta["resampling"] = record
    return Trial(t_new, new, metadata=meta, name=trial.name, source=trial.source)


# ---------------------------------------------------------------- offsets
@dataclass(frozen=True)
class ClockOffset:
    """A clock offset between two sources and how it was found.

    Attributes
    ----------
    seconds : float
        Added to the force trial's time to put it on the kinematic clock (s).
    method : str
        ``"given"``, ``"event:LABEL"`` or ``"xcorr"``.
    quality : dict
        How well it is determined (keys depend on the method; see the functions).
    """

    seconds: float
    method: str
    quality: dict = field(default_factory=dict)


def parabolic_peak(x: np.ndarray, y: np.ndarray, j: int) -> tuple[float, float]:
    """Sub-sample location and height of the maximum ``y[j]`` of a sampled curve on the grid `x`.

    The parabola through ``y[j-1], y[j], y[j+1]`` (evenly spaced `x`) gives the
    vertex; at the ends, next to a NaN, or without a strict maximum, ``(x[j], y[j])``.

    Examples
    --------
    >>> x = np.arange(5.0)
    >>> [round(v, 9) for v in parabolic_peak(x, -(x - 2.3) ** 2, 2)]
    [2.3, 0.0]
    """
    xj, yj = float(x[j]), float(y[j])
    if 0 < j < len(x) - 1 and np.all(np.isfinite(y[j - 1:j + 2])):
        y0, y1, y2 = y[j - 1], y[j], y[j + 1]
        den = y0 - 2 * y1 + y2
        if den < 0:
            delta = 0.5 * (y0 - y2) / den
            return float(xj + delta * (x[j + 1] - x[j])), float(y1 - 0.25 * (y0 - y2) * delta)
    return xj, yj


def given_offset(seconds: float) -> ClockOffset:
    """A clock offset given by the user (s, added to the force time)."""
    try:
        s = float(seconds)
    except (TypeError, ValueError):
        raise ParameterError(f"clock offset must be a number of seconds, got {seconds!r}") from None
    if not np.isfinite(s):
        raise ParameterError(f"clock offset must be a finite number of seconds, got {seconds!r}")
    return ClockOffset(s, "given", {})


def _event_time(tr: Trial, label: str, role: str, occurrence: int) -> float:
    events = tr.metadata.get("events") or []
    labels = [str(e.get("label", "")).strip() for e in events]
    hits = [i for i, lab in enumerate(labels) if lab == label]
    if not hits:  # forgive the case only when that is unambiguous
        low = [i for i, lab in enumerate(labels) if lab.lower() == label.lower()]
        hits = low if len({labels[i] for i in low}) == 1 else []
    if len(hits) <= occurrence:
        have = ", ".join(dict.fromkeys(labels)) or "(no events)"
        n = f"occurrence {occurrence + 1} of " if occurrence else ""
        raise MissingSignalError(
            f"the {role} ({_trial_label(tr)}) has no {n}event {label!r} to align on; "
            f"its events are: {have}; choose a label both sources have, or --align xcorr / offset:SECONDS"
        )
    return float(events[hits[occurrence]]["time"])


def offset_from_event(kin_trial: Trial, force_trial: Trial, label: str, *,
                      occurrence: int = 0) -> ClockOffset:
    """Clock offset from an event both sources carry in ``metadata["events"]``.

    Parameters
    ----------
    kin_trial, force_trial : Trial
        Each with ``metadata["events"]``: a list of ``{"label", "time", ...}``
        (times in s on that trial's clock), as :func:`skatesim.io.c3d.read_c3d` gives.
    label : str
        Event label (exact; a case-insensitive match is used when it is unique).
    occurrence : int, default 0
        Which occurrence of the label (0: the first) in each source.

    Returns
    -------
    ClockOffset
        ``seconds = t_event(kin) - t_event(force)``, method ``"event:LABEL"``,
        quality ``{"kin_event_time_s", "force_event_time_s"}``.

    Raises
    ------
    MissingSignalError
        If either source lacks the event (names the source and its events).
    """
    tk = _event_time(kin_trial, label, "kinematic source", occurrence)
    tf = _event_time(force_trial, label, "force source", occurrence)
    return ClockOffset(tk - tf, f"event:{label}", {"kin_event_time_s": tk, "force_event_time_s": tf})


def _com_z_name(tr: Trial, com) -> str:
    if isinstance(com, str):
        name = f"{com}_z" if f"{com}_z" in tr or com not in tr else com
    else:
        names = list(com)
        if not names:
            raise ParameterError("com must be a point name or the names of its x, y, z signals")
        name = names[-1]
    if name not in tr:
        raise MissingSignalError(
            f"cross-correlation needs the vertical COM signal {name!r}, which "
            f"{_trial_label(tr)} does not have; it has: {', '.join(tr.columns) or '(none)'}; "
            "pass com=POINT or com=(x, y, z names)"
        )
    return name


def _force_names(tr: Trial, force) -> list[str]:
    if force is None:
        names = sorted((n for n in tr.columns if n.startswith("plate") and n.endswith("_force_z")),
                       key=lambda n: (len(n), n))
        if not names:
            raise MissingSignalError(
                f"cross-correlation needs vertical forces plate{{k}}_force_z, which "
                f"{_trial_label(tr)} does not have; it has: {', '.join(tr.columns) or '(none)'}"
            )
        return names
    names = [force] if isinstance(force, str) else list(force)
    missing = [n for n in names if n not in tr]
    if missing or not names:
        raise MissingSignalError(
            f"cross-correlation needs force signal(s) {', '.join(missing) or '(none given)'}, "
            f"which {_trial_label(tr)} does not have; it has: {', '.join(tr.columns) or '(none)'}"
        )
    return names


def _trim_edges(t: np.ndarray, v: np.ndarray, seconds: float) -> np.ndarray:
    # Filter end treatment and differencing are unreliable near each end of a stretch.
    out = v.copy()
    for a, b in _stretches(t, v):
        out[a:b][(t[a:b] < t[a] + seconds) | (t[a:b] > t[b - 1] - seconds)] = np.nan
    return out


def _pearson(x: np.ndarray, y: np.ndarray) -> tuple[float, int]:
    m = np.isfinite(x) & np.isfinite(y)
    n = int(m.sum())
    if n < 3:
        return float("nan"), n
    xa, ya = x[m] - x[m].mean(), y[m] - y[m].mean()
    den = np.sqrt((xa @ xa) * (ya @ ya))
    return (float(xa @ ya / den) if den > 0 else float("nan")), n


def offset_from_xcorr(kin_trial: Trial, force_trial: Trial, *, mass: float | None = None,
                      com: str | Sequence[str] = ("com_x", "com_y", "com_z"),
                      force: str | Sequence[str] | None = None, max_lag: float | None = None,
                      cutoff_hz: float = XCORR_CUTOFF_HZ, min_overlap: float = 0.5,
                      g: float = G) -> ClockOffset:
    """Clock offset that best lines up ``m (z'' + g)`` of the COM with the total vertical force.

    Newton's law in z for the whole body: the summed vertical ground reaction
    force is ``m (a_z + g)``. The COM height is low-passed (zero-lag
    Butterworth, `cutoff_hz`) and differenced twice (central second
    difference); the summed vertical force is low-passed by the same filter at
    its own rate, so both carry the same frequency content and the filter adds
    no lag. The normalised (Pearson) correlation of the two is computed for
    trial offsets ``d`` (force evaluated at ``t_kin - d``): first at the
    kinematic step, then at the force step around the best, and the peak is
    refined by a parabola through the three best points.

    Parameters
    ----------
    kin_trial : Trial
        Kinematics with the COM (m).
    force_trial : Trial
        Forces (N) on their own clock and rate.
    mass : float, optional
        Body mass, kg (default ``kin_trial.metadata["mass"]``).
    com : str or sequence of str
        A point name ``p`` (uses ``p_z``) or the names of the x, y, z signals (uses the last).
    force : str or sequence of str, optional
        Vertical force signals to sum (default: every ``plate{k}_force_z``).
    max_lag : float, optional
        Largest ``|offset|`` searched, s (default: every offset with enough overlap).
    cutoff_hz : float, default 10
        Low-pass applied to both signals, Hz (lowered to 0.8 × the kinematic
        Nyquist frequency if needed).
    min_overlap : float, default 0.5
        Least overlap for an offset to be tried, as a fraction of the shorter trial's duration.
    g : float, default 9.81
        Gravitational acceleration, m/s^2.

    Returns
    -------
    ClockOffset
        Method ``"xcorr"``; quality: ``peak_correlation`` (normalised
        correlation at the offset, 1 = same shape), ``residual_rms_N`` (RMS of
        measured minus ``m (z'' + g)`` after alignment, N),
        ``residual_relative`` (that over the SD of the measured force; a wrong
        mass shows here, not in the correlation), ``mass_fit_kg`` (the mass
        that would minimise the residual), ``second_peak_correlation`` and
        ``second_peak_offset_s`` (the best other local peak: an ambiguity when
        close to the first), ``overlap_s``, ``samples``, ``cutoff_hz``,
        ``at_search_edge``.

    Raises
    ------
    MissingSignalError
        If the COM or force signals are absent.
    ParameterError
        If the mass is missing or not positive, or no offset has enough overlap.
    """
    if mass is None:
        mass = kin_trial.metadata.get("mass")
        if mass is None:
            raise ParameterError(
                "cross-correlation needs the body mass (kg): pass mass=..., or put 'mass' "
                f"in the metadata of {_trial_label(kin_trial)}"
            )
    mass = _positive(mass, "mass (kg)")
    zname = _com_z_name(kin_trial, com)
    fnames = _force_names(force_trial, force)

    tk = kin_trial.time
    fk = kin_trial.sample_rate
    ff = force_trial.sample_rate
    fc = min(_positive(cutoff_hz, "cutoff_hz"), DEFAULT_CUTOFF_FRACTION * fk / 2)
    trim = 1.0 / fc
    dtk = float(np.median(np.diff(tk)))
    z = lowpass(tk, kin_trial[zname], fc)
    acc = np.full_like(z, np.nan)
    acc[1:-1] = (z[2:] - 2 * z[1:-1] + z[:-2]) / dtk**2
    # A second difference across a time break is meaningless: drop samples next to breaks.
    brk = np.flatnonzero(np.diff(tk) > _BREAK * dtk)
    acc[np.clip(np.concatenate([brk, brk + 1]), 0, len(acc) - 1)] = np.nan
    model = _trim_edges(tk, mass * (acc + g), trim)

    tf = force_trial.time
    fz = np.sum([force_trial[n] for n in fnames], axis=0)
    fz = _trim_edges(tf, lowpass(tf, fz, fc), trim)
    if not np.isfinite(model).sum() >= 3 or not np.isfinite(fz).sum() >= 3:
        raise TrialTooShortError(
            f"cross-correlation: after the {fc:g} Hz low-pass and {trim:.3g} s trimmed at "
            "each end of every valid stretch, too few samples are left "
            f"({_trial_label(kin_trial)} lasts {kin_trial.duration:.3g} s, "
            f"{_trial_label(force_trial)} {force_trial.duration:.3g} s)"
        )

    def fz_at(d: float) -> np.ndarray:
        return np.interp(tk - d, tf, fz, left=np.nan, right=np.nan)

    need = min_overlap * min(kin_trial.duration, force_trial.duration)
    lo = tk[0] - tf[-1] + need
    hi = tk[-1] - tf[0] - need
    if max_lag is not None:
        ml = _positive(max_lag, "max_lag (s)")
        lo, hi = max(lo, -ml), min(hi, ml)
    if hi < lo:
        raise ParameterError(
            f"cross-correlation: no offset within the search range gives an overlap of "
            f"{need:.3g} s ({100 * min_overlap:g} % of the shorter trial); the kinematics span "
            f"{tk[0]:.4g}–{tk[-1]:.4g} s, the forces {tf[0]:.4g}–{tf[-1]:.4g} s on their clocks"
            + (f", searched |offset| <= {max_lag:g} s" if max_lag is not None else "")
        )

    def scan(lags: np.ndarray) -> np.ndarray:
        return np.array([_pearson(model, fz_at(d))[0] for d in lags])

    coarse = np.arange(lo, hi + 0.5 * dtk, dtk)
    rc = scan(coarse)
    if not np.isfinite(rc).any():
        raise ParameterError("cross-correlation: the signals never overlap with valid samples")
    kbest = int(np.nanargmax(rc))
    step = min(dtk, 1.0 / ff)
    fine = coarse[kbest] + np.arange(-2 * dtk, 2 * dtk + 0.5 * step, step)
    fine = fine[(fine >= lo - 1e-12) & (fine <= hi + 1e-12)]
    rf = scan(fine)
    if not np.isfinite(rf).any():  # cannot happen with a finite coarse peak; kept as a guard
        fine, rf = coarse[kbest:kbest + 1], rc[kbest:kbest + 1]
    j = int(np.nanargmax(rf))
    d, peak = parabolic_peak(fine, rf, j)
    at_edge = bool(kbest == 0 or kbest == len(coarse) - 1)

    # Best other local peak: at least half a period of the cutoff away from the first.
    sep = max(0.5 / fc, 2 * dtk)
    locmax = [i for i in range(1, len(rc) - 1)
              if np.isfinite(rc[i]) and rc[i] >= rc[i - 1] and rc[i] >= rc[i + 1]
              and abs(coarse[i] - d) > sep]
    if locmax:
        i2 = max(locmax, key=lambda i: rc[i])
        second, second_d = float(rc[i2]), float(coarse[i2])
    else:
        second, second_d = float("nan"), float("nan")

    meas = fz_at(d)
    ok = np.isfinite(meas) & np.isfinite(model)
    res = meas[ok] - model[ok]
    rms = float(np.sqrt(np.mean(res**2)))
    sd = float(np.std(meas[ok]))
    base = (acc + g)[ok]
    m_fit = float(meas[ok] @ base / (base @ base))
    quality = {
        "peak_correlation": peak,
        "residual_rms_N": rms,
        "residual_relative": rms / sd if sd > 0 else float("inf"),
        "mass_kg": mass,
        "mass_fit_kg": m_fit,
        "second_peak_correlation": second,
        "second_peak_offset_s": second_d,
        "overlap_s": float(tk[ok][-1] - tk[ok][0]),
        "samples": int(ok.sum()),
        "cutoff_hz": float(fc),
        "com_signal": zname,
        "force_signals": list(fnames),
        "at_search_edge": at_edge,
    }
    if at_edge:
        warn(f"cross-correlation: the best offset {d:.4f} s is at the edge of the search range; "
             "widen max_lag, or the sources may not match")
    elif peak < MIN_GOOD_CORRELATION or quality["residual_relative"] > MAX_GOOD_RESIDUAL:
        warn(f"cross-correlation offset {d:.4f} s is poorly determined: correlation {peak:.3f}, "
             f"residual {quality['residual_relative']:.2f} of the force SD (mass {mass:g} kg; "
             f"the forces suggest {m_fit:.4g} kg); check the mass, the COM and the force signals")
    return ClockOffset(d, "xcorr", quality)


# -------------------------------------------------------------------- join
def _shifted(tr: Trial, offset: float) -> Trial:
    meta = dict(tr.metadata)
    if meta.get("events"):
        meta["events"] = [{**e, "time": float(e["time"]) + offset} for e in meta["events"]]
    return Trial(tr.time + offset, tr.signals, metadata=meta, name=tr.name, source=tr.source)


def join(kin_trial: Trial, force_trial: Trial, *, offset: float | ClockOffset,
         rate: float | None = None, method: str = "cubic") -> tuple[Trial, dict]:
    """Put the forces on the kinematic clock and time base, and merge the two trials.

    Parameters
    ----------
    kin_trial : Trial
        Kinematics (its clock is kept).
    force_trial : Trial
        Forces, on their own clock and rate.
    offset : float or ClockOffset
        Added to the force time (``t_kin = t_force + offset``), s; a
        :class:`ClockOffset` from :func:`offset_from_event`,
        :func:`offset_from_xcorr` or :func:`given_offset` keeps how it was found.
    rate : float, optional
        If given, both are resampled onto a uniform base at this rate (Hz)
        over the overlap; otherwise the forces go onto the kinematic samples in the overlap.
    method : {"cubic", "linear"}
        Interpolation of :func:`resample`.

    Returns
    -------
    trial : Trial
        The overlap, with the kinematic signals then the force signals, the
        kinematic metadata plus ``alignment`` (the report), ``force_events``
        (the force source's events on the kinematic clock) and
        ``force_resampling``.
    report : dict
        ``offset_s``, ``offset_method``, ``offset_quality``, ``kin_rate_hz``,
        ``force_rate_hz``, ``rate_hz``, ``overlap_s`` ([t0, t1] on the
        kinematic clock), ``n_samples``, ``force_resampling`` and
        ``kin_resampling`` (the records of :func:`resample`; the latter None
        without `rate`), ``force_filter`` (its text).

    Raises
    ------
    ParameterError
        If the two do not overlap after the shift.
    TrialTooShortError
        If the overlap holds fewer than 2 samples of the target time base.
    TrialFormatError
        If both trials have a signal of the same name.
    """
    off = offset if isinstance(offset, ClockOffset) else given_offset(offset)
    clash = [n for n in force_trial.columns if n in kin_trial]
    if clash:
        raise TrialFormatError(
            f"cannot join: both {_trial_label(kin_trial)} and {_trial_label(force_trial)} have "
            f"signal(s) {', '.join(clash)}; drop or rename them in one source"
        )
    ft = _shifted(force_trial, off.seconds)
    t0 = max(kin_trial.time[0], ft.time[0])
    t1 = min(kin_trial.time[-1], ft.time[-1])
    spans = (f"the kinematics span {kin_trial.time[0]:.4f}–{kin_trial.time[-1]:.4f} s; the "
             f"forces, shifted by {off.seconds:+.4f} s ({off.method}), span "
             f"{ft.time[0]:.4f}–{ft.time[-1]:.4f} s")
    if t1 <= t0:
        raise ParameterError(f"cannot join: no overlap in time: {spans}; check the offset and the files")
    if rate is None:
        target = kin_trial.time[(kin_trial.time >= t0) & (kin_trial.time <= t1)]
    else:
        target = uniform_time(t0, t1, _positive(rate, "rate (Hz)"))
    if target.size < 2:
        raise TrialTooShortError(
            f"cannot join: the overlap {t0:.4f}–{t1:.4f} s holds {target.size} sample(s) of the "
            f"target time base, a trial needs at least 2 ({spans}); the force recording is too short"
        )
    kin_rec = None
    if rate is None:
        kin = kin_trial.slice(t0, t1)
    else:
        kin = resample(kin_trial, target, method=method)
        kin_rec = kin.metadata["resampling"]
    forces = resample(ft, target, method=method)
    rec = forces.metadata["resampling"]
    report = {
        "offset_s": float(off.seconds),
        "offset_method": off.method,
        "offset_quality": dict(off.quality),
        "kin_rate_hz": _rate_of(kin_trial.time),
        "force_rate_hz": _rate_of(force_trial.time),
        "rate_hz": _rate_of(target),
        "overlap_s": [float(target[0]), float(target[-1])],
        "n_samples": int(target.size),
        "force_filter": rec["filter"],
        "force_resampling": rec,
        "kin_resampling": kin_rec,
    }
    meta = dict(kin.metadata)
    meta.pop("resampling", None)
    if kin_rec is not None:
        meta["kin_resampling"] = kin_rec
    meta["force_resampling"] = rec
    meta["force_events"] = list(ft.metadata.get("events") or [])
    meta["alignment"] = report
    meta["sources"] = {
        "kinematics": {"name": kin_trial.name, "source": kin_trial.source},
        "forces": {"name": force_trial.name, "source": force_trial.source},
    }
    signals = dict(kin.signals)
    signals.update(forces.signals)
    return Trial(target, signals, metadata=meta, name=kin_trial.name, source=kin_trial.source), report


def format_join_report(report: Mapping) -> str:
    """The report of :func:`join` as a few text lines (for the CLI)."""
    q = report.get("offset_quality") or {}
    lines = [f"clock offset: {report['offset_s']:+.4f} s (forces + offset = kinematic clock), "
             f"from {report['offset_method']}"]
    if "peak_correlation" in q:
        lines.append(
            f"  cross-correlation {q['peak_correlation']:.3f}, residual "
            f"{q['residual_rms_N']:.3g} N ({100 * q['residual_relative']:.1f} % of the force SD), "
            f"mass {q['mass_kg']:g} kg (forces suggest {q['mass_fit_kg']:.4g} kg)")
    elif "kin_event_time_s" in q:
        lines.append(f"  event at {q['kin_event_time_s']:.4f} s (kinematics), "
                     f"{q['force_event_time_s']:.4f} s (forces)")
    lines.append(
        f"forces {report['force_rate_hz']:.6g} Hz -> {report['rate_hz']:.6g} Hz: "
        f"{report['force_filter']}, {report['force_resampling']['interpolation']} interpolation")
    lines.append(f"overlap kept: {report['overlap_s'][0]:.4f} to {report['overlap_s'][1]:.4f} s "
                 f"({report['n_samples']} samples)")
    return "\n".join(lines)
