"""The point-mass-grf model (Zhu et al.) end to end on virtual markerless trials with known forces."""

import json

import numpy as np
import pytest

from skatesim.analysis import analyze
from skatesim.errors import MissingSignalError, ParameterError
from skatesim.grf import curves, kinetics
from skatesim.grf.blade import FORCE_COLUMNS
from skatesim.grf.drag import QuadraticDrag
from skatesim.grf.ga import GASettings
from skatesim.io.native import read_trial
from skatesim.models import point_mass_grf as pm
from skatesim.models.base import check_model
from skatesim.trial import Trial
from skatesim.virtual.examples import example_path
from skatesim.virtual.markerless import make_markerless_trial

SMALL_GA = GASettings(nind=80, subpop=4, maxgen=40, seed=3)
TINY_GA = GASettings(nind=40, subpop=4, maxgen=3, seed=1)
MODEL = "point-mass-grf"


@pytest.fixture(scope="module")
def clean():
    return make_markerless_trial(noise=0.0, seed=11, name="clean")


@pytest.fixture(scope="module")
def noisy():
    return make_markerless_trial(noise=0.005, seed=12, name="noisy")


def _com_trial(trial, truth):
    """COM-level trial from the truth: COM, blade angles, contact flags and the true forces."""
    sig = {f"com_{a}": truth.com[:, i] for i, a in enumerate("xyz")}
    for c in ("skate_l_steer", "skate_l_lean", "skate_r_steer", "skate_r_lean",
              "skate_l_contact", "skate_r_contact", *FORCE_COLUMNS):
        sig[c] = np.asarray(trial[c], float) if c in trial else None
    missing = [k for k, v in sig.items() if v is None]
    if missing:  # the truth object carries what the trial does not
        for k in missing:
            sig[k] = np.asarray(getattr(truth, "angles")[k], float)
    return Trial(trial.time, sig, metadata={"mass": trial.metadata["mass"]}, name="com-level")


def test_true_forces_integrate_back_to_the_true_com(clean):
    """Round trip: the truth's forces, integrated by the model's eq. 16, give the truth's COM."""
    trial, truth = clean
    params = pm.PointMassParams(mass=trial.metadata["mass"])
    inputs = pm.inputs_from(trial, params)
    from skatesim.grf.blade import blade_matrix
    A = blade_matrix(*(truth.angles[c] for c in ("skate_l_steer", "skate_l_lean", "skate_r_steer",
                                                  "skate_r_lean")), params.mu)
    a = kinetics.ice_acceleration(A, truth.forces, params.mass, params.g)
    p, v, _ = kinetics.integrate(truth.time, a, truth.com[0], truth.vel[0], params.mass, QuadraticDrag(params.k))
    assert np.max(np.abs(p - truth.com)) < 5e-3
    assert np.max(np.abs(v - truth.vel)) < 2e-2
    # The keypoint pipeline recovers the COM of the segment model (noise-free: only LOESS bias).
    assert np.max(np.abs(inputs.com - truth.com)) < 5e-3


def test_stroke_events_match_the_true_contact_times(clean, noisy):
    for trial, truth in (clean, noisy):
        params = pm.PointMassParams(mass=trial.metadata["mass"])
        inputs = pm.inputs_from(trial, params)
        dt = 1.0 / trial.metadata["sample_rate"]
        det = [(s.side, s.t_on, s.t_off) for s in inputs.strokes]
        true = [(s.side, s.t_on, s.t_off) for s in truth.strokes]
        assert [d[0] for d in det] == [s[0] for s in true]
        for (side, on, off), (_, ton, toff) in zip(det, true):
            if ton > trial.time[0]:
                assert abs(on - ton) <= 3 * dt, (side, on, ton)
            if toff < trial.time[-1]:
                assert abs(off - toff) <= 3 * dt, (side, off, toff)


