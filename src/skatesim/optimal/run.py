"""Optimal technique: run, re-simulate, sweep over average power; write results.

:func:`run_optimize` computes and returns an :class:`~.result.OptimalResult`
(it writes nothing); :func:`write_optimize` writes one into a folder
atomically. The text summary, figures and HTML page are in
:mod:`skatesim.report.optimal`.
"""

from __future__ import annotations

import json
import math
import os
import time as _time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import ParameterError
from ..kinematics.contact import SwitchSchedule
from ..kinematics.leg_extension import ExtensionJets
from ..models.three_mass_2d import ThreeMassInputs, ThreeMassParams, resolve_params, simulate
from ..physiology import max_power_at
from ..signals.fourier import PiecewiseSeries
from .initial import pattern_from_trial, pattern_from_virtual, periodic_velocity
from .problem import LIMIT_DEFAULTS, OptimalProblem, OptimalSettings, default_limits
from .result import OptimalResult
from .solvers import solve
from .transcription import layout_for, vertical_terms

__all__ = ["resimulate", "check_constraints", "run_optimize", "write_optimize", "power_sweep", "parse_sweep",
           "technique_metrics", "drag_limited_speed", "active_constraints", "near_optimal", "OptimalResult"]


def _pair_inputs(pattern, time, velocity, n_pairs):
    T = pattern.period
    times = (T / 2) * np.arange(1, 2 * n_pairs)
    sides = tuple("l" if i % 2 == 0 else "r" for i in range(2 * n_pairs))
    sched = SwitchSchedule(times, sides, float(time[0]), float(time[-1]), "optimal pattern")
    n = len(sides)

    def pw(series):
        return PiecewiseSeries(sched.breaks, (series,) * n)

    legs = {"l": ExtensionJets(*(pw(pattern.series(k)) for k in ("u", "v", "steer"))),
            "r": ExtensionJets(*(pw(pattern.series(k, T / 2, -1.0 if k == "steer" else 1.0))
                                 for k in ("u", "v", "steer")))}
    return ThreeMassInputs(time=time, schedule=sched, legs=legs,
                           initial_state=np.array([0.0, 0.0, velocity[0], velocity[1]]),
                           lean={"l": None, "r": None}, notes={"source": "optimal pattern"},
                           vertical=pattern.vertical(sched.breaks, n))


def resimulate(pattern, velocity, params, settings: OptimalSettings):
    """Integrate ``settings.resim_pairs`` stroke pairs with :func:`three_mass_2d.simulate`.

    The step is the optimiser's (``T / (2 n_steps)``) divided by
    ``resim_substeps``; the start is the optimum's body velocity after the
    switch to the left skate.

    Returns
    -------
    result : ThreeMassResult
    speed : float
        Mean forward speed over the last stroke pair, m/s.
    """
    T = pattern.period
    n = settings.n_steps * settings.resim_substeps * 2 * settings.resim_pairs
    t = np.linspace(0.0, T * settings.resim_pairs, n + 1)
    inputs = _pair_inputs(pattern, t, velocity, settings.resim_pairs)
    if pattern.height is not None:
        from ..models import two_mass_3d
        res = two_mass_3d.simulate(inputs, params)
    else:
        res = simulate(inputs, params)
    i0 = int(np.argmin(np.abs(t - T * (settings.resim_pairs - 1))))
    x = res.columns["body_x"]
    return res, float((x[-1] - x[i0]) / (t[-1] - t[i0]))


