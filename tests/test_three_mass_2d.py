"""Physics checks of the ``three-mass-2d`` model (Schwab et al.) through its public API.

Every expected value is computed here from first principles (closed forms,
Newton's second law, the work-energy theorem, RK4 theory, symmetry), using
only the model's output columns, never the model's own internal numbers.
Project frame: x forward, y LEFT; steer = heading from +x, counter-clockwise.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import simpson

from skatesim.errors import ParameterError
from skatesim.kinematics.contact import SwitchSchedule
from skatesim.kinematics.leg_extension import ExtensionJets, blade_axes
from skatesim.models.three_mass_2d import (
    ThreeMassInputs,
    ThreeMassParams,
    from_paper_frame,
    resolve_params,
    simulate,
    to_paper_frame,
)
from skatesim.signals.fourier import FourierSeries, PiecewiseSeries
from skatesim.virtual.skater import RIDERS, Pattern, pattern_inputs

PARAMS = ThreeMassParams(**RIDERS[1])
# A realistic push pattern (push gain close to a 31 km/h steady state) and a plausible
# start state; the checks below hold for any state, steady or not.
PATTERN = Pattern(v_lift=0.745)
STATE0 = [0.0, 0.0, 9.0, 0.586]


def masses(p):
    return {"body": (1 - p.alpha) * p.mass, "skate_l": p.alpha * p.mass / 2, "skate_r": p.alpha * p.mass / 2}


def pattern_run(dt=0.01, n_strokes=3, substeps=1, pattern=PATTERN, state=STATE0):
    T = pattern.period
    n = int(round(n_strokes * T / 2 / dt))
    t = np.arange(n + 1) * dt
    inputs = pattern_inputs(pattern, t, state, t_first_switch=0.0)
    return inputs, simulate(inputs, PARAMS, substeps=substeps)


@pytest.fixture(scope="module")
def run():
    return pattern_run()


@pytest.fixture(scope="module")
def fine_run():
    return pattern_run(dt=0.0025)


# --------------------------------------------------------------------------- helpers
def _const(value):
    return FourierSeries(c0=value, c1=0.0, a=[0.0], b=[0.0], period=1.0, t_ref=0.0, window=(0.0, 1.0))


def glide_inputs(t, steer, v0, switch_at=None, y0=0.3):
    """Both skates rigidly attached (constant u, v, steer); body moving along the blades."""
    times = np.array([] if switch_at is None else [switch_at])
    sched = SwitchSchedule(times, ("l",) if switch_at is None else ("l", "r"), t[0], t[-1], "manual")
    n = len(sched.sides)

    def pw(v):
        return PiecewiseSeries(sched.breaks, (_const(v),) * n)

    legs = {"l": ExtensionJets(pw(0.12), pw(0.45), pw(steer)),
            "r": ExtensionJets(pw(-0.05), pw(0.30), pw(steer))}
    state = np.array([0.0, y0, v0 * np.cos(steer), v0 * np.sin(steer)])
    return ThreeMassInputs(time=t, schedule=sched, legs=legs, initial_state=state, lean={"l": None, "r": None})


def external_forces(c, p):
    """Sum of the external horizontal forces from the output columns (N), shape (2, N)."""
    F = np.zeros((2, c["body_x"].size))
    for name, mi in masses(p).items():
        v = np.array([c[f"{name}_vx"], c[f"{name}_vy"]])
        F += -(mi / p.mass) * p.k1 * np.hypot(*v) * v
    for side in ("l", "r"):
        t, n_out = blade_axes(c[f"skate_{side}_steer"], side)
        F += c[f"skate_{side}_force_friction"] * t.T
        F += c[f"skate_{side}_force_lateral"] * (-n_out.T)
    return F


# --------------------------------------------------------------------------- 1. analytic glide
@pytest.mark.parametrize("steer,switch_at", [(0.0, None), (0.0, 1.5), (0.25, 1.1)])
def test_straight_glide_follows_closed_form(steer, switch_at):
    """m v' = -k1 v^2 - mu m g (drag shares sum to k1 v^2 when all masses share v)."""
    p = PARAMS
    t = np.arange(301) * 0.01
    v0 = 10.0
    res = simulate(glide_inputs(t, steer, v0, switch_at), p, substeps=1)
    c = res.columns
    vt = np.sqrt(p.mu * p.mass * p.g / p.k1)
    v_exact = vt * np.tan(np.arctan(v0 / vt) - t * np.sqrt(p.mu * p.g * p.k1 / p.mass))
    speed = np.hypot(c["body_vx"], c["body_vy"])
    np.testing.assert_allclose(speed, v_exact, rtol=1e-8)
    # Position: integral of v, x(t) = (m/k1) ln(cos(atan(v0/vt) - t s) / cos(atan(v0/vt))).
    s = np.sqrt(p.mu * p.g * p.k1 / p.mass)
    a0 = np.arctan(v0 / vt)
    dist = (p.mass / p.k1) * np.log(np.cos(a0 - t * s) / np.cos(a0))
    np.testing.assert_allclose(c["body_x"], dist * np.cos(steer), rtol=0, atol=1e-8)
    np.testing.assert_allclose(c["body_y"], 0.3 + dist * np.sin(steer), rtol=0, atol=1e-8)
    # Straight glide: no lateral ice force, heading unchanged, skates follow the body rigidly.
    for side in ("l", "r"):
        np.testing.assert_allclose(c[f"skate_{side}_force_lateral"], 0.0, atol=1e-6 * p.mass * p.g)
        np.testing.assert_allclose(c[f"skate_{side}_vx"], c["body_vx"], atol=1e-12)
        np.testing.assert_allclose(c[f"skate_{side}_vy"], c["body_vy"], atol=1e-12)
    # Energy lost to air and ice (no leg work, no switch loss).
    e = res.energy
    assert e["work_legs"] == pytest.approx(0.0, abs=1e-9)
    ke = 0.5 * p.mass * v_exact**2
    assert e["delta_kinetic"] == pytest.approx(ke[-1] - ke[0], rel=1e-7)
    # Ice work = -mu m g * distance travelled.
    assert e["work_ice"] == pytest.approx(-p.mu * p.mass * p.g * dist[-1], rel=1e-7)


