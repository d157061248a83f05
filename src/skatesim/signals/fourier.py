"""Fourier-plus-linear parametrisation of measured coordinates (Schwab et al., eq. 16).

Schwab et al. (section 4.1) parametrises every measured position by

.. math::

    f(t) = c_0 + c_1 \\tau + \\sum_{k=1}^{K} a_k \\sin(2\\pi k \\tau / T)
           + b_k \\cos(2\\pi k \\tau / T), \\qquad \\tau = t - t_{ref},

with ``K = 5``, so that velocities and accelerations (which the model needs as
inputs) are analytic derivatives of a smooth function instead of noisy finite
differences. A single stroke is fitted at a time; :func:`fit_piecewise` fits
each stroke on a somewhat longer window and cuts the result back to the
stroke, as the paper does.

Notation (symbol -> code name): ``c_0 -> c0``, ``c_1 -> c1``,
``a_k -> a[k-1]``, ``b_k -> b[k-1]``, ``T -> period``, ``t_ref -> t_ref``,
``K -> n_harmonics``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Union

import numpy as np

from skatesim.errors import SkatesimError

__all__ = [
    "FourierSeries",
    "PiecewiseSeries",
    "fit_fourier",
    "fit_piecewise",
    "goodness_of_fit",
]

_MAX_DERIV = 3


def _check_deriv(deriv: int) -> int:
    if isinstance(deriv, bool) or int(deriv) != deriv or not 0 <= int(deriv) <= _MAX_DERIV:
        raise SkatesimError(
            f"deriv must be an integer 0..{_MAX_DERIV} (0 = value, 1 = velocity, "
            f"2 = acceleration, 3 = jerk), got {deriv!r}"
        )
    return int(deriv)


@dataclass(frozen=True, eq=False)
class FourierSeries:
    """A fitted linear-plus-Fourier function (Schwab et al., eq. 16).

    Parameters
    ----------
    c0 : float
        Constant term, signal units (e.g. m).
    c1 : float
        Linear trend, signal units per second.
    a, b : ndarray, shape (K,)
        Sine and cosine amplitudes of harmonics ``k = 1..K``, signal units.
    period : float
        Fundamental period ``T`` in seconds.
    t_ref : float
        Time origin ``t_ref`` in seconds (``tau = t - t_ref``).
    window : tuple of float
        ``(t0, t1)``, the time span (s) the coefficients were fitted on. The
        function is defined everywhere but only trustworthy inside it.
    rms : float
        Residual RMS on the fit window, signal units.
    r : float
        Pearson correlation between data and fit on the fit window (NaN if the
        data are constant).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 1.0, 101)
    >>> s = fit_fourier(t, 2.0 + 0.5 * t + np.sin(2 * np.pi * t), period=1.0)
    >>> round(float(s(0.25)), 6), round(float(s(0.0, deriv=1)), 6)
    (3.125, 6.783185)
    """

    c0: float
    c1: float
    a: np.ndarray
    b: np.ndarray
    period: float
    t_ref: float
    window: tuple[float, float]
    rms: float = float("nan")
    r: float = float("nan")

    def __post_init__(self) -> None:
        a = np.array(self.a, dtype=float).reshape(-1)
        b = np.array(self.b, dtype=float).reshape(-1)
        if a.shape != b.shape:
            raise SkatesimError(
                f"FourierSeries: a and b must have the same length, got {a.size} and {b.size}"
            )
        if not (np.isfinite(self.period) and self.period > 0):
            raise SkatesimError(f"FourierSeries: period must be > 0 s, got {self.period!r}")
        a.setflags(write=False)
        b.setflags(write=False)
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "c0", float(self.c0))
        object.__setattr__(self, "c1", float(self.c1))
        object.__setattr__(self, "period", float(self.period))
        object.__setattr__(self, "t_ref", float(self.t_ref))
        object.__setattr__(self, "window", (float(self.window[0]), float(self.window[1])))

    @property
    def n_harmonics(self) -> int:
        """Number of harmonics ``K``."""
        return int(self.a.size)

    def __call__(self, t, deriv: int = 0) -> np.ndarray:
        """Evaluate the function or one of its analytic time derivatives.

        Parameters
        ----------
        t : float or array_like, any shape
            Times in seconds.
        deriv : int, default 0
            Derivative order 0..3 (value, velocity, acceleration, jerk).

        Returns
        -------
        ndarray, same shape as `t`
            Signal units per second**deriv.
        """
        deriv = _check_deriv(deriv)
        t = np.asarray(t, dtype=float)
        tau = t.reshape(-1) - self.t_ref
        omega = 2.0 * np.pi * np.arange(1, self.n_harmonics + 1) / self.period  # (K,)
        # d^n/dt^n sin(w tau) = w^n sin(w tau + n pi/2), same for cos.
        phase = np.outer(tau, omega) + deriv * (np.pi / 2.0)  # (N, K)
        scale = omega**deriv
        out = np.sin(phase) @ (self.a * scale) + np.cos(phase) @ (self.b * scale)
        if deriv == 0:
            out = out + self.c0 + self.c1 * tau
        elif deriv == 1:
            out = out + self.c1
        return out.reshape(t.shape)


def goodness_of_fit(y, y_fit) -> tuple[float, float]:
    """Residual RMS and Pearson correlation of a fit.

    Parameters
    ----------
    y, y_fit : array_like, shape (N,)
        Data and fitted values, same units. Pairs where either is NaN are
        ignored.

    Returns
    -------
    rms : float
        ``sqrt(mean((y_fit - y)**2))``, signal units.
    r : float
        Pearson correlation coefficient; NaN if either series is constant.

    Raises
    ------
    SkatesimError
        If the shapes differ or no valid pair remains.

    Examples
    --------
    >>> rms, r = goodness_of_fit([0.0, 1.0, 2.0], [0.0, 1.0, 3.0])
    >>> round(rms, 6), round(r, 6)
    (0.57735, 0.981981)
    """
    y = np.asarray(y, dtype=float)
    y_fit = np.asarray(y_fit, dtype=float)
    if y.shape != y_fit.shape:
        raise SkatesimError(
            f"goodness_of_fit: y and y_fit must have the same shape, got {y.shape} and {y_fit.shape}"
        )
    ok = np.isfinite(y) & np.isfinite(y_fit)
    if not ok.any():
        raise SkatesimError("goodness_of_fit: no sample where both y and y_fit are finite")
    y, y_fit = y[ok], y_fit[ok]
    rms = float(np.sqrt(np.mean((y_fit - y) ** 2)))
    dy, df = y - y.mean(), y_fit - y_fit.mean()
    den = np.sqrt(np.sum(dy**2) * np.sum(df**2))
    r = float(np.sum(dy * df) / den) if den > 0 else float("nan")
    return rms, r


def _design(tau: np.ndarray, period: float, n_harmonics: int) -> np.ndarray:
    omega = 2.0 * np.pi * np.arange(1, n_harmonics + 1) / period
    ph = np.outer(tau, omega)
    return np.column_stack([np.ones_like(tau), tau, np.sin(ph), np.cos(ph)])


def fit_fourier(t, y, period: float, n_harmonics: int = 5, t_ref: float | None = None) -> FourierSeries:
    """Least-squares fit of the linear-plus-Fourier function of Schwab et al. eq. 16.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times in seconds (finite; need not be uniform).
    y : array_like, shape (N,)
        Samples, signal units. NaN samples (gaps) are left out of the fit.
    period : float
        Fundamental period ``T`` in seconds, > 0. Schwab et al. uses the length of
        the fitted stretch.
    n_harmonics : int, default 5
        Number of harmonics ``K`` (Schwab et al. uses 5).
    t_ref : float, optional
        Time origin of ``tau = t - t_ref`` in seconds; default ``min(t)``.

    Returns
    -------
    FourierSeries
        With ``window = (min t, max t)`` of the samples used, and the residual
        RMS and Pearson r on those samples.

    Raises
    ------
    SkatesimError
        If the shapes differ, ``period <= 0``, there are fewer valid samples
        than the ``2K + 2`` unknowns, or the basis is rank deficient on the
        given times (e.g. a period that aliases with the sampling).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0, 1.2, 0.01)
    >>> s = fit_fourier(t, 0.3 * np.cos(2 * np.pi * t / 1.2), period=1.2)
    >>> round(float(s.b[0]), 9), s.rms < 1e-12
    (0.3, True)
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or t.shape != y.shape:
        raise SkatesimError(
            f"fit_fourier: t and y must be 1-D arrays of the same length, got shapes {t.shape} and {y.shape}"
        )
    if isinstance(n_harmonics, bool) or int(n_harmonics) != n_harmonics or n_harmonics < 0:
        raise SkatesimError(f"fit_fourier: n_harmonics must be an integer >= 0, got {n_harmonics!r}")
    n_harmonics = int(n_harmonics)
    try:
        period = float(period)
    except (TypeError, ValueError):
        raise SkatesimError(f"fit_fourier: period must be a number of seconds, got {period!r}") from None
    if not (np.isfinite(period) and period > 0):
        raise SkatesimError(f"fit_fourier: period must be > 0 s, got {period!r}")
    if not np.all(np.isfinite(t)):
        raise SkatesimError("fit_fourier: t contains NaN or inf; times must be finite")
    ok = np.isfinite(y)
    n_unknown = 2 * n_harmonics + 2
    if ok.sum() < n_unknown:
        raise SkatesimError(
            f"fit_fourier: {int(ok.sum())} valid samples but {n_unknown} unknowns "
            f"(2*{n_harmonics}+2); give a longer stretch of data or fewer harmonics"
        )
    tt, yy = t[ok], y[ok]
    if t_ref is None:
        t_ref = float(tt.min())
    tau = tt - float(t_ref)
    A = _design(tau, period, n_harmonics)
    coef, _, rank, _ = np.linalg.lstsq(A, yy, rcond=None)
    if rank < n_unknown:
        raise SkatesimError(
            f"fit_fourier: the basis is rank deficient on these times (rank {rank} < {n_unknown}); "
            f"the period {period:g} s may alias with the sampling or the samples are too few/clustered"
        )
    y_fit = A @ coef
    rms, r = goodness_of_fit(yy, y_fit)
    K = n_harmonics
    return FourierSeries(
        c0=coef[0],
        c1=coef[1],
        a=coef[2 : 2 + K],
        b=coef[2 + K :],
        period=period,
        t_ref=float(t_ref),
        window=(float(tt.min()), float(tt.max())),
        rms=rms,
        r=r,
    )


