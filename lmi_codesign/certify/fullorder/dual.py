"""A certified full-order lower bound ``L``: the dual SDP of the elimination LMIs, rounded
and proven by :mod:`.dual_exact`.

Search (floating point; no claim rests on it): on a plant scaled by powers of two (states
balanced, one factor each on ``w`` and ``z``: :func:`pow2_scaling`), the multipliers of
:mod:`.dual_exact` are normalized by ``tr(Z1 H1) + tr(Z2 H2) = 1``, which makes the largest
level they rule out equal to ``tr(Z1 G1) + tr(Z2 G2) - 2 tr(Z12)``, a linear function. Two SDPs
(Clarabel through :mod:`lmi_codesign.lmi.solve`):

1. maximize that level over ``Z1, Z2, Z3 >= 0``: the dual optimum ``g*`` (in exact arithmetic
   the full-order optimum, by duality);
2. keep the level above ``g* (1 - backoff)`` and maximize the smallest eigenvalue ``t`` of
   ``Z1, Z2, Z3``: an interior point, so that the rounded multipliers stay definite.

On singular plants every multiplier's ``Z3`` is singular along the directions in which the
primal grows without bound; the bases are then restricted so that it vanishes there exactly
(:func:`restricted_bases`), and the check works on its range.

The solver works on orthonormal bases of the null spaces; its multipliers are mapped to the
exact rational bases (:func:`.dual_exact.exact_null`) by the congruence relating the two, then
rounded to floats (taken as exact rationals) and checked exactly. The certified level is the
largest float below the exact ratio of the rounded multipliers (:func:`.dual_exact.check_dual`).
If a check fails, the back-off is enlarged (:data:`BACKOFFS`); after the first success a
few bisection steps (:data:`REFINE_STEPS`) look for a smaller back-off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
from flint import fmpq

from ...lmi.solve import SolveStatus, solve_detailed
from .. import exact
from . import dual_exact as dx
from . import recession as rc

__all__ = ["DualResult", "pow2_scaling", "dual_lower_bound", "BACKOFFS"]

#: Relative back-offs of the level from the dual optimum tried in turn (phase 2): a larger one
#: gives the multipliers more room inside the cone, and a lower bound.
BACKOFFS = (2e-5, 2e-4, 2e-3, 2e-2)
#: Back-offs from a given target level (``dual_lower_bound(target=...)``): the target is the
#: float optimum itself, so the first steps can be smaller.
TARGET_BACKOFFS = (2e-5, 1e-4, 4e-4, 2e-3, 2e-2)
#: Bisection steps between the first back-off that proves a level and the last that failed.
REFINE_STEPS = 2
#: Smallest successful back-off worth refining (below it the gain is under 0.1 %).
REFINE_FROM = 1e-3
#: Clarabel tolerances of the interior phase: the interior can be thin (margins ~1e-9 of the
#: normalized multipliers on some plants), so its point must be accurate beyond that.
ACCURATE = {"tol_feas": 1e-13, "tol_gap_abs": 1e-13, "tol_gap_rel": 1e-13,
            "tol_ktratio": 1e-10, "max_iter": 400}
#: Exponent limit of the power-of-two state balancing (keeps the exact data small).
MAX_EXP = 60


@dataclass(frozen=True)
class DualResult:
    """A proven lower bound and its data (``None`` level when nothing was proven).

    Attributes
    ----------
    level : float or None
        Proven: no controller of any order has ``||T||_inf < level``.
    dual_optimum : float or None
        The float dual optimum ``g*`` (original units; not proven).
    scaling : tuple
        ``(state exponents, w exponent, z exponent)``.
    N12, N21, Z1, Z2, Z12 : flint.fmpq_mat or None
        The certificate's exact bases and multipliers (scaled plant).
    backoff : float or None
    mode : str or None
        "full" (coupled) or the one-sided relaxation "R" or "S" that was proven.
    reason : str
    free_directions : str
        Which state directions a side is free along (:func:`restricted_bases`), "" if none.
    """

    level: float | None
    dual_optimum: float | None
    scaling: tuple
    N12: object = None
    N21: object = None
    Z1: object = None
    Z2: object = None
    Z12: object = None
    backoff: float | None = None
    mode: str | None = None
    reason: str = "ok"
    free_directions: str = ""


def _exp2(x: float) -> int:
    return int(max(-MAX_EXP, min(MAX_EXP, round(math.log2(x))))) if x > 0 else 0


def pow2_scaling(plant: dict) -> tuple[tuple[int, ...], int, int]:
    """Power-of-two state balancing and ``w``/``z`` factors (a search aid only)."""
    A = np.asarray(plant["A"], float)
    B = np.hstack([plant["B1"], plant["B2"]])
    C = np.vstack([plant["C1"], plant["C2"]])
    n = A.shape[0]
    e = np.zeros(n, dtype=int)
    if n:
        import scipy.linalg as sla
        big = np.block([[np.abs(A), np.abs(B).sum(1, keepdims=True)],
                        [np.abs(C).sum(0, keepdims=True), np.ones((1, 1))]])
        big[np.arange(n), np.arange(n)] = 0.0
        _, (sc, _) = sla.matrix_balance(big, permute=False, separate=True)
        e = np.array([_exp2(v) for v in sc[:n] / sc[n]], dtype=int)
    t = 2.0 ** e
    B1, C1 = np.asarray(plant["B1"]) / t[:, None], np.asarray(plant["C1"]) * t[None, :]
    nb = float(np.linalg.norm(np.vstack([B1, plant["D11"], plant["D21"]])))
    nc = float(np.linalg.norm(np.hstack([C1, plant["D11"], plant["D12"]])))
    return tuple(int(x) for x in e), _exp2(1.0 / nb) if nb else 0, _exp2(1.0 / nc) if nc else 0


def _float(d: dx.ExactData):
    return {k: exact.fmpq_to_float(getattr(d, k)) for k in ("A", "B1", "B2", "C1", "C2", "D11",
                                                             "D12", "D21")}


def _orth(N: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``N = Q Rq`` with orthonormal ``Q`` (reduced QR)."""
    if N.shape[1] == 0:
        return N, np.zeros((0, 0))
    Q, Rq = np.linalg.qr(N)
    return Q, Rq