def _push_from_table(df, side, params):
    """Push force and velocity of ``side``'s leg across its blade, from the results table alone.

    The leg's force on the skate is the skate's mass times its acceleration
    minus the ice force (lateral ``F_T`` medial, friction along the blade)
    and the skate's share of the air drag (three-mass layout, Schwab,
    Fintelman & den Braver section 3.5); the push is its component along the blade's outward
    normal. An independent recomputation of the NLP's ``F_push``/``w_push``.
    """
    three = hasattr(params, "alpha")
    m_s = params.alpha * params.mass / 2.0 if three else params.eta * params.mass
    psi = df[f"skate_{side}_steer"].to_numpy()
    sign = 1.0 if side == "l" else -1.0
    n_out = np.stack([-np.sin(psi), np.cos(psi)]) * sign          # outward normal of the blade
    e_f = np.stack([np.cos(psi), np.sin(psi)])
    v_s = np.stack([df[f"skate_{side}_vx"].to_numpy(), df[f"skate_{side}_vy"].to_numpy()])
    a_s = np.stack([df[f"skate_{side}_ax"].to_numpy(), df[f"skate_{side}_ay"].to_numpy()])
    F_ice = -df[f"skate_{side}_force_lateral"].to_numpy() * n_out + df[f"skate_{side}_force_friction"].to_numpy() * e_f
    # three-mass: the skate carries its mass share of the drag; two-mass: all drag on the body.
    F_air = -(m_s / params.mass) * params.k1 * np.hypot(*v_s) * v_s if three else 0.0
    F_leg = m_s * a_s - F_ice - F_air
    v_rel = v_s - np.stack([df["body_vx"].to_numpy(), df["body_vy"].to_numpy()])
    skates = {k: np.stack([df[f"skate_{k}_x"], df[f"skate_{k}_y"]]) for k in "lr"}
    if three:
        com = (1 - params.alpha) * np.stack([df["body_x"], df["body_y"]]) + params.alpha / 2 * (skates["l"] + skates["r"])
    else:   # only the active skate carries mass
        com = (1 - params.eta) * np.stack([df["body_x"], df["body_y"]]) + params.eta * skates[side]
    d_com = ((np.stack([df[f"skate_{side}_x"], df[f"skate_{side}_y"]]) - com) * n_out).sum(axis=0)
    return (F_leg * n_out).sum(axis=0), (v_rel * n_out).sum(axis=0), d_com


def stroke_average(ts, f, a: float, b: float) -> float:
    """Mean of ``f`` over the stroke ``[a, b]`` (s) from its samples ``ts`` inside it.

    The sample at a switch carries the next stroke's forces, so a stroke's own
    samples stop one step short of its end (and may start one step late):
    the missing end pieces are filled by linear extrapolation of the first
    and last two samples. Without this the mean of eq. 29 came out 3.8 %
    high at 20 steps per stroke (the end of a push, where the power is low,
    was left out).
    """
    ts, f = np.asarray(ts, float), np.asarray(f, float)
    total = np.trapezoid(f, ts)
    for edge, (i, j) in ((a, (0, 1)), (b, (-1, -2))):
        gap = abs(ts[i] - edge)
        if gap > 0:
            slope = (f[i] - f[j]) / (ts[i] - ts[j])
            f_edge = f[i] + slope * (edge - ts[i])
            total += 0.5 * (f[i] + f_edge) * gap
    return float(total / (b - a))


