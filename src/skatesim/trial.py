"""The :class:`Trial`: one recording as a time base plus named signals.

A trial is the single data type that flows from the readers (:mod:`skatesim.io`)
into kinematics, models and metrics. It is deliberately small: a validated,
immutable container. Processing lives in free functions elsewhere.

Conventions (see ``docs/formats.md``): SI units inside (m, s, kg, N, rad),
global frame x forward, y to the athlete's left, z up. Signal names follow the
native file format, e.g. ``body_x``, ``skate_l_steer``, ``skate_r_normal``.
"""

from __future__ import annotations

import types
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from skatesim.errors import GapError, MissingSignalError, TrialFormatError, TrialTooShortError
from skatesim.gaps import fill_gaps as _fill_gaps
from skatesim.gaps import format_gap_table, gap_table

__all__ = ["Trial"]

_MAX_LISTED = 5


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=np.float64, copy=True)
    a.setflags(write=False)
    return a


def _few(items, n: int = _MAX_LISTED) -> str:
    items = list(items)
    text = ", ".join(str(i) for i in items[:n])
    if len(items) > n:
        text += f", ... ({len(items)} in total)"
    return text


class Trial:
    """A recorded (or synthetic) trial: time base, named signals, metadata.

    Parameters
    ----------
    time : array_like, shape (N,)
        Sample times in seconds. Finite, strictly increasing, ``N >= 2``.
    signals : mapping of str to array_like, each shape (N,)
        Named signals in SI units (m, rad, N; contact flags 0/1). Order is kept.
        NaN marks a missing sample (a gap, :meth:`gaps`); infinity is refused.
    metadata : mapping, optional
        Free metadata (``discipline``, ``mass`` in kg, ``height`` in m,
        ``units``, ...). Copied.
    name : str, default "trial"
        Short name used in messages.
    source : str, optional
        Where the trial came from (usually a file path), used in messages.

    Raises
    ------
    TrialFormatError
        If the time base or any signal is malformed (message names the trial,
        the signal and the first offending sample index and time).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(5) * 0.01
    >>> tr = Trial(t, {"body_x": 2.0 * t}, metadata={"mass": 70.0}, name="demo")
    >>> tr.n_samples, round(tr.sample_rate, 6), tr.columns
    (5, 100.0, ['body_x'])
    >>> float(tr["body_x"][-1])
    0.08
    """

    def __init__(
        self,
        time: ArrayLike,
        signals: Mapping[str, ArrayLike],
        metadata: Mapping | None = None,
        name: str = "trial",
        source: str | None = None,
    ) -> None:
        self.name = str(name)
        self.source = None if source is None else str(source)
        self.metadata: dict[str, Any] = dict(metadata) if metadata is not None else {}
        self.time = self._check_time(time)
        checked: dict[str, np.ndarray] = {}
        for key, values in signals.items():
            if not isinstance(key, str) or not key:
                raise TrialFormatError(
                    f"{self._label()}: signal names must be non-empty strings, got {key!r}"
                )
            if key == "time":
                raise TrialFormatError(
                    f"{self._label()}: 'time' is reserved for the time base; "
                    "pass it as the `time` argument, not as a signal"
                )
            checked[key] = self._check_signal(key, values)
        self._signals = checked
        self.signals: Mapping[str, np.ndarray] = types.MappingProxyType(checked)

    # ------------------------------------------------------------------ checks
    def _label(self) -> str:
        label = f"trial {self.name!r}"
        if self.source:
            label += f" (from {self.source})"
        return label

    def _check_time(self, time: ArrayLike) -> np.ndarray:
        try:
            t = np.asarray(time, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise TrialFormatError(f"{self._label()}: time is not numeric ({exc})") from None
        if t.ndim != 1:
            raise TrialFormatError(
                f"{self._label()}: time must be 1-D with shape (N,), got shape {t.shape}"
            )
        if t.size < 2:
            raise TrialFormatError(
                f"{self._label()}: time has {t.size} sample(s); a trial needs at least 2"
            )
        bad = np.flatnonzero(~np.isfinite(t))
        if bad.size:
            raise TrialFormatError(
                f"{self._label()}: time has {bad.size} non-finite value(s) "
                f"at sample index {_few(bad)}; time stamps must be finite numbers"
            )
        dt = np.diff(t)
        wrong = np.flatnonzero(dt <= 0)
        if wrong.size:
            i = int(wrong[0]) + 1
            kind = "duplicate time" if dt[i - 1] == 0 else "time goes backwards"
            raise TrialFormatError(
                f"{self._label()}: {kind} at sample index {i}: "
                f"t[{i - 1}] = {float(t[i - 1])!r} s, t[{i}] = {float(t[i])!r} s; "
                "time must be strictly increasing"
            )
        return _readonly(t)

    def _check_signal(self, key: str, values: ArrayLike) -> np.ndarray:
        try:
            v = np.asarray(values, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise TrialFormatError(
                f"{self._label()}: signal {key!r} is not numeric ({exc})"
            ) from None
        if v.ndim != 1:
            raise TrialFormatError(
                f"{self._label()}: signal {key!r} must be 1-D with shape (N,), "
                f"got shape {v.shape}"
            )
        if v.shape[0] != self.time.shape[0]:
            raise TrialFormatError(
                f"{self._label()}: signal {key!r} has {v.shape[0]} samples but time has "
                f"{self.time.shape[0]}; every signal must have one value per time stamp"
            )
        bad = np.flatnonzero(np.isinf(v))
        if bad.size:
            where = _few(f"{int(i)} (t={self.time[i]:.6g} s)" for i in bad)
            raise TrialFormatError(
                f"{self._label()}: signal {key!r} has {bad.size} infinite value(s) "
                f"at sample index {where}; mark a missing sample as NaN (an empty cell) instead"
            )
        return _readonly(v)

    # ---------------------------------------------------------------- access
    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._signals[name]
        except KeyError:
            raise MissingSignalError(
                f"{self._label()} has no signal {name!r}; "
                f"available: {', '.join(self.columns) or '(none)'}"
            ) from None

    def __contains__(self, name: object) -> bool:
        return name in self._signals

    def __repr__(self) -> str:
        return (
            f"Trial(name={self.name!r}, n_samples={self.n_samples}, "
            f"duration={self.duration:.6g} s, columns={self.columns!r})"
        )

    @property
    def columns(self) -> list[str]:
        """list of str: signal names, in order."""
        return list(self._signals)

    @property
    def n_samples(self) -> int:
        """int: number of samples N."""
        return int(self.time.shape[0])

    @property
    def duration(self) -> float:
        """float: ``time[-1] - time[0]`` in seconds."""
        return float(self.time[-1] - self.time[0])

    @property
    def sample_rate(self) -> float:
        """float: sample rate in Hz, ``1 / median(diff(time))``."""
        return float(1.0 / np.median(np.diff(self.time)))

    # ------------------------------------------------------------------- gaps
    def gaps(self, names=None) -> list[dict]:
        """Gap table (runs of NaN) of the signals `names` (default: all).

        Returns
        -------
        list of dict
            One row per gap, as :func:`skatesim.gaps.gap_table`: ``signal``,
            ``t_start``, ``t_end`` (s), ``samples``, ``duration`` (s), ``where``.
        """
        names = self.columns if names is None else list(names)
        missing = [n for n in names if n not in self._signals]
        if missing:
            self[missing[0]]  # the usual MissingSignalError
        return gap_table(self.time, {n: self._signals[n] for n in names})

    def fill_gaps(self, max_s: float) -> Trial:
        """Return a trial with interior gaps up to `max_s` seconds filled linearly.

        Longer gaps and gaps at the start or end stay NaN; a ``*_contact``
        flag is filled only where it is the same on both sides. The filled
        gaps are appended to ``metadata["gap_filling"]`` (rows of
        :func:`skatesim.gaps.fill_gaps`, with the method).

        Raises
        ------
        ParameterError
            If `max_s` is not a positive number.
        """
        from skatesim.errors import ParameterError

        try:
            ok = float(max_s) > 0 and np.isfinite(float(max_s))
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ParameterError(
                f"fill-gaps must be a positive number of seconds (the longest gap to fill), got {max_s!r}"
            )
        flags = [n for n in self.columns if n.endswith("_contact") or n.endswith("_flag")]
        filled, records = _fill_gaps(self.time, self._signals, float(max_s), flags=flags)
        meta = dict(self.metadata)
        meta["gap_filling"] = list(meta.get("gap_filling", [])) + records
        meta["gap_fill_limit_s"] = float(max_s)
        return self._new(self.time, filled, meta)

    @property
    def has_gaps(self) -> bool:
        """bool: whether any signal has a missing (NaN) sample."""
        return any(np.isnan(v).any() for v in self._signals.values())

    # ----------------------------------------------------------- requirements
    def require(self, *names: str, model: str | None = None) -> None:
        """Check that all `names` are signals of this trial, without gaps.

        Parameters
        ----------
        *names : str
            Signal names needed.
        model : str, optional
            Name of the model or analysis needing them (used in the message).

        Raises
        ------
        MissingSignalError
            Listing all missing names, who needs them and what the trial has.
        GapError
            If a needed signal has gaps: names each with its time ranges.
        """
        who = f"model {model!r}" if model else "this analysis"
        missing = [n for n in names if n not in self._signals]
        if missing:
            raise MissingSignalError(
                f"{who} needs signal(s) {', '.join(missing)} which {self._label()} does not "
                f"have; the trial has: {', '.join(self.columns) or '(no signals)'}"
            )
        rows = self.gaps(dict.fromkeys(names))
        if rows:
            holed = list(dict.fromkeys(r["signal"] for r in rows))
            raise GapError(
                f"{who} needs signal(s) {', '.join(holed)} without gaps, but {self._label()} "
                f"has {len(rows)} gap(s) in them:\n{format_gap_table(rows, limit=8)}\n"
                "fill short gaps with --fill-gaps SECONDS, or run on the longest valid stretch "
                "with --window auto (or --window T0:T1)",
                signals=holed,
            )

    def require_duration(self, seconds: float, what: str) -> None:
        """Check that the trial lasts at least `seconds`.

        Parameters
        ----------
        seconds : float
            Minimum duration in s.
        what : str
            What needs it (used in the message).

        Raises
        ------
        TrialTooShortError
        """
        if self.duration < seconds:
            raise TrialTooShortError(
                f"{self._label()} lasts {self.duration:.3g} s; "
                f"{what} needs at least {seconds:.3g} s"
            )

    # ------------------------------------------------------------ derivation
    def _new(self, time, signals, metadata) -> Trial:
        return Trial(time, signals, metadata=metadata, name=self.name, source=self.source)

    def with_signals(self, **new: ArrayLike) -> Trial:
        """Return a new trial with signals added or replaced (each shape (N,))."""
        signals = dict(self._signals)
        signals.update(new)
        return self._new(self.time, signals, self.metadata)

    def with_metadata(self, **new: Any) -> Trial:
        """Return a new trial with metadata keys added or replaced."""
        meta = dict(self.metadata)
        meta.update(new)
        return self._new(self.time, self._signals, meta)

    def slice(self, t0: float, t1: float) -> Trial:
        """Return the part with ``t0 <= time <= t1`` (seconds, inclusive).

        Raises
        ------
        TrialTooShortError
            If fewer than 2 samples fall in the window.
        """
        mask = (self.time >= t0) & (self.time <= t1)
        if np.count_nonzero(mask) < 2:
            raise TrialTooShortError(
                f"{self._label()}: the window [{t0:g}, {t1:g}] s holds "
                f"{np.count_nonzero(mask)} sample(s); a trial needs at least 2 "
                f"(the trial spans {self.time[0]:g} to {self.time[-1]:g} s)"
            )
        return self._new(
            self.time[mask], {k: v[mask] for k, v in self._signals.items()}, self.metadata
        )

    # ----------------------------------------------------------------- pandas
    def to_pandas(self):
        """Return a :class:`pandas.DataFrame` with ``time`` first, then the signals."""
        import pandas as pd

        data = {"time": np.array(self.time)}
        data.update({k: np.array(v) for k, v in self._signals.items()})
        return pd.DataFrame(data)

    @classmethod
    def from_pandas(cls, df, metadata: Mapping | None = None, name: str = "trial",
                    source: str | None = None) -> Trial:
        """Build a trial from a DataFrame with a ``time`` column (s) and signal columns.

        Raises
        ------
        TrialFormatError
            If there is no ``time`` column or a column name is duplicated.
        """
        cols = [str(c) for c in df.columns]
        label = f"trial {name!r}" + (f" (from {source})" if source else "")
        if "time" not in cols:
            raise TrialFormatError(
                f"{label}: the DataFrame has no 'time' column; columns are {cols}"
            )
        dup = sorted({c for c in cols if cols.count(c) > 1})
        if dup:
            raise TrialFormatError(f"{label}: duplicate column name(s) {dup}")
        signals = {str(c): df[c].to_numpy() for c in df.columns if str(c) != "time"}
        return cls(df["time"].to_numpy(), signals, metadata=metadata, name=name, source=source)
