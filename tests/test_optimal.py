"""Optimal technique (issue 7): consistency with simulate, constraints, re-simulation, sweep."""

import numpy as np
import pytest

from skatesim.models.base import ModelResult
from skatesim.models.three_mass_2d import ThreeMassParams, simulate
from skatesim.optimal import (OptimalProblem, OptimalResult, OptimalSettings, default_limits, run_optimize,
                              write_optimize)
from skatesim.optimal.initial import pattern_from_virtual
from skatesim.optimal.run import RESIMULATION_LENGTH_TOLERANCE, parse_sweep
from skatesim.optimal import transcription as tr

P = ThreeMassParams(mass=66.0)
# Coarse but converging: 3 harmonics, 20 RK4 steps per stroke, every step a shooting node.
COARSE = OptimalSettings(n_harmonics=3, n_steps=20, n_check=120, resim_pairs=2)


def test_batched_integrator_equals_simulate():
    pat, v0 = pattern_from_virtual(P)
    pat = pat.with_harmonics(4)
    t = tr.stroke_grid(pat, 30)
    res = simulate(pat.inputs(t, [0, 0, *v0]), P)
    r = tr.integrate_batch(P, pat.u[None], pat.v[None], pat.steer[None], np.array([pat.period]),
                           v0[None, None, :], 30, 1)
    assert r["dx"][0, 0] == pytest.approx(res.columns["body_x"][-1], abs=1e-10)
    assert np.max(np.abs(-r["lam"][0] - res.columns["skate_l_force_lateral"])) < 1e-8
    assert r["work"][0, 0, 0] == pytest.approx(res.energy["work_leg_l"], abs=1e-8)


def _problem(settings, power=350.0):
    pat, v0 = pattern_from_virtual(P)
    pat = pat.with_harmonics(settings.n_harmonics)
    lim = default_limits(P, power)
    return OptimalProblem(params=P, limits=lim, initial=pat, initial_velocity=v0, settings=settings)


def test_casadi_dynamics_equal_simulate():
    """The CasADi graph (one shooting interval) reproduces simulate's stroke."""
    ca = pytest.importorskip("casadi")
    from skatesim.optimal import nlp_casadi as nc
    fns = nc.casadi_functions()
    pat, v0 = pattern_from_virtual(P)
    pat = pat.with_harmonics(4)
    t = tr.stroke_grid(pat, 30)
    res = simulate(pat.inputs(t, [0, 0, *v0]), P)
    # Right-hand side at a grid point, symbolic function vs simulate's outputs.
    pre = pat.inputs(t, [0, 0, *v0]).prescribed(0, t[5:6])[:, 0]
    c = res.columns
    out = np.asarray(fns["rhs_l"](np.array([c["body_x"][5], -c["body_y"][5], c["body_vx"][5],
                                            -c["body_vy"][5], *pre, *tr._param_tuple(P)]))).ravel()
    assert -out[2] == pytest.approx(c["skate_l_force_lateral"][5], rel=1e-12, abs=1e-9)
    # Whole stroke: the NLP's constraint vector equals the NumPy transcription's entry by entry.
    s = OptimalSettings(n_harmonics=4, n_steps=30, n_intervals=1, n_check=24)
    prob = _problem(s)
    lay = tr.Layout(4, 1)
    z = lay.pack(pat, v0[None, :])
    Fc = np.asarray(nc.build_nlp(prob, lay)["F"](z, 350.0)).ravel()
    Fn = tr.evaluate_batch(prob, z[None], lay)[0]
    assert np.max(np.abs(Fc - Fn)) < 1e-9
    assert -Fc[0] * pat.period / 2 == pytest.approx(c["body_x"][-1], abs=1e-10)
    assert isinstance(ca.__version__, str)


@pytest.fixture(scope="module")
def opt():
    pytest.importorskip("casadi")
    return run_optimize(P, power_avg=300.0, settings=COARSE, sweep="power-avg=300:400:100")


