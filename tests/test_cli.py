"""The `skatesim` command end to end: the bundled example, a virtual trial with
known truth, and every bad-input path a new user would hit."""

import json

import numpy as np
import pandas as pd
import pytest

from skatesim.cli import main
from skatesim.io.native import write_trial
from skatesim.models.three_mass_2d import ThreeMassParams
from skatesim.virtual.skater import RIDERS, make_trial

SPEC_COLUMNS = ["time", "body_x", "body_y", "body_vx", "body_vy", "body_ax", "body_ay",
                "skate_l_x", "skate_l_y", "skate_r_x", "skate_r_y",
                "skate_l_force_lateral", "skate_r_force_lateral", "skate_l_normal", "skate_r_normal",
                "skate_l_leg_power", "skate_r_leg_power", "active"]


@pytest.fixture(scope="module")
def example_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "out"
    code = main(["analyze", "--out", str(out)])
    return code, out


def test_default_example_end_to_end(example_run, capsys):
    code, out = example_run
    assert code == 0
    res = pd.read_csv(out / "results.csv")
    assert list(res.columns[: len(SPEC_COLUMNS)]) == SPEC_COLUMNS
    assert set(res["active"]) == {"l", "r"}
    # Lateral force is zero on the skate that is off the ice, positive push on the active one.
    for side in "lr":
        off = res["active"] != side
        assert np.all(res.loc[off, f"skate_{side}_force_lateral"] == 0)
        assert res.loc[~off, f"skate_{side}_force_lateral"].max() > 300
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model"] == "three-mass-2d"
    for name in ("mass", "alpha", "k1", "mu", "g"):
        assert summary["parameters"][name]["source"]
    assert summary["parameters"]["mass"]["source"] == "trial metadata"
    assert 28 < summary["mean_speed_kmh"] < 35
    assert summary["metrics"]["J_min"] is not None
    assert {"E", "R", "RMSE"} <= set(summary["metrics"]["variables"]["body_x"])
    e = summary["energy"]
    assert abs(e["residual"]) < 1e-3 * abs(e["work_legs"])
    html = (out / "report.html").read_text()
    assert html.count("<img") >= 6 and "J" in html and "min" in html and "Energy" in html


def test_examples_lists_bundled(capsys):
    assert main(["examples"]) == 0
    assert "speed-skating-straight" in capsys.readouterr().out


def test_set_parameters_are_used_and_reported(tmp_path, capsys):
    out = tmp_path / "o"
    code = main(["analyze", "--example", "speed-skating-straight", "--set", "mass=80", "--set", "alpha=0.682",
                 "--set", "k1=0.153", "--out", str(out), "--no-report"])
    assert code == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["parameters"]["mass"] == {"value": 80.0, "unit": "kg", "source": "user (--set)"}
    assert s["parameters"]["alpha"]["value"] == 0.682
    assert "user (--set)" in capsys.readouterr().out
    assert not (out / "report.html").exists()


def test_virtual_trial_with_known_truth(tmp_path):
    """The acceptance criterion on a trial the pipeline has not seen: noise-free
    virtual skater, no steer columns, analysed from the files by the CLI."""
    params = ThreeMassParams(**RIDERS[2], mu=0.004)
    trial, truth = make_trial(params, n_strokes=5, lead=0.2, speed=8.8, name="unseen")
    write_trial(trial, tmp_path / "unseen.csv")
    out = tmp_path / "out"
    code = main(["analyze", str(tmp_path / "unseen.csv"), "--set", "alpha=0.682", "--set", "k1=0.153",
                 "--set", "mu=0.004", "--out", str(out), "--no-report"])
    assert code == 0
    res = pd.read_csv(out / "results.csv")
    c = truth.columns
    assert np.max(np.hypot(res["body_x"] - c["body_x"], res["body_y"] - c["body_y"])) < 0.05
    assert np.max(np.abs(res["body_vx"] - c["body_vx"])) < 0.05
    peak = np.max(c["skate_l_force_lateral"])
    for side in "lr":
        err = np.abs(res[f"skate_{side}_force_lateral"] - c[f"skate_{side}_force_lateral"])
        assert np.max(err) < 0.05 * peak


# --------------------------------------------------------------------------- bad input
@pytest.fixture(scope="module")
def example_frame(example_trial):
    trial = example_trial("speed-skating-straight")  # session-cached (conftest.py)
    return trial.to_pandas(), dict(trial.metadata)


def _write(tmp_path, df, meta, name="bad"):
    csv = tmp_path / f"{name}.csv"
    df.to_csv(csv, index=False)
    if meta is not None:
        (tmp_path / f"{name}.json").write_text(json.dumps(meta))
    return csv


def _fails(capsys, args, *needles):
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith("skatesim: error:")
    for n in needles:
        assert n in err, err
    return err