def _on(T, ker, side: int):
    """``T`` restricted to the complement ``ker[side]`` (``T`` itself without one)."""
    if ker is None or ker[side] is None:
        return T
    E = ker[side]
    return 0.5 * ((E.T @ T @ E) + (E.T @ T @ E).T)


def _problem(f: dict, Q12: np.ndarray, Q21: np.ndarray, mode: str, ker=None):
    """The normalized dual of ``mode`` ("full", "R" or "S"): variables, level, cones.

    ``ker = (BR, BS)``: orthonormal bases of the complements of the subspaces on which the
    multiplier must vanish (:func:`restricted_bases`); then ``Z12 = BR Y BS^T`` and the cone of
    ``Z3`` is its restriction ``E^T Z3 E``, ``E = diag(BR, BS)`` (one-sided: ``BR^T Phi1* BR``
    or ``BS^T Phi2* BS``)."""
    A, B1, C1, D11 = f["A"], f["B1"], f["C1"], f["D11"]
    n, nw, nz = A.shape[0], B1.shape[1], C1.shape[0]
    k1, k2 = Q12.shape[1], Q21.shape[1]
    Nx, Nz, Mx, Mw = Q12[:n], Q12[n:], Q21[:n], Q21[n:]
    Q1, Q2 = A.T @ Nx + C1.T @ Nz, A @ Mx + B1 @ Mw
    Z1 = cp.Variable((k1 + nw, k1 + nw), symmetric=True) if mode != "S" else None
    Z2 = cp.Variable((k2 + nz, k2 + nz), symmetric=True) if mode != "R" else None
    Y = None
    if mode == "full" and ker is not None:
        Y = cp.Variable((ker[0].shape[1], ker[1].shape[1]))
        Z12 = ker[0] @ Y @ ker[1].T
    else:
        Z12 = cp.Variable((n, n)) if mode == "full" else None
    num, den, cones = 0, 0, []
    if Z1 is not None:
        T1 = Nx @ Z1[:k1, :k1] @ Q1.T
        num = num + 2 * cp.sum(cp.multiply(Z1[:k1, k1:], Nx.T @ B1 + Nz.T @ D11))
        den = den + cp.sum(cp.multiply(Z1[:k1, :k1], Nz.T @ Nz)) + cp.trace(Z1[k1:, k1:])
        cones += [Z1, _on(0.5 * ((T1 + T1.T) + (T1 + T1.T).T), ker, 0)] if mode == "R" \
            else [Z1]
    if Z2 is not None:
        T2 = Mx @ Z2[:k2, :k2] @ Q2.T
        num = num + 2 * cp.sum(cp.multiply(Z2[:k2, k2:], Mx.T @ C1.T + Mw.T @ D11.T))
        den = den + cp.sum(cp.multiply(Z2[:k2, :k2], Mw.T @ Mw)) + cp.trace(Z2[k2:, k2:])
        cones += [Z2, _on(0.5 * ((T2 + T2.T) + (T2 + T2.T).T), ker, 1)] if mode == "S" \
            else [Z2]
    if mode == "full":
        num = num - 2 * cp.trace(Z12)
        Z3 = cp.bmat([[T1 + T1.T, Z12], [Z12.T, T2 + T2.T]])
        if ker is not None:
            E = np.block([[ker[0], np.zeros((n, ker[1].shape[1]))],
                          [np.zeros((n, ker[0].shape[1])), ker[1]]])
            Z3 = E.T @ Z3 @ E
        cones.append(0.5 * (Z3 + Z3.T))
    return (Z1, Z2, Z12), num, den, cones


