"""ski-leg-forward (Bruzzo et al. 2013), issue 14: the thigh reading of the leg roll, the steady speed,
the negative snow normal force and the sensitivity to the inputs the paper does not print."""

import dataclasses
import json
import math

import numpy as np
import pandas as pd
import pytest

import skatesim
from skatesim.io.jsonsafe import dumps
from skatesim.ski import cases
from skatesim.ski import forward as fwd
from skatesim.ski.timefunctions import Constant


# --------------------------------------------------------------------------- steady speed
@pytest.mark.parametrize("v_inf, amp, r", [(5.7, 5.0, 0.86), (3.0, -2.0, 0.5), (4.36, 4.0, 0.95)])
def test_steady_speed_is_exact_on_a_geometric_sequence(v_inf, amp, r):
    k = np.arange(30)
    v = v_inf - amp * r ** k
    out = fwd.steady_speed(v)
    assert out["travel_velocity_steady"] == pytest.approx(v_inf, abs=1e-8)
    assert out["ratio"] == pytest.approx(r, abs=1e-7)
    assert out["amplitude"] == pytest.approx(amp, rel=1e-6)
    assert out["uncertainty"] < 1e-7
    # Aitken's delta-squared is exact on a geometric sequence too (independent of the fit)
    assert out["aitken"] == pytest.approx(v_inf, abs=1e-9)
    assert out["strides_used"] == 10
    # the last stride is not the asymptote: the 30th term of the 0.86 sequence is 0.06 m/s short
    assert abs(v_inf - v[-1]) == pytest.approx(abs(amp) * r ** 29)
    # only the last strides enter: a different start changes nothing
    v2 = np.concatenate([[0.0, 9.0, -3.0], v[3:]])
    assert fwd.steady_speed(v2)["travel_velocity_steady"] == pytest.approx(v_inf, abs=1e-8)


def test_steady_speed_uncertainty_covers_the_truth_on_noisy_strides():
    rng = np.random.default_rng(14)
    k = np.arange(30)
    hits = 0
    for _ in range(20):
        v = 5.68 - 5.0 * 0.86 ** k + rng.normal(0.0, 2e-4, k.size)     # the simulation's scatter is ~1e-5
        out = fwd.steady_speed(v)
        hits += abs(out["travel_velocity_steady"] - 5.68) < 2.5 * out["uncertainty"]
        assert out["uncertainty"] < 0.1
    assert hits >= 17


def test_steady_speed_needs_four_strides():
    out = fwd.steady_speed([1.0, 2.0, 2.5])
    assert out["travel_velocity_steady"] is None and "at least 4" in out["note"]