def test_exact_solver_matches_lsq_linear_on_the_model(noisy):
    trial, _ = noisy
    params = pm.PointMassParams(mass=trial.metadata["mass"])
    inputs = pm.inputs_from(trial, params)
    rng = np.random.default_rng(0)
    S = len(inputs.strokes)
    X = (curves.LOWER + (curves.UPPER - curves.LOWER) * rng.random((2, S, 10))).reshape(2, -1)
    _, fast = pm.fitness_function(inputs, params)
    _, ref = pm.fitness_function(inputs, params, solver="lsq_linear")
    np.testing.assert_allclose(fast(X), ref(X), atol=1e-3)


def test_optimisation_reduces_the_error_and_recovers_forces(noisy):
    trial, truth = noisy
    a = analyze(trial, model=MODEL, optimize=True, ga=SMALL_GA)
    s = a.summary
    uo, o = s["approaches"]["unoptimized"], s["approaches"]["optimized"]
    assert o["J"] < uo["J"] and s["error_reduction_percent"] > 80
    assert o["J"] < 5.0  # percent, with this small GA (the paper settings reach ~1-2 %)
    fe = o["force_error_vs_measured"]
    assert fe["all"]["rmse_pct_bw"] < 10.0
    assert fe["all"]["rmse_pct_bw"] < uo["force_error_vs_measured"]["all"]["rmse_pct_bw"]
    # Table 3 layout: per stroke a normal and a lateral row, all inside Table 4.
    rows = s["optimized_parameters"]
    assert len(rows) == 2 * len(s["strokes"])
    for r in rows:
        lim = curves.TABLE4[r["force"]]
        assert lim["t1"][0] <= r["t1_pct_T"] / 100 <= lim["t1"][1]
        assert lim["F2"][0] <= r["F2_pct_BW"] / 100 <= lim["F2"][1]
        assert lim["scale"][0] <= r["scale"] <= lim["scale"][1]


def test_newton_second_law_on_the_outputs(noisy):
    """m a of the simulated COM equals the ice forces reported + drag + gravity."""
    trial, _ = noisy
    a = analyze(trial, model=MODEL, optimize=False)
    r = a.results
    m = trial.metadata["mass"]
    t = r["time"].to_numpy()
    p = r[["com_sim_x", "com_sim_y", "com_sim_z"]].to_numpy()
    acc = np.gradient(np.gradient(p, t, axis=0), t, axis=0)
    force = sum(r[[f"skate_{s}_force_{c}" for c in "xyz"]].to_numpy() for s in "lr")
    v = r[["com_sim_vx", "com_sim_vy", "com_sim_vz"]].to_numpy()
    force = force + QuadraticDrag(a.summary["parameters"]["k"]["value"])(v)
    force[:, 2] -= m * 9.81
    inner = slice(3, -3)
    assert np.max(np.abs(m * acc[inner] - force[inner])) < 0.05 * m * 9.81


def test_same_seed_same_result_and_seed_matters(noisy):
    trial, _ = noisy
    tiny = GASettings(nind=40, subpop=4, maxgen=8, seed=5)
    a1 = analyze(trial, model=MODEL, optimize=True, ga=tiny)
    a2 = analyze(trial, model=MODEL, optimize=True, ga=tiny)
    np.testing.assert_array_equal(a1.results["skate_l_normal"], a2.results["skate_l_normal"])
    assert a1.summary["diagnostics"]["genetic_algorithm"]["seed"] == 5
    a3 = analyze(trial, model=MODEL, optimize=True, ga=GASettings(nind=40, subpop=4, maxgen=8, seed=6))
    assert not np.array_equal(a1.results["skate_l_normal"], a3.results["skate_l_normal"])


