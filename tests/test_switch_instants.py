"""Switch instants between samples (issue 14 part 4).

Contact flags place a switch only to within one sample; the kink of the
measured positions (:mod:`skatesim.kinematics.switch_refine`) places it to a
fraction of one. The virtual skater's switches fall at ``lead + k T/2`` with
T/2 = 0.75 s a whole number of 100 Hz samples, so ``lead = 0.3 + f dt`` puts
every true switch at the fraction ``f`` of a sample interval (f = 0: on a
sample). The truth is the model's own exact solution (RK4 at 1 ms with
steps split at the switches), independent of the flags and of the
pipeline's fits.
"""

from __future__ import annotations

import numpy as np
import pytest

from skatesim.errors import SkatesimError
from skatesim.kinematics.contact import SwitchSchedule, detect_switches
from skatesim.kinematics.switch_refine import refine_switch_times
from skatesim.models import three_mass_2d as tm
from skatesim.models import two_mass_3d as t3
from skatesim.models.two_mass_3d import TwoMassParams
from skatesim.virtual import skater
from skatesim.virtual.skater import RIDERS, Noise, Pattern, make_trial, steady_pattern

DT = 0.01
P2 = tm.ThreeMassParams(**RIDERS[1])
P3 = TwoMassParams(mass=65.0)
PATTERN_3D = Pattern(u_touch=0.05, u_lift=-0.05)


# --------------------------------------------------------------------------- unit: the kink fit
def _kinked(t, tau, jumps, rng=None, noise=0.0):
    """Signals continuous at tau with a slope jump (and a curvature change), m."""
    s = t - tau
    out = []
    for j, (a, v, acc, dv) in enumerate(jumps):
        y = a + v * s + 0.5 * acc * s**2 + 0.3 * s**3 + np.where(s > 0, dv * s + 0.4 * dv * s**2, 0.0)
        if rng is not None:
            y = y + noise * rng.standard_normal(t.size)
        out.append(y)
    return out


JUMPS = [(0.0, 8.5, 0.5, 0.05), (0.1, 0.6, -2.0, -1.1), (0.3, 9.0, 1.0, 0.05), (-0.2, 1.5, 3.0, -1.1)]


@pytest.mark.parametrize("frac", [0.0, 0.25, 0.5, 0.75, 0.93])
def test_kink_instant_noise_free_to_a_thousandth_of_a_sample(frac):
    t = np.arange(0.0, 1.0, DT)
    tau = 0.5 + frac * DT
    first = (np.ceil(tau / DT - 1e-9) - 0.5) * DT  # midpoint of the flags' bracket (t[i-1], t[i]]
    r = refine_switch_times(t, _kinked(t, tau, JUMPS), [first])
    assert abs(r["times"][0] - tau) < 1e-3 * DT
    # Slope jumps recovered (m/s): the kink is read, not guessed.
    assert r["slope_jump"][0] == pytest.approx([j[3] for j in JUMPS], abs=1e-3)
    assert r["how"][0] == "least squares"


def test_kink_uncertainty_matches_the_scatter_over_noise_draws():
    """Monte Carlo: the reported SD is the spread of the estimates (within 30 %), and the
    estimate is unbiased to a fraction of its SD."""
    t = np.arange(0.0, 1.0, DT)
    tau = 0.5 + 0.3 * DT
    rng = np.random.default_rng(14)
    est, sds = [], []
    for _ in range(100):
        r = refine_switch_times(t, _kinked(t, tau, JUMPS, rng, noise=0.0005), [0.505], search=3.0)
        est.append(r["times"][0])
        sds.append(r["sd"][0])
    est = np.asarray(est)
    spread = float(np.std(est))
    assert spread == pytest.approx(float(np.median(sds)), rel=0.3)
    assert abs(float(np.mean(est)) - tau) < 0.3 * spread
    assert spread < 0.1 * DT


def test_no_kink_falls_back_to_the_middle_of_the_bracket():
    """Without a velocity jump the data say nothing: the estimate is the middle of the search
    interval with the SD of a uniform distribution over it."""
    t = np.arange(0.0, 1.0, DT)
    rng = np.random.default_rng(3)
    flat = [0.2 + 8.0 * t + 0.002 * rng.standard_normal(t.size) for _ in range(4)]
    r = refine_switch_times(t, flat, [0.505], search=0.5)
    assert r["how"][0] == "posterior mean"
    assert abs(r["times"][0] - 0.505) < 0.2 * DT
    assert r["sd"][0] == pytest.approx(DT / np.sqrt(12), rel=0.25)