@pytest.mark.slow
def test_ipopt_converges_feasible_and_resimulates(opt):
    s = opt.summary
    assert s["solver"]["success"], s["solver"]["message"]
    assert s["speed_optimal"] >= s["speed_initial"] - 1e-9
    assert abs(s["speed_resimulated"] - s["speed_optimal"]) / s["speed_optimal"] < 1e-4
    # Every constraint recomputed from the re-simulated table (finer grid), per constraint.
    v = s["violations"]
    tol = RESIMULATION_LENGTH_TOLERANCE
    assert v["leg_max_m"] < tol and v["leg_min_m"] < tol and v["v_min_m"] < tol
    assert v["steer_rate_rad_s"] < 1e-2
    # The refined grid's trapezoid of F_T dv/dt differs from the optimiser's 20-interval one
    # (1.4 W here, 0 at 30 steps): discretisation, bounded at 1 %.
    assert v["power_avg_W"] < 1e-2 * 300.0
    assert v["power_max_W"] < 1.0
    assert v["balance_N"] < 1.0
    assert v["touchdown_work_J"] < 1e-3 and v["recovery_work_J"] < 0.05
    assert v["periodicity_velocity_m_s"] < 1e-5
    # On the optimiser's own grid the re-simulation is the constrained model itself.
    g = s["violations_on_optimiser_grid"]
    assert g["power_max_W"] < 1e-3 and g["balance_N"] < 1e-3 and g["power_avg_W"] < 1e-3
    assert g["periodicity_velocity_m_s"] < 1e-9


@pytest.mark.slow
def test_more_average_power_never_gives_less_speed(opt):
    """Warm-started sweep: monotone by construction, up to the solver tolerance."""
    rows = opt.sweep
    assert rows["power_avg"].tolist() == [300.0, 400.0]
    speeds = rows["speed_optimal"].tolist()
    assert all(b >= a - 1e-6 for a, b in zip(speeds, speeds[1:])), speeds
    assert rows["converged"].all()


def test_parse_sweep():
    assert parse_sweep("power-avg=250:450:50")[1] == [250.0, 300.0, 350.0, 400.0, 450.0]
    assert len(parse_sweep("power-avg=250:450:25")[1]) == 9


def test_slsqp_fallback_still_runs():
    """The finite-difference SLSQP path (no CasADi needed) takes a few steps without error."""
    s = OptimalSettings(n_harmonics=3, n_steps=20, n_intervals=2, n_check=24, solver="slsqp", maxiter=2)
    prob = _problem(s)
    lay = tr.Layout(3, 2)
    sol, ev = tr._slsqp(prob, lay, tr.initial_vector(prob, lay))
    assert np.isfinite(ev.speed) and ev.eq.size == 4


def test_cli_optimize_rejects_a_bad_power(tmp_path, capsys):
    from skatesim.cli import main
    assert main(["optimize", "--power-avg", "-5", "--out", str(tmp_path / "o")]) == 2
    assert "--power-avg" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_push_and_lean_outputs_match_the_results_table():
    """The derived F_push, w_push and d_com equal an independent rebuild from simulate's table.

    The table rebuild (run._push_from_table) uses Newton's second law on the
    skate (m_s a_s = F_leg + F_ice + F_air) and the positions; the push
    velocity must also equal the blade-frame kinematics v' - u psi'.
    """
    from skatesim.optimal.run import _push_from_table
    pat, v0 = pattern_from_virtual(P)
    pat = pat.with_harmonics(4)
    t = tr.stroke_grid(pat, 60)
    res = simulate(pat.inputs(t, [0, 0, *v0]), P)
    df = res.to_pandas()
    F_tab, w_tab, d_tab = _push_from_table(df, "l", P)
    r = tr.integrate_batch(P, pat.u[None], pat.v[None], pat.steer[None], np.array([pat.period]),
                           v0[None, None, :], 60, 1)
    inner = slice(1, -1)   # the first and last samples sit on the switch's velocity jump
    assert np.max(np.abs(r["F_push"][0] - F_tab)[inner]) < 1e-6 * np.max(np.abs(F_tab))
    assert np.max(np.abs(r["w_push"][0] - w_tab)[inner]) < 1e-9
    assert np.max(np.abs(r["d_com"][0] - d_tab)) < 1e-12
    e0, e1 = pat.evaluate(t), pat.evaluate(t, 1)
    assert np.max(np.abs(w_tab - (e1["v"] - e0["u"] * e1["steer"]))[inner]) < 1e-9
    # The push is the part of the leg power done across the blade: the rest (along the blade)
    # is small compared with it.
    P_leg = df["skate_l_leg_power"].to_numpy()
    assert np.mean(np.abs(P_leg - F_tab * w_tab)[inner]) < 0.2 * np.mean(np.abs(P_leg)[inner])


