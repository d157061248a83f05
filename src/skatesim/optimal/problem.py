"""Problem definition of the optimal-coordination problem (Schwab, Fintelman & den Braver, appendix 8.6).

Everything is SI (m, s, rad, N, W). The technique is a *symmetric* periodic
pattern: the left leg's extensions ``u(t)``, ``v(t)`` and steer ``psi(t)``
over one stroke pair of period ``T`` (left stroke on ``[0, T/2)``, swing on
``[T/2, T)``), each a Fourier series with ``n_harmonics`` harmonics of
``1/T``; the right leg repeats it half a period later with the steer
mirrored (the layout of :mod:`skatesim.virtual.skater`). The stroke time is
``T/2``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..parameters import positive_number
from ..kinematics.contact import SwitchSchedule
from ..kinematics.leg_extension import ExtensionJets
from ..models.three_mass_2d import ThreeMassInputs, ThreeMassParams
from ..physiology import DEFAULT_CURVATURE, ForceVelocity
from ..signals.fourier import FourierSeries, PiecewiseSeries

__all__ = ["OptimalLimits", "OptimalSettings", "OptimalProblem", "FourierPattern", "LIMIT_DEFAULTS",
           "DEFAULT_SETTINGS", "default_limits"]

#: Documented defaults of the limits (value, unit, source).
LIMIT_DEFAULTS = {
    "leg_max_per_height": {
        "value": 0.434, "unit": "m per m of body height",
        "source": "assumption: hip-to-floor leg length 0.530 H (Winter 2009, Biomechanics and Motor Control "
                  "of Human Movement, segment lengths) times sin(55 deg) for the horizontal reach at full "
                  "lateral extension; 0.78 m for a 1.80 m skater",
    },
    "height": {"value": 1.80, "unit": "m", "source": "assumption: skater height when not given"},
    "leg_length_per_height": {
        "value": 0.70, "unit": "m per m of body height",
        "source": "assumption (two-mass-3d): largest 3D distance from the upper-body point to the skate "
                  "on the ice; 1.26 m for a 1.80 m skater, above the bundled 3D trial's stance values",
    },
    "height_min_per_height": {
        "value": 0.45, "unit": "m per m of body height",
        "source": "assumption (two-mass-3d): lowest upper-body height in the skating crouch (0.81 m at "
                  "1.80 m; the bundled 3D trial stays between 0.91 and 1.00 m)",
    },
    "height_max_per_height": {
        "value": 0.60, "unit": "m per m of body height",
        "source": "assumption (two-mass-3d): highest upper-body height while skating (1.08 m at 1.80 m)",
    },
    "com_height_per_height": {
        "value": 0.40, "unit": "m per m of body height",
        "source": "assumption: centre-of-mass height in the skating crouch (the markerless virtual "
                  "skater's com_height); 0.72 m for a 1.80 m skater",
    },
    "leg_min": {"value": 0.05, "unit": "m",
                "source": "assumption: the skate stays at least 5 cm (horizontally) from the body point"},
    "v_min": {"value": 0.0, "unit": "m",
              "source": "assumption: no cross-over on the straight (skate never inside the body's midline)"},
    "steer_rate_max": {"value": 2.0, "unit": "rad/s",
                       "source": "assumption: the bundled virtual pattern reaches 0.36 rad/s; 2 rad/s "
                                 "leaves room while excluding blade flicks"},
    "f0_per_kg": {"value": 40.0, "unit": "N/kg",
                  "source": "assumption (Schwab, Fintelman & den Braver cite leg-press data of Vandervoort "
                            "et al. without numbers): chosen so the bundled rider-1 virtual pattern (peak F_T dv/dt "
                            "1370 W at dv/dt = 2.06 m/s) is just feasible; replace by the skater's own"},
    "vmax": {"value": 6.0, "unit": "m/s",
             "source": "assumption, as f0_per_kg (with f0 = 40 N/kg the Hill curve then allows "
                       "1510 W at 1.85 m/s for a 66 kg skater)"},
    "curvature": {"value": DEFAULT_CURVATURE, "unit": "-",
                  "source": "Hill 1938 generic a/F0 = 0.25 (skatesim.physiology.DEFAULT_CURVATURE)"},
}


@dataclass(frozen=True)
class OptimalLimits:
    """Physiological limits of the skater (Schwab, Fintelman & den Braver, appendix 8.6).

    Parameters
    ----------
    power_avg : float
        Aerobic power, W. Both the active leg's eq. 28 average over its
        stroke (model leg power and ``F_T dv/dt``, eq. 29) and the skater's
        total mechanical power (both legs plus the impulsive work of the
        prescribed motion at the switch, per stroke time) must not exceed it.
    leg_max : float
        Maximal horizontal leg extension ``sqrt(u^2 + v^2)``, m (both legs,
        whole cycle).
    leg_min : float
        Minimal horizontal leg extension, m.
    v_min : float
        Minimal outward extension ``v``, m.
    steer_rate_max : float
        Bound on ``|dpsi/dt|``, rad/s.
    com_height : float
        Height of the skater's centre of mass above the ice, m: the balance
        limit ``|F_T| <= m g d_com / com_height`` (d_com: distance of the
        centre of mass inside the active blade's line). three-mass-2d only;
        two-mass-3d uses its own body height and vertical force.
    leg_length : float or None
        two-mass-3d: largest 3D distance ``sqrt(u^2 + v^2 + z^2)`` from the
        body point to the skate on the ice, m (None for three-mass-2d).
    height_min, height_max : float or None
        two-mass-3d: bounds on the body height z, m.
    force_velocity : ForceVelocity
        Force-velocity relation of one leg, applied to its push across the
        blade: ``F_push w_push <= max_power_at(w_push)`` in every sample of
        the stroke, with ``w_push = v' - u psi'`` the skate's velocity away
        from the body (eq. 29 with the steer's part of the extension rate).
    """

    power_avg: float
    leg_max: float
    com_height: float
    force_velocity: ForceVelocity
    leg_length: float | None = None
    height_min: float | None = None
    height_max: float | None = None
    leg_min: float = LIMIT_DEFAULTS["leg_min"]["value"]
    v_min: float = LIMIT_DEFAULTS["v_min"]["value"]
    steer_rate_max: float = LIMIT_DEFAULTS["steer_rate_max"]["value"]

    def __post_init__(self) -> None:
        units = {"power_avg": "W", "steer_rate_max": "rad/s"}
        for name in ("power_avg", "leg_max", "steer_rate_max", "com_height"):
            object.__setattr__(self, name, positive_number(name, getattr(self, name), units.get(name, "m")))
        for name in ("leg_min", "v_min"):
            value = float(getattr(self, name))
            if not math.isfinite(value):
                raise ParameterError(f"limit {name} must be finite")
            object.__setattr__(self, name, value)
        for name in ("leg_length", "height_min", "height_max"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, positive_number(name, getattr(self, name), "m"))
        if (self.height_min is None) != (self.height_max is None):
            raise ParameterError("give both height_min and height_max, or neither")
        if self.height_min is not None and not self.height_min < self.height_max:
            raise ParameterError(f"height_min ({self.height_min:g} m) must be below height_max "
                                 f"({self.height_max:g} m)")
        if not self.leg_min < self.leg_max:
            raise ParameterError(f"leg_min ({self.leg_min:g} m) must be below leg_max ({self.leg_max:g} m)")
        if not isinstance(self.force_velocity, ForceVelocity):
            raise ParameterError("force_velocity must be a skatesim.physiology.ForceVelocity")

    def describe(self) -> dict:
        fv = self.force_velocity
        return {
            "power_avg": {"value": self.power_avg, "unit": "W"},
            "leg_max": {"value": self.leg_max, "unit": "m"},
            "leg_min": {"value": self.leg_min, "unit": "m"},
            "v_min": {"value": self.v_min, "unit": "m"},
            "steer_rate_max": {"value": self.steer_rate_max, "unit": "rad/s"},
            **({} if self.leg_length is not None else {"com_height": {"value": self.com_height, "unit": "m"}}),
            **{k: {"value": getattr(self, k), "unit": "m"} for k in ("leg_length", "height_min", "height_max")
               if getattr(self, k) is not None},
            "force_velocity": {"value": fv.describe(), "f0": fv.f0, "vmax": fv.vmax,
                               "curvature": fv.curvature, "relation": fv.relation},
        }


def default_limits(params: ThreeMassParams, power_avg: float, *, height: float | None = None,
                   **overrides) -> OptimalLimits:
    """Limits from the documented defaults (:data:`LIMIT_DEFAULTS`), scaled by mass and height.

    Parameters
    ----------
    params : ThreeMassParams or TwoMassParams
        The skater (``mass`` scales ``f0``; a TwoMassParams also sets the
        3D leg length and the body-height bounds of two-mass-3d).
    power_avg : float
        Aerobic power, W.
    height : float, optional
        Body height, m (default 1.80 m); scales ``leg_max``.
    **overrides
        Any :class:`OptimalLimits` field (``leg_max``, ``leg_min``, ``v_min``,
        ``steer_rate_max``, ``force_velocity``) or ``f0`` (N), ``vmax`` (m/s),
        ``curvature``, ``relation``.
    """
    h = LIMIT_DEFAULTS["height"]["value"] if height is None else float(height)
    if not (math.isfinite(h) and 1.0 <= h <= 2.5):
        raise ParameterError(f"height must be between 1.0 and 2.5 m, got {height!r}")
    fv_keys = {"f0", "vmax", "curvature", "relation"}
    three_d = not hasattr(params, "alpha")
    unknown = set(overrides) - fv_keys - {"leg_max", "leg_min", "v_min", "steer_rate_max", "com_height",
                                          "force_velocity", "leg_length", "height_min", "height_max"}
    if unknown:
        raise ParameterError(f"unknown limit(s) {', '.join(sorted(unknown))}")
    fv = overrides.pop("force_velocity", None)
    fv_over = {k: overrides.pop(k) for k in list(overrides) if k in fv_keys}
    if fv is None:
        fv = ForceVelocity(f0=fv_over.get("f0", LIMIT_DEFAULTS["f0_per_kg"]["value"] * params.mass),
                           vmax=fv_over.get("vmax", LIMIT_DEFAULTS["vmax"]["value"]),
                           curvature=fv_over.get("curvature", LIMIT_DEFAULTS["curvature"]["value"]),
                           relation=fv_over.get("relation", "hill"))
    leg_max = overrides.pop("leg_max", LIMIT_DEFAULTS["leg_max_per_height"]["value"] * h)
    com_height = overrides.pop("com_height", LIMIT_DEFAULTS["com_height_per_height"]["value"] * h)
    if three_d:
        for name in ("leg_length", "height_min", "height_max"):
            overrides.setdefault(name, LIMIT_DEFAULTS[f"{name}_per_height"]["value"] * h)
    elif {"leg_length", "height_min", "height_max"} & set(overrides):
        raise ParameterError("leg_length, height_min and height_max are limits of two-mass-3d")
    return OptimalLimits(power_avg=power_avg, leg_max=leg_max, com_height=com_height, force_velocity=fv,
                         **overrides)


@dataclass(frozen=True)
class OptimalSettings:
    """Transcription and solver settings.

    Parameters
    ----------
    n_harmonics : int
        Harmonics of ``1/T`` per coordinate (6: the virtual skater's
        ``PATTERN_HARMONICS``).
    n_steps : int
        RK4 steps per stroke (the step is ``T / (2 n_steps)``).
    n_intervals : int, optional
        Multiple-shooting intervals per stroke (``n_steps`` must be a
        multiple). Default ``n_steps``: every RK4 step is its own interval,
        which keeps the IPOPT NLP sparse and well conditioned.
    n_check : int
        Points per stroke pair where the analytic limits (leg range, steer
        rate) are imposed.
    period_bounds : (float, float)
        Bounds on the stroke-pair period T, s.
    solver : {"ipopt", "slsqp"}
        ``"ipopt"`` (default): CasADi/IPOPT with exact derivatives
        (:mod:`skatesim.optimal.nlp_casadi`, needs ``casadi``); ``"slsqp"``:
        the SciPy fallback with finite differences (does not converge in
        practice, kept for comparison and for installs without CasADi).
    ipopt_tol : float
        IPOPT's relative convergence tolerance.
    ipopt_max_iter : int
        IPOPT iterations per start.
    regularization : float
        Weight (m/s per squared scaled coefficient) of a small penalty on the
        harmonic coefficients added to ``-speed`` in the IPOPT objective. The
        speed optimum is nearly flat along many techniques (see
        docs/optimal.md); the penalty picks the smoothest of them and makes
        IPOPT's reduced Hessian non-singular. 0 disables it.
    constant : tuple of str
        Coordinates among ``"u"``, ``"v"``, ``"steer"`` whose harmonics are
        fixed at zero (held constant over the cycle; IPOPT only). Used to
        test what a technique element gains, e.g. ``("steer",)``: no steering
        at all, hence no steering back at the end of the push-off.
    maxiter : int
        SLSQP iterations per start.
    ftol : float
        SLSQP tolerance on the scaled objective.
    fd_step : float
        Forward-difference step on the scaled variables.
    n_random_starts : int
        Extra starts from seeded random perturbations of the initial guess.
    perturbation : float
        Size of those perturbations (scaled units).
    seed : int
        Seed of the perturbations.
    resim_pairs : int
        Stroke pairs integrated by the re-simulation check.
    resim_substeps : int
        Samples per optimisation step in the re-simulation (finer output).
    near_optimal : float
        Speed fraction that defines near-optimal techniques (default 0.01:
        within 1 % of the best speed). After each optimum, two more IPOPT
        solves find the shortest and the longest stroke time among them
        (:func:`skatesim.optimal.nlp_casadi.near_optimal_range`). 0 skips it.
    """

    n_harmonics: int = 6
    n_steps: int = 60
    n_intervals: int | None = None
    n_check: int = 240
    period_bounds: tuple = (0.9, 2.6)
    solver: str = "ipopt"
    ipopt_tol: float = 1e-8
    ipopt_max_iter: int = 3000
    regularization: float = 1e-6
    constant: tuple = ()
    maxiter: int = 200
    ftol: float = 1e-9
    fd_step: float = 1e-6
    n_random_starts: int = 0
    perturbation: float = 0.5
    seed: int = 0
    resim_pairs: int = 3
    resim_substeps: int = 2
    near_optimal: float = 0.01

    def __post_init__(self) -> None:
        if self.n_intervals is None:
            object.__setattr__(self, "n_intervals", self.n_steps)
        if self.solver not in ("ipopt", "slsqp"):
            raise ParameterError(f"solver must be 'ipopt' or 'slsqp', got {self.solver!r}")
        object.__setattr__(self, "constant", tuple(self.constant))
        if not set(self.constant) <= {"u", "v", "steer"}:
            raise ParameterError(f"constant must name u, v or steer, got {self.constant!r}")
        if not (self.regularization >= 0):
            raise ParameterError("regularization must be >= 0")
        if not (0.0 <= self.near_optimal < 0.5):
            raise ParameterError(f"near_optimal is a speed fraction in [0, 0.5), got {self.near_optimal!r}")
        if not (self.ipopt_tol > 0):
            raise ParameterError("ipopt_tol must be positive")
        for name in ("n_harmonics", "n_steps", "n_intervals", "n_check", "maxiter", "resim_pairs",
                     "resim_substeps", "ipopt_max_iter"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise ParameterError(f"setting {name} must be a positive integer, got {v!r}")
            object.__setattr__(self, name, int(v))
        if self.n_steps % self.n_intervals:
            raise ParameterError(f"n_steps ({self.n_steps}) must be a multiple of n_intervals "
                                 f"({self.n_intervals})")
        if self.n_random_starts < 0:
            raise ParameterError("n_random_starts must be >= 0")
        lo, hi = self.period_bounds
        if not 0 < lo < hi:
            raise ParameterError(f"period_bounds must be 0 < low < high s, got {self.period_bounds}")


DEFAULT_SETTINGS = OptimalSettings()


@dataclass(frozen=True)
class FourierPattern:
    """A symmetric periodic technique.

    Parameters
    ----------
    period : float
        Stroke-pair period T, s (stroke time T/2).
    u, v, steer : ndarray, shape (2H+1,)
        Left leg's ``[c0, a_1..a_H, b_1..b_H]`` (sine ``a``, cosine ``b``) of
        u (m), v (m) and steer psi (rad, project frame), time origin at the
        switch to the left skate.
    height : ndarray, shape (2H+1,), optional
        two-mass-3d: body height z above the ice (m), the same coefficients
        but in harmonics of ``2/T``: the height repeats every stroke, so it
        is continuous at the switches and equal in both strokes.
    """

    period: float
    u: np.ndarray
    v: np.ndarray
    steer: np.ndarray
    height: np.ndarray | None = None

    @property
    def n_harmonics(self) -> int:
        return (len(self.u) - 1) // 2

    def series(self, name: str, shift: float = 0.0, sign: float = 1.0) -> FourierSeries:
        c = np.asarray(getattr(self, name), float) * sign
        H = self.n_harmonics
        period = self.period / 2 if name == "height" else self.period
        return FourierSeries(c0=c[0], c1=0.0, a=c[1:H + 1], b=c[H + 1:], period=period,
                             t_ref=shift, window=(0.0, self.period))

    @property
    def names(self) -> tuple:
        """The coordinates this pattern carries."""
        return ("u", "v", "steer") + (("height",) if self.height is not None else ())

    def evaluate(self, t, deriv: int = 0) -> dict:
        """Left leg ``u, v, steer`` (and ``height``) or a derivative at times ``t`` (s), each shape (n,)."""
        return {k: self.series(k)(t, deriv) for k in self.names}

    def with_harmonics(self, H: int) -> "FourierPattern":
        """Same pattern truncated or zero-padded to ``H`` harmonics."""
        def conv(c):
            c = np.asarray(c, float)
            h0 = (len(c) - 1) // 2
            a, b = np.zeros(H), np.zeros(H)
            k = min(H, h0)
            a[:k], b[:k] = c[1:1 + k], c[1 + h0:1 + h0 + k]
            return np.concatenate([[c[0]], a, b])
        return FourierPattern(self.period, conv(self.u), conv(self.v), conv(self.steer),
                              None if self.height is None else conv(self.height))

    def inputs(self, time, initial_state) -> ThreeMassInputs:
        """Model inputs on ``time`` within one left stroke ``[0, T/2]`` (left skate active)."""
        T = self.period
        time = np.asarray(time, float)
        sched = SwitchSchedule(np.array([]), ("l",), float(time[0]), float(time[-1]), "optimal pattern")
        breaks = sched.breaks
        left = ExtensionJets(*(PiecewiseSeries(breaks, (self.series(k),)) for k in ("u", "v", "steer")))
        right = ExtensionJets(*(PiecewiseSeries(breaks, (self.series(k, T / 2, -1.0 if k == "steer" else 1.0),))
                                for k in ("u", "v", "steer")))
        return ThreeMassInputs(time=time, schedule=sched, legs={"l": left, "r": right},
                               initial_state=np.asarray(initial_state, float),
                               lean={"l": None, "r": None}, notes={"source": "optimal pattern"},
                               vertical=self.vertical(breaks, 1))

    def vertical(self, breaks, n_pieces: int) -> dict:
        """``{"z": PiecewiseSeries}`` of the body height for two-mass-3d inputs (empty without height)."""
        if self.height is None:
            return {}
        return {"z": PiecewiseSeries(breaks, (self.series("height"),) * n_pieces)}

    def to_dict(self) -> dict:
        out = {"period": float(self.period), "u": np.asarray(self.u).tolist(),
               "v": np.asarray(self.v).tolist(), "steer": np.asarray(self.steer).tolist()}
        if self.height is not None:
            out["height"] = np.asarray(self.height).tolist()
        return out


@dataclass(frozen=True)
class OptimalProblem:
    """Maximise the steady-state mean forward speed of a symmetric periodic technique.

    Parameters
    ----------
    params : ThreeMassParams or TwoMassParams
        The skater (mass kg, alpha or eta, k1 N s^2/m^2, mu, g); the type
        chooses the model (three-mass-2d or two-mass-3d, whose pattern must
        carry a height).
    limits : OptimalLimits
    settings : OptimalSettings
    initial : FourierPattern
        Initial guess of the technique.
    initial_velocity : ndarray, shape (2,)
        Body velocity (vx, vy), m/s, project frame, right after the switch to
        the left skate, of the initial guess's periodic steady state.
    """

    params: ThreeMassParams
    limits: OptimalLimits
    initial: FourierPattern
    initial_velocity: np.ndarray
    settings: OptimalSettings = field(default_factory=OptimalSettings)
