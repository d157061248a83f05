"""Presentation of the optimal technique: terminal text, figures and the HTML page.

Every function takes an :class:`skatesim.optimal.OptimalResult` (the text
formatters also take its ``summary`` dict). Computing the result
(:func:`~skatesim.optimal.run_optimize`, :func:`~skatesim.optimal.run_min_power`)
and writing it (:func:`~skatesim.optimal.write_optimize`,
:func:`~skatesim.optimal.write_min_power`) live in :mod:`skatesim.optimal`.
"""

from __future__ import annotations

__all__ = ["format_optimize", "format_min_power", "optimize_figures", "render_optimize_report"]


def _summary(result_or_summary) -> dict:
    return result_or_summary.summary if hasattr(result_or_summary, "summary") else result_or_summary


def format_optimize(result, name: str | None = None) -> str:
    """Plain-text summary of :func:`run_optimize`'s result (limits with their sources included).

    Parameters
    ----------
    result : OptimalResult or dict
        The result, or its ``summary``.
    name : str, optional
        Trial name for the heading (default: the summary's ``trial``, if any).
    """
    s = _summary(result)
    name = name if name is not None else s.get("trial") or ""
    lines = [f"optimal technique{f' for {name!r}' if name else ''} at {s['power_avg_limit']:g} W "
             f"({s['model']}, mass {s['params']['mass']:g} kg, k1 {s['params']['k1']:g} N s^2/m^2, "
             f"mu {s['params']['mu']:g}):",
             f"  mean speed {s['speed_initial']:.3f} m/s (initial pattern) -> {s['speed_optimal']:.3f} m/s "
             f"(optimum, {100 * s['speed_gain_relative']:+.1f} %), {s['speed_resimulated']:.3f} m/s re-simulated; "
             f"drag limit at this power {s['speed_drag_limit']:.3f} m/s"
             + ("" if s.get("initial_feasible", True) else
                "; the initial pattern breaks the limits, so its speed is no lower bound"),
             f"  stroke time {s['stroke_time']:.3f} s; positive power {s['power_avg']:.1f} W "
             f"(active leg net {s['power_avg_active_leg']:.1f} W)"]
    if s.get("near_optimal"):
        no = s["near_optimal"]
        lines.append(f"  techniques within {100 * no['fraction']:g} % of the best speed: stroke time "
                     f"{no['stroke_time_min']:.3f} to {no['stroke_time_max']:.3f} s")
    lines.append("  limits used:")
    for k, v in s["limits"].items():
        lines.append(f"    {k} = {v['value']} {v['unit'] if 'unit' in v else ''}  [{s['limit_sources'].get(k, '')}]")
    active = [k for k, v in s["active_constraints"].items() if v["active"]]
    lines.append(f"  active constraints: {', '.join(active) if active else 'none'}")
    for k, v in (s.get("violations") or {}).items():
        lines.append(f"  largest re-simulated violation of {k}: {v:.3g}")
    lines.append(f"  solver: {s['solver']['message']}, {s['solver']['seconds']:.1f} s "
                 f"(+ {s['solver']['build_seconds']:.1f} s building the NLP)")
    return "\n".join(lines)


def format_min_power(result) -> str:
    """Plain-text summary of :func:`run_min_power`'s result (or its ``summary``), for the CLI."""
    s = _summary(result)
    active = [k for k, v in s["active_constraints"].items() if v["active"] and k != "power_avg"]
    worst = {k: v for k, v in s["violations"].items() if v > 0}
    lines = [f"least average power for {s['target_speed']:.3f} m/s ({s['model']}, mass {s['params']['mass']:g} kg):",
             f"  power {s['power_min']:.1f} W (positive leg power {s['power_positive']:.1f} W, eq. 29 "
             f"{s['power_avg_eq29']:.1f} W); drag and friction alone at this speed {s['power_drag_limit']:.1f} W "
             f"(ratio {s['power_min_over_drag_limit']:.3f})",
             f"  speed {s['speed_optimal']:.4f} m/s optimum, {s['speed_resimulated']:.4f} m/s re-simulated; "
             f"stroke time {s['stroke_time']:.3f} s",
             f"  other active constraints: {', '.join(active) if active else 'none'}",
             "  re-simulated violations: " + (", ".join(f"{k} {v:.3g}" for k, v in worst.items()) or "none"),
             f"  solver: IPOPT {s['solver']['status']}, {s['solver']['iterations']} iterations, "
             f"{s['solver']['seconds']:.1f} s (+ {s['solver']['build_seconds']:.1f} s building the NLP)"]
    return "\n".join(lines)