def test_positive_work_bounds_the_net_work_and_matches_a_fine_quadrature():
    pat, v0 = pattern_from_virtual(P)
    pat = pat.with_harmonics(4)
    n = 60
    r = tr.integrate_batch(P, pat.u[None], pat.v[None], pat.steer[None], np.array([pat.period]),
                           v0[None, None, :], n, 1)
    W_net, W_pos = r["work"][:2, 0].sum(axis=1), r["work_positive"][:, 0].sum(axis=1)
    assert np.all(W_pos >= W_net - 1e-9)
    t = np.linspace(0.0, pat.period / 2, 4 * n + 1)
    df = simulate(pat.inputs(t, [0, 0, *v0]), P).to_pandas()
    for i, side in enumerate("lr"):
        fine = np.trapezoid(np.maximum(df[f"skate_{side}_leg_power"].to_numpy(), 0.0), t)
        # softplus over-counts by at most SOFTPLUS_POWER ln 2 W where P crosses 0; quadrature error on top.
        assert fine - 0.5 <= W_pos[i] <= fine + tr.SOFTPLUS_POWER * np.log(2) * pat.period / 2 + 0.5


@pytest.mark.slow
def test_near_optimal_range_holds_the_optimum_and_is_feasible(opt):
    no = opt.summary["near_optimal"]
    s = opt.summary
    assert no["stroke_time_min"] <= s["stroke_time"] + 1e-9 <= no["stroke_time_max"] + 2e-9
    for k in ("min", "max"):
        assert no[f"stroke_time_{k}_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    lo, hi = COARSE.period_bounds
    assert lo / 2 - 1e-9 <= no["stroke_time_min"] <= no["stroke_time_max"] <= hi / 2 + 1e-9
    assert no["speed_threshold"] == pytest.approx(0.99 * s["speed_optimal"])


@pytest.mark.slow
def test_speed_never_exceeds_the_air_drag_bound(opt):
    """Energy balance: air drag alone takes k1 v^3 at mean speed v (fluctuations only add), so no
    periodic technique with positive power P is faster than (P / k1)^(1/3)."""
    from skatesim.optimal import drag_limited_speed
    for row in opt.sweep.to_dict("records"):
        assert row["speed_optimal"] <= (row["power_positive"] / P.k1) ** (1 / 3)
        # The air-plus-ice reference lies a little above the optimum here.
        assert row["speed_optimal"] <= drag_limited_speed(P, row["power_positive"]) * 1.01
    v = drag_limited_speed(P, 300.0)
    assert P.k1 * v**3 + P.mu * P.mass * P.g * v == pytest.approx(300.0)


def test_fixed_initial_guess_gives_a_deterministic_optimum():
    pytest.importorskip("casadi")
    s = OptimalSettings(n_harmonics=3, n_steps=20, n_check=60, near_optimal=0.0)
    prob = _problem(s, power=300.0)
    from skatesim.optimal import solve
    a, b = solve(prob), solve(prob)
    assert np.array_equal(a.z, b.z)
    assert a.speed == b.speed


@pytest.mark.slow
def test_power_per_stroke_matches_the_optimum(opt):
    """Per-stroke powers of the re-simulated optimum: full strokes of the optimal stroke time, the
    positive power at least the active leg's net power, and at the limit (the binding constraint)."""
    s = opt.summary
    rows = s["power_per_stroke"]["optimal"]
    assert len(rows) == 2 * COARSE.resim_pairs
    assert [r["side"] for r in rows] == ["l", "r"] * COARSE.resim_pairs
    for r in rows:
        assert r["duration"] == pytest.approx(s["stroke_time"], rel=1e-9)
        assert r["power_positive"] >= r["power_active"] - 1e-9
        # At the limit: the NLP's softplus(P) over-counts max(P, 0) (by up to 3.5 W where P crosses
        # 0), so the table's true positive power sits slightly below it (296.8 W measured).
        assert 0.98 * 300.0 <= r["power_positive"] <= 1.01 * 300.0


@pytest.mark.slow
def test_two_mass_3d_optimum_counts_its_vertical_work_and_resimulates():
    """two-mass-3d: the body height is optimised too; the re-simulation with two_mass_3d.simulate
    reproduces the speed, every limit holds (3D leg length, height bounds, lean with the real
    height and vertical force), and the energy balance closes with the vertical work."""
    pytest.importorskip("casadi")
    from skatesim.models.two_mass_3d import TwoMassParams
    from skatesim.optimal.run import resimulate
    from skatesim.io.native import read_trial
    from skatesim.virtual.examples import example_path
    trial = read_trial(example_path("speed-skating-3d"))
    s3 = OptimalSettings(n_harmonics=3, n_steps=20, n_check=120, resim_pairs=2, near_optimal=0.0)
    out = run_optimize(trial, model="two-mass-3d", power_avg=300.0, settings=s3)
    s = out.summary
    p3 = TwoMassParams(**{k: s["params"][k] for k in ("mass", "eta", "k1", "mu", "g")})
    assert s["solver"]["success"], s["solver"]["message"]
    if s["initial_feasible"]:
        assert s["speed_optimal"] >= s["speed_initial"]
    assert abs(s["speed_resimulated"] - s["speed_optimal"]) / s["speed_optimal"] < 1e-4
    v = s["violations"]
    tol = RESIMULATION_LENGTH_TOLERANCE
    assert v["leg_length_m"] < tol and v["height_m"] < tol and v["balance_N"] < 1.0
    assert v["touchdown_work_J"] < 1e-3 and v["power_avg_W"] < 0.01 * 300.0
    assert v["periodicity_velocity_m_s"] < 1e-4
    lim = s["limits"]
    z = out.table["body_z"]
    assert lim["height_min"]["value"] - tol <= min(z) <= max(z) <= lim["height_max"]["value"] + tol
    # Air drag on the body alone bounds the speed at this positive power.
    assert s["speed_optimal"] <= (s["power_avg"] / p3.k1) ** (1 / 3)
    res, _ = resimulate(out.solution.pattern, out.solution.velocity, p3, s3)
    e = res.energy
    closed = (e["work_legs"] + e["work_leg_vertical"] + e["work_air"] + e["work_ice"] + e["switch_loss"]
              + e["input_jump"] - e["delta_kinetic"] - e["delta_vertical_energy"])
    assert abs(closed) < 1e-3 * abs(e["work_air"])
    # The result is the re-simulation's: same table (two-mass-3d columns, each with a unit) and energy.
    assert out.success and isinstance(out, ModelResult)
    assert set(out.table.attrs["units"]) == set(out.table.columns) and "body_z" in out.table.attrs["units"]
    assert out.energy["work_air"] == pytest.approx(e["work_air"], rel=1e-12)


def test_cli_optimize_needs_exactly_one_of_power_and_speed(tmp_path, capsys):
    from skatesim.cli import main
    assert main(["optimize", "--out", str(tmp_path / "o")]) == 2
    assert "--target-speed" in capsys.readouterr().err
    assert main(["optimize", "--power-avg", "300", "--target-speed", "11", "--out", str(tmp_path / "o")]) == 2
    assert not (tmp_path / "o").exists()


def test_stroke_average_fills_the_missing_end_of_a_stroke():
    """A stroke's samples stop one step before its end (the switch sample is the next stroke's);
    a linear integrand is still averaged exactly, and a smooth one to second order."""
    from skatesim.optimal.run import stroke_average
    a, b, n = 0.0, 0.5, 20
    t = np.linspace(a, b, n + 1)[:-1]
    assert stroke_average(t, 3.0 + 8.0 * t, a, b) == pytest.approx(3.0 + 8.0 * 0.25, rel=1e-12)
    errs = []
    for n in (20, 40):
        t = np.linspace(a, b, n + 1)[:-1]
        errs.append(abs(stroke_average(t, np.sin(6 * t), a, b) - (1 - np.cos(3.0)) / 6 / 0.5))
    assert errs[1] < errs[0] / 3.5   # second order


# ------------------------------------------------------------------ the result and its output
@pytest.mark.slow
def test_optimal_result_is_a_model_result_with_units(opt):
    """run_optimize returns an OptimalResult: the re-simulated optimum's table, every column with a
    unit; the sweep with a unit for every column; solver details in diagnostics."""
    assert isinstance(opt, OptimalResult) and isinstance(opt, ModelResult)
    assert opt.kind == "max_speed" and opt.success and opt.message == opt.summary["solver"]["message"]
    df = opt.table
    assert set(df.attrs["units"]) == set(df.columns)
    assert df.attrs["units"]["body_vx"] == "m/s" and df.attrs["units"]["skate_l_force_lateral"] == "N"
    assert df.attrs["units"]["skate_l_leg_power"] == "W" and df.attrs["units"]["time"] == "s"
    np.testing.assert_array_equal(df["time"].to_numpy(), opt.t)
    np.testing.assert_array_equal(df["body_x"].to_numpy(), opt.resimulated.columns["body_x"])
    assert opt.energy == opt.resimulated.energy
    assert len(opt.t) == COARSE.n_steps * COARSE.resim_substeps * 2 * COARSE.resim_pairs + 1
    assert set(opt.initial.table.columns) == set(df.columns)
    sw = opt.sweep
    assert len(sw) == 2 and set(sw.attrs["units"]) == set(sw.columns)
    assert sw.attrs["units"]["speed_optimal"] == "m/s" and sw.attrs["units"]["steer_rate_end"] == "rad/s"
    assert sw.attrs["units"]["viol_periodicity_velocity_m_s"] == "m/s"
    assert sw.attrs["units"]["viol_grid_steer_rate_rad_s"] == "rad/s"
    d = opt.diagnostics
    assert d["success"] and d["defect_max"] == opt.summary["defect_max"]
    assert d["violations"] == opt.summary["violations"]
    assert opt.speed == opt.summary["speed_optimal"] and opt.power == opt.summary["power_avg"]
    assert opt.summary["trial"] is None and opt.model == "three-mass-2d"
    assert "OptimalResult max_speed" in repr(opt) and f"{opt.speed:.3f} m/s" in repr(opt)


@pytest.mark.slow
def test_write_optimize_writes_the_result(opt, tmp_path):
    import json

    import pandas as pd
    from skatesim.report.optimal import format_optimize
    paths = write_optimize(opt, tmp_path / "out")
    names = [p.name for p in paths]
    assert names[:2] == ["results.csv", "summary.json"] and names[-1] == "report.html"
    assert len([n for n in names if n.startswith("fig_") and n.endswith(".png")]) == 4   # with the sweep
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(names)
    df = pd.read_csv(paths[0])
    assert list(df.columns) == list(opt.table.columns) and len(df) == len(opt.t)
    s = json.loads(paths[1].read_text())
    assert s["speed_optimal"] == pytest.approx(opt.speed, rel=1e-12) and len(s["sweep"]) == 2
    assert paths[2].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    page = paths[-1].read_text()
    assert page.startswith("<!DOCTYPE html>") and "Power sweep" in page and "data:image/png;base64," in page
    text = format_optimize(opt)
    assert text == format_optimize(opt.summary) and f"{opt.speed:.3f} m/s" in text and "limits used" in text


@pytest.mark.slow
def test_write_optimize_failure_leaves_nothing(opt, tmp_path, monkeypatch):
    """A failure after results.csv and summary.json are staged (writing the first figure) leaves no
    output folder and no staging folder behind."""
    from pathlib import Path

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(Path, "write_bytes", boom)
    with pytest.raises(OSError, match="disk full"):
        write_optimize(opt, tmp_path / "never")
    assert list(tmp_path.iterdir()) == []


def test_optimal_computation_writes_nothing_and_imports_no_analysis():
    """No module of skatesim.optimal imports skatesim.analysis or skatesim.cli, none imports
    skatesim.report at module level, and the computing functions take no output folder."""
    import ast
    import inspect
    from pathlib import Path

    import skatesim.optimal as O
    from skatesim.optimal import run_min_power
    for path in sorted(Path(O.__file__).parent.glob("*.py")):
        tree = ast.parse(path.read_text())
        mods = [("." * n.level) + (n.module or "") if isinstance(n, ast.ImportFrom) else a.name
                for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))
                for a in (n.names if isinstance(n, ast.Import) else [None])]
        assert not [m for m in mods if m.split(".")[-1] in ("analysis", "cli")], (path.name, mods)
        top = [("." * n.level) + (n.module or "") for n in tree.body if isinstance(n, ast.ImportFrom)]
        assert not [m for m in top if "report" in m], (path.name, top)
    for fn in (run_optimize, run_min_power):
        assert "out_dir" not in inspect.signature(fn).parameters
