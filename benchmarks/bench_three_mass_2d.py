"""Speed benchmark of the ``three-mass-2d`` model: skatesim vs a plain scipy solve_ivp.

Usage::

    python benchmarks/bench_three_mass_2d.py

What it does (one process, about 30 s, most of it building the virtual trial):

1. builds a ~10 s virtual trial at 100 Hz (rider 1, 13 strokes, steer
   columns included) and pre-processes it with ``inputs_from``;
2. fits the initial state once (``fit_initial_state``) and starts every run
   from it (``simulate`` is pure), so all methods integrate the same problem;
3. reference: ``simulate(..., substeps=50)`` (RK4 at 0.2 ms);
4. skatesim: ``simulate(...)`` at the sample step (0.01 s), best of N;
5. baseline: per segment between switches, ``scipy.integrate.solve_ivp``
   (RK45 at rtol=1e-9 and DOP853 at rtol=1e-8, atol=1e-10, ``t_eval`` = the
   sample times)
   on the state (x, y, vx, vy) in the paper frame. Its right-hand side
   evaluates the prescribed inputs at t with ``inputs.prescribed(k, [t])`` on
   every call and then the sympy-generated scalar RHS
   (``three_mass_equations.rhs_function(side, "math")``). At every switch the
   body velocity is projected on the new skate's constraint
   (``three_mass_equations.constraint_row_function``), as skatesim does.

Prints a table of wall time, max |body_x error| and max |body_vx error|
against the reference and the ratio baseline_time / skatesim_time.
"""

from __future__ import annotations

import dataclasses
import os
import platform
import sys
import time

import numpy as np
import scipy
from scipy.integrate import solve_ivp

from skatesim.models import three_mass_2d as tm
from skatesim.models import three_mass_equations as eqs
from skatesim.models.three_mass_2d import ThreeMassParams, fit_initial_state, inputs_from, simulate
from skatesim.virtual.skater import RIDERS, make_trial

N_REPEAT_SKATESIM = 15
N_REPEAT_BASELINE = 3
REF_SUBSTEPS = 50
BASELINES = (
    # (label, method, rtol, atol)
    # RK45 at rtol=1e-8 is already better than skatesim in x and vx but not in
    # vy (1.1e-7 vs 2.0e-8 m/s); 1e-9 makes it better in all four components.
    ("scipy solve_ivp RK45", "RK45", 1e-9, 1e-10),
    ("scipy solve_ivp DOP853", "DOP853", 1e-8, 1e-10),
)


def best_of(n, fn):
    """(best wall time in s, last return value) over n calls of fn()."""
    best, out = np.inf, None
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def scipy_baseline(inputs, params, method, rtol, atol, profile=None):
    """Plain solve_ivp integration of the same equations, segment by segment.

    Returns body x, y, vx, vy at ``inputs.time`` in the project frame and the
    total number of RHS evaluations. With ``profile`` (a list), the time
    spent in ``inputs.prescribed`` is accumulated in ``profile[0]`` (used in
    an extra, untimed run only).
    """
    t_s = inputs.time
    pt = (params.mass, params.alpha, params.k1, params.mu, params.g)
    rhs = {s: eqs.rhs_function(s, "math") for s in tm.SIDES}
    rows = {s: eqs.constraint_row_function(s, "math") for s in tm.SIDES}
    # Same segment clipping as simulate().
    segments = [(max(a, t_s[0]), min(b, t_s[-1]), s) for a, b, s in inputs.schedule.segments()]
    segments = [seg for k, seg in enumerate(segments) if k == 0 or seg[0] < t_s[-1]]

    x0 = np.asarray(inputs.initial_state, float)
    z = np.array([x0[0], -x0[1], x0[2], -x0[3]])      # paper frame: y_p = -y
    out = np.full((t_s.size, 4), np.nan)
    nfev = 0
    for k, (ta, tb, side) in enumerate(segments):
        f = rhs[side]

        def fun(t, z, k=k, f=f):
            pre = inputs.prescribed(k, [t])[:, 0]
            a = f(z[0], z[1], z[2], z[3], *pre, *pt)
            return [z[2], z[3], a[0], a[1]]

        if profile is not None:
            def fun(t, z, k=k, f=f):  # noqa: F811 - same RHS, instrumented
                c0 = time.perf_counter()
                pre = inputs.prescribed(k, [t])[:, 0]
                profile[0] += time.perf_counter() - c0
                a = f(z[0], z[1], z[2], z[3], *pre, *pt)
                return [z[2], z[3], a[0], a[1]]

        # Switch (or start): project the velocity on the active skate's constraint.
        pre0 = inputs.prescribed(k, [ta])[:, 0]
        Df, dp = rows[side](z[0], z[1], z[2], z[3], *pre0, *pt)
        c = Df[0] * z[2] + Df[1] * z[3] + dp
        lam = c / (Df[0] ** 2 + Df[1] ** 2)
        z = np.array([z[0], z[1], z[2] - lam * Df[0], z[3] - lam * Df[1]])

        last = k == len(segments) - 1
        sel = (t_s >= ta) & ((t_s <= tb) if last else (t_s < tb))
        if tb <= ta:
            out[sel] = z
            continue
        t_eval = t_s[sel]
        extra = t_eval.size == 0 or t_eval[-1] < tb     # also evaluate at the segment end
        if extra:
            t_eval = np.append(t_eval, tb)
        sol = solve_ivp(fun, (ta, tb), z, method=method, rtol=rtol, atol=atol, t_eval=t_eval)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed on segment {k}: {sol.message}")
        nfev += sol.nfev
        out[sel] = (sol.y[:, :-1] if extra else sol.y).T
        z = sol.y[:, -1].copy()
    x, y_p, vx, vy = out.T
    return np.column_stack([x, -y_p, vx, -vy]), nfev


