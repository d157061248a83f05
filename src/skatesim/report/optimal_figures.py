"""Figures of the optimal technique (matplotlib ``Figure`` without pyplot, headless).

Inputs are results tables of the re-simulated optimum and of the initial
pattern (``OptimalResult.table`` and ``OptimalResult.initial.table``:
``time``, ``skate_l_u``, ``skate_l_v``, ``skate_l_steer``, ``body_x``, ``body_y``,
``skate_*_force_lateral``, ``skate_*_leg_power``; the initial one may be None) and
the power sweep (``OptimalResult.sweep`` or its rows, dicts).
:mod:`skatesim.report.optimal` assembles them into the report.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

__all__ = ["fig_pattern", "fig_path", "fig_forces_power", "fig_sweep"]


def fig_pattern(opt, init) -> Figure:
    """u, v (m) and steer (rad) of the left leg, optimal vs initial."""
    fig = Figure(figsize=(8, 6))
    axes = fig.subplots(3, 1, sharex=False)
    for ax, col, unit in zip(axes, ("skate_l_u", "skate_l_v", "skate_l_steer"), ("m", "m", "rad")):
        for df, style, label in ((opt, "-", "optimal"), (init, "--", "initial")):
            if df is not None and col in df:
                ax.plot(df["time"], df[col], style, label=label)
        ax.set_ylabel(f"{col} ({unit})")
    axes[0].legend()
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    return fig


def fig_path(opt, init) -> Figure:
    """Body path (top view), m."""
    fig = Figure(figsize=(8, 3))
    ax = fig.subplots()
    for df, style, label in ((opt, "-", "optimal"), (init, "--", "initial")):
        if df is None:
            continue
        ax.plot(df["body_x"], df["body_y"], style, label=label)
        for s in ("l", "r"):
            on = df["active"].astype(str) == s
            ax.plot(df["skate_" + s + "_x"][on], df["skate_" + s + "_y"][on], style, lw=0.5)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend()
    fig.tight_layout()
    return fig


def fig_forces_power(opt, init) -> Figure:
    """Lateral ice force (N) and active leg power (W)."""
    fig = Figure(figsize=(8, 5))
    a1, a2 = fig.subplots(2, 1, sharex=True)
    for df, style, label in ((opt, "-", "optimal"), (init, "--", "initial")):
        if df is None:
            continue
        F = df["skate_l_force_lateral"] + df["skate_r_force_lateral"]
        act = df["active"].astype(str).to_numpy()
        P = np.where(act == "l", df["skate_l_leg_power"], df["skate_r_leg_power"])
        a1.plot(df["time"], F, style, label=label)
        a2.plot(df["time"], P, style, label=label)
    a1.set_ylabel("lateral force (N)")
    a2.set_ylabel("active leg power (W)")
    a2.set_xlabel("time (s)")
    a1.legend()
    fig.tight_layout()
    return fig


def fig_sweep(rows, stroke_time_bounds=None) -> Figure:
    """Speed against average power, and the spread of near-optimal techniques.

    Top: optimal and re-simulated mean speed (m/s) and, if computed, the
    near-optimal threshold. Middle: the optimum's stroke time with the band of
    stroke times reachable within that threshold (Allinger and van den Bogert's
    "range of optimal techniques"). Bottom: lateral extension v_max (m) of the
    optimum and of the two extreme near-optimal techniques.
    ``stroke_time_bounds`` (s, s): drawn as dotted lines, so that a range
    ending on a bound reads as "at least this wide". ``rows``: a list of
    dicts or a DataFrame (``OptimalResult.sweep``).
    """
    if hasattr(rows, "to_dict"):
        rows = rows.to_dict("records")
    fig = Figure(figsize=(8, 7.5))
    a1, a2, a3 = fig.subplots(3, 1, sharex=True)
    P = [r["power_avg"] for r in rows]
    a1.plot(P, [r["speed_optimal"] for r in rows], "o-", label="optimal")
    a1.plot(P, [r["speed_resimulated"] for r in rows], "x", label="re-simulated")
    near = all("near_stroke_time_min" in r for r in rows)
    if near:
        a1.plot(P, [r["near_speed_threshold"] for r in rows], ":", color="0.4", label="near-optimal threshold")
    a1.set_ylabel("mean speed (m/s)")
    a1.legend()
    a2.plot(P, [r["stroke_time"] for r in rows], "o-", label="optimal stroke time")
    if near:
        a2.fill_between(P, [r["near_stroke_time_min"] for r in rows], [r["near_stroke_time_max"] for r in rows],
                        alpha=0.25, label="near-optimal range")
    for b in stroke_time_bounds or ():
        a2.axhline(b, ls=":", color="0.5", lw=1)
    a2.set_ylabel("stroke time (s)")
    a2.legend()
    a3.plot(P, [r["v_max"] for r in rows], "^-", label="optimal v_max")
    if near:
        a3.plot(P, [r["near_v_max_min"] for r in rows], "v--", label="v_max, shortest near-optimal stroke")
        a3.plot(P, [r["near_v_max_max"] for r in rows], "s--", label="v_max, longest near-optimal stroke")
    a3.set_ylabel("lateral extension (m)")
    a3.set_xlabel("average power (W)")
    a3.legend()
    fig.tight_layout()
    return fig
