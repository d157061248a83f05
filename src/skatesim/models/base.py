"""The model contract: what every skatesim model provides, and what it returns.

A model is an object (usually a module-level instance of a small class) with

* ``name`` - the registry name, e.g. ``"three-mass-2d"``;
* ``Params`` - its frozen parameter dataclass, each field declared with
  :func:`skatesim.parameters.param` (unit, range, fit bounds, source);
* ``references`` - author-year keys of :mod:`skatesim.references`;
* ``report`` - which report :mod:`skatesim.report` draws (``"generic"`` for a
  model of your own); optional ``example``, the bundled trial it runs on by default;
* ``inputs_from(trial, **options) -> inputs`` - all pre-processing, once per
  trial (``trial.require`` first, so missing signals are named);
* ``initial_state(inputs, params, **options) -> inputs`` - the inputs with
  their initial state fitted to the measurement (or unchanged where the
  model has nothing to fit); an explicit step, so that ``simulate`` is pure;
* ``simulate(inputs, params, **options) -> ModelResult`` - pure dynamics from
  ``inputs.initial_state``: no fitting, no I/O;
* ``compare(result, inputs) -> Comparison`` - agreement with the measured
  signals (J_min, the eq. 18 fitness, Pearson r / Bland-Altman);
* ``summarize(trial, inputs, params, provenance, result, comparison, settings)
  -> dict`` - the model's part of ``summary.json`` (JSON-able).

:class:`Model` states this as a :class:`typing.Protocol`;
:func:`check_model` checks an object against it (the conformance test runs it
over every registered model). :class:`ModelResult` is the base of every
model's result: ``.t``, ``.table`` (a DataFrame whose ``attrs["units"]``
gives every column's unit), ``.energy``, ``.diagnostics``, ``.success``,
``.message``.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field, is_dataclass
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
import pandas as pd

from ..columns import with_units

__all__ = ["Model", "ModelBase", "ModelResult", "Comparison", "check_model", "REQUIRED_METHODS",
           "REQUIRED_ATTRIBUTES", "split_options"]

REQUIRED_ATTRIBUTES = ("name", "Params", "references", "report")
REQUIRED_METHODS = ("inputs_from", "initial_state", "simulate", "compare", "summarize")


@runtime_checkable
class Model(Protocol):
    """What :func:`skatesim.analyze` and the workflows need of a model (see the module docstring)."""

    name: str
    Params: type
    references: tuple
    report: str

    def inputs_from(self, trial, **options) -> Any: ...

    def initial_state(self, inputs, params, **options) -> Any: ...

    def simulate(self, inputs, params, **options) -> "ModelResult": ...

    def compare(self, result: "ModelResult", inputs) -> "Comparison": ...

    def summarize(self, trial, inputs, params, provenance: dict, result: "ModelResult",
                  comparison: "Comparison", settings: dict) -> dict: ...


class ModelBase:
    """What most models share; subclassing it is optional (the contract is :class:`Model`).

    Gives the parameter resolution from ``Params``' field metadata and the trial's metadata
    (:func:`skatesim.parameters.resolve`: ``--set``, then the sidecar's ``parameters``, ``mass``
    and ``height``, then the defaults), an ``initial_state`` with nothing to fit, and a short repr.
    """

    name: str = ""
    Params: type = None
    references: tuple = ()
    report: str = "generic"
    description: str = ""
    #: The bundled example trial the model runs on when no trial is given (None: none).
    example: str | None = None

    def __repr__(self) -> str:
        return f"<skatesim model {self.name!r}: {self.description}>"

    def resolve_params(self, overrides=None, metadata=None):
        """``(params, provenance)`` from ``overrides``, the trial's metadata and the field defaults."""
        from ..parameters import resolve
        return resolve(self.Params, None, self.name, overrides, metadata)

    def initial_state(self, inputs, params):
        """Nothing to fit: the inputs' initial state comes from the data or the parameters."""
        return inputs


