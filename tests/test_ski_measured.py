"""Measured binding forces (--measured): units, column names, clock alignment, refusals (issue 14 part 3)."""

import warnings
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from skatesim.cli import main
from skatesim.errors import ParameterError, SkatesimWarning
from skatesim.ski import measured as ms
from skatesim.trial import Trial

RATE = 500.0
T_TRIAL = np.arange(0, 276) / RATE          # 0 .. 0.55 s, the bundled example's clock


def push(t):
    """A push-like resultant, N: touch-down peak, a low stretch, the push peak (the shape of the paper's Fig. 14)."""
    t = np.asarray(t, dtype=float)
    return (700.0 + 350.0 * np.exp(-((t - 0.08) / 0.04) ** 2) - 150.0 * np.exp(-((t - 0.3) / 0.06) ** 2)
            + 400.0 * np.exp(-((t - 0.47) / 0.035) ** 2))


def components(t):
    """Propulsive, lateral, vertical parts of :func:`push` (fixed direction), N."""
    u = np.array([0.15, -0.3, 0.94])
    u = u / np.linalg.norm(u)
    return {k: push(t) * u[i] for i, k in enumerate(("force_propulsive", "force_lateral", "force_vertical"))}


@pytest.fixture
def trial():
    return Trial(T_TRIAL, {"lower_leg_phi": np.zeros(T_TRIAL.size)}, metadata={"mass": 80.0}, name="push")


def clean_table(t=None):
    t = np.arange(0, 551) / 1000.0 if t is None else t
    return pd.DataFrame({"time": t, "force_resultant": push(t), **components(t)})


def read(trial, table, **kw):
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        out = ms.with_measured_forces(trial, table, **kw)
    return out, [str(x.message) for x in w if issubclass(x.category, SkatesimWarning)]


def test_milliseconds_kilonewtons_and_aliases_read_to_the_clean_values(trial, tmp_path):
    ref, said = read(trial, clean_table())
    assert said == []
    cols = ["binding_force_resultant", "binding_force_propulsive", "binding_force_lateral", "binding_force_vertical"]
    base = clean_table()
    variants = {
        # header without unit, span 550 "s" for a 0.55 s trial: ms; forces peak ~1.1: kN
        "plain.csv": (base.assign(time=base["time"] * 1000, **{c: base[c] / 1000 for c in base.columns[1:]}),
                      ["ms", "kN"]),
        # units in the headers, lab aliases, semicolons and decimal commas (a European spreadsheet)
        "units.csv": (pd.DataFrame({"Time [ms]": base["time"] * 1000, "Fres [kN]": base["force_resultant"] / 1000,
                                    "Fx [kN]": base["force_propulsive"] / 1000, "Fy [kN]": base["force_lateral"] / 1000,
                                    "Fz [kN]": base["force_vertical"] / 1000}), ["ms", "kN"]),
        "suffix.csv": (base.rename(columns={"time": "time_ms", **{c: f"{c}_N" for c in base.columns[1:]}})
                       .assign(time_ms=base["time"] * 1000), ["ms"]),
    }
    for name, (df, units) in variants.items():
        path = tmp_path / name
        if name == "units.csv":
            path.write_text(df.to_csv(index=False, sep=";", decimal=","), encoding="cp1252")
        else:
            df.to_csv(path, index=False)
        got, said = read(trial, path)
        for c in cols:
            np.testing.assert_allclose(got[c], ref[c], rtol=1e-9, atol=1e-6, err_msg=f"{name} {c}")
        conv = " ".join(got.metadata["measured_forces"]["conversions"])
        assert ("divided by 1000" in conv) == ("ms" in units), name
        assert ("multiplied by 1000" in conv) == ("kN" in units), name
        assert len(said) == len(units)      # each conversion said once, in one line
    assert got.metadata["measured_forces"]["source"].endswith("suffix.csv")


