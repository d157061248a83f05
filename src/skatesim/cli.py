"""The ``skatesim`` command.

``skatesim analyze [TRIAL ...]``   analyse trials (default: the bundled example), optionally --fit
``skatesim glide [TRIAL]``         k1 and mu from a glide (Schwab et al. appendix 8.5)
``skatesim study KIND [TRIAL]``    sensitivity (Fig. 8) or false-data (Fig. 9) study
``skatesim strokes TRIAL``         foot-on / foot-off events of a keypoint trial (Zhu et al., Fig. 14)
``skatesim info FILE``             summary of a C3D, TRC, OpenSim .mot or native trial file
``skatesim optimize [TRIAL]``      the technique of maximal steady speed (three-mass-2d, CasADi/IPOPT)
``skatesim convert FILE --out X``  a C3D or TRC file in the native trial format
``skatesim examples``              list the bundled example trials
``skatesim export DIR``            a results folder as OpenSim .mot/.xml, TRC and C3D files
"""

from __future__ import annotations

import argparse
import sys
import warnings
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
                   help="trial file(s): native CSV (+ JSON sidecar), or a TRC/C3D marker file (point-mass-grf "
                        "keypoints; see --preset, --mapping, --frame)")
    a.add_argument("--mapping", type=Path, help="TRC/C3D: marker-to-landmark mapping file (.json or two-column .csv)")
    a.add_argument("--frame", help="TRC/C3D: axes of the file (default: Zhu et al.'s axes for TRC, the file's for "
                                   "C3D); see 'skatesim convert --help'")
    a.add_argument("--preset", metavar="NAME|auto",
                   help="TRC/C3D: keypoint format (HALPE_26, BODY_25, BLAZEPOSE, ... or auto), see convert")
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
    a.add_argument("--refine-switches", choices=("kink", "none"), default=None, dest="refine_switches",
                   help="speed skating: refine each switch instant to the kink of the measured positions, to a "
                        "fraction of a sample (kink, default), or keep the rule's sample-level instant (none)")
    a.add_argument("--n-harmonics", type=_harmonics, default=None, dest="n_harmonics",
                   help="harmonics of the input fits: speed skating eq. 16, a number (paper: 5) or auto (default); "
                        "ski models, the free-w Fourier fits (default 3)")
    a.add_argument("--substeps", type=int, default=None, help="RK4 steps per sample interval (default 1)")
    a.add_argument("--fill-gaps", type=float, metavar="SECONDS",
                   help="fill interior gaps (empty cells, invalid marker frames) up to this long by linear "
                        "interpolation between the valid samples either side; longer gaps stay gaps (default: "
                        "nothing is filled, and a signal the model reads that has gaps is refused)")
    a.add_argument("--window", metavar="auto|T0:T1",
                   help="analyse part of the trial: T0:T1 in seconds, or auto = the longest stretch where every "
                        "signal the model reads is valid (reported in the summary)")
    a.add_argument("--no-report", action="store_true", help="skip figures and report.html")
    a.add_argument("--fit", type=_names, metavar="NAMES",
                   help="estimate these parameters by minimising J_min, e.g. --fit alpha,k1 (fit bounds from the "
                        "parameter definitions: alpha 0..1, k1 0.1..0.3 as in Schwab et al. appendix 8.3)")
    a.add_argument("--bootstrap", type=int, default=4, metavar="N",
                   help="noise-bootstrap replicates for the fit's uncertainty (default 4; 0 = curvature "
                        "and stroke jackknife only)")
    a.add_argument("--export", metavar="FORMATS",
                   help="also export the results for a lab: any of mot (skate_forces.mot + external_loads.xml, OpenSim), trc (paths.trc), c3d (trial.c3d), comma-separated (see 'skatesim export')")
    _add_limits(a)

    ski = a.add_argument_group("ski-leg-inverse / ski-leg-forward (Bruzzo et al.)")
    ski.add_argument("--measured", type=Path, metavar="CSV",
                     help="ski-leg-inverse only: measured binding forces to compare (CSV, ';' or tab; a time "
                          "column in s or ms and any of force_resultant, force_propulsive, force_lateral, "
                          "force_vertical in N or kN, units detected and stated; aligned in time to the model's "
                          "resultant, the offset reported)")
    ski.add_argument("--knee", choices=("ball", "hinge"), default=None,
                     help="ski-leg-inverse: ball (default where the trial gives the thigh's own angles: the thigh "
                          "follows them) or hinge (revolute knee: the thigh takes the shank's roll and heading)")
    ski.add_argument("--precision-band", type=int, default=None, metavar="N",
                     help="ski-leg-inverse, paper case: N draws of the tables' coefficients within their printed "
                          "precision, shown as a band on the force curve and every feature (about 1 s each)")
    ski.add_argument("--sensitivity", action="store_true", default=None,
                     help="ski-leg-forward: also show how the travel velocity depends on the inputs the paper "
                          "did not print (push scale, mu, leg-roll range; about 7 short runs)")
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
    _add_file_options(i)
    i.add_argument("--frame", help="axes of the file (as for convert): file, project, opensim (y up), paper, or "
                                   "e.g. 'x=+y,y=-x,z=+z'; default: the file's axes, not converted")
    c = sub.add_parser("convert", help="convert a C3D or TRC file to the native trial format",
                       description="Write NAME.csv + NAME.json (points in metres as LABEL_x/_y/_z, labels in "
                                   "snake_case or from --mapping) and NAME.analog.csv (analog channels at their "
                                   "own rate), atomically.")
    c.add_argument("file", type=Path)
    c.add_argument("--out", type=Path, required=True, help="NAME.csv")
    c.add_argument("--mapping", type=Path, help="marker-to-landmark mapping file (.json or two-column .csv)")
    c.add_argument("--frame", help="axes of the file to convert to the project frame: file (default for C3D, "
                                   "no rotation), project, opensim (y up), paper (Zhu et al.), e.g. 'x=+y,y=-x,z=+z', "
                                   "or auto (forward from the motion; y up for TRC, z up for C3D), auto-y-up, auto-z-up")
    _add_file_options(c)
    c.add_argument("--fill-gaps", type=float, metavar="SECONDS",
                   help="fill interior gaps up to this long (linear); longer gaps stay empty (NaN)")
    c.add_argument("--forces", type=Path, metavar="FILE",
                   help="join the force signals of FILE (C3D force plates, OpenSim GRF .mot/.sto, CSV of "
                        "plate channels) onto the points' time base")
    c.add_argument("--align", metavar="xcorr|event:LABEL|offset:S",
                   help="how the clocks of --forces and FILE are aligned: xcorr (default; m(a_z+g) of --com "
                        "against the vertical force), event:LABEL, or offset:SECONDS (forces + offset = points)")
    c.add_argument("--mass", type=float, metavar="KG", help="athlete mass for --align xcorr")
    c.add_argument("--com", metavar="POINT", help="point whose height stands for the COM for --align xcorr")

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

    e = sub.add_parser("export", help="export a results folder as OpenSim .mot/.xml, TRC and C3D files",
                       description="Read results.csv + summary.json of a results folder (skatesim analyze --out) "
                                   "and write skate_forces.mot + external_loads.xml (mot: the skate or ski forces "
                                   "in OpenSim's axes, x forward, y up, z right), paths.trc (trc: the point paths, "
                                   "mm, OpenSim axes) and trial.c3d (c3d: points in mm and forces as analog "
                                   "channels, project axes), atomically; docs/export.md.")
    e.add_argument("results", type=Path, help="results folder (with results.csv and summary.json)")
    e.add_argument("--format", default="mot,trc,c3d", metavar="FORMATS",
                   help="comma-separated: mot, trc, c3d (default: all three)")
    e.add_argument("--out", type=Path, default=None, help="output folder (default: the results folder)")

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


