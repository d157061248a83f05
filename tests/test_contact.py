"""Tests of the active-skate switch detection."""

import numpy as np
import pytest
from scipy.optimize import brentq

from skatesim.errors import MissingSignalError, SkatesimError, TrialTooShortError
from skatesim.kinematics.contact import (
    SwitchSchedule,
    detect_switches,
    switches_from_contact,
    switches_from_equal_force,
    switches_from_force_drop,
    switches_from_kinematics,
)
from skatesim.trial import Trial

DT = 0.01
T = np.round(np.arange(0.0, 3.5 + 1e-9, DT), 10)

# stance intervals with double stance; edges at half-sample instants so that the
# "half way between samples" switch times are exact
STANCE_L = [(-1.0, 0.995), (1.795, 2.795)]
STANCE_R = [(0.895, 1.895), (2.695, 9.0)]


def _flags(t, intervals):
    f = np.zeros(t.size)
    for a, b in intervals:
        f[(t > a) & (t < b)] = 1.0
    return f


def _assert_alternating(s):
    assert all(a != b for a, b in zip(s.sides, s.sides[1:]))
    assert len(s.sides) == s.n_switches + 1


# ----------------------------------------------------------------- schedule object
def test_schedule_active_at_and_segments():
    s = SwitchSchedule(np.array([1.0, 2.0]), ("r", "l", "r"), 0.0, 3.0, "manual")
    act = s.active_at([-1.0, 0.0, 0.999999, 1.0, 1.000001, 2.0, 3.0, 5.0])
    assert act.dtype == np.dtype("<U1")
    assert act.tolist() == ["r", "r", "r", "l", "l", "r", "r", "r"]
    assert s.active_at(np.full((2, 3), 1.5)).shape == (2, 3)
    assert s.active_at(1.0) == "l"
    assert s.segments() == [(0.0, 1.0, "r"), (1.0, 2.0, "l"), (2.0, 3.0, "r")]
    np.testing.assert_array_equal(s.breaks, [0.0, 1.0, 2.0, 3.0])


def test_schedule_validation():
    with pytest.raises(SkatesimError, match="alternate"):
        SwitchSchedule(np.array([1.0]), ("l", "l"), 0.0, 2.0, "x")
    with pytest.raises(SkatesimError, match="sides"):
        SwitchSchedule(np.array([1.0]), ("l",), 0.0, 2.0, "x")
    with pytest.raises(SkatesimError, match="increasing"):
        SwitchSchedule(np.array([1.0, 0.5]), ("l", "r", "l"), 0.0, 2.0, "x")
    with pytest.raises(SkatesimError, match="outside"):
        SwitchSchedule(np.array([3.0]), ("l", "r"), 0.0, 2.0, "x")


# ----------------------------------------------------------------- contact flags
def test_contact_rules_known_double_stance():
    cl, cr = _flags(T, STANCE_L), _flags(T, STANCE_R)
    lift = switches_from_contact(T, cl, cr)
    np.testing.assert_allclose(lift.times, [0.995, 1.895, 2.795], atol=1e-12)
    assert lift.sides == ("l", "r", "l", "r")
    assert lift.method == "contact (lift-off)"
    td = switches_from_contact(T, cl, cr, rule="touchdown")
    np.testing.assert_allclose(td.times, [0.895, 1.795, 2.695], atol=1e-12)
    assert td.sides == ("l", "r", "l", "r")
    mid = switches_from_contact(T, cl, cr, rule="midpoint")
    np.testing.assert_allclose(mid.times, [0.945, 1.845, 2.745], atol=1e-12)
    for s in (lift, td, mid):
        _assert_alternating(s)
        assert s.t_start == 0.0 and s.t_end == pytest.approx(3.5)
    # the active skate is always on the ice, except nowhere here (no flight)
    act = lift.active_at(T)
    assert np.all(np.where(act == "l", cl, cr) == 1)


