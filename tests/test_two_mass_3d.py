"""Physics checks of the ``two-mass-3d`` model (van der Kruk et al.).

Two point masses: body B with ``m_B = (1 - eta) m`` and the active skate S
with ``m_S = eta m`` (the inactive skate is massless); air drag on B only;
Coulomb friction ``mu m g`` along the active blade; the skate stays on the
ice (z = 0) and the body height is prescribed, so the vertical ice force is
``F_z = m_B (g + z_B'') + m_S g``.

Every expected value below is computed here from first principles (Newton's
second law, the work-energy theorem, the no-slip constraint, an exact
reduction to the three-mass equations, known crossing times), using only the
model's output columns, never the model's own internal numbers.
Project frame: x forward, y LEFT, z up; steer = heading from +x, counter-clockwise.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from skatesim.cli import main
from skatesim.io.native import read_trial
from skatesim.kinematics.contact import double_stance, switches_from_equal_force
from skatesim.kinematics.leg_extension import blade_axes
from skatesim.models import three_mass_2d, three_mass_equations as eqs, two_mass_3d
from skatesim.models.three_mass_2d import ThreeMassParams
from skatesim.models.two_mass_3d import TwoMassParams, from_paper_frame, to_paper_frame
from skatesim.signals.fourier import FourierSeries, PiecewiseSeries
from skatesim.virtual.examples import example_path
from skatesim.virtual.skater import Pattern, _height_series, make_trial, pattern_inputs, steady_pattern

PARAMS = TwoMassParams(mass=65.0)
PATTERN = Pattern(u_touch=0.05, u_lift=-0.05)
LEAD = 0.305
SIDES = ("l", "r")


def masses(p):
    return (1 - p.eta) * p.mass, p.eta * p.mass


def _const(value):
    return FourierSeries(c0=value, c1=0.0, a=[0.0], b=[0.0], period=1.0, t_ref=0.0, window=(0.0, 1.0))


@pytest.fixture(scope="module")
def virtual():
    """Noise-free 3D virtual trial (4 strokes) and its truth (exact pattern inputs, RK4 at 1 ms)."""
    trial, truth = make_trial(PARAMS, pattern=PATTERN, n_strokes=4, lead=LEAD)
    return trial, truth


@pytest.fixture(scope="module")
def steady():
    """The steady pattern and start state of the same skater (for hand-built pattern inputs)."""
    return steady_pattern(PARAMS, PATTERN)


def pattern_3d_inputs(pattern, t, state0, height, t_first_switch=0.0):
    """Exact pattern inputs plus a prescribed body height (a FourierSeries or a constant)."""
    inputs = pattern_inputs(pattern, t, state0, t_first_switch=t_first_switch)
    z = _const(height) if np.isscalar(height) else height
    n = len(inputs.schedule.sides)
    return replace(inputs, vertical={"z": PiecewiseSeries(inputs.schedule.breaks, (z,) * n)})


# --------------------------------------------------------------------------- 1. Newton in 3D
def test_newton_second_law_in_3d(virtual):
    """Horizontal: m_B a_B + m_S a_S = air drag on B + friction + lateral force of the active skate.
    Vertical: F_z - m g = m_B z_B'' (the skate does not move vertically)."""
    _, truth = virtual
    c, p = truth.columns, PARAMS
    mB, mS = masses(p)
    active = np.asarray(c["active"])
    assert set(active) == {"l", "r"}
    vB = np.array([c["body_vx"], c["body_vy"]])
    ma = mB * np.array([c["body_ax"], c["body_ay"]])
    F = -p.k1 * np.hypot(*vB) * vB                      # all air drag on the body (van der Kruk et al.)
    Fz = np.zeros(active.size)
    for side in SIDES:
        on = active == side
        ma = ma + on * mS * np.array([c[f"skate_{side}_ax"], c[f"skate_{side}_ay"]])
        t_hat, n_out = blade_axes(c[f"skate_{side}_steer"], side)
        F = F + c[f"skate_{side}_force_friction"] * t_hat.T + c[f"skate_{side}_force_lateral"] * (-n_out.T)
        Fz = Fz + c[f"skate_{side}_force_vertical"]
        # Inactive skate: no force at all; the skate on the ice stays at z = 0.
        for q in ("force_lateral", "force_friction", "force_vertical", "force_total"):
            np.testing.assert_array_equal(c[f"skate_{side}_{q}"][~on], 0.0)
        np.testing.assert_array_equal(c[f"skate_{side}_z"], 0.0)
        # Friction mu m g against the motion (the skate moves forward along its blade).
        np.testing.assert_allclose(c[f"skate_{side}_force_friction"][on], -p.mu * p.mass * p.g)
        along = t_hat[on, 0] * c[f"skate_{side}_vx"][on] + t_hat[on, 1] * c[f"skate_{side}_vy"][on]
        assert np.all(along > 3.0)
        # Magnitude of the whole ice force vector (lateral, vertical, friction).
        total = np.sqrt(c[f"skate_{side}_force_lateral"] ** 2 + c[f"skate_{side}_force_vertical"] ** 2
                        + c[f"skate_{side}_force_friction"] ** 2)
        np.testing.assert_allclose(c[f"skate_{side}_force_total"], total, rtol=1e-12, atol=0)
    tol = 1e-6 * p.mass * p.g
    np.testing.assert_allclose(ma, F, rtol=0, atol=tol)
    np.testing.assert_allclose(Fz - p.mass * p.g, mB * c["body_az"], rtol=0, atol=tol)
    # Non-trivial: the lateral force drives the motion, the body really moves up and down.
    assert np.abs(F[1]).max() > 100.0
    assert np.ptp(c["body_z"]) > 0.05 and np.abs(c["body_az"]).max() > 1.0


def test_vertical_columns_are_derivatives_and_follow_the_prescribed_height(virtual, steady):
    _, truth = virtual
    c, t = truth.columns, truth.t
    dt = t[1] - t[0]
    # The height of make_trial: z0 + a1 cos(w s) + a2 cos(2 w s), w = 2 pi / (T/2), s since the last switch.
    T = steady[0].period
    z0, a1, a2 = 0.95, 0.03, 0.015                   # make_trial's default height
    w = 2 * np.pi / (T / 2)
    s = t - LEAD
    np.testing.assert_allclose(c["body_z"], z0 + a1 * np.cos(w * s) + a2 * np.cos(2 * w * s), atol=1e-12)
    np.testing.assert_allclose(c["body_vz"], -a1 * w * np.sin(w * s) - 2 * a2 * w * np.sin(2 * w * s), atol=1e-10)
    np.testing.assert_allclose(c["body_az"], -a1 * w**2 * np.cos(w * s) - 4 * a2 * w**2 * np.cos(2 * w * s),
                               atol=1e-8)
    # And independently of the closed form: central differences of the columns.
    i = np.arange(2, t.size - 2)
    d = lambda f: (-f[i + 2] + 8 * f[i + 1] - 8 * f[i - 1] + f[i - 2]) / (12 * dt)  # noqa: E731
    np.testing.assert_allclose(c["body_vz"][i], d(c["body_z"]), atol=1e-5)
    np.testing.assert_allclose(c["body_az"][i], d(c["body_vz"]), atol=1e-3)


def test_local_forces_rotate_the_ice_force_by_the_lean(virtual):
    """N = F_z cos(lean) + F_T sin(lean), L = F_T cos(lean) - F_z sin(lean), with the trial's lean.

    The virtual trial leans the blade so that the ice force lies in the blade
    plane (lean = atan2(F_T, F_z)); a model fed back that lean must then give a
    local lateral force ~ 0 and a normal force ~ |(F_T, F_z)|.
    """
    trial, truth = virtual
    inputs = two_mass_3d.inputs_from(trial)
    c = two_mass_3d.simulate(inputs, PARAMS).columns
    active = np.asarray(c["active"])
    for side in SIDES:
        on = active == side
        lean = np.asarray(trial[f"skate_{side}_lean"], float)
        F_T, F_z = c[f"skate_{side}_force_lateral"], c[f"skate_{side}_force_vertical"]
        np.testing.assert_allclose(c[f"skate_{side}_normal"][on],
                                   (F_z * np.cos(lean) + F_T * np.sin(lean))[on], rtol=1e-12)
        np.testing.assert_allclose(c[f"skate_{side}_force_local_lateral"][on],
                                   (F_T * np.cos(lean) - F_z * np.sin(lean))[on], rtol=1e-12, atol=1e-9)
        np.testing.assert_array_equal(c[f"skate_{side}_normal"][~on], 0.0)
        peak = np.abs(truth.columns[f"skate_{side}_force_vertical"]).max()
        assert np.abs(c[f"skate_{side}_force_local_lateral"][on]).max() < 0.03 * peak
        np.testing.assert_allclose(c[f"skate_{side}_normal"][on], np.hypot(F_T, F_z)[on], rtol=1e-3)
    # Without lean angles the local forces are not defined (NaN), the global ones are.
    nolean = two_mass_3d.simulate(replace(inputs, lean={"l": None, "r": None}), PARAMS).columns
    assert np.all(np.isnan(nolean["skate_l_normal"])) and np.all(np.isnan(nolean["skate_r_force_local_lateral"]))
    assert np.all(np.isfinite(nolean["skate_l_force_vertical"]))


# --------------------------------------------------------------------------- 2. no slip
def test_no_lateral_slip_of_the_active_skate(virtual):
    _, truth = virtual
    c = truth.columns
    active = np.asarray(c["active"])
    for side in SIDES:
        on = active == side
        psi = c[f"skate_{side}_steer"][on]
        across = -np.sin(psi) * c[f"skate_{side}_vx"][on] + np.cos(psi) * c[f"skate_{side}_vy"][on]
        assert np.max(np.abs(across)) < 1e-9
    assert truth.diagnostics["constraint_residual_max"] < 1e-9


# --------------------------------------------------------------------------- 3. energy
def test_energy_balance_and_vertical_work(virtual):
    _, truth = virtual
    c, p, e = truth.columns, PARAMS, truth.energy
    mB, mS = masses(p)
    active = np.asarray(c["active"])
    assert e["work_legs"] > 300.0
    assert abs(e["residual"]) < 1e-6 * e["work_legs"]
    # Kinetic energy of the two masses from the output velocities (inactive skate massless).
    ke = 0.5 * mB * (c["body_vx"] ** 2 + c["body_vy"] ** 2)
    for side in SIDES:
        ke = ke + (active == side) * 0.5 * mS * (c[f"skate_{side}_vx"] ** 2 + c[f"skate_{side}_vy"] ** 2)
    np.testing.assert_allclose(c["kinetic_energy"], ke, rtol=1e-12)
    terms = (e["work_leg_l"] + e["work_leg_r"] + e["work_air"] + e["work_ice"]
             + e["switch_loss"] + e["input_jump"] + e["projection_drift"])
    assert ke[-1] - ke[0] == pytest.approx(terms, abs=1e-6 * e["work_legs"])
    # Vertical: the legs lift B; their work is the change of B's vertical kinetic and potential energy.
    ev = 0.5 * mB * c["body_vz"] ** 2 + mB * p.g * c["body_z"]
    assert e["work_leg_vertical"] == pytest.approx(ev[-1] - ev[0], abs=1e-9 * p.mass * p.g)
    assert e["vertical_input_jump"] == pytest.approx(0.0, abs=1e-9)
    assert abs(ev[-1] - ev[0]) > 0.1                 # the trial does not end at the start height


def test_switch_energy_is_the_mass_transfer_plus_the_projection(steady):
    """At a switch the skate mass m_S moves from the old skate to the new one:
    input_jump = sum of 1/2 m_S (|v_new|^2 - |v_old|^2) just before the switch (the pattern
    itself is continuous), and input_jump + switch_loss = the jump of the kinetic energy."""
    pattern, state0 = steady
    T = pattern.period
    base = np.arange(0.0, 1.6 * T + 1e-9, 0.005)
    sched = pattern_inputs(pattern, base, state0, t_first_switch=0.0).schedule
    assert sched.n_switches == 3
    eps = 1e-9
    base = base[np.min(np.abs(base[:, None] - sched.times[None, :]), axis=1) > 1e-6]
    t = np.union1d(base, np.concatenate([sched.times, sched.times - eps]))
    inputs = pattern_3d_inputs(pattern, t, state0, 0.95)
    np.testing.assert_array_equal(inputs.schedule.times, sched.times)
    res = two_mass_3d.simulate(inputs, PARAMS)
    c, e = res.columns, res.energy
    mB, mS = masses(PARAMS)
    transfer, jump = 0.0, 0.0
    for ts, old, new in zip(sched.times, sched.sides, sched.sides[1:]):
        i_before = int(np.flatnonzero(np.isclose(t, ts - eps, rtol=0, atol=1e-12))[0])
        i_at = i_before + 1
        assert t[i_at] == ts and c["active"][i_before] == old and c["active"][i_at] == new
        speed2 = {s: c[f"skate_{s}_vx"][i_before] ** 2 + c[f"skate_{s}_vy"][i_before] ** 2 for s in SIDES}
        transfer += 0.5 * mS * (speed2[new] - speed2[old])
        jump += c["kinetic_energy"][i_at] - c["kinetic_energy"][i_before]
    assert abs(transfer) > 10.0                       # the skates move at different velocities
    assert e["input_jump"] == pytest.approx(transfer, abs=1e-3)
    assert e["input_jump"] + e["switch_loss"] == pytest.approx(jump, abs=1e-3)
    assert e["switch_loss"] < 0                      # the projection only removes energy


# --------------------------------------------------------------------------- 4. reduction
def test_two_mass_equations_are_three_mass_equations_with_a_rigid_inactive_skate():
    """The reduction two-mass -> three-mass, at the level of the generated equations.

    Three-mass layout with alpha = 2 eta: body (1 - 2 eta) m, each skate eta m.
    If the inactive skate's leg extension is frozen (u, v, theta rates and
    accelerations 0), that skate translates rigidly with the body, so its
    mass eta m simply adds to the body: (1 - 2 eta) m + eta m = (1 - eta) m,
    the two-mass body, while the active skate has eta m in both. With k1 = 0
    the different drag sharing of the layouts drops out (Coulomb friction
    mu m g is the same in both), so body accelerations, lambda and the powers
    must agree exactly. With air drag they must not (non-trivial check).
    """
    rhs = {(s, lay): eqs.rhs_function(s, "math", lay) for s in SIDES for lay in eqs.LAYOUTS}
    rng = np.random.default_rng(7)
    m, mu, g = 65.0, 0.005, 9.81
    names = eqs.ARGUMENTS
    for _ in range(20):
        eta = float(rng.uniform(0.2, 0.5))
        for side in SIDES:
            other = "R" if side == "l" else "L"
            a = dict(xB=rng.normal(), yB=rng.normal(), vxB=rng.uniform(7, 11), vyB=rng.normal(0, 0.6))
            for s in "LR":
                a[f"u{s}"], a[f"v{s}"], a[f"th{s}"] = rng.normal(0, 0.1), rng.uniform(0.05, 0.7), rng.normal(0.1, 0.05)
                for d in ("d", "dd"):
                    a[f"{d}u{s}"], a[f"{d}v{s}"], a[f"{d}th{s}"] = rng.normal(0, 1.0, 3)
            for d in ("d", "dd"):
                for q in ("u", "v", "th"):
                    a[f"{d}{q}{other}"] = 0.0
            for k1 in (0.0, 0.16):
                common = dict(a, m=m, k1=k1, mu=mu, g=g)
                two = rhs[(side, "two-mass")](*[dict(common, alpha=eta)[n] for n in names])
                three = rhs[(side, "three-mass")](*[dict(common, alpha=2 * eta)[n] for n in names])
                two, three = np.array(two, float), np.array(three, float)
                # axB, ayB, lam, P_leg_L, P_leg_R, P_air, P_ice, F_push, w_push (d_com, the last, is
                # the centre of mass's distance and so depends on where the mass sits)
                two, three = two[:9], three[:9]
                if k1 == 0.0:
                    np.testing.assert_allclose(two, three, rtol=1e-10, atol=1e-9)
                    idx = 3 if other == "L" else 4
                    assert three[idx] == pytest.approx(0.0, abs=1e-9)   # frozen leg does no work
                else:
                    assert np.max(np.abs(two[:3] - three[:3])) > 1e-6


class _Frozen:
    """Leg jets that stay constant (zero rates) on the segments where that skate is inactive."""

    def __init__(self, jets, side, schedule):
        self._jets, self._side, self._sched = jets, side, schedule

    def jets(self, segment, times):
        out = np.array(self._jets.jets(segment, times), float)
        if self._sched.sides[segment] != self._side:
            t0 = self._sched.breaks[segment]
            out[0] = np.array(self._jets.jets(segment, np.array([t0])), float)[0]
            out[1:] = 0.0
        return out


@pytest.mark.parametrize("eta", [0.35, 0.5])
def test_two_mass_3d_reduces_to_three_mass_2d_with_a_rigid_inactive_skate(steady, eta):
    """The same reduction through the public simulators: three-mass-2d with alpha = 2 eta,
    k1 = 0 and the inactive leg frozen on each segment follows the same body path as
    two-mass-3d on the same inputs (whatever the body height). (eta = 0.5 gives a massless
    three-mass body: all of (1 - eta) m then sits in the rigidly carried inactive skate.)"""
    pattern, state0 = steady
    t = np.arange(0.0, 1.6 * pattern.period, 0.01)
    inputs = pattern_3d_inputs(pattern, t, state0, _height_series(pattern, 0.0, (0.95, 0.03, 0.015)))
    frozen = replace(inputs, legs={s: _Frozen(inputs.legs[s], s, inputs.schedule) for s in SIDES})
    two = two_mass_3d.simulate(frozen, TwoMassParams(mass=65.0, eta=eta, k1=0.0))
    three = three_mass_2d.simulate(frozen, ThreeMassParams(mass=65.0, alpha=2 * eta, k1=0.0))
    a, b = two.columns, three.columns
    for name in ("body_x", "body_y", "body_vx", "body_vy", "body_ax", "body_ay",
                 "skate_l_force_lateral", "skate_r_force_lateral", "skate_l_leg_power", "skate_r_leg_power",
                 "kinetic_energy"):
        scale = max(1.0, np.abs(b[name]).max())
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=1e-9 * scale, err_msg=name)
    for k in ("work_legs", "switch_loss", "input_jump"):
        assert two.energy[k] == pytest.approx(three.energy[k], rel=1e-9, abs=1e-8)
    assert two.energy["work_legs"] > 100.0


def test_constant_height_decouples_and_carries_the_weight(steady):
    """Constant body height: F_z = m g on the active skate; and the horizontal motion does not
    depend on the height at all (vertical dynamics decoupled), equal to the planar two-mass run."""
    pattern, state0 = steady
    t = np.arange(0.0, 1.6 * pattern.period, 0.01)
    flat = pattern_3d_inputs(pattern, t, state0, 0.95)
    wavy = pattern_3d_inputs(pattern, t, state0, _height_series(pattern, 0.0, (0.95, 0.03, 0.015)))
    rf = two_mass_3d.simulate(flat, PARAMS)
    rw = two_mass_3d.simulate(wavy, PARAMS)
    planar = three_mass_2d.simulate(flat, PARAMS)
    active = np.asarray(rf.columns["active"])
    for side in SIDES:
        on = active == side
        np.testing.assert_allclose(rf.columns[f"skate_{side}_force_vertical"][on], PARAMS.mass * PARAMS.g,
                                   rtol=1e-12)
    np.testing.assert_allclose(rf.columns["body_az"], 0.0, atol=1e-12)
    for name in ("body_x", "body_y", "body_vx", "body_vy", "skate_l_force_lateral", "skate_r_force_lateral"):
        np.testing.assert_array_equal(rf.columns[name], rw.columns[name])
        np.testing.assert_array_equal(rf.columns[name], planar.columns[name])
    assert rf.energy["work_legs"] == rw.energy["work_legs"]
    assert rf.energy["work_leg_vertical"] == pytest.approx(0.0, abs=1e-9)
    assert not np.allclose(rw.columns["skate_l_force_vertical"], rf.columns["skate_l_force_vertical"])


# --------------------------------------------------------------------------- 5. switching
def test_equal_force_switches_at_the_crossing_of_the_normal_forces():
    """f_l = F (1 + sin(w t)), f_r = F (1 - sin(w t)) cross at t = k pi / w, off the sample grid."""
    w = 2 * np.pi / 1.5 * 1.0137
    t = np.arange(0.0, 3.5, 0.01)
    F = 500.0
    fl, fr = F * (1 + np.sin(w * t + 0.3)), F * (1 - np.sin(w * t + 0.3))
    expected = (np.arange(1, 5) * np.pi - 0.3) / w
    expected = expected[expected < t[-1]]
    sched = switches_from_equal_force(t, fl, fr)
    assert sched.sides[0] == "l" and sched.method == "equal force"
    np.testing.assert_allclose(sched.times, expected, atol=1e-4)
    # With force noise (seeded) the switch stays within a sample of the crossing.
    rng = np.random.default_rng(3)
    noisy = switches_from_equal_force(t, fl + 5 * rng.standard_normal(t.size), fr + 5 * rng.standard_normal(t.size))
    np.testing.assert_allclose(noisy.times, expected, atol=0.005)
    # A crossing at a known time: the old skate's force drops (lift-off) while the new one ramps up.
    t = np.arange(101) * 0.01
    fl = np.where(t < 0.425, 700.0, 0.0)
    fr = np.clip((t - 0.35) / 0.1, 0, 1) * 800.0     # ramps up from 0.35 s
    # d = fl - fr is +140 N at 0.42 s and -640 N at 0.43 s: the switch is the linear zero crossing.
    d0, d1 = 700 - 800 * 0.7, 0 - 800 * 0.8
    tc = 0.42 + 0.01 * d0 / (d0 - d1)
    sched = switches_from_equal_force(t, fl, fr)
    assert sched.sides == ("l", "r")
    assert sched.times.tolist() == pytest.approx([tc], abs=1e-9)


def test_inputs_from_uses_equal_force_on_the_bundled_example():
    trial = read_trial(example_path("speed-skating-3d"))
    inputs = two_mass_3d.inputs_from(trial)
    assert inputs.schedule.method == "equal force"
    truth = np.asarray(trial.metadata["truth"]["switch_times"])
    assert inputs.schedule.n_switches == truth.size
    np.testing.assert_allclose(inputs.schedule.times, truth, atol=0.005)
    assert "z" in inputs.vertical and "body_vz" in inputs.measured
    # Without forces, contact flags; the planar pre-processing is otherwise unchanged.
    assert two_mass_3d.inputs_from(trial, switching="contact").schedule.method.startswith("contact")


# --------------------------------------------------------------------------- 6. round trip
def test_pipeline_round_trip_noise_free(virtual):
    trial, truth = virtual
    inputs = two_mass_3d.inputs_from(trial)
    res = two_mass_3d.simulate(inputs, PARAMS)
    r, c = res.columns, truth.columns
    np.testing.assert_array_equal(np.asarray(r["active"]), np.asarray(c["active"]))
    for q in ("x", "y"):
        assert np.abs(r[f"body_{q}"] - c[f"body_{q}"]).max() < 0.02
    assert np.abs(r["body_vx"] - c["body_vx"]).max() < 0.02
    np.testing.assert_allclose(r["body_z"], c["body_z"], atol=1e-3)
    for side in SIDES:
        lat, vert = c[f"skate_{side}_force_lateral"], c[f"skate_{side}_force_vertical"]
        assert np.abs(r[f"skate_{side}_force_lateral"] - lat).max() < 0.03 * np.abs(lat).max()
        assert np.abs(r[f"skate_{side}_force_vertical"] - vert).max() < 0.02 * np.abs(vert).max()
    assert abs(res.energy["residual"]) < 1e-5 * res.energy["work_legs"]
    assert res.energy["work_legs"] == pytest.approx(truth.energy["work_legs"], rel=0.01)


def test_measured_body_velocity_of_a_noise_free_trial_matches_the_truth(virtual):
    """Noise-free positions: the 'measured' velocities used by Table 1 must be the true ones."""
    trial, truth = virtual
    inputs = two_mass_3d.inputs_from(trial)
    for q in ("vx", "vy"):
        np.testing.assert_allclose(inputs.measured[f"body_{q}"], truth.columns[f"body_{q}"], rtol=0, atol=0.05)


# --------------------------------------------------------------------------- 7. frames
def test_paper_frame_round_trip_and_signs():
    rng = np.random.default_rng(11)
    x, y = rng.normal(size=(2, 12))
    X, Y = to_paper_frame(x, y)
    bx, by = from_paper_frame(X, Y)
    np.testing.assert_array_equal(bx, x)
    np.testing.assert_array_equal(by, y)
    fx, fy = to_paper_frame(*from_paper_frame(x, y))
    np.testing.assert_array_equal(fx, x)
    np.testing.assert_array_equal(fy, y)
    # van der Kruk et al.: Y along the lane (forward), X across it; project y is to the LEFT, so X is to the right.
    assert to_paper_frame(5.0, 0.0) == (pytest.approx(0.0), pytest.approx(5.0))
    X, Y = to_paper_frame(0.0, 1.0)                  # 1 m to the left
    assert float(X) == -1.0 and float(Y) == 0.0
    # A rotation (right-handed with the vertical still up): lengths and the cross product kept.
    assert np.hypot(*to_paper_frame(3.0, 4.0)) == pytest.approx(5.0)
    X1, Y1 = to_paper_frame(1.0, 0.0)
    X2, Y2 = to_paper_frame(0.0, 1.0)
    assert float(X1 * Y2 - Y1 * X2) == pytest.approx(1.0)


def test_params_and_errors():
    p, info = two_mass_3d.resolve_params({"eta": 0.4}, {"mass": 65.0})
    assert (p.mass, p.eta, p.k1) == (65.0, 0.4, 0.16)
    assert info["mass"]["source"] == "trial metadata" and info["eta"]["source"] == "user (--set)"
    from skatesim.errors import ParameterError
    with pytest.raises(ParameterError):
        TwoMassParams(mass=65.0, eta=1.5)
    with pytest.raises(ParameterError, match="unknown"):
        two_mass_3d.resolve_params({"alpha": 0.6}, {"mass": 65.0})
    planar = pattern_inputs(PATTERN, np.arange(0.0, 1.0, 0.01), [0, 0, 9, 0.5])
    with pytest.raises(ParameterError, match="height"):
        two_mass_3d.simulate(planar, PARAMS)
    with pytest.raises(ParameterError):
        two_mass_3d.simulate(planar, ThreeMassParams(mass=65.0))
    # A planar trial has no body height: the model says which signal is missing.
    from skatesim.errors import MissingSignalError
    with pytest.raises(MissingSignalError, match="body_z"):
        two_mass_3d.inputs_from(read_trial(example_path("speed-skating-straight")))


# --------------------------------------------------------------------------- 8. CLI
def test_cli_compares_both_models_on_the_3d_example(tmp_path):
    out = tmp_path / "cmp"
    assert main(["analyze", "--example", "speed-skating-3d", "--model", "three-mass-2d,two-mass-3d",
                 "--out", str(out), "--no-report"]) == 0
    table = pd.read_csv(out / "comparison.csv")
    assert set(table["model"]) == {"three-mass-2d", "two-mass-3d"}
    for model in ("three-mass-2d", "two-mass-3d"):
        assert (out / model / "results.csv").is_file() and (out / model / "summary.json").is_file()
        j = table[(table["model"] == model) & (table["variable"] == "J_min (all)")]["J_min_variable"]
        assert len(j) == 1 and np.isfinite(j.iloc[0])
    res = pd.read_csv(out / "two-mass-3d" / "results.csv")
    for name in ("body_z", "body_vz", "body_az", "skate_l_force_vertical", "skate_r_force_local_lateral",
                 "skate_l_force_total", "skate_r_z"):
        assert name in res.columns
    s = json.loads((out / "two-mass-3d" / "summary.json").read_text())
    assert s["model"] == "two-mass-3d" and s["switching"]["method"] == "equal force"
    for var in ("body_x", "body_y", "body_vx", "body_vy", "force"):
        row = s["table1"][var]
        for k in ("RMSE", "mean_error", "sd_error", "J_min"):
            assert np.isfinite(row[k])
        assert row["RMSE"] >= abs(row["mean_error"]) - 1e-12
        assert row["RMSE"] ** 2 == pytest.approx(row["mean_error"] ** 2 + row["sd_error"] ** 2, rel=0.02)
    assert s["table1"]["body_x"]["RMSE"] < 0.2 and s["table1"]["body_vx"]["RMSE"] < 0.1
    # Energy: horizontal balance closes; vertical leg work plus the jumps of the fitted height
    # (noisy data, fitted stroke by stroke) is B's vertical energy change from the output columns.
    e = s["energy"]
    assert abs(e["residual"]) < 1e-5 * e["work_legs"]
    mB = 0.5 * 65.0
    ev = 0.5 * mB * res["body_vz"].to_numpy() ** 2 + mB * 9.81 * res["body_z"].to_numpy()
    assert e["work_leg_vertical"] + e["vertical_input_jump"] == pytest.approx(ev[-1] - ev[0], abs=1e-5)
    assert e["delta_vertical_energy"] == pytest.approx(ev[-1] - ev[0], abs=1e-5)
    # Double stance: 0.08 s of each 0.75 s stroke in the example (0.107), by contact flags.
    mg = 65.0 * 9.81
    ds = s["double_stance"]
    assert len(ds) == len(s["switching"]["times"]) + 1
    for row in ds:
        assert 0.0 <= row["double_stance_share"] <= 1.0
    complete = ds[1:-1]
    for row in complete:
        assert row["double_stance_share"] == pytest.approx(0.08 / 0.75, abs=0.01)
        # The incoming skate ramps to 0.15 m g (mean 0.075 m g over the phase) plus 42 N noise.
        assert row["inactive_force_max"] <= 0.15 * mg + 4 * 42.0
    mean = np.mean([row["inactive_force_mean"] for row in complete])
    assert mean == pytest.approx(0.075 * mg, abs=3 * 42.0 / np.sqrt(8 * len(complete)))
    # The two-mass model explains its own (3D, two-mass) data better than the planar model.
    j3 = table[(table["model"] == "two-mass-3d") & (table["variable"] == "J_min (all)")]["J_min_variable"].iloc[0]
    j2 = table[(table["model"] == "three-mass-2d") & (table["variable"] == "J_min (all)")]["J_min_variable"].iloc[0]
    assert j3 < j2


def test_double_stance_on_a_noise_free_trial(virtual):
    """Noise-free: the inactive (incoming) skate's force never exceeds 0.15 m g < 0.2 m g."""
    trial, _ = virtual
    inputs = two_mass_3d.inputs_from(trial)
    mg = PARAMS.mass * PARAMS.g
    ds = double_stance(trial, inputs.schedule, mass=PARAMS.mass, g=PARAMS.g)
    complete = ds[1:-1]
    assert len(complete) == 4
    for row in complete:
        assert row["double_stance_share"] == pytest.approx(0.08 / 0.75, abs=0.01)
        assert 0.1 * mg < row["inactive_force_max"] <= 0.2 * mg
        # Ramp 0 -> 0.15 m g over 0.08 s sampled at its 8 midpoints: mean 0.075 m g.
        assert row["inactive_force_mean"] == pytest.approx(0.075 * mg, rel=0.02)
