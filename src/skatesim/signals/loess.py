"""Robust local regression (LOESS), after MATLAB's ``smooth(..., 'rloess')``.

Zhu et al. filters the body COM computed from markerless keypoints with the
"Robust Loess Method". :func:`robust_loess` implements it:

1. **Local fit.** For every sample ``t_i`` take the ``k`` samples nearest in
   time (the *span*), weight them with the tricube kernel
   ``w = (1 - (|t_j - t_i| / h_i)^3)^3``, where ``h_i`` is the distance to
   the farthest of them (which therefore gets weight 0, as in MATLAB and
   Cleveland 1979), and fit a polynomial of degree 1 or 2 by weighted least
   squares. The smoothed value is that polynomial at ``t_i``.
2. **Robustness.** With residuals ``r`` and ``s = median |r|`` (MAD of the
   residuals about 0, as MATLAB uses), each sample gets the bisquare weight
   ``(1 - (r / 6s)^2)^2`` for ``|r| < 6s`` and 0 beyond, `iterations` times.
   One deliberate difference from MATLAB: the residuals that decide the
   weights come from a *short* local fit (the ``degree + 5`` nearest samples,
   itself iterated robustly), not from the span-wide fit. The span-wide
   fit's residuals also contain its smoothing bias; on clean data (no noise)
   that bias is all there is, ``s`` collapses toward it and MATLAB's rule
   rejects ever more good samples until whole windows are empty (measured:
   metre-size errors on a noise-free 2 s COM path). A short fit has almost no
   bias, so its residuals are noise plus outliers, which is what the weights
   are meant to judge; and the scale ``s`` is floored at 1e-4 of the
   signal's range. The final span-wide fit uses the tricube weights times
   the robustness weights.

Samples far from the others (outliers) end with weight 0 and no longer pull
the curve. Near the ends the window is one-sided (the ``k`` nearest samples),
so the fit does not shrink toward the interior.

Implementation: the windows are contiguous index ranges of the sorted time
base (found for all samples at once with :func:`numpy.searchsorted`); the
normal equations of all local fits are built as weighted moment sums over an
``(N, k)`` array and solved in one batched call, so there is no Python loop
over samples. Columns of a 2-D `y` are smoothed independently (one loop over
columns). Local times are scaled by ``h_i`` so the small systems stay
well-conditioned; a local fit left with too few weighted samples (e.g. all
but one robust weight zero) is solved in the least-norm sense.
"""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np
from numpy.typing import ArrayLike

from skatesim.errors import ParameterError

__all__ = ["robust_loess", "span_points"]


def span_points(span: float | int, n: int, degree: int = 2) -> int:
    """Number of points ``k`` of each local fit for a given `span`.

    Parameters
    ----------
    span : float or int
        A float in (0, 1] is a fraction of the ``n`` samples
        (``k = floor(span * n)``); an int is the number of points.
    n : int
        Number of samples.
    degree : int, default 2
        Polynomial degree; ``k`` must be at least ``degree + 2`` (the
        farthest point of a window has weight 0, so ``degree + 1`` weighted
        points remain).

    Returns
    -------
    int
        ``k``, ``degree + 2 <= k <= n``.

    Raises
    ------
    ParameterError
        If `span` is neither a fraction in (0, 1] nor an int in
        ``[degree + 2, n]``.
    """
    kmin = degree + 2
    if isinstance(span, bool):
        raise ParameterError(f"span must be a fraction in (0, 1] or a number of points, got {span!r}")
    if isinstance(span, Integral):
        k = int(span)
        if not (kmin <= k <= n):
            raise ParameterError(
                f"span = {k} points is outside [{kmin}, {n}]: a degree-{degree} local fit needs "
                f"at least {kmin} points and the signal has {n}; give a number of points in "
                "that range or a fraction in (0, 1]"
            )
        return k
    if isinstance(span, Real) and math.isfinite(span):
        if not (0.0 < span <= 1.0):
            raise ParameterError(
                f"span = {span!r} as a fraction must lie in (0, 1]; give an int for a number "
                "of points"
            )
        k = int(math.floor(span * n + 1e-9))
        if k < kmin:
            raise ParameterError(
                f"span = {span:g} of {n} samples is {k} point(s), fewer than the {kmin} a "
                f"degree-{degree} local fit needs; use span >= {kmin / n:.3g} (or an int >= {kmin})"
            )
        return min(k, n)
    raise ParameterError(f"span must be a fraction in (0, 1] or a number of points, got {span!r}")


def _windows(t: np.ndarray, k: int) -> np.ndarray:
    """Start index of the k-nearest contiguous window of every sample, shape (N,)."""
    n = t.size
    if k == n:
        return np.zeros(n, dtype=np.intp)
    # window [s, s+k): its reach max(t_i - t_s, t_{s+k-1} - t_i) is smallest where
    # t_s + t_{s+k-1} ~ 2 t_i; g(s) = t_s + t_{s+k-1} is increasing in s
    g = t[: n - k + 1] + t[k - 1:]
    s = np.searchsorted(g, 2.0 * t)
    s = np.clip(s, 0, n - k)
    prev = np.clip(s - 1, 0, n - k)
    reach = np.maximum(t - t[s], t[s + k - 1] - t)
    reach_prev = np.maximum(t - t[prev], t[prev + k - 1] - t)
    return np.where(reach_prev <= reach, prev, s)


