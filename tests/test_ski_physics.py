"""Physics checks of the ski models on their own outputs (issue 6, part 8).

* forward-inverse consistency: the three bodies of ``ski-leg-forward``
  with a *free* leg extension, driven by a known push-off force (a
  force between lower and upper leg along the leg, the profile of Bruzzo et al. 2013),
  produce a motion; its extension, sampled at 250 Hz like motion capture and
  fitted with a quintic spline, is prescribed to the same bodies without
  the force (the ``ski-leg-inverse`` approach: prescribe the motion, read
  the constraint force), and the constraint force is the push again;
* Baumgarte over 30 strides: the constraint residuals of the bundled
  forward case stay bounded and do not grow from stride to stride;
* Newton-Euler for the three bodies from ``results.csv``: the rate of
  change of their linear momentum equals the external forces, along the
  track line and vertically (the directions in which the snow's unreported
  sideways track force has no component).

Already tested elsewhere: pendulum tension and energy
(``test_mechanics_pendulum.py``, ``test_mechanics_joints.py``), the
momentum balance of the inverse model's leg (``test_ski_inverse.py``), the
Tables 3-4 Fourier convention (``test_ski_cases.py``).
"""

import dataclasses
import math

import numpy as np
import pytest
from scipy.interpolate import make_interp_spline

from skatesim.mechanics import (
    FixedAngles, PointForce, PointOnLine, PointOnSurface, PrescribedAngles, PrescribedDistance, Prismatic,
    RigidBody, Spherical, System, simulate,
)
from skatesim.mechanics.rotations import rotation_matrix
from skatesim.ski import forward as fwd
from skatesim.ski import inverse as inv
from skatesim.ski.cases import bruzzo2016_inputs
from skatesim.ski.timefunctions import Constant, Linear

H = 2e-3


@pytest.fixture(scope="module")
def fparams():
    return fwd.resolve_params()[0]


@pytest.fixture(scope="module")
def finputs(fparams):
    return fwd.representative_inputs(fparams)


class _Spline:
    """A fitted spline with the ``f(t, deriv)`` protocol of prescribed functions."""

    def __init__(self, spline):
        self.spline = spline

    def __call__(self, t, deriv=0):
        return self.spline(t, deriv)


def _three_bodies(p, inputs, extension=None, push=None):
    """ski-leg-forward's bodies and joints; the leg extension free (push given) or prescribed."""
    els = fwd.body_elements(p)
    bodies = [RigidBody(b, els[b].mass, els[b].inertia, com=els[b].com, sequence=s)
              for b, s in (("ski", fwd.SKI_SEQUENCE), ("lower_leg", fwd.LEG_SEQUENCE), ("upper_leg", fwd.LEG_SEQUENCE))]
    phi, ankle = p.skating_angle, (0.0, 0.0, p.ankle_height)
    line = np.array([math.cos(phi), math.sin(phi), 0.0])

    def friction(t, q, qd):                                   # as the forward model: against the glide
        v = float(qd[0:3] @ line)
        return np.array([-float(inputs.friction_force(t)) * v / math.sqrt(v * v + 1e-4), 0.0, 0.0])

    constraints = [PointOnSurface("ski", height=0.0, name="snow"), PointOnLine("ski", heading=phi, name="track"),
                   FixedAngles("ski", [phi, 0.0, 0.0], name="ski_angles"),
                   Spherical("ski", ankle, "lower_leg", (0, 0, 0), name="ankle"),
                   Prismatic("lower_leg", (0, 0, 0), fwd.LEG_AXIS, "upper_leg", (0, 0, 0), fwd.LEG_AXIS, name="knee"),
                   PrescribedAngles("lower_leg", [Constant(0.0), inputs.roll, inputs.pitch], name="leg_angles")]
    forces = [PointForce("ski", friction, frame="body", name="friction")]
    if extension is not None:
        constraints.append(PrescribedDistance("lower_leg", (0, 0, 0), "upper_leg", (0, 0, 0), extension,
                                              name="extension"))
    if push is not None:
        # the push acts between the leg bodies along the leg: +F on the upper leg's COM, -F at the ankle
        forces += [PointForce("upper_leg", lambda t, q, qd: np.array([0.0, 0.0, float(push(t))]),
                              point=els["upper_leg"].com, frame="body", name="push"),
                   PointForce("lower_leg", lambda t, q, qd: np.array([0.0, 0.0, -float(push(t))]),
                              frame="body", name="push_reaction")]
    return System(bodies, constraints, forces, gravity=(0.0, 0.0, -p.g)), ankle, line


@pytest.fixture(scope="module")
def driven(fparams, finputs):
    """The forward run with the known push (scaled to the upper body so the leg extends moderately)."""
    p = fparams
    push = Linear([(fwd.body_elements(p)["upper_leg"].mass / p.mass, finputs.push_force)])
    system, ankle, line = _three_bodies(p, finputs, push=push)
    a0 = np.array([0.0, float(finputs.roll(0.0)), float(finputs.pitch(0.0))])
    hip0 = np.array(ankle) + 0.9 * rotation_matrix(a0, fwd.LEG_SEQUENCE) @ fwd.LEG_AXIS
    q0 = {"ski": [0, 0, 0, p.skating_angle, 0, 0], "lower_leg": [*ankle, *a0], "upper_leg": [*hip0, *a0]}
    res = simulate(system, (0.0, p.phase_time), q0, {"ski_x": 5 * line[0], "ski_y": 5 * line[1]},
                   method="RK4", h=H, keep_velocity=("ski_x", "ski_y"))
    return res, push