def optimize_figures(result) -> list:
    """``(title, Figure, caption)`` of every figure of the forward problem's report, in order."""
    from . import optimal_figures as of

    s = result.summary
    opt = result.table
    init = result.initial.table if result.initial is not None else None
    figs = [("Leg extensions and steer", of.fig_pattern(opt, init), "optimal (solid) vs initial (dashed), left leg"),
            ("Body path", of.fig_path(opt, init), "top view"),
            ("Forces and power", of.fig_forces_power(opt, init),
             "lateral ice force and leg power of the active leg")]
    if s.get("sweep"):
        bounds = [b / 2 for b in s["settings"]["period_bounds"]]
        figs.append(("Power sweep", of.fig_sweep(s["sweep"], bounds),
                     "speed against average power; band: stroke times of techniques within "
                     f"{100 * s['settings']['near_optimal']:g} % of the best speed (dotted: the stroke-time "
                     "bounds)"))
    return figs


def render_optimize_report(result, pngs=None) -> str:
    """Self-contained HTML page of :func:`run_optimize`'s result.

    ``pngs``: ``(title, png bytes, caption)`` of the figures if already
    rendered (default: :func:`optimize_figures`, rendered here).
    """
    from .html import figure_png, render_page, table_html

    s = result.summary
    if pngs is None:
        pngs = [(title, figure_png(fig), cap) for title, fig, cap in optimize_figures(result)]
    rows = [[k, s[k]] for k in ("speed_initial", "speed_optimal", "speed_resimulated", "speed_gain",
                                "speed_drag_limit", "power_avg", "power_avg_net", "power_avg_active_leg",
                                "switch_work_per_stroke", "stroke_time")]
    if s["near_optimal"]:
        no = s["near_optimal"]
        rows += [["near-optimal stroke time min (s)", no["stroke_time_min"]],
                 ["near-optimal stroke time max (s)", no["stroke_time_max"]]]
    sources = s.get("limit_sources", {})
    limits = [[k, v.get("value") if isinstance(v, dict) else v, v.get("unit", "") if isinstance(v, dict) else "",
               sources.get(k, "")] for k, v in s["limits"].items()]
    blocks = [("Summary", table_html(["quantity", "value"], rows, (False, True))),
              ("Limits used", table_html(["limit", "value", "unit", "source"], limits, (False, True, False, False))),
              ("Active constraints at the optimum (smallest slack)",
               table_html(["constraint", "smallest slack", "unit", "active"],
                          [[k, v["min_slack"], v["unit"], v["active"]] for k, v in s["active_constraints"].items()],
                          (False, True, False, False))),
              ("Constraint violations (re-simulated; 0 = satisfied)",
               table_html(["constraint (unit)", "refined grid", "optimiser grid"],
                          [[k, v, s["violations_on_optimiser_grid"].get(k, float("nan"))]
                           for k, v in s["violations"].items()], (False, True, True)))]
    pps = s["power_per_stroke"]
    blocks.append(("Power per stroke (re-simulated; W)",
                   table_html(["pattern", "side", "start (s)", "duration (s)", "positive, both legs",
                               "active leg (eq. 28)", "F_T v' (eq. 29)"],
                              [[name, r["side"], r["t_start"], r["duration"], r["power_positive"],
                                r["power_active"], r["power_eq29"]] for name in ("optimal", "initial")
                               for r in pps[name]], (False, False, True, True, True, True, True))))
    if s.get("sweep"):
        keys = list(s["sweep"][0])
        blocks.append(("Power sweep", table_html(keys, [[r[k] for k in keys] for r in s["sweep"]],
                                                 [True] * len(keys))))
    return render_page("skatesim optimize", blocks, pngs)