@dataclass(frozen=True, kw_only=True, eq=False, repr=False)
class ModelResult:
    """Base of every model's result.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Output times, s.
    table : pandas.DataFrame
        ``time`` and the output columns (project frame, SI); ``table.attrs["units"]``
        maps every column to its unit. Subclasses may build it lazily.
    energy : dict
        Work terms and the balance residual, J (empty where the model has none).
    diagnostics : dict
        Solver details: step, residuals, iterations.
    success : bool
    message : str
    """

    t: np.ndarray
    energy: dict = field(default_factory=dict)
    diagnostics: dict = field(default_factory=dict)
    success: bool = True
    message: str = ""
    #: Units of columns the grammar of :mod:`skatesim.columns` cannot read from the name.
    unit_overrides: ClassVar[dict] = {}

    @property
    def table(self) -> pd.DataFrame:
        return with_units(self._table(), self.unit_overrides)

    def _table(self) -> pd.DataFrame:  # pragma: no cover - every subclass defines it
        raise NotImplementedError

    def to_pandas(self) -> pd.DataFrame:
        """The same as :attr:`table` (scipy / python-control naming)."""
        return self.table

    def __repr__(self) -> str:
        n = len(self.t)
        span = f"{self.t[0]:.3f}-{self.t[-1]:.3f} s" if n else "empty"
        state = "ok" if self.success else f"failed: {self.message}"
        return f"<{type(self).__name__}: {n} samples, {span}, {state}>"


@dataclass(frozen=True, eq=False)
class Comparison:
    """How a model result agrees with the measurement.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per compared variable (index ``variable``); columns include
        ``unit`` and the model's measures (E, R, RMSE, pearson_r, bias, ...).
        Empty (no rows) when the trial has nothing to compare with.
    objective : float or None
        The model's single agreement number (J_min, Schwab et al. eq. 24;
        the fitness of Zhu et al. eq. 18); None when nothing was compared.
    objective_name : str
        What ``objective`` is, e.g. ``"J_min (eq. 24)"``.
    details : dict
        JSON-able extras for the summary (the model's own layout).
    """

    table: pd.DataFrame
    objective: float | None = None
    objective_name: str = ""
    details: dict = field(default_factory=dict)

    @classmethod
    def empty(cls, why: str = "nothing measured to compare with") -> "Comparison":
        df = pd.DataFrame(columns=["unit"])
        df.index.name = "variable"
        return cls(table=df, objective=None, objective_name="", details={"note": why})


def check_model(model) -> list[str]:
    """What ``model`` misses of the :class:`Model` contract (empty list: conforms).

    Checks the attributes, that the methods are callable with the contract's
    positional arguments, that ``Params`` is a frozen dataclass whose fields
    all carry :func:`skatesim.parameters.param` metadata, and that the
    references are known keys.
    """
    from ..parameters import parameter_info
    from ..references import REFERENCES

    problems = []
    for a in REQUIRED_ATTRIBUTES:
        if not hasattr(model, a):
            problems.append(f"missing attribute {a!r}")
    arity = {"inputs_from": 1, "initial_state": 2, "simulate": 2, "compare": 2, "summarize": 7}
    for m in REQUIRED_METHODS:
        fn = getattr(model, m, None)
        if not callable(fn):
            problems.append(f"missing method {m}()")
            continue
        try:
            sig = inspect.signature(fn)
            sig.bind(*([None] * arity[m]))
        except TypeError:
            problems.append(f"{m}() does not take {arity[m]} positional arguments")
        except ValueError:
            pass
    name = getattr(model, "name", None)
    if name is not None and (not isinstance(name, str) or not name):
        problems.append("name must be a non-empty string")
    P = getattr(model, "Params", None)
    if P is not None:
        if not (isinstance(P, type) and is_dataclass(P) and P.__dataclass_params__.frozen):
            problems.append("Params must be a frozen dataclass")
        else:
            try:
                parameter_info(P)
            except TypeError as exc:
                problems.append(str(exc))
    for key in getattr(model, "references", ()) or ():
        if key not in REFERENCES:
            problems.append(f"unknown reference key {key!r} (skatesim.references)")
    return problems


def split_options(model, options: dict) -> dict:
    """Route keyword options to the model step that accepts them.

    Returns ``{"inputs_from": {...}, "initial_state": {...}, "simulate": {...}}``;
    an option no step accepts raises :class:`~skatesim.errors.ParameterError`
    naming the ones that are accepted. An option accepted by several steps
    goes to each (``substeps``: the initial-state fit and the simulation).
    """
    from ..errors import ParameterError

    steps = ("inputs_from", "initial_state", "simulate")
    accepted = {}
    for step in steps:
        sig = inspect.signature(getattr(model, step))
        accepted[step] = {p.name for p in sig.parameters.values()
                          if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)} - {"trial", "inputs", "params"}
    out = {s: {} for s in steps}
    unknown = []
    for k, v in options.items():
        hit = [s for s in steps if k in accepted[s]]
        if not hit:
            unknown.append(k)
        for s in hit:
            out[s][k] = v
    if unknown:
        known = sorted(set().union(*accepted.values()))
        raise ParameterError(f"model {model.name} has no option(s) {', '.join(sorted(unknown))}; "
                             f"its options: {', '.join(known) or 'none'}")
    return out