def _usable(out) -> bool:
    """A solve whose point is worth rounding: OPTIMAL, or OPTIMAL_INACCURATE (accepted here
    only because the point is a search result that the exact check decides on)."""
    return out.status in (SolveStatus.OPTIMAL, SolveStatus.OPTIMAL_INACCURATE)


def _solve_dual(f, Q12, Q21, mode: str, backoff: float, solver: str, time_limit,
                target: float | None = None, phase1_only: bool = False, ker=None):
    """Phases 1-2 (module docstring); with ``target`` (scaled level) phase 1 is skipped and
    the interior is sought at ``target (1 - backoff)``; ``phase1_only`` stops after phase 1."""
    Zs, num, den, cones = _problem(f, Q12, Q21, mode, ker)
    base = [den == 1]
    if target is None:
        p1 = cp.Problem(cp.Maximize(num), base + [K >> 0 for K in cones])
        out = solve_detailed(p1, solver, time_limit=time_limit)
        if not _usable(out) or num.value is None:
            return None, None, f"{mode} dual SDP: {out.status.value}"
        gstar = float(num.value)
        if phase1_only:
            return gstar, None, "ok"
    else:
        gstar = float(target)
    t = cp.Variable()
    cons = [K >> t * np.eye(K.shape[0]) for K in cones] + [t <= 1.0]
    p2 = cp.Problem(cp.Maximize(t), base + cons + [num >= gstar * (1 - backoff)])
    out = solve_detailed(p2, solver, time_limit=time_limit,
                         **(ACCURATE if str(solver).upper() == "CLARABEL" else {}))
    if not _usable(out) or t.value is None:
        return gstar, None, f"{mode} interior SDP: {out.status.value}"
    k1, k2, n = Q12.shape[1], Q21.shape[1], f["A"].shape[0]
    shapes = ((k1 + f["B1"].shape[1],) * 2, (k2 + f["C1"].shape[0],) * 2, (n, n))
    vals = tuple(np.zeros(sh) if Z is None else np.asarray(Z.value) for Z, sh in zip(Zs, shapes))
    return gstar, vals, "ok"


def _to_exact(Zq: np.ndarray, Rq: np.ndarray, k: int):
    """Multipliers on the exact basis ``N = Q Rq``: ``diag(Rq^-1, I) Zq diag(Rq^-1, I)^T``."""
    m = Zq.shape[0]
    G = np.eye(m)
    if k:
        G[:k, :k] = np.linalg.inv(Rq)
    Z = G @ Zq @ G.T
    Z = 0.5 * (Z + Z.T)
    return exact.fmpq_matrix(Z)


