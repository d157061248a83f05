"""The leg sequence of the ski-skating models as stick figures and an animated GIF.

The figure follows Bruzzo et al. (Sports Engineering) Fig. 17.

Both functions take the ``results`` table of :mod:`skatesim.ski.inverse`
or :mod:`skatesim.ski.forward` (``time``, ``ski_com_x/y/z``,
``ankle_*``, ``knee_*``, ``hip_*``; ``stride`` for the forward model; SI
units, project frame x forward, y left, z up) and draw the three bodies:
the **ski** (a segment of ``ski_length`` through the binding, which is the
ski body's origin and centre of mass), the binding-ankle offset, the
**lower leg** (ankle -> knee) and the **upper leg** (knee -> hip, the hip
carrying the upper body). In the forward model the knee is telescoping, so
its "knee" is the top of the shank.

* :func:`leg_sequence_figure` - a chronophotograph like Fig. 17: stick
  figures at equally spaced instants, coloured by time, in a side view
  (x-z), a rear view (y-z, seen from behind) and a top view (x-y), with the
  paths of ankle, knee and hip;
* :func:`leg_animation_gif` - the same three views animated and written
  with matplotlib's :class:`~matplotlib.animation.PillowWriter`.

No ``pyplot``: figures are :class:`matplotlib.figure.Figure` objects with an
Agg canvas, so this works headless.

Example
-------
>>> import numpy as np, pandas as pd
>>> t = np.linspace(0.0, 0.5, 26)
>>> cols = {"time": t}
>>> for name, z in (("ski_com", 0.0), ("ankle", 0.1), ("knee", 0.55), ("hip", 0.95)):
...     cols.update({f"{name}_x": 5 * t + 0.1 * (name == "knee"), f"{name}_y": 0 * t, f"{name}_z": z + 0 * t})
>>> fig = leg_sequence_figure(pd.DataFrame(cols), n_frames=4)
>>> sorted(ax.get_label() for ax in fig.axes)
['rear', 'side', 'time', 'top']
"""

from __future__ import annotations

import os

import numpy as np
from matplotlib import colormaps
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from PIL import Image

from ..errors import ParameterError

__all__ = ["leg_sequence_figure", "leg_animation", "leg_animation_gif", "leg_points", "JOINTS"]

#: Points of the stick figure, bottom to top.
JOINTS = ("ski_com", "ankle", "knee", "hip")

#: Segment colours of the animation (the sequence figure colours by time instead).
SEGMENT_COLOR = {"ski": "tab:blue", "binding": "0.4", "lower leg": "tab:green", "upper leg": "tab:red"}

_VIEWS = {"side": (0, 2, "side view x-z"), "rear": (1, 2, "rear view y-z (from behind)"),
          "top": (0, 1, "top view x-y")}
_MOSAIC = [["side", "side"], ["rear", "top"]]


def _xyz(results, name):
    cols = [f"{name}_{a}" for a in "xyz"]
    missing = [c for c in cols if c not in results.columns]
    if missing:
        raise ParameterError(f"results lack the columns {missing} needed for the stick figure "
                             "(ski-leg-inverse and ski-leg-forward write them)")
    return results[cols].to_numpy(dtype=float)


def _select(results, strides):
    """The rows to draw: all for a single push, the given strides (default: the last) for many."""
    if "stride" not in results.columns:
        return results
    available = np.unique(results["stride"].to_numpy())
    if strides is None:
        strides = [available[-1]]
    strides = list(np.atleast_1d(strides))
    bad = [s for s in strides if s not in available]
    if bad:
        raise ParameterError(f"strides {bad} are not in the results (strides {available[0]}..{available[-1]})")
    return results[results["stride"].isin(strides)]


