"""Every model's parameters: one frozen dataclass, one source of truth per field.

Each field of a model's parameter dataclass is declared with :func:`param`,
which stores its unit, physical range, fit bounds and the source of its
default in the field's metadata. Everything else derives from there:
:func:`parameter_info` (the ``PARAMETER_INFO`` table of a model),
validation (:func:`validate_fields`, called by ``__post_init__``), the
``--set`` / ``--fit`` help, the fit bounds of :mod:`skatesim.identify.fit`,
and the provenance in the summary (:func:`resolve`).

Examples
--------
>>> from dataclasses import dataclass
>>> @dataclass(frozen=True)
... class GlideParams:
...     mass: float = param(None, "kg", (20, 250), "required: trial metadata")
...     k1: float = param(0.16, "N s^2/m^2", (0, 2), "Schwab et al. Table 1", fit=(0.1, 0.3))
...     def __post_init__(self):
...         validate_fields(self)
>>> GlideParams(mass=70).k1
0.16
>>> parameter_info(GlideParams)["k1"]["fit_bounds"]
(0.1, 0.3)
"""

from __future__ import annotations

import dataclasses
from dataclasses import fields

import numpy as np

from .errors import ParameterError

__all__ = ["param", "parameter_info", "fit_bounds", "validate_fields", "resolve", "positive_number",
           "parameter_table", "trial_parameters"]

#: Top-level metadata keys that are also parameters (taken when the sidecar's ``parameters`` lacks them).
_METADATA_PARAMETERS = ("mass", "height")

#: Field metadata keys written by :func:`param`.
_META = "skatesim"