def test_com_level_input_without_keypoints(clean):
    trial, truth = clean
    com_trial = _com_trial(trial, truth)
    a = analyze(com_trial, model=MODEL, optimize=True, ga=SMALL_GA)
    assert a.summary["input"] == "com"
    assert a.summary["approaches"]["optimized"]["J"] < a.summary["approaches"]["unoptimized"]["J"]
    # the strokes are the contact runs: the table's contact flags are the trial's
    for s in "lr":
        np.testing.assert_array_equal(a.results[f"skate_{s}_contact"], com_trial[f"skate_{s}_contact"])
    units = a.results.attrs["units"]
    assert set(units) == set(a.results.columns) and units["skate_l_normal"] == "N"
    # the true forces of the COM-level trial are compared with, row by row
    assert {"com_x", "com_vz", *FORCE_COLUMNS} <= set(a.metrics.index)
    assert a.metrics.loc["skate_r_lateral", "unit"] == "N"
    fe = a.summary["approaches"]["optimized"]["force_error_vs_measured"]
    assert a.metrics.loc["skate_r_lateral", "RMSE"] == pytest.approx(fe["skate_r_lateral"]["rmse_N"], rel=1e-12)
    # the same trial without forces: nothing to compare the forces with, only the COM rows
    no_forces = Trial(com_trial.time, {c: com_trial[c] for c in com_trial.columns if c not in FORCE_COLUMNS},
                      metadata={"mass": 80.0}, name="com-level, no forces")
    b = analyze(no_forces, model=MODEL)
    assert list(b.metrics.index) == ["com_x", "com_y", "com_z", "com_vx", "com_vy", "com_vz"]
    assert "force_error_vs_measured" not in b.summary["approaches"]["unoptimized"]
    assert b.summary["metrics"]["objective"] == pytest.approx(
        b.summary["approaches"]["unoptimized"]["fitness_eq18"], rel=1e-12)


def test_missing_signals_are_named(clean):
    trial, _ = clean
    bad = Trial(trial.time, {"com_x": trial.time * 10.0}, metadata={"mass": 80.0}, name="bad")
    with pytest.raises(MissingSignalError, match="com_y.*skate_l_steer"):
        pm.inputs_from(bad, pm.PointMassParams(mass=80.0))


def test_summary_is_strict_json(noisy):
    trial, _ = noisy
    a = analyze(trial, model=MODEL, optimize=True, ga=TINY_GA)
    from skatesim.io.jsonsafe import dumps
    d = json.loads(dumps(a.summary))
    for k in ("unoptimized", "optimized"):
        assert set(d["approaches"][k]) >= {"R", "E", "J"}
    assert list(a.results.columns[:13]) == [
        "time", "com_x", "com_y", "com_z", "com_sim_x", "com_sim_y", "com_sim_z", "com_sim_vx", "com_sim_vy",
        "com_sim_vz", "skate_l_normal", "skate_l_lateral", "skate_r_normal"]


# ------------------------------------------------------------------ command line
def test_cli_analyze_and_strokes(tmp_path, capsys):
    from skatesim.cli import main
    out = tmp_path / "grf"
    rc = main(["analyze", "--model", "point-mass-grf", "--example", "speed-skating-markerless", "--optimize",
               "--generations", "3", "--population", "40", "--subpopulations", "4", "--workers", "1",
               "--out", str(out)])
    assert rc == 0
    for f in ("results.csv", "summary.json", "report.html", "fig_strokes.png", "fig_forces_optimized.png",
              "fig_com_approaches.png", "fig_com.png", "fig_pose.png", "fig_forces_unoptimized.png"):
        assert (out / f).exists(), f
    s = json.loads((out / "summary.json").read_text())
    assert {"unoptimized", "optimized"} <= set(s["approaches"]) and "error_reduction_percent" in s
    assert "J = " in capsys.readouterr().out
    rc = main(["strokes", "--example", "speed-skating-markerless", "--out", str(tmp_path / "st")])
    assert rc == 0
    ev = json.loads((tmp_path / "st" / "strokes.json").read_text())
    assert len(ev["strokes"]) == len(s["strokes"])


