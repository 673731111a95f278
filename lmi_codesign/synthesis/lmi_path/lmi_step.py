"""The convexified bounded-real step of the LMI path with a full ``dP`` per channel.

The step LMI of :mod:`.convex_concave` (the inner approximation of the BRL by convex
overbounding) in the ``P_k``-whitened coordinates of :func:`.affine_lft.whiten`, in two
implementations that solve the same problem:

* :class:`HkmStep` (the default) -- the unknowns ``(svec dP_j, dtheta, gamma)`` enter a few
  dense LMI blocks (one ``(n + n_w + n_z + 2 n_r)``-square block and the ``P > 0`` block per
  channel), solved by the primal-dual interior-point method of :mod:`.small_lmi`, whose
  Schur-complement iteration costs ``O(m N^3 + m^2 N^2)`` for ``m`` unknowns and ``N``-square
  blocks. A general conic solver factors the scaling block of each PSD cone, of size
  ``N (N + 1) / 2``, which costs ``O(N^6)``: measured per step (one core), 0.05 s against
  0.4 s at ``n = 10``, 1.2 s against 3.0 s at ``n = 30`` (``benchmarks/bench_lmi_path.py``);
* :class:`DenseStep` -- the same LMI written with cvxpy Parameters (DPP, compiled once) and
  solved by Clarabel: the reference formulation and the fallback when the interior-point
  method does not reach optimality.

Both return a :class:`.lmi_iterate.StepOutcome`; the driver verifies every step with the exact
BRL before accepting it.
"""

from __future__ import annotations

import numpy as np


from ._status import solve_problem
from .affine_lft import AffineLftProblem, brl_matrix, g_ratio, step_margin, whiten
from .lmi_iterate import IterState, StepOutcome
from .lyapunov_block import LyapunovBlock
from .small_lmi import LmiBlock, solve_small_lmi
from ..tolerances import BOUND_INSET, HKM_STEP_GAP_TOL, LMI_MARGIN, WHITEN_TAU

__all__ = ["symmetric_basis", "step_blocks", "solve_step", "HkmStep", "DenseStep",
           "STRUCTURED_ABOVE", "STRUCTURED_MIN_ORDER"]

#: ``dP`` unknowns (all channels) above which :class:`HkmStep` uses the Lyapunov-structured
#: blocks and the block-arrow Schur solve by default. Measured CPU per step, dense / structured
#: (``benchmarks/bench_lmi_path.py structured``, modal plants with an order-2 controller, one
#: channel): 0.78 at 6 closed-loop states, 1.18 at 10, 1.67 at 16, 2.7 at 20, 2.9 at 30, 2.4 at
#: 40 (ELMO III, one binding channel of 23 states: 1.9); 100 unknowns is a channel of 13 states.
#: The two forms are the same LMI: the steps agree to about 1e-6 (relative), not to the last
#: digit.
STRUCTURED_ABOVE = 100
#: Channels of fewer closed-loop states keep the dense form inside a structured step (their
#: Lyapunov form costs more than it saves).
STRUCTURED_MIN_ORDER = 10


def symmetric_basis(n: int) -> np.ndarray:
    """Orthonormal (Frobenius) basis of the symmetric ``n x n`` matrices, shape
    ``(n (n + 1) / 2, n, n)``: ``e_a e_a'`` and ``(e_a e_b' + e_b e_a') / sqrt(2)``."""
    a, b = np.triu_indices(n)
    E = np.zeros((a.size, n, n))
    k = np.arange(a.size)
    val = np.where(a == b, 1.0, np.sqrt(0.5))
    E[k, a, b] = val
    E[k, b, a] = val
    return E


