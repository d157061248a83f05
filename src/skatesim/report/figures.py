"""Figures of one analysed trial (matplotlib, headless).

Every function here is pure: it takes DataFrames (and plain dicts) and
returns a new :class:`matplotlib.figure.Figure`. Nothing touches
``matplotlib.pyplot`` or its global state, so no backend or GUI is ever
selected; save a figure with ``fig.savefig(path)``.

Column conventions (SI units: m, s, N, W, rad) follow the model output of
``three-mass-2d``:

``results``
    ``time, body_x, body_y, body_vx, body_vy, body_ax, body_ay, skate_l_x,
    skate_l_y, skate_r_x, skate_r_y, skate_l_force_lateral,
    skate_r_force_lateral, skate_l_normal, skate_r_normal, skate_l_leg_power,
    skate_r_leg_power, active`` (``active`` is ``'l'`` or ``'r'``).
``measured``
    same time base; ``time, body_*`` and optionally ``skate_*_normal`` and
    ``skate_*_x/y``.
``inputs``
    ``time, skate_l_u, skate_l_v, skate_l_steer, skate_r_u, skate_r_v, skate_r_steer`` and optional raw samples
    ``skate_l_u_meas, skate_l_v_meas, skate_l_steer_meas, ...``.

Any column may be missing; what is absent is simply not drawn.

Example
-------
>>> import numpy as np, pandas as pd
>>> t = np.arange(0, 1.4, 0.01)
>>> res = pd.DataFrame({"time": t, "skate_l_leg_power": np.sin(t), "skate_r_leg_power": np.cos(t),
...                     "active": np.where(t < 0.7, "l", "r")})
>>> fig = fig_leg_power(res)
>>> len(fig.axes)
2
"""

from __future__ import annotations

from numbers import Real
from typing import Any, Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

__all__ = [
    "fig_leg_extensions",
    "fig_body_kinematics",
    "fig_normal_forces",
    "fig_lateral_forces",
    "fig_leg_power",
    "fig_top_view",
    "fig_energy",
    "mean_forward_speed",
    "inactive_spans",
]

SIDES = ("l", "r")
SIDE_NAME = {"l": "left", "r": "right"}
SIDE_COLOR = {"l": "tab:blue", "r": "tab:red"}
SIM_COLOR = "black"
MEAS_COLOR = "0.55"
SHADE_COLOR = "0.88"
SHADE_LABEL = "skate not active"

#: Energy-balance terms of ``summary["energy"]`` in plotting order, with labels.
ENERGY_TERMS = (
    ("work_legs", "legs"),
    ("work_air", "air drag"),
    ("work_ice", "ice friction"),
    ("switch_loss", "skate switches"),
    ("input_jump", "input jumps"),
    ("delta_kinetic", "ΔKE"),
    ("residual", "residual"),
)


# --------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------
def _col(df: pd.DataFrame | None, name: str) -> np.ndarray | None:
    """Column as float array, or None when absent or entirely NaN."""
    if df is None or name not in df.columns:
        return None
    values = pd.to_numeric(df[name], errors="coerce").to_numpy(dtype=float)
    if values.size == 0 or np.all(np.isnan(values)):
        return None
    return values


def _time(df: pd.DataFrame | None) -> np.ndarray | None:
    if df is None or "time" not in df.columns:
        return None
    return pd.to_numeric(df["time"], errors="coerce").to_numpy(dtype=float)


def _active_codes(results: pd.DataFrame | None) -> np.ndarray | None:
    """``active`` column normalised to ``'l'``/``'r'``/``''`` strings."""
    if results is None or "active" not in results.columns:
        return None
    raw = results["active"]
    out = np.array(
        ["" if (v is None or (isinstance(v, float) and np.isnan(v))) else str(v).strip().lower()[:1]
         for v in raw],
        dtype=object,
    )
    return out


def inactive_spans(time: np.ndarray, active: np.ndarray, side: str) -> list[tuple[float, float]]:
    """Time intervals during which skate ``side`` is not the active skate.

    Parameters
    ----------
    time : (N,) array, s
    active : (N,) array of ``'l'``/``'r'``
    side : ``'l'`` or ``'r'``

    Returns
    -------
    list of (t_start, t_end) in s. Interval edges lie half-way between the
    samples where the active skate changes, so adjacent left/right spans
    tile the time axis without gaps.
    """
    time = np.asarray(time, dtype=float)
    mask = np.asarray([a != side for a in active], dtype=bool)
    n = time.size
    if n == 0 or not mask.any():
        return []
    spans = []
    edges = np.flatnonzero(np.diff(mask.astype(int)))
    starts = [0] + list(edges + 1)
    for i0 in starts:
        if not mask[i0]:
            continue
        i1 = i0
        while i1 + 1 < n and mask[i1 + 1]:
            i1 += 1
        t0 = time[0] if i0 == 0 else 0.5 * (time[i0 - 1] + time[i0])
        t1 = time[-1] if i1 == n - 1 else 0.5 * (time[i1] + time[i1 + 1])
        spans.append((float(t0), float(t1)))
    return spans


