"""skatesim: mechanics of skating locomotion from recorded trials.

Data flow: file -> :class:`Trial` -> model inputs -> simulate -> result ->
metrics -> report. The public API is listed in ``__all__``; heavier parts
(models, report) are imported on first use, and importing the package has
no side effects.

Examples
--------
>>> import skatesim
>>> sorted(skatesim.MODELS)[:2]
['point-mass-grf', 'ski-leg-forward']
>>> trial = skatesim.example("speed-skating-straight")                 # doctest: +SKIP
>>> analysis = skatesim.analyze(trial, model="three-mass-2d")          # doctest: +SKIP
>>> analysis.metrics                                                   # doctest: +SKIP
>>> skatesim.write_analysis(analysis, "out")                           # doctest: +SKIP
"""

from importlib import import_module

__version__ = "0.1.0"

_EXPORTS = {
    "Trial": "skatesim.trial",
    "read_trial": "skatesim.io.native",
    "write_trial": "skatesim.io.native",
    "example": "skatesim.virtual.examples",
    "example_path": "skatesim.virtual.examples",
    "EXAMPLES": "skatesim.virtual.examples",
    "analyze": "skatesim.analysis",
    "write_analysis": "skatesim.analysis",
    "format_summary": "skatesim.analysis",
    "Analysis": "skatesim.results",
    "MODELS": "skatesim.models",
    "get_model": "skatesim.models",
    "register": "skatesim.models",
    "Model": "skatesim.models.base",
    "ModelResult": "skatesim.models.base",
    "Comparison": "skatesim.models.base",
    "ThreeMassParams": "skatesim.models.three_mass_2d",
    "TwoMassParams": "skatesim.models.two_mass_3d",
    "param": "skatesim.parameters",
    "REFERENCES": "skatesim.references",
    "SkatesimError": "skatesim.errors",
    "TrialFormatError": "skatesim.errors",
    "MissingSignalError": "skatesim.errors",
    "TrialTooShortError": "skatesim.errors",
    "UnitsError": "skatesim.errors",
    "ParameterError": "skatesim.errors",
    "ModelContractError": "skatesim.errors",
    "SkatesimWarning": "skatesim.errors",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'skatesim' has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