def check_constraints(df: pd.DataFrame, pattern, limits, params, *, switch_work: float = 0.0) -> dict:
    """Largest violation of every constraint, recomputed from a re-simulated results table.

    Forces, leg powers, positions and velocities come from the table
    (``skate_*``, ``skate_*_leg_power``, ``body_*``, ``active``, ``u_* v_*``), not
    from the optimiser; the push force and velocity of the force-velocity
    limit and the lean of the balance limit are rebuilt from them
    (:func:`_push_from_table`). Only the steer rate is the pattern's analytic
    derivative (the input the simulation was driven with); numerical
    derivatives of tabulated inputs on the optimiser's coarse grid were off
    by ~0.01 m/s, enough for spurious watts at kilonewton forces.
    ``input_mismatch_m`` checks that the table's extensions are the pattern's.

    Parameters
    ----------
    df : DataFrame
        ``three_mass_2d`` results of whole strokes starting at a switch to the left skate.
    pattern : FourierPattern
    limits : OptimalLimits
    params : ThreeMassParams
    switch_work : float
        Kinetic-energy change at one switch, J (``energy['switch_loss']`` per
        switch); its positive part counts as work the legs must produce.

    Returns
    -------
    dict
        Positive = violated, 0 = satisfied; the unit is in each key.
    """
    t = df["time"].to_numpy()
    T = pattern.period
    out = {}
    ext = np.concatenate([np.hypot(df[f"skate_{s}_u"], df[f"skate_{s}_v"]) for s in "lr"])
    out["leg_max_m"] = float(max(0.0, ext.max() - limits.leg_max))
    out["leg_min_m"] = float(max(0.0, limits.leg_min - ext.min()))
    vv = np.concatenate([df["skate_l_v"], df["skate_r_v"]])
    out["v_min_m"] = float(max(0.0, limits.v_min - vv.min()))
    shift = {"l": 0.0, "r": T / 2}
    rate = np.concatenate([pattern.series("steer", shift[s], 1.0 if s == "l" else -1.0)(t, 1) for s in "lr"])
    out["steer_rate_rad_s"] = float(max(0.0, np.abs(rate).max() - limits.steer_rate_max))
    out["input_mismatch_m"] = float(max(np.max(np.abs(df[f"skate_{s}_v"].to_numpy() - pattern.series("v", shift[s])(t)))
                                        for s in "lr"))
    push = {s: _push_from_table(df, s, params) for s in "lr"}
    active = df["active"].astype(str).to_numpy()
    if pattern.height is not None:
        # The vertical quantities from the table's body height and its derivatives.
        Pz, F_z, z_com = vertical_terms(params, df["body_z"].to_numpy(), df["body_vz"].to_numpy(),
                                        df["body_az"].to_numpy())
        leg3 = max(float(np.max(np.sqrt(df[f"skate_{s}_u"] ** 2 + df[f"skate_{s}_v"] ** 2 + df["body_z"] ** 2)[active == s]))
                   for s in "lr")
        out["leg_length_m"] = max(0.0, leg3 - limits.leg_length)
        out["height_m"] = float(max(0.0, limits.height_min - df["body_z"].min(),
                                    df["body_z"].max() - limits.height_max))
    else:
        Pz = np.zeros(t.shape)
        F_z, z_com = np.full(t.shape, params.mass * params.g), np.full(t.shape, limits.com_height)
    worst_fv, worst_avg, worst_bal = 0.0, 0.0, 0.0
    P_act = {s: df[f"skate_{s}_leg_power"].to_numpy() + np.where(active == s, Pz, 0.0) for s in "lr"}
    P_pos = np.maximum(P_act["l"], 0.0) + np.maximum(P_act["r"], 0.0)
    worst_rec = 0.0
    for side, a, b, sel in _strokes(df, T / 2):
        ts = t[sel]
        F_push, w_push, d_com = (a[sel] for a in push[side])
        moving = w_push > 0
        if moving.any():
            excess = F_push * w_push - max_power_at(w_push, limits.force_velocity)
            worst_fv = max(worst_fv, float(np.max(excess[moving])))
        F_T = df[f"skate_{side}_force_lateral"].to_numpy()[sel]
        worst_bal = max(worst_bal, float(np.max(np.abs(F_T) - F_z[sel] * d_com / z_com[sel])))
        p_positive = stroke_average(ts, P_pos[sel], a, b) + max(switch_work, 0.0) / (b - a)
        p_active = stroke_average(ts, P_act[side][sel], a, b)
        # Eq. 29 averaged (eq. 28): F_T from the table, dv/dt the pattern's input rate.
        p_eq29 = stroke_average(ts, F_T * pattern.series("v", shift[side])(ts, 1), a, b)
        worst_avg = max(worst_avg, p_positive - limits.power_avg, p_active - limits.power_avg,
                        p_eq29 - limits.power_avg)
        # Propulsion by the push only: the recovery leg does no net work over the stroke.
        other = "r" if side == "l" else "l"
        worst_rec = max(worst_rec, stroke_average(ts, df[f"skate_{other}_leg_power"].to_numpy()[sel], a, b) * (b - a))
    out["touchdown_work_J"] = max(0.0, float(switch_work))
    out["recovery_work_J"] = worst_rec
    out["power_max_W"] = max(0.0, worst_fv)
    out["power_avg_W"] = max(0.0, worst_avg)
    out["balance_N"] = max(0.0, worst_bal)
    vx, vy, y = (df[c].to_numpy() for c in ("body_vx", "body_vy", "body_y"))
    # Compare the state a quarter period in (mid-stroke, away from the switches, where the
    # velocity jumps and a sample may sit on either side of the jump) with the same phase
    # of every later stroke pair, interpolated on the re-simulated table.
    tau = T / 4 + T * np.arange(int(np.floor((t[-1] - T / 4) / T + 1e-9)) + 1)
    if tau.size < 2:
        raise ParameterError("the re-simulation must span at least one stroke pair past a quarter period")
    at = {name: np.interp(tau, t, a) for name, a in (("vx", vx), ("vy", vy), ("y", y))}
    out["periodicity_velocity_m_s"] = float(max(np.max(np.abs(at["vx"][1:] - at["vx"][0])),
                                                np.max(np.abs(at["vy"][1:] - at["vy"][0]))))
    out["periodicity_lateral_m"] = float(np.max(np.abs(at["y"][1:] - at["y"][0])))
    return out


def _strokes(df: pd.DataFrame, stroke_time: float):
    """Yield ``(side, t_start, t_end, mask)`` for every stroke of a re-simulated table.

    The table starts at a switch to the left skate; strokes last
    ``stroke_time`` (s) and alternate left, right. The mask holds the
    stroke's own samples (active skate = side); strokes with fewer than 3
    are skipped.
    """
    t = df["time"].to_numpy()
    active = df["active"].astype(str).to_numpy()
    eps = 1e-9 * max(stroke_time, 1.0)
    for k in range(int(round((t[-1] - t[0]) / stroke_time))):
        a, b = t[0] + k * stroke_time, t[0] + (k + 1) * stroke_time
        side = "l" if k % 2 == 0 else "r"
        sel = (t >= a - eps) & (t <= b + eps) & (active == side)
        if sel.sum() >= 3:
            yield side, float(a), float(b), sel