def _largest_float_below(q: fmpq) -> float:
    x = float(int(q.p) / int(q.q))
    while not exact.to_fmpq(x) < q:
        x = math.nextafter(x, -math.inf)
    return x


@dataclass(frozen=True)
class _Bases:
    """Exact bases of one search (and their float orthonormal forms ``N = Q R``)."""

    N12: object
    N21: object
    Q12: np.ndarray
    R12: np.ndarray
    Q21: np.ndarray
    R21: np.ndarray
    ker: tuple | None = None      # float (BR, BS) of _problem
    PR: object = None             # exact projectors onto the complements of V_R and V_S
    PS: object = None


def _bases(N12, N21, ker=None, PR=None, PS=None) -> _Bases:
    Q12, R12 = _orth(exact.fmpq_to_float(N12))
    Q21, R21 = _orth(exact.fmpq_to_float(N21))
    return _Bases(N12, N21, Q12, R12, Q21, R21, ker, PR, PS)


def _check(d, bs: _Bases, mode, Z):
    """Round the float multipliers ``Z`` to the exact bases and check them; ``(level, Zs,
    why)`` with ``level`` None when the exact check fails."""
    Z12 = exact.fmpq_matrix(Z[2])
    if bs.PR is not None:
        Z12 = bs.PR * Z12 * bs.PS
    Zs = (_to_exact(Z[0], bs.R12, bs.N12.ncols()), _to_exact(Z[1], bs.R21, bs.N21.ncols()), Z12)
    chk = dx.check_dual(d, fmpq(0), bs.N12, bs.N21, *Zs)
    if chk.ratio is None or not chk.ratio > 0:
        return None, None, f"{mode}: the rounded multipliers rule out no positive level"
    # the definiteness claims do not depend on the level, and c(g) > 0 exactly for g below
    # the ratio (its denominator is positive once they hold): one check serves every level;
    # the issued file is checked again by the independent verifier
    level = _largest_float_below(chk.ratio)
    if chk.null_ok and chk.z1_pd and chk.z2_pd and chk.z3_pd:
        return level, Zs, "ok"
    return None, None, (f"{mode}: exact check failed (Z1 {chk.z1_pd}, Z2 {chk.z2_pd}, "
                        f"Z3 {chk.z3_pd})")


def _attempt(d, bs: _Bases, f, mode, backoffs, solver, time_limit, target=None,
             floor: float | None = None):
    """Phases 1-2 and the exact check for one mode; ``(level, dual optimum, Zs, backoff, why)``.

    The base level is phase 1's optimum, or ``target`` (original units) when it is given and
    below it (phase 1 can overestimate; a one-sided optimum is at most the coupled one, which
    ``target`` estimates). The back-offs are tried in turn from the base; after the first one
    that proves a level, :data:`REFINE_STEPS` bisection steps (geometric, between it and the
    last back-off that failed) look for a smaller one that still proves. Back-offs whose
    level is at most ``floor`` (a level already proven) are not tried."""
    fac = float(d.factor)
    gstar = None
    if target is None or mode != "full":
        gs, _, why = _solve_dual(f, bs.Q12, bs.Q21, mode, 0.0, solver, time_limit, None,
                                 phase1_only=True, ker=bs.ker)
        if gs is None:
            if target is None:
                return None, None, None, None, why
        else:
            gstar = gs / fac
    base = gstar if target is None else (target if gstar is None else min(gstar, target))
    tg = base * fac
    if floor is not None:
        backoffs = [b for b in backoffs if base * (1 - b) > floor]
        if not backoffs:
            return None, gstar, None, None, f"{mode}: cannot beat the level already proven"

    def trial(backoff):
        _, Z, why = _solve_dual(f, bs.Q12, bs.Q21, mode, backoff, solver, time_limit, tg,
                                ker=bs.ker)
        if Z is None:
            return None, None, why
        return _check(d, bs, mode, Z)

    failed, why = 0.0, "not run"
    for backoff in backoffs:
        level, Zs, why = trial(backoff)
        if level is None:
            failed = backoff
            continue
        best = (level, Zs, backoff)
        lo, hi = failed, backoff
        for _ in range(REFINE_STEPS if lo > 0 and hi >= REFINE_FROM else 0):
            mid = math.sqrt(lo * hi)
            lv, Zm, _ = trial(mid)
            if lv is None:
                lo = mid
            else:
                hi = mid
                if lv > best[0]:
                    best = (lv, Zm, mid)
        return best[0], (gstar if gstar is not None else base), best[1], best[2], "ok"
    return None, (gstar if gstar is not None else base), None, None, f"{why} at back-off {failed:g}"


