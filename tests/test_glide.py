"""Glide test (Schwab, Fintelman & den Braver, appendix 8.5): closed form, virtual glide, both
estimators, output.

Physics checks: the closed form satisfies ``m v' = -(k1 v^2 + mu m g)`` and
``x' = v`` (finite differences) and agrees with a numerical integration; the
estimators recover the parameters a virtual glide was made with; the paper's
estimator is biased exactly as its assumed split predicts; the ODE fit's
standard errors are calibrated under 5 mm position noise.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from skatesim.errors import MissingSignalError, ParameterError, SkatesimError, TrialTooShortError
from skatesim.identify import glide as G
from skatesim.identify.glide import (
    analyze_glide,
    estimate_ode,
    estimate_paper,
    fit_glide_speed,
    glide_model_position,
    glide_model_speed,
    glide_speed,
    glide_stop_time,
    write_glide,
)
from skatesim.io.native import read_trial, write_trial
from skatesim.models.base import ModelResult
from skatesim.report.glide import format_glide
from skatesim.trial import Trial
from skatesim.virtual.glide import make_glide_trial, true_beta

M, K1, MU, GRAV, V0 = 66.0, 0.160, 0.005, 9.81, 9.0
P = dict(k1=K1, mu=MU, mass=M, g=GRAV)


@pytest.fixture(scope="module")
def clean():
    return make_glide_trial()


@pytest.fixture(scope="module")
def clean_result(clean):
    return analyze_glide(clean[0])


@pytest.fixture(scope="module")
def noisy():
    trial, truth = make_glide_trial(noise_position=0.005, seed=3)
    return trial, truth, analyze_glide(trial)


# ------------------------------------------------------------------ closed form
@pytest.mark.parametrize("k1, mu", [(K1, MU), (0.3, 0.02), (0.16, 0.0), (0.0, 0.005)])
def test_closed_form_satisfies_the_ode(k1, mu):
    """m v' + k1 v^2 + mu m g = 0 and x' = v, by central differences (h = 1e-4 s)."""
    t = np.linspace(0.5, 9.5, 91)
    h = 1e-4
    kw = dict(v0=V0, k1=k1, mu=mu, mass=M, g=GRAV)
    v = glide_model_speed(t, **kw)
    dv = (glide_model_speed(t + h, **kw) - glide_model_speed(t - h, **kw)) / (2 * h)
    dx = (glide_model_position(t + h, **kw) - glide_model_position(t - h, **kw)) / (2 * h)
    force = k1 * v**2 + mu * M * GRAV
    np.testing.assert_allclose(M * dv, -force, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(dx, v, rtol=1e-8)
    assert glide_model_speed(0.0, **kw) == pytest.approx(V0, rel=1e-14)
    assert glide_model_position(0.0, **kw) == 0.0


def test_closed_form_matches_numerical_integration():
    """Independent check: RK45 at tight tolerance on (x, v)."""
    def rhs(t, y):
        return [y[1], -(K1 * y[1] ** 2 + MU * M * GRAV) / M]

    t = np.linspace(0.0, 10.0, 51)
    sol = solve_ivp(rhs, (0.0, 10.0), [0.0, V0], t_eval=t, rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(glide_model_speed(t, v0=V0, **P), sol.y[1], rtol=1e-8)
    np.testing.assert_allclose(glide_model_position(t, v0=V0, **P), sol.y[0], rtol=1e-8, atol=1e-8)


def test_closed_form_limits_and_stop():
    t = np.linspace(0.0, 20.0, 11)
    # mu = 0: v = v0 / (1 + k1 v0 t / m);  k1 = 0: v = v0 - mu g t.
    np.testing.assert_allclose(glide_model_speed(t, v0=V0, k1=K1, mu=0.0, mass=M),
                               V0 / (1 + K1 * V0 * t / M), rtol=1e-12)
    t2 = np.linspace(0.0, 150.0, 7)
    np.testing.assert_allclose(glide_model_speed(t2, v0=V0, k1=0.0, mu=MU, mass=M),
                               np.maximum(V0 - MU * GRAV * t2, 0.0), rtol=1e-12, atol=1e-12)
    # Stop: speed 0 afterwards, distance constant.
    ts = glide_stop_time(v0=V0, **P)
    assert ts == pytest.approx(np.arctan(V0 / np.sqrt(MU * M * GRAV / K1)) / np.sqrt(MU * GRAV * K1 / M))
    assert glide_model_speed(ts * 0.999, v0=V0, **P) > 0
    assert glide_model_speed([ts * 1.001, ts * 3], v0=V0, **P).tolist() == [0.0, 0.0]
    x_after = glide_model_position([ts, ts * 1.5, ts * 4], v0=V0, **P)
    np.testing.assert_allclose(x_after, x_after[0], rtol=1e-12)


# ------------------------------------------------------------------ virtual trial
def test_virtual_glide_trial(clean):
    trial, truth = clean
    assert trial.columns == ["body_x", "body_y"]
    assert trial.n_samples == 1001 and trial.sample_rate == pytest.approx(100.0)
    md = trial.metadata
    assert md["mass"] == M and md["frame"] == "x forward, y left, z up"
    assert md["units"]["position"] == "m" and "glide" in md["discipline"]
    assert {"k1", "mu", "mass"} <= set(md["truth"]) and md["truth"]["k1"] == K1
    assert "noise" in md["notes"] and "k1 = 0.16" in md["notes"]
    np.testing.assert_allclose(trial["body_x"], truth["position"])
    assert np.all(trial["body_y"] == 0.0)
    assert truth["beta_true"] == pytest.approx(true_beta(truth["speed"], **P))
    assert 0.70 < truth["beta_true"] < 0.80  # the paper's 0.8 is not this skater's split


def test_virtual_glide_noise_is_seeded():
    a, _ = make_glide_trial(noise_position=0.005, seed=7)
    b, _ = make_glide_trial(noise_position=0.005, seed=7)
    c, _ = make_glide_trial(noise_position=0.005, seed=8)
    np.testing.assert_array_equal(a["body_x"], b["body_x"])
    assert not np.array_equal(a["body_x"], c["body_x"])
    assert np.std(a["body_y"]) == pytest.approx(0.005, rel=0.1)


def test_virtual_glide_rejects_a_stop_inside_the_trial():
    with pytest.raises(ParameterError, match="stops after"):
        make_glide_trial(v0=1.0, duration=25.0)  # stops after 20.1 s


# ------------------------------------------------------------------ speed
def test_speed_from_noise_free_positions(clean):
    trial, truth = clean
    t, v = glide_speed(trial)
    np.testing.assert_allclose(t, truth["time"])
    np.testing.assert_allclose(v, truth["speed"], rtol=1e-7)


def test_speed_without_body_y_and_on_a_window(clean):
    trial, truth = clean
    only_x = Trial(trial.time, {"body_x": trial["body_x"]}, metadata=trial.metadata)
    sp = fit_glide_speed(only_x, window=(2.0, 7.0))
    assert sp.columns == ("body_x",)
    assert sp.t[0] == pytest.approx(2.0) and sp.t[-1] == pytest.approx(7.0)
    sel = (truth["time"] >= 2.0 - 1e-9) & (truth["time"] <= 7.0 + 1e-9)
    np.testing.assert_allclose(sp.v, truth["speed"][sel], rtol=1e-7)


# ------------------------------------------------------------------ estimators, noise free
def test_ode_estimator_recovers_k1_and_mu_noise_free(clean_result):
    o = clean_result.ode
    assert o.success and not o.at_bound
    assert o.k1 == pytest.approx(K1, rel=0.01)
    assert o.mu == pytest.approx(MU, rel=0.01)
    # measured: both within 1e-8 relative (exact closed form, polynomial speed to ~1e-9)
    assert o.k1 == pytest.approx(K1, rel=1e-6) and o.mu == pytest.approx(MU, rel=1e-6)
    assert o.v0 == pytest.approx(V0, rel=1e-6)


def test_paper_estimator_with_the_true_split(clean, clean_result):
    """With beta = beta_true (mean-speed split) eq. 25-27 recover k1 and mu.

    Linearisation error (measured, 9 -> 7 m/s over 10 s): 2e-5 relative for k1
    and mu; k1_rms (RMS speed in eq. 26) is then 0.54 % low.
    """
    _, truth = clean
    sp = clean_result.speed
    p = estimate_paper(sp.t, sp.v, mass=M, beta=truth["beta_true"])
    assert p.k1 == pytest.approx(K1, rel=1e-3)
    assert p.mu == pytest.approx(MU, rel=1e-3)
    assert p.k1_rms == pytest.approx(K1, rel=0.01)
    # independent slope: numpy's polyfit
    assert p.a == pytest.approx(-np.polyfit(sp.t, sp.v, 1)[0], rel=1e-12)
    assert p.force == pytest.approx(M * p.a)


def test_paper_estimator_is_biased_by_a_wrong_split(clean, clean_result):
    """beta = 0.8 vs beta_true = 0.756: k1 +5.8 %, mu -17.9 % (= beta/beta_true, (1-beta)/(1-beta_true))."""
    _, truth = clean
    p = clean_result.paper
    bt = truth["beta_true"]
    assert p.beta == 0.8
    assert p.k1 / K1 == pytest.approx(0.8 / bt, rel=1e-3)
    assert p.mu / MU == pytest.approx(0.2 / (1 - bt), rel=1e-3)
    assert p.k1 / K1 - 1 == pytest.approx(0.058, abs=0.002)
    assert p.mu / MU - 1 == pytest.approx(-0.179, abs=0.002)
    # the ODE fit's implied split is the true one
    assert clean_result.ode.beta_implied == pytest.approx(bt, rel=1e-6)


def test_paper_bias_for_a_skater_with_more_ice_friction():
    trial, truth = make_glide_trial(mu=0.008, k1=0.15, v0=10.0, duration=8.0)
    res = analyze_glide(trial)
    bt = truth["beta_true"]
    assert bt == pytest.approx(0.697, abs=0.001)
    assert res.paper.k1 / 0.15 == pytest.approx(0.8 / bt, rel=2e-3)  # +14.8 %
    assert res.paper.mu / 0.008 == pytest.approx(0.2 / (1 - bt), rel=2e-3)  # -34.0 %
    assert res.ode.k1 == pytest.approx(0.15, rel=1e-4) and res.ode.mu == pytest.approx(0.008, rel=1e-4)


# ------------------------------------------------------------------ noise
def test_ode_estimator_with_5mm_noise(noisy):
    _, _, res = noisy
    o = res.ode
    assert res.speed.position_rms["body_x"] == pytest.approx(0.005, rel=0.15)
    for est, se, true in ((o.k1, o.k1_se, K1), (o.mu, o.mu_se, MU)):
        assert est == pytest.approx(true, rel=0.10)
        assert abs(est - true) < 3 * se
        assert se < 0.1 * true
    assert o.corr_k1_mu < -0.9  # k1 and mu trade off on a 9 -> 7 m/s glide


def test_ode_standard_errors_are_calibrated():
    """Over 16 seeds the errors divided by the reported SE have SD near 1.

    (A 200-seed run gave SD 0.97 and mean +-0.04 for k1 and mu; the SE from
    s^2 (J^T J)^-1 with the smoothed speed taken as independent is ~24x too
    small.)
    """
    z = []
    for seed in range(100, 116):
        trial, _ = make_glide_trial(noise_position=0.005, seed=seed)
        sp = fit_glide_speed(trial)
        o = estimate_ode(sp.t, sp.v, mass=M, v_cov_factor=sp.cov_factor)
        z.append([(o.k1 - K1) / o.k1_se, (o.mu - MU) / o.mu_se])
    z = np.array(z)
    assert np.all(np.abs(z) < 4)
    assert 0.5 < np.std(z[:, 0]) < 1.6 and 0.5 < np.std(z[:, 1]) < 1.6
    # naive SE (independent samples) would not cover the same errors
    naive = estimate_ode(sp.t, sp.v, mass=M)
    assert naive.k1_se < 0.3 * o.k1_se


def test_ode_standard_errors_for_independent_speed_noise():
    rng = np.random.default_rng(11)
    t = np.linspace(0.0, 10.0, 501)
    v = glide_model_speed(t, v0=V0, **P) + 0.01 * rng.standard_normal(t.size)
    o = estimate_ode(t, v, mass=M)
    assert "independent" in o.se_method
    assert abs(o.k1 - K1) < 3 * o.k1_se and abs(o.mu - MU) < 3 * o.mu_se
    assert o.residual_rms == pytest.approx(0.01, rel=0.1)


# ------------------------------------------------------------------ bad inputs
def test_accelerating_trial_is_not_a_glide():
    t = np.arange(0, 6.0, 0.01)
    x = 8.0 * t + 0.1 * t**2  # speeding up
    tr = Trial(t, {"body_x": x, "body_y": 0 * t}, metadata={"mass": M}, name="push")
    with pytest.raises(SkatesimError, match="not a glide"):
        analyze_glide(tr)


def test_still_pushing_is_rejected():
    """Strokes: forward speed oscillating around a slow decrease, body swaying 0.25 m sideways."""
    t = np.arange(0, 6.0, 0.01)
    w = 2 * np.pi / 1.4
    x = 8.0 * t - 0.05 * t**2 + 0.3 / w * np.sin(2 * w * t)
    y = 0.25 * np.sin(w * t)
    tr = Trial(t, {"body_x": x, "body_y": y}, metadata={"mass": M}, name="strokes")
    with pytest.raises(SkatesimError, match="still pushing"):
        fit_glide_speed(tr)


def test_too_short_trial(clean):
    with pytest.raises(TrialTooShortError, match="at least 2 s"):
        analyze_glide(clean[0].slice(0.0, 1.5))


def test_missing_mass_names_the_cli_option(clean):
    trial = clean[0]
    meta = {k: v for k, v in trial.metadata.items() if k != "mass"}
    with pytest.raises(ParameterError, match="--set mass="):
        analyze_glide(Trial(trial.time, dict(trial.signals), metadata=meta))
    assert analyze_glide(Trial(trial.time, dict(trial.signals), metadata=meta), mass=66).mass_source == "argument"


def test_missing_position_and_stopping_glide(clean):
    trial = clean[0]
    with pytest.raises(MissingSignalError, match="body_x"):
        analyze_glide(Trial(trial.time, {"body_y": trial["body_y"]}, metadata={"mass": M}))
    t = np.arange(0.0, 12.0, 0.01)
    t = np.arange(0.0, 30.0, 0.01)
    x = glide_model_position(t, v0=1.0, **P)  # stops after 20.1 s
    with pytest.raises(SkatesimError, match="stop"):
        analyze_glide(Trial(t, {"body_x": x}, metadata={"mass": M}))


def test_bad_beta(clean_result):
    sp = clean_result.speed
    with pytest.raises(ParameterError, match="beta"):
        estimate_paper(sp.t, sp.v, mass=M, beta=1.5)


# ------------------------------------------------------------------ output
def test_write_glide(tmp_path, noisy):
    _, _, res = noisy
    paths = write_glide(res, tmp_path / "out")
    assert [p.name for p in paths] == ["glide.csv", "summary.json", "fig_glide.png", "report.html"]
    assert all(p.is_file() for p in paths)
    import pandas as pd

    df = pd.read_csv(paths[0])
    assert list(df.columns) == ["time", "speed_measured", "speed_paper", "speed_ode"]
    np.testing.assert_allclose(df["speed_ode"], res.ode.speed(res.speed.t), rtol=1e-8)
    summary = json.loads(paths[1].read_text())
    assert summary["inputs"]["beta"] == 0.8 and summary["inputs"]["mass"] == M
    assert summary["ode"]["k1"] == pytest.approx(res.ode.k1)
    assert {"k1", "mu", "k1_se", "mu_se", "r2", "residual_rms"} <= set(summary["ode"])
    assert {"k1", "mu", "a", "b", "r2", "residual_rms", "beta"} <= set(summary["paper"])
    assert paths[2].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    page = paths[3].read_text()
    assert page.startswith("<!DOCTYPE html>") and "data:image/png;base64," in page
    assert "http://" not in page and "https://" not in page
    assert "β" in page and "identifies both" in page
    # deterministic output
    again = write_glide(res, tmp_path / "out2")
    assert [p.read_bytes() for p in again] == [p.read_bytes() for p in paths]


def test_write_glide_failure_leaves_nothing(tmp_path, noisy, monkeypatch):
    """A failure after glide.csv and summary.json are staged (writing the PNG) leaves no folder
    and no staging folder behind."""
    _, _, res = noisy
    from pathlib import Path

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(Path, "write_bytes", boom)
    with pytest.raises(OSError, match="disk full"):
        write_glide(res, tmp_path / "never")
    assert list(tmp_path.iterdir()) == []


def test_write_glide_failure_keeps_an_existing_folder_unchanged(tmp_path, noisy, monkeypatch):
    _, _, res = noisy
    out = tmp_path / "out"
    write_glide(res, out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    from skatesim.report import glide as RG

    def boom(*a, **k):
        raise RuntimeError("no page")

    monkeypatch.setattr(RG, "render_glide_report", boom)
    with pytest.raises(RuntimeError):
        write_glide(res, out)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_glide_result_is_a_model_result_with_units(noisy):
    _, _, res = noisy
    assert isinstance(res, ModelResult)
    assert res.success and res.message == res.ode.message
    np.testing.assert_array_equal(res.t, res.speed.t)
    df = res.table
    assert list(df.columns) == ["time", "speed_measured", "speed_paper", "speed_ode"]
    assert set(df.attrs["units"]) == set(df.columns)
    assert df.attrs["units"] == {"time": "s", "speed_measured": "m/s", "speed_paper": "m/s", "speed_ode": "m/s"}
    np.testing.assert_allclose(df["speed_ode"], res.ode.speed(res.t), rtol=1e-12)
    est = res.estimates
    assert list(est.index) == ["paper", "ode"]
    assert set(est.attrs["units"]) == set(est.columns)
    assert est.loc["ode", "k1"] == res.ode.k1 and est.loc["paper", "mu"] == res.paper.mu
    assert est.loc["paper", "beta"] == 0.8 and est.loc["ode", "beta"] == res.ode.beta_implied
    assert res.diagnostics["ode"]["nfev"] == res.ode.nfev
    assert res.summary == res.to_dict()
    assert "GlideResult" in repr(res) and f"{res.ode.k1:.4g}" in repr(res)


def test_glide_computation_imports_no_presentation():
    """identify/glide.py imports skatesim.report only inside functions, and neither
    skatesim.analysis nor skatesim.cli; analyze_glide writes nothing (no out_dir)."""
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(G))
    top = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
    names = [a.name for n in top if isinstance(n, ast.Import) for a in n.names]
    names += [("." * n.level) + (n.module or "") for n in top if isinstance(n, ast.ImportFrom)]
    assert not [n for n in names if "report" in n], names
    every = [n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))]
    mods = [("." * n.level) + (n.module or "") if isinstance(n, ast.ImportFrom) else a.name
            for n in every for a in (n.names if isinstance(n, ast.Import) else [None])]
    assert not [m for m in mods if m.split(".")[-1] in ("analysis", "cli")], mods
    assert "out_dir" not in inspect.signature(analyze_glide).parameters


def test_native_round_trip_and_format(tmp_path, noisy):
    trial, _, res = noisy
    csv_path, _ = write_trial(trial, tmp_path / "glide.csv")
    back = analyze_glide(read_trial(csv_path))
    assert back.ode.k1 == pytest.approx(res.ode.k1, rel=1e-9)
    text = format_glide(back)
    assert "paper" in text and "ODE" in text and f"{back.ode.k1:.4g}" in text
