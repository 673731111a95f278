"""The LMI path: sequential convex overbounding of the bounded-real BMI.

Around a feasible point ``(P_k, theta_k, gamma_k)`` of the bounded-real lemma (one ``P_j`` per
requirement channel), write ``P = P_k + dP`` and ``K = K_k + dK`` with ``dK = sum_i dtheta_i M_i``.
The BRL matrix is then affine in ``(dP, dK, gamma)`` up to the single
bilinear term ``He(U' dK V)`` with ``U = [B̃' dP, 0, 0]`` and ``V = [C̃, D̃21, 0]``. For any
``G > 0``,

.. math::

    \\mathrm{He}(U^T dK\\, V) \\preceq U^T G^{-1} U + V^T dK^T G\\, dK\\, V ,

and by a Schur complement the step problem

.. math::

    \\begin{bmatrix} L_{lin}(dP, dK, \\gamma) & U^T & V^T dK^T \\\\ U & -G & 0 \\\\
    dK\\, V & 0 & -G^{-1} \\end{bmatrix} \\prec 0, \\qquad P_k + dP \\succ 0,

is an LMI in ``(dP, dtheta, gamma)`` whose every solution satisfies the original BRL: an
*inner* approximation (Sebe, IFAC-PapersOnLine 51(25), 2018, Theorem 1; Warner & Scruggs,
IFAC-PapersOnLine 50(1), 2017). ``dP = 0, dtheta = 0, gamma = gamma_k`` is feasible, so the
minimized ``gamma`` never increases and every iterate carries its own ``P`` (a certificate
candidate, checked here in floating point, the final one by the certification core). A proximal
term ``rho ||dtheta||^2`` keeps the steps where the overbound is tight; ``G = g_j I`` is adapted
per channel and per iteration to balance the two squares of the bound (tight when
``U = G dK V``).

This module has the iteration driver :func:`convex_concave`; the step formulations live in
:mod:`.lmi_step` (the dense step, ``dP`` a full symmetric matrix: ``n(n+1)/2`` unknowns per
channel) and :mod:`.reduced_step` (steps searched on reduced models), the iterate and its
checks in :mod:`.lmi_iterate`.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ...errors import OptionError, SolverError, StabilizationError
from .._threads import one_blas_thread
from .affine_lft import AffineLftProblem, riccati_certificates
from .lmi_iterate import (IterState, StepBuilder, StepOutcome, initial_certificates, initial_g,
                          prove_iterate, verify_iterate)
from .lmi_step import DenseStep, HkmStep
from .reduced_step import ReducedModelStep
from ..tolerances import (GAMMA_FLOOR, LEVEL_RTOL, LMI_MARGIN, PATH_EPS_INIT, PATH_PROX_MIN,
                         PATH_RECENTER_EPS, PATH_RESTART_EPS_MIN, PATH_RTOL,
                         PATH_VERIFY_BUMPS, WHITEN_TAU)

log = logging.getLogger(__name__)

__all__ = [
    "ConvexConcaveOptions",
    "LmiIterate",
    "LmiPathResult",
    "IterState",
    "StepOutcome",
    "DenseStep",
    "convex_concave",
    "step_unknowns",
    "initial_certificates",
    "verify_iterate",
    "prove_iterate",
]


# ====================================================================== options and results
@dataclass(frozen=True)
class ConvexConcaveOptions:
    """Options of :func:`convex_concave`.

    Attributes
    ----------
    step : {"auto", "dense", "reduced"}
        Step formulation: ``"dense"`` (full ``dP``, :mod:`.lmi_step`) or ``"reduced"``
        (:mod:`.reduced_step`: dense steps on reduced channel models, full-model
        certificates). ``"auto"``: dense up to ``reduce_above`` closed-loop states, reduced
        above.
    reduce_above : int
        See ``step``.
    reduced_order : int
        Initial plant order of the reduced models.
    max_iter : int
        Cap on step problems solved (accepted or not).
    rtol : float
        Stationarity: stop when the relative decrease of gamma over the last ``patience``
        accepted steps is below ``rtol``.
    patience : int
        See ``rtol``.
    time_limit : float or None
        Wall-clock safety stop in seconds (checked between steps; a run it ends reports
        "time_limit": its result then depends on the machine's speed).
    eps_init : float
        ``gamma_0 = (1 + eps_init) ||T(theta_0)||`` (raised by factors of 4 until a Riccati
        certificate passes the check). Small, so that a path started at a point handed over
        by the nonsmooth optimizer starts at that point's level.
    probe : int
        With a ``target`` (:func:`convex_concave`): stop ("unproductive") after ``probe``
        steps when no accepted iterate has a norm below ``target``; 0 disables.
    prox : float
        Initial proximal weight, relative: ``rho = prox * gamma_0 / (1 + ||theta_0||)^2``.
    prox_min, prox_max : float
        Range of the adapted relative proximal weight.
    margin : float
        LMI margin (``... <= -margin I``) on the scaled problem, so that solutions pass the
        floating-point check.
    recenter : bool
        After an accepted step, replace ``P`` by a Riccati certificate at
        ``(1 + recenter_eps) ||T(theta_new)||`` when that level is lower than the step's gamma.
    recenter_eps : float
        See ``recenter``.
    max_rejects : int
        Consecutive rejected steps (solver failure or failed check) before stopping.
    restarts : int
        Restarts allowed when the iteration stalls: ``P`` from a fresh Riccati certificate at
        ``(1 + eps_init) ||T(theta)||``, ``G`` and the proximal weight reset.
    solver : str
        ``"HKM"``: the dense step solved by the interior-point method of :mod:`.small_lmi`
        (:class:`.lmi_step.HkmStep`, with a Clarabel fallback); any other name: the cvxpy
        form of the step (:class:`.lmi_step.DenseStep`) with that cvxpy solver.
    whiten_tau : float
        Regularization of the ``P_k``-adapted coordinates of each step
        (:class:`.affine_lft.Whitened`).
    """

    step: str = "auto"
    reduce_above: int = 24
    reduced_order: int = 16
    max_iter: int = 200
    rtol: float = PATH_RTOL
    patience: int = 3
    time_limit: float | None = None
    eps_init: float = PATH_EPS_INIT
    probe: int = 0
    prox: float = 1e-2
    prox_min: float = PATH_PROX_MIN
    prox_max: float = 1e6
    margin: float = LMI_MARGIN
    recenter: bool = False
    recenter_eps: float = PATH_RECENTER_EPS
    max_rejects: int = 6
    restarts: int = 3
    solver: str = "HKM"
    whiten_tau: float = WHITEN_TAU

    def __post_init__(self) -> None:
        if self.step not in ("auto", "dense", "reduced"):
            raise OptionError(f"ConvexConcaveOptions: step must be 'auto', 'dense' or "
                              f"'reduced', found {self.step!r}")
        for name in ("max_iter", "patience", "max_rejects"):
            if int(getattr(self, name)) < 1:
                raise OptionError(f"ConvexConcaveOptions: {name} must be >= 1, found "
                                  f"{getattr(self, name)}")
        for name in ("rtol", "eps_init", "prox", "prox_min", "prox_max", "margin",
                     "recenter_eps"):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and v > 0):
                raise OptionError(f"ConvexConcaveOptions: {name} must be a positive finite "
                                  f"number, found {v}")
        if self.prox_min > self.prox_max:
            raise OptionError("ConvexConcaveOptions: prox_min must be <= prox_max")
        if self.time_limit is not None and not self.time_limit > 0:
            raise OptionError(f"ConvexConcaveOptions: time_limit must be positive, found "
                              f"{self.time_limit}")
        if int(self.probe) < 0:
            raise OptionError(f"ConvexConcaveOptions: probe must be >= 0, found {self.probe}")


@dataclass(frozen=True, eq=False)
class LmiIterate:
    """One step of the LMI path.

    ``gamma`` is the level at which every channel's ``P`` passed the floating-point BRL check
    (units of the caller's problem); ``P`` are those matrices in the caller's coordinates.
    Rejected steps have ``accepted=False`` and repeat the previous point.
    """

    iteration: int
    theta: np.ndarray
    gamma: float
    P: tuple[np.ndarray, ...]
    accepted: bool
    status: str
    step_time: float
    norm: float = float("nan")


@dataclass(frozen=True, eq=False)
class LmiPathResult:
    """Result of :func:`convex_concave`.

    Attributes
    ----------
    theta, gamma, P :
        Last accepted iterate (``gamma`` verified in floating point with ``P``).
    norm : float
        ``max_j ||T_j(theta)||_inf`` (floating point) at the last iterate, ``<= gamma``.
    gamma_start : float
        Level of the initial certificate.
    iterates : tuple of LmiIterate
        Every step, accepted or not (the start is iteration 0).
    stopped : str
        Why the loop ended: "stationary", "max_iter", "time_limit" (the safety stop),
        "rejects", "unproductive" (see ``probe``), "zero level" (an accepted gamma at or
        below :data:`~lmi_codesign.synthesis.tolerances.GAMMA_FLOOR`: ``w`` and ``z`` are
        decoupled up to rounding, a relative decrease no longer means anything).
    """

    theta: np.ndarray
    gamma: float
    P: tuple[np.ndarray, ...]
    norm: float
    gamma_start: float
    iterates: tuple[LmiIterate, ...]
    stopped: str
    time_s: float
    step: str

    @property
    def n_steps(self) -> int:
        return len(self.iterates) - 1

    @property
    def n_accepted(self) -> int:
        return sum(1 for it in self.iterates[1:] if it.accepted)


# ====================================================================== driver
def _update_g(g: float, ratio: float) -> float:
    """Move ``g`` toward the ratio that balances the Young bound (geometric mean, clipped)."""
    if not np.isfinite(ratio) or ratio <= 0:
        return g
    return float(np.clip(np.sqrt(g * ratio), g / 100.0, g * 100.0))


def _restart(sp: AffineLftProblem, state: IterState, opts: ConvexConcaveOptions) -> bool:
    """Replace ``P`` by Riccati certificates at a level between ``||T||`` and ``gamma``."""
    top = sp.objective(state.theta)
    e = float(np.clip(0.5 * (state.gamma / top - 1.0), PATH_RESTART_EPS_MIN, opts.eps_init))
    try:
        gamma, Ps, _ = initial_certificates(sp, state.theta, e)
    except (SolverError, StabilizationError):
        return False
    if gamma > state.gamma:
        return False
    state.P, state.gamma = Ps, gamma
    state.g = initial_g(sp, Ps, state.theta, opts.whiten_tau)
    return True


def _step_kind(opts: ConvexConcaveOptions, channels) -> str:
    """The step formulation: ``opts.step``, with "auto" decided by the channels' orders."""
    kind = opts.step
    if kind == "auto":
        kind = "reduced" if max(ch.n for ch in channels) > opts.reduce_above else "dense"
    return kind


def step_unknowns(problem: AffineLftProblem, options: ConvexConcaveOptions | None = None
                  ) -> int:
    """Unknowns of the step LMI that :func:`convex_concave` would build for ``problem``.

    ``sum_j r_j (r_j + 1) / 2 + n_theta + 1`` with ``r_j`` the order of channel ``j`` in the
    step (the full closed-loop order for the dense step; at most the reduced order plus the
    controller states for the reduced-model step). Each interior-point iteration of the step
    costs about the square of this count times the blocks' sizes squared, so it decides the
    cost of a step before any is taken.
    """
    opts = options or ConvexConcaveOptions()
    kind = _step_kind(opts, problem.channels)
    total = problem.n_theta + 1
    for ch in problem.channels:
        r = ch.n if kind == "dense" else min(ch.n, opts.reduced_order + ch.n_K)
        total += r * (r + 1) // 2
    return int(total)


def _scaled_start(problem: AffineLftProblem, theta0) -> tuple[np.ndarray, float,
                                                               AffineLftProblem]:
    """The clipped start, its norm and the problem scaled to objective 1 there; refuses a
    start that does not stabilize every channel or has nothing to lower."""
    theta0 = np.clip(np.asarray(theta0, float), problem.lower, problem.upper)
    norms0 = problem.norms(theta0)
    if not np.all(np.isfinite(norms0)):
        bad = [problem.channels[j].name for j in np.flatnonzero(~np.isfinite(norms0))]
        raise StabilizationError(f"LMI path: the start does not stabilize channel(s) {bad}")
    top0 = float(np.max(norms0))
    if not top0 > 0:
        raise SolverError(f"LMI path: every channel's norm is {top0:g} at the start, nothing "
                          "to lower")
    return theta0, top0, problem.balanced(theta0, top0)


def _make_step(sp: AffineLftProblem, kind: str, opts: ConvexConcaveOptions) -> StepBuilder:
    """The step builder of formulation ``kind`` on the scaled problem."""
    if kind == "dense":
        if opts.solver.upper() == "HKM":
            return HkmStep(sp, opts.margin, opts.whiten_tau)
        return DenseStep(sp, opts.margin, opts.solver, opts.whiten_tau)
    return ReducedModelStep(sp, order=opts.reduced_order, margin=opts.margin,
                            solver=opts.solver, tau=opts.whiten_tau)


def _verified_level(sp: AffineLftProblem, state: IterState, out: StepOutcome
                    ) -> tuple[np.ndarray, float] | None:
    """The step's point (clipped to the bounds) and the lowest level at which its ``P`` passes
    the floating-point check: the LMI margin leaves room, so the step's gamma is tried, then
    slightly above it (:data:`~.tolerances.PATH_VERIFY_BUMPS`); None when none passes."""
    th = np.clip(out.theta, sp.lower, sp.upper)
    gam = out.gamma
    for bump in PATH_VERIFY_BUMPS:
        g_try = min(gam * (1.0 + bump) + bump * state.gamma, state.gamma)
        if verify_iterate(sp, th, out.P, g_try):
            return th, g_try
    return None


def _take_step(sp: AffineLftProblem, state: IterState, out: StepOutcome, th: np.ndarray,
               gam: float, opts: ConvexConcaveOptions) -> float:
    """Move ``state`` to the accepted step (``g`` adapted, ``P`` recentered with
    ``opts.recenter``); the new norm when it was computed, else nan."""
    norm_new = float("nan")
    for j, ratio in enumerate(out.info.get("g_ratio", [])):
        state.g[j] = _update_g(state.g[j], ratio)
    state.theta, state.P, state.gamma = th, list(out.P), gam
    if opts.recenter:
        nrm = sp.norms(th)
        norm_new = float(np.max(nrm))
        lvl = (1.0 + opts.recenter_eps) * norm_new
        if lvl < gam:
            cand = riccati_certificates(sp.channels, th, lvl, nrm)
            if cand is not None:
                state.P, state.gamma = cand, lvl
    return norm_new


def _try_step(sp: AffineLftProblem, state: IterState, out: StepOutcome,
              opts: ConvexConcaveOptions) -> tuple[bool, str, float]:
    """The acceptance test of one step: ``(accepted, status, new norm or nan)``; an accepted
    step has moved ``state``."""
    if out.ok and out.gamma < state.gamma * (1.0 - LEVEL_RTOL):
        found = _verified_level(sp, state, out)
        if found is not None and found[1] < state.gamma * (1.0 - LEVEL_RTOL):
            return True, out.status, _take_step(sp, state, out, found[0], found[1], opts)
        return False, "check_failed", float("nan")
    return False, ("no_decrease" if out.ok else out.status), float("nan")


@dataclass
class _Book:
    """Bookkeeping of the path between steps: proximal weight, rejects, restarts, the accepted
    levels since the last (re)start and the best accepted norm."""

    rel_prox: float
    history: list
    rejects: int = 0
    restarts: int = 0
    best_norm: float = float("inf")

    def record(self, accepted: bool, opts: ConvexConcaveOptions) -> None:
        """Halve the proximal weight after an accepted step, raise it tenfold after a reject."""
        if accepted:
            self.rel_prox = max(opts.prox_min, self.rel_prox / 2.0)
            self.rejects = 0
        else:
            self.rejects += 1
            self.rel_prox = min(opts.prox_max, self.rel_prox * 10.0)

    def stop(self, sp: AffineLftProblem, state: IterState, step_builder, accepted: bool,
             norm: float, it: int, target: float | None, opts: ConvexConcaveOptions
             ) -> str | None:
        """The stopping test after step ``it``: why the path ends, or None to go on (after an
        escalation of the step or a restart where those apply)."""
        if accepted:
            self.best_norm = min(self.best_norm, norm)
        if target is not None and opts.probe and it >= opts.probe and \
                not self.best_norm < target:
            return "unproductive"
        if accepted:
            self.history.append(state.gamma)
            if len(self.history) > opts.patience:
                old = self.history[-1 - opts.patience]
                if (old - state.gamma) <= opts.rtol * old:
                    escalate = getattr(step_builder, "escalate", None)
                    if escalate is not None and escalate():
                        # a cheaper step stalled: refine it (e.g. a larger reduced model)
                        self.history = [state.gamma]
                        return None
                    if self.restarts < opts.restarts and _restart(sp, state, opts):
                        # small steps are often a stall of the overbound, not stationarity:
                        # fresh Riccati P, G and proximal weight at the current point
                        self.restarts += 1
                        self.rel_prox = opts.prox
                        self.history = [state.gamma]
                        return None
                    return "stationary"
        elif self.rejects >= opts.max_rejects:
            escalate = getattr(step_builder, "escalate", None)
            if escalate is not None and escalate():
                self.rejects = 0
                self.rel_prox = opts.prox
                return None
            return "rejects"
        return None


@one_blas_thread
def convex_concave(problem: AffineLftProblem, theta0: np.ndarray,
                   options: ConvexConcaveOptions | None = None, *,
                   callback: Callable[[dict], None] | None = None,
                   step_builder: StepBuilder | None = None,
                   target: float | None = None) -> LmiPathResult:
    """Minimize ``max_j ||T_j(theta)||_inf`` by sequential convex overbounding of the BRL.

    Parameters
    ----------
    problem : AffineLftProblem
        Channels and affine parametrization (the caller's coordinates and units).
    theta0 : array_like
        A stabilizing start inside the bounds.
    options : ConvexConcaveOptions
    callback : callable, optional
        Called after each step with a dict ``{"phase": "lmi", "iteration", "gamma",
        "step_time", "accepted", "status"}``.
    step_builder : optional
        A prebuilt step (for reuse across calls on the same scaled problem; advanced).
    target : float, optional
        The level to beat (for example the point handed over by another method): with
        ``options.probe > 0`` the path stops after ``probe`` steps if none of its accepted
        iterates has a floating-point norm below ``target`` ("unproductive").

    Returns
    -------
    LmiPathResult
        ``gamma`` is non-increasing along accepted iterates, and each accepted iterate's ``P``
        passed the floating-point BRL check at its ``gamma``.
    """
    opts = options or ConvexConcaveOptions()
    t_start = time.perf_counter()
    theta0, top0, sp = _scaled_start(problem, theta0)  # scaled problem: objective 1 at theta0
    c = sp.z_scale / problem.z_scale
    s_ratio = [chs.state_scale / ch.state_scale for chs, ch in zip(sp.channels,
                                                                   problem.channels)]

    def to_user(Ps: Sequence[np.ndarray]) -> tuple[np.ndarray, ...]:
        return tuple((Pj / s[:, None] / s[None, :]) / c for Pj, s in zip(Ps, s_ratio))

    gamma, Ps, _ = initial_certificates(sp, theta0, opts.eps_init)
    rho0 = opts.prox * gamma / (1.0 + float(np.linalg.norm(theta0))) ** 2
    state = IterState(theta0.copy(), Ps, gamma, initial_g(sp, Ps, theta0, opts.whiten_tau),
                      rho0)
    kind = _step_kind(opts, sp.channels)
    if step_builder is None:
        step_builder = _make_step(sp, kind, opts)
    iterates = [LmiIterate(0, theta0.copy(), gamma / c, to_user(Ps), True, "start", 0.0,
                           top0)]
    book = _Book(opts.prox, [gamma])
    stopped = "max_iter"
    for it in range(1, opts.max_iter + 1):
        if opts.time_limit is not None and time.perf_counter() - t_start > opts.time_limit:
            stopped = "time_limit"
            break
        t0 = time.perf_counter()
        out = step_builder.solve(state)
        accepted, status, norm_new = _try_step(sp, state, out, opts)
        book.record(accepted, opts)
        state.rho = book.rel_prox * state.gamma / (1.0 + float(np.linalg.norm(state.theta))) ** 2
        dt = time.perf_counter() - t0
        if not np.isfinite(norm_new) and accepted:
            norm_new = sp.objective(state.theta)
        iterates.append(LmiIterate(it, state.theta.copy(), state.gamma / c, to_user(state.P),
                                   accepted, status, dt, norm_new / c if accepted else
                                   iterates[-1].norm))
        if callback is not None:
            callback({"phase": "lmi", "iteration": it, "gamma": state.gamma / c,
                      "step_time": dt, "accepted": accepted, "status": status})
        log.info("LMI step %d: gamma %.8g (%s, %.3f s)", it, state.gamma / c, status, dt)
        why = ("zero level" if accepted and state.gamma / c <= GAMMA_FLOOR else
               book.stop(sp, state, step_builder, accepted, iterates[-1].norm, it, target, opts))
        if why is not None:
            stopped = why
            break
    final_norm = iterates[-1].norm if np.isfinite(iterates[-1].norm) else (
        sp.objective(state.theta) / c)
    return LmiPathResult(state.theta.copy(), state.gamma / c, to_user(state.P), final_norm,
                         iterates[0].gamma, tuple(iterates), stopped,
                         time.perf_counter() - t_start, kind)
