"""Parametric skate-force curves per stroke (Zhu et al., eqs. 1–3, Fig. 11, Tables 3–4).

A stroke of duration ``T`` carries one normal and one lateral force curve in
units of body weight, ``F_p / mg = Scale * h(tau; t1, F1, t2, F2)`` with
``tau = (t − t_on) / T`` in [0, 1] (eq. 2). The paper draws ``h`` from
van der Kruk et al.'s measured klapskate forces but prints no formula, so
the base shape is defined here by its characteristic points, joined by
half-cosine segments (zero slope at every knot, so the knots are the curve's
extremes and the curve is C1):

* normal: 0 at touchdown, first peak ``(t1, F1)`` (the loading impulse), a
  dip to ``DIP * (F1 + F2) / 2`` half-way between the peaks, the push-off
  peak ``(t2, F2)``, 0 at lift-off;
* lateral: 0 at touchdown, the minimum ``(t1, F1)`` (outward, while the
  skate still runs on its outer edge), the maximum ``(t2, F2)`` at the
  push-off, 0 at lift-off.

The unoptimised curves (the paper's "statistical" curves, Fig. 5) are the
centres of the Table 4 ranges. All values here are fractions (of ``T`` and
of body weight); Table 3 and the summary show them in percent.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "DIP", "VARIABLES", "TABLE4", "LOWER", "UPPER", "DEFAULT", "Stroke",
    "shape", "stroke_layout", "curve_values", "contact_mask", "force_bounds", "table3",
]

#: Depth of the normal force's mid-stroke dip relative to the mean of its two peaks.
DIP = 0.85

#: The 10 GA variables of one stroke (order of the chromosome).
VARIABLES = tuple(f"{k}_{v}" for k in ("normal", "lateral") for v in ("t1", "F1", "t2", "F2", "scale"))

#: Table 4 as fractions: ranges of t1, F1, t2, F2, Scale and the LSE window R_min, R_max.
TABLE4 = {
    "normal": {"t1": (0.05, 0.25), "F1": (0.80, 1.20), "t2": (0.75, 0.95), "F2": (1.07, 1.47),
               "scale": (0.7, 1.3), "r_min": -0.20, "r_max": 0.20},
    "lateral": {"t1": (0.05, 0.25), "F1": (-0.38, 0.0), "t2": (0.75, 0.95), "F2": (0.50, 0.90),
                "scale": (0.7, 1.3), "r_min": -0.20, "r_max": 0.40},
}
LOWER = np.array([TABLE4[k][v][0] for k in ("normal", "lateral") for v in ("t1", "F1", "t2", "F2", "scale")])
UPPER = np.array([TABLE4[k][v][1] for k in ("normal", "lateral") for v in ("t1", "F1", "t2", "F2", "scale")])
#: Unoptimised curves: centres of the Table 4 ranges.
DEFAULT = 0.5 * (LOWER + UPPER)


@dataclass(frozen=True)
class Stroke:
    """One stroke: the skate on the ice from ``t_on`` to ``t_off`` (s).

    ``curve_on`` / ``curve_off`` are the ends of the force curve's time base;
    they differ from ``t_on`` / ``t_off`` only for a stroke cut by the trial's
    start or end, whose curve is laid over an assumed full duration.
    """

    side: str
    t_on: float
    t_off: float
    curve_on: float
    curve_off: float


def _half_cosine(tau, x0, x1, y0, y1):
    s = np.clip((tau - x0) / np.maximum(x1 - x0, 1e-12), 0.0, 1.0)
    return y0 + (y1 - y0) * 0.5 * (1.0 - np.cos(np.pi * s))


def shape(kind: str, tau, t1, F1, t2, F2):
    """Base curve ``h`` (fraction of body weight) at stroke fractions ``tau``.

    Parameters
    ----------
    kind : {"normal", "lateral"}
    tau : array_like, shape (..., n)
        Time as a fraction of the stroke; 0 outside [0, 1].
    t1, F1, t2, F2 : array_like, broadcastable against ``tau`` (e.g. shape (..., 1))
        Characteristic points (fractions of T and of body weight).

    Returns
    -------
    ndarray, broadcast shape of the inputs
    """
    tau = np.asarray(tau, float)
    t1, F1, t2, F2 = (np.asarray(a, float) for a in (t1, F1, t2, F2))
    zero = np.zeros(np.broadcast_shapes(tau.shape, t1.shape, F1.shape, t2.shape, F2.shape))
    if kind == "normal":
        tm, Fm = 0.5 * (t1 + t2), DIP * 0.5 * (F1 + F2)
        knots = [(0.0, 0.0), (t1, F1), (tm, Fm), (t2, F2), (1.0, 0.0)]
    elif kind == "lateral":
        knots = [(0.0, 0.0), (t1, F1), (t2, F2), (1.0, 0.0)]
    else:
        raise ValueError(f"kind must be 'normal' or 'lateral', got {kind!r}")
    # Segment index of every sample, then one half-cosine per sample; the knots are
    # gathered from a small (..., K) table rather than chosen from broadcast arrays.
    shape_all = zero.shape
    kx = np.stack([np.broadcast_to(np.asarray(x, float), shape_all[:-1] + (1,))[..., 0]
                   if np.ndim(x) else np.full(shape_all[:-1], float(x)) for x, _ in knots], axis=-1)
    ky = np.stack([np.broadcast_to(np.asarray(y, float), shape_all[:-1] + (1,))[..., 0]
                   if np.ndim(y) else np.full(shape_all[:-1], float(y)) for _, y in knots], axis=-1)
    tau_b = np.broadcast_to(tau, shape_all)
    seg = np.zeros(shape_all, np.intp)
    for k in range(1, kx.shape[-1] - 1):
        seg += tau_b >= kx[..., k:k + 1]
    x0 = np.take_along_axis(kx, seg, axis=-1)
    x1 = np.take_along_axis(kx, seg + 1, axis=-1)
    y0 = np.take_along_axis(ky, seg, axis=-1)
    y1 = np.take_along_axis(ky, seg + 1, axis=-1)
    out = _half_cosine(tau_b, x0, x1, y0, y1)
    return np.where((tau_b >= 0.0) & (tau_b <= 1.0), out, 0.0)


def stroke_layout(time, strokes):
    """Sample indices and curve fractions of each stroke.

    Parameters
    ----------
    time : array_like, shape (N,)
    strokes : sequence of Stroke

    Returns
    -------
    list of (column, idx, tau)
        ``column`` is 0 (left) or 2 (right) — the normal-force column of the
        stroke's skate in :data:`skatesim.grf.blade.FORCE_COLUMNS`; ``idx``
        the samples with the skate on the ice; ``tau`` their curve fractions.
    """
    t = np.asarray(time, float)
    layout = []
    for s in strokes:
        idx = np.flatnonzero((t >= s.t_on) & (t <= s.t_off))
        tau = (t[idx] - s.curve_on) / (s.curve_off - s.curve_on)
        layout.append((0 if s.side == "l" else 2, idx, tau))
    return layout


def curve_values(layout, params, n_samples: int):
    """Curve forces ``Scale * h`` for candidate parameters (fractions of body weight).

    Parameters
    ----------
    layout : from :func:`stroke_layout`, S strokes
    params : array_like, shape (P, S, 10) or (S, 10)
        Per stroke the :data:`VARIABLES`.
    n_samples : int
        N.

    Returns
    -------
    ndarray, shape (P, N, 4) (or (N, 4))
        Zero where the skate is off the ice.
    """
    p = np.asarray(params, float)
    single = p.ndim == 2
    p = p[None] if single else p
    out = np.zeros((p.shape[0], n_samples, 4))
    for j, (col, idx, tau) in enumerate(layout):
        for k, kind in enumerate(("normal", "lateral")):
            t1, F1, t2, F2, sc = (p[:, j, 5 * k + i, None] for i in range(5))
            out[:, idx, col + k] = sc * shape(kind, tau[None, :], t1, F1, t2, F2)
    return out[0] if single else out


def contact_mask(layout, n_samples: int) -> np.ndarray:
    """(N, 4) boolean: force component allowed to be non-zero (skate on the ice)."""
    on = np.zeros((n_samples, 4), bool)
    for col, idx, _ in layout:
        on[idx, col:col + 2] = True
    return on


def force_bounds(curves, on, body_weight: float):
    """Bounds of eq. 14 on the four force components (N).

    ``(Scale h + R_min) mg <= F <= (Scale h + R_max) mg`` on the ice, ``F = 0``
    off it. The lower bound of a normal force is also clipped at 0: the ice
    pushes, it cannot pull (Table 4's R_min = −20 % BW would otherwise allow
    a negative normal force near touchdown and lift-off).

    Parameters
    ----------
    curves : ndarray, shape (..., N, 4)
        From :func:`curve_values` (fractions of body weight).
    on : ndarray, shape (N, 4), bool
    body_weight : float
        m g (N).

    Returns
    -------
    lo, hi : ndarray, shape (..., N, 4)
    """
    r_min = np.array([TABLE4["normal"]["r_min"], TABLE4["lateral"]["r_min"]] * 2)
    r_max = np.array([TABLE4["normal"]["r_max"], TABLE4["lateral"]["r_max"]] * 2)
    lo = (curves + r_min) * body_weight
    hi = (curves + r_max) * body_weight
    lo[..., 0::2] = np.maximum(lo[..., 0::2], 0.0)
    lo = np.where(on, lo, 0.0)
    hi = np.where(on, hi, 0.0)
    return lo, hi


def table3(params, strokes) -> list[dict]:
    """Per stroke and force, ``t1, F1, t2, F2`` in percent and ``Scale`` (Table 3 layout)."""
    p = np.asarray(params, float)
    rows = []
    for j, s in enumerate(strokes):
        for k, kind in enumerate(("normal", "lateral")):
            t1, F1, t2, F2, sc = p[j, 5 * k:5 * k + 5]
            rows.append({"stroke": j + 1, "skate": s.side, "force": kind,
                         "t1_pct_T": 100 * t1, "F1_pct_BW": 100 * F1,
                         "t2_pct_T": 100 * t2, "F2_pct_BW": 100 * F2, "scale": sc})
    return rows
