"""Signal processing: smooth parametrisations of measured coordinates, and joining sources.

The linear-plus-Fourier fit of Schwab et al. (eq. 16), single and piecewise
(stroke by stroke, on extended windows); resampling with a zero-lag
anti-alias filter, clock offsets and the join of kinematics with forces
recorded at other rates (:mod:`skatesim.signals.align`).
"""

from skatesim.signals.align import (
    ClockOffset,
    format_join_report,
    given_offset,
    join,
    lowpass,
    offset_from_event,
    offset_from_xcorr,
    resample,
    uniform_time,
    zero_lag_gain,
)
from skatesim.signals.fourier import (
    FourierSeries,
    PiecewiseSeries,
    fit_fourier,
    fit_piecewise,
    goodness_of_fit,
)

__all__ = [
    "FourierSeries",
    "PiecewiseSeries",
    "fit_fourier",
    "fit_piecewise",
    "goodness_of_fit",
    "ClockOffset",
    "format_join_report",
    "given_offset",
    "join",
    "lowpass",
    "offset_from_event",
    "offset_from_xcorr",
    "resample",
    "uniform_time",
    "zero_lag_gain",
]