def main() -> int:
    print("three-mass-2d speed benchmark")
    print(f"python {platform.python_version()} ({platform.python_implementation()}), numpy {np.__version__}, "
          f"scipy {scipy.__version__}")
    print(f"machine: {platform.platform()}, {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} logical CPUs (all timings single-threaded)")
    print()

    t0 = time.perf_counter()
    params = ThreeMassParams(**RIDERS[1])
    trial, _truth = make_trial(params, n_strokes=13, include_steer=True)
    inputs = inputs_from(trial)
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    x0 = fit_initial_state(inputs, params)
    inputs0 = dataclasses.replace(inputs, initial_state=x0)
    t_fit = time.perf_counter() - t0
    t = inputs0.time
    dt = float(np.median(np.diff(t)))
    print(f"trial: {t.size} samples, {t[-1] - t[0]:.2f} s at {1 / dt:.0f} Hz, "
          f"{inputs0.schedule.n_switches} switches (build + inputs_from {t_build:.1f} s, "
          f"fit_initial_state {t_fit:.2f} s; sympy code generation is warm after this)")

    t0 = time.perf_counter()
    ref = simulate(inputs0, params, substeps=REF_SUBSTEPS)
    t_ref = time.perf_counter() - t0
    ref_x, ref_vx = ref.columns["body_x"], ref.columns["body_vx"]
    comps = ("body_x", "body_y", "body_vx", "body_vy")
    ref_all = np.column_stack([ref.columns[c] for c in comps])
    all_err = {}
    print(f"reference: skatesim RK4, substeps={REF_SUBSTEPS} (h = {dt / REF_SUBSTEPS * 1e3:.2f} ms), "
          f"{t_ref:.2f} s")
    print()

    rows = []
    t_sk, res = best_of(N_REPEAT_SKATESIM, lambda: simulate(inputs0, params))
    n_steps = res.diagnostics["n_steps"]
    rows.append(("skatesim simulate (RK4, h=0.01 s)", t_sk,
                 np.max(np.abs(res.columns["body_x"] - ref_x)),
                 np.max(np.abs(res.columns["body_vx"] - ref_vx)),
                 f"{4 * n_steps} RHS evals, best of {N_REPEAT_SKATESIM}"))
    all_err[rows[-1][0]] = np.max(np.abs(np.column_stack([res.columns[c] for c in comps]) - ref_all), axis=0)

    # Post-processing share of simulate() (outputs, forces, power at the
    # samples; vectorised numpy), which the baseline does not do.
    t_post = None
    try:
        states = np.column_stack([ref.columns["body_x"], -ref.columns["body_y"], ref.columns["body_vx"],
                                  -ref.columns["body_vy"], np.zeros((t.size, 4))])
        t_post, _ = best_of(N_REPEAT_SKATESIM, lambda: tm._outputs(inputs0, params, states))
    except Exception as exc:  # private helper; the benchmark must not depend on it
        print(f"(could not time the post-processing: {exc})")

    shares = {}
    for label, method, rtol, atol in BASELINES:
        tb, (xy, nfev) = best_of(N_REPEAT_BASELINE,
                                 lambda: scipy_baseline(inputs0, params, method, rtol, atol))
        rows.append((label, tb, np.max(np.abs(xy[:, 0] - ref_x)), np.max(np.abs(xy[:, 2] - ref_vx)),
                     f"rtol={rtol:g} atol={atol:g}, {nfev} RHS evals, best of {N_REPEAT_BASELINE}"))
        all_err[label] = np.max(np.abs(xy - ref_all), axis=0)
        prof = [0.0]
        c0 = time.perf_counter()
        scipy_baseline(inputs0, params, method, rtol, atol, profile=prof)
        shares[label] = prof[0] / (time.perf_counter() - c0)

    # Per-call costs behind the ratio (mean over many calls, one segment).
    k_mid = len(inputs0.schedule.sides) // 2
    side_mid = inputs0.schedule.sides[k_mid]
    t_mid = 0.5 * (inputs0.schedule.breaks[k_mid] + inputs0.schedule.breaks[k_mid + 1])
    f_mid = eqs.rhs_function(side_mid, "math")
    pt = (params.mass, params.alpha, params.k1, params.mu, params.g)
    pre_mid = tuple(inputs0.prescribed(k_mid, [t_mid])[:, 0].tolist())
    z_mid = (ref_x[t.size // 2], 0.0, ref_vx[t.size // 2], 0.0)
    n_calls = 2000
    c_pre, _ = best_of(3, lambda: [inputs0.prescribed(k_mid, [t_mid]) for _ in range(n_calls)])
    c_rhs, _ = best_of(3, lambda: [f_mid(*z_mid, *pre_mid, *pt) for _ in range(n_calls)])
    nodes = np.linspace(inputs0.schedule.breaks[k_mid], inputs0.schedule.breaks[k_mid + 1], 151)
    c_vec, _ = best_of(3, lambda: [inputs0.prescribed(k_mid, nodes) for _ in range(20)])

    head = f"{'method':<36} {'wall time (s)':>13} {'max |x err| (m)':>16} {'max |vx err| (m/s)':>19} {'ratio':>7}  notes"
    print(head)
    print("-" * len(head))
    for label, wall, ex, ev, note in rows:
        print(f"{label:<36} {wall:13.4f} {ex:16.2e} {ev:19.2e} {wall / t_sk:7.1f}  {note}")
    print()
    print("ratio = method wall time / skatesim wall time; errors vs the reference at the "
          f"{t.size} sample times.")
    if t_post is not None:
        print(f"skatesim time includes its post-processing (outputs at the samples, ~{t_post:.4f} s); "
              f"integration only ~{t_sk - t_post:.4f} s.")
    print(f"per call: inputs.prescribed(k, [t]) {c_pre / n_calls * 1e6:.0f} us, generated scalar RHS "
          f"{c_rhs / n_calls * 1e6:.0f} us; prescribed(k, nodes) for a whole segment "
          f"({nodes.size} times) {c_vec / 20 * 1e6:.0f} us")
    for label, wall, *_ in rows[1:]:
        rest = wall * (1 - shares[label])
        print(f"{label}: {100 * shares[label]:.0f} % of its time is in inputs.prescribed(k, [t]) "
              f"(instrumented run); the rest, ~{rest:.3f} s, is {rest / t_sk:.1f} x skatesim's time")
    print("max errors of all four body components (x m, y m, vx m/s, vy m/s):")
    for label, e in all_err.items():
        print(f"  {label:<36} " + "  ".join(f"{v:.2e}" for v in e))
    e_sk = all_err[rows[0][0]]
    ok_acc = all(np.all(all_err[r[0]] <= e_sk) for r in rows[1:])
    print("baselines at least as accurate as skatesim at 0.01 s in x, y, vx and vy:", "yes" if ok_acc else "NO")
    return 0


if __name__ == "__main__":
    sys.exit(main())
