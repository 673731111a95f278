"""The exact check of a full-order infeasibility (Farkas) certificate: numpy and flint only.

Elimination LMIs (Gahinet & Apkarian, IJRNC 4(4) 1994, Thm 4.3; Iwasaki & Skelton,
Automatica 30(8) 1994): a controller of any order with ``||T||_inf < g`` exists only if there
are symmetric ``R, S`` with

* ``F1(R) = W1^T M1(R) W1 < 0``, ``W1 = diag(N12, I_w)``, ``N12`` spanning
  ``null([B2^T, D12^T])``;
* ``F2(S) = W2^T M2(S) W2 < 0``, ``W2 = diag(N21, I_z)``, ``N21`` spanning
  ``null([C2, D21])``;
* ``G(R, S) = [R I; I S] >= 0``.

Columns that lie in the null spaces but span only part of them give weaker conditions
(``T^T F1 T <= 0`` for any ``T``), so the check below only needs ``[B2^T D12^T] N12 = 0`` and
``[C2 D21] N21 = 0`` *exactly*; it does not need a full basis.

Sign conventions. Split ``N12 = [Nx; Nz]`` (``n`` and ``nz`` rows) and ``N21 = [Mx; Mw]``.
The linear parts are

* ``F1(R) - F1(0) = diag(Q1^T R P1 + P1^T R Q1, 0)`` with ``P1 = Nx``,
  ``Q1 = A^T Nx + C1^T Nz``;
* ``F2(S) - F2(0) = diag(P2^T S Q2 + Q2^T S P2, 0)`` with ``P2 = Mx``,
  ``Q2 = A Mx + B1 Mw``;

and their adjoints (``tr(Z L(R)) = tr(L*(Z) R)`` for symmetric ``R``), with ``Zk`` the leading
block of ``Z`` on the null-space columns,

* ``Phi1*(Z1) = P1 Z1k Q1^T + Q1 Z1k P1^T``, ``Phi2*(Z2) = P2 Z2k Q2^T + Q2 Z2k P2^T``.

The constant parts are ``F1(0) = G1 - g H1`` with ``G1 = [0, Nx^T B1 + Nz^T D11; ., 0]``,
``H1 = diag(Nz^T Nz, I_w)``, and ``F2(0) = G2 - g H2`` with
``G2 = [0, Mx^T C1^T + Mw^T D11^T; ., 0]``, ``H2 = diag(Mw^T Mw, I_z)``.

**Certificate.** ``Z1 >= 0``, ``Z2 >= 0`` and ``Z12`` (``n x n``) such that

    ``Z3 = [Phi1*(Z1), Z12; Z12^T, Phi2*(Z2)] >= 0`` and
    ``c(g) = tr(Z1 G1) + tr(Z2 G2) - 2 tr(Z12) - g (tr(Z1 H1) + tr(Z2 H2)) > 0``.

Proof: for a feasible ``(R, S)``, ``tr(Z1 F1(R)) <= 0``, ``tr(Z2 F2(S)) <= 0`` and
``tr(Z3 G(R, S)) >= 0`` (traces of products of semidefinite matrices), so
``tr(Z1 F1) + tr(Z2 F2) - tr(Z3 G) <= 0``. By the adjoint identities the terms in ``R`` and
``S`` cancel, and what is left is exactly ``c(g)``: a contradiction with ``c(g) > 0``. Since
``H1, H2 >= 0``, ``c`` does not decrease as ``g`` decreases: the certificate at ``g`` rules out
every level ``g' <= g``, so every internally stabilizing controller has ``||T||_inf >= g``.

One-sided certificates: with ``Z12 = 0`` and ``Z2 = 0`` the matrix ``Z3`` is
``diag(Phi1*(Z1), 0)``, semidefinite exactly when ``Phi1*(Z1)`` is; this proves the
infeasibility of ``F1(R) < 0, R >= 0`` alone, a relaxation of the coupled conditions (the
state-feedback condition), and the check then proves ``Z1 > 0`` and ``Phi1*(Z1) > 0`` only
(symmetrically for ``Z1 = 0``, ``Z12 = 0``).

Singular multipliers. A state direction ``v`` along which the primal can grow without bound
(``S -> S + s v v^T`` with ``Phi2(v v^T) = 0``: on singular problems ``v = C2^T y`` with
``D21^T y = 0``; symmetrically for ``R``) forces ``Z3 [0; v] = 0`` for *every* valid
multiplier, so ``Z3`` cannot be definite. The test therefore works on the range of each
matrix: a symmetric ``M`` whose exact kernel (computed here, in rationals, from its RREF) has
the basis ``K`` is semidefinite exactly when its principal submatrix off the kernel's
identity rows is (:func:`_restrict_to_range`). The search builds multipliers whose ``Z3``
vanishes exactly on such directions (:func:`.dual.restricted_bases`); the check does not rely
on how: it computes the kernel itself. Exactly zero rows (e.g. states that neither ``z`` nor
the other states see, :func:`.dual.unseen_states`) are the simplest case.

Exactness: ``Phi1*(Z1)`` and ``Phi2*(Z2)`` are *defined* from the rational ``Z1, Z2`` in exact
rational arithmetic (no projection onto the equality constraints), the trace ``c(g)`` is exact
too, and only the three definiteness claims use ball arithmetic
(:func:`lmi_codesign.certify.exact.positive_definite` on the range; positive definiteness
there is proven, which implies the semidefiniteness the proof needs).

Scaling: the check runs on the plant with states scaled by ``t_i = 2^{e_i}`` (``A -> T^-1 A T``,
``B -> T^-1 B``, ``C -> C T``), ``w`` by ``2^alpha`` and ``z`` by ``2^beta``; the scaled plant's
closed loop is ``2^(alpha + beta) T(K)`` for every controller, so a level ``g`` of the original
plant is the level ``2^(alpha + beta) g`` of the scaled one. Powers of two keep the exact data
small; the scaled plant is computed exactly (rationals) in any case.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from flint import fmpq, fmpq_mat

from .. import exact

__all__ = ["ExactData", "scaled_data", "exact_null", "adjoints", "constants", "DualCheck",
           "check_dual"]


@dataclass(frozen=True)
class ExactData:
    """The exactly scaled blocks (``fmpq_mat``) and the level factor ``2^(alpha + beta)``."""

    A: fmpq_mat
    B1: fmpq_mat
    B2: fmpq_mat
    C1: fmpq_mat
    C2: fmpq_mat
    D11: fmpq_mat
    D12: fmpq_mat
    D21: fmpq_mat
    factor: fmpq


def _pow2(e: int) -> fmpq:
    return fmpq(2) ** int(e) if e >= 0 else fmpq(1, 2 ** int(-e))


def _diag(vals: Sequence[fmpq]) -> fmpq_mat:
    m = fmpq_mat(len(vals), len(vals))
    for i, v in enumerate(vals):
        m[i, i] = v
    return m


def scaled_data(plant: dict, state_exp: Sequence[int], w_exp: int, z_exp: int) -> ExactData:
    """Exact scaled blocks of a plant given by float blocks ``A .. D21`` (module docstring)."""
    q = {k: exact.fmpq_matrix(np.asarray(plant[k], float))
         for k in ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21")}
    n = q["A"].nrows()
    if len(state_exp) != n:
        raise ValueError(f"expected {n} state exponents, found {len(state_exp)}")
    T = _diag([_pow2(e) for e in state_exp])
    Ti = _diag([_pow2(-e) for e in state_exp])
    a, b = _pow2(w_exp), _pow2(z_exp)
    return ExactData(Ti * q["A"] * T, Ti * q["B1"] * a, Ti * q["B2"], q["C1"] * T * b,
                     q["C2"] * T, q["D11"] * (a * b), q["D12"] * b, q["D21"] * a, a * b)


def exact_null(M: fmpq_mat) -> fmpq_mat:
    """An exact basis (columns) of the null space of a rational matrix, from its RREF."""
    r, c = M.nrows(), M.ncols()
    if r == 0:
        return exact._eye(c)
    R, rank = M.rref()
    pivots = []
    for i in range(rank):
        j = next(j for j in range(c) if R[i, j] != 0)
        pivots.append(j)
    free = [j for j in range(c) if j not in pivots]
    N = fmpq_mat(c, len(free))
    for k, f in enumerate(free):
        N[f, k] = 1
        for i, p in enumerate(pivots):
            N[p, k] = -R[i, f]
    return N


def _rows(M: fmpq_mat, lo: int, hi: int) -> fmpq_mat:
    out = fmpq_mat(hi - lo, M.ncols())
    for i in range(lo, hi):
        for j in range(M.ncols()):
            out[i - lo, j] = M[i, j]
    return out


def _sub(M: fmpq_mat, r0: int, r1: int, c0: int, c1: int) -> fmpq_mat:
    out = fmpq_mat(r1 - r0, c1 - c0)
    for i in range(r0, r1):
        for j in range(c0, c1):
            out[i - r0, j - c0] = M[i, j]
    return out


def _hcat(M1: fmpq_mat, M2: fmpq_mat) -> fmpq_mat:
    return exact._blocks([[M1, M2]])


def _vcat(M1: fmpq_mat, M2: fmpq_mat) -> fmpq_mat:
    return exact._blocks([[M1], [M2]])


def null_matrices(d: ExactData) -> tuple[fmpq_mat, fmpq_mat]:
    """``[B2^T D12^T]`` and ``[C2 D21]``: ``N12`` and ``N21`` must lie in their null spaces."""
    return _hcat(d.B2.transpose(), d.D12.transpose()), _hcat(d.C2, d.D21)


def adjoints(d: ExactData, N12: fmpq_mat, N21: fmpq_mat) -> tuple[fmpq_mat, ...]:
    """``(P1, Q1, P2, Q2)`` of the adjoint maps (module docstring)."""
    n = d.A.nrows()
    Nx, Nz = _rows(N12, 0, n), _rows(N12, n, N12.nrows())
    Mx, Mw = _rows(N21, 0, n), _rows(N21, n, N21.nrows())
    Q1 = d.A.transpose() * Nx + d.C1.transpose() * Nz
    Q2 = d.A * Mx + d.B1 * Mw
    return Nx, Q1, Mx, Q2


def _sym_block(off: fmpq_mat, top: fmpq_mat, bottom_size: int) -> fmpq_mat:
    k = top.nrows()
    z = fmpq_mat(bottom_size, bottom_size)
    return exact._blocks([[top, off], [off.transpose(), z]]) if k or bottom_size else z


def constants(d: ExactData, N12: fmpq_mat, N21: fmpq_mat) -> tuple[fmpq_mat, ...]:
    """``(G1, H1, G2, H2)`` of the constant parts ``F_i(0) = G_i - g H_i``."""
    n = d.A.nrows()
    nw, nz = d.B1.ncols(), d.C1.nrows()
    Nx, Nz = _rows(N12, 0, n), _rows(N12, n, N12.nrows())
    Mx, Mw = _rows(N21, 0, n), _rows(N21, n, N21.nrows())
    k1, k2 = N12.ncols(), N21.ncols()
    G1 = _sym_block(Nx.transpose() * d.B1 + Nz.transpose() * d.D11, fmpq_mat(k1, k1), nw)
    G2 = _sym_block(Mx.transpose() * d.C1.transpose() + Mw.transpose() * d.D11.transpose(),
                    fmpq_mat(k2, k2), nz)
    H1 = exact._blocks([[Nz.transpose() * Nz, fmpq_mat(k1, nw)],
                        [fmpq_mat(nw, k1), exact._eye(nw)]])
    H2 = exact._blocks([[Mw.transpose() * Mw, fmpq_mat(k2, nz)],
                        [fmpq_mat(nz, k2), exact._eye(nz)]])
    return G1, H1, G2, H2


def _trace_prod(X: fmpq_mat, Y: fmpq_mat) -> fmpq:
    """``tr(X Y)`` exactly (``X`` and ``Y`` square of the same size)."""
    total = fmpq(0)
    n = X.nrows()
    for i in range(n):
        for j in range(n):
            total += X[i, j] * Y[j, i]
    return total


def _restrict_to_range(M: fmpq_mat) -> fmpq_mat:
    """The principal submatrix of the symmetric ``M`` off the pivots of its exact kernel.

    Let ``K`` be the exact null-space basis of ``M`` from its RREF (:func:`exact_null`): its
    rows at the free columns ``f`` of the RREF form an identity, so ``[K, E]`` is invertible,
    with ``E`` the unit vectors at the remaining coordinates ``q``. Every ``x`` is
    ``K a + E b``, and ``M K = 0`` gives ``x^T M x = b^T M[q, q] b``: ``M`` is positive
    semidefinite exactly when ``M[q, q]`` is. (Exactly zero rows are the simplest kernel
    vectors. A matrix that is all zero is returned empty, and the empty matrix counts as
    positive definite: callers treat an all-zero multiplier separately.)
    """
    n = M.nrows()
    if n == 0:
        return M
    if M.numer_denom()[0].rank() == n:      # the usual case: no kernel (multimodular rank)
        return M
    R, rank = M.rref()
    pivots = []
    for i in range(rank):
        pivots.append(next(j for j in range(n) if R[i, j] != 0))
    # the kernel's identity rows are the RREF's free columns; keep the pivot columns
    keep = pivots
    out = fmpq_mat(len(keep), len(keep))
    for a_, i in enumerate(keep):
        for b_, j in enumerate(keep):
            out[a_, b_] = M[i, j]
    return out


def z3_matrix(d: ExactData, N12: fmpq_mat, N21: fmpq_mat, Z1: fmpq_mat, Z2: fmpq_mat,
              Z12: fmpq_mat) -> fmpq_mat:
    """``Z3 = [Phi1*(Z1), Z12; Z12^T, Phi2*(Z2)]``, exactly."""
    P1, Q1, P2, Q2 = adjoints(d, N12, N21)
    k1, k2 = N12.ncols(), N21.ncols()
    Z1k, Z2k = _sub(Z1, 0, k1, 0, k1), _sub(Z2, 0, k2, 0, k2)
    T1 = P1 * Z1k * Q1.transpose()
    T2 = P2 * Z2k * Q2.transpose()
    return exact._blocks([[T1 + T1.transpose(), Z12], [Z12.transpose(), T2 + T2.transpose()]])


@dataclass(frozen=True)
class DualCheck:
    """Outcome of the exact check: each claim, and the margin ``c(g)`` (a rational)."""

    null_ok: bool
    z1_pd: bool
    z2_pd: bool
    z3_pd: bool
    margin: fmpq | None
    ratio: fmpq | None

    @property
    def ok(self) -> bool:
        """Every claim holds: the level is proven infeasible."""
        return bool(self.null_ok and self.z1_pd and self.z2_pd and self.z3_pd
                    and self.margin is not None and self.margin > 0)


def check_dual(d: ExactData, level: fmpq, N12: fmpq_mat, N21: fmpq_mat, Z1: fmpq_mat,
               Z2: fmpq_mat, Z12: fmpq_mat, prec: int = exact.DEFAULT_PREC) -> DualCheck:
    """Check a Farkas certificate at the *original* level ``level`` (module docstring).

    ``ratio`` is ``(tr(Z1 G1) + tr(Z2 G2) - 2 tr(Z12)) / (tr(Z1 H1) + tr(Z2 H2))`` divided by
    the level factor: the largest original level these multipliers rule out (if the
    definiteness claims hold), or None when the denominator is 0.
    """
    n = d.A.nrows()
    M12, M21 = null_matrices(d)
    shapes = (N12.nrows() == n + d.C1.nrows() and N21.nrows() == n + d.B1.ncols()
              and Z1.nrows() == Z1.ncols() == N12.ncols() + d.B1.ncols()
              and Z2.nrows() == Z2.ncols() == N21.ncols() + d.C1.nrows()
              and Z12.nrows() == Z12.ncols() == n)
    if not shapes:
        raise ValueError("check_dual: the multipliers or bases do not fit the plant")
    null_ok = (M12 * N12 == fmpq_mat(M12.nrows(), N12.ncols())
               and M21 * N21 == fmpq_mat(M21.nrows(), N21.ncols()))
    sym = Z1 == Z1.transpose() and Z2 == Z2.transpose()
    if not sym:
        raise ValueError("check_dual: Z1 and Z2 must be exactly symmetric")
    G1, H1, G2, H2 = constants(d, N12, N21)
    num = _trace_prod(Z1, G1) + _trace_prod(Z2, G2)
    for i in range(n):
        num -= 2 * Z12[i, i]
    den = _trace_prod(Z1, H1) + _trace_prod(Z2, H2)
    margin = num - level * d.factor * den
    ratio = num / den / d.factor if den != 0 else None
    Z3 = z3_matrix(d, N12, N21, Z1, Z2, Z12)
    zero = (lambda M: M == fmpq_mat(M.nrows(), M.ncols()))
    with exact.working_precision(prec):
        pd = (lambda M: exact.positive_definite(exact.arb_matrix(_restrict_to_range(M))))
        if zero(Z12) and (zero(Z1) or zero(Z2)):
            # one-sided: Z3 = diag(Phi1*(Z1), 0) or diag(0, Phi2*(Z2)), semidefinite exactly
            # when its non-zero block is; the zero multiplier is semidefinite
            side = _sub(Z3, 0, n, 0, n) if zero(Z2) else _sub(Z3, n, 2 * n, n, 2 * n)
            z1 = zero(Z1) or pd(Z1)
            z2 = z1 and (zero(Z2) or pd(Z2))
            z3 = z2 and not (zero(Z1) and zero(Z2)) and pd(side)
        else:
            z1 = pd(Z1)
            z2 = z1 and pd(Z2)
            z3 = z2 and pd(Z3)
    return DualCheck(bool(null_ok), bool(z1), bool(z2), bool(z3), margin, ratio)
