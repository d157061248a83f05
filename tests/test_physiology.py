"""Tests of the physiology limits of Schwab et al. appendix 8.6 (eqs. 28-29)."""

import math

import numpy as np
import pandas as pd
import pytest

from skatesim.errors import MissingSignalError, ParameterError
from skatesim.physiology import (
    DEFAULT_CURVATURE,
    ForceVelocity,
    Limits,
    check_limits,
    force_at,
    max_power_at,
    optimal_velocity,
    stroke_power,
    stroke_series,
)

T = np.linspace(0.0, 1.0, 101)


def one_stroke(F=500.0, u=0.3, complete=True, exact=None):
    """Left stroke on [0, 1] s: v = 0.1 + 0.3 t^2, F_T constant -> eq. 29 P = F 0.6 t."""
    v = 0.1 + 0.3 * T**2
    df = pd.DataFrame({
        "time": T, "active": ["l"] * T.size,
        "skate_l_u": np.full(T.size, u), "skate_l_v": v,
        "skate_r_u": np.full(T.size, 0.1), "skate_r_v": np.full(T.size, 0.1),
        "skate_l_force_lateral": np.full(T.size, F), "skate_r_force_lateral": np.zeros(T.size),
        "skate_l_leg_power": F * 0.6 * T if exact is None else exact, "skate_r_leg_power": np.zeros(T.size),
    })
    strokes = [{"side": "l", "t_start": 0.0, "t_end": 1.0, "duration": 1.0, "complete": complete,
                "power_avg": 150.0}]
    return df, strokes


# ------------------------------------------------------------------ eq. 29 and eq. 28
def test_eq29_constructed_force_and_extension():
    df, strokes = one_stroke()
    s = stroke_series(df, strokes[0])
    np.testing.assert_allclose(s["v_dot"], 0.6 * T, atol=1e-12)
    np.testing.assert_allclose(s["power_eq29"], 500.0 * 0.6 * T, atol=1e-9)
    row = stroke_power(df, strokes)[0]
    assert row["eq29_power_peak"] == pytest.approx(300.0)
    assert row["eq29_t_peak"] == pytest.approx(1.0)
    assert row["eq29_extension_velocity_at_peak"] == pytest.approx(0.6)
    assert row["extension_velocity_max"] == pytest.approx(0.6)


def test_eq28_average_of_linear_power_is_exact():
    df, strokes = one_stroke()
    row = stroke_power(df, strokes)[0]
    # (1/1 s) * integral of 300 t dt over [0, 1] = 150 W; work 150 J.
    assert row["t_stroke"] == pytest.approx(1.0)
    assert row["eq29_power_avg"] == pytest.approx(150.0, rel=1e-12)
    assert row["eq29_work"] == pytest.approx(150.0, rel=1e-12)
    assert row["exact_power_avg"] == pytest.approx(150.0, rel=1e-12)
    assert row["model_power_avg"] == 150.0


def test_eq28_average_of_known_integral():
    # Exact column P = 1000 sin(pi t): integral 2000/pi J over 1 s.
    df, strokes = one_stroke(exact=1000.0 * np.sin(np.pi * T))
    row = stroke_power(df, strokes)[0]
    assert row["exact_power_avg"] == pytest.approx(2000.0 / np.pi, rel=1e-4)
    assert row["exact_power_peak"] == pytest.approx(1000.0)
    assert row["exact_t_peak"] == pytest.approx(0.5)
    assert row["exact_extension_velocity_at_peak"] == pytest.approx(0.3)


def test_stroke_uses_only_active_samples_of_its_side():
    t = np.linspace(0.0, 2.0, 201)
    active = np.where(t < 1.0, "l", "r")
    tau = np.where(t < 1.0, t, t - 1.0)
    v = 0.1 + 0.3 * tau**2               # jumps back at the switch, like a new input piece
    df = pd.DataFrame({"time": t, "active": active, "skate_l_u": 0 * t, "skate_l_v": v, "skate_r_u": 0 * t, "skate_r_v": v,
                       "skate_l_force_lateral": np.where(active == "l", 500.0, 0.0),
                       "skate_r_force_lateral": np.where(active == "r", 500.0, 0.0),
                       "skate_l_leg_power": 0 * t, "skate_r_leg_power": 0 * t})
    strokes = [{"side": "l", "t_start": 0.0, "t_end": 1.0, "complete": True},
               {"side": "r", "t_start": 1.0, "t_end": 2.0, "complete": True}]
    rows = stroke_power(df, strokes)
    assert [r["n_samples"] for r in rows] == [100, 101]
    # Left: samples 0..0.99 s; P = 300 t exactly (the jump at 1 s does not enter).
    assert rows[0]["eq29_power_peak"] == pytest.approx(300 * 0.99)
    assert rows[0]["eq29_power_avg"] == pytest.approx(300 * 0.99 / 2)
    assert rows[1]["eq29_power_avg"] == pytest.approx(150.0)
    assert rows[0]["leg_extension_max"] == pytest.approx(0.1 + 0.3 * 0.99**2)


