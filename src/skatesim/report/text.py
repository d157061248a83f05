"""Plain-text summaries for the terminal."""

from __future__ import annotations

__all__ = ["format_speed_skating_summary"]


def format_speed_skating_summary(summary: dict) -> str:
    """Plain-text summary of a speed-skating analysis (three-mass-2d, two-mass-3d) for the terminal."""
    lines = [f"skatesim {summary.get('skatesim_version', '')}: model {summary['model']} on trial "
             f"{summary['trial']!r} ({summary['samples']} samples, {summary['duration']:.2f} s)"]
    lines.append("parameters:")
    for name, p in summary["parameters"].items():
        lines.append(f"  {name:6s} = {p['value']:<10.6g} {p['unit']:10s} [{p['source']}]")
    fit = summary.get("fit")
    if fit:
        lines.append(f"fit: J_min {fit['objective_J_min']:.4g} after {fit['n_simulations_total']} simulations "
                     f"({fit['wall_time_s']:.1f} s for the fit itself, {len(fit['starts'])} starts); {fit['message']}")
    sw = summary["switching"]
    lines.append(f"skate switches: {len(sw['times'])} by {sw['method']}")
    if sw.get("refinement") == "kink" and sw.get("uncertainty_max_samples") is not None:
        lines.append(f"  each instant refined to the kink of the measured positions, to a fraction of a sample "
                     f"(largest uncertainty {sw['uncertainty_max_samples']:.2f} sample, 1 SD)")
    lines.append(f"mean speed: {summary['mean_speed']:.3f} m/s ({summary['mean_speed_kmh']:.1f} km/h) simulated, "
                 f"{summary['mean_speed_measured']:.3f} m/s measured")
    m = summary["metrics"]
    j = m.get("J_min")
    lines.append(f"J_min (eq. 24) = {j:.3g} over {', '.join(m['J_min_variables'])}" if j is not None
                 else "J_min: not available")
    lines.append(f"  {'variable':10s} {'E_j':>11s} {'R_j':>10s} {'RMSE':>10s}  unit")
    for name, row in m["variables"].items():
        e = row.get("E")
        lines.append(f"  {name:10s} {(f'{e:.4g}' if e is not None else '-'):>11s} {row['R']:>10.4g} "
                     f"{row['RMSE']:>10.4g}  {row['unit']}")
    e = summary["energy"]
    lines.append(f"energy (J): legs {e['work_legs']:.1f}, air {e['work_air']:.1f}, ice {e['work_ice']:.1f}, "
                 f"switches {e['switch_loss'] + e['input_jump']:.1f}, change of kinetic {e['delta_kinetic']:.1f}, "
                 f"balance residual {e['residual']:.2g}")
    complete = [st for st in summary.get("strokes", []) if st.get("complete")]
    if complete:
        avg = [st["power_avg"] for st in complete]
        peak = [st["power_peak"] for st in complete]
        lines.append(f"leg power per complete stroke: average {min(avg):.0f}-{max(avg):.0f} W (eq. 28), "
                     f"peak {min(peak):.0f}-{max(peak):.0f} W")
    for w in summary.get("warnings", []):
        lines.append(f"warning: {w}")
    return "\n".join(lines)
