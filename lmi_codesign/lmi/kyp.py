"""KYP bounded-real LMI analysis: ``min gamma`` subject to the bounded-real lemma.

Bounded-real lemma (S. Boyd, L. El Ghaoui, E. Feron, V. Balakrishnan, "Linear Matrix
Inequalities in System and Control Theory", SIAM 1994, section 7.5.1; Zhou, Doyle, Glover,
"Robust and Optimal Control", 1996, Lemma 4.7 / Corollary 13.24): ``A`` is Hurwitz and
``||C (sI - A)^{-1} B + D||_inf < gamma`` iff there is ``P = P^T > 0`` with

.. math::

    \\begin{bmatrix} A^T P + P A & P B & C^T \\\\ B^T P & -\\gamma I & D^T \\\\
    C & D & -\\gamma I \\end{bmatrix} < 0 .

:func:`brl_analysis` solves ``min gamma`` over ``(P, gamma)`` with the strict inequalities
replaced by margins (``<= -margin I``, ``P >= margin I``) on a balanced and gain-normalized
realization (conditioning decides success more than the solver). The
scaling is a Gramian-balanced realization (Moore 1981) and a power-of-two gain; it is undone in
floating point, which is harmless because the answer is verified afterwards anyway.
The matrix is built symmetric on purpose (cvxpy's ``>>`` constrains only the symmetric part).
A solver answer is *never* a certificate: :mod:`lmi_codesign.certify` verifies ``P`` rigorously.
Cost grows quickly with the order (interior-point methods: ``O(n^6)``; measured 3 s at n = 32
and 134 s at n = 64 with Clarabel); :func:`brl_analysis` refuses more than ``max_states`` states.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
import scipy.linalg as sla

from ..errors import DimensionError, OptionError
from ..systems import System
from .solve import SolveStatus, solve_detailed
from .tolerances import BRL_MARGIN, GAIN_RTOL, GRAMIAN_REGULARIZATION

__all__ = ["BrlResult", "brl_lmi", "brl_analysis"]


@dataclass(frozen=True, eq=False)
class BrlResult:
    """Result of :func:`brl_analysis` (in the coordinates of the given system).

    Attributes
    ----------
    gamma : float or None
        The solver's minimal gamma (None unless the solve was OPTIMAL).
    P : numpy.ndarray or None
        The solver's ``P`` of the standard bounded-real LMI (symmetrized).
    status : SolveStatus
        The mapped solver status; only ``OPTIMAL`` is accepted.
    solver : str
    time_s : float
    margin : float
        The definiteness margin used (in the normalized problem).
    max_eigenvalue : float
        Floating-point largest eigenvalue of the LMI matrix at ``(P, gamma)`` (a diagnostic,
        not a proof); ``nan`` when not solved.
    scaled : bool
        Whether the realization was balanced and normalized before solving.
    message : str
    """

    gamma: float | None
    P: np.ndarray | None
    status: SolveStatus
    solver: str
    time_s: float
    margin: float
    max_eigenvalue: float = math.nan
    scaled: bool = True
    message: str = ""

    @property
    def ok(self) -> bool:
        """True when the solve was OPTIMAL and returned finite values."""
        return self.status.accepted and self.gamma is not None and self.P is not None


def brl_lmi(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, P, gamma):
    """The (symmetric) bounded-real LMI matrix as a cvxpy expression in ``P`` and ``gamma``.

    ``P`` is a symmetric ``n x n`` cvxpy variable (or constant), ``gamma`` a scalar variable,
    parameter or constant; the data are numpy arrays.
    """
    n, m = B.shape
    p = C.shape[0]
    M11 = A.T @ P + P @ A
    M = cp.bmat([[M11, P @ B, C.T],
                 [B.T @ P, -gamma * np.eye(m), D.T],
                 [C, D, -gamma * np.eye(p)]])
    del n
    return 0.5 * (M + M.T)


def _pow2(x: float) -> float:
    return math.ldexp(1.0, int(round(math.log2(x)))) if x > 0 and math.isfinite(x) else 1.0


def _balancing(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Similarity ``(T, T^{-1})`` to a (regularized) Gramian-balanced realization.

    Balanced realization (B. C. Moore, IEEE TAC 26(1), 1981) from the Cholesky factors of the
    Gramians, each regularized by :data:`~lmi_codesign.lmi.tolerances.GRAMIAN_REGULARIZATION`
    ``trace/n`` (1e-12) so that non-minimal systems still get a
    well-defined transformation; falls back to the diagonal balancing of
    :func:`scipy.linalg.matrix_balance` when ``A`` is not stable or the Gramians fail.
    """
    n = A.shape[0]
    try:
        if np.max(np.linalg.eigvals(A).real) >= 0:
            raise np.linalg.LinAlgError("unstable")
        Wc = sla.solve_continuous_lyapunov(A, -B @ B.T)
        Wo = sla.solve_continuous_lyapunov(A.T, -C.T @ C)
        Wc = 0.5 * (Wc + Wc.T) + GRAMIAN_REGULARIZATION * np.trace(Wc) / n * np.eye(n)
        Wo = 0.5 * (Wo + Wo.T) + GRAMIAN_REGULARIZATION * np.trace(Wo) / n * np.eye(n)
        Lc, Lo = np.linalg.cholesky(Wc), np.linalg.cholesky(Wo)
        U, hsv, Vt = np.linalg.svd(Lo.T @ Lc)
        root = np.sqrt(hsv)
        T = (Lc @ Vt.T) / root[None, :]
        Ti = (U / root[None, :]).T @ Lo.T
        if np.all(np.isfinite(T)) and np.all(np.isfinite(Ti)):
            return T, Ti
    except (np.linalg.LinAlgError, ValueError):
        pass
    _, (t, _perm) = sla.matrix_balance(A, permute=False, separate=True)
    t = np.asarray(t, dtype=float)
    return np.diag(t), np.diag(1.0 / t)


