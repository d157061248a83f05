"""Fit model parameters to a trial by minimising J_min (Schwab et al. appendix 8.3).

The paper minimises J_min (eq. 24) over alpha and k1 with MATLAB's fmincon
(interior point). Here J_min is written as a sum of squares,
``J_min = sum_i r_i^2`` with ``r = (sim - meas) / (ybar_j sqrt(N_j M))``
stacked over the M variables (:func:`skatesim.comparison.paired_variables`),
and minimised with scipy's bounded trust-region least squares from several
starts. The pre-processed inputs are reused: each evaluation is one
:func:`simulate` call (whose initial speed is re-fitted to the first stroke,
a handful of short simulations that are counted too).

Uncertainty: two standard errors per parameter, the larger is reported.

* curvature: the Gauss-Newton covariance ``s^2 (J^T J)^-1`` at the optimum,
  with ``s^2`` from the residuals and the number of samples reduced to an
  effective number for their lag-1 autocorrelation (residuals of a time
  series are far from independent);
* stroke jackknife: leave one complete stroke out, take one Gauss-Newton
  step from the optimum with that stroke's residuals removed (no extra
  simulations), and use the spread of those estimates. It catches error
  that varies from stroke to stroke, which the curvature does not.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import least_squares

from ..comparison import ERROR_VARIABLES, characteristic_values, paired_variables
from ..errors import ParameterError, SkatesimError
from ..models.three_mass_2d import ThreeMassParams
from ..models.two_mass_3d import TwoMassParams
from ..parameters import fit_bounds

#: Search bounds per parameter (Schwab et al. appendix 8.3 for alpha and k1), from the parameter fields.
FIT_BOUNDS = {**fit_bounds(ThreeMassParams), **fit_bounds(TwoMassParams)}


@dataclass(frozen=True)
class FitResult:
    """Outcome of :func:`fit_parameters`.

    Attributes
    ----------
    fitted : dict of name -> float
        Best parameter values.
    uncertainty : dict of name -> float
        Reported standard error (the larger of ``se_curvature`` and
        ``se_jackknife``), parameter units.
    se_curvature, se_jackknife : dict of name -> float
    objective : float
        J_min at the optimum.
    n_simulations : int
        Model simulations run (objective and Jacobian evaluations, each
        with its initial-speed fit counted as one).
    wall_time : float
        Seconds.
    starts : list of dict
        Per start: initial values, final values, J_min, iterations.
    bounds : dict of name -> (lo, hi)
    params : object
        The model's parameter dataclass with the fitted values.
    message : str
    """

    fitted: dict
    uncertainty: dict
    se_curvature: dict
    se_jackknife: dict
    objective: float
    n_simulations: int
    wall_time: float
    starts: list
    bounds: dict
    params: object
    message: str = ""
    correlation: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """JSON-ready summary (``summary.json["fit"]``)."""
        return {
            "fitted": self.fitted, "uncertainty": self.uncertainty,
            "se_curvature": self.se_curvature, "se_jackknife": self.se_jackknife,
            "correlation": self.correlation,
            "objective_J_min": self.objective, "n_simulations": self.n_simulations,
            "wall_time_s": self.wall_time, "bounds": {k: list(v) for k, v in self.bounds.items()},
            "starts": self.starts, "message": self.message,
            "method": "bounded trust-region least squares on the J_min residuals (scipy least_squares, trf), "
                      "several starts; uncertainty = sqrt(max(SE)^2 + bias^2) over the curvature SE "
                      "(autocorrelation-corrected sample size), the stroke-jackknife SE and, when run, the "
                      "noise-bootstrap SE and bias (combined_uncertainty)",
        }


def simulate_fitted(model, inputs, params, *, substeps: int = 1):
    """Fit the initial state for ``params`` (``model.initial_state``), then simulate from it.

    J_min is evaluated this way at every parameter value: the initial speed
    that best follows the first stroke depends on the parameters, and
    ``simulate`` itself is pure.
    """
    return model.simulate(model.initial_state(inputs, params, substeps=substeps), params, substeps=substeps)


class Objective:
    """J_min as a residual vector of the parameters being fitted.

    Parameters
    ----------
    model : module
        Model module (``simulate``, parameter dataclass).
    inputs : model inputs
        Pre-processed once; never re-made here.
    params : parameter dataclass
        Values of the parameters that are not fitted.
    names : sequence of str
        Parameters to fit.
    measured : dict, optional
        Measured signals to compare with (default ``inputs.measured``);
        the false-data study passes corrupted ones.
    """

    def __init__(self, model, inputs, params, names, measured=None, substeps=1):
        self.model, self.inputs, self.params, self.names = model, inputs, params, list(names)
        self.measured = dict(inputs.measured if measured is None else measured)
        self.substeps = substeps
        self.n_simulations = 0
        first = simulate_fitted(model, inputs, params, substeps=substeps)
        self.n_simulations += 1
        _, meas = paired_variables(first.columns, self.measured)
        self.variables = [v for v in ERROR_VARIABLES if v in meas]
        self.characteristic = characteristic_values(meas)
        bad = [v for v in self.variables if not (np.isfinite(self.characteristic[v]) and self.characteristic[v] > 0)]
        if bad:
            raise SkatesimError(f"cannot fit: the characteristic value of {', '.join(bad)} is zero")
        # Sample index of every residual, for the stroke jackknife.
        n = inputs.time.size
        self.sample_index = np.concatenate(
            [np.tile(np.arange(n), meas[v].size // n) for v in self.variables])

    def with_values(self, z):
        return replace(self.params, **dict(zip(self.names, (float(v) for v in z))))

    def residuals(self, z) -> np.ndarray:
        res = simulate_fitted(self.model, self.inputs, self.with_values(z), substeps=self.substeps)
        self.n_simulations += 1
        sim, meas = paired_variables(res.columns, self.measured)
        M = len(self.variables)
        parts = []
        for v in self.variables:
            d = sim[v] - meas[v]
            ok = np.isfinite(d)
            d = np.where(ok, d, 0.0)
            parts.append(d / (self.characteristic[v] * np.sqrt(max(ok.sum(), 1) * M)))
        return np.concatenate(parts)

    def j_min(self, z) -> float:
        r = self.residuals(z)
        return float(r @ r)


def _effective_n(r: np.ndarray, n_vars: int) -> float:
    """Samples corrected for lag-1 autocorrelation (per variable block)."""
    blocks = np.array_split(r, n_vars)
    rho = []
    for b in blocks:
        b = b - b.mean()
        den = float(b @ b)
        if den > 0 and b.size > 2:
            rho.append(float(b[1:] @ b[:-1]) / den)
    rho = float(np.clip(np.mean(rho) if rho else 0.0, 0.0, 0.99))
    return r.size * (1 - rho) / (1 + rho)


def fit_parameters(model, inputs, params, names, *, bounds=None, starts=None, n_starts: int = 3,
                   measured=None, substeps: int = 1, seed: int = 0) -> FitResult:
    """Estimate ``names`` by minimising J_min, from several starts.

    Parameters
    ----------
    model : module
        E.g. :mod:`skatesim.models.three_mass_2d`.
    inputs : model inputs
        From ``model.inputs_from(trial)``.
    params : parameter dataclass
        Start values and the fixed parameters.
    names : sequence of str
        Parameters to fit, e.g. ``["alpha", "k1"]``.
    bounds : dict, optional
        ``{name: (lo, hi)}``; default: the fit bounds in the parameter fields
        (:func:`skatesim.parameters.fit_bounds`).
    starts : list of sequences, optional
        Explicit start points; default: the given values, then
        ``n_starts - 1`` points of a seeded Latin-hypercube in the bounds.
    measured : dict, optional
        Measured signals (default ``inputs.measured``).
    substeps : int
        RK4 steps per sample.
    seed : int
        Seed of the start points.

    Returns
    -------
    FitResult
    """
    t0 = _time.perf_counter()
    names = list(dict.fromkeys(names))
    if not names:
        raise ParameterError("--fit needs at least one parameter name, e.g. --fit alpha,k1")
    known = [f for f in params.__dataclass_fields__]
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ParameterError(f"cannot fit unknown parameter(s) {', '.join(unknown)}; known: {', '.join(known)}")
    own = fit_bounds(type(params))
    bounds = {n: tuple((bounds or {}).get(n, own.get(n, (None, None)))) for n in names}
    missing = [n for n, b in bounds.items() if None in b]
    if missing:
        raise ParameterError(f"no fit bounds for {', '.join(missing)}")
    lo = np.array([bounds[n][0] for n in names], float)
    hi = np.array([bounds[n][1] for n in names], float)
    x0 = np.clip([getattr(params, n) for n in names], lo, hi)
    if starts is None:
        rng = np.random.default_rng(seed)
        k = max(n_starts - 1, 0)
        lhs = (rng.permuted(np.tile(np.arange(k), (len(names), 1)), axis=1).T + rng.random((k, len(names)))) / max(k, 1)
        starts = [x0] + [lo + (hi - lo) * (0.05 + 0.9 * row) for row in lhs]
    obj = Objective(model, inputs, params, names, measured=measured, substeps=substeps)
    scale = hi - lo
    runs, best = [], None
    for s in starts:
        s = np.clip(np.asarray(s, float), lo, hi)
        sol = least_squares(obj.residuals, s, bounds=(lo, hi), method="trf", x_scale=scale,
                            diff_step=1e-4, xtol=1e-10, ftol=1e-12, gtol=1e-12, max_nfev=60)
        j = float(2 * sol.cost)
        runs.append({"start": dict(zip(names, s.tolist())), "end": dict(zip(names, sol.x.tolist())),
                     "J_min": j, "evaluations": int(sol.nfev), "status": int(sol.status)})
        if best is None or j < best[1]:
            best = (sol, j)
    sol, j_best = best
    # Uncertainty at the optimum.
    # A fresh central-difference Jacobian at the optimum (the solver's last
    # one may be stale or scaled at an active bound).
    r = obj.residuals(sol.x)
    steps = 1e-4 * (hi - lo)
    cols = []
    for i in range(len(names)):
        dz = np.zeros(len(names))
        dz[i] = steps[i]
        zp, zm = np.clip(sol.x + dz, lo, hi), np.clip(sol.x - dz, lo, hi)
        cols.append((obj.residuals(zp) - obj.residuals(zm)) / (zp[i] - zm[i]))
    Jac = np.array(cols).T
    p = len(names)
    n_eff = _effective_n(r, len(obj.variables))
    # Plain Gauss-Newton covariance for a residual vector whose squares sum to
    # J: var = s^2 (J^T J)^-1 with s^2 = RSS / (n_eff - p) per residual (the
    # residuals are already scaled, so n counts them); the factor r.size /
    # n_eff inflates it for the correlated samples.
    cov = np.linalg.pinv(Jac.T @ Jac) * (float(r @ r) / max(r.size - p, 1)) * (r.size / max(n_eff, 1.0))
    se_curv = np.sqrt(np.clip(np.diag(cov), 0, None))
    se_jack = _stroke_jackknife(inputs, obj, r, Jac)
    se = np.fmax(se_curv, np.nan_to_num(se_jack, nan=0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se_curv, se_curv)
    fitted = dict(zip(names, sol.x.tolist()))
    at_bound = [n for n, v, a, b in zip(names, sol.x, lo, hi) if np.isclose(v, a) or np.isclose(v, b)]
    message = "converged" if sol.status > 0 else f"stopped: {sol.message}"
    if at_bound:
        message += f"; {', '.join(at_bound)} at a bound of the search range"
    return FitResult(
        fitted=fitted,
        uncertainty=dict(zip(names, se.tolist())),
        se_curvature=dict(zip(names, se_curv.tolist())),
        se_jackknife=dict(zip(names, np.nan_to_num(se_jack, nan=0.0).tolist())),
        objective=j_best, n_simulations=obj.n_simulations, wall_time=_time.perf_counter() - t0,
        starts=runs, bounds=bounds, params=obj.with_values(sol.x), message=message,
        correlation=np.nan_to_num(corr).tolist(),
    )


def _stroke_jackknife(inputs, obj, r, Jac) -> np.ndarray:
    """Leave-one-stroke-out spread from one Gauss-Newton step each (no new simulations)."""
    times = inputs.schedule.times
    t = inputs.time[obj.sample_index]
    estimates = []
    for a, b in zip(times[:-1], times[1:]):
        keep = ~((t >= a) & (t < b))
        Jk, rk = Jac[keep], r[keep]
        try:
            step = -np.linalg.lstsq(Jk, rk, rcond=None)[0]
        except np.linalg.LinAlgError:
            continue
        estimates.append(step)
    k = len(estimates)
    if k < 3:
        return np.full(Jac.shape[1], np.nan)
    est = np.array(estimates)
    return np.sqrt((k - 1) / k * np.sum((est - est.mean(axis=0)) ** 2, axis=0))


def noise_bootstrap(model, trial, fit: FitResult, *, replicates: int = 5, seed: int = 0,
                    inputs_options: dict | None = None, show_progress: bool = False) -> dict:
    """Parametric bootstrap of a fit over measurement noise.

    The fitted model's own output (body and skate positions, normal forces)
    is turned into ``replicates`` new trials with fresh noise of the size
    the pre-processing found in the data (residual RMS of the position and
    force fits), and each is pre-processed and fitted again from the
    optimum. The spread of those estimates is the uncertainty caused by
    measurement noise, including the bias it puts into the fitted inputs,
    which the curvature of J_min does not see; their mean minus the
    original estimate is the bias.

    Returns
    -------
    dict
        ``{"se": {name: SE}, "bias": {name: mean - estimate}, "estimates":
        [{name: value}, ...], "noise": {...}, "n_simulations": int}``
    """
    from ..progress import progress
    from ..trial import Trial

    inputs_options = dict(inputs_options or {})
    inputs = model.inputs_from(trial, **inputs_options)
    res = simulate_fitted(model, inputs, fit.params)
    q = inputs.notes.get("fit_quality", {})
    sigma_pos = float(np.nanmedian([q[k]["rms"] for k in ("body_x", "body_y") if k in q])) if q else 0.0
    force_res = []
    for s in "lr":
        name = f"skate_{s}_normal"
        if name in trial and np.isfinite(res.columns[name]).any():
            force_res.append(np.asarray(trial[name], float) - res.columns[name])
    sigma_force = float(np.nanstd(np.concatenate(force_res))) if force_res else 0.0
    rng = np.random.default_rng(seed)
    names = list(fit.fitted)
    start = np.array([fit.fitted[n] for n in names])
    estimates, n_sim = [], 0
    for _ in progress(range(replicates), label="noise bootstrap", enabled=show_progress):
        sig = dict(trial.signals)
        n = trial.time.size
        for c in ("body_x", "body_y", "skate_l_x", "skate_l_y", "skate_r_x", "skate_r_y"):
            sig[c] = res.columns[c] + sigma_pos * rng.standard_normal(n)
        for s in "lr":
            name = f"skate_{s}_normal"
            if name in sig and np.isfinite(res.columns[name]).any():
                sig[name] = res.columns[name] + sigma_force * rng.standard_normal(n)
        replica = Trial(trial.time, sig, trial.metadata, name=f"{trial.name}-bootstrap")
        rin = model.inputs_from(replica, **inputs_options)
        rfit = fit_parameters(model, rin, fit.params, names, bounds=fit.bounds, starts=[start])
        n_sim += rfit.n_simulations
        estimates.append(rfit.fitted)
    arr = np.array([[e[n] for n in names] for e in estimates])
    se = arr.std(axis=0, ddof=1) if len(arr) > 1 else np.full(len(names), np.nan)
    bias = arr.mean(axis=0) - start
    return {"se": dict(zip(names, se.tolist())), "bias": dict(zip(names, bias.tolist())),
            "estimates": estimates, "replicates": replicates,
            "noise": {"position_m": sigma_pos, "normal_force_N": sigma_force},
            "n_simulations": n_sim + 1}


def combined_uncertainty(fit: FitResult, boot: dict | None) -> dict:
    """Reported uncertainty: sqrt(max(SE)^2 + bias^2) over the available estimates."""
    out = {}
    for n in fit.fitted:
        ses = [fit.se_curvature.get(n, 0.0), fit.se_jackknife.get(n, 0.0)]
        bias = 0.0
        if boot:
            ses.append(boot["se"].get(n, 0.0))
            bias = boot["bias"].get(n, 0.0)
        ses = [s for s in ses if s is not None and np.isfinite(s)]
        out[n] = float(np.hypot(max(ses) if ses else 0.0, bias))
    return out


#: A fitted parameter counts as not identified when one standard deviation spans at least this
#: share of its fit range: its +-2 SD interval then covers the whole range, so the data have not
#: narrowed it down.
NOT_IDENTIFIED_SHARE = 0.25

#: What identifies each parameter, and the trial signals that carry that information.
_IDENTIFIED_BY = {
    "alpha": ("the share of the weight on the active skate shows in the skate forces and the lean",
              ("skate_l_normal", "skate_r_normal", "skate_l_lean", "skate_r_lean"),
              "add skate normal forces (skate_l_normal, skate_r_normal) and lean angles (skate_l_lean, skate_r_lean)"),
    "eta": ("the share of the mass on the active skate shows in the skate forces and the body height",
            ("skate_l_normal", "skate_r_normal", "body_z"),
            "add skate normal forces (skate_l_normal, skate_r_normal) and the body height (body_z)"),
    "k1": ("air drag is told apart from friction by how the resistance grows with speed",
           (), "add a glide test (skatesim glide) or trials at clearly different speeds"),
    "mu": ("ice friction is told apart from air drag by a glide at low and high speed",
           (), "add a glide test (skatesim glide)"),
}


def identifiability(fitted, uncertainty: dict, bounds: dict, columns=()) -> list[dict]:
    """The fitted parameters the data do not identify, with what would identify them.

    Parameters
    ----------
    fitted : iterable of str
        Names of the fitted parameters.
    uncertainty : dict of str to float
        Their combined uncertainty (1 SD, :func:`combined_uncertainty`), in their units.
    bounds : dict of str to (float, float)
        Their fit ranges (:func:`skatesim.parameters.fit_bounds`).
    columns : iterable of str
        The trial's signals, to say which of the identifying ones are missing.

    Returns
    -------
    list of dict
        One per parameter whose SD is at least :data:`NOT_IDENTIFIED_SHARE` of its range:
        ``parameter``, ``sd``, ``range``, ``share`` (SD / range width) and ``message`` (one line).

    Examples
    --------
    >>> rows = identifiability(["alpha", "k1"], {"alpha": 0.48, "k1": 0.004},
    ...                        {"alpha": (0.0, 1.0), "k1": (0.1, 0.3)}, ["body_x", "body_y"])
    >>> [r["parameter"] for r in rows], rows[0]["message"].split(";")[0]
    (['alpha'], 'alpha is not identified by positions alone (± 0.48 (1 SD) over its fit range 0-1)')
    """
    have = set(columns)
    out = []
    for name in fitted:
        sd = uncertainty.get(name)
        lo, hi = bounds.get(name, (None, None))
        if sd is None or lo is None or not np.isfinite(sd) or hi <= lo:
            continue
        share = float(sd) / float(hi - lo)
        if share < NOT_IDENTIFIED_SHARE:
            continue
        why, signals, advice = _IDENTIFIED_BY.get(
            name, ("the trial's signals barely change with it", (), "measure a quantity it acts on"))
        missing = [c for c in signals if c not in have]
        if signals and not missing:
            advice = "the identifying signals are there but too noisy or too short: a longer trial would help"
        what = "positions alone" if not any(c in have for c in signals) and signals else "this trial"
        out.append({"parameter": name, "sd": float(sd), "range": [float(lo), float(hi)], "share": share,
                    "message": f"{name} is not identified by {what} (± {sd:.2g} (1 SD) over its fit range "
                               f"{lo:g}-{hi:g}); {why}: {advice}"})
    return out
