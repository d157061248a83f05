"""Pre-processing choices of the three-mass-2d pipeline, checked on data with known answers."""

import numpy as np
import pytest

from skatesim.models.three_mass_2d import inputs_from, select_harmonics, stroke_pair_period
from skatesim.signals.fourier import fit_polynomial_piecewise


@pytest.fixture(scope="module")
def example(example_trial):
    return example_trial("speed-skating-straight")  # session-cached (conftest.py)


@pytest.mark.parametrize("method, tol", [("contact", 0.006), ("force-drop", 0.02), ("equal-force", 0.02),
                                         ("kinematic", 0.15)])
def test_switch_methods_find_the_true_switches(example, method, tol):
    # The virtual skater switches at lift-off; the example stores the true instants.
    # The kinematic rule (maximum lateral extension) is late by the extension the
    # virtual leg keeps making after lift-off (Pattern.overshoot, 0.075 s).
    truth = np.array(example.metadata["truth"]["switch_times"])
    inputs = inputs_from(example, switching=method)
    found = inputs.schedule.times
    assert found.size == truth.size
    assert np.max(np.abs(found - truth)) < tol
    assert stroke_pair_period(inputs.schedule) == pytest.approx(1.5, abs=0.02)


def test_harmonics_selection_adapts_to_noise():
    rng = np.random.default_rng(3)
    t = np.arange(0, 3.0, 0.01)
    T = 1.5
    clean = sum(np.sin(2 * np.pi * k * t / T + k) / k for k in range(1, 9))
    breaks = np.array([0.0, 0.75, 1.5, 2.25, 3.0])
    fit_clean = select_harmonics(t, clean, breaks, margin=0.25, period=T, min_window=T)
    assert all(p.n_harmonics >= 8 for p in fit_clean.pieces)
    assert np.max(np.abs(fit_clean(t) - clean)) < 1e-8
    noisy = clean + 1.0 * rng.standard_normal(t.size)   # high harmonics (amplitude 1/k) drown
    fit_noisy = select_harmonics(t, noisy, breaks, margin=0.25, period=T, min_window=T)
    assert all(p.n_harmonics < 8 for p in fit_noisy.pieces)


def test_polynomial_pieces_are_exact_for_polynomials_and_respect_breaks():
    t = np.arange(0, 2.0, 0.01)
    y = np.where(t < 1.0, 1 + 2 * t - t**3, 2 - 4 * (t - 1))   # continuous, with a kink at t = 1
    fit = fit_polynomial_piecewise(t, y, [0.0, 1.0, 2.0])
    inside = (t > 0.02) & (np.abs(t - 1.0) > 0.02)
    assert np.max(np.abs(fit(t) - y)[inside]) < 1e-9
    assert fit(np.array([0.5]), 1)[0] == pytest.approx(2 - 3 * 0.25, abs=1e-8)
    assert fit(np.array([1.5]), 1)[0] == pytest.approx(-4, abs=1e-8)


def test_positions_only_trial_runs_with_kinematic_switching(example):
    """A trial with only positions: switches from kinematics, no normal forces, honest summary."""
    from skatesim.analysis import analyze
    from skatesim.trial import Trial

    keep = ["body_x", "body_y", "skate_l_x", "skate_l_y", "skate_r_x", "skate_r_y"]
    bare = Trial(example.time, {k: example[k] for k in keep}, {"mass": 66.0}, name="bare")
    a = analyze(bare)
    assert a.summary["switching"]["method"] == "kinematic"
    assert a.results["skate_l_normal"].isna().all()
    assert "normal" not in a.summary["metrics"]["J_min_variables"]
    assert any("lean" in w for w in a.summary["warnings"])
    # The push force is still found: positive toward the midline on the active skate.
    on = a.results["active"] == "l"
    assert a.results.loc[on, "skate_l_force_lateral"].median() > 100


@pytest.mark.parametrize("lead", [0.005, 0.013, 0.03])
def test_trial_starting_just_before_a_switch(lead):
    """A trial that starts a few samples before a switch: the tiny partial stroke
    is merged into the next one and the rest of the trial stays accurate."""
    from skatesim.models.three_mass_2d import ThreeMassParams, initial_state, simulate
    from skatesim.virtual.skater import RIDERS, make_trial

    p = ThreeMassParams(**RIDERS[1])
    trial, truth = make_trial(p, n_strokes=3, lead=lead)
    inputs = inputs_from(trial)
    assert "merged" in inputs.schedule.method
    r = simulate(initial_state(inputs, p), p)
    c, g = r.columns, truth.columns
    inner = slice(6, None)                       # after the merged samples
    assert np.max(np.hypot(c["body_x"] - g["body_x"], c["body_y"] - g["body_y"])[inner]) < 0.02
    assert np.max(np.abs(c["body_vx"] - g["body_vx"])[inner]) < 0.01
    peak = np.max(g["skate_l_force_lateral"])
    for s in "lr":
        assert np.max(np.abs(c[f"skate_{s}_force_lateral"] - g[f"skate_{s}_force_lateral"])[inner]) < 0.03 * peak
