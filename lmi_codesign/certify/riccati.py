"""Candidate bounded-real certificates ``P`` from a regularized Riccati equation.

For a stable ``G = (A, B, C, D)`` and ``gamma > ||G||_inf`` the bounded-real Riccati equation

.. math::

    A^T X + X A + C^T C + (X B + C^T D)(\\gamma^2 I - D^T D)^{-1}(B^T X + D^T C) = 0

has a stabilizing solution ``X >= 0`` (Zhou, Doyle, Glover, "Robust and Optimal Control",
Corollary 13.24). That ``X`` makes the gamma-scaled bounded-real matrix of
:mod:`lmi_codesign.certify.exact` only *semi*-definite, so rounding alone can break the strict
inequality: inflating gamma does not repair a residual that is already at the boundary
(docs: theory, "The KYP bounded-real lemma and its rigorous verification").
We solve instead the regularized equation

.. math::

    \\mathcal R(X) = (A + \\alpha I)^T X + X (A + \\alpha I) + C^T C + E
    + (X B + C^T D)(\\gamma^2 I - D^T D)^{-1}(B^T X + D^T C) = 0,

whose solution makes the Schur complement of the bounded-real matrix equal to
``-(2 alpha X + E) < 0``: a margin in every direction, proportional to the inflation
``delta = gamma / gamma_hat - 1``, that absorbs the remaining error of ``X``. The perturbations
are sized to use a fixed fraction of ``delta``: ``alpha = r_a delta min_i |Re lambda_i(A)|`` (a
resonance's peak grows by about ``alpha / |Re lambda|``) and ``E = eps I`` in the balanced
coordinates, ``eps = r_e delta gamma^2 / ||(j w* I - A)^{-1} B v*||^2`` at the peak.

The float solution of :func:`scipy.linalg.solve_continuous_are` can have a residual far above
that margin on lightly damped, widely spread or badly conditioned systems (relative 1e-8 was
seen). :meth:`RiccatiCandidates.refine` therefore applies Newton steps (Kleinman's iteration,
D. L. Kleinman, IEEE TAC 13(1), 1968) with the residual computed in ball arithmetic from the
exact data and the correction solved in floating point: ``A_K^T dX + dX A_K = -R(X)`` with
``A_K = A + alpha I + B (gamma^2 I - D^T D)^{-1} (B^T X + D^T C)``. The candidate is kept as an
exact sum of float matrices ``X = X_0 + dX_1 + ...`` (no rounding of the sum).

Numerics run on a balanced (diagonal power-of-two similarity, :func:`scipy.linalg.matrix_balance`)
and gain-normalized (``C, D`` divided by a power of two near ``gamma``) realization: both
transformations are exact in binary floating point, so the terms map back to the original
coordinates exactly. Nothing here is a proof: candidates are verified by
:func:`lmi_codesign.certify.exact.brl_holds`.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import scipy.linalg as sla
from flint import arb, arb_mat, fmpq_mat

from ..tolerances import TINY
from . import exact

__all__ = ["RiccatiCandidates"]


def _pow2(x: float) -> float:
    return math.ldexp(1.0, int(round(math.log2(x)))) if x > 0 and math.isfinite(x) else 1.0


class RiccatiCandidates:
    """Generator of candidate ``X`` for one system (float approximation plus exact data).

    Parameters
    ----------
    A, B, C, D : numpy.ndarray
        Float approximation of the system (for the numerics).
    exact_data : tuple of fmpq_mat
        The exact system (for the residuals of the Newton refinement).
    gain : float
        The norm estimate (sets the gain normalization).
    prec : int
        Ball precision of the residuals.
    """

    def __init__(self, A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                 exact_data: tuple[fmpq_mat, ...], gain: float,
                 prec: int = exact.DEFAULT_PREC) -> None:
        n = A.shape[0]
        if n:
            _, (t, _perm) = sla.matrix_balance(A, permute=False, separate=True)
            t = np.asarray(t, dtype=float)
            # a uniform power-of-two state scaling equalizing ||T^{-1} B|| and ||C T||
            nb = float(np.linalg.norm(B / t[:, None]))
            nc = float(np.linalg.norm(C * t[None, :]))
            if nb > 0 and nc > 0:
                t = t * _pow2(math.sqrt(nb / nc))
        else:
            t = np.ones(0)
        self.t, self.s = t, _pow2(gain)
        self.A = A * t[None, :] / t[:, None]
        self.B = B / t[:, None]
        self.C = (C * t[None, :]) / self.s
        self.D = D / self.s
        self.poles = np.linalg.eigvals(self.A) if n else np.zeros(0, complex)
        self.prec = prec
        self._exact = exact_data
        self._arb = None

    # ------------------------------------------------------------------ coordinates
    def to_original(self, Xs: np.ndarray) -> np.ndarray:
        """``s^2 T^{-1} X_s T^{-1}`` (exact in binary arithmetic barring over/underflow)."""
        it = 1.0 / self.t
        return (self.s * self.s) * (Xs * it[:, None] * it[None, :])

    def to_scaled(self, X: np.ndarray) -> np.ndarray:
        """``T X T / s^2``."""
        return (X * self.t[:, None] * self.t[None, :]) / (self.s * self.s)

    # ------------------------------------------------------------------ candidates
    def regularization(self, gamma: float, delta: float, peak_frequency: float,
                       v: np.ndarray | None, r_alpha: float, r_eps: float
                       ) -> tuple[float, float]:
        """``(alpha, eps)`` of the regularized equation (scaled coordinates)."""
        return regularization(self.A, self.B, self.poles, self.s, gamma, delta,
                              peak_frequency, v, r_alpha, r_eps)

    def solve(self, gamma: float, alpha: float, eps: float) -> np.ndarray | None:
        """Float solution of the regularized equation, in original coordinates (or None)."""
        A, B, C, D = self.A, self.B, self.C, self.D
        n, m = B.shape
        if n == 0:
            return np.zeros((0, 0))
        if np.max(self.poles.real) >= 0:
            return None
        Xs = regularized_are(A, B, C, D, gamma / self.s, alpha, eps, schur_first=False)
        if Xs is None:
            return None
        X = self.to_original(Xs)
        X = 0.5 * (X + X.T)
        return X if np.all(np.isfinite(X)) else None

    def refine(self, terms: list[np.ndarray], gamma: float, alpha: float, eps: float
               ) -> np.ndarray | None:
        """One Newton step: the correction ``dX`` (original coordinates) to append to ``terms``.

        The residual ``R(X)`` of ``X = sum(terms)`` is evaluated in ball arithmetic from the
        exact data; returns None if the correction cannot be computed.
        """
        n = self.B.shape[0]
        if n == 0:
            return None
        with exact.working_precision(self.prec):
            if self._arb is None:
                self._arb = tuple(exact.arb_matrix(M) for M in self._exact)
            # E = eps I in scaled coordinates is eps s^2 T^{-2} in the original ones
            eps_diag = [arb(exact.to_fmpq(eps * self.s * self.s / (t * t))) for t in self.t]
            mids = riccati_residual(*self._arb, terms, arb(exact.to_fmpq(gamma)), alpha,
                                    eps_diag)
        if mids is None:
            return None
        Rmid, Fmid, Rinv_mid = mids
        # A_K in scaled coordinates: T^{-1} A_K T = A_s + alpha I + B_s Rinv (T F)^T
        AK = self.A + alpha * np.eye(n) + self.B @ Rinv_mid @ (Fmid * self.t[:, None]).T
        try:
            # near-marginal A_K (rigid-body modes): scipy perturbs the equation and warns; the
            # refined candidate is only a proposal that the exact test then accepts or refuses
            with warnings.catch_warnings():
                warnings.filterwarnings("ignore", message=".*eigenvalue pair whose sum",
                                        category=RuntimeWarning)
                dXs = sla.solve_continuous_lyapunov(AK.T, -self.to_scaled(Rmid))
        except (np.linalg.LinAlgError, ValueError):
            return None
        dXs = 0.5 * (dXs + dXs.T)
        dX = self.to_original(dXs)
        dX = 0.5 * (dX + dX.T)
        return dX if np.all(np.isfinite(dX)) else None


def riccati_residual(A: arb_mat, B: arb_mat, C: arb_mat, D: arb_mat, terms: list[np.ndarray],
                     g: arb, alpha: float, eps_diag: list[arb]
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Enclosed residual of the regularized bounded-real Riccati equation, as float midpoints.

    For ``X = sum(terms)`` (exact), ``F = X B + C^T D`` and ``R_g = g^2 I - D^T D``:
    ``R(X) = A^T X + X A + 2 alpha X + C^T C + E + F R_g^{-1} F^T`` with
    ``E = diag(eps_diag)``, evaluated in ball arithmetic at the current working precision
    (the caller's :func:`.exact.working_precision` context). Returns the symmetrized midpoint
    of ``R(X)`` and the midpoints of ``F`` and ``R_g^{-1}`` (for the Newton step's
    Lyapunov equation), or None when ``R_g`` is singular.
    """
    n, m = B.nrows(), B.ncols()
    X = exact.arb_matrix(terms[0])
    for term in terms[1:]:
        X = X + exact.arb_matrix(term)
    Rg = -(D.transpose() * D)
    for i in range(m):
        Rg[i, i] = Rg[i, i] + g * g
    try:
        Rinv = Rg.inv()
    except ZeroDivisionError:
        return None
    F = X * B + C.transpose() * D
    AtX = A.transpose() * X
    E = arb_mat(n, n)
    for i in range(n):
        E[i, i] = eps_diag[i]
    res = (AtX + AtX.transpose() + X * (2 * arb(exact.to_fmpq(alpha))) + C.transpose() * C + E
           + F * Rinv * F.transpose())
    Rmid, Fmid, Rinv_mid = (exact._midpoint(M) for M in (res, F, Rinv))
    return 0.5 * (Rmid + Rmid.T), Fmid, Rinv_mid


