"""LMI blocks with a Lyapunov-structured symmetric unknown, and the block-arrow Schur solve.

The step LMI of the LMI path (:mod:`.lmi_step`) depends on each channel's ``dP`` (a symmetric
``n x n`` unknown, ``n (n + 1) / 2`` coefficients) only through

.. math::

    \\mathcal L(X) = J^T X G + G^T X J, \\qquad J = [I_n\\; 0] \\in \\mathbb R^{n \\times N},

with ``G`` a fixed ``n x N`` matrix (``G = [A, B, 0, B̃ / sqrt(g), 0]`` for the bounded-real
block, ``J = I``, ``G = -I / 2`` for ``P + dP > 0``). Stored as ``n (n + 1) / 2`` dense
``N x N`` coefficient matrices, one interior-point iteration costs ``O(n^2 N^3 + n^4 N^2)`` per
block to form the Schur complement (:meth:`.small_lmi.LmiBlock.congruence_gram`). With the
structure kept, the ``dP``-``dP`` part of the Schur complement

.. math::

    \\mathrm{tr}(\\mathcal L(X) W \\mathcal L(Y) Z)
    = \\sum_{t=1}^{4} \\mathrm{tr}(X A_t Y B_t),

(``W = S^{-1}``, ``Z`` the dual; ``A_t, B_t`` products of ``G, J, W, Z`` of size ``n x n``) is a
sum of four Kronecker products, ``O(n^4)`` to form: the classical device of Lyapunov-structured
interior-point methods (Vandenberghe, Balakrishnan, Wallin, Hansson & Roh, "Interior-point
algorithms for semidefinite programming problems derived from the KYP lemma", in *Positive
Polynomials in Control*, LNCIS 312, Springer 2005). Since each channel's ``dP`` appears in its
own blocks only, the Schur complement is block-arrow (one diagonal block per channel, coupled
through the few shared unknowns ``dtheta, gamma``) and :class:`ArrowSchur` solves it by block
elimination: ``sum_j r_j^3`` instead of ``(sum_j r_j)^3``.

The symmetric basis is that of :func:`.lmi_step.symmetric_basis` (``e_a e_a'`` and
``(e_a e_b' + e_b e_a') / sqrt(2)``, upper-triangle order), so the structured and the dense
forms of a block are the same LMI.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ...errors import InternalError
from ...tolerances import TINY
from ..tolerances import IPM_SCHUR_REG

__all__ = ["LyapunovBlock", "ArrowSchur"]


def _sym_index(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(p, q, w, val)`` of the symmetric basis: ``E_a = w_a (e_p e_q' + e_q e_p')``,
    ``val_a`` the value of its ``(p, q)`` entry."""
    p, q = np.triu_indices(n)
    diag = p == q
    w = np.where(diag, 0.5, np.sqrt(0.5))
    val = np.where(diag, 1.0, np.sqrt(0.5))
    return p, q, w, val


