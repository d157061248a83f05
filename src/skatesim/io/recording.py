"""What a reader returns: the points of a file, its force signals and analog channels, each at its own rate."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from skatesim.trial import Trial

__all__ = ["Recording"]


@dataclass(frozen=True)
class Recording:
    """One file's content, split by time base.

    Attributes
    ----------
    points : Trial or None
        Marker points (``{landmark}_x/_y/_z``, m) at the point rate; NaN
        where a marker was not valid. None for a file without points (an
        OpenSim GRF ``.mot``).
    forces : Trial or None
        Force-plate signals at their own (analog) rate, SI and the project
        frame when one was given: ``plate{k}_force_{x,y,z}`` (N),
        ``plate{k}_cop_{x,y,z}`` (m), ``plate{k}_moment_{x,y,z}`` (N m),
        plates numbered from 1 in file order.
    analog : pandas.DataFrame or None
        Raw analog channels (``time`` plus one column per channel) at the
        analog rate, in the units of ``info["analog_units"]`` (forces and
        moments converted to SI).
    info : dict
        The reader's summary (rates, labels, units, frame, ``gaps``,
        ``renamed_labels``, warnings, ...), as :func:`skatesim.io.mocap.file_info`.
    """

    points: Trial | None
    forces: Trial | None = None
    analog: Any = None
    info: dict = field(default_factory=dict)
