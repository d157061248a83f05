"""Figures of the ski-skating models (Bruzzo et al. 2013, Bruzzo et al. (Sports Engineering)), no pyplot.

Every function is pure: it takes arrays or DataFrames (columns as written by
:mod:`skatesim.ski.inverse` and :mod:`skatesim.ski.forward`, SI units,
project frame x forward, y left, z up) and returns a new
:class:`matplotlib.figure.Figure`; nothing touches ``matplotlib.pyplot``.

Inverse model (Bruzzo et al. (Sports Engineering)): :func:`fig_ski_forces` (resultant, Fig. 12),
:func:`fig_ski_components` (propulsive, lateral, vertical, Figs. 14-16),
:func:`fig_ski_leg_views` (joint trajectories x-y and x-z, Figs. 10-11,
and stick figures, Fig. 17), :func:`fig_ski_angles` (prescribed Euler
angles). Both: :func:`fig_fourier_fit` (fit and residual histogram,
Figs. 5-6) and :func:`fig_bland_altman` (Fig. 13). Forward model (Bruzzo et
al. 2013): :func:`fig_ski_com` (CM trajectory, its Fig. 13) and
:func:`fig_ski_velocity` (forward velocity and the travel velocity).

Example
-------
>>> import numpy as np
>>> t = np.linspace(0, 0.55, 56)
>>> fig = fig_bland_altman(800 + 50 * np.sin(9 * t), 790 + 50 * np.sin(9 * t), "resultant force", "N")
>>> len(fig.axes)
1
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .figures import MEAS_COLOR, SIM_COLOR, _figure_legend, _new_figure

__all__ = ["fig_ski_forces", "fig_ski_components", "fig_ski_leg_views", "fig_ski_angles", "fig_fourier_fit",
           "fig_bland_altman", "fig_ski_com", "fig_ski_velocity", "fig_ski_profiles"]

PAPER_COLOR = "tab:orange"
COMPONENT_COLOR = {"force_propulsive": "tab:green", "force_lateral": "tab:purple", "force_vertical": "tab:blue"}


def _grid(ax):
    ax.grid(True, lw=0.3, alpha=0.6)


def _paper_marks(ax, marks):
    for t, label in marks or ():
        ax.axvline(t, color=PAPER_COLOR, ls="--", lw=1.0, label=label)


def fig_ski_forces(results, weight: float, paper_marks=(), measured=None) -> Figure:
    """Resultant force of the ski on the leg over the push (cf. Bruzzo et al. (Sports Engineering) Fig. 12).

    Parameters
    ----------
    results : DataFrame
        ``time``, ``force_resultant`` (N); ``force_resultant_fourier`` is drawn if present.
    weight : float
        ``m g``, N (horizontal reference line).
    paper_marks : sequence of (time, label)
        Times the paper names (dwell, push), drawn as dashed lines.
    measured : DataFrame, optional
        ``time`` and ``force_resultant_measured`` (N); drawn if present: the
        band of the printed precision ``force_resultant_band_{min,max,p05,p95}``
        and the other knee's run ``force_resultant_{knee}_knee``.
    """
    fig = _new_figure(9.0, 4.4)
    ax = fig.subplots()
    t = results["time"].to_numpy()
    if measured is not None and "force_resultant_band_min" in measured:
        tm = measured["time"].to_numpy()
        ax.fill_between(tm, measured["force_resultant_band_min"], measured["force_resultant_band_max"],
                        color=SIM_COLOR, alpha=0.12, lw=0, label="printed-precision band (min-max)")
        ax.fill_between(tm, measured["force_resultant_band_p05"], measured["force_resultant_band_p95"],
                        color=SIM_COLOR, alpha=0.22, lw=0, label="printed-precision band (5-95 %)")
    ax.plot(t, results["force_resultant"], color=SIM_COLOR, lw=1.6, label="model")
    if measured is not None:
        for col in measured.columns:
            if col.startswith("force_resultant_") and col.endswith("_knee"):
                knee = col[len("force_resultant_"):-len("_knee")]
                ax.plot(measured["time"], measured[col], color="tab:brown", lw=1.0, ls="--",
                        label=f"model, {knee} knee")
    if measured is not None and "force_resultant_fourier" in measured:
        ax.plot(measured["time"], measured["force_resultant_fourier"], color="tab:gray", lw=1.0, ls=":",
                label="Fourier fit (eq. 22)")
    if measured is not None and "force_resultant_measured" in measured:
        ax.plot(measured["time"], measured["force_resultant_measured"], color=MEAS_COLOR, lw=1.2,
                label="measured")
    ax.axhline(weight, color="tab:red", lw=1.0, ls="-.", label=f"m g = {weight:.0f} N")
    _paper_marks(ax, paper_marks)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force [N]")
    ax.set_title("Resultant force of the leg on the ski")
    _grid(ax)
    _figure_legend(fig, [ax])
    return fig


def fig_ski_components(results, paper_marks=(), measured=None) -> Figure:
    """Propulsive (x), lateral (y), vertical (z) force (cf. Bruzzo et al. (Sports Engineering) Figs. 14-16)."""
    fig = _new_figure(8.0, 7.5)
    axes = fig.subplots(3, 1, sharex=True)
    t = results["time"].to_numpy()
    titles = {"force_propulsive": "(a) propulsive, global x", "force_lateral": "(b) lateral, global y (left +)",
              "force_vertical": "(c) vertical, global z"}
    for ax, (col, title) in zip(axes, titles.items()):
        ax.plot(t, results[col], color=COMPONENT_COLOR[col], lw=1.5, label="model")
        if measured is not None and f"{col}_measured" in measured:
            ax.plot(measured["time"], measured[f"{col}_measured"], color=MEAS_COLOR, lw=1.2, label="measured")
        ax.axhline(0.0, color="0.3", lw=0.6)
        _paper_marks(ax, paper_marks)
        ax.set_ylabel("force [N]")
        ax.set_title(title, loc="left", fontsize="medium")
        _grid(ax)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("Force of the ski on the leg (minus the leg's force on the ski)")
    _figure_legend(fig, axes)
    return fig


def fig_ski_leg_views(results, measured=None, n_sticks: int = 6) -> Figure:
    """Ankle, knee and hip paths in the x-y and x-z planes (Figs. 10-11) with stick figures (Fig. 17)."""
    fig = _new_figure(10.0, 4.8)
    axes = fig.subplots(1, 2)
    colors = {"ankle": "tab:blue", "knee": "tab:green", "hip": "tab:red"}
    idx = np.linspace(0, len(results) - 1, n_sticks).round().astype(int)
    for ax, (i, j, name) in zip(axes, (("x", "y", "top view x-y"), ("x", "z", "side view x-z"))):
        for joint, c in colors.items():
            ax.plot(results[f"{joint}_{i}"], results[f"{joint}_{j}"], color=c, lw=1.4, label=joint)
        if measured is not None and f"hip_meas_{i}" in measured:
            ax.plot(measured[f"hip_meas_{i}"], measured[f"hip_meas_{j}"], color="tab:red", lw=1.0, ls=":",
                    label="hip from the measured thigh angles (Table 4)")
        for k in idx:
            xs = [results[f"{jn}_{i}"].iloc[k] for jn in colors]
            ys = [results[f"{jn}_{j}"].iloc[k] for jn in colors]
            ax.plot(xs, ys, color="0.35", lw=0.8, marker="o", ms=2.5)
        ax.set_xlabel(f"{i} [m]")
        ax.set_ylabel(f"{j} [m]")
        ax.set_title(name)
        ax.set_aspect("equal", adjustable="datalim")
        _grid(ax)
    fig.suptitle("Leg joints over the push (sticks at equal time steps)")
    _figure_legend(fig, axes)
    return fig


def fig_ski_angles(inputs) -> Figure:
    """Prescribed ZXY angles of the lower leg, the knee angle and the measured thigh angles, in degrees.

    ``inputs``: ``time``, ``lower_leg_phi/theta/psi``, ``knee_angle``,
    ``upper_leg_phi/theta/psi`` (rad; the fitted functions of the simulated leg).
    """
    fig = _new_figure(8.0, 5.0)
    axes = fig.subplots(1, 2, sharex=True)
    t = inputs["time"].to_numpy()
    names = {"phi": "φ", "theta": "θ", "psi": "ψ"}
    for k, lab in names.items():
        axes[0].plot(t, np.degrees(inputs[f"lower_leg_{k}"]), lw=1.4, label=f"lower leg {lab}²")
    axes[0].plot(t, np.degrees(inputs["knee_angle"]), lw=1.4, color="k", ls="--", label="knee ψ³ − ψ²")
    for k, lab in names.items():
        axes[1].plot(t, np.degrees(inputs[f"upper_leg_{k}"]), lw=1.4, label=f"upper leg {lab}³")
    axes[0].set_title("prescribed (lower leg; knee from both segments)")
    axes[1].set_title("upper leg as measured (fitted)")
    for ax in axes:
        ax.set_xlabel("time [s]")
        ax.set_ylabel("angle [deg]")
        _grid(ax)
    _figure_legend(fig, axes)
    return fig


def fig_fourier_fit(t, y, fit, *, label: str, unit: str, r: float, w: float) -> Figure:
    """A free-w Fourier fit (eq. 19 / 22) and its residual histogram (Bruzzo et al. (Sports Engineering) Figs. 5-6)."""
    fig = _new_figure(10.0, 4.0)
    ax, axh = fig.subplots(1, 2, width_ratios=(2, 1))
    ax.plot(t, y, ls="none", marker=".", ms=3, color=MEAS_COLOR, label="samples")
    ax.plot(t, fit, color=SIM_COLOR, lw=1.4, label=f"Fourier fit, w = {w:.3f} rad/s, r = {r:.4f}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"{label} [{unit}]")
    _grid(ax)
    res = np.asarray(fit) - np.asarray(y)
    n_bins = int(np.clip(round(np.sqrt(res.size)), 5, 40))
    axh.hist(res, bins=n_bins, color="tab:blue", alpha=0.8)
    axh.set_xlabel(f"residual fit − samples [{unit}]")
    axh.set_ylabel("count")
    _grid(axh)
    fig.suptitle(f"Fourier fit with free fundamental frequency: {label}")
    _figure_legend(fig, [ax])
    return fig


def fig_bland_altman(model, measured, label: str, unit: str) -> Figure:
    """Bland-Altman: difference against mean, bias and 95 % limits (Bruzzo et al. (Sports Engineering) Fig. 13)."""
    from ..ski.agreement import bland_altman

    ba = bland_altman(model, measured)
    fig = _new_figure(7.0, 4.5)
    ax = fig.subplots()
    ax.plot(ba["mean"], ba["difference"], ls="none", marker=".", ms=4, color="tab:blue", label="pairs")
    ax.axhline(ba["bias"], color="k", lw=1.2, label=f"bias {ba['bias']:.2f} {unit}")
    for v, name in ((ba["lower"], "lower"), (ba["upper"], "upper")):
        ax.axhline(v, color="tab:red", ls="--", lw=1.0, label=f"95 % limit {v:.2f} {unit}" if name == "lower" else None)
    ax.set_xlabel(f"mean of the two [{unit}]")
    ax.set_ylabel(f"difference [{unit}]")
    ax.set_title(f"Bland-Altman: {label} ({100 * ba['within']:.0f} % of {ba['n']} pairs inside the limits)")
    _grid(ax)
    _figure_legend(fig, [ax])
    return fig


def fig_ski_com(results) -> Figure:
    """The skier's CM over the strides: top view and height (cf. Bruzzo et al. 2013 Fig. 13)."""
    fig = _new_figure(10.0, 6.0)
    ax1, ax2 = fig.subplots(2, 1)
    for side, color in (("l", "tab:blue"), ("r", "tab:red")):
        m = (results["side"] == side).to_numpy()
        ax1.plot(np.where(m, results["com_x"], np.nan), np.where(m, results["com_y"], np.nan), color=color, lw=1.2,
                 label={"l": "left stride", "r": "right stride"}[side])
    ax1.set_xlabel("x [m]")
    ax1.set_ylabel("y [m]")
    ax1.set_title("top view")
    _grid(ax1)
    ax2.plot(results["time"], results["com_z"], color=SIM_COLOR, lw=1.2, label="CM height")
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("z [m]")
    _grid(ax2)
    fig.suptitle("Centre of mass of the skier")
    _figure_legend(fig, [ax1, ax2])
    return fig


