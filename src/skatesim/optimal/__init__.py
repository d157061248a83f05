"""Optimal coordination of the ``three-mass-2d`` skater (issue 7, seed 000 appendix 8.6).

``run_optimize(trial_or_params, power_avg=..., sweep=..., out_dir=...)`` finds
the symmetric periodic technique of maximal steady-state mean speed under
the physiological limits, re-simulates it with ``three_mass_2d.simulate``
and writes results with ``write_optimize``; ``run_min_power`` solves the
reverse problem (least average power for a target speed). The NLP is solved by CasADi/IPOPT
with exact derivatives (:mod:`.nlp_casadi`, optional dependency ``casadi``) or
by the SciPy SLSQP fallback. See ``docs/optimal.md``.
"""

from .problem import FourierPattern, OptimalLimits, OptimalProblem, OptimalSettings, default_limits
from .run import (check_constraints, drag_limited_speed, format_optimize, parse_sweep, power_sweep, resimulate,
                  run_optimize, technique_metrics, write_optimize)
from .reverse import format_min_power, min_power, run_min_power
from .transcription import evaluate, solve

__all__ = ["FourierPattern", "OptimalLimits", "OptimalProblem", "OptimalSettings", "default_limits",
           "check_constraints", "parse_sweep", "technique_metrics", "power_sweep", "resimulate", "run_optimize",
           "write_optimize", "evaluate", "solve", "format_optimize", "drag_limited_speed",
           "run_min_power", "min_power", "format_min_power"]
