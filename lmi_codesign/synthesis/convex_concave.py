"""The LMI path: sequential convex overbounding of the bounded-real BMI.

Around a feasible point ``(P_k, theta_k, gamma_k)`` of the bounded-real lemma (one ``P_j`` per
requirement channel), write ``P = P_k + dP`` and ``K = K_k + dK`` with ``dK = sum_i dtheta_i M_i``.
The BRL matrix (ALGORITHMS.md section 1) is then affine in ``(dP, dK, gamma)`` up to the single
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

This module has the dense step (``dP`` a full symmetric matrix: ``n(n+1)/2`` unknowns per
channel, cvxpy + Clarabel, built once with cvxpy Parameters, DPP) and the iteration driver
:func:`convex_concave`, shared with the subspace step of :mod:`.fast_step`.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Callable, Protocol, Sequence

import cvxpy as cp
import numpy as np

from ..errors import SolverError, StabilizationError
from ._status import solve_problem
from .affine_lft import (AffineLftProblem, brl_passes, g_ratio, riccati_certificate,
                         step_margin, whiten)

log = logging.getLogger(__name__)

__all__ = [
    "ConvexConcaveOptions",
    "LmiIterate",
    "LmiPathResult",
    "IterState",
    "StepOutcome",
    "DenseStep",
    "convex_concave",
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
    step : {"auto", "dense", "subspace", "reduced"}
        Step formulation: ``"dense"`` (full ``dP``, cvxpy + Clarabel), ``"subspace"``
        (:mod:`.fast_step`: ``dP`` in a few-matrix subspace, dedicated small-LMI solver) or
        ``"reduced"`` (:mod:`.reduced_step`: dense steps on reduced channel models, full-model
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
        Wall-clock bound in seconds (checked between steps).
    eps_init : float
        ``gamma_0 = (1 + eps_init) ||T(theta_0)||``.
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
        cvxpy solver of the dense step.
    subspace_rank : int
        Low-rank part of the subspace step (see :mod:`.fast_step`).
    whiten_tau : float
        Regularization of the ``P_k``-adapted coordinates of each step
        (:class:`.affine_lft.Whitened`).
    """

    step: str = "auto"
    reduce_above: int = 24
    reduced_order: int = 16
    max_iter: int = 200
    rtol: float = 1e-4
    patience: int = 3
    time_limit: float | None = None
    eps_init: float = 1e-3
    prox: float = 1e-2
    prox_min: float = 1e-6
    prox_max: float = 1e6
    margin: float = 1e-8
    recenter: bool = False
    recenter_eps: float = 1e-3
    max_rejects: int = 6
    restarts: int = 3
    solver: str = "CLARABEL"
    subspace_rank: int = 6
    whiten_tau: float = 1e-3

    def __post_init__(self) -> None:
        if self.step not in ("auto", "dense", "subspace", "reduced"):
            raise ValueError(f"ConvexConcaveOptions: step must be 'auto', 'dense', 'subspace' "
                             f"or 'reduced', found {self.step!r}")
        for name in ("max_iter", "patience", "max_rejects"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"ConvexConcaveOptions: {name} must be >= 1, found "
                                 f"{getattr(self, name)}")
        for name in ("rtol", "eps_init", "prox", "prox_min", "prox_max", "margin",
                     "recenter_eps"):
            v = float(getattr(self, name))
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"ConvexConcaveOptions: {name} must be a positive finite "
                                 f"number, found {v}")
        if self.prox_min > self.prox_max:
            raise ValueError("ConvexConcaveOptions: prox_min must be <= prox_max")
        if self.time_limit is not None and not self.time_limit > 0:
            raise ValueError(f"ConvexConcaveOptions: time_limit must be positive, found "
                             f"{self.time_limit}")
        if self.subspace_rank < 0:
            raise ValueError("ConvexConcaveOptions: subspace_rank must be >= 0")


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
        Why the loop ended: "stationary", "max_iter", "time_limit", "rejects".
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


@dataclass(eq=False)
class IterState:
    """Mutable state of the iteration (scaled problem coordinates)."""

    theta: np.ndarray
    P: list[np.ndarray]
    gamma: float
    g: list[float]
    rho: float


@dataclass(frozen=True, eq=False)
class StepOutcome:
    """What a step builder returns: an optimal solve or a failure status."""

    ok: bool
    status: str
    theta: np.ndarray | None = None
    P: list[np.ndarray] | None = None
    gamma: float = float("nan")
    info: dict = field(default_factory=dict)