def restricted_bases(d: dx.ExactData, N12, N21) -> tuple[dict[str, _Bases], str]:
    """Bases on which the multipliers vanish exactly along the forced directions, by mode,
    and a sentence on what was given up.

    On each side the plain basis (``N12`` or ``N21``) is restricted by
    :func:`.recession.restrict`, which leaves ``W_R`` (``W_S``): the multiplier's
    ``Phi1*(Z1) W_R = 0`` (``Phi2*(Z2) W_S = 0``) holds exactly. "full": both sides, with
    ``Z12`` projected exactly onto the complements of ``W_R`` (rows) and ``W_S`` (columns);
    "R"/"S": one side. The verifier's test on the range (:func:`.dual_exact.check_dual`) then
    applies. A mode is left out when there is nothing to restrict, or when a side it needs is
    free on every state (then the coupling is void: the other one-sided certificate says
    everything). This is what proves coupled bounds on singular plants (COMPleib HE4: 22.8377
    against the one-sided 8.1295; the certified controller reaches 22.8382).
    """
    n = d.A.nrows()
    (N12r, VR, cR), (N21r, VS, cS) = rc.restrict(d, N12, N21)
    PR, BR = rc.complement_projector(VR) if VR.ncols() else (exact._eye(n), np.eye(n))
    PS, BS = rc.complement_projector(VS) if VS.ncols() else (exact._eye(n), np.eye(n))
    out = {}
    if (VR.ncols() or VS.ncols()) and n not in (VR.ncols(), VS.ncols()):
        out["full"] = _bases(N12r, N21r, (BR, BS), PR, PS)
    if 0 < VR.ncols() < n:
        out["R"] = _bases(N12r, N21, (BR, None))
    if 0 < VS.ncols() < n:
        out["S"] = _bases(N12, N21r, (None, BS))
    words = []
    for side, W, c in (("R", VR, cR), ("S", VS, cS)):
        if W.ncols():
            words.append(f"{side} side free along {W.ncols()} of {n} state directions"
                         + (f" ({c} unstable zeros among them: they share an irreducible "
                            "factor with stable ones, so rational multipliers give them up)"
                            if c else ""))
    return out, "; ".join(words)


def unseen_states(d: dx.ExactData, side: str) -> list[int]:
    """States that ``z`` and the other states never see ("R": ``C1[:, J] = 0``,
    ``A[I, J] = 0``) or that ``w`` and the other states never drive ("S": ``B1[J] = 0``,
    ``A[J, I] = 0``), exactly; the largest such set (``I`` its complement)."""
    n = d.A.nrows()
    if side == "R":
        J = {j for j in range(n) if all(d.C1[i, j] == 0 for i in range(d.C1.nrows()))}
        hit = (lambda i, j: d.A[i, j] != 0)
    else:
        J = {j for j in range(n) if all(d.B1[j, i] == 0 for i in range(d.B1.ncols()))}
        hit = (lambda i, j: d.A[j, i] != 0)
    changed = True
    while changed:
        changed = False
        for j in sorted(J):
            if any(hit(i, j) for i in range(n) if i not in J):
                J.discard(j)
                changed = True
    return sorted(J)


def _padded_null(M: "dx.fmpq_mat", J: list[int]):
    """An exact null-space basis of ``M`` among the vectors that vanish on the coordinates
    ``J`` (a subset of the null space: enough for the certificate, :mod:`.dual_exact`)."""
    if not J:
        return dx.exact_null(M)
    keep = [k for k in range(M.ncols()) if k not in J]
    Mk = dx.fmpq_mat(M.nrows(), len(keep))
    for i in range(M.nrows()):
        for a, k in enumerate(keep):
            Mk[i, a] = M[i, k]
    Nk = dx.exact_null(Mk)
    N = dx.fmpq_mat(M.ncols(), Nk.ncols())
    for a, k in enumerate(keep):
        for c in range(Nk.ncols()):
            N[k, c] = Nk[a, c]
    return N