def regularization(A: np.ndarray, B: np.ndarray, poles: np.ndarray, s: float, gamma: float,
                   delta: float, peak_frequency: float, v: np.ndarray | None, r_alpha: float,
                   r_eps: float) -> tuple[float, float]:
    """``(alpha, eps)`` of the regularized Riccati equation at inflation ``delta``.

    ``alpha = r_alpha delta min|Re p|`` shifts the spectrum; ``eps`` is ``r_eps delta g^2``
    (``g = gamma / s``) divided by the gain ``||x||^2 / ||v||^2`` of the peak direction
    ``x = (j w* I - A)^{-1} B v``, so that the margin term does not swamp the peak.
    """
    n, m = B.shape
    alpha = r_alpha * delta * float(np.min(np.abs(poles.real))) if n else 0.0
    res = 1.0
    if v is not None and v.size == m and math.isfinite(peak_frequency) and n:
        try:
            x = np.linalg.solve(1j * peak_frequency * np.eye(n) - A, B @ v)
            res = max(1.0, float(np.vdot(x, x).real) / max(float(np.vdot(v, v).real), TINY))
        except np.linalg.LinAlgError:
            res = 1.0
    g = gamma / s
    return alpha, r_eps * delta * g * g / res


def regularized_are(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, g: float,
                    alpha: float, eps: float, *, schur_first: bool) -> np.ndarray | None:
    """Symmetric float solution of the regularized bounded-real Riccati equation, or None.

    The equation of the shifted system ``A + alpha I`` with ``Q = C^T C + eps I``,
    ``R = D^T D - g^2 I`` (must be negative definite) and ``S = C^T D``. scipy refuses
    Hamiltonians with eigenvalues "too close" to the axis relative to their norm (slow
    lightly damped modes next to fast ones); the ordered Schur method :func:`_schur_are` has
    no such threshold (Newton steps correct its accuracy) and is much cheaper on stiff modal
    realizations, hence ``schur_first`` there.
    """
    n, m = B.shape
    R = D.T @ D - g * g * np.eye(m)
    if np.max(np.linalg.eigvalsh(R)) >= 0:
        return None
    Q = C.T @ C + eps * np.eye(n)
    As = A + alpha * np.eye(n)

    def scipy_are():
        try:
            return sla.solve_continuous_are(As, B, Q, R, s=C.T @ D)
        except (np.linalg.LinAlgError, ValueError):
            return None

    first, second = ((lambda: _schur_are(As, B, Q, R, C.T @ D)), scipy_are)
    if not schur_first:
        first, second = second, first
    X = first()
    if X is None:
        X = second()
    if X is None or not np.all(np.isfinite(X)):
        return None
    return 0.5 * (X + X.T)


def _schur_are(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, S: np.ndarray
               ) -> np.ndarray | None:
    """Stabilizing solution of ``A^T X + X A - (X B + S) R^{-1} (B^T X + S^T) + Q = 0``.

    Ordered real Schur form of the Hamiltonian (A. J. Laub, "A Schur method for solving
    algebraic Riccati equations", IEEE TAC 24(6), 1979); returns None if the stable invariant
    subspace does not have dimension n or is not a graph.
    """
    n = A.shape[0]
    try:
        Rinv_St = np.linalg.solve(R, S.T)
        Rinv_Bt = np.linalg.solve(R, B.T)
        F = A - B @ Rinv_St
        H = np.block([[F, -B @ Rinv_Bt], [-(Q - S @ Rinv_St), -F.T]])
        _T, Z, sdim = sla.schur(H, output="real", sort="lhp")
        if sdim != n:
            return None
        U1, U2 = Z[:n, :n], Z[n:, :n]
        X = np.linalg.solve(U1.T, U2.T).T
    except (np.linalg.LinAlgError, ValueError):
        return None
    return X if np.all(np.isfinite(X)) else None
