"""Physics and numerics of the Zhu et al. force-estimation core (skatesim.grf)."""

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from skatesim.grf import curves, kinetics
from skatesim.grf.blade import blade_matrix, skate_axes
from skatesim.grf.boxlsq import BoxLSQ
from skatesim.grf.drag import QuadraticDrag
from skatesim.grf.ga import GASettings, minimize

DEG = np.pi / 180


# ------------------------------------------------------------------ blade geometry
def test_upright_straight_blade_maps_normal_force_to_vertical():
    A = blade_matrix([0.0], [0.0], [0.0], [0.0], mu=0.0)[0]
    for col in (0, 2):
        np.testing.assert_allclose(A[:, col], [0, 0, 1], atol=1e-15)
    # Lateral forces point medially: left skate -> -y (to the right), right skate -> +y.
    np.testing.assert_allclose(A[:, 1], [0, -1, 0], atol=1e-15)
    np.testing.assert_allclose(A[:, 3], [0, 1, 0], atol=1e-15)


def test_skate_axes_orthonormal_and_mirror_symmetric():
    rng = np.random.default_rng(1)
    psi, alpha = rng.uniform(-0.3, 0.3, 50), rng.uniform(-0.5, 1.0, 50)
    fl, nl, ll = skate_axes(psi, alpha, "l")
    fr, nr, lr = skate_axes(-psi, alpha, "r")
    for a, b in ((fl, nl), (fl, ll), (nl, ll)):
        np.testing.assert_allclose(np.sum(a * b, axis=1), 0, atol=1e-14)
    for a in (fl, nl, ll):
        np.testing.assert_allclose(np.linalg.norm(a, axis=1), 1, atol=1e-14)
    mirror = np.array([1, -1, 1])  # reflection y -> -y maps the left skate onto the right one
    for a, b in ((fl, fr), (nl, nr), (ll, lr)):
        np.testing.assert_allclose(a * mirror, b, atol=1e-14)


def test_medial_lean_tilts_the_normal_force_toward_the_midline():
    _, n_l, _ = skate_axes([0.0], [30 * DEG], "l")
    _, n_r, _ = skate_axes([0.0], [30 * DEG], "r")
    assert n_l[0, 1] < 0 < n_r[0, 1]  # left skate pushes the body right, right skate left
    np.testing.assert_allclose(n_l[0, 2], np.cos(30 * DEG))


def test_outward_steer_gives_propulsion_and_friction_opposes_motion():
    A = blade_matrix([10 * DEG], [30 * DEG], [0.0], [0.0], mu=0.01)[0]
    assert A[0, 0] > 0   # outward-steered, medially-leaned left skate: normal force has a +x part
    A0 = blade_matrix([0.0], [0.0], [0.0], [0.0], mu=0.01)[0]
    np.testing.assert_allclose(A0[0, 0], -0.01)


# ------------------------------------------------------------------ bounded least squares
def _random_problems(n, rng, pinned_fraction=0.3):
    A = rng.normal(size=(n, 3, 4))
    b = 3 * rng.normal(size=(n, 3))
    lo = rng.uniform(-2, 0, size=(n, 4))
    hi = lo + rng.uniform(0, 2, size=(n, 4))
    pin = rng.random((n, 4)) < pinned_fraction
    hi[pin] = lo[pin]
    return A, b, lo, hi, pin


def _reference(A, b, lo, hi, pin, reg=0.0, x_ref=None):
    out = np.zeros_like(lo)
    for k in range(len(A)):
        free = ~pin[k]
        out[k, pin[k]] = lo[k, pin[k]]
        if not free.any():
            continue
        Ak, bk = A[k], b[k]
        if reg:
            Ak = np.vstack([Ak, np.sqrt(reg) * np.eye(4)])
            bk = np.concatenate([bk, np.sqrt(reg) * x_ref[k]])
        bk = bk - Ak[:, pin[k]] @ lo[k, pin[k]]
        out[k, free] = lsq_linear(Ak[:, free], bk, bounds=(lo[k, free], hi[k, free]), method="trf",
                                  tol=1e-14, lsmr_tol=None, max_iter=10000).x
    return out


