"""Stabilization by the smoothed spectral abscissa in a box: the fallback of the optimizer's
stabilization phase.

The spectral abscissa ``alpha(A)`` is nonsmooth and non-Lipschitz, and its descent stalls at
local minima: on COMPleib NN10 (three inputs and outputs, six unstable poles, unstable
transmission zeros ``0.596 +- 0.254j``) every start drives the gain to ``||K|| ~ 1e5`` or more,
where the closed-loop poles approach those zeros, and stops at ``alpha = 0.3 .. 0.8``.

The smoothed spectral abscissa (Vanbiervliet, Vandereycken, Michiels, Vandewalle, Diehl,
"The smoothed spectral abscissa for robust stability optimization", SIAM J. Optim. 20(1),
2009) of ``A`` is the root ``s > alpha(A)`` of

.. math:: f(A, s) = \\operatorname{tr} Q(s) = 1/\\varepsilon, \\qquad
          (A - sI) Q + Q (A - sI)^T + I = 0,

an upper bound of ``alpha(A)`` that is smooth in ``A`` wherever it is finite and tends to
``alpha(A)`` as ``eps -> 0``. With ``P`` the solution of the adjoint equation
``(A - sI)^T P + P (A - sI) + I = 0``, its gradient is ``P Q / tr(P Q)`` (implicit function
theorem on ``f``). :func:`stabilize_smoothed` minimizes the largest smoothed abscissa of the
channels with the optimizer's BFGS bundle descent, lowering ``eps`` ten-fold per round, inside
a box of radius ``R`` times each parameter's scale around the box centre (or the initial
values) for ``R`` in :data:`SMOOTH_RADII` in turn: the box keeps the gain away from the
high-gain region where the poles go to the transmission zeros. It stops at the first point
whose abscissa is at most ``-stab_margin`` and whose closed-loop norm the optimizer accepts.
"""

from __future__ import annotations

import time
from typing import Sequence

import numpy as np
import scipy.linalg as sla

from ...errors import StructureError
from ..problem import TuningProblem
from ._descent import _Run, _descent, box_centre

__all__ = ["SMOOTH_RADII", "SMOOTH_ROUNDS", "smoothed_abscissa_matrix", "smoothed_abscissa",
           "stabilize_smoothed"]

#: Box radii (in units of each parameter's random-start scale) tried in turn by
#: :func:`stabilize_smoothed`. NN10 (seed 1, starts 1-3): radius 3 never stabilizes, 10 two of
#: three starts, 30 and 100 all three (HIFOO's stabilizing gain has entries up to 33).
SMOOTH_RADII = (10.0, 100.0, 1000.0)
#: Rounds of the ``eps`` homotopy per radius (``eps`` divided by 10 per round).
SMOOTH_ROUNDS = 6
#: Newton steps at most of the root finding of ``f(A, s) = 1/eps``, and its relative tolerance.
ROOT_MAX_STEPS = 100
ROOT_RTOL = 1e-10
#: The root finding's first shift is at least this times ``max(1, |alpha|)`` right of ``alpha``
#: (above the rounding of the spectrum).
ROOT_FIRST_SHIFT = 1e-12


def _lyapunov_pair(T: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray]:
    """``(Y, Z)`` with ``(T - sI) Y + Y (T - sI)^H = -I`` and ``(T - sI)^H Z + Z (T - sI) = -I``
    for an upper triangular (complex Schur) ``T`` (LAPACK ``?trsyl``)."""
    n = T.shape[0]
    Ts = T - s * np.eye(n)
    trsyl = sla.get_lapack_funcs("trsyl", (Ts,))
    rhs = -np.eye(n, dtype=Ts.dtype)
    Y, sy, _ = trsyl(Ts, Ts, rhs, trana="N", tranb="C", isgn=1)
    Z, sz, _ = trsyl(Ts, Ts, rhs, trana="C", tranb="N", isgn=1)
    return Y / sy, Z / sz