def _shade_inactive(ax, results: pd.DataFrame | None, side: str, *, label: bool = True) -> int:
    """Shade gray the time during which ``side`` is not active; return #spans."""
    t = _time(results)
    active = _active_codes(results)
    if t is None or active is None:
        return 0
    spans = inactive_spans(t, active, side)
    for k, (t0, t1) in enumerate(spans):
        ax.axvspan(t0, t1, color=SHADE_COLOR, zorder=0, lw=0,
                   label=SHADE_LABEL if (label and k == 0) else None)
    return len(spans)


def _active_mask(results: pd.DataFrame, side: str) -> np.ndarray | None:
    active = _active_codes(results)
    if active is None:
        return None
    return np.asarray([a == side for a in active], dtype=bool)


def mean_forward_speed(results: pd.DataFrame, measured: pd.DataFrame | None = None) -> float:
    """Mean forward speed v̄ (m/s): net forward displacement over duration.

    Uses the simulated ``body_x``; falls back to ``measured`` and then to the
    mean of ``body_vx``. Returns 0.0 when nothing is available.
    """
    for df in (results, measured):
        t, x = _time(df), _col(df, "body_x")
        if t is not None and x is not None:
            ok = ~(np.isnan(t) | np.isnan(x))
            if ok.sum() >= 2 and t[ok][-1] > t[ok][0]:
                return float((x[ok][-1] - x[ok][0]) / (t[ok][-1] - t[ok][0]))
    for df in (results, measured):
        vx = _col(df, "body_vx")
        if vx is not None:
            return float(np.nanmean(vx))
    return 0.0


def _new_figure(width: float, height: float) -> Figure:
    return Figure(figsize=(width, height), layout="constrained")


def _figure_legend(fig: Figure, axes) -> None:
    """One legend for the whole figure, below the panels (never over data)."""
    handles, labels = [], []
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 5),
                   fontsize="small", frameon=False)


def _no_data(ax, text: str = "no data") -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="0.4")


# --------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------
def fig_leg_extensions(inputs: pd.DataFrame, results: pd.DataFrame | None = None) -> Figure:
    """Leg-extension inputs u, v and steer θ per skate (cf. Schwab et al., Fig. 6).

    Layout: 3 rows (u, v, θ) × 2 columns (left, right skate), shared time
    axis. The parametrised input is a line; raw samples (``*_meas``
    columns) are dots; the time the skate is not active (from
    ``results["active"]``) is shaded gray. The θ panels carry a secondary
    axis in degrees.

    Returns
    -------
    Figure with 6 main axes, ordered row-wise
    (u_l, u_r, v_l, v_r, θ_l, θ_r).
    """
    fig = _new_figure(10.0, 7.5)
    axes = fig.subplots(3, 2, sharex=True, squeeze=False)
    t = _time(inputs)
    rows = (
        ("u", "u (backward) [m]"),
        ("v", "v (sideways) [m]"),
        ("steer", "steer θ [rad]"),
    )
    for j, side in enumerate(SIDES):
        for i, (q, ylabel) in enumerate(rows):
            ax = axes[i, j]
            _shade_inactive(ax, results, side)
            name = f"skate_{side}_{q}"
            y = _col(inputs, name)
            ym = _col(inputs, f"{name}_meas")
            drawn = False
            if t is not None and y is not None:
                ax.plot(t, y, color=SIM_COLOR, lw=1.5, label="parametrised")
                drawn = True
            if t is not None and ym is not None:
                ax.plot(t, ym, ls="none", marker=".", ms=3, color=SIDE_COLOR[side],
                        alpha=0.7, label="measured")
                drawn = True
            if not drawn:
                _no_data(ax, f"no {name}")
            ax.set_ylabel(ylabel)
            ax.grid(True, lw=0.3, alpha=0.6)
            if q == "steer":
                sec = ax.secondary_yaxis("right", functions=(np.rad2deg, np.deg2rad))
                sec.set_ylabel("θ [deg]")
            if i == 0:
                ax.set_title(f"({'ab'[j]}) {SIDE_NAME[side]} skate")
        axes[-1, j].set_xlabel("time [s]")
    fig.suptitle("Leg extensions (model inputs)")
    _figure_legend(fig, axes.ravel())
    return fig


