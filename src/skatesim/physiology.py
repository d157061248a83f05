"""Physiological limits of a skater: Schwab et al. appendix 8.6 (eqs. 28-29).

Schwab et al. proposes three constraints for optimising a skater's coordination
pattern: the **leg length**, the **maximal (instantaneous) power** of a leg
extension as a function of the extension velocity, and the **average
power** of a stroke (eq. 28) against the skater's aerobic power. This module
computes the stroke powers and checks a model result against such limits;
it changes nothing in the simulation.

- :class:`ForceVelocity` -- force-velocity relation of one leg extension.
- :class:`Limits` -- the three limits; every one may be ``None`` (not checked).
- :func:`max_power_at` -- available power at an extension velocity.
- :func:`stroke_series` -- per-sample series of one stroke (F_T, v, v̇, P).
- :func:`stroke_power` -- eq. 29 and exact leg power per stroke, eq. 28 averages.
- :func:`check_limits` -- report dict and warning sentences.

Everything is SI (m, s, N, W, J). Input is a ``three-mass-2d`` results
DataFrame (``ThreeMassResult.to_pandas()``: ``time``, ``u_{s}``, ``v_{s}``,
``skate_{s}_force_lateral``, ``skate_{s}_leg_power``, ``active``) and its
``strokes`` list. See ``docs/physiology.md``.

Sign conventions (``docs/conventions.md``): ``skate_{s}_force_lateral`` is the
horizontal ice force on the active skate, positive toward the midline
(medial); ``v_{s}`` is the leg extension outward across the blade. In the
push-off the ice pushes medially while the leg extends outward, so eq. 29
``P = F_T v̇`` is positive when the leg does work on the skater.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import MissingSignalError, ParameterError
from .parameters import positive_number

__all__ = [
    "ForceVelocity",
    "Limits",
    "LIMIT_INFO",
    "DEFAULT_CURVATURE",
    "max_power_at",
    "force_at",
    "optimal_velocity",
    "stroke_series",
    "stroke_power",
    "check_limits",
]

#: Default curvature a/F0 of the Hill hyperbola, -. A generic assumption for
#: human muscle (Hill 1938, Proc R Soc B 126:136-195; commonly quoted
#: a/F0 ~ 0.25), not a value from Schwab et al. and not a leg-press fit.
DEFAULT_CURVATURE = 0.25

#: Unit, default and source of every limit (for the CLI and the summary).
LIMIT_INFO = {
    "leg_length": {
        "unit": "m", "default": None,
        "source": "user: maximal hip-ankle distance of the skater (Schwab et al. appendix 8.6 prints no value)",
    },
    "f0": {
        "unit": "N", "default": None,
        "source": "user: maximal isometric single-leg extension force; Schwab et al. refers to leg-press "
                  "data of Vandervoort et al. that it does not print",
    },
    "vmax": {
        "unit": "m/s", "default": None,
        "source": "user: maximal unloaded single-leg extension velocity (same remark as f0)",
    },
    "curvature": {
        "unit": "-", "default": DEFAULT_CURVATURE,
        "source": "default: generic Hill-type assumption a/F0 = 0.25 for human muscle (Hill 1938); "
                  "not from Schwab et al.",
    },
    "relation": {
        "unit": "-", "default": "hill",
        "source": "default: Hill hyperbola (F + a)(v + b) = (F0 + a) b; 'linear' F = F0 (1 - v/vmax) "
                  "is the alternative (leg-press data are quasi-linear: Bobbert 2012, J Appl Physiol "
                  "112:1975-1983)",
    },
    "power_avg_max": {
        "unit": "W", "default": None,
        "source": "user: aerobic (steady-state) mechanical power available for one leg's stroke, "
                  "compared with eq. 28 per stroke (Schwab et al. appendix 8.6.2 prints no value)",
    },
}

RELATIONS = ("hill", "linear")


_positive = positive_number


@dataclass(frozen=True)
class ForceVelocity:
    """Force-velocity relation of one leg extension (Schwab et al. appendix 8.6.1).

    Schwab et al. bases the maximal power of a single-leg extension on
    force-velocity data from leg-press results of Vandervoort et al., which
    it does not print; the power is force times extension velocity. The
    numbers therefore have to come from the user (a leg-press test of the
    skater or the literature). The shape is a generic assumption.

    Parameters
    ----------
    f0 : float
        Maximal isometric single-leg extension force F0, N (no default).
    vmax : float
        Maximal unloaded single-leg extension velocity, m/s (no default).
    curvature : float
        a/F0 of the Hill hyperbola ``(F + a)(v + b) = (F0 + a) b``, -.
        Default :data:`DEFAULT_CURVATURE` = 0.25: a generic assumption for
        human muscle (Hill 1938), not from Schwab et al.. Then ``b = (a/F0) vmax``
        and ``F(v) = a (vmax - v) / (v + b)``. Ignored for ``relation="linear"``.
    relation : {"hill", "linear"}
        ``"hill"`` (default) or ``"linear"``: ``F(v) = F0 (1 - v/vmax)``, the
        limit of the hyperbola for a/F0 -> infinity. Multi-joint leg
        extensions (leg press, squat) give quasi-linear relations (Bobbert
        2012, J Appl Physiol 112:1975-1983; Rivière et al. 2023, Sports Med
        Open, doi 10.1186/s40798-023-00598-0), so ``"linear"`` may fit
        leg-press data better than a muscle-level hyperbola.
    """

    f0: float
    vmax: float
    curvature: float = DEFAULT_CURVATURE
    relation: str = "hill"

    def __post_init__(self) -> None:
        object.__setattr__(self, "f0", _positive("f0", self.f0, "N"))
        object.__setattr__(self, "vmax", _positive("vmax", self.vmax, "m/s"))
        object.__setattr__(self, "curvature", _positive("curvature", self.curvature, "-"))
        if self.relation not in RELATIONS:
            raise ParameterError(f"force-velocity relation must be one of {', '.join(RELATIONS)}, "
                                 f"got {self.relation!r}")

    @property
    def a(self) -> float:
        """Hill constant a = curvature F0, N."""
        return self.curvature * self.f0

    @property
    def b(self) -> float:
        """Hill constant b = curvature vmax, m/s (from F(vmax) = 0)."""
        return self.curvature * self.vmax

    def describe(self) -> str:
        if self.relation == "linear":
            return f"linear F = F0 (1 - v/vmax), F0 = {self.f0:g} N, vmax = {self.vmax:g} m/s"
        return (f"Hill (F + a)(v + b) = (F0 + a) b, F0 = {self.f0:g} N, vmax = {self.vmax:g} m/s, "
                f"a/F0 = {self.curvature:g}")


@dataclass(frozen=True)
class Limits:
    """The physiology limits of Schwab et al. appendix 8.6; ``None`` = not checked.

    No limit has a silent physical default: Schwab et al. prints no values, so
    each must be given for the skater (only the shape parameters of the
    force-velocity relation have documented generic defaults, see
    :class:`ForceVelocity`).

    Parameters
    ----------
    leg_length : float or None
        Maximal hip-ankle distance, m. Compared with the horizontal leg
        extension ``sqrt(u^2 + v^2)`` of the model (body point to skate):
        the 2D model has no vertical extension, so only the horizontal part
        is available, and a horizontal extension above the leg length is
        impossible whatever the vertical part.
    power_max : ForceVelocity or None
        Force-velocity relation of one leg; instantaneous leg power must not
        exceed ``max_power_at(v̇)`` (appendix 8.6.1).
    power_avg_max : float or None
        Aerobic (steady-state) mechanical power available for **one leg's
        stroke**, W: eq. 28, the active leg's power averaged over its stroke,
        must not exceed it (appendix 8.6.2). Since exactly one leg pushes at
        a time in the model, this is also the skater's sustainable
        mechanical power during that stroke (the swinging leg's power is
        reported, not added).
    """

    leg_length: float | None = None
    power_max: ForceVelocity | None = None
    power_avg_max: float | None = None

    def __post_init__(self) -> None:
        if self.leg_length is not None:
            object.__setattr__(self, "leg_length", _positive("leg_length", self.leg_length, "m"))
        if self.power_avg_max is not None:
            object.__setattr__(self, "power_avg_max", _positive("power_avg_max", self.power_avg_max, "W"))
        if self.power_max is not None and not isinstance(self.power_max, ForceVelocity):
            raise ParameterError("power_max must be a ForceVelocity(f0=..., vmax=...) or None")

    @classmethod
    def from_options(cls, leg_length=None, power_avg_max=None, f0=None, vmax=None,
                     curvature=None, relation=None) -> "Limits":
        """Limits from flat option values (planned CLI ``--leg-length``, ``--power-avg``, ``--f0``, ``--vmax``).

        ``f0`` and ``vmax`` must be given together (or neither); ``curvature``
        and ``relation`` without them are an error, not silently ignored.
        """
        power_max = None
        if (f0 is None) != (vmax is None):
            missing = "vmax (m/s)" if vmax is None else "f0 (N)"
            raise ParameterError(f"the force-velocity limit needs both f0 and vmax; {missing} is missing")
        if f0 is not None:
            power_max = ForceVelocity(f0=f0, vmax=vmax,
                                      curvature=DEFAULT_CURVATURE if curvature is None else curvature,
                                      relation="hill" if relation is None else relation)
        elif curvature is not None or relation is not None:
            raise ParameterError("force-velocity curvature/relation given without f0 and vmax")
        return cls(leg_length=leg_length, power_max=power_max, power_avg_max=power_avg_max)

    def describe(self) -> dict:
        """``{name: {"value", "unit", "source"}}`` for the summary (None = not given)."""
        fv = self.power_max
        out = {
            "leg_length": {"value": self.leg_length, "unit": "m",
                           "source": "user" if self.leg_length is not None else "not given"},
            "power_avg_max": {"value": self.power_avg_max, "unit": "W",
                              "source": "user" if self.power_avg_max is not None else "not given"},
        }
        for name in ("f0", "vmax"):
            out[name] = {"value": getattr(fv, name) if fv else None, "unit": LIMIT_INFO[name]["unit"],
                         "source": "user" if fv else "not given"}
        hill = fv is not None and fv.relation == "hill"
        cur = fv.curvature if hill else None
        out["curvature"] = {"value": cur, "unit": "-",
                            "source": (LIMIT_INFO["curvature"]["source"] if hill and cur == DEFAULT_CURVATURE
                                       else "user" if hill else "not used")}
        out["relation"] = {"value": fv.relation if fv else None, "unit": "-",
                           "source": (LIMIT_INFO["relation"]["source"] if hill else "user" if fv
                                      else "not used")}
        return out


# --------------------------------------------------------------------------- force-velocity
def _fv(limits):
    fv = limits.power_max if isinstance(limits, Limits) else limits
    if not isinstance(fv, ForceVelocity):
        raise ParameterError("no force-velocity relation given (Limits.power_max is None)")
    return fv


def force_at(v_ext, limits):
    """Maximal extension force F(v) at extension velocity ``v_ext`` (m/s), N.

    ``limits`` is a :class:`Limits` with ``power_max`` set, or a
    :class:`ForceVelocity`. Zero outside ``0 < v < vmax`` would hide the
    isometric force, so this returns F0 at v <= 0 and 0 at v >= vmax.
    """
    fv = _fv(limits)
    v = np.asarray(v_ext, float)
    vc = np.clip(v, 0.0, fv.vmax)
    if fv.relation == "linear":
        f = fv.f0 * (1.0 - vc / fv.vmax)
    else:
        f = fv.a * (fv.vmax - vc) / (vc + fv.b)
    return float(f) if f.ndim == 0 else f


def max_power_at(v_ext, limits):
    """Power available at leg extension velocity ``v_ext``: ``F(v) v``, W.

    Zero outside ``0 < v < vmax`` (a leg that is not extending, or extends
    faster than it can unloaded, has no extension power available).
    Accepts scalars (returns float) or arrays.
    """
    fv = _fv(limits)
    v = np.asarray(v_ext, float)
    inside = (v > 0) & (v < fv.vmax)
    p = np.where(inside, np.asarray(force_at(np.where(inside, v, 0.0), fv)) * v, 0.0)
    return float(p) if p.ndim == 0 else p


def optimal_velocity(limits) -> float:
    """Extension velocity of maximal power, m/s.

    Hill: ``v_opt = b (sqrt(1 + F0/a) - 1)`` (from ``d(F v)/dv = 0``:
    ``v^2 + 2 b v - b vmax = 0``); linear: ``vmax / 2``.
    """
    fv = _fv(limits)
    if fv.relation == "linear":
        return fv.vmax / 2.0
    return fv.b * (math.sqrt(1.0 + fv.f0 / fv.a) - 1.0)


# --------------------------------------------------------------------------- stroke power
def _col(df, name):
    if name not in df:
        raise MissingSignalError(f"physiology checks need result column {name!r}")
    return np.asarray(df[name], float)


def _stroke_mask(df, stroke):
    t = _col(df, "time")
    side = stroke["side"]
    sel = (t >= stroke["t_start"] - 1e-12) & (t <= stroke["t_end"] + 1e-12)
    if "active" in df:
        sel &= np.asarray(df["active"]).astype(str) == side
    return sel


def stroke_series(results_df, stroke) -> dict:
    """Per-sample series of one stroke of the active leg (numpy arrays).

    The samples are those in ``[t_start, t_end]`` with ``active == side``.
    The extension rate ``v̇`` is ``numpy.gradient`` of ``v_{side}`` over the
    stroke's own samples (second-order one-sided differences at the ends),
    so a jump of the input parametrisation at a switch does not enter.

    Returns
    -------
    dict
        ``time`` (s), ``force_lateral`` F_T (N, medial positive), ``v``
        (m), ``v_dot`` (m/s), ``power_eq29`` = F_T v̇ (W), ``power_exact``
        = ``skate_{side}_leg_power`` (W), ``extension`` = sqrt(u^2 + v^2) (m,
        horizontal only), ``swing_extension`` of the other leg (m).
    """
    side = stroke["side"]
    other = "r" if side == "l" else "l"
    sel = _stroke_mask(results_df, stroke)
    t = _col(results_df, "time")[sel]
    F = _col(results_df, f"skate_{side}_force_lateral")[sel]
    u = _col(results_df, f"skate_{side}_u")[sel]
    v = _col(results_df, f"skate_{side}_v")[sel]
    if t.size >= 3:
        v_dot = np.gradient(v, t, edge_order=2)
    elif t.size == 2:
        v_dot = np.gradient(v, t)
    else:
        v_dot = np.full(t.shape, np.nan)
    power_exact = (_col(results_df, f"skate_{side}_leg_power")[sel] if f"skate_{side}_leg_power" in results_df
                   else np.full(t.shape, np.nan))
    if f"skate_{other}_u" in results_df and f"skate_{other}_v" in results_df:
        swing = np.hypot(_col(results_df, f"skate_{other}_u")[sel], _col(results_df, f"skate_{other}_v")[sel])
    else:
        swing = np.full(t.shape, np.nan)
    return {"time": t, "force_lateral": F, "v": v, "v_dot": v_dot, "power_eq29": F * v_dot,
            "power_exact": power_exact, "extension": np.hypot(u, v), "swing_extension": swing}


def _average(t, p):
    """Eq. 28: (1/t_stroke) ∫ P dt by the trapezoidal rule over the samples, and the work."""
    ok = np.isfinite(p)
    if np.count_nonzero(ok) < 2:
        return float("nan"), float("nan")
    t, p = t[ok], p[ok]
    work = float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t)))
    span = float(t[-1] - t[0])
    return (work / span if span > 0 else float("nan")), work


def _peak(t, p, v_dot):
    if not np.isfinite(p).any():
        return float("nan"), float("nan"), float("nan")
    i = int(np.nanargmax(p))
    return float(p[i]), float(t[i]), float(v_dot[i])


def stroke_power(results_df, strokes) -> list[dict]:
    """Leg power per stroke of the active leg: eq. 29 and exact, eq. 28 averages.

    Parameters
    ----------
    results_df : pandas.DataFrame
        ``three-mass-2d`` results (``time``, ``active``, ``u_{s}``, ``v_{s}``,
        ``skate_{s}_force_lateral``, ``skate_{s}_leg_power``).
    strokes : list of dict
        ``ThreeMassResult.strokes`` (``side``, ``t_start``, ``t_end``,
        optional ``complete``, ``power_avg``).

    Returns
    -------
    list of dict, one per stroke
        ``stroke`` (index), ``side``, ``t_start``, ``t_end``, ``complete``,
        ``n_samples``, ``t_stroke`` (s, span of the samples used for eq. 28);
        ``eq29_power_avg`` (W, eq. 28 of ``F_T v̇``), ``eq29_work`` (J),
        ``eq29_power_peak`` (W), ``eq29_t_peak`` (s),
        ``eq29_extension_velocity_at_peak`` (m/s, v̇ at the peak);
        the same with prefix ``exact_`` for ``skate_{side}_leg_power``;
        ``model_power_avg`` (W, the model's RK4-integrated stroke average,
        over the stroke including the interval to the next switch sample);
        ``extension_velocity_max`` (m/s); ``leg_extension_max`` (m,
        sqrt(u^2 + v^2) of the active leg, horizontal part only: the 2D
        model has no vertical extension) and ``leg_extension_t_max`` (s);
        ``swing_leg_extension_max`` (m, the other leg, same proxy).
    """
    out = []
    for k, stroke in enumerate(strokes):
        s = stroke_series(results_df, stroke)
        t = s["time"]
        row = {"stroke": k, "side": stroke["side"], "t_start": float(stroke["t_start"]),
               "t_end": float(stroke["t_end"]), "complete": bool(stroke.get("complete", True)),
               "n_samples": int(t.size),
               "t_stroke": float(t[-1] - t[0]) if t.size >= 2 else float("nan")}
        for key in ("eq29", "exact"):
            avg, work = _average(t, s[f"power_{key}"])
            peak, t_peak, v_peak = _peak(t, s[f"power_{key}"], s["v_dot"])
            row.update({f"{key}_power_avg": avg, f"{key}_work": work, f"{key}_power_peak": peak,
                        f"{key}_t_peak": t_peak, f"{key}_extension_velocity_at_peak": v_peak})
        row["model_power_avg"] = float(stroke["power_avg"]) if stroke.get("power_avg") is not None \
            else float("nan")
        row["extension_velocity_max"] = float(np.nanmax(s["v_dot"])) if np.isfinite(s["v_dot"]).any() \
            else float("nan")
        if np.isfinite(s["extension"]).any():
            i = int(np.nanargmax(s["extension"]))
            row["leg_extension_max"], row["leg_extension_t_max"] = float(s["extension"][i]), float(t[i])
        else:
            row["leg_extension_max"] = row["leg_extension_t_max"] = float("nan")
        row["swing_leg_extension_max"] = float(np.nanmax(s["swing_extension"])) \
            if np.isfinite(s["swing_extension"]).any() else float("nan")
        out.append(row)
    return out


# --------------------------------------------------------------------------- checks
_SIDE = {"l": "left", "r": "right"}


def _where(row):
    return f"stroke {row['stroke']}, {_SIDE.get(row['side'], row['side'])} leg, {row['t_start']:.3f}-{row['t_end']:.3f} s"


def check_limits(results_df, strokes, limits: Limits, *, power: str = "eq29") -> tuple[dict, list[str]]:
    """Check a result against the physiology limits of Schwab et al. appendix 8.6.

    A limit is crossed when the value is strictly greater than it.

    - leg length: the horizontal extension sqrt(u^2 + v^2) of the active leg
      (and of the swinging leg) in any sample of any stroke > ``leg_length``;
    - maximal power: instantaneous leg power ``P`` > ``max_power_at(v̇)`` in
      any sample where the leg extends (v̇ > 0; worst sample = largest
      excess ``P - P_max``); at v̇ >= vmax the available power is 0, so any
      positive power there counts. Samples with v̇ <= 0 are outside the
      relation's domain (the leg is not extending): positive power there is
      counted in the report, not warned about;
    - average power: eq. 28 of a **complete** stroke > ``power_avg_max``
      (partial strokes at the trial ends are reported, not checked).

    Parameters
    ----------
    results_df, strokes
        As for :func:`stroke_power`.
    limits : Limits
    power : {"eq29", "exact"}
        Leg power checked: ``"eq29"`` (default) ``F_T v̇``, the quantity the
        seed's constraint and force-velocity relation are stated for; or
        ``"exact"``, the model's ``skate_{side}_leg_power`` (includes the steer
        term and skate inertia; its peaks need not coincide with v̇ > 0).

    Returns
    -------
    report : dict
        ``limits`` (values, units, sources), ``power`` used, ``checks``
        (``leg_length``, ``power_max``, ``power_avg``: each with
        ``checked``, ``note``, ``passed`` and the worst value), ``strokes``
        (:func:`stroke_power` rows) and ``not_checked`` (notes).
    warnings : list of str
        One sentence per crossed limit, with numbers, time and stroke.
    """
    if power not in ("eq29", "exact"):
        raise ParameterError(f"power must be 'eq29' or 'exact', got {power!r}")
    if not isinstance(limits, Limits):
        raise ParameterError("limits must be a skatesim.physiology.Limits")
    rows = stroke_power(results_df, strokes)
    series = [stroke_series(results_df, s) for s in strokes]
    checks, warnings, not_checked = {}, [], []
    label = "F_T dv/dt, eq. 29" if power == "eq29" else "exact leg power, skate_l/r_leg_power"

    # ---- leg length
    if limits.leg_length is None:
        note = "not checked: no leg length given"
        checks["leg_length"] = {"checked": False, "note": note}
        not_checked.append(note)
    else:
        L = limits.leg_length
        worst, over = None, []
        for row, s in zip(rows, series):
            for which, ext in (("active", s["extension"]), ("swing", s["swing_extension"])):
                if not np.isfinite(ext).any():
                    continue
                i = int(np.nanargmax(ext))
                row[f"leg_length_ok_{which}"] = bool(ext[i] <= L)
                if ext[i] > L:
                    over.append(row["stroke"])
                    if worst is None or ext[i] > worst[0]:
                        worst = (float(ext[i]), float(s["time"][i]), row, which)
        ext_max = max((r["leg_extension_max"] for r in rows if np.isfinite(r["leg_extension_max"])),
                      default=float("nan"))
        checks["leg_length"] = {
            "checked": True, "limit": L, "unit": "m", "passed": worst is None,
            "extension_max_active": ext_max,
            "strokes_over": sorted(set(over)),
            "note": "horizontal extension sqrt(u^2 + v^2) from the body point (the 2D model has no "
                    "vertical extension and no hip point): exceeding the limit is impossible, staying "
                    "under it does not prove the 3D leg fits",
        }
        if worst is not None:
            value, t_w, row, which = worst
            leg = "active" if which == "active" else "swinging"
            side = row["side"] if which == "active" else ("r" if row["side"] == "l" else "l")
            checks["leg_length"].update({"worst": value, "t_worst": t_w, "stroke_worst": row["stroke"],
                                         "leg_worst": leg, "side_worst": side})
            warnings.append(
                f"the horizontal extension sqrt(u^2 + v^2) of the {_SIDE[side]} leg ({leg}) reaches "
                f"{value:.3f} m at t = {t_w:.3f} s ({_where(row)}), more than the leg length {L:.3f} m; "
                f"{len(set(over))} of {len(rows)} strokes exceed it")

    # ---- maximal (instantaneous) power
    if limits.power_max is None:
        note = "not checked: no force-velocity relation given (f0, vmax)"
        checks["power_max"] = {"checked": False, "note": note}
        not_checked.append(note)
    else:
        fv = limits.power_max
        worst, over_strokes, n_over, n_outside = None, [], 0, 0
        for row, s in zip(rows, series):
            p = s[f"power_{power}"]
            avail = np.asarray(max_power_at(s["v_dot"], fv), float)
            excess = p - avail
            # The relation limits an *extending* leg: samples with v̇ <= 0 are
            # outside its domain (positive power there is the leg pulling the
            # skate inward) and are counted, not checked.
            extending = s["v_dot"] > 0
            outside = np.isfinite(p) & (p > 0) & ~extending
            n_outside += int(np.count_nonzero(outside))
            bad = np.isfinite(excess) & (excess > 0) & extending
            row["power_max_samples_over"] = int(np.count_nonzero(bad))
            if bad.any():
                n_over += int(np.count_nonzero(bad))
                over_strokes.append(row["stroke"])
                i = int(np.flatnonzero(bad)[np.argmax(excess[bad])])
                if worst is None or excess[i] > worst[0]:
                    worst = (float(excess[i]), float(p[i]), float(avail[i]), float(s["v_dot"][i]),
                             float(s["time"][i]), row)
        checks["power_max"] = {
            "checked": True, "relation": fv.describe(), "unit": "W", "passed": worst is None,
            "power": label, "optimal_velocity": optimal_velocity(fv),
            "power_max_at_optimum": max_power_at(optimal_velocity(fv), fv),
            "samples_over": n_over, "strokes_over": over_strokes,
            "samples_positive_power_not_extending": n_outside,
            "note": "leg extension velocity is dv/dt of eq. 29, the horizontal outward rate across the "
                    "blade; only extending samples (dv/dt > 0) are checked, positive power at dv/dt <= 0 "
                    "is counted in samples_positive_power_not_extending",
        }
        if worst is not None:
            excess, p, avail, v_w, t_w, row = worst
            checks["power_max"].update({"worst_power": p, "worst_limit": avail, "worst_excess": excess,
                                        "worst_extension_velocity": v_w, "t_worst": t_w,
                                        "stroke_worst": row["stroke"]})
            warnings.append(
                f"the instantaneous leg power ({label}) of {p:.0f} W at t = {t_w:.3f} s ({_where(row)}) "
                f"exceeds the {avail:.0f} W available at extension velocity {v_w:.3f} m/s "
                f"({fv.describe()}); {n_over} samples in {len(over_strokes)} strokes are over the limit")

    # ---- average power (eq. 28)
    if limits.power_avg_max is None:
        note = "not checked: no average (aerobic) power limit given"
        checks["power_avg"] = {"checked": False, "note": note}
        not_checked.append(note)
    else:
        P = limits.power_avg_max
        key = f"{power}_power_avg"
        complete = [r for r in rows if r["complete"] and np.isfinite(r[key])]
        over = [r for r in complete if r[key] > P]
        done = {r["stroke"] for r in complete}
        for r in rows:
            r["power_avg_ok"] = bool(r[key] <= P) if r["stroke"] in done else None
        checks["power_avg"] = {
            "checked": True, "limit": P, "unit": "W", "power": label, "passed": not over,
            "strokes_checked": [r["stroke"] for r in complete],
            "strokes_not_checked": [r["stroke"] for r in rows if r["stroke"] not in done],
            "strokes_over": [r["stroke"] for r in over],
            "power_avg_max_found": max((r[key] for r in complete), default=float("nan")),
            "note": "eq. 28 of the active leg per complete stroke; partial strokes at the trial ends "
                    "are not checked",
        }
        if over:
            w = max(over, key=lambda r: r[key])
            checks["power_avg"].update({"worst": w[key], "stroke_worst": w["stroke"]})
            warnings.append(
                f"the average leg power of {_where(w)} (eq. 28 of {label}) is {w[key]:.0f} W, more than "
                f"the available aerobic power {P:.0f} W; {len(over)} of {len(complete)} complete strokes "
                f"exceed it")

    report = {"limits": limits.describe(), "power": power, "checks": checks, "strokes": rows,
              "not_checked": not_checked}
    return report, warnings
