"""One analysis of one trial with one model: trial -> inputs -> simulate -> metrics -> outputs.

:func:`analyze` does the computing and returns an :class:`Analysis`
(nothing is written); :func:`write_analysis` writes ``results.csv``,
``summary.json``, the figures and ``report.html`` into a folder atomically,
so a failed analysis never leaves partial output behind.
"""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np
import pandas as pd

from . import __version__
from .comparison import error_measures, table1
from .io.atomic import atomic_output_dir
from .io.jsonsafe import dumps, to_jsonable
from .models import get_model
from .references import REFERENCES
from .results import Analysis

#: How many times ``window="auto"`` narrows the window as a model names more signals with gaps.
_MAX_WINDOW_ROUNDS = 6


def _probe(trial):
    """A view of `trial` whose item access refuses a signal with gaps (GapError naming it and its gaps).

    A model reads what it needs by ``trial[name]``; checking there means a model refuses only the
    signals it uses, whatever it calls them, and optional signals it reads are checked as well.
    """
    from .trial import Trial

    class Probe(Trial):
        def __getitem__(self, name):
            v = Trial.__getitem__(self, name)
            if np.isnan(v).any():
                Trial.require(self, name)  # raises GapError with the gap table
            return v

        def _new(self, time, signals, metadata):
            return Trial(time, signals, metadata=metadata, name=self.name, source=self.source)

    p = object.__new__(Probe)
    p.__dict__.update(trial.__dict__)
    return p


def parse_window(value):
    """``"auto"``, ``"T0:T1"`` (s) or a pair -> ``"auto"`` or ``(t0, t1)``; None stays None.

    Raises
    ------
    ParameterError
        Not ``auto`` and not two increasing numbers.
    """
    from .errors import ParameterError

    if value is None or value == "auto":
        return value
    try:
        t0, t1 = (float(x) for x in (value.split(":") if isinstance(value, str) else value))
        ok = np.isfinite(t0) and np.isfinite(t1) and t1 > t0
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ParameterError(f"window must be 'auto' or T0:T1 in seconds with T1 > T0 (e.g. 2.5:9), got {value!r}")
    return (t0, t1)


def select_window(trial, window, needed=()):
    """The part of `trial` to analyse, and a record of how it was chosen.

    Parameters
    ----------
    trial : Trial
    window : None, "auto" or (t0, t1)
        None: the whole trial. ``(t0, t1)``: that time range, s. ``"auto"``: the
        longest stretch where all `needed` signals are valid.
    needed : sequence of str
        Signals that must be free of gaps (for ``"auto"``).

    Returns
    -------
    (Trial, dict or None)
        The windowed trial; ``{"t_start", "t_end", "samples", "how"}`` or None.
    """
    from .errors import GapError
    from .gaps import longest_valid_window, valid_mask

    if window is None:
        return trial, None
    if window == "auto":
        if not needed:
            return trial, None
        best = longest_valid_window(valid_mask(trial.signals, needed))
        if best is None or best[1] - best[0] < 2:
            raise GapError(
                f"{trial._label()}: no stretch of two or more samples where {', '.join(needed)} are all "
                "valid, so --window auto finds nothing to analyse; fill gaps with --fill-gaps SECONDS",
                signals=needed)
        a, b = best
        how = f"longest stretch where {', '.join(needed)} are all valid (--window auto)"
        part = trial.slice(trial.time[a], trial.time[b - 1])
    else:
        part = trial.slice(*window)
        how = "given (--window T0:T1)"
    return part, {"t_start": float(part.time[0]), "t_end": float(part.time[-1]),
                  "samples": part.n_samples, "how": how}


def inputs_on_window(mod, trial, window=None, **options):
    """``mod.inputs_from`` on the trial, or on the window `window` selects; refuses used signals with gaps.

    Returns
    -------
    (inputs, Trial, dict or None)
        The model inputs, the trial they were made from and the window record.
    """
    from .errors import GapError

    part, record = select_window(trial, window) if window != "auto" else (trial, None)
    needed: list[str] = []
    for _ in range(_MAX_WINDOW_ROUNDS):
        try:
            return mod.inputs_from(_probe(part), **options), part, record
        except GapError as exc:
            if window != "auto" or not exc.signals or set(exc.signals) <= set(needed):
                raise
            needed += [s for s in exc.signals if s not in needed]
            part, record = select_window(trial, "auto", needed)
    raise GapError(f"{trial._label()}: --window auto did not settle on a window after "
                   f"{_MAX_WINDOW_ROUNDS} rounds (signals with gaps: {', '.join(needed)}); give --window T0:T1",
                   signals=needed)


