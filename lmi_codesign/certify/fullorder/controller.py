"""A certified full-order upper bound ``U``: a controller built from the primal elimination
LMIs and certified by :func:`lmi_codesign.certify.certify`.

Search (floating point; the claim is the closed-loop certificate's):

1. on the power-of-two scaled plant (:func:`.dual.pow2_scaling`), find ``R, S`` with
   ``F1(R) <= -eps I``, ``F2(S) <= -eps I`` and ``[R I; I S] >= eps I`` at a fixed level
   ``g`` (minimizing ``tr R + tr S`` keeps them bounded);
2. the closed-loop Lyapunov matrix ``X = [S, N; N^T, I]`` with ``N N^T = S - R^{-1}``
   (then the ``(1, 1)`` block of ``X^{-1}`` is ``R``; Gahinet & Apkarian 1994, section 4);
3. with ``X`` fixed, the bounded-real LMI of the closed loop is affine in the controller
   matrices ``Theta = [DK, CK; BK, AK]``: minimize its level over ``Theta``;
4. the controller (``D22 = 0`` in the synthesis; for ``D22 != 0`` the loop is shifted,
   ``u = (I + DK D22)^{-1} (CK xK + DK y)``) is certified on the original plant; its proven
   ``gamma_hi`` is ``U``.

The state, ``w`` and ``z`` scalings leave ``u`` and ``y`` unchanged, so a controller of the
scaled plant is one of the original plant.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np
import scipy.linalg as sla

from ...errors import OptionError
from ...lmi.solve import SolveStatus, solve_detailed
from ...plants import Plant
from ...systems import System
from ..certificate import certify, plant_blocks
from . import central as ce
from . import dual as dl
from . import dual_exact as dx

__all__ = ["FullOrderUpper", "certified_upper", "primal_level", "riccati_level", "setup",
           "PRIMAL_MARGIN"]

#: The constructions of :func:`certified_upper`.
ROUTES = ("elimination", "linearized", "riccati")
#: Definiteness margin of the primal LMIs (scaled plant; relative to the unit level scale).
PRIMAL_MARGIN = 1e-7


@dataclass(frozen=True)
class FullOrderUpper:
    """A certified full-order upper bound (``gamma_hi`` None: no controller was certified).

    Attributes
    ----------
    gamma_hi : float or None
        Proven closed-loop norm of ``controller``.
    controller : System or None
    certificate : Certificate or None
        The closed-loop certificate (issued by :func:`lmi_codesign.certify.certify`).
    level : float or None
        The level of the primal LMIs the controller was built at.
    gain : float or None
        ``max |Theta|`` of the controller (large on singular plants).
    reason : str
    time_s : float
    route : str
        The construction (:data:`ROUTES`).
    """

    gamma_hi: float | None
    controller: System | None
    certificate: Any
    level: float | None
    gain: float | None = None
    reason: str = "ok"
    time_s: float = 0.0
    route: str = "elimination"


def _primal(f: dict, Q12: np.ndarray, Q21: np.ndarray, g, solver: str, time_limit):
    """``R, S`` at the level ``g``; ``g = None``: minimize the level (returned as a third
    value instead of the status)."""
    A, B1, C1, D11 = f["A"], f["B1"], f["C1"], f["D11"]
    n, nw, nz = A.shape[0], B1.shape[1], C1.shape[0]
    free = g is None
    if free:
        g = cp.Variable()
    R = cp.Variable((n, n), symmetric=True)
    S = cp.Variable((n, n), symmetric=True)
    W1 = sla.block_diag(Q12, np.eye(nw))
    W2 = sla.block_diag(Q21, np.eye(nz))
    M1 = cp.bmat([[A @ R + R @ A.T, R @ C1.T, B1], [C1 @ R, -g * np.eye(nz), D11],
                  [B1.T, D11.T, -g * np.eye(nw)]])
    M2 = cp.bmat([[A.T @ S + S @ A, S @ B1, C1.T], [B1.T @ S, -g * np.eye(nw), D11.T],
                  [C1, D11, -g * np.eye(nz)]])
    L1, L2 = W1.T @ M1 @ W1, W2.T @ M2 @ W2
    L3 = cp.bmat([[R, np.eye(n)], [np.eye(n), S]])
    cons = [0.5 * (L + L.T) << -PRIMAL_MARGIN * np.eye(L.shape[0]) for L in (L1, L2)]
    cons.append(0.5 * (L3 + L3.T) >> PRIMAL_MARGIN * np.eye(2 * n))
    obj = g if free else cp.trace(R) + cp.trace(S)
    out = solve_detailed(cp.Problem(cp.Minimize(obj), cons), solver, time_limit=time_limit)
    if out.status not in (SolveStatus.OPTIMAL, SolveStatus.OPTIMAL_INACCURATE) or R.value is None:
        return None, None, out.status.value
    return np.asarray(R.value), np.asarray(S.value), float(g.value) if free else "ok"


def _theta(f: dict, X: np.ndarray, solver: str, time_limit):
    """Controller matrices minimizing the closed-loop bounded-real level for a fixed ``X``."""
    A, B1, B2, C1, C2 = f["A"], f["B1"], f["B2"], f["C1"], f["C2"]
    D11, D12, D21 = f["D11"], f["D12"], f["D21"]
    n, nw, nu, nz, ny = A.shape[0], B1.shape[1], B2.shape[1], C1.shape[0], C2.shape[0]
    Z = np.zeros
    A0 = sla.block_diag(A, Z((n, n)))
    B0, C0 = np.vstack([B1, Z((n, nw))]), np.hstack([C1, Z((nz, n))])
    Bu = sla.block_diag(B2, np.eye(n))
    Cy = sla.block_diag(C2, np.eye(n))
    D12b, D21b = np.hstack([D12, Z((nz, n))]), np.vstack([D21, Z((n, nw))])
    Th = cp.Variable((nu + n, ny + n))
    g = cp.Variable()
    Acl, Bcl = A0 + Bu @ Th @ Cy, B0 + Bu @ Th @ D21b
    Ccl, Dcl = C0 + D12b @ Th @ Cy, D11 + D12b @ Th @ D21b
    XA = X @ Acl
    M = cp.bmat([[XA + XA.T, X @ Bcl, Ccl.T], [(X @ Bcl).T, -g * np.eye(nw), Dcl.T],
                 [Ccl, Dcl, -g * np.eye(nz)]])
    cons = [0.5 * (M + M.T) << -PRIMAL_MARGIN * np.eye(M.shape[0])]
    out = solve_detailed(cp.Problem(cp.Minimize(g), cons), solver, time_limit=time_limit)
    if out.status not in (SolveStatus.OPTIMAL, SolveStatus.OPTIMAL_INACCURATE) or Th.value is None:
        return None, out.status.value
    return np.asarray(Th.value), "ok"


def linearized_brl(A, B1, B2, C1, C2, D11, D12, D21, X, Y, Ah, Bh, Ch, Dh, g):
    """The bounded-real matrix of the closed loop in linearizing variables (Scherer, Gahinet
    & Chilali, IEEE TAC 42(7), 1997, section IV; ``D22 = 0``), symmetrized: affine in
    ``X, Y, A^, B^, C^, D^`` and ``g``; the level ``g`` is reached when it is negative
    definite and ``[Y I; I X]`` positive definite."""
    nw, nz = B1.shape[1], C1.shape[0]
    M21 = Ah + (A + B2 @ Dh @ C2).T
    M31, M32 = (B1 + B2 @ Dh @ D21).T, (X @ B1 + Bh @ D21).T
    M41, M42, M43 = C1 @ Y + D12 @ Ch, C1 + D12 @ Dh @ C2, D11 + D12 @ Dh @ D21
    M = cp.bmat([[A @ Y + Y @ A.T + B2 @ Ch + (B2 @ Ch).T, M21.T, M31.T, M41.T],
                 [M21, X @ A + A.T @ X + Bh @ C2 + (Bh @ C2).T, M32.T, M42.T],
                 [M31, M32, -g * np.eye(nw), M43.T], [M41, M42, M43, -g * np.eye(nz)]])
    return 0.5 * (M + M.T)


def _linearized(f: dict, g: float, solver: str, time_limit):
    """Controller matrices ``Theta`` at the level ``g`` from the synthesis LMI in linearizing
    variables (Scherer, Gahinet & Chilali, IEEE TAC 42(7), 1997, section IV): one LMI, jointly
    convex in ``X, Y`` and the transformed controller ``(A^, B^, C^, D^)``, then the controller
    by the inverse change of variables with ``M = I``, ``N = I - X Y`` (``D22 = 0`` here, as in
    :func:`_theta`). It needs no factorization of ``S - R^{-1}``, which is what makes the route
    of :func:`_theta` fail near the optimum (solver errors on COMPleib HE5 at every level below
    2.1)."""
    A, B1, B2, C1, C2 = f["A"], f["B1"], f["B2"], f["C1"], f["C2"]
    D11, D12, D21 = f["D11"], f["D12"], f["D21"]
    n, nu, ny = A.shape[0], B2.shape[1], C2.shape[0]
    X, Y = cp.Variable((n, n), symmetric=True), cp.Variable((n, n), symmetric=True)
    Ah, Bh = cp.Variable((n, n)), cp.Variable((n, ny))
    Ch, Dh = cp.Variable((nu, n)), cp.Variable((nu, ny))
    M = linearized_brl(A, B1, B2, C1, C2, D11, D12, D21, X, Y, Ah, Bh, Ch, Dh, g)
    P = cp.bmat([[Y, np.eye(n)], [np.eye(n), X]])
    cons = [M << -PRIMAL_MARGIN * np.eye(M.shape[0]),
            0.5 * (P + P.T) >> PRIMAL_MARGIN * np.eye(2 * n)]
    out = solve_detailed(cp.Problem(cp.Minimize(cp.trace(X) + cp.trace(Y)), cons), solver,
                         time_limit=time_limit)
    if out.status not in (SolveStatus.OPTIMAL, SolveStatus.OPTIMAL_INACCURATE) or X.value is None:
        return None, out.status.value
    Xv, Yv = np.asarray(X.value), np.asarray(Y.value)
    N = np.eye(n) - Xv @ Yv
    DK = np.asarray(Dh.value)
    CK = np.asarray(Ch.value) - DK @ C2 @ Yv
    try:
        BK = np.linalg.solve(N, np.asarray(Bh.value) - Xv @ B2 @ DK)
        AK = np.linalg.solve(N, np.asarray(Ah.value) - N @ BK @ C2 @ Yv - Xv @ B2 @ CK
                             - Xv @ (A + B2 @ DK @ C2) @ Yv)
    except np.linalg.LinAlgError:
        return None, "I - X Y is singular"
    return np.block([[DK, CK], [BK, AK]]), "ok"


def loop_shifted_controller(theta: np.ndarray, pb: dict, nu: int, ny: int,
                            name: str = "full-order") -> System:
    """The controller ``theta = [[DK, CK], [BK, AK]]`` of a synthesis that took ``D22 = 0``,
    for the plant blocks ``pb``: ``u = (I + DK D22)^{-1} (CK xK + DK y)`` when ``D22 != 0``."""
    DK, CK = theta[:nu, :ny], theta[:nu, ny:]
    BK, AK = theta[nu:, :ny], theta[nu:, ny:]
    D22 = np.asarray(pb["D22"], float)
    if np.any(D22 != 0):
        # loop shift: the synthesis used D22 = 0, u = K0 (y - D22 u)
        E = np.linalg.inv(np.eye(nu) + DK @ D22)
        CK, DK = E @ CK, E @ DK
        BK, AK = BK - BK @ D22 @ DK, AK - BK @ D22 @ CK
    return System(AK, BK, CK, DK, inputs=list(pb["y"]), outputs=list(pb["u"]), name=name)


def setup(plant: Plant) -> tuple:
    """The data every controller construction of ``plant`` starts from (the blocks, the
    power-of-two scaled data, their floats and the orthonormal null-space bases); computed once
    per plant by :func:`lmi_codesign.certify.fullorder.bracket.certified_bracket` and passed to
    each :func:`certified_upper` call."""
    pb = plant_blocks(plant)
    d = dx.scaled_data(pb, *dl.pow2_scaling(pb))
    M12, M21 = dx.null_matrices(d)
    Q12, _ = dl._orth(dl.exact.fmpq_to_float(dx.exact_null(M12)))
    Q21, _ = dl._orth(dl.exact.fmpq_to_float(dx.exact_null(M21)))
    return pb, d, dl._float(d), Q12, Q21


def primal_level(plant: Plant, *, solver: str = "CLARABEL",
                 time_limit: float | None = None, data: tuple | None = None) -> float | None:
    """The float minimum level of the coupled primal LMIs (original units; not proven: a
    starting level for the controller on singular plants); ``data``: :func:`setup`'s."""
    _, d, f, Q12, Q21 = setup(plant) if data is None else data
    R, _, g = _primal(f, Q12, Q21, None, solver, time_limit)
    return None if R is None else g / float(d.factor)