def _meta(meta):
    return {k: v for k, v in meta.items() if k not in ("conversions", "warnings", "gap_filling")}


def test_missing_columns_named_and_nothing_written(tmp_path, capsys, example_frame):
    df, meta = example_frame
    csv = _write(tmp_path, df.drop(columns=["skate_r_y", "body_y"]), _meta(meta))
    out = tmp_path / "out"
    _fails(capsys, ["analyze", str(csv), "--out", str(out)], "skate_r_y", "body_y", "three-mass-2d")
    assert not out.exists()


def test_gap_refused_naming_signal_and_time_then_filled_or_windowed(tmp_path, capsys, example_frame):
    df, meta = example_frame
    df = df.copy()
    df.loc[100:102, "skate_l_x"] = np.nan
    t_gap = float(df.loc[100, "time"])
    csv = _write(tmp_path, df, _meta(meta))
    out = tmp_path / "out"
    err = _fails(capsys, ["analyze", str(csv), "--out", str(out)], "skate_l_x", "--fill-gaps", "--window auto")
    assert f"{t_gap:9.4f}" in err  # the gap's time range, not only its existence
    assert not out.exists()
    assert main(["analyze", str(csv), "--fill-gaps", "0.05", "--out", str(out), "--no-report"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    (filled,) = summary["gaps"]["filled"]
    assert filled["signal"] == "skate_l_x" and filled["samples"] == 3 and filled["method"] == "linear"
    res = pd.read_csv(out / "results.csv")
    assert res["time"].iloc[0] == pytest.approx(df["time"].iloc[0])
    # --window auto: the longest valid stretch is after the gap (more samples there than before it).
    out2 = tmp_path / "out2"
    assert main(["analyze", str(csv), "--window", "auto", "--out", str(out2), "--no-report"]) == 0
    summary = json.loads((out2 / "summary.json").read_text())
    assert summary["window"]["t_start"] == pytest.approx(float(df.loc[103, "time"]))
    assert summary["window"]["t_end"] == pytest.approx(float(df["time"].iloc[-1]))
    assert summary["gaps"]["remaining_in_window"] == []
    assert any("--window auto" in w for w in summary["warnings"])


def test_spare_signal_with_gaps_does_not_stop_the_model(tmp_path, capsys, example_frame):
    df, meta = example_frame
    df = df.copy()
    df["marker_extra_x"] = df["body_x"]
    df.loc[10:40, "marker_extra_x"] = np.nan
    csv = _write(tmp_path, df, _meta(meta))
    out = tmp_path / "out"
    assert main(["analyze", str(csv), "--out", str(out), "--no-report"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert [g["signal"] for g in summary["gaps"]["recorded"]] == ["marker_extra_x"]
    assert "window" not in summary


def test_non_increasing_time(tmp_path, capsys, example_frame):
    df, meta = example_frame
    df = df.copy()
    df.loc[50, "time"] = df.loc[49, "time"]
    _fails(capsys, ["analyze", str(_write(tmp_path, df, _meta(meta))), "--out", str(tmp_path / "o")],
           "time", "duplicate")


def test_millimetres_labelled_metres(tmp_path, capsys, example_frame):
    df, meta = example_frame
    df = df.copy()
    for c in ("body_x", "body_y", "skate_l_x", "skate_l_y", "skate_r_x", "skate_r_y"):
        df[c] *= 1000.0
    _fails(capsys, ["analyze", str(_write(tmp_path, df, _meta(meta))), "--out", str(tmp_path / "o")], "mm")


def test_trial_too_short(tmp_path, capsys, example_frame):
    df, meta = example_frame
    short = df[df["time"] < 0.9]
    _fails(capsys, ["analyze", str(_write(tmp_path, short, _meta(meta))), "--out", str(tmp_path / "o")],
           "switch")


def test_mass_required(tmp_path, capsys, example_frame):
    df, meta = example_frame
    meta = _meta(meta)
    meta.pop("mass")
    _fails(capsys, ["analyze", str(_write(tmp_path, df, meta)), "--out", str(tmp_path / "o")],
           "mass", "--set mass=")


def test_bad_parameters(tmp_path, capsys):
    out = str(tmp_path / "o")
    _fails(capsys, ["analyze", "--set", "alpha=1.5", "--out", out], "alpha", "range")
    _fails(capsys, ["analyze", "--set", "speed=3", "--out", out], "speed", "known")
    _fails(capsys, ["analyze", "--set", "k1", "--out", out], "NAME=VALUE")
    _fails(capsys, ["analyze", "--model", "four-mass", "--out", out], "four-mass", "three-mass-2d")
    _fails(capsys, ["analyze", "--example", "nope", "--out", out], "nope", "speed-skating-straight")
    _fails(capsys, ["analyze", str(tmp_path / "missing.csv"), "--out", out], "missing.csv")
    assert not (tmp_path / "o").exists()