def _add_file_options(parser) -> None:
    parser.add_argument("--preset", metavar="NAME|auto",
                        help="keypoint format of a markerless TRC/C3D: HALPE_26, BODY_25, COCO_17, BLAZEPOSE, "
                             "BLAZEPOSE_POSE2SIM, or auto (detected from the names); maps them onto the landmarks "
                             "of point-mass-grf, blade points from heel and toes (docs/markerless_presets.md)")
    parser.add_argument("--units", choices=("mm", "cm", "m"),
                        help="C3D: the length unit of the points when POINT:UNITS is missing or wrong")


def _read_any(path, args, overrides=None, *, fill=True):
    """Native trial, or a TRC keypoint file (Zhu et al. axes) with the mass from --set.

    Gaps are kept (NaN); with ``fill`` they are filled up to --fill-gaps here, otherwise the
    caller fills them (``analyze`` does, and reports what it filled).
    """
    from .io.native import read_trial
    suffix = Path(path).suffix.lower()
    mass = (overrides or {}).get("mass")
    custom = any(getattr(args, k, None) for k in ("preset", "mapping", "frame"))
    if suffix == ".c3d" or (suffix == ".trc" and custom):
        from .io.mocap import read_any
        frame = getattr(args, "frame", None) or ("paper" if suffix == ".trc" else None)
        trial = read_any(path, mapping=getattr(args, "mapping", None), frame=frame,
                         preset=getattr(args, "preset", None)).points
        if mass is not None:
            trial = trial.with_metadata(mass=float(mass))
    elif suffix == ".trc":
        from .io.trc import read_trc
        trial = read_trc(path, mass=mass)
    else:
        trial = read_trial(path)
    gap = getattr(args, "fill_gaps", None)
    return trial.fill_gaps(gap) if fill and gap is not None else trial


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
            "optimize": args.optimize, "workers": args.workers, "sensitivity": args.sensitivity,
            "refine_switches": args.refine_switches,
            "knee": args.knee, "precision_band": args.precision_band}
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
    trials = [_read_any(p, args, overrides, fill=False) for p in paths]
    if args.measured is not None:
        from .ski.measured import check_model, with_measured_forces
        check_model([m.strip() for m in (args.model or trials[0].metadata.get("model") or "three-mass-2d")
                     .split(",") if m.strip()])
        table = _read_measured(args.measured)   # read once, checked against every trial
        trials = [with_measured_forces(t, table, where=f"measured-force file {args.measured}") for t in trials]
    names = [t.name for t in trials]
    if len(set(names)) != len(names):
        raise SkatesimError(f"trial names repeat ({', '.join(names)}); give files with different names")
    model_arg = args.model or trials[0].metadata.get("model") or "three-mass-2d"
    models = [m.strip() for m in model_arg.split(",") if m.strip()]
    for m in models:
        get_model(m)  # unknown names fail before any work
    options = _model_options(args)
    from .analysis import parse_window
    common = dict(fit=args.fit, bootstrap=args.bootstrap, fill_gaps=args.fill_gaps, window=parse_window(args.window))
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
    """The --measured table (any encoding, delimiter, decimal comma: skatesim.ski.measured.read_measured)."""
    from .ski.measured import read_measured
    return read_measured(path)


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
    print(format_info(file_info(args.file, mapping=args.mapping, frame=args.frame, preset=args.preset,
                                units=args.units)))
    return 0


