"""Signal processing: smooth parametrisations of measured coordinates.

Currently the linear-plus-Fourier fit of Schwab et al. (eq. 16), single and
piecewise (stroke by stroke, on extended windows).
"""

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
]