class LyapunovBlock:
    """``F(x) = F0 + L(X(x_P)) + sum_i x_d[i] Fd[i] <= 0`` with ``L(X) = J'XG + G'XJ``.

    The interface is that of :class:`.small_lmi.LmiBlock` (``size``, ``idx``, ``apply``,
    ``adjoint``, ``schur_gram``, ``coef_norms``).

    Parameters
    ----------
    F0 : numpy.ndarray
        Constant part, ``N x N``.
    G : numpy.ndarray
        ``n x N``; ``J = [I_n, 0]`` (the first ``n`` rows and columns carry ``X``).
    Fd : numpy.ndarray
        Dense coefficients, shape ``(k, N, N)``.
    idx : numpy.ndarray
        Variables of the block: the ``n (n + 1) / 2`` coefficients of ``X`` in the symmetric
        basis, then the ``k`` dense ones.
    """

    def __init__(self, F0: np.ndarray, G: np.ndarray, Fd: np.ndarray, idx: np.ndarray) -> None:
        self.F0 = np.asarray(F0, float)
        self.G = np.asarray(G, float)
        self.n = self.G.shape[0]
        N = self.F0.shape[0]
        self.Fd = np.asarray(Fd, float).reshape((-1, N, N))
        self.idx = np.asarray(idx, int)
        self.p, self.q, self.w, self.val = _sym_index(self.n)
        self.r = self.p.size
        if self.idx.size != self.r + self.Fd.shape[0] or self.G.shape[1] != N:
            raise InternalError(f"LyapunovBlock: {self.idx.size} variables for {self.r} + "
                                f"{self.Fd.shape[0]} coefficients, G {self.G.shape}, N = {N}")
        self._flat = np.ascontiguousarray(self.Fd.reshape(self.Fd.shape[0], N * N))

    @property
    def size(self) -> int:
        return self.F0.shape[0]

    def _unpack(self, xp: np.ndarray) -> np.ndarray:
        X = np.zeros((self.n, self.n))
        v = xp * self.val
        X[self.p, self.q] = v
        X[self.q, self.p] = v
        return X

    def _pack(self, Y: np.ndarray) -> np.ndarray:
        """``[tr(E_a Y)]_a`` (``Y`` need not be symmetric)."""
        return self.w * (Y[self.p, self.q] + Y[self.q, self.p])

    def apply(self, x: np.ndarray) -> np.ndarray:
        """``L(X) + sum_i x_d[i] Fd[i]`` at the block's variables of ``x``."""
        xb = x[self.idx]
        N, n = self.size, self.n
        F = (xb[self.r:] @ self._flat).reshape(N, N) if self._flat.shape[0] else np.zeros((N, N))
        XG = self._unpack(xb[:self.r]) @ self.G
        F[:n, :] += XG
        F[:, :n] += XG.T
        return F

    def adjoint(self, Z: np.ndarray) -> np.ndarray:
        """``[tr(F_i Z)]_i`` for symmetric ``Z`` (the ``X`` coefficients first)."""
        H = self.G @ Z[:, :self.n]
        return np.concatenate([2.0 * self._pack(H), self._flat @ Z.reshape(-1)])

    def coef_norms(self) -> np.ndarray:
        """Frobenius norms of the coefficient matrices (``||L(E_a)||`` in closed form)."""
        G, p, q, w = self.G, self.p, self.q, self.w
        rows = np.einsum("ij,ij->i", G, G)
        G1 = G[:, :self.n]
        eg = w**2 * (rows[p] + rows[q] + 2.0 * (p == q) * rows[p])
        tr = w**2 * (G1[q, p]**2 + G1[p, q]**2 + 2.0 * G1[p, p] * G1[q, q])
        fp = np.sqrt(np.maximum(2.0 * eg + 2.0 * tr, 0.0))
        fd = np.sqrt(np.einsum("kij,kij->k", self.Fd, self.Fd))
        return np.concatenate([fp, fd])

    def schur_gram(self, L: np.ndarray, Rz: np.ndarray) -> np.ndarray:
        """``[tr(F_i S^-1 F_j Z)]_ij`` with ``S = L L'``, ``Z = Rz Rz'``."""
        n, r = self.n, self.r
        Li = sla.lapack.dtrtri(L, lower=1)[0]
        Li = np.tril(Li)
        W = Li.T @ Li
        Z = Rz @ Rz.T
        G = self.G
        GW, GZ = G @ W, G @ Z
        a1, b1 = GW[:, :n], GZ[:, :n]
        # tr(X A Y B) = sum X_ij A_jk Y_kl B_li, and X = E_a = w_a (e_p e_q' + e_q e_p'):
        # row a of the Kronecker sum is w_a sum_t (A_t[q_a, k] B_t[l, p_a] + A_t[p_a, k]
        # B_t[l, q_a]), one batched product over the eight (t, p/q) terms
        As = np.stack([a1, GW @ G.T, W[:n, :n], a1.T])
        Bt = np.stack([b1.T, Z[:n, :n], GZ @ G.T, b1])      # B_t transposed: [t, i, l]
        p, q = self.p, self.q
        Aq = np.concatenate([As[:, q, :], As[:, p, :]]).transpose(1, 2, 0)     # (r, n, 8)
        Bp = np.concatenate([Bt[:, p, :], Bt[:, q, :]]).transpose(1, 0, 2)     # (r, 8, n)
        Kr = (Aq @ Bp).reshape(r, n * n) * self.w[:, None]
        pq, qp = p * n + q, q * n + p
        k = self.Fd.shape[0]
        M = np.empty((r + k, r + k))
        M[:r, :r] = (Kr[:, pq] + Kr[:, qp]) * self.w[None, :]
        if k:
            # cross terms tr(L(E_a) W F_i Z) = tr(E_a (G W F_i Z J' + J W F_i Z G'))
            H = GW @ self.Fd @ Z[:, :n] + W[:n, :] @ self.Fd @ GZ.T     # (k, n, n)
            C = self.w[None, :] * (H[:, self.p, self.q] + H[:, self.q, self.p])
            M[:r, r:] = C.T
            M[r:, :r] = C
            N = self.size
            Y = (self.Fd.reshape(k * N, N) @ Rz).reshape(k, N, N)
            Gd = Li @ Y.transpose(1, 0, 2).reshape(N, k * N)
            Gd = Gd.reshape(N, k, N).transpose(1, 0, 2).reshape(k, N * N)
            M[r:, r:] = Gd @ Gd.T
        return 0.5 * (M + M.T)


