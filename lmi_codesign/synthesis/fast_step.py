"""The cheap LMI-path step: ``dP`` restricted to a small subspace, solved by a dedicated method.

Restricting ``dP_j`` to any subspace keeps the convexified step of
:mod:`.convex_concave` an inner approximation of the BRL (a subset of the dense step's feasible
set: every solution still satisfies the exact BRL), so the iteration stays monotone and every
iterate still carries its own ``P``. What changes is the cost: with
``r`` basis matrices per channel, the step is an LMI in ``r + n_theta + 1`` scalars instead of
``n(n+1)/2 + n_theta + 1``, solved by :func:`.small_lmi.solve_small_lmi` at ``O(m N^3)`` per
interior-point iteration (a conic solver would still factor the PSD cone's ``N(N+1)/2``-square block).

The subspace, rebuilt at every step from the current point ``(P_k, theta_k, gamma_k)``:

1. ``P_k`` itself (rescaling the certificate);
2. the *sensitivity* matrices ``E_i = dP/dtheta_i`` and ``E_gamma = dP/dgamma`` of the Riccati
   operator: with ``R(P) = A'P + PA + C'C/g + F Gam F'``, ``F = PB + C'D/g``,
   ``Gam = (g I - D'D/g)^-1`` (the Schur complement of the BRL matrix), ``E_i`` solves the
   Lyapunov equation ``A_c' E + E A_c = -dR/dtheta_i`` with ``A_c = A + B Gam F'``, so that
   ``R(P_k + sum dtheta_i E_i, theta_k + dtheta)`` stays at ``R(P_k, theta_k)`` to first order:
   the direction in which ``P`` must follow a parameter move;
3. a low-rank block ``V S V'`` (``S`` symmetric free) on the span of the state parts of the
   eigenvectors of the BRL matrix closest to singular (the active directions), which lets the
   step re-center ``P`` where the constraint binds.

The basis is orthonormalized (Frobenius inner product) and nearly dependent members dropped.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .affine_lft import AffineLftProblem, Whitened, brl_matrix, g_ratio, step_margin, whiten
from .lmi_iterate import IterState, StepOutcome
from .small_lmi import LmiBlock, solve_small_lmi

__all__ = ["SubspaceStep", "sensitivity_basis", "active_basis"]


def _sym(X: np.ndarray) -> np.ndarray:
    return 0.5 * (X + X.T)


def sensitivity_basis(A, B, C, D, P, gamma, dA, dB, dC, dD) -> list[np.ndarray]:
    """``[E_gamma, E_1, ..., E_m]``: first-order response of ``P`` keeping ``R(P)`` fixed.

    ``dA[i], dB[i], dC[i], dD[i]`` are the closed-loop derivatives along ``theta_i``.
    Members whose Lyapunov solve fails are skipped.
    """
    nw = B.shape[1]
    g = float(gamma)
    F = P @ B + C.T @ D / g
    Gam = np.linalg.inv(g * np.eye(nw) - D.T @ D / g)
    Ac = A + B @ Gam @ F.T
    out = []
    # gamma direction
    dF = -C.T @ D / g**2
    dGam = -Gam @ (np.eye(nw) + D.T @ D / g**2) @ Gam
    rhs = [-C.T @ C / g**2 + dF @ Gam @ F.T + F @ Gam @ dF.T + F @ dGam @ F.T]
    for Ai, Bi, Ci, Di in zip(dA, dB, dC, dD):
        dF = P @ Bi + (Ci.T @ D + C.T @ Di) / g
        dGam = Gam @ ((Di.T @ D + D.T @ Di) / g) @ Gam
        rhs.append(Ai.T @ P + P @ Ai + (Ci.T @ C + C.T @ Ci) / g + dF @ Gam @ F.T
                   + F @ Gam @ dF.T + F @ dGam @ F.T)
    try:
        T, Z = sla.schur(Ac.T, output="complex")
    except (np.linalg.LinAlgError, ValueError):
        return out
    for q in rhs:
        # A_c' E + E A_c = -q  via the Schur form of A_c' (Bartels-Stewart with one factorization)
        try:
            qt = Z.conj().T @ (-_sym(q)) @ Z
            Et = sla.solve_sylvester(T, T.conj().T, qt)
            E = (Z @ Et @ Z.conj().T).real
        except (np.linalg.LinAlgError, ValueError):
            continue
        if np.all(np.isfinite(E)):
            out.append(_sym(E))
    return out


def modal_basis(A: np.ndarray, n_plant: int) -> list[np.ndarray]:
    """Block-diagonal ``P`` directions in the modal coordinates of the plant part of ``A``.

    The plant block ``A[:n_plant, :n_plant]`` is brought to real block-diagonal (modal) form
    ``T^-1 A T`` (real and imaginary parts of its eigenvectors); each 1x1 / 2x2 block gives
    1 / 3 symmetric directions ``T^-T E_blk T^-1``, and the remaining (controller) states a
    full symmetric block.
    """
    n = A.shape[0]
    Ap = A[:n_plant, :n_plant]
    w, V = np.linalg.eig(Ap)
    cols, blocks = [], []
    used = np.zeros(w.size, bool)
    for i in np.argsort(w.imag):
        if used[i]:
            continue
        if abs(w[i].imag) > 1e-12 * max(1.0, abs(w[i])):
            j = int(np.argmin(np.abs(w - w[i].conj()) + used * 1e300 + (np.arange(w.size) == i) * 1e300))
            used[i] = used[j] = True
            blocks.append((len(cols), 2))
            cols += [V[:, i].real, V[:, i].imag]
        else:
            used[i] = True
            blocks.append((len(cols), 1))
            cols.append(V[:, i].real)
    T = np.array(cols).T
    try:
        Tinv = np.linalg.inv(T)
    except np.linalg.LinAlgError:
        return []
    out = []
    for start, size in blocks:
        for a in range(size):
            for b in range(a, size):
                e = np.zeros((n_plant, n_plant))
                e[start + a, start + b] = e[start + b, start + a] = 1.0
                Ep = Tinv.T @ e @ Tinv
                E = np.zeros((n, n))
                E[:n_plant, :n_plant] = Ep
                out.append(E)
    for a in range(n_plant, n):
        for b in range(a, n):
            E = np.zeros((n, n))
            E[a, b] = E[b, a] = 1.0
            out.append(E)
    return out


def active_basis(L: np.ndarray, n: int, rank: int) -> list[np.ndarray]:
    """``V S V'`` basis from the state parts of the ``rank`` top eigenvectors of the BRL ``L``."""
    if rank <= 0:
        return []
    w, U = np.linalg.eigh(_sym(L))
    Vx = U[:n, ::-1][:, :rank]
    Q, R = np.linalg.qr(Vx)
    keep = np.abs(np.diag(R)) > 1e-8 * max(1.0, float(np.max(np.abs(np.diag(R)))))
    Q = Q[:, keep]
    out = []
    r = Q.shape[1]
    for a in range(r):
        for b in range(a, r):
            qa, qb = Q[:, a], Q[:, b]
            out.append(_sym(np.outer(qa, qb)) * (1.0 if a == b else np.sqrt(2.0)))
    return out


