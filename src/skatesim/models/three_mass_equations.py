"""Equations of motion of the three-point-mass skater, derived with sympy.

Everything here is in the *paper's* frame of Schwab et al. (x forward, y to the
skater's RIGHT, steer angles theta_LS, theta_RS both positive when the skate
points outward). :mod:`skatesim.models.three_mass_2d` converts to and from
the project frame at its boundary.

The derivation follows appendix 8.1 of Schwab et al. and writes down only the
model's *definitions*, never its expanded results:

* the mass positions as functions of the generalised coordinates,
  ``x = T(q)`` (eq. 30), ``q = (xB, yB, uL, vL, thL, uR, vR, thR)`` (eq. 2);
* the no-lateral-slip constraints of the skates as functions of the mass
  velocities (eqs. 7-8), ``c = G(q) . xdot``.

From these sympy forms the Jacobian ``T_q``, the convective terms
``h = (T_q qdot)_q qdot`` (eq. 20), the constraint rows ``D = G^T T_q`` and
their convective terms ``h_c = (D qdot)_q qdot``, and solves the reduced
system (eqs. 14-15, 22)::

    [ T_f^T M T_f   -D_f^T ] [ qdd_f  ]   [ T_f^T (f - M (T_p qdd_p + h)) ]
    [ D_f            0     ] [ lambda ] = [ -(D_p qdd_p + h_c)            ]

with ``q_f = (xB, yB)`` free and ``q_p`` the six prescribed leg-extension
coordinates. The constraint force on the active skate is ``+lambda * G``
(``G`` has unit length and points to the skate's outside), so
``-lambda`` is the lateral ice force toward the skater's midline.

Applied forces ``f`` (eq. 1): air drag ``-(m_i/m) k1 |xdot_i| xdot_i`` on
every mass i (each share against its own velocity through still air,
section 3.5) and Coulomb ice friction ``-mu m g xdot_s/|xdot_s|`` on the
active skate, which after projection points along the blade (eq. 9).

The generated functions take arguments in the order documented in
:data:`ARGUMENTS` and return the values in :data:`OUTPUTS`.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

#: Argument order of every generated function (paper frame, SI units).
ARGUMENTS = (
    "xB", "yB", "vxB", "vyB",
    "uL", "vL", "thL", "uR", "vR", "thR",
    "duL", "dvL", "dthL", "duR", "dvR", "dthR",
    "dduL", "ddvL", "ddthL", "dduR", "ddvR", "ddthR",
    "m", "alpha", "k1", "mu", "g",
)

#: Output order of the generated right-hand side.
OUTPUTS = (
    "axB", "ayB",            # body acceleration, m/s^2
    "lam",                   # constraint multiplier, N (force +lam*G on the active skate)
    "P_leg_L", "P_leg_R",    # leg power F_leg . (xdot_skate - xdot_body), W
    "P_air", "P_ice",        # power of air drag and of ice friction (<= 0), W
    "F_push",                # active leg's force on its skate along G (outward across the blade), N
    "w_push",                # active skate's velocity relative to the body along G, m/s
    "d_com",                 # distance of the active skate outside the skater's centre of mass along G, m
)


def _symbols():
    names = " ".join(ARGUMENTS)
    return dict(zip(ARGUMENTS, sp.symbols(names, real=True)))


def _positions(s):
    """Mass positions x = T(q), eq. 30 of Schwab et al. (paper frame)."""
    xB, yB = s["xB"], s["yB"]
    uL, vL, thL = s["uL"], s["vL"], s["thL"]
    uR, vR, thR = s["uR"], s["vR"], s["thR"]
    return sp.Matrix([
        xB,
        yB,
        xB - sp.cos(thL) * uL - sp.sin(thL) * vL,
        yB + sp.sin(thL) * uL - sp.cos(thL) * vL,
        xB - sp.cos(thR) * uR - sp.sin(thR) * vR,
        yB - sp.sin(thR) * uR + sp.cos(thR) * vR,
    ])


def _constraint_directions(s):
    """G such that the skate constraints read c = G . xdot (eqs. 7-8)."""
    thL, thR = s["thL"], s["thR"]
    G_left = sp.Matrix([0, 0, -sp.sin(thL), -sp.cos(thL), 0, 0])
    G_right = sp.Matrix([0, 0, 0, 0, -sp.sin(thR), sp.cos(thR)])
    return {"l": G_left, "r": G_right}


def _norm(vx, vy):
    return sp.sqrt(vx**2 + vy**2)


#: Mass layouts: how the total mass ``m`` and the air drag are shared by the
#: body and the two skates. The fourth parameter symbol (named ``alpha`` in
#: :data:`ARGUMENTS`) is the layout's mass-distribution coefficient.
LAYOUTS = ("three-mass", "two-mass")


def masses_and_drag(layout: str, side: str, m, c):
    """Masses (6 Cartesian coordinates) and air-drag shares (3 bodies).

    ``three-mass`` (Schwab et al.): body ``(1-c) m``, skates ``c m / 2`` each, drag
    shared by mass fraction. ``two-mass`` (van der Kruk et al.): body ``(1-c) m``, the
    active skate ``side`` ``c m`` (c = eta), the other skate massless, all air
    drag on the body.
    """
    if layout == "three-mass":
        mB, mL, mR = (1 - c) * m, c * m / 2, c * m / 2
        shares = [mB / m, mL / m, mR / m]
    elif layout == "two-mass":
        mB = (1 - c) * m
        mL, mR = (c * m, 0) if side == "l" else (0, c * m)
        shares = [1, 0, 0]
    else:
        raise ValueError(f"layout must be one of {LAYOUTS}, got {layout!r}")
    return [mB, mB, mL, mL, mR, mR], shares


@cache
def derive(side: str, layout: str = "three-mass") -> dict:
    """Derive the reduced equations with skate ``side`` ('l' or 'r') on the ice.

    ``layout`` chooses the mass and drag distribution (:func:`masses_and_drag`).

    Returns
    -------
    dict
        ``symbols`` (name -> sympy symbol), ``outputs`` (list of sympy
        expressions in :data:`OUTPUTS` order), ``positions`` (6x1 T(q)),
        ``velocities`` (6x1 T_q qdot), ``accelerations`` (6x1 T_q qdd + h,
        with qdd_f replaced by the solution), ``G`` (6x1), ``D`` (1x8),
        ``h_c`` (scalar), ``jacobian`` (6x8 T_q) and ``h`` (6x1).
    """
    if side not in ("l", "r"):
        raise ValueError(f"side must be 'l' or 'r', got {side!r}")
    s = _symbols()
    q = sp.Matrix([s[n] for n in ("xB", "yB", "uL", "vL", "thL", "uR", "vR", "thR")])
    qd = sp.Matrix([s[n] for n in ("vxB", "vyB", "duL", "dvL", "dthL", "duR", "dvR", "dthR")])
    qdd_p = sp.Matrix([s[n] for n in ("dduL", "ddvL", "ddthL", "dduR", "ddvR", "ddthR")])
    m, alpha, k1, mu, g = (s[n] for n in ("m", "alpha", "k1", "mu", "g"))
    axB, ayB, lam = sp.symbols("axB ayB lam", real=True)

    T = _positions(s)
    J = T.jacobian(q)                       # T_q, 6x8
    xdot = J * qd
    h = (xdot).jacobian(q) * qd             # convective terms, eq. 20
    Jf, Jp = J[:, :2], J[:, 2:]

    G = _constraint_directions(s)[side]
    c = (G.T * xdot)[0]                     # c(q, qdot), linear in qdot
    D = sp.Matrix([[sp.diff(c, v) for v in qd]])
    h_c = (sp.Matrix([c]).jacobian(q) * qd)[0]
    Df, Dp = D[:, :2], D[:, 2:]

    masses, shares = masses_and_drag(layout, side, m, alpha)
    M = sp.diag(*masses)

    # Applied forces f on the six Cartesian coordinates.
    f = sp.zeros(6, 1)
    for i in range(3):
        vx, vy = xdot[2 * i], xdot[2 * i + 1]
        share = shares[i]
        speed = _norm(vx, vy)
        f[2 * i] += -share * k1 * speed * vx
        f[2 * i + 1] += -share * k1 * speed * vy
    k = 2 if side == "l" else 4
    vsx, vsy = xdot[k], xdot[k + 1]
    vs = _norm(vsx, vsy)
    f_ice = sp.Matrix([0] * 6)
    f_ice[k] = -mu * m * g * vsx / vs
    f_ice[k + 1] = -mu * m * g * vsy / vs
    f = f + f_ice

    # Solve the 3x3 system with the applied forces as plain symbols (keeps
    # the linear solve small), then substitute the force laws.
    f_sym = sp.Matrix(sp.symbols("f0:6", real=True))
    A = sp.zeros(3, 3)
    A[:2, :2] = Jf.T * M * Jf
    A[:2, 2] = -Jf.T * G
    A[2, :2] = Df
    b = sp.zeros(3, 1)
    b[:2, 0] = Jf.T * (f_sym - M * (Jp * qdd_p + h))
    b[2, 0] = -((Dp * qdd_p)[0] + h_c)
    A = sp.simplify(A)
    z = A.LUsolve(b)
    fsubs = dict(zip(f_sym, f))
    sol = {axB: z[0].subs(fsubs), ayB: z[1].subs(fsubs), lam: z[2].subs(fsubs)}

    qdd = sp.Matrix([sol[axB], sol[ayB], *qdd_p])
    xdd = J * qdd + h
    # Force of each leg on its skate: m_s xdd_s = f_s + (constraint) + F_leg.
    constraint = G * sol[lam]
    P_leg, F_legs, rels = [], {}, {}
    for kk in (2, 4):
        F_legs[kk] = sp.Matrix([
            masses[kk] * xdd[kk] - f[kk] - constraint[kk],
            masses[kk + 1] * xdd[kk + 1] - f[kk + 1] - constraint[kk + 1],
        ])
        rels[kk] = sp.Matrix([xdot[kk] - xdot[0], xdot[kk + 1] - xdot[1]])
        P_leg.append((F_legs[kk].T * rels[kk])[0])
    P_air = sum((f[i] - f_ice[i]) * xdot[i] for i in range(6))
    P_ice = f_ice[k] * xdot[k] + f_ice[k + 1] * xdot[k + 1]
    # The push of the active leg: its force on the skate and the skate's velocity relative
    # to the body, both along the blade's outward normal G. Their product is the part of
    # the leg power done across the blade (eq. 29 with the skate's inertia and the steer's
    # contribution to the relative velocity included), which the force-velocity limit acts on.
    G_s = sp.Matrix([G[k], G[k + 1]])
    F_push = (F_legs[k].T * G_s)[0]
    w_push = (rels[k].T * G_s)[0]
    # How far the skater's centre of mass lies inside the blade line (the lean's lever arm).
    com = sp.Matrix([sum(masses[i] * T[i] for i in (0, 2, 4)), sum(masses[i] * T[i] for i in (1, 3, 5))]) / m
    d_com = ((sp.Matrix([T[k], T[k + 1]]) - com).T * G_s)[0]

    outputs = [sol[axB], sol[ayB], sol[lam], P_leg[0], P_leg[1], P_air, P_ice, F_push, w_push, d_com]
    return {
        "symbols": s,
        "outputs": outputs,
        "positions": T,
        "velocities": xdot,
        "accelerations": xdd,
        "G": G,
        "D": D,
        "h_c": h_c,
        "jacobian": J,
        "h": h,
    }


@cache
def rhs_function(side: str, module: str = "math", layout: str = "three-mass"):
    """Generated ``f(*ARGUMENTS) -> tuple`` of :data:`OUTPUTS` for one side.

    ``module='math'`` gives a fast scalar function for the integrator,
    ``module='numpy'`` a vectorised one for post-processing.
    """
    d = derive(side, layout)
    args = [d["symbols"][n] for n in ARGUMENTS]
    return sp.lambdify(args, d["outputs"], modules=module, cse=True)


@cache
def kinematics_function(module: str = "numpy"):
    """Generated ``f(*ARGUMENTS) -> (x (6,), xdot (6,))``: mass positions and velocities."""
    d = derive("l")
    args = [d["symbols"][n] for n in ARGUMENTS]
    return sp.lambdify(args, [list(d["positions"]), list(d["velocities"])],
                       modules=module, cse=True)


@cache
def constraint_row_function(side: str, module: str = "math"):
    """Generated ``f(*ARGUMENTS) -> (D_f (2,), D_p . qdot_p)`` for the velocity projection.

    The skate constraint is ``D_f . (vxB, vyB) + D_p . qdot_p = 0`` (eq. 7 or 8
    in generalised coordinates); appendix 8.2's least-squares projection of
    the body velocity onto it is then one closed-form step.
    """
    d = derive(side)
    s = d["symbols"]
    args = [s[n] for n in ARGUMENTS]
    qd_p = sp.Matrix([s[n] for n in ("duL", "dvL", "dthL", "duR", "dvR", "dthR")])
    D = d["D"]
    Df = [D[0], D[1]]
    Dp_qd = (D[:, 2:] * qd_p)[0]
    return sp.lambdify(args, [Df, Dp_qd], modules=module, cse=True)


@cache
def kinetic_energy_function(module: str = "math", layout: str = "three-mass", side: str = "l"):
    """Generated ``f(*ARGUMENTS) -> T``: kinetic energy 1/2 xdot^T M xdot of the three masses, J."""
    d = derive("l")
    s = d["symbols"]
    args = [s[n] for n in ARGUMENTS]
    masses, _ = masses_and_drag(layout, side, s["m"], s["alpha"])
    xdot = d["velocities"]
    T = sum(mi * vi**2 for mi, vi in zip(masses, xdot)) / 2
    return sp.lambdify(args, T, modules=module, cse=True)


@cache
def projection_function(side: str, module: str = "math", layout: str = "three-mass"):
    """Generated ``f(*ARGUMENTS) -> (vxB', vyB', |c|, dT)``: appendix 8.2 in one call.

    The least-squares projection of the body velocity on the constraint of
    skate ``side`` (``D_f . v + D_p . qdot_p = 0``): ``v' = v - D_f^T c /
    (D_f D_f^T)``; ``c`` is the residual before projection and ``dT`` the
    change of kinetic energy it causes (J), for the energy balance.
    """
    d = derive(side)
    s = d["symbols"]
    args = [s[n] for n in ARGUMENTS]
    qd_p = sp.Matrix([s[n] for n in ("duL", "dvL", "dthL", "duR", "dvR", "dthR")])
    D = d["D"]
    vx, vy = s["vxB"], s["vyB"]
    c = D[0] * vx + D[1] * vy + (D[:, 2:] * qd_p)[0]
    k = c / (D[0] ** 2 + D[1] ** 2)
    vx_new, vy_new = vx - k * D[0], vy - k * D[1]
    masses, _ = masses_and_drag(layout, side, s["m"], s["alpha"])
    xdot = d["velocities"]
    T = sum(mi * vi**2 for mi, vi in zip(masses, xdot)) / 2
    dT = T.subs({vx: vx_new, vy: vy_new}, simultaneous=True) - T
    return sp.lambdify(args, [vx_new, vy_new, sp.Abs(c), dT], modules=module, cse=True)


def rk4_step(f, x, y, vx, vy, h, args_a, args_m, args_b):
    """One classic RK4 step of the body state with the generated right-hand side.

    The one statement of the integrator that ``three_mass_2d.simulate`` and the
    optimal-technique transcriptions (NumPy batches and CasADi expressions) all
    use, so the optimiser integrates exactly what the simulator does.

    Parameters
    ----------
    f : callable
        ``f(x, y, vx, vy, *args)`` -> sequence whose items 0, 1 are the body
        accelerations and 3..6 the work rates (e.g. :func:`rhs_function`).
    x, y, vx, vy : float, ndarray or CasADi expression
        State at the start of the step (paper frame).
    h : float or array
        Step, s.
    args_a, args_m, args_b : tuple
        Extra arguments of ``f`` at the step's start, midpoint and end.

    Returns
    -------
    x, y, vx, vy
        State at the end of the step (before any projection).
    dW : list of 4
        Increments of the four work integrals.
    k : tuple of 4
        The stage evaluations ``k1..k4`` (callers record constraint values there).
    """
    k1 = f(x, y, vx, vy, *args_a)
    x2, y2 = x + 0.5 * h * vx, y + 0.5 * h * vy
    vx2, vy2 = vx + 0.5 * h * k1[0], vy + 0.5 * h * k1[1]
    k2 = f(x2, y2, vx2, vy2, *args_m)
    x3, y3 = x + 0.5 * h * vx2, y + 0.5 * h * vy2
    vx3, vy3 = vx + 0.5 * h * k2[0], vy + 0.5 * h * k2[1]
    k3 = f(x3, y3, vx3, vy3, *args_m)
    x4, y4 = x + h * vx3, y + h * vy3
    vx4, vy4 = vx + h * k3[0], vy + h * k3[1]
    k4 = f(x4, y4, vx4, vy4, *args_b)
    h6 = h / 6.0
    dW = [h6 * (k1[3 + i] + 2 * k2[3 + i] + 2 * k3[3 + i] + k4[3 + i]) for i in range(4)]
    return (x + h6 * (vx + 2 * vx2 + 2 * vx3 + vx4), y + h6 * (vy + 2 * vy2 + 2 * vy3 + vy4),
            vx + h6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]), vy + h6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]),
            dW, (k1, k2, k3, k4))
