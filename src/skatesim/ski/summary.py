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
           "forward_paper_comparison", "force_stats", "curve_features", "knee_comparison", "printed_resolution",
           "perturbed_published_inputs", "precision_band", "FEATURES", "leg_roll_from_thigh"]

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


# --------------------------------------------------------------------------- inverse: features, knees, band
#: The reported features of an inverse run (:func:`curve_features`): name -> (unit, description).
FEATURES = {
    "mean_resultant": ("N", "mean of the resultant over the output samples"),
    "dwell_time": ("s", "time of the dwell: the minimum of the resultant between touch-down and push peak"),
    "dwell_value": ("N", "the resultant at the dwell"),
    "push_time": ("s", "time of the push peak (highest interior maximum after the touch-down peak)"),
    "push_value": ("N", "the resultant at the push peak"),
    "min_snow_normal": ("N", "minimum of the snow's normal force on the ski (negative: the ski would lift off)"),
}


def curve_features(tau, table, weight: float) -> dict:
    """The reported features of one run (:data:`FEATURES`, plus the touch-down peak and the low stretch).

    Parameters
    ----------
    tau : array_like, shape (N,)
        Time from the start of the push, s.
    table : DataFrame
        ``force_resultant`` and ``snow_normal`` (N).
    weight : float
        ``m g``, N: peaks smaller than 2 % of it are ignored; the low stretch
        is the dwell's neighbourhood within 5 % of it.
    """
    tau = np.asarray(tau, dtype=float)
    R = np.asarray(table["force_resultant"], dtype=float)
    N = np.asarray(table["snow_normal"], dtype=float)
    pf = features.push_features(tau, R, min_prominence=0.02 * weight, stretch=0.05 * weight)
    k = int(np.argmin(N))
    dw, pk, td = pf["dwell"], pf["push_peak"], pf["touchdown_peak"]
    return {"mean_resultant": float(np.mean(R)),
            "dwell_time": dw[0] if dw else None, "dwell_value": dw[1] if dw else None,
            "push_time": pk[0] if pk else None, "push_value": pk[1] if pk else None,
            "min_snow_normal": float(N[k]), "t_min_snow_normal": float(tau[k]),
            "touchdown_time": td[0] if td else None, "touchdown_value": td[1] if td else None,
            "low_stretch": list(pf["low_stretch"]) if pf["low_stretch"] else None,
            "end_value": float(R[-1]), "max_resultant": float(R.max()), "t_max_resultant": float(tau[int(R.argmax())])}


def knee_comparison(inputs, params, result, *, h: float) -> dict:
    """Features of the run with the other knee (:data:`skatesim.ski.inverse.KNEES`) beside this run's.

    Returns ``{"ball": features, "hinge": features, "h": h}``
    (:func:`curve_features`); the other knee is simulated with the same
    inputs, parameters and step (one more run, ~1-3 s).
    """
    from . import inverse as inv

    knee = result.diagnostics.get("knee", "ball")
    other = "hinge" if knee == "ball" else "ball"
    weight = params.mass * params.g
    res2 = inv.simulate(inputs, params, h=h, knee=other)
    out = {}
    for name, r in ((knee, result), (other, res2)):
        t = np.asarray(r.t, dtype=float)
        out[name] = curve_features(t - t[0], r.data, weight)
        out[name]["max_residual_position"] = float(r.diagnostics["max_residual_position"])
    out["h"] = float(h)
    out["curve_other"] = {"knee": other, "time": np.asarray(res2.t, dtype=float),
                          "force_resultant": res2.data["force_resultant"].to_numpy()}
    return out


def printed_resolution(value: float) -> float:
    """One unit of the last printed digit of a table value (``26156.0`` was printed ``26,156``: 1).

    The shortest decimal that reads back as the float is the printed
    number (Tables 3-4 print up to 4 significant decimals; a trailing
    ``.0`` is an integer).
    """
    text = repr(float(value))
    if "e" in text or "E" in text:
        mant, exp = text.lower().split("e")
        dec = len(mant.split(".")[1].rstrip("0")) if "." in mant else 0
        return 10.0 ** (int(exp) - dec)
    if "." not in text:
        return 1.0
    dec = text.split(".")[1].rstrip("0")
    return 10.0 ** (-len(dec)) if dec else 1.0


def perturbed_published_inputs(published: dict, rng, like, window=(0.0, 0.55)):
    """Inputs from the published coefficients, each moved uniformly within half a unit of its last digit.

    Parameters
    ----------
    published : dict
        The sidecar's ``published_series`` (per trial column: ``w``, ``a0``,
        ``a``, ``b``, cos-first).
    rng : numpy.random.Generator or None
        None: the coefficients as printed.
    like : InverseInputs
        Side, ``t0`` and span to copy.
    """
    from ..signals.fourier_free import fourier_cos_first
    from .inverse import TRIAL_COLUMNS, InverseInputs

    def jitter(v):
        v = float(v)
        return v if rng is None else v + rng.uniform(-0.5, 0.5) * printed_resolution(v)

    series = {}
    for c in TRIAL_COLUMNS:
        p = published[c]
        series[c] = fourier_cos_first(jitter(p["w"]), jitter(p["a0"]), [jitter(v) for v in p["a"]],
                                      [jitter(v) for v in p["b"]], t_ref=0.0, window=window)
    return InverseInputs(lower_leg=tuple(series[c] for c in TRIAL_COLUMNS[:3]),
                         upper_leg=tuple(series[c] for c in TRIAL_COLUMNS[3:]), side=like.side,
                         source="published coefficients within their printed precision", t0=like.t0, span=like.span)


