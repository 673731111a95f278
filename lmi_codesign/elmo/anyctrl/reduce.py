"""Reduced orders of ``U``'s controller: the smallest order within a few per cent of ``U``.

"An n-state controller gets you within x % of anything possible": from the certified
unstructured controller of :mod:`.upper` (order ``k``), each smaller order ``r`` is

1. a **balanced truncation** of that controller (its stable part, square-root method of Moore
   1981 / Laub et al. 1987 on the Gramians; poles with real part above
   ``-`` :data:`STABLE_SPLIT` -- integrators -- are kept exactly, separated by a real Schur
   form and a Sylvester equation),
2. **re-polished** by the same search (:func:`.upper.hop_search`, fewer hops) on every
   entry of an order-``r`` block,
3. **certified** on the full model (every channel).

Orders are tried downwards from ``k - 1``; the sequence stops at the first order whose
certified value is more than ``stop_rtol`` above ``U`` (or not certified), since a smaller
order would then be searched from a poorer start.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import scipy.linalg as sla

from ...errors import OptionError
from ...systems import System
from .upper import AnyUpper, UpperBudget, certify_best, hop_search, unstructured_config
from .bracket import REDUCED_RTOL

__all__ = ["balanced_truncation", "reduced_orders", "STABLE_SPLIT"]

#: Poles of the controller with real part above ``-STABLE_SPLIT`` [rad/s] are kept exactly by
#: the truncation (integrators and near-integrators: their Gramians do not exist).
STABLE_SPLIT = 1e-6


def _split(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """``(T, Tinv, s)``: ``Tinv A T = diag(A_s, A_u)``, ``A_s`` the first ``s`` (stable) states."""
    n = A.shape[0]
    S, Z, s = sla.schur(A, output="real", sort=lambda re, im: re < -STABLE_SPLIT)
    if s in (0, n):
        return Z, Z.T, s
    # S = [S11 S12; 0 S22]: X with S11 X - X S22 = -S12 decouples the blocks
    X = sla.solve_sylvester(S[:s, :s], -S[s:, s:], -S[:s, s:])
    W = np.eye(n)
    W[:s, s:] = X
    Wi = np.eye(n)
    Wi[:s, s:] = -X
    return Z @ W, Wi @ Z.T, s


def _sqrtm_psd(P: np.ndarray) -> np.ndarray:
    """A factor ``R`` with ``R R^T = P`` for a symmetric semidefinite ``P`` (eigenvalues
    below 0 from rounding clipped)."""
    w, V = np.linalg.eigh(0.5 * (P + P.T))
    return V * np.sqrt(np.clip(w, 0.0, None))


def balanced_truncation(K: System, order: int) -> System:
    """``K`` reduced to ``order`` states (module docstring, step 1).

    Raises
    ------
    OptionError
        (a ``ValueError``) If ``order`` is below the number of kept (not stable) poles or
        above ``K``'s order.
    """
    n = K.n_states
    T, Ti, s = _split(np.asarray(K.A, float))
    keep_u = n - s
    if not keep_u <= order <= n:
        raise OptionError(f"balanced truncation: order must be in [{keep_u}, {n}] (the "
                          f"controller has {keep_u} poles that are not stable), found {order}")
    A, B, C = Ti @ K.A @ T, Ti @ K.B, K.C @ T
    As, Bs, Cs = A[:s, :s], B[:s], C[:, :s]
    r = order - keep_u
    if s:
        P = sla.solve_continuous_lyapunov(As, -Bs @ Bs.T)
        Q = sla.solve_continuous_lyapunov(As.T, -Cs.T @ Cs)
        Lp, Lq = _sqrtm_psd(P), _sqrtm_psd(Q)
        U, sv, Vt = np.linalg.svd(Lq.T @ Lp)
        sv_r = np.sqrt(sv[:r])
        safe = np.where(sv_r > 0, sv_r, 1.0)
        Tl = (Lq @ U[:, :r]) / safe          # left projector W^T (r x s after transpose)
        Tr = (Lp @ Vt[:r].T) / safe
        As, Bs, Cs = Tl.T @ As @ Tr, Tl.T @ Bs, Cs @ Tr
    Ar = sla.block_diag(As if s else np.zeros((0, 0)), A[s:, s:])
    Br = np.vstack([Bs if s else np.zeros((0, K.n_inputs)), B[s:]])
    Cr = np.hstack([Cs if s else np.zeros((K.n_outputs, 0)), C[:, s:]])
    return System(Ar, Br, Cr, np.array(K.D, float), K.inputs, K.outputs,
                  name=f"{K.name}_bt{order}")


def reduced_orders(upper: AnyUpper, search_config, budget: UpperBudget | None = None, *,
                   min_order: int = 1, stop_rtol: float = REDUCED_RTOL) -> tuple[AnyUpper, ...]:
    """Certified controllers of orders ``upper.order - 1, ...`` (module docstring).

    Parameters
    ----------
    upper : AnyUpper
        A certified ``U`` (its configuration is the full model's).
    search_config : StrategyConfig
        The strategy's search configuration (plant and requirements of the search model) at
        the same mass; its structure is replaced.
    budget : UpperBudget, optional
        The search budget of each order (default: :class:`UpperBudget` with 2 hops).
    min_order : int
        The smallest order tried.
    stop_rtol : float
        Stop after the first order certified above ``(1 + stop_rtol) U``.
    """
    if not upper.certified:
        return ()
    b = budget or UpperBudget(hops=2)
    K = upper.controller
    out = []
    for r in range(upper.order - 1, min_order - 1, -1):
        t0 = time.process_time()
        try:
            Kr = balanced_truncation(K, r)
        except (ValueError, np.linalg.LinAlgError, sla.LinAlgError):
            break
        full = unstructured_config(upper.config, Kr)
        search = replace(search_config, structure=full.structure)
        cands = hop_search(search, full, full.structure.initial(), b)
        got = certify_best(upper.strategy, full, cands,
                           f"balanced truncation of the order-{upper.order} U, re-polished "
                           f"({b.hops} hops)", t0, b.certify_rtol)
        out.append(got)
        if not got.certified or got.gamma_hi > (1.0 + stop_rtol) * upper.gamma_hi:
            break
        K = got.controller
    return tuple(out)