def leg_points(results, *, strides=None, ski_heading=None, ski_length: float = 1.85) -> dict:
    """Positions of the stick-figure points and the ski's tip and tail, per sample.

    Parameters
    ----------
    results : pandas.DataFrame
        A model's results table (see the module docstring).
    strides : int or sequence of int, optional
        Forward model: the strides to use (default: the last). Ignored
        without a ``stride`` column.
    ski_heading : float, optional
        Heading of a left ski, rad (a right ski, ``side == "r"``, gets the
        opposite sign). Default: from the ski's own displacement over each
        stride (it glides along its line), or along x if it does not move.
    ski_length : float, default 1.85
        Length of the drawn ski, m (both models use 1.85 m for its inertia).

    Returns
    -------
    dict
        ``time`` (n,), ``ski_com``, ``ankle``, ``knee``, ``hip``, ``ski_tip``,
        ``ski_tail`` (n, 3), m.
    """
    sel = _select(results, strides)
    if len(sel) < 2:
        raise ParameterError("need at least two samples to draw the leg sequence")
    out = {"time": sel["time"].to_numpy(dtype=float)}
    for name in JOINTS:
        out[name] = _xyz(sel, name)
    groups = sel["stride"].to_numpy() if "stride" in sel.columns else np.zeros(len(sel))
    sides = sel["side"].to_numpy() if "side" in sel.columns else np.full(len(sel), "l")
    direction = np.zeros((len(sel), 3))
    for g in np.unique(groups):
        m = groups == g
        if ski_heading is not None:
            psi = float(ski_heading) * (-1.0 if sides[m][0] == "r" else 1.0)
            d = np.array([np.cos(psi), np.sin(psi), 0.0])
        else:
            # the ski keeps its orientation and glides along its line, so its displacement is its direction
            d = out["ski_com"][m][-1] - out["ski_com"][m][0]
            d[2] = 0.0
            n = np.linalg.norm(d)
            d = d / n if n > 1e-3 else np.array([1.0, 0.0, 0.0])
        direction[m] = d
    out["ski_tip"] = out["ski_com"] + 0.5 * ski_length * direction
    out["ski_tail"] = out["ski_com"] - 0.5 * ski_length * direction
    return out


def _frame_indices(t, n_frames: int):
    """Rows nearest to ``n_frames`` equally spaced times over the window (first and last included)."""
    if int(n_frames) != n_frames or n_frames < 2:
        raise ParameterError(f"n_frames must be an integer >= 2, got {n_frames!r}")
    want = np.linspace(t[0], t[-1], int(n_frames))
    return np.clip(np.searchsorted(t, want), 0, t.size - 1)


def _segments(p, k):
    """(name, (2, 3) array) of the four segments at sample ``k``."""
    return (("ski", np.array([p["ski_tail"][k], p["ski_tip"][k]])),
            ("binding", np.array([p["ski_com"][k], p["ankle"][k]])),
            ("lower leg", np.array([p["ankle"][k], p["knee"][k]])),
            ("upper leg", np.array([p["knee"][k], p["hip"][k]])))


def _limits(p, i, margin=0.15):
    pts = np.concatenate([p[n][:, i] for n in ("ski_tip", "ski_tail", "ankle", "knee", "hip")])
    return float(pts.min() - margin), float(pts.max() + margin)


def _new_figure(width, height, layout="constrained"):
    fig = Figure(figsize=(width, height), layout=layout)
    FigureCanvasAgg(fig)               # an Agg canvas: renders and saves without pyplot or a display
    return fig


def _setup_axes(fig, p):
    axes = fig.subplot_mosaic(_MOSAIC, width_ratios=(1.0, 3.0))
    for name, ax in axes.items():
        i, j, title = _VIEWS[name]
        ax.set_label(name)
        ax.set_title(title, fontsize="medium")
        ax.set_xlabel(f"{'xyz'[i]} [m]")
        ax.set_ylabel(f"{'xyz'[j]} [m]")
        ax.set_xlim(*_limits(p, i))
        ax.set_ylim(*_limits(p, j))
        ax.set_aspect("equal", adjustable="box")
        ax.grid(True, lw=0.3, alpha=0.6)
        if name == "rear":
            # seen from behind the skier's left (+y) is on the left
            ax.invert_xaxis()
    return axes