def param(default, unit: str, range_: tuple, source: str, *, fit: tuple | None = None, doc: str = ""):
    """A parameter field: default, unit, physical range, source of the default, fit bounds.

    Parameters
    ----------
    default : float or None
        SI value; None means the user or the trial must give it (the mass:
        no silent default for what must be measured).
    unit : str
        SI unit, e.g. ``"kg"``, ``"N s^2/m^2"``, ``"-"``.
    range_ : (float, float)
        Physical range, checked on construction.
    source : str
        Where the default comes from (author-year, table or equation).
    fit : (float, float), optional
        Bounds for estimating the parameter (``--fit``); default: not fittable.
    doc : str
        One line for the ``--set`` help.

    Returns
    -------
    dataclasses.Field
    """
    meta = {_META: {"unit": unit, "default": default, "range": tuple(float(v) for v in range_),
                    "source": source, "fit_bounds": None if fit is None else tuple(float(v) for v in fit),
                    "doc": doc}}
    if default is None:
        return dataclasses.field(metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def parameter_info(cls) -> dict:
    """``{name: {"unit", "default", "range", "source", "fit_bounds", "doc"}}`` of a parameter dataclass."""
    out = {}
    for f in fields(cls):
        if _META not in f.metadata:
            raise TypeError(f"{cls.__name__}.{f.name} is not declared with skatesim.parameters.param()")
        out[f.name] = dict(f.metadata[_META])
    return out


def fit_bounds(cls) -> dict:
    """``{name: (lo, hi)}`` of the fittable parameters of ``cls``."""
    return {n: i["fit_bounds"] for n, i in parameter_info(cls).items() if i["fit_bounds"] is not None}


def parameter_table(info: dict):
    """The provenance dict of :func:`resolve` as a DataFrame: index name; value, unit, source."""
    import pandas as pd
    rows = {n: {"value": p.get("value"), "unit": p.get("unit"), "source": p.get("source")}
            for n, p in info.items()}
    df = pd.DataFrame.from_dict(rows, orient="index", columns=["value", "unit", "source"])
    df.index.name = "parameter"
    return df


def positive_number(name: str, value, unit: str, kind: str = "limit") -> float:
    """``value`` as a positive finite float, or one ParameterError naming ``kind name`` and its unit."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{kind} {name} must be a number ({unit}), got {value!r}") from None
    if not (np.isfinite(v) and v > 0):
        raise ParameterError(f"{kind} {name}={value!r} {unit} must be a positive finite number")
    return v


def trial_parameters(metadata, info: dict) -> dict:
    """``{name: (value, source)}`` from a trial's metadata: its ``parameters``, then ``mass`` / ``height``.

    The sidecar's ``"parameters"`` holds ``{name: {"value": SI value, "source": ...}}`` (or plain
    values); names the model does not have are skipped (a trial may carry the parameters of
    several models). A top-level ``mass`` or ``height`` is used when ``parameters`` has none and
    the model has that parameter.

    Raises
    ------
    ParameterError
        ``parameters`` is not an object, or an entry has no ``value``.

    Examples
    --------
    >>> info = {"mass": {}, "mu": {}}
    >>> trial_parameters({"mass": 80.0, "parameters": {"mu": {"value": 0.15, "source": "Table 2"}}}, info)
    {'mu': (0.15, 'Table 2'), 'mass': (80.0, 'trial metadata')}
    """
    metadata = metadata or {}
    raw = metadata.get("parameters") or {}
    if not isinstance(raw, dict):
        raise ParameterError("the trial's metadata 'parameters' must be an object "
                             f"{{name: {{\"value\": ..., \"source\": ...}}}}, got {type(raw).__name__}")
    out = {}
    for name, entry in raw.items():
        if name not in info:
            continue
        if isinstance(entry, dict):
            if "value" not in entry:
                raise ParameterError(f"the trial's parameter {name!r} has no 'value' (SI units)")
            out[name] = (entry["value"], str(entry.get("source", "trial metadata")))
        else:
            out[name] = (entry, "trial metadata")
    for name in _METADATA_PARAMETERS:
        if name in info and name not in out and metadata.get(name) is not None:
            out[name] = (metadata[name], "trial metadata")
    return out


def validate_fields(params, info_table: dict | None = None) -> None:
    """Coerce every field to float and check its physical range (raises ParameterError).

    ``info_table`` defaults to the field metadata of ``params``' class (:func:`parameter_info`).
    """
    info_table = parameter_info(type(params)) if info_table is None else info_table
    for f in fields(params):
        info = info_table[f.name]
        value = getattr(params, f.name)
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"parameter {f.name!r} must be a number ({info['unit']}), got {value!r}") from None
        lo, hi = info["range"]
        if not (np.isfinite(value) and lo <= value <= hi):
            raise ParameterError(
                f"parameter {f.name}={value:g} {info['unit']} is outside its physical range "
                f"[{lo:g}, {hi:g}] {info['unit']}")
        object.__setattr__(params, f.name, value)


def resolve(cls, info_table: dict | None, model: str, overrides=None, metadata=None, case_values=None,
            case_source="case"):
    """Parameters from overrides, then a case's values, then the trial's metadata, then the defaults.

    The trial's metadata gives the values in its ``parameters`` and its ``mass`` / ``height``
    (:func:`trial_parameters`), each with its source.

    Parameters
    ----------
    cls : type
        The frozen parameter dataclass.
    info_table : dict or None
        ``{name: {"unit", "default", "range", "source"}}``; a default of None
        means the value must come from the user or the trial (the mass).
        None: :func:`parameter_info` of ``cls``.
    model : str
        Model name (for messages).
    overrides : dict, optional
        ``{name: value}`` from the user; unknown names raise.
    metadata : dict, optional
        Trial metadata; its ``mass`` (kg) is used when not overridden.
    case_values : dict, optional
        ``{name: (value, source)}`` (or plain values) from a bundled case.
    case_source : str
        Source text for case values given without one.

    Returns
    -------
    params : cls
    info : dict
        ``{name: {"value", "unit", "source"}}``.
    """
    table = parameter_info(cls) if info_table is None else info_table
    overrides = dict(overrides or {})
    unknown = sorted(set(overrides) - set(table))
    if unknown:
        raise ParameterError(f"unknown parameter(s) {', '.join(unknown)} for model {model}; "
                             f"known: {', '.join(table)}")
    case_values = dict(case_values or {})
    from_trial = trial_parameters(metadata, table)
    values, sources = {}, {}
    for name, meta in table.items():
        if name in overrides:
            values[name], sources[name] = overrides[name], "user (--set)"
        elif name in case_values:
            v = case_values[name]
            values[name], sources[name] = (v if isinstance(v, tuple) else (v, case_source))
        elif name in from_trial:
            values[name], sources[name] = from_trial[name]
        elif meta["default"] is not None:
            values[name], sources[name] = meta["default"], meta["source"]
        else:
            raise ParameterError(
                f"model {model} needs the skater's mass: add \"mass\": <kg> to the trial's JSON "
                "sidecar or pass --set mass=<kg>"
                if name == "mass" else f"model {model} needs parameter {name!r}: pass --set {name}=VALUE")
    params = cls(**values)
    info = {name: {"value": getattr(params, name), "unit": table[name]["unit"], "source": sources[name]}
            for name in table}
    return params, info
