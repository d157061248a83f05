"""Presentation of a ski-skating analysis: the terminal summary and the report.

:func:`format_ski_summary` renders the summary of
:func:`skatesim.analyze` with ``ski-leg-inverse`` or ``ski-leg-forward``
for the terminal; :func:`write_ski_report` writes ``fig_*.png``, the leg
animation and a self-contained ``report.html`` from the summary dict and the
results / measured / inputs DataFrames of the :class:`~skatesim.results.Analysis`:
the figures of :mod:`skatesim.report.ski_figures`, the leg sequence and
animation of :mod:`skatesim.report.ski_animation` and a page built with
:func:`skatesim.report.html.render_page` (inline CSS, base64 PNGs, no
timestamps: the same inputs give the same bytes).

Example (about 6 s)::

    import skatesim
    from skatesim.io.native import read_trial
    from skatesim.virtual.examples import example_path
    a = skatesim.analyze(read_trial(example_path("ski-skating-bruzzo2016")), model="ski-leg-inverse")
    print(format_ski_summary(a.summary))
    write_ski_report("out", a.summary, a.results, a.measured, a.inputs)
"""

from __future__ import annotations

import base64
import html as _html
import os

import numpy as np

from . import ski_figures as SF
from .html import table_html, write_page
from .ski_animation import leg_animation_gif, leg_sequence_figure
from .ski_forward import forward_sensitivity_section

#: File of the animated leg motion written next to the figures.
ANIMATION_FILE = "ski_animation.gif"

__all__ = ["format_ski_summary", "write_ski_report", "ski_figures", "ski_blocks", "ANIMATION_FILE"]

_INV = "Bruzzo et al. (Sports Engineering)"
_FWD = "Bruzzo et al. 2013"


def _case(summary) -> str:
    return summary.get("case") or summary.get("trial", "")


def _verdict(v):
    return {True: "agrees", False: "differs", None: "not comparable"}[v]


def _paper_marks(summary):
    marks = []
    for c in summary.get("comparison_with_paper", []):
        if c["item"] == "dwell" and c.get("paper_value") is not None:
            marks.append((c["paper_value"], f"paper: dwell {c['paper_value']:g} s"))
        if c["item"] == "push (resultant)" and c.get("paper_value") is not None:
            marks.append((c["paper_value"], f"paper: push {c['paper_value']:g} s"))
    return marks


