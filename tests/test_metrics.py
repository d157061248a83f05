"""Tests of the error measures of Schwab et al., appendix 8.3."""

import numpy as np
import pytest

from skatesim.errors import MissingSignalError, ParameterError, SkatesimError
from skatesim.metrics import (
    SEED000_CHARACTERISTIC_KINDS,
    characteristic_value,
    characteristic_values,
    error_table,
    j_min,
    mean_abs_residual,
    mean_error,
    mean_squared_error,
    pearson_r,
    rmse,
    sd_error,
)

SIM = np.array([1.0, 2.0, 4.0, 3.0])
MEAS = np.array([1.0, 3.0, 2.0, 3.0])  # errors sim - meas: 0, -1, 2, 0


def test_hand_computed_small_case():
    assert mean_squared_error(SIM, MEAS) == pytest.approx(5 / 4)
    assert mean_abs_residual(SIM, MEAS) == pytest.approx(3 / 4)
    assert rmse(SIM, MEAS) == pytest.approx(np.sqrt(5 / 4))
    assert mean_error(SIM, MEAS) == pytest.approx(1 / 4)
    # sample SD of [0, -1, 2, 0]: mean 1/4, squared deviations sum 4.75
    assert sd_error(SIM, MEAS) == pytest.approx(np.sqrt(4.75 / 3))
    assert sd_error(SIM, MEAS, ddof=0) == pytest.approx(np.sqrt(4.75 / 4))
    # Pearson: dx = [-1.5,-0.5,1.5,0.5], dy = [-1.25,0.75,-0.25,0.75]
    assert pearson_r(SIM, MEAS) == pytest.approx(1.5 / np.sqrt(5.0 * 2.75))  # cov sum 1.5


def test_sign_convention_is_sim_minus_meas():
    assert mean_error([2.0, 2.0], [1.0, 1.0]) == 1.0


def test_nan_samples_are_ignored():
    sim = np.array([1.0, np.nan, 4.0, 3.0, 7.0])
    meas = np.array([1.0, 5.0, 2.0, 3.0, np.nan])
    assert mean_squared_error(sim, meas) == pytest.approx(4 / 3)
    assert mean_abs_residual(sim, meas) == pytest.approx(2 / 3)
    with pytest.raises(SkatesimError, match="no sample"):
        mean_squared_error([np.nan, 1.0], [1.0, np.nan])


def test_shape_mismatch_is_an_error():
    for f in (mean_squared_error, mean_abs_residual, rmse, mean_error, sd_error, pearson_r):
        with pytest.raises(SkatesimError, match="shape"):
            f([1.0, 2.0, 3.0], [1.0, 2.0])


def test_pearson_invariants():
    x = np.linspace(0, 1, 20)
    assert pearson_r(x, 3 * x + 2) == pytest.approx(1.0)
    assert pearson_r(x, -x) == pytest.approx(-1.0)
    assert np.isnan(pearson_r(x, np.ones_like(x)))


def test_characteristic_values():
    y = np.array([-0.2, 0.5, np.nan, 0.1])
    assert characteristic_value(y, "peak_to_peak") == pytest.approx(0.7)
    assert characteristic_value([-8.0, -10.0], "mean") == pytest.approx(9.0)
    assert characteristic_value([-1200.0, 800.0], "peak") == pytest.approx(1200.0)
    with pytest.raises(SkatesimError, match="kind"):
        characteristic_value(y, "rms")
    with pytest.raises(SkatesimError, match="finite"):
        characteristic_value([np.nan], "mean")
    meas = {"body_x": np.array([0.0, 9.0]), "body_vx": np.array([8.0, 10.0]), "other": np.zeros(2)}
    cv = characteristic_values(meas)
    assert cv == {"body_x": 9.0, "body_vx": 9.0}
    assert SEED000_CHARACTERISTIC_KINDS["skate_l_normal"] == "peak"
    with pytest.raises(MissingSignalError, match="body_y"):
        characteristic_values(meas, {"body_y": "peak_to_peak"})


def _two_variable_case():
    t = np.linspace(0, 2, 201)
    meas = {
        "body_y": 0.15 * np.sin(np.pi * t),
        "skate_l_normal": 900 + 300 * np.cos(np.pi * t),
    }
    meas["skate_l_normal"][50:80] = np.nan  # not measured while off the ice
    sim = {
        "body_y": meas["body_y"] + 0.01,
        "skate_l_normal": np.where(np.isnan(meas["skate_l_normal"]), 0.0, meas["skate_l_normal"]) - 30.0,
    }
    char = {"body_y": 0.3, "skate_l_normal": 1200.0}
    return sim, meas, char


