"""Lower bounds of ``gamma_full`` for large, stiff channel plants (flexible structures).

Every bound here is a lower bound of the full-order optimum ``gamma_full`` of one channel
plant, hence of ``||T_zw(K)||`` for every internally stabilizing LTI controller ``K`` (of any
order and structure) of that plant:

1. ``gamma_ff`` -- the feedthrough bound. For a proper controller the closed-loop feedthrough
   is ``D11 + D12 X D21`` for some ``X`` (``X = D_K (I - D22 D_K)^{-1}``), and
   ``||T||_inf >= ||T(j inf)||``, so ``gamma_full >= min_X ||D11 + D12 X D21||``, which by
   Parrott's theorem (Davis, Kahan & Weinberger, SIAM J. Numer. Anal. 19, 1982) equals
   ``max(||U_2' D11||, ||D11 V_2||)`` with ``U_2`` spanning ``range(D12)^perp`` and ``V_2``
   spanning ``null(D21)``. Ranks are taken with tolerance 0 (any non-zero singular value
   counts), which can only lower the bound. Only a small SVD, rounded down by 1e-10.
2. ``gamma_X``, ``gamma_Y``, ``gamma_C`` -- the elimination LMIs of Gahinet & Apkarian (1994)
   solved in a modal realization (:mod:`.modal`, :mod:`.fullorder_lmi`): the X-only
   (full-information) and Y-only (full-control) relaxations and the coupled conditions.
   Strict feasibility of the LMIs at ``gamma`` is *necessary* for a controller with
   ``||T|| < gamma`` (the strict bounded-real lemma needs no minimality), so the infimum of
   each is ``<= gamma_full``. A computed value counts only if it is *trustworthy*: the
   problem is regular for that condition (:func:`regularity`: ``D12`` of full column rank
   for X, ``D21`` of full row rank for Y; singular problems have LMI infima that are not
   attained, and Clarabel's "optimal" values on them were 1.6-5 % too high on a rigid body
   with exact infimum 1, with every other check below passing); solver status OPTIMAL;
   primal point passing a floating-point check (projected form) at ``gamma (1 + rtol)``;
   multipliers PSD (smallest eigenvalue ``>= -1e-6`` times the largest) and dual-feasible
   enough that ``|<grad, v*>| <= agree_rtol gamma`` (:mod:`.fullorder_lmi`); primal and dual
   values within ``agree_rtol``; and a second solve on a differently scaled realization (other state
   scaling and a time scaling ``s -> alpha s``, which leaves ``gamma_full`` unchanged) agreeing
   within ``agree_rtol``. The value used is the smallest of the primal and dual values of both
   solves, rounded down by ``agree_rtol`` (the accuracy that was checked).

The reported bound is the largest trustworthy one; ``gamma_ff`` is always available, so the
result is always a defensible lower bound (possibly only the feedthrough one). When the
coupled conditions are solved and their primal point passes the float check, a full-order
controller with ``||T|| < gamma_C`` exists (the LMIs are also sufficient), so
``gamma_full <= gamma_C``: reported as ``upper`` (the bracket of ``gamma_full``).
"""

from __future__ import annotations

import logging
import math
import time
from typing import Sequence

import numpy as np
import scipy.linalg as sla

from ..errors import ModelError
from ..plants import Plant
from .fullorder import (FullOrderBound, _blocks, channel_scaling, feedthrough_bound,
                        regularity)
from .fullorder_lmi import CONDITIONS, solve_conditions
from .modal import real_modal_form
from ..tolerances import TINY
from .tolerances import DUAL_PSD_TOL, FULL_AGREE_RTOL, FULL_RTOL, MODAL_ZERO_TOL

__all__ = ["feedthrough_bound", "modal_realization", "gamma_full_modal"]

log = logging.getLogger(__name__)