# --------------------------------------------------------------------------- 2. constraint
def test_constraint_residual_after_projection(run):
    inputs, res = run
    assert res.diagnostics["constraint_residual_max"] < 1e-9
    c = res.columns
    active = np.asarray(c["active"])
    assert set(active) == {"l", "r"}
    for side in ("l", "r"):
        on = active == side
        psi = c[f"skate_{side}_steer"][on]
        across = -np.sin(psi) * c[f"skate_{side}_vx"][on] + np.cos(psi) * c[f"skate_{side}_vy"][on]
        assert np.max(np.abs(across)) < 1e-9
        # ... and the skate moves forward along its blade.
        along = np.cos(psi) * c[f"skate_{side}_vx"][on] + np.sin(psi) * c[f"skate_{side}_vy"][on]
        assert np.all(along > 3.0)
    # The integration itself stays close to the manifold (projection only removes O(h^5) drift).
    assert res.diagnostics["constraint_residual_before_projection_max"] < 1e-4


# --------------------------------------------------------------------------- 3. Newton
def test_newton_second_law_on_outputs(run):
    """sum_i m_i a_i == air drag on every mass + friction + lateral force of the active skate."""
    _, res = run
    c, p = res.columns, PARAMS
    ma = sum(mi * np.array([c[f"{name}_ax"], c[f"{name}_ay"]]) for name, mi in masses(p).items())
    F = external_forces(c, p)
    np.testing.assert_allclose(ma, F, rtol=0, atol=1e-6 * p.mass * p.g)
    # The lateral force is what drives the sideways motion (non-trivial check).
    lat = np.maximum(np.abs(c["skate_l_force_lateral"]), np.abs(c["skate_r_force_lateral"]))
    assert lat.max() > 100.0