def test_j_min_hand_value_and_identity():
    sim, meas, char = _two_variable_case()
    expected = ((0.01 / 0.3) ** 2 + (30.0 / 1200.0) ** 2) / 2
    assert j_min(sim, meas, char) == pytest.approx(expected, rel=1e-12)
    assert j_min(meas, meas, char) == 0.0
    # extra signals in the mappings are ignored
    assert j_min({**sim, "time": np.arange(3)}, meas, char) == pytest.approx(expected)


def test_j_min_is_unit_invariant_and_sample_count_invariant():
    sim, meas, char = _two_variable_case()
    j = j_min(sim, meas, char)
    # body_y in mm, force in kN: J must not change
    k = {"body_y": 1000.0, "skate_l_normal": 1e-3}
    sim2 = {n: v * k[n] for n, v in sim.items()}
    meas2 = {n: v * k[n] for n, v in meas.items()}
    char2 = {n: v * k[n] for n, v in char.items()}
    assert j_min(sim2, meas2, char2) == pytest.approx(j, rel=1e-12)
    # repeating every sample (finer sampling of the same signals) keeps J
    sim3 = {n: np.repeat(v, 3) for n, v in sim.items()}
    meas3 = {n: np.repeat(v, 3) for n, v in meas.items()}
    assert j_min(sim3, meas3, char) == pytest.approx(j, rel=1e-12)


def test_j_min_weights():
    sim, meas, char = _two_variable_case()
    e_y = (0.01 / 0.3) ** 2
    e_n = (30.0 / 1200.0) ** 2
    assert j_min(sim, meas, char, {"body_y": 1.0, "skate_l_normal": 1.0}) == pytest.approx((e_y + e_n) / 2)
    assert j_min(sim, meas, char, {"body_y": 1.0, "skate_l_normal": 0.0}) == pytest.approx(e_y)
    assert j_min(sim, meas, char, {"body_y": 3.0, "skate_l_normal": 1.0}) == pytest.approx((3 * e_y + e_n) / 4)
    # scaling all weights changes nothing
    assert j_min(sim, meas, char, {"body_y": 30.0, "skate_l_normal": 10.0}) == pytest.approx(
        (3 * e_y + e_n) / 4
    )
    with pytest.raises(ParameterError, match="missing: skate_l_normal"):
        j_min(sim, meas, char, {"body_y": 1.0})
    with pytest.raises(ParameterError, match="unknown: body_x"):
        j_min(sim, meas, char, {"body_y": 1.0, "skate_l_normal": 1.0, "body_x": 1.0})
    with pytest.raises(ParameterError, match=">= 0"):
        j_min(sim, meas, char, {"body_y": -1.0, "skate_l_normal": 1.0})
    with pytest.raises(ParameterError, match="zero"):
        j_min(sim, meas, char, {"body_y": 0.0, "skate_l_normal": 0.0})


def test_j_min_errors():
    sim, meas, char = _two_variable_case()
    with pytest.raises(MissingSignalError, match="body_x"):
        j_min(sim, meas, {**char, "body_x": 1.0})
    with pytest.raises(SkatesimError, match="> 0"):
        j_min(sim, meas, {**char, "body_y": 0.0})
    with pytest.raises(SkatesimError, match="body_y"):
        j_min({**sim, "body_y": sim["body_y"][:-1]}, meas, char)
    with pytest.raises(SkatesimError, match="empty"):
        j_min(sim, meas, {})


def test_error_table_consistent_with_functions_and_j_min():
    sim, meas, char = _two_variable_case()
    tab = error_table(sim, meas, char)
    assert set(tab) == {"body_y", "skate_l_normal"}
    row = tab["skate_l_normal"]
    assert row["n"] == 201 - 30
    assert row["E"] == pytest.approx(900.0)
    assert row["R"] == pytest.approx(30.0)
    assert row["RMSE"] == pytest.approx(30.0)
    assert row["mean_error"] == pytest.approx(-30.0)
    assert row["sd_error"] == pytest.approx(0.0, abs=1e-9)
    assert row["r"] == pytest.approx(1.0)
    assert row["characteristic"] == 1200.0
    assert row["E_normalised"] == pytest.approx(900.0 / 1200.0**2)
    assert np.mean([r["E_normalised"] for r in tab.values()]) == pytest.approx(j_min(sim, meas, char))
