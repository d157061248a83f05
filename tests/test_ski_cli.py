"""The ski-skating models from the command line: the bundled example trials, trial files, measured forces."""

import json

import numpy as np
import pandas as pd

from skatesim.cli import main
from skatesim.virtual.examples import example_path


def test_inverse_example_end_to_end_with_measured_forces(tmp_path, capsys):
    out = tmp_path / "inv"
    assert main(["analyze", "--example", "ski-skating-bruzzo2016", "--model", "ski-leg-inverse",
                 "--out", str(out), "--no-report"]) == 0
    res = pd.read_csv(out / "results.csv")
    for c in ("time", "force_propulsive", "force_lateral", "force_vertical", "force_resultant",
              "ski_com_x", "lower_leg_com_z", "upper_leg_com_y"):
        assert c in res
    comp = res[["force_propulsive", "force_lateral", "force_vertical"]].to_numpy()
    np.testing.assert_allclose(np.linalg.norm(comp, axis=1), res["force_resultant"], rtol=0, atol=1e-5)  # results.csv keeps 1e-6 N
    s = json.loads((out / "summary.json").read_text())
    assert set(s["body_masses"]) >= {"ski", "lower_leg", "upper_leg"}
    # A "measurement": the model's own resultant plus a known bias of 20 N -> Bland-Altman bias -20 N.
    meas = pd.DataFrame({"time": res["time"], "force_resultant": res["force_resultant"] + 20.0})
    mpath = tmp_path / "measured.csv"
    meas.to_csv(mpath, index=False)
    out2 = tmp_path / "inv2"
    assert main(["analyze", "--example", "ski-skating-bruzzo2016", "--model", "ski-leg-inverse",
                 "--measured", str(mpath), "--out", str(out2)]) == 0
    s2 = json.loads((out2 / "summary.json").read_text())
    m = s2["measured_forces"]["force_resultant"]
    assert abs(abs(m["bias"]) - 20.0) < 1e-4 and m["pearson_r"] > 0.999999
    assert (out2 / "report.html").exists()


def test_ski_models_read_trial_files_and_name_missing_columns(tmp_path, capsys):
    out = tmp_path / "file"
    assert main(["analyze", str(example_path("ski-skating-bruzzo2016")), "--model", "ski-leg-inverse",
                 "--out", str(out), "--no-report"]) == 0
    assert json.loads((out / "summary.json").read_text())["trial"] == "ski-skating-bruzzo2016"
    capsys.readouterr()
    bad = tmp_path / "angles.csv"
    pd.DataFrame({"time": np.arange(50) / 100.0, "lower_leg_phi": np.zeros(50)}).to_csv(bad, index=False)
    assert main(["analyze", str(bad), "--model", "ski-leg-inverse", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "lower_leg_theta" in err and "upper_leg_psi" in err
