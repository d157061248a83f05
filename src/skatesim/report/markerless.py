"""Report of a ``point-mass-grf`` analysis: Figs. 2–7 and Tables 2–3 of Zhu et al.

:func:`write_markerless_report` writes ``fig_*.png`` and a self-contained
``report.html`` into a folder, from the analysis' summary and data frames;
:func:`format_markerless_summary` is the terminal text.
"""

from __future__ import annotations

import numpy as np

from ..grf.blade import FORCE_COLUMNS
from .html import table_html, write_page

__all__ = ["markerless_figures", "markerless_blocks", "write_markerless_report", "format_markerless_summary"]

_VARS = ("com_x", "com_y", "com_z", "com_vx", "com_vy", "com_vz")


def _events(summary):
    from ..kinematics.strokes import Stroke, StrokeEvents
    ev = summary["stroke_events"]
    strokes = [Stroke(s["side"], s["t_on"], s["t_off"], s["truncated_on"], s["truncated_off"])
               for s in ev["strokes"]]
    return StrokeEvents(tuple(strokes), ev["t_start"], ev["t_end"])


def markerless_figures(summary, results, measured, inputs) -> list[tuple[str, str, object, str]]:
    """(file stem, title, Figure, caption) of every figure, in report order."""
    from .markerless_figures import (fig_com_approaches, fig_com_raw_filtered, fig_pose_angles,
                                     fig_skate_forces, fig_stroke_detection)
    t = results["time"].to_numpy()
    events = _events(summary)
    weight = summary["parameters"]["mass"]["value"] * summary["parameters"]["g"]["value"]
    com = measured[[f"com_{a}" for a in "xyz"]].to_numpy()
    vel = measured[[f"com_v{a}" for a in "xyz"]].to_numpy()
    figs = []
    if "com_raw_x" in measured:
        figs.append(("fig_com", "COM raw vs filtered (Fig. 2)",
                     fig_com_raw_filtered(t, measured[[f"com_raw_{a}" for a in "xyz"]].to_numpy(), com),
                     "Whole-body COM of the 15-segment model (eq. 10) and its robust-LOESS filtered path."))
    figs.append(("fig_pose", "Steer and lean (Fig. 3)",
                 fig_pose_angles(t, {k: inputs[k].to_numpy() for k in
                                     ("skate_l_steer", "skate_r_steer", "skate_l_lean", "skate_r_lean")},
                                 events),
                 "Blade heading (project convention) and lean (positive medial) as used by the model."))
    if "knee_l_angle" in inputs:
        figs.append(("fig_strokes", "Stroke detection (Fig. 4)",
                     fig_stroke_detection(t, inputs["knee_l_angle"].to_numpy(), inputs["knee_r_angle"].to_numpy(),
                                          inputs["front_distance"].to_numpy(), events),
                     "Knee angles and the vertical distance of the blade fronts; foot-on dashed, foot-off solid."))
    ref = measured[list(FORCE_COLUMNS)].to_numpy() if all(c in measured for c in FORCE_COLUMNS) else None
    optimized = "optimized" in summary["approaches"]
    uo_cols = [f"unopt_{c}" for c in FORCE_COLUMNS] if optimized else list(FORCE_COLUMNS)
    figs.append(("fig_forces_unoptimized", "Unoptimised forces (Fig. 5)",
                 fig_skate_forces(t, results[uo_cols].to_numpy(), weight, title="Unoptimised forces",
                                  reference=ref, reference_label="trial's forces", events=events),
                 "Default (Table 4 centre) force curves on the detected strokes."))
    approaches = {"unoptimized": (
        results[[f"unopt_com_sim_{a}" if optimized else f"com_sim_{a}" for a in "xyz"]].to_numpy(),
        np.gradient(results[[f"unopt_com_sim_{a}" if optimized else f"com_sim_{a}" for a in "xyz"]].to_numpy(),
                    t, axis=0) if optimized else results[[f"com_sim_v{a}" for a in "xyz"]].to_numpy())}
    if optimized:
        approaches["optimized"] = (results[[f"com_sim_{a}" for a in "xyz"]].to_numpy(),
                                   results[[f"com_sim_v{a}" for a in "xyz"]].to_numpy())
    figs.append(("fig_com_approaches", "COM of both approaches (Fig. 6)", fig_com_approaches(t, com, vel, approaches),
                 "Simulated COM (eq. 16) from the measured initial state against the filtered measurement."))
    if optimized:
        figs.append(("fig_forces_optimized", "Optimised forces (Fig. 7)",
                     fig_skate_forces(t, results[list(FORCE_COLUMNS)].to_numpy(), weight, title="Optimised forces",
                                      reference=ref, reference_label="trial's forces", events=events),
                     "Forces of the bounded least-squares solve (eqs. 13-14) for the best GA candidate."))
    return figs