def test_output_forces_follow_the_sign_conventions(run):
    _, res = run
    c, p = res.columns, PARAMS
    active = np.asarray(c["active"])
    for side in ("l", "r"):
        on = active == side
        np.testing.assert_array_equal(c[f"skate_{side}_force_lateral"][~on], 0.0)
        np.testing.assert_array_equal(c[f"skate_{side}_force_friction"][~on], 0.0)
        np.testing.assert_allclose(c[f"skate_{side}_force_friction"][on], -p.mu * p.mass * p.g)
        # Mostly toward the midline (the skater pushes outward on the ice).
        assert np.mean(c[f"skate_{side}_force_lateral"][on]) > 0
    # The left skate pushes the skater to the right (-y) and vice versa.
    on_l = active == "l"
    assert np.mean(c["body_ay"][on_l]) < 0 < np.mean(c["body_ay"][~on_l])


def test_skate_accelerations_and_velocities_are_time_derivatives(fine_run):
    """skate_*_ax/ay (body + prescribed relative acceleration) vs finite differences of the
    velocity columns, and velocities vs finite differences of positions, inside each stroke."""
    inputs, res = fine_run
    c, t = res.columns, res.t
    dt = t[1] - t[0]
    sw = np.searchsorted(t, inputs.schedule.times - 1e-9)
    edges = np.concatenate([[0], sw, [t.size]])
    for name in ("body", "skate_l", "skate_r"):
        for a, b in zip(edges[:-1], edges[1:]):
            i = np.arange(a + 2, b - 2)     # 4th-order central differences away from the switches
            for comp in ("x", "y"):
                v = c[f"{name}_v{comp}"]
                acc = c[f"{name}_a{comp}"]
                pos = c[f"{name}_{comp}"]

                def d(f):
                    return (-f[i + 2] + 8 * f[i + 1] - 8 * f[i - 1] + f[i - 2]) / (12 * dt)

                np.testing.assert_allclose(acc[i], d(v), rtol=0, atol=1e-4 * max(1.0, np.abs(acc[i]).max()))
                np.testing.assert_allclose(v[i], d(pos), rtol=0, atol=1e-6)


def leg_forces(c, p, side):
    """Force of the leg on skate ``side`` from Newton on the skate mass (N), shape (2, N)."""
    mi = masses(p)[f"skate_{side}"]
    v = np.array([c[f"skate_{side}_vx"], c[f"skate_{side}_vy"]])
    a = np.array([c[f"skate_{side}_ax"], c[f"skate_{side}_ay"]])
    air = -(mi / p.mass) * p.k1 * np.hypot(*v) * v
    t, n_out = blade_axes(c[f"skate_{side}_steer"], side)
    ice = c[f"skate_{side}_force_friction"] * t.T + c[f"skate_{side}_force_lateral"] * (-n_out.T)
    return mi * a - air - ice


def test_leg_power_is_leg_force_times_extension_velocity(run):
    _, res = run
    c, p = res.columns, PARAMS
    for side in ("l", "r"):
        F = leg_forces(c, p, side)
        rel = np.array([c[f"skate_{side}_vx"] - c["body_vx"], c[f"skate_{side}_vy"] - c["body_vy"]])
        np.testing.assert_allclose(c[f"skate_{side}_leg_power"], np.sum(F * rel, axis=0), rtol=0, atol=1e-6 * p.mass * p.g)


# --------------------------------------------------------------------------- 4. energy
def test_energy_balance_closes_and_converges():
    e1 = pattern_run(substeps=1)[1].energy
    e2 = pattern_run(substeps=2)[1].energy
    assert e1["work_legs"] > 100.0                 # legs do real work over 3 strokes
    assert abs(e1["residual"]) < 1e-4 * e1["work_legs"]
    assert abs(e2["residual"]) < abs(e1["residual"])
    assert e1["work_air"] < 0 and e1["work_ice"] < 0


