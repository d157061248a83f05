"""Shape features of a force curve, to compare a model with a paper's verbal description.

Bruzzo et al. (Sports Eng.) describes its measured and simulated resultant force by its shape
("a dwell around t = 0.35 s, and a clear push around t = 0.47 s") and its
vertical component by "a first peak, a valley, a second peak". These
functions find such features objectively in a sampled curve:

* :func:`extrema` - interior local maxima and minima;
* :func:`dwells` - plateaus: interior local minima of ``|dF/dt|`` where the
  curve is nearly flat compared with its typical slope, maxima and minima
  included (a flat top or bottom is a dwell too);
* :func:`push_features` - the features of the paper's resultant: the
  touch-down peak, the push peak and the **dwell, the minimum of the curve
  between those two peaks** (not a shoulder on a flank), with the low
  stretch around it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["extrema", "dwells", "nearest", "push_features"]


def extrema(t, y, *, min_prominence: float = 0.0) -> dict:
    """Interior local maxima and minima of a sampled curve.

    Parameters
    ----------
    t, y : array_like, shape (N,)
        Times (s) and values.
    min_prominence : float
        Ignore extrema whose height above (or depth below) both neighbouring
        opposite extrema is smaller than this (units of ``y``).

    Returns
    -------
    dict
        ``"maxima"`` and ``"minima"``: lists of ``(t, y)``, in time order;
        ``"argmax"``: ``(t, y)`` of the global maximum (which may be at an end).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    d = np.diff(y)
    maxima, minima = [], []
    for i in range(1, y.size - 1):
        if d[i - 1] > 0 and d[i] <= 0:
            maxima.append(i)
        elif d[i - 1] < 0 and d[i] >= 0:
            minima.append(i)

    def prominent(i, is_max):
        left, right = y[: i + 1], y[i:]
        if is_max:
            return min(y[i] - left.min(), y[i] - right.min()) >= min_prominence
        return min(left.max() - y[i], right.max() - y[i]) >= min_prominence

    k = int(np.argmax(y))
    return {"maxima": [(float(t[i]), float(y[i])) for i in maxima if prominent(i, True)],
            "minima": [(float(t[i]), float(y[i])) for i in minima if prominent(i, False)],
            "argmax": (float(t[k]), float(y[k]))}


def dwells(t, y, *, flatness: float = 0.25) -> list:
    """Plateaus of a curve: local minima of ``|dy/dt|`` below ``flatness`` times its median.

    Parameters
    ----------
    t, y : array_like, shape (N,)
    flatness : float
        Threshold on ``|dy/dt|`` relative to its median over the record.

    Returns
    -------
    list of (t, y, slope)
        Interior plateau points, in time order (slope in units of y per s).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    s = np.abs(np.gradient(y, t))
    ref = float(np.median(s))
    out = []
    for i in range(1, s.size - 1):
        if s[i] <= s[i - 1] and s[i] < s[i + 1] and s[i] <= flatness * ref:
            out.append((float(t[i]), float(y[i]), float(np.gradient(y, t)[i])))
    return out


def nearest(points, target: float):
    """The point of ``points`` (tuples starting with a time) nearest in time to ``target``, or None."""
    if not points:
        return None
    return min(points, key=lambda p: abs(p[0] - target))


def push_features(t, y, *, min_prominence: float = 0.0, stretch: float | None = None) -> dict:
    """Touch-down peak, dwell and push peak of a push's resultant force (Bruzzo et al. (Sports Eng.) section 3).

    * touch-down peak: the first interior local maximum (of at least
      ``min_prominence``);
    * push peak: the highest interior local maximum after it; ``None`` when
      the curve has none (it rises to the end of the record, or falls
      monotonically);
    * dwell: the **minimum of the curve between the touch-down peak and the
      push peak** (with no push peak: between the touch-down peak and the
      highest later sample, which may be the last one);
    * low stretch: the contiguous samples around the dwell within
      ``stretch`` of its value.

    Parameters
    ----------
    t, y : array_like, shape (N,)
        Times (s) and the resultant force (N).
    min_prominence : float
        Ignore smaller peaks (units of ``y``).
    stretch : float, optional
        Height above the dwell that still counts as the low stretch (units of
        ``y``); default ``min_prominence`` (or 5 % of the range of ``y``).

    Returns
    -------
    dict
        ``touchdown_peak``, ``push_peak``, ``dwell``: ``(t, y)`` or None;
        ``low_stretch``: ``(t_start, t_end)`` or None.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    peaks = extrema(t, y, min_prominence=min_prominence)["maxima"]
    out = {"touchdown_peak": None, "push_peak": None, "dwell": None, "low_stretch": None}
    if not peaks:
        return out
    td = peaks[0]
    out["touchdown_peak"] = td
    later = [p for p in peaks[1:]]
    i0 = int(np.searchsorted(t, td[0]))
    if later:
        push = max(later, key=lambda p: p[1])
        out["push_peak"] = push
        i1 = int(np.searchsorted(t, push[0]))
    else:
        i1 = i0 + int(np.argmax(y[i0:]))
    if i1 - i0 < 2:
        return out
    k = i0 + 1 + int(np.argmin(y[i0 + 1:i1]))
    out["dwell"] = (float(t[k]), float(y[k]))
    if stretch is None:
        stretch = min_prominence if min_prominence > 0 else 0.05 * float(np.ptp(y))
    low = y <= y[k] + stretch
    a = k
    while a > i0 and low[a - 1]:
        a -= 1
    b = k
    while b < i1 and low[b + 1]:
        b += 1
    out["low_stretch"] = (float(t[a]), float(t[b]))
    return out
