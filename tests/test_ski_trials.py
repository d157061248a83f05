"""The ski models read a Trial: example files, the eq. 22 refit of the published series, user recordings.

* the bundled example trials are what their generator makes, with the sidecar keys the models read;
* round trip: the Tables 3-4 series of Bruzzo et al. (Sports Engineering) sampled into the example trial
  and refitted by ``inputs_from`` (free-w Fourier, eq. 22) are the published functions again, values and
  second derivatives, and give the same leg forces; the generic default ``w`` search would not;
* a user recording at another rate, duration and clock gives the forces of the same motion;
* a right-leg record is the mirror image; missing columns and degrees are named;
* measured binding forces on any time base are interpolated onto the trial.
"""

import json
import math

import numpy as np
import pandas as pd
import pytest

from skatesim.analysis import analyze
from skatesim.errors import MissingSignalError, ParameterError, UnitsError
from skatesim.io.native import read_trial
from skatesim.models.base import check_model
from skatesim.signals.fourier_free import fit_fourier_free_w
from skatesim.ski import forward as fwd
from skatesim.ski import inverse as inv
from skatesim.ski.cases import CASES, bruzzo2016_inputs, published_series
from skatesim.trial import Trial
from skatesim.virtual.examples import EXAMPLES, build_examples, example_path

INV, FWD = "ski-skating-bruzzo2016", "ski-skating-bruzzo2013"
TT = np.linspace(0.0, 0.55, 2201)


@pytest.fixture(scope="module")
def trial16():
    return read_trial(example_path(INV))


@pytest.fixture(scope="module")
def trial13():
    return read_trial(example_path(FWD))


@pytest.fixture(scope="module")
def params16(trial16):
    return inv.MODEL.resolve_params(None, trial16.metadata)[0]


def test_both_models_follow_the_contract():
    assert check_model(inv.MODEL) == [] and check_model(fwd.MODEL) == []
    assert inv.MODEL.references == ("bruzzo_se",) and fwd.MODEL.references == ("bruzzo2013",)


def test_example_files_are_what_the_generator_makes(tmp_path):
    assert {INV, FWD} <= set(EXAMPLES)
    paths = build_examples(tmp_path, names=[INV, FWD])
    for p in paths:
        assert p.read_bytes() == (example_path(INV).parent / p.name).read_bytes(), p.name


def test_example_sidecars_carry_what_the_models_read(trial16, trial13):
    m = trial16.metadata
    assert trial16.columns == list(inv.TRIAL_COLUMNS)
    assert m["discipline"] == "cross-country ski skating" and m["side"] == "l"
    assert (m["mass"], m["height"], m["sample_rate"]) == (80.0, 1.83, 500.0)
    assert m["frame"] == "x forward, y left, z up" and m["units"]["angle"] == "rad"
    assert trial16.n_samples == 276 and trial16.duration == pytest.approx(0.55)
    assert m["parameters"]["mu"] == {"value": 0.15, "unit": "-", "source": "Bruzzo et al. (Sports Engineering) Table 2"}
    assert m["paper_statements"] == CASES[INV].paper_statements
    assert m["published_series"]["upper_leg_psi"]["a0"] == 266312.0
    m = trial13.metadata
    assert trial13.columns == list(fwd.TRIAL_COLUMNS)
    assert m["parameters"]["phase_time"]["value"] == 0.59 and m["sample_rate"] == 1000.0
    assert m["parameters"]["strides"]["source"] == "Bruzzo et al. 2013 Table 2"
    assert m["paper_statements"]["travel_velocity"]["value"] == 4.36
    # the sidecar's parameters are what the models resolve, with their sources
    p, info = inv.MODEL.resolve_params(None, trial16.metadata)
    assert p.skating_angle == pytest.approx(math.radians(16.5)) and info["mu"]["source"].endswith("Table 2")
    assert info["frontal_area"]["source"] == inv.PARAMETER_INFO["frontal_area"]["source"]   # not printed
    q, info = fwd.MODEL.resolve_params({"strides": 3}, trial13.metadata)
    assert (q.strides, q.upper_leg_length) == (3.0, 0.6) and info["strides"]["source"] == "user (--set)"