def power_per_stroke(df: pd.DataFrame, pattern) -> list:
    """Average powers of every stroke of a table re-simulated from ``pattern``, W.

    The table starts at a switch to the left skate and its strokes last the
    pattern's stroke time, alternating left and right; each mean is
    :func:`stroke_average` over the stroke's own samples. Per stroke:
    ``side``, ``t_start`` and ``duration`` (s), ``power_positive`` (positive
    horizontal work of both legs per stroke time; touchdown and vertical
    work not included), ``power_active`` (eq. 28 of the active leg's
    horizontal power) and ``power_eq29`` (eq. 28 of eq. 29, ``F_T v'`` with
    ``v'`` the pattern's input rate, as in :func:`check_constraints`).
    """
    t = df["time"].to_numpy()
    P_pos = np.maximum(df["skate_l_leg_power"].to_numpy(), 0.0) + np.maximum(df["skate_r_leg_power"].to_numpy(), 0.0)
    rows = []
    T = pattern.period
    for side, a, b, sel in _strokes(df, T / 2):
        ts = t[sel]
        v_dot = pattern.series("v", 0.0 if side == "l" else T / 2)(ts, 1)
        F = df[f"skate_{side}_force_lateral"].to_numpy()[sel]
        rows.append({"side": side, "t_start": float(a), "duration": float(b - a),
                     "power_positive": stroke_average(ts, P_pos[sel], a, b),
                     "power_active": stroke_average(ts, df[f"skate_{side}_leg_power"].to_numpy()[sel], a, b),
                     "power_eq29": stroke_average(ts, F * v_dot, a, b)})
    return rows


def switch_work_per_switch(res) -> float:
    """Kinetic-energy change of one switch of a re-simulation, J (the switches are equal at steady state)."""
    n = max(len(res.strokes) - 1, 1)
    return float(res.energy["switch_loss"] + res.energy["input_jump"]) / n


MODELS = ("three-mass-2d", "two-mass-3d")

#: How closely a length limit (leg reach, leg length, body height) holds on the re-simulated table,
#: m. IPOPT enforces the limits on its collocation grid; the re-simulation samples the same pattern
#: on a finer grid and with the ordinary simulator, so between grid points and after its own
#: projection a bound can be passed by up to about 2e-5 m (measured). The checks and the tests allow
#: this margin, and no other.
RESIMULATION_LENGTH_TOLERANCE = 1e-4


def _params_and_initial(trial_or_params, model, overrides, settings, speed):
    from ..models import two_mass_3d
    if model not in MODELS:
        raise ParameterError(f"optimize supports the models {', '.join(MODELS)}, got {model!r}")
    three_d = model == "two-mass-3d"
    kind = two_mass_3d.TwoMassParams if three_d else ThreeMassParams
    if isinstance(trial_or_params, (ThreeMassParams, two_mass_3d.TwoMassParams)):
        if not isinstance(trial_or_params, kind):
            raise ParameterError(f"model {model} needs {kind.__name__}, got {type(trial_or_params).__name__}")
        params = trial_or_params if not overrides else replace(trial_or_params, **overrides)
        # The virtual skater is a three-mass one: its horizontal pattern is the start for both models.
        pat, v = pattern_from_virtual(ThreeMassParams(mass=params.mass, k1=params.k1, mu=params.mu, g=params.g)
                                      if three_d else params, speed=speed)
        source = f"virtual skater steady_pattern at {speed} m/s"
        if three_d:
            H = (len(pat.u) - 1) // 2
            z0 = np.zeros(2 * H + 1)
            # Mid-range of the default body-height bounds of a 1.80 m skater.
            z0[0] = 0.5 * (LIMIT_DEFAULTS["height_min_per_height"]["value"]
                           + LIMIT_DEFAULTS["height_max_per_height"]["value"]) * LIMIT_DEFAULTS["height"]["value"]
            pat = replace(pat, height=z0)
            source += f", constant body height {z0[0]:.3f} m"
    else:
        if three_d:
            params, _ = two_mass_3d.resolve_params(overrides, trial_or_params.metadata)
            trial_or_params.require(*two_mass_3d.REQUIRED_SIGNALS, model=model)
        else:
            params, _ = resolve_params(overrides, trial_or_params.metadata)
        pat, v = pattern_from_trial(trial_or_params, n_harmonics=settings.n_harmonics, height=three_d)
        source = ("trial (leg extensions" + (" and body height" if three_d else "")
                  + " folded into one symmetric stroke pair)")
    pat = pat.with_harmonics(settings.n_harmonics)
    v, speed0 = periodic_velocity(pat, params, v, settings.n_steps)
    return params, pat, v, speed0, source