def test_contact_flight_keeps_previous_side_until_landing():
    cl = _flags(T, [(-1, 0.995), (2.095, 9)])
    cr = _flags(T, [(1.095, 1.995)])  # flight 0.995..1.095 and 1.995..2.095
    for rule in ("liftoff", "touchdown", "midpoint"):
        s = switches_from_contact(T, cl, cr, rule=rule)
        np.testing.assert_allclose(s.times, [1.095, 2.095], atol=1e-12)
        assert s.sides == ("l", "r", "l")
        assert s.active_at(1.05) == "l"


def test_contact_dropout_and_short_touch():
    cl, cr = _flags(T, STANCE_L), _flags(T, STANCE_R)
    cl[40:43] = 0.0  # flag drop-out during a single-stance phase: no switch
    assert switches_from_contact(T, cl, cr).n_switches == 3
    cr2 = cr.copy()
    cr2[50:55] = 1.0  # right skate brushes the ice during the left stroke
    assert switches_from_contact(T, cl, cr2).n_switches == 3  # lift-off rule ignores it
    td = switches_from_contact(T, cl, cr2, rule="touchdown")
    assert td.n_switches == 5
    np.testing.assert_allclose(td.times[:2], [0.495, 0.545], atol=1e-12)
    _assert_alternating(td)


def test_contact_initial_double_stance():
    cl = _flags(T, [(-1, 9)])
    cr = _flags(T, [(-1, 0.295)])  # both on at t0, right lifts first
    lift = switches_from_contact(T, cl, cr)
    assert lift.sides == ("r", "l") and lift.times == pytest.approx([0.295])
    td = switches_from_contact(T, cl, cr, rule="touchdown")
    assert td.sides == ("l",) and td.n_switches == 0
    mid = switches_from_contact(T, cl, cr, rule="midpoint")
    assert mid.times == pytest.approx([0.5 * (0.0 + 0.295)])


def test_contact_errors():
    cl, cr = _flags(T, STANCE_L), _flags(T, STANCE_R)
    with pytest.raises(SkatesimError, match="rule"):
        switches_from_contact(T, cl, cr, rule="first")
    bad = cl.copy()
    bad[3] = np.nan
    with pytest.raises(SkatesimError, match="NaN"):
        switches_from_contact(T, bad, cr)
    with pytest.raises(SkatesimError, match="ever 1"):
        switches_from_contact(T, np.zeros_like(T), np.zeros_like(T))
    with pytest.raises(SkatesimError, match="shape"):
        switches_from_contact(T, cl[:-1], cr)


# ----------------------------------------------------------------- forces
D = 1.2  # stroke (stance) duration, s


def _bump(t, start, peak, dur=D):
    s = (t - start) / dur
    return np.where((s >= 0) & (s <= 1), peak * np.sin(np.pi * np.clip(s, 0, 1)) ** 2, 0.0)


def _forces(t, starts_l, starts_r, peak_l=900.0, peak_r=1000.0):
    fl = sum(_bump(t, a, peak_l) for a in starts_l)
    fr = sum(_bump(t, a, peak_r) for a in starts_r)
    return fl, fr


def test_force_drop_known_instants():
    t = np.round(np.arange(0.3, 4.0, DT), 10)
    fl, fr = _forces(t, [0.0, 1.6, 3.2], [0.8, 2.4])
    s = switches_from_force_drop(t, fl, fr, threshold=0.2)
    # sin^2 falls through 0.2 at s = 1 - asin(sqrt(0.2))/pi of each stroke
    u = D * (1 - np.arcsin(np.sqrt(0.2)) / np.pi)
    expected = [0.0 + u, 0.8 + u, 1.6 + u, 2.4 + u]
    np.testing.assert_allclose(s.times, expected, atol=2e-3)
    assert s.sides == ("l", "r", "l", "r", "l")
    assert s.method == "force drop"
    # threshold 0.4: the old skate drops through 0.4*peak before the new one
    # carries that much, so the switch waits for the new skate's rise
    s4 = switches_from_force_drop(t, fl, fr, threshold=0.4)
    rise_r = 0.8 + D * np.arcsin(np.sqrt(0.4 * 900 / 1000)) / np.pi
    rise_l = 1.6 + D * np.arcsin(np.sqrt(0.4 * 1000 / 900)) / np.pi
    np.testing.assert_allclose(s4.times[:2], [rise_r, rise_l], atol=2e-3)


