"""The model registry: one place that knows every model.

``MODELS`` maps a name to the model object (loaded on first use, so importing
skatesim stays cheap); :func:`get_model` takes a name or a model object of
your own, which it checks against :class:`skatesim.models.base.Model`.

Adding a model: write one module with a class that follows
:class:`~skatesim.models.base.Model` and an instance ``MODEL``, and add one
line to ``_BUILTIN`` below (or call :func:`register` from your own code).
``tests/test_model_contract.py`` then checks that it is complete.

Examples
--------
>>> from skatesim.models import MODELS
>>> list(MODELS)
['three-mass-2d', 'two-mass-3d', 'point-mass-grf', 'ski-leg-inverse', 'ski-leg-forward']
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping

from ..errors import ModelContractError, ParameterError

__all__ = ["MODELS", "get_model", "register", "Registry"]

#: The built-in models: name -> "module:attribute" of the model object.
_BUILTIN = {
    "three-mass-2d": "skatesim.models.three_mass_2d:MODEL",
    "two-mass-3d": "skatesim.models.two_mass_3d:MODEL",
    "point-mass-grf": "skatesim.models.point_mass_grf:MODEL",
    "ski-leg-inverse": "skatesim.ski.inverse:MODEL",
    "ski-leg-forward": "skatesim.ski.forward:MODEL",
}


class Registry(Mapping):
    """Name -> model object, loading built-in models lazily; :meth:`register` adds your own."""

    def __init__(self, paths: dict):
        self._paths = dict(paths)
        self._loaded = {}

    def __getitem__(self, name: str):
        if name not in self._loaded:
            if name not in self._paths:
                raise KeyError(name)
            module, attr = self._paths[name].split(":")
            self._loaded[name] = getattr(importlib.import_module(module), attr)
        return self._loaded[name]

    def __iter__(self):
        return iter(self._paths)

    def __len__(self) -> int:
        return len(self._paths)

    def __repr__(self) -> str:
        return f"<skatesim model registry: {', '.join(self._paths)}>"

    def register(self, model, *, replace: bool = False):
        """Add a model object under ``model.name`` (checked against the contract)."""
        _check(model)
        if model.name in self._paths and not replace:
            raise ParameterError(f"a model named {model.name!r} is registered already; pass replace=True")
        self._paths[model.name] = None
        self._loaded[model.name] = model
        return model


#: Every registered model.
MODELS = Registry(_BUILTIN)


def register(model, *, replace: bool = False):
    """Register ``model`` in :data:`MODELS` (see :meth:`Registry.register`)."""
    return MODELS.register(model, replace=replace)


def _check(model) -> None:
    from .base import check_model
    problems = check_model(model)
    if problems:
        raise ModelContractError(f"{type(model).__name__} is not a skatesim model: " + "; ".join(problems)
                                 + " (see skatesim.models.base.Model)")


def get_model(name_or_model):
    """The model object for a registered name, or ``name_or_model`` itself once checked.

    Raises
    ------
    ParameterError
        Unknown name (lists the registered ones).
    ModelContractError
        An object that misses part of the :class:`~skatesim.models.base.Model` contract.
    """
    if isinstance(name_or_model, str):
        try:
            return MODELS[name_or_model]
        except KeyError:
            raise ParameterError(f"unknown model {name_or_model!r}; available: {', '.join(MODELS)}") from None
    _check(name_or_model)
    return name_or_model
