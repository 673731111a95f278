"""The generic BFGS bundle descent of the nonsmooth optimizer (a private module).

:func:`_descent` minimizes a max-type function given its value and gradient and its bundle of
active pieces (HIFOO's BFGS metric, the bundle QP of :mod:`._qp` and a weak Wolfe line search;
see :mod:`.optimizer`). It serves the stabilization phase (spectral abscissa), the smoothed
stabilization (:mod:`.smoothed`) and the BFGS H-infinity phase.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ._qp import direction as _direction
from ..tolerances import (BFGS_CURVATURE_TOL, BRACKET_RTOL, BUNDLE_WEIGHT_FLOOR, NS_F_FLOOR)

__all__ = ["_Run", "_descent", "_line_search", "_initial_metric", "box_centre"]


def _initial_metric(x: np.ndarray, g: np.ndarray | None, rel: float = 0.1) -> np.ndarray:
    """``H_0 = h I`` with the first step ``h ||g||`` at most ``rel * max(1, ||x||)``: a first
    quasi-Newton step of the size of the parameters, not of the gradient (a gradient step on
    the raw scale can throw the gains to a far, high-gain region). BFGS rescales ``H`` at its
    first update (Nocedal & Wright, eq. 6.20)."""
    gn = float(np.linalg.norm(g)) if g is not None else 0.0
    h = 1.0 if gn == 0 else min(1.0, rel * max(1.0, float(np.linalg.norm(x))) / gn)
    return h * np.eye(x.size)


def _aggregate_change(old, lam, new, gtop_new) -> np.ndarray:
    """``y = sum_i lambda_i (g_i(x+) - g_i(x))``: the change of the aggregate subgradient, each
    old bundle element matched to the new one of the same kind nearest to it (same channel,
    nearest frequency or eigenvalue); unmatched elements use the new top gradient."""
    y = np.zeros_like(gtop_new)
    for li, (_, g_old, key) in zip(lam, old):
        if li <= BUNDLE_WEIGHT_FLOOR:
            continue
        best, dist = None, np.inf
        for _, g_new, key_new in new:
            if key_new[0] != key[0]:
                continue
            dd = _key_distance(key, key_new)
            if dd < dist:
                best, dist = g_new, dd
        y += li * ((gtop_new if best is None else best) - g_old)
    return y


def _key_distance(a, b) -> float:
    """Distance between two bundle keys ``(kind, channel, location, index)``."""
    if a[1] != b[1]:
        return np.inf
    wa, wb = a[2], b[2]
    if isinstance(wa, complex) or isinstance(wb, complex):
        return abs(complex(wa) - complex(wb)) / (1.0 + abs(complex(wa))) + abs(a[3] - b[3])
    if not (np.isfinite(wa) and np.isfinite(wb)):
        return 0.0 if wa == wb else np.inf
    return abs(np.log1p(wa) - np.log1p(wb)) + 10.0 * abs(a[3] - b[3])


def _bfgs(H, s, y, first: bool):
    sy = float(s @ y)
    if not (sy > BFGS_CURVATURE_TOL * np.linalg.norm(s) * np.linalg.norm(y)):
        return H, False
    if first:
        H = (sy / float(y @ y)) * np.eye(len(s))
    rho = 1.0 / sy
    V = np.eye(len(s)) - rho * np.outer(s, y)
    H = V @ H @ V.T + rho * np.outer(s, s)
    return 0.5 * (H + H.T), True


# ====================================================================== generic descent
@dataclass
class _Run:
    x: np.ndarray
    f: float
    iterations: int = 0
    evaluations: int = 0
    status: str = ""
    history: list = field(default_factory=list)

    max_evals: int | None = None

    def stalled(self, f: float, window: int, tol: float, floor: float = NS_F_FLOOR) -> bool:
        """Count one iteration ending at ``f``; True (status "tolerance") when the last
        ``window`` iterations lowered the objective by at most ``tol * max(floor, |f|)``."""
        self.iterations += 1
        self.history.append(f)
        if len(self.history) > window and (self.history[-window - 1] - f) <= tol * max(
                floor, abs(f)):
            self.status = "tolerance"
            return True
        return False

    def out_of_budget(self, max_iter: int, deadline: float | None) -> bool:
        """True (with the status set) once the iteration or evaluation budget or the safety
        deadline is reached."""
        if self.iterations >= max_iter:
            self.status = "iteration cap"
        elif self.max_evals is not None and self.evaluations >= self.max_evals:
            self.status = "evaluation cap"
        elif deadline is not None and time.monotonic() > deadline:
            self.status = "time limit"
        else:
            return False
        return True


def _descent(value_grad: Callable[[np.ndarray], tuple[float, np.ndarray | None]],
             bundle_at: Callable[[np.ndarray], tuple[float, list, np.ndarray]],
             x0: np.ndarray, lb: np.ndarray, ub: np.ndarray, opts: Any,
             max_iter: int, deadline: float | None, stop_below: float | None = None,
             tol: float | None = None, label: str = "", floor: float = NS_F_FLOOR,
             run: _Run | None = None) -> _Run:
    """Minimize a max-type function from ``x0`` with BFGS, the bundle QP and the weak Wolfe
    line search (see the module docstring). ``floor``: the absolute floor of the stopping
    tests (``tol * max(floor, |f|)``); ``run``: continue the counts of that run; ``opts``: a
    :class:`.optimizer.NonsmoothOptions`."""
    x = np.clip(np.asarray(x0, float), lb, ub)
    f, bundle, g = bundle_at(x)
    if run is None:
        run = _Run(x, f, evaluations=1, history=[f],
                   max_evals=opts.max_evals if label == "hinf" else None)
    else:
        run.evaluations += 1
    p = x.size
    H, fresh, first = _initial_metric(x, g), True, True
    tol = opts.tol if tol is None else tol
    if p == 0:
        run.status = "stationary"
        return run
    while True:
        if stop_below is not None and f <= stop_below:
            run.status = "target reached"
            break
        if run.out_of_budget(max_iter, deadline):
            break
        d, pred, lam = _direction(x, f, bundle, H, lb, ub, opts.qp_eps)
        if not (pred < -opts.stationarity_tol * max(floor, abs(f))) or not np.any(d):
            if not fresh:
                H, fresh, first = _initial_metric(x, g), True, True
                continue
            run.status = "stationary"
            break
        t, fnew, ev = _line_search(value_grad, x, f, d, pred, lb, ub, opts)
        run.evaluations += ev
        if t == 0.0:
            if not fresh:          # reset the metric once before giving up
                H, fresh, first = _initial_metric(x, g), True, True
                continue
            run.status = "no descent"
            break
        xnew = np.clip(x + t * d, lb, ub)
        fnew, bnew, gnew = bundle_at(xnew)
        run.evaluations += 1
        H, updated = _bfgs(H, xnew - x, _aggregate_change(bundle, lam, bnew, gnew), first)
        if updated:
            fresh = first = False
        x, f, bundle, g = xnew, fnew, bnew, gnew
        if run.stalled(f, opts.window, tol, floor):
            break
    run.x, run.f = x, f
    return run


def _line_search(value_grad, x, f, d, pred, lb, ub, opts, c2: float = 0.5
                 ) -> tuple[float, float, int]:
    """Weak Wolfe line search by bracketing (Lewis & Overton 2013, as in HIFOO).

    Accept ``t`` with ``f(x + t d) <= f + c1 t pred`` (sufficient decrease against the model's
    predicted change ``pred < 0``) and ``g(x + t d)^T d >= c2 pred`` (the slope has risen enough);
    double ``t`` while only the first holds, bisect while it fails. ``t`` stays where
    ``x + t d`` is inside the box. Returns ``(t, f(x + t d), evaluations)``; ``t = 0`` if no
    sufficient decrease was found.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        tmax_hi = np.where(d > 0, (ub - x) / d, np.inf)
        tmax_lo = np.where(d < 0, (lb - x) / d, np.inf)
    tmax = max(1.0, float(min(np.min(tmax_hi), np.min(tmax_lo))))
    lo, hi, t = 0.0, np.inf, 1.0
    best_t, best_f = 0.0, f
    ev = 0
    for _ in range(opts.max_backtracks + opts.max_extrapolations):
        ft, gt = value_grad(np.clip(x + t * d, lb, ub))
        ev += 1
        if not ft <= f + opts.armijo * t * pred:
            hi = t
        else:
            if ft < best_f or best_t == 0.0:
                best_t, best_f = t, ft
            if gt is None or float(gt @ d) >= c2 * pred or t >= tmax:
                return t, ft, ev
            lo = t
        if hi < np.inf:
            t = 0.5 * (lo + hi)
        else:
            t = min(2.0 * t, tmax)
        if hi < np.inf and hi - lo <= BRACKET_RTOL * max(1.0, hi):
            break
    return best_t, best_f, ev


def box_centre(structure) -> np.ndarray:
    """The point the restarts scale from: the initial values, with every parameter bounded on
    both sides at the middle of its bounds (``structure``: a ``ControllerStructure``)."""
    s = structure
    boxed = np.isfinite(s.lower) & np.isfinite(s.upper)
    center = s.initial()
    center[boxed] = 0.5 * (s.lower[boxed] + s.upper[boxed])
    return center
