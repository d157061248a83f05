"""The ski models' part of ``summary.json``: statistics, the comparison with the paper, warnings.

``MODEL.summarize`` of :mod:`skatesim.ski.inverse` and
:mod:`skatesim.ski.forward` call :func:`inverse_summary` and
:func:`forward_summary`; :func:`skatesim.analyze` adds the keys every model
shares (model, trial, parameters, metrics, diagnostics, ...). The paper's
statements compared with come from the trial's metadata
(``"paper_statements"``, written into the bundled examples' sidecars from
:data:`skatesim.ski.cases.CASES`); a trial without them is compared with the
papers' general description (mean resultant near the body weight, dwell,
push, peak-valley-peak vertical force). Times in the comparison are from the
start of the record (``t = 0`` at the first sample), as the papers' times.
Nothing here writes or plots (text and report: :mod:`skatesim.report.ski`).
"""

from __future__ import annotations

import numpy as np

from . import features
from .agreement import bland_altman, residual_histogram
from .fitting import fit_signal

__all__ = ["inverse_summary", "forward_summary", "resultant_fourier", "inverse_paper_comparison",
           "forward_paper_comparison", "force_stats"]

_INV = "Bruzzo et al. (Sports Engineering)"
_FWD = "Bruzzo et al. 2013"


def force_stats(t, y) -> dict:
    """Mean, maximum and minimum of a series with their times (s)."""
    k_max, k_min = int(np.argmax(y)), int(np.argmin(y))
    return {"mean": float(np.mean(y)), "max": float(y[k_max]), "t_max": float(t[k_max]),
            "min": float(y[k_min]), "t_min": float(t[k_min])}


def resultant_fourier(result, n_harmonics: int = 3) -> tuple[dict, np.ndarray]:
    """The paper's smoothing (free-w Fourier fit, eq. 22) applied to the model's resultant force.

    Returns the fit record (coefficients, Pearson r, RMS, residual histogram,
    Bland-Altman of fit vs model) and the fitted values on the result's times.
    """
    t = np.asarray(result.t, dtype=float)
    y = result.data["force_resultant"].to_numpy()
    series, q = fit_signal(t - t[0], y, n_harmonics, name="force_resultant", unit="N")
    fit = series(t - t[0])
    counts, edges = residual_histogram(fit - y)
    ba = bland_altman(fit, y)
    out = {k: q[k] for k in ("n_harmonics", "w", "a0", "a", "b", "convention", "pearson_r", "rms")}
    out["residual_histogram"] = {"counts": counts.tolist(), "edges": edges.tolist()}
    out["bland_altman"] = {k: ba[k] for k in ("bias", "sd", "lower", "upper", "within", "n")}
    return out, fit


def _window_parameter(provenance: dict, name: str, span: float, sample: float, warnings: list) -> dict:
    """The provenance with the record's span as the window parameter (``duration``, ``phase_time``).

    A trial's inputs span the trial, so the parameter's value is replaced by
    the span (its source says what it was); a user value that differs is
    reported in the warnings.
    """
    prov = dict(provenance)
    p = dict(prov[name])
    given = float(p["value"])
    differs = abs(given - span) > 0.5 * sample + 1e-9
    if differs and str(p["source"]).startswith("user"):
        warnings.append(f"{name} = {given:g} s was given, but a trial's inputs span the trial: {span:g} s simulated "
                        "(slice or resample the trial to change it)")
    p["value"] = span
    p["source"] = (f"the trial's time span (not used: {given:g} s, {p['source']})" if differs
                   else f"the trial's time span (= {p['source']})")
    prov[name] = p
    return prov


def _fits_warnings(fits: dict, what: str, warnings: list, r_min: float = 0.99) -> None:
    for name, q in fits.items():
        r = q.get("pearson_r")
        if r is not None and np.isfinite(r) and r < r_min:
            warnings.append(f"the free-w Fourier fit ({what}) of {name} is poor (Pearson r {r:.3f}, RMS "
                            f"{q['rms']:.3g} {q.get('unit', '')}): the model follows the fit, not the samples")