def smoothed_abscissa_matrix(A: np.ndarray, eps: float) -> tuple[float, np.ndarray, float]:
    """Smoothed spectral abscissa of a real square matrix (module docstring).

    Parameters
    ----------
    A : ndarray, shape (n, n)
    eps : float
        Smoothing level (``> 0``); the value exceeds ``alpha(A)`` by about ``n eps / 2`` for a
        normal ``A``.

    Returns
    -------
    value : float
        The root ``s > alpha(A)`` of ``tr Q(s) = 1/eps``.
    gradient : ndarray, shape (n, n)
        Its gradient with respect to ``A`` (``d value = sum(gradient * dA)``).
    alpha : float
        The spectral abscissa of ``A``.

    Raises
    ------
    StructureError
        For a non-square or non-finite ``A`` or ``eps <= 0``.
    """
    A = np.asarray(A, float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] == 0:
        raise StructureError(f"smoothed abscissa: expected a non-empty square matrix, found "
                             f"shape {A.shape}")
    if not np.all(np.isfinite(A)):
        raise StructureError("smoothed abscissa: the matrix has non-finite entries")
    if not eps > 0:
        raise StructureError(f"smoothed abscissa: expected eps > 0, found {eps}")
    n = A.shape[0]
    T, U = sla.schur(A.astype(complex), output="complex")
    alpha = float(np.max(np.diag(T).real))
    target = 1.0 / eps
    # Newton on h(s) = 1/f(s) (increasing, h(alpha) = 0, nearly linear near alpha), kept
    # inside the bracket (lo, hi) of the root; f > target left of the root
    lo, hi = alpha, np.inf
    s = alpha + max(0.5 * n * eps, ROOT_FIRST_SHIFT * max(1.0, abs(alpha)))
    for _ in range(ROOT_MAX_STEPS):
        Y, Z = _lyapunov_pair(T, s)
        f = float(np.trace(Y).real)
        if not (np.isfinite(f) and f > 0):     # numerically on the spectrum: move right
            lo = s
            s = 2.0 * s - alpha if hi == np.inf else 0.5 * (lo + hi)
            continue
        if abs(f - target) <= ROOT_RTOL * target:
            break
        if f > target:
            lo = s
        else:
            hi = s
        dh = 2.0 * float(np.trace(Z @ Y).real) / f ** 2
        s_new = s + (eps - 1.0 / f) / dh if dh > 0 else np.nan
        if not lo < s_new < hi:
            s_new = 2.0 * s - alpha if hi == np.inf else 0.5 * (lo + hi)
        s = s_new
    Y, Z = _lyapunov_pair(T, s)
    ZY = Z @ Y
    grad = (U @ ZY @ U.conj().T).real / float(np.trace(ZY).real)
    return float(s), grad, alpha


def smoothed_abscissa(problem: TuningProblem, theta: Sequence[float], eps: float
                      ) -> tuple[float, list[tuple[float, np.ndarray, tuple]], float]:
    """The channels' smoothed spectral abscissae at ``theta``.

    Returns ``(value, items, alpha)``: the largest smoothed abscissa, one
    ``(value_j, gradient_j, ("ssa", j, 0.0, 0))`` per channel with states (the gradients with
    respect to the parameters) and the spectral abscissa ``max_j alpha(A_cl,j)``;
    ``(inf, [], inf)`` at a point where a closed loop is not finite.
    """
    t, closed, _ = problem._closed_all(theta)
    s = problem.structure
    jac = s.block_jacobians(t)
    items: list[tuple[float, np.ndarray, tuple]] = []
    alpha = -np.inf
    for j, (ch, cl) in enumerate(zip(problem.channels, closed)):
        if cl.A.shape[0] == 0:
            continue
        if not (np.all(np.isfinite(cl.A)) and np.all(np.isfinite(cl.Br))
                and np.all(np.isfinite(cl.Cy))):
            return np.inf, [], np.inf
        v, grad_a, a = smoothed_abscissa_matrix(cl.A, eps)
        alpha = max(alpha, a)
        # A_cl moves by Br dM Cy to first order in the augmented controller matrix M
        g = ch.assembly.gradient(cl.Br.T @ grad_a @ cl.Cy.T, jac, s.slices, problem.n_parameters)
        items.append((v, g, ("ssa", j, 0.0, 0)))
    if not items:
        return -np.inf, [], -np.inf
    return max(it[0] for it in items), items, alpha