def precision_band(inputs, params, result, n: int, *, seed: int = 0, h_band: float = 1e-2) -> dict:
    """The spread the printed precision of Tables 3-4 puts on the force curve and on every feature.

    Each of the 48 coefficients is drawn uniformly within half a unit of its
    last printed digit (:func:`printed_resolution`), ``n`` times (seeded).
    To keep the cost at about one second per sample, each draw and the
    printed coefficients are run at the step ``h_band`` and the
    *difference* draw - printed is added to ``result`` (same knee), so the
    band is centred on the reported run and the step's own small error
    cancels.

    Returns
    -------
    dict
        ``n``, ``seed``, ``h_band``, ``curve`` (``time``, ``p05``, ``p95``,
        ``min``, ``max`` of the resultant, N) and ``features``: per
        :data:`FEATURES` name ``{"min", "max", "p05", "p95", "missing"}``
        (``missing``: draws without that feature).
    """
    from . import inverse as inv

    published = inputs.notes.get("published_series")
    if not published:
        from ..errors import ParameterError
        raise ParameterError("precision_band needs the published Fourier coefficients (the trial's "
                                 "'published_series', as in the example ski-skating-bruzzo2016); this trial has none")
    n = int(n)
    knee = result.diagnostics.get("knee", "ball")
    weight = params.mass * params.g
    t = np.asarray(result.t, dtype=float)
    tau = t - t[0]
    cols = ("force_resultant", "snow_normal")
    base = {c: result.data[c].to_numpy() for c in cols}

    def run(rng):
        r = inv.simulate(perturbed_published_inputs(published, rng, inputs), params, h=h_band, knee=knee)
        tt = np.asarray(r.t, dtype=float)
        return {c: np.interp(t, tt, r.data[c].to_numpy()) for c in cols}

    ref = run(None)
    rng = np.random.default_rng(seed)
    curves, feats = [], {k: [] for k in FEATURES}
    for _ in range(n):
        d = run(rng)
        shifted = {c: base[c] + d[c] - ref[c] for c in cols}
        curves.append(shifted["force_resultant"])
        f = curve_features(tau, shifted, weight)
        for k in FEATURES:
            feats[k].append(f[k])
    C = np.array(curves)
    out = {"n": n, "seed": int(seed), "h_band": float(h_band), "knee": knee,
           "curve": {"time": t, "p05": np.percentile(C, 5, axis=0), "p95": np.percentile(C, 95, axis=0),
                     "min": C.min(axis=0), "max": C.max(axis=0)},
           "features": {}}
    for k, vals in feats.items():
        v = np.array([x for x in vals if x is not None], dtype=float)
        out["features"][k] = {"unit": FEATURES[k][0], "missing": int(n - v.size),
                              **({"min": float(v.min()), "max": float(v.max()), "p05": float(np.percentile(v, 5)),
                                  "p95": float(np.percentile(v, 95))} if v.size else
                                 {"min": None, "max": None, "p05": None, "p95": None})}
    return out