def test_force_drop_waits_for_the_other_skate_to_carry_load():
    # short overlap: when the left drops below 0.2*900 N the right carries < 180 N
    t = np.round(np.arange(0.3, 2.3, DT), 10)
    fl, fr = _forces(t, [0.0], [1.05])
    s = switches_from_force_drop(t, fl, fr)
    # right rises through 180 N: 1000 sin^2(pi (t-1.05)/D) = 180
    expected = 1.05 + D * np.arcsin(np.sqrt(0.18)) / np.pi
    assert s.times == pytest.approx([expected], abs=2e-3)
    # NaN (not measured while off the ice) counts as 0 N
    fl_nan = np.where(fl > 0, fl, np.nan)
    s2 = switches_from_force_drop(t, fl_nan, fr)
    np.testing.assert_allclose(s2.times, s.times)


def test_force_drop_ignores_mid_stroke_dip():
    t = np.round(np.arange(0.3, 4.0, DT), 10)
    fl, fr = _forces(t, [0.0, 1.6, 3.2], [0.8, 2.4])
    # the "small force drop" in mid-stroke (Schwab et al., section 5)
    def dip(x, starts):
        out = np.ones_like(x)
        for a in starts:
            out -= 0.3 * np.exp(-(((x - a - 0.5 * D) / 0.08) ** 2))
        return out

    s = switches_from_force_drop(t, fl * dip(t, [0.0, 1.6, 3.2]), fr * dip(t, [0.8, 2.4]))
    assert s.n_switches == 4


def test_equal_force_known_instants():
    t = np.round(np.arange(0.3, 4.0, DT), 10)
    fl, fr = _forces(t, [0.0, 1.6, 3.2], [0.8, 2.4], peak_l=1000.0, peak_r=1000.0)
    s = switches_from_equal_force(t, fl, fr)
    # equal peaks: crossings in the middle of each 0.4 s overlap
    np.testing.assert_allclose(s.times, [1.0, 1.8, 2.6, 3.4], atol=1e-3)
    assert s.sides == ("l", "r", "l", "r", "l")
    # unequal peaks: crossing from an independent root finder
    fl, fr = _forces(t, [0.0, 1.6, 3.2], [0.8, 2.4], peak_l=800.0, peak_r=1100.0)
    s = switches_from_equal_force(t, fl, fr)
    g = lambda x: 800.0 * np.sin(np.pi * x / D) ** 2 - 1100.0 * np.sin(np.pi * (x - 0.8) / D) ** 2
    assert s.times[0] == pytest.approx(brentq(g, 0.81, 1.19), abs=1e-3)
    # force drop (Schwab et al.) switches later than equal force (van der Kruk et al.)
    assert np.all(switches_from_force_drop(t, fl, fr).times > s.times)


def test_equal_force_is_robust_to_noise_chatter():
    t = np.round(np.arange(0.3, 4.0, 0.001), 10)  # 1 kHz force data
    fl, fr = _forces(t, [0.0, 1.6, 3.2], [0.8, 2.4], peak_l=1000.0, peak_r=1000.0)
    rng = np.random.default_rng(3)
    s = switches_from_equal_force(t, fl + 5 * rng.standard_normal(t.size), fr + 5 * rng.standard_normal(t.size))
    assert s.n_switches == 4
    np.testing.assert_allclose(s.times, [1.0, 1.8, 2.6, 3.4], atol=5e-3)


# ----------------------------------------------------------------- kinematics
def _lateral(t, t_max_l, period=1.4):
    lat_l = 0.3 + 0.25 * np.cos(2 * np.pi * (t - t_max_l) / period)
    lat_r = 0.3 + 0.25 * np.cos(2 * np.pi * (t - t_max_l - period / 2) / period)
    return lat_l, lat_r


