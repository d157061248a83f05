"""Presentation of the glide test (Schwab, Fintelman & den Braver, appendix 8.5).

:func:`fig_glide` draws the speed with both fits and their residuals,
:func:`format_glide` is the terminal summary and :func:`render_glide_report`
the self-contained HTML page. All take a
:class:`skatesim.identify.glide.GlideResult`; computing it
(:func:`~skatesim.identify.glide.analyze_glide`) and writing it
(:func:`~skatesim.identify.glide.write_glide`) live in
:mod:`skatesim.identify.glide`.
"""

from __future__ import annotations

import html as _html
import math

import numpy as np

from ..references import cite

__all__ = ["fig_glide", "format_glide", "render_glide_report"]

_MODEL = "m dv/dt = -(k1 v^2 + mu m g)"


def fig_glide(result):
    """Speed vs time with both fits (top) and their residuals (bottom); a new Figure."""
    from matplotlib.figure import Figure

    t, v = result.speed.t, result.speed.v
    vp, vo = result.paper.speed(t), result.ode.speed(t)
    fig = Figure(figsize=(8.0, 6.0), layout="constrained")
    gs = fig.add_gridspec(2, 1, height_ratios=(3, 1.3))
    ax = fig.add_subplot(gs[0])
    ax_r = fig.add_subplot(gs[1], sharex=ax)
    ax.plot(t, v, color="0.55", lw=3.0, label="measured (from position fit)")
    ax.plot(t, vp, color="tab:orange", ls="--", lw=1.6,
            label=f"paper, line fit (β = {result.paper.beta:g} assumed)")
    ax.plot(t, vo, color="black", lw=1.2, label="ODE fit (k1 and μ identified)")
    ax.set_ylabel("speed [m/s]")
    ax.set_title(f"Glide test — {result.trial}: k1 = {result.ode.k1:.4g} kg/m, μ = {result.ode.mu:.4g} "
                 f"(ODE fit)", fontsize=10)
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(True, alpha=0.3)
    ax_r.axhline(0.0, color="0.3", lw=0.8)
    ax_r.plot(t, (v - vp) * 1000.0, color="tab:orange", ls="--", lw=1.2, label="measured − paper")
    ax_r.plot(t, (v - vo) * 1000.0, color="black", lw=1.0, label="measured − ODE")
    ax_r.set_xlabel("time [s]")
    ax_r.set_ylabel("residual [mm/s]")
    ax_r.legend(loc="upper right", fontsize=8)
    ax_r.grid(True, alpha=0.3)
    return fig


def _g(x, digits: int = 4) -> str:
    if x is None:
        return "—"
    if isinstance(x, float) and not math.isfinite(x):
        return "—"
    return f"{x:.{digits}g}"


def _pm(x, se, digits: int = 4) -> str:
    return f"{_g(x, digits)} ± {_g(se, 2)}"


def format_glide(result) -> str:
    """Terminal summary of a glide test (plain text) from its :class:`GlideResult`."""
    p, o, sp = result.paper, result.ode, result.speed
    lines = [
        f"glide test: {result.trial}  ({_MODEL}, {cite('schwab')} app. 8.5)",
        f"  window {result.window[0]:.3f}–{result.window[1]:.3f} s, {sp.t.size} samples; speed "
        f"{sp.v[0]:.3f} -> {sp.v[-1]:.3f} m/s (mean {np.mean(sp.v):.3f}); mass {result.mass:g} kg "
        f"({result.mass_source}), g {result.g:g}",
        f"  speed: {sp.method}; position residual RMS "
        + ", ".join(f"{c} {1000 * r:.2g} mm" for c, r in sp.position_rms.items()),
        "",
        f"  paper (eqs. 25-27, beta = {p.beta:g} assumed):",
        f"    deceleration a = {_pm(p.a, p.a_se)} m/s^2, F = {p.force:.4g} N, line R^2 = {p.r2:.5f}, "
        f"residual RMS {1000 * p.residual_rms:.3g} mm/s",
        f"    k1 = {_pm(p.k1, p.k1_se)} kg/m (mean speed {p.v_mean:.3f} m/s; "
        f"with RMS speed {p.k1_rms:.4g}),  mu = {_pm(p.mu, p.mu_se)}",
        "  ODE fit (k1 and mu identified, no beta needed):",
        f"    k1 = {_pm(o.k1, o.k1_se)} kg/m,  mu = {_pm(o.mu, o.mu_se)},  v0 = {_pm(o.v0, o.v0_se)} m/s",
        f"    corr(k1, mu) = {o.corr_k1_mu:+.3f}, implied beta = {_pm(o.beta_implied, o.beta_implied_se, 3)}, "
        f"R^2 = {o.r2:.6f}, residual RMS {1000 * o.residual_rms:.3g} mm/s",
    ]
    if result.truth:
        tr = result.truth
        lines.append(f"  truth (trial metadata): k1 = {_g(tr.get('k1'))}, mu = {_g(tr.get('mu'))}")
    for w in result.warnings:
        lines.append(f"  warning: {w}")
    return "\n".join(lines)