def test_round_trip_the_refit_is_the_published_series(trial16):
    """inputs_from refits the sampled Tables 3-4: functions and second derivatives as published."""
    inputs = inv.inputs_from(trial16)
    pub = published_series()
    fitted = dict(zip(inv.TRIAL_COLUMNS, inputs.lower_leg + inputs.upper_leg))
    for c in inv.TRIAL_COLUMNS:
        # measured: <= 4.1e-10 rad, 4.2e-8 rad/s, 2.1e-6 rad/s^2 (psi^3; |psi''| up to 29 rad/s^2)
        assert np.max(np.abs(fitted[c](TT) - pub[c](TT))) < 1e-8, c
        assert np.max(np.abs(fitted[c](TT, 2) - pub[c](TT, 2))) < 1e-4, c
        assert inputs.fits[c]["pearson_r"] > 1 - 1e-12 and inputs.fits[c]["unit"] == "rad"
    # the fundamental frequencies of Tables 3-4 are found again (|w|; the psi series have w < 0)
    assert inputs.fits["lower_leg_psi"]["w"] == pytest.approx(0.61263, rel=1e-4)
    assert inputs.fits["upper_leg_psi"]["w"] == pytest.approx(0.2854, rel=1e-3)
    # why the wider w search: the generic default (w T >= pi/2) cannot reach w = 0.61 rad/s, and its
    # refit of psi^2, though r = 0.999998, is off by 5.8 rad/s^2 in the second derivative
    s, w, r = fit_fourier_free_w(trial16.time, trial16["lower_leg_psi"], 3)
    assert r > 0.99999 and np.max(np.abs(s(TT, 2) - pub["lower_leg_psi"](TT, 2))) > 1.0


def test_refit_gives_the_forces_of_the_exact_series(trial16, params16):
    a = inv.simulate(inv.inputs_from(trial16), params16, h=5e-3).table
    b = inv.simulate(bruzzo2016_inputs("l"), params16, h=5e-3).table
    for c in inv.FORCE_COLUMNS:
        np.testing.assert_allclose(a[c], b[c], atol=1e-3)            # measured 2.4e-5 N at 2.5 ms


def test_a_user_recording_at_another_rate_duration_and_clock_gives_the_same_forces(params16):
    """The published motion recorded at 200 Hz for 0.45 s on a clock starting at 3 s, no sidecar parameters."""
    pub = published_series()
    tau = np.arange(91) / 200.0
    user = Trial(3.0 + tau, {c: f(tau) for c, f in pub.items()}, metadata={"mass": 80.0}, name="my-push")
    with pytest.warns(Warning):
        a = analyze(user, model="ski-leg-inverse", h=5e-3)
    r = a.results
    assert r["time"].iloc[0] == pytest.approx(3.0) and r["time"].iloc[-1] == pytest.approx(3.45)
    assert a.summary["parameters"]["duration"]["value"] == pytest.approx(0.45)
    assert a.summary["parameters"]["mass"]["source"] == "trial metadata"
    assert any("lower_leg_length" in w for w in a.summary["warnings"])      # Table 2 lengths, not the athlete's
    ref = inv.simulate(bruzzo2016_inputs("l"), params16, h=5e-3).table
    n = len(r)
    assert n == 91
    for c in inv.FORCE_COLUMNS:
        np.testing.assert_allclose(r[c], ref[c].iloc[:n], atol=1e-2), c
    assert a.summary["input_fits"]["upper_leg_psi"]["pearson_r"] > 1 - 1e-12