_KIN_PANELS = (
    ("body_x", "x", "m"),
    ("body_y", "y", "m"),
    ("body_vx", "ẋ", "m/s"),
    ("body_vy", "ẏ", "m/s"),
    ("body_ax", "ẍ", "m/s²"),
    ("body_ay", "ÿ", "m/s²"),
)


def fig_body_kinematics(results: pd.DataFrame, measured: pd.DataFrame | None = None,
                        mean_speed: float | None = None) -> Figure:
    """Simulated (black) vs measured (gray) upper-body kinematics (cf. Fig. 7a).

    Six panels (3 rows × 2 columns, shared time axis): x, y, ẋ, ẏ, ẍ, ÿ.
    The forward position is shown detrended, ``x − v̄t`` with v̄ the mean
    forward speed (given, or from :func:`mean_forward_speed`), so that the
    differences between simulation and measurement are visible. The same
    v̄ and the same offset are subtracted from both curves.

    Returns
    -------
    Figure with 6 axes in the order x, y, vx, vy, ax, ay.
    """
    fig = _new_figure(10.0, 7.5)
    axes = fig.subplots(3, 2, sharex=True, squeeze=False).ravel()
    vbar = mean_forward_speed(results, measured) if mean_speed is None else float(mean_speed)
    ts, tm = _time(results), _time(measured)
    t0 = ts[0] if ts is not None and ts.size else (tm[0] if tm is not None and tm.size else 0.0)
    for ax, (name, sym, unit) in zip(axes, _KIN_PANELS):
        ys, ym = _col(results, name), _col(measured, name)
        if name == "body_x":
            if ys is not None:
                ys = ys - vbar * (ts - t0)
            if ym is not None:
                ym = ym - vbar * (tm - t0)
            ylabel = (f"$x - \\bar{{v}}t$ [m]\n(forward trend removed, $\\bar{{v}}$ = {vbar:.2f} m/s)")
        else:
            ylabel = f"{sym} [{unit}]"
        drawn = False
        if tm is not None and ym is not None:
            ax.plot(tm, ym, color=MEAS_COLOR, lw=2.0, label="measured")
            drawn = True
        if ts is not None and ys is not None:
            ax.plot(ts, ys, color=SIM_COLOR, lw=1.2, label="simulated")
            drawn = True
        if not drawn:
            _no_data(ax, f"no {name}")
        ax.set_ylabel(ylabel)
        ax.grid(True, lw=0.3, alpha=0.6)
    axes[-1].set_xlabel("time [s]")
    axes[-2].set_xlabel("time [s]")
    fig.suptitle("Upper body: simulated (black) vs measured (gray)")
    _figure_legend(fig, axes)
    return fig


def _has_normals(results, measured) -> bool:
    return any(_col(df, f"skate_{s}_normal") is not None
               for df in (results, measured) for s in SIDES)


def fig_normal_forces(results: pd.DataFrame, measured: pd.DataFrame | None = None,
                      mass: float | None = None, g: float = 9.81) -> Figure:
    """Local normal force per skate, simulated vs measured (cf. Fig. 7b).

    Three panels: left skate, right skate and the sum left + right, in which
    the measured sum is compared with the simulated force of the active
    skate (the single-stance model has no double-stance phase). With
    ``mass`` (kg) a dashed line marks body weight m·g. Inactive time is
    shaded per skate.

    When neither ``results`` nor ``measured`` holds any normal force (a trial
    without lean angles), the lateral forces are plotted instead and the
    figure is titled accordingly (2 panels, as :func:`fig_lateral_forces`).
    """
    if not _has_normals(results, measured):
        fig = fig_lateral_forces(results)
        fig.suptitle("Lateral forces (no normal forces available: trial without lean angles)")
        return fig

    fig = _new_figure(10.0, 7.5)
    axes = fig.subplots(3, 1, sharex=True, squeeze=False).ravel()
    ts, tm = _time(results), _time(measured)
    weight = None if mass is None else float(mass) * float(g)
    sim_sum = np.zeros_like(ts) if ts is not None else None
    meas_sum = np.zeros_like(tm) if tm is not None else None
    any_sim = any_meas = False
    for ax, side in zip(axes[:2], SIDES):
        _shade_inactive(ax, results, side)
        name = f"skate_{side}_normal"
        ys, ym = _col(results, name), _col(measured, name)
        drawn = False
        if tm is not None and ym is not None:
            ax.plot(tm, ym, color=MEAS_COLOR, lw=2.0, label="measured")
            meas_sum = meas_sum + np.nan_to_num(ym)
            any_meas = True
            drawn = True
        if ts is not None and ys is not None:
            ax.plot(ts, ys, color=SIM_COLOR, lw=1.2, label="simulated")
            sim_sum = sim_sum + np.nan_to_num(ys)
            any_sim = True
            drawn = True
        if not drawn:
            _no_data(ax, f"no {name}")
        ax.set_ylabel(f"$N_{{{side.upper()}S}}$ {SIDE_NAME[side]} [N]")
    ax = axes[2]
    if any_meas:
        ax.plot(tm, meas_sum, color=MEAS_COLOR, lw=2.0, label="measured left + right")
    if any_sim:
        ax.plot(ts, sim_sum, color=SIM_COLOR, lw=1.2, label="simulated (active skate)")
    ax.set_ylabel("sum L + R [N]")
    for ax in axes:
        if weight is not None:
            ax.axhline(weight, color="tab:green", ls="--", lw=1.0,
                       label=f"body weight mg = {weight:.0f} N")
        ax.grid(True, lw=0.3, alpha=0.6)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("Local normal forces on the skates: simulated (black) vs measured (gray)")
    _figure_legend(fig, axes)
    return fig