def _paper_meta(trial) -> dict:
    m = trial.metadata
    return {"case": m.get("case", trial.name), "description": m.get("description"), "paper": m.get("paper")}


# --------------------------------------------------------------------------- inverse
def inverse_paper_comparison(tau, table, weight: float, statements: dict, measured: dict | None = None) -> list:
    """Each statement of Bruzzo et al. (Sports Engineering) section 3 against the model's forces.

    ``tau``: time from the start of the push (s); ``measured``: the
    comparison with a measured force (``{"force_resultant": agreement}``), if any.
    """
    R = table["force_resultant"].to_numpy()
    Fz = table["force_vertical"].to_numpy()
    out = []
    mean_R = float(np.mean(R))
    rel = mean_R / weight - 1.0
    st = statements.get("mean_resultant", {"value": weight, "text": "mean near the skier's weight"})
    late = tau > tau[-1] - 0.05
    mean_early = float(np.mean(R[~late]))
    out.append({
        "item": "mean resultant", "paper": st["text"], "paper_value": st.get("value"),
        "model_value": mean_R, "unit": "N", "agrees": bool(abs(rel) <= 0.10),
        "note": (f"model mean {mean_R:.0f} N = {100 * (1 + rel):.0f} % of m g = {weight:.0f} N "
                 f"({mean_early:.0f} N without the last 50 ms)"),
    })
    ext = features.extrema(tau, R, min_prominence=0.02 * weight)
    dw = features.dwells(tau, R)
    st = statements.get("dwell_time", {"value": 0.35, "text": "a dwell around 0.35 s"})
    near = features.nearest(dw + [(a, b, 0.0) for a, b in ext["minima"]], st["value"])
    if near is None:
        out.append({"item": "dwell", "paper": st["text"], "paper_value": st["value"], "model_value": None,
                    "unit": "s", "agrees": False, "note": "the model resultant has no plateau or valley"})
    else:
        out.append({"item": "dwell", "paper": st["text"], "paper_value": st["value"], "model_value": near[0],
                    "unit": "s", "agrees": bool(abs(near[0] - st["value"]) <= 0.05),
                    "note": (f"nearest plateau/valley of the model resultant at {near[0]:.3f} s, "
                             f"{near[0] - st['value']:+.3f} s from the paper's "
                             f"({near[1]:.0f} N); plateaus at {[round(p[0], 3) for p in dw]} s, "
                             f"valleys at {[round(p[0], 3) for p in ext['minima']]} s")})
    st = statements.get("push_time", {"value": 0.47, "text": "a push around 0.47 s"})
    inner = [p for p in ext["maxima"] if p[0] > 0.3]
    t_max, R_max = ext["argmax"]
    if inner:
        p = features.nearest(inner, st["value"])
        out.append({"item": "push (resultant)", "paper": st["text"], "paper_value": st["value"], "model_value": p[0],
                    "unit": "s", "agrees": bool(abs(p[0] - st["value"]) <= 0.05),
                    "note": f"local maximum of the model resultant at {p[0]:.3f} s ({p[1]:.0f} N)"})
    else:
        out.append({"item": "push (resultant)", "paper": st["text"], "paper_value": st["value"],
                    "model_value": None, "unit": "s", "agrees": False,
                    "note": (f"the model resultant has no push peak inside the phase: it rises to the end "
                             f"({R_max:.0f} N at {t_max:.3f} s), driven by the large second derivatives of "
                             f"the fitted angles at the end of their fit window")})
    vz = [p for p in features.extrema(tau, Fz)["maxima"] if p[0] > 0.3]
    if vz:
        p = features.nearest(vz, st["value"])
        out.append({"item": "push (vertical component)", "paper": st["text"] + " (Fig. 16: second vertical peak)",
                    "paper_value": st["value"], "model_value": p[0], "unit": "s",
                    "agrees": bool(abs(p[0] - st["value"]) <= 0.05),
                    "note": f"the model's vertical force peaks at {p[0]:.3f} s ({p[1]:.0f} N)"})
    ez = features.extrema(tau, Fz, min_prominence=0.02 * weight)
    pattern = [("max", p[0]) for p in ez["maxima"]] + [("min", p[0]) for p in ez["minima"]]
    pattern.sort(key=lambda p: p[1])
    kinds = [k for k, _ in pattern]
    ok = any(kinds[i:i + 3] == ["max", "min", "max"] for i in range(len(kinds)))
    st = statements.get("vertical_shape", {"text": "first peak, valley, second peak"})
    out.append({"item": "vertical force shape", "paper": st["text"], "paper_value": None,
                "model_value": [(k, round(tt, 3)) for k, tt in pattern], "unit": "s", "agrees": bool(ok),
                "note": ("peak - valley - peak found: " if ok else "no peak - valley - peak sequence: ")
                + ", ".join(f"{k} at {tt:.3f} s" for k, tt in pattern)})
    res = (measured or {}).get("force_resultant")
    for key, model_key, unit_fmt in (("pearson_measured", "pearson_r", "{:.3f}"),
                                     ("max_difference", "max_abs_difference", "{:.0f} N")):
        if key not in statements:
            continue
        st = statements[key]
        row = {"item": key.replace("_", " "), "paper": st["text"], "paper_value": st.get("value"),
               "model_value": None, "unit": st.get("unit"), "agrees": None}
        if res is None:
            row["note"] = ("not comparable: the paper's measured force series is not published (add a "
                           "measurement to the trial: skatesim.ski.inverse.with_measured_forces, --measured)")
        else:
            row["model_value"] = res[model_key]
            t_rel = res["t_max_abs_difference"] - float(table["time"].iloc[0])
            extra = f" at {t_rel:.3f} s" if key == "max_difference" else ""
            row["note"] = (f"model vs this trial's measured resultant: {unit_fmt.format(res[model_key])}{extra} "
                           "(the paper's value is for its own measurement; not the same data)")
        out.append(row)
    return out