def test_schedule_uncertainty_is_checked_and_refine_option_validated():
    with pytest.raises(SkatesimError, match="uncertainties"):
        SwitchSchedule(np.array([1.0, 2.0]), ("l", "r", "l"), 0.0, 3.0, "m", uncertainty=[0.001])
    s = SwitchSchedule(np.array([1.0, 2.0]), ("l", "r", "l"), 0.0, 3.0, "m", uncertainty=[0.001, np.nan])
    summary = tm.switching_summary(s, np.arange(0.0, 3.0, DT))
    assert summary["uncertainty_samples"][0] == pytest.approx(0.1)
    assert summary["uncertainty_samples"][1] is None
    assert summary["uncertainty_max_samples"] == pytest.approx(0.1)
    plain = tm.switching_summary(SwitchSchedule(np.array([1.0, 2.0]), ("l", "r", "l"), 0.0, 3.0, "m"),
                                 np.arange(0.0, 3.0, DT))
    assert plain["uncertainty_max_samples"] == pytest.approx(1 / np.sqrt(12))

    class _T:  # minimal trial: contact flags only
        name = "flags"
        time = np.arange(0.0, 2.0, DT)
        _s = {"skate_l_contact": (time < 0.7) | (time > 1.4), "skate_r_contact": (time > 0.6) & (time < 1.5)}

        def __contains__(self, k):
            return k in self._s

        def __getitem__(self, k):
            return self._s[k].astype(float)

    with pytest.raises(SkatesimError, match="refinement"):
        detect_switches(_T(), refine="spline")
    # No positions: the refinement has nothing to read and leaves the schedule as it was.
    assert detect_switches(_T(), refine="kink").times.tolist() == detect_switches(_T()).times.tolist()


# --------------------------------------------------------------------------- virtual trials
@pytest.fixture(scope="module")
def steady_2d():
    return steady_pattern(P2)


@pytest.fixture(scope="module")
def steady_3d():
    return steady_pattern(P3, PATTERN_3D)


def _trial(steady, params, frac, *, n_strokes, pattern=None, **kw):
    """make_trial with the steady state memoised and every true switch at ``frac`` of a sample."""
    mp = pytest.MonkeyPatch()
    mp.setattr(skater, "steady_pattern", lambda p, pattern=None, *, speed=8.6: steady)
    try:
        return make_trial(params, n_strokes=n_strokes, lead=0.3 + frac * DT, pattern=pattern, **kw)
    finally:
        mp.undo()


def _errors(module, params, trial, truth, refine):
    """Path (m) and forward-speed (m/s) error of the pipeline against the exact solution.

    The speed error leaves out the samples within 1.5 sample intervals of a true switch: there
    the body velocity jumps, and a sample between the true and the estimated instant is on the
    other side of the jump (a timing offset of the jump, not a drift of the speed).
    """
    inputs = module.inputs_from(trial, refine_switches=refine)
    res = module.simulate(tm.initial_state(inputs, params), params)
    c, tc = res.columns, truth.columns
    path = float(np.max(np.hypot(c["body_x"] - tc["body_x"], c["body_y"] - tc["body_y"])))
    true_sw = np.asarray(trial.metadata["truth"]["switch_times"])
    away = np.min(np.abs(trial.time[:, None] - true_sw[None, :]), axis=1) > 1.5 * DT
    speed = float(np.max(np.abs(c["body_vx"] - tc["body_vx"])[away]))
    return path, speed, inputs.schedule, true_sw


def _check_2d(steady_2d, frac):
    trial, truth = _trial(steady_2d, P2, frac, n_strokes=6, include_steer=True)
    path, speed, sched, true_sw = _errors(tm, P2, trial, truth, "kink")
    old_path, old_speed, old_sched, _ = _errors(tm, P2, trial, truth, "none")
    assert sched.n_switches == true_sw.size == 7
    # Every instant within 0.05 of a sample of the truth; the midpoint rule is off by
    # |0.5 - frac| samples (0.5 when the switches fall on samples).
    assert np.max(np.abs(sched.times - true_sw)) < 0.05 * DT
    assert np.max(np.abs(old_sched.times - true_sw)) == pytest.approx(abs(0.5 - frac) * DT, abs=1e-9)
    assert np.all(np.asarray(sched.uncertainty) < 0.05 * DT)
    # The targets over 6 strokes.
    assert path < 0.005 and speed < 0.001
    return (path, speed), (old_path, old_speed)


def test_three_mass_targets_with_switches_on_samples(steady_2d):
    """f = 0 is the midpoint rule's worst case (half a sample off)."""
    new, old = _check_2d(steady_2d, 0.0)
    # The gain over the midpoint rule (the assertion above is on the targets).
    assert new[0] < 0.2 * old[0] and new[1] < 0.25 * old[1]


@pytest.mark.slow
@pytest.mark.parametrize("frac", [0.25, 0.5, 0.75])
def test_three_mass_targets_rest_of_the_sweep(steady_2d, frac):
    _check_2d(steady_2d, frac)