def brl_analysis(sys: System, *, solver: str = "CLARABEL", margin: float = BRL_MARGIN,
                 scale: bool = True, time_limit: float | None = None,
                 max_states: int = 80, gain: float | None = None) -> BrlResult:
    """Minimize gamma subject to the bounded-real LMI for ``sys``.

    Parameters
    ----------
    sys : System
        A continuous-time system with at least one input, one output and one state.
    solver : str
        ``"CLARABEL"`` (default), ``"SCS"``, ``"CVXOPT"`` or ``"MOSEK"``.
    margin : float
        Definiteness margin of both inequalities in the normalized problem
        [:data:`~lmi_codesign.lmi.tolerances.BRL_MARGIN`].
    scale : bool
        Balance the realization and normalize its gain before solving (recommended).
    time_limit : float, optional
        Solver wall-clock limit (where supported).
    max_states : int
        Refuse larger systems (the interior-point cost grows like ``n^6``).
    gain : float, optional
        Gain normalization (defaults to a floating-point norm estimate).

    Returns
    -------
    BrlResult
        ``P`` and ``gamma`` in the coordinates of ``sys``.
    """
    n, m, p = sys.n_states, sys.n_inputs, sys.n_outputs
    if n == 0 or m == 0 or p == 0:
        raise DimensionError(f"brl_analysis: expected at least one state, input and output, "
                             f"found n={n}, m={m}, p={p}")
    if n > max_states:
        raise DimensionError(f"brl_analysis: {n} states exceed max_states={max_states} (the "
                             "dense LMI would take too long); use the Riccati certificate")
    if not margin >= 0:
        raise OptionError(f"brl_analysis: expected margin >= 0, found {margin}")
    A, B, C, D = sys.A, sys.B, sys.C, sys.D
    T, Ti, s = np.eye(n), np.eye(n), 1.0
    if scale:
        T, Ti = _balancing(A, B, C)
        if gain is None:
            from ..norms import hinf_norm

            est = hinf_norm(sys, rtol=GAIN_RTOL)
            gain = est.value if math.isfinite(est.value) and est.value > 0 else 1.0
        s = _pow2(gain)
    As, Bs, Cs, Ds = Ti @ A @ T, Ti @ B, (C @ T) / s, D / s
    P = cp.Variable((n, n), symmetric=True)
    g = cp.Variable()
    N = n + m + p
    cons = [brl_lmi(As, Bs, Cs, Ds, P, g) << -margin * np.eye(N), P >> margin * np.eye(n)]
    prob = cp.Problem(cp.Minimize(g), cons)
    t0 = time.perf_counter()
    out = solve_detailed(prob, solver, time_limit=time_limit)
    elapsed = time.perf_counter() - t0
    if not out.ok or P.value is None or g.value is None or not np.all(np.isfinite(P.value)):
        return BrlResult(None, None, out.status if not out.ok else SolveStatus.SOLVER_ERROR,
                         out.solver, elapsed, margin, scaled=scale, message=out.message)
    Ps = 0.5 * (P.value + P.value.T)
    # undo the scaling: x_s = T^{-1} x and the gain s give P = s T^{-T} P_s T^{-1}
    P_orig = s * (Ti.T @ Ps @ Ti)
    P_orig = 0.5 * (P_orig + P_orig.T)
    gamma = float(s * g.value)
    M = np.block([[A.T @ P_orig + P_orig @ A, P_orig @ B, C.T],
                  [B.T @ P_orig, -gamma * np.eye(m), D.T],
                  [C, D, -gamma * np.eye(p)]])
    lam = float(np.max(np.linalg.eigvalsh(0.5 * (M + M.T))))
    return BrlResult(gamma, P_orig, out.status, out.solver, elapsed, margin, lam, scale,
                     out.message)
