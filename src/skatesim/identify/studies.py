"""Verification studies of Schwab et al. section 6: sensitivity (Fig. 8) and false data (Fig. 9).

Both reuse one set of pre-processed model inputs and evaluate J_min
(:class:`skatesim.identify.fit.Objective`) many times.

* Sensitivity: J_min as one parameter (alpha, k1, m) varies about its
  fitted value with the others held fixed. A flat curve means the data say
  little about that parameter.
* False data: ``A cos(2 pi t / T)`` (T the stroke time) is added to the
  measured body velocity in x or y, alpha and k1 are refitted for each A,
  and J_min is recorded. If the model explains the motion, rather than
  being flexible enough to fit anything, the minimum lies at A = 0.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..parameters import parameter_info
from ..progress import progress
from .fit import Objective, fit_parameters


def sensitivity(model, inputs, params, names=("alpha", "k1", "mass"), *, span: float = 0.3,
                points: int = 13, show_progress: bool = True) -> pd.DataFrame:
    """J_min along each parameter about its value in ``params``.

    Parameters
    ----------
    model : module
    inputs : model inputs
    params : parameter dataclass
        The fitted (or nominal) values.
    names : sequence of str
        Parameters to vary one at a time.
    span : float
        Relative half-width of the range (0.3: from 0.7x to 1.3x the value),
        clipped to the parameter's physical range.
    points : int
        Values per parameter (odd, so the nominal value is one of them).

    Returns
    -------
    DataFrame
        Columns ``parameter, value, relative, J_min, nominal`` (nominal is
        True on the row of the nominal value).
    """
    points = int(points) | 1
    rows = []
    jobs = [(n, k) for n in names for k in range(points)]
    objectives = {n: Objective(model, inputs, params, [n]) for n in names}
    for n, k in progress(jobs, label="sensitivity", enabled=show_progress):
        nominal = float(getattr(params, n))
        lo, hi = parameter_info(type(params))[n]["range"]
        rel = np.linspace(1 - span, 1 + span, points)[k]
        value = float(np.clip(nominal * rel, lo, hi))
        rows.append({"parameter": n, "value": value, "relative": value / nominal,
                     "J_min": objectives[n].j_min([value]), "nominal": k == points // 2})
    return pd.DataFrame(rows)


def false_data(model, inputs, params, *, amplitudes=None, directions=("x", "y"),
               fit_names=("alpha", "k1"), period: float | None = None,
               show_progress: bool = True) -> pd.DataFrame:
    """J_min after refitting, as a sine is added to the measured body velocity.

    Parameters
    ----------
    model : module
    inputs : model inputs
    params : parameter dataclass
        Start values of the refits (e.g. the fit to the true data).
    amplitudes : array_like, optional
        Amplitudes A in m/s (default -0.5 ... 0.5 in steps of 0.1).
    directions : sequence of {'x', 'y'}
        Velocity component(s) corrupted, one study each.
    fit_names : sequence of str
        Parameters refitted for every A.
    period : float, optional
        T in s; default the mean stroke time (Schwab et al. section 6.3).

    Returns
    -------
    DataFrame
        Columns ``direction, A, J_min`` and the refitted parameters.
    """
    amplitudes = np.round(np.arange(-0.5, 0.5001, 0.1), 10) if amplitudes is None else np.asarray(amplitudes, float)
    if period is None:
        period = float(np.mean(np.diff(inputs.schedule.times)))
    t = inputs.time
    rows = []
    jobs = [(d, a) for d in directions for a in amplitudes]
    start = params
    for d, a in progress(jobs, label="false data", enabled=show_progress):
        measured = dict(inputs.measured)
        measured[f"body_v{d}"] = np.asarray(measured[f"body_v{d}"], float) + a * np.cos(2 * np.pi * t / period)
        fit = fit_parameters(model, inputs, start, list(fit_names), measured=measured, n_starts=1)
        rows.append({"direction": d, "A": float(a), "J_min": fit.objective, **fit.fitted,
                     "n_simulations": fit.n_simulations})
    return pd.DataFrame(rows)


def fig_sensitivity(df: pd.DataFrame):
    """Fig. 8 of Schwab et al.: J_min against each parameter, nominal value marked."""
    from matplotlib.figure import Figure

    names = list(dict.fromkeys(df["parameter"]))
    fig = Figure(figsize=(4 * len(names), 3.6), layout="constrained")
    axes = fig.subplots(1, len(names), squeeze=False)[0]
    for ax, n in zip(axes, names):
        d = df[df["parameter"] == n]
        ax.plot(d["value"], d["J_min"], "k-o", ms=3)
        nom = d[d["nominal"]]
        ax.plot(nom["value"], nom["J_min"], "o", ms=8, color="k", label="fitted / nominal")
        ax.set_xlabel(n)
        ax.set_ylabel("J_min [-]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    fig.suptitle("Sensitivity of J_min to one parameter, the others held fixed (Schwab et al. Fig. 8)")
    return fig


def fig_false_data(df: pd.DataFrame):
    """Fig. 9 of Schwab et al.: J_min (after refitting) against the amplitude of the false sine."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 3.8), layout="constrained")
    ax = fig.subplots()
    for d, style in (("x", "k-o"), ("y", "k--s")):
        sel = df[df["direction"] == d]
        if len(sel):
            ax.plot(sel["A"], sel["J_min"], style, ms=4, label=f"added to body v{d}")
    ax.axvline(0, color="0.6", lw=0.8)
    ax.set_xlabel("amplitude A of A cos(2πt/T) added to the measured velocity [m/s]")
    ax.set_ylabel("J_min after refitting [-]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Fitting false data (Schwab et al. Fig. 9)")
    return fig
