"""Figures of the markerless kinematics and forces of Zhu et al. (Figs. 2-7), headless.

Like :mod:`skatesim.report.figures`, every function is pure: it takes arrays
(SI units: s, m, rad) and returns a new :class:`matplotlib.figure.Figure`
without touching ``matplotlib.pyplot``. Angles are shown in degrees (display
only; the inputs are radians). Save with ``fig.savefig(path)``.

- :func:`fig_com_raw_filtered`: body COM raw vs filtered (Fig. 2),
- :func:`fig_pose_angles`: steer and lean of both skates (Fig. 3),
- :func:`fig_stroke_detection`: knee angles, blade-front vertical distance
  and the detected foot-on / foot-off events (Fig. 4),
- :func:`fig_skate_forces`: normal and lateral force of both skates in % body
  weight (Fig. 5 unoptimised, Fig. 7 optimised), optionally against the truth,
- :func:`fig_com_approaches`: COM position and velocity of both approaches
  against the measurement (Fig. 6).

Example
-------
>>> import numpy as np
>>> t = np.linspace(0.0, 2.0, 301)
>>> com = np.column_stack([10 * t, 0.3 * np.sin(4 * t), 0.9 + 0.02 * np.cos(8 * t)])
>>> len(fig_com_raw_filtered(t, com, com).axes)
3
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from skatesim.errors import ParameterError
from skatesim.kinematics.pose import paper_steer
from skatesim.kinematics.strokes import StrokeEvents
from skatesim.report.figures import (
    MEAS_COLOR,
    SHADE_COLOR,
    SIDE_COLOR,
    SIDE_NAME,
    SIDES,
    _figure_legend,
    _new_figure,
    _no_data,
)

__all__ = ["fig_com_raw_filtered", "fig_pose_angles", "fig_stroke_detection", "fig_skate_forces",
           "fig_com_approaches"]

# Zhu et al. draw the left skate solid and the right one dashed/dotted
SIDE_STYLE = {"l": "-", "r": "--"}
DS_LABEL = "double stance"


def _time(time: ArrayLike) -> np.ndarray:
    t = np.asarray(time, dtype=float)
    if t.ndim != 1:
        raise ParameterError(f"time must have shape (N,), got shape {t.shape}")
    return t


def _series(x: ArrayLike | None, n: int, name: str, shape=()) -> np.ndarray | None:
    if x is None:
        return None
    a = np.asarray(x, dtype=float)
    if a.shape != (n, *shape):
        want = ", ".join(str(v) for v in (n, *shape))
        raise ParameterError(f"{name} must have shape ({want},) to match time, got {a.shape}")
    return a


def _shade_double_stance(ax, events: StrokeEvents | None, *, label: bool = True) -> None:
    if events is None:
        return
    for k, (a, b) in enumerate(events.double_stance()):
        ax.axvspan(a, b, color=SHADE_COLOR, lw=0, zorder=0,
                   label=DS_LABEL if (label and k == 0) else None)


def fig_com_raw_filtered(time: ArrayLike, com_raw: ArrayLike,
                         com_filtered: ArrayLike | None = None) -> Figure:
    """Body COM, raw vs filtered, in three panels (Zhu et al., Fig. 2).

    Parameters
    ----------
    time : array_like, shape (N,)
        s.
    com_raw : array_like, shape (N, 3)
        COM from the segment model (project frame: x forward, y left, z up), m.
    com_filtered : array_like, shape (N, 3), optional
        The smoothed COM (e.g. :func:`skatesim.signals.loess.robust_loess`).

    Returns
    -------
    Figure
        3 axes: (A) lateral y, (B) vertical z, (C) longitudinal x.
    """
    t = _time(time)
    raw = _series(com_raw, t.size, "com_raw", (3,))
    filt = _series(com_filtered, t.size, "com_filtered", (3,))
    fig = _new_figure(8.0, 7.5)
    axes = fig.subplots(3, 1, sharex=True, squeeze=False).ravel()
    panels = ((1, "(A) lateral", "y (left) [m]"), (2, "(B) vertical", "z (up) [m]"),
              (0, "(C) longitudinal", "x (forward) [m]"))
    for ax, (c, title, ylabel) in zip(axes, panels):
        ax.plot(t, raw[:, c], ls="none", marker=".", ms=2.5, color=MEAS_COLOR, label="raw")
        if filt is not None:
            ax.plot(t, filt[:, c], color="black", lw=1.4, label="filtered")
        ax.set_title(title, loc="left", fontsize="medium")
        ax.set_ylabel(ylabel)
        ax.grid(True, lw=0.3, alpha=0.6)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("Body centre of mass (15-segment model)")
    _figure_legend(fig, axes)
    return fig


def fig_pose_angles(time: ArrayLike, angles: Mapping[str, ArrayLike],
                    events: StrokeEvents | None = None, convention: str = "project") -> Figure:
    """Steer and lean of both skates (Zhu et al., Fig. 3).

    Parameters
    ----------
    time : array_like, shape (N,)
        s.
    angles : mapping
        ``skate_l_steer``, ``skate_r_steer``, ``skate_l_lean``,
        ``skate_r_lean`` (each (N,), rad), e.g. from
        :func:`skatesim.kinematics.pose.pose_angles`. Missing keys are not
        drawn.
    events : StrokeEvents, optional
        If given, double stance is shaded.
    convention : {"project", "paper"}, default "project"
        Steer as the project's ``psi`` (counter-clockwise from +x) or as the
        paper's ``theta`` (positive outward on both skates). Lean is medial
        positive in both.

    Returns
    -------
    Figure
        2 axes: (A) steer, (B) lean, in degrees; left skate solid, right dashed.
    """
    if convention not in ("project", "paper"):
        raise ParameterError(f"convention must be 'project' or 'paper', got {convention!r}")
    t = _time(time)
    fig = _new_figure(8.0, 5.5)
    axes = fig.subplots(2, 1, sharex=True, squeeze=False).ravel()
    steer_label = "steer θ (outward +) [deg]" if convention == "paper" else "steer ψ (CCW +) [deg]"
    for ax, (q, title, ylabel) in zip(axes, (("steer", "(A) steer", steer_label),
                                             ("lean", "(B) lean", "lean (medial +) [deg]"))):
        _shade_double_stance(ax, events)
        drawn = False
        for s in SIDES:
            y = _series(angles.get(f"skate_{s}_{q}"), t.size, f"skate_{s}_{q}")
            if y is None:
                continue
            if q == "steer" and convention == "paper":
                y = paper_steer(y, s)
            ax.plot(t, np.rad2deg(y), ls=SIDE_STYLE[s], color=SIDE_COLOR[s], lw=1.3,
                    label=f"{SIDE_NAME[s]} skate")
            drawn = True
        if not drawn:
            _no_data(ax, f"no {q} angles")
        ax.set_title(title, loc="left", fontsize="medium")
        ax.set_ylabel(ylabel)
        ax.grid(True, lw=0.3, alpha=0.6)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("Skate pose")
    _figure_legend(fig, axes)
    return fig


def _single_stance_mid(events: StrokeEvents) -> list[tuple[float, str]]:
    """Middle of the single-stance part of each stroke, and its side."""
    st = events.strokes
    out = []
    for k, s in enumerate(st):
        a = st[k - 1].t_off if k > 0 else s.t_on
        b = st[k + 1].t_on if k + 1 < len(st) else s.t_off
        a, b = max(a, s.t_on), min(b, s.t_off)
        out.append((0.5 * (a + b) if b > a else 0.5 * (s.t_on + s.t_off), s.side))
    return out


def _events(ax, events: StrokeEvents, *, labels: bool) -> None:
    _shade_double_stance(ax, events, label=labels)
    for s in events.strokes:
        if not s.truncated_on:
            ax.axvline(s.t_on, ls="--", lw=0.9, color=SIDE_COLOR[s.side], gid="foot_on")
        if not s.truncated_off:
            ax.axvline(s.t_off, ls="-", lw=0.9, color=SIDE_COLOR[s.side], gid="foot_off")
    if labels:
        # neutral legend entries: the event lines take the colour of their skate
        ax.plot([], [], ls="--", lw=0.9, color="0.3", label="foot-on")
        ax.plot([], [], ls="-", lw=0.9, color="0.3", label="foot-off")


def fig_stroke_detection(time: ArrayLike, knee_l: ArrayLike, knee_r: ArrayLike,
                         front_dist: ArrayLike, events: StrokeEvents) -> Figure:
    """Inputs and result of the stroke detection (Zhu et al., Fig. 4).

    Parameters
    ----------
    time : array_like, shape (N,)
        s.
    knee_l, knee_r : array_like, shape (N,)
        Knee angles, rad (shown in degrees).
    front_dist : array_like, shape (N,)
        Vertical distance between the blade front points,
        ``|z_l_blade_front - z_r_blade_front|``, m.
    events : StrokeEvents
        From :func:`skatesim.kinematics.strokes.detect_strokes`.

    Returns
    -------
    Figure
        2 axes: (A) knee angles (left solid, right dashed), (B) blade-front
        distance. Foot-on instants are dashed vertical lines, foot-off
        instants solid ones (colour of the skate; gids ``"foot_on"`` and
        ``"foot_off"``; truncated ends are not drawn), double stance is
        shaded, and the skate on the ice is written above each stroke.
    """
    if not isinstance(events, StrokeEvents):
        raise ParameterError(
            f"events must be a StrokeEvents (from detect_strokes), got {type(events).__name__}"
        )
    t = _time(time)
    kl = _series(knee_l, t.size, "knee_l")
    kr = _series(knee_r, t.size, "knee_r")
    dist = _series(front_dist, t.size, "front_dist")
    fig = _new_figure(8.0, 5.5)
    axes = fig.subplots(2, 1, sharex=True, squeeze=False).ravel()
    for s, k in (("l", kl), ("r", kr)):
        axes[0].plot(t, np.rad2deg(k), ls=SIDE_STYLE[s], color=SIDE_COLOR[s], lw=1.3,
                     label=f"{SIDE_NAME[s]} knee")
    axes[1].plot(t, dist, color="black", lw=1.2, label="blade-front vertical distance")
    for i, ax in enumerate(axes):
        _events(ax, events, labels=i == 0)
        ax.grid(True, lw=0.3, alpha=0.6)
    for mid, side in _single_stance_mid(events):
        axes[0].text(mid, 1.01, SIDE_NAME[side], transform=axes[0].get_xaxis_transform(),
                     ha="center", va="bottom", fontsize="small", color=SIDE_COLOR[side])
    axes[0].set_ylabel("knee angle [deg]")
    axes[0].set_title("(A) knee angle", loc="left", fontsize="medium", pad=14)
    axes[1].set_ylabel("distance [m]")
    axes[1].set_title("(B) vertical distance of the blade fronts", loc="left", fontsize="medium")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("Stroke detection")
    _figure_legend(fig, axes)
    return fig


def fig_skate_forces(time: ArrayLike, forces: ArrayLike, weight: float, *, title: str,
                     reference: ArrayLike | None = None, reference_label: str = "measured",
                     events: StrokeEvents | None = None) -> Figure:
    """Normal and lateral force of both skates, % body weight (Zhu et al., Figs. 5 and 7).

    Parameters
    ----------
    time : array_like, shape (N,)
    forces : array_like, shape (N, 4)
        ``skate_l_normal, skate_l_lateral, skate_r_normal, skate_r_lateral`` (N).
    weight : float
        Body weight m g (N).
    title : str
    reference : array_like, shape (N, 4), optional
        Measured (or, on virtual data, true) forces, drawn thin and grey.
    events : StrokeEvents, optional
        Shades the double stance.

    Returns
    -------
    Figure
        2 axes: (A) normal, (B) lateral.
    """
    t = _time(time)
    F = _series(forces, t.size, "forces", (4,))
    ref = _series(reference, t.size, "reference", (4,))
    fig = _new_figure(8.0, 6.0)
    axes = fig.subplots(2, 1, sharex=True, squeeze=False).ravel()
    for k, (ax, kind) in enumerate(zip(axes, ("normal", "lateral"))):
        _shade_double_stance(ax, events, label=k == 0)
        for j, side in enumerate(SIDES):
            col = 2 * j + k
            code = f"F{kind[0]}_{side.upper()}"
            ax.plot(t, 100 * F[:, col] / weight, SIDE_STYLE[side], color=SIDE_COLOR[side], lw=1.4,
                    label=f"{code} ({SIDE_NAME[side]})")
            if ref is not None:
                ax.plot(t, 100 * ref[:, col] / weight, ":", color=MEAS_COLOR, lw=1.0,
                        label=f"{reference_label}" if (j == 0 and k == 0) else None)
        ax.axhline(0, color="black", lw=0.5)
        ax.set_ylabel(f"{kind} force [% BW]")
        ax.set_title(f"({'AB'[k]}) {kind}", loc="left", fontsize="medium")
        ax.grid(True, lw=0.3, alpha=0.6)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title)
    _figure_legend(fig, axes)
    return fig


def fig_com_approaches(time: ArrayLike, com: ArrayLike, vel: ArrayLike,
                       approaches: Mapping[str, tuple]) -> Figure:
    """COM position and velocity of the approaches against the measurement (Zhu et al., Fig. 6).

    Parameters
    ----------
    time : array_like, shape (N,)
    com, vel : array_like, shape (N, 3)
        Measured (filtered) COM position (m) and velocity (m/s).
    approaches : mapping of label -> (com (N, 3), vel (N, 3))
        Simulated motion of each approach.

    Returns
    -------
    Figure
        6 axes: lateral, vertical and longitudinal position (left) and velocity (right).
    """
    t = _time(time)
    P = _series(com, t.size, "com", (3,))
    V = _series(vel, t.size, "vel", (3,))
    fig = _new_figure(10.0, 8.0)
    axes = fig.subplots(3, 2, sharex=True, squeeze=False)
    colors = {"unoptimized": "black", "optimized": "tab:red"}
    names = ((1, "lateral y"), (2, "vertical z"), (0, "longitudinal x"))
    for r, (c, name) in enumerate(names):
        for q, (data, unit, what) in enumerate(((P, "m", "position"), (V, "m/s", "velocity"))):
            ax = axes[r, q]
            ax.plot(t, data[:, c], "--", color=MEAS_COLOR, lw=1.6, label="measured")
            for label, (pc, vc) in approaches.items():
                sim = _series(pc if q == 0 else vc, t.size, label, (3,))
                ax.plot(t, sim[:, c], color=colors.get(label, None), lw=1.2, label=label)
            ax.set_ylabel(f"{what} [{unit}]")
            ax.set_title(f"({'ABCDEF'[2 * r + q]}) {name} {what}", loc="left", fontsize="medium")
            ax.grid(True, lw=0.3, alpha=0.6)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle("COM of both approaches vs measurement")
    _figure_legend(fig, axes.ravel())
    return fig
