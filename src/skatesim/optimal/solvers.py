"""The solve of the optimal-coordination NLP: IPOPT (default) or the SciPy SLSQP fallback.

:func:`solve` sits above both backends: :mod:`.transcription` (the NumPy
NLP and SLSQP) and :mod:`.nlp_casadi` (the CasADi graph and IPOPT, which
builds on the transcription), so neither imports the other's caller.
"""

from __future__ import annotations

import time as _time

import numpy as np

from ..errors import SkatesimError
from .nlp_casadi import solve_ipopt
from .problem import OptimalProblem
from .transcription import SolveResult, _slsqp, _violation, initial_vector, layout_for

__all__ = ["solve"]


def solve(problem: OptimalProblem, *, z0: np.ndarray | None = None, fixed_period: float | None = None,
          feasibility_tol: float = 1e-4) -> SolveResult:
    """Solve the NLP from the problem's initial guess (plus seeded random restarts).

    With ``settings.solver == 'ipopt'`` (default) this is
    :func:`skatesim.optimal.nlp_casadi.solve_ipopt` (exact derivatives,
    feasibility tolerance at most 1e-6); with ``'slsqp'`` the SciPy fallback.

    Parameters
    ----------
    problem : OptimalProblem
    z0 : ndarray, optional
        Scaled start vector (warm start); default from ``problem.initial``.
    fixed_period : float, optional
        Fix the stroke-pair period T (s): used for the spread of
        near-optimal techniques.
    feasibility_tol : float
        Largest scaled constraint violation for a start to count as feasible.

    Returns
    -------
    SolveResult
        The fastest feasible solution among the starts.

    Raises
    ------
    SkatesimError
        If no start reaches a feasible point.
    """
    s = problem.settings
    layout = layout_for(problem)
    t_start = _time.perf_counter()
    if z0 is None:
        z0 = initial_vector(problem, layout)
    starts = [("initial", z0)]
    rng = np.random.default_rng(s.seed)
    for i in range(s.n_random_starts):
        dz = s.perturbation * rng.standard_normal(z0.size)
        dz[layout.ip:] *= 0.2   # period and velocities: smaller kicks
        starts.append((f"random {i + 1} (seed {s.seed})", z0 + dz))
    if s.solver == "ipopt":
        return solve_ipopt(problem, layout, starts, fixed_period=fixed_period,
                           feasibility_tol=min(feasibility_tol, 1e-6))
    best, rows = None, []
    for name, zs in starts:
        t0 = _time.perf_counter()
        try:
            sol, ev = _slsqp(problem, layout, zs, fixed_period, feasibility_tol)
        except (ValueError, FloatingPointError, ZeroDivisionError) as exc:
            rows.append({"start": name, "speed": float("nan"), "feasible": False, "iterations": 0,
                         "message": f"failed: {exc}", "seconds": _time.perf_counter() - t0})
            continue
        viol = _violation(ev)
        feasible = bool(viol <= feasibility_tol and np.isfinite(ev.speed))
        rows.append({"start": name, "speed": float(ev.speed), "feasible": feasible,
                     "iterations": int(sol.nit), "message": str(sol.message),
                     "violation_scaled": viol, "seconds": _time.perf_counter() - t0})
        if feasible and (best is None or ev.speed > best[1].speed + 1e-12):
            best = (sol, ev)
    if best is None:
        raise SkatesimError(
            "the optimiser found no technique satisfying all limits from any start "
            f"({'; '.join(r['start'] + ': ' + r['message'] for r in rows)}); relax the limits "
            "(power_avg, leg_max, force-velocity) or start from another trial")
    sol, ev = best
    pattern, V = layout.unpack(sol.x)
    return SolveResult(pattern=pattern, velocity=V[0].copy(), speed=float(ev.speed), evaluation=ev,
                       success=bool(sol.success), message=str(sol.message), starts=rows,
                       seconds=_time.perf_counter() - t_start, z=sol.x.copy())
