"""Comparison of a model result with the trial's measured signals (Schwab et al. appendix 8.3).

One place decides which simulated and measured signals are paired, so the
error measures of the summary and the objective of a parameter fit are the
same quantity.
"""

from __future__ import annotations

import numpy as np

from . import metrics

#: Variables of the paper's error measures (appendix 8.3, Table 3) and the
#: kind of characteristic value each is scaled by in J_min (eq. 24).
ERROR_VARIABLES = {
    "body_x": ("peak_to_peak", "m"),
    "body_y": ("peak_to_peak", "m"),
    "body_vx": ("mean", "m/s"),
    "body_vy": ("peak_to_peak", "m/s"),
    "normal": ("peak", "N"),
    "force": ("peak", "N"),
}
#: Reported as residuals R_j only (Table 3), not part of J_min.
RESIDUAL_ONLY = {"body_ax": "m/s^2", "body_ay": "m/s^2"}



def paired_variables(results, measured) -> tuple[dict, dict]:
    """Simulated and measured signals of the error measures, by variable name.

    Parameters
    ----------
    results : mapping or DataFrame
        Model output columns (``body_x`` ... ``skate_r_normal``), each (N,).
    measured : mapping
        Measured counterparts (``ThreeMassInputs.measured``), each (N,).

    Returns
    -------
    sim, meas : dict of name -> ndarray
        ``body_x, body_y, body_vx, body_vy, body_ax, body_ay`` and, when both
        the model and the trial have local normal forces, ``normal`` (both
        skates concatenated, shape (2N,)).
    """
    sim, meas = {}, {}
    for name in ("body_x", "body_y", "body_vx", "body_vy", *RESIDUAL_ONLY):
        sim[name] = np.asarray(results[name], float)
        meas[name] = np.asarray(measured[name], float)
    have_normal = all(f"skate_{s}_normal" in measured for s in "lr") and \
        np.isfinite(np.asarray(results["skate_l_normal"], float)).any()
    if have_normal:
        sim["normal"] = np.concatenate([np.asarray(results[f"skate_{s}_normal"], float) for s in "lr"])
        meas["normal"] = np.concatenate([np.asarray(measured[f"skate_{s}_normal"], float) for s in "lr"])
    # Total ice force per skate (van der Kruk et al. Table 1 "F"), when the model gives it.
    if all(f"skate_{s}_force_total" in measured for s in "lr") and "skate_l_force_total" in results:
        sim["force"] = np.concatenate([np.asarray(results[f"skate_{s}_force_total"], float) for s in "lr"])
        meas["force"] = np.concatenate([np.asarray(measured[f"skate_{s}_force_total"], float) for s in "lr"])
    return sim, meas


def table1(errors: dict) -> dict:
    """van der Kruk et al. Table 1 from :func:`error_measures`: RMSE, mean and SD of the error, J_min per variable."""
    rows = {}
    for var in ("body_x", "body_y", "body_vx", "body_vy", "force"):
        m = errors["variables"].get(var)
        if m and m.get("E") is not None:
            rows[var] = {"RMSE": m["RMSE"], "mean_error": m["mean_error"], "sd_error": m["sd_error"],
                         "J_min": m["E_normalised"], "unit": m["unit"]}
    return rows


def characteristic_values(meas: dict) -> dict:
    """Characteristic value of each J_min variable (appendix 8.3), from the measurement."""
    return {v: metrics.characteristic_value(meas[v], ERROR_VARIABLES[v][0]) for v in ERROR_VARIABLES if v in meas}


def error_measures(results, measured: dict) -> dict:
    """The paper's error measures between simulation and measurement.

    E_j (eq. 23), R_j (Table 3), RMSE, mean and SD of the error, Pearson r
    per variable, and J_min (eq. 24, dimensionless reading, see
    :func:`skatesim.metrics.j_min`) over body x, y, vx, vy and the local
    normal forces of both skates (concatenated), each scaled by its
    characteristic value of appendix 8.3 computed from the measurement.

    Returns
    -------
    dict
        ``{"J_min": float or None, "J_min_variables": [...], "variables": {name: {...}}}``
    """
    sim, meas = paired_variables(results, measured)
    characteristic = characteristic_values(meas)
    j_vars = list(characteristic)
    table = metrics.error_table({v: sim[v] for v in j_vars}, {v: meas[v] for v in j_vars}, characteristic)
    out = {}
    for v in j_vars:
        row = dict(table[v])
        row["unit"] = ERROR_VARIABLES[v][1]
        row["characteristic_kind"] = ERROR_VARIABLES[v][0]
        out[v] = row
    for v, unit in RESIDUAL_ONLY.items():
        out[v] = {"R": metrics.mean_abs_residual(sim[v], meas[v]), "RMSE": metrics.rmse(sim[v], meas[v]),
                  "unit": unit}
    j = metrics.j_min({v: sim[v] for v in j_vars}, {v: meas[v] for v in j_vars}, characteristic)
    return {"J_min": j, "J_min_variables": j_vars, "variables": out}