def _orthonormal(mats: list[np.ndarray], tol: float = 1e-7) -> list[np.ndarray]:
    """Orthonormal basis (Frobenius) of the span of symmetric matrices, dependent ones dropped.

    Through the Gram matrix of the normalized members (``V = X U diag(s)^-1/2`` over the
    eigenpairs with ``s > tol^2 s_max``): every kept member is an exact combination of the
    inputs, hence symmetric, and the cost is that of a ``k x k`` eigenproblem.
    """
    if not mats:
        return []
    n = mats[0].shape[0]
    X = np.array([M.reshape(-1) / max(np.linalg.norm(M), 1e-300) for M in mats])  # (k, n*n)
    s, U = np.linalg.eigh(X @ X.T)
    keep = s > tol**2 * max(float(s[-1]), 1e-300)
    B = (U[:, keep] / np.sqrt(s[keep])).T @ X
    return [_sym(b.reshape(n, n)) for b in B[::-1]]


def dual_gradient(w: Whitened, Z1: np.ndarray, Z2: np.ndarray, g: float, nw: int
                  ) -> np.ndarray:
    """Gradient of the step Lagrangian with respect to a full symmetric ``dP_w``.

    With the step LMI's dual matrices ``Z1`` (BRL + Young/Schur block) and ``Z2`` (the
    ``P > 0`` block), ``d/dE <Z1, F1(E)> + <Z2, F2(E)>`` for ``dP_w = E`` is
    ``A Z_xx + Z_xx A' + 2 sym(B Z_xw') + 2 sym(B̃ Z_ux) / sqrt(g) - Z2``. At the solution of a
    subspace step it is orthogonal to the subspace; what is left points to the ``dP``
    directions outside it that would lower gamma (column generation).
    """
    n = w.A.shape[0]
    N0 = n + nw + w.C.shape[0]
    nr = w.Bt.shape[1]
    Zxx = Z1[:n, :n]
    Zxw = Z1[:n, n:n + nw]
    Zux = Z1[N0:N0 + nr, :n]
    G = w.A @ Zxx + Zxx @ w.A.T + 2.0 * _sym(w.B @ Zxw.T) + 2.0 * _sym(w.Bt @ Zux) / np.sqrt(g)
    return _sym(G - Z2)


