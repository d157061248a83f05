"""Identification on a noisy virtual trial: accuracy, noise bootstrap and combined uncertainty
(Schwab et al. sections 3.7, 6.3).

Split from test_identify.py with test_identify_fit.py and test_identify_studies.py."""

import pytest

from skatesim.identify.fit import combined_uncertainty, fit_parameters, identifiability, noise_bootstrap
from skatesim.models import three_mass_2d as M
from skatesim.virtual.skater import RIDERS

TRUE = M.ThreeMassParams(**RIDERS[1])


@pytest.fixture(scope="module")
def noisy(rider1_noisy):
    """Rider 1, 8 strokes with EXAMPLE_NOISE: (trial, inputs) (session-cached in conftest.py)."""
    return rider1_noisy


@pytest.mark.slow
def test_noisy_fit_within_tolerance_and_uncertainty_covers(noisy):
    """Noise: 5 mm positions, 2 deg lean, 42 N forces (EXAMPLE_NOISE), no steer columns."""
    trial, inputs = noisy
    fit = fit_parameters(M, inputs, TRUE, ["alpha", "k1"])
    assert abs(fit.fitted["alpha"] - TRUE.alpha) < 0.05
    assert abs(fit.fitted["k1"] - TRUE.k1) < 0.15 * TRUE.k1
    boot = noise_bootstrap(M, trial, fit, replicates=3)
    unc = combined_uncertainty(fit, boot)
    for name in ("alpha", "k1"):
        assert unc[name] > 0
        assert abs(fit.fitted[name] - getattr(TRUE, name)) < 3 * unc[name]
    # With positions, lean and forces, alpha and k1 are identified: nothing is flagged.
    assert identifiability(fit.fitted, unc, fit.bounds, trial.columns) == []
    # The bootstrap saw noise of the size in the data.
    assert boot["noise"]["position_m"] == pytest.approx(0.005, rel=0.3)


@pytest.mark.slow
def test_drag_and_friction_together_are_named_as_not_identified(noisy):
    """At a steady speed air drag k1 v^2 and friction mu m g act alike: fitted together, neither is
    identified, and the fit says so and what would separate them (a glide test)."""
    trial, inputs = noisy
    fit = fit_parameters(M, inputs, TRUE, ["k1", "mu"])
    rows = identifiability(fit.fitted, combined_uncertainty(fit, None), fit.bounds, trial.columns)
    assert {r["parameter"] for r in rows} == {"k1", "mu"}
    assert all(r["share"] >= 0.25 and "glide" in r["message"] for r in rows)