def step_blocks(problem: AffineLftProblem, chans, gamma: float, margin: float,
                structured: bool = False):
    """LMI blocks of the step with ``dP_w`` in the span of given bases.

    ``chans`` lists ``(ch, w, g, E, offset)`` per channel: the channel, its whitened data
    (:class:`.affine_lft.Whitened`), the Young weight ``g``, the basis ``E`` (shape
    ``(r, n, n)``) and the offset of its coefficients in the unknown vector. Returns
    ``(blocks, nx, it, ig)``: the :class:`.small_lmi.LmiBlock` list (the step LMI and
    ``P_w + dP_w >= eps I`` per channel), the number of unknowns and the offsets of ``dtheta``
    and ``gamma``. With ``structured`` (each ``E`` then the full symmetric basis), the ``dP``
    part of every block is a :class:`.lyapunov_block.LyapunovBlock` (the same LMI, its Schur
    complement formed in ``O(n^4)``); a channel with a smaller basis, or of fewer than
    :data:`STRUCTURED_MIN_ORDER` states, keeps the dense form.
    """
    m = problem.n_theta
    offset = sum(len(c[3]) for c in chans)
    nx = offset + m + 1
    it, ig = offset, offset + m
    blocks = []
    for ch, w, g, E, off in chans:
        n, nw, nz = ch.n, ch.nw, ch.nz
        nr, nc = ch.M0.shape
        N = n + nw + nz
        S = N + 2 * nr
        E = np.asarray(E, float).reshape((len(E), n, n))
        r = E.shape[0]
        eps = step_margin(w, gamma, margin)
        sg = np.sqrt(float(g))
        # constant part: BRL at (P_w, theta_k) without the -gamma I terms; Young/Schur
        # blocks after the congruence diag(I, g^-1/2 I, g^1/2 I): -G, -G^-1 -> -I
        F0 = np.zeros((S, S))
        F0[:N, :N] = brl_matrix(w.A, w.B, w.C, w.D, w.P, 0.0)
        F0[N:, N:] = -np.eye(2 * nr)
        F0 += eps * np.eye(S)
        full = bool(structured and n >= STRUCTURED_MIN_ORDER and r == n * (n + 1) // 2)
        r0 = 0 if full else r               # dense dP coefficients stored
        Fs = np.zeros((r0 + m + 1, S, S))
        if r0:
            X = E @ w.A
            Fs[:r, :n, :n] = X + X.transpose(0, 2, 1)
            EB = E @ w.B
            Fs[:r, :n, n:n + nw] = EB
            Fs[:r, n:n + nw, :n] = EB.transpose(0, 2, 1)
            U = (w.Bt.T @ E) / sg                       # (r, nr, n)
            Fs[:r, N:N + nr, :n] = U
            Fs[:r, :n, N:N + nr] = U.transpose(0, 2, 1)
        V = np.hstack([w.Ct, w.D21t, np.zeros((nc, nz))])  # (nc, N)
        PBt = w.P @ w.Bt
        Ms = ch.Ms
        X = PBt @ Ms @ w.Ct                                  # (m, n, n)
        Fi = Fs[r0:r0 + m]
        Fi[:, :n, :n] = X + X.transpose(0, 2, 1)
        Y = PBt @ Ms @ w.D21t
        Fi[:, :n, n:n + nw] = Y
        Fi[:, n:n + nw, :n] = Y.transpose(0, 2, 1)
        dC = ch.D12t @ Ms @ w.Ct
        dD = ch.D12t @ Ms @ w.D21t
        Fi[:, n + nw:N, :n] = dC
        Fi[:, :n, n + nw:N] = dC.transpose(0, 2, 1)
        Fi[:, n + nw:N, n:n + nw] = dD
        Fi[:, n:n + nw, n + nw:N] = dD.transpose(0, 2, 1)
        W = sg * (Ms @ V)                                    # (m, nr, N)
        Fi[:, N + nr:, :N] = W
        Fi[:, :N, N + nr:] = W.transpose(0, 2, 1)
        Fs[r0 + m][n:N, n:N] = -np.eye(nw + nz)
        idx = np.concatenate([np.arange(off, off + r), np.arange(it, it + m + 1)])
        if full:
            # L(X) = J'XG + G'XJ carries every dP coefficient of the rows filled above
            G = np.hstack([w.A, w.B, np.zeros((n, nz)), w.Bt / sg, np.zeros((n, nr))])
            blocks.append(LyapunovBlock(F0, G, Fs, idx))
            blocks.append(LyapunovBlock(-w.P + eps * np.eye(n), -0.5 * np.eye(n),
                                        np.zeros((0, n, n)), np.arange(off, off + r)))
            continue
        blocks.append(LmiBlock(F0, Fs, idx))
        if n:       # P_w + dP_w >= eps I (a static channel has no P)
            blocks.append(LmiBlock(-w.P + eps * np.eye(n), -E, np.arange(off, off + r)))
    return blocks, nx, it, ig


def solve_step(problem: AffineLftProblem, state: IterState, ws, bases, margin: float,
               gap_tol: float, structured: bool = False):
    """Solve the step LMI with ``dP_w`` in the given bases (interior point, :mod:`.small_lmi`).

    With ``structured`` (full symmetric bases), the Lyapunov-structured blocks and the
    block-arrow Schur solve of :mod:`.lyapunov_block`. Returns ``(result, chans, it, ig)``;
    ``result.status == "optimal"`` on success.
    """
    chans, offset = [], 0
    for ch, w, g, E in zip(problem.channels, ws, state.g, bases):
        chans.append((ch, w, g, E, offset))
        offset += len(E)
    blocks, nx, it, ig = step_blocks(problem, chans, state.gamma, margin, structured)
    groups = [np.arange(o, o + len(E)) for _, _, _, E, o in chans if len(E)] \
        if structured else None
    c = np.zeros(nx)
    c[ig] = 1.0
    Q = np.zeros((nx, nx))
    Q[np.arange(it, ig), np.arange(it, ig)] = 2.0 * state.rho
    lo = np.full(nx, -np.inf)
    hi = np.full(nx, np.inf)
    pinned = problem.lower >= problem.upper      # held parameters: no coefficient, and the
    lo[it:ig] = np.where(pinned, -np.inf, problem.lower - state.theta)   # proximal term
    hi[it:ig] = np.where(pinned, np.inf, problem.upper - state.theta)    # keeps them at 0
    x0 = np.zeros(nx)
    x0[ig] = state.gamma
    # parameters sitting on a bound start a hair inside it
    span = np.where(np.isfinite(hi[it:ig] - lo[it:ig]), hi[it:ig] - lo[it:ig], 1.0)
    x0[it:ig] = np.where(lo[it:ig] >= 0, BOUND_INSET * span,
                         np.where(hi[it:ig] <= 0, -BOUND_INSET * span, 0.0))
    res = solve_small_lmi(c, Q, blocks, x0, lo, hi, gap_tol=gap_tol, groups=groups)
    return res, chans, it, ig


class HkmStep:
    """The dense convexified step solved by the interior-point method of :mod:`.small_lmi`.

    Parameters
    ----------
    problem : AffineLftProblem
        The (scaled) problem.
    margin : float
        Cap on the LMI margin (as in :class:`DenseStep`).
    tau : float
        Regularization of the ``P_k``-adapted coordinates (:class:`.affine_lft.Whitened`).
    gap_tol : float
        Relative suboptimality of each step problem (times ``gamma_k``).
    fallback : bool
        Solve with :class:`DenseStep` (cvxpy + Clarabel) when the interior-point method returns
        no usable point (infeasible start, a failed factorization, or no decrease of gamma;
        counted in :attr:`fallbacks`). A strictly feasible point that lowers gamma is used
        even when the method stopped before its dual tolerance ("dual_stalled", "max_iter").
    structured : bool or None
        Solve with the Lyapunov-structured blocks and the block-arrow Schur solve
        (:mod:`.lyapunov_block`; the same LMI, far cheaper for many states or channels).
        None: when the ``dP`` unknowns exceed :data:`STRUCTURED_ABOVE`. The structured step
        has no Clarabel fallback (at the sizes it is chosen for, the cvxpy form costs minutes).
    """

    def __init__(self, problem: AffineLftProblem, margin: float = LMI_MARGIN,
                 tau: float = WHITEN_TAU, gap_tol: float = HKM_STEP_GAP_TOL,
                 fallback: bool = True, structured: bool | None = None) -> None:
        self.problem = problem
        n_dp = sum(ch.n * (ch.n + 1) // 2 for ch in problem.channels)
        self.structured = bool(n_dp > STRUCTURED_ABOVE if structured is None else structured)
        self.margin = margin
        self.tau = tau
        self.gap_tol = gap_tol
        self.fallback = fallback
        self.fallbacks = 0
        self._bases = [symmetric_basis(ch.n) for ch in problem.channels]
        self._dense: DenseStep | None = None
        self.last_info: dict = {}

    def solve(self, state: IterState) -> StepOutcome:
        pr = self.problem
        ws = [whiten(ch, ch.K(state.theta), P, self.tau) for ch, P in zip(pr.channels, state.P)]
        res, chans, it, ig = solve_step(pr, state, ws, self._bases, self.margin,
                                        self.gap_tol * state.gamma, self.structured)
        self.last_info = {"ipm_iterations": res.iterations, "solver": "hkm",
                          "ipm_status": res.status}
        usable = res.status in ("optimal", "dual_stalled", "max_iter", "stalled") and \
            np.all(np.isfinite(res.x)) and res.x[ig] < state.gamma
        if not usable:
            if not self.fallback or self.structured:
                return StepOutcome(False, res.status, info=dict(self.last_info))
            if self._dense is None:
                self._dense = DenseStep(pr, self.margin, "CLARABEL", self.tau)
            self.fallbacks += 1
            out = self._dense.solve(state)
            info = dict(out.info)
            info.update(solver="clarabel (fallback)", hkm_status=res.status)
            return StepOutcome(out.ok, out.status, out.theta, out.P, out.gamma, info)
        x = res.x
        dth = x[it:ig]
        Ps, ratios = [], []
        for ch, w, g, E, off in chans:
            dPw = np.tensordot(x[off:off + len(E)], E, axes=1)
            Ps.append(w.unwhiten(dPw))
            ratios.append(g_ratio(ch, w, dPw, dth))
        info = dict(self.last_info)
        info["g_ratio"] = ratios
        # the interior-point iterate is strictly feasible whatever its status: a suboptimal
        # one only makes less progress (the driver verifies every step with the exact BRL)
        return StepOutcome(True, res.status, state.theta + dth, Ps, float(x[ig]), info)


# ====================================================================== cvxpy form
class DenseStep:
    """The convexified BRL step with a full ``dP`` per channel through cvxpy (Clarabel).

    Built once per problem with cvxpy Parameters; the problem is DPP (checked at build time,
    see :attr:`is_dpp`), so later solves skip most of the canonicalization. Each solve works in
    the ``P_k``-whitened coordinates of :func:`whiten`.
    """

    def __init__(self, problem: AffineLftProblem, margin: float = LMI_MARGIN,
                 solver: str = "CLARABEL", tau: float = WHITEN_TAU) -> None:
        # cvxpy only for this fallback: a tuning run that never needs it does not import it
        import cvxpy as cp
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
            if n == 0:      # a static channel: ||D_cl|| < gamma, no P
                D = cp.Parameter((nz, nw))
                L23 = D.T + (ch.D12t @ dK @ ch.D21t).T
                Lmat = cp.bmat([[-self.gamma * np.eye(nw), L23],
                                [L23.T, -self.gamma * np.eye(nz)]])
                eps = cp.Parameter(nonneg=True)
                cons.append(0.5 * (Lmat + Lmat.T) + eps * np.eye(nw + nz) << 0)
                self.ch_vars.append(None)
                self.ch_pars.append({"D": D, "eps": eps, "static": True})
                continue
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
            if par.get("static"):
                par["D"].value = w.D
                par["eps"].value = step_margin(w, state.gamma, self.margin)
                continue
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
        dPs = [np.zeros((0, 0)) if v is None else np.asarray(v.value, float)
               for v in self.ch_vars]
        gam = float(self.gamma.value)
        if not (np.all(np.isfinite(dth)) and np.isfinite(gam)
                and all(np.all(np.isfinite(d)) for d in dPs)):
            return StepOutcome(False, "non_finite")
        Ps = [w.unwhiten(d) for w, d in zip(ws, dPs)]
        return StepOutcome(True, status, state.theta + dth, Ps, gam,
                           {"g_ratio": [g_ratio(ch, w, d, dth)
                                        for ch, w, d in zip(pr.channels, ws, dPs)]})