def modal_realization(raw, mode: str = "balanced"):
    """Modal, scaled data ``(data, c)`` with ``gamma_scaled = c gamma`` (see module docstring).

    ``mode``: "balanced" (each modal block scaled so that its input and output gains are
    equal) or "alt" (unit input gain per block and a power-of-two time scaling at the
    geometric mean of the non-zero modal frequencies).
    """
    A, B1, B2, C1, C2, D11, D12, D21 = (np.asarray(x, dtype=float) for x in raw)
    mf = real_modal_form(A)
    A, T, Ti = mf.A, mf.T, mf.Tinv
    B1, B2, C1, C2 = Ti @ B1, Ti @ B2, C1 @ T, C2 @ T
    # unit control columns / measurement rows; one power-of-two factor on w and z
    (A, B1, B2, C1, C2, D11, D12, D21), ab = channel_scaling((A, B1, B2, C1, C2, D11, D12, D21))
    B, C = np.hstack([B1, B2]), np.vstack([C1, C2])
    n = A.shape[0]
    t = np.ones(n)
    i = 0
    for j, size in enumerate(mf.blocks):
        sl = slice(i, i + size)
        nb, nc = float(np.linalg.norm(B[sl])), float(np.linalg.norm(C[:, sl]))
        if j == 0 and size:
            # near-zero cluster (rigid body): diagonal balancing of the small block
            big = np.zeros((size + 1, size + 1))
            big[:size, :size] = np.abs(A[sl, sl])
            big[:size, size] = np.abs(B[sl]).sum(1)
            big[size, :size] = np.abs(C[:, sl]).sum(0)
            big[np.arange(size), np.arange(size)] = 0.0
            big[size, size] = 1.0
            _, (sc, _) = sla.matrix_balance(big, permute=False, separate=True)
            t[sl] = sc[:size] / sc[size]
        elif nb > 0 and nc > 0:
            t[sl] = math.sqrt(nb / nc) if mode == "balanced" else nb
        i += size
    A = A * t[None, :] / t[:, None]
    B1, B2, C1, C2 = B1 / t[:, None], B2 / t[:, None], C1 * t[None, :], C2 * t[None, :]
    if mode == "alt":
        lam = np.abs(np.linalg.eigvals(A))
        lam = lam[lam > MODAL_ZERO_TOL * max(lam.max(initial=0.0), TINY)]
        alpha = 2.0 ** round(math.log2(math.sqrt(lam.min() * lam.max()))) if lam.size else 1.0
        if alpha == 1.0:
            alpha = 4.0  # the second realization must differ from the first
        A, B1, B2 = A / alpha, B1 / alpha, B2 / alpha
    return (A, B1, B2, C1, C2, D11, D12, D21), ab


def _condition(raw, which, *, rtol, agree_rtol, time_left, cross_check, solver_options):
    """Solve one condition on two realizations; ``(value or None, reason, details)``."""
    sols, reasons = [], []
    singular = regularity(raw, which)
    if singular:
        reasons.append(f"singular problem ({singular}): values not trusted")
    for mode in (("balanced", "alt") if cross_check else ("balanced",)):
        left = time_left()
        if left <= 1.0:
            reasons.append(f"{mode} realization: no time left")
            break
        try:
            data, c = modal_realization(raw, mode)
        except ModelError as exc:
            reasons.append(f"{mode} realization: {exc}")
            break
        sol = solve_conditions(data, which, rtol=rtol, time_limit=left,
                               solver_options=solver_options)
        sols.append((mode, c, sol))
        if not sol.ok:
            reasons.append(f"{mode} realization: solver status {sol.status}")
            break
    lows, det = [], {}
    for mode, c, sol in sols:
        det[mode] = {"status": sol.status, "time_s": sol.time_s,
                     "primal": None if sol.gamma is None else sol.gamma / c,
                     "dual": None if sol.dual is None else sol.dual / c,
                     "dual_infeasibility": sol.dual_gap_infeasible, "dual_psd": sol.dual_psd,
                     "attained": sol.attained, **sol.values}
        if not sol.ok:
            continue
        g = sol.gamma
        if not sol.attained:
            reasons.append(f"{mode}: primal point fails the floating-point check")
        if sol.dual is None or not math.isfinite(sol.dual):
            reasons.append(f"{mode}: no dual value")
            continue
        if sol.dual_psd is None or sol.dual_psd < -DUAL_PSD_TOL:
            reasons.append(f"{mode}: multipliers not PSD ({sol.dual_psd})")
        if abs(sol.dual_gap_infeasible or 0.0) > agree_rtol:
            reasons.append(f"{mode}: multipliers not dual feasible (gap share "
                           f"{sol.dual_gap_infeasible:.3g})")
        if abs(g - sol.dual) > agree_rtol * max(abs(g), TINY):
            reasons.append(f"{mode}: primal and dual values disagree ({g / c:.6g} vs "
                           f"{sol.dual / c:.6g})")
        lows.append(min(g, sol.dual) / c)
    if cross_check and len(lows) == 2 and abs(lows[0] - lows[1]) > agree_rtol * max(
            abs(lows[0]), TINY):
        reasons.append(f"realizations disagree ({lows[0]:.6g} vs {lows[1]:.6g})")
    if cross_check and len(lows) < 2 and not any("realization" in r for r in reasons):
        reasons.append("no second realization to cross-check")
    if not lows:
        return None, "; ".join(reasons) or "not solved", det, sols
    # rounded down by the agreement tolerance: the accuracy actually checked (on a regular
    # random plant the Finsler-form values were 5e-5 above the projected-form optimum)
    value = max(0.0, min(lows) * (1.0 - max(rtol, agree_rtol)))
    det["computed"] = value
    return (value if not reasons else None), ("ok" if not reasons else "; ".join(reasons)), \
        det, sols


