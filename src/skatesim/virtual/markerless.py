"""A virtual markerless speed skater: 33 keypoints at 150 Hz with known skate forces (Zhu et al.).

:func:`make_markerless_trial` builds the kind of trial Zhu et al.
record with two cameras - the 33 keypoints of Table 1 at 150 Hz - for a skater
whose forces are known, so :mod:`skatesim.models.point_mass_grf` can be
checked against the truth. Frame: x forward, y left, z up, ice at z = 0; SI
units, radians (``docs/conventions.md``).

Design
------
**Strokes.** Strokes alternate (``first_side`` first), each lasting
``T = stroke_time`` (default 0.72 s) with double stances of
``DS = double_stance`` (0.12 s, inside Zhu et al.'s [1/15, 1/5] s), so a foot-on
every ``T - DS``. The trial holds the end of the previous stroke, ``n_strokes``
complete ones (3) and the start of the next one: S = n + 2 strokes,
2.53 s by default (``lead`` 0.25 s, ``tail`` 0.36 s: the trial ends after
the knee's glide minimum of the last stroke, so no knee maximum sits at the
edge). The dynamics are integrated over a longer window (one
full stroke more on each side, strokes -3 .. n+3) so that the steady state
has no edge effects inside the trial and every swing seen in the trial has
both of its ends.

**Truth forces.** Per stroke, ``F / mg = Scale h(tau; t1, F1, t2, F2)`` from
:mod:`skatesim.grf.curves` (10 variables, inside Table 4), ``tau = (t - t_on) /
T``, zero off the ice. Default variables :data:`BASE_PARAMS` for every stroke;
the normal Scale is solved per stroke (1.12 by default). ``shape_noise`` adds a
smooth deviation ``sin²(pi tau) sum_k a_k sin(k pi tau)`` (k = 1..3, fraction of
body weight) that vanishes with slope and curvature at foot-on and foot-off.

**Blade angles** (project conventions, rad). Outward steer (Zhu et al.'s
``theta``; ``psi_l = theta``, ``psi_r = -theta``) per stroke
``theta(tau) = a + b tau + c tau²``; lean ``alpha(tau) = lean_on (1 - tau)^m +
lean_off tau^n`` (defaults -12 deg at foot-on, 45 deg at foot-off, m = 8,
n = 5: the outer-edge touchdown fades early, the medial lean builds at the
push-off, cf. Fig. 3B). Off the ice both angles follow a cubic Hermite from
the foot-off values and slopes to those of the next foot-on (C1 in time).

**COM dynamics.** ``m a = A(psi, alpha, mu) F + F_air(v) - m g e_z`` with
:func:`skatesim.grf.blade.blade_matrix` and
:class:`skatesim.grf.drag.QuadraticDrag` (k), integrated by RK4 at
``1 / (substeps sample_rate)`` (10 x 150 Hz) with forces and angles evaluated
at the RK4 stages, then sampled. Only the forward drag depends on the state,
so y and z are exact quadratures and x is a scalar ODE. Chosen, in this order
(deterministic, no random start):

1. the normal Scale of each stroke, ``vz0`` and the mean height: bounded
   linear least squares (Scale in [0.7, 1.3]) for the flattest COM height
   (the vertical force does not depend on the steer);
2. the steer ``(a, b, c)`` of each stroke and ``vx0``: Gauss-Newton on three
   conditions - the forward speed equals ``speed`` at every sample (the
   propulsion ``(F_N sin alpha + F_L cos alpha) sin theta`` balances drag and
   friction); the blade is set down moving ``touchdown_speed`` across the body
   relative to the COM; the gliding blade reaches ``pushoff_offset`` outside
   the COM at foot-off. Weak pulls toward the median stroke keep strokes that
   only reach into the window in family;
3. ``y0, vy0``: zero mean and no drift of the lateral COM over the trial.

The defaults give 12.0 m/s (within +-0.4 %), a lateral sway of 0.39 m (COM
lateral speed up to 0.85 m/s), a vertical excursion of 1.6 cm, outward steer
0 -> 10 deg over each stroke, normal forces up to 124 % BW and lateral ones
-2 .. 35 % BW. The physics is tight: the lateral impulse that makes the sway
also propels (times sin theta), so a light skater at high speed needs more
steer; implausible requests (steer beyond 20 deg, legs that cannot reach the
skates) raise :class:`~skatesim.errors.ParameterError`.

**Skeleton.** Each frame, the 33 keypoints are built so that
``whole_body_com(points, segment_masses(mass, segments))`` equals the
integrated COM (to 1e-10 m):

* skates: a rigid skate per side (blade front / back 0.4 m apart along the
  heading at the blade's bottom line; ankle, heel, big and little toe on the
  boot, in a plane tilted by the lean about the blade axis, so
  :func:`skatesim.kinematics.pose.pose_angles` returns exactly psi and alpha).
  On the ice the blade centre is at z = 0 and glides along its heading:
  ``x = x_com + forward(tau)``, ``y' = x' tan psi`` (no sideways slip; the
  steer carries it outward relative to the COM). Off the ice the blade is
  lifted by ``swing_height 16 s²(1 - s)²`` (both fronts on the ice again in
  the double stance) and brought back: its velocity relative to the COM at
  foot-off decays with ``retraction_time`` and a quintic takes it to the next
  foot-on with that stroke's glide velocity; across the body the quintic is
  written for its distance to the other (gliding) skate, so the legs never
  cross;
* legs: thigh and shank by two-link inverse kinematics from the hips to the
  ankles (knee pointing forward), lengths from the height (de Leva); the leg is
  most extended just after the foot-off (knee about 155 deg) and flexed at the
  foot-on (about 102 deg);
* trunk (``trunk_angle`` above the horizontal, a skating crouch), head
  looking ahead, arms resting on the back: rigid on the pelvis;
* the mid-hip point is found by a vectorised fixed-point iteration with a
  per-frame secant estimate of dCOM/dP.

Stroke detection (:func:`skatesim.kinematics.strokes.detect_strokes`) on the
noise-free keypoints finds every foot-on at the first sample after the truth
(the blade fronts are level from the landing on) and every foot-off (the knee
maximum) about 4 samples (30 ms at 150 Hz) after the true lift-off: the leg
still extends at about 1.3 m/s when the blade leaves the ice, and a foot
pulled back with a realistic acceleration reaches full extension a little
later (see the tests). The glide's knee flexion after the landing has a
prominence of about 9 deg, below the detector's 11.5 deg.

**Noise.** Gaussian, ``noise`` m per coordinate and keypoint (default 5 mm),
from ``numpy.random.default_rng(seed)``; the shape noise uses an independent
stream spawned from the same seed.

Outputs: the keypoint columns ``NAME_x/_y/_z``, ``true_com_x/_y/_z``, the
truth forces ``skate_l_normal, skate_l_lateral, skate_r_normal,
skate_r_lateral`` (N) and ``skate_l_contact, skate_r_contact`` (0/1), metadata
(discipline, mass, height, sample_rate, frame, units and ``virtual`` with the
truth curve parameters per stroke), and a :class:`MarkerlessTruth`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

import numpy as np
from scipy.interpolate import CubicHermiteSpline
from scipy.optimize import lsq_linear

from ..errors import ParameterError, SkatesimError
from ..grf import curves
from ..grf.blade import FORCE_COLUMNS, blade_matrix, skate_axes
from ..grf.drag import QuadraticDrag
from ..kinematics.keypoints import KEYPOINTS, keypoint_columns
from ..kinematics.segments import segment_masses, whole_body_com
from ..trial import Trial

__all__ = [
    "BASE_PARAMS",
    "MarkerlessPattern",
    "MarkerlessTruth",
    "make_markerless_trial",
]

_DEG = np.pi / 180.0
_E_Z = np.array([0.0, 0.0, 1.0])
#: Largest outward steer (rad) accepted on the ice; Zhu et al. reports 0-10 deg.
_MAX_STEER = 20.0 * _DEG

#: Curve variables of every stroke unless given (fractions, :data:`skatesim.grf.curves.VARIABLES`
#: order: normal t1 F1 t2 F2 Scale, lateral t1 F1 t2 F2 Scale). Inside Table 4, near Table 3's
#: values; the normal Scale is only the starting value of the vertical balance (see the module notes).
BASE_PARAMS = (0.18, 0.95, 0.78, 1.10, 1.00,
               0.12, -0.03, 0.85, 0.50, 0.70)


@dataclass(frozen=True)
class MarkerlessPattern:
    """Timing, technique and posture of the virtual markerless skater.

    Lengths are given for a 1.80 m skater and scaled by ``height / 1.80``
    (except ``swing_height`` and the 0.4 m blade). Angles in rad.

    Parameters
    ----------
    stroke_time : float
        Duration ``T`` of every stroke (foot-on to foot-off), s.
    double_stance : float
        Double-stance duration ``DS`` (both skates on the ice), s; must lie in
        ``[1/15, 1/5]`` s, the detection window of Zhu et al..
    n_strokes : int
        Complete strokes inside the trial. The trial also holds the end of the
        previous stroke and the beginning of the next one (S = n + 2 strokes).
    lead : float
        Time from the trial start to the first complete stroke's foot-on, s,
        in ``(0, T - 2 DS]`` (so the trial starts in a single stance).
    tail : float
        Time from the last complete stroke's foot-off to the trial end, s,
        in ``(0, T - 2 DS)``.
    first_side : {"l", "r"}
        Skate of the first complete stroke.
    speed : float
        Target forward speed, m/s (the steer is solved for it).
    sample_rate : float
        Output rate of the keypoints, Hz (Zhu et al.: 150 Hz).
    substeps : int
        RK4 steps per output sample for the truth (>= 10).
    params : tuple of 10 float
        Curve variables of every stroke (:data:`BASE_PARAMS`, fractions,
        :data:`skatesim.grf.curves.VARIABLES` order, inside Table 4). The
        normal Scale is re-solved per stroke unless the caller fixes it.
    pushoff_offset : float
        Blade centre outside the COM (across the body, on the skate's own
        side) at foot-off, m: how far the skate has glided out.
    touchdown_offset : float
        Blade centre outside the COM at foot-on, m (negative: medial, under
        the body).
    touchdown_speed : float
        Velocity of the blade across the body relative to the COM at foot-on,
        m/s, outward positive (negative: the skate is set down still moving in).
    lean_on, lean_off : float
        Lean (medial positive) at foot-on and foot-off:
        ``alpha(tau) = lean_on (1 - tau)**lean_decay + lean_off tau**lean_power``.
    lean_decay, lean_power : float
        Exponents (>= 1) of the lean profile: the outer-edge touchdown lean
        fades within the glide, the medial lean builds at the push-off.
    forward_on, forward_off : float
        Blade centre ahead of the COM along x at foot-on and foot-off, m
        (linear in the stroke fraction).
    swing_height : float
        Peak height of the swing blade above the ice, m (5-15 cm).
    retraction_time : float
        Decay time of the lifted skate's velocity relative to the COM right
        after foot-off, s (how fast the leg is pulled back in).
    com_height : float
        Mean COM height above the ice as a fraction of body height (a
        skating crouch: about 0.4).
    trunk_angle : float
        Trunk (mid-hip to neck) above the horizontal.
    """

    stroke_time: float = 0.72
    double_stance: float = 0.12
    n_strokes: int = 3
    lead: float = 0.25
    tail: float = 0.36
    first_side: str = "l"
    speed: float = 12.0
    sample_rate: float = 150.0
    substeps: int = 10
    params: tuple = BASE_PARAMS
    pushoff_offset: float = 0.60
    touchdown_offset: float = 0.05
    touchdown_speed: float = -0.3
    lean_on: float = -12.0 * _DEG
    lean_off: float = 45.0 * _DEG
    lean_decay: float = 8.0
    lean_power: float = 5.0
    forward_on: float = 0.05
    forward_off: float = -0.10
    swing_height: float = 0.10
    retraction_time: float = 0.02
    com_height: float = 0.40
    trunk_angle: float = 20.0 * _DEG

    def __post_init__(self) -> None:
        object.__setattr__(self, "params", tuple(float(v) for v in np.ravel(self.params)))
        _check_pattern(self)

    @property
    def step(self) -> float:
        """Time between consecutive foot-ons, ``T - DS``, s."""
        return self.stroke_time - self.double_stance


def _schedule(p: MarkerlessPattern):
    """Strokes k = -3 .. n+3 (trial time): sides, foot-on, foot-off; and the trial end.

    Stroke 1 is the first complete stroke in the trial, 0 the previous one
    (cut by the trial start), n+1 the next one (cut by the trial end); the
    others lie (partly) outside the trial but in the simulated window.
    """
    n = p.n_strokes
    ks = np.arange(-3, n + 4)
    other = "r" if p.first_side == "l" else "l"
    sides = [p.first_side if (k - 1) % 2 == 0 else other for k in ks]
    t_on = p.lead + (ks - 1) * p.step
    t_off = t_on + p.stroke_time
    t_end = p.lead + (n - 1) * p.step + p.stroke_time + p.tail
    return ks, sides, t_on, t_off, t_end


# ----------------------------------------------------------------------------- profiles
def _steer_basis(p: MarkerlessPattern, tau):
    """Basis ``(1, tau, tau**2)`` of the outward steer and its tau-derivative.

    ``theta(tau) = a + b tau + c tau**2`` (rad) with per-stroke ``(a, b, c)``.

    Returns
    -------
    phi, dphi : ndarray, shape (..., 3)
    """
    tau = np.asarray(tau, float)
    one = np.ones_like(tau)
    return np.stack([one, tau, tau * tau], axis=-1), np.stack([0.0 * one, one, 2.0 * tau], axis=-1)


def _steer(p, tau, coef):
    """Outward steer theta (rad) and d theta / d tau for one stroke's coefficients ``(a, b, c)``."""
    phi, dphi = _steer_basis(p, tau)
    return phi @ coef, dphi @ coef