def leg_sequence_figure(results, *, n_frames: int = 8, strides=None, ski_heading=None,
                        ski_length: float = 1.85, title: str | None = None) -> Figure:
    """Stick figures of ski, lower leg and upper leg at equal instants (Bruzzo et al. (Sports Engineering) Fig. 17).

    Parameters
    ----------
    results : pandas.DataFrame
        Results of ``ski-leg-inverse`` or ``ski-leg-forward``.
    n_frames : int, default 8
        Number of instants, the first and the last sample included.
    strides, ski_heading, ski_length
        See :func:`leg_points`.
    title : str, optional
        Figure title (default: the time window).

    Returns
    -------
    matplotlib.figure.Figure
        Axes labelled ``"side"`` (x-z), ``"rear"`` (y-z, seen from behind),
        ``"top"`` (x-y) and the colour bar ``"time"``.
    """
    p = leg_points(results, strides=strides, ski_heading=ski_heading, ski_length=ski_length)
    t = p["time"]
    idx = _frame_indices(t, n_frames)
    fig = _new_figure(10.0, 6.2)
    axes = _setup_axes(fig, p)
    norm = Normalize(t[0], t[-1])
    cmap = colormaps["viridis"]
    for name, ax in axes.items():
        i, j, _ = _VIEWS[name]
        for joint, ls in (("ankle", ":"), ("knee", "--"), ("hip", "-")):
            ax.plot(p[joint][:, i], p[joint][:, j], color="0.6", lw=0.8, ls=ls, label=f"{joint} path")
        for k in idx:
            c = cmap(norm(t[k]))
            for seg, xyz in _segments(p, k):
                ax.plot(xyz[:, i], xyz[:, j], color=c, lw=1.0 if seg in ("ski", "binding") else 2.0,
                        solid_capstyle="round")
            ax.plot(p["hip"][k, i], p["hip"][k, j], ls="none", marker="o", ms=4, color=c)
    cbar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=list(axes.values()), shrink=0.8)
    cbar.set_label("time [s]")
    cbar.ax.set_label("time")
    axes["side"].legend(loc="upper left", fontsize="small", ncols=3)
    fig.suptitle(title or f"Leg sequence, {n_frames} instants from {t[0]:.2f} s to {t[-1]:.2f} s "
                          "(ski, binding, lower leg, upper leg; dot: hip)")
    return fig


def _animated(results, *, n_frames, strides, ski_heading, ski_length, dpi):
    """Figure, moving artists and the frame function shared by :func:`leg_animation` and the GIF writer."""
    if strides is None and "stride" in results.columns:
        strides = np.unique(results["stride"].to_numpy())[-2:]
    p = leg_points(results, strides=strides, ski_heading=ski_heading, ski_length=ski_length)
    t = p["time"]
    idx = _frame_indices(t, n_frames)
    fig = _new_figure(8.0, 5.0)
    fig.set_dpi(dpi)
    axes = _setup_axes(fig, p)
    moving = []
    lines = {}
    for name, ax in axes.items():
        i, j, _ = _VIEWS[name]
        ax.plot(p["hip"][:, i], p["hip"][:, j], color="0.7", lw=0.8, label="hip path")
        ax.plot(p["ankle"][:, i], p["ankle"][:, j], color="0.7", lw=0.8, ls=":", label="ankle path")
        segs = {seg: ax.plot([], [], color=SEGMENT_COLOR[seg], lw=1.5 if seg in ("ski", "binding") else 3.0,
                             solid_capstyle="round", label=seg)[0] for seg in SEGMENT_COLOR}
        hip = ax.plot([], [], ls="none", marker="o", ms=6, color="tab:red")[0]
        lines[name] = (segs, hip)
        moving += [*segs.values(), hip]
    axes["side"].legend(loc="upper left", fontsize="x-small", ncols=3)
    stamp = axes["side"].text(0.99, 0.97, "", transform=axes["side"].transAxes, ha="right", va="top",
                              fontsize="small")
    moving.append(stamp)
    fig.suptitle(f"Leg motion {t[0]:.2f}-{t[-1]:.2f} s (slow motion)")
    # lay the page out once: otherwise the constrained layout is solved again for every frame
    fig.draw_without_rendering()
    fig.set_layout_engine("none")
    for a in moving:
        a.set_animated(True)          # left out of the static background, drawn per frame

    def draw(frame):
        k = idx[frame]
        for name, (segs, hip) in lines.items():
            i, j, _ = _VIEWS[name]
            for seg, xyz in _segments(p, k):
                segs[seg].set_data(xyz[:, i], xyz[:, j])
            hip.set_data([p["hip"][k, i]], [p["hip"][k, j]])
        stamp.set_text(f"t = {t[k]:.3f} s")
        return moving

    return fig, moving, draw, len(idx)