def markerless_blocks(summary) -> list[tuple[str, str]]:
    """(heading, html) blocks: overview, parameters, strokes, Table 2, Table 3."""
    blocks = []
    warn = summary.get("warnings") or []
    if warn:
        blocks.append(("Warnings", "<ul>" + "".join(f"<li>{w}</li>" for w in warn) + "</ul>"))
    over = [["input", summary["input"]], ["samples", summary["samples"]], ["duration (s)", summary["duration"]],
            ["mean forward speed, measured (m/s)", summary["mean_speed_measured"]],
            ["air drag", summary["drag_law"]]]
    if "error_reduction_percent" in summary:
        g = summary["genetic_algorithm"]
        over += [["error reduction (J_UO - J_O)/J_UO (%)", summary["error_reduction_percent"]],
                 ["GA generations / evaluations", f"{g['generations']} / {g['evaluations']}"],
                 ["GA wall time (s)", g["time_s"]], ["GA stopped", g["stopped"]]]
    blocks.append(("Overview", table_html(["item", "value"], over, [False, True])))
    params = [[k, p["value"], p["unit"], p["source"]] for k, p in summary["parameters"].items()]
    blocks.append(("Parameters", table_html(["name", "value", "unit", "source"], params,
                                            [False, True, False, False])))
    rows = [[s["stroke"], s["side"], s["t_on"], s["t_off"], s["duration"], "yes" if s["truncated"] else ""]
            for s in summary["strokes"]]
    blocks.append(("Strokes", table_html(["stroke", "skate", "foot-on (s)", "foot-off (s)", "duration (s)",
                                          "cut by the trial's start or end"], rows, [True, False, True, True, True, False])))
    names = list(summary["approaches"])
    rows = []
    for v in _VARS:
        rows.append([f"R {v}"] + [summary["approaches"][a]["R"][v] for a in names])
    for v in _VARS:
        rows.append([f"E {v}"] + [summary["approaches"][a]["E"][v] for a in names])
    rows.append(["J (%)"] + [summary["approaches"][a]["J"] for a in names])
    note = ("<p class='note'>R: mean absolute residual (eq. 19; m, m/s). E: mean squared error over the "
            "squared measured range (eq. 17), as a fraction, the numbers Table 2 prints under '%'. "
            "J = 100 mean(E) in percent (eq. 20). Axes are the project frame: x forward, y left, z up.</p>")
    blocks.append(("Residuals and errors (Table 2 layout)",
                   table_html(["variable"] + names, rows, [False] + [True] * len(names)) + note))
    for a in names:
        fe = summary["approaches"][a].get("force_error_vs_measured")
        if fe:
            rows = [[c, fe[c]["rmse_N"], fe[c]["rmse_pct_bw"], fe[c]["max_abs_pct_bw"], fe[c]["bias_pct_bw"]]
                    for c in FORCE_COLUMNS]
            blocks.append((f"Force error vs the trial's forces: {a}",
                           table_html(["force", "RMS (N)", "RMS (% BW)", "max |error| (% BW)", "bias (% BW)"],
                                      rows, [False, True, True, True, True])))
    key = "optimized_parameters" if "optimized_parameters" in summary else "unoptimized_parameters"
    rows = [[r["stroke"], r["skate"], r["force"], r["t1_pct_T"], r["F1_pct_BW"], r["t2_pct_T"], r["F2_pct_BW"],
             r["scale"]] for r in summary[key]]
    title = "Optimised force parameters (Table 3 layout)" if key == "optimized_parameters" else \
        "Force parameters used (Table 4 centres; run with --optimize to fit them)"
    blocks.append((title, table_html(["stroke", "skate", "force", "t1 (%T)", "F1 (%BW)", "t2 (%T)", "F2 (%BW)",
                                      "Scale"], rows, [True, False, False, True, True, True, True, True])))
    return blocks


def write_markerless_report(out_dir, summary, results, measured, inputs) -> list[str]:
    """Write the figures (``fig_*.png``) and ``report.html`` into ``out_dir``; returns the paths."""
    return write_page(out_dir, f"skatesim report — {summary['trial']} ({summary['model']})",
                      markerless_blocks(summary), markerless_figures(summary, results, measured, inputs))


def format_markerless_summary(summary: dict) -> str:
    """Plain-text summary for the terminal."""
    lines = [f"skatesim {summary.get('skatesim_version', '')}: model {summary['model']} on trial "
             f"{summary['trial']!r} ({summary['samples']} samples, {summary['duration']:.2f} s, "
             f"input: {summary['input']})", "parameters:"]
    for name, p in summary["parameters"].items():
        lines.append(f"  {name:6s} = {p['value']:<10.6g} {p['unit']:10s} [{p['source']}]")
    lines.append(f"air drag: {summary['drag_law']}")
    lines.append(f"strokes: {len(summary['strokes'])}")
    for s in summary["strokes"]:
        cut = " (cut by the trial's start or end; curve over the median duration)" if s["truncated"] else ""
        lines.append(f"  {s['stroke']}: {s['side']} on {s['t_on']:.3f} s, off {s['t_off']:.3f} s{cut}")
    for name, a in summary["approaches"].items():
        lines.append(f"{name}: J = {a['J']:.4g} % (eq. 20); R com x/y/z = "
                     + "/".join(f"{a['R'][f'com_{c}']:.3g}" for c in "xyz") + " m")
        fe = a.get("force_error_vs_measured")
        if fe:
            lines.append("  force error vs the trial's forces (RMS, % body weight): "
                         + ", ".join(f"{c.replace('skate_', '')} {fe[c]['rmse_pct_bw']:.1f}" for c in FORCE_COLUMNS))
    if "error_reduction_percent" in summary:
        g = summary["genetic_algorithm"]
        lines.append(f"error reduction (J_UO - J_O) / J_UO = {summary['error_reduction_percent']:.1f} %; "
                     f"GA: {g['generations']} generations, {g['evaluations']} evaluations, {g['time_s']:.1f} s "
                     f"({g['stopped']})")
    for w in summary.get("warnings", []):
        lines.append(f"warning: {w}")
    return "\n".join(lines)