def analyze(trial, *, model="three-mass-2d", overrides: dict | None = None, fit=None, bootstrap: int = 4,
            show_progress: bool = False, fill_gaps: float | None = None, window=None, **options) -> Analysis:
    """Analyse one trial with one model: inputs, initial state, simulation, comparison, summary.

    Parameters
    ----------
    trial : Trial
    model : str or model object
        A registered name (:data:`skatesim.MODELS`) or an object following
        :class:`skatesim.models.base.Model`.
    overrides : dict, optional
        Parameter values by name (``--set``), SI units.
    fit : sequence of str, optional
        Parameters to estimate by minimising J_min
        (:func:`skatesim.identify.fit.fit_parameters`), e.g. ``["alpha", "k1"]``.
    bootstrap : int
        Noise-bootstrap replicates for the fit's uncertainty (0: none).
    show_progress : bool
        Progress on standard error during long steps.
    fill_gaps : float, optional
        Fill interior gaps (NaN) up to this many seconds first (:meth:`Trial.fill_gaps`).
    window : None, "auto", "T0:T1" or (t0, t1)
        Analyse only a time range: the given one, or ``"auto"``, the longest stretch
        where every signal the model reads is valid. Without it, a signal the model
        reads that has gaps is refused (:class:`~skatesim.errors.GapError`, naming it
        and the gaps' time ranges).
    **options
        Options of the model's steps, routed by name to ``inputs_from``,
        ``initial_state`` and ``simulate`` (e.g. ``switching``, ``n_harmonics``,
        ``substeps`` for the speed-skating models; ``optimize``, ``ga`` for
        ``point-mass-grf``). An option no step takes raises ParameterError.
        ``limits`` (:class:`skatesim.physiology.Limits`) goes to the summary.

    Returns
    -------
    Analysis

    Examples
    --------
    >>> import skatesim
    >>> a = skatesim.analyze(skatesim.example("speed-skating-straight"))   # doctest: +SKIP
    >>> a.metrics.loc["body_x", "RMSE"]                                     # doctest: +SKIP
    """
    from .errors import warn
    from .models.base import ModelBase, split_options

    mod = get_model(model)
    window = parse_window(window)
    recorded = trial
    if fill_gaps is not None:
        trial = trial.fill_gaps(fill_gaps)
    # A model of one's own need not subclass ModelBase: its parameter resolution is the default.
    resolve = getattr(mod, "resolve_params", None) or ModelBase.resolve_params.__get__(mod)
    params, provenance = resolve(overrides, trial.metadata)
    settings = {"limits": options.pop("limits", None)}
    steps = split_options(mod, options)
    settings.update({k: v for step in steps.values() for k, v in step.items()})
    in_opts = dict(steps["inputs_from"])
    if "params" in inspect.signature(mod.inputs_from).parameters:
        in_opts["params"] = params
    if "show_progress" in inspect.signature(mod.simulate).parameters:
        steps["simulate"]["show_progress"] = show_progress
    inputs, trial, window_record = inputs_on_window(mod, trial, window, **in_opts)
    fit_summary = None
    if fit:
        from .identify.fit import combined_uncertainty, fit_parameters, identifiability, noise_bootstrap

        substeps = steps["simulate"].get("substeps", 1)
        fitres = fit_parameters(mod, inputs, params, list(fit), substeps=substeps)
        boot = noise_bootstrap(mod, trial, fitres, replicates=bootstrap, inputs_options=steps["inputs_from"],
                               show_progress=show_progress) if bootstrap and bootstrap > 1 else None
        unc = combined_uncertainty(fitres, boot)
        params = fitres.params
        fit_summary = fitres.to_dict()
        fit_summary["uncertainty"] = unc
        fit_summary["bootstrap"] = boot
        fit_summary["n_simulations_total"] = fitres.n_simulations + (boot["n_simulations"] if boot else 0)
        fit_summary["not_identified"] = identifiability(fitres.fitted, unc, fitres.bounds, trial.columns)
        for name, value in fitres.fitted.items():
            provenance[name] = {"value": value, "unit": provenance[name]["unit"],
                                "source": f"fitted (J_min), ± {unc[name]:.2g} (1 SD)",
                                "uncertainty": unc[name], "start": provenance[name]["value"]}
    inputs = mod.initial_state(inputs, params, **steps["initial_state"])
    result = mod.simulate(inputs, params, **steps["simulate"])
    comparison = mod.compare(result, inputs)
    own = mod.summarize(trial, inputs, params, provenance, result, comparison, settings)
    tables = mod.tables(inputs, result) if hasattr(mod, "tables") else {}
    results = result.table
    t = np.asarray(result.t, float)
    warnings = list(trial.metadata.get("warnings", [])) + list(own.pop("warnings", []))
    if fit_summary is not None:
        warnings += [row["message"] for row in fit_summary["not_identified"]]
    summary = {
        "skatesim_version": __version__,
        "model": mod.name,
        "report": getattr(mod, "report", "generic"),
        "references": {k: REFERENCES[k] for k in getattr(mod, "references", ())},
        "trial": trial.name,
        "source": trial.source,
        "samples": int(t.size),
        "duration": float(t[-1] - t[0]) if t.size else 0.0,
        "sample_rate": float(trial.sample_rate),
        "parameters": provenance,
        "metrics": {"objective": comparison.objective, "objective_name": comparison.objective_name,
                    "variables": comparison.table.reset_index().to_dict(orient="records")},
        "diagnostics": dict(result.diagnostics),
        "success": bool(result.success), "message": result.message,
        "units": {"length": "m", "time": "s", "force": "N", "power": "W", "energy": "J", "angle": "rad"},
        "column_units": dict(results.attrs.get("units", {})),
        "frame": "x forward, y left, z up",
    }
    summary.update(own)
    summary["gaps"] = _gap_summary(recorded, trial)
    if window_record is not None:
        summary["window"] = window_record
        warnings.append(f"analysed {window_record['t_start']:.4g} to {window_record['t_end']:.4g} s of a trial "
                        f"spanning {recorded.time[0]:.4g} to {recorded.time[-1]:.4g} s: {window_record['how']}")
    summary["warnings"] = warnings
    if fit_summary is not None:
        summary["fitted"] = fit_summary["fitted"]
        summary["fit"] = fit_summary
    for w in warnings:
        warn(w)
    return Analysis(summary=to_jsonable(summary), results=results,
                    measured=tables.get("measured", pd.DataFrame({"time": t})),
                    inputs=tables.get("inputs", pd.DataFrame({"time": t})), result=result, comparison=comparison)