def test_kinematic_switch_at_lateral_maxima():
    t = np.round(np.arange(0.0, 3.5, DT), 10)
    lat_l, lat_r = _lateral(t, 0.503)  # maxima off the sample grid
    s = switches_from_kinematics(t, lat_l, lat_r)
    np.testing.assert_allclose(s.times, [0.503, 1.203, 1.903, 2.603, 3.303], atol=2e-4)
    assert s.sides == ("l", "r", "l", "r", "l", "r")
    assert s.method == "kinematic"


def test_kinematic_ignores_spurious_maxima():
    t = np.round(np.arange(0.0, 3.5, DT), 10)
    lat_l, lat_r = _lateral(t, 0.503)
    # small wiggle in the left recovery (low prominence)
    lat_l = lat_l + 0.03 * np.exp(-(((t - 1.2) / 0.05) ** 2))
    # larger bump of the right skate 0.1 s after a real left maximum (too close)
    lat_r = lat_r + 0.15 * np.exp(-(((t - 1.99) / 0.04) ** 2))
    s = switches_from_kinematics(t, lat_l, lat_r)
    np.testing.assert_allclose(s.times, [0.503, 1.203, 1.903, 2.603, 3.303], atol=2e-3)
    _assert_alternating(s)


# ----------------------------------------------------------------- trial dispatcher
def _trial(t, **signals):
    return Trial(t, signals, name="synthetic")


def test_detect_switches_auto_precedence_and_methods():
    t = np.round(np.arange(0.3, 4.0, DT), 10)
    cl, cr = _flags(t, [(-1, 1.195), (1.995, 2.795), (3.595, 9)]), _flags(t, [(0.795, 1.995), (2.395, 3.595)])
    fl, fr = _forces(t, [0.0, 1.6, 3.2], [0.8, 2.4])
    lat_l, lat_r = _lateral(t, 0.503)
    body = 0.1 * np.sin(t)
    all_sig = dict(
        skate_l_contact=cl, skate_r_contact=cr, skate_l_normal=fl, skate_r_normal=fr,
        body_y=body, skate_l_y=body + lat_l, skate_r_y=body - lat_r,
    )
    tr = _trial(t, **all_sig)
    assert detect_switches(tr).method == "contact (lift-off)"
    assert detect_switches(tr, "contact-touchdown").method == "contact (touchdown)"
    assert detect_switches(tr, "contact-midpoint").method == "contact (midpoint)"
    assert detect_switches(tr, "equal-force").method == "equal force"
    no_contact = {k: v for k, v in all_sig.items() if "contact" not in k}
    assert detect_switches(_trial(t, **no_contact)).method == "force drop"
    kin_only = {k: v for k, v in no_contact.items() if "normal" not in k}
    s = detect_switches(_trial(t, **kin_only))
    assert s.method == "kinematic"
    np.testing.assert_allclose(s.times, [0.503, 1.203, 1.903, 2.603, 3.303], atol=2e-4)
    # options are passed through
    s2 = detect_switches(_trial(t, **no_contact), "force-drop", threshold=0.4)
    assert np.all(s2.times > detect_switches(_trial(t, **no_contact)).times)


def test_detect_switches_errors():
    t = np.round(np.arange(0.0, 3.5, DT), 10)
    lat_l, lat_r = _lateral(t, 0.503)
    tr = _trial(t, body_y=np.zeros_like(t), skate_l_y=lat_l, skate_r_y=-lat_r)
    with pytest.raises(MissingSignalError, match="skate_l_normal, skate_r_normal"):
        detect_switches(tr, "force-drop")
    with pytest.raises(MissingSignalError, match="skate_l_contact"):
        detect_switches(tr, "contact")
    with pytest.raises(SkatesimError, match="unknown switch method"):
        detect_switches(tr, "magic")
    with pytest.raises(MissingSignalError, match="cannot detect"):
        detect_switches(_trial(t, body_x=t))
    short = tr.slice(0.0, 0.9)
    with pytest.raises(TrialTooShortError, match=r"at least 2 skate switches; found 1 in 0\.9 s"):
        detect_switches(short)
