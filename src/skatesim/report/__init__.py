"""Report: figures (matplotlib, headless) and a self-contained HTML report.

Nothing here uses ``matplotlib.pyplot``; every figure is a
:class:`matplotlib.figure.Figure` built directly, so importing or using this
package selects no backend and needs no display.
"""

from .figures import (
    fig_body_kinematics,
    fig_energy,
    fig_lateral_forces,
    fig_leg_extensions,
    fig_leg_power,
    fig_normal_forces,
    fig_top_view,
)
from .html import build_figures, render_report, write_report

#: Report kinds (a model's ``report`` attribute) -> (summary formatter, report writer), as
#: "module:function" imported on use.
REPORTS = {
    "speed-skating": ("skatesim.report.text:format_speed_skating_summary", "skatesim.report.html:write_report"),
    "markerless": ("skatesim.report.markerless:format_markerless_summary",
                   "skatesim.report.markerless:write_markerless_report"),
    "ski": ("skatesim.report.ski:format_ski_summary", "skatesim.report.ski:write_ski_report"),
    "generic": ("skatesim.report.generic:format_generic_summary", "skatesim.report.generic:write_generic_report"),
}


def report_hooks(kind: str):
    """(summary formatter or None, report writer) of a report kind; unknown kinds get the generic report."""
    import importlib

    def load(spec):
        if spec is None:
            return None
        module, name = spec.split(":")
        return getattr(importlib.import_module(module), name)

    fmt, writer = REPORTS.get(kind, REPORTS["generic"])
    return load(fmt), load(writer)

__all__ = [
    "fig_leg_extensions",
    "fig_body_kinematics",
    "fig_normal_forces",
    "fig_lateral_forces",
    "fig_leg_power",
    "fig_top_view",
    "fig_energy",
    "build_figures",
    "render_report",
    "write_report",
    "REPORTS",
    "report_hooks",
]
