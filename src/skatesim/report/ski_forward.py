"""Report section of ``ski-leg-forward``: how the travel velocity depends on the unprinted inputs.

Bruzzo et al. 2013 drives its model with measured push-off and friction forces
and leg kinematics that it does not print, so the bundled case runs on
representative profiles. :func:`forward_sensitivity_section` shows, from the
summary's ``sensitivity`` rows (:func:`skatesim.ski.forward.forward_sensitivity`,
``skatesim.analyze(..., model="ski-leg-forward", sensitivity=True)``), how
the travel velocity moves with the push scale, the friction coefficient and
the leg's roll range, one at a time, against the paper's 4.36 m/s. Pure: no
pyplot, nothing written.

Example
-------
>>> title, html, png = forward_sensitivity_section({"travel_velocity": 5.5})
>>> png is None and "sensitivity=True" in html
True
"""

from __future__ import annotations

import html as _html
import io
import math

from matplotlib.figure import Figure

__all__ = ["forward_sensitivity_section", "fig_forward_sensitivity", "PARAMETER_LABELS"]

TITLE = "Sensitivity to the inputs the paper does not print"

#: Parameter -> (axis label, factor from the summary's unit to the axis unit).
PARAMETER_LABELS = {"push_scale": ("push-off force scale (-)", 1.0),
                    "mu": ("friction coefficient mu (-)", 1.0),
                    "roll_range": ("leg roll range (deg)", 180.0 / math.pi)}

_PNG_METADATA = {"Software": None}


def _esc(x) -> str:
    return _html.escape(str(x), quote=True)


def _num(x, fmt="{:.3f}") -> str:
    return "—" if x is None or (isinstance(x, float) and not math.isfinite(x)) else fmt.format(x)


def _paper_value(summary) -> float | None:
    for row in summary.get("comparison_with_paper") or []:
        if row.get("item") == "travel velocity":
            return row.get("paper_value")
    return None


def fig_forward_sensitivity(rows, paper_velocity: float | None = None, reference: float | None = None) -> Figure:
    """One panel per parameter: ``travel_velocity`` and ``travel_velocity_steady`` (m/s) against its value.

    Parameters
    ----------
    rows : list of dict
        The summary's ``sensitivity`` rows.
    paper_velocity : float, optional
        The paper's travel velocity (a horizontal line), m/s.
    reference : float, optional
        The analysis' steady speed (a dotted line), m/s.
    """
    names = [n for n in PARAMETER_LABELS if any(r["parameter"] == n for r in rows)]
    names += sorted({r["parameter"] for r in rows} - set(names))
    fig = Figure(figsize=(3.4 * max(len(names), 1), 3.2), layout="constrained")
    axes = fig.subplots(1, max(len(names), 1), sharey=True, squeeze=False)[0]
    for ax, name in zip(axes, names):
        label, k = PARAMETER_LABELS.get(name, (name, 1.0))
        sel = sorted((r for r in rows if r["parameter"] == name), key=lambda r: r["value"])
        x = [r["value"] * k for r in sel]
        for key, style, lab in (("travel_velocity_steady", "o-", "steady (asymptote)"),
                                ("travel_velocity", "s--", "after the analysis' strides (est.)")):
            pts = [(xi, r[key]) for xi, r in zip(x, sel) if r.get(key) is not None]
            if pts:
                ax.plot(*zip(*pts), style, label=lab, color="tab:blue" if key.endswith("steady") else "tab:gray")
        for xi, r in zip(x, sel):
            if r.get("factor") == 1.0:
                ax.axvline(xi, color="k", lw=0.6, alpha=0.4)
        if paper_velocity is not None:
            ax.axhline(paper_velocity, color="tab:orange", lw=1.2, label=f"Bruzzo et al. 2013: {paper_velocity:g} m/s")
        if reference is not None:
            ax.axhline(reference, color="tab:blue", lw=0.8, ls=":", label="this analysis (steady)")
        ax.set_xlabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("travel velocity (m/s)")
    handles, labels = [], []
    for ax in axes:
        for hnd, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(hnd)
                labels.append(lab)
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 4), fontsize="small")
    return fig


