"""Time integration of a constrained system, and the Baumgarte rule.

Two integrators share one post-processing step:

* ``method="RK4"``: classical fixed-step fourth-order Runge-Kutta, with
  optional projection onto the constraint manifold after each step;
* any :func:`scipy.integrate.solve_ivp` method (``"RK45"``, ``"DOP853"``,
  and the stiff-capable ``"Radau"``, ``"BDF"``, ``"LSODA"``).

Initial conditions are made consistent first (``C(q0, t0) = 0``,
``C_q q0' + C_t = 0``, :meth:`System.consistent_initial_conditions`). At
every output time the accelerations, multipliers, reactions and the
position, velocity and acceleration residuals are evaluated and returned in
a :class:`~skatesim.mechanics.result.MechanicsResult`.

Baumgarte rule
--------------
With the gains the constraint violation obeys ``C'' + 2 α C' + β² C = 0``,
a damped oscillator with natural frequency ``β`` and damping ratio
``α / β``; critical damping ``α = β`` is common practice, and Flores et al.
(2009, cited by Bruzzo et al. (Sports Eng.)) study the choice. The default rule is
**critical damping, with a rate tied to the step and capped**::

    α = β = min(c / h, β_max),    c = BAUMGARTE_C = 0.1,   β_max = BAUMGARTE_BETA_MAX = 20 1/s

where ``h`` is the RK4 step (for ``solve_ivp``: ``h`` if given, else the
output spacing). Why:

* ``α = β`` (damping ratio 1) returns the violation to zero fastest without
  overshoot (double root ``s = -β``).
* ``h β <= c = 0.1``: the correction removes about 10 % of the violation per
  step. The violation is created per step by the integrator, so the
  correction must act within a few steps; but ``h β`` must stay far below
  RK4's real-axis stability limit (2.785) and small enough that the
  stabilising terms, evaluated at the Runge-Kutta stages (which lie off the
  constraint manifold), do not inject more error than they remove. In a
  scan over ``h`` = 0.5-20 ms (``docs/mechanics.md``) the drift grew again
  for ``h β`` above about 0.1-0.2.
* ``β <= 20 1/s``: for small steps the best gain stopped growing with
  ``1/h`` and settled at a few times the fastest angular frequency of the
  motion (about 5 ``ω``: 50 1/s for a 0.1 m pendulum, 10-20 1/s for 0.4-1 m
  pendulums, 5 1/s for 2-3 m), as the damped-oscillator picture suggests:
  the stabilisation should be faster than the motion, not stiffer than
  needed. 20 1/s suits limb and skating motions (strides of 0.5-2 s);
  raise ``beta_max`` for faster dynamics.

In the scan (table in ``docs/mechanics.md``) the rule reduced the position
drift 50-1000x (mostly 100-500x) relative to ``α = β = 0`` in every case, and the velocity
drift in all but the slowest system (3 m + 2 m pendulum, ``h`` = 1-5 ms:
2-2.5x larger velocity drift, whose best gain would be ~5 1/s). Override
with ``alpha=``, ``beta=`` (1/s), or ``baumgarte_c=`` / ``baumgarte_beta_max=``;
``alpha = beta = 0`` switches the stabilisation off.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from ..errors import ParameterError
from .reactions import joint_reactions
from .result import MechanicsResult
from .rotations import gimbal_margin

#: Baumgarte constant ``h beta`` of the default rule ``alpha = beta = min(c / h, beta_max)``.
BAUMGARTE_C = 0.1

#: Cap of the default Baumgarte gains, 1/s.
BAUMGARTE_BETA_MAX = 20.0

_IVP_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")


def baumgarte_gains(h: float, c: float = BAUMGARTE_C,
                    beta_max: float = BAUMGARTE_BETA_MAX) -> tuple[float, float]:
    """Baumgarte gains from the step size: ``alpha = beta = min(c / h, beta_max)``.

    Parameters
    ----------
    h : float
        Integration (or reference) step, s (> 0).
    c : float, default :data:`BAUMGARTE_C`
        Dimensionless bound on ``h beta`` (>= 0; keep well below 2.785, the
        RK4 stability limit).
    beta_max : float, default :data:`BAUMGARTE_BETA_MAX`
        Cap, 1/s (about 5x the fastest angular frequency of the motion).

    Returns
    -------
    alpha, beta : float
        1/s.

    Examples
    --------
    >>> baumgarte_gains(0.01)
    (10.0, 10.0)
    >>> baumgarte_gains(0.001)
    (20.0, 20.0)
    """
    h = float(h)
    c = float(c)
    beta_max = float(beta_max)
    if not (np.isfinite(h) and h > 0):
        raise ParameterError(f"the step h must be > 0 s, got {h!r}")
    if not (np.isfinite(c) and c >= 0):
        raise ParameterError(f"the Baumgarte constant c must be >= 0, got {c!r}")
    if not (beta_max >= 0):
        raise ParameterError(f"the Baumgarte cap beta_max must be >= 0 (1/s), got {beta_max!r}")
    beta = min(c / h, beta_max)
    return beta, beta


def _gains(alpha, beta, h, c, beta_max):
    if alpha is None and beta is None:
        return baumgarte_gains(h, c, beta_max)
    if alpha is None or beta is None:
        raise ParameterError("give both alpha and beta (1/s), or neither to use the step rule")
    alpha, beta = float(alpha), float(beta)
    if not (np.isfinite(alpha) and np.isfinite(beta) and alpha >= 0 and beta >= 0):
        raise ParameterError(f"Baumgarte gains must be finite and >= 0 (1/s), got alpha={alpha}, beta={beta}")
    return alpha, beta


def _rk4(system, t0, t1, y0, h, alpha, beta, project, output_every):
    n_steps = max(1, int(np.ceil((t1 - t0) / h - 1e-9)))
    h = (t1 - t0) / n_steps
    n = system.n
    out_idx = list(range(0, n_steps + 1, output_every))
    if out_idx[-1] != n_steps:
        out_idx.append(n_steps)
    ts, ys = [t0], [y0.copy()]
    y = y0.copy()
    f = system.rhs
    for k in range(1, n_steps + 1):
        t = t0 + (k - 1) * h
        k1 = f(t, y, alpha, beta)
        k2 = f(t + h / 2, y + h / 2 * k1, alpha, beta)
        k3 = f(t + h / 2, y + h / 2 * k2, alpha, beta)
        k4 = f(t + h, y + h * k3, alpha, beta)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t_new = t0 + k * h
        if project:
            q, qd = system.project(t_new, y[:n], y[n:])
            y = np.concatenate([q, qd])
        if not np.all(np.isfinite(y)):
            return np.array(ts), np.array(ys), False, f"non-finite state at t = {t_new:g} s", 4 * k
        if k in out_idx[1:]:
            ts.append(t_new)
            ys.append(y.copy())
    return np.array(ts), np.array(ys), True, f"RK4: {n_steps} steps of {h:g} s", 4 * n_steps


def simulate(system, t_span, q0, qd0=None, *, method="RK4", h=None, t_eval=None,
             alpha=None, beta=None, baumgarte_c=BAUMGARTE_C,
             baumgarte_beta_max=BAUMGARTE_BETA_MAX, consistent=True,
             keep=(), keep_velocity=(), project=False, output_every=1,
             rtol=1e-9, atol=1e-12, max_step=np.inf) -> MechanicsResult:
    """Integrate a constrained system and evaluate multipliers, reactions and residuals.

    Parameters
    ----------
    system : System
    t_span : (float, float)
        Start and end time, s.
    q0 : array_like, shape (n,), or mapping
        Initial coordinates (a guess if ``consistent``; see :meth:`System.pack`).
    qd0 : array_like, shape (n,), or mapping, optional
        Initial velocities (default zeros).
    method : str, default "RK4"
        ``"RK4"`` (fixed step ``h``) or a :func:`scipy.integrate.solve_ivp`
        method: ``"RK45"``, ``"RK23"``, ``"DOP853"``, ``"Radau"``, ``"BDF"``,
        ``"LSODA"``.
    h : float, optional
        RK4: the step, s (required; shortened so the span is a whole number
        of steps). solve_ivp: the output spacing and the reference step of
        the Baumgarte rule (default: span / 500, or the median spacing of
        ``t_eval``).
    t_eval : array_like, optional
        solve_ivp output times, s (overrides the grid from ``h``).
    alpha, beta : float, optional
        Baumgarte gains, 1/s; default from :func:`baumgarte_gains`.
    baumgarte_c, baumgarte_beta_max : float
        Constants of the default rule (:func:`baumgarte_gains`).
    consistent : bool, default True
        Correct ``q0``, ``qd0`` onto the constraint manifold first.
    keep, keep_velocity : sequence of str or int
        Coordinates to hold while correcting (see
        :meth:`System.consistent_initial_conditions`).
    project : bool, default False
        RK4 only: project the state onto the manifold after each step.
    output_every : int, default 1
        RK4 only: keep every k-th step (the last step is always kept).
    rtol, atol, max_step
        solve_ivp tolerances and maximum step.

    Returns
    -------
    MechanicsResult

    Raises
    ------
    ParameterError
        Bad arguments.
    ConstraintError
        Inconsistent or singular constraints.
    """
    t0, t1 = (float(v) for v in t_span)
    if not (np.isfinite(t0) and np.isfinite(t1) and t1 > t0):
        raise ParameterError(f"t_span must be (t0, t1) with t1 > t0 (s), got {t_span!r}")
    if method != "RK4" and method not in _IVP_METHODS:
        raise ParameterError(f"unknown method {method!r}; use 'RK4' or one of {', '.join(_IVP_METHODS)}")
    if int(output_every) != output_every or output_every < 1:
        raise ParameterError(f"output_every must be a positive integer, got {output_every!r}")
    output_every = int(output_every)

    if method == "RK4":
        if h is None:
            raise ParameterError("method='RK4' needs the step h (s), e.g. h=1e-3")
        h = float(h)
        if not (np.isfinite(h) and 0 < h <= t1 - t0):
            raise ParameterError(f"the step h must be in (0, t1 - t0] s, got {h!r}")
        h_ref = (t1 - t0) / max(1, int(np.ceil((t1 - t0) / h - 1e-9)))
    else:
        if t_eval is not None:
            t_eval = np.asarray(t_eval, dtype=float).reshape(-1)
            if t_eval.size < 2 or np.any(np.diff(t_eval) <= 0) or t_eval[0] < t0 or t_eval[-1] > t1:
                raise ParameterError("t_eval must be increasing, inside t_span, with at least 2 times")
            h_ref = float(np.median(np.diff(t_eval))) if h is None else float(h)
        else:
            h_ref = (t1 - t0) / 500 if h is None else float(h)
            n_out = max(1, int(round((t1 - t0) / h_ref)))
            t_eval = np.linspace(t0, t1, n_out + 1)
        if not (np.isfinite(h_ref) and h_ref > 0):
            raise ParameterError(f"the reference step h must be > 0 s, got {h!r}")
    rule = alpha is None and beta is None
    alpha, beta = _gains(alpha, beta, h_ref, baumgarte_c, baumgarte_beta_max)

    if consistent:
        q0, qd0 = system.consistent_initial_conditions(q0, qd0, t0, keep=keep, keep_velocity=keep_velocity)
    else:
        q0 = system.pack(q0)
        qd0 = np.zeros(system.n) if qd0 is None else system.pack(qd0)
    system.check_regular(t0, q0, qd0)
    y0 = np.concatenate([q0, qd0])

    if method == "RK4":
        ts, ys, success, message, nfev = _rk4(system, t0, t1, y0, h_ref, alpha, beta, project, output_every)
    else:
        sol = solve_ivp(lambda t, y: system.rhs(t, y, alpha, beta), (t0, t1), y0, method=method,
                        t_eval=t_eval, rtol=rtol, atol=atol, max_step=max_step)
        ts, ys = sol.t, sol.y.T
        success, message, nfev = bool(sol.success), str(sol.message), int(sol.nfev)

    result = evaluate(system, ts, ys[:, :system.n], ys[:, system.n:], alpha, beta)
    diag = dict(result.diagnostics)
    diag.update({"method": method, "h": h_ref, "alpha": alpha, "beta": beta,
                 "baumgarte": (f"rule: min({baumgarte_c:g} / h, {baumgarte_beta_max:g} 1/s)"
                               if rule else "given"),
                 "nfev": nfev, "projection": bool(project and method == "RK4")})
    return MechanicsResult(result.t, result.q, result.qd, result.qdd, result.lam, result.reactions,
                           result.residuals, result.coordinate_names, result.multiplier_names,
                           success, message, diag)


def evaluate(system, t, q, qd, alpha=0.0, beta=0.0) -> MechanicsResult:
    """Accelerations, multipliers, reactions and residuals along given states.

    Parameters
    ----------
    system : System
    t : array_like, shape (n_t,)
        Times, s.
    q, qd : array_like, shape (n_t, n)
    alpha, beta : float
        Baumgarte gains used to compute ``q''`` (1/s).

    Returns
    -------
    MechanicsResult
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    q = np.atleast_2d(np.asarray(q, dtype=float))
    qd = np.atleast_2d(np.asarray(qd, dtype=float))
    nt, n, m = t.size, system.n, system.m
    qdd = np.zeros((nt, n))
    lam = np.zeros((nt, m))
    res = {k: np.zeros((nt, m)) for k in ("position", "velocity", "acceleration")}
    Cq_all = np.zeros((nt, m, n))
    for i in range(nt):
        qdd[i], lam[i] = system.accelerations(t[i], q[i], qd[i], alpha, beta)
        C, Cq, Ct, Qd = system.constraint_terms(t[i], q[i], qd[i])
        Cq_all[i] = Cq
        res["position"][i] = C
        res["velocity"][i] = Cq @ qd[i] + Ct
        res["acceleration"][i] = Cq @ qdd[i] - Qd
    reactions = joint_reactions(system, t, q, lam, Cq_all)
    diag = {f"max_residual_{k}": float(np.max(np.abs(v))) if v.size else 0.0 for k, v in res.items()}
    diag["min_gimbal_margin"] = {
        b.name: float(np.min(gimbal_margin(q[:, system.body_slice(b.name)][:, 3:], b.sequence)))
        for b in system.bodies
    }
    return MechanicsResult(t, q, qd, qdd, lam, reactions, res, system.coordinate_names,
                           system.row_labels, True, "", diag)
