"""Joining kinematics and forces recorded at different rates and start times (skatesim.signals.align).

The sources are made from a known vertical motion of a point mass: the COM height
z(t) = z0 + A1 sin(2 pi f1 t) + A2 sin(2 pi f2 t + phi) (two incommensurate tones, so the
motion does not repeat within the search range) sampled at 100 Hz from t = 0.3 s on the
kinematic clock, and the exact vertical force m (z'' + g), split over two plates, at
1000 Hz from 0 on the force clock, which lags by a known offset (t_kin = t_force + OFFSET,
not a multiple of either step). Expected values are derived analytically, never taken from
the code.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from skatesim.errors import (
    MissingSignalError,
    ParameterError,
    SkatesimWarning,
    TrialFormatError,
    TrialTooShortError,
)
from skatesim.signals import (
    ClockOffset,
    format_join_report,
    given_offset,
    join,
    lowpass,
    offset_from_event,
    offset_from_xcorr,
    resample,
)
from skatesim.trial import Trial

M = 70.0
G = 9.81
OFFSET = 0.1234
A1, F1, A2, F2, PHI = 0.04, 1.3, 0.02, 2.9, 0.7


def z_true(t):
    return 1.0 + A1 * np.sin(2 * np.pi * F1 * t) + A2 * np.sin(2 * np.pi * F2 * t + PHI)


def zdd_true(t):
    return (-A1 * (2 * np.pi * F1) ** 2 * np.sin(2 * np.pi * F1 * t)
            - A2 * (2 * np.pi * F2) ** 2 * np.sin(2 * np.pi * F2 * t + PHI))


def force_true(t_kin):
    return M * (zdd_true(t_kin) + G)


def make_kin(noise=2e-4, seed=1, n=600, events=None):
    rng = np.random.default_rng(seed)
    t = 0.3 + np.arange(n) * 0.01
    zz = z_true(t) + (rng.normal(0, noise, t.size) if noise else 0.0)
    meta = {"mass": M, "events": events or []}
    return Trial(t, {"com_x": 0 * t, "com_y": 0 * t, "com_z": zz}, metadata=meta, name="kin")


def make_force(offset=OFFSET, noise=3.0, seed=2, n=7000, events=None, t0=0.0):
    rng = np.random.default_rng(seed)
    tf = t0 + np.arange(n) * 0.001
    f = force_true(tf + offset)  # force clock tf is kinematic time tf + offset
    sig = {
        "plate1_force_z": 0.6 * f + (rng.normal(0, noise, tf.size) if noise else 0.0),
        "plate2_force_z": 0.4 * f + (rng.normal(0, noise, tf.size) if noise else 0.0),
    }
    return Trial(tf, sig, metadata={"events": events or []}, name="forces")


def amplitude(t, v, f):
    """Least-squares amplitude of the tone at f (Hz) in v(t) (with a constant)."""
    X = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t), np.ones_like(t)])
    c, *_ = np.linalg.lstsq(X, v, rcond=None)
    return float(np.hypot(c[0], c[1]))


def butterworth_zero_lag_gain(f, fc, fs, order):
    """Textbook digital Butterworth (bilinear, pre-warped) magnitude, squared by the two passes."""
    r = np.tan(np.pi * f / fs) / np.tan(np.pi * fc / fs)
    return 1.0 / (1.0 + r ** (2 * order))


# ------------------------------------------------------------------ resample
def test_downsampling_filter_attenuates_a_tone_above_the_new_nyquist_by_the_stated_amount():
    fs, low, high = 1000.0, 3.0, 70.0  # 70 Hz is above the new Nyquist (50 Hz) and folds to 30 Hz
    t = np.arange(0, 4, 1 / fs)
    tr = Trial(t, {"low": np.sin(2 * np.pi * low * t), "high": np.sin(2 * np.pi * high * t)})
    new_t = 0.0037 + np.arange(390) * 0.01  # not on the old samples: the spline is exercised
    out = resample(tr, new_t)
    rec = out.metadata["resampling"]
    assert rec["filter"] == "4th-order zero-lag Butterworth low-pass at 40 Hz"
    assert rec["from_hz"] == pytest.approx(1000) and rec["to_hz"] == pytest.approx(100)
    assert rec["cutoff_hz"] == pytest.approx(0.8 * 50)
    # The stated attenuation at the new Nyquist frequency is the textbook one (-17.0 dB here).
    stated = butterworth_zero_lag_gain(50.0, 40.0, fs, 4)
    assert rec["gain_at_new_nyquist"] == pytest.approx(stated, rel=1e-6)
    assert rec["gain_at_new_nyquist_db"] == pytest.approx(20 * np.log10(stated), abs=1e-6)
    mid = (out.time > 0.5) & (out.time < 3.5)  # away from the filter's end treatment
    got_high = amplitude(out.time[mid], out["high"][mid], abs(high - 100.0))
    assert got_high == pytest.approx(butterworth_zero_lag_gain(high, 40.0, fs, 4), rel=0.02)
    assert got_high < stated  # every tone above the new Nyquist is attenuated at least as stated
    got_low = amplitude(out.time[mid], out["low"][mid], low)
    assert got_low == pytest.approx(1.0, rel=0.01)
    assert np.max(np.abs(out["low"][mid] - np.sin(2 * np.pi * low * out.time[mid]))) < 0.01


def test_upsampling_interpolates_without_a_filter():
    t = np.arange(0, 2, 0.01)
    tr = Trial(t, {"x": np.sin(2 * np.pi * 2 * t), "skate_l_contact": (t > 1.0).astype(float)})
    new_t = np.arange(0.005, 1.99, 0.001)
    out = resample(tr, new_t)
    rec = out.metadata["resampling"]
    assert rec["filter"].startswith("none") and rec["interpolation"] == "cubic"
    # Cubic spline error of a 2 Hz tone at 100 Hz: ~ (w h)^4 / 384, far below 1e-4.
    assert np.max(np.abs(out["x"] - np.sin(2 * np.pi * 2 * new_t))) < 1e-4
    lin = resample(tr, new_t, method="linear")
    # Linear interpolation error is bounded by h^2/8 max|x''| = 0.01^2/8 (4 pi)^2.
    assert np.max(np.abs(lin["x"] - np.sin(2 * np.pi * 2 * new_t))) <= 0.01**2 / 8 * (4 * np.pi) ** 2
    assert set(np.unique(out["skate_l_contact"])) == {0.0, 1.0}  # a flag stays a flag


def test_gaps_stay_gaps_and_are_not_interpolated_across():
    fs = 1000.0
    t = np.arange(0, 3, 1 / fs)
    v = np.sin(2 * np.pi * 1.5 * t)
    v[1200:1500] = np.nan  # gap 1.2 to 1.499 s
    tr = Trial(t, {"v": v})
    for new_t in (np.arange(0.0, 3.0, 0.01), np.arange(0.0, 3.0, 0.0005)):  # down and up
        out = resample(tr, new_t)
        # Between the last valid sample before the gap (1.199 s) and the first after it (1.5 s)
        # nothing is known; outside that, and within the trial, every new sample has a value.
        inside = (new_t > 1.199 + 1e-9) & (new_t < 1.5 - 1e-9)
        assert np.isnan(out["v"][inside]).all()
        assert np.isfinite(out["v"][~inside & (new_t <= t[-1])]).all()
        assert np.isnan(out["v"][new_t > t[-1] + 1e-9]).all()  # no extrapolation either
        far = ~inside & (np.abs(new_t - 1.35) > 0.15 + 0.1) & (new_t > 0.1) & (new_t < 2.9)
        assert np.max(np.abs(out["v"][far] - np.sin(2 * np.pi * 1.5 * new_t[far]))) < 1e-3
    # The filter never reaches across the gap: a step on the far side leaves this side unchanged.
    w = v.copy()
    w[1500:] += 1000.0
    a = lowpass(t, v, 40.0)
    b = lowpass(t, w, 40.0)
    assert np.array_equal(a[:1200], b[:1200])
    assert np.isnan(a[1200:1500]).all()


def test_dropped_rows_are_a_gap():
    t = np.arange(0, 2, 0.001)
    keep = (t < 0.8) | (t > 1.1)  # rows missing, not NaN: a break in the time base
    tr = Trial(t[keep], {"v": np.cos(2 * np.pi * t[keep])})
    out = resample(tr, np.arange(0, 2, 0.01))
    hole = (out.time > 0.799 + 1e-9) & (out.time < 1.101 - 1e-9)  # between the kept rows
    assert np.isnan(out["v"][hole]).all()
    assert np.isfinite(out["v"][~hole]).all()


def test_resample_refuses_an_unknown_method_and_a_jittery_time_base():
    t = np.arange(0, 1, 0.001)
    tr = Trial(t, {"v": t})
    with pytest.raises(ParameterError, match="method"):
        resample(tr, t, method="quintic")
    jitter = t + np.random.default_rng(3).uniform(-2e-4, 2e-4, t.size)
    with pytest.raises(ParameterError, match="uniform rate"):
        resample(Trial(jitter, {"v": t}), np.arange(0.01, 0.99, 0.01))


# ------------------------------------------------------------------- offsets
def test_xcorr_recovers_the_offset_within_a_millisecond():
    off = offset_from_xcorr(make_kin(), make_force(), mass=M, max_lag=1.0)
    assert isinstance(off, ClockOffset) and off.method == "xcorr"
    assert abs(off.seconds - OFFSET) < 1e-3
    # The force step is 1 ms and 0.1234 s lies 0.4 ms off the lag grid: only the parabolic
    # refinement brings the error this low (about 0.03 ms with these seeds).
    assert abs(off.seconds - OFFSET) < 2e-4
    q = off.quality
    assert q["peak_correlation"] > 0.99
    assert q["residual_relative"] < 0.1
    assert q["mass_fit_kg"] == pytest.approx(M, rel=0.01)
    assert q["force_signals"] == ["plate1_force_z", "plate2_force_z"] and q["com_signal"] == "com_z"


@pytest.mark.parametrize("offset", [-0.0567, 0.4321])
def test_xcorr_recovers_other_offsets_and_a_point_name(offset):
    off = offset_from_xcorr(make_kin(seed=5), make_force(offset=offset, seed=6, t0=0.2),
                            com="com", max_lag=1.0)  # mass from the metadata
    assert abs(off.seconds - offset) < 1e-3


def test_xcorr_works_around_gaps_in_both_sources():
    kin, force = make_kin(seed=7), make_force(seed=8)
    z = np.array(kin["com_z"])
    z[200:230] = np.nan  # 0.3 s of lost COM
    f = np.array(force["plate2_force_z"])
    f[4000:4100] = np.nan  # 0.1 s of lost force on one plate
    off = offset_from_xcorr(kin.with_signals(com_z=z), force.with_signals(plate2_force_z=f),
                            mass=M, max_lag=1.0)
    assert abs(off.seconds - OFFSET) < 1e-3
    assert off.quality["peak_correlation"] > 0.99
    # Samples near the gaps are left out (filter ends, second difference, 1/cutoff trimmed).
    assert off.quality["samples"] < 600 - 30 - 10


def test_xcorr_quality_is_low_for_a_wrong_mass_and_a_shuffled_force():
    kin, force = make_kin(), make_force()
    good = offset_from_xcorr(kin, force, mass=M, max_lag=1.0).quality
    with pytest.warns(SkatesimWarning, match="poorly determined"):
        wrong = offset_from_xcorr(kin, force, mass=1.2 * M, max_lag=1.0).quality
    # The shape still matches (a mass only scales), but the residual says the mass is wrong:
    # it is 0.2 m (z'' + g), about 0.44 of the force's SD here.
    assert wrong["residual_relative"] > 0.3 > 10 * good["residual_relative"]
    assert wrong["mass_fit_kg"] == pytest.approx(M, rel=0.01)
    rng = np.random.default_rng(4)
    total = force["plate1_force_z"] + force["plate2_force_z"]
    shuffled = Trial(force.time, {"plate1_force_z": rng.permutation(total)})
    with pytest.warns(SkatesimWarning):
        bad = offset_from_xcorr(kin, shuffled, mass=M, max_lag=1.0).quality
    assert bad["peak_correlation"] < 0.5
    assert bad["residual_relative"] > 1.0


def test_xcorr_errors_are_one_clear_line():
    kin, force = make_kin(), make_force()
    with pytest.raises(MissingSignalError, match="pelvis_z"):
        offset_from_xcorr(kin, force, mass=M, com="pelvis")
    with pytest.raises(MissingSignalError, match="plate9_force_z"):
        offset_from_xcorr(kin, force, mass=M, force=["plate9_force_z"])
    bare = Trial(kin.time, kin.signals)
    with pytest.raises(ParameterError, match="mass"):
        offset_from_xcorr(bare, force)


def test_event_offset_is_exact_and_a_missing_event_is_named():
    kin = make_kin(events=[{"label": "Start", "time": 0.5}, {"label": "Foot Strike", "time": 1.7}])
    force = make_force(events=[{"label": "Foot Strike", "time": 1.7 - OFFSET}])
    off = offset_from_event(kin, force, "Foot Strike")
    assert off.seconds == pytest.approx(OFFSET, abs=1e-12) and off.method == "event:Foot Strike"
    assert offset_from_event(kin, force, "foot strike").seconds == pytest.approx(OFFSET, abs=1e-12)
    with pytest.raises(MissingSignalError) as exc:
        offset_from_event(kin, force, "Start")
    msg = str(exc.value)
    assert "force source" in msg and "'Start'" in msg and "Foot Strike" in msg and "\n" not in msg
    # The joined trial carries the force events on the kinematic clock.
    joined, report = join(kin, force, offset=off)
    assert joined.metadata["force_events"][0]["time"] == pytest.approx(1.7, abs=1e-12)
    assert report["offset_method"] == "event:Foot Strike"


# ---------------------------------------------------------------------- join
def test_join_merged_forces_equal_the_analytic_force_at_the_kinematic_times():
    kin, force = make_kin(noise=0.0), make_force(noise=0.0)
    joined, report = join(kin, force, offset=given_offset(OFFSET))
    assert np.array_equal(joined.time, kin.time)  # kinematics cover 0.3..6.29, forces 0.12..7.12
    assert joined.columns == ["com_x", "com_y", "com_z", "plate1_force_z", "plate2_force_z"]
    total = joined["plate1_force_z"] + joined["plate2_force_z"]
    expect = force_true(joined.time)
    # The force has content at 1.3 and 2.9 Hz, where the 40 Hz anti-alias filter's gain is 1 - 1e-9.
    assert np.max(np.abs(total - expect)) < 1e-3 * M * G
    assert np.array_equal(joined["com_z"], kin["com_z"])
    assert report["offset_s"] == OFFSET and report["offset_method"] == "given"
    assert report["force_filter"] == "4th-order zero-lag Butterworth low-pass at 40 Hz"
    assert report["rate_hz"] == pytest.approx(100) and report["force_rate_hz"] == pytest.approx(1000)
    assert joined.metadata["alignment"] is report and joined.metadata["mass"] == M
    text = format_join_report(report)
    assert "+0.1234 s" in text and "40 Hz" in text


def test_join_after_xcorr_with_noise_and_at_a_given_rate():
    kin, force = make_kin(), make_force()
    off = offset_from_xcorr(kin, force, mass=M, max_lag=1.0)
    joined, report = join(kin, force, offset=off, rate=200.0)
    assert joined.sample_rate == pytest.approx(200.0)
    assert report["kin_resampling"]["filter"].startswith("none")  # 100 -> 200 Hz: interpolated
    assert report["force_resampling"]["cutoff_hz"] == pytest.approx(80.0)
    total = joined["plate1_force_z"] + joined["plate2_force_z"]
    # Seeded noise 3 N per plate at 1000 Hz, low-passed at 80 Hz: about 1.7 N SD in the sum.
    resid = total - force_true(joined.time)
    assert np.sqrt(np.mean(resid**2)) < 3.0
    assert report["offset_quality"]["peak_correlation"] > 0.99
    assert "cross-correlation" in format_join_report(report)


def test_join_keeps_force_gaps_as_gaps():
    force = make_force(noise=0.0)
    v = np.array(force["plate1_force_z"])
    v[2000:2400] = np.nan  # force clock 2.0..2.399 s = kinematic 2.1234..2.5224 s
    force = force.with_signals(plate1_force_z=v)
    joined, _ = join(make_kin(noise=0.0), force, offset=OFFSET)
    t = joined.time
    p1 = joined["plate1_force_z"]
    assert np.isnan(p1[(t > 2.1234) & (t < 2.5224)]).all()
    reach = joined.metadata["force_resampling"]["edge_reach_s"]
    far = (t < 2.1234 - reach) | (t > 2.5224 + reach)
    assert np.max(np.abs(p1[far] - 0.6 * force_true(t[far]))) < 1e-3 * M * G
    assert np.isfinite(joined["plate2_force_z"]).all()


def test_join_errors():
    kin, force = make_kin(), make_force()
    with pytest.raises(ParameterError, match="no overlap") as exc:
        join(kin, force, offset=100.0)
    assert "\n" not in str(exc.value)
    short = Trial(np.arange(5) * 0.001, {"plate1_force_z": np.ones(5)})
    with pytest.raises(TrialTooShortError, match="too short"):
        join(kin, short, offset=0.3015)  # overlaps 0.3015..0.3055 s: no kinematic sample
    clash = Trial(force.time, {"com_z": np.ones(force.n_samples)})
    with pytest.raises(TrialFormatError, match="com_z"):
        join(kin, clash, offset=OFFSET)
    with pytest.raises(ParameterError):
        join(kin, force, offset=float("nan"))


def test_join_does_not_warn_for_good_sources():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        off = offset_from_xcorr(make_kin(), make_force(), mass=M, max_lag=1.0)
        join(make_kin(), make_force(), offset=off)


# ------------------------------------------------ impulse kept: a fixture twin and a real file
def _impulse(t, f):
    ok = np.isfinite(f)
    return float(np.trapezoid(f[ok], t[ok]))


def test_join_keeps_the_impulse_of_a_made_force():
    # The low-pass keeps the mean and the spline the area: the joined force's impulse over the
    # overlap equals the analytic one, m (z'(t1) - z'(t0)) + m g (t1 - t0).
    kin = make_kin(noise=0.0)
    force = make_force(noise=0.0)
    joined, _ = join(kin, force, offset=OFFSET, rate=50.0)
    t = joined.time
    total = joined["plate1_force_z"] + joined["plate2_force_z"]

    def zd(x):
        return (A1 * 2 * np.pi * F1 * np.cos(2 * np.pi * F1 * x)
                + A2 * 2 * np.pi * F2 * np.cos(2 * np.pi * F2 * x + PHI))

    exact = M * (zd(t[-1]) - zd(t[0])) + M * G * (t[-1] - t[0])
    # Trapezoid rule on a 50 Hz grid: error ~ h^2/12 * max|F''| * T, well under 0.1 %.
    assert _impulse(t, total) == pytest.approx(exact, rel=1e-3)


@pytest.mark.real_sample("ezc3d_Qualisys.c3d", twin="test_join_keeps_the_impulse_of_a_made_force")
def test_join_keeps_the_impulse_of_a_real_force_plate_recording():
    from conftest import SHARED_SAMPLES

    from skatesim.io.c3d import read_c3d

    with warnings.catch_warnings():
        # Marker gaps (warned about) and NaN COP off the plates are the reader's report, not ours.
        warnings.simplefilter("ignore")
        rec = read_c3d(SHARED_SAMPLES / "ezc3d_Qualisys.c3d")
    kin, forces = rec.points, rec.forces
    joined, report = join(kin, forces, offset=0.0)  # one file, one clock
    assert report["force_rate_hz"] == pytest.approx(2000) and report["rate_hz"] == pytest.approx(200)
    assert report["force_filter"] == "4th-order zero-lag Butterworth low-pass at 80 Hz"
    assert joined.n_samples == kin.n_samples
    t0, t1 = joined.time[0], joined.time[-1]
    raw = forces.slice(t0, t1)
    for k in (1, 2):
        name = f"plate{k}_force_z"
        assert np.isfinite(joined[name]).all()
        # The walker's impulse on each plate (about 300 N s) survives 2000 -> 200 Hz
        # (measured: to 2e-6 of it).
        assert _impulse(joined.time, joined[name]) == pytest.approx(
            _impulse(raw.time, raw[name]), rel=1e-3)