class StepBuilder(Protocol):
    def solve(self, state: IterState) -> StepOutcome: ...


# ====================================================================== verification
def verify_iterate(problem: AffineLftProblem, theta: np.ndarray, P: Sequence[np.ndarray],
                   gamma: float) -> bool:
    """Floating-point check of an iterate: every channel's BRL at ``(P_j, theta, gamma)``.

    Uses the exact (not the overbounded) bounded-real matrix with Jacobi scaling
    (:func:`.affine_lft.brl_passes`); also checks the parameter bounds. Not a proof.
    """
    if not problem.in_bounds(theta) or not np.isfinite(gamma):
        return False
    return all(brl_passes(*ch.loop(theta), Pj, gamma) for ch, Pj in zip(problem.channels, P))


def prove_iterate(problem: AffineLftProblem, theta: np.ndarray, P: Sequence[np.ndarray],
                  gamma: float) -> bool:
    """Rigorous check of an iterate with the certification core's ball arithmetic.

    For each channel the closed loop ``ch.loop(theta)`` (float64 data taken as exact, the
    core's convention) and ``X = gamma P`` (the ``gamma^2`` form of the BRL used by
    :func:`lmi_codesign.certify.exact.brl_holds`) must give ``X > 0`` and ``M(X, gamma) < 0``:
    a proof that every channel is stable with ``||T_j|| <= gamma``.
    """
    from ..certify.exact import brl_holds, fmpq_matrix

    for ch, Pj in zip(problem.channels, P):
        X = float(gamma) * np.asarray(Pj, float)
        X = 0.5 * (X + X.T)
        data = [fmpq_matrix(M) for M in ch.loop(theta)]
        pos, neg = brl_holds(*data, X, float(gamma))
        if not (pos and neg):
            return False
    return True


def initial_certificates(problem: AffineLftProblem, theta: np.ndarray, eps: float = 1e-3
                         ) -> tuple[float, list[np.ndarray], np.ndarray]:
    """``(gamma_0, [P_j], norms)`` at ``theta``: Riccati certificates at ``(1 + eps) max norm``.

    ``eps`` is increased (up to 10 times by factors of 4) until every channel's regularized
    Riccati certificate passes the floating-point check.

    Raises
    ------
    StabilizationError
        When ``theta`` does not stabilize every channel.
    SolverError
        When no certificate passes the check.
    """
    norms = problem.norms(theta)
    if not np.all(np.isfinite(norms)):
        bad = [problem.channels[j].name for j in np.flatnonzero(~np.isfinite(norms))]
        raise StabilizationError(f"LMI path: the start does not stabilize channel(s) {bad}; "
                                 "a stabilizing start is required (nonsmooth or "
                                 "spectral-abscissa phase)")
    top = float(np.max(norms))
    e = eps
    for _ in range(10):
        gamma = (1.0 + e) * top
        Ps = [riccati_certificate(*ch.loop(theta), gamma) for ch in problem.channels]
        if all(P is not None for P in Ps):
            return gamma, Ps, norms
        e *= 4.0
    raise SolverError(f"LMI path: no bounded-real certificate passed the floating-point check at "
                      f"gamma = (1 + {e / 4:.3g}) * {top:.6g}")