@dataclass(frozen=True, eq=False)
class PiecewiseSeries:
    """Piecewise function made of one :class:`FourierSeries` per piece (stroke).

    Parameters
    ----------
    breaks : ndarray, shape (S+1,)
        Strictly increasing piece boundaries in seconds. Piece ``i`` is used on
        ``[breaks[i], breaks[i+1])``; the last piece also includes its right
        end. Before ``breaks[0]`` piece 0 is used, after ``breaks[-1]`` the last
        piece (extrapolation; trust it only within each piece's fit window).
    pieces : tuple of FourierSeries, length S

    Notes
    -----
    The pieces are fitted independently, so value and derivatives jump at the
    breaks; in Schwab et al. that is intended, since the breaks are skate switches
    where the model state is re-initialised anyway.
    """

    breaks: np.ndarray
    pieces: tuple[FourierSeries, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        br = np.array(self.breaks, dtype=float).reshape(-1)
        pieces = tuple(self.pieces)
        if br.size < 2 or not np.all(np.isfinite(br)) or np.any(np.diff(br) <= 0):
            raise SkatesimError(
                f"PiecewiseSeries: breaks must be >= 2 finite, strictly increasing times, got {br}"
            )
        if len(pieces) != br.size - 1:
            raise SkatesimError(
                f"PiecewiseSeries: {br.size} breaks need {br.size - 1} pieces, got {len(pieces)}"
            )
        br.setflags(write=False)
        object.__setattr__(self, "breaks", br)
        object.__setattr__(self, "pieces", pieces)

    def piece_index(self, t) -> np.ndarray:
        """Index of the piece used at each time; int array, same shape as `t`."""
        t = np.asarray(t, dtype=float)
        idx = np.searchsorted(self.breaks, t, side="right") - 1
        return np.clip(idx, 0, len(self.pieces) - 1)

    def __call__(self, t, deriv: int = 0) -> np.ndarray:
        """Evaluate the piecewise function or an analytic derivative (0..3).

        Parameters
        ----------
        t : float or array_like, any shape
            Times in seconds.
        deriv : int, default 0
            Derivative order 0..3.

        Returns
        -------
        ndarray, same shape as `t`
            Signal units per second**deriv.
        """
        deriv = _check_deriv(deriv)
        t = np.asarray(t, dtype=float)
        flat = t.reshape(-1)
        idx = self.piece_index(flat)
        out = np.empty(flat.shape, dtype=float)
        for i, piece in enumerate(self.pieces):
            sel = idx == i
            if sel.any():
                out[sel] = piece(flat[sel], deriv)
        return out.reshape(t.shape)


PeriodChoice = Union[str, float]


def _grow_window(w0: float, w1: float, min_window: float, t_lo: float, t_hi: float) -> tuple[float, float]:
    """Grow ``[w0, w1]`` to at least ``min_window`` s inside ``[t_lo, t_hi]``.

    Short pieces (the partial strokes at the ends of a trial) are then fitted
    on a window that reaches into the data, so the fit is well determined.
    """
    if not min_window or w1 - w0 >= min_window:
        return w0, w1
    grow = min_window - (w1 - w0)
    w0, w1 = max(w0 - grow / 2, t_lo), min(w1 + grow / 2, t_hi)
    w0 = max(min(w0, w1 - min_window), t_lo)
    w1 = min(max(w1, w0 + min_window), t_hi)
    return w0, w1


def fit_piecewise(
    t,
    y,
    breaks,
    *,
    margin: float = 0.5,
    period: PeriodChoice = "window",
    n_harmonics: int = 5,
    min_window: float = 0.0,
) -> PiecewiseSeries:
    """Fit eq. 16 of Schwab et al. stroke by stroke, each on an extended window.

    Schwab et al. (section 4.1): "The fit is not accurate at the beginning and end
    of the stroke, which results in a mismatch of the initial conditions on
    the velocities and accelerations. Therefore the coordinates are fit at a
    somewhat longer time period and then cut off afterwards." A truncated
    Fourier series with a linear term forces the function to be periodic
    after removing a straight line, so any curvature that is not periodic on
    the window (e.g. a slow speed change) is pushed into Gibbs-like errors at
    the window ends; the value error there is small but the velocity and
    especially the acceleration errors are large, and those are exactly the
    initial conditions the model integration starts from. Fitting on a longer
    window moves the bad ends outside the piece that is kept.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times in seconds.
    y : array_like, shape (N,)
        Samples, signal units (NaN gaps are skipped).
    breaks : array_like, shape (S+1,)
        Strictly increasing piece boundaries in seconds (e.g. the
        ``SwitchSchedule.breaks`` of the skate switches).
    margin : float, default 0.5
        Extension on each side as a fraction of the piece duration ``d_i``:
        piece ``i`` is fitted on ``[breaks[i] - margin*d_i, breaks[i+1] +
        margin*d_i]``, clipped to the data. ``0`` fits on the piece only.
    period : {"window", "piece"} or float, default "window"
        Fundamental period ``T``: ``"window"`` = length of the (clipped) fit
        window, ``"piece"`` = piece duration ``d_i``, or a number of seconds
        used for every piece.
    n_harmonics : int, default 5
        Harmonics per piece.
    min_window : float, default 0
        Minimum fit-window length in seconds; a shorter window (e.g. a
        partial stroke at the start or end of a trial) is grown into the
        data, so that the fit is not ill-conditioned there.

    Returns
    -------
    PiecewiseSeries
        Pieces with ``t_ref`` = fit-window start; each piece's ``window``,
        ``rms`` and ``r`` describe its fit window.

    Raises
    ------
    SkatesimError
        On bad breaks, a negative margin, an unknown period choice, or a piece
        whose window holds fewer samples than unknowns.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(0.0, 3.0, 0.01)
    >>> y = 0.3 * np.sin(2 * np.pi * t / 1.5) + 0.02 * t**2
    >>> p = fit_piecewise(t, y, [0.5, 1.25, 2.0, 2.75])
    >>> len(p.pieces), bool(abs(p(1.0) - y[100]) < 1e-3)
    (3, True)
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or t.shape != y.shape:
        raise SkatesimError(
            f"fit_piecewise: t and y must be 1-D arrays of the same length, got shapes {t.shape} and {y.shape}"
        )
    if t.size == 0 or not np.all(np.isfinite(t)):
        raise SkatesimError("fit_piecewise: t must be a non-empty array of finite times")
    br = np.asarray(breaks, dtype=float).reshape(-1)
    if br.size < 2 or not np.all(np.isfinite(br)) or np.any(np.diff(br) <= 0):
        raise SkatesimError(
            f"fit_piecewise: breaks must be >= 2 finite, strictly increasing times in s, got {br}"
        )
    margin = float(margin)
    if not (np.isfinite(margin) and margin >= 0):
        raise SkatesimError(f"fit_piecewise: margin must be >= 0 (fraction of piece duration), got {margin}")
    if isinstance(period, str):
        if period not in ("window", "piece"):
            raise SkatesimError(
                f"fit_piecewise: period must be 'window', 'piece' or a number of seconds, got {period!r}"
            )
    else:
        try:
            period = float(period)
        except (TypeError, ValueError):
            raise SkatesimError(
                f"fit_piecewise: period must be 'window', 'piece' or a number of seconds, got {period!r}"
            ) from None
    t_lo, t_hi = float(t.min()), float(t.max())
    pieces = []
    for i in range(br.size - 1):
        d = br[i + 1] - br[i]
        w0 = max(br[i] - margin * d, t_lo)
        w1 = min(br[i + 1] + margin * d, t_hi)
        w0, w1 = _grow_window(w0, w1, min_window, t_lo, t_hi)
        sel = (t >= w0) & (t <= w1)
        if not sel.any():
            raise SkatesimError(
                f"fit_piecewise: piece {i} [{br[i]:g}, {br[i + 1]:g}] s has no data "
                f"(data span {t_lo:g}..{t_hi:g} s)"
            )
        w0, w1 = float(t[sel].min()), float(t[sel].max())
        if period == "window":
            T = w1 - w0
        elif period == "piece":
            T = d
        else:
            T = period
        try:
            piece = fit_fourier(t[sel], y[sel], period=T, n_harmonics=n_harmonics, t_ref=w0)
        except SkatesimError as exc:
            raise SkatesimError(f"fit_piecewise: piece {i} [{br[i]:g}, {br[i + 1]:g}] s: {exc}") from None
        pieces.append(piece)
    return PiecewiseSeries(breaks=br, pieces=tuple(pieces))


@dataclass(frozen=True, eq=False)
class PolynomialSeries:
    """Polynomial on a fit window, in a Legendre basis (well conditioned).

    Same call interface as :class:`FourierSeries`: ``p(t, deriv)``. Used for
    signals with kinks at the piece boundaries (absolute positions, whose
    velocity jumps at every skate switch), fitted on the piece only, where a
    truncated Fourier series would be ill-conditioned.
    """

    poly: np.polynomial.Legendre
    window: tuple[float, float]
    rms: float = float("nan")
    r: float = float("nan")

    def __post_init__(self) -> None:
        # Derivative polynomials are built once; evaluation is then cheap.
        object.__setattr__(self, "_derivs", tuple(self.poly.deriv(d) if d else self.poly for d in range(4)))

    def __call__(self, t, deriv: int = 0) -> np.ndarray:
        deriv = _check_deriv(deriv)
        return np.asarray(self._derivs[deriv](np.asarray(t, dtype=float)), dtype=float)


def fit_polynomial_piecewise(t, y, breaks, *, degrees=range(3, 10), min_window: float = 0.0,
                             short_piece: int = 0) -> PiecewiseSeries:
    """Piecewise Legendre polynomial fit, degree per piece chosen by BIC.

    Parameters
    ----------
    t, y : array_like, shape (N,)
        Times (s) and samples.
    breaks : array_like, shape (S+1,)
        Piece boundaries, s; each piece is fitted on its own span (grown to
        ``min_window`` seconds when shorter).
    degrees : iterable of int
        Candidate degrees. A piece with too few samples for every candidate
        is interpolated (degree n-1) instead.
    short_piece : int
        Pieces with fewer samples than this may also use degrees 1 and 2
        (a partial stroke at a trial edge).

    Returns
    -------
    PiecewiseSeries
        With :class:`PolynomialSeries` pieces.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    br = np.asarray(breaks, dtype=float).reshape(-1)
    t_lo, t_hi = float(t.min()), float(t.max())
    pieces = []
    for i in range(br.size - 1):
        w0, w1 = max(br[i], t_lo), min(br[i + 1], t_hi)
        w0, w1 = _grow_window(w0, w1, min_window, t_lo, t_hi)
        sel = (t >= w0) & (t <= w1) & np.isfinite(y)
        n = int(np.count_nonzero(sel))
        best, best_score = None, np.inf
        candidates = sorted(set(degrees) | ({1, 2} if n < short_piece else set()))
        for deg in candidates:
            if n < deg + 3:
                break
            poly = np.polynomial.Legendre.fit(t[sel], y[sel], deg, domain=[w0, w1])
            res = y[sel] - poly(t[sel])
            rss = float(np.dot(res, res))
            score = n * np.log(max(rss, 1e-300) / n) + (deg + 1) * np.log(n)
            if score < best_score:
                best, best_score = (poly, res), score
        if best is None and n >= 1:
            # Too few samples for any candidate: interpolate them (degree n-1).
            poly = np.polynomial.Legendre.fit(t[sel], y[sel], n - 1, domain=[w0, w1 + (w1 == w0)])
            best = (poly, y[sel] - poly(t[sel]))
        if best is None:
            raise SkatesimError(
                f"fit_polynomial_piecewise: piece {i} [{br[i]:g}, {br[i + 1]:g}] s has no samples"
            )
        poly, res = best
        rms, r = goodness_of_fit(y[sel], y[sel] - res)
        pieces.append(PolynomialSeries(poly=poly, window=(float(w0), float(w1)), rms=rms, r=r))
    return PiecewiseSeries(breaks=br, pieces=tuple(pieces))