# --------------------------------------------------------------------------- thigh reading
def _R(axis, a):
    c, s = math.cos(a), math.sin(a)
    return {"x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


def _series(w, a0, ab, t):
    return a0 + sum(a * math.cos((k + 1) * w * t) + b * math.sin((k + 1) * w * t) for k, (a, b) in enumerate(ab))


def test_roll_range_from_the_thighs_own_table4_angles():
    """Ankle -> hip from Tables 3-4 with hand-written ZXY rotations (shank +z, thigh +x, Table 2 lengths)."""
    L2, L3 = 0.4489, 0.4288
    ends = []
    for t in (0.0, 0.55):
        lo = [_series(*cases.TABLE3[k], t) for k in ("phi2", "theta2", "psi2")]
        up = [_series(*cases.TABLE4[k], t) for k in ("phi3", "theta3", "psi3")]
        shank = _R("z", lo[0]) @ _R("x", lo[1]) @ _R("y", lo[2]) @ np.array([0.0, 0.0, 1.0])
        thigh = _R("z", up[0]) @ _R("x", up[1]) @ _R("y", up[2]) @ np.array([1.0, 0.0, 0.0])
        d = L2 * shank + L3 * thigh
        ends.append((math.atan2(-d[1], d[2]), math.asin(d[0] / np.linalg.norm(d))))
    tau, roll, pitch = cases.bruzzo2016_leg_direction("thigh")
    assert roll[0] == pytest.approx(ends[0][0], abs=1e-9) and roll[-1] == pytest.approx(ends[1][0], abs=1e-9)
    assert pitch[0] == pytest.approx(ends[0][1], abs=1e-9) and pitch[-1] == pytest.approx(ends[1][1], abs=1e-9)
    assert math.degrees(roll[-1] - roll[0]) == pytest.approx(29.0, abs=0.1)
    # the hinge reading (the thigh's roll and heading forced to the shank's) rolls 40 deg instead
    _, roll_h, _ = cases.bruzzo2016_leg_direction("hinge")
    assert math.degrees(roll_h[-1] - roll_h[0]) == pytest.approx(40.4, abs=0.1)
    # the representative stride (the bundled case) uses the thigh reading by default
    p = fwd.resolve_params({})[0]
    s = fwd.representative_profiles(p, rate=200.0)
    assert s["roll"].iloc[0] == pytest.approx(roll[0], abs=1e-12)
    assert s["roll"].iloc[-1] == pytest.approx(roll[-1], abs=1e-12)
    with pytest.raises(skatesim.errors.ParameterError, match="knee"):
        cases.bruzzo2016_leg_direction("ball")


def test_thigh_reading_agrees_with_the_inverse_models_leg_roll():
    """The same roll as the inverse model's own helper (written separately), where it exists."""
    from skatesim.ski import summary

    if not hasattr(summary, "leg_roll_from_thigh"):
        pytest.skip("skatesim.ski.summary.leg_roll_from_thigh not available")
    inp = cases.bruzzo2016_inputs("l")
    tau, roll, _ = cases.bruzzo2016_leg_direction("thigh", n=56)
    np.testing.assert_allclose(summary.leg_roll_from_thigh(inp.lower_leg, inp.upper_leg, tau * 0.55), roll,
                               atol=1e-12)


def test_representative_knobs_scale_push_friction_and_roll_range():
    p = fwd.resolve_params({})[0]
    base = fwd.representative_profiles(p, rate=200.0)
    more = fwd.representative_profiles(p, rate=200.0, push_scale=1.2, mu=0.035, roll_range=math.radians(20.0))
    np.testing.assert_allclose(more["push_force"], 1.2 * base["push_force"], rtol=1e-12)
    uz = np.cos(more["roll"]) * np.cos(more["pitch"])
    np.testing.assert_allclose(more["friction_force"], 0.035 * more["push_force"] * uz, rtol=1e-12)
    assert more["roll"].iloc[-1] - more["roll"].iloc[0] == pytest.approx(math.radians(20.0))
    mid = 0.5 * (base["roll"].iloc[0] + base["roll"].iloc[-1])
    assert 0.5 * (more["roll"].iloc[0] + more["roll"].iloc[-1]) == pytest.approx(mid)


def test_roll_range_scaling_keeps_the_hip_height():
    p = fwd.resolve_params({})[0]
    inp = fwd.fit_profiles(fwd.representative_profiles(p, rate=200.0))
    new = fwd._with_roll_range(inp, p, 1.2)
    s, n = inp.samples, new.samples
    assert n["roll"].max() - n["roll"].min() == pytest.approx(1.2 * (s["roll"].max() - s["roll"].min()))

    def hip_height(df):   # independent: hip = ankle + d u with |hip| = extension, solved numerically
        out = []
        for r, q, e in zip(df["roll"], df["pitch"], df["extension"]):
            u = np.array([math.sin(q), -math.sin(r) * math.cos(q), math.cos(r) * math.cos(q)])
            ds = np.linspace(0.5, 1.3, 80001)
            pts = np.array([0.0, 0.0, p.ankle_height]) + ds[:, None] * u
            d = ds[np.argmin(np.abs(np.linalg.norm(pts, axis=1) - e))]
            out.append(p.ankle_height + d * u[2])
        return np.array(out)

    idx = slice(0, None, 20)
    np.testing.assert_allclose(hip_height(n.iloc[idx]), s["hip_height"].iloc[idx], atol=2e-5)
    assert new.fits["roll"]["pearson_r"] > 0.999 and new.fits["extension"]["pearson_r"] > 0.99


# --------------------------------------------------------------------------- snow normal force
def test_snow_check_on_a_synthetic_table():
    T = 1.0
    t = np.linspace(0.0, 1.0, 1001)
    N = 100.0 - 300.0 * np.exp(-((t - 0.8) / 0.05) ** 2)       # negative around 0.8 s
    tab = pd.DataFrame({"time": np.concatenate([t, 1.0 + t]), "stride": np.repeat([1, 2], t.size),
                        "snow_normal": np.concatenate([np.full(t.size, 50.0), N])})
    c = fwd.snow_normal_check(tab, T)
    half = 0.05 * math.sqrt(math.log(3.0))                        # 300 exp(-x^2) = 100
    assert c["negative_strides"] == 1 and c["strides"] == 2
    assert c["min"] == pytest.approx(-200.0) and c["phase_min"] == pytest.approx(0.8)
    assert c["negative_fraction"] == pytest.approx(2 * half / 2.0, abs=2e-3)
    assert len(c["negative_windows_last_stride"]) == 1
    assert c["negative_windows_last_stride"][0] == pytest.approx([0.8 - half, 0.8 + half], abs=1.5e-3)
    msg = fwd.snow_normal_warning(c, T)
    assert "1 of 2 strides" in msg and "-200 N" in msg
    tab["snow_normal"] = 10.0
    assert fwd.snow_normal_warning(fwd.snow_normal_check(tab, T), T) is None


def test_no_snow_warning_when_the_snow_force_stays_positive():
    p = dataclasses.replace(fwd.resolve_params({})[0], strides=2.0, initial_speed=4.0, phase_time=0.4)
    still = fwd.ForwardInputs(roll=Constant(0.1), pitch=Constant(0.05), extension=Constant(1.0),
                              push_force=Constant(300.0), friction_force=Constant(10.0))
    res = fwd.simulate(still, p, h=2e-2)
    assert res.snow_normal["min"] > 0
    assert not any("normal force" in w for w in res.warnings)


def test_the_paper_case_warns_of_the_negative_snow_force_and_reports_the_steady_speed():
    trial = cases.bruzzo2013_trial(rate=200.0)
    a = skatesim.analyze(trial, model="ski-leg-forward", overrides={"strides": 4}, h=2e-2)
    s = a.summary
    snow = [w for w in s["warnings"] if "snow's normal force on the ski is negative" in w]
    assert len(snow) == 1 and "4 of 4 strides" in snow[0]
    assert s["snow_normal"]["min"] < -100 and s["snow_normal"]["negative_strides"] == 4
    assert a.results["snow_normal"].min() == pytest.approx(s["snow_normal"]["min"])
    keys = list(s)
    assert keys.index("travel_velocity_steady") == keys.index("travel_velocity") + 1
    assert s["travel_velocity_steady"] > s["strides"][-1]["mean_com_vx"]       # still rising
    assert any("has not settled after 4 strides" in w for w in s["warnings"])
    assert 0 < s["travel_velocity_steady_fit"]["ratio"] < 1
    assert "sensitivity" not in s
    back = json.loads(dumps(s))
    assert back["snow_normal"]["negative_strides"] == 4
    assert back["travel_velocity_steady"] == s["travel_velocity_steady"]


# --------------------------------------------------------------------------- sensitivity
@pytest.mark.slow
def test_sensitivity_moves_in_the_physical_direction():
    """More push: faster; more friction: slower (a short, coarse sweep; about 15-30 s)."""
    p = dataclasses.replace(fwd.resolve_params({})[0], strides=6.0)
    inp = fwd.fit_profiles(fwd.representative_profiles(p, rate=200.0))
    ref = fwd.simulate(inp, p, h=2e-2, output_every=5)
    out = fwd.forward_sensitivity(inp, p, reference=ref, strides=5, h=2e-2,
                                  factors={"push_scale": (0.8, 1.2), "mu": (0.6, 1.4), "roll_range": (1.2,)})
    rows = out["rows"]
    assert {r["parameter"] for r in rows} == {"push_scale", "mu", "roll_range"}
    assert out["settings"]["runs"] == 6

    def steady(name):
        sel = sorted((r for r in rows if r["parameter"] == name), key=lambda r: r["value"])
        return [r["travel_velocity_steady"] for r in sel], sel

    v, sel = steady("push_scale")
    assert v[0] < v[1] < v[2]
    v, sel = steady("mu")
    assert v[0] > v[1] > v[2]
    assert sel[1]["value"] == pytest.approx(fwd.FRICTION_MU)
    for r in rows:
        assert r["travel_velocity"] == pytest.approx(
            r["travel_velocity_steady"] * ref.travel_velocity / ref.steady["travel_velocity_steady"])
    from skatesim.report.ski_forward import forward_sensitivity_section
    title, html, png = forward_sensitivity_section({"travel_velocity": ref.travel_velocity, "sensitivity": rows,
                                                    "sensitivity_settings": out["settings"],
                                                    "travel_velocity_steady": ref.steady["travel_velocity_steady"]})
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and "<table>" in html and "roll_range" in html


def test_sensitivity_section_without_rows_says_how_to_get_them():
    from skatesim.report.ski_forward import fig_forward_sensitivity, forward_sensitivity_section

    title, html, png = forward_sensitivity_section({"travel_velocity": 5.5, "travel_velocity_steady": 5.7})
    assert png is None and "sensitivity=True" in html and "5.70" in html
    rows = [{"parameter": "mu", "value": m, "unit": "-", "factor": m / 0.025, "travel_velocity": 6 - 40 * m,
             "travel_velocity_steady": 6.1 - 40 * m} for m in (0.015, 0.025, 0.035)]
    fig = fig_forward_sensitivity(rows, paper_velocity=4.36)
    assert len(fig.axes) == 1 and len(fig.axes[0].lines) >= 3