def _solve_one(params, pattern, v0, speed0, limits, settings, z0=None, fixed_period=None):
    prob = OptimalProblem(params=params, limits=limits, initial=pattern, initial_velocity=v0, settings=settings)
    sol = solve(prob, z0=z0, fixed_period=fixed_period)
    res, speed_resim = resimulate(sol.pattern, sol.velocity, params, settings)
    df = res.to_pandas()
    viol = check_constraints(df, sol.pattern, limits, params, switch_work=switch_work_per_switch(res))
    # The same check on the optimiser's own grid (substeps 1): there the re-simulation is the
    # very discrete model the NLP constrains, so any excess is a bug, not discretisation.
    grid = replace(settings, resim_substeps=1)
    res_g, _ = resimulate(sol.pattern, sol.velocity, params, grid)
    viol_grid = check_constraints(res_g.to_pandas(), sol.pattern, limits, params,
                                  switch_work=switch_work_per_switch(res_g))
    spread = near_optimal(prob, sol)
    return prob, sol, res, df, speed_resim, viol, viol_grid, spread


def near_optimal(prob, sol) -> dict | None:
    """Range of stroke times within ``settings.near_optimal`` of the best speed (IPOPT only).

    Returns
    -------
    dict or None
        ``fraction``, ``speed_threshold`` (m/s), ``stroke_time_min`` and
        ``stroke_time_max`` (s), whether each sits on the period bounds, the
        two extreme techniques' :func:`technique_metrics`, and ``seconds``.
        None when switched off or without IPOPT.
    """
    s = prob.settings
    if s.near_optimal <= 0 or s.solver != "ipopt":
        return None
    from .nlp_casadi import near_optimal_range
    layout = layout_for(prob)
    r = near_optimal_range(prob, layout, sol.z, sol.speed, s.near_optimal)
    out = {"fraction": s.near_optimal, "speed_threshold": (1 - s.near_optimal) * sol.speed,
           "seconds": r["seconds"]}
    for k in ("min", "max"):
        out[f"stroke_time_{k}"] = r[k]["stroke_time"]
        out[f"stroke_time_{k}_at_bound"] = r[k]["at_bound"]
        out[f"stroke_time_{k}_status"] = r[k]["status"]
        out[f"technique_{k}"] = technique_metrics(layout.unpack(r[k]["z"])[0])
    return out


def active_constraints(evaluation, tol: float = 1e-3) -> dict:
    """Smallest slack of every constraint group at the optimum, and whether it is active.

    ``tol`` is relative to the group's scale (:data:`transcription.CSCALE`);
    slacks are in the group's unit (W, N, m, rad/s, J).
    """
    from .transcription import CSCALE
    scale = {"power_avg": ("power", "W"), "power_max": ("force", "N"), "leg_max": ("leg", "m"),
             "leg_min": ("leg", "m"), "v_min": ("leg", "m"), "steer_rate": ("steer_rate", "rad/s"),
             "balance": ("force", "N"), "propulsion": ("work", "J"), "leg_length": ("leg", "m"),
             "height": ("leg", "m")}
    out = {}
    for name, g in evaluation.groups.items():
        key, unit = scale[name]
        slack = float(np.min(g))
        out[name] = {"min_slack": slack, "unit": unit, "active": bool(slack <= tol * CSCALE[key])}
    return out


def technique_metrics(pattern) -> dict:
    """Descriptors of a technique for the insight questions (left stroke ``[0, T/2]``).

    Returns
    -------
    dict
        ``stroke_time`` (s), ``v_max`` (largest outward extension, m),
        ``extension_max`` (largest ``sqrt(u^2+v^2)``, m), ``steer_peak``
        (largest outward steer, rad), ``steer_end`` (steer at the switch, rad),
        ``steer_rate_end`` (mean ``dpsi/dt`` over the last 20 % of the stroke,
        rad/s; negative = the skate is steered back toward the body's
        direction at the end of the push-off; ``psi > 0`` points outward).
    """
    T = pattern.period
    t = np.linspace(0.0, T / 2, 401)
    ev = pattern.evaluate(t)
    tail = t >= 0.8 * T / 2
    return {"stroke_time": T / 2, "v_max": float(ev["v"].max()),
            "extension_max": float(np.hypot(ev["u"], ev["v"]).max()),
            "steer_peak": float(ev["steer"].max()), "steer_end": float(ev["steer"][-1]),
            "steer_rate_end": float((ev["steer"][-1] - ev["steer"][tail][0]) / (t[-1] - t[tail][0]))}