def ski_figures(summary, results, measured, inputs) -> list:
    """(file stem, title, Figure, caption) of every figure, in report order."""
    figs = []
    if summary["model"] == "ski-leg-inverse":
        marks = _paper_marks(summary)
        figs.append(("fig_ski_resultant", f"Resultant force ({_INV} Fig. 12)",
                     SF.fig_ski_forces(results, summary["weight"], marks, measured),
                     "Magnitude of the force between leg and ski; dashed: the times the paper names; "
                     "dash-dot: body weight; shaded (if computed): the spread of the printed precision of "
                     "Tables 3-4; brown dashed (if computed): the same inputs with the other knee."))
        figs.append(("fig_ski_components", "Propulsive, lateral and vertical force (Figs. 14-16)",
                     SF.fig_ski_components(results, marks, measured),
                     "Global x, y, z components of the force of the ski on the leg (project frame: x forward, "
                     "y left, z up; positive vertical = the leg presses the ski down)."))
        figs.append(("fig_ski_leg", "Leg joints (Figs. 10-11, 17)", SF.fig_ski_leg_views(results, measured),
                     "Ankle, knee and hip of the model; dotted: the hip where the measured (fitted) thigh "
                     "angles put it (with the ball knee the model follows them; the hinge knee cannot)."))
        figs.append(("fig_ski_angles", "Prescribed kinematics", SF.fig_ski_angles(inputs),
                     "The fitted (eq. 22) lower-leg angles, the knee angle of C17 and the fitted thigh angles of the "
                     "simulated leg (project frame)."))
        ff = summary["fourier_fit_resultant"]
        t = results["time"].to_numpy()
        y = results["force_resultant"].to_numpy()
        fit = measured["force_resultant_fourier"].to_numpy()
        figs.append(("fig_ski_fourier", "Free-w Fourier fit of the resultant (eq. 22, Figs. 5-6)",
                     SF.fig_fourier_fit(t, y, fit, label="resultant force", unit="N", r=ff["pearson_r"], w=ff["w"]),
                     "The paper's smoothing procedure applied to the model's resultant, with the residual histogram."))
        figs.append(("fig_ski_bland_altman_fit", "Bland-Altman: Fourier fit vs model resultant (Fig. 13 layout)",
                     SF.fig_bland_altman(fit, y, "fit - model resultant", "N"),
                     "Agreement of the eq. 22 fit with the series it smooths."))
        for c in ("force_resultant", "force_vertical", "force_propulsive", "force_lateral"):
            if f"{c}_measured" in measured and np.isfinite(measured[f"{c}_measured"].to_numpy()).sum() >= 2:
                m = measured[f"{c}_measured"].to_numpy()
                figs.append((f"fig_ski_bland_altman_{c}", f"Bland-Altman: model vs measured {c} (Fig. 13)",
                             SF.fig_bland_altman(results[c].to_numpy(), m, f"{c}, model - measured", "N"),
                             "Bias and 95 % limits of agreement (bias ± 1.96 SD)."))
    else:
        paper_v = next((c["paper_value"] for c in summary.get("comparison_with_paper", [])
                        if c["item"] == "travel velocity"), None)
        figs.append(("fig_ski_com", f"Centre of mass ({_FWD} Fig. 13)", SF.fig_ski_com(results),
                     "Skier CM (lower + upper leg bodies) over all strides, project frame."))
        figs.append(("fig_ski_velocity", f"Travel velocity ({_FWD} Table 3)",
                     SF.fig_ski_velocity(results, summary["travel_velocity"], paper_v),
                     summary.get("travel_velocity_definition", "")))
        if inputs is not None and len(inputs):
            figs.append(("fig_ski_profiles", "Stride inputs", SF.fig_ski_profiles(inputs),
                         "The trial's samples of one stride and their eq. 19 fits (as a left stride; mirrored "
                         "for right strides)."))
            fit = summary["input_fits"]["push_force"]
            t = inputs["time"].to_numpy()
            figs.append(("fig_ski_fourier_push", "Free-w Fourier fit of the push-off force (eq. 19, Fig. 12)",
                         SF.fig_fourier_fit(t, inputs["push_force"].to_numpy(), inputs["push_force_fit"].to_numpy(),
                                            label="push-off force", unit="N", r=fit["pearson_r"], w=fit["w"]),
                         f"{_FWD} report r = 0.9813 for their (measured) push-off force."))
            figs.append(("fig_ski_bland_altman_push", "Bland-Altman: fit vs push-off samples",
                         SF.fig_bland_altman(inputs["push_force_fit"].to_numpy(), inputs["push_force"].to_numpy(),
                                             "push-off force, fit - samples", "N"),
                         "Bias and 95 % limits of agreement of the eq. 19 fit."))
    window = "the push" if summary["model"] == "ski-leg-inverse" else "the last stride"
    figs.append(("fig_ski_sequence", f"Leg sequence ({_INV} Fig. 17)", leg_sequence_figure(results),
                 f"Ski, lower leg and upper leg at equal time steps over {window}, coloured by time; side, rear "
                 "and top view in the project frame (x forward, y left, z up)."))
    return figs


def _animation_block(path, model) -> tuple:
    """(heading, html) of the GIF, embedded as base64 so that report.html stays self-contained."""
    with open(path, "rb") as fh:
        data = base64.b64encode(fh.read()).decode("ascii")
    window = "the push" if model == "ski-leg-inverse" else "the last two strides (one of each leg)"
    caption = f"The leg motion over {window}, in slow motion; also written as {ANIMATION_FILE}."
    return ("Animation of the leg (Fig. 17)",
            f'<figure><img alt="leg animation" src="data:image/gif;base64,{data}">'
            f"<figcaption>{_html.escape(caption)}</figcaption></figure>")