def _check_3d(steady_3d, frac):
    trial, truth = _trial(steady_3d, P3, frac, n_strokes=4, pattern=PATTERN_3D)
    path, speed, sched, true_sw = _errors(t3, P3, trial, truth, "kink")
    assert sched.n_switches == true_sw.size == 5
    assert np.max(np.abs(sched.times - true_sw)) < 0.05 * DT
    # Targets over 4 strokes (this model is far more sensitive to a misplaced switch).
    assert path < 0.01 and speed < 0.003
    return path, speed, _errors(t3, P3, trial, truth, "none")[:2]


def test_two_mass_targets_with_switches_on_samples(steady_3d):
    path, speed, (old_path, old_speed) = _check_3d(steady_3d, 0.0)
    assert path < 0.2 * old_path and speed < 0.5 * old_speed


@pytest.mark.slow
@pytest.mark.parametrize("frac", [0.25, 0.5, 0.75])
def test_two_mass_targets_rest_of_the_sweep(steady_3d, frac):
    _check_3d(steady_3d, frac)


@pytest.mark.slow
def test_noisy_positions_still_place_switches_within_a_fraction_of_a_sample(steady_2d):
    """1 mm position noise: every instant within 0.3 of a sample (the midpoint rule: 0.5 here),
    each within 3.5 of its own SD."""
    trial, _ = _trial(steady_2d, P2, 0.0, n_strokes=6, noise=Noise(position=0.001), seed=5)
    sched = tm.inputs_from(trial).schedule
    true_sw = np.asarray(trial.metadata["truth"]["switch_times"])
    err = sched.times - true_sw
    assert np.max(np.abs(err)) < 0.3 * DT
    assert np.all(np.abs(err) < 3.5 * np.asarray(sched.uncertainty))


@pytest.mark.slow
def test_switch_exactly_on_a_sample_does_not_bend_the_steer(steady_2d, monkeypatch):
    """With the exact instants on samples (no steer column: steer from the skate velocity), the
    result is as good as with the switches between samples. Before the fix, the sample on the
    switch gave the old skate's steer fit the new segment's velocity direction: 49 mm/s (loose
    limits here; test_three_mass_targets_without_steer_columns holds the targets)."""
    trial, truth = _trial(steady_2d, P2, 0.0, n_strokes=6)
    true_sw = np.asarray(trial.metadata["truth"]["switch_times"])
    orig = tm.detect_switches

    def exact(tr, method="auto", **kw):
        s = orig(tr, method, refine="none")
        return SwitchSchedule(true_sw, s.sides, s.t_start, s.t_end, "exact")

    monkeypatch.setattr(tm, "detect_switches", exact)
    path, speed, sched, _ = _errors(tm, P2, trial, truth, "none")
    assert sched.times.tolist() == true_sw.tolist()
    # The steer-from-velocity floor of this trial (about 5 mm, 2 mm/s; docs/models/three-mass-2d.md).
    assert path < 0.007 and speed < 0.003


def test_three_mass_targets_without_steer_columns(steady_2d):
    """No steer column: the steer of each segment is the tangent of its own fitted skate path
    (no lateral slip) when the positions carry no noise for the heading smoothing to remove. The
    quartic smoothing alone bent the heading by up to 0.3 mrad per stroke: 4.9 mm, 2.0 mm/s."""
    trial, truth = _trial(steady_2d, P2, 0.0, n_strokes=6)
    assert "skate_l_steer" not in trial
    path, speed, sched, true_sw = _errors(tm, P2, trial, truth, "kink")
    assert sched.n_switches == true_sw.size == 7
    assert path < 0.005 and speed < 0.001
    # The active skate's steer is its blade heading: compare with the generator's steer.
    with_steer, _ = _trial(steady_2d, P2, 0.0, n_strokes=6, include_steer=True)
    inputs = tm.inputs_from(trial)
    t, idx = trial.time, np.searchsorted(inputs.schedule.times, trial.time, side="right")
    for k, side in enumerate(inputs.schedule.sides):
        sel = idx == k
        est = inputs.legs[side].steer_jets(k, t[sel])[0]
        assert np.max(np.abs(est - np.asarray(with_steer[f"skate_{side}_steer"])[sel])) < 2e-5


def test_noisy_positions_keep_the_smoothed_heading_on_the_ice(steady_2d):
    """With 5 mm position noise the tangent of the fitted path would carry the noise into the
    steer rate; every skate on the ice keeps the smoothed heading."""
    trial, _ = _trial(steady_2d, P2, 0.0, n_strokes=6, noise=Noise(position=0.005), seed=1)
    inputs = tm.inputs_from(trial)
    for k, side in enumerate(inputs.schedule.sides):
        assert not inputs.legs[side].tangent[k]
