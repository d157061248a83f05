"""Exact bounded least squares for many small problems at once (Zhu et al., eqs. 13–14).

At every sample the force solve is ``min ½‖A x − b‖² + ½ε‖x − x_ref‖²``
subject to ``lo <= x <= hi``, with ``A`` of shape (3, 4). The problems are
tiny but there are millions of them (every sample of every GA candidate), so
a general-purpose solver per sample is far too slow. Here they are solved
exactly by enumerating active sets, vectorised over all problems:

the optimum of a convex quadratic over a box has each variable at its lower
bound, at its upper bound or free, and the free variables solve the reduced
normal equations. Enumerating the 3^k patterns of the k unpinned variables,
keeping the feasible points and taking the one of least objective therefore
finds the global optimum (a pattern whose reduced matrix is singular can be
skipped: moving along its null space to the next bound gives an equally good
point with one more variable fixed, which another pattern covers). Variables
with ``lo == hi`` (a skate off the ice) are pinned and not enumerated, so a
single-stance sample costs 9 patterns and a double-stance one 81.

The ``H = AᵀA + εI`` inverses of every free set are computed once per
sample in :class:`BoxLSQ`; only ``b``, ``x_ref`` and the bounds change
between candidates.
"""

from __future__ import annotations

import itertools

import numpy as np

__all__ = ["BoxLSQ", "box_lsq"]

_SINGULAR = 1e-10  # reduced matrices with rcond below this are skipped