def _fmt_value(v):
    if isinstance(v, list):
        return ", ".join(f"{a} {b}" if isinstance(a, str) else str(a) for a, b in v)
    return v


def _fits_block(summary, heading) -> tuple:
    rows = [[k, f.get("unit", ""), f["w"], f["pearson_r"], f["rms"], f.get("max_abs_residual")]
            for k, f in summary.get("input_fits", {}).items()]
    return (heading, table_html(["signal", "unit", "w (rad/s)", "Pearson r", "RMS", "max |residual|"], rows,
                                [False, False, True, True, True, True])
            + "<p class='note'>Free-w Fourier series, cos-first, fitted to the samples; the model is driven by "
              "the fits and their analytic derivatives.</p>")


def _num(v, fmt):
    return "–" if v is None else fmt.format(v)


#: Rows of the knee and band tables: (feature key, label, format).
_FEATURE_ROWS = (("mean_resultant", "mean resultant (N)", "{:.0f}"), ("dwell_time", "dwell time (s)", "{:.3f}"),
                 ("dwell_value", "dwell value (N)", "{:.0f}"), ("push_time", "push peak time (s)", "{:.3f}"),
                 ("push_value", "push peak value (N)", "{:.0f}"),
                 ("min_snow_normal", "min snow normal force (N)", "{:.0f}"))


def _knee_block(summary):
    kc = summary.get("knee_comparison")
    if not kc or "ball" not in kc or "hinge" not in kc:
        return None
    rows = [[label, _num(kc["ball"].get(k), f), _num(kc["hinge"].get(k), f)] for k, label, f in _FEATURE_ROWS]
    note = ("<p class='note'>Ball knee: the thigh follows its three measured angles (Table 4). Hinge (the paper's "
            "revolute knee, C12-C16 with C17): the thigh's roll and heading copy the shank's, Table 4's phi^3 and "
            "theta^3 are not used; the shank's roll fit accelerates hard at the end of the window, and the "
            "hinge's curve has no push peak and a negative snow force there. The dwell is the minimum between the "
            f"touch-down peak and the push peak (or the end of the rise). Step {kc['h']:g} s. This run: "
            f"{_html.escape(str(summary.get('knee', 'ball')))} knee.</p>")
    return ("Knee joint: ball vs hinge", table_html(["feature", "ball knee", "hinge knee"], rows,
                                                    [False, True, True]) + note)


def _band_block(summary):
    b = summary.get("precision_band")
    if not b:
        return ("Printed precision of Tables 3-4", "<p class='note'>Not computed; run with the option "
                "precision_band=32 (about 1 s per draw) for the spread the printed digits of the Fourier "
                "coefficients put on the force curve and on every feature.</p>") \
            if summary.get("input_fits") and summary.get("case") == "ski-skating-bruzzo2016" else None
    f = summary.get("features", {})
    rows = []
    for k, label, fmt in _FEATURE_ROWS:
        v = b["features"].get(k, {})
        rows.append([label, _num(f.get(k), fmt), _num(v.get("p05"), fmt) + " – " + _num(v.get("p95"), fmt),
                     _num(v.get("min"), fmt) + " – " + _num(v.get("max"), fmt), v.get("missing", 0)])
    note = (f"<p class='note'>{b['n']} draws (seed {b['seed']}), each coefficient of Tables 3-4 uniform within half "
            "a unit of its last printed digit (the psi columns are printed to 0.1 rad and 1 rad with terms of "
            "10^5 rad that cancel); each draw minus the printed coefficients, run at a step of "
            f"{b['h_band']:g} s, is added to this run. Resultant band width: up to {b['curve_width_max']:.0f} N "
            f"(min-max), {b['curve_width_p05_p95_max']:.0f} N (5-95 %); mean {b['curve_width_mean']:.0f} N. "
            "'missing': draws whose curve has no such feature.</p>")
    return (f"Printed precision of Tables 3-4 ({b['knee']} knee)",
            table_html(["feature", "this run", "5-95 %", "min-max", "missing"], rows,
                       [False, True, False, False, True]) + note)


