"""Multi-population genetic algorithm of Zhu et al. (Fig. 15, Table 6).

Table 6 lists the parameters of the MATLAB genetic-algorithm toolbox's
multi-population scheme; this module implements that scheme for real-valued
variables, with every generation's offspring of all subpopulations
evaluated in one vectorised call:

* ``NIND`` individuals in total, split evenly into ``SUBPOP``
  subpopulations (300 / 20 = 15 each; with 300 per subpopulation the
  paper's run would need 1.6 million evaluations);
* linear ranking (selective pressure 2) and stochastic universal sampling
  of ``round(GGAP * n)`` parents per subpopulation;
* intermediate recombination with probability ``XOVR``: each child is
  ``p1 + a (p2 − p1)`` with ``a ~ U(−0.25, 1.25)`` per variable;
* breeder-GA mutation (Mühlenbein & Schlierkamp-Voosen 1993) of each
  variable with probability ``MUTR = 1 / NVAR``: a step of
  ``± 0.1 (ub − lb) Σ_{i<16} a_i 2^{−i}``, ``a_i = 1`` with probability 1/16;
* fitness-based reinsertion of the best ``INSR`` fraction of the offspring in
  place of the worst parents (the best individuals always survive);
* every ``MIGGEN`` generations the best ``MIGR`` fraction of each
  subpopulation migrates to the others (complete net), replacing their worst;
* the run stops after ``MAXGEN`` generations, or earlier when the best
  fitness improved by less than ``MAXTOR`` (relative) over the last
  ``MIGGEN`` generations.

All randomness comes from one seeded generator, so a run is reproducible.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..errors import ParameterError

__all__ = ["GASettings", "GAResult", "minimize"]


@dataclass(frozen=True)
class GASettings:
    """Table 6 of Zhu et al. (defaults) plus the random seed.

    Attributes
    ----------
    nind : int
        Individuals in total (NIND, 300).
    subpop : int
        Subpopulations (SUBPOP, 20).
    maxgen : int
        Generations at most (MAXGEN, 300).
    ggap : float
        Generation gap: offspring per generation / subpopulation size (GGAP, 0.9).
    xovr : float
        Crossover probability (XOVR, 1).
    mutr : float or None
        Mutation probability per variable (MUTR, default 1 / NVAR).
    insr : float
        Fraction of the offspring reinserted (INSR, 0.9).
    migr : float
        Fraction of a subpopulation that migrates (MIGR, 0.2).
    miggen : int
        Generations between migrations (MIGGEN, 20).
    maxtor : float
        Relative improvement of the best fitness over ``miggen`` generations
        below which the run stops (MAXTOR, 1e-4).
    seed : int
        Seed of the random generator.
    """

    nind: int = 300
    subpop: int = 20
    maxgen: int = 300
    ggap: float = 0.9
    xovr: float = 1.0
    mutr: float | None = None
    insr: float = 0.9
    migr: float = 0.2
    miggen: int = 20
    maxtor: float = 1e-4
    seed: int = 0

    def __post_init__(self):
        if self.subpop < 1 or self.nind < 2 * self.subpop:
            raise ParameterError(f"need at least 2 individuals per subpopulation: nind={self.nind}, "
                                 f"subpop={self.subpop}")
        if self.maxgen < 1 or self.miggen < 1:
            raise ParameterError("maxgen and miggen must be positive integers")
        for name in ("ggap", "xovr", "insr", "migr"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ParameterError(f"GA setting {name} must be in [0, 1], got {v!r}")
        if self.mutr is not None and not 0.0 <= self.mutr <= 1.0:
            raise ParameterError(f"GA setting mutr must be in [0, 1], got {self.mutr!r}")

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class GAResult:
    """Outcome of :func:`minimize`.

    Attributes
    ----------
    x : ndarray, shape (NVAR,)
        Best individual.
    fitness : float
    history : ndarray, shape (G,)
        Best fitness after each generation.
    generations : int
    evaluations : int
    stopped : str
        Why the run ended.
    """

    x: np.ndarray
    fitness: float
    history: np.ndarray
    generations: int
    evaluations: int
    stopped: str


def _ranking(f):
    """Linear-ranking fitness (pressure 2) of each row's individuals; best gets 2."""
    n = f.shape[1]
    order = np.argsort(-f, axis=1, kind="stable")  # worst first
    fit = np.empty_like(f)
    np.put_along_axis(fit, order, np.broadcast_to(2.0 * np.arange(n) / (n - 1), f.shape), axis=1)
    return fit


def _sus(weights, k, rng):
    """Stochastic universal sampling of ``k`` indices per row of ``weights``."""
    cum = np.cumsum(weights, axis=1)
    cum /= cum[:, -1:]
    ptr = (rng.random((weights.shape[0], 1)) + np.arange(k)) / k
    idx = np.array([np.searchsorted(c, p) for c, p in zip(cum, ptr)])
    return np.minimum(idx, weights.shape[1] - 1)