def test_box_lsq_matches_lsq_linear_unique_optimum():
    rng = np.random.default_rng(2)
    A, b, lo, hi, pin = _random_problems(300, rng)
    x_ref = rng.normal(size=lo.shape)
    x = BoxLSQ(A, reg=1e-3).solve(b, lo, hi, x_ref)
    np.testing.assert_allclose(x, _reference(A, b, lo, hi, pin, 1e-3, x_ref), atol=1e-6)


def test_box_lsq_underdetermined_reaches_the_optimal_objective():
    rng = np.random.default_rng(3)
    A, b, lo, hi, pin = _random_problems(300, rng)
    x = BoxLSQ(A).solve(b, lo, hi)
    ref = _reference(A, b, lo, hi, pin)
    f = lambda z: 0.5 * np.sum((np.einsum("kij,kj->ki", A, z) - b) ** 2, axis=1)  # noqa: E731
    assert np.all(f(x) <= f(ref) + 1e-9)
    assert np.all((x >= lo - 1e-12) & (x <= hi + 1e-12))


def test_box_lsq_batches_share_the_matrices():
    rng = np.random.default_rng(4)
    A, b, lo, hi, _ = _random_problems(40, rng, 0.0)
    solver = BoxLSQ(A, reg=1e-4)
    lo2 = np.stack([lo, lo - 1.0])
    hi2 = np.stack([hi, hi + 1.0])
    x = solver.solve(b, lo2, hi2)
    np.testing.assert_allclose(x[0], solver.solve(b, lo, hi))
    np.testing.assert_allclose(x[1], solver.solve(b, lo - 1.0, hi + 1.0))


def test_box_lsq_rejects_crossed_bounds():
    with pytest.raises(ValueError, match="lower bounds exceed"):
        BoxLSQ(np.eye(3, 4)[None]).solve(np.zeros((1, 3)), np.ones((1, 4)), np.zeros((1, 4)))


# ------------------------------------------------------------------ force curves
def test_curve_passes_through_its_characteristic_points():
    tau = np.array([0.0, 0.2, 0.8, 1.0])
    n = curves.shape("normal", tau, 0.2, 1.0, 0.8, 1.3)
    np.testing.assert_allclose(n, [0.0, 1.0, 1.3, 0.0], atol=1e-12)
    lat = curves.shape("lateral", tau, 0.2, -0.2, 0.8, 0.7)
    np.testing.assert_allclose(lat, [0.0, -0.2, 0.7, 0.0], atol=1e-12)
    # The characteristic points are the extremes: a peak/dip/peak shape for the normal force.
    fine = np.linspace(0, 1, 2001)
    nf = curves.shape("normal", fine, 0.2, 1.0, 0.8, 1.3)
    assert nf.max() == pytest.approx(1.3) and nf[(fine > 0.2) & (fine < 0.8)].min() == pytest.approx(
        curves.DIP * 1.15)
    assert np.all(curves.shape("normal", np.array([-0.1, 1.1]), 0.2, 1.0, 0.8, 1.3) == 0)


def test_bounds_zero_off_ice_and_window_of_table4():
    t = np.arange(0, 1.0, 0.01)
    strokes = [curves.Stroke("l", 0.1, 0.6, 0.1, 0.6)]
    layout = curves.stroke_layout(t, strokes)
    p = np.tile(curves.DEFAULT, (1, 1))
    cv = curves.curve_values(layout, p, len(t))
    lo, hi = curves.force_bounds(cv, curves.contact_mask(layout, len(t)), 800.0)
    off = (t < 0.1) | (t > 0.6)
    assert np.all(lo[off] == 0) and np.all(hi[off] == 0) and np.all(hi[:, 2:] == 0)
    on = ~off
    np.testing.assert_allclose(hi[on, 0] - cv[on, 0] * 800, 0.2 * 800)
    np.testing.assert_allclose(hi[on, 1] - lo[on, 1], 0.6 * 800)
    assert np.all(lo[:, 0] >= 0)  # the ice cannot pull


