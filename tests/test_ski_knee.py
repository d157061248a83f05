"""ski-leg-inverse with the ball knee (the thigh's own Table 4 angles) against the paper, the hinge option,
the dwell definition and the band of the tables' printed precision (Bruzzo et al., Sports Engineering)."""

import numpy as np
import pytest

from skatesim.analysis import analyze
from skatesim.errors import ParameterError
from skatesim.io.native import read_trial
from skatesim.mechanics.rotations import rotation_matrix
from skatesim.ski import features
from skatesim.ski import inverse as inv
from skatesim.ski import summary as sm
from skatesim.ski.cases import TABLE3, TABLE4, bruzzo2016_inputs
from skatesim.virtual.examples import example_path

H = 5e-3
WEIGHT = 80.0 * 9.81

#: Tables 3-4 exactly as printed in Bruzzo et al. (Sports Engineering): w, a0, a1, b1, a2, b2, a3, b3.
PRINTED = {
    "phi2": "5.712 -0.07918 0.08884 0.05972 0.01979 -0.016 -0.005422 -0.006807",
    "theta2": "4.423 0.8879 -1.102 -0.8758 -0.1409 0.6811 0.1544 -0.08529",
    "psi2": "-0.61263 89,211.1 -131,886.4 26,156 50,439.6 -20,780 -7764.1 5134",
    "phi3": "2.382 1.199 0.2573 -3.685 -2.117 1.835 0.7546 -0.05677",
    "theta3": "4.423 0.06342 0.165 0.347 0.1369 -0.354 -0.1133 0.07081",
    "psi3": "-0.2854 266,312 -408,046 -102,584 173,487 81,323 -31,755 -20,021",
}


@pytest.fixture(scope="module")
def paper():
    """The bundled paper trial through analyze (ball knee by default; the hinge run beside it)."""
    return analyze(read_trial(example_path("ski-skating-bruzzo2016")), model="ski-leg-inverse", h=H)


@pytest.fixture(scope="module")
def ball(paper):
    """The ball-knee run's results table and body masses (from the analysis above)."""
    return paper.results, paper.summary["body_masses"], paper.summary


def test_ball_knee_gives_the_papers_curve(paper):
    """Bruzzo et al. section 3: mean near the 785 N weight, a dwell near 0.35 s, a push near 0.47 s."""
    s, r = paper.summary, paper.results
    assert s["knee"] == "ball"
    R = r["force_resultant"].to_numpy()
    tau = r["time"].to_numpy() - r["time"].iloc[0]
    assert abs(R.mean() / 785.0 - 1.0) <= 0.10
    # dwell = the minimum between the touch-down peak and the push peak, found here directly
    k_td = int(np.argmax(np.where(tau < 0.2, R, -np.inf)))
    k_push = int(np.argmax(np.where(tau > 0.4, R, -np.inf)))
    assert tau[k_push] < tau[-1] - 0.02                               # a peak inside the phase, not the end
    k_dw = k_td + int(np.argmin(R[k_td:k_push]))
    assert 0.28 <= tau[k_dw] <= 0.40 and 0.44 <= tau[k_push] <= 0.52
    assert np.all(r["snow_normal"] >= 0.0)
    f = s["features"]
    assert f["dwell_time"] == pytest.approx(tau[k_dw]) and f["push_time"] == pytest.approx(tau[k_push])
    assert f["min_snow_normal"] == pytest.approx(r["snow_normal"].min())
    rows = {c["item"]: c for c in s["comparison_with_paper"]}
    for item in ("mean resultant", "dwell", "push (resultant)", "snow normal force"):
        assert rows[item]["agrees"] is True, item
    assert not any("end effect" in w for w in s["warnings"])


def test_hinge_option_reproduces_the_revolute_knee_and_is_compared(paper):
    kc = paper.summary["knee_comparison"]
    assert kc["hinge"]["mean_resultant"] == pytest.approx(918.0, abs=5.0)     # 117 % of the weight
    assert kc["hinge"]["push_time"] is None and kc["hinge"]["min_snow_normal"] < 0.0
    assert kc["ball"]["mean_resultant"] == pytest.approx(paper.summary["features"]["mean_resultant"])
    assert "force_resultant_hinge_knee" in paper.measured
    from skatesim.report.ski import format_ski_summary, ski_blocks
    assert "hinge" in format_ski_summary(paper.summary)
    assert any(h.startswith("Knee joint") for h, _ in ski_blocks(paper.summary))


