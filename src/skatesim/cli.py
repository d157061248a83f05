"""The ``skatesim`` command.

``skatesim analyze [TRIAL ...]``   analyse trials (default: the bundled example), optionally --fit
``skatesim glide [TRIAL]``         k1 and mu from a glide (Schwab et al. appendix 8.5)
``skatesim study KIND [TRIAL]``    sensitivity (Fig. 8) or false-data (Fig. 9) study
``skatesim strokes TRIAL``         foot-on / foot-off events of a keypoint trial (Zhu et al., Fig. 14)
``skatesim info FILE``             summary of a C3D, TRC, OpenSim .mot or native trial file
``skatesim optimize [TRIAL]``      the technique of maximal steady speed (three-mass-2d, CasADi/IPOPT)
``skatesim convert FILE --out X``  a C3D or TRC file in the native trial format
``skatesim examples``              list the bundled example trials
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import __version__
from .errors import ParameterError, SkatesimError
from .models import MODELS  # names only: the registry loads a model on first use



def _parse_set(items) -> dict:
    out = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ParameterError(f"--set expects NAME=VALUE (e.g. --set mass=80), got {item!r}")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise ParameterError(f"--set {name.strip()}: {value!r} is not a number") from None
    return out


def _harmonics(value: str):
    if value == "auto":
        return "auto"
    try:
        k = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError("must be 'auto' or a whole number of harmonics") from None
    if k < 1:
        raise argparse.ArgumentTypeError("must be at least 1")
    return k


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="skatesim", description="Mechanics of skating locomotion from recorded trials.")
    p.add_argument("--version", action="version", version=f"skatesim {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    a = sub.add_parser("analyze", help="run a model on a trial and write results, summary and report",
                       description="Run a model on a trial (NAME.csv + NAME.json) and write results.csv, "
                                   "summary.json and report.html into --out. Without a trial, the bundled "
                                   "default example is used.")
    a.add_argument("trials", nargs="*", type=Path,
                   help="trial CSV file(s) in the native format (point-mass-grf also reads a TRC file)")
    a.add_argument("--example", action="append", metavar="NAME",
                   help="analyse a bundled example by name (see 'skatesim examples'); may be repeated")
    a.add_argument("--model", default=None,
                   help="model name: " + ", ".join(MODELS) + " (default: the model the trial's sidecar names, "
                        "else three-mass-2d); several separated by commas are run on the same trial and compared, "
                        "e.g. --model three-mass-2d,two-mass-3d")
    a.add_argument("--set", action="append", metavar="NAME=VALUE", dest="set_",
                   help="set a model parameter, e.g. --set mass=80 --set alpha=0.682 --set k1=0.153; "
                        "'skatesim models' lists every model's parameters with unit, range and default source")
    a.add_argument("--out", type=Path, default=Path("out"), help="output folder (default: ./out)")
    a.add_argument("--switching", default=None,
                   choices=["auto", "contact", "contact-touchdown", "contact-midpoint", "force-drop",
                            "equal-force", "kinematic"],
                   help="how the active skate is found (default auto: contact flags, else force drop, "
                        "else kinematics)")
    a.add_argument("--n-harmonics", type=_harmonics, default=None, dest="n_harmonics",
                   help="harmonics of the input fits: speed skating eq. 16, a number (paper: 5) or auto (default); "
                        "ski models, the free-w Fourier fits (default 3)")
    a.add_argument("--substeps", type=int, default=None, help="RK4 steps per sample interval (default 1)")
    a.add_argument("--fill-gaps", type=float, metavar="SECONDS",
                   help="fill NaN gaps up to this length by linear interpolation (default: refuse NaNs)")
    a.add_argument("--no-report", action="store_true", help="skip figures and report.html")
    a.add_argument("--fit", type=_names, metavar="NAMES",
                   help="estimate these parameters by minimising J_min, e.g. --fit alpha,k1 (fit bounds from the "
                        "parameter definitions: alpha 0..1, k1 0.1..0.3 as in Schwab et al. appendix 8.3)")
    a.add_argument("--bootstrap", type=int, default=4, metavar="N",
                   help="noise-bootstrap replicates for the fit's uncertainty (default 4; 0 = curvature "
                        "and stroke jackknife only)")
    _add_limits(a)

    ski = a.add_argument_group("ski-leg-inverse / ski-leg-forward (Bruzzo et al.)")
    ski.add_argument("--measured", type=Path, metavar="CSV",
                     help="ski-leg-inverse: measured binding forces to compare (CSV with time in s and any of "
                          "force_resultant, force_propulsive, force_lateral, force_vertical in N)")
    grf = a.add_argument_group("point-mass-grf (Zhu et al.: forces from markerless keypoints)")
    grf.add_argument("--optimize", action="store_true", default=None,
                     help="also run the genetic algorithm (Table 6) and report the optimised forces")
    _add_grf_options(grf, defaults=False)
    grf.add_argument("--generations", type=int, default=None, help="GA: MAXGEN (default 300, Table 6)")
    grf.add_argument("--population", type=int, default=None, help="GA: NIND in total (default 300, Table 6)")
    grf.add_argument("--subpopulations", type=int, default=None, help="GA: SUBPOP (default 20, Table 6)")
    grf.add_argument("--seed", type=int, default=None, help="GA: random seed (default 0)")
    grf.add_argument("--workers", type=int, default=None,
                     help="GA: threads evaluating each generation (default 1; the result does not depend on it)")

    k = sub.add_parser("strokes", help="detect strokes (foot-on, foot-off) in a keypoint trial",
                       description="Detect foot-on and foot-off of both skates from the knee angles and the "
                                   "blade-front heights (Zhu et al., Fig. 14); print them and write "
                                   "strokes.json and fig_strokes.png into --out.")
    k.add_argument("trial", nargs="?", type=Path, help="keypoint trial (native CSV or TRC)")
    k.add_argument("--example", help="a bundled example by name")
    k.add_argument("--set", action="append", metavar="NAME=VALUE", dest="set_", help="mass=KG (TRC files)")
    k.add_argument("--out", type=Path, default=Path("out-strokes"), help="output folder (default ./out-strokes)")
    k.add_argument("--fill-gaps", type=float, metavar="SECONDS", help="fill tracking gaps up to this long")
    _add_grf_options(k)

    i = sub.add_parser("info", help="summary of a C3D, TRC, OpenSim .mot or native trial file",
                       description="Print rates, frames, units, point and analog labels and events of a file.")
    i.add_argument("file", type=Path)
    i.add_argument("--mapping", type=Path, help="marker-to-landmark mapping file (.json or two-column .csv)")
    c = sub.add_parser("convert", help="convert a C3D or TRC file to the native trial format",
                       description="Write NAME.csv + NAME.json (points in metres as LABEL_x/_y/_z, labels in "
                                   "snake_case or from --mapping) and NAME.analog.csv (analog channels at their "
                                   "own rate), atomically.")
    c.add_argument("file", type=Path)
    c.add_argument("--out", type=Path, required=True, help="NAME.csv")
    c.add_argument("--mapping", type=Path, help="marker-to-landmark mapping file (.json or two-column .csv)")
    c.add_argument("--frame", help="axes of the file to convert to the project frame: file (default for C3D, "
                                   "no rotation), project, opensim (y up), paper (Zhu et al.), or e.g. 'x=+y,y=-x,z=+z'")
    c.add_argument("--fill-gaps", type=float, metavar="SECONDS", help="fill point gaps up to this long")

    o = sub.add_parser("optimize", help="the periodic technique of maximal steady-state speed (three-mass-2d, "
                                        "two-mass-3d)",
                       description="Find leg extensions, steer (and, for two-mass-3d, body height) and stroke "
                                   "time that maximise the mean forward speed at an aerobic power (--power-avg) "
                                   "under leg-reach, force-velocity, positive-power, balance, propulsion and "
                                   "steer-rate limits (CasADi/IPOPT, docs/optimal.md), or the least power for a "
                                   "speed (--target-speed); re-simulate the optimum with the ordinary simulator; "
                                   "write results.csv, summary.json, figures and report.html into --out.")
    o.add_argument("trial", nargs="?", type=Path, help="trial CSV: its skater and its pattern as the initial guess "
                                                       "(default: the bundled example)")
    o.add_argument("--example", help="a bundled example by name")
    o.add_argument("--model", default="three-mass-2d", choices=("three-mass-2d", "two-mass-3d"),
                   help="three-mass-2d (Schwab et al., default) or two-mass-3d (van der Kruk et al.: adds the body height, its "
                        "vertical work, the 3D leg length and the lean with the real height; default trial "
                        "speed-skating-3d)")
    o.add_argument("--set", action="append", metavar="NAME=VALUE", dest="set_",
                   help="mass, alpha (three-mass-2d) or eta (two-mass-3d), k1, mu")
    o.add_argument("--power-avg", type=float, metavar="W", help="aerobic (average) power, W")
    o.add_argument("--target-speed", type=float, metavar="M/S",
                   help="instead of --power-avg: the reverse problem, the least average power at which the "
                        "model holds this mean speed")
    o.add_argument("--sweep", metavar="power-avg=LO:HI:STEP", help="also sweep the average power, e.g. "
                                                                   "power-avg=250:450:25")
    o.add_argument("--height", type=float, metavar="M", help="skater height, m (scales the leg reach and the "
                                                             "centre-of-mass height; default 1.80)")
    o.add_argument("--limit", action="append", metavar="NAME=VALUE", dest="limit",
                   help="override a limit: leg_max (m), leg_min (m), v_min (m), steer_rate_max (rad/s), "
                        "com_height (m), f0 (N), vmax (m/s), curvature (-); two-mass-3d also leg_length, "
                        "height_min, height_max (m)")
    o.add_argument("--near-optimal", type=float, default=0.01, metavar="FRACTION",
                   help="speed fraction defining near-optimal techniques for the stroke-time range "
                        "(default 0.01; 0 skips the two extra solves per power)")
    o.add_argument("--out", type=Path, default=Path("out-optimize"), help="output folder (default ./out-optimize)")
    o.add_argument("--fill-gaps", type=float, metavar="SECONDS", help=argparse.SUPPRESS)

    g = sub.add_parser("glide", help="air drag k1 and ice friction mu from a glide trial (Schwab et al. appendix 8.5)",
                       description="Estimate k1 and mu from a trial in which the skater glides without pushing: "
                                   "the paper's linear fit with the split beta (eqs. 25-27) and a direct fit of "
                                   "m v' = -(k1 v^2 + mu m g).")
    g.add_argument("trial", nargs="?", type=Path, help="glide trial CSV (default: the bundled example 'glide')")
    g.add_argument("--example", help="a bundled example by name")
    g.add_argument("--beta", type=float, default=0.8, help="air share of the resistance for the paper's method "
                                                           "(default 0.8, Schwab et al. eq. 26)")
    g.add_argument("--set", action="append", metavar="NAME=VALUE", dest="set_", help="mass=KG, g=M/S2")
    g.add_argument("--out", type=Path, default=Path("out-glide"), help="output folder (default ./out-glide)")

    st = sub.add_parser("study", help="verification studies of Schwab et al. section 6")
    st.add_argument("kind", choices=["sensitivity", "false-data"],
                    help="sensitivity: J_min against alpha, k1, m (Fig. 8); false-data: J_min after refitting "
                         "against the amplitude of a sine added to the measured velocity (Fig. 9)")
    st.add_argument("trial", nargs="?", type=Path, help="trial CSV (default: the bundled default example)")
    st.add_argument("--example", help="a bundled example by name")
    st.add_argument("--model", default="three-mass-2d")
    st.add_argument("--set", action="append", metavar="NAME=VALUE", dest="set_")
    st.add_argument("--fit", type=_names, default=None, metavar="NAMES",
                    help="parameters fitted first (sensitivity: varied about the fit, with the mass) or "
                         "refitted per amplitude (false-data); default alpha,k1 (eta,k1 for two-mass-3d)")
    st.add_argument("--span", type=float, default=0.3, help="sensitivity: relative half-range (default 0.3)")
    st.add_argument("--points", type=int, default=13, help="sensitivity: values per parameter (default 13)")
    st.add_argument("--amplitudes", type=_range, default=None, metavar="LO:HI:STEP",
                    help="false-data: amplitudes in m/s (default -0.5:0.5:0.1)")
    st.add_argument("--out", type=Path, default=Path("out-study"), help="output folder (default ./out-study)")

    sub.add_parser("examples", help="list the bundled example trials")
    sub.add_parser("models", help="list the models with their parameters (unit, range, default and its source)")
    return p


def _add_grf_options(group, defaults: bool = True) -> None:
    """The pre-processing options of point-mass-grf; ``defaults=False``: None unless given (analyze)."""
    d = (lambda v: v) if defaults else (lambda v: None)
    group.add_argument("--span", type=float, default=d(0.3), metavar="SECONDS",
                       help="robust-LOESS window for COM, angles and stroke signals (default 0.3 s)")
    group.add_argument("--segments", default=d("de-leva"), choices=["de-leva", "zhu-a", "zhu-b"],
                       help="segment masses: de Leva 1996 fractions of body mass (default) or Zhu et al. Table 5")
    group.add_argument("--ds-min", type=float, default=d(1 / 15), metavar="SECONDS",
                       help="shortest double stance, T_DS,min (default 1/15 s)")
    group.add_argument("--ds-max", type=float, default=d(1 / 5), metavar="SECONDS",
                       help="longest double stance, T_DS,max (default 1/5 s)")


def _read_any(path, args, overrides=None):
    """Native trial, or a TRC keypoint file (Zhu et al. axes) with the mass from --set."""
    from .io.native import read_trial
    if Path(path).suffix.lower() == ".trc":
        from .io.trc import read_trc
        mass = (overrides or {}).get("mass")
        return read_trc(path, mass=mass, fill_gaps=args.fill_gaps)
    return read_trial(path, fill_gaps=args.fill_gaps)


def _names(value: str) -> list:
    names = [v.strip() for v in value.split(",") if v.strip()]
    if not names:
        raise argparse.ArgumentTypeError("give parameter names separated by commas, e.g. alpha,k1")
    return names


def _range(value: str):
    import numpy as np
    try:
        lo, hi, step = (float(v) for v in value.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError("expected LO:HI:STEP, e.g. -0.5:0.5:0.1") from None
    if step <= 0 or hi < lo:
        raise argparse.ArgumentTypeError("need LO <= HI and STEP > 0")
    return np.round(np.arange(lo, hi + step / 2, step), 10)


def _add_limits(parser) -> None:
    grp = parser.add_argument_group("physiology checks (Schwab et al. appendix 8.6; nothing is checked unless given)")
    grp.add_argument("--leg-length", type=float, metavar="M", help="maximal leg extension, m")
    grp.add_argument("--power-avg", type=float, metavar="W", help="aerobic power available per stroke, W")
    grp.add_argument("--f0", type=float, metavar="N", help="force-velocity relation: isometric leg force, N")
    grp.add_argument("--vmax", type=float, metavar="M/S", help="force-velocity relation: maximal extension velocity")


def _limits(args):
    from .physiology import Limits
    return Limits.from_options(leg_length=args.leg_length, power_avg_max=args.power_avg, f0=args.f0,
                               vmax=args.vmax)


def _cmd_examples(args) -> int:
    from .virtual.examples import DEFAULT_EXAMPLE, EXAMPLES
    for name, text in EXAMPLES.items():
        mark = " (default)" if name == DEFAULT_EXAMPLE else ""
        print(f"{name}{mark}\n    {text}")
    print("\nrun one with: skatesim analyze --example NAME --out DIR (the model its sidecar names, or --model)")
    return 0


def _trial_paths(args, default=None) -> list:
    from .virtual.examples import DEFAULT_EXAMPLE, example_path

    paths = list(getattr(args, "trials", None) or ([args.trial] if getattr(args, "trial", None) else []))
    examples = args.example if isinstance(args.example, list) else ([args.example] if args.example else [])
    paths += [example_path(name) for name in examples]
    if not paths:
        name = default or DEFAULT_EXAMPLE
        paths = [example_path(name)]
        print(f"no trial given: using the bundled example {name!r} ({paths[0]})")
    return paths


def _write_one(analysis, args) -> int:
    """Write one analysis into --out atomically and print its summary (every analyze path)."""
    from .analysis import format_summary, write_analysis
    written = write_analysis(analysis, args.out, report=not args.no_report)
    print(format_summary(analysis.summary))
    print(f"wrote {len(written)} files to {args.out}/: " + ", ".join(p.name for p in written[:3])
          + (" and figures" if len(written) > 3 else ""))
    return 0


def _model_options(args) -> dict:
    """The model options given on the command line (None = not given: the model's default applies)."""
    opts = {"switching": args.switching, "n_harmonics": args.n_harmonics, "substeps": args.substeps,
            "span": args.span, "segments": args.segments, "ds_min": args.ds_min, "ds_max": args.ds_max,
            "optimize": args.optimize, "workers": args.workers}
    opts = {k: v for k, v in opts.items() if v is not None}
    ga = {k: getattr(args, a) for k, a in (("nind", "population"), ("subpop", "subpopulations"),
                                           ("maxgen", "generations"), ("seed", "seed"))
          if getattr(args, a) is not None}
    if ga:
        from .grf.ga import GASettings
        opts["ga"] = GASettings(**ga)
    return opts


def _cmd_analyze(args) -> int:
    from .analysis import analyze, format_summary, write_comparison, write_table
    from .models import get_model
    from .parameters import parameter_info
    from .progress import progress

    if args.substeps is not None and args.substeps < 1:
        raise ParameterError(f"--substeps must be at least 1, got {args.substeps}")
    first = (args.model or "").split(",")[0].strip()
    paths = _trial_paths(args, default=getattr(get_model(first), "example", None) if first else None)
    overrides = _parse_set(args.set_)
    limits = _limits(args)
    # Read and check every trial first, so a bad file stops the run before any output.
    trials = [_read_any(p, args, overrides) for p in paths]
    if args.measured is not None:
        from .ski.inverse import with_measured_forces
        trials = [with_measured_forces(t, _read_measured(args.measured)) for t in trials]
    names = [t.name for t in trials]
    if len(set(names)) != len(names):
        raise SkatesimError(f"trial names repeat ({', '.join(names)}); give files with different names")
    model_arg = args.model or trials[0].metadata.get("model") or "three-mass-2d"
    models = [m.strip() for m in model_arg.split(",") if m.strip()]
    for m in models:
        get_model(m)  # unknown names fail before any work
    options = _model_options(args)
    common = dict(fit=args.fit, bootstrap=args.bootstrap)
    if any(v is not None for v in (args.leg_length, args.power_avg, args.f0, args.vmax)):
        options["limits"] = limits
    if len(models) > 1:
        if len(trials) > 1:
            raise SkatesimError("comparing models works on one trial at a time; give one trial with "
                                "--model A,B, or several trials with one model")
        analyses = []
        for m in progress(models, label="models"):
            # Parameters are per model; --set values apply where the model knows them.
            known = {k: v for k, v in overrides.items() if k in parameter_info(get_model(m).Params)}
            analyses.append(analyze(trials[0], model=m, overrides=known, **common, **options))
        unused = sorted(set(overrides) - {k for m in models for k in parameter_info(get_model(m).Params)})
        if unused:
            raise ParameterError(f"unknown parameter(s) {', '.join(unused)} for models {', '.join(models)}")
        write_comparison(analyses, args.out, report=not args.no_report)
        for a in analyses:
            print(format_summary(a.summary))
            print()
        print(f"wrote {args.out}/comparison.csv, one folder per model ({', '.join(models)})"
              + (" and report.html" if not args.no_report else ""))
        return 0
    if len(trials) == 1:
        analysis = analyze(trials[0], model=models[0], overrides=overrides, show_progress=True, **common, **options)
        return _write_one(analysis, args)
    analyses = [analyze(t, model=models[0], overrides=overrides, **common, **options)
                for t in progress(trials, label="trials")]
    write_table(analyses, args.out, report=not args.no_report)
    for a in analyses:
        print(format_summary(a.summary))
        print()
    print(f"wrote {args.out}/riders.csv, one folder per trial ({', '.join(names)})"
          + (" and report.html" if not args.no_report else ""))
    return 0


def _read_measured(path):
    import pandas as pd
    if not path.is_file():
        raise SkatesimError(f"{path}: measured-force file not found")
    try:
        return pd.read_csv(path)
    except (ValueError, pd.errors.ParserError) as exc:
        raise SkatesimError(f"{path}: not a readable CSV ({exc})") from None


def _cmd_models(args) -> int:
    from .models import MODELS
    from .parameters import parameter_info
    for name in MODELS:
        m = MODELS[name]
        print(f"{name}: {getattr(m, 'description', '')}")
        for pname, i in parameter_info(m.Params).items():
            default = "required" if i["default"] is None else f"{i['default']:g}"
            fit = f", fit {i['fit_bounds'][0]:g}..{i['fit_bounds'][1]:g}" if i["fit_bounds"] else ""
            print(f"  {pname:20s} {default:>9s} {i['unit']:10s} range {i['range'][0]:g}..{i['range'][1]:g}{fit}"
                  f"  [{i['source']}]")
    return 0


def _cmd_strokes(args) -> int:
    from .io.atomic import atomic_output_dir
    from .io.jsonsafe import dumps
    from .models import point_mass_grf as pm
    from .report.html import figure_png
    from .report.markerless_figures import fig_stroke_detection

    overrides = _parse_set(args.set_)
    paths = _trial_paths(args, default="speed-skating-markerless")
    trial = _read_any(paths[0], args, overrides)
    params, _ = pm.resolve_params(overrides, trial.metadata)
    inputs = pm.inputs_from(trial, params, span=args.span, segments=args.segments, ds_min=args.ds_min,
                            ds_max=args.ds_max)
    if inputs.source != "keypoints":
        raise SkatesimError(f"trial {trial.name!r} has no keypoints: strokes are detected from the knee angles "
                            "and blade fronts of the 33 keypoints (Zhu et al. Table 1)")
    ev = inputs.events
    print(f"strokes of {trial.name!r} ({trial.n_samples} samples, {trial.time[-1] - trial.time[0]:.2f} s):")
    for i, st in enumerate(ev.strokes, 1):
        flags = " ".join(f for f, on in (("(on before the trial)", st.truncated_on),
                                         ("(off after the trial)", st.truncated_off)) if on)
        print(f"  {i}: skate {st.side} on {st.t_on:.3f} s, off {st.t_off:.3f} s, {st.duration:.3f} s {flags}".rstrip())
    for a, b in ev.double_stance():
        print(f"  double stance {a:.3f}-{b:.3f} s ({b - a:.3f} s)")
    for w in ev.warnings:
        print(f"warning: {w}")
    fig = fig_stroke_detection(inputs.time, inputs.angles["knee_l_angle"], inputs.angles["knee_r_angle"],
                               inputs.extra["front_distance"], ev)
    with atomic_output_dir(args.out) as stage:
        (stage / "strokes.json").write_text(dumps({"trial": trial.name, **ev.to_dict()}))
        (stage / "fig_strokes.png").write_bytes(figure_png(fig))
    print(f"wrote {args.out}/strokes.json and fig_strokes.png")
    return 0


def _cmd_info(args) -> int:
    from .io.mocap import file_info, format_info
    print(format_info(file_info(args.file, mapping=args.mapping)))
    return 0


def _cmd_convert(args) -> int:
    from .io.mocap import convert
    for p in convert(args.file, args.out, mapping=args.mapping, frame=args.frame, fill_gaps=args.fill_gaps):
        print(f"wrote {p}")
    return 0


def _cmd_optimize(args) -> int:
    from .io.native import read_trial
    from .optimal import OptimalSettings, run_min_power, run_optimize, write_min_power, write_optimize
    from .report.optimal import format_min_power, format_optimize

    if (args.power_avg is None) == (args.target_speed is None):
        raise ParameterError("give either --power-avg W (fastest technique at that power) or --target-speed M/S "
                             "(least power for that speed)")
    if args.power_avg is not None and not args.power_avg > 0:
        raise ParameterError(f"--power-avg must be a positive number of watts, got {args.power_avg:g}")
    if args.target_speed is not None and args.sweep:
        raise ParameterError("--sweep belongs to --power-avg, not to --target-speed")
    if not 0 <= args.near_optimal < 0.5:
        raise ParameterError(f"--near-optimal is a speed fraction between 0 and 0.5, got {args.near_optimal:g}")
    limits = {k.replace("-", "_"): v for k, v in _parse_set(args.limit).items()}
    from .models import get_model
    path = _trial_paths(args, default=get_model(args.model).example)[0]
    trial = read_trial(path, fill_gaps=args.fill_gaps)
    settings = OptimalSettings(near_optimal=args.near_optimal)
    if args.target_speed is not None:
        result = run_min_power(trial, target_speed=args.target_speed, model=args.model, settings=settings,
                               overrides=_parse_set(args.set_), height=args.height, limits=limits)
        written = write_min_power(result, args.out)
        print(format_min_power(result))
        print(f"wrote {', '.join(p.name for p in written)} to {args.out}/")
        return 0
    result = run_optimize(trial, model=args.model, power_avg=args.power_avg, sweep=args.sweep,
                          overrides=_parse_set(args.set_), height=args.height, limits=limits, settings=settings,
                          show_progress=True)
    written = write_optimize(result, args.out)
    print(format_optimize(result))
    print(f"wrote {len(written)} files to {args.out}/: results.csv, summary.json, figures and report.html")
    return 0


def _cmd_glide(args) -> int:
    from .identify.glide import analyze_glide, write_glide
    from .report.glide import format_glide
    from .io.native import read_trial

    paths = _trial_paths(args, default="glide")
    trial = read_trial(paths[0])
    overrides = _parse_set(args.set_)
    unknown = sorted(set(overrides) - {"mass", "g"})
    if unknown:
        raise ParameterError(f"glide: unknown parameter(s) {', '.join(unknown)}; known: mass, g")
    result = analyze_glide(trial, mass=overrides.get("mass"), beta=args.beta, g=overrides.get("g", 9.81))
    write_glide(result, args.out)
    print(format_glide(result))
    print(f"wrote glide.csv, summary.json, fig_glide.png and report.html to {args.out}/")
    return 0


def _cmd_study(args) -> int:
    from .analysis import write_study
    from .identify.fit import fit_parameters
    from .identify.studies import false_data, sensitivity
    from .io.native import read_trial
    from .models import get_model

    paths = _trial_paths(args)
    trial = read_trial(paths[0])
    mod = get_model(args.model)
    params, info = mod.resolve_params(_parse_set(args.set_), trial.metadata)
    if args.fit is None:
        args.fit = [params.mass_coefficient_name, "k1"]
    inputs = mod.inputs_from(trial)
    fit = fit_parameters(mod, inputs, params, args.fit)
    print(f"fitted {', '.join(f'{k} = {v:.4g}' for k, v in fit.fitted.items())} (J_min {fit.objective:.4g}, "
          f"{fit.n_simulations} simulations, {fit.wall_time:.1f} s)")
    if args.kind == "sensitivity":
        names = list(dict.fromkeys([*args.fit, "mass"]))
        df = sensitivity(mod, inputs, fit.params, names, span=args.span, points=args.points)
        best = df.loc[df.groupby("parameter")["J_min"].idxmin()]
        for _, row in best.iterrows():
            print(f"  J_min is smallest at {row['parameter']} = {row['value']:.4g} "
                  f"({row['relative']:.2f} x the fitted value)")
    else:
        df = false_data(mod, inputs, fit.params, amplitudes=args.amplitudes, fit_names=args.fit)
        for d, sel in df.groupby("direction"):
            a = float(sel.loc[sel["J_min"].idxmin(), "A"]) + 0.0
            print(f"  velocity {d}: J_min is smallest at A = {a:+.3g} m/s")
    write_study(args.kind, df, args.out, trial=trial.name, fit=fit.to_dict(), parameters=info)
    print(f"wrote {args.kind}.csv, fig_{args.kind.replace('-', '_')}.png, summary.json and report.html "
          f"to {args.out}/")
    return 0


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "examples":
            return _cmd_examples(args)
        if args.command == "models":
            return _cmd_models(args)
        if args.command == "glide":
            return _cmd_glide(args)
        if args.command == "study":
            return _cmd_study(args)
        if args.command == "strokes":
            return _cmd_strokes(args)
        if args.command == "info":
            return _cmd_info(args)
        if args.command == "optimize":
            return _cmd_optimize(args)
        if args.command == "convert":
            return _cmd_convert(args)
        return _cmd_analyze(args)
    except SkatesimError as exc:
        print(f"skatesim: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