@pytest.mark.parametrize("df, msg", [
    (pd.DataFrame({"clock": [0.0, 0.1], "force_resultant": [700.0, 800.0]}), "no 'time' column.*time_ms"),
    (pd.DataFrame({"time": [0.0, 0.1], "Kraft": [700.0, 800.0]}),
     "none of the force columns are known.*force_vertical"),
    (pd.DataFrame({"time": [5.0, 5.5], "force_resultant": [700.0, 800.0]}), "5-5.5 s does not overlap.*0-0.55 s"),
    (pd.DataFrame({"time_s": [0.0, 550.0], "force_resultant": [700.0, 800.0]}), "says seconds.*time_ms"),
    (pd.DataFrame({"time": [0.0, 0.5], "force_resultant_N": [0.7, 0.8]}), "say N but peak.*kN"),
    (pd.DataFrame({"time": [0.0, 0.5], "fz_N": [700.0, 800.0], "fx_kN": [0.1, 0.1]}), "different units"),
])
def test_each_bad_file_is_one_line_naming_the_fix(trial, df, msg):
    with pytest.raises(ParameterError, match=msg) as exc:
        ms.with_measured_forces(trial, df)
    assert "\n" not in str(exc.value)


def test_unknown_extra_columns_are_named_not_silently_dropped(trial):
    got, said = read(trial, clean_table().assign(sync=1.0))
    assert any("'sync'" in s and "ignored" in s for s in said)


def fake_result(t):
    data = pd.DataFrame({"time": t, "force_resultant": push(t), **components(t)})
    return SimpleNamespace(t=t, data=data)


@pytest.mark.parametrize("d_true", [0.0237, -0.0411, 0.0])
def test_a_shifted_file_is_aligned_back_within_a_sample(trial, d_true):
    # the force system's clock runs d_true behind the trial's: the event at trial time t is at t - d_true in the file
    tf = np.arange(-0.06, 0.61, 1e-3)
    table = pd.DataFrame({"time": tf, "force_resultant": push(tf + d_true), **components(tf + d_true)})
    tr, _ = read(trial, table)
    inputs = SimpleNamespace(measured=ms._measured_forces(tr), notes={})
    t_model = np.arange(0, 221) * 2.5e-3          # the model's output step
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        comp = ms.compare_forces(fake_result(t_model), inputs)
    ali = comp.details["alignment"]
    assert abs(ali["offset_s"] - d_true) < 0.1 / RATE          # a tenth of a trial sample
    row = comp.details["measured_forces"]["force_resultant"]
    assert row["time_offset_s"] == ali["offset_s"] and row["pearson_r"] > 0.9999
    assert abs(row["bias"]) < 1.0
    if d_true:
        assert row["pearson_r_unaligned"] < row["pearson_r"]
        said = [str(x.message) for x in w if issubclass(x.category, SkatesimWarning)]
        assert len(said) == 1 and f"{ali['offset_s']:+.4f} s" in said[0]
    # the tables made after the comparison see the shifted clock
    assert np.allclose(inputs.measured["time"] - inputs.measured["time_file_clock"], ali["offset_s"])


def test_alignment_can_be_switched_off_and_keeps_the_files_clock(trial):
    tf = np.arange(0.0, 0.551, 1e-3)
    tr, _ = read(trial, pd.DataFrame({"time": tf, "force_resultant": push(tf + 0.02)}))
    inputs = SimpleNamespace(measured=ms._measured_forces(tr), notes={})
    comp = ms.compare_forces(fake_result(np.arange(0, 221) * 2.5e-3), inputs, align=False)
    assert comp.details["alignment"] is None
    assert comp.details["measured_forces"]["force_resultant"]["pearson_r"] < 0.99


def test_align_measured_subsample_accuracy_independent_of_rates():
    # model at 400 Hz, measurement at 1 kHz, offsets anywhere between samples
    tq = np.arange(0, 221) * 2.5e-3
    tm = np.arange(0, 0.55, 1e-3)
    errs = []
    for d in np.linspace(-0.05, 0.05, 11) + 3.3e-4:
        a = ms.align_measured(tq, push(tq), tm, push(tm + d))
        errs.append(abs(a["offset_s"] - d))
    assert max(errs) < 1e-4, max(errs)