def _row(P, sol, sp_r, viol, viol_grid, spread):
    row = {"power_avg": P, "speed_optimal": sol.speed, "speed_resimulated": sp_r,
           **technique_metrics(sol.pattern),
           "power_positive": float(sol.evaluation.detail["power_positive"]),
           "power_net": float(sol.evaluation.detail["power_total"]),
           "converged": bool(sol.success), "iterations": int(sum(r["iterations"] for r in sol.starts)),
           "seconds": sol.seconds}
    if spread is not None:
        row.update({"near_speed_threshold": spread["speed_threshold"],
                    "near_stroke_time_min": spread["stroke_time_min"],
                    "near_stroke_time_max": spread["stroke_time_max"],
                    "near_v_max_min": spread["technique_min"]["v_max"],
                    "near_v_max_max": spread["technique_max"]["v_max"],
                    "near_seconds": spread["seconds"]})
    # Every constraint separately, with its unit in the name (never a max over mixed units).
    row.update({f"viol_{k}": v for k, v in viol.items()})
    row.update({f"viol_grid_{k}": v for k, v in viol_grid.items()})
    return row


def power_sweep(params, pattern, v0, speed0, powers, settings, limit_kw=None, height=None, show_progress=False):
    """Optimise for each average power, ascending, each warm-started from the previous optimum.

    The previous optimum satisfies every constraint of the next (higher)
    power, so IPOPT starts from a feasible point of the relaxed problem and
    the sweep is non-decreasing in speed by construction, up to the solver
    tolerance (a local solver could still only improve on it).

    Returns
    -------
    list of dict
        One row per power: speeds (m/s), :func:`technique_metrics`, solver
        status and every re-simulated constraint violation (``viol_*``, units
        in the names).
    """
    from ..progress import progress
    rows, z = [], None
    for P in progress(sorted(float(p) for p in powers), label="power sweep", enabled=show_progress):
        lim = default_limits(params, P, height=height, **(limit_kw or {}))
        prob, sol, res, df, sp_r, viol, viol_grid, spread = _solve_one(params, pattern, v0, speed0, lim, settings,
                                                                      z0=z)
        z = sol.z
        rows.append(_row(P, sol, sp_r, viol, viol_grid, spread))
    return rows


def drag_limited_speed(params, power: float) -> float:
    """Speed at which air drag and ice friction take exactly ``power`` (W): ``k1 v^3 + mu m g v = P``, m/s.

    A reference, not a strict bound: the friction acts over the distance the
    skates glide, which is shorter than the body's when a skate is set down
    ahead of where the other was lifted (the two-mass model's skate point
    jumps forward at every switch). The strict bound is the air drag alone,
    ``k1 v^3 <= P`` (drag acts on masses that move on average with the body).
    """
    roots = np.roots([params.k1, 0.0, params.mu * params.mass * params.g, -float(power)])
    return float(max(r.real for r in roots if abs(r.imag) < 1e-9))


def parse_sweep(spec: str) -> tuple[str, list]:
    """Parse a CLI sweep ``NAME=START:STOP:STEP`` (inclusive of STOP), e.g. ``power-avg=250:450:25``.

    Returns
    -------
    name : str
        The swept quantity (only ``power-avg`` is supported).
    values : list of float
    """
    try:
        name, rng = spec.split("=", 1)
        a, b, c = (float(x) for x in rng.split(":"))
    except ValueError:
        raise ParameterError(f"sweep must look like power-avg=250:450:25, got {spec!r}") from None
    if name.strip() not in ("power-avg", "power_avg"):
        raise ParameterError(f"only a power-avg sweep is supported, got {name!r}")
    if not (c > 0 and b >= a > 0):
        raise ParameterError(f"sweep {spec!r} needs 0 < START <= STOP and STEP > 0")
    n = int(math.floor((b - a) / c + 1e-9))
    return "power-avg", [a + i * c for i in range(n + 1)]