def _gap_summary(recorded, analysed) -> dict:
    """Gaps of the trial as recorded (per point), what was filled, what is left in the analysed part."""
    from .gaps import point_gap_table

    rows = point_gap_table(recorded.time, recorded.signals)
    filled = list(analysed.metadata.get("gap_filling", []))
    left = point_gap_table(analysed.time, analysed.signals)
    return {"recorded": rows, "filled": filled, "fill_limit_s": analysed.metadata.get("gap_fill_limit_s"),
            "remaining_in_window": left,
            "note": ("no gaps" if not rows else
                     f"{len(rows)} gap(s) in the recording, {len(filled)} filled "
                     f"({filled[0]['method'] if filled else 'none'}); signals the model did not read may keep gaps")}


def write_analysis(analysis: Analysis, out_dir, *, report: bool = True) -> list[Path]:
    """Write results.csv, summary.json and (optionally) the report into ``out_dir`` atomically.

    Returns the paths written (inside ``out_dir``).
    """
    out_dir = Path(out_dir)
    with atomic_output_dir(out_dir) as stage:
        names = _write_into(stage, analysis, report)
    return [out_dir / n for n in names]


def _write_each(stage: Path, analyses, key: str, report: bool) -> None:
    """One sub-folder per analysis, named by its summary's ``key`` (trial or model)."""
    for a in analyses:
        sub = stage / a.summary[key]
        sub.mkdir()
        _write_into(sub, a, report)


def _write_into(folder: Path, analysis: Analysis, report: bool) -> list[str]:
    """results.csv, summary.json and (optionally) the report of one analysis into ``folder``."""
    analysis.results.to_csv(folder / "results.csv", index=False, float_format="%.9g")
    (folder / "summary.json").write_text(dumps(analysis.summary))
    names = ["results.csv", "summary.json"]
    if report:
        write_report = _output_hook(analysis.summary, "report")
        written = write_report(folder, analysis.summary, analysis.results, analysis.measured, analysis.inputs)
        names += [Path(p).name for p in written]
    return names