def _cmd_convert(args) -> int:
    import json

    from .gaps import describe_filled, format_gap_table
    from .io.mocap import convert
    written = convert(args.file, args.out, mapping=args.mapping, frame=args.frame, fill_gaps=args.fill_gaps,
                      forces=args.forces, align=args.align, mass=args.mass, com=args.com, preset=args.preset,
                      units=args.units)
    for p in written:
        print(f"wrote {p}")
    # Say on the console what the sidecar records: what was renamed, filled, or is still missing.
    side = json.loads(written[1].read_text(encoding="utf-8"))
    if side.get("alignment"):
        from .signals.align import format_join_report
        print(format_join_report(side["alignment"]))
    for r in side.get("renamed_labels", []):
        at = f"marker {r['index']} " if r.get("index") is not None else ""
        print(f"renamed: {at}{r['label']!r} -> {r['name']!r} (duplicate label)")
    if side.get("gap_filling"):
        print(describe_filled(side["gap_filling"], side.get("gap_fill_limit_s")))
    gaps = side.get("gaps", [])
    if gaps:
        print(f"kept {len(gaps)} gap(s) as empty cells (NaN); a model refuses a signal it needs only where "
              "it is missing (analyze --window auto runs on the longest valid stretch):")
        print("\n".join("  " + line for line in format_gap_table(gaps, limit=15).splitlines()))
    for w in side.get("warnings", []):
        print(f"warning: {w}")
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


def _cmd_export(args) -> int:
    from .io.export import export_results
    written = export_results(args.results, args.format, out=args.out)
    print(f"wrote {', '.join(p.name for p in written)} to {written[0].parent}/")
    return 0


def _export_folders(out: Path) -> list:
    """The results folders an analyze run wrote into ``out`` (itself, or one per model/trial)."""
    if (out / "results.csv").is_file():
        return [out]
    return sorted(d for d in out.iterdir() if d.is_dir() and (d / "results.csv").is_file())


def _cmd_analyze_and_export(args) -> int:
    """``analyze``, then ``--export`` into every results folder it wrote (formats checked before any work)."""
    formats = None
    if args.export is not None:
        from .io.export import parse_formats
        formats = parse_formats(args.export)
    code = _cmd_analyze(args)
    if formats is None or code != 0:
        return code
    from .io.export import export_results
    for folder in _export_folders(args.out):
        written = export_results(folder, formats)
        print(f"exported {', '.join(p.name for p in written)} to {folder}/")
    return 0


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """A skatesim warning on the console is its message, not the source line that emitted it."""
    from .errors import SkatesimWarning
    if issubclass(category, SkatesimWarning):
        print(f"skatesim: warning: {message}", file=sys.stderr)
    else:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


def _input_paths(args) -> list:
    """Every file a command reads (trials, sidecars by extension, mapping, --measured, --forces, examples)."""
    paths = []
    for key, value in vars(args).items():
        if key == "out":
            continue
        for v in value if isinstance(value, list) else [value]:
            if isinstance(v, Path):
                paths.append(v)
    names = getattr(args, "example", None)
    if names:
        from .virtual.examples import example_path
        for name in names if isinstance(names, list) else [names]:
            try:
                paths.append(example_path(name))
            except SkatesimError:
                pass  # the command itself reports the unknown name
    return paths


def main(argv=None) -> int:
    from .io.atomic import protect_inputs

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with protect_inputs(_input_paths(args)), warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return _dispatch(args)
    except SkatesimError as exc:
        print(f"skatesim: error: {exc}", file=sys.stderr)
        return 2


def _dispatch(args) -> int:
    commands = {"examples": _cmd_examples, "models": _cmd_models, "glide": _cmd_glide, "study": _cmd_study,
                "strokes": _cmd_strokes, "info": _cmd_info, "optimize": _cmd_optimize, "convert": _cmd_convert,
                "export": _cmd_export}
    return commands.get(args.command, _cmd_analyze_and_export)(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
