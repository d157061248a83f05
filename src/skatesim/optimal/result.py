"""The typed result of the optimal-technique problems: :class:`OptimalResult`.

Both :func:`~skatesim.optimal.run.run_optimize` (maximal speed at a power)
and :func:`~skatesim.optimal.reverse.run_min_power` (least power for a speed)
return one. It is a :class:`~skatesim.models.base.ModelResult` whose
``.t`` / ``.table`` / ``.energy`` are those of the re-simulated optimum (the
ordinary simulator run on the optimal pattern), with the solver's details in
``.diagnostics``. Nothing here computes or writes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import pandas as pd

from ..columns import with_units
from ..models.base import ModelResult

__all__ = ["OptimalResult", "SWEEP_UNITS", "sweep_units"]

#: Units of the power-sweep columns (:func:`~skatesim.optimal.run.power_sweep` rows) other than the
#: ``viol_*`` / ``viol_grid_*`` ones, whose unit is the suffix of their name (see :func:`sweep_units`).
SWEEP_UNITS = {
    "power_avg": "W", "speed_optimal": "m/s", "speed_resimulated": "m/s", "stroke_time": "s", "v_max": "m",
    "extension_max": "m", "steer_peak": "rad", "steer_end": "rad", "steer_rate_end": "rad/s",
    "power_positive": "W", "power_net": "W", "converged": "-", "iterations": "-", "seconds": "s",
    "near_speed_threshold": "m/s", "near_stroke_time_min": "s", "near_stroke_time_max": "s",
    "near_v_max_min": "m", "near_v_max_max": "m", "near_seconds": "s",
}

# Unit suffixes of the constraint-violation keys (run.check_constraints), longest first.
_SUFFIX_UNITS = (("_rad_s", "rad/s"), ("_m_s", "m/s"), ("_m", "m"), ("_J", "J"), ("_W", "W"), ("_N", "N"))


def sweep_units(columns) -> dict:
    """``{column: unit}`` of power-sweep columns; a column without a known unit raises KeyError."""
    out = {}
    for c in columns:
        if c in SWEEP_UNITS:
            out[c] = SWEEP_UNITS[c]
            continue
        if c.startswith("viol_"):
            unit = next((u for suffix, u in _SUFFIX_UNITS if c.endswith(suffix)), None)
            if unit is not None:
                out[c] = unit
                continue
        raise KeyError(f"power-sweep column {c!r} has no unit (skatesim.optimal.result.SWEEP_UNITS)")
    return out


@dataclass(frozen=True, kw_only=True, eq=False)
class OptimalResult(ModelResult):
    """An optimal technique, re-simulated (:func:`run_optimize` or :func:`run_min_power`).

    Attributes
    ----------
    t : ndarray, shape (N,)
        Times of the re-simulated optimum (``settings.resim_pairs`` stroke pairs from a switch to the
        left skate), s.
    table : pandas.DataFrame
        The re-simulated optimum's results table (``results.csv``; ``three_mass_2d`` or
        ``two_mass_3d`` columns), with ``attrs["units"]`` for every column.
    energy : dict
        Work terms and the balance residual of the re-simulation, J.
    diagnostics : dict
        Solver details (``method``, ``success``, ``message`` or ``status``, ``iterations`` /
        ``starts``, ``seconds``, ``build_seconds``, ``n_variables``), ``defect_max``, the
        re-simulated constraint violations (``violations``, ``violations_on_optimiser_grid``; units
        in the keys) and the re-simulation's own diagnostics (``resimulation``).
    success, message : bool, str
        Whether the solver converged, and its message.
    kind : str
        ``"max_speed"`` (forward problem) or ``"min_power"`` (reverse problem).
    summary : dict
        What goes to ``summary.json`` (JSON-safe): speeds, powers, limits with their sources,
        active constraints, violations, per-stroke powers, the patterns, solver details.
    solution
        The solver's own result: :class:`~skatesim.optimal.transcription.SolveResult` (forward) or
        :func:`~skatesim.optimal.reverse.min_power`'s dict (reverse).
    resimulated : ModelResult
        The simulator's result of the optimal pattern (``.table`` is this result's table).
    initial : ModelResult or None
        The simulator's result of the initial pattern (forward problem only).
    sweep : pandas.DataFrame
        One row per power of the power sweep, with units (empty without a sweep).
    """

    kind: str
    summary: dict
    solution: Any
    resimulated: ModelResult
    initial: ModelResult | None = None

    def _table(self) -> pd.DataFrame:
        return self.resimulated.table

    @property
    def sweep(self) -> pd.DataFrame:
        rows = self.summary.get("sweep") or []
        df = pd.DataFrame(rows)
        return with_units(df, sweep_units(df.columns))

    @property
    def model(self) -> str:
        return self.summary.get("model", "")

    @property
    def speed(self) -> float:
        """Mean forward speed of the optimum (the NLP's), m/s."""
        return float(self.summary["speed_optimal"])

    @property
    def power(self) -> float:
        """Average positive leg power of the optimum (forward) or the least power found (reverse), W."""
        return float(self.summary["power_min" if self.kind == "min_power" else "power_avg"])

    def __repr__(self) -> str:
        s = self.summary
        state = "ok" if self.success else f"failed: {self.message}"
        if self.kind == "min_power":
            head = (f"least power {s['power_min']:.1f} W for {s['target_speed']:.3f} m/s "
                    f"(re-simulated {s['speed_resimulated']:.3f} m/s)")
        else:
            head = (f"{s['speed_optimal']:.3f} m/s at {s['power_avg_limit']:g} W "
                    f"(re-simulated {s['speed_resimulated']:.3f} m/s)")
            if s.get("sweep"):
                head += f", sweep of {len(s['sweep'])} powers"
        return (f"<OptimalResult {self.kind}: {head}; {s.get('model', '')}, stroke time {s['stroke_time']:.3f} s, "
                f"{len(self.t)} samples; {state}>")