# ------------------------------------------------------------------ kinetics
def test_integrate_free_flight_is_exact_parabola():
    t = np.linspace(0, 1, 151)
    A = blade_matrix(np.zeros(151), np.zeros(151), np.zeros(151), np.zeros(151), 0.0)
    a = kinetics.ice_acceleration(A, np.zeros((151, 4)), 80.0, 9.81)
    p, v, _ = kinetics.integrate(t, a, [0, 0, 1], [10, 0.5, 2], 80.0, QuadraticDrag(0.0))
    np.testing.assert_allclose(p[:, 2], 1 + 2 * t - 0.5 * 9.81 * t ** 2, atol=1e-12)
    np.testing.assert_allclose(p[:, 1], 0.5 * t, atol=1e-12)


def test_integrate_drag_glide_second_order():
    """Glide with quadratic drag: v(t) = v0 / (1 + k v0 t / m); error falls 4x per halving."""
    m, k, v0 = 80.0, 0.5, 12.0
    errors = []
    for n in (51, 101, 201):
        t = np.linspace(0, 2, n)
        a = np.zeros((n, 3))
        p, v, _ = kinetics.integrate(t, a, [0, 0, 0], [v0, 0, 0], m, QuadraticDrag(k))
        exact = m / k * np.log(1 + k * v0 * t / m)
        errors.append(np.max(np.abs(p[:, 0] - exact)))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 3.5) & (ratios < 4.5)), ratios


def test_required_force_reproduces_motion_when_feasible():
    """If the bounds allow the exact solution, the integrated motion follows a_d."""
    rng = np.random.default_rng(5)
    n = 151
    t = np.linspace(0, 1, n)
    steer, lean = 0.1 * np.sin(3 * t), 0.3 + 0.2 * np.cos(2 * t)
    A = blade_matrix(steer, lean, -steer, lean, 0.005)
    F_true = np.column_stack([700 + 50 * np.sin(5 * t), 100 * t, np.zeros(n), np.zeros(n)])
    drag = QuadraticDrag(0.16)
    a_ice = kinetics.ice_acceleration(A, F_true, 80.0, 9.81)
    p, v, a = kinetics.integrate(t, a_ice, [0, 0, 1], [11, 0, 0], 80.0, drag)
    b = kinetics.required_force(a, v, 80.0, 9.81, drag)
    lo = np.where(np.arange(4) < 2, -2000.0, 0.0) * np.ones((n, 4))
    hi = np.where(np.arange(4) < 2, 2000.0, 0.0) * np.ones((n, 4))
    F = BoxLSQ(A, 1e-6).solve(b, lo, hi, F_true + rng.normal(size=F_true.shape))
    np.testing.assert_allclose(F, F_true, atol=1e-3)


# ------------------------------------------------------------------ genetic algorithm
def _rastrigin(X):
    return np.sum((X - 0.3) ** 2, axis=1) + 0.1 * np.sum(1 - np.cos(6 * np.pi * (X - 0.3)), axis=1)


def test_ga_finds_the_minimum_and_is_deterministic():
    s = GASettings(nind=200, subpop=10, maxgen=150, seed=7)
    r1 = minimize(_rastrigin, -np.ones(10), np.ones(10), s)
    r2 = minimize(_rastrigin, -np.ones(10), np.ones(10), s)
    assert np.max(np.abs(r1.x - 0.3)) < 1e-2
    np.testing.assert_array_equal(r1.x, r2.x)
    assert np.all(np.diff(r1.history) <= 0)  # elitist: the best never gets worse
    r3 = minimize(_rastrigin, -np.ones(10), np.ones(10), GASettings(nind=200, subpop=10, maxgen=150, seed=8))
    assert not np.array_equal(r1.x, r3.x)


def test_ga_respects_bounds_and_stops_on_tolerance():
    lb, ub = np.zeros(4), np.ones(4)
    r = minimize(lambda X: np.sum((X + 1.0) ** 2, axis=1), lb, ub, GASettings(nind=40, subpop=4, seed=1))
    np.testing.assert_allclose(r.x, 0.0, atol=1e-6)
    assert r.generations < 300 and "less than" in r.stopped