def riccati_level(plant: Plant, *, data: tuple | None = None) -> float | None:
    """The float optimum of a regular plant from the Riccati level test (original units;
    not proven; :func:`.central.optimal_level`), or None when ``D12`` or ``D21`` is rank
    deficient or no level passes. ``data``: :func:`setup`'s."""
    _, d, f, _, _ = setup(plant) if data is None else data
    nm = ce.normalize(f)
    g = None if nm is None else ce.optimal_level(nm)
    return None if g is None else g / float(d.factor)


def certified_upper(plant: Plant, level: float, *, solver: str = "CLARABEL",
                    time_limit: float | None = None, route: str = "elimination",
                    data: tuple | None = None) -> FullOrderUpper:
    """A full-order controller built at ``level`` (original units) and its certified norm.

    ``route``: ``"elimination"`` (module docstring, steps 1-3), ``"linearized"`` (one LMI
    in linearizing variables, :func:`_linearized`) or ``"riccati"`` (the central controller
    of a regular plant, :func:`.central.central_controller`; ``level`` must be above
    :func:`riccati_level`); the claim is the closed-loop certificate's in every case.
    ``data``: :func:`setup`'s for this plant (computed here when absent).
    """
    t0 = time.process_time()
    if route not in ROUTES:
        raise OptionError(f"certified_upper: expected route one of {ROUTES}, found {route!r}")
    pb, d, f, Q12, Q21 = setup(plant) if data is None else data
    g = float(level) * float(d.factor)
    if route == "linearized":
        theta, why = _linearized(f, g, solver, time_limit)
        return _certified(plant, pb, f, theta, why, level, t0, route)
    if route == "riccati":
        nm = ce.normalize(f)
        theta, why = ((None, "singular plant (D12 or D21 rank deficient)") if nm is None
                      else ce.central_controller(nm, g))
        return _certified(plant, pb, f, theta, why, level, t0, route)
    R, S, why = _primal(f, Q12, Q21, g, solver, time_limit)
    if R is None:
        return FullOrderUpper(None, None, None, level, reason=f"primal LMIs at {level:.6g}: "
                              f"{why}", time_s=time.process_time() - t0)
    w, V = np.linalg.eigh(0.5 * ((S - np.linalg.inv(R)) + (S - np.linalg.inv(R)).T))
    N = V * np.sqrt(np.clip(w, 0.0, None))[None, :]
    n = R.shape[0]
    X = np.block([[S, N], [N.T, np.eye(n)]])
    theta, why = _theta(f, X, solver, time_limit)
    return _certified(plant, pb, f, theta, why, level, t0)


def _certified(plant: Plant, pb: dict, f: dict, theta, why: str, level: float, t0: float,
               route: str = "elimination") -> FullOrderUpper:
    """The controller of ``theta`` (None: the construction failed, ``why``) and its
    certificate."""
    if theta is None:
        return FullOrderUpper(None, None, None, level, reason=f"{route} controller: {why}",
                              time_s=time.process_time() - t0, route=route)
    nu, ny = f["B2"].shape[1], f["C2"].shape[0]
    K = loop_shifted_controller(theta, pb, nu, ny)
    cert = certify(plant, K)
    gain = float(np.max(np.abs(theta))) if theta.size else 0.0
    if not cert.certified:
        return FullOrderUpper(None, K, cert, level, gain, f"not certified: {cert.bound.reason}",
                              time.process_time() - t0, route)
    return FullOrderUpper(float(cert.gamma_hi), K, cert, level, gain, "ok",
                          time.process_time() - t0, route)
