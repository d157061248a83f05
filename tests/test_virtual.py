"""Virtual skater (steady state, realism, noise) and the pipeline round trip of three-mass-2d.

The round trip is the project's acceptance test: a noise-free virtual trial
made with known parameters goes through ``inputs_from`` (fits, switch
detection, leg extensions) and ``simulate``; the model must reproduce the
truth it was generated with.
"""

from __future__ import annotations

import numpy as np
import pytest

from skatesim.models.three_mass_2d import ThreeMassParams, inputs_from, simulate
from skatesim.trial import Trial
from skatesim.virtual import skater
from skatesim.virtual.skater import RIDERS, Noise, Pattern, make_trial, pattern_inputs, steady_pattern

PARAMS = ThreeMassParams(**RIDERS[1])
N_STROKES = 4


@pytest.fixture(scope="module")
def steady():
    return steady_pattern(PARAMS)


@pytest.fixture(scope="module")
def cached_steady(steady):
    """make_trial with steady_pattern memoised (the shooting itself is tested separately)."""
    mp = pytest.MonkeyPatch()
    mp.setattr(skater, "steady_pattern", lambda params, pattern=None, *, speed=8.6: steady)
    yield
    mp.undo()


@pytest.fixture(scope="module")
def trial_and_truth(cached_steady):
    return make_trial(PARAMS, n_strokes=N_STROKES, include_steer=True)


def _switch_times(trial):
    return np.asarray(trial.metadata["truth"]["switch_times"], float)


# --------------------------------------------------------------------------- steady state
def test_steady_pattern_is_periodic_over_a_stroke_pair(steady):
    """Integrate one full stroke pair (left then right) from the returned state on a fine step:
    the body velocity must come back (periodic steady state) and the right stroke must mirror
    the left one."""
    pattern, state0 = steady
    T = pattern.period
    # Samples at the switches T/2 and T are recorded after the switch projection.
    t = np.concatenate([np.linspace(0.0, T, 601), T + 0.0025 * np.arange(1, 5)])
    res = simulate(pattern_inputs(pattern, t, state0, 0.0), PARAMS, substeps=2)
    c = res.columns
    half, full = 300, 600
    # Tight periodicity is checked in test_pattern_is_exactly_periodic.
    assert c["body_vx"][half] == pytest.approx(state0[2], rel=1e-3)
    assert c["body_vy"][half] == pytest.approx(-state0[3], abs=5e-3)
    assert c["body_vx"][full] == pytest.approx(state0[2], rel=2e-3)
    assert c["body_vy"][full] == pytest.approx(state0[3], abs=1e-2)
    # Mean speed over the pair is the requested 8.6 m/s.
    assert c["body_x"][full] / T == pytest.approx(8.6, rel=5e-3)
    # Realistic pattern: sideways velocity of the order of 0.5 m/s, lift-off extension fast.
    assert 0.1 < abs(state0[3]) < 1.5
    assert pattern.v_lift > pattern.v_touch


def test_pattern_is_exactly_periodic(steady):
    """A stroke-pair pattern repeats after T, so the steady state repeats after T."""
    pattern, state0 = steady
    T = pattern.period
    t = np.linspace(0.0, 2 * T, 1201)
    inputs = pattern_inputs(pattern, t, state0, 0.0)
    legs = inputs.legs["l"]
    tt = np.linspace(0.01, T / 2 - 0.01, 7)
    np.testing.assert_allclose(legs.jets(0, tt), legs.jets(2, tt + T), atol=1e-9)
    t = np.concatenate([np.linspace(0.0, T, 601), T + 0.0025 * np.arange(1, 5)])
    c = simulate(pattern_inputs(pattern, t, state0, 0.0), PARAMS, substeps=2).columns
    assert c["body_vx"][600] == pytest.approx(state0[2], abs=1e-6)
    assert c["body_vy"][600] == pytest.approx(state0[3], abs=1e-6)


def test_make_trial_stroke_speeds_constant_and_realistic(trial_and_truth):
    trial, truth = trial_and_truth
    c = truth.columns
    sw = _switch_times(trial)
    assert sw.size == N_STROKES + 1
    x = np.interp(sw, truth.t, c["body_x"])
    speed = np.diff(x) / np.diff(sw)                           # mean forward speed per stroke
    kmh = speed * 3.6
    assert np.all((kmh > 30.0) & (kmh < 33.0)), kmh
    assert (speed.max() - speed.min()) / speed.mean() < 0.01
    # Alternating strokes: the body drifts left during the right stroke and vice versa.
    vy = c["body_vy"][np.searchsorted(truth.t, sw - 1e-9)]
    assert np.all(np.sign(vy[1:]) == -np.sign(vy[:-1]))