def render_glide_report(result, png: bytes | None = None) -> str:
    """Self-contained HTML page of a glide test (figure embedded as base64 PNG).

    ``png``: the figure's PNG bytes if already rendered (default: drawn here
    with :func:`fig_glide`).
    """
    from .html import figure_png, render_page, table_html

    p, o = result.paper, result.ode
    if png is None:
        png = figure_png(fig_glide(result))
    rows = [
        ("paper (app. 8.5, eqs. 25–27), β assumed", _pm(p.k1, p.k1_se), _pm(p.mu, p.mu_se),
         f"{p.beta:g} (assumed)", f"{p.r2:.5f}", f"{1000 * p.residual_rms:.3g}"),
        ("ODE fit, closed-form v(t)", _pm(o.k1, o.k1_se), _pm(o.mu, o.mu_se),
         f"{_pm(o.beta_implied, o.beta_implied_se, 3)} (implied)", f"{o.r2:.6f}",
         f"{1000 * o.residual_rms:.3g}"),
    ]
    if result.truth and "k1" in result.truth and "mu" in result.truth:
        tr = result.truth
        rows.append(("truth (trial metadata)", _g(float(tr["k1"])), _g(float(tr["mu"])), "", "", ""))
    sp = result.speed
    inputs = [
        ("trial", result.trial), ("source", result.source or "—"),
        ("mass", f"{result.mass:g} kg ({result.mass_source})"), ("g", f"{result.g:g} m/s²"),
        ("β assumed by the paper estimator", f"{result.beta:g}"),
        ("window", f"{result.window[0]:.3f} – {result.window[1]:.3f} s ({sp.t.size} samples)"),
        ("speed", f"{sp.v[0]:.3f} → {sp.v[-1]:.3f} m/s, mean {np.mean(sp.v):.3f} m/s"),
        ("speed signal", sp.method),
        ("position residual RMS", ", ".join(f"{c} {1000 * r:.2g} mm" for c, r in sp.position_rms.items())),
        ("paper: deceleration a", f"{_pm(p.a, p.a_se)} m/s², F_friction = m a = {p.force:.4g} N"),
        ("paper: k1 with RMS speed", f"{p.k1_rms:.4g} kg/m"),
        ("ODE: v0, corr(k1, μ)", f"{_pm(o.v0, o.v0_se)} m/s, {o.corr_k1_mu:+.3f}"),
        ("uncertainties", f"standard errors; {o.se_method}"),
    ]
    caption = (
        "Speed during the glide (grey, from a smooth fit of the body position) with the two "
        f"estimators' models, and their residuals. The paper's method ({cite('schwab')}, appendix 8.5) "
        "fits a straight line: it measures only the mean deceleration, i.e. the total friction force, and "
        f"needs the assumed split β = {p.beta:g} between air drag and ice friction to give k1 and μ; "
        "a wrong β biases both (k1 in proportion to β, μ to 1 − β). The ODE fit uses the change of "
        "deceleration with speed (the curvature of v(t)) and identifies both coefficients without β; "
        "the β it implies is shown in the table. Uncertainties are standard errors from noise only.")
    warn = "".join(f"<p><b>warning:</b> {_html.escape(w)}</p>" for w in result.warnings)
    blocks = [
        ("Model", f"<p>m dv/dt = −(k1 v² + μ m g) ({_html.escape(cite('schwab'))}, section 3.5 and "
                  "appendix 8.5).</p>" + warn),
        ("Estimates", table_html(("estimator", "k1 [kg/m]", "μ [–]", "β (air share)", "fit R²",
                                  "residual RMS [mm/s]"), rows, (False,) * 6)
         + "<p>k1 of the paper uses the mean speed of the window in eq. 26.</p>"),
        ("Inputs and fit", table_html(("item", "value"), inputs, (False, False))),
    ]
    return render_page(f"skatesim glide test — {result.trial}", blocks, [("glide speed and fits", png, caption)])
