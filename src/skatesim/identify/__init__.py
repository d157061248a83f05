"""Parameter identification.

Submodules:

* :mod:`skatesim.identify.glide` — the glide test of Schwab et al. (appendix 8.5):
  air-drag factor ``k1`` and ice friction ``mu`` from a recorded glide, by the
  paper's linear fit with an assumed split ``beta`` and by a direct fit of the
  glide ODE ``m v' = -(k1 v^2 + mu m g)``.
* :mod:`skatesim.identify.fit` — model parameters by minimising ``J_min``
  (Schwab et al., appendix 8.3); import it explicitly.

Importing this package has no side effects (matplotlib is imported only
when a figure is drawn).
"""

from skatesim.identify.glide import (
    GlideResult,
    GlideSpeed,
    OdeEstimate,
    PaperEstimate,
    analyze_glide,
    estimate_ode,
    estimate_paper,
    fig_glide,
    fit_glide_speed,
    format_glide,
    glide_model_position,
    glide_model_speed,
    glide_speed,
    glide_stop_time,
    render_glide_report,
    write_glide,
)

__all__ = [
    "GlideResult",
    "GlideSpeed",
    "OdeEstimate",
    "PaperEstimate",
    "analyze_glide",
    "estimate_ode",
    "estimate_paper",
    "fig_glide",
    "fit_glide_speed",
    "format_glide",
    "glide_model_position",
    "glide_model_speed",
    "glide_speed",
    "glide_stop_time",
    "render_glide_report",
    "write_glide",
]
