"""Multiple-shooting transcription of the optimal-coordination problem and its solve.

Decision variables (scaled, see :class:`Layout`): the Fourier coefficients
of the left leg's ``u, v, psi`` (the right leg mirrors them half a period
later), the stroke-pair period ``T`` and the body velocity ``(vx, vy)`` at
each of the ``K`` shooting nodes of the left stroke ``[0, T/2]``.

Each shooting interval is integrated by the ordinary simulator
:func:`skatesim.models.three_mass_2d.simulate` (RK4 with projection on the
generated sympy equations), so the optimum is by construction a solution of
the same discrete model that ``skatesim analyze`` integrates. Constraints:

* continuity at the nodes: end velocity of interval k = node velocity k+1;
* periodicity: the velocity at ``T/2`` projected on the right skate's
  constraint (the switch, :func:`three_mass_equations.projection_function`)
  equals the mirrored initial velocity ``(vx0, -vy0)``; with the mirrored
  pattern this makes the body velocity periodic over a stroke pair and the
  lateral position return to its start after a pair;
* limits (:class:`~skatesim.optimal.problem.OptimalLimits`).

This module is the NumPy implementation of that NLP and its SciPy SLSQP
solve (``_slsqp``). :func:`skatesim.optimal.solvers.solve` hands it to
CasADi/IPOPT with exact derivatives (:mod:`skatesim.optimal.nlp_casadi`, the
default, ``settings.solver='ipopt'``) or to SLSQP with forward-difference
derivatives (``'slsqp'``, a fallback that in practice stops at its iteration
limit); it lives in its own module because ``nlp_casadi`` builds on this one.
Either way the returned :class:`Evaluation` is computed here, independently
of the CasADi graph.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ..models import three_mass_equations as eqs
from ..models.three_mass_2d import _param_tuple, layout_of, simulate
from .problem import FourierPattern, OptimalProblem

__all__ = ["Layout", "Evaluation", "evaluate", "SolveResult"]

#: Scale of each variable group (scaled variable = physical / scale).
SCALES = {"u": 0.05, "v": 0.05, "steer": 0.02, "height": 0.02, "period": 0.1, "velocity": 1.0}
#: Scales of the constraint groups (constraint / scale).
CSCALE = {"defect": 0.1, "power": 100.0, "force": 100.0, "leg": 0.05, "steer_rate": 0.5, "work": 10.0}

#: Smoothing width of the push velocity in the force-velocity limit, m/s.
SOFTPLUS_WIDTH = 0.02
#: Smoothing width of max(P, 0) in the positive leg work, W (over-counts by at most 3.5 W).
SOFTPLUS_POWER = 5.0
#: The same for the impulsive switch work, J.
SOFTPLUS_WORK = 0.5

#: Right-hand-side outputs recorded at the step nodes and at the midpoint stages
#: (indices into three_mass_equations.OUTPUTS).
NODE_OUTPUTS = {"lam": 2, "P_leg_l": 3, "F_push": 7, "w_push": 8, "d_com": 9}
MID_OUTPUTS = {"lam": 2, "F_push": 7, "w_push": 8, "d_com": 9}


@dataclass(frozen=True)
class Layout:
    """Position of each group in the decision vector."""

    H: int
    K: int
    height: bool = False

    @property
    def nc(self) -> int:
        return 2 * self.H + 1

    @property
    def names(self) -> tuple:
        """Coordinates in the decision vector, in order."""
        return ("u", "v", "steer") + (("height",) if self.height else ())

    @property
    def ip(self) -> int:
        """Index of the period T."""
        return len(self.names) * self.nc

    @property
    def size(self) -> int:
        return self.ip + 1 + 2 * self.K

    def scale_vector(self) -> np.ndarray:
        # Harmonic k scaled by 1/k^2, so that every scaled coefficient moves the
        # skate accelerations (which the forces follow) by a similar amount.
        k = np.arange(1, self.H + 1, dtype=float)
        w = np.concatenate([[1.0], 1.0 / k**2, 1.0 / k**2])
        return np.concatenate([SCALES[name] * w for name in self.names]
                              + [[SCALES["period"]], np.full(2 * self.K, SCALES["velocity"])])

    def coefficients(self, x):
        """The coefficient blocks of an unscaled vector (NumPy rows or CasADi), by name."""
        n = self.nc
        if isinstance(x, np.ndarray) and x.ndim == 2:
            return {name: x[:, i * n:(i + 1) * n] for i, name in enumerate(self.names)}
        return {name: x[i * n:(i + 1) * n] for i, name in enumerate(self.names)}

    def pack(self, pattern: FourierPattern, velocities: np.ndarray) -> np.ndarray:
        x = np.concatenate([getattr(pattern, name) for name in self.names]
                           + [[pattern.period], np.asarray(velocities, float).reshape(-1)])
        return x / self.scale_vector()

    def unpack(self, z: np.ndarray) -> tuple[FourierPattern, np.ndarray]:
        x = np.asarray(z, float) * self.scale_vector()
        c = {k: v.copy() for k, v in self.coefficients(x).items()}
        pat = FourierPattern(float(x[self.ip]), c["u"], c["v"], c["steer"], c.get("height"))
        return pat, x[self.ip + 1:].reshape(self.K, 2).copy()


def layout_for(problem) -> Layout:
    """The decision-vector layout of a problem (with a height block for two-mass-3d)."""
    s = problem.settings
    return Layout(s.n_harmonics, s.n_intervals, height=problem.initial.height is not None)


@dataclass
class Evaluation:
    """Values of one decision vector (physical units unless stated).

    Attributes
    ----------
    speed : float
        Mean forward speed over the stroke, m/s.
    eq, ineq : ndarray
        Scaled equality (= 0) and inequality (>= 0) constraints.
    groups : dict
        Unscaled constraint values by group (inequalities as margin >= 0).
    detail : dict
        Stroke time series and energies.
    """

    speed: float
    eq: np.ndarray
    ineq: np.ndarray
    groups: dict
    detail: dict


def switch_projection(pattern: FourierPattern, params, velocity) -> tuple[np.ndarray, float, float]:
    """Body velocity right after the switch to the right skate at ``T/2``.

    Returns the projected velocity (project frame, m/s), the constraint
    residual ``|c|`` before the projection (m/s) and the kinetic-energy
    change it causes (J).
    """
    T = pattern.period
    inp = pattern.inputs(np.array([0.0, T / 2]), [0, 0, 0, 0])
    pre = inp.prescribed(0, np.array([T / 2]))[:, 0]
    vx, vy = float(velocity[0]), float(velocity[1])
    vxn, vyn, c, dT = eqs.projection_function("r", "math", layout_of(params))(0.0, 0.0, vx, -vy, *pre,
                                                                                *_param_tuple(params))
    return np.array([vxn, -vyn]), float(c), float(dT)


def stroke_grid(pattern: FourierPattern, n_steps: int) -> np.ndarray:
    """RK4 grid of one left stroke: ``n_steps + 1`` times on ``[0, T/2]``, s."""
    return np.linspace(0.0, pattern.period / 2, n_steps + 1)


def _basis(phase: np.ndarray, H: int, deriv: int) -> np.ndarray:
    """Fourier basis ``[1, sin, cos]`` (or its d-th derivative w.r.t. 2 pi phase), shape (n, 2H+1)."""
    k = np.arange(1, H + 1)
    arg = 2 * np.pi * np.outer(phase, k) + deriv * np.pi / 2
    const = np.ones((phase.size, 1)) if deriv == 0 else np.zeros((phase.size, 1))
    return np.hstack([const, np.sin(arg) * k**deriv, np.cos(arg) * k**deriv])


def _jets(C: np.ndarray, T: np.ndarray, phase: np.ndarray, H: int) -> np.ndarray:
    """Values and two time derivatives of Fourier series, shape (3, B, n).

    ``C`` (B, 2H+1) coefficients, ``T`` (B,) periods (s), ``phase`` (n,) in
    fractions of the period (``t / T``).
    """
    out = []
    for d in range(3):
        out.append((C @ _basis(phase, H, d).T) * ((2 * np.pi / T) ** d)[:, None])
    return np.array(out)


def _prescribed(Cu, Cv, Cs, T, phase, H):
    """Prescribed coordinates (18, B, n) in ARGUMENTS order 5..22, paper frame.

    Left leg at ``phase``; right leg = left leg half a period earlier with the
    steer mirrored (project frame ``psi_r = -psi_l(t - T/2)``, so the paper's
    ``theta_RS = -psi_r = psi_l(t - T/2)``).
    """
    L = [_jets(C, T, phase, H) for C in (Cu, Cv, Cs)]
    R = [_jets(C, T, phase - 0.5, H) for C in (Cu, Cv, Cs)]
    rows = []
    for d in range(3):
        rows.extend([L[0][d], L[1][d], L[2][d], R[0][d], R[1][d], R[2][d]])
    return np.array(rows)


def integrate_batch(params, Cu, Cv, Cs, T, V, n_steps: int, n_intervals: int, extra_power=None) -> dict:
    """RK4 with projection, batched over techniques and shooting intervals.

    The same algorithm as :func:`skatesim.models.three_mass_2d.simulate` on
    one left-stroke segment (projection of the start velocity, classic RK4
    with the prescribed inputs at the stage times, projection after every
    step, leg/air/ice work as quadrature states), on the same generated
    equations, vectorised with ``module='numpy'`` so that a whole
    finite-difference Jacobian is one integration.
    ``tests/test_optimal.py`` checks it against ``simulate``.

    Parameters
    ----------
    params : ThreeMassParams
    Cu, Cv, Cs : ndarray, shape (B, 2H+1)
        Fourier coefficients of the left leg's u (m), v (m), psi (rad).
    T : ndarray, shape (B,)
        Stroke-pair periods, s.
    V : ndarray, shape (B, K, 2)
        Body velocity (project frame, m/s) at the start of each interval.
    n_steps, n_intervals : int
        RK4 steps per stroke and shooting intervals K.
    extra_power : tuple of ndarray, optional
        ``(nodes (B, n_steps + 1), mids (B, n_steps))``: power of the active
        (left) leg that the horizontal equations do not contain (two-mass-3d:
        the vertical work on the body), W; added to its positive work.

    Returns
    -------
    dict of ndarray
        ``dx`` (B, K) forward distance per interval (m); ``v_end`` (B, K, 2)
        end velocity (project frame); ``work`` (4, B, K) leg l, leg r, air,
        ice (J); ``work_positive`` (2, B, K) positive work of leg l and leg r
        (J, :func:`positive_work`); ``lam``, ``P_leg_l``, ``F_push`` and
        ``w_push`` (B, n_steps + 1) at the grid points of the stroke (after
        projection), N, W, N and m/s; ``lam_mid``, ``F_push_mid``,
        ``w_push_mid`` (2, B, n_steps) at the two midpoint stages k2, k3;
        ``phase`` (n_steps + 1,).
    """
    B, K = V.shape[0], n_intervals
    H = (Cu.shape[1] - 1) // 2
    per = n_steps // K
    phase = np.arange(n_steps + 1) / (2.0 * n_steps)
    mids = (np.arange(n_steps) + 0.5) / (2.0 * n_steps)
    pre_n = _prescribed(Cu, Cv, Cs, T, phase, H)       # (18, B, n+1)
    pre_m = _prescribed(Cu, Cv, Cs, T, mids, H)         # (18, B, n)
    pt = _param_tuple(params)
    f = eqs.rhs_function("l", "numpy", layout_of(params))
    proj = eqs.projection_function("l", "numpy", layout_of(params))
    h = np.repeat((T / (2.0 * n_steps))[:, None], K, axis=1).reshape(-1)   # (B*K,)

    def at(pre, j):  # inputs of every interval at its local step j -> (18, B*K)
        idx = np.arange(K) * per + j
        return pre[:, :, idx].reshape(18, -1)

    x = np.zeros(B * K)
    y = np.zeros(B * K)
    vx = V[:, :, 0].reshape(-1).copy()
    vy = -V[:, :, 1].reshape(-1).copy()
    W = np.zeros((4, B * K))
    Wpos = np.zeros((2, B * K))
    node = {name: np.full((B, n_steps + 1), np.nan) for name in NODE_OUTPUTS}
    mid = {name: np.full((2, B, n_steps), np.nan) for name in MID_OUTPUTS}

    def record(j, vals):
        idx = np.arange(K) * per + j
        for name, i in NODE_OUTPUTS.items():
            node[name][:, idx] = np.asarray(vals[i]).reshape(B, K)

    def record_mid(i, j, vals):
        for name, o in MID_OUTPUTS.items():
            mid[name][i][:, np.arange(K) * per + j] = np.asarray(vals[o]).reshape(B, K)

    pa = at(pre_n, 0)
    vx, vy, _, _ = proj(x, y, vx, vy, *pa, *pt)
    for j in range(per):
        pa, pm, pb = at(pre_n, j), at(pre_m, j), at(pre_n, j + 1)
        x, y, vx, vy, dW, ks = eqs.rk4_step(f, x, y, vx, vy, h, (*pa, *pt), (*pm, *pt), (*pb, *pt))
        record(j, ks[0])
        record_mid(0, j, ks[1])
        record_mid(1, j, ks[2])
        for i in range(4):
            W[i] = W[i] + dW[i]
        ex = None
        if extra_power is not None:
            idx = np.arange(K) * per + j
            ex = tuple(a[:, i].reshape(-1) for a, i in ((extra_power[0], idx), (extra_power[1], idx),
                                                          (extra_power[0], idx + 1)))
        dWp = positive_work(h, ks, _softplus_power, ex)
        Wpos[0], Wpos[1] = Wpos[0] + dWp[0], Wpos[1] + dWp[1]
        vx, vy, _, _ = proj(x, y, vx, vy, *pb, *pt)
    # The last interval's end state is the end of the stroke.
    last = f(x, y, vx, vy, *at(pre_n, per), *pt)
    for name, i in NODE_OUTPUTS.items():
        node[name][:, -1] = np.asarray(last[i]).reshape(B, K)[:, -1]
    return {"dx": x.reshape(B, K), "v_end": np.stack([vx, -vy], axis=-1).reshape(B, K, 2),
            "work": W.reshape(4, B, K), "work_positive": Wpos.reshape(2, B, K), **node,
            **{f"{name}_mid": v for name, v in mid.items()}, "phase": phase, "mids": mids,
            "pre_end": pre_n[:, :, -1]}


def _switch_batch(params, pre_end, v_end):
    """Vectorised :func:`switch_projection`: (B, 2) velocities, |c| and the kinetic-energy change (B,).

    The energy change is the projection's plus, in the two-mass layout, the
    jump from moving the skate mass to the new skate (zero for three-mass),
    as in ``simulate``'s ``switch_loss + input_jump``.
    """
    pt = _param_tuple(params)
    lay = layout_of(params)
    state = (0.0, 0.0, v_end[:, 0], -v_end[:, 1], *pre_end, *pt)
    vxn, vyn, c, dT = eqs.projection_function("r", "numpy", lay)(*state)
    jump = eqs.kinetic_energy_function("numpy", lay, "r")(*state) - eqs.kinetic_energy_function("numpy", lay, "l")(*state)
    return np.stack([vxn, -np.asarray(vyn)], axis=-1), np.asarray(c), np.asarray(dT) + jump


def _softplus(x, eps=SOFTPLUS_WIDTH):
    """Smooth ``max(x, 0)`` (>= it everywhere), same units as x."""
    return eps * np.logaddexp(0.0, np.asarray(x) / eps)


def _softplus_power(x):
    return _softplus(x, SOFTPLUS_POWER)


def fv_force(v, fv):
    """Force-velocity force F(v) (N) without clipping, smooth for v > -b (Hill) or any v (linear).

    Plain arithmetic, so ``v`` may be an array or a CasADi expression.
    """
    if fv.relation == "linear":
        return fv.f0 * (1.0 - v / fv.vmax)
    return fv.a * (fv.vmax - v) / (v + fv.b)


def positive_work(h, stages, softplus, extra=None):
    """Positive work of each leg over one RK4 step, J: ``[W+_l, W+_r]``.

    Simpson's weights of the RK4 stages applied to ``softplus(P_leg)`` (a
    smooth upper bound of ``max(P_leg, 0)`` within ``SOFTPLUS_POWER ln 2``
    W), so that the aerobic limit counts what the muscles produce: negative
    leg work (a leg braking its skate) is not given back. ``softplus`` is
    the backend's (NumPy or CasADi) version. ``extra`` (power at the step's
    start, midpoint and end, W) is added to the left (active) leg's power
    before its positive part is taken: the leg is one actuator.
    """
    k1, k2, k3, k4 = stages
    ea, em, eb = extra if extra is not None else (0.0, 0.0, 0.0)
    P = [(k1[i], k2[i], k3[i], k4[i]) for i in (3, 4)]
    P[0] = (P[0][0] + ea, P[0][1] + em, P[0][2] + em, P[0][3] + eb)
    return [h / 6.0 * (softplus(a) + 2 * softplus(b) + 2 * softplus(c) + softplus(d)) for a, b, c, d in P]


def eq29_average(P_nodes, P_mids, h, ts):
    """Eq. 28 of eq. 29 by Simpson's rule: nodes (.., n + 1) and step midpoints (.., n), step ``h`` (s).

    A trapezoid on the nodes alone was 3.8 % off the re-simulated value at 20 steps per stroke.
    Works on NumPy rows (B, n) or CasADi columns.
    """
    if isinstance(P_nodes, np.ndarray):
        total = (P_nodes[:, :-1] + 4 * P_mids + P_nodes[:, 1:]).sum(axis=1)
    else:
        n = P_mids.numel()
        total = sum(P_nodes[j] + 4 * P_mids[j] + P_nodes[j + 1] for j in range(n))
    return h / 6.0 * total / ts


def vertical_terms(params, z, z_dot, z_ddot):
    """two-mass-3d vertical quantities with the body height prescribed (van der Kruk et al.).

    Returns the power of the leg's vertical force on the body
    ``m_B (g + z'') z'`` (W), the vertical ice force ``F_z = m_B (g + z'') +
    m_S g`` (N) and the centre-of-mass height ``m_B z / m`` (m; the skate is
    on the ice, the other skate massless). Plain arithmetic: NumPy or CasADi.
    """
    m_B = (1.0 - params.eta) * params.mass
    load = m_B * (params.g + z_ddot)
    return load * z_dot, load + params.eta * params.mass * params.g, m_B * z / params.mass


def lean_force(lim, params, d_com, vertical=None):
    """Largest lateral ice force the lean allows, N: ``F_z d_com / z_com``.

    three-mass-2d (``vertical`` None): ``F_z = m g`` and ``z_com =
    lim.com_height``; two-mass-3d: both from :func:`vertical_terms`.
    """
    if vertical is None:
        return params.mass * params.g * d_com / lim.com_height
    _, F_z, z_com = vertical
    return F_z * d_com / z_com


def dynamic_groups(lim, params, *, p_active, p_eq29, p_positive, F_push, w_push, F_T, d_com, vertical,
                   softplus, switch_work, swing_work):
    """The limits that depend on the dynamics (>= 0 when satisfied), for either backend.

    ``F_push``, ``w_push``, ``F_T`` (lateral ice force, medial positive) and
    ``d_com`` are sequences of equal-length arrays (step nodes, then the two
    midpoint stages); ``vertical`` is None (three-mass-2d) or the
    :func:`vertical_terms` at the nodes and at the midpoints (two-mass-3d).

    ``power_avg``: the aerobic power against eq. 28 of the active leg, eq. 28
    of eq. 29 and the positive mechanical power of both legs plus the
    positive impulsive switch work, each per stroke time (the last is the
    binding one; the first two are implied by it and kept as the paper's
    measures). ``power_max``: the force form of the force-velocity limit,
    ``F_push <= F(softplus(w_push))``, where ``F_push`` is the active leg's
    push across the blade and ``w_push`` the skate's velocity away from the
    body along it (``v' - u psi'`` in the blade frame); it implies
    ``F_push w_push <= max_power_at(w_push)`` wherever the skate moves away.
    ``balance`` (N): ``|F_T| <= lean``. The ice force must not point above
    the centre of mass, so its lateral part is at most the vertical force
    times the lean's lever arm over the height (docs/optimal.md).
    """
    stage_vertical = (None,) * 3 if vertical is None else (vertical[0], vertical[1], vertical[1])
    lean = [lean_force(lim, params, d, v) for d, v in zip(d_com, stage_vertical)]
    return {"power_avg": [lim.power_avg - p for p in (p_active, p_eq29, p_positive)],
            "power_max": [fv_force(softplus(w), lim.force_velocity) - F for F, w in zip(F_push, w_push)],
            "balance": [b - F for b, F in zip(lean, F_T)] + [b + F for b, F in zip(lean, F_T)],
            "propulsion": [-switch_work, -swing_work]}


def evaluate_batch(problem: OptimalProblem, Z: np.ndarray, layout: Layout, detail: bool = False):
    """Objective and constraints of several scaled decision vectors at once.

    Returns
    -------
    F : ndarray, shape (B, 1 + n_eq + n_ineq)
        ``[-speed, eq (=0, scaled), ineq (>=0, scaled)]`` per row.
    extra : dict (only with ``detail=True``)
        Unscaled groups and stroke series of every row.
    """
    s = problem.settings
    lim = problem.limits
    Z = np.atleast_2d(Z)
    B = Z.shape[0]
    X = Z * layout.scale_vector()[None, :]
    C = layout.coefficients(X)
    Cu, Cv, Cs = C["u"], C["v"], C["steer"]
    T = X[:, layout.ip]
    V = X[:, layout.ip + 1:].reshape(B, layout.K, 2)
    phase = np.arange(s.n_steps + 1) / (2.0 * s.n_steps)
    mids = (np.arange(s.n_steps) + 0.5) / (2.0 * s.n_steps)
    vert = None
    if layout.height:
        # The height repeats every stroke: phase of the stroke = 2 t / T.
        zn, zm = _jets(C["height"], T / 2, 2 * phase, layout.H), _jets(C["height"], T / 2, 2 * mids, layout.H)
        vert = {"nodes": vertical_terms(problem.params, *zn), "mids": vertical_terms(problem.params, *zm)}
    r = integrate_batch(problem.params, Cu, Cv, Cs, T, V, s.n_steps, layout.K,
                        None if vert is None else (vert["nodes"][0], vert["mids"][0]))
    v_plus, c_sw, dT_sw = _switch_batch(problem.params, r["pre_end"], r["v_end"][:, -1])
    defects = [r["v_end"][:, k] - V[:, k + 1] for k in range(layout.K - 1)]
    defects.append(v_plus - V[:, 0] * np.array([1.0, -1.0]))
    defects = np.concatenate(defects, axis=1)
    ts = T / 2
    speed = r["dx"].sum(axis=1) / ts
    work = r["work"].sum(axis=2)                          # (4, B)
    work_pos = r["work_positive"].sum(axis=2)             # (2, B)
    F_T = -r["lam"]
    vdot = (Cv @ _basis(r["phase"], layout.H, 1).T) * (2 * np.pi / T)[:, None]
    P29 = F_T * vdot
    tgrid = r["phase"][None, :] * T[:, None]
    p_active = work[0] / ts
    vdot_mid = (Cv @ _basis(mids, layout.H, 1).T) * (2 * np.pi / T)[:, None]
    P29_mid = -0.5 * (r["lam_mid"][0] + r["lam_mid"][1]) * vdot_mid
    p_eq29 = eq29_average(P29, P29_mid, T / (2 * s.n_steps), ts)
    p_total = (work[0] + work[1] + dT_sw) / ts
    p_positive = (work_pos[0] + work_pos[1] + _softplus(dT_sw, SOFTPLUS_WORK)) / ts
    pg = dynamic_groups(lim, problem.params, p_active=p_active, p_eq29=p_eq29, p_positive=p_positive,
                        F_push=(r["F_push"], *r["F_push_mid"]), w_push=(r["w_push"], *r["w_push_mid"]),
                        F_T=(F_T, -r["lam_mid"][0], -r["lam_mid"][1]),
                        d_com=(r["d_com"], *r["d_com_mid"]),
                        vertical=None if vert is None else (vert["nodes"], vert["mids"]),
                        softplus=_softplus, switch_work=dT_sw, swing_work=work[1])
    pc = np.arange(s.n_check) / s.n_check
    b0 = _basis(pc, layout.H, 0).T
    uu, vv = Cu @ b0, Cv @ b0
    ext = np.hypot(uu, vv)
    rate = (Cs @ _basis(pc, layout.H, 1).T) * (2 * np.pi / T)[:, None]
    if layout.height:
        stance = pc < 0.5
        zc = C["height"] @ _basis(np.mod(2 * pc, 1.0), layout.H, 0).T
        leg3 = np.sqrt(uu[:, stance] ** 2 + vv[:, stance] ** 2 + zc[:, stance] ** 2)
        three_d = {"leg_length": np.hstack([lim.leg_length - leg3, lim.leg_length - ext]),
                   "height": np.hstack([zc - lim.height_min, lim.height_max - zc])}
    else:
        three_d = {}
    groups = {
        "power_avg": np.column_stack(pg["power_avg"]),
        # At the step nodes and at both midpoint stages: with the nodes alone the
        # re-simulation on a finer grid exceeded the limit by ~4 W between nodes.
        "power_max": np.hstack(pg["power_max"]),
        "leg_max": lim.leg_max - ext,
        "leg_min": ext - lim.leg_min,
        "v_min": vv - lim.v_min,
        "steer_rate": np.hstack([lim.steer_rate_max - rate, lim.steer_rate_max + rate]),
        "balance": np.hstack(pg["balance"]),
        "propulsion": np.column_stack(pg["propulsion"]),
        **three_d,
    }
    ineq = np.hstack([groups["power_avg"] / CSCALE["power"], groups["power_max"] / CSCALE["force"],
                      groups["leg_max"] / CSCALE["leg"], groups["leg_min"] / CSCALE["leg"],
                      groups["v_min"] / CSCALE["leg"], groups["steer_rate"] / CSCALE["steer_rate"],
                      groups["balance"] / CSCALE["force"], groups["propulsion"] / CSCALE["work"]]
                     + [groups[k] / CSCALE["leg"] for k in three_d])
    F = np.hstack([-speed[:, None], defects / CSCALE["defect"], ineq])
    if not detail:
        return F
    extra = {"groups": groups, "defects": defects, "speed": speed, "work": work, "switch_dT": dT_sw,
             "switch_residual": c_sw, "time": tgrid, "force_lateral": F_T, "leg_power": r["P_leg_l"],
             "power_eq29": P29, "v_dot": vdot, "power_active": p_active, "power_eq29_avg": p_eq29,
             "power_total": p_total, "power_positive": p_positive, "push_force": r["F_push"],
             "push_velocity": r["w_push"], "work_positive": work_pos}
    return F, extra


def evaluate(problem: OptimalProblem, z: np.ndarray, layout: Layout) -> Evaluation:
    """Objective, constraints and stroke details of one scaled decision vector."""
    F, ex = evaluate_batch(problem, z[None, :], layout, detail=True)
    n_eq = 2 * layout.K
    groups = {k: np.asarray(v)[0] for k, v in ex["groups"].items()}
    detail = {k: (np.asarray(v)[0] if np.ndim(v) >= 1 else v) for k, v in ex.items()
              if k not in ("groups", "work")}
    detail["work"] = ex["work"][:, 0]
    detail["defect_max"] = float(np.max(np.abs(ex["defects"][0])))
    return Evaluation(speed=float(ex["speed"][0]), eq=F[0, 1:1 + n_eq], ineq=F[0, 1 + n_eq:],
                      groups=groups, detail=detail)


@dataclass
class SolveResult:
    """Outcome of :func:`solve`.

    Attributes
    ----------
    pattern : FourierPattern
    velocity : ndarray, shape (2,)
        Body velocity right after the switch to the left skate, m/s.
    speed : float
        Predicted mean forward speed, m/s.
    evaluation : Evaluation
    success : bool
    message : str
    starts : list of dict
        One row per start: ``start``, ``speed``, ``feasible``, ``iterations``,
        ``message``, ``seconds``.
    seconds : float
        Wall time of the solve, s.
    """

    pattern: FourierPattern
    velocity: np.ndarray
    speed: float
    evaluation: Evaluation
    success: bool
    message: str
    starts: list
    seconds: float
    z: np.ndarray
    build_seconds: float = 0.0


def _violation(ev: Evaluation) -> float:
    return max(float(np.max(np.abs(ev.eq))) if ev.eq.size else 0.0, float(max(0.0, -np.min(ev.ineq))))


def _slsqp(problem, layout, z0, fixed_period=None, feasibility_tol=1e-4):
    s = problem.settings
    vcache, jcache = {}, {}
    n_eq = 2 * layout.K
    best = {"speed": -np.inf, "z": None}

    def val(z):
        key = z.tobytes()
        if key not in vcache:
            vcache.clear()
            F = evaluate_batch(problem, z[None, :], layout)[0]
            vcache[key] = F
            viol = max(np.max(np.abs(F[1:1 + n_eq])), max(0.0, -np.min(F[1 + n_eq:])))
            # Every feasible point SLSQP visits is a candidate (robust fallback).
            if np.isfinite(F[0]) and viol <= feasibility_tol and -F[0] > best["speed"]:
                best["speed"], best["z"] = -F[0], z.copy()
        return vcache[key]

    def jac(z):
        key = z.tobytes()
        if key not in jcache:
            jcache.clear()
            Fp = evaluate_batch(problem, z[None, :] + s.fd_step * np.eye(z.size), layout)
            jcache[key] = ((Fp - val(z)[None, :]) / s.fd_step).T
        return jcache[key]

    scale = layout.scale_vector()
    lo = np.full(layout.size, -np.inf)
    hi = np.full(layout.size, np.inf)
    ip = layout.ip
    lo[ip], hi[ip] = np.array(problem.settings.period_bounds) / scale[ip]
    z0 = np.asarray(z0, float).copy()
    if fixed_period is not None:
        lo[ip] = hi[ip] = fixed_period / scale[ip]
        z0[ip] = fixed_period / scale[ip]
    # Node velocities: a generous box keeps line searches out of nonsense.
    lo[ip + 1::2], hi[ip + 1::2] = 2.0, 25.0
    lo[ip + 2::2], hi[ip + 2::2] = -4.0, 4.0
    z0 = np.clip(z0, lo, hi)
    cons = [{"type": "eq", "fun": lambda z: val(z)[1:1 + n_eq], "jac": lambda z: jac(z)[1:1 + n_eq]},
            {"type": "ineq", "fun": lambda z: val(z)[1 + n_eq:], "jac": lambda z: jac(z)[1 + n_eq:]}]
    with np.errstate(all="ignore"):
        sol = minimize(lambda z: val(z)[0], z0, jac=lambda z: jac(z)[0], method="SLSQP",
                       bounds=list(zip(lo, hi)), constraints=cons,
                       options={"maxiter": s.maxiter, "ftol": s.ftol})
    ev = evaluate(problem, sol.x, layout)
    if best["z"] is not None and (_violation(ev) > feasibility_tol or best["speed"] > ev.speed):
        sol.x = best["z"]
        sol.message = f"{sol.message}; best feasible iterate returned"
        ev = evaluate(problem, sol.x, layout)
    return sol, ev


def node_velocities(problem: OptimalProblem, pattern: FourierPattern, v0) -> np.ndarray:
    """Velocities at the shooting nodes by one forward integration from ``v0``."""
    s = problem.settings
    t = stroke_grid(pattern, s.n_steps)
    res = simulate(pattern.inputs(t, [0.0, 0.0, v0[0], v0[1]]), problem.params)
    per = s.n_steps // s.n_intervals
    idx = np.arange(s.n_intervals) * per
    return np.column_stack([res.columns["body_vx"][idx], res.columns["body_vy"][idx]])


def initial_vector(problem: OptimalProblem, layout: Layout) -> np.ndarray:
    pat = problem.initial.with_harmonics(layout.H)
    return layout.pack(pat, node_velocities(problem, pat, problem.initial_velocity))