def _local_fit(y: np.ndarray, idx: np.ndarray, u: np.ndarray, w: np.ndarray,
               degree: int) -> np.ndarray:
    """Value at u = 0 of the weighted polynomial fits of y[idx] on u, shape (N,)."""
    p = degree + 1
    upow = [np.ones_like(u)]
    for _ in range(2 * degree):
        upow.append(upow[-1] * u)
    moments = np.stack([np.sum(w * up, axis=1) for up in upow], axis=1)  # (N, 2p-1)
    a = np.empty((u.shape[0], p, p))
    for i in range(p):
        for j in range(p):
            a[:, i, j] = moments[:, i + j]
    wy = w * y[idx]
    b = np.stack([np.sum(wy * upow[i], axis=1) for i in range(p)], axis=1)  # (N, p)
    # pinv: least-norm solution where few weighted points are left (rank deficient)
    coef = np.einsum("nij,nj->ni", np.linalg.pinv(a, rcond=1e-10), b)
    return coef[:, 0]


def robust_loess(t: ArrayLike, y: ArrayLike, span: float | int = 0.1, degree: int = 2,
                 iterations: int = 4) -> np.ndarray:
    """Robust LOESS smoothing of samples `y(t)` (MATLAB ``'rloess'``-like).

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times (any unit, e.g. s), finite and strictly increasing;
        need not be evenly spaced.
    y : array_like, shape (N,) or (N, M)
        Values; columns of a 2-D array are smoothed independently.
    span : float or int, default 0.1
        Window of each local fit: a fraction in (0, 1] of N, or an int
        number of points >= ``degree + 2`` (see :func:`span_points`). The
        default, 10 % of the samples, is 0.2 s of a 2 s clip: it keeps the
        stroke-by-stroke sway of the COM (about 1.4 s per stroke cycle) and
        removes frame-to-frame tracking noise.
    degree : {1, 2}, default 2
        Degree of the local polynomials (2 follows curvature without bias at
        peaks; 1 is MATLAB's ``'rlowess'``).
    iterations : int, default 4
        Robustness iterations after the first fit; 0 gives plain LOESS.

    Returns
    -------
    ndarray, same shape as `y`
        Smoothed values, same units as `y`.

    Raises
    ------
    ParameterError
        Bad shapes, non-finite values, unsorted `t`, invalid `span`,
        `degree` or `iterations`.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 41)
    >>> y = 1.0 + 2.0 * t - 3.0 * t**2
    >>> bool(np.allclose(robust_loess(t, y, span=9), y))
    True
    """
    t = np.asarray(t, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if t.ndim != 1:
        raise ParameterError(f"t must be 1-D with shape (N,), got shape {t.shape}")
    n = t.size
    if y.ndim not in (1, 2) or y.shape[0] != n:
        raise ParameterError(
            f"y must have shape ({n},) or ({n}, M) to match t, got shape {y.shape}"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ParameterError("t and y must be finite (fill or remove NaN/inf first)")
    if n >= 2 and np.any(np.diff(t) <= 0):
        raise ParameterError("t must be strictly increasing")
    if isinstance(degree, bool) or degree not in (1, 2):
        raise ParameterError(f"degree must be 1 or 2, got {degree!r}")
    if isinstance(iterations, bool) or not isinstance(iterations, Integral) or iterations < 0:
        raise ParameterError(f"iterations must be a non-negative int, got {iterations!r}")
    k = span_points(span, n, degree)

    start = _windows(t, k)
    idx = start[:, None] + np.arange(k)[None, :]           # (N, k)
    d = t[idx] - t[:, None]
    h = np.max(np.abs(d), axis=1)                            # > 0 since k >= 2 and t increasing
    u = d / h[:, None]
    tricube = np.clip(1.0 - np.abs(u) ** 3, 0.0, None) ** 3

    cols = y.reshape(n, -1)
    out = np.empty_like(cols)
    if iterations:
        # Short windows for the robustness weights (see the module docstring).
        ks = min(n, max(degree + 5, 2))
        idx_s = _windows(t, ks)[:, None] + np.arange(ks)[None, :]
        d_s = t[idx_s] - t[:, None]
        u_s = d_s / np.max(np.abs(d_s), axis=1)[:, None]
        tri_s = np.clip(1.0 - np.abs(u_s) ** 3, 0.0, None) ** 3
    for c in range(cols.shape[1]):
        yc = cols[:, c]
        weights = tricube
        if iterations:
            # Residuals below 1e-4 of the signal's range are never outliers: on
            # clean data the scale would otherwise collapse to round-off. Flooring
            # (rather than stopping) still rejects a real outlier on exact data.
            floor = max(1e-4 * float(np.ptp(yc)), 1e-12 * max(float(np.max(np.abs(yc))), 1.0))
            robust = np.ones(n)
            for _ in range(iterations):
                r = yc - _local_fit(yc, idx_s, u_s, tri_s * robust[idx_s], degree)
                s = max(float(np.median(np.abs(r))), floor)
                robust = np.clip(1.0 - (r / (6.0 * s)) ** 2, 0.0, None) ** 2
            weights = tricube * robust[idx]
        out[:, c] = _local_fit(yc, idx, u, weights, degree)
    return out.reshape(y.shape)