def test_missing_column_is_named():
    df, strokes = one_stroke()
    with pytest.raises(MissingSignalError, match="skate_l_v"):
        stroke_power(df.drop(columns="skate_l_v"), strokes)


# ------------------------------------------------------------------ force-velocity
FV = ForceVelocity(f0=2000.0, vmax=3.0)


def test_hill_relation_zero_power_at_ends_and_analytic_optimum():
    assert max_power_at(0.0, FV) == 0.0
    assert max_power_at(FV.vmax, FV) == 0.0
    assert max_power_at(-0.5, FV) == 0.0 and max_power_at(4.0, FV) == 0.0
    a, b = DEFAULT_CURVATURE * FV.f0, DEFAULT_CURVATURE * FV.vmax
    v_opt = b * (math.sqrt(1 + FV.f0 / a) - 1)
    assert optimal_velocity(FV) == pytest.approx(v_opt)
    v = np.linspace(0, FV.vmax, 30001)
    p = max_power_at(v, FV)
    assert v[np.argmax(p)] == pytest.approx(v_opt, abs=2e-4)
    assert max_power_at(v_opt, FV) == pytest.approx(p.max(), rel=1e-8)
    assert max_power_at(v_opt, Limits(power_max=FV)) == max_power_at(v_opt, FV)


def test_hill_hyperbola_holds():
    v = np.linspace(0.01, 2.99, 50)
    F = force_at(v, FV)
    np.testing.assert_allclose((F + FV.a) * (v + FV.b), (FV.f0 + FV.a) * FV.b, rtol=1e-12)
    assert force_at(0.0, FV) == pytest.approx(FV.f0)
    assert force_at(FV.vmax, FV) == pytest.approx(0.0, abs=1e-9)


def test_linear_relation():
    fv = ForceVelocity(f0=2000.0, vmax=3.0, relation="linear")
    assert optimal_velocity(fv) == pytest.approx(1.5)
    assert max_power_at(1.5, fv) == pytest.approx(2000 * 3 / 4)


@pytest.mark.parametrize("kw", [dict(f0=-1, vmax=3), dict(f0=1000, vmax=0), dict(f0=1000, vmax=3, curvature=0),
                                dict(f0=1000, vmax=3, relation="cubic")])
def test_bad_force_velocity_raises(kw):
    with pytest.raises(ParameterError):
        ForceVelocity(**kw)


def test_limits_from_options():
    lim = Limits.from_options(leg_length=0.9, power_avg_max=300, f0=2000, vmax=3)
    assert lim.power_max == ForceVelocity(2000.0, 3.0, DEFAULT_CURVATURE, "hill")
    assert Limits.from_options() == Limits()
    with pytest.raises(ParameterError, match="vmax"):
        Limits.from_options(f0=2000)
    with pytest.raises(ParameterError):
        Limits.from_options(curvature=0.3)
    with pytest.raises(ParameterError):
        Limits(leg_length=-0.9)
    with pytest.raises(ParameterError):
        max_power_at(1.0, Limits())


# ------------------------------------------------------------------ checks
def test_no_limits_no_warnings_and_not_checked_notes():
    df, strokes = one_stroke(F=1e5)
    report, warnings = check_limits(df, strokes, Limits())
    assert warnings == []
    assert "not checked: no leg length given" in report["not_checked"]
    assert report["checks"]["leg_length"] == {"checked": False, "note": "not checked: no leg length given"}
    assert not report["checks"]["power_max"]["checked"]
    assert not report["checks"]["power_avg"]["checked"]
    assert report["limits"]["leg_length"]["value"] is None


def test_leg_length_warning_exactly_when_exceeded():
    df, strokes = one_stroke(u=0.3)       # max sqrt(u^2 + v^2) = sqrt(0.09 + 0.16) = 0.5 m at t = 1 s
    _, w = check_limits(df, strokes, Limits(leg_length=0.5))
    assert w == []
    report, w = check_limits(df, strokes, Limits(leg_length=0.49))
    assert len(w) == 1 and "0.500 m" in w[0] and "t = 1.000 s" in w[0] and "0.490 m" in w[0]
    assert "stroke 0" in w[0] and "left" in w[0]
    c = report["checks"]["leg_length"]
    assert not c["passed"] and c["worst"] == pytest.approx(0.5) and c["t_worst"] == 1.0


