"""Self-contained HTML report of one analysed trial.

The page has no external resources (inline CSS, figures embedded as base64
PNG) and no timestamps, so the same inputs give byte-identical output.

Example
-------
>>> from skatesim.report import render_report
>>> page = render_report({"model": "three-mass-2d", "trial": "demo"}, None, None, None)
>>> page.startswith("<!DOCTYPE html>")
True
"""

from __future__ import annotations

import base64
import html as _html
import io
import math
import os
from numbers import Real
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import pandas as pd
from matplotlib.figure import Figure

from . import figures as F

__all__ = ["render_report", "write_report", "build_figures", "FigureSpec"]

#: PNG metadata: drop the "Software" entry so output does not depend on the
#: matplotlib version string (PNG carries no timestamp by default).
_PNG_METADATA = {"Software": None}
_DPI = 100


@dataclass(frozen=True)
class FigureSpec:
    """One figure of the report: file stem, heading, reading caption, builder."""

    name: str
    title: str
    caption: str
    build: Callable[[], Figure]


def _esc(value: Any) -> str:
    return _html.escape(str(value), quote=True)


def _fmt(value: Any, digits: int = 4) -> str:
    """Format a number compactly (significant digits), anything else as text."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "—"
        if value != 0 and (abs(value) < 1e-3 or abs(value) >= 1e6):
            return f"{value:.{digits - 1}e}"
        return f"{value:.{digits}g}"
    if isinstance(value, (list, tuple)):
        return ", ".join(_fmt(v, digits) for v in value)
    try:  # numpy scalars
        return _fmt(value.item(), digits)
    except AttributeError:
        return str(value)


def _has_cols(df: pd.DataFrame | None, *names: str) -> bool:
    return df is not None and all(n in df.columns for n in names)


def _param_value(params: Mapping[str, Any], name: str) -> float | None:
    p = params.get(name)
    if isinstance(p, Mapping):
        p = p.get("value")
    try:
        v = float(p)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def build_figures(summary: Mapping[str, Any] | None, results: pd.DataFrame | None,
                  measured: pd.DataFrame | None, inputs: pd.DataFrame | None) -> list[FigureSpec]:
    """The figures the available data support, in report order.

    Figures whose data are absent are left out (e.g. no ``inputs`` → no
    leg-extension figure, no ``summary["energy"]`` → no energy chart).
    Builders are lazy: call ``spec.build()`` to get the Figure.
    """
    summary = summary or {}
    params = summary.get("parameters") or {}
    mass = _param_value(params, "mass")
    g = _param_value(params, "g") or 9.81
    mean_speed = summary.get("mean_speed")
    mean_speed = float(mean_speed) if isinstance(mean_speed, Real) else None
    specs: list[FigureSpec] = []
    has_results = results is not None and "time" in results.columns

    if inputs is not None and "time" in inputs.columns and any(
            c in inputs.columns for c in ("skate_l_u", "skate_l_v", "skate_l_steer", "skate_r_u", "skate_r_v", "skate_r_steer")):
        specs.append(FigureSpec(
            "fig_leg_extensions", "Leg extensions (model inputs)",
            "Model inputs per skate: the lines are the parametrised leg extensions u (skate "
            "behind the body, m), v (skate sideways, m) and the steer angle θ (rad, degrees on "
            "the right axis), dots are the raw measured samples; gray areas mark the time that "
            "skate is not active.",
            lambda: F.fig_leg_extensions(inputs, results)))
    if has_results:
        specs.append(FigureSpec(
            "fig_body_kinematics", "Upper-body kinematics",
            "Simulated (black) against measured (gray) upper-body position, velocity and "
            "acceleration; the forward position is shown as x − v̄t (the mean-speed trend "
            "removed) so that the differences are visible — the closer the curves, the better "
            "the model reproduces the trial.",
            lambda: F.fig_body_kinematics(results, measured, mean_speed=mean_speed)))
        normal_caption = (
            "Local normal force on each skate, simulated (black) against measured (gray); the "
            "bottom panel compares the measured left + right sum with the single-stance model, "
            "and the dashed line is body weight."
            if F._has_normals(results, measured) else
            "No normal forces are available for this trial (no lean angles), so the lateral "
            "push-off forces are shown instead; gray areas mark the time that skate is not active.")
        specs.append(FigureSpec(
            "fig_normal_forces", "Normal forces", normal_caption,
            lambda: F.fig_normal_forces(results, measured, mass=mass, g=g)))
        if any(c in results.columns for c in ("skate_l_force_lateral", "skate_r_force_lateral")):
            specs.append(FigureSpec(
                "fig_lateral_forces", "Lateral push-off forces",
                "Force of the ice on each blade perpendicular to it (N); it is zero while the "
                "skate is off the ice (gray) and its peak marks the push-off.",
                lambda: F.fig_lateral_forces(results)))
        if any(c in results.columns for c in ("skate_l_leg_power", "skate_r_leg_power")):
            specs.append(FigureSpec(
                "fig_leg_power", "Leg power",
                "Power delivered by each leg (W, positive = the leg does work); the area under "
                "a curve over one stroke is that stroke's leg work in the stroke table.",
                lambda: F.fig_leg_power(results)))
        if _has_cols(results, "body_z", "skate_l_force_vertical"):
            specs.append(FigureSpec(
                "fig_vertical", "Vertical motion",
                "Body height (the model's input, fitted to the measured height) and the vertical "
                "ice force on each skate that it implies; it exceeds body weight where the body "
                "accelerates upward.",
                lambda: F.fig_vertical(results, measured, mass=mass, g=g)))
        if _has_cols(results, "body_x", "body_y"):
            specs.append(FigureSpec(
                "fig_top_view", "Top view",
                "Path of the body (black; measured dashed) and of each skate while it is on "
                "the ice, seen from above with x forward and y to the left; the sideways "
                "axis is stretched, so the sway looks larger than it is.",
                lambda: F.fig_top_view(results, measured)))
    if summary.get("energy"):
        specs.append(FigureSpec(
            "fig_energy", "Energy balance",
            "Work done over the trial by the legs, air drag, ice friction and the velocity "
            "jumps at skate switches, with the change of kinetic energy ΔKE; a small residual "
            "means the balance closes.",
            lambda: F.fig_energy(summary)))
    return specs


def _png_bytes(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=_DPI, metadata=_PNG_METADATA)
    return buf.getvalue()


def _rendered(summary, results, measured, inputs) -> list[tuple[FigureSpec, bytes]]:
    return [(spec, _png_bytes(spec.build())) for spec in build_figures(summary, results, measured, inputs)]


# --------------------------------------------------------------------------
# HTML pieces
# --------------------------------------------------------------------------
_CSS = """
body{font-family:-apple-system,'Segoe UI',Helvetica,Arial,sans-serif;max-width:1100px;
margin:1.5em auto;padding:0 1em;color:#222;line-height:1.4}
h1{margin-bottom:.2em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.6em}
.meta{color:#555}
table{border-collapse:collapse;margin:.6em 0}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:left}
th{background:#f0f0f0}
td.num{text-align:right;font-variant-numeric:tabular-nums}
.warnings{background:#fff4e5;border:2px solid #e69500;border-radius:4px;padding:.5em 1em;margin:1em 0}
.warnings h2{border:none;margin:.2em 0;color:#a05a00}
figure{margin:1.2em 0}figure img{max-width:100%;border:1px solid #ddd}
figcaption{color:#444;font-size:.95em;margin-top:.3em}
.note{color:#666;font-size:.9em}
"""


def _table(headers: Sequence[str], rows: Sequence[Sequence[Any]], numeric: Sequence[bool]) -> str:
    head = "".join(f"<th>{_esc(h)}</th>" for h in headers)
    body = []
    for row in rows:
        cells = []
        for value, is_num in zip(row, numeric):
            if is_num:
                cells.append(f'<td class="num">{_esc(_fmt(value))}</td>')
            else:
                cells.append(f"<td>{_esc('—' if value is None else value)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _section_warnings(summary) -> str:
    warnings = summary.get("warnings") or []
    if isinstance(warnings, str):
        warnings = [warnings]
    if not warnings:
        return ""
    items = "".join(f"<li>{_esc(w)}</li>" for w in warnings)
    return f'<div class="warnings"><h2>Warnings ({len(warnings)})</h2><ul>{items}</ul></div>'


def _section_overview(summary) -> str:
    rows = []
    for key, label in (("trial", "trial"), ("model", "model")):
        if summary.get(key) is not None:
            rows.append((label, str(summary[key])))
    ms, kmh = summary.get("mean_speed"), summary.get("mean_speed_kmh")
    if isinstance(ms, Real) or isinstance(kmh, Real):
        parts = []
        if isinstance(ms, Real):
            parts.append(f"{_fmt(float(ms))} m/s")
        if isinstance(kmh, Real):
            parts.append(f"{_fmt(float(kmh))} km/h")
        rows.append(("mean forward speed", " = ".join(parts)))
    strokes = summary.get("strokes")
    if strokes:
        n_complete = sum(1 for s in strokes if isinstance(s, Mapping) and s.get("complete", True))
        extra = len(strokes) - n_complete
        rows.append(("strokes", f"{n_complete} complete" + (f" (+{extra} partial at the trial edges)" if extra else "")))
    sw = summary.get("switching")
    if isinstance(sw, Mapping):
        if sw.get("method"):
            rows.append(("skate switch detection", str(sw["method"])))
        times = sw.get("times")
        if times:
            rows.append(("switch times [s]", _fmt(list(times), 4)))
        if sw.get("refinement") == "kink" and sw.get("uncertainty_max_samples") is not None:
            rows.append(("switch-time uncertainty, largest (1 SD) [sample]",
                         f"{sw['uncertainty_max_samples']:.2f} (refined to the kink of the measured positions)"))
    diag = summary.get("diagnostics")
    if isinstance(diag, Mapping):
        labels = {"constraint_residual_max": "max no-slip residual after projection [m/s]",
                  "constraint_residual_before_projection_max": "max no-slip residual before projection [m/s]",
                  "step": "integration step [s]", "n_steps": "integration steps"}
        for k, v in diag.items():
            rows.append((labels.get(k, str(k)), _fmt(v)))
    if not rows:
        return ""
    return "<h2>Overview</h2>" + _table(("item", "value"), rows, (False, False))


def _section_parameters(summary) -> str:
    params = summary.get("parameters")
    if not params:
        return ""
    rows = []
    for name, p in params.items():
        if isinstance(p, Mapping):
            rows.append((name, p.get("value"), p.get("unit"), p.get("source")))
        else:
            rows.append((name, p, None, None))
    return ("<h2>Parameters</h2>"
            '<p class="note">Source says where each value came from (paper default, '
            "command-line <code>--set</code>, fitted, trial metadata).</p>"
            + _table(("parameter", "value", "unit", "source"), rows, (False, True, False, False)))


def _section_metrics(summary) -> str:
    metrics = summary.get("metrics")
    if not isinstance(metrics, Mapping) or not metrics:
        return ""
    out = ["<h2>Model error</h2>"]
    if metrics.get("J_min") is not None:
        out.append(f"<p><b>J<sub>min</sub></b> = {_esc(_fmt(metrics['J_min']))} "
                   '<span class="note">(dimensionless net error, Schwab et al. eq. 24)</span></p>')
    variables = metrics.get("variables")
    if isinstance(variables, Mapping) and variables:
        rows = []
        for var, m in variables.items():
            m = m if isinstance(m, Mapping) else {}
            rows.append((var, m.get("unit"), m.get("E"), m.get("R"), m.get("RMSE", m.get("rmse")),
                         m.get("characteristic")))
        out.append(_table(("variable", "unit", "E_j", "R_j (mean |error|)", "RMSE",
                           "characteristic value"),
                          rows, (False, False, True, True, True, True)))
        out.append('<p class="note">E_j: error of variable j scaled by its characteristic '
                   "value; R_j and RMSE in the variable's unit.</p>")
    extra = [(k, v) for k, v in metrics.items()
             if k not in ("J_min", "variables") and not isinstance(v, (Mapping, list))]
    if extra:
        out.append(_table(("measure", "value"), extra, (False, True)))
    return "".join(out)


def _section_strokes(summary) -> str:
    strokes = summary.get("strokes")
    if not strokes:
        return ""
    rows = []
    for i, s in enumerate(strokes, 1):
        s = s if isinstance(s, Mapping) else {}
        side = s.get("side")
        side = {"l": "left", "r": "right"}.get(side, side)
        if s.get("complete") is False:
            side = f"{side} (partial: trial edge)"
        rows.append((i, side, s.get("t_start"), s.get("t_end"), s.get("duration"),
                     s.get("work_leg"), s.get("power_avg"), s.get("power_peak")))
    return "<h2>Strokes</h2>" + _table(
        ("#", "side", "start [s]", "end [s]", "duration [s]", "leg work [J]",
         "average power [W]", "peak power [W]"),
        rows, (True, False, True, True, True, True, True, True))


def _section_energy(summary) -> str:
    energy = summary.get("energy")
    if not isinstance(energy, Mapping) or not energy:
        return ""
    labels = {
        "work_legs": "work by the legs",
        "work_air": "work by air drag",
        "work_ice": "work by ice friction",
        "switch_loss": "skate switches: velocity projection (negative = lost; positive = impulsive work "
                       "of the prescribed legs)",
        "input_jump": "skate switches: jump of the fitted inputs",
        "projection_drift": "projection after every step (integration drift)",
        "delta_kinetic": "change of kinetic energy ΔKE",
        "residual": "residual (ΔKE − sum of the terms above)",
    }
    order = [k for k, _ in F.ENERGY_TERMS if k in energy] + \
        [k for k in energy if k not in labels]
    rows = [(labels.get(k, k), energy[k]) for k in order]
    return ("<h2>Energy balance</h2>" + _table(("term", "energy [J]"), rows, (False, True)))


def _section_figures(rendered: Sequence[tuple[FigureSpec, bytes]]) -> str:
    if not rendered:
        return ""
    out = ["<h2>Figures</h2>"]
    for spec, png in rendered:
        data = base64.b64encode(png).decode("ascii")
        out.append(
            f'<figure id="{_esc(spec.name)}"><h3>{_esc(spec.title)}</h3>'
            f'<img alt="{_esc(spec.title)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{_esc(spec.caption)}</figcaption></figure>")
    return "".join(out)


def _section_fit(summary) -> str:
    fit = summary.get("fit")
    if not isinstance(fit, Mapping):
        return ""
    unc = fit.get("uncertainty") or {}
    rows = [(name, value, unc.get(name), (fit.get("se_curvature") or {}).get(name),
             (fit.get("se_jackknife") or {}).get(name),
             ((fit.get("bootstrap") or {}).get("se") or {}).get(name),
             ((fit.get("bootstrap") or {}).get("bias") or {}).get(name))
            for name, value in (fit.get("fitted") or {}).items()]
    text = (f"<p>J<sub>min</sub> at the optimum {_esc(_fmt(fit.get('objective_J_min')))}, "
            f"{_esc(fit.get('n_simulations_total', fit.get('n_simulations')))} simulations, "
            f"{_esc(_fmt(fit.get('wall_time_s'), 3))} s for the fit, {len(fit.get('starts') or [])} starts; "
            f"{_esc(fit.get('message', ''))}. The uncertainty combines the curvature of J<sub>min</sub>, "
            "a stroke jackknife and a noise bootstrap (with its bias).</p>")
    return ("<h2>Parameter fit</h2>" + text + _table(
        ("parameter", "fitted", "uncertainty (1 SD)", "SE curvature", "SE stroke jackknife",
         "SE noise bootstrap", "bootstrap bias"),
        rows, (False, True, True, True, True, True, True)))


def _section_table1(summary) -> str:
    t1 = summary.get("table1")
    out = ""
    if isinstance(t1, Mapping) and t1 and summary.get("model") == "two-mass-3d":
        rows = [(var, r.get("unit"), r.get("RMSE"), r.get("mean_error"), r.get("sd_error"), r.get("J_min"))
                for var, r in t1.items() if isinstance(r, Mapping)]
        out += ("<h2>Errors as in van der Kruk et al. Table 1</h2>"
                + _table(("variable", "unit", "RMSE", "mean error", "SD error", "J_min"), rows,
                         (False, False, True, True, True, True)))
    ds = summary.get("double_stance")
    if isinstance(ds, Sequence) and ds:
        rows = [(i, {"l": "left", "r": "right"}.get(d.get("side"), d.get("side")), d.get("double_stance_s"),
                 d.get("double_stance_share"), d.get("inactive_force_mean"), d.get("inactive_force_max"))
                for i, d in enumerate(ds, 1) if isinstance(d, Mapping)]
        out += ("<h2>Measured double stance</h2><p>Both skates on the ice (" + _esc(ds[0].get("source", ""))
                + "); the model has one skate on the ice at a time, the force on the other skate during the "
                  "double stance is what it leaves out.</p>"
                + _table(("#", "active skate (model)", "double stance [s]", "share of stroke",
                          "inactive skate force, mean [N]", "max [N]"), rows,
                         (True, False, True, True, True, True)))
    return out


def _section_physiology(summary) -> str:
    phys = summary.get("physiology")
    if not isinstance(phys, Mapping):
        return ""
    rows = []
    for name, check in (phys.get("checks") or {}).items():
        if isinstance(check, Mapping):
            state = "not checked" if not check.get("checked") else ("passed" if check.get("passed") else "EXCEEDED")
            rows.append((name, state, check.get("note", "")))
    strokes = [st for st in (phys.get("strokes") or []) if isinstance(st, Mapping)]
    srows = [(i, {"l": "left", "r": "right"}.get(st.get("side"), st.get("side")), st.get("eq29_power_avg"),
              st.get("eq29_power_peak"), st.get("extension_velocity_at_peak") or st.get("eq29_extension_velocity_at_peak"),
              st.get("leg_extension_max"))
             for i, st in enumerate(strokes, 1)]
    out = "<h2>Power and physiology (appendix 8.6)</h2>"
    if rows:
        out += _table(("check", "result", "note"), rows, (False, False, False))
    if srows:
        out += _table(("#", "side", "average power eq. 28/29 [W]", "peak power eq. 29 [W]",
                       "extension velocity at peak [m/s]", "max horizontal leg extension [m]"),
                      srows, (True, False, True, True, True, True))
    return out


def render_page(title: str, blocks: Sequence[tuple[str, str]], figures: Sequence[tuple[str, bytes, str]] = ()) -> str:
    """A self-contained page from (heading, html) blocks and (title, png, caption) figures."""
    body = [f"<h1>{_esc(title)}</h1>"]
    for heading, html_block in blocks:
        body.append(f"<h2>{_esc(heading)}</h2>{html_block}")
    for fig_title, png, caption in figures:
        data = base64.b64encode(png).decode("ascii")
        body.append(f'<figure><h3>{_esc(fig_title)}</h3><img alt="{_esc(fig_title)}" '
                    f'src="data:image/png;base64,{data}"><figcaption>{_esc(caption)}</figcaption></figure>')
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{_esc(title)}</title><style>{_CSS}</style></head>"
            f"<body>{''.join(body)}</body></html>\n")


def table_html(headers: Sequence[str], rows: Sequence[Sequence[Any]], numeric: Sequence[bool]) -> str:
    """An HTML table (text escaped, numbers formatted)."""
    return _table(headers, rows, numeric)


def write_page(out_dir, title: str, blocks: Sequence[tuple[str, str]],
               figures: Sequence[tuple[str, str, Figure, str]]) -> list[str]:
    """Write each figure as ``STEM.png`` and a self-contained ``report.html`` into ``out_dir``.

    Parameters
    ----------
    out_dir : path-like
        Created if needed.
    title : str
    blocks : sequence of (heading, html)
    figures : sequence of (file stem, title, Figure, caption)

    Returns
    -------
    list of str
        The PNG paths in order, then the page's path.
    """
    out_dir = os.fspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    paths, rendered = [], []
    for stem, fig_title, fig, caption in figures:
        png = figure_png(fig)
        path = os.path.join(out_dir, f"{stem}.png")
        with open(path, "wb") as fh:
            fh.write(png)
        paths.append(path)
        rendered.append((fig_title, png, caption))
    html = os.path.join(out_dir, "report.html")
    with open(html, "w", encoding="utf-8") as fh:
        fh.write(render_page(title, blocks, rendered))
    return paths + [html]


def figure_png(fig: Figure) -> bytes:
    """PNG bytes of a figure, reproducible (no software metadata)."""
    return _png_bytes(fig)


def _page(summary, rendered, title) -> str:
    summary = summary or {}
    if title is None:
        trial = summary.get("trial")
        model = summary.get("model")
        title = "skatesim report"
        if trial:
            title += f" — {trial}"
        if model:
            title += f" ({model})"
    meta_bits = []
    if summary.get("trial"):
        meta_bits.append(f"trial <b>{_esc(summary['trial'])}</b>")
    if summary.get("model"):
        meta_bits.append(f"model <b>{_esc(summary['model'])}</b>")
    meta = f'<p class="meta">{" · ".join(meta_bits)}</p>' if meta_bits else ""
    body = "".join([
        f"<h1>{_esc(title)}</h1>", meta,
        _section_warnings(summary),
        _section_overview(summary),
        _section_parameters(summary),
        _section_fit(summary),
        _section_metrics(summary),
        _section_table1(summary),
        _section_strokes(summary),
        _section_physiology(summary),
        _section_energy(summary),
        _section_figures(rendered),
    ])
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{_esc(title)}</title><style>{_CSS}</style></head>"
            f"<body>{body}</body></html>\n")


def render_report(summary: Mapping[str, Any] | None, results: pd.DataFrame | None,
                  measured: pd.DataFrame | None, inputs: pd.DataFrame | None, *,
                  title: str | None = None) -> str:
    """Render a self-contained HTML report of one analysed trial.

    Parameters
    ----------
    summary : dict
        Model, trial, parameters (value/unit/source), metrics, strokes,
        energy, switching, warnings, diagnostics; every key optional.
    results, measured, inputs : DataFrame or None
        Model output, measured counterparts and model inputs (see
        :mod:`skatesim.report.figures`).
    title : str, optional
        Page heading; default ``"skatesim report — TRIAL (MODEL)"``.

    Returns
    -------
    str
        HTML page with inline CSS and base64 PNG figures, no external links
        and no timestamps (reproducible).
    """
    return _page(summary, _rendered(summary, results, measured, inputs), title)


def write_report(out_dir: str | os.PathLike, summary: Mapping[str, Any] | None,
                 results: pd.DataFrame | None, measured: pd.DataFrame | None,
                 inputs: pd.DataFrame | None, *, title: str | None = None) -> list[str]:
    """Write ``report.html`` and every figure as ``fig_*.png`` into ``out_dir``.

    ``out_dir`` is created if needed. Each figure is rendered once and both
    written as PNG and embedded in the HTML (which stays self-contained).

    Returns
    -------
    list of str
        Paths written: the PNG files in report order, then ``report.html``.
    """
    out_dir = os.fspath(out_dir)
    os.makedirs(out_dir, exist_ok=True)
    rendered = _rendered(summary, results, measured, inputs)
    paths = []
    for spec, png in rendered:
        path = os.path.join(out_dir, f"{spec.name}.png")
        with open(path, "wb") as fh:
            fh.write(png)
        paths.append(path)
    html_path = os.path.join(out_dir, "report.html")
    with open(html_path, "w", encoding="utf-8") as fh:
        fh.write(_page(summary, rendered, title))
    paths.append(html_path)
    return paths