def inverse_summary(trial, inputs, params, provenance, result, comparison, settings) -> dict:
    """The ``ski-leg-inverse`` part of the summary (see :meth:`skatesim.ski.inverse.SkiLegInverse.summarize`)."""
    from . import inverse as inv

    table = result.data
    t = np.asarray(result.t, dtype=float)
    tau = t - t[0]
    weight = params.mass * params.g
    statements = trial.metadata.get("paper_statements") or {}
    warnings = []

    forces = {c: force_stats(tau, table[c].to_numpy()) for c in inv.FORCE_COLUMNS}
    n_harm = inputs.notes.get("n_harmonics", 3)
    fourier, _ = resultant_fourier(result, n_harm)
    measured_cmp = comparison.details.get("measured_forces")
    paper = inverse_paper_comparison(tau, table, weight, statements, measured_cmp)

    from .agreement import agreement
    meas = result.measured
    kin = {"thigh_direction_difference_max": float(meas["thigh_angle_difference"].max()),
           "thigh_direction_difference_mean": float(meas["thigh_angle_difference"].mean())}
    for plane, (i, j) in {"x-y": ("x", "y"), "x-z": ("x", "z")}.items():
        kin[f"hip_pearson_r_{plane}"] = {ax: agreement(t, table[f"hip_{ax}"], meas[f"hip_meas_{ax}"])["pearson_r"]
                                         for ax in (i, j)}
    for ax in "xyz":
        kin[f"hip_{ax}"] = agreement(t, table[f"hip_{ax}"], meas[f"hip_meas_{ax}"])

    # plausibility and honesty checks
    lifted = table["snow_normal"].to_numpy() < 0
    if lifted.any():
        warnings.append(f"the snow's normal force is negative (the ski would lift off) for t >= "
                        f"{tau[np.argmax(lifted)]:.3f} s from the start: the prescribed angles accelerate the body "
                        "downward faster than gravity there (end effect of the Fourier fits)")
    flex = np.degrees(table["knee_flexion"].to_numpy())
    if flex.min() < 0 or flex.max() > 120:
        warnings.append(f"knee flexion {flex.min():.0f}-{flex.max():.0f} deg is outside 0-120 deg")
    order_ok = bool(np.all(table["hip_z"] > table["knee_z"]) and np.all(table["knee_z"] > table["ankle_z"]))
    if not order_ok:
        warnings.append("the posture is not upright everywhere (hip above knee above ankle fails)")
    info = inv.PARAMETER_INFO
    if provenance["frontal_area"]["source"] == info["frontal_area"]["source"]:
        warnings.append(f"frontal area assumed ({params.frontal_area:g} m^2; {_INV} does not print it); the drag is "
                        f"{np.max(np.linalg.norm(table[['drag_x', 'drag_y', 'drag_z']].to_numpy(), axis=1)):.1f} N "
                        "at most, about 1 % of the weight")
    if provenance["initial_speed"]["source"] == info["initial_speed"]["source"]:
        warnings.append(f"initial glide speed assumed {params.initial_speed:g} m/s (trial set-up speed; "
                        f"{_INV} does not print the modelled trial's speed)")
    defaults = [n for n in ("lower_leg_length", "upper_leg_length", "mass")
                if provenance[n]["source"] == info[n]["source"]]
    if defaults and not trial.metadata.get("paper_statements"):
        warnings.append(f"{', '.join(defaults)} are the paper's skier's ({_INV} Table 2), not this athlete's: "
                        "put them in the sidecar's 'parameters' (or 'mass') or pass --set NAME=VALUE")
    if not inputs.measured:
        warnings.append(f"the trial has no measured binding forces; the model is compared with the paper's "
                        f"description of its measurement ({_INV} does not publish the measured series)")
    _fits_warnings(inputs.fits, "eq. 22", warnings)
    sample = 1.0 / trial.sample_rate
    prov = _window_parameter(provenance, "duration", float(tau[-1]), sample, warnings) \
        if inputs.span is not None else provenance

    mech = result.mechanics
    return {
        **_paper_meta(trial),
        "parameters": prov,
        "settings": {"h": result.diagnostics.get("h"), "method": "RK4",
                     "baumgarte_alpha": mech.diagnostics["alpha"], "baumgarte_beta": mech.diagnostics["beta"],
                     "euler_sequence": inv.SEQUENCE + " (intrinsic)", "side": inputs.side, "inputs": inputs.source,
                     "n_harmonics": n_harm, "window": result.diagnostics.get("window"),
                     "fourier_fit": "free-w Fourier series, cos-first (eq. 22), w searched from a phase of "
                                    "0.05 rad over the record (skatesim.ski.fitting)",
                     "geometry": {"lower_leg_axis": "body +z (ankle -> knee), origin at the ankle",
                                  "upper_leg_axis": "body +x (knee -> hip), origin at the knee",
                                  "knee_hinge": "body y axes (C15-C16)",
                                  "paper_frame": "X travel, Y left, Z up (= project frame), left-leg push"},
                     "c17": "psi^3 - psi^2 = psi^3_fitted(t) - psi^2_fitted(t) (relative knee angle)",
                     "friction": "mu N on the ski against its glide, N = snow normal reaction, solved exactly",
                     "drag": "1/2 rho C_d A |v| v at the upper-leg COM",
                     "anthropometry": "de Leva (1996) male: shank + foot (point at ankle), thigh + upper body "
                                      "(point at hip)"},
        "input_fits": inputs.fits,
        "body_masses": result.masses,
        "body_parts": inv.body_elements(params)["parts"],
        "total_mass": float(sum(result.masses.values())),
        "weight": weight,
        "forces": forces,
        "mean_resultant_over_weight": forces["force_resultant"]["mean"] / weight,
        "comparison_with_paper": paper,
        "fourier_fit_resultant": fourier,
        "kinematics_vs_measured": kin,
        "measured_forces": measured_cmp,
        "posture": {"knee_flexion_deg": [float(flex.min()), float(flex.max())],
                    "hip_above_knee_above_ankle": order_ok},
        "residuals": {"max_position": mech.diagnostics["max_residual_position"],
                      "max_velocity": mech.diagnostics["max_residual_velocity"],
                      "max_acceleration": mech.diagnostics["max_residual_acceleration"]},
        "warnings": warnings,
    }