def test_make_trial_forces_realistic(trial_and_truth):
    trial, truth = trial_and_truth
    c = truth.columns
    mg = PARAMS.mass * PARAMS.g
    for side in ("l", "r"):
        peak = np.max(np.abs(c[f"skate_{side}_force_lateral"]))
        assert 300.0 < peak < 1500.0, peak
        # The measured normal force of the leaning blade carries the body weight and the lateral force.
        on = np.asarray(c["active"]) == side
        n = trial[f"skate_{side}_normal"][on]
        assert np.all(n >= mg - 1e-9)
        np.testing.assert_allclose(n, np.hypot(c[f"skate_{side}_force_lateral"][on], mg), rtol=1e-12)
        # Lean tilts the blade so the ice force lies in the blade plane.
        lean = trial[f"skate_{side}_lean"][on]
        np.testing.assert_allclose(np.tan(lean) * mg, c[f"skate_{side}_force_lateral"][on], atol=1e-9)
    # Contact flags: the active skate is on the ice, with a double stance before each switch.
    for side in ("l", "r"):
        on = np.asarray(c["active"]) == side
        assert np.all(trial[f"skate_{side}_contact"][on] == 1.0)
    both = (trial["skate_l_contact"] == 1) & (trial["skate_r_contact"] == 1)
    assert 0 < np.count_nonzero(both) <= (N_STROKES + 1) * 9


def test_make_trial_noise_is_seeded(cached_steady, trial_and_truth):
    clean, truth = trial_and_truth
    noise = Noise(position=0.005, lean=float(np.radians(2.0)), force=42.0)
    a, _ = make_trial(PARAMS, n_strokes=N_STROKES, noise=noise, seed=1)
    b, _ = make_trial(PARAMS, n_strokes=N_STROKES, noise=noise, seed=1)
    c, _ = make_trial(PARAMS, n_strokes=N_STROKES, noise=noise, seed=2)
    for name in ("body_x", "skate_r_y", "skate_l_normal", "skate_l_lean"):
        np.testing.assert_array_equal(a[name], b[name])
        assert np.max(np.abs(a[name] - c[name])) > 0
    # The noise has the stated standard deviation (and zero mean) on the positions.
    err = np.concatenate([a[n] - truth.columns[n] for n in ("body_x", "body_y", "skate_l_x", "skate_r_y")])
    assert np.std(err) == pytest.approx(0.005, rel=0.1)
    assert abs(np.mean(err)) < 0.0005
    # Noise-free positions are the truth exactly.
    np.testing.assert_array_equal(clean["body_x"], truth.columns["body_x"])


# --------------------------------------------------------------------------- pipeline round trip
def _errors(trial, truth):
    inputs = inputs_from(trial)
    res = simulate(inputs, PARAMS)
    c, tc = res.columns, truth.columns
    out = {
        "path": max(np.max(np.abs(c["body_x"] - tc["body_x"])), np.max(np.abs(c["body_y"] - tc["body_y"]))),
        "speed": np.max(np.abs(c["body_vx"] - tc["body_vx"])),
    }
    for side in ("l", "r"):
        peak = np.max(np.abs(tc[f"skate_{side}_force_lateral"]))
        out[f"lateral_{side}"] = np.max(np.abs(c[f"skate_{side}_force_lateral"] - tc[f"skate_{side}_force_lateral"])) / peak
    return out


def test_round_trip_with_steer_columns(trial_and_truth):
    trial, truth = trial_and_truth
    assert "skate_l_steer" in trial
    err = _errors(trial, truth)
    assert err["path"] < 0.02, err
    assert err["speed"] < 0.02, err
    assert err["lateral_l"] < 0.03 and err["lateral_r"] < 0.03, err


def test_round_trip_without_steer_columns(trial_and_truth):
    trial, truth = trial_and_truth
    signals = {k: v for k, v in trial.signals.items() if not k.endswith("_steer")}
    bare = Trial(trial.time, signals, trial.metadata, name=trial.name)
    err = _errors(bare, truth)
    assert err["path"] < 0.05, err
    assert err["speed"] < 0.05, err
    assert err["lateral_l"] < 0.05 and err["lateral_r"] < 0.05, err


def test_detected_switches_match_the_truth(trial_and_truth):
    trial, truth = trial_and_truth
    inputs = inputs_from(trial)
    sw = _switch_times(trial)
    assert inputs.schedule.n_switches == sw.size
    # Lift-off lies between the last contact sample and the next one: within one sample.
    np.testing.assert_allclose(inputs.schedule.times, sw, atol=1.0 / trial.metadata["sample_rate"] + 1e-9)


def test_make_trial_rejects_bad_lead(cached_steady):
    with pytest.raises(skater.SkatesimError):
        make_trial(PARAMS, n_strokes=2, lead=2.0)


def test_default_pattern_shapes_are_in_range():
    p = Pattern()
    ph = np.linspace(0, 1, 201)
    u, v, steer = p.shapes(ph)
    assert v.min() >= p.v_touch - 1e-12 and v.max() <= p.v_lift + 1e-12
    assert np.all(np.abs(steer) < 0.3)
    # Periodic: phase 0 and 1 give the same leg extension.
    np.testing.assert_allclose(p.shapes(np.array([0.0]))[1], p.shapes(np.array([1.0]))[1])
