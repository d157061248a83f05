"""Cross-country ski-skating: the leg models of Bruzzo et al. 2013 and Bruzzo et al. (Sports Engineering).

* :mod:`skatesim.ski.inverse` - model ``ski-leg-inverse`` (Bruzzo et al.,
  Sports Engineering): the force the leg exerts on the ski from the
  prescribed segment angles of a trial;
* :mod:`skatesim.ski.forward` - model ``ski-leg-forward`` (Bruzzo et al.
  2013): the skier's centre of mass over many strides from one prescribed
  stride of a trial;
* :mod:`skatesim.ski.cases` - the two papers' cases (``CASES``) and the
  bundled example trials made from them;
* :mod:`skatesim.ski.fitting` - the free-w Fourier pre-processing of both
  models; :mod:`skatesim.ski.trials` - reading a trial;
  :mod:`skatesim.ski.summary` - the models' part of the summary;
* helpers: ``anthropometry`` (de Leva segment inertias), ``agreement``
  (Pearson r, residuals, Bland-Altman), ``features``, ``forces``, ``joints``,
  ``timefunctions``.

Run them as any model: ``skatesim.analyze(trial, model="ski-leg-inverse")``;
text and report: :mod:`skatesim.report.ski`. Importing this package imports nothing heavy; the
submodules are loaded on first attribute access.
"""

from __future__ import annotations

import importlib

__all__ = ["CASES"]

_LAZY = {"CASES": "cases"}


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