def _output_hook(summary: dict, kind: str):
    """The summary formatter or report writer for the summary's report kind (see skatesim.report.REPORTS)."""
    from .report import report_hooks
    return report_hooks(summary.get("report", "speed-skating"))[0 if kind == "summary" else 1]


def format_summary(summary: dict) -> str:
    """Plain-text summary for the terminal, by the model's report kind (:data:`skatesim.report.REPORTS`)."""
    text = _output_hook(summary, "summary")(summary)
    return text + _gap_lines(summary)


def _gap_lines(summary: dict) -> str:
    """The summary's gaps and window as text lines (empty when the trial had no gaps)."""
    from .gaps import describe_filled, format_gap_table

    gaps = summary.get("gaps") or {}
    lines = []
    if gaps.get("recorded"):
        lines.append(f"gaps in the recording ({len(gaps['recorded'])}):")
        lines += ["  " + line for line in format_gap_table(gaps["recorded"], limit=10).splitlines()]
    if gaps.get("filled"):
        lines.append(describe_filled(gaps["filled"], gaps.get("fill_limit_s")))
    window = summary.get("window")
    if window:
        lines.append(f"window: {window['t_start']:.4g} to {window['t_end']:.4g} s ({window['samples']} samples), "
                     f"{window['how']}")
    return ("\n" + "\n".join(lines)) if lines else ""


def rider_table(analyses) -> pd.DataFrame:
    """One row per trial, like Schwab et al. Tables 1-3: fitted parameters, E_j, R_j, J_min.

    Columns: ``trial, mass, alpha, alpha_sd, k1, k1_sd, mu, J_min,
    mean_speed`` then ``E_<variable>`` and ``R_<variable>`` for the error
    variables (E_j of eq. 23 in the variable's unit squared, R_j in its unit).
    """
    rows = []
    for a in analyses:
        s = a.summary
        row = {"trial": s["trial"], "mass": s["parameters"]["mass"]["value"]}
        for name in ("alpha", "k1", "mu"):
            p = s["parameters"].get(name, {})
            row[name] = p.get("value")
            row[f"{name}_sd"] = p.get("uncertainty")
            row[f"{name}_source"] = p.get("source")
        row["J_min"] = s["metrics"]["J_min"]
        row["mean_speed"] = s["mean_speed"]
        for var, m in s["metrics"]["variables"].items():
            if m.get("E") is not None:
                row[f"E_{var}"] = m["E"]
        for var, m in s["metrics"]["variables"].items():
            row[f"R_{var}"] = m.get("R")
        rows.append(row)
    return pd.DataFrame(rows)


def write_table(analyses, out_dir, *, report: bool = True) -> list[Path]:
    """Several trials: one folder per trial, ``riders.csv`` and an index ``report.html``, atomically."""
    out_dir = Path(out_dir)
    table = rider_table(analyses)
    with atomic_output_dir(out_dir) as stage:
        _write_each(stage, analyses, "trial", report)
        table.to_csv(stage / "riders.csv", index=False, float_format="%.6g")
        if report:
            from .report.html import render_page, table_html
            cols = [c for c in table.columns if not c.endswith("_source")]
            rows = [[row[c] for c in cols] for _, row in table.iterrows()]
            links = "".join(f'<li><a href="{a.summary["trial"]}/report.html">{a.summary["trial"]}</a></li>'
                            for a in analyses)
            page = render_page("skatesim: several trials", [
                ("Parameters and error measures per trial (Schwab et al. Tables 1-3)",
                 table_html(cols, rows, [c != "trial" for c in cols])
                 + "<p>alpha, k1, mu: value and its uncertainty (1 SD) where fitted; E_j (eq. 23) in the "
                   "variable's unit squared, R_j (Table 3) in its unit, J_min (eq. 24) dimensionless.</p>"),
                ("Reports per trial", f"<ul>{links}</ul>"),
            ])
            (stage / "report.html").write_text(page)
    return [out_dir / "riders.csv"]


