"""Optimal coordination of the ``three-mass-2d`` skater (issue 7; Schwab, Fintelman & den Braver,
appendix 8.6) and of the ``two-mass-3d`` one (van der Kruk et al.).

``run_optimize(trial_or_params, power_avg=..., sweep=...)`` finds the
symmetric periodic technique of maximal steady-state mean speed under the
physiological limits and re-simulates it with the model's own ``simulate``;
``run_min_power(trial_or_params, target_speed=...)`` solves the reverse
problem (least average power for a target speed). Both return an
:class:`OptimalResult` (a :class:`~skatesim.models.base.ModelResult`) and
write nothing; ``write_optimize`` / ``write_min_power`` write one into a
folder atomically, and :mod:`skatesim.report.optimal` formats it
(``format_optimize`` / ``format_min_power`` are importable here too). The
NLP is solved by CasADi/IPOPT with exact derivatives (:mod:`.nlp_casadi`,
optional dependency ``casadi``) or by the SciPy SLSQP fallback. See
``docs/optimal.md``.
"""

from .problem import FourierPattern, OptimalLimits, OptimalProblem, OptimalSettings, default_limits
from .result import OptimalResult
from .run import (check_constraints, drag_limited_speed, parse_sweep, power_sweep, resimulate, run_optimize,
                  technique_metrics, write_optimize)
from .reverse import min_power, run_min_power, write_min_power
from .solvers import solve
from .transcription import evaluate

__all__ = ["FourierPattern", "OptimalLimits", "OptimalProblem", "OptimalSettings", "default_limits",
           "OptimalResult", "check_constraints", "parse_sweep", "technique_metrics", "power_sweep", "resimulate",
           "run_optimize", "write_optimize", "evaluate", "solve", "format_optimize", "drag_limited_speed",
           "run_min_power", "write_min_power", "min_power", "format_min_power"]


# The text summaries live in skatesim.report.optimal; these forward to it (imported on first use,
# so importing skatesim.optimal loads no plotting code).
def format_optimize(result, name=None) -> str:
    """:func:`skatesim.report.optimal.format_optimize` (kept here for compatibility)."""
    from ..report.optimal import format_optimize as _format
    return _format(result, name)


def format_min_power(result) -> str:
    """:func:`skatesim.report.optimal.format_min_power` (kept here for compatibility)."""
    from ..report.optimal import format_min_power as _format
    return _format(result)