def _steady(summary) -> str:
    v = summary.get("travel_velocity_steady")
    if v is None:
        return "not estimated"
    u = summary.get("travel_velocity_steady_uncertainty")
    return f"{v:.3f} ± {u:.2g}" if u is not None else f"{v:.3f}"


def ski_blocks(summary) -> list:
    """(heading, html) blocks of the page."""
    blocks = []
    over = [["model", summary["model"]], ["case", _case(summary)], ["trial", summary.get("trial")],
            ["description", summary.get("description")], ["paper", summary.get("paper")],
            ["samples", summary["samples"]], ["duration (s)", summary["duration"]]]
    if summary["model"] == "ski-leg-forward":
        over += [["travel velocity (m/s)", summary["travel_velocity"]],
                 ["definition", summary["travel_velocity_definition"]],
                 ["steady travel velocity, the asymptote (m/s)",
                  _steady(summary)],
                 ["final forward velocity (m/s)", summary["final_velocity"]]]
    else:
        over += [["body weight m g (N)", summary["weight"]],
                 ["mean resultant / weight", summary["mean_resultant_over_weight"]]]
    blocks.append(("Overview", table_html(["item", "value"], over, [False, True])))
    warn = summary.get("warnings") or []
    if warn:
        blocks.append(("Warnings", "<ul>" + "".join(f"<li>{w}</li>" for w in warn) + "</ul>"))
    rows = [[c["item"], c["paper"], c.get("paper_value"), _fmt_value(c.get("model_value")), c.get("unit"),
             _verdict(c["agrees"]), c["note"]] for c in summary.get("comparison_with_paper", [])]
    blocks.append(("Comparison with the paper", table_html(
        ["item", "paper says", "paper value", "model", "unit", "verdict", "note"], rows,
        [False, False, True, True, False, False, False])))
    rows = [[k, p["value"], p["unit"], p["source"]] for k, p in summary["parameters"].items()]
    blocks.append(("Parameters", table_html(["name", "value", "unit", "source"], rows, [False, True, False, False])))
    rows = [[k, v] for k, v in summary.get("body_masses", {}).items()]
    rows += [[f"  of which {k}", v] for k, v in summary.get("body_parts", {}).items()]
    blocks.append(("Body masses (kg)", table_html(["body", "mass (kg)"], rows, [False, True])))
    if summary["model"] == "ski-leg-inverse":
        rows = [[c, s["mean"], s["max"], s["t_max"], s["min"], s["t_min"]] for c, s in summary["forces"].items()]
        blocks.append(("Forces of the ski on the leg (N)", table_html(
            ["component", "mean", "max", "t max (s)", "min", "t min (s)"], rows, [False] + [True] * 5)
            + "<p class='note'>Times from the start of the push.</p>"))
        kb = _knee_block(summary)
        if kb:
            blocks.append(kb)
        bb = _band_block(summary)
        if bb:
            blocks.append(bb)
        blocks.append(_fits_block(summary, "Eq. 22 fits of the trial's segment angles (rad)"))
        ff = summary["fourier_fit_resultant"]
        ba = ff["bland_altman"]
        rows = [["w (rad/s)", ff["w"]], ["a0 (N)", ff["a0"]], ["a_k, cos (N)", ", ".join(f"{v:.2f}" for v in ff["a"])],
                ["b_k, sin (N)", ", ".join(f"{v:.2f}" for v in ff["b"])], ["Pearson r", ff["pearson_r"]],
                ["RMS residual (N)", ff["rms"]], ["Bland-Altman bias (N)", ba["bias"]],
                ["95 % limits (N)", f"{ba['lower']:.2f} .. {ba['upper']:.2f}"]]
        blocks.append(("Free-w Fourier fit of the resultant (eq. 22, cos-first)",
                       table_html(["item", "value"], rows, [False, True])))
        k = summary["kinematics_vs_measured"]
        rows = [["thigh direction difference, max (deg)", float(np.degrees(k["thigh_direction_difference_max"]))],
                ["thigh direction difference, mean (deg)", float(np.degrees(k["thigh_direction_difference_mean"]))]]
        for ax in "xyz":
            a = k[f"hip_{ax}"]
            rows.append([f"hip {ax}: r / bias / limits (m)",
                         f"{a['pearson_r']:.4f} / {a['bias']:.4f} / {a['lower']:.4f} .. {a['upper']:.4f}"])
        blocks.append((f"Model vs measured thigh, cf. {_INV} Table 1",
                       table_html(["item", "value"], rows, [False, True])
                       + "<p class='note'>With the ball knee the model's thigh follows the measured angles (the "
                         "differences are the constraint residuals); the revolute knee (knee='hinge') forces the "
                         "thigh into the shank's plane. The hip the measured thigh angles imply (hung from the "
                         "model's knee) is compared with the model's hip.</p>"))
        mf = summary.get("measured_forces")
        if mf:
            rows = [[c, a["pearson_r"], a["rmse"], a["bias"], a["lower"], a["upper"], a["max_abs_difference"],
                     a["t_max_abs_difference"]] for c, a in mf.items()]
            blocks.append(("Model vs measured forces", table_html(
                ["force", "Pearson r", "RMSE (N)", "bias (N)", "lower (N)", "upper (N)", "max |diff| (N)", "at (s)"],
                rows, [False] + [True] * 7)))
    else:
        rows = [[s["stride"], s["side"], s["t_start"], s["mean_com_vx"], s["touchdown_loss"]] for s in summary["strides"]]
        blocks.append(("Strides", table_html(["stride", "leg", "start (s)", "mean forward velocity (m/s)",
                                              "touch-down loss (J)"], rows, [True, False, True, True, True])))
        rows = [[k, v] for k, v in summary["energy"].items()]
        blocks.append(("Energy (J)", table_html(["term", "J"], rows, [False, True])))
        blocks.append(_fits_block(summary, "Eq. 19 fits of the trial's stride profiles"))
        title, html, png = forward_sensitivity_section(summary)
        if png is not None:
            data = base64.b64encode(png).decode("ascii")
            html += f'<figure><img alt="{_html.escape(title)}" src="data:image/png;base64,{data}"></figure>'
        blocks.append((title, html))
    rows = [[k, v] for k, v in summary.get("residuals", {}).items()]
    blocks.append(("Constraint residuals (max)", table_html(["residual", "value"], rows, [False, True])))
    rows = [[k, v if not isinstance(v, dict) else "; ".join(f"{a}: {b}" for a, b in v.items())]
            for k, v in summary.get("settings", {}).items()]
    blocks.append(("Settings and conventions", table_html(["setting", "value"], rows, [False, False])))
    return blocks


