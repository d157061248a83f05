"""Resolution and validation of every model's frozen parameter dataclass.

Each model module has a frozen dataclass of parameters (SI units, defaults
from the papers' tables) and a ``PARAMETER_INFO`` dict ``{name: {"unit",
"default", "range", "source"}}``. :func:`resolve` builds the dataclass from
user overrides (``--set NAME=VALUE``), a bundled case's values, the trial's
mass and the defaults, and reports the value, unit and source of each
parameter; :func:`validate_fields` checks the physical ranges.
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from .errors import ParameterError

__all__ = ["validate_fields", "resolve", "positive_number"]


def positive_number(name: str, value, unit: str, kind: str = "limit") -> float:
    """``value`` as a positive finite float, or one ParameterError naming ``kind name`` and its unit."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{kind} {name} must be a number ({unit}), got {value!r}") from None
    if not (np.isfinite(v) and v > 0):
        raise ParameterError(f"{kind} {name}={value!r} {unit} must be a positive finite number")
    return v


def validate_fields(params, parameter_info: dict) -> None:
    """Coerce every field to float and check its physical range (raises ParameterError)."""
    for f in fields(params):
        info = parameter_info[f.name]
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


def resolve(cls, parameter_info: dict, model: str, overrides=None, metadata=None, case_values=None,
            case_source="case"):
    """Parameters from overrides, then a case's values, then the trial's mass, then the defaults.

    Parameters
    ----------
    cls : type
        The frozen parameter dataclass.
    parameter_info : dict
        ``{name: {"unit", "default", "range", "source"}}``; a default of None
        means the value must come from the user or the trial (the mass).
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
    overrides = dict(overrides or {})
    unknown = sorted(set(overrides) - set(parameter_info))
    if unknown:
        raise ParameterError(f"unknown parameter(s) {', '.join(unknown)} for model {model}; "
                             f"known: {', '.join(parameter_info)}")
    case_values = dict(case_values or {})
    values, sources = {}, {}
    for name, meta in parameter_info.items():
        if name in overrides:
            values[name], sources[name] = overrides[name], "user (--set)"
        elif name in case_values:
            v = case_values[name]
            values[name], sources[name] = (v if isinstance(v, tuple) else (v, case_source))
        elif name == "mass" and metadata and metadata.get("mass") is not None:
            values[name], sources[name] = metadata["mass"], "trial metadata"
        elif meta["default"] is not None:
            values[name], sources[name] = meta["default"], meta["source"]
        else:
            raise ParameterError(
                f"model {model} needs the skater's mass: add \"mass\": <kg> to the trial's JSON "
                "sidecar or pass --set mass=<kg>"
                if name == "mass" else f"model {model} needs parameter {name!r}: pass --set {name}=VALUE")
    params = cls(**values)
    info = {name: {"value": getattr(params, name), "unit": parameter_info[name]["unit"], "source": sources[name]}
            for name in parameter_info}
    return params, info