def run_optimize(trial_or_params, *, model: str = "three-mass-2d", power_avg: float, sweep=None,
                 settings: OptimalSettings | None = None, overrides=None, height=None,
                 limits: dict | None = None, initial_speed: float = 8.6,
                 show_progress: bool = False) -> OptimalResult:
    """Find the technique of maximal steady-state mean forward speed.

    Parameters
    ----------
    trial_or_params : Trial or ThreeMassParams
        A measured/virtual trial (its folded leg extensions are the initial
        guess, its metadata the mass) or a skater (initial guess: the virtual
        skater's :func:`steady_pattern` at ``initial_speed`` m/s).
    model : str
        ``"three-mass-2d"`` or ``"two-mass-3d"`` (the body height is optimised too).
    power_avg : float
        Aerobic power, W.
    sweep : sequence of float or str, optional
        Average powers (W) for the power sweep, or a CLI spec
        ``"power-avg=250:450:25"`` (:func:`parse_sweep`).
    settings : OptimalSettings, optional
    overrides : dict, optional
        Model parameters (``mass``, ``alpha``, ``k1``, ``mu``).
    height : float, optional
        Skater height, m (scales the leg reach; default 1.80 m).
    limits : dict, optional
        Overrides of :func:`default_limits` (``leg_max``, ``f0``, ``vmax``, ...).
    initial_speed : float
        Speed of the virtual skater's initial pattern, m/s (skater parameters only).
    show_progress : bool
        Progress bar on standard error for the power sweep.

    Returns
    -------
    OptimalResult
        ``kind = "max_speed"``; ``.table`` is the re-simulated optimum's
        results table (with units), ``.summary`` the JSON-safe summary,
        ``.solution`` the :class:`~.transcription.SolveResult`, ``.initial``
        the re-simulated initial pattern, ``.sweep`` the power sweep (one row
        per power, with units; empty without ``sweep``), ``.diagnostics`` the
        solver's details. Nothing is written: see :func:`write_optimize`.
    """
    settings = settings or OptimalSettings()
    if isinstance(sweep, str):
        sweep = parse_sweep(sweep)[1]
    t0 = _time.perf_counter()
    params, pat, v0, speed0, source = _params_and_initial(trial_or_params, model, overrides, settings,
                                                          initial_speed)
    lim = default_limits(params, power_avg, height=height, **(limits or {}))
    prob, sol, res, df, speed_resim, viol, viol_grid, spread = _solve_one(params, pat, v0, speed0, lim, settings)
    init_res, _ = resimulate(pat, v0, params, settings)
    # Whether the initial pattern keeps the limits: only then must the optimum be at least as fast.
    from .transcription import _violation, evaluate, initial_vector
    lay = layout_for(prob)
    initial_feasible = bool(_violation(evaluate(prob, initial_vector(prob, lay), lay)) <= 1e-6)
    d = sol.evaluation.detail
    sweep_rows = (power_sweep(params, pat, v0, speed0, sweep, settings, limits, height, show_progress)
                  if sweep else [])
    summary = {
        "model": model, "trial": _trial_name(trial_or_params), "initial_source": source,
        "params": {k: getattr(params, k) for k in ("mass", "alpha", "eta", "k1", "mu", "g") if hasattr(params, k)},
        "limits": lim.describe(), "limit_sources": LIMIT_SOURCES,
        "assumptions": ASSUMPTIONS,
        "settings": {k: (list(v) if isinstance(v, tuple) else v) for k, v in settings.__dict__.items()},
        "speed_initial": speed0, "speed_optimal": sol.speed, "speed_resimulated": speed_resim,
        "speed_gain": sol.speed - speed0, "speed_gain_relative": (sol.speed - speed0) / speed0,
        "speed_resimulated_rel_error": abs(speed_resim - sol.speed) / sol.speed,
        "speed_drag_limit": drag_limited_speed(params, float(d["power_positive"])),
        "power_avg": float(d["power_positive"]), "power_avg_limit": float(power_avg),
        "power_avg_net": float(d["power_total"]), "power_avg_active_leg": float(d["power_active"]),
        "power_avg_eq29": float(d["power_eq29_avg"]), "switch_work_per_stroke": float(d["switch_dT"]),
        "active_constraints": active_constraints(sol.evaluation),
        "power_per_stroke": {"optimal": power_per_stroke(df, sol.pattern),
                             "initial": power_per_stroke(init_res.to_pandas(), pat)},
        "initial_feasible": initial_feasible,
        "near_optimal": ({k: v for k, v in spread.items()} if spread else None),
        "stroke_time": sol.pattern.period / 2, "period": sol.pattern.period,
        "violations": viol,
        "violations_on_optimiser_grid": viol_grid,
        "violations_transcription": {k: float(max(0.0, -np.min(v))) for k, v in sol.evaluation.groups.items()},
        "defect_max": float(d["defect_max"]),
        "solver": {"method": ("multiple shooting, CasADi/IPOPT, exact derivatives" if settings.solver == "ipopt"
                              else "multiple shooting, SciPy SLSQP, forward-difference Jacobian (batched RK4)"),
                   "success": sol.success, "message": sol.message, "starts": sol.starts,
                   "seconds": sol.seconds, "build_seconds": sol.build_seconds,
                   "n_variables": layout_for(prob).size},
        "technique": technique_metrics(sol.pattern),
        "pattern_optimal": sol.pattern.to_dict(), "pattern_initial": pat.to_dict(),
        "velocity_optimal": sol.velocity.tolist(), "sweep": sweep_rows,
        "seconds_total": _time.perf_counter() - t0,
    }
    return OptimalResult(t=res.t, energy=dict(res.energy), diagnostics=_diagnostics(summary, res),
                         success=bool(sol.success), message=str(sol.message), kind="max_speed",
                         summary=summary, solution=sol, resimulated=res, initial=init_res)


