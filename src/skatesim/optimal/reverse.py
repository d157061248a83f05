"""The reverse problem of issue 7: the least average power that holds a target speed.

:func:`run_optimize` maximises the steady mean forward speed at a given
aerobic power ``power_avg``. Here the roles swap: find the least
``power_avg`` at which some technique keeps every limit and reaches
``speed >= target``. It is the inverse of the forward problem: its optimum
is feasible for :func:`run_optimize` at exactly that power.

``power_avg`` bounds three measures (:class:`~.problem.OptimalLimits`):
the positive mechanical power of both legs plus any positive touchdown work
(``power_positive`` of :func:`nlp_casadi.build_nlp`), eq. 28 of the active
leg, and eq. 28 of eq. 29 (the average of ``F_T dv/dt``). The first is the
aerobic cost, but at the forward optimum the eq. 29 measure binds too; with
``power_positive`` alone as the objective the minimiser trades it away
(coarse settings, target = the 300 W optimum's speed: 299.1 W of positive
power but 376 W by eq. 29, a technique the forward problem rejects at
299.1 W). So the power is an extra decision variable ``P`` bounding
all three, the epigraph form of minimising their maximum: the forward graph
with its power parameter replaced by ``P``, one more row
``speed - target >= 0``, and the objective ``P / 100 W + regularization``.

:func:`run_min_power` computes and returns an :class:`~.result.OptimalResult`
(``kind = "min_power"``); :func:`write_min_power` writes it. The text summary
is :func:`skatesim.report.optimal.format_min_power`.
"""

from __future__ import annotations

import json
import math
import os
import time as _time
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..errors import ParameterError, SkatesimError
from ..parameters import positive_number
from .nlp_casadi import _bounds, _ipopt_options, _key, _require, _solver, _SOLVERS
from .problem import OptimalProblem, OptimalSettings, default_limits
from .result import OptimalResult
from .run import (LIMIT_SOURCES, _diagnostics, _json_default, _params_and_initial, _trial_name, active_constraints,
                  check_constraints, resimulate, switch_work_per_switch, technique_metrics)
from .transcription import Layout, _violation, evaluate, initial_vector, layout_for

try:  # optional dependency, as in nlp_casadi
    import casadi as ca
except ImportError:  # pragma: no cover - exercised only without casadi
    ca = None

__all__ = ["POWER_PLACEHOLDER", "min_power_solver", "min_power", "run_min_power", "write_min_power",
           "drag_limited_power"]

#: power_avg (W) of the limits handed to the reverse problem. OptimalLimits needs
#: a positive number, but the NLP replaces the power limit by its own variable,
#: so the value never enters the solve (it is far above any feasible power,
#: should anyone evaluate the limits with it).
POWER_PLACEHOLDER = 1.0e4

#: Scale of the power variable, W (the forward problem's CSCALE["power"]).
_POWER_SCALE = 100.0

#: IPOPT statuses after which there is no technique to report.
_INFEASIBLE = ("Infeasible_Problem_Detected", "Restoration_Failed", "Local_Infeasibility")


def min_power_solver(problem, layout: Layout):
    """IPOPT solver of ``min P / 100 W + regularization`` s.t. every limit at power ``P`` and ``speed >= target``.

    Decision vector ``[z; P / 100 W]`` (``z`` scaled as in the forward
    problem); the forward problem's power parameter is replaced by ``P`` in
    its constraints. Built once per problem structure (the key of
    :func:`nlp_casadi._solver`, prefixed by ``"reverse"``) and kept in
    ``nlp_casadi._SOLVERS``; the target speed is the NLP parameter, so one
    solver serves every target.

    Parameters
    ----------
    problem : OptimalProblem
    layout : Layout

    Returns
    -------
    solver : casadi.Function
        NLP parameter ``target`` (m/s); constraints are the forward
        problem's ``g`` followed by ``speed - target`` (m/s, >= 0).
    nlp : dict
        :func:`nlp_casadi.build_nlp`'s graph.
    build_seconds : float
        Time spent building this solver, s.
    """
    _require()
    key = ("reverse",) + _key(problem, layout)
    if key not in _SOLVERS:
        t0 = _time.perf_counter()
        nlp = _solver(problem, layout)[1]
        target = ca.SX.sym("target_speed")
        q = ca.SX.sym("power_scaled")
        g = ca.vertcat(ca.substitute(nlp["g"], nlp["p"], _POWER_SCALE * q), nlp["speed"] - target)
        f = q + nlp["regularization"]
        solver = ca.nlpsol("min_power", "ipopt", {"x": ca.vertcat(nlp["z"], q), "p": target, "f": f, "g": g},
                           _ipopt_options(problem.settings))
        _SOLVERS[key] = (solver, nlp, _time.perf_counter() - t0)
    return _SOLVERS[key]