def minimize(fun, lower, upper, settings: GASettings = GASettings(), *, x0=None, callback=None) -> GAResult:
    """Minimise ``fun`` over the box ``[lower, upper]``.

    Parameters
    ----------
    fun : callable
        ``fun(X)`` with ``X`` of shape (P, NVAR) returns the fitness (P,)
        (lower is better); it is called once per generation with all offspring.
    lower, upper : array_like, shape (NVAR,)
    settings : GASettings
    x0 : array_like, shape (NVAR,), optional
        An individual placed in the first subpopulation (e.g. the
        unoptimised parameters).
    callback : callable, optional
        ``callback(generation, best_fitness)`` after every generation
        (progress display).

    Returns
    -------
    GAResult
    """
    lb, ub = np.asarray(lower, float), np.asarray(upper, float)
    nvar = lb.size
    s = settings
    rng = np.random.default_rng(s.seed)
    mutr = 1.0 / nvar if s.mutr is None else s.mutr
    n = s.nind // s.subpop
    n_off = max(2, int(np.floor(s.ggap * n + 0.5)))
    n_off += n_off % 2
    n_ins = min(n, max(1, int(np.floor(s.insr * n_off + 0.5))))
    n_mig = max(1, int(np.floor(s.migr * n + 0.5))) if s.subpop > 1 else 0
    span = ub - lb

    pop = lb + span * rng.random((s.subpop, n, nvar))
    if x0 is not None:
        pop[0, 0] = np.clip(np.asarray(x0, float), lb, ub)
    fit = np.asarray(fun(pop.reshape(-1, nvar)), float).reshape(s.subpop, n)
    evaluations = pop.shape[0] * n
    history = []
    stopped = f"maximum number of generations ({s.maxgen})"
    gen = 0
    for gen in range(1, s.maxgen + 1):
        parents = _sus(_ranking(fit), n_off, rng)
        sel = np.take_along_axis(pop, parents[..., None], axis=1)
        perm = rng.permuted(np.tile(np.arange(n_off), (s.subpop, 1)), axis=1)
        sel = np.take_along_axis(sel, perm[..., None], axis=1)
        p1, p2 = sel[:, 0::2], sel[:, 1::2]
        cross = rng.random((s.subpop, n_off // 2, 1)) < s.xovr
        a1 = rng.uniform(-0.25, 1.25, p1.shape)
        a2 = rng.uniform(-0.25, 1.25, p1.shape)
        c1 = np.where(cross, p1 + a1 * (p2 - p1), p1)
        c2 = np.where(cross, p2 + a2 * (p1 - p2), p2)
        kids = np.concatenate([c1, c2], axis=1)
        mutate = rng.random(kids.shape) < mutr
        delta = (rng.random(kids.shape + (16,)) < 1.0 / 16) @ (2.0 ** -np.arange(16))
        sign = np.where(rng.random(kids.shape) < 0.5, -1.0, 1.0)
        kids = np.clip(kids + mutate * sign * 0.1 * span * delta, lb, ub)
        kfit = np.asarray(fun(kids.reshape(-1, nvar)), float).reshape(s.subpop, n_off)
        evaluations += kids.shape[0] * n_off
        # Fitness-based reinsertion: best offspring replace the worst parents.
        best_kids = np.argsort(kfit, axis=1, kind="stable")[:, :n_ins]
        worst = np.argsort(-fit, axis=1, kind="stable")[:, :n_ins]
        rows = np.arange(s.subpop)[:, None]
        new = np.take_along_axis(kfit, best_kids, axis=1)
        replace = new < fit[rows, worst]
        pop[rows, worst] = np.where(replace[..., None], kids[rows, best_kids], pop[rows, worst])
        fit[rows, worst] = np.where(replace, new, fit[rows, worst])
        if n_mig and gen % s.miggen == 0:
            best = np.argsort(fit, axis=1, kind="stable")[:, :n_mig]
            pool, pool_fit = pop[rows, best].reshape(-1, nvar), fit[rows, best].reshape(-1)
            origin = np.repeat(np.arange(s.subpop), n_mig)
            for i in range(s.subpop):
                others = np.flatnonzero(origin != i)
                pick = rng.choice(others, size=n_mig, replace=False)
                w = np.argsort(-fit[i], kind="stable")[:n_mig]
                pop[i, w], fit[i, w] = pool[pick], pool_fit[pick]
        history.append(float(fit.min()))
        if callback is not None:
            callback(gen, history[-1])
        if gen > s.miggen:
            old = history[-1 - s.miggen]
            if old - history[-1] <= s.maxtor * max(abs(old), 1e-300):
                stopped = (f"best fitness improved by less than {s.maxtor:g} (relative) over "
                           f"{s.miggen} generations")
                break
    i, j = np.unravel_index(np.argmin(fit), fit.shape)
    return GAResult(x=pop[i, j].copy(), fitness=float(fit[i, j]), history=np.array(history),
                    generations=gen, evaluations=evaluations, stopped=stopped)