def test_energy_terms_sum_to_kinetic_energy_change_of_outputs(run):
    _, res = run
    c, p, e = res.columns, PARAMS, res.energy
    # Kinetic energy recomputed from the output velocities.
    ke = sum(0.5 * mi * (c[f"{n}_vx"] ** 2 + c[f"{n}_vy"] ** 2) for n, mi in masses(p).items())
    np.testing.assert_allclose(c["kinetic_energy"], ke, rtol=1e-12)
    terms = (e["work_leg_l"] + e["work_leg_r"] + e["work_air"] + e["work_ice"]
             + e["switch_loss"] + e["input_jump"] + e["projection_drift"])
    scale = e["work_legs"]
    assert ke[-1] - ke[0] == pytest.approx(terms, abs=1e-4 * scale)
    assert e["work_legs"] == pytest.approx(e["work_leg_l"] + e["work_leg_r"], rel=1e-12)


def test_work_energy_theorem_inside_each_stroke(fine_run):
    """dKE/dt = P_legs + P_air + P_ice between switches (constraint forces do no work),
    with P_air and P_ice recomputed from the output velocities and forces."""
    inputs, res = fine_run
    c, p, t = res.columns, PARAMS, res.t
    ke = np.asarray(c["kinetic_energy"], float)
    P = c["skate_l_leg_power"] + c["skate_r_leg_power"]
    for name, mi in masses(p).items():
        v = np.array([c[f"{name}_vx"], c[f"{name}_vy"]])
        P = P - (mi / p.mass) * p.k1 * np.hypot(*v) ** 3
    for side in ("l", "r"):
        P = P + c[f"skate_{side}_force_friction"] * np.hypot(c[f"skate_{side}_vx"], c[f"skate_{side}_vy"])
    sw = np.searchsorted(t, inputs.schedule.times - 1e-9)
    edges = np.concatenate([[0], sw, [t.size]])
    for a, b in zip(edges[:-1], edges[1:]):
        sl = slice(a, b)               # samples of one stroke (all after the switch projection)
        work = simpson(P[sl], x=t[sl])
        leg = simpson(np.abs(c["skate_l_leg_power"][sl] + c["skate_r_leg_power"][sl]), x=t[sl])
        assert ke[b - 1] - ke[a] == pytest.approx(work, abs=1e-4 * leg)


# --------------------------------------------------------------------------- 5. convergence
def test_rk4_fourth_order_convergence_within_one_stroke():
    """No switch inside [0, 0.7] s (the left stroke lasts T/2 = 0.75 s)."""
    t = np.linspace(0.0, 0.7, 8)       # sample interval 0.1 s
    inputs = pattern_inputs(PATTERN, t, STATE0, t_first_switch=0.0)
    assert inputs.schedule.n_switches == 0
    ref = simulate(inputs, PARAMS, substeps=64).columns["body_x"][-1]
    err = [abs(simulate(inputs, PARAMS, substeps=s).columns["body_x"][-1] - ref)
           for s in (2, 4, 8)]
    for coarse, fine in zip(err[:-1], err[1:]):
        assert 10.0 < coarse / fine < 22.0


def test_substeps_must_be_positive(run):
    inputs, _ = run
    with pytest.raises(ParameterError):
        simulate(inputs, PARAMS, substeps=0)
    with pytest.raises(TypeError):     # simulate is pure: there is no initial-state option any more
        simulate(inputs, PARAMS, initial="fit")


# --------------------------------------------------------------------------- 6. frames, symmetry
def test_frame_conversion_round_trip_and_signs():
    rng = np.random.default_rng(1)
    y, sl, sr = rng.normal(size=(3, 10))
    back = from_paper_frame(*to_paper_frame(y, sl, sr))
    for a, b in zip(back, (y, sl, sr)):
        np.testing.assert_allclose(a, b, atol=0)
    fwd = to_paper_frame(*from_paper_frame(y, sl, sr))
    for a, b in zip(fwd, (y, sl, sr)):
        np.testing.assert_allclose(a, b, atol=0)
    # Paper frame: y to the right, both steer angles positive outward.
    yp, thl, thr = to_paper_frame(1.0, 0.2, -0.2)        # left of the body, both toes out
    assert yp == -1.0 and thl == pytest.approx(0.2) and thr == pytest.approx(0.2)