def write_study(kind: str, df: pd.DataFrame, out_dir, *, trial: str, fit: dict, parameters: dict) -> list[Path]:
    """Write a verification study (CSV, figure, summary, page) atomically."""
    from .identify.studies import fig_false_data, fig_sensitivity
    from .report.html import figure_png, render_page, table_html

    out_dir = Path(out_dir)
    stem = kind.replace("-", "_")
    fig = fig_sensitivity(df) if kind == "sensitivity" else fig_false_data(df)
    png = figure_png(fig)
    summary = {"study": kind, "trial": trial, "parameters": parameters, "fit": fit,
               "rows": df.to_dict(orient="records")}
    if kind == "sensitivity":
        summary["minimum"] = {n: float(d.loc[d["J_min"].idxmin(), "value"]) for n, d in df.groupby("parameter")}
        caption = ("J_min as one parameter varies about its fitted value with the others held fixed; the "
                   "filled circle is the fitted value. A curve whose minimum is at the circle means the fit "
                   "is at a minimum; a flat curve means the data say little about that parameter.")
    else:
        summary["minimum"] = {d: float(sel.loc[sel["J_min"].idxmin(), "A"]) for d, sel in df.groupby("direction")}
        caption = ("J_min after refitting alpha and k1, against the amplitude of A cos(2 pi t/T) added to the "
                   "measured body velocity. A minimum at A = 0 means the model explains the true motion "
                   "better than any corrupted one: the fit is not mere curve fitting.")
    with atomic_output_dir(out_dir) as stage:
        df.to_csv(stage / f"{kind}.csv", index=False, float_format="%.8g")
        (stage / f"fig_{stem}.png").write_bytes(png)
        (stage / "summary.json").write_text(dumps(summary))
        cols = list(df.columns)
        page = render_page(f"skatesim study: {kind} — {trial}", [
            ("Fit used", table_html(("parameter", "value"), list((fit.get("fitted") or {}).items()), (False, True))),
            ("Values", table_html(cols, df.values.tolist(), [df[c].dtype.kind in "fi" for c in cols])),
        ], [(kind, png, caption)])
        (stage / "report.html").write_text(page)
    return [out_dir / f"{kind}.csv"]


def comparison_table(analyses) -> pd.DataFrame:
    """Error measures of several models on one trial, one row per (model, variable)."""
    rows = []
    for a in analyses:
        s = a.summary
        for var, m in s["metrics"]["variables"].items():
            rows.append({"model": s["model"], "variable": var, "unit": m.get("unit"), "E": m.get("E"),
                         "R": m.get("R"), "RMSE": m.get("RMSE"), "mean_error": m.get("mean_error"),
                         "sd_error": m.get("sd_error"), "J_min_variable": m.get("E_normalised")})
        rows.append({"model": s["model"], "variable": "J_min (all)", "J_min_variable": s["metrics"]["J_min"]})
    return pd.DataFrame(rows)


def write_comparison(analyses, out_dir, *, report: bool = True) -> list[Path]:
    """Several models on one trial: a folder per model, ``comparison.csv`` and an overview page."""
    out_dir = Path(out_dir)
    table = comparison_table(analyses)
    with atomic_output_dir(out_dir) as stage:
        _write_each(stage, analyses, "model", report)
        table.to_csv(stage / "comparison.csv", index=False, float_format="%.6g")
        if report:
            from .report.comparison import fig_comparison
            from .report.html import figure_png, render_page, table_html
            png = figure_png(fig_comparison(analyses))
            (stage / "fig_comparison.png").write_bytes(png)
            variables = list(dict.fromkeys(table["variable"]))
            models = [a.summary["model"] for a in analyses]
            rows = []
            for var in variables:
                row = [var]
                for m in models:
                    sel = table[(table["model"] == m) & (table["variable"] == var)]
                    if len(sel):
                        r = sel.iloc[0]
                        row += [r["RMSE"], r["J_min_variable"]]
                    else:
                        row += [None, None]
                rows.append(row)
            headers = ["variable"] + [f"{m}: {k}" for m in models for k in ("RMSE", "J_min")]
            links = "".join(f'<li><a href="{m}/report.html">{m}</a></li>' for m in models)
            page = render_page(f"skatesim: models compared on {analyses[0].summary['trial']}", [
                ("Errors side by side (RMSE in the variable's unit; J_min per variable dimensionless)",
                 table_html(headers, rows, [False] + [True] * (len(headers) - 1))),
                ("Reports per model", f"<ul>{links}</ul>"),
            ], [("overlaid simulations", png,
                 "Measured (gray) against each model; the forces are the local normal forces of each skate.")])
            (stage / "report.html").write_text(page)
    return [out_dir / "comparison.csv"]