def _needed_power(detail) -> float:
    """The least power_avg (W) a technique satisfies: the largest of the measures it bounds."""
    return float(max(detail["power_positive"], detail["power_active"], detail["power_eq29_avg"]))


def _with_power(problem, power):
    return replace(problem, limits=replace(problem.limits, power_avg=float(power)))


def min_power(problem, layout: Layout, z0, target_speed: float, *, feasibility_tol: float = 1e-6) -> dict:
    """Least average power at which the model holds ``target_speed``, by one IPOPT solve.

    Every limit of ``problem`` applies; its ``power_avg`` is ignored (the
    power is the unknown).

    Parameters
    ----------
    problem : OptimalProblem
    layout : Layout
    z0 : ndarray
        Scaled start vector (:func:`transcription.initial_vector` or a
        forward optimum's ``z``); clipped to the variable bounds. The power
        variable starts at the power ``z0`` needs, so the start keeps the
        power rows.
    target_speed : float
        Mean forward speed to hold, m/s.
    feasibility_tol : float
        Largest scaled violation (recomputed by the NumPy transcription) for
        the result to count as a technique.

    Returns
    -------
    dict
        ``power`` (W: the least ``power_avg`` the technique satisfies, the
        largest of the measures it bounds), ``power_positive`` (W, positive
        mechanical power), ``power_eq29`` (W), ``speed`` (m/s), ``pattern``
        (FourierPattern), ``velocity`` (body velocity after the switch to
        the left skate, m/s, shape (2,)), ``z`` (scaled, without the power),
        ``evaluation`` (:class:`~transcription.Evaluation` with
        ``power_avg = power``), ``problem`` (that problem), ``status``,
        ``converged``, ``iterations``, ``seconds`` (s, solve and
        recomputation) and ``build_seconds`` (s, the time it took to build
        the solver, reported again when it comes from the cache).

    Raises
    ------
    SkatesimError
        If IPOPT ends infeasible or returns a point that breaks a limit or
        falls short of the target (e.g. a target above what the limits allow
        at any power).
    """
    _require()
    t0 = _time.perf_counter()
    solver, _, t_build = min_power_solver(problem, layout)
    lo, hi = _bounds(problem, layout, None)
    z0 = np.clip(np.asarray(z0, float), lo, hi)
    q0 = _needed_power(evaluate(problem, z0, layout).detail) / _POWER_SCALE
    # q >= 0: a power is never negative; no upper bound (the other limits cap it).
    lbx, ubx = np.append(lo, 0.0), np.append(hi, np.inf)
    n_eq = 2 * layout.K
    n_g = solver.size_out("g")[0]
    lbg = np.zeros(n_g)
    ubg = np.concatenate([np.zeros(n_eq), np.full(n_g - n_eq, np.inf)])
    sol = solver(x0=np.append(z0, q0 if np.isfinite(q0) else 3.0), lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg,
                 p=float(target_speed))
    st = solver.stats()
    status = st.get("return_status", "?")
    z = np.asarray(sol["x"]).ravel()[:-1]
    # Recomputed by the NumPy transcription, independently of the CasADi graph: first the
    # power the technique needs, then every limit at that power.
    d0 = evaluate(problem, z, layout).detail
    power = _needed_power(d0)
    prob_p = replace(problem, limits=replace(problem.limits, power_avg=power)) if power > 0 else problem
    ev = evaluate(prob_p, z, layout)
    viol = _violation(ev)
    if status in _INFEASIBLE or not (viol <= feasibility_tol and ev.speed >= float(target_speed) - 1e-6
                                     and math.isfinite(power) and power > 0):
        raise SkatesimError(
            f"no technique holds {float(target_speed):.4g} m/s within the limits (IPOPT: {status}; its last "
            f"point reaches {ev.speed:.4g} m/s with a largest scaled violation of {viol:.2g}): the target is "
            "above what the leg reach, force-velocity and balance limits allow at any power, or too far "
            "from the start")
    pattern, V = layout.unpack(z)
    return {"power": power, "power_positive": float(d0["power_positive"]),
            "power_eq29": float(d0["power_eq29_avg"]), "speed": float(ev.speed), "pattern": pattern,
            "velocity": V[0].copy(), "z": z, "evaluation": ev, "problem": prob_p, "status": status,
            "converged": status in ("Solve_Succeeded", "Solved_To_Acceptable_Level"),
            "iterations": int(st.get("iter_count", -1)), "seconds": _time.perf_counter() - t0,
            "build_seconds": t_build}