# ====================================================================== dense step
class DenseStep:
    """The convexified BRL step with a full ``dP`` per channel (cvxpy + Clarabel).

    Built once per problem with cvxpy Parameters; the problem is DPP (checked at build time,
    see :attr:`is_dpp`), so later solves skip most of the canonicalization. Each solve works in
    the ``P_k``-whitened coordinates of :func:`whiten`.
    """

    def __init__(self, problem: AffineLftProblem, margin: float = 1e-8,
                 solver: str = "CLARABEL", tau: float = 1e-3) -> None:
        self.problem = problem
        self.solver = solver
        self.margin = margin
        self.tau = tau
        m = problem.n_theta
        self.dtheta = cp.Variable(m, name="dtheta")
        self.gamma = cp.Variable(name="gamma")
        self.theta_k = cp.Parameter(m, name="theta_k")
        self.rho = cp.Parameter(nonneg=True, name="rho")
        cons = []
        lo, hi = problem.lower, problem.upper
        fin_lo, fin_hi = np.flatnonzero(np.isfinite(lo)), np.flatnonzero(np.isfinite(hi))
        if fin_lo.size:
            cons.append(self.theta_k[fin_lo] + self.dtheta[fin_lo] >= lo[fin_lo])
        if fin_hi.size:
            cons.append(self.theta_k[fin_hi] + self.dtheta[fin_hi] <= hi[fin_hi])
        self.ch_vars = []
        self.ch_pars = []
        for ch in problem.channels:
            n, nw, nz = ch.n, ch.nw, ch.nz
            nr, nc = ch.M0.shape
            Mflat = ch.Ms.reshape(m, -1).T  # (nr*nc, m), row-major vec of each M_i
            dK = cp.reshape(Mflat @ self.dtheta, (nr, nc), order="C")
            dP = cp.Variable((n, n), symmetric=True)
            par = dict(
                A=cp.Parameter((n, n)), B=cp.Parameter((n, nw)), C=cp.Parameter((nz, n)),
                D=cp.Parameter((nz, nw)), Q=cp.Parameter((n, n), symmetric=True),
                P=cp.Parameter((n, n), symmetric=True), PB=cp.Parameter((n, nw)),
                PBt=cp.Parameter((n, nr)), BtU=cp.Parameter((n, nr)), Ct=cp.Parameter((nc, n)),
                CtW=cp.Parameter((nc, n)), D21W=cp.Parameter((nc, nw)),
                W=[cp.Parameter((n, n)) for _ in range(m)],
                eps=cp.Parameter(nonneg=True))
            X = sum((self.dtheta[i] * par["W"][i] for i in range(m)), np.zeros((n, n)))
            L11 = par["Q"] + par["A"].T @ dP + dP @ par["A"] + X + X.T
            L12 = par["PB"] + dP @ par["B"] + par["PBt"] @ dK @ ch.D21t
            L13 = par["C"].T + (ch.D12t @ dK @ par["Ct"]).T
            L23 = par["D"].T + (ch.D12t @ dK @ ch.D21t).T
            # Young/Schur blocks scaled by the congruence diag(I, g^-1/2 I, g^1/2 I): the
            # bound's -G and -G^-1 become -I, U carries g^-1/2 and dK V carries g^1/2
            U = cp.hstack([par["BtU"].T @ dP, np.zeros((nr, nw + nz))])
            W = cp.hstack([dK @ par["CtW"], dK @ par["D21W"], np.zeros((nr, nz))])
            N = n + nw + nz
            Lmat = cp.bmat([[L11, L12, L13],
                            [L12.T, -self.gamma * np.eye(nw), L23],
                            [L13.T, L23.T, -self.gamma * np.eye(nz)]])
            big = cp.bmat([[Lmat, U.T, W.T],
                           [U, -np.eye(nr), np.zeros((nr, nr))],
                           [W, np.zeros((nr, nr)), -np.eye(nr)]])
            size = N + 2 * nr
            cons.append(0.5 * (big + big.T) + par["eps"] * np.eye(size) << 0)
            cons.append(par["P"] + dP - par["eps"] * np.eye(n) >> 0)
            self.ch_vars.append(dP)
            self.ch_pars.append(par)
        obj = self.gamma + self.rho * cp.sum_squares(self.dtheta)
        self.prob = cp.Problem(cp.Minimize(obj), cons)
        self.is_dpp = self.prob.is_dpp()

    def solve(self, state: IterState) -> StepOutcome:
        pr = self.problem
        self.theta_k.value = np.asarray(state.theta, float)
        self.rho.value = float(state.rho)
        ws = []
        for ch, par, P, g in zip(pr.channels, self.ch_pars, state.P, state.g):
            w = whiten(ch, ch.K(state.theta), P, self.tau)
            ws.append(w)
            par["A"].value = w.A
            par["B"].value = w.B
            par["C"].value = w.C
            par["D"].value = w.D
            PA = w.P @ w.A
            par["Q"].value = PA + PA.T
            par["P"].value = w.P
            par["PB"].value = w.P @ w.B
            par["PBt"].value = w.P @ w.Bt
            sg = np.sqrt(float(g))
            par["BtU"].value = w.Bt / sg
            par["Ct"].value = w.Ct
            par["CtW"].value = w.Ct * sg
            par["D21W"].value = w.D21t * sg
            PBt = w.P @ w.Bt
            for Wi, Mi in zip(par["W"], ch.Ms):
                Wi.value = PBt @ Mi @ w.Ct
            par["eps"].value = step_margin(w, state.gamma, self.margin)
        ok, status = solve_problem(self.prob, self.solver)
        if not ok:
            return StepOutcome(False, status)
        dth = np.asarray(self.dtheta.value, float)
        dPs = [np.asarray(v.value, float) for v in self.ch_vars]
        gam = float(self.gamma.value)
        if not (np.all(np.isfinite(dth)) and np.isfinite(gam)
                and all(np.all(np.isfinite(d)) for d in dPs)):
            return StepOutcome(False, "non_finite")
        Ps = [w.unwhiten(d) for w, d in zip(ws, dPs)]
        return StepOutcome(True, status, state.theta + dth, Ps, gam,
                           {"g_ratio": [g_ratio(ch, w, d, dth)
                                        for ch, w, d in zip(pr.channels, ws, dPs)]})