# --------------------------------------------------------------------------- forward
def forward_paper_comparison(v: float, statements: dict, push_fit_r, measured_v=None) -> list:
    """Bruzzo et al. 2013 Table 3 (travel velocities) and the push-off fit against the model."""
    out = []
    st = statements.get("travel_velocity")
    if st:
        rel = v / st["value"] - 1.0
        out.append({"item": "travel velocity", "paper": st["text"], "paper_value": st["value"],
                    "model_value": v, "unit": "m/s", "agrees": bool(abs(rel) <= 0.10),
                    "note": f"model {v:.2f} m/s, {100 * rel:+.0f} % from the paper's simulation"})
    st = statements.get("travel_velocity_mocap")
    if st:
        out.append({"item": "travel velocity (motion capture)", "paper": st["text"],
                    "paper_value": st["value"], "model_value": v, "unit": "m/s",
                    "agrees": bool(abs(v / st["value"] - 1) <= 0.10),
                    "note": f"{100 * (v / st['value'] - 1):+.0f} % from the measured travel velocity"})
    st = statements.get("push_fit_r")
    if st:
        out.append({"item": "Fourier fit of the push-off force", "paper": st["text"],
                    "paper_value": st["value"], "model_value": push_fit_r, "unit": "-", "agrees": None,
                    "note": "r of the eq. 19 fit of this trial's push-off force; the paper's is for its measured "
                            "force (not the same data)"})
    if measured_v is not None:
        out.append({"item": "travel velocity (this trial's measurement)", "paper": "measured COM velocity of the trial",
                    "paper_value": measured_v, "model_value": v, "unit": "m/s",
                    "agrees": bool(abs(v / measured_v - 1) <= 0.10) if measured_v else None,
                    "note": f"model {v:.2f} m/s vs measured {measured_v:.2f} m/s"})
    return out


