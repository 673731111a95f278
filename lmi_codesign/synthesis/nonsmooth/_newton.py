"""Second-order (modified Newton) steps for the H-infinity phase.

Model of ``f = max_i f_i`` at ``theta`` for a bundle of peak functions with values ``f_i``,
gradients ``g_i`` and Hessians ``H_i`` (:meth:`TuningProblem.peak_hessian`):

.. math::  m(d) = \\max_i (c_i + g_i^T d) + \\tfrac12 d^T W d,\\qquad
           W = \\sum_i \\lambda_i H_i,

the SQP model of a minimax problem with the Lagrangian Hessian ``W`` (Han, "Variable metric
methods for minimizing a class of nondifferentiable functions", Math. Programming 20, 1981),
made positive definite by taking absolute eigenvalues (floored), as in modified Newton
methods, plus a Levenberg-Marquardt damping ``mu * max|eig(W)| * I`` (Moré, "The
Levenberg-Marquardt algorithm: implementation and theory", Lecture Notes in Math. 630, 1978)
adapted from the line search's outcome: divided by 4 after a full step, multiplied by 4 per
halving the step needed. Without the damping, the nearly flat directions of ``W`` (floored
eigenvalues) give steps hundreds of times too long near a nonsmooth minimizer, and each
iteration spends 15-25 objective evaluations halving them. The multipliers ``lambda`` are
those of the model itself: the QP is solved with the previous metric, ``W`` is formed from
its multipliers, and the QP is solved again, until no peak without a Hessian gets weight (at
most ``rounds`` times). The step is then accepted by an Armijo backtracking line search on
the exact objective.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ._qp import direction
from ..tolerances import MU_MAX, MU_MIN, NEWTON_ACTIVE_SHARE, NS_F_FLOOR

__all__ = ["newton_descent", "modified_inverse"]


#: Consecutive full steps after which the line search may extrapolate.
EXTRAPOLATE_AFTER = 5


def modified_inverse(W: np.ndarray, floor: float, mu: float = 0.0) -> np.ndarray | None:
    """Inverse of ``V (|Lambda| + mu max|Lambda| I) V^T``, eigenvalues floored at
    ``floor * max |eig|``."""
    if not np.all(np.isfinite(W)):
        return None
    ev, V = np.linalg.eigh(0.5 * (W + W.T))
    top = float(np.max(np.abs(ev))) if ev.size else 0.0
    if top == 0.0:
        return None
    ev = np.maximum(np.abs(ev), floor * top) + mu * top
    return (V / ev) @ V.T


def _backtrack(value, x, f, d, pred, lb, ub, opts, extrapolate: bool = False
               ) -> tuple[float, float, int]:
    """Armijo backtracking from ``t = 1``; with ``extrapolate`` (the previous steps were full
    steps), after a full step whose decrease matches the model (ratio above 0.9) the step is
    doubled while the objective keeps decreasing (at most ``opts.max_extrapolations``
    times): in the flat valleys of nearly singular Hessians
    (high-gain asymptotes, degenerate minima) the local model's step is much too short and
    the iteration otherwise converges linearly with a rate close to 1."""
    t = 1.0
    for k in range(opts.max_backtracks):
        ft = value(np.clip(x + t * d, lb, ub))
        if ft <= f + opts.armijo * t * pred:
            ev = k + 1
            if extrapolate and k == 0 and (f - ft) >= 0.9 * (-pred):
                for _ in range(opts.max_extrapolations):
                    t2 = 2.0 * t
                    f2 = value(np.clip(x + t2 * d, lb, ub))
                    ev += 1
                    if not f2 < ft:
                        break
                    t, ft = t2, f2
            return t, ft, ev
        t *= 0.5
    return 0.0, f, opts.max_backtracks


def newton_descent(value: Callable[[np.ndarray], float],
                   bundle_at: Callable[[np.ndarray], tuple[float, list, np.ndarray]],
                   hessian_of: Callable[[np.ndarray, tuple], np.ndarray],
                   x0: np.ndarray, lb: np.ndarray, ub: np.ndarray, H0: np.ndarray,
                   opts, run, max_iter: int, deadline: float | None, tol: float,
                   rounds: int = 3) -> None:
    """Run the modified-Newton bundle iteration, updating ``run`` (``nonsmooth._Run``)."""
    x = np.clip(np.asarray(x0, float), lb, ub)
    f, bundle, _ = bundle_at(x)
    run.evaluations += 1
    H = H0
    mu = MU_MIN
    full = 0
    while True:
        if run.out_of_budget(max_iter, deadline):
            break
        d, pred, lam = direction(x, f, bundle, H, lb, ub, opts.qp_eps)
        hess: dict[int, np.ndarray] = {}
        for _ in range(rounds):
            top = float(lam.max())
            act = [i for i, li in enumerate(lam) if li > NEWTON_ACTIVE_SHARE * top]
            new = [i for i in act if i not in hess]
            if not new:
                break
            for i in new:
                hess[i] = hessian_of(x, bundle[i])
            W = sum(lam[i] * hess[i] for i in act)
            Hn = modified_inverse(W, opts.hessian_floor, mu)
            if Hn is None:
                break
            d2, pred2, lam2 = direction(x, f, bundle, Hn, lb, ub, opts.qp_eps)
            if not (pred2 < 0 and np.all(np.isfinite(d2))):
                break
            H, d, pred, lam = Hn, d2, pred2, lam2
        if not (pred < -opts.stationarity_tol * max(NS_F_FLOOR, abs(f))) or not np.any(d):
            run.status = "stationary"
            break
        t, fnew, ev = _backtrack(value, x, f, d, pred, lb, ub, opts,
                                 extrapolate=full >= EXTRAPOLATE_AFTER)
        run.evaluations += ev
        if t == 0.0:
            if mu < MU_MAX and hess:
                mu = MU_MAX           # one retry with a (nearly) gradient step
                continue
            run.status = "no descent"
            break
        mu = float(np.clip(mu / 4.0 if t >= 1.0 else mu * 4.0 ** (ev - 1), MU_MIN, MU_MAX))
        full = full + 1 if t >= 1.0 else 0
        x = np.clip(x + t * d, lb, ub)
        f, bundle, _ = bundle_at(x)
        run.evaluations += 1
        if run.stalled(f, opts.window, tol):
            break
    run.x, run.f = x, f