def dual_lower_bound(plant: dict, *, solver: str = "CLARABEL",
                     time_limit: float | None = None, backoffs=BACKOFFS,
                     modes: tuple[str, ...] = ("full", "R", "S"),
                     target: float | None = None, floor: float | None = None) -> DualResult:
    """A proven full-order lower bound for the plant blocks ``A .. D21`` (module docstring).

    ``plant`` maps the block names to float arrays (``D22`` is not used). The coupled
    certificate is tried first (on the plain bases when the plant is regular, then on the
    restricted ones of :func:`restricted_bases`), then the one-sided ones; the best proven
    level is returned.
    ``target`` (original units): a float estimate of the full-order optimum (the Riccati
    level of a regular plant, :func:`.controller.riccati_level`); the coupled search then
    skips phase 1, whose optimum the solver can overestimate (COMPleib AC8: 1.6227 against
    1.6165 achieved), and tries the back-offs of :data:`TARGET_BACKOFFS` from it; the
    one-sided searches back off from the smaller of it and their phase-1 optimum (AC4: R's
    phase 1 reads 0.5598, above the 0.55729 achieved).
    ``floor`` (original units): a level already proven by other means (the frequency-wise
    limit); back-offs whose level is not above it are not tried (COMPleib REA3 and AGS: the
    frequency-wise limit binds, and each interior solve costs about a second).
    """
    scaling = pow2_scaling(plant)
    d = dx.scaled_data(plant, *scaling)
    M12, M21 = dx.null_matrices(d)
    # unseen states: the certificate's bases vanish there, so that its Z3 has exactly zero
    # rows instead of a numerically singular block (e.g. AC2's state 1)
    N12 = _padded_null(M12, unseen_states(d, "R"))
    N21 = _padded_null(M21, unseen_states(d, "S"))
    plain = _bases(N12, N21)
    f = _float(d)
    best, whys, gfull = None, [], None
    x_ok = d.D12.rank() == d.D12.ncols()          # exact ranks: which conditions are regular
    y_ok = d.D21.rank() == d.D21.nrows()
    # (mode, bases): the coupled certificate on the plain bases (regular plants), then on the
    # restricted ones (restricted_bases), then the one-sided relaxations
    rb, given_up = restricted_bases(d, N12, N21)
    if given_up:
        whys.append(given_up)
    runs = []
    for m in ("full", "R", "S"):
        if m not in modes:
            continue
        if {"full": x_ok and y_ok, "R": x_ok, "S": y_ok}[m]:
            runs.append((m, plain))
        if m in rb:
            runs.append((m, rb[m]))
    if not (x_ok and y_ok):
        whys.append(f"plain bases only for the regular conditions (D12 of full column rank "
                    f"{x_ok}, D21 of full row rank {y_ok})")
    for mode, bs in runs:
        level, gstar, Zs, backoff, why = _attempt(
            d, bs, f, mode, backoffs if target is None else TARGET_BACKOFFS, solver,
            time_limit, target, max([v for v in (floor, None if best is None else best[0])
                                     if v is not None], default=None))
        if mode == "full" and gstar is not None:
            gfull = gstar if gfull is None else max(gfull, gstar)
        if level is not None and (best is None or level > best[0]):
            best = (level, gstar, Zs, backoff, mode, bs)
        whys.append(why if bs is plain else f"restricted bases: {why}")
        if mode == "full" and level is not None and backoff <= backoffs[0]:
            break
    if best is None:
        return DualResult(None, gfull, scaling, reason="; ".join(whys),
                          free_directions=given_up)
    level, gstar, Zs, backoff, mode, bs = best
    return DualResult(level, gstar, scaling, bs.N12, bs.N21, *Zs, backoff=backoff, mode=mode,
                      reason="; ".join(whys), free_directions=given_up)