def fig_ski_velocity(results, travel_velocity: float, paper_velocity: float | None = None) -> Figure:
    """Forward CM velocity over time, with the model's and the paper's travel velocity."""
    fig = _new_figure(9.0, 4.2)
    ax = fig.subplots()
    ax.plot(results["time"], results["com_vx"], color=SIM_COLOR, lw=1.2, label="forward velocity of the CM")
    ax.plot(results["time"], results["com_vy"], color="tab:purple", lw=0.8, label="lateral velocity of the CM")
    ax.axhline(travel_velocity, color="tab:green", lw=1.2, ls="-.", label=f"model travel velocity {travel_velocity:.2f} m/s")
    if paper_velocity is not None:
        ax.axhline(paper_velocity, color=PAPER_COLOR, lw=1.2, ls="--",
                   label=f"Bruzzo et al. 2013 simulation {paper_velocity:.2f} m/s")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("velocity [m/s]")
    _grid(ax)
    _figure_legend(fig, [ax])
    return fig


def fig_ski_profiles(inputs) -> Figure:
    """The forward model's stride profiles (the trial's samples and their eq. 19 fits)."""
    fig = _new_figure(10.0, 6.5)
    axes = fig.subplots(2, 2, sharex=True).ravel()
    t = inputs["time"].to_numpy()
    panels = (("roll", "leg roll θ² [deg]", np.degrees), ("pitch", "leg pitch ψ² [deg]", np.degrees),
              ("extension", "leg extension l_ex [m]", lambda v: v), ("push_force", "force [N]", lambda v: v))
    for ax, (name, ylabel, conv) in zip(axes, panels):
        ax.plot(t, conv(inputs[name].to_numpy()), color=MEAS_COLOR, lw=2.5, label="samples")
        if f"{name}_fit" in inputs:
            ax.plot(t, conv(inputs[f"{name}_fit"].to_numpy()), color=SIM_COLOR, lw=1.0, label="eq. 19 fit")
        if name == "push_force" and "friction_force" in inputs:
            ax.plot(t, inputs["friction_force"], color="tab:brown", lw=1.0, label="friction (samples)")
        ax.set_ylabel(ylabel)
        _grid(ax)
    for ax in axes[2:]:
        ax.set_xlabel("time in the stride [s]")
    fig.suptitle("Inputs of one (left) stride")
    _figure_legend(fig, axes)
    return fig