def leg_animation(results, *, fps: float = 15.0, n_frames: int = 60, dpi: float = 100.0, strides=None,
                  ski_heading=None, ski_length: float = 1.85) -> FuncAnimation:
    """The leg motion as a :class:`~matplotlib.animation.FuncAnimation` (side, rear and top view).

    For other formats than GIF, e.g. ``anim.save("leg.mp4", writer=FFMpegWriter(fps=15))``
    where ffmpeg is installed. Parameters as :func:`leg_animation_gif`.

    Returns
    -------
    matplotlib.animation.FuncAnimation
        Blitted; save it with ``anim.save`` (any writer) or show it with ``anim.to_jshtml()``.
    """
    fig, _, draw, n = _animated(results, n_frames=n_frames, strides=strides, ski_heading=ski_heading,
                                ski_length=ski_length, dpi=dpi)
    return FuncAnimation(fig, draw, frames=n, interval=1000.0 / fps, blit=True, repeat=True)


class _CanvasPillowWriter(PillowWriter):
    """A :class:`PillowWriter` that takes each frame from the canvas as it stands.

    ``PillowWriter.grab_frame`` re-renders the whole figure (``savefig``) for
    every frame; axes, ticks and text cost ~0.1 s a frame, so 60 frames took
    ~10 s. Here the static part is rendered once and each frame only draws
    the moving artists over it (blitting), then this writer copies the
    canvas. The canvas must be rendered at the writer's dpi.
    """

    def setup(self, fig, outfile, dpi=None):
        super().setup(fig, outfile, dpi=dpi)
        self._palette = None

    def grab_frame(self, **savefig_kwargs):
        rgb = Image.fromarray(np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy(), "RGB")
        # one palette for all frames, from the first (a few flat colours and their anti-aliasing):
        # quantising each frame on its own made the GIF encoding take most of the time
        if self._palette is None:
            self._palette = rgb.quantize(colors=64, method=Image.Quantize.MEDIANCUT)
        self._frames.append(rgb.quantize(palette=self._palette, dither=Image.Dither.NONE))


def leg_animation_gif(results, path, *, fps: float = 15.0, n_frames: int = 60, dpi: float = 100.0,
                      strides=None, ski_heading=None, ski_length: float = 1.85) -> str:
    """Write the leg motion as an animated GIF: side, rear and top view, one instant per frame.

    Parameters
    ----------
    results : pandas.DataFrame
        Results of ``ski-leg-inverse`` or ``ski-leg-forward``.
    path : str or path
        Output file (``.gif``); its directory must exist.
    fps : float, default 15
        Frames per second of the GIF (60 frames at 15 fps: a 4 s loop).
    n_frames : int, default 60
        Number of frames, equally spaced in time over the window.
    dpi : float, default 100
        Resolution (the figure is 8 x 5 in: 800 x 500 px at 100 dpi).
    strides, ski_heading, ski_length
        See :func:`leg_points`. For the forward model the default is the
        last two strides (one push of each leg).

    Returns
    -------
    str
        ``path``. The same inputs give the same bytes (no timestamps).
    """
    if not (np.isfinite(fps) and fps > 0):
        raise ParameterError(f"fps must be > 0, got {fps!r}")
    fig, moving, draw, n = _animated(results, n_frames=n_frames, strides=strides, ski_heading=ski_heading,
                                     ski_length=ski_length, dpi=dpi)
    canvas = fig.canvas
    writer = _CanvasPillowWriter(fps=fps)
    path = os.fspath(path)
    with writer.saving(fig, path, dpi):
        canvas.draw()                               # the static background (animated artists skipped)
        background = canvas.copy_from_bbox(fig.bbox)
        for frame in range(n):
            canvas.restore_region(background)
            for artist in draw(frame):
                fig.draw_artist(artist)
            writer.grab_frame()
    return path