def drag_limited_power(params, speed: float) -> float:
    """Power that air drag and ice friction take at a steady ``speed`` (m/s): ``k1 v^3 + mu m g v``, W.

    A reference for the least aerobic power at that mean speed, not a strict
    bound: the ice friction acts only over the skates' gliding distance
    (see :func:`skatesim.optimal.run.drag_limited_speed`).
    """
    v = float(speed)
    return float(params.k1 * v**3 + params.mu * params.mass * params.g * v)


def _check_target(target_speed) -> float:
    return positive_number("target_speed", target_speed, "m/s", kind="the")


def run_min_power(trial_or_params, *, target_speed: float, model: str = "three-mass-2d",
                  settings: OptimalSettings | None = None, overrides=None, height=None,
                  limits: dict | None = None, initial_speed: float = 8.6) -> OptimalResult:
    """Find the technique that holds ``target_speed`` with the least average (aerobic) power.

    Parameters
    ----------
    trial_or_params : Trial or ThreeMassParams
        As for :func:`run_optimize`: the initial guess and the skater.
    target_speed : float
        Steady mean forward speed to hold, m/s.
    model : str
        As for :func:`run_optimize` (``"three-mass-2d"``; the reverse problem
        is tested on it only).
    settings : OptimalSettings, optional
        ``solver`` is ignored (the reverse problem needs IPOPT), as is
        ``near_optimal``.
    overrides : dict, optional
        Model parameters (``mass``, ``alpha``, ``k1``, ``mu``).
    height : float, optional
        Skater height, m (default 1.80 m).
    limits : dict, optional
        Overrides of :func:`default_limits` except ``power_avg``, which is
        the unknown here.
    initial_speed : float
        Speed of the virtual skater's initial pattern, m/s (ThreeMassParams only).

    Returns
    -------
    OptimalResult
        ``kind = "min_power"``; ``.summary`` (JSON-safe: ``target_speed``,
        ``speed_optimal``, ``speed_resimulated`` (m/s), ``power_min`` and
        ``power_drag_limit`` (W), ``violations`` (re-simulated, units in the
        keys), ``technique``, ``active_constraints``, ``solver``, ``limits``
        with ``power_avg`` = ``power_min``, ...), ``.table`` (the re-simulated
        technique's results, with units) and ``.solution`` (:func:`min_power`'s
        dict). Nothing is written: see :func:`write_min_power`.

    Raises
    ------
    ParameterError
        For a target speed that is not a positive finite number.
    SkatesimError
        If no technique holds the target within the limits, or without CasADi.
    """
    target = _check_target(target_speed)
    if limits and "power_avg" in limits:
        raise ParameterError("power_avg is what run_min_power finds; do not pass it among the limits")
    _require()
    settings = settings or OptimalSettings()
    t0 = _time.perf_counter()
    params, pat, v0, speed0, source = _params_and_initial(trial_or_params, model, overrides, settings,
                                                          initial_speed)
    lim = default_limits(params, POWER_PLACEHOLDER, height=height, **(limits or {}))
    prob = OptimalProblem(params=params, limits=lim, initial=pat, initial_velocity=v0, settings=settings)
    layout = layout_for(prob)
    sol = min_power(prob, layout, initial_vector(prob, layout), target)
    power = sol["power"]
    res, speed_resim = resimulate(sol["pattern"], sol["velocity"], params, settings)
    df = res.to_pandas()
    # A hair above the found power: check_constraints compares its own quadrature of the same
    # power with it, and an exact tie must not read as a violation.
    lim_check = replace(lim, power_avg=power * (1 + 1e-6))
    viol = check_constraints(df, sol["pattern"], lim_check, params, switch_work=switch_work_per_switch(res))
    grid = replace(settings, resim_substeps=1)
    res_g, _ = resimulate(sol["pattern"], sol["velocity"], params, grid)
    viol_grid = check_constraints(res_g.to_pandas(), sol["pattern"], lim_check, params,
                                  switch_work=switch_work_per_switch(res_g))
    d = sol["evaluation"].detail
    described = lim.describe()
    described["power_avg"] = {"value": power, "unit": "W", "note": "the least power found for the target"}
    summary = {
        "model": model, "trial": _trial_name(trial_or_params), "initial_source": source,
        "params": {k: getattr(params, k) for k in ("mass", "alpha", "k1", "mu", "g")},
        "limits": described,
        "limit_sources": {**LIMIT_SOURCES, "power_avg": "result (least power for the target speed)"},
        "settings": {k: (list(v) if isinstance(v, tuple) else v) for k, v in settings.__dict__.items()},
        "target_speed": target, "speed_initial": speed0,
        "speed_optimal": sol["speed"], "speed_resimulated": speed_resim,
        "speed_resimulated_rel_error": abs(speed_resim - sol["speed"]) / sol["speed"],
        "power_min": power, "power_positive": sol["power_positive"],
        "power_drag_limit": drag_limited_power(params, target),
        "power_min_over_drag_limit": power / drag_limited_power(params, target),
        "power_avg_net": float(d["power_total"]), "power_avg_active_leg": float(d["power_active"]),
        "power_avg_eq29": sol["power_eq29"], "switch_work_per_stroke": float(d["switch_dT"]),
        # power_avg is active by construction (its limit is the power found).
        "active_constraints": active_constraints(sol["evaluation"]),
        "stroke_time": sol["pattern"].period / 2, "period": sol["pattern"].period,
        "violations": viol, "violations_on_optimiser_grid": viol_grid,
        "defect_max": float(d["defect_max"]),
        "solver": {"method": "multiple shooting, CasADi/IPOPT, exact derivatives; min power_avg s.t. every "
                             "limit and speed >= target",
                   "status": sol["status"], "success": sol["converged"], "iterations": sol["iterations"],
                   "seconds": sol["seconds"], "build_seconds": sol["build_seconds"],
                   "n_variables": layout.size + 1},
        "technique": technique_metrics(sol["pattern"]),
        "pattern_optimal": sol["pattern"].to_dict(), "pattern_initial": pat.to_dict(),
        "velocity_optimal": sol["velocity"].tolist(),
        "seconds_total": _time.perf_counter() - t0,
    }
    return OptimalResult(t=res.t, energy=dict(res.energy), diagnostics=_diagnostics(summary, res),
                         success=bool(sol["converged"]), message=str(sol["status"]), kind="min_power",
                         summary=summary, solution=sol, resimulated=res)


def write_min_power(result: OptimalResult, out_dir: str | os.PathLike) -> list[Path]:
    """Write ``results.csv`` and ``summary.json`` of :func:`run_min_power` atomically.

    Both files appear in ``out_dir`` together, or (on error) neither does;
    other files already there are kept.

    Returns
    -------
    list of Path
        The written files, in the order above.
    """
    from ..io.atomic import atomic_output_dir

    out_dir = Path(out_dir)
    names = ["results.csv", "summary.json"]
    with atomic_output_dir(out_dir) as d:
        result.table.to_csv(d / names[0], index=False)
        (d / names[1]).write_text(json.dumps(result.summary, indent=2, default=_json_default))
    return [out_dir / n for n in names]