class _Stable(Exception):
    """Raised inside the descent at the first point that stabilizes (ends the search)."""

    def __init__(self, x: np.ndarray, alpha: float) -> None:
        super().__init__()
        self.x, self.alpha = x, alpha


def stabilize_smoothed(problem: TuningProblem, theta0: Sequence[float], options,
                       deadline: float | None = None) -> tuple[np.ndarray, float, int]:
    """Minimize the smoothed spectral abscissa from ``theta0`` in boxes of growing radius
    (module docstring) until a point stabilizes.

    Parameters
    ----------
    problem : TuningProblem
    theta0 : sequence of float
        Start (clipped to each box).
    options : .optimizer.NonsmoothOptions
        ``stab_max_iter`` (iterations per round), ``stab_margin`` and the descent's options.
    deadline : float or None
        ``time.monotonic()`` safety stop.

    Returns
    -------
    (theta, alpha, iterations)
        The first stabilizing point found (``alpha <= -stab_margin`` and a finite
        closed-loop norm), else the point of smallest abscissa reached; ``alpha`` its
        spectral abscissa; the descent iterations spent. Does not raise for a failure.
    """
    s = problem.structure
    margin = max(options.stab_margin, 0.0)
    center = box_centre(s)
    scale = np.array([p.scale for p in s.parameters], float)
    x0 = s.clip(theta0)
    best_x, best_alpha = x0, float(problem.stability(x0, gradients=False)[0])
    iterations = 0

    def check(x: np.ndarray, alpha: float) -> None:
        nonlocal best_x, best_alpha
        if alpha < best_alpha:
            best_x, best_alpha = np.array(x, float), float(alpha)
        if alpha <= -margin and np.isfinite(problem.objective(x)):
            raise _Stable(np.array(x, float), float(alpha))

    def value_grad(x):
        f, items, alpha = smoothed_abscissa(problem, x, eps)
        check(x, alpha)
        return f, (max(items, key=lambda it: it[0])[1] if items else None)

    def bundle_at(x):
        f, items, alpha = smoothed_abscissa(problem, x, eps)
        check(x, alpha)
        if not items:
            items = [(f, np.zeros(x.size), ("ssa", 0, 0.0, 0))]
        return f, items, max(items, key=lambda it: it[0])[1]

    n = max((cl.A.shape[0] for cl in problem._closed_all(x0)[1]), default=0)
    if n == 0 or problem.n_parameters == 0:
        return best_x, best_alpha, 0
    for radius in SMOOTH_RADII:
        lb = np.maximum(s.lower, center - radius * scale)
        ub = np.minimum(s.upper, center + radius * scale)
        x = np.clip(x0, lb, ub)
        # first level: the smoothed abscissa about max(1, |alpha|) above alpha
        a0 = float(problem.stability(x, gradients=False)[0])
        if not np.isfinite(a0):
            continue
        eps = 2.0 * max(1.0, abs(a0)) / n
        for _ in range(SMOOTH_ROUNDS):
            if deadline is not None and time.monotonic() > deadline:
                return best_x, best_alpha, iterations
            run = _Run(x, np.inf)
            try:
                _descent(value_grad, bundle_at, x, lb, ub, options, options.stab_max_iter,
                         deadline, tol=options.tol, label="smoothed stabilization", run=run)
            except _Stable as found:
                return found.x, found.alpha, iterations + run.iterations
            iterations += run.iterations
            x = run.x
            eps /= 10.0
    return best_x, best_alpha, iterations