class ArrowSchur:
    """A symmetric matrix with disjoint variable groups coupled only through shared variables.

    ``M = [[D_1, ..., C_1], ..., [C_1', ..., M_ss]]``: one dense diagonal block ``D_g`` per
    group (no entry between two groups), the coupling ``C_g`` with the shared variables (those
    in no group) and their block ``M_ss``. Assembled by :meth:`add`; :meth:`solver` factors it
    by block elimination (Jacobi scaled, regularized like :func:`.small_lmi._schur_solver`,
    two steps of iterative refinement).
    """

    def __init__(self, nx: int, groups) -> None:
        self.nx = int(nx)
        self.groups = [np.asarray(g, int) for g in groups]
        owner = np.full(self.nx, -1)
        local = np.zeros(self.nx, int)
        for gi, g in enumerate(self.groups):
            if np.any(owner[g] >= 0):
                raise InternalError("ArrowSchur: groups overlap")
            owner[g] = gi
            local[g] = np.arange(g.size)
        self.shared = np.flatnonzero(owner < 0)
        local[self.shared] = np.arange(self.shared.size)
        self.owner, self.local = owner, local
        s = self.shared.size
        self.D = [np.zeros((g.size, g.size)) for g in self.groups]
        self.C = [np.zeros((g.size, s)) for g in self.groups]
        self.Mss = np.zeros((s, s))

    def add(self, idx: np.ndarray, M: np.ndarray) -> None:
        """``M_full[ix(idx, idx)] += M``; ``idx`` may touch one group and the shared ones."""
        idx = np.asarray(idx, int)
        own = self.owner[idx]
        g0 = own[0] if idx.size else -1
        if g0 >= 0 and self._leads(idx, own, g0):
            # the usual layout (the whole group first, then shared ones): slices, no gather
            r = self.groups[g0].size
            ls = self.local[idx[r:]]
            self.D[g0] += M[:r, :r]
            if ls.size:
                self.C[g0][:, ls] += M[:r, r:]
                self.Mss[np.ix_(ls, ls)] += M[r:, r:]
            return
        ps = np.flatnonzero(own < 0)
        pg = np.flatnonzero(own >= 0)
        ls = self.local[idx[ps]]
        self.Mss[np.ix_(ls, ls)] += M[np.ix_(ps, ps)]
        if pg.size:
            g = own[pg]
            if np.any(g != g[0]):
                raise InternalError("ArrowSchur: a block couples two groups")
            lg = self.local[idx[pg]]
            self.D[g[0]][np.ix_(lg, lg)] += M[np.ix_(pg, pg)]
            self.C[g[0]][np.ix_(lg, ls)] += M[np.ix_(pg, ps)]

    def _leads(self, idx: np.ndarray, own: np.ndarray, g0: int) -> bool:
        """Whether ``idx`` starts with group ``g0`` in order and holds only shared ones after."""
        g = self.groups[g0]
        r = g.size
        return bool(idx.size >= r and np.array_equal(idx[:r], g) and np.all(own[r:] < 0))

    def add_diag(self, idx: np.ndarray, v: np.ndarray) -> None:
        """``M_full[i, i] += v`` for ``i`` in ``idx``."""
        idx = np.asarray(idx, int)
        for i, vi in zip(idx, np.asarray(v, float)):
            gi, li = self.owner[i], self.local[i]
            if gi < 0:
                self.Mss[li, li] += vi
            else:
                self.D[gi][li, li] += vi

    def diag(self) -> np.ndarray:
        d = np.zeros(self.nx)
        d[self.shared] = np.diag(self.Mss)
        for g, D in zip(self.groups, self.D):
            d[g] = np.diag(D)
        return d

    def matvec(self, x: np.ndarray) -> np.ndarray:
        y = np.zeros(self.nx)
        xs = x[self.shared]
        ys = self.Mss @ xs
        for g, D, C in zip(self.groups, self.D, self.C):
            y[g] = D @ x[g] + C @ xs
            ys += C.T @ x[g]
        y[self.shared] = ys
        return y

    def _factor(self, d: np.ndarray, reg: float):
        """Block factorization of ``diag(d)^-1 M diag(d)^-1 + reg I``; None when it fails."""
        ds = d[self.shared]
        Sc = self.Mss / ds[:, None] / ds[None, :] + reg * np.eye(ds.size)
        fac = []
        for g, D, C in zip(self.groups, self.D, self.C):
            dg = d[g]
            try:
                cf = sla.cho_factor(D / dg[:, None] / dg[None, :] + reg * np.eye(g.size),
                                    check_finite=False)
            except (np.linalg.LinAlgError, ValueError):
                return None
            Cs = C / dg[:, None] / ds[None, :]
            Y = sla.cho_solve(cf, Cs, check_finite=False)
            Sc -= Cs.T @ Y
            fac.append((cf, Y, Cs))
        try:
            cs = sla.cho_factor(0.5 * (Sc + Sc.T), check_finite=False) if ds.size else None
        except (np.linalg.LinAlgError, ValueError):
            return None
        return fac, cs

    def solver(self):
        """A solver ``r -> M^-1 r`` (see the class docstring)."""
        d = np.sqrt(np.maximum(self.diag(), TINY))
        reg = IPM_SCHUR_REG * self.nx
        out = None
        for _ in range(6):
            out = self._factor(d, reg)
            if out is not None:
                break
            reg *= 100.0
        if out is None:
            return None
        fac, cs = out
        sh = self.shared

        def solve_scaled(rs: np.ndarray) -> np.ndarray:
            x = np.zeros(self.nx)
            t = [sla.cho_solve(cf, rs[g], check_finite=False)
                 for g, (cf, _, _) in zip(self.groups, fac)]
            rhs = rs[sh].copy()
            for (_, _, Cs), ti in zip(fac, t):
                rhs -= Cs.T @ ti
            xs = sla.cho_solve(cs, rhs, check_finite=False) if sh.size else np.zeros(0)
            x[sh] = xs
            for g, (_, Y, _), ti in zip(self.groups, fac, t):
                x[g] = ti - Y @ xs
            return x

        def solve(r: np.ndarray) -> np.ndarray:
            x = solve_scaled(r / d) / d
            for _ in range(2):
                x = x + solve_scaled((r - self.matvec(x)) / d) / d
            return x

        return solve
