"""Parameter identification (Schwab et al. section 3.7) as round trips on virtual trials with known
parameters: noise-free fits, fits from the bounds, the CLI fitting several trials.

Split from test_identify.py with test_identify_uncertainty.py and test_identify_studies.py
(one file per xdist worker under --dist loadfile)."""

import json
from dataclasses import replace

import pandas as pd
import pytest

from skatesim.cli import main
from skatesim.identify.fit import FIT_BOUNDS, fit_parameters
from skatesim.io.native import write_trial
from skatesim.models import three_mass_2d as M
from skatesim.virtual.skater import RIDERS, make_trial

TRUE = M.ThreeMassParams(**RIDERS[1])


@pytest.fixture(scope="module")
def clean(rider1_clean):
    """Rider 1, 4 noise-free strokes: (trial, inputs) (session-cached in conftest.py)."""
    return rider1_clean


def test_noise_free_fit_recovers_alpha_and_k1(clean):
    _, inputs = clean
    start = replace(TRUE, alpha=0.45, k1=0.22)
    fit = fit_parameters(M, inputs, start, ["alpha", "k1"])
    assert abs(fit.fitted["alpha"] - TRUE.alpha) < 0.02
    assert abs(fit.fitted["k1"] - TRUE.k1) < 0.05 * TRUE.k1
    assert fit.n_simulations > 10 and fit.objective < 1e-3
    assert len(fit.starts) == 3          # several starts, the best one reported
    assert fit.objective == min(s["J_min"] for s in fit.starts)


def test_fit_started_at_the_bounds_converges(clean):
    _, inputs = clean
    lo = [FIT_BOUNDS["alpha"][0], FIT_BOUNDS["k1"][0]]
    hi = [FIT_BOUNDS["alpha"][1], FIT_BOUNDS["k1"][1]]
    for start in (lo, hi):
        fit = fit_parameters(M, inputs, TRUE, ["alpha", "k1"], starts=[start])
        assert abs(fit.fitted["alpha"] - TRUE.alpha) < 0.02, start
        assert abs(fit.fitted["k1"] - TRUE.k1) < 0.05 * TRUE.k1, start


def test_unknown_fit_parameter_is_a_clear_error(clean):
    from skatesim.errors import ParameterError
    with pytest.raises(ParameterError, match="speed"):
        fit_parameters(M, clean[1], TRUE, ["speed"])


@pytest.mark.slow
def test_cli_fit_several_trials_and_limits(tmp_path, capsys):
    paths = []
    for rider, name in ((1, "r1"), (4, "r4")):
        p = M.ThreeMassParams(**RIDERS[rider])
        trial, _ = make_trial(p, n_strokes=3, lead=0.305, name=name)
        paths.append(str(write_trial(trial, tmp_path / f"{name}.csv")[0]))
    out = tmp_path / "out"
    code = main(["analyze", *paths, "--fit", "alpha,k1", "--bootstrap", "0", "--leg-length", "0.5",
                 "--out", str(out), "--no-report"])
    assert code == 0, capsys.readouterr().err
    table = pd.read_csv(out / "riders.csv")
    assert list(table["trial"]) == ["r1", "r4"]
    assert table.loc[1, "k1"] == pytest.approx(RIDERS[4]["k1"], rel=0.05)
    s = json.loads((out / "r1" / "summary.json").read_text())
    assert set(s["fitted"]) == {"alpha", "k1"}
    assert s["fit"]["n_simulations"] > 0 and s["fit"]["uncertainty"]["k1"] > 0
    assert s["parameters"]["k1"]["source"].startswith("fitted")
    # The skate is further than 0.5 m from the body point: the leg-length check fires.
    assert any("leg" in w and "0.5" in w for w in s["warnings"])
