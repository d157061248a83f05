"""Runs behind the insight questions of docs/optimal.md (stroke time, steer-back, skater size).

Each function returns plain rows (dicts) so that the numbers quoted in the
documentation can be regenerated with one call.
"""

from __future__ import annotations

from dataclasses import replace

from ..models.three_mass_2d import ThreeMassParams
from .problem import OptimalSettings, default_limits
from .run import _params_and_initial, _row, _solve_one

__all__ = ["stroke_time_scan", "rider_comparison", "element_comparison", "default_insight_settings"]


def stroke_time_scan(params: ThreeMassParams, power_avg: float, periods, settings: OptimalSettings,
                     *, height=None, initial_speed: float = 8.6) -> list:
    """Best speed with the stroke-pair period fixed at each of ``periods`` (s).

    Shows how strongly the optimum prefers its stroke time: a flat curve
    means the stroke time is not determined by the model's speed optimum.
    Each point is warm-started from the previous one (periods ascending).
    """
    params, pat, v0, speed0, _ = _params_and_initial(params, "three-mass-2d", None, settings, initial_speed)
    lim = default_limits(params, power_avg, height=height)
    rows, z = [], None
    for T in sorted(float(p) for p in periods):
        prob, sol, res, df, sp_r, viol, viol_grid, spread = _solve_one(
            params, pat, v0, speed0, lim, replace(settings, near_optimal=0.0), z0=z, fixed_period=T)
        z = sol.z
        rows.append(_row(power_avg, sol, sp_r, viol, viol_grid, spread))
    return rows


def element_comparison(params: ThreeMassParams, power_avg: float, settings: OptimalSettings, *,
                       variants=((), ("steer",), ("u",)), height=None, initial_speed: float = 8.6) -> list:
    """Optimum with all coordinates free vs with some held constant over the cycle.

    ``("steer",)``: no steering at all (so no steering back at the end of the
    push-off); ``("u",)``: no fore-aft leg motion. If a restricted optimum is
    as fast as the free one, that element gains nothing in this model.
    """
    rows = []
    for const in variants:
        st = replace(settings, constant=tuple(const))
        params_, pat, v0, speed0, _ = _params_and_initial(params, "three-mass-2d", None, st, initial_speed)
        lim = default_limits(params_, power_avg, height=height)
        prob, sol, res, df, sp_r, viol, viol_grid, spread = _solve_one(params_, pat, v0, speed0, lim, st)
        rows.append({"constant": "+".join(const) or "none", **_row(power_avg, sol, sp_r, viol, viol_grid, spread)})
    return rows


def rider_comparison(riders, power_per_kg: float, settings: OptimalSettings, *,
                     k1_ref: float = 0.16, mass_ref: float = 66.0, initial_speed: float = 8.6) -> list:
    """Optimum for riders of different size with the same power per kg.

    Parameters
    ----------
    riders : sequence of (str, float, float)
        ``(name, height m, mass kg)``.
    power_per_kg : float
        W/kg; ``power_avg = power_per_kg * mass``.
    settings : OptimalSettings
    k1_ref, mass_ref : float
        Air-drag coefficient (N s^2/m^2) of the reference rider and its mass;
        ``k1`` is scaled by ``(mass / mass_ref)^(2/3)`` (frontal area of
        geometrically similar bodies, an assumption), the leg reach by the
        height and ``f0`` by the mass (:func:`default_limits`).
    """
    rows = []
    for name, height, mass in riders:
        p = ThreeMassParams(mass=float(mass), k1=k1_ref * (mass / mass_ref) ** (2.0 / 3.0))
        params, pat, v0, speed0, _ = _params_and_initial(p, "three-mass-2d", None, settings, initial_speed)
        lim = default_limits(params, power_per_kg * mass, height=height)
        prob, sol, res, df, sp_r, viol, viol_grid, spread = _solve_one(params, pat, v0, speed0, lim, settings)
        row = _row(power_per_kg * mass, sol, sp_r, viol, viol_grid, spread)
        rows.append({"rider": name, "height": height, "mass": mass, "k1": params.k1, "leg_max": lim.leg_max,
                     "speed_initial": speed0, **row})
    return rows


def default_insight_settings() -> OptimalSettings:
    """The coarse settings of the documented runs."""
    return replace(OptimalSettings(), n_harmonics=4, n_steps=30, n_intervals=30, n_check=120)
