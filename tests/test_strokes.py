"""Tests of stroke detection (Zhu et al., Fig. 14) on constructed signals."""

import json

import numpy as np
import pytest

from skatesim.errors import MissingSignalError, ParameterError, TrialTooShortError
from skatesim.kinematics.keypoints import keypoint_columns
from skatesim.kinematics.strokes import Stroke, StrokeEvents, detect_strokes, strokes_from_signals
from skatesim.trial import Trial

FS = 150.0
DT = 1.0 / FS
T = np.arange(0, int(round(3.6 * FS)) + 1) * DT

# left knee maxima (foot-offs) at 0.5, 1.9, 3.3 s; right at 1.2, 2.6 s (period 1.4 s)
OFF_L = (0.5, 1.9, 3.3)
OFF_R = (1.2, 2.6)
DS = 0.12  # double stance: the other skate lands 0.12 s before each foot-off
PERIOD = 1.4


def knees(t=T):
    """Knee angles (rad) with maxima exactly at OFF_L / OFF_R: 1.9 +- 0.6 rad."""
    kl = 2.3 + 0.6 * np.cos(2 * np.pi * (t - OFF_L[0]) / PERIOD) - 0.6
    kr = 2.3 + 0.6 * np.cos(2 * np.pi * (t - OFF_R[0]) / PERIOD) - 0.6
    return kl, kr


def fronts(t=T):
    """Blade-front heights whose difference crosses zero 0.12 s before every foot-off."""
    first_on = OFF_L[0] - DS  # right skate lands at 0.38 s, then every 0.7 s a skate lands
    dz = 0.05 * np.sin(np.pi * (t - first_on) / (PERIOD / 2))
    return 0.02 + 0.5 * dz, 0.02 - 0.5 * dz


def detect(**kw):
    kl, kr = knees()
    zl, zr = fronts()
    return strokes_from_signals(T, kl, kr, zl, zr, **kw)


def test_recovers_foot_off_and_foot_on_times_within_one_sample():
    ev = detect()
    exp = [("l", 0.0, 0.5, True, False), ("r", 0.38, 1.2, False, False),
           ("l", 1.08, 1.9, False, False), ("r", 1.78, 2.6, False, False),
           ("l", 2.48, 3.3, False, False), ("r", 3.18, 3.6, False, True)]
    assert len(ev.strokes) == len(exp)
    for s, (side, on, off, tr_on, tr_off) in zip(ev.strokes, exp):
        assert s.side == side
        assert abs(s.t_on - on) <= DT + 1e-12
        assert abs(s.t_off - off) <= DT + 1e-12
        assert (s.truncated_on, s.truncated_off) == (tr_on, tr_off)
    assert [s for s, _ in ev.foot_off] == ["l", "r", "l", "r", "l"]
    assert sum(s.complete for s in ev.strokes) == 4
    assert ev.warnings == ()


def test_contact_flags_and_double_stance():
    ev = detect()
    ds = ev.double_stance()
    assert len(ds) == 5
    for (a, b), off in zip(ds, sorted(OFF_L + OFF_R)):
        assert abs(a - (off - DS)) <= DT + 1e-12 and abs(b - off) <= DT + 1e-12
    c = ev.contact(T)
    assert set(np.unique(c["l"])) == {0, 1} and c["l"].shape == T.shape
    # at least one skate is always on the ice; both only in double stance
    assert np.all(c["l"] + c["r"] >= 1)
    both = (c["l"] + c["r"]) == 2
    assert abs(both.sum() * DT - 5 * DS) < 5 * 2 * DT
    i = int(round(0.8 * FS))  # mid right stroke: left in the air
    assert c["l"][i] == 0 and c["r"][i] == 1
    sched = ev.switch_schedule("foot-off")
    np.testing.assert_allclose(sched.times, [0.5, 1.2, 1.9, 2.6, 3.3], atol=DT)
    assert sched.sides == ("l", "r", "l", "r", "l", "r")


def test_to_dict_is_json_friendly():
    d = detect().to_dict()
    text = json.dumps(d)
    back = json.loads(text)
    assert back["strokes"][0]["side"] == "l" and back["strokes"][0]["truncated_on"] is True
    assert back["parameters"]["ds_max"] == pytest.approx(0.2)
    assert len(back["double_stance"]) == 5


