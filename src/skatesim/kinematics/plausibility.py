"""Is this motion skating? A check on the forward speed before a model is fitted to it.

A stationary trial, positions in the wrong unit or a file whose axes were not
converted (forward along y, or travelling in -x) would otherwise reach the
fits and fail deep inside them (a zero characteristic value) or give numbers
that mean nothing. The ranges are wide: they catch unit and axis mistakes, not
slow skaters.
"""

from __future__ import annotations

import numpy as np

from skatesim.errors import UnitsError

__all__ = ["FORWARD_SPEED_RANGE", "check_forward_speed"]

#: Plausible mean forward speed (m/s) per discipline: from a slow training lap to a sprint.
#: Speed skating: elite 500 m races average about 14 m/s, recreational laps about 5 m/s.
#: Ski skating: 2-9 m/s in races and roller-ski tests.
FORWARD_SPEED_RANGE = {"speed_skating": (1.5, 20.0), "ski_skating": (0.8, 12.0)}


def check_forward_speed(time, x, y=None, *, discipline: str = "speed_skating", what: str = "the trial",
                        signal: str = "body_x") -> float:
    """Refuse a forward motion that is implausible for skating; return the mean forward speed.

    Parameters
    ----------
    time : ndarray, shape (N,)
        s.
    x, y : ndarray, shape (N,)
        Forward and (optionally) lateral position of the body, m, project frame.
    discipline : {"speed_skating", "ski_skating"}
    what : str
        Who asks, for the message (e.g. "model 'three-mass-2d'").
    signal : str
        Name of the forward-position signal, for the message.

    Returns
    -------
    float
        Mean forward speed, m/s.

    Raises
    ------
    UnitsError
        Mean forward speed outside :data:`FORWARD_SPEED_RANGE`, naming the likely
        cause (stationary, wrong unit, axes not converted) and the fix.
    """
    t = np.asarray(time, float)
    x = np.asarray(x, float)
    lo, hi = FORWARD_SPEED_RANGE.get(discipline, FORWARD_SPEED_RANGE["speed_skating"])
    duration = float(t[-1] - t[0])
    v = float((x[-1] - x[0]) / duration) if duration > 0 else 0.0
    lateral = float(np.ptp(np.asarray(y, float)) / duration) if y is not None and duration > 0 else 0.0
    if lo <= v <= hi:
        return v
    label = discipline.replace("_", " ")
    if v < 0 and lo <= -v <= hi:
        cause = (f"the skater moves backwards along x ({v:.3g} m/s): the file's forward axis points the other "
                 "way; convert with --frame (e.g. 'x=-x,y=-y,z=+z')")
    elif abs(v) < lo and lateral > lo:
        cause = ("the body moves mostly sideways: forward is probably another axis of the file; convert with "
                 "--frame naming the file's forward axis as x")
    elif abs(v) < 0.05:
        cause = "the body does not travel: is this a stationary or calibration trial?"
    elif abs(v) < lo:
        factor = lo / max(abs(v), 1e-12)
        unit = "cm labelled mm" if 5 < factor < 20 else ("m labelled mm" if factor > 200 else "a smaller unit")
        cause = (f"too slow for {label}: the positions may be in {unit}; check the units in the sidecar "
                 '("units": {"position": ...}) or the C3D POINT:UNITS')
    else:
        cause = ('too fast: the positions are probably in mm or cm labelled m; set "units": {"position": "mm"} '
                 "(or cm) in the sidecar")
    raise UnitsError(
        f"{what}: the mean forward speed from {signal} is {v:.3g} m/s, outside the {lo:g}-{hi:g} m/s of "
        f"{label}; {cause}"
    )