def forward_summary(trial, inputs, params, provenance, result, comparison, settings) -> dict:
    """The ``ski-leg-forward`` part of the summary (see :meth:`skatesim.ski.forward.SkiLegForward.summarize`)."""
    from . import forward as fwd

    table = result.data
    statements = trial.metadata.get("paper_statements") or {}
    v = result.travel_velocity
    push_r = inputs.fits.get("push_force", {}).get("pearson_r")
    measured_v = inputs.measured.get("travel_velocity")
    warnings = list(result.warnings)
    if trial.metadata.get("representative_profiles"):
        warnings.append(f"{_FWD} prints no force data: the push-off and friction forces of this trial are "
                        "representative profiles (docs/models/ski-leg-forward.md), so the travel velocity is a "
                        "consequence of those choices, not a reproduction of the paper's inputs")
    info = fwd.PARAMETER_INFO
    if provenance["frontal_area"]["source"] == info["frontal_area"]["source"]:
        warnings.append(f"frontal area assumed ({params.frontal_area:g} m^2; {_FWD} does not print it)")
    _fits_warnings(inputs.fits, "eq. 19", warnings)
    sample = 1.0 / trial.sample_rate
    prov = _window_parameter(provenance, "phase_time", float(inputs.phase_time), sample, warnings) \
        if inputs.phase_time is not None else provenance
    return {
        **_paper_meta(trial),
        "parameters": prov,
        "settings": {"h": result.diagnostics.get("h"), "method": "RK4", "first_side": result.settings["first_side"],
                     "stride_side": inputs.side, "n_harmonics": inputs.notes.get("n_harmonics"),
                     **{k: v_ for k, v_ in result.settings.items() if k != "first_side"},
                     "inputs": inputs.source,
                     "fourier_fit": "free-w Fourier series, cos-first (eq. 19), w searched from a phase of "
                                    "0.05 rad over the record (skatesim.ski.fitting)"},
        "body_masses": result.masses,
        "total_mass": float(sum(result.masses.values())),
        "travel_velocity": v,
        "travel_velocity_definition": result.settings["travel_velocity_definition"],
        "travel_velocity_measured": measured_v,
        "final_velocity": float(table["com_vx"].iloc[-1]),
        "strides": result.strides,
        "input_fits": inputs.fits,
        "comparison_with_paper": forward_paper_comparison(v, statements, push_r, measured_v),
        "energy": result.energy,
        "residuals": result.residuals,
        "warnings": warnings,
    }