def test_foot_on_search_respects_the_double_stance_bounds():
    kl, kr = knees()
    # level blades everywhere except dips in |dz|: the deepest is 0.30 s before the
    # left foot-off at 1.9 s (outside ds_max), another one 0.03 s before it
    # (inside ds_min, nearly as deep); the shallow one 0.10 s before is the only
    # one in the default window
    dz = np.full(T.shape, 0.05)
    for tc, depth in ((1.9 - 0.30, 0.05), (1.9 - 0.03, 0.045), (1.9 - 0.10, 0.03)):
        dz -= depth * np.exp(-(((T - tc) / 0.01) ** 2))
    ev = strokes_from_signals(T, kl, kr, dz, np.zeros_like(T))
    on_r = [t for s, t, _ in ev.foot_on if s == "r"]
    assert any(abs(t - 1.8) <= DT for t in on_r)
    # a wider window finds the deeper dip
    ev2 = strokes_from_signals(T, kl, kr, dz, np.zeros_like(T), ds_min=0.02, ds_max=0.35)
    on_r2 = [t for s, t, _ in ev2.foot_on if s == "r"]
    assert any(abs(t - 1.6) <= DT for t in on_r2) and not any(abs(t - 1.8) <= DT for t in on_r2)
    for s, t_on, _ in ev.foot_on:
        offs = [t for side, t in ev.foot_off if side != s and t > t_on]
        assert 1 / 15 - 1e-9 <= min(offs) - t_on <= 0.2 + 1e-9


def test_start_in_double_stance_is_truncated_for_both_skates():
    # cut the trial so it starts at 0.42 s: the right skate landed at 0.38 s
    keep = T >= 0.42 - 1e-9
    kl, kr = knees()
    zl, zr = fronts()
    ev = strokes_from_signals(T[keep], kl[keep], kr[keep], zl[keep], zr[keep])
    first_l, first_r = ev.strokes[0], ev.strokes[1]
    assert first_l.side == "l" and first_l.truncated_on and abs(first_l.t_off - 0.5) <= DT
    assert first_r.side == "r" and first_r.truncated_on and first_r.t_on == pytest.approx(T[keep][0])


def test_same_side_maxima_are_merged_with_a_warning():
    kl, kr = knees()
    zl, zr = fronts()
    # hide the right push-off at 1.2 s: the left knee then has two maxima in a row
    kr = np.where(np.abs(T - 1.2) < 0.5, kr.min(), kr)
    kr = np.minimum(kr, np.where(T < 1.9, kr.min(), kr))
    ev = strokes_from_signals(T, kl, kr, zl, zr)
    assert any("two successive left knee maxima" in w for w in ev.warnings)
    sides = [s.side for s in ev.strokes]
    assert all(a != b for a, b in zip(sides, sides[1:]))


def test_no_push_off_is_a_too_short_trial():
    t = np.arange(0, 0.4, DT)
    rising = 1.5 + 0.5 * t  # knee extending through the whole clip: no maximum
    with pytest.raises(TrialTooShortError, match="no complete push-off"):
        strokes_from_signals(t, rising, rising, np.zeros_like(t), np.zeros_like(t))


def test_parameter_errors():
    kl, kr = knees()
    zl, zr = fronts()
    with pytest.raises(ParameterError, match="ds_min"):
        strokes_from_signals(T, kl, kr, zl, zr, ds_min=0.3, ds_max=0.2)
    with pytest.raises(ParameterError, match="shape"):
        strokes_from_signals(T, kl[:-1], kr, zl, zr)
    with pytest.raises(ParameterError, match="prominence"):
        strokes_from_signals(T, kl, kr, zl, zr, prominence=0)


def test_foot_offs_closer_than_ds_min_keep_one_with_a_warning():
    """Two knee maxima of the two legs 0.03 s apart leave no time for a landing: one is dropped."""
    t = np.arange(0, 1.0, DT)
    kl = 2.0 - 4.0 * (t - 0.50) ** 2
    kr = 2.0 - 4.0 * (t - 0.53) ** 2
    ev = strokes_from_signals(t, kl, kr, np.zeros_like(t), np.zeros_like(t))
    assert len(ev.foot_off) == 1
    assert any("closer than ds_min" in w for w in ev.warnings)
    # the one nearer the trial's end (the right, at 0.53 s) goes
    assert ev.foot_off[0][0] == "l"


