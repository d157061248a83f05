"""Time bases of text motion files (TRC, OpenSim MOT/STO): check the printed times, rebuild them.

A text file prints its times with a finite number of decimals: OpenSim's
60 Hz tutorial files print ``0.017, 0.033, 0.050, ...``, so the printed steps
alternate between 0.016 and 0.017 s although the camera clock was regular.
Comparing steps with a relative tolerance refuses such files. Here each
printed time is instead compared with the regular grid ``t0 + i / rate``,
allowing half a unit of the cell's last printed decimal (the rounding the
printer did) plus float slack. A file that passes gets its time base rebuilt
from the rate, exactly regular; a dropped frame (a step of about ``k / rate``
with ``k >= 2``) or a real irregularity is refused, naming the lines.

Functions
---------
:func:`cell_decimals`
    Decimals of one printed number (``"0.017"`` -> 3, ``"1.5e-03"`` -> 4).
:func:`printed_tolerance`
    Half a unit of the last printed decimal of each cell, shape (N,), s.
:func:`regular_time_base`
    Check times against ``t0 + i / rate`` for a stated rate (TRC ``DataRate``).
:func:`infer_time_base`
    Derive the rate from the times (MOT/STO have no rate in the header),
    snapped to the coarsest round value the printed times allow.

All times in s, rates in Hz.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from skatesim.errors import TrialFormatError

__all__ = ["TimeBase", "cell_decimals", "printed_tolerance", "regular_time_base",
           "infer_time_base", "describe_resolution"]

# Float slack on top of the printed precision: parsing a decimal string and
# evaluating t0 + i / rate each cost a few ulp of |t|.
_ULP_SLACK = 64 * np.finfo(float).eps
# ... and times a writer accumulated (t += dt) drift by many ulp (about 1e-10 s after 1e5
# samples): allow a millionth of a period, far below any clock jitter that matters.
_PERIOD_SLACK = 1e-6


def _slack(t: np.ndarray, period: float) -> float:
    """Float slack, s: a few ulp of the largest time plus a millionth of a period."""
    return _ULP_SLACK * max(float(np.max(np.abs(t))), period) + _PERIOD_SLACK * period
_FEW = 3


@dataclass(frozen=True)
class TimeBase:
    """A checked, regular time base.

    Attributes
    ----------
    time : ndarray, shape (N,)
        ``t0 + i / rate``, s (rebuilt; the printed times lie within
        ``resolution`` of it).
    rate : float
        Sample rate, Hz.
    t0 : float
        First time, s.
    resolution : float
        Largest half unit of the last printed decimal over the cells, s
        (0 for full-precision cells).
    max_deviation : float
        Largest ``|printed - rebuilt|``, s.
    note : str
        One line for ``metadata["time_base"]``.
    """

    time: np.ndarray
    rate: float
    t0: float
    resolution: float
    max_deviation: float
    note: str


def cell_decimals(text: str) -> int:
    """Number of decimals a printed number carries (its last digit is ``10**-d``).

    ``"0.017"`` -> 3, ``"2"`` -> 0, ``"1.5e-03"`` -> 4, ``"1500"`` -> 0,
    ``"1.5E3"`` -> -2 (last digit is hundreds).

    Parameters
    ----------
    text : str
        The cell as written in the file.

    Returns
    -------
    int
    """
    s = text.strip().lstrip("+-")
    exp = 0
    for e in ("e", "E"):
        if e in s:
            s, _, ex = s.partition(e)
            try:
                exp = int(ex)
            except ValueError:
                exp = 0
            break
    dec = len(s.partition(".")[2]) if "." in s else 0
    return dec - exp


def printed_tolerance(cells: Sequence[str]) -> np.ndarray:
    """Half a unit of the last printed decimal of each cell, s, shape (N,).

    A printer that strips trailing zeros writes ``1`` for ``1.000``: such a
    cell shows fewer decimals than it had. A cell therefore gets at least
    the smaller of its two neighbours' decimal counts (a printer with a fixed
    number of significant digits, whose decimals fall as the time grows, is
    still honoured at the boundary).

    Parameters
    ----------
    cells : sequence of str, length N
        The time cells as written.

    Returns
    -------
    ndarray, shape (N,)
        ``0.5 * 10**-d_i``.
    """
    d = np.array([cell_decimals(c) for c in cells], dtype=float)
    if d.size >= 2:
        left = np.concatenate(([d[1]], d[:-1]))
        right = np.concatenate((d[1:], [d[-2]]))
        d = np.maximum(d, np.minimum(left, right))
    return 0.5 * 10.0 ** (-d)


def describe_resolution(tol: np.ndarray) -> str:
    """``"0.001 s"`` for a typical half-unit tolerance of 0.0005 s (the printed unit), or ``"full precision"``."""
    unit = 2.0 * float(np.median(tol)) if np.size(tol) else 0.0
    if unit <= 1e-12:
        return "full precision"
    return f"{unit:.3g} s"


def _lines(lines, idx) -> str:
    idx = list(idx)
    shown = ", ".join(str(int(lines[i])) for i in idx[:_FEW])
    return shown + (f", ... ({len(idx)} in total)" if len(idx) > _FEW else "")


def _step_report(t, tol, rate, lines, slack) -> tuple[list[str], list[str]]:
    """Dropped-frame and irregular-step descriptions from the printed steps."""
    dt = np.diff(t)
    k = np.rint(dt * rate)
    allow = tol[:-1] + tol[1:] + slack
    dropped, irregular = [], []
    for j in range(dt.size):
        if k[j] >= 2 and abs(dt[j] - k[j] / rate) <= allow[j] + 0.25 / rate:
            dropped.append(
                f"between lines {lines[j]} and {lines[j + 1]} (t = {t[j]:.6g} to {t[j + 1]:.6g} s, "
                f"a step of {int(k[j])} samples: {int(k[j]) - 1} frame(s) missing)")
        elif abs(dt[j] - 1.0 / rate) > allow[j]:
            irregular.append(f"line {lines[j + 1]} (step {dt[j]:.6g} s)")
    return dropped, irregular


def _check_grid(t, tol, rate, t0, tol0, lines, *, where, column, rate_text, resolution):
    """Raise unless every printed time lies within its tolerance of ``t0 + i / rate``."""
    n = t.size
    grid = t0 + np.arange(n) / rate
    slack = _slack(t, 1.0 / rate)
    allow = tol + tol0 + slack
    dev = np.abs(t - grid)
    bad = np.flatnonzero(dev > allow)
    if not bad.size:
        return grid, float(np.max(dev))
    dropped, irregular = _step_report(t, tol, rate, lines, slack)
    if dropped:
        raise TrialFormatError(
            f"{where}: {column}: dropped frame(s) at {rate_text}: {'; '.join(dropped[:_FEW])}"
            f"{f' ({len(dropped)} in total)' if len(dropped) > _FEW else ''}; insert the missing "
            "rows with empty cells (they become gaps) or resample the file to a constant rate"
        )
    i = int(bad[0])
    steps = f"; irregular steps at {', '.join(irregular[:_FEW])}" if irregular else ""
    raise TrialFormatError(
        f"{where}: {column}: irregular sampling at line {lines[i]}: t = {t[i]:.10g} s but "
        f"t0 + {i} / {rate:.6g} Hz = {grid[i]:.10g} s (off by {dev[i]:.3g} s; the times are "
        f"printed to {resolution}, allowing {allow[i]:.3g} s){steps}; {bad.size} row(s) off the "
        f"{rate_text} grid; resample the file to a constant rate or correct the rate"
    )


def _snap_t0(t_first: float, tol0: float, rate: float, slack: float) -> tuple[float, bool]:
    """Put the first time on the grid ``k / rate`` when its printed precision allows it."""
    k = round(t_first * rate)
    cand = k / rate
    if abs(cand - t_first) <= tol0 + slack:
        return cand, True
    return t_first, False


def regular_time_base(times, cells: Sequence[str], rate: float, *, lines, where: str,
                      column: str = "column 'Time'", rate_name: str = "header DataRate",
                      max_jitter: float = 0.0) -> TimeBase:
    """Check printed times against ``t0 + i / rate`` for a stated rate and rebuild them.

    Parameters
    ----------
    times : array_like, shape (N,)
        Parsed times, s (finite, N >= 2).
    cells : sequence of str, length N
        The same times as written (for their printed precision).
    rate : float
        The stated sample rate, Hz.
    lines : sequence of int, length N
        File line of each row (for messages).
    where : str
        The file, for messages.
    column, rate_name : str
        How messages name the time column and the rate.
    max_jitter : float, default 0
        Extra allowed deviation, as a fraction of the sample period, on top of
        the printed precision (for a clock known to jitter).

    Returns
    -------
    TimeBase

    Raises
    ------
    TrialFormatError
        Non-finite, duplicate or decreasing times (names the line); a dropped
        frame (names the lines around it); a printed time farther from the
        grid than its printed precision allows (names the line).
    """
    t = np.asarray(times, dtype=float)
    lines = list(lines)
    _monotonic(t, lines, where=where, column=column)
    tol = printed_tolerance(cells) + max_jitter / rate
    resolution = describe_resolution(printed_tolerance(cells))
    slack = _slack(t, 1.0 / rate)
    t0, snapped = _snap_t0(float(t[0]), float(tol[0]), rate, slack)
    rate_text = f"{rate_name} {rate:g} Hz"
    grid, dev = _check_grid(t, tol, rate, t0, 0.0 if snapped else float(tol[0]), lines,
                            where=where, column=column, rate_text=rate_text,
                            resolution=resolution)
    note = f"rebuilt from {rate_name} {rate:g} Hz; file times printed to {resolution}"
    if max_jitter:
        note += f" (plus {max_jitter:g} sample of allowed jitter)"
    return TimeBase(grid, float(rate), float(t0), float(np.max(printed_tolerance(cells))), dev, note)


def _monotonic(t, lines, *, where, column):
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise TrialFormatError(
            f"{where}: {column}: missing or non-finite time at line(s) {_lines(lines, bad)}; "
            "every row needs a time (a missing value is allowed only in the signals)")
    if t.size < 2:
        raise TrialFormatError(f"{where}: {t.size} data row(s); at least 2 are needed")
    dt = np.diff(t)
    wrong = np.flatnonzero(dt <= 0)
    if wrong.size:
        i = int(wrong[0]) + 1
        kind = "duplicate time" if dt[i - 1] == 0 else "time goes backwards"
        raise TrialFormatError(
            f"{where}: {column}: {kind} at line {lines[i]} ({t[i]!r} s after {t[i - 1]!r} s at "
            f"line {lines[i - 1]}); rows must have strictly increasing times")


def _nice_rates(rate: float):
    """Round candidates of a fitted rate, coarsest first (60, 59.9, 59.94, ...)."""
    seen = set()
    for d in range(0, 7):
        r = round(rate, d)
        if r > 0 and r not in seen:
            seen.add(r)
            yield r
    yield rate


def infer_time_base(times, cells: Sequence[str], *, lines, where: str,
                    column: str = "column 'time'", n_rows: int | None = None,
                    require_regular: bool = True) -> TimeBase | None:
    """Derive the sample rate of a table without a stated rate and rebuild its time base.

    The median printed step gives the approximate period; each step is
    counted in periods (1, or k >= 2 for dropped frames); a least-squares fit
    of the times on the sample counts gives the rate, then snapped to the
    coarsest round value (integer Hz first) that keeps every printed time
    within its printed precision of ``t0 + i / rate``.

    Parameters
    ----------
    times, cells, lines, where, column
        As :func:`regular_time_base`.
    n_rows : int, optional
        The header's row count (``nRows``), only checked by the caller; named
        in the note when it agrees.
    require_regular : bool, default True
        Raise on a dropped frame or irregular times; if False return None
        for them (a variable-step simulation output).

    Returns
    -------
    TimeBase or None

    Raises
    ------
    TrialFormatError
        Bad times (as :func:`regular_time_base`), when `require_regular`.
    """
    t = np.asarray(times, dtype=float)
    lines = list(lines)
    _monotonic(t, lines, where=where, column=column)
    tol = printed_tolerance(cells)
    resolution = describe_resolution(tol)
    dt = np.diff(t)
    med = float(np.median(dt))
    counts = np.concatenate(([0.0], np.cumsum(np.maximum(np.rint(dt / med), 1.0))))
    if counts[-1] > 0:
        slope = float(np.polyfit(counts, t, 1)[0])
    else:  # pragma: no cover - two rows
        slope = med
    fitted = 1.0 / slope
    slack = _slack(t, slope)
    last_error = None
    for rate in _nice_rates(fitted):
        t0, snapped = _snap_t0(float(t[0]), float(tol[0]), rate, slack)
        try:
            grid, dev = _check_grid(t, tol, rate, t0, 0.0 if snapped else float(tol[0]), lines,
                                    where=where, column=column,
                                    rate_text=f"the rate of the time column {rate:g} Hz",
                                    resolution=resolution)
        except TrialFormatError as exc:
            last_error = exc
            continue
        rows = f", {n_rows} rows as nRows states" if n_rows is not None and n_rows == t.size else ""
        note = (f"rebuilt at {rate:g} Hz derived from the time column (median step "
                f"{med:.6g} s{rows}); file times printed to {resolution}")
        return TimeBase(grid, float(rate), float(t0), float(np.max(tol)), dev, note)
    if require_regular:
        raise last_error
    return None

