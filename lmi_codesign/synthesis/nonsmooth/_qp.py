r"""The small quadratic programs of the nonsmooth optimizer, solved with OSQP.

For a bundle of peaks ``(f_i, g_i)`` at ``theta`` (``c_i = f_i - f <= 0``, gradients the columns
of ``G``) and a metric ``B = H^{-1}``, the step solves

.. math::  \min_{d, t}\; t + \tfrac12 d^T B d \quad \text{s.t.}\quad c_i + g_i^T d \le t,
           \quad lo \le d \le hi.

Without active bounds its dual is the simplex QP
``min_lambda 1/2 lambda^T G^T H G lambda - c^T lambda`` with ``d = -H G lambda`` (the min-``H``-norm
element of the convex hull of the gradients shifted by their gaps; Kiwiel, "Methods of descent
for nondifferentiable optimization", 1985). The simplex QP (a handful of bundle
elements) is solved exactly by a primal active-set method (:func:`simplex_qp`: Nocedal &
Wright, *Numerical Optimization*, 2nd ed., Algorithm 16.3), OSQP (Stellato et al., Math.
Prog. Comp. 12, 2020) being the fallback and the solver of the box-constrained primal form;
OSQP's "solved inaccurate" status is accepted because a step is only ever used after the line
search on the exact objective.
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.sparse as sp
from ...tolerances import TINY
from ..tolerances import (BOX_SLACK, CLARABEL_TOL_MIN, QP_EIG_FLOOR, QP_INFEASIBILITY_TOL,
                         SIMPLEX_REG, SIMPLEX_TOL)

__all__ = ["solve_qp", "simplex_qp", "direction", "bounded_step"]

log = logging.getLogger(__name__)


def solve_qp(P, q, A, lo, hi, eps, duals=False):
    """``min 1/2 x^T P x + q^T x`` s.t. ``lo <= A x <= hi``; None when it cannot be solved.

    OSQP first; when it stops without a solution (ADMM converges slowly on these nearly linear
    programs when every box bound is active), the interior-point solver Clarabel, called
    directly, solves the same problem. Duals follow OSQP's sign convention (positive for an
    active upper bound).
    """
    lam, V = np.linalg.eigh(0.5 * (P + P.T))     # rounding can make G^T H G indefinite
    lam = np.maximum(lam, QP_EIG_FLOOR * max(float(lam.max()), TINY))
    P = (V * lam) @ V.T
    sol = _osqp(P, q, A, lo, hi, eps)
    if sol is None:
        sol = _clarabel(P, q, A, lo, hi, eps)
    if sol is None:
        return None
    return sol if duals else sol[0]


def _osqp(P, q, A, lo, hi, eps):
    import osqp

    try:
        m = osqp.OSQP()
        m.setup(P=sp.csc_matrix(np.triu(P)), q=q, A=sp.csc_matrix(A), l=lo, u=hi,
                verbose=False, eps_abs=eps, eps_rel=eps, polishing=True, max_iter=4000,
                eps_prim_inf=QP_INFEASIBILITY_TOL, eps_dual_inf=QP_INFEASIBILITY_TOL)
        res = m.solve(raise_error=False)
    except (ValueError, RuntimeError, osqp.OSQPException) as exc:   # setup/factorization
        log.debug("OSQP failed (%s)", exc)
        return None
    if res.info.status not in ("solved", "solved inaccurate") or res.x is None \
            or not np.all(np.isfinite(res.x)):
        log.debug("OSQP status %r", res.info.status)
        return None
    return res.x, res.y


def _clarabel(P, q, A, lo, hi, eps):
    import clarabel

    up = np.isfinite(hi)
    dn = np.isfinite(lo)
    Aineq = np.vstack([A[up], -A[dn]])
    b = np.concatenate([hi[up], -lo[dn]])
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = max(eps, CLARABEL_TOL_MIN)
    st.max_threads = 1
    try:
        solver = clarabel.DefaultSolver(sp.csc_matrix(np.triu(P)), np.asarray(q, float),
                                        sp.csc_matrix(Aineq), b,
                                        [clarabel.NonnegativeConeT(int(b.size))], st)
        res = solver.solve()
    except Exception as exc:  # noqa: BLE001 - clarabel raises plain Exceptions on bad data
        log.debug("Clarabel failed (%s)", exc)
        return None
    if str(res.status) not in ("Solved", "AlmostSolved"):
        log.debug("Clarabel status %s", res.status)
        return None
    x = np.asarray(res.x, float)
    z = np.asarray(res.z, float)
    y = np.zeros(A.shape[0])
    nu = int(up.sum())
    y[np.nonzero(up)[0]] += z[:nu]
    y[np.nonzero(dn)[0]] -= z[nu:]
    return x, y


def simplex_qp(Q: np.ndarray, q: np.ndarray, max_iter: int | None = None
               ) -> np.ndarray | None:
    """``argmin 1/2 l^T Q l + q^T l`` over the unit simplex (``l >= 0``, ``sum l = 1``).

    Primal active-set method from the best vertex: the equality-constrained subproblem on the
    free set (a small KKT solve), a step to the first blocking bound when its solution leaves
    the simplex, otherwise the free set grows by the index with the most negative multiplier.
    ``Q`` is regularized by ``SIMPLEX_REG * max(diag Q)`` (the gradients may be dependent). Returns
    None when the iteration cap (``4 m + 10``) is reached or a KKT system is singular, so that
    the caller falls back to a general solver.
    """
    m = q.size
    if m == 1:
        return np.ones(1)
    Q = 0.5 * (Q + Q.T)
    scale = max(float(np.max(np.abs(np.diag(Q)))), TINY)
    Q = Q + SIMPLEX_REG * scale * np.eye(m)
    lam = np.zeros(m)
    k = int(np.argmin(0.5 * np.diag(Q) + q))
    lam[k] = 1.0
    free = [k]
    tol = SIMPLEX_TOL * max(scale, float(np.max(np.abs(q))), TINY)
    for _ in range(max_iter or 4 * m + 10):
        F = np.array(free)
        nf = F.size
        K = np.zeros((nf + 1, nf + 1))
        K[:nf, :nf] = Q[np.ix_(F, F)]
        K[:nf, nf] = K[nf, :nf] = 1.0
        rhs = np.concatenate([-q[F], [1.0]])
        try:
            sol = np.linalg.solve(K, rhs)
        except np.linalg.LinAlgError:
            return None
        target = sol[:nf]
        if np.all(target >= 0):
            lam = np.zeros(m)
            lam[F] = target
            mult = Q @ lam + q + sol[nf]          # multipliers of the bounds l_j >= 0
            mult[F] = 0.0
            j = int(np.argmin(mult))
            if mult[j] >= -tol:
                return lam
            free.append(j)
            continue
        # step from the current point toward the target until a free weight reaches 0
        cur = lam[F]
        dirn = target - cur
        with np.errstate(divide="ignore", invalid="ignore"):
            ratios = np.where(dirn < 0, -cur / dirn, np.inf)
        i = int(np.argmin(ratios))
        a = float(np.clip(ratios[i], 0.0, 1.0))
        lam = np.zeros(m)
        lam[F] = np.maximum(cur + a * dirn, 0.0)
        lam[F[i]] = 0.0
        free.pop(i)
        if not free:
            return None
        lam /= lam.sum()
    return None


def direction(x, f, bundle, H, lb, ub, eps) -> tuple[np.ndarray, float, np.ndarray]:
    """Step ``d``, predicted model change ``max_i(c_i + g_i^T d)`` (<= 0) and the convex
    weights ``lambda`` of the bundle elements (the QP multipliers), for the inverse metric
    ``H`` and the box ``lb <= x + d <= ub``."""
    G = np.array([it[1] for it in bundle]).T          # p x m
    c = np.array([it[0] - f for it in bundle])         # <= 0
    m = G.shape[1]
    lam = np.zeros(m)
    if m == 1:
        lam[0] = 1.0
    else:
        Q = G.T @ H @ G
        Q = 0.5 * (Q + Q.T)
        s = max(1.0, float(np.max(np.abs(np.diag(Q)))))
        sol = simplex_qp(Q / s, -c / s)
        if sol is None:
            sol = solve_qp(Q / s, -c / s, np.vstack([np.ones((1, m)), np.eye(m)]),
                           np.concatenate([[1.0], np.zeros(m)]),
                           np.concatenate([[1.0], np.ones(m)]), eps)
        if sol is None:
            lam[int(np.argmax(c))] = 1.0
        else:
            lam = np.clip(sol, 0, None)
            lam /= lam.sum()
    d = -H @ (G @ lam)
    lo, hi = lb - x, ub - x
    if np.any(d < lo - BOX_SLACK) or np.any(d > hi + BOX_SLACK):
        try:
            B = np.linalg.inv(H)
        except np.linalg.LinAlgError:
            B = np.eye(len(x))
        sol = bounded_step(G, c, B, lo, hi, eps)
        d, lam = (np.clip(d, lo, hi), lam) if sol is None else sol
    pred = float(np.max(c + G.T @ d))
    return d, pred, lam


def bounded_step(G, c, B, lo, hi, eps) -> tuple[np.ndarray, np.ndarray] | None:
    """The primal QP with the metric ``B`` and the box ``lo <= d <= hi``: ``(d, lambda)``.

    Solved in scaled variables ``d = D e`` (``D`` the box half-widths where finite) with the
    gradients normalized by the largest one, so that OSQP sees an O(1) problem; its
    infeasibility tests are tightened since this QP is always feasible and bounded.
    """
    p, m = G.shape
    B = 0.5 * (B + B.T)
    width = np.maximum(np.abs(lo), np.abs(hi))
    fin = np.isfinite(width) & (width > 0)
    Dd = np.where(fin, width, 1.0)
    gs = max(TINY, float(np.max(np.linalg.norm(G, axis=0))))
    Ge = (G * Dd[:, None]) / gs
    ce = c / gs
    Be = (Dd[:, None] * B * Dd[None, :]) / gs
    P = np.zeros((p + 1, p + 1))
    P[:p, :p] = Be
    q = np.zeros(p + 1)
    q[p] = 1.0
    A = np.vstack([np.hstack([Ge.T, -np.ones((m, 1))]), np.hstack([np.eye(p), np.zeros((p, 1))])])
    lo_all = np.concatenate([np.full(m, -np.inf), lo / Dd])
    hi_all = np.concatenate([-ce, hi / Dd])
    sol = solve_qp(P, q, A, lo_all, hi_all, eps, duals=True)
    if sol is None:
        return None
    x, y = sol
    w = np.clip(y[:m], 0, None)
    lam = w / w.sum() if w.sum() > 0 else np.eye(m)[int(np.argmax(c))]
    return np.clip(x[:p] * Dd, lo, hi), lam