def test_cli_refuses_a_trial_without_keypoints(tmp_path, capsys):
    from skatesim.cli import main
    rc = main(["analyze", "--model", "point-mass-grf", "--example", "speed-skating-straight",
               "--out", str(tmp_path / "x")])
    assert rc == 2
    err = capsys.readouterr().err
    assert "33 keypoints" in err and "com_x" in err
    assert not (tmp_path / "x").exists()  # no partial output


def test_trc_in_the_papers_axes_gives_the_same_strokes(tmp_path):
    """Frame conversion at the boundary: keypoints written in the axes of Zhu et al. (mm) read back equal."""
    from skatesim.io.trc import read_trc
    from skatesim.kinematics.keypoints import KEYPOINTS, keypoint_array, project_to_paper
    trial, _ = make_markerless_trial(noise=0.002, seed=4, name="trc")
    pts = project_to_paper(keypoint_array(trial)) * 1000.0  # (N, 33, 3), mm, paper axes
    n = trial.n_samples
    lines = ["PathFileType\t4\t(X/Y/Z)\tvirtual.trc",
             "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
             f"150\t150\t{n}\t33\tmm\t150\t1\t{n}",
             "Frame#\tTime\t" + "\t\t\t".join(KEYPOINTS),
             "\t\t" + "\t".join(f"X{i + 1}\tY{i + 1}\tZ{i + 1}" for i in range(33)), ""]
    for k in range(n):
        lines.append(f"{k + 1}\t{trial.time[k]:.10f}\t" + "\t".join(f"{v:.6f}" for v in pts[k].ravel()))
    path = tmp_path / "virtual.trc"
    path.write_text("\n".join(lines) + "\n")
    back = read_trc(path, frame="paper", mass=80.0)
    np.testing.assert_allclose(keypoint_array(back), keypoint_array(trial), atol=1e-6)
    params = pm.PointMassParams(mass=80.0)
    a, b = pm.inputs_from(trial, params), pm.inputs_from(back, params)
    assert [(s.side, round(s.t_on, 4), round(s.t_off, 4)) for s in a.strokes] == \
        [(s.side, round(s.t_on, 4), round(s.t_off, 4)) for s in b.strokes]


def test_air_drag_law_is_pluggable(noisy):
    """A user's drag law replaces the default: with twice the drag the glide slows more."""
    trial, _ = noisy

    class Doubled(QuadraticDrag):
        def describe(self):
            return "doubled"

    base = analyze(trial, model=MODEL)
    more = analyze(trial, model=MODEL, drag=Doubled(0.32))
    assert more.summary["drag_law"] == "doubled"
    assert more.results["com_sim_vx"].iloc[-1] < base.results["com_sim_vx"].iloc[-1]
    # the air takes twice the work at (nearly) the same speed
    assert more.result.energy["work_air"] < 1.8 * base.result.energy["work_air"] < 0


def test_ga_fitness_is_the_reported_eq18(noisy):
    """The GA's vectorised fitness and the summary's E(x)+E(y)+E(z) are one quantity."""
    trial, _ = noisy
    params = pm.PointMassParams(mass=trial.metadata["mass"])
    inputs = pm.inputs_from(trial, params)
    fitness, forces = pm.fitness_function(inputs, params)
    X = np.tile(curves.DEFAULT, len(inputs.strokes))[None]
    F = forces(X)[0]
    a_ice = kinetics.ice_acceleration(inputs.A, F, params.mass, params.g)
    p, v, _ = kinetics.integrate(inputs.time, a_ice, inputs.com[0], inputs.vel[0], params.mass,
                                 QuadraticDrag(params.k))
    assert fitness(X)[0] == pytest.approx(pm.error_measures(inputs, p, v)["fitness"], rel=1e-10)


# ------------------------------------------------------------------ the model object
@pytest.fixture(scope="module")
def example():
    return read_trial(example_path("speed-skating-markerless"))