def _trial_name(trial_or_params):
    """The trial's name, or None for skater parameters."""
    from ..models import two_mass_3d
    if isinstance(trial_or_params, (ThreeMassParams, two_mass_3d.TwoMassParams)):
        return None
    return getattr(trial_or_params, "name", None)


def _diagnostics(summary: dict, res) -> dict:
    """``OptimalResult.diagnostics``: the solver's details, the defects, the re-simulated violations."""
    return {**summary["solver"], "defect_max": summary["defect_max"], "violations": summary["violations"],
            "violations_on_optimiser_grid": summary["violations_on_optimiser_grid"],
            "resimulation": dict(res.diagnostics)}


#: Where each limit's default comes from (printed with the value; see problem.LIMIT_DEFAULTS).
LIMIT_SOURCES = {"leg_max": LIMIT_DEFAULTS["leg_max_per_height"]["source"],
                 **{k: LIMIT_DEFAULTS[f"{k}_per_height"]["source"]
                    for k in ("com_height", "leg_length", "height_min", "height_max")},
                 **{k: LIMIT_DEFAULTS[k]["source"] for k in ("leg_min", "v_min", "steer_rate_max")},
                 "force_velocity": (f"f0: {LIMIT_DEFAULTS['f0_per_kg']['source']}; vmax: "
                                    f"{LIMIT_DEFAULTS['vmax']['source']}"),
                 "power_avg": "user (--power-avg)"}


#: Modelling choices of the limits that carry no parameter (docs/optimal.md).
ASSUMPTIONS = [
    "aerobic power = positive mechanical work of both legs plus any positive work at the touchdown, "
    "per stroke time (negative leg work is not given back)",
    "force-velocity limit on the active leg's push across the blade: force on the skate along the blade's "
    "outward normal against the skate's velocity away from the body (eq. 29 with skate inertia and steer)",
    "balance: |lateral ice force| <= m g d_com / com_height (the ice force must not pass above the centre of mass)",
    "propulsion by the push only: the touchdown adds no kinetic energy and the recovery leg does no net "
    "work per stroke",
]


def write_optimize(result: OptimalResult, out_dir: str | os.PathLike) -> list[Path]:
    """Write ``results.csv``, ``summary.json``, ``fig_*.png`` and ``report.html`` atomically.

    All files appear in ``out_dir`` together, or (on error) none do; other
    files already there are kept. The figures and the page come from
    :mod:`skatesim.report.optimal`.

    Parameters
    ----------
    result : OptimalResult
        Of :func:`run_optimize`.
    out_dir : path-like

    Returns
    -------
    list of Path
        The written files: results.csv, summary.json, the figures, report.html.
    """
    from ..io.atomic import atomic_output_dir
    from ..report import optimal as report_optimal
    from ..report.html import figure_png

    out_dir = Path(out_dir)
    pngs = [(title, figure_png(fig), cap) for title, fig, cap in report_optimal.optimize_figures(result)]
    html = report_optimal.render_optimize_report(result, pngs)
    names = ["results.csv", "summary.json"]
    names += [f"fig_{i + 1}_{title.lower().replace(' ', '_')}.png" for i, (title, _, _) in enumerate(pngs)]
    names.append("report.html")
    with atomic_output_dir(out_dir) as d:
        result.table.to_csv(d / names[0], index=False)
        (d / names[1]).write_text(json.dumps(result.summary, indent=2, default=_json_default))
        for name, (_, png, _) in zip(names[2:-1], pngs):
            (d / name).write_bytes(png)
        (d / names[-1]).write_text(html)
    return [out_dir / n for n in names]


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)
