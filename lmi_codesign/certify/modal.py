"""Riccati candidates computed in a real modal realization, mapped back exactly.

Why
---
Stiff closed loops with ill-conditioned eigenvectors defeat the Riccati route of
:mod:`lmi_codesign.certify.riccati` even after balancing. The case that motivated this module is
ELMO strategy IV: a shared PI integrator becomes a closed-loop pole near ``-2e-4`` rad/s next to
structural modes up to ``3e5`` rad/s, and several slow real modes are strongly controllable but
almost unobservable (``|c_i| ~ 1e-9`` against ``|b_i| ~ 5e3`` for a unit right eigenvector; the
eigenvector matrix of the balanced ``A`` has condition ~1e6). Two things then fail in the
balanced coordinates: (i) the float Riccati and Newton (Lyapunov) solves are not accurate in
the nearly unobservable directions, where the bounded-real certificate has almost no room, and
(ii) even an accurate ``P`` cannot be *proven*, because the bounded-real matrix in those
coordinates has a condition number far beyond ``1 / u`` and the float Cholesky behind the
definiteness test breaks down.

What
----
Let ``V`` be the real modal basis of the balanced ``A`` (``Re v, Im v`` per complex pair), each
mode scaled so that its input and output couplings have equal norms, and ``W ~ V^{-1}`` a float
matrix (including the balancing), taken as exact. In the coordinates ``z = W x`` the exact
realization is ``(W A W^{-1}, W B, C W^{-1}, D)``; it is enclosed in ball arithmetic (verified
inverse of ``W``), its float midpoint is nearly block diagonal and well scaled, and the
regularized Riccati equation and its Newton refinement (residuals in ball arithmetic from the
enclosed work realization) are solved there. For a work-coordinate candidate ``X``,

.. math::

    M(W^T X W, \\gamma) = \\operatorname{diag}(W, I)^T \\, M_W(X, \\gamma)\\,
    \\operatorname{diag}(W, I)

exactly, with ``M_W`` the bounded-real matrix of the work realization, so the margin built into
``X`` carries over. ``P = W^T X W`` is computed in ball arithmetic at high precision and
stored as an exact sum of a few float matrices (``P_terms``, a multi-term expansion accurate to
about ``2^{-53 k}``). Verification is done on the *original* exact data and this ``P``, with the
float matrix ``G ~ W^{-1}`` as a *congruence hint* for the definiteness tests
(:func:`lmi_codesign.certify.exact.positive_definite`): proving ``G^T S G > 0`` proves
``S > 0`` for any ``G`` (it forces ``G`` to be nonsingular; Sylvester's law of inertia), so the
hint can be wrong but never unsound. Nothing here is a proof.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla
from flint import arb, fmpq_mat

from ..errors import SolverError
from . import exact
from .riccati import _pow2, regularization, regularized_are, riccati_residual

__all__ = ["ModalCandidates"]

#: Modal bases with a condition number above this are not used.
_MAX_COND = 1e13
#: Bits of the ball computations of the work realization and of ``W^T X W``.
_HIGH_PREC = 320
#: Larger systems skip the route (the verified inverse of ``W`` grows like ``n^3``).
_MAX_STATES = 300


def _modal_basis(A: np.ndarray) -> tuple[np.ndarray, list[int], np.ndarray] | None:
    """Real modal basis (columns; unit norm per mode), block sizes, eigenvalues (or None)."""
    lam, V = np.linalg.eig(A)
    if not (np.all(np.isfinite(lam)) and np.all(np.isfinite(V))):
        return None
    cols, sizes = [], []
    for i in np.argsort(np.abs(lam), kind="stable"):
        if lam[i].imag < 0:
            continue  # LAPACK returns exact conjugate pairs: the partner gives the block
        v = V[:, i] / np.linalg.norm(V[:, i])
        if lam[i].imag > 0:
            cols += [v.real, v.imag]
            sizes.append(2)
        else:
            cols.append(v.real)
            sizes.append(1)
    if len(cols) != A.shape[0]:
        return None
    return np.array(cols).T, sizes, lam


class ModalCandidates:
    """Candidate generator in modal coordinates (same interface as ``RiccatiCandidates``).

    Parameters
    ----------
    A, B, C, D : numpy.ndarray
        Float approximation of the system.
    exact_data : tuple of fmpq_mat
        The exact system.
    gain : float
        The norm estimate (gain normalization by a power of two near it).
    prec : int
        Ball precision of the Newton residuals.

    Raises
    ------
    SolverError
        When no usable modal basis exists (defective or clustered eigenvalues, unstable or
        singular data): the caller then skips this route.
    """

    def __init__(self, A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                 exact_data: tuple[fmpq_mat, ...], gain: float,
                 prec: int = exact.DEFAULT_PREC) -> None:
        n, m = B.shape
        if n == 0 or n > _MAX_STATES:
            raise SolverError(f"modal route: {n} states (expected 1 to {_MAX_STATES})")
        _, (t, _perm) = sla.matrix_balance(A, permute=False, separate=True)
        t = np.asarray(t, dtype=float)
        Ab = A * t[None, :] / t[:, None]
        basis = _modal_basis(Ab)
        if basis is None:
            raise SolverError("modal route: eigen-decomposition failed")
        V, sizes, lam = basis
        if np.max(lam.real) >= 0:
            raise SolverError("modal route: not stable in floating point")
        try:
            cond = float(np.linalg.cond(V))
            Wm = np.linalg.inv(V)
        except np.linalg.LinAlgError as exc:
            raise SolverError("modal route: singular eigenvector matrix") from exc
        if not (math.isfinite(cond) and cond < _MAX_COND):
            raise SolverError(f"modal route: eigenvector matrix condition {cond:.3g}")
        Bm, Cm = Wm @ (B / t[:, None]), (C * t[None, :]) @ V
        d = np.ones(n)
        k = 0
        for size in sizes:
            nb, nc = np.linalg.norm(Bm[k:k + size]), np.linalg.norm(Cm[:, k:k + size])
            if nb > 0 and nc > 0:
                d[k:k + size] = _pow2(math.sqrt(nb / nc))
            k += size
        # z = W x in the original coordinates: W = diag(1/d) V^{-1} diag(1/t)
        W = (Wm / d[:, None]) / t[None, :]
        if not np.all(np.isfinite(W)):
            raise SolverError("modal route: transformation overflow")
        self.s = _pow2(gain)
        self.W = W
        self.prec = prec
        self.poles = lam
        with exact.working_precision(_HIGH_PREC):
            Wa = exact.arb_matrix(W)
            try:
                Wia = Wa.inv()
            except (ZeroDivisionError, ValueError) as exc:
                raise SolverError("modal route: W not proven invertible") from exc
            Aa, Ba, Ca, Da = (exact.arb_matrix(M) for M in exact_data)
            inv_s = arb(exact.to_fmpq(1.0 / self.s))
            self._work = (Wa * Aa * Wia, Wa * Ba, Ca * Wia * inv_s, Da * inv_s)
            self.A, self.B, self.C, self.D = (exact._midpoint(M) for M in self._work)
            #: the congruence hint G ~ W^{-1} for the definiteness tests
            self.congruence = exact._midpoint(Wia)
        self._Wa = None
        if not all(np.all(np.isfinite(M)) for M in (self.A, self.B, self.C, self.D,
                                                    self.congruence)):
            raise SolverError("modal route: work realization not finite")

    # ------------------------------------------------------------------ candidates
    def regularization(self, gamma: float, delta: float, peak_frequency: float,
                       v: np.ndarray | None, r_alpha: float, r_eps: float
                       ) -> tuple[float, float]:
        """``(alpha, eps)`` of the regularized equation in the work coordinates."""
        return regularization(self.A, self.B, self.poles, self.s, gamma, delta,
                              peak_frequency, v, r_alpha, r_eps)

    def solve(self, gamma: float, alpha: float, eps: float) -> np.ndarray | None:
        """Float solution of the regularized equation in the *work* coordinates (or None)."""
        return regularized_are(self.A, self.B, self.C, self.D, gamma / self.s, alpha, eps,
                               schur_first=True)

    def refine(self, terms: list[np.ndarray], gamma: float, alpha: float, eps: float
               ) -> np.ndarray | None:
        """One Newton step in the work coordinates (residual from the enclosed realization)."""
        n = self.B.shape[0]
        with exact.working_precision(max(self.prec, 2 * exact.DEFAULT_PREC)):
            g = arb(exact.to_fmpq(gamma)) * arb(exact.to_fmpq(1.0 / self.s))
            mids = riccati_residual(*self._work, terms, g, alpha,
                                    [arb(exact.to_fmpq(eps))] * n)
        if mids is None:
            return None
        Rmid, Fmid, Rinv_mid = mids
        AK = self.A + alpha * np.eye(n) + self.B @ Rinv_mid @ Fmid.T
        try:
            dX = sla.solve_continuous_lyapunov(AK.T, -Rmid)
        except (np.linalg.LinAlgError, ValueError):
            return None
        dX = 0.5 * (dX + dX.T)
        return dX if np.all(np.isfinite(dX)) else None

    def to_original(self, terms: list[np.ndarray], n_terms: int = 3) -> list[np.ndarray]:
        """``P = s^2 W^T (sum terms) W`` as ``n_terms`` exactly symmetric float matrices.

        The product is enclosed at high precision and expanded greedily (each term the
        symmetrized float midpoint of what remains), so that the *exact* sum of the returned
        matrices is ``P`` up to a relative ``~2^{-53 n_terms}``; the verification is about
        that exact sum, whatever the truncation.
        """
        with exact.working_precision(_HIGH_PREC):
            if self._Wa is None:
                self._Wa = exact.arb_matrix(self.W)
            X = exact.arb_matrix(terms[0])
            for term in terms[1:]:
                X = X + exact.arb_matrix(term)
            s2f = self.s * self.s
            if not np.isfinite(s2f):   # reported by certify_system as a float64 failure
                raise OverflowError(f"modal scale {self.s:.3g} squared overflows float64")
            s2 = arb(exact.to_fmpq(s2f))
            rest = self._Wa.transpose() * X * self._Wa * s2
            out = []
            for _ in range(n_terms):
                mid = exact._midpoint(rest)
                up = np.triu(mid)
                Pk = up + np.triu(mid, 1).T
                if not np.all(np.isfinite(Pk)):
                    return []
                if out and not np.any(Pk):
                    break
                out.append(Pk)
                rest = rest - exact.arb_matrix(Pk)
        return out