def test_leg_length_random_limits_seeded():
    rng = np.random.default_rng(0)
    df, strokes = one_stroke(u=0.3)
    ext = float(np.max(np.hypot(0.3, 0.1 + 0.3 * T**2)))
    for L in ext + rng.uniform(-0.05, 0.05, 20):
        _, w = check_limits(df, strokes, Limits(leg_length=L))
        assert (len(w) == 1) == (ext > L)


def test_swinging_leg_extension_is_checked_too():
    df, strokes = one_stroke(u=0.0)       # active leg max 0.4 m
    df["skate_r_u"] = 0.6                       # swinging leg sqrt(0.36 + 0.01) = 0.608 m
    _, w = check_limits(df, strokes, Limits(leg_length=0.5))
    assert len(w) == 1 and "right leg (swinging)" in w[0] and "0.608 m" in w[0]


def test_power_max_warning_exactly_when_exceeded():
    # Linear relation: F_T = 500 N against F(v) = F0 (1 - v/3) at v up to 0.6 m/s;
    # crossing at F0 = 500 / 0.8 = 625 N, worst at the last sample (P = 300 W).
    df, strokes = one_stroke(F=500.0)
    _, w = check_limits(df, strokes, Limits(power_max=ForceVelocity(630.0, 3.0, relation="linear")))
    assert w == []
    report, w = check_limits(df, strokes, Limits(power_max=ForceVelocity(620.0, 3.0, relation="linear")))
    assert len(w) == 1
    c = report["checks"]["power_max"]
    assert c["t_worst"] == pytest.approx(1.0)
    assert c["worst_power"] == pytest.approx(300.0)
    assert c["worst_limit"] == pytest.approx(620 * 0.6 * 0.8)
    assert c["worst_extension_velocity"] == pytest.approx(0.6)
    assert "300 W" in w[0] and "t = 1.000 s" in w[0] and "0.600 m/s" in w[0]


def test_power_max_hill_worst_sample_is_largest_excess():
    df, strokes = one_stroke(F=500.0)
    fv = ForceVelocity(f0=600.0, vmax=1.0)
    report, w = check_limits(df, strokes, Limits(power_max=fv))
    excess = 300 * T - max_power_at(0.6 * T, fv)
    assert len(w) == 1
    assert report["checks"]["power_max"]["t_worst"] == pytest.approx(T[np.argmax(excess)])
    assert report["checks"]["power_max"]["samples_over"] == int(np.count_nonzero(excess > 1e-9))
    # Strong leg: no warning.
    _, w = check_limits(df, strokes, Limits(power_max=ForceVelocity(f0=5000.0, vmax=5.0)))
    assert w == []


def test_power_avg_warning_exactly_when_exceeded():
    df, strokes = one_stroke()            # eq. 28: 150 W
    _, w = check_limits(df, strokes, Limits(power_avg_max=150.5))
    assert w == []
    report, w = check_limits(df, strokes, Limits(power_avg_max=149.5))
    assert len(w) == 1 and "150 W" in w[0] and "stroke 0" in w[0]
    assert report["checks"]["power_avg"]["strokes_over"] == [0]
    # Partial strokes are reported but not checked.
    df, strokes = one_stroke(complete=False)
    report, w = check_limits(df, strokes, Limits(power_avg_max=100.0))
    assert w == [] and report["checks"]["power_avg"]["strokes_not_checked"] == [0]


def test_exact_power_option():
    df, strokes = one_stroke(exact=np.full(T.size, 400.0))
    _, w = check_limits(df, strokes, Limits(power_avg_max=300.0))
    assert w == []                        # eq. 29 average 150 W
    report, w = check_limits(df, strokes, Limits(power_avg_max=300.0), power="exact")
    assert len(w) == 1 and "400 W" in w[0]
    with pytest.raises(ParameterError):
        check_limits(df, strokes, Limits(), power="other")


def test_power_at_non_extending_samples_is_counted_not_warned():
    # Leg shortening (v = 0.4 - 0.3 t^2) with an outward ice force: P = F_T v̇ > 0 at v̇ < 0.
    df, strokes = one_stroke(F=-500.0)
    df["skate_l_v"] = 0.4 - 0.3 * T**2
    report, w = check_limits(df, strokes, Limits(power_max=ForceVelocity(f0=100.0, vmax=1.0)))
    assert w == []
    c = report["checks"]["power_max"]
    assert c["passed"] and c["samples_positive_power_not_extending"] == T.size - 1   # all but t = 0
    # Extension faster than vmax: no power available, positive power is over the limit.
    df, strokes = one_stroke(F=500.0)
    _, w = check_limits(df, strokes, Limits(power_max=ForceVelocity(f0=5000.0, vmax=0.3)))
    assert len(w) == 1 and "0 W available" in w[0]