class SubspaceStep:
    """Convexified BRL step with ``dP_j`` in a per-step subspace (module docstring).

    Parameters
    ----------
    problem : AffineLftProblem
        The (scaled) problem.
    margin : float
        Cap on the LMI margin (as in the dense step; the interior-point method returns strictly
        feasible points by construction, so the margin only needs to absorb rounding).
    rank : int
        Number of active eigenvectors in the low-rank block (``rank (rank + 1) / 2`` matrices).
    rounds : int
        Solves per step: after each but the last, the subspace grows by the dual gradient
        :func:`dual_gradient` and the low-rank block of its leading eigenvectors.
    grad_rank : int
        Eigenvectors of the dual gradient added per round (``grad_rank (grad_rank+1)/2``).
    gap_tol : float
        Relative suboptimality of each step problem (times ``gamma_k``).
    tau : float
        Regularization of the ``P_k``-adapted coordinates (:class:`.affine_lft.Whitened`).
    """

    def __init__(self, problem: AffineLftProblem, margin: float = 1e-8, rank: int = 6,
                 rounds: int = 3, grad_rank: int = 4, gap_tol: float = 1e-7,
                 tau: float = 1e-3, modal: bool = False) -> None:
        self.problem = problem
        self.margin = margin
        self.rank = rank
        self.rounds = max(1, int(rounds))
        self.grad_rank = grad_rank
        self.gap_tol = gap_tol
        self.tau = tau
        self.modal = modal
        self._modal = [modal_basis(ch.At, ch.n - ch.n_K) if modal else []
                       for ch in problem.channels]
        self.last_info: dict = {}
        self._memory: list[list[np.ndarray]] = [[] for _ in problem.channels]

    def basis(self, ch, w: Whitened, gamma: float, extra: list[np.ndarray] = ()
              ) -> list[np.ndarray]:
        """The orthonormal subspace (whitened coordinates) for channel ``ch``."""
        dA = [w.Bt @ M @ w.Ct for M in ch.Ms]
        dB = [w.Bt @ M @ w.D21t for M in ch.Ms]
        dC = [ch.D12t @ M @ w.Ct for M in ch.Ms]
        dD = [ch.D12t @ M @ w.D21t for M in ch.Ms]
        mats = [w.P] + list(extra)
        mats += sensitivity_basis(w.A, w.B, w.C, w.D, w.P, gamma, dA, dB, dC, dD)
        mats += active_basis(brl_matrix(w.A, w.B, w.C, w.D, w.P, gamma), w.A.shape[0],
                             self.rank)
        return _orthonormal(mats)

    def _blocks(self, chans, state: IterState):
        """LMI blocks of the step for the current bases; returns (blocks, nx, it, ig)."""
        pr = self.problem
        m = pr.n_theta
        offset = sum(len(c[3]) for c in chans)
        nx = offset + m + 1
        it, ig = offset, offset + m
        blocks = []
        for ch, w, g, E, off in chans:
            n, nw, nz = ch.n, ch.nw, ch.nz
            nr, nc = ch.M0.shape
            N = n + nw + nz
            S = N + 2 * nr
            r = len(E)
            eps = step_margin(w, state.gamma, self.margin)
            sg = np.sqrt(float(g))
            # constant part: BRL at (P_w, theta_k) without the -gamma I terms; Young/Schur
            # blocks after the congruence diag(I, g^-1/2 I, g^1/2 I): -G, -G^-1 -> -I
            F0 = np.zeros((S, S))
            F0[:N, :N] = brl_matrix(w.A, w.B, w.C, w.D, w.P, 0.0)
            F0[N:, N:] = -np.eye(2 * nr)
            F0 += eps * np.eye(S)
            Fs = np.zeros((r + m + 1, S, S))
            for l, El in enumerate(E):
                X = El @ w.A
                Fl = Fs[l]
                Fl[:n, :n] = X + X.T
                Fl[:n, n:n + nw] = El @ w.B
                Fl[n:n + nw, :n] = (El @ w.B).T
                U = w.Bt.T @ El / sg  # (nr, n)
                Fl[N:N + nr, :n] = U
                Fl[:n, N:N + nr] = U.T
            V = np.hstack([w.Ct, w.D21t, np.zeros((nc, nz))])  # (nc, N)
            PBt = w.P @ w.Bt
            for i, Mi in enumerate(ch.Ms):
                Fi = Fs[r + i]
                X = PBt @ Mi @ w.Ct
                Fi[:n, :n] = X + X.T
                Y = PBt @ Mi @ w.D21t
                Fi[:n, n:n + nw] = Y
                Fi[n:n + nw, :n] = Y.T
                dC = ch.D12t @ Mi @ w.Ct
                dD = ch.D12t @ Mi @ w.D21t
                Fi[n + nw:N, :n] = dC
                Fi[:n, n + nw:N] = dC.T
                Fi[n + nw:N, n:n + nw] = dD
                Fi[n:n + nw, n + nw:N] = dD.T
                Wi = sg * (Mi @ V)  # (nr, N)
                Fi[N + nr:, :N] = Wi
                Fi[:N, N + nr:] = Wi.T
            Fs[r + m][n:N, n:N] = -np.eye(nw + nz)
            idx = np.concatenate([np.arange(off, off + r), np.arange(it, it + m + 1)])
            blocks.append(LmiBlock(F0, Fs, idx))
            # P_w + dP_w >= eps I
            Pb = np.array([-El for El in E]) if r else np.zeros((0, n, n))
            blocks.append(LmiBlock(-w.P + eps * np.eye(n), Pb, np.arange(off, off + r)))
        return blocks, nx, it, ig

    def solve(self, state: IterState) -> StepOutcome:
        pr = self.problem
        m = pr.n_theta
        ws = [whiten(ch, ch.K(state.theta), P, self.tau) for ch, P in zip(pr.channels, state.P)]
        extras: list[list[np.ndarray]] = []
        for j, w in enumerate(ws):
            Rinv = np.linalg.inv(w.R)
            extras.append([Rinv @ M @ Rinv for M in self._memory[j] + self._modal[j]])
        iters = 0
        res = None
        for rnd in range(self.rounds):
            chans, offset = [], 0
            for j, (ch, w, g) in enumerate(zip(pr.channels, ws, state.g)):
                E = self.basis(ch, w, state.gamma, extras[j])
                chans.append((ch, w, g, E, offset))
                offset += len(E)
            blocks, nx, it, ig = self._blocks(chans, state)
            c = np.zeros(nx)
            c[ig] = 1.0
            Q = np.zeros((nx, nx))
            Q[np.arange(it, ig), np.arange(it, ig)] = 2.0 * state.rho
            lo = np.full(nx, -np.inf)
            hi = np.full(nx, np.inf)
            lo[it:ig] = pr.lower - state.theta
            hi[it:ig] = pr.upper - state.theta
            x0 = np.zeros(nx)
            x0[ig] = state.gamma
            # parameters sitting on a bound start a hair inside it
            span = np.where(np.isfinite(hi[it:ig] - lo[it:ig]), hi[it:ig] - lo[it:ig], 1.0)
            x0[it:ig] = np.where(lo[it:ig] >= 0, 1e-10 * span,
                                 np.where(hi[it:ig] <= 0, -1e-10 * span, 0.0))
            trial = solve_small_lmi(c, Q, blocks, x0, lo, hi,
                                    gap_tol=self.gap_tol * state.gamma)
            iters += trial.iterations
            if trial.status != "optimal":
                break
            res = (trial, chans, it, ig)
            if rnd + 1 < self.rounds:
                for j, (ch, w, g, E, off) in enumerate(chans):
                    G = dual_gradient(w, trial.Z[2 * j], trial.Z[2 * j + 1], g, ch.nw)
                    ev, U = np.linalg.eigh(G)
                    order = np.argsort(-np.abs(ev))[:self.grad_rank]
                    new = [G]
                    for a_i, a in enumerate(order):
                        for b in order[a_i:]:
                            new.append(_sym(np.outer(U[:, a], U[:, b])))
                    extras[j] = extras[j] + new
        self.last_info = {"ipm_iterations": iters,
                          "basis": [len(cc[3]) for cc in res[1]] if res else []}
        if res is None:
            return StepOutcome(False, trial.status, info=dict(self.last_info))
        trial, chans, it, ig = res
        x = trial.x
        dth = x[it:ig]
        Ps, ratios = [], []
        for j, (ch, w, g, E, off) in enumerate(chans):
            dPw = sum((x[off + l] * El for l, El in enumerate(E)), np.zeros_like(w.P))
            P_new = w.unwhiten(dPw)
            Ps.append(P_new)
            ratios.append(g_ratio(ch, w, dPw, dth))
            self._memory[j] = [P_new - state.P[j]]
        info = dict(self.last_info)
        info["g_ratio"] = ratios
        return StepOutcome(True, "optimal", state.theta + dth, Ps, float(x[ig]), info)