def test_model_object_follows_the_contract():
    from skatesim.models import get_model
    model = get_model(MODEL)
    assert model is pm.MODEL and check_model(model) == []
    assert model.references == ("zhu",) and model.report == "markerless"
    assert pm.PARAMETER_INFO["k"]["unit"] == "N s^2/m^2" and pm.PARAMETER_INFO["mass"]["default"] is None
    assert all("seed" not in i["source"] for i in pm.PARAMETER_INFO.values())


@pytest.mark.parametrize("optimize", [False, True])
def test_analyze_equals_the_model_steps_by_hand(example, optimize):
    """skatesim.analyze is resolve -> inputs_from -> initial_state -> simulate -> compare, nothing more."""
    ga_settings = GASettings(nind=40, subpop=4, maxgen=4, seed=2)
    opts = {"optimize": True, "ga": ga_settings} if optimize else {}
    a = analyze(example, model=MODEL, **opts)
    m = pm.MODEL
    params, _ = m.resolve_params(None, example.metadata)
    inputs = m.initial_state(m.inputs_from(example, params=params), params)
    result = m.simulate(inputs, params, **opts)
    comparison = m.compare(result, inputs)
    assert a.comparison.objective == comparison.objective
    assert a.comparison.objective_name == "fitness (Zhu et al. eq. 18)"
    final = "optimized" if optimize else "unoptimized"
    assert a.summary["metrics"]["objective"] == pytest.approx(a.summary["approaches"][final]["fitness_eq18"],
                                                              rel=1e-12)
    np.testing.assert_array_equal(a.results[list(FORCE_COLUMNS)].to_numpy(), result.approach.forces)
    np.testing.assert_array_equal(a.results[list(FORCE_COLUMNS)].to_numpy(), result.table[list(FORCE_COLUMNS)])
    assert repr(result) == "<GrfResult: 380 samples, 0.000-2.527 s, ok>"
    # the eq. 18 fitness is that of the GA's objective function at the final curve variables
    fitness, _ = pm.fitness_function(inputs, params)
    if optimize:
        assert a.comparison.objective == pytest.approx(fitness(result.approach.params.reshape(1, -1))[0], rel=1e-10)
        assert a.summary["diagnostics"]["genetic_algorithm"]["generations"] == 4


def test_result_and_tables_have_a_unit_for_every_column(example):
    a = analyze(example, model=MODEL, optimize=True, ga=TINY_GA)
    for df in (a.results, a.measured, a.inputs):
        units = df.attrs["units"]
        assert list(units) == list(df.columns)
        assert all(isinstance(u, str) and u for u in units.values())
    u = a.results.attrs["units"]
    assert (u["time"], u["com_sim_x"], u["com_sim_vy"], u["skate_l_normal"], u["skate_r_force_z"],
            u["skate_l_contact"], u["unopt_skate_r_lateral"]) == ("s", "m", "m/s", "N", "N", "-", "N")
    assert a.summary["column_units"] == u
    assert a.metrics.loc["com_vx", "unit"] == "m/s" and a.metrics.loc["com_z", "unit"] == "m"
    assert a.inputs.attrs["units"]["knee_l_angle"] == "rad" and a.measured.attrs["units"]["com_az"] == "m/s^2"
    assert list(a.results.columns) == ["time", *pm.RESULT_COLUMNS,
                                       *[f"unopt_com_sim_{c}" for c in "xyz"], *[f"unopt_{c}" for c in FORCE_COLUMNS]]