def _png(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata=_PNG_METADATA)
    return buf.getvalue()


def forward_sensitivity_section(summary) -> tuple[str, str, bytes | None]:
    """The report section: title, an HTML fragment (text and table) and the figure as PNG bytes.

    Parameters
    ----------
    summary : mapping
        A ``ski-leg-forward`` summary. Without ``sensitivity`` rows (the
        sweep was not asked for) the fragment says how to get it and the
        PNG is None.

    Returns
    -------
    title : str
    html : str
        ``<p>`` and ``<table>`` elements (no ``<h2>``, no ``<img>``: the
        caller places the heading and embeds the PNG).
    png : bytes or None
    """
    rows = summary.get("sensitivity") or []
    v = summary.get("travel_velocity")
    vs = summary.get("travel_velocity_steady")
    paper = _paper_value(summary)
    head = (f"<p>Travel velocity {_num(v, '{:.2f}')} m/s after the simulated strides; steady speed "
            f"(asymptote of the per-stride speeds) {_num(vs, '{:.2f}')} m/s"
            + (f" ± {_num(summary.get('travel_velocity_steady_uncertainty'), '{:.2g}')}"
               if summary.get("travel_velocity_steady_uncertainty") is not None else "")
            + (f"; Bruzzo et al. 2013: {paper:g} m/s" if paper is not None else "") + ".</p>")
    if not rows:
        html = head + ("<p class=\"note\">The sensitivity to the push scale, the friction coefficient and the "
                       "leg's roll range was not computed: run <code>skatesim.analyze(trial, "
                       "model=\"ski-leg-forward\", sensitivity=True)</code> (seven short warm-started runs, "
                       "about 30-60 s).</p>")
        return TITLE, html, None
    st = summary.get("sensitivity_settings") or {}
    spread = {}
    for r in rows:
        if r.get("travel_velocity_steady") is not None:
            spread.setdefault(r["parameter"], []).append(r["travel_velocity_steady"])
    ranked = sorted(spread.items(), key=lambda kv: -(max(kv[1]) - min(kv[1])))
    text = ", ".join(f"{_esc(n)} {max(s) - min(s):.2f} m/s" for n, s in ranked)
    intro = ("<p>Bruzzo et al. 2013 does not print its push-off and friction forces or the leg's kinematics, so "
             "the bundled case runs on representative choices. One input at a time around the trial's values, the "
             f"steady speed spans: {text}. Each value: {_esc(st.get('strides', '?'))} strides at h = "
             f"{_esc(st.get('h', '?'))} s from a warm start; the steady speed is the asymptote of v_k = v_inf - A r^k; "
             "the travel velocity after the analysis' strides is estimated from it "
             f"({_esc(st.get('travel_velocity', ''))}).</p>")
    cells = []
    for r in rows:
        label, k = PARAMETER_LABELS.get(r["parameter"], (r["parameter"], 1.0))
        unit = "deg" if r["parameter"] == "roll_range" else r.get("unit", "")
        cells.append("<tr>" + "".join([
            f"<td>{_esc(r['parameter'])}{' (trial)' if r.get('factor') == 1.0 else ''}</td>",
            f"<td class=\"num\">{_num(r['value'] * k, '{:.4g}')} {_esc(unit)}</td>",
            f"<td class=\"num\">{_num(r.get('travel_velocity'))}</td>",
            f"<td class=\"num\">{_num(r.get('travel_velocity_steady'))}</td>",
            f"<td class=\"num\">{_num(r.get('uncertainty'), '{:.2g}')}</td>",
            f"<td class=\"num\">{_num(r.get('ratio'))}</td>"]) + "</tr>")
    table = ("<table><thead><tr><th>input</th><th>value</th><th>travel velocity (m/s)</th>"
             "<th>steady speed (m/s)</th><th>± (m/s)</th><th>per-stride ratio r</th></tr></thead><tbody>"
             + "".join(cells) + "</tbody></table>")
    png = _png(fig_forward_sensitivity(rows, paper, vs))
    return TITLE, head + intro + table, png
