"""The result family of a whole analysis: :class:`Analysis`.

A model's own output is a :class:`skatesim.models.base.ModelResult`; an
:class:`Analysis` bundles it with what was compared and how it was set up.
Nothing here computes or writes; :func:`skatesim.analyze` builds it and
:func:`skatesim.write_analysis` writes it.
"""

from __future__ import annotations

import html
from dataclasses import dataclass, field

import pandas as pd

__all__ = ["Analysis"]


@dataclass(frozen=True, eq=False)
class Analysis:
    """Everything one analysis produced, in memory.

    Attributes
    ----------
    summary : dict
        What goes to ``summary.json`` (JSON-able).
    results : pandas.DataFrame
        The model output (``results.csv``); ``attrs["units"]`` gives each column's unit.
    measured : pandas.DataFrame
        Measured counterparts on the result's time base (empty where none).
    inputs : pandas.DataFrame
        The model's inputs as used (parametrised leg extensions, angles ...).
    result : ModelResult or None
        The model's typed result (``.t``, ``.table``, ``.energy``, ``.diagnostics``, ...).
    comparison : Comparison or None
        Agreement with the measurement.
    """

    summary: dict
    results: pd.DataFrame
    measured: pd.DataFrame = field(default_factory=pd.DataFrame)
    inputs: pd.DataFrame = field(default_factory=pd.DataFrame)
    result: object = None
    comparison: object = None

    @property
    def model(self) -> str:
        return self.summary.get("model", "")

    @property
    def parameters(self) -> pd.DataFrame:
        """Parameters used: index name; columns value, unit, source."""
        from .parameters import parameter_table
        return parameter_table(self.summary.get("parameters", {}))

    @property
    def metrics(self) -> pd.DataFrame:
        """Agreement with the measurement, one row per variable (empty if nothing was compared)."""
        if self.comparison is not None:
            return self.comparison.table
        df = pd.DataFrame(columns=["unit"])
        df.index.name = "variable"
        return df

    @property
    def warnings(self) -> list:
        return list(self.summary.get("warnings", []))

    def _headline(self) -> list[str]:
        s = self.summary
        lines = [f"skatesim Analysis: model {s.get('model')!r} on trial {s.get('trial')!r}"]
        n, d = s.get("samples"), s.get("duration")
        if n is not None and d is not None:
            lines[0] += f" ({n} samples, {d:.2f} s)"
        c = self.comparison
        if c is not None and c.objective is not None:
            lines.append(f"  {c.objective_name} = {c.objective:.4g} over {len(c.table)} variables")
        values = [f"{k}={p['value']:.4g}" for k, p in s.get("parameters", {}).items()
                  if isinstance(p.get("value"), (int, float))]
        lines.append(f"  results: {self.results.shape[0]} rows x {self.results.shape[1]} columns; "
                     f"parameters: {', '.join(values[:8])}" + (" ..." if len(values) > 8 else ""))
        if self.warnings:
            lines.append(f"  {len(self.warnings)} warning(s): {self.warnings[0][:90]}"
                         + (" ..." if len(self.warnings[0]) > 90 or len(self.warnings) > 1 else ""))
        return lines

    def __repr__(self) -> str:
        return "\n".join(self._headline()) + "\n  (.results, .parameters, .metrics, .warnings, .summary)"

    def _repr_html_(self) -> str:
        head = "".join(f"<div>{html.escape(line)}</div>" for line in self._headline())
        params = self.parameters.to_html(float_format=lambda v: f"{v:.6g}")
        metrics = self.metrics.to_html(float_format=lambda v: f"{v:.4g}") if len(self.metrics) else ""
        return (f"<div class='skatesim-analysis'>{head}<details><summary>parameters</summary>{params}</details>"
                + (f"<details><summary>metrics</summary>{metrics}</details>" if metrics else "") + "</div>")