def test_ball_knee_constraints_hold_and_the_thigh_follows_table_4(ball):
    p = inv.resolve_params()[0]
    T, _, s = ball
    assert s["residuals"]["max_position"] < 1e-6 and s["residuals"]["max_velocity"] < 1e-4
    inp = bruzzo2016_inputs("l")
    t = T["time"].to_numpy()
    a2 = np.column_stack([f(t) for f in inp.lower_leg])
    a3 = np.column_stack([f(t) for f in inp.upper_leg])
    ankle, knee, hip = (T[[f"{j}_{a}" for a in "xyz"]].to_numpy() for j in ("ankle", "knee", "hip"))
    # the knee ends the shank of Table 3, and the hip hangs from it along the thigh of Table 4 (all three angles)
    np.testing.assert_allclose(knee, ankle + p.lower_leg_length * (rotation_matrix(a2, "ZXY") @ [0, 0, 1]), atol=1e-6)
    np.testing.assert_allclose(hip, knee + p.upper_leg_length * (rotation_matrix(a3, "ZXY") @ [1, 0, 0]), atol=1e-6)
    # the hinge could not: its thigh leaves the measured one by up to 25 deg
    assert s["kinematics_vs_measured"]["thigh_direction_difference_max"] < 1e-5


def test_ball_knee_momentum_balance_recomputed_from_the_results(ball):
    """Σ m_i a_com,i of the leg (finite differences of the output) = F_ski_on_leg + weight + drag."""
    p = inv.resolve_params()[0]
    T, m, _ = ball
    t = T["time"].to_numpy()

    def acc(name):
        x = T[[f"{name}_{a}" for a in "xyz"]].to_numpy()
        return np.gradient(np.gradient(x, t, axis=0), t, axis=0)

    lhs = m["lower_leg"] * acc("lower_leg_com") + m["upper_leg"] * acc("upper_leg_com")
    rhs = (T[["force_propulsive", "force_lateral", "force_vertical"]].to_numpy()
           + (m["lower_leg"] + m["upper_leg"]) * np.array([0.0, 0.0, -p.g]) + T[["drag_x", "drag_y", "drag_z"]].to_numpy())
    # one-sided differences at the ends; elsewhere the finite-difference error (largest in the steep fall of
    # the last 20 ms: 7.7 N at 5 ms, 2.0 N at 2.5 ms) stays below 1 % of the peak resultant
    assert np.abs(lhs - rhs)[2:-2].max() < 0.01 * T["force_resultant"].max()


def test_ball_knee_jacobians_against_finite_differences():
    """C_q, C_t and Q_d of the compiled ball-knee system (sympy-derived) against central differences."""
    p = inv.resolve_params()[0]
    comp = inv.build_system(p, "l", "ball")
    inp = bruzzo2016_inputs("l")
    lower, kappa, upper = inp.project_angles()
    comp.set_inputs(lower, kappa, upper)
    sysm = comp.system
    rng = np.random.default_rng(3)
    for _ in range(2):
        t = rng.uniform(0.05, 0.5)
        q = rng.uniform(-0.6, 0.6, sysm.n)
        qd, qdd = rng.normal(size=sysm.n), rng.normal(size=sysm.n)
        C, Cq, Ct, Qd = sysm.constraint_terms(t, q, qd)

        def c(tt, qq):
            return sysm.constraint_terms(tt, qq, np.zeros(sysm.n)).C

        eps = 1e-6
        Cq_fd = np.column_stack([(c(t, q + eps * e) - c(t, q - eps * e)) / (2 * eps) for e in np.eye(sysm.n)])
        np.testing.assert_allclose(Cq, Cq_fd, atol=2e-7, rtol=1e-6)
        # the psi series are sums of terms of 1e5 rad: a wider five-point stencil keeps round-off out
        e = 1e-3
        Ct_fd = (-c(t + 2 * e, q) + 8 * c(t + e, q) - 8 * c(t - e, q) + c(t - 2 * e, q)) / (12 * e)
        np.testing.assert_allclose(Ct, Ct_fd, atol=1e-7, rtol=1e-6)
        h = 1e-3

        def path(tau):
            return c(t + tau, q + qd * tau + 0.5 * qdd * tau**2)

        Cdd = (-path(2 * h) + 16 * path(h) - 30 * path(0) + 16 * path(-h) - path(-2 * h)) / (12 * h**2)
        np.testing.assert_allclose(Qd, Cq @ qdd - Cdd, atol=1e-4, rtol=1e-5)
    assert sysm.m == 17 and sysm.n == 18                             # still 17 equations, one free motion


