"""The verification studies (Schwab et al. sections 6.2, 6.3): sensitivity and false data on a
virtual trial with known parameters, and the `study` / `glide` commands.

Split from test_identify.py with test_identify_fit.py and test_identify_uncertainty.py."""

import json

import pandas as pd
import pytest

from skatesim.cli import main
from skatesim.identify.studies import false_data, sensitivity
from skatesim.io.native import write_trial
from skatesim.models import three_mass_2d as M
from skatesim.virtual.skater import RIDERS, make_trial

TRUE = M.ThreeMassParams(**RIDERS[1])


@pytest.fixture(scope="module")
def clean(rider1_clean):
    """Rider 1, 4 noise-free strokes: (trial, inputs) (session-cached in conftest.py)."""
    return rider1_clean


def test_sensitivity_minimum_at_the_true_values(clean):
    _, inputs = clean
    df = sensitivity(M, inputs, TRUE, span=0.2, points=5, show_progress=False)
    for name, d in df.groupby("parameter"):
        best = d.loc[d["J_min"].idxmin()]
        assert bool(best["nominal"]), (name, d)
    # The mass is the most sensitive parameter (Schwab et al. section 6.2).
    rise = {n: d["J_min"].max() - d["J_min"].min() for n, d in df.groupby("parameter")}
    assert rise["mass"] > rise["alpha"] and rise["mass"] > rise["k1"]


@pytest.mark.slow
def test_false_data_minimum_at_zero_amplitude(clean):
    _, inputs = clean
    df = false_data(M, inputs, TRUE, amplitudes=[-0.2, 0.0, 0.2], directions=("x", "y"), show_progress=False)
    for d, sel in df.groupby("direction"):
        j = sel.set_index("A")["J_min"]
        assert j[0.0] < j[-0.2] and j[0.0] < j[0.2], (d, j)


def test_cli_studies_and_glide(tmp_path, capsys):
    trial, _ = make_trial(TRUE, n_strokes=3, lead=0.305, name="short")
    path = str(write_trial(trial, tmp_path / "short.csv")[0])
    out = tmp_path / "sens"
    assert main(["study", "sensitivity", path, "--points", "3", "--out", str(out)]) == 0
    df = pd.read_csv(out / "sensitivity.csv")
    assert set(df["parameter"]) == {"alpha", "k1", "mass"} and len(df) == 9
    assert (out / "fig_sensitivity.png").exists() and (out / "report.html").exists()
    out = tmp_path / "glide"
    assert main(["glide", "--out", str(out)]) == 0
    g = json.loads((out / "summary.json").read_text())
    text = json.dumps(g)
    assert "k1" in text and "mu" in text
    assert (out / "fig_glide.png").exists()