def test_forward_inverse_consistency_the_push_comes_back_from_the_motion(fparams, finputs, driven):
    fres, push = driven
    t = fres.t
    d = np.linalg.norm(fres.q[:, 12:15] - fres.q[:, 6:9], axis=1)     # ankle -> hip, the free extension
    assert 0.1 < np.ptp(d) < 0.5                                      # it really moves
    step = 2                                                          # every 4 ms: "motion capture" at 250 Hz
    fit = _Spline(make_interp_spline(t[::step], d[::step], k=5))
    system, _, _ = _three_bodies(fparams, finputs, extension=fit)
    ires = simulate(system, (0.0, fparams.phase_time), fres.q[0], fres.qd[0], method="RK4", h=H,
                    keep_velocity=("ski_x", "ski_y"))
    F = push(t)
    u = rotation_matrix(fres.q[:, 15:18], fwd.LEG_SEQUENCE) @ fwd.LEG_AXIS
    recovered = ires.reactions["extension"]["upper_leg"].force
    err = np.linalg.norm(recovered - F[:, None] * u, axis=1)
    assert err.max() < 0.01 * F.max()                     # measured: 6e-6 of the peak (0.006 N of 973 N)
    # the multiplier is minus the push (lambda > 0 is tension), and the lower leg gets the opposite force
    lam = ires.lam[:, ires.multiplier_names.index("extension_d")]
    np.testing.assert_allclose(-lam, F, atol=0.01 * F.max())
    np.testing.assert_allclose(ires.reactions["extension"]["lower_leg"].force, -recovered, atol=1e-9)
    # the inverse model's output, the force between leg and ski, and the glide agree too
    ank_f, ank_i = fres.reactions["ankle"]["ski"].force, ires.reactions["ankle"]["ski"].force
    assert np.abs(ank_i - ank_f).max() < 0.01 * np.abs(ank_f).max()
    np.testing.assert_allclose(ires.q[:, :3], fres.q[:, :3], atol=1e-6)


def test_baumgarte_keeps_the_residuals_bounded_over_30_strides(fparams, finputs):
    res = fwd.simulate(finputs, fparams, h=1e-2, output_every=10)
    T = res.table
    assert T["stride"].max() == 30
    per_stride = T.groupby("stride")[["residual_position", "residual_velocity"]].max()
    # measured at h = 10 ms: 6.3e-8 m (or rad) and 9.4e-7 m/s in every stride (5 ms: 1.2e-8, 4.0e-7)
    assert res.residuals["max_position"] < 1e-6 and res.residuals["max_velocity"] < 1e-5
    first, last10 = per_stride.iloc[0], per_stride.iloc[-10:].max()
    assert last10["residual_position"] <= 1.5 * first["residual_position"]     # no growth over the run
    assert last10["residual_velocity"] <= 1.5 * first["residual_velocity"]
    assert np.isfinite(res.travel_velocity) and res.travel_velocity > 0


def _d2(t, x):
    return np.gradient(np.gradient(x, t, axis=0), t, axis=0)


def test_newton_euler_of_the_three_bodies_on_the_inverse_results():
    p = inv.resolve_params()[0]
    # 2.5 ms: with the ball knee (the default) the resultant falls steeply at the end of the push, and
    # the check's own second differences at 5 ms err by 7.7 N there (2.0 N at 2.5 ms)
    res = inv.simulate(bruzzo2016_inputs("l"), p, h=2.5e-3)
    T, m = res.table, res.masses
    t = T["time"].to_numpy()
    dP = sum(m[b] * _d2(t, T[[f"{b}_com_{a}" for a in "xyz"]].to_numpy()) for b in inv.BODIES)
    ext = (T[["friction_x", "friction_y", "friction_z"]].to_numpy() + T[["drag_x", "drag_y", "drag_z"]].to_numpy()
           + np.outer(T["snow_normal"], [0, 0, 1]) + sum(m.values()) * np.array([0, 0, -p.g]))
    line = np.array([math.cos(p.skating_angle), math.sin(p.skating_angle), 0.0])
    # friction stops where the ski lifts (snow_normal < 0 near the end): finite differences need a smooth
    # force, so leave out two samples around that switch and at both ends
    smooth = np.isin(np.convolve((T["snow_normal"] > 0).to_numpy(float), np.ones(5), "same"), (0.0, 5.0))
    smooth[:2] = smooth[-2:] = False
    for e in (line, np.array([0.0, 0.0, 1.0])):
        err = np.abs((dP - ext) @ e)[smooth]
        assert err.max() < 0.01 * np.abs(ext @ e).max(), e


def test_newton_euler_of_the_three_bodies_on_the_forward_results(fparams, finputs):
    p = dataclasses.replace(fparams, strides=2.0)
    res = fwd.simulate(finputs, p, h=5e-3, output_every=1)
    M = sum(res.masses.values())
    for _, T in res.table.groupby("stride"):
        t = T["time"].to_numpy()
        sign = 1.0 if T["side"].iloc[0] == "l" else -1.0
        psi = sign * p.skating_angle
        line = np.array([math.cos(psi), math.sin(psi), 0.0])
        dP = M * np.gradient(T[["system_com_vx", "system_com_vy", "system_com_vz"]].to_numpy(), t, axis=0)
        u = rotation_matrix(np.column_stack([0 * t, T["roll"], T["pitch"]]), fwd.LEG_SEQUENCE) @ fwd.LEG_AXIS
        ext = (T["push_force"].to_numpy()[:, None] * u + np.outer(T["friction_force"], line)
               + T[["drag_x", "drag_y", "drag_z"]].to_numpy() + np.outer(T["snow_normal"], [0, 0, 1])
               + M * np.array([0, 0, -p.g]))
        inner = slice(2, -2)
        for e in (line, np.array([0.0, 0.0, 1.0])):
            err = np.abs((dP - ext) @ e)[inner]
            assert err.max() < 0.01 * np.abs(ext @ e).max(), e