class BoxLSQ:
    """Prepared bounded least-squares problems sharing their matrices.

    Parameters
    ----------
    A : array_like, shape (N, m, n)
        One matrix per sample (n <= 6; n = 4 for the skate forces).
    reg : float, default 0
        ε of the optional pull toward ``x_ref``; with ε > 0 the optimum is
        unique even where ``A`` has fewer rows than columns.
    """

    def __init__(self, A, reg: float = 0.0) -> None:
        A = np.asarray(A, float)
        if A.ndim != 3:
            raise ValueError(f"A must have shape (N, m, n), got {A.shape}")
        if not (np.isfinite(reg) and reg >= 0):
            raise ValueError(f"reg must be a non-negative number, got {reg!r}")
        self.A = A
        self.reg = float(reg)
        n = A.shape[2]
        if n > 6:
            raise ValueError(f"at most 6 variables per problem (3^n patterns), got {n}")
        self.n = n
        self.H = np.einsum("kmi,kmj->kij", A, A) + self.reg * np.eye(n)
        # Struct-of-arrays (n, n, N): elementwise products over samples vectorise far
        # better than batched tiny matrix products.
        self._Hs = np.ascontiguousarray(np.moveaxis(self.H, 0, -1))
        # Inverse of H restricted to each free set, embedded in n x n (zeros elsewhere),
        # indexed by the free set's bit mask: (2^n, n, n, N).
        self._inv: dict[tuple[int, ...], tuple[np.ndarray, np.ndarray]] = {}
        self._inv_all = np.zeros((1 << n, n, n, A.shape[0]))
        self._good = np.ones((1 << n, A.shape[0]), bool)
        for r in range(1, n + 1):
            for free in itertools.combinations(range(n), r):
                sub = self.H[:, free][:, :, free]
                ok = np.linalg.cond(sub) * _SINGULAR < 1.0
                safe = np.where(ok[:, None, None], sub, np.eye(r))
                inv = np.moveaxis(np.linalg.inv(safe), 0, -1)
                self._inv[free] = (inv, ok)
                mask = sum(1 << i for i in free)
                self._inv_all[np.ix_([mask], free, free)] = inv[None]
                self._good[mask] = ok

    def solve(self, b, lo, hi, x_ref=None, *, max_iter: int = 12) -> np.ndarray:
        """Solve all problems.

        Parameters
        ----------
        b : array_like, shape (..., N, m)
        lo, hi : array_like, shape (..., N, n)
            Bounds, ``lo <= hi``; a variable with ``lo == hi`` is pinned.
        x_ref : array_like, shape (..., N, n), optional
            Target of the ε pull (default 0).
        max_iter : int
            Active-set updates before the remaining problems go to the
            exhaustive enumeration.

        Returns
        -------
        ndarray, shape (..., N, n)

        Notes
        -----
        Each problem starts from its unconstrained optimum; the active set is
        then updated with the primal-dual rule of Hintermüller, Ito & Kunisch
        (2003): a variable is held at a bound where the bound is violated or
        its gradient pushes against it. A problem is finished when its point
        satisfies the KKT conditions (feasible, and the gradient pointing out
        of the box at every active bound), which certify the optimum of a
        convex problem. Problems not certified after ``max_iter`` updates (or
        once the rule cycles) are solved by enumerating every active set.
        """
        b, lo, hi = np.asarray(b, float), np.asarray(lo, float), np.asarray(hi, float)
        batch = np.broadcast_shapes(b.shape[:-1], lo.shape[:-1], hi.shape[:-1])
        N, n = self.A.shape[0], self.n
        if batch[-1] != N:
            raise ValueError(f"b and the bounds must have N = {N} samples on axis -2, got {batch}")
        lo = np.broadcast_to(lo, batch + (n,))
        hi = np.broadcast_to(hi, batch + (n,))
        if np.any(lo > hi):
            raise ValueError("lower bounds exceed upper bounds")
        # A^T b once per distinct b (b is usually shared by all candidates).
        g = np.broadcast_to(np.einsum("kmi,...km->...ki", self.A, b), batch + (n,))
        if x_ref is not None and self.reg > 0:
            g = g + self.reg * np.broadcast_to(np.asarray(x_ref, float), batch + (n,))
        B = int(np.prod(batch[:-1], dtype=int))
        g3, lo3, hi3 = (a.reshape(B, N, n) for a in (g, lo, hi))
        pinned = lo3 == hi3
        if B > 1 and np.array_equal(pinned, np.broadcast_to(pinned[:1], pinned.shape)):
            x = self._solve_shared_pattern(g3, lo3, hi3, pinned[0], max_iter)
        else:
            x = self._solve_rows(g3.reshape(-1, n), lo3.reshape(-1, n), hi3.reshape(-1, n),
                                 np.tile(np.arange(N), B), max_iter)
        return x.reshape(batch + (n,))

    def _solve_shared_pattern(self, g, lo, hi, pinned, max_iter):
        """All candidates pin the same variables at each sample (a skate off the ice).

        Samples are grouped by their pinned set; within a group the matrices
        are per sample and broadcast over the candidates, so nothing is gathered.
        """
        B, N, n = g.shape
        x = lo.copy()
        codes = pinned.astype(np.intp) @ (1 << np.arange(n))
        for code in np.unique(codes):
            idx = np.flatnonzero(codes == code)
            V = [i for i in range(n) if not (code >> i) & 1]
            if not V:
                continue
            if len(V) > 2:
                rows = self._solve_rows(g[:, idx].reshape(-1, n), lo[:, idx].reshape(-1, n),
                                        hi[:, idx].reshape(-1, n), np.tile(idx, B), max_iter)
                x[:, idx] = rows.reshape(B, idx.size, n)
                continue
            H = self.H[idx]
            pin = [j for j in range(n) if j not in V]
            gV = [g[:, idx, i] - sum(H[:, i, j] * lo[:, idx, j] for j in pin) for i in V]
            if len(V) == 1:
                i = V[0]
                x[:, idx, i] = _box1(gV[0], H[:, i, i], lo[:, idx, i], hi[:, idx, i])
            else:
                a, b = V
                x[:, idx, a], x[:, idx, b] = _box2(gV[0], gV[1], H[:, a, a], H[:, a, b], H[:, b, b],
                                                   lo[:, idx, a], hi[:, idx, a], lo[:, idx, b], hi[:, idx, b])
        return x

    def _solve_rows(self, g, lo, hi, sample, max_iter):
        """General case: problems as rows (R, n) with their sample index (R,)."""
        n = self.n
        g, lo, hi = (np.ascontiguousarray(a.T) for a in (g, lo, hi))
        x = lo.copy()
        pinned = lo == hi
        codes = (1 << np.arange(n)) @ pinned
        for code in np.unique(codes):
            rows = np.flatnonzero(codes == code)
            V = [i for i in range(n) if not (code >> i) & 1]
            si = sample[rows]
            pin = [j for j in range(n) if j not in V]
            gV = [g[i, rows] - sum(self._Hs[i, j, si] * lo[j, rows] for j in pin) for i in V]
            if len(V) == 1:
                i = V[0]
                x[i, rows] = _box1(gV[0], self._Hs[i, i, si], lo[i, rows], hi[i, rows])
            elif len(V) == 2:
                a, b = V
                x[a, rows], x[b, rows] = _box2(gV[0], gV[1], self._Hs[a, a, si], self._Hs[a, b, si],
                                               self._Hs[b, b, si], lo[a, rows], hi[a, rows], lo[b, rows],
                                               hi[b, rows])
            elif len(V) > 2:
                x[:, rows] = self._solve_active_set(rows, g, lo, hi, sample, max_iter)
        return x.T

    def _solve_active_set(self, rows, g, lo, hi, sample, max_iter):
        """Three or more open variables: primal-dual active-set updates, then enumeration."""
        n = self.n
        g, lo, hi, sample = g[:, rows], lo[:, rows], hi[:, rows], sample[rows]
        x = lo.copy()
        bits = (1 << np.arange(n))[:, None]
        pinned = lo == hi
        at_lo, at_hi = pinned.copy(), np.zeros_like(pinned)
        todo = np.arange(g.shape[1])
        tol = 1e-9 * (1.0 + np.max(np.abs(g), axis=0) + np.max(np.abs(lo) + np.abs(hi), axis=0))
        stalled = 0
        for _ in range(max_iter):
            if todo.size == 0 or stalled >= 2:
                break
            si = sample[todo]
            gt, lt, ht, tt = g[:, todo], lo[:, todo], hi[:, todo], tol[todo]
            H = self._Hs[:, :, si]
            a_lo, a_hi = at_lo[:, todo], at_hi[:, todo]
            free = ~(a_lo | a_hi)
            xf = np.where(a_lo, lt, np.where(a_hi, ht, 0.0))
            mask = np.sum(free * bits, axis=0)
            if np.all(mask == mask[0]):  # e.g. the first pass, with every open variable free
                inv = self._inv_all[mask[0]][:, :, si]
            else:
                inv = np.moveaxis(self._inv_all[mask, :, :, si], 0, -1)
            resid = gt - np.einsum("ijk,jk->ik", H, xf)
            xt = xf + np.einsum("ijk,jk->ik", inv, resid)
            grad = np.einsum("ijk,jk->ik", H, xt) - gt
            gtol = tt * (1.0 + np.abs(grad))
            ok = self._good[mask, si] & np.all(
                ~free | ((xt >= lt - tt) & (xt <= ht + tt)), axis=0)
            ok &= np.all(~a_lo | pinned[:, todo] | (grad >= -gtol), axis=0)
            ok &= np.all(~a_hi | (grad <= gtol), axis=0)
            done = todo[ok]
            stalled = 0 if done.size else stalled + 1
            x[:, done] = xt[:, ok]
            # Primal-dual update of the active sets (c = 1).
            trial = xt - grad
            at_lo[:, todo] = pinned[:, todo] | (trial <= lt)
            at_hi[:, todo] = ~at_lo[:, todo] & (trial >= ht)
            todo = todo[~ok]
        if todo.size:
            x[:, todo] = self._enumerate(todo, g, lo, hi, sample)
        return np.clip(x, lo, hi)

    def _enumerate(self, rows, g, lo, hi, sample):
        """Exhaustive active-set enumeration for the rows the update rule did not finish.

        Every pattern (each open variable at its lower bound, its upper bound
        or free) is tried on all remaining rows at once; a row is done at the
        first pattern whose point satisfies the KKT conditions. A row none
        certifies (rounding) gets its feasible pattern point of least objective.
        """
        n = self.n
        x = lo[:, rows].copy()
        todo = np.arange(rows.size)
        si_all = sample[rows]
        pinned = lo[:, rows] == hi[:, rows]
        best_f = np.full(rows.size, np.inf)
        best_x = x.copy()
        bits = (1 << np.arange(n))[:, None]
        # 0: at lo, 1: at hi, 2: free. With m equations the optimum usually has about m
        # free variables, so those patterns are tried first.
        m = self.A.shape[1]
        states = sorted(itertools.product((0, 1, 2), repeat=n), key=lambda s: abs(s.count(2) - m))
        for state in states:
            if todo.size == 0:
                break
            st = np.array(state)[:, None]
            valid = np.all(~pinned[:, todo] | (st == 0), axis=0)
            idx = todo[valid]
            if idx.size == 0:
                continue
            si = si_all[idx]
            gt, lt, ht = g[:, rows[idx]], lo[:, rows[idx]], hi[:, rows[idx]]
            H = self._Hs[:, :, si]
            free = np.broadcast_to(st == 2, lt.shape)
            a_hi = np.broadcast_to(st == 1, lt.shape)
            xf = np.where(free, 0.0, np.where(a_hi, ht, lt))
            mask = int(np.sum((np.array(state) == 2) * bits[:, 0]))
            inv = self._inv_all[mask][:, :, si]
            xt = xf + np.einsum("ijk,jk->ik", inv, gt - np.einsum("ijk,jk->ik", H, xf))
            grad = np.einsum("ijk,jk->ik", H, xt) - gt
            tt = 1e-9 * (1.0 + np.max(np.abs(gt), axis=0) + np.max(np.abs(lt) + np.abs(ht), axis=0))
            feas = self._good[mask, si] & np.all(~free | ((xt >= lt - tt) & (xt <= ht + tt)), axis=0)
            gtol = tt * (1.0 + np.abs(grad))
            kkt = feas & np.all(free | pinned[:, idx] | np.where(a_hi, grad <= gtol, grad >= -gtol), axis=0)
            f = 0.5 * np.einsum("ik,ijk,jk->k", xt, H, xt) - np.einsum("ik,ik->k", gt, xt)
            better = feas & (f < best_f[idx])
            best_f[idx[better]] = f[better]
            best_x[:, idx[better]] = xt[:, better]
            x[:, idx[kkt]] = xt[:, kkt]
            todo = np.setdiff1d(todo, idx[kkt], assume_unique=True)
        x[:, todo] = best_x[:, todo]
        return x