def test_a_right_leg_record_is_the_mirror_image(trial16, params16):
    phi2, th2, psi2 = inv.mirror_angles(trial16["lower_leg_phi"], trial16["lower_leg_theta"], trial16["lower_leg_psi"])
    phi3, th3, psi3 = inv.mirror_angles(trial16["upper_leg_phi"], trial16["upper_leg_theta"], trial16["upper_leg_psi"])
    right = trial16.with_signals(lower_leg_phi=phi2, lower_leg_theta=th2, lower_leg_psi=psi2, upper_leg_phi=phi3,
                                 upper_leg_theta=th3, upper_leg_psi=psi3).with_metadata(side="r")
    R = inv.simulate(inv.inputs_from(right), params16, h=5e-3).table
    L = inv.simulate(inv.inputs_from(trial16), params16, h=5e-3).table
    for c in ("force_propulsive", "force_vertical", "force_resultant", "hip_z"):
        np.testing.assert_allclose(R[c], L[c], rtol=1e-6, atol=1e-6)
    for c in ("force_lateral", "hip_y"):
        np.testing.assert_allclose(R[c], -L[c], rtol=1e-6, atol=1e-6)


def test_missing_columns_and_degrees_are_named(trial16, trial13):
    short = Trial(trial16.time, {c: trial16[c] for c in inv.TRIAL_COLUMNS if c not in ("lower_leg_psi", "upper_leg_phi")})
    with pytest.raises(MissingSignalError) as err:
        analyze(short, model="ski-leg-inverse")
    assert "lower_leg_psi" in str(err.value) and "upper_leg_phi" in str(err.value) and "ski-leg-inverse" in str(err.value)
    with pytest.raises(MissingSignalError, match="leg_push_force"):
        fwd.MODEL.inputs_from(Trial(trial13.time, {"lower_leg_roll": trial13["lower_leg_roll"]}))
    deg = trial16.with_signals(**{c: np.degrees(trial16[c]) for c in inv.TRIAL_COLUMNS})
    with pytest.raises(UnitsError, match="degrees"):
        inv.inputs_from(deg)
    with pytest.raises(ParameterError, match="side"):
        inv.inputs_from(trial16, side="x")


def test_measured_forces_on_their_own_time_base_are_interpolated_onto_the_trial(trial16, tmp_path):
    tm = np.linspace(0.1, 0.4, 31)
    df = pd.DataFrame({"time": tm, "force_resultant": 700 + 100 * tm, "binding_force_vertical": 600 + 0 * tm})
    tr = inv.with_measured_forces(trial16, df)
    t = tr.time
    inside = (t >= 0.1 - 1e-12) & (t <= 0.4 + 1e-12)
    np.testing.assert_allclose(tr["binding_force_resultant"][inside], 700 + 100 * t[inside], rtol=1e-12)
    assert np.all(tr["binding_force_resultant"][~inside] == 0) and np.all(tr[inv.MEASURED_FLAG] == inside)
    assert tr.metadata["measured_forces"]["columns"]["binding_force_resultant"] == "force_resultant"
    inputs = inv.inputs_from(tr)
    assert inputs.measured["valid"].sum() == inside.sum()
    path = tmp_path / "forces.csv"
    df.to_csv(path, index=False)
    assert inv.with_measured_forces(trial16, path).columns == tr.columns
    # the measurement covers the trial: no flag column
    full = pd.DataFrame({"time": [-1.0, 1.0], "binding_force_lateral": [1.0, 1.0]})
    assert inv.MEASURED_FLAG not in inv.with_measured_forces(trial16, full)
    bad = [
        (pd.DataFrame({"clock": tm, "force_resultant": tm}), "no 'time'"),
        (pd.DataFrame({"time": tm, "force": tm}), "none of the force columns"),
        (pd.DataFrame({"time": tm[::-1], "force_resultant": tm}), "strictly increasing"),
        (pd.DataFrame({"time": tm + 10, "force_resultant": tm}), "does not overlap"),
        (pd.DataFrame({"time": tm, "force_resultant": np.where(tm > 0.2, np.nan, 1.0)}), "non-finite"),
        (pd.DataFrame({"time": tm, "force_resultant": tm, "binding_force_resultant": tm}), "both"),
        (tmp_path / "nope.csv", "not found"),
        (42, "DataFrame or a CSV path"),
    ]
    for measured, msg in bad:
        with pytest.raises(ParameterError, match=msg):
            inv.with_measured_forces(trial16, measured)