# ====================================================================== driver
def _update_g(g: float, ratio: float) -> float:
    """Move ``g`` toward the ratio that balances the Young bound (geometric mean, clipped)."""
    if not np.isfinite(ratio) or ratio <= 0:
        return g
    return float(np.clip(np.sqrt(g * ratio), g / 100.0, g * 100.0))


def _initial_g(problem: AffineLftProblem, P: Sequence[np.ndarray], theta: np.ndarray,
               tau: float = 1e-3) -> list[float]:
    """``g_j = ||B̃_w|| / (||V_w|| max(1, ||K||))`` in whitened coordinates."""
    out = []
    for ch, Pj in zip(problem.channels, P):
        K = ch.K(theta)
        scale_K = max(1.0, float(np.linalg.norm(K)))
        w = whiten(ch, K, Pj, tau)
        u = float(np.linalg.norm(w.Bt, 2))
        v = float(np.linalg.norm(w.V, 2)) * scale_K
        out.append(max(u, 1e-12) / max(v, 1e-12))
    return out


def _restart(sp: AffineLftProblem, state: IterState, opts: ConvexConcaveOptions) -> bool:
    """Replace ``P`` by Riccati certificates at a level between ``||T||`` and ``gamma``."""
    top = sp.objective(state.theta)
    e = float(np.clip(0.5 * (state.gamma / top - 1.0), 1e-8, opts.eps_init))
    try:
        gamma, Ps, _ = initial_certificates(sp, state.theta, e)
    except (SolverError, StabilizationError):
        return False
    if gamma > state.gamma:
        return False
    state.P, state.gamma = Ps, gamma
    state.g = _initial_g(sp, Ps, state.theta, opts.whiten_tau)
    return True