def test_refined_events_follow_the_blade_heights():
    """Lift-off and landing from the blade heights, between samples; the knee alone is late."""
    t = np.arange(0, 2.0, DT)
    t_lift, t_land = 1.0, 0.88  # left lifts at 1.0 s; right lands at 0.88 s (0.12 s double stance)
    zl = np.where(t > t_lift, 8.0 * (t - t_lift) ** 2, 0.0)  # quadratic onset (16 m/s²), m
    zr = np.where(t < t_land, 8.0 * (t_land - t) ** 2, 0.0)
    kl = 2.0 - 3.0 * (t - (t_lift + 0.03)) ** 2          # knee peaks 30 ms after lift-off
    kr = 1.5 + 0.0 * t
    ev = strokes_from_signals(t, kl, kr, zl, zr, contact_tol=0.002)
    (side, off), = ev.foot_off
    assert side == "l" and abs(off - t_lift) < 0.25 * DT
    assert abs(ev.foot_on[0][1] - t_land) < 0.25 * DT
    # with the default 5 mm contact level the extrapolation is capped at two samples
    ev5 = strokes_from_signals(t, kl, kr, zl, zr)
    assert abs(ev5.foot_off[0][1] - t_lift) <= DT + 1e-12
    assert abs(ev5.foot_on[0][1] - t_land) <= DT + 1e-12
    raw = strokes_from_signals(t, kl, kr, zl, zr, refine=False)
    assert abs(raw.foot_off[0][1] - (t_lift + 0.03)) < DT


def _leg_trial():
    """Trial whose hip/knee/ankle keypoints produce the knee angles of knees()."""
    kl, kr = knees()
    zl, zr = fronts()
    sig = {}
    for side, k, z, y in (("l", kl, zl, 0.1), ("r", kr, zr, -0.1)):
        # thigh straight up from the knee, shank at angle k from the thigh, in the x-z plane
        knee = np.stack([np.zeros_like(T), np.full_like(T, y), np.full_like(T, 0.5)], axis=1)
        hip = knee + [0.0, 0.0, 0.45]
        ankle = knee + 0.42 * np.stack([np.sin(k), 0 * k, np.cos(k)], axis=1)
        front = np.stack([np.full_like(T, 0.2), np.full_like(T, y), z], axis=1)
        for name, arr in (("hip", hip), ("knee", knee), ("ankle", ankle), ("blade_front", front)):
            for a, col in enumerate(keypoint_columns(f"{side}_{name}")):
                sig[col] = arr[:, a]
    return Trial(T, sig, name="legs")


def test_detect_strokes_from_a_keypoint_trial():
    ev = detect_strokes(_leg_trial())
    ref = detect()
    assert isinstance(ev, StrokeEvents)
    assert [(s.side, s.truncated_on, s.truncated_off) for s in ev.strokes] == \
        [(s.side, s.truncated_on, s.truncated_off) for s in ref.strokes]
    for a, b in zip(ev.strokes, ref.strokes):
        assert abs(a.t_on - b.t_on) <= DT + 1e-12 and abs(a.t_off - b.t_off) <= DT + 1e-12
    tr = Trial(T, {"l_knee_x": np.zeros_like(T)})
    with pytest.raises(MissingSignalError, match="r_blade_front"):
        detect_strokes(tr)


def test_stroke_dataclass():
    s = Stroke("r", 1.0, 1.75)
    assert s.duration == pytest.approx(0.75) and s.complete
    with pytest.raises(Exception):
        s.t_on = 0.0  # frozen


def test_a_glide_bump_of_the_knee_is_not_a_push_off():
    """A prominent knee maximum at 110 deg (glide) is not a foot-off when the push-offs reach 165 deg."""
    t = np.arange(0, 2.0, DT)
    push = np.radians(165.0) - 8.0 * (t - 1.2) ** 2           # push-off maximum at 1.2 s
    bump = np.radians(110.0) - 30.0 * (t - 0.5) ** 2           # glide bump at 0.5 s, prominent
    kl = np.maximum(push, bump)
    kr = np.full_like(t, 1.5)
    ev = strokes_from_signals(t, kl, kr, np.zeros_like(t), np.zeros_like(t), refine=False)
    assert [round(tt, 6) for _, tt in ev.foot_off] == [round(t[np.argmax(push)], 6)]
    assert any("glide movements" in w for w in ev.warnings)


def test_strokes_from_contact_flags():
    t = np.arange(10) * 0.1
    cl = np.array([1, 1, 1, 1, 0, 0, 0, 0, 1, 1])
    cr = np.array([0, 0, 1, 1, 1, 1, 1, 1, 1, 0])
    ev = StrokeEvents.from_contact(t, cl, cr)
    got = [(s.side, round(s.t_on, 9), round(s.t_off, 9), s.truncated_on, s.truncated_off) for s in ev.strokes]
    assert got == [("l", 0.0, 0.3, True, False), ("r", 0.2, 0.8, False, False), ("l", 0.8, 0.9, False, True)]
    np.testing.assert_array_equal(ev.contact(t)["r"], cr)
    np.testing.assert_allclose(ev.double_stance(), [(0.2, 0.3)])  # touching at 0.8 s is no overlap