def _per_skate_figure(results: pd.DataFrame, columns: Mapping[str, str], ylabel: str,
                      title: str) -> Figure:
    fig = _new_figure(10.0, 5.5)
    axes = fig.subplots(2, 1, sharex=True, squeeze=False).ravel()
    t = _time(results)
    for ax, side in zip(axes, SIDES):
        _shade_inactive(ax, results, side)
        y = _col(results, columns[side])
        if t is not None and y is not None:
            ax.plot(t, y, color=SIDE_COLOR[side], lw=1.4, label=f"{SIDE_NAME[side]} skate")
        else:
            _no_data(ax, f"no {columns[side]}")
        ax.axhline(0.0, color="0.3", lw=0.6)
        ax.set_ylabel(f"{SIDE_NAME[side]}: {ylabel}")
        ax.grid(True, lw=0.3, alpha=0.6)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title)
    _figure_legend(fig, axes)
    return fig


def fig_lateral_forces(results: pd.DataFrame) -> Figure:
    """Lateral (push-off) force perpendicular to each blade, N.

    Two panels (left, right skate); the time the skate is off the ice (not
    active) is shaded gray, where the force is zero.
    """
    return _per_skate_figure(
        results,
        {s: f"skate_{s}_force_lateral" for s in SIDES},
        "lateral force [N]",
        "Lateral push-off force per skate",
    )


def fig_leg_power(results: pd.DataFrame) -> Figure:
    """Leg power per skate, W (positive: the leg does work on the system).

    Two panels (left, right skate) with the inactive time shaded gray.
    """
    return _per_skate_figure(
        results,
        {s: f"skate_{s}_leg_power" for s in SIDES},
        "leg power [W]",
        "Leg power per skate",
    )


def fig_top_view(results: pd.DataFrame, measured: pd.DataFrame | None = None) -> Figure:
    """Top view (x forward, y to the left) of body path and skate tracks.

    x spans tens of metres while y spans about a metre, so the y axis is
    stretched (aspect not equal) — the axis label says so. Skate tracks are
    drawn only while that skate is active (on the ice): inactive samples are
    NaN, so the line data contain gaps. The measured body path is dashed.

    Returns
    -------
    Figure with one axes; line labels ``"body (simulated)"``,
    ``"body (measured)"``, ``"left skate track"``, ``"right skate track"``.
    """
    fig = _new_figure(11.0, 4.5)
    ax = fig.subplots()
    bx, by = _col(results, "body_x"), _col(results, "body_y")
    if bx is not None and by is not None:
        ax.plot(bx, by, color=SIM_COLOR, lw=1.4, label="body (simulated)")
    mx, my = _col(measured, "body_x"), _col(measured, "body_y")
    if mx is not None and my is not None:
        ax.plot(mx, my, color=MEAS_COLOR, lw=1.4, ls="--", label="body (measured)")
    for side in SIDES:
        sx, sy = _col(results, f"skate_{side}_x"), _col(results, f"skate_{side}_y")
        if sx is None or sy is None:
            continue
        mask = _active_mask(results, side)
        if mask is not None:
            sx = np.where(mask, sx, np.nan)
            sy = np.where(mask, sy, np.nan)
        ax.plot(sx, sy, color=SIDE_COLOR[side], lw=2.0, label=f"{SIDE_NAME[side]} skate track")
        msx, msy = _col(measured, f"skate_{side}_x"), _col(measured, f"skate_{side}_y")
        if msx is not None and msy is not None:
            if mask is not None and len(mask) == len(msx):
                msx = np.where(mask, msx, np.nan)
                msy = np.where(mask, msy, np.nan)
            ax.plot(msx, msy, ls="none", marker=".", ms=2, color=SIDE_COLOR[side], alpha=0.4,
                    label=f"{SIDE_NAME[side]} skate (measured)")
    if not ax.lines:
        _no_data(ax)
    ax.set_aspect("auto")
    ax.set_xlabel("x (forward) [m]")
    ax.set_ylabel("y (left) [m]\n(y axis stretched, not to scale)")
    ax.grid(True, lw=0.3, alpha=0.6)
    if ax.lines:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    ax.set_title("Top view: body path and skate tracks on the ice")
    return fig