def convex_concave(problem: AffineLftProblem, theta0: np.ndarray,
                   options: ConvexConcaveOptions | None = None, *,
                   callback: Callable[[dict], None] | None = None,
                   step_builder: StepBuilder | None = None) -> LmiPathResult:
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

    Returns
    -------
    LmiPathResult
        ``gamma`` is non-increasing along accepted iterates, and each accepted iterate's ``P``
        passed the floating-point BRL check at its ``gamma``.
    """
    opts = options or ConvexConcaveOptions()
    t_start = time.perf_counter()
    theta0 = np.clip(np.asarray(theta0, float), problem.lower, problem.upper)
    norms0 = problem.norms(theta0)
    if not np.all(np.isfinite(norms0)):
        bad = [problem.channels[j].name for j in np.flatnonzero(~np.isfinite(norms0))]
        raise StabilizationError(f"LMI path: the start does not stabilize channel(s) {bad}")
    top0 = float(np.max(norms0))
    sp = problem.balanced(theta0, top0)  # scaled problem: objective 1 at theta0
    c = sp.z_scale / problem.z_scale
    s_ratio = [chs.state_scale / ch.state_scale for chs, ch in zip(sp.channels,
                                                                   problem.channels)]

    def to_user(Ps: Sequence[np.ndarray]) -> tuple[np.ndarray, ...]:
        return tuple((Pj / s[:, None] / s[None, :]) / c for Pj, s in zip(Ps, s_ratio))

    gamma, Ps, _ = initial_certificates(sp, theta0, opts.eps_init)
    rho0 = opts.prox * gamma / (1.0 + float(np.linalg.norm(theta0))) ** 2
    state = IterState(theta0.copy(), Ps, gamma, _initial_g(sp, Ps, theta0, opts.whiten_tau),
                      rho0)
    rel_prox = opts.prox
    kind = opts.step
    if kind == "auto":
        big = max(ch.n for ch in sp.channels) > opts.reduce_above
        kind = "reduced" if big else "dense"
    if step_builder is None:
        if kind == "dense":
            step_builder = DenseStep(sp, opts.margin, opts.solver, opts.whiten_tau)
            log.debug("dense step built; DPP: %s", step_builder.is_dpp)
        elif kind == "reduced":
            from .reduced_step import ReducedModelStep

            step_builder = ReducedModelStep(sp, order=opts.reduced_order, margin=opts.margin,
                                            solver=opts.solver, tau=opts.whiten_tau)
        else:
            from .fast_step import SubspaceStep

            step_builder = SubspaceStep(sp, margin=opts.margin, rank=opts.subspace_rank,
                                        tau=opts.whiten_tau)
    iterates = [LmiIterate(0, theta0.copy(), gamma / c, to_user(Ps), True, "start", 0.0,
                           top0)]
    history = [gamma]
    rejects = 0
    restarts = 0
    stopped = "max_iter"
    for it in range(1, opts.max_iter + 1):
        if opts.time_limit is not None and time.perf_counter() - t_start > opts.time_limit:
            stopped = "time_limit"
            break
        t0 = time.perf_counter()
        out = step_builder.solve(state)
        accepted = False
        status = out.status
        norm_new = float("nan")
        if out.ok and out.gamma < state.gamma * (1.0 - 1e-12):
            th = np.clip(out.theta, sp.lower, sp.upper)
            gam = out.gamma
            # the LMI margin leaves room: verify at the step's gamma, else slightly above it
            for bump in (0.0, 1e-9, 1e-7):
                g_try = min(gam * (1.0 + bump) + bump * state.gamma, state.gamma)
                if verify_iterate(sp, th, out.P, g_try):
                    accepted = True
                    gam = g_try
                    break
            if accepted and gam < state.gamma * (1.0 - 1e-12):
                for j, ratio in enumerate(out.info.get("g_ratio", [])):
                    state.g[j] = _update_g(state.g[j], ratio)
                state.theta, state.P, state.gamma = th, list(out.P), gam
                if opts.recenter:
                    nrm = sp.norms(th)
                    norm_new = float(np.max(nrm))
                    lvl = (1.0 + opts.recenter_eps) * norm_new
                    if lvl < gam:
                        cand = [riccati_certificate(*ch.loop(th), lvl) for ch in sp.channels]
                        if all(P is not None for P in cand):
                            state.P, state.gamma = cand, lvl
                rel_prox = max(opts.prox_min, rel_prox / 2.0)
                rejects = 0
            else:
                accepted = False
                status = "check_failed" if out.ok else status
        elif out.ok:
            status = "no_decrease"
        if not accepted:
            rejects += 1
            rel_prox = min(opts.prox_max, rel_prox * 10.0)
        state.rho = rel_prox * state.gamma / (1.0 + float(np.linalg.norm(state.theta))) ** 2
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
        if accepted:
            history.append(state.gamma)
            if len(history) > opts.patience:
                old = history[-1 - opts.patience]
                if (old - state.gamma) <= opts.rtol * old:
                    escalate = getattr(step_builder, "escalate", None)
                    if escalate is not None and escalate():
                        # a cheaper step stalled: refine it (e.g. a larger reduced model)
                        history = [state.gamma]
                        continue
                    if restarts < opts.restarts and _restart(sp, state, opts):
                        # small steps are often a stall of the overbound, not stationarity:
                        # fresh Riccati P, G and proximal weight at the current point
                        restarts += 1
                        rel_prox = opts.prox
                        history = [state.gamma]
                        continue
                    stopped = "stationary"
                    break
        elif rejects >= opts.max_rejects:
            escalate = getattr(step_builder, "escalate", None)
            if escalate is not None and escalate():
                rejects = 0
                rel_prox = opts.prox
                continue
            stopped = "rejects"
            break
    final_norm = iterates[-1].norm
    if not np.isfinite(final_norm):
        final_norm = sp.objective(state.theta) / c
    return LmiPathResult(state.theta.copy(), state.gamma / c, to_user(state.P), final_norm,
                         iterates[0].gamma, tuple(iterates), stopped,
                         time.perf_counter() - t_start, kind)
