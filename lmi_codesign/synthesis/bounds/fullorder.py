"""The full-order H-infinity optimum ``gamma_full``: a lower bound for every structured controller.

Any controller of order ``<= n`` (static gains, PIDs, fixed-order structures, anything the
tunable blocks produce for the same channel plant) is a full-order controller, so its
closed-loop norm is at least

.. math::  \\gamma_{full} = \\inf\\{\\gamma : \\exists K \\text{ of order } n,\\;
           \\|F_l(P, K)\\|_\\infty < \\gamma\\},

and ``gamma / gamma_full - 1`` is an optimality gap for a structured design.

Computation: the elimination LMIs of Gahinet & Apkarian ("A linear matrix inequality approach
to H-infinity control", IJRNC 4(4), 1994, Theorem 4.3; also Iwasaki & Skelton, Automatica
30(8), 1994): a controller with ``||T|| < gamma`` exists iff there are ``R, S`` with

.. math::

    \\begin{bmatrix} N_{12} & 0\\\\ 0 & I\\end{bmatrix}^T
    \\begin{bmatrix} AR + RA^T & RC_1^T & B_1\\\\ C_1R & -\\gamma I & D_{11}\\\\
    B_1^T & D_{11}^T & -\\gamma I\\end{bmatrix}
    \\begin{bmatrix} N_{12} & 0\\\\ 0 & I\\end{bmatrix} \\prec 0, \\quad
    \\begin{bmatrix} N_{21} & 0\\\\ 0 & I\\end{bmatrix}^T
    \\begin{bmatrix} A^TS + SA & SB_1 & C_1^T\\\\ B_1^TS & -\\gamma I & D_{11}^T\\\\
    C_1 & D_{11} & -\\gamma I\\end{bmatrix}
    \\begin{bmatrix} N_{21} & 0\\\\ 0 & I\\end{bmatrix} \\prec 0, \\quad
    \\begin{bmatrix} R & I\\\\ I & S\\end{bmatrix} \\succeq 0,

``N12``, ``N21`` bases of the null spaces of ``[B2^T, D12^T]`` and ``[C2, D21]``. It covers
singular problems (``D12``, ``D21`` rank deficient), where Riccati formulas do not apply, and
does not depend on ``D22`` (loop shifting maps a controller for ``D22 = 0`` to one for any
``D22``, preserving the closed loop wherever the loop is well posed). ``min gamma`` is solved by
Clarabel, called directly in its conic form (:mod:`._conic`; another solver goes through cvxpy
and :mod:`lmi_codesign.lmi.solve`), on a scaled plant: balanced states, unit columns of
``[B2; D12]`` and rows of ``[C2, D21]`` (absorbed by the controller), and one common factor on
``w`` and ``z`` (undone on ``gamma``).

Trust: a solver status is not a proof (Clarabel returns "optimal" on PAS with an answer off by
40x; see the test on PAS), so the bound is flagged *trustworthy* only when all of these hold:
the solve is OPTIMAL; the returned ``(R, S)`` passes a floating-point check of the three LMIs at
``gamma (1 + rtol)`` (the value is attained, so it is not too low); a second solve on a
differently scaled realization (balanced states only, else the raw data) is OPTIMAL too and
agrees within ``agree_rtol``.
The reported value is the smaller of the solves' primal and dual values (the dual objective
is a lower bound of the infimum; in singular problems the infimum is not attained and the
primal value only approaches it), rounded down by ``rtol`` (solver tolerance); the primal and
dual values must agree within ``agree_rtol`` too.

Singular problems (``D12`` not of full column rank or ``D21`` not of full row rank, e.g. most
COMPleib plants) have LMI infima that are in general not attained; interior-point solvers
then stop at "optimal" values *above* the infimum, with primal and dual agreeing (a rigid body
with exact infimum 1 gave 1.016-1.05; the projected form here reports 1.0011 there and
the bound stays at the feedthrough value 1, ``tests/test_fullorder.py``). So the coupled value
of a singular plant is never trusted (it is kept in ``details["coupled_estimate"]``); the bound
reported is the largest of the Parrott feedthrough bound
(:func:`feedthrough_bound`) and the *regular* one-sided relaxations that pass
the checks above: the ``R`` LMI with ``R >= 0`` alone (the state-feedback condition, regular
when ``D12`` has full column rank) or the ``S`` LMI with ``S >= 0`` alone (regular when ``D21``
has full row rank). Each relaxation's feasible set contains the coupled one's, so its infimum
is a lower bound of ``gamma_full`` (on COMPleib AC15: 14.8555 against the coupled 14.8627;
on REA1 0.5028 against 0.8617). For large, lightly damped flexible plants such as ELMO's
channels the proven limits of :mod:`lmi_codesign.certify.limits` are the bounds to use (see the
theory page: a modal full-order route gave only the feedthrough bound there and was removed).

Multi-channel objectives: the full-order optimum of the *stacked* channels (one controller for
all ``w_j -> z_j`` at once) bounds ``||diag-stacked T||``, which can exceed ``max_j ||T_j||``:
it is NOT a lower bound of ``max_j ||T_j||``. What is a lower bound: ``max_j gamma_full(P_j)``,
since each ``||T_j(K)|| >= gamma_full(P_j)`` for every controller ``K``. :func:`gamma_full`
returns that maximum for a list of channel plants (trustworthy only if every channel's is).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import scipy.linalg as sla

from ...errors import ChannelError, InternalError
from ...plants import Plant
from ._conic import solve_clarabel
from ..lmi_path.affine_lft import jacobi_max_eig
from ...tolerances import TINY
from ..tolerances import (FEEDTHROUGH_ROUND_DOWN, FULL_AGREE_RTOL, FULL_MARGIN, FULL_RTOL,
                         PSD_CHECK_TOL, REGULARITY_TOL)

__all__ = ["FullOrderBound", "gamma_full", "gamma_full_channel", "ga_data", "feedthrough_bound",
           "regularity"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class FullOrderBound:
    """Full-order optimum of one channel (or the maximum over channels).

    Attributes
    ----------
    gamma : float or None
        ``gamma_full`` (a lower bound of the norm reachable by any controller of the channel
        plant(s)), or None when the solve failed.
    trustworthy : bool
        All the checks of the module docstring passed (only then report the bound).
    reason : str
        Why not trustworthy (or "ok").
    per_channel : tuple of FullOrderBound
        The channel results (for a multi-channel bound; empty for one channel).
    gamma_alt : float or None
        The second solve's gamma (different scaling).
    time_s : float
    """

    gamma: float | None
    trustworthy: bool
    reason: str
    per_channel: tuple = ()
    gamma_alt: float | None = None
    time_s: float = 0.0
    details: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.gamma is not None and not (math.isfinite(self.gamma) and self.gamma >= 0):
            raise InternalError(f"FullOrderBound: gamma must be finite and >= 0, found "
                                f"{self.gamma}")

    @property
    def value(self) -> float | None:
        """``gamma`` when trustworthy, else None (what reports should print)."""
        return self.gamma if self.trustworthy else None

    def gap(self, gamma_structured: float) -> float | None:
        """``gamma_structured / gamma_full - 1`` when trustworthy (None otherwise)."""
        if not self.trustworthy or not self.gamma:
            return None
        return float(gamma_structured) / self.gamma - 1.0


def _blocks(plant: Plant, u: Sequence[str] | None, y: Sequence[str] | None):
    s = plant.system
    u = list(plant.u) if u is None else list(u)
    y = list(plant.y) if y is None else list(y)
    if not u or not y:
        raise ChannelError(f"plant {plant.name!r}: the full-order bound needs controls and "
                           f"measurements, found u={u}, y={y}")
    wi, ui = s.input_index(plant.w), s.input_index(u)
    zi, yi = s.output_index(plant.z), s.output_index(y)
    return (s.A, s.B[:, wi], s.B[:, ui], s.C[zi], s.C[yi], s.D[np.ix_(zi, wi)],
            s.D[np.ix_(zi, ui)], s.D[np.ix_(yi, wi)])


def _scale(data, mode: str):
    """Scaled data and the factor ``c`` with ``gamma_scaled = c * gamma``.

    ``mode``: "full" (balanced states, unit control/measurement channels, one power-of-two
    factor on ``w`` and ``z``), "states" (balanced states only) or "raw".
    """
    A, B1, B2, C1, C2, D11, D12, D21 = data
    n = A.shape[0]
    if mode == "raw":
        return data, 1.0
    if n:
        big = np.block([[np.abs(A), np.abs(np.hstack([B1, B2])).sum(1, keepdims=True)],
                        [np.abs(np.vstack([C1, C2])).sum(0, keepdims=True), np.zeros((1, 1))]])
        big[np.arange(n), np.arange(n)] = 0.0
        big[n, n] = 1.0
        _, (sc, _) = sla.matrix_balance(big, permute=False, separate=True)
        t = sc[:n] / sc[n]
        A = A * t[None, :] / t[:, None]
        B1, B2 = B1 / t[:, None], B2 / t[:, None]
        C1, C2 = C1 * t[None, :], C2 * t[None, :]
    if mode == "states":
        return (A, B1, B2, C1, C2, D11, D12, D21), 1.0
    return channel_scaling((A, B1, B2, C1, C2, D11, D12, D21))


def channel_scaling(data):
    """Unit control columns and measurement rows, one power-of-two factor on ``w`` and ``z``.

    The control and measurement scalings are absorbed by the controller (the optimum does not
    change); the factors ``a`` on ``w`` and ``b`` on ``z`` multiply the closed-loop norm by
    ``a b``. Returns ``(data, a b)`` with ``gamma_scaled = a b gamma``.
    """
    A, B1, B2, C1, C2, D11, D12, D21 = data
    cu = np.linalg.norm(np.vstack([B2, D12]), axis=0)
    cu[cu == 0] = 1.0
    B2, D12 = B2 / cu, D12 / cu
    ry = np.linalg.norm(np.hstack([C2, D21]), axis=1)
    ry[ry == 0] = 1.0
    C2, D21 = C2 / ry[:, None], D21 / ry[:, None]
    a = 1.0 / max(float(np.linalg.norm(np.vstack([B1, D11, D21]))), TINY)
    b = 1.0 / max(float(np.linalg.norm(np.hstack([C1, D11, D12]))), TINY)
    a, b = 2.0 ** round(math.log2(a)), 2.0 ** round(math.log2(b))
    return (A, a * B1, B2, b * C1, C2, a * b * D11, b * D12, a * D21), a * b


def _complement(M: np.ndarray, side: str) -> np.ndarray:
    """Orthonormal basis of ``range(M)^perp`` ("left") or ``null(M)`` ("right"), tol 0."""
    if side == "left":
        M = M.T
    if M.size == 0:
        return np.eye(M.shape[1])
    _, s, vt = np.linalg.svd(M)
    rank = int(np.sum(s > 0.0))
    return vt[rank:].T


def feedthrough_bound(D11: np.ndarray, D12: np.ndarray, D21: np.ndarray) -> float:
    """``min_X ||D11 + D12 X D21||`` by Parrott's theorem, rounded down: a lower bound of
    ``gamma_full``.

    For a proper controller the closed-loop feedthrough is ``D11 + D12 X D21`` for some ``X``
    (``X = D_K (I - D22 D_K)^{-1}``) and ``||T||_inf >= ||T(j inf)||``, so ``gamma_full >=
    min_X ||D11 + D12 X D21||``. By Parrott's theorem (Davis, Kahan & Weinberger, SIAM J.
    Numer. Anal. 19, 1982) the minimum is ``max(||U_2' D11||, ||D11 V_2||)``, ``U_2`` spanning
    ``range(D12)^perp`` and ``V_2`` spanning ``null(D21)``. Ranks are taken with tolerance 0
    (any non-zero singular value counts), which can only lower the bound; the value is rounded
    down by :data:`~lmi_codesign.synthesis.tolerances.FEEDTHROUGH_ROUND_DOWN`.
    """
    D11 = np.atleast_2d(np.asarray(D11, dtype=float))
    if D11.size == 0:
        return 0.0
    U2 = _complement(np.asarray(D12, dtype=float).reshape(D11.shape[0], -1), "left")
    V2 = _complement(np.asarray(D21, dtype=float).reshape(-1, D11.shape[1]), "right")
    vals = [0.0]
    if U2.shape[1]:
        vals.append(float(np.linalg.norm(U2.T @ D11, 2)))
    if V2.shape[1]:
        vals.append(float(np.linalg.norm(D11 @ V2, 2)))
    return max(vals) * (1.0 - FEEDTHROUGH_ROUND_DOWN)


def regularity(raw, which: str, tol: float = REGULARITY_TOL) -> str | None:
    """Why the ``which`` conditions are singular (None if regular).

    (X) needs ``D12`` of full column rank, (Y) ``D21`` of full row rank, with the smallest
    singular value above ``tol`` after normalizing the control columns of ``[B2; D12]`` and
    the measurement rows of ``[C2, D21]`` (identically zero ones are dropped: they act on, or
    see, nothing). In singular problems the LMI infimum is in general
    not attained (it needs unbounded ``R``, ``S`` or multipliers) and interior-point solvers
    stop at "optimal" values above it (the tests show 1.6-5 % on a rigid body whose exact
    infimum is 1), which no check of the solver output detects reliably.
    """
    A, B1, B2, C1, C2, D11, D12, D21 = raw
    # a control column with B2 = D12 = 0 (a measurement row with C2 = D21 = 0) acts on (sees)
    # nothing: no controller uses it, so it is dropped before the rank test
    keep_u = np.any(np.vstack([B2, D12]) != 0, axis=0)
    keep_y = np.any(np.hstack([C2, D21]) != 0, axis=1)
    B2, D12, C2, D21 = B2[:, keep_u], D12[:, keep_u], C2[keep_y], D21[keep_y]
    out = []
    if which in ("X", "full") and B2.shape[1]:
        cu = np.linalg.norm(np.vstack([B2, D12]), axis=0)
        cu[cu == 0] = 1.0
        sv = np.linalg.svd(D12 / cu, compute_uv=False) if D12.size else np.zeros(0)
        if D12.shape[0] < D12.shape[1] or sv.size < D12.shape[1] or sv.min() < tol:
            out.append(f"D12 ({D12.shape[0]}x{D12.shape[1]}) is not of full column rank")
    if which in ("Y", "full") and C2.shape[0]:
        ry = np.linalg.norm(np.hstack([C2, D21]), axis=1)
        ry[ry == 0] = 1.0
        sv = np.linalg.svd(D21 / ry[:, None], compute_uv=False) if D21.size else np.zeros(0)
        if D21.shape[1] < D21.shape[0] or sv.size < D21.shape[0] or sv.min() < tol:
            out.append(f"D21 ({D21.shape[0]}x{D21.shape[1]}) is not of full row rank")
    return "; ".join(out) if out else None


def _null(M: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the null space of ``M`` (columns)."""
    if M.size == 0:
        return np.eye(M.shape[1])
    u, s, vt = np.linalg.svd(M)
    tol = max(M.shape) * np.finfo(float).eps * (s[0] if s.size else 0.0)
    rank = int(np.sum(s > tol))
    return vt[rank:].T


def ga_data(data):
    """``(N12, N21)``: null-space bases of ``[B2', D12']`` and ``[C2, D21]``."""
    A, B1, B2, C1, C2, D11, D12, D21 = data
    return _null(np.hstack([B2.T, D12.T])), _null(np.hstack([C2, D21]))


def _lmis(data, R, S, gamma, N12, N21):
    A, B1, B2, C1, C2, D11, D12, D21 = data
    nz, nw = C1.shape[0], B1.shape[1]
    W1 = sla.block_diag(N12, np.eye(nw))
    W2 = sla.block_diag(N21, np.eye(nz))
    I_z, I_w, I_n = np.eye(nz), np.eye(nw), np.eye(A.shape[0])
    if isinstance(R, np.ndarray):                 # numbers, or cvxpy variables
        block = np.block
    else:
        import cvxpy as cp
        block = cp.bmat
    M1 = block([[A @ R + R @ A.T, R @ C1.T, B1], [C1 @ R, -gamma * I_z, D11],
                [B1.T, D11.T, -gamma * I_w]])
    M2 = block([[A.T @ S + S @ A, S @ B1, C1.T], [B1.T @ S, -gamma * I_w, D11.T],
                [C1, D11, -gamma * I_z]])
    M3 = block([[R, I_n], [I_n, S]])
    return W1.T @ M1 @ W1, W2.T @ M2 @ W2, M3


#: The LMI problems: the coupled conditions, and the one-sided relaxations (the ``R`` LMI with
#: ``R >= 0``, the state-feedback condition, regular when ``D12`` has full column rank; the
#: ``S`` LMI with ``S >= 0``, the output-injection condition, regular when ``D21`` has full row
#: rank). A relaxation's feasible set contains the coupled one's, so its infimum is a lower
#: bound of ``gamma_full``.
PROBLEMS = ("full", "R", "S")


def _solve(data, solver: str, margin: float, time_limit: float | None, which: str = "full",
           direct: bool = True):
    """``min gamma``; returns ``(gamma, dual_value, status, R, S)`` (None values on failure).

    ``which`` is one of :data:`PROBLEMS`. ``dual_value`` is the Lagrangian at ``R = S = 0,
    gamma = 0`` with the solver's multipliers: the dual objective, a lower bound of the LMI
    infimum whenever the multipliers are dual feasible (their residuals are returned in the
    details by the caller's checks).
    """
    A = data[0]
    n = A.shape[0]
    N12, N21 = ga_data(data)
    if direct and str(solver).upper() == "CLARABEL":
        # the same problem in Clarabel's conic form, without cvxpy (._conic)
        return solve_clarabel(data, margin, time_limit, which, _lmis, N12, N21)
    import cvxpy as cp

    from ...lmi.solve import solve_detailed
    R = cp.Variable((n, n), symmetric=True)
    S = cp.Variable((n, n), symmetric=True)
    g = cp.Variable()
    L1, L2, L3 = _lmis(data, R, S, g, N12, N21)
    cons, consts = [], []
    Z0 = _lmis(data, np.zeros((n, n)), np.zeros((n, n)), 0.0, N12, N21)
    for L, L0, used in zip((L1, L2), Z0[:2], (which != "S", which != "R")):
        if L.shape[0] and used:
            cons.append(0.5 * (L + L.T) << -margin * np.eye(L.shape[0]))
            consts.append(margin * np.eye(L.shape[0]) + L0)
    if which == "full":
        c3 = 0.5 * (L3 + L3.T) >> 0
    else:
        c3 = (R if which == "R" else S) >> 0
    cons.append(c3)
    prob = cp.Problem(cp.Minimize(g), cons)
    out = solve_detailed(prob, solver, time_limit=time_limit)
    if not out.ok or g.value is None:
        return None, None, out.status.value, None, None
    dual = None
    try:
        dual = sum(float(np.sum(np.asarray(cn.dual_value) * K)) for cn, K in zip(cons, consts))
        if which == "full":
            dual -= float(np.sum(np.asarray(c3.dual_value) * Z0[2]))
    except (TypeError, ValueError):
        dual = None
    val = (lambda v: None if v.value is None else np.asarray(v.value))
    return float(g.value), dual, out.status.value, val(R), val(S)


def _attained(data, R, S, gamma, which: str = "full") -> bool:
    """Floating-point check that ``(R, S)`` satisfies the ``which`` LMIs at ``gamma``."""
    N12, N21 = ga_data(data)
    n = data[0].shape[0]
    R = np.zeros((n, n)) if R is None else 0.5 * (R + R.T)
    S = np.zeros((n, n)) if S is None else 0.5 * (S + S.T)
    L1, L2, L3 = _lmis(data, R, S, gamma, N12, N21)
    used = {"full": (L1, L2), "R": (L1,), "S": (L2,)}[which]
    ok = all(jacobi_max_eig(L) < 0.0 for L in used if L.shape[0])
    L3 = {"full": L3, "R": R, "S": S}[which]
    lam3 = float(np.linalg.eigvalsh(0.5 * (L3 + L3.T))[0]) if L3.shape[0] else 0.0
    scale3 = max(1.0, float(np.max(np.abs(np.diag(L3))))) if L3.shape[0] else 1.0
    return ok and lam3 > -PSD_CHECK_TOL * scale3


def _bound(raw, which: str, *, solver, rtol, agree_rtol, margin, time_limit,
           direct: bool = True):
    """One LMI problem on two differently scaled realizations, with the trust checks.

    Returns ``(value or None, reasons, details)``: ``value`` is the smallest primal/dual value
    rounded down by ``rtol``; ``reasons`` lists the failed checks (empty: trustworthy). With
    Clarabel the problem is first solved in its conic form directly (``direct``); where that
    result fails a check, the cvxpy formulation is solved as well and its result is kept when
    it passes them all (COMPleib AC8 and HE5: the direct form's point fails the float LMI
    check or its second scaling ends inaccurate, the cvxpy one passes, as before the direct
    form existed).
    """
    out = _bound_once(raw, which, solver=solver, rtol=rtol, agree_rtol=agree_rtol,
                      margin=margin, time_limit=time_limit, direct=direct)
    if out[1] and direct and str(solver).upper() == "CLARABEL":
        alt = _bound_once(raw, which, solver=solver, rtol=rtol, agree_rtol=agree_rtol,
                          margin=margin, time_limit=time_limit, direct=False)
        if not alt[1]:
            return alt
    return out


def _bound_once(raw, which: str, *, solver, rtol, agree_rtol, margin, time_limit,
                direct: bool):
    """:func:`_bound` with one formulation."""
    solves = []  # (mode, scale c, gamma, dual, status, R, S, data)
    for mode in ("full", "states", "raw"):
        data, c = _scale(raw, mode)
        g, d, st, R, S = _solve(data, solver, margin, time_limit, which, direct)
        solves.append((mode, c, g, d, st, R, S, data))
        if sum(1 for x in solves if x[2] is not None) == 2:
            break
    ok = [x for x in solves if x[2] is not None]
    if not ok:
        return None, [f"{which} LMI not solved ("
                      + ", ".join(f"{x[0]}: {x[4]}" for x in solves) + ")"], {}
    reasons = []
    lows = []
    for mode, c, g, d, st, R, S, data in ok:
        if d is None or not math.isfinite(d):
            reasons.append(f"{mode} scaling: no dual value")
            d = g
        elif abs(g - d) > agree_rtol * max(abs(g), TINY):
            reasons.append(f"{mode} scaling: primal and dual values disagree ({g / c:.6g} vs "
                           f"{d / c:.6g})")
        lows.append(min(g, d) / c)
    mode, c, g1, d1, st1, R, S, data = ok[0]
    # attained: (R, S) feasible a hair above the solver's gamma (in the data they solve)
    if not _attained(data, R, S, g1 * (1.0 + rtol), which):
        reasons.append("solution fails the floating-point check of the LMIs")
    if len(ok) < 2:
        reasons.append("no second, differently scaled solve to cross-check ("
                       + ", ".join(f"{x[0]}: {x[4]}" for x in solves if x[2] is None) + ")")
    elif abs(lows[1] - lows[0]) > agree_rtol * max(lows[0], TINY):
        reasons.append(f"{ok[0][0]} and {ok[1][0]} scalings disagree ({lows[0]:.6g} vs "
                       f"{lows[1]:.6g})")
    value = max(0.0, min(lows) * (1.0 - rtol))
    return value, reasons, {"status": st1, "scaling": mode, "primal": g1 / c,
                            "dual": (d1 if d1 is not None else g1) / c,
                            "gamma_alt": lows[1] if len(lows) > 1 else None,
                            "solves": [(x[0], x[4]) for x in solves]}


def gamma_full_channel(plant: Plant, *, u: Sequence[str] | None = None,
                       y: Sequence[str] | None = None, solver: str = "CLARABEL",
                       rtol: float = FULL_RTOL, agree_rtol: float = FULL_AGREE_RTOL,
                       margin: float = FULL_MARGIN,
                       time_limit: float | None = None
                       ) -> FullOrderBound:
    """Full-order optimum of one channel plant, or a lower bound of it (module docstring).

    Regular plants: the coupled LMIs, trustworthy when every check passes. Singular plants:
    the coupled value is never trusted (it is kept as ``details["coupled_estimate"]``);
    ``gamma`` is then the largest defensible lower bound among the feedthrough bound and the
    regular one-sided relaxation (``R`` if ``D12`` has full column rank, ``S`` if ``D21`` has
    full row rank) when it passes the checks; ``details["method"]`` names it.

    Parameters
    ----------
    plant : Plant
        ``w -> z`` channel with controls ``u`` and measurements ``y`` (default: the plant's).
    rtol : float
        Relative rounding-down of the solver's gamma (solver tolerance).
    agree_rtol : float
        Required agreement of the two differently scaled solves.
    time_limit : float, optional
        Per-solve wall-clock limit in seconds.
    """
    t0 = time.perf_counter()
    raw = _blocks(plant, u, y)
    kw = dict(solver=solver, rtol=rtol, agree_rtol=agree_rtol, margin=margin,
              time_limit=time_limit)
    singular = regularity(raw, "full")
    value, reasons, det = _bound(raw, "full", **kw)
    if not singular:
        if value is None:
            return FullOrderBound(None, False, reasons[0], time_s=time.perf_counter() - t0)
        return FullOrderBound(value, not reasons, "ok" if not reasons else "; ".join(reasons),
                              gamma_alt=det["gamma_alt"], time_s=time.perf_counter() - t0,
                              details={**det, "method": "full"})
    # singular: the infimum is not attained and the interior-point value can lie above it with
    # every check passing (module docstring); fall back on bounds that are defensible
    gff = feedthrough_bound(raw[5], raw[6], raw[7])
    best, method = gff, "feedthrough"
    why = [f"singular problem ({singular}): the coupled LMI value "
           f"{'(not solved)' if value is None else f'{value:.6g}'} is not trusted"]
    side = {"R": regularity(raw, "X"), "S": regularity(raw, "Y")}
    for which, sing in side.items():
        if sing:
            continue
        v, rs, _ = _bound(raw, which, **kw)
        if v is None or rs:
            why.append(f"{which} relaxation: " + "; ".join(rs))
        elif v > best:
            best, method = v, which
    why.append(f"bound: {method} ({best:.6g})")
    return FullOrderBound(best, True, "; ".join(why), time_s=time.perf_counter() - t0,
                          details={**det, "method": method, "feedthrough": gff,
                                   "coupled_estimate": value})


def gamma_full(plants: Plant | Sequence[Plant], **kwargs) -> FullOrderBound:
    """``max_j gamma_full(P_j)``: a lower bound of ``max_j ||T_j(K)||`` for every controller.

    Not the full-order optimum of the stacked channels, which is not a lower bound of the
    maximum (module docstring). Trustworthy only when every channel's bound is.
    """
    if isinstance(plants, Plant):
        return gamma_full_channel(plants, **kwargs)
    plants = list(plants)
    if not plants:
        raise ChannelError("gamma_full: expected at least one channel plant, found none")
    t0 = time.perf_counter()
    per = tuple(gamma_full_channel(p, **kwargs) for p in plants)
    vals = [b.gamma for b in per]
    if any(v is None for v in vals):
        bad = [p.name for p, b in zip(plants, per) if b.gamma is None]
        return FullOrderBound(None, False, f"channels {bad}: not solved", per,
                              time_s=time.perf_counter() - t0)
    j = int(np.argmax(vals))
    trust = all(b.trustworthy for b in per)
    reason = "ok" if trust else "; ".join(f"{p.name}: {b.reason}" for p, b in zip(plants, per)
                                          if not b.trustworthy)
    return FullOrderBound(float(vals[j]), trust, reason, per, time_s=time.perf_counter() - t0,
                          details={"worst_channel": j})