def test_dwell_is_the_minimum_between_the_peaks_not_a_shoulder():
    t = np.linspace(0.0, 0.55, 221)
    # touch-down bump at 0.12 s, valley at 0.27 s, a shoulder near 0.40 s on the rising flank, push peak at 0.48
    y = (700 + 150 * np.exp(-((t - 0.12) / 0.05) ** 2) - 180 * np.exp(-((t - 0.27) / 0.05) ** 2)
         + 400 / (1 + np.exp(-(t - 0.36) / 0.015)) * np.exp(-((t - 0.40) / 0.2) ** 2)
         + 300 * np.exp(-((t - 0.48) / 0.03) ** 2) - 600 / (1 + np.exp(-(t - 0.53) / 0.01)))
    f = features.push_features(t, y, min_prominence=15.0)
    k = np.argmin(np.where((t > f["touchdown_peak"][0]) & (t < f["push_peak"][0]), y, np.inf))
    assert f["dwell"][0] == pytest.approx(t[k]) and abs(f["dwell"][0] - 0.27) < 0.02
    assert abs(f["push_peak"][0] - 0.48) < 0.02 and abs(f["touchdown_peak"][0] - 0.12) < 0.02
    # a curve that rises to the end has no push peak; the dwell is then the minimum before the rise
    z = 700 + 150 * np.exp(-((t - 0.12) / 0.05) ** 2) - 150 * np.exp(-((t - 0.27) / 0.05) ** 2) + 4000 * t**4
    g = features.push_features(t, z, min_prominence=15.0)
    assert g["push_peak"] is None and g["dwell"][0] == pytest.approx(t[np.argmin(np.where(t > 0.15, z, np.inf))])


def test_printed_resolution_is_the_last_printed_digit_of_tables_3_and_4():
    for key, text in PRINTED.items():
        w, a0, ab = {**TABLE3, **TABLE4}[key]
        values = [w, a0] + [v for pair in ab for v in pair]
        for v, s in zip(values, text.split(), strict=True):
            s = s.replace(",", "")
            assert v == float(s), (key, s)
            want = 10.0 ** -len(s.split(".")[1]) if "." in s else 1.0
            assert sm.printed_resolution(v) == pytest.approx(want), (key, s)


def test_perturbed_inputs_stay_within_half_a_unit_and_the_band_brackets_the_run(paper):
    trial = read_trial(example_path("ski-skating-bruzzo2016"))
    pub = trial.metadata["published_series"]
    like = bruzzo2016_inputs("l")
    exact = sm.perturbed_published_inputs(pub, None, like)
    tt = np.linspace(0, 0.55, 23)
    for f, g in zip(exact.upper_leg + exact.lower_leg, like.upper_leg + like.lower_leg):
        np.testing.assert_allclose(f(tt), g(tt), atol=1e-9)
    # a draw moves the psi angles by up to ~0.1-1 rad (terms of 1e5 rad cancel), the others barely
    d = sm.perturbed_published_inputs(pub, np.random.default_rng(0), like)
    assert np.max(np.abs(d.lower_leg[0](tt) - like.lower_leg[0](tt))) < 0.01
    with pytest.raises(ParameterError, match="published"):
        sm.precision_band(like, inv.resolve_params()[0], None, 2)


@pytest.mark.slow
def test_precision_band_on_the_paper_case():
    a = analyze(read_trial(example_path("ski-skating-bruzzo2016")), model="ski-leg-inverse", h=H,
                compare_knees=False, precision_band=8)
    b, f = a.summary["precision_band"], a.summary["features"]
    assert b["n"] == 8
    for k in sm.FEATURES:
        v = b["features"][k]
        assert v["min"] <= v["p05"] <= v["p95"] <= v["max"]
    m = a.measured
    R = a.results["force_resultant"].to_numpy()
    assert np.all(m["force_resultant_band_min"] <= m["force_resultant_band_max"])
    assert b["curve_width_max"] > 50.0                       # the psi columns' rounding matters
    assert f["mean_resultant"] == pytest.approx(R.mean())


def test_leg_roll_from_the_thigh_equals_the_ball_models_ankle_hip_line(ball):
    inp = bruzzo2016_inputs("l")
    T = ball[0]
    roll = sm.leg_roll_from_thigh(inp.lower_leg, inp.upper_leg, T["time"].to_numpy())
    d = T[["hip_x", "hip_y", "hip_z"]].to_numpy() - T[["ankle_x", "ankle_y", "ankle_z"]].to_numpy()
    np.testing.assert_allclose(roll, np.arctan2(-d[:, 1], d[:, 2]), atol=1e-6)
    assert np.all(roll > 0)                                  # left push: the hip right of the ankle


def test_unknown_knee_is_refused():
    with pytest.raises(ParameterError, match="knee must be one of"):
        inv.simulate(bruzzo2016_inputs("l"), inv.resolve_params()[0], h=H, knee="saddle")