def _lean_base(p: MarkerlessPattern, tau):
    """Lean and its tau-derivative (rad): ``lean_on (1 - tau)**lean_decay + lean_off tau**lean_power``.

    The outer-edge touchdown lean decays quickly (the skate is flat under the
    body in the glide), the medial lean builds late, at the push-off.
    """
    tau = np.clip(np.asarray(tau, float), 0.0, 1.0)
    m, n = p.lean_decay, p.lean_power
    return (p.lean_on * (1.0 - tau) ** m + p.lean_off * tau ** n,
            -m * p.lean_on * (1.0 - tau) ** (m - 1.0) + n * p.lean_off * tau ** (n - 1.0))


def _hermite(s, y0, m0, y1, m1):
    """Cubic Hermite on s in [0, 1] (m0, m1 are slopes per unit s)."""
    s2, s3 = s * s, s * s * s
    return ((2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * m0
            + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * m1)


def _side_angles(p, t, side, sides, t_on, t_off, gains):
    """Outward steer theta (rad), lean alpha (rad) and stroke index (-1 off the ice) of one skate.

    On the ice the profiles of the stroke fraction; off the ice a cubic
    Hermite from the foot-off values and slopes to those of the next foot-on,
    so both angles are C1 in time.
    """
    t = np.asarray(t, float)
    T = p.stroke_time
    theta = np.full(t.shape, np.nan)
    alpha = np.full(t.shape, np.nan)
    which = np.full(t.shape, -1, dtype=int)
    own = [j for j, s in enumerate(sides) if s == side]
    eps = 1e-9  # s: grid times that round just past a foot-on / foot-off still count
    for j in own:
        m = (t >= t_on[j] - eps) & (t <= t_off[j] + eps)
        tau = np.clip((t[m] - t_on[j]) / T, 0.0, 1.0)
        theta[m] = _steer(p, tau, gains[j])[0]
        alpha[m] = _lean_base(p, tau)[0]
        which[m] = j
    for j1, j2 in zip(own[:-1], own[1:]):
        m = (t > t_off[j1]) & (t < t_on[j2])
        D = t_on[j2] - t_off[j1]
        s = (t[m] - t_off[j1]) / D
        th1, dth1 = _steer(p, 1.0, gains[j1])
        th2, dth2 = _steer(p, 0.0, gains[j2])
        theta[m] = _hermite(s, th1, dth1 * D / T, th2, dth2 * D / T)
        a1, da1 = _lean_base(p, 1.0)
        a2, da2 = _lean_base(p, 0.0)
        alpha[m] = _hermite(s, a1, da1 * D / T, a2, da2 * D / T)
    if np.isnan(theta).any():  # pragma: no cover - the schedule covers the window by construction
        raise SkatesimError(f"internal error: skate {side} has no stance or swing at some times")
    return theta, alpha, which


def _angles(p, t, sched, gains):
    """(psi_l, alpha_l, psi_r, alpha_r) in the project convention, each shape (n,)."""
    _, sides, t_on, t_off, _ = sched
    th_l, a_l, _ = _side_angles(p, t, "l", sides, t_on, t_off, gains)
    th_r, a_r, _ = _side_angles(p, t, "r", sides, t_on, t_off, gains)
    return th_l, a_l, -th_r, a_r  # outward steer: psi_l = theta, psi_r = -theta


# ----------------------------------------------------------------------------- forces
def _deviation(tau, coef):
    """Smooth shape deviation (fraction of BW), 0 with zero slope and curvature at tau = 0 and 1."""
    w = np.sin(np.pi * tau) ** 2
    return w * sum(c * np.sin((i + 1) * np.pi * tau) for i, c in enumerate(coef))


def _curve_parts(p, t, sched, params, dev):
    """Per stroke: sample mask, normal shape at unit Scale, lateral force and normal deviation.

    Returns a list of ``(j, col, mask, h_normal, lateral, dev_normal)``; forces
    in fractions of body weight (lateral with its Scale and deviation applied).
    """
    _, sides, t_on, t_off, _ = sched
    out = []
    for j, side in enumerate(sides):
        m = (t >= t_on[j]) & (t <= t_off[j])
        if not m.any():
            continue
        tau = (t[m] - t_on[j]) / p.stroke_time
        q = params[j]
        h_n = curves.shape("normal", tau, *q[0:4])
        lat = q[9] * curves.shape("lateral", tau, *q[5:9]) + _deviation(tau, dev[j, 1])
        out.append((j, 0 if side == "l" else 2, m, h_n, lat, _deviation(tau, dev[j, 0])))
    return out


def _forces(n, parts, scales):
    """(n, 4) forces in fractions of BW from :func:`_curve_parts` and the normal Scales."""
    F = np.zeros((n, 4))
    for j, col, m, h_n, lat, d_n in parts:
        F[m, col] += scales[j] * h_n + d_n
        F[m, col + 1] += lat
    return F


# ----------------------------------------------------------------------------- integration
def _quadrature(a2, h):
    """RK4 for ``p'' = a(t)`` with a state-free right-hand side (Simpson in effect).

    Parameters
    ----------
    a2 : ndarray, shape (2M+1, ...)
        Acceleration at the grid points and half steps, ``t_a + j h / 2``.
    h : float
        Step, s.

    Returns
    -------
    p, v : ndarray, shape (M+1, ...)
        From ``p(t_a) = v(t_a) = 0``.
    """
    an, ah = a2[0::2], a2[1::2]
    dv = h / 6.0 * (an[:-1] + 4.0 * ah + an[1:])
    v = np.concatenate([np.zeros_like(an[:1]), np.cumsum(dv, axis=0)])
    dp = h * v[:-1] + h * h / 6.0 * (an[:-1] + 2.0 * ah)
    return np.concatenate([np.zeros_like(an[:1]), np.cumsum(dp, axis=0)]), v


def _forward_rk4(ax2, h, v0, kappa):
    """RK4 of ``v' = a_x(t) - kappa v |v|``, ``x' = v`` from x = 0 (pure floats: a fast loop).

    Returns
    -------
    x, v : ndarray, shape (M+1,)
    """
    a = ax2.tolist()
    M = (len(a) - 1) // 2
    xs = [0.0] * (M + 1)
    vs = [0.0] * (M + 1)
    x, v = 0.0, float(v0)
    vs[0] = v
    h2, h6 = 0.5 * h, h / 6.0
    for i in range(M):
        a0, a1, a2 = a[2 * i], a[2 * i + 1], a[2 * i + 2]
        k1 = a0 - kappa * v * abs(v)
        w = v + h2 * k1
        k2 = a1 - kappa * w * abs(w)
        w = v + h2 * k2
        k3 = a1 - kappa * w * abs(w)
        w = v + h * k3
        k4 = a2 - kappa * w * abs(w)
        x += h * v + h * h6 * (k1 + k2 + k3)
        v += h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        xs[i + 1] = x
        vs[i + 1] = v
    return np.array(xs), np.array(vs)


# ----------------------------------------------------------------------------- the COM motion
@dataclass
class _Motion:
    """Solved COM motion on the fine grid of the extended window (internal)."""

    sched: tuple
    h: float
    t2: np.ndarray          # (2M+1,) grid and half steps
    i_s: np.ndarray         # grid index of every output sample of the window
    t_s: np.ndarray         # (n,) output sample times of the window
    n_a: int                # index of the trial start in t_s
    pos: np.ndarray         # (M+1, 3)
    vel: np.ndarray         # (M+1, 3)
    acc: np.ndarray         # (M+1, 3)
    gains: np.ndarray       # (K, 3) steer coefficients (a, b, c) per stroke
    scales: np.ndarray      # (K,) normal Scales
    params: np.ndarray      # (K, 10)
    dev: np.ndarray         # (K, 2, 3)
    info: dict = field(default_factory=dict)


def _reg_rows(n_unknown, idx, weight, ref):
    R = np.zeros((len(idx), n_unknown))
    R[np.arange(len(idx)), idx] = weight
    return R, weight * np.asarray(ref, float)


def _solve_motion(p: MarkerlessPattern, mass, g, mu, k, params, free, dev, height) -> _Motion:
    """Integrate the COM under the truth forces, choosing Scales, steer gains and the initial state.

    1. vertical: the normal Scale of every free stroke, ``vz0`` and the mean
       height by bounded linear least squares (z is linear in the Scales and
       does not depend on the steer), flattest ``z`` over the window;
    2. forward: the steer gain of every stroke and ``vx0`` by Gauss-Newton on
       ``vx - speed`` at the samples (the drag makes it non-linear);
    3. lateral: ``y0, vy0`` by linear least squares, zero mean and no drift
       of ``y`` over the trial.

    Weak pulls toward the median of the interior strokes keep strokes that
    barely reach into the window (their data do not determine them) in family.
    """
    sched = _schedule(p)
    ks, sides, t_on, t_off, t_end = sched
    K = len(ks)
    rate = p.sample_rate
    hs = 1.0 / rate
    h = hs / p.substeps
    # The window runs from the foot-on of stroke -2 (or just after) to the foot-off of stroke
    # n+2: a full stroke beyond each stroke seen in the trial, so the solved steady state has
    # no edge effects inside the trial (strokes -3 and n+3 only reach into the window).
    n_a = int(np.floor(-t_on[ks == -2][0] * rate + 1e-9))
    n_b = int(np.floor(t_off[ks == p.n_strokes + 2][0] * rate + 1e-9))
    n_s = n_a + n_b
    M = n_s * p.substeps
    t_a = -n_a * hs
    t2 = t_a + 0.5 * h * np.arange(2 * M + 1)
    i_s = np.arange(n_s + 1) * p.substeps
    t_s = t_a + hs * np.arange(n_s + 1)
    tg = t2[0::2]
    kappa = k / mass
    # stance inside the window (the foot-on / -off may fall up to one sample outside it)
    interior = np.array([(t_on[j] >= t_a - hs) and (t_off[j] <= t_s[-1] + hs) for j in range(K)])

    parts = _curve_parts(p, t2, sched, params, dev)
    scales = params[:, 4].copy()
    gains = np.tile([3.0 * _DEG, 5.0 * _DEG, 0.0], (K, 1))   # the vertical does not depend on it

    # 1. vertical: e_n,z = cos(alpha) and e_l,z = -sin(alpha) do not depend on the steer
    ang = _angles(p, t2, sched, gains)
    A = blade_matrix(*ang, mu)
    fixed_scales = np.where(free, 0.0, scales)
    a_const = g * np.einsum("nij,nj->ni", A, _forces(len(t2), parts, fixed_scales)) - g * _E_Z
    basis = np.zeros((len(t2), K))
    for j, col, m, h_n, _, _ in parts:
        if free[j]:
            basis[m, j] = g * h_n * A[m, 2, col]
    fj = np.flatnonzero(free)
    pz_c, _ = _quadrature(a_const[:, 2], h)
    pz_b, _ = _quadrature(basis[:, fj], h)
    if fj.size:
        lo, hi = curves.TABLE4["normal"]["scale"]
        design = np.column_stack([pz_b[i_s], t_s - t_a, np.ones_like(t_s)])
        rhs = -pz_c[i_s]
        ref = np.full(fj.size, 1.0)
        w = 1e-3 * np.sqrt(len(t_s))
        for _ in range(2):
            R, r = _reg_rows(design.shape[1], np.arange(fj.size), w, ref)
            sol = lsq_linear(np.vstack([design, R]), np.concatenate([rhs, r]),
                             bounds=(np.r_[np.full(fj.size, lo), -np.inf, -np.inf],
                                     np.r_[np.full(fj.size, hi), np.inf, np.inf]),
                             method="bvls", tol=1e-14)
            inner = interior[fj]
            ref = np.full(fj.size, np.median(sol.x[:fj.size][inner]) if inner.any() else 1.0)
        scales[fj] = sol.x[:fj.size]
        vz0, z0 = sol.x[fj.size:]
    else:
        sol = np.linalg.lstsq(np.column_stack([t_s - t_a, np.ones_like(t_s)]), -pz_c[i_s], rcond=None)
        vz0, z0 = sol[0]
    params = params.copy()
    params[:, 4] = scales
    F2 = _forces(len(t2), parts, scales)          # fractions of BW, (2M+1, 4)

    # 2. steer: per stroke (a, b, c) for a steady speed, a smooth touchdown and the push-off offset
    NC = 3
    per = []
    for j, col, m, _, _, _ in parts:
        tau = (t2[m] - t_on[j]) / p.stroke_time
        phi = _steer_basis(p, tau)[0]
        al = _lean_base(p, tau)[0]
        FN, FL = F2[m, col], F2[m, col + 1]
        per.append((j, m, phi, FN * np.sin(al) + FL * np.cos(al), FN))

    def forward(c):
        """a_x (2M+1,) and its derivative with respect to the steer coefficients (2M+1, NC K)."""
        ax = np.zeros(len(t2))
        dax = np.zeros((len(t2), NC * K))
        for j, m, phi, H, FN in per:
            th = phi @ c[j]
            ax[m] += g * (H * np.sin(th) - mu * FN * np.cos(th))
            d = g * (H * np.cos(th) + mu * FN * np.sin(th))
            dax[m, NC * j:NC * j + NC] += d[:, None] * phi
        return ax, dax

    def lateral(c):
        A = blade_matrix(*_angles(p, t2, sched, c), mu)
        a_ice = g * np.einsum("nij,nj->ni", A, F2) - g * _E_Z
        py, vy = _quadrature(a_ice[:, 1], h)
        ts = t_s[n_a:] - t_a
        (y0, vy0), *_ = np.linalg.lstsq(np.column_stack([np.ones_like(ts), ts]), -py[i_s][n_a:], rcond=None)
        return a_ice, y0 + vy0 * (tg - t_a) + py, vy0 + vy, (y0, vy0)

    du = (p.forward_off - p.forward_on) / p.stroke_time
    sgn = np.array([1.0 if s == "l" else -1.0 for s in sides])
    # Strokes whose whole stance lies in the window carry the push-off condition (Simpson
    # weights over the stance), those whose foot-on does the touchdown condition.
    quad = {}
    for j in np.flatnonzero(interior):
        nq = int(np.ceil(p.stroke_time / h))
        tq = np.linspace(t_on[j], t_off[j], 2 * nq + 1)
        wq = np.zeros(2 * nq + 1)
        wq[0:-1:2] += 1.0
        wq[1::2] += 4.0
        wq[2::2] += 1.0
        quad[j] = (tq, wq * (tq[2] - tq[0]) / 6.0, _steer_basis(p, (tq - t_on[j]) / p.stroke_time)[0])
    touch = [j for j in range(K) if t_a <= t_on[j] <= tg[-1]]

    V = p.speed
    coef = np.tile([3.0 * _DEG, 5.0 * _DEG, 0.0], (K, 1))
    vx0 = V
    ref = coef[0].copy()
    n_data = len(t_s)
    w_reg = 1e-3 * np.sqrt(n_data)
    w_geo = 30.0 * np.sqrt(n_data)   # the kinematic conditions are met (nearly) exactly
    iterations = []
    for sweep in range(2):
        for it in range(40):
            ax2, dax2 = forward(coef)
            _, vx = _forward_rk4(ax2, h, vx0, kappa)
            # Linearised drag: dv' = da - 2 kappa |v| dv, solved with its integrating factor.
            damp = 2.0 * kappa * np.abs(vx)
            E = np.exp(-np.concatenate([[0.0], np.cumsum(0.5 * (damp[1:] + damp[:-1]) * h)]))
            gq = dax2[0::2] / E[:, None]
            cum = np.concatenate([np.zeros((1, NC * K)), np.cumsum(0.5 * (gq[1:] + gq[:-1]) * h, axis=0)])
            rows = [np.column_stack([(E[:, None] * cum)[i_s], E[i_s]])]
            res = [vx[i_s] - V]
            # The lateral COM motion depends on the steer only through cos(psi) and the
            # friction: it is held fixed within a Gauss-Newton step.
            _, y, vy, _ = lateral(coef)
            ys = CubicHermiteSpline(tg, y, vy)
            vys = CubicHermiteSpline(tg, vy, np.gradient(vy, h))
            vxs = CubicHermiteSpline(tg, vx, ax2[0::2] - kappa * vx * np.abs(vx))
            for j, (tq, wq, phi) in quad.items():
                # push-off: blade centre pushoff_offset outside the COM at foot-off
                th = phi @ coef[j]
                cx = vxs(tq) + du
                reach = wq @ (cx * np.tan(th))
                d_reach = (wq * cx / np.cos(th) ** 2) @ phi
                shift = sgn[j] * (ys(t_off[j]) - ys(t_on[j]))
                row = np.zeros(NC * K + 1)
                row[NC * j:NC * j + NC] = w_geo * d_reach
                rows.append(row[None])
                res.append([w_geo * (p.touchdown_offset + reach - shift - p.pushoff_offset)])
            for j in touch:
                # foot-on: blade set down moving across the body at touchdown_speed (outward +)
                cx = float(vxs(t_on[j])) + du
                th = coef[j, 0]
                row = np.zeros(NC * K + 1)
                row[NC * j] = w_geo * cx / np.cos(th) ** 2
                rows.append(row[None])
                res.append([w_geo * (cx * np.tan(th) - sgn[j] * float(vys(t_on[j])) - p.touchdown_speed)])
            R = np.zeros((NC * K, NC * K + 1))
            R[:, :NC * K] = w_reg * np.eye(NC * K)
            rows.append(R)
            res.append(w_reg * (coef - ref).ravel())
            step = np.linalg.lstsq(np.vstack(rows), -np.concatenate(res), rcond=None)[0]
            coef = coef + step[:NC * K].reshape(K, NC)
            vx0 = vx0 + step[NC * K]
            if np.max(np.abs(step)) < 1e-10:
                break
        iterations.append(it + 1)
        ref = np.median(coef[interior], axis=0)
    gains = coef
    ax2, _ = forward(coef)
    x, vx = _forward_rk4(ax2, h, vx0, kappa)

    # 3. lateral, with the final angles
    a_ice, y, vy, (y0, vy0) = lateral(coef)
    pz, vz_ = _quadrature(a_ice[:, 2], h)

    pos = np.column_stack([x - x[i_s[n_a]], y, z0 + vz0 * (tg - t_a) + pz + p.com_height * height])
    vel = np.column_stack([vx, vy, vz0 + vz_])
    drag = QuadraticDrag(k)(vel)
    acc = a_ice[0::2] + drag / mass
    info = {"vx0": float(vx0), "vy0": float(vy0), "vz0": float(vz0), "gauss_newton_iterations": iterations}
    return _Motion(sched=sched, h=h, t2=t2, i_s=i_s, t_s=t_s, n_a=n_a, pos=pos, vel=vel, acc=acc,
                   gains=gains, scales=scales, params=params, dev=dev, info=info)


# ----------------------------------------------------------------------------- skeleton
@dataclass(frozen=True)
class _Body:
    """Segment lengths (m) from the body height (de Leva 1996 proportions, rounded)."""

    height: float

    @property
    def thigh(self) -> float:      # hip joint centre to knee
        return 0.245 * self.height

    @property
    def shank(self) -> float:      # knee to ankle
        return 0.246 * self.height

    @property
    def hip_half(self) -> float:   # half the distance between the hip joint centres
        return 0.0475 * self.height

    @property
    def trunk(self) -> float:      # mid-hip to neck
        return 0.28 * self.height

    @property
    def shoulder_half(self) -> float:
        return 0.105 * self.height

    @property
    def upper_arm(self) -> float:
        return 0.186 * self.height

    @property
    def forearm(self) -> float:
        return 0.146 * self.height

    @property
    def neck_head(self) -> float:  # neck to the head point
        return 0.07 * self.height


#: Skate-fixed points (along the blade e_f, medial e_l, skate-up e_n; m, for a 1.80 m skater
#: except the blade): the blade bottom line is the ice contact, the foot sits on the boot sole.
_SKATE_POINTS = {
    "blade_front": (0.20, 0.0, 0.0),
    "blade_back": (-0.20, 0.0, 0.0),
    "ankle": (-0.05, 0.0, 0.14),
    "heel": (-0.11, 0.0, 0.08),
    "big_toe": (0.12, 0.03, 0.08),
    "little_toe": (0.10, -0.035, 0.08),
}


def _skate_points(c, psi, alpha, side, scale):
    """Blade, ankle and foot points of one skate, each (N, 3), from its blade centre and angles."""
    e_f, e_n, e_l = skate_axes(psi, alpha, side)
    out = {}
    for name, (f, l, n) in _SKATE_POINTS.items():
        s = 1.0 if name.startswith("blade") else scale
        out[name] = c + s * (f * e_f + l * e_l + n * e_n)
    return out


def _two_link(root, tip, l_root, l_tip, hint):
    """Middle joint of a two-link chain (knee, elbow) by inverse kinematics.

    Parameters
    ----------
    root, tip : ndarray, shape (N, 3)
        Hip and ankle (or shoulder and wrist), m.
    l_root, l_tip : float
        Link lengths root-joint and joint-tip, m.
    hint : ndarray, shape (N, 3) or (3,)
        Direction the joint points to (knee forward, elbow up).

    Returns
    -------
    joint : ndarray, shape (N, 3)
    reach : ndarray, shape (N,)
        ``|root - tip| / (l_root + l_tip)``; > 1 means out of reach (then the
        chain is drawn straight).
    """
    d_vec = root - tip
    d = np.linalg.norm(d_vec, axis=-1)
    u = d_vec / d[:, None]
    reach = d / (l_root + l_tip)
    dc = np.clip(d, abs(l_root - l_tip) + 1e-9, l_root + l_tip)
    a = (l_tip ** 2 - l_root ** 2 + dc ** 2) / (2.0 * dc)
    b = np.sqrt(np.maximum(l_tip ** 2 - a ** 2, 0.0))
    hint = np.broadcast_to(hint, root.shape)
    w = hint - np.sum(hint * u, axis=-1)[:, None] * u
    w /= np.linalg.norm(w, axis=-1)[:, None]
    return tip + a[:, None] * u + b[:, None] * w, reach


def _upper_body(P, body: _Body, trunk_angle):
    """Keypoints rigidly attached to the pelvis (mid-hip point P, (N, 3)): trunk, head, arms, hips."""
    n = len(P)
    cb, sb = np.cos(trunk_angle), np.sin(trunk_angle)
    t_hat = np.array([cb, 0.0, sb])            # mid-hip -> neck
    n_hat = np.array([-sb, 0.0, cb])           # back normal (up, out of the back)
    y_hat = np.array([0.0, 1.0, 0.0])
    x_hat = np.array([1.0, 0.0, 0.0])
    z_hat = np.array([0.0, 0.0, 1.0])
    s = body.height / 1.80
    kp = {}
    kp["l_hip"] = P + body.hip_half * y_hat
    kp["r_hip"] = P - body.hip_half * y_hat
    neck = P + body.trunk * t_hat
    kp["neck"] = neck
    # Head raised to look ahead (about 45 deg above the horizontal from the neck).
    head = neck + body.neck_head * (np.cos(np.pi / 4) * x_hat + np.sin(np.pi / 4) * z_hat)
    kp["head"] = head
    kp["nose"] = head + s * (0.095 * x_hat - 0.01 * z_hat)
    for side, sg in (("l", 1.0), ("r", -1.0)):
        kp[f"{side}_eye"] = head + s * (0.075 * x_hat + 0.025 * z_hat + sg * 0.032 * y_hat)
        kp[f"{side}_ear"] = head + s * (-0.005 * x_hat + sg * 0.075 * y_hat)
        sh = neck - 0.02 * s * t_hat + sg * body.shoulder_half * y_hat
        kp[f"{side}_shoulder"] = sh
        # Arms on the back (a common straight-line posture): hands on the lower back.
        wrist = P + s * (0.15 * t_hat + 0.09 * n_hat + sg * 0.03 * y_hat)
        elbow, reach = _two_link(sh, wrist, body.upper_arm, body.forearm, n_hat + 0.6 * sg * y_hat)
        kp[f"{side}_elbow"] = elbow
        kp[f"{side}_wrist"] = wrist
        hand = (wrist - elbow) / np.linalg.norm(wrist - elbow, axis=-1)[:, None]
        kp[f"{side}_thumb"] = wrist + s * (0.05 * hand + 0.02 * n_hat)
        kp[f"{side}_little_finger"] = wrist + s * (0.07 * hand - 0.01 * n_hat)
    assert all(v.shape == (n, 3) for v in kp.values())
    return kp


def _quintic(t, T, p0, v0, a0, p1, v1, a1):
    """Quintic with position, velocity and acceleration given at s = 0 and s = T (per column)."""
    M = np.array([[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 2, 0, 0, 0],
                  [1, T, T ** 2, T ** 3, T ** 4, T ** 5], [0, 1, 2 * T, 3 * T ** 2, 4 * T ** 3, 5 * T ** 4],
                  [0, 0, 2, 6 * T, 12 * T ** 2, 20 * T ** 3]], float)
    c = np.linalg.solve(M, np.array([p0, v0, a0, p1, v1, a1], float))
    powers = np.asarray(t, float)[:, None] ** np.arange(6)
    return (powers @ c).reshape(len(powers), -1)


def _skate_tracks(p: MarkerlessPattern, mo: _Motion, t, scale):
    """Blade centre, steer, lean and contact of both skates at the trial times `t`.

    Returns
    -------
    dict side -> {"c": (N, 3), "psi": (N,), "alpha": (N,), "on": (N,) bool}
    """
    ks, sides, t_on, t_off, _ = mo.sched
    T = p.stroke_time
    tg = mo.t2[0::2]
    t_b = tg[-1]
    pos_s = CubicHermiteSpline(tg, mo.pos, mo.vel, axis=0)
    vel_s = CubicHermiteSpline(tg, mo.vel, mo.acc, axis=0)
    du = (p.forward_off - p.forward_on) / T      # skate velocity along x relative to the COM, m/s
    sgn = {"l": 1.0, "r": -1.0}                   # outward = +y for the left skate, -y for the right

    # Stance: the blade centre glides along its heading, c_y' = c_x' tan(psi) (no sideways slip).
    stance = {}
    for j in range(1, len(ks)):
        t1 = min(t_off[j], t_b)
        if t1 <= t_on[j]:
            stance[j] = None
            continue
        nq = max(8, int(np.ceil((t1 - t_on[j]) / mo.h)))
        tq = np.linspace(t_on[j], t1, 2 * nq + 1)
        psi = sgn[sides[j]] * _steer(p, (tq - t_on[j]) / T, mo.gains[j])[0]
        cx_dot = vel_s(tq)[:, 0] + du
        cy_dot = cx_dot * np.tan(psi)
        hq = tq[2] - tq[0]
        steps = hq / 6.0 * (cy_dot[0:-1:2] + 4.0 * cy_dot[1::2] + cy_dot[2::2])   # Simpson
        y_on = pos_s(t_on[j])[1] + sgn[sides[j]] * p.touchdown_offset
        nodes = tq[0::2]
        cy = y_on + np.concatenate([[0.0], np.cumsum(steps)])
        stance[j] = CubicHermiteSpline(nodes, cy, cy_dot[0::2])

    def blade(j, tt):
        """Blade centre (n, 3) and velocity (n, 3) of stroke j on the ice at times tt."""
        tt = np.atleast_1d(np.asarray(tt, float))
        tau = (tt - t_on[j]) / T
        cx = pos_s(tt)[:, 0] + p.forward_on + (p.forward_off - p.forward_on) * tau
        cy = stance[j](tt)
        vx = vel_s(tt)[:, 0] + du
        vy = stance[j](tt, 1)
        z = np.zeros_like(tt)
        return np.column_stack([cx, cy, z]), np.column_stack([vx, vy, z])

    out = {}
    for side in ("l", "r"):
        theta, alpha, which = _side_angles(p, t, side, sides, t_on, t_off, mo.gains)
        psi = sgn[side] * theta
        c = np.full((len(t), 3), np.nan)
        for j in set(which.tolist()) - {-1}:
            m = which == j
            c[m] = blade(j, t[m])[0]
        own = [j for j, s in enumerate(sides) if s == side]
        for j1, j2 in zip(own[:-1], own[1:]):
            m = (t > t_off[j1]) & (t < t_on[j2])
            if not m.any():
                continue
            ta, tb = t_off[j1], t_on[j2]
            D = tb - ta
            c0, w0 = blade(j1, ta)
            c1, w1 = blade(j2, tb)
            r0 = c0[0, :2] - pos_s(ta)[:2]
            v0 = w0[0, :2] - vel_s(ta)[:2]
            r1 = c1[0, :2] - pos_s(tb)[:2]
            v1 = w1[0, :2] - vel_s(tb)[:2]
            s = t[m] - ta
            # The lifted skate is pulled back right away: the part of its relative velocity at
            # foot-off decays as exp(-s / retraction_time), so the leg is most extended just after
            # the foot-off; a quintic that starts at rest then brings it to its next foot-on with
            # the glide velocity. Forward: relative to the COM. Across: the distance to the other
            # skate (on the ice all through the swing, stroke j1 + 1), so the recovering skate
            # comes back beside the gliding one and never crosses it.
            jm = j1 + 1

            def other(tt, jm=jm):
                """Lateral position, velocity, acceleration of the gliding skate relative to the COM."""
                tt = np.atleast_1d(tt)
                return (stance[jm](tt) - pos_s(tt)[:, 1], stance[jm](tt, 1) - vel_s(tt)[:, 1],
                        stance[jm](tt, 2) - vel_s(tt, 1)[:, 1])

            (o0,), (od0,), _ = other(ta)
            (o1,), (od1,), (odd1,) = other(tb)
            q0 = np.array([r0[0], r0[1] - o0])
            qd0 = np.array([v0[0], v0[1] - od0])
            q1 = np.array([r1[0], r1[1] - o1])
            qd1 = np.array([v1[0], v1[1] - od1])
            qdd1 = np.array([0.0, -odd1])
            tr = p.retraction_time
            ex = np.exp(-s / tr)
            exD = np.exp(-D / tr)
            q = np.empty((len(s), 2))
            for a in range(2):
                e_s = qd0[a] * tr * (1.0 - ex)
                end, vend = q1[a] - qd0[a] * tr * (1.0 - exD), qd1[a] - qd0[a] * exD
                # start accelerating toward the landing as a cubic from rest would
                a_start = (6.0 * (end - q0[a]) - 2.0 * vend * D) / D ** 2
                base = _quintic(s, D, q0[a], 0.0, a_start, end, vend, qdd1[a] + qd0[a] * exD / tr)[:, 0]
                q[:, a] = base + e_s
            rel = np.column_stack([q[:, 0], other(t[m])[0] + q[:, 1]])
            sig = s / D
            z = p.swing_height * 16.0 * sig ** 2 * (1.0 - sig) ** 2
            c[m] = np.column_stack([pos_s(t[m])[:, :2] + rel, z])
        if np.isnan(c).any():  # pragma: no cover - covered by construction
            raise SkatesimError(f"internal error: no track for skate {side} at some trial times")
        out[side] = {"c": c, "psi": psi, "alpha": alpha, "on": which >= 0}
    return out


def _skeleton(p: MarkerlessPattern, com, tracks, body: _Body, masses, *, tol=1e-10, max_iter=40, check=True):
    """All 33 keypoints (N, 33, 3) whose Table-5 COM equals `com` (N, 3).

    The skates are given (tracks); the legs follow from the hips by two-link
    inverse kinematics; trunk, head and arms are rigid on the pelvis. The
    mid-hip point is found by a fixed-point iteration ``P += (com - COM(P)) / J``
    with a per-frame secant estimate of ``J = dCOM/dP`` (about 0.8: the
    skates and part of the shanks do not move with the pelvis).
    """
    scale = body.height / 1.80
    feet = {s: _skate_points(tracks[s]["c"], tracks[s]["psi"], tracks[s]["alpha"], s, scale)
            for s in ("l", "r")}
    knee_hint = {s: np.array([1.0, 0.2 * (1.0 if s == "l" else -1.0), 0.0]) for s in ("l", "r")}

    def build(P):
        kp = _upper_body(P, body, p.trunk_angle)
        reach = {}
        for s in ("l", "r"):
            f = feet[s]
            for name in ("blade_front", "blade_back", "ankle", "heel", "big_toe", "little_toe"):
                kp[f"{s}_{name}"] = f[name]
            kp[f"{s}_knee"], reach[s] = _two_link(kp[f"{s}_hip"], f["ankle"], body.thigh, body.shank,
                                                   knee_hint[s])
        pts = np.stack([kp[k] for k in KEYPOINTS], axis=1)
        return pts, reach

    P = com.copy()
    J = np.full(com.shape, 0.8)
    pts, reach = build(P)
    c = whole_body_com(pts, masses)
    for _ in range(max_iter):
        err = com - c
        if np.max(np.abs(err)) < tol:
            break
        dP = err / J
        P = P + dP
        pts, reach = build(P)
        c_new = whole_body_com(pts, masses)
        with np.errstate(divide="ignore", invalid="ignore"):
            sec = (c_new - c) / dP
        J = np.where(np.abs(dP) > 1e-12, np.clip(sec, 0.3, 1.5), J)
        c = c_new
    err = float(np.max(np.abs(com - c)))
    if err > 1e-7:  # pragma: no cover - a diagnostic
        raise SkatesimError(f"skeleton COM did not converge to the dynamics COM ({err:.3g} m)")
    worst = max(float(r.max()) for r in reach.values())
    if check and worst > 1.0:
        side = max(reach, key=lambda s: reach[s].max())
        i = int(np.argmax(reach[side]))
        raise ParameterError(
            f"the {'left' if side == 'l' else 'right'} leg cannot reach its skate at sample {i}: the "
            f"hip-ankle distance is {worst:.3f} x (thigh + shank) (COM height {com[i, 2]:.3f} m, "
            f"from {com[:, 2].min():.3f} to {com[:, 2].max():.3f} m over the trial). Lower com_height or "
            "pushoff_offset, or keep the COM level (normal Scales, solve_scale=True)"
        )
    return pts, P, reach


# ----------------------------------------------------------------------------- public API
@dataclass(frozen=True)
class MarkerlessTruth:
    """What a virtual markerless trial was made from (all at the trial's sample times).

    Attributes
    ----------
    time : ndarray, shape (N,)
        s, the trial's time base.
    com, vel, acc : ndarray, shape (N, 3)
        Whole-body COM position (m), velocity (m/s) and acceleration (m/s²)
        of the fine-step RK4 solution; ``acc`` is the right-hand side
        ``(A F + F_air) / m - g e_z`` at the samples.
    forces : ndarray, shape (N, 4)
        Skate forces (N) in :data:`skatesim.grf.blade.FORCE_COLUMNS` order.
    contact : ndarray, shape (N, 2)
        0/1, left and right skate on the ice.
    strokes : tuple of skatesim.grf.curves.Stroke
        The S strokes inside the trial. The first and last are cut by the
        trial's ends: their ``t_on`` (first) / ``t_off`` (last) is the trial
        start / end, ``curve_on`` / ``curve_off`` the true foot-on / foot-off
        outside the trial, so ``curves.curve_values(curves.stroke_layout(time,
        strokes), params, N) * m g`` gives ``forces`` (without shape noise).
    params : ndarray, shape (S, 10)
        Curve variables per stroke (fractions, :data:`curves.VARIABLES`).
    steer, lean : ndarray, shape (N, 2)
        Blade heading ``psi`` and lean ``alpha`` (rad, project conventions),
        left and right (also as the dict :attr:`angles`).
    blades : ndarray, shape (N, 2, 3)
        Blade centres (m), left and right.
    keypoints : ndarray, shape (N, 33, 3)
        The noise-free keypoints (m), :data:`~skatesim.kinematics.keypoints.KEYPOINTS` order.
    steer_coefficients : ndarray, shape (S, 3)
        Per stroke ``(a, b, c)`` of ``theta(tau) = a + b tau + c tau**2`` (rad, outward).
    mass, height, mu, k, g : float
        kg, m, -, N s²/m², m/s².
    summary : dict
        The truth motion's numbers (speed, sway, vertical excursion, double
        stances, force ranges in % BW, knee angles, ...).
    """

    time: np.ndarray
    com: np.ndarray
    vel: np.ndarray
    acc: np.ndarray
    forces: np.ndarray
    contact: np.ndarray
    strokes: tuple
    params: np.ndarray
    steer: np.ndarray
    lean: np.ndarray
    blades: np.ndarray
    keypoints: np.ndarray
    steer_coefficients: np.ndarray
    mass: float
    height: float
    mu: float
    k: float
    g: float
    summary: dict = field(default_factory=dict)

    @property
    def angles(self) -> dict:
        """dict of str to ndarray (N,): ``skate_{l,r}_steer`` and ``skate_{l,r}_lean`` (rad)."""
        return {"skate_l_steer": self.steer[:, 0], "skate_l_lean": self.lean[:, 0],
                "skate_r_steer": self.steer[:, 1], "skate_r_lean": self.lean[:, 1]}


def _positive(name, value):
    if not (isinstance(value, (int, float)) and not isinstance(value, bool) and np.isfinite(value)
            and value > 0):
        raise ParameterError(f"{name} must be a positive number, got {value!r}")


def _check_pattern(p: MarkerlessPattern) -> None:
    for name in ("stroke_time", "double_stance", "lead", "tail", "speed", "sample_rate",
                 "swing_height", "retraction_time", "com_height", "trunk_angle", "pushoff_offset"):
        _positive(name, getattr(p, name))
    lo, hi = 1.0 / 15.0, 1.0 / 5.0
    if not lo - 1e-12 <= p.double_stance <= hi + 1e-12:
        raise ParameterError(
            f"double_stance must lie in [1/15, 1/5] s (Zhu et al.'s detection window), got {p.double_stance:g} s")
    room = p.stroke_time - 2.0 * p.double_stance
    if room <= 0:
        raise ParameterError(
            f"stroke_time {p.stroke_time:g} s leaves no single stance after two double stances of "
            f"{p.double_stance:g} s; use stroke_time > {2 * p.double_stance:g} s")
    if p.lead > room + 1e-12 or p.tail >= room:
        raise ParameterError(
            f"lead ({p.lead:g} s) must be at most and tail ({p.tail:g} s) less than T - 2 DS = {room:g} s, "
            "so that the trial starts and ends in a single stance")
    if not (isinstance(p.n_strokes, (int, np.integer)) and p.n_strokes >= 1):
        raise ParameterError(f"n_strokes must be a positive integer, got {p.n_strokes!r}")
    if p.first_side not in ("l", "r"):
        raise ParameterError(f"first_side must be 'l' or 'r', got {p.first_side!r}")
    if not (isinstance(p.substeps, (int, np.integer)) and p.substeps >= 10):
        raise ParameterError(f"substeps must be an integer >= 10 (RK4 at >= 10x the output rate), got {p.substeps!r}")
    q = np.asarray(p.params, float)
    if q.shape != (10,) or np.any(q < curves.LOWER - 1e-12) or np.any(q > curves.UPPER + 1e-12):
        raise ParameterError(
            f"params must be 10 curve variables ({', '.join(curves.VARIABLES)}) inside Table 4 "
            f"(skatesim.grf.curves.LOWER..UPPER), got {q.tolist()}")
    if p.lean_decay < 1 or p.lean_power < 1:
        raise ParameterError("lean_decay and lean_power must be >= 1 (smooth lean profiles)")
    if not p.com_height < 0.6:
        raise ParameterError(f"com_height is a fraction of body height (about 0.4 in a skating crouch), "
                             f"got {p.com_height:g}")


def _layout(p: MarkerlessPattern, sched, t_end_trial):
    """Indices (into the schedule) of the strokes seen in the trial, and their Stroke objects."""
    ks, sides, t_on, t_off, _ = sched
    visible = [j for j in range(len(ks)) if 0 <= ks[j] <= p.n_strokes + 1]
    strokes = []
    for j in visible:
        on = max(float(t_on[j]), 0.0)
        off = min(float(t_off[j]), float(t_end_trial))
        strokes.append(curves.Stroke(side=sides[j], t_on=on, t_off=off, curve_on=float(t_on[j]),
                                     curve_off=float(t_off[j])))
    return visible, tuple(strokes)


def _summary(p, t, truth_parts, mass, g, strokes):
    com, vel, forces, pts, contact, steer, lean = truth_parts
    W = mass * g
    # Zhu et al.'s outward steer theta: psi on the left, -psi on the right
    theta_on = np.concatenate([steer[contact[:, 0] > 0, 0], -steer[contact[:, 1] > 0, 1]])
    from ..kinematics.pose import pose_angles
    ang = pose_angles(pts)
    ds = []
    for a, b in zip(strokes[:-1], strokes[1:]):
        ds.append(float(a.curve_off - b.curve_on))
    knee_on, knee_off = [], []
    for s in strokes:
        kn = ang[f"knee_{s.side}_angle"]
        if s.curve_on >= t[0]:
            knee_on.append(float(np.degrees(kn[np.searchsorted(t, s.curve_on)])))
        if s.curve_off <= t[-1]:
            # the knee is most extended within a few samples after the foot-off
            i = np.searchsorted(t, s.curve_off)
            knee_off.append(float(np.degrees(kn[max(i - 3, 0):i + 6].max())))
    return {
        "speed_mean_m_s": float(vel[:, 0].mean()),
        "speed_range_m_s": [float(vel[:, 0].min()), float(vel[:, 0].max())],
        "speed_drift_pct": float(100.0 * np.ptp(vel[:, 0]) / vel[:, 0].mean()),
        "lateral_sway_m": float(np.ptp(com[:, 1])),
        "lateral_speed_max_m_s": float(np.abs(vel[:, 1]).max()),
        "vertical_excursion_m": float(np.ptp(com[:, 2])),
        "com_height_mean_m": float(com[:, 2].mean()),
        "double_stance_s": ds,
        "normal_force_max_pct_bw": float(100.0 * forces[:, 0::2].max() / W),
        "lateral_force_range_pct_bw": [float(100.0 * forces[:, 1::2].min() / W),
                                       float(100.0 * forces[:, 1::2].max() / W)],
        "knee_at_foot_on_deg": knee_on,
        "knee_max_at_foot_off_deg": knee_off,
        "trunk_angle_deg": float(np.degrees(ang["trunk_angle"].mean())),
        "steer_outward_on_ice_deg": [float(np.degrees(theta_on.min())), float(np.degrees(theta_on.max()))],
        "lean_on_ice_deg": [float(np.degrees(lean[contact > 0].min())), float(np.degrees(lean[contact > 0].max()))],
    }


def make_markerless_trial(mass: float = 80.0, height: float = 1.80, pattern: MarkerlessPattern | None = None,
                          truth_params=None, noise: float = 0.005, seed: int = 0,
                          name: str = "virtual-markerless", *, mu: float = 0.005, k: float = 0.160,
                          g: float = 9.81, shape_noise: float = 0.0, solve_scale: bool | None = None,
                          segments: str = "de-leva"):
    """A virtual markerless speed-skating trial: 33 keypoints with known skate forces.

    Parameters
    ----------
    mass : float
        Body mass, kg (default 80, Zhu et al. participant A).
    height : float
        Body height, m (default 1.80); scales the segment lengths.
    pattern : MarkerlessPattern, optional
        Timing, technique and posture (default :class:`MarkerlessPattern`).
    truth_params : array_like, shape (S, 10), optional
        Curve variables of the S = ``n_strokes + 2`` strokes seen in the trial
        (the previous, the complete ones, the next), fractions, inside Table 4.
        Default: ``pattern.params`` for every stroke with the normal Scale
        solved per stroke for a level COM.
    noise : float
        Standard deviation of the Gaussian keypoint noise per coordinate, m
        (default 5 mm; 0 for exact keypoints).
    seed : int
        Seed of ``numpy.random.default_rng(seed)`` for the keypoint noise (the
        shape noise uses an independent stream spawned from the same seed).
    name : str
        Trial name.
    mu : float
        Ice friction coefficient (eq. 8), -.
    k : float
        Air drag factor of :class:`~skatesim.grf.drag.QuadraticDrag`, N s²/m².
    g : float
        m/s².
    shape_noise : float
        Size of a smooth per-stroke deviation of the truth forces from the
        curve family, fraction of body weight (3 sine modes with N(0,
        shape_noise) amplitudes under a ``sin²(pi tau)`` window); 0 (default)
        keeps the forces exactly in the family.
    solve_scale : bool, optional
        Solve the normal Scale of the seen strokes for a level COM (default:
        only when ``truth_params`` is not given; given parameters are used
        verbatim otherwise). Strokes outside the trial always get
        ``pattern.params`` with a solved Scale.
    segments : {"de-leva", "zhu-a", "zhu-b"}
        Segment-mass table the skeleton's COM is matched with
        (:func:`skatesim.kinematics.segments.segment_masses`).

    Returns
    -------
    trial : Trial
        Keypoint columns ``NAME_x/_y/_z`` for the 33
        :data:`~skatesim.kinematics.keypoints.KEYPOINTS` (noisy, m),
        ``true_com_x/_y/_z`` (m), the truth forces ``skate_l_normal,
        skate_l_lateral, skate_r_normal, skate_r_lateral`` (N) and
        ``skate_l_contact, skate_r_contact`` (0/1); metadata with
        discipline, mass, height, sample_rate, frame, units and a
        ``virtual`` dict (truth curve parameters per stroke, strokes, noise,
        seed, mu, k, ...).
    truth : MarkerlessTruth

    Raises
    ------
    ParameterError
        Impossible pattern or parameters (outside Table 4, double stance
        outside [1/15, 1/5] s, legs that cannot reach the skates, ...).

    Examples
    --------
    >>> trial, truth = make_markerless_trial(noise=0.0)
    >>> round(trial.sample_rate), len(truth.strokes), truth.params.shape
    (150, 5, (5, 10))
    """
    p = pattern if pattern is not None else MarkerlessPattern()
    if not isinstance(p, MarkerlessPattern):
        raise ParameterError(f"pattern must be a MarkerlessPattern, got {type(p).__name__}")
    for label, v in (("mass", mass), ("height", height), ("g", g)):
        _positive(label, v)
    for label, v in (("noise", noise), ("mu", mu), ("k", k), ("shape_noise", shape_noise)):
        if not (isinstance(v, (int, float)) and np.isfinite(v) and v >= 0):
            raise ParameterError(f"{label} must be a non-negative number, got {v!r}")
    user_pattern = p
    sc = float(height) / 1.80
    # the skate-placement lengths are for a 1.80 m skater
    p = replace(p, pushoff_offset=p.pushoff_offset * sc, touchdown_offset=p.touchdown_offset * sc,
                forward_on=p.forward_on * sc, forward_off=p.forward_off * sc)
    sched = _schedule(p)
    ks, sides, t_on, t_off, t_end = sched
    K = len(ks)
    rate = p.sample_rate
    N = int(np.floor(t_end * rate + 1e-9)) + 1
    t = np.arange(N) / rate
    visible, strokes = _layout(p, sched, t[-1])
    S = len(visible)

    params = np.tile(np.asarray(p.params, float), (K, 1))
    free = np.ones(K, bool)
    if truth_params is not None:
        tp = np.asarray(truth_params, float)
        if tp.shape != (S, 10):
            raise ParameterError(
                f"truth_params must have shape ({S}, 10): the {S} strokes seen in the trial "
                f"(n_strokes + 2) times the variables {', '.join(curves.VARIABLES)}; got shape {tp.shape}")
        bad = np.argwhere((tp < curves.LOWER - 1e-12) | (tp > curves.UPPER + 1e-12))
        if bad.size:
            i, v = bad[0]
            raise ParameterError(
                f"truth_params[{i}, {v}] ({curves.VARIABLES[v]}) = {tp[i, v]:g} is outside Table 4's "
                f"range [{curves.LOWER[v]:g}, {curves.UPPER[v]:g}]")
        params[visible] = tp
        if not (solve_scale if solve_scale is not None else False):
            free[visible] = False
    elif solve_scale is False:
        free[visible] = False
    dev = np.zeros((K, 2, 3))
    if shape_noise > 0:
        shape_rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
        dev = shape_rng.normal(0.0, shape_noise, size=(K, 2, 3))

    mo = _solve_motion(p, float(mass), float(g), float(mu), float(k), params, free, dev, float(height))
    iw = mo.i_s[mo.n_a:mo.n_a + N]
    com, vel, acc = mo.pos[iw], mo.vel[iw], mo.acc[iw]

    W = mass * g
    on_ice = [(np.abs(_steer(p, np.linspace(0.0, 1.0, 51), mo.gains[j])[0]).max()) for j in visible]
    if max(on_ice) > _MAX_STEER:
        raise ParameterError(
            f"no plausible steady skate: the steer needed reaches {np.degrees(max(on_ice)):.1f} deg "
            f"(limit {np.degrees(_MAX_STEER):.0f} deg) to balance the drag at {p.speed:g} m/s with "
            f"these forces for {mass:g} kg; change speed, k, the lean or the lateral force parameters")
    forces = _forces(N, _curve_parts(p, t, sched, mo.params, mo.dev), mo.scales) * W
    if np.any(forces[:, 0::2] < -1e-9):
        raise ParameterError(
            f"the truth normal force is negative somewhere (min {forces[:, 0::2].min():.3g} N); "
            f"lower shape_noise (got {shape_noise:g})")
    forces[:, 0::2] = np.maximum(forces[:, 0::2], 0.0)

    body = _Body(float(height))
    tracks = _skate_tracks(p, mo, t, body.height / 1.80)
    masses = segment_masses(mass, table=segments)
    pts, _, _ = _skeleton(p, com, tracks, body, masses)
    rng = np.random.default_rng(seed)
    measured = pts + noise * rng.standard_normal(pts.shape) if noise > 0 else pts.copy()

    contact = np.column_stack([tracks[s]["on"] for s in ("l", "r")]).astype(float)
    steer = np.column_stack([tracks[s]["psi"] for s in ("l", "r")])
    lean = np.column_stack([tracks[s]["alpha"] for s in ("l", "r")])
    blades = np.stack([tracks[s]["c"] for s in ("l", "r")], axis=1)

    signals = {}
    for i, kp in enumerate(KEYPOINTS):
        for a, col in enumerate(keypoint_columns(kp)):
            signals[col] = measured[:, i, a]
    for a, ax in enumerate("xyz"):
        signals[f"true_com_{ax}"] = com[:, a]
    for c, col in enumerate(FORCE_COLUMNS):
        signals[col] = forces[:, c]
    signals["skate_l_contact"] = contact[:, 0]
    signals["skate_r_contact"] = contact[:, 1]

    tp = mo.params[visible]
    summary = _summary(p, t, (com, vel, forces, pts, contact, steer, lean), mass, g, strokes)
    pattern_dict = {kk: (list(v) if isinstance(v, tuple) else v) for kk, v in asdict(user_pattern).items()}
    virtual = {
        "generator": "skatesim.virtual.markerless.make_markerless_trial",
        "model": "point mass m a = A(psi, alpha, mu) F + drag(v) - m g e_z (Zhu et al. eqs. 4-8), "
                 "RK4 at {:g} s".format(mo.h),
        "variables": list(curves.VARIABLES),
        "params": tp.tolist(),
        "strokes": [{"side": s.side, "t_on": s.t_on, "t_off": s.t_off, "curve_on": s.curve_on,
                     "curve_off": s.curve_off} for s in strokes],
        "steer_coefficients_rad": mo.gains[visible].tolist(),
        "noise_m": float(noise),
        "seed": int(seed),
        "shape_noise": float(shape_noise),
        "mu": float(mu),
        "k": float(k),
        "g": float(g),
        "segments": segments,
        "truth_columns": ["true_com_x", "true_com_y", "true_com_z", *FORCE_COLUMNS,
                          "skate_l_contact", "skate_r_contact"],
        "pattern": pattern_dict,
        "summary": summary,
    }
    metadata = {
        "discipline": "long-track speed skating (straight)",
        "model": "point-mass-grf",
        "mass": float(mass),
        "height": float(height),
        "sample_rate": float(rate),
        "frame": "x forward, y left, z up",
        "units": {"position": "m", "angle": "rad", "force": "N", "time": "s"},
        "athlete": "virtual markerless skater (skatesim.virtual.markerless)",
        "notes": (
            f"33 keypoints of Zhu et al. Table 1 at {rate:g} Hz with {1000 * noise:g} mm Gaussian noise "
            f"(seed {seed}); {p.n_strokes} complete strokes of {p.stroke_time:g} s, double stance "
            f"{p.double_stance:g} s, about {summary['speed_mean_m_s']:.3g} m/s. The COM of the "
            f"segment model ({segments}) follows Zhu et al.'s point-mass equation under the truth skate "
            "forces (columns skate_*_normal/_lateral, N; true_com_*)."
        ),
        "virtual": virtual,
    }
    trial = Trial(t, signals, metadata=metadata, name=name)
    truth = MarkerlessTruth(time=t, com=com, vel=vel, acc=acc, forces=forces, contact=contact,
                            strokes=strokes, params=tp, steer=steer, lean=lean, blades=blades,
                            keypoints=pts, steer_coefficients=mo.gains[visible], mass=float(mass),
                            height=float(height), mu=float(mu), k=float(k), g=float(g), summary=summary)
    return trial, truth