def test_comparison_is_the_papers_error_measures(example):
    """R (eq. 19), E (eq. 17) and the eq. 18 fitness, recomputed from the table's columns."""
    a = analyze(example, model=MODEL)
    r = a.results
    meas = a.measured
    mt = a.metrics
    sim = {"com_x": r["com_sim_x"], "com_y": r["com_sim_y"], "com_z": r["com_sim_z"],
           "com_vx": r["com_sim_vx"], "com_vy": r["com_sim_vy"], "com_vz": r["com_sim_vz"]}
    for v, y in sim.items():
        e = y.to_numpy() - meas[v].to_numpy()
        assert mt.loc[v, "R"] == pytest.approx(np.mean(np.abs(e)), rel=1e-12)
        assert mt.loc[v, "RMSE"] == pytest.approx(np.sqrt(np.mean(e ** 2)), rel=1e-12)
        assert mt.loc[v, "E"] == pytest.approx(np.mean(e ** 2) / mt.loc[v, "characteristic"] ** 2, rel=1e-12)
    assert mt.loc["com_y", "characteristic"] == pytest.approx(np.ptp(meas["com_y"]), rel=1e-12)
    assert mt.loc["com_vx", "characteristic"] == pytest.approx(np.mean(np.abs(meas["com_vx"])), rel=1e-12)
    assert a.comparison.objective == pytest.approx(mt.loc[["com_x", "com_y", "com_z"], "E"].sum(), rel=1e-12)
    assert a.comparison.details["J_percent"] == pytest.approx(100 * mt.loc[list(sim), "E"].mean(), rel=1e-12)
    # the trial's (true) forces are compared with, in N and % body weight
    W = 80.0 * 9.81
    for c in FORCE_COLUMNS:
        e = r[c].to_numpy() - meas[c].to_numpy()
        assert mt.loc[c, "RMSE"] == pytest.approx(np.sqrt(np.mean(e ** 2)), rel=1e-12)
        assert mt.loc[c, "rmse_pct_bw"] == pytest.approx(100 * mt.loc[c, "RMSE"] / W, rel=1e-12)


def test_energy_balance_of_the_simulated_com(example):
    """The works of the skate, friction, air and gravity forces add up to the change of kinetic energy."""
    a = analyze(example, model=MODEL, optimize=True, ga=TINY_GA)
    e = a.result.energy
    assert a.summary["energy"] == pytest.approx(e)
    scale = abs(e["work_skates"]) + abs(e["work_air"]) + abs(e["work_ice"])
    assert abs(e["residual"]) < 1e-9 * scale
    r = a.results
    m, g = 80.0, 9.81
    assert e["work_gravity"] == pytest.approx(-m * g * (r["com_sim_z"].iloc[-1] - r["com_sim_z"].iloc[0]), rel=1e-9)
    v0 = r[["com_sim_vx", "com_sim_vy", "com_sim_vz"]].iloc[0].to_numpy()
    v1 = r[["com_sim_vx", "com_sim_vy", "com_sim_vz"]].iloc[-1].to_numpy()
    assert e["delta_kinetic"] == pytest.approx(0.5 * m * (v1 @ v1 - v0 @ v0), rel=1e-12)
    # friction and air only take energy; the skates deliver what they take
    assert e["work_ice"] < 0 and e["work_air"] < 0 and e["work_skates"] > 0
    # friction is mu F_N along the blade: |work_ice| ~ mu * (mean normal force) * distance
    dist = r["com_sim_x"].iloc[-1] - r["com_sim_x"].iloc[0]
    mean_normal = np.mean(r["skate_l_normal"] + r["skate_r_normal"])
    assert -e["work_ice"] == pytest.approx(0.005 * mean_normal * dist, rel=0.05)


def test_progress_bar_and_unknown_options(example, capsys):
    analyze(example, model=MODEL, optimize=True, ga=GASettings(nind=40, subpop=4, maxgen=10, seed=0),
            show_progress=True)
    err = capsys.readouterr().err
    assert "genetic algorithm" in err
    analyze(example, model=MODEL, optimize=True, ga=TINY_GA)
    assert "genetic algorithm" not in capsys.readouterr().err
    with pytest.raises(ParameterError, match="optimise.*its options:.*optimize"):
        analyze(example, model=MODEL, optimise=True)
    with pytest.raises(ParameterError, match="unknown parameter"):
        analyze(example, model=MODEL, overrides={"k1": 0.2})
