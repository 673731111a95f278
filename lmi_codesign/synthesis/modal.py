"""Real block-diagonal modal realization of a state matrix, for well-posed LMIs.

Flexible-structure plants (ELMO: ~50 states, ``|A|`` up to ~1e6, natural frequencies from 0
to ~2e4 rad/s, damping down to 4e-4) give ill-conditioned LMIs in their assembly coordinates
(solver errors, time limits). In real modal coordinates the state matrix is block diagonal,

.. math::  T^{-1} A T = \\operatorname{diag}(A_0, \\Lambda_1, \\dots, \\Lambda_m), \\qquad
           \\Lambda_k = \\begin{bmatrix}\\sigma_k & \\omega_k\\\\ -\\omega_k & \\sigma_k
           \\end{bmatrix}\\ \\text{or}\\ [\\lambda_k],

where ``A_0`` collects the eigenvalues near 0 (the rigid-body double integrator, a Jordan
block that no eigenvector basis represents). Construction: an ordered real Schur form puts
the near-zero cluster first; a Sylvester equation decouples it from the rest (Bavely-Stewart
block diagonalization, Golub & Van Loan, *Matrix Computations*, 4th ed., section 7.6.3); the
rest is diagonalized by its eigenvectors, taken as real pairs ``[Re v, Im v]`` (which give
exactly the normal block ``Lambda_k``). Each 2x2 block is normal (``||Lambda_k|| = |lambda_k|``),
so ``A R + R A^T`` is as well conditioned as the spectrum allows, and *sparse*: every entry
depends on at most four entries of ``R``, which keeps the SDP small (the projected elimination
LMIs are dense in ``R``).

The transformation is a similarity, so every system-theoretic quantity (norms, the full-order
optimum) is unchanged in exact arithmetic; in floating point the modal data differ from the
exact transform by ``~ cond(T) eps`` relative, which :func:`real_modal_form` reports
(``residual``: the relative size of the off-block part dropped, ``cond``: ``cond(T)``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..errors import ModelError
from ..tolerances import TINY
from .tolerances import MODAL_MAX_RESIDUAL, MODAL_ZERO_TOL

__all__ = ["ModalForm", "real_modal_form", "block_mask"]


@dataclass(frozen=True, eq=False)
class ModalForm:
    """``A_modal = Tinv A T`` (exactly block diagonal: the off-block rounding is dropped).

    Attributes
    ----------
    A : ndarray
        Block-diagonal state matrix.
    T, Tinv : ndarray
        Modal basis (columns) and its inverse.
    blocks : tuple of int
        Block sizes along the diagonal (the near-zero cluster first, possibly of size 0).
    residual : float
        ``||Tinv A T - A_modal|| / ||A||`` (Frobenius): what was dropped.
    cond : float
        Condition number of ``T``.
    """

    A: np.ndarray
    T: np.ndarray
    Tinv: np.ndarray
    blocks: tuple
    residual: float
    cond: float

    def __post_init__(self) -> None:
        n = self.A.shape[0]
        if sum(self.blocks) != n or self.T.shape != (n, n) or self.Tinv.shape != (n, n):
            raise ModelError(f"modal form: block sizes {self.blocks} and bases "
                             f"{self.T.shape}/{self.Tinv.shape} do not match {n} states")


def block_mask(M: np.ndarray, blocks) -> np.ndarray:
    """The block-diagonal part of ``M`` for the given block sizes."""
    out = np.zeros_like(M)
    i = 0
    for b in blocks:
        out[i:i + b, i:i + b] = M[i:i + b, i:i + b]
        i += b
    return out


def real_modal_form(A: np.ndarray, *, zero_tol: float = MODAL_ZERO_TOL,
                    max_residual: float = MODAL_MAX_RESIDUAL,
                    max_cond: float = 1e8) -> ModalForm:
    """Real block-diagonal modal form of ``A`` (module docstring).

    Parameters
    ----------
    A : ndarray, shape (n, n)
    zero_tol : float
        Eigenvalues with ``|lambda| <= max(zero_tol rho(A), 100 sqrt(eps ||A||_1))`` form the
        leading cluster ``A_0`` (kept as one block: it may be defective, and a rounded Jordan
        block splits by ~ ``sqrt(eps ||A||)``).
    max_residual : float
        Largest accepted relative off-block residual.
    max_cond : float
        Largest accepted ``cond(T)``.

    Raises
    ------
    ModelError
        If the basis is too ill-conditioned (repeated or nearly defective eigenvalues outside
        the zero cluster) or the block-diagonal residual exceeds ``max_residual``.
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    if A.shape != (n, n):
        raise ModelError(f"modal form: expected a square state matrix, found shape {A.shape}")
    if n == 0:
        e = np.zeros((0, 0))
        return ModalForm(e, e, e, (0,), 0.0, 1.0)
    # near-zero cluster: relative to the spectral radius, and above the split of a rounded
    # Jordan block (~ sqrt(eps ||A||))
    rho = float(np.max(np.abs(np.linalg.eigvals(A))))
    norm1 = float(np.linalg.norm(A, 1))
    thr = max(zero_tol * rho, 100.0 * np.sqrt(np.finfo(float).eps * norm1), TINY)
    Ts, Z, k = sla.schur(A, output="real", sort=lambda re, im: abs(complex(re, im)) <= thr)
    A11, A12, A22 = Ts[:k, :k], Ts[:k, k:], Ts[k:, k:]
    X = (sla.solve_sylvester(A11, -A22, -A12) if k and k < n else np.zeros((k, n - k)))
    lam, V = np.linalg.eig(A22) if k < n else (np.zeros(0), np.zeros((0, 0)))
    cols, blocks = [], [k]
    for j in np.argsort(np.abs(lam), kind="stable"):
        l = lam[j]
        if l.imag < 0:
            continue
        v = V[:, j]
        if l.imag > 0:
            # normalize so that [Re v, Im v] has unit Frobenius norm and orthogonal columns
            # (the phase that makes Re v and Im v orthogonal minimizes cond of the pair)
            a, b = v.real, v.imag
            phi = 0.5 * np.arctan2(2 * a @ b, a @ a - b @ b)
            v = v * np.exp(-1j * phi)
            v = v / np.linalg.norm(v)
            cols += [v.real, v.imag]
            blocks.append(2)
        else:
            cols.append(v.real / np.linalg.norm(v.real))
            blocks.append(1)
    W = np.array(cols).T if cols else np.zeros((n - k, 0))
    if W.shape[1] != n - k:
        raise ModelError(f"modal form: found {W.shape[1]} modal directions for {n - k} "
                         "non-zero eigenvalues (unpaired complex eigenvalues)")
    M = np.zeros((n, n))
    M[:k, :k] = np.eye(k)
    M[:k, k:] = X @ W
    M[k:, k:] = W
    T = Z @ M
    cond = float(np.linalg.cond(T))
    if not np.isfinite(cond) or cond > max_cond:
        raise ModelError(f"modal form: the modal basis is ill-conditioned (cond {cond:.3g} > "
                         f"{max_cond:.3g}): repeated or nearly defective eigenvalues")
    Tinv = np.linalg.solve(T, np.eye(n))
    Am = Tinv @ A @ T
    Ab = block_mask(Am, blocks)
    res = float(np.linalg.norm(Am - Ab) / max(np.linalg.norm(A), TINY))
    if res > max_residual:
        raise ModelError(f"modal form: block-diagonal residual {res:.3g} exceeds "
                         f"{max_residual:.3g}")
    return ModalForm(Ab, T, Tinv, tuple(blocks), res, cond)
