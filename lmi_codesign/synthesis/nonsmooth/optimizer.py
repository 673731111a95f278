"""Nonsmooth local minimization of the largest normalized H-infinity norm (hinfstruct/HIFOO path).

Two phases, from one start ``theta_0``:

1. **Stabilization** when the start does not stabilize every channel: minimize the spectral
   abscissa ``alpha(theta) = max_j max Re eig(A_cl,j(theta))`` until it is below
   ``-stab_margin`` (or stalls below 0). Its subgradients are the gradients of the real parts of
   the eigenvalues within a tolerance of the max (simple eigenvalues, left/right eigenvectors).
2. **H-infinity phase**: minimize ``f(theta) = max_j ||T_j(theta)||_inf``. At each iterate the
   bundle holds the gradients ``g_i`` of every active peak (every channel's top peak, plus all
   local peaks and singular values within ``peak_tol`` of ``f``, found on the Hamiltonian level
   set), with values ``f_i``. The step solves the quadratic model

   .. math::  \\min_{d,\\,t}\\; t + \\tfrac12 d^T B d \\quad\\text{s.t.}\\quad
              f_i - f + g_i^T d \\le t,\\quad l - \\theta \\le d \\le u - \\theta,

   whose dual (without active bounds) is the min-``H``-norm element of the convex hull of the
   gradients, ``d = -H G lambda`` (Apkarian & Noll, "Nonsmooth H-infinity synthesis", IEEE TAC
   51(1), 2006; Kiwiel's bundle QP). Both forms are solved with OSQP. ``H = B^{-1}`` is a BFGS
   approximation built from the top-peak gradients, as in HIFOO (Burke, Henrion, Lewis,
   Overton, ROCOND 2006; Lewis & Overton, "Nonsmooth optimization via quasi-Newton methods",
   Math. Programming 141, 2013), followed by an Armijo backtracking line search (with
   extrapolation while it keeps decreasing) on the true ``f``.

Stops: predicted decrease of the model below ``stationarity_tol`` (relative), relative decrease
over ``window`` iterations below ``tol``, no descent after a metric reset, the budgets
``max_iter`` and ``max_evals``, and the wall-clock safety stop ``time_limit`` (reported). A QP
status other than OSQP's "solved"/"solved inaccurate" falls back to the
quasi-Newton direction of the top peak; a direction is only ever accepted through the line
search on the exact objective.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ...errors import StabilizationError, StructureError
from ...sizes import MAX_ITER
from .._threads import one_blas_thread
from ._descent import _Run, _descent, _initial_metric, box_centre
from ._newton import newton_descent
from .smoothed import stabilize_smoothed
from ..problem import Peak, TuningProblem
from ..tolerances import (ARMIJO, HESSIAN_FLOOR, NS_STATIONARITY_TOL, NS_TOL, QP_EPS,
                         STAB_ACTIVE_TOL, STAB_MARGIN)

__all__ = ["NonsmoothOptions", "LocalResult", "minimize", "stabilize"]

log = logging.getLogger(__name__)


#: A start at the centre of the box (or at the initial values) that does not stabilize is
#: retried from ``center + 10^k * CENTRE_RETRY_SCALE * d``, ``k = 1..stab_rescale``, along the
#: direction ``d`` of a random start drawn with the fixed seed ``CENTRE_RETRY_SEED`` (scaling the
#: zero offset would repeat the same run).
CENTRE_RETRY_SCALE = 1e-2
CENTRE_RETRY_SEED = 0
#: Stops of the modified-Newton iteration after which the BFGS polish runs (``polish``).
POLISHED_STOPS = ("tolerance", "stationary", "no descent")
#: Absolute floor of the polish's stopping tests: ``tol * max(POLISH_F_FLOOR, |f|)``.
POLISH_F_FLOOR = 1e-9


@dataclass(frozen=True)
class NonsmoothOptions:
    """Options of the local optimizer (defaults in brackets).

    Parameters
    ----------
    max_iter : int
        Iteration budget of the H-infinity phase [500].
    max_evals : int or None
        Budget of objective evaluations of the H-infinity phase (line searches included)
        [None: bounded by ``max_iter`` and the line-search caps only].
    time_limit : float or None
        Wall-clock *safety stop* in seconds for one start (both phases) [None]: the
        budgets above decide a run; one that this stops reports "time limit".
    tol : float
        Stop when the relative decrease of ``f`` over ``window`` iterations is below ``tol``
        [1e-7].
    window : int
        [10].
    stationarity_tol : float
        Stop when the model's predicted decrease is below ``stationarity_tol * max(1, f)``
        [1e-9].
    peak_tol : float
        Peaks within ``peak_tol * f`` of the max are active [0.05].
    armijo : float
        Sufficient-decrease constant [1e-4].
    max_backtracks : int
        Line-search halvings [40].
    max_extrapolations : int
        Line-search doublings while ``f`` decreases [8].
    stab_max_iter : int
        Iteration cap of the stabilization phase [300].
    stab_margin : float
        The stabilization phase stops when the spectral abscissa is ``<= -stab_margin`` [1e-6].
    stab_tol : float
        Eigenvalues within ``stab_tol * max(1, |alpha|)`` of the abscissa are active [1e-3].
    stab_rescale : int
        When the stabilization fails, retry from the start scaled away from the initial
        values (or the box centre) by 10, 100, ... up to ``10^stab_rescale`` [3]; a start at
        the centre itself is moved along a fixed seeded direction instead
        (``CENTRE_RETRY_SCALE``).
    stab_smoothed : bool
        When those retries fail too, minimize the smoothed spectral abscissa in boxes of
        growing radius around the centre (:func:`.smoothed.stabilize_smoothed`) [True].
    qp_eps : float
        OSQP absolute/relative tolerance [1e-10].
    second_order : bool
        Use the Hessians of the active peak functions (finite differences of the exact
        fixed-frequency gradients, :meth:`TuningProblem.peak_hessian`) for a modified-Newton
        metric in the H-infinity phase (:mod:`._newton`) [True]; False: BFGS with a weak
        Wolfe line search (HIFOO's choice).
    hessian_floor : float
        Eigenvalues of the model Hessian are at least this fraction of the largest [1e-8].
    polish : bool
        With ``second_order``: when the modified-Newton iteration stops on its stall or
        stationarity test, continue with the BFGS descent (HIFOO's metric) from its point
        with the iterations left, whose stopping tests are relative to ``f`` down to
        ``POLISH_F_FLOOR`` (not 1), so that a minimum far below 1 is approached as closely in
        relative terms as one above 1 [False; the alternation's nonsmooth phases set it,
        :attr:`.alternate.AlternateOptions.polish`].
    """

    max_iter: int = 500
    max_evals: int | None = None
    time_limit: float | None = None
    tol: float = NS_TOL
    window: int = 10
    stationarity_tol: float = NS_STATIONARITY_TOL
    peak_tol: float = 0.05
    armijo: float = ARMIJO
    max_backtracks: int = 40
    max_extrapolations: int = 8
    stab_max_iter: int = 300
    stab_margin: float = STAB_MARGIN
    stab_tol: float = STAB_ACTIVE_TOL
    stab_rescale: int = 3
    stab_smoothed: bool = True
    qp_eps: float = QP_EPS
    second_order: bool = True
    hessian_floor: float = HESSIAN_FLOOR
    polish: bool = False

    def __post_init__(self) -> None:
        checks = [("max_iter", 0 <= self.max_iter <= MAX_ITER), ("window", self.window >= 1),
                  ("tol", self.tol >= 0), ("stationarity_tol", self.stationarity_tol >= 0),
                  ("peak_tol", 0 <= self.peak_tol < 1), ("armijo", 0 < self.armijo < 0.5),
                  ("max_backtracks", self.max_backtracks >= 1),
                  ("max_extrapolations", self.max_extrapolations >= 0),
                  ("stab_max_iter", self.stab_max_iter >= 0),
                  ("stab_margin", self.stab_margin >= 0), ("stab_tol", self.stab_tol >= 0),
                  ("stab_rescale", self.stab_rescale >= 0),
                  ("qp_eps", self.qp_eps > 0),
                  ("time_limit", self.time_limit is None or self.time_limit > 0),
                  ("max_evals", self.max_evals is None or self.max_evals >= 1)]
        bad = [n for n, ok in checks if not ok]
        if bad:
            raise StructureError(f"nonsmooth options: invalid values for {bad}: "
                                 f"{ {n: getattr(self, n) for n in bad} }")


@dataclass(frozen=True, eq=False)
class LocalResult:
    """Result of one local run (:func:`minimize`).

    Attributes
    ----------
    theta : ndarray
    gamma : float
        ``max_j gamma_j`` at ``theta`` (``inf`` if not stabilized).
    values : tuple of float
        Per-channel gamma.
    stable : bool
    iterations : int
        H-infinity iterations.
    stab_iterations : int
        Stabilization iterations.
    evaluations : int
        Objective evaluations (line searches included).
    status : str
        Why it stopped: "stationary", "tolerance", "no descent", "iteration cap",
        "evaluation cap", "time limit" (the safety stop), "not stabilized".
    time_s : float
    history : tuple of float
        ``f`` after each H-infinity iteration (the start first).
    spectral_abscissa : float
    phases : tuple of (str, float, float, int, str)
        For a composite run (:func:`.alternate.alternate_solver`): per phase its name, gamma
        in, gamma out, iterations or steps, and status; empty for a plain nonsmooth run.
    stabilized : tuple (ndarray, float, int) or None
        The stabilization phase's outcome ``(point, spectral abscissa, iterations)``, which
        :func:`minimize` accepts again as ``stabilized`` (None for a composite run).
    """

    theta: np.ndarray
    gamma: float
    values: tuple[float, ...]
    stable: bool
    iterations: int
    stab_iterations: int
    evaluations: int
    status: str
    time_s: float
    history: tuple[float, ...] = field(default=())
    spectral_abscissa: float = math.nan
    phases: tuple[tuple[str, float, float, int, str], ...] = field(default=())
    stabilized: tuple | None = None


# ====================================================================== the two phases
@one_blas_thread
def stabilize(problem: TuningProblem, theta0: Sequence[float],
              options: NonsmoothOptions | None = None, deadline: float | None = None
              ) -> tuple[np.ndarray, float, int]:
    """Minimize the spectral abscissa from ``theta0`` (phase 1).

    Returns ``(theta, alpha, iterations)``; ``alpha < 0`` means stabilizing (floating-point
    test). Does not raise: the caller decides what a failure means.
    """
    opts = options or NonsmoothOptions()
    s = problem.structure
    x0 = s.clip(theta0)
    alpha0 = problem.stability(x0, gradients=False)[0]
    if alpha0 <= -opts.stab_margin:
        return x0, alpha0, 0

    def value_grad(x):
        a, items = problem.stability(x, tol=0.0)
        top = max(items, key=lambda it: it[0]) if items else None
        return a, (None if top is None else top[1])

    def bundle_at(x):
        a, items = problem.stability(x, tol=opts.stab_tol)
        if not items:
            items = [(a, np.zeros(x.size), ("eig", 0, 0j, 0))]
        top = max(items, key=lambda it: it[0])
        return a, items, top[1]

    run = _descent(value_grad, bundle_at, x0, s.lower, s.upper, opts, opts.stab_max_iter,
                   deadline,
                   stop_below=-opts.stab_margin, tol=0.0, label="stabilization")
    return run.x, run.f, run.iterations


def _stabilize_rescaled(problem: TuningProblem, start: np.ndarray, opts: NonsmoothOptions,
                        deadline: float | None) -> tuple[np.ndarray, float, int]:
    """:func:`stabilize` from ``start``, then, while that fails, from the same direction away
    from the box centre ``10^k`` times farther (``k <= opts.stab_rescale``):
    ``(x, spectral abscissa, stabilization iterations)``."""
    s = problem.structure
    x, alpha, stab_it = stabilize(problem, start, opts, deadline)
    center = box_centre(s)
    away = start - center
    if not np.any(away):
        # a start at the centre (the default K = 0) does not move when scaled, and there the
        # descent can stall at once (ROC1-ROC10: a multiple open-loop eigenvalue at 0, whose
        # computed subgradient is 0): retry along a fixed seeded direction instead
        away = CENTRE_RETRY_SCALE * (s.random_start(np.random.default_rng(CENTRE_RETRY_SEED))
                                     - center)
    for k in range(1, opts.stab_rescale + 1):
        # a start too timid for a badly scaled plant (gains that must be large to move the
        # closed-loop poles): retry along the same direction, 10^k times farther
        if alpha < 0 and np.isfinite(problem.objective(x)):
            break
        if deadline is not None and time.monotonic() > deadline:
            break
        x, alpha, it = stabilize(problem, s.clip(center + 10.0**k * away), opts, deadline)
        stab_it += it
    if opts.stab_smoothed and not (alpha < 0 and np.isfinite(problem.objective(x))) and (
            deadline is None or time.monotonic() <= deadline):
        # the abscissa's descent stalled at local minima (NN10: at high gain, where the poles
        # approach unstable transmission zeros): the smoothed abscissa in bounded boxes
        xs, alpha_s, it = stabilize_smoothed(problem, start, opts, deadline)
        stab_it += it
        if alpha_s < alpha or (alpha_s < 0 and np.isfinite(problem.objective(xs))):
            x, alpha = xs, alpha_s
    return x, alpha, stab_it


@one_blas_thread
def minimize(problem: TuningProblem, theta0: Sequence[float] | None = None,
             options: NonsmoothOptions | None = None, *, raise_unstable: bool = True,
             stabilized: tuple | None = None) -> LocalResult:
    """Local nonsmooth minimization of ``max_j gamma_j`` from ``theta0`` (both phases).

    Parameters
    ----------
    problem : TuningProblem
    theta0 : sequence of float, optional
        Start (default: the structure's initial values); clipped to the bounds.
    options : NonsmoothOptions, optional
    raise_unstable : bool
        Raise :class:`~lmi_codesign.errors.StabilizationError` when no stabilizing point is
        found (otherwise return a result with ``stable=False``).
    stabilized : tuple, optional
        The :attr:`LocalResult.stabilized` of a run from the same ``theta0`` whose options
        differ at most in the H-infinity phase's (``second_order``, ``polish``, its budgets):
        its stabilization phase is taken instead of repeated (the same point).
    """
    opts = options or NonsmoothOptions()
    t0 = time.monotonic()
    deadline = None if opts.time_limit is None else t0 + opts.time_limit
    s = problem.structure
    start = s.initial() if theta0 is None else s.clip(theta0)
    x, alpha, stab_it = (_stabilize_rescaled(problem, start, opts, deadline)
                         if stabilized is None else stabilized)
    stab = (np.array(x, float), float(alpha), int(stab_it))
    if not alpha < 0 or not np.isfinite(problem.objective(x)):
        msg = (f"problem {problem.name!r}: no stabilizing parameters found: spectral abscissa "
               f"{alpha:.6g} after {stab_it} stabilization iterations (cap "
               f"{opts.stab_max_iter})")
        if raise_unstable:
            raise StabilizationError(msg)
        return LocalResult(x, math.inf, tuple(math.inf for _ in problem.channels), False, 0,
                           stab_it, stab_it, "not stabilized", time.monotonic() - t0, (),
                           float(alpha), stabilized=stab)

    def value_grad(x):
        ev = problem.evaluate(x)
        return ev.objective, ev.gradient

    def bundle_at(x):
        ev = problem.evaluate(x, peak_tol=opts.peak_tol)
        items = [(p.value, p.gradient, ("peak", p.channel, p.frequency, p.index))
                 for p in ev.peaks]
        return ev.objective, items, ev.gradient

    if opts.second_order:
        def hessian_of(x, item):
            val, g, key = item
            return problem.peak_hessian(x, Peak(key[1], key[2], val, g, key[3]))

        run = _Run(x, math.inf, max_evals=opts.max_evals)
        g0 = problem.evaluate(x).gradient
        newton_descent(problem.objective, bundle_at, hessian_of, x, s.lower, s.upper,
                       _initial_metric(x, g0), opts, run, opts.max_iter, deadline, opts.tol)
        if opts.polish and run.status in POLISHED_STOPS and run.iterations < opts.max_iter:
            # the modified-Newton model can stall in a narrow curved valley of a nonsmooth
            # minimum whose value is far below 1 (ROC5: stalled at 0.00487 where the BFGS
            # metric goes on to 0.00039); HIFOO's BFGS descent continues from its point with
            # the iterations left, its stopping tests relative to f down to POLISH_F_FLOOR
            x1, f1, status1 = run.x, run.f, run.status
            _descent(value_grad, bundle_at, x1, s.lower, s.upper, opts, opts.max_iter,
                     deadline, label="hinf", floor=POLISH_F_FLOOR, run=run)
            if not run.f <= f1:
                run.x, run.f, run.status = x1, f1, status1
    else:
        run = _descent(value_grad, bundle_at, x, s.lower, s.upper, opts, opts.max_iter,
                       deadline, label="hinf")
    ev = problem.evaluate(run.x, gradients=False)
    alpha = problem.stability(run.x, gradients=False)[0]
    return LocalResult(run.x, ev.objective, ev.values, bool(ev.stable and alpha < 0),
                       run.iterations, stab_it, run.evaluations, run.status,
                       time.monotonic() - t0, tuple(run.history), float(alpha),
                       stabilized=stab)
