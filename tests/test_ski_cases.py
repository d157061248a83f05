"""The bundled paper cases (Bruzzo et al. 2013, Bruzzo et al. (Sports Engineering)): coefficients as published,
the cos-first reading, the chosen body axes."""

import itertools
import math

import numpy as np
import pytest

from skatesim.errors import ParameterError
from skatesim.mechanics.rotations import rotation_matrix
from skatesim.ski import forward as fwd
from skatesim.ski import inverse as inv
from skatesim.ski.cases import CASES, TABLE3, TABLE4, bruzzo2016_inputs, get_case

T = np.linspace(0.0, 0.55, 111)


def _printed(w, a0, ab, t):
    """Eq. 22 as printed: a_k sin + b_k cos."""
    return a0 + sum(a * np.sin((k + 1) * w * t) + b * np.cos((k + 1) * w * t) for k, (a, b) in enumerate(ab))


def _cos_first(w, a0, ab, t):
    return a0 + sum(a * np.cos((k + 1) * w * t) + b * np.sin((k + 1) * w * t) for k, (a, b) in enumerate(ab))


def test_tables_read_cos_first_give_angles_and_printed_reading_does_not():
    for table in (TABLE3, TABLE4):
        for name, (w, a0, ab) in table.items():
            assert np.max(np.abs(_cos_first(w, a0, ab, T))) < 2.1, name          # radians, < 120 deg
    # the printed convention sends the psi angles to hundreds of thousands of radians
    assert np.min(np.abs(_printed(*TABLE3["psi2"], T))) > 1e4
    assert np.min(np.abs(_printed(*TABLE4["psi3"], T))) > 1e4


def test_case_inputs_are_the_published_coefficients():
    inp = bruzzo2016_inputs("l")
    for f, key in zip(inp.lower_leg, ("phi2", "theta2", "psi2")):
        np.testing.assert_allclose(f(T), _cos_first(*TABLE3[key], T), rtol=1e-9, atol=1e-9)
    for f, key in zip(inp.upper_leg, ("phi3", "theta3", "psi3")):
        np.testing.assert_allclose(f(T), _cos_first(*TABLE4[key], T), rtol=1e-9, atol=1e-9)
    assert TABLE3["psi2"][1] == 89211.1 and TABLE4["psi3"][2][0] == (-408046.0, -102584.0)


def test_case_parameters_are_table_values_and_valid():
    c16 = CASES["ski-skating-bruzzo2016"]
    p, info = inv.resolve_params(None, c16.parameters)
    assert (p.mass, p.height, p.ski_weight, p.mu, p.air_density) == (80.0, 1.83, 24.0, 0.15, 1.316)
    assert (p.upper_leg_length, p.lower_leg_length, p.duration) == (0.4288, 0.4489, 0.55)
    assert p.skating_angle == pytest.approx(math.radians(16.5))
    assert info["mu"]["source"].startswith("Bruzzo et al. (Sports Engineering) Table 2")
    c13 = CASES["ski-skating-bruzzo2013"]
    q, _ = fwd.resolve_params(None, c13.parameters)
    assert (q.mass, q.upper_leg_length, q.lower_leg_length, q.phase_time, q.strides, q.initial_speed) == \
        (80.0, 0.6, 0.5, 0.59, 30.0, 0.0)
    assert q.skating_angle == pytest.approx(math.radians(15.0))
    for c in CASES.values():
        assert c.model in ("ski-leg-inverse", "ski-leg-forward") and c.description
    with pytest.raises(ParameterError, match="unknown ski case"):
        get_case("nope")


def _posture_ok(shank_axis, thigh_axis):
    inp = bruzzo2016_inputs("l")
    lower = np.column_stack([f(T) for f in inp.lower_leg])
    upper = lower.copy()
    upper[:, 2] = inp.upper_leg[2](T)
    s = rotation_matrix(lower, "ZXY") @ shank_axis
    h = rotation_matrix(upper, "ZXY") @ thigh_axis
    flex = np.degrees(np.arccos(np.clip(np.sum(s * h, axis=1), -1, 1)))
    # knee above ankle, hip above knee, flexion 0-90 deg, knee ahead of the ankle-hip line
    ah = s + h
    off = s - ah * (np.sum(s * ah, axis=1) / np.sum(ah * ah, axis=1))[:, None]
    return bool(np.all(s[:, 2] > 0) and np.all(h[:, 2] > 0) and np.all(flex < 90) and np.all(off[:, 0] > 0))


def test_only_the_chosen_body_axes_give_an_anatomical_leg():
    axes = [np.array(v, float) * sgn for v in np.eye(3) for sgn in (1, -1)]
    hinge_perp = [a for a in axes if a[1] == 0]          # segment axes perpendicular to the hinge (body y)
    good = [(tuple(a), tuple(b)) for a, b in itertools.product(hinge_perp, hinge_perp) if _posture_ok(a, b)]
    assert good == [(tuple(inv.SHANK_AXIS), tuple(inv.THIGH_AXIS))]
