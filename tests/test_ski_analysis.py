"""skatesim.analyze with the ski models on the bundled example trials; format_ski_summary and write_ski_report."""

import json
import os

import numpy as np
import pandas as pd
import pytest

from skatesim.analysis import analyze
from skatesim.errors import ParameterError
from skatesim.io.jsonsafe import dumps
from skatesim.io.native import read_trial
from skatesim.report.ski import format_ski_summary, write_ski_report
from skatesim.ski.inverse import with_measured_forces
from skatesim.virtual.examples import example_path

BODY_COM = [f"{b}_com_{a}" for b in ("ski", "lower_leg", "upper_leg") for a in "xyz"]


@pytest.fixture(scope="module")
def trial16():
    return read_trial(example_path("ski-skating-bruzzo2016"))


@pytest.fixture(scope="module")
def inverse(trial16):
    return analyze(trial16, model="ski-leg-inverse", h=5e-3)


def test_inverse_summary_and_results_have_what_the_outputs_promise(inverse):
    s, r = inverse.summary, inverse.results
    for c in ("time", "force_propulsive", "force_lateral", "force_vertical", "force_resultant", *BODY_COM):
        assert c in r.columns, c
    assert set(r.attrs["units"]) == set(r.columns)
    assert s["model"] == "ski-leg-inverse" and s["case"] == "ski-skating-bruzzo2016"
    assert s["trial"] == "ski-skating-bruzzo2016" and "bruzzo_se" in s["references"]
    assert set(s["body_masses"]) == {"ski", "lower_leg", "upper_leg"}
    assert s["total_mass"] == pytest.approx(80.0 + 24.0 / 9.81)
    for p in s["parameters"].values():
        assert {"value", "unit", "source"} <= set(p)
    assert s["parameters"]["mu"]["source"] == "Bruzzo et al. (Sports Engineering) Table 2"
    assert s["forces"]["force_resultant"]["mean"] == pytest.approx(r["force_resultant"].mean())
    items = {c["item"] for c in s["comparison_with_paper"]}
    assert {"mean resultant", "dwell", "push (resultant)", "vertical force shape", "pearson measured",
            "max difference"} <= items
    assert s["residuals"]["max_position"] < 1e-6
    assert isinstance(s["warnings"], list) and s["warnings"]
    assert s["fourier_fit_resultant"]["pearson_r"] > 0.9
    assert set(s["input_fits"]) == {"lower_leg_phi", "lower_leg_theta", "lower_leg_psi", "upper_leg_phi",
                                    "upper_leg_theta", "upper_leg_psi"}
    assert s["metrics"]["objective"] is None                 # no measured binding forces in the example
    json.loads(dumps(s))                                     # strict JSON (no NaN)
    text = format_ski_summary(s)
    assert "force_resultant" in text and "comparison with the paper" in text and "Fourier fits" in text


def test_measured_forces_are_compared_by_pearson_and_bland_altman(trial16, inverse):
    r = inverse.results
    t = np.linspace(0.0, 0.55, 551)
    rng = np.random.default_rng(1)
    meas = pd.DataFrame({"time": t, "force_resultant": np.interp(t, r["time"], r["force_resultant"]) - 20.0
                         + rng.normal(0, 3, t.size)})
    a = analyze(with_measured_forces(trial16, meas), model="ski-leg-inverse", h=5e-3)
    cmp = a.summary["measured_forces"]["force_resultant"]
    assert cmp["bias"] == pytest.approx(20.0, abs=1.5)
    assert cmp["pearson_r"] > 0.99
    assert a.summary["metrics"]["objective"] == pytest.approx(cmp["pearson_r"])
    assert a.comparison.table.loc["force_resultant", "unit"] == "N"
    assert "force_resultant_measured" in a.measured
    row = next(c for c in a.summary["comparison_with_paper"] if c["item"] == "pearson measured")
    assert row["model_value"] == pytest.approx(cmp["pearson_r"]) and row["agrees"] is None


def test_reports_are_written(inverse, trial16, tmp_path):
    paths = write_ski_report(tmp_path / "inv", inverse.summary, inverse.results, inverse.measured, inverse.inputs)
    names = [os.path.basename(p) for p in paths]
    assert names[-1] == "report.html" and names[-2] == "ski_animation.gif"
    assert all(n.startswith("fig_") for n in names[:-2]) and len(names) >= 6
    html = (tmp_path / "inv" / "report.html").read_text(encoding="utf-8")
    assert "Comparison with the paper" in html and "data:image/png;base64" in html
    fwd = analyze(read_trial(example_path("ski-skating-bruzzo2013")), model="ski-leg-forward",
                  overrides={"strides": 2})
    s = fwd.summary
    assert s["travel_velocity"] == pytest.approx(
        fwd.results.loc[fwd.results["stride"] == 2, "com_vx"].mean())
    for c in ("time", "com_x", "com_y", "com_z", "com_vx", "com_vy", "com_vz", *BODY_COM):
        assert c in fwd.results.columns, c
    assert {c["item"] for c in s["comparison_with_paper"]} >= {"travel velocity", "travel velocity (motion capture)",
                                                                "Fourier fit of the push-off force"}
    json.loads(dumps(s))
    assert "travel velocity" in format_ski_summary(s)
    paths = write_ski_report(tmp_path / "fwd", s, fwd.results, fwd.measured, fwd.inputs)
    assert os.path.basename(paths[-1]) == "report.html" and len(paths) >= 4


def test_forward_example_runs_with_the_papers_parameters():
    """30 strides from rest (Bruzzo et al. 2013 Table 2), at a coarse step to keep the test short."""
    a = analyze(read_trial(example_path("ski-skating-bruzzo2013")), model="ski-leg-forward", h=1e-2)
    s = a.summary
    assert s["parameters"]["strides"]["value"] == 30 and s["strides"][-1]["stride"] == 30
    assert s["parameters"]["phase_time"]["value"] == pytest.approx(0.59)
    assert 3.0 < s["travel_velocity"] < 8.0                 # 3.85 m/s at the default 5 ms step (thigh reading of the leg roll)
    row = next(c for c in s["comparison_with_paper"] if c["item"] == "travel velocity")
    assert row["paper_value"] == 4.36 and row["model_value"] == pytest.approx(s["travel_velocity"])
    assert any("representative profiles" in w for w in s["warnings"])


def test_user_errors(trial16):
    with pytest.raises(ParameterError, match="unknown parameter"):
        analyze(trial16, model="ski-leg-inverse", overrides={"bogus": 1.0})
    with pytest.raises(ParameterError, match="outside its physical range"):
        analyze(trial16, model="ski-leg-inverse", overrides={"mu": -1.0})
    with pytest.raises(ParameterError, match="no option"):
        analyze(trial16, model="ski-leg-inverse", strides=3)
