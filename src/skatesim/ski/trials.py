"""What the two ski models share when they read a :class:`~skatesim.trial.Trial`.

* :func:`record_times` - the time from the start of the record (the ski
  models' inputs and constraints use ``t = 0`` at the start of the push);
* :func:`check_angles` - angle columns must be radians (the native reader
  converts only the columns it recognises, so a file in degrees is caught here);
* :func:`pushing_side` - the leg of the record, from the option or the metadata.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError, UnitsError

__all__ = ["record_times", "check_angles", "pushing_side"]


def record_times(trial) -> tuple[float, np.ndarray, float]:
    """``t0`` (s), ``tau = time - t0`` (s) and the span (s) of a trial."""
    t = np.asarray(trial.time, dtype=float)
    return float(t[0]), t - t[0], float(t[-1] - t[0])


def check_angles(trial, columns, model: str) -> None:
    """Raise UnitsError if an angle column exceeds 2 pi in magnitude (a file in degrees)."""
    for c in columns:
        peak = float(np.max(np.abs(trial[c])))
        if peak > 2.0 * math.pi:
            raise UnitsError(
                f"model {model}: column {c!r} of trial {trial.name!r} reaches |value| = {peak:.4g} > 2 pi: "
                "the angles look like degrees; convert them to radians (the native reader converts only "
                "the columns it recognises)")


def pushing_side(option, metadata) -> str:
    """The leg of the record: the ``side`` option, else the metadata's ``side``, else ``"l"``."""
    side = option if option is not None else (metadata or {}).get("side", "l")
    if side not in ("l", "r"):
        raise ParameterError(f"side must be 'l' or 'r' (the leg of the record), got {side!r}")
    return side