def leg_roll_from_thigh(lower_leg, upper_leg, t, sequence: str = "ZXY") -> np.ndarray:
    """Roll of the whole leg (ankle -> hip line) about the travel direction, from both segments' own angles.

    The representative leg roll for the forward model (Bruzzo et al. 2013)
    read with the thigh's own three angles (the ball knee), not with the
    hinge's thigh that copies the shank's roll: the hip relative to the
    ankle is ``L2 A^2 e_z + L3 A^3 e_x`` and the roll is
    ``atan2(-(hip - ankle)_y, (hip - ankle)_z)`` (positive: the hip to the
    right of the ankle, the forward model's ``lower_leg_roll`` sign).

    Parameters
    ----------
    lower_leg, upper_leg : sequence of 3 callables
        ZXY angle functions ``f(t)`` of shank and thigh (rad), e.g.
        ``bruzzo2016_inputs().lower_leg`` / ``.upper_leg``.
    t : array_like, shape (N,)
        Times, s.

    Returns
    -------
    ndarray, shape (N,)
        rad. Segment lengths of Bruzzo et al. (Sports Engineering) Table 2.
    """
    from ..mechanics.rotations import rotation_matrix
    from .inverse import SHANK_AXIS, THIGH_AXIS, InverseParams

    p = InverseParams()
    t = np.asarray(t, dtype=float)
    a2 = np.column_stack([np.asarray(f(t), dtype=float) for f in lower_leg])
    a3 = np.column_stack([np.asarray(f(t), dtype=float) for f in upper_leg])
    d = p.lower_leg_length * (rotation_matrix(a2, sequence) @ SHANK_AXIS) \
        + p.upper_leg_length * (rotation_matrix(a3, sequence) @ THIGH_AXIS)
    return np.arctan2(-d[:, 1], d[:, 2])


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
    cf = curve_features(tau, table, weight)
    st = statements.get("dwell_time", {"value": 0.35, "text": "a dwell around 0.35 s"})
    if cf["dwell_time"] is None:
        out.append({"item": "dwell", "paper": st["text"], "paper_value": st["value"], "model_value": None,
                    "unit": "s", "agrees": False,
                    "note": "the model resultant has no minimum between a touch-down peak and a later maximum"})
    else:
        lo, hi = cf["low_stretch"] or (cf["dwell_time"], cf["dwell_time"])
        near = abs(cf["dwell_time"] - st["value"]) <= 0.05 or lo <= st["value"] <= hi
        out.append({"item": "dwell", "paper": st["text"], "paper_value": st["value"], "model_value": cf["dwell_time"],
                    "unit": "s", "agrees": bool(near),
                    "note": (f"minimum of the model resultant between the touch-down peak "
                             f"({cf['touchdown_value']:.0f} N at {cf['touchdown_time']:.3f} s) and the "
                             + (f"push peak: {cf['dwell_value']:.0f} N at {cf['dwell_time']:.3f} s"
                                if cf["push_time"] is not None else
                                f"end of the rise: {cf['dwell_value']:.0f} N at {cf['dwell_time']:.3f} s")
                             + f" ({cf['dwell_time'] - st['value']:+.3f} s from the paper's); within "
                               f"{0.05 * weight:.0f} N of it over {lo:.3f}-{hi:.3f} s")})
    st = statements.get("push_time", {"value": 0.47, "text": "a push around 0.47 s"})
    if cf["push_time"] is not None:
        out.append({"item": "push (resultant)", "paper": st["text"], "paper_value": st["value"],
                    "model_value": cf["push_time"], "unit": "s",
                    "agrees": bool(abs(cf["push_time"] - st["value"]) <= 0.05),
                    "note": f"push peak of the model resultant at {cf['push_time']:.3f} s ({cf['push_value']:.0f} N), "
                            f"{cf['end_value']:.0f} N at the end"})
    else:
        out.append({"item": "push (resultant)", "paper": st["text"], "paper_value": st["value"],
                    "model_value": None, "unit": "s", "agrees": False,
                    "note": (f"the model resultant has no push peak inside the phase: it rises to "
                             f"{cf['max_resultant']:.0f} N at {cf['t_max_resultant']:.3f} s")})
    out.append({"item": "snow normal force", "paper": "the ski stays on the snow (implied)", "paper_value": 0.0,
                "model_value": cf["min_snow_normal"], "unit": "N", "agrees": bool(cf["min_snow_normal"] >= 0.0),
                "note": f"minimum of the snow's normal force {cf['min_snow_normal']:.0f} N at "
                        f"{cf['t_min_snow_normal']:.3f} s"})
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
    knee = result.diagnostics.get("knee", "ball")
    lifted = table["snow_normal"].to_numpy() < 0
    if lifted.any():
        why = ("the hinge knee makes the thigh follow the shank's roll fit, which accelerates hard at the end of "
               "the window (theta^2'' = +47 rad/s^2 at 0.55 s for the paper case), so the hip is driven down "
               "faster than gravity; knee='ball' follows the thigh's own angles" if knee == "hinge" else
               "the prescribed angles accelerate the body downward faster than gravity there")
        warnings.append(f"the snow's normal force is negative (the ski would lift off) for t >= "
                        f"{tau[np.argmax(lifted)]:.3f} s from the start: {why}")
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
                                  "knee": ("ball joint (C12-C14), the thigh's three angles prescribed (Table 4)"
                                           if knee == "ball" else "revolute, hinge = body y axes (C12-C16)"),
                                  "paper_frame": "X travel, Y left, Z up (= project frame), left-leg push"},
                     "c17": ("phi^3, theta^3, psi^3 = Table 4 fits (with C15-C16 replaced by the ball knee)"
                             if knee == "ball" else
                             "psi^3 - psi^2 = psi^3_fitted(t) - psi^2_fitted(t) (relative knee angle)"),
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
        "knee": knee,
        "features": curve_features(tau, table, weight),
        "knee_comparison": _knee_comparison_summary(result),
        "precision_band": _band_summary(result),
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


def _knee_comparison_summary(result):
    kc = result.extras.get("knee_comparison")
    if not kc:
        return None
    return {k: v for k, v in kc.items() if k != "curve_other"}


def _band_summary(result):
    b = result.extras.get("precision_band")
    if not b:
        return None
    c = b["curve"]
    width = c["max"] - c["min"]
    return {"n": b["n"], "seed": b["seed"], "h_band": b["h_band"], "knee": b["knee"],
            "method": "each coefficient of Tables 3-4 uniform within half a unit of its last printed digit",
            "features": b["features"],
            "curve_width_max": float(width.max()), "curve_width_mean": float(width.mean()),
            "curve_width_p05_p95_max": float((c["p95"] - c["p05"]).max())}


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