def _objective(H, g, x):
    return 0.5 * np.einsum("ki,kij,kj->k", x, H, x) - np.einsum("ki,ki->k", g, x)


def _box1(u, p, lo, hi):
    """``min ½ p x² − u x`` on [lo, hi] (p >= 0)."""
    return np.clip(np.where(p > 0, u / np.where(p > 0, p, 1.0), lo), lo, hi)


def _box2(u, w, p, q, r, la, ha, lb, hb):
    """``min ½ [a b] [[p q] [q r]] [a b]ᵀ − u a − w b`` on a box, exactly.

    The unconstrained optimum if it lies inside, otherwise the best of the
    four edge optima (each a clipped one-dimensional minimum), which for a
    convex quadratic contains the optimum on the boundary.
    """
    def f(xa, xb):
        return 0.5 * (p * xa * xa + 2 * q * xa * xb + r * xb * xb) - u * xa - w * xb

    det = p * r - q * q
    ok = det > _SINGULAR * (p * r + 1e-300)
    sdet = np.where(ok, det, 1.0)
    xa, xb = (r * u - q * w) / sdet, (p * w - q * u) / sdet
    inside = ok & (xa >= la) & (xa <= ha) & (xb >= lb) & (xb <= hb)
    best_a, best_b = np.where(inside, xa, la), np.where(inside, xb, lb)
    best_f = f(best_a, best_b)
    sp, sr = np.where(p > 0, p, 1.0), np.where(r > 0, r, 1.0)
    for fixed_a, val in ((True, la), (True, ha), (False, lb), (False, hb)):
        if fixed_a:
            ea, eb = val, np.clip(np.where(r > 0, (w - q * val) / sr, lb), lb, hb)
        else:
            ea, eb = np.clip(np.where(p > 0, (u - q * val) / sp, la), la, ha), val
        fe = f(ea, eb)
        better = ~inside & (fe < best_f)
        best_a, best_b = np.where(better, ea, best_a), np.where(better, eb, best_b)
        best_f = np.where(better, fe, best_f)
    return best_a, best_b


def box_lsq(A, b, lo, hi, reg: float = 0.0, x_ref=None) -> np.ndarray:
    """One-shot :class:`BoxLSQ` ``(A, reg).solve(b, lo, hi, x_ref)``; see there for shapes."""
    return BoxLSQ(A, reg).solve(b, lo, hi, x_ref)
