"""Gaps in recorded signals: find them, tabulate them, fill the short ones, find valid windows.

Real recordings have gaps (a marker not seen by enough cameras, a dropped
row). skatesim keeps them as NaN in the :class:`~skatesim.trial.Trial` and
decides late: a model refuses only the signals it needs where they are
missing (:meth:`Trial.require`), :func:`fill_gaps` interpolates interior gaps
up to a stated length, and :func:`longest_valid_window` finds the longest
stretch where given signals are all valid.

All functions are pure; times in s.

Examples
--------
>>> import numpy as np
>>> t = np.arange(6) * 0.1
>>> v = np.array([0.0, 1.0, np.nan, np.nan, 4.0, 5.0])
>>> [(g["signal"], g["samples"], round(g["duration"], 6)) for g in gap_table(t, {"a": v})]
[('a', 2, 0.3)]
>>> filled, records = fill_gaps(t, {"a": v}, 0.3)
>>> filled["a"].tolist(), records[0]["method"]
([0.0, 1.0, 2.0, 3.0, 4.0, 5.0], 'linear')
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

__all__ = [
    "FILL_METHOD",
    "runs",
    "gap_table",
    "point_gap_table",
    "format_gap_table",
    "describe_filled",
    "fill_gaps",
    "valid_mask",
    "longest_valid_window",
    "unique_labels",
]

#: How :func:`fill_gaps` fills: stated in every record and summary.
FILL_METHOD = "linear"
_FILL_DESCRIPTION = "linear interpolation between the valid samples on either side"


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges ``(start, stop)`` (stop exclusive) of the True runs of a 1-D mask."""
    d = np.diff(np.concatenate(([0], np.asarray(mask, dtype=np.int8), [0])))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))


def _gap_rows(t: np.ndarray, name: str, v: np.ndarray) -> list[dict]:
    n = len(t)
    rows = []
    for a, b in runs(~np.isfinite(v)):
        edge = "start" if a == 0 else ("end" if b == n else "interior")
        # An interior gap lasts from the last valid sample before it to the first after it:
        # that is the stretch an interpolation bridges. An edge gap has only one such sample.
        lo = t[a - 1] if a > 0 else t[a]
        hi = t[b] if b < n else t[b - 1]
        rows.append({"signal": name, "t_start": float(t[a]), "t_end": float(t[b - 1]),
                     "samples": int(b - a), "duration": float(hi - lo), "where": edge})
    return rows


def gap_table(time: np.ndarray, signals: Mapping[str, np.ndarray]) -> list[dict]:
    """One row per gap (run of non-finite samples) of every signal.

    Parameters
    ----------
    time : ndarray, shape (N,)
        Sample times, s.
    signals : mapping of str to ndarray, each shape (N,)
        The signals (NaN marks a missing sample).

    Returns
    -------
    list of dict
        ``signal``, ``t_start`` and ``t_end`` (s, first and last missing sample),
        ``samples``, ``duration`` (s; for an interior gap the time between the
        valid samples on either side, the stretch an interpolation must bridge)
        and ``where`` (``"start"``, ``"end"`` or ``"interior"``), in signal order.
    """
    t = np.asarray(time, dtype=float)
    out: list[dict] = []
    for name, v in signals.items():
        out.extend(_gap_rows(t, name, np.asarray(v, dtype=float)))
    return out


def point_gap_table(time: np.ndarray, signals: Mapping[str, np.ndarray]) -> list[dict]:
    """:func:`gap_table` with each point's ``{p}_x``, ``{p}_y``, ``{p}_z`` as one row set named ``p``.

    A point sample is missing when any of its coordinates is. Signals that are
    not part of a complete x/y/z triple are tabulated on their own.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(4.0)
    >>> nan = np.nan
    >>> s = {"knee_x": [0, nan, 2, 3], "knee_y": [0, 1, 2, 3], "knee_z": [0, 1, 2, nan]}
    >>> [(g["signal"], g["t_start"], g["where"]) for g in point_gap_table(t, s)]
    [('knee', 1.0, 'interior'), ('knee', 3.0, 'end')]
    """
    names = list(signals)
    grouped: dict[str, np.ndarray] = {}
    done: set[str] = set()
    for n in names:
        if n in done:
            continue
        stem = n[:-2] if n[-2:] in ("_x", "_y", "_z") else None
        triple = [f"{stem}_{a}" for a in "xyz"] if stem else []
        if stem and all(c in signals for c in triple):
            stack = np.stack([np.asarray(signals[c], dtype=float) for c in triple])
            grouped[stem] = np.where(np.isfinite(stack).all(axis=0), 0.0, np.nan)
            done.update(triple)
        else:
            grouped[n] = np.asarray(signals[n], dtype=float)
            done.add(n)
    return gap_table(time, grouped)


def format_gap_table(rows: Iterable[Mapping], *, limit: int = 20) -> str:
    """Gap rows as aligned text lines (signal, time range, samples, duration)."""
    rows = list(rows)
    if not rows:
        return "no gaps"
    width = max(len(str(r["signal"])) for r in rows)
    lines = [
        f"{str(r['signal']):<{width}}  {r['t_start']:9.4f} to {r['t_end']:9.4f} s  "
        f"{r['samples']:6d} samples  {r['duration']:8.4f} s  ({r['where']})"
        for r in rows[:limit]
    ]
    if len(rows) > limit:
        lines.append(f"... {len(rows) - limit} more gap(s)")
    return "\n".join(lines)