def fig_energy(summary: Mapping[str, Any]) -> Figure:
    """Bar chart of the work–energy balance terms of ``summary["energy"]``, J.

    Bars in the order legs, air drag, ice friction, skate switches, ΔKE,
    residual (missing terms are left out); positive work green, losses red,
    ΔKE and residual gray, each bar annotated with its value.
    """
    energy = (summary or {}).get("energy") or {}
    labels, values = [], []
    for key, label in ENERGY_TERMS:
        v = energy.get(key)
        if isinstance(v, Real) and not isinstance(v, bool) and np.isfinite(float(v)):
            labels.append(label)
            values.append(float(v))
    fig = _new_figure(8.0, 4.5)
    ax = fig.subplots()
    if not values:
        _no_data(ax, "no energy balance in summary")
    else:
        colors = []
        for label, v in zip(labels, values):
            if label in ("ΔKE", "residual"):
                colors.append("0.5")
            else:
                colors.append("tab:green" if v >= 0 else "tab:red")
        x = np.arange(len(values))
        bars = ax.bar(x, values, color=colors, edgecolor="black", lw=0.6)
        ax.set_xticks(x, labels)
        ax.axhline(0.0, color="black", lw=0.8)
        span = max(abs(v) for v in values) or 1.0
        for b, v in zip(bars, values):
            ax.annotate(f"{v:.4g}", (b.get_x() + b.get_width() / 2, v),
                        xytext=(0, 3 if v >= 0 else -3), textcoords="offset points",
                        ha="center", va="bottom" if v >= 0 else "top", fontsize="small")
        lo, hi = min(0.0, min(values)), max(0.0, max(values))
        ax.set_ylim(lo - 0.12 * span, hi + 0.12 * span)
    ax.set_ylabel("energy [J]")
    ax.grid(True, axis="y", lw=0.3, alpha=0.6)
    ax.set_title("Work–energy balance over the trial")
    return fig


def fig_vertical(results: pd.DataFrame, measured: pd.DataFrame | None = None, mass=None, g: float = 9.81) -> Figure:
    """Body height and vertical ice force (models with vertical motion, e.g. two-mass-3d).

    Top: body height used by the model (black) and measured (gray), m.
    Bottom: vertical ice force on each skate (N), with body weight dashed.
    """
    t = results["time"].to_numpy(float)
    fig = Figure(figsize=(10, 5.5), layout="constrained")
    ax_z, ax_f = fig.subplots(2, 1, sharex=True)
    if measured is not None and "body_z" in measured.columns:
        ax_z.plot(t, measured["body_z"], color=MEAS_COLOR, lw=2, label="measured")
    ax_z.plot(t, results["body_z"], color=SIM_COLOR, lw=1, label="model input (fitted)")
    ax_z.set_ylabel("body height z [m]")
    ax_z.legend(fontsize=8, loc="upper right")
    ax_z.grid(alpha=0.3)
    for side, color in (("l", "tab:blue"), ("r", "tab:red")):
        col = f"skate_{side}_force_vertical"
        if col in results.columns:
            ax_f.plot(t, results[col], color=color, lw=1, label=f"{'left' if side == 'l' else 'right'} skate")
    if mass:
        ax_f.axhline(mass * g, color="tab:green", ls="--", lw=1, label=f"body weight mg = {mass * g:.0f} N")
    ax_f.set_ylabel("vertical ice force [N]")
    ax_f.set_xlabel("time [s]")
    ax_f.legend(fontsize=8, loc="upper right")
    ax_f.grid(alpha=0.3)
    fig.suptitle("Vertical motion: body height and the vertical ice force F_z = m_B (g + z̈) + m_S g")
    return fig