def write_ski_report(out_dir, summary, results, measured, inputs) -> list[str]:
    """Write ``fig_*.png``, ``ski_animation.gif`` and ``report.html`` of a ski analysis into ``out_dir``.

    Parameters
    ----------
    out_dir : str or path
        Created if needed.
    summary : dict
        ``Analysis.summary`` of :func:`skatesim.analyze` with a ski model.
    results, measured, inputs : pandas.DataFrame
        ``Analysis.results``, ``.measured``, ``.inputs``.

    Returns
    -------
    list of str
        Paths of the PNG files in report order, the animated GIF of the leg
        (:data:`ANIMATION_FILE`, also embedded in the page), then
        ``report.html``.
    """
    out_dir = os.fspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    gif = leg_animation_gif(results, os.path.join(out_dir, ANIMATION_FILE))
    blocks = ski_blocks(summary) + [_animation_block(gif, summary["model"])]
    paths = write_page(out_dir, f"skatesim report — {_case(summary)} ({summary['model']})", blocks,
                       ski_figures(summary, results, measured, inputs))
    return paths[:-1] + [gif] + paths[-1:]


# --------------------------------------------------------------------------- text
def format_ski_summary(summary: dict) -> str:
    """Plain-text summary of a ski analysis for the terminal."""
    lines = [f"skatesim {summary.get('skatesim_version', '')}: model {summary['model']} on trial "
             f"{summary.get('trial', _case(summary))!r} ({summary['samples']} samples, {summary['duration']:.2f} s)"]
    if summary.get("description"):
        lines.append(f"  {summary['description']}")
    lines.append("parameters:")
    for name, p in summary["parameters"].items():
        lines.append(f"  {name:20s} = {p['value']:<10.6g} {p['unit']:8s} [{p['source']}]")
    fits = summary.get("input_fits") or {}
    if fits:
        worst = min(fits.items(), key=lambda kv: kv[1]["pearson_r"] if kv[1]["pearson_r"] is not None else 2.0)
        lines.append(f"free-w Fourier fits of the {len(fits)} input signals: Pearson r >= {worst[1]['pearson_r']:.6f} "
                     f"(lowest: {worst[0]}, RMS {worst[1]['rms']:.3g} {worst[1].get('unit', '')})")
    bm = summary.get("body_masses", {})
    lines.append("body masses: " + ", ".join(f"{k} {v:.2f} kg" for k, v in bm.items())
                 + f" (total {summary.get('total_mass', 0):.2f} kg)")
    if summary["model"] == "ski-leg-inverse":
        lines.append(f"force of the ski on the leg (N), weight m g = {summary['weight']:.0f} N:")
        for c, s in summary["forces"].items():
            lines.append(f"  {c:17s} mean {s['mean']:8.1f}  max {s['max']:8.1f} at {s['t_max']:.3f} s  "
                         f"min {s['min']:8.1f} at {s['t_min']:.3f} s")
        ff = summary["fourier_fit_resultant"]
        lines.append(f"free-w Fourier fit of the resultant (eq. 22, {ff['n_harmonics']} harmonics): "
                     f"w = {ff['w']:.3f} rad/s, r = {ff['pearson_r']:.4f}, RMS {ff['rms']:.1f} N")
        k = summary["kinematics_vs_measured"]
        lines.append(f"thigh direction, model ({summary.get('knee', 'ball')} knee) vs the measured thigh: max "
                     f"{np.degrees(k['thigh_direction_difference_max']):.1f} deg")
        kc = summary.get("knee_comparison")
        if kc and "ball" in kc and "hinge" in kc:
            lines.append("knee joint        ball      hinge")
            for key, label, fmt in _FEATURE_ROWS:
                lines.append(f"  {label:27s} {_num(kc['ball'].get(key), fmt):>8s} {_num(kc['hinge'].get(key), fmt):>8s}")
        b = summary.get("precision_band")
        if b:
            lines.append(f"printed precision of Tables 3-4 ({b['n']} draws, {b['knee']} knee), 5-95 % [min-max]:")
            for key, label, fmt in _FEATURE_ROWS:
                v = b["features"][key]
                lines.append(f"  {label:27s} {_num(v['p05'], fmt)} - {_num(v['p95'], fmt)} "
                             f"[{_num(v['min'], fmt)} - {_num(v['max'], fmt)}]")
        mf = summary.get("measured_forces")
        if mf:
            for c, a in mf.items():
                lines.append(f"measured {c}: r = {a['pearson_r']:.3f}, bias {a['bias']:.1f} N, "
                             f"95 % limits [{a['lower']:.1f}, {a['upper']:.1f}] N")
    else:
        lines.append(f"travel velocity: {summary['travel_velocity']:.3f} m/s "
                     f"({summary['travel_velocity_definition']}); final {summary['final_velocity']:.3f} m/s")
        lines.append(f"steady travel velocity (asymptote of the per-stride speeds): {_steady(summary)} m/s")
        if summary.get("travel_velocity_measured") is not None:
            lines.append(f"measured travel velocity of the trial: {summary['travel_velocity_measured']:.3f} m/s")
    lines.append("comparison with the paper:")
    for c in summary.get("comparison_with_paper", []):
        mark = {True: "agrees", False: "differs", None: "n/a"}[c["agrees"]]
        lines.append(f"  [{mark:7s}] {c['item']}: {c['note']}")
    r = summary.get("residuals", {})
    if r:
        lines.append("constraint residuals: " + ", ".join(f"{k} {v:.2g}" for k, v in r.items()))
    for w in summary.get("warnings", []):
        lines.append(f"warning: {w}")
    return "\n".join(lines)