def describe_filled(records: Iterable[Mapping], limit_s: float | None = None) -> str:
    """One line saying what :func:`fill_gaps` filled, counting a point's x/y/z as one gap.

    Examples
    --------
    >>> rows = [{"signal": f"knee_{a}", "t_start": 0.1, "description": "linear"} for a in "xyz"]
    >>> describe_filled(rows, 0.05)
    'filled 1 gap(s) in 1 signal(s) or point(s), up to 0.05 s each, by linear'
    """
    rows = list(records)
    stems = {(r["signal"][:-2] if r["signal"][-2:] in ("_x", "_y", "_z") else r["signal"], r["t_start"])
             for r in rows}
    names = {name for name, _ in stems}
    limit = f", up to {limit_s:g} s each" if limit_s is not None else ""
    how = rows[0].get("description", rows[0].get("method", FILL_METHOD)) if rows else FILL_METHOD
    return f"filled {len(stems)} gap(s) in {len(names)} signal(s) or point(s){limit}, by {how}"


def fill_gaps(time: np.ndarray, signals: Mapping[str, np.ndarray], max_s: float,
              *, flags: Iterable[str] = ()) -> tuple[dict[str, np.ndarray], list[dict]]:
    """Fill interior gaps up to `max_s` seconds by linear interpolation.

    A gap's length is its ``duration`` in :func:`gap_table` (the time between
    the valid samples on either side). Gaps at the start or end, and longer
    gaps, stay NaN. A flag signal (0/1, named in `flags`) is filled only where
    it has the same value on both sides.

    Parameters
    ----------
    time : ndarray, shape (N,)
        Sample times, s.
    signals : mapping of str to ndarray, each shape (N,)
    max_s : float
        Longest gap to fill, s (> 0).
    flags : iterable of str
        Names of 0/1 flag signals.

    Returns
    -------
    filled : dict of str to ndarray
        Every signal (copies; unchanged ones too).
    records : list of dict
        One per filled gap: the :func:`gap_table` row plus ``method``
        (:data:`FILL_METHOD`) and ``description``.
    """
    t = np.asarray(time, dtype=float)
    flags = set(flags)
    out: dict[str, np.ndarray] = {}
    records: list[dict] = []
    for name, values in signals.items():
        v = np.array(values, dtype=float, copy=True)
        for row in _gap_rows(t, name, v):
            if row["where"] != "interior" or row["duration"] > max_s * (1 + 1e-9):
                continue
            a = int(np.searchsorted(t, row["t_start"]))
            b = a + row["samples"]
            if name in flags and v[a - 1] != v[b]:
                continue
            v[a:b] = np.interp(t[a:b], [t[a - 1], t[b]], [v[a - 1], v[b]])
            records.append({**row, "method": FILL_METHOD, "description": _FILL_DESCRIPTION})
        out[name] = v
    return out, records


def valid_mask(signals: Mapping[str, np.ndarray], names: Iterable[str] | None = None) -> np.ndarray:
    """Boolean mask, shape (N,): samples where all `names` (default: all signals) are finite."""
    names = list(signals) if names is None else list(names)
    if not names:
        raise ValueError("valid_mask needs at least one signal")
    mask = np.ones(len(np.asarray(signals[names[0]])), dtype=bool)
    for n in names:
        mask &= np.isfinite(np.asarray(signals[n], dtype=float))
    return mask


def longest_valid_window(mask: np.ndarray) -> tuple[int, int] | None:
    """The longest run of True in `mask` as ``(start, stop)`` (stop exclusive), or None.

    Ties go to the earliest run.
    """
    best = None
    for a, b in runs(mask):
        if best is None or b - a > best[1] - best[0]:
            best = (a, b)
    return best


def unique_labels(labels: Iterable[str]) -> tuple[list[str], list[tuple[int, str, str]]]:
    """Make labels unique deterministically: the second ``LABEL`` becomes ``LABEL_2``, and so on.

    A generated name never collides with a label that exists elsewhere in the
    list (``LABEL_2`` already taken gives ``LABEL_3``).

    Parameters
    ----------
    labels : iterable of str

    Returns
    -------
    unique : list of str
        Same length and order.
    renamed : list of (index, old, new)
        Each label that was changed.

    Examples
    --------
    >>> unique_labels(["A", "B", "A", "A_2", "A"])
    (['A', 'B', 'A_3', 'A_2', 'A_4'], [(2, 'A', 'A_3'), (4, 'A', 'A_4')])
    """
    labels = [str(x) for x in labels]
    taken = set(labels)
    seen: set[str] = set()
    unique, renamed = [], []
    for i, name in enumerate(labels):
        new = name
        if name in seen:
            k = 2
            while f"{name}_{k}" in taken:
                k += 1
            new = f"{name}_{k}"
            taken.add(new)
            renamed.append((i, name, new))
        seen.add(new)
        unique.append(new)
    return unique, renamed