def _run_conditions(raw, conditions, gff: float, time_left, *, rtol, agree_rtol, cross_check,
                    solver_options, attempt_singular):
    """Each condition in turn while time remains (singular ones skipped unless
    ``attempt_singular``): ``(best bound, its method, reasons, per-condition details, upper
    bound or None)``, starting from the feedthrough bound ``gff``."""
    best, method, reasons = gff, "feedthrough", []
    per, upper = {}, None
    for which in conditions:
        if time_left() <= 1.0:
            per[which] = {"reason": "skipped: no time left"}
            reasons.append(f"{which}: skipped (time)")
            continue
        singular = regularity(raw, which)
        if singular and not attempt_singular:
            per[which] = {"value": None, "reason": f"singular problem ({singular}): not solved",
                          "solves": {}}
            reasons.append(f"{which}: singular ({singular})")
            continue
        value, why, det, sols = _condition(raw, which, rtol=rtol, agree_rtol=agree_rtol,
                                           time_left=time_left, cross_check=cross_check,
                                           solver_options=solver_options)
        per[which] = {"value": value, "reason": why, "solves": det}
        log.info("gamma_full %s: %s (%s)", which, value, why)
        if value is None:
            reasons.append(f"{which}: {why}")
        elif value > best:
            best, method = value, which
        if which == "full":
            # the checked point satisfies the strict LMIs at gamma (1 + rtol): sufficiency
            ups = [s.gamma * (1.0 + rtol) / c for _, c, s in sols if s.ok and s.attained]
            upper = min(ups) if ups else None
    return best, method, reasons, per, upper


def gamma_full_modal(plant: Plant, *, u: Sequence[str] | None = None,
                     y: Sequence[str] | None = None, conditions: Sequence[str] = ("Y", "X"),
                     time_limit: float | None = 60.0, rtol: float = FULL_RTOL,
                     agree_rtol: float = FULL_AGREE_RTOL, cross_check: bool = True,
                     threads: int | None = 1, attempt_singular: bool = False
                     ) -> FullOrderBound:
    """The largest trustworthy lower bound of ``gamma_full`` for one channel plant.

    Parameters
    ----------
    plant : Plant
        ``w -> z`` channel with controls ``u`` and measurements ``y`` (default the plant's).
    conditions : sequence of {"X", "Y", "full"}
        LMI conditions to try, in order, while time remains ("full" = the coupled conditions,
        i.e. ``gamma_full`` itself; expensive beyond ~30 states).
    time_limit : float, optional
        Wall-clock budget for the whole channel [s]; conditions not reached are skipped.
    rtol, agree_rtol : float
        Rounding-down of solver values; agreement required between primal, dual and the two
        realizations.
    cross_check : bool
        Solve each condition on a second realization (required for trust).
    threads : int, optional
        Solver threads (Clarabel ``max_threads``; None = solver default).
    attempt_singular : bool
        Also solve conditions that :func:`regularity` finds singular (their values are
        reported in the details, never used as the bound).

    Returns
    -------
    FullOrderBound
        ``gamma`` the bound (always trustworthy: at worst the feedthrough bound),
        ``details["method"]`` which bound it is ("feedthrough" or the LMI condition),
        ``details["conditions"]`` everything computed, ``details["upper"]`` an upper bound of
        ``gamma_full`` when the coupled conditions were solved with a checked primal point.
    """
    t0 = time.perf_counter()
    bad = [c for c in conditions if c not in CONDITIONS]
    if bad:
        raise ValueError(f"gamma_full_modal: unknown conditions {bad}; expected {CONDITIONS}")
    raw = _blocks(plant, u, y)
    gff = feedthrough_bound(raw[5], raw[6], raw[7])
    opts = {"max_threads": int(threads)} if threads is not None else {}

    def time_left() -> float:
        return math.inf if time_limit is None else time_limit - (time.perf_counter() - t0)

    best, method, reasons, per, upper = _run_conditions(
        raw, conditions, gff, time_left, rtol=rtol, agree_rtol=agree_rtol,
        cross_check=cross_check, solver_options=opts, attempt_singular=attempt_singular)
    if upper is not None and upper < best:
        # a checked full-order controller level below a lower bound: something is wrong
        return FullOrderBound(gff, True, f"inconsistent: upper {upper:.6g} < lower {best:.6g};"
                              " only the feedthrough bound is kept", time_s=time.perf_counter()
                              - t0, details={"method": "feedthrough", "feedthrough": gff,
                                             "conditions": per, "upper": None})
    reason = "ok" if not reasons else "; ".join(reasons)
    return FullOrderBound(best, True, reason, time_s=time.perf_counter() - t0,
                          details={"method": method, "feedthrough": gff, "conditions": per,
                                   "upper": upper})