def _cli_trial(tmp_path):
    path = tmp_path / "angles.csv"
    n = T_TRIAL.size
    z = np.zeros(n)
    pd.DataFrame({"time": T_TRIAL, "lower_leg_phi": z + 0.3, "lower_leg_theta": z + 0.1, "lower_leg_psi": z + 0.6,
                  "upper_leg_phi": z + 0.3, "upper_leg_theta": z + 0.1, "upper_leg_psi": z - 0.2}
                 ).to_csv(path, index=False)
    return path


@pytest.mark.parametrize("content, model, msg", [
    ("clock,force_resultant\n0,700\n0.5,800\n", "ski-leg-inverse", "no 'time' column"),
    ("time,Kraft\n0,700\n0.5,800\n", "ski-leg-inverse", "none of the force columns are known"),
    ("time,force_resultant\n10,700\n10.5,800\n", "ski-leg-inverse", "does not overlap"),
    ("time,force_resultant\n0,700\n0.5,800\n", "ski-leg-forward", "representative stride"),
    ("time,force_resultant\n0,700\n0.5,800\n", "three-mass-2d", "ski-leg-inverse only"),
])
def test_cli_refuses_bad_measured_files_in_one_line_and_writes_nothing(tmp_path, capsys, content, model, msg):
    meas = tmp_path / "forces.csv"
    meas.write_text(content)
    out = tmp_path / "out"
    code = main(["analyze", str(_cli_trial(tmp_path)), "--model", model, "--measured", str(meas),
                 "--out", str(out), "--no-report"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and msg in err and len(err.splitlines()) == 1, err
    assert not out.exists()
    if model == "ski-leg-inverse":
        assert str(meas) in err


@pytest.mark.slow
def test_bundled_case_a_shifted_ms_kn_file_of_the_models_own_force_is_aligned_back(tmp_path):
    # The measurement is the model's own resultant (+20 N), written in ms and kN on a clock 31.3 ms behind.
    from skatesim.io import read_trial
    from skatesim.ski import inverse as inv
    from skatesim.virtual.examples import example_path

    tr = read_trial(example_path("ski-skating-bruzzo2016"))
    p = inv.MODEL.resolve_params(None, tr.metadata)[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = inv.MODEL.simulate(inv.MODEL.inputs_from(tr), p, h=5e-3)
        f = res.data["force_resultant"].to_numpy()
        tf = np.arange(-0.05, 0.6, 1e-3)
        d_true = 0.0313
        for d, want in ((d_true, d_true), (0.0, 0.0)):
            y = np.interp(tf + d, res.t, f, left=np.nan, right=np.nan) + 20.0
            ok = np.isfinite(y)
            path = tmp_path / f"binding_{d}.csv"
            pd.DataFrame({"Time (ms)": 1000 * tf[ok], "Fres (kN)": y[ok] / 1000}).to_csv(path, index=False)
            inputs = inv.MODEL.inputs_from(ms.with_measured_forces(tr, path))
            comp = ms.compare_forces(res, inputs)
            row = comp.details["measured_forces"]["force_resultant"]
            assert abs(row["time_offset_s"] - want) < 0.1 / 500, row
            assert abs(row["bias"] + 20.0) < 1.0 and row["pearson_r"] > 0.999


def test_a_file_with_the_vertical_force_only_is_aligned_on_it(trial):
    tf = np.arange(0.0, 0.6, 1e-3)
    tr, _ = read(trial, pd.DataFrame({"t": tf, "Fz": components(tf - 0.015)["force_vertical"]}))
    inputs = SimpleNamespace(measured=ms._measured_forces(tr), notes={})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        comp = ms.compare_forces(fake_result(np.arange(0, 221) * 2.5e-3), inputs)
    assert comp.details["alignment"]["signal"] == "force_vertical"
    assert abs(comp.details["alignment"]["offset_s"] + 0.015) < 0.1 / RATE
