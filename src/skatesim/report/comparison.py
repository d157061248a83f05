"""The figure of several models compared on one trial."""

from __future__ import annotations

__all__ = ["fig_comparison"]


def fig_comparison(analyses):
    """Measured body motion and skate forces with every model's simulation overlaid."""
    from matplotlib.figure import Figure

    first = analyses[0]
    t = first.measured["time"].to_numpy()
    meas = first.measured
    vbar = float((meas["body_x"].iloc[-1] - meas["body_x"].iloc[0]) / (t[-1] - t[0]))
    panels = [("body_x", "x − v̄t [m]"), ("body_y", "y [m]"), ("body_vx", "ẋ [m/s]"), ("body_vy", "ẏ [m/s]")]
    fig = Figure(figsize=(11, 9), layout="constrained")
    axes = fig.subplots(3, 2, sharex=True).ravel()
    colors = ["tab:blue", "tab:red", "tab:green", "tab:purple"]
    for ax, (name, label) in zip(axes, panels):
        y = meas[name].to_numpy() - (vbar * t if name == "body_x" else 0)
        ax.plot(t, y, color="0.6", lw=2, label="measured")
        for a, c in zip(analyses, colors):
            ys = a.results[name].to_numpy() - (vbar * t if name == "body_x" else 0)
            ax.plot(t, ys, color=c, lw=1, label=a.summary["model"])
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax, side in zip(axes[4:], "lr"):
        col = f"skate_{side}_normal"
        if col in meas:
            ax.plot(t, meas[col], color="0.6", lw=2, label="measured")
        for a, c in zip(analyses, colors):
            ax.plot(t, a.results[col], color=c, lw=1, label=a.summary["model"])
        ax.set_ylabel(f"normal force {side} [N]")
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Models compared on trial {first.summary['trial']!r} (x with the mean-speed trend removed)")
    return fig