def test_forward_example_trial_gives_the_representative_inputs(trial13):
    p = fwd.MODEL.resolve_params(None, trial13.metadata)[0]
    a = fwd.MODEL.inputs_from(trial13)
    b = fwd.representative_inputs(p)
    assert a.phase_time == pytest.approx(p.phase_time) and b.phase_time is None and a.side == "l"
    for name in fwd.PROFILE_COLUMNS:
        assert a.fits[name]["w"] == pytest.approx(b.fits[name]["w"], rel=1e-9), name
        t = np.linspace(0.0, p.phase_time, 301)
        f, g = getattr(a, name), getattr(b, name)
        np.testing.assert_allclose(f(t), g(t), rtol=1e-9, atol=1e-9)
    # a measured COM velocity in the trial is compared with the travel velocity
    p2 = fwd.MODEL.resolve_params({"strides": 2}, trial13.metadata)[0]
    moving = trial13.with_signals(com_vx=np.full(trial13.n_samples, 4.0))
    inputs = fwd.MODEL.inputs_from(moving)
    res = fwd.MODEL.simulate(inputs, p2)
    cmp = fwd.MODEL.compare(res, inputs)
    assert cmp.objective == pytest.approx(res.travel_velocity - 4.0)
    assert cmp.table.loc["travel_velocity", "unit"] == "m/s"
    assert fwd.MODEL.compare(res, fwd.MODEL.inputs_from(trial13)).objective is None
    with pytest.raises(ParameterError, match="leg extension reaches"):
        fwd.simulate(fwd.MODEL.inputs_from(trial13.with_signals(leg_extension=trial13["leg_extension"] + 0.3)), p2)


def test_forward_right_stride_record_starts_with_the_right_leg(trial13):
    p2 = fwd.MODEL.resolve_params({"strides": 2}, trial13.metadata)[0]
    right = trial13.with_signals(lower_leg_roll=-trial13["lower_leg_roll"]).with_metadata(side="r")
    R = fwd.MODEL.simulate(fwd.MODEL.inputs_from(right), p2).table
    L = fwd.MODEL.simulate(fwd.MODEL.inputs_from(trial13), p2).table
    assert R["side"].iloc[0] == "r" and L["side"].iloc[0] == "l"
    np.testing.assert_allclose(R["com_vx"], L["com_vx"], rtol=1e-7, atol=1e-8)
    np.testing.assert_allclose(R["com_y"], -L["com_y"], rtol=1e-7, atol=1e-8)


def test_result_tables_carry_units_for_every_column(trial16, trial13, params16):
    res = inv.MODEL.simulate(inv.MODEL.inputs_from(trial16), params16, h=1e-2)
    units = res.table.attrs["units"]
    assert set(units) == set(res.table.columns)
    assert units["leg_on_ski_x"] == "N" and units["force_resultant"] == "N" and units["knee_torque"] == "N m"
    assert units["knee_flexion"] == "rad" and units["hip_z"] == "m"
    p2 = fwd.MODEL.resolve_params({"strides": 1}, trial13.metadata)[0]
    fres = fwd.MODEL.simulate(fwd.MODEL.inputs_from(trial13), p2, h=1e-2)
    units = fres.table.attrs["units"]
    assert set(units) == set(fres.table.columns)
    assert units["stride"] == "-" and units["com_vx"] == "m/s" and units["kinetic_energy"] == "J"
    json.dumps(units)
