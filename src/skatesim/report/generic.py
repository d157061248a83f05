"""The report of a model that has no report of its own (e.g. a model you registered).

It reads only what every analysis has: the parameters with their sources,
the comparison table, the warnings and the result table with its units.
"""

from __future__ import annotations

import html
import os

import numpy as np

from .html import figure_png, render_page, table_html

__all__ = ["format_generic_summary", "write_generic_report", "fig_result_columns"]


def format_generic_summary(summary: dict) -> str:
    """Plain-text summary: header, parameters with sources, the comparison, warnings."""
    lines = [f"skatesim {summary.get('skatesim_version', '')}: model {summary['model']} on trial "
             f"{summary['trial']!r} ({summary['samples']} samples, {summary['duration']:.2f} s)"]
    lines.append("parameters:")
    for name, p in summary.get("parameters", {}).items():
        value = p["value"]
        shown = f"{value:<10.6g}" if isinstance(value, (int, float)) else f"{value!s:<10}"
        lines.append(f"  {name:12s} = {shown} {p['unit']:10s} [{p['source']}]")
    m = summary.get("metrics", {})
    if m.get("objective") is not None:
        lines.append(f"{m.get('objective_name') or 'objective'} = {m['objective']:.4g}")
    for row in m.get("variables", []):
        measures = ", ".join(f"{k} {v:.4g}" for k, v in row.items()
                             if k not in ("variable", "unit") and isinstance(v, (int, float)) and np.isfinite(v))
        lines.append(f"  {row.get('variable')}: {measures} ({row.get('unit')})")
    for w in summary.get("warnings", []):
        lines.append(f"warning: {w}")
    return "\n".join(lines)


def fig_result_columns(results, max_panels: int = 12):
    """One panel per numeric result column (up to ``max_panels``), labelled with its unit."""
    from matplotlib.figure import Figure

    units = results.attrs.get("units", {})
    cols = [c for c in results.columns if c != "time" and results[c].dtype.kind in "fi"][:max_panels]
    n = max(len(cols), 1)
    fig = Figure(figsize=(10, 2.0 * ((n + 1) // 2) + 0.5), layout="constrained")
    axes = np.atleast_1d(fig.subplots((n + 1) // 2, 2 if n > 1 else 1, sharex=True, squeeze=False)).ravel()
    t = results["time"].to_numpy(float) if "time" in results else np.arange(len(results))
    for ax, c in zip(axes, cols):
        ax.plot(t, results[c].to_numpy(float), lw=1)
        ax.set_ylabel(f"{c} [{units.get(c, '?')}]", fontsize=8)
        ax.grid(alpha=0.3)
    for ax in axes[len(cols):]:
        ax.set_visible(False)
    axes[min(len(cols), len(axes)) - 1].set_xlabel("time [s]")
    return fig


def write_generic_report(out_dir, summary, results, measured=None, inputs=None) -> list[str]:
    """Write ``fig_results.png`` and ``report.html`` into ``out_dir``; returns the paths."""
    png = figure_png(fig_result_columns(results))
    params = [(n, p["value"], p["unit"], p["source"]) for n, p in summary.get("parameters", {}).items()]
    rows = summary.get("metrics", {}).get("variables", [])
    cols = list(dict.fromkeys(k for r in rows for k in r))
    sections = [("Parameters", table_html(("parameter", "value", "unit", "source"), params,
                                          (False, True, False, False)))]
    if rows:
        sections.append(("Agreement with the measurement",
                         table_html(cols, [[r.get(c) for c in cols] for r in rows],
                                    [c not in ("variable", "unit") for c in cols])))
    if summary.get("warnings"):
        sections.append(("Warnings", "<ul>" + "".join(f"<li>{html.escape(w)}</li>" for w in summary["warnings"]) + "</ul>"))
    page = render_page(f"skatesim: {summary['model']} on {summary['trial']}", sections,
                       [("result columns", png, "Every numeric result column against time, with its unit.")])
    out = []
    for name, data in (("fig_results.png", png), ("report.html", page.encode())):
        path = os.path.join(out_dir, name)
        with open(path, "wb") as f:
            f.write(data)
        out.append(path)
    return out
