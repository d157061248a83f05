"""Markerless analyses with ``point-mass-grf`` (Zhu et al.): the pre-model-object entry point.

The model is :data:`skatesim.models.point_mass_grf.MODEL`; run it with
``skatesim.analyze(trial, model="point-mass-grf", optimize=True, ...)``.
:func:`analyze_markerless` is that call under its former name and signature;
:func:`force_errors` and :func:`format_markerless_summary` are re-exported
from :mod:`skatesim.models.point_mass_grf` and :mod:`skatesim.report.markerless`.
"""

from __future__ import annotations

from .grf.ga import GASettings
from .models.point_mass_grf import force_errors

__all__ = ["analyze_markerless", "format_markerless_summary", "force_errors"]


def format_markerless_summary(summary: dict) -> str:
    """Plain-text summary for the terminal (:func:`skatesim.report.markerless.format_markerless_summary`)."""
    from .report.markerless import format_markerless_summary as fmt  # matplotlib only when used
    return fmt(summary)


def analyze_markerless(trial, *, overrides=None, optimize: bool = False, ga: GASettings = GASettings(),
                       span: float = 0.3, segments: str = "de-leva", ds_min: float = 1 / 15,
                       ds_max: float = 1 / 5, show_progress: bool = False, workers: int = 1, drag=None):
    """Estimate skate forces from a keypoint (or COM-level) trial.

    The same as ``skatesim.analyze(trial, model="point-mass-grf", ...)`` with
    these options.

    Parameters
    ----------
    trial : Trial
    overrides : dict, optional
        ``--set`` values (mass, mu, k, g).
    optimize : bool
        Also run the genetic algorithm (the optimised approach); the result
        columns then hold its forces.
    ga : skatesim.grf.ga.GASettings
        Table 6 settings and seed.
    span, segments, ds_min, ds_max
        Pre-processing, see :func:`skatesim.models.point_mass_grf.inputs_from`.
    show_progress : bool
        Progress bar on standard error while the GA runs.
    workers : int
        Threads for the GA's candidate evaluations (same result for any value).
    drag : callable, optional
        Air-drag law replacing the default quadratic one (eq. 9 is pluggable):
        velocity (…, N, 3) -> force (…, N, 3), N; give it a ``describe()``
        method for the summary.

    Returns
    -------
    skatesim.analysis.Analysis
    """
    from .analysis import analyze

    return analyze(trial, model="point-mass-grf", overrides=overrides, show_progress=show_progress,
                   optimize=optimize, ga=ga, span=span, segments=segments, ds_min=ds_min, ds_max=ds_max,
                   workers=workers, drag=drag)