class _Mirrored:
    """Leg jets of the other side with the steer mirrored (psi -> -psi)."""

    def __init__(self, jets):
        self._jets = jets

    def jets(self, piece, times):
        out = np.array(self._jets.jets(piece, times), float)
        out[:, 2] *= -1.0
        return out


def test_mirrored_pattern_gives_mirrored_motion(run):
    inputs, res = run
    sched = inputs.schedule
    swap = {"l": "r", "r": "l"}
    mirror = ThreeMassInputs(
        time=inputs.time,
        schedule=SwitchSchedule(sched.times, tuple(swap[s] for s in sched.sides), sched.t_start, sched.t_end, "mirror"),
        legs={"l": _Mirrored(inputs.legs["r"]), "r": _Mirrored(inputs.legs["l"])},
        initial_state=np.array(inputs.initial_state) * [1, -1, 1, -1],
        lean={"l": None, "r": None},
    )
    mres = simulate(mirror, PARAMS)
    a, b = res.columns, mres.columns
    tol = 1e-9
    np.testing.assert_allclose(b["body_x"], a["body_x"], atol=tol)
    np.testing.assert_allclose(b["body_y"], -a["body_y"], atol=tol)
    np.testing.assert_allclose(b["body_vy"], -a["body_vy"], atol=tol)
    for s in ("l", "r"):
        o = swap[s]
        np.testing.assert_allclose(b[f"skate_{s}_x"], a[f"skate_{o}_x"], atol=tol)
        np.testing.assert_allclose(b[f"skate_{s}_y"], -a[f"skate_{o}_y"], atol=tol)
        np.testing.assert_allclose(b[f"skate_{s}_steer"], -a[f"skate_{o}_steer"], atol=tol)
        np.testing.assert_allclose(b[f"skate_{s}_force_lateral"], a[f"skate_{o}_force_lateral"], atol=1e-6)
        np.testing.assert_allclose(b[f"skate_{s}_leg_power"], a[f"skate_{o}_leg_power"], atol=1e-6)
    assert mres.energy["work_legs"] == pytest.approx(res.energy["work_legs"], rel=1e-9)


# --------------------------------------------------------------------------- params, results
def test_resolve_params_sources_and_errors():
    p, info = resolve_params({"k1": 0.2}, {"mass": 70.0})
    assert (p.mass, p.k1, p.alpha) == (70.0, 0.2, 0.604)
    assert info["mass"]["source"] == "trial metadata" and info["k1"]["source"] == "user (--set)"
    assert info["k1"]["unit"] == "N s^2/m^2"
    with pytest.raises(ParameterError, match="mass"):
        resolve_params({}, {})
    with pytest.raises(ParameterError, match="unknown"):
        resolve_params({"mass": 70.0, "drag": 1.0})
    with pytest.raises(ParameterError):
        ThreeMassParams(mass=70.0, alpha=1.5)
    with pytest.raises(ParameterError):
        ThreeMassParams(mass="heavy")


def test_result_table(run):
    _, res = run
    df = res.to_pandas()
    assert list(df.columns[:3]) == ["time", "body_x", "body_y"]
    assert len(df) == res.t.size
    for name in ("skate_l_force_lateral", "skate_r_force_friction", "skate_l_u", "skate_r_v", "kinetic_energy", "active"):
        assert name in df.columns
    # The inputs come back out unchanged (u, v, steer of the pattern, project frame).
    u, v, steer = PATTERN.shapes(res.t / PATTERN.period)
    np.testing.assert_allclose(df["skate_l_v"], v, atol=0.03)      # 6-harmonic fit of the shape
    np.testing.assert_allclose(df["skate_l_steer"], steer, atol=0.01)
